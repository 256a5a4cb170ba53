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

/// The closest hit of a ray: distance, barycentrics of the hit triangle, its ids and its
/// (unnormalized) geometric normal, oriented as Embree orients it: `(p1 - p0) × (p2 - p0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    /// Barycentric weight of vertex 1.
    pub u: f32,
    /// Barycentric weight of vertex 2.
    pub v: f32,
    pub geom_id: u32,
    pub prim_id: u32,
    pub ng: Vec3,
}
