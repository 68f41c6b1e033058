//! Spatial and directional bounds of a light's emission (pbrt-v4 `LightBounds`,
//! `DirectionCone`, `BoundSubtendedDirections`), and the importance function the BVH light
//! sampler uses to choose between subtrees.

use super::{AreaShape, Light};
use crate::geometry::Aabb;
use crate::math::{safe_sqrt, PI};
use crate::scene::Shapes;
use glam::{Quat, Vec3};

/// A cone of directions around the unit axis `w` (pbrt-v4 `DirectionCone`). An empty cone
/// has `cos_theta = +∞`; the whole sphere has `cos_theta = −1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionCone {
    pub w: Vec3,
    pub cos_theta: f32,
}

impl DirectionCone {
    pub const EMPTY: DirectionCone = DirectionCone {
        w: Vec3::Z,
        cos_theta: f32::INFINITY,
    };

    pub fn entire_sphere() -> DirectionCone {
        DirectionCone {
            w: Vec3::Z,
            cos_theta: -1.0,
        }
    }

    /// The single direction `w`.
    pub fn from_dir(w: Vec3) -> DirectionCone {
        DirectionCone {
            w: w.normalize(),
            cos_theta: 1.0,
        }
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.cos_theta == f32::INFINITY
    }

    /// The smallest cone containing both (pbrt-v4 `Union(DirectionCone, DirectionCone)`).
    pub fn union(&self, b: &DirectionCone) -> DirectionCone {
        let a = self;
        if a.is_empty() {
            return *b;
        }
        if b.is_empty() {
            return *a;
        }
        // Handle the cases where one cone is inside the other.
        let theta_a = safe_acos(a.cos_theta);
        let theta_b = safe_acos(b.cos_theta);
        let theta_d = angle_between(a.w, b.w);
        if (theta_d + theta_b).min(PI) <= theta_a {
            return *a;
        }
        if (theta_d + theta_a).min(PI) <= theta_b {
            return *b;
        }
        // The merged cone's spread angle and axis.
        let theta_o = (theta_a + theta_d + theta_b) / 2.0;
        if theta_o >= PI {
            return DirectionCone::entire_sphere();
        }
        let theta_r = theta_o - theta_a;
        let wr = a.w.cross(b.w);
        if wr.length_squared() == 0.0 {
            return DirectionCone::entire_sphere();
        }
        let w = Quat::from_axis_angle(wr.normalize(), theta_r) * a.w;
        DirectionCone {
            w: w.normalize(),
            cos_theta: theta_o.cos(),
        }
    }
}

#[inline]
fn safe_acos(x: f32) -> f32 {
    x.clamp(-1.0, 1.0).acos()
}

#[inline]
fn safe_asin(x: f32) -> f32 {
    x.clamp(-1.0, 1.0).asin()
}

/// Angle between two unit vectors, accurate for nearly parallel ones (pbrt-v4 `AngleBetween`).
#[inline]
fn angle_between(v1: Vec3, v2: Vec3) -> f32 {
    if v1.dot(v2) < 0.0 {
        PI - 2.0 * safe_asin((v1 + v2).length() / 2.0)
    } else {
        2.0 * safe_asin((v2 - v1).length() / 2.0)
    }
}

/// The cone of directions from `p` that the box `b` subtends (conservatively, through its
/// bounding sphere), pbrt-v4 `BoundSubtendedDirections`.
pub fn bound_subtended_directions(b: &Aabb, p: Vec3) -> DirectionCone {
    let (pc, radius) = b.bounding_sphere();
    let d2 = p.distance_squared(pc);
    if d2 < radius * radius {
        return DirectionCone::entire_sphere();
    }
    let w = (pc - p).normalize();
    let sin2_theta_max = radius * radius / d2;
    DirectionCone {
        w,
        cos_theta: safe_sqrt(1.0 - sin2_theta_max),
    }
}

/// Bounds on the emission of a light or a group of lights (pbrt-v4 `LightBounds`): where it
/// is (`bounds`), how much it emits (`phi`, an upper bound on the power), around which
/// direction (`w`, spread `θo` of the surface normals) and how far emission spreads past
/// that (`θe`, π/2 for diffuse surfaces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBounds {
    pub bounds: Aabb,
    pub w: Vec3,
    pub phi: f32,
    pub cos_theta_o: f32,
    pub cos_theta_e: f32,
    pub two_sided: bool,
}

