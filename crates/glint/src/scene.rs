//! The built scene: world-space geometry, the acceleration structure over it, materials,
//! lights and the light sampler. Built once from a `SceneDesc`, then shared read-only by
//! every render thread.

use crate::accel::{Accel, AccelKind, TraversalStats};
use crate::camera::Camera;
use crate::desc::{FilmDesc, IntegratorDesc, LightKind, SceneDesc, ShapeGeom, SourceLoc};
use crate::filter::Filter;
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::light::{
    AreaShape, DiffuseAreaLight, DistantLight, Light, LightSampler, PointLight, SpotLight,
    UniformInfiniteLight,
};
use crate::material::Material;
use crate::sampler::Sampler;
use crate::shape::{Cylinder, Disk, Mesh, ShapeHit, Sphere};
use crate::texture::{CameraDifferentials, FloatTexture, SceneTextures, TextureEvalContext};
use glam::Vec3;
use rayon::prelude::*;

/// All geometry, in world space (meshes) or with their transforms (quadrics).
#[derive(Clone, Debug, Default)]
pub struct Shapes {
    pub meshes: Vec<Mesh>,
    pub spheres: Vec<Sphere>,
    pub disks: Vec<Disk>,
    pub cylinders: Vec<Cylinder>,
}

/// One intersectable primitive. Triangles are addressed by (mesh, triangle).
#[derive(Clone, Copy, Debug)]
pub struct Prim {
    pub shape: AreaShape,
    pub material: u32,
    /// Index of this primitive's area light, or `u32::MAX`.
    pub light: u32,
    /// Index into `Scene::alphas` of this primitive's alpha texture, or `u32::MAX`.
    pub alpha: u32,
}

#[derive(Clone, Debug)]
pub struct BuildOptions {
    pub accel: AccelKind,
    pub spp: Option<u32>,
    pub seed: Option<u64>,
    pub integrator: Option<String>,
    pub max_depth: Option<i32>,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            accel: AccelKind::Bvh,
            spp: None,
            seed: None,
            integrator: None,
            max_depth: None,
        }
    }
}

/// A located message from building the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildWarning {
    pub loc: SourceLoc,
    pub message: String,
}

impl std::fmt::Display for BuildWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.loc.file.is_empty() {
            write!(f, "warning: {}", self.message)
        } else {
            write!(f, "{}: warning: {}", self.loc, self.message)
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("{loc}: {message}")]
    Invalid { loc: SourceLoc, message: String },
}

pub struct Scene {
    pub shapes: Shapes,
    pub prims: Vec<Prim>,
    pub accel: Accel,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    /// Indices of lights that escaping rays see.
    pub infinite_lights: Vec<u32>,
    pub light_sampler: LightSampler,
    pub bounds: Aabb,
    pub camera: Camera,
    pub film: FilmDesc,
    pub filter: Filter,
    pub sampler: Sampler,
    pub integrator: IntegratorDesc,
    /// Alpha (cut-out) textures of shapes, by `Prim::alpha`.
    pub alphas: Vec<std::sync::Arc<FloatTexture>>,
    /// Screen-space footprint estimation, present when some material has textures.
    pub differentials: Option<CameraDifferentials>,
}

