//! pbrt-v4's BVH light sampler (`BVHLightSampler`, Conty Estevez & Kulla 2018): a binary
//! tree over the bounded lights, built with a surface-area-and-orientation cost, traversed
//! from the root by choosing each child with probability proportional to its importance at
//! the receiving point. Lights at infinity (distant, infinite) are not in the tree; one of
//! them is chosen uniformly with probability `p_inf = n_inf / (n_inf + 1)`.
//!
//! Differences from pbrt-v4, all deliberate:
//! - nodes hold full-precision `LightBounds` instead of pbrt-v4's quantised
//!   `CompactLightBounds` (a larger node, the same or tighter importance);
//! - the bit trail is 64 bits, and below depth 32 the split falls back to the median so
//!   that it cannot overflow (pbrt-v4 uses 32 bits with no guard);
//! - choosing among infinite lights remaps `u / p_inf` (pbrt-v4 multiplies, which never
//!   picks the later of several infinite lights);
//! - a split that leaves one side empty is not a candidate (pbrt-v4 evaluates the cost of
//!   an uninitialised empty bounds there);
//! - `pmf` is 0 where `sample` cannot return the light (zero importance at a root leaf, or
//!   a bounded light with no power, which is in neither the tree nor the infinite set).

use super::bounds::{light_bounds, ImportancePair, LightBounds};
use super::{Light, LightSampleContext};
use crate::geometry::Aabb;
use crate::math::{next_float_down, safe_sqrt, ONE_MINUS_EPSILON, PI};
use crate::scene::Shapes;

#[derive(Clone, Copy, Debug)]
struct Node {
    /// The bounds themselves, read only by the tree-invariant tests.
    #[cfg_attr(not(test), allow(dead_code))]
    lb: LightBounds,
    /// Interior: both children's bounds, evaluated together when choosing between them;
    /// a leaf: its own bounds twice (read when it is the root).
    children: ImportancePair,
    /// Leaf: the light's index; interior: the second child's node index (the first child
    /// follows its parent).
    child_or_light: u32,
    is_leaf: bool,
}

/// Where a light is in the sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    /// In the tree: bit i of the trail says which child to take at depth i (1 = second).
    Tree(u64),
    Infinite,
    /// A bounded light with no power: never sampled.
    Absent,
}

#[derive(Clone, Debug, Default)]
pub struct LightBvh {
    nodes: Vec<Node>,
    infinite: Vec<u32>,
    slots: Vec<Slot>,
}

const N_BUCKETS: usize = 12;
/// Past this depth splits are medians, so trails fit in 64 bits for up to 2^32 lights.
const MAX_SAH_DEPTH: u32 = 32;

impl LightBvh {
    pub fn build(lights: &[Light], shapes: &Shapes) -> LightBvh {
        let mut bvh = LightBvh {
            nodes: Vec::new(),
            infinite: Vec::new(),
            slots: vec![Slot::Absent; lights.len()],
        };
        let mut bounded: Vec<(u32, LightBounds)> = Vec::new();
        for (i, light) in lights.iter().enumerate() {
            match light_bounds(light, shapes) {
                None => {
                    bvh.infinite.push(i as u32);
                    bvh.slots[i] = Slot::Infinite;
                }
                Some(lb) if lb.phi > 0.0 && lb.phi.is_finite() && !lb.bounds.is_empty() => {
                    bounded.push((i as u32, lb));
                }
                Some(_) => {}
            }
        }
        if !bounded.is_empty() {
            bvh.nodes.reserve(2 * bounded.len() - 1);
            bvh.build_rec(&mut bounded, 0, 0);
        }
        bvh
    }

