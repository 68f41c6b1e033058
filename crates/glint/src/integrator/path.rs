//! Unidirectional path tracing with next-event estimation and multiple importance sampling
//! (Veach 1997 ch. 9; pbrt-v4 `PathIntegrator`, whose depth counting and Russian roulette it
//! follows: emission is collected at vertices 1…maxdepth+1, light samples at 1…maxdepth).
//!
//! A path is a [`PathState`] advanced one vertex at a time by [`PathIntegrator::step`],
//! which leaves the light sample's shadow ray to its caller: [`PathIntegrator::li`] traces
//! it at once. The wavefront loop ([`super::wavefront`]) runs `step`'s three parts itself
//! ([`PathIntegrator::shade`], the light sample, [`PathIntegrator::next_ray`]) for many
//! paths, their light samples in one batch ([`crate::light::sample_li_mis_batch`]) and
//! their shadow rays together. Both add the same numbers in the same order, so their
//! images are identical.

use super::{EmissionMis, Tracer};
use crate::geometry::{Ray, SurfaceInteraction};
use crate::light::{LiRequest, LightLiSample, LightSampleContext};
use crate::material::{Bsdf, BsdfSample, TransportMode};
use crate::math::{sampling::power_heuristic, Rgb};
use crate::sampler::Sampler;

#[derive(Clone, Debug)]
pub struct PathIntegrator {
    pub max_depth: u32,
    pub regularize: bool,
}

/// What a path carries from one vertex to the next.
#[derive(Clone, Copy, Debug)]
pub struct PathState {
    /// Radiance gathered so far.
    pub l: Rgb,
    /// The ray to trace next.
    pub ray: Ray,
    beta: Rgb,
    depth: u32,
    specular_bounce: bool,
    eta_scale: f32,
    prev_ctx: Option<LightSampleContext>,
    prev_pdf: f32,
    any_non_specular: bool,
}

impl PathState {
    /// [`PathState::new`] in place, field by field, its camera ray written by `camera`
    /// (whose result is returned): built on the stack and copied into a wavefront slot, the
    /// state, and then the ray, were reloaded by wider loads than their stores (a stall per
    /// path).
    #[inline(always)]
    pub fn restart<T>(&mut self, camera: impl FnOnce(&mut Ray) -> T) -> T {
        let out = camera(&mut self.ray);
        self.l = Rgb::BLACK;
        self.beta = Rgb::WHITE;
        self.depth = 0;
        self.specular_bounce = false;
        self.eta_scale = 1.0;
        self.prev_ctx = None;
        self.prev_pdf = 0.0;
        self.any_non_specular = false;
        out
    }

    /// The path's scattering vertices so far: 0 while its ray is the camera ray (or that
    /// ray continued through interfaces).
    #[inline(always)]
    pub(crate) fn depth(&self) -> u32 {
        self.depth
    }

    /// The path's throughput.
    #[inline(always)]
    pub(crate) fn beta(&self) -> Rgb {
        self.beta
    }

    pub fn new(camera_ray: &Ray) -> PathState {
        PathState {
            l: Rgb::BLACK,
            ray: *camera_ray,
            beta: Rgb::WHITE,
            depth: 0,
            specular_bounce: false,
            eta_scale: 1.0,
            prev_ctx: None,
            prev_pdf: 0.0,
            any_non_specular: false,
        }
    }
}

/// A light sample's shadow ray, and the radiance it adds to the path's if unblocked.
#[derive(Clone, Copy, Debug)]
pub struct ShadowTest {
    pub ray: Ray,
    pub t_max: f32,
    pub l: Rgb,
}

/// What [`PathIntegrator::step`] leaves to its caller.
#[derive(Clone, Copy, Debug)]
pub struct Step {
    /// The light sample's shadow ray, to be traced before the path's next ray.
    pub shadow: Option<ShadowTest>,
    /// The path has ended (after its shadow ray).
    pub done: bool,
}