impl Scene {
    pub fn build(
        desc: &SceneDesc,
        opts: &BuildOptions,
    ) -> Result<(Scene, Vec<BuildWarning>), BuildError> {
        let mut warnings = Vec::new();
        let warn = |warnings: &mut Vec<BuildWarning>, loc: &SourceLoc, m: String| {
            warnings.push(BuildWarning {
                loc: loc.clone(),
                message: m,
            })
        };

        // Textures, then materials (which refer to them).
        let mut textures = SceneTextures::build(&desc.textures)
            .map_err(|(loc, message)| BuildError::Invalid { loc, message })?;
        let mut materials = Vec::with_capacity(desc.materials.len().max(1));
        for m in &desc.materials {
            let mut msgs = Vec::new();
            let mat =
                Material::from_desc_textured(m, &mut textures, &mut msgs).map_err(|message| {
                    BuildError::Invalid {
                        loc: m.loc.clone(),
                        message,
                    }
                })?;
            if let Material::Mix(mix) = &mat {
                for &i in &mix.materials {
                    if i as usize >= desc.materials.len() {
                        return Err(BuildError::Invalid {
                            loc: m.loc.clone(),
                            message: format!("mix refers to material #{i}, which does not exist"),
                        });
                    }
                }
            }
            for msg in msgs {
                warn(&mut warnings, &m.loc, msg);
            }
            materials.push(mat);
        }
        if materials.is_empty() {
            materials.push(Material::from_desc(&Default::default(), &mut Vec::new()));
        }

        // Shapes, transformed to world space in parallel.
        let built: Vec<Result<BuiltShape, BuildError>> = desc
            .shapes
            .par_iter()
            .map(|s| {
                let t = &s.world_from_object;
                Ok(match &s.geom {
                    ShapeGeom::TriangleMesh(m) => {
                        BuiltShape::Mesh(Mesh::from_desc(m, t, s.reverse_orientation).map_err(
                            |e| BuildError::Invalid {
                                loc: s.loc.clone(),
                                message: e,
                            },
                        )?)
                    }
                    ShapeGeom::Sphere {
                        radius,
                        z_min,
                        z_max,
                        phi_max,
                    } => BuiltShape::Sphere(Sphere::new(
                        *t,
                        *radius,
                        *z_min,
                        *z_max,
                        *phi_max,
                        s.reverse_orientation,
                    )),
                    ShapeGeom::Disk {
                        height,
                        radius,
                        inner_radius,
                        phi_max,
                    } => BuiltShape::Disk(Disk::new(
                        *t,
                        *height,
                        *radius,
                        *inner_radius,
                        *phi_max,
                        s.reverse_orientation,
                    )),
                    ShapeGeom::Cylinder {
                        radius,
                        z_min,
                        z_max,
                        phi_max,
                    } => BuiltShape::Cylinder(Cylinder::new(
                        *t,
                        *radius,
                        *z_min,
                        *z_max,
                        *phi_max,
                        s.reverse_orientation,
                    )),
                })
            })
            .collect();

        let mut shapes = Shapes::default();
        let mut prims = Vec::new();
        let mut lights = Vec::new();
        let mut alphas: Vec<std::sync::Arc<FloatTexture>> = Vec::new();
        for (s, b) in desc.shapes.iter().zip(built) {
            let b = b?;
            // pbrt-v4: a constant alpha of 1 (or none) is opaque and costs nothing.
            let alpha = match &s.alpha {
                None => u32::MAX,
                Some(crate::desc::TexInput::Value(v)) if v.r >= 1.0 => u32::MAX,
                Some(a) => {
                    alphas.push(
                        textures
                            .float_input(a, &s.loc)
                            .map_err(|(loc, message)| BuildError::Invalid { loc, message })?,
                    );
                    (alphas.len() - 1) as u32
                }
            };
            let material = if (s.material as usize) < materials.len() {
                s.material
            } else {
                return Err(BuildError::Invalid {
                    loc: s.loc.clone(),
                    message: format!("material #{} does not exist", s.material),
                });
            };
            let add = |shape: AreaShape,
                       area_of_shape: f32,
                       prims: &mut Vec<Prim>,
                       lights: &mut Vec<Light>| {
                let light = match &s.area_light {
                    Some(al) => {
                        lights.push(Light::DiffuseArea(DiffuseAreaLight::new(
                            shape,
                            al.l,
                            al.scale,
                            al.two_sided,
                            al.power,
                            area_of_shape,
                        )));
                        (lights.len() - 1) as u32
                    }
                    None => u32::MAX,
                };
                prims.push(Prim {
                    shape,
                    material,
                    light,
                    alpha,
                });
            };
            match b {
                BuiltShape::Mesh(m) => {
                    let mesh = shapes.meshes.len() as u32;
                    let n = m.num_triangles() as u32;
                    // pbrt-v4 makes one area light per triangle and applies "power" to each
                    // triangle's own area; glint does the same so pbrt scenes match.
                    let areas: Vec<f32> = (0..n).map(|t| m.triangle_area(t)).collect();
                    shapes.meshes.push(m);
                    for tri in 0..n {
                        add(
                            AreaShape::Triangle { mesh, tri },
                            areas[tri as usize],
                            &mut prims,
                            &mut lights,
                        );
                    }
                }
                BuiltShape::Sphere(sp) => {
                    let a = sp.area();
                    shapes.spheres.push(sp);
                    add(
                        AreaShape::Sphere(shapes.spheres.len() as u32 - 1),
                        a,
                        &mut prims,
                        &mut lights,
                    );
                }
                BuiltShape::Disk(d) => {
                    let a = d.area();
                    shapes.disks.push(d);
                    add(
                        AreaShape::Disk(shapes.disks.len() as u32 - 1),
                        a,
                        &mut prims,
                        &mut lights,
                    );
                }
                BuiltShape::Cylinder(c) => {
                    let a = c.area();
                    shapes.cylinders.push(c);
                    add(
                        AreaShape::Cylinder(shapes.cylinders.len() as u32 - 1),
                        a,
                        &mut prims,
                        &mut lights,
                    );
                }
            }
        }

        let prim_bounds: Vec<Aabb> = prims
            .par_iter()
            .map(|p| prim_bounds(&shapes, p.shape))
            .collect();
        let accel = Accel::build(opts.accel, &prim_bounds);
        let bounds = accel.bounds();
        let (_, scene_radius) = if bounds.is_empty() {
            (Vec3::ZERO, 1.0)
        } else {
            bounds.bounding_sphere()
        };

        // Lights from LightSource directives.
        let mut infinite_lights = Vec::new();
        for l in &desc.lights {
            let t = &l.world_from_light;
            let light = match &l.kind {
                LightKind::Point {
                    i,
                    scale,
                    power,
                    from,
                } => Light::Point(PointLight::new(t.point(*from), *i, *scale, *power)),
                LightKind::Spot {
                    i,
                    scale,
                    power,
                    from,
                    to,
                    cone_angle,
                    cone_delta,
                } => Light::Spot(SpotLight::new(
                    t.point(*from),
                    t.vector(*to - *from),
                    *i,
                    *scale,
                    *power,
                    *cone_angle,
                    *cone_delta,
                )),
                LightKind::Distant {
                    l: rad,
                    scale,
                    from,
                    to,
                    illuminance,
                } => Light::Distant(DistantLight::new(
                    t.vector(*from - *to),
                    *rad,
                    *scale,
                    *illuminance,
                )),
                LightKind::Infinite {
                    l: rad,
                    scale,
                    filename,
                    illuminance,
                    image,
                } => {
                    infinite_lights.push(lights.len() as u32);
                    match (image, filename) {
                        (Some(img), f) => {
                            let (w, h) = (img.width as usize, img.height as usize);
                            if w == 0 || h == 0 || img.rgb.len() != 3 * w * h {
                                return Err(BuildError::Invalid {
                                    loc: l.loc.clone(),
                                    message: format!(
                                        "environment map \"{}\": {} values for {w}x{h} RGB pixels",
                                        f.as_deref().unwrap_or("(image)"),
                                        img.rgb.len()
                                    ),
                                });
                            }
                            Light::ImageInfinite(Box::new(crate::light::ImageInfiniteLight::new(
                                *t,
                                img.clone(),
                                *scale,
                                *illuminance,
                            )))
                        }
                        (None, Some(f)) => {
                            warn(
                                &mut warnings,
                                &l.loc,
                                format!("environment map \"{f}\" was not loaded; using a uniform light of L"),
                            );
                            Light::UniformInfinite(UniformInfiniteLight::new(
                                *rad,
                                *scale,
                                *illuminance,
                            ))
                        }
                        (None, None) => Light::UniformInfinite(UniformInfiniteLight::new(
                            *rad,
                            *scale,
                            *illuminance,
                        )),
                    }
                }
            };
            lights.push(light);
        }

        let light_sampler = match desc.integrator.light_sampler.as_str() {
            "uniform" => LightSampler::uniform(lights.len()),
            "power" => {
                let powers: Vec<f32> = lights
                    .iter()
                    .map(|l| l.phi(&shapes, scene_radius).luminance())
                    .collect();
                LightSampler::power(&powers)
            }
            name => {
                if name != "bvh" {
                    warn(
                        &mut warnings,
                        &desc.integrator.loc,
                        format!("unknown light sampler \"{name}\"; using \"bvh\""),
                    );
                }
                LightSampler::bvh(&lights, &shapes)
            }
        };

        let full_res = (desc.film.x_resolution.max(1), desc.film.y_resolution.max(1));
        let camera = Camera::from_desc(&desc.camera, full_res);
        let filter = Filter::from_desc(&desc.filter);
        let (sampler, sampler_msgs) = Sampler::new(
            &desc.sampler,
            full_res,
            opts.seed,
            opts.spp.map(|s| s.max(1)),
        );
        for m in sampler_msgs {
            warn(&mut warnings, &desc.sampler.loc, m);
        }
        let differentials = if materials.iter().any(|m| m.uses_textures()) {
            Some(CameraDifferentials::new(
                &camera,
                full_res,
                sampler.samples_per_pixel(),
            ))
        } else {
            None
        };
        let mut integrator = desc.integrator.clone();
        if let Some(name) = &opts.integrator {
            integrator.name = name.clone();
        }
        if let Some(d) = opts.max_depth {
            integrator.max_depth = d;
        }

        Ok((
            Scene {
                shapes,
                prims,
                accel,
                materials,
                lights,
                infinite_lights,
                light_sampler,
                bounds,
                camera,
                film: desc.film.clone(),
                filter,
                sampler,
                integrator,
                alphas,
                differentials,
            },
            warnings,
        ))
    }

