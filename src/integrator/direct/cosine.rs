//! Cosine-weighted hemisphere directions (Malley's method: uniform points on the concentric disk
//! of Shirley & Chiu 1997, lifted to the hemisphere), pdf = cos θ/π, so for a diffuse surface
//! L ≈ (π/N) Σ L_e f_r: the cosine factor of the integrand is sampled exactly.

use super::directions::estimate_points;
use crate::accel::{PacketQuery, Width};
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere, Frame, SampleStream};
use glam::Vec3;

pub fn estimate<const W: usize>(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    n: u32,
    stream: &mut SampleStream,
    stats: &mut Stats,
) -> Vec3
where
    Width<W>: PacketQuery<W>,
{
    let batch = stream.batch(n);
    let points = (0..n).map(|k| stream.batch_2d(batch, k));
    let warp = |u| {
        let w = sample_cosine_hemisphere(u);
        (w, cosine_hemisphere_pdf(w.z))
    };
    estimate_points::<W>(
        ctx,
        s,
        bsdf,
        Frame::new(ctx.settings.onb, s.ns),
        points,
        warp,
        stats,
    )
}
