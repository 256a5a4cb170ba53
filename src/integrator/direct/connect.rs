//! Connecting a shading point p to a point y on a light: the area form of the direct integral,
//! L_e f_r G with G(p, y) = V(p, y) |cos θ| |cos θ_y| / d²(p, y) (for a point light of intensity
//! I: I f_r |cos θ| / d²). Every case in which the sample cannot carry light is decided before
//! the occlusion ray, and counted: the light faces away, the receiver faces away, the point is
//! on the receiver's own triangle, or L_e f_r is zero. Here too: the point a light sample picks on
//! its light ([`light_point`], uniform in an emitter triangle's area, GI Compendium eq 18), which
//! the area estimator and the solid-angle strategy's area fallback share.

use crate::geometry::{offset_ray_origin_scaled, Ray};
use crate::integrator::{Bsdf, Context, LightRef, Stats, Surface};
use crate::sampling::{sample_uniform_triangle, triangle_point};
use crate::scene::Emitter;
use glam::{Vec2, Vec3};

/// Shadow rays stop this fraction of the distance short of the light point, so that the light's
/// own triangle (or one touching it) never occludes the sample. Relative, hence scale-free.
pub const SHADOW_MARGIN: f32 = 1e-4;

/// A sampled point on a light.
#[derive(Clone, Copy, Debug)]
pub struct LightPoint {
    pub y: Vec3,
    /// Unit normal of the emitting side; `None` for a point light.
    pub n: Option<Vec3>,
    /// Radiance L_e (area light) or intensity I (point light).
    pub emission: Vec3,
    /// The emitter's (instance, triangle), to skip samples on the receiver's own triangle.
    pub prim: Option<(u32, u32)>,
    /// Scale of the emitter's triangle, to offset the shadow ray's end off it (unused for a
    /// point light).
    pub scale: f32,
}

impl LightPoint {
    /// The point `y` on emitter triangle `e`.
    #[inline(always)]
    pub fn on_emitter(e: &Emitter, y: Vec3) -> Self {
        Self {
            y,
            n: Some(e.n),
            emission: e.le,
            prim: Some((e.instance, e.prim)),
            scale: e.scale,
        }
    }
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

/// One light sample from `u` (the light choice reused as the point's first coordinate): the
/// point and its density (area measure for emitters, the selection probability alone for point
/// lights).
#[inline(always)]
pub fn sample_light_point(ctx: &Context, u: Vec2) -> Option<(LightPoint, f32)> {
    let (light, pmf, u) = ctx.lights.sample_2d(u)?;
    Some(light_point(ctx, light, pmf, u))
}

/// The geometry of a connection that can carry light.
#[derive(Clone, Copy, Debug)]
pub struct Connection {
    /// Unit direction from p towards y.
    pub wi: Vec3,
    pub dist2: f32,
    pub cos_theta: f32,
    /// |cos θ_y| at the light (1 for a point light).
    pub cos_light: f32,
    /// L_e f_r (or I f_r): the integrand without the geometry term and visibility.
    pub le_f: Vec3,
}

/// The checks that need no ray. `None` (with the reason counted) when the sample carries no light.
#[inline(always)]
pub fn prepare(
    s: &Surface,
    bsdf: &Bsdf,
    light: &LightPoint,
    stats: &mut Stats,
) -> Option<Connection> {
    if light.prim == Some((s.inst, s.prim)) {
        stats.skipped_self += 1;
        return None;
    }
    let v = light.y - s.p;
    let dist2 = v.length_squared();
    if !(dist2 > 0.0 && dist2.is_finite()) {
        stats.skipped_self += 1;
        return None;
    }
    let wi = v / dist2.sqrt();
    let cos_light = match light.n {
        Some(n) => {
            let c = -n.dot(wi);
            if c <= 0.0 {
                stats.skipped_emitter_facing_away += 1;
                return None;
            }
            c
        }
        None => 1.0,
    };
    let cos_theta = wi.dot(s.ns);
    if cos_theta <= 0.0 || wi.dot(s.ng) <= 0.0 {
        stats.skipped_receiver_facing_away += 1;
        return None;
    }
    let le_f = light.emission * bsdf.f(s.wo, wi);
    if le_f == Vec3::ZERO {
        stats.skipped_zero_contribution += 1;
        return None;
    }
    Some(Connection {
        wi,
        dist2,
        cos_theta,
        cos_light,
        le_f,
    })
}

/// The origin of every ray leaving the shading point `s`: p offset off its surface, relative to
/// the scale of its triangle (see [`offset_ray_origin_scaled`]).
#[inline(always)]
pub fn spawn_origin(s: &Surface) -> Vec3 {
    offset_ray_origin_scaled(s.p, s.ng, s.scale)
}

/// The occlusion ray of V(p, y): from p (offset off its surface) to y (offset off the light),
/// stopping [`SHADOW_MARGIN`] short; `d` spans the whole segment, so `t` is a fraction of it.
#[inline(always)]
pub fn shadow_ray(s: &Surface, light: &LightPoint) -> Ray {
    let o = spawn_origin(s);
    let target = match light.n {
        Some(n) => offset_ray_origin_scaled(light.y, n, light.scale),
        None => light.y,
    };
    Ray::segment(o, target - o, 0.0, 1.0 - SHADOW_MARGIN)
}
