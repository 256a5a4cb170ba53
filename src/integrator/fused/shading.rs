//! The shading points of a packet in lanes: [`Surface`] and [`Bsdf`] by component, and what a
//! vertex reads of them before it samples anything: the emission L_e seen along the ray, the
//! origin of the rays that leave the point and whether any light lies above its horizon.

// Loops over lane indices are the form these kernels are written in (one index into several
// arrays of lanes), the form LLVM vectorizes.
#![allow(clippy::needless_range_loop)]

use crate::accel::{HitLanes, RayLanes};
use crate::geometry::offset_ray_origin_lanes;
use crate::geometry::{Hit, Ray};
use crate::integrator::{Bsdf, Context, Surface};
use crate::scene::{geometric_normal_f64, Scene};
use crate::simd::lanes::{F32s, Mask, U32s, V3s};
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

impl<const W: usize> SurfaceLanes<W> {
    /// Lane `l` as one shading point, for the direction estimators' one-point code (without the
    /// vertex colour, which the lane's BSDF holds).
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Surface {
        Surface {
            p: self.p.lane(l),
            ng: self.ng.lane(l),
            ns: self.ns.lane(l),
            wo: self.wo.lane(l),
            prim: self.prim.0[l],
            inst: self.inst.0[l],
            scale: self.scale.0[l],
            front: self.front.get(l),
            albedo: None,
        }
    }
}

/// W BSDFs ([`Bsdf`] by component): Lambert k_d/π plus the Phong lobe k_s, n around the shading
/// normal `n` (the surface's `ns`).
#[derive(Clone, Copy, Debug, Default)]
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

/// The shading points of the lanes `live` of the packet (`rays`, their closest `hits`), as
/// [`Surface`]s by component, and each one's BSDF ([`Bsdf::at`]). The triangles' corners are
/// loaded lane by lane; the point (1 − u − v) a + u b + v c, ω_o = −d/|d|, the winding normal
/// (b − a) × (c − a) normalized, its orientation towards ω_o and the offset scale run over the
/// lanes; per lane again only the loads that depend on the mesh (vertex normals and colours,
/// the material) and the double-precision normal of a degenerate triangle.
#[inline(always)]
pub(super) fn set_up<const W: usize>(
    scene: &Scene,
    rays: &RayLanes<W>,
    hits: &HitLanes<W>,
    live: Mask<W>,
) -> (SurfaceLanes<W>, BsdfLanes<W>) {
    let zero = V3s::<W>::default();
    let (mut a, mut b, mut c) = (zero, zero, zero);
    let mut mirrored = Mask::<W>::splat(false);
    for l in 0..W {
        if live.get(l) {
            let (inst, prim) = (hits.inst[l], hits.prim[l]);
            let t = scene.geometry.world_triangle(inst, prim);
            a.set_lane(l, t[0]);
            b.set_lane(l, t[1]);
            c.set_lane(l, t[2]);
            mirrored.set(l, scene.geometry.get(inst).1.is_mirrored());
        }
    }
    let (u, v) = (F32s(hits.u), F32s(hits.v));
    let one = F32s::splat(1.0);
    let p = a.scale(one - u - v) + b.scale(u) + c.scale(v);
    let d = V3s::new(F32s(rays.d[0]), F32s(rays.d[1]), F32s(rays.d[2]));
    let d = d.scale(one / d.dot(d).sqrt());
    let wo = V3s::new(-d.x, -d.y, -d.z);
    // The unit winding normal in single precision ([`crate::scene::geometric_normal_f32`]).
    let n = cross(b - a, c - a);
    let len2 = n.dot(n);
    let mut ng_raw = n.scale(one / len2.sqrt());
    let ok = Mask::from_bools(len2.0.map(|x| x > f32::MIN_POSITIVE && x.is_finite()));
    let redo = live & !ok;
    if redo.any() {
        for l in 0..W {
            if redo.get(l) {
                let t = [a.lane(l), b.lane(l), c.lane(l)];
                ng_raw.set_lane(l, geometric_normal_f64(t));
            }
        }
    }
    let facing = ng_raw.dot(wo).ge(F32s::splat(0.0));
    let front = Mask(std::array::from_fn(|l| facing.0[l] ^ mirrored.0[l]));
    let flip = F32s::select(facing, one, -one);
    let ng = ng_raw.scale(flip);
    // The triangle's scale: its largest |coordinate| ([`crate::geometry::triangle_scale`]).
    let abs = |q: V3s<W>| V3s::new(q.x.abs(), q.y.abs(), q.z.abs());
    let (aa, ab, ac) = (abs(a), abs(b), abs(c));
    let big = |x: F32s<W>, y: F32s<W>| F32s::select(x.gt(y), x, y);
    let m = V3s::new(big(aa.x, ab.x), big(aa.y, ab.y), big(aa.z, ab.z));
    let m = V3s::new(big(m.x, ac.x), big(m.y, ac.y), big(m.z, ac.z));
    let scale = big(big(m.x, m.y), m.z);
    let mut ns = ng;
    let mut bsdf = BsdfLanes::default();
    for l in 0..W {
        if !live.get(l) {
            continue;
        }
        let (inst, prim) = (hits.inst[l], hits.prim[l]);
        let (mesh, _) = scene.geometry.get(inst);
        if mesh.normals().is_some() {
            let n = scene.shading_normal_at(inst, prim, u.0[l], v.0[l]);
            ns.set_lane(l, n * if n.dot(ng.lane(l)) < 0.0 { -1.0 } else { 1.0 });
        }
        let m = scene.material_at(inst, prim);
        let kd = match mesh.colors() {
            Some(col) => {
                let [i0, i1, i2] = mesh.indices()[prim as usize];
                let (u, v) = (u.0[l], v.0[l]);
                (1.0 - u - v) * col[i0 as usize] + u * col[i1 as usize] + v * col[i2 as usize]
            }
            None => m.kd,
        };
        bsdf.kd.set_lane(l, kd);
        bsdf.ks.set_lane(l, m.ks);
        bsdf.exponent.0[l] = m.ns.max(0.0);
        bsdf.glossy.set(l, m.ks != Vec3::ZERO);
        bsdf.black.set(l, kd == Vec3::ZERO && m.ks == Vec3::ZERO);
    }
    bsdf.n = ns;
    let s = SurfaceLanes {
        p,
        ng,
        ns,
        wo,
        scale,
        prim: U32s(hits.prim),
        inst: U32s(hits.inst),
        front,
    };
    (s, bsdf)
}