    /// Number of tree nodes (0 if no bounded light has power).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Builds the subtree over `lights` at node index `self.nodes.len()`; returns its bounds.
    fn build_rec(
        &mut self,
        lights: &mut [(u32, LightBounds)],
        trail: u64,
        depth: u32,
    ) -> LightBounds {
        if lights.len() == 1 {
            let (light, lb) = lights[0];
            let ib = lb.importance_bounds();
            self.nodes.push(Node {
                lb,
                children: ImportancePair::new(&ib, &ib),
                child_or_light: light,
                is_leaf: true,
            });
            self.slots[light as usize] = Slot::Tree(trail);
            return lb;
        }

        let mut bounds = Aabb::EMPTY;
        let mut centroids = Aabb::EMPTY;
        for (_, lb) in lights.iter() {
            bounds = bounds.union(&lb.bounds);
            centroids = centroids.union_point(lb.centroid());
        }
        let bucket_of = |lb: &LightBounds, dim: usize| -> usize {
            let b = (N_BUCKETS as f32 * centroids.offset(lb.centroid())[dim]) as usize;
            b.min(N_BUCKETS - 1)
        };

        // Choose the split dimension and bucket with the lowest cost.
        let mut min_cost = f32::INFINITY;
        let mut split: Option<(usize, usize)> = None;
        if depth < MAX_SAH_DEPTH {
            for dim in 0..3 {
                if centroids.max[dim] == centroids.min[dim] {
                    continue;
                }
                let mut buckets = [LightBounds::default(); N_BUCKETS];
                for (_, lb) in lights.iter() {
                    let b = bucket_of(lb, dim);
                    buckets[b] = buckets[b].union(lb);
                }
                // Prefix and suffix unions: below[i] = ∪ buckets[..=i], above[i] = ∪ buckets[i+1..].
                let mut below = [LightBounds::default(); N_BUCKETS];
                let mut above = [LightBounds::default(); N_BUCKETS];
                let mut acc = LightBounds::default();
                for i in 0..N_BUCKETS {
                    acc = acc.union(&buckets[i]);
                    below[i] = acc;
                }
                acc = LightBounds::default();
                for i in (0..N_BUCKETS - 1).rev() {
                    acc = acc.union(&buckets[i + 1]);
                    above[i] = acc;
                }
                // pbrt-v4 considers splits after buckets 1 … N−2.
                for i in 1..N_BUCKETS - 1 {
                    if below[i].phi == 0.0 || above[i].phi == 0.0 {
                        continue;
                    }
                    let cost = evaluate_cost(&below[i], &bounds, dim)
                        + evaluate_cost(&above[i], &bounds, dim);
                    if cost > 0.0 && cost < min_cost {
                        min_cost = cost;
                        split = Some((dim, i));
                    }
                }
            }
        }

        let n = lights.len();
        let mut mid = n / 2;
        if let Some((dim, bucket)) = split {
            let mut m = 0;
            for j in 0..n {
                if bucket_of(&lights[j].1, dim) <= bucket {
                    lights.swap(j, m);
                    m += 1;
                }
            }
            if m != 0 && m != n {
                mid = m;
            }
        }

        let node_index = self.nodes.len();
        let placeholder = LightBounds::default().importance_bounds();
        self.nodes.push(Node {
            lb: LightBounds::default(),
            children: ImportancePair::new(&placeholder, &placeholder),
            child_or_light: 0,
            is_leaf: false,
        });
        let (left, right) = lights.split_at_mut(mid);
        let b0 = self.build_rec(left, trail, depth + 1);
        let child1 = self.nodes.len() as u32;
        let b1 = self.build_rec(right, trail | (1u64 << depth), depth + 1);
        let lb = b0.union(&b1);
        self.nodes[node_index] = Node {
            lb,
            children: ImportancePair::new(&b0.importance_bounds(), &b1.importance_bounds()),
            child_or_light: child1,
            is_leaf: false,
        };
        lb
    }

    #[inline]
    fn p_infinite(&self) -> f32 {
        let n_inf = self.infinite.len();
        let n = n_inf + usize::from(!self.nodes.is_empty());
        if n == 0 {
            0.0
        } else {
            n_inf as f32 / n as f32
        }
    }

