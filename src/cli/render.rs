//! `lumiere render`: load, build, render (whole, cropped or a sample range), write, report.

use super::accel::{embree_settings_json, AccelArgs};
use super::scene::{cpu_since, floats, load_scene, parse_size, Loaded, SceneArgs};
use crate::split;
use anyhow::{anyhow, bail, Context as _, Result};
use clap::Args;
use glam::Vec3;
use lumiere::accel::Tracer;
use lumiere::film::variance::image_rel_mse;
use lumiere::film::write_image;
use lumiere::integrator::{Context, DirectMethod, Settings, Stats};
use lumiere::procstat;
use lumiere::render::{render, RenderOptions};
use lumiere::sampling::{OnbKind, SamplerKind, DEFAULT_SAMPLER};
use lumiere::scene::Camera;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Without settings a scene renders with MIS path tracing at depth 8, one light sample (and so
/// one BSDF sample) per vertex, as Mitsuba and pbrt do by default.
pub(crate) const DEFAULT_MAX_DEPTH: u32 = 8;
pub(crate) const DEFAULT_DIRECT: &str = "mis";
pub(crate) const DEFAULT_SAMPLES: u32 = 1;
/// Error batches of the Sobol samplers when an error estimate is asked for: 7 degrees of freedom
/// per pixel.
pub(crate) const DEFAULT_ERROR_BATCHES: u32 = 8;
/// Error batches of the Sobol samplers for the image-level planner (`--target-error`,
/// `--budget-spp`). Each split costs the low-discrepancy points some of their advantage (at equal
/// spp, relMSE of the diffuse Cornell box path-traced to depth 5 at 128², zsobol: 1.09× with 2
/// batches, 1.29× with 8, against one sequence). Fewer batches make the planner's decisions
/// noisier, and a pixel stops when its estimate reads low, so the image estimate of the pixels
/// that stopped reads low: by Tweedie's formula by about Var(x) times the slope of the log
/// density of the reading x, and a 3×3 pool of (B − 1)-degree estimates has relative variance
/// 2 / (9 (B − 1)), a third at B = 4 of that at B = 2 (the reported estimate is corrected for
/// part of it, `film::pooled::selection_factors`; the numbers here are uncorrected). Measured on the
/// 128² boxes of `benches/adaptive/` (3 seeds, two targets each), 4 batches against 2:
/// measured / estimated image relMSE 0.98–1.04 against 1.06–1.16; adaptive samples over
/// uniform's at equal relMSE point light 0.66 and 0.80 against 0.70 and 0.82, glossy 0.37 and
/// 0.39 against 0.34 and 0.36, diffuse 0.99 and 0.96 against 0.93 and 0.93, which took
/// 1.11–1.14× uniform's processor time with 4 batches (and passes of at most 2×). 2 stays the
/// default, for the diffuse box; with it the corrected estimate reads 0.94–1.03 on those boxes.
pub(crate) const PLANNED_ERROR_BATCHES: u32 = 2;
/// Samples every pixel takes before adaptive sampling looks at its error.
pub(crate) const DEFAULT_MIN_SPP: u32 = 16;

#[derive(Args)]
pub(crate) struct RenderArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    #[command(flatten)]
    pub(crate) accel: AccelArgs,
    /// Output image; the format follows the extension (.png, .exr, .pfm). May be repeated.
    #[arg(long = "out", short = 'o', value_name = "FILE")]
    pub(crate) out: Vec<PathBuf>,
    /// Image size WxH (default 512x512).
    #[arg(long, value_name = "WxH")]
    pub(crate) size: Option<String>,
    /// Camera samples per pixel.
    #[arg(long)]
    pub(crate) spp: Option<u32>,
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Worker threads (default or 0: one per core; more than 8 per core are lowered to that).
    #[arg(long, value_parser = lumiere::threads::parse_threads)]
    pub(crate) threads: Option<usize>,
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z")]
    pub(crate) eye: Option<String>,
    #[arg(long = "look-at", allow_hyphen_values = true, value_name = "X,Y,Z")]
    pub(crate) look_at: Option<String>,
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z")]
    pub(crate) up: Option<String>,
    /// Vertical field of view in degrees.
    #[arg(long)]
    pub(crate) fov: Option<f32>,
    /// Direct-light estimator: grid, fibonacci, fibonacci-rotated, uniform, cosine, area, solid-angle, mis, mis-area.
    #[arg(long)]
    pub(crate) direct: Option<String>,
    /// Directions or light points per shading point (N; default: the scene file's, else 1).
    #[arg(long)]
    pub(crate) samples: Option<u32>,
    /// Path length limit (1 = direct light only).
    #[arg(long = "max-depth")]
    pub(crate) max_depth: Option<u32>,
    /// Russian roulette on long paths: on (default) or off.
    #[arg(long = "russian-roulette", default_value = "on")]
    pub(crate) russian_roulette: String,
    /// Local frame: naive, frisvad, duff.
    #[arg(long)]
    pub(crate) onb: Option<String>,
    /// Sampler: independent, sobol or zsobol.
    #[arg(long)]
    pub(crate) sampler: Option<String>,
    /// Exposure in stops for PNG output (negative darkens).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    pub(crate) exposure: f32,
    /// Write timings and ray counts as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub(crate) stats: Option<PathBuf>,
    /// No progress bar.
    #[arg(long, short)]
    pub(crate) quiet: bool,
    /// Instruction set of the lane kernels: auto (the widest this CPU has), avx512, avx2 or
    /// scalar (no lane kernels). The image does not depend on it.
    #[arg(long, value_name = "ISA", default_value = "auto")]
    pub(crate) simd: lumiere::simd::Isa,
    /// Render only the pixel window [X0,X1) x [Y0,Y1) and write it as a mergeable part.
    #[arg(long, allow_hyphen_values = true, value_name = "X0,Y0,X1,Y1")]
    pub(crate) crop: Option<String>,
    /// Render only camera samples A..B (of 0..spp) of each pixel, as a mergeable part.
    #[arg(long = "sample-range", value_name = "A..B")]
    pub(crate) sample_range: Option<String>,
    /// Write each pixel's estimated relative standard error (of its gray value) as a linear
    /// image (.exr or .pfm); pixels without an estimate are NaN. With --target-error and
    /// --budget-spp, corrected for the plan's selection as the image estimate is.
    #[arg(long = "error-out", value_name = "FILE.exr")]
    pub(crate) error_out: Option<PathBuf>,
    /// Independently scrambled batches per pixel for the Sobol samplers' error estimate
    /// (default 2 with --target-error or --budget-spp, 8 with --pixel-error or --error-out, else
    /// 1: no estimate).
    #[arg(long = "error-batches", value_name = "B")]
    pub(crate) error_batches: Option<u32>,
    /// Adaptive sampling to an image relative error E: after a pilot pass of --min-spp, passes
    /// that give each pixel samples in proportion to its estimated sigma / (mean + 0.01), planned
    /// again from all the samples after each pass, until the image's estimated relMSE (of the
    /// gray value, over the whole image) is E^2 (pixels stop at --max-spp; where that allocation
    /// promises to save under a tenth of the samples, every pixel takes the same count).
    #[arg(long = "target-error", value_name = "E")]
    pub(crate) target_error: Option<f64>,
    /// Adaptive sampling to a budget: a mean of N samples per pixel, shared out in passes after
    /// the pilot in proportion to each pixel's estimated sigma / (mean + 0.01).
    #[arg(long = "budget-spp", value_name = "N")]
    pub(crate) budget_spp: Option<f64>,
    /// Per-pixel adaptive sampling: each pixel doubles its samples until its own estimated
    /// relative standard error is below E (or it reaches --max-spp).
    #[arg(long = "pixel-error", value_name = "E")]
    pub(crate) pixel_error: Option<f64>,
    /// Adaptive sampling: samples every pixel takes first (default 16, at most --max-spp).
    #[arg(long = "min-spp", value_name = "N")]
    pub(crate) min_spp: Option<u32>,
    /// Adaptive sampling: the most samples a pixel takes (default: --spp).
    #[arg(long = "max-spp", value_name = "N")]
    pub(crate) max_spp: Option<u32>,
    /// After the render, time the tracer alone over the render's own queries (captured from its
    /// first 4 samples, replayed in the same packet forms on the same threads) and report that
    /// floor in --stats as seconds.floor, scaled to the render's samples.
    #[arg(long)]
    pub(crate) floor: bool,
    /// Fail cleanly when building the BVH needs more memory than this (e.g. 512M, 2G).
    #[arg(long = "max-memory", value_name = "BYTES")]
    pub(crate) max_memory: Option<String>,
    /// Many views of the scene from one load (--cameras, --orbit, --out-dir, --layers, ...).
    #[command(flatten)]
    pub(crate) dataset: super::dataset::DatasetArgs,
}

