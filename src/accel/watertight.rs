//! Watertight ray/triangle intersection: Woop, Benthin and Wald 2013, "Watertight Ray/Triangle
//! Intersection" (JCGT 2(1)). The ray is sheared so that it runs along +z through the origin;
//! the three 2D edge functions of the sheared triangle are then evaluated with the *same*
//! arithmetic for an edge shared by two triangles, so a ray through a shared edge or vertex hits
//! at least one of them. Edge functions that come out exactly zero are recomputed in `f64`, as
//! the paper advises, so the sign test is exact where it matters.
//!
//! The answer follows Embree's conventions: `t` in units of `|d|`, `u` and `v` the barycentric
//! weights of vertices 1 and 2, accepted when `tnear <= t <= tfar`.

#![forbid(unsafe_code)]

use crate::geometry::Ray;
use glam::Vec3;

/// A ray prepared once for many triangle tests: the permuted axes and the shear constants.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    o: Vec3,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
    pub tnear: f32,
    pub tfar: f32,
}

/// A triangle hit before it becomes a [`crate::geometry::Hit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

impl ShearedRay {
    /// Precomputes the axis permutation (z along the largest |d| component, winding kept) and
    /// the shear. `None` for a zero or non-finite direction, which can hit nothing.
    #[inline]
    pub fn new(ray: &Ray) -> Option<Self> {
        let d = ray.d;
        if !d.is_finite() || d == Vec3::ZERO {
            return None;
        }
        let a = d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Swapping x and y when d_z < 0 keeps the winding, hence the sign of the edge functions.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Some(Self {
            o: ray.o,
            kx,
            ky,
            kz,
            sx: d[kx] / d[kz],
            sy: d[ky] / d[kz],
            sz: 1.0 / d[kz],
            tnear: ray.tnear,
            tfar: ray.tfar,
        })
    }

    /// Intersects the triangle `(p0, p1, p2)` within `[tnear, tfar]`.
    #[inline]
    pub fn intersect(&self, p0: Vec3, p1: Vec3, p2: Vec3, tfar: f32) -> Option<TriHit> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let a = p0 - self.o;
        let b = p1 - self.o;
        let c = p2 - self.o;
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];

        // Edge functions: e0 is opposite vertex 0 (its weight), e1 opposite 1, e2 opposite 2.
        let mut e0 = cx * by - cy * bx;
        let mut e1 = ax * cy - ay * cx;
        let mut e2 = bx * ay - by * ax;
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            let (ax, ay, bx, by, cx, cy) = (
                f64::from(ax),
                f64::from(ay),
                f64::from(bx),
                f64::from(by),
                f64::from(cx),
                f64::from(cy),
            );
            e0 = (cx * by - cy * bx) as f32;
            e1 = (ax * cy - ay * cx) as f32;
            e2 = (bx * ay - by * ax) as f32;
        }
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        let az = self.sz * a[kz];
        let bz = self.sz * b[kz];
        let cz = self.sz * c[kz];
        let t_scaled = e0 * az + e1 * bz + e2 * cz;
        // Range test before the division, in the determinant's sign.
        let (lo, hi) = (self.tnear * det, tfar * det);
        let inside = if det > 0.0 {
            t_scaled >= lo && t_scaled <= hi
        } else {
            t_scaled <= lo && t_scaled >= hi
        };
        if !inside {
            return None;
        }
        let inv = 1.0 / det;
        let t = t_scaled * inv;
        // Rounding in the division can push t a hair outside; keep the contract exact.
        if !(t >= self.tnear && t <= tfar) {
            return None;
        }
        Some(TriHit {
            t,
            u: e1 * inv,
            v: e2 * inv,
        })
    }
}

/// Embree's geometric normal, unnormalized: `(p1 - p0) × (p2 - p0)`.
#[inline]
pub fn geometric_normal(p0: Vec3, p1: Vec3, p2: Vec3) -> Vec3 {
    (p1 - p0).cross(p2 - p0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [Vec3; 3] {
        [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ]
    }

    #[test]
    fn barycentrics_reconstruct_the_hit_point() {
        let [p0, p1, p2] = [
            Vec3::new(0.3, -0.2, 1.0),
            Vec3::new(2.0, 0.1, 1.5),
            Vec3::new(0.5, 1.7, 0.7),
        ];
        let ray = Ray::new(Vec3::new(0.7, 0.4, -3.0), Vec3::new(0.05, 0.02, 2.0));
        let h = ShearedRay::new(&ray)
            .unwrap()
            .intersect(p0, p1, p2, ray.tfar)
            .expect("hit");
        let on_tri = (1.0 - h.u - h.v) * p0 + h.u * p1 + h.v * p2;
        assert!((ray.at(h.t) - on_tri).length() < 1e-5, "{h:?}");
    }

    #[test]
    fn t_is_in_units_of_the_direction_length() {
        let [p0, p1, p2] = tri();
        for scale in [0.5f32, 1.0, 4.0] {
            let ray = Ray::new(Vec3::new(0.2, 0.2, 2.0), Vec3::new(0.0, 0.0, -scale));
            let h = ShearedRay::new(&ray)
                .unwrap()
                .intersect(p0, p1, p2, ray.tfar)
                .unwrap();
            assert!((h.t - 2.0 / scale).abs() < 1e-6);
        }
    }

    #[test]
    fn respects_tnear_and_tfar() {
        let [p0, p1, p2] = tri();
        let o = Vec3::new(0.2, 0.2, 2.0);
        let d = Vec3::new(0.0, 0.0, -1.0);
        let hit = |tn: f32, tf: f32| {
            ShearedRay::new(&Ray::segment(o, d, tn, tf))
                .unwrap()
                .intersect(p0, p1, p2, tf)
                .is_some()
        };
        assert!(hit(0.0, 2.0));
        assert!(!hit(0.0, 1.999));
        assert!(!hit(2.001, 10.0));
        assert!(hit(2.0, 10.0));
    }

    #[test]
    fn both_sides_hit_and_edges_are_watertight() {
        // Two triangles sharing the diagonal of the unit square; rays exactly through the diagonal
        // must hit one of them, from either side.
        let q = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        for i in 0..=64 {
            let s = i as f32 / 64.0;
            for dz in [-1.0f32, 1.0] {
                let o = Vec3::new(s, s, -dz);
                let r = ShearedRay::new(&Ray::new(o, Vec3::new(0.0, 0.0, dz))).unwrap();
                let a = r.intersect(q[0], q[1], q[2], f32::INFINITY);
                let b = r.intersect(q[0], q[2], q[3], f32::INFINITY);
                assert!(a.is_some() || b.is_some(), "gap at s = {s}, dz = {dz}");
            }
        }
    }

    #[test]
    fn degenerate_and_zero_directions_miss() {
        let p = Vec3::new(0.0, 0.0, 0.0);
        let ray = Ray::new(Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 0.0, -1.0));
        let r = ShearedRay::new(&ray).unwrap();
        assert!(r.intersect(p, p, Vec3::X, f32::INFINITY).is_none());
        assert!(ShearedRay::new(&Ray::new(Vec3::ZERO, Vec3::ZERO)).is_none());
    }

    #[test]
    fn normal_matches_embree_orientation() {
        let [p0, p1, p2] = tri();
        assert_eq!(geometric_normal(p0, p1, p2), Vec3::Z);
    }
}
