//! Image comparison: error statistics of a test image against a reference, and a false-colour
//! map of where they differ.
//!
//! [`compare`] computes, over every pixel and every channel (N = 3 × width × height values,
//! nothing discarded, no outlier trimming), in f64:
//!
//! - RMSE `sqrt(1/N Σ (v − ref)²)`, MAE `1/N Σ |v − ref|`, max abs `max |v − ref|`;
//! - relMSE `1/N Σ (v − ref)² / (|ref| + ε)²` with ε = [`REL_MSE_EPSILON`] = 0.01. This is the
//!   *squared* denominator `(ref + ε)²`, not pbrt's `ref² + ε`; the absolute value only matters
//!   for negative reference values (e.g. from a negative-lobed reconstruction filter) and keeps
//!   the denominator away from zero there;
//! - mean FLIP (NVIDIA's LDR ꟻLIP, through the `nv-flip` crate) of the two images tone-mapped to
//!   8-bit sRGB by [`crate::film::tonemap`].
//!
//! Inputs containing NaN or infinities are refused with an error that counts the pixels, rather
//! than silently producing a NaN statistic.

mod diff;
mod flip;

use std::fmt;

use serde::Serialize;

use crate::film::{FilmError, Image};

pub use self::diff::{diff_image, diff_ramp, DIFF_LOG10_MAX, DIFF_LOG10_MIN, NON_FINITE_COLOUR};

/// ε of relMSE's denominator `(|ref| + ε)²`: keeps black reference pixels from dividing by zero.
pub const REL_MSE_EPSILON: f64 = 0.01;

/// The relMSE definition, as stated in [`Metrics`]' Display and JSON.
pub const REL_MSE_DEFINITION: &str =
    "mean over all pixels and channels of (v - ref)^2 / (|ref| + eps)^2, no outliers discarded";

/// Why a comparison could not be made.
#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    /// The two images have different sizes.
    #[error(
        "image sizes differ: A is {a_width}x{a_height}, reference is {ref_width}x{ref_height}"
    )]
    SizeMismatch {
        /// Width of image A.
        a_width: u32,
        /// Height of image A.
        a_height: u32,
        /// Width of the reference.
        ref_width: u32,
        /// Height of the reference.
        ref_height: u32,
    },
    /// An image holds NaN or infinite values.
    #[error("image {which} has {count} non-finite pixels")]
    NonFinite {
        /// "A" or "reference".
        which: &'static str,
        /// How many pixels have at least one non-finite channel.
        count: usize,
    },
    /// The images have no pixels, so no mean exists.
    #[error("images are empty ({width}x{height}): nothing to compare")]
    Empty {
        /// Width of both images.
        width: u32,
        /// Height of both images.
        height: u32,
    },
    /// An image's pixel buffer does not match its declared size.
    #[error("image {which}: {source}")]
    Invalid {
        /// "A" or "reference".
        which: &'static str,
        /// What is wrong with it.
        #[source]
        source: FilmError,
    },
}

/// Error statistics of an image against a reference (see the module doc for the definitions).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Width of both images.
    pub width: u32,
    /// Height of both images.
    pub height: u32,
    /// Root mean squared error.
    pub rmse: f64,
    /// Relative mean squared error, `mean((v − ref)² / (|ref| + ε)²)`.
    pub rel_mse: f64,
    /// Mean absolute error.
    pub mae: f64,
    /// Largest absolute error of any channel of any pixel.
    pub max_abs: f64,
    /// Mean LDR FLIP of the tone-mapped images, when computed.
    pub flip: Option<f64>,
    /// Why `flip` is `None`, when it is.
    pub flip_skipped: Option<String>,
    /// ε in relMSE's denominator ([`REL_MSE_EPSILON`]).
    pub rel_mse_epsilon: f64,
    /// The relMSE formula in words ([`REL_MSE_DEFINITION`]).
    pub rel_mse_definition: &'static str,
}

/// Settings of [`compare_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompareOptions {
    /// Compute FLIP (it costs a few convolutions per pixel).
    pub flip: bool,
    /// Exposure in stops used to tone-map both images before FLIP.
    pub flip_exposure: f32,
    /// FLIP's observer setting: pixels per degree of visual angle.
    pub pixels_per_degree: f32,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            flip: true,
            flip_exposure: 0.0,
            pixels_per_degree: flip::DEFAULT_PIXELS_PER_DEGREE,
        }
    }
}

/// Compares image `a` against `b_reference` with the default options (FLIP at exposure 0).
pub fn compare(a: &Image, b_reference: &Image) -> Result<Metrics, MetricsError> {
    compare_with(a, b_reference, &CompareOptions::default())
}

