//! Multiple importance sampling (Veach 1997, ch. 9): N light samples (solid angle, area
//! fallback) and N BSDF samples, each weighted by the power heuristic (β = 2, eq 9.13)
//! w_i = (n_i p_i)² / Σ_j (n_j p_j)², so each strategy covers where the other is poor (small
//! bright lights for the light samples, glossy lobes for the BSDF samples) without double
//! counting. Point lights can only be reached by light samples: their weight is 1.

use super::area_lanes::Queued;
use super::mean_radiance;
use super::mis_lanes::{self, MisDeferred};
use super::mis_terms::{bsdf_ray, bsdf_value};
use super::shadow::{Occlusion, ShadowSink};
use crate::integrator::bounce::Bounce;
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::{Batch, SampleStream};
use glam::{DVec3, Vec3};

/// The light strategy's occlusion tests go to `vis`. The BSDF strategy's samples wait in the
/// sink where it keeps them (their radiance is added at its flush), else their rays are traced
/// here and their mean is returned. With `shared`, a path tracer continues the path with a BSDF
/// sample of its own and weighs the emitter that sample hits by
/// [`super::mis_terms::bsdf_weight`] (pbrt-v4's
/// path integrator does the same): the first BSDF sample is then left to it, which saves a
/// closest-hit ray per path vertex.
pub fn estimate<S: ShadowSink>(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    stream: &mut SampleStream,
    stats: &mut Stats,
    vis: &mut Occlusion<'_, S>,
    shared: bool,
) -> Vec3 {
    let n = vis.n;
    let mut sum = DVec3::ZERO;
    // The BSDF strategy's first sample is the path's continuation when shared: the batch then
    // holds its other n − 1 points (none for n = 1, so it reserves no dimensions).
    let light_batch = stream.batch(n);
    let bsdf_batch = (!shared || n > 1).then(|| stream.batch(n));
    // Light strategy, in lanes (see `mis_lanes`).
    light_strategy(ctx, s, bsdf, stream, light_batch, stats, vis);
    // BSDF strategy: its samples wait for the sink's flush where it keeps them.
    let Some(bsdf_batch) = bsdf_batch else {
        return Vec3::ZERO;
    };
    let first = u32::from(shared);
    if let Some((deferred, slot)) = vis.sink.deferred_bsdf() {
        for k in first..n {
            let u = stream.batch_2d(bsdf_batch, k);
            deferred.push(Bounce::sample_only(*s, *bsdf, u), (vis.beta, n, slot));
        }
        return Vec3::ZERO;
    }
    for k in first..n {
        let u = stream.batch_2d(bsdf_batch, k);
        let bs = bsdf.sample(s.wo, u, ctx.settings.onb);
        let Some(ray) = bsdf_ray(s, bs, stats) else {
            continue;
        };
        let hit = ctx.tracer.intersect(&ray);
        if let Some(v) = bsdf_value(ctx, s, bs, n, &ray, hit) {
            sum += v;
        }
    }
    mean_radiance(sum, n)
}

/// The light strategy's `n` samples of the shading point `s` (numbers from `batch`), in lanes
/// ([`mis_lanes`]), with the occlusion tests sent to `vis`: queued in the sink where it keeps
/// them, else resolved now.
fn light_strategy<S: ShadowSink>(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    stream: &mut SampleStream,
    batch: Batch,
    stats: &mut Stats,
    vis: &mut Occlusion<'_, S>,
) {
    let (beta, n) = (vis.beta, vis.n);
    if let Some((deferred, slot)) = vis.sink.deferred_mis() {
        deferred.push(s, bsdf, stream, batch, (beta, n, slot));
        return;
    }
    let mut deferred = MisDeferred::default();
    deferred.push(s, bsdf, stream, batch, (beta, n, 0));
    let mut out = Queued::default();
    mis_lanes::resolve(vis.sink.isa(), ctx, &mut deferred, stats, &mut out);
    for (ray, value) in out.rays.into_iter().zip(out.values) {
        vis.sink.push(ray, value);
    }
}
