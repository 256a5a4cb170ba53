//! The fused path loop: W camera samples traced from the camera ray to the film by one function
//! ([`trace_packet`]), generic over W (16 lanes under AVX-512, 8 under AVX2, 1 for the scalar
//! instruction set), as Mitsuba 3's LLVM megakernel and Embree's `pathtracer_ispc` run their
//! path loops: the packet's path state (β, L, the ray, the depth, the previous vertex's MIS terms,
//! the active mask) stays in local variables of that function from the camera ray to the film;
//! a lane whose path ended is masked, not compacted. Each bounce is one packet closest-hit query
//! ([`PacketQuery::intersect`], COHERENT for the camera rays of a pixel block, INCOHERENT after)
//! and packet occlusion queries of W rays for the light samples ([`LaneSink`]).
//!
//! For the light-sample estimators (area, solid angle, MIS) the vertex itself runs in lanes
//! ([`vertex::trace`]: emission, shading points, light samples and their occlusion packets,
//! MIS's BSDF strategy, the BSDF sample, roulette). The lecture's direction estimators (grid,
//! Fibonacci, uniform, cosine) run per lane the one-sample code of the staged loop
//! ([`Path::shade`], the BSDF sample, [`Path::bounce`]), their occlusion tests through
//! [`LaneSink`]. Either way each lane's random numbers are drawn from its own stream in the
//! same order as there, so the image equals the staged loop's up to float rounding (the
//! integration tests compare them).

// Loops over lane indices are the form these kernels are written in (one index into several
// arrays of lanes), the form LLVM vectorizes.
#![allow(clippy::needless_range_loop)]

mod bsdf;
mod light;
mod mis;
mod shading;
pub mod vertex;

use super::bounce::Bounce;
use super::direct::shadow::ShadowQueue;
use super::path::Path;
use super::{bsdf_lanes, surface, BsdfSample, Context, Stats, Surface};
use crate::accel::{HitLanes, PacketQuery, RayLanes, Width};
use crate::dataset::LayerTile;
use crate::film::FilmTile;
use crate::geometry::Ray;
use crate::sampling::{resolve_2d, Pending2d, SampleStream, Sampler};
use crate::scene::Camera;
use crate::simd::Isa;
use glam::{Vec2, Vec3};

/// The pixel block of one packet: 4 × 4 pixels for 16 lanes, 4 × 2 for 8, one pixel for 1.
pub const fn block(w: usize) -> (u32, u32) {
    match w {
        16 => (4, 4),
        8 => (4, 2),
        _ => (1, 1),
    }
}

/// The lanes the fused loop runs with under `isa`.
pub fn width(isa: Isa) -> usize {
    match isa {
        Isa::Avx512(_) => 16,
        Isa::Avx2(_) => 8,
        Isa::Scalar => 1,
    }
}

/// The camera samples of one packet: lane `k` < `n` is sample `sample` of pixel `(xs[k], ys[k])`.
pub struct Packet<const W: usize> {
    pub xs: [u32; W],
    pub ys: [u32; W],
    pub n: usize,
    pub sample: u32,
}

