//! The first four dimensions of the Sobol sequence (Sobol 1967) in base 2, with hash-based Owen
//! scrambling of its values and of its index (Burley 2020, "Practical Hash-based Owen
//! Scrambling", JCGT 9(4)).
//!
//! Point i of dimension d is x_d(i) = ⊕_k i_k v_{d,k}: the XOR of the direction numbers v_{d,k}
//! (32-bit fractions) for the set bits i_k of the index. Dimension 0 is the van der Corput
//! sequence (v_k = 2^-k); dimensions 1–3 come from the primitive polynomials and initial
//! numbers m_k of Joe & Kuo (2008, "Constructing Sobol sequences with better two-dimensional
//! projections"), rows d = 2, 3, 4 of their table:
//!
//!     d  s  a  m_1 .. m_s
//!     2  1  0  1
//!     3  2  1  1 3
//!     4  3  1  1 3 1
//!
//! with v_k = m_k 2^-k for k ≤ s and the recurrence (Bratley & Fox 1988)
//! v_k = v_{k−s} ⊕ (v_{k−s} ≫ s) ⊕ ⊕_{j<s} a_j v_{k−j}. Every dimension alone is a (0, 1)-sequence
//! and dimensions 0 and 1 together a (0, 2)-sequence: each aligned block of 2^m consecutive
//! indices puts exactly one point in every elementary interval of volume 2^-m (tests below).
//!
//! Owen's nested uniform scrambling (Owen 1995) randomly permutes the digits of a point at every
//! level, the permutation at a level chosen by the digits above it; it keeps a net a net and
//! makes every point uniform on [0, 1). Burley realizes it with a hash on the bit-reversed value
//! in which each bit is flipped by a function of the bits below it only (Laine & Karras 2011);
//! this hash is Vegdahl's (2021, "Building a better LK hash"). Scrambling the *index* the same
//! way shuffles the order of the points inside every aligned block of 2^m, so that dimension
//! sets drawn with differently scrambled indices are decorrelated (Burley's padding) while each
//! prefix of 2^m indices still covers one aligned block, a net.

/// Dimensions with direction numbers here; samplers pad beyond them with shuffled indices.
pub const SOBOL_DIMENSIONS: usize = 4;

/// Index bits the tables cover: indices below 2^64.
const INDEX_BITS: usize = 64;

/// The degree s, the coefficient bits a and the initial numbers m_1..m_s of dimensions 1–3.
const POLYNOMIALS: [(usize, u32, [u32; 3]); 3] =
    [(1, 0, [1, 0, 0]), (2, 1, [1, 3, 0]), (3, 1, [1, 3, 1])];

/// The direction numbers v_{d,k} of the first [`SOBOL_DIMENSIONS`] dimensions, as 32-bit
/// fractions, for index bits k = 0..64 (bit k of the index selects v_{d,k+1} of the module doc).
/// Columns past bit 31 are the exact directions truncated to 32 bits (truncation commutes with
/// the recurrence's shifts and XORs), so indices above 2^32 stay correct at 32-bit resolution.
const fn direction_numbers() -> [[u32; INDEX_BITS]; SOBOL_DIMENSIONS] {
    let mut v = [[0u32; INDEX_BITS]; SOBOL_DIMENSIONS];
    let mut k = 0;
    while k < 32 {
        v[0][k] = 1 << (31 - k);
        k += 1;
    }
    let mut d = 1;
    while d < SOBOL_DIMENSIONS {
        let (s, a, m) = POLYNOMIALS[d - 1];
        let mut k = 0;
        while k < INDEX_BITS {
            v[d][k] = if k < s {
                m[k] << (31 - k)
            } else {
                let mut x = v[d][k - s] ^ (v[d][k - s] >> s);
                let mut j = 1;
                while j < s {
                    // a_j is bit s−1−j of a (a_1 the most significant).
                    if (a >> (s - 1 - j)) & 1 == 1 {
                        x ^= v[d][k - j];
                    }
                    j += 1;
                }
                x
            };
            k += 1;
        }
        d += 1;
    }
    v
}

/// Bytes of the index: the XOR of directions is looked up 8 index bits at a time.
const INDEX_BYTES: usize = INDEX_BITS / 8;

