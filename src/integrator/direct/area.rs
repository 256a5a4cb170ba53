//! Lecture method 5: points on the emitters, in the area measure. A light is chosen with
//! probability P(e) ∝ power, a point y on its triangle uniformly (β = (1−u2)√u1, γ = u2√u1,
//! GI Compendium eq 18), so p_A(y) = P(e)/A_e and
//! L ≈ (1/N) Σ L_e f_r V |cos θ| |cos θ_y| / d² / p_A(y).
//! Point lights (a delta in position) contribute I f_r V |cos θ| / d² / P(light).

use super::connect::{prepare, visible, LightPoint};
use super::{geometry_weight, mean_radiance};
use crate::integrator::{Bsdf, Context, LightRef, Stats, Surface};
use crate::sampling::{sample_uniform_triangle, triangle_point, Rng};
use glam::{DVec3, Vec2, Vec3};

/// One light sample: the point and its density (area measure for emitters, the selection
/// probability alone for point lights).
#[inline]
pub fn sample_light_point(ctx: &Context, rng: &mut Rng) -> Option<(LightPoint, f32)> {
    let (light, pmf) = ctx.lights.sample(rng.next_f32())?;
    Some(light_point(ctx, light, pmf, rng.next_2d()))
}

/// The point `u` picks on the chosen `light` (selected with probability `pmf`), and its density:
/// uniform in the emitter's area, p_A = P(e)/A_e; a point light is its own position (density
/// `pmf`, a delta in position).
#[inline]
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
                },
                pmf,
            )
        }
    }
}

pub fn estimate(
    ctx: &Context,
    s: &Surface,
    bsdf: &Bsdf,
    n: u32,
    rng: &mut Rng,
    stats: &mut Stats,
) -> Vec3 {
    if n == 0 {
        return Vec3::ZERO;
    }
    let mut sum = DVec3::ZERO;
    for _ in 0..n {
        let Some((light, pdf)) = sample_light_point(ctx, rng) else {
            break;
        };
        let Some(c) = prepare(s, bsdf, &light, stats) else {
            continue;
        };
        if visible(ctx, s, &light, stats) {
            sum += geometry_weight(c.le_f, c.cos_theta, c.cos_light, c.dist2, pdf);
        }
    }
    mean_radiance(sum, n)
}
