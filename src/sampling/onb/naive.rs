//! The lecture's frame: copy n, replace its smallest-|component| entry by 1 to get a helper vector
//! h that cannot be parallel to n (that entry has |n_i| ≤ 1/√3 < 1 while another entry is ≥ 1/√3),
//! then t = normalize(h × n) and b = normalize(n × t). Right-handed: t × b = n.
//!
//! Costs two cross products, a comparison and two square roots; stable for every unit normal, since
//! |h × n| ≥ 1 − 1/√3 is bounded away from zero.

use glam::Vec3;

use super::Frame;

impl Frame {
    /// The naive frame around the unit normal `n` (see the module doc).
    #[inline(always)]
    pub fn naive(n: Vec3) -> Frame {
        let a = n.abs();
        let mut h = n;
        if a.x <= a.y && a.x <= a.z {
            h.x = 1.0;
        } else if a.y <= a.z {
            h.y = 1.0;
        } else {
            h.z = 1.0;
        }
        let t = h.cross(n).normalize();
        let b = n.cross(t).normalize();
        Frame { t, b, n }
    }
}
