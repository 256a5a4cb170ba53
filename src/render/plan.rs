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
//! pixel's 8 neighbours ([`pooled_relative_variance`]), which also keeps the pixel's count
//! independent of its own samples. The scale λ then follows from the
//! goal: an image relMSE of E² ([`scale_for_rel_mse`]) or a mean sample count
//! ([`scale_for_mean_spp`]), with n_i clamped to [min_spp, max_spp] and rounded up to whole error
//! batches. Every quantity comes from the pilot over the whole image, so a crop-split render
//! plans exactly as the full one does.

use crate::film::ErrorModel;

/// Half-width of the pooling neighbourhood: 1 is 3×3 pixels.
const POOL_RADIUS: i64 = 1;

/// Bisection steps for λ: 2^-60 of the bracket's log-width, far below one sample.
const BISECTION_STEPS: u32 = 60;

/// Per-sample relative variance r_i² of every pixel from the relative standard errors of the mean
/// `errors[j]` after `counts[j]` samples (`None`: no estimate), pooled as the mean over the
/// pixel's 8 neighbours within the image that have an estimate, leaving the pixel itself out: its
/// count then does not depend on its own samples, so its mean and its error estimate stay
/// unbiased (a pixel whose own pilot happened to read low would otherwise get fewer samples and
/// keep its low reading). A pixel with no estimated neighbour gets 0.
pub fn pooled_relative_variance(
    width: u32,
    height: u32,
    errors: &[Option<f64>],
    counts: &[u64],
) -> Vec<f64> {
    let per_sample: Vec<Option<f64>> = errors
        .iter()
        .zip(counts)
        .map(|(e, &n)| e.map(|e| e * e * n as f64))
        .collect();
    let (w, h) = (i64::from(width), i64::from(height));
    let mut out = vec![0.0; per_sample.len()];
    for y in 0..h {
        for x in 0..w {
            let (mut sum, mut k) = (0.0, 0u32);
            for dy in -POOL_RADIUS..=POOL_RADIUS {
                for dx in -POOL_RADIUS..=POOL_RADIUS {
                    let (u, v) = (x + dx, y + dy);
                    if (dx, dy) == (0, 0) || u < 0 || v < 0 || u >= w || v >= h {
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
/// [`min_spp`, `max_spp`], rounded up to a whole number of the model's error batches (so that
/// every batch holds the same number of samples) but never above `max_spp`.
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
    let b = match model {
        ErrorModel::Batches(b) => b.max(1),
        ErrorModel::Iid => 1,
    };
    let n = (lambda * q.max(0.0).sqrt()).ceil();
    let n = n.clamp(f64::from(min_spp), f64::from(max_spp)) as u32;
    n.div_ceil(b).saturating_mul(b).min(max_spp).max(min_spp)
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
    fn pooling_averages_the_neighbourhood_of_estimated_pixels() {
        // 4×1 image: relative errors of the mean 0.1, none, 0.3, 0.2 after 4 samples:
        // per-sample relative variances 0.04, 0.36, 0.16; each pixel reads its neighbours only.
        let errors = [Some(0.1), None, Some(0.3), Some(0.2)];
        let q = pooled_relative_variance(4, 1, &errors, &[4, 4, 4, 4]);
        assert_eq!(q[0], 0.0, "{q:?}");
        assert!((q[1] - 0.2).abs() < 1e-12, "{q:?}");
        assert!((q[2] - 0.16).abs() < 1e-12, "{q:?}");
        assert!((q[3] - 0.36).abs() < 1e-12, "{q:?}");
        assert_eq!(pooled_relative_variance(1, 1, &[None], &[0]), vec![0.0]);
    }

    #[test]
    fn a_lone_firefly_is_shared_with_its_neighbours() {
        // 5×5 pixels of relative variance 1 and one of 81 in the middle: pooled, the middle one
        // reads its neighbours' 1, they read (7 + 81)/8, the corners 1.
        let mut errors = vec![Some(1.0); 25];
        errors[12] = Some(9.0);
        let q = pooled_relative_variance(5, 5, &errors, &[1; 25]);
        assert!((q[12] - 1.0).abs() < 1e-12);
        assert!((q[6] - 88.0 / 8.0).abs() < 1e-12);
        assert!((q[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn counts_follow_sigma_over_mu_within_the_clamp_and_whole_batches() {
        let model = ErrorModel::Batches(4);
        // r = 0, 1, 2, 3, 100 at λ = 10: 0, 10, 20, 30, 1000 -> [8, 64] in multiples of 4.
        let q = [0.0, 1.0, 4.0, 9.0, 10_000.0];
        assert_eq!(allocate(&q, 10.0, 8, 64, model), vec![8, 12, 20, 32, 64]);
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
