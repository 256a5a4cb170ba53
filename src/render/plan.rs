//! The pass planner of adaptive sampling: how many camera samples each pixel takes.
//!
//! The image's relMSE is the mean over its P pixels of r_i² / n_i, where n_i is pixel i's sample
//! count and r_i² = σ_i² / (μ_i + ε)² its relative variance per sample (σ_i² the variance of one
//! sample of the pixel's gray value, μ_i its mean, ε = 0.01 as in relMSE). For a given total
//! Σ n_i = N, the Lagrange condition ∂/∂n_i (Σ r_j²/n_j + λ' Σ n_j) = 0 gives the allocation
//! that minimizes it (Neyman 1934, optimal allocation in stratified sampling):
//!
//!   n_i = λ r_i,   relMSE = (1/P) Σ r_i / λ = r̄ / λ.                                   (1)
//!
//! Sampling every pixel until its own relative error r_i / √n_i is below E instead sets
//! n_i = r_i² / E², which equalizes the pixels' errors and overspends on the hardest ones (its
//! relMSE for the same N is larger by mean(r²) · mean(1) / mean(r)², Cauchy–Schwarz).
//!
//! The planner reads r_i from a pilot pass of `min_spp` samples over the whole image. One pixel's
//! estimate from so few samples is noisy and misses rare, bright paths (a pixel whose pilot found
//! no firefly reads as converged, one whose pilot found one as hopeless), so r_i² is read from the
//! pixel's 3×3 neighbourhood ([`pooled_relative_variance`]), each σ̂_j² over the median of its
//! own 3×3 neighbourhood's means (a firefly raises a pixel's σ̂ and its own mean together, and over
//! its own mean reads as a bright, converged pixel). The scale λ then follows from the
//! goal: an image relMSE of E² ([`scale_for_rel_mse`]) or a mean sample count
//! ([`scale_for_mean_spp`]), with n_i clamped to [min_spp, max_spp] and rounded up to whole error
//! batches. Every quantity comes from the pilot over the whole image, so a crop-split render
//! plans exactly as the full one does.

use crate::film::variance::neighbourhood_median;
use crate::film::ErrorModel;
use crate::metrics::REL_MSE_EPSILON;

/// Half-width of the pooling neighbourhood: 1 is 3×3 pixels.
const POOL_RADIUS: i64 = 1;

/// Bisection steps for λ: 2^-60 of the bracket's log-width, far below one sample.
const BISECTION_STEPS: u32 = 60;

/// Per-sample relative variance r_i² of every pixel, pooled as the mean over the pixel's 3×3
/// neighbourhood j within the image (the pixel included) of the pixels that have an estimate, of
/// counts[j] · variances[j] / (|m_j| + ε)², with `variances[j]` the estimated variance of pixel
/// j's mean and m_j the [`neighbourhood_median`] of the gray values `gray`: the median keeps one
/// firefly from reading as a bright, converged pixel. Leaving the pixel itself out (so that its
/// count would not depend on its own samples) was tried and lost: on the glossy Cornell box at
/// 128², 32 spp on average, relMSE 5.7e-2 without the pixel's own estimate, 2.6e-2 with it, where
/// the noise is concentrated in single pixels of the glossy highlights. A pixel with no estimated
/// neighbour gets 0.
pub fn pooled_relative_variance(
    width: u32,
    height: u32,
    gray: &[Option<f64>],
    variances: &[Option<f64>],
    counts: &[u64],
) -> Vec<f64> {
    let median = neighbourhood_median(width, [0, 0, width, height], gray);
    let per_sample: Vec<Option<f64>> = variances
        .iter()
        .zip(&median)
        .zip(counts)
        .map(|((v, m), &n)| {
            let m = m.unwrap_or(0.0).abs() + REL_MSE_EPSILON;
            v.map(|v| v.max(0.0) * n as f64 / (m * m))
        })
        .collect();
    let (w, h) = (i64::from(width), i64::from(height));
    let mut out = vec![0.0; per_sample.len()];
    for y in 0..h {
        for x in 0..w {
            let (mut sum, mut k) = (0.0, 0u32);
            for dy in -POOL_RADIUS..=POOL_RADIUS {
                for dx in -POOL_RADIUS..=POOL_RADIUS {
                    let (u, v) = (x + dx, y + dy);
                    if u < 0 || v < 0 || u >= w || v >= h {
                        continue;
                    }
                    if let Some(q) = per_sample[(v * w + u) as usize] {
                        sum += q;
                        k += 1;
                    }
                }
            }
            if k > 0 {
                out[(y * w + x) as usize] = sum / f64::from(k);
            }
        }
    }
    out
}

