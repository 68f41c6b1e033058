//! Shading-normal perturbation: bump mapping by a float displacement texture (pbrt-v4
//! `BumpMap`, materials.h; Blinn 1978) and tangent-space normal maps (pbrt-v4 `NormalMap`).
//! Both return the perturbed (∂p/∂u, ∂p/∂v); the shading normal is their cross product.

use super::{FloatTexture, MipMap, TextureEvalContext};
use crate::geometry::SurfaceInteraction;
use glam::{Vec2, Vec3};

/// pbrt-v4 `BumpMap`: forward differences of the displacement d over half the uv
/// footprint (0.0005 when there is none): ∂p'/∂u = ∂p/∂u + (∂d/∂u) n + d ∂n/∂u, likewise v.
pub fn bump_map(disp: &FloatTexture, si: &SurfaceInteraction) -> (Vec3, Vec3) {
    let ctx = TextureEvalContext::from_interaction(si);
    let mut du = 0.5 * (si.dudx.abs() + si.dudy.abs());
    if du == 0.0 {
        du = 0.0005;
    }
    let mut shifted = ctx;
    shifted.p = ctx.p + du * si.dpdu;
    shifted.uv = ctx.uv + Vec2::new(du, 0.0);
    let u_displace = disp.evaluate(&shifted);
    let mut dv = 0.5 * (si.dvdx.abs() + si.dvdy.abs());
    if dv == 0.0 {
        dv = 0.0005;
    }
    shifted.p = ctx.p + dv * si.dpdv;
    shifted.uv = ctx.uv + Vec2::new(0.0, dv);
    let v_displace = disp.evaluate(&shifted);
    let displace = disp.evaluate(&ctx);
    let dpdu = si.dpdu + (u_displace - displace) / du * si.ns + displace * si.dndu;
    let dpdv = si.dpdv + (v_displace - displace) / dv * si.ns + displace * si.dndv;
    (dpdu, dpdv)
}

/// pbrt-v4 `NormalMap`: the map's RGB in [0, 1] is a tangent-space normal 2·rgb − 1 in the
/// frame (∂p/∂u, n × ∂p/∂u, n); the uvs go through `lookup`'s scale and offset and t is
/// flipped for the image lookup, which wraps as the map was built.
pub fn normal_map(
    map: &MipMap,
    lookup: &crate::desc::NormalMapLookup,
    si: &SurfaceInteraction,
) -> (Vec3, Vec3) {
    let (s, t) = (
        lookup.su * si.uv.x + lookup.du,
        lookup.sv * si.uv.y + lookup.dv,
    );
    let uv = Vec2::new(s, 1.0 - t);
    let c = map.bilerp(0, uv);
    let local = Vec3::new(2.0 * c.r - 1.0, 2.0 * c.g - 1.0, 2.0 * c.b - 1.0).normalize_or_zero();
    if local == Vec3::ZERO {
        return (si.dpdu, si.dpdv);
    }
    // The frame is (∂p/∂u ⊥ n, n × x, n), or with a mesh tangent frame glTF's
    // (t ⊥ n, w·(n × x), n).
    let z = si.ns;
    let (t, w) = if si.tangent.w != 0.0 {
        (si.tangent.truncate(), si.tangent.w)
    } else {
        (si.dpdu, 1.0)
    };
    let x = (t - z * z.dot(t)).normalize_or_zero();
    if x == Vec3::ZERO {
        return (si.dpdu, si.dpdv);
    }
    let y = w * z.cross(x);
    let ns = (x * local.x + y * local.y + z * local.z).normalize();
    let (ulen, vlen) = (si.dpdu.length(), si.dpdv.length());
    // Gram–Schmidt ∂p/∂u against the new normal.
    let dpdu = (si.dpdu - ns * ns.dot(si.dpdu)).normalize_or_zero() * ulen;
    let dpdv = ns.cross(dpdu).normalize_or_zero() * vlen;
    (dpdu, dpdv)
}

/// pbrt-v4 `SetShadingGeometry` after bump or normal mapping: the shading normal is
/// ∂p/∂u × ∂p/∂v turned to the geometric normal's side; the shading tangent is ∂p/∂u.
pub fn apply_shading(si: &mut SurfaceInteraction, dpdu: Vec3, dpdv: Vec3) {
    let ns = dpdu.cross(dpdv).normalize_or_zero();
    if ns == Vec3::ZERO || !ns.is_finite() {
        return;
    }
    si.ns = if ns.dot(si.n) < 0.0 { -ns } else { ns };
    si.dpdu = dpdu;
    si.dpdv = dpdv;
}
