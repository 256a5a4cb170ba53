//! The `lumiere` command line: render, compare, info, bench.

use anyhow::{anyhow, bail, Context as _, Result};
use clap::{Args, Parser, Subcommand};
use glam::Vec3;
use lumiere::accel::{self, Backend, EmbreeOptions, EmbreeTracer, Tracer};
use lumiere::embree::{BuildQuality, SceneFlags};
use lumiere::film::write_image;
use lumiere::integrator::{Context, DirectMethod, Settings, Stats};
use lumiere::metrics::{compare_with, diff_image, CompareOptions};
use lumiere::render::{render, RenderOptions};
use lumiere::sampling::OnbKind;
use lumiere::scene::{load_obj, Camera, LoadOptions, ObjParser, PointLight, SceneFile};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Without settings a scene renders with MIS path tracing at depth 8.
const DEFAULT_MAX_DEPTH: u32 = 8;
const DEFAULT_DIRECT: &str = "mis";
mod split;

#[derive(Parser)]
#[command(
    name = "lumiere",
    version,
    about = "A physically based renderer on Intel Embree"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// Parsed once per run: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Render a scene (.obj with its .mtl, or a .toml scene file) to one or more images.
    Render(Box<RenderArgs>),
    /// Compare an image against a reference: RMSE, relMSE, MAE, max error, FLIP.
    Compare(CompareArgs),
    /// Print what a scene holds: triangles, emitters, bounds, memory, build time.
    Info(InfoArgs),
    /// Write a procedural test mesh (a displaced sphere) as OBJ.
    Gen(GenArgs),
    /// Embree against the pure-Rust BVH: build time, rays/s and memory per mesh size.
    BenchAccel(BenchAccelArgs),
    /// Time against error for each estimator: results.csv, plots, contact sheet, summary.md.
    Bench(lumiere::bench::BenchArgs),
    /// Print the version of lumiere and of the Embree it was built against.
    Version,
    /// Merge the parts of a split render (--crop / --sample-range) into one image.
    Merge(MergeArgs),
}

#[derive(Args)]
struct SceneArgs {
    /// The scene: an .obj file or a .toml scene file.
    scene: PathBuf,
    /// Make a material emissive: NAME=R,G,B (radiance). May be repeated.
    #[arg(long = "emit", value_name = "MATERIAL=R,G,B")]
    emit: Vec<String>,
    /// Add a point light: X,Y,Z,R,G,B (position, intensity). May be repeated.
    #[arg(long = "point-light", value_name = "X,Y,Z,R,G,B")]
    point_light: Vec<String>,
    /// OBJ parser: auto (our parallel parser, tobj for anything it does not cover) or tobj.
    #[arg(long = "obj-parser", default_value = "auto", value_parser = ["auto", "tobj"])]
    obj_parser: String,
}

#[derive(Args)]
struct RenderArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    accel: AccelArgs,
    /// Output image; the format follows the extension (.png, .exr, .pfm). May be repeated.
    #[arg(long = "out", short = 'o', value_name = "FILE")]
    out: Vec<PathBuf>,
    /// Image size WxH (default 512x512).
    #[arg(long, value_name = "WxH")]
    size: Option<String>,
    /// Camera samples per pixel.
    #[arg(long)]
    spp: Option<u32>,
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    #[arg(long, value_name = "X,Y,Z")]
    eye: Option<String>,
    #[arg(long = "look-at", value_name = "X,Y,Z")]
    look_at: Option<String>,
    #[arg(long, value_name = "X,Y,Z")]
    up: Option<String>,
    /// Vertical field of view in degrees.
    #[arg(long)]
    fov: Option<f32>,
    /// Direct-light estimator: grid, fibonacci, fibonacci-rotated, uniform, cosine, area, solid-angle, mis.
    #[arg(long)]
    direct: Option<String>,
    /// Directions or light points per shading point (N).
    #[arg(long)]
    samples: Option<u32>,
    /// Path length limit (1 = direct light only).
    #[arg(long = "max-depth")]
    max_depth: Option<u32>,
    /// Russian roulette on long paths: on (default) or off.
    #[arg(long = "russian-roulette", default_value = "on")]
    russian_roulette: String,
    /// Local frame: naive, frisvad, duff.
    #[arg(long)]
    onb: Option<String>,
    /// Exposure in stops for PNG output.
    #[arg(long, default_value_t = 0.0)]
    exposure: f32,
    /// Write timings and ray counts as JSON.
    #[arg(long, value_name = "FILE.json")]
    stats: Option<PathBuf>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
    /// Render only the pixel window [X0,X1) x [Y0,Y1) and write it as a mergeable part.
    #[arg(long, value_name = "X0,Y0,X1,Y1")]
    crop: Option<String>,
    /// Render only camera samples A..B (of 0..spp) of each pixel, as a mergeable part.
    #[arg(long = "sample-range", value_name = "A..B")]
    sample_range: Option<String>,
    /// Fail cleanly when building the BVH needs more memory than this (e.g. 512M, 2G).
    #[arg(long = "max-memory", value_name = "BYTES")]
    max_memory: Option<String>,
}