/// For each dimension, index byte b and byte value x: ⊕ of v_{d, 8b + j} over the set bits j of
/// x, bit-reversed (the scramble below works on reversed fractions, so the table saves it one
/// reversal per point). 4 × 8 × 256 × 4 bytes = 32 KiB, built at compile time; indices below
/// 2^24 touch 3 KiB per dimension.
static REVERSED_TABLES: [[[u32; 256]; INDEX_BYTES]; SOBOL_DIMENSIONS] = reversed_tables();

const fn reversed_tables() -> [[[u32; 256]; INDEX_BYTES]; SOBOL_DIMENSIONS] {
    let v = direction_numbers();
    let mut t = [[[0u32; 256]; INDEX_BYTES]; SOBOL_DIMENSIONS];
    let mut d = 0;
    while d < SOBOL_DIMENSIONS {
        let mut b = 0;
        while b < INDEX_BYTES {
            let mut x = 1;
            while x < 256 {
                // Entry x = entry of x without its lowest set bit, XOR that bit's direction.
                let low = (x as u32).trailing_zeros() as usize;
                t[d][b][x] = t[d][b][x & (x - 1)] ^ v[d][8 * b + low].reverse_bits();
                x += 1;
            }
            b += 1;
        }
        d += 1;
    }
    t
}

/// Point `index` of Sobol dimension `dim` (< [`SOBOL_DIMENSIONS`]) as a 32-bit fraction.
#[inline(always)]
pub fn sobol(index: u64, dim: usize) -> u32 {
    sobol_reversed(index, dim).reverse_bits()
}

/// The direction numbers of the first 32 index bits, bit-reversed: the lane kernels' form of the
/// tables, one XOR per index bit with no lookup.
static REVERSED_DIRECTIONS: [[u32; 32]; SOBOL_DIMENSIONS] = reversed_directions();

const fn reversed_directions() -> [[u32; 32]; SOBOL_DIMENSIONS] {
    let v = direction_numbers();
    let mut r = [[0u32; 32]; SOBOL_DIMENSIONS];
    let mut d = 0;
    while d < SOBOL_DIMENSIONS {
        let mut k = 0;
        while k < 32 {
            r[d][k] = v[d][k].reverse_bits();
            k += 1;
        }
        d += 1;
    }
    r
}

/// [`sobol_reversed`] of a 32-bit index by one masked XOR per index bit: no branch and no table
/// lookup, so that a loop of them over lanes vectorizes. The same values.
#[inline(always)]
pub fn sobol_reversed_32(index: u32, dim: usize) -> u32 {
    match dim {
        0 => sobol_reversed_32_dim0(index),
        1 => sobol_reversed_32_dim1(index),
        _ => sobol_reversed_32_in(index, directions_reversed(dim)),
    }
}

/// [`sobol_reversed_32`] of dimension 0, van der Corput's sequence: its generator matrix is the
/// identity, so the reversed fraction is the index itself.
#[inline(always)]
pub fn sobol_reversed_32_dim0(index: u32) -> u32 {
    index
}

/// [`sobol_reversed_32`] of dimension 1 in five shift-and-XOR steps instead of 32. Its generator
/// matrix is Pascal's triangle mod 2: by Lucas' theorem C(k, j) is odd exactly when the bits of
/// j are a subset of those of k, so bit j of the result is the parity of the set bits k of the
/// index with k ⊇ j, a superset sum over the five bits of the bit position j (one step per bit
/// b: every position without b takes in the position with it, 2^b above).
#[inline(always)]
pub fn sobol_reversed_32_dim1(index: u32) -> u32 {
    let mut y = index;
    y ^= (y >> 1) & 0x5555_5555;
    y ^= (y >> 2) & 0x3333_3333;
    y ^= (y >> 4) & 0x0F0F_0F0F;
    y ^= (y >> 8) & 0x00FF_00FF;
    y ^= (y >> 16) & 0x0000_FFFF;
    y
}

/// The bit-reversed direction numbers of Sobol dimension `dim`: a lane loop over a dimension
/// known only at run time looks them up once, outside the loop (a lookup inside keeps its
/// bounds check there, and the loop scalar).
#[inline(always)]
pub fn directions_reversed(dim: usize) -> &'static [u32; 32] {
    &REVERSED_DIRECTIONS[dim]
}