impl Default for LightBounds {
    /// The empty bounds (`phi = 0`), the identity of [`LightBounds::union`].
    fn default() -> Self {
        LightBounds {
            bounds: Aabb::EMPTY,
            w: Vec3::Z,
            phi: 0.0,
            cos_theta_o: 1.0,
            cos_theta_e: 1.0,
            two_sided: false,
        }
    }
}

impl LightBounds {
    pub fn new(
        bounds: Aabb,
        w: Vec3,
        phi: f32,
        cos_theta_o: f32,
        cos_theta_e: f32,
        two_sided: bool,
    ) -> LightBounds {
        LightBounds {
            bounds,
            w: w.normalize_or(Vec3::Z),
            phi,
            cos_theta_o,
            cos_theta_e,
            two_sided,
        }
    }

    #[inline]
    pub fn centroid(&self) -> Vec3 {
        self.bounds.centroid()
    }

    /// pbrt-v4 `Union(LightBounds, LightBounds)`: bounds with `phi = 0` are empty.
    pub fn union(&self, b: &LightBounds) -> LightBounds {
        let a = self;
        if a.phi == 0.0 {
            return *b;
        }
        if b.phi == 0.0 {
            return *a;
        }
        let cone = DirectionCone {
            w: a.w,
            cos_theta: a.cos_theta_o,
        }
        .union(&DirectionCone {
            w: b.w,
            cos_theta: b.cos_theta_o,
        });
        LightBounds {
            bounds: a.bounds.union(&b.bounds),
            w: cone.w,
            phi: a.phi + b.phi,
            cos_theta_o: cone.cos_theta,
            cos_theta_e: a.cos_theta_e.min(b.cos_theta_e),
            two_sided: a.two_sided | b.two_sided,
        }
    }

    /// A conservative estimate of the light these bounds contribute at `p` on a surface
    /// with normal `n` (zero for none); see [`ImportanceBounds::importance`].
    pub fn importance(&self, p: Vec3, n: Vec3) -> f32 {
        self.importance_bounds().importance(p, n)
    }

    /// What [`LightBounds::importance`] derives from the bounds alone, computed once.
    pub fn importance_bounds(&self) -> ImportanceBounds {
        let (centre, radius) = self.bounds.bounding_sphere();
        ImportanceBounds {
            centre,
            min_d2: self.bounds.diagonal().length() / 2.0,
            radius2: radius * radius,
            w: self.w,
            phi: self.phi,
            cos_theta_o: self.cos_theta_o,
            sin_theta_o: safe_sqrt(1.0 - self.cos_theta_o * self.cos_theta_o),
            cos_theta_e: self.cos_theta_e,
            two_sided: self.two_sided,
        }
    }
}

/// [`LightBounds`] with the box reduced to what the importance function needs (centre,
/// half-diagonal, bounding-sphere radius) and sin θo precomputed: the light BVH evaluates
/// two of these per level for every light sample, as an [`ImportancePair`] (pbrt-v4 keeps
/// `CompactLightBounds` in its nodes for the same reason).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportanceBounds {
    centre: Vec3,
    /// pbrt-v4 clamps the squared distance to half the box diagonal's length, so points
    /// inside or near the bounds do not blow up.
    min_d2: f32,
    radius2: f32,
    w: Vec3,
    phi: f32,
    cos_theta_o: f32,
    sin_theta_o: f32,
    cos_theta_e: f32,
    two_sided: bool,
}

