//! The BSDF at a shading point: Lambertian diffuse (f = k_d/π) plus, where the material has
//! `Ks`, a normalized modified-Phong glossy lobe (Lafortune & Willems 1994):
//! f = k_s (n+2)/(2π) cos^n α, α the angle between ω_i and the mirror direction of ω_o.

use crate::scene::Material;
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, PI};

/// The reflectance of one shading point, in world space.
#[derive(Clone, Copy, Debug)]
pub struct Bsdf {
    pub kd: Vec3,
    pub ks: Vec3,
    pub ns: f32,
    /// The shading normal, on the side of ω_o.
    pub n: Vec3,
}

impl Bsdf {
    pub fn new(m: &Material, n: Vec3) -> Self {
        Self {
            kd: m.kd,
            ks: m.ks,
            ns: m.ns.max(0.0),
            n,
        }
    }

    /// Whether f_r is zero everywhere: such a point reflects nothing and needs no estimator work.
    #[inline]
    pub fn is_black(&self) -> bool {
        self.kd == Vec3::ZERO && self.ks == Vec3::ZERO
    }

    #[inline]
    pub fn has_glossy(&self) -> bool {
        self.ks != Vec3::ZERO
    }

    /// f_r(ω_o → ω_i), zero below the horizon of `n` (both directions point away from the surface).
    #[inline]
    pub fn f(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wi.dot(self.n) <= 0.0 || wo.dot(self.n) <= 0.0 {
            return Vec3::ZERO;
        }
        let mut f = self.kd * FRAC_1_PI;
        if self.has_glossy() {
            let r = reflect(wo, self.n);
            let cos_a = r.dot(wi);
            if cos_a > 0.0 {
                f += self.ks * ((self.ns + 2.0) / (2.0 * PI) * cos_a.powf(self.ns));
            }
        }
        f
    }
}

/// The mirror direction of `wo` about `n`.
#[inline]
pub fn reflect(wo: Vec3, n: Vec3) -> Vec3 {
    2.0 * wo.dot(n) * n - wo
}
