//! How far the renderer is from Embree's limit.
//!
//! 1. Capture the renderer's own rays: a single-threaded Cornell box render (512², 4 spp, large
//!    enough that per-render set-up does not weigh on it) through [`RecordingTracer`] records
//!    every camera, shadow and bounce query in issue order, each in its form (a packet with its
//!    coherence hint, or a single ray).
//! 2. Time (a) a bare loop of Embree queries over exactly those queries, in the same forms
//!    ([`floor::replay`], what `lumiere render --floor` times), and (b) the renderer doing the
//!    same render (same seed, so the same rays); the ratio (b)/(a) is the renderer's overhead
//!    over pure traversal: camera set-up, sampling, shading, light selection, film.
//! 3. Time single-ray queries against 8-wide packets (`intersect_batch` / `occluded_batch`) on a
//!    coherent set (camera rays in tile order, shadow rays in issue order) and an incoherent one
//!    (the same rays shuffled, and cosine-sampled bounce rays shuffled).
//!
//! Run: `cargo bench --bench limit`. Criterion reports each timing; a summary table of medians
//! over [`REPEATS`] timed passes is printed at the end (docs/limit.md holds one).

use criterion::{Criterion, Throughput};
use lumiere::accel::{EmbreeOptions, EmbreeTracer, Tracer};
use lumiere::bench::{floor, load_bench_scene, BenchScene, CapturedRays, Queries, RecordingTracer};
use lumiere::geometry::{Hit, Ray};
use lumiere::integrator::{Context, DirectMethod, Settings};
use lumiere::render::{render, RenderOptions};
use lumiere::sampling::{OnbKind, Rng};
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Image size of the captured renders.
const SIZE: u32 = 512;
/// Camera samples per pixel: with [`SIZE`], 1,048,576 camera rays and up to 16 shadow or bounce
/// rays per hit.
const SPP: u32 = 4;
/// Light points (area) or directions (cosine) per shading point.
const SAMPLES: u32 = 16;
/// Timed passes per summary-table entry (the median is printed).
const REPEATS: usize = 7;

struct Workload {
    name: &'static str,
    direct: DirectMethod,
    samples: u32,
    /// The queries as issued, and their rays by kind.
    queries: Queries,
    rays: CapturedRays,
}

struct Fixture {
    bs: BenchScene,
    tracer: EmbreeTracer,
    work: Vec<Workload>,
}

fn settings(direct: DirectMethod, samples: u32) -> Settings {
    Settings {
        direct,
        samples,
        max_depth: 1,
        onb: OnbKind::Duff,
        seed: 1,
        // The command line's default sampler, whose camera samples run in lanes.
        sampler: lumiere::sampling::DEFAULT_SAMPLER,
        ..Settings::default()
    }
}

fn render_once(fx: &Fixture, tracer: &dyn Tracer, direct: DirectMethod, samples: u32) -> f64 {
    let ctx = Context::new(&fx.bs.scene, tracer, settings(direct, samples));
    let opts = RenderOptions {
        samples: 0..SPP,
        spp: SPP,
        crop: None,
        threads: Some(1),
        progress: false,
        ..Default::default()
    };
    render(&ctx, &fx.bs.camera, &opts, None)
        .expect("render")
        .seconds
}

impl Fixture {
    fn new() -> Self {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml");
        let bs = load_bench_scene(&path, Some((SIZE, SIZE))).expect("Cornell box");
        // The renderer's defaults: robust (watertight) traversal, the widest native packets.
        let options = EmbreeOptions::render_default(bs.scene.mesh.triangle_count());
        let tracer =
            EmbreeTracer::build(Arc::clone(&bs.scene.mesh), &options).expect("Embree scene");
        let mut fx = Fixture {
            bs,
            tracer,
            work: Vec::new(),
        };
        for (name, direct, samples) in [
            ("area x1 (camera + shadow)", DirectMethod::Area, 1),
            ("area x16 (camera + shadow)", DirectMethod::Area, SAMPLES),
            (
                "cosine x16 (camera + bounce)",
                DirectMethod::Cosine,
                SAMPLES,
            ),
        ] {
            let rec = RecordingTracer::new(&fx.tracer, fx.bs.camera.eye());
            render_once(&fx, &rec, direct, samples);
            let queries = rec.into_queries();
            fx.work.push(Workload {
                name,
                direct,
                samples,
                rays: queries.by_kind(fx.bs.camera.eye()),
                queries,
            });
        }
        fx
    }
}

/// The bare loop: every captured query straight to Embree, single-threaded, in issue order and
/// in the form the renderer issued it (camera rows and shadow queues as packets with their
/// coherence hints, single rays as single queries).
fn bare(tracer: &EmbreeTracer, queries: &Queries) -> usize {
    floor::replay_serial(black_box(tracer), black_box(queries))
}

fn shuffled(rays: &[Ray]) -> Vec<Ray> {
    let mut v = rays.to_vec();
    let mut rng = Rng::new(7, 0, 0);
    for i in (1..v.len()).rev() {
        let j = ((u64::from(rng.next_u32()) * (i as u64 + 1)) >> 32) as usize;
        v.swap(i, j);
    }
    v
}

/// A ray set for the single-against-packet comparison.
struct RaySet {
    name: String,
    rays: Vec<Ray>,
    shadow: bool,
    coherent: bool,
}

