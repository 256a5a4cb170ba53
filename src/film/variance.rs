//! Per-pixel error estimates: what the film keeps besides the sums, and the estimate made from it.
//!
//! The error of a pixel is that of its gray value Y = (r + g + b)/3, the mean of N samples. The
//! statistics are kept for the channel sum c = r + g + b = 3Y, which is exact in f64 for f32
//! samples, so that per-batch sums add up exactly in any order (split renders merge bit for bit);
//! sums of squares agree to f64 rounding.
//!
//! - Independent samples ([`ErrorModel::Iid`]): the film keeps Σ Y² beside Σ Y, and the variance
//!   of the mean is estimated by s²/N with the sample variance s² = (Σ Y² − (Σ Y)²/N)/(N − 1),
//!   unbiased for i.i.d. samples.
//! - Low-discrepancy samples ([`ErrorModel::Batches`]): their values are not independent and a
//!   well-stratified set has a much smaller error than s²/N says (the sample variance does not
//!   see the stratification), so s²/N would overstate the error. Instead the sampler splits a
//!   pixel's samples into B independently scrambled batches (sample s in batch s mod B), the film
//!   keeps Σ Y per batch, and the B batch means m_b are independent and identically distributed
//!   randomized-QMC estimates (Owen 1997; L'Ecuyer & Lemieux 2002): the variance of their mean
//!   m̄ is estimated without bias by Σ_b (m_b − m̄)² / (B (B − 1)). The estimate has B − 1
//!   degrees of freedom; it costs some accuracy, since B batches of N/B points are worth less than
//!   one sequence of N when the error falls faster than 1/N (a factor B^(α−1) in variance for an
//!   error ∝ N^−α).
//!
//! The relative standard error is σ̂ / (|Ȳ| + ε) with relMSE's ε = 0.01, so that its square
//! estimates the pixel's expected relMSE against the converged image.

use crate::metrics::REL_MSE_EPSILON;

/// Which per-pixel statistics the film keeps, and so which error estimate it can give.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorModel {
    /// Samples are i.i.d.: Σ Y² is kept.
    Iid,
    /// Samples come in B ≥ 1 independently scrambled batches: Σ Y per batch is kept. With one
    /// batch there is no sound estimate.
    Batches(u32),
}

impl ErrorModel {
    /// f64 values kept per pixel.
    pub fn stride(self) -> usize {
        match self {
            ErrorModel::Iid => 1,
            ErrorModel::Batches(b) => b.max(1) as usize,
        }
    }

    /// The model as stored in `.film` files: 0 for i.i.d., B for B batches.
    pub fn code(self) -> u32 {
        match self {
            ErrorModel::Iid => 0,
            ErrorModel::Batches(b) => b.max(1),
        }
    }

    pub fn from_code(code: u32) -> ErrorModel {
        if code == 0 {
            ErrorModel::Iid
        } else {
            ErrorModel::Batches(code)
        }
    }

    /// Whether the model gives an estimate at all.
    pub fn can_estimate(self) -> bool {
        self != ErrorModel::Batches(1)
    }

    /// Adds one sample of channel sum `y` from batch `batch` to a pixel's statistics `m`.
    #[inline]
    pub fn accumulate(self, m: &mut [f64], y: f64, batch: u32) {
        self.accumulate_pixel(m, 0, y, batch);
    }

    /// [`ErrorModel::accumulate`] on pixel `pixel` of a buffer of every pixel's statistics
    /// ([`ErrorModel::stride`] values each), indexed once; the sampler's batch is below the
    /// batch count already, so no division is taken for it.
    #[inline(always)]
    pub fn accumulate_pixel(self, moments: &mut [f64], pixel: usize, y: f64, batch: u32) {
        match self {
            ErrorModel::Iid => moments[pixel] += y * y,
            ErrorModel::Batches(b) => {
                let b = b.max(1);
                let k = if batch < b { batch } else { batch % b };
                moments[pixel * b as usize + k as usize] += y;
            }
        }
    }

    /// The estimated variance of the mean of the accumulated values (channel sums, or any value
    /// passed to [`ErrorModel::accumulate`]), from the statistics `m`, the values' sum and the
    /// sample count; `None` where the model or the samples
    /// allow no estimate (fewer than 2 samples, an empty batch, one batch).
    pub fn variance_of_mean(self, m: &[f64], sum_y: f64, count: u64) -> Option<f64> {
        match self {
            ErrorModel::Iid => {
                if count < 2 {
                    return None;
                }
                let n = count as f64;
                let s2 = ((m[0] - sum_y * sum_y / n) / (n - 1.0)).max(0.0);
                Some(s2 / n)
            }
            ErrorModel::Batches(b) => {
                if b < 2 || count < u64::from(b) {
                    return None;
                }
                // Samples 0..count in batch s mod B: batch k holds ⌊count/B⌋ or one more.
                let (q, r) = (count / u64::from(b), count % u64::from(b));
                let means: Vec<f64> = (0..u64::from(b))
                    .map(|k| m[k as usize] / (q + u64::from(k < r)) as f64)
                    .collect();
                let bf = f64::from(b);
                let mean = means.iter().sum::<f64>() / bf;
                let ss: f64 = means.iter().map(|v| (v - mean) * (v - mean)).sum();
                Some(ss / (bf * (bf - 1.0)))
            }
        }
    }
}

