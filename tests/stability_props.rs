//! Property tests: random triangles, normals, rays and sample points. Warps stay
//! in their domains with finite positive densities where they produce samples; frames stay
//! orthonormal; every estimator returns finite, non-negative radiance on small random scenes.

mod common;

use common::all;
use glam::{Vec2, Vec3};
use lumiere::accel::{EmbreeOptions, EmbreeTracer};
use lumiere::geometry::{Ray, TriangleMesh};
use lumiere::integrator::{li, Context, Settings, Stats};
use lumiere::sampling::{
    cosine_hemisphere_pdf, fibonacci_point, phong_lobe_pdf, sample_concentric_disk,
    sample_cosine_hemisphere, sample_phong_lobe, sample_spherical_triangle,
    sample_uniform_hemisphere, sample_uniform_triangle, spherical_triangle_solid_angle,
    triangle_point, Frame, OnbKind, Rng, SampleStream,
};
use lumiere::scene::{Material, Scene};
use proptest::prelude::*;
use std::sync::Arc;

fn unit() -> impl Strategy<Value = f32> {
    // [0, 1) including the ends' neighbours.
    prop_oneof![0.0f32..1.0, Just(0.0f32), Just(1.0 - f32::EPSILON / 2.0)]
}

fn u2() -> impl Strategy<Value = Vec2> {
    (unit(), unit()).prop_map(|(a, b)| Vec2::new(a, b))
}

fn coord() -> impl Strategy<Value = f32> {
    prop_oneof![-10.0f32..10.0, Just(0.0f32), Just(-0.0f32)]
}

