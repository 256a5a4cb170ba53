//! The render loop: 16×16 tiles over rayon, each with a private film tile and private counters
//! (no locks or atomics per sample), each tile traced by the path loop in packets of W paths
//! ([`fused::render_tile`]), camera samples jittered inside each pixel, and a random stream keyed
//! by (seed, pixel, sample) so the image does not depend on thread count or scheduling. Threads get FTZ/DAZ set by the pool's start handler, as Embree recommends.

#![forbid(unsafe_code)]

pub mod plan;

use crate::dataset::{LayerFilm, LayerTile};
use crate::embree::enable_flush_to_zero;
use crate::film::{pooled, ErrorModel, Film, FilmTile};
use crate::integrator::{fused, Context, Stats};
use crate::sampling::{Sampler, SamplerError};
use crate::scene::Camera;
use crate::simd::Isa;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Tile edge in pixels: small enough to balance 2..64 threads, large enough to amortize setup.
pub const TILE_SIZE: u32 = 16;

/// What to render of the image.
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// Camera samples of each pixel: `samples.start..samples.end` (a sub-range for split renders).
    pub samples: std::ops::Range<u32>,
    /// Camera samples per pixel of the whole render (of which `samples` may be a part): the
    /// sampler lays out its sequences for this count, so that every part draws as the whole.
    pub spp: u32,
    /// Independently scrambled error batches per pixel for the Sobol samplers (1: none; the
    /// independent sampler needs none). See `film::variance`.
    pub error_batches: u32,
    /// Adaptive sampling instead of `samples` for every pixel.
    pub adaptive: Option<Adaptive>,
    /// Pixel window `[x0, y0, x1, y1)`; the whole image when `None`.
    pub crop: Option<[u32; 4]>,
    /// Worker threads; all cores when `None`.
    pub threads: Option<usize>,
    /// Draw a progress bar (on a terminal).
    pub progress: bool,
    /// The instruction set of the lane kernels (default: the widest this CPU has). Images do
    /// not depend on it.
    pub isa: Isa,
}

/// What adaptive sampling aims at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Goal {
    /// The image's estimated relative error: after the pilot pass, passes planned by [`plan`]'s
    /// eq. (1), each from all the samples before it, so that the image's relMSE (of the gray
    /// value, over the whole image) is predicted to be at most E².
    ImageError(f64),
    /// A mean of N samples per pixel over the image, shared out by [`plan`]'s eq. (1).
    MeanSpp(f64),
    /// Each pixel on its own: pass after pass, the pixels whose estimated relative standard error
    /// is still above E double their samples.
    PixelError(f64),
}

/// Adaptive sampling: every pixel takes `min_spp` samples (the pilot pass), then more, up to
/// `max_spp`, as [`Goal`] says. The plan depends on passes over the whole image and on each
/// pixel's own samples only, so the result does not depend on thread count or tile order, and
/// crop-split renders merge to the full render (a crop render runs the pilot, and the planner's
/// passes before its last, over the whole image). Sample indices run 0..max_spp: the sampler is
/// laid out for `max_spp` (the render's `spp`).
#[derive(Clone, Debug, PartialEq)]
pub struct Adaptive {
    pub goal: Goal,
    pub min_spp: u32,
    pub max_spp: u32,
}

impl Adaptive {
    /// The settings must give an error estimate and a sensible ladder.
    fn check(&self, model: ErrorModel) -> Result<(), RenderError> {
        let (name, value) = match self.goal {
            Goal::ImageError(e) => ("target error", e),
            Goal::MeanSpp(n) => ("sample budget", n),
            Goal::PixelError(e) => ("pixel target error", e),
        };
        if !(value.is_finite() && value > 0.0) {
            return Err(RenderError::Adaptive(format!(
                "{name} {value} must be a positive number"
            )));
        }
        if self.min_spp < 2 || self.min_spp > self.max_spp {
            return Err(RenderError::Adaptive(format!(
                "need 2 <= min spp <= max spp, got {} and {}",
                self.min_spp, self.max_spp
            )));
        }
        if let Goal::MeanSpp(n) = self.goal {
            if n < f64::from(self.min_spp) || n > f64::from(self.max_spp) {
                return Err(RenderError::Adaptive(format!(
                    "a budget of {n} samples per pixel must lie between min spp {} and max spp {}",
                    self.min_spp, self.max_spp
                )));
            }
        }
        if let ErrorModel::Batches(b) = model {
            if b < 2 || !self.min_spp.is_multiple_of(b) {
                return Err(RenderError::Adaptive(format!(
                    "{b} error batches: adaptive sampling with a Sobol sampler needs at least 2, and a min spp that is a multiple of them (got {})",
                    self.min_spp
                )));
            }
        }
        Ok(())
    }
}

