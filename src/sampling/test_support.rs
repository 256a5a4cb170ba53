//! Shared helpers for the sampling tests: sample statistics, quadrature of a pdf over (θ, φ) bins,
//! and the chi-square test of a hemisphere warp against its own pdf.

use std::f64::consts::{FRAC_PI_2, PI};

use glam::{DVec3, Vec2, Vec3};

use super::chi2::{chi2_test, Chi2Result};
use super::Rng;

/// Standard errors a Monte Carlo estimate may stray from its expectation before a test fails:
/// a correct estimator exceeds 5 σ with probability ~6e-7 (normal approximation).
pub const SE_TOLERANCE: f64 = 5.0;

/// Mean and standard error of the mean (from the unbiased sample variance).
pub fn mean_and_se(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (mut n, mut mean, mut m2) = (0.0f64, 0.0f64, 0.0f64);
    for x in values {
        // Welford's update: numerically stable single pass.
        n += 1.0;
        let d = x - mean;
        mean += d / n;
        m2 += d * (x - mean);
    }
    let var = if n > 1.0 { m2 / (n - 1.0) } else { 0.0 };
    (mean, (var / n).sqrt())
}

/// Asserts `|mean − expected| ≤ SE_TOLERANCE · se` (plus a float-rounding floor `abs_floor` for
/// zero-variance estimators), with a message naming the quantity.
pub fn assert_within_se(what: &str, (mean, se): (f64, f64), expected: f64, abs_floor: f64) {
    let tol = SE_TOLERANCE * se + abs_floor;
    assert!(
        (mean - expected).abs() <= tol,
        "{what}: estimate {mean} vs expected {expected}, tolerance {tol} (se {se})"
    );
}

/// Five-point Gauss–Legendre nodes and weights on [−1, 1] (exact for degree ≤ 9).
const GL_NODES: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683_1,
    0.0,
    0.538_469_310_105_683_1,
    0.906_179_845_938_664,
];
const GL_WEIGHTS: [f64; 5] = [
    0.236_926_885_056_189_1,
    0.478_628_670_499_366_5,
    0.568_888_888_888_888_9,
    0.478_628_670_499_366_5,
    0.236_926_885_056_189_1,
];
/// Gauss–Legendre panels per bin and dimension: keeps quadrature error far below χ² noise even for
/// peaked lobes (the rule never evaluates the bin edges, so 1/sin θ at the pole is harmless).
const GL_PANELS: usize = 4;

/// ∫∫ f(θ, φ) dθ dφ over a rectangle by composite Gauss–Legendre.
pub fn integrate_2d(
    f: impl Fn(f64, f64) -> f64,
    (t0, t1): (f64, f64),
    (p0, p1): (f64, f64),
) -> f64 {
    let mut sum = 0.0;
    let ht = (t1 - t0) / GL_PANELS as f64;
    let hp = (p1 - p0) / GL_PANELS as f64;
    for it in 0..GL_PANELS {
        for ip in 0..GL_PANELS {
            let ct = t0 + (it as f64 + 0.5) * ht;
            let cp = p0 + (ip as f64 + 0.5) * hp;
            for (xt, wt) in GL_NODES.iter().zip(GL_WEIGHTS) {
                for (xp, wp) in GL_NODES.iter().zip(GL_WEIGHTS) {
                    let th = ct + 0.5 * ht * xt;
                    let ph = cp + 0.5 * hp * xp;
                    sum += wt * wp * f(th, ph) * 0.25 * ht * hp;
                }
            }
        }
    }
    sum
}

