//! The tracing interface between shading and acceleration structures (pbrt's `Intersect` /
//! `IntersectP`): the integrators see only [`Tracer`], so Embree and a pure-Rust BVH are compared
//! through exactly the same shading code. One file per backend.

mod embree;

pub use self::embree::{EmbreeOptions, EmbreeTracer};

use crate::geometry::{Hit, Ray};

/// Closest-hit and occlusion queries over a committed scene, single or batched.
pub trait Tracer: Send + Sync {
    /// The closest hit along `ray` within `[tnear, tfar]`.
    fn intersect(&self, ray: &Ray) -> Option<Hit>;

    /// Whether anything lies along `ray` within `[tnear, tfar]`.
    fn occluded(&self, ray: &Ray) -> bool;

    /// Closest hits for many rays; `coherent` hints that neighbouring rays are similar.
    fn intersect_batch(&self, rays: &[Ray], hits: &mut [Option<Hit>], coherent: bool) {
        let _ = coherent;
        for (r, h) in rays.iter().zip(hits.iter_mut()) {
            *h = self.intersect(r);
        }
    }

    /// Occlusion for many rays.
    fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool], coherent: bool) {
        let _ = coherent;
        for (r, o) in rays.iter().zip(occluded.iter_mut()) {
            *o = self.occluded(r);
        }
    }

    /// A short name for logs and stats ("embree 3.13.5", "bvh").
    fn name(&self) -> String;
}
