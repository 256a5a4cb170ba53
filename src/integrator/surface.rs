//! What an integrator knows about the point a ray hit: position, normals oriented towards the
//! viewer, the outgoing direction, the material and, on meshes with vertex colours, the
//! interpolated diffuse albedo.
//!
//! Under an instance's transform (pbrt-v4 §6.2.6) the hit triangle's corners are carried to world
//! space first, and position, geometric normal and ray-offset scale come from the world corners,
//! exactly as for the same triangle in a flattened mesh: the winding normal of the world triangle
//! is `det M · (M⁻¹)ᵀ n`, right under non-uniform scale, and reversed by a mirroring transform.
//! Vertex normals go through the inverse transpose. The front (emitting) side is the side the
//! mesh's own winding normal is carried to, so a mirroring instance flips `front` against the
//! world winding (see [`Emitter`](crate::scene::Emitter)). Vertex colours are interpolated in the
//! mesh, as a transform does not change them.

use crate::geometry::{offset_ray_origin_scaled, Hit, Ray};
use crate::scene::Scene;
use glam::Vec3;

/// A shading point.
#[derive(Clone, Copy, Debug, Default)]
pub struct Surface {
    /// Hit position, recomputed from the triangle's barycentrics (more accurate than o + t d).
    pub p: Vec3,
    /// Unit geometric normal, flipped to the side of `wo`.
    pub ng: Vec3,
    /// Unit shading normal, on the same side as `ng`.
    pub ns: Vec3,
    /// Unit direction towards the viewer (−ray direction).
    pub wo: Vec3,
    pub prim: u32,
    /// The instance of the hit triangle (0 in a scene of one mesh).
    pub inst: u32,
    /// The triangle's scale (largest world vertex coordinate magnitude), for ray-origin offsets.
    pub scale: f32,
    /// Whether the hit side is the front of the triangle: the side its winding normal points to
    /// in its mesh, carried to world space (for a mirroring instance, the side opposite the world
    /// winding normal). Emitters emit on their front.
    pub front: bool,
    /// The vertex colours of the hit triangle's mesh interpolated at the hit (barycentric
    /// weights), which replace the material's `kd` (an instance's override material's too);
    /// `None` on a mesh without colours.
    pub albedo: Option<Vec3>,
}

impl Surface {
    /// The shading point of `hit`, the closest hit of `ray`: the path loop's set-up of its
    /// shading points at W = 1 ([`super::fused::shading::surface`]).
    #[inline]
    pub fn new(scene: &Scene, ray: &Ray, hit: &Hit) -> Self {
        super::fused::shading::surface(scene, ray, hit)
    }

    /// The origin of every ray leaving the point: p offset off its surface, relative to the
    /// scale of its triangle (see [`offset_ray_origin_scaled`]).
    #[inline(always)]
    pub fn spawn_origin(&self) -> Vec3 {
        offset_ray_origin_scaled(self.p, self.ng, self.scale)
    }

    /// Emitted radiance towards the viewer: emitters are one-sided, emitting on their front.
    #[inline]
    pub fn le(&self, scene: &Scene) -> Vec3 {
        match scene.emitter_at(self.inst, self.prim) {
            Some(e) if self.front => e.le,
            _ => Vec3::ZERO,
        }
    }
}
