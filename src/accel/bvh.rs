//! The pure-Rust backend: an eight-wide compressed BVH (Ylitie, Karras and Laine 2017, "Efficient
//! Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs") built and traversed by the
//! [`obvhs`] crate, with our own watertight triangle test ([`watertight`], Woop et al. 2013) so
//! the answers match Embree's: `t` in units of `|d|`, barycentrics of vertices 1 and 2, Embree's
//! `ng` orientation, `prim_id` of the mesh, `geom_id` and `inst_id` 0. Scenes of instances go
//! through [`instanced::InstancedBvhTracer`], a top-level BVH over these.
//!
//! # Why `obvhs`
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

pub mod instanced;
pub mod watertight;

use super::Tracer;
use crate::geometry::{Hit, Ray, TriangleMesh};
use glam::{Vec3, Vec3A};
use obvhs::cwbvh::CwBvh;
use obvhs::BvhBuildParams;
use std::sync::Arc;
use std::time::Duration;
use watertight::{geometric_normal, ShearedRay};

/// Why a BVH could not be built.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum BvhError {
    #[error("the mesh has {0} triangles; the BVH addresses at most {max}", max = u32::MAX)]
    TooManyTriangles(usize),
}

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
    const fn params(self) -> BvhBuildParams {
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

/// Whether a ray can hit anything at all: a finite origin and a non-empty (non-NaN) range.
fn traceable(ray: &Ray) -> bool {
    ray.tnear <= ray.tfar && ray.o.is_finite()
}

/// One BVH leaf entry: the triangle's corners in BVH order and its id in the mesh.
#[derive(Clone, Copy, Debug)]
struct LeafTri {
    p: [Vec3; 3],
    prim: u32,
}

/// Boxes for the builder: one per triangle, finite ones only.
fn leaf_triangles(mesh: &TriangleMesh) -> (Vec<obvhs::triangle::Triangle>, Vec<u32>) {
    let mut tris = Vec::with_capacity(mesh.triangle_count());
    let mut ids = Vec::with_capacity(mesh.triangle_count());
    for prim in 0..mesh.triangle_count() as u32 {
        let [a, b, c] = mesh.triangle(prim);
        if a.is_finite() && b.is_finite() && c.is_finite() {
            tris.push(obvhs::triangle::Triangle {
                v0: a.into(),
                v1: b.into(),
                v2: c.into(),
            });
            ids.push(prim);
        }
    }
    (tris, ids)
}

/// A compressed wide BVH over one triangle mesh, behind the [`Tracer`] interface.
pub struct BvhTracer {
    /// `None` when the mesh has no finite triangle (every query misses).
    bvh: Option<CwBvh>,
    /// Triangles in the order the BVH's leaves address them.
    leaves: Vec<LeafTri>,
    /// Kept so the tracer, like Embree's, owns the mesh it answers for.
    _mesh: Arc<TriangleMesh>,
    quality: BvhQuality,
}

impl BvhTracer {
    /// Builds the BVH with the default preset ([`BvhQuality::Medium`]).
    pub fn build(mesh: Arc<TriangleMesh>) -> Result<Self, BvhError> {
        Self::build_with(mesh, BvhQuality::default())
    }

    /// Builds the BVH with the given preset.
    pub fn build_with(mesh: Arc<TriangleMesh>, quality: BvhQuality) -> Result<Self, BvhError> {
        if mesh.triangle_count() >= u32::MAX as usize {
            return Err(BvhError::TooManyTriangles(mesh.triangle_count()));
        }
        let (tris, ids) = leaf_triangles(&mesh);
        if tris.is_empty() {
            return Ok(Self {
                bvh: None,
                leaves: Vec::new(),
                _mesh: mesh,
                quality,
            });
        }
        let mut core_time = Duration::ZERO;
        let bvh =
            obvhs::cwbvh::builder::build_cwbvh_from_tris(&tris, quality.params(), &mut core_time);
        drop(tris);
        let leaves = bvh
            .primitive_indices
            .iter()
            .map(|&i| {
                let prim = ids[i as usize];
                LeafTri {
                    p: mesh.triangle(prim),
                    prim,
                }
            })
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
            b.nodes.capacity() * std::mem::size_of::<obvhs::cwbvh::node::CwBvhNode>()
                + b.primitive_indices.capacity() * 4
                + b.exact_node_aabbs.as_ref().map_or(0, |a| {
                    a.capacity() * std::mem::size_of::<obvhs::aabb::Aabb>()
                })
        });
        bvh + self.leaves.capacity() * std::mem::size_of::<LeafTri>()
    }

    /// The build preset used.
    pub fn quality(&self) -> BvhQuality {
        self.quality
    }

    fn obvhs_ray(ray: &Ray) -> obvhs::ray::Ray {
        obvhs::ray::Ray::new(
            Vec3A::from(ray.o),
            Vec3A::from(ray.d),
            ray.tnear.max(0.0),
            ray.tfar,
        )
    }

    /// Whether the ray can hit anything: a BVH, a usable direction and a non-empty range.
    fn prepare(&self, ray: &Ray) -> Option<(&CwBvh, ShearedRay)> {
        let bvh = self.bvh.as_ref()?;
        if !traceable(ray) {
            return None;
        }
        Some((bvh, ShearedRay::new(ray)?))
    }
}

