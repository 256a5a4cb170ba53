//! Safe packets of 8 and 16 rays for Embree's `rtcIntersect8/16` and `rtcOccluded8/16`: the
//! structure-of-arrays `RTCRayHit8/16` and `RTCRay8/16` (32- and 64-byte aligned by their
//! bindgen representation, as Embree requires), filled lane by lane and read back lane by lane,
//! with the lane mask Embree's `valid` argument takes (-1 active, 0 inactive, aligned as the
//! packet). The queries themselves are [`Scene`](super::Scene) methods; the caller keeps rays
//! Embree would reject (NaN, or components beyond its `FLT_LARGE`) out of the active lanes.

use crate::geometry::Hit;
use embree_sys as sys;
use glam::Vec3;

/// Lane mask of a packet of 8: -1 for active lanes, 0 for inactive (Embree's `valid` array).
#[repr(C, align(32))]
#[derive(Clone, Copy, Debug)]
pub struct Valid8(pub(super) [i32; 8]);

/// Lane mask of a packet of 16 (64-byte aligned, as `rtcIntersect16` requires).
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug)]
pub struct Valid16(pub(super) [i32; 16]);

macro_rules! valid_mask {
    ($ty:ident, $w:expr) => {
        impl $ty {
            /// The mask with lane `l` active where `active[l]`.
            #[inline(always)]
            pub fn from_active(active: &[bool; $w]) -> Self {
                Self(std::array::from_fn(|l| -i32::from(active[l])))
            }

            /// The first `n` lanes active.
            #[inline(always)]
            pub fn first(n: usize) -> Self {
                Self(std::array::from_fn(|l| -i32::from(l < n)))
            }

            /// Whether no lane is active.
            #[inline(always)]
            pub fn is_empty(&self) -> bool {
                self.0.iter().all(|&v| v == 0)
            }
        }
    };
}
valid_mask!(Valid8, 8);
valid_mask!(Valid16, 16);

/// Stores a ray in lane `$l` of an `RTCRay8/16`.
macro_rules! set_lane {
    ($p:expr, $l:expr, $o:expr, $d:expr, $tnear:expr, $tfar:expr) => {{
        let (p, l, o, d) = (&mut $p, $l, $o, $d);
        (p.org_x[l], p.org_y[l], p.org_z[l]) = (o.x, o.y, o.z);
        (p.dir_x[l], p.dir_y[l], p.dir_z[l]) = (d.x, d.y, d.z);
        (p.tnear[l], p.tfar[l]) = ($tnear, $tfar);
        p.time[l] = 0.0;
        p.mask[l] = u32::MAX;
        p.id[l] = l as u32;
        p.flags[l] = 0;
    }};
}

/// Stores every lane's ray of an `RTCRay8/16` from arrays of lanes, the empty ray where `$on`
/// is false ([`set_lane`]'s fields, with selects in place of the lane index).
macro_rules! set_lanes {
    ($p:expr, $o:expr, $d:expr, $t:expr, $on:expr) => {{
        let (p, o, d, (tnear, tfar), on) = (&mut $p, $o, $d, $t, $on);
        for l in 0..on.len() {
            let pick = |v: f32, empty: f32| if on[l] { v } else { empty };
            (p.org_x[l], p.org_y[l]) = (pick(o[0][l], 0.0), pick(o[1][l], 0.0));
            p.org_z[l] = pick(o[2][l], 0.0);
            (p.dir_x[l], p.dir_y[l]) = (pick(d[0][l], 0.0), pick(d[1][l], 0.0));
            p.dir_z[l] = pick(d[2][l], 1.0);
            (p.tnear[l], p.tfar[l]) = (pick(tnear[l], 1.0), pick(tfar[l], 0.0));
            p.time[l] = 0.0;
            p.mask[l] = u32::MAX;
            p.id[l] = l as u32;
            p.flags[l] = 0;
        }
    }};
}

