//! Lecture method 5 ([`super::area`]) over the N light samples of one shading point, in lanes.
//!
//! The samples of a shading point share its surface and BSDF and differ only in their numbers, so
//! they are a natural batch. With N below [`MIN_LANES`] they are too few for lanes: they wait in
//! the shadow queue ([`Deferred`]) and run a lane per sample across the tile's paths when it is
//! flushed (or, for a sink that resolves at once, one lane per chunk). Each chunk of [`LANES`]
//! samples runs in four passes:
//! 1. the numbers (over the lanes for a Sobol stream); then, one at a time, the light choice
//!    (the alias table's data-dependent branch) and the loads of the chosen light, into arrays
//!    of lanes;
//! 2. over the lanes: the point on the triangle, the connection checks and the geometry, with no
//!    branch (every lane computes, a status code says which pass);
//! 3. one at a time, and only for a glossy BSDF: the Phong lobe's power;
//! 4. over the lanes: L_e f_r, the f64 weight, the radiance it adds and the shadow ray; then, one
//!    at a time, the counts and the shadow rays handed to the sink.
//!
//! Passes 2 and 4 are plain loops over arrays inside a function compiled for the instruction set
//! of [`crate::simd::Isa`], which LLVM vectorizes (16 lanes per AVX-512 register). Every lane
//! computes exactly the operations the one-sample functions compute, in the same order
//! ([`sample_uniform_triangle`], [`triangle_point`], [`super::connect::prepare`]'s checks,
//! [`super::geometry_weight`], [`super::mean_radiance`], [`super::connect::shadow_ray`]): IEEE
//! operations give the same bits in a lane as alone, so images do not depend on the instruction
//! set, and `--simd scalar` runs the same code compiled for baseline x86-64.

use super::connect::SHADOW_MARGIN;
use crate::geometry::{offset_ray_origin_scaled, Ray};
use crate::integrator::{Bsdf, Context, LightRef, Stats, Surface};
use crate::sampling::{sample_uniform_triangle, triangle_point, SampleStream};
use crate::simd::{for_lanes, lane3, set3, Isa};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// Samples per chunk: one AVX-512 register of f32, two of AVX2.
pub const LANES: usize = 16;

/// What became of a lane's sample: [`CARRIES`] or the check that stopped it.
pub(super) const CARRIES: u32 = 0;
const SELF: u32 = 1;
const EMITTER_FACES_AWAY: u32 = 2;
const RECEIVER_FACES_AWAY: u32 = 3;
pub(super) const ZERO: u32 = 4;
/// No sample, and nothing to count (the MIS lanes: no direction, or a zero MIS weight).
pub(super) const NONE: u32 = 5;
/// The MIS lanes: the sample is left to the one-sample code (a point light, or a solid angle
/// outside the range of spherical sampling).
pub(super) const FALLBACK: u32 = 6;

/// The `L` lanes of one chunk (structure of arrays).
pub(super) struct Chunk<const L: usize> {
    /// The sample's 2D number as drawn; pass 1 replaces it by the point's number (what the light
    /// choice left of it).
    pub(super) u: [[f32; L]; 2],
    /// Whether the light is an emitter triangle (else a point light, at `p[0]`).
    pub(super) emitter: [bool; L],
    /// The sample's point is on the receiver's own triangle.
    pub(super) on_self: [bool; L],
    /// Triangle corners (a point light's position in `p[0]`), by corner and axis.
    pub(super) p: [[[f32; L]; 3]; 3],
    /// Emitting side's normal, by axis (unused for a point light).
    pub(super) n: [[f32; L]; 3],
    /// Radiance or intensity.
    pub(super) le: [[f32; L]; 3],
    /// The choice's probability, and the emitter's area (1 for a point light).
    pub(super) pmf: [f32; L],
    pub(super) area: [f32; L],
    pub(super) scale: [f32; L],
    // Pass 2's results.
    pub(super) status: [u32; L],
    pub(super) y: [[f32; L]; 3],
    pub(super) wi: [[f32; L]; 3],
    pub(super) dist2: [f32; L],
    pub(super) cos_theta: [f32; L],
    pub(super) cos_light: [f32; L],
    /// f_r, by channel.
    pub(super) f: [[f32; L]; 3],
    // Pass 4's results.
    pub(super) value: [[f32; L]; 3],
    pub(super) d: [[f32; L]; 3],
}

