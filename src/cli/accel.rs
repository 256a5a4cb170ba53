//! How the acceleration structure is chosen and built (`--accel`, `--embree-*`).

use anyhow::{anyhow, bail, Result};
use clap::Args;
use lumiere::accel::{self, Backend, EmbreeOptions, Tracer};
use lumiere::embree::{BuildQuality, SceneFlags};

/// How the acceleration structure is built.
#[derive(Args, Clone)]
pub(crate) struct AccelArgs {
    /// Acceleration structure: embree, or a pure-Rust BVH named after its crate: obvhs
    /// (compressed 8-wide), obvhs-bvh2, bvh, parry (binned SAH) or parry-ploc.
    #[arg(long, default_value = "embree")]
    pub(crate) accel: String,
    /// Embree build quality: low (Morton), medium, high, or auto: high, but low from
    /// 4 000 000 triangles on (a build several times faster, rays about 30 % slower).
    #[arg(long = "embree-quality", default_value = "auto")]
    pub(crate) embree_quality: String,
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
    pub(crate) embree_compact: String,
    /// Embree's robust mode (watertight on shared edges): on (default) or off (faster).
    #[arg(long = "embree-robust", default_value = "on")]
    pub(crate) embree_robust: String,
    /// Rays per packet of batched queries: 8, or 16 (the default where Embree and the CPU
    /// support it natively).
    #[arg(long = "embree-packet", value_name = "WIDTH")]
    pub(crate) embree_packet: Option<usize>,
}

impl AccelArgs {
    /// The Embree build for a mesh of `triangles`, with the `auto` settings resolved.
    pub(crate) fn embree_options(
        &self,
        triangles: usize,
        max_memory: Option<usize>,
    ) -> Result<EmbreeOptions> {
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

    /// The chosen backend over the scene's meshes and instances.
    pub(crate) fn build(
        &self,
        geometry: &lumiere::geometry::Instances,
        options: &EmbreeOptions,
    ) -> Result<Box<dyn Tracer>> {
        let backend: Backend = self.accel.parse()?;
        Ok(accel::build_instances(backend, geometry, options)?)
    }
}

/// How an Embree build was set up, for `--stats` and `info`.
pub(crate) fn embree_settings_json(options: &EmbreeOptions) -> serde_json::Value {
    serde_json::json!({
        "quality": format!("{:?}", options.quality).to_lowercase(),
        "compact": options.flags.compact,
        "robust": options.flags.robust,
    })
}

/// `lumiere bench-accel`: every backend on the same rays (see `lumiere::accel_bench`).
#[derive(Args)]
pub(crate) struct BenchAccelArgs {
    /// Backends: `all`, or a comma-separated list of embree, obvhs, obvhs-bvh2, bvh, parry,
    /// parry-ploc.
    #[arg(long, value_delimiter = ',', default_value = "all")]
    pub(crate) backends: Vec<String>,
    /// Sizes of the generated displaced spheres, in triangles (`1e5` or `100000`); none with
    /// `--mesh` only.
    #[arg(long, value_delimiter = ',', default_value = "1e4,1e5,1e6")]
    pub(crate) sizes: Vec<String>,
    /// Mesh or scene files (.obj, .ply, .toml) to measure as well (their camera and lights for
    /// the captured render; a point light is added when they have no light).
    #[arg(long = "mesh", value_name = "FILE")]
    pub(crate) meshes: Vec<std::path::PathBuf>,
    /// Timed passes per ray set (the median is reported, with the fastest and slowest).
    #[arg(long, default_value_t = 3)]
    pub(crate) passes: usize,
    /// Builds per backend and thread count (the median is reported).
    #[arg(long = "build-passes", default_value_t = 3)]
    pub(crate) build_passes: usize,
    /// Thread counts of the builds.
    #[arg(long = "build-threads", value_delimiter = ',', default_value = "1,2")]
    pub(crate) build_threads: Vec<usize>,
    /// Side of the camera image (camera rays, and the hits AO rays start from).
    #[arg(long = "camera-size", default_value_t = 512)]
    pub(crate) camera_size: u32,
    /// Side of the captured render (its shadow and bounce rays).
    #[arg(long = "capture-size", default_value_t = 512)]
    pub(crate) capture_size: u32,
    /// Where the CSVs, accel.md, the parity listing and the plots go.
    #[arg(long = "out-dir", default_value = "bench-accel")]
    pub(crate) out_dir: std::path::PathBuf,
    /// Measure nothing: plot the accel-build.csv and accel-trace.csv of an earlier run in this
    /// directory into --out-dir.
    #[arg(long, value_name = "DIR")]
    pub(crate) plot: Option<std::path::PathBuf>,
}

/// A triangle count written as an integer or in scientific notation (`1e6`, `2.5e5`).
fn parse_count(s: &str) -> Result<usize> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| anyhow!("--sizes: {s:?} is not a number"))?;
    if !((1.0..=1e10).contains(&v) && v.fract() == 0.0) {
        bail!("--sizes: {s:?} must be a whole number of triangles from 1 to 1e10");
    }
    Ok(v as usize)
}

