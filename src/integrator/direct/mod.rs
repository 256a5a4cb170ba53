//! Direct light: estimators of L_r = ∫ V L_e f_r |cos θ| dω at a shading point (DESIGN.md §1),
//! one file per method. Direction estimators ([`grid`], [`fibonacci`], [`uniform`], [`cosine`])
//! shoot a ray per direction and count light where it hits an emitter; light estimators
//! ([`area`], [`solid_angle`]) pick points on the emitters and test visibility with an occlusion
//! ray; [`mis`] combines light and BSDF samples.

pub mod area;
pub mod connect;
pub mod cosine;
pub mod directions;
pub mod fibonacci;
pub mod grid;
pub mod light_sample;
pub mod mis;
pub mod solid_angle;
pub mod uniform;

use super::{Bsdf, Context, DirectMethod, Stats, Surface};
use crate::sampling::Rng;
use glam::Vec3;

/// The reflected direct light at `s` towards `s.wo`, by the estimator the settings name.
pub fn estimate(ctx: &Context, s: &Surface, rng: &mut Rng, stats: &mut Stats) -> Vec3 {
    let bsdf = Bsdf::new(ctx.scene.material_of(s.prim), s.ns);
    if bsdf.is_black() || ctx.lights.is_empty() || !ctx.lights.any_above(s.p, s.ng) {
        stats.skipped_shading_points += 1;
        return Vec3::ZERO;
    }
    let n = ctx.settings.samples;
    match ctx.settings.direct {
        DirectMethod::Grid => grid::estimate(ctx, s, &bsdf, n, stats),
        DirectMethod::Fibonacci => fibonacci::estimate(ctx, s, &bsdf, n, 0.0, stats),
        DirectMethod::FibonacciRotated => {
            fibonacci::estimate(ctx, s, &bsdf, n, rng.next_f64(), stats)
        }
        DirectMethod::Uniform => uniform::estimate(ctx, s, &bsdf, n, rng, stats),
        DirectMethod::Cosine => cosine::estimate(ctx, s, &bsdf, n, rng, stats),
        DirectMethod::Area => area::estimate(ctx, s, &bsdf, n, rng, stats),
        DirectMethod::SolidAngle => solid_angle::estimate(ctx, s, &bsdf, n, rng, stats),
        DirectMethod::Mis => mis::estimate(ctx, s, &bsdf, n, rng, stats),
    }
}