impl<const L: usize> Chunk<L> {
    pub(super) fn new() -> Self {
        let (a, a3) = ([0.0; L], [[0.0; L]; 3]);
        Chunk {
            u: [a; 2],
            emitter: [false; L],
            on_self: [false; L],
            p: [a3; 3],
            n: a3,
            le: a3,
            pmf: a,
            area: a,
            scale: a,
            status: [CARRIES; L],
            y: a3,
            wi: a3,
            dist2: a,
            cos_theta: a,
            cos_light: a,
            f: a3,
            value: a3,
            d: a3,
        }
    }
}

/// Below this N a shading point's samples run one lane per chunk: with one light sample per
/// shading point, 16-lane chunks took 1.2× the time of one-lane ones (256², 64 spp, one thread).
pub(super) const MIN_LANES: u32 = 8;

/// Pass 1 for lane `l`: the light `u` chooses (the choice reused as the point's first number) and
/// its data. A point light leaves the corners after the first and the normal as they were: the
/// passes compute with them but select the point light's values.
#[inline(always)]
pub(super) fn load_light<const L: usize>(
    ctx: &Context,
    receiver: (u32, u32),
    u: Vec2,
    l: usize,
    c: &mut Chunk<L>,
) {
    let Some((light, pmf, u)) = ctx.lights.sample_2d(u) else {
        // No light to choose (the caller checks first): the lane carries nothing.
        (c.on_self[l], c.emitter[l]) = (true, false);
        return;
    };
    (c.u[0][l], c.u[1][l], c.pmf[l]) = (u.x, u.y, pmf);
    match light {
        LightRef::Emitter(i) => {
            let e = &ctx.scene.emitters[i as usize];
            c.emitter[l] = true;
            c.on_self[l] = (e.instance, e.prim) == receiver;
            for (corner, q) in e.p.iter().enumerate() {
                (c.p[corner][0][l], c.p[corner][1][l], c.p[corner][2][l]) = (q.x, q.y, q.z);
            }
            (c.n[0][l], c.n[1][l], c.n[2][l]) = (e.n.x, e.n.y, e.n.z);
            (c.le[0][l], c.le[1][l], c.le[2][l]) = (e.le.x, e.le.y, e.le.z);
            (c.area[l], c.scale[l]) = (e.area, e.scale);
        }
        LightRef::Point(i) => {
            let q = &ctx.scene.point_lights[i as usize];
            c.emitter[l] = false;
            c.on_self[l] = false;
            let (y, le) = (q.position, q.intensity);
            (c.p[0][0][l], c.p[0][1][l], c.p[0][2][l]) = (y.x, y.y, y.z);
            (c.le[0][l], c.le[1][l], c.le[2][l]) = (le.x, le.y, le.z);
            (c.area[l], c.scale[l]) = (1.0, 0.0);
        }
    }
}

/// Pass 2: the light point y and the checks of [`super::connect::prepare`], in its order; f_r is
/// the Lambert lobe (pass 3 replaces it for a glossy BSDF).
#[inline(always)]
pub(super) fn connect<const L: usize>(s: &Surface, bsdf: &Bsdf, m: usize, c: &mut Chunk<L>) {
    // The shading point's values, copied: loads through references inside the loops would need
    // alias checks against the chunk, and LLVM then keeps the loops scalar.
    let r = Receiver::new(s, bsdf);
    for_lanes!(m, L, |l| connect_lane(r, l, c));
}

/// What pass 2 reads of the shading point.
#[derive(Clone, Copy, Debug)]
pub(super) struct Receiver {
    pub p: Vec3,
    pub ns: Vec3,
    pub ng: Vec3,
    pub bsdf_n: Vec3,
    /// The Lambert lobe kd/π.
    pub lambert: Vec3,
    /// ω_o is not above the BSDF's hemisphere (f_r is zero for every ω_i).
    pub wo_below: bool,
}

