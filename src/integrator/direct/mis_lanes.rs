//! The light strategy of [`super::mis`] in lanes: solid-angle light samples (Arvo's spherical
//! triangle, [`super::light_sample`]) weighed by the power heuristic against the BSDF's density.
//!
//! A shading point's light samples wait in the shadow queue ([`MisDeferred`]) and run a lane per
//! sample across the tile's paths when it is flushed; for a sink that resolves at once the
//! estimator runs them through the same kernel straight away. Each chunk of [`LANES`] samples
//! runs in five passes:
//! 1. one at a time: the light choice (the alias table's data-dependent branch) and the loads of
//!    the chosen emitter triangle;
//! 2. over the lanes, in f64 where Arvo's method needs it: the spherical triangle, its solid
//!    angle and sampled direction ([`super::light_sample::spherical_point`], whose atan2 and
//!    sin_cos are polynomials), the point on the emitter (or, where the solid angle is too small
//!    or too close to a hemisphere for spherical sampling, the area fallback's point on the
//!    triangle and its density in solid angle), the connection checks
//!    ([`super::area_lanes::check`]) and the Lambert lobe's f_r and density;
//! 3. one at a time, and only for a glossy BSDF: f_r and the density with the Phong lobe;
//! 4. over the lanes: the power-heuristic weight, the sample's f64 weight, the radiance it adds
//!    and the shadow ray;
//! 5. one at a time: the counts and the shadow rays handed on. A point light's sample runs here
//!    through [`super::mis_terms::light_term`], the one-sample code.
//!
//! Every lane computes the one-sample functions' operations in their order, so a lane gives the
//! same bits as [`super::mis_terms::light_term`] would, and the rays are handed on in the order
//! the samples were queued.

use super::area_lanes::{
    check, count, load_light, Chunk, Queued, Receiver, ReceiverLanes, CARRIES, FALLBACK, LANES,
    NONE, ZERO,
};
use super::connect::{shadow_ray, spawn_origin, SHADOW_MARGIN};
use super::light_sample::{area_to_solid_angle, spherical_point};
use super::mis_terms::{bsdf_ray, bsdf_value, light_term};
use crate::geometry::{offset_ray_origin_scaled, Hit, Ray};
use crate::integrator::bounce::Bounce;
use crate::integrator::{bsdf_lanes, Bsdf, BsdfSample, Context, Stats, Surface};
use crate::sampling::{
    power_heuristic, sample_uniform_triangle, triangle_point, Batch, SampleStream,
};
use crate::simd::{for_lanes, lane3, set3, Isa};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// A shading point whose light samples wait in [`MisDeferred`].
#[derive(Clone, Copy, Debug)]
struct Waiting {
    /// For the one-sample code and the glossy pass.
    s: Surface,
    bsdf: Bsdf,
    receiver: Receiver,
    /// The shadow rays' origin (p offset off its surface).
    origin: Vec3,
    /// Path throughput β and the estimator's N.
    beta: Vec3,
    n: u32,
    /// The path the samples add to.
    slot: u32,
}

/// MIS light samples of many shading points, resolved together in lanes ([`resolve`]). Their
/// numbers are drawn when they are queued.
#[derive(Debug, Default)]
pub struct MisDeferred {
    points: Vec<Waiting>,
    /// (index into `points`, the sample's 2D number).
    samples: Vec<(u32, Vec2)>,
}

impl MisDeferred {
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Queues the `n` light samples of `s` (numbers from `batch`) for the path `slot`, whose
    /// throughput is `beta`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn push(
        &mut self,
        s: &Surface,
        bsdf: &Bsdf,
        stream: &mut SampleStream,
        batch: Batch,
        (beta, n, slot): (Vec3, u32, u32),
    ) {
        let index = self.points.len() as u32;
        self.points.push(Waiting {
            s: *s,
            bsdf: *bsdf,
            receiver: Receiver::new(s, bsdf),
            origin: spawn_origin(s),
            beta,
            n,
            slot,
        });
        for k in 0..n {
            self.samples.push((index, stream.batch_2d(batch, k)));
        }
    }
}

/// Resolves every sample of `deferred` in lanes compiled for `isa`, queues their shadow rays in
/// `out` and empties `deferred`.
pub(super) fn resolve(
    isa: Isa,
    ctx: &Context,
    deferred: &mut MisDeferred,
    stats: &mut Stats,
    out: &mut Queued,
) {
    isa.run(Resolve {
        ctx,
        deferred: &*deferred,
        stats,
        out,
    });
    deferred.points.clear();
    deferred.samples.clear();
}

