//! The shading points of a packet in lanes: [`Surface`] and [`Bsdf`] by component, and what a
//! vertex reads of them before it samples anything: the emission L_e seen along the ray, the
//! origin of the rays that leave the point and whether any light lies above its horizon.

// Loops over lane indices are the form these kernels are written in (one index into several
// arrays of lanes), the form LLVM vectorizes.
#![allow(clippy::needless_range_loop)]

use crate::accel::{HitLanes, RayLanes};
use crate::geometry::{offset_ray_origin_scaled, Hit, Ray};
use crate::integrator::{surface, Bsdf, Context, Surface};
use crate::simd::lanes::{F32s, Mask, U32s, V3s};
use crate::simd::Isa;
use glam::Vec3;

/// W shading points ([`Surface`] by component); lanes outside the vertex's mask hold zeros.
#[derive(Clone, Copy, Debug)]
pub(super) struct SurfaceLanes<const W: usize> {
    pub p: V3s<W>,
    pub ng: V3s<W>,
    pub ns: V3s<W>,
    pub wo: V3s<W>,
    pub scale: F32s<W>,
    pub prim: U32s<W>,
    pub inst: U32s<W>,
    pub front: Mask<W>,
}

/// W BSDFs ([`Bsdf`] by component): Lambert k_d/π plus the Phong lobe k_s, n around the shading
/// normal `n` (the surface's `ns`).
#[derive(Clone, Copy, Debug)]
pub(super) struct BsdfLanes<const W: usize> {
    pub kd: V3s<W>,
    pub ks: V3s<W>,
    pub exponent: F32s<W>,
    pub n: V3s<W>,
    /// Lanes with a Phong lobe (k_s ≠ 0).
    pub glossy: Mask<W>,
    /// Lanes where f_r = 0 everywhere (k_d = k_s = 0).
    pub black: Mask<W>,
}

impl<const W: usize> BsdfLanes<W> {
    /// Lane `l` as one BSDF, for the Phong lobe's one-lane code.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Bsdf {
        Bsdf {
            kd: self.kd.lane(l),
            ks: self.ks.lane(l),
            ns: self.exponent.0[l],
            n: self.n.lane(l),
        }
    }
}

/// The shading points of the lanes `live` of the packet (`rays`, their closest `hits`):
/// [`surface::set_up`] (the geometry in lanes, the rest lane by lane, the same values as
/// [`Surface::new`]), stored by component, and each one's BSDF ([`Bsdf::at`]).
#[inline(always)]
pub(super) fn set_up<const W: usize>(
    isa: Isa,
    ctx: &Context,
    rays: &RayLanes<W>,
    hits: &HitLanes<W>,
    live: Mask<W>,
) -> (SurfaceLanes<W>, BsdfLanes<W>) {
    let scene = ctx.scene;
    let mut ray_of = [Ray::new(Vec3::ZERO, Vec3::Z); W];
    let mut hit_of: [Option<Hit>; W] = [None; W];
    let mut index = [0u16; W];
    let mut m = 0;
    for l in 0..W {
        if live.0[l] {
            (ray_of[l], hit_of[l]) = (rays.get(l), hits.get(l));
            index[m] = l as u16;
            m += 1;
        }
    }
    let mut out: [Option<Surface>; W] = [None; W];
    surface::set_up(isa, scene, &ray_of, &hit_of, &index[..m], &mut out);
    let zero = V3s::<W>::default();
    let mut s = SurfaceLanes {
        p: zero,
        ng: zero,
        ns: zero,
        wo: zero,
        scale: F32s::splat(0.0),
        prim: U32s::splat(0),
        inst: U32s::splat(0),
        front: Mask::splat(false),
    };
    let mut b = BsdfLanes {
        kd: zero,
        ks: zero,
        exponent: F32s::splat(0.0),
        n: zero,
        glossy: Mask::splat(false),
        black: Mask::splat(false),
    };
    for &l in &index[..m] {
        let l = l as usize;
        let Some(sf) = out[l] else { continue };
        s.p.set_lane(l, sf.p);
        s.ng.set_lane(l, sf.ng);
        s.ns.set_lane(l, sf.ns);
        s.wo.set_lane(l, sf.wo);
        (s.scale.0[l], s.prim.0[l], s.inst.0[l]) = (sf.scale, sf.prim, sf.inst);
        s.front.0[l] = sf.front;
        let bsdf = Bsdf::at(scene, &sf);
        b.kd.set_lane(l, bsdf.kd);
        b.ks.set_lane(l, bsdf.ks);
        b.exponent.0[l] = bsdf.ns;
        b.n.set_lane(l, bsdf.n);
        (b.glossy.0[l], b.black.0[l]) = (bsdf.has_glossy(), bsdf.is_black());
    }
    (s, b)
}

/// L_e towards the camera at the lanes `live`: emitters are one-sided, emitting on their front
/// ([`Surface::le`]).
#[inline(always)]
pub(super) fn emission<const W: usize>(
    ctx: &Context,
    s: &SurfaceLanes<W>,
    live: Mask<W>,
) -> V3s<W> {
    let mut le = V3s::<W>::default();
    for l in 0..W {
        if live.0[l] && s.front.0[l] {
            if let Some(e) = ctx.scene.emitter_at(s.inst.0[l], s.prim.0[l]) {
                le.set_lane(l, e.le);
            }
        }
    }
    le
}

/// The origin of every ray leaving the shading points: p offset off the surface, relative to its
/// triangle's scale ([`offset_ray_origin_scaled`], as [`crate::integrator::direct::connect::spawn_origin`]).
#[inline(always)]
pub(super) fn spawn_origin<const W: usize>(s: &SurfaceLanes<W>) -> V3s<W> {
    offset_lanes(s.p, s.ng, s.scale)
}

/// [`offset_ray_origin_scaled`] of each lane.
#[inline(always)]
pub(super) fn offset_lanes<const W: usize>(p: V3s<W>, n: V3s<W>, scale: F32s<W>) -> V3s<W> {
    let mut o = V3s::<W>::default();
    for l in 0..W {
        o.set_lane(
            l,
            offset_ray_origin_scaled(p.lane(l), n.lane(l), scale.0[l]),
        );
    }
    o
}

/// The lanes `live` above whose horizon some light may lie ([`crate::integrator::LightSampler::any_above`]).
#[inline(always)]
pub(super) fn lit<const W: usize>(ctx: &Context, s: &SurfaceLanes<W>, live: Mask<W>) -> Mask<W> {
    let mut lit = Mask::splat(false);
    if ctx.lights.is_empty() {
        return lit;
    }
    for l in 0..W {
        lit.0[l] = live.0[l]
            && ctx
                .lights
                .any_above(s.p.lane(l), s.ng.lane(l), s.scale.0[l]);
    }
    lit
}
