//! The scene arguments every subcommand shares, and loading the scene they name.

use anyhow::{anyhow, bail, Result};
use clap::Args;
use glam::Vec3;
use lumiere::procstat;
use lumiere::scene::{load_mesh, LoadOptions, ObjParser, PointLight, SceneFile};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub(crate) struct SceneArgs {
    /// The scene: an .obj or .ply file, or a .toml scene file.
    pub(crate) scene: PathBuf,
    /// Make a material emissive: NAME=R,G,B (radiance). May be repeated.
    #[arg(long = "emit", value_name = "MATERIAL=R,G,B")]
    pub(crate) emit: Vec<String>,
    /// Add a point light: X,Y,Z,R,G,B (position, intensity). May be repeated.
    #[arg(
        long = "point-light",
        allow_hyphen_values = true,
        value_name = "X,Y,Z,R,G,B"
    )]
    pub(crate) point_light: Vec<String>,
    /// OBJ parser: auto (our parallel parser, tobj for anything it does not cover) or tobj.
    #[arg(long = "obj-parser", default_value = "auto", value_parser = ["auto", "tobj"])]
    pub(crate) obj_parser: String,
}

/// Parses "a,b,c" into exactly `N` finite floats.
pub(crate) fn floats<const N: usize>(s: &str, what: &str) -> Result<[f32; N]> {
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

pub(crate) fn parse_size(s: &str) -> Result<(u32, u32)> {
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
pub(crate) struct Loaded {
    pub(crate) file: Option<SceneFile>,
    pub(crate) options: LoadOptions,
    pub(crate) scene: lumiere::scene::Scene,
    pub(crate) seconds: f64,
    /// Process CPU time of the load (every thread), when the kernel reports it.
    pub(crate) cpu_seconds: Option<f64>,
}

pub(crate) fn load_scene(a: &SceneArgs) -> Result<Loaded> {
    let start = Instant::now();
    let cpu_start = procstat::process_cpu_seconds();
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
    if a.obj_parser == "tobj" {
        opts.parser = ObjParser::Tobj;
    }
    let scene = match &file {
        Some(f) => f.load_scene(&opts)?,
        None => load_mesh(&a.scene, &opts)?,
    };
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

/// Process CPU seconds since `start` (from [`procstat::process_cpu_seconds`]).
pub(crate) fn cpu_since(start: Option<f64>) -> Option<f64> {
    Some(procstat::process_cpu_seconds()? - start?)
}