/// What the planner of [`Goal::ImageError`] and [`Goal::MeanSpp`] decided at its last re-plan.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PlanReport {
    /// The scale λ of eq. (1): n_i = λ r_i (0 when sampling uniformly; the search's floor, 1e-12,
    /// when the counts already taken meet the goal).
    pub lambda: f64,
    /// The image relMSE the plan predicts (i.i.d. scaling of the estimates it read).
    pub predicted_rel_mse: f64,
    /// Whether the target could not be reached within `max_spp` (every pixel then takes
    /// `max_spp`, except those without variance).
    pub target_unreachable: bool,
    /// Passes rendered, the pilot included.
    pub passes: u32,
    /// The estimated gain of the plan over equal counts ([`plan::gain`]).
    pub gain: f64,
    /// Whether the last plan gave every pixel the same count ([`plan::UNIFORM_ABOVE_GAIN`]).
    pub uniform: bool,
}

/// A finished (or cancelled) render: its film, and the rest of what it reports (the
/// [`RenderSummary`]'s fields read through it, `out.stats`, `out.seconds`, ...).
pub struct RenderOutput {
    pub film: Film,
    pub summary: RenderSummary,
}

impl std::ops::Deref for RenderOutput {
    type Target = RenderSummary;
    fn deref(&self) -> &RenderSummary {
        &self.summary
    }
}

/// A render into a [`Workspace`]'s film: what [`RenderOutput`] says besides the film.
pub struct RenderSummary {
    pub stats: Stats,
    pub seconds: f64,
    pub threads: usize,
    /// Whether the render was stopped early through the cancel flag.
    pub cancelled: bool,
    /// The plan of the adaptive pilot pass, for goals that plan.
    pub plan: Option<PlanReport>,
    /// For goals that plan, the factor by which each pixel's estimated variance is multiplied in
    /// the error the render reports (whole image, row-major; [`pooled::selection_factors`]): a
    /// pixel whose count the last re-plan decided on a reading of its samples took that count
    /// partly because of how the reading came out, and its estimate reads low by about that
    /// factor. 1 where the count did not follow the pixel's reading.
    pub selection: Option<Vec<f64>>,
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
    #[error("adaptive sampling: {0}")]
    Adaptive(String),
}

/// What consecutive renders in one process keep: the worker threads (started once, with
/// FTZ/DAZ set) and the film, whose buffers each render clears and refills, so that many views
/// neither start threads nor allocate and page-fault a film per view.
pub struct Workspace {
    pool: rayon::ThreadPool,
    /// The `threads` the pool was built for ([`RenderOptions::threads`]).
    threads: Option<usize>,
    /// The last render's film.
    pub film: Film,
}

impl Workspace {
    /// Starts the worker threads: `threads` of them, all cores when `None`.
    pub fn new(threads: Option<usize>) -> Result<Workspace, RenderError> {
        Ok(Workspace {
            pool: thread_pool(threads)?,
            threads,
            film: Film::new(0, 0),
        })
    }
}

/// The render's worker threads, each with FTZ/DAZ set as Embree recommends.
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, RenderError> {
    let n = threads.unwrap_or(0);
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .start_handler(|_| enable_flush_to_zero())
        .build()
        .map_err(|e| RenderError::ThreadPool(n, e.to_string()))
}