    /// Probability of each infinite light: 1 / (n_inf + 1) (or 1 / n_inf without a tree).
    #[inline]
    fn infinite_pmf(&self) -> f32 {
        1.0 / (self.infinite.len() + usize::from(!self.nodes.is_empty())) as f32
    }

    /// Chooses a light for the receiver `ctx`: (light index, probability).
    pub fn sample(&self, ctx: &LightSampleContext, u: f32) -> Option<(u32, f32)> {
        self.sample_with_root(ctx, u, None)
    }

    /// [`LightBvh::sample`] for each `(slot, ctx, u)` of `q`, the result in `out[slot]`:
    /// the same choices, bit for bit, with the root's two importances (which every sample
    /// evaluates) computed for eight receivers at a time in AVX lanes.
    pub fn sample_many(
        &self,
        q: &[(usize, LightSampleContext, f32)],
        out: &mut [Option<(u32, f32)>],
    ) {
        #[cfg(target_arch = "x86_64")]
        if let Some(root) = self.nodes.first().filter(|r| !r.is_leaf) {
            if std::arch::is_x86_feature_detected!("avx") {
                for chunk in q.chunks(8) {
                    let lane = |k: usize| &chunk.get(k).unwrap_or(&chunk[0]).1;
                    let p = std::array::from_fn(|k| &lane(k).p);
                    let n = std::array::from_fn(|k| &lane(k).n);
                    // SAFETY: AVX is available.
                    let ci = unsafe { root.children.importance8(p, n) };
                    for (&(slot, ref ctx, u), ci) in chunk.iter().zip(ci) {
                        out[slot] = self.sample_with_root(ctx, u, Some(ci));
                    }
                }
                return;
            }
        }
        for &(slot, ref ctx, u) in q {
            out[slot] = self.sample(ctx, u);
        }
    }

    /// [`LightBvh::sample`], given the root's two importances for `ctx` where they are
    /// computed already (the root must then be an interior node).
    #[inline]
    fn sample_with_root(
        &self,
        ctx: &LightSampleContext,
        u: f32,
        root: Option<[f32; 2]>,
    ) -> Option<(u32, f32)> {
        let p_inf = self.p_infinite();
        if u < p_inf {
            let u = (u / p_inf).min(ONE_MINUS_EPSILON);
            let n = self.infinite.len();
            let i = ((u * n as f32) as usize).min(n - 1);
            return Some((self.infinite[i], self.infinite_pmf()));
        }
        if self.nodes.is_empty() {
            return None;
        }
        let (p, n) = (ctx.p, ctx.n);
        // Without infinite lights the remapping is the identity (u − 0 and u / 1 are exact):
        // skipped, it leaves one division fewer in the chain that ends in the choice.
        let u = if p_inf > 0.0 {
            (u - p_inf) / (1.0 - p_inf)
        } else {
            u
        };
        let mut u = u.min(ONE_MINUS_EPSILON);
        let mut pmf = 1.0f32;
        let mut index = 0usize;
        loop {
            let node = &self.nodes[index];
            if node.is_leaf {
                if index > 0 || node.children.importance(p, n)[0] > 0.0 {
                    return Some((node.child_or_light, pmf * (1.0 - p_inf)));
                }
                return None;
            }
            let c1 = node.child_or_light as usize;
            let ci = match (index, root) {
                (0, Some(ci)) => ci,
                _ => node.children.importance(p, n),
            };
            if ci[0] == 0.0 && ci[1] == 0.0 {
                return None;
            }
            let (child, node_pmf, u_remapped) = sample_discrete2(ci, u);
            pmf *= node_pmf;
            u = u_remapped;
            index = if child == 0 { index + 1 } else { c1 };
        }
    }

