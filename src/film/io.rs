//! Reading and writing image files; the format follows the extension (case-insensitive).
//!
//! | extension | written as | read as |
//! |---|---|---|
//! | `.png` | tone-mapped 8-bit sRGB RGB ([`super::tonemap`]) | any PNG, decoded from sRGB to linear |
//! | `.exr` | linear f32 RGB, uncompressed (the `image` crate's OpenEXR support) | RGB(A), alpha dropped |
//! | `.pfm` | linear f32 RGB, little-endian, bottom row first | see [`super::pfm`] |
//!
//! Writes are atomic: the file is encoded in memory, written to a temporary file
//! `.NAME.tmp-PID-N` in the target's directory, synced, and renamed over the target. On any
//! error the temporary file is removed and the target is left as it was.

use std::fs;
use std::io::Cursor;
use std::path::Path;

use glam::Vec3;

use super::{pfm, tonemap, FilmError, Image};

/// The extensions [`write_image`] and [`read_image`] understand.
pub const SUPPORTED_EXTENSIONS: &[&str] = &["png", "exr", "pfm"];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Png,
    Exr,
    Pfm,
}

fn format_of(path: &Path) -> Result<Format, FilmError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "png" => Ok(Format::Png),
        "exr" => Ok(Format::Exr),
        "pfm" => Ok(Format::Pfm),
        _ => Err(FilmError::UnsupportedExtension {
            path: path.to_path_buf(),
            ext,
            supported: SUPPORTED_EXTENSIONS
                .iter()
                .map(|e| format!(".{e}"))
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

/// Writes `image` to `path`, in the format its extension names, atomically.
///
/// `exposure` (in stops) applies to `.png` only; `.exr` and `.pfm` hold the linear values as
/// they are, NaN and infinities included.
pub fn write_image(path: &Path, image: &Image, exposure: f32) -> Result<(), FilmError> {
    let format = format_of(path)?;
    image.check()?;
    let bytes = encode(path, format, image, exposure)?;
    write_atomically(path, &bytes)
}

/// Reads a `.png`, `.exr` or `.pfm` file as a linear image (row 0 at the top).
pub fn read_image(path: &Path) -> Result<Image, FilmError> {
    let format = format_of(path)?;
    let bytes = fs::read(path).map_err(|source| FilmError::Io {
        path: path.to_path_buf(),
        action: "reading",
        source,
    })?;
    match format {
        Format::Pfm => pfm::decode(&bytes).map_err(|reason| FilmError::Pfm {
            path: path.to_path_buf(),
            reason,
        }),
        Format::Png => {
            let rgb = decode_with(path, &bytes, ::image::ImageFormat::Png, "decoding PNG")?;
            let data = rgb
                .pixels()
                .map(|p| Vec3::from_array(p.0.map(tonemap::srgb_eotf)))
                .collect();
            Image::from_data(rgb.width(), rgb.height(), data)
        }
        Format::Exr => {
            let rgb = decode_with(path, &bytes, ::image::ImageFormat::OpenExr, "decoding EXR")?;
            let data = rgb.pixels().map(|p| Vec3::from_array(p.0)).collect();
            Image::from_data(rgb.width(), rgb.height(), data)
        }
    }
}

/// Decodes PNG or EXR bytes to f32 RGB (PNG levels scaled to [0, 1], still sRGB-encoded).
fn decode_with(
    path: &Path,
    bytes: &[u8],
    format: ::image::ImageFormat,
    action: &'static str,
) -> Result<::image::Rgb32FImage, FilmError> {
    ::image::load_from_memory_with_format(bytes, format)
        .map(|d| d.into_rgb32f())
        .map_err(|source| FilmError::Codec {
            path: path.to_path_buf(),
            action,
            source,
        })
}

fn encode(path: &Path, format: Format, image: &Image, exposure: f32) -> Result<Vec<u8>, FilmError> {
    let codec_error = |action| {
        move |source| FilmError::Codec {
            path: path.to_path_buf(),
            action,
            source,
        }
    };
    let mut out = Cursor::new(Vec::new());
    match format {
        Format::Pfm => return Ok(pfm::encode(image)),
        Format::Png => {
            let rgb = tonemap::tonemap(image, exposure);
            ::image::RgbImage::from_raw(image.width, image.height, rgb)
                .ok_or_else(|| length_error(image))?
                .write_to(&mut out, ::image::ImageFormat::Png)
                .map_err(codec_error("encoding PNG"))?;
        }
        Format::Exr => {
            let flat: Vec<f32> = image.data.iter().flat_map(|v| v.to_array()).collect();
            ::image::Rgb32FImage::from_raw(image.width, image.height, flat)
                .ok_or_else(|| length_error(image))?
                .write_to(&mut out, ::image::ImageFormat::OpenExr)
                .map_err(codec_error("encoding EXR"))?;
        }
    }
    Ok(out.into_inner())
}

fn length_error(image: &Image) -> FilmError {
    FilmError::DataLength {
        width: image.width,
        height: image.height,
        expected: u64::from(image.width) * u64::from(image.height),
        len: image.data.len(),
    }
}

/// Writes `bytes` to a temporary file beside `path` and renames it over `path`.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), FilmError> {
    crate::fsutil::write_atomic(path, bytes).map_err(|e| FilmError::Io {
        path: path.to_path_buf(),
        action: e.step.action(),
        source: e.source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicU64, Ordering};

    /// Distinguishes the scratch directories of these tests.
    static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);
    use crate::film::tonemap::srgb_oetf;

    /// A fresh empty directory under the system temp dir, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(tag: &str) -> TempDir {
            let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
            let dir =
                std::env::temp_dir().join(format!("lumiere-film-{tag}-{}-{n}", std::process::id()));
            let _ = fs::remove_dir_all(&dir);
            fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }

        fn entries(&self) -> Vec<String> {
            let mut names: Vec<String> = fs::read_dir(&self.0)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            names
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    /// Splitmix64, so the "random" data is the same on every run.
    fn next(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Random finite f32s of every magnitude and sign: random bit patterns, non-finite skipped.
    fn random_finite(state: &mut u64) -> f32 {
        loop {
            let v = f32::from_bits(next(state) as u32);
            if v.is_finite() {
                return v;
            }
        }
    }

    fn random_image(width: u32, height: u32, seed: u64) -> Image {
        let mut state = seed;
        let data = (0..width * height)
            .map(|_| {
                Vec3::new(
                    random_finite(&mut state),
                    random_finite(&mut state),
                    random_finite(&mut state),
                )
            })
            .collect();
        Image::from_data(width, height, data).unwrap()
    }

    fn bits(image: &Image) -> Vec<u32> {
        image
            .data
            .iter()
            .flat_map(|v| v.to_array().map(f32::to_bits))
            .collect()
    }

    #[test]
    fn exr_and_pfm_round_trip_bit_exact() {
        let dir = TempDir::new("exact");
        // Non-square, so a swapped width and height or a flipped row order would show.
        let image = random_image(7, 5, 42);
        for name in ["a.exr", "a.pfm", "B.PFM", "b.EXR"] {
            let path = dir.0.join(name);
            write_image(&path, &image, 3.0).unwrap();
            let back = read_image(&path).unwrap();
            assert_eq!((back.width, back.height), (7, 5), "{name}");
            assert_eq!(bits(&back), bits(&image), "{name}");
        }
        assert_eq!(dir.entries(), ["B.PFM", "a.exr", "a.pfm", "b.EXR"]);
    }

    #[test]
    fn png_round_trip_within_half_a_step() {
        let dir = TempDir::new("png");
        let mut state = 7;
        let (w, h) = (9, 4);
        let data = (0..w * h)
            .map(|_| Vec3::from_array([0; 3].map(|_| (next(&mut state) >> 40) as f32 / 2e7)))
            .collect();
        let image = Image::from_data(w, h, data).unwrap();
        let path = dir.0.join("a.png");
        write_image(&path, &image, 0.0).unwrap();
        let back = read_image(&path).unwrap();
        assert_eq!((back.width, back.height), (w, h));
        for (a, b) in image.data.iter().zip(&back.data) {
            for c in 0..3 {
                let step = (srgb_oetf(a[c]) - srgb_oetf(b[c])).abs() * 255.0;
                assert!(step <= 0.5 + 1e-4, "{a} read back as {b}");
            }
        }
        // The PNG really is 8-bit sRGB: 18% grey is level 118, not 46 (linear) or 117 (γ 2.2).
        let grey = Image::from_data(1, 1, vec![Vec3::splat(0.18)]).unwrap();
        write_image(&path, &grey, 0.0).unwrap();
        let decoded = ::image::open(&path).unwrap().into_rgb8();
        assert_eq!(decoded.get_pixel(0, 0).0, [118, 118, 118]);
    }

    #[test]
    fn png_rows_are_top_first() {
        let dir = TempDir::new("rows");
        let mut image = Image::new(1, 2);
        image.set(0, 0, Vec3::ONE);
        let path = dir.0.join("r.png");
        write_image(&path, &image, 0.0).unwrap();
        let decoded = ::image::open(&path).unwrap().into_rgb8();
        assert_eq!(decoded.get_pixel(0, 0).0, [255; 3]);
        assert_eq!(decoded.get_pixel(0, 1).0, [0; 3]);
    }

    #[test]
    fn unknown_extension_lists_supported_ones() {
        let dir = TempDir::new("ext");
        for name in ["a.jpg", "noext"] {
            let err = write_image(&dir.0.join(name), &Image::new(1, 1), 0.0).unwrap_err();
            let msg = err.to_string();
            assert!(
                msg.contains(".png, .exr, .pfm") && msg.contains(name),
                "{msg}"
            );
            assert!(read_image(&dir.0.join(name)).is_err());
        }
        assert!(dir.entries().is_empty());
    }

    #[test]
    fn missing_directory_gives_error_and_no_file() {
        let dir = TempDir::new("missing");
        let path = dir.0.join("no-such-dir").join("a.pfm");
        let err = write_image(&path, &Image::new(2, 2), 0.0).unwrap_err();
        assert!(matches!(err, FilmError::Io { .. }), "{err}");
        assert!(err.to_string().contains("a.pfm"), "{err}");
        assert!(!path.exists());
        assert!(dir.entries().is_empty());
    }

    #[test]
    fn existing_file_is_replaced_only_on_success() {
        let dir = TempDir::new("replace");
        let path = dir.0.join("out.exr");
        fs::write(&path, b"old").unwrap();
        // A failing write (data length does not match the size) leaves the old file alone.
        let bad = Image {
            width: 3,
            height: 3,
            data: vec![Vec3::ZERO; 2],
        };
        assert!(matches!(
            write_image(&path, &bad, 0.0),
            Err(FilmError::DataLength { .. })
        ));
        assert_eq!(fs::read(&path).unwrap(), b"old");
        // An encoder failure too: the EXR encoder refuses a 0×0 image.
        if write_image(&path, &Image::new(0, 0), 0.0).is_err() {
            assert_eq!(fs::read(&path).unwrap(), b"old");
        }
        assert_eq!(dir.entries(), ["out.exr"], "no temporary file left behind");
        // A successful write replaces it.
        let image = random_image(2, 3, 1);
        write_image(&path, &image, 0.0).unwrap();
        assert_eq!(bits(&read_image(&path).unwrap()), bits(&image));
        assert_eq!(dir.entries(), ["out.exr"]);
    }

    #[test]
    fn failed_rename_removes_the_temporary_file() {
        let dir = TempDir::new("rename");
        // The target is a non-empty directory: rename over it fails after the temp is written.
        let target = dir.0.join("busy.pfm");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("keep"), b"x").unwrap();
        let err = write_image(&target, &Image::new(1, 1), 0.0).unwrap_err();
        assert!(err.to_string().contains("renaming"), "{err}");
        assert_eq!(dir.entries(), ["busy.pfm"]);
        assert!(target.join("keep").exists());
    }

    #[test]
    fn read_errors_name_the_file() {
        let dir = TempDir::new("read");
        let missing = dir.0.join("missing.exr");
        let err = read_image(&missing).unwrap_err();
        assert!(err.to_string().contains("missing.exr"), "{err}");
        for name in ["junk.png", "junk.exr", "junk.pfm"] {
            let path = dir.0.join(name);
            fs::write(&path, b"not an image").unwrap();
            let err = read_image(&path).unwrap_err();
            assert!(err.to_string().contains(name), "{err}");
        }
    }
}
