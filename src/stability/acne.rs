//! Self-intersection ("acne") on a scaled or translated Cornell box. The mesh and the camera are
//! transformed in code (in f64, rounded once), the light keeps its radiance, so the image of the
//! area estimator is the same at every placement.
//!
//! For every first hit, light samples are drawn by the path loop's own area-estimator code at one
//! lane ([`area_shadow_ray`]), and the samples that could carry light are tested with the
//! occlusion ray that code builds. An occluded one is traced again with a closest-hit query on the same segment
//! and counted as acne when the blocker is
//! - the receiver's own triangle, a coplanar neighbour of it, or anything at t below
//!   [`TINY_T`] (receiver-side acne), or
//! - the light's own triangle or a coplanar neighbour of it (light-side acne).
//!
//! One cosine-sampled direction ray per shading point checks the same for closest-hit rays
//! (Fibonacci, uniform, cosine, BSDF and path continuation rays share that origin offset).

use std::path::Path;
use std::sync::Arc;

use glam::{DVec3, Vec3};

use crate::geometry::{Ray, TriangleMesh};
use crate::integrator::fused::light::area_shadow_ray;
use crate::integrator::{Bsdf, Context, LightRef, Stats, Surface};
use crate::sampling::{sample_cosine_hemisphere, Frame, Rng, SampleStream};
use crate::scene::{load_mesh, Camera, PointLight, Scene, SceneError, SceneFile};

/// A blocker closer than this fraction of the shadow segment counts as acne whatever it is.
pub const TINY_T: f32 = 1e-6;
/// Two triangles are coplanar when their unit normals agree to this (|n_a · n_b| ≥ 1 − it) ...
const COPLANAR_COS: f64 = 1e-6;
/// ... and a's vertices lie within this fraction of the scene's diagonal of b's plane.
const COPLANAR_DIST: f64 = 1e-6;

/// Where the box goes: p ↦ scale · p + offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub scale: f64,
    pub offset: DVec3,
}

impl Placement {
    /// The standard sweep: scaled by 1e−4, 1, 1e4, 1e6, and translated to 1e5 from the origin.
    pub const SWEEP: [Placement; 5] = [
        Placement::scaled(1e-4),
        Placement::scaled(1.0),
        Placement::scaled(1e4),
        Placement::scaled(1e6),
        Placement {
            scale: 1.0,
            offset: DVec3::splat(1e5 / 1.732_050_807_568_877_2),
        },
    ];

    /// Beyond the standard sweep: scenes so small that every coordinate is below the absolute
    /// threshold of Wächter and Binder's offset (1/32).
    pub const TINY: [Placement; 2] = [Placement::scaled(1e-6), Placement::scaled(1e-8)];

    pub const fn scaled(scale: f64) -> Placement {
        Placement {
            scale,
            offset: DVec3::ZERO,
        }
    }

    pub fn apply(&self, p: Vec3) -> Vec3 {
        (p.as_dvec3() * self.scale + self.offset).as_vec3()
    }

    pub fn label(&self) -> String {
        if self.offset == DVec3::ZERO {
            format!("scale {:e}", self.scale)
        } else {
            format!(
                "scale {:e}, translated to |t| = {:.0e}",
                self.scale,
                self.offset.length()
            )
        }
    }
}

/// The scene and camera of `toml` (a scene file with a camera) moved by `placement`.
pub fn placed_scene(
    toml: &Path,
    placement: Placement,
    width: u32,
    height: u32,
) -> Result<(Scene, Camera), SceneError> {
    let file = SceneFile::load(toml)?;
    let base = load_mesh(&file.obj_path(), &file.load_options())?;
    let m = &base.mesh;
    let positions = m.positions().iter().map(|&p| placement.apply(p)).collect();
    let mesh = TriangleMesh::new(
        positions,
        m.indices().to_vec(),
        m.normals().map(<[Vec3]>::to_vec),
        (0..m.triangle_count() as u32)
            .map(|p| m.material(p))
            .collect(),
    )?;
    let lights = base
        .point_lights
        .iter()
        .map(|l| PointLight {
            position: placement.apply(l.position),
            intensity: l.intensity * (placement.scale * placement.scale) as f32,
        })
        .collect();
    let scene = Scene::new(mesh, base.materials.clone(), lights, base.warnings.clone())?;
    let c = &file.camera;
    let eye = Vec3::from(c.eye.unwrap_or([0.0, 0.0, -1.0]));
    let look_at = Vec3::from(c.look_at.unwrap_or([0.0; 3]));
    let camera = Camera::look_at(
        placement.apply(eye),
        placement.apply(look_at),
        Vec3::from(c.up.unwrap_or([0.0, 1.0, 0.0])),
        c.fov.unwrap_or(40.0),
        width,
        height,
    )?;
    Ok((scene, camera))
}