    /// Probability that [`LightBvh::sample`] from `ctx` returns `light`.
    pub fn pmf(&self, ctx: &LightSampleContext, light: u32) -> f32 {
        let mut trail = match self.slots.get(light as usize) {
            Some(Slot::Tree(t)) => *t,
            Some(Slot::Infinite) => return self.infinite_pmf(),
            _ => return 0.0,
        };
        let (p, n) = (ctx.p, ctx.n);
        let mut pmf = 1.0f32;
        let mut index = 0usize;
        loop {
            let node = &self.nodes[index];
            if node.is_leaf {
                debug_assert_eq!(node.child_or_light, light);
                if index == 0 && node.children.importance(p, n)[0] <= 0.0 {
                    return 0.0;
                }
                break;
            }
            let c1 = node.child_or_light as usize;
            let ci = node.children.importance(p, n);
            let k = (trail & 1) as usize;
            if ci[k] == 0.0 {
                return 0.0;
            }
            pmf *= ci[k] / (ci[0] + ci[1]);
            index = if k == 1 { c1 } else { index + 1 };
            trail >>= 1;
        }
        pmf * (1.0 - self.p_infinite())
    }
}

/// `(w[1], w[0])` if `second`, else `(w[0], +0.0)`, without a branch: as SSE2 bit masks,
/// which the compiler keeps (a select on integer bits, or on floats, it turned back into a
/// branch).
#[inline(always)]
fn select2(second: bool, w: [f32; 2]) -> (f32, f32) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of the x86_64 baseline; register-only operations.
        unsafe {
            let pick = _mm_castsi128_ps(_mm_set1_epi32(-(second as i32)));
            let (w0, w1) = (_mm_set_ss(w[0]), _mm_set_ss(w[1]));
            let wk = _mm_or_ps(_mm_andnot_ps(pick, w0), _mm_and_ps(pick, w1));
            (_mm_cvtss_f32(wk), _mm_cvtss_f32(_mm_and_ps(pick, w0)))
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        if second {
            (w[1], w[0])
        } else {
            (w[0], 0.0)
        }
    }
}

/// pbrt-v4 `SampleDiscrete` for two weights (not both zero): (index, its probability,
/// `u` remapped to [0, 1) within the chosen interval).
#[inline]
fn sample_discrete2(w: [f32; 2], u: f32) -> (usize, f32, f32) {
    let sum = w[0] + w[1];
    let mut up = u * sum;
    if up == sum {
        up = next_float_down(up);
    }
    // The choice as data, not a branch: which of two lights a receiver samples is random,
    // and the compiler's branch on it (for w[k]) was mispredicted about every other sample.
    let k = (up >= w[0]) as usize;
    let (wk, before) = select2(k == 1, w);
    let pmf = wk / sum;
    let u_remapped = ((up - before) / wk).min(ONE_MINUS_EPSILON);
    (k, pmf, u_remapped.max(0.0))
}

