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

use crate::geometry::{triangle_scale, Hit, Ray};
use crate::scene::Scene;
use crate::scene::{geometric_normal_f32, geometric_normal_f64};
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
    #[inline(always)]
    pub fn new(scene: &Scene, ray: &Ray, hit: &Hit) -> Self {
        let tri = scene.geometry.world_triangle(hit.inst_id, hit.prim_id);
        Self::finish(scene, hit, tri, geometry(tri, hit.u, hit.v, ray.d))
    }

    /// The set-up after [`geometry`]: the normals' orientation, the shading normal and the
    /// vertex colour, for the hit on the world triangle `tri`.
    #[inline(always)]
    pub(crate) fn finish(scene: &Scene, hit: &Hit, tri: [Vec3; 3], g: Geometry) -> Self {
        let (mesh, transform) = scene.geometry.get(hit.inst_id);
        let wo = g.wo;
        let ng_raw = if g.ng_ok {
            g.ng_raw
        } else {
            geometric_normal_f64(tri)
        };
        let front = (ng_raw.dot(wo) >= 0.0) != transform.is_mirrored();
        // Flips as multiplications by ±1 keep the normals in registers (a branch made the
        // compiler store them piecewise and reload them whole: a store-forwarding stall).
        let ng = ng_raw * if ng_raw.dot(wo) >= 0.0 { 1.0 } else { -1.0 };
        // Without vertex normals the shading normal is the geometric one: reuse it.
        let ns = match mesh.normals() {
            Some(_) => {
                let n = scene.shading_normal_at(hit.inst_id, hit.prim_id, hit.u, hit.v);
                n * if n.dot(ng) < 0.0 { -1.0 } else { 1.0 }
            }
            None => ng,
        };
        let albedo = mesh.colors().map(|c| {
            let [i0, i1, i2] = mesh.indices()[hit.prim_id as usize];
            (1.0 - hit.u - hit.v) * c[i0 as usize] + hit.u * c[i1 as usize] + hit.v * c[i2 as usize]
        });
        Self {
            p: g.p,
            ng,
            ns,
            wo,
            prim: hit.prim_id,
            inst: hit.inst_id,
            scale: g.scale,
            front,
            albedo,
        }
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

/// The part of a shading point's set-up with no branch and no load beyond the triangle: the
/// position (1 − u − v) a + u b + v c, ω_o, the unit winding normal in single precision (and
/// whether that is right, see [`geometric_normal_f32`]) and the offset scale.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Geometry {
    p: Vec3,
    wo: Vec3,
    ng_raw: Vec3,
    ng_ok: bool,
    scale: f32,
}

#[inline(always)]
pub(crate) fn geometry(tri: [Vec3; 3], u: f32, v: f32, d: Vec3) -> Geometry {
    let [a, b, c] = tri;
    let (ng_raw, ng_ok) = geometric_normal_f32(tri);
    Geometry {
        p: (1.0 - u - v) * a + u * b + v * c,
        wo: -d.normalize(),
        ng_raw,
        ng_ok,
        scale: triangle_scale(tri),
    }
}
