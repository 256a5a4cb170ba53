//! Shared helpers of the integration tests: an analytic scene built in code (a large diffuse plane
//! z = 0 under a quad emitter), radiance at chosen receiver points through the renderer's own `li`
//! (a camera ray straight down onto the point), and the closed form it must match: Lambert's
//! polygon irradiance, clipped to the receiver's horizon.

#![allow(dead_code)] // each test binary uses a different subset

use glam::{DVec3, Vec3};
use lumiere::accel::{EmbreeOptions, EmbreeTracer};
use lumiere::geometry::{Ray, TriangleMesh};
use lumiere::integrator::{li, Context, DirectMethod, Settings, Stats, ALL_METHODS};
use lumiere::sampling::{SampleStream, Sampler};
use lumiere::scene::{Material, Scene};
use std::f64::consts::PI;
use std::sync::Arc;

/// Half the edge of the receiver plane: large enough that no direction towards a light misses it.
pub const PLANE_HALF: f32 = 50.0;
/// Height above the receiver of the camera ray's origin: below every light and occluder we build.
pub const EYE_HEIGHT: f32 = 0.01;

/// Every estimator, by the names the command line uses (the library's own list).
pub fn all() -> [&'static str; 9] {
    ALL_METHODS.map(DirectMethod::name)
}

pub fn method(name: &str) -> DirectMethod {
    name.parse().unwrap()
}

/// A square quad with the given centre, unit emitting normal `n` and edge `side`; vertices are
/// ordered so that their winding normal, (v1 − v0) × (v2 − v0), is `n`.
pub fn square(centre: Vec3, n: Vec3, side: f32) -> [Vec3; 4] {
    let n = n.normalize();
    let a = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let t = n.cross(a).normalize();
    let b = n.cross(t); // (t, b, n) right-handed
    let h = side / 2.0;
    [
        centre - h * t - h * b,
        centre + h * t - h * b,
        centre + h * t + h * b,
        centre - h * t + h * b,
    ]
}

/// The analytic scene: plane z = 0 (albedo `albedo`) facing +z, one quad light of radiance `le`
/// (emitting on the side of its winding normal) and optional grey occluder quads.
pub struct Analytic {
    pub scene: Scene,
    pub tracer: EmbreeTracer,
    pub light: [Vec3; 4],
    pub le: Vec3,
    pub albedo: Vec3,
}

impl Analytic {
    pub fn new(light: [Vec3; 4], le: Vec3, albedo: Vec3, occluders: &[[Vec3; 4]]) -> Analytic {
        let s = PLANE_HALF;
        let mut positions = vec![
            Vec3::new(-s, -s, 0.0),
            Vec3::new(s, -s, 0.0),
            Vec3::new(s, s, 0.0),
            Vec3::new(-s, s, 0.0),
        ];
        let mut indices = vec![[0, 1, 2], [0, 2, 3]];
        let mut materials = vec![0, 0];
        let mut add_quad = |q: &[Vec3; 4], m: u32| {
            let b = positions.len() as u32;
            positions.extend_from_slice(q);
            indices.push([b, b + 1, b + 2]);
            indices.push([b, b + 2, b + 3]);
            materials.extend([m, m]);
        };
        add_quad(&light, 1);
        for o in occluders {
            add_quad(o, 2);
        }
        let mesh = TriangleMesh::new(positions, indices, None, materials).unwrap();
        let mats = vec![
            Material {
                kd: albedo,
                ..Material::new("plane")
            },
            Material {
                ke: le,
                ..Material::new("light")
            },
            Material {
                kd: Vec3::splat(0.5),
                ..Material::new("occluder")
            },
        ];
        let scene = Scene::new(mesh, mats, Vec::new(), Vec::new()).unwrap();
        assert_eq!(scene.emitters.len(), 2, "{:?}", scene.warnings);
        let tracer =
            EmbreeTracer::build(Arc::clone(&scene.mesh), &EmbreeOptions::default()).unwrap();
        Analytic {
            scene,
            tracer,
            light,
            le,
            albedo,
        }
    }

    /// The standard test scene: a unit square light at height 1 facing the plane, L_e = (1, 2, 3),
    /// ρ = (0.8, 0.5, 0.2).
    pub fn standard(occluders: &[[Vec3; 4]]) -> Analytic {
        Analytic::new(
            square(Vec3::new(0.0, 0.0, 1.0), Vec3::NEG_Z, 1.0),
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(0.8, 0.5, 0.2),
            occluders,
        )
    }

