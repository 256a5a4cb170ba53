//! Light samples in the solid-angle measure, for the estimators that weigh strategies against
//! each other (solid-angle, MIS). A light is chosen by power; on an emitter triangle the
//! direction is drawn uniformly in its spherical triangle (Arvo 1995) where that is accurate,
//! else a point uniformly in its area, converted to solid angle by p_ω = p_A d² / |cos θ_y|.
//!
//! Fallback thresholds: below [`MIN_SPHERICAL_SOLID_ANGLE`] the light subtends well under a
//! degree, d²/|cos θ_y| varies by about a percent across it, so area sampling has essentially the
//! same variance and is cheaper (no trigonometry); above [`MAX_SPHERICAL_SOLID_ANGLE`] the
//! spherical triangle is within 1% of a hemisphere, its edges approach a great circle and the
//! inversion in Arvo's method loses precision, so area sampling is the safer choice.

use crate::integrator::Context;
use crate::sampling::SphericalTriangle;
use crate::scene::Emitter;
use glam::Vec3;

/// Below this solid angle (sr) emitters are sampled by area.
pub const MIN_SPHERICAL_SOLID_ANGLE: f32 = 1e-4;
/// Above this solid angle (sr; 2π − 0.06) emitters are sampled by area.
pub const MAX_SPHERICAL_SOLID_ANGLE: f32 = 2.0 * std::f32::consts::PI - 0.06;

/// Whether spherical sampling applies to a triangle of solid angle `omega` (false for NaN).
#[inline(always)]
fn spherical_applies(omega: f64) -> bool {
    (f64::from(MIN_SPHERICAL_SOLID_ANGLE)..=f64::from(MAX_SPHERICAL_SOLID_ANGLE)).contains(&omega)
}

/// Emitter `e`'s spherical triangle seen from `p`, if spherical sampling applies at its size.
#[inline]
fn spherical_triangle(e: &Emitter, p: Vec3) -> Option<SphericalTriangle> {
    let st = SphericalTriangle::new(e.p[0] - p, e.p[1] - p, e.p[2] - p);
    spherical_applies(st.solid_angle()).then_some(st)
}

/// The spherical-triangle step of a solid-angle light sample for an emitter triangle (`corners`,
/// emitting-side normal `n`) seen from `p`, without a branch so that the light-sample lanes run
/// it per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SphericalPoint {
    /// The solid angle is in the range where spherical sampling applies (else: area sampling).
    pub applies: bool,
    /// The sample exists: a valid direction that meets the emitter's plane ahead of `p`.
    pub valid: bool,
    /// Where the direction meets the emitter's plane.
    pub y: Vec3,
    /// The direction's density 1/Ω (solid angle, selection probability not included).
    pub pdf: f32,
}

#[inline(always)]
pub(crate) fn spherical_point(
    corners: &[Vec3; 3],
    n: Vec3,
    p: Vec3,
    u: glam::Vec2,
) -> SphericalPoint {
    let st = SphericalTriangle::new(corners[0] - p, corners[1] - p, corners[2] - p);
    let omega = st.solid_angle();
    let applies = spherical_applies(omega);
    let wi = st.direction(u);
    let pdf = (1.0 / omega) as f32;
    // The point where the sampled direction meets the emitter's plane.
    let t = (corners[0] - p).dot(n) / wi.dot(n);
    SphericalPoint {
        applies,
        valid: st.valid(wi, pdf) && t > 0.0 && t.is_finite(),
        y: p + t * wi,
        pdf,
    }
}

/// An area density at `y` (unit normal `n`) seen from `p`, in solid angle: p_A d² / |cos θ_y|
/// (0 when the light is seen edge-on).
#[inline(always)]
pub(crate) fn area_to_solid_angle(pdf_area: f32, n: Vec3, p: Vec3, y: Vec3) -> f32 {
    let v = y - p;
    let d2 = v.length_squared();
    let cos_y = (-n.dot(v / d2.sqrt())).abs();
    if cos_y <= 0.0 {
        0.0
    } else {
        pdf_area * d2 / cos_y
    }
}

/// The density with which the solid-angle strategy (spherical triangle, area fallback) would
/// produce the point `y` on emitter `index` from `p` (used to weigh a BSDF-sampled ray that hit
/// that emitter).
pub fn pdf(ctx: &Context, p: Vec3, index: usize, y: Vec3) -> f32 {
    let e = &ctx.scene.emitters[index];
    let pmf = ctx.lights.emitter_pmf(index);
    match spherical_triangle(e, p) {
        Some(st) => pmf / st.solid_angle() as f32,
        None => area_to_solid_angle(pmf / e.area, e.n, p, y),
    }
}
