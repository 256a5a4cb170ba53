//! One light sample per lane at W shading points: the light each lane's number chooses (a
//! per-lane load from the alias table and the light's data), its point y and density, the
//! connection checks and the sample's weight, and the occlusion ray of V(p, y), for the area
//! estimator (p_A = P(e)/A_e, GI Compendium eq 18; L_e f_r |cos θ| |cos θ_y| / (d² p_A)) and the
//! solid-angle strategy (Arvo 1995, p_ω = P(e)/Ω_e, area fallback p_A d²/|cos θ_y|;
//! L_e f_r |cos θ| / p_ω), alone or weighed by MIS's power heuristic (Veach 1997 eq 9.13).
//! Point lights: I f_r |cos θ| / (d² P(light)).
//!
//! Every lane runs the same operations in the same order (the checks of [`connect`] and
//! [`count`], [`geometry_weight`] in f64, [`mean_radiance`]), so a lane's bits do not depend on
//! W, and the path loop at W = 1 is the one-sample estimator.

#![allow(clippy::needless_range_loop)]

use super::shading::{self, offset_lanes, BsdfLanes, SurfaceLanes};
use crate::accel::{HitLanes, RayLanes};
use crate::geometry::{Hit, Ray};
use crate::integrator::direct::light_sample::{area_to_solid_angle_lanes, spherical_points};
use crate::integrator::direct::{geometry_weight, mean_radiance};
use crate::integrator::{Context, LightRef, Stats};
use crate::sampling::{power_heuristic, sample_uniform_triangle_lanes, triangle_point_lanes};
use crate::simd::lanes::{F32s, Mask, V3s};
use glam::{Vec2, Vec3};

/// Shadow rays stop this fraction of the distance short of the light point, so that the light's
/// own triangle (or one touching it) never occludes the sample. Relative, hence scale-free.
pub const SHADOW_MARGIN: f32 = 1e-4;

/// The chosen light of each lane: an emitter triangle (corners `a`, `b`, `c`, emitting-side
/// normal `n`) or a point light (at `a`), with its emission, choice probability P and area (1
/// for a point light); `u` is what the choice left of the lane's number, for the point.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct LightLanes<const W: usize> {
    pub emitter: Mask<W>,
    pub on_self: Mask<W>,
    pub a: V3s<W>,
    pub b: V3s<W>,
    pub c: V3s<W>,
    pub n: V3s<W>,
    pub le: V3s<W>,
    pub pmf: F32s<W>,
    pub area: F32s<W>,
    pub scale: F32s<W>,
    pub u: (F32s<W>, F32s<W>),
}

/// The lights the numbers `u` choose at the lanes `on` (light choice by power, the number's
/// first coordinate reused for the point: [`crate::integrator::LightSampler::sample_2d`]).
#[inline(always)]
pub(super) fn choose<const W: usize>(
    ctx: &Context,
    s: &SurfaceLanes<W>,
    on: Mask<W>,
    (ux, uy): (F32s<W>, F32s<W>),
) -> LightLanes<W> {
    let mut c = LightLanes {
        area: F32s::splat(1.0),
        ..LightLanes::default()
    };
    for l in 0..W {
        if !on.get(l) {
            continue;
        }
        let Some((light, pmf, u)) = ctx.lights.sample_2d(Vec2::new(ux.0[l], uy.0[l])) else {
            continue;
        };
        (c.u.0 .0[l], c.u.1 .0[l], c.pmf.0[l]) = (u.x, u.y, pmf);
        match light {
            LightRef::Emitter(i) => {
                let e = &ctx.scene.emitters[i as usize];
                c.emitter.set(l, true);
                c.on_self
                    .set(l, (e.instance, e.prim) == (s.inst.0[l], s.prim.0[l]));
                c.a.set_lane(l, e.p[0]);
                c.b.set_lane(l, e.p[1]);
                c.c.set_lane(l, e.p[2]);
                c.n.set_lane(l, e.n);
                c.le.set_lane(l, e.le);
                (c.area.0[l], c.scale.0[l]) = (e.area, e.scale);
            }
            LightRef::Point(i) => {
                let q = &ctx.scene.point_lights[i as usize];
                c.a.set_lane(l, q.position);
                c.le.set_lane(l, q.intensity);
            }
        }
    }
    c
}

/// The light samples of one vertex's lanes, ready for their occlusion rays: from the shading
/// point's `origin` along `d` to (1 − margin) of it, adding `value` (β (1/N) w) where
/// unoccluded, at the lanes `carries`.
#[derive(Clone, Copy, Debug)]
pub(super) struct ShadowLanes<const W: usize> {
    pub d: V3s<W>,
    pub value: V3s<W>,
    pub carries: Mask<W>,
}

