//! A reference tracer: every triangle through the same watertight test ([`super::leaves`]), no
//! acceleration structure. For parity tests on small meshes only.

#![forbid(unsafe_code)]

use super::leaves::{prepare, LeafTri};
use super::Tracer;
use crate::geometry::{Hit, Ray, TriangleMesh};
use std::sync::Arc;

/// Every triangle, tested in mesh order.
pub struct BruteForceTracer {
    mesh: Arc<TriangleMesh>,
}

impl BruteForceTracer {
    /// Wraps the mesh; nothing is built.
    pub fn new(mesh: Arc<TriangleMesh>) -> Self {
        Self { mesh }
    }

    fn finite(&self) -> impl Iterator<Item = LeafTri> + '_ {
        (0..self.mesh.triangle_count() as u32)
            .map(|prim| LeafTri::of(&self.mesh, prim))
            .filter(|t| t.p.iter().all(|v| v.is_finite()))
    }
}

impl Tracer for BruteForceTracer {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let sheared = prepare(ray)?;
        let mut best: Option<Hit> = None;
        let mut tfar = ray.tfar;
        for tri in self.finite() {
            if let Some(h) = tri.intersect(&sheared, tfar) {
                if best.is_none_or(|b| h.t < b.t) {
                    tfar = h.t;
                    best = Some(tri.hit(h));
                }
            }
        }
        best
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let Some(sheared) = prepare(ray) else {
            return false;
        };
        self.finite()
            .any(|t| t.intersect(&sheared, ray.tfar).is_some())
    }

    fn name(&self) -> String {
        "brute force".into()
    }
}