impl PathIntegrator {
    pub fn li(&self, t: &mut Tracer, camera_ray: &Ray, sampler: &mut Sampler) -> Rgb {
        let mut path = PathState::new(camera_ray);
        loop {
            // Borrowed in place: moving the interaction out of the Option copies it.
            let mut hit = t.intersect(&path.ray, f32::INFINITY);
            let step = self.step(t, &mut path, hit.as_mut(), sampler);
            if let Some(s) = step.shadow {
                if !t.occluded(&s.ray, s.t_max) {
                    path.l += s.l;
                }
            }
            if step.done {
                return path.l;
            }
        }
    }

    /// Advances `path` past the vertex its ray found (`hit`; `None` when it escaped): the
    /// emission seen there, the light sample (its shadow ray returned, not traced), and the
    /// next ray, unless the path ends. The wavefront loop runs the same three parts
    /// ([`PathIntegrator::shade`], the light sample, [`PathIntegrator::next_ray`]) with many
    /// paths' light samples batched in between.
    #[inline(always)]
    pub fn step(
        &self,
        t: &mut Tracer,
        path: &mut PathState,
        hit: Option<&mut SurfaceInteraction>,
        sampler: &mut Sampler,
    ) -> Step {
        let mut slot = None;
        let (si, bsdf, wants_light) = match self.shade(t, path, hit, &mut slot) {
            Shade::Ended => {
                return Step {
                    shadow: None,
                    done: true,
                }
            }
            Shade::PassedThrough => {
                return Step {
                    shadow: None,
                    done: false,
                }
            }
            Shade::Surface {
                si,
                bsdf,
                wants_light,
            } => (si, bsdf, wants_light),
        };
        let light = if wants_light {
            choose_light(t, si, sampler)
        } else {
            None
        };
        let shadow = light.and_then(|chosen| {
            let (ray, t_max, ld) = light_contribution(t.scene, si, bsdf, chosen)?;
            Some(ShadowTest {
                ray,
                t_max,
                l: path.beta * ld,
            })
        });
        let done = self.next_ray(t, path, si, bsdf, sampler);
        Step { shadow, done }
    }

