//! `Shape "plymesh"` files are read in parallel when the file that names them ends, as
//! pbrt-v4 does (it creates shapes, and so reads PLY files, in parallel at scene creation).
//!
//! The directive leaves two shape slots, for the mesh's triangles and for its quads (kept as
//! bilinear patches, pbrt-v4 `TriQuadMesh`), with the directive's transform, material and
//! area light; the read fills them and marks a slot the mesh does not need as unused, and
//! `finish` removes unused slots, so the scene is the one reading the file at the directive
//! gives. A file that cannot be read is an error at the directive, reported before any error
//! that comes after it in file order.

use super::{import, Parser, ShapeRef};
use crate::error::SceneError;
use crate::ply::PlyMesh;
use glint::desc::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// A plymesh shape waiting for its file.
pub(super) struct PlyLoad {
    /// The first of its two slots (the second is the next shape of the same list).
    pub shape: ShapeRef,
    pub path: PathBuf,
    pub loc: SourceLoc,
    /// "displacement" was given: quads are split into triangles (pbrt-v4).
    pub displaced: bool,
}

/// The slot after `r`.
pub(super) fn next_slot(r: ShapeRef) -> ShapeRef {
    match r {
        ShapeRef::World(i) => ShapeRef::World(i + 1),
        ShapeRef::Object(o, i) => ShapeRef::Object(o, i + 1),
    }
}

/// The geometry for the two slots: triangles (or all of it) first, then the quads if the
/// mesh has both.
fn split(mesh: PlyMesh, displaced: bool) -> (ShapeGeom, Option<ShapeGeom>) {
    if displaced || mesh.quad_indices.is_empty() {
        return (ShapeGeom::TriangleMesh(mesh.into_triangles()), None);
    }
    let patches = BilinearMeshDesc {
        positions: mesh.positions.clone(),
        normals: mesh.normals.clone(),
        uvs: mesh.uvs.clone(),
        indices: mesh.quad_indices,
    };
    if mesh.tri_indices.is_empty() {
        return (ShapeGeom::BilinearMesh(patches), None);
    }
    let tris = TriangleMeshDesc {
        tangents: Vec::new(),
        positions: mesh.positions,
        normals: mesh.normals,
        uvs: mesh.uvs,
        indices: mesh.tri_indices,
    };
    (
        ShapeGeom::TriangleMesh(tris),
        Some(ShapeGeom::BilinearMesh(patches)),
    )
}

impl Parser {
    /// The shape in slot `r`, if the directive got as far as adding it.
    fn slot(&mut self, r: ShapeRef) -> Option<&mut ShapeDesc> {
        match r {
            ShapeRef::World(i) => self.desc.shapes.get_mut(i),
            ShapeRef::Object(o, s) if o < self.desc.objects.len() => {
                self.desc.objects[o].shapes.get_mut(s)
            }
            // The object being defined (not ended yet).
            ShapeRef::Object(o, s) if o == self.desc.objects.len() => self
                .current_object
                .as_mut()
                .and_then(|(_, shapes, _)| shapes.get_mut(s)),
            ShapeRef::Object(..) => None,
        }
    }

    /// Reads this file's PLY meshes, on every free thread, and puts them in their slots.
    /// Err: (position of the first load that failed, its error).
    pub(super) fn load_plys(&mut self) -> Result<(), (usize, SceneError)> {
        let loads = std::mem::take(&mut self.ply_loads);
        if loads.is_empty() {
            return Ok(());
        }
        let mut helpers = Vec::new();
        while helpers.len() + 1 < loads.len() {
            match import::take_slot(&self.threads) {
                Some(s) => helpers.push(s),
                None => break,
            }
        }
        let next = AtomicUsize::new(0);
        let results: Vec<Mutex<Option<Result<PlyMesh, SceneError>>>> =
            loads.iter().map(|_| Mutex::new(None)).collect();
        let work = || loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(load) = loads.get(i) else { break };
            let mesh = crate::ply::read_ply_mesh(&load.path);
            *results[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(mesh);
        };
        std::thread::scope(|scope| {
            for _ in &helpers {
                // A helper that cannot start leaves its share to this thread.
                let _ = std::thread::Builder::new()
                    .name("glint-ply".into())
                    .spawn_scoped(scope, work);
            }
            work();
        });
        drop(helpers);
        for (i, (load, mesh)) in loads.into_iter().zip(results).enumerate() {
            let mesh = mesh.into_inner().unwrap_or_else(|e| e.into_inner());
            let mesh = match mesh {
                Some(Ok(m)) => m,
                Some(Err(e)) => {
                    let msg = match e {
                        SceneError::File { message, .. } => message,
                        other => other.to_string(),
                    };
                    return Err((
                        i,
                        SceneError::parse(
                            load.loc,
                            format!(
                                "Shape \"plymesh\": cannot read \"{}\": {msg}",
                                load.path.display()
                            ),
                        ),
                    ));
                }
                None => unreachable!("every load is read"),
            };
            let (first, second) = split(mesh, load.displaced);
            if let Some(s) = self.slot(load.shape) {
                s.geom = first;
            }
            let next = next_slot(load.shape);
            match second {
                Some(g) => {
                    if let Some(s) = self.slot(next) {
                        s.geom = g;
                    }
                }
                None => self.unused_shapes.push(next),
            }
        }
        Ok(())
    }

    /// Removes the slots no PLY mesh needed (after every reference by position is resolved).
    pub(super) fn remove_unused_shapes(&mut self) {
        let unused = std::mem::take(&mut self.unused_shapes);
        if unused.is_empty() {
            return;
        }
        let mut world = vec![false; self.desc.shapes.len()];
        let mut objects: Vec<Vec<bool>> = self
            .desc
            .objects
            .iter()
            .map(|o| vec![false; o.shapes.len()])
            .collect();
        for r in unused {
            let flag = match r {
                ShapeRef::World(i) => world.get_mut(i),
                ShapeRef::Object(o, s) => objects.get_mut(o).and_then(|v| v.get_mut(s)),
            };
            if let Some(f) = flag {
                *f = true;
            }
        }
        let mut drop = world.into_iter();
        self.desc.shapes.retain(|_| !drop.next().unwrap_or(false));
        for (o, flags) in self.desc.objects.iter_mut().zip(objects) {
            let mut drop = flags.into_iter();
            o.shapes.retain(|_| !drop.next().unwrap_or(false));
        }
    }
}
