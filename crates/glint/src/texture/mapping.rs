//! Texture coordinate mappings (pbrt-v4 `TextureMapping2D` / `TextureMapping3D`,
//! textures.h): uv, spherical, cylindrical and planar 2D mappings and the 3D point-transform
//! mapping, each with the screen-space derivatives that filtering needs.

use super::TextureEvalContext;
use crate::math::Transform;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// 2D texture coordinates and their screen-space derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TexCoord2D {
    pub st: Vec2,
    pub dsdx: f32,
    pub dsdy: f32,
    pub dtdx: f32,
    pub dtdy: f32,
}

/// 3D texture-space point and its screen-space derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TexCoord3D {
    pub p: Vec3,
    pub dpdx: Vec3,
    pub dpdy: Vec3,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TextureMapping2D {
    /// "uscale" su, "vscale" sv, "udelta" du, "vdelta" dv: st = (su·u + du, sv·v + dv).
    Uv { su: f32, sv: f32, du: f32, dv: f32 },
    /// (θ/π, φ/2π) of the point in texture space.
    Spherical { texture_from_render: Transform },
    /// ((π + atan2(y, x))/2π, z) in texture space.
    Cylindrical { texture_from_render: Transform },
    /// "v1", "v2", "udelta", "vdelta": st = (ds + p·vs, dt + p·vt).
    Planar {
        texture_from_render: Transform,
        vs: Vec3,
        vt: Vec3,
        ds: f32,
        dt: f32,
    },
}

impl Default for TextureMapping2D {
    fn default() -> Self {
        TextureMapping2D::Uv {
            su: 1.0,
            sv: 1.0,
            du: 0.0,
            dv: 0.0,
        }
    }
}

impl TextureMapping2D {
    pub fn map(&self, ctx: &TextureEvalContext) -> TexCoord2D {
        match self {
            TextureMapping2D::Uv { su, sv, du, dv } => TexCoord2D {
                st: Vec2::new(su * ctx.uv.x + du, sv * ctx.uv.y + dv),
                dsdx: su * ctx.dudx,
                dsdy: su * ctx.dudy,
                dtdx: sv * ctx.dvdx,
                dtdy: sv * ctx.dvdy,
            },
            TextureMapping2D::Spherical {
                texture_from_render: t,
            } => {
                let pt = t.point(ctx.p);
                let x2y2 = pt.x * pt.x + pt.y * pt.y;
                let sqrtx2y2 = x2y2.sqrt();
                let dsdp = Vec3::new(-pt.y, pt.x, 0.0) / (2.0 * PI * x2y2);
                let dtdp = 1.0 / (PI * (x2y2 + pt.z * pt.z))
                    * Vec3::new(pt.x * pt.z / sqrtx2y2, pt.y * pt.z / sqrtx2y2, -sqrtx2y2);
                let (dpdx, dpdy) = (t.vector(ctx.dpdx), t.vector(ctx.dpdy));
                let v = pt.normalize_or_zero();
                // pbrt-v4 SphericalMapping: s from θ, t from φ.
                let theta = v.z.clamp(-1.0, 1.0).acos();
                let mut phi = v.y.atan2(v.x);
                if phi < 0.0 {
                    phi += 2.0 * PI;
                }
                finite(TexCoord2D {
                    st: Vec2::new(theta / PI, phi / (2.0 * PI)),
                    dsdx: dsdp.dot(dpdx),
                    dsdy: dsdp.dot(dpdy),
                    dtdx: dtdp.dot(dpdx),
                    dtdy: dtdp.dot(dpdy),
                })
            }
            TextureMapping2D::Cylindrical {
                texture_from_render: t,
            } => {
                let pt = t.point(ctx.p);
                let x2y2 = pt.x * pt.x + pt.y * pt.y;
                let dsdp = Vec3::new(-pt.y, pt.x, 0.0) / (2.0 * PI * x2y2);
                let dtdp = Vec3::Z;
                let (dpdx, dpdy) = (t.vector(ctx.dpdx), t.vector(ctx.dpdy));
                finite(TexCoord2D {
                    st: Vec2::new((PI + pt.y.atan2(pt.x)) / (2.0 * PI), pt.z),
                    dsdx: dsdp.dot(dpdx),
                    dsdy: dsdp.dot(dpdy),
                    dtdx: dtdp.dot(dpdx),
                    dtdy: dtdp.dot(dpdy),
                })
            }
            TextureMapping2D::Planar {
                texture_from_render: t,
                vs,
                vt,
                ds,
                dt,
            } => {
                let v = t.point(ctx.p);
                let (dpdx, dpdy) = (t.vector(ctx.dpdx), t.vector(ctx.dpdy));
                TexCoord2D {
                    st: Vec2::new(ds + v.dot(*vs), dt + v.dot(*vt)),
                    dsdx: vs.dot(dpdx),
                    dsdy: vs.dot(dpdy),
                    dtdx: vt.dot(dpdx),
                    dtdy: vt.dot(dpdy),
                }
            }
        }
    }
}

/// Derivatives at the mapping's poles are infinite; no filtering there is better than NaN.
fn finite(mut c: TexCoord2D) -> TexCoord2D {
    for d in [&mut c.dsdx, &mut c.dsdy, &mut c.dtdx, &mut c.dtdy] {
        if !d.is_finite() {
            *d = 0.0;
        }
    }
    if !c.st.is_finite() {
        c.st = Vec2::ZERO;
    }
    c
}

/// pbrt-v4 `PointTransformMapping`: texture space from render space by the inverse CTM at
/// the `Texture` directive.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct TextureMapping3D {
    pub texture_from_render: Transform,
}

impl TextureMapping3D {
    #[inline]
    pub fn map(&self, ctx: &TextureEvalContext) -> TexCoord3D {
        let t = &self.texture_from_render;
        TexCoord3D {
            p: t.point(ctx.p),
            dpdx: t.vector(ctx.dpdx),
            dpdy: t.vector(ctx.dpdy),
        }
    }
}
