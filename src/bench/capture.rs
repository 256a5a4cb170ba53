//! A [`Tracer`] that records every query the renderer makes before passing it on, so that a bench
//! can replay exactly the renderer's rays against the bare tracer (`benches/limit.rs`,
//! `lumiere render --floor`). It records each query as the renderer issued it: a single ray, or a
//! batch (a packet of camera rays, of shadow rays, ...) with its coherence hint, and passes
//! batches on as batches, so the render under recording traces in the same packet forms as
//! without it. Closest-hit queries from the camera position are camera rays; other closest-hit
//! queries are bounce (direction-sampling) rays; occlusion queries are shadow rays. Recording
//! takes a lock per query: capture once, untimed, then time the replay.

use crate::accel::{HitLanes, RayLanes, Tracer};
use crate::geometry::{Hit, Ray};
use glam::Vec3;
use std::sync::Mutex;

/// The rays one render traced, by kind, in the order the (single-threaded) render issued them.
#[derive(Clone, Debug, Default)]
pub struct CapturedRays {
    pub camera: Vec<Ray>,
    pub bounce: Vec<Ray>,
    pub shadow: Vec<Ray>,
}

impl CapturedRays {
    pub fn len(&self) -> usize {
        self.camera.len() + self.bounce.len() + self.shadow.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One query as the renderer issued it: `len` rays of [`Queries::rays`] from `start`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Query {
    pub start: usize,
    pub len: usize,
    /// Occlusion (any hit) rather than closest hit.
    pub occlusion: bool,
    /// A batch query (`*_batch`) rather than one ray.
    pub batch: bool,
    /// The batch's coherence hint.
    pub coherent: bool,
    /// For a packet query (`*_packet8`, `*_packet16`): its width W (the query's `len`, every
    /// lane's ray kept) and which lanes were active; `None` for a single ray or a batch.
    pub packet: Option<(usize, u16)>,
}

/// Every query of a render, in issue order (per thread; the threads' queries interleave).
#[derive(Clone, Debug, Default)]
pub struct Queries {
    pub rays: Vec<Ray>,
    pub queries: Vec<Query>,
}

impl Queries {
    /// The rays of query `q`.
    pub fn rays_of(&self, q: &Query) -> &[Ray] {
        &self.rays[q.start..q.start + q.len]
    }

    /// The rays the queries trace: every ray of a single or batch query, the active lanes of a
    /// packet.
    pub fn traced(&self) -> usize {
        self.queries
            .iter()
            .map(|q| q.packet.map_or(q.len, |(_, m)| m.count_ones() as usize))
            .sum()
    }

    /// The rays by kind (closest-hit rays from `eye` are camera rays), in issue order.
    pub fn by_kind(&self, eye: Vec3) -> CapturedRays {
        let mut c = CapturedRays::default();
        for q in &self.queries {
            let mask = q.packet.map_or(u16::MAX, |(_, m)| m);
            let lanes = self.rays_of(q).iter().enumerate();
            for (_, r) in lanes.filter(|(l, _)| q.packet.is_none() || mask >> l & 1 == 1) {
                if q.occlusion {
                    c.shadow.push(*r);
                } else if r.o == eye {
                    c.camera.push(*r);
                } else {
                    c.bounce.push(*r);
                }
            }
        }
        c
    }

    fn push(&mut self, rays: &[Ray], occlusion: bool, batch: bool, coherent: bool) {
        self.queries.push(Query {
            start: self.rays.len(),
            len: rays.len(),
            occlusion,
            batch,
            coherent,
            packet: None,
        });
        self.rays.extend_from_slice(rays);
    }

    fn push_packet<const W: usize>(
        &mut self,
        rays: &RayLanes<W>,
        active: &[bool; W],
        occlusion: bool,
        coherent: bool,
    ) {
        let mask = active
            .iter()
            .enumerate()
            .fold(0u16, |m, (l, &on)| m | (u16::from(on) << l));
        self.queries.push(Query {
            start: self.rays.len(),
            len: W,
            occlusion,
            batch: true,
            coherent,
            packet: Some((W, mask)),
        });
        self.rays.extend((0..W).map(|l| rays.get(l)));
    }

    /// The rays of packet query `q` as lanes, and its active lanes.
    pub fn packet_of<const W: usize>(&self, q: &Query) -> (RayLanes<W>, [bool; W]) {
        let mut lanes = RayLanes::<W>::default();
        let mut active = [false; W];
        let mask = q.packet.map_or(0, |(_, m)| m);
        for (l, r) in self.rays_of(q).iter().enumerate().take(W) {
            lanes.set(l, r);
            active[l] = mask >> l & 1 == 1;
        }
        (lanes, active)
    }
}

/// Wraps a tracer and records its queries.
pub struct RecordingTracer<'a> {
    inner: &'a dyn Tracer,
    eye: Vec3,
    queries: Mutex<Queries>,
}

impl<'a> RecordingTracer<'a> {
    /// Records queries to `inner`; closest-hit rays starting exactly at `eye` count as camera rays.
    pub fn new(inner: &'a dyn Tracer, eye: Vec3) -> Self {
        Self {
            inner,
            eye,
            queries: Mutex::new(Queries::default()),
        }
    }

