//! Where the light-sample estimators send V(p, y). The direct integral's light samples are linear
//! in visibility: each adds its weight when its segment is unoccluded and nothing otherwise, and
//! nothing else in the path depends on the answer. So the occlusion ray can be traced at once
//! ([`TraceNow`], one query per sample) or queued with the radiance it would add and traced later
//! with the other samples of the same tile ([`ShadowQueue`], Embree packets), as pbrt-v4's
//! wavefront integrator defers its shadow rays (pbrt-v4 §15.2). Both give the same estimate.
//!
//! The queue also holds work that is cheaper across paths than one path at a time: light samples
//! of the area and MIS estimators, resolved in lanes at the flush (`area_lanes`, `mis_lanes`),
//! and MIS's own BSDF samples, whose rays are traced in packets there too and whose emitter hits
//! add to the path's radiance like an unoccluded shadow ray's value.

use super::area_lanes::{self, Deferred, Queued};
use super::connect::{shadow_ray, LightPoint};
use super::mean_radiance;
use super::mis_lanes::{self, BsdfDeferred, MisDeferred};
use crate::accel::Tracer;
use crate::geometry::Ray;
use crate::integrator::{Context, Stats, Surface};
use crate::simd::Isa;
use glam::{DVec3, Vec3};

/// Receives occlusion tests: `value` counts towards the estimate if `ray` is unoccluded.
pub trait ShadowSink {
    fn push(&mut self, ray: Ray, value: Vec3);

    /// The instruction set of the lane kernels that fill this sink (the widest this CPU has,
    /// unless the sink was told otherwise).
    fn isa(&self) -> Isa {
        Isa::detect()
    }

    /// Where light samples can wait to be resolved with other paths' samples when the sink is
    /// flushed, and the path they add to; `None` (the default) where they are resolved at once.
    fn deferred(&mut self) -> Option<(&mut Deferred, u32)> {
        None
    }

    /// The same for the light samples of MIS.
    fn deferred_mis(&mut self) -> Option<(&mut MisDeferred, u32)> {
        None
    }

    /// The same for the BSDF samples of MIS (whose rays need the closest hit, not occlusion).
    fn deferred_bsdf(&mut self) -> Option<(&mut BsdfDeferred, u32)> {
        None
    }
}

/// The occlusion tests of one shading point: each light sample's weight w is scaled to the
/// radiance it adds to the path, β · (1/N) w, and handed with its shadow ray to the sink.
pub struct Occlusion<'a, S: ShadowSink> {
    pub sink: &'a mut S,
    /// Path throughput up to the shading point.
    pub beta: Vec3,
    /// N, the samples of the estimator (the mean's divisor).
    pub n: u32,
}

impl<'a, S: ShadowSink> Occlusion<'a, S> {
    pub fn new(sink: &'a mut S, beta: Vec3, n: u32) -> Self {
        Self { sink, beta, n }
    }

    /// V(p, y) for the light point `light` seen from `s`, with the sample's weight `w` (f64, as
    /// [`super::geometry_weight`] gives it).
    #[inline(always)]
    pub fn test(&mut self, s: &Surface, light: &LightPoint, w: DVec3, stats: &mut Stats) {
        stats.shadow_rays += 1;
        let value = self.beta * mean_radiance(w, self.n);
        self.sink.push(shadow_ray(s, light), value);
    }
}

/// Traces every occlusion ray when it is pushed and sums what is unoccluded.
pub struct TraceNow<'a> {
    pub tracer: &'a dyn Tracer,
    pub sum: Vec3,
}

impl<'a> TraceNow<'a> {
    pub fn new(tracer: &'a dyn Tracer) -> Self {
        Self {
            tracer,
            sum: Vec3::ZERO,
        }
    }
}

impl ShadowSink for TraceNow<'_> {
    #[inline]
    fn push(&mut self, ray: Ray, value: Vec3) {
        if !self.tracer.occluded(&ray) {
            self.sum += value;
        }
    }
}

