//! sin, cos and atan2 in f64 as straight-line polynomial code over lanes ([`F64s`]), so that
//! they vectorize (the C library's functions are calls with branches). The one-sample code
//! calls the same functions at one lane, so a lane and a lone sample give the same bits.
//!
//! - [`sin_cos`]: Cody–Waite reduction by π/2 (π/2 split in two so that k · π/2's first part is
//!   exact), then the minimax polynomials of fdlibm's `__kernel_sin`/`__kernel_cos` (Sun
//!   Microsystems, 1993) on [−π/4, π/4], and the quadrant chosen by selects.
//! - [`atan2`]: the argument reduced to t = min/max ∈ [0, 1] and, above 0.66, to (t − 1)/(t + 1)
//!   around π/4; then the rational approximation of the Cephes library's `atan` (Moshier 1989),
//!   x + x z P(z)/Q(z) with z = x², and the octant restored by selects.
//!
//! Both stay within a few ulps of the correctly rounded value (the tests measure it against the
//! standard library) for the arguments the samplers give them: |x| ≤ 2²⁰ for [`sin_cos`], finite
//! inputs for [`atan2`].

// The constants are written with the digits their sources publish them with.
#![allow(clippy::excessive_precision)]

use crate::simd::lanes::F64s;
use std::f64::consts::{FRAC_2_PI, FRAC_PI_2, FRAC_PI_4, PI};

/// π/2's first 33 bits: k · this is exact for |k| < 2²⁰.
const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
/// π/2 − [`PIO2_HI`].
const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;

// fdlibm's __kernel_sin: sin r ≈ r + r³ (S1 + r² S2 + … + r¹⁰ S6) on [−π/4, π/4].
const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
// fdlibm's __kernel_cos: cos r ≈ 1 − r²/2 + r⁴ (C1 + r² C2 + … + r¹⁰ C6) on [−π/4, π/4].
const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// (sin x, cos x) for |x| ≤ 2²⁰, without branches: [`sin_cos_lanes`] at one lane.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos_lanes(F64s([x]));
    (s.0[0], c.0[0])
}

/// (sin x, cos x) of each lane for |x| ≤ 2²⁰.
#[inline(always)]
pub fn sin_cos_lanes<const W: usize>(x: F64s<W>) -> (F64s<W>, F64s<W>) {
    let c = F64s::splat;
    let k = (x * c(FRAC_2_PI)).round();
    let r = (x - k * c(PIO2_HI)) - k * c(PIO2_LO);
    let z = r * r;
    let sin_poly = c(S1) + z * (c(S2) + z * (c(S3) + z * (c(S4) + z * (c(S5) + z * c(S6)))));
    let sin_r = r + r * z * sin_poly;
    let cos_poly = c(C1) + z * (c(C2) + z * (c(C3) + z * (c(C4) + z * (c(C5) + z * c(C6)))));
    let cos_r = c(1.0) - (c(0.5) * z - z * z * cos_poly);
    // The quadrant k mod 4, as a float in {0, 1, 2, 3}.
    let q = k - c(4.0) * (c(0.25) * k).floor();
    let (q1, q2, q3) = (q.eq(c(1.0)), q.eq(c(2.0)), q.eq(c(3.0)));
    let odd = q1 | q3;
    let (s, co) = (
        F64s::select(odd, cos_r, sin_r),
        F64s::select(odd, sin_r, cos_r),
    );
    let s = F64s::select(q.ge(c(2.0)), -s, s);
    let co = F64s::select(q1 | q2, -co, co);
    (s, co)
}