/// The area estimator's light sample from `u` at the shading point of `hit` (the closest hit of
/// `ray`), drawn by the path loop's own code at W = 1: its occlusion ray from the offset origin,
/// when the sample can carry light (the reason counted in `stats` when not). The stability
/// tests check these rays for self-intersection.
pub fn area_shadow_ray(
    ctx: &Context,
    (ray, hit): (&Ray, &Hit),
    u: Vec2,
    stats: &mut Stats,
) -> Option<Ray> {
    let mut rays = RayLanes::<1>::default();
    rays.set(0, ray);
    let mut hits = HitLanes::<1>::default();
    hits.set(0, Some(*hit));
    let on = Mask::splat(true);
    let (s, bsdf) = shading::set_up(ctx.scene, &rays, &hits, on);
    let lights = choose(ctx, &s, on, (F32s([u.x]), F32s([u.y])));
    let origin = shading::spawn_origin(&s);
    let beta = V3s::splat(Vec3::ONE);
    let sample = area(&lights, &s, &bsdf, (origin, beta, 1), on, stats);
    let (o, d) = (origin.lane(0), sample.d.lane(0));
    sample
        .carries
        .get(0)
        .then(|| Ray::segment(o, d, 0.0, 1.0 - SHADOW_MARGIN))
}

/// A light point y seen from the shading points: the checks that need no ray (y on the
/// receiver's own triangle or not at a finite positive distance, the emitter facing away, y
/// below the receiver's horizon), in that order, and the geometry.
#[derive(Clone, Copy, Debug)]
struct Connection<const W: usize> {
    wi: V3s<W>,
    dist2: F32s<W>,
    cos_theta: F32s<W>,
    cos_light: F32s<W>,
    /// y is on the receiver's own triangle, or not at a finite positive distance.
    on_self: Mask<W>,
    /// The emitter faces away from p.
    away: Mask<W>,
    /// y is below the receiver's horizon.
    below: Mask<W>,
}

#[inline(always)]
fn connect<const W: usize>(
    s: &SurfaceLanes<W>,
    y: V3s<W>,
    lights: &LightLanes<W>,
) -> Connection<W> {
    let zero = F32s::splat(0.0);
    let v = y - s.p;
    let dist2 = v.dot(v);
    let wi = v.divided_by(dist2.sqrt());
    let cos_light = F32s::select(lights.emitter, -lights.n.dot(wi), F32s::splat(1.0));
    let cos_theta = wi.dot(s.ns);
    let finite = Mask::from_bools(dist2.0.map(|d| d.is_finite()));
    let on_self = lights.on_self | !(dist2.gt(zero) & finite);
    let away = !on_self & cos_light.le(zero);
    let below = !on_self & !away & (cos_theta.le(zero) | wi.dot(s.ng).le(zero));
    Connection {
        wi,
        dist2,
        cos_theta,
        cos_light,
        on_self,
        away,
        below,
    }
}

/// Counts the lanes `on`'s outcomes (on the receiver, emitter facing away, below the horizon,
/// L_e f_r = 0, each counted once, in that order); the lanes that carry light.
#[inline(always)]
fn count<const W: usize>(
    k: &Connection<W>,
    zero: Mask<W>,
    on: Mask<W>,
    stats: &mut Stats,
) -> Mask<W> {
    stats.skipped_self += (on & k.on_self).count();
    stats.skipped_emitter_facing_away += (on & k.away).count();
    stats.skipped_receiver_facing_away += (on & k.below).count();
    let checked = on & !k.on_self & !k.away & !k.below;
    stats.skipped_zero_contribution += (checked & zero).count();
    checked & !zero
}

/// β (1/N) w of each lane, `w` = L_e f_r · (a b) / (c d) in f64 ([`geometry_weight`],
/// [`mean_radiance`]).
#[inline(always)]
fn value<const W: usize>(
    beta: V3s<W>,
    le_f: V3s<W>,
    (a, b, c, d): (F32s<W>, F32s<W>, F32s<W>, F32s<W>),
    n: u32,
) -> V3s<W> {
    let mut out = V3s::<W>::default();
    for l in 0..W {
        let w = geometry_weight(le_f.lane(l), a.0[l], b.0[l], c.0[l], d.0[l]);
        out.set_lane(l, beta.lane(l) * mean_radiance(w, n));
    }
    out
}

/// The direction of the occlusion ray from `origin` to y, offset off an emitter's surface (the
/// segment's end; the ray stops [`SHADOW_MARGIN`] of it short).
#[inline(always)]
fn towards<const W: usize>(origin: V3s<W>, y: V3s<W>, lights: &LightLanes<W>) -> V3s<W> {
    let off = offset_lanes(y, lights.n, lights.scale);
    V3s::select(lights.emitter, off, y) - origin
}

