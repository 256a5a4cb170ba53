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
use crate::simd::lanes::{F32s, F64s, Mask, V3s};
use glam::Vec3;

/// Below this solid angle (sr) emitters are sampled by area.
pub const MIN_SPHERICAL_SOLID_ANGLE: f32 = 1e-4;
/// Above this solid angle (sr; 2π − 0.06) emitters are sampled by area.
pub const MAX_SPHERICAL_SOLID_ANGLE: f32 = 2.0 * std::f32::consts::PI - 0.06;

/// The lanes where spherical sampling applies to a triangle of solid angle `omega` (not NaN).
#[inline(always)]
fn spherical_applies<const W: usize>(omega: F64s<W>) -> Mask<W> {
    let lo = F64s::splat(f64::from(MIN_SPHERICAL_SOLID_ANGLE));
    let hi = F64s::splat(f64::from(MAX_SPHERICAL_SOLID_ANGLE));
    omega.ge(lo) & omega.le(hi)
}

/// Emitter `e`'s spherical triangle seen from `p`, if spherical sampling applies at its size.
#[inline]
fn spherical_triangle(e: &Emitter, p: Vec3) -> Option<SphericalTriangle<1>> {
    let st = SphericalTriangle::new(e.p[0] - p, e.p[1] - p, e.p[2] - p);
    spherical_applies(F64s([st.solid_angle()]))
        .get(0)
        .then_some(st)
}

/// The spherical-triangle step of a solid-angle light sample, in lanes, for emitter triangles
/// (corners `a`, `b`, `c`, emitting-side normal `n`) seen from `p`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SphericalPoints<const W: usize> {
    /// The solid angle is in the range where spherical sampling applies (else: area sampling).
    pub applies: Mask<W>,
    /// The sample exists: a valid direction that meets the emitter's plane ahead of `p`.
    pub valid: Mask<W>,
    /// Where the direction meets the emitter's plane.
    pub y: V3s<W>,
    /// The direction's density 1/Ω (solid angle, selection probability not included).
    pub pdf: F32s<W>,
}

#[inline(always)]
pub(crate) fn spherical_points<const W: usize>(
    [a, b, c]: [V3s<W>; 3],
    n: V3s<W>,
    p: V3s<W>,
    u: (F32s<W>, F32s<W>),
) -> SphericalPoints<W> {
    let pa = a - p;
    let st = SphericalTriangle::lanes(pa, b - p, c - p);
    let omega = st.solid_angles();
    let wi = st.direction(u);
    let pdf = (F64s::splat(1.0) / omega).to_f32();
    // The point where the sampled direction meets the emitter's plane.
    let t = pa.dot(n) / wi.dot(n);
    SphericalPoints {
        applies: spherical_applies(omega),
        valid: st.valid(wi, pdf) & t.gt(F32s::splat(0.0)) & t.is_finite(),
        y: p + wi.scale(t),
        pdf,
    }
}

/// An area density at `y` (unit normal `n`) seen from `p`, in solid angle: p_A d² / |cos θ_y|
/// (0 when the light is seen edge-on).
#[inline(always)]
fn area_to_solid_angle(pdf_area: f32, n: Vec3, p: Vec3, y: Vec3) -> f32 {
    let one = |v| V3s::<1>::splat(v);
    area_to_solid_angle_lanes(F32s([pdf_area]), one(n), one(p), one(y)).0[0]
}

/// [`area_to_solid_angle`] of each lane.
#[inline(always)]
pub(crate) fn area_to_solid_angle_lanes<const W: usize>(
    pdf_area: F32s<W>,
    n: V3s<W>,
    p: V3s<W>,
    y: V3s<W>,
) -> F32s<W> {
    let v = y - p;
    let d2 = v.dot(v);
    let cos_y = (-n.dot(v.divided_by(d2.sqrt()))).abs();
    let zero = F32s::splat(0.0);
    F32s::select(cos_y.le(zero), zero, pdf_area * d2 / cos_y)
}

/// The density with which the light strategy (spherical triangle with the area fallback, or by
/// area alone for `mis-area`) would produce the point `y` on emitter `index` from
/// `p` (used to weigh a BSDF-sampled ray that hit that emitter).
pub fn pdf(ctx: &Context, p: Vec3, index: usize, y: Vec3) -> f32 {
    let e = &ctx.scene.emitters[index];
    let pmf = ctx.lights.emitter_pmf(index);
    let spherical = ctx.settings.direct.spherical_light_samples();
    match spherical.then(|| spherical_triangle(e, p)).flatten() {
        Some(st) => pmf / st.solid_angle() as f32,
        None => area_to_solid_angle(pmf / e.area, e.n, p, y),
    }
}
