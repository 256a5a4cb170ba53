//! Lecture method 4: N uniform random hemisphere directions, cos θ = u1, φ = 2π u2
//! (GI Compendium eqs 34–35), pdf = 1/2π: L ≈ (2π/N) Σ L_e f_r cos θ. Unbiased; its cost is
//! bounded (N rays, or one path per sample instead of the N^k ray tree), its variance high
//! on small lights.

use super::directions::estimate_points;
use crate::accel::{PacketQuery, Width};
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::{sample_uniform_hemisphere, uniform_hemisphere_pdf, Frame, SampleStream};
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
    let warp = |u| (sample_uniform_hemisphere(u), uniform_hemisphere_pdf());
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