/// The sample counts of eq. (1) for scale `lambda`: n_i = λ r_i clamped to
/// [`min_spp`, `max_spp`]. For i.i.d. samples rounded up; for batches of low-discrepancy samples
/// rounded to the nearest power of two, then up to a whole number of batches (so that every batch
/// holds the same number of samples), never above `max_spp`.
pub fn allocate(
    relative_variance: &[f64],
    lambda: f64,
    min_spp: u32,
    max_spp: u32,
    model: ErrorModel,
) -> Vec<u32> {
    relative_variance
        .iter()
        .map(|&q| count_for(q, lambda, min_spp, max_spp, model))
        .collect()
}

fn count_for(q: f64, lambda: f64, min_spp: u32, max_spp: u32, model: ErrorModel) -> u32 {
    let n = lambda * q.max(0.0).sqrt();
    match model {
        ErrorModel::Iid => (n.ceil().clamp(f64::from(min_spp), f64::from(max_spp))) as u32,
        ErrorModel::Batches(b) => {
            // A power of two, the nearest in log2: a scrambled Sobol prefix is best stratified
            // there. Nearest in log2 costs (∫ 2^u du over |u| < 1/2)² = 1.04 in samples over
            // the continuous n_i.
            let n = if n >= 1.0 {
                n.log2().round().exp2()
            } else {
                1.0
            };
            let n = n.clamp(f64::from(min_spp), f64::from(max_spp)) as u32;
            let b = b.max(1);
            n.div_ceil(b).saturating_mul(b).min(max_spp).max(min_spp)
        }
    }
}

/// The image relMSE predicted for counts `counts`: (1/P) Σ r_i² / n_i.
pub fn predicted_rel_mse(relative_variance: &[f64], counts: &[u32]) -> f64 {
    let p = relative_variance.len().max(1) as f64;
    relative_variance
        .iter()
        .zip(counts)
        .map(|(&q, &n)| q / f64::from(n.max(1)))
        .sum::<f64>()
        / p
}

/// The smallest scale λ whose clamped allocation is predicted to reach image relMSE
/// `target_rel_mse`; `None` when even `max_spp` everywhere does not.
pub fn scale_for_rel_mse(
    relative_variance: &[f64],
    target_rel_mse: f64,
    min_spp: u32,
    max_spp: u32,
    model: ErrorModel,
) -> Option<f64> {
    let at = |lambda: f64| {
        let counts = allocate(relative_variance, lambda, min_spp, max_spp, model);
        predicted_rel_mse(relative_variance, &counts)
    };
    let lambda_max = lambda_saturating(relative_variance, max_spp);
    if at(lambda_max) > target_rel_mse {
        return None;
    }
    // The predicted relMSE falls as λ grows: bisect in log λ.
    let (mut lo, mut hi) = (1e-12f64.ln(), lambda_max.ln());
    if at(lo.exp()) <= target_rel_mse {
        return Some(lo.exp());
    }
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if at(mid.exp()) <= target_rel_mse {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi.exp())
}

