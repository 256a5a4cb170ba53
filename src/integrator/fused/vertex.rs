//! The path loop over a packet of W paths (Kajiya 1986; Veach 1997 ch. 10), for every
//! direct-light estimator, with emitter triangles and point lights, Lambert + Phong. The path
//! state (β, L, the ray, the depth, the previous vertex's MIS terms, the active mask) lives in
//! lane variables of [`paths`]; at each vertex:
//!
//! 1. L += β L_e where the camera ray hits an emitter, or, where the ray is MIS's first BSDF
//!    sample at the previous vertex, β L_e w_bsdf / N ([`super::mis::emitter_reached`]);
//!    emitters that a continuation ray reaches are not counted otherwise, since the direct
//!    estimate at the previous vertex holds them;
//! 2. the shading points and their BSDFs ([`super::shading::set_up`]);
//! 3. direct light, L += β L_r: N light samples per lane, each one's occlusion ray written
//!    straight into an occlusion packet of W lanes ([`super::light`]), and with MIS its BSDF
//!    strategy's samples ([`super::mis::bsdf_strategy`]); or the lecture's direction estimators,
//!    each lane's N rays from its shading point W at a time ([`estimate_directions`]);
//! 4. the BSDF sample ω_i, β *= f_r |cos θ| / p, Russian roulette after
//!    [`RR_START_DEPTH`] bounces (survival q = min(1, max β), β /= q, which keeps the estimator
//!    unbiased), and the next ray written into the packet's lanes for one closest-hit query.
//!
//! Each lane draws its numbers from its own stream in a fixed order (its estimator's, then the
//! continuation's; each request computed for all lanes together by [`get_2d_lanes`] and
//! [`get_1d_lanes`]), and every lane's arithmetic is the same for any W, so the image does not
//! depend on W.

#![allow(clippy::needless_range_loop)]

use super::light::{self, ShadowLanes, SHADOW_MARGIN};
use super::mis::{self, SharedSample};
use super::shading::{self, BsdfLanes, SurfaceLanes};
use crate::accel::{HitLanes, PacketQuery, RayLanes, Width};
use crate::dataset::LayerTile;
use crate::integrator::direct::estimate_directions;
use crate::integrator::{Context, DirectMethod, Stats};
use crate::sampling::{get_1d_lanes, get_2d_lanes, Batch, SampleStream};
use crate::simd::lanes::{F32s, Mask, V3s};
use glam::Vec3;

/// Bounces before Russian roulette may end a path: early vertices carry most of the light.
pub const RR_START_DEPTH: u32 = 3;

/// The first-hit layers of a packet's camera samples and the pixels (x, y) of its lanes.
pub type FirstHits<'a, const W: usize> = (&'a mut LayerTile, (&'a [u32], &'a [u32]));