    /// Closest hit along `ray` with t < `t_max`.
    #[inline]
    pub fn intersect(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
    ) -> Option<SurfaceInteraction> {
        let mut best: Option<(u32, Hit)> = None;
        self.accel.closest_hit(ray, t_max, stats, |prim, t_max| {
            if let Some(h) = self
                .intersect_prim(prim, ray, *t_max)
                .filter(|h| self.alpha_passes(prim, ray, *h))
            {
                *t_max = h.t();
                best = Some((prim, h));
                true
            } else {
                false
            }
        });
        let (prim, hit) = best?;
        let mut si = self.interaction(prim, ray, hit)?;
        if let Some(d) = &self.differentials {
            d.compute(&mut si);
        }
        Some(si)
    }

    /// The full interaction record of a primitive hit.
    #[inline]
    fn interaction(&self, prim: u32, ray: &Ray, hit: Hit) -> Option<SurfaceInteraction> {
        let p = &self.prims[prim as usize];
        let mut si = match (p.shape, hit) {
            (AreaShape::Triangle { mesh, tri }, Hit::Triangle(h)) => {
                self.shapes.meshes[mesh as usize].interaction(tri, ray, &h)
            }
            (AreaShape::Sphere(i), Hit::Quadric(h)) => {
                self.shapes.spheres[i as usize].interaction(ray, &h)
            }
            (AreaShape::Disk(i), Hit::Quadric(h)) => {
                self.shapes.disks[i as usize].interaction(ray, &h)
            }
            (AreaShape::Cylinder(i), Hit::Quadric(h)) => {
                self.shapes.cylinders[i as usize].interaction(ray, &h)
            }
            _ => return None,
        };
        si.material = p.material;
        si.area_light = p.light;
        Some(si)
    }

