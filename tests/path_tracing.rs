//! Indirect light against closed forms and against each other: the white furnace for every
//! estimator and depth, unbiasedness of area / solid-angle / MIS and of Russian roulette, the
//! variance advantage of solid-angle sampling near a large light, and the glossy lobe.
//!
//! Tolerances come from the estimators' own variance: a mean of M independent samples with
//! sample standard deviation σ is compared with the closed form within 5 σ/√M (the chance of a
//! false failure per check is below 1e-6); deterministic point sets get their quadrature bound.

use glam::Vec3;
use lumiere::accel::{EmbreeOptions, EmbreeTracer};
use lumiere::geometry::{Ray, TriangleMesh};
use lumiere::integrator::{li, Bsdf, Context, DirectMethod, Settings, Stats, ALL_METHODS};
use lumiere::sampling::{chi2::chi2_test, OnbKind, Rng, Sampler, SamplerKind, ALL_SAMPLERS};
use lumiere::scene::{Material, Scene};
use std::f32::consts::PI;
use std::sync::Arc;

/// Mean and standard error of the mean.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// A closed UV sphere of radius 1 whose triangles face inwards (their winding normals point to
/// the centre), every one emitting `le` and reflecting with albedo `rho`.
fn furnace(rho: f32, le: f32) -> Scene {
    let (nt, np) = (24u32, 48u32);
    let mut p = vec![Vec3::Y, -Vec3::Y];
    for i in 1..nt {
        let th = PI * i as f32 / nt as f32;
        for j in 0..np {
            let ph = 2.0 * PI * j as f32 / np as f32;
            p.push(Vec3::new(
                th.sin() * ph.cos(),
                th.cos(),
                th.sin() * ph.sin(),
            ));
        }
    }
    let ring = |i: u32, j: u32| 2 + (i - 1) * np + (j % np);
    let mut idx = Vec::new();
    for j in 0..np {
        idx.push([0, ring(1, j + 1), ring(1, j)]);
        idx.push([1, ring(nt - 1, j), ring(nt - 1, j + 1)]);
    }
    for i in 1..nt - 1 {
        for j in 0..np {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j),
                ring(i + 1, j + 1),
            );
            idx.push([a, b, d]);
            idx.push([a, d, c]);
        }
    }
    // Orient every triangle towards the centre.
    for t in idx.iter_mut() {
        let [a, b, c] = t.map(|i| p[i as usize]);
        if (b - a).cross(c - a).dot(a + b + c) > 0.0 {
            t.swap(1, 2);
        }
    }
    let n = idx.len();
    let mesh = TriangleMesh::new(p, idx, None, vec![0; n]).unwrap();
    let mut m = Material::new("furnace");
    m.kd = Vec3::splat(rho);
    m.ke = Vec3::splat(le);
    Scene::new(mesh, vec![m], vec![], vec![]).unwrap()
}

/// `count` radiance samples along `ray`: samples 0..count of one pixel of the settings'
/// sampler (luminance: all channels are equal here, so the red channel is used). Independent
/// for the independent sampler; for the Sobol samplers one scrambled sequence, whose mean is
/// closer to the integral than the iid standard error of [`mean_se`] says, so the tolerances
/// below hold for it too.
fn samples(scene: &Scene, settings: Settings, ray: Ray, count: u32) -> (Vec<f64>, Stats) {
    let tracer = EmbreeTracer::build(Arc::clone(&scene.mesh), &EmbreeOptions::default()).unwrap();
    let ctx = Context::new(scene, &tracer, settings);
    let sampler = Sampler::new(ctx.settings.sampler, ctx.settings.seed, (1, 1), count, 1).unwrap();
    let mut stats = Stats::default();
    let v = (0..count)
        .map(|i| li(&ctx, &ray, &mut sampler.stream(0, 0, i), &mut stats).x as f64)
        .collect();
    (v, stats)
}

fn settings(direct: DirectMethod, samples: u32, max_depth: u32) -> Settings {
    Settings {
        direct,
        samples,
        max_depth,
        onb: OnbKind::Duff,
        seed: 1,
        russian_roulette: true,
        sampler: SamplerKind::Independent,
    }
}

