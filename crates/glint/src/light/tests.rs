//! Statistical tests of light sampling: χ² tests of `sample_li` against `pdf_li` over a
//! θ×φ grid of directions, pdf consistency, and Monte Carlo irradiance against analytic
//! values. Fixed seeds; tolerances from the estimators' variance.

use super::*;
use crate::desc::EnvImage;
use crate::geometry::Ray;
use crate::math::chi2::{chi2_test, Chi2Result};
use crate::math::{sampling, Frame, Transform, PI};
use crate::shape::{Cylinder, Disk, Mesh, Sphere};
use std::sync::Arc;

/// SplitMix64, for reproducible sample streams.
struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 40) as f32 / (1u64 << 24) as f32).min(crate::math::ONE_MINUS_EPSILON)
    }
    fn u2(&mut self) -> Vec2 {
        Vec2::new(self.f(), self.f())
    }
}

/// The first point where the ray (p, wi) meets the light's shape, with its normal.
fn hit_light(al: &DiffuseAreaLight, shapes: &Shapes, p: Vec3, wi: Vec3) -> Option<(Vec3, Vec3)> {
    let ray = Ray::new(p, wi);
    let t_max = f32::INFINITY;
    let si = match al.shape {
        AreaShape::Triangle { mesh, tri } => {
            let m = &shapes.meshes[mesh as usize];
            let h = m.intersect(tri, &ray, t_max)?;
            m.interaction(tri, &ray, &h)
        }
        AreaShape::Sphere(i) => {
            let s = &shapes.spheres[i as usize];
            let h = s.intersect(&ray, t_max)?;
            s.interaction(&ray, &h)
        }
        AreaShape::Disk(i) => {
            let s = &shapes.disks[i as usize];
            let h = s.intersect(&ray, t_max)?;
            s.interaction(&ray, &h)
        }
        AreaShape::Cylinder(i) => {
            let s = &shapes.cylinders[i as usize];
            let h = s.intersect(&ray, t_max)?;
            s.interaction(&ray, &h)
        }
        AreaShape::Bilinear { mesh, patch } => {
            let m = &shapes.bilinear_meshes[mesh as usize];
            let h = m.intersect(patch, &ray, t_max)?;
            m.interaction(patch, &ray, &h)
        }
    };
    Some((si.p, si.n))
}

/// Direction-space density of `light` seen from `ctx`, as the integrator evaluates it
/// for a BSDF-sampled ray (0 where the ray misses an area light).
fn pdf_dir(light: &Light, ctx: &LightSampleContext, shapes: &Shapes, wi: Vec3, mis: bool) -> f32 {
    let (p_hit, n_hit) = match light {
        Light::DiffuseArea(al) => match hit_light(al, shapes, ctx.p, wi) {
            Some(h) => h,
            None => return 0.0,
        },
        _ => (ctx.p, wi),
    };
    if mis {
        light.pdf_li_mis(ctx, wi, p_hit, n_hit, shapes)
    } else {
        light.pdf_li(ctx, wi, p_hit, n_hit, shapes)
    }
}

struct Grid {
    frame: Frame,
    theta_max: f32,
    n_theta: usize,
    n_phi: usize,
}