#[derive(Args)]
struct MergeArgs {
    /// The parts: the outputs of `render --crop ... --sample-range ...` (their .json and .film
    /// sidecars are read).
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// The merged image (any supported format); gets .json and .film sidecars too.
    #[arg(long = "out", short = 'o', value_name = "FILE")]
    out: PathBuf,
    /// Exposure in stops for PNG output.
    #[arg(long, default_value_t = 0.0)]
    exposure: f32,
}

#[derive(Args)]
struct GenArgs {
    /// Approximate triangle count (10^4 .. 10^7 and beyond).
    #[arg(long, default_value_t = 100_000)]
    triangles: usize,
    /// Output OBJ file.
    #[arg(long = "out", short = 'o')]
    out: PathBuf,
}

#[derive(Args)]
struct BenchAccelArgs {
    /// Mesh sizes in triangles.
    #[arg(long, value_delimiter = ',', default_value = "10000,100000,1000000")]
    sizes: Vec<usize>,
    /// Where accel.csv and accel.md go.
    #[arg(long = "out-dir", default_value = "bench-accel")]
    out_dir: PathBuf,
    /// Only these variants (default: all), e.g. embree:medium,embree:low+compact,bvh:medium.
    #[arg(long, value_delimiter = ',')]
    variants: Vec<String>,
    /// Measure nothing: plot this accel.csv (of an earlier run) into --out-dir.
    #[arg(long, value_name = "CSV")]
    plot: Option<PathBuf>,
}

/// How the acceleration structure is built.
#[derive(Args, Clone)]
struct AccelArgs {
    /// Acceleration structure: embree or bvh (pure Rust).
    #[arg(long, default_value = "embree")]
    accel: String,
    /// Embree build quality: low (Morton), medium, high, or auto: high, but low from
    /// 4 000 000 triangles on (a build several times faster, rays about 30 % slower).
    #[arg(long = "embree-quality", default_value = "auto")]
    embree_quality: String,
    /// Embree's compact BVH (less memory, slower rays): on (also the bare flag), off, or auto:
    /// on from 4 000 000 triangles on.
    #[arg(
        long = "embree-compact",
        value_name = "on|off|auto",
        default_value = "auto",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "on"
    )]
    embree_compact: String,
    /// Embree's robust mode (watertight on shared edges): on (default) or off (faster).
    #[arg(long = "embree-robust", default_value = "on")]
    embree_robust: String,
    /// Rays per packet of batched queries: 8, or 16 (the default where Embree and the CPU
    /// support it natively).
    #[arg(long = "embree-packet", value_name = "WIDTH")]
    embree_packet: Option<usize>,
}

impl AccelArgs {
    /// The Embree build for a mesh of `triangles`, with the `auto` settings resolved.
    fn embree_options(&self, triangles: usize, max_memory: Option<usize>) -> Result<EmbreeOptions> {
        let quality = match self.embree_quality.as_str() {
            "auto" => None,
            q => Some(
                q.parse::<BuildQuality>()
                    .map_err(|e| anyhow!("--embree-quality: {e}"))?,
            ),
        };
        let compact = match self.embree_compact.as_str() {
            "auto" => None,
            "on" => Some(true),
            "off" => Some(false),
            other => bail!("--embree-compact={other:?}: expected on, off or auto"),
        };
        let robust = match self.embree_robust.as_str() {
            "on" => true,
            "off" => false,
            other => bail!("--embree-robust {other:?}: expected on or off"),
        };
        let (quality, compact) = accel::auto_build(triangles, quality, compact);
        Ok(EmbreeOptions {
            quality,
            flags: SceneFlags { compact, robust },
            max_memory,
            packet_width: self.embree_packet,
            ..EmbreeOptions::default()
        })
    }

