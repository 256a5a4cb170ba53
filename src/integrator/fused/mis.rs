//! MIS's BSDF strategy in lanes (Veach 1997 ch. 9): a direction drawn from the BSDF reaches an
//! emitter at y and adds L_e f_r w_bsdf |cos θ| / p_bsdf, with the power heuristic
//! w_bsdf = (N p_bsdf)² / ((N p_bsdf)² + (N p_light)²) (eq 9.13) against the N light samples that
//! could have drawn y ([`bsdf_weight`]). The strategy's samples of a vertex ([`bsdf_strategy`],
//! one closest-hit packet), and the emitter that the path's own continuation reaches when it
//! doubles as the first of them ([`emitter_reached`], pbrt-v4's path integrator does the same).

#![allow(clippy::needless_range_loop)]

use super::shading::{self, BsdfLanes, SurfaceLanes};
use crate::accel::{HitLanes, PacketQuery, Width};
use crate::integrator::direct::mis_terms::bsdf_weight;
use crate::integrator::direct::{geometry_weight, mean_radiance};
use crate::integrator::{Context, Stats};
use crate::simd::lanes::{F32s, Mask, V3s};

/// The previous vertex of each lane whose continuation is MIS's first BSDF sample there: its
/// position and the sample's density, at the lanes `on`.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct SharedSample<const W: usize> {
    pub on: Mask<W>,
    pub p: V3s<W>,
    pub pdf: F32s<W>,
}

/// β L_e w_bsdf / N at the lanes `live` of `shared` whose ray (direction `d`) reached the front
/// of an emitter at the shading point `s.p`: the continuation's term of MIS's BSDF strategy at
/// the previous vertex, where β already holds f_r |cos θ| / p_bsdf.
#[inline(always)]
pub(super) fn emitter_reached<const W: usize>(
    ctx: &Context,
    s: &SurfaceLanes<W>,
    d: V3s<W>,
    (beta, shared): (V3s<W>, &SharedSample<W>),
    live: Mask<W>,
) -> V3s<W> {
    let mut l_e = V3s::<W>::default();
    let n = ctx.settings.samples;
    for l in 0..W {
        if !(live.get(l) && shared.on.get(l)) {
            continue;
        }
        let Some(index) = ctx.scene.emitter_index_at(s.inst.0[l], s.prim.0[l]) else {
            continue;
        };
        let e = &ctx.scene.emitters[index];
        if e.n.dot(d.lane(l)) < 0.0 {
            let (p, pdf) = (shared.p.lane(l), shared.pdf.0[l]);
            let w = bsdf_weight(ctx, p, pdf, n, index, s.p.lane(l));
            l_e.set_lane(l, beta.lane(l) * e.le * (w / n as f32));
        }
    }
    l_e
}

/// One BSDF-strategy sample of MIS at each lane `on`, from the numbers `u`: its ray from
/// `origin` (those that can carry light, counted as closest-hit rays), traced as one packet, and
/// β (1/N) L_e f_r w_bsdf |cos θ| / p_bsdf where it reaches the front of an emitter.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn bsdf_strategy<const W: usize>(
    ctx: &Context,
    (s, bsdf): (&SurfaceLanes<W>, &BsdfLanes<W>),
    (origin, beta): (V3s<W>, V3s<W>),
    u: (F32s<W>, F32s<W>),
    on: Mask<W>,
    stats: &mut Stats,
) -> V3s<W>
where
    Width<W>: PacketQuery<W>,
{
    let n = ctx.settings.samples;
    let zero = F32s::splat(0.0);
    let bs = bsdf.sample(s.wo, u, ctx.settings.onb, on);
    let dead = bs.valid & (bs.wi.dot(s.ng).le(zero) | bs.f.is_zero());
    stats.skipped_zero_contribution += dead.count();
    let traced = bs.valid & !dead;
    stats.direction_rays += traced.count();
    let mut l_e = V3s::<W>::default();
    if !traced.any() {
        return l_e;
    }
    let rays = shading::rays(origin, bs.wi, f32::INFINITY);
    let mut hits = HitLanes::<W>::default();
    Width::<W>::intersect(ctx.tracer, &rays, &traced.bools(), &mut hits, false);
    for l in 0..W {
        if !(traced.get(l) && hits.hit[l]) {
            continue;
        }
        let Some(index) = ctx.scene.emitter_index_at(hits.inst[l], hits.prim[l]) else {
            continue;
        };
        let e = &ctx.scene.emitters[index];
        let wi = bs.wi.lane(l);
        if e.n.dot(wi) >= 0.0 {
            continue;
        }
        let y = origin.lane(l) + hits.t[l] * wi;
        let pdf = bs.pdf.0[l];
        let w = bsdf_weight(ctx, s.p.lane(l), pdf, n, index, y);
        let cos = wi.dot(s.ns.lane(l)).max(0.0);
        let v = e.le.as_dvec3() * geometry_weight(bs.f.lane(l), w, cos, 1.0, pdf);
        l_e.set_lane(l, beta.lane(l) * mean_radiance(v, n));
    }
    l_e
}
