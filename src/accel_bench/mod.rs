//! The acceleration-structure benchmark behind `lumiere bench-accel`: for each backend, build
//! setting and mesh size, the build time, the memory of the structure, and the single-thread
//! throughput (Mrays/s) of three seeded ray sets, traced one ray at a time and batched:
//!
//! - **camera**: coherent primary rays of a pinhole camera looking at the mesh, row by row;
//! - **random**: incoherent bounce rays, leaving random surface points in uniform directions;
//! - **shadow**: segments from random surface points to random point lights (`tfar` < 1).
//!
//! The ray sets are public so that the parity tests trace exactly the same rays. Builds use
//! every core (both Embree and `obvhs` build in parallel) and are timed by the wall clock;
//! tracing uses one thread and is timed by that thread's CPU time (the cores are shared with
//! other work here), so Mrays/s are per core. Every timing is the best of [`REPEATS`] passes.

#![forbid(unsafe_code)]

pub mod plot;

use crate::accel::{
    gen, AccelError, Backend, BvhQuality, EmbreeOptions, EmbreeTracer, ObvhsTracer, Tracer,
};
use crate::embree::{BuildQuality, SceneFlags};
use crate::geometry::{offset_ray_origin, Hit, Ray, TriangleMesh};
use crate::procstat::{peak_rss_bytes, thread_cpu_seconds};
use crate::sampling::{sample_uniform_triangle, triangle_point, Rng};
use glam::Vec3;
use std::io::{self, Write};
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// Passes over each ray set; the fastest counts (the others absorb cache warm-up and noise).
pub const REPEATS: usize = 3;
/// Camera resolution of the coherent set: 512² = 262 144 rays, enough for > 10 ms per pass.
pub const CAMERA_SIZE: u32 = 512;
/// Rays in the random and shadow sets (as many as the camera set).
pub const RAY_COUNT: usize = 1 << 18;
/// Seed of every ray set.
pub const SEED: u64 = 0x6c75_6d69;
/// Vertical field of view of the camera, in degrees: the mesh fills most of the frame.
const FOV_DEG: f32 = 40.0;

/// Centre and radius of a sphere around the mesh's vertices.
pub fn bounding_sphere(mesh: &TriangleMesh) -> (Vec3, f32) {
    let (lo, hi) = mesh.positions().iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let c = 0.5 * (lo + hi);
    (c, (0.5 * (hi - lo).length()).max(f32::MIN_POSITIVE))
}

/// Coherent primary rays, `width × height` in row-major order, from a pinhole camera at 2.5
/// radii from the mesh's centre; directions normalized.
pub fn camera_rays(mesh: &TriangleMesh, width: u32, height: u32) -> Vec<Ray> {
    let (c, r) = bounding_sphere(mesh);
    let eye = c + r * Vec3::new(0.9, 0.7, 2.2);
    let forward = (c - eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let half_h = (0.5 * FOV_DEG.to_radians()).tan();
    let half_w = half_h * width as f32 / height as f32;
    let mut rays = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let sx = (2.0 * (x as f32 + 0.5) / width as f32 - 1.0) * half_w;
            let sy = (1.0 - 2.0 * (y as f32 + 0.5) / height as f32) * half_h;
            rays.push(Ray::new(eye, (forward + sx * right + sy * up).normalize()));
        }
    }
    rays
}

/// A uniformly chosen triangle and a uniform point on it, with its unit geometric normal.
fn surface_sample(mesh: &TriangleMesh, rng: &mut Rng) -> (Vec3, Vec3) {
    let prim = (rng.next_u32() as usize % mesh.triangle_count()) as u32;
    let [a, b, c] = mesh.triangle(prim);
    let (beta, gamma) = sample_uniform_triangle(rng.next_2d());
    let n = (b - a).cross(c - a).normalize_or_zero();
    (triangle_point(a, b, c, beta, gamma), n)
}

/// `p` moved off its surface (normal `n`) to the side `towards` points to.
fn leave_towards(p: Vec3, n: Vec3, towards: Vec3) -> Vec3 {
    offset_ray_origin(p, if n.dot(towards) >= 0.0 { n } else { -n })
}

