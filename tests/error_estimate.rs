//! The per-pixel error estimate is calibrated: over many seeds, the measured squared error of the
//! pixels' gray values against a converged reference, pooled, equals the pooled estimated
//! variance of their means, for independent samples (sample variance) and for the Sobol
//! samplers (spread of independently scrambled batches). Per-pixel adaptive sampling stops where
//! its target is met; the image-level planner's reported image relMSE matches the measured one,
//! and its budget is kept.

use glam::Vec3;
use lumiere::accel::{EmbreeOptions, EmbreeTracer};
use lumiere::film::variance::image_rel_mse;
use lumiere::film::{ErrorModel, Film};
use lumiere::integrator::{Context, DirectMethod, Settings};
use lumiere::render::{render, Adaptive, Goal, RenderOptions, RenderOutput};
use lumiere::sampling::{SamplerKind, ALL_SAMPLERS};
use lumiere::scene::{load_obj, Camera, LoadOptions, Scene};
use std::path::Path;
use std::sync::Arc;

const OBJ: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.obj");
/// Image side: 32 × 32 pixels, every part of the box.
const SIDE: u32 = 32;
/// Seeds per sampler: 128 × 1024 pixel estimates, enough for the pooled ratio to have a
/// standard error near 0.022 (independent) and 0.037–0.040 (Sobol and zsobol, 8 batches of 4: 7
/// degrees of freedom per pixel), measured: the ±0.1 it is checked against is 2.5 of them or
/// more. Measured ratios: 0.965, 1.021, 1.041.
const SEEDS: u64 = 128;
const SPP: u32 = 32;
const REFERENCE_SPP: u32 = 8192;

struct Fixture {
    scene: Scene,
    tracer: EmbreeTracer,
    camera: Camera,
}

fn fixture() -> Fixture {
    fixture_of_side(SIDE)
}

fn fixture_of_side(side: u32) -> Fixture {
    let scene = load_obj(Path::new(OBJ), &LoadOptions::default()).unwrap();
    let tracer = EmbreeTracer::build(Arc::clone(&scene.mesh), &EmbreeOptions::default()).unwrap();
    let camera = Camera::look_at(
        Vec3::new(278.0, 273.0, -800.0),
        Vec3::new(278.0, 273.0, 0.0),
        Vec3::Y,
        39.3077,
        side,
        side,
    )
    .unwrap();
    Fixture {
        scene,
        tracer,
        camera,
    }
}

impl Fixture {
    fn render(&self, sampler: SamplerKind, seed: u64, opts: RenderOptions) -> Film {
        self.render_to_depth(sampler, seed, opts, 1)
    }

    fn render_to_depth(
        &self,
        sampler: SamplerKind,
        seed: u64,
        opts: RenderOptions,
        max_depth: u32,
    ) -> Film {
        self.render_output(sampler, seed, opts, max_depth).film
    }

    fn render_output(
        &self,
        sampler: SamplerKind,
        seed: u64,
        opts: RenderOptions,
        max_depth: u32,
    ) -> RenderOutput {
        let settings = Settings {
            direct: DirectMethod::Mis,
            samples: 1,
            max_depth,
            seed,
            sampler,
            ..Settings::default()
        };
        let ctx = Context::new(&self.scene, &self.tracer, settings);
        render(&ctx, &self.camera, &opts, None).unwrap()
    }
}

/// Each pixel's gray value (r + g + b)/3 and the estimated variance of it, from the film.
fn gray_and_variance(film: &Film) -> Vec<(f64, Option<f64>)> {
    film.sums()
        .iter()
        .zip(film.counts())
        .zip(film.relative_errors())
        .map(|((s, &c), e)| {
            let y = (s.x + s.y + s.z) / 3.0 / c as f64;
            // relative_errors is σ / (|y| + 0.01).
            (y, e.map(|e| (e * (y.abs() + 0.01)).powi(2)))
        })
        .collect()
}

