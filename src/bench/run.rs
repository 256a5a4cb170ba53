//! The measurement loop: references, runs, and the files they become.

use super::config::{BenchArgs, BenchConfig, ReferenceSpec};
use super::sheet::{write_sheet, Tile};
use super::summary::{curves, summary_markdown, SummaryContext};
use super::{csv::write_csv, plot::write_plots, BenchError, Row};
use crate::accel::{EmbreeOptions, EmbreeTracer, Tracer};
use crate::film::{read_image, write_image, Image};
use crate::fsutil::write_atomic;
use crate::integrator::{Context, DirectMethod, Settings};
use crate::metrics::{compare_with, CompareOptions};
use crate::render::{render, RenderOptions};
use crate::sampling::{OnbKind, SamplerKind};
use crate::scene::{load_mesh, Camera, LoadOptions, Scene, SceneFile};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Image size when neither the command line nor the scene file gives one.
pub const DEFAULT_SIZE: (u32, u32) = (128, 128);

/// What a finished bench wrote.
#[derive(Debug)]
pub struct BenchOutput {
    pub rows: Vec<Row>,
    pub out_dir: PathBuf,
    /// The contact sheet's time budget.
    pub equal_time: f64,
}

/// Resolves `args` and runs the bench.
pub fn run(args: &BenchArgs) -> Result<BenchOutput, BenchError> {
    run_config(&args.resolve()?)
}

/// A loaded scene with the camera the bench renders through.
pub struct BenchScene {
    pub scene: Scene,
    pub camera: Camera,
}

/// Loads a `.toml` scene file (its camera and size) or an `.obj` (a camera looking along +z at
/// the bounds' centre, as `lumiere render` places it).
pub fn load_bench_scene(path: &Path, size: Option<(u32, u32)>) -> Result<BenchScene, BenchError> {
    let is_toml = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    let file = if is_toml {
        Some(SceneFile::load(path)?)
    } else {
        None
    };
    let scene = match &file {
        Some(f) => f.load_scene(&f.load_options())?,
        None => load_mesh(path, &LoadOptions::default())?,
    };
    let (cam, rs) = file.map(|f| (f.camera, f.render)).unwrap_or_default();
    let (w, h) = size.unwrap_or((
        rs.width.unwrap_or(DEFAULT_SIZE.0),
        rs.height.unwrap_or(DEFAULT_SIZE.1),
    ));
    let (bmin, bmax) = (scene.bounds_min, scene.bounds_max);
    let centre = (bmin + bmax) * 0.5;
    let eye = cam.eye.map_or(
        centre - Vec3::Z * (bmax - bmin).length().max(1e-3) * 1.5,
        Vec3::from,
    );
    let look_at = cam.look_at.map_or(centre, Vec3::from);
    let up = cam.up.map_or(Vec3::Y, Vec3::from);
    let camera = Camera::look_at(eye, look_at, up, cam.fov.unwrap_or(40.0), w, h)?;
    Ok(BenchScene { scene, camera })
}

struct Renderer<'a> {
    scene: &'a Scene,
    camera: &'a Camera,
    tracer: &'a dyn Tracer,
    spp: u32,
    threads: Option<usize>,
}

struct Run {
    image: Image,
    seconds: f64,
    rays: u64,
    threads: usize,
}

impl Renderer<'_> {
    fn render(
        &self,
        direct: DirectMethod,
        samples: u32,
        seed: u64,
        sampler: SamplerKind,
    ) -> Result<Run, BenchError> {
        let settings = Settings {
            direct,
            samples,
            max_depth: 1,
            onb: OnbKind::Duff,
            seed,
            russian_roulette: true,
            sampler,
        };
        let ctx = Context::new(self.scene, self.tracer, settings);
        let opts = RenderOptions {
            samples: 0..self.spp,
            spp: self.spp,
            crop: None,
            threads: self.threads,
            progress: false,
            ..Default::default()
        };
        let out = render(&ctx, self.camera, &opts, None)?;
        Ok(Run {
            image: out.film.to_image(),
            seconds: out.seconds,
            rays: out.stats.rays(),
            threads: out.threads,
        })
    }
}