/// The radiance along each of the camera rays `rays` of lanes `0..n`, each lane drawing from
/// its stream; with `first_hits`, the camera hits are added to the layers at the pixels given.
#[inline(always)]
pub fn paths<const W: usize>(
    ctx: &Context,
    mut rays: RayLanes<W>,
    streams: &mut [SampleStream; W],
    n: usize,
    (stats, mut first_hits): (&mut Stats, Option<FirstHits<W>>),
) -> [Vec3; W]
where
    Width<W>: PacketQuery<W>,
{
    let settings = &ctx.settings;
    let max_depth = settings.max_depth;
    let mis = settings.direct.is_mis();
    let mut active = Mask::first(n);
    let mut hits = HitLanes::<W>::default();
    Width::<W>::intersect(ctx.tracer, &rays, &active.bools(), &mut hits, true);
    stats.camera_rays += n as u64;
    let mut l = V3s::<W>::default();
    let mut beta = V3s::<W>::splat(Vec3::ONE);
    let mut shared = SharedSample::default();
    let zero = F32s::splat(0.0);
    let mut depth = 0;
    loop {
        let live = active & Mask::from_bools(hits.hit);
        if depth == 0 {
            stats.camera_misses += (active & !live).count();
        }
        active = live;
        if !active.any() {
            break;
        }
        let (s, bsdf) = shading::set_up(ctx.scene, &rays, &hits, active);
        // The camera hits go to the first-hit layers: shading normal and diffuse albedo.
        if let Some((layers, (xs, ys))) = first_hits.take() {
            for k in 0..n {
                if active.get(k) {
                    let (ns, kd) = (s.ns.lane(k), bsdf.kd.lane(k));
                    layers.add_hit(xs[k], ys[k], ns, kd);
                }
            }
        }
        // 1. Emission: seen by the camera, or reached by MIS's BSDF sample at the vertex before.
        if depth == 0 {
            l = l + shading::emission(ctx, &s, active);
        } else if (shared.on & active).any() {
            let d = V3s::new(F32s(rays.d[0]), F32s(rays.d[1]), F32s(rays.d[2]));
            l = l + mis::emitter_reached(ctx, &s, d, (beta, &shared), active);
        }
        if depth >= max_depth {
            break;
        }
        let black = active & bsdf.black;
        stats.skipped_shading_points += black.count();
        stats.paths_ended_black += black.count();
        active = active & !bsdf.black;
        if !active.any() {
            break;
        }
        // 3. Direct light at the lanes with a light above their horizon.
        let lit = shading::lit(ctx, &s, active);
        stats.skipped_shading_points += (active & !lit).count();
        let lit = if settings.samples == 0 {
            Mask::splat(false)
        } else {
            lit
        };
        let last = depth + 1 == max_depth;
        // With MIS the continuation doubles as the estimator's first BSDF sample.
        let share = mis && !last;
        let origin = shading::spawn_origin(&s);
        let vertex = Vertex {
            ctx,
            s: &s,
            bsdf: &bsdf,
            origin,
            beta,
        };
        let next = if last { Mask::splat(false) } else { active };
        let (ld, u) = vertex.direct(streams, lit, share, next, stats);
        l = l + ld;
        if last {
            break;
        }
        // 4. The BSDF sample, β *= f_r |cos θ| / p, Russian roulette.
        let bs = bsdf.sample(s.wo, u, settings.onb, active);
        let cos = bs.wi.dot(s.ns);
        let mut go = bs.valid & !(bs.wi.dot(s.ng).le(zero) | cos.le(zero) | bs.f.is_zero());
        stats.paths_ended_zero_throughput += (active & !go).count();
        beta = V3s::select(go, beta * bs.f.scale(cos / bs.pdf), beta);
        if depth + 1 >= RR_START_DEPTH && settings.russian_roulette {
            let q = beta.max_element().min(F32s::splat(1.0));
            let survive = go & get_1d_lanes(streams, go).lt(q);
            stats.paths_ended_roulette += (go & !survive).count();
            go = survive;
            beta = V3s::select(go, beta.divided_by(q), beta);
        }
        stats.bounce_rays += go.count();
        depth += 1;
        shared = SharedSample {
            on: go & lit & Mask::splat(share),
            p: s.p,
            pdf: bs.pdf,
        };
        rays = shading::rays(origin, bs.wi, f32::INFINITY);
        active = go;
        if !active.any() {
            break;
        }
        Width::<W>::intersect(ctx.tracer, &rays, &active.bools(), &mut hits, false);
    }
    std::array::from_fn(|k| l.lane(k))
}

/// What the direct light of one vertex reads.
struct Vertex<'a, const W: usize> {
    ctx: &'a Context<'a>,
    s: &'a SurfaceLanes<W>,
    bsdf: &'a BsdfLanes<W>,
    origin: V3s<W>,
    beta: V3s<W>,
}