    fn build(
        &self,
        mesh: Arc<lumiere::geometry::TriangleMesh>,
        options: &EmbreeOptions,
    ) -> Result<Box<dyn Tracer>> {
        let backend: Backend = self.accel.parse()?;
        Ok(accel::build(backend, mesh, options)?)
    }
}

/// How an Embree build was set up, for `--stats` and `info`.
fn embree_settings_json(options: &EmbreeOptions) -> serde_json::Value {
    serde_json::json!({
        "quality": format!("{:?}", options.quality).to_lowercase(),
        "compact": options.flags.compact,
        "robust": options.flags.robust,
    })
}

#[derive(Args)]
struct CompareArgs {
    /// The image to judge.
    image: PathBuf,
    /// The reference.
    reference: PathBuf,
    /// Print the metrics as JSON.
    #[arg(long)]
    json: bool,
    /// Write a false-colour map of the relative error (PNG).
    #[arg(long, value_name = "OUT.png")]
    diff: Option<PathBuf>,
}

#[derive(Args)]
struct InfoArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    accel: AccelArgs,
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        // The causes, each once: many errors already repeat their source in their own message.
        let mut text = String::new();
        for cause in e.chain() {
            let c = cause.to_string();
            if !text.ends_with(&c) {
                if !text.is_empty() {
                    text.push_str(": ");
                }
                text.push_str(&c);
            }
        }
        eprintln!("error: {text}");
        let interrupted = e.downcast_ref::<split::Interrupted>().is_some();
        std::process::exit(if interrupted { 130 } else { 1 });
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render(a) => cmd_render(*a),
        Command::Compare(a) => cmd_compare(a),
        Command::Info(a) => cmd_info(a),
        Command::Gen(a) => {
            let mesh = accel::gen::displaced_sphere(a.triangles);
            accel::gen::write_obj(&mesh, &a.out)?;
            eprintln!(
                "{}: {} triangles, {} vertices",
                a.out.display(),
                mesh.triangle_count(),
                mesh.vertex_count()
            );
            Ok(())
        }
        Command::BenchAccel(a) => {
            if let Some(csv) = &a.plot {
                let text = std::fs::read_to_string(csv)
                    .with_context(|| format!("reading {}", csv.display()))?;
                let rows =
                    accel::bench::read_csv(&text).map_err(|e| anyhow!("{}: {e}", csv.display()))?;
                std::fs::create_dir_all(&a.out_dir)?;
                accel::bench::write_plots(&rows, &a.out_dir)?;
                eprintln!("wrote {}/accel.svg and accel.png", a.out_dir.display());
                return Ok(());
            }
            let config = accel::bench::BenchConfig::with_variants(&a.variants)
                .map_err(|e| anyhow!("--variants: {e}"))?;
            accel::bench::run_bench_accel_with(&a.sizes, &a.out_dir, &config)?;
            eprintln!(
                "wrote {}/accel.csv, accel.md, accel.svg and accel.png",
                a.out_dir.display()
            );
            Ok(())
        }
        Command::Bench(a) => lumiere::bench::run(&a).map(|_| ()).map_err(Into::into),
        Command::Merge(a) => split::cmd_merge(&a.parts, &a.out, a.exposure),
        Command::Version => {
            println!(
                "lumiere {} (Embree {})",
                env!("CARGO_PKG_VERSION"),
                lumiere::embree::version()
            );
            match lumiere::embree::Device::new() {
                Ok(d) if d.native_ray16() => println!("ray packets: 16 wide (native)"),
                Ok(_) => println!("ray packets: 8 wide"),
                Err(e) => println!("ray packets: unknown ({e})"),
            }
            Ok(())
        }
    }
}

/// Parses "a,b,c" into exactly `N` finite floats.
fn floats<const N: usize>(s: &str, what: &str) -> Result<[f32; N]> {
    let v: Vec<f32> = s
        .split(',')
        .map(|t| t.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow!("{what}: {s:?} is not {N} comma-separated numbers"))?;
    let arr: [f32; N] = v
        .try_into()
        .map_err(|_| anyhow!("{what}: {s:?} needs exactly {N} comma-separated numbers"))?;
    if arr.iter().any(|x| !x.is_finite()) {
        bail!("{what}: {s:?} holds a non-finite number");
    }
    Ok(arr)
}

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| anyhow!("--size {s:?}: expected WxH, e.g. 512x512"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| anyhow!("--size {s:?}: width is not a whole number"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| anyhow!("--size {s:?}: height is not a whole number"))?;
    const MAX_EDGE: u32 = 1 << 15;
    if w == 0 || h == 0 || w > MAX_EDGE || h > MAX_EDGE {
        bail!("--size {s:?}: each side must be between 1 and {MAX_EDGE} pixels");
    }
    Ok((w, h))
}