impl Tracer for BvhTracer {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let (bvh, sheared) = self.prepare(ray)?;
        let mut best: Option<(f32, f32, f32, u32)> = None;
        let mut tfar = ray.tfar;
        let mut ray_hit = obvhs::ray::RayHit::none();
        bvh.ray_traverse(Self::obvhs_ray(ray), &mut ray_hit, |_, leaf| {
            let tri = &self.leaves[leaf];
            match sheared.intersect(tri.p[0], tri.p[1], tri.p[2], tfar) {
                // Equal t: keep the first found, as the closest-hit contract allows either.
                Some(h) if best.is_none_or(|b| h.t < b.0) => {
                    best = Some((h.t, h.u, h.v, leaf as u32));
                    tfar = h.t;
                    h.t
                }
                _ => f32::INFINITY,
            }
        });
        best.map(|(t, u, v, leaf)| {
            let tri = &self.leaves[leaf as usize];
            Hit {
                t,
                u,
                v,
                geom_id: 0,
                prim_id: tri.prim,
                inst_id: 0,
                ng: geometric_normal(tri.p[0], tri.p[1], tri.p[2]),
            }
        })
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let Some((bvh, sheared)) = self.prepare(ray) else {
            return false;
        };
        // `ray_traverse_miss` stops at the first value below tmax: report hits as -inf.
        !bvh.ray_traverse_miss(Self::obvhs_ray(ray), |_, leaf| {
            let tri = &self.leaves[leaf];
            match sheared.intersect(tri.p[0], tri.p[1], tri.p[2], ray.tfar) {
                Some(_) => f32::NEG_INFINITY,
                None => f32::INFINITY,
            }
        })
    }

    fn name(&self) -> String {
        format!("bvh (obvhs cwbvh, {})", self.quality.name())
    }
}

/// A reference tracer: every triangle, the same watertight test, no acceleration structure.
/// For parity tests on small meshes only.
pub struct BruteForceTracer {
    mesh: Arc<TriangleMesh>,
}

impl BruteForceTracer {
    /// Wraps the mesh; nothing is built.
    pub fn new(mesh: Arc<TriangleMesh>) -> Self {
        Self { mesh }
    }
}

impl Tracer for BruteForceTracer {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if !traceable(ray) {
            return None;
        }
        let sheared = ShearedRay::new(ray)?;
        let mut best: Option<Hit> = None;
        let mut tfar = ray.tfar;
        for prim in 0..self.mesh.triangle_count() as u32 {
            let [a, b, c] = self.mesh.triangle(prim);
            if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                continue;
            }
            if let Some(h) = sheared.intersect(a, b, c, tfar) {
                if best.is_none_or(|b| h.t < b.t) {
                    tfar = h.t;
                    best = Some(Hit {
                        t: h.t,
                        u: h.u,
                        v: h.v,
                        geom_id: 0,
                        prim_id: prim,
                        inst_id: 0,
                        ng: geometric_normal(a, b, c),
                    });
                }
            }
        }
        best
    }

    fn occluded(&self, ray: &Ray) -> bool {
        if !traceable(ray) {
            return false;
        }
        let Some(sheared) = ShearedRay::new(ray) else {
            return false;
        };
        (0..self.mesh.triangle_count() as u32).any(|prim| {
            let [a, b, c] = self.mesh.triangle(prim);
            a.is_finite()
                && b.is_finite()
                && c.is_finite()
                && sheared.intersect(a, b, c, ray.tfar).is_some()
        })
    }

    fn name(&self) -> String {
        "brute force".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let t = BvhTracer::build(quad()).unwrap();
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
        let t = BvhTracer::build(Arc::new(m)).unwrap();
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
