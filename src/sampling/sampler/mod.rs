//! Samplers: where every random number of a camera sample comes from (pbrt-v4 §8.3).
//!
//! A [`Sampler`] holds what is fixed for a render (kind, seed, image size, samples per pixel,
//! error batches); [`Sampler::stream`] gives the [`SampleStream`] of one camera sample, keyed by
//! (pixel, sample index) only, so an image does not depend on thread count, tile order or how a
//! render is split into sample ranges. The integrators draw through the stream in a fixed order of
//! *dimensions*, so a low-discrepancy sampler can put the dimensions that matter most into one
//! jointly stratified point set.
//!
//! - [`SamplerKind::Independent`]: every number from a PCG32 stream keyed by (seed, pixel, sample).
//! - [`SamplerKind::Sobol`]: Owen-scrambled Sobol points per pixel, padded four dimensions at a
//!   time with shuffled indices (Burley 2020); the sample index is the camera sample index.
//! - [`SamplerKind::ZSobol`]: the same points over one sequence for the whole image whose index
//!   is the pixel's Morton code followed by the sample index (Ahmed & Wonka 2020, "Screen-space
//!   blue-noise diffusion of Monte Carlo sampling error via hierarchical ordering of pixels";
//!   pbrt-v4's ZSobolSampler), scrambled with one key for all pixels: neighbouring pixels take
//!   consecutive blocks of one net, so their errors are negatively correlated (blue noise).
//!
//! # Dimension plan
//! Dimensions come in *sets* of four, each a 4D Owen-scrambled Sobol point whose index is
//! scrambled anew for every set (so sets are decorrelated and each is well stratified alone).
//! Sobol's dimensions 0–1 are a (0, 2)-sequence, the other pairs (t, 2)-sequences with t ≤ 2
//! (`sampling::sobol`), so every 2D request takes dimensions 0–1 of a set, and 1D requests fill
//! dimensions 2–3 of the set of the 2D request before them (a 3D point stratified jointly). In
//! order, a camera sample draws:
//!
//! | request | dims | set |
//! |---|---|---|
//! | pixel jitter | 2D | set 0, dims 2–3 |
//! | first vertex: light sample (the light choice reused as the point's first coordinate) | 2D | set 0, dims 0–1: stratified jointly with the jitter |
//! | first vertex: BSDF sample of the continuation (the lobe choice reused) | 2D | set 1, dims 0–1 |
//! | first vertex: Russian roulette (from the third bounce on) | 1D | set 1, dim 2 |
//! | every further vertex: light, BSDF with roulette | 2D, 2D + 1D | the next sets, in the same pattern |
//!
//! The first light sample takes the best pair because direct light's noise comes mostly from
//! it; the jitter matters only where a pixel straddles an edge. With `--samples N` > 1 at a
//! vertex, the N light samples (and MIS's N BSDF samples, and the uniform and cosine
//! estimators' N directions) are a *batch*: a set of their own whose index is
//! (sample index · 2^⌈log2 N⌉ + k) for point k, so the N · spp points a pixel gathers at that
//! vertex are one longer Sobol sequence, stratified across samples and light points alike. The
//! rotated Fibonacci set's rotation u is a 1D request. There is no last dimension: every set is
//! a new scramble of the same four, so paths of any depth draw well-distributed numbers
//! (Burley's padding).
//!
//! # Error batches
//! For an error estimate the samples of a pixel can be split into B independently scrambled
//! batches: sample s belongs to batch s mod B and is point s div B of that batch's sequence. The
//! batch means are then independent, identically distributed estimates, whose spread gives an
//! unbiased estimate of the error of their mean (`film::error_estimate`).

mod kind;
mod lanes;
mod morton;
mod requests;
mod sobol_stream;

pub use kind::{ParseSamplerError, SamplerKind, ALL_SAMPLERS, DEFAULT_SAMPLER};
pub use morton::morton_2d;
pub use requests::{get_1d_lanes, get_2d_lanes};

use super::Rng;
use glam::Vec2;
use sobol_stream::SobolStream;
use std::sync::Arc;

