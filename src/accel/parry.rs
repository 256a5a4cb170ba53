//! `--accel parry` and `--accel parry-ploc`: the [`Bvh`] of [`parry3d`] (0.31), the BVH of the
//! Rapier physics engine, built either by binned SAH (Wald 2007; parry's default) or by
//! locally-ordered clustering (PLOC, Meister and Bittner 2018; sequential in parry), one
//! triangle per leaf. Traversal is parry's own closest-hit query ([`Bvh::cast_ray`]: best-first
//! over node pairs, its 4-wide SIMD box test, pruned by the closest `t` so far), for occlusion
//! too (a blocker ends the search: see [`ParryTracer::occluded`]; parry's depth-first
//! `Bvh::traverse` with an early exit was 1.8–2.2× slower on shadow and AO rays at 10^4
//! triangles, its node test being the scalar
//! one). The primitive test is ours ([`super::leaves`]), as for every pure-Rust backend, so the
//! leaf closures return our watertight `t`.

#![forbid(unsafe_code)]

use super::leaves::{check_size, finite_triangles, prepare, BvhError, LeafTri};
use super::Tracer;
use crate::geometry::{Hit, Ray, TriangleMesh};
use glam::Vec3;
use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use std::sync::Arc;

/// Which of parry's builders.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ParryBuild {
    /// Binned SAH (`BvhBuildStrategy::Binned`, parry's default).
    #[default]
    Binned,
    /// Locally-ordered clustering (`BvhBuildStrategy::Ploc`).
    Ploc,
}

impl ParryBuild {
    /// The name used in logs and reports.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Binned => "binned",
            Self::Ploc => "ploc",
        }
    }
}

fn vector(v: Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// parry's BVH over one triangle mesh, behind the [`Tracer`] interface.
pub struct ParryTracer {
    bvh: Bvh,
    /// The leaf triangles; a leaf's data is its index here.
    leaves: Vec<LeafTri>,
    _mesh: Arc<TriangleMesh>,
    build: ParryBuild,
}

impl ParryTracer {
    /// Builds the BVH with the given builder.
    pub fn build(mesh: Arc<TriangleMesh>, build: ParryBuild) -> Result<Self, BvhError> {
        check_size(&mesh)?;
        let leaves = finite_triangles(&mesh);
        let boxes: Vec<Aabb> = leaves
            .iter()
            .map(|t| {
                let (lo, hi) = t.bounds();
                Aabb::new(vector(lo), vector(hi))
            })
            .collect();
        let strategy = match build {
            ParryBuild::Binned => BvhBuildStrategy::Binned,
            ParryBuild::Ploc => BvhBuildStrategy::Ploc,
        };
        let bvh = Bvh::from_leaves(strategy, &boxes);
        Ok(Self {
            bvh,
            leaves,
            _mesh: mesh,
            build,
        })
    }

    /// Bytes held by the tree and the leaf triangles (not the mesh).
    pub fn memory_bytes(&self) -> usize {
        self.bvh.total_memory_size() + self.leaves.capacity() * std::mem::size_of::<LeafTri>()
    }

    fn parry_ray(ray: &Ray) -> parry3d::query::Ray {
        parry3d::query::Ray::new(vector(ray.o), vector(ray.d))
    }
}

impl Tracer for ParryTracer {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let sheared = prepare(ray)?;
        if self.leaves.is_empty() {
            return None;
        }
        let (leaf, _) = self
            .bvh
            .cast_ray(&Self::parry_ray(ray), ray.tfar, |leaf, best| {
                self.leaves[leaf as usize]
                    .intersect(&sheared, best)
                    .map(|h| h.t)
            })?;
        // The leaf closure cannot keep the barycentrics: test the winner once more (over the
        // ray's whole range: the test's `t <= tfar` is decided on scaled values, so its own `t`
        // as `tfar` could round to a miss).
        let tri = &self.leaves[leaf as usize];
        tri.intersect(&sheared, ray.tfar).map(|h| tri.hit(h))
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let Some(sheared) = prepare(ray) else {
            return false;
        };
        if self.leaves.is_empty() {
            return false;
        }
        // parry has no any-hit query: its closest-hit search with a blocker's cost set to -inf,
        // below every box's entry distance, so the search prunes everything left and ends.
        self.bvh
            .cast_ray(&Self::parry_ray(ray), ray.tfar, |leaf, _| {
                self.leaves[leaf as usize]
                    .intersect(&sheared, ray.tfar)
                    .map(|_| f32::NEG_INFINITY)
            })
            .is_some()
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(ParryTracer::memory_bytes(self))
    }

    fn name(&self) -> String {
        format!("parry3d 0.31 bvh ({})", self.build.name())
    }
}