impl ImportanceBounds {
    /// pbrt-v4 `LightBounds::Importance`: φ · cos θ′ / d², times the bounded cosine at the
    /// receiver, with θ′ the smallest angle between the emission cone and the direction
    /// to `p`. This is the formula as pbrt-v4 writes it, one bounds at a time; sampling
    /// evaluates it two at a time with [`ImportancePair`], whose results are tested to be
    /// bit-identical to this one's.
    #[inline]
    pub fn importance(&self, p: Vec3, n: Vec3) -> f32 {
        let pc = self.centre;
        let d2_centre = p.distance_squared(pc);
        let d2 = d2_centre.max(self.min_d2);
        if d2 <= 0.0 {
            // A point light at the receiver: no direction to it, no contribution.
            return 0.0;
        }

        // cos(θa − θb) and sin(θa − θb), clamped at θa ≤ θb to angle 0.
        let cos_sub_clamped = |sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32| -> f32 {
            if cos_a > cos_b {
                1.0
            } else {
                cos_a * cos_b + sin_a * sin_b
            }
        };
        let sin_sub_clamped = |sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32| -> f32 {
            if cos_a > cos_b {
                0.0
            } else {
                sin_a * cos_b - cos_a * sin_b
            }
        };

        // Angle θw between the emission axis and the direction towards p.
        let wi = (p - pc).normalize_or_zero();
        let mut cos_theta_w = self.w.dot(wi);
        if self.two_sided {
            cos_theta_w = cos_theta_w.abs();
        }
        let sin_theta_w = safe_sqrt(1.0 - cos_theta_w * cos_theta_w);

        // θb: the angle the bounds' bounding sphere subtends from p (pbrt-v4
        // `BoundSubtendedDirections`; the whole sphere from inside it).
        let cos_theta_b = if d2_centre < self.radius2 {
            -1.0
        } else {
            safe_sqrt(1.0 - self.radius2 / d2_centre)
        };
        let sin_theta_b = safe_sqrt(1.0 - cos_theta_b * cos_theta_b);

        // θ′ = max(0, θw − θo − θb), tested against θe.
        let cos_theta_x =
            cos_sub_clamped(sin_theta_w, cos_theta_w, self.sin_theta_o, self.cos_theta_o);
        let sin_theta_x =
            sin_sub_clamped(sin_theta_w, cos_theta_w, self.sin_theta_o, self.cos_theta_o);
        let cos_theta_p = cos_sub_clamped(sin_theta_x, cos_theta_x, sin_theta_b, cos_theta_b);
        if cos_theta_p <= self.cos_theta_e {
            return 0.0;
        }

        let mut importance = self.phi * cos_theta_p / d2;
        // The bounded cosine at the receiver, max(0, θi − θb).
        if n != Vec3::ZERO {
            let cos_theta_i = wi.dot(n).abs();
            let sin_theta_i = safe_sqrt(1.0 - cos_theta_i * cos_theta_i);
            importance *= cos_sub_clamped(sin_theta_i, cos_theta_i, sin_theta_b, cos_theta_b);
        }
        if importance.is_nan() {
            return 0.0;
        }
        importance.max(0.0)
    }
}

/// Four lanes of f32 with element-wise operations written as plain loops, which LLVM turns
/// into SSE instructions; each lane performs exactly the scalar operation, in the same
/// order, so a lane's result is bit-identical to the scalar code's.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(16))]
struct Lanes([f32; 4]);

impl Lanes {
    #[inline(always)]
    fn splat(x: f32) -> Lanes {
        Lanes([x; 4])
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Lanes {
        let a = self.0;
        Lanes([f(a[0]), f(a[1]), f(a[2]), f(a[3])])
    }

    #[inline(always)]
    fn zip(self, o: Lanes, f: impl Fn(f32, f32) -> f32) -> Lanes {
        let (a, b) = (self.0, o.0);
        Lanes([f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])])
    }

    /// Lane-wise `if c { t } else { f }`, with `c` from `cond`.
    #[inline(always)]
    fn select(a: Lanes, b: Lanes, cond: impl Fn(f32, f32) -> bool, t: Lanes, f: Lanes) -> Lanes {
        let lane = |i: usize| if cond(a.0[i], b.0[i]) { t.0[i] } else { f.0[i] };
        Lanes([lane(0), lane(1), lane(2), lane(3)])
    }
}

macro_rules! lanes_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $f(self, o: Lanes) -> Lanes {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}
lanes_op!(Add, add, +);
lanes_op!(Sub, sub, -);
lanes_op!(Mul, mul, *);
lanes_op!(Div, div, /);

/// The [`ImportanceBounds`] of a light-BVH node's two children, field by field in lanes 0
/// and 1 (lanes 2 and 3 repeat lane 1), so [`ImportancePair::importance`] evaluates both
/// children with one instruction sequence: every light sample does this at each level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportancePair {
    centre: [Lanes; 3],
    min_d2: Lanes,
    radius2: Lanes,
    w: [Lanes; 3],
    phi: Lanes,
    cos_theta_o: Lanes,
    sin_theta_o: Lanes,
    cos_theta_e: Lanes,
    /// 1.0 for two-sided, 0.0 for one-sided.
    two_sided: Lanes,
}

