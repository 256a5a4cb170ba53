//! Visibility and skipped work: an occluder between plane and light gives exactly zero for every
//! estimator; a light facing away or below the plane gives zero without a single shadow ray.

mod common;

use common::*;
use glam::Vec3;
use lumiere::integrator::Stats;

fn points() -> Vec<Vec3> {
    vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.1, -0.2, 0.0),
        Vec3::new(-0.15, 0.05, 0.0),
    ]
}

#[test]
fn occluder_gives_exactly_zero_for_every_estimator() {
    // A 3 × 3 grey quad at height 0.5 shadows every line from these points to the unit light at
    // height 1 (the light's shadow through it covers |x|, |y| < 1 at z = 0, i.e. umbra).
    let occluder = square(Vec3::new(0.0, 0.0, 0.5), Vec3::NEG_Z, 3.0);
    let a = Analytic::standard(&[occluder]);
    let open = Analytic::standard(&[]);
    for name in all() {
        for samples in [1u32, 16, 256] {
            let ctx = a.context(method(name), samples, 5);
            let open_ctx = open.context(method(name), samples, 5);
            let mut stats = Stats::default();
            let mut open_sum = 0.0;
            for p in points() {
                for k in 0..20 {
                    let l = radiance(&ctx, p, k, &mut stats);
                    assert_eq!(l, glam::DVec3::ZERO, "{name} N={samples} at {p}: {l}");
                    open_sum += radiance(&open_ctx, p, k, &mut Stats::default()).x;
                }
            }
            // The occluder is what makes it zero: without it the same samples see light
            // (a single grid direction with N = 1 points at the zenith only misses it).
            if samples >= 16 {
                assert!(
                    open_sum > 0.0,
                    "{name} N={samples}: no light even unoccluded"
                );
            }
            if !method(name).is_direction_only() {
                assert!(stats.shadow_rays > 0, "{name}: {stats:?}");
            }
        }
    }
}

/// Whether the light lies wholly below the receiver's horizon: then no estimator may trace
/// anything at all (the shading point is skipped), not just no shadow ray.
fn check_no_shadow_rays(a: &Analytic, what: &str) {
    check_no_rays(a, what, false)
}

fn check_no_rays(a: &Analytic, what: &str, below_horizon: bool) {
    for name in all() {
        let ctx = a.context(method(name), 64, 1);
        let mut stats = Stats::default();
        for p in points() {
            for k in 0..10 {
                let l = radiance(&ctx, p, k, &mut stats);
                assert_eq!(l, glam::DVec3::ZERO, "{what}, {name} at {p}: {l}");
            }
        }
        eprintln!("{what}, {name}: {stats:?}");
        assert_eq!(stats.shadow_rays, 0, "{what}, {name}: {stats:?}");
        let skipped = stats.skipped_emitter_facing_away + stats.skipped_receiver_facing_away;
        if below_horizon {
            assert_eq!(stats.direction_rays, 0, "{what}, {name}: {stats:?}");
            assert_eq!(
                stats.skipped_shading_points,
                points().len() as u64 * 10,
                "{what}, {name}: every shading point skipped: {stats:?}"
            );
        } else if !method(name).is_direction_only() {
            assert_eq!(
                skipped,
                64 * 30,
                "{what}, {name}: every light sample skipped: {stats:?}"
            );
        } else {
            assert!(stats.direction_rays > 0);
        }
    }
}

#[test]
fn light_facing_away_gives_zero_and_no_shadow_rays() {
    let a = Analytic::new(
        square(Vec3::new(0.0, 0.0, 1.0), Vec3::Z, 1.0),
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::splat(0.5),
        &[],
    );
    check_no_shadow_rays(&a, "light above facing up");
}

#[test]
fn light_behind_the_plane_gives_zero_and_no_shadow_rays() {
    let a = Analytic::new(
        square(Vec3::new(0.0, 0.0, -1.0), Vec3::Z, 1.0),
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::splat(0.5),
        &[],
    );
    check_no_rays(&a, "light below the plane facing it", true);
}
