//! Object instancing: a scene drawn through `ObjectInstance` answers every ray query as the
//! same scene written out shape by shape (the flattening pbrt-v4 defines: instance CTM times
//! the shapes' own CTMs), and instances share one copy of the object's geometry.

use glint::geometry::Ray;
use glint::glam::Vec3;
use glint::math::XorShift64Star;
use glint::scene::{BuildOptions, Scene};
use glint_io::parse_pbrt_str;
use std::path::Path;

const MESHES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/meshes/");

/// [`XorShift64Star`] from a fixed seed, with the draws these tests need.
struct Rng(XorShift64Star);
impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(XorShift64Star(seed))
    }
    fn f32(&mut self) -> f32 {
        self.0.next_f32()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.f32(), self.f32(), self.f32()) * 2.0 - 1.0;
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}

/// The object body: a bunny, and with `quadrics` a partial sphere, an annulus and a
/// cylinder, each under its own transform inside the definition, with two materials.
fn object_body(quadrics: bool) -> String {
    let body = format!(
        r#"Material "diffuse"
AttributeBegin
  Scale 10 10 10
  # The full-resolution scan: the lower-resolution ones contain duplicate faces, whose
  # hits tie and may come back in either order.
  Shape "plymesh" "string filename" "{m}stanford-bunny/bun_zipper.ply"
AttributeEnd
Material "conductor"
AttributeBegin
  Translate 2 0.5 0
  Shape "sphere" "float radius" 0.6 "float zmin" -0.3 "float phimax" 300
AttributeEnd
AttributeBegin
  Translate -2 0 0
  Rotate 70 1 0 0
  Shape "disk" "float radius" 0.8 "float innerradius" 0.3
  Shape "cylinder" "float radius" 0.4 "float zmin" -0.5 "float zmax" 0.5
AttributeEnd
"#,
        m = MESHES
    );
    if quadrics {
        body
    } else {
        body[..body.find("Material \"conductor\"").unwrap()].to_string()
    }
}

/// Instance transforms: translation, rotation, non-uniform scale, a mirror (last).
const PLACEMENTS: [&str; 5] = [
    "Translate 0 0 0",
    "Translate 0 4 0\nRotate 30 1 1 0",
    "Translate 5 0 -3\nScale 1 2 0.5",
    "Translate 0 -4 1\nRotate 200 0 0 1\nScale 0.5 0.5 0.5",
    "Translate -5 1 2\nScale -1 1 1",
];

fn build(src: &str) -> Scene {
    let s = parse_pbrt_str(src, "t.pbrt", Path::new("/")).expect("parses");
    Scene::build(&s.desc, &BuildOptions::default())
        .expect("builds")
        .0
}

fn instanced(placements: &[&str], quadrics: bool) -> Scene {
    let mut src = format!(
        "WorldBegin\nObjectBegin \"o\"\n{}ObjectEnd\n",
        object_body(quadrics)
    );
    for p in placements {
        src += &format!("AttributeBegin\n{p}\nObjectInstance \"o\"\nAttributeEnd\n");
    }
    build(&src)
}

fn flattened(placements: &[&str], quadrics: bool) -> Scene {
    let mut src = "WorldBegin\n".to_string();
    for p in placements {
        src += &format!(
            "AttributeBegin\n{p}\n{}AttributeEnd\n",
            object_body(quadrics)
        );
    }
    build(&src)
}

#[test]
fn instances_answer_every_ray_as_the_flattened_scene() {
    // Quadrics under rotations and scales.
    let p = &PLACEMENTS[..4];
    compare(&instanced(p, true), &flattened(p, true), p.len());
}

/// With a mirroring instance, meshes agree too. (Quadrics do not, and need not: pbrt-v4 flips
/// a quadric's normal when its own CTM swaps handedness but carries an instance's normals by
/// the inverse transpose; glint follows pbrt-v4 in both, so a mirrored sphere written out
/// has the opposite normal of a mirrored instance of it.)
#[test]
fn mirrored_mesh_instances_answer_every_ray_as_the_flattened_scene() {
    compare(
        &instanced(&PLACEMENTS, false),
        &flattened(&PLACEMENTS, false),
        PLACEMENTS.len(),
    );
}