    /// pbrt-v4 `GeometricPrimitive` alpha test: alpha ≥ 1 keeps the hit, alpha ≤ 0 ignores
    /// it, in between the hit is kept with probability alpha, decided by a hash of the ray
    /// so that a ray and its shadow rays agree.
    #[inline]
    fn alpha_passes(&self, prim: u32, ray: &Ray, hit: Hit) -> bool {
        let a_idx = self.prims[prim as usize].alpha;
        if a_idx == u32::MAX {
            return true;
        }
        let Some(si) = self.interaction(prim, ray, hit) else {
            return true;
        };
        let ctx = TextureEvalContext::at(si.p, si.n, si.uv);
        let a = self.alphas[a_idx as usize].evaluate(&ctx);
        if a >= 1.0 {
            return true;
        }
        if a <= 0.0 {
            return false;
        }
        let b = |v: f32| v.to_bits() as u64;
        let h = crate::sampler::hash::hash4(
            (b(ray.o.x) << 32) | b(ray.o.y),
            (b(ray.o.z) << 32) | b(ray.d.x),
            (b(ray.d.y) << 32) | b(ray.d.z),
            0x0061_6c70_6861,
        );
        crate::sampler::hash::to_unit_f32(h) <= a
    }

    /// Whether anything blocks `ray` for t in (0, `t_max`).
    #[inline]
    pub fn intersect_p(&self, ray: &Ray, t_max: f32, stats: Option<&mut TraversalStats>) -> bool {
        self.accel.any_hit(ray, t_max, stats, |prim, t_max| {
            match self.intersect_prim(prim, ray, t_max) {
                Some(h) => self.alpha_passes(prim, ray, h),
                None => false,
            }
        })
    }

