//! The render loop: 16×16 tiles over rayon, each with a private film tile and private counters
//! (no locks or atomics per sample), camera samples jittered inside each pixel, and a random
//! stream keyed by (seed, pixel, sample) so the image does not depend on thread count or
//! scheduling. Threads get FTZ/DAZ set by the pool's start handler, as Embree recommends.

#![forbid(unsafe_code)]

use crate::embree::enable_flush_to_zero;
use crate::film::{Film, FilmTile};
use crate::geometry::{Hit, Ray};
use crate::integrator::direct::shadow::ShadowQueue;
use crate::integrator::path::Path;
use crate::integrator::{Context, Stats};
use crate::sampling::{SampleStream, Sampler, SamplerError};
use crate::scene::Camera;
use glam::Vec3;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Tile edge in pixels: small enough to balance 2..64 threads, large enough to amortize setup.
pub const TILE_SIZE: u32 = 16;

/// What to render of the image.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Camera samples of each pixel: `samples.start..samples.end` (a sub-range for split renders).
    pub samples: std::ops::Range<u32>,
    /// Camera samples per pixel of the whole render (of which `samples` may be a part): the
    /// sampler lays out its sequences for this count, so that every part draws as the whole.
    pub spp: u32,
    /// Pixel window `[x0, y0, x1, y1)`; the whole image when `None`.
    pub crop: Option<[u32; 4]>,
    /// Worker threads; all cores when `None`.
    pub threads: Option<usize>,
    /// Draw a progress bar (on a terminal).
    pub progress: bool,
}

/// A finished (or cancelled) render.
pub struct RenderOutput {
    pub film: Film,
    pub stats: Stats,
    pub seconds: f64,
    pub threads: usize,
    /// Whether the render was stopped early through the cancel flag.
    pub cancelled: bool,
}

/// Why a render could not start.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("cannot start {0} render threads: {1}")]
    ThreadPool(usize, String),
    #[error("crop window {0:?} is empty or outside the {1}x{2} image")]
    Crop([u32; 4], u32, u32),
    #[error(transparent)]
    Sampler(#[from] SamplerError),
}

