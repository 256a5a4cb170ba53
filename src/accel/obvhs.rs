//! `--accel obvhs`: an eight-wide compressed BVH (Ylitie, Karras and Laine 2017, "Efficient
//! Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs") built and traversed by the
//! `obvhs` crate, with our own watertight triangle test ([`super::watertight`], Woop
//! et al. 2013) through [`super::leaves`], so the answers match Embree's. Scenes of instances go
//! through [`super::instanced::InstancedBvhTracer`], a top-level BVH over per-mesh tracers.
//!
//! # Why `obvhs` was the first pure-Rust backend
//! Both candidates build here (`obvhs` 0.4.0, `bvh` 0.13.0). Measured on this machine (2 shared
//! cores, release build, a displaced lat-long sphere, 2·10^5 incoherent closest-hit rays from
//! inside its bounds, one thread timed by its CPU time, the same Möller–Trumbore test for both;
//! a scratch program outside the repository, both crates with their parallel builders):
//!
//! | crate | 10^5 tris: build s / Mrays/s | 10^6 tris: build s / Mrays/s |
//! |---|--:|--:|
//! | `obvhs` 0.4 CWBVH (PLOC, `medium_build`) | 0.21 / 0.73 | 1.88 / 0.50 |
//! | `bvh` 0.13 (binary SAH, `traverse_iterator`) | 0.12 / 0.34 | 0.63 / 0.20 |
//!
//! Both found the same hits. `obvhs` traces 2.1–2.5× faster; `bvh` builds 1.7–3× faster, but
//! traversal dominates a render (a 10^6-triangle build costs as much as ~10^6 rays).
//! `obvhs` also traverses front to back with early exit (the `bvh` crate hands back every shape
//! whose box the ray crosses, in no distance order), takes the primitive test as a closure (so
//! the intersection code stays ours), is dual MIT/Apache-2.0, and is actively maintained (it
//! backs the `tray_racing` benchmark). Its `unsafe` (SIMD node tests) lives in the crate; this
//! file forbids `unsafe`.
//!
//! # Notes
//! - Triangles with a non-finite vertex are left out of the BVH (Embree ignores them too);
//!   zero-area triangles stay in and are never hit (the determinant is zero).
//! - The node test culls boxes that end before `f32::EPSILON` along the ray (an `obvhs`
//!   choice); `tnear` and `tfar` are applied exactly by the triangle test.
//! - The batched queries loop over single rays: `obvhs` has no packet traversal.

#![forbid(unsafe_code)]

use super::leaves::{check_size, finite_triangles, prepare, BvhError, LeafTri};
use super::watertight::{ShearedRay, TriHit};
use super::Tracer;
use crate::geometry::{Hit, Ray, TriangleMesh};
use ::obvhs::cwbvh::CwBvh;
use ::obvhs::BvhBuildParams;
use glam::Vec3A;
use std::sync::Arc;
use std::time::Duration;

/// Which `obvhs` build preset to use (its `BvhBuildParams` presets).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BvhQuality {
    /// `fast_build`: PLOC with a short search radius, little reinsertion.
    Fast,
    /// `medium_build`: about Embree's build time, better traversal (the default).
    #[default]
    Medium,
    /// `slow_build`: spatial pre-splits of large triangles, wider search, more reinsertion.
    Slow,
}

impl BvhQuality {
    pub(crate) const fn params(self) -> BvhBuildParams {
        match self {
            Self::Fast => BvhBuildParams::fast_build(),
            Self::Medium => BvhBuildParams::medium_build(),
            Self::Slow => BvhBuildParams::slow_build(),
        }
    }

    /// The name used in logs, CSV and `FromStr`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Fast => "fast",
            Self::Medium => "medium",
            Self::Slow => "slow",
        }
    }
}

impl std::str::FromStr for BvhQuality {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fast" => Ok(Self::Fast),
            "medium" => Ok(Self::Medium),
            "slow" => Ok(Self::Slow),
            _ => Err(format!(
                "unknown BVH quality {s:?} (expected fast, medium or slow)"
            )),
        }
    }
}

/// Boxes for the `obvhs` builders: one per leaf triangle.
pub(crate) fn obvhs_triangles(leaves: &[LeafTri]) -> Vec<::obvhs::triangle::Triangle> {
    leaves
        .iter()
        .map(|t| ::obvhs::triangle::Triangle {
            v0: t.p[0].into(),
            v1: t.p[1].into(),
            v2: t.p[2].into(),
        })
        .collect()
}

/// The `obvhs` ray of `ray` (the node test clamps `tnear` at 0).
#[inline]
pub(crate) fn obvhs_ray(ray: &Ray) -> ::obvhs::ray::Ray {
    ::obvhs::ray::Ray::new(
        Vec3A::from(ray.o),
        Vec3A::from(ray.d),
        ray.tnear.max(0.0),
        ray.tfar,
    )
}

/// A compressed wide BVH over one triangle mesh, behind the [`Tracer`] interface.
pub struct ObvhsTracer {
    /// `None` when the mesh has no finite triangle (every query misses).
    bvh: Option<CwBvh>,
    /// Triangles in the order the BVH's leaves address them.
    leaves: Vec<LeafTri>,
    /// Kept so the tracer, like Embree's, owns the mesh it answers for.
    _mesh: Arc<TriangleMesh>,
    quality: BvhQuality,
}

impl ObvhsTracer {
    /// Builds the BVH with the default preset ([`BvhQuality::Medium`]).
    pub fn build(mesh: Arc<TriangleMesh>) -> Result<Self, BvhError> {
        Self::build_with(mesh, BvhQuality::default())
    }