/// Why a sampler cannot be made for a render.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SamplerError {
    #[error("--error-batches 0: at least one batch is needed")]
    NoBatches,
    #[error("zsobol needs an image of at most 65536x65536 pixels, got {0}x{1}")]
    ImageTooLarge(u32, u32),
}

/// What is fixed for a whole render: the streams of its camera samples derive from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampler {
    kind: SamplerKind,
    seed: u64,
    /// Image width: pixel keys are y · width + x.
    width: u32,
    /// zsobol's key for the first block of samples before its batch is mixed in:
    /// [`key`]`(seed, u64::MAX, batch)` = splitmix64(zsobol_key ^ batch).
    zsobol_key: u64,
    /// Bits of the Morton code of a pixel (zsobol): 2 ⌈log2 max(width, height)⌉.
    pixel_bits: u32,
    /// Bits of a sample's index inside its batch: ⌈log2 ⌈spp / batches⌉⌉.
    sample_bits: u32,
    batches: u32,
    /// zsobol's keys of each error batch's first block of samples, for the jitter kernel
    /// ([`Sampler::pixel_jitters`]); empty for the other kinds and beyond [`MAX_KEYED_BATCHES`].
    batch_keys: Arc<[lanes::BatchKeys]>,
}

/// The most error batches whose keys a zsobol sampler precomputes for the jitter kernel: the
/// most a render takes (a sampler with more draws its camera samples one at a time).
const MAX_KEYED_BATCHES: u32 = crate::film::part::MAX_ERROR_BATCHES;

impl Sampler {
    /// The sampler of a `width × height` render of at most `spp` camera samples per pixel (the
    /// whole render's count, not a sample range's, so that parts draw as the whole does) split
    /// into `batches` independently scrambled error batches.
    pub fn new(
        kind: SamplerKind,
        seed: u64,
        (width, height): (u32, u32),
        spp: u32,
        batches: u32,
    ) -> Result<Sampler, SamplerError> {
        if batches == 0 {
            return Err(SamplerError::NoBatches);
        }
        let side = width.max(height).max(1);
        if kind == SamplerKind::ZSobol && side > 1 << 16 {
            return Err(SamplerError::ImageTooLarge(width, height));
        }
        let per_batch = spp.max(1).div_ceil(batches);
        let mut sampler = Sampler {
            kind,
            seed,
            width,
            zsobol_key: key_prefix(seed, u64::MAX),
            pixel_bits: 2 * ceil_log2(side),
            sample_bits: ceil_log2(per_batch),
            batches,
            batch_keys: Arc::new([]),
        };
        if kind == SamplerKind::ZSobol && batches <= MAX_KEYED_BATCHES {
            sampler.batch_keys = (0..u64::from(batches))
                .map(|b| lanes::BatchKeys::new(sampler.zsobol_stream_key(0, b)))
                .collect();
        }
        Ok(sampler)
    }

    /// An independent sampler for one-off queries (tests, probes): pixel keys are plain indices.
    pub fn independent(seed: u64) -> Sampler {
        Sampler {
            kind: SamplerKind::Independent,
            seed,
            width: 1,
            zsobol_key: key_prefix(seed, u64::MAX),
            pixel_bits: 0,
            sample_bits: 0,
            batches: 1,
            batch_keys: Arc::new([]),
        }
    }

    pub fn kind(&self) -> SamplerKind {
        self.kind
    }

    /// Independently scrambled batches per pixel (1: no error estimate from batches).
    pub fn batches(&self) -> u32 {
        self.batches
    }

    /// The error batch camera sample `sample` belongs to.
    #[inline]
    pub fn batch_of(&self, sample: u32) -> u32 {
        // One batch (renders without an error estimate): no division.
        if self.batches == 1 {
            0
        } else {
            sample % self.batches
        }
    }

