//! Fibonacci sets under stress, at up to 2^20 points (the example goes to
//! 2^24): every point distinct, the minimum spacing within a constant of √(2π/N), and the
//! f32 azimuth that would collapse them.

use glam::Vec3;
use lumiere::stability::points::{
    ideal_spacing, measure_fibonacci, spacing, CELL_IN_IDEAL_SPACINGS,
};

/// Measured minimum spacing / √(2π/N): 0.872 up to 2^20, 0.828 at 2^24 (f32 rounding of the
/// directions near the pole). The bound leaves room for that and no more.
const MIN_SPACING_RATIO: f64 = 0.8;

#[test]
fn fibonacci_sets_are_distinct_and_well_spaced() {
    for k in [8u32, 12, 16, 20] {
        let n = 1u32 << k;
        let r = measure_fibonacci(n);
        assert_eq!(r.distinct_points, n as usize, "2^{k}");
        assert_eq!(r.distinct_directions, n as usize, "2^{k}");
        assert_eq!(r.distinct_azimuths, n as usize, "2^{k}");
        assert_eq!(r.spacing.coincident_pairs, 0, "2^{k}");
        assert_eq!(
            r.spacing.isolated, 0,
            "2^{k}: cell too small for some nearest neighbour"
        );
        let ratio = r.spacing.min / r.ideal;
        assert!(
            ratio > MIN_SPACING_RATIO,
            "2^{k}: min spacing {ratio} × √(2π/N)"
        );
        assert!(r.spacing.mean_nn / r.ideal < 1.1, "2^{k}: {:?}", r.spacing);
        if k >= 16 {
            // f32 frac(i/Φ) keeps a few thousand azimuths of the 2^k.
            assert!(r.distinct_azimuths_f32 < n as usize / 8, "2^{k}: {r:?}");
        }
    }
}

#[test]
fn spatial_hash_finds_planted_close_pairs() {
    // The hash must see a pair closer than the rest, and a duplicate.
    let n = 4096;
    let mut dirs: Vec<Vec3> = lumiere::stability::points::fibonacci_directions(n);
    let ideal = ideal_spacing(n);
    let d = 0.1 * ideal as f32;
    dirs[100] = (dirs[7] + Vec3::new(d, 0.0, 0.0)).normalize();
    dirs[200] = dirs[300];
    let s = spacing(&dirs, CELL_IN_IDEAL_SPACINGS * ideal);
    assert_eq!(s.coincident_pairs, 1, "{s:?}");
    assert_eq!(s.min, 0.0);
    dirs[200] = lumiere::stability::points::fibonacci_directions(n)[200];
    let s = spacing(&dirs, CELL_IN_IDEAL_SPACINGS * ideal);
    assert!(s.min > 0.0 && s.min < 0.11 * ideal, "{s:?}");
}
