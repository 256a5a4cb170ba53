//! Degenerate and extreme geometry: whatever the scene, nothing non-finite or
//! negative reaches the film. Each case renders receiver points through the renderer's own `li`
//! with every estimator (and a path tracer), into a film, and requires `film.rejected() == 0`
//! and an image without NaN or infinity. Huge-but-finite values are allowed.

mod common;

use common::{all, square};
use glam::Vec3;
use lumiere::accel::{EmbreeOptions, EmbreeTracer};
use lumiere::embree::enable_flush_to_zero;
use lumiere::film::Film;
use lumiere::geometry::{Ray, TriangleMesh};
use lumiere::integrator::{li, Context, Settings, Stats};
use lumiere::sampling::{Rng, SampleStream};
use lumiere::scene::{load_obj_str, LoadOptions, Material, PointLight, Scene};
use std::path::Path;
use std::sync::Arc;

/// A scene of a receiver plane z = 0 (half-size 10), extra triangles and lights.
struct Case {
    name: &'static str,
    scene: Scene,
    /// Camera rays: (origin, direction).
    rays: Vec<(Vec3, Vec3)>,
}

fn build(
    name: &'static str,
    tris: &[([Vec3; 3], u32)],
    le: Vec3,
    point_lights: Vec<PointLight>,
    rays: Vec<(Vec3, Vec3)>,
) -> Case {
    let s = 10.0;
    let mut positions = vec![
        Vec3::new(-s, -s, 0.0),
        Vec3::new(s, -s, 0.0),
        Vec3::new(s, s, 0.0),
        Vec3::new(-s, s, 0.0),
    ];
    let mut indices = vec![[0, 1, 2], [0, 2, 3]];
    let mut materials = vec![0, 0];
    for (t, m) in tris {
        let b = positions.len() as u32;
        positions.extend_from_slice(t);
        indices.push([b, b + 1, b + 2]);
        materials.push(*m);
    }
    let mesh = TriangleMesh::new(positions, indices, None, materials).unwrap();
    let mats = vec![
        Material {
            kd: Vec3::new(0.8, 0.5, 0.0),
            ..Material::new("receiver")
        },
        Material {
            ke: le,
            ..Material::new("light")
        },
        Material {
            kd: Vec3::splat(0.5),
            ks: Vec3::splat(0.4),
            ns: 1e4,
            ..Material::new("glossy")
        },
    ];
    let scene = Scene::new(mesh, mats, point_lights, Vec::new()).unwrap();
    Case { name, scene, rays }
}

fn quad(q: [Vec3; 4], m: u32) -> [([Vec3; 3], u32); 2] {
    [([q[0], q[1], q[2]], m), ([q[0], q[2], q[3]], m)]
}

/// Rays straight down onto the plane at x = d for d over many decades (towards a contact line
/// at x = 0), from just above.
fn approach_rays() -> Vec<(Vec3, Vec3)> {
    let mut rays = Vec::new();
    for k in 0..=38 {
        let d = 10f32.powi(-k);
        for y in [0.0f32, 0.3, 0.499_999, 0.5] {
            rays.push((Vec3::new(d, y, 1e-3), Vec3::NEG_Z));
        }
    }
    rays
}