/// Counts of one acne measurement.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AcneReport {
    pub shading_points: u64,
    /// Light samples that passed every ray-free check (they carry light if visible).
    pub light_samples: u64,
    pub shadow_rays: u64,
    pub occluded: u64,
    /// Occluded by the receiver's own surface (see the module doc).
    pub acne_receiver: u64,
    /// Occluded by the light's own surface.
    pub acne_light: u64,
    pub direction_rays: u64,
    /// Direction rays whose closest hit is the receiver's own surface.
    pub direction_self_hits: u64,
}

impl AcneReport {
    /// Fraction of shadow rays blocked by their own receiver or light.
    pub fn acne_rate(&self) -> f64 {
        (self.acne_receiver + self.acne_light) as f64 / self.shadow_rays.max(1) as f64
    }

    /// Fraction of the light samples that could carry light and were lost to acne.
    pub fn lost_rate(&self) -> f64 {
        (self.acne_receiver + self.acne_light) as f64 / self.light_samples.max(1) as f64
    }

    /// Fraction of direction rays that hit their own surface.
    pub fn direction_self_hit_rate(&self) -> f64 {
        self.direction_self_hits as f64 / self.direction_rays.max(1) as f64
    }
}

fn unit_normal(scene: &Scene, prim: u32) -> DVec3 {
    let [a, b, c] = scene.mesh.triangle(prim).map(Vec3::as_dvec3);
    (b - a).cross(c - a).normalize_or_zero()
}

/// Whether triangles `a` and `b` lie in one plane (up to the tolerances above).
fn coplanar(scene: &Scene, a: u32, b: u32) -> bool {
    if a == b {
        return true;
    }
    let (na, nb) = (unit_normal(scene, a), unit_normal(scene, b));
    if na.dot(nb).abs() < 1.0 - COPLANAR_COS {
        return false;
    }
    let diag = (scene.bounds_max - scene.bounds_min).as_dvec3().length();
    let origin = scene.mesh.triangle(b)[0].as_dvec3();
    scene
        .mesh
        .triangle(a)
        .iter()
        .all(|p| (p.as_dvec3() - origin).dot(nb).abs() <= COPLANAR_DIST * diag)
}

/// Measures acne over `spp` jittered camera samples per pixel of `camera`, with the settings'
/// number of light samples per shading point and its seed.
pub fn measure_acne(ctx: &Context, camera: &Camera, spp: u32) -> AcneReport {
    let mut r = AcneReport::default();
    let mut stats = Stats::default();
    let scene = ctx.scene;
    let diag = (scene.bounds_max - scene.bounds_min).length();
    for y in 0..camera.height() {
        for x in 0..camera.width() {
            let pixel = u64::from(y) * u64::from(camera.width()) + u64::from(x);
            for s in 0..spp {
                let mut stream =
                    SampleStream::from_rng(Rng::new(ctx.settings.seed, pixel, u64::from(s)));
                let j = stream.get_pixel_2d();
                let ray = camera.generate_ray(x as f32 + j.x, y as f32 + j.y);
                let Some(hit) = ctx.tracer.intersect(&ray) else {
                    continue;
                };
                let sp = Surface::new(scene, &ray, &hit);
                let bsdf = Bsdf::at(scene, &sp);
                if bsdf.is_black() {
                    continue;
                }
                r.shading_points += 1;
                for _ in 0..ctx.settings.samples {
                    let u = stream.get_2d();
                    let Some((light, _, _)) = ctx.lights.sample_2d(u) else {
                        break;
                    };
                    let Some(sray) = area_shadow_ray(ctx, (&ray, &hit), u, &mut stats) else {
                        continue;
                    };
                    r.light_samples += 1;
                    r.shadow_rays += 1;
                    if !ctx.tracer.occluded(&sray) {
                        continue;
                    }
                    r.occluded += 1;
                    let Some(h) = ctx.tracer.intersect(&sray) else {
                        // Occluded but no closest hit: the two queries disagree; count it as
                        // receiver-side so it cannot hide.
                        r.acne_receiver += 1;
                        continue;
                    };
                    if coplanar(scene, h.prim_id, sp.prim) || h.t < TINY_T {
                        r.acne_receiver += 1;
                    } else if let LightRef::Emitter(i) = light {
                        if coplanar(scene, h.prim_id, scene.emitters[i as usize].prim) {
                            r.acne_light += 1;
                        }
                    }
                }
                // One closest-hit direction ray from the same offset origin.
                let frame = Frame::new(ctx.settings.onb, sp.ns);
                let wi = frame.to_world(sample_cosine_hemisphere(stream.get_2d()));
                if wi.dot(sp.ng) <= 0.0 {
                    continue;
                }
                r.direction_rays += 1;
                let dray = Ray::new(sp.spawn_origin(), wi);
                if let Some(h) = ctx.tracer.intersect(&dray) {
                    if coplanar(scene, h.prim_id, sp.prim) || h.t < TINY_T * diag {
                        r.direction_self_hits += 1;
                    }
                }
            }
        }
    }
    r
}

/// A tracer over a placed scene (Embree, default options), for callers that do not care.
pub fn embree_tracer(scene: &Scene) -> Result<crate::accel::EmbreeTracer, crate::embree::Error> {
    crate::accel::EmbreeTracer::build(Arc::clone(&scene.mesh), &Default::default())
}
