//! Solid-angle sampling of the emitters (Arvo 1995, "Stratified sampling of spherical
//! triangles"): directions uniform inside each emitter's spherical triangle, pdf = P(e)/Ω_e,
//! L ≈ (1/N) Σ L_e f_r V |cos θ| / p(ω). Unlike area sampling there is no 1/d² in the weight,
//! so receivers close to a large light keep a low variance. Tiny and near-hemispherical
//! solid angles fall back to area sampling (see `light_sample`).

use super::connect::{prepare, visible};
use super::light_sample;
use super::{geometry_weight, mean_radiance};
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::Rng;
use glam::{DVec3, Vec3};

pub fn estimate(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    n: u32,
    rng: &mut Rng,
    stats: &mut Stats,
) -> Vec3 {
    let mut sum = DVec3::ZERO;
    for _ in 0..n {
        let Some(ls) = light_sample::sample(ctx, s, rng) else {
            continue;
        };
        let Some(c) = prepare(s, bsdf, &ls.light, stats) else {
            continue;
        };
        // Delta lights: pdf is the selection probability and the measure is the point's. The
        // products stay in f64: d² p can be below f32's smallest normal for a touching light.
        let weight = if ls.delta {
            geometry_weight(c.le_f, c.cos_theta, 1.0, c.dist2, ls.pdf)
        } else {
            geometry_weight(c.le_f, c.cos_theta, 1.0, 1.0, ls.pdf)
        };
        if visible(ctx, s, &ls.light, stats) {
            sum += weight;
        }
    }
    mean_radiance(sum, n)
}