/// [`resolve`]'s work, run by [`Isa::run`].
struct Resolve<'a> {
    ctx: &'a Context<'a>,
    deferred: &'a MisDeferred,
    stats: &'a mut Stats,
    out: &'a mut Queued,
}

/// The densities of a chunk's lanes: the light sample's (selection included) and the BSDF's.
struct Densities {
    light: [f32; LANES],
    bsdf: [f32; LANES],
}

/// Pass 2 for lane `l`: both of [`super::light_sample::sample`]'s points, the spherical one and
/// the area fallback's, and the one that applies.
#[inline(always)]
fn connect_lane(r: Receiver, l: usize, c: &mut Chunk<LANES>, pdf: &mut Densities) {
    let corners = [lane3(&c.p[0], l), lane3(&c.p[1], l), lane3(&c.p[2], l)];
    let n = lane3(&c.n, l);
    let u = Vec2::new(c.u[0][l], c.u[1][l]);
    let sp = spherical_point(&corners, n, r.p, u);
    let (beta, gamma) = sample_uniform_triangle(u);
    let on_triangle = triangle_point(corners[0], corners[1], corners[2], beta, gamma);
    let area_pdf = area_to_solid_angle(c.pmf[l] / c.area[l], n, r.p, on_triangle);
    let (y, light_pdf, valid) = if sp.applies {
        (sp.y, c.pmf[l] * sp.pdf, sp.valid)
    } else {
        (
            on_triangle,
            area_pdf,
            area_pdf.is_finite() && area_pdf > 0.0,
        )
    };
    let k = check(r, y, true, n, c.on_self[l]);
    c.status[l] = if !c.emitter[l] {
        FALLBACK
    } else if !valid {
        NONE
    } else {
        k.status
    };
    set3(&mut c.y, l, y);
    set3(&mut c.wi, l, k.wi);
    set3(&mut c.f, l, k.f);
    c.cos_theta[l] = k.cos_theta;
    pdf.light[l] = light_pdf;
    // Bsdf::pdf for the Lambert lobe alone (its diffuse probability is 1).
    let cos = k.wi.dot(r.bsdf_n);
    pdf.bsdf[l] = if cos <= 0.0 || r.wo_below {
        0.0
    } else {
        cos * FRAC_1_PI
    };
}

/// Pass 4 for lane `l`: L_e f_r (a zero one stops the sample), the power heuristic (a zero
/// weight stops it too), the weight L_e f_r w |cos θ| / p in f64, the radiance β (1/N) w it adds
/// and the shadow ray's direction from `origin` to y offset off the light.
#[inline(always)]
fn weigh_lane(beta: Vec3, n: u32, origin: Vec3, l: usize, c: &mut Chunk<LANES>, pdf: &Densities) {
    let le_f = lane3(&c.le, l) * lane3(&c.f, l);
    if c.status[l] == CARRIES && le_f == Vec3::ZERO {
        c.status[l] = ZERO;
    }
    let nf = n as f32;
    let w = power_heuristic(nf, pdf.light[l], nf, pdf.bsdf[l]);
    let weighted = w > 0.0;
    if c.status[l] == CARRIES && !weighted {
        c.status[l] = NONE;
    }
    let weight = super::geometry_weight(le_f, w * c.cos_theta[l], 1.0, 1.0, pdf.light[l]);
    let value: Vec3 = beta * super::mean_radiance(weight, n);
    set3(&mut c.value, l, value);
    let target = offset_ray_origin_scaled(lane3(&c.y, l), lane3(&c.n, l), c.scale[l]);
    set3(&mut c.d, l, target - origin);
}