/// A direction uniform on the unit sphere.
fn uniform_direction(rng: &mut Rng) -> Vec3 {
    let z = 1.0 - 2.0 * rng.next_f32();
    let phi = std::f32::consts::TAU * rng.next_f32();
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// Incoherent bounce rays: `count` random surface points (offset outwards), uniform directions.
pub fn random_rays(mesh: &TriangleMesh, count: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Rng::new(seed, 1, 0);
    (0..count)
        .map(|_| {
            let d = uniform_direction(&mut rng);
            let (p, n) = surface_sample(mesh, &mut rng);
            Ray::new(leave_towards(p, n, d), d)
        })
        .collect()
}

/// Shadow segments: from random surface points to random lights on a sphere of two radii around
/// the mesh; `d` is the full segment and `tfar = 1 − 1e-4`, so the light itself is never hit.
pub fn shadow_rays(mesh: &TriangleMesh, count: usize, seed: u64) -> Vec<Ray> {
    let (c, r) = bounding_sphere(mesh);
    let mut rng = Rng::new(seed, 2, 0);
    (0..count)
        .map(|_| {
            let light = c + 2.0 * r * uniform_direction(&mut rng);
            let (p, n) = surface_sample(mesh, &mut rng);
            let o = leave_towards(p, n, light - p);
            Ray::segment(o, light - o, 0.0, 1.0 - 1e-4)
        })
        .collect()
}

/// One measured configuration: a backend with its build setting, on one mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchRow {
    /// `embree` or `bvh`.
    pub backend: Backend,
    /// The build setting: Embree's quality (`low`/`medium`/`high`, `+compact`), the BVH preset.
    pub variant: String,
    pub triangles: usize,
    pub build_s: f64,
    /// Bytes of the acceleration structure (Embree: `memory_in_use`; BVH: nodes and leaves).
    pub memory_bytes: usize,
    pub camera_mrays: f64,
    pub camera_batch_mrays: f64,
    pub random_mrays: f64,
    pub random_batch_mrays: f64,
    pub shadow_mrays: f64,
    pub shadow_batch_mrays: f64,
    /// Fraction of camera, random and shadow rays that hit (a cross-check between backends).
    pub hit_fractions: [f64; 3],
}

/// What [`bench_accel`] sweeps.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    /// Embree builds: quality and the compact flag.
    pub embree: Vec<(BuildQuality, bool)>,
    /// BVH presets.
    pub bvh: Vec<BvhQuality>,
    pub camera_size: u32,
    pub ray_count: usize,
    pub seed: u64,
}

impl Default for BenchConfig {
    fn default() -> Self {
        let mut embree = Vec::new();
        for q in [BuildQuality::Low, BuildQuality::Medium, BuildQuality::High] {
            for compact in [false, true] {
                embree.push((q, compact));
            }
        }
        Self {
            embree,
            bvh: vec![BvhQuality::Fast, BvhQuality::Medium],
            camera_size: CAMERA_SIZE,
            ray_count: RAY_COUNT,
            seed: SEED,
        }
    }
}

impl BenchConfig {
    /// The default sweep restricted to the named variants (`embree:medium`, `embree:low+compact`,
    /// `bvh:fast`, ...), in the default order; an unknown name is an error listing the known ones.
    /// An empty list keeps every variant.
    pub fn with_variants(names: &[String]) -> Result<Self, String> {
        let mut config = Self::default();
        if names.is_empty() {
            return Ok(config);
        }
        let embree_name = |&(q, compact): &(BuildQuality, bool)| {
            format!(
                "embree:{}{}",
                quality_name(q),
                if compact { "+compact" } else { "" }
            )
        };
        let bvh_name = |q: &BvhQuality| format!("obvhs:{}", q.name());
        let known: Vec<String> = config
            .embree
            .iter()
            .map(embree_name)
            .chain(config.bvh.iter().map(bvh_name))
            .collect();
        if let Some(bad) = names.iter().find(|n| !known.contains(n)) {
            return Err(format!(
                "unknown variant {bad:?}; known: {}",
                known.join(", ")
            ));
        }
        config.embree.retain(|e| names.contains(&embree_name(e)));
        config.bvh.retain(|b| names.contains(&bvh_name(b)));
        Ok(config)
    }
}