/// The scene file (if the argument is a .toml) and the load options from it and the command line.
struct Loaded {
    file: Option<SceneFile>,
    options: LoadOptions,
    scene: lumiere::scene::Scene,
    seconds: f64,
    /// Process CPU time of the load (every thread), when the kernel reports it.
    cpu_seconds: Option<f64>,
}

fn load_scene(a: &SceneArgs) -> Result<Loaded> {
    let start = Instant::now();
    let cpu_start = accel::bench::process_cpu_seconds();
    let is_toml = a
        .scene
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    let file = if is_toml {
        Some(SceneFile::load(&a.scene)?)
    } else {
        None
    };
    let mut opts = file
        .as_ref()
        .map(SceneFile::load_options)
        .unwrap_or_default();
    for e in &a.emit {
        let (name, rgb) = e
            .split_once('=')
            .ok_or_else(|| anyhow!("--emit {e:?}: expected MATERIAL=R,G,B"))?;
        opts.emit
            .push((name.to_string(), Vec3::from(floats::<3>(rgb, "--emit")?)));
    }
    for p in &a.point_light {
        let v = floats::<6>(p, "--point-light")?;
        opts.point_lights.push(PointLight {
            position: Vec3::new(v[0], v[1], v[2]),
            intensity: Vec3::new(v[3], v[4], v[5]),
        });
    }
    let obj = file
        .as_ref()
        .map_or_else(|| a.scene.clone(), SceneFile::obj_path);
    if a.obj_parser == "tobj" {
        opts.parser = ObjParser::Tobj;
    }
    let scene = load_obj(&obj, &opts)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    Ok(Loaded {
        file,
        options: opts,
        scene,
        seconds: start.elapsed().as_secs_f64(),
        cpu_seconds: cpu_since(cpu_start),
    })
}

/// Process CPU seconds since `start` (from [`accel::bench::process_cpu_seconds`]).
fn cpu_since(start: Option<f64>) -> Option<f64> {
    Some(accel::bench::process_cpu_seconds()? - start?)
}