/// [`sobol_reversed_32`] with the dimension's [`directions_reversed`].
#[inline(always)]
pub fn sobol_reversed_32_in(index: u32, v: &[u32; 32]) -> u32 {
    let mut x = 0;
    for (k, vk) in v.iter().enumerate() {
        x ^= 0u32.wrapping_sub((index >> k) & 1) & vk;
    }
    x
}

/// [`sobol`] with the fraction's bits reversed (bit 0 holds 2^-1): the form
/// [`owen_scramble_reversed`] takes.
#[inline(always)]
pub fn sobol_reversed(index: u64, dim: usize) -> u32 {
    let t = &REVERSED_TABLES[dim];
    let mut x = 0;
    let mut i = index;
    let mut b = 0;
    while i != 0 {
        x ^= t[b][(i & 0xFF) as usize];
        i >>= 8;
        b += 1;
    }
    x
}

/// Owen's nested uniform scramble of the 32-bit fraction `x`, keyed by `seed` (Burley 2020 with
/// Vegdahl's hash): a bijection of [0, 2^32) that maps every aligned block of 2^m values onto an
/// aligned block of 2^m values.
#[inline(always)]
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    owen_scramble_reversed(x.reverse_bits(), seed)
}

/// [`owen_scramble`] of the fraction whose bit-reversal is `reversed`; the result is in the
/// usual bit order. The hash flips each bit of the reversed value by a function of the bits
/// below it only, that is each digit of the fraction by the digits above it.
#[inline(always)]
pub fn owen_scramble_reversed(reversed: u32, seed: u32) -> u32 {
    laine_karras_32(reversed, seed, seed >> 16).reverse_bits()
}

/// Vegdahl's 32-bit Laine–Karras hash of `v`, keyed by an addend and a multiplier (made odd): each
/// bit of the result is that bit of `v` flipped by a function of the bits below it only.
#[inline(always)]
fn laine_karras_32(mut v: u32, add: u32, mul: u32) -> u32 {
    v ^= v.wrapping_mul(0x3D20_ADEA);
    v = v.wrapping_add(add);
    v = v.wrapping_mul(mul | 1);
    v ^= v.wrapping_mul(0x0552_6C56);
    v ^= v.wrapping_mul(0x53A2_2864);
    v
}

/// The same nested scramble on a 64-bit index, keyed by `seed`: a bijection in which bit k of the
/// result is bit k of `index` flipped by a function of the bits above k (and the seed). Indices
/// below 2^m therefore land, in some order, in one aligned block of 2^m; masking the result to
/// its low m bits (as the samplers do) makes that block the first.
#[inline(always)]
pub fn scramble_index(index: u64, seed: u64) -> u64 {
    let mut v = index.reverse_bits();
    v ^= v.wrapping_mul(0x3D20_ADEA_1A6C_E4C2);
    v = v.wrapping_add(seed);
    v = v.wrapping_mul((seed >> 32) | 1);
    v ^= v.wrapping_mul(0x0552_6C56_9E6B_4B3A);
    v ^= v.wrapping_mul(0x53A2_2864_D2B6_3F5E);
    v.reverse_bits()
}

/// [`scramble_index`] for indices and masks of at most 32 bits, in 32-bit arithmetic (the
/// same hash on a 32-bit reversal; the seed's two halves add and multiply): indices below
/// 2^m, m ≤ 32, land in one aligned block of 2^m.
#[inline(always)]
pub fn scramble_index_32(index: u32, seed: u64) -> u32 {
    laine_karras_32(index.reverse_bits(), seed as u32, (seed >> 32) as u32).reverse_bits()
}