fn quality_name(q: BuildQuality) -> &'static str {
    match q {
        BuildQuality::Low => "low",
        BuildQuality::Medium => "medium",
        BuildQuality::High => "high",
    }
}

/// Best-of-[`REPEATS`] Mrays/s of `f` over `n` rays, in this thread's CPU time where the
/// kernel reports it (wall time otherwise); `f` returns a count that is kept alive.
fn mrays(n: usize, mut f: impl FnMut() -> usize) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut count = 0;
    for _ in 0..REPEATS {
        let cpu = thread_cpu_seconds();
        let start = Instant::now();
        count = std::hint::black_box(f());
        let wall = start.elapsed().as_secs_f64();
        let spent = match (cpu, thread_cpu_seconds()) {
            (Some(a), Some(b)) if b > a => b - a,
            _ => wall,
        };
        best = best.min(spent);
    }
    (n as f64 / best / 1e6, count)
}

fn measure(tracer: &dyn Tracer, sets: &[Vec<Ray>; 3], row: &mut BenchRow) {
    let [camera, random, shadow] = sets;
    let closest = |rays: &[Ray]| {
        rays.iter()
            .filter(|r| tracer.intersect(r).is_some())
            .count()
    };
    let mut hits: Vec<Option<Hit>> = vec![None; camera.len().max(random.len())];
    let mut batch = |rays: &[Ray], coherent: bool| {
        let out = &mut hits[..rays.len()];
        tracer.intersect_batch(rays, out, coherent);
        out.iter().filter(|h| h.is_some()).count()
    };
    let (m, c0) = mrays(camera.len(), || closest(camera));
    row.camera_mrays = m;
    row.camera_batch_mrays = mrays(camera.len(), || batch(camera, true)).0;
    let (m, c1) = mrays(random.len(), || closest(random));
    row.random_mrays = m;
    row.random_batch_mrays = mrays(random.len(), || batch(random, false)).0;
    let (m, c2) = mrays(shadow.len(), || {
        shadow.iter().filter(|r| tracer.occluded(r)).count()
    });
    row.shadow_mrays = m;
    let mut occ = vec![false; shadow.len()];
    row.shadow_batch_mrays = mrays(shadow.len(), || {
        tracer.occluded_batch(shadow, &mut occ, false);
        occ.iter().filter(|&&o| o).count()
    })
    .0;
    row.hit_fractions = [
        c0 as f64 / camera.len().max(1) as f64,
        c1 as f64 / random.len().max(1) as f64,
        c2 as f64 / shadow.len().max(1) as f64,
    ];
}

/// Measures every configuration of `config` on `mesh`, Embree's first, then the BVH's.
pub fn bench_accel(
    mesh: &Arc<TriangleMesh>,
    config: &BenchConfig,
) -> Result<Vec<BenchRow>, AccelError> {
    let sets = [
        camera_rays(mesh, config.camera_size, config.camera_size),
        random_rays(mesh, config.ray_count, config.seed),
        shadow_rays(mesh, config.ray_count, config.seed),
    ];
    let empty = |backend, variant: String| BenchRow {
        backend,
        variant,
        triangles: mesh.triangle_count(),
        build_s: 0.0,
        memory_bytes: 0,
        camera_mrays: 0.0,
        camera_batch_mrays: 0.0,
        random_mrays: 0.0,
        random_batch_mrays: 0.0,
        shadow_mrays: 0.0,
        shadow_batch_mrays: 0.0,
        hit_fractions: [0.0; 3],
    };
    let mut rows = Vec::new();
    for &(quality, compact) in &config.embree {
        let options = EmbreeOptions {
            quality,
            flags: SceneFlags {
                compact,
                robust: false,
            },
            ..EmbreeOptions::default()
        };
        let variant = format!(
            "{}{}",
            quality_name(quality),
            if compact { "+compact" } else { "" }
        );
        let mut row = empty(Backend::Embree, variant);
        let start = Instant::now();
        let tracer = EmbreeTracer::build(Arc::clone(mesh), &options)?;
        row.build_s = start.elapsed().as_secs_f64();
        row.memory_bytes = tracer.memory_bytes();
        measure(&tracer, &sets, &mut row);
        rows.push(row);
    }
    for &quality in &config.bvh {
        let mut row = empty(Backend::Obvhs, quality.name().to_owned());
        let start = Instant::now();
        let tracer = ObvhsTracer::build_with(Arc::clone(mesh), quality)?;
        row.build_s = start.elapsed().as_secs_f64();
        row.memory_bytes = tracer.memory_bytes();
        measure(&tracer, &sets, &mut row);
        rows.push(row);
    }
    Ok(rows)
}

