//! The acceleration-structure benchmark behind `lumiere bench-accel`: every backend on the same
//! rays of the same mesh (generated displaced spheres of the given sizes, or a mesh file):
//!
//! - **build** time with 1 and 2 threads (wall clock; the median of [`BenchConfig::build_passes`]
//!   builds; Embree gets a device with `threads=N`, the rayon builders a pool of N threads;
//!   parry builds sequentially, so its two figures time the same work) and the structure's
//!   bytes per triangle ([`Tracer::memory_bytes`]; the mesh itself is not counted);
//! - **tracing** throughput per ray kind ([`rays`]: camera, ambient occlusion, and the shadow and
//!   bounce rays of a real render), one thread, timed by the thread's CPU time, the median of
//!   [`BenchConfig::passes`] passes with the slowest and fastest beside it; single rays through
//!   `intersect` / `occluded`, and where a backend has packets (Embree: 16 or 8 wide), the
//!   batched queries too;
//! - **parity** with Embree on every closest-hit and occlusion ray ([`parity()`],
//!   [`mod@parity`]).
//!
//! Embree is built as `medium` (its default quality) with the robust flag, at every size (the
//! renderer's `auto` switches to a Morton, compact build from 4·10^6 triangles: see
//! `docs/large-meshes.md`); the pure-Rust backends with their defaults. Embree's hits are the
//! reference of the parity check and the origin of the AO rays and the captured render.

#![forbid(unsafe_code)]

pub mod parity;
pub mod plot;
pub mod rays;
pub mod report;

pub use self::parity::{parity, Parity};
pub use self::rays::{
    ao_rays, bounding_sphere, camera_rays, capture, mesh_scene, random_rays, shadow_rays,
};

use crate::accel::{self, AccelError, Backend, EmbreeOptions, Tracer};
use crate::embree::{BuildQuality, SceneFlags};
use crate::geometry::{Hit, Ray, TriangleMesh};
use crate::procstat::thread_cpu_seconds;
use crate::scene::{Camera, Scene};
use std::sync::Arc;
use std::time::Instant;

/// Seed of every ray set.
pub const SEED: u64 = 0x6c75_6d69;

/// A ray kind of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RayKind {
    Camera,
    Ao,
    Shadow,
    Bounce,
}

impl RayKind {
    pub const ALL: [RayKind; 4] = [Self::Camera, Self::Ao, Self::Shadow, Self::Bounce];

    pub const fn name(self) -> &'static str {
        match self {
            Self::Camera => "camera",
            Self::Ao => "ao",
            Self::Shadow => "shadow",
            Self::Bounce => "bounce",
        }
    }

    /// Closest-hit rays (else occlusion, any hit).
    pub const fn closest(self) -> bool {
        matches!(self, Self::Camera | Self::Bounce)
    }

    /// Whether neighbouring rays are similar (the packet hint).
    pub const fn coherent(self) -> bool {
        matches!(self, Self::Camera)
    }
}

impl std::str::FromStr for RayKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown ray kind {s:?}"))
    }
}

/// What to measure.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    pub backends: Vec<Backend>,
    /// Side of the square camera image (camera rays; AO rays start from its hits).
    pub camera_size: u32,
    /// Side of the captured render's image (its shadow and bounce rays).
    pub capture_size: u32,
    /// Timed passes over each ray set (the median is reported).
    pub passes: usize,
    /// Builds per thread count (the median is reported).
    pub build_passes: usize,
    /// Thread counts of the builds.
    pub build_threads: Vec<usize>,
    pub seed: u64,
}

impl Default for BenchConfig {
    fn default() -> Self {
        Self {
            backends: Backend::ALL.to_vec(),
            camera_size: 512,
            capture_size: 512,
            passes: 3,
            build_passes: 3,
            build_threads: vec![1, 2],
            seed: SEED,
        }
    }
}

