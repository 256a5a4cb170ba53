//! Lecture method 5: points on the emitters, in the area measure. A light is chosen with
//! probability P(e) ∝ power, a point y on its triangle uniformly (β = (1−u2)√u1, γ = u2√u1,
//! GI Compendium eq 18), so p_A(y) = P(e)/A_e and
//! L ≈ (1/N) Σ L_e f_r V |cos θ| |cos θ_y| / d² / p_A(y).
//! Point lights (a delta in position) contribute I f_r V |cos θ| / d² / P(light).

use super::area_lanes::{self, connect, count, load_light, weigh, Chunk, CARRIES};
use super::connect::SHADOW_MARGIN;
use super::connect::{light_point, LightPoint};
use super::shadow::{Occlusion, ShadowSink};
use crate::geometry::Ray;
use crate::integrator::{Bsdf, Context, Stats, Surface};
use crate::sampling::{Batch, SampleStream};
use crate::simd::{lane3, set3, Isa};
use glam::{Vec2, Vec3};

/// One light sample from `u` (the light choice reused as the point's first coordinate): the
/// point and its density (area measure for emitters, the selection probability alone for point
/// lights).
#[inline(always)]
pub fn sample_light_point(ctx: &Context, u: Vec2) -> Option<(LightPoint, f32)> {
    let (light, pmf, u) = ctx.lights.sample_2d(u)?;
    Some(light_point(ctx, light, pmf, u))
}

/// Queues the N light samples' occlusion tests in `vis`; adds nothing without a ray. The samples
/// run in lanes ([`super::area_lanes`]), with the instruction set the sink names: a shading
/// point's N together, or, for a small N and a sink that keeps them, with the other paths'
/// samples when the sink is flushed.
pub fn estimate<S: ShadowSink>(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    stream: &mut SampleStream,
    stats: &mut Stats,
    vis: &mut Occlusion<'_, S>,
) -> Vec3 {
    if vis.n < area_lanes::MIN_LANES {
        let (beta, n) = (vis.beta, vis.n);
        if let Some((deferred, slot)) = vis.sink.deferred() {
            deferred.push(ctx, s, bsdf, stream, (beta, n, slot));
            return Vec3::ZERO;
        }
    }
    estimate_lanes(vis.sink.isa(), ctx, s, bsdf, stream, stats, vis);
    Vec3::ZERO
}

/// The N light samples of the shading point `s`, queued in `vis` ([`estimate`]), with the lanes
/// ([`area_lanes`]) compiled for `isa`.
fn estimate_lanes<S: ShadowSink>(
    isa: Isa,
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    stream: &mut SampleStream,
    stats: &mut Stats,
    vis: &mut Occlusion<'_, S>,
) {
    let batch = stream.batch(vis.n);
    if ctx.lights.is_empty() {
        return;
    }
    isa.run(AreaLanes {
        ctx,
        s,
        bsdf,
        stream,
        stats,
        vis,
        batch,
    });
}

/// [`estimate_lanes`]' work, run by [`Isa::run`].
struct AreaLanes<'a, 'b, S: ShadowSink> {
    ctx: &'a Context<'a>,
    s: &'a Surface,
    bsdf: &'a Bsdf,
    stream: &'a mut SampleStream,
    stats: &'a mut Stats,
    vis: &'a mut Occlusion<'b, S>,
    batch: Batch,
}

impl<S: ShadowSink> pulp::WithSimd for AreaLanes<'_, '_, S> {
    type Output = ();

    #[inline(always)]
    fn with_simd<T: pulp::Simd>(self, _simd: T) {
        let AreaLanes {
            ctx,
            s,
            bsdf,
            stream,
            stats,
            vis,
            batch,
        } = self;
        // Chunks on the stack (one behind a reference, a reused one, was not vectorized); of one
        // lane for small N (see `MIN_LANES`).
        if vis.n >= area_lanes::MIN_LANES {
            let mut chunk = Chunk::<{ area_lanes::LANES }>::new();
            run(ctx, s, bsdf, stream, stats, vis, batch, &mut chunk);
        } else {
            let mut chunk = Chunk::<1>::new();
            run(ctx, s, bsdf, stream, stats, vis, batch, &mut chunk);
        }
    }
}

/// The chunks of N light samples of one shading point.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn run<S: ShadowSink, const L: usize>(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    stream: &mut SampleStream,
    stats: &mut Stats,
    vis: &mut Occlusion<'_, S>,
    batch: Batch,
    c: &mut Chunk<L>,
) {
    let n = vis.n;
    let origin = super::connect::spawn_origin(s);
    let mut k = 0;
    while k < n {
        let m = ((n - k) as usize).min(L);
        let [ux, uy] = &mut c.u;
        stream.batch_points(batch, k, (&mut ux[..m], &mut uy[..m]));
        for l in 0..m {
            let u = Vec2::new(c.u[0][l], c.u[1][l]);
            load_light(ctx, (s.inst, s.prim), u, l, c);
        }
        connect(s, bsdf, m, c);
        if bsdf.has_glossy() {
            for l in 0..m {
                if c.status[l] == CARRIES {
                    let f = bsdf.f(s.wo, lane3(&c.wi, l));
                    set3(&mut c.f, l, f);
                }
            }
        }
        weigh(vis.beta, n, origin, m, c);
        for l in 0..m {
            if count(c.status[l], stats) {
                let ray = Ray::segment(origin, lane3(&c.d, l), 0.0, 1.0 - SHADOW_MARGIN);
                vis.sink.push(ray, lane3(&c.value, l));
            }
        }
        k += m as u32;
    }
}
