//! Texture tests against analytic answers: checkerboard patterns, hand-computed bilinear
//! lookups and wrap modes, MIP filtering of a receding checkerboard, bump-mapped normals.

use super::checkerboard::CheckerMapping;
use super::*;
use crate::camera::{Camera, CameraSample};
use crate::desc::{CameraDesc, CameraKind};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::math::{Rgb, Transform};
use glam::{Vec2, Vec3};

fn c(v: f32) -> TexRef<f32> {
    Arc::new(Texture::Constant(v))
}

fn uv_ctx(u: f32, v: f32) -> TextureEvalContext {
    TextureEvalContext {
        uv: Vec2::new(u, v),
        ..Default::default()
    }
}

#[test]
fn checkerboard_2d_matches_the_pattern() {
    let t = Texture::Checkerboard(Box::new(CheckerboardTexture {
        mapping: CheckerMapping::D2(TextureMapping2D::Uv {
            su: 4.0,
            sv: 4.0,
            du: 0.0,
            dv: 0.0,
        }),
        tex1: c(1.0),
        tex2: c(0.0),
    }));
    // Square (i, j) of the 4×4 board holds tex1 iff i + j is even.
    for (u, v) in [
        (0.1, 0.1),
        (0.3, 0.1),
        (0.3, 0.3),
        (0.9, 0.6),
        (0.62, 0.13),
        (-0.1, 0.1),
    ] {
        let (i, j) = ((4.0f32 * u).floor() as i32, (4.0f32 * v).floor() as i32);
        let want = if (i + j).rem_euclid(2) == 0 { 1.0 } else { 0.0 };
        assert_eq!(t.evaluate(&uv_ctx(u, v)), want, "at ({u}, {v})");
    }
    // A footprint of many squares filters to the board's mean, 1/2: the filtered weight
    // deviates from 1/2 by at most 0.5/r² per axis (the bounded part of the integral).
    let mut ctx = uv_ctx(0.37, 0.81);
    ctx.dudx = 40.0;
    ctx.dvdy = 40.0;
    let r = 1.5 * 4.0 * 40.0;
    assert!((t.evaluate(&ctx) - 0.5).abs() <= 0.5 / (r * r) + 1e-6);
}

#[test]
fn checkerboard_3d_matches_the_pattern() {
    let t = Texture::Checkerboard(Box::new(CheckerboardTexture {
        mapping: CheckerMapping::D3(TextureMapping3D {
            texture_from_render: Transform::scale(Vec3::splat(2.0)),
        }),
        tex1: c(1.0),
        tex2: c(0.0),
    }));
    for p in [
        Vec3::new(0.1, 0.1, 0.1),
        Vec3::new(0.6, 0.1, 0.1),
        Vec3::new(0.6, 0.6, 0.1),
        Vec3::new(0.6, 0.6, 0.6),
        Vec3::new(-0.2, 0.3, 1.7),
    ] {
        let q = 2.0 * p;
        let s = q.x.floor() as i32 + q.y.floor() as i32 + q.z.floor() as i32;
        let want = if s.rem_euclid(2) == 0 { 1.0 } else { 0.0 };
        let ctx = TextureEvalContext {
            p,
            ..Default::default()
        };
        assert_eq!(t.evaluate(&ctx), want, "at {p}");
    }
}

/// A 2×2 image: top row a b, bottom row c d (distinct channels so mix-ups show).
fn tiny(wrap: WrapMode, filter: FilterFunction) -> MipMap {
    let a = Rgb::new(1.0, 0.0, 0.0);
    let b = Rgb::new(0.0, 1.0, 0.0);
    let cc = Rgb::new(0.0, 0.0, 1.0);
    let d = Rgb::new(1.0, 1.0, 1.0);
    MipMap::new(2, 2, vec![a, b, cc, d], wrap, filter, 8.0)
}

fn close(x: Rgb, y: Rgb) -> bool {
    (x.r - y.r).abs() < 1e-6 && (x.g - y.g).abs() < 1e-6 && (x.b - y.b).abs() < 1e-6
}