fn cases() -> Vec<Case> {
    let le = Vec3::new(17.0, 12.0, 0.0); // a zero channel: 0 · ∞ would be NaN
    let wall = square(Vec3::new(0.0, 0.0, 0.5), Vec3::X, 1.0); // standing on the plane, facing +x
    let overhead = square(Vec3::new(0.0, 0.0, 1.0), Vec3::NEG_Z, 1.0);
    let down = |x: f32, y: f32| (Vec3::new(x, y, 0.5), Vec3::NEG_Z);
    let grid: Vec<_> = (0..64)
        .map(|i| down(-0.6 + 0.02 * i as f32, 0.13))
        .collect();
    let mut v = Vec::new();
    // Receivers touching the light: a light standing on the receiver plane.
    v.push(build(
        "light touching the receiver",
        &quad(wall, 1),
        le,
        vec![],
        approach_rays(),
    ));
    v.push(build(
        "light touching the receiver, L_e = 1e30",
        &quad(wall, 1),
        Vec3::new(1e30, 1e30, 0.0),
        vec![],
        approach_rays(),
    ));
    // Point lights at vanishing height above the receiver.
    let pls = (1..=40)
        .map(|k| PointLight {
            position: Vec3::new(0.1 * k as f32 - 2.0, 0.0, 10f32.powi(-k)),
            intensity: Vec3::new(1e3, 1.0, 0.0),
        })
        .collect();
    let rays = (1..=40)
        .map(|k| (Vec3::new(0.1 * k as f32 - 2.0, 0.0, 0.5), Vec3::NEG_Z))
        .collect();
    v.push(build("point lights touching", &[], le, pls, rays));
    // A big light just above a small receiver: G A = A / h² is as large as the offsets let it
    // be (h ≈ 2e−5 of the receiver's scale), and L_e = 1e30 takes L_e f_r G A past f32's range.
    let r = 1e-3;
    let tiny_recv = [
        Vec3::new(-r, -r, 0.5),
        Vec3::new(r, -r, 0.5),
        Vec3::new(0.0, r, 0.5),
    ];
    let big_low = square(Vec3::new(0.0, 0.0, 0.5 + 4e-5 * r), Vec3::NEG_Z, 1.0);
    let mut tris = quad(big_low, 1).to_vec();
    tris.push((tiny_recv, 0));
    let under: Vec<_> = (0..16)
        .map(|i| {
            (
                Vec3::new(-0.5 * r + r * i as f32 / 16.0, 0.0, 0.5 + 2e-5 * r),
                Vec3::NEG_Z,
            )
        })
        .collect();
    v.push(build(
        "L_e = 1e30 just above a receiver",
        &tris,
        Vec3::new(1e30, 1e30, 0.0),
        vec![],
        under,
    ));
    // Sliver emitters and receivers.
    let sliver = [
        Vec3::new(-0.5, 0.0, 1.0),
        Vec3::new(0.5, 1e-7, 1.0),
        Vec3::new(0.5, 0.0, 1.0),
    ];
    v.push(build(
        "sliver emitter",
        &[(sliver, 1)],
        Vec3::new(1e30, 3.0, 0.0),
        vec![],
        grid.clone(),
    ));
    let recv = [
        Vec3::new(-0.6, 0.13 - 1e-6, 0.2),
        Vec3::new(0.7, 0.13 - 1e-6, 0.2),
        Vec3::new(0.7, 0.13 + 1e-6, 0.2 + 1e-7),
    ];
    let mut tris = quad(overhead, 1).to_vec();
    tris.push((recv, 0));
    v.push(build("sliver receiver", &tris, le, vec![], grid.clone()));
    // Grazing: a light barely above the plane, lit and seen at grazing angles, and a glossy
    // receiver with a sharp lobe.
    let low = square(Vec3::new(0.0, 0.0, 1e-4), Vec3::NEG_Z, 2.0);
    let grazing: Vec<_> = (0..40)
        .map(|i| {
            let x = 1.0 + 0.1 * i as f32;
            (
                Vec3::new(x, 0.0, 1e-3),
                Vec3::new(-1.0, 0.0, -1e-3 * (1.0 + i as f32)).normalize(),
            )
        })
        .collect();
    v.push(build(
        "grazing light and view",
        &quad(low, 1),
        le,
        vec![],
        grazing,
    ));
    let mut tris = quad(overhead, 1).to_vec();
    tris.extend(quad(square(Vec3::new(0.0, 2.0, 0.2), Vec3::Z, 1.0), 2));
    let glossy: Vec<_> = (0..64).map(|i| down(-0.5 + i as f32 / 64.0, 2.0)).collect();
    v.push(build("sharp glossy lobe", &tris, le, vec![], glossy));
    // A light whose corner coincides with the receiver point: d = 0 exactly.
    let corner = [
        Vec3::new(0.25, 0.25, 0.0),
        Vec3::new(0.25, 1.0, 1.0),
        Vec3::new(0.25, -1.0, 1.0),
    ];
    v.push(build(
        "receiver at the light's vertex",
        &[(corner, 1)],
        le,
        vec![],
        vec![(Vec3::new(0.25, 0.25, 0.2), Vec3::NEG_Z)],
    ));
    v
}

fn check(case: &Case, method: &str, max_depth: u32) {
    let tracer = EmbreeTracer::build(Arc::clone(&case.scene.mesh), &EmbreeOptions::default())
        .expect("embree");
    let ctx = Context::new(
        &case.scene,
        &tracer,
        Settings {
            direct: method.parse().unwrap(),
            samples: 16,
            max_depth,
            seed: 6,
            ..Settings::default()
        },
    );
    let mut film = Film::new(case.rays.len() as u32, 1);
    let mut stats = Stats::default();
    for (i, &(o, d)) in case.rays.iter().enumerate() {
        for s in 0..8 {
            let mut stream = SampleStream::from_rng(Rng::new(6, i as u64, s));
            let l = li(&ctx, &Ray::new(o, d), &mut stream, &mut stats);
            assert!(
                l.is_finite() && l.min_element() >= 0.0,
                "{} / {method} / depth {max_depth}: ray {i} {o} {d} gave {l}",
                case.name
            );
            film.add_sample(i as u32, 0, l);
        }
    }
    assert_eq!(film.rejected(), 0, "{} / {method}", case.name);
    assert_eq!(
        film.to_image().non_finite_count(),
        0,
        "{} / {method}",
        case.name
    );
}

#[test]
fn nothing_non_finite_reaches_the_film() {
    for flush in [false, true] {
        if flush {
            // Render threads run with FTZ/DAZ: denormal distances become 0 there.
            enable_flush_to_zero();
        }
        for case in cases() {
            for method in all() {
                check(&case, method, 1);
            }
            check(&case, "mis", 4);
            check(&case, "area", 4);
        }
    }
}

#[test]
fn bad_vertices_and_degenerate_triangles_are_dropped_with_counts() {
    let obj = "\
v 0 0 0
v 1 0 0
v 0 1 0
v nan 0 0
v inf 1 0
v 2 0 0
v 0 0 -inf
f 1 2 3
f 1 4 3
f 5 2 3
f 1 2 7
f 1 2 6
f 1 1 3
f 2 2 2
";
    let scene = load_obj_str(obj, Path::new("bad.obj"), &LoadOptions::default()).unwrap();
    assert_eq!(scene.triangle_count(), 1, "{:?}", scene.warnings);
    let has = |needle: &str| scene.warnings.iter().any(|w| w.contains(needle));
    assert!(
        has("3 triangle(s) with a non-finite"),
        "{:?}",
        scene.warnings
    );
    assert!(
        has("3 zero-area triangle(s) dropped"),
        "{:?}",
        scene.warnings
    );
}