/// The largest scale λ whose clamped allocation takes at most `mean_spp` samples per pixel on
/// average (the allocation's mean grows with λ from `min_spp` to `max_spp`).
pub fn scale_for_mean_spp(
    relative_variance: &[f64],
    mean_spp: f64,
    min_spp: u32,
    max_spp: u32,
    model: ErrorModel,
) -> f64 {
    let p = relative_variance.len().max(1) as f64;
    let mean = |lambda: f64| {
        allocate(relative_variance, lambda, min_spp, max_spp, model)
            .iter()
            .map(|&n| f64::from(n))
            .sum::<f64>()
            / p
    };
    let (mut lo, mut hi) = (
        1e-12f64.ln(),
        lambda_saturating(relative_variance, max_spp).ln(),
    );
    if mean(hi.exp()) <= mean_spp {
        return hi.exp();
    }
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if mean(mid.exp()) <= mean_spp {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo.exp()
}

/// A λ at which every pixel with a non-zero r_i reaches `max_spp`.
fn lambda_saturating(relative_variance: &[f64], max_spp: u32) -> f64 {
    let r_min = relative_variance
        .iter()
        .filter(|&&q| q > 0.0)
        .map(|&q| q.sqrt())
        .fold(f64::INFINITY, f64::min);
    if r_min.is_finite() {
        (f64::from(max_spp) / r_min).max(1.0)
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pooling_averages_the_neighbours_of_estimated_pixels() {
        // 4×1 image of gray 1 - ε (so that every median plus ε is 1), variances of the mean
        // 0.01, none, 0.09, 0.04 after 4 samples: per-sample relative variances 0.04, 0.36, 0.16.
        let g = 1.0 - REL_MSE_EPSILON;
        let gray = [Some(g); 4];
        let var = [Some(0.01), None, Some(0.09), Some(0.04)];
        let q = pooled_relative_variance(4, 1, &gray, &var, &[4, 4, 4, 4]);
        assert!((q[0] - 0.04).abs() < 1e-12, "{q:?}");
        assert!((q[1] - 0.2).abs() < 1e-12, "{q:?}");
        assert!((q[2] - 0.26).abs() < 1e-12, "{q:?}");
        assert!((q[3] - 0.26).abs() < 1e-12, "{q:?}");
        assert_eq!(
            pooled_relative_variance(1, 1, &[None], &[None], &[0]),
            vec![0.0]
        );
    }

    #[test]
    fn a_firefly_reads_as_noisy_not_as_bright_and_converged() {
        // 5×5 pixels of gray 1 - ε and variance 1; the middle one met a firefly: mean 100 and
        // variance 100². Over its own mean it would read 100² / 100² = 1, like the others;
        // over the neighbourhood's median (1 - ε) it reads 100²; pooled, it and its 8
        // neighbours read (8 + 100²)/9, the corners 1.
        let g = 1.0 - REL_MSE_EPSILON;
        let mut gray = vec![Some(g); 25];
        let mut var = vec![Some(1.0); 25];
        gray[12] = Some(100.0);
        var[12] = Some(1e4);
        let q = pooled_relative_variance(5, 5, &gray, &var, &[1; 25]);
        assert!((q[12] - (8.0 + 1e4) / 9.0).abs() < 1e-6, "{}", q[12]);
        assert!((q[6] - (8.0 + 1e4) / 9.0).abs() < 1e-6, "{}", q[6]);
        assert!((q[0] - 1.0).abs() < 1e-9);
    }

    #[test]
    fn counts_follow_sigma_over_mu_within_the_clamp_and_whole_batches() {
        let model = ErrorModel::Batches(4);
        // r = 0, 1, 2, 3, 100 at λ = 10: 0, 10, 20, 30, 1000 -> powers of two in [8, 64].
        let q = [0.0, 1.0, 4.0, 9.0, 10_000.0];
        assert_eq!(allocate(&q, 10.0, 8, 64, model), vec![8, 8, 16, 32, 64]);
        // Powers of two that are no whole number of batches are rounded up to one (12 -> 16 ->
        // 18 with 6 batches, at most max spp).
        let six = ErrorModel::Batches(6);
        assert_eq!(allocate(&q, 10.0, 12, 60, six), vec![12, 12, 18, 36, 60]);
        assert_eq!(
            allocate(&q, 10.0, 8, 64, ErrorModel::Iid),
            vec![8, 10, 20, 30, 64]
        );
    }

    #[test]
    fn the_scale_for_a_target_meets_it_and_beats_equal_errors() {
        // Relative variances spread over two decades; no clamp in the way.
        let q: Vec<f64> = (0..1000)
            .map(|i| 0.01 * 100f64.powf(i as f64 / 999.0))
            .collect();
        let target = 1e-3;
        let (min, max) = (1, 1 << 20);
        let lambda = scale_for_rel_mse(&q, target, min, max, ErrorModel::Iid).unwrap();
        let counts = allocate(&q, lambda, min, max, ErrorModel::Iid);
        let e = predicted_rel_mse(&q, &counts);
        assert!(e <= target && e > 0.99 * target, "{e}");
        // Eq. (1): N = P r̄² / relMSE, against Σ r_i² / E² for equal per-pixel errors E² = target.
        let n: f64 = counts.iter().map(|&n| f64::from(n)).sum();
        let r_mean = q.iter().map(|v| v.sqrt()).sum::<f64>() / q.len() as f64;
        let optimal = q.len() as f64 * r_mean * r_mean / target;
        assert!((n / optimal - 1.0).abs() < 0.01, "{n} vs {optimal}");
        let equal_errors: f64 = q.iter().map(|v| (v / target).ceil()).sum();
        assert!(n < 0.8 * equal_errors, "{n} vs {equal_errors}");
    }

    #[test]
    fn an_unreachable_target_is_reported_and_a_budget_is_kept() {
        let q = vec![1.0; 100];
        let model = ErrorModel::Batches(2);
        assert_eq!(scale_for_rel_mse(&q, 1e-3, 2, 64, model), None);
        let mut q: Vec<f64> = (0..100).map(|i| f64::from(i + 1)).collect();
        q[0] = 0.0;
        for budget in [4.0, 10.0, 33.0] {
            let lambda = scale_for_mean_spp(&q, budget, 2, 64, model);
            let counts = allocate(&q, lambda, 2, 64, model);
            let mean = counts.iter().map(|&n| f64::from(n)).sum::<f64>() / 100.0;
            assert!(mean <= budget && mean > budget - 0.1, "{budget}: {mean}");
        }
        // A budget beyond max_spp everywhere gives max_spp where there is variance.
        let lambda = scale_for_mean_spp(&q, 1000.0, 2, 64, model);
        assert_eq!(allocate(&q, lambda, 2, 64, model)[1..], vec![64; 99][..]);
    }
}