impl ImportancePair {
    pub fn new(a: &ImportanceBounds, b: &ImportanceBounds) -> ImportancePair {
        let lanes = |f: &dyn Fn(&ImportanceBounds) -> f32| Lanes([f(a), f(b), f(b), f(b)]);
        ImportancePair {
            centre: [0, 1, 2].map(|k| lanes(&|x| x.centre[k])),
            min_d2: lanes(&|x| x.min_d2),
            radius2: lanes(&|x| x.radius2),
            w: [0, 1, 2].map(|k| lanes(&|x| x.w[k])),
            phi: lanes(&|x| x.phi),
            cos_theta_o: lanes(&|x| x.cos_theta_o),
            sin_theta_o: lanes(&|x| x.sin_theta_o),
            cos_theta_e: lanes(&|x| x.cos_theta_e),
            two_sided: lanes(&|x| if x.two_sided { 1.0 } else { 0.0 }),
        }
    }

    /// [`ImportanceBounds::importance`] of both children, bit-identical to calling it on
    /// each: the same operations, with the early returns turned into selects.
    #[inline]
    pub fn importance(&self, p: Vec3, n: Vec3) -> [f32; 2] {
        let zero = Lanes::splat(0.0);
        let one = Lanes::splat(1.0);
        let safe_sqrt = |x: Lanes| x.map(safe_sqrt);
        let dot = |a: [Lanes; 3], b: [Lanes; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        // cos(θa − θb) and sin(θa − θb), clamped at θa ≤ θb to angle 0.
        let gt = |a: f32, b: f32| a > b;
        let cos_sub_clamped = |sin_a: Lanes, cos_a: Lanes, sin_b: Lanes, cos_b: Lanes| {
            Lanes::select(cos_a, cos_b, gt, one, cos_a * cos_b + sin_a * sin_b)
        };
        let sin_sub_clamped = |sin_a: Lanes, cos_a: Lanes, sin_b: Lanes, cos_b: Lanes| {
            Lanes::select(cos_a, cos_b, gt, zero, sin_a * cos_b - cos_a * sin_b)
        };

        let d = [
            Lanes::splat(p.x) - self.centre[0],
            Lanes::splat(p.y) - self.centre[1],
            Lanes::splat(p.z) - self.centre[2],
        ];
        let d2_centre = dot(d, d);
        let d2 = d2_centre.zip(self.min_d2, f32::max);

        // wi = normalize_or_zero(p − centre), as glam computes it.
        let rcp = one / d2_centre.map(f32::sqrt);
        let valid = |r: f32, _: f32| r.is_finite() && r > 0.0;
        let wi_k = |dk: Lanes| Lanes::select(rcp, rcp, valid, dk * rcp, zero);
        let wi = [wi_k(d[0]), wi_k(d[1]), wi_k(d[2])];
        let cos_w = dot(self.w, wi);
        let cos_theta_w = Lanes::select(self.two_sided, zero, gt, cos_w.map(f32::abs), cos_w);
        let sin_theta_w = safe_sqrt(one - cos_theta_w * cos_theta_w);

        let lt = |a: f32, b: f32| a < b;
        let cos_theta_b = Lanes::select(
            d2_centre,
            self.radius2,
            lt,
            Lanes::splat(-1.0),
            safe_sqrt(one - self.radius2 / d2_centre),
        );
        let sin_theta_b = safe_sqrt(one - cos_theta_b * cos_theta_b);

        let cos_theta_x =
            cos_sub_clamped(sin_theta_w, cos_theta_w, self.sin_theta_o, self.cos_theta_o);
        let sin_theta_x =
            sin_sub_clamped(sin_theta_w, cos_theta_w, self.sin_theta_o, self.cos_theta_o);
        let cos_theta_p = cos_sub_clamped(sin_theta_x, cos_theta_x, sin_theta_b, cos_theta_b);

        let mut importance = self.phi * cos_theta_p / d2;
        if n != Vec3::ZERO {
            let nl = [Lanes::splat(n.x), Lanes::splat(n.y), Lanes::splat(n.z)];
            let cos_theta_i = dot(wi, nl).map(f32::abs);
            let sin_theta_i = safe_sqrt(one - cos_theta_i * cos_theta_i);
            importance =
                importance * cos_sub_clamped(sin_theta_i, cos_theta_i, sin_theta_b, cos_theta_b);
        }
        let le = |a: f32, b: f32| a <= b;
        importance = Lanes::select(cos_theta_p, self.cos_theta_e, le, zero, importance);
        importance = Lanes::select(d2, zero, le, zero, importance);
        let out = importance.map(|x| if x.is_nan() { 0.0 } else { x.max(0.0) });
        [out.0[0], out.0[1]]
    }
}

impl ImportancePair {
    /// [`ImportancePair::importance`] for eight receivers (`p[k]`, `n[k]`) at once, in the
    /// f32 lanes of AVX registers: the lanes are the receivers, each child's bounds are
    /// broadcast, and every lane performs the operations of `importance` in the same order,
    /// so each result is bit-identical to it (tested). Every light sample evaluates the
    /// root's pair; the eight chains of square roots and divisions share their latency.
    /// The receivers are passed by reference and read in place: copied into arrays first,
    /// their 12-byte vectors were written by two narrow stores each and read back by wider
    /// loads, which waited for the stores to reach the cache.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    pub unsafe fn importance8(&self, p: [&Vec3; 8], n: [&Vec3; 8]) -> [[f32; 2]; 8] {
        use crate::math::lanes::f32x8::*;
        use crate::math::lanes::gather8_vec3;
        use std::arch::x86_64::__m256;
        type V = V3;
        let (zero, one) = (splat(0.0), splat(1.0));
        // safe_sqrt: x.max(0.0).sqrt(); `maxps` returns its second operand (0) for NaN.
        let safe_sqrt = |x: __m256| sqrt(max(x, zero));
        let cos_sub_clamped = |sin_a: __m256, cos_a: __m256, sin_b: __m256, cos_b: __m256| {
            select(
                gt(cos_a, cos_b),
                one,
                add(mul(cos_a, cos_b), mul(sin_a, sin_b)),
            )
        };
        let sin_sub_clamped = |sin_a: __m256, cos_a: __m256, sin_b: __m256, cos_b: __m256| {
            select(
                gt(cos_a, cos_b),
                zero,
                sub(mul(sin_a, cos_b), mul(cos_a, sin_b)),
            )
        };
        let pl: V = gather8_vec3!(|k| p[k]);
        let nl: V = gather8_vec3!(|k| n[k]);
        let has_n = not(and(and(eq(nl[0], zero), eq(nl[1], zero)), eq(nl[2], zero)));
        let mut out = [[0.0f32; 2]; 8];
        for child in 0..2 {
            let b = |l: Lanes| splat(l.0[child]);
            let d: V = [
                sub(pl[0], b(self.centre[0])),
                sub(pl[1], b(self.centre[1])),
                sub(pl[2], b(self.centre[2])),
            ];
            let d2_centre = dot(d, d);
            // f32::max(d2_centre, min_d2): `maxps` returns min_d2 for a NaN distance.
            let d2 = max(d2_centre, b(self.min_d2));
            let rcp = div(one, sqrt(d2_centre));
            let valid = and(lt(abs(rcp), splat(f32::INFINITY)), gt(rcp, zero));
            let wi: V = [
                and(mul(d[0], rcp), valid),
                and(mul(d[1], rcp), valid),
                and(mul(d[2], rcp), valid),
            ];
            let w: V = [b(self.w[0]), b(self.w[1]), b(self.w[2])];
            let cos_w = dot(w, wi);
            let cos_theta_w = if self.two_sided.0[child] > 0.0 {
                abs(cos_w)
            } else {
                cos_w
            };
            let sin_theta_w = safe_sqrt(sub(one, mul(cos_theta_w, cos_theta_w)));
            let radius2 = b(self.radius2);
            let cos_theta_b = select(
                lt(d2_centre, radius2),
                splat(-1.0),
                safe_sqrt(sub(one, div(radius2, d2_centre))),
            );
            let sin_theta_b = safe_sqrt(sub(one, mul(cos_theta_b, cos_theta_b)));
            let (sin_o, cos_o) = (b(self.sin_theta_o), b(self.cos_theta_o));
            let cos_theta_x = cos_sub_clamped(sin_theta_w, cos_theta_w, sin_o, cos_o);
            let sin_theta_x = sin_sub_clamped(sin_theta_w, cos_theta_w, sin_o, cos_o);
            let cos_theta_p = cos_sub_clamped(sin_theta_x, cos_theta_x, sin_theta_b, cos_theta_b);
            let mut importance = div(mul(b(self.phi), cos_theta_p), d2);
            let cos_theta_i = abs(dot(wi, nl));
            let sin_theta_i = safe_sqrt(sub(one, mul(cos_theta_i, cos_theta_i)));
            let at_receiver = cos_sub_clamped(sin_theta_i, cos_theta_i, sin_theta_b, cos_theta_b);
            importance = select(has_n, mul(importance, at_receiver), importance);
            importance = select(le(cos_theta_p, b(self.cos_theta_e)), zero, importance);
            importance = select(le(d2, zero), zero, importance);
            // NaN → 0, then max(x, 0).
            let importance = max(importance, zero);
            let lanes = store(importance);
            for (o, x) in out.iter_mut().zip(lanes) {
                o[child] = x;
            }
        }
        out
    }
}