/// The unit direction with polar angle θ (from +z) and azimuth φ.
pub fn direction(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// (θ, φ) of a direction, φ in [0, 2π).
pub fn theta_phi(w: Vec3) -> (f64, f64) {
    let w = w.as_dvec3();
    let theta = w.x.hypot(w.y).atan2(w.z);
    let mut phi = w.y.atan2(w.x);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    (theta, phi)
}

/// θ bins over [0, π/2] and φ bins over [0, 2π) for hemisphere histograms.
pub const HEMI_THETA_BINS: usize = 10;
pub const HEMI_PHI_BINS: usize = 20;

/// Draws `n` seeded random points through `sample`, bins the directions on a (θ, φ) grid of the
/// upper hemisphere, and tests the counts against `n ∫_bin pdf(ω) dω` (pdf integrated by quadrature
/// with the sin θ Jacobian). Directions below the horizon, non-unit or non-finite ones land in an
/// extra bin that expects nothing, which fails the test outright.
pub fn hemisphere_warp_chi2(
    sample: impl Fn(Vec2) -> Vec3,
    pdf: impl Fn(Vec3) -> f32,
    n: usize,
    seed: u64,
) -> Chi2Result {
    let nb = HEMI_THETA_BINS * HEMI_PHI_BINS;
    let mut observed = vec![0u64; nb + 1];
    let mut rng = Rng::new(seed, 0, 0);
    let dt = FRAC_PI_2 / HEMI_THETA_BINS as f64;
    let dp = 2.0 * PI / HEMI_PHI_BINS as f64;
    for _ in 0..n {
        let w = sample(rng.next_2d());
        if !w.is_finite() || w.z < 0.0 || (w.length() - 1.0).abs() > 1e-5 {
            observed[nb] += 1;
            continue;
        }
        let (theta, phi) = theta_phi(w);
        let it = ((theta / dt) as usize).min(HEMI_THETA_BINS - 1);
        let ip = ((phi / dp) as usize).min(HEMI_PHI_BINS - 1);
        observed[it * HEMI_PHI_BINS + ip] += 1;
    }
    let mut expected = vec![0.0; nb + 1];
    for it in 0..HEMI_THETA_BINS {
        for ip in 0..HEMI_PHI_BINS {
            let t = (it as f64 * dt, (it + 1) as f64 * dt);
            let p = (ip as f64 * dp, (ip + 1) as f64 * dp);
            let mass = integrate_2d(
                |th, ph| f64::from(pdf(direction(th, ph).as_vec3())) * th.sin(),
                t,
                p,
            );
            expected[it * HEMI_PHI_BINS + ip] = n as f64 * mass;
        }
    }
    chi2_test(&observed, &expected)
}

/// Index of the sub-triangle containing barycentrics (β, γ) when the triangle is cut into k²
/// congruent sub-triangles by lines parallel to its sides (k(k+1)/2 upright, k(k−1)/2 inverted).
pub fn subtriangle_bin(beta: f64, gamma: f64, k: usize) -> usize {
    let kb = (beta * k as f64).clamp(0.0, k as f64 - 1e-9);
    let kg = (gamma * k as f64).clamp(0.0, k as f64 - 1e-9);
    let (mut i, mut j) = (kb as usize, kg as usize);
    let (fb, fg) = (kb - i as f64, kg - j as f64);
    if i + j > k - 1 {
        // Rounding put the point just outside the simplex: take the nearest upright cell.
        let excess = i + j - (k - 1);
        if i >= excess {
            i -= excess;
        } else {
            j -= excess - i;
            i = 0;
        }
        return i * k + j;
    }
    let upright = fb + fg < 1.0 || i + j == k - 1;
    // Upright cells are indexed i k + j; inverted cells follow all k² slots of those.
    if upright {
        i * k + j
    } else {
        k * k + i * k + j
    }
}

/// Corners of sub-triangle cell (i, j) in barycentric (β, γ), upright or inverted.
pub fn subtriangle_corners(i: usize, j: usize, upright: bool, k: usize) -> [(f64, f64); 3] {
    let h = 1.0 / k as f64;
    let (b, g) = (i as f64 * h, j as f64 * h);
    if upright {
        [(b, g), (b + h, g), (b, g + h)]
    } else {
        [(b + h, g + h), (b, g + h), (b + h, g)]
    }
}
