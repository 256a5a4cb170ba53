//! The common step of every direction estimator: trace ω_i from the shading point and, if the
//! ray reaches the front of an emitter, return L_e f_r |cos θ| / pdf(ω_i).

use super::connect::spawn_origin;
use crate::geometry::Ray;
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

/// One sample of the direction estimator: `wi` is a unit world direction drawn with density
/// `pdf` (solid angle). Directions below the horizon or with zero density cost no ray.
#[inline]
pub fn sample_direction(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    wi: Vec3,
    pdf: f32,
    stats: &mut Stats,
) -> Vec3 {
    let cos_theta = wi.dot(s.ns);
    if cos_theta <= 0.0 || wi.dot(s.ng) <= 0.0 || !(pdf > 0.0 && pdf.is_finite()) {
        stats.skipped_receiver_facing_away += 1;
        return Vec3::ZERO;
    }
    stats.direction_rays += 1;
    let ray = Ray::new(spawn_origin(s), wi);
    let Some(hit) = ctx.tracer.intersect(&ray) else {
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
/// own point set and warp.
#[inline]
pub fn estimate_points(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    frame: Frame,
    points: impl Iterator<Item = glam::Vec2>,
    warp: impl Fn(glam::Vec2) -> (Vec3, f32),
    stats: &mut Stats,
) -> Vec3 {
    let mut sum = Vec3::ZERO;
    let mut count = 0u32;
    for u in points {
        let (local, pdf) = warp(u);
        sum += sample_direction(ctx, s, bsdf, frame.to_world(local), pdf, stats);
        count += 1;
    }
    if count == 0 {
        Vec3::ZERO
    } else {
        sum / count as f32
    }
}
