//! Rays and ray hits, in glam types, independent of the acceleration structure that traces them.

use glam::Vec3;

/// A ray `o + t d` for `t` in `[tnear, tfar]`. `d` need not be normalized; `t` is in units of `|d|`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub tnear: f32,
    pub tfar: f32,
}

impl Ray {
    /// A ray from `o` along `d` over `[0, ∞)`.
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Self {
            o,
            d,
            tnear: 0.0,
            tfar: f32::INFINITY,
        }
    }

    /// A ray over `[tnear, tfar]`.
    pub fn segment(o: Vec3, d: Vec3, tnear: f32, tfar: f32) -> Self {
        Self { o, d, tnear, tfar }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + t * self.d
    }
}

/// [`Hit::inst_id`] of a hit on geometry that Embree's top-level scene holds directly (Embree's
/// `RTC_INVALID_GEOMETRY_ID`). Only the Embree wrapper reports it; tracers report the instance.
pub const NO_INSTANCE: u32 = u32::MAX;

/// The closest hit of a ray: distance, barycentrics of the hit triangle, its ids and its
/// (unnormalized) geometric normal, oriented as Embree orients it: `(p1 - p0) × (p2 - p0)`, in the
/// space of the hit triangle's mesh (Embree's convention for instances: object space).
///
/// Through a [`Tracer`](crate::accel::Tracer), `inst_id` is the index of the hit instance in the
/// scene's [`Instances`](super::Instances) (0 for a scene of one mesh), `prim_id` the triangle in
/// that instance's mesh and `geom_id` 0. The raw Embree wrapper reports Embree's ids instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    /// Barycentric weight of vertex 1.
    pub u: f32,
    /// Barycentric weight of vertex 2.
    pub v: f32,
    pub geom_id: u32,
    pub prim_id: u32,
    /// The instance (see above).
    pub inst_id: u32,
    pub ng: Vec3,
}
