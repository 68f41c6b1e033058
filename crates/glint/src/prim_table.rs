//! The primitive table: what the accelerator's primitive index `p` stands for (which shape,
//! material, area light and alpha texture), stored as runs instead of one record per
//! primitive.
//!
//! Every triangle of a mesh shares the mesh's material and alpha, its triangle index is its
//! offset in the mesh, and (pbrt-v4 makes one `DiffuseAreaLight` per triangle, created in
//! triangle order) its light index is the mesh's first light plus that same offset. So one
//! run `{ first, shape, material, alpha, light_base }` describes a whole mesh, and a
//! 871k-triangle dragon needs one 24-byte run instead of 871k 24-byte records. Quadrics are
//! runs too; consecutive quadrics of one kind with consecutive indices, equal material and
//! alpha, and consecutive lights (or none) share a run.

use crate::light::AreaShape;

/// "No light" / "no alpha texture".
pub const NONE: u32 = u32::MAX;

/// One intersectable primitive, as looked up from a [`PrimTable`]. Triangles are addressed by
/// (mesh, triangle).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Prim {
    pub shape: AreaShape,
    pub material: u32,
    /// Index of this primitive's area light, or `u32::MAX`.
    pub light: u32,
    /// Index into `Scene::alphas` of this primitive's alpha texture, or `u32::MAX`.
    pub alpha: u32,
    /// Index into `Scene::medium_interfaces` when the primitive separates two media, else
    /// `u32::MAX`.
    pub medium: u32,
}

/// What a run's primitives are: element `k` of the run is triangle/patch `k` of a mesh, or
/// quadric `index + k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunShape {
    Mesh(u32),
    Bilinear(u32),
    Sphere(u32),
    Disk(u32),
    Cylinder(u32),
}

impl RunShape {
    /// The shape of element `k` of the run.
    #[inline]
    fn element(self, k: u32) -> AreaShape {
        match self {
            RunShape::Mesh(mesh) => AreaShape::Triangle { mesh, tri: k },
            RunShape::Bilinear(mesh) => AreaShape::Bilinear { mesh, patch: k },
            RunShape::Sphere(i) => AreaShape::Sphere(i + k),
            RunShape::Disk(i) => AreaShape::Disk(i + k),
            RunShape::Cylinder(i) => AreaShape::Cylinder(i + k),
        }
    }

    /// The run shape whose element `count` follows `self`'s last element, when elements of
    /// quadrics continue by index (a mesh's run never continues: the next mesh starts at
    /// triangle 0 again).
    fn continued(self, count: u32) -> Option<RunShape> {
        match self {
            RunShape::Mesh(_) | RunShape::Bilinear(_) => None,
            RunShape::Sphere(i) => Some(RunShape::Sphere(i + count)),
            RunShape::Disk(i) => Some(RunShape::Disk(i + count)),
            RunShape::Cylinder(i) => Some(RunShape::Cylinder(i + count)),
        }
    }
}

/// Consecutive primitives `first..first + count` from one shape (or consecutive quadrics) with
/// one material and alpha.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Run {
    first: u32,
    shape: RunShape,
    material: u32,
    alpha: u32,
    medium: u32,
    /// Light of the run's element 0; element `k` has light `light_base + k`. [`NONE`] when
    /// the run does not emit.
    light_base: u32,
}

/// [`PrimTable::push`] would pass `u32::MAX` primitives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TooManyPrimitives;

/// The primitives of the world or of one instanced object, as runs sorted by `first`.
#[derive(Clone, Debug, Default)]
pub struct PrimTable {
    runs: Vec<Run>,
    /// Total number of primitives (the end of the last run).
    len: u32,
    /// For each bucket `b` of `2^bucket_shift` primitives from `b << bucket_shift`, the runs
    /// holding its first and its last primitive: built by [`PrimTable::shrink_to_fit`]
    /// where there is more than one run, so that `get` searches only the runs one bucket
    /// spans (usually none) instead of all of them (three steps for every hit on a Cornell
    /// box's eight meshes). Empty: `get` searches every run.
    bucket_run: Vec<[u32; 2]>,
    bucket_shift: u32,
}

impl PrimTable {
    pub fn new() -> PrimTable {
        PrimTable::default()
    }

