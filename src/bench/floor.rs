//! The speed of light of a render: how long its tracer alone takes for the render's own queries.
//!
//! The render is repeated for its first few samples under a [`RecordingTracer`], which keeps
//! every query as it was issued (camera packets with their coherence hint, shadow packets, single
//! rays); then a bare loop sends exactly those queries to the same tracer, in the same forms, on
//! the same number of threads, and is timed. No sampling, shading, light choice or film: what
//! remains is traversal plus the calls. A renderer's time over this floor is its own overhead; a
//! target below the floor cannot be met by any change to the renderer's own code.
//!
//! The captured samples stand for all of the render's: every sample index draws its numbers
//! from the same distributions, so the floor of `n` samples is the captured samples' floor
//! times `n / captured` (the capture is kept small so that a 512², 64-spp path render does not
//! need gigabytes of rays).

use super::capture::{Queries, Query, RecordingTracer};
use crate::accel::{HitLanes, PacketQuery, Tracer, Width};
use crate::geometry::Hit;
use crate::integrator::Context;
use crate::render::{render, thread_pool, RenderError, RenderOptions};
use crate::scene::Camera;
use rayon::prelude::*;
use std::hint::black_box;
use std::time::Instant;

/// Camera samples per pixel the floor captures at most.
pub const FLOOR_SAMPLES: u32 = 4;
/// Timed replays of the captured queries (the median is reported).
pub const FLOOR_REPEATS: usize = 5;

/// What [`measure`] found.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Floor {
    /// The bare tracer's seconds for the render's samples: the median replay, scaled from the
    /// captured samples to the render's.
    pub seconds: f64,
    /// Camera samples per pixel captured and replayed.
    pub captured_samples: u32,
    /// The render's samples per pixel that `seconds` is scaled to.
    pub render_samples: u32,
    /// Rays traced (a packet's active lanes) and queries (a packet or a single ray each) of the
    /// captured samples.
    pub rays: usize,
    pub queries: usize,
    /// Every replay's seconds (of the captured samples, unscaled).
    pub replays: Vec<f64>,
    pub threads: usize,
}

/// Captures the queries of the first [`FLOOR_SAMPLES`] samples of `opts` (same seed, window,
/// sampler layout and threads, so the same rays as the render) and times [`FLOOR_REPEATS`]
/// replays. Not for adaptive renders, whose samples depend on their pilot.
pub fn measure(ctx: &Context, camera: &Camera, opts: &RenderOptions) -> Result<Floor, RenderError> {
    if opts.adaptive.is_some() {
        return Err(RenderError::Adaptive(
            "the tracer's floor is measured on uniform sample counts only".into(),
        ));
    }
    let render_samples = opts.samples.len() as u32;
    let captured = render_samples.min(FLOOR_SAMPLES);
    let rec = RecordingTracer::new(ctx.tracer, camera.eye());
    let capture_ctx = Context {
        scene: ctx.scene,
        tracer: &rec,
        lights: ctx.lights.clone(),
        settings: ctx.settings.clone(),
    };
    let capture_opts = RenderOptions {
        samples: opts.samples.start..opts.samples.start + captured,
        spp: opts.spp.max(opts.samples.end),
        progress: false,
        ..opts.clone()
    };
    render(&capture_ctx, camera, &capture_opts, None)?;
    drop(capture_ctx);
    let queries = rec.into_queries();
    let pool = thread_pool(opts.threads)?;
    // One untimed replay brings the tracer's nodes into cache as the render had them.
    black_box(replay(ctx.tracer, &queries, &pool));
    let replays: Vec<f64> = (0..FLOOR_REPEATS)
        .map(|_| {
            let t = Instant::now();
            black_box(replay(ctx.tracer, &queries, &pool));
            t.elapsed().as_secs_f64()
        })
        .collect();
    let mut sorted = replays.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    Ok(Floor {
        seconds: median * f64::from(render_samples) / f64::from(captured.max(1)),
        captured_samples: captured,
        render_samples,
        rays: queries.traced(),
        queries: queries.queries.len(),
        replays,
        threads: pool.current_num_threads(),
    })
}

/// Sends every query of `q` to `tracer` in its recorded form, the queries shared out in
/// contiguous runs of about equal ray counts over `pool`'s threads. Returns how many rays hit
/// or were occluded, so that nothing can be optimized away.
pub fn replay(tracer: &dyn Tracer, q: &Queries, pool: &rayon::ThreadPool) -> usize {
    // Several runs per thread balance the threads' loads without a query per task.
    let runs = pool.current_num_threads().max(1) * 8;
    let per_run = q.rays.len().div_ceil(runs).max(1);
    let mut bounds = vec![0];
    let mut rays = 0;
    for (i, query) in q.queries.iter().enumerate() {
        rays += query.len;
        if rays >= per_run * bounds.len() {
            bounds.push(i + 1);
        }
    }
    if bounds.last() != Some(&q.queries.len()) {
        bounds.push(q.queries.len());
    }
    pool.install(|| {
        bounds
            .par_windows(2)
            .map(|w| replay_run(tracer, q, w[0]..w[1]))
            .sum()
    })
}