/// Renders `ctx` through `camera`. Stops between tiles when `cancel` becomes true.
///
/// With [`RenderOptions::adaptive`] the render runs in passes (see [`Adaptive`]); otherwise
/// every pixel of the window takes the samples `opts.samples`.
pub fn render(
    ctx: &Context,
    camera: &Camera,
    opts: &RenderOptions,
    cancel: Option<&AtomicBool>,
) -> Result<RenderOutput, RenderError> {
    render_with_layers(ctx, camera, opts, cancel, None)
}

/// [`render`], also filling `layers` (sized as the camera's image) with the first-hit layers of
/// the camera rays it traces (`crate::dataset::layers`).
pub fn render_with_layers(
    ctx: &Context,
    camera: &Camera,
    opts: &RenderOptions,
    cancel: Option<&AtomicBool>,
    layers: Option<&mut LayerFilm>,
) -> Result<RenderOutput, RenderError> {
    let mut ws = Workspace::new(opts.threads)?;
    let r = render_in(&mut ws, ctx, camera, opts, cancel, layers)?;
    Ok(RenderOutput {
        film: ws.film,
        summary: r,
    })
}

/// [`render_with_layers`] with `ws`'s threads into `ws.film` (cleared first; the threads are
/// started again only if `opts.threads` differs from the workspace's).
pub fn render_in(
    ws: &mut Workspace,
    ctx: &Context,
    camera: &Camera,
    opts: &RenderOptions,
    cancel: Option<&AtomicBool>,
    mut layers: Option<&mut LayerFilm>,
) -> Result<RenderSummary, RenderError> {
    let (w, h) = (camera.width(), camera.height());
    let window = opts.crop.unwrap_or([0, 0, w, h]);
    let [x0, y0, x1, y1] = window;
    if x0 >= x1 || y0 >= y1 || x1 > w || y1 > h {
        return Err(RenderError::Crop(window, w, h));
    }
    let kind = ctx.settings.sampler;
    // Independent samples are i.i.d.: their error needs no batches.
    let batches = if kind.is_quasi_random() {
        opts.error_batches.max(1)
    } else {
        1
    };
    let spp = opts.spp.max(opts.samples.end);
    let sampler = Sampler::new(kind, ctx.settings.seed, (w, h), spp, batches)?;
    let model = if kind.is_quasi_random() {
        ErrorModel::Batches(batches)
    } else {
        ErrorModel::Iid
    };
    if let Some(a) = &opts.adaptive {
        a.check(model)?;
    }
    if ws.threads != opts.threads {
        (ws.pool, ws.threads) = (thread_pool(opts.threads)?, opts.threads);
    }
    let pool = &ws.pool;
    let film = &mut ws.film;
    film.reset(w, h, model);
    let mut stats = Stats::default();
    let mut cancelled = false;
    let start = Instant::now();
    let pass = Pass {
        ctx,
        camera,
        sampler: &sampler,
        isa: opts.isa,
        window,
        progress: opts.progress,
        cancel,
    };
    let mut plan_report = None;
    let mut selection = None;
    match opts.adaptive.as_ref().map(|a| (a, a.goal)) {
        None => {
            let work = Work::Every(opts.samples.clone());
            let l = layers.as_deref_mut();
            cancelled = pass.run(pool, film, l, &mut stats, &work, "");
        }
        Some((a, Goal::PixelError(target))) => {
            let mut active = vec![true; w as usize * h as usize];
            let mut n = 0;
            let mut next = a.min_spp.min(a.max_spp);
            let mut pass_index = 1;
            while next > n && !cancelled {
                let left = active.iter().filter(|&&x| x).count();
                let label = format!("pass {pass_index}: {left} pixels, {n}..{next} spp; ");
                let ranges: Vec<_> = active
                    .iter()
                    .map(|&act| if act { n..next } else { 0..0 })
                    .collect();
                let work = Work::PerPixel(&ranges);
                let l = layers.as_deref_mut();
                cancelled = pass.run(pool, film, l, &mut stats, &work, &label);
                for (act, e) in active.iter_mut().zip(film.relative_errors()) {
                    // A pixel without an estimate yet keeps sampling.
                    *act = *act && e.is_none_or(|e| e > target);
                }
                n = next;
                next = (2 * n).min(a.max_spp);
                pass_index += 1;
                if !active.iter().any(|&x| x) {
                    break;
                }
            }
        }
        Some((a, goal)) => {
            let scale = match goal {
                Goal::MeanSpp(n) => plan::Scale::MeanSpp(n),
                Goal::ImageError(e) | Goal::PixelError(e) => plan::Scale::RelMse(e * e),
            };
            (plan_report, selection, cancelled) =
                planned_passes(&pass, pool, film, layers, &mut stats, a, scale);
        }
    }
    Ok(RenderSummary {
        stats,
        seconds: start.elapsed().as_secs_f64(),
        threads: pool.current_num_threads(),
        cancelled,
        plan: plan_report,
        selection,
    })
}