/// `s` with another sampler.
fn with(sampler: SamplerKind, s: Settings) -> Settings {
    Settings { sampler, ..s }
}

/// The rectangle rule's bias for a constant integrand: the grid integrates cos θ sin θ over
/// n_θ midpoints, whose relative error is ≈ (π/2)²/(6 n_θ²)... bounded here by 1/n_θ² (n_θ ≥ 4).
fn grid_bias_bound(samples: u32) -> f64 {
    let (nt, _) = lumiere::sampling::grid_dims(samples);
    1.0 / (nt as f64 * nt as f64)
}

#[test]
fn white_furnace_every_estimator_every_depth() {
    let ray = Ray::new(
        Vec3::new(0.1, -0.2, 0.05),
        Vec3::new(0.3, 0.5, -0.8).normalize(),
    );
    for rho in [0.5f32, 0.8] {
        let le = 1.0f32;
        let scene = furnace(rho, le);
        // With --max-depth D (D reflections counted), L = L_e Σ_{k=0..D} ρ^k; the limit is L_e/(1−ρ).
        for depth in [1u32, 2, 5, 64] {
            let exact = if depth == 64 {
                le as f64 / (1.0 - rho as f64)
            } else {
                (0..=depth)
                    .map(|k| le as f64 * (rho as f64).powi(k as i32))
                    .sum()
            };
            for (method, sampler) in ALL_METHODS
                .into_iter()
                .flat_map(|m| ALL_SAMPLERS.map(|s| (m, s)))
            {
                let n = if method.is_deterministic() { 64 } else { 4 };
                let s = with(sampler, settings(method, n, depth));
                let (v, _) = samples(&scene, s, ray, 4000);
                let (m, se) = mean_se(&v);
                let bias = if method == DirectMethod::Grid {
                    // The grid's bias affects every reflection's direct estimate.
                    grid_bias_bound(n) * exact
                } else {
                    0.0
                };
                let tol = 5.0 * se + bias + 1e-5 * exact;
                assert!(
                    (m - exact).abs() <= tol,
                    "rho {rho}, depth {depth}, {method}, {sampler}: {m} vs {exact} (se {se}, tol {tol})"
                );
            }
        }
    }
}

/// The committed Cornell box (its published geometry, area light from `Ke`).
fn cornell_box() -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.obj");
    lumiere::scene::load_obj(&path, &Default::default()).unwrap()
}

/// Per-pixel-region means over independent seeds for a small image of the room.
fn region_means(scene: &Scene, s: Settings, seeds: u64) -> Vec<(f64, f64)> {
    let eye = Vec3::new(0.5, 0.5, -1.2);
    let cam = lumiere::scene::Camera::look_at(eye, Vec3::new(0.5, 0.5, 0.5), Vec3::Y, 50.0, 16, 16)
        .unwrap();
    let tracer = EmbreeTracer::build(Arc::clone(&scene.mesh), &EmbreeOptions::default()).unwrap();
    // 4 regions (quadrants), each averaged per seed; mean and standard error over seeds.
    let mut per_region: Vec<Vec<f64>> = vec![Vec::new(); 4];
    for seed in 0..seeds {
        let ctx = Context::new(scene, &tracer, Settings { seed, ..s.clone() });
        let sampler = Sampler::new(s.sampler, seed, (16, 16), 1, 1).unwrap();
        let mut sums = [0.0f64; 4];
        let mut stats = Stats::default();
        for y in 0..16u32 {
            for x in 0..16u32 {
                let mut stream = sampler.stream(x, y, 0);
                let j = stream.get_pixel_2d();
                let ray = cam.generate_ray(x as f32 + j.x, y as f32 + j.y);
                let l = li(&ctx, &ray, &mut stream, &mut stats);
                sums[((y / 8) * 2 + x / 8) as usize] += (l.x + l.y + l.z) as f64 / 3.0 / 64.0;
            }
        }
        for (r, v) in per_region.iter_mut().zip(sums) {
            r.push(v);
        }
    }
    per_region.iter().map(|v| mean_se(v)).collect()
}

