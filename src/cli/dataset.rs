//! `lumiere render SCENE --cameras FILE | --orbit N --out-dir DIR`: many views of one scene from
//! one load and one BVH build. The views come from a `transforms.json`, the `[[camera]]` tables
//! of a `.toml` file or an orbit (`lumiere::dataset`); each is rendered with the same settings
//! into `DIR` (its image, and with `--layers` its first-hit EXR), atomically, and `DIR/transforms.json`
//! lists them all at the end. `--frames A..B` renders part of the list, `--resume` skips views
//! whose files exist, Ctrl-C stops between tiles and writes nothing of the unfinished view.

use super::render::{write_text_atomic, RenderArgs};
use super::scene::{parse_size, Loaded};
use crate::split;
use anyhow::{anyhow, bail, Context as _, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use lumiere::dataset::exr_layers::write_layers;
use lumiere::dataset::orbit::{orbit_views, Orbit, DEFAULT_ELEVATION_DEGREES};
use lumiere::dataset::toml_cameras::read_toml_cameras;
use lumiere::dataset::views::{parse_frames, view_files, ViewFiles};
use lumiere::dataset::{layers::parse_layers, CameraList, LayerFilm, LayerKind};
use lumiere::film::write_image;
use lumiere::integrator::{Context, Stats};
use lumiere::procstat;
use lumiere::render::{render_in, RenderOptions, Workspace};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(Args, Default)]
pub(crate) struct DatasetArgs {
    /// Render every frame of a camera file: a nerfstudio / instant-ngp transforms.json, or the
    /// [[camera]] tables of a .toml file. Needs --out-dir.
    #[arg(long, value_name = "FILE.json|FILE.toml")]
    pub(crate) cameras: Option<PathBuf>,
    /// Render N views on a circle around the scene (at --orbit-elevation, --orbit-radius).
    #[arg(long, value_name = "N")]
    pub(crate) orbit: Option<u32>,
    /// Orbit elevation above the horizontal plane (+Y up), degrees (default 20).
    #[arg(
        long = "orbit-elevation",
        value_name = "DEG",
        allow_hyphen_values = true
    )]
    pub(crate) orbit_elevation: Option<f32>,
    /// Orbit distance from the centre of the scene's bounds (default: the bounding sphere fills
    /// the frame).
    #[arg(long = "orbit-radius", value_name = "R")]
    pub(crate) orbit_radius: Option<f32>,
    /// Directory of the views' images, layers and transforms.json.
    #[arg(long = "out-dir", value_name = "DIR")]
    pub(crate) out_dir: Option<PathBuf>,
    /// First-hit layers, any of depth,distance,normal,albedo,position,prim-id,instance-id,
    /// material-id,alpha (or all): one NAME.layers.exr per view.
    #[arg(long, value_name = "LIST")]
    pub(crate) layers: Option<String>,
    /// Render views A..B of the list only (0-based, B excluded; also A.., ..B, K).
    #[arg(long, value_name = "A..B")]
    pub(crate) frames: Option<String>,
    /// Skip views whose files already exist (every file is written atomically: one that exists
    /// is complete).
    #[arg(long)]
    pub(crate) resume: bool,
    /// Image format of views whose file_path has no extension: png, exr or pfm (default png).
    #[arg(long = "view-format", value_name = "EXT", default_value = "png")]
    pub(crate) view_format: String,
}

impl DatasetArgs {
    /// Whether the command renders many views.
    pub(crate) fn active(&self) -> bool {
        self.cameras.is_some() || self.orbit.is_some()
    }
}

/// The views to render and where their files go, checked before the BVH is built.
pub(crate) struct Plan {
    list: CameraList,
    files: Vec<ViewFiles>,
    layers: Vec<LayerKind>,
    frames: std::ops::Range<usize>,
    dir: PathBuf,
}

