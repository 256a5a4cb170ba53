//! The ray sets every backend traces, seeded and built once per mesh:
//!
//! - **camera**: coherent primary rays of a pinhole camera looking at the mesh, row by row
//!   (closest hit);
//! - **ao**: ambient occlusion as `tray_racing` measures it: from each camera hit (Embree's),
//!   [`AO_RAYS`] cosine-distributed directions about the geometric normal on the camera's side
//!   (Malley's method, Pharr et al., PBRT 4th ed. §A.5.3), unbounded, any hit;
//! - **shadow** and **bounce**: the shadow (occlusion) and bounce (closest-hit, direction
//!   sampling) queries of a real render of the mesh, recorded by
//!   [`crate::bench::RecordingTracer`]: MIS path tracing at depth [`CAPTURE_DEPTH`] under a point
//!   light, one sample per pixel, single-threaded, so the rays come in the renderer's own order;
//! - **random** and **random shadow**: the older synthetic sets (random surface points, uniform
//!   directions; segments to random point lights), kept for the parity tests and the criterion
//!   bench.

#![forbid(unsafe_code)]

use crate::accel::Tracer;
use crate::bench::RecordingTracer;
use crate::geometry::{offset_ray_origin, Ray, Transform, TriangleMesh};
use crate::integrator::{Context, DirectMethod, Settings};
use crate::render::{render, RenderOptions};
use crate::sampling::{
    sample_cosine_hemisphere, sample_uniform_triangle, triangle_point, Frame, OnbKind, Rng,
};
use crate::scene::{Camera, Material, MeshPart, Placement, PointLight, Scene};
use glam::Vec3;
use std::sync::Arc;

/// Vertical field of view of the camera, in degrees: the mesh fills most of the frame.
const FOV_DEG: f32 = 40.0;
/// Ambient-occlusion rays per camera hit (`tray_racing`'s 8).
pub const AO_RAYS: usize = 8;
/// Path depth of the captured render: camera rays, two bounces, a shadow ray per vertex.
pub const CAPTURE_DEPTH: u32 = 3;

/// Centre and radius of a sphere around the mesh's vertices.
pub fn bounding_sphere(mesh: &TriangleMesh) -> (Vec3, f32) {
    let (lo, hi) = mesh.positions().iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let c = 0.5 * (lo + hi);
    (c, (0.5 * (hi - lo).length()).max(f32::MIN_POSITIVE))
}

/// The benchmark camera's eye: 2.5 radii from the mesh's centre.
fn eye(mesh: &TriangleMesh) -> (Vec3, Vec3) {
    let (c, r) = bounding_sphere(mesh);
    (c + r * Vec3::new(0.9, 0.7, 2.2), c)
}

/// Coherent primary rays, `width × height` in row-major order, from a pinhole camera at 2.5
/// radii from the mesh's centre; directions normalized.
pub fn camera_rays(mesh: &TriangleMesh, width: u32, height: u32) -> Vec<Ray> {
    let (eye, c) = eye(mesh);
    let forward = (c - eye).normalize();
    let right = forward.cross(Vec3::Y).normalize();
    let up = right.cross(forward);
    let half_h = (0.5 * FOV_DEG.to_radians()).tan();
    let half_w = half_h * width as f32 / height as f32;
    let mut rays = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let sx = (2.0 * (x as f32 + 0.5) / width as f32 - 1.0) * half_w;
            let sy = (1.0 - 2.0 * (y as f32 + 0.5) / height as f32) * half_h;
            rays.push(Ray::new(eye, (forward + sx * right + sy * up).normalize()));
        }
    }
    rays
}

/// [`AO_RAYS`] ambient-occlusion rays per hit of `camera` (traced by `tracer`), in pixel order.
pub fn ao_rays(tracer: &dyn Tracer, camera: &[Ray], seed: u64) -> Vec<Ray> {
    let mut out = Vec::with_capacity(camera.len() * AO_RAYS);
    for (pixel, ray) in camera.iter().enumerate() {
        let Some(hit) = tracer.intersect(ray) else {
            continue;
        };
        let ng = hit.ng.normalize_or_zero();
        if ng == Vec3::ZERO {
            continue;
        }
        let n = if ng.dot(ray.d) > 0.0 { -ng } else { ng };
        let p = offset_ray_origin(ray.at(hit.t), n);
        let frame = Frame::new(OnbKind::Duff, n);
        let mut rng = Rng::new(seed, pixel as u64, 3);
        for _ in 0..AO_RAYS {
            let u = rng.next_2d();
            out.push(Ray::new(p, frame.to_world(sample_cosine_hemisphere(u))));
        }
    }
    out
}