    /// The stream of camera sample `sample` of pixel `(x, y)`.
    #[inline]
    pub fn stream(&self, x: u32, y: u32, sample: u32) -> SampleStream {
        let pixel = u64::from(y) * u64::from(self.width) + u64::from(x);
        let source = match self.kind {
            SamplerKind::Independent => {
                Source::Independent(Rng::new(self.seed, pixel, sample.into()))
            }
            SamplerKind::Sobol | SamplerKind::ZSobol => {
                let batch = u64::from(self.batch_of(sample));
                let j = u64::from(sample / self.batches);
                Source::Sobol(if self.kind == SamplerKind::Sobol {
                    let bits = self.sample_bits.max(u64::BITS - j.leading_zeros());
                    SobolStream::new(key(self.seed, pixel, batch), j, bits)
                } else {
                    // A sample beyond the spp the sampler was made for would run into the next
                    // pixel's block of the sequence: each further block of 2^sample_bits samples
                    // gets a scramble of its own instead.
                    let (block, j) = (j >> self.sample_bits, j & ((1 << self.sample_bits) - 1));
                    let m = u64::from(morton_2d(x, y));
                    SobolStream::new(
                        self.zsobol_stream_key(block, batch),
                        (m << self.sample_bits) | j,
                        self.pixel_bits + self.sample_bits,
                    )
                })
            }
        };
        SampleStream::new(source)
    }

    /// The pixel jitter of camera sample `samples[i]` of the pixels `(xs[i], ys[i])`, computed
    /// in lanes with `isa`: `(jx[i], jy[i])` is what [`SampleStream::get_pixel_2d`] of that
    /// sample's stream returns, bit for bit, and [`TileStreams::stream`]`(samples[i], index[i],
    /// (ux[i], uy[i]))` is that stream, `(ux[i], uy[i])` its dimensions 0–1 of set 0, which the
    /// jitter's scrambled index also gives. The lanes may be samples of one pixel or of several,
    /// of one error batch or of several. `None`, leaving the outputs alone, where there are no
    /// lanes: `isa` has none, the sampler is not zsobol (independent and sobol streams have a key
    /// per pixel) or has more than [`MAX_KEYED_BATCHES`], the index has more than 32 bits, or a
    /// sample lies beyond the samples per pixel the sampler was made for. The jitter needs no
    /// stream state, so callers that take these values do not draw them again.
    pub fn pixel_jitters(
        &self,
        isa: crate::simd::Isa,
        samples: &[u32],
        pixels: (&[u32], &[u32]),
        jitter: (&mut [f32], &mut [f32]),
        (index, ux, uy): (&mut [u32], &mut [f32], &mut [f32]),
    ) -> Option<TileStreams<'_>> {
        let bits = self.pixel_bits + self.sample_bits;
        if !isa.has_lanes() || self.batch_keys.is_empty() || bits > 32 {
            return None;
        }
        let n = pixels.0.len();
        let samples = samples.get(..n)?;
        let in_block = |s: u32| {
            // One batch: the sample is its own index in the pixel's block (no division).
            let j = if self.batches == 1 {
                s
            } else {
                s / self.batches
            };
            (j >> self.sample_bits == 0).then_some(j)
        };
        for (i, &s) in index[..n].iter_mut().zip(samples) {
            *i = in_block(s)?;
        }
        let (jx, jy) = jitter;
        // One batch: every lane's keys are the same.
        let mut keys = match &*self.batch_keys {
            [one] => lanes::LaneKeys::splat(one),
            _ => lanes::LaneKeys::default(),
        };
        for start in (0..n).step_by(lanes::CHUNK) {
            let end = (start + lanes::CHUNK).min(n);
            let chunk = samples[start..end].iter().zip(&index[start..end]);
            if self.batches > 1 {
                for (i, (&s, &j)) in chunk.enumerate() {
                    // The batch s mod B from the quotient j = s div B above, without a second
                    // division.
                    keys.set(i, &self.batch_keys[(s - j * self.batches) as usize]);
                }
            }
            let c = start..end;
            lanes::jitter(
                isa,
                &keys,
                (self.sample_bits, bits),
                (&pixels.0[c.clone()], &pixels.1[c.clone()]),
                (&mut jx[c.clone()], &mut jy[c.clone()]),
                (&mut index[c.clone()], &mut ux[c.clone()], &mut uy[c]),
            );
        }
        Some(TileStreams {
            sampler: self,
            bits,
        })
    }

    /// The key of zsobol's streams in block `block` of samples (each 2^sample_bits samples of a
    /// pixel) and error batch `batch`: the first block's from the precomputed prefix.
    #[inline]
    fn zsobol_stream_key(&self, block: u64, batch: u64) -> u64 {
        if block == 0 {
            super::splitmix64(self.zsobol_key ^ batch)
        } else {
            key(self.seed ^ block, u64::MAX, batch)
        }
    }

    /// The stream of a one-off query keyed by `(key, sample)` (for [`Sampler::independent`], the
    /// same stream as pixel `key`'s sample `sample` of an independent render of width 1).
    pub fn query_stream(&self, key: u64, sample: u32) -> SampleStream {
        let x = (key % u64::from(self.width.max(1))) as u32;
        let y = (key / u64::from(self.width.max(1))) as u32;
        self.stream(x, y, sample)
    }
}

