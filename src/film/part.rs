//! Parts of a split render, and merging them back into one film.
//!
//! A render split with `--crop X0,Y0,X1,Y1` and `--sample-range A..B` writes, beside each image
//! `OUT` (e.g. `tile3.exr`, holding the mean of the window only):
//!
//! - `OUT.json`, the [`PartMeta`]: image size, window, sample range, spp, seed, the scene hash
//!   (FNV-1a 64 over the OBJ/MTL bytes and every setting that changes the image), whether the
//!   render was interrupted, and the FNV-1a 64 of the `.film` file it belongs to;
//! - `OUT.film`, the window's per-pixel sums and counts, losslessly, so that parts add up
//!   exactly (a mean image cannot be merged exactly). Layout, all little-endian:
//!
//!   | bytes | field |
//!   |---|---|
//!   | 8 | magic `LUMFILM2` |
//!   | 7 × 4 | u32 image width, image height, window x0, y0, x1, y1, error model (0: i.i.d. samples, B ≥ 1: B error batches) |
//!   | n × (32 + 8k) | per pixel of the window, row-major: f64 sum r, g, b, u64 count, then the k f64 error statistics of the model (k = 1 for i.i.d., B for batches; `variance`) |
//!
//!   where n = (x1 − x0)(y1 − y0); the file's length must match exactly.
//!
//! [`merge_parts`] checks that parts agree (size, seed, spp, scene hash), that none was
//! interrupted, and that every pixel gets every camera sample `0..spp` exactly once, naming the
//! missing window and samples, or the two overlapping parts; then adds the f64 sums and u64
//! counts. Since the RNG is keyed by (seed, pixel, sample), each part holds the very samples a
//! full render takes; the merged sums equal a full render's bit for bit whenever a pixel's partial
//! sums are exact in f64 (f32 samples whose magnitudes span less than about 2^29, as they do in
//! practice), because then the order of the additions does not matter.

use std::fs;
use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::{ErrorModel, Film, Image};

/// The most error batches a `.film` header may declare (a bound against corrupt headers).
pub const MAX_ERROR_BATCHES: u32 = 1024;

/// Magic bytes opening a `.film` file.
const MAGIC: &[u8; 8] = b"LUMFILM2";
/// Header length of a `.film` file: magic and seven u32.
const HEADER_BYTES: usize = 8 + 7 * 4;
/// Bytes per pixel in a `.film` file before the error statistics: three f64 and one u64.
const PIXEL_BYTES: usize = 32;
/// Version of the JSON sidecar; bumped when its meaning changes.
pub const PART_FORMAT: u32 = 2;

/// FNV-1a, 64 bit: a small, stable hash (not cryptographic) for compatibility checks.
#[derive(Clone, Debug)]
pub struct Fnv64(u64);