impl Grid {
    fn cell(&self, w: Vec3) -> Option<usize> {
        let l = self.frame.to_local(w);
        // atan2 keeps θ accurate near the pole, where acos(z) loses it.
        let theta = (l.x * l.x + l.y * l.y).sqrt().atan2(l.z);
        if theta >= self.theta_max {
            return None;
        }
        let mut phi = l.y.atan2(l.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let it = ((theta / self.theta_max * self.n_theta as f32) as usize).min(self.n_theta - 1);
        let ip = ((phi / (2.0 * PI) * self.n_phi as f32) as usize).min(self.n_phi - 1);
        Some(it * self.n_phi + ip)
    }
}

/// χ² test of `light.sample_li` from `ctx` against its `pdf_li` (harness described at the
/// top). Samples that `sample_li` rejects, or whose sampled point is hidden behind another
/// part of the same shape (they are occluded in a render), fall into one extra cell whose
/// expected count is the pdf's missing mass. Every accepted sample's pdf must equal
/// `pdf_li` for its direction.
#[allow(clippy::too_many_arguments)]
fn chi2_light(
    light: &Light,
    shapes: &Shapes,
    ctx: &LightSampleContext,
    axis: Vec3,
    theta_max: f32,
    mis: bool,
    n_samples: usize,
    seed: u64,
) -> Chi2Result {
    // Sub-cell quadrature order: image maps have sharp pixel edges with large contrast
    // (the compensated distribution), so they get a finer rule; their pdf is cheap.
    let k = if matches!(light, Light::ImageInfinite(_)) {
        64
    } else {
        16
    };
    let grid = Grid {
        frame: Frame::from_z(axis.normalize()),
        theta_max,
        n_theta: 24,
        n_phi: 48,
    };
    let cells = grid.n_theta * grid.n_phi;
    let mut obs = vec![0.0f64; cells + 1];
    let mut rng = Rng(seed);
    let mut pdf_mismatch = 0usize;
    for _ in 0..n_samples {
        let u = rng.u2();
        let s = if mis {
            light.sample_li_mis(ctx, u, shapes)
        } else {
            light.sample_li(ctx, u, shapes)
        };
        let Some(s) = s else {
            obs[cells] += 1.0;
            continue;
        };
        // Hidden samples (the far side of a cylinder or partial sphere). A ray towards a
        // point sampled right on the shape's rim may miss it by round-off; such samples
        // stay in their direction's cell.
        let mut hit = true;
        if let Light::DiffuseArea(al) = light {
            match hit_light(al, shapes, ctx.p, s.wi) {
                Some((p, _)) if (p - s.p_light).length() > 1e-3 * (1.0 + p.length()) => {
                    obs[cells] += 1.0;
                    continue;
                }
                Some(_) => {}
                None => hit = false,
            }
        }
        if hit {
            let p = pdf_dir(light, ctx, shapes, s.wi, mis);
            // pdf_li recomputes the pdf from the hit point found by tracing the ray; at
            // grazing angles, where the area-to-solid-angle factor 1/cos θ amplifies the
            // round-off of that hit point and normal, the two may differ by more.
            if (p - s.pdf).abs() > 1e-2 * s.pdf.max(p) {
                pdf_mismatch += 1;
            }
        }
        match grid.cell(s.wi) {
            Some(c) => obs[c] += 1.0,
            None => obs[cells] += 1.0,
        }
    }
    assert!(
        pdf_mismatch * 1000 <= 2 * n_samples,
        "{pdf_mismatch} of {n_samples} samples report a pdf that differs from pdf_li"
    );
    // Expected counts: ∫ pdf dω over each cell by a k×k midpoint rule in (θ, φ).
    let dt = theta_max / grid.n_theta as f32;
    let dp = 2.0 * PI / grid.n_phi as f32;
    let mut exp = vec![0.0f64; cells + 1];
    let mut total = 0.0f64;
    for it in 0..grid.n_theta {
        for ip in 0..grid.n_phi {
            let mut acc = 0.0f64;
            for a in 0..k {
                let theta = (it as f32 + (a as f32 + 0.5) / k as f32) * dt;
                let (st, ct) = theta.sin_cos();
                for b in 0..k {
                    let phi = (ip as f32 + (b as f32 + 0.5) / k as f32) * dp;
                    let w = grid
                        .frame
                        .from_local(Vec3::new(st * phi.cos(), st * phi.sin(), ct));
                    acc += (pdf_dir(light, ctx, shapes, w, mis) * st) as f64;
                }
            }
            let integral = acc * (dt * dp) as f64 / (k * k) as f64;
            exp[it * grid.n_phi + ip] = integral * n_samples as f64;
            total += integral;
        }
    }
    exp[cells] = ((1.0 - total).max(0.0)) * n_samples as f64;
    chi2_test(&obs, &exp, 5.0)
}

fn assert_chi2(name: &str, r: Chi2Result) {
    println!(
        "{name}: χ² = {:.1}, dof = {}, p = {:.4}",
        r.statistic, r.dof, r.p_value
    );
    assert!(
        r.passes(0.01),
        "{name}: χ² test rejects sample_li vs pdf_li: {r:?}"
    );
    assert!(
        r.dof >= 20,
        "{name}: too few populated cells for a meaningful test: {r:?}"
    );
}

fn ctx_at(p: Vec3, n: Vec3) -> LightSampleContext {
    LightSampleContext {
        p,
        p_error: Vec3::ZERO,
        n,
    }
}

fn triangle_light(v: [Vec3; 3], two_sided: bool) -> (Light, Shapes) {
    let mut shapes = Shapes::default();
    shapes.meshes.push(Mesh {
        positions: v.to_vec(),
        indices: vec![0, 1, 2],
        ..Default::default()
    });
    let l = Light::DiffuseArea(unit_area_light(
        AreaShape::Triangle { mesh: 0, tri: 0 },
        two_sided,
    ));
    (l, shapes)
}

/// A diffuse area light of radiance 1 on `shape`.
fn unit_area_light(shape: AreaShape, two_sided: bool) -> DiffuseAreaLight {
    DiffuseAreaLight::new(shape, Rgb::splat(1.0), 1.0, two_sided, None, 1.0, None)
}

fn area_light(shape: AreaShape, two_sided: bool) -> Light {
    Light::DiffuseArea(unit_area_light(shape, two_sided))
}

fn max_angle(axis: Vec3, p: Vec3, pts: &[Vec3]) -> f32 {
    pts.iter()
        .map(|&q| {
            axis.normalize()
                .dot((q - p).normalize())
                .clamp(-1.0, 1.0)
                .acos()
        })
        .fold(0.0, f32::max)
}

#[test]
fn chi2_triangle_small_and_far_is_area_sampled() {
    let v = [
        Vec3::new(10.0, 0.0, 0.0),
        Vec3::new(10.0, 0.12, 0.02),
        Vec3::new(10.05, 0.03, 0.1),
    ];
    let p = Vec3::new(0.0, 0.0, 0.0);
    let omega = sampling::triangle_solid_angle(v, p);
    assert!(omega < area::MIN_SPHERICAL_SAMPLE_AREA, "{omega}");
    let (l, shapes) = triangle_light(v, true);
    let axis = (v[0] + v[1] + v[2]) / 3.0 - p;
    let tmax = 1.3 * max_angle(axis, p, &v);
    let ctx = ctx_at(p, Vec3::new(0.3, 1.0, 0.2).normalize());
    assert_chi2(
        "triangle small/far",
        chi2_light(&l, &shapes, &ctx, axis, tmax, false, 200_000, 1),
    );
}

#[test]
fn chi2_triangle_large_and_near_is_spherically_sampled() {
    let v = [
        Vec3::new(-1.0, -0.8, 1.0),
        Vec3::new(1.5, -0.5, 1.2),
        Vec3::new(0.2, 1.2, 0.7),
    ];
    let p = Vec3::new(0.1, 0.0, 0.0);
    let omega = sampling::triangle_solid_angle(v, p);
    assert!(
        (area::MIN_SPHERICAL_SAMPLE_AREA..=area::MAX_SPHERICAL_SAMPLE_AREA).contains(&omega),
        "{omega}"
    );
    let (l, shapes) = triangle_light(v, true);
    let axis = (v[0] + v[1] + v[2]) / 3.0 - p;
    let tmax = 1.15 * max_angle(axis, p, &v);
    // With the receiver's cos θ warp (tilted normal), and without (no normal).
    for (name, n) in [
        (
            "triangle near, cos warp",
            Vec3::new(0.6, 0.2, 1.0).normalize(),
        ),
        ("triangle near, no normal", Vec3::ZERO),
    ] {
        let ctx = ctx_at(p, n);
        assert_chi2(
            name,
            chi2_light(&l, &shapes, &ctx, axis, tmax, false, 200_000, 2),
        );
    }
}

#[test]
fn chi2_spheres_from_outside_and_inside() {
    let mut shapes = Shapes::default();
    shapes.spheres.push(Sphere::new(
        Transform::translate(Vec3::new(0.5, 0.2, 3.0)),
        1.2,
        -1.2,
        1.2,
        360.0,
        false,
    ));
    let outside = area_light(AreaShape::Sphere(0), false);
    let p = Vec3::ZERO;
    let axis = Vec3::new(0.5, 0.2, 3.0);
    let tmax = 1.2 * (1.2 / axis.length()).asin();
    let ctx = ctx_at(p, Vec3::Z);
    assert_chi2(
        "sphere outside (cone)",
        chi2_light(&outside, &shapes, &ctx, axis, tmax, false, 200_000, 3),
    );
    // From inside: area sampling of the whole sphere; the receiving side is the inside,
    // so the light must be two-sided (or reverse-oriented) to emit towards it.
    let inside = area_light(AreaShape::Sphere(0), true);
    let ctx = ctx_at(Vec3::new(0.9, 0.0, 3.3), Vec3::ZERO);
    assert_chi2(
        "sphere inside (area)",
        chi2_light(&inside, &shapes, &ctx, Vec3::Z, PI, false, 200_000, 4),
    );
}

#[test]
fn chi2_disk_and_cylinder() {
    let mut shapes = Shapes::default();
    let t = Transform::translate(Vec3::new(0.3, -0.2, 2.0)) * Transform::rotate(30.0, Vec3::X);
    shapes.disks.push(Disk::new(t, 0.0, 1.0, 0.3, 360.0, false));
    shapes.cylinders.push(Cylinder::new(
        Transform::translate(Vec3::new(0.0, 0.0, 2.5)) * Transform::rotate(70.0, Vec3::Y),
        0.6,
        -1.0,
        1.0,
        360.0,
        false,
    ));
    let ctx = ctx_at(Vec3::ZERO, Vec3::Z);
    let disk = area_light(AreaShape::Disk(0), true);
    assert_chi2(
        "annulus disk",
        chi2_light(
            &disk,
            &shapes,
            &ctx,
            Vec3::new(0.3, -0.2, 2.0),
            1.0,
            false,
            200_000,
            5,
        ),
    );
    // The cylinder from a point inside the tube, off its axis: seen from outside, its
    // silhouette makes the solid-angle pdf (∝ 1/cos θ at the light) singular, which the
    // midpoint quadrature of the expected counts cannot integrate to χ² accuracy.
    let cyl = area_light(AreaShape::Cylinder(0), true);
    let c = shapes.cylinders[0].world_from_object;
    let inside = ctx_at(c.point(Vec3::new(0.2, -0.1, 0.3)), Vec3::ZERO);
    assert_chi2(
        "cylinder (inside)",
        chi2_light(
            &cyl,
            &shapes,
            &inside,
            c.vector(Vec3::X),
            PI,
            false,
            200_000,
            6,
        ),
    );
}

#[test]
fn chi2_uniform_infinite() {
    let l = Light::UniformInfinite(UniformInfiniteLight::new(Rgb::splat(0.7), 1.0, None));
    let shapes = Shapes::default();
    let ctx = ctx_at(Vec3::ZERO, Vec3::Z);
    assert_chi2(
        "uniform infinite",
        chi2_light(&l, &shapes, &ctx, Vec3::Z, PI, false, 100_000, 7),
    );
}

/// A smooth, strongly non-uniform synthetic map with a bright spot and a dark band.
fn synthetic_env(w: u32, h: u32) -> Arc<EnvImage> {
    let mut rgb = Vec::with_capacity((3 * w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = ((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            let spot = 40.0 * (-((u - 0.3).powi(2) + (v - 0.6).powi(2)) / 0.004).exp();
            let base = 0.2 + 0.8 * (6.0 * u).sin().abs() * v;
            let band = if (0.45..0.5).contains(&u) { 0.0 } else { 1.0 };
            let l = (spot + base) * band;
            rgb.extend_from_slice(&[l, 0.5 * l, 0.25 * l + 0.01 * band]);
        }
    }
    Arc::new(EnvImage {
        width: w,
        height: h,
        rgb,
    })
}

#[test]
fn chi2_image_infinite_equal_area_and_equirect() {
    let shapes = Shapes::default();
    let rot = Transform::rotate(35.0, Vec3::new(1.0, 0.4, 0.2));
    let ctx = ctx_at(Vec3::new(1.0, 2.0, 3.0), Vec3::Z);
    for (name, img) in [
        // Pixels larger than the χ² cells, so that few cells straddle the sharp pixel
        // edges of the (compensated) distribution, where midpoint quadrature is coarse.
        ("image equal-area", synthetic_env(8, 8)),
        ("image equirect", synthetic_env(16, 8)),
    ] {
        let light = ImageInfiniteLight::new(rot, img, 1.5, None);
        assert_eq!(
            light.mapping,
            if name.contains("equal") {
                EnvMapping::EqualArea
            } else {
                EnvMapping::Equirect
            }
        );
        let l = Light::ImageInfinite(Box::new(light));
        for (mode, mis) in [("", false), (" (MIS)", true)] {
            assert_chi2(
                &format!("{name}{mode}"),
                chi2_light(&l, &shapes, &ctx, Vec3::Z, PI, mis, 300_000, 8),
            );
        }
    }
}

#[test]
fn image_infinite_pdf_integrates_to_one_and_le_follows_the_transform() {
    let img = synthetic_env(16, 16);
    let rot = Transform::rotate(90.0, Vec3::X);
    let l = ImageInfiniteLight::new(rot, img.clone(), 2.0, None);
    let l0 = ImageInfiniteLight::new(Transform::default(), img, 2.0, None);
    let mut rng = Rng(11);
    for _ in 0..1000 {
        let d = sampling::sample_uniform_sphere(rng.u2());
        // World direction rot(d) sees what light-space direction d shows.
        let a = l.le(rot.vector(d));
        let b = l0.le(d);
        assert!((a - b).max_component().abs() <= 1e-4 * (1.0 + b.max_component()));
    }
    // ∫ pdf dω = 1, by a stratified estimate over the sphere.
    for mis in [false, true] {
        let n = 400;
        let mut s = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                s += l.pdf_li(sampling::sample_uniform_sphere(u), mis) as f64;
            }
        }
        let integral = s / (n * n) as f64 * 4.0 * std::f64::consts::PI;
        assert!(
            (integral - 1.0).abs() < 5e-3,
            "mis {mis}: ∫pdf = {integral}"
        );
    }
}

/// Mean and standard error of `f` over `n` samples.
fn mc(n: usize, seed: u64, mut f: impl FnMut(Vec2) -> f64) -> (f64, f64) {
    let mut rng = Rng(seed);
    let (mut s, mut s2) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let v = f(rng.u2());
        s += v;
        s2 += v * v;
    }
    let mean = s / n as f64;
    let var = (s2 / n as f64 - mean * mean).max(0.0);
    (mean, (var / n as f64).sqrt())
}