/// Renders the samples `samples(x, y)` of the pixels of `tile` with the fused loop of width W:
/// the tile in blocks of [`block`]`(W)` pixels, each block's samples in index order, a packet of
/// the block's pixels that take that sample at a time; each pixel receives its samples in index
/// order, as in the staged loop, so the film does not depend on the loop. With `layers`, each
/// camera sample's first hit is added to them at the camera vertex.
#[allow(clippy::too_many_arguments)]
pub fn render_tile<const W: usize>(
    isa: Isa,
    ctx: &Context,
    camera: &Camera,
    sampler: &Sampler,
    samples: &dyn Fn(u32, u32) -> std::ops::Range<u32>,
    tile: &mut FilmTile,
    mut layers: Option<&mut LayerTile>,
    stats: &mut Stats,
) where
    Width<W>: PacketQuery<W>,
{
    let (x0, y0, x1, y1) = tile.bounds();
    let (bw, bh) = block(W);
    let mut sink = LaneSink::<W>::new(isa, ctx);
    for by in (y0..y1).step_by(bh as usize) {
        for bx in (x0..x1).step_by(bw as usize) {
            let mut ranges: [(u32, u32, std::ops::Range<u32>); W] =
                std::array::from_fn(|_| (0, 0, 0..0));
            let mut m = 0;
            for y in by..(by + bh).min(y1) {
                for x in bx..(bx + bw).min(x1) {
                    ranges[m] = (x, y, samples(x, y));
                    m += 1;
                }
            }
            if let Some(l) = layers.as_deref_mut() {
                l.start_block::<W>(ctx, camera, &ranges[..m]);
            }
            let lo = ranges[..m].iter().map(|r| r.2.start).min().unwrap_or(0);
            let hi = ranges[..m].iter().map(|r| r.2.end).max().unwrap_or(0);
            let batch_of = |s| sampler.batch_of(s);
            for s in lo..hi {
                let mut p = Packet {
                    xs: [0; W],
                    ys: [0; W],
                    n: 0,
                    sample: s,
                };
                for (x, y, r) in &ranges[..m] {
                    if r.contains(&s) {
                        (p.xs[p.n], p.ys[p.n]) = (*x, *y);
                        p.n += 1;
                    }
                }
                if p.n == 0 {
                    continue;
                }
                let io = (&mut sink, &mut *stats, layers.as_deref_mut());
                let l = trace_packet::<W>(isa, ctx, camera, sampler, &p, io);
                for k in 0..p.n {
                    tile.add_sample_in_batch(p.xs[k], p.ys[k], l[k], batch_of(s));
                }
            }
        }
    }
}

/// The radiance of each camera sample of `packet` (lanes `0..packet.n`), traced by the fused
/// loop inside a function compiled for `isa`, with the occlusion tests through `sink` (and the
/// camera hits added to `layers`).
pub fn trace_packet<const W: usize>(
    isa: Isa,
    ctx: &Context,
    camera: &Camera,
    sampler: &Sampler,
    packet: &Packet<W>,
    (sink, stats, layers): (&mut LaneSink<W>, &mut Stats, Option<&mut LayerTile>),
) -> [Vec3; W]
where
    Width<W>: PacketQuery<W>,
{
    isa.run(Fused {
        isa,
        ctx,
        camera,
        sampler,
        packet,
        sink,
        stats,
        layers,
    })
}

struct Fused<'a, 'b, const W: usize> {
    isa: Isa,
    ctx: &'a Context<'a>,
    camera: &'a Camera,
    sampler: &'a Sampler,
    packet: &'a Packet<W>,
    sink: &'a mut LaneSink<'b, W>,
    stats: &'a mut Stats,
    layers: Option<&'a mut LayerTile>,
}

impl<const W: usize> pulp::WithSimd for Fused<'_, '_, W>
where
    Width<W>: PacketQuery<W>,
{
    type Output = [Vec3; W];

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> [Vec3; W] {
        let Fused {
            isa,
            ctx,
            camera,
            sampler,
            packet,
            sink,
            stats,
            layers,
        } = self;
        if vertex::in_lanes(ctx.settings.direct) {
            vertex::trace(isa, ctx, camera, sampler, packet, (stats, layers))
        } else {
            fused(isa, ctx, camera, sampler, packet, (sink, stats, layers))
        }
    }
}