impl Default for Fnv64 {
    fn default() -> Self {
        Fnv64(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv64 {
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Feeds a length-prefixed field, so that ("ab", "c") and ("a", "bc") differ.
    pub fn field(&mut self, bytes: &[u8]) {
        self.write(&(bytes.len() as u64).to_le_bytes());
        self.write(bytes);
    }

    /// The hash as 16 hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// What a part holds: the `.json` sidecar.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartMeta {
    /// [`PART_FORMAT`].
    pub format: u32,
    /// Full image size.
    pub width: u32,
    pub height: u32,
    /// Pixel window `[x0, y0, x1, y1)` in the full image.
    pub window: [u32; 4],
    /// Camera samples `[a, b)` of each pixel of the window.
    pub samples: [u32; 2],
    /// Samples per pixel of the full render (`samples` is a sub-range of `0..spp`).
    pub spp: u32,
    pub seed: u64,
    /// FNV-1a 64 over the scene files and the settings that change the image.
    pub scene_hash: String,
    /// The render was stopped early (Ctrl-C): some pixels of the window hold no samples.
    pub interrupted: bool,
    /// Pixels of the window that hold all their samples.
    pub pixels_done: u64,
    /// FNV-1a 64 of the `.film` file written with this sidecar.
    pub film_hash: String,
    /// Adaptive sampling chose each pixel's count: a finished pixel holds between 1 and all of
    /// `samples` (the first of them, in order), so parts of an adaptive render can only be split
    /// by window.
    #[serde(default)]
    pub adaptive: bool,
}

/// Why parts cannot be written, read or merged. Messages name the part.
#[derive(Debug, thiserror::Error)]
pub enum PartError {
    #[error("{}: {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        source: std::io::Error,
    },
    #[error("{}: {reason}", path.display())]
    Invalid { path: PathBuf, reason: String },
    #[error("{0}")]
    Merge(String),
    #[error(transparent)]
    Film(#[from] super::FilmError),
}

/// The sidecar paths of an output: `OUT.json` and `OUT.film`.
pub fn sidecar_paths(out: &Path) -> (PathBuf, PathBuf) {
    let mut json = out.as_os_str().to_owned();
    json.push(".json");
    let mut film = out.as_os_str().to_owned();
    film.push(".film");
    (PathBuf::from(json), PathBuf::from(film))
}

/// Checks a window against an image size: non-empty and inside.
pub fn check_window(window: [u32; 4], width: u32, height: u32) -> Result<(), String> {
    let [x0, y0, x1, y1] = window;
    if x0 >= x1 || y0 >= y1 {
        return Err(format!(
            "window {x0},{y0},{x1},{y1} is empty (need X0 < X1 and Y0 < Y1)"
        ));
    }
    if x1 > width || y1 > height {
        return Err(format!(
            "window {x0},{y0},{x1},{y1} reaches outside the {width}x{height} image"
        ));
    }
    Ok(())
}

/// The window of a full-size film as `.film` bytes.
pub fn encode_film(film: &Film, window: [u32; 4]) -> Vec<u8> {
    let [x0, y0, x1, y1] = window;
    let n = ((x1 - x0) as usize) * ((y1 - y0) as usize);
    let model = film.model();
    let k = model.stride();
    let mut out = Vec::with_capacity(HEADER_BYTES + n * (PIXEL_BYTES + 8 * k));
    out.extend_from_slice(MAGIC);
    for v in [film.width(), film.height(), x0, y0, x1, y1, model.code()] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for y in y0..y1 {
        for x in x0..x1 {
            let i = y as usize * film.width() as usize + x as usize;
            let s = film.sums()[i];
            for c in [s.x, s.y, s.z] {
                out.extend_from_slice(&c.to_le_bytes());
            }
            out.extend_from_slice(&film.counts()[i].to_le_bytes());
            for m in &film.moments()[i * k..(i + 1) * k] {
                out.extend_from_slice(&m.to_le_bytes());
            }
        }
    }
    out
}

/// A `.film` file's contents: image size, window, and the window's sums and counts.
#[derive(Clone, Debug, PartialEq)]
pub struct FilmWindow {
    pub width: u32,
    pub height: u32,
    pub window: [u32; 4],
    pub sums: Vec<DVec3>,
    pub counts: Vec<u64>,
    /// The error model and its per-pixel statistics ([`ErrorModel::stride`] per pixel).
    pub model: ErrorModel,
    pub moments: Vec<f64>,
}

/// Parses `.film` bytes; `path` is for messages.
pub fn decode_film(bytes: &[u8], path: &Path) -> Result<FilmWindow, PartError> {
    let invalid = |reason: String| PartError::Invalid {
        path: path.to_path_buf(),
        reason,
    };
    if bytes.len() < HEADER_BYTES || &bytes[..8] != MAGIC {
        return Err(invalid(
            "not a lumiere .film file (bad magic or too short)".into(),
        ));
    }
    let u32_at = |i: usize| {
        let o = 8 + 4 * i;
        u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]])
    };
    let (width, height) = (u32_at(0), u32_at(1));
    let window = [u32_at(2), u32_at(3), u32_at(4), u32_at(5)];
    check_window(window, width, height).map_err(invalid)?;
    let code = u32_at(6);
    if code > MAX_ERROR_BATCHES {
        return Err(invalid(format!(
            "error model {code}: at most {MAX_ERROR_BATCHES} error batches"
        )));
    }
    let model = ErrorModel::from_code(code);
    let k = model.stride();
    let n = (window[2] - window[0]) as u64 * (window[3] - window[1]) as u64;
    let pixel_bytes = PIXEL_BYTES + 8 * k;
    let expected = HEADER_BYTES as u64 + n * pixel_bytes as u64;
    if bytes.len() as u64 != expected {
        return Err(invalid(format!(
            "truncated or padded: {} bytes, the header's window needs {expected}",
            bytes.len()
        )));
    }
    let mut sums = Vec::with_capacity(n as usize);
    let mut counts = Vec::with_capacity(n as usize);
    let mut moments = Vec::with_capacity(n as usize * k);
    for px in bytes[HEADER_BYTES..].chunks_exact(pixel_bytes) {
        let word = |k: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&px[8 * k..8 * k + 8]);
            b
        };
        sums.push(DVec3::new(
            f64::from_le_bytes(word(0)),
            f64::from_le_bytes(word(1)),
            f64::from_le_bytes(word(2)),
        ));
        counts.push(u64::from_le_bytes(word(3)));
        moments.extend((0..k).map(|j| f64::from_le_bytes(word(4 + j))));
    }
    Ok(FilmWindow {
        width,
        height,
        window,
        sums,
        counts,
        model,
        moments,
    })
}

