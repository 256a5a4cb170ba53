//! Multiple importance sampling (Veach 1997, ch. 9): N light samples (solid angle, area
//! fallback) and N BSDF samples, each weighted by the power heuristic (β = 2, eq 9.13)
//! w_i = (n_i p_i)² / Σ_j (n_j p_j)², so each strategy covers where the other is poor (small
//! bright lights for the light samples, glossy lobes for the BSDF samples) without double
//! counting. Point lights can only be reached by light samples: their weight is 1.

use super::connect::{prepare, spawn_origin};
use super::light_sample;
use super::mis_lanes;
use super::shadow::{Occlusion, ShadowSink};
use super::{geometry_weight, mean_radiance};
use crate::geometry::{Hit, Ray};
use crate::integrator::path::Bounce;
use crate::integrator::{Bsdf, BsdfSample, Context, Stats, Surface};
use crate::sampling::{power_heuristic, SampleStream};
use glam::{DVec3, Vec2, Vec3};

/// The light strategy's occlusion tests go to `vis`. The BSDF strategy's samples wait in the
/// sink where it keeps them (their radiance is added at its flush), else their rays are traced
/// here and their mean is returned. With `shared`, a path tracer continues the path with a BSDF
/// sample of its own and weighs the emitter that sample hits by [`bsdf_weight`] (pbrt-v4's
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
    mis_lanes::estimate(ctx, s, bsdf, stream, light_batch, stats, vis);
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

/// The ray of a BSDF-strategy sample `bs` from `s`, if the sample can carry light (else counted).
#[inline(always)]
pub(super) fn bsdf_ray(s: &Surface, bs: Option<BsdfSample>, stats: &mut Stats) -> Option<Ray> {
    let bs = bs?;
    if bs.wi.dot(s.ng) <= 0.0 || bs.f == Vec3::ZERO {
        stats.skipped_zero_contribution += 1;
        return None;
    }
    stats.direction_rays += 1;
    Some(Ray::new(spawn_origin(s), bs.wi))
}

/// A BSDF-strategy sample's term L_e f_r w |cos θ| / p (before the mean over N), where its ray
/// `ray` has the closest hit `hit` on the front of an emitter; `None` where it has no light.
#[inline(always)]
pub(super) fn bsdf_value(
    ctx: &Context,
    s: &Surface,
    bs: Option<BsdfSample>,
    n: u32,
    ray: &Ray,
    hit: Option<Hit>,
) -> Option<DVec3> {
    let (bs, hit) = (bs?, hit?);
    let index = ctx.scene.emitter_index_at(hit.inst_id, hit.prim_id)?;
    let e = &ctx.scene.emitters[index];
    if e.n.dot(bs.wi) >= 0.0 {
        return None;
    }
    let y = ray.at(hit.t);
    let w = bsdf_weight(ctx, s.p, bs.pdf, n, index, y);
    let cos = bs.wi.dot(s.ns).max(0.0);
    Some(e.le.as_dvec3() * geometry_weight(bs.f, w, cos, 1.0, bs.pdf))
}

/// One sample of the light strategy from `u`: its occlusion test, weighed by the power heuristic
/// against the BSDF strategy, goes to `vis`. The lanes ([`super::mis_lanes`]) compute the same
/// for emitter triangles that spherical sampling covers, and call this for the other samples.
pub(super) fn light_strategy<S: ShadowSink>(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    u: Vec2,
    stats: &mut Stats,
    vis: &mut Occlusion<'_, S>,
) {
    let Some(ls) = light_sample::sample(ctx, s, u) else {
        return;
    };
    let Some(c) = prepare(s, bsdf, &ls.light, stats) else {
        return;
    };
    // In f64: d² p of a touching point light can be below f32's range.
    let (w, contribution) = if ls.delta {
        let g = geometry_weight(c.le_f, c.cos_theta, 1.0, c.dist2, ls.pdf);
        (1.0, g)
    } else {
        let nf = vis.n as f32;
        let w = power_heuristic(nf, ls.pdf, nf, bsdf.pdf(s.wo, c.wi));
        (
            w,
            geometry_weight(c.le_f, w * c.cos_theta, 1.0, 1.0, ls.pdf),
        )
    };
    if w > 0.0 {
        vis.test(s, &ls.light, contribution, stats);
    }
}

/// The power-heuristic weight of a BSDF sample (density `pdf_bsdf`) from `p` that reached the
/// point `y` of emitter `index`, against the N light samples that could have drawn it.
#[inline]
pub fn bsdf_weight(ctx: &Context, p: Vec3, pdf_bsdf: f32, n: u32, index: usize, y: Vec3) -> f32 {
    let nf = n as f32;
    power_heuristic(nf, pdf_bsdf, nf, light_sample::pdf(ctx, p, index, y))
}