/// Runs a resolved bench.
pub fn run_config(cfg: &BenchConfig) -> Result<BenchOutput, BenchError> {
    std::fs::create_dir_all(&cfg.out_dir).map_err(|e| BenchError::io(&cfg.out_dir, e))?;
    let say = |m: String| {
        if !cfg.quiet {
            eprintln!("{m}");
        }
    };
    let bs = load_bench_scene(&cfg.scene, cfg.size)?;
    for w in &bs.scene.warnings {
        say(format!("warning: {w}"));
    }
    let (width, height) = (bs.camera.width(), bs.camera.height());
    // The renderer's own build (robust, auto quality), so times match `lumiere render`'s.
    let options = EmbreeOptions::render_default(bs.scene.triangle_count());
    let tracer = match bs.scene.geometry.as_single() {
        Some(mesh) => EmbreeTracer::build(Arc::clone(mesh), &options)?,
        None => EmbreeTracer::build_instances(&bs.scene.geometry, &options)?,
    };
    let r = Renderer {
        scene: &bs.scene,
        camera: &bs.camera,
        tracer: &tracer,
        spp: cfg.spp,
        threads: cfg.threads,
    };
    let stem = cfg
        .scene
        .file_stem()
        .map_or_else(|| "scene".to_string(), |s| s.to_string_lossy().into_owned());

    let loaded_reference = match &cfg.reference {
        ReferenceSpec::File(p) => Some(read_image(p)?),
        ReferenceSpec::Render { .. } => None,
    };
    // The reference of a seed is rendered with the sampler of the runs it is compared with, so
    // that both share their camera rays (the jitter is drawn from the same dimensions).
    let reference_for = |seed: u64, sampler: SamplerKind| -> Result<Image, BenchError> {
        if let Some(im) = &loaded_reference {
            return Ok(im.clone());
        }
        let ReferenceSpec::Render { samples } = cfg.reference else {
            unreachable!("a file reference is loaded above");
        };
        let path = cfg.out_dir.join(format!(
            "reference-{stem}-{width}x{height}-spp{}-seed{seed}-area{samples}-{sampler}.pfm",
            cfg.spp
        ));
        if let Ok(im) = read_image(&path) {
            if (im.width, im.height) == (width, height) {
                say(format!("reference: cached {}", path.display()));
                return Ok(im);
            }
        }
        say(format!(
            "reference: area, N = {samples}, seed {seed} -> {}",
            path.display()
        ));
        let run = r.render(DirectMethod::Area, samples, seed, sampler)?;
        write_image(&path, &run.image, 0.0)?;
        say(format!("reference: {:.1} s", run.seconds));
        Ok(run.image)
    };

    // One untimed render so the first timed run does not pay for cold caches.
    r.render(
        cfg.estimators[0],
        cfg.ladder[0],
        cfg.seeds[0],
        cfg.samplers[0],
    )?;

    let opts = CompareOptions::default();
    let mut rows = Vec::new();
    let mut kept: Vec<(DirectMethod, u32, f64, f64, Image)> = Vec::new();
    let mut threads = 1;
    // With several samplers a curve is an (estimator, sampler) pair.
    let label = |m: DirectMethod, k: SamplerKind| {
        if cfg.samplers.len() > 1 {
            format!("{} ({k})", m.name())
        } else {
            m.name().to_string()
        }
    };
    for (si, &seed) in cfg.seeds.iter().enumerate() {
        for &k in &cfg.samplers {
            let reference = reference_for(seed, k)?;
            for &m in &cfg.estimators {
                for &n in &cfg.ladder {
                    let run = r.render(m, n, seed, k)?;
                    threads = run.threads;
                    let metrics = compare_with(&run.image, &reference, &opts)?;
                    let row = Row {
                        estimator: label(m, k),
                        samples: n,
                        spp: cfg.spp,
                        seed,
                        seconds: run.seconds,
                        rays: run.rays,
                        rmse: metrics.rmse,
                        relmse: metrics.rel_mse,
                        flip: metrics.flip.unwrap_or(f64::NAN),
                    };
                    say(format!(
                        "{:>17} N={n:<5} seed {seed}: {:8.3} s {:>11} rays  relMSE {:.3e}",
                        row.estimator, row.seconds, row.rays, row.relmse
                    ));
                    if si == 0 && k == cfg.samplers[0] {
                        kept.push((m, n, run.seconds, row.relmse, run.image));
                    }
                    rows.push(row);
                }
            }
        }
    }

    let out = &cfg.out_dir;
    write_csv(&out.join("results.csv"), &rows)?;
    let cs = curves(&rows);
    let title = format!(
        "{stem}: relMSE against render time ({width}x{height}, {} spp, {} seed{})",
        cfg.spp,
        cfg.seeds.len(),
        if cfg.seeds.len() == 1 { "" } else { "s" }
    );
    write_plots(out, &cs, cfg.target_relmse, &title)?;

    // Equal time: by default the fastest estimator's top rung, a budget every estimator's
    // ladder reaches.
    let equal_time = cfg.equal_time.unwrap_or_else(|| {
        cfg.estimators
            .iter()
            .filter_map(|&m| {
                kept.iter()
                    .filter(|k| k.0 == m)
                    .map(|k| k.2)
                    .reduce(f64::max)
            })
            .fold(f64::INFINITY, f64::min)
    });
    let tiles: Vec<Tile> = cfg
        .estimators
        .iter()
        .filter_map(|&m| {
            let mine: Vec<&(DirectMethod, u32, f64, f64, Image)> =
                kept.iter().filter(|k| k.0 == m).collect();
            // The rung whose time is nearest the budget in log time (rungs are ×4 apart, so
            // within a factor 2 of it).
            let off = |t: f64| (t.max(1e-9) / equal_time).ln().abs();
            let pick = mine.iter().min_by(|a, b| off(a.2).total_cmp(&off(b.2)))?;
            Some(Tile {
                image: &pick.4,
                title: format!("{}  N={}", m.name(), pick.1),
                detail: format!("relMSE {:.2e}  {:.2} s", pick.3, pick.2),
            })
        })
        .collect();
    write_sheet(&out.join("equal-time.png"), &tiles)?;

    let reference_text = match &cfg.reference {
        ReferenceSpec::File(p) => format!("{} (one image for every seed)", p.display()),
        ReferenceSpec::Render { samples } => format!(
            "area with N = {samples} light points per shading point, rendered per seed at the same \
             size, spp and seed as the runs (same camera rays)"
        ),
    };
    let md = summary_markdown(
        &rows,
        &SummaryContext {
            scene: &cfg.scene.display().to_string(),
            width,
            height,
            spp: cfg.spp,
            seeds: &cfg.seeds,
            reference: &reference_text,
            target: cfg.target_relmse,
            threads,
            equal_time: Some(equal_time),
        },
    );
    let summary = out.join("summary.md");
    write_atomic(&summary, md.as_bytes()).map_err(|e| BenchError::io(&summary, e.source))?;
    say(format!("wrote {}", out.display()));
    Ok(BenchOutput {
        rows,
        out_dir: out.clone(),
        equal_time,
    })
}
