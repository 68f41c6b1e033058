//! The O(n) baseline: every primitive is offered to the intersection closure.

use super::{AccelInfo, TraversalStats};
use crate::geometry::{Aabb, Ray};

#[derive(Clone, Debug, Default)]
pub struct Linear {
    count: u32,
    bounds: Aabb,
}

impl Linear {
    pub fn build(bounds: &[Aabb]) -> Linear {
        assert!(
            bounds.len() <= u32::MAX as usize,
            "too many primitives for one accelerator"
        );
        let b = bounds.iter().fold(Aabb::EMPTY, |a, b| a.union(b));
        Linear {
            count: bounds.len() as u32,
            bounds: b,
        }
    }

    #[inline]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    #[inline]
    pub fn prim_count(&self) -> usize {
        self.count as usize
    }

    /// See [`super::Accel::closest_hit`]. The closure shrinks `t_max` as hits are found.
    #[inline]
    pub fn closest_hit<F: FnMut(u32, &mut f32) -> bool>(
        &self,
        _ray: &Ray,
        mut t_max: f32,
        stats: Option<&mut TraversalStats>,
        mut hit: F,
    ) -> bool {
        let mut any = false;
        for i in 0..self.count {
            any |= hit(i, &mut t_max);
        }
        if let Some(s) = stats {
            s.prims_tested += self.count as u64;
        }
        any
    }

    /// See [`super::Accel::any_hit`].
    #[inline]
    pub fn any_hit<F: FnMut(u32, f32) -> bool>(
        &self,
        _ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        mut hit: F,
    ) -> bool {
        let mut tested = 0u64;
        let mut found = false;
        for i in 0..self.count {
            tested += 1;
            if hit(i, t_max) {
                found = true;
                break;
            }
        }
        if let Some(s) = stats {
            s.prims_tested += tested;
        }
        found
    }

    pub fn info(&self) -> AccelInfo {
        AccelInfo {
            prim_count: self.count as usize,
            node_count: 0,
            leaf_count: 0,
            max_depth: 0,
            memory_bytes: 0,
            avg_leaf_size: 0.0,
            sah_cost: self.count as f32,
            layout: None,
        }
    }
}