/// The emission bounds of `light` (pbrt-v4 `Light::Bounds()`), or `None` for lights at
/// infinity (distant, infinite), which the BVH light sampler handles separately.
pub fn light_bounds(light: &Light, shapes: &Shapes) -> Option<LightBounds> {
    match light {
        Light::Point(l) => Some(LightBounds::new(
            Aabb::from_point(l.p),
            Vec3::Z,
            4.0 * PI * l.i.max_component(),
            -1.0, // cos π: all directions
            0.0,  // cos π/2
            false,
        )),
        Light::Spot(l) => {
            // pbrt-v4 bounds the power as if the spot were isotropic: the cone is accounted
            // for by θo/θe in the importance, so two spots differing only in their cones
            // are equally likely where both shine.
            let phi = 4.0 * PI * l.i.max_component();
            let mut cos_theta_e =
                (safe_acos(l.cos_falloff_end) - safe_acos(l.cos_falloff_start)).cos();
            // pbrt-v4's slop for round-off in cos θ′ when the falloff region is tiny.
            if cos_theta_e == 1.0 && l.cos_falloff_end != l.cos_falloff_start {
                cos_theta_e = 0.999;
            }
            Some(LightBounds::new(
                Aabb::from_point(l.p),
                l.axis,
                phi,
                l.cos_falloff_start,
                cos_theta_e,
                false,
            ))
        }
        Light::DiffuseArea(l) => {
            let (bounds, nb) = shape_bounds(l.shape, shapes);
            // pbrt-v4 `DiffuseAreaLight::Bounds`: the largest component of L, or an image's
            // average over texels and channels.
            let l_bound = match &l.image {
                None => l.l.max_component(),
                Some(_) => l.average_l().average(),
            };
            let phi = l_bound * (if l.two_sided { 2.0 } else { 1.0 }) * l.area(shapes) * PI;
            Some(LightBounds::new(
                bounds,
                nb.w,
                phi,
                nb.cos_theta,
                0.0, // cos π/2: diffuse emission over the hemisphere
                l.two_sided,
            ))
        }
        // Lights at infinity: distant, and the infinite (environment) lights.
        _ => None,
    }
}