fn point() -> impl Strategy<Value = Vec3> {
    (coord(), coord(), coord()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn normal() -> impl Strategy<Value = Vec3> {
    prop_oneof![
        point().prop_filter_map("zero", |p| p.try_normalize()),
        // Near −z, where Frisvad fails and Duff must not.
        (-1e-4f32..1e-4, -1e-4f32..1e-4).prop_map(|(x, y)| Vec3::new(x, y, -1.0).normalize()),
        Just(Vec3::NEG_Z),
        Just(Vec3::new(1.0, 0.0, -0.0)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn hemisphere_warps_stay_on_the_hemisphere(u in u2(), e in 0.0f32..1e4) {
        for (w, pdf) in [
            (sample_uniform_hemisphere(u), 0.5 / std::f32::consts::PI),
            {
                let w = sample_cosine_hemisphere(u);
                (w, cosine_hemisphere_pdf(w.z))
            },
        ] {
            prop_assert!(w.is_finite() && w.z >= 0.0, "{w}");
            prop_assert!((w.length() - 1.0).abs() < 1e-5, "{w}");
            prop_assert!(pdf.is_finite() && pdf >= 0.0);
            prop_assert!(pdf > 0.0 || w.z == 0.0, "zero pdf at {w}");
        }
        let lobe = sample_phong_lobe(u, e);
        prop_assert!(lobe.is_finite() && (lobe.length() - 1.0).abs() < 1e-4 && lobe.z >= 0.0, "{lobe}");
        let pdf = phong_lobe_pdf(lobe.z, e);
        prop_assert!(pdf.is_finite() && (pdf > 0.0 || lobe.z == 0.0), "e = {e}, {lobe}, pdf {pdf}");
        let d = sample_concentric_disk(u);
        prop_assert!(d.is_finite() && d.length() <= 1.0 + 1e-6);
    }

    #[test]
    fn fibonacci_points_stay_in_the_square(i in 0u32..1 << 24, k in 0u32..25, r in -1e3f64..1e3) {
        let n = (1u32 << k).max(i + 1);
        let u = fibonacci_point(i, n, r);
        prop_assert!((0.0..1.0).contains(&u.x) && (0.0..1.0).contains(&u.y), "{u}");
    }

    #[test]
    fn triangle_samples_stay_on_the_triangle(a in point(), b in point(), c in point(), u in u2()) {
        let (beta, gamma) = sample_uniform_triangle(u);
        prop_assert!(beta >= 0.0 && gamma >= 0.0 && beta + gamma <= 1.0 + 1e-6);
        let p = triangle_point(a, b, c, beta, gamma);
        let lo = a.min(b).min(c) - Vec3::splat(1e-4);
        let hi = a.max(b).max(c) + Vec3::splat(1e-4);
        prop_assert!(p.cmpge(lo).all() && p.cmple(hi).all(), "{p} outside {lo}..{hi}");
    }

    #[test]
    fn spherical_triangle_samples_are_inside_with_finite_pdf(
        a in normal(), b in normal(), c in normal(), u in u2()
    ) {
        let omega = spherical_triangle_solid_angle(a, b, c);
        prop_assert!(omega.is_finite() && omega >= 0.0, "Ω = {omega}");
        if let Some((w, pdf)) = sample_spherical_triangle(a, b, c, u) {
            prop_assert!(w.is_finite() && (w.length() - 1.0).abs() < 1e-4, "{w}");
            prop_assert!(pdf.is_finite() && pdf > 0.0, "pdf {pdf}, Ω {omega}");
        }
    }

    #[test]
    fn stable_frames_are_orthonormal(n in normal()) {
        for kind in [OnbKind::Duff, OnbKind::Naive] {
            let f = Frame::new(kind, n);
            prop_assert!(f.orthonormality_error() < 1e-6, "{kind} {n}: {f:?}");
        }
    }
}

/// A random small scene: a few triangles (some emissive, some glossy), a camera ray.
fn scene_strategy() -> impl Strategy<Value = (Vec<[Vec3; 3]>, Vec<u32>, Vec3, Vec3, f32)> {
    (
        prop::collection::vec((point(), point(), point()), 2..8),
        prop::collection::vec(0u32..3, 8),
        point(),
        normal(),
        prop_oneof![Just(1.0f32), Just(1e30f32), 1e-6f32..1e6],
    )
        .prop_map(|(tris, mats, o, d, le)| {
            let tris: Vec<[Vec3; 3]> = tris.into_iter().map(|(a, b, c)| [a, b, c]).collect();
            (tris, mats, o, d, le)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn estimators_return_finite_non_negative_radiance(
        (tris, mats, o, d, le) in scene_strategy(), seed in 0u64..1000
    ) {
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        let mut materials = Vec::new();
        for (i, t) in tris.iter().enumerate() {
            // Skip exact degenerates: Scene::new expects a loader-checked mesh.
            if (t[1] - t[0]).cross(t[2] - t[0]).length_squared() == 0.0 {
                continue;
            }
            let b = positions.len() as u32;
            positions.extend_from_slice(t);
            indices.push([b, b + 1, b + 2]);
            materials.push(mats[i % mats.len()]);
        }
        prop_assume!(!indices.is_empty());
        materials[0] = 1; // at least one emitter
        let mesh = TriangleMesh::new(positions, indices, None, materials).unwrap();
        let mats = vec![
            Material { kd: Vec3::new(0.7, 0.3, 0.0), ..Material::new("diffuse") },
            Material { ke: Vec3::new(le, 0.5 * le, 0.0), kd: Vec3::splat(0.2), ..Material::new("light") },
            Material { kd: Vec3::splat(0.3), ks: Vec3::splat(0.6), ns: 500.0, ..Material::new("glossy") },
        ];
        let scene = Scene::new(mesh, mats, Vec::new(), Vec::new()).unwrap();
        let tracer = EmbreeTracer::build(Arc::clone(&scene.mesh), &EmbreeOptions::default()).unwrap();
        // Aim at a random triangle's centroid from o when possible, so rays do hit something.
        let [a, b, c] = scene.mesh.triangle(seed as u32 % scene.triangle_count() as u32);
        let dir = ((a + b + c) / 3.0 - o).try_normalize().unwrap_or(d);
        for method in all() {
            for max_depth in [1, 3] {
                let ctx = Context::new(&scene, &tracer, Settings {
                    direct: method.parse().unwrap(),
                    samples: 4,
                    max_depth,
                    seed,
                    ..Settings::default()
                });
                let mut stats = Stats::default();
                for ray in [Ray::new(o, dir), Ray::new(o, d)] {
                    let mut stream = SampleStream::from_rng(Rng::new(seed, 0, 0));
                    let l = li(&ctx, &ray, &mut stream, &mut stats);
                    prop_assert!(l.is_finite() && l.min_element() >= 0.0,
                        "{method} depth {max_depth}: {l} for ray {ray:?}");
                }
            }
        }
    }
}
