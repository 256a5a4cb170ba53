//! Lecture method 1: the rectangle rule over a (θ, φ) grid of n_θ × n_φ cells,
//! L ≈ Σ_ij L_e f_r cos θ_i sin θ_i Δθ Δφ. Written as Σ f/pdf / N with the spherical-coordinates
//! density pdf(ω) = 1/(π² sin θ), so cells near the pole (small sin θ) weigh little: the cells
//! are not of equal area, which is what motivates the Fibonacci set. Deterministic: its error is
//! a bias (aliasing of the light's outline), not a variance.

use super::directions::{estimate_points, structured_frame};
use crate::accel::{PacketQuery, Width};
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::{grid_dims, sample_spherical_coords, spherical_coords_pdf, theta_phi_grid};
use glam::Vec3;

pub fn estimate<const W: usize>(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    n: u32,
    stats: &mut Stats,
) -> Vec3
where
    Width<W>: PacketQuery<W>,
{
    let (nt, np) = grid_dims(n);
    let warp = |u| {
        let w = sample_spherical_coords(u);
        (w, spherical_coords_pdf(w))
    };
    estimate_points::<W>(
        ctx,
        s,
        bsdf,
        structured_frame(ctx.settings.onb, s.ns),
        theta_phi_grid(nt, np),
        warp,
        stats,
    )
}
