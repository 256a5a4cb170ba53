//! The next request of W streams at once: a path tracer's vertex draws one 2D pair (or one 1D
//! number) per live path, each from its own stream. Each lane takes its dimensions as
//! [`SampleStream::get_2d`] and [`SampleStream::get_1d`] take them (a few bits of bookkeeping
//! per lane); a Sobol stream's values then depend on its key, its index and the dimension alone,
//! so for indices of at most 32 bits they are computed for all lanes together, with no branch and
//! no table lookup, inside the caller's lane kernel. The values are the scalar calls', bit for
//! bit (a test compares them).

#![allow(clippy::needless_range_loop)]

use super::sobol_stream::{low_mask_32, pair_key, point_32, set_key};
use super::{SampleStream, Source};
use crate::sampling::sobol::{
    scramble_index_32, sobol_reversed_32, sobol_reversed_32_dim0, sobol_reversed_32_dim1,
};
use crate::simd::lanes::{F32s, Mask};

/// The Sobol streams of the lanes a lane loop computes: key, index, index mask and set.
struct SobolLanes<const W: usize> {
    key: [u64; W],
    index: [u32; W],
    mask: [u32; W],
    set: [u32; W],
    on: Mask<W>,
}

impl<const W: usize> SobolLanes<W> {
    #[inline(always)]
    fn new() -> Self {
        SobolLanes {
            key: [0; W],
            index: [0; W],
            mask: [0; W],
            set: [0; W],
            on: Mask::splat(false),
        }
    }

    /// Lane `k` computes set `set` of `stream` in the lane loop if its index fits in 32 bits;
    /// false if it does not.
    #[inline(always)]
    fn take(&mut self, k: usize, stream: &super::SobolStream, set: u32) -> bool {
        if stream.bits > 32 {
            return false;
        }
        self.key[k] = stream.key;
        self.index[k] = stream.index as u32;
        self.mask[k] = low_mask_32(stream.bits);
        self.set[k] = set;
        self.on.set(k, true);
        true
    }

    /// Each lane's set key and scrambled index ([`super::SobolStream`]'s, for ≤ 32 bits).
    #[inline(always)]
    fn set_indices(&self) -> ([u64; W], [u32; W]) {
        let (mut keys, mut shuffled) = ([0u64; W], [0u32; W]);
        for l in 0..W {
            keys[l] = set_key(self.key[l], self.set[l]);
            shuffled[l] = scramble_index_32(self.index[l], keys[l]) & self.mask[l];
        }
        (keys, shuffled)
    }
}

/// [`SampleStream::get_2d`] of `streams[k]` at the lanes `on` (0 elsewhere, where no dimension
/// is taken).
#[inline(always)]
pub fn get_2d_lanes<const W: usize>(
    streams: &mut [SampleStream; W],
    on: Mask<W>,
) -> (F32s<W>, F32s<W>) {
    let (mut x, mut y) = ([0f32; W], [0f32; W]);
    let mut sobol = SobolLanes::<W>::new();
    for k in 0..W {
        if !on.get(k) {
            continue;
        }
        let stream = &mut streams[k];
        let dim = stream.take_pair();
        let u = match (&mut stream.source, stream.first_pair) {
            (_, Some(u)) if dim == 0 => u,
            (Source::Sobol(s), _) if sobol.take(k, s, dim / 4) => continue,
            (Source::Sobol(s), _) => s.get_pair(dim, None),
            (Source::Independent(rng), _) => rng.next_2d(),
        };
        (x[k], y[k]) = (u.x, u.y);
    }
    if sobol.on.any() {
        // SobolStream::get_pair at dimension 4 · set: Sobol dimensions 0 and 1 in closed form.
        let (keys, shuffled) = sobol.set_indices();
        let (mut px, mut py) = ([0f32; W], [0f32; W]);
        for l in 0..W {
            let pair = pair_key(keys[l], 0);
            px[l] = point_32(sobol_reversed_32_dim0(shuffled[l]), pair as u32);
            py[l] = point_32(sobol_reversed_32_dim1(shuffled[l]), (pair >> 32) as u32);
        }
        let (px, py) = (F32s(px), F32s(py));
        return (
            F32s::select(sobol.on, px, F32s(x)),
            F32s::select(sobol.on, py, F32s(y)),
        );
    }
    (F32s(x), F32s(y))
}

/// [`SampleStream::get_1d`] of `streams[k]` at the lanes `on` (0 elsewhere).
#[inline(always)]
pub fn get_1d_lanes<const W: usize>(streams: &mut [SampleStream; W], on: Mask<W>) -> F32s<W> {
    let mut x = [0f32; W];
    let mut sobol = SobolLanes::<W>::new();
    // Each lane's dimension in its set, and which of the four any lane takes.
    let (mut dims, mut taken) = ([0u32; W], 0u32);
    for k in 0..W {
        if !on.get(k) {
            continue;
        }
        let stream = &mut streams[k];
        let (set, d) = stream.take_1d();
        x[k] = match &mut stream.source {
            Source::Sobol(s) if sobol.take(k, s, set) => {
                (dims[k], taken) = (d, taken | 1 << d);
                continue;
            }
            Source::Sobol(s) => s.get(4 * set + d, None),
            Source::Independent(rng) => rng.next_f32(),
        };
    }
    if !sobol.on.any() {
        return F32s(x);
    }
    // SobolStream::get: Sobol dimension d of the scrambled index, each dimension any lane takes
    // computed for all lanes.
    let (keys, shuffled) = sobol.set_indices();
    let mut reversed = [0u32; W];
    for d in 0..4u32 {
        if taken & (1 << d) == 0 {
            continue;
        }
        for l in 0..W {
            let r = sobol_reversed_32(shuffled[l], d as usize);
            reversed[l] = if dims[l] == d { r } else { reversed[l] };
        }
    }
    let mut px = [0f32; W];
    for l in 0..W {
        let key = pair_key(keys[l], dims[l]) >> (32 * (dims[l] & 1));
        px[l] = point_32(reversed[l], key as u32);
    }
    F32s::select(sobol.on, F32s(px), F32s(x))
}