/// Adaptive sampling that plans ([`Goal::ImageError`], [`Goal::MeanSpp`]) in passes: the pilot
/// pass of `min_spp` samples, then re-plans, each from the pooled estimates of all the samples so
/// far ([`plan::step`]), each followed by a pass that takes every pixel towards its planned count,
/// by at most [`plan::GROWTH`]× its count, until a re-plan's counts are reached in one pass: that
/// pass is the last. Every pass but the last covers the whole image (also for a crop), so every
/// re-plan reads the same film and every part plans as the whole render; the last pass covers the
/// window.
/// Returns the last plan (`None` if cancelled in the pilot), the selection factors of the image
/// estimate read at the last re-plan ([`pooled::selection_factors`]; `None` if cancelled before it)
/// and whether the render was cancelled.
fn planned_passes(
    pass: &Pass,
    pool: &rayon::ThreadPool,
    film: &mut Film,
    mut layers: Option<&mut LayerFilm>,
    stats: &mut Stats,
    a: &Adaptive,
    scale: plan::Scale,
) -> (Option<PlanReport>, Option<Vec<f64>>, bool) {
    let (w, h) = (film.width(), film.height());
    let model = film.model();
    let whole = Pass {
        window: [0, 0, w, h],
        ..*pass
    };
    let all = vec![0..a.min_spp; w as usize * h as usize];
    let label = format!("pass 1 (pilot): {} pixels, {} spp; ", all.len(), a.min_spp);
    let l = layers.as_deref_mut();
    if whole.run(pool, film, l, stats, &Work::PerPixel(&all), &label) {
        return (None, None, true);
    }
    let mut taken = vec![a.min_spp; all.len()];
    let mut index = 2;
    loop {
        let (gray, var) = film.gray_and_variances();
        let q = pooled::pooled_relative_variance(w, h, &gray, &var, film.counts());
        let step = plan::step(&q, &taken, scale, a.min_spp, a.max_spp, model);
        let last = step.last || step.next == taken;
        // The last re-plan decides which pixels stop on a reading of all their samples.
        let selection = last.then(|| {
            let shares = plan::read_shares(&step, &taken, a.max_spp);
            pooled::selection_factors(w, h, &var, film.counts(), &shares, model)
        });
        let this = if step.last { pass } else { &whole };
        let [x0, y0, x1, y1] = this.window;
        let mut ranges = vec![0..0; all.len()];
        let mut left = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                let i = y as usize * w as usize + x as usize;
                if step.next[i] > taken[i] {
                    ranges[i] = taken[i]..step.next[i];
                    left += 1;
                }
            }
        }
        let top = step.next.iter().max().copied().unwrap_or(a.min_spp);
        let kind = match (step.last, step.uniform) {
            (true, true) => "last, uniform",
            (true, false) => "last",
            (false, true) => "uniform",
            (false, false) => "plan",
        };
        let label = format!("pass {index} ({kind}): {left} pixels, up to {top} spp; ");
        let report = PlanReport {
            lambda: step.lambda,
            predicted_rel_mse: step.predicted_rel_mse,
            target_unreachable: step.unreachable,
            // The pass counts where any pixel of the image grows (a crop reports as the whole).
            passes: if step.next != taken { index } else { index - 1 },
            gain: step.gain,
            uniform: step.uniform,
        };
        let l = layers.as_deref_mut();
        if left > 0 && this.run(pool, film, l, stats, &Work::PerPixel(&ranges), &label) {
            return (Some(report), selection, true);
        }
        if last {
            return (Some(report), selection, false);
        }
        // Not the last pass: it covered the whole image.
        taken = step.next;
        index += 1;
    }
}