    pub fn context(&self, method: DirectMethod, samples: u32, seed: u64) -> Context<'_> {
        Context::new(
            &self.scene,
            &self.tracer,
            Settings {
                direct: method,
                samples,
                seed,
                ..Settings::default()
            },
        )
    }

    /// The exact reflected radiance at receiver point p (on the plane): ρ/π · E(p).
    pub fn exact(&self, p: Vec3) -> DVec3 {
        let e = polygon_irradiance(p.as_dvec3(), DVec3::Z, &self.light.map(|v| v.as_dvec3()));
        self.albedo.as_dvec3() * self.le.as_dvec3() * (e / PI)
    }
}

/// Side of the image whose pixels one-off queries use as keys.
pub const QUERY_SIDE: u32 = 1 << 16;

/// The stream of sample `sample` (of `spp`) of query `key` from the context's sampler and seed:
/// `key` is pixel (key mod 2^16, key div 2^16) of a 2^16 × 2^16 image, so with the independent
/// sampler it is the PCG32 stream keyed by (seed, key, sample). For the per-pixel Sobol sampler
/// distinct keys are independent scrambles; for zsobol neighbouring keys share one sequence.
pub fn stream(ctx: &Context, key: u64, sample: u32, spp: u32) -> SampleStream {
    let side = u64::from(QUERY_SIDE);
    let sampler = Sampler::new(
        ctx.settings.sampler,
        ctx.settings.seed,
        (QUERY_SIDE, QUERY_SIDE),
        spp,
        1,
    )
    .unwrap();
    sampler.stream((key % side) as u32, ((key / side) % side) as u32, sample)
}

/// Radiance seen by a camera ray straight down onto receiver point `p`, through the renderer's
/// `li`, with the stream of query `key`, sample 0 (see [`stream`]).
pub fn radiance(ctx: &Context, p: Vec3, key: u64, stats: &mut Stats) -> DVec3 {
    let ray = Ray::new(p + Vec3::Z * EYE_HEIGHT, Vec3::NEG_Z);
    li(ctx, &ray, &mut stream(ctx, key, 0, 1), stats).as_dvec3()
}

/// Mean and sample standard deviation of the radiance over `m` independent streams.
pub fn mean_and_sd(ctx: &Context, p: Vec3, m: u64, stats: &mut Stats) -> (DVec3, DVec3) {
    let mut sum = DVec3::ZERO;
    let mut sum2 = DVec3::ZERO;
    for k in 0..m {
        let l = radiance(ctx, p, k, stats);
        sum += l;
        sum2 += l * l;
    }
    let mf = m as f64;
    let mean = sum / mf;
    let var = ((sum2 - sum * mean) / (mf - 1.0)).max(DVec3::ZERO);
    (mean, var.powf(0.5))
}

/// Irradiance at `p` (unit normal `n`) from a planar polygon of unit radiance, by Lambert's
/// formula E = ½ Σ_i Θ_i n · normalize(u_i × u_{i+1}), u_i = v_i − p, Θ_i the angle between
/// u_i and u_{i+1}. The polygon is first clipped to the half-space above p's tangent plane (the
/// part below the horizon sends no light, and the formula would subtract it). The sign of the
/// sum depends on the winding as seen from p, so it is taken positive: a convex polygon (clipped
/// or not) has one winding.
pub fn polygon_irradiance(p: DVec3, n: DVec3, polygon: &[DVec3]) -> f64 {
    let clipped = clip_above(p, n, polygon);
    if clipped.len() < 3 {
        return 0.0;
    }
    let mut sum = 0.0;
    for i in 0..clipped.len() {
        let a = clipped[i] - p;
        let b = clipped[(i + 1) % clipped.len()] - p;
        let c = a.cross(b);
        if c.length() == 0.0 {
            continue;
        }
        let theta = a.angle_between(b);
        sum += theta * n.dot(c.normalize());
    }
    0.5 * sum.abs()
}

/// The solid angle's outline length: Σ Θ_i, the great-circle arcs the clipped polygon's edges
/// subtend at p (radians on the unit sphere).
pub fn outline_length(p: DVec3, n: DVec3, polygon: &[DVec3]) -> f64 {
    let c = clip_above(p, n, polygon);
    (0..c.len())
        .map(|i| (c[i] - p).angle_between(c[(i + 1) % c.len()] - p))
        .sum()
}

/// Sutherland–Hodgman against the one plane (x − p) · n = 0, keeping the side n points to.
pub fn clip_above(p: DVec3, n: DVec3, polygon: &[DVec3]) -> Vec<DVec3> {
    let mut out = Vec::new();
    for i in 0..polygon.len() {
        let a = polygon[i];
        let b = polygon[(i + 1) % polygon.len()];
        let (da, db) = ((a - p).dot(n), (b - p).dot(n));
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}