/// Occlusion rays of many paths, traced together by [`ShadowQueue::flush`]: each entry adds its
/// value to the radiance of the path (`slot`) that queued it when its ray is unoccluded.
#[derive(Default)]
pub struct ShadowQueue {
    queued: Queued,
    occluded: Vec<bool>,
    /// The path whose tests are being pushed.
    pub slot: u32,
    /// The instruction set of the kernels that queue the tests.
    pub isa: Isa,
    /// Light samples waiting for the flush.
    deferred: Deferred,
    deferred_mis: MisDeferred,
    deferred_bsdf: BsdfDeferred,
}

impl ShadowSink for ShadowQueue {
    #[inline]
    fn push(&mut self, ray: Ray, value: Vec3) {
        self.queued.push(ray, value, self.slot);
    }

    fn isa(&self) -> Isa {
        self.isa
    }

    fn deferred(&mut self) -> Option<(&mut Deferred, u32)> {
        Some((&mut self.deferred, self.slot))
    }

    fn deferred_mis(&mut self) -> Option<(&mut MisDeferred, u32)> {
        Some((&mut self.deferred_mis, self.slot))
    }

    fn deferred_bsdf(&mut self) -> Option<(&mut BsdfDeferred, u32)> {
        Some((&mut self.deferred_bsdf, self.slot))
    }
}

impl ShadowQueue {
    pub fn len(&self) -> usize {
        self.queued.rays.len()
    }

    pub fn is_empty(&self) -> bool {
        self.queued.rays.is_empty()
    }

    /// Resolves the deferred light samples (counting them in `stats`) and the deferred BSDF
    /// samples (adding what they reach to `radiance[slot]`), traces every queued occlusion ray in
    /// packets, adds each unoccluded value to `radiance[slot]`, and empties the queue (keeping
    /// its storage).
    pub fn flush(&mut self, ctx: &Context, stats: &mut Stats, radiance: &mut [Vec3]) {
        self.resolve_deferred(ctx, stats, radiance);
        if self.queued.rays.is_empty() {
            return;
        }
        let tracer = ctx.tracer;
        self.occluded.clear();
        let q = &self.queued;
        self.occluded.resize(q.rays.len(), false);
        tracer.occluded_batch(&q.rays, &mut self.occluded, true);
        for ((&blocked, &value), &slot) in self.occluded.iter().zip(&q.values).zip(&q.slots) {
            if !blocked {
                radiance[slot as usize] += value;
            }
        }
        self.queued.clear();
    }

    /// [`ShadowQueue::flush`]'s first part: resolves the deferred light samples (their
    /// occlusion tests join the queue) and the deferred BSDF samples (adding what they reach to
    /// `radiance[slot]`), leaving the queued occlusion rays untraced.
    pub fn resolve_deferred(&mut self, ctx: &Context, stats: &mut Stats, radiance: &mut [Vec3]) {
        let out = &mut self.queued;
        if !self.deferred.is_empty() {
            area_lanes::resolve(self.isa, ctx, &mut self.deferred, stats, out);
        }
        if !self.deferred_mis.is_empty() {
            mis_lanes::resolve(self.isa, ctx, &mut self.deferred_mis, stats, out);
        }
        if !self.deferred_bsdf.is_empty() {
            mis_lanes::resolve_bsdf(self.isa, ctx, &mut self.deferred_bsdf, stats, radiance);
        }
    }

    /// Hands each queued occlusion test (its ray, the radiance it adds when unoccluded and its
    /// path) to `f`, in queue order, and empties the queue (keeping its storage).
    pub fn drain(&mut self, mut f: impl FnMut(&Ray, Vec3, u32)) {
        let q = &self.queued;
        for ((ray, &value), &slot) in q.rays.iter().zip(&q.values).zip(&q.slots) {
            f(ray, value, slot);
        }
        self.queued.clear();
    }
}
