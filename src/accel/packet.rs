//! Packet queries: W rays at a time in structure-of-arrays lanes, the form a path loop over W
//! paths keeps its rays in (Embree's `rtcIntersect8/16` and `rtcOccluded8/16` read the same
//! layout). [`RayLanes`] holds the rays, [`HitLanes`] the closest hits, an array of `bool` says
//! which lanes are active. [`Tracer`] answers packets of 8 and 16; a backend that has no packet
//! traversal (the pure-Rust BVHs) answers them lane by lane through its one-ray queries, Embree
//! hands them to its packet kernels. [`PacketQuery`] picks the call for a width known at compile
//! time (1, 8 or 16), so a path loop generic over its width calls one name.

#![forbid(unsafe_code)]

use super::Tracer;
use crate::geometry::{Hit, Ray};
use glam::Vec3;

/// W rays, by component: origins and directions by axis, then the parameter ranges.
#[derive(Clone, Copy, Debug)]
pub struct RayLanes<const W: usize> {
    pub o: [[f32; W]; 3],
    pub d: [[f32; W]; 3],
    pub tnear: [f32; W],
    pub tfar: [f32; W],
}

impl<const W: usize> Default for RayLanes<W> {
    fn default() -> Self {
        Self {
            o: [[0.0; W]; 3],
            d: [[0.0; W]; 3],
            tnear: [0.0; W],
            tfar: [0.0; W],
        }
    }
}

impl<const W: usize> RayLanes<W> {
    /// Lane `l` as a ray.
    #[inline(always)]
    pub fn get(&self, l: usize) -> Ray {
        Ray {
            o: Vec3::new(self.o[0][l], self.o[1][l], self.o[2][l]),
            d: Vec3::new(self.d[0][l], self.d[1][l], self.d[2][l]),
            tnear: self.tnear[l],
            tfar: self.tfar[l],
        }
    }

    /// Stores `r` in lane `l`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, r: &Ray) {
        (self.o[0][l], self.o[1][l], self.o[2][l]) = (r.o.x, r.o.y, r.o.z);
        (self.d[0][l], self.d[1][l], self.d[2][l]) = (r.d.x, r.d.y, r.d.z);
        (self.tnear[l], self.tfar[l]) = (r.tnear, r.tfar);
    }
}

/// The closest hits of W rays, by component; `hit[l]` says whether lane `l` hit anything (its
/// other fields are then those of [`Hit`], `geom_id` 0 as every [`Tracer`] reports it).
#[derive(Clone, Copy, Debug)]
pub struct HitLanes<const W: usize> {
    pub hit: [bool; W],
    pub t: [f32; W],
    pub u: [f32; W],
    pub v: [f32; W],
    pub prim: [u32; W],
    pub inst: [u32; W],
    pub ng: [[f32; W]; 3],
}

impl<const W: usize> Default for HitLanes<W> {
    fn default() -> Self {
        Self {
            hit: [false; W],
            t: [0.0; W],
            u: [0.0; W],
            v: [0.0; W],
            prim: [0; W],
            inst: [0; W],
            ng: [[0.0; W]; 3],
        }
    }
}

impl<const W: usize> HitLanes<W> {
    /// Lane `l` as a hit (`None` for a miss).
    #[inline(always)]
    pub fn get(&self, l: usize) -> Option<Hit> {
        self.hit[l].then(|| Hit {
            t: self.t[l],
            u: self.u[l],
            v: self.v[l],
            geom_id: 0,
            prim_id: self.prim[l],
            inst_id: self.inst[l],
            ng: Vec3::new(self.ng[0][l], self.ng[1][l], self.ng[2][l]),
        })
    }

    /// Stores `h` in lane `l`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, h: Option<Hit>) {
        self.hit[l] = h.is_some();
        if let Some(h) = h {
            (self.t[l], self.u[l], self.v[l]) = (h.t, h.u, h.v);
            (self.prim[l], self.inst[l]) = (h.prim_id, h.inst_id);
            (self.ng[0][l], self.ng[1][l], self.ng[2][l]) = (h.ng.x, h.ng.y, h.ng.z);
        }
    }
}

