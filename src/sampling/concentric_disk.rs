//! Shirley & Chiu 1997, "A Low Distortion Map Between Disk and Square" (the concentric map):
//! with (a, b) = 2u − 1 in [−1, 1]²,
//!
//!     |a| > |b|:  r = a,  φ = (π/4) b/a;     otherwise:  r = b,  φ = π/2 − (π/4) a/b,
//!     p = r (cos φ, sin φ)
//!
//! maps concentric squares to concentric circles, area-preserving, so uniform u gives uniform
//! points on the unit disk: density 1/π with respect to area. Continuous and invertible (the
//! inverse undoes each wedge); the centre (a, b) = 0 maps to the origin.

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

use glam::Vec2;

use super::ONE_MINUS_EPSILON;

/// 4/π: wedge angle back to the square's coordinate ratio.
const FOUR_OVER_PI: f32 = 4.0 / std::f32::consts::PI;

/// The concentric map of u ∈ [0, 1)² onto the unit disk. No branch (the sine and cosine are
/// [`super::trig::sin_cos_f32`]'s polynomial), so that BSDF-sampling lanes vectorize it.
#[inline(always)]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let a = 2.0 * u.x - 1.0;
    let b = 2.0 * u.y - 1.0;
    let (r, phi) = if a.abs() > b.abs() {
        (a, FRAC_PI_4 * (b / a))
    } else {
        (b, FRAC_PI_2 - FRAC_PI_4 * (a / b))
    };
    let (s, c) = super::trig::sin_cos_f32(phi);
    // The centre: a / b above is 0/0.
    let centre = a == 0.0 && b == 0.0;
    if centre {
        Vec2::ZERO
    } else {
        Vec2::new(r * c, r * s)
    }
}

/// The area density of [`sample_concentric_disk`]: 1/π.
pub fn concentric_disk_pdf() -> f32 {
    std::f32::consts::FRAC_1_PI
}

/// Inverse of [`sample_concentric_disk`] for a point of the closed unit disk.
pub fn invert_concentric_disk(p: Vec2) -> Vec2 {
    let r = p.length();
    let (a, b) = if p.x.abs() >= p.y.abs() {
        if p.x == 0.0 {
            return Vec2::splat(0.5);
        }
        // Wedge |a| ≥ |b|: x has the sign of r = a and y/x = tan φ with |φ| ≤ π/4.
        let a = r.copysign(p.x);
        (a, a * (p.y / p.x).atan() * FOUR_OVER_PI)
    } else {
        // Wedge |b| > |a|: y has the sign of r = b and x/y = tan(π/2 − φ).
        let b = r.copysign(p.y);
        (b * (p.x / p.y).atan() * FOUR_OVER_PI, b)
    };
    let u = (Vec2::new(a, b) + 1.0) * 0.5;
    u.clamp(Vec2::ZERO, Vec2::splat(ONE_MINUS_EPSILON))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2::{chi2_test, SIGNIFICANCE};
    use crate::sampling::Rng;
    use proptest::prelude::*;

    #[test]
    fn invert_round_trips() {
        let mut rng = Rng::new(31, 0, 0);
        for _ in 0..20_000 {
            let u = rng.next_2d();
            let v = invert_concentric_disk(sample_concentric_disk(u));
            assert!((v - u).abs().max_element() < 2e-5, "{u} → {v}");
        }
        for u in [
            Vec2::splat(0.5),
            Vec2::new(0.0, 0.0),
            Vec2::new(0.75, 0.75),
            Vec2::new(0.25, 0.9),
        ] {
            assert!(
                (invert_concentric_disk(sample_concentric_disk(u)) - u)
                    .abs()
                    .max_element()
                    < 2e-5
            );
        }
    }

    #[test]
    fn uniform_over_the_disk() {
        // Bins: R rings of equal area × S sectors, each with probability 1/(R S).
        const RINGS: usize = 8;
        const SECTORS: usize = 16;
        const N: usize = 200_000;
        let mut counts = vec![0u64; RINGS * SECTORS];
        let mut rng = Rng::new(32, 0, 0);
        for _ in 0..N {
            let p = sample_concentric_disk(rng.next_2d());
            let r2 = p.length_squared();
            assert!(r2 <= 1.0 + 1e-6);
            let ring = ((r2 * RINGS as f32) as usize).min(RINGS - 1);
            let phi = p.y.atan2(p.x).rem_euclid(std::f32::consts::TAU);
            let sector = ((phi / std::f32::consts::TAU * SECTORS as f32) as usize).min(SECTORS - 1);
            counts[ring * SECTORS + sector] += 1;
        }
        let expected = vec![N as f64 / (RINGS * SECTORS) as f64; RINGS * SECTORS];
        let r = chi2_test(&counts, &expected);
        assert!(r.p_value > SIGNIFICANCE, "{r:?}");
    }

    proptest! {
        #[test]
        fn stays_in_the_unit_disk(x in 0.0f32..1.0, y in 0.0f32..1.0) {
            let p = sample_concentric_disk(Vec2::new(x, y));
            prop_assert!(p.is_finite() && p.length() <= 1.0 + 1e-6);
        }
    }
}
