//! Integrators: the lecture's direct-light estimators (one file each under [`direct`]) and, on
//! top of them, the path tracer. They see the scene only through [`Context`]: the loaded
//! [`Scene`](crate::scene::Scene), a [`Tracer`](crate::accel::Tracer) (Embree or a pure-Rust
//! BVH) and the light sampler; they never know which backend traces.

#![forbid(unsafe_code)]

mod bsdf;
mod context;
pub mod direct;
mod light_sampler;
mod method;
mod stats;
mod surface;

pub use bsdf::Bsdf;
pub use context::{Context, Settings};
pub use light_sampler::{LightRef, LightSampler};
pub use method::{DirectMethod, ParseMethodError};
pub use stats::Stats;
pub use surface::Surface;

use crate::geometry::Ray;
use crate::sampling::Rng;
use glam::Vec3;

/// Radiance arriving along a camera ray: L_e of what it hits plus the reflected light that the
/// chosen estimator computes (direct light at depth 1).
pub fn li(ctx: &Context, ray: &Ray, rng: &mut Rng, stats: &mut Stats) -> Vec3 {
    stats.camera_rays += 1;
    let Some(hit) = ctx.tracer.intersect(ray) else {
        stats.camera_misses += 1;
        return Vec3::ZERO;
    };
    let s = Surface::new(ctx.scene, ray, &hit);
    let mut l = s.le(ctx.scene);
    l += direct::estimate(ctx, &s, rng, stats);
    l
}
