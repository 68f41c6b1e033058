//! The built scene: world-space geometry, the acceleration structure over it, materials,
//! lights and the light sampler. Built once from a `SceneDesc`, then shared read-only by
//! every render thread.

use crate::accel::{Accel, AccelKind, TraversalStats, TriangleRef};
use crate::camera::Camera;
use crate::desc::{
    FilmDesc, IntegratorDesc, LightKind, MediumInterfaceDesc, SceneDesc, ShapeGeom, SourceLoc,
    TexImage,
};
use crate::filter::Filter;
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::instance::{Instance, ObjectGeometry};
use crate::light::{
    AreaShape, DiffuseAreaLight, DistantLight, EmissionImage, Light, LightPlane, LightSampler,
    PointLight, SpotLight, UniformInfiniteLight,
};
use crate::material::Material;
use crate::medium::{Medium, MediumInterface, VACUUM};
use crate::sampler::Sampler;
use crate::shape::{BilinearMesh, Cylinder, Disk, Mesh, ShapeHit, Sphere};
use crate::texture::{CameraDifferentials, FloatTexture, SceneTextures, TextureEvalContext};
use glam::Vec3;
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::Arc;

/// All geometry, in world space (meshes) or with their transforms (quadrics).
#[derive(Clone, Debug, Default)]
pub struct Shapes {
    pub meshes: Vec<Mesh>,
    pub spheres: Vec<Sphere>,
    pub disks: Vec<Disk>,
    pub cylinders: Vec<Cylinder>,
    pub bilinear_meshes: Vec<BilinearMesh>,
}

use crate::prim_table::RunShape;
pub use crate::prim_table::{Prim, PrimTable};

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
    pub prims: PrimTable,
    pub accel: Accel,
    /// Instanced objects (built once each) and their instances, under a top-level BVH.
    pub objects: Vec<ObjectGeometry>,
    pub instances: Vec<Instance>,
    pub instance_accel: Accel,
    /// Alpha (cut-out) textures of shapes (world and objects), by `Prim::alpha`.
    pub alphas: Vec<Arc<FloatTexture>>,
    /// Screen-space footprint estimation, present when some material has textures.
    pub differentials: Option<CameraDifferentials>,
    pub materials: Vec<Material>,
    /// Whether some material is [`Material::Interface`] (a surface rays pass through).
    pub has_interfaces: bool,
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
    /// Participating media, and the medium interfaces of the surfaces that separate them
    /// (`SurfaceInteraction::medium_interface` indexes these).
    pub media: Vec<Medium>,
    pub medium_interfaces: Vec<MediumInterface>,
    /// The medium camera rays start in ([`VACUUM`] for none).
    pub camera_medium: u32,
    /// The media around each light (for an area light its shape's interface), for paths
    /// traced from the lights.
    pub light_media: Vec<MediumInterface>,
}

/// The scene's media and the distinct transitions between them that shapes name.
struct MediaTable {
    media: Vec<Medium>,
    interfaces: Vec<MediumInterface>,
    index: std::collections::HashMap<MediumInterfaceDesc, u32>,
}

impl MediaTable {
    fn build(desc: &SceneDesc) -> Result<MediaTable, BuildError> {
        let media: Vec<Medium> = desc.media.iter().map(Medium::from_desc).collect();
        let mut t = MediaTable {
            media,
            interfaces: Vec::new(),
            index: Default::default(),
        };
        let n = desc.media.len() as u32;
        let shapes = desc
            .shapes
            .iter()
            .chain(desc.objects.iter().flat_map(|o| o.shapes.iter()));
        let check = |m: Option<u32>, loc: &SourceLoc| match m {
            Some(i) if i >= n => Err(BuildError::Invalid {
                loc: loc.clone(),
                message: format!("medium #{i} does not exist"),
            }),
            Some(i) => Ok(i),
            None => Ok(VACUUM),
        };
        check(desc.camera.medium, &desc.camera.loc)?;
        for s in shapes {
            let inside = check(s.media.inside, &s.loc)?;
            let outside = check(s.media.outside, &s.loc)?;
            if s.media.is_transition() && !t.index.contains_key(&s.media) {
                t.index.insert(s.media, t.interfaces.len() as u32);
                t.interfaces.push(MediumInterface { inside, outside });
            }
        }
        Ok(t)
    }

    /// The interface index for a shape's media, `u32::MAX` when it is no transition.
    fn index_of(&self, m: &MediumInterfaceDesc) -> u32 {
        if !m.is_transition() {
            return u32::MAX;
        }
        self.index.get(m).copied().unwrap_or(u32::MAX)
    }
}

