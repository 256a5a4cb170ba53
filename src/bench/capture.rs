//! A [`Tracer`] that records every query the renderer makes before passing it on, so a bench can
//! replay exactly the renderer's rays against bare Embree (`benches/limit.rs`). Closest-hit
//! queries from the camera position are camera rays; other closest-hit queries are bounce
//! (direction-sampling) rays; occlusion queries are shadow rays. Recording takes a lock per ray:
//! capture once, untimed, then time the replay.

use crate::accel::Tracer;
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

/// Wraps a tracer and records its queries.
pub struct RecordingTracer<'a> {
    inner: &'a dyn Tracer,
    eye: Vec3,
    rays: Mutex<CapturedRays>,
}

impl<'a> RecordingTracer<'a> {
    /// Records queries to `inner`; closest-hit rays starting exactly at `eye` count as camera rays.
    pub fn new(inner: &'a dyn Tracer, eye: Vec3) -> Self {
        Self {
            inner,
            eye,
            rays: Mutex::new(CapturedRays::default()),
        }
    }

    /// The rays recorded so far.
    pub fn into_rays(self) -> CapturedRays {
        self.rays.into_inner().unwrap_or_else(|e| e.into_inner())
    }

    fn record(&self, f: impl FnOnce(&mut CapturedRays)) {
        let mut g = self.rays.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut g);
    }
}

impl Tracer for RecordingTracer<'_> {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.record(|c| {
            if ray.o == self.eye {
                c.camera.push(*ray)
            } else {
                c.bounce.push(*ray)
            }
        });
        self.inner.intersect(ray)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.record(|c| c.shadow.push(*ray));
        self.inner.occluded(ray)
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
        let r = t.into_rays();
        assert_eq!((r.camera.len(), r.bounce.len(), r.shadow.len()), (1, 3, 1));
        assert_eq!(r.camera[0], cam);
        assert_eq!(r.len(), 5);
    }
}
