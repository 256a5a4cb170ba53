//! Solid-angle sampling of the emitters (Arvo 1995, "Stratified sampling of spherical
//! triangles"): directions uniform inside each emitter's spherical triangle, pdf = P(e)/Ω_e,
//! L ≈ (1/N) Σ L_e f_r V |cos θ| / p(ω). Unlike area sampling there is no 1/d² in the weight,
//! so receivers close to a large light keep a low variance. Tiny and near-hemispherical
//! solid angles fall back to area sampling (see `light_sample`).

use super::connect::{prepare, visible};
use super::light_sample;
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::Rng;
use glam::Vec3;

pub fn estimate(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    n: u32,
    rng: &mut Rng,
    stats: &mut Stats,
) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for _ in 0..n {
        let Some(ls) = light_sample::sample(ctx, s, rng) else {
            continue;
        };
        let Some(c) = prepare(s, bsdf, &ls.light, stats) else {
            continue;
        };
        // Delta lights: pdf is the selection probability and the measure is the point's.
        let weight = if ls.delta {
            c.cos_theta / (c.dist2 * ls.pdf)
        } else {
            c.cos_theta / ls.pdf
        };
        if visible(ctx, s, &ls.light, stats) {
            sum += c.le_f * weight;
        }
    }
    sum / n.max(1) as f32
}
