//! Path tracing with next-event estimation (Kajiya 1986; Veach 1997 ch. 10): a camera path
//! bounces by sampling the BSDF, and at every vertex the chosen direct-light estimator adds
//! the light that reaches it straight from the emitters. Emission is counted where the camera
//! ray hits an emitter; emitters reached by a continuation ray are not counted again, since the
//! direct estimate at the previous vertex already holds them (the `mis` estimator weighs its
//! own BSDF samples). Instead of the lecture's N^k ray tree, one path per camera sample.
//! Russian roulette after [`RR_START_DEPTH`] bounces keeps the estimator unbiased: a path
//! survives with probability q = min(1, max channel of the throughput) and is reweighted by 1/q.

use super::bounce::Bounce;
use super::direct::connect::spawn_origin;
use super::direct::mis_terms;
use super::direct::shadow::{Occlusion, ShadowSink, TraceNow};
use super::{direct, Bsdf, BsdfSample, Context, Stats, Surface};
use crate::geometry::{Hit, Ray};
use crate::sampling::{Pending2d, SampleStream};
use glam::{Vec2, Vec3};

/// Bounces before Russian roulette may end a path: early vertices carry most of the light.
pub const RR_START_DEPTH: u32 = 3;

/// Radiance along `ray` with paths of at most `settings.max_depth` reflections
/// (1 = direct light only).
pub fn li(ctx: &Context, ray: &Ray, stream: &mut SampleStream, stats: &mut Stats) -> Vec3 {
    let hit = ctx.tracer.intersect(ray);
    li_from_hit(ctx, ray, hit, stream, stats)
}

/// [`li`] for a camera ray already traced: `hit` is the closest hit of `ray`. Every ray is traced
/// at once, one at a time; the render loop runs the same [`Path::step`] over a tile's paths
/// together instead.
pub fn li_from_hit(
    ctx: &Context,
    ray: &Ray,
    hit: Option<Hit>,
    stream: &mut SampleStream,
    stats: &mut Stats,
) -> Vec3 {
    let mut path = Path::default();
    let mut now = TraceNow::new(ctx.tracer);
    let (mut ray, mut hit) = (*ray, hit);
    loop {
        let surface = hit.map(|h| Surface::new(ctx.scene, &ray, &h));
        let Some(next) = path.step(ctx, &ray, surface, stream, stats, &mut now) else {
            break;
        };
        hit = ctx.tracer.intersect(&next);
        ray = next;
    }
    path.l + now.sum
}

/// A camera path being traced: the radiance gathered so far (without the occlusion tests still
/// queued in a sink), the throughput β of its current vertex and that vertex's depth.
#[derive(Clone, Copy, Debug)]
pub struct Path {
    pub l: Vec3,
    pub beta: Vec3,
    pub depth: u32,
    /// Set when the ray that reaches the current vertex doubles as the MIS estimator's BSDF
    /// sample at the previous one: that vertex's position and the sample's density.
    mis_bsdf: Option<(Vec3, f32)>,
}

impl Default for Path {
    fn default() -> Self {
        Self {
            l: Vec3::ZERO,
            beta: Vec3::ONE,
            depth: 0,
            mis_bsdf: None,
        }
    }
}

impl Path {
    /// Shades the vertex where `ray` (the camera ray at depth 0, then the previous continuation)
    /// ended, `surface` ([`Surface::new`] of its hit; `None` for a miss), and continues the path:
    /// [`Path::shade`], the BSDF sample, [`Path::bounce`]. Returns the continuation ray, or
    /// `None` when the path ends here.
    #[inline]
    pub fn step<S: ShadowSink>(
        &mut self,
        ctx: &Context,
        ray: &Ray,
        surface: Option<Surface>,
        stream: &mut SampleStream,
        stats: &mut Stats,
        sink: &mut S,
    ) -> Option<Ray> {
        let (mut b, u) = self.shade(ctx, ray, surface, stream, stats, sink)?;
        b.u = u.resolve();
        let bs = b.bsdf.sample(b.s.wo, b.u, ctx.settings.onb);
        self.bounce(ctx, &b, bs, stream, stats)
    }