/// The point of each lane's emitter triangle that its numbers pick, uniform in area
/// (β = (1 − u₂)√u₁, γ = u₂√u₁).
#[inline(always)]
fn area_point<const W: usize>(lights: &LightLanes<W>) -> V3s<W> {
    let corners = [lights.a, lights.b, lights.c];
    triangle_point_lanes(corners, sample_uniform_triangle_lanes(lights.u))
}

/// The area estimator's sample at each lane `on` (the lecture's method 5): y uniform on the
/// triangle ([`area_point`]), or the point light's position.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn area<const W: usize>(
    lights: &LightLanes<W>,
    s: &SurfaceLanes<W>,
    bsdf: &BsdfLanes<W>,
    (origin, beta, n): (V3s<W>, V3s<W>, u32),
    on: Mask<W>,
    stats: &mut Stats,
) -> ShadowLanes<W> {
    let y = V3s::select(lights.emitter, area_point(lights), lights.a);
    let k = connect(s, y, lights);
    let (f, _) = bsdf.f_pdf(s.wo, k.wi, on & !k.on_self & !k.away & !k.below, false);
    let le_f = lights.le * f;
    let carries = count(&k, le_f.is_zero(), on, stats);
    stats.shadow_rays += carries.count();
    // L_e f_r |cos θ| |cos θ_y| / (d² p_A), p_A = P(e)/A_e.
    let pdf = lights.pmf / lights.area;
    let terms = (k.cos_theta, k.cos_light, k.dist2, pdf);
    ShadowLanes {
        d: towards(origin, y, lights),
        value: value(beta, le_f, terms, n),
        carries,
    }
}

/// The solid-angle strategy's sample at each lane `on` ([`crate::integrator::direct::light_sample`]):
/// on an emitter, the direction uniform in its spherical triangle where that applies (else the
/// area point, p_ω = p_A d²/|cos θ_y|); a point light's position with density P. With `mis`,
/// weighed by the power heuristic against the BSDF's density (a point light's weight is 1),
/// MIS's light strategy; else the solid-angle estimator's. Without `spherical`, every emitter's
/// sample is the area point (the light strategy of [`DirectMethod::MisArea`]).
///
/// [`DirectMethod::MisArea`]: crate::integrator::DirectMethod::MisArea
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn solid_angle<const W: usize>(
    lights: &LightLanes<W>,
    s: &SurfaceLanes<W>,
    bsdf: &BsdfLanes<W>,
    (origin, beta, n): (V3s<W>, V3s<W>, u32),
    on: Mask<W>,
    (mis, spherical): (bool, bool),
    stats: &mut Stats,
) -> ShadowLanes<W> {
    let (mut y, mut pdf, mut valid) = (lights.a, lights.pmf, on);
    let em = on & lights.emitter;
    if em.any() {
        let q = area_point(lights);
        let p_area = area_to_solid_angle_lanes(lights.pmf / lights.area, lights.n, s.p, q);
        let area_ok = p_area.is_finite() & p_area.gt(F32s::splat(0.0));
        y = V3s::select(em, q, y);
        pdf = F32s::select(em, p_area, pdf);
        valid = (em & area_ok) | (!em & valid);
        if spherical {
            let corners = [lights.a, lights.b, lights.c];
            let sp = spherical_points(corners, lights.n, s.p, lights.u);
            let sph = em & sp.applies;
            y = V3s::select(sph, sp.y, y);
            pdf = F32s::select(sph, lights.pmf * sp.pdf, pdf);
            valid = (sph & sp.valid) | (!sph & valid);
        }
    }
    let k = connect(s, y, lights);
    let checked = valid & !k.on_self & !k.away & !k.below;
    let (f, p_bsdf) = bsdf.f_pdf(s.wo, k.wi, checked, mis);
    let le_f = lights.le * f;
    let mut carries = count(&k, le_f.is_zero(), valid, stats);
    let one = F32s::splat(1.0);
    let delta = !lights.emitter;
    // A point light: I f_r |cos θ| / (d² P); an emitter: L_e f_r w |cos θ| / p_ω.
    let mut cos_w = k.cos_theta;
    if mis {
        let nf = n as f32;
        let mut w = one;
        for l in 0..W {
            w.0[l] = power_heuristic(nf, pdf.0[l], nf, p_bsdf.0[l]);
        }
        let w = F32s::select(delta, one, w);
        carries = carries & w.gt(F32s::splat(0.0));
        cos_w = F32s::select(delta, k.cos_theta, w * k.cos_theta);
    }
    stats.shadow_rays += carries.count();
    let d2 = F32s::select(delta, k.dist2, one);
    ShadowLanes {
        d: towards(origin, y, lights),
        value: value(beta, le_f, (cos_w, one, d2, pdf), n),
        carries,
    }
}
