//! pbrt-v4 `mix`: one of two materials per hit, chosen with probability `amount`.

use crate::geometry::SurfaceInteraction;
use crate::sampler::hash::{hash4, to_unit_f32};
use crate::texture::{FloatTexture, TextureEvalContext};
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct MixMaterial {
    pub materials: [u32; 2],
    pub amount: f32,
    /// "amount" as a float texture (overrides `amount`).
    pub amount_tex: Option<Arc<FloatTexture>>,
}

impl MixMaterial {
    /// pbrt-v4: material 0 if amount ≤ 0, 1 if ≥ 1, else a hash of (p, wo) decides.
    pub fn choose(&self, si: &SurfaceInteraction, depth: u32) -> u32 {
        let amount = match &self.amount_tex {
            Some(t) => t.evaluate(&TextureEvalContext::from_interaction(si)),
            None => self.amount,
        };
        if amount <= 0.0 {
            return self.materials[0];
        }
        if amount >= 1.0 {
            return self.materials[1];
        }
        let h = hash4(
            ((si.p.x.to_bits() as u64) << 32) | si.p.y.to_bits() as u64,
            ((si.p.z.to_bits() as u64) << 32) | si.wo.x.to_bits() as u64,
            ((si.wo.y.to_bits() as u64) << 32) | si.wo.z.to_bits() as u64,
            depth as u64,
        );
        if amount < to_unit_f32(h) {
            self.materials[0]
        } else {
            self.materials[1]
        }
    }
}
