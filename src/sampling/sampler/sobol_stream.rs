//! The numbers of one camera sample from padded, Owen-scrambled 4D Sobol points (Burley 2020):
//! dimension d lies in set ⌊d/4⌋; each set scrambles the sample's index with a key of its own
//! (decorrelating the sets) and takes Sobol dimension d mod 4 of that index, Owen-scrambled with
//! a key per (set, dimension): the two halves of one hash per dimension pair (0, 1) or (2, 3).
//! Indices of at most 32 bits, every image up to 4096² at 256 samples per pixel, scramble in
//! 32-bit arithmetic.

use crate::sampling::sobol::{
    directions_reversed, owen_scramble_reversed, scramble_index, scramble_index_32, sobol_reversed,
    sobol_reversed_32_in, to_unit_f32,
};
use crate::sampling::splitmix64;
use glam::Vec2;

/// One camera sample's position in a scrambled Sobol sequence.
#[derive(Clone, Copy, Debug)]
pub struct SobolStream {
    /// The scramble key (per pixel and batch for `sobol`, per batch for `zsobol`).
    pub(super) key: u64,
    /// The sample's sequence index: the sample index, after the pixel's Morton code for zsobol.
    pub(super) index: u64,
    /// Bits of `index` that vary across the sequence; scrambled indices are masked to them.
    pub(super) bits: u32,
}

impl SobolStream {
    pub fn new(key: u64, index: u64, bits: u32) -> SobolStream {
        SobolStream { key, index, bits }
    }

    /// Dimension `dim` of this sample, or with `sub = Some((k, n))` of point k of the n a batch
    /// draws at index (index · 2^⌈log2 n⌉ + k).
    #[inline(always)]
    pub fn get(&self, dim: u32, sub: Option<(u32, u32)>) -> f32 {
        let (set_key, shuffled) = self.set_index(dim / 4, sub);
        let d = dim % 4;
        point(shuffled, d, pair_key(set_key, d) >> (32 * (d & 1)))
    }

    /// Dimensions `dim` and `dim + 1` (of one set) at once: the set's scrambled index is computed
    /// once for both.
    #[inline(always)]
    pub fn get_pair(&self, dim: u32, sub: Option<(u32, u32)>) -> Vec2 {
        let (set_key, shuffled) = self.set_index(dim / 4, sub);
        let d = dim % 4;
        debug_assert!(d.is_multiple_of(2), "pairs start at even dimensions");
        let keys = pair_key(set_key, d);
        Vec2::new(point(shuffled, d, keys), point(shuffled, d + 1, keys >> 32))
    }

    /// [`SobolStream::get_pair`] of points `first..first + xs.len()` of a batch of `n` (> 1) at
    /// dimension `dim`, into `(xs, ys)`. When the batch's indices fit in 32 bits the loop has no
    /// branch and no table lookup ([`sobol_reversed_32`]), so that a lane kernel vectorizes it;
    /// the values are the same.
    #[inline(always)]
    pub fn batch_pairs(&self, dim: u32, n: u32, first: u32, (xs, ys): (&mut [f32], &mut [f32])) {
        let m = xs.len().min(ys.len());
        let nb = n.next_power_of_two().trailing_zeros();
        let bits = (self.bits + nb).min(64);
        if bits > 32 {
            for l in 0..m {
                let u = self.get_pair(dim, Some((first + l as u32, n)));
                (xs[l], ys[l]) = (u.x, u.y);
            }
            return;
        }
        let set_key = set_key(self.key, dim / 4);
        let d = dim % 4;
        let keys = pair_key(set_key, d);
        let (kx, ky) = (keys as u32, (keys >> 32) as u32);
        let (base, mask) = (self.index.wrapping_shl(nb) as u32, low_mask_32(bits));
        let (vx, vy) = (
            directions_reversed(d as usize),
            directions_reversed(d as usize + 1),
        );
        for (l, (x, y)) in xs[..m].iter_mut().zip(&mut ys[..m]).enumerate() {
            let shuffled = scramble_index_32(base | (first + l as u32), set_key) & mask;
            (*x, *y) = (
                point_32(sobol_reversed_32_in(shuffled, vx), kx),
                point_32(sobol_reversed_32_in(shuffled, vy), ky),
            );
        }
    }

    /// The key of set `set` and this sample's scrambled index in it.
    #[inline(always)]
    fn set_index(&self, set: u32, sub: Option<(u32, u32)>) -> (u64, u64) {
        let (index, bits) = match sub {
            None => (self.index, self.bits),
            Some((k, n)) => {
                let nb = n.next_power_of_two().trailing_zeros();
                (
                    self.index.wrapping_shl(nb) | u64::from(k),
                    (self.bits + nb).min(64),
                )
            }
        };
        let set_key = set_key(self.key, set);
        let shuffled = if bits <= 32 {
            u64::from(scramble_index_32(index as u32, set_key) & low_mask_32(bits))
        } else if bits < 64 {
            scramble_index(index, set_key) & ((1u64 << bits) - 1)
        } else {
            scramble_index(index, set_key)
        };
        (set_key, shuffled)
    }
}

/// The low `bits` (≤ 32) bits set.
#[inline(always)]
pub(super) fn low_mask_32(bits: u32) -> u32 {
    ((1u64 << bits) - 1) as u32
}

/// The key of set `set` of the stream keyed `key`.
#[inline(always)]
pub(super) fn set_key(key: u64, set: u32) -> u64 {
    splitmix64(key ^ u64::from(set).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// The value-scramble keys of the set's dimension pair holding `d`: dimension 2k in the low
/// half, 2k + 1 in the high half.
#[inline(always)]
pub(super) fn pair_key(set_key: u64, d: u32) -> u64 {
    splitmix64(set_key.wrapping_add(u64::from(d / 2) + 1))
}

/// [`point`] of a scrambled index of at most 32 bits from its Sobol value `reversed`
/// ([`sobol_reversed_32`] and its closed forms): no branch and no table lookup, for loops over
/// lanes.
#[inline(always)]
pub(super) fn point_32(reversed: u32, key: u32) -> f32 {
    to_unit_f32(owen_scramble_reversed(reversed, key))
}

/// Sobol dimension `d` of the scrambled index, Owen-scrambled with the low 32 bits of `key`.
#[inline(always)]
fn point(shuffled: u64, d: u32, key: u64) -> f32 {
    to_unit_f32(owen_scramble_reversed(
        sobol_reversed(shuffled, d as usize),
        key as u32,
    ))
}
