//! `lumiere compare` and `lumiere info`.

use super::accel::AccelArgs;
use super::scene::{cpu_since, load_scene, SceneArgs};
use anyhow::Result;
use clap::Args;
use lumiere::accel::{EmbreeTracer, Tracer};
use lumiere::film::write_image;
use lumiere::metrics::{compare_with, diff_image, CompareOptions};
use lumiere::procstat;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

#[derive(Args)]
pub(crate) struct CompareArgs {
    /// The image to judge.
    pub(crate) image: PathBuf,
    /// The reference.
    pub(crate) reference: PathBuf,
    /// Print the metrics as JSON.
    #[arg(long)]
    pub(crate) json: bool,
    /// Write a false-colour map of the relative error (PNG).
    #[arg(long, value_name = "OUT.png")]
    pub(crate) diff: Option<PathBuf>,
}

#[derive(Args)]
pub(crate) struct InfoArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    #[command(flatten)]
    pub(crate) accel: AccelArgs,
}

pub(crate) fn cmd_compare(a: CompareArgs) -> Result<()> {
    let img = lumiere::film::read_image(&a.image)?;
    let reference = lumiere::film::read_image(&a.reference)?;
    let m = compare_with(&img, &reference, &CompareOptions::default())?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&m)?);
    } else {
        outln!("{m}");
    }
    if let Some(d) = &a.diff {
        write_image(d, &diff_image(&img, &reference)?, 0.0)?;
    }
    Ok(())
}

pub(crate) fn cmd_info(a: InfoArgs) -> Result<()> {
    let loaded = load_scene(&a.scene)?;
    let s = &loaded.scene;
    let options = a.accel.embree_options(s.triangle_count(), None)?;
    let start = Instant::now();
    let build_cpu_start = procstat::process_cpu_seconds();
    let tracer = match s.geometry.as_single() {
        Some(mesh) => EmbreeTracer::build(Arc::clone(mesh), &options)?,
        None => EmbreeTracer::build_instances(&s.geometry, &options)?,
    };
    let build = start.elapsed().as_secs_f64();
    let build_cpu = cpu_since(build_cpu_start);
    outln!("scene:      {}", a.scene.scene.display());
    outln!("triangles:  {}", s.triangle_count());
    if s.geometry.as_single().is_none() {
        outln!(
            "instances:  {} of {} meshes, {} triangles placed",
            s.geometry.instances.len(),
            s.geometry.meshes.len(),
            s.instanced_triangle_count()
        );
    }
    let vertices: usize = s.geometry.meshes.iter().map(|m| m.vertex_count()).sum();
    let mesh_bytes: usize = s.geometry.meshes.iter().map(|m| m.heap_bytes()).sum();
    outln!("vertices:   {vertices}");
    outln!("materials:  {}", s.materials.len());
    outln!(
        "emitters:   {} triangles, {} point lights",
        s.emitters.len(),
        s.point_lights.len()
    );
    outln!("bounds:     {:?} .. {:?}", s.bounds_min, s.bounds_max);
    outln!("mesh bytes: {mesh_bytes}");
    outln!("bvh bytes:  {} ({})", tracer.memory_bytes(), tracer.name());
    outln!(
        "bvh build:  quality {:?}, compact {}, robust {}",
        options.quality,
        options.flags.compact,
        options.flags.robust
    );
    let cpu = |c: Option<f64>| c.map_or(String::new(), |c| format!(" ({c:.2} CPU s)"));
    outln!(
        "load:       {:.3} s{}",
        loaded.seconds,
        cpu(loaded.cpu_seconds)
    );
    outln!("build:      {build:.3} s{}", cpu(build_cpu));
    if let Some(peak) = procstat::peak_rss_bytes() {
        outln!("peak rss:   {peak} bytes");
    }
    Ok(())
}
