//! Path tracing with next-event estimation (Kajiya 1986; Veach 1997 ch. 10): a camera path
//! bounces by sampling the BSDF, and at every vertex the chosen direct-light estimator adds
//! the light that reaches it straight from the emitters. Emission is counted where the camera
//! ray hits an emitter; emitters reached by a continuation ray are not counted again, since the
//! direct estimate at the previous vertex already holds them (the `mis` estimator weighs its
//! own BSDF samples). Instead of the lecture's N^k ray tree, one path per camera sample.
//! Russian roulette after [`RR_START_DEPTH`] bounces keeps the estimator unbiased: a path
//! survives with probability q = min(1, max channel of the throughput) and is reweighted by 1/q.

use super::direct::connect::spawn_origin;
use super::{direct, Bsdf, Context, Stats, Surface};
use crate::geometry::{Hit, Ray};
use crate::sampling::Rng;
use glam::Vec3;

/// Bounces before Russian roulette may end a path: early vertices carry most of the light.
pub const RR_START_DEPTH: u32 = 3;

/// Radiance along `ray` with paths of at most `settings.max_depth` reflections
/// (1 = direct light only).
pub fn li(ctx: &Context, ray: &Ray, rng: &mut Rng, stats: &mut Stats) -> Vec3 {
    let hit = ctx.tracer.intersect(ray);
    li_from_hit(ctx, ray, hit, rng, stats)
}

/// [`li`] for a camera ray already traced (the render loop traces a tile's camera rays in
/// packets): `hit` is the closest hit of `ray`.
pub fn li_from_hit(
    ctx: &Context,
    ray: &Ray,
    hit: Option<Hit>,
    rng: &mut Rng,
    stats: &mut Stats,
) -> Vec3 {
    stats.camera_rays += 1;
    let Some(hit) = hit else {
        stats.camera_misses += 1;
        return Vec3::ZERO;
    };
    let mut s = Surface::new(ctx.scene, ray, &hit);
    let mut l = s.le(ctx.scene);
    let mut beta = Vec3::ONE;
    let max_depth = ctx.settings.max_depth;
    for depth in 0..max_depth {
        let bsdf = Bsdf::new(ctx.scene.material_of(s.prim), s.ns);
        if bsdf.is_black() {
            stats.skipped_shading_points += 1;
            stats.paths_ended_black += 1;
            break;
        }
        l += beta * direct::estimate(ctx, &s, rng, stats);
        if depth + 1 == max_depth {
            break;
        }
        let u_lobe = rng.next_f32();
        let u = rng.next_2d();
        let Some(bs) = bsdf.sample(s.wo, u_lobe, u, ctx.settings.onb) else {
            stats.paths_ended_zero_throughput += 1;
            break;
        };
        let cos = bs.wi.dot(s.ns);
        if bs.wi.dot(s.ng) <= 0.0 || cos <= 0.0 || bs.f == Vec3::ZERO {
            stats.paths_ended_zero_throughput += 1;
            break;
        }
        beta *= bs.f * (cos / bs.pdf);
        if depth + 1 >= RR_START_DEPTH && ctx.settings.russian_roulette {
            let q = beta.max_element().min(1.0);
            if rng.next_f32() >= q {
                stats.paths_ended_roulette += 1;
                break;
            }
            beta /= q;
        }
        stats.bounce_rays += 1;
        let next = Ray::new(spawn_origin(ctx.scene, &s), bs.wi);
        let Some(hit): Option<Hit> = ctx.tracer.intersect(&next) else {
            break;
        };
        s = Surface::new(ctx.scene, &next, &hit);
    }
    l
}
