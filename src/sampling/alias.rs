//! Discrete sampling in O(1) by the alias method (Walker 1977), built in O(n) by Vose's method
//! (Vose 1991, "A Linear Algorithm for Generating Random Numbers with a Given Distribution"):
//!
//!     p_i = w_i / Σ w;  scaled q_i = n p_i;  each column i holds q_i of itself and 1 − q_i of
//!     alias_i;  sample: i = ⌊u n⌋, keep i if frac(u n) < q_i, else alias_i.
//!
//! Used for light selection by power. Measure: counting measure on the indices; `sample` returns
//! the index with its probability p_i. The table is built in f64 so that rounding cannot give a
//! zero-weight entry any probability.
//!
//! One u serves both choices (column and coin), so u's 24 bits are shared: for n columns the coin
//! keeps 24 − log2 n bits, ample for the light counts a scene has.

use thiserror::Error;

/// Why a weight list cannot form a distribution.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum AliasError {
    #[error("alias table needs at least one weight, got none")]
    Empty,
    #[error("alias table weight {index} is negative ({value})")]
    Negative { index: usize, value: f32 },
    #[error("alias table weight {index} is not finite ({value})")]
    NonFinite { index: usize, value: f32 },
    #[error("alias table weights are all zero: no index can be sampled")]
    AllZero,
    #[error("alias table of {0} weights: at most 2^32 - 1 (indices are 32-bit)")]
    TooMany(usize),
}

/// One column: probability of keeping the column's own index, and the index it defers to.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Column {
    keep: f64,
    alias: u32,
    /// 1 / keep and 1 / (1 − keep) (0 where that side is empty), for `sample_reuse`.
    rescale: [f64; 2],
}

impl Column {
    fn new(keep: f64, alias: u32) -> Column {
        let inverse = |x: f64| if x > 0.0 { 1.0 / x } else { 0.0 };
        Column {
            keep,
            alias,
            rescale: [inverse(keep), inverse(1.0 - keep)],
        }
    }
}

/// Walker's alias table over weights w_0 .. w_{n−1}.
#[derive(Clone, Debug, PartialEq)]
pub struct AliasTable {
    columns: Vec<Column>,
    pmf: Vec<f32>,
}