    /// Appends `count` primitives: the elements of `shape` (triangles/patches `0..count` of a
    /// mesh, or quadrics `i..i + count`), all with `material` and `alpha`, with lights
    /// `light_base..light_base + count` or none when `light_base` is [`NONE`]. Merges with the
    /// previous run when the new primitives continue it exactly. `count` 0 adds nothing.
    /// Fails, adding nothing, when the table would hold `u32::MAX` primitives or more
    /// (primitive indices are `u32`).
    pub fn push(
        &mut self,
        shape: RunShape,
        count: u32,
        material: u32,
        alpha: u32,
        light_base: u32,
        medium: u32,
    ) -> Result<(), TooManyPrimitives> {
        if count == 0 {
            return Ok(());
        }
        // Buckets of a finished table would no longer cover it.
        self.bucket_run.clear();
        let first = self.len;
        self.len = first
            .checked_add(count)
            .filter(|&n| n != u32::MAX)
            .ok_or(TooManyPrimitives)?;
        if let Some(last) = self.runs.last() {
            let n = first - last.first;
            let light_continues = match (last.light_base, light_base) {
                (NONE, NONE) => true,
                (NONE, _) | (_, NONE) => false,
                (a, b) => a.checked_add(n) == Some(b),
            };
            if last.shape.continued(n) == Some(shape)
                && last.material == material
                && last.alpha == alpha
                && last.medium == medium
                && light_continues
            {
                return Ok(());
            }
        }
        self.runs.push(Run {
            first,
            shape,
            material,
            alpha,
            medium,
            light_base,
        });
        Ok(())
    }

    /// Once building is done: releases spare capacity and builds the buckets `get` starts
    /// from (four to eight per run).
    pub fn shrink_to_fit(&mut self) {
        self.runs.shrink_to_fit();
        self.bucket_run = Vec::new();
        if self.runs.len() < 2 {
            return;
        }
        // At least four buckets per run, so that most buckets lie within one run.
        let mut shift = 0;
        while (self.len >> (shift + 1)) as usize >= 4 * self.runs.len() {
            shift += 1;
        }
        let buckets = ((self.len - 1) >> shift) as usize + 1;
        // The last primitive's run, not the next bucket's first's: a bucket ending where a
        // run ends then spans one run, and `get` takes its branch-free case (with buckets
        // of one primitive, as on a Cornell box, every time).
        let run_of = |p: u32| (self.runs.partition_point(|r| r.first <= p) - 1) as u32;
        self.bucket_run = (0..buckets)
            .map(|b| {
                let first = (b as u32) << shift;
                let last = first.saturating_add((1u32 << shift) - 1).min(self.len - 1);
                [run_of(first), run_of(last)]
            })
            .collect();
        self.bucket_shift = shift;
    }