/// pbrt-v4 `BVHLightSampler::EvaluateCost`: power × an orientation measure M_Ω × the
/// bounds' surface area, with `Kr` penalising splits across thin dimensions.
fn evaluate_cost(b: &LightBounds, bounds: &Aabb, dim: usize) -> f32 {
    let theta_o = b.cos_theta_o.clamp(-1.0, 1.0).acos();
    let theta_e = b.cos_theta_e.clamp(-1.0, 1.0).acos();
    let theta_w = (theta_o + theta_e).min(PI);
    let sin_theta_o = safe_sqrt(1.0 - b.cos_theta_o * b.cos_theta_o);
    let m_omega = 2.0 * PI * (1.0 - b.cos_theta_o)
        + PI / 2.0
            * (2.0 * theta_w * sin_theta_o
                - (theta_o - 2.0 * theta_w).cos()
                - 2.0 * theta_o * sin_theta_o
                + b.cos_theta_o);
    let d = bounds.diagonal();
    let kr = d.max_element() / d[dim];
    b.phi * m_omega * kr * b.bounds.surface_area()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::{
        AreaShape, DiffuseAreaLight, DistantLight, LightSampler, PointLight, SpotLight,
        UniformInfiniteLight,
    };
    use crate::math::{Rgb, Transform};
    use crate::sampler::hash::{mix64, to_unit_f32};
    use crate::shape::{Disk, Mesh, Sphere};
    use glam::{Vec2, Vec3};

    struct Rng(u64);
    impl Rng {
        fn f(&mut self) -> f32 {
            self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
            to_unit_f32(mix64(self.0))
        }
        fn v(&mut self, lo: f32, hi: f32) -> Vec3 {
            Vec3::new(
                lo + (hi - lo) * self.f(),
                lo + (hi - lo) * self.f(),
                lo + (hi - lo) * self.f(),
            )
        }
        fn dir(&mut self) -> Vec3 {
            crate::math::sampling::sample_uniform_sphere(Vec2::new(self.f(), self.f()))
        }
    }

    /// `n` small one-sided emitting triangles of random orientation and radiance in a box.
    fn triangles(n: usize, size: f32, rng: &mut Rng) -> (Shapes, Vec<Light>) {
        let mut mesh = Mesh::default();
        for t in 0..n {
            let c = rng.v(-5.0, 5.0) * Vec3::new(1.0, 0.4, 1.0) + Vec3::new(0.0, 4.0, 0.0);
            for _ in 0..3 {
                mesh.positions.push(c + size * rng.v(-1.0, 1.0));
            }
            mesh.indices
                .extend([3 * t as u32, 3 * t as u32 + 1, 3 * t as u32 + 2]);
        }
        let mut shapes = Shapes::default();
        shapes.meshes.push(mesh);
        let lights = (0..n as u32)
            .map(|tri| {
                let k = 0.1 + 2.0 * rng.f();
                Light::DiffuseArea(DiffuseAreaLight {
                    shape: AreaShape::Triangle { mesh: 0, tri },
                    l: Rgb::new(k, 0.5 * k, 0.25 + k),
                    two_sided: false,
                    image: None,
                    plane: None,
                })
            })
            .collect();
        (shapes, lights)
    }

    /// Triangles plus every other kind of light.
    fn mixed_scene(rng: &mut Rng, with_infinite: bool) -> (Shapes, Vec<Light>) {
        let (mut shapes, mut lights) = triangles(200, 0.2, rng);
        shapes.spheres.push(Sphere::new(
            Transform::translate(Vec3::new(2.0, 1.0, -1.0)),
            0.5,
            -0.5,
            0.5,
            360.0,
            false,
        ));
        lights.push(Light::DiffuseArea(DiffuseAreaLight {
            shape: AreaShape::Sphere(0),
            l: Rgb::splat(3.0),
            two_sided: false,
            image: None,
            plane: None,
        }));
        shapes.disks.push(Disk::new(
            Transform::translate(Vec3::new(-2.0, 6.0, 1.0)) * Transform::rotate(90.0, Vec3::X),
            0.0,
            1.0,
            0.0,
            360.0,
            false,
        ));
        lights.push(Light::DiffuseArea(DiffuseAreaLight {
            shape: AreaShape::Disk(0),
            l: Rgb::splat(2.0),
            two_sided: true,
            image: None,
            plane: None,
        }));
        lights.push(Light::Point(PointLight::new(
            Vec3::new(0.0, 3.0, 0.0),
            Rgb::splat(5.0),
            1.0,
            None,
        )));
        lights.push(Light::Spot(SpotLight::new(
            Vec3::new(3.0, 5.0, 3.0),
            Vec3::new(0.0, -1.0, 0.0),
            Rgb::splat(20.0),
            1.0,
            None,
            30.0,
            5.0,
        )));
        // A light with no power: never sampled.
        lights.push(Light::Point(PointLight::new(
            Vec3::ONE,
            Rgb::BLACK,
            1.0,
            None,
        )));
        if with_infinite {
            lights.push(Light::Distant(DistantLight::new(
                Vec3::Y,
                Rgb::splat(1.0),
                1.0,
                None,
            )));
            lights.push(Light::UniformInfinite(UniformInfiniteLight::new(
                Rgb::splat(0.5),
                1.0,
                None,
            )));
        }
        (shapes, lights)
    }

    fn random_ctx(rng: &mut Rng) -> LightSampleContext {
        LightSampleContext {
            p: rng.v(-7.0, 7.0) + Vec3::new(0.0, 3.0, 0.0),
            p_error: Vec3::ZERO,
            n: if rng.f() < 0.2 { Vec3::ZERO } else { rng.dir() },
        }
    }

    #[test]
    fn every_bounded_light_is_a_leaf_and_trails_lead_to_it() {
        let mut rng = Rng(1);
        let (shapes, lights) = mixed_scene(&mut rng, true);
        let bvh = LightBvh::build(&lights, &shapes);
        let bounded = lights.len() - 3; // minus the black point, distant and infinite
        assert_eq!(bvh.node_count(), 2 * bounded - 1);
        assert_eq!(bvh.infinite.len(), 2);
        let leaves = bvh.nodes.iter().filter(|n| n.is_leaf).count();
        assert_eq!(leaves, bounded);
        // Interior bounds contain their children's.
        for (i, n) in bvh.nodes.iter().enumerate() {
            if !n.is_leaf {
                for c in [i + 1, n.child_or_light as usize] {
                    let cb = bvh.nodes[c].lb;
                    assert_eq!(n.lb.bounds.union(&cb.bounds), n.lb.bounds);
                    assert!(n.lb.phi >= cb.phi * (1.0 - 1e-5));
                    assert!(n.lb.cos_theta_o <= cb.cos_theta_o + 1e-5);
                }
            }
        }
    }

    /// The batched choice (the root weighed for eight receivers in lanes, then the
    /// descent one receiver at a time) must be the single one, bit for bit: receivers in
    /// batches of every length, on a tree with many levels, with and without lights at
    /// infinity.
    #[test]
    fn batched_choices_are_the_single_ones() {
        let mut rng = Rng(9);
        for with_infinite in [false, true] {
            let (shapes, lights) = mixed_scene(&mut rng, with_infinite);
            let bvh = LightBvh::build(&lights, &shapes);
            assert!(bvh.node_count() > 7, "a tree of several levels");
            for len in 1..=20 {
                let q: Vec<(usize, LightSampleContext, f32)> = (0..len)
                    .map(|slot| (2 * slot, random_ctx(&mut rng), rng.f()))
                    .collect();
                let mut out = vec![Some((u32::MAX, -1.0)); 2 * len];
                bvh.sample_many(&q, &mut out);
                for (slot, ctx, u) in &q {
                    let one = bvh.sample(ctx, *u);
                    let bits = |c: Option<(u32, f32)>| c.map(|(l, p)| (l, p.to_bits()));
                    assert_eq!(bits(out[*slot]), bits(one), "slot {slot} of {len}");
                    assert_eq!(out[slot + 1], Some((u32::MAX, -1.0)), "untouched");
                }
            }
        }
    }

    #[test]
    fn pmf_sums_to_one_and_matches_sample() {
        let mut rng = Rng(2);
        for with_infinite in [false, true] {
            let (shapes, lights) = mixed_scene(&mut rng, with_infinite);
            let s = LightSampler::bvh(&lights, &shapes);
            let (mut lost, mut tried) = (0.0f64, 0);
            for _ in 0..200 {
                let ctx = random_ctx(&mut rng);
                let sum: f64 = (0..lights.len() as u32)
                    .map(|i| s.pmf(&ctx, i) as f64)
                    .sum();
                // The pmf sums to the probability that `sample` returns a light: 1, less
                // what reaches interior nodes whose children both have zero importance.
                // That happens (as in pbrt-v4) where a union's bounds are looser than each
                // child's, e.g. a spot light's narrow θe merged with a triangle's π/2 seen
                // from outside the spot's cone. Positivity is monotone under union, so
                // every light that can contribute keeps a positive pmf.
                let LightSampler::Bvh(b) = &s else {
                    unreachable!()
                };
                let p_inf = b.p_infinite() as f64;
                let want = p_inf + (1.0 - p_inf) * p_some(b, 0, &ctx);
                assert!((sum - want).abs() < 1e-4, "pmf sums to {sum}, want {want}");
                lost += 1.0 - want;
                tried += 1;
                for _ in 0..50 {
                    if let Some((i, p)) = s.sample(&ctx, rng.f()) {
                        assert!(p > 0.0);
                        assert_eq!(p, s.pmf(&ctx, i), "light {i}");
                    }
                }
            }
            println!(
                "infinite lights: {with_infinite}; mean probability of no light: {:.2e}",
                lost / tried as f64
            );
        }
    }

    /// Probability that traversal from `node` reaches a leaf.
    fn p_some(b: &LightBvh, node: usize, ctx: &LightSampleContext) -> f64 {
        let nd = &b.nodes[node];
        if nd.is_leaf {
            return if node > 0 || nd.lb.importance(ctx.p, ctx.n) > 0.0 {
                1.0
            } else {
                0.0
            };
        }
        let c1 = nd.child_or_light as usize;
        let c = [
            b.nodes[node + 1].lb.importance(ctx.p, ctx.n) as f64,
            b.nodes[c1].lb.importance(ctx.p, ctx.n) as f64,
        ];
        if c[0] + c[1] == 0.0 {
            return 0.0;
        }
        let mut p = 0.0;
        if c[0] > 0.0 {
            p += c[0] * p_some(b, node + 1, ctx);
        }
        if c[1] > 0.0 {
            p += c[1] * p_some(b, c1, ctx);
        }
        p / (c[0] + c[1])
    }

    #[test]
    fn sample_frequencies_match_pmf() {
        let mut rng = Rng(3);
        let (shapes, lights) = mixed_scene(&mut rng, true);
        let s = LightSampler::bvh(&lights, &shapes);
        let n = 400_000usize;
        for _ in 0..4 {
            let ctx = random_ctx(&mut rng);
            let mut counts = vec![0u32; lights.len()];
            for _ in 0..n {
                if let Some((i, _)) = s.sample(&ctx, rng.f()) {
                    counts[i as usize] += 1;
                }
            }
            let mut chi2 = 0.0f64;
            let mut dof = 0usize;
            for (i, &c) in counts.iter().enumerate() {
                let p = s.pmf(&ctx, i as u32) as f64;
                let e = p * n as f64;
                if p == 0.0 {
                    assert_eq!(c, 0, "light {i} has pmf 0 but was sampled");
                    continue;
                }
                // Per-light binomial Z-test.
                let z = (c as f64 - e) / (e * (1.0 - p)).sqrt();
                assert!(
                    z.abs() < 5.0,
                    "light {i}: {c} samples, expected {e:.1} (z = {z:.2})"
                );
                if e >= 5.0 {
                    chi2 += (c as f64 - e).powi(2) / e;
                    dof += 1;
                }
            }
            // χ² with `dof − 1` degrees of freedom: mean dof − 1, sd sqrt(2 (dof − 1)).
            let k = (dof - 1) as f64;
            assert!(
                chi2 < k + 5.0 * (2.0 * k).sqrt(),
                "χ² = {chi2:.1} for {dof} bins"
            );
        }
    }

    #[test]
    fn degenerate_light_sets() {
        let ctx = LightSampleContext {
            p: Vec3::ZERO,
            p_error: Vec3::ZERO,
            n: Vec3::Y,
        };
        let empty = LightBvh::build(&[], &Shapes::default());
        assert_eq!(empty.sample(&ctx, 0.5), None);
        assert_eq!(empty.pmf(&ctx, 0), 0.0);
        // Infinite lights only: uniform among them, every one reachable.
        let inf = [
            Light::Distant(DistantLight::new(Vec3::Y, Rgb::splat(1.0), 1.0, None)),
            Light::UniformInfinite(UniformInfiniteLight::new(Rgb::splat(1.0), 1.0, None)),
        ];
        let b = LightBvh::build(&inf, &Shapes::default());
        assert_eq!(b.sample(&ctx, 0.25), Some((0, 0.5)));
        assert_eq!(b.sample(&ctx, 0.75), Some((1, 0.5)));
        assert_eq!(b.pmf(&ctx, 1), 0.5);
        // One point light and one infinite light: 1/2 each.
        let two = [
            Light::Point(PointLight::new(Vec3::Y, Rgb::splat(1.0), 1.0, None)),
            Light::UniformInfinite(UniformInfiniteLight::new(Rgb::splat(1.0), 1.0, None)),
        ];
        let b = LightBvh::build(&two, &Shapes::default());
        assert_eq!(b.sample(&ctx, 0.25), Some((1, 0.5)));
        assert_eq!(b.sample(&ctx, 0.75), Some((0, 0.5)));
        assert_eq!(b.pmf(&ctx, 0), 0.5);
    }

    /// Irradiance estimator at (p, n) from one light sample (no visibility): mean and
    /// variance over `m` samples.
    fn estimate(
        s: &LightSampler,
        lights: &[Light],
        shapes: &Shapes,
        ctx: &LightSampleContext,
        m: usize,
        rng: &mut Rng,
    ) -> (f64, f64) {
        let (mut sum, mut sum2) = (0.0f64, 0.0f64);
        for _ in 0..m {
            let mut e = 0.0f64;
            if let Some((i, pmf)) = s.sample(ctx, rng.f()) {
                let u = Vec2::new(rng.f(), rng.f());
                if let Some(ls) = lights[i as usize].sample_li(ctx, u, shapes) {
                    let cos = ls.wi.dot(ctx.n).max(0.0);
                    e = (ls.l.luminance() * cos / (pmf * ls.pdf)) as f64;
                }
            }
            sum += e;
            sum2 += e * e;
        }
        let mean = sum / m as f64;
        (mean, (sum2 / m as f64 - mean * mean).max(0.0))
    }

    #[test]
    fn bvh_beats_uniform_on_many_small_emitters() {
        let mut rng = Rng(4);
        let (shapes, lights) = triangles(1000, 0.05, &mut rng);
        let uniform = LightSampler::uniform(lights.len());
        let powers: Vec<f32> = lights
            .iter()
            .map(|l| l.phi(&shapes, 1.0).luminance())
            .collect();
        let power = LightSampler::power(&powers);
        let bvh = LightSampler::bvh(&lights, &shapes);
        let m = 40_000;
        let points = [
            (Vec3::new(0.0, 0.0, 0.0), Vec3::Y),
            (Vec3::new(4.0, 0.0, -3.0), Vec3::Y),
            (
                Vec3::new(-2.0, 4.0, 1.0),
                Vec3::new(1.0, 1.0, 0.0).normalize(),
            ),
            (Vec3::new(5.5, 6.5, 5.5), -Vec3::Y),
        ];
        for (p, n) in points {
            let ctx = LightSampleContext {
                p,
                p_error: Vec3::ZERO,
                n,
            };
            let (mu, vu) = estimate(&uniform, &lights, &shapes, &ctx, m, &mut rng);
            let (mp, vp) = estimate(&power, &lights, &shapes, &ctx, m, &mut rng);
            let (mb, vb) = estimate(&bvh, &lights, &shapes, &ctx, m, &mut rng);
            println!(
                "p = {p}: E uniform {mu:.5} (var {vu:.3e}), power {mp:.5} (var {vp:.3e}), \
                 bvh {mb:.5} (var {vb:.3e}); variance uniform/bvh {:.1}, power/bvh {:.1}",
                vu / vb,
                vp / vb
            );
            // All three are unbiased estimators of the same irradiance.
            let z = (mb - mu) / ((vb + vu) / m as f64).sqrt();
            assert!(z.abs() < 5.0, "bvh mean {mb} vs uniform {mu} (z = {z:.2})");
            let z = (mb - mp) / ((vb + vp) / m as f64).sqrt();
            assert!(z.abs() < 5.0, "bvh mean {mb} vs power {mp} (z = {z:.2})");
            assert!(vb < vu, "bvh variance {vb} not below uniform's {vu}");
        }
    }
}