/// Compares image `a` against `reference`.
pub fn compare_with(
    a: &Image,
    reference: &Image,
    options: &CompareOptions,
) -> Result<Metrics, MetricsError> {
    check_pair(a, reference)?;
    for (which, image) in [("A", a), ("reference", reference)] {
        let count = image.non_finite_count();
        if count > 0 {
            return Err(MetricsError::NonFinite { which, count });
        }
    }
    if a.data.is_empty() {
        return Err(MetricsError::Empty {
            width: a.width,
            height: a.height,
        });
    }

    let (mut sum_sq, mut sum_abs, mut sum_rel, mut max_abs) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (p, q) in a.data.iter().zip(&reference.data) {
        for c in 0..3 {
            let v = f64::from(p[c]);
            let r = f64::from(q[c]);
            let d = v - r;
            sum_sq += d * d;
            sum_abs += d.abs();
            max_abs = max_abs.max(d.abs());
            let denom = r.abs() + REL_MSE_EPSILON;
            sum_rel += d * d / (denom * denom);
        }
    }
    let n = 3.0 * a.data.len() as f64;
    let (flip, flip_skipped) = if options.flip {
        (Some(flip::mean_flip(a, reference, options)), None)
    } else {
        (None, Some("disabled".to_string()))
    };
    Ok(Metrics {
        width: a.width,
        height: a.height,
        rmse: (sum_sq / n).sqrt(),
        rel_mse: sum_rel / n,
        mae: sum_abs / n,
        max_abs,
        flip,
        flip_skipped,
        rel_mse_epsilon: REL_MSE_EPSILON,
        rel_mse_definition: REL_MSE_DEFINITION,
    })
}

/// Both images well-formed and of one size.
fn check_pair(a: &Image, reference: &Image) -> Result<(), MetricsError> {
    for (which, image) in [("A", a), ("reference", reference)] {
        image
            .check()
            .map_err(|source| MetricsError::Invalid { which, source })?;
    }
    if (a.width, a.height) != (reference.width, reference.height) {
        return Err(MetricsError::SizeMismatch {
            a_width: a.width,
            a_height: a.height,
            ref_width: reference.width,
            ref_height: reference.height,
        });
    }
    Ok(())
}