/// The median, fastest and slowest of some passes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    /// Of `values` (not empty).
    pub fn of(mut values: Vec<f64>) -> Self {
        values.sort_by(f64::total_cmp);
        let n = values.len();
        let median = if n % 2 == 1 {
            values[n / 2]
        } else {
            0.5 * (values[n / 2 - 1] + values[n / 2])
        };
        Self {
            median,
            min: values[0],
            max: values[n - 1],
        }
    }
}

/// One backend's build on one mesh with a given thread count.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildRow {
    pub backend: Backend,
    pub triangles: usize,
    pub threads: usize,
    /// Seconds.
    pub seconds: Spread,
    pub bytes: usize,
}

/// One backend's throughput on one ray kind, single rays or packets.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceRow {
    pub backend: Backend,
    pub triangles: usize,
    pub kind: RayKind,
    pub packets: bool,
    pub rays: usize,
    /// Mrays/s per core (rays over the pass's thread CPU time).
    pub mrays: Spread,
    /// Fraction of the rays that hit (closest hit) or are blocked (occlusion).
    pub hit_fraction: f64,
}

/// One backend's parity with Embree on one ray kind.
#[derive(Clone, Debug)]
pub struct ParityRow {
    pub backend: Backend,
    pub triangles: usize,
    pub kind: RayKind,
    pub parity: Parity,
}

/// Everything measured on one mesh.
#[derive(Clone, Debug, Default)]
pub struct MeshResult {
    /// The mesh's name: its triangle count, or the file it came from.
    pub label: String,
    pub triangles: usize,
    pub rays: Vec<(RayKind, usize)>,
    pub builds: Vec<BuildRow>,
    pub traces: Vec<TraceRow>,
    pub parity: Vec<ParityRow>,
}

/// Why `bench-accel` failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Accel(#[from] AccelError),
    #[error("capturing the render's rays: {0}")]
    Capture(String),
    #[error("a thread pool of {0} threads: {1}")]
    Pool(usize, String),
    #[error("writing {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

/// Embree as the harness builds it: `medium`, robust, not compact; `threads` build threads.
pub fn embree_options(threads: Option<usize>) -> EmbreeOptions {
    EmbreeOptions {
        config: threads.map_or_else(String::new, |t| format!("threads={t}")),
        quality: BuildQuality::Medium,
        flags: SceneFlags {
            compact: false,
            robust: true,
        },
        ..EmbreeOptions::default()
    }
}

/// Builds `backend` over `mesh` with `threads` threads (Embree's device, a rayon pool for the
/// others).
pub fn build_with_threads(
    backend: Backend,
    mesh: &Arc<TriangleMesh>,
    threads: usize,
) -> Result<Box<dyn Tracer>, BenchError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| BenchError::Pool(threads, e.to_string()))?;
    let options = embree_options(Some(threads));
    Ok(pool.install(|| accel::build(backend, Arc::clone(mesh), &options))?)
}

/// Runs `f` `passes` times and returns the Mrays/s of each pass over `n` rays, by this thread's
/// CPU time where the kernel reports it (wall time otherwise), and `f`'s last count.
fn time_passes(n: usize, passes: usize, mut f: impl FnMut() -> usize) -> (Spread, usize) {
    let mut rates = Vec::with_capacity(passes);
    let mut count = 0;
    for _ in 0..passes.max(1) {
        let cpu = thread_cpu_seconds();
        let start = Instant::now();
        count = std::hint::black_box(f());
        let wall = start.elapsed().as_secs_f64();
        let spent = match (cpu, thread_cpu_seconds()) {
            (Some(a), Some(b)) if b > a => b - a,
            _ => wall,
        };
        rates.push(n as f64 / spent.max(1e-9) / 1e6);
    }
    (Spread::of(rates), count)
}