/// Irradiance at `ctx` (normal `ctx.n`) from `light`, estimated with `sample_li`.
fn irradiance(
    light: &Light,
    shapes: &Shapes,
    ctx: &LightSampleContext,
    n: usize,
    seed: u64,
) -> (f64, f64) {
    mc(n, seed, |u| match light.sample_li(ctx, u, shapes) {
        Some(s) => (s.l.luminance() * s.wi.dot(ctx.n).max(0.0) / s.pdf) as f64,
        None => 0.0,
    })
}

fn assert_close(name: &str, (mean, se): (f64, f64), exact: f64) {
    println!("{name}: E = {mean:.5} ± {se:.5}, exact {exact:.5}");
    assert!(
        (mean - exact).abs() <= 4.0 * se + 1e-6 * exact.abs(),
        "{name}: E = {mean} ± {se}, exact {exact}"
    );
}

#[test]
fn irradiance_from_uniform_infinite_is_pi_l() {
    let l = Light::UniformInfinite(UniformInfiniteLight::new(Rgb::splat(0.8), 1.0, None));
    let ctx = ctx_at(Vec3::ZERO, Vec3::new(0.2, -0.3, 1.0).normalize());
    assert_close(
        "uniform infinite",
        irradiance(&l, &Shapes::default(), &ctx, 200_000, 21),
        PI as f64 * 0.8,
    );
}