#[test]
fn bilinear_lookups_equal_hand_interpolation() {
    let (a, b, cc, d) = (
        Rgb::new(1.0, 0.0, 0.0),
        Rgb::new(0.0, 1.0, 0.0),
        Rgb::new(0.0, 0.0, 1.0),
        Rgb::new(1.0, 1.0, 1.0),
    );
    let m = tiny(WrapMode::Clamp, FilterFunction::Bilinear);
    // Texel centres sit at st = (i + ½)/2.
    assert!(close(m.bilerp(0, Vec2::new(0.25, 0.25)), a));
    assert!(close(m.bilerp(0, Vec2::new(0.75, 0.75)), d));
    assert!(close(m.bilerp(0, Vec2::new(0.5, 0.25)), (a + b) * 0.5));
    assert!(close(
        m.bilerp(0, Vec2::new(0.5, 0.5)),
        (a + b + cc + d) * 0.25
    ));
    // (0.375, 0.625): x = 0.25, y = 0.75 from texel (0, 0).
    let want = a * (0.75 * 0.25) + b * (0.25 * 0.25) + cc * (0.75 * 0.75) + d * (0.25 * 0.75);
    assert!(close(m.bilerp(0, Vec2::new(0.375, 0.625)), want));
    // Through the image texture: t is flipped (v = 0.75 is the top row), and with no
    // footprint the finest level is used.
    let tex = ImageTexture {
        mapping: TextureMapping2D::default(),
        mipmap: Arc::new(tiny(WrapMode::Clamp, FilterFunction::Bilinear)),
        scale: 2.0,
        invert: false,
    };
    assert!(close(tex.evaluate(&uv_ctx(0.25, 0.75)), a * 2.0));
    assert!(close(tex.evaluate(&uv_ctx(0.75, 0.25)), d * 2.0));
    let inv = ImageTexture {
        scale: 1.0,
        invert: true,
        ..tex
    };
    assert!(close(
        inv.evaluate(&uv_ctx(0.25, 0.75)),
        Rgb::new(0.0, 1.0, 1.0)
    ));
}

#[test]
fn wrap_modes_outside_the_unit_square() {
    let (a, b) = (Rgb::new(1.0, 0.0, 0.0), Rgb::new(0.0, 1.0, 0.0));
    // st = (0, 0.25): halfway between texel x = −1 and x = 0 of the top row.
    let st = Vec2::new(0.0, 0.25);
    let r = tiny(WrapMode::Repeat, FilterFunction::Bilinear).bilerp(0, st);
    assert!(close(r, (a + b) * 0.5), "repeat {r:?}");
    let r = tiny(WrapMode::Clamp, FilterFunction::Bilinear).bilerp(0, st);
    assert!(close(r, a), "clamp {r:?}");
    let r = tiny(WrapMode::Black, FilterFunction::Bilinear).bilerp(0, st);
    assert!(close(r, a * 0.5), "black {r:?}");
    // Repeat is periodic with period 1.
    let m = tiny(WrapMode::Repeat, FilterFunction::Bilinear);
    for st in [Vec2::new(0.1, 0.3), Vec2::new(0.8, 0.55)] {
        assert!(close(
            m.bilerp(0, st),
            m.bilerp(0, st + Vec2::new(3.0, -2.0))
        ));
    }
    // Octahedral sphere: x = −1 mirrors to x = 1 of the mirrored row (v ↦ h − 1 − v).
    let r = tiny(WrapMode::OctahedralSphere, FilterFunction::Bilinear).bilerp(0, st);
    let d = Rgb::new(1.0, 1.0, 1.0);
    assert!(close(r, (a + d) * 0.5), "octahedral {r:?}");
}

#[test]
fn pyramid_levels_are_box_filtered() {
    let m = tiny(WrapMode::Repeat, FilterFunction::Trilinear);
    assert_eq!(m.n_levels(), 2);
    let top = m.levels[1].texels[0];
    assert!(close(top, Rgb::new(0.5, 0.5, 0.5)));
}

