//! Pearson's chi-square goodness-of-fit test, for checking that a sampling routine produces the
//! distribution its pdf claims (the approach of pbrt's `ChiSquareTest`, Pharr, Jakob & Humphreys).
//!
//! Statistic: X² = Σ_i (O_i − E_i)² / E_i over bins with observed counts O_i and expected counts
//! E_i; under the null hypothesis it follows a χ² distribution with k − 1 degrees of freedom. Bins
//! whose expected count is below [`MIN_EXPECTED`] are pooled first (the usual validity rule for the
//! χ² approximation). The p-value is the regularized upper incomplete gamma function
//! Q(ν/2, X²/2), computed here by its power series or its continued fraction (Press et al.,
//! Numerical Recipes, §6.2), with ln Γ from Lanczos' approximation (g = 7, 9 terms).
//!
//! Tests use a fixed seed and [`SIGNIFICANCE`]: they are deterministic, and a correct sampler
//! fails a given test with probability 1e-3 over the choice of seed.

/// Bins expecting fewer samples than this are pooled: below ~5 the χ² approximation breaks down.
pub const MIN_EXPECTED: f64 = 5.0;
/// Significance level for the sampling tests: rejects a correct sampler once in a thousand seeds.
pub const SIGNIFICANCE: f64 = 1e-3;
/// Relative accuracy at which the series and continued fraction stop.
const GAMMA_EPS: f64 = 1e-15;
/// Iteration cap for both expansions; both converge in O(√a) terms for the sizes tests use.
const GAMMA_MAX_ITER: usize = 100_000;
/// Guard against division by zero in Lentz's method.
const LENTZ_TINY: f64 = 1e-300;

/// The outcome of [`chi2_test`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chi2Result {
    /// Pearson's X² over the pooled bins.
    pub statistic: f64,
    /// Degrees of freedom: pooled bin count − 1.
    pub dof: usize,
    /// P(χ²_dof ≥ statistic); 0 when a sample fell into a bin that expects none.
    pub p_value: f64,
}

/// Chi-square test of `observed` counts against `expected` counts (same length, same total).
/// Panics if the lengths differ. A bin with expected count 0 but observed count > 0 gives p = 0.
pub fn chi2_test(observed: &[u64], expected: &[f64]) -> Chi2Result {
    assert_eq!(
        observed.len(),
        expected.len(),
        "observed and expected bin counts differ in length"
    );
    let mut bins: Vec<(f64, f64)> = Vec::with_capacity(observed.len());
    let mut pool = (0.0, 0.0);
    for (&o, &e) in observed.iter().zip(expected) {
        let o = o as f64;
        if e <= 0.0 && o > 0.0 {
            return Chi2Result {
                statistic: f64::INFINITY,
                dof: 0,
                p_value: 0.0,
            };
        }
        if e < MIN_EXPECTED {
            pool.0 += o;
            pool.1 += e;
        } else {
            bins.push((o, e));
        }
    }
    if pool.1 > 0.0 {
        if pool.1 >= MIN_EXPECTED || bins.is_empty() {
            bins.push(pool);
        } else {
            // Still too small: merge it into the smallest regular bin.
            let smallest = bins
                .iter_mut()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("bins is not empty");
            smallest.0 += pool.0;
            smallest.1 += pool.1;
        }
    }
    let statistic: f64 = bins.iter().map(|&(o, e)| (o - e) * (o - e) / e).sum();
    let dof = bins.len().saturating_sub(1);
    let p_value = if dof == 0 {
        1.0
    } else {
        chi2_survival(statistic, dof as f64)
    };
    Chi2Result {
        statistic,
        dof,
        p_value,
    }
}

/// P(χ²_ν ≥ x) = Q(ν/2, x/2).
pub fn chi2_survival(x: f64, dof: f64) -> f64 {
    regularized_gamma_q(0.5 * dof, 0.5 * x)
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9; relative error ~1e-15), with reflection below 1/2.
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const COEFFS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = COEFFS[0];
    for (i, c) in COEFFS.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularized upper incomplete gamma Q(a, x) = Γ(a, x) / Γ(a), for a > 0, x ≥ 0.
pub fn regularized_gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    if !x.is_finite() {
        return 0.0;
    }
    let log_prefactor = -x + a * x.ln() - ln_gamma(a);
    if x < a + 1.0 {
        // Series for P(a, x): Σ x^n / (a (a+1) ... (a+n)).
        let mut ap = a;
        let mut del = 1.0 / a;
        let mut sum = del;
        for _ in 0..GAMMA_MAX_ITER {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * GAMMA_EPS {
                break;
            }
        }
        (1.0 - sum * log_prefactor.exp()).max(0.0)
    } else {
        // Continued fraction for Q(a, x), evaluated by the modified Lentz method.
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / LENTZ_TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..GAMMA_MAX_ITER {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < LENTZ_TINY {
                d = LENTZ_TINY;
            }
            c = b + an / c;
            if c.abs() < LENTZ_TINY {
                c = LENTZ_TINY;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < GAMMA_EPS {
                break;
            }
        }
        (h * log_prefactor.exp()).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_known_values() {
        let pi = std::f64::consts::PI;
        assert!(ln_gamma(1.0).abs() < 1e-13);
        assert!(ln_gamma(2.0).abs() < 1e-13);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        assert!((ln_gamma(0.5) - pi.sqrt().ln()).abs() < 1e-13);
        assert!((ln_gamma(0.1) - 9.513_507_698_668_732f64.ln()).abs() < 1e-12);
        // ln(100!) = ln Γ(101) = 363.739375555563...
        assert!((ln_gamma(101.0) - 363.739_375_555_563_5).abs() < 1e-9);
    }

    #[test]
    fn survival_matches_closed_forms() {
        // ν = 2: P(χ² ≥ x) = exp(−x/2) exactly; covers the series (x < 2) and the fraction.
        for x in [0.1, 1.0, 1.9, 2.5, 10.0, 60.0] {
            let exact = (-0.5f64 * x).exp();
            assert!(
                (chi2_survival(x, 2.0) - exact).abs() < 1e-12 * exact.max(1e-3),
                "x = {x}"
            );
        }
        // ν = 1: the 5% and 0.1% critical values from standard tables.
        assert!((chi2_survival(3.841_458_820_694_124, 1.0) - 0.05).abs() < 1e-9);
        assert!((chi2_survival(10.827_566_170_662_733, 1.0) - 0.001).abs() < 1e-9);
        // ν = 100: the median is 99.3341 (tables); the density there is ~0.028, hence 1e-4.
        assert!((chi2_survival(99.3341, 100.0) - 0.5).abs() < 1e-4);
    }

    #[test]
    fn perfect_fit_passes_and_gross_misfit_fails() {
        let expected = vec![100.0; 10];
        let good: Vec<u64> = vec![100; 10];
        assert!(chi2_test(&good, &expected).p_value > 0.99);
        let bad: Vec<u64> = vec![150, 50, 100, 100, 100, 100, 100, 100, 100, 100];
        assert!(chi2_test(&bad, &expected).p_value < SIGNIFICANCE);
    }

    #[test]
    fn small_bins_are_pooled_and_impossible_samples_fail() {
        let expected = [1.0, 2.0, 1.0, 50.0, 50.0];
        let r = chi2_test(&[1, 2, 1, 50, 50], &expected);
        // The three small bins pool into one expecting 4 < 5, which merges into a regular bin.
        assert_eq!(r.dof, 1);
        assert_eq!(chi2_test(&[1, 0, 99], &[0.0, 50.0, 50.0]).p_value, 0.0);
    }
}
