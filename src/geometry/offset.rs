//! Scale-aware ray origins: Wächter & Binder 2019, "A Fast and Robust Method for Avoiding
//! Self-Intersection" (Ray Tracing Gems, ch. 6). The hit point is pushed along the geometric
//! normal by a fixed number of float ulps (integer arithmetic on the bit pattern), so the offset
//! grows with the magnitude of the coordinates; a coordinate near zero, where ulps are tiny but
//! the hit point's rounding error is not (it is set by the triangle's vertices), is moved by a
//! small absolute amount instead.
//!
//! The paper's near-zero branch is an absolute epsilon: coordinates below 1/32 move by 1/65536,
//! which assumes scenes of size ~1. [`offset_ray_origin_scaled`] takes the magnitude of the
//! coordinates the point was computed from (the largest |vertex coordinate| of its triangle,
//! [`triangle_scale`]) and applies both constants relative to it, so the offset is the same
//! fraction of the scene at every scale. Measured in `docs/stability.md`: with the fixed constants
//! a Cornell box scaled by 1e−8 (every coordinate below 1/32) had 58% more occluded shadow rays
//! and a relMSE of 0.25 against the unit-scale image; with the relative ones, the image matches.

use glam::Vec3;

/// Below this magnitude a coordinate is offset by an absolute amount (the paper's `origin()`).
const ORIGIN: f32 = 1.0 / 32.0;
/// Absolute offset scale used near the origin (the paper's `float_scale()`).
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
/// Offset in units of the last place, per unit of normal (the paper's `int_scale()`).
const INT_SCALE: f32 = 256.0;

/// |INT_SCALE n| is clamped to this (2^22) before it is truncated to an integer: the largest
/// magnitude at which [`MAGIC`] still holds every integer exactly. A normal of length ≤ 2^14
/// is never clamped.
const INT_LIMIT: f32 = 4_194_304.0;
/// 1.5 · 2^23: for |x| ≤ 2^22, x + MAGIC lies in [2^23, 2^24), where the float's ulp is 1, so
/// the sum is x rounded to an integer, which the low bits of its bit pattern hold (offset by
/// MAGIC's own bits).
const MAGIC: f32 = 12_582_912.0;

/// The smallest scale [`offset_ray_origin_scaled`] uses (2^−100): keeps the absolute offset a
/// normal float, so flush-to-zero cannot erase it, for triangles at or next to the origin.
const MIN_SCALE: f32 = 7.888_609e-31;

/// `p` moved off its surface to the side `n` points to (`n` is the geometric normal, any length
/// of order 1, oriented towards the side the new ray leaves on), with the paper's constants:
/// the same as [`offset_ray_origin_scaled`] with `scale` 1.
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    offset_ray_origin_scaled(p, n, 1.0)
}

/// `p` moved off its surface as [`offset_ray_origin`] does, with the near-zero branch relative to
/// `scale`, the magnitude of the coordinates `p` was computed from ([`triangle_scale`]).
#[inline]
pub fn offset_ray_origin_scaled(p: Vec3, n: Vec3, scale: f32) -> Vec3 {
    let scale = scale.max(MIN_SCALE);
    let origin = ORIGIN * scale;
    let absolute = FLOAT_SCALE * scale;
    let axis = |p: f32, n: f32| -> f32 {
        if p.abs() < origin {
            return p + absolute * n;
        }
        let of_i = int_offset_clamped(n) as i32;
        let bits = p.to_bits() as i32;
        let moved = if p < 0.0 { bits - of_i } else { bits + of_i };
        f32::from_bits(moved as u32)
    };
    Vec3::new(axis(p.x, n.x), axis(p.y, n.y), axis(p.z, n.z))
}

/// INT_SCALE n clamped to ±[`INT_LIMIT`], 0 for a NaN `n`: the offset in ulps before truncation,
/// which both the scalar and the lane offsets then truncate towards zero (the scalar one with
/// Rust's cast, the lanes with [`truncate_lanes`]), so that they agree for every `n`.
#[inline(always)]
fn int_offset_clamped(n: f32) -> f32 {
    let x = INT_SCALE * n;
    let clamped = x.clamp(-INT_LIMIT, INT_LIMIT);
    // Zero where x is NaN, as a bit mask: with an `if`, LLVM kept a branch in the lane loop,
    // which stopped it from vectorizing.
    let keep = u32::from(!x.is_nan()).wrapping_neg();
    f32::from_bits(clamped.to_bits() & keep)
}

/// `x as i32` for |x| ≤ 2^22 in operations that vectorize on every instruction set (Rust's
/// saturating cast stays one `cvttss2si` and its fix-ups per lane): x rounded to the nearest
/// integer through the [`MAGIC`] sum, moved one step towards zero where that rounding went away
/// from zero, and the integer read off the bits of the (exact) sum of that and [`MAGIC`].
#[inline(always)]
fn truncate_lanes(x: f32) -> i32 {
    let r = (x + MAGIC) - MAGIC;
    let t = if r.abs() > x.abs() {
        r - 1f32.copysign(x)
    } else {
        r
    };
    ((t + MAGIC).to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32)
}

/// The largest |coordinate| of a triangle's corners: the `scale` of points computed on it.
#[inline]
pub fn triangle_scale(tri: [Vec3; 3]) -> f32 {
    tri[0]
        .abs()
        .max(tri[1].abs())
        .max(tri[2].abs())
        .max_element()
}

