//! Cosine-weighted hemisphere directions (Malley's method: uniform points on the concentric disk
//! of Shirley & Chiu 1997, lifted to the hemisphere), pdf = cos θ/π, so for a diffuse surface
//! L ≈ (π/N) Σ L_e f_r: the cosine factor of the integrand is sampled exactly.

use super::directions::sample_direction;
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere, Frame, Rng};
use glam::Vec3;

pub fn estimate(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    n: u32,
    rng: &mut Rng,
    stats: &mut Stats,
) -> Vec3 {
    if n == 0 {
        return Vec3::ZERO;
    }
    let frame = Frame::new(ctx.settings.onb, s.ns);
    let mut sum = Vec3::ZERO;
    for _ in 0..n {
        let local = sample_cosine_hemisphere(rng.next_2d());
        let pdf = cosine_hemisphere_pdf(local.z);
        sum += sample_direction(ctx, s, bsdf, frame.to_world(local), pdf, stats);
    }
    sum / n as f32
}
