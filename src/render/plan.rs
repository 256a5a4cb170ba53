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
//! pixel's 3×3 neighbourhood ([`crate::film::pooled::pooled_relative_variance`]), each σ̂_j²
//! over the median of its own 3×3 neighbourhood's means (a firefly raises a pixel's σ̂ and its
//! own mean together, and over its own mean reads as a bright, converged pixel). The scale λ
//! then follows from the goal: an image relMSE of E² ([`scale_for_rel_mse`]) or a mean sample count
//! ([`scale_for_mean_spp`]), with n_i clamped to [min_spp, max_spp] and rounded up to whole error
//! batches.
//!
//! The plan is made again after every pass, from all the samples so far ([`step`]): a pass takes a
//! pixel at most [`GROWTH`]× further than it is, so that no count is decided from fewer than a
//! quarter of the samples it asks for, and the pass in which every pixel reaches its planned count
//! is the last. Where the estimates promise little ([`gain`] at least [`UNIFORM_ABOVE_GAIN`]) every
//! pixel takes the same count ([`uniform`]). Every re-plan reads the film of the whole image, so a
//! crop-split render, whose passes before the last cover the whole image, plans exactly as the
//! full one does.

use crate::film::ErrorModel;

/// Bisection steps for λ: 2^-60 of the bracket's log-width, far below one sample.
const BISECTION_STEPS: u32 = 60;

/// The sample counts of eq. (1) for scale `lambda`: n_i = λ r_i clamped to
/// [`min_spp`, `max_spp`], and at least `taken[i]`, the samples pixel i has already taken (a
/// sample cannot be given back). For i.i.d. samples rounded up; for batches of low-discrepancy
/// samples rounded to the nearest power of two, then up to a whole number of batches (so that
/// every batch holds the same number of samples), never above `max_spp`.
pub fn allocate(
    relative_variance: &[f64],
    lambda: f64,
    taken: &[u32],
    min_spp: u32,
    max_spp: u32,
    model: ErrorModel,
) -> Vec<u32> {
    let rates = Rates::new(relative_variance);
    (0..relative_variance.len())
        .map(|i| {
            rates
                .count(i, lambda, min_spp, max_spp, model)
                .max(taken[i])
        })
        .collect()
}

/// r_i = √q_i and log2 r_i of every pixel, computed once per re-plan: the searches for λ
/// evaluate the allocation some sixty times, and n_i = 2^round(log2 λ + log2 r_i) then needs no
/// logarithm per pixel and step (with one, and a rounding and a power, the re-plans took 3.8 % of
/// the processor time of an adaptive render of the point-light box at 128², E = 0.2, in
/// `perf record`; 1.2 % with these).
struct Rates {
    r: Vec<f64>,
    log2_r: Vec<f64>,
}

impl Rates {
    fn new(relative_variance: &[f64]) -> Self {
        let r: Vec<f64> = relative_variance
            .iter()
            .map(|q| q.max(0.0).sqrt())
            .collect();
        let log2_r = r.iter().map(|r| r.log2()).collect();
        Rates { r, log2_r }
    }

    /// The count of eq. (1) for pixel `i` at scale `lambda` (before the counts taken).
    #[inline]
    fn count(&self, i: usize, lambda: f64, min_spp: u32, max_spp: u32, model: ErrorModel) -> u32 {
        let (lo, hi) = (f64::from(min_spp), f64::from(max_spp));
        match model {
            ErrorModel::Iid => (lambda * self.r[i]).ceil().clamp(lo, hi) as u32,
            ErrorModel::Batches(b) => {
                // A power of two, the nearest in log2: a scrambled Sobol prefix is best
                // stratified there. Nearest in log2 costs (∫ 2^u du over |u| < 1/2)² = 1.04 in
                // samples over the continuous n_i. Below one sample (r_i = 0 included): 1.
                // round(x) = ⌊x + 1/2⌋ for x ≥ 1/2, and 2^e a shift: no library call per pixel.
                let x = lambda.log2() + self.log2_r[i];
                let n = if x >= 31.5 {
                    hi
                } else if x >= 0.5 {
                    f64::from(1u32 << ((x + 0.5) as u32))
                } else {
                    1.0
                };
                let n = n.clamp(lo, hi) as u32;
                let b = b.max(1);
                n.div_ceil(b).saturating_mul(b).min(max_spp).max(min_spp)
            }
        }
    }

