//! The BSDF of W shading points in lanes ([`super::shading::BsdfLanes`]): f_r, its sampling
//! density and its samples. The Lambert lobe runs over the lanes (f_r = k_d/π, p = cos θ/π,
//! Malley's cosine-weighted directions via [`Bsdf::sample_diffuse`], which has no branch); a
//! lane with a Phong lobe (its power cos^n α) is redone alone by [`Bsdf`]'s own code. Each lane
//! computes the one-BSDF operations in their order, so the values are [`Bsdf`]'s, bit for bit.

#![allow(clippy::needless_range_loop)]

use super::shading::BsdfLanes;
use crate::integrator::Bsdf;
use crate::sampling::OnbKind;
use crate::simd::lanes::{F32s, Mask, V3s};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// A BSDF sample in each lane: ω_i, f_r(ω_o → ω_i), its density and whether it exists.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct SampleLanes<const W: usize> {
    pub wi: V3s<W>,
    pub f: V3s<W>,
    pub pdf: F32s<W>,
    pub valid: Mask<W>,
}

impl<const W: usize> BsdfLanes<W> {
    /// f_r(ω_o → ω_i) of the lanes `on` (zero below either horizon of `n`), and, with `pdf`, the
    /// density [`Bsdf::pdf`] with which a BSDF sample draws ω_i.
    #[inline(always)]
    pub fn f_pdf(&self, wo: V3s<W>, wi: V3s<W>, on: Mask<W>, pdf: bool) -> (V3s<W>, F32s<W>) {
        let zero = F32s::splat(0.0);
        let cos_o = wo.dot(self.n);
        let cos = wi.dot(self.n);
        let below = cos_o.le(zero) | cos.le(zero);
        let lambert = self.kd.scale(F32s::splat(FRAC_1_PI));
        let mut f = V3s::select(below, V3s::default(), lambert);
        // p = cos θ/π for the Lambert lobe alone (its diffuse probability is 1).
        let mut p = F32s::select(below, zero, cos * F32s::splat(FRAC_1_PI));
        let redo = on & self.glossy;
        if redo.any() {
            for l in 0..W {
                if redo.get(l) {
                    let (b, wo, wi) = (self.lane(l), wo.lane(l), wi.lane(l));
                    f.set_lane(l, b.f(wo, wi));
                    if pdf {
                        p.0[l] = b.pdf(wo, wi);
                    }
                }
            }
        }
        (f, p)
    }

    /// The BSDF sample of each lane `on` from its numbers `u` (local frames built by `onb`):
    /// [`Bsdf::sample`].
    #[inline(always)]
    pub fn sample(
        &self,
        wo: V3s<W>,
        (ux, uy): (F32s<W>, F32s<W>),
        onb: OnbKind,
        on: Mask<W>,
    ) -> SampleLanes<W> {
        let mut out = SampleLanes::default();
        for l in 0..W {
            // The Lambert lobe of every lane (glossy lanes are redone below).
            let diffuse = Bsdf {
                kd: self.kd.lane(l),
                ks: Vec3::ZERO,
                ns: 0.0,
                n: self.n.lane(l),
            };
            let u = Vec2::new(ux.0[l], uy.0[l]);
            let (bs, valid) = diffuse.sample_diffuse(wo.lane(l), u, onb);
            out.wi.set_lane(l, bs.wi);
            out.f.set_lane(l, bs.f);
            out.pdf.0[l] = bs.pdf;
            out.valid.set(l, valid);
        }
        let redo = on & self.glossy;
        if redo.any() {
            for l in 0..W {
                if redo.get(l) {
                    let u = Vec2::new(ux.0[l], uy.0[l]);
                    let bs = self.lane(l).sample(wo.lane(l), u, onb);
                    out.valid.set(l, bs.is_some());
                    if let Some(bs) = bs {
                        out.wi.set_lane(l, bs.wi);
                        out.f.set_lane(l, bs.f);
                        out.pdf.0[l] = bs.pdf;
                    }
                }
            }
        }
        out.valid = out.valid & on;
        out
    }
}
