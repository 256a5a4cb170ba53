//! The tracing interface between shading and acceleration structures (pbrt's `Intersect` /
//! `IntersectP`): the integrators see only [`Tracer`], so Embree and a pure-Rust BVH are compared
//! through exactly the same shading code. One file per backend.

pub mod bvh;
mod embree;
pub mod gen;

pub use self::bvh::instanced::InstancedBvhTracer;
pub use self::bvh::{BruteForceTracer, BvhError, BvhQuality, BvhTracer};
pub use self::embree::{auto_build, EmbreeOptions, EmbreeTracer, LARGE_MESH_TRIANGLES};

use crate::geometry::{Hit, Instances, Ray, TriangleMesh};
use std::sync::Arc;

/// Which acceleration structure traces the rays (`--accel embree|bvh`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Backend {
    /// Intel Embree through FFI.
    #[default]
    Embree,
    /// The pure-Rust compressed wide BVH ([`BvhTracer`]).
    Bvh,
}

impl Backend {
    /// Every backend, in the order benchmarks list them.
    pub const ALL: [Backend; 2] = [Backend::Embree, Backend::Bvh];

    /// The name used on the command line and in reports.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Embree => "embree",
            Self::Bvh => "bvh",
        }
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Backend {
    type Err = AccelError;
    fn from_str(s: &str) -> Result<Self, AccelError> {
        Self::ALL
            .into_iter()
            .find(|b| b.name() == s)
            .ok_or_else(|| AccelError::UnknownBackend(s.to_owned()))
    }
}

/// Why an acceleration structure could not be chosen or built.
#[derive(Debug, thiserror::Error)]
pub enum AccelError {
    #[error("unknown acceleration backend {0:?} (valid: embree, bvh)")]
    UnknownBackend(String),
    #[error("Embree: {0}")]
    Embree(#[from] crate::embree::Error),
    #[error("BVH: {0}")]
    Bvh(#[from] BvhError),
}

/// Builds the chosen backend over `mesh`; `embree` options are ignored by the BVH.
pub fn build(
    backend: Backend,
    mesh: Arc<TriangleMesh>,
    embree: &EmbreeOptions,
) -> Result<Box<dyn Tracer>, AccelError> {
    Ok(match backend {
        Backend::Embree => Box::new(EmbreeTracer::build(mesh, embree)?),
        Backend::Bvh => Box::new(BvhTracer::build(mesh)?),
    })
}

/// Builds the chosen backend over a scene of instances: Embree's instances, or the BVH's two
/// levels; one mesh placed once with the identity is built as a plain mesh, as [`build`] does.
pub fn build_instances(
    backend: Backend,
    geometry: &Instances,
    embree: &EmbreeOptions,
) -> Result<Box<dyn Tracer>, AccelError> {
    if let Some(mesh) = geometry.as_single() {
        return build(backend, Arc::clone(mesh), embree);
    }
    Ok(match backend {
        Backend::Embree => Box::new(EmbreeTracer::build_instances(geometry, embree)?),
        Backend::Bvh => Box::new(InstancedBvhTracer::build(geometry, BvhQuality::default())?),
    })
}

/// Closest-hit and occlusion queries over a committed scene, single or batched. Hits name the
/// instance (`inst_id`), the triangle of its mesh (`prim_id`) and carry `geom_id` 0 (see
/// [`Hit`]).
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