/// A receding plane under a pinhole camera: per pixel (centre ray) the texture value of a
/// fine checkerboard image. Returns the values of the far rows of the image, where one pixel
/// covers many checks, so the box-filtered (true pixel-averaged) value is 1/2.
fn receding_plane_far_values(filter: FilterFunction, use_footprint: bool) -> Vec<f32> {
    let (w, h) = (64u32, 64u32);
    let cam_desc = CameraDesc {
        camera_from_world: Transform::look_at(
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 20.0),
            Vec3::Y,
        )
        .unwrap(),
        kind: CameraKind::Perspective { fov: 40.0 },
        ..Default::default()
    };
    let camera = Camera::from_desc(&cam_desc, (w, h));
    let diff = CameraDifferentials::new(&camera, (w, h), 1);
    // 64×64 texels alternating 0/1, repeated 16 times per unit of u and v.
    let n = 64;
    let texels = (0..n * n)
        .map(|i| Rgb::splat(((i % n + i / n) % 2) as f32))
        .collect();
    let mip = Arc::new(MipMap::new(
        n as u32,
        n as u32,
        texels,
        WrapMode::Repeat,
        filter,
        8.0,
    ));
    let tex = ImageTexture {
        mapping: TextureMapping2D::Uv {
            su: 16.0,
            sv: 16.0,
            du: 0.0,
            dv: 0.0,
        },
        mipmap: mip,
        scale: 1.0,
        invert: false,
    };
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let s = CameraSample {
                p_film: Vec2::new(x as f32 + 0.5, y as f32 + 0.5),
                p_lens: Vec2::splat(0.5),
                time: 0.0,
            };
            let ray: Ray = camera.generate_ray(&s);
            if ray.d.y >= -1e-4 {
                continue;
            }
            let t = -ray.o.y / ray.d.y;
            let p = ray.o + t * ray.d;
            // Far region: beyond 8 units, a pixel spans ≫ 1 check period (1/8 unit / 16).
            if p.z < 8.0 {
                continue;
            }
            let n = Vec3::Y;
            // The plane y = 0 parameterised by u = x, v = z: dp/du = x̂, dp/dv = ẑ.
            let mut si = SurfaceInteraction::new(
                &ray,
                t,
                (p, Vec3::ZERO),
                (n, n),
                Vec2::new(p.x, p.z),
                Vec3::X,
            )
            .with_derivatives(Vec3::Z, Vec3::ZERO, Vec3::ZERO);
            if use_footprint {
                diff.compute(&mut si);
            }
            out.push(tex.evaluate(&TextureEvalContext::from_interaction(&si)).r);
        }
    }
    out
}

