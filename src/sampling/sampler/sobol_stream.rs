//! The numbers of one camera sample from padded, Owen-scrambled 4D Sobol points (Burley 2020):
//! dimension d lies in set ⌊d/4⌋; each set scrambles the sample's index with a key of its own
//! (decorrelating the sets) and takes Sobol dimension d mod 4 of that index, Owen-scrambled with
//! a key per (set, dimension).

use crate::sampling::sobol::{owen_scramble, scramble_index, sobol, to_unit_f32};
use crate::sampling::splitmix64;
use glam::Vec2;

/// One camera sample's position in a scrambled Sobol sequence.
#[derive(Clone, Debug)]
pub struct SobolStream {
    /// The scramble key (per pixel and batch for `sobol`, per batch for `zsobol`).
    key: u64,
    /// The sample's sequence index: the sample index, after the pixel's Morton code for zsobol.
    index: u64,
    /// Bits of `index` that vary across the sequence; scrambled indices are masked to them.
    bits: u32,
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
        point(set_key, shuffled, dim % 4)
    }

    /// Dimensions `dim` and `dim + 1` (of one set) at once: the set's scrambled index is computed
    /// once for both.
    #[inline(always)]
    pub fn get_pair(&self, dim: u32, sub: Option<(u32, u32)>) -> Vec2 {
        let (set_key, shuffled) = self.set_index(dim / 4, sub);
        Vec2::new(
            point(set_key, shuffled, dim % 4),
            point(set_key, shuffled, dim % 4 + 1),
        )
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
        let set_key = splitmix64(self.key ^ u64::from(set).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let mask = if bits >= 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        };
        (set_key, scramble_index(index, set_key) & mask)
    }
}

/// Sobol dimension `d` of the scrambled index, Owen-scrambled with a key of (set, d).
#[inline(always)]
fn point(set_key: u64, shuffled: u64, d: u32) -> f32 {
    let x = sobol(shuffled, d as usize);
    let dim_key = splitmix64(set_key.wrapping_add(u64::from(d) + 1)) as u32;
    to_unit_f32(owen_scramble(x, dim_key))
}