/// Refuses an output path whose extension names no format we write.
fn check_output_format(path: &Path) -> Result<()> {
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

fn cmd_render(a: RenderArgs) -> Result<()> {
    let cancel = split::install_interrupt_handler()?;
    if a.out.is_empty() {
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
    let camera = Camera::look_at(eye, look_at, up, fov, width, height)?;

    let spp = a.spp.or(rs.spp).unwrap_or(16);
    if spp == 0 {
        bail!("--spp 0: at least one camera sample per pixel is needed");
    }
    let direct: DirectMethod = a
        .direct
        .as_deref()
        .or(rs.direct.as_deref())
        .unwrap_or(DEFAULT_DIRECT)
        .parse()?;
    let samples = a.samples.or(rs.samples).unwrap_or(16);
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
    let max_memory = a
        .max_memory
        .as_deref()
        .map(split::parse_bytes)
        .transpose()?;
    let embree_options = a.accel.embree_options(scene.triangle_count(), max_memory)?;

    let peak_after_load = accel::bench::peak_rss_bytes();
    let build_start = Instant::now();
    let build_cpu_start = accel::bench::process_cpu_seconds();
    let tracer = a
        .accel
        .build(Arc::clone(&scene.mesh), &embree_options)
        .context("building the BVH")?;
    let tracer: &dyn Tracer = tracer.as_ref();
    let build_seconds = build_start.elapsed().as_secs_f64();
    let build_cpu = cpu_since(build_cpu_start);
    let peak_after_build = accel::bench::peak_rss_bytes();
    let render_cpu_start = accel::bench::process_cpu_seconds();
    let settings = Settings {
        direct,
        samples,
        max_depth,
        onb,
        seed,
        russian_roulette: a.russian_roulette == "on",
    };
    let ctx = Context::new(scene, tracer, settings);
    let opts = RenderOptions {
        samples: sample_range.clone(),
        crop: Some(window),
        threads: a.threads,
        progress: !a.quiet && std::io::stderr().is_terminal(),
    };
    let out = render(&ctx, &camera, &opts, Some(&cancel))?;
    let render_cpu = cpu_since(render_cpu_start);
    if out.cancelled || is_part {
        let settings = format!(
            "{width}x{height} eye={eye:?} look_at={look_at:?} up={up:?} fov={fov:?} \
             direct={direct} samples={samples} max_depth={max_depth} onb={onb} seed={seed} \
             options={:?}",
            loaded.options
        );
        let obj = loaded
            .file
            .as_ref()
            .map_or_else(|| a.scene.scene.clone(), SceneFile::obj_path);
        let info = split::PartInfo {
            window,
            samples: sample_range.clone(),
            spp,
            seed,
            scene_hash: split::scene_hash(&obj, &settings)?,
            interrupted: out.cancelled,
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
    let rays = out.stats.rays();
    let mrays = rays as f64 / out.seconds.max(1e-9) / 1e6;
    if !a.quiet {
        eprintln!(
            "{width}x{height}, {spp} spp, {direct} x{samples}: {:.3} s render, {rays} rays, {mrays:.2} Mrays/s, {} threads",
            out.seconds, out.threads
        );
    }
    if out.film.rejected() > 0 {
        eprintln!(
            "warning: the film rejected {} non-finite or negative samples",
            out.film.rejected()
        );
    }
    if let Some(path) = &a.stats {
        let json = stats_json(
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
                    accel::bench::peak_rss_bytes(),
                ],
                embree: (a.accel.accel == "embree").then(|| embree_settings_json(&embree_options)),
            },
            out.threads,
            out.film.rejected(),
            (width, height, spp),
        );
        write_text_atomic(path, &serde_json::to_string_pretty(&json)?)?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn stats_json(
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
        "seed": ctx.settings.seed,
        "threads": threads,
        "accel": tracer.name(),
        "embree_build": phases.embree,
        "triangles": loaded.scene.triangle_count(),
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
struct Phases {
    build: f64,
    render: f64,
    /// Load, build, render.
    cpu: [Option<f64>; 3],
    /// After the load, after the build, at the end.
    peak_rss: [Option<usize>; 3],
    /// The Embree build settings (`auto` resolved), when Embree traced.
    embree: Option<serde_json::Value>,
}

/// Writes text to `path` through a temporary file and a rename, so no partial file is left.
fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("{}: not a file name", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        anyhow!("writing {}: {e}", path.display())
    })
}

fn cmd_compare(a: CompareArgs) -> Result<()> {
    let img = lumiere::film::read_image(&a.image)?;
    let reference = lumiere::film::read_image(&a.reference)?;
    let m = compare_with(&img, &reference, &CompareOptions::default())?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&m)?);
    } else {
        println!("{m}");
    }
    if let Some(d) = &a.diff {
        write_image(d, &diff_image(&img, &reference)?, 0.0)?;
    }
    Ok(())
}

fn cmd_info(a: InfoArgs) -> Result<()> {
    let loaded = load_scene(&a.scene)?;
    let s = &loaded.scene;
    let options = a.accel.embree_options(s.triangle_count(), None)?;
    let start = Instant::now();
    let build_cpu_start = accel::bench::process_cpu_seconds();
    let tracer = EmbreeTracer::build(Arc::clone(&s.mesh), &options)?;
    let build = start.elapsed().as_secs_f64();
    let build_cpu = cpu_since(build_cpu_start);
    println!("scene:      {}", a.scene.scene.display());
    println!("triangles:  {}", s.triangle_count());
    println!("vertices:   {}", s.mesh.vertex_count());
    println!("materials:  {}", s.materials.len());
    println!(
        "emitters:   {} triangles, {} point lights",
        s.emitters.len(),
        s.point_lights.len()
    );
    println!("bounds:     {:?} .. {:?}", s.bounds_min, s.bounds_max);
    println!("mesh bytes: {}", s.mesh.heap_bytes());
    println!("bvh bytes:  {} ({})", tracer.memory_bytes(), tracer.name());
    println!(
        "bvh build:  quality {:?}, compact {}, robust {}",
        options.quality, options.flags.compact, options.flags.robust
    );
    let cpu = |c: Option<f64>| c.map_or(String::new(), |c| format!(" ({c:.2} CPU s)"));
    println!(
        "load:       {:.3} s{}",
        loaded.seconds,
        cpu(loaded.cpu_seconds)
    );
    println!("build:      {build:.3} s{}", cpu(build_cpu));
    if let Some(peak) = accel::bench::peak_rss_bytes() {
        println!("peak rss:   {peak} bytes");
    }
    Ok(())
}
