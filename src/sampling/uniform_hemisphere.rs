//! Uniform directions on the upper hemisphere, Dutré's Global Illumination Compendium eqs 34–35:
//!
//!     cos θ = u.x,  φ = 2π u.y,   ω = (sin θ cos φ, sin θ sin φ, cos θ),   p(ω) = 1/(2π)
//!
//! (the compendium writes cos θ = 1 − u.x; using u.x keeps the Fibonacci set's z = u.x exact).
//! Measure: solid angle on Ω+. Inverse: u = (z, φ/2π).

use std::f32::consts::{FRAC_1_PI, TAU};

use glam::{Vec2, Vec3};

use super::ONE_MINUS_EPSILON;

/// The direction with cos θ = u.x and φ = 2π u.y.
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    // sin θ from (1 − z)(1 + z): no cancellation near the pole.
    let r = ((1.0 - z) * (1.0 + z)).max(0.0).sqrt();
    let (sin_p, cos_p) = (TAU * u.y).sin_cos();
    Vec3::new(r * cos_p, r * sin_p, z)
}

/// The constant solid-angle density 1/(2π).
pub fn uniform_hemisphere_pdf() -> f32 {
    0.5 * FRAC_1_PI
}

/// Inverse of [`sample_uniform_hemisphere`] for a unit direction with z ≥ 0.
pub fn invert_uniform_hemisphere(w: Vec3) -> Vec2 {
    let mut phi = w.y.atan2(w.x);
    if phi < 0.0 {
        phi += TAU;
    }
    Vec2::new(w.z, (phi / TAU).min(ONE_MINUS_EPSILON))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2::SIGNIFICANCE;
    use crate::sampling::test_support::{assert_within_se, hemisphere_warp_chi2, mean_and_se};
    use crate::sampling::Rng;
    use proptest::prelude::*;

    #[test]
    fn invert_round_trips() {
        let mut rng = Rng::new(21, 0, 0);
        for _ in 0..10_000 {
            let u = rng.next_2d();
            if u.x > 1.0 - 1e-3 {
                continue; // φ is undefined at the pole
            }
            let v = invert_uniform_hemisphere(sample_uniform_hemisphere(u));
            let dy = (v.y - u.y).abs();
            assert!(
                (v.x - u.x).abs() < 1e-6 && dy.min(1.0 - dy) < 1e-5,
                "{u} → {v}"
            );
        }
    }

    #[test]
    fn measure_and_moments() {
        let mut rng = Rng::new(22, 0, 0);
        let ws: Vec<Vec3> = (0..200_000)
            .map(|_| sample_uniform_hemisphere(rng.next_2d()))
            .collect();
        let pi = std::f64::consts::PI;
        // 1/pdf is constant: only f32 rounding separates the estimate from 2π.
        let m = mean_and_se(ws.iter().map(|_| 1.0 / f64::from(uniform_hemisphere_pdf())));
        assert_within_se("∫ 1/pdf", m, 2.0 * pi, 1e-5);
        // ∫ cos θ dω = π and ∫ x² dω = 2π/3 through f/pdf.
        let inv_pdf = 2.0 * pi;
        let m = mean_and_se(ws.iter().map(|w| f64::from(w.z) * inv_pdf));
        assert_within_se("∫ cos", m, pi, 0.0);
        let m = mean_and_se(ws.iter().map(|w| f64::from(w.x * w.x) * inv_pdf));
        assert_within_se("∫ x²", m, 2.0 * pi / 3.0, 0.0);
    }

    #[test]
    fn chi_square_against_the_pdf() {
        let r = hemisphere_warp_chi2(
            sample_uniform_hemisphere,
            |_| uniform_hemisphere_pdf(),
            200_000,
            23,
        );
        assert!(r.p_value > SIGNIFICANCE, "{r:?}");
    }

    proptest! {
        #[test]
        fn stays_on_the_unit_upper_hemisphere(x in 0.0f32..1.0, y in 0.0f32..1.0) {
            let w = sample_uniform_hemisphere(Vec2::new(x, y));
            prop_assert!(w.is_finite() && w.z >= 0.0);
            prop_assert!((w.length() - 1.0).abs() < 1e-6);
        }
    }
}
