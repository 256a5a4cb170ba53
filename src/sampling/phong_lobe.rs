//! The normalized modified-Phong lobe of Lafortune & Willems 1994 ("Using the Modified Phong
//! Reflectance Model for Physically Based Rendering"), sampled around its axis (local +z; rotate
//! with a [`Frame`](super::Frame) about the mirror direction):
//!
//!     p(ω) = (n + 1)/(2π) cos^n α   (solid angle, cos α > 0),
//!     CDF in cos α: cos^{n+1} α,  so  cos α = u.x^{1/(n+1)},  φ = 2π u.y.
//!
//! (The BRDF's own normalization is (n + 2)/(2π) because it also carries the cos θ of the
//! rendering equation; the sampling density has n + 1.) n = 0 is the uniform hemisphere.
//! Inverse: u = (cos^{n+1} α, φ/2π).

use std::f32::consts::{FRAC_1_PI, TAU};

use glam::{Vec2, Vec3};

use super::ONE_MINUS_EPSILON;

/// A direction about +z with density (n + 1)/(2π) cos^n α; `exponent` = n ≥ 0.
pub fn sample_phong_lobe(u: Vec2, exponent: f32) -> Vec3 {
    let inv = 1.0 / (exponent + 1.0);
    let cos_a = u.x.powf(inv);
    // 1 − cos α = −expm1(ln(u.x)/(n+1)) keeps sin α accurate for sharp lobes, where cos α ≈ 1.
    let one_minus_cos = -(u.x.ln() * inv).exp_m1();
    let sin_a = (one_minus_cos * (1.0 + cos_a)).max(0.0).sqrt();
    let (sin_p, cos_p) = (TAU * u.y).sin_cos();
    Vec3::new(sin_a * cos_p, sin_a * sin_p, cos_a)
}

/// The solid-angle density (n + 1)/(2π) cos^n α, 0 for cos α ≤ 0.
pub fn phong_lobe_pdf(cos_alpha: f32, exponent: f32) -> f32 {
    if cos_alpha > 0.0 {
        (exponent + 1.0) * 0.5 * FRAC_1_PI * cos_alpha.powf(exponent)
    } else {
        0.0
    }
}

/// Inverse of [`sample_phong_lobe`] for a unit direction about the axis.
pub fn invert_phong_lobe(w: Vec3, exponent: f32) -> Vec2 {
    let mut phi = w.y.atan2(w.x);
    if phi < 0.0 {
        phi += TAU;
    }
    Vec2::new(
        w.z.max(0.0).powf(exponent + 1.0),
        (phi / TAU).min(ONE_MINUS_EPSILON),
    )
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
        let mut rng = Rng::new(51, 0, 0);
        for n in [0.0, 1.0, 10.0, 100.0] {
            for _ in 0..5_000 {
                let u = rng.next_2d();
                if u.x > 1.0 - 1e-3 {
                    continue; // φ is undefined on the axis
                }
                let v = invert_phong_lobe(sample_phong_lobe(u, n), n);
                let dy = (v.y - u.y).abs();
                assert!(
                    (v.x - u.x).abs() < 1e-4 && dy.min(1.0 - dy) < 1e-4,
                    "n {n}: {u} → {v}"
                );
            }
        }
    }

    #[test]
    fn measure_and_moments() {
        let pi = std::f64::consts::PI;
        let mut rng = Rng::new(52, 0, 0);
        for n in [1.0f32, 4.0, 30.0] {
            let ws: Vec<Vec3> = (0..200_000)
                .map(|_| sample_phong_lobe(rng.next_2d(), n))
                .collect();
            // E[cos^k α] = (n + 1)/(n + 1 + k).
            let nf = f64::from(n);
            for k in [1, 2, 5] {
                let m = mean_and_se(ws.iter().map(|w| f64::from(w.z).powi(k)));
                assert_within_se("E[cos^k]", m, (nf + 1.0) / (nf + 1.0 + f64::from(k)), 0.0);
            }
            // ∫ 1/pdf over a cap cos α > c has measure 2π(1 − c); the cap keeps 1/pdf bounded
            // (it diverges at the horizon), and c is chosen so the cap holds most of the lobe.
            let c = 0.5f64.powf(1.0 / (nf + 1.0)); // half the lobe's probability lies above c
            let m = mean_and_se(ws.iter().map(|w| {
                if f64::from(w.z) > c {
                    1.0 / f64::from(phong_lobe_pdf(w.z, n))
                } else {
                    0.0
                }
            }));
            assert_within_se("∫_cap 1/pdf", m, 2.0 * pi * (1.0 - c), 0.0);
        }
    }

    #[test]
    fn chi_square_against_the_pdf() {
        for (n, seed) in [(0.0, 53), (1.0, 54), (10.0, 55), (50.0, 56)] {
            let r = hemisphere_warp_chi2(
                |u| sample_phong_lobe(u, n),
                |w| phong_lobe_pdf(w.z, n),
                200_000,
                seed,
            );
            assert!(r.p_value > SIGNIFICANCE, "n = {n}: {r:?}");
        }
    }

    proptest! {
        #[test]
        fn stays_on_the_upper_hemisphere_with_positive_pdf(
            x in 0.0f32..1.0, y in 0.0f32..1.0, n in 0.0f32..10_000.0
        ) {
            let w = sample_phong_lobe(Vec2::new(x, y), n);
            prop_assert!(w.is_finite() && w.z >= 0.0 && (w.length() - 1.0).abs() < 1e-5);
            let pdf = phong_lobe_pdf(w.z, n);
            // cos^n α ≈ u.x^{n/(n+1)}: positive unless u.x itself is (nearly) zero.
            prop_assert!(pdf.is_finite() && (pdf > 0.0 || x < 1e-30));
        }
    }
}
