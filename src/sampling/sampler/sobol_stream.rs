//! The numbers of one camera sample from padded, Owen-scrambled 4D Sobol points (Burley 2020):
//! dimension d lies in set ⌊d/4⌋; each set scrambles the sample's index with a key of its own
//! (decorrelating the sets) and takes Sobol dimension d mod 4 of that index, Owen-scrambled with
//! a key per (set, dimension).

use crate::sampling::sobol::{owen_scramble, scramble_index, sobol, to_unit_f32};
use crate::sampling::splitmix64;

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
        let set = u64::from(dim / 4);
        let set_key = splitmix64(self.key ^ set.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let mask = if bits >= 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        };
        let shuffled = scramble_index(index, set_key) & mask;
        let d = (dim % 4) as usize;
        let x = sobol(shuffled, d);
        let dim_key = splitmix64(set_key.wrapping_add(d as u64 + 1)) as u32;
        to_unit_f32(owen_scramble(x, dim_key))
    }
}
