//! Spherical Fibonacci point sets on the hemisphere (Marques, Bouville, Ribardière, Santos &
//! Bouatouch 2013, "Spherical Fibonacci Point Sets for Illumination Integrals"; Keinert, Innmann,
//! Sänger & Stamminger 2015, "Spherical Fibonacci Mapping"):
//!
//!     cos θ_i = 1 − (2i + 1) / (2N),   φ_i = 2π frac((i + r) / Φ),   i = 0 .. N − 1,  Φ = (1 + √5)/2
//!
//! As a point set in [0, 1)²: u_i = (1 − (2i + 1)/(2N), frac((i + r)/Φ)), which the uniform
//! hemisphere warp (cos θ = u.x, φ = 2π u.y) turns into the directions above; each has the same
//! solid angle 2π/N (equal-area in z, golden-angle spiral in φ), so the estimator is
//! (2π/N) Σ f(ω_i). r = 0 is the lecture's set; a random r per pixel ("fibonacci-rotated") turns
//! the set's structured aliasing into noise.
//!
//! Precision: i/Φ reaches 6.5e5 for N = 2^20, where an f32 keeps only 4 fractional bits, so φ
//! would collapse onto 16 values. Everything is computed in f64 and rounded once at the end.

use glam::Vec2;

use super::ONE_MINUS_EPSILON;

/// 1/Φ = Φ − 1 = (√5 − 1)/2, the golden ratio's reciprocal, in f64.
const INV_GOLDEN_RATIO: f64 = 0.618_033_988_749_894_8;

/// The i-th point (0 ≤ i < n) of the n-point hemispherical Fibonacci set with azimuthal offset
/// `rotation` (any real; 0 for the plain set), in [0, 1)².
pub fn fibonacci_point(i: u32, n: u32, rotation: f64) -> Vec2 {
    debug_assert!(
        i < n,
        "fibonacci_point: index {i} out of range for {n} points"
    );
    let x = 1.0 - (2.0 * f64::from(i) + 1.0) / (2.0 * f64::from(n));
    let y = (f64::from(i) + rotation) * INV_GOLDEN_RATIO;
    let y = y - y.floor();
    // Rounding to f32 may reach 1.0 for points within 2^-25 of it: keep the set half-open.
    Vec2::new(
        (x as f32).min(ONE_MINUS_EPSILON),
        (y as f32).min(ONE_MINUS_EPSILON),
    )
}

/// All n points of the set, in index order.
pub fn fibonacci_points(n: u32, rotation: f64) -> impl Iterator<Item = Vec2> {
    (0..n).map(move |i| fibonacci_point(i, n, rotation))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::sample_uniform_hemisphere;

    #[test]
    fn golden_constant_is_one_over_phi() {
        let phi = (1.0 + 5f64.sqrt()) / 2.0;
        assert!((INV_GOLDEN_RATIO - 1.0 / phi).abs() < 1e-16);
    }

    #[test]
    fn cos_theta_is_exactly_the_formula() {
        for n in [1u32, 64, 256, 1000, 1024, 1 << 20] {
            for i in (0..n).step_by((n as usize / 97).max(1)).chain([n - 1]) {
                let w = sample_uniform_hemisphere(fibonacci_point(i, n, 0.0));
                let expected = (1.0 - (2.0 * f64::from(i) + 1.0) / (2.0 * f64::from(n))) as f32;
                assert_eq!(w.z, expected, "i = {i}, n = {n}");
            }
        }
    }

    #[test]
    fn points_lie_in_the_unit_square() {
        for rotation in [0.0, 0.37, 0.999_999, 12.5] {
            for u in fibonacci_points(4096, rotation) {
                assert!(
                    (0.0..1.0).contains(&u.x) && (0.0..1.0).contains(&u.y),
                    "{u}"
                );
            }
        }
    }

    #[test]
    fn rotation_shifts_the_azimuth() {
        let r = 0.3;
        for i in [0u32, 1, 17, 1000] {
            let (a, b) = (fibonacci_point(i, 2048, 0.0), fibonacci_point(i, 2048, r));
            assert_eq!(a.x, b.x);
            let d = (f64::from(b.y) - f64::from(a.y) - r * INV_GOLDEN_RATIO).rem_euclid(1.0);
            assert!(d.min(1.0 - d) < 1e-6, "i = {i}");
        }
    }

    #[test]
    fn cosine_integral_is_exact() {
        // cos θ takes the midpoints of N equal z-intervals, and the midpoint rule is exact for the
        // linear integrand z: (2π/N) Σ z_i = π up to f32 rounding of the z_i (≤ 2^-24 each).
        let n = 1000;
        let est: f64 = fibonacci_points(n, 0.0)
            .map(|u| f64::from(u.x))
            .sum::<f64>()
            * 2.0
            * std::f64::consts::PI
            / f64::from(n);
        assert!((est - std::f64::consts::PI).abs() < 2.0 * std::f64::consts::PI * 6e-8);
    }

    /// The naive all-f32 azimuth, to show what f64 avoids.
    fn phi_fraction_f32(i: u32) -> f32 {
        let y = i as f32 * INV_GOLDEN_RATIO as f32;
        y - y.floor()
    }

    #[test]
    fn f64_keeps_two_to_the_twenty_points_distinct() {
        const N: u32 = 1 << 20;
        let distinct = |mut v: Vec<u32>| {
            v.sort_unstable();
            v.dedup();
            v.len()
        };
        let pts: Vec<Vec2> = fibonacci_points(N, 0.0).collect();
        // Distinct as points, and (the hard part) distinct in azimuth alone: the smallest gap of
        // frac(i/Φ) is ~1/(Φ² N) ≈ 3.6e-7, several f32 ulps.
        let pairs = {
            let mut v: Vec<u64> = pts
                .iter()
                .map(|u| (u64::from(u.x.to_bits()) << 32) | u64::from(u.y.to_bits()))
                .collect();
            v.sort_unstable();
            v.dedup();
            v.len()
        };
        assert_eq!(pairs, N as usize);
        assert_eq!(
            distinct(pts.iter().map(|u| u.y.to_bits()).collect()),
            N as usize
        );
        // The same azimuths computed in f32 collapse onto a small fraction of the values.
        let f32_distinct = distinct((0..N).map(|i| phi_fraction_f32(i).to_bits()).collect());
        assert!(
            f32_distinct < N as usize / 4,
            "f32 kept {f32_distinct} distinct azimuths"
        );
    }
}
