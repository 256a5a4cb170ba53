//! Pooled per-pixel estimates over a pixel's 3×3 neighbourhood: the per-sample relative
//! variance that the adaptive pass planner (`crate::render::plan`) reads, and the factors by
//! which the image's error estimate is corrected for the planner's having chosen each pixel's
//! count from that same reading (docs/sampling.md, "The image estimate under selection").

use super::variance::neighbourhood_median;
use super::ErrorModel;
use crate::metrics::REL_MSE_EPSILON;

/// Half-width of the pooling neighbourhood: 1 is 3×3 pixels.
const POOL_RADIUS: i64 = 1;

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
            for q in pool(w, h, x, y).filter_map(|j| per_sample[j]) {
                sum += q;
                k += 1;
            }
            if k > 0 {
                out[(y * w + x) as usize] = sum / f64::from(k);
            }
        }
    }
    out
}

/// The indices of pixel (x, y)'s pooling neighbourhood within the `w` × `h` image, the pixel
/// included, row by row.
fn pool(w: i64, h: i64, x: i64, y: i64) -> impl Iterator<Item = usize> {
    let ys = (y - POOL_RADIUS).max(0)..=(y + POOL_RADIUS).min(h - 1);
    let xs = (x - POOL_RADIUS).max(0)..=(x + POOL_RADIUS).min(w - 1);
    ys.flat_map(move |v| xs.clone().map(move |u| (v * w + u) as usize))
}

