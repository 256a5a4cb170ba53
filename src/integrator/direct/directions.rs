//! The common step of every direction estimator: trace ω_i from the shading point and, if the
//! ray reaches the front of an emitter, return L_e f_r |cos θ| / pdf(ω_i).

use crate::accel::{HitLanes, PacketQuery, RayLanes, Width};
use crate::geometry::Hit;
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::{Frame, OnbKind};
use glam::Vec3;

/// The local frame of the structured estimators (grid, Fibonacci) at shading normal `n`: the
/// settings' frame built from `n` with its signed zeros made +0. Duff's frame turns by 180° about
/// n where n.z changes sign (for n off the ±y axis), and the triangles of one axis-aligned face
/// can carry n.z = +0 on one and −0 on the other (cross products of exact coordinates do; in the
/// Cornell box two block tops do, though about ±y Duff's t and b happen not to depend on the
/// sign): a fixed point set would then be rotated half a turn between the two halves of an
/// x-facing face and alias differently on each, a diagonal seam. With +0 everywhere the seam
/// stays on curved surfaces, where n.z really changes sign (docs/stability.md).
#[inline]
pub fn structured_frame(kind: OnbKind, n: Vec3) -> Frame {
    // x + 0 is +0 for x = ±0 and x otherwise (IEEE 754 round to nearest).
    Frame::new(kind, n + Vec3::ZERO)
}

/// cos θ of the direction `wi` (density `pdf`) if it can carry light to `s`: above both its
/// horizons, with a positive finite density. Directions that cannot cost no ray.
#[inline(always)]
fn can_carry(s: &Surface, wi: Vec3, pdf: f32) -> Option<f32> {
    let cos_theta = wi.dot(s.ns);
    let below = cos_theta <= 0.0 || wi.dot(s.ng) <= 0.0;
    (!below && pdf > 0.0 && pdf.is_finite()).then_some(cos_theta)
}

/// What the ray along `wi` (density `pdf`, cos θ = `cos_theta`) that hit `hit` adds:
/// L_e f_r |cos θ| / pdf(ω_i) if it reached the front of an emitter, else nothing.
#[inline(always)]
fn contribution(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    wi: Vec3,
    (pdf, cos_theta): (f32, f32),
    hit: Option<Hit>,
) -> Vec3 {
    let Some(hit) = hit else {
        return Vec3::ZERO;
    };
    let Some(e) = ctx.scene.emitter_at(hit.inst_id, hit.prim_id) else {
        return Vec3::ZERO;
    };
    // One-sided emitters: the ray must arrive on the side the emitter's normal points to.
    if e.n.dot(wi) >= 0.0 {
        return Vec3::ZERO;
    }
    e.le * bsdf.f(s.wo, wi) * (cos_theta / pdf)
}

/// The direction estimator over a point set: each point u ∈ [0,1)² is warped to a local
/// direction with its density, turned into world space by `frame` (around the shading normal)
/// and traced; the mean over the points is returned. Every direction method is this loop with its
/// own point set and warp. The rays that can carry light are traced W at a time, one closest-hit
/// packet from the shading point; contributions are summed in the points' order.
#[inline]
pub fn estimate_points<const W: usize>(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    frame: Frame,
    points: impl Iterator<Item = glam::Vec2>,
    warp: impl Fn(glam::Vec2) -> (Vec3, f32),
    stats: &mut Stats,
) -> Vec3
where
    Width<W>: PacketQuery<W>,
{
    let origin = s.spawn_origin();
    let mut sum = Vec3::ZERO;
    let mut count = 0u32;
    let mut rays = RayLanes::<W>::default();
    for (k, o) in origin.to_array().into_iter().enumerate() {
        rays.o[k] = [o; W];
    }
    rays.tfar = [f32::INFINITY; W];
    // (pdf, cos θ) of each lane's ray.
    let mut terms = [(0.0f32, 0.0f32); W];
    let mut pending = 0;
    let trace = |rays: &RayLanes<W>, terms: &[(f32, f32); W], len: usize, sum: &mut Vec3| {
        let mut active = [false; W];
        active[..len].fill(true);
        let mut hits = HitLanes::<W>::default();
        Width::<W>::intersect(ctx.tracer, rays, &active, &mut hits, false);
        for (l, &term) in terms[..len].iter().enumerate() {
            let wi = Vec3::new(rays.d[0][l], rays.d[1][l], rays.d[2][l]);
            *sum += contribution(ctx, s, bsdf, wi, term, hits.get(l));
        }
    };
    for u in points {
        let (local, pdf) = warp(u);
        let wi = frame.to_world(local);
        count += 1;
        let Some(cos_theta) = can_carry(s, wi, pdf) else {
            stats.skipped_receiver_facing_away += 1;
            continue;
        };
        stats.direction_rays += 1;
        for (k, c) in wi.to_array().into_iter().enumerate() {
            rays.d[k][pending] = c;
        }
        terms[pending] = (pdf, cos_theta);
        pending += 1;
        if pending == W {
            trace(&rays, &terms, pending, &mut sum);
            pending = 0;
        }
    }
    if pending > 0 {
        trace(&rays, &terms, pending, &mut sum);
    }
    if count == 0 {
        Vec3::ZERO
    } else {
        sum / count as f32
    }
}
