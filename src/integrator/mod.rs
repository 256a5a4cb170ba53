//! Integrators: the lecture's direct-light estimators and, on top of them, the path tracer with
//! next-event estimation, as one path loop over lanes ([`fused`]). The estimators see the scene
//! only through [`Context`]: the loaded [`Scene`](crate::scene::Scene), a
//! [`Tracer`](crate::accel::Tracer) (Embree or a pure-Rust BVH) and the light sampler; they never
//! know which backend traces.

#![forbid(unsafe_code)]

mod bsdf;
mod context;
pub mod direct;
pub mod fused;
mod light_sampler;
mod method;
mod stats;
pub mod surface;

pub use bsdf::{Bsdf, BsdfSample};
pub use context::{Context, Settings};
pub use light_sampler::{LightRef, LightSampler};
pub use method::{DirectMethod, ParseMethodError, ALL_METHODS};
pub use stats::Stats;
pub use surface::Surface;

use crate::accel::RayLanes;
use crate::geometry::Ray;
use crate::sampling::SampleStream;
use glam::Vec3;

/// Radiance arriving along a camera ray: L_e of what it hits plus the reflected light, direct
/// (the chosen estimator) and, for `max_depth` > 1, indirect (path tracing with next-event
/// estimation). The render's path loop at W = 1 ([`fused::vertex::paths`]), for tests and
/// one-off queries.
pub fn li(ctx: &Context, ray: &Ray, stream: &mut SampleStream, stats: &mut Stats) -> Vec3 {
    let mut rays = RayLanes::<1>::default();
    rays.set(0, ray);
    let streams = std::array::from_mut(stream);
    fused::vertex::paths(ctx, rays, streams, 1, (stats, None))[0]
}
