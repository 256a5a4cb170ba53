//! The lecture's first estimator: a regular (θ, φ) grid over the hemisphere with the rectangle
//! (midpoint) rule,
//!
//!     ∫_{Ω+} f(ω) dω = ∫_0^{π/2} ∫_0^{2π} f(θ, φ) sin θ dφ dθ ≈ Σ_cells f(θ_c, φ_c) sin θ_c Δθ Δφ.
//!
//! Split as a point set and a warp. The point set [`theta_phi_grid`] yields the cell centres in
//! [0, 1)²; the warp [`sample_spherical_coords`] maps u to θ = u.x π/2, φ = 2π u.y, whose density
//! with respect to solid angle is p(ω) = 1 / (π² sin θ) (u-space has density 1 and dθ dφ = π² du,
//! dω = sin θ dθ dφ). Then Σ f/p / N = Σ f sin θ π² / N = Σ f sin θ Δθ Δφ: the rectangle rule is
//! exactly the Monte Carlo estimator fed with grid points. Cells are not equal-area (they shrink as
//! sin θ towards the pole), which is what motivates the Fibonacci set. Measure: solid angle.

use std::f32::consts::{FRAC_PI_2, PI, TAU};

use glam::{Vec2, Vec3};

/// Cell centres ((i + ½)/n_θ, (j + ½)/n_φ) of an n_θ × n_φ grid on [0, 1)², θ index outer.
pub fn theta_phi_grid(n_theta: u32, n_phi: u32) -> impl Iterator<Item = Vec2> {
    (0..n_theta).flat_map(move |i| {
        (0..n_phi).map(move |j| {
            Vec2::new(
                ((f64::from(i) + 0.5) / f64::from(n_theta)) as f32,
                ((f64::from(j) + 0.5) / f64::from(n_phi)) as f32,
            )
        })
    })
}

/// Grid dimensions (n_θ, n_φ) with n_θ n_φ ≈ n and n_φ ≈ 4 n_θ.
///
/// Why 4: a cell spans Δθ = (π/2)/n_θ along the meridian and sin θ Δφ = sin θ (2π/n_φ) along the
/// parallel; at the equator, where cells are largest, they are square when 2π/n_φ = π/(2 n_θ), i.e.
/// n_φ = 4 n_θ. Returns (0, 0) for n = 0; otherwise both are at least 1.
pub fn grid_dims(n: u32) -> (u32, u32) {
    if n == 0 {
        return (0, 0);
    }
    let n_theta = ((f64::from(n) / 4.0).sqrt().round() as u32).max(1);
    let n_phi = ((f64::from(n) / f64::from(n_theta)).round() as u32).max(1);
    (n_theta, n_phi)
}

/// θ = u.x π/2, φ = 2π u.y; the direction (sin θ cos φ, sin θ sin φ, cos θ) in the local frame.
pub fn sample_spherical_coords(u: Vec2) -> Vec3 {
    let theta = u.x * FRAC_PI_2;
    let phi = TAU * u.y;
    let (sin_t, cos_t) = theta.sin_cos();
    let (sin_p, cos_p) = phi.sin_cos();
    Vec3::new(sin_t * cos_p, sin_t * sin_p, cos_t)
}

/// Solid-angle density of [`sample_spherical_coords`]: 1 / (π² sin θ) on the upper hemisphere
/// (+∞ at the pole, where the warp collapses a whole row of u onto one direction), 0 below it.
pub fn spherical_coords_pdf(w: Vec3) -> f32 {
    if w.z < 0.0 {
        return 0.0;
    }
    let sin_theta = w.x.hypot(w.y);
    1.0 / (PI * PI * sin_theta)
}