/// [`offset_ray_origin_scaled`] of W points (by axis), their normals and scales, with no
/// branch, so that a loop over the lanes vectorizes: the same operations per lane, so the same
/// bits.
#[inline(always)]
pub fn offset_ray_origin_lanes<const W: usize>(
    p: [[f32; W]; 3],
    n: [[f32; W]; 3],
    scale: [f32; W],
) -> [[f32; W]; 3] {
    let mut out = [[0.0; W]; 3];
    for axis in 0..3 {
        for l in 0..W {
            let scale = scale[l].max(MIN_SCALE);
            let (p, n) = (p[axis][l], n[axis][l]);
            let of_i = truncate_lanes(int_offset_clamped(n));
            let bits = p.to_bits() as i32;
            let moved = if p < 0.0 {
                bits.wrapping_sub(of_i)
            } else {
                bits.wrapping_add(of_i)
            };
            let near = p + FLOAT_SCALE * scale * n;
            out[axis][l] = if p.abs() < ORIGIN * scale {
                near
            } else {
                f32::from_bits(moved as u32)
            };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_lanes_are_the_scalar_offsets() {
        let mut rng = crate::sampling::Rng::new(7, 0, 0);
        let (mut p, mut n, mut scale) = ([[0.0; 8]; 3], [[0.0; 8]; 3], [0.0; 8]);
        for _ in 0..200 {
            for l in 0..8 {
                for axis in 0..3 {
                    // Coordinates near zero and far from it, of both signs.
                    let e = (rng.next_f32() * 40.0 - 20.0).exp2();
                    p[axis][l] = (rng.next_f32() - 0.5) * e;
                    n[axis][l] = rng.next_f32() * 2.0 - 1.0;
                }
                // Normals far from unit length, and NaN: the clamp and the truncation must agree.
                if l == 7 {
                    let e = (rng.next_f32() * 60.0 - 20.0).exp2();
                    n[0][l] = (rng.next_f32() - 0.5) * e;
                    n[1][l] = f32::NAN;
                    n[2][l] = (rng.next_f32() * 2.0 - 1.0) * 16384.0;
                }
                scale[l] = if l == 0 { 0.0 } else { rng.next_f32() * 8.0 };
            }
            let out = offset_ray_origin_lanes(p, n, scale);
            for l in 0..8 {
                let at = |a: &[[f32; 8]; 3]| Vec3::new(a[0][l], a[1][l], a[2][l]);
                let want = offset_ray_origin_scaled(at(&p), at(&n), scale[l]);
                let same = (0..3).all(|a| out[a][l].to_bits() == want[a].to_bits());
                assert!(same, "lane {l}: {:?} vs {want:?}", at(&out));
            }
        }
    }

    #[test]
    fn truncation_in_lanes_is_the_cast() {
        // Every half-integer step of [-2^22, 2^22] near zero and near the ends, and random values.
        let mut rng = crate::sampling::Rng::new(3, 0, 0);
        let steps = (-2048..=2048).map(|k| k as f32 * 0.25);
        let ends = (0..4096).map(|k| INT_LIMIT - k as f32 * 0.5);
        let random = (0..100_000).map(|_| (rng.next_f32() * 2.0 - 1.0) * INT_LIMIT);
        for x in steps.chain(ends).chain(random) {
            for x in [x, -x] {
                assert_eq!(truncate_lanes(x), x as i32, "{x}");
            }
        }
    }

    #[test]
    fn moves_to_the_normal_side_at_every_scale() {
        let n = Vec3::new(0.3, -0.5, 0.81).normalize();
        for scale in [1e-6f32, 1e-3, 1.0, 1e3, 1e6, 1e9] {
            let p = Vec3::new(0.7, -1.3, 2.1) * scale;
            let q = offset_ray_origin(p, n);
            assert!((q - p).dot(n) > 0.0, "scale {scale}: {p:?} -> {q:?}");
            // The offset stays tiny relative to the coordinates.
            assert!(
                (q - p).length() <= 1e-3 * p.length().max(ORIGIN),
                "scale {scale}"
            );
        }
    }

    #[test]
    fn scaled_offset_is_scale_covariant() {
        // A power-of-two scale changes no mantissa: the scaled offset must scale exactly, also
        // for the coordinates below the near-zero threshold (the paper's absolute branch does not).
        let n = Vec3::new(0.3, -0.5, 0.81).normalize();
        let tri = [
            Vec3::ZERO,
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 0.5),
        ];
        let p = Vec3::new(0.2, 0.0, 0.01);
        let base = offset_ray_origin_scaled(p, n, triangle_scale(tri)) - p;
        for k in [-60i32, -30, -10, 10, 30, 60] {
            let s = 2f32.powi(k);
            let q = offset_ray_origin_scaled(p * s, n, triangle_scale(tri.map(|v| v * s))) - p * s;
            assert_eq!(q, base * s, "2^{k}");
        }
        // The fixed constants are not: at 2^-30 the near-zero offset is most of the triangle.
        let s = 2f32.powi(-30);
        let fixed = offset_ray_origin(p * s, n) - p * s;
        assert!(fixed.length() > 0.1 * triangle_scale(tri.map(|v| v * s)));
    }
}