/// Reads the camera list (or makes the orbit) and checks every option of a many-view render.
/// `size` is `--size` when given, `default_size` the size otherwise.
pub(crate) fn plan(a: &RenderArgs, loaded: &Loaded, default_size: (u32, u32)) -> Result<Plan> {
    let d = &a.dataset;
    let size = a.size.as_deref().map(parse_size).transpose()?;
    let Some(dir) = d.out_dir.clone() else {
        bail!("--cameras and --orbit write many images: give --out-dir DIR");
    };
    if !a.out.is_empty() {
        bail!("--out names one image: with --cameras or --orbit the images go to --out-dir");
    }
    for (set, name) in [
        (a.crop.is_some(), "--crop"),
        (a.sample_range.is_some(), "--sample-range"),
        (a.error_out.is_some(), "--error-out"),
        (a.target_error.is_some(), "--target-error"),
        (a.budget_spp.is_some(), "--budget-spp"),
        (a.pixel_error.is_some(), "--pixel-error"),
        (
            a.eye.is_some() || a.look_at.is_some() || a.up.is_some(),
            "--eye/--look-at/--up",
        ),
    ] {
        if set {
            bail!("{name} cannot be combined with --cameras or --orbit");
        }
    }
    if !["png", "exr", "pfm"].contains(&d.view_format.as_str()) {
        bail!(
            "--view-format {:?}: expected png, exr or pfm",
            d.view_format
        );
    }
    let layers = match &d.layers {
        Some(s) => parse_layers(s).map_err(|e| anyhow!(e))?,
        None => Vec::new(),
    };
    let list = match (&d.cameras, d.orbit) {
        (Some(_), Some(_)) => bail!("give --cameras FILE or --orbit N, not both"),
        (Some(path), None) => {
            let is_toml = path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
            if is_toml {
                let views = read_toml_cameras(path, size.unwrap_or(default_size))?;
                CameraList::from_views(path.clone(), views)
            } else {
                CameraList::read(path, size, default_size)?
            }
        }
        (None, Some(n)) => {
            let o = Orbit {
                views: n,
                elevation_degrees: d.orbit_elevation.unwrap_or(DEFAULT_ELEVATION_DEGREES),
                radius: d.orbit_radius,
                fov_degrees: a
                    .fov
                    .unwrap_or(lumiere::dataset::toml_cameras::DEFAULT_FOV_DEGREES),
            };
            let bounds = (loaded.scene.bounds_min, loaded.scene.bounds_max);
            let views = orbit_views(&o, bounds, size.unwrap_or(default_size))
                .map_err(|e| anyhow!("--orbit {n}: {e}"))?;
            CameraList::from_views(PathBuf::from("--orbit"), views)
        }
        (None, None) => unreachable!("plan is called for many-view renders only"),
    };
    if d.orbit.is_none() && (d.orbit_elevation.is_some() || d.orbit_radius.is_some()) {
        bail!("--orbit-elevation and --orbit-radius shape an orbit: give --orbit N too");
    }
    if d.cameras.is_some() && a.fov.is_some() {
        bail!("--fov cannot be combined with --cameras: the camera file gives the field of view");
    }
    let files = view_files(
        &list.source,
        &list.views,
        &d.view_format,
        !layers.is_empty(),
    )?;
    let frames = match &d.frames {
        Some(s) => parse_frames(s, list.views.len()).map_err(|e| anyhow!(e))?,
        None => 0..list.views.len(),
    };
    Ok(Plan {
        list,
        files,
        layers,
        frames,
        dir,
    })
}

/// One view's measurements, for `--stats`.
#[derive(serde::Serialize)]
struct ViewStats {
    index: usize,
    file: String,
    skipped: bool,
    render_seconds: f64,
    /// CPU seconds of the render's threads over the view's render (all threads).
    cpu_seconds: Option<f64>,
    /// Seconds the render's threads were runnable but waiting for a CPU over the view's render
    /// (time taken by other threads and processes on the same cores).
    wait_seconds: Option<f64>,
    /// Minor page faults of the process over the view's render (pages touched the first time).
    minor_faults: Option<u64>,
    write_seconds: f64,
    rays: u64,
    /// Peak (`VmHWM`) and current (`VmRSS`) resident bytes after the view.
    peak_rss_bytes: Option<usize>,
    rss_bytes: Option<usize>,
}