/// Why `bench-accel` failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Accel(#[from] AccelError),
    #[error("writing {path}: {source}")]
    Io { path: String, source: io::Error },
}

/// The CSV header of [`write_csv`].
pub const CSV_HEADER: &str = "backend,variant,triangles,build_s,memory_bytes,bytes_per_triangle,\
camera_mrays,camera_batch_mrays,random_mrays,random_batch_mrays,shadow_mrays,shadow_batch_mrays,\
camera_hit_fraction,random_hit_fraction,shadow_hit_fraction";

fn bytes_per_tri(r: &BenchRow) -> f64 {
    r.memory_bytes as f64 / r.triangles.max(1) as f64
}

/// Writes the rows as CSV.
pub fn write_csv(rows: &[BenchRow], w: &mut impl Write) -> io::Result<()> {
    writeln!(w, "{CSV_HEADER}")?;
    for r in rows {
        writeln!(
            w,
            "{},{},{},{:.4},{},{:.1},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4}",
            r.backend,
            r.variant,
            r.triangles,
            r.build_s,
            r.memory_bytes,
            bytes_per_tri(r),
            r.camera_mrays,
            r.camera_batch_mrays,
            r.random_mrays,
            r.random_batch_mrays,
            r.shadow_mrays,
            r.shadow_batch_mrays,
            r.hit_fractions[0],
            r.hit_fractions[1],
            r.hit_fractions[2]
        )?;
    }
    Ok(())
}

/// Reads rows back from [`write_csv`]'s text (for plotting a finished run).
pub fn read_csv(text: &str) -> Result<Vec<BenchRow>, String> {
    let mut lines = text.lines();
    if lines.next() != Some(CSV_HEADER) {
        return Err("not a bench-accel CSV (header differs)".into());
    }
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let bad = |what: &str| format!("line {}: bad {what}", i + 2);
            let f: Vec<&str> = l.split(',').collect();
            if f.len() != 15 {
                return Err(bad("field count"));
            }
            let num = |k: usize| f[k].parse::<f64>().map_err(|_| bad(f[k]));
            Ok(BenchRow {
                backend: f[0].parse().map_err(|_| bad("backend"))?,
                variant: f[1].to_string(),
                triangles: f[2].parse().map_err(|_| bad("triangles"))?,
                build_s: num(3)?,
                memory_bytes: f[4].parse().map_err(|_| bad("memory"))?,
                camera_mrays: num(6)?,
                camera_batch_mrays: num(7)?,
                random_mrays: num(8)?,
                random_batch_mrays: num(9)?,
                shadow_mrays: num(10)?,
                shadow_batch_mrays: num(11)?,
                hit_fractions: [num(12)?, num(13)?, num(14)?],
            })
        })
        .collect()
}

/// Writes `accel.svg` (900×420) and `accel.png` (half size) of the rows into `out_dir`.
pub fn write_plots(rows: &[BenchRow], out_dir: &Path) -> Result<(), BenchError> {
    let err = |path: &Path, e: String| BenchError::Io {
        path: path.display().to_string(),
        source: io::Error::other(e),
    };
    let svg_path = out_dir.join("accel.svg");
    let svg = plot::svg(rows, (900, 420)).map_err(|e| err(&svg_path, e.to_string()))?;
    std::fs::write(&svg_path, svg).map_err(|e| err(&svg_path, e.to_string()))?;
    let png_path = out_dir.join("accel.png");
    let png = plot::png(rows, (600, 280)).map_err(|e| err(&png_path, e.to_string()))?;
    std::fs::write(&png_path, png).map_err(|e| err(&png_path, e.to_string()))?;
    Ok(())
}