impl fmt::Display for Metrics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}x{} pixels, all channels", self.width, self.height)?;
        writeln!(f, "  {:<8} {:.6e}", "RMSE", self.rmse)?;
        writeln!(
            f,
            "  {:<8} {:.6e}   (mean (v-ref)^2/(|ref|+eps)^2, eps = {}, no outliers discarded)",
            "relMSE", self.rel_mse, self.rel_mse_epsilon
        )?;
        writeln!(f, "  {:<8} {:.6e}", "MAE", self.mae)?;
        writeln!(f, "  {:<8} {:.6e}", "max abs", self.max_abs)?;
        match (self.flip, &self.flip_skipped) {
            (Some(v), _) => write!(
                f,
                "  {:<8} {:.6}   (mean LDR FLIP, tone-mapped sRGB)",
                "FLIP", v
            ),
            (None, Some(reason)) => write!(f, "  FLIP: unavailable ({reason})"),
            (None, None) => write!(f, "  FLIP: unavailable"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn gradient(width: u32, height: u32) -> Image {
        let data = (0..width * height)
            .map(|i| {
                let t = i as f32 / (width * height) as f32;
                Vec3::new(t, 0.5 * t + 0.02, 3.0 * t * t)
            })
            .collect();
        Image::from_data(width, height, data).unwrap()
    }

    #[test]
    fn identical_images_give_zeros() {
        let im = gradient(16, 12);
        let m = compare(&im, &im).unwrap();
        assert_eq!((m.rmse, m.rel_mse, m.mae, m.max_abs), (0.0, 0.0, 0.0, 0.0));
        assert_eq!(m.flip, Some(0.0));
        assert_eq!(m.rel_mse_epsilon, 0.01);
    }

    #[test]
    fn one_percent_everywhere_matches_closed_form() {
        let reference = gradient(16, 12);
        let mut a = reference.clone();
        for p in &mut a.data {
            *p *= 1.01;
        }
        let m = compare_with(
            &a,
            &reference,
            &CompareOptions {
                flip: false,
                ..Default::default()
            },
        )
        .unwrap();
        // Independently: relMSE = mean over channels of (0.01 v)² / (v + 0.01)², using the f32
        // values actually stored (1.01 v rounds in f32).
        let mut expected = 0.0;
        let mut expected_closed = 0.0;
        let mut mae = 0.0;
        for (p, q) in a.data.iter().zip(&reference.data) {
            for c in 0..3 {
                let (v, r) = (p[c] as f64, q[c] as f64);
                expected += (v - r).powi(2) / (r + 0.01).powi(2);
                expected_closed += (0.01 * r).powi(2) / (r + 0.01).powi(2);
                mae += (v - r).abs();
            }
        }
        let n = (3 * 16 * 12) as f64;
        expected /= n;
        expected_closed /= n;
        mae /= n;
        assert!(
            (m.rel_mse - expected).abs() <= 1e-12 * expected,
            "{m:?} {expected}"
        );
        // And the textbook closed form agrees up to f32 rounding of 1.01 v.
        assert!((m.rel_mse - expected_closed).abs() <= 1e-5 * expected_closed);
        assert!((m.mae - mae).abs() <= 1e-12);
        // Largest value is 3 t² with t = 191/192: its 1%.
        let top = 3.0 * (191.0f64 / 192.0).powi(2) * 0.01;
        assert!((m.max_abs - top).abs() < 1e-6, "{} {top}", m.max_abs);
        assert!(m.rmse > 0.0 && m.flip.is_none());
    }

    #[test]
    fn different_sizes_are_refused_naming_both() {
        let err = compare(&gradient(4, 3), &gradient(3, 4)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "image sizes differ: A is 4x3, reference is 3x4"
        );
    }

    #[test]
    fn non_finite_inputs_are_refused_with_a_count() {
        let good = gradient(4, 4);
        let mut bad = good.clone();
        bad.data[3] = Vec3::new(0.0, f32::NAN, 0.0);
        bad.data[7] = Vec3::splat(f32::INFINITY);
        let err = compare(&bad, &good).unwrap_err();
        assert_eq!(err.to_string(), "image A has 2 non-finite pixels");
        let err = compare(&good, &bad).unwrap_err();
        assert_eq!(err.to_string(), "image reference has 2 non-finite pixels");
    }

    #[test]
    fn empty_and_malformed_images_are_refused() {
        let empty = Image::new(0, 5);
        assert!(matches!(
            compare(&empty, &empty),
            Err(MetricsError::Empty { .. })
        ));
        let broken = Image {
            width: 2,
            height: 2,
            data: vec![Vec3::ZERO; 3],
        };
        let err = compare(&broken, &gradient(2, 2)).unwrap_err();
        assert!(err.to_string().starts_with("image A:"), "{err}");
    }

    #[test]
    fn known_errors_by_hand() {
        // One pixel: reference (0, 1, 2), A (1, 1, 0): differences 1, 0, −2.
        let r = Image::from_data(1, 1, vec![Vec3::new(0.0, 1.0, 2.0)]).unwrap();
        let a = Image::from_data(1, 1, vec![Vec3::new(1.0, 1.0, 0.0)]).unwrap();
        let m = compare(&a, &r).unwrap();
        assert!((m.rmse - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!((m.mae - 1.0).abs() < 1e-12);
        assert_eq!(m.max_abs, 2.0);
        let rel = (1.0 / 0.01f64.powi(2) + 4.0 / 2.01f64.powi(2)) / 3.0;
        assert!((m.rel_mse - rel).abs() < 1e-9 * rel);
    }

    #[test]
    fn negative_reference_uses_its_magnitude() {
        let r = Image::from_data(1, 1, vec![Vec3::splat(-0.01)]).unwrap();
        let a = Image::from_data(1, 1, vec![Vec3::ZERO]).unwrap();
        let m = compare(&a, &r).unwrap();
        assert!((m.rel_mse - 0.25).abs() < 1e-6, "{}", m.rel_mse);
    }

    #[test]
    fn flip_grows_with_the_difference() {
        let reference = gradient(32, 32);
        let mut slight = reference.clone();
        let mut strong = reference.clone();
        for (i, (s, t)) in slight.data.iter_mut().zip(&mut strong.data).enumerate() {
            let sign = if (i / 3) % 2 == 0 { 1.0 } else { -1.0 };
            *s += Vec3::splat(0.02 * sign);
            *t += Vec3::splat(0.3 * sign);
        }
        let a = compare(&slight, &reference).unwrap().flip.unwrap();
        let b = compare(&strong, &reference).unwrap().flip.unwrap();
        assert!(0.0 < a && a < b && b <= 1.0, "{a} {b}");
    }

    #[test]
    fn display_and_json_state_the_definition() {
        let im = gradient(2, 2);
        let m = compare(&im, &im).unwrap();
        let text = m.to_string();
        assert!(
            text.contains("(|ref|+eps)^2") && text.contains("eps = 0.01"),
            "{text}"
        );
        assert!(
            text.contains("no outliers discarded") && text.contains("FLIP"),
            "{text}"
        );
        let json: serde_json::Value = serde_json::to_value(&m).unwrap();
        assert_eq!(json["rel_mse_epsilon"], 0.01);
        assert_eq!(json["rmse"], 0.0);
        let off = compare_with(
            &im,
            &im,
            &CompareOptions {
                flip: false,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(off.to_string().contains("FLIP: unavailable (disabled)"));
        assert!(serde_json::to_value(&off).unwrap()["flip"].is_null());
    }
}
