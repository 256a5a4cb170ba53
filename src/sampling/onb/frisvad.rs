//! Frisvad 2012, "Building an Orthonormal Basis from a 3D Unit Vector Without Normalization"
//! (Journal of Graphics Tools 16(3)), implemented as published:
//!
//!     if n.z < −0.9999999:  t = (0, −1, 0),  b = (−1, 0, 0)
//!     else:  a = 1 / (1 + n.z),  c = −n.x n.y a,
//!            t = (1 − n.x² a, c, −n.x),  b = (c, 1 − n.y² a, −n.y)
//!
//! No square root and no normalization. Near n = −z, 1 + n.z cancels catastrophically in f32 and
//! the frame loses orthonormality long before the special case kicks in (Duff et al. 2017 measure
//! errors of order 1); this file stays faithful to the paper so the loss can be measured.

use glam::Vec3;

use super::Frame;

/// Frisvad's threshold below which n is treated as exactly −z (the paper's constant).
const FRISVAD_MINUS_Z_THRESHOLD: f32 = -0.999_999_9;

impl Frame {
    /// Frisvad's frame around the unit normal `n` (see the module doc).
    #[inline(always)]
    pub fn frisvad(n: Vec3) -> Frame {
        if n.z < FRISVAD_MINUS_Z_THRESHOLD {
            return Frame {
                t: Vec3::new(0.0, -1.0, 0.0),
                b: Vec3::new(-1.0, 0.0, 0.0),
                n,
            };
        }
        let a = 1.0 / (1.0 + n.z);
        let c = -n.x * n.y * a;
        let t = Vec3::new(1.0 - n.x * n.x * a, c, -n.x);
        let b = Vec3::new(c, 1.0 - n.y * n.y * a, -n.y);
        Frame { t, b, n }
    }
}