impl Scene {
    /// The material that shades `si`: its surface's material with mix materials resolved
    /// for this point ([`Material::resolve`]).
    #[inline]
    pub fn material_at(&self, si: &SurfaceInteraction) -> &Material {
        Material::resolve(&self.materials[si.material as usize], &self.materials, si)
    }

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
        let mut lights = Vec::new();
        let mut light_media = Vec::new();
        let mut alphas: Vec<Arc<FloatTexture>> = Vec::new();
        // Media, and the interfaces between them that shapes name.
        let media = MediaTable::build(desc)?;
        let (shapes, prims) = build_shapes(
            &desc.shapes,
            materials.len(),
            Some((&mut lights, &mut light_media)),
            &textures,
            &media,
            &mut alphas,
        )?;

        // Objects used by instances: each built once in its own space with its own BVH.
        let (objects, instances) = build_instances(
            desc,
            materials.len(),
            opts.accel,
            &textures,
            &media,
            &mut alphas,
            &mut warnings,
        )?;
        let instance_bounds: Vec<Aabb> = instances.iter().map(|i| i.bounds).collect();
        let instance_accel = Accel::build(opts.accel, &instance_bounds);

        let prim_bounds: Vec<Aabb> = (0..prims.len() as u32)
            .into_par_iter()
            .map(|p| prim_bounds(&shapes, prims.get(p).shape))
            .collect();
        let accel = build_accel(opts.accel, &shapes, &prims, &prim_bounds);
        let bounds = accel.bounds().union(&instance_accel.bounds());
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
            let m = l.medium.unwrap_or(VACUUM);
            light_media.push(MediumInterface {
                inside: m,
                outside: m,
            });
        }

        // pbrt-v4's BDPT samples lights by power whatever "lightsampler" says (its MIS
        // weights need a light choice that does not depend on the receiver).
        let sampler_name = if opts.integrator.as_deref().unwrap_or(&desc.integrator.name) == "bdpt"
        {
            "power"
        } else {
            desc.integrator.light_sampler.as_str()
        };
        let light_sampler = match sampler_name {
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
        let bdpt = opts.integrator.as_deref().unwrap_or(&desc.integrator.name) == "bdpt";
        if bdpt && !matches!(camera, Camera::Perspective(_)) {
            warn(
                &mut warnings,
                &desc.camera.loc,
                "bdpt needs a perspective camera (the camera's importance is defined only \
                 for those, as in pbrt-v4); this one renders with volpath"
                    .into(),
            );
        }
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
        if let Some(s) = opts.seed {
            integrator.seed = s as u32;
        }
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
                objects,
                instances,
                instance_accel,
                alphas,
                differentials,
                has_interfaces: materials.iter().any(|m| matches!(m, Material::Interface)),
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
                camera_medium: desc.camera.medium.unwrap_or(VACUUM),
                light_media,
                media: media.media,
                medium_interfaces: media.interfaces,
            },
            warnings,
        ))
    }

    /// Closest hit along `ray` with t < `t_max`.
    #[inline(always)]
    pub fn intersect(
        &self,
        ray: &Ray,
        t_max: f32,
        mut stats: Option<&mut TraversalStats>,
    ) -> Option<SurfaceInteraction> {
        let best = self.closest_world(ray, t_max, stats.as_deref_mut());
        if !self.instances.is_empty() {
            let t_best = best.map_or(t_max, |(_, h)| h.t());
            if let Some(si) = self.intersect_instances(ray, t_best, stats) {
                return Some(si);
            }
        }
        let (prim, hit) = best?;
        let mut si = prim_interaction(&self.shapes, self.prims.get(prim), hit, ray)?;
        self.finish_interaction(&mut si);
        Some(si)
    }

    /// The closest hit among the world's own primitives (not the instances').
    #[inline(always)]
    fn closest_world(
        &self,
        ray: &Ray,
        t_max: f32,
        stats: Option<&mut TraversalStats>,
    ) -> Option<(u32, Hit)> {
        closest_in(
            &self.shapes,
            &self.prims,
            &self.alphas,
            &self.accel,
            ray,
            t_max,
            stats,
        )
    }

    /// [`Scene::intersect`] for each `(slot, ray)` of `rays`, the result in `out[slot]`:
    /// the same records, bit for bit, with the triangle hits' records built eight at a
    /// time in SIMD lanes where the CPU has AVX ([`crate::shape::mesh_x8`]).
    pub fn intersect_many<'r>(
        &self,
        rays: impl IntoIterator<Item = (usize, &'r Ray)>,
        t_max: f32,
        out: &mut [Option<SurfaceInteraction>],
        mut stats: Option<&mut TraversalStats>,
    ) {
        use crate::shape::mesh_x8;
        if !self.instances.is_empty() || !mesh_x8::available() {
            for (slot, ray) in rays {
                out[slot] = self.intersect(ray, t_max, stats.as_deref_mut());
            }
            return;
        }
        // Triangle hits waiting for their records (see `queue_hit`).
        let mut batch: Option<HitBatch> = None;
        let mut n = 0;
        match (&self.accel, stats) {
            // Every primitive a stored triangle: the rays traced a group per call.
            (Accel::Wide(w), None) if w.triangles_only() => {
                const GROUP: usize = 16;
                let mut group: [(usize, &Ray); GROUP] = [(0, &Ray::PLACEHOLDER); GROUP];
                // The rays again as one slice, the form the BVH's batched query takes.
                let mut traced: [&Ray; GROUP] = [&Ray::PLACEHOLDER; GROUP];
                let mut hits = [None; GROUP];
                let mut len = 0;
                let mut rays = rays.into_iter();
                loop {
                    let next = rays.next();
                    if let Some((slot, r)) = next {
                        (group[len], traced[len]) = ((slot, r), r);
                        len += 1;
                    }
                    if len == GROUP || (next.is_none() && len > 0) {
                        w.closest_triangles_many(&traced[..len], t_max, &mut hits);
                        for (&(slot, ray), best) in group[..len].iter().zip(hits) {
                            match best {
                                Some((prim, h)) => self.queue_triangle_hit(
                                    &mut batch, &mut n, slot, ray, prim, h, out,
                                ),
                                None => out[slot] = None,
                            }
                        }
                        len = 0;
                    }
                    if next.is_none() {
                        break;
                    }
                }
            }
            (_, mut stats) => {
                for (slot, ray) in rays {
                    let best = self.closest_world(ray, t_max, stats.as_deref_mut());
                    self.queue_hit(&mut batch, &mut n, slot, ray, best, out);
                }
            }
        }
        if let (Some((qs, meta)), true) = (&batch, n > 0) {
            self.finish_triangle_hits(qs, meta, n, out);
        }
    }

    /// One closest hit of [`Scene::intersect_many`] into `out[slot]`: a triangle hit queued
    /// in `batch` (its first `n` lanes in use) for the eight-lane records, which are made
    /// when it is full; any other hit's record made at once. The first hit fills every
    /// lane, so that a partial batch's idle lanes hold a valid one.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn queue_hit<'a>(
        &'a self,
        batch: &mut Option<HitBatch<'a>>,
        n: &mut usize,
        slot: usize,
        ray: &'a Ray,
        best: Option<(u32, Hit)>,
        out: &mut [Option<SurfaceInteraction>],
    ) {
        match best {
            Some((prim, Hit::Triangle(h))) => {
                self.queue_triangle_hit(batch, n, slot, ray, prim, h, out)
            }
            Some((prim, hit)) => self.record_hit(slot, ray, prim, hit, out),
            None => out[slot] = None,
        }
    }

    /// A hit's record made at once (see [`Scene::queue_hit`]).
    #[inline(always)]
    fn record_hit(
        &self,
        slot: usize,
        ray: &Ray,
        prim: u32,
        hit: Hit,
        out: &mut [Option<SurfaceInteraction>],
    ) {
        out[slot] = prim_interaction(&self.shapes, self.prims.get(prim), hit, ray).map(|mut si| {
            self.finish_interaction(&mut si);
            si
        });
    }

    /// [`Scene::queue_hit`] of a triangle's hit `h`, which the triangles-only path passes
    /// as it is: wrapped in a [`Hit`] and unwrapped here, it waited in a stack slot
    /// written by narrow stores, which the copy's wider loads could not forward from.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn queue_triangle_hit<'a>(
        &'a self,
        batch: &mut Option<HitBatch<'a>>,
        n: &mut usize,
        slot: usize,
        ray: &'a Ray,
        prim: u32,
        h: crate::shape::triangle::TriangleHit,
        out: &mut [Option<SurfaceInteraction>],
    ) {
        use crate::shape::mesh_x8::{MeshHit, LANES};
        let p = self.prims.get(prim);
        let AreaShape::Triangle { mesh, tri } = p.shape else {
            return self.record_hit(slot, ray, prim, Hit::Triangle(h), out);
        };
        let q = MeshHit {
            mesh: &self.shapes.meshes[mesh as usize],
            tri,
            ray,
            hit: h,
        };
        // Lazily: the arrays are 512 bytes, built once per call, not once per hit.
        #[allow(clippy::unnecessary_lazy_evaluations)]
        let (qs, meta) = batch.get_or_insert_with(|| ([q; LANES], [(slot, p); LANES]));
        (qs[*n], meta[*n]) = (q, (slot, p));
        *n += 1;
        if *n == LANES {
            self.finish_triangle_hits(qs, meta, *n, out);
            *n = 0;
        }
    }

    /// [`Scene::intersect_p`] for each `(ray, t_max)` of `rays` into `out`: where every
    /// primitive is a stored triangle and there are no instances, the rays traced a group
    /// per call ([`crate::accel::wide::WideBvh::any_triangles_many`]).
    pub fn intersect_p_many(
        &self,
        rays: &[(&Ray, f32)],
        out: &mut [bool],
        mut stats: Option<&mut TraversalStats>,
    ) {
        match (&self.accel, stats.is_none() && self.instances.is_empty()) {
            (Accel::Wide(w), true) if w.triangles_only() => w.any_triangles_many(rays, out),
            _ => {
                for (&(ray, t_max), o) in rays.iter().zip(out.iter_mut()) {
                    *o = self.intersect_p(ray, t_max, stats.as_deref_mut());
                }
            }
        }
    }

    /// The records of the first `n` triangle hits `q` (primitives `meta`) into `out`, as
    /// [`Scene::intersect`] makes them: eight lanes at once, lanes the kernel declines
    /// through the scalar code.
    fn finish_triangle_hits(
        &self,
        q: &[crate::shape::mesh_x8::MeshHit; crate::shape::mesh_x8::LANES],
        meta: &[(usize, Prim); crate::shape::mesh_x8::LANES],
        n: usize,
        out: &mut [Option<SurfaceInteraction>],
    ) {
        // SAFETY: `intersect_many` calls this only where `mesh_x8::available()`.
        #[cfg(target_arch = "x86_64")]
        let records = unsafe { crate::shape::mesh_x8::interactions8(q) };
        for k in 0..n {
            let (slot, prim) = meta[k];
            // A slot without a record (its last ray missed) gets a placeholder, which
            // `fill` overwrites whole.
            let si = out[slot].get_or_insert_with(|| {
                SurfaceInteraction::new(
                    q[k].ray,
                    0.0,
                    (Vec3::ZERO, Vec3::ZERO),
                    (Vec3::Z, Vec3::Z),
                    glam::Vec2::ZERO,
                    Vec3::X,
                )
            });
            #[cfg(target_arch = "x86_64")]
            let bend = records.fill(k, &q[k], si);
            #[cfg(not(target_arch = "x86_64"))]
            let bend: Option<bool> = None;
            let Some(bend) = bend else {
                out[slot] = prim_interaction(&self.shapes, prim, Hit::Triangle(q[k].hit), q[k].ray)
                    .map(|mut si| {
                        self.finish_interaction(&mut si);
                        si
                    });
                continue;
            };
            si.material = prim.material;
            si.area_light = prim.light;
            si.medium_interface = prim.medium;
            if bend {
                si.adapt_shading_normal();
            }
            if let Some(d) = &self.differentials {
                d.compute(si);
            }
        }
    }

    /// Closest instanced hit with t < `t_max` (two-level traversal: the top-level BVH over
    /// instances, then each candidate object's own BVH on the ray in object space).
    fn intersect_instances(
        &self,
        ray: &Ray,
        t_max: f32,
        mut stats: Option<&mut TraversalStats>,
    ) -> Option<SurfaceInteraction> {
        let mut inner = TraversalStats::default();
        let count_inner = stats.is_some();
        // (instance, prim, hit on the object-space ray, object-space ray, dt)
        let mut best: Option<(u32, u32, Hit, Ray, f32)> = None;
        self.instance_accel
            .closest_hit(ray, t_max, stats.as_deref_mut(), |i, t_max| {
                let inst = &self.instances[i as usize];
                let obj = &self.objects[inst.object as usize];
                let (r, dt) = inst.object_ray(ray);
                let st = if count_inner { Some(&mut inner) } else { None };
                let t_obj = (*t_max - dt).max(0.0);
                match closest_in(
                    &obj.shapes,
                    &obj.prims,
                    &self.alphas,
                    &obj.accel,
                    &r,
                    t_obj,
                    st,
                ) {
                    Some((prim, h)) => {
                        *t_max = h.t() + dt;
                        best = Some((i, prim, h, r, dt));
                        true
                    }
                    None => false,
                }
            });
        if let Some(s) = stats {
            *s += inner;
        }
        let (i, prim, hit, r, dt) = best?;
        let inst = &self.instances[i as usize];
        let obj = &self.objects[inst.object as usize];
        let si = prim_interaction(&obj.shapes, obj.prims.get(prim), hit, &r)?;
        let mut si = inst.interaction_to_world(&si, ray, dt);
        self.finish_interaction(&mut si);
        Some(si)
    }

    /// What every hit gets once in world space: the shading-normal adaptation and, when
    /// textures need them, screen-space footprints.
    #[inline]
    fn finish_interaction(&self, si: &mut SurfaceInteraction) {
        si.adapt_shading_normal();
        if let Some(d) = &self.differentials {
            d.compute(si);
        }
    }

    /// Whether anything blocks `ray` for t in (0, `t_max`).
    #[inline]
    pub fn intersect_p(
        &self,
        ray: &Ray,
        t_max: f32,
        mut stats: Option<&mut TraversalStats>,
    ) -> bool {
        if any_in(
            &self.shapes,
            &self.prims,
            &self.alphas,
            &self.accel,
            ray,
            t_max,
            stats.as_deref_mut(),
        ) {
            return true;
        }
        !self.instances.is_empty()
            && self.instance_accel.any_hit(ray, t_max, stats, |i, t_max| {
                let inst = &self.instances[i as usize];
                let obj = &self.objects[inst.object as usize];
                let (r, dt) = inst.object_ray(ray);
                let t_obj = t_max - dt;
                t_obj > 0.0
                    && any_in(
                        &obj.shapes,
                        &obj.prims,
                        &self.alphas,
                        &obj.accel,
                        &r,
                        t_obj,
                        None,
                    )
            })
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

/// Triangle hits waiting for their eight-lane records ([`Scene::queue_hit`]), with their
/// slots and primitives.
type HitBatch<'a> = (
    [crate::shape::mesh_x8::MeshHit<'a>; crate::shape::mesh_x8::LANES],
    [(usize, Prim); crate::shape::mesh_x8::LANES],
);

/// The accelerator over `prims`; triangles are handed over so the wide BVH can test them
/// inline, everything else goes through [`intersect_prim`].
fn build_accel(kind: AccelKind, shapes: &Shapes, prims: &PrimTable, bounds: &[Aabb]) -> Accel {
    // Alpha-tested triangles must go through the closure, which runs the alpha test.
    Accel::build_with_triangles(kind, bounds, |i| match prims.get(i) {
        Prim {
            shape: AreaShape::Triangle { mesh, tri },
            alpha: u32::MAX,
            ..
        } => {
            let m = &shapes.meshes[mesh as usize];
            // With the vertex indices, so the BVH can store shared vertices once.
            Some(TriangleRef {
                v: m.vertices(tri),
                shared: Some((mesh, m.triangle_indices(tri))),
            })
        }
        _ => None,
    })
}

/// Closest hit among `prims` (through `accel`) with t < `t_max`.
#[inline]
#[allow(clippy::too_many_arguments)]
fn closest_in(
    shapes: &Shapes,
    prims: &PrimTable,
    alphas: &[Arc<FloatTexture>],
    accel: &Accel,
    ray: &Ray,
    t_max: f32,
    stats: Option<&mut TraversalStats>,
) -> Option<(u32, Hit)> {
    let mut other: Option<Hit> = None;
    let best = accel.closest_hit_triangles(ray, t_max, stats, |prim, t_max| {
        let p = prims.get(prim);
        if let Some(h) = intersect_prim_alpha(shapes, alphas, p, ray, *t_max) {
            *t_max = h.t();
            other = Some(h);
            true
        } else {
            false
        }
    });
    match best? {
        (prim, Some(h)) => Some((prim, Hit::Triangle(h))),
        (prim, None) => Some((prim, other?)),
    }
}

/// Whether any of `prims` blocks `ray` for t in (0, `t_max`).
#[inline]
#[allow(clippy::too_many_arguments)]
fn any_in(
    shapes: &Shapes,
    prims: &PrimTable,
    alphas: &[Arc<FloatTexture>],
    accel: &Accel,
    ray: &Ray,
    t_max: f32,
    stats: Option<&mut TraversalStats>,
) -> bool {
    accel.any_hit_triangles(ray, t_max, stats, |prim, t_max| {
        let p = prims.get(prim);
        intersect_prim_alpha(shapes, alphas, p, ray, t_max).is_some()
    })
}

/// The closest hit of `ray` with `prim` that its alpha test keeps. As in pbrt-v4's
/// `GeometricPrimitive::Intersect`, a rejected hit continues with a ray spawned past it, so
/// a cut-out sphere, cylinder or bilinear patch shows the far side behind the hole.
#[inline]
fn intersect_prim_alpha(
    shapes: &Shapes,
    alphas: &[Arc<FloatTexture>],
    prim: Prim,
    ray: &Ray,
    t_max: f32,
) -> Option<Hit> {
    let mut hit = intersect_prim(shapes, prim, ray, t_max)?;
    if prim.alpha == u32::MAX {
        return Some(hit);
    }
    // A quadric or bilinear patch meets a ray at most twice; the bound only guards
    // against continuation rays re-finding the same point.
    let two_sided = !matches!(prim.shape, AreaShape::Triangle { .. } | AreaShape::Disk(_));
    let (mut r, mut t_before) = (*ray, 0.0f32);
    for _ in 0..4 {
        // The interaction record serves the alpha lookup and, when rejected, the spawn.
        // A hit without one (a shape/hit mismatch) is kept.
        let Some(si) = prim_interaction(shapes, prim, hit, &r) else {
            return Some(hit.with_t(t_before + hit.t()));
        };
        if alpha_passes(&alphas[prim.alpha as usize], &r, &si) {
            return Some(hit.with_t(t_before + hit.t()));
        }
        if !two_sided {
            return None;
        }
        let next = si.spawn_ray(r.d);
        // `next` starts where `r` hit (up to the offset), and has the same direction.
        t_before += hit.t();
        hit = intersect_prim(shapes, prim, &next, t_max - t_before)?;
        r = next;
    }
    None
}

/// pbrt-v4 `GeometricPrimitive` alpha test: alpha ≥ 1 keeps the hit, alpha ≤ 0 ignores it,
/// in between the hit is kept with probability alpha, decided by a hash of the ray so that a
/// ray and its shadow rays agree.
#[inline]
fn alpha_passes(alpha: &FloatTexture, ray: &Ray, si: &SurfaceInteraction) -> bool {
    let ctx = TextureEvalContext::at(si.p, si.n, si.uv);
    let a = alpha.evaluate(&ctx);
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

/// The closest hit of `ray` with primitive `prim`, if nearer than `t_max`.
#[inline]
fn intersect_prim(shapes: &Shapes, prim: Prim, ray: &Ray, t_max: f32) -> Option<Hit> {
    match prim.shape {
        AreaShape::Triangle { mesh, tri } => shapes.meshes[mesh as usize]
            .intersect(tri, ray, t_max)
            .map(Hit::Triangle),
        AreaShape::Bilinear { mesh, patch } => shapes.bilinear_meshes[mesh as usize]
            .intersect(patch, ray, t_max)
            .map(Hit::Bilinear),
        AreaShape::Sphere(i) => shapes.spheres[i as usize]
            .intersect(ray, t_max)
            .map(Hit::Quadric),
        AreaShape::Disk(i) => shapes.disks[i as usize]
            .intersect(ray, t_max)
            .map(Hit::Quadric),
        AreaShape::Cylinder(i) => shapes.cylinders[i as usize]
            .intersect(ray, t_max)
            .map(Hit::Quadric),
    }
}

/// The full interaction record for a hit found by [`intersect_prim`].
#[inline(always)]
fn prim_interaction(shapes: &Shapes, p: Prim, hit: Hit, ray: &Ray) -> Option<SurfaceInteraction> {
    let mut si = match (p.shape, hit) {
        (AreaShape::Triangle { mesh, tri }, Hit::Triangle(h)) => {
            shapes.meshes[mesh as usize].interaction(tri, ray, &h)
        }
        (AreaShape::Bilinear { mesh, patch }, Hit::Bilinear(h)) => {
            shapes.bilinear_meshes[mesh as usize].interaction(patch, ray, &h)
        }
        (AreaShape::Sphere(i), Hit::Quadric(h)) => shapes.spheres[i as usize].interaction(ray, &h),
        (AreaShape::Disk(i), Hit::Quadric(h)) => shapes.disks[i as usize].interaction(ray, &h),
        (AreaShape::Cylinder(i), Hit::Quadric(h)) => {
            shapes.cylinders[i as usize].interaction(ray, &h)
        }
        _ => return None,
    };
    si.material = p.material;
    si.area_light = p.light;
    si.medium_interface = p.medium;
    Some(si)
}

/// Builds every object that an instance uses (each once, in parallel, with its own BVH) and
/// the instances' world bounds. Objects no instance uses are not built; instances of empty
/// objects are dropped.
fn build_instances(
    desc: &SceneDesc,
    material_count: usize,
    accel: AccelKind,
    textures: &SceneTextures,
    media: &MediaTable,
    alphas: &mut Vec<Arc<FloatTexture>>,
    warnings: &mut Vec<BuildWarning>,
) -> Result<(Vec<ObjectGeometry>, Vec<Instance>), BuildError> {
    if desc.instances.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let mut used = vec![u32::MAX; desc.objects.len()];
    let mut order = Vec::new();
    for inst in &desc.instances {
        let Some(slot) = used.get_mut(inst.object as usize) else {
            return Err(BuildError::Invalid {
                loc: inst.loc.clone(),
                message: format!("instance of object #{}, which does not exist", inst.object),
            });
        };
        if *slot == u32::MAX {
            *slot = order.len() as u32;
            order.push(inst.object as usize);
        }
    }
    // One object at a time (each build is parallel inside) so alpha textures get stable
    // indices.
    let objects: Vec<ObjectGeometry> = order
        .iter()
        .map(|&o| {
            let od = &desc.objects[o];
            let (shapes, prims) =
                build_shapes(&od.shapes, material_count, None, textures, media, alphas)?;
            let bounds: Vec<Aabb> = prims
                .iter()
                .map(|p| prim_bounds(&shapes, p.shape))
                .collect();
            Ok(ObjectGeometry {
                name: od.name.clone(),
                accel: build_accel(accel, &shapes, &prims, &bounds),
                shapes,
                prims,
            })
        })
        .collect::<Result<_, BuildError>>()?;
    let mut instances = Vec::with_capacity(desc.instances.len());
    for inst in &desc.instances {
        let object = used[inst.object as usize];
        let obj = &objects[object as usize];
        let b = obj.accel.bounds();
        if b.is_empty() {
            continue;
        }
        let t = inst.world_from_instance;
        let m = t.m;
        if !m.is_finite() || !t.m_inv.is_finite() || glam::Mat3::from_mat4(m).determinant() == 0.0 {
            warnings.push(BuildWarning {
                loc: inst.loc.clone(),
                message: format!(
                    "instance of \"{}\" has a singular transform; skipped",
                    obj.name
                ),
            });
            continue;
        }
        instances.push(Instance {
            object,
            world_from_instance: t,
            bounds: b.transform(&t),
        });
    }
    Ok((objects, instances))
}

/// Builds the shapes of `descs` (world-space meshes, quadrics with their transforms) and one
/// primitive per triangle or quadric. Area lights are created when `lights` is given (the
/// world); object definitions pass `None` (pbrt-v4 does not support area lights in instances,
/// the parser already warned).
fn build_shapes(
    descs: &[crate::desc::ShapeDesc],
    material_count: usize,
    mut lights: Option<(&mut Vec<Light>, &mut Vec<MediumInterface>)>,
    textures: &SceneTextures,
    media: &MediaTable,
    alphas: &mut Vec<Arc<FloatTexture>>,
) -> Result<(Shapes, PrimTable), BuildError> {
    let built: Vec<Result<BuiltShape, BuildError>> = descs
        .par_iter()
        .map(|s| {
            let t = &s.world_from_object;
            Ok(match &s.geom {
                ShapeGeom::TriangleMesh(m) => {
                    BuiltShape::Mesh(Mesh::from_desc(m, t, s.reverse_orientation).map_err(|e| {
                        BuildError::Invalid {
                            loc: s.loc.clone(),
                            message: e,
                        }
                    })?)
                }
                ShapeGeom::BilinearMesh(m) => BuiltShape::Bilinear(
                    BilinearMesh::from_desc(m, t, s.reverse_orientation).map_err(|e| {
                        BuildError::Invalid {
                            loc: s.loc.clone(),
                            message: e,
                        }
                    })?,
                ),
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
    let mut prims = PrimTable::new();
    // Emission images, one per decoded image however many shapes use it.
    let mut emission_images: HashMap<*const TexImage, Arc<EmissionImage>> = HashMap::new();
    for (s, b) in descs.iter().zip(built) {
        let b = b?;
        let emission_image = match s.area_light.as_ref().and_then(|al| al.image.as_ref()) {
            None => None,
            Some(im) => Some(match emission_images.get(&Arc::as_ptr(im)) {
                Some(e) => e.clone(),
                None => {
                    let e = EmissionImage::new(im.width, im.height, &im.rgb).ok_or_else(|| {
                        BuildError::Invalid {
                            loc: s.loc.clone(),
                            message: "the area light's emission image has no pixels".into(),
                        }
                    })?;
                    let e = Arc::new(e);
                    emission_images.insert(Arc::as_ptr(im), e.clone());
                    e
                }
            }),
        };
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
        let material = if (s.material as usize) < material_count {
            s.material
        } else {
            return Err(BuildError::Invalid {
                loc: s.loc.clone(),
                message: format!("material #{} does not exist", s.material),
            });
        };
        // One primitive (and, for emitters, one area light) per triangle, patch or quadric.
        // The lights of one shape are consecutive, so the table stores only the first.
        let light_base = match (&s.area_light, lights.as_ref()) {
            (Some(_), Some((lights, _))) => lights.len() as u32,
            _ => crate::prim_table::NONE,
        };
        let mut emit = |shape: AreaShape, area_of_shape: f32, plane: Option<LightPlane>| {
            if let (Some(al), Some((lights, light_media))) = (&s.area_light, lights.as_mut()) {
                light_media.push(MediumInterface {
                    inside: s.media.inside.unwrap_or(VACUUM),
                    outside: s.media.outside.unwrap_or(VACUUM),
                });
                lights.push(Light::DiffuseArea(
                    DiffuseAreaLight::new(
                        shape,
                        al.l,
                        al.scale,
                        al.two_sided,
                        al.power,
                        area_of_shape,
                        emission_image.clone(),
                    )
                    .with_plane(plane),
                ));
            }
        };
        let (run, count) = match b {
            BuiltShape::Mesh(m) => {
                // pbrt-v4 makes one area light per triangle and applies "power" to each
                // triangle's own area; glint does the same so pbrt scenes match.
                let mesh = shapes.meshes.len() as u32;
                let n = m.num_triangles() as u32;
                if s.area_light.is_some() {
                    for tri in 0..n {
                        emit(
                            AreaShape::Triangle { mesh, tri },
                            m.triangle_area(tri),
                            LightPlane::of_triangle(&m, tri),
                        );
                    }
                }
                shapes.meshes.push(m);
                (RunShape::Mesh(mesh), n)
            }
            BuiltShape::Bilinear(m) => {
                // One area light per patch, as pbrt-v4.
                let mesh = shapes.bilinear_meshes.len() as u32;
                let n = m.num_patches() as u32;
                if s.area_light.is_some() {
                    for patch in 0..n {
                        emit(AreaShape::Bilinear { mesh, patch }, m.area(patch), None);
                    }
                }
                shapes.bilinear_meshes.push(m);
                (RunShape::Bilinear(mesh), n)
            }
            BuiltShape::Sphere(sp) => {
                let i = shapes.spheres.len() as u32;
                emit(AreaShape::Sphere(i), sp.area(), None);
                shapes.spheres.push(sp);
                (RunShape::Sphere(i), 1)
            }
            BuiltShape::Disk(d) => {
                let i = shapes.disks.len() as u32;
                emit(AreaShape::Disk(i), d.area(), None);
                shapes.disks.push(d);
                (RunShape::Disk(i), 1)
            }
            BuiltShape::Cylinder(c) => {
                let i = shapes.cylinders.len() as u32;
                emit(AreaShape::Cylinder(i), c.area(), None);
                shapes.cylinders.push(c);
                (RunShape::Cylinder(i), 1)
            }
        };
        let medium = media.index_of(&s.media);
        prims
            .push(run, count, material, alpha, light_base, medium)
            .map_err(|_| BuildError::Invalid {
                loc: s.loc.clone(),
                message: format!(
                    "too many primitives: {} so far plus {count} here exceed 2^32 - 1",
                    prims.len()
                ),
            })?;
    }
    prims.shrink_to_fit();

    Ok((shapes, prims))
}

enum BuiltShape {
    Mesh(Mesh),
    Bilinear(BilinearMesh),
    Sphere(Sphere),
    Disk(Disk),
    Cylinder(Cylinder),
}

#[derive(Clone, Copy)]
enum Hit {
    Triangle(crate::shape::triangle::TriangleHit),
    Quadric(ShapeHit),
    Bilinear(crate::shape::bilinear::BilinearHit),
}

impl Hit {
    /// The same hit at parameter `t`.
    #[inline]
    fn with_t(mut self, t: f32) -> Hit {
        match &mut self {
            Hit::Triangle(h) => h.t = t,
            Hit::Quadric(h) => h.t = t,
            Hit::Bilinear(h) => h.t = t,
        }
        self
    }

    #[inline]
    fn t(&self) -> f32 {
        match self {
            Hit::Triangle(h) => h.t,
            Hit::Quadric(h) => h.t,
            Hit::Bilinear(h) => h.t,
        }
    }
}

fn prim_bounds(shapes: &Shapes, s: AreaShape) -> Aabb {
    match s {
        AreaShape::Triangle { mesh, tri } => shapes.meshes[mesh as usize].triangle_bounds(tri),
        AreaShape::Bilinear { mesh, patch } => shapes.bilinear_meshes[mesh as usize].bounds(patch),
        AreaShape::Sphere(i) => shapes.spheres[i as usize].bounds(),
        AreaShape::Disk(i) => shapes.disks[i as usize].bounds(),
        AreaShape::Cylinder(i) => shapes.cylinders[i as usize].bounds(),
    }
}