fn compare(inst: &Scene, flat: &Scene, n_instances: usize) {
    assert!(inst.shapes.meshes.is_empty() && inst.prims.is_empty());
    assert_eq!(inst.instances.len(), n_instances);
    assert_eq!(inst.objects.len(), 1);
    assert_eq!(flat.instances.len(), 0);
    let (bi, bf) = (inst.bounds, flat.bounds);
    // Instance bounds are boxes around transformed boxes: they contain the exact bounds.
    assert!(bi.min.cmple(bf.min + 1e-3).all() && bi.max.cmpge(bf.max - 1e-3).all());
    assert!((bi.min - bf.min).abs().max_element() < 1.0, "{bi:?} {bf:?}");

    let (c, r) = bf.bounding_sphere();
    let mut rng = Rng::new(0x1234_5678_9abc_def1);
    let (mut hits, mut blocked) = (0, 0);
    for i in 0..40_000 {
        // Origins on the bounding sphere towards random points inside it.
        let o = c + rng.unit() * r * 1.5;
        let target = c + rng.unit() * r * rng.f32();
        // Unnormalised directions of varying length: t must keep its meaning.
        let ray = Ray::new(o, (target - o) * (0.25 + 2.0 * rng.f32()));
        let a = inst.intersect(&ray, f32::INFINITY, None);
        let b = flat.intersect(&ray, f32::INFINITY, None);
        match (a, b) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                hits += 1;
                let rel = (a.t - b.t).abs() / b.t;
                assert!(rel < 1e-4, "ray {i}: t {} vs {}", a.t, b.t);
                let dp = (a.p - b.p).abs().max_element();
                assert!(dp < 1e-3, "ray {i}: p {} vs {}", a.p, b.p);
                assert!(
                    a.n.dot(b.n) > 0.9999,
                    "ray {i}: n {} vs {} at {} ns {} {} wo {}",
                    a.n,
                    b.n,
                    a.p,
                    a.ns,
                    b.ns,
                    a.wo
                );
                assert!(a.ns.dot(b.ns) > 0.999, "ray {i}: ns {} vs {}", a.ns, b.ns);
                assert!((a.wo - b.wo).length() < 1e-5);
                // The flattened file repeats the Material directives, so compare materials,
                // not indices.
                assert_eq!(
                    format!("{:?}", inst.materials[a.material as usize]),
                    format!("{:?}", flat.materials[b.material as usize]),
                    "ray {i}"
                );
                assert!((a.uv - b.uv).abs().max_element() < 1e-3, "ray {i}");
                // The error bound must cover the difference between the two computations.
                assert!(a.p_error.max_element() > 0.0);
                // A shadow segment to the hit, stopped just short, is unblocked in both.
                let t_hit = b.t * 0.999;
                assert_eq!(
                    inst.intersect_p(&ray, t_hit, None),
                    flat.intersect_p(&ray, t_hit, None),
                    "ray {i}: shadow query short of the hit"
                );
                assert!(inst.intersect_p(&ray, b.t * 1.001, None), "ray {i}");
                blocked += 1;
            }
            (a, b) => panic!(
                "ray {i}: instanced hit {:?}, flattened hit {:?}",
                a.map(|s| s.t),
                b.map(|s| s.t)
            ),
        }
    }
    // The test means something only if many rays hit, on several instances.
    assert!(hits > 3_000 && blocked == hits, "{hits} hits");
}

#[test]
fn instances_share_the_objects_geometry() {
    let n = 10_000;
    let mut src = format!(
        "WorldBegin\nObjectBegin \"bunny\"\nShape \"plymesh\" \"string filename\" \"{MESHES}stanford-bunny/bun_zipper.ply\"\nObjectEnd\n"
    );
    for i in 0..n {
        src += &format!(
            "AttributeBegin\nTranslate {} 0 {}\nObjectInstance \"bunny\"\nAttributeEnd\n",
            (i % 100) as f32 * 0.3,
            (i / 100) as f32 * 0.3
        );
    }
    let s = build(&src);
    assert_eq!(s.instances.len(), n);
    assert_eq!(s.objects.len(), 1);
    // One bunny's triangles in total, not 10,000 copies.
    assert_eq!(s.objects[0].triangle_count(), 69_451);
    assert_eq!(s.triangle_count(), 0);
    let object_bytes = s.objects[0].memory_bytes();
    let instance_bytes = s.instances.capacity() * std::mem::size_of::<glint::instance::Instance>()
        + s.instance_accel.info().memory_bytes;
    // Each instance costs a transform, bounds and its share of the top-level BVH — far less
    // than the ~70 bytes per triangle a copy of the bunny would cost.
    assert!(
        instance_bytes / n < 400,
        "{} bytes per instance",
        instance_bytes / n
    );
    assert!(object_bytes > 69_451 * 30, "object {object_bytes} bytes");
    // Rays down the grid hit bunnies.
    let ray = Ray::new(Vec3::new(15.0, 50.0, 15.0), Vec3::new(0.0, -1.0, 0.0));
    assert!(s.intersect(&ray, f32::INFINITY, None).is_some());
}
