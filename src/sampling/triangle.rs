//! Uniform points on a triangle, Dutré's Global Illumination Compendium eq 18 (the square-root
//! warp of Turk 1990 / Osada et al. 2002):
//!
//!     β = (1 − u.y) √u.x,   γ = u.y √u.x,   p = (1 − β − γ) a + β b + γ c,   pdf(p) = 1 / area
//!
//! √u.x picks the distance from vertex a with density ∝ that distance (sub-triangle areas grow as
//! its square) and u.y places the point uniformly along the segment across. Measure: area on the
//! triangle; the light-sampling estimator turns it into solid angle with the geometry term G.
//! Inverse: u.x = (β + γ)², u.y = γ / (β + γ).

use glam::{Vec2, Vec3};

use super::ONE_MINUS_EPSILON;
use crate::simd::lanes::{F32s, V3s};

/// Barycentrics (β, γ) of a uniform point; the weight of a is 1 − β − γ.
pub fn sample_uniform_triangle(u: Vec2) -> (f32, f32) {
    let (b, g) = sample_uniform_triangle_lanes((F32s([u.x]), F32s([u.y])));
    (b.0[0], g.0[0])
}

/// [`sample_uniform_triangle`] of each lane.
#[inline(always)]
pub fn sample_uniform_triangle_lanes<const W: usize>(
    (ux, uy): (F32s<W>, F32s<W>),
) -> (F32s<W>, F32s<W>) {
    let s = ux.sqrt();
    ((F32s::splat(1.0) - uy) * s, uy * s)
}

/// Inverse of [`sample_uniform_triangle`]; the apex β = γ = 0 maps to u = (0, 0).
pub fn invert_uniform_triangle(beta: f32, gamma: f32) -> Vec2 {
    let s = beta + gamma;
    if s <= 0.0 {
        return Vec2::ZERO;
    }
    Vec2::new(
        (s * s).min(ONE_MINUS_EPSILON),
        (gamma / s).min(ONE_MINUS_EPSILON),
    )
}

/// The point (1 − β − γ) a + β b + γ c.
pub fn triangle_point(a: Vec3, b: Vec3, c: Vec3, beta: f32, gamma: f32) -> Vec3 {
    let one = |v| V3s::<1>::splat(v);
    triangle_point_lanes([one(a), one(b), one(c)], (F32s([beta]), F32s([gamma]))).lane(0)
}

/// [`triangle_point`] of each lane.
#[inline(always)]
pub fn triangle_point_lanes<const W: usize>(
    [a, b, c]: [V3s<W>; 3],
    (beta, gamma): (F32s<W>, F32s<W>),
) -> V3s<W> {
    a.scale(F32s::splat(1.0) - beta - gamma) + b.scale(beta) + c.scale(gamma)
}

/// Area ½ |(b − a) × (c − a)|.
pub fn triangle_area(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    0.5 * (b - a).cross(c - a).length()
}

/// The area density 1/area of [`sample_uniform_triangle`]: +∞ for a degenerate triangle, which
/// the caller must not sample.
pub fn uniform_triangle_pdf(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    1.0 / triangle_area(a, b, c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2::{chi2_test, SIGNIFICANCE};
    use crate::sampling::test_support::{assert_within_se, mean_and_se, subtriangle_bin};
    use crate::sampling::Rng;
    use proptest::prelude::*;

    #[test]
    fn invert_round_trips() {
        let mut rng = Rng::new(61, 0, 0);
        for _ in 0..10_000 {
            let u = rng.next_2d();
            if u.x < 1e-6 {
                continue; // u.y is undefined at the apex
            }
            let (b, g) = sample_uniform_triangle(u);
            let v = invert_uniform_triangle(b, g);
            assert!((v - u).abs().max_element() < 1e-5, "{u} → {v}");
        }
    }

    #[test]
    fn barycentric_moments() {
        // Uniform on the simplex: E[β] = E[γ] = 1/3, E[β²] = 1/6, E[βγ] = 1/12.
        let mut rng = Rng::new(62, 0, 0);
        let bg: Vec<(f64, f64)> = (0..200_000)
            .map(|_| {
                let (b, g) = sample_uniform_triangle(rng.next_2d());
                (f64::from(b), f64::from(g))
            })
            .collect();
        assert_within_se("E[β]", mean_and_se(bg.iter().map(|p| p.0)), 1.0 / 3.0, 0.0);
        assert_within_se("E[γ]", mean_and_se(bg.iter().map(|p| p.1)), 1.0 / 3.0, 0.0);
        assert_within_se(
            "E[β²]",
            mean_and_se(bg.iter().map(|p| p.0 * p.0)),
            1.0 / 6.0,
            0.0,
        );
        assert_within_se(
            "E[βγ]",
            mean_and_se(bg.iter().map(|p| p.0 * p.1)),
            1.0 / 12.0,
            0.0,
        );
    }

    #[test]
    fn chi_square_over_equal_area_subtriangles() {
        const K: usize = 12;
        const N: usize = 200_000;
        let mut counts = vec![0u64; 2 * K * K];
        let mut rng = Rng::new(63, 0, 0);
        for _ in 0..N {
            let (b, g) = sample_uniform_triangle(rng.next_2d());
            counts[subtriangle_bin(f64::from(b), f64::from(g), K)] += 1;
        }
        // K² sub-triangles of equal area; the unused inverted slots (i + j ≥ K − 1) expect 0.
        let mut expected = vec![0.0; 2 * K * K];
        for i in 0..K {
            for j in 0..K - i {
                expected[i * K + j] = N as f64 / (K * K) as f64;
                if i + j + 1 < K {
                    expected[K * K + i * K + j] = N as f64 / (K * K) as f64;
                }
            }
        }
        let r = chi2_test(&counts, &expected);
        assert!(r.p_value > SIGNIFICANCE, "{r:?}");
    }

    #[test]
    fn area_and_pdf() {
        let (a, b, c) = (
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 3.0, 1.0),
        );
        let area = 0.5 * 2.0 * 10f32.sqrt();
        assert!((triangle_area(a, b, c) - area).abs() < 1e-6);
        assert!((uniform_triangle_pdf(a, b, c) * area - 1.0).abs() < 1e-6);
        assert_eq!(triangle_point(a, b, c, 0.0, 1.0), c);
    }

    proptest! {
        #[test]
        fn barycentrics_stay_in_the_simplex(x in 0.0f32..1.0, y in 0.0f32..1.0) {
            let (b, g) = sample_uniform_triangle(Vec2::new(x, y));
            prop_assert!(b >= 0.0 && g >= 0.0 && b + g <= 1.0 + 1e-6);
        }
    }
}