    /// The first part of [`PathIntegrator::step`]: the emission at the vertex, its BSDF, and
    /// whether it takes a light sample. It draws no sample number: the light sample's are
    /// the next the path draws ([`choose_light`]).
    ///
    /// The BSDF is built in `slot`, left `None` unless the result is [`Shade::Surface`]
    /// (see [`crate::material::Material::bsdf_in`] for why it is not returned).
    #[inline(always)]
    pub fn shade<'a>(
        &self,
        t: &mut Tracer,
        path: &mut PathState,
        hit: Option<&'a mut SurfaceInteraction>,
        slot: &'a mut Option<Bsdf>,
    ) -> Shade<'a> {
        let scene = t.scene;
        let p = path;
        let mis = EmissionMis {
            unweighted: p.depth == 0 || p.specular_bounce,
            prev: p.prev_ctx.as_ref(),
            prev_pdf: p.prev_pdf,
        };
        let Some(si) = hit else {
            p.l += p.beta * mis.escaped(scene, &p.ray);
            return Shade::Ended;
        };
        p.l += p.beta * mis.area(scene, &p.ray, si);
        let m = scene.material_at(si);
        m.bsdf_in(si, slot);
        if slot.is_none() {
            // Interface: continue through without counting a bounce.
            p.ray = si.spawn_ray(p.ray.d);
            return Shade::PassedThrough;
        }
        if p.depth == self.max_depth {
            *slot = None;
            return Shade::Ended;
        }
        let Some(bsdf) = slot.as_mut() else {
            unreachable!("the slot was filled above")
        };
        p.depth += 1;
        // pbrt-v4 "regularize": widen near-specular lobes after a diffuse or glossy
        // bounce, trading bias for fewer fireflies from caustic paths.
        if self.regularize && p.any_non_specular {
            bsdf.regularize();
        }
        let wants_light = !bsdf.bxdf.is_specular();
        Shade::Surface {
            si,
            bsdf,
            wants_light,
        }
    }

    /// The last part of [`PathIntegrator::step`]: the BSDF sample that makes the path's next
    /// ray, and Russian roulette; `true` when the path ends.
    #[inline(always)]
    pub fn next_ray(
        &self,
        t: &mut Tracer,
        p: &mut PathState,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        sampler: &mut Sampler,
    ) -> bool {
        let uc = sampler.get_1d();
        let u = sampler.get_2d();
        let bs = bsdf.sample_f(si.wo, uc, u, TransportMode::Radiance);
        self.follow_sample(t, p, si, bsdf, bs, sampler)
    }

    /// The rest of [`PathIntegrator::next_ray`] once the BSDF sample `bs` is taken (from
    /// `next_ray`'s two sample numbers): the path's next ray and Russian roulette; `true`
    /// when the path ends.
    #[inline(always)]
    pub fn follow_sample(
        &self,
        t: &mut Tracer,
        p: &mut PathState,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        bs: Option<BsdfSample>,
        sampler: &mut Sampler,
    ) -> bool {
        let Some(bs) = bs else {
            return true;
        };
        p.beta *= bs.f * bs.wi.dot(si.ns).abs() / bs.pdf;
        // Layered BSDFs return a sampling weight whose pdf is only proportional to the
        // true density; MIS needs the density itself.
        p.prev_pdf = if bs.pdf_is_proportional {
            bsdf.pdf(si.wo, bs.wi)
        } else {
            bs.pdf
        };
        p.specular_bounce = bs.kind.is_specular();
        p.any_non_specular |= !p.specular_bounce;
        if bs.kind.is_transmission() {
            p.eta_scale *= bs.eta * bs.eta;
        }
        p.prev_ctx = Some(LightSampleContext::from_interaction(si));
        t.counters.indirect_rays += 1;
        p.ray = si.spawn_ray(bs.wi);

        // Russian roulette on the throughput with the radiance scaling of refraction
        // removed (pbrt-v4), after the first two vertices.
        let rr_beta = p.beta * p.eta_scale;
        let max = rr_beta.max_component();
        if max < 1.0 && p.depth > 1 {
            let q = (1.0 - max).max(0.0);
            if sampler.get_1d() < q {
                return true;
            }
            p.beta /= 1.0 - q;
        }
        p.beta.is_black()
    }
}

/// What [`PathIntegrator::shade`] found at a path's vertex.
pub enum Shade<'a> {
    /// The path ends here (escaped, or at its maximum depth).
    Ended,
    /// A medium interface: the path's ray continues through it.
    PassedThrough,
    /// A surface to scatter from, and whether it takes a light sample ([`choose_light`],
    /// whose numbers are the next the path draws).
    Surface {
        si: &'a mut SurfaceInteraction,
        bsdf: &'a Bsdf,
        wants_light: bool,
    },
}

/// The light sample's shadow test for the path `p` at `si`, from the chosen light's sample
/// `ls` (the rest of pbrt-v4 `SampleLd`): `None` when it contributes nothing whatever the
/// visibility.
#[inline(always)]
pub fn shadow_test(
    scene: &crate::scene::Scene,
    p: &PathState,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    (req, p_choose): (&LiRequest, f32),
    ls: &LightLiSample,
) -> Option<ShadowTest> {
    let light = &scene.lights[req.light as usize];
    contribution(si, bsdf, light.is_delta(), p_choose, ls).map(|(ray, t_max, ld)| ShadowTest {
        ray,
        t_max,
        l: p.beta * ld,
    })
}

/// One light sample with MIS against BSDF sampling (pbrt-v4 `PathIntegrator::SampleLd`).
pub fn sample_ld(
    t: &mut Tracer,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    sampler: &mut Sampler,
) -> Rgb {
    match light_sample(t, si, bsdf, sampler) {
        Some((ray, t_max, ld)) if !t.occluded(&ray, t_max) => ld,
        _ => Rgb::BLACK,
    }
}