impl pulp::WithSimd for Resolve<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<T: pulp::Simd>(self, _simd: T) {
        let Resolve {
            ctx,
            deferred,
            stats,
            out,
        } = self;
        let mut c = Chunk::<LANES>::new();
        let mut r = ReceiverLanes::new();
        let mut pdf = Densities {
            light: [0.0; LANES],
            bsdf: [0.0; LANES],
        };
        for chunk in deferred.samples.chunks(LANES) {
            let m = chunk.len();
            for (l, &(index, u)) in chunk.iter().enumerate() {
                let w = &deferred.points[index as usize];
                load_light(ctx, (w.s.inst, w.s.prim), u, l, &mut c);
                r.set_parts(l, index, &w.receiver, (w.origin, w.beta, w.n));
            }
            for_lanes!(m, LANES, |l| connect_lane(
                r.receiver(l),
                l,
                &mut c,
                &mut pdf
            ));
            for l in 0..m {
                let w = &deferred.points[r.point[l] as usize];
                if c.status[l] == CARRIES && w.bsdf.has_glossy() {
                    let wi = lane3(&c.wi, l);
                    set3(&mut c.f, l, w.bsdf.f(w.s.wo, wi));
                    pdf.bsdf[l] = w.bsdf.pdf(w.s.wo, wi);
                }
            }
            for_lanes!(m, LANES, |l| {
                weigh_lane(
                    lane3(&r.beta, l),
                    r.n[l],
                    lane3(&r.origin, l),
                    l,
                    &mut c,
                    &pdf,
                )
            });
            for (l, &(_, u)) in chunk.iter().enumerate() {
                let w = &deferred.points[r.point[l] as usize];
                if c.status[l] == FALLBACK {
                    // Occlusion::test's queueing, for the one-sample term.
                    let term = light_term(ctx, &w.s, &w.bsdf, u, w.n, stats);
                    if let Some((light, weight)) = term {
                        stats.shadow_rays += 1;
                        let value = w.beta * super::mean_radiance(weight, w.n);
                        out.push(shadow_ray(&w.s, &light), value, w.slot);
                    }
                } else if count(c.status[l], stats) {
                    let ray = Ray::segment(w.origin, lane3(&c.d, l), 0.0, 1.0 - SHADOW_MARGIN);
                    out.push(ray, lane3(&c.value, l), w.slot);
                }
            }
        }
    }
}

/// The BSDF strategy's samples of many shading points, resolved together by
/// [`resolve_bsdf`]: their directions drawn in lanes ([`crate::integrator::bsdf_lanes`]), their
/// rays traced as packets, and the emitters they reach weighed against the light strategy.
#[derive(Debug, Default)]
pub struct BsdfDeferred {
    samples: Vec<Bounce>,
    /// Path throughput β, the estimator's N and the path each sample adds to.
    paths: Vec<(Vec3, u32, u32)>,
    // Storage reused between flushes.
    drawn: Vec<Option<BsdfSample>>,
    rays: Vec<Ray>,
    traced: Vec<u32>,
    hits: Vec<Option<Hit>>,
}

impl BsdfDeferred {
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Queues the BSDF sample `b` for the path `slot`, whose throughput is `beta`, of an
    /// estimator of `n` samples.
    pub(super) fn push(&mut self, b: Bounce, (beta, n, slot): (Vec3, u32, u32)) {
        self.samples.push(b);
        self.paths.push((beta, n, slot));
    }
}

/// Resolves every sample of `deferred`: adds β (1/N) of each one's term to `radiance[slot]` and
/// empties `deferred` (keeping its storage).
pub(super) fn resolve_bsdf(
    isa: Isa,
    ctx: &Context,
    deferred: &mut BsdfDeferred,
    stats: &mut Stats,
    radiance: &mut [Vec3],
) {
    let d = deferred;
    d.drawn.clear();
    d.drawn.resize(d.samples.len(), None);
    bsdf_lanes::sample(isa, ctx.settings.onb, &d.samples, &mut d.drawn);
    d.rays.clear();
    d.traced.clear();
    for (k, (b, &bs)) in d.samples.iter().zip(&d.drawn).enumerate() {
        if let Some(ray) = bsdf_ray(&b.s, bs, stats) {
            d.rays.push(ray);
            d.traced.push(k as u32);
        }
    }
    d.hits.clear();
    d.hits.resize(d.rays.len(), None);
    ctx.tracer.intersect_batch(&d.rays, &mut d.hits, false);
    for ((ray, &hit), &k) in d.rays.iter().zip(&d.hits).zip(&d.traced) {
        let (b, bs) = (&d.samples[k as usize], d.drawn[k as usize]);
        let (beta, n, slot) = d.paths[k as usize];
        if let Some(v) = bsdf_value(ctx, &b.s, bs, n, ray, hit) {
            radiance[slot as usize] += beta * super::mean_radiance(v, n);
        }
    }
    d.samples.clear();
    d.paths.clear();
}
