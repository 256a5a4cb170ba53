//! Duff, Burgess, Christensen, Hery, Kensler, Liani & Villemin 2017, "Building an Orthonormal
//! Basis, Revisited" (JCGT 6(1)), listing 3: Frisvad's construction mirrored by the sign of n.z so
//! that the denominator s + n.z never cancels:
//!
//!     s = copysign(1, n.z),  a = −1 / (s + n.z),  c = n.x n.y a,
//!     t = (1 + s n.x² a, s c, −s n.x),  b = (c, s + n.y² a, −n.y)
//!
//! |s + n.z| ≥ 1, so the frame is orthonormal to a few ulps for every unit normal, including
//! n.z = ±0 (copysign picks a side) and n = −z exactly. Right-handed: t × b = n.

use glam::Vec3;

use super::Frame;

impl Frame {
    /// Duff et al.'s frame around the unit normal `n` (see the module doc).
    #[inline(always)]
    pub fn duff(n: Vec3) -> Frame {
        let s = 1.0f32.copysign(n.z);
        let a = -1.0 / (s + n.z);
        let c = n.x * n.y * a;
        let t = Vec3::new(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
        let b = Vec3::new(c, s + n.y * n.y * a, -n.y);
        Frame { t, b, n }
    }
}