/// Inverse of [`sample_spherical_coords`]: u = (θ / (π/2), φ / 2π) with φ in [0, 2π).
pub fn invert_spherical_coords(w: Vec3) -> Vec2 {
    let theta = w.x.hypot(w.y).atan2(w.z);
    let mut phi = w.y.atan2(w.x);
    if phi < 0.0 {
        phi += TAU;
    }
    Vec2::new(theta / FRAC_PI_2, (phi / TAU).min(super::ONE_MINUS_EPSILON))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2::SIGNIFICANCE;
    use crate::sampling::test_support::{assert_within_se, hemisphere_warp_chi2, mean_and_se};
    use crate::sampling::Rng;

    /// Rectangle rule Σ f/pdf / N over the grid, in f64.
    fn grid_estimate(n_theta: u32, n_phi: u32, f: impl Fn(Vec3) -> f64) -> f64 {
        let n = f64::from(n_theta * n_phi);
        theta_phi_grid(n_theta, n_phi)
            .map(|u| {
                let w = sample_spherical_coords(u);
                f(w) / f64::from(spherical_coords_pdf(w))
            })
            .sum::<f64>()
            / n
    }

    #[test]
    fn grid_points_are_cell_centres_in_the_unit_square() {
        let pts: Vec<Vec2> = theta_phi_grid(3, 5).collect();
        assert_eq!(pts.len(), 15);
        assert_eq!(pts[0], Vec2::new(1.0 / 6.0, 0.1));
        assert_eq!(pts[14], Vec2::new(5.0 / 6.0, 0.9));
        assert!(pts
            .iter()
            .all(|u| (0.0..1.0).contains(&u.x) && (0.0..1.0).contains(&u.y)));
    }

    #[test]
    fn grid_dims_keep_the_aspect() {
        assert_eq!(grid_dims(64), (4, 16));
        assert_eq!(grid_dims(256), (8, 32));
        assert_eq!(grid_dims(1024), (16, 64));
        assert_eq!(grid_dims(1), (1, 1));
        assert_eq!(grid_dims(0), (0, 0));
        for n in 1..2000 {
            let (t, p) = grid_dims(n);
            assert!(t >= 1 && p >= 1);
            assert!((f64::from(t * p) - f64::from(n)).abs() <= f64::from(t) / 2.0 + 0.5);
        }
    }

    #[test]
    fn rectangle_rule_converges_at_its_error_bound() {
        // Midpoint rule error in θ ≤ (b − a) h² max|g''| / 24 with h = (π/2)/n_θ; φ is integrated
        // exactly (the integrands do not depend on φ). The 1e-5 floor covers f32 rounding.
        let pi = std::f64::consts::PI;
        for (n_theta, n_phi) in [(4, 16), (8, 32), (16, 64)] {
            let h = pi / 2.0 / f64::from(n_theta);
            // ∫ 1 dω = 2π; g(θ) = 2π sin θ, |g''| ≤ 2π.
            let bound = (pi / 2.0) * h * h * 2.0 * pi / 24.0 + 1e-5;
            assert!((grid_estimate(n_theta, n_phi, |_| 1.0) - 2.0 * pi).abs() <= bound);
            // ∫ cos θ dω = π; g(θ) = π sin 2θ, |g''| ≤ 4π.
            let bound = (pi / 2.0) * h * h * 4.0 * pi / 24.0 + 1e-5;
            assert!((grid_estimate(n_theta, n_phi, |w| f64::from(w.z)) - pi).abs() <= bound);
        }
    }

    #[test]
    fn monte_carlo_measure_is_two_pi() {
        let mut rng = Rng::new(11, 0, 0);
        let est = mean_and_se((0..100_000).map(|_| {
            let w = sample_spherical_coords(rng.next_2d());
            1.0 / f64::from(spherical_coords_pdf(w))
        }));
        assert_within_se("∫ 1/pdf", est, 2.0 * std::f64::consts::PI, 0.0);
    }

    #[test]
    fn invert_round_trips() {
        let mut rng = Rng::new(12, 0, 0);
        for _ in 0..10_000 {
            let u = rng.next_2d();
            if u.x < 1e-3 {
                continue; // φ is undefined at the pole
            }
            let v = invert_spherical_coords(sample_spherical_coords(u));
            let dy = (v.y - u.y).abs();
            assert!(
                (v.x - u.x).abs() < 1e-5 && dy.min(1.0 - dy) < 1e-5,
                "{u} → {v}"
            );
        }
    }

    #[test]
    fn chi_square_against_the_pdf() {
        let r = hemisphere_warp_chi2(sample_spherical_coords, spherical_coords_pdf, 200_000, 13);
        assert!(r.p_value > SIGNIFICANCE, "{r:?}");
    }
}