/// The window of a full-size image.
pub fn crop_image(image: &Image, window: [u32; 4]) -> Image {
    let [x0, y0, x1, y1] = window;
    let mut data = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
    for y in y0..y1 {
        let row = y as usize * image.width as usize;
        data.extend_from_slice(&image.data[row + x0 as usize..row + x1 as usize]);
    }
    Image {
        width: x1 - x0,
        height: y1 - y0,
        data,
    }
}

/// Pixels of `window` whose count is `per_pixel` (a finished pixel of a part).
pub fn pixels_done(film: &Film, window: [u32; 4], per_pixel: u64) -> u64 {
    let [x0, y0, x1, y1] = window;
    let mut done = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            if film.counts()[y as usize * film.width() as usize + x as usize] == per_pixel {
                done += 1;
            }
        }
    }
    done
}

/// The row-major indices of the pixels of `window` in an image `width` pixels wide.
pub fn window_indices([x0, y0, x1, y1]: [u32; 4], width: u32) -> impl Iterator<Item = usize> {
    let w = width as usize;
    (y0..y1).flat_map(move |y| (x0..x1).map(move |x| y as usize * w + x as usize))
}

/// Pixels of `window` holding at least one sample (a finished pixel of an adaptive part).
pub fn pixels_with_samples(film: &Film, window: [u32; 4]) -> u64 {
    window_indices(window, film.width())
        .filter(|&i| film.counts()[i] > 0)
        .count() as u64
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PartError> {
    crate::fsutil::write_atomic(path, bytes).map_err(|e| PartError::Io {
        path: path.to_path_buf(),
        action: e.step.action(),
        source: e.source,
    })
}

/// Writes `OUT.film` and then `OUT.json` (each atomically) for the output `out`; `meta`'s
/// `film_hash` is filled in here.
pub fn write_part(out: &Path, film: &Film, mut meta: PartMeta) -> Result<(), PartError> {
    let (json_path, film_path) = sidecar_paths(out);
    let bytes = encode_film(film, meta.window);
    let mut h = Fnv64::default();
    h.write(&bytes);
    meta.film_hash = h.hex();
    write_atomic(&film_path, &bytes)?;
    let json = serde_json::to_string_pretty(&meta).map_err(|e| PartError::Invalid {
        path: json_path.clone(),
        reason: e.to_string(),
    })?;
    write_atomic(&json_path, format!("{json}\n").as_bytes())
}

/// A part read back: its name (the output path given), sidecar and film window.
#[derive(Clone, Debug)]
pub struct Part {
    pub path: PathBuf,
    pub meta: PartMeta,
    pub film: FilmWindow,
}

/// Reads the sidecars of the output `out` and checks that they agree with each other.
pub fn read_part(out: &Path) -> Result<Part, PartError> {
    let (json_path, film_path) = sidecar_paths(out);
    let read = |p: &Path| {
        fs::read(p).map_err(|source| PartError::Io {
            path: p.to_path_buf(),
            action: "reading part sidecar",
            source,
        })
    };
    let json = read(&json_path)?;
    let meta: PartMeta = serde_json::from_slice(&json).map_err(|e| PartError::Invalid {
        path: json_path.clone(),
        reason: format!("not a part sidecar: {e}"),
    })?;
    let invalid = |reason: String| PartError::Invalid {
        path: out.to_path_buf(),
        reason,
    };
    if meta.format != PART_FORMAT {
        return Err(invalid(format!(
            "part format {} (this lumiere reads {PART_FORMAT})",
            meta.format
        )));
    }
    let bytes = read(&film_path)?;
    let mut h = Fnv64::default();
    h.write(&bytes);
    if h.hex() != meta.film_hash {
        return Err(invalid(format!(
            "{} does not belong to {} (hash {} vs {}): rewritten or corrupt",
            film_path.display(),
            json_path.display(),
            h.hex(),
            meta.film_hash
        )));
    }
    let film = decode_film(&bytes, &film_path)?;
    if (film.width, film.height, film.window) != (meta.width, meta.height, meta.window) {
        return Err(invalid(
            "the .film header and the .json disagree on size or window".into(),
        ));
    }
    let [a, b] = meta.samples;
    if a >= b || b > meta.spp {
        return Err(invalid(format!(
            "sample range {a}..{b} is not a non-empty part of 0..{}",
            meta.spp
        )));
    }
    Ok(Part {
        path: out.to_path_buf(),
        meta,
        film,
    })
}

fn window_text(w: [u32; 4]) -> String {
    format!("{},{},{},{}", w[0], w[1], w[2], w[3])
}

/// Checks that `parts` are compatible and together hold every sample `0..spp` of every pixel
/// exactly once, then adds them into one full-size film.
pub fn merge_parts(parts: &[Part]) -> Result<Film, PartError> {
    let merr = |m: String| PartError::Merge(m);
    let Some(first) = parts.first() else {
        return Err(merr("no parts to merge".into()));
    };
    let f = &first.meta;
    for p in parts {
        let m = &p.meta;
        let name = p.path.display();
        let fname = first.path.display();
        if (m.width, m.height) != (f.width, f.height) {
            return Err(merr(format!(
                "{name} is {}x{} but {fname} is {}x{}",
                m.width, m.height, f.width, f.height
            )));
        }
        if m.seed != f.seed {
            return Err(merr(format!(
                "{name} has seed {} but {fname} has seed {}",
                m.seed, f.seed
            )));
        }
        if m.spp != f.spp {
            return Err(merr(format!(
                "{name} is a part of a {} spp render but {fname} of a {} spp one",
                m.spp, f.spp
            )));
        }
        if m.scene_hash != f.scene_hash {
            return Err(merr(format!(
                "{name} and {fname} render different scenes or settings (scene hash {} vs {})",
                m.scene_hash, f.scene_hash
            )));
        }
        if p.film.model != first.film.model {
            return Err(merr(format!(
                "{name} keeps error statistics of model {:?} but {fname} of {:?}",
                p.film.model, first.film.model
            )));
        }
        if m.interrupted {
            return Err(merr(format!(
                "{name} was interrupted ({} of {} pixels done): render it again",
                m.pixels_done,
                window_pixels(m.window)
            )));
        }
        if m.adaptive != f.adaptive {
            return Err(merr(format!(
                "{name} and {fname}: only one of them was rendered with adaptive sampling"
            )));
        }
        let per_pixel = u64::from(m.samples[1] - m.samples[0]);
        let complete = |c: u64| {
            if m.adaptive {
                (1..=per_pixel).contains(&c)
            } else {
                c == per_pixel
            }
        };
        if let Some(i) = p.film.counts.iter().position(|&c| !complete(c)) {
            let w = m.window[2] - m.window[0];
            return Err(merr(format!(
                "{name}: pixel ({}, {}) holds {} samples, its range {}..{} has {per_pixel}",
                m.window[0] + i as u32 % w,
                m.window[1] + i as u32 / w,
                p.film.counts[i],
                m.samples[0],
                m.samples[1]
            )));
        }
    }
    check_coverage(parts)?;
    let (width, height) = (f.width, f.height);
    let model = first.film.model;
    let k = model.stride();
    let n = width as usize * height as usize;
    let mut sums = vec![DVec3::ZERO; n];
    let mut counts = vec![0u64; n];
    let mut moments = vec![0.0f64; n * k];
    for p in parts {
        let [x0, y0, x1, y1] = p.meta.window;
        let mut j = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                let i = y as usize * width as usize + x as usize;
                sums[i] += p.film.sums[j];
                counts[i] += p.film.counts[j];
                for c in 0..k {
                    moments[i * k + c] += p.film.moments[j * k + c];
                }
                j += 1;
            }
        }
    }
    Ok(Film::from_raw_with_moments(
        width, height, sums, counts, model, moments,
    )?)
}

