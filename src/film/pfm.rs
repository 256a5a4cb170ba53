//! The Portable Float Map format (PFM), as described by Paul Debevec's HDR Shop notes.
//!
//! A text header of three whitespace-separated fields: `PF` (RGB) or `Pf` (greyscale), then
//! `width height`, then a scale whose *sign* gives the byte order of the samples (negative:
//! little-endian, positive: big-endian) and whose magnitude is a scale factor applied to every
//! sample. A single whitespace character (we also accept `\r\n`) ends the header. Then come the
//! raw 32-bit floats, pixel-interleaved, rows from the *bottom* of the image to the top.
//!
//! We write `PF`, scale `-1.0` (little-endian, factor 1). We read both byte orders, both channel
//! counts (greyscale is copied to R, G and B) and any finite non-zero scale (samples are
//! multiplied by its magnitude when it is not 1). The format has no flag for a top-to-bottom row
//! order, so rows are always taken bottom-to-top, as the format says.

use glam::Vec3;

use super::Image;

/// PFM scale field we write: −1 means little-endian, factor 1.
const WRITE_SCALE: &str = "-1.0";

/// Encodes an image (whose data length the caller has checked) as little-endian RGB PFM.
pub(crate) fn encode(image: &Image) -> Vec<u8> {
    let header = format!("PF\n{} {}\n{}\n", image.width, image.height, WRITE_SCALE);
    let mut out = Vec::with_capacity(header.len() + image.data.len() * 12);
    out.extend_from_slice(header.as_bytes());
    let width = image.width as usize;
    if width > 0 {
        for row in image.data.chunks_exact(width).rev() {
            for p in row {
                for c in p.to_array() {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
    }
    out
}

/// Decodes a PFM file; the error is a reason to be wrapped with the file's path.
pub(crate) fn decode(bytes: &[u8]) -> Result<Image, String> {
    let mut pos = 0;
    let magic = token(bytes, &mut pos, "type")?;
    let channels = match magic {
        b"PF" => 3,
        b"Pf" => 1,
        other => {
            return Err(format!(
                "type is {:?}, expected \"PF\" or \"Pf\"",
                String::from_utf8_lossy(other)
            ))
        }
    };
    let width: u32 = parse(token(bytes, &mut pos, "width")?, "width")?;
    let height: u32 = parse(token(bytes, &mut pos, "height")?, "height")?;
    let scale: f32 = parse(token(bytes, &mut pos, "scale")?, "scale")?;
    if !scale.is_finite() || scale == 0.0 {
        return Err(format!("scale {scale} is not a finite non-zero number"));
    }
    // Exactly one whitespace character ends the header ("\r\n" tolerated).
    match bytes.get(pos..pos + 2) {
        Some(b"\r\n") => pos += 2,
        _ if bytes.get(pos).is_some_and(u8::is_ascii_whitespace) => pos += 1,
        _ => return Err("header does not end with a whitespace character".into()),
    }
    let little_endian = scale < 0.0;
    let factor = scale.abs();

    let pixels = u64::from(width) * u64::from(height);
    // (2³² − 1)² pixels × 12 bytes overflows u64: do the size arithmetic in u128.
    let needed = u128::from(pixels) * channels as u128 * 4;
    let available = (bytes.len() - pos) as u128;
    if available < needed {
        return Err(format!(
            "{width}x{height} with {channels} channel(s) needs {needed} bytes of samples, \
             the file has {available}"
        ));
    }
    let samples = &bytes[pos..pos + needed as usize];
    let read = |chunk: &[u8]| {
        let b = [chunk[0], chunk[1], chunk[2], chunk[3]];
        let v = if little_endian {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        };
        if factor == 1.0 {
            v
        } else {
            v * factor
        }
    };
    let mut data = vec![Vec3::ZERO; pixels as usize];
    let width = width as usize;
    if width > 0 {
        let row_bytes = width * channels * 4;
        // File row r is image row height − 1 − r.
        for (file_row, image_row) in samples
            .chunks_exact(row_bytes)
            .zip(data.chunks_exact_mut(width).rev())
        {
            for (px, out) in file_row.chunks_exact(channels * 4).zip(image_row) {
                *out = if channels == 3 {
                    Vec3::new(read(&px[0..4]), read(&px[4..8]), read(&px[8..12]))
                } else {
                    Vec3::splat(read(&px[0..4]))
                };
            }
        }
    }
    Ok(Image {
        width: width as u32,
        height,
        data,
    })
}

/// Skips whitespace and returns the next run of non-whitespace bytes.
fn token<'a>(bytes: &'a [u8], pos: &mut usize, what: &str) -> Result<&'a [u8], String> {
    while bytes.get(*pos).is_some_and(u8::is_ascii_whitespace) {
        *pos += 1;
    }
    let start = *pos;
    while bytes.get(*pos).is_some_and(|b| !b.is_ascii_whitespace()) {
        *pos += 1;
    }
    if start == *pos {
        Err(format!("header ends before the {what} field"))
    } else {
        Ok(&bytes[start..*pos])
    }
}

fn parse<T: std::str::FromStr>(field: &[u8], what: &str) -> Result<T, String> {
    std::str::from_utf8(field)
        .ok()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| {
            format!(
                "{what} field {:?} is not a valid number",
                String::from_utf8_lossy(field)
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2×2 image: top row (1,2,3) (4,5,6), bottom row (7,8,9) (10,11,12).
    fn sample() -> Image {
        Image {
            width: 2,
            height: 2,
            data: (0..4)
                .map(|i| Vec3::new(1.0, 2.0, 3.0) + Vec3::splat(3.0 * i as f32))
                .collect(),
        }
    }

    fn file(magic: &str, scale: &str, values: &[f32], little: bool) -> Vec<u8> {
        let mut out = format!("{magic}\n2 2\n{scale}\n").into_bytes();
        for v in values {
            out.extend_from_slice(&if little {
                v.to_le_bytes()
            } else {
                v.to_be_bytes()
            });
        }
        out
    }

    #[test]
    fn writes_little_endian_bottom_row_first() {
        let bytes = encode(&sample());
        let header = b"PF\n2 2\n-1.0\n";
        assert_eq!(&bytes[..header.len()], header);
        let first = f32::from_le_bytes(bytes[header.len()..header.len() + 4].try_into().unwrap());
        assert_eq!(first, 7.0, "first stored pixel is the bottom-left one");
        assert_eq!(bytes.len(), header.len() + 4 * 12);
    }

    #[test]
    fn reads_both_byte_orders_bottom_row_first() {
        let values: Vec<f32> = [7., 8., 9., 10., 11., 12., 1., 2., 3., 4., 5., 6.].to_vec();
        for (scale, little) in [("-1.0", true), ("1.0", false)] {
            let image = decode(&file("PF", scale, &values, little)).unwrap();
            assert_eq!(image, sample(), "scale {scale}");
        }
    }

    #[test]
    fn reads_greyscale_and_applies_scale_magnitude() {
        let image = decode(&file("Pf", "2.0", &[1.0, 2.0, 3.0, 4.0], false)).unwrap();
        assert_eq!(image.get(0, 0), Vec3::splat(6.0));
        assert_eq!(image.get(1, 1), Vec3::splat(4.0));
    }

    #[test]
    fn rejects_bad_files() {
        let ok = file("PF", "-1", &[0.0; 12], true);
        assert!(decode(&ok).is_ok());
        let cases: Vec<(Vec<u8>, &str)> = vec![
            (b"".to_vec(), "before the type"),
            (file("P6", "-1", &[0.0; 12], true), "expected"),
            (b"PF\n2 x\n-1\n".to_vec(), "height field"),
            (b"PF\n2 2\n0\n".to_vec(), "non-zero"),
            (b"PF\n2 2\nnan\n".to_vec(), "non-zero"),
            (b"PF\n2 2\n-1".to_vec(), "whitespace"),
            (ok[..ok.len() - 1].to_vec(), "needs 48 bytes"),
            (b"PF\n4294967295 4294967295\n-1\n".to_vec(), "needs"),
        ];
        for (bytes, expect) in cases {
            let err = decode(&bytes).unwrap_err();
            assert!(err.contains(expect), "{err:?} should mention {expect:?}");
        }
    }

    #[test]
    fn crlf_header_is_accepted() {
        let mut bytes = b"PF\r\n1 1\r\n-1.0\r\n".to_vec();
        for v in [1.0f32, 2.0, 3.0] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(decode(&bytes).unwrap().get(0, 0), Vec3::new(1.0, 2.0, 3.0));
    }
}
