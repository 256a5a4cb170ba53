//! Lecture method 5: points on the emitters, in the area measure. A light is chosen with
//! probability P(e) ∝ power, a point y on its triangle uniformly (β = (1−u2)√u1, γ = u2√u1,
//! GI Compendium eq 18), so p_A(y) = P(e)/A_e and
//! L ≈ (1/N) Σ L_e f_r V |cos θ| |cos θ_y| / d² / p_A(y).
//! Point lights (a delta in position) contribute I f_r V |cos θ| / d² / P(light).

use super::area_lanes;
use super::connect::LightPoint;
use super::shadow::{Occlusion, ShadowSink};
use crate::integrator::{Bsdf, Context, LightRef, Stats, Surface};
use crate::sampling::{sample_uniform_triangle, triangle_point, SampleStream};
use glam::{Vec2, Vec3};

/// One light sample from `u` (the light choice reused as the point's first coordinate): the
/// point and its density (area measure for emitters, the selection probability alone for point
/// lights).
#[inline(always)]
pub fn sample_light_point(ctx: &Context, u: Vec2) -> Option<(LightPoint, f32)> {
    let (light, pmf, u) = ctx.lights.sample_2d(u)?;
    Some(light_point(ctx, light, pmf, u))
}

/// The point `u` picks on the chosen `light` (selected with probability `pmf`), and its density:
/// uniform in the emitter's area, p_A = P(e)/A_e; a point light is its own position (density
/// `pmf`, a delta in position).
#[inline(always)]
pub fn light_point(ctx: &Context, light: LightRef, pmf: f32, u: Vec2) -> (LightPoint, f32) {
    match light {
        LightRef::Emitter(i) => {
            let e = &ctx.scene.emitters[i as usize];
            let (b, g) = sample_uniform_triangle(u);
            let y = triangle_point(e.p[0], e.p[1], e.p[2], b, g);
            (LightPoint::on_emitter(e, y), pmf / e.area)
        }
        LightRef::Point(i) => {
            let l = &ctx.scene.point_lights[i as usize];
            (
                LightPoint {
                    y: l.position,
                    n: None,
                    emission: l.intensity,
                    prim: None,
                    scale: 0.0,
                },
                pmf,
            )
        }
    }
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
    area_lanes::estimate(vis.sink.isa(), ctx, s, bsdf, stream, stats, vis);
    Vec3::ZERO
}
