//! What every pure-Rust backend shares: the triangles its leaves address (a copy of the three
//! corners and the mesh's id, in the structure's own order), the test that a ray can hit
//! anything, and the conversion of a watertight hit ([`super::watertight`]) into the renderer's
//! [`Hit`] with Embree's conventions (`t` in units of `|d|`, barycentrics of vertices 1 and 2,
//! Embree's `ng` orientation with `+0.0` for zero components, `geom_id` and `inst_id` 0). The BVH crates differ only in how they
//! build and traverse; the primitive test and its answers are the same code for all of them, so
//! a disagreement between backends is a traversal's.

#![forbid(unsafe_code)]

use super::embree::canonical_zeros;
use super::watertight::{geometric_normal, ShearedRay, TriHit};
use crate::geometry::{Hit, Ray, TriangleMesh};
use glam::Vec3;

/// Why a pure-Rust BVH could not be built.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum BvhError {
    #[error("the mesh has {0} triangles; the BVH addresses at most {max}", max = u32::MAX - 1)]
    TooManyTriangles(usize),
}

/// Whether a ray can hit anything at all: a finite origin and a non-empty (non-NaN) range.
#[inline]
pub fn traceable(ray: &Ray) -> bool {
    ray.tnear <= ray.tfar && ray.o.is_finite()
}

/// The sheared ray of a traceable ray with a usable direction, `None` otherwise.
#[inline]
pub fn prepare(ray: &Ray) -> Option<ShearedRay> {
    if !traceable(ray) {
        return None;
    }
    ShearedRay::new(ray)
}

/// Refuses meshes whose triangle ids do not fit the `u32` ids every backend stores.
pub fn check_size(mesh: &TriangleMesh) -> Result<(), BvhError> {
    check_triangle_count(mesh.triangle_count())
}

/// Refuses `count` triangles if their ids do not fit a `u32` below `u32::MAX` (which the
/// builders use as "no primitive").
pub fn check_triangle_count(count: usize) -> Result<(), BvhError> {
    if count >= u32::MAX as usize {
        return Err(BvhError::TooManyTriangles(count));
    }
    Ok(())
}

/// One leaf entry: the triangle's corners and its id in the mesh.
#[derive(Clone, Copy, Debug)]
pub struct LeafTri {
    pub p: [Vec3; 3],
    pub prim: u32,
}

impl LeafTri {
    /// The triangle `prim` of `mesh`.
    #[inline]
    pub fn of(mesh: &TriangleMesh, prim: u32) -> Self {
        Self {
            p: mesh.triangle(prim),
            prim,
        }
    }

    /// The watertight test within `[tnear, tfar]`.
    #[inline(always)]
    pub fn intersect(&self, ray: &ShearedRay, tfar: f32) -> Option<TriHit> {
        ray.intersect(self.p[0], self.p[1], self.p[2], tfar)
    }

    /// The renderer's hit for a watertight hit on this triangle.
    #[inline]
    pub fn hit(&self, h: TriHit) -> Hit {
        Hit {
            t: h.t,
            u: h.u,
            v: h.v,
            geom_id: 0,
            prim_id: self.prim,
            inst_id: 0,
            ng: canonical_zeros(geometric_normal(self.p[0], self.p[1], self.p[2])),
        }
    }

    /// The corners' bounds.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let [a, b, c] = self.p;
        (a.min(b).min(c), a.max(b).max(c))
    }
}

/// The mesh's triangles with finite corners (non-finite ones can never be hit and would poison
/// a builder's bounds; Embree leaves them out too). Zero-area triangles stay in: the watertight
/// test never hits them (their determinant is zero).
pub fn finite_triangles(mesh: &TriangleMesh) -> Vec<LeafTri> {
    (0..mesh.triangle_count() as u32)
        .map(|prim| LeafTri::of(mesh, prim))
        .filter(|t| t.p.iter().all(|v| v.is_finite()))
        .collect()
}
