//! Direct light: estimators of L_r = ∫ V L_e f_r |cos θ| dω at a shading point (DESIGN.md §1).
//! The direction estimators, one file per method ([`grid`], [`fibonacci`], [`uniform`],
//! [`cosine`], over [`directions`]), shoot a ray per direction and count light where it hits an
//! emitter. The light-sample estimators pick points on the emitters and test visibility with an
//! occlusion ray, in lanes inside the path loop's vertex: area sampling (lecture method 5) and
//! solid-angle sampling in [`crate::integrator::fused`]'s `light.rs`, over the spherical-triangle
//! points of [`light_sample`]; MIS, which combines light and BSDF samples, in its `mis.rs`,
//! with [`mis_terms`].

pub mod cosine;
pub mod directions;
pub mod fibonacci;
pub mod grid;
pub mod light_sample;
pub mod mis_terms;
pub mod uniform;

use super::{Bsdf, Context, DirectMethod, Stats, Surface};
use crate::accel::{PacketQuery, Width};
use crate::sampling::SampleStream;
use glam::{DVec3, Vec3};

/// An estimator's mean (1/n) Σ contributions, summed in f64, as f32 radiance: a channel beyond
/// f32's range saturates at `f32::MAX` instead of becoming ∞ (and ∞ · 0 = NaN further on).
///
/// The light estimators divide by d² (area, point lights) and by densities that can be tiny:
/// a receiver touching a light, a sliver emitter, L_e = 1e30. Each such term is evaluated in f64
/// (see [`geometry_weight`]), where it cannot overflow, and only the final mean is rounded.
#[inline(always)]
pub(crate) fn mean_radiance(sum: DVec3, n: u32) -> Vec3 {
    let mean = sum / f64::from(n.max(1));
    mean.min(DVec3::splat(f64::from(f32::MAX))).as_vec3()
}

/// L_e f_r · (a b) / (c d) in f64: one sample's contribution with its geometry terms (a b, e.g.
/// cos θ cos θ_y) and density terms (c d, e.g. d² p_A), whose products can leave f32's range.
#[inline(always)]
pub(crate) fn geometry_weight(le_f: Vec3, a: f32, b: f32, c: f32, d: f32) -> DVec3 {
    le_f.as_dvec3() * (f64::from(a) * f64::from(b) / (f64::from(c) * f64::from(d)))
}

/// The reflected direct light at `s` by the settings' direction estimator (grid, Fibonacci,
/// rotated Fibonacci, uniform, cosine) with N = `n` directions, their rays traced W at a time
/// from the shading point; zero for the light-sample estimators.
#[inline(always)]
pub fn estimate_directions<const W: usize>(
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
    match ctx.settings.direct {
        DirectMethod::Grid => grid::estimate::<W>(ctx, s, bsdf, n, stats),
        DirectMethod::Fibonacci => fibonacci::estimate::<W>(ctx, s, bsdf, n, 0.0, stats),
        DirectMethod::FibonacciRotated => {
            let rotation = f64::from(stream.get_1d());
            fibonacci::estimate::<W>(ctx, s, bsdf, n, rotation, stats)
        }
        DirectMethod::Uniform => uniform::estimate::<W>(ctx, s, bsdf, n, stream, stats),
        DirectMethod::Cosine => cosine::estimate::<W>(ctx, s, bsdf, n, stream, stats),
        _ => Vec3::ZERO,
    }
}
