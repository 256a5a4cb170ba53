//! The BSDF at a shading point: Lambertian diffuse (f = k_d/π) plus, where the material has
//! `Ks`, a normalized modified-Phong glossy lobe (Lafortune & Willems 1994):
//! f = k_s (n+2)/(2π) cos^n α, α the angle between ω_i and the mirror direction of ω_o.

use super::Surface;
use crate::sampling::{
    cosine_hemisphere_pdf, phong_lobe_pdf, sample_cosine_hemisphere, sample_phong_lobe, Frame,
    OnbKind, ONE_MINUS_EPSILON,
};
use crate::scene::{Material, Scene};
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// A direction drawn from the BSDF: f_r(ω_o → ω_i) and the solid-angle density of ω_i.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    pub f: Vec3,
    pub pdf: f32,
}

/// The reflectance of one shading point, in world space.
#[derive(Clone, Copy, Debug, Default)]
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

    /// The BSDF at shading point `s`: its triangle's material, with the interpolated vertex
    /// colour (where the mesh has colours) as the diffuse albedo.
    #[inline]
    pub fn at(scene: &Scene, s: &Surface) -> Self {
        let mut b = Self::new(scene.material_at(s.inst, s.prim), s.ns);
        if let Some(kd) = s.albedo {
            b.kd = kd;
        }
        b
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

impl Bsdf {
    /// Probability of sampling the diffuse lobe (the rest goes to the glossy one): proportional
    /// to each lobe's mean albedo, so the lobe that reflects more gets more samples.
    #[inline(always)]
    fn diffuse_probability(&self) -> f32 {
        let d = self.kd.element_sum();
        let g = self.ks.element_sum();
        if d + g > 0.0 {
            d / (d + g)
        } else {
            1.0
        }
    }

    /// The solid-angle density with which [`Bsdf::sample`] draws `wi`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let cos = wi.dot(self.n);
        if cos <= 0.0 || wo.dot(self.n) <= 0.0 {
            return 0.0;
        }
        let pd = self.diffuse_probability();
        let mut pdf = pd * cosine_hemisphere_pdf(cos);
        if pd < 1.0 {
            pdf += (1.0 - pd) * phong_lobe_pdf(reflect(wo, self.n).dot(wi), self.ns);
        }
        pdf
    }

    /// Draws ω_i from `u`: the cosine-weighted hemisphere for the diffuse lobe, the Phong lobe
    /// around the mirror direction for the glossy one (one-sample mixture, so the density is the
    /// mixture's). `u.x` chooses the lobe and is reused, rescaled, as the lobe's first coordinate,
    /// so a stratified `u` stays stratified within each lobe. `None` when the direction falls
    /// below the surface or has zero density.
    #[inline]
    pub fn sample(&self, wo: Vec3, u: Vec2, onb: OnbKind) -> Option<BsdfSample> {
        if !self.has_glossy() {
            let (bs, valid) = self.sample_diffuse(wo, u, onb);
            return valid.then_some(bs);
        }
        if wo.dot(self.n) <= 0.0 {
            return None;
        }
        let pd = self.diffuse_probability();
        let wi = if u.x < pd {
            let u = Vec2::new((u.x / pd).min(ONE_MINUS_EPSILON), u.y);
            Frame::new(onb, self.n).to_world(sample_cosine_hemisphere(u))
        } else {
            let u = Vec2::new(((u.x - pd) / (1.0 - pd)).min(ONE_MINUS_EPSILON), u.y);
            Frame::new(onb, reflect(wo, self.n)).to_world(sample_phong_lobe(u, self.ns))
        };
        let pdf = self.pdf(wo, wi);
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        Some(BsdfSample {
            wi,
            f: self.f(wo, wi),
            pdf,
        })
    }

    /// [`Bsdf::sample`] for a BSDF without a glossy lobe, without a branch so that a loop over
    /// lanes vectorizes: the sample, and whether it exists (the same operations, so the same
    /// bits).
    #[inline(always)]
    pub fn sample_diffuse(&self, wo: Vec3, u: Vec2, onb: OnbKind) -> (BsdfSample, bool) {
        let pd = self.diffuse_probability();
        let u = Vec2::new((u.x / pd).min(ONE_MINUS_EPSILON), u.y);
        let wi = Frame::new(onb, self.n).to_world(sample_cosine_hemisphere(u));
        let (cos, cos_o) = (wi.dot(self.n), wo.dot(self.n));
        let below = cos <= 0.0 || cos_o <= 0.0;
        let pdf = if below {
            0.0
        } else {
            pd * cosine_hemisphere_pdf(cos)
        };
        let f = if below {
            Vec3::ZERO
        } else {
            self.kd * FRAC_1_PI
        };
        let wo_below = cos_o <= 0.0;
        let valid = !wo_below && pdf > 0.0 && pdf.is_finite();
        (BsdfSample { wi, f, pdf }, valid)
    }
}

/// The mirror direction of `wo` about `n`.
#[inline]
pub fn reflect(wo: Vec3, n: Vec3) -> Vec3 {
    2.0 * wo.dot(n) * n - wo
}