/// Times one tracer on one ray set, single rays and (when `packets`) batched.
fn trace_rows(
    backend: Backend,
    triangles: usize,
    tracer: &dyn Tracer,
    kind: RayKind,
    rays: &[Ray],
    passes: usize,
    packets: bool,
) -> Vec<TraceRow> {
    let n = rays.len();
    let row = |packets, (mrays, count): (Spread, usize)| TraceRow {
        backend,
        triangles,
        kind,
        packets,
        rays: n,
        mrays,
        hit_fraction: count as f64 / n.max(1) as f64,
    };
    let mut out = Vec::new();
    if kind.closest() {
        out.push(row(
            false,
            time_passes(n, passes, || {
                rays.iter()
                    .filter(|r| tracer.intersect(r).is_some())
                    .count()
            }),
        ));
        if packets {
            let mut hits: Vec<Option<Hit>> = vec![None; n];
            out.push(row(
                true,
                time_passes(n, passes, || {
                    tracer.intersect_batch(rays, &mut hits, kind.coherent());
                    hits.iter().filter(|h| h.is_some()).count()
                }),
            ));
        }
    } else {
        out.push(row(
            false,
            time_passes(n, passes, || {
                rays.iter().filter(|r| tracer.occluded(r)).count()
            }),
        ));
        if packets {
            let mut occ = vec![false; n];
            out.push(row(
                true,
                time_passes(n, passes, || {
                    tracer.occluded_batch(rays, &mut occ, kind.coherent());
                    occ.iter().filter(|&&o| o).count()
                }),
            ));
        }
    }
    out
}

/// The ray sets of one mesh: camera rays, AO rays from Embree's camera hits, and the shadow and
/// bounce rays of a render of `scene` through `camera` with Embree.
pub fn ray_sets(
    mesh: &TriangleMesh,
    scene: &Scene,
    camera: &Camera,
    embree: &dyn Tracer,
    config: &BenchConfig,
) -> Result<Vec<(RayKind, Vec<Ray>)>, BenchError> {
    let cam = camera_rays(mesh, config.camera_size, config.camera_size);
    let ao = ao_rays(embree, &cam, config.seed);
    let captured = capture(scene, camera, embree, config.seed).map_err(BenchError::Capture)?;
    Ok(vec![
        (RayKind::Camera, cam),
        (RayKind::Ao, ao),
        (RayKind::Shadow, captured.shadow),
        (RayKind::Bounce, captured.bounce),
    ])
}