fn mean_and_var(v: &[f32]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().map(|&x| x as f64).sum::<f64>() / n;
    let var = v.iter().map(|&x| (x as f64 - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, var)
}

#[test]
fn mip_filtering_removes_aliasing_on_a_receding_checkerboard() {
    // Without a footprint, point lookups see one texel: every far pixel is 0 or 1, so the
    // RMS error against the box-filtered value 1/2 is exactly 1/2 (aliasing).
    let raw = receding_plane_far_values(FilterFunction::Point, false);
    assert!(raw.len() > 200, "{} far pixels", raw.len());
    let rms_raw =
        (raw.iter().map(|&x| (x as f64 - 0.5).powi(2)).sum::<f64>() / raw.len() as f64).sqrt();
    assert!((rms_raw - 0.5).abs() < 1e-6, "rms {rms_raw}");
    for filter in [FilterFunction::Trilinear, FilterFunction::Ewa] {
        let v = receding_plane_far_values(filter, true);
        let (m, var) = mean_and_var(&v);
        let rms =
            (v.iter().map(|&x| (x as f64 - 0.5).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        // The mean agrees with 1/2 within 4 standard errors of the per-pixel spread, and
        // the per-pixel error is a small fraction of the aliased one.
        let se = (var / v.len() as f64).sqrt();
        eprintln!("{filter:?}: {} far pixels, mean {m:.4}, se {se:.4}, rms {rms:.4} (aliased rms {rms_raw:.4})", v.len());
        assert!(
            (m - 0.5).abs() <= 4.0 * se + 1e-3,
            "{filter:?}: mean {m}, se {se}"
        );
        assert!(
            rms < 0.1 * rms_raw,
            "{filter:?}: rms {rms} vs aliased {rms_raw}"
        );
    }
}

#[test]
fn bump_map_tilts_the_normal_by_the_height_gradient() {
    // d(u, v) = h·u·v on the plane z = 0 with u = x, v = y: the displaced surface's normal
    // is ∝ (−∂d/∂u, −∂d/∂v, 1) = (−h v, −h u, 1). Forward differences are exact here
    // because d is linear in each of u and v.
    let h = 0.8f32;
    let disp: FloatTexture = Texture::Bilerp(Box::new(BilerpTexture {
        mapping: TextureMapping2D::default(),
        v00: 0.0,
        v01: 0.0,
        v10: 0.0,
        v11: h,
    }));
    for (u, v) in [(0.3f32, 0.6f32), (0.9, 0.1), (0.5, 0.5)] {
        let ray = Ray {
            o: Vec3::new(u, v, 1.0),
            d: Vec3::new(0.0, 0.0, -1.0),
            time: 0.0,
        };
        let mut si = SurfaceInteraction::new(
            &ray,
            1.0,
            (Vec3::new(u, v, 0.0), Vec3::ZERO),
            (Vec3::Z, Vec3::Z),
            Vec2::new(u, v),
            Vec3::X,
        )
        .with_derivatives(Vec3::Y, Vec3::ZERO, Vec3::ZERO);
        let (dpdu, dpdv) = bump::bump_map(&disp, &si);
        bump::apply_shading(&mut si, dpdu, dpdv);
        let want = Vec3::new(-h * v, -h * u, 1.0).normalize();
        assert!(
            (si.ns - want).length() < 1e-4,
            "at ({u}, {v}): {} vs {want}",
            si.ns
        );
    }
}

#[test]
fn noise_vanishes_on_the_lattice_and_is_bounded() {
    for p in [
        Vec3::ZERO,
        Vec3::new(3.0, -7.0, 12.0),
        Vec3::new(255.0, 1.0, 2.0),
    ] {
        assert_eq!(noise::noise3(p), 0.0);
    }
    let mut x = 0.1234f32;
    for _ in 0..1000 {
        x = (x * 9.7 + 0.31).fract();
        let v = noise::noise(x * 50.0, x * 31.0 - 7.0, x * 11.0);
        assert!(v.abs() <= 1.0, "{v}");
    }
}

#[test]
fn textured_material_parameters_override_the_constants() {
    use crate::desc::{
        MaterialDesc, MaterialKind, MaterialTextures, Roughness, TexType, TextureDesc, TextureKind,
    };
    use crate::material::Material;
    let tex = |ty, v: Rgb| TextureDesc {
        name: String::new(),
        ty,
        kind: TextureKind::Constant { value: v },
        world_from_texture: Transform::IDENTITY,
        loc: Default::default(),
    };
    let mut st = SceneTextures::build(&[
        tex(TexType::Float, Rgb::splat(0.3)),
        tex(TexType::Spectrum, Rgb::new(0.9, 0.5, 0.1)),
    ])
    .unwrap();
    let d = MaterialDesc {
        kind: MaterialKind::Conductor {
            eta: Rgb::WHITE,
            k: Rgb::BLACK,
            reflectance: None,
            roughness: Roughness::default(),
        },
        textures: MaterialTextures {
            params: vec![("vroughness".into(), 0), ("reflectance".into(), 1)],
            ..Default::default()
        },
        ..Default::default()
    };
    let m = Material::from_desc_textured(&d, &mut st, &mut Vec::new()).unwrap();
    let Material::Textured(t) = &m else {
        panic!("not textured: {m:?}");
    };
    match t.kind_at(&TextureEvalContext::default()) {
        MaterialKind::Conductor {
            reflectance,
            roughness,
            ..
        } => {
            assert_eq!(reflectance, Some(Rgb::new(0.9, 0.5, 0.1)));
            assert_eq!((roughness.u, roughness.v), (0.0, 0.3));
        }
        k => panic!("{k:?}"),
    }
    // A float texture where a spectrum is needed is an error naming the parameter.
    let bad = MaterialDesc {
        textures: MaterialTextures {
            params: vec![("reflectance".into(), 0)],
            ..Default::default()
        },
        ..Default::default()
    };
    let e = Material::from_desc_textured(&bad, &mut st, &mut Vec::new()).unwrap_err();
    assert!(
        e.contains("\"reflectance\" needs a spectrum texture"),
        "{e}"
    );
}

/// Level 0 of the pyramid of a one-row image, red channel.
fn resized_row(row: &[f32], wrap: WrapMode) -> Vec<f32> {
    let texels = row.iter().map(|&v| Rgb::splat(v)).collect();
    let mip = MipMap::new(
        row.len() as u32,
        1,
        texels,
        wrap,
        FilterFunction::Bilinear,
        8.0,
    );
    mip.levels[0].texels.iter().map(|t| t[0]).collect()
}

#[test]
fn non_power_of_two_images_are_resampled_with_pbrt_windowed_sinc() {
    // Expected values from pbrt-v4's ResampleWeights/FloatResizeUp formulas evaluated
    // independently (in f64): Lanczos radius 2, τ 2, four normalised taps per texel.
    let got = resized_row(&[0.2, 0.9, 0.4], WrapMode::Clamp);
    let want = [0.158_067_15, 0.693_184_1, 0.780_047_5, 0.370_047_96];
    assert_eq!(got.len(), 4);
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-5, "{got:?} vs {want:?}");
    }
    // An impulse with repeat wrap: the negative lobe (−0.1198) is clamped to zero.
    let got = resized_row(&[1.0, 0.0, 0.0], WrapMode::Repeat);
    let want = [0.965_168_6, 0.392_065_04, 0.0, 0.099_025_1];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-5, "{got:?} vs {want:?}");
    }
    // Normalised weights keep a constant image constant, and a power-of-two axis is left
    // as it is (its taps are 0, 1, 0, 0).
    let mip = MipMap::new(
        3,
        4,
        (0..12).map(|i| Rgb::splat(0.25 + (i / 3) as f32)).collect(),
        WrapMode::Clamp,
        FilterFunction::Bilinear,
        8.0,
    );
    let l0 = &mip.levels[0];
    assert_eq!((l0.width, l0.height), (4, 4));
    for y in 0..4 {
        for x in 0..4 {
            let v = l0.texels[(y * 4 + x) as usize][0];
            assert!((v - (0.25 + y as f32)).abs() < 1e-5, "({x}, {y}): {v}");
        }
    }
}