fn assert_same(a: &[(f64, f64)], b: &[(f64, f64)], what: &str) {
    for (i, ((ma, sa), (mb, sb))) in a.iter().zip(b).enumerate() {
        let tol = 5.0 * (sa * sa + sb * sb).sqrt();
        assert!(
            (ma - mb).abs() <= tol,
            "{what}, region {i}: {ma} vs {mb} (tol {tol})"
        );
    }
}

#[test]
fn area_solid_angle_and_mis_converge_to_the_same_image() {
    let scene = cornell_box();
    let seeds = 48;
    for sampler in ALL_SAMPLERS {
        let region = |m| region_means(&scene, with(sampler, settings(m, 2, 4)), seeds);
        let area = region(DirectMethod::Area);
        let sa = region(DirectMethod::SolidAngle);
        let mis = region(DirectMethod::Mis);
        assert_same(&area, &sa, &format!("area vs solid-angle ({sampler})"));
        assert_same(&area, &mis, &format!("area vs mis ({sampler})"));
        assert!(area.iter().all(|(m, _)| *m > 0.0));
    }
}

#[test]
fn russian_roulette_is_unbiased() {
    let scene = cornell_box();
    for sampler in ALL_SAMPLERS {
        let s = with(sampler, settings(DirectMethod::Mis, 1, 12));
        let on = region_means(&scene, s.clone(), 64);
        let off = region_means(
            &scene,
            Settings {
                russian_roulette: false,
                ..s
            },
            64,
        );
        assert_same(&on, &off, &format!("roulette on vs off ({sampler})"));
    }
}

#[test]
fn solid_angle_sampling_has_lower_variance_than_area_near_a_large_light() {
    // A receiver 0.05 below the centre of a 2×2 light: area sampling's 1/d² weight varies a lot.
    let light = [
        Vec3::new(-1., 1., -1.),
        Vec3::new(1., 1., -1.),
        Vec3::new(1., 1., 1.),
        Vec3::new(-1., 1., 1.),
    ];
    let floor = [
        Vec3::new(-5., 0.95, -5.),
        Vec3::new(5., 0.95, -5.),
        Vec3::new(5., 0.95, 5.),
        Vec3::new(-5., 0.95, 5.),
    ];
    let mut p = light.to_vec();
    p.extend(floor);
    // Light faces down (−y), floor faces up (+y).
    let idx = vec![[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6]];
    let mesh = TriangleMesh::new(p, idx, None, vec![1, 1, 0, 0]).unwrap();
    let mut white = Material::new("white");
    white.kd = Vec3::splat(0.5);
    let mut lamp = Material::new("lamp");
    lamp.ke = Vec3::ONE;
    let scene = Scene::new(mesh, vec![white, lamp], vec![], vec![]).unwrap();
    assert!(
        scene.emitters.iter().all(|e| e.n.y < 0.0),
        "the light faces the floor"
    );
    let ray = Ray::new(Vec3::new(0.1, 0.97, 0.0), -Vec3::Y);
    let (a, _) = samples(&scene, settings(DirectMethod::Area, 1, 1), ray, 20000);
    let (s, _) = samples(&scene, settings(DirectMethod::SolidAngle, 1, 1), ray, 20000);
    let var = |v: &[f64]| {
        let (m, se) = mean_se(v);
        (m, se * se * v.len() as f64)
    };
    let ((ma, va), (ms, vs)) = (var(&a), var(&s));
    assert!(
        (ma - ms).abs() < 5.0 * ((va + vs) / 20000.0).sqrt(),
        "{ma} vs {ms}"
    );
    assert!(vs < 0.5 * va, "solid-angle variance {vs} vs area {va}");
}

fn glossy(kd: f32, ks: f32, ns: f32) -> Bsdf {
    let mut m = Material::new("glossy");
    m.kd = Vec3::splat(kd);
    m.ks = Vec3::splat(ks);
    m.ns = ns;
    Bsdf::new(&m, Vec3::Z)
}