/// The loop itself (see the module doc).
#[inline(always)]
fn fused<const W: usize>(
    isa: Isa,
    ctx: &Context,
    camera: &Camera,
    sampler: &Sampler,
    packet: &Packet<W>,
    (sink, stats, mut layers): (&mut LaneSink<W>, &mut Stats, Option<&mut LayerTile>),
) -> [Vec3; W]
where
    Width<W>: PacketQuery<W>,
{
    let n = packet.n;
    let tracer = ctx.tracer;
    // Camera rays and each lane's stream (the staged loop's, drawn the same way).
    let mut rays = RayLanes::<W>::default();
    let mut streams = camera_rays(isa, camera, sampler, packet, &mut rays);
    let mut active = [false; W];
    active[..n].fill(true);
    let mut hits = HitLanes::<W>::default();
    Width::<W>::intersect(tracer, &rays, &active, &mut hits, true);
    let mut paths = [Path::default(); W];
    sink.radiance = [Vec3::ZERO; W];
    let mut bounces = [Bounce::default(); W];
    let mut pending = [Pending2d::Ready(Vec2::ZERO); W];
    let mut numbers = [Vec2::ZERO; W];
    let mut bouncing = [0u8; W];
    let mut ray_of = [Ray::new(Vec3::ZERO, Vec3::Z); W];
    let mut hit_of = [None; W];
    let mut surfaces: [Option<Surface>; W] = [None; W];
    let mut live = [0u16; W];
    let mut drawn: [Option<BsdfSample>; W] = [None; W];
    while active.iter().any(|&a| a) {
        // The vertex of each live lane: emission, direct light (its shadow rays to the sink),
        // and the request for the BSDF sample's numbers of those that go on.
        // The shading points of the live lanes, set up in lanes ([`surface::set_up`]).
        let mut n_live = 0;
        for k in 0..W {
            if active[k] {
                (ray_of[k], hit_of[k]) = (rays.get(k), hits.get(k));
                live[n_live] = k as u16;
                n_live += 1;
            }
        }
        surface::set_up(
            isa,
            ctx.scene,
            &ray_of,
            &hit_of,
            &live[..n_live],
            &mut surfaces,
        );
        // The camera vertex (the first pass of this loop): its hits go to the layers.
        if let Some(l) = layers.take() {
            let px = (&packet.xs[..n], &packet.ys[..n]);
            l.add_hits(ctx, px, &surfaces[..n]);
        }
        let mut m = 0;
        for &k in &live[..n_live] {
            let k = k as usize;
            let (ray, surface) = (ray_of[k], surfaces[k]);
            sink.queue.slot = k as u32;
            let q = &mut sink.queue;
            let shaded = paths[k].shade(ctx, &ray, surface, &mut streams[k], stats, q);
            match shaded {
                Some((b, u)) => {
                    (bounces[m], pending[m], bouncing[m]) = (b, u, k as u8);
                    m += 1;
                }
                None => active[k] = false,
            }
        }
        resolve_2d(isa, &pending[..m], &mut numbers[..m]);
        for j in 0..m {
            bounces[j].u = numbers[j];
        }
        bsdf_lanes::sample(isa, ctx.settings.onb, &bounces[..m], &mut drawn[..m]);
        for j in 0..m {
            let k = bouncing[j] as usize;
            match paths[k].bounce(ctx, &bounces[j], drawn[j], &mut streams[k], stats) {
                Some(next) => rays.set(k, &next),
                None => active[k] = false,
            }
        }
        sink.flush(stats);
        if active.iter().any(|&a| a) {
            Width::<W>::intersect(tracer, &rays, &active, &mut hits, false);
        }
    }
    std::array::from_fn(|k| paths[k].l + sink.radiance[k])
}

