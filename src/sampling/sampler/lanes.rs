//! The pixel jitter of a tile's camera samples in lanes, with dimensions 0–1 of the same set
//! (the first 2D request after it, which shares its scrambled index): for zsobol, every pixel of a tile draws
//! its sample `s` from one scrambled sequence (one key per batch), so dimensions 2–3 of set 0
//! (the jitter, see the module doc of `sampler`) are the same function of each pixel's index
//! (Morton code · 2^sample_bits + s div batches): a loop over pixels with no branch, which
//! [`Isa::run`] vectorizes. The values are those of [`SampleStream::get_pixel_2d`] bit for bit
//! (a test compares them).
//!
//! [`SampleStream::get_pixel_2d`]: super::SampleStream::get_pixel_2d

use super::morton::morton_2d;
use super::sobol_stream::{low_mask_32, pair_key, set_key};
use super::PIXEL_DIMS;
use crate::sampling::sobol::{
    owen_scramble_reversed, scramble_index_32, sobol_reversed_32, to_unit_f32,
};
use crate::simd::Isa;

/// What every lane shares: the scramble keys of set 0 and the index layout.
#[derive(Clone, Copy, Debug)]
pub(super) struct JitterKeys {
    /// Key of set 0 (the index scramble).
    pub set_key: u64,
    /// Value-scramble keys of dimensions 2 (low half) and 3 (high half).
    pub pair_key: u64,
    /// Those of dimensions 0 and 1.
    pub first_key: u64,
    pub sample_bits: u32,
    /// The index's bits: the scrambled index is masked to them.
    pub mask: u32,
}

impl JitterKeys {
    pub fn new(stream_key: u64, sample_bits: u32, bits: u32) -> JitterKeys {
        let set_key = set_key(stream_key, 0);
        JitterKeys {
            set_key,
            pair_key: pair_key(set_key, PIXEL_DIMS),
            first_key: pair_key(set_key, 0),
            sample_bits,
            mask: low_mask_32(bits),
        }
    }
}

/// Jitter of pixels (xs[i], ys[i]) into (jx[i], jy[i]), and each one's sequence index; `index[i]`
/// holds the sample's index inside its pixel's block of the sequence on entry.
struct Jitter<'a> {
    keys: JitterKeys,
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
        let k = self.keys;
        let (k2, k3) = (k.pair_key as u32, (k.pair_key >> 32) as u32);
        let (k0, k1) = (k.first_key as u32, (k.first_key >> 32) as u32);
        let n = self.xs.len();
        let (ys, jx, jy) = (&self.ys[..n], &mut self.jx[..n], &mut self.jy[..n]);
        let indices = &mut self.index[..n];
        let (ux, uy) = (&mut self.ux[..n], &mut self.uy[..n]);
        for i in 0..n {
            let index = (morton_2d(self.xs[i], ys[i]) << k.sample_bits) | indices[i];
            indices[i] = index;
            let shuffled = scramble_index_32(index, k.set_key) & k.mask;
            // Written out: the same four calls through a closure were not vectorized (the
            // binary's AVX-512 instructions went from 502 to 79, direct light 1.27x slower).
            jx[i] = to_unit_f32(owen_scramble_reversed(sobol_reversed_32(shuffled, 2), k2));
            jy[i] = to_unit_f32(owen_scramble_reversed(sobol_reversed_32(shuffled, 3), k3));
            ux[i] = to_unit_f32(owen_scramble_reversed(sobol_reversed_32(shuffled, 0), k0));
            uy[i] = to_unit_f32(owen_scramble_reversed(sobol_reversed_32(shuffled, 1), k1));
        }
    }
}

/// Runs the jitter kernel with `isa`; `index[i]` holds lane `i`'s sample index inside its
/// pixel's block of the sequence on entry (its sequence index on return).
pub(super) fn jitter(
    isa: Isa,
    keys: JitterKeys,
    (xs, ys): (&[u32], &[u32]),
    (jx, jy): (&mut [f32], &mut [f32]),
    (index, ux, uy): (&mut [u32], &mut [f32], &mut [f32]),
) {
    isa.run(Jitter {
        keys,
        xs,
        ys,
        jx,
        jy,
        index,
        ux,
        uy,
    });
}
