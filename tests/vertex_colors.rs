//! Per-vertex colours of a PLY file as the diffuse albedo, against a closed form: a large quad
//! whose vertex colours make the albedo a linear function of position, lit by one point light
//! above it. Direct light from a point light is deterministic (one shadow ray per light point,
//! no random choice with a single light), so every point must match
//! L(x) = ρ(x)/π · I cos θ / r² to float precision (ρ linear in x, I the intensity, r and θ the
//! distance and the angle to the light).

mod common;

use common::*;
use glam::{DVec3, Vec3};
use lumiere::accel::{EmbreeOptions, EmbreeTracer};
use lumiere::integrator::{Context, DirectMethod, Settings, Stats};
use lumiere::scene::{load_mesh, LoadOptions, PointLight};
use std::sync::Arc;

/// Half side of the quad (centred at the origin in z = 0).
const HALF: f32 = 4.0;
/// The albedo at x = -HALF and at x = +HALF (linear in between, constant along y).
const RHO_LEFT: Vec3 = Vec3::new(0.9, 0.1, 0.3);
const RHO_RIGHT: Vec3 = Vec3::new(0.1, 0.8, 0.3);
/// f32 arithmetic along the way (interpolation, shading, the estimator's sums) against f64.
const REL_TOL: f64 = 2e-5;

fn rho(x: f64) -> DVec3 {
    let t = (x + f64::from(HALF)) / (2.0 * f64::from(HALF));
    RHO_LEFT.as_dvec3() * (1.0 - t) + RHO_RIGHT.as_dvec3() * t
}

/// A colour channel as a `uchar`.
fn quantize(c: f32) -> u8 {
    (c * 255.0).round() as u8
}

/// The quad as a binary little-endian PLY with float colours (or uchar, quantized).
fn quad_ply(uchar: bool) -> Vec<u8> {
    let ty = if uchar { "uchar" } else { "float" };
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n\
         property float y\nproperty float z\nproperty {ty} red\nproperty {ty} green\n\
         property {ty} blue\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    let h = HALF;
    for (x, y) in [(-h, -h), (h, -h), (h, h), (-h, h)] {
        for c in [x, y, 0.0] {
            out.extend(c.to_le_bytes());
        }
        let c = rho(f64::from(x)).as_vec3();
        for ch in c.to_array() {
            if uchar {
                out.push(quantize(ch));
            } else {
                out.extend(ch.to_le_bytes());
            }
        }
    }
    for tri in [[0i32, 1, 2], [0, 2, 3]] {
        out.push(3);
        for i in tri {
            out.extend(i.to_le_bytes());
        }
    }
    out
}

#[test]
fn vertex_colours_give_the_closed_form_radiance_under_a_point_light() {
    let dir = std::env::temp_dir().join(format!("lumiere-vcol-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let light = PointLight {
        position: Vec3::new(0.7, -0.4, 3.0),
        intensity: Vec3::new(10.0, 20.0, 30.0),
    };
    for uchar in [false, true] {
        let path = dir.join(format!("quad-{uchar}.ply"));
        std::fs::write(&path, quad_ply(uchar)).unwrap();
        let opts = LoadOptions {
            point_lights: vec![light],
            ..Default::default()
        };
        let scene = load_mesh(&path, &opts).unwrap();
        assert!(scene.mesh.colors().is_some());
        let tracer =
            EmbreeTracer::build(Arc::clone(&scene.mesh), &EmbreeOptions::default()).unwrap();
        for method in [DirectMethod::Area, DirectMethod::Mis] {
            let ctx = Context::new(
                &scene,
                &tracer,
                Settings {
                    direct: method,
                    samples: 4,
                    max_depth: 1,
                    ..Settings::default()
                },
            );
            let mut stats = Stats::default();
            // A 32 × 32 grid of points, as the pixel centres of a camera looking straight down.
            let n = 32;
            for j in 0..n {
                for i in 0..n {
                    let s = |k: usize| (2.0 * (k as f32 + 0.5) / n as f32 - 1.0) * 0.95 * HALF;
                    let p = Vec3::new(s(i), s(j), 0.0);
                    let got = radiance(&ctx, p, (j * n + i) as u64, &mut stats);
                    let d = light.position.as_dvec3() - p.as_dvec3();
                    let r2 = d.length_squared();
                    let cos = d.z / r2.sqrt();
                    // uchar channels are the gradient rounded to 1/255 at the corners: the
                    // interpolation of the rounded corners is the exact reference then.
                    let albedo = if uchar {
                        let q = |c: DVec3| {
                            DVec3::from(c.as_vec3().to_array().map(|x| f64::from(quantize(x))))
                                / 255.0
                        };
                        let t = (f64::from(p.x) + f64::from(HALF)) / (2.0 * f64::from(HALF));
                        q(rho(-f64::from(HALF))) * (1.0 - t) + q(rho(f64::from(HALF))) * t
                    } else {
                        rho(f64::from(p.x))
                    };
                    let exact =
                        albedo / std::f64::consts::PI * light.intensity.as_dvec3() * (cos / r2);
                    let err = (got - exact).abs() / exact;
                    assert!(
                        err.max_element() < REL_TOL,
                        "{method:?} uchar={uchar} at {p}: {got} vs {exact}"
                    );
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