impl Receiver {
    #[inline(always)]
    pub(super) fn new(s: &Surface, bsdf: &Bsdf) -> Receiver {
        Receiver {
            p: s.p,
            ns: s.ns,
            ng: s.ng,
            bsdf_n: bsdf.n,
            lambert: bsdf.kd * FRAC_1_PI,
            wo_below: s.wo.dot(bsdf.n) <= 0.0,
        }
    }
}

/// Pass 2 for lane `l`.
#[inline(always)]
fn connect_lane<const L: usize>(r: Receiver, l: usize, c: &mut Chunk<L>) {
    let a = lane3(&c.p[0], l);
    let b = lane3(&c.p[1], l);
    let q = lane3(&c.p[2], l);
    let emitter = c.emitter[l];
    let (beta, gamma) = sample_uniform_triangle(Vec2::new(c.u[0][l], c.u[1][l]));
    let on_triangle = triangle_point(a, b, q, beta, gamma);
    let y = if emitter { on_triangle } else { a };
    let k = check(r, y, emitter, lane3(&c.n, l), c.on_self[l]);
    c.status[l] = k.status;
    set3(&mut c.y, l, y);
    set3(&mut c.wi, l, k.wi);
    set3(&mut c.f, l, k.f);
    (c.dist2[l], c.cos_theta[l], c.cos_light[l]) = (k.dist2, k.cos_theta, k.cos_light);
}

/// What [`check`] finds of a connection.
#[derive(Clone, Copy, Debug)]
pub(super) struct Checked {
    pub status: u32,
    pub wi: Vec3,
    pub dist2: f32,
    pub cos_theta: f32,
    pub cos_light: f32,
    /// The Lambert lobe's f_r.
    pub f: Vec3,
}

/// The checks of [`super::connect::prepare`] without a branch, in its order, for the light
/// point `y` (normal `n` if an `emitter`) seen from `r`; f_r is the Lambert lobe.
#[inline(always)]
pub(super) fn check(r: Receiver, y: Vec3, emitter: bool, n: Vec3, on_self: bool) -> Checked {
    let v = y - r.p;
    let dist2 = v.length_squared();
    let wi = v / dist2.sqrt();
    let cos_light = if emitter { -n.dot(wi) } else { 1.0 };
    let cos_theta = wi.dot(r.ns);
    let status = if on_self || !(dist2 > 0.0 && dist2.is_finite()) {
        SELF
    } else if cos_light <= 0.0 {
        EMITTER_FACES_AWAY
    } else if cos_theta <= 0.0 || wi.dot(r.ng) <= 0.0 {
        RECEIVER_FACES_AWAY
    } else {
        CARRIES
    };
    let f = if r.wo_below || wi.dot(r.bsdf_n) <= 0.0 {
        Vec3::ZERO
    } else {
        r.lambert
    };
    Checked {
        status,
        wi,
        dist2,
        cos_theta,
        cos_light,
        f,
    }
}

/// Pass 4: L_e f_r (a zero one stops the sample), the weight in f64
/// ([`super::geometry_weight`] with pdf P(e)/A_e), the radiance β (1/N) w it adds
/// ([`super::mean_radiance`]) and the shadow ray's direction from `origin` to y offset off the
/// light ([`super::connect::shadow_ray`]).
#[inline(always)]
pub(super) fn weigh<const L: usize>(beta: Vec3, n: u32, origin: Vec3, m: usize, c: &mut Chunk<L>) {
    for_lanes!(m, L, |l| weigh_lane(beta, n, origin, l, c));
}