/// The factor by which the image estimate of a pixel reads low where its count was decided on
/// its own samples, on a model of the selection (docs/sampling.md, "The image estimate under
/// selection"). Pixel j's estimate is X_j σ_j² with X_j ~ χ²_ν_j / ν_j independent, and pixel
/// i's count is ∝ √P_i, P_i the mean of X_j over its pool of k pixels (eq. (1) on the pooled
/// reading); its error is σ_i² / n_i and its estimate X_i σ_i² / n_i, so measured over estimated
/// is E[P^−1/2] / E[X_i P^−1/2]. With equal ν_j and ν = Σ ν_j, ν_j X_j / 2 are Gamma(ν_j / 2) and
/// X_i is a Beta(ν_j / 2, (ν − ν_j) / 2) share of their sum S ~ Gamma(ν / 2), independent of it,
/// so the ratio is (ν / 2) E[S^−1/2] / E[S^1/2] = (ν / 2) Γ((ν − 1) / 2) / Γ((ν + 1) / 2) =
/// ν / (ν − 1): 9/8 for 2 error batches over 3×3 pixels, 27/26 for 4. Where the decision read
/// only a share w of the pixel's samples (`shares`, [`crate::render::plan::read_shares`]), the
/// final estimate is w X_read + (1 − w) X_unread for i.i.d. samples, the unread part
/// unselected, and the ratio is 1 / (w (ν − 1) / ν + 1 − w) = ν / (ν − w).
///
/// Returns ν / (ν − w_i) for every pixel (ν summed over the pool of
/// [`pooled_relative_variance`]: the pixels within the image that had an estimate in
/// `variances`, each with B − 1 degrees of freedom for B error batches, n − 1 for n i.i.d.
/// samples): 1 where w_i = 0 or the pixel had no estimate, and where ν ≤ w_i (no finite factor).
pub fn selection_factors(
    width: u32,
    height: u32,
    variances: &[Option<f64>],
    counts: &[u64],
    shares: &[f64],
    model: ErrorModel,
) -> Vec<f64> {
    let dof: Vec<f64> = variances
        .iter()
        .zip(counts)
        .map(|(v, &n)| match (v, model) {
            (None, _) => 0.0,
            (Some(_), ErrorModel::Iid) => n.saturating_sub(1) as f64,
            (Some(_), ErrorModel::Batches(b)) => f64::from(b.saturating_sub(1)),
        })
        .collect();
    let (w, h) = (i64::from(width), i64::from(height));
    let mut out = vec![1.0; dof.len()];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let share = shares[i].clamp(0.0, 1.0);
            if share == 0.0 || dof[i] == 0.0 {
                continue;
            }
            let nu: f64 = pool(w, h, x, y).map(|j| dof[j]).sum();
            if nu > share {
                out[i] = nu / (nu - share);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::plan::{read_shares, step, Scale};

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

    /// A standard normal draw (Box–Muller).
    fn normal(rng: &mut crate::sampling::Rng) -> f64 {
        let (u, v) = (1.0 - rng.next_f64(), rng.next_f64());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// Ratio of means Σa / Σc and its standard error (delta method) over paired draws.
    fn ratio_and_se(a: &[f64], c: &[f64]) -> (f64, f64) {
        let (sa, sc) = (a.iter().sum::<f64>(), c.iter().sum::<f64>());
        let r = sa / sc;
        let spread: f64 = a.iter().zip(c).map(|(a, c)| (a - r * c).powi(2)).sum();
        (r, spread.sqrt() / sc)
    }

    #[test]
    fn the_selection_factor_is_that_of_the_chi_square_model() {
        // Pools of k estimates X_j ~ χ²_{B−1} / (B − 1), P their mean: Monte Carlo of
        // E[P^−1/2] / E[X_1 P^−1/2] against ν / (ν − 1), ν = k (B − 1), within 4 standard errors
        // (and far enough from 1 that an uncorrected ratio of 1 would fail).
        let mut rng = crate::sampling::Rng::new(11, 0, 0);
        for (b, k) in [(2u32, 9usize), (4, 9), (2, 4)] {
            let (mut a, mut c) = (Vec::new(), Vec::new());
            for _ in 0..200_000 {
                let x: Vec<f64> = (0..k)
                    .map(|_| {
                        (0..b - 1).map(|_| normal(&mut rng).powi(2)).sum::<f64>() / f64::from(b - 1)
                    })
                    .collect();
                let p = x.iter().sum::<f64>() / k as f64;
                a.push(p.powf(-0.5));
                c.push(x[0] * p.powf(-0.5));
            }
            let (r, se) = ratio_and_se(&a, &c);
            let nu = (k as f64) * f64::from(b - 1);
            let want = nu / (nu - 1.0);
            assert!(
                (r - want).abs() < 4.0 * se,
                "B {b}, k {k}: {r} ± {se} vs {want}"
            );
            assert!(want - 1.0 > 8.0 * se, "B {b}, k {k}: too noisy ({se})");
            let f = selection_factors(
                k as u32,
                1,
                &vec![Some(1.0); k],
                &vec![16; k],
                &vec![1.0; k],
                ErrorModel::Batches(b),
            );
            // A 1-pixel-high image: only the pixel and its two neighbours pool.
            let nu3 = 3.0 * f64::from(b - 1);
            assert!((f[1] - nu3 / (nu3 - 1.0)).abs() < 1e-12, "{f:?}");
        }
    }

    #[test]
    fn selection_factors_follow_the_pools_and_the_share_read() {
        // 4×3 pixels, 2 batches (1 degree of freedom each); pixel 5 (x 1, y 1) has no estimate.
        let mut var = vec![Some(0.5); 12];
        var[5] = None;
        let mut shares = vec![1.0; 12];
        shares[6] = 0.0;
        shares[10] = 0.25;
        let f = selection_factors(4, 3, &var, &[8; 12], &shares, ErrorModel::Batches(2));
        // Corner 0: pool {0, 1, 4, 5}, 5 without an estimate: ν = 3, 3 / 2. Pixel 1: pool of 6
        // less pixel 5: ν = 5, 5 / 4. Pixel 10 (x 2, y 2): pool {5, 6, 7, 9, 10, 11}: ν = 5,
        // a quarter of its samples read: 5 / 4.75.
        assert!((f[0] - 1.5).abs() < 1e-12, "{f:?}");
        assert!((f[1] - 1.25).abs() < 1e-12, "{f:?}");
        assert!((f[10] - 5.0 / 4.75).abs() < 1e-12, "{f:?}");
        assert_eq!((f[5], f[6]), (1.0, 1.0));
        // i.i.d. samples: n − 1 degrees of freedom each; 9 × 15 in an inner pool.
        let f = selection_factors(3, 3, &[Some(1.0); 9], &[16; 9], &[1.0; 9], ErrorModel::Iid);
        assert!((f[4] - 135.0 / 134.0).abs() < 1e-12);
    }

    #[test]
    fn the_correction_reduces_the_selection_bias_of_a_synthetic_planned_film() {
        // A 48×48 film of gray value 1 whose pixels' samples are normal with σ rising
        // log-uniformly from 0.25 to 4 across the image, 2 error batches (sample s in batch
        // s mod 2), planned as the renderer plans: pilot of 16, re-plans by `step` until the last,
        // the selection factors read at the last re-plan. Over seeds, measured relMSE (of the
        // means against the true 1) over estimated, with standard errors from the seeds' spread.
        const SIDE: u32 = 48;
        const SEEDS: u64 = 32;
        let (min, max, model) = (16, 1024, ErrorModel::Batches(2));
        let p = (SIDE * SIDE) as usize;
        let sigma: Vec<f64> = (0..p)
            .map(|i| 0.25 * 16f64.powf((i % SIDE as usize) as f64 / f64::from(SIDE - 1)))
            .collect();
        let eps2 = (1.0 + REL_MSE_EPSILON).powi(2);
        let window = [0, 0, SIDE, SIDE];
        let (mut measured, mut uncorrected, mut corrected) = (vec![], vec![], vec![]);
        let mut stopped = vec![];
        for seed in 0..SEEDS {
            let mut rng = crate::sampling::Rng::new(seed, 0, 0);
            let mut batch = vec![[0.0f64; 2]; p];
            let mut add = |i: usize, from: u32, to: u32, batch: &mut Vec<[f64; 2]>| {
                for s in from..to {
                    batch[i][(s % 2) as usize] += 1.0 + sigma[i] * normal(&mut rng);
                }
            };
            for i in 0..p {
                add(i, 0, min, &mut batch);
            }
            let mut taken = vec![min; p];
            let read = |batch: &[[f64; 2]], taken: &[u32]| {
                let (gray, var): (Vec<_>, Vec<_>) = batch
                    .iter()
                    .zip(taken)
                    .map(|(m, &n)| {
                        let sum = m[0] + m[1];
                        let v = model.variance_of_mean(m, sum, u64::from(n));
                        (Some(sum / f64::from(n)), v)
                    })
                    .unzip();
                (gray, var)
            };
            let factors = loop {
                let (gray, var) = read(&batch, &taken);
                let counts: Vec<u64> = taken.iter().map(|&n| u64::from(n)).collect();
                let q = pooled_relative_variance(SIDE, SIDE, &gray, &var, &counts);
                let s = step(&q, &taken, Scale::RelMse(0.08f64.powi(2)), min, max, model);
                assert!(!s.uniform, "{}", s.gain);
                for (i, (&t, &n)) in taken.iter().zip(&s.next).enumerate() {
                    add(i, t, n, &mut batch);
                }
                let last = s.last || s.next == taken;
                let f = last.then(|| {
                    let shares = read_shares(&s, &taken, max);
                    // The stopped pixels alone, for the record (printed).
                    let stopped: Vec<f64> = shares
                        .iter()
                        .map(|&w| if w == 1.0 { 1.0 } else { 0.0 })
                        .collect();
                    (
                        selection_factors(SIDE, SIDE, &var, &counts, &shares, model),
                        selection_factors(SIDE, SIDE, &var, &counts, &stopped, model),
                    )
                });
                taken = s.next;
                if let Some(f) = f {
                    break f;
                }
            };
            let (factors, stopped_only) = factors;
            let (gray, var) = read(&batch, &taken);
            stopped.push(
                crate::film::variance::image_rel_mse(
                    SIDE,
                    window,
                    &gray,
                    &var,
                    Some(&stopped_only),
                )
                .unwrap(),
            );
            let m = gray
                .iter()
                .map(|g| (g.unwrap() - 1.0).powi(2) / eps2)
                .sum::<f64>()
                / p as f64;
            measured.push(m);
            uncorrected.push(
                crate::film::variance::image_rel_mse(SIDE, window, &gray, &var, None).unwrap(),
            );
            corrected.push(
                crate::film::variance::image_rel_mse(SIDE, window, &gray, &var, Some(&factors))
                    .unwrap(),
            );
        }
        let (ru, su) = ratio_and_se(&measured, &uncorrected);
        let (rc, sc) = ratio_and_se(&measured, &corrected);
        let (rs, ss) = ratio_and_se(&measured, &stopped);
        eprintln!("measured / estimated: uncorrected {ru:.4} ± {su:.4}, corrected {rc:.4} ± {sc:.4}, the stopped pixels alone corrected {rs:.4} ± {ss:.4}");
        // The uncorrected estimate reads low; the correction removes more than 3 standard errors
        // of that and meets the ±0.15 asked of the reported estimate. It does not remove all of
        // it (measured: 1.157 ± 0.014 uncorrected, 1.069 ± 0.013 corrected, 1.100 ± 0.013 with
        // the stopped pixels alone corrected): a stop is a threshold on the reading, which
        // selects harder than the model's count ∝ √P (docs/sampling.md).
        assert!(ru - 1.0 > 3.0 * su, "uncorrected {ru} ± {su}");
        assert!(
            (ru - 1.0) - (rc - 1.0).abs() > 3.0 * su.max(sc),
            "corrected {rc} ± {sc}, uncorrected {ru} ± {su}"
        );
        assert!((rc - 1.0).abs() <= 0.15, "corrected {rc} ± {sc}");
    }
}