impl<const W: usize> Vertex<'_, W>
where
    Width<W>: PacketQuery<W>,
{
    /// The direct light at the lanes `lit` (β times the estimate, counted in `stats`), and the
    /// numbers of the continuation's BSDF sample at the lanes `next`, each lane's drawn after its
    /// estimator's. `share`: MIS leaves its first BSDF sample to the continuation.
    #[inline(always)]
    fn direct(
        &self,
        streams: &mut [SampleStream; W],
        lit: Mask<W>,
        share: bool,
        next: Mask<W>,
        stats: &mut Stats,
    ) -> (V3s<W>, (F32s<W>, F32s<W>)) {
        let ctx = self.ctx;
        let n = ctx.settings.samples;
        let mis = ctx.settings.direct.is_mis();
        // The lanes whose BSDF strategy has samples of its own, from the first it keeps.
        let own_bsdf = if mis && (!share || n > 1) {
            lit
        } else {
            Mask::splat(false)
        };
        let first = u32::from(share);
        let mut ld = V3s::<W>::default();
        if ctx.settings.direct.is_direction_only() {
            // The lecture's direction estimators: each lit lane's N rays from its shading point,
            // W at a time.
            for k in 0..W {
                if lit.get(k) {
                    let (s, bsdf) = (self.s.lane(k), self.bsdf.lane(k));
                    let l = estimate_directions::<W>(ctx, &s, &bsdf, n, &mut streams[k], stats);
                    ld.set_lane(k, self.beta.lane(k) * l);
                }
            }
            return (ld, get_2d_lanes(streams, next));
        }
        if n == 1 {
            // One 2D request each for the light sample, the BSDF strategy's and the
            // continuation's, in each lane's draw order.
            let u = get_2d_lanes(streams, lit);
            let ub = get_2d_lanes(streams, own_bsdf);
            let next = get_2d_lanes(streams, next);
            if lit.any() {
                ld = ld + self.light_sample(u, lit, stats);
            }
            if own_bsdf.any() {
                ld = ld + self.bsdf_sample(ub, own_bsdf, stats);
            }
            return (ld, next);
        }
        let mut light_batch: [Option<Batch>; W] = [None; W];
        let mut bsdf_batch: [Option<Batch>; W] = [None; W];
        for k in 0..W {
            if lit.get(k) {
                light_batch[k] = Some(streams[k].batch(n));
            }
            if own_bsdf.get(k) {
                bsdf_batch[k] = Some(streams[k].batch(n));
            }
        }
        let draw = |streams: &mut [SampleStream; W], batch: &[Option<Batch>; W], i: u32| {
            let (mut x, mut y) = (F32s::splat(0.0), F32s::splat(0.0));
            for k in 0..W {
                if let Some(b) = batch[k] {
                    let u = streams[k].batch_2d(b, i);
                    (x.0[k], y.0[k]) = (u.x, u.y);
                }
            }
            (x, y)
        };
        if lit.any() {
            for i in 0..n {
                let u = draw(streams, &light_batch, i);
                ld = ld + self.light_sample(u, lit, stats);
            }
        }
        if own_bsdf.any() {
            for i in first..n {
                let u = draw(streams, &bsdf_batch, i);
                ld = ld + self.bsdf_sample(u, own_bsdf, stats);
            }
        }
        (ld, get_2d_lanes(streams, next))
    }

    /// One light sample at each lane `on` from its numbers `u`, by the settings' estimator, and
    /// its occlusion packet: β (1/N) w where unoccluded.
    #[inline(always)]
    fn light_sample(&self, u: (F32s<W>, F32s<W>), on: Mask<W>, stats: &mut Stats) -> V3s<W> {
        let ctx = self.ctx;
        let (s, bsdf) = (self.s, self.bsdf);
        let lights = light::choose(ctx, s, on, u);
        let at = (self.origin, self.beta, ctx.settings.samples);
        let shadow = match ctx.settings.direct {
            DirectMethod::Area => light::area(&lights, s, bsdf, at, on, stats),
            m => {
                let strategy = (m.is_mis(), m.spherical_light_samples());
                light::solid_angle(&lights, s, bsdf, at, on, strategy, stats)
            }
        };
        self.unoccluded(&shadow)
    }

    /// `shadow`'s values where its rays are unoccluded: one occlusion packet of W lanes.
    #[inline(always)]
    fn unoccluded(&self, shadow: &ShadowLanes<W>) -> V3s<W> {
        if !shadow.carries.any() {
            return V3s::default();
        }
        let rays = shading::rays(self.origin, shadow.d, 1.0 - SHADOW_MARGIN);
        let mut occluded = [false; W];
        Width::<W>::occluded(
            self.ctx.tracer,
            &rays,
            &shadow.carries.bools(),
            &mut occluded,
            false,
        );
        let seen = shadow.carries & !Mask::from_bools(occluded);
        V3s::select(seen, shadow.value, V3s::default())
    }

    /// One BSDF-strategy sample of MIS at each lane `on` ([`mis::bsdf_strategy`]).
    #[inline(always)]
    fn bsdf_sample(&self, u: (F32s<W>, F32s<W>), on: Mask<W>, stats: &mut Stats) -> V3s<W> {
        let at = (self.origin, self.beta);
        mis::bsdf_strategy(self.ctx, (self.s, self.bsdf), at, u, on, stats)
    }
}