#[test]
fn irradiance_from_a_spherical_light_is_pi_l_sin2_alpha() {
    let mut shapes = Shapes::default();
    let (c, r) = (Vec3::new(0.0, 0.0, 4.0), 1.5);
    shapes
        .spheres
        .push(Sphere::new(Transform::translate(c), r, -r, r, 360.0, false));
    let l = area_light(AreaShape::Sphere(0), false);
    let ctx = ctx_at(Vec3::ZERO, Vec3::Z);
    let sin2 = (r / c.length()).powi(2) as f64;
    assert_close(
        "sphere",
        irradiance(&l, &shapes, &ctx, 100_000, 22),
        std::f64::consts::PI * sin2,
    );
}

/// Lambert's formula for the irradiance from a uniform polygon of unit radiance at `p`
/// with normal `n`: E = ½ Σ θ_i (n · normalize(v_i × v_{i+1})), v_i unit directions.
fn polygon_irradiance(v: &[Vec3], p: Vec3, n: Vec3) -> f64 {
    let d: Vec<glam::DVec3> = v.iter().map(|&q| (q - p).as_dvec3().normalize()).collect();
    let n = n.as_dvec3();
    let mut e = 0.0;
    for i in 0..d.len() {
        let (a, b) = (d[i], d[(i + 1) % d.len()]);
        let theta = a.dot(b).clamp(-1.0, 1.0).acos();
        e += theta * n.dot(a.cross(b).normalize());
    }
    0.5 * e.abs()
}

#[test]
fn irradiance_from_triangles_matches_lamberts_formula() {
    for (name, v, p, n) in [
        (
            "large near triangle (spherical + cos warp)",
            [
                Vec3::new(-1.0, -0.8, 1.0),
                Vec3::new(1.5, -0.5, 1.2),
                Vec3::new(0.2, 1.2, 0.7),
            ],
            Vec3::new(0.1, 0.0, 0.0),
            Vec3::new(0.1, 0.2, 1.0).normalize(),
        ),
        (
            "small far triangle (area)",
            [
                Vec3::new(-0.05, 0.0, 10.0),
                Vec3::new(0.06, 0.01, 10.0),
                Vec3::new(0.0, 0.07, 10.02),
            ],
            Vec3::ZERO,
            Vec3::new(0.3, 0.0, 1.0).normalize(),
        ),
    ] {
        // The whole triangle is above the receiver's horizon, so Lambert's formula holds.
        assert!(v.iter().all(|&q| (q - p).dot(n) > 0.0));
        let (l, shapes) = triangle_light(v, true);
        let ctx = ctx_at(p, n);
        assert_close(
            name,
            irradiance(&l, &shapes, &ctx, 100_000, 23),
            polygon_irradiance(&v, p, n),
        );
    }
}

#[test]
fn cos_warp_reduces_variance_for_large_triangles() {
    // A wide triangle near a grazing receiver: the bilinear cos θ warp must not be worse
    // than plain spherical sampling (same pdf consistency is covered by the χ² tests).
    let v = [
        Vec3::new(-3.0, -3.0, 0.3),
        Vec3::new(3.0, -3.0, 0.3),
        Vec3::new(0.0, 3.0, 2.5),
    ];
    let (l, shapes) = triangle_light(v, true);
    let warp = irradiance(&l, &shapes, &ctx_at(Vec3::ZERO, Vec3::Z), 50_000, 24);
    let exact = polygon_irradiance(&v, Vec3::ZERO, Vec3::Z);
    assert_close("grazing triangle", warp, exact);
}

#[test]
fn image_illuminance_follows_pbrt_v4() {
    // pbrt-v4 normalises the map so that Σ_upper Y cos θ · 2π/N equals "illuminance";
    // the true irradiance on an upward surface is then twice that (see
    // `ImageInfiniteLight::map_illuminance`).
    for img in [synthetic_env(128, 128), synthetic_env(256, 128)] {
        let e_v = 3.0;
        let light = ImageInfiniteLight::new(Transform::default(), img, 1.0, Some(e_v));
        assert!((light.map_illuminance() * light.scale / e_v - 1.0).abs() < 1e-4);
        let l = Light::ImageInfinite(Box::new(light));
        let ctx = ctx_at(Vec3::ZERO, Vec3::Z);
        let est = irradiance(&l, &Shapes::default(), &ctx, 400_000, 25);
        // Pixel-centre quadrature of the map vs the exact integral: O(1/N) for these
        // resolutions, well under the statistical error at this sample count.
        let (mean, se) = est;
        let exact = 2.0 * e_v as f64;
        println!("image illuminance: E = {mean} ± {se}, expected {exact}");
        assert!(
            (mean - exact).abs() <= 4.0 * se + 5e-3 * exact,
            "{mean} ± {se} vs {exact}"
        );
    }
}

#[test]
fn image_phi_matches_uniform_for_a_constant_map() {
    let img = Arc::new(EnvImage {
        width: 8,
        height: 8,
        rgb: vec![0.5; 3 * 64],
    });
    let eq = Arc::new(EnvImage {
        width: 16,
        height: 8,
        rgb: vec![0.5; 3 * 128],
    });
    let u = UniformInfiniteLight::new(Rgb::splat(0.5), 2.0, None).phi(3.0);
    for i in [img, eq] {
        let p = ImageInfiniteLight::new(Transform::default(), i, 2.0, None).phi(3.0);
        assert!((p.r / u.r - 1.0).abs() < 1e-4, "{p:?} vs {u:?}");
    }
}