    /// The rays recorded, by kind.
    pub fn into_rays(self) -> CapturedRays {
        let eye = self.eye;
        self.into_queries().by_kind(eye)
    }

    /// The queries recorded, as they were issued.
    pub fn into_queries(self) -> Queries {
        self.queries.into_inner().unwrap_or_else(|e| e.into_inner())
    }

    fn record(&self, rays: &[Ray], occlusion: bool, batch: bool, coherent: bool) {
        let mut g = self.queries.lock().unwrap_or_else(|e| e.into_inner());
        g.push(rays, occlusion, batch, coherent);
    }

    fn record_packet<const W: usize>(
        &self,
        rays: &RayLanes<W>,
        active: &[bool; W],
        occlusion: bool,
        coherent: bool,
    ) {
        let mut g = self.queries.lock().unwrap_or_else(|e| e.into_inner());
        g.push_packet(rays, active, occlusion, coherent);
    }
}

impl Tracer for RecordingTracer<'_> {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.record(std::slice::from_ref(ray), false, false, false);
        self.inner.intersect(ray)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.record(std::slice::from_ref(ray), true, false, false);
        self.inner.occluded(ray)
    }

    fn intersect_batch(&self, rays: &[Ray], hits: &mut [Option<Hit>], coherent: bool) {
        self.record(rays, false, true, coherent);
        self.inner.intersect_batch(rays, hits, coherent);
    }

    fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool], coherent: bool) {
        self.record(rays, true, true, coherent);
        self.inner.occluded_batch(rays, occluded, coherent);
    }

    fn intersect_packet8(
        &self,
        rays: &RayLanes<8>,
        active: &[bool; 8],
        hits: &mut HitLanes<8>,
        coherent: bool,
    ) {
        self.record_packet(rays, active, false, coherent);
        self.inner.intersect_packet8(rays, active, hits, coherent);
    }

    fn intersect_packet16(
        &self,
        rays: &RayLanes<16>,
        active: &[bool; 16],
        hits: &mut HitLanes<16>,
        coherent: bool,
    ) {
        self.record_packet(rays, active, false, coherent);
        self.inner.intersect_packet16(rays, active, hits, coherent);
    }

    fn occluded_packet8(
        &self,
        rays: &RayLanes<8>,
        active: &[bool; 8],
        occluded: &mut [bool; 8],
        coherent: bool,
    ) {
        self.record_packet(rays, active, true, coherent);
        self.inner
            .occluded_packet8(rays, active, occluded, coherent);
    }

    fn occluded_packet16(
        &self,
        rays: &RayLanes<16>,
        active: &[bool; 16],
        occluded: &mut [bool; 16],
        coherent: bool,
    ) {
        self.record_packet(rays, active, true, coherent);
        self.inner
            .occluded_packet16(rays, active, occluded, coherent);
    }

    fn name(&self) -> String {
        format!("recording {}", self.inner.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Nothing;
    impl Tracer for Nothing {
        fn intersect(&self, _: &Ray) -> Option<Hit> {
            None
        }
        fn occluded(&self, _: &Ray) -> bool {
            true
        }
        fn name(&self) -> String {
            "nothing".into()
        }
    }

    #[test]
    fn sorts_queries_by_kind_and_passes_answers_on() {
        let eye = Vec3::new(1.0, 2.0, 3.0);
        let t = RecordingTracer::new(&Nothing, eye);
        let cam = Ray::new(eye, Vec3::Z);
        let other = Ray::new(Vec3::ZERO, Vec3::X);
        assert!(t.intersect(&cam).is_none());
        assert!(t.intersect(&other).is_none());
        assert!(t.occluded(&other));
        let mut hits = [None; 2];
        t.intersect_batch(&[other, other], &mut hits, false);
        let mut occ = [false; 3];
        t.occluded_batch(&[other, cam, other], &mut occ, true);
        assert_eq!(occ, [true; 3], "the inner tracer's answers");
        let r = t.into_rays();
        assert_eq!((r.camera.len(), r.bounce.len(), r.shadow.len()), (1, 3, 4));
        assert_eq!(r.camera[0], cam);
        assert_eq!(r.len(), 8);
    }

    #[test]
    fn keeps_each_query_with_its_form() {
        let t = RecordingTracer::new(&Nothing, Vec3::ZERO);
        let a = Ray::new(Vec3::ONE, Vec3::X);
        let b = Ray::new(Vec3::ONE, Vec3::Y);
        t.occluded(&a);
        t.intersect_batch(&[a, b, a], &mut [None; 3], true);
        t.occluded_batch(&[b], &mut [false], false);
        let q = t.into_queries();
        let forms: Vec<_> = q
            .queries
            .iter()
            .map(|q| (q.len, q.occlusion, q.batch, q.coherent))
            .collect();
        assert_eq!(
            forms,
            [
                (1, true, false, false),
                (3, false, true, true),
                (1, true, true, false)
            ]
        );
        assert_eq!(q.rays_of(&q.queries[1]), &[a, b, a]);
        assert_eq!((q.rays.len(), q.traced()), (5, 5));
    }

    #[test]
    fn keeps_packets_with_every_lane_and_their_mask() {
        let t = RecordingTracer::new(&Nothing, Vec3::ZERO);
        let mut rays = RayLanes::<8>::default();
        for l in 0..8 {
            rays.set(l, &Ray::new(Vec3::splat(l as f32), Vec3::Z));
        }
        let active = [true, false, true, true, false, false, false, true];
        let mut hits = HitLanes::<8>::default();
        t.intersect_packet8(&rays, &active, &mut hits, true);
        let mut occ = [false; 8];
        t.occluded_packet8(&rays, &active, &mut occ, false);
        assert_eq!(occ, active, "the inner tracer answers the active lanes");
        let q = t.into_queries();
        assert_eq!((q.queries.len(), q.rays.len(), q.traced()), (2, 16, 8));
        let (back, mask) = q.packet_of::<8>(&q.queries[0]);
        assert_eq!(mask, active);
        assert!((0..8).all(|l| back.get(l) == rays.get(l)));
        assert_eq!(q.queries[0].packet, Some((8, 0b1000_1101)));
        assert!(q.queries[0].coherent && !q.queries[1].coherent);
        // By kind, only the active lanes count: lane 0 starts at the eye (a camera ray), lanes
        // 2, 3 and 7 are bounce rays, and the occlusion packet's 4 active lanes shadow rays.
        let k = q.by_kind(Vec3::ZERO);
        assert_eq!((k.camera.len(), k.bounce.len(), k.shadow.len()), (1, 3, 4));
    }
}