/// Writes the rows as a Markdown table, then, per size, the ratio of Embree's default build
/// (`medium`) to the BVH's default (`medium`) for each ray kind.
pub fn write_markdown(rows: &[BenchRow], w: &mut impl Write) -> io::Result<()> {
    writeln!(
        w,
        "| backend | variant | triangles | build s | MiB | B/tri | camera | camera batch | random | \
         random batch | shadow | shadow batch |"
    )?;
    writeln!(w, "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")?;
    for r in rows {
        writeln!(
            w,
            "| {} | {} | {} | {:.3} | {:.1} | {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
            r.backend,
            r.variant,
            r.triangles,
            r.build_s,
            r.memory_bytes as f64 / (1 << 20) as f64,
            bytes_per_tri(r),
            r.camera_mrays,
            r.camera_batch_mrays,
            r.random_mrays,
            r.random_batch_mrays,
            r.shadow_mrays,
            r.shadow_batch_mrays
        )?;
    }
    writeln!(w)?;
    writeln!(
        w,
        "Embree `medium` / BVH `medium` (throughput ratio; build-time ratio is BVH / Embree):\n"
    )?;
    writeln!(
        w,
        "| triangles | camera | camera batch | random | random batch | shadow | shadow batch | build (BVH/Embree) |"
    )?;
    writeln!(w, "|--:|--:|--:|--:|--:|--:|--:|--:|")?;
    let mut sizes: Vec<usize> = rows.iter().map(|r| r.triangles).collect();
    sizes.dedup();
    for n in sizes {
        let find = |b: Backend| {
            rows.iter()
                .find(|r| r.triangles == n && r.backend == b && r.variant == "medium")
        };
        if let (Some(e), Some(b)) = (find(Backend::Embree), find(Backend::Obvhs)) {
            let q = |x: f64, y: f64| x / y;
            writeln!(
                w,
                "| {n} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                q(e.camera_mrays, b.camera_mrays),
                q(e.camera_batch_mrays, b.camera_batch_mrays),
                q(e.random_mrays, b.random_mrays),
                q(e.random_batch_mrays, b.random_batch_mrays),
                q(e.shadow_mrays, b.shadow_mrays),
                q(e.shadow_batch_mrays, b.shadow_batch_mrays),
                q(b.build_s, e.build_s)
            )?;
        }
    }
    Ok(())
}

/// `lumiere bench-accel`: generates a displaced sphere of each size (see [`gen`]),
/// benchmarks every configuration of [`BenchConfig::default`], and writes `accel.csv` and
/// `accel.md` into `out_dir` (created if missing). Progress goes to stderr.
pub fn run_bench_accel(sizes: &[usize], out_dir: &Path) -> Result<Vec<BenchRow>, BenchError> {
    run_bench_accel_with(sizes, out_dir, &BenchConfig::default())
}