/// π/2 in three parts (Cephes): k times the first two is exact for |k| < 2¹⁵.
const PIO2_F1: f32 = 1.570_312_5;
const PIO2_F2: f32 = 4.837_512_969_970_703_125e-4;
const PIO2_F3: f32 = 7.549_789_954_891_882_16e-8;
// Cephes sinf/cosf on [−π/4, π/4]: sin r ≈ r + r³ (s1 + r² s2 + r⁴ s3),
// cos r ≈ 1 − r²/2 + r⁴ (c1 + r² c2 + r⁴ c3).
const SF1: f32 = -1.666_665_461_1e-1;
const SF2: f32 = 8.332_160_873_6e-3;
const SF3: f32 = -1.951_529_589_1e-4;
const CF1: f32 = 4.166_664_568_298_827e-2;
const CF2: f32 = -1.388_731_625_493_765e-3;
const CF3: f32 = 2.443_315_711_809_948e-5;

/// (sin x, cos x) in f32 for |x| ≤ 2¹⁵, without branches: the reduction and quadrant choice of
/// [`sin_cos`] with Cephes's single-precision polynomials.
#[inline(always)]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    let k = (x * std::f32::consts::FRAC_2_PI).round();
    let r = ((x - k * PIO2_F1) - k * PIO2_F2) - k * PIO2_F3;
    let z = r * r;
    let sin_r = r + r * z * (SF1 + z * (SF2 + z * SF3));
    let cos_r = 1.0 - 0.5 * z + z * z * (CF1 + z * (CF2 + z * CF3));
    let q = k - 4.0 * (0.25 * k).floor();
    let odd = q == 1.0 || q == 3.0;
    let (s, c) = if odd { (cos_r, sin_r) } else { (sin_r, cos_r) };
    let s = if q >= 2.0 { -s } else { s };
    let c = if q == 1.0 || q == 2.0 { -c } else { c };
    (s, c)
}

// Cephes atan: atan x ≈ x + x z P(z)/Q(z), z = x², for |x| ≤ 0.66.
const P0: f64 = -8.750_608_600_031_904_122_785e-1;
const P1: f64 = -1.615_753_718_733_365_076_637e1;
const P2: f64 = -7.500_855_792_314_704_667_340e1;
const P3: f64 = -1.228_866_684_490_136_173_410e2;
const P4: f64 = -6.485_021_904_942_025_371_773e1;
const Q0: f64 = 2.485_846_490_142_306_297_962e1;
const Q1: f64 = 1.650_270_098_316_988_542_046e2;
const Q2: f64 = 4.328_810_604_912_902_668_951e2;
const Q3: f64 = 4.853_903_996_359_136_964_868e2;
const Q4: f64 = 1.945_506_571_482_613_964_425e2;
/// π/4's rounding error in f64 (π/4 − f64 π/4).
const PIO4_LO: f64 = 3.061_616_997_868_382_943_065e-17;

/// atan2(y, x) in (−π, π] for finite y, x (0 for y = x = 0), without branches:
/// [`atan2_lanes`] at one lane.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    atan2_lanes(F64s([y]), F64s([x])).0[0]
}