/// [`sample_ld`] up to its shadow ray: that ray, its extent, and the light sample's MIS
/// weighted contribution if the ray is unblocked; `None` when the sample contributes
/// nothing whatever the visibility.
#[inline(always)]
fn light_sample(
    t: &mut Tracer,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    sampler: &mut Sampler,
) -> Option<(Ray, f32, Rgb)> {
    light_contribution(t.scene, si, bsdf, choose_light(t, si, sampler)?)
}

/// The chosen light's sample and [`contribution`].
#[inline(always)]
fn light_contribution(
    scene: &crate::scene::Scene,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    (req, p_choose): (LiRequest, f32),
) -> Option<(Ray, f32, Rgb)> {
    let light = &scene.lights[req.light as usize];
    let ls = light.sample_li_mis(&req.ctx, req.u, &scene.shapes)?;
    contribution(si, bsdf, light.is_delta(), p_choose, &ls)
}

/// The first half of pbrt-v4 `SampleLd`: the light chosen for `si`, with its probability,
/// and the numbers its sample will use.
#[inline(always)]
pub fn choose_light(
    t: &Tracer,
    si: &SurfaceInteraction,
    sampler: &mut Sampler,
) -> Option<(LiRequest, f32)> {
    let (ctx, ul, u) = light_numbers(si, sampler);
    let (light, p_choose) = t.scene.light_sampler.sample(&ctx, ul)?;
    Some((LiRequest { light, ctx, u }, p_choose))
}

/// What [`choose_light`] draws before it chooses: the receiver, the number that chooses
/// the light and the 2-D number of its sample.
#[inline(always)]
pub fn light_numbers(
    si: &SurfaceInteraction,
    sampler: &mut Sampler,
) -> (LightSampleContext, f32, glam::Vec2) {
    let (ul, u) = light_sample_numbers(sampler);
    (LightSampleContext::from_interaction(si), ul, u)
}

/// The numbers of [`light_numbers`]: the one that chooses the light and the 2-D one of its
/// sample.
#[inline(always)]
pub fn light_sample_numbers(sampler: &mut Sampler) -> (f32, glam::Vec2) {
    let ul = sampler.get_1d();
    (ul, sampler.get_2d())
}

/// The second half of pbrt-v4 `SampleLd`, from a light's sample `ls` (`is_delta`: the
/// light is a delta light): the shadow ray, its extent, and the MIS-weighted contribution
/// if the ray is unblocked.
#[inline(always)]
pub(crate) fn contribution(
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    is_delta: bool,
    p_choose: f32,
    ls: &LightLiSample,
) -> Option<(Ray, f32, Rgb)> {
    let (f, p_b) = bsdf.f_pdf(si.wo, ls.wi, TransportMode::Radiance);
    let f = f * ls.wi.dot(si.ns).abs();
    if f.is_black() {
        return None;
    }
    let (ray, t_max) = Tracer::shadow_ray(si, ls);
    let p_l = p_choose * ls.pdf;
    let ld = if is_delta {
        f * ls.l / p_l
    } else {
        f * ls.l * (power_heuristic(1.0, p_l, 1.0, p_b) / p_l)
    };
    Some((ray, t_max, ld))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// `restart` writes every field `new` sets: a field it missed would carry one path's
    /// state into the next in the wavefront's slots.
    #[test]
    fn restart_is_new_in_place() {
        let mut p = PathState::new(&Ray::new(Vec3::ZERO, Vec3::Z));
        p.l = Rgb::WHITE;
        p.beta = Rgb::splat(0.25);
        p.depth = 5;
        p.specular_bounce = true;
        p.eta_scale = 2.25;
        p.prev_ctx = Some(LightSampleContext {
            p: Vec3::ONE,
            n: Vec3::Y,
            p_error: Vec3::splat(1e-6),
        });
        p.prev_pdf = 3.0;
        p.any_non_specular = true;
        let ray = Ray::new(Vec3::new(1.0, 2.0, 3.0), Vec3::X);
        assert_eq!(p.restart(|r| *r = ray), ());
        assert_eq!(format!("{p:?}"), format!("{:?}", PathState::new(&ray)));
        // What the camera returns is passed on, and its ray is the one written.
        assert_eq!(p.restart(|r| r.o.x), 1.0);
    }
}