impl AliasTable {
    /// Builds the table; weights need not be normalized but must be finite, ≥ 0, not all 0.
    pub fn new(weights: &[f32]) -> Result<AliasTable, AliasError> {
        if weights.is_empty() {
            return Err(AliasError::Empty);
        }
        if u32::try_from(weights.len()).is_err() {
            return Err(AliasError::TooMany(weights.len()));
        }
        for (index, &value) in weights.iter().enumerate() {
            if !value.is_finite() {
                return Err(AliasError::NonFinite { index, value });
            }
            if value < 0.0 {
                return Err(AliasError::Negative { index, value });
            }
        }
        let sum: f64 = weights.iter().map(|&w| f64::from(w)).sum();
        if sum <= 0.0 {
            return Err(AliasError::AllZero);
        }
        let n = weights.len();
        let p: Vec<f64> = weights.iter().map(|&w| f64::from(w) / sum).collect();
        let mut q: Vec<f64> = p.iter().map(|&pi| pi * n as f64).collect();
        let mut columns = vec![Column::new(1.0, 0); n];
        let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| q[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            columns[s] = Column::new(q[s], l as u32);
            // l gives 1 − q_s of its mass to column s.
            q[l] -= 1.0 - q[s];
            if q[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // Leftovers hold q ≈ 1 up to rounding: they keep themselves, except that an entry of zero
        // weight must never be returned, so it defers to any positive entry.
        let positive = p.iter().position(|&pi| pi > 0.0).expect("sum > 0") as u32;
        for i in large.into_iter().chain(small) {
            columns[i] = if p[i] > 0.0 {
                Column::new(1.0, i as u32)
            } else {
                Column::new(0.0, positive)
            };
        }
        Ok(AliasTable {
            columns,
            pmf: p.iter().map(|&pi| pi as f32).collect(),
        })
    }

    /// The index for u ∈ [0, 1) and its probability.
    pub fn sample(&self, u: f32) -> (usize, f32) {
        let (i, coin) = self.column_of(u);
        let col = self.columns[i];
        let index = if coin < col.keep {
            i
        } else {
            col.alias as usize
        };
        (index, self.pmf[index])
    }

    /// [`AliasTable::sample`] that also returns u's unused part as a fresh uniform number: given
    /// the returned index, u' ∈ [0, 1) is uniform and monotone in u on each of the index's
    /// pieces, so a stratified u stays stratified in u' (sample reuse, as in Mitsuba's and pbrt-v3's
    /// light selection). u' keeps the 24 − log2 n bits of u that the choice did not use.
    pub fn sample_reuse(&self, u: f32) -> (usize, f32, f32) {
        let (i, coin) = self.column_of(u);
        let col = self.columns[i];
        // Multiplications by the column's precomputed reciprocals: a division's latency sits on
        // the path from u to the light point.
        let (index, rest) = if coin < col.keep {
            (i, coin * col.rescale[0])
        } else {
            (col.alias as usize, (coin - col.keep) * col.rescale[1])
        };
        let rest = (rest as f32).min(crate::sampling::ONE_MINUS_EPSILON);
        (index, self.pmf[index], rest)
    }

    /// The column u ∈ [0, 1) falls in and u's position in it, in [0, 1). Columns are indexed by
    /// u32 (as the aliases are): 32-bit conversions are single instructions, the 64-bit unsigned
    /// ones a sequence of them on x86-64.
    #[inline(always)]
    fn column_of(&self, u: f32) -> (usize, f64) {
        let n = self.columns.len() as u32;
        let x = f64::from(u) * f64::from(n);
        let i = (x as u32).min(n - 1);
        (i as usize, x - f64::from(i))
    }

    /// Probability of index i (0 outside the table).
    pub fn pmf(&self, i: usize) -> f32 {
        self.pmf.get(i).copied().unwrap_or(0.0)
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.columns.len()
    }

    /// Always false: construction rejects empty weight lists.
    pub fn is_empty(&self) -> bool {
        self.columns.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2::{chi2_test, SIGNIFICANCE};
    use crate::sampling::Rng;
    use proptest::prelude::*;

    #[test]
    fn rejects_bad_weights_with_clear_errors() {
        assert_eq!(AliasTable::new(&[]), Err(AliasError::Empty));
        assert_eq!(
            AliasTable::new(&[1.0, -2.0]),
            Err(AliasError::Negative {
                index: 1,
                value: -2.0
            })
        );
        assert!(matches!(
            AliasTable::new(&[f32::NAN]),
            Err(AliasError::NonFinite { index: 0, .. })
        ));
        assert!(matches!(
            AliasTable::new(&[1.0, f32::INFINITY]),
            Err(AliasError::NonFinite { index: 1, .. })
        ));
        assert_eq!(AliasTable::new(&[0.0, 0.0]), Err(AliasError::AllZero));
        let msg = AliasError::Negative {
            index: 3,
            value: -1.5,
        }
        .to_string();
        assert!(
            msg.contains('3') && msg.contains("-1.5") && msg.contains("negative"),
            "{msg}"
        );
    }

    #[test]
    fn frequencies_match_weights() {
        let weights = [1.0, 0.0, 3.0, 0.5, 10.0, 2.0, 0.01, 7.0, 0.0, 4.0];
        let table = AliasTable::new(&weights).unwrap();
        let sum: f32 = weights.iter().sum();
        const N: usize = 500_000;
        let mut counts = vec![0u64; weights.len()];
        let mut rng = Rng::new(81, 0, 0);
        for _ in 0..N {
            let (i, p) = table.sample(rng.next_f32());
            assert_eq!(p, table.pmf(i));
            counts[i] += 1;
        }
        for (i, &w) in weights.iter().enumerate() {
            assert!((table.pmf(i) - w / sum).abs() < 1e-6);
        }
        let r = chi2_test(&counts, &expected_counts(&weights, N));
        assert!(r.p_value > SIGNIFICANCE, "{r:?}");
    }

    /// Draws of each index expected in `n` samples of the table over `weights`.
    fn expected_counts(weights: &[f32], n: usize) -> Vec<f64> {
        let sum: f32 = weights.iter().sum();
        weights
            .iter()
            .map(|&w| n as f64 * f64::from(w / sum))
            .collect()
    }

    #[test]
    fn reused_numbers_are_uniform_given_the_index() {
        // sample_reuse picks with the pmf, and the part of u it returns is uniform on [0, 1)
        // whatever index was picked: 16 bins per index against a chi-square test.
        let weights = [1.0, 0.0, 3.0, 0.5, 10.0, 2.0, 7.0];
        let table = AliasTable::new(&weights).unwrap();
        const N: usize = 400_000;
        const BINS: usize = 16;
        let mut counts = vec![0u64; weights.len()];
        let mut bins = vec![vec![0u64; BINS]; weights.len()];
        let mut rng = Rng::new(82, 0, 0);
        for _ in 0..N {
            let (i, p, rest) = table.sample_reuse(rng.next_f32());
            assert_eq!(p, table.pmf(i));
            assert!((0.0..1.0).contains(&rest), "{rest}");
            counts[i] += 1;
            bins[i][(rest * BINS as f32) as usize] += 1;
        }
        let r = chi2_test(&counts, &expected_counts(&weights, N));
        assert!(r.p_value > SIGNIFICANCE, "{r:?}");
        for (i, b) in bins.iter().enumerate().filter(|(i, _)| counts[*i] > 0) {
            let flat = vec![counts[i] as f64 / BINS as f64; BINS];
            let r = chi2_test(b, &flat);
            assert!(r.p_value > SIGNIFICANCE, "index {i}: {r:?}");
        }
    }

    #[test]
    fn zero_weights_are_never_sampled() {
        // Sweep u over every f32 step of a fine grid, including the top of [0, 1).
        let table = AliasTable::new(&[0.0, 1.0, 0.0, 2.0, 0.0]).unwrap();
        for k in 0..100_000u32 {
            let u = k as f32 / 100_000.0;
            let (i, p) = table.sample(u);
            assert!(i == 1 || i == 3, "u = {u} gave {i}");
            assert!(p > 0.0);
        }
        assert_eq!(table.sample(crate::sampling::ONE_MINUS_EPSILON).0, 3);
        assert_eq!(table.pmf(99), 0.0);
        assert_eq!(table.len(), 5);
    }

    proptest! {
        #[test]
        fn table_reproduces_the_pmf_exactly(weights in prop::collection::vec(0.0f32..100.0, 1..40)) {
            prop_assume!(weights.iter().any(|&w| w > 0.0));
            let table = AliasTable::new(&weights).unwrap();
            // The total probability of each index over all columns equals its pmf.
            let n = table.len() as f64;
            let mut mass = vec![0.0f64; table.len()];
            for (i, col) in table.columns.iter().enumerate() {
                mass[i] += col.keep / n;
                mass[col.alias as usize] += (1.0 - col.keep) / n;
            }
            for (i, m) in mass.iter().enumerate() {
                prop_assert!((m - f64::from(table.pmf(i))).abs() < 1e-6, "{i}: {m} vs {}", table.pmf(i));
                if weights[i] == 0.0 {
                    prop_assert_eq!(*m, 0.0);
                }
            }
        }
    }
}