/// Refuses an output path whose extension names no format we write.
pub(crate) fn check_output_format(path: &Path) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if !lumiere::film::SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
        bail!(
            "--out {}: unsupported format (use .png, .exr or .pfm)",
            path.display()
        );
    }
    Ok(())
}

pub(crate) fn cmd_render(a: RenderArgs) -> Result<()> {
    let cancel = split::install_interrupt_handler()?;
    if a.out.is_empty() && !a.dataset.active() {
        bail!("no output: give --out FILE (.png, .exr or .pfm) at least once");
    }
    for o in &a.out {
        let dir = o.parent().filter(|d| !d.as_os_str().is_empty());
        if let Some(d) = dir.filter(|d| !d.is_dir()) {
            bail!(
                "--out {}: the directory {} does not exist",
                o.display(),
                d.display()
            );
        }
        check_output_format(o)?;
    }
    let loaded = load_scene(&a.scene)?;
    let spec = loaded
        .file
        .as_ref()
        .map(|f| (f.camera.clone(), f.render.clone()))
        .unwrap_or_default();
    let (cam, rs) = spec;
    let (width, height) = match &a.size {
        Some(s) => parse_size(s)?,
        None => (rs.width.unwrap_or(512), rs.height.unwrap_or(512)),
    };
    let v3 = |cli: &Option<String>,
              file: Option<[f32; 3]>,
              default: [f32; 3],
              what: &str|
     -> Result<Vec3> {
        Ok(Vec3::from(match cli {
            Some(s) => floats::<3>(s, what)?,
            None => file.unwrap_or(default),
        }))
    };
    let (bmin, bmax) = (loaded.scene.bounds_min, loaded.scene.bounds_max);
    let centre = (bmin + bmax) * 0.5;
    let default_eye = centre - Vec3::Z * (bmax - bmin).length().max(1e-3) * 1.5;
    let eye = v3(&a.eye, cam.eye, default_eye.into(), "--eye")?;
    let look_at = v3(&a.look_at, cam.look_at, centre.into(), "--look-at")?;
    let up = v3(&a.up, cam.up, [0.0, 1.0, 0.0], "--up")?;
    let fov = a.fov.or(cam.fov).unwrap_or(40.0);
    let views = a
        .dataset
        .active()
        .then(|| super::dataset::plan(&a, &loaded, (width, height)))
        .transpose()?;
    let camera = Camera::look_at(eye, look_at, up, fov, width, height)?;

    let spp = a.max_spp.or(a.spp).or(rs.spp).unwrap_or(16);
    if spp == 0 {
        bail!("--spp 0: at least one camera sample per pixel is needed");
    }
    let direct: DirectMethod = a
        .direct
        .as_deref()
        .or(rs.direct.as_deref())
        .unwrap_or(DEFAULT_DIRECT)
        .parse()?;
    let samples = a.samples.or(rs.samples).unwrap_or(DEFAULT_SAMPLES);
    if samples == 0 {
        bail!("--samples 0: each shading point needs at least one direction or light point");
    }
    let max_depth = a.max_depth.or(rs.max_depth).unwrap_or(DEFAULT_MAX_DEPTH);
    if max_depth == 0 {
        bail!("--max-depth 0: the depth counts path segments after the camera ray; use 1 for direct light");
    }
    if !matches!(a.russian_roulette.as_str(), "on" | "off") {
        bail!(
            "--russian-roulette {:?}: expected on or off",
            a.russian_roulette
        );
    }
    let onb: OnbKind = a
        .onb
        .as_deref()
        .or(rs.onb.as_deref())
        .unwrap_or("duff")
        .parse()?;
    let sampler: SamplerKind = a
        .sampler
        .as_deref()
        .or(rs.sampler.as_deref())
        .map_or(Ok(DEFAULT_SAMPLER), str::parse)?;
    let seed = a.seed.or(rs.seed).unwrap_or(0);
    let scene = &loaded.scene;
    if direct.is_direction_only() && scene.emitters.is_empty() && !scene.point_lights.is_empty() {
        eprintln!("warning: --direct {direct} shoots directions and cannot hit point lights: this scene has only point lights, so the image will be black (use --direct area)");
    }

    let window = match &a.crop {
        Some(s) => split::parse_crop(s, width, height)?,
        None => [0, 0, width, height],
    };
    let sample_range = match &a.sample_range {
        Some(s) => split::parse_sample_range(s, spp)?,
        None => 0..spp,
    };
    let is_part = a.crop.is_some() || a.sample_range.is_some();
    if let Some(e) = &a.error_out {
        check_output_format(e)?;
        if !matches!(
            e.extension()
                .and_then(|x| x.to_str())
                .map(str::to_ascii_lowercase)
                .as_deref(),
            Some("exr" | "pfm")
        ) {
            bail!(
                "--error-out {}: errors are written as linear images: use .exr or .pfm",
                e.display()
            );
        }
    }
    let goal = match (a.target_error, a.budget_spp, a.pixel_error) {
        (None, None, None) => None,
        (Some(e), None, None) => Some(lumiere::render::Goal::ImageError(e)),
        (None, Some(n), None) => Some(lumiere::render::Goal::MeanSpp(n)),
        (None, None, Some(e)) => Some(lumiere::render::Goal::PixelError(e)),
        _ => bail!("--target-error, --budget-spp and --pixel-error are three kinds of adaptive sampling: give one"),
    };
    let wants_error = a.error_out.is_some() || goal.is_some();
    let planned = matches!(
        goal,
        Some(lumiere::render::Goal::ImageError(_) | lumiere::render::Goal::MeanSpp(_))
    );
    let error_batches = match (a.error_batches, sampler.is_quasi_random()) {
        (Some(0), _) => bail!("--error-batches 0: at least one batch is needed"),
        (Some(b), true) if b > lumiere::film::part::MAX_ERROR_BATCHES => {
            bail!(
                "--error-batches {b}: at most {}",
                lumiere::film::part::MAX_ERROR_BATCHES
            )
        }
        (Some(b), true) => b,
        (Some(_), false) => {
            eprintln!("warning: --error-batches is ignored with --sampler independent: independent samples' error comes from their sample variance");
            1
        }
        (None, true) if planned => PLANNED_ERROR_BATCHES,
        (None, true) if wants_error => DEFAULT_ERROR_BATCHES,
        (None, _) => 1,
    };
    if wants_error && sampler.is_quasi_random() && error_batches < 2 {
        bail!("--sampler {sampler} with --error-batches 1 has no sound error estimate (the sample variance of low-discrepancy points overstates it): use --error-batches 2 or more");
    }
    let adaptive = match goal {
        None => {
            if a.min_spp.is_some() || a.max_spp.is_some() {
                bail!("--min-spp and --max-spp set the range of adaptive sampling: give --target-error E (or --budget-spp N, --pixel-error E) too");
            }
            None
        }
        Some(goal) => {
            if a.sample_range.is_some() {
                bail!("--sample-range cannot be combined with --target-error, --budget-spp or --pixel-error: which samples a pixel takes depends on the samples before them, so adaptive renders split by --crop only");
            }
            let min_spp = a.min_spp.unwrap_or(DEFAULT_MIN_SPP.min(spp));
            Some(lumiere::render::Adaptive {
                goal,
                min_spp,
                max_spp: spp,
            })
        }
    };
    let max_memory = a
        .max_memory
        .as_deref()
        .map(split::parse_bytes)
        .transpose()?;
    let embree_options = a.accel.embree_options(scene.triangle_count(), max_memory)?;

    let peak_after_load = procstat::peak_rss_bytes();
    let build_start = Instant::now();
    let build_cpu_start = procstat::process_cpu_seconds();
    let tracer = a
        .accel
        .build(&scene.geometry, &embree_options)
        .context("building the BVH")?;
    let tracer: &dyn Tracer = tracer.as_ref();
    let build_seconds = build_start.elapsed().as_secs_f64();
    let build_cpu = cpu_since(build_cpu_start);
    let peak_after_build = procstat::peak_rss_bytes();
    let render_cpu_start = procstat::process_cpu_seconds();
    let settings = Settings {
        direct,
        samples,
        max_depth,
        onb,
        seed,
        russian_roulette: a.russian_roulette == "on",
        sampler,
    };
    let ctx = Context::new(scene, tracer, settings);
    let opts = RenderOptions {
        samples: sample_range.clone(),
        spp,
        error_batches,
        adaptive: adaptive.clone(),
        crop: Some(window),
        threads: a.threads,
        progress: !a.quiet && std::io::stderr().is_terminal(),
        isa: a.simd,
    };
    if a.floor && (views.is_some() || adaptive.is_some()) {
        bail!("--floor measures a uniform render of one view: it cannot be combined with adaptive sampling or many views");
    }
    if let Some(plan) = views {
        let build = build_seconds;
        return super::dataset::render_views(&a, &loaded, &ctx, &opts, &cancel, plan, build);
    }
    let out = render(&ctx, &camera, &opts, Some(&cancel))?;
    let render_cpu = cpu_since(render_cpu_start);
    let floor = if a.floor && !out.cancelled {
        Some(lumiere::bench::floor::measure(&ctx, &camera, &opts)?)
    } else {
        None
    };
    if out.cancelled || is_part {
        let settings = format!(
            "{width}x{height} eye={eye:?} look_at={look_at:?} up={up:?} fov={fov:?} \
             direct={direct} samples={samples} max_depth={max_depth} onb={onb} seed={seed} \
             sampler={sampler} error_batches={error_batches} adaptive={adaptive:?} options={:?}",
            loaded.options
        );
        let scene_hash = match loaded.file.as_ref() {
            Some(f) if f.is_instanced() => {
                split::scene_hash_of_files(&a.scene.scene, &f.mesh_paths(), &settings)?
            }
            Some(f) => split::scene_hash(&f.obj_path(), &settings)?,
            None => split::scene_hash(&a.scene.scene, &settings)?,
        };
        let info = split::PartInfo {
            window,
            samples: sample_range.clone(),
            spp,
            seed,
            scene_hash,
            interrupted: out.cancelled,
            adaptive: adaptive.is_some(),
        };
        let total = u64::from(window[2] - window[0]) * u64::from(window[3] - window[1]);
        if out.cancelled {
            if lumiere::film::part::pixels_done(&out.film, window, 0) == total {
                return Err(split::Interrupted(
                    "interrupted before any tile was finished: nothing written, existing files left as they were".into(),
                )
                .into());
            }
            let done = split::write_parts(&a.out, &out.film, &info, a.exposure)?;
            return Err(split::Interrupted(format!(
                "interrupted: wrote {done} of {total} pixels ({} samples each; the others are black), see {}.json",
                sample_range.len(),
                a.out[0].display()
            ))
            .into());
        }
        split::write_parts(&a.out, &out.film, &info, a.exposure)?;
    } else {
        let image = out.film.to_image();
        for path in &a.out {
            write_image(path, &image, a.exposure)
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    // Per-pixel error estimates over the window, when the film's model gives them; a planned
    // render's corrected for the plan's selection (`RenderSummary::selection`).
    let selection = out.selection.as_deref();
    let errors = out.film.model().can_estimate().then(|| {
        let e = out.film.relative_errors();
        lumiere::film::part::window_indices(window, width)
            .map(|i| e[i].map(|e| e * selection.map_or(1.0, |f| f[i].sqrt())))
            .collect::<Vec<_>>()
    });
    if let Some(path) = &a.error_out {
        let Some(e) = errors.as_ref() else {
            bail!("--error-out: this render keeps no error statistics");
        };
        let image = lumiere::film::Image {
            width: window[2] - window[0],
            height: window[3] - window[1],
            data: e
                .iter()
                .map(|v| Vec3::splat(v.map_or(f32::NAN, |v| v as f32)))
                .collect(),
        };
        write_image(path, &image, 0.0).with_context(|| format!("writing {}", path.display()))?;
        let missing = e.iter().filter(|v| v.is_none()).count();
        if missing > 0 {
            eprintln!("warning: {missing} pixels have no error estimate (fewer than 2 samples, or an empty batch): NaN in {}", path.display());
        }
    }
    let summary = errors
        .as_ref()
        .map(|e| lumiere::film::summarize(e.iter().copied()));
    // The image estimate, corrected for the plan's selection where it has factors, and without
    // that correction; both from one read of the film's gray values and variances.
    let gray_var = errors.is_some().then(|| out.film.gray_and_variances());
    let estimate = |factors| {
        let (gray, var) = gray_var.as_ref()?;
        image_rel_mse(out.film.width(), window, gray, var, factors)
    };
    let image_rel_mse = estimate(selection);
    let uncorrected = selection.and_then(|_| estimate(None));
    // How many of the window's pixels the correction changes.
    let corrected_pixels = selection.map(|f| {
        lumiere::film::part::window_indices(window, width)
            .filter(|&i| f[i] > 1.0)
            .count()
    });
    let rays = out.stats.rays();
    let mrays = rays as f64 / out.seconds.max(1e-9) / 1e6;
    if !a.quiet {
        eprintln!(
            "{width}x{height}, {spp} spp, {direct} x{samples}: {:.3} s render, {rays} rays, {mrays:.2} Mrays/s, {} threads",
            out.seconds, out.threads
        );
        if let Some(s) = &summary {
            eprintln!(
                "estimated relative standard error per pixel: mean {:.3e}, 95th percentile {:.3e}, max {:.3e}",
                s.mean, s.p95, s.max
            );
        }
        if let Some(e) = image_rel_mse {
            eprintln!(
                "estimated image relMSE (gray value): {e:.3e} (relative error {:.3e})",
                e.sqrt()
            );
        }
        if let (Some(u), Some(k)) = (uncorrected, corrected_pixels) {
            eprintln!(
                "  corrected for the plan's selection on {k} pixels whose count followed their own reading (uncorrected {u:.3e})"
            );
        }
    }
    if let Some(f) = floor.as_ref().filter(|_| !a.quiet) {
        eprintln!(
            "floor: the bare tracer takes {:.3} s for these samples' queries ({:.1} % of the render; {} rays of {} samples replayed)",
            f.seconds,
            100.0 * f.seconds / out.seconds.max(1e-9),
            f.rays,
            f.captured_samples
        );
    }
    if let Some(p) = out.plan.filter(|p| p.target_unreachable) {
        eprintln!(
            "warning: the target error is out of reach within --max-spp: every pixel with variance took the maximum (predicted image relMSE {:.3e})",
            p.predicted_rel_mse
        );
    }
    if out.film.rejected() > 0 {
        eprintln!(
            "warning: the film rejected {} non-finite or negative samples",
            out.film.rejected()
        );
    }
    if let Some(path) = &a.stats {
        let mut json = stats_json(
            &a,
            &loaded,
            tracer,
            &ctx,
            &out.stats,
            Phases {
                build: build_seconds,
                render: out.seconds,
                cpu: [loaded.cpu_seconds, build_cpu, render_cpu],
                peak_rss: [
                    peak_after_load,
                    peak_after_build,
                    procstat::peak_rss_bytes(),
                ],
                embree: (a.accel.accel == "embree").then(|| embree_settings_json(&embree_options)),
            },
            out.threads,
            out.film.rejected(),
            (width, height, spp),
        );
        if let Some(f) = &floor {
            json["seconds"]["floor"] = serde_json::json!(f.seconds);
            json["floor"] = serde_json::to_value(f)?;
        }
        let model = out.film.model();
        json["error"] = serde_json::json!({
            "model": match model {
                lumiere::film::ErrorModel::Iid => "iid".to_string(),
                lumiere::film::ErrorModel::Batches(b) => format!("{b} batches"),
            },
            "quantity": "relative standard error of the pixel's gray value (r+g+b)/3: sigma / (|mean| + 0.01)",
            "summary": summary,
            "image_rel_mse": image_rel_mse,
            "image_rel_mse_quantity": "estimated relMSE of the gray value over the window: mean of sigma^2 / (|mean of the 3x3 neighbourhood| + 0.01)^2; for --target-error and --budget-spp, each pixel's sigma^2 times nu / (nu - w), nu the degrees of freedom of its 3x3 pool and w the share of its samples that the last re-plan read in deciding its count (0 where the count did not follow the reading; docs/sampling.md)",
            "image_rel_mse_uncorrected": uncorrected,
            "pixels_corrected_for_selection": corrected_pixels,
        });
        if let Some(ad) = &adaptive {
            let counts: Vec<u64> = lumiere::film::part::window_indices(window, width)
                .map(|i| out.film.counts()[i])
                .collect();
            let total: u64 = counts.iter().sum();
            json["adaptive"] = serde_json::json!({
                "goal": match ad.goal {
                    lumiere::render::Goal::ImageError(e) => serde_json::json!({"image_error": e}),
                    lumiere::render::Goal::MeanSpp(n) => serde_json::json!({"budget_spp": n}),
                    lumiere::render::Goal::PixelError(e) => serde_json::json!({"pixel_error": e}),
                },
                "plan": out.plan,
                "min_spp": ad.min_spp,
                "max_spp": ad.max_spp,
                "mean_spp": total as f64 / counts.len().max(1) as f64,
                "samples": total,
                "pixels_at_max_spp": counts.iter().filter(|&&c| c >= u64::from(ad.max_spp)).count(),
            });
        }
        write_text_atomic(path, &serde_json::to_string_pretty(&json)?)?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn stats_json(
    a: &RenderArgs,
    loaded: &Loaded,
    tracer: &dyn Tracer,
    ctx: &Context,
    stats: &Stats,
    phases: Phases,
    threads: usize,
    rejected: u64,
    (w, h, spp): (u32, u32, u32),
) -> serde_json::Value {
    serde_json::json!({
        "scene": a.scene.scene.display().to_string(),
        "width": w, "height": h, "spp": spp,
        "direct": ctx.settings.direct.name(),
        "samples": ctx.settings.samples,
        "max_depth": ctx.settings.max_depth,
        "onb": ctx.settings.onb.to_string(),
        "sampler": ctx.settings.sampler.name(),
        "seed": ctx.settings.seed,
        "threads": threads,
        "accel": tracer.name(),
        "embree_build": phases.embree,
        "triangles": loaded.scene.triangle_count(),
        "instances": loaded.scene.geometry.instances.len(),
        "instanced_triangles": loaded.scene.instanced_triangle_count(),
        "emitters": loaded.scene.emitters.len(),
        "seconds": { "load": loaded.seconds, "build": phases.build, "render": phases.render },
        "cpu_seconds": { "load": phases.cpu[0], "build": phases.cpu[1], "render": phases.cpu[2] },
        "peak_rss_bytes": {
            "after_load": phases.peak_rss[0],
            "after_build": phases.peak_rss[1],
            "end": phases.peak_rss[2],
        },
        "rays": stats.rays(),
        "mrays_per_second": stats.rays() as f64 / phases.render.max(1e-9) / 1e6,
        "counters": stats,
        "film_rejected_samples": rejected,
    })
}

/// Wall and process CPU seconds and peak resident bytes (`VmHWM`) of the phases of a render.
pub(crate) struct Phases {
    pub(crate) build: f64,
    pub(crate) render: f64,
    /// Load, build, render.
    pub(crate) cpu: [Option<f64>; 3],
    /// After the load, after the build, at the end.
    pub(crate) peak_rss: [Option<usize>; 3],
    /// The Embree build settings (`auto` resolved), when Embree traced.
    pub(crate) embree: Option<serde_json::Value>,
}

/// Writes text to `path` through a temporary file and a rename, so no partial file is left.
pub(crate) fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    lumiere::fsutil::write_atomic(path, text.as_bytes()).map_err(|e| {
        anyhow!(
            "writing {}: {}: {}",
            path.display(),
            e.step.action(),
            e.source
        )
    })
}
