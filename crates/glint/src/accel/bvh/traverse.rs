//! Stack-based BVH traversal (pbrt-v4 `BVHAggregate::Intersect`): children are visited
//! front to back by the sign of the ray direction on the node's split axis, and `t_max`
//! shrinks as hits are found so that farther subtrees are culled.

use super::{Bvh, Node, MAX_DEPTH};
use crate::accel::TraversalStats;
use crate::geometry::{Aabb, Ray};
use crate::math::gamma;

/// A ray prepared for slab tests against many boxes (inverse direction and its signs).
#[derive(Clone, Copy, Debug)]
pub struct RayBoxTest {
    o: [f32; 3],
    inv_d: [f32; 3],
    neg: [bool; 3],
}

impl RayBoxTest {
    #[inline(always)]
    pub fn new(ray: &Ray) -> RayBoxTest {
        // 1/±0 = ±inf: axis-parallel rays need no special case beyond the NaN handling
        // in `hit_aabb`.
        let inv_d = ray.d.recip();
        RayBoxTest {
            o: ray.o.to_array(),
            inv_d: inv_d.to_array(),
            neg: [inv_d.x < 0.0, inv_d.y < 0.0, inv_d.z < 0.0],
        }
    }

    /// Whether the ray's `[0, t_max]` range overlaps the node's box.
    #[inline(always)]
    fn hit(&self, n: &Node, t_max: f32) -> bool {
        self.hit_minmax(&n.min, &n.max, t_max)
    }

    /// Whether the ray's `[0, t_max]` range overlaps `b`.
    ///
    /// The far distance of each slab is enlarged by `1 + 2γ(3)` (pbrt-v4 §6.8.2), so rounding
    /// cannot make a ray that grazes a box miss it. A slab distance is NaN only when the
    /// ray lies exactly in the slab's plane with a zero direction component (0 · ∞); the
    /// comparisons are written so that a NaN leaves the interval unchanged (the slab counts
    /// as not constraining), which is conservative: such rays are never lost.
    #[inline(always)]
    pub fn hit_aabb(&self, b: &Aabb, t_max: f32) -> bool {
        self.hit_minmax(&b.min.to_array(), &b.max.to_array(), t_max)
    }

    #[inline(always)]
    fn hit_minmax(&self, min: &[f32; 3], max: &[f32; 3], t_max: f32) -> bool {
        let scale = 1.0 + 2.0 * gamma(3);
        let mut t0 = 0.0f32;
        let mut t1 = t_max;
        for k in 0..3 {
            let (near, far) = if self.neg[k] {
                (max[k], min[k])
            } else {
                (min[k], max[k])
            };
            let tn = (near - self.o[k]) * self.inv_d[k];
            let tf = (far - self.o[k]) * self.inv_d[k] * scale;
            // `x > y ? x : y` with a NaN x keeps y (and compiles to maxss / minss).
            t0 = if tn > t0 { tn } else { t0 };
            t1 = if tf < t1 { tf } else { t1 };
        }
        t0 <= t1
    }
}

impl Bvh {
    /// See [`crate::accel::Accel::closest_hit`].
    #[inline]
    pub fn closest_hit<F: FnMut(u32, &mut f32) -> bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        hit: F,
    ) -> bool {
        match stats {
            Some(s) => self.traverse::<false, true, F>(ray, t_max, s, hit),
            None => {
                self.traverse::<false, false, F>(ray, t_max, &mut TraversalStats::default(), hit)
            }
        }
    }

    /// See [`crate::accel::Accel::any_hit`].
    #[inline]
    pub fn any_hit<F: FnMut(u32, f32) -> bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
        mut hit: F,
    ) -> bool {
        let f = |p: u32, t: &mut f32| hit(p, *t);
        match stats {
            Some(s) => self.traverse::<true, true, _>(ray, t_max, s, f),
            None => self.traverse::<true, false, _>(ray, t_max, &mut TraversalStats::default(), f),
        }
    }

    /// The traversal loop. `ANY`: return at the first hit; `STATS`: count into `stats`
    /// (when false the counters compile away).
    #[inline(always)]
    fn traverse<const ANY: bool, const STATS: bool, F: FnMut(u32, &mut f32) -> bool>(
        &self,
        ray: &Ray,
        mut t_max: f32,
        stats: &mut TraversalStats,
        mut hit: F,
    ) -> bool {
        let nodes = &self.nodes[..];
        if nodes.is_empty() || t_max.is_nan() || t_max <= 0.0 {
            return false;
        }
        let test = RayBoxTest::new(ray);
        let mut stack = [0u32; MAX_DEPTH];
        let mut sp = 0usize;
        let mut current = 0usize;
        let mut found = false;
        loop {
            let node = &nodes[current];
            if STATS {
                stats.nodes_visited += 1;
            }
            if test.hit(node, t_max) {
                if node.is_leaf() {
                    let first = node.offset as usize;
                    let prims = &self.prim_indices[first..first + node.count as usize];
                    if STATS {
                        stats.prims_tested += prims.len() as u64;
                    }
                    for &p in prims {
                        if hit(p, &mut t_max) {
                            if ANY {
                                return true;
                            }
                            found = true;
                        }
                    }
                } else {
                    // Visit the near child first; push the far one.
                    let (near, far) = if test.neg[node.axis as usize] {
                        (node.offset as usize, current + 1)
                    } else {
                        (current + 1, node.offset as usize)
                    };
                    stack[sp] = far as u32;
                    sp += 1;
                    current = near;
                    continue;
                }
            }
            if sp == 0 {
                break;
            }
            sp -= 1;
            current = stack[sp] as usize;
        }
        found
    }
}