    /// Number of primitives.
    #[inline]
    pub fn len(&self) -> usize {
        self.len as usize
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of runs.
    pub fn run_count(&self) -> usize {
        self.runs.len()
    }

    /// Heap bytes held by the table.
    pub fn memory_bytes(&self) -> usize {
        self.runs.capacity() * std::mem::size_of::<Run>()
            + self.bucket_run.capacity() * std::mem::size_of::<[u32; 2]>()
    }

    /// Primitive `p` (< `len()`). O(1) when the table is one run (a scene of one mesh, or
    /// any instanced object made of one mesh) and usually when its buckets are built,
    /// otherwise a binary search over run starts; never allocates. Always inlined: out of
    /// line, its result came back through memory, written by narrow stores that the
    /// callers' wider copies could not forward from (about 1 % of cornell-256's time).
    #[inline(always)]
    pub fn get(&self, p: u32) -> Prim {
        debug_assert!(p < self.len, "primitive {p} of {}", self.len);
        let run = if self.runs.len() == 1 {
            &self.runs[0]
        } else if let Some(&[lo, hi]) = self.bucket_run.get((p >> self.bucket_shift) as usize) {
            // p's run is the last starting at or before p among those from the run of the
            // bucket's first primitive to the run of its last.
            let (lo, hi) = (lo as usize, hi as usize);
            let i = if lo == hi {
                lo
            } else {
                lo + self.runs[lo + 1..=hi].partition_point(|r| r.first <= p)
            };
            &self.runs[i]
        } else {
            // The last run starting at or before p; runs[0].first == 0, so the count ≥ 1.
            let i = self.runs.partition_point(|r| r.first <= p);
            &self.runs[i - 1]
        };
        let k = p - run.first;
        Prim {
            shape: run.shape.element(k),
            material: run.material,
            light: if run.light_base == NONE {
                NONE
            } else {
                run.light_base + k
            },
            alpha: run.alpha,
            medium: run.medium,
        }
    }

    /// Every primitive in index order.
    pub fn iter(&self) -> impl Iterator<Item = Prim> + '_ {
        (0..self.len).map(|p| self.get(p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A shape as `build_shapes` sees it, for building the reference table the old way.
    #[derive(Clone, Copy)]
    struct Spec {
        shape: RunShape,
        count: u32,
        material: u32,
        alpha: u32,
        emissive: bool,
    }

    fn spec(shape: RunShape, count: u32, material: u32, alpha: u32, emissive: bool) -> Spec {
        Spec {
            shape,
            count,
            material,
            alpha,
            emissive,
        }
    }

    /// The old per-primitive construction: one `Prim` per element, lights numbered by a
    /// counter in creation order.
    fn reference(specs: &[Spec]) -> Vec<Prim> {
        let mut prims = Vec::new();
        let mut lights = 0u32;
        for s in specs {
            for k in 0..s.count {
                let shape = match s.shape {
                    RunShape::Mesh(mesh) => AreaShape::Triangle { mesh, tri: k },
                    RunShape::Bilinear(mesh) => AreaShape::Bilinear { mesh, patch: k },
                    RunShape::Sphere(i) => AreaShape::Sphere(i + k),
                    RunShape::Disk(i) => AreaShape::Disk(i + k),
                    RunShape::Cylinder(i) => AreaShape::Cylinder(i + k),
                };
                let light = if s.emissive {
                    lights += 1;
                    lights - 1
                } else {
                    NONE
                };
                prims.push(Prim {
                    shape,
                    material: s.material,
                    light,
                    alpha: s.alpha,
                    medium: NONE,
                });
            }
        }
        prims
    }

    fn table(specs: &[Spec]) -> PrimTable {
        let mut t = PrimTable::new();
        let mut lights = 0u32;
        for s in specs {
            let base = if s.emissive { lights } else { NONE };
            if s.emissive {
                lights += s.count;
            }
            t.push(s.shape, s.count, s.material, s.alpha, base, NONE)
                .unwrap();
        }
        t
    }

    /// The table of `specs` against the reference, while building (every run searched)
    /// and finished (from its buckets).
    fn check(specs: &[Spec]) -> PrimTable {
        let want = reference(specs);
        let mut t = table(specs);
        for finished in [false, true] {
            if finished {
                t.shrink_to_fit();
            }
            assert_eq!(t.len(), want.len());
            for (p, w) in want.iter().enumerate() {
                assert_eq!(t.get(p as u32), *w, "primitive {p}, finished {finished}");
            }
            assert!(t.iter().eq(want.iter().copied()));
        }
        t
    }

    #[test]
    fn uneven_runs_are_found_from_their_buckets() {
        use RunShape::*;
        // A large mesh and many one-sphere runs (a bucket spanning many runs), meshes of
        // every small size (runs starting anywhere in a bucket), and a mesh at the end.
        let mut specs = vec![spec(Mesh(0), 1000, 0, NONE, false)];
        specs.extend((0..40).map(|i| spec(Sphere(2 * i), 1, 0, NONE, false)));
        specs.extend((1..30).map(|i| spec(Mesh(i), i, i % 3, NONE, i % 2 == 0)));
        specs.push(spec(Mesh(30), 77, 1, NONE, true));
        let mut t = check(&specs);
        assert_eq!(t.run_count(), specs.len());
        assert!(!t.bucket_run.is_empty());
        // Adding after finishing falls back to searching every run.
        t.push(Disk(0), 3, 0, NONE, NONE, NONE).unwrap();
        assert!(t.bucket_run.is_empty());
        assert_eq!(t.get(t.len() as u32 - 1).shape, AreaShape::Disk(2));
    }

    #[test]
    fn buckets_ending_with_their_runs_span_one_run() {
        use RunShape::*;
        // A Cornell box's eight meshes (36 triangles): buckets of one primitive, each within
        // one run, so no lookup searches; the last primitive of every run included.
        let sizes = [2, 2, 2, 2, 2, 2, 12, 12];
        let specs: Vec<_> = (0..8)
            .map(|i| spec(Mesh(i), sizes[i as usize], 0, NONE, false))
            .collect();
        let t = check(&specs);
        assert_eq!(t.bucket_shift, 0);
        assert_eq!(t.bucket_run.len(), 36);
        assert!(
            t.bucket_run.iter().all(|&[lo, hi]| lo == hi),
            "{:?}",
            t.bucket_run
        );
    }

    #[test]
    fn mixed_list_matches_per_primitive_table() {
        use RunShape::*;
        // Meshes with and without lights, spheres (one merging run, one broken by a material
        // change, one by alpha, one by an emitter), disks, cylinders, bilinear patches, an
        // empty mesh, alpha on a mesh.
        let specs = [
            spec(Mesh(0), 5, 0, NONE, false),
            spec(Mesh(1), 3, 1, NONE, true),
            spec(Sphere(0), 1, 2, NONE, false),
            spec(Sphere(1), 1, 2, NONE, false),
            spec(Sphere(2), 1, 3, NONE, false),
            spec(Sphere(3), 1, 3, 0, false),
            spec(Sphere(4), 1, 3, 0, true),
            spec(Sphere(5), 1, 3, 0, true),
            spec(Mesh(2), 0, 0, NONE, true),
            spec(Bilinear(0), 4, 1, 1, false),
            spec(Bilinear(1), 2, 1, 1, true),
            spec(Disk(0), 1, 0, NONE, true),
            spec(Cylinder(0), 1, 0, NONE, false),
            spec(Cylinder(1), 1, 0, NONE, false),
            spec(Mesh(3), 7, 2, 2, false),
            spec(Mesh(4), 2, 2, 2, false),
            spec(Disk(1), 1, 0, NONE, true),
        ];
        let t = check(&specs);
        // Spheres 0–1 merge, 4–5 merge (consecutive lights), cylinders 0–1 merge; meshes
        // never merge and the empty mesh adds nothing.
        assert_eq!(t.run_count(), specs.len() - 1 - 3);
    }

    #[test]
    fn runs_do_not_merge_across_gaps() {
        use RunShape::*;
        // Same material and alpha, but the sphere indices, the lights or the kinds do not
        // continue: each is its own run.
        let t = check(&[
            spec(Sphere(0), 1, 0, NONE, false),
            spec(Sphere(2), 1, 0, NONE, false),
            spec(Disk(3), 1, 0, NONE, false),
            spec(Cylinder(4), 1, 0, NONE, true),
            spec(Cylinder(5), 1, 0, NONE, false),
            spec(Cylinder(6), 1, 0, NONE, true),
        ]);
        assert_eq!(t.run_count(), 6);
        // Lights that do not follow on from the previous run's.
        let mut t = PrimTable::new();
        t.push(Sphere(0), 1, 0, NONE, 0, NONE).unwrap();
        t.push(Sphere(1), 1, 0, NONE, 2, NONE).unwrap();
        // A different medium interface starts a new run too.
        t.push(Sphere(2), 1, 0, NONE, NONE, 0).unwrap();
        t.push(Sphere(3), 1, 0, NONE, NONE, 1).unwrap();
        assert_eq!(t.get(3).medium, 1);
        assert_eq!(t.get(2).medium, 0);
        assert_eq!(t.get(1).medium, NONE);
        assert_eq!(t.run_count(), 4);
        assert_eq!(t.get(1).light, 2);
    }

    #[test]
    fn single_mesh_is_one_run() {
        let mut t = check(&[spec(RunShape::Mesh(0), 1000, 4, NONE, true)]);
        t.shrink_to_fit();
        assert_eq!(t.run_count(), 1);
        assert_eq!(t.memory_bytes(), std::mem::size_of::<Run>());
        assert_eq!(
            t.get(999),
            Prim {
                shape: AreaShape::Triangle { mesh: 0, tri: 999 },
                material: 4,
                light: 999,
                alpha: NONE,
                medium: NONE,
            }
        );
    }

    #[test]
    fn index_overflow_is_an_error() {
        let mut t = PrimTable::new();
        t.push(RunShape::Mesh(0), u32::MAX - 1, 0, NONE, NONE, NONE)
            .unwrap();
        assert_eq!(
            t.push(RunShape::Sphere(0), 1, 0, NONE, NONE, NONE),
            Err(TooManyPrimitives)
        );
        assert_eq!(t.len(), (u32::MAX - 1) as usize);
        assert_eq!(t.run_count(), 1);
        assert_eq!(
            t.get(u32::MAX - 2).shape,
            AreaShape::Triangle {
                mesh: 0,
                tri: u32::MAX - 2
            }
        );
    }

    #[test]
    fn empty_table() {
        let t = PrimTable::new();
        assert!(t.is_empty());
        assert_eq!(t.len(), 0);
        assert_eq!(t.iter().count(), 0);
    }

    /// The table `Scene::build` makes, against the old per-primitive construction written
    /// out from the description: one `Prim` per triangle/patch/quadric in shape order, shape
    /// indices counted per kind, alpha textures numbered in shape order (world first, then
    /// objects), one area light per element numbered in creation order. Each light must also
    /// be the light of that very primitive's shape.
    #[test]
    fn scene_build_matches_per_primitive_construction() {
        use crate::desc::{
            AreaLightDesc, BilinearMeshDesc, InstanceDesc, MaterialDesc, ObjectDesc, SceneDesc,
            ShapeDesc, ShapeGeom, TexInput, TriangleMeshDesc,
        };
        use crate::light::Light;
        use crate::math::{Rgb, Transform};
        use crate::scene::{BuildOptions, Scene};
        use glam::{Vec2, Vec3};

        let strip = |n: u32, x: f32| {
            // n triangles of a strip along +x, offset by x.
            let positions = (0..n + 2)
                .map(|i| Vec3::new(x + (i / 2) as f32, (i % 2) as f32, 1.0))
                .collect();
            let indices = (0..n).flat_map(|i| [i, i + 1, i + 2]).collect();
            ShapeGeom::TriangleMesh(TriangleMeshDesc {
                tangents: Vec::new(),
                positions,
                indices,
                ..Default::default()
            })
        };
        let patches = ShapeGeom::BilinearMesh(BilinearMeshDesc {
            positions: (0..6)
                .map(|i| Vec3::new((i / 2) as f32, (i % 2) as f32, 3.0))
                .collect(),
            normals: Vec::new(),
            uvs: Vec::<Vec2>::new(),
            indices: vec![0, 2, 1, 3, 2, 4, 3, 5],
        });
        let sphere = ShapeGeom::Sphere {
            radius: 0.5,
            z_min: -0.5,
            z_max: 0.5,
            phi_max: 360.0,
        };
        let disk = ShapeGeom::Disk {
            height: 0.0,
            radius: 1.0,
            inner_radius: 0.0,
            phi_max: 360.0,
        };
        let cylinder = ShapeGeom::Cylinder {
            radius: 1.0,
            z_min: -1.0,
            z_max: 1.0,
            phi_max: 360.0,
        };
        let light = Some(AreaLightDesc {
            l: Rgb::splat(1.0),
            scale: 1.0,
            two_sided: false,
            power: None,
            image: None,
            loc: Default::default(),
        });
        let shape = |geom: ShapeGeom, material: u32, emits: bool, alpha: Option<f32>| ShapeDesc {
            geom,
            world_from_object: Transform::translate(Vec3::new(0.0, 0.0, 5.0)),
            reverse_orientation: false,
            material,
            area_light: if emits { light.clone() } else { None },
            alpha: alpha.map(TexInput::float),
            media: Default::default(),
            loc: Default::default(),
        };
        let shapes = vec![
            shape(strip(3, 0.0), 0, false, None),
            shape(sphere.clone(), 1, true, None),
            shape(strip(2, 5.0), 2, true, Some(0.5)),
            shape(sphere.clone(), 1, false, None),
            shape(sphere.clone(), 1, false, None),
            shape(patches, 0, true, None),
            shape(disk, 2, false, Some(0.25)),
            shape(cylinder, 0, true, Some(1.0)),
            shape(strip(0, 9.0), 1, true, None),
            shape(strip(4, 10.0), 1, false, None),
            shape(sphere, 2, true, None),
        ];
        let desc = SceneDesc {
            materials: vec![MaterialDesc::default(); 3],
            shapes: shapes.clone(),
            objects: vec![ObjectDesc {
                name: "all".into(),
                shapes: shapes.clone(),
                loc: Default::default(),
            }],
            instances: vec![InstanceDesc {
                object: 0,
                world_from_instance: Transform::translate(Vec3::new(0.0, 20.0, 0.0)),
                loc: Default::default(),
            }],
            ..Default::default()
        };

        // The old construction, written out from the description.
        let reference = |shapes: &[ShapeDesc], alpha_base: u32, with_lights: bool| {
            let (mut meshes, mut bilinear, mut spheres, mut disks, mut cylinders) =
                (0u32, 0u32, 0u32, 0u32, 0u32);
            let (mut alphas, mut lights) = (alpha_base, 0u32);
            let mut prims = Vec::new();
            for s in shapes {
                let alpha = match &s.alpha {
                    Some(TexInput::Value(v)) if v.r < 1.0 => {
                        alphas += 1;
                        alphas - 1
                    }
                    _ => NONE,
                };
                let elements: Vec<AreaShape> = match &s.geom {
                    ShapeGeom::TriangleMesh(m) => {
                        meshes += 1;
                        (0..m.indices.len() as u32 / 3)
                            .map(|tri| AreaShape::Triangle {
                                mesh: meshes - 1,
                                tri,
                            })
                            .collect()
                    }
                    ShapeGeom::BilinearMesh(m) => {
                        bilinear += 1;
                        (0..m.indices.len() as u32 / 4)
                            .map(|patch| AreaShape::Bilinear {
                                mesh: bilinear - 1,
                                patch,
                            })
                            .collect()
                    }
                    ShapeGeom::Sphere { .. } => {
                        spheres += 1;
                        vec![AreaShape::Sphere(spheres - 1)]
                    }
                    ShapeGeom::Disk { .. } => {
                        disks += 1;
                        vec![AreaShape::Disk(disks - 1)]
                    }
                    ShapeGeom::Cylinder { .. } => {
                        cylinders += 1;
                        vec![AreaShape::Cylinder(cylinders - 1)]
                    }
                };
                for shape in elements {
                    let light = if with_lights && s.area_light.is_some() {
                        lights += 1;
                        lights - 1
                    } else {
                        NONE
                    };
                    prims.push(Prim {
                        shape,
                        material: s.material,
                        light,
                        alpha,
                        medium: NONE,
                    });
                }
            }
            (prims, lights)
        };

        let (scene, _) = Scene::build(&desc, &BuildOptions::default()).unwrap();
        let (want, n_lights) = reference(&shapes, 0, true);
        assert_eq!(want.len(), 3 + 1 + 2 + 1 + 1 + 2 + 1 + 1 + 4 + 1);
        assert_eq!(n_lights, 1 + 2 + 2 + 1 + 1);
        assert_eq!(scene.prims.len(), want.len());
        for (p, w) in want.iter().enumerate() {
            let got = scene.prims.get(p as u32);
            assert_eq!(got, *w, "world primitive {p}");
            if got.light != NONE {
                match &scene.lights[got.light as usize] {
                    Light::DiffuseArea(a) => assert_eq!(a.shape, got.shape, "light of {p}"),
                    other => panic!("light of primitive {p} is {other:?}"),
                }
            }
        }
        assert_eq!(scene.lights.len(), n_lights as usize);
        // Spheres 2 and 3 (consecutive, same material, no light, opaque) share a run.
        assert_eq!(scene.prims.run_count(), shapes.len() - 1 - 1);

        // The instanced object: no area lights, alpha textures after the world's two.
        assert_eq!(scene.objects.len(), 1);
        let (want, _) = reference(&shapes, 2, false);
        let obj = &scene.objects[0].prims;
        assert_eq!(obj.len(), want.len());
        for (p, w) in want.iter().enumerate() {
            assert_eq!(obj.get(p as u32), *w, "object primitive {p}");
        }
        assert_eq!(scene.alphas.len(), 4);
    }
}