/// Every query of `q` in its recorded form, one after the other on the calling thread.
pub fn replay_serial(tracer: &dyn Tracer, q: &Queries) -> usize {
    replay_run(tracer, q, 0..q.queries.len())
}

/// The queries `range` of `q`, one after the other.
fn replay_run(tracer: &dyn Tracer, q: &Queries, range: std::ops::Range<usize>) -> usize {
    let mut hits: Vec<Option<Hit>> = Vec::new();
    let mut occluded: Vec<bool> = Vec::new();
    let mut n = 0;
    for query in &q.queries[range] {
        if let Some((w, _)) = query.packet {
            n += replay_packet(tracer, q, query, w);
            continue;
        }
        let rays = q.rays_of(query);
        n += match (query.occlusion, query.batch) {
            (false, false) => usize::from(tracer.intersect(&rays[0]).is_some()),
            (true, false) => usize::from(tracer.occluded(&rays[0])),
            (false, true) => {
                hits.clear();
                hits.resize(rays.len(), None);
                tracer.intersect_batch(rays, &mut hits, query.coherent);
                hits.iter().filter(|h| h.is_some()).count()
            }
            (true, true) => {
                occluded.clear();
                occluded.resize(rays.len(), false);
                tracer.occluded_batch(rays, &mut occluded, query.coherent);
                occluded.iter().filter(|&&o| o).count()
            }
        };
    }
    n
}

/// A packet query of width `w` through the tracer's packet call of that width.
fn replay_packet(tracer: &dyn Tracer, q: &Queries, query: &Query, w: usize) -> usize {
    fn go<const W: usize>(tracer: &dyn Tracer, q: &Queries, query: &Query) -> usize
    where
        Width<W>: PacketQuery<W>,
    {
        let (rays, active) = q.packet_of::<W>(query);
        if query.occlusion {
            let mut occluded = [false; W];
            <Width<W> as PacketQuery<W>>::occluded(
                tracer,
                &rays,
                &active,
                &mut occluded,
                query.coherent,
            );
            occluded.iter().filter(|&&o| o).count()
        } else {
            let mut hits = HitLanes::<W>::default();
            <Width<W> as PacketQuery<W>>::intersect(
                tracer,
                &rays,
                &active,
                &mut hits,
                query.coherent,
            );
            hits.hit.iter().filter(|&&h| h).count()
        }
    }
    match w {
        16 => go::<16>(tracer, q, query),
        8 => go::<8>(tracer, q, query),
        _ => go::<1>(tracer, q, query),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Ray;
    use glam::Vec3;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn hit() -> Option<Hit> {
        Some(Hit {
            t: 1.0,
            u: 0.0,
            v: 0.0,
            geom_id: 0,
            prim_id: 0,
            inst_id: 0,
            ng: Vec3::Z,
        })
    }

    /// Counts the rays each query form receives; hits every ray, occludes none.
    #[derive(Default)]
    struct Counting {
        single: AtomicUsize,
        batched: AtomicUsize,
        coherent: AtomicUsize,
    }
    impl Tracer for Counting {
        fn intersect(&self, _: &Ray) -> Option<Hit> {
            self.single.fetch_add(1, Ordering::Relaxed);
            hit()
        }
        fn occluded(&self, _: &Ray) -> bool {
            self.single.fetch_add(1, Ordering::Relaxed);
            false
        }
        fn intersect_batch(&self, rays: &[Ray], hits: &mut [Option<Hit>], coherent: bool) {
            self.batched.fetch_add(rays.len(), Ordering::Relaxed);
            if coherent {
                self.coherent.fetch_add(rays.len(), Ordering::Relaxed);
            }
            hits.fill(hit());
        }
        fn occluded_batch(&self, rays: &[Ray], occ: &mut [bool], coherent: bool) {
            self.batched.fetch_add(rays.len(), Ordering::Relaxed);
            if coherent {
                self.coherent.fetch_add(rays.len(), Ordering::Relaxed);
            }
            occ.fill(false);
        }
        fn name(&self) -> String {
            "counting".into()
        }
    }

    #[test]
    fn replays_every_query_once_in_its_form_on_any_thread_count() {
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        let mut q = Queries::default();
        let mut start = 0;
        // 40 packets of 16 closest-hit rays (coherent), 30 single occlusion rays, 25 packets
        // of 8 occlusion rays (incoherent).
        let forms = (0..40)
            .map(|_| (16, false, true, true))
            .chain((0..30).map(|_| (1, true, false, false)))
            .chain((0..25).map(|_| (8, true, true, false)));
        for (len, occlusion, batch, coherent) in forms {
            q.queries.push(Query {
                start,
                len,
                occlusion,
                batch,
                coherent,
                packet: None,
            });
            q.rays.extend(std::iter::repeat_n(ray, len));
            start += len;
        }
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let t = Counting::default();
            // Every closest-hit ray hits, no occlusion ray is occluded.
            assert_eq!(replay(&t, &q, &pool), 640);
            assert_eq!(t.single.load(Ordering::Relaxed), 30);
            assert_eq!(t.batched.load(Ordering::Relaxed), 640 + 200);
            assert_eq!(t.coherent.load(Ordering::Relaxed), 640);
        }
    }
}
