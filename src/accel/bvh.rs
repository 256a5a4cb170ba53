//! `--accel bvh`: the `bvh` crate (0.13): a binary BVH built top-down by the surface
//! area heuristic over binned centroids (Wald 2007, "On fast Construction of SAH-based Bounding
//! Volume Hierarchies"), one triangle per leaf, built in parallel with its rayon executor.
//!
//! The crate's ray queries (`traverse`, `traverse_iterator`, `nearest_traverse_iterator`) hand
//! back every shape whose box a ray crosses, with no way to shrink the ray to the closest hit
//! found so far; the iterators also keep a fixed 32-entry stack, which panics on a deeper tree.
//! A renderer needs closest-hit culling and cannot panic, so this backend walks the crate's own
//! node array ([`::bvh::bvh::BvhNode`]: each inner node holds both children's boxes) with a
//! growable stack: nearer child first, boxes entered beyond the closest hit skipped (the
//! standard slab test, Kay and Kajiya 1986, with the bounds widened by a few ulps so rounding
//! never culls a box the triangle test would hit). The build, the tree and the node layout are
//! the crate's; the primitive test is ours ([`super::leaves`]), as for every pure-Rust backend.

#![forbid(unsafe_code)]

use super::leaves::{check_size, finite_triangles, prepare, BvhError, LeafTri};
use super::Tracer;
use crate::geometry::{Hit, Ray, TriangleMesh};
use ::bvh::aabb::{Aabb, Bounded};
use ::bvh::bounding_hierarchy::BHShape;
use ::bvh::bvh::{Bvh, BvhNode};
use glam::Vec3;
use nalgebra::Point3;
use std::sync::Arc;

/// Relative widening of a box's slab interval: 3 ulps (pbrt-v4's `gamma(3)`, §6.8.2), so a box
/// the ray grazes at a rounding error is entered, never culled.
const SLAB_WIDEN: f32 = 1.0 + 3.0 * f32::EPSILON;

/// A leaf triangle as the crate's builder sees it: its box and the node that holds it.
struct Shape {
    aabb: Aabb<f32, 3>,
    node: usize,
}

impl Bounded<f32, 3> for Shape {
    fn aabb(&self) -> Aabb<f32, 3> {
        self.aabb
    }
}

impl BHShape<f32, 3> for Shape {
    fn set_bh_node_index(&mut self, i: usize) {
        self.node = i;
    }
    fn bh_node_index(&self) -> usize {
        self.node
    }
}

fn point(v: Vec3) -> Point3<f32> {
    Point3::new(v.x, v.y, v.z)
}

/// A ray prepared for slab tests: origin and reciprocal direction.
#[derive(Clone, Copy)]
struct SlabRay {
    o: Vec3,
    inv_d: Vec3,
    tnear: f32,
}

impl SlabRay {
    fn new(ray: &Ray) -> Self {
        Self {
            o: ray.o,
            inv_d: ray.d.recip(),
            tnear: ray.tnear.max(0.0),
        }
    }

    /// Where the ray enters `b` within `[tnear, tfar]`, if it does. A `0 · ∞` (the origin on a
    /// slab plane of an axis the ray runs parallel to) is NaN, which `min` and `max` drop, so
    /// that axis does not constrain: the test stays conservative.
    #[inline(always)]
    fn enter(&self, b: &Aabb<f32, 3>, tfar: f32) -> Option<f32> {
        let lo = (Vec3::new(b.min.x, b.min.y, b.min.z) - self.o) * self.inv_d;
        let hi = (Vec3::new(b.max.x, b.max.y, b.max.z) - self.o) * self.inv_d;
        let t0 = lo.min(hi).max_element().max(self.tnear);
        let t1 = lo.max(hi).min_element().min(tfar);
        (t0 <= t1 * SLAB_WIDEN).then_some(t0)
    }
}

/// The `bvh` crate's SAH BVH over one triangle mesh, behind the [`Tracer`] interface.
pub struct BvhCrateTracer {
    bvh: Bvh<f32, 3>,
    /// Triangles in the order the crate's leaves address them (the builder's input order).
    leaves: Vec<LeafTri>,
    _mesh: Arc<TriangleMesh>,
}