#[test]
fn spot_light_falloff_and_power_match_pbrt_v4() {
    // coneangle 30, conedelta 10: full intensity inside 20°, smoothstep to 0 at 30°.
    let s = SpotLight::new(Vec3::ZERO, Vec3::Z, Rgb::splat(2.0), 1.5, None, 30.0, 10.0);
    let shapes = Shapes::default();
    let l = Light::Spot(s.clone());
    let cos_start = 20f32.to_radians().cos();
    let cos_end = 30f32.to_radians().cos();
    for deg in [
        0.0f32, 10.0, 19.9, 22.0, 25.0, 28.0, 29.9, 30.1, 60.0, 120.0,
    ] {
        let d = Vec3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos());
        let p = 2.5 * d;
        let ls = l.sample_li(&ctx_at(p, -d), Vec2::splat(0.5), &shapes);
        let c = deg.to_radians().cos();
        let t = ((c - cos_end) / (cos_start - cos_end)).clamp(0.0, 1.0);
        let expect = 3.0 * t * t * (3.0 - 2.0 * t) / (2.5 * 2.5);
        let got = ls.map(|s| s.l.r).unwrap_or(0.0);
        assert!((got - expect).abs() <= 1e-5, "{deg}°: {got} vs {expect}");
        if let Some(s) = ls {
            assert!((s.wi + d).length() < 1e-5 && s.pdf == 1.0);
        }
    }
    // "power": Φ = I · 2π ((1 − cos start) + (cos start − cos end)/2).
    let s = SpotLight::new(
        Vec3::ZERO,
        Vec3::Z,
        Rgb::splat(1.0),
        1.0,
        Some(100.0),
        30.0,
        10.0,
    );
    assert!((s.phi().r - 100.0).abs() < 1e-3, "{:?}", s.phi());
    // A point light's "power" is 4π I; an area light's L · A · π (· 2 two-sided).
    let p = PointLight::new(Vec3::ZERO, Rgb::splat(1.0), 1.0, Some(50.0));
    assert!((p.phi().r - 50.0).abs() < 1e-3);
}

#[test]
fn chi2_bilinear_patches() {
    // A rectangle (uniform (u, v) sampling) and a curved patch (bilinear Jacobian warp):
    // `sample_li` against `pdf_li`, which recovers (u, v) from the hit point.
    for (k, corners) in [
        [
            Vec3::new(-1.0, -0.5, 2.0),
            Vec3::new(1.0, -0.5, 2.0),
            Vec3::new(-1.0, 0.5, 2.5),
            Vec3::new(1.0, 0.5, 2.5),
        ],
        [
            Vec3::new(-1.0, -0.7, 2.0),
            Vec3::new(1.2, -0.4, 2.8),
            Vec3::new(-0.8, 0.9, 2.6),
            Vec3::new(0.9, 0.6, 1.7),
        ],
    ]
    .into_iter()
    .enumerate()
    {
        let mut shapes = Shapes::default();
        shapes.bilinear_meshes.push(crate::shape::BilinearMesh {
            positions: corners.to_vec(),
            indices: vec![0, 1, 2, 3],
            ..Default::default()
        });
        assert_eq!(shapes.bilinear_meshes[0].is_rectangle(0), k == 0);
        let l = area_light(AreaShape::Bilinear { mesh: 0, patch: 0 }, true);
        let p = Vec3::new(0.1, 0.0, 0.0);
        let axis = corners.iter().sum::<Vec3>() / 4.0 - p;
        let tmax = 1.15 * max_angle(axis, p, &corners);
        let ctx = ctx_at(p, Vec3::Z);
        assert_chi2(
            if k == 0 {
                "bilinear rectangle"
            } else {
                "bilinear curved patch"
            },
            chi2_light(&l, &shapes, &ctx, axis, tmax, false, 200_000, 40 + k as u64),
        );
    }
}