    /// The vertex's part of [`Path::step`]: emission seen by the camera, the direct-light
    /// estimate (its occlusion tests, scaled by β, go to `sink`) and, below the depth limit, the
    /// bounce and the request for its BSDF sample's numbers, which the caller resolves into the
    /// bounce's `u` (alone, or with other paths' in lanes). `None` when the path ends here.
    pub fn shade<S: ShadowSink>(
        &mut self,
        ctx: &Context,
        ray: &Ray,
        surface: Option<Surface>,
        stream: &mut SampleStream,
        stats: &mut Stats,
        sink: &mut S,
    ) -> Option<(Bounce, Pending2d)> {
        let depth = self.depth;
        if depth == 0 {
            stats.camera_rays += 1;
        }
        let Some(s) = surface else {
            if depth == 0 {
                stats.camera_misses += 1;
            }
            return None;
        };
        if depth == 0 {
            self.l += s.le(ctx.scene);
        } else if let Some((p, pdf)) = self.mis_bsdf.take() {
            // MIS's BSDF strategy at the previous vertex: β already holds f |cos θ| / pdf.
            if let Some(index) = ctx.scene.emitter_index_at(s.inst, s.prim) {
                let e = &ctx.scene.emitters[index];
                if e.n.dot(ray.d) < 0.0 {
                    let n = ctx.settings.samples;
                    let w = mis_terms::bsdf_weight(ctx, p, pdf, n, index, s.p);
                    self.l += self.beta * e.le * (w / n as f32);
                }
            }
        }
        let max_depth = ctx.settings.max_depth;
        if depth >= max_depth {
            return None;
        }
        let bsdf = Bsdf::at(ctx.scene, &s);
        if bsdf.is_black() {
            stats.skipped_shading_points += 1;
            stats.paths_ended_black += 1;
            return None;
        }
        // With MIS, the continuation below is also the estimator's first BSDF sample when a next
        // vertex will follow and the estimator runs at all (it says whether it did).
        let mut vis = Occlusion::new(sink, self.beta, ctx.settings.samples);
        let (ld, share) = direct::estimate_with(
            ctx,
            &s,
            &bsdf,
            stream,
            stats,
            &mut vis,
            depth + 1 < max_depth,
        );
        self.l += ld;
        if depth + 1 == max_depth {
            return None;
        }
        let u = stream.get_2d_later();
        let b = Bounce {
            s,
            bsdf,
            u: Vec2::ZERO,
            share,
        };
        Some((b, u))
    }

    /// The rest of [`Path::step`] with `bs`, the BSDF sample drawn from `b.u` (`None` if there is
    /// none): the throughput, Russian roulette and the continuation ray.
    #[inline]
    pub fn bounce(
        &mut self,
        ctx: &Context,
        b: &Bounce,
        bs: Option<BsdfSample>,
        stream: &mut SampleStream,
        stats: &mut Stats,
    ) -> Option<Ray> {
        let s = &b.s;
        let Some(bs) = bs else {
            stats.paths_ended_zero_throughput += 1;
            return None;
        };
        let cos = bs.wi.dot(s.ns);
        if bs.wi.dot(s.ng) <= 0.0 || cos <= 0.0 || bs.f == Vec3::ZERO {
            stats.paths_ended_zero_throughput += 1;
            return None;
        }
        self.beta *= bs.f * (cos / bs.pdf);
        if self.depth + 1 >= RR_START_DEPTH && ctx.settings.russian_roulette {
            let q = self.beta.max_element().min(1.0);
            if stream.get_1d() >= q {
                stats.paths_ended_roulette += 1;
                return None;
            }
            self.beta /= q;
        }
        stats.bounce_rays += 1;
        self.depth += 1;
        if b.share {
            self.mis_bsdf = Some((s.p, bs.pdf));
        }
        Some(Ray::new(spawn_origin(s), bs.wi))
    }
}