/// The default packet queries: every active lane through [`Tracer::intersect`], inactive lanes
/// missing.
pub fn intersect_lanes<const W: usize>(
    tracer: &(impl Tracer + ?Sized),
    rays: &RayLanes<W>,
    active: &[bool; W],
    hits: &mut HitLanes<W>,
) {
    for (l, &on) in active.iter().enumerate() {
        let h = if on {
            tracer.intersect(&rays.get(l))
        } else {
            None
        };
        hits.set(l, h);
    }
}

/// Every active lane through [`Tracer::occluded`]; inactive lanes are not occluded.
pub fn occluded_lanes<const W: usize>(
    tracer: &(impl Tracer + ?Sized),
    rays: &RayLanes<W>,
    active: &[bool; W],
    occluded: &mut [bool; W],
) {
    for (l, (o, &on)) in occluded.iter_mut().zip(active).enumerate() {
        *o = on && tracer.occluded(&rays.get(l));
    }
}

/// The packet width W as a type, for [`PacketQuery`].
pub struct Width<const W: usize>;

/// The packet queries of width W: [`Tracer`]'s packets of 8 and 16, and one ray for W = 1.
pub trait PacketQuery<const W: usize> {
    /// Closest hits of the active lanes of `rays`; inactive lanes miss. `coherent` hints that the
    /// rays are similar (camera rays).
    fn intersect(
        tracer: &dyn Tracer,
        rays: &RayLanes<W>,
        active: &[bool; W],
        hits: &mut HitLanes<W>,
        coherent: bool,
    );

    /// Occlusion of the active lanes of `rays`; inactive lanes are not occluded.
    fn occluded(
        tracer: &dyn Tracer,
        rays: &RayLanes<W>,
        active: &[bool; W],
        occluded: &mut [bool; W],
        coherent: bool,
    );
}

impl PacketQuery<1> for Width<1> {
    #[inline(always)]
    fn intersect(
        tracer: &dyn Tracer,
        rays: &RayLanes<1>,
        active: &[bool; 1],
        hits: &mut HitLanes<1>,
        _coherent: bool,
    ) {
        intersect_lanes(tracer, rays, active, hits);
    }

    #[inline(always)]
    fn occluded(
        tracer: &dyn Tracer,
        rays: &RayLanes<1>,
        active: &[bool; 1],
        occluded: &mut [bool; 1],
        _coherent: bool,
    ) {
        occluded_lanes(tracer, rays, active, occluded);
    }
}

impl PacketQuery<8> for Width<8> {
    #[inline(always)]
    fn intersect(
        tracer: &dyn Tracer,
        rays: &RayLanes<8>,
        active: &[bool; 8],
        hits: &mut HitLanes<8>,
        coherent: bool,
    ) {
        match tracer.as_embree() {
            Some(e) => e.intersect_packet8_inline(rays, active, hits, coherent),
            None => tracer.intersect_packet8(rays, active, hits, coherent),
        }
    }

    #[inline(always)]
    fn occluded(
        tracer: &dyn Tracer,
        rays: &RayLanes<8>,
        active: &[bool; 8],
        occluded: &mut [bool; 8],
        coherent: bool,
    ) {
        match tracer.as_embree() {
            Some(e) => e.occluded_packet8_inline(rays, active, occluded, coherent),
            None => tracer.occluded_packet8(rays, active, occluded, coherent),
        }
    }
}

impl PacketQuery<16> for Width<16> {
    #[inline(always)]
    fn intersect(
        tracer: &dyn Tracer,
        rays: &RayLanes<16>,
        active: &[bool; 16],
        hits: &mut HitLanes<16>,
        coherent: bool,
    ) {
        match tracer.as_embree() {
            Some(e) => e.intersect_packet16_inline(rays, active, hits, coherent),
            None => tracer.intersect_packet16(rays, active, hits, coherent),
        }
    }

    #[inline(always)]
    fn occluded(
        tracer: &dyn Tracer,
        rays: &RayLanes<16>,
        active: &[bool; 16],
        occluded: &mut [bool; 16],
        coherent: bool,
    ) {
        match tracer.as_embree() {
            Some(e) => e.occluded_packet16_inline(rays, active, occluded, coherent),
            None => tracer.occluded_packet16(rays, active, occluded, coherent),
        }
    }
}
