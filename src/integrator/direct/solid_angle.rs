//! Solid-angle sampling of the emitters (Arvo 1995, "Stratified sampling of spherical
//! triangles"): directions uniform inside each emitter's spherical triangle, pdf = P(e)/Ω_e,
//! L ≈ (1/N) Σ L_e f_r V |cos θ| / p(ω). Unlike area sampling there is no 1/d² in the weight,
//! so receivers close to a large light keep a low variance. Tiny and near-hemispherical
//! solid angles fall back to area sampling (see `light_sample`).

use super::connect::prepare;
use super::geometry_weight;
use super::light_sample;
use super::shadow::{Occlusion, ShadowSink};
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::SampleStream;
use glam::Vec3;

/// Queues the N light samples' occlusion tests in `vis`; adds nothing without a ray.
pub fn estimate<S: ShadowSink>(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    stream: &mut SampleStream,
    stats: &mut Stats,
    vis: &mut Occlusion<'_, S>,
) -> Vec3 {
    let batch = stream.batch(vis.n);
    for k in 0..vis.n {
        let Some(ls) = light_sample::sample(ctx, s, stream.batch_2d(batch, k)) else {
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
        vis.test(s, &ls.light, weight, stats);
    }
    Vec3::ZERO
}