/// `lumiere bench-accel`: measure (or, with `--plot`, only plot).
pub(crate) fn cmd_bench_accel(a: BenchAccelArgs) -> Result<()> {
    use lumiere::accel_bench::{self as ab, report};
    if let Some(dir) = &a.plot {
        let read = |name: &str| {
            let p = dir.join(name);
            std::fs::read_to_string(&p).map_err(|e| anyhow!("reading {}: {e}", p.display()))
        };
        let results = report::read_csv(&read("accel-build.csv")?, &read("accel-trace.csv")?)
            .map_err(|e| anyhow!("{}: {e}", dir.display()))?;
        std::fs::create_dir_all(&a.out_dir)?;
        ab::plot::write_plots(&results, &a.out_dir)?;
        eprintln!("wrote the plots into {}", a.out_dir.display());
        return Ok(());
    }
    let backends = if a.backends.iter().any(|b| b == "all") {
        Backend::ALL.to_vec()
    } else {
        a.backends
            .iter()
            .map(|b| b.parse::<Backend>())
            .collect::<Result<Vec<_>, _>>()?
    };
    if a.passes == 0 || a.build_passes == 0 || a.build_threads.contains(&0) {
        bail!("--passes, --build-passes and --build-threads must be at least 1");
    }
    let config = ab::BenchConfig {
        backends,
        camera_size: a.camera_size.max(1),
        capture_size: a.capture_size.max(1),
        passes: a.passes,
        build_passes: a.build_passes,
        build_threads: a.build_threads.clone(),
        ..ab::BenchConfig::default()
    };
    let sizes = a
        .sizes
        .iter()
        .filter(|s| !s.trim().is_empty())
        .map(|s| parse_count(s))
        .collect::<Result<Vec<_>>>()?;
    let mut results = Vec::new();
    for n in sizes {
        results.push(ab::bench_size(n, &config)?);
        report::write_all(&results, &a.out_dir)?;
    }
    for path in &a.meshes {
        let mut bs = lumiere::bench::load_bench_scene(path, Some((a.capture_size, a.capture_size)))
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        if bs.scene.point_lights.is_empty() && bs.scene.emitters.is_empty() {
            let (c, r) = ab::bounding_sphere(&bs.scene.mesh);
            bs.scene.point_lights.push(lumiere::scene::PointLight {
                position: c + r * glam::Vec3::new(2.0, 3.0, 1.5),
                intensity: glam::Vec3::splat(10.0 * r * r),
            });
        }
        let mesh = std::sync::Arc::clone(&bs.scene.mesh);
        let label = path.file_name().map_or_else(
            || path.display().to_string(),
            |f| f.to_string_lossy().into(),
        );
        results.push(ab::bench_mesh(
            &label, &mesh, &bs.scene, &bs.camera, &config,
        )?);
        report::write_all(&results, &a.out_dir)?;
    }
    eprintln!(
        "wrote accel.md, accel-*.csv, accel-parity.txt and the plots into {}",
        a.out_dir.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_count;

    #[test]
    fn sizes_parse_in_scientific_notation_and_bad_ones_are_errors() {
        assert_eq!(parse_count("1e6").unwrap(), 1_000_000);
        assert_eq!(parse_count("2.5e5").unwrap(), 250_000);
        assert_eq!(parse_count(" 100000 ").unwrap(), 100_000);
        for bad in ["0", "1.5", "abc", "-1e4", "1e11", "NaN"] {
            let e = parse_count(bad).unwrap_err().to_string();
            assert!(e.contains("--sizes"), "{bad}: {e}");
        }
    }
}
