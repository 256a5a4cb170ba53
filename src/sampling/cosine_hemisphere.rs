//! Cosine-weighted directions on the upper hemisphere by Malley's method: a uniform point on the
//! unit disk (here the concentric map of Shirley & Chiu 1997) lifted vertically onto the
//! hemisphere, ω = (x, y, √(1 − x² − y²)). The projection's Jacobian is cos θ, so
//!
//!     p(ω) = cos θ / π   with respect to solid angle on Ω+
//!
//! (Pharr, Jakob & Humphreys, PBR 4th ed. §A.5.3). Importance-samples the cosine of the
//! rendering equation: for a Lambertian BRDF, f cos θ / p = albedo exactly. Inverse: the disk
//! inverse of (x, y).

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};

use super::{invert_concentric_disk, sample_concentric_disk};

/// A cosine-distributed direction about +z.
#[inline(always)]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = sample_concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// The solid-angle density cos θ / π (0 for cos θ ≤ 0).
#[inline(always)]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    if cos_theta > 0.0 {
        cos_theta * FRAC_1_PI
    } else {
        0.0
    }
}

/// Inverse of [`sample_cosine_hemisphere`] for a unit direction with z ≥ 0.
pub fn invert_cosine_hemisphere(w: Vec3) -> Vec2 {
    invert_concentric_disk(Vec2::new(w.x, w.y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2::SIGNIFICANCE;
    use crate::sampling::test_support::{assert_within_se, hemisphere_warp_chi2, mean_and_se};
    use crate::sampling::Rng;
    use proptest::prelude::*;

    /// Cap cos θ > CAP_COS for the measure test: 1/pdf = π/cos θ has infinite variance over the
    /// whole hemisphere (E[1/pdf²] = π ∫ dω / cos θ diverges), so the test integrates 1/pdf over
    /// the cap, whose measure is 2π(1 − CAP_COS), with 1/pdf bounded by π/CAP_COS.
    const CAP_COS: f64 = 0.05;

    #[test]
    fn invert_round_trips() {
        let mut rng = Rng::new(41, 0, 0);
        for _ in 0..10_000 {
            let u = rng.next_2d();
            let v = invert_cosine_hemisphere(sample_cosine_hemisphere(u));
            assert!((v - u).abs().max_element() < 2e-5, "{u} → {v}");
        }
    }

    #[test]
    fn measure_and_moments() {
        let mut rng = Rng::new(42, 0, 0);
        let ws: Vec<Vec3> = (0..200_000)
            .map(|_| sample_cosine_hemisphere(rng.next_2d()))
            .collect();
        let pi = std::f64::consts::PI;
        let inv_pdf = |w: &Vec3| 1.0 / f64::from(cosine_hemisphere_pdf(w.z));
        let m = mean_and_se(ws.iter().map(|w| {
            if f64::from(w.z) > CAP_COS {
                inv_pdf(w)
            } else {
                0.0
            }
        }));
        assert_within_se("∫_cap 1/pdf", m, 2.0 * pi * (1.0 - CAP_COS), 0.0);
        // ∫ cos² θ dω = 2π/3 and ∫ cos θ x² dω = π/4, through f/pdf.
        let m = mean_and_se(ws.iter().map(|w| f64::from(w.z * w.z) * inv_pdf(w)));
        assert_within_se("∫ cos²", m, 2.0 * pi / 3.0, 0.0);
        let m = mean_and_se(ws.iter().map(|w| f64::from(w.z * w.x * w.x) * inv_pdf(w)));
        assert_within_se("∫ cos x²", m, pi / 4.0, 0.0);
    }

    #[test]
    fn chi_square_against_the_pdf() {
        let r = hemisphere_warp_chi2(
            sample_cosine_hemisphere,
            |w| cosine_hemisphere_pdf(w.z),
            200_000,
            43,
        );
        assert!(r.p_value > SIGNIFICANCE, "{r:?}");
    }

    #[test]
    fn chi_square_rejects_a_wrong_pdf() {
        // The test must be able to fail: the cosine warp is not uniform.
        let r = hemisphere_warp_chi2(
            sample_cosine_hemisphere,
            |_| crate::sampling::uniform_hemisphere_pdf(),
            200_000,
            44,
        );
        assert!(r.p_value < SIGNIFICANCE, "{r:?}");
    }

    proptest! {
        #[test]
        fn stays_on_the_upper_hemisphere_with_positive_pdf(x in 0.0f32..1.0, y in 0.0f32..1.0) {
            let w = sample_cosine_hemisphere(Vec2::new(x, y));
            prop_assert!(w.is_finite() && w.z >= 0.0 && (w.length() - 1.0).abs() < 1e-5);
            let pdf = cosine_hemisphere_pdf(w.z);
            prop_assert!(pdf.is_finite() && (pdf > 0.0 || w.z == 0.0));
        }
    }
}