/// atan2(y, x) of each lane.
#[inline(always)]
pub fn atan2_lanes<const W: usize>(y: F64s<W>, x: F64s<W>) -> F64s<W> {
    let c = F64s::splat;
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    let t = F64s::select(hi.gt(c(0.0)), lo / hi, c(0.0));
    // atan t for t ∈ [0, 1].
    let big = t.gt(c(0.66));
    let base = F64s::select(big, c(FRAC_PI_4), c(0.0));
    let extra = F64s::select(big, c(PIO4_LO), c(0.0));
    let v = F64s::select(big, (t - c(1.0)) / (t + c(1.0)), t);
    let z = v * v;
    let p = (((c(P0) * z + c(P1)) * z + c(P2)) * z + c(P3)) * z + c(P4);
    let q = ((((z + c(Q0)) * z + c(Q1)) * z + c(Q2)) * z + c(Q3)) * z + c(Q4);
    let a = base + (v + (v * z * p / q + extra));
    // The octant: atan(ay/ax) = π/2 − atan(ax/ay), then the side of x and the sign of y.
    let a = F64s::select(ay.gt(ax), c(FRAC_PI_2) - a, a);
    let a = F64s::select(x.lt(c(0.0)), c(PI) - a, a);
    // min and max drop a NaN operand: (x + y) · 0 brings it back (and is 0 otherwise).
    let a = a + (x + y) * c(0.0);
    F64s::select(y.lt(c(0.0)), -a, a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Rng;

    /// Distance in units in the last place of `want` (its spacing at that magnitude).
    fn ulps(got: f64, want: f64) -> f64 {
        if got == want {
            return 0.0;
        }
        let spacing = f64::EPSILON * want.abs().max(f64::MIN_POSITIVE);
        (got - want).abs() / spacing
    }

    #[test]
    fn sin_cos_is_within_two_ulps_of_the_standard_library() {
        let mut rng = Rng::new(7, 0, 0);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            // Both the samplers' range [0, π] and wider arguments of either sign.
            let x = if i % 2 == 0 {
                PI * rng.next_f64()
            } else {
                (rng.next_f64() - 0.5) * 2000.0
            };
            let (s, c) = sin_cos(x);
            // Near a zero of sin or cos the result's own spacing is tiny: measure the error
            // against the spacing of 1 there (the error of reducing x by multiples of π/2).
            let ws = ulps(s, x.sin()).min((s - x.sin()).abs() / f64::EPSILON);
            let wc = ulps(c, x.cos()).min((c - x.cos()).abs() / f64::EPSILON);
            worst = worst.max(ws).max(wc);
        }
        assert!(worst <= 2.0, "worst error {worst} ulps");
    }

    #[test]
    fn sin_cos_f32_is_within_two_ulps_of_the_f64_values() {
        let mut rng = Rng::new(5, 0, 0);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            // The concentric map's angles [−π/4, 3π/4] and wider ones of either sign.
            let x = if i % 2 == 0 {
                (rng.next_f64() * PI - 0.25 * PI) as f32
            } else {
                ((rng.next_f64() - 0.5) * 200.0) as f32
            };
            let (s, c) = sin_cos_f32(x);
            let (ws, wc) = (f64::from(x).sin(), f64::from(x).cos());
            // Error in f32 ulps of the true value, or of 1 near a zero (as for f64 above).
            let e = |got: f32, want: f64| {
                let d = (f64::from(got) - want).abs();
                let spacing =
                    f64::from(f32::EPSILON) * want.abs().max(f64::from(f32::MIN_POSITIVE));
                (d / spacing).min(d / f64::from(f32::EPSILON))
            };
            worst = worst.max(e(s, ws)).max(e(c, wc));
        }
        assert!(worst <= 2.0, "worst error {worst} f32 ulps");
    }

    #[test]
    fn sin_cos_keeps_small_arguments_relative() {
        for &x in &[1e-300, 1e-12, 3e-9, 1e-5] {
            let (s, c) = sin_cos(x);
            assert!(ulps(s, x.sin()) <= 1.0, "sin {x}: {s} against {}", x.sin());
            assert_eq!(c, x.cos());
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }

    #[test]
    fn atan2_is_within_two_ulps_of_the_standard_library() {
        let mut rng = Rng::new(11, 0, 0);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let scale = 10f64.powi(i % 13 - 6);
            let y = (rng.next_f64() - 0.5) * scale;
            let x = rng.next_f64() - 0.5;
            worst = worst.max(ulps(atan2(y, x), y.atan2(x)));
        }
        assert!(worst <= 2.0, "worst error {worst} ulps");
    }

    #[test]
    fn atan2_handles_axes_zeros_and_tiny_ratios() {
        for &(y, x) in &[
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, -1.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (1e-300, 1.0),
            (1e-9, -2.0),
            (3.0, 1e-200),
        ] {
            let (got, want) = (atan2(y, x), f64::atan2(y, x));
            assert!(
                ulps(got, want) <= 1.0,
                "atan2({y}, {x}) = {got}, want {want}"
            );
        }
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert!(atan2(f64::NAN, 1.0).is_nan());
    }
}