/// Renders the plan's views with one scene, BVH and settings (`opts`, whose crop is replaced by
/// each view's whole image).
pub(crate) fn render_views(
    a: &RenderArgs,
    loaded: &Loaded,
    ctx: &Context,
    opts: &RenderOptions,
    cancel: &AtomicBool,
    plan: Plan,
    build_seconds: f64,
) -> Result<()> {
    // What the load and the build took of the CPU, and how long the threads that did them
    // (still alive: the main thread and the build's) waited for a CPU taken by other processes.
    let before_views = (
        procstat::process_cpu_seconds(),
        procstat::live_threads_wait_seconds(),
    );
    let dir = &plan.dir;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating --out-dir {}", dir.display()))?;
    let start = Instant::now();
    let bar = if !a.quiet && std::io::stderr().is_terminal() {
        let b = ProgressBar::new(plan.frames.len() as u64);
        if let Ok(style) = ProgressStyle::with_template(
            "{bar:40} {pos}/{len} views, {elapsed} elapsed, ETA {eta} {msg}",
        ) {
            b.set_style(style);
        }
        b
    } else {
        ProgressBar::hidden()
    };
    let mut opts = opts.clone();
    opts.crop = None;
    opts.progress = false;
    // One set of worker threads, one film and one layer film for every view: each render
    // clears and refills them.
    let mut ws = Workspace::new(opts.threads)?;
    let mut layer_film = LayerFilm::of(0, 0, &plan.layers);
    let mut per_view = Vec::new();
    let mut totals = Stats::default();
    let (mut rendered, mut skipped) = (0usize, 0usize);
    for k in plan.frames.clone() {
        let view = &plan.list.views[k];
        let files = &plan.files[k];
        if a.dataset.resume && files.complete(dir) {
            skipped += 1;
            bar.inc(1);
            per_view.push(ViewStats {
                index: k,
                file: files.rgb.clone(),
                skipped: true,
                render_seconds: 0.0,
                cpu_seconds: None,
                wait_seconds: None,
                minor_faults: None,
                write_seconds: 0.0,
                rays: 0,
                peak_rss_bytes: None,
                rss_bytes: None,
            });
            continue;
        }
        if cancel.load(Ordering::Relaxed) {
            return Err(interrupted(rendered, skipped, &plan, k));
        }
        let cam = &view.camera;
        let wants_layers = !plan.layers.is_empty();
        if wants_layers {
            layer_film.reset(cam.width(), cam.height());
        }
        let cpu_start = procstat::live_threads_cpu_seconds();
        let wait_start = procstat::live_threads_wait_seconds();
        let faults_start = procstat::minor_faults();
        let out = render_in(
            &mut ws,
            ctx,
            cam,
            &opts,
            Some(cancel),
            wants_layers.then_some(&mut layer_film),
        )?;
        let cpu_seconds = procstat::live_threads_cpu_seconds()
            .zip(cpu_start)
            .map(|(b, a)| b - a);
        let wait_seconds = procstat::live_threads_wait_seconds()
            .zip(wait_start)
            .map(|(b, a)| b - a);
        let minor_faults = procstat::minor_faults()
            .zip(faults_start)
            .map(|(b, a)| b.saturating_sub(a));
        if out.cancelled {
            return Err(interrupted(rendered, skipped, &plan, k));
        }
        let write_start = Instant::now();
        let rgb = dir.join(&files.rgb);
        create_parent(&rgb)?;
        if let Some(l) = &files.layers {
            let path = dir.join(l);
            create_parent(&path)?;
            write_layers(&path, &layer_film, &plan.layers)?;
        }
        write_image(&rgb, &ws.film.to_image(), a.exposure)
            .with_context(|| format!("writing {}", rgb.display()))?;
        if ws.film.rejected() > 0 {
            bar.suspend(|| {
                eprintln!(
                    "warning: view {k}: the film rejected {} non-finite or negative samples",
                    ws.film.rejected()
                )
            });
        }
        totals.add(&out.stats);
        rendered += 1;
        per_view.push(ViewStats {
            index: k,
            file: files.rgb.clone(),
            skipped: false,
            render_seconds: out.seconds,
            cpu_seconds,
            wait_seconds,
            minor_faults,
            write_seconds: write_start.elapsed().as_secs_f64(),
            rays: out.stats.rays(),
            peak_rss_bytes: procstat::peak_rss_bytes(),
            rss_bytes: procstat::rss_bytes(),
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    let outputs: Vec<(String, Option<String>)> = plan
        .files
        .iter()
        .map(|f| (f.rgb.clone(), f.layers.clone()))
        .collect();
    plan.list.write(&dir.join("transforms.json"), &outputs)?;
    let views_seconds = start.elapsed().as_secs_f64();
    if !a.quiet {
        eprintln!(
            "{rendered} views rendered, {skipped} skipped (complete) into {}: load {:.2} s, build {build_seconds:.2} s, views {views_seconds:.2} s, {} rays",
            dir.display(),
            loaded.seconds,
            totals.rays()
        );
    }
    if let Some(path) = &a.stats {
        let render_total: f64 = per_view.iter().map(|v| v.render_seconds).sum();
        let render_cpu: f64 = per_view.iter().filter_map(|v| v.cpu_seconds).sum();
        let render_wait: f64 = per_view.iter().filter_map(|v| v.wait_seconds).sum();
        let json = serde_json::json!({
            "scene": a.scene.scene.display().to_string(),
            "cameras": plan.list.source.display().to_string(),
            "frames": [plan.frames.start, plan.frames.end],
            "views_rendered": rendered,
            "views_skipped": skipped,
            "layers": plan.layers.iter().map(|l| l.name()).collect::<Vec<_>>(),
            "triangles": loaded.scene.triangle_count(),
            "seconds": {
                "load": loaded.seconds,
                "build": build_seconds,
                "views": views_seconds,
                "render": render_total,
                "render_cpu": render_cpu,
                "render_wait": render_wait,
                "before_views_cpu": before_views.0,
                "before_views_wait": before_views.1,
            },
            "rays": totals.rays(),
            "peak_rss_bytes": procstat::peak_rss_bytes(),
            "views": per_view,
        });
        write_text_atomic(path, &serde_json::to_string_pretty(&json)?)?;
    }
    Ok(())
}

fn create_parent(path: &Path) -> Result<()> {
    if let Some(p) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(p).with_context(|| format!("creating {}", p.display()))?;
    }
    Ok(())
}

fn interrupted(rendered: usize, skipped: usize, plan: &Plan, k: usize) -> anyhow::Error {
    split::Interrupted(format!(
        "interrupted: {rendered} views written, {skipped} skipped as complete; view {k} and the rest of {}..{} not written (run again with --resume to finish)",
        plan.frames.start, plan.frames.end
    ))
    .into()
}