fn window_pixels(w: [u32; 4]) -> u64 {
    u64::from(w[2] - w[0]) * u64::from(w[3] - w[1])
}

/// Every pixel must get every sample of `0..spp` exactly once. The image is cut into the
/// elementary cells between all window edges; in each cell the sample ranges of the parts that
/// cover it, sorted, must tile `0..spp` without gap or overlap.
fn check_coverage(parts: &[Part]) -> Result<(), PartError> {
    let m0 = &parts[0].meta;
    let (width, height, spp) = (m0.width, m0.height, m0.spp);
    let edges = |lo: usize, hi: usize, end: u32| {
        let mut v: Vec<u32> = vec![0, end];
        for p in parts {
            v.push(p.meta.window[lo]);
            v.push(p.meta.window[hi]);
        }
        v.sort_unstable();
        v.dedup();
        v
    };
    let xs = edges(0, 2, width);
    let ys = edges(1, 3, height);
    let (nx, ny) = (xs.len() - 1, ys.len() - 1);
    // For each cell, the (sample range, part index) of every part covering it.
    let mut cells: Vec<Vec<(u32, u32, usize)>> = vec![Vec::new(); nx * ny];
    for (k, p) in parts.iter().enumerate() {
        let [x0, y0, x1, y1] = p.meta.window;
        let cx0 = xs.binary_search(&x0).unwrap_or(0);
        let cx1 = xs.binary_search(&x1).unwrap_or(nx);
        let cy0 = ys.binary_search(&y0).unwrap_or(0);
        let cy1 = ys.binary_search(&y1).unwrap_or(ny);
        for cy in cy0..cy1 {
            for cx in cx0..cx1 {
                cells[cy * nx + cx].push((p.meta.samples[0], p.meta.samples[1], k));
            }
        }
    }
    for cy in 0..ny {
        for cx in 0..nx {
            let cell = &mut cells[cy * nx + cx];
            cell.sort_unstable();
            let window = window_text([xs[cx], ys[cy], xs[cx + 1], ys[cy + 1]]);
            let mut next = 0u32;
            let mut prev: Option<usize> = None;
            for &(a, b, k) in cell.iter() {
                if a > next {
                    return Err(PartError::Merge(format!(
                        "missing part: no part holds samples {next}..{a} of pixels {window} \
                         (render it with --crop {window} --sample-range {next}..{a})"
                    )));
                }
                if a < next {
                    let other = prev.map(|j| parts[j].path.display().to_string());
                    return Err(PartError::Merge(format!(
                        "overlapping parts: {} and {} both hold samples {a}..{} of pixels {window}",
                        other.unwrap_or_default(),
                        parts[k].path.display(),
                        next.min(b)
                    )));
                }
                next = b;
                prev = Some(k);
            }
            if next < spp {
                return Err(PartError::Merge(format!(
                    "missing part: no part holds samples {next}..{spp} of pixels {window} \
                     (render it with --crop {window} --sample-range {next}..{spp})"
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn part(name: &str, window: [u32; 4], samples: [u32; 2]) -> Part {
        let film = Film::new(4, 4);
        let mut f = film.clone();
        for y in window[1]..window[3] {
            for x in window[0]..window[2] {
                for _ in samples[0]..samples[1] {
                    f.add_sample(x, y, Vec3::ONE);
                }
            }
        }
        let bytes = encode_film(&f, window);
        Part {
            path: PathBuf::from(name),
            meta: PartMeta {
                format: PART_FORMAT,
                width: 4,
                height: 4,
                window,
                samples,
                spp: 2,
                seed: 0,
                scene_hash: "x".into(),
                interrupted: false,
                pixels_done: 0,
                film_hash: String::new(),
                adaptive: false,
            },
            film: decode_film(&bytes, Path::new(name)).unwrap(),
        }
    }

    #[test]
    fn film_bytes_round_trip_and_reject_truncation() {
        let p = part("a", [1, 1, 3, 4], [0, 2]);
        let mut film = Film::new(4, 4);
        film.add_sample(2, 3, Vec3::new(0.1, 0.2, 0.3));
        let bytes = encode_film(&film, [1, 1, 3, 4]);
        let back = decode_film(&bytes, Path::new("a.film")).unwrap();
        assert_eq!(back.sums[5], Vec3::new(0.1, 0.2, 0.3).as_dvec3());
        assert_eq!(back.counts[5], 1);
        assert_eq!(p.film.counts, vec![2; 6]);
        let e = decode_film(&bytes[..bytes.len() - 1], Path::new("a.film")).unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
    }

    #[test]
    fn coverage_gap_and_overlap_are_named() {
        let full = [
            part("l", [0, 0, 2, 4], [0, 2]),
            part("r0", [2, 0, 4, 4], [0, 1]),
            part("r1", [2, 0, 4, 4], [1, 2]),
        ];
        let film = merge_parts(&full).unwrap();
        assert!(film.counts().iter().all(|&c| c == 2));
        let e = merge_parts(&full[..2]).unwrap_err().to_string();
        assert!(
            e.contains("missing part") && e.contains("1..2") && e.contains("2,0,4,4"),
            "{e}"
        );
        let mut over = full.to_vec();
        over.push(part("dup", [3, 3, 4, 4], [0, 1]));
        let e = merge_parts(&over).unwrap_err().to_string();
        assert!(
            e.contains("overlapping") && e.contains("dup") && e.contains("r0"),
            "{e}"
        );
    }
}
