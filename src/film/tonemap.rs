//! Tone mapping: linear radiance to 8-bit sRGB, and back.
//!
//! Forward, per channel: scale by the exposure, `v × 2^exposure` (exposure in stops); clamp to
//! [0, 1] (NaN becomes 0); apply the sRGB OETF of IEC 61966-2-1 (the exact piecewise curve, not a
//! 2.2 gamma); round to the nearest of 256 levels. The inverse decodes 8-bit (or any [0, 1])
//! sRGB values with the EOTF and divides the exposure back out; it is exact up to the 8-bit
//! quantization, which is lost for good, as are values the clamp cut off.

use glam::Vec3;

use super::{FilmError, Image};

/// Linear values at or below this are encoded by the straight segment (IEC 61966-2-1).
const OETF_LINEAR_LIMIT: f64 = 0.003_130_8;
/// Encoded values at or below this decode by the straight segment: 12.92 × 0.0031308.
const EOTF_ENCODED_LIMIT: f64 = 0.040_45;
/// Slope of the straight segment near black.
const LINEAR_SLOPE: f64 = 12.92;
/// Exponent of the curved segment.
const GAMMA: f64 = 2.4;
/// Offset of the curved segment: encoded = (1 + a) v^(1/2.4) − a.
const OFFSET: f64 = 0.055;

/// The sRGB OETF: linear [0, 1] → encoded [0, 1]. Inputs outside [0, 1] are clamped first.
pub fn srgb_oetf(linear: f32) -> f32 {
    let v = f64::from(clamp01(linear));
    let e = if v <= OETF_LINEAR_LIMIT {
        LINEAR_SLOPE * v
    } else {
        (1.0 + OFFSET) * v.powf(1.0 / GAMMA) - OFFSET
    };
    e as f32
}

/// The sRGB EOTF (inverse of [`srgb_oetf`]): encoded [0, 1] → linear [0, 1]; clamps its input.
pub fn srgb_eotf(encoded: f32) -> f32 {
    let e = f64::from(clamp01(encoded));
    let v = if e <= EOTF_ENCODED_LIMIT {
        e / LINEAR_SLOPE
    } else {
        ((e + OFFSET) / (1.0 + OFFSET)).powf(GAMMA)
    };
    v as f32
}

/// One channel of linear radiance to an 8-bit sRGB level at `exposure` stops.
pub fn tonemap_channel(value: f32, exposure: f32) -> u8 {
    let scaled = value * exposure.exp2();
    (srgb_oetf(scaled) * 255.0).round() as u8
}

/// An 8-bit sRGB level back to linear radiance at `exposure` stops (the inverse of
/// [`tonemap_channel`] up to quantization and clamping).
pub fn untonemap_channel(level: u8, exposure: f32) -> f32 {
    srgb_eotf(f32::from(level) / 255.0) * (-exposure).exp2()
}

/// The whole image as tightly packed 8-bit sRGB RGB triples, row 0 first.
pub fn tonemap(image: &Image, exposure: f32) -> Vec<u8> {
    image
        .data
        .iter()
        .flat_map(|v| v.to_array().map(|c| tonemap_channel(c, exposure)))
        .collect()
}

/// 8-bit sRGB RGB triples (row 0 first) back to a linear image; fails unless `rgb` holds exactly
/// `3 × width × height` bytes.
pub fn untonemap(rgb: &[u8], width: u32, height: u32, exposure: f32) -> Result<Image, FilmError> {
    let expected = u64::from(width) * u64::from(height);
    if rgb.len() as u64 != 3 * expected {
        return Err(FilmError::DataLength {
            width,
            height,
            expected,
            len: rgb.len() / 3,
        });
    }
    let data = rgb
        .chunks_exact(3)
        .map(|p| {
            Vec3::new(
                untonemap_channel(p[0], exposure),
                untonemap_channel(p[1], exposure),
                untonemap_channel(p[2], exposure),
            )
        })
        .collect();
    Image::from_data(width, height, data)
}

/// Clamps to [0, 1], sending NaN to 0.
fn clamp01(v: f32) -> f32 {
    if v > 0.0 {
        v.min(1.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oetf_known_values() {
        assert_eq!(srgb_oetf(0.0), 0.0);
        assert!((srgb_oetf(1.0) - 1.0).abs() < 1e-6);
        // Straight segment: 12.92 v.
        assert!((srgb_oetf(0.001) - 0.01292).abs() < 1e-7);
        // 18% grey encodes to about 0.4613 (1.055 · 0.18^(1/2.4) − 0.055).
        let grey = 1.055 * 0.18f64.powf(1.0 / 2.4) - 0.055;
        assert!((f64::from(srgb_oetf(0.18)) - grey).abs() < 1e-6);
        assert!((grey - 0.4613).abs() < 1e-4);
        // Not a 2.2 gamma.
        assert!((srgb_oetf(0.18) - 0.18f32.powf(1.0 / 2.2)).abs() > 1e-3);
    }

    #[test]
    fn curve_is_continuous_at_the_knee() {
        let below = srgb_oetf(0.003_130_8);
        let above = srgb_oetf(0.003_130_81);
        assert!((below - above).abs() < 1e-6, "{below} {above}");
    }

    #[test]
    fn eotf_inverts_oetf() {
        for i in 0..=1000 {
            let v = i as f32 / 1000.0;
            let back = srgb_eotf(srgb_oetf(v));
            assert!((back - v).abs() < 1e-6, "{v} -> {back}");
        }
    }

    #[test]
    fn clamping_and_nan() {
        assert_eq!(tonemap_channel(f32::NAN, 0.0), 0);
        assert_eq!(tonemap_channel(-3.0, 0.0), 0);
        assert_eq!(tonemap_channel(7.0, 0.0), 255);
        assert_eq!(tonemap_channel(f32::INFINITY, 0.0), 255);
    }

    #[test]
    fn exposure_is_in_stops() {
        // 0.25 at +1 stop is 0.5 at 0 stops; 1.0 at −1 stop too.
        assert_eq!(tonemap_channel(0.25, 1.0), tonemap_channel(0.5, 0.0));
        assert_eq!(tonemap_channel(1.0, -1.0), tonemap_channel(0.5, 0.0));
        assert_ne!(tonemap_channel(0.5, 0.0), tonemap_channel(0.5, 1.0));
    }

    #[test]
    fn every_level_round_trips() {
        for level in 0..=255u8 {
            for exposure in [-2.0, 0.0, 1.5] {
                let linear = untonemap_channel(level, exposure);
                assert_eq!(tonemap_channel(linear, exposure), level);
            }
        }
    }

    #[test]
    fn image_round_trip_within_half_a_step() {
        let mut im = Image::new(16, 4);
        for (i, p) in im.data.iter_mut().enumerate() {
            let t = i as f32 / 63.0;
            *p = Vec3::new(t, t * t, 1.0 - t);
        }
        let rgb = tonemap(&im, 0.0);
        assert_eq!(rgb.len(), 16 * 4 * 3);
        let back = untonemap(&rgb, 16, 4, 0.0).unwrap();
        for (a, b) in im.data.iter().zip(&back.data) {
            for c in 0..3 {
                let d = (srgb_oetf(a[c]) - srgb_oetf(b[c])).abs();
                assert!(d <= 0.5 / 255.0 + 1e-6, "{a} {b}");
            }
        }
        assert!(untonemap(&rgb[1..], 16, 4, 0.0).is_err());
    }
}
