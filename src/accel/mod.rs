//! The tracing interface between shading and acceleration structures (pbrt's `Intersect` /
//! `IntersectP`): the integrators see only [`Tracer`], so Embree and the pure-Rust BVHs are
//! compared through exactly the same shading code. One file per backend, named after its crate:
//! `embree` (Intel Embree through FFI), [`obvhs`] (its compressed 8-wide BVH), [`obvhs_bvh2`]
//! (its binary BVH), [`bvh`] (the `bvh` crate's SAH BVH) and [`parry`] (parry3d's BVH, binned or
//! PLOC). The pure-Rust ones share the leaf triangles and the watertight test ([`leaves`],
//! [`watertight`]); [`brute`] is the reference for tests. `docs/accel.md` compares them.

pub mod brute;
pub mod bvh;
mod embree;
pub mod gen;
pub mod instanced;
pub mod leaves;
pub mod obvhs;
pub mod obvhs_bvh2;
pub mod packet;
pub mod parry;
pub mod watertight;

pub use self::brute::BruteForceTracer;
pub use self::bvh::BvhCrateTracer;
pub use self::embree::{auto_build, EmbreeOptions, EmbreeTracer, LARGE_MESH_TRIANGLES};
pub use self::instanced::InstancedBvhTracer;
pub use self::leaves::BvhError;
pub use self::obvhs::{BvhQuality, ObvhsTracer};
pub use self::obvhs_bvh2::ObvhsBvh2Tracer;
pub use self::packet::{HitLanes, PacketQuery, RayLanes, Width};
pub use self::parry::{ParryBuild, ParryTracer};

use crate::geometry::{Hit, Instances, Ray, TriangleMesh};
use std::sync::Arc;

/// Which acceleration structure traces the rays (`--accel NAME`, names after the crates).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Backend {
    /// Intel Embree through FFI.
    #[default]
    Embree,
    /// `obvhs`'s compressed wide BVH ([`ObvhsTracer`]).
    Obvhs,
    /// `obvhs`'s binary BVH ([`ObvhsBvh2Tracer`]).
    ObvhsBvh2,
    /// The `bvh` crate's SAH BVH ([`BvhCrateTracer`]).
    Bvh,
    /// parry3d's BVH, binned SAH build ([`ParryTracer`]).
    Parry,
    /// parry3d's BVH, PLOC build.
    ParryPloc,
}

impl Backend {
    /// Every backend, in the order benchmarks list them.
    pub const ALL: [Backend; 6] = [
        Backend::Embree,
        Backend::Obvhs,
        Backend::ObvhsBvh2,
        Backend::Bvh,
        Backend::Parry,
        Backend::ParryPloc,
    ];

    /// The name used on the command line and in reports.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Embree => "embree",
            Self::Obvhs => "obvhs",
            Self::ObvhsBvh2 => "obvhs-bvh2",
            Self::Bvh => "bvh",
            Self::Parry => "parry",
            Self::ParryPloc => "parry-ploc",
        }
    }

    /// The names of [`Backend::ALL`], comma-separated.
    pub fn names() -> String {
        Self::ALL.map(Self::name).join(", ")
    }

    /// Builds this backend's single-mesh tracer, a pure-Rust one (every backend but Embree).
    fn build_pure(self, mesh: Arc<TriangleMesh>) -> Result<Box<dyn Tracer>, BvhError> {
        Ok(match self {
            Self::Embree | Self::Obvhs => Box::new(ObvhsTracer::build(mesh)?),
            Self::ObvhsBvh2 => Box::new(ObvhsBvh2Tracer::build(mesh)?),
            Self::Bvh => Box::new(BvhCrateTracer::build(mesh)?),
            Self::Parry => Box::new(ParryTracer::build(mesh, ParryBuild::Binned)?),
            Self::ParryPloc => Box::new(ParryTracer::build(mesh, ParryBuild::Ploc)?),
        })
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
    #[error("unknown acceleration backend {0:?} (valid: {names})", names = Backend::names())]
    UnknownBackend(String),
    #[error("Embree: {0}")]
    Embree(#[from] crate::embree::Error),
    #[error("BVH: {0}")]
    Bvh(#[from] BvhError),
}

/// Builds the chosen backend over `mesh`; `embree` options are ignored by the others.
pub fn build(
    backend: Backend,
    mesh: Arc<TriangleMesh>,
    embree: &EmbreeOptions,
) -> Result<Box<dyn Tracer>, AccelError> {
    Ok(match backend {
        Backend::Embree => Box::new(EmbreeTracer::build(mesh, embree)?),
        other => other.build_pure(mesh)?,
    })
}

/// Builds the chosen backend over a scene of instances: Embree's instances, or, for a pure-Rust
/// backend, two levels (an `obvhs` BVH over the instances, the backend's own structure per
/// mesh); one mesh placed once with the identity is built as a plain mesh, as [`build`] does.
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
        other => Box::new(InstancedBvhTracer::build_with(
            geometry,
            BvhQuality::default(),
            |mesh| other.build_pure(mesh),
        )?),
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

    /// Closest hits of the active lanes of a packet of 8 rays ([`packet`]); inactive lanes
    /// miss. The default answers lane by lane through [`Tracer::intersect`].
    fn intersect_packet8(
        &self,
        rays: &RayLanes<8>,
        active: &[bool; 8],
        hits: &mut HitLanes<8>,
        coherent: bool,
    ) {
        let _ = coherent;
        packet::intersect_lanes(self, rays, active, hits);
    }

    /// [`Tracer::intersect_packet8`] for 16 rays.
    fn intersect_packet16(
        &self,
        rays: &RayLanes<16>,
        active: &[bool; 16],
        hits: &mut HitLanes<16>,
        coherent: bool,
    ) {
        let _ = coherent;
        packet::intersect_lanes(self, rays, active, hits);
    }

    /// Occlusion of the active lanes of a packet of 8 rays; inactive lanes are not occluded.
    /// The default answers lane by lane through [`Tracer::occluded`].
    fn occluded_packet8(
        &self,
        rays: &RayLanes<8>,
        active: &[bool; 8],
        occluded: &mut [bool; 8],
        coherent: bool,
    ) {
        let _ = coherent;
        packet::occluded_lanes(self, rays, active, occluded);
    }

    /// [`Tracer::occluded_packet8`] for 16 rays.
    fn occluded_packet16(
        &self,
        rays: &RayLanes<16>,
        active: &[bool; 16],
        occluded: &mut [bool; 16],
        coherent: bool,
    ) {
        let _ = coherent;
        packet::occluded_lanes(self, rays, active, occluded);
    }

    /// Bytes of the acceleration structure (without the mesh), where the backend knows them.
    fn memory_bytes(&self) -> Option<usize> {
        None
    }

    /// A short name for logs and stats ("embree 3.13.5", "obvhs (cwbvh, medium)").
    fn name(&self) -> String;

    /// The Embree tracer this is, if it is one: [`PacketQuery`] then fills and reads Embree's
    /// packets in the caller's own code, compiled for the caller's instruction set and inlined
    /// into its lane loop, instead of through a call to [`Tracer::intersect_packet8`] (whose
    /// body is compiled for the baseline instruction set).
    fn as_embree(&self) -> Option<&EmbreeTracer> {
        None
    }
}
