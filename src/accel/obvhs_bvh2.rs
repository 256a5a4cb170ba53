//! `--accel obvhs-bvh2`: the binary BVH that `obvhs` builds before it compresses it
//! into the eight-wide CWBVH of [`super::obvhs`]: PLOC (Meister and Bittner 2018, "Parallel
//! Locally-Ordered Clustering for Bounding Volume Hierarchy Construction"), then reinsertion
//! (Meister and Bittner 2017) and leaf collapsing by SAH cost, with the same build presets
//! ([`BvhQuality`]). Traversal is the crate's stack traversal of two children per node, nearer
//! child first; the primitive test is ours ([`super::leaves`]), as for every pure-Rust backend.
//!
//! It saves the compression (the CWBVH build's last step) and traces without the eight-wide
//! node decoding: the harness (`lumiere bench-accel`, `docs/accel.md`) measures what that costs
//! or gains per ray kind.

#![forbid(unsafe_code)]

use super::leaves::{check_size, finite_triangles, prepare, BvhError, LeafTri};
use super::obvhs::{obvhs_ray, obvhs_triangles, occluder_t, BvhQuality, ClosestLeaf};
use super::watertight::ShearedRay;
use super::Tracer;
use crate::geometry::{Hit, Ray, TriangleMesh};
use ::obvhs::bvh2::Bvh2;
use std::sync::Arc;
use std::time::Duration;

/// A binary BVH over one triangle mesh, behind the [`Tracer`] interface.
pub struct ObvhsBvh2Tracer {
    /// `None` when the mesh has no finite triangle (every query misses).
    bvh: Option<Bvh2>,
    /// Triangles in the order the BVH's leaves address them.
    leaves: Vec<LeafTri>,
    _mesh: Arc<TriangleMesh>,
    quality: BvhQuality,
}

impl ObvhsBvh2Tracer {
    /// Builds the BVH with the default preset ([`BvhQuality::Medium`]).
    pub fn build(mesh: Arc<TriangleMesh>) -> Result<Self, BvhError> {
        Self::build_with(mesh, BvhQuality::default())
    }

    /// Builds the BVH with the given preset.
    pub fn build_with(mesh: Arc<TriangleMesh>, quality: BvhQuality) -> Result<Self, BvhError> {
        check_size(&mesh)?;
        let finite = finite_triangles(&mesh);
        let (bvh, leaves) = if finite.is_empty() {
            (None, Vec::new())
        } else {
            let tris = obvhs_triangles(&finite);
            let mut core_time = Duration::ZERO;
            let bvh = ::obvhs::bvh2::builder::build_bvh2_from_tris(
                &tris,
                quality.params(),
                &mut core_time,
            );
            let leaves = bvh
                .primitive_indices
                .iter()
                .map(|&i| finite[i as usize])
                .collect();
            (Some(bvh), leaves)
        };
        Ok(Self {
            bvh,
            leaves,
            _mesh: mesh,
            quality,
        })
    }

    /// Bytes held by the nodes, the index array and the leaf triangles (not the mesh).
    pub fn memory_bytes(&self) -> usize {
        let bvh = self.bvh.as_ref().map_or(0, |b| {
            b.nodes.capacity() * std::mem::size_of::<::obvhs::bvh2::node::Bvh2Node>()
                + b.primitive_indices.capacity() * 4
        });
        bvh + self.leaves.capacity() * std::mem::size_of::<LeafTri>()
    }

    fn prepare(&self, ray: &Ray) -> Option<(&Bvh2, ShearedRay)> {
        Some((self.bvh.as_ref()?, prepare(ray)?))
    }
}

impl Tracer for ObvhsBvh2Tracer {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let (bvh, sheared) = self.prepare(ray)?;
        let mut closest = ClosestLeaf::new(ray.tfar);
        let mut ray_hit = ::obvhs::ray::RayHit::none();
        bvh.ray_traverse(obvhs_ray(ray), &mut ray_hit, |_, leaf| {
            closest.offer(&self.leaves, &sheared, leaf)
        });
        closest.hit(&self.leaves)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let Some((bvh, sheared)) = self.prepare(ray) else {
            return false;
        };
        !bvh.ray_traverse_miss(obvhs_ray(ray), |_, leaf| {
            occluder_t(&self.leaves[leaf], &sheared, ray.tfar)
        })
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(ObvhsBvh2Tracer::memory_bytes(self))
    }

    fn name(&self) -> String {
        format!("obvhs-bvh2 ({})", self.quality.name())
    }
}
