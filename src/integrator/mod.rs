//! Integrators: the lecture's direct-light estimators (one file each under [`direct`]) and, on
//! top of them, the path tracer. They see the scene only through [`Context`]: the loaded
//! [`Scene`](crate::scene::Scene), a [`Tracer`](crate::accel::Tracer) (Embree or a pure-Rust
//! BVH) and the light sampler; they never know which backend traces.

#![forbid(unsafe_code)]

mod bounce;
mod bsdf;
pub mod bsdf_lanes;
mod context;
pub mod direct;
pub mod fused;
mod light_sampler;
mod method;
pub mod path;
mod stats;
pub mod surface;

pub use bounce::Bounce;
pub use bsdf::{Bsdf, BsdfSample};
pub use context::{Context, Settings};
pub use light_sampler::{LightRef, LightSampler};
pub use method::{DirectMethod, ParseMethodError, ALL_METHODS};
pub use stats::Stats;
pub use surface::Surface;

use crate::geometry::Ray;
use crate::sampling::SampleStream;
use glam::Vec3;

/// Radiance arriving along a camera ray: L_e of what it hits plus the reflected light, direct
/// (the chosen estimator) and, for `max_depth` > 1, indirect (path tracing with next-event
/// estimation).
pub fn li(ctx: &Context, ray: &Ray, stream: &mut SampleStream, stats: &mut Stats) -> Vec3 {
    path::li(ctx, ray, stream, stats)
}