/// The camera rays of the packet's lanes and their streams: jitters and directions in lanes
/// where the sampler has them ([`Sampler::pixel_jitters`]; each lane's stream then starts as the
/// kernel left it), else one at a time from each lane's stream, as the staged loop makes them.
/// Lanes from `packet.n` on get a placeholder stream.
#[inline(always)]
fn camera_rays<const W: usize>(
    isa: Isa,
    camera: &Camera,
    sampler: &Sampler,
    packet: &Packet<W>,
    rays: &mut RayLanes<W>,
) -> [SampleStream; W] {
    let n = packet.n;
    let px = (&packet.xs[..n], &packet.ys[..n]);
    let (mut jx, mut jy) = ([0f32; W], [0f32; W]);
    let mut index = [0u32; W];
    let (mut ux, mut uy) = ([0f32; W], [0f32; W]);
    let first = (&mut index[..n], &mut ux[..n], &mut uy[..n]);
    let jitter = (&mut jx[..n], &mut jy[..n]);
    let lanes = sampler.pixel_jitters(isa, packet.sample, px, jitter, first);
    if let Some(tile) = lanes {
        let mut d = [[0f32; W]; 3];
        let [dx, dy, dz] = &mut d;
        let out = (&mut dx[..n], &mut dy[..n], &mut dz[..n]);
        camera.ray_directions(isa, px, (&jx[..n], &jy[..n]), out);
        for k in 0..n {
            let dir = Vec3::new(d[0][k], d[1][k], d[2][k]);
            rays.set(k, &Ray::new(camera.eye(), dir));
        }
        std::array::from_fn(|k| tile.stream(index[k], Vec2::new(ux[k], uy[k])))
    } else {
        let mut streams: [SampleStream; W] =
            std::array::from_fn(|k| sampler.stream(packet.xs[k], packet.ys[k], packet.sample));
        for (k, stream) in streams[..n].iter_mut().enumerate() {
            let (x, y) = (packet.xs[k], packet.ys[k]);
            let j = stream.get_pixel_2d();
            rays.set(k, &camera.generate_ray(x as f32 + j.x, y as f32 + j.y));
        }
        streams
    }
}

/// The fused loop's occlusion tests. The estimators hand them to the staged loop's
/// [`ShadowQueue`] (whose light samples wait to be resolved in lanes across the packet's paths,
/// as [`ShadowQueue::flush`] resolves them); at the end of each bounce they are written into W
/// lanes of rays and traced as packet occlusion queries, each unoccluded value added to its
/// lane's radiance in queue order. The queue's storage lives as long as the sink (a tile).
pub struct LaneSink<'a, const W: usize> {
    ctx: &'a Context<'a>,
    queue: ShadowQueue,
    /// Each lane's radiance from its unoccluded occlusion tests (and MIS's deferred BSDF
    /// samples).
    radiance: [Vec3; W],
}

impl<'a, const W: usize> LaneSink<'a, W>
where
    Width<W>: PacketQuery<W>,
{
    pub fn new(isa: Isa, ctx: &'a Context<'a>) -> Self {
        let mut queue = ShadowQueue::default();
        queue.isa = isa;
        Self {
            ctx,
            queue,
            radiance: [Vec3::ZERO; W],
        }
    }

    /// Resolves the deferred samples, traces the queued rays and adds each unoccluded value to
    /// its lane's radiance.
    #[inline(always)]
    fn flush(&mut self, stats: &mut Stats) {
        let ctx = self.ctx;
        self.queue.resolve_deferred(ctx, stats, &mut self.radiance);
        let mut rays = RayLanes::<W>::default();
        let (mut values, mut slots) = ([Vec3::ZERO; W], [0u32; W]);
        let mut len = 0;
        let radiance = &mut self.radiance;
        let mut trace = |rays: &RayLanes<W>, values: &[Vec3; W], slots: &[u32; W], len: usize| {
            let mut active = [false; W];
            active[..len].fill(true);
            let mut occluded = [false; W];
            Width::<W>::occluded(ctx.tracer, rays, &active, &mut occluded, false);
            for j in 0..len {
                if !occluded[j] {
                    radiance[slots[j] as usize] += values[j];
                }
            }
        };
        self.queue.drain(|ray, value, slot| {
            if len == W {
                trace(&rays, &values, &slots, len);
                len = 0;
            }
            rays.set(len, ray);
            (values[len], slots[len]) = (value, slot);
            len += 1;
        });
        if len > 0 {
            trace(&rays, &values, &slots, len);
        }
    }
}
