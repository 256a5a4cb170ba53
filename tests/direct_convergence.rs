//! Convergence rates against the closed form: uniform directions fall as N^-1/2, rotated
//! Fibonacci faster, and light (area) sampling needs far fewer samples than Fibonacci directions.

mod common;

use common::*;
use glam::Vec3;
use lumiere::integrator::Stats;

/// Receiver points (standard light: unit square at height 1); errors are pooled over them.
fn points() -> Vec<Vec3> {
    vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.3, 0.2, 0.0),
        Vec3::new(0.9, -0.6, 0.0),
    ]
}

const NS: [u32; 4] = [16, 64, 256, 1024];

/// Relative RMSE (red channel) of estimator `name` with N samples, pooled over the points, each
/// over `m` independent seeds.
fn rel_rmse(a: &Analytic, name: &str, n: u32, m: u64) -> f64 {
    let ctx = a.context(method(name), n, 11);
    let mut stats = Stats::default();
    let mut sum2 = 0.0;
    let mut count = 0.0;
    for (k, p) in points().into_iter().enumerate() {
        let exact = a.exact(p).x;
        for s in 0..m {
            let l = radiance(&ctx, p, s + 1_000_000 * k as u64, &mut stats).x;
            sum2 += ((l - exact) / exact).powi(2);
            count += 1.0;
        }
    }
    (sum2 / count).sqrt()
}

/// Least-squares slope of log RMSE against log N.
fn slope(rmse: &[f64]) -> f64 {
    let xs: Vec<f64> = NS.iter().map(|&n| f64::from(n).ln()).collect();
    let ys: Vec<f64> = rmse.iter().map(|e| e.ln()).collect();
    let (mx, my) = (
        xs.iter().sum::<f64>() / xs.len() as f64,
        ys.iter().sum::<f64>() / ys.len() as f64,
    );
    let num: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let den: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    num / den
}

#[test]
fn uniform_rmse_falls_as_one_over_sqrt_n() {
    let a = Analytic::standard(&[]);
    let rmse: Vec<f64> = NS
        .iter()
        .map(|&n| rel_rmse(&a, "uniform", n, 400))
        .collect();
    let s = slope(&rmse);
    eprintln!("uniform: N {NS:?} relative RMSE {rmse:?} slope {s:.3}");
    assert!(
        (s + 0.5).abs() < 0.1,
        "uniform slope {s}, expected -0.5 ± 0.1"
    );
}

#[test]
fn rotated_fibonacci_converges_faster_than_uniform() {
    let a = Analytic::standard(&[]);
    let rmse: Vec<f64> = NS
        .iter()
        .map(|&n| rel_rmse(&a, "fibonacci-rotated", n, 400))
        .collect();
    let s = slope(&rmse);
    eprintln!("fibonacci-rotated: N {NS:?} relative RMSE {rmse:?} slope {s:.3}");
    assert!(
        s < -0.6,
        "fibonacci-rotated slope {s}, expected steeper than -0.6"
    );
}

/// The lecture's claim is about small lights: a square of edge 0.25 at height 1 (0.06 sr seen
/// from below). On the unit light the two are closer; both are printed.
fn small_light() -> Analytic {
    Analytic::new(
        square(Vec3::new(0.0, 0.0, 1.0), Vec3::NEG_Z, 0.25),
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::new(0.8, 0.5, 0.2),
        &[],
    )
}

#[test]
fn area_at_16_beats_fibonacci_at_256_on_a_small_light() {
    for (what, a) in [
        ("unit light", Analytic::standard(&[])),
        ("small light", small_light()),
    ] {
        // Fibonacci is deterministic: its "RMSE" over seeds is its error pooled over the points.
        let fib: Vec<f64> = [256, 1024]
            .iter()
            .map(|&n| rel_rmse(&a, "fibonacci", n, 1))
            .collect();
        let area: Vec<f64> = [1, 16, 64]
            .iter()
            .map(|&n| rel_rmse(&a, "area", n, 2000))
            .collect();
        eprintln!("{what}: relative RMSE area N=1,16,64 {area:?}; fibonacci N=256,1024 {fib:?}");
        if what == "small light" {
            assert!(
                area[1] * 2.0 < fib[0],
                "area with 16 points ({}) should beat Fibonacci with 256 directions ({}) by 2×",
                area[1],
                fib[0]
            );
        }
    }
}