/// The one-float pyramid of an alpha channel filters exactly as the RGB pyramid does on a
/// grey image with the same values (same levels, bilinear weights and wraps), and the
/// MASK cutoff applies after the filtered lookup.
#[test]
fn alpha_pyramid_matches_grey_rgb_and_cutoff_follows_the_lookup() {
    let vals = [0.0f32, 1.0, 0.25, 0.75, 0.5, 0.125];
    for wrap in [WrapMode::Repeat, WrapMode::Clamp, WrapMode::Black] {
        for filter in [
            FilterFunction::Point,
            FilterFunction::Bilinear,
            FilterFunction::Trilinear,
            FilterFunction::Ewa,
        ] {
            let a = MipMap::new(3, 2, vals.to_vec(), wrap, filter, 8.0);
            let g = MipMap::new(3, 2, vals.map(Rgb::splat).to_vec(), wrap, filter, 8.0);
            assert_eq!(a.n_levels(), g.n_levels());
            for (s, t, w) in [(0.3, 0.7, 0.0), (0.9, 0.1, 0.02), (-0.2, 1.3, 0.3)] {
                let (st, d0, d1) = (Vec2::new(s, t), Vec2::new(w, 0.0), Vec2::new(0.0, w));
                let (x, y) = (a.filter(st, d0, d1), g.filter(st, d0, d1));
                assert!(
                    (x - y.r).abs() < 1e-6,
                    "{wrap:?} {filter:?} at {st}: {x} vs {y:?}"
                );
            }
        }
    }
    // Texels 0 | 1 across u: at u = 0.5 bilinear gives 0.5; × scale 0.8 = 0.4.
    let mip = Arc::new(MipMap::new(
        2,
        1,
        vec![0.0f32, 1.0],
        WrapMode::Clamp,
        FilterFunction::Bilinear,
        8.0,
    ));
    let tex = |cutoff| AlphaImageTexture {
        mapping: TextureMapping2D::Uv {
            su: 1.0,
            sv: 1.0,
            du: 0.0,
            dv: 0.0,
        },
        mipmap: mip.clone(),
        scale: 0.8,
        cutoff,
    };
    let at = uv_ctx(0.5, 0.5);
    assert!((tex(None).evaluate(&at) - 0.4).abs() < 1e-6);
    assert_eq!(tex(Some(0.4)).evaluate(&at), 1.0);
    assert_eq!(tex(Some(0.41)).evaluate(&at), 0.0);
}
