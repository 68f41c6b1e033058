//! Defaults for inputs that carry no camera, film or light of their own (a bare mesh, a glTF
//! file without a camera): a camera framing the scene and a soft environment light.

use crate::error::Warning;
use glam::Vec3;
use glint::desc::{
    CameraDesc, CameraKind, IntegratorDesc, LightDesc, LightKind, SamplerDesc, SamplerKind,
    SceneDesc, ShapeGeom, SourceLoc,
};
use glint::geometry::Aabb;
use glint::math::{Rgb, Transform};

/// World-space bounds of every shape in the description, instanced ones included.
pub fn scene_bounds(desc: &SceneDesc) -> Aabb {
    let mut b = Aabb::EMPTY;
    let instanced = desc.instances.iter().flat_map(|i| {
        desc.objects
            .get(i.object as usize)
            .into_iter()
            .flat_map(move |o| o.shapes.iter().map(move |s| (i.world_from_instance, s)))
    });
    let shapes = desc
        .shapes
        .iter()
        .map(|s| (Transform::IDENTITY, s))
        .chain(instanced);
    for (inst, s) in shapes {
        let t = &(inst * s.world_from_object);
        match &s.geom {
            ShapeGeom::TriangleMesh(m) => {
                for &p in &m.positions {
                    b = b.union_point(t.point(p));
                }
            }
            ShapeGeom::BilinearMesh(m) => {
                for &p in &m.positions {
                    b = b.union_point(t.point(p));
                }
            }
            ShapeGeom::Sphere { radius, .. }
            | ShapeGeom::Cylinder { radius, .. }
            | ShapeGeom::Disk { radius, .. } => {
                b = b.union(&Aabb::new(Vec3::splat(-radius), Vec3::splat(*radius)).transform(t));
            }
        }
    }
    b
}

/// A camera for a right-handed, y-up scene (glTF, OBJ, most PLY files) that frames its
/// bounding sphere from the front (+z) and a little above. pbrt-v4 cameras are left-handed,
/// so the camera's x axis is mirrored (as `Scale -1 1 1` before `LookAt`): otherwise the
/// image would come out mirrored.
pub fn framing_camera(bounds: &Aabb, fov: f32, loc: &SourceLoc) -> CameraDesc {
    let (c, r) = if bounds.is_empty() {
        (Vec3::ZERO, 1.0)
    } else {
        bounds.bounding_sphere()
    };
    let r = r.max(1e-6);
    let dist = 1.05 * r / (0.5 * fov.to_radians()).sin();
    let dir = Vec3::new(0.0, 0.25, 1.0).normalize();
    let eye = c + dir * dist;
    let look = Transform::look_at(eye, c, Vec3::Y).unwrap_or(Transform::IDENTITY);
    CameraDesc {
        camera_from_world: Transform::scale(Vec3::new(-1.0, 1.0, 1.0)) * look,
        kind: CameraKind::Perspective { fov },
        loc: loc.clone(),
        ..Default::default()
    }
}

/// Default lighting for a y-up scene: a dim uniform sky (L = 0.25) and a key light
/// (a distant light of irradiance 3 from the upper left, in front of the scene).
pub fn default_lights(loc: &SourceLoc) -> [LightDesc; 2] {
    [
        LightDesc {
            world_from_light: Transform::IDENTITY,
            kind: LightKind::Infinite {
                l: Rgb::splat(0.25),
                scale: 1.0,
                filename: None,
                illuminance: None,
                image: None,
            },
            medium: None,
            loc: loc.clone(),
        },
        LightDesc {
            world_from_light: Transform::IDENTITY,
            kind: LightKind::Distant {
                l: Rgb::splat(3.0),
                scale: 1.0,
                from: Vec3::new(0.5, 1.0, 0.8),
                to: Vec3::ZERO,
                illuminance: None,
            },
            medium: None,
            loc: loc.clone(),
        },
    ]
}

/// Fills in what a bare geometry file lacks: camera, light, sampler, integrator; each default
/// is stated in a warning-level message so the user knows what was assumed.
pub fn complete(
    desc: &mut SceneDesc,
    has_camera: bool,
    warnings: &mut Vec<Warning>,
    loc: &SourceLoc,
) {
    if !has_camera {
        let b = scene_bounds(desc);
        desc.camera = framing_camera(&b, 40.0, loc);
        warnings.push(Warning::new(
            loc.clone(),
            "no camera in the file: using a 40° perspective camera framing the scene from +z",
        ));
    }
    if desc.lights.is_empty() && !desc.shapes.iter().any(|s| s.area_light.is_some()) {
        desc.lights.extend(default_lights(loc));
        warnings.push(Warning::new(
            loc.clone(),
            "no light in the file: using a dim uniform sky (L = 0.25) and a distant key light (E = 3) from the upper left",
        ));
    }
    desc.sampler = SamplerDesc {
        kind: SamplerKind::Independent,
        spp: 16,
        loc: loc.clone(),
        ..Default::default()
    };
    desc.integrator = IntegratorDesc {
        name: "path".into(),
        loc: loc.clone(),
        ..Default::default()
    };
    desc.film.filename = "glint.exr".into();
}