    #[inline]
    fn intersect_prim(&self, prim: u32, ray: &Ray, t_max: f32) -> Option<Hit> {
        match self.prims[prim as usize].shape {
            AreaShape::Triangle { mesh, tri } => self.shapes.meshes[mesh as usize]
                .intersect(tri, ray, t_max)
                .map(Hit::Triangle),
            AreaShape::Sphere(i) => self.shapes.spheres[i as usize]
                .intersect(ray, t_max)
                .map(Hit::Quadric),
            AreaShape::Disk(i) => self.shapes.disks[i as usize]
                .intersect(ray, t_max)
                .map(Hit::Quadric),
            AreaShape::Cylinder(i) => self.shapes.cylinders[i as usize]
                .intersect(ray, t_max)
                .map(Hit::Quadric),
        }
    }

    /// Number of triangles in all meshes.
    pub fn triangle_count(&self) -> usize {
        self.shapes.meshes.iter().map(|m| m.num_triangles()).sum()
    }

    /// Radiance from infinite lights for an escaping ray.
    #[inline]
    pub fn escaped(&self, d: Vec3) -> crate::math::Rgb {
        let mut l = crate::math::Rgb::BLACK;
        for &i in &self.infinite_lights {
            l += self.lights[i as usize].le(d);
        }
        l
    }
}

enum BuiltShape {
    Mesh(Mesh),
    Sphere(Sphere),
    Disk(Disk),
    Cylinder(Cylinder),
}

#[derive(Clone, Copy)]
enum Hit {
    Triangle(crate::shape::triangle::TriangleHit),
    Quadric(ShapeHit),
}

impl Hit {
    #[inline]
    fn t(&self) -> f32 {
        match self {
            Hit::Triangle(h) => h.t,
            Hit::Quadric(h) => h.t,
        }
    }
}

fn prim_bounds(shapes: &Shapes, s: AreaShape) -> Aabb {
    match s {
        AreaShape::Triangle { mesh, tri } => shapes.meshes[mesh as usize].triangle_bounds(tri),
        AreaShape::Sphere(i) => shapes.spheres[i as usize].bounds(),
        AreaShape::Disk(i) => shapes.disks[i as usize].bounds(),
        AreaShape::Cylinder(i) => shapes.cylinders[i as usize].bounds(),
    }
}
