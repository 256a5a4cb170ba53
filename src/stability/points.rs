//! Large spherical Fibonacci sets: are the points distinct, and how close do the closest two
//! come? Directions are made exactly as the estimator makes them ([`fibonacci_point`], then the
//! uniform hemisphere warp, all in f32); distances are chords computed in f64.
//!
//! The closest pairs are found with a spatial hash in O(N): cubes of edge `cell` hashed into a
//! table of 2^k buckets (k with 2^k ≥ N), filled by a counting sort; each point looks at the 27
//! cubes around it, so every pair closer than `cell` is seen (a hash collision only adds
//! candidates). The reference spacing is √(2π/N), the edge of a square of the set's per-point
//! solid angle 2π/N; a hexagonal packing of that area would have spacing 1.075 √(2π/N).

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::sampling::{fibonacci_point, sample_uniform_hemisphere, ONE_MINUS_EPSILON};

/// The query cube edge in units of √(2π/N): larger than every nearest-neighbour distance of the
/// sets we measure (the worst point's nearest neighbour is at about 0.9), so every point finds its
/// nearest neighbour.
pub const CELL_IN_IDEAL_SPACINGS: f64 = 1.5;

/// √(2π/N): the spacing of N points of equal solid angle on the hemisphere.
pub fn ideal_spacing(n: u32) -> f64 {
    (std::f64::consts::TAU / f64::from(n)).sqrt()
}

/// The renderer's Fibonacci directions (f64 azimuth, rounded once).
pub fn fibonacci_directions(n: u32) -> Vec<Vec3> {
    (0..n)
        .into_par_iter()
        .map(|i| sample_uniform_hemisphere(fibonacci_point(i, n, 0.0)))
        .collect()
}

/// The point of [`fibonacci_point`] with the azimuth frac(i/Φ) computed naively in f32: i/Φ has
/// fewer and fewer fractional bits as i grows (none at all above 2^24), so azimuths collapse.
pub fn fibonacci_point_f32(i: u32, n: u32) -> Vec2 {
    let x = (1.0 - (2.0 * f64::from(i) + 1.0) / (2.0 * f64::from(n))) as f32;
    let y = i as f32 * (0.618_033_988_749_894_8_f64 as f32);
    Vec2::new(
        x.min(ONE_MINUS_EPSILON),
        (y - y.floor()).min(ONE_MINUS_EPSILON),
    )
}

/// Distinct values among `keys` (sorts a copy).
pub fn distinct<T: Ord + Copy + Send>(keys: impl IntoParallelIterator<Item = T>) -> usize {
    let mut v: Vec<T> = keys.into_par_iter().collect();
    v.par_sort_unstable();
    v.dedup();
    v.len()
}

/// Nearest-neighbour statistics of a point set.
#[derive(Clone, Copy, Debug, Default)]
pub struct Spacing {
    /// Smallest chord between two points (f64). `f64::INFINITY` if no pair is closer than the
    /// query cell.
    pub min: f64,
    /// Mean nearest-neighbour chord over the points that found one within the cell.
    pub mean_nn: f64,
    /// Points with no neighbour closer than the cell edge.
    pub isolated: usize,
    /// Pairs of points at distance exactly 0.
    pub coincident_pairs: usize,
}

fn cell_of(p: Vec3, inv_cell: f64) -> [i64; 3] {
    let q = p.as_dvec3() * inv_cell;
    [q.x.floor() as i64, q.y.floor() as i64, q.z.floor() as i64]
}