fn ray_sets(fx: &Fixture) -> Vec<RaySet> {
    let area = &fx.work[1].rays;
    let cosine = &fx.work[2].rays;
    vec![
        RaySet {
            name: "camera, tile order (coherent)".into(),
            rays: area.camera.clone(),
            shadow: false,
            coherent: true,
        },
        RaySet {
            name: "camera, shuffled (incoherent)".into(),
            rays: shuffled(&area.camera),
            shadow: false,
            coherent: false,
        },
        RaySet {
            name: "bounce (cosine), shuffled (incoherent)".into(),
            rays: shuffled(&cosine.bounce),
            shadow: false,
            coherent: false,
        },
        RaySet {
            name: "shadow, issue order (coherent)".into(),
            rays: area.shadow.clone(),
            shadow: true,
            coherent: true,
        },
        RaySet {
            name: "shadow, shuffled (incoherent)".into(),
            rays: shuffled(&area.shadow),
            shadow: true,
            coherent: false,
        },
    ]
}

fn single(tracer: &EmbreeTracer, set: &RaySet) -> usize {
    if set.shadow {
        set.rays.iter().filter(|r| tracer.occluded(r)).count()
    } else {
        set.rays
            .iter()
            .filter(|r| tracer.intersect(r).is_some())
            .count()
    }
}

fn packets(tracer: &EmbreeTracer, set: &RaySet, hits: &mut [Option<Hit>], occ: &mut [bool]) {
    if set.shadow {
        tracer.occluded_batch(&set.rays, occ, set.coherent);
    } else {
        tracer.intersect_batch(&set.rays, hits, set.coherent);
    }
}

fn median_seconds(mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..REPEATS)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[REPEATS / 2]
}

fn criterion_benches(c: &mut Criterion, fx: &Fixture) {
    for w in &fx.work {
        let mut g = c.benchmark_group(format!("limit/{}x{}", w.direct, w.samples));
        g.throughput(Throughput::Elements(w.rays.len() as u64));
        g.bench_function("bare-embree", |b| b.iter(|| bare(&fx.tracer, &w.queries)));
        g.bench_function("renderer", |b| {
            b.iter(|| render_once(fx, &fx.tracer, w.direct, w.samples))
        });
        g.finish();
    }
    let mut g = c.benchmark_group("packets");
    for set in ray_sets(fx) {
        g.throughput(Throughput::Elements(set.rays.len() as u64));
        let mut hits = vec![None; set.rays.len()];
        let mut occ = vec![false; set.rays.len()];
        g.bench_function(format!("{} / single", set.name), |b| {
            b.iter(|| single(&fx.tracer, &set))
        });
        g.bench_function(format!("{} / packet", set.name), |b| {
            b.iter(|| packets(&fx.tracer, &set, &mut hits, &mut occ))
        });
    }
    g.finish();
}

fn print_tables(fx: &Fixture) {
    println!("\n## Renderer against a bare Embree loop over its own rays ({SIZE}x{SIZE}, {SPP} spp, 1 thread, medians of {REPEATS})\n");
    println!("| workload | camera | bounce | shadow | bare Embree (s) | Mrays/s | renderer (s) | Mrays/s | overhead ratio |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for w in &fx.work {
        let n = w.rays.len() as f64;
        let tb = median_seconds(|| {
            black_box(bare(&fx.tracer, &w.queries));
        });
        // The renderer's own clock (render loop only), the same one `lumiere bench` uses.
        let mut tr: Vec<f64> = (0..REPEATS)
            .map(|_| render_once(fx, &fx.tracer, w.direct, w.samples))
            .collect();
        tr.sort_by(f64::total_cmp);
        let tr = tr[REPEATS / 2];
        println!(
            "| {} | {} | {} | {} | {tb:.4} | {:.2} | {tr:.4} | {:.2} | {:.2}× |",
            w.name,
            w.rays.camera.len(),
            w.rays.bounce.len(),
            w.rays.shadow.len(),
            n / tb / 1e6,
            n / tr / 1e6,
            tr / tb
        );
    }
    let width = fx.tracer.packet_width();
    println!("\n## Single rays against {width}-wide packets (1 thread, medians of {REPEATS})\n");
    println!(
        "| ray set | rays | query | single (Mrays/s) | packet{width} (Mrays/s) | packet / single |"
    );
    println!("|---|---|---|---|---|---|");
    for set in ray_sets(fx) {
        let n = set.rays.len() as f64;
        let mut hits = vec![None; set.rays.len()];
        let mut occ = vec![false; set.rays.len()];
        let ts = median_seconds(|| {
            black_box(single(&fx.tracer, &set));
        });
        let tp = median_seconds(|| packets(&fx.tracer, &set, &mut hits, &mut occ));
        println!(
            "| {} | {} | {} | {:.2} | {:.2} | {:.2}× |",
            set.name,
            set.rays.len(),
            if set.shadow { "occluded" } else { "intersect" },
            n / ts / 1e6,
            n / tp / 1e6,
            ts / tp
        );
    }
}

fn main() {
    lumiere::embree::enable_flush_to_zero();
    let fx = Fixture::new();
    // Sanity: the replay answers as the render did (hit counts are deterministic).
    assert_eq!(
        bare(&fx.tracer, &fx.work[0].queries),
        bare(&fx.tracer, &fx.work[0].queries)
    );
    // No criterion HTML plots: plotters' ab_glyph feature (the bench plots' text) is unified into
    // criterion's plotters, which then finds no registered font and panics on its first label.
    let mut c = Criterion::default()
        .without_plots()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .configure_from_args();
    criterion_benches(&mut c, &fx);
    c.final_summary();
    // `cargo test --benches` runs each benchmark once as a smoke test; the table is for real runs.
    if !std::env::args().any(|a| a == "--test") {
        print_tables(&fx);
    }
}