/// Pass 4 for lane `l`.
#[inline(always)]
fn weigh_lane<const L: usize>(beta: Vec3, n: u32, origin: Vec3, l: usize, c: &mut Chunk<L>) {
    let le_f = lane3(&c.le, l) * lane3(&c.f, l);
    if c.status[l] == CARRIES && le_f == Vec3::ZERO {
        c.status[l] = ZERO;
    }
    let pdf = c.pmf[l] / c.area[l];
    let w = super::geometry_weight(le_f, c.cos_theta[l], c.cos_light[l], c.dist2[l], pdf);
    let value: Vec3 = beta * super::mean_radiance(w, n);
    set3(&mut c.value, l, value);
    let y = lane3(&c.y, l);
    let target = if c.emitter[l] {
        offset_ray_origin_scaled(y, lane3(&c.n, l), c.scale[l])
    } else {
        y
    };
    set3(&mut c.d, l, target - origin);
}

/// A shading point whose light samples wait in [`Deferred`].
#[derive(Clone, Copy, Debug)]
struct Waiting {
    receiver: Receiver,
    /// The shadow rays' origin (p offset off its surface).
    origin: Vec3,
    /// Path throughput β and the estimator's N.
    beta: Vec3,
    n: u32,
    /// The receiver's (instance, triangle), and the path its samples add to.
    prim: (u32, u32),
    slot: u32,
    /// For a glossy BSDF's pass 3.
    bsdf: Bsdf,
    wo: Vec3,
}

/// Light samples of shading points with fewer than [`MIN_LANES`] each, kept until the shadow
/// queue is flushed and then resolved together, a lane per sample across the tile's paths: the
/// passes of [`super::area::estimate`] with the shading point's values per lane. Their numbers
/// are drawn when they are queued, in the order that estimator draws them, and their rays
/// queued in the order it would queue them, so the image is the same.
#[derive(Debug, Default)]
pub struct Deferred {
    points: Vec<Waiting>,
    /// (index into `points`, the sample's 2D number).
    samples: Vec<(u32, Vec2)>,
}

impl Deferred {
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Queues the `n` light samples of `s` for the path `slot`, whose throughput is `beta`.
    pub(super) fn push(
        &mut self,
        ctx: &Context,
        s: &Surface,
        bsdf: &Bsdf,
        stream: &mut SampleStream,
        (beta, n, slot): (Vec3, u32, u32),
    ) {
        let batch = stream.batch(n);
        if ctx.lights.is_empty() {
            return;
        }
        let index = self.points.len() as u32;
        self.points.push(Waiting {
            receiver: Receiver::new(s, bsdf),
            origin: super::connect::spawn_origin(s),
            beta,
            n,
            prim: (s.inst, s.prim),
            slot,
            bsdf: *bsdf,
            wo: s.wo,
        });
        for k in 0..n {
            self.samples.push((index, stream.batch_2d(batch, k)));
        }
    }
}

/// Shadow rays that can carry light, queued for tracing: each ray, the radiance it adds when
/// unoccluded and the path it adds to.
#[derive(Debug, Default)]
pub struct Queued {
    pub(super) rays: Vec<Ray>,
    pub(super) values: Vec<Vec3>,
    pub(super) slots: Vec<u32>,
}

impl Queued {
    #[inline]
    pub(super) fn push(&mut self, ray: Ray, value: Vec3, slot: u32) {
        self.rays.push(ray);
        self.values.push(value);
        self.slots.push(slot);
    }

    /// Empties the queue, keeping its storage.
    pub(super) fn clear(&mut self) {
        self.rays.clear();
        self.values.clear();
        self.slots.clear();
    }
}

