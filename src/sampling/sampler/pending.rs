//! 2D requests of many streams computed together: a path tracer's bounce draws one pair per live
//! path, each from its own stream. The request itself (which set, which dimensions) is taken in
//! draw order ([`SampleStream::get_2d_later`]); a Sobol stream's values depend on that and on the
//! stream's key and index alone, so [`resolve_2d`] computes them afterwards in lanes: for indices
//! of at most 32 bits with no branch and no table lookup (dimensions 0 and 1 in closed form).
//! The values are [`SampleStream::get_2d`]'s, bit for bit (a test compares them).
//!
//! [`SampleStream::get_2d_later`]: super::SampleStream::get_2d_later
//! [`SampleStream::get_2d`]: super::SampleStream::get_2d

use super::sobol_stream::{low_mask_32, pair_key, point_32, set_key, SobolStream};
use crate::sampling::sobol::{scramble_index_32, sobol_reversed_32_dim0, sobol_reversed_32_dim1};
use crate::simd::Isa;
use glam::Vec2;

/// A 2D request whose values may not be computed yet.
#[derive(Clone, Copy, Debug)]
pub enum Pending2d {
    /// The values (an independent stream's, or ones computed with the pixel jitter).
    Ready(Vec2),
    /// Dimensions 0–1 of set `set` of this Sobol stream.
    Sobol(SobolStream, u32),
}

impl Pending2d {
    /// The request's values, computed alone.
    #[inline]
    pub fn resolve(self) -> Vec2 {
        match self {
            Pending2d::Ready(u) => u,
            Pending2d::Sobol(s, set) => s.get_pair(4 * set, None),
        }
    }
}

/// Requests per chunk.
const LANES: usize = 16;

/// `out[k]` = the values of `pending[k]`, Sobol ones computed in lanes compiled for `isa`.
pub fn resolve_2d(isa: Isa, pending: &[Pending2d], out: &mut [Vec2]) {
    isa.run(Resolve { pending, out });
}

struct Resolve<'a> {
    pending: &'a [Pending2d],
    out: &'a mut [Vec2],
}

impl pulp::WithSimd for Resolve<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let Resolve { pending, out } = self;
        let (mut key, mut index) = ([0u64; LANES], [0u32; LANES]);
        let (mut bits, mut set) = ([0u32; LANES], [0u32; LANES]);
        let (mut x, mut y) = ([0f32; LANES], [0f32; LANES]);
        for (chunk, out) in pending.chunks(LANES).zip(out.chunks_mut(LANES)) {
            let m = chunk.len().min(out.len());
            let mut lanes = 0;
            for (l, p) in chunk[..m].iter().enumerate() {
                // Lanes the loop cannot compute get a placeholder and are redone below.
                (key[l], index[l], bits[l], set[l]) = match p {
                    Pending2d::Sobol(s, k) if s.bits <= 32 => {
                        lanes += 1;
                        (s.key, s.index as u32, s.bits, *k)
                    }
                    _ => (0, 0, 0, 0),
                };
            }
            // A loop of constant trip count, which LLVM vectorizes whole (one of `0..m` stays
            // scalar): half a chunk when that holds the requests, else a whole one. The lanes
            // past `m` hold earlier or placeholder requests; their values are not read.
            macro_rules! points {
                ($lanes:expr) => {
                    for l in 0..$lanes {
                        // SobolStream::get_pair at dimension 4 · set, for an index of ≤ 32 bits.
                        let set_key = set_key(key[l], set[l]);
                        let shuffled = scramble_index_32(index[l], set_key) & low_mask_32(bits[l]);
                        let keys = pair_key(set_key, 0);
                        x[l] = point_32(sobol_reversed_32_dim0(shuffled), keys as u32);
                        y[l] = point_32(sobol_reversed_32_dim1(shuffled), (keys >> 32) as u32);
                    }
                };
            }
            // A chunk of values computed already (the first light sample's, which the jitter
            // kernel gave, or an independent stream's) needs no lane loop.
            match (lanes, m <= LANES / 2) {
                (0, _) => {}
                (_, true) => points!(LANES / 2),
                (_, false) => points!(LANES),
            }
            for (l, (p, out)) in chunk[..m].iter().zip(out.iter_mut()).enumerate() {
                *out = match *p {
                    Pending2d::Sobol(s, _) if s.bits <= 32 => Vec2::new(x[l], y[l]),
                    other => other.resolve(),
                };
            }
        }
    }
}
