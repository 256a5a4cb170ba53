//! Two-level BVH for scenes of instances (pbrt-v4 §7.1.4; the same split as Embree's instances):
//! one tracer per distinct mesh (any pure-Rust backend's, [`ObvhsTracer`] by default), built in
//! the mesh's own space, and a top-level `obvhs` compressed wide BVH over the world-space boxes
//! of the instances. A ray descends the top level in world
//! space; at an instance it is carried into the mesh's space by the instance's inverse transform
//! (`o' = M⁻¹ o`, `d' = M⁻¹ d`, so `t` needs no conversion) and traced through that mesh's BVH
//! with the closest `t` found so far as its `tfar`.
//!
//! Memory: each mesh's BVH and leaf triangles once (bytes per triangle: `docs/accel.md`; the
//! leaves copy 40 bytes per triangle), plus per instance a transform (192 bytes) and a box;
//! nothing is copied per instance.
//!
//! Hits carry `inst_id` (the instance's index), `prim_id` in its mesh and `ng` in the mesh's
//! space, as Embree reports instanced hits.

use super::{BvhError, BvhQuality, ObvhsTracer};
use crate::accel::Tracer;
use crate::geometry::{mesh_bounds, Hit, Instances, Ray, Transform, TriangleMesh};
use ::obvhs::aabb::Aabb;
use ::obvhs::cwbvh::CwBvh;
use glam::Vec3A;
use std::sync::Arc;
use std::time::Duration;

/// A BVH over instances of meshes, each mesh's BVH shared by all its instances.
pub struct InstancedBvhTracer {
    /// `None` when no instance has a finite triangle.
    top: Option<CwBvh>,
    /// For each leaf of `top` (in its order): the instance index.
    leaf_instances: Vec<u32>,
    /// Per instance: its mesh and transform.
    instances: Vec<(u32, Transform)>,
    /// One tracer per mesh, in the mesh's space.
    meshes: Vec<Box<dyn Tracer>>,
}

impl InstancedBvhTracer {
    /// Builds one BVH per mesh and the top level over the instances, with the given preset for
    /// both.
    pub fn build(geometry: &Instances, quality: BvhQuality) -> Result<Self, BvhError> {
        Self::build_with(geometry, quality, |m| {
            Ok(Box::new(ObvhsTracer::build_with(m, quality)?) as Box<dyn Tracer>)
        })
    }

    /// Builds each mesh's tracer with `per_mesh` and the top level (`obvhs` with the preset
    /// `quality`) over the instances.
    pub fn build_with(
        geometry: &Instances,
        quality: BvhQuality,
        per_mesh: impl Fn(Arc<TriangleMesh>) -> Result<Box<dyn Tracer>, BvhError>,
    ) -> Result<Self, BvhError> {
        let meshes = geometry
            .meshes
            .iter()
            .map(|m| per_mesh(Arc::clone(m)))
            .collect::<Result<Vec<_>, _>>()?;
        let bounds: Vec<_> = geometry.meshes.iter().map(|m| mesh_bounds(m)).collect();
        let mut boxes = Vec::new();
        let mut ids = Vec::new();
        for (i, inst) in geometry.instances.iter().enumerate() {
            if let Some((lo, hi)) = bounds[inst.mesh as usize] {
                let (lo, hi) = inst.transform.bounds(lo, hi);
                boxes.push(Aabb::new(lo.into(), hi.into()));
                ids.push(i as u32);
            }
        }
        let instances = geometry
            .instances
            .iter()
            .map(|i| (i.mesh, i.transform))
            .collect();
        let (top, leaf_instances) = if boxes.is_empty() {
            (None, Vec::new())
        } else {
            let mut core_time = Duration::ZERO;
            let bvh =
                ::obvhs::cwbvh::builder::build_cwbvh(&boxes, quality.params(), &mut core_time);
            let order = bvh
                .primitive_indices
                .iter()
                .map(|&k| ids[k as usize])
                .collect();
            (Some(bvh), order)
        };
        Ok(Self {
            top,
            leaf_instances,
            instances,
            meshes,
        })
    }

    /// Bytes held by the top level and every mesh's BVH (without the meshes themselves).
    pub fn memory_bytes(&self) -> usize {
        let top = self.top.as_ref().map_or(0, |b| {
            b.nodes.capacity() * std::mem::size_of::<::obvhs::cwbvh::node::CwBvhNode>()
                + b.primitive_indices.capacity() * 4
        });
        top + self.leaf_instances.capacity() * 4
            + self.instances.capacity() * std::mem::size_of::<(u32, Transform)>()
            + self
                .meshes
                .iter()
                .map(|m| m.memory_bytes().unwrap_or(0))
                .sum::<usize>()
    }

    fn world_ray(ray: &Ray) -> ::obvhs::ray::Ray {
        ::obvhs::ray::Ray::new(
            Vec3A::from(ray.o),
            Vec3A::from(ray.d),
            ray.tnear.max(0.0),
            ray.tfar,
        )
    }
}

impl Tracer for InstancedBvhTracer {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let top = self.top.as_ref()?;
        if !(ray.tnear <= ray.tfar && ray.o.is_finite()) {
            return None;
        }
        let mut best: Option<Hit> = None;
        let mut tfar = ray.tfar;
        let mut ray_hit = ::obvhs::ray::RayHit::none();
        top.ray_traverse(Self::world_ray(ray), &mut ray_hit, |_, leaf| {
            let inst = self.leaf_instances[leaf];
            let (mesh, transform) = &self.instances[inst as usize];
            let local = transform.ray_to_object(&Ray { tfar, ..*ray });
            match self.meshes[*mesh as usize].intersect(&local) {
                // Equal t: keep the first found, as the closest-hit contract allows either.
                Some(h) if h.t < tfar || best.is_none() => {
                    tfar = h.t;
                    best = Some(Hit { inst_id: inst, ..h });
                    h.t
                }
                _ => f32::INFINITY,
            }
        });
        best
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let Some(top) = self.top.as_ref() else {
            return false;
        };
        if !(ray.tnear <= ray.tfar && ray.o.is_finite()) {
            return false;
        }
        // `ray_traverse_miss` stops at the first value below tmax: report hits as -inf.
        !top.ray_traverse_miss(Self::world_ray(ray), |_, leaf| {
            let (mesh, transform) = &self.instances[self.leaf_instances[leaf] as usize];
            if self.meshes[*mesh as usize].occluded(&transform.ray_to_object(ray)) {
                f32::NEG_INFINITY
            } else {
                f32::INFINITY
            }
        })
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(InstancedBvhTracer::memory_bytes(self))
    }

    fn name(&self) -> String {
        format!(
            "{}, two levels over {} instances",
            self.meshes
                .first()
                .map_or_else(|| "empty".to_string(), |m| m.name()),
            self.instances.len()
        )
    }
}