/// World bounds and normal bounds (pbrt-v4 `Shape::NormalBounds`) of an emitting shape, with
/// normals oriented as the shapes' interactions orient them (the side `DiffuseAreaLight::l`
/// emits from).
fn shape_bounds(shape: AreaShape, shapes: &Shapes) -> (Aabb, DirectionCone) {
    match shape {
        AreaShape::Triangle { mesh, tri } => {
            let m = &shapes.meshes[mesh as usize];
            let p = m.vertices(tri);
            // The geometric normal as `Mesh` orients it: cross(p0 − p2, p1 − p2), flipped
            // for reverse orientation, or turned towards the vertex normals' side.
            let mut n = (p[0] - p[2]).cross(p[1] - p[2]).normalize_or_zero();
            if m.normals.is_empty() {
                if m.flip_normals {
                    n = -n;
                }
            } else {
                let i = 3 * tri as usize;
                let ns = m.normals[m.indices[i] as usize]
                    + m.normals[m.indices[i + 1] as usize]
                    + m.normals[m.indices[i + 2] as usize];
                if m.flip_normals {
                    n = -n;
                }
                if n.dot(ns) < 0.0 {
                    n = -n;
                }
            }
            let nb = if n == Vec3::ZERO {
                DirectionCone::entire_sphere()
            } else {
                DirectionCone::from_dir(n)
            };
            (m.triangle_bounds(tri), nb)
        }
        AreaShape::Disk(i) => {
            let d = &shapes.disks[i as usize];
            let mut n = d.world_from_object.normal(Vec3::Z).normalize_or_zero();
            if d.flip_normal {
                n = -n;
            }
            let nb = if n == Vec3::ZERO {
                DirectionCone::entire_sphere()
            } else {
                DirectionCone::from_dir(n)
            };
            (d.bounds(), nb)
        }
        AreaShape::Bilinear { mesh, patch } => {
            // pbrt-v4 `BilinearPatch::NormalBounds`: the corner normals' cone (the normal of
            // a planar patch is constant; a curved one gets the cone of its corners').
            let m = &shapes.bilinear_meshes[mesh as usize];
            let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
            let mut cone: Option<DirectionCone> = None;
            for (u, v) in corners {
                let n = m.normal_at(patch, glam::Vec2::new(u, v));
                if n == Vec3::ZERO {
                    continue;
                }
                let c = DirectionCone::from_dir(n);
                cone = Some(match cone {
                    None => c,
                    Some(k) => k.union(&c),
                });
            }
            (
                m.bounds(patch),
                cone.unwrap_or_else(DirectionCone::entire_sphere),
            )
        }
        AreaShape::Sphere(i) => (
            shapes.spheres[i as usize].bounds(),
            DirectionCone::entire_sphere(),
        ),
        AreaShape::Cylinder(i) => (
            shapes.cylinders[i as usize].bounds(),
            DirectionCone::entire_sphere(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cone_union_contains_both() {
        let a = DirectionCone::from_dir(Vec3::X);
        let b = DirectionCone::from_dir(Vec3::Y);
        let u = a.union(&b);
        assert!((u.cos_theta - (PI / 4.0).cos()).abs() < 1e-5);
        assert!(u.w.dot(Vec3::X) >= u.cos_theta - 1e-5);
        assert!(u.w.dot(Vec3::Y) >= u.cos_theta - 1e-5);
        assert!((u.w - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-5);
        // Opposite directions: the whole sphere.
        let o = a.union(&DirectionCone::from_dir(-Vec3::X));
        assert_eq!(o.cos_theta, -1.0);
        // Contained cones.
        let wide = DirectionCone {
            w: Vec3::Z,
            cos_theta: 0.0,
        };
        assert_eq!(
            wide.union(&DirectionCone::from_dir(Vec3::new(0.1, 0.0, 1.0))),
            wide
        );
        assert_eq!(DirectionCone::EMPTY.union(&a), a);
    }

    #[test]
    fn importance_of_a_one_sided_emitter_is_zero_behind_it() {
        let lb = LightBounds::new(
            Aabb::new(Vec3::new(-0.1, -0.1, 0.0), Vec3::new(0.1, 0.1, 0.0)),
            Vec3::Z,
            1.0,
            1.0,
            0.0,
            false,
        );
        assert!(lb.importance(Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO) > 0.0);
        assert_eq!(lb.importance(Vec3::new(0.0, 0.0, -2.0), Vec3::ZERO), 0.0);
        let two = LightBounds {
            two_sided: true,
            ..lb
        };
        assert!(two.importance(Vec3::new(0.0, 0.0, -2.0), Vec3::ZERO) > 0.0);
        // A receiver facing away sideways still gets its bounded cosine.
        let side = lb.importance(Vec3::new(0.0, 0.0, 2.0), Vec3::X);
        assert!(side >= 0.0 && side < lb.importance(Vec3::new(0.0, 0.0, 2.0), Vec3::Z));
    }

    #[test]
    fn union_sums_power_and_bounds() {
        let a = LightBounds::new(Aabb::from_point(Vec3::ZERO), Vec3::X, 1.0, 1.0, 0.0, false);
        let b = LightBounds::new(Aabb::from_point(Vec3::ONE), Vec3::Y, 2.0, 1.0, 0.0, true);
        let u = a.union(&b);
        assert_eq!(u.phi, 3.0);
        assert_eq!(u.bounds, Aabb::new(Vec3::ZERO, Vec3::ONE));
        assert!(u.two_sided);
        assert_eq!(LightBounds::default().union(&a), a);
    }

    /// Random bounds for the importance tests, from uniform numbers `f(lo, hi)`: boxes
    /// around points in [-2, 2]³, every eighth a point light (a degenerate box), random
    /// axes, cones and sidedness.
    fn random_bounds(f: &mut dyn FnMut(f32, f32) -> f32, i: usize) -> ImportanceBounds {
        let c = Vec3::new(f(-2.0, 2.0), f(-2.0, 2.0), f(-2.0, 2.0));
        let e = if i.is_multiple_of(8) {
            Vec3::ZERO
        } else {
            Vec3::new(f(0.0, 1.0), f(0.0, 1.0), f(0.0, 1.0))
        };
        let w = Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), f(-1.0, 1.0));
        LightBounds::new(
            Aabb::new(c - e, c + e),
            w,
            f(0.0, 10.0),
            f(-1.0, 1.0),
            f(-1.0, 1.0),
            f(0.0, 1.0) < 0.5,
        )
        .importance_bounds()
    }

    /// The paired evaluation must pick exactly what the scalar one would, or light
    /// sampling's pmf would no longer match its choices: compare bits over random bounds,
    /// points inside and outside them, point lights, both sidednesses, and receivers with
    /// and without a normal.
    #[test]
    fn paired_importance_is_bit_identical_to_scalar() {
        let mut rng = crate::math::XorShift64Star(0x5eed_1234_abcd_0001);
        let mut f = |lo: f32, hi: f32| lo + (hi - lo) * rng.next_f32();
        let mut cases = 0;
        let mut nonzero = 0;
        for i in 0..4000 {
            let (a, b) = (random_bounds(&mut f, i), random_bounds(&mut f, i));
            let p = Vec3::new(f(-3.0, 3.0), f(-3.0, 3.0), f(-3.0, 3.0));
            let n = match i % 3 {
                0 => Vec3::ZERO,
                _ => Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), f(-1.0, 1.0)).normalize_or(Vec3::Z),
            };
            let pair = ImportancePair::new(&a, &b).importance(p, n);
            let scalar = [a.importance(p, n), b.importance(p, n)];
            assert_eq!(pair.map(f32::to_bits), scalar.map(f32::to_bits), "case {i}");
            // The receiver at a point light's position: no direction, no importance.
            let at = ImportancePair::new(&a, &a).importance(a.centre, n);
            assert_eq!(at[0].to_bits(), a.importance(a.centre, n).to_bits());
            cases += 1;
            nonzero += scalar.iter().filter(|&&x| x > 0.0).count();
        }
        // The cases exercise both outcomes, not only zeros.
        assert!(
            nonzero > cases / 2 && nonzero < 2 * cases,
            "{nonzero} of {cases}"
        );
    }

    /// Eight receivers in AVX lanes must weigh both children exactly as the pair does one
    /// receiver at a time: the same random bounds as above, receivers inside and outside
    /// them, at a point light, with and without normals.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn eight_receiver_importance_is_the_pairs_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx") {
            eprintln!("no AVX: the lanes are not used on this CPU");
            return;
        }
        let mut rng = crate::math::XorShift64Star(0x5eed_1234_abcd_0002);
        let mut f = |lo: f32, hi: f32| lo + (hi - lo) * rng.next_f32();
        let (mut lanes, mut nonzero) = (0, 0);
        for i in 0..4000 {
            let (a, b) = (random_bounds(&mut f, i), random_bounds(&mut f, i));
            let pair = ImportancePair::new(&a, &b);
            let p: [Vec3; 8] = std::array::from_fn(|k| match k {
                0 => a.centre,
                _ => Vec3::new(f(-3.0, 3.0), f(-3.0, 3.0), f(-3.0, 3.0)),
            });
            let n: [Vec3; 8] = std::array::from_fn(|k| match (i + k) % 3 {
                0 => Vec3::ZERO,
                _ => Vec3::new(f(-1.0, 1.0), f(-1.0, 1.0), f(-1.0, 1.0)).normalize_or(Vec3::Z),
            });
            // SAFETY: AVX is available.
            let (pr, nr) = (
                std::array::from_fn(|k| &p[k]),
                std::array::from_fn(|k| &n[k]),
            );
            let eight = unsafe { pair.importance8(pr, nr) };
            for k in 0..8 {
                let one = pair.importance(p[k], n[k]);
                assert_eq!(
                    eight[k].map(f32::to_bits),
                    one.map(f32::to_bits),
                    "case {i} lane {k}"
                );
                lanes += 1;
                nonzero += one.iter().filter(|&&x| x > 0.0).count();
            }
        }
        assert!(
            nonzero > lanes / 2 && nonzero < 2 * lanes,
            "{nonzero} of {lanes}"
        );
    }
}