impl BvhCrateTracer {
    /// Builds the BVH on the current rayon pool.
    pub fn build(mesh: Arc<TriangleMesh>) -> Result<Self, BvhError> {
        check_size(&mesh)?;
        let leaves = finite_triangles(&mesh);
        let mut shapes: Vec<Shape> = leaves
            .iter()
            .map(|t| {
                let (lo, hi) = t.bounds();
                Shape {
                    aabb: Aabb::with_bounds(point(lo), point(hi)),
                    node: 0,
                }
            })
            .collect();
        let bvh = Bvh::build_with_executor(&mut shapes, ::bvh::bvh::rayon_executor);
        Ok(Self {
            bvh,
            leaves,
            _mesh: mesh,
        })
    }

    /// Bytes held by the nodes and the leaf triangles (not the mesh).
    pub fn memory_bytes(&self) -> usize {
        self.bvh.nodes.capacity() * std::mem::size_of::<BvhNode<f32, 3>>()
            + self.leaves.capacity() * std::mem::size_of::<LeafTri>()
    }

    /// Walks the tree front to back; `leaf` gets a leaf triangle and the current `tfar` and
    /// returns the new `tfar`, or `None` to stop.
    #[inline(always)]
    fn walk(&self, ray: &Ray, mut leaf: impl FnMut(&LeafTri, f32) -> Option<f32>) {
        let Some(root) = self.bvh.nodes.first() else {
            return;
        };
        let slab = SlabRay::new(ray);
        let mut tfar = ray.tfar;
        if let BvhNode::Leaf { shape_index, .. } = *root {
            leaf(&self.leaves[shape_index], tfar);
            return;
        }
        let mut stack: Vec<(usize, f32)> = Vec::with_capacity(64);
        stack.push((0, slab.tnear));
        while let Some((node, t_enter)) = stack.pop() {
            if t_enter > tfar * SLAB_WIDEN {
                continue;
            }
            match self.bvh.nodes[node] {
                BvhNode::Leaf { shape_index, .. } => match leaf(&self.leaves[shape_index], tfar) {
                    Some(t) => tfar = t,
                    None => return,
                },
                BvhNode::Node {
                    child_l_index,
                    ref child_l_aabb,
                    child_r_index,
                    ref child_r_aabb,
                    ..
                } => {
                    let l = slab.enter(child_l_aabb, tfar);
                    let r = slab.enter(child_r_aabb, tfar);
                    // Push the farther child first, so the nearer one is popped next.
                    match (l, r) {
                        (Some(tl), Some(tr)) if tl <= tr => {
                            stack.push((child_r_index, tr));
                            stack.push((child_l_index, tl));
                        }
                        (Some(tl), Some(tr)) => {
                            stack.push((child_l_index, tl));
                            stack.push((child_r_index, tr));
                        }
                        (Some(tl), None) => stack.push((child_l_index, tl)),
                        (None, Some(tr)) => stack.push((child_r_index, tr)),
                        (None, None) => {}
                    }
                }
            }
        }
    }
}

impl Tracer for BvhCrateTracer {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let sheared = prepare(ray)?;
        let mut best: Option<Hit> = None;
        self.walk(ray, |tri, tfar| {
            match tri.intersect(&sheared, tfar) {
                // Equal t: keep the first found, as the closest-hit contract allows either.
                Some(h) if best.is_none_or(|b| h.t < b.t) => {
                    best = Some(tri.hit(h));
                    Some(h.t)
                }
                _ => Some(tfar),
            }
        });
        best
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let Some(sheared) = prepare(ray) else {
            return false;
        };
        let mut hit = false;
        self.walk(ray, |tri, tfar| {
            hit = tri.intersect(&sheared, tfar).is_some();
            (!hit).then_some(tfar)
        });
        hit
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(BvhCrateTracer::memory_bytes(self))
    }

    fn name(&self) -> String {
        "bvh (bvh 0.13, binned SAH)".into()
    }
}