fn hash_cell(c: [i64; 3], mask: u64) -> usize {
    // Three large odd multipliers (Teschner et al. 2003 use primes): any mixing works, since a
    // collision only adds candidates.
    let h = (c[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (c[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (c[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    ((h ^ (h >> 29)) & mask) as usize
}

/// Nearest-neighbour chords of `points`, using query cubes of edge `cell`.
pub fn spacing(points: &[Vec3], cell: f64) -> Spacing {
    let n = points.len();
    let buckets = n.next_power_of_two().max(2);
    let mask = (buckets - 1) as u64;
    let inv_cell = 1.0 / cell;
    let bucket_of: Vec<usize> = points
        .par_iter()
        .map(|&p| hash_cell(cell_of(p, inv_cell), mask))
        .collect();
    // Counting sort of point indices by bucket.
    let mut start = vec![0u32; buckets + 1];
    for &b in &bucket_of {
        start[b + 1] += 1;
    }
    for i in 0..buckets {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut order = vec![0u32; n];
    for (i, &b) in bucket_of.iter().enumerate() {
        order[fill[b] as usize] = i as u32;
        fill[b] += 1;
    }
    drop(bucket_of);
    let (min, sum, found, zeros) = (0..n)
        .into_par_iter()
        .map(|i| {
            let p = points[i].as_dvec3();
            let c = cell_of(points[i], inv_cell);
            let mut best = f64::INFINITY;
            let mut zeros = 0usize;
            // The 27 neighbouring cubes' buckets, each once (two cubes may share a bucket).
            let mut around = [0usize; 27];
            for (k, b) in around.iter_mut().enumerate() {
                let d = [k as i64 / 9 - 1, (k as i64 / 3) % 3 - 1, k as i64 % 3 - 1];
                *b = hash_cell([c[0] + d[0], c[1] + d[1], c[2] + d[2]], mask);
            }
            around.sort_unstable();
            let mut prev = usize::MAX;
            for &b in &around {
                if b == prev {
                    continue;
                }
                prev = b;
                for &j in &order[start[b] as usize..start[b + 1] as usize] {
                    if j as usize == i {
                        continue;
                    }
                    let d = (points[j as usize].as_dvec3() - p).length();
                    if d == 0.0 {
                        zeros += 1;
                    }
                    best = best.min(d);
                }
            }
            let found = best < cell;
            (best, if found { best } else { 0.0 }, found as usize, zeros)
        })
        .reduce(
            || (f64::INFINITY, 0.0, 0usize, 0usize),
            |a, b| (a.0.min(b.0), a.1 + b.1, a.2 + b.2, a.3 + b.3),
        );
    Spacing {
        min: if min < cell { min } else { f64::INFINITY },
        mean_nn: if found > 0 {
            sum / found as f64
        } else {
            f64::NAN
        },
        isolated: n - found,
        coincident_pairs: zeros / 2,
    }
}

/// One row of the point-set table.
#[derive(Clone, Copy, Debug)]
pub struct FibonacciReport {
    pub n: u32,
    /// Distinct (u.x, u.y) bit patterns of the point set in [0, 1)².
    pub distinct_points: usize,
    /// Distinct f32 directions after the warp.
    pub distinct_directions: usize,
    /// Distinct azimuths frac(i/Φ) as the renderer computes them (f64, rounded once).
    pub distinct_azimuths: usize,
    /// Distinct azimuths computed naively in f32.
    pub distinct_azimuths_f32: usize,
    pub ideal: f64,
    pub spacing: Spacing,
}

/// Measures the n-point set.
pub fn measure_fibonacci(n: u32) -> FibonacciReport {
    let bits = |u: Vec2| (u64::from(u.x.to_bits()) << 32) | u64::from(u.y.to_bits());
    let pts: Vec<Vec2> = (0..n)
        .into_par_iter()
        .map(|i| fibonacci_point(i, n, 0.0))
        .collect();
    let distinct_points = distinct(pts.par_iter().map(|&u| bits(u)));
    let distinct_azimuths = distinct(pts.par_iter().map(|u| u.y.to_bits()));
    drop(pts);
    let distinct_azimuths_f32 = distinct(
        (0..n)
            .into_par_iter()
            .map(|i| fibonacci_point_f32(i, n).y.to_bits()),
    );
    let dirs = fibonacci_directions(n);
    let distinct_directions = distinct(
        dirs.par_iter()
            .map(|d| (d.x.to_bits(), d.y.to_bits(), d.z.to_bits())),
    );
    let ideal = ideal_spacing(n);
    let spacing = spacing(&dirs, CELL_IN_IDEAL_SPACINGS * ideal);
    FibonacciReport {
        n,
        distinct_points,
        distinct_directions,
        distinct_azimuths,
        distinct_azimuths_f32,
        ideal,
        spacing,
    }
}