/// A 32-bit fraction as an f32 in [0, 1): its top 24 bits, so the result never rounds to 1.
#[inline(always)]
pub fn to_unit_f32(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed forms of dimensions 0 and 1 are the direction-number loop, on every single
    /// bit (which fixes a linear map over GF(2)) and on pseudo-random indices.
    #[test]
    fn closed_forms_of_dimensions_0_and_1_are_the_direction_numbers() {
        let mut x = 0x9E37_79B9u32;
        let indices = (0..32).map(|b| 1u32 << b).chain((0..4096).map(|_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            x
        }));
        for i in indices {
            assert_eq!(
                sobol_reversed_32_dim0(i),
                sobol_reversed_32_in(i, directions_reversed(0))
            );
            assert_eq!(
                sobol_reversed_32_dim1(i),
                sobol_reversed_32_in(i, directions_reversed(1))
            );
            assert_eq!(sobol_reversed_32(i, 1), sobol_reversed(u64::from(i), 1));
        }
    }

    /// Whether the points (x_i, y_i), i in `indices`, put exactly `2^t` points in every
    /// elementary interval [a 2^-p, (a+1) 2^-p) × [b 2^-q, (b+1) 2^-q) with p + q = m − t, for
    /// 2^m points: the definition of a (t, m, 2)-net in base 2.
    fn is_net(points: &[(u32, u32)], t: u32) -> bool {
        let m = points.len().trailing_zeros();
        assert_eq!(points.len(), 1 << m);
        for p in 0..=(m - t) {
            let q = m - t - p;
            let mut counts = vec![0u32; 1 << (m - t)];
            for &(x, y) in points {
                let cx = if p == 0 { 0 } else { (x >> (32 - p)) as usize };
                let cy = if q == 0 { 0 } else { (y >> (32 - q)) as usize };
                counts[(cx << q) | cy] += 1;
            }
            if counts.iter().any(|&c| c != 1 << t) {
                return false;
            }
        }
        true
    }

    /// The smallest t for which the block is a (t, m, 2)-net.
    fn t_value(points: &[(u32, u32)]) -> u32 {
        (0..).find(|&t| is_net(points, t)).unwrap()
    }

    #[test]
    fn first_points_match_the_definition() {
        // Index 1 picks v_1 = 1/2 in every dimension; index 2 picks v_2 = m_2 / 4.
        for d in 0..SOBOL_DIMENSIONS {
            assert_eq!(sobol(0, d), 0);
            assert_eq!(sobol(1, d), 1 << 31);
        }
        assert_eq!(sobol(2, 0), 1 << 30);
        for d in 1..SOBOL_DIMENSIONS {
            assert_eq!(sobol(2, d), 3 << 30);
        }
        // The byte tables agree with the bit-by-bit definition.
        let v = direction_numbers();
        for i in [3u64, 77, 0xFFFF, 0x1234_5678_9ABC, u64::MAX] {
            for (d, vd) in v.iter().enumerate() {
                let direct = (0..64)
                    .filter(|k| (i >> k) & 1 == 1)
                    .fold(0, |x, k| x ^ vd[k]);
                assert_eq!(sobol(i, d), direct, "index {i} dim {d}");
            }
        }
    }

    #[test]
    fn each_dimension_is_a_0_1_sequence() {
        for d in 0..SOBOL_DIMENSIONS {
            for m in 1..=12u32 {
                for block in 0..3u64 {
                    let mut seen = vec![false; 1 << m];
                    for i in 0..(1u64 << m) {
                        let x = sobol((block << m) + i, d);
                        let cell = (x >> (32 - m)) as usize;
                        assert!(!seen[cell], "dim {d}, m {m}: two points in cell {cell}");
                        seen[cell] = true;
                    }
                }
            }
        }
    }

    #[test]
    fn dimensions_0_and_1_form_a_0_2_sequence_and_the_other_pairs_small_t() {
        for m in 1..=12u32 {
            for block in [0u64, 1, 5] {
                let idx = (block << m)..((block + 1) << m);
                let pair = |a: usize, b: usize| -> Vec<(u32, u32)> {
                    idx.clone().map(|i| (sobol(i, a), sobol(i, b))).collect()
                };
                assert_eq!(t_value(&pair(0, 1)), 0, "m {m}");
                // The other pairs are (t, m, 2)-nets with t ≤ 2 for m ≤ 12 (t ≤ 1 for 0–2 and
                // 1–2), which is why 2D requests use dimensions 0–1 of a set.
                for (a, b, t_max) in [(0, 2, 1), (0, 3, 2), (1, 2, 1), (1, 3, 2), (2, 3, 2)] {
                    let t = t_value(&pair(a, b));
                    assert!(t <= t_max, "dims {a},{b}, m {m}: t = {t}");
                }
            }
        }
    }

    #[test]
    fn owen_scrambling_keeps_nets_and_is_a_bijection() {
        for seed in [0u32, 1, 0xDEAD_BEEF] {
            for m in [4u32, 8, 10] {
                let pts: Vec<(u32, u32)> = (0..(1u64 << m))
                    .map(|i| {
                        (
                            owen_scramble(sobol(i, 0), seed),
                            owen_scramble(sobol(i, 1), seed ^ 0x9E37_79B9),
                        )
                    })
                    .collect();
                assert!(is_net(&pts, 0), "seed {seed} m {m}");
            }
        }
        // Bijective on 16-bit prefixes: the top 16 bits of 2^16 distinct aligned values stay
        // distinct.
        let mut seen = vec![false; 1 << 16];
        for x in 0..(1u32 << 16) {
            let y = owen_scramble(x << 16, 12345) >> 16;
            assert!(!seen[y as usize]);
            seen[y as usize] = true;
        }
    }

    #[test]
    fn scrambled_index_maps_prefixes_to_aligned_blocks() {
        for seed in [0u64, 7, 0x0123_4567_89AB_CDEF] {
            for m in [0u32, 1, 5, 9] {
                let mut seen = vec![false; 1 << m];
                let block = scramble_index(0, seed) >> m;
                for i in 0..(1u64 << m) {
                    let j = scramble_index(i, seed);
                    assert_eq!(j >> m, block, "seed {seed} m {m}");
                    let low = (j & ((1 << m) - 1)) as usize;
                    assert!(!seen[low]);
                    seen[low] = true;
                }
            }
        }
    }

    #[test]
    fn scrambled_32_bit_index_maps_prefixes_to_aligned_blocks() {
        for seed in [0u64, 7, 0x0123_4567_89AB_CDEF] {
            for m in [0u32, 1, 5, 9, 12] {
                let mut seen = vec![false; 1 << m];
                let block = u64::from(scramble_index_32(0, seed)) >> m;
                for i in 0..(1u32 << m) {
                    let j = u64::from(scramble_index_32(i, seed));
                    assert_eq!(j >> m, block, "seed {seed} m {m}");
                    let low = (j & ((1 << m) - 1)) as usize;
                    assert!(!seen[low]);
                    seen[low] = true;
                }
            }
        }
    }

    #[test]
    fn the_bitwise_32_bit_form_agrees_with_the_tables() {
        for d in 0..SOBOL_DIMENSIONS {
            for i in [
                0u32,
                1,
                2,
                3,
                77,
                0xFFFF,
                0x0012_3456,
                0x8000_0001,
                u32::MAX,
            ] {
                assert_eq!(sobol_reversed_32(i, d), sobol_reversed(u64::from(i), d));
            }
        }
    }

    #[test]
    fn reversed_forms_agree_with_the_plain_ones() {
        for d in 0..SOBOL_DIMENSIONS {
            for i in [0u64, 1, 2, 3, 77, 0xFFFF, 0x1234_5678_9ABC, u64::MAX] {
                let x = sobol(i, d);
                assert_eq!(sobol_reversed(i, d), x.reverse_bits());
                for seed in [0u32, 9, 0xDEAD_BEEF] {
                    assert_eq!(
                        owen_scramble_reversed(x.reverse_bits(), seed),
                        owen_scramble(x, seed)
                    );
                }
            }
        }
    }

    #[test]
    fn scrambled_points_are_uniform_over_seeds() {
        // Owen scrambling makes every single point uniform: the first point (index 0, always 0
        // before scrambling) over many seeds, binned, must be flat.
        use crate::sampling::chi2::{chi2_test, SIGNIFICANCE};
        const SEEDS: u32 = 64_000;
        const BINS: usize = 64;
        let mut counts = vec![0u64; BINS];
        for s in 0..SEEDS {
            let seed = crate::sampling::splitmix64(u64::from(s)) as u32;
            counts[(to_unit_f32(owen_scramble(0, seed)) * BINS as f32) as usize] += 1;
        }
        let expected = vec![f64::from(SEEDS) / BINS as f64; BINS];
        let r = chi2_test(&counts, &expected);
        assert!(r.p_value > SIGNIFICANCE, "{r:?}");
    }

    #[test]
    fn unit_float_is_below_one() {
        assert!(to_unit_f32(u32::MAX) < 1.0);
        assert_eq!(to_unit_f32(1 << 31), 0.5);
    }
}
