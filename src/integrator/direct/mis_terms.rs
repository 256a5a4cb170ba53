//! The weight of MIS's BSDF strategy (Veach 1997 ch. 9): the power heuristic (eq 9.13) of a BSDF
//! sample that reached an emitter against the N light samples that could have drawn the same
//! point (the path loop's `fused/mis.rs` runs both strategies in lanes).

use super::light_sample;
use crate::integrator::Context;
use crate::sampling::power_heuristic;
use glam::Vec3;

/// The power-heuristic weight of a BSDF sample (density `pdf_bsdf`) from `p` that reached the
/// point `y` of emitter `index`, against the N light samples that could have drawn it.
#[inline]
pub fn bsdf_weight(ctx: &Context, p: Vec3, pdf_bsdf: f32, n: u32, index: usize, y: Vec3) -> f32 {
    let nf = n as f32;
    power_heuristic(nf, pdf_bsdf, nf, light_sample::pdf(ctx, p, index, y))
}
