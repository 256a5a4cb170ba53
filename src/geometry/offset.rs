//! Scale-aware ray origins: Wächter & Binder 2019, "A Fast and Robust Method for Avoiding
//! Self-Intersection" (Ray Tracing Gems, ch. 6). The hit point is pushed along the geometric
//! normal by a fixed number of float ulps (integer arithmetic on the bit pattern), so the offset
//! grows with the magnitude of the coordinates; near the origin, where ulps are tiny, a small
//! absolute offset is used instead. No fixed epsilon, so the same scene works at any scale.

use glam::Vec3;

/// Below this magnitude a coordinate is offset by an absolute amount (the paper's `origin()`).
const ORIGIN: f32 = 1.0 / 32.0;
/// Absolute offset scale used near the origin (the paper's `float_scale()`).
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
/// Offset in units of the last place, per unit of normal (the paper's `int_scale()`).
const INT_SCALE: f32 = 256.0;

/// `p` moved off its surface to the side `n` points to (`n` is the geometric normal, any length
/// of order 1, oriented towards the side the new ray leaves on).
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    #[inline]
    fn axis(p: f32, n: f32) -> f32 {
        if p.abs() < ORIGIN {
            return p + FLOAT_SCALE * n;
        }
        let of_i = (INT_SCALE * n) as i32;
        let bits = p.to_bits() as i32;
        let moved = if p < 0.0 { bits - of_i } else { bits + of_i };
        f32::from_bits(moved as u32)
    }
    Vec3::new(axis(p.x, n.x), axis(p.y, n.y), axis(p.z, n.z))
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
