//! The pixel jitter of a packet's camera samples in lanes, with dimensions 0–1 of the same set
//! (the first 2D request after it, which shares its scrambled index): for zsobol, every pixel
//! draws its sample `s` from one scrambled sequence per error batch (one key per batch), so
//! dimensions 2–3 of set 0 (the jitter, see the module doc of `sampler`) are the same function of
//! each lane's index (Morton code · 2^sample_bits + s div batches) and its batch's keys: a loop
//! over lanes with no branch, which [`Isa::run`] vectorizes. The values are those of
//! [`SampleStream::get_pixel_2d`] bit for bit (a test compares them).
//!
//! [`SampleStream::get_pixel_2d`]: super::SampleStream::get_pixel_2d

use super::morton::morton_2d;
use super::sobol_stream::{pair_key, set_key};
use super::PIXEL_DIMS;
use crate::sampling::sobol::{
    owen_scramble_reversed, scramble_index_32, sobol_reversed_32, to_unit_f32,
};
use crate::simd::Isa;

/// The scramble keys of one error batch's first block of zsobol samples: its streams' key and
/// what the jitter kernel derives from it (set 0's index scramble, the value scrambles of its
/// dimensions 0–3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BatchKeys {
    /// The key of the batch's streams ([`super::Sampler::stream`]).
    pub stream: u64,
    /// Key of set 0 (the index scramble), as its low and high halves.
    set: [u32; 2],
    /// Value-scramble keys of dimensions 0, 1, 2 and 3 of set 0.
    dims: [u32; 4],
}

impl BatchKeys {
    pub fn new(stream: u64) -> BatchKeys {
        let set = set_key(stream, 0);
        let (first, pair) = (pair_key(set, 0), pair_key(set, PIXEL_DIMS));
        BatchKeys {
            stream,
            set: [set as u32, (set >> 32) as u32],
            dims: [
                first as u32,
                (first >> 32) as u32,
                pair as u32,
                (pair >> 32) as u32,
            ],
        }
    }
}

/// The lanes a kernel call takes at most: a packet's (16 on AVX-512).
pub(super) const CHUNK: usize = 16;

/// Each lane's batch keys by component ([`BatchKeys`]), so that the kernel loads them as vectors.
#[derive(Default)]
pub(super) struct LaneKeys {
    set: [[u32; CHUNK]; 2],
    dims: [[u32; CHUNK]; 4],
}

impl LaneKeys {
    /// Every lane takes `keys`.
    #[inline(always)]
    pub fn splat(keys: &BatchKeys) -> LaneKeys {
        LaneKeys {
            set: keys.set.map(|k| [k; CHUNK]),
            dims: keys.dims.map(|k| [k; CHUNK]),
        }
    }

    /// Lane `i` takes `keys`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, keys: &BatchKeys) {
        for (c, k) in self.set.iter_mut().zip(keys.set) {
            c[i] = k;
        }
        for (c, k) in self.dims.iter_mut().zip(keys.dims) {
            c[i] = k;
        }
    }
}

/// Jitter of pixels (xs[i], ys[i]) into (jx[i], jy[i]), and each one's sequence index; `index[i]`
/// holds the sample's index inside its pixel's block of the sequence on entry.
struct Jitter<'a> {
    keys: &'a LaneKeys,
    sample_bits: u32,
    /// The index's bits: the scrambled index is masked to them.
    mask: u32,
    xs: &'a [u32],
    ys: &'a [u32],
    jx: &'a mut [f32],
    jy: &'a mut [f32],
    index: &'a mut [u32],
    ux: &'a mut [f32],
    uy: &'a mut [f32],
}

impl pulp::WithSimd for Jitter<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let n = self.xs.len().min(CHUNK);
        let [lo, hi] = &self.keys.set;
        let [k0, k1, k2, k3] = &self.keys.dims;
        let (lo, hi, k0, k1, k2, k3) = (&lo[..n], &hi[..n], &k0[..n], &k1[..n], &k2[..n], &k3[..n]);
        let (xs, ys, jx, jy) = (
            &self.xs[..n],
            &self.ys[..n],
            &mut self.jx[..n],
            &mut self.jy[..n],
        );
        let indices = &mut self.index[..n];
        let (ux, uy) = (&mut self.ux[..n], &mut self.uy[..n]);
        for i in 0..n {
            let index = (morton_2d(xs[i], ys[i]) << self.sample_bits) | indices[i];
            indices[i] = index;
            let set = u64::from(lo[i]) | u64::from(hi[i]) << 32;
            let shuffled = scramble_index_32(index, set) & self.mask;
            // Written out: the same four calls through a closure were not vectorized (the
            // binary's AVX-512 instructions went from 502 to 79, direct light 1.27x slower).
            jx[i] = to_unit_f32(owen_scramble_reversed(
                sobol_reversed_32(shuffled, 2),
                k2[i],
            ));
            jy[i] = to_unit_f32(owen_scramble_reversed(
                sobol_reversed_32(shuffled, 3),
                k3[i],
            ));
            ux[i] = to_unit_f32(owen_scramble_reversed(
                sobol_reversed_32(shuffled, 0),
                k0[i],
            ));
            uy[i] = to_unit_f32(owen_scramble_reversed(
                sobol_reversed_32(shuffled, 1),
                k1[i],
            ));
        }
    }
}

/// Runs the jitter kernel with `isa` on at most [`CHUNK`] lanes, lane `i` with the keys
/// `keys` gave it; `index[i]` holds lane `i`'s sample index inside its pixel's block of the
/// sequence on entry (its sequence index on return). `bits` is the sequence index's width.
pub(super) fn jitter(
    isa: Isa,
    keys: &LaneKeys,
    (sample_bits, bits): (u32, u32),
    (xs, ys): (&[u32], &[u32]),
    (jx, jy): (&mut [f32], &mut [f32]),
    (index, ux, uy): (&mut [u32], &mut [f32], &mut [f32]),
) {
    isa.run(Jitter {
        keys,
        sample_bits,
        mask: super::sobol_stream::low_mask_32(bits),
        xs,
        ys,
        jx,
        jy,
        index,
        ux,
        uy,
    });
}