/// The shading point of one hit ([`Surface::new`]): [`set_up`] at W = 1, with the vertex colour
/// as the albedo where the mesh has colours.
#[inline]
pub(crate) fn surface(scene: &Scene, ray: &Ray, hit: &Hit) -> Surface {
    let mut rays = RayLanes::<1>::default();
    rays.set(0, ray);
    let mut hits = HitLanes::<1>::default();
    hits.set(0, Some(*hit));
    let (s, bsdf) = set_up(scene, &rays, &hits, Mask::splat(true));
    let colored = scene.geometry.get(hit.inst_id).0.colors().is_some();
    Surface {
        albedo: colored.then(|| bsdf.kd.lane(0)),
        ..s.lane(0)
    }
}

/// a × b, in glam's order of operations.
#[inline(always)]
fn cross<const W: usize>(a: V3s<W>, b: V3s<W>) -> V3s<W> {
    V3s::new(
        a.y * b.z - b.y * a.z,
        a.z * b.x - b.z * a.x,
        a.x * b.y - b.x * a.y,
    )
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
        if live.get(l) && s.front.get(l) {
            if let Some(e) = ctx.scene.emitter_at(s.inst.0[l], s.prim.0[l]) {
                le.set_lane(l, e.le);
            }
        }
    }
    le
}

/// The origin of every ray leaving the shading points: p offset off the surface, relative to its
/// triangle's scale (as [`Surface::spawn_origin`]).
#[inline(always)]
pub(super) fn spawn_origin<const W: usize>(s: &SurfaceLanes<W>) -> V3s<W> {
    offset_lanes(s.p, s.ng, s.scale)
}

/// The rays from `o` along `d` over t in [0, `tfar`], for one packet query.
#[inline(always)]
pub(super) fn rays<const W: usize>(o: V3s<W>, d: V3s<W>, tfar: f32) -> RayLanes<W> {
    RayLanes {
        o: [o.x.0, o.y.0, o.z.0],
        d: [d.x.0, d.y.0, d.z.0],
        tnear: [0.0; W],
        tfar: [tfar; W],
    }
}

/// [`crate::geometry::offset_ray_origin_scaled`] of each lane.
#[inline(always)]
pub(super) fn offset_lanes<const W: usize>(p: V3s<W>, n: V3s<W>, scale: F32s<W>) -> V3s<W> {
    let [x, y, z] = offset_ray_origin_lanes([p.x.0, p.y.0, p.z.0], [n.x.0, n.y.0, n.z.0], scale.0);
    V3s::new(F32s(x), F32s(y), F32s(z))
}

/// The lanes `live` above whose horizon some light may lie
/// ([`crate::integrator::LightSampler::any_above`]).
#[inline(always)]
pub(super) fn lit<const W: usize>(ctx: &Context, s: &SurfaceLanes<W>, live: Mask<W>) -> Mask<W> {
    if ctx.lights.is_empty() {
        return Mask::splat(false);
    }
    live & ctx.lights.any_above(s.p, s.ng, s.scale)
}
