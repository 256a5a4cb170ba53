//! `lumiere gen`, `merge` and `version` (`bench-accel` is in `accel.rs`).

use super::render::check_output_format;
use crate::split::{write_parts, PartInfo};
use anyhow::Result;
use clap::Args;
use lumiere::accel;
use lumiere::film::part;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct MergeArgs {
    /// The parts: the outputs of `render --crop ... --sample-range ...` (their .json and .film
    /// sidecars are read).
    #[arg(required = true)]
    pub(crate) parts: Vec<PathBuf>,
    /// The merged image (any supported format); gets .json and .film sidecars too.
    #[arg(long = "out", short = 'o', value_name = "FILE")]
    pub(crate) out: PathBuf,
    /// Exposure in stops for PNG output.
    #[arg(long, default_value_t = 0.0)]
    pub(crate) exposure: f32,
}

#[derive(Args)]
pub(crate) struct GenArgs {
    /// Approximate triangle count (10^4 .. 10^7 and beyond).
    #[arg(long, default_value_t = 100_000)]
    pub(crate) triangles: usize,
    /// Output mesh: `.ply` is binary little-endian PLY, streamed as it is generated (for
    /// 10^8 triangles and more); anything else is a Wavefront OBJ.
    #[arg(long = "out", short = 'o')]
    pub(crate) out: PathBuf,
}

/// `lumiere gen`: a displaced sphere of about `--triangles` triangles as OBJ or PLY.
pub(crate) fn cmd_gen(a: GenArgs) -> Result<()> {
    let is_ply = a
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ply"));
    if is_ply {
        let grid = accel::gen::SphereGrid::new(a.triangles);
        accel::gen::write_ply(&grid, &a.out)?;
        eprintln!(
            "{}: {} triangles, {} vertices",
            a.out.display(),
            grid.triangle_count(),
            grid.vertex_count()
        );
        return Ok(());
    }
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

/// `lumiere merge PART... --out FULL`: the parts of a split render joined into one image, with
/// sidecars of its own.
pub(crate) fn cmd_merge(a: MergeArgs) -> Result<()> {
    check_output_format(&a.out)?;
    let read: Vec<part::Part> = a
        .parts
        .iter()
        .map(|p| part::read_part(p))
        .collect::<Result<_, _>>()?;
    let film = part::merge_parts(&read)?;
    let m = &read[0].meta;
    let info = PartInfo {
        window: [0, 0, m.width, m.height],
        samples: 0..m.spp,
        spp: m.spp,
        seed: m.seed,
        scene_hash: m.scene_hash.clone(),
        interrupted: false,
        adaptive: m.adaptive,
    };
    write_parts(std::slice::from_ref(&a.out), &film, &info, a.exposure)?;
    eprintln!(
        "merged {} parts: {}x{}, {} spp -> {}",
        read.len(),
        m.width,
        m.height,
        m.spp,
        a.out.display()
    );
    Ok(())
}

/// `lumiere version`: this build's version, the Embree it links and its packet width.
pub(crate) fn cmd_version() -> Result<()> {
    outln!(
        "lumiere {} (Embree {})",
        env!("CARGO_PKG_VERSION"),
        lumiere::embree::version()
    );
    match lumiere::embree::Device::new() {
        Ok(d) if d.native_ray16() => outln!("ray packets: 16 wide (native)"),
        Ok(_) => outln!("ray packets: 8 wide"),
        Err(e) => outln!("ray packets: unknown ({e})"),
    }
    Ok(())
}
