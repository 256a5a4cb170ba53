//! A false-colour map of per-pixel relative error.
//!
//! For each pixel, the relative error is the mean over R, G, B of `|v − ref| / (|ref| + ε)`
//! (ε = [`super::REL_MSE_EPSILON`], as in relMSE). It is shown on a log scale: `log10(error)`
//! from [`DIFF_LOG10_MIN`] (0.1 %, and anything smaller, including no error) to
//! [`DIFF_LOG10_MAX`] (100 % and above) is mapped linearly onto a colour ramp.
//!
//! The ramp ([`diff_ramp`]) runs dark blue → grey → yellow, a blue–yellow scale in the spirit of
//! cividis: it avoids red–green contrast (readable with the common colour-vision deficiencies)
//! and its luminance rises monotonically, so it also reads in greyscale. Its five stops are our
//! own choice, given in sRGB and interpolated linearly in sRGB. A pixel with a non-finite value
//! in either image is painted [`NON_FINITE_COLOUR`] (magenta, which the ramp never produces).
//!
//! The returned [`Image`] holds *linear* values chosen so that writing it as PNG at exposure 0
//! ([`crate::film::write_image`]) reproduces the ramp's sRGB colours.

use glam::Vec3;

use crate::film::tonemap::srgb_eotf;
use crate::film::Image;

use super::{check_pair, MetricsError, REL_MSE_EPSILON};

/// log10 of the relative error shown at the bottom of the ramp (0.1 %).
pub const DIFF_LOG10_MIN: f64 = -3.0;
/// log10 of the relative error shown at the top of the ramp (100 %).
pub const DIFF_LOG10_MAX: f64 = 0.0;
/// Linear colour of pixels where either image is NaN or infinite: magenta.
pub const NON_FINITE_COLOUR: Vec3 = Vec3::new(1.0, 0.0, 1.0);

/// Ramp stops in sRGB, evenly spaced over [0, 1]: dark blue, slate, grey, ochre, yellow.
const RAMP_SRGB: [[f32; 3]; 5] = [
    [0.00, 0.13, 0.33],
    [0.22, 0.30, 0.45],
    [0.49, 0.49, 0.47],
    [0.76, 0.68, 0.38],
    [1.00, 0.91, 0.22],
];

/// The ramp's sRGB-encoded colour at `t` in [0, 1] (clamped; NaN gives the bottom colour).
pub fn diff_ramp(t: f32) -> Vec3 {
    let t = if t > 0.0 { t.min(1.0) } else { 0.0 };
    let x = t * (RAMP_SRGB.len() - 1) as f32;
    let i = (x.floor() as usize).min(RAMP_SRGB.len() - 2);
    let f = x - i as f32;
    Vec3::from_array(RAMP_SRGB[i]).lerp(Vec3::from_array(RAMP_SRGB[i + 1]), f)
}

/// The per-pixel relative error of `a` against `reference` as a false-colour image (see the
/// module doc). Fails if the sizes differ or an image is malformed.
pub fn diff_image(a: &Image, reference: &Image) -> Result<Image, MetricsError> {
    check_pair(a, reference)?;
    let data = a
        .data
        .iter()
        .zip(&reference.data)
        .map(|(p, q)| {
            if !(p.is_finite() && q.is_finite()) {
                return NON_FINITE_COLOUR;
            }
            let rel = (0..3)
                .map(|c| {
                    let r = f64::from(q[c]);
                    (f64::from(p[c]) - r).abs() / (r.abs() + REL_MSE_EPSILON)
                })
                .sum::<f64>()
                / 3.0;
            let t = if rel > 0.0 {
                (rel.log10() - DIFF_LOG10_MIN) / (DIFF_LOG10_MAX - DIFF_LOG10_MIN)
            } else {
                0.0
            };
            diff_ramp(t as f32).to_array().map(srgb_eotf).into()
        })
        .collect();
    Ok(Image {
        width: a.width,
        height: a.height,
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::tonemap::srgb_oetf;

    fn luminance(srgb: Vec3) -> f32 {
        let l = srgb.to_array().map(srgb_eotf);
        0.2126 * l[0] + 0.7152 * l[1] + 0.0722 * l[2]
    }

    #[test]
    fn ramp_ends_and_monotonic_luminance() {
        assert_eq!(diff_ramp(0.0), Vec3::from_array(RAMP_SRGB[0]));
        assert_eq!(diff_ramp(1.0), Vec3::from_array(RAMP_SRGB[4]));
        assert_eq!(diff_ramp(-1.0), diff_ramp(0.0));
        assert_eq!(diff_ramp(f32::NAN), diff_ramp(0.0));
        assert_eq!(diff_ramp(2.0), diff_ramp(1.0));
        let mut last = -1.0;
        for i in 0..=100 {
            let y = luminance(diff_ramp(i as f32 / 100.0));
            assert!(y > last, "luminance must rise: {last} then {y} at {i}");
            last = y;
        }
    }

    #[test]
    fn log_scale_positions() {
        let reference = Image::from_data(4, 1, vec![Vec3::splat(1.0); 4]).unwrap();
        // Relative errors (ref + ε = 1.01): 0, 0.1 %, ~3.16 % (t = 0.5), 200 %.
        let errors = [0.0, 1e-3, 10f32.powf(-1.5), 2.0];
        let a = Image::from_data(
            4,
            1,
            errors.iter().map(|e| Vec3::splat(1.0 + e * 1.01)).collect(),
        )
        .unwrap();
        let d = diff_image(&a, &reference).unwrap();
        let srgb = |x| Vec3::from_array(d.get(x, 0).to_array().map(srgb_oetf));
        let close = |u: Vec3, v: Vec3| (u - v).abs().max_element() < 1e-3;
        assert!(close(srgb(0), diff_ramp(0.0)));
        assert!(close(srgb(1), diff_ramp(0.0)));
        assert!(
            close(srgb(2), diff_ramp(0.5)),
            "{} {}",
            srgb(2),
            diff_ramp(0.5)
        );
        assert!(close(srgb(3), diff_ramp(1.0)));
    }

    #[test]
    fn non_finite_pixels_are_magenta_and_sizes_must_match() {
        let reference = Image::new(2, 1);
        let mut a = Image::new(2, 1);
        a.data[1] = Vec3::new(f32::NAN, 0.0, 0.0);
        let d = diff_image(&a, &reference).unwrap();
        assert_eq!(d.data[1], NON_FINITE_COLOUR);
        assert_ne!(d.data[0], NON_FINITE_COLOUR);
        let err = diff_image(&Image::new(2, 2), &reference).unwrap_err();
        assert!(err.to_string().contains("2x2") && err.to_string().contains("2x1"));
    }
}