/// Resolves every sample of `deferred` in lanes compiled for `isa`, queues their shadow rays in
/// `out` and empties `deferred`.
pub(super) fn resolve(
    isa: Isa,
    ctx: &Context,
    deferred: &mut Deferred,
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

/// The shading points' values, a lane per sample (the deferred samples' counterpart of the one
/// [`Receiver`] of [`super::area::estimate`]).
pub(super) struct ReceiverLanes {
    p: [[f32; LANES]; 3],
    ns: [[f32; LANES]; 3],
    ng: [[f32; LANES]; 3],
    bsdf_n: [[f32; LANES]; 3],
    lambert: [[f32; LANES]; 3],
    wo_below: [bool; LANES],
    pub(super) origin: [[f32; LANES]; 3],
    pub(super) beta: [[f32; LANES]; 3],
    pub(super) n: [u32; LANES],
    /// Index into the deferred points.
    pub(super) point: [u32; LANES],
}

impl ReceiverLanes {
    pub(super) fn new() -> Self {
        let a3 = [[0.0; LANES]; 3];
        ReceiverLanes {
            p: a3,
            ns: a3,
            ng: a3,
            bsdf_n: a3,
            lambert: a3,
            wo_below: [false; LANES],
            origin: a3,
            beta: a3,
            n: [0; LANES],
            point: [0; LANES],
        }
    }

    #[inline(always)]
    fn set(&mut self, l: usize, index: u32, w: &Waiting) {
        self.set_parts(l, index, &w.receiver, (w.origin, w.beta, w.n));
    }

    /// Lane `l` for the shading point `r` (the `index`th waiting one), with its shadow rays'
    /// origin, its path's throughput β and its estimator's N.
    #[inline(always)]
    pub(super) fn set_parts(
        &mut self,
        l: usize,
        index: u32,
        r: &Receiver,
        (origin, beta, n): (Vec3, Vec3, u32),
    ) {
        set3(&mut self.p, l, r.p);
        set3(&mut self.ns, l, r.ns);
        set3(&mut self.ng, l, r.ng);
        set3(&mut self.bsdf_n, l, r.bsdf_n);
        set3(&mut self.lambert, l, r.lambert);
        self.wo_below[l] = r.wo_below;
        set3(&mut self.origin, l, origin);
        set3(&mut self.beta, l, beta);
        (self.n[l], self.point[l]) = (n, index);
    }

    #[inline(always)]
    pub(super) fn receiver(&self, l: usize) -> Receiver {
        Receiver {
            p: lane3(&self.p, l),
            ns: lane3(&self.ns, l),
            ng: lane3(&self.ng, l),
            bsdf_n: lane3(&self.bsdf_n, l),
            lambert: lane3(&self.lambert, l),
            wo_below: self.wo_below[l],
        }
    }
}

/// [`resolve`]'s work, run by [`Isa::run`].
struct Resolve<'a> {
    ctx: &'a Context<'a>,
    deferred: &'a Deferred,
    stats: &'a mut Stats,
    out: &'a mut Queued,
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
        for chunk in deferred.samples.chunks(LANES) {
            let m = chunk.len();
            for (l, &(index, u)) in chunk.iter().enumerate() {
                let w = &deferred.points[index as usize];
                load_light(ctx, w.prim, u, l, &mut c);
                r.set(l, index, w);
            }
            for_lanes!(m, LANES, |l| connect_lane(r.receiver(l), l, &mut c));
            for l in 0..m {
                let w = &deferred.points[r.point[l] as usize];
                if c.status[l] == CARRIES && w.bsdf.has_glossy() {
                    set3(&mut c.f, l, w.bsdf.f(w.wo, lane3(&c.wi, l)));
                }
            }
            for_lanes!(m, LANES, |l| {
                weigh_lane(lane3(&r.beta, l), r.n[l], lane3(&r.origin, l), l, &mut c)
            });
            for l in 0..m {
                let w = &deferred.points[r.point[l] as usize];
                if count(c.status[l], stats) {
                    let ray = Ray::segment(w.origin, lane3(&c.d, l), 0.0, 1.0 - SHADOW_MARGIN);
                    out.push(ray, lane3(&c.value, l), w.slot);
                }
            }
        }
    }
}

/// Counts a lane's outcome in `stats`; whether its sample carries light (needs its shadow ray).
#[inline(always)]
pub(super) fn count(status: u32, stats: &mut Stats) -> bool {
    match status {
        CARRIES => {
            stats.shadow_rays += 1;
            return true;
        }
        SELF => stats.skipped_self += 1,
        EMITTER_FACES_AWAY => stats.skipped_emitter_facing_away += 1,
        RECEIVER_FACES_AWAY => stats.skipped_receiver_facing_away += 1,
        ZERO => stats.skipped_zero_contribution += 1,
        _ => {}
    }
    false
}