macro_rules! packets {
    ($rayhit:ident, $ray:ident, $sys_rayhit:ident, $sys_ray:ident, $w:expr) => {
        /// A packet of rays and their closest hits for Embree's packet intersection.
        #[derive(Clone, Copy)]
        pub struct $rayhit(pub(super) sys::$sys_rayhit);

        impl Default for $rayhit {
            fn default() -> Self {
                let mut p = sys::$sys_rayhit::default();
                p.hit.geomID = [sys::LUMIERE_RTC_INVALID_GEOMETRY_ID; $w];
                p.hit.primID = [sys::LUMIERE_RTC_INVALID_GEOMETRY_ID; $w];
                p.hit.instID[0] = [sys::LUMIERE_RTC_INVALID_GEOMETRY_ID; $w];
                Self(p)
            }
        }

        impl $rayhit {
            /// Lane `l`'s ray `o + t d`, `t` in `[tnear, tfar]`, and no hit yet.
            #[inline(always)]
            pub fn set_ray(&mut self, l: usize, o: Vec3, d: Vec3, tnear: f32, tfar: f32) {
                set_lane!(self.0.ray, l, o, d, tnear, tfar);
                self.0.hit.geomID[l] = sys::LUMIERE_RTC_INVALID_GEOMETRY_ID;
                self.0.hit.primID[l] = sys::LUMIERE_RTC_INVALID_GEOMETRY_ID;
                self.0.hit.instID[0][l] = sys::LUMIERE_RTC_INVALID_GEOMETRY_ID;
            }

            /// Every lane's ray from arrays of lanes, in one loop with no branch: lane `l` gets
            /// `o`, `d`, `tnear`, `tfar` at `l` where `on[l]`, else the empty ray (o = 0, d = +z,
            /// t in [1, 0]), which Embree accepts and misses.
            #[inline(always)]
            pub fn set_rays(
                &mut self,
                o: &[[f32; $w]; 3],
                d: &[[f32; $w]; 3],
                t: (&[f32; $w], &[f32; $w]),
                on: &[bool; $w],
            ) {
                set_lanes!(self.0.ray, o, d, t, on);
            }

            /// Lane `l`'s closest hit after the query, with Embree's ids (`None` for a miss or
            /// an inactive lane).
            #[inline(always)]
            pub fn hit(&self, l: usize) -> Option<Hit> {
                let (r, h) = (&self.0.ray, &self.0.hit);
                (h.geomID[l] != sys::LUMIERE_RTC_INVALID_GEOMETRY_ID).then(|| Hit {
                    t: r.tfar[l],
                    u: h.u[l],
                    v: h.v[l],
                    geom_id: h.geomID[l],
                    prim_id: h.primID[l],
                    inst_id: h.instID[0][l],
                    ng: Vec3::new(h.Ng_x[l], h.Ng_y[l], h.Ng_z[l]),
                })
            }
        }

        /// A packet of rays for Embree's packet occlusion query.
        #[derive(Clone, Copy)]
        pub struct $ray(pub(super) sys::$sys_ray);

        impl Default for $ray {
            fn default() -> Self {
                Self(sys::$sys_ray::default())
            }
        }

        impl $ray {
            /// Lane `l`'s ray `o + t d`, `t` in `[tnear, tfar]`.
            #[inline(always)]
            pub fn set_ray(&mut self, l: usize, o: Vec3, d: Vec3, tnear: f32, tfar: f32) {
                set_lane!(self.0, l, o, d, tnear, tfar);
            }

            /// Every lane's ray from arrays of lanes, in one loop with no branch: lane `l` gets
            /// `o`, `d`, `tnear`, `tfar` at `l` where `on[l]`, else the empty ray (o = 0, d = +z,
            /// t in [1, 0]), which Embree accepts and misses.
            #[inline(always)]
            pub fn set_rays(
                &mut self,
                o: &[[f32; $w]; 3],
                d: &[[f32; $w]; 3],
                t: (&[f32; $w], &[f32; $w]),
                on: &[bool; $w],
            ) {
                set_lanes!(self.0, o, d, t, on);
            }

            /// Whether lane `l` was occluded (Embree sets its `tfar` to -∞); false for an
            /// inactive lane whose `tfar` was not -∞ before the query.
            #[inline(always)]
            pub fn occluded(&self, l: usize) -> bool {
                self.0.tfar[l] == f32::NEG_INFINITY
            }
        }
    };
}
packets!(RayHitPacket8, RayPacket8, RTCRayHit8, RTCRay8, 8);
packets!(RayHitPacket16, RayPacket16, RTCRayHit16, RTCRay16, 16);