/// What one pass over the window's tiles needs.
#[derive(Clone, Copy)]
struct Pass<'a> {
    ctx: &'a Context<'a>,
    camera: &'a Camera,
    sampler: &'a Sampler,
    isa: Isa,
    window: [u32; 4],
    progress: bool,
    cancel: Option<&'a AtomicBool>,
}

/// The samples a pass renders.
enum Work<'a> {
    /// Samples `start..end` of every pixel of the window.
    Every(std::ops::Range<u32>),
    /// Each pixel its own samples: a range per pixel of the whole image, row-major (empty for
    /// pixels that take none, and ignored outside the window).
    PerPixel(&'a [std::ops::Range<u32>]),
}

impl Work<'_> {
    /// The samples of pixel `i` (row-major over the whole image).
    #[inline]
    fn of(&self, i: usize) -> std::ops::Range<u32> {
        match self {
            Work::Every(r) => r.clone(),
            Work::PerPixel(ranges) => ranges[i].clone(),
        }
    }
}

impl Pass<'_> {
    /// Renders the samples `work` names of the window's pixels into `film` (and `layers`).
    /// Returns whether it was cancelled.
    fn run(
        &self,
        pool: &rayon::ThreadPool,
        film: &mut Film,
        mut layers: Option<&mut LayerFilm>,
        stats: &mut Stats,
        work: &Work,
        label: &str,
    ) -> bool {
        let [x0, y0, x1, y1] = self.window;
        let width = film.width() as usize;
        let mut tiles = Vec::new();
        for ty in (y0..y1).step_by(TILE_SIZE as usize) {
            for tx in (x0..x1).step_by(TILE_SIZE as usize) {
                let (tx1, ty1) = ((tx + TILE_SIZE).min(x1), (ty + TILE_SIZE).min(y1));
                let any = (ty..ty1).any(|y| {
                    (tx..tx1).any(|x| !work.of(y as usize * width + x as usize).is_empty())
                });
                if any {
                    tiles.push(film.tile(tx, ty, tx1, ty1));
                }
            }
        }
        let bar = if self.progress {
            let b = ProgressBar::new(tiles.len() as u64);
            let template = format!(
                "{label}{{bar:40}} {{pos}}/{{len}} tiles, {{elapsed}} elapsed, ETA {{eta}}"
            );
            if let Ok(style) = ProgressStyle::with_template(&template) {
                b.set_style(style);
            }
            b
        } else {
            ProgressBar::hidden()
        };
        let needs = layers.as_ref().map(|f| f.needs());
        type Done = (FilmTile, Option<LayerTile>, Stats, bool);
        let done: Vec<Done> = pool.install(|| {
            tiles
                .into_par_iter()
                .map(|mut tile| {
                    let mut stats = Stats::default();
                    let mut layer_tile = needs.map(|n| LayerTile::new(tile.bounds(), n));
                    if self.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                        return (tile, layer_tile, stats, false);
                    }
                    let samples = |x: u32, y: u32| work.of(y as usize * width + x as usize);
                    let (ctx, camera, sampler) = (self.ctx, self.camera, self.sampler);
                    let (t, l) = (&mut tile, layer_tile.as_mut());
                    let render_tile = match fused::width(self.isa) {
                        16 => fused::render_tile::<16>,
                        8 => fused::render_tile::<8>,
                        _ => fused::render_tile::<1>,
                    };
                    render_tile(self.isa, ctx, camera, sampler, &samples, t, l, &mut stats);
                    bar.inc(1);
                    (tile, layer_tile, stats, true)
                })
                .collect()
        });
        bar.finish_and_clear();
        let mut cancelled = false;
        for (tile, layer_tile, s, rendered) in done {
            stats.add(&s);
            if rendered {
                film.merge_tile(tile);
                if let (Some(f), Some(t)) = (layers.as_deref_mut(), layer_tile) {
                    f.merge_tile(t);
                }
            } else {
                cancelled = true;
            }
        }
        cancelled
    }
}