#[test]
fn estimated_error_matches_measured_error_for_every_sampler() {
    let fx = fixture();
    let reference = fx.render(
        SamplerKind::Independent,
        1_000_003,
        RenderOptions {
            samples: 0..REFERENCE_SPP,
            spp: REFERENCE_SPP,
            ..Default::default()
        },
    );
    let reference = gray_and_variance(&reference);
    let mut independent_variance = None;
    for sampler in ALL_SAMPLERS {
        let batches = if sampler.is_quasi_random() { 8 } else { 1 };
        // Pooled over seeds and pixels: Σ measured squared error (less the reference's own
        // variance, which it also contains) and Σ estimated variance; the ratio's standard error
        // from the per-term spread (delta method).
        let (mut measured, mut estimated) = (Vec::new(), Vec::new());
        for seed in 0..SEEDS {
            let film = fx.render(
                sampler,
                seed,
                RenderOptions {
                    samples: 0..SPP,
                    spp: SPP,
                    error_batches: batches,
                    ..Default::default()
                },
            );
            assert_eq!(
                film.model(),
                if batches > 1 {
                    ErrorModel::Batches(batches)
                } else {
                    ErrorModel::Iid
                }
            );
            for ((y, var), (r, rvar)) in gray_and_variance(&film).into_iter().zip(&reference) {
                let var = var.expect("every pixel has an estimate");
                // Relative to the converged value, as relMSE weighs pixels.
                let w = (r.abs() + 0.01).powi(-2);
                measured.push(((y - r).powi(2) - rvar.unwrap()) * w);
                estimated.push(var * w);
            }
        }
        let n = measured.len() as f64;
        let (sm, se) = (measured.iter().sum::<f64>(), estimated.iter().sum::<f64>());
        let ratio = sm / se;
        // Var(ratio) ≈ Σ (m_i − ratio e_i)² / (Σ e)².
        let spread: f64 = measured
            .iter()
            .zip(&estimated)
            .map(|(m, e)| (m - ratio * e).powi(2))
            .sum();
        let ratio_se = spread.sqrt() / se;
        eprintln!(
            "{sampler}: measured / estimated squared error = {ratio:.4} ± {ratio_se:.4} over {n} pixel estimates; mean estimated variance {:.3e}",
            se / n
        );
        assert!(
            ratio_se < 0.045,
            "{sampler}: the test is too noisy to check ±0.1 ({ratio_se})"
        );
        assert!(
            (ratio - 1.0).abs() <= 0.1,
            "{sampler}: measured / estimated = {ratio} ± {ratio_se}"
        );
        // Calibrated to its own error, a low-discrepancy sampler estimates less than the
        // independent one at the same sample count.
        match independent_variance {
            None => independent_variance = Some(se / n),
            Some(v) => assert!(se / n < v, "{sampler}: {} vs independent {v}", se / n),
        }
    }
}

#[test]
fn adaptive_pixels_stop_below_the_target_or_at_the_maximum() {
    let fx = fixture();
    for sampler in [SamplerKind::Independent, SamplerKind::Sobol] {
        let a = Adaptive {
            goal: Goal::PixelError(0.02),
            min_spp: 16,
            max_spp: 256,
        };
        let opts = |threads| RenderOptions {
            samples: 0..a.max_spp,
            spp: a.max_spp,
            error_batches: 8,
            adaptive: Some(a.clone()),
            threads: Some(threads),
            ..Default::default()
        };
        let film = fx.render(sampler, 5, opts(2));
        let counts = film.counts();
        let errors = film.relative_errors();
        let mut stopped_early = 0;
        for (&c, e) in counts.iter().zip(&errors) {
            assert!(
                [16, 32, 64, 128, 256].contains(&c),
                "{sampler}: a pixel took {c} samples"
            );
            if c < 256 {
                stopped_early += 1;
                assert!(e.unwrap() <= 0.02, "{sampler}: stopped at {c} with {e:?}");
            }
        }
        assert!(
            stopped_early > 0 && stopped_early < counts.len(),
            "{sampler}: {stopped_early}"
        );
        // Deterministic for any thread count.
        let one = fx.render(sampler, 5, opts(1));
        assert!(one.sums() == film.sums() && one.counts() == film.counts());
    }
}

/// Image side of the image-level planner's check: the estimate's 3×3 medians need edges to be a
/// small part of the image (at 32 × 32 the box's edges and the light's rim are a tenth of it).
const PLAN_SIDE: u32 = 64;
/// Seeds of that check: the ratio of pooled measured to pooled estimated image relMSE then has a
/// standard error (printed; measured 0.006 independent, 0.016 zsobol) well below the ±0.15
/// checked. Measured ratios 1.002 and 1.031 uncorrected, 1.001 and 0.917 corrected for selection.
const PLAN_SEEDS: u64 = 16;
/// Path tracing to depth 3, the noise the planner is for. (On direct light alone, the medians of
/// the planner's estimate overstate the error at the sharp shadow and light edges: measured /
/// estimated 0.83 at 64², independent sampler.)
const PLAN_DEPTH: u32 = 3;
/// The reference of that check (its own noise is subtracted).
const PLAN_REFERENCE_SPP: u32 = 4096;