    /// The predicted image relMSE (1/P) Σ q_i / n_i of the allocation at `lambda` above `taken`,
    /// and its mean count.
    fn at(
        &self,
        lambda: f64,
        taken: &[u32],
        min_spp: u32,
        max_spp: u32,
        model: ErrorModel,
    ) -> (f64, f64) {
        let (mut e, mut n) = (0.0, 0.0);
        for (i, &t) in taken.iter().enumerate() {
            let c = self.count(i, lambda, min_spp, max_spp, model).max(t);
            e += self.r[i] * self.r[i] / f64::from(c.max(1));
            n += f64::from(c);
        }
        let p = taken.len().max(1) as f64;
        (e / p, n / p)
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

/// The smallest scale λ whose clamped allocation (above the counts `taken`) is predicted to reach
/// image relMSE `target_rel_mse`; `None` when even `max_spp` everywhere does not.
pub fn scale_for_rel_mse(
    relative_variance: &[f64],
    taken: &[u32],
    target_rel_mse: f64,
    min_spp: u32,
    max_spp: u32,
    model: ErrorModel,
) -> Option<f64> {
    let rates = Rates::new(relative_variance);
    let at = |lambda: f64| rates.at(lambda, taken, min_spp, max_spp, model).0;
    let lambda_max = lambda_saturating(relative_variance, max_spp);
    if at(lambda_max) > target_rel_mse {
        return None;
    }
    // The predicted relMSE falls as λ grows: the target holds above the boundary.
    let lo = 1e-12f64.ln();
    if at(lo.exp()) <= target_rel_mse {
        return Some(lo.exp());
    }
    let (_, hi) = bisect_ln(lo, lambda_max.ln(), true, |l| at(l) <= target_rel_mse);
    Some(hi.exp())
}

/// Bisects [`BISECTION_STEPS`] times in log λ between `lo` and `hi` (both ln λ) for where the
/// monotone `test(λ)` changes, `test` being `holds_above` above that point; returns the final
/// bracket (ln λ).
fn bisect_ln(
    mut lo: f64,
    mut hi: f64,
    holds_above: bool,
    test: impl Fn(f64) -> bool,
) -> (f64, f64) {
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if test(mid.exp()) == holds_above {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (lo, hi)
}

/// The largest scale λ whose clamped allocation (above the counts `taken`) takes at most
/// `mean_spp` samples per pixel on average (the allocation's mean grows with λ up to `max_spp`).
pub fn scale_for_mean_spp(
    relative_variance: &[f64],
    taken: &[u32],
    mean_spp: f64,
    min_spp: u32,
    max_spp: u32,
    model: ErrorModel,
) -> f64 {
    let rates = Rates::new(relative_variance);
    let mean = |lambda: f64| rates.at(lambda, taken, min_spp, max_spp, model).1;
    let hi = lambda_saturating(relative_variance, max_spp).ln();
    if mean(hi.exp()) <= mean_spp {
        return hi.exp();
    }
    // The mean grows with λ: the budget holds below the boundary.
    let (lo, _) = bisect_ln(1e-12f64.ln(), hi, false, |l| mean(l) <= mean_spp);
    lo.exp()
}

/// What the scale of a plan is chosen for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// A predicted image relMSE.
    RelMse(f64),
    /// A mean sample count per pixel.
    MeanSpp(f64),
}

/// The estimated gain of eq. (1) over uniform sampling: the samples the allocation n_i ∝ r_i needs
/// for an image relMSE, over those of equal counts, (Σ r_i)² / (P Σ r_i²) ≤ 1 (Cauchy–Schwarz;
/// 1 when every r_i is the same). 1 for an image without variance.
pub fn gain(relative_variance: &[f64]) -> f64 {
    let p = relative_variance.len() as f64;
    let sum_q: f64 = relative_variance.iter().map(|q| q.max(0.0)).sum();
    let sum_r: f64 = relative_variance.iter().map(|q| q.max(0.0).sqrt()).sum();
    if sum_q > 0.0 {
        (sum_r * sum_r / (p * sum_q)).min(1.0)
    } else {
        1.0
    }
}

/// Equal counts: every pixel at max(`taken[i]`, N) with N a whole number of batches in
/// [`min_spp`, `max_spp`], the smallest whose predicted image relMSE meets the target or the
/// largest within the mean budget. The second value says whether a relMSE target was out of reach
/// (then N = `max_spp`).
pub fn uniform(
    relative_variance: &[f64],
    taken: &[u32],
    scale: Scale,
    min_spp: u32,
    max_spp: u32,
    model: ErrorModel,
) -> (Vec<u32>, bool) {
    let unit = match model {
        ErrorModel::Iid => 1,
        ErrorModel::Batches(b) => b.max(1),
    };
    let p = taken.len().max(1) as f64;
    let counts = |n: u32| -> Vec<u32> { taken.iter().map(|&t| t.max(n)).collect() };
    // Candidates k · unit for k in lo..=hi, every one within [min_spp, max_spp].
    let (lo, hi) = (min_spp.div_ceil(unit), max_spp / unit);
    let (mut lo, mut hi) = (lo, hi.max(lo));
    match scale {
        Scale::RelMse(target) => {
            let meets = |k: u32| predicted_rel_mse(relative_variance, &counts(k * unit)) <= target;
            if !meets(hi) {
                return (counts(hi * unit), true);
            }
            // The smallest k that meets the target: the relMSE falls as k grows.
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if meets(mid) {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            (counts(hi * unit), false)
        }
        Scale::MeanSpp(mean) => {
            let fits =
                |k: u32| counts(k * unit).iter().map(|&n| f64::from(n)).sum::<f64>() / p <= mean;
            // The largest k within the budget (the smallest if none is).
            while lo < hi {
                let mid = hi - (hi - lo) / 2;
                if fits(mid) {
                    lo = mid;
                } else {
                    hi = mid - 1;
                }
            }
            (counts(lo * unit), false)
        }
    }
}

/// The estimated gain at or above which a re-plan samples uniformly: where eq. (1) is predicted
/// to save less than a tenth of the samples, the estimates' noise, the error batches and the
/// rounding of counts cost more than it saves.
pub const UNIFORM_ABOVE_GAIN: f64 = 0.9;

/// The most a pixel's count grows in a pass that is not the last: each re-plan reads r_i from at
/// least a quarter of the samples it plans for. A count, once taken, cannot be given back: 2
/// spends less on pixels whose estimate read high by chance (128² boxes of `benches/adaptive/`,
/// 2 error batches, 3 seeds, adaptive samples over uniform's at equal relMSE: point light 0.68 and
/// 0.80 against 0.70 and 0.82, diffuse 0.92 and 0.93 against 0.93 and 0.93, glossy 0.34 and 0.35
/// against 0.34 and 0.36), but twice the re-plans stop twice as many pixels on a noisy reading,
/// and the image estimate reads lower (measured / estimated 1.11 and 1.15, 1.14 and 1.18, 1.06
/// and 1.13 against 1.07 and 1.15, 1.09 and 1.16, 1.06 and 1.09).
pub const GROWTH: u32 = 4;

/// One re-plan of the passes: from the pooled estimates `relative_variance` and the counts
/// `taken` so far, the counts the goal asks for (`planned`) and the counts the next pass takes
/// each pixel to (`next`: `planned`, at most [`GROWTH`] × `taken`).
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub planned: Vec<u32>,
    pub next: Vec<u32>,
    /// Whether `next` is `planned` everywhere: the next pass is the last.
    pub last: bool,
    /// The scale λ of eq. (1) (0 when sampling uniformly).
    pub lambda: f64,
    /// The image relMSE `planned` is predicted to reach.
    pub predicted_rel_mse: f64,
    /// Whether a relMSE target is out of reach within `max_spp`.
    pub unreachable: bool,
    /// [`gain`] of the estimates.
    pub gain: f64,
    /// Whether the plan samples uniformly ([`UNIFORM_ABOVE_GAIN`]).
    pub uniform: bool,
}

/// The re-plan of [`Step`]: eq. (1) for `scale`, or equal counts where the estimated [`gain`] is at
/// least [`UNIFORM_ABOVE_GAIN`].
pub fn step(
    relative_variance: &[f64],
    taken: &[u32],
    scale: Scale,
    min_spp: u32,
    max_spp: u32,
    model: ErrorModel,
) -> Step {
    let g = gain(relative_variance);
    let uniform_counts = g >= UNIFORM_ABOVE_GAIN;
    let q = relative_variance;
    let (lambda, planned, unreachable) = if uniform_counts {
        let (c, u) = uniform(q, taken, scale, min_spp, max_spp, model);
        (0.0, c, u)
    } else {
        let (lambda, unreachable) = match scale {
            Scale::RelMse(t) => match scale_for_rel_mse(q, taken, t, min_spp, max_spp, model) {
                Some(l) => (l, false),
                // Every pixel with variance at max_spp.
                None => (f64::MAX, true),
            },
            Scale::MeanSpp(n) => (
                scale_for_mean_spp(q, taken, n, min_spp, max_spp, model),
                false,
            ),
        };
        let c = allocate(q, lambda, taken, min_spp, max_spp, model);
        (lambda, c, unreachable)
    };
    let next: Vec<u32> = planned
        .iter()
        .zip(taken)
        .map(|(&n, &t)| n.min(t.max(1).saturating_mul(GROWTH)).max(t))
        .collect();
    Step {
        last: next == planned,
        predicted_rel_mse: predicted_rel_mse(q, &planned),
        planned,
        next,
        lambda,
        unreachable,
        gain: g,
        uniform: uniform_counts,
    }
}

/// The share w_i of pixel i's final samples that the final re-plan `step` (made when the pixels
/// had taken `taken`) read in deciding its count, for the pixels whose count follows that
/// reading: taken_i / next_i (1 for a pixel the re-plan stopped, which has no sample the decision
/// did not see). 0 where the count does not follow the pixel's reading: a uniform plan, or a
/// count at `max_spp` (a higher reading gives the same count).
pub fn read_shares(step: &Step, taken: &[u32], max_spp: u32) -> Vec<f64> {
    step.next
        .iter()
        .zip(taken)
        .map(|(&n, &t)| {
            if step.uniform || n >= max_spp || n == 0 {
                0.0
            } else {
                f64::from(t) / f64::from(n)
            }
        })
        .collect()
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
    fn counts_follow_sigma_over_mu_within_the_clamp_and_whole_batches() {
        let model = ErrorModel::Batches(4);
        // r = 0, 1, 2, 3, 100 at λ = 10: 0, 10, 20, 30, 1000 -> powers of two in [8, 64].
        let q = [0.0, 1.0, 4.0, 9.0, 10_000.0];
        assert_eq!(
            allocate(&q, 10.0, &[0; 5], 8, 64, model),
            vec![8, 8, 16, 32, 64]
        );
        // Powers of two that are no whole number of batches are rounded up to one (12 -> 16 ->
        // 18 with 6 batches, at most max spp).
        let six = ErrorModel::Batches(6);
        assert_eq!(
            allocate(&q, 10.0, &[0; 5], 12, 60, six),
            vec![12, 12, 18, 36, 60]
        );
        assert_eq!(
            allocate(&q, 10.0, &[0; 5], 8, 64, ErrorModel::Iid),
            vec![8, 10, 20, 30, 64]
        );
    }

    #[test]
    fn counts_are_the_nearest_power_of_two_of_lambda_r() {
        // n_i = 2^round(log2(λ √q_i)) in [min, max], against the closed form, over λ r from 0
        // to 3000 (q = 0 included) and batch counts that round powers of two up.
        let q: Vec<f64> = (0..3000).map(|i| (f64::from(i) * 0.37).powi(2)).collect();
        for (lambda, b, min, max) in [(1.0, 2, 16, 1024), (2.7, 4, 16, 1024), (0.3, 6, 12, 600)] {
            let counts = allocate(
                &q,
                lambda,
                &vec![0; q.len()],
                min,
                max,
                ErrorModel::Batches(b),
            );
            for (&qi, &n) in q.iter().zip(&counts) {
                let x = lambda * qi.sqrt();
                let p2 = if x >= 1.0 {
                    x.log2().round().exp2()
                } else {
                    1.0
                };
                let p2 = p2.clamp(f64::from(min), f64::from(max)) as u32;
                let want = p2.div_ceil(b).saturating_mul(b).min(max).max(min);
                assert_eq!(n, want, "λ r = {x}, batches {b}");
            }
        }
    }

    #[test]
    fn the_scale_for_a_target_meets_it_and_beats_equal_errors() {
        // Relative variances spread over two decades; no clamp in the way.
        let q: Vec<f64> = (0..1000)
            .map(|i| 0.01 * 100f64.powf(i as f64 / 999.0))
            .collect();
        let target = 1e-3;
        let (min, max) = (1, 1 << 20);
        let none = vec![0; q.len()];
        let lambda = scale_for_rel_mse(&q, &none, target, min, max, ErrorModel::Iid).unwrap();
        let counts = allocate(&q, lambda, &none, min, max, ErrorModel::Iid);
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
        let none = [0; 100];
        assert_eq!(scale_for_rel_mse(&q, &none, 1e-3, 2, 64, model), None);
        let mut q: Vec<f64> = (0..100).map(|i| f64::from(i + 1)).collect();
        q[0] = 0.0;
        for budget in [4.0, 10.0, 33.0] {
            let lambda = scale_for_mean_spp(&q, &none, budget, 2, 64, model);
            let counts = allocate(&q, lambda, &none, 2, 64, model);
            let mean = counts.iter().map(|&n| f64::from(n)).sum::<f64>() / 100.0;
            assert!(mean <= budget && mean > budget - 0.1, "{budget}: {mean}");
        }
        // A budget beyond max_spp everywhere gives max_spp where there is variance.
        let lambda = scale_for_mean_spp(&q, &none, 1000.0, 2, 64, model);
        assert_eq!(
            allocate(&q, lambda, &none, 2, 64, model)[1..],
            vec![64; 99][..]
        );
    }

    #[test]
    fn counts_already_taken_are_kept_and_count_in_the_prediction() {
        let model = ErrorModel::Batches(2);
        let q = [1.0, 1.0, 100.0];
        // λ = 8: 8, 8, 80 -> 8, 8, 64; the first pixel has already taken 32.
        assert_eq!(
            allocate(&q, 8.0, &[32, 4, 4], 4, 256, model),
            vec![32, 8, 64]
        );
        // The smallest λ for relMSE 1: with 32 samples taken by pixel 0 the others need fewer.
        let t = 1.0 / 3.0 * (1.0 / 32.0 + 1.0 / 8.0 + 100.0 / 64.0) + 1e-12;
        let taken = [32, 4, 4];
        let lambda = scale_for_rel_mse(&q, &taken, t, 4, 256, model).unwrap();
        let counts = allocate(&q, lambda, &taken, 4, 256, model);
        assert!(predicted_rel_mse(&q, &counts) <= t, "{counts:?}");
        assert_eq!(counts, vec![32, 8, 64]);
    }

    #[test]
    fn the_gain_is_that_of_cauchy_schwarz() {
        assert_eq!(gain(&[2.0; 10]), 1.0);
        assert_eq!(gain(&[0.0; 3]), 1.0);
        // r = 1 and 3: (1 + 3)² / (2 (1 + 9)) = 0.8.
        assert!((gain(&[1.0, 9.0]) - 0.8).abs() < 1e-12);
    }

    #[test]
    fn uniform_counts_meet_the_target_or_the_budget_in_whole_batches() {
        let model = ErrorModel::Batches(4);
        let q = vec![1.0; 10];
        // relMSE 1/N ≤ 0.03 needs N ≥ 33.3: 36 in batches of 4.
        let (c, out) = uniform(&q, &[16; 10], Scale::RelMse(0.03), 16, 256, model);
        assert_eq!((c, out), (vec![36; 10], false));
        let (c, out) = uniform(&q, &[16; 10], Scale::RelMse(1e-3), 16, 256, model);
        assert_eq!((c, out), (vec![256; 10], true));
        // A budget of 50 on average with one pixel at 128 already: 9 N + 128 ≤ 500 -> N = 40.
        let mut taken = vec![16; 10];
        taken[0] = 128;
        let (c, _) = uniform(&q, &taken, Scale::MeanSpp(50.0), 16, 256, model);
        assert_eq!(c[0], 128);
        assert_eq!(c[1..], vec![40; 9][..]);
    }

    #[test]
    fn the_share_read_is_taken_over_next_and_zero_where_the_count_ignores_it() {
        // The last re-plan's shares: stopped 1, grown taken / next, at the maximum or in a
        // uniform plan 0.
        let mut s = step(
            &[1.0, 4.0, 9.0],
            &[16, 16, 64],
            Scale::MeanSpp(40.0),
            16,
            64,
            ErrorModel::Batches(2),
        );
        s.uniform = false;
        s.next = vec![16, 64, 64];
        assert_eq!(read_shares(&s, &[16, 16, 64], 64), vec![1.0, 0.0, 0.0]);
        s.next = vec![16, 32, 64];
        assert_eq!(read_shares(&s, &[16, 16, 32], 128), vec![1.0, 0.5, 0.5]);
        s.uniform = true;
        assert_eq!(read_shares(&s, &[16, 16, 64], 128), vec![0.0; 3]);
    }

    #[test]
    fn a_step_grows_counts_by_at_most_the_growth_factor_and_then_is_the_last() {
        let model = ErrorModel::Batches(2);
        // r from 1 to 10: a spread that eq. (1) pays for (gain 0.63); counts 64..1024.
        let q: Vec<f64> = (0..100)
            .map(|i| 10f64.powf(f64::from(i) / 99.0).powi(2))
            .collect();
        let mut taken = vec![16; 100];
        let target = 0.05;
        let mut steps = 0;
        loop {
            let s = step(&q, &taken, Scale::RelMse(target), 16, 4096, model);
            assert!(!s.uniform && s.gain < UNIFORM_ABOVE_GAIN, "{}", s.gain);
            assert!(s.predicted_rel_mse <= target);
            for ((&n, &t), &p) in s.next.iter().zip(&taken).zip(&s.planned) {
                assert!(n >= t && n <= GROWTH * t && n <= p && n % 2 == 0);
            }
            steps += 1;
            if s.last {
                assert_eq!(s.next, s.planned);
                break;
            }
            assert!(s.next != taken);
            taken = s.next;
        }
        // 16 → 4096 in factors of GROWTH at most, the last pass included.
        let most = (4096f64 / 16.0).log(f64::from(GROWTH)).ceil() as u32;
        assert!((2..=most).contains(&steps), "{steps}");
        // Even noise: equal counts, in passes too (relMSE 1/N at most 0.0101 needs 100, more than
        // GROWTH × 16): 16 → min(100, GROWTH × taken) → ... → 100.
        let mut taken = vec![16; 100];
        loop {
            let s = step(&[1.0; 100], &taken, Scale::RelMse(0.0101), 16, 4096, model);
            assert!(
                s.uniform && s.planned == vec![100; 100],
                "{:?}",
                &s.planned[..3]
            );
            assert_eq!(s.next, vec![(GROWTH * taken[0]).min(100); 100]);
            assert_eq!(s.last, s.next == s.planned);
            if s.last {
                break;
            }
            taken = s.next;
        }
    }
}