/// Measures every backend of `config` on `mesh`, rendered for the capture as `scene` through
/// `camera`. `label` names the mesh; progress goes to stderr.
pub fn bench_mesh(
    label: &str,
    mesh: &Arc<TriangleMesh>,
    scene: &Scene,
    camera: &Camera,
    config: &BenchConfig,
) -> Result<MeshResult, BenchError> {
    let triangles = mesh.triangle_count();
    let reference = accel::build(Backend::Embree, Arc::clone(mesh), &embree_options(None))?;
    let sets = ray_sets(mesh, scene, camera, reference.as_ref(), config)?;
    let mut result = MeshResult {
        label: label.to_owned(),
        triangles,
        rays: sets.iter().map(|(k, r)| (*k, r.len())).collect(),
        ..MeshResult::default()
    };
    eprintln!(
        "bench-accel: {label}: {triangles} triangles; rays: {}",
        result
            .rays
            .iter()
            .map(|(k, n)| format!("{} {n}", k.name()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for &backend in &config.backends {
        let mut tracer = None;
        for &threads in &config.build_threads {
            let mut secs = Vec::new();
            for _ in 0..config.build_passes.max(1) {
                drop(tracer.take());
                let start = Instant::now();
                let t = build_with_threads(backend, mesh, threads)?;
                secs.push(start.elapsed().as_secs_f64());
                tracer = Some(t);
            }
            let bytes = tracer.as_ref().and_then(|t| t.memory_bytes()).unwrap_or(0);
            let seconds = Spread::of(secs);
            eprintln!(
                "bench-accel: {label} {:<11} build {threads} thread(s) {:>8.3} s  {:>6.1} B/tri",
                backend.name(),
                seconds.median,
                bytes as f64 / triangles.max(1) as f64
            );
            result.builds.push(BuildRow {
                backend,
                triangles,
                threads,
                seconds,
                bytes,
            });
        }
        let tracer = match tracer {
            Some(t) => t,
            None => build_with_threads(backend, mesh, 1)?,
        };
        for (kind, rays) in &sets {
            let rows = trace_rows(
                backend,
                triangles,
                tracer.as_ref(),
                *kind,
                rays,
                config.passes,
                backend == Backend::Embree,
            );
            for r in &rows {
                eprintln!(
                    "bench-accel: {label} {:<11} {:<7}{} {:>7.3} Mrays/s ({:.3}..{:.3})",
                    backend.name(),
                    kind.name(),
                    if r.packets { " packets" } else { "" },
                    r.mrays.median,
                    r.mrays.min,
                    r.mrays.max
                );
            }
            result.traces.extend(rows);
            if backend != Backend::Embree {
                let p = parity(
                    kind.name(),
                    rays,
                    kind.closest(),
                    reference.as_ref(),
                    tracer.as_ref(),
                );
                result.parity.push(ParityRow {
                    backend,
                    triangles,
                    kind: *kind,
                    parity: p,
                });
            }
        }
    }
    Ok(result)
}

/// [`bench_mesh`] on a generated displaced sphere of about `n` triangles.
pub fn bench_size(n: usize, config: &BenchConfig) -> Result<MeshResult, BenchError> {
    let start = Instant::now();
    let mesh = Arc::new(accel::gen::displaced_sphere(n));
    eprintln!(
        "bench-accel: {} triangles generated in {:.2} s",
        mesh.triangle_count(),
        start.elapsed().as_secs_f64()
    );
    let (scene, camera) =
        mesh_scene(Arc::clone(&mesh), config.capture_size).map_err(BenchError::Capture)?;
    bench_mesh(&n.to_string(), &mesh, &scene, &camera, config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_sets_are_seeded_and_sized() {
        let mesh = accel::gen::displaced_sphere(1_000);
        assert_eq!(camera_rays(&mesh, 8, 4).len(), 32);
        assert_eq!(random_rays(&mesh, 100, 1), random_rays(&mesh, 100, 1));
        assert_ne!(random_rays(&mesh, 100, 1), random_rays(&mesh, 100, 2));
        let s = shadow_rays(&mesh, 100, 1);
        assert!(s.iter().all(|r| r.tfar < 1.0 && r.d.length() > 1.0));
    }

    #[test]
    fn spread_is_median_min_max() {
        let s = Spread::of(vec![3.0, 1.0, 2.0]);
        assert_eq!((s.median, s.min, s.max), (2.0, 1.0, 3.0));
        assert_eq!(Spread::of(vec![4.0, 1.0, 2.0, 3.0]).median, 2.5);
    }

    /// A small sweep: every kind is measured for every backend, Embree also in packets; the
    /// captured render yields shadow and bounce rays; every backend agrees with Embree.
    #[test]
    fn a_small_sweep_measures_every_backend_and_kind() {
        let config = BenchConfig {
            camera_size: 24,
            capture_size: 24,
            passes: 1,
            build_passes: 1,
            build_threads: vec![1],
            ..BenchConfig::default()
        };
        let r = bench_size(3_000, &config).unwrap();
        assert!(r.rays.iter().all(|&(_, n)| n > 100), "{:?}", r.rays);
        let backends = Backend::ALL.len();
        assert_eq!(r.builds.len(), backends);
        assert_eq!(r.traces.len(), (backends + 1) * RayKind::ALL.len());
        assert_eq!(r.parity.len(), (backends - 1) * RayKind::ALL.len());
        for p in &r.parity {
            assert!(
                p.parity.fraction() >= 0.9999,
                "{} {}: {:?}",
                p.backend,
                p.kind.name(),
                p.parity
            );
        }
        // The same rays: every backend sees the same fraction of hits as Embree.
        for t in &r.traces {
            let e = r
                .traces
                .iter()
                .find(|e| e.backend == Backend::Embree && e.kind == t.kind && !e.packets)
                .unwrap();
            assert!((t.hit_fraction - e.hit_fraction).abs() < 1e-3, "{t:?}");
        }
    }
}