#[test]
fn image_plan_reports_the_relmse_it_reaches_and_keeps_its_budget() {
    let fx = fixture_of_side(PLAN_SIDE);
    let reference = fx.render_to_depth(
        SamplerKind::Independent,
        1_000_003,
        RenderOptions {
            samples: 0..PLAN_REFERENCE_SPP,
            spp: PLAN_REFERENCE_SPP,
            ..Default::default()
        },
        PLAN_DEPTH,
    );
    let reference = gray_and_variance(&reference);
    // The emitter and the pixels next to it (whose error is that of the light's edge) are left
    // out of the comparison.
    let s = PLAN_SIDE as i64;
    let emitter: Vec<bool> = reference.iter().map(|(y, _)| *y > 1.0).collect();
    let near_emitter: Vec<bool> = (0..s * s)
        .map(|i| {
            let (x, y) = (i % s, i / s);
            (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    (0..s).contains(&u) && (0..s).contains(&v) && emitter[(v * s + u) as usize]
                })
            })
        })
        .collect();
    let target = 0.08;
    for sampler in [SamplerKind::Independent, SamplerKind::ZSobol] {
        let opts = |goal, threads| RenderOptions {
            samples: 0..256,
            spp: 256,
            // As the command line's planner does (see PLANNED_ERROR_BATCHES).
            error_batches: 2,
            adaptive: Some(Adaptive {
                goal,
                min_spp: 16,
                max_spp: 256,
            }),
            threads: Some(threads),
            ..Default::default()
        };
        let (mut measured, mut estimated, mut corrected) = (Vec::new(), Vec::new(), Vec::new());
        let mut spread_counts = false;
        for seed in 0..PLAN_SEEDS {
            let out =
                fx.render_output(sampler, seed, opts(Goal::ImageError(target), 2), PLAN_DEPTH);
            let (film, factors) = (&out.film, out.selection.as_deref().unwrap());
            let counts = film.counts();
            let b = if sampler.is_quasi_random() { 2 } else { 1 };
            assert!(counts
                .iter()
                .all(|&c| (16..=256).contains(&c) && c % b == 0));
            spread_counts |= counts.iter().max() > counts.iter().min();
            let gv = gray_and_variance(film);
            let (mut m, mut k) = (0.0, 0.0);
            for i in 0..gv.len() {
                if near_emitter[i] {
                    continue;
                }
                let ((y, _), (r, rvar)) = (gv[i], reference[i]);
                // Measured less the reference's own variance, which it also contains.
                m += ((y - r).powi(2) - rvar.unwrap()) / (r.abs() + 0.01).powi(2);
                k += 1.0;
            }
            measured.push(m / k);
            // The render's estimate over the same pixels.
            let gray: Vec<_> = gv.iter().map(|(y, _)| Some(*y)).collect();
            let var: Vec<_> = gv
                .iter()
                .zip(&near_emitter)
                .map(|((_, v), &out)| if out { None } else { *v })
                .collect();
            let window = [0, 0, PLAN_SIDE, PLAN_SIDE];
            estimated.push(image_rel_mse(PLAN_SIDE, window, &gray, &var, None).unwrap());
            corrected.push(image_rel_mse(PLAN_SIDE, window, &gray, &var, Some(factors)).unwrap());
            let all: Vec<_> = gv.iter().map(|(_, v)| *v).collect();
            let whole = film.estimated_rel_mse(window, None).unwrap();
            assert!(
                (whole - image_rel_mse(PLAN_SIDE, window, &gray, &all, None).unwrap()).abs()
                    <= 1e-9 * whole
            );
            if seed == 0 {
                // Deterministic for any thread count.
                let one =
                    fx.render_output(sampler, seed, opts(Goal::ImageError(target), 1), PLAN_DEPTH);
                assert!(one.film.sums() == film.sums() && one.film.counts() == film.counts());
                assert_eq!(one.selection.as_deref(), Some(factors));
                // A budget is a mean over the image, within one batch per pixel.
                let budget =
                    fx.render_to_depth(sampler, seed, opts(Goal::MeanSpp(48.0), 2), PLAN_DEPTH);
                let mean = budget.counts().iter().sum::<u64>() as f64 / counts.len() as f64;
                assert!(mean <= 48.0 && mean > 48.0 - b as f64, "{sampler}: {mean}");
            }
        }
        assert!(spread_counts, "{sampler}: every pixel took the same count");
        let n = measured.len() as f64;
        let sm = measured.iter().sum::<f64>();
        // Pooled measured over pooled estimated, and its standard error from the seeds' spread.
        let ratio_of = |estimated: &[f64]| {
            let se = estimated.iter().sum::<f64>();
            let ratio = sm / se;
            let spread: f64 = measured
                .iter()
                .zip(estimated)
                .map(|(m, e)| (m - ratio * e).powi(2))
                .sum();
            (ratio, spread.sqrt() / se)
        };
        let (ratio, ratio_se) = ratio_of(&estimated);
        let (ratio_c, ratio_c_se) = ratio_of(&corrected);
        eprintln!(
            "{sampler}: image relMSE measured / estimated = {ratio:.4} ± {ratio_se:.4}, corrected for selection {ratio_c:.4} ± {ratio_c_se:.4}; mean measured {:.3e}, target {:.3e}",
            sm / n,
            target * target
        );
        // The render's reported estimate is the corrected one: within ±0.15 of the measured
        // error. It is not nearer than the uncorrected one here: measured zsobol 1.031 ± 0.016
        // uncorrected, 0.917 ± 0.015 corrected (the model's 9/8 overshoots this scene's
        // selection; docs/sampling.md, "The image estimate under selection").
        assert!(
            (ratio_c - 1.0).abs() <= 0.15,
            "{sampler}: corrected {ratio_c} ± {ratio_c_se}"
        );
        assert!(
            ratio_se < 0.05,
            "{sampler}: too noisy to check ±0.15 ({ratio_se})"
        );
        assert!(
            (ratio - 1.0).abs() <= 0.15,
            "{sampler}: {ratio} ± {ratio_se}"
        );
        // The plan predicts i.i.d. convergence; low-discrepancy samples converge at least as fast.
        assert!(
            sm / n < 1.2 * target * target,
            "{sampler}: {} vs {}",
            sm / n,
            target * target
        );
    }
}