/// Renders `ctx` through `camera`. Stops between tiles when `cancel` becomes true.
pub fn render(
    ctx: &Context,
    camera: &Camera,
    opts: &RenderOptions,
    cancel: Option<&AtomicBool>,
) -> Result<RenderOutput, RenderError> {
    let (w, h) = (camera.width(), camera.height());
    let [x0, y0, x1, y1] = opts.crop.unwrap_or([0, 0, w, h]);
    if x0 >= x1 || y0 >= y1 || x1 > w || y1 > h {
        return Err(RenderError::Crop([x0, y0, x1, y1], w, h));
    }
    let sampler = Sampler::new(
        ctx.settings.sampler,
        ctx.settings.seed,
        (w, h),
        opts.spp.max(opts.samples.end),
        1,
    )?;
    let threads = opts.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| enable_flush_to_zero())
        .build()
        .map_err(|e| RenderError::ThreadPool(threads, e.to_string()))?;
    let mut film = Film::new(w, h);
    let mut tiles = Vec::new();
    for ty in (y0..y1).step_by(TILE_SIZE as usize) {
        for tx in (x0..x1).step_by(TILE_SIZE as usize) {
            tiles.push(film.tile(tx, ty, (tx + TILE_SIZE).min(x1), (ty + TILE_SIZE).min(y1)));
        }
    }
    let bar = if opts.progress {
        let b = ProgressBar::new(tiles.len() as u64);
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} tiles, {elapsed} elapsed, ETA {eta}")
        {
            b.set_style(style);
        }
        b
    } else {
        ProgressBar::hidden()
    };
    let start = Instant::now();
    let done: Vec<(FilmTile, Stats, bool)> = pool.install(|| {
        tiles
            .into_par_iter()
            .map(|mut tile| {
                let mut stats = Stats::default();
                if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                    return (tile, stats, false);
                }
                render_tile(ctx, camera, &sampler, &opts.samples, &mut tile, &mut stats);
                bar.inc(1);
                (tile, stats, true)
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut stats = Stats::default();
    let mut cancelled = false;
    for (tile, s, rendered) in done {
        stats.add(&s);
        if rendered {
            film.merge_tile(tile);
        } else {
            cancelled = true;
        }
    }
    Ok(RenderOutput {
        film,
        stats,
        seconds: start.elapsed().as_secs_f64(),
        threads: pool.current_num_threads(),
        cancelled,
    })
}

/// Pixels of a full tile: the size of the per-tile ray, hit and random-stream buffers.
const TILE_PIXELS: usize = (TILE_SIZE * TILE_SIZE) as usize;

/// Renders one tile as a wavefront, a sample index at a time (pbrt-v4 §15.1): the tile's camera
/// rays for that index are generated together and traced as coherent packets
/// ([`crate::accel::Tracer::intersect_batch`], a tile row per call, in Embree packets of 16 or 8);
/// then, one path vertex at a time, every live path is shaded by [`Path::step`], which queues its
/// light samples' occlusion rays, and the tile's queued shadow rays are traced together in packets
/// ([`ShadowQueue::flush`]) before the continuation rays are traced. Each sample keeps its random
/// stream keyed by (seed, pixel, sample) and draws from it in the same order as a path traced
/// alone, and each pixel receives its samples in index order, so the image does not depend on tile
/// order or thread count. Ray, hit and path buffers live on the stack; the shadow queue is
/// allocated once per tile.
fn render_tile(
    ctx: &Context,
    camera: &Camera,
    sampler: &Sampler,
    samples: &std::ops::Range<u32>,
    tile: &mut FilmTile,
    stats: &mut Stats,
) {
    let (x0, y0, x1, y1) = tile.bounds();
    let (tw, th) = ((x1 - x0) as usize, (y1 - y0) as usize);
    let n = tw * th;
    debug_assert!(n <= TILE_PIXELS);
    let mut streams: [SampleStream; TILE_PIXELS] =
        std::array::from_fn(|_| sampler.stream(x0, y0, samples.start));
    let mut rays = [Ray::new(Vec3::ZERO, Vec3::Z); TILE_PIXELS];
    let mut hits: [Option<Hit>; TILE_PIXELS] = [None; TILE_PIXELS];
    let mut paths = [Path::default(); TILE_PIXELS];
    let mut radiance = [Vec3::ZERO; TILE_PIXELS];
    // Indices of the paths still alive, in pixel order.
    let mut live = [0u16; TILE_PIXELS];
    let mut shadows = ShadowQueue::default();
    for s in samples.clone() {
        for i in 0..n {
            let (x, y) = (x0 + (i % tw) as u32, y0 + (i / tw) as u32);
            let mut stream = sampler.stream(x, y, s);
            let j = stream.get_pixel_2d();
            rays[i] = camera.generate_ray(x as f32 + j.x, y as f32 + j.y);
            streams[i] = stream;
            paths[i] = Path::default();
            radiance[i] = Vec3::ZERO;
            live[i] = i as u16;
        }
        // Packets never straddle tile rows, so they stay coherent for narrow (cropped) tiles.
        for row in 0..th {
            let r = row * tw..(row + 1) * tw;
            ctx.tracer
                .intersect_batch(&rays[r.clone()], &mut hits[r], true);
        }
        let mut n_live = n;
        while n_live > 0 {
            let mut next_live = 0;
            for k in 0..n_live {
                let i = live[k] as usize;
                shadows.slot = i as u32;
                let next =
                    paths[i].step(ctx, &rays[i], hits[i], &mut streams[i], stats, &mut shadows);
                if let Some(ray) = next {
                    rays[i] = ray;
                    live[next_live] = i as u16;
                    next_live += 1;
                }
            }
            shadows.flush(ctx.tracer, &mut radiance);
            // Continuation rays go in every direction: single queries beat packets on them.
            for &i in &live[..next_live] {
                hits[i as usize] = ctx.tracer.intersect(&rays[i as usize]);
            }
            n_live = next_live;
        }
        for i in 0..n {
            let (x, y) = (x0 + (i % tw) as u32, y0 + (i / tw) as u32);
            tile.add_sample(x, y, paths[i].l + radiance[i]);
        }
    }
}
