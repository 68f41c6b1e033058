//! Every random number is a pure function of (seed, pixel, sample index, dimension), so the
//! image is bit-identical for any thread count and tile size, and a crop renders exactly the
//! pixels of the full image.

mod common;
use common::*;
use glint::render::PathLoop;

#[test]
fn same_bits_for_one_and_two_threads_and_any_tile_size() {
    let scene = shared_data("refs/whitted/scene.pbrt");
    let base = Opts {
        threads: 1,
        tile_size: 16,
        ..Opts::default()
    }
    .spp(4);
    let a = render_file(&scene, &base);
    for (threads, tile) in [(2, 16), (2, 7), (1, 64)] {
        let b = render_file(
            &scene,
            &Opts {
                threads,
                tile_size: tile,
                ..base.clone()
            },
        );
        assert!(
            a.rgb
                .iter()
                .zip(&b.rgb)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "image differs with {threads} threads and tile size {tile}"
        );
    }
    // A different seed changes the image: the test can fail.
    let mut other = base.clone();
    other.build.seed = Some(12345);
    let c = render_file(&scene, &other);
    assert!(a
        .rgb
        .iter()
        .zip(&c.rgb)
        .any(|(x, y)| x.to_bits() != y.to_bits()));
}

#[test]
fn path_tracing_is_deterministic_across_threads_too() {
    let scene = shared_data("refs/cornell/scene.pbrt");
    let o1 = Opts {
        threads: 1,
        tile_size: 8,
        ..Opts::default()
    }
    .spp(2);
    let o2 = Opts {
        threads: 2,
        tile_size: 13,
        ..o1.clone()
    };
    let a = render_file(&scene, &o1);
    let b = render_file(&scene, &o2);
    assert!(a
        .rgb
        .iter()
        .zip(&b.rgb)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn linear_scan_and_bvh_render_the_same_image() {
    // The BVH changes the cost per ray, not the answer: closest hits are the same
    // primitives, so the images agree bit for bit.
    let scene = shared_data("refs/whitted/scene.pbrt");
    let o = Opts::default().spp(2);
    let a = render_file(&scene, &o);
    let b = render_file(&scene, &o.clone().accel(glint::accel::AccelKind::None));
    let differing = a
        .rgb
        .iter()
        .zip(&b.rgb)
        .filter(|(x, y)| x.to_bits() != y.to_bits())
        .count();
    assert_eq!(differing, 0);
    assert!(b.stats.counters.camera_rays > 0);
}

/// The path integrator's wavefront loop renders exactly the one-path-at-a-time loop's
/// image: diffuse (cornell), glass and metal (spheres), and glossy multi-light scenes, and
/// a scene with pbrt-v4's default `volpath` and no media (killeroo-simple), which the
/// wavefront renders as `path`.
#[test]
fn wavefront_paths_render_the_same_bits_as_one_path_at_a_time() {
    for (rel, spp) in [
        ("bench/cornell-256/scene.pbrt", 4),
        ("refs/spheres/scene.pbrt", 2),
        ("pbrt-v4/bitterli-veach-mis/scene-v4.pbrt", 1),
        ("pbrt-v4/pbrt-v4-scenes-killeroos/killeroo-simple.pbrt", 1),
    ] {
        let scene = shared_data(rel);
        let one = Opts {
            path_loop: PathLoop::OnePath,
            ..Opts::default()
        }
        .spp(spp);
        let a = render_file(&scene, &one);
        let b = render_file(
            &scene,
            &Opts {
                path_loop: PathLoop::Wavefront,
                ..one.clone()
            },
        );
        assert!(a.rgb.iter().any(|&x| x > 0.0), "{rel}: black image");
        assert!(
            a.rgb
                .iter()
                .zip(&b.rgb)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{rel}: the wavefront image differs"
        );
        assert!(
            a.variance
                .iter()
                .zip(&b.variance)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{rel}: the wavefront variance differs"
        );
    }
}