/// The rays of one render, by kind.
pub struct Captured {
    pub shadow: Vec<Ray>,
    pub bounce: Vec<Ray>,
}

/// Renders `scene` through `camera` with `tracer` (MIS path tracing, depth [`CAPTURE_DEPTH`],
/// one light and one BSDF sample per vertex, 1 spp, one thread) and returns its shadow and
/// bounce queries.
pub fn capture(
    scene: &Scene,
    camera: &Camera,
    tracer: &dyn Tracer,
    seed: u64,
) -> Result<Captured, String> {
    let rec = RecordingTracer::new(tracer, camera.eye());
    let settings = Settings {
        direct: DirectMethod::Mis,
        samples: 1,
        max_depth: CAPTURE_DEPTH,
        onb: OnbKind::Duff,
        seed,
        ..Settings::default()
    };
    let ctx = Context::new(scene, &rec, settings);
    let opts = RenderOptions {
        samples: 0..1,
        spp: 1,
        threads: Some(1),
        progress: false,
        ..Default::default()
    };
    render(&ctx, camera, &opts, None).map_err(|e| e.to_string())?;
    drop(ctx);
    let rays = rec.into_rays();
    Ok(Captured {
        shadow: rays.shadow,
        bounce: rays.bounce,
    })
}

/// A scene of one grey Lambertian mesh under a point light above and beside the camera, and the
/// benchmark camera at `size × size`: what [`capture`] renders for a generated mesh.
pub fn mesh_scene(mesh: Arc<TriangleMesh>, size: u32) -> Result<(Scene, Camera), String> {
    let (eye, c) = eye(&mesh);
    let (_, r) = bounding_sphere(&mesh);
    let light = PointLight {
        position: c + r * Vec3::new(2.0, 3.0, 1.5),
        intensity: Vec3::splat(10.0 * r * r),
    };
    let scene = Scene::instanced(
        vec![MeshPart {
            mesh,
            material_base: 0,
        }],
        vec![Placement {
            mesh: 0,
            transform: Transform::IDENTITY,
            material: None,
        }],
        vec![Material::default_grey()],
        vec![light],
        Vec::new(),
    )
    .map_err(|e| e.to_string())?;
    let camera =
        Camera::look_at(eye, c, Vec3::Y, FOV_DEG, size, size).map_err(|e| e.to_string())?;
    Ok((scene, camera))
}

/// A uniformly chosen triangle and a uniform point on it, with its unit geometric normal.
fn surface_sample(mesh: &TriangleMesh, rng: &mut Rng) -> (Vec3, Vec3) {
    let prim = (rng.next_u32() as usize % mesh.triangle_count()) as u32;
    let [a, b, c] = mesh.triangle(prim);
    let (beta, gamma) = sample_uniform_triangle(rng.next_2d());
    let n = (b - a).cross(c - a).normalize_or_zero();
    (triangle_point(a, b, c, beta, gamma), n)
}

/// `p` moved off its surface (normal `n`) to the side `towards` points to.
fn leave_towards(p: Vec3, n: Vec3, towards: Vec3) -> Vec3 {
    offset_ray_origin(p, if n.dot(towards) >= 0.0 { n } else { -n })
}

/// A direction uniform on the unit sphere.
fn uniform_direction(rng: &mut Rng) -> Vec3 {
    let z = 1.0 - 2.0 * rng.next_f32();
    let phi = std::f32::consts::TAU * rng.next_f32();
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(s * phi.cos(), s * phi.sin(), z)
}

/// Incoherent bounce rays: `count` random surface points (offset outwards), uniform directions.
pub fn random_rays(mesh: &TriangleMesh, count: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Rng::new(seed, 1, 0);
    (0..count)
        .map(|_| {
            let d = uniform_direction(&mut rng);
            let (p, n) = surface_sample(mesh, &mut rng);
            Ray::new(leave_towards(p, n, d), d)
        })
        .collect()
}

/// Shadow segments: from random surface points to random lights on a sphere of two radii around
/// the mesh; `d` is the full segment and `tfar = 1 − 1e-4`, so the light itself is never hit.
pub fn shadow_rays(mesh: &TriangleMesh, count: usize, seed: u64) -> Vec<Ray> {
    let (c, r) = bounding_sphere(mesh);
    let mut rng = Rng::new(seed, 2, 0);
    (0..count)
        .map(|_| {
            let light = c + 2.0 * r * uniform_direction(&mut rng);
            let (p, n) = surface_sample(mesh, &mut rng);
            let o = leave_towards(p, n, light - p);
            Ray::segment(o, light - o, 0.0, 1.0 - 1e-4)
        })
        .collect()
}
