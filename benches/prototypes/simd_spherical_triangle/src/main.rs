//! Prototype for issue 5 (benchmarking only, not part of glint's build): spherical-triangle
//! light sampling (Arvo 1995; glint's `math::sampling::SphericalTriangle`, pbrt-v4's
//! `SampleSphericalTriangle`) for several receivers at once, in f32x8 and f64x4 lanes (the
//! `wide` crate), against the scalar f64 code glint runs today (called from the glint crate). Prints ns per sample of each
//! and the lanes' error against the scalar version. Run with
//! `RUSTFLAGS="-C target-cpu=native" cargo run --release` in this folder.
use glint::glam::{Vec2, Vec3};
use glint::math::rng::XorShift64Star;
use glint::math::sampling::sample_spherical_triangle as scalar_sample;
use std::time::Instant;
use wide::{f32x8, f64x4, CmpEq, CmpGt};

trait RecipExact {
    fn recip_exact(self) -> Self;
}
macro_rules! lanes {
    ($T:ident, $S:ident, $V:ident, $name:ident) => {
        #[derive(Clone, Copy)]
        struct $V {
            x: $T,
            y: $T,
            z: $T,
        }
        impl $V {
            #[inline(always)]
            fn splat(v: Vec3) -> $V {
                $V {
                    x: $T::splat(v.x as $S),
                    y: $T::splat(v.y as $S),
                    z: $T::splat(v.z as $S),
                }
            }
            #[inline(always)]
            fn sub(self, o: $V) -> $V {
                $V {
                    x: self.x - o.x,
                    y: self.y - o.y,
                    z: self.z - o.z,
                }
            }
            #[inline(always)]
            fn add(self, o: $V) -> $V {
                $V {
                    x: self.x + o.x,
                    y: self.y + o.y,
                    z: self.z + o.z,
                }
            }
            #[inline(always)]
            fn scale(self, s: $T) -> $V {
                $V {
                    x: self.x * s,
                    y: self.y * s,
                    z: self.z * s,
                }
            }
            #[inline(always)]
            fn dot(self, o: $V) -> $T {
                self.x.mul_add(o.x, self.y.mul_add(o.y, self.z * o.z))
            }
            #[inline(always)]
            fn cross(self, o: $V) -> $V {
                $V {
                    x: self.y * o.z - self.z * o.y,
                    y: self.z * o.x - self.x * o.z,
                    z: self.x * o.y - self.y * o.x,
                }
            }
            #[inline(always)]
            fn normalize(self) -> $V {
                self.scale(self.dot(self).sqrt().recip_exact())
            }
        }
        impl RecipExact for $T {
            #[inline(always)]
            fn recip_exact(self) -> Self {
                $T::ONE / self
            }
        }

        /// Returns barycentrics b1, b2 and pdf per lane (pdf 0 where sampling fails).
        #[inline(never)]
        fn $name(v: [Vec3; 3], p: $V, ux: $T, uy: $T) -> ($T, $T, $T) {
            let zero = $T::ZERO;
            let one = $T::ONE;
            let a = $V::splat(v[0]).sub(p).normalize();
            let b = $V::splat(v[1]).sub(p).normalize();
            let c = $V::splat(v[2]).sub(p).normalize();
            let (ab, ac, bc) = (a.dot(b), a.dot(c), b.dot(c));
            let triple = a.dot(b.cross(c));
            let area = (triple.atan2(one + ab + ac + bc) * $T::splat(2.0)).abs();
            let (n_ab, n_ac) = (a.cross(b), a.cross(c));
            let len = (n_ab.dot(n_ab) * n_ac.dot(n_ac)).sqrt();
            let inv_len = one / len;
            let sin_alpha = triple.abs() * inv_len;
            let cos_alpha = n_ab.dot(n_ac) * inv_len;
            let pdf = one / area;
            let (s, co) = (ux * area).sin_cos();
            let (sin_ap, cos_ap) = (-s, -co);
            let sin_phi = -sin_ap * cos_alpha + cos_ap * sin_alpha;
            let cos_phi = -cos_ap * cos_alpha - sin_ap * sin_alpha;
            let k1 = cos_phi - cos_alpha;
            let k2 = sin_phi + sin_alpha * ab;
            let cos_bp = ((k2 * cos_phi - k1 * sin_phi) * cos_alpha - k2)
                / ((k2 * sin_phi + k1 * cos_phi) * sin_alpha);
            // Lanes where the formula gave NaN (degenerate configurations) fail, as in the scalar code.
            let finite = cos_bp.cmp_eq(cos_bp);
            let cos_bp = cos_bp.max(-one).min(one);
            let sin_bp = (one - cos_bp * cos_bp).max(zero).sqrt();
            let gs = |v: $V, w: $V| v.sub(w.scale(v.dot(w)));
            let cp = a.scale(cos_bp).add(gs(c, a).normalize().scale(sin_bp));
            let cos_t = one - uy * (one - cp.dot(b));
            let sin_t = (one - cos_t * cos_t).max(zero).sqrt();
            let w = b.scale(cos_t).add(gs(cp, b).normalize().scale(sin_t));
            let (v0, v1, v2) = ($V::splat(v[0]), $V::splat(v[1]), $V::splat(v[2]));
            let (e1, e2) = (v1.sub(v0), v2.sub(v0));
            let s1 = w.cross(e2);
            let inv_div = one / s1.dot(e1);
            let sv = p.sub(v0);
            let b1 = (sv.dot(s1) * inv_div).max(zero).min(one);
            let b2 = (w.dot(sv.cross(e1)) * inv_div).max(zero).min(one);
            let sum = b1 + b2;
            let over = sum.cmp_gt(one);
            let b1 = over.blend(b1 / sum, b1);
            let b2 = over.blend(b2 / sum, b2);
            let ok = area.cmp_gt(zero) & len.cmp_gt(zero) & finite;
            (b1, b2, ok.blend(pdf, zero))
        }
    };
}
lanes!(f32x8, f32, V8, simd_sample);
lanes!(f64x4, f64, V4, simd_sample4);
fn main() {
    // The cornell-256 light's first triangle, receivers inside the box below it.
    let v = [
        Vec3::new(-0.24, 1.98, -0.22),
        Vec3::new(0.23, 1.98, -0.22),
        Vec3::new(0.23, 1.98, 0.16),
    ];
    let n = 1 << 20;
    let mut rng = XorShift64Star(7);
    let ps: Vec<Vec3> = (0..n)
        .map(|_| {
            Vec3::new(
                2.0 * rng.next_f32() - 1.0,
                1.9 * rng.next_f32(),
                2.0 * rng.next_f32() - 1.0,
            )
        })
        .collect();
    let us: Vec<Vec2> = (0..n)
        .map(|_| Vec2::new(rng.next_f32(), rng.next_f32()))
        .collect();
    let point = |b1: f32, b2: f32| v[0] * (1.0 - b1 - b2) + v[1] * b1 + v[2] * b2;
    // Receivers i..i+8 (i..i+4) and their u, as lanes.
    let lanes8 = |i: usize| {
        let f =
            |g: &dyn Fn(usize) -> f32| f32x8::from(std::array::from_fn::<f32, 8, _>(|k| g(i + k)));
        let p = V8 {
            x: f(&|j| ps[j].x),
            y: f(&|j| ps[j].y),
            z: f(&|j| ps[j].z),
        };
        (p, f(&|j| us[j].x), f(&|j| us[j].y))
    };
    let lanes4 = |i: usize| {
        let f = |g: &dyn Fn(usize) -> f32| {
            f64x4::from(std::array::from_fn::<f64, 4, _>(|k| g(i + k) as f64))
        };
        let p = V4 {
            x: f(&|j| ps[j].x),
            y: f(&|j| ps[j].y),
            z: f(&|j| ps[j].z),
        };
        (p, f(&|j| us[j].x), f(&|j| us[j].y))
    };

    let mut best_s = f64::MAX;
    let mut best_v = f64::MAX;
    let mut best_4 = f64::MAX;
    let mut sink = 0.0f32;
    for _ in 0..7 {
        let t = Instant::now();
        for i in 0..n {
            if let Some((b, pdf)) = scalar_sample(v, ps[i], us[i]) {
                sink += b[1] + pdf;
            }
        }
        best_s = best_s.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        for i in (0..n).step_by(8) {
            let (p, ux, uy) = lanes8(i);
            let (b1, _b2, pdf) = simd_sample(v, p, ux, uy);
            sink += b1.reduce_add() + pdf.reduce_add();
        }
        best_v = best_v.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        for i in (0..n).step_by(4) {
            let (p, ux, uy) = lanes4(i);
            let (b1, _b2, pdf) = simd_sample4(v, p, ux, uy);
            sink += (b1.reduce_add() + pdf.reduce_add()) as f32;
        }
        best_4 = best_4.min(t.elapsed().as_secs_f64());
    }
    println!(
        "scalar f64: {:.1} ns/sample; f32x8: {:.1} ns/sample; {:.2}x  (sink {sink})",
        best_s / n as f64 * 1e9,
        best_v / n as f64 * 1e9,
        best_s / best_v
    );
    println!(
        "f64x4: {:.1} ns/sample; {:.2}x",
        best_4 / n as f64 * 1e9,
        best_s / best_4
    );
    // Accuracy: sampled points against the f64 version, in units of the triangle's size.
    let size = (v[1] - v[0]).length();
    let (mut max_err, mut sum_err, mut pdf_err, mut cnt) = (0.0f32, 0.0f64, 0.0f32, 0usize);
    let mut errs: Vec<f32> = Vec::new();
    for i in (0..n).step_by(8) {
        let (p, ux, uy) = lanes8(i);
        let (b1, b2, pdf) = simd_sample(v, p, ux, uy);
        let (b1, b2, pdf) = (b1.to_array(), b2.to_array(), pdf.to_array());
        for k in 0..8 {
            if let Some((b, pd)) = scalar_sample(v, ps[i + k], us[i + k]) {
                let e = (point(b1[k], b2[k]) - point(b[1], b[2])).length() / size;
                max_err = max_err.max(e);
                sum_err += e as f64;
                errs.push(e);
                pdf_err = pdf_err.max((pdf[k] / pd - 1.0).abs());
                cnt += 1;
            }
        }
    }
    println!(
        "point error / triangle size: max {max_err:.2e}, mean {:.2e}; pdf relative error max {pdf_err:.2e} ({cnt} samples)",
        sum_err / cnt as f64
    );
    errs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let q = |f: f64| errs[((errs.len() - 1) as f64 * f) as usize];
    println!(
        "f32x8 error percentiles: 50% {:.1e} 99% {:.1e} 99.9% {:.1e} 99.99% {:.1e}; > 1e-3: {}",
        q(0.5),
        q(0.99),
        q(0.999),
        q(0.9999),
        errs.iter().filter(|&&e| e > 1e-3).count()
    );
    // f64x4 accuracy
    let mut max4 = 0.0f64;
    for i in (0..n).step_by(4) {
        let (p, ux, uy) = lanes4(i);
        let (b1, b2, _) = simd_sample4(v, p, ux, uy);
        let (b1, b2) = (b1.to_array(), b2.to_array());
        for k in 0..4 {
            if let Some((b, _)) = scalar_sample(v, ps[i + k], us[i + k]) {
                let e = (point(b1[k] as f32, b2[k] as f32) - point(b[1], b[2])).length() / size;
                max4 = max4.max(e as f64);
            }
        }
    }
    println!("f64x4 point error max {max4:.1e}");
}
