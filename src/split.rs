//! Part of the `lumiere` binary (not the library): the command-line side of split renders
//! (`--crop`, `--sample-range`, the parts with their sidecars that `lumiere merge` joins), of
//! `--max-memory`, and of Ctrl-C.
//!
//! Ctrl-C (SIGINT) sets the render's cancel flag: tiles not yet started are skipped, tiles in
//! flight finish (16×16 pixels, well under a second at ordinary spp), and the outputs are written
//! with the samples done so far, atomically, each with `OUT.json` / `OUT.film` sidecars that say
//! `"interrupted": true` and how many pixels are done (the others are black, count 0). If no
//! tile finished, nothing is written and existing files stay as they were. The process then exits
//! with status 130. A second Ctrl-C exits at once (outputs being renamed into place are either
//! the old or the new file, never a partial one).

use anyhow::{anyhow, bail, Context as _, Result};
use lumiere::film::part::{self, Fnv64, PartMeta, PART_FORMAT};
use lumiere::film::{write_image, Film};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The render was stopped by Ctrl-C; `main` exits with 130 on it.
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

/// Installs the SIGINT handler and returns the cancel flag it sets.
pub fn install_interrupt_handler() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = Arc::clone(&flag);
    ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            eprintln!("\ninterrupted again: exiting without writing");
            std::process::exit(130);
        }
        eprintln!("\ninterrupted: finishing the tiles in flight, then writing what is done (Ctrl-C again to quit at once)");
    })
    .context("installing the Ctrl-C handler")?;
    Ok(flag)
}

/// `--crop X0,Y0,X1,Y1`, checked against the image size.
pub fn parse_crop(s: &str, width: u32, height: u32) -> Result<[u32; 4]> {
    let v: Vec<u32> = s
        .split(',')
        .map(|t| t.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow!("--crop {s:?}: expected four whole numbers X0,Y0,X1,Y1"))?;
    let w: [u32; 4] = v
        .try_into()
        .map_err(|_| anyhow!("--crop {s:?}: expected exactly four numbers X0,Y0,X1,Y1"))?;
    part::check_window(w, width, height).map_err(|e| anyhow!("--crop {s:?}: {e}"))?;
    Ok(w)
}

/// `--sample-range A..B`, checked against `0..spp`.
pub fn parse_sample_range(s: &str, spp: u32) -> Result<std::ops::Range<u32>> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| anyhow!("--sample-range {s:?}: expected A..B, e.g. 0..64"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|_| anyhow!("--sample-range {s:?}: {t:?} is not a whole number"))
    };
    let (a, b) = (num(a)?, num(b)?);
    if a >= b {
        bail!("--sample-range {s:?}: the range is empty (need A < B)");
    }
    if b > spp {
        bail!("--sample-range {s:?}: reaches past --spp {spp} (the range is of camera samples 0..{spp})");
    }
    Ok(a..b)
}

/// `--max-memory`: bytes, with an optional K, M, G or T suffix (powers of 1024, `B`/`iB` allowed).
pub fn parse_bytes(s: &str) -> Result<usize> {
    let t = s.trim();
    let t = t
        .strip_suffix("iB")
        .or_else(|| t.strip_suffix('B'))
        .unwrap_or(t);
    let (digits, shift) = match t.chars().last().map(|c| c.to_ascii_uppercase()) {
        Some('K') => (&t[..t.len() - 1], 10),
        Some('M') => (&t[..t.len() - 1], 20),
        Some('G') => (&t[..t.len() - 1], 30),
        Some('T') => (&t[..t.len() - 1], 40),
        _ => (t, 0),
    };
    let n: u64 = digits.trim().parse().map_err(|_| {
        anyhow!("--max-memory {s:?}: expected a byte count like 1073741824, 512M or 2G")
    })?;
    if n == 0 {
        bail!("--max-memory {s:?}: the limit must be above 0");
    }
    n.checked_mul(1u64 << shift)
        .and_then(|b| usize::try_from(b).ok())
        .ok_or_else(|| anyhow!("--max-memory {s:?}: too large"))
}

/// FNV-1a 64 over the OBJ file, the MTL libraries it names (those that exist) and `settings`
/// (every setting that changes the image, as text).
pub fn scene_hash(obj: &Path, settings: &str) -> Result<String> {
    let mut h = Fnv64::default();
    let bytes = std::fs::read(obj).with_context(|| format!("reading {}", obj.display()))?;
    h.field(&bytes);
    let text = String::from_utf8_lossy(&bytes);
    let dir = obj.parent().unwrap_or(Path::new(""));
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if words.next() != Some("mtllib") {
            continue;
        }
        let rest = line.trim_start()["mtllib".len()..].trim();
        // One name with spaces, or several names.
        let mut names: Vec<&str> = vec![rest];
        if !dir.join(rest).is_file() {
            names = rest.split_whitespace().collect();
        }
        for n in names {
            h.field(n.as_bytes());
            if let Ok(mtl) = std::fs::read(dir.join(n)) {
                h.field(&mtl);
            }
        }
    }
    h.field(settings.as_bytes());
    Ok(h.hex())
}

/// [`scene_hash`] of a scene file of many meshes: the scene file's bytes (its transforms and
/// materials), then each mesh file with its MTL libraries, then the settings.
pub fn scene_hash_of_files(
    scene_file: &Path,
    meshes: &[PathBuf],
    settings: &str,
) -> Result<String> {
    let mut h = Fnv64::default();
    let text =
        std::fs::read(scene_file).with_context(|| format!("reading {}", scene_file.display()))?;
    h.field(&text);
    for m in meshes {
        h.field(scene_hash(m, "")?.as_bytes());
    }
    h.field(settings.as_bytes());
    Ok(h.hex())
}

/// What a render held, for its outputs' sidecars.
pub struct PartInfo {
    pub window: [u32; 4],
    pub samples: std::ops::Range<u32>,
    pub spp: u32,
    pub seed: u64,
    pub scene_hash: String,
    pub interrupted: bool,
    /// Adaptive sampling chose the pixels' counts (up to the sample range's length).
    pub adaptive: bool,
}

/// Writes each output (the window's mean image) with its `.json` and `.film` sidecars. Returns
/// the number of finished pixels.
pub fn write_parts(outs: &[PathBuf], film: &Film, info: &PartInfo, exposure: f32) -> Result<u64> {
    let per_pixel = u64::from(info.samples.end - info.samples.start);
    let done = if info.adaptive {
        part::pixels_with_samples(film, info.window)
    } else {
        part::pixels_done(film, info.window, per_pixel)
    };
    let full = [0, 0, film.width(), film.height()];
    let image = film.to_image();
    let image = if info.window == full {
        image
    } else {
        part::crop_image(&image, info.window)
    };
    for path in outs {
        write_image(path, &image, exposure)
            .with_context(|| format!("writing {}", path.display()))?;
        let meta = PartMeta {
            format: PART_FORMAT,
            width: film.width(),
            height: film.height(),
            window: info.window,
            samples: [info.samples.start, info.samples.end],
            spp: info.spp,
            seed: info.seed,
            scene_hash: info.scene_hash.clone(),
            interrupted: info.interrupted,
            pixels_done: done,
            film_hash: String::new(),
            adaptive: info.adaptive,
        };
        part::write_part(path, film, meta)?;
    }
    Ok(done)
}
