//! Multiple importance sampling weights (Veach 1997, thesis ch. 9; Veach & Guibas 1995).
//! Power heuristic with β = 2, eq 9.13:
//!
//!     w_f = (n_f p_f)² / ((n_f p_f)² + (n_g p_g)²)
//!
//! for a sample drawn from f's strategy (n_f samples with density p_f) that g's strategy
//! (n_g samples, density p_g) could also have produced. Densities must be in the same measure.
//!
//! Robustness: computed as 1 / (1 + r²) with r the smaller-over-larger ratio, so squares never
//! overflow or underflow to 0/0. Special cases, all NaN-free:
//! - both n_f p_f and n_g p_g zero → 0 (f could not have produced the sample: its contribution
//!   is zero anyway, and returning 0 keeps f/p from becoming 0/0 · w);
//! - one of them +∞ → 1 for the infinite one, 0 for the other (a delta-like strategy wins);
//! - both +∞ → ½ (symmetric);
//! - a NaN or negative argument → 0 (invalid samples contribute nothing).

/// Veach's power heuristic (β = 2): the weight for a sample from strategy f.
pub fn power_heuristic(nf: f32, f_pdf: f32, ng: f32, g_pdf: f32) -> f32 {
    let f = nf * f_pdf;
    let g = ng * g_pdf;
    if !valid(f, g) {
        return 0.0;
    }
    if f == f32::INFINITY {
        return if g == f32::INFINITY { 0.5 } else { 1.0 };
    }
    if f >= g {
        let r = g / f;
        1.0 / (1.0 + r * r)
    } else {
        let r = f / g;
        let r2 = r * r;
        r2 / (1.0 + r2)
    }
}

/// Whether f can carry weight: f > 0 and g ≥ 0, neither NaN.
fn valid(f: f32, g: f32) -> bool {
    f > 0.0 && g >= 0.0
}

/// Veach's balance heuristic, eq 9.10: n_f p_f / (n_f p_f + n_g p_g), with the same special cases.
pub fn balance_heuristic(nf: f32, f_pdf: f32, ng: f32, g_pdf: f32) -> f32 {
    let f = nf * f_pdf;
    let g = ng * g_pdf;
    if !valid(f, g) {
        return 0.0;
    }
    if f == f32::INFINITY {
        return if g == f32::INFINITY { 0.5 } else { 1.0 };
    }
    if f >= g {
        1.0 / (1.0 + g / f)
    } else {
        let r = f / g;
        r / (1.0 + r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn closed_form_values() {
        assert_eq!(power_heuristic(1.0, 1.0, 1.0, 1.0), 0.5);
        assert!((power_heuristic(1.0, 3.0, 1.0, 1.0) - 0.9).abs() < 1e-7);
        assert!((power_heuristic(2.0, 1.0, 1.0, 4.0) - 0.2).abs() < 1e-7);
        assert!((balance_heuristic(1.0, 3.0, 1.0, 1.0) - 0.75).abs() < 1e-7);
    }

    #[test]
    fn special_cases() {
        assert_eq!(power_heuristic(1.0, 0.0, 1.0, 0.0), 0.0);
        assert_eq!(power_heuristic(1.0, 0.0, 1.0, 5.0), 0.0);
        assert_eq!(power_heuristic(1.0, 5.0, 1.0, 0.0), 1.0);
        assert_eq!(power_heuristic(1.0, f32::INFINITY, 1.0, 5.0), 1.0);
        assert_eq!(power_heuristic(1.0, 5.0, 1.0, f32::INFINITY), 0.0);
        assert_eq!(power_heuristic(1.0, f32::INFINITY, 1.0, f32::INFINITY), 0.5);
        assert_eq!(power_heuristic(1.0, f32::NAN, 1.0, 1.0), 0.0);
        assert_eq!(power_heuristic(1.0, 1.0, 1.0, f32::NAN), 0.0);
        // Squares of these overflow f32, the ratio form does not.
        assert!((power_heuristic(1.0, 1e30, 1.0, 3e30) - 0.1).abs() < 1e-6);
        assert!((power_heuristic(1.0, 1e-30, 1.0, 3e-30) - 0.1).abs() < 1e-6);
    }

    proptest! {
        #[test]
        fn weights_are_in_unit_interval_and_complementary(
            f in prop_oneof![Just(0.0f32), Just(f32::INFINITY), Just(f32::MAX), Just(1e-45f32), 0.0f32..1e30],
            g in prop_oneof![Just(0.0f32), Just(f32::INFINITY), Just(f32::MAX), Just(1e-45f32), 0.0f32..1e30],
        ) {
            let wf = power_heuristic(1.0, f, 1.0, g);
            let wg = power_heuristic(1.0, g, 1.0, f);
            prop_assert!((0.0..=1.0).contains(&wf) && (0.0..=1.0).contains(&wg));
            if f > 0.0 || g > 0.0 {
                prop_assert!((wf + wg - 1.0).abs() < 1e-6, "{} + {}", wf, wg);
            }
            let bf = balance_heuristic(1.0, f, 1.0, g);
            prop_assert!((0.0..=1.0).contains(&bf));
        }
    }
}
