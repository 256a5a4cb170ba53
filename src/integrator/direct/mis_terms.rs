//! The one-sample terms of MIS's two strategies ([`super::mis`]): a light sample's point and
//! weight, a BSDF sample's ray and, where it reaches an emitter, its weight, and the power
//! heuristic between them. The estimator and its lanes ([`super::mis_lanes`]) both use them.

use super::connect::{prepare, spawn_origin, LightPoint};
use super::geometry_weight;
use super::light_sample;
use crate::geometry::{Hit, Ray};
use crate::integrator::{Bsdf, BsdfSample, Context, Stats, Surface};
use crate::sampling::power_heuristic;
use glam::{DVec3, Vec2, Vec3};

/// One sample of the light strategy from `u`, of an estimator of `n` samples: the light point
/// and its weight L_e f_r w |cos θ| / p (f64; a point light's L_e f_r |cos θ| / (d² p), with
/// w = 1), or `None` when it carries no light (the reason counted in `stats` where
/// [`prepare`] finds it). The lanes compute the same for the emitter triangles, and call this
/// for the other samples.
pub(super) fn light_term(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    u: Vec2,
    n: u32,
    stats: &mut Stats,
) -> Option<(LightPoint, DVec3)> {
    let ls = light_sample::sample(ctx, s, u)?;
    let c = prepare(s, bsdf, &ls.light, stats)?;
    // In f64: d² p of a touching point light can be below f32's range.
    let (w, contribution) = if ls.delta {
        let g = geometry_weight(c.le_f, c.cos_theta, 1.0, c.dist2, ls.pdf);
        (1.0, g)
    } else {
        let nf = n as f32;
        let w = power_heuristic(nf, ls.pdf, nf, bsdf.pdf(s.wo, c.wi));
        (
            w,
            geometry_weight(c.le_f, w * c.cos_theta, 1.0, 1.0, ls.pdf),
        )
    };
    (w > 0.0).then_some((ls.light, contribution))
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

/// The power-heuristic weight of a BSDF sample (density `pdf_bsdf`) from `p` that reached the
/// point `y` of emitter `index`, against the N light samples that could have drawn it.
#[inline]
pub fn bsdf_weight(ctx: &Context, p: Vec3, pdf_bsdf: f32, n: u32, index: usize, y: Vec3) -> f32 {
    let nf = n as f32;
    power_heuristic(nf, pdf_bsdf, nf, light_sample::pdf(ctx, p, index, y))
}