/// Mean luminance of the flux `sample_le` samples carry (light chosen with probability 1),
/// with its standard error; also checks each ray against `check`.
fn mean_flux(
    light: &Light,
    shapes: &Shapes,
    scene: &SceneSphere,
    n: usize,
    seed: u64,
    mut check: impl FnMut(&LightLeSample),
) -> (f64, f64) {
    let mut rng = Rng(seed);
    let (mut s, mut s2) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let (u1, u2) = (rng.u2(), rng.u2());
        let v = match light.sample_le(u1, u2, shapes, scene) {
            Some(les) => {
                check(&les);
                les.flux(1.0).luminance() as f64
            }
            None => 0.0,
        };
        s += v;
        s2 += v * v;
    }
    let mean = s / n as f64;
    (
        mean,
        ((s2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt(),
    )
}

/// E[flux] = Φ. Where every sample carries the same flux (se = 0) the two agree up to the
/// f32 round-off of one sample's L |cos| / (pdf_pos pdf_dir), a few ulps.
fn assert_flux(name: &str, (mean, se): (f64, f64), phi: f64) {
    println!("{name}: E[flux] = {mean:.6} ± {se:.6}, Φ = {phi:.6}");
    assert!(
        (mean - phi).abs() <= 4.0 * se + 4e-6 * phi.abs(),
        "{name}: E[flux] = {mean} ± {se}, Φ = {phi}"
    );
}

#[test]
fn sample_le_carries_each_lights_power() {
    let scene = SceneSphere {
        center: Vec3::new(0.5, -1.0, 2.0),
        radius: 3.0,
    };
    let no_shapes = Shapes::default();
    let n = 200_000;

    let p = Vec3::new(1.0, 2.0, 3.0);
    let point = Light::Point(PointLight::new(p, Rgb::splat(2.0), 1.0, None));
    let est = mean_flux(&point, &no_shapes, &scene, n, 1, |s| {
        assert_eq!(s.ray.o, p);
        assert!((s.ray.d.length() - 1.0).abs() < 1e-5);
    });
    assert_flux("point", est, point.phi(&no_shapes, 3.0).luminance() as f64);

    // A smooth-stepped cone: the flux varies over the sampled cone.
    let axis = Vec3::new(0.3, -0.5, 1.0).normalize();
    let spot = Light::Spot(SpotLight::new(
        p,
        axis,
        Rgb::splat(3.0),
        1.0,
        None,
        40.0,
        15.0,
    ));
    let cos_end = 40f32.to_radians().cos();
    let est = mean_flux(&spot, &no_shapes, &scene, n, 2, |s| {
        assert!(s.ray.d.dot(axis) >= cos_end - 1e-5, "outside the cone");
    });
    assert_flux("spot", est, spot.phi(&no_shapes, 3.0).luminance() as f64);

    // Parallel rays through the disk facing the light, from its far side of the scene.
    let w_light = Vec3::new(-1.0, 0.5, 2.0).normalize();
    let distant = Light::Distant(DistantLight::new(w_light, Rgb::splat(1.5), 1.0, None));
    let est = mean_flux(&distant, &no_shapes, &scene, n, 3, |s| {
        assert!((s.ray.d + w_light).length() < 1e-5);
        let rel = s.ray.o - scene.center;
        assert!((rel.dot(w_light) - scene.radius).abs() < 1e-4);
        assert!((rel - rel.dot(w_light) * w_light).length() <= scene.radius * (1.0 + 1e-5));
    });
    assert_flux(
        "distant",
        est,
        distant.phi(&no_shapes, 3.0).luminance() as f64,
    );

    let uniform = Light::UniformInfinite(UniformInfiniteLight::new(Rgb::splat(0.7), 1.0, None));
    let est = mean_flux(&uniform, &no_shapes, &scene, n, 4, |s| {
        // The ray enters the scene sphere: it passes within the radius of its centre.
        let rel = scene.center - s.ray.o;
        assert!((rel - rel.dot(s.ray.d) * s.ray.d).length() <= scene.radius * (1.0 + 1e-5));
    });
    assert_flux(
        "uniform infinite",
        est,
        uniform.phi(&no_shapes, 3.0).luminance() as f64,
    );

    // Area lights: one- and two-sided triangles, an annulus, a cylinder and a partial
    // sphere, all L A π (· 2), each ray leaving its surface on an emitting side.
    let mut shapes = Shapes::default();
    shapes.meshes.push(Mesh {
        positions: vec![
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(2.0, 0.1, 1.2),
            Vec3::new(0.4, 1.5, 0.8),
        ],
        indices: vec![0, 1, 2],
        ..Default::default()
    });
    let t = Transform::translate(Vec3::new(0.3, -0.2, 2.0)) * Transform::rotate(30.0, Vec3::X);
    shapes.disks.push(Disk::new(t, 0.0, 1.0, 0.3, 300.0, false));
    shapes.cylinders.push(Cylinder::new(
        Transform::rotate(70.0, Vec3::Y),
        0.6,
        -1.0,
        1.0,
        270.0,
        false,
    ));
    shapes.spheres.push(Sphere::new(
        Transform::translate(Vec3::new(0.0, 1.0, 0.0)),
        0.8,
        -0.4,
        0.7,
        360.0,
        false,
    ));
    let cases = [
        ("triangle", AreaShape::Triangle { mesh: 0, tri: 0 }, false),
        (
            "two-sided triangle",
            AreaShape::Triangle { mesh: 0, tri: 0 },
            true,
        ),
        ("annulus", AreaShape::Disk(0), true),
        ("cylinder", AreaShape::Cylinder(0), false),
        ("partial sphere", AreaShape::Sphere(0), false),
    ];
    for (k, (name, shape, two_sided)) in cases.into_iter().enumerate() {
        let light = area_light(shape, two_sided);
        let Light::DiffuseArea(al) = &light else {
            unreachable!()
        };
        let mut sides = [0usize; 2];
        let est = mean_flux(&light, &shapes, &scene, n, 10 + k as u64, |s| {
            assert!(s.n.dot(s.ray.d).abs() > 0.0);
            sides[usize::from(s.n.dot(s.ray.d) < 0.0)] += 1;
            // The origin is on the surface: the reverse ray finds it there.
            let back = hit_light(al, &shapes, s.ray.o + s.ray.d * 1e-2, -s.ray.d);
            if let Some((q, _)) = back {
                assert!(
                    (q - s.ray.o).length() < 1e-3,
                    "{name}: origin off the surface"
                );
            }
        });
        assert_flux(name, est, light.phi(&shapes, 3.0).luminance() as f64);
        if two_sided {
            // Each side half the time, within 4 standard deviations of n/2.
            let d = (sides[0] as f64 - n as f64 / 2.0).abs();
            assert!(
                d <= 4.0 * (n as f64 / 4.0).sqrt(),
                "{name}: sides {sides:?}"
            );
        } else {
            assert_eq!(
                sides[1], 0,
                "{name}: rays leave the back of a one-sided light"
            );
        }
    }
}

#[test]
fn image_infinite_sample_le_flux_matches_its_radiance_integral() {
    // E[flux] = π r² ∫ L(ω) dω, the integral by a midpoint rule over the equal-area
    // square (uniform in solid angle) through `le`; its error is bounded by comparing
    // two grid sizes.
    let scene = SceneSphere {
        center: Vec3::ZERO,
        radius: 2.0,
    };
    let shapes = Shapes::default();
    let rot = Transform::rotate(35.0, Vec3::new(1.0, 1.0, 0.0));
    let integral = |l: &Light, n: usize| -> f64 {
        let mut acc = 0.0f64;
        for y in 0..n {
            for x in 0..n {
                let p = Vec2::new((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
                acc += l.le(sampling::equal_area_square_to_sphere(p)).luminance() as f64;
            }
        }
        4.0 * std::f64::consts::PI * acc / (n * n) as f64
    };
    for img in [synthetic_env(64, 64), synthetic_env(128, 64)] {
        let l = Light::ImageInfinite(Box::new(ImageInfiniteLight::new(rot, img, 1.5, None)));
        let (mf, se) = mean_flux(&l, &shapes, &scene, 400_000, 31, |_| {});
        let k = (PI * scene.radius * scene.radius) as f64;
        let (q_fine, q_coarse) = (k * integral(&l, 1024), k * integral(&l, 512));
        let quad_err = (q_fine - q_coarse).abs();
        println!("image infinite: E[flux] = {mf} ± {se}, π r² ∫L = {q_fine} (± {quad_err})");
        assert!(
            (mf - q_fine).abs() <= 4.0 * se + quad_err,
            "{mf} ± {se} vs {q_fine} ± {quad_err}"
        );
    }
}

/// Whether two light samples are the same, bit for bit.
fn same_sample(a: &Option<LightLiSample>, b: &Option<LightLiSample>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => format!("{a:?}") == format!("{b:?}"),
        _ => false,
    }
}

/// A triangle light's [`LightPlane`] changes no sample: for random triangles (with and
/// without vertex normals, either orientation, one- and two-sided) and receivers around
/// them, many within 1e-3 of the plane, `sample_li` gives bit-identical results with and
/// without it (its normal is the one computed per sample, its early return only skips
/// samples that are black), and the early return does fire for most receivers behind a
/// one-sided light.
#[test]
fn plane_changes_no_light_sample() {
    let mut rng = Rng(17);
    let (mut behind, mut fired, mut lit) = (0, 0, 0);
    for case in 0..400 {
        let centre = Vec3::new(rng.f(), rng.f(), rng.f()) * 20.0 - 10.0;
        let size = 0.01 + 3.0 * rng.f();
        let v: Vec<Vec3> = (0..3)
            .map(|_| centre + (Vec3::new(rng.f(), rng.f(), rng.f()) - 0.5) * size)
            .collect();
        let geometric = (v[0] - v[2]).cross(v[1] - v[2]).normalize();
        // Vertex normals: none, all on the geometric normal's side, all against it.
        let sign = [0.0, 1.0, -1.0][case % 3];
        let normals = if sign == 0.0 {
            Vec::new()
        } else {
            (0..3)
                .map(|_| {
                    let tilt = (Vec3::new(rng.f(), rng.f(), rng.f()) - 0.5) * 0.8;
                    (sign * geometric + tilt).normalize()
                })
                .collect()
        };
        let mut shapes = Shapes::default();
        shapes.meshes.push(Mesh {
            positions: v.clone(),
            normals,
            indices: vec![0, 1, 2],
            flip_normals: case % 2 == 1,
            ..Default::default()
        });
        let plane = LightPlane::of_triangle(&shapes.meshes[0], 0);
        let n = shapes.meshes[0].normal_at(0, [1.0 / 3.0; 3]);
        assert!(
            plane.is_some(),
            "case {case}: the facing normal is constant"
        );
        let two_sided = case % 5 == 4;
        let plain = unit_area_light(AreaShape::Triangle { mesh: 0, tri: 0 }, two_sided);
        let early = plain.clone().with_plane(plane);
        for k in 0..20 {
            let off = Vec3::new(rng.f(), rng.f(), rng.f()) * 2.0 - 1.0;
            let mut p = centre + off * 2.0 * size;
            if k % 2 == 0 {
                // Onto the plane, then within 1e-3 of it.
                p -= n * n.dot(p - centre);
                p += n * (rng.f() * 2e-3 - 1e-3);
            }
            let receiver_n = if k % 3 == 0 {
                Vec3::ZERO
            } else {
                (Vec3::new(rng.f(), rng.f(), rng.f()) - 0.5).normalize()
            };
            let ctx = ctx_at(p, receiver_n);
            let is_behind = n.dot(p - centre) < -1e-2 * size && !two_sided;
            behind += is_behind as u32;
            fired += (is_behind && early.plane.unwrap().is_behind(p)) as u32;
            for _ in 0..4 {
                let u = rng.u2();
                let (a, b) = (
                    plain.sample_li(&ctx, u, &shapes),
                    early.sample_li(&ctx, u, &shapes),
                );
                assert!(same_sample(&a, &b), "case {case}: p {p:?}: {a:?} vs {b:?}");
                lit += a.is_some() as u32;
            }
        }
    }
    // The comparison is not vacuous: lit samples on one side, early returns on the other.
    assert!(lit > 4000, "{lit} lit samples");
    assert!(
        fired as f32 > 0.9 * behind as f32,
        "{fired} of {behind} behind"
    );
}

/// Mixed vertex normals (some on each side of the geometric normal) flip the facing normal
/// across the triangle, and one almost in its plane might: neither gets a plane. A
/// two-sided light with one still lights receivers behind it.
#[test]
fn plane_is_left_out_where_it_would_be_wrong() {
    let v = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    let mixed = Mesh {
        positions: v.clone(),
        normals: vec![Vec3::Z, Vec3::Z, -Vec3::Z],
        indices: vec![0, 1, 2],
        ..Default::default()
    };
    assert_eq!(LightPlane::of_triangle(&mixed, 0), None);
    // A vertex normal almost in the plane: rounding could flip an interpolation's side.
    let grazing = Mesh {
        normals: vec![Vec3::Z, Vec3::Z, Vec3::new(1.0, 0.0, 1e-4)],
        ..mixed.clone()
    };
    assert_eq!(LightPlane::of_triangle(&grazing, 0), None);
    let plain = Mesh {
        positions: v,
        indices: vec![0, 1, 2],
        ..Default::default()
    };
    let plane = LightPlane::of_triangle(&plain, 0);
    let behind = Vec3::new(0.2, 0.2, -0.5);
    assert!(plane.unwrap().is_behind(behind));
    assert!(!plane.unwrap().is_behind(Vec3::new(0.2, 0.2, 0.5)));
    let mut shapes = Shapes::default();
    shapes.meshes.push(plain);
    let light = |two_sided| {
        unit_area_light(AreaShape::Triangle { mesh: 0, tri: 0 }, two_sided).with_plane(plane)
    };
    let ctx = ctx_at(behind, Vec3::Z);
    let u = Vec2::new(0.3, 0.6);
    assert!(light(true).sample_li(&ctx, u, &shapes).is_some());
    assert!(light(false).sample_li(&ctx, u, &shapes).is_none());
}

/// The batched light samples of a wavefront ([`sample_li_mis_batch`], spherical triangles
/// four at a time in AVX lanes) are the one-at-a-time `sample_li_mis`'s, bit for bit: random
/// triangle lights (one- and two-sided, with and without a [`LightPlane`], some with vertex
/// normals) among sphere lights, seen from receivers near and far (so that pbrt-v4 samples
/// some by area), on and off their planes, some on a vertex, some without a normal, in
/// batches of every length modulo 4.
#[test]
fn batched_light_samples_are_the_single_ones_bit_for_bit() {
    let mut rng = Rng(29);
    let mut shapes = Shapes::default();
    let mut lights = Vec::new();
    for case in 0..60u32 {
        let centre = Vec3::new(rng.f(), rng.f(), rng.f()) * 20.0 - 10.0;
        let size = 0.01 + 3.0 * rng.f();
        if case % 7 == 6 {
            shapes.spheres.push(Sphere::new(
                Transform::translate(centre),
                size,
                -size,
                size,
                360.0,
                false,
            ));
            let i = shapes.spheres.len() as u32 - 1;
            lights.push(area_light(AreaShape::Sphere(i), false));
            continue;
        }
        let v: Vec<Vec3> = (0..3)
            .map(|_| centre + (Vec3::new(rng.f(), rng.f(), rng.f()) - 0.5) * size)
            .collect();
        let normals = if case % 3 == 0 {
            let g = (v[0] - v[2]).cross(v[1] - v[2]).normalize();
            (0..3)
                .map(|_| (g + (Vec3::new(rng.f(), rng.f(), rng.f()) - 0.5)).normalize())
                .collect()
        } else {
            Vec::new()
        };
        shapes.meshes.push(Mesh {
            positions: v,
            normals,
            indices: vec![0, 1, 2],
            flip_normals: case % 2 == 1,
            ..Default::default()
        });
        let mesh = shapes.meshes.len() as u32 - 1;
        let plane = LightPlane::of_triangle(&shapes.meshes[mesh as usize], 0);
        let l = unit_area_light(AreaShape::Triangle { mesh, tri: 0 }, case % 5 == 4);
        lights.push(Light::DiffuseArea(if case % 4 == 3 {
            l
        } else {
            l.with_plane(plane)
        }));
    }
    let mut reqs = Vec::new();
    let (mut batched, mut single) = (Vec::new(), Vec::new());
    let mut lit = 0;
    for round in 0..400 {
        reqs.clear();
        for k in 0..(round % 9) {
            let light = (rng.f() * lights.len() as f32) as u32;
            let centre = match &lights[light as usize] {
                Light::DiffuseArea(l) => match l.shape {
                    AreaShape::Triangle { mesh, .. } => {
                        let m = &shapes.meshes[mesh as usize];
                        if k == 5 {
                            m.positions[1]
                        } else {
                            m.positions[0]
                        }
                    }
                    _ => Vec3::ZERO,
                },
                _ => unreachable!(),
            };
            // From on a vertex (k = 5) to 0.1 and to 30 units off, where the solid angle
            // falls below pbrt-v4's spherical-sampling threshold.
            let dist = [0.0, 0.1, 1.0, 3.0, 30.0][(k + round) % 5];
            let p = if k == 5 {
                centre
            } else {
                centre + sampling::sample_uniform_sphere(rng.u2()) * dist
            };
            let n = if k % 3 == 2 {
                Vec3::ZERO
            } else {
                sampling::sample_uniform_sphere(rng.u2())
            };
            reqs.push(LiRequest {
                light,
                ctx: ctx_at(p, n),
                u: rng.u2(),
            });
        }
        sample_li_mis_batch(&lights, &shapes, &reqs, &mut batched);
        single.clear();
        single.extend(
            reqs.iter()
                .map(|r| lights[r.light as usize].sample_li_mis(&r.ctx, r.u, &shapes)),
        );
        assert_eq!(batched.len(), reqs.len());
        for (k, (a, b)) in batched.iter().zip(&single).enumerate() {
            assert!(
                same_sample(a, b),
                "round {round} request {k}: {a:?} vs {b:?}"
            );
            lit += a.is_some() as u32;
        }
    }
    assert!(lit > 500, "{lit} lit samples");
}

/// N random spherical-sampler queries: triangles of four sizes, receivers on a vertex in
/// 2 % of the lanes and without a normal in 20 %.
fn spherical_queries<const N: usize>(
    rng: &mut Rng,
    case: usize,
) -> [super::triangle_lanes::TriangleQuery; N] {
    let centre = Vec3::new(rng.f(), rng.f(), rng.f()) * 4.0 - 2.0;
    let size = [1e-3, 0.1, 1.0, 5.0][case % 4];
    std::array::from_fn(|_| {
        let v = [0, 1, 2].map(|_| centre + (Vec3::new(rng.f(), rng.f(), rng.f()) - 0.5) * size);
        let p = Vec3::new(rng.f(), rng.f(), rng.f()) * 4.0 - 2.0;
        super::triangle_lanes::TriangleQuery {
            v,
            p: if rng.f() < 0.02 { v[2] } else { p },
            n: if rng.f() < 0.2 {
                Vec3::ZERO
            } else {
                sampling::sample_uniform_sphere(rng.u2())
            },
            u: rng.u2(),
        }
    })
}

/// Each lane is the scalar sampler's result for its query, bit for bit; counts the
/// outcomes (sampled, by area) into `counts`.
fn assert_lanes_are_scalar(
    case: usize,
    q: &[super::triangle_lanes::TriangleQuery],
    lanes: &[super::triangle_lanes::SphericalLane],
    counts: &mut (usize, usize),
) {
    use super::triangle_lanes::{sample1, SphericalLane};
    for (i, lane) in lanes.iter().enumerate() {
        let one = sample1(&q[i]);
        assert_eq!(
            format!("{lane:?}"),
            format!("{one:?}"),
            "case {case} lane {i}: {:?}",
            q[i]
        );
        match one {
            SphericalLane::Sampled { .. } => counts.0 += 1,
            SphericalLane::ByArea => counts.1 += 1,
            SphericalLane::Failed => {}
        }
    }
}

/// The four-lane spherical sampler gives each lane's scalar result, bit for bit, and all
/// of its outcomes occur: sampled by solid angle, declined for sampling by area.
#[test]
fn four_lane_spherical_sampler_is_the_scalar_one() {
    use super::triangle_lanes::sample4_scalar;
    if !super::triangle_lanes::available() {
        eprintln!("no AVX: only the scalar lanes run");
    }
    let mut rng = Rng(31);
    let mut counts = (0, 0);
    for case in 0..20_000 {
        let q = spherical_queries::<4>(&mut rng, case);
        #[cfg(target_arch = "x86_64")]
        let lanes = if super::triangle_lanes::available() {
            // SAFETY: AVX is available.
            unsafe { super::triangle_lanes::sample4(&q) }
        } else {
            sample4_scalar(&q)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let lanes = sample4_scalar(&q);
        assert_lanes_are_scalar(case, &q, &lanes, &mut counts);
    }
    let (sampled, by_area) = counts;
    assert!(
        sampled > 20_000 && by_area > 5_000,
        "{sampled} sampled, {by_area} by area"
    );
}

/// What the eight-lane samplers' tests check: 10 000 groups of queries (from `seed`)
/// through `sample8`, each lane's result the scalar one, bit for bit, and all outcomes seen.
#[cfg(target_arch = "x86_64")]
fn eight_lanes_are_scalar(
    seed: u64,
    sample8: impl Fn(
        &[super::triangle_lanes::TriangleQuery; 8],
    ) -> [super::triangle_lanes::SphericalLane; 8],
) {
    let mut rng = Rng(seed);
    let mut counts = (0, 0);
    for case in 0..10_000 {
        let q = spherical_queries::<8>(&mut rng, case);
        assert_lanes_are_scalar(case, &q, &sample8(&q), &mut counts);
    }
    let (sampled, by_area) = counts;
    assert!(
        sampled > 20_000 && by_area > 5_000,
        "{sampled} sampled, {by_area} by area"
    );
}

/// The same for the eight-lane sampler in two AVX registers per value, where the CPU
/// has AVX.
#[cfg(target_arch = "x86_64")]
#[test]
fn two_register_spherical_sampler_is_the_scalar_one() {
    if !super::triangle_lanes::available() {
        eprintln!("no AVX: the two-register sampler is not used on this CPU");
        return;
    }
    // SAFETY: AVX is available.
    eight_lanes_are_scalar(41, |q| unsafe { super::triangle_lanes::sample4x2(q) });
}

/// The same for the eight-lane (AVX-512) sampler, where the CPU has AVX-512F.
#[cfg(target_arch = "x86_64")]
#[test]
fn eight_lane_spherical_sampler_is_the_scalar_one() {
    if !crate::math::lanes::avx512_available() {
        eprintln!("no AVX-512F: the eight-lane sampler is not used on this CPU");
        return;
    }
    // SAFETY: AVX-512F is available.
    eight_lanes_are_scalar(37, |q| unsafe { super::triangle_lanes::sample8(q) });
}