/// [`run_bench_accel`] with another sweep (e.g. [`BenchConfig::with_variants`]).
pub fn run_bench_accel_with(
    sizes: &[usize],
    out_dir: &Path,
    config: &BenchConfig,
) -> Result<Vec<BenchRow>, BenchError> {
    let io_err = |path: &Path| {
        let path = path.display().to_string();
        move |source| BenchError::Io { path, source }
    };
    std::fs::create_dir_all(out_dir).map_err(io_err(out_dir))?;
    let mut rows = Vec::new();
    for &n in sizes {
        let start = Instant::now();
        let mesh = Arc::new(gen::displaced_sphere(n));
        eprintln!(
            "bench-accel: {} triangles generated in {:.2} s",
            mesh.triangle_count(),
            start.elapsed().as_secs_f64()
        );
        for row in bench_accel(&mesh, config)? {
            eprintln!(
                "bench-accel: {:>6} {:<15} build {:>8.3} s  camera {:>6.2}  random {:>6.2}  shadow {:>6.2} Mrays/s",
                row.backend.name(),
                row.variant,
                row.build_s,
                row.camera_mrays,
                row.random_mrays,
                row.shadow_mrays
            );
            rows.push(row);
        }
    }
    let csv = out_dir.join("accel.csv");
    let mut buf = Vec::new();
    write_csv(&rows, &mut buf).map_err(io_err(&csv))?;
    std::fs::write(&csv, &buf).map_err(io_err(&csv))?;
    let md = out_dir.join("accel.md");
    let mut buf = Vec::new();
    write_markdown(&rows, &mut buf).map_err(io_err(&md))?;
    if let Some(peak) = peak_rss_bytes() {
        writeln!(
            buf,
            "\nPeak resident memory of the run: {:.1} MiB.",
            peak as f64 / (1 << 20) as f64
        )
        .map_err(io_err(&md))?;
    }
    std::fs::write(&md, &buf).map_err(io_err(&md))?;
    write_plots(&rows, out_dir)?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_sets_are_seeded_and_sized() {
        let mesh = gen::displaced_sphere(1_000);
        assert_eq!(camera_rays(&mesh, 8, 4).len(), 32);
        assert_eq!(random_rays(&mesh, 100, 1), random_rays(&mesh, 100, 1));
        assert_ne!(random_rays(&mesh, 100, 1), random_rays(&mesh, 100, 2));
        let s = shadow_rays(&mesh, 100, 1);
        assert!(s.iter().all(|r| r.tfar < 1.0 && r.d.length() > 1.0));
    }

    #[test]
    fn variants_restrict_the_sweep_and_unknown_names_fail() {
        let all = BenchConfig::with_variants(&[]).unwrap();
        assert_eq!((all.embree.len(), all.bvh.len()), (6, 2));
        let names = ["obvhs:medium".to_string(), "embree:medium".to_string()];
        let some = BenchConfig::with_variants(&names).unwrap();
        assert_eq!(some.embree, vec![(BuildQuality::Medium, false)]);
        assert_eq!(some.bvh, vec![BvhQuality::Medium]);
        let c = BenchConfig::with_variants(&["embree:low+compact".to_string()]).unwrap();
        assert_eq!(
            (c.embree, c.bvh.len()),
            (vec![(BuildQuality::Low, true)], 0)
        );
        let e = BenchConfig::with_variants(&["embree:ultra".to_string()]).unwrap_err();
        assert!(
            e.contains("embree:ultra") && e.contains("obvhs:fast"),
            "{e}"
        );
    }

    #[test]
    fn markdown_has_a_row_per_configuration_and_a_ratio_per_size() {
        let mesh = Arc::new(gen::displaced_sphere(2_000));
        let config = BenchConfig {
            embree: vec![(BuildQuality::Medium, false)],
            bvh: vec![BvhQuality::Medium],
            camera_size: 16,
            ray_count: 256,
            seed: 3,
        };
        let rows = bench_accel(&mesh, &config).unwrap();
        assert_eq!(rows.len(), 2);
        // Same rays, same mesh: both backends see the same fraction of hits.
        for k in 0..3 {
            assert!((rows[0].hit_fractions[k] - rows[1].hit_fractions[k]).abs() < 0.01);
        }
        let mut md = Vec::new();
        write_markdown(&rows, &mut md).unwrap();
        let md = String::from_utf8(md).unwrap();
        let n = rows[0].triangles;
        // One table row per configuration, one ratio row per size.
        assert_eq!(md.matches(&format!("| {n} |")).count(), 3, "{md}");
        let mut csv = Vec::new();
        write_csv(&rows, &mut csv).unwrap();
        let csv = String::from_utf8(csv).unwrap();
        assert_eq!(csv.lines().count(), 3);
        // The CSV reads back (to the printed precision).
        let back = read_csv(&csv).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!((back[1].backend, back[1].triangles), (Backend::Obvhs, n));
        assert!((back[0].camera_mrays - rows[0].camera_mrays).abs() < 1e-3);
        assert!(read_csv("a,b\n").is_err());
    }
}