/// The channel sum r + g + b whose statistics are kept (3 × the gray value Y).
#[inline]
pub fn channel_sum(r: f64, g: f64, b: f64) -> f64 {
    r + g + b
}

/// σ̂ / (|Ȳ| + ε): the relative standard error of a pixel with mean gray value `mean` and
/// estimated variance of the mean `var`.
#[inline]
pub fn relative_standard_error(mean: f64, var: f64) -> f64 {
    var.max(0.0).sqrt() / (mean.abs() + REL_MSE_EPSILON)
}

/// The median of the gray values `gray` (`None`: no samples) over each pixel's 3×3 neighbourhood
/// within `window` (`[x0, y0, x1, y1)` of an image `width` pixels wide; pixels outside it get
/// `None`, as do those with no sampled neighbour): the denominator of the relative errors that
/// adaptive sampling and the image estimate use. A pixel's own mean rises and falls with the same
/// rare bright samples as its σ̂, so σ̂² / (|own mean| + ε)² under-reads heavy-tailed noise; a lone
/// firefly does not move the median of nine. Measured over the emitter-free pixels of the Cornell
/// boxes path-traced to depth 5 (measured / estimated image relMSE): diffuse box 1.12–1.20 with
/// the own mean, 0.97–1.00 with the median; glossy box 4.3–4.6 and 0.87–0.90.
pub fn neighbourhood_median(
    width: u32,
    window: [u32; 4],
    gray: &[Option<f64>],
) -> Vec<Option<f64>> {
    let [x0, y0, x1, y1] = window;
    let at = |x: u32, y: u32| y as usize * width as usize + x as usize;
    let mut out = vec![None; gray.len()];
    let mut near = Vec::with_capacity(9);
    for y in y0..y1 {
        for x in x0..x1 {
            near.clear();
            for v in y.saturating_sub(1).max(y0)..(y + 2).min(y1) {
                for u in x.saturating_sub(1).max(x0)..(x + 2).min(x1) {
                    near.extend(gray[at(u, v)]);
                }
            }
            if near.is_empty() {
                continue;
            }
            near.sort_by(f64::total_cmp);
            let k = near.len();
            out[at(x, y)] = Some(if k % 2 == 1 {
                near[k / 2]
            } else {
                0.5 * (near[k / 2 - 1] + near[k / 2])
            });
        }
    }
    out
}

/// The image's estimated relMSE of the gray value over the pixels of `window` that have an
/// estimate: the mean of f_i σ̂_i² / (|m_i| + ε)², the expectation of
/// `1/P Σ (Y_i − Y_ref,i)² / (|Y_ref,i| + ε)²`, with m_i the [`neighbourhood_median`] of the gray
/// values `gray`, σ̂_i² = `variances[i]` the estimated variance of the pixel's mean and f_i =
/// `factors[i]` (whole image, row-major; 1 without `factors`): the adaptive planner's correction
/// for pixels whose count was decided on their own reading
/// ([`super::pooled::selection_factors`]). `None` when no pixel of the window has an
/// estimate.
pub fn image_rel_mse(
    width: u32,
    window: [u32; 4],
    gray: &[Option<f64>],
    variances: &[Option<f64>],
    factors: Option<&[f64]>,
) -> Option<f64> {
    let [x0, y0, x1, y1] = window;
    let median = neighbourhood_median(width, window, gray);
    let (mut sum, mut k) = (0.0, 0u64);
    for y in y0..y1 {
        for x in x0..x1 {
            let i = y as usize * width as usize + x as usize;
            if let Some(var) = variances[i] {
                let m = median[i].unwrap_or(0.0);
                let f = factors.map_or(1.0, |f| f[i]);
                sum += f * var.max(0.0) / (m.abs() + REL_MSE_EPSILON).powi(2);
                k += 1;
            }
        }
    }
    (k > 0).then(|| sum / k as f64)
}

/// Per-pixel relative errors summed up: how many pixels have an estimate, their mean, 95th and
/// 99th percentiles and maximum.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ErrorSummary {
    pub pixels_estimated: u64,
    pub pixels_without_estimate: u64,
    pub mean: f64,
    pub p95: f64,
    pub p99: f64,
    pub max: f64,
}