#[test]
fn glossy_lobe_reflects_at_most_what_it_receives() {
    // ∫ f cos dω over the hemisphere by a fine midpoint rule in (cos θ, φ) (uniform in solid angle).
    for ns in [1.0f32, 10.0, 100.0, 1000.0] {
        let b = glossy(0.0, 1.0, ns);
        for theta_o in [0.0f32, 0.5, 1.2, 1.5] {
            let wo = Vec3::new(theta_o.sin(), 0.0, theta_o.cos());
            let (nc, np) = (1500, 1500);
            let mut sum = 0.0f64;
            for i in 0..nc {
                let c = (i as f32 + 0.5) / nc as f32;
                let s = (1.0 - c * c).sqrt();
                for j in 0..np {
                    let ph = 2.0 * PI * (j as f32 + 0.5) / np as f32;
                    let wi = Vec3::new(s * ph.cos(), s * ph.sin(), c);
                    sum += (b.f(wo, wi).x * c) as f64;
                }
            }
            let albedo = sum * 2.0 * std::f64::consts::PI / (nc * np) as f64;
            assert!(
                albedo <= 1.0 + 2e-3,
                "ns {ns}, θo {theta_o}: albedo {albedo}"
            );
            assert!(albedo > 0.0);
        }
    }
}

#[test]
fn bsdf_sampling_matches_its_pdf() {
    // Chi-square of sampled directions against ∫_bin pdf dω, in (cos θ, φ) bins.
    let (nc, np) = (10usize, 20usize);
    for (kd, ks, ns) in [
        (0.6f32, 0.0f32, 0.0f32),
        (0.3, 0.6, 20.0),
        (0.0, 0.9, 200.0),
    ] {
        let b = glossy(kd, ks, ns);
        let wo = Vec3::new(0.5, 0.1, 0.86).normalize();
        let n = 200_000u64;
        let mut obs = vec![0u64; nc * np];
        let mut rng = Rng::new(9, 0, 0);
        let mut failed = 0u64;
        for _ in 0..n {
            match b.sample(wo, rng.next_2d(), OnbKind::Duff) {
                Some(s) if s.wi.z > 0.0 => {
                    let ci = ((s.wi.z * nc as f32) as usize).min(nc - 1);
                    let phi = s.wi.y.atan2(s.wi.x).rem_euclid(2.0 * PI);
                    let pj = ((phi / (2.0 * PI) * np as f32) as usize).min(np - 1);
                    obs[ci * np + pj] += 1;
                }
                _ => failed += 1,
            }
        }
        // Expected counts: integrate the pdf over each bin with a sub-grid.
        let sub = 24;
        let mut exp = vec![0f64; nc * np];
        for ci in 0..nc {
            for pj in 0..np {
                let mut acc = 0.0f64;
                for a in 0..sub {
                    for c in 0..sub {
                        let cz = (ci as f32 + (a as f32 + 0.5) / sub as f32) / nc as f32;
                        let ph = 2.0 * PI * (pj as f32 + (c as f32 + 0.5) / sub as f32) / np as f32;
                        let s = (1.0 - cz * cz).sqrt();
                        let wi = Vec3::new(s * ph.cos(), s * ph.sin(), cz);
                        acc += b.pdf(wo, wi) as f64;
                    }
                }
                let bin_area = 2.0 * std::f64::consts::PI / (nc * np) as f64;
                exp[ci * np + pj] = acc / (sub * sub) as f64 * bin_area * n as f64;
            }
        }
        // Samples that fell below the horizon are the pdf mass outside the hemisphere.
        let inside: f64 = exp.iter().sum();
        assert!(
            (inside + failed as f64 - n as f64).abs() < 5.0 * (n as f64).sqrt() + 0.01 * n as f64,
            "kd {kd} ks {ks}: {inside} expected inside, {failed} outside of {n}"
        );
        let r = chi2_test(&obs, &exp);
        assert!(
            r.p_value > 1e-3,
            "kd {kd} ks {ks} ns {ns}: chi2 {} dof {} p {}",
            r.statistic,
            r.dof,
            r.p_value
        );
    }
}
