//! Mean LDR ꟻLIP (Andersson et al. 2020, "FLIP: A Difference Evaluator for Alternating Images")
//! through the `nv-flip` crate, which compiles NVIDIA's C++ reference implementation.
//!
//! Both images are tone-mapped to 8-bit sRGB with [`crate::film::tonemap`] at the options'
//! exposure, as LDR FLIP expects sRGB input; the result is the plain mean of the per-pixel error
//! map (each value in [0, 1]), accumulated in f64.

use crate::film::{tonemap, Image};

use super::CompareOptions;

/// FLIP's default observer: 0.7 m from a 0.7 m wide 4K monitor, about 67 pixels per degree.
pub(crate) const DEFAULT_PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

/// Mean FLIP of `test` against `reference`; both already checked non-empty, finite, same size.
pub(crate) fn mean_flip(test: &Image, reference: &Image, options: &CompareOptions) -> f64 {
    let to_flip = |image: &Image| {
        let rgb = tonemap(image, options.flip_exposure);
        nv_flip::FlipImageRgb8::with_data(image.width, image.height, &rgb)
    };
    let error_map = nv_flip::flip(to_flip(reference), to_flip(test), options.pixels_per_degree);
    let values = error_map.to_vec();
    values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len() as f64
}
