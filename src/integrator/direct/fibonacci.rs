//! Lecture methods 2 and 3: a spherical Fibonacci set of N hemisphere directions
//! (Marques et al. 2013, Keinert et al. 2015): cos θ_i = 1 − (2i+1)/2N, φ_i = 2π frac((i+u)/Φ),
//! Φ = (1+√5)/2, each of solid angle 2π/N, so L ≈ (2π/N) Σ L_e f_r cos θ_i. With u = 0 the set is
//! fixed (structured aliasing on small lights); a random u per camera sample ("rotated", the
//! lecture's formula) turns that aliasing into noise. Strictly it is not unbiased: the shift
//! u/Φ covers 0.618 of a turn, not a whole one, and cos θ stays on fixed midpoints; the residual
//! bias is below the resolution of our accuracy tests (tests/direct_accuracy.rs).

use super::directions::{estimate_points, structured_frame};
use crate::accel::{PacketQuery, Width};
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::{fibonacci_points, sample_uniform_hemisphere, uniform_hemisphere_pdf};
use glam::Vec3;

pub fn estimate<const W: usize>(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    n: u32,
    rotation: f64,
    stats: &mut Stats,
) -> Vec3
where
    Width<W>: PacketQuery<W>,
{
    let warp = |u| (sample_uniform_hemisphere(u), uniform_hemisphere_pdf());
    estimate_points::<W>(
        ctx,
        s,
        bsdf,
        structured_frame(ctx.settings.onb, s.ns),
        fibonacci_points(n, rotation),
        warp,
        stats,
    )
}