    /// Builds the BVH with the given preset.
    pub fn build_with(mesh: Arc<TriangleMesh>, quality: BvhQuality) -> Result<Self, BvhError> {
        check_size(&mesh)?;
        let finite = finite_triangles(&mesh);
        if finite.is_empty() {
            return Ok(Self {
                bvh: None,
                leaves: Vec::new(),
                _mesh: mesh,
                quality,
            });
        }
        let tris = obvhs_triangles(&finite);
        let mut core_time = Duration::ZERO;
        let bvh =
            ::obvhs::cwbvh::builder::build_cwbvh_from_tris(&tris, quality.params(), &mut core_time);
        drop(tris);
        let leaves = bvh
            .primitive_indices
            .iter()
            .map(|&i| finite[i as usize])
            .collect();
        Ok(Self {
            bvh: Some(bvh),
            leaves,
            _mesh: mesh,
            quality,
        })
    }

    /// Bytes held by the acceleration structure (nodes, leaf triangles, index arrays), without
    /// the mesh itself.
    pub fn memory_bytes(&self) -> usize {
        let bvh = self.bvh.as_ref().map_or(0, |b| {
            b.nodes.capacity() * std::mem::size_of::<::obvhs::cwbvh::node::CwBvhNode>()
                + b.primitive_indices.capacity() * 4
                + b.exact_node_aabbs.as_ref().map_or(0, |a| {
                    a.capacity() * std::mem::size_of::<::obvhs::aabb::Aabb>()
                })
        });
        bvh + self.leaves.capacity() * std::mem::size_of::<LeafTri>()
    }

    /// The build preset used.
    pub fn quality(&self) -> BvhQuality {
        self.quality
    }

    /// Whether the ray can hit anything: a BVH, a usable direction and a non-empty range.
    fn prepare(&self, ray: &Ray) -> Option<(&CwBvh, ShearedRay)> {
        Some((self.bvh.as_ref()?, prepare(ray)?))
    }
}

/// The closest-hit callback of obvhs's traversals (`ray_traverse` of the CWBVH and of the BVH2):
/// offered a leaf, it tests the triangle within the range so far and returns the hit's `t`, to
/// which the traversal shrinks its range (infinity for a miss).
pub(super) struct ClosestLeaf {
    best: Option<(TriHit, usize)>,
    tfar: f32,
}

impl ClosestLeaf {
    pub(super) fn new(tfar: f32) -> Self {
        Self { best: None, tfar }
    }

    #[inline(always)]
    pub(super) fn offer(&mut self, leaves: &[LeafTri], sheared: &ShearedRay, leaf: usize) -> f32 {
        match leaves[leaf].intersect(sheared, self.tfar) {
            // Equal t: keep the first found, as the closest-hit contract allows either.
            Some(h) if self.best.is_none() || h.t < self.tfar => {
                self.best = Some((h, leaf));
                self.tfar = h.t;
                h.t
            }
            _ => f32::INFINITY,
        }
    }

    pub(super) fn hit(self, leaves: &[LeafTri]) -> Option<Hit> {
        self.best.map(|(h, leaf)| leaves[leaf].hit(h))
    }
}

/// The any-hit callback of obvhs's `ray_traverse_miss`, which stops at the first value below
/// tmax: a hit of `leaf` within `tfar` is reported as −∞.
#[inline(always)]
pub(super) fn occluder_t(leaf: &LeafTri, sheared: &ShearedRay, tfar: f32) -> f32 {
    match leaf.intersect(sheared, tfar) {
        Some(_) => f32::NEG_INFINITY,
        None => f32::INFINITY,
    }
}

impl Tracer for ObvhsTracer {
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
        Some(ObvhsTracer::memory_bytes(self))
    }

    fn name(&self) -> String {
        format!("obvhs (cwbvh, {})", self.quality.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn quad() -> Arc<TriangleMesh> {
        let p = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        Arc::new(TriangleMesh::new(p, vec![[0, 1, 2], [0, 2, 3]], None, vec![0, 0]).unwrap())
    }

    #[test]
    fn hits_the_right_triangle_with_embree_conventions() {
        let t = ObvhsTracer::build(quad()).unwrap();
        let ray = Ray::new(Vec3::new(0.8, 0.1, 2.0), Vec3::new(0.0, 0.0, -2.0));
        let h = t.intersect(&ray).expect("hit");
        assert_eq!((h.prim_id, h.geom_id), (0, 0));
        assert!((h.t - 1.0).abs() < 1e-6);
        assert_eq!(h.ng, Vec3::new(0.0, 0.0, 1.0));
        assert!(t.occluded(&ray));
        assert!(!t.occluded(&Ray::segment(ray.o, ray.d, 0.0, 0.99)));
        assert!(t
            .intersect(&Ray::segment(ray.o, ray.d, 1.01, 5.0))
            .is_none());
    }

    #[test]
    fn empty_and_non_finite_meshes_miss() {
        let m = TriangleMesh::new(
            vec![Vec3::splat(f32::NAN), Vec3::X, Vec3::Y],
            vec![[0, 1, 2]],
            None,
            vec![0],
        )
        .unwrap();
        let t = ObvhsTracer::build(Arc::new(m)).unwrap();
        let ray = Ray::new(Vec3::new(0.1, 0.1, 1.0), -Vec3::Z);
        assert!(t.intersect(&ray).is_none());
        assert!(!t.occluded(&ray));
    }

    #[test]
    fn quality_names_round_trip() {
        for q in [BvhQuality::Fast, BvhQuality::Medium, BvhQuality::Slow] {
            assert_eq!(q.name().parse::<BvhQuality>().unwrap(), q);
        }
        assert!("best".parse::<BvhQuality>().unwrap_err().contains("fast"));
    }
}