/// The summary of `errors` (`None`: no estimate for that pixel).
pub fn summarize(errors: impl Iterator<Item = Option<f64>>) -> ErrorSummary {
    let mut missing = 0u64;
    let mut v: Vec<f64> = errors
        .filter_map(|e| {
            missing += u64::from(e.is_none());
            e
        })
        .collect();
    v.sort_by(f64::total_cmp);
    let pct = |p: f64| {
        if v.is_empty() {
            f64::NAN
        } else {
            v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
        }
    };
    ErrorSummary {
        pixels_estimated: v.len() as u64,
        pixels_without_estimate: missing,
        mean: if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        },
        p95: pct(0.95),
        p99: pct(0.99),
        max: v.last().copied().unwrap_or(f64::NAN),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Rng;

    #[test]
    fn summary_takes_percentiles_of_the_estimated_pixels() {
        let s = summarize((1..=100).map(|k| Some(f64::from(k))).chain([None, None]));
        assert_eq!((s.pixels_estimated, s.pixels_without_estimate), (100, 2));
        assert_eq!((s.p95, s.p99, s.max), (95.0, 99.0, 100.0));
        assert!((s.mean - 50.5).abs() < 1e-12);
        assert!(summarize([None].into_iter()).mean.is_nan());
    }

    #[test]
    fn image_relmse_divides_by_the_neighbourhood_median() {
        // 3×2 image, window = the left 2×2; gray 1, 3 / 1, 300 (and 100 outside the window).
        let gray = [
            Some(1.0),
            Some(3.0),
            Some(100.0),
            Some(1.0),
            Some(300.0),
            Some(100.0),
        ];
        let var = [Some(0.5), None, Some(7.0), Some(0.5), Some(2.0), Some(7.0)];
        let e = image_rel_mse(3, [0, 0, 2, 2], &gray, &var, None).unwrap();
        // Every pixel's neighbourhood is the whole window: median of 1, 1, 3, 300 = 2, however
        // bright the firefly.
        let d = (2.0f64 + REL_MSE_EPSILON).powi(2);
        assert!((e - (0.5 + 0.5 + 2.0) / d / 3.0).abs() < 1e-12, "{e}");
        assert_eq!(
            image_rel_mse(3, [0, 0, 1, 1], &gray, &[None; 6], None),
            None
        );
        // 3×3 neighbourhoods: the corner sees 4 pixels, the centre 9 (odd: the middle value).
        let g: Vec<_> = (0..9).map(|k| Some(f64::from(k))).collect();
        let m = neighbourhood_median(3, [0, 0, 3, 3], &g);
        assert_eq!((m[0], m[4]), (Some(2.0), Some(4.0)));
        assert_eq!(neighbourhood_median(3, [1, 1, 2, 2], &g)[0], None);
    }

    #[test]
    fn iid_variance_is_the_sample_variance_over_n() {
        let ys = [1.0, 2.0, 4.0, 7.0];
        let mut m = [0.0];
        for y in ys {
            ErrorModel::Iid.accumulate(&mut m, y, 0);
        }
        let sum: f64 = ys.iter().sum();
        // Sample variance of 1, 2, 4, 7: mean 3.5, squares 6.25 + 2.25 + 0.25 + 12.25 = 21, / 3.
        let v = ErrorModel::Iid.variance_of_mean(&m, sum, 4).unwrap();
        assert!((v - 7.0 / 4.0).abs() < 1e-12, "{v}");
        assert_eq!(ErrorModel::Iid.variance_of_mean(&m, 1.0, 1), None);
    }

    #[test]
    fn batch_variance_is_the_spread_of_batch_means() {
        // Batches 0 and 1 of 6 samples: 0, 2, 4 -> batch 0 = {y0, y2, y4}, batch 1 = {y1, y3, y5}.
        let model = ErrorModel::Batches(2);
        let ys = [1.0, 3.0, 1.0, 3.0, 1.0, 3.0];
        let mut m = [0.0, 0.0];
        for (s, y) in ys.iter().enumerate() {
            model.accumulate(&mut m, *y, s as u32);
        }
        // Batch means 1 and 3: Σ (m_b − 2)² / (2 · 1) = 1.
        let v = model.variance_of_mean(&m, 12.0, 6).unwrap();
        assert!((v - 1.0).abs() < 1e-12, "{v}");
        assert_eq!(
            ErrorModel::Batches(1).variance_of_mean(&[12.0], 12.0, 6),
            None
        );
        assert_eq!(model.variance_of_mean(&m, 1.0, 1), None);
    }

    #[test]
    fn both_estimates_are_unbiased_for_iid_samples() {
        // Exponential samples (variance 1): over many trials the mean estimated variance of the
        // mean of 16 samples is 1/16 for both models, within 5 standard errors.
        const TRIALS: usize = 20_000;
        let mut rng = Rng::new(5, 0, 0);
        for model in [ErrorModel::Iid, ErrorModel::Batches(4)] {
            let mut est = Vec::with_capacity(TRIALS);
            for _ in 0..TRIALS {
                let mut m = vec![0.0; model.stride()];
                let mut sum = 0.0;
                for s in 0..16 {
                    let y = -(1.0 - rng.next_f64()).ln();
                    sum += y;
                    model.accumulate(&mut m, y, s);
                }
                est.push(model.variance_of_mean(&m, sum, 16).unwrap());
            }
            let mean = est.iter().sum::<f64>() / TRIALS as f64;
            let sd = (est.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / TRIALS as f64).sqrt();
            let se = sd / (TRIALS as f64).sqrt();
            assert!(
                (mean - 1.0 / 16.0).abs() < 5.0 * se,
                "{model:?}: {mean} ± {se}"
            );
        }
    }
}