/// What the zsobol streams of a packet's camera samples share, from [`Sampler::pixel_jitters`].
#[derive(Clone, Copy, Debug)]
pub struct TileStreams<'a> {
    sampler: &'a Sampler,
    bits: u32,
}

impl TileStreams<'_> {
    /// The stream of camera sample `sample` whose sequence index `pixel_jitters` gave as
    /// `index`: the one [`Sampler::stream`] makes; `first_pair` is `pixel_jitters`' value of its
    /// dimensions 0–1 of set 0.
    #[inline]
    pub fn stream(&self, sample: u32, index: u32, first_pair: Vec2) -> SampleStream {
        let s = self.sampler;
        let key = s.batch_keys[s.batch_of(sample) as usize].stream;
        let mut stream = SampleStream::new(Source::Sobol(SobolStream::new(
            key,
            u64::from(index),
            self.bits,
        )));
        stream.first_pair = Some(first_pair);
        stream
    }
}

/// The scramble key of a (seed, pixel, batch) triple.
#[inline(always)]
fn key(seed: u64, pixel: u64, batch: u64) -> u64 {
    super::splitmix64(key_prefix(seed, pixel) ^ batch)
}

/// [`key`] before the batch is mixed in.
#[inline(always)]
fn key_prefix(seed: u64, pixel: u64) -> u64 {
    use super::splitmix64;
    splitmix64(splitmix64(seed ^ 0x5EED_50B0) ^ pixel)
}

/// ⌈log2 n⌉ for n ≥ 1 (0 for 1).
#[inline]
fn ceil_log2(n: u32) -> u32 {
    n.max(1).next_power_of_two().trailing_zeros()
}

/// The source of one camera sample's numbers.
#[derive(Clone, Debug)]
enum Source {
    Independent(Rng),
    Sobol(SobolStream),
}

/// The numbers of one camera sample, drawn dimension after dimension (see the module doc).
#[derive(Clone, Debug)]
pub struct SampleStream {
    source: Source,
    /// The set requests are drawn from now, and which of its four dimensions are taken (bit d).
    set: u32,
    used: u8,
    /// Dimensions 0–1 of set 0 when the lane kernel computed them with the jitter (they share
    /// its scrambled index): the first 2D request returns them instead of computing them again.
    first_pair: Option<Vec2>,
}

/// Dimensions reserved for N points drawn at one path vertex (see [`SampleStream::batch`]).
#[derive(Clone, Copy, Debug)]
pub struct Batch {
    dim: u32,
    n: u32,
}

/// The dimensions of set 0 that hold the pixel jitter. Dimensions 0–1 are Sobol's only pair that
/// is a (0, 2)-sequence, so they go to the first light sample, whose stratification matters
/// most; the jitter, which matters only where a pixel straddles an edge, takes 2–3 (a
/// (t, 2)-sequence with t ≤ 2) and is stratified jointly with that light sample.
const PIXEL_DIMS: u32 = 2;

impl SampleStream {
    fn new(source: Source) -> SampleStream {
        SampleStream {
            source,
            set: 0,
            used: 0b11 << PIXEL_DIMS,
            first_pair: None,
        }
    }

