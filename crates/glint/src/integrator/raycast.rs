//! First hit only: a simple "eye light" shading, or a debug view of one surface property.

use super::Tracer;
use crate::geometry::Ray;
use crate::material::Material;
use crate::math::Rgb;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayCastAov {
    /// Albedo × |cos θ| between the view direction and the shading normal, plus emission.
    Shaded,
    /// Shading normal mapped from [−1, 1] to [0, 1].
    Normal,
    /// Distance from the camera along the ray, in scene units.
    Depth,
    Albedo,
}

impl std::str::FromStr for RayCastAov {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "shaded" => RayCastAov::Shaded,
            "normal" => RayCastAov::Normal,
            "depth" => RayCastAov::Depth,
            "albedo" => RayCastAov::Albedo,
            _ => {
                return Err(format!(
                    "unknown AOV \"{s}\" (expected shaded, normal, depth or albedo)"
                ))
            }
        })
    }
}

#[derive(Clone, Debug)]
pub struct RayCastIntegrator {
    pub aov: RayCastAov,
}

impl RayCastIntegrator {
    pub fn li(&self, t: &mut Tracer, ray: &Ray) -> Rgb {
        let mut ray = *ray;
        // Interfaces are invisible: step through them (bounded, in case of stacked surfaces).
        for _ in 0..64 {
            let Some(mut si) = t.intersect(&ray, f32::INFINITY) else {
                return if self.aov == RayCastAov::Shaded {
                    t.scene.escaped(ray.d)
                } else {
                    Rgb::BLACK
                };
            };
            let m = t.scene.material_at(&si);
            if let Material::Interface = m {
                ray = si.spawn_ray(ray.d);
                continue;
            }
            m.shade(&mut si);
            return match self.aov {
                RayCastAov::Normal => Rgb::new(
                    si.ns.x * 0.5 + 0.5,
                    si.ns.y * 0.5 + 0.5,
                    si.ns.z * 0.5 + 0.5,
                ),
                RayCastAov::Depth => Rgb::splat((si.p - ray.o).length()),
                RayCastAov::Albedo => m.albedo_at(&si),
                RayCastAov::Shaded => {
                    let mut l = m.albedo_at(&si) * si.ns.dot(si.wo).abs();
                    if si.area_light != u32::MAX {
                        l += t.scene.lights[si.area_light as usize].l(si.n, si.uv, si.wo);
                    }
                    l
                }
            };
        }
        Rgb::BLACK
    }
}
