//! Self-intersection across scales: no shadow or direction ray of the area
//! estimator is blocked by its own receiver or light on the Cornell box scaled by 1e−4 … 1e6,
//! translated to 1e5 from the origin, and (beyond that range) scaled by 1e−6 and 1e−8; the film
//! rejects nothing; and the image matches the unit-scale one (same seed) far below the
//! difference of two independent seeds.

use lumiere::integrator::{Context, DirectMethod, Settings, ALL_METHODS};
use lumiere::metrics::{compare_with, CompareOptions};
use lumiere::render::{render, RenderOptions};
use lumiere::stability::acne::{embree_tracer, measure_acne, placed_scene, Placement};
use std::path::Path;

const SIDE: u32 = 48;
const SPP: u32 = 1;
/// A same-seed render at another scale differs from the unit one only by rounding; measured
/// relMSE ≤ 5.3e−5 (the translated box) against a seed-pair relMSE of a few hundred at this
/// size. Require it below 1e−6 of the seed pair's.
const SAME_SEED_FRACTION: f64 = 1e-6;

fn run(
    p: Placement,
    seed: u64,
) -> (
    lumiere::film::Image,
    u64,
    lumiere::stability::acne::AcneReport,
) {
    let (scene, camera) =
        placed_scene(Path::new("scenes/cornell-box.toml"), p, SIDE, SIDE).unwrap();
    let tracer = embree_tracer(&scene).unwrap();
    let ctx = Context::new(
        &scene,
        &tracer,
        Settings {
            direct: DirectMethod::Area,
            samples: 8,
            seed,
            ..Settings::default()
        },
    );
    let opts = RenderOptions {
        samples: 0..SPP,
        spp: SPP,
        crop: None,
        threads: Some(2),
        progress: false,
        ..Default::default()
    };
    let out = render(&ctx, &camera, &opts, None).unwrap();
    (
        out.film.to_image(),
        out.film.rejected(),
        measure_acne(&ctx, &camera, SPP),
    )
}

#[test]
fn no_acne_at_any_scale_and_the_image_does_not_change() {
    let no_flip = CompareOptions {
        flip: false,
        ..CompareOptions::default()
    };
    let (reference, _, _) = run(Placement::scaled(1.0), 0);
    let (other, _, _) = run(Placement::scaled(1.0), 1);
    let noise = compare_with(&other, &reference, &no_flip).unwrap().rel_mse;
    assert!(noise > 0.0);
    for p in Placement::SWEEP.into_iter().chain(Placement::TINY) {
        let (img, rejected, r) = run(p, 0);
        let label = p.label();
        assert!(r.shadow_rays > 10_000, "{label}: {r:?}");
        assert_eq!(r.acne_receiver + r.acne_light, 0, "{label}: {r:?}");
        assert_eq!(r.direction_self_hits, 0, "{label}: {r:?}");
        assert_eq!(rejected, 0, "{label}");
        assert_eq!(img.non_finite_count(), 0, "{label}");
        let rel = compare_with(&img, &reference, &no_flip).unwrap().rel_mse;
        assert!(
            rel <= SAME_SEED_FRACTION * noise,
            "{label}: relMSE {rel:e} against the unit scale, seed pair {noise:e}"
        );
    }
}

#[test]
fn cornell_box_film_rejects_nothing_with_any_estimator() {
    let (scene, camera) = placed_scene(
        Path::new("scenes/cornell-box.toml"),
        Placement::scaled(1.0),
        32,
        32,
    )
    .unwrap();
    let tracer = embree_tracer(&scene).unwrap();
    for name in ALL_METHODS.map(DirectMethod::name) {
        for max_depth in [1, 8] {
            let ctx = Context::new(
                &scene,
                &tracer,
                Settings {
                    direct: name.parse().unwrap(),
                    samples: 4,
                    max_depth,
                    ..Settings::default()
                },
            );
            let opts = RenderOptions {
                samples: 0..2,
                spp: 2,
                crop: None,
                threads: Some(2),
                progress: false,
                ..Default::default()
            };
            let out = render(&ctx, &camera, &opts, None).unwrap();
            assert_eq!(out.film.rejected(), 0, "{name}, depth {max_depth}");
            assert_eq!(out.film.to_image().non_finite_count(), 0, "{name}");
        }
    }
}