    /// An independent stream over `rng` (one-off queries and tests).
    pub fn from_rng(rng: Rng) -> SampleStream {
        SampleStream::new(Source::Independent(rng))
    }

    /// The pixel jitter, in [0, 1)²: drawn first, from its reserved dimensions of set 0.
    #[inline]
    pub fn get_pixel_2d(&mut self) -> Vec2 {
        self.pair(PIXEL_DIMS, None)
    }

    /// The next 1D request, in [0, 1): a free dimension 2 or 3 of the current set (stratified
    /// jointly with the pair drawn there), else dimension 0 of a new set.
    #[inline]
    pub fn get_1d(&mut self) -> f32 {
        let (set, d) = self.take_1d();
        match &mut self.source {
            Source::Independent(rng) => rng.next_f32(),
            Source::Sobol(s) => s.get(4 * set + d, None),
        }
    }

    /// The set and dimension of the next 1D request, taken.
    #[inline]
    fn take_1d(&mut self) -> (u32, u32) {
        let d = match (0..4).find(|&d| d >= 2 && self.used & (1 << d) == 0) {
            Some(d) => d,
            None => {
                self.set += 1;
                0
            }
        };
        self.used |= 1 << d;
        (self.set, d)
    }

    /// The next 2D request, in [0, 1)²: dimensions 0–1 of the current set if free, else of a
    /// new set.
    #[inline]
    pub fn get_2d(&mut self) -> Vec2 {
        let dim = self.take_pair();
        self.pair(dim, None)
    }

    /// Dimensions 0–1 of the current set, or of a new one when taken.
    #[inline]
    fn take_pair(&mut self) -> u32 {
        if self.used & 0b11 != 0 {
            self.set += 1;
            self.used = 0;
        }
        self.used |= 0b11;
        4 * self.set
    }

    #[inline(always)]
    fn pair(&mut self, dim: u32, sub: Option<(u32, u32)>) -> Vec2 {
        if let (0, None, Some(u)) = (dim, sub, self.first_pair) {
            return u;
        }
        match &mut self.source {
            Source::Independent(rng) => rng.next_2d(),
            Source::Sobol(s) => s.get_pair(dim, sub),
        }
    }

    /// Reserves the dimensions of `n` 2D points drawn at one vertex: for one point, the next 2D
    /// request's (as [`SampleStream::get_2d`]); for more, dimensions 0–1 of a set of their own,
    /// indexed by (sample, k) so that the points of all samples form one sequence.
    #[inline]
    pub fn batch(&mut self, n: u32) -> Batch {
        if n <= 1 {
            Batch {
                dim: self.take_pair(),
                n: 1,
            }
        } else {
            self.set += 1;
            self.used = 0b1111;
            Batch {
                dim: 4 * self.set,
                n,
            }
        }
    }

    /// Points `first..first + xs.len()` of `batch` into `(xs, ys)`: the values
    /// [`SampleStream::batch_2d`] gives, in one loop per source. A Sobol stream's points depend
    /// on k alone (no state), so inside a lane kernel the loop is vectorized.
    #[inline(always)]
    pub fn batch_points(&mut self, batch: Batch, first: u32, (xs, ys): (&mut [f32], &mut [f32])) {
        let m = xs.len().min(ys.len());
        match (&mut self.source, batch.n > 1) {
            (Source::Sobol(s), true) => {
                s.batch_pairs(batch.dim, batch.n, first, (&mut xs[..m], &mut ys[..m]))
            }
            _ => {
                for l in 0..m {
                    let u = self.batch_2d(batch, first + l as u32);
                    (xs[l], ys[l]) = (u.x, u.y);
                }
            }
        }
    }

    /// Point `k` (< n) of `batch`. Independent streams return their next numbers, so a batch's
    /// points must be drawn in the order the caller wants them stored.
    #[inline(always)]
    pub fn batch_2d(&mut self, batch: Batch, k: u32) -> Vec2 {
        let sub = (batch.n > 1).then_some((k, batch.n));
        self.pair(batch.dim, sub)
    }
}

#[cfg(test)]
mod tests;
