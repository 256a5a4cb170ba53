//! A small, fast, seeded pseudo-random number generator: PCG32 (O'Neill 2014, "PCG: A Family of
//! Simple Fast Space-Efficient Statistically Good Algorithms for Random Number Generation"), the
//! XSH-RR output function on a 64-bit linear congruential state.
//!
//! Streams are keyed by `(seed, pixel, sample)`: the three keys are hashed with the SplitMix64
//! finalizer (Steele, Lea & Flood 2014) into the generator's initial state and its stream
//! (increment). A pixel's random numbers therefore depend only on the keys, never on which thread
//! renders it or in which order, so an image does not depend on the thread count.
//!
//! Floats are built from the top bits of one output: `next_f32` uses 24 bits (the f32 mantissa),
//! so it returns `k / 2^24` for an integer `k < 2^24` and can never round up to 1.0.

use glam::Vec2;

/// PCG32's LCG multiplier (Knuth's MMIX constant, as in the reference implementation).
const PCG_MULTIPLIER: u64 = 6_364_136_223_846_793_005;
/// SplitMix64's increment: 2^64 / φ, an odd constant whose bits look random (Steele et al. 2014).
const SPLITMIX_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;
/// Salt that separates the stream hash from the state hash, so state and increment are not equal.
const STREAM_SALT: u64 = 0xD1B5_4A32_D192_ED03;
/// 2^-24: one unit in the last place of an f32 in [0.5, 1); 24 random bits times this lie in [0, 1).
const F32_UNIT: f32 = 1.0 / (1u32 << 24) as f32;
/// 2^-53: the same for f64's 53-bit significand.
const F64_UNIT: f64 = 1.0 / (1u64 << 53) as f64;

/// SplitMix64's output function: a bijective 64-bit mixer with full avalanche.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(SPLITMIX_GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// PCG32 (XSH-RR): 64-bit state, 32-bit outputs, 2^63 selectable streams.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    state: u64,
    /// The LCG increment; always odd.
    inc: u64,
}

impl Rng {
    /// The stream for one `(seed, pixel, sample)` triple. Each key passes through a bijective
    /// hash chained with the previous ones, so distinct triples give distinct, decorrelated streams.
    pub fn new(seed: u64, pixel: u64, sample: u64) -> Rng {
        let h = splitmix64(splitmix64(splitmix64(seed) ^ pixel) ^ sample);
        Rng::from_state_and_stream(h, splitmix64(h ^ STREAM_SALT))
    }

    /// PCG32 seeded exactly as the reference `pcg32_srandom_r(initstate, initseq)`.
    pub fn from_state_and_stream(init_state: u64, init_seq: u64) -> Rng {
        let mut rng = Rng {
            state: 0,
            inc: (init_seq << 1) | 1,
        };
        rng.step();
        rng.state = rng.state.wrapping_add(init_state);
        rng.step();
        rng
    }

    fn step(&mut self) {
        self.state = self
            .state
            .wrapping_mul(PCG_MULTIPLIER)
            .wrapping_add(self.inc);
    }

    /// 32 uniformly distributed bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.step();
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1) with 24 random bits; never 1.0.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * F32_UNIT
    }

    /// Uniform in [0, 1) with 53 random bits (two outputs); never 1.0.
    pub fn next_f64(&mut self) -> f64 {
        let hi = u64::from(self.next_u32());
        let lo = u64::from(self.next_u32());
        (((hi << 32) | lo) >> 11) as f64 * F64_UNIT
    }

    /// A point uniform in [0, 1)²: `x` is drawn first, then `y`.
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let x = self.next_f32();
        let y = self.next_f32();
        Vec2::new(x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2::{chi2_test, SIGNIFICANCE};

    #[test]
    fn matches_the_pcg32_reference_output() {
        // First six outputs of the reference pcg32-demo, seeded with pcg32_srandom(42, 54).
        let mut rng = Rng::from_state_and_stream(42, 54);
        let expected = [
            0xa15c02b7, 0x7b47f409, 0xba1d3330, 0x83d2f293, 0xbfa4784b, 0xcbed606e,
        ];
        for e in expected {
            assert_eq!(rng.next_u32(), e);
        }
    }

    #[test]
    fn same_keys_same_stream_different_keys_different_streams() {
        let take = |mut r: Rng| (0..8).map(|_| r.next_u32()).collect::<Vec<_>>();
        assert_eq!(take(Rng::new(1, 2, 3)), take(Rng::new(1, 2, 3)));
        let base = take(Rng::new(1, 2, 3));
        for other in [
            Rng::new(0, 2, 3),
            Rng::new(1, 3, 3),
            Rng::new(1, 2, 4),
            Rng::new(1, 3, 2),
        ] {
            assert_ne!(base, take(other));
        }
    }

    #[test]
    fn largest_output_maps_below_one() {
        assert!((u32::MAX >> 8) as f32 * F32_UNIT < 1.0);
        assert!((u64::MAX >> 11) as f64 * F64_UNIT < 1.0);
    }

    #[test]
    fn floats_in_unit_interval_with_the_right_mean() {
        const N: usize = 200_000;
        let mut rng = Rng::new(7, 0, 0);
        let mut sum = 0.0f64;
        for _ in 0..N {
            let x = rng.next_f32();
            assert!((0.0..1.0).contains(&x));
            sum += f64::from(x);
            let y = rng.next_f64();
            assert!((0.0..1.0).contains(&y));
        }
        // Uniform [0,1): variance 1/12, so the mean has standard error sqrt(1/(12 N)).
        let se = (1.0 / (12.0 * N as f64)).sqrt();
        assert!((sum / N as f64 - 0.5).abs() < 5.0 * se);
    }

    #[test]
    fn neighbouring_pixel_streams_are_uniform_and_uncorrelated() {
        // The first value of each of many neighbouring streams, binned: a bad key hash shows up as
        // a non-uniform histogram. Pairs (first of pixel p, first of pixel p+1) binned on a 16×16
        // grid catch correlation between neighbours.
        const PIXELS: u64 = 100_000;
        const BINS: usize = 16;
        let firsts: Vec<f32> = (0..PIXELS).map(|p| Rng::new(42, p, 0).next_f32()).collect();
        let mut counts = vec![0u64; BINS * BINS];
        for w in firsts.windows(2) {
            let i = (w[0] * BINS as f32) as usize;
            let j = (w[1] * BINS as f32) as usize;
            counts[i * BINS + j] += 1;
        }
        let expected = vec![(PIXELS - 1) as f64 / (BINS * BINS) as f64; BINS * BINS];
        let r = chi2_test(&counts, &expected);
        assert!(r.p_value > SIGNIFICANCE, "{r:?}");
    }
}
