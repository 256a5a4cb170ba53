//! Sample accumulation: [`Film`] and its lock-free private [`FilmTile`]s.
//!
//! Each pixel keeps the sum of its samples' radiance in f64 and the number of samples taken;
//! the pixel's estimate is `sum / count`. f64 sums keep thousands of samples per pixel from
//! losing the low bits of small contributions to a large running total.
//!
//! # Rejected samples
//! A sample with a NaN, infinite or negative component is not added to the sum, but it is still
//! counted in the pixel's sample count, and in [`Film::rejected`]. The pixel mean is a Monte
//! Carlo estimator `1/N Σ f(X_i)/p(X_i)` over the N samples *taken*; dropping a bad sample from
//! the count too would silently change N to the number of *good* samples and so re-weight the
//! others, biasing the estimate towards whatever the good samples have in common (rejections
//! tend to cluster near singularities). Counting it as a zero keeps the normalization 1/N: the
//! bias is exactly the rejected samples' missing contribution, towards black, and it is visible
//! in the rejection count instead of hidden.

use glam::{DVec3, Vec3};

use super::image::pixel_count;
use super::variance::{channel_sum, relative_standard_error, ErrorModel};
use super::{FilmError, Image};

/// Accumulated radiance: per-pixel f64 RGB sums and sample counts, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    width: u32,
    height: u32,
    sums: Vec<DVec3>,
    counts: Vec<u64>,
    /// What the per-pixel error estimate needs ([`ErrorModel::stride`] values per pixel).
    model: ErrorModel,
    moments: Vec<f64>,
    rejected: u64,
    out_of_bounds: u64,
}

/// A private accumulation buffer for the rectangle `[x0, x1) × [y0, y1)` of a film.
///
/// Made by [`Film::tile`] (or [`Film::tiles`]); filled by one worker with
/// [`FilmTile::add_sample`] in *film* coordinates; given back with [`Film::merge_tile`].
#[derive(Debug, Clone, PartialEq)]
pub struct FilmTile {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
    sums: Vec<DVec3>,
    counts: Vec<u64>,
    model: ErrorModel,
    moments: Vec<f64>,
    rejected: u64,
    out_of_bounds: u64,
}

/// True when a sample may be added: every component finite and not negative.
fn is_valid_sample(l: Vec3) -> bool {
    l.is_finite() && l.min_element() >= 0.0
}

/// The buffers one sample goes to: sums, counts and error statistics of a film or tile.
struct Buffers<'a> {
    sums: &'a mut [DVec3],
    counts: &'a mut [u64],
    model: ErrorModel,
    moments: &'a mut [f64],
}

impl Buffers<'_> {
    /// Adds `l` (of error batch `batch`) to pixel `i`, or only counts it if invalid (a zero for
    /// the error statistics too). Returns whether it was rejected.
    #[inline(always)]
    fn accumulate(&mut self, i: usize, l: Vec3, batch: u32) -> bool {
        self.counts[i] += 1;
        if is_valid_sample(l) {
            let d = l.as_dvec3();
            self.sums[i] += d;
            let y = channel_sum(d.x, d.y, d.z);
            self.model.accumulate_pixel(self.moments, i, y, batch);
            false
        } else {
            true
        }
    }
}

/// Per-pixel relative standard errors of films: see [`Film::relative_errors`].
fn relative_errors(
    model: ErrorModel,
    sums: &[DVec3],
    counts: &[u64],
    moments: &[f64],
) -> Vec<Option<f64>> {
    let k = model.stride();
    sums.iter()
        .zip(counts)
        .zip(moments.chunks_exact(k))
        .map(|((s, &c), m)| {
            let sum_c = channel_sum(s.x, s.y, s.z);
            // Y = c/3: its mean and the variance of its mean.
            let var = model.variance_of_mean(m, sum_c, c)? / 9.0;
            Some(relative_standard_error(sum_c / 3.0 / c as f64, var))
        })
        .collect()
}

impl Film {
    /// An empty film of `width × height` pixels whose samples are i.i.d. (see [`ErrorModel`]).
    pub fn new(width: u32, height: u32) -> Film {
        Film::with_model(width, height, ErrorModel::Iid)
    }

    /// An empty film keeping the statistics of error model `model`.
    pub fn with_model(width: u32, height: u32, model: ErrorModel) -> Film {
        let n = pixel_count(width, height);
        Film {
            width,
            height,
            sums: vec![DVec3::ZERO; n],
            counts: vec![0; n],
            model,
            moments: vec![0.0; n * model.stride()],
            rejected: 0,
            out_of_bounds: 0,
        }
    }

    /// Empties the film for the next render of `width × height` pixels under `model`, as
    /// [`Film::with_model`] would make it, but in the buffers it already has: a run of views of
    /// one size allocates (and page-faults) its film once.
    pub fn reset(&mut self, width: u32, height: u32, model: ErrorModel) {
        let n = pixel_count(width, height);
        (self.width, self.height, self.model) = (width, height, model);
        // clear + resize writes every element, so no value of the previous render survives.
        self.sums.clear();
        self.sums.resize(n, DVec3::ZERO);
        self.counts.clear();
        self.counts.resize(n, 0);
        self.moments.clear();
        self.moments.resize(n * model.stride(), 0.0);
        (self.rejected, self.out_of_bounds) = (0, 0);
    }

    /// A film from raw buffers (e.g. read back from a split render); sizes must match. Without
    /// error statistics: the film's model is one batch, which gives no error estimate.
    pub fn from_raw(
        width: u32,
        height: u32,
        sums: Vec<DVec3>,
        counts: Vec<u64>,
    ) -> Result<Film, FilmError> {
        let n = sums.len();
        Film::from_raw_with_moments(
            width,
            height,
            sums,
            counts,
            ErrorModel::Batches(1),
            vec![0.0; n],
        )
    }

    /// [`Film::from_raw`] with the error statistics of `model` ([`ErrorModel::stride`] values
    /// per pixel).
    pub fn from_raw_with_moments(
        width: u32,
        height: u32,
        sums: Vec<DVec3>,
        counts: Vec<u64>,
        model: ErrorModel,
        moments: Vec<f64>,
    ) -> Result<Film, FilmError> {
        let expected = u64::from(width) * u64::from(height);
        if moments.len() as u64 != expected * model.stride() as u64 {
            return Err(FilmError::DataLength {
                width,
                height,
                expected,
                len: moments.len() / model.stride(),
            });
        }
        for len in [sums.len(), counts.len()] {
            if len as u64 != expected {
                return Err(FilmError::DataLength {
                    width,
                    height,
                    expected,
                    len,
                });
            }
        }
        Ok(Film {
            width,
            height,
            sums,
            counts,
            model,
            moments,
            rejected: 0,
            out_of_bounds: 0,
        })
    }

    /// The error model whose statistics the film keeps.
    pub fn model(&self) -> ErrorModel {
        self.model
    }

    /// The per-pixel error statistics, [`ErrorModel::stride`] values per pixel, row-major.
    pub fn moments(&self) -> &[f64] {
        &self.moments
    }

    /// Each pixel's estimated relative standard error of its gray value (see
    /// [`super::variance`]), `None` where there is no estimate.
    pub fn relative_errors(&self) -> Vec<Option<f64>> {
        relative_errors(self.model, &self.sums, &self.counts, &self.moments)
    }

    /// Each pixel's mean gray value Y = (r + g + b)/3 (`None` without samples) and the estimated
    /// variance of that mean (`None` without an estimate, see [`super::variance`]).
    pub fn gray_and_variances(&self) -> (Vec<Option<f64>>, Vec<Option<f64>>) {
        let k = self.model.stride();
        self.sums
            .iter()
            .zip(&self.counts)
            .zip(self.moments.chunks_exact(k))
            .map(|((s, &c), m)| {
                let sum_c = channel_sum(s.x, s.y, s.z);
                let gray = (c > 0).then(|| sum_c / 3.0 / c as f64);
                // Y = c/3: the variance of its mean.
                (
                    gray,
                    self.model.variance_of_mean(m, sum_c, c).map(|v| v / 9.0),
                )
            })
            .unzip()
    }

    /// The estimated relMSE of the gray value over `window` ([`super::variance::image_rel_mse`]),
    /// each pixel's estimated variance multiplied by `factors[i]` where given; `None` without
    /// estimates.
    pub fn estimated_rel_mse(&self, window: [u32; 4], factors: Option<&[f64]>) -> Option<f64> {
        let (gray, var) = self.gray_and_variances();
        super::variance::image_rel_mse(self.width, window, &gray, &var, factors)
    }

    fn buffers(&mut self) -> Buffers<'_> {
        Buffers {
            sums: &mut self.sums,
            counts: &mut self.counts,
            model: self.model,
            moments: &mut self.moments,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Per-pixel radiance sums, row-major, top row first.
    pub fn sums(&self) -> &[DVec3] {
        &self.sums
    }

    /// Per-pixel sample counts (rejected samples included), row-major, top row first.
    pub fn counts(&self) -> &[u64] {
        &self.counts
    }

    /// Sum and count of pixel `(x, y)`, or `None` outside the film.
    pub fn pixel(&self, x: u32, y: u32) -> Option<(DVec3, u64)> {
        let i = self.index(x, y)?;
        Some((self.sums[i], self.counts[i]))
    }

    /// Samples rejected for a NaN, infinite or negative component (see the module doc).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Samples dropped because their pixel lies outside the film (or outside their tile).
    pub fn out_of_bounds(&self) -> u64 {
        self.out_of_bounds
    }

    /// Total samples counted over all pixels (rejected ones included).
    pub fn total_samples(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// Adds radiance sample `l` to pixel `(x, y)`.
    ///
    /// A sample with a NaN, infinite or negative component is rejected: it adds nothing to the
    /// sum but still counts towards the pixel's sample count (see the module doc for why), and
    /// [`Film::rejected`] is incremented. A sample outside the film is dropped and counted in
    /// [`Film::out_of_bounds`].
    pub fn add_sample(&mut self, x: u32, y: u32, l: Vec3) {
        self.add_sample_in_batch(x, y, l, 0);
    }

    /// [`Film::add_sample`] for a sample of error batch `batch`.
    pub fn add_sample_in_batch(&mut self, x: u32, y: u32, l: Vec3, batch: u32) {
        match self.index(x, y) {
            Some(i) => {
                if self.buffers().accumulate(i, l, batch) {
                    self.rejected += 1;
                }
            }
            None => self.out_of_bounds += 1,
        }
    }

    /// An empty tile for the pixels `[x0, x1) × [y0, y1)`, clipped to the film (possibly empty).
    pub fn tile(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> FilmTile {
        let x1 = x1.min(self.width);
        let y1 = y1.min(self.height);
        let x0 = x0.min(x1);
        let y0 = y0.min(y1);
        let n = pixel_count(x1 - x0, y1 - y0);
        FilmTile {
            x0,
            y0,
            x1,
            y1,
            sums: vec![DVec3::ZERO; n],
            counts: vec![0; n],
            model: self.model,
            moments: vec![0.0; n * self.model.stride()],
            rejected: 0,
            out_of_bounds: 0,
        }
    }

    /// Empty tiles of at most `size × size` pixels that cover the film exactly once, row by row.
    /// A `size` of 0 is treated as 1.
    pub fn tiles(&self, size: u32) -> Vec<FilmTile> {
        let size = size.max(1);
        let mut tiles = Vec::new();
        for y0 in (0..self.height).step_by(size as usize) {
            for x0 in (0..self.width).step_by(size as usize) {
                tiles.push(self.tile(x0, y0, x0.saturating_add(size), y0.saturating_add(size)));
            }
        }
        tiles
    }

    /// Adds a tile's sums, counts and rejection counts into the film.
    ///
    /// Merging adds (it never overwrites), so tiles may overlap or be merged in any order.
    /// Pixels of a tile that fall outside this film (a tile made from a larger film) are dropped
    /// and their samples counted in [`Film::out_of_bounds`].
    pub fn merge_tile(&mut self, tile: FilmTile) {
        self.rejected += tile.rejected;
        self.out_of_bounds += tile.out_of_bounds;
        let tile_width = (tile.x1 - tile.x0) as usize;
        let k = self.model.stride();
        debug_assert_eq!(tile.model, self.model);
        for (j, (sum, count)) in tile.sums.iter().zip(&tile.counts).enumerate() {
            let x = tile.x0 + (j % tile_width) as u32;
            let y = tile.y0 + (j / tile_width) as u32;
            match self.index(x, y) {
                Some(i) => {
                    self.sums[i] += *sum;
                    self.counts[i] += count;
                    for (m, t) in self.moments[i * k..(i + 1) * k]
                        .iter_mut()
                        .zip(&tile.moments[j * k..(j + 1) * k])
                    {
                        *m += t;
                    }
                }
                None => self.out_of_bounds += count,
            }
        }
    }

    /// Adds another film's sums and counts (and its rejection counts) to this one, e.g. to merge
    /// renders split by sample range. Fails, changing nothing, if the sizes differ.
    pub fn add_film(&mut self, other: &Film) -> Result<(), FilmError> {
        if (self.width, self.height) != (other.width, other.height) {
            return Err(FilmError::SizeMismatch {
                a_width: self.width,
                a_height: self.height,
                b_width: other.width,
                b_height: other.height,
            });
        }
        for (s, o) in self.sums.iter_mut().zip(&other.sums) {
            *s += *o;
        }
        for (c, o) in self.counts.iter_mut().zip(&other.counts) {
            *c += o;
        }
        if self.model == other.model {
            for (m, o) in self.moments.iter_mut().zip(&other.moments) {
                *m += o;
            }
        } else {
            // Statistics of different models cannot be combined: keep none.
            self.model = ErrorModel::Batches(1);
            self.moments = vec![0.0; self.sums.len()];
        }
        self.rejected += other.rejected;
        self.out_of_bounds += other.out_of_bounds;
        Ok(())
    }

    /// The per-pixel mean `sum / count` as a linear image; pixels without samples are black.
    pub fn to_image(&self) -> Image {
        let data = self
            .sums
            .iter()
            .zip(&self.counts)
            .map(|(s, &c)| {
                if c == 0 {
                    Vec3::ZERO
                } else {
                    (*s / c as f64).as_vec3()
                }
            })
            .collect();
        Image {
            width: self.width,
            height: self.height,
            data,
        }
    }

    fn index(&self, x: u32, y: u32) -> Option<usize> {
        (x < self.width && y < self.height).then(|| y as usize * self.width as usize + x as usize)
    }
}

impl FilmTile {
    /// The tile's pixel rectangle `(x0, y0, x1, y1)`, half-open, in film coordinates.
    pub fn bounds(&self) -> (u32, u32, u32, u32) {
        (self.x0, self.y0, self.x1, self.y1)
    }

    /// True when the tile covers no pixel.
    pub fn is_empty(&self) -> bool {
        self.sums.is_empty()
    }

    /// Samples this tile rejected (see [`Film::add_sample`]).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Adds sample `l` to pixel `(x, y)` given in *film* coordinates, with the same rejection rule
    /// as [`Film::add_sample`]; a pixel outside the tile is dropped and counted as out of bounds.
    pub fn add_sample(&mut self, x: u32, y: u32, l: Vec3) {
        self.add_sample_in_batch(x, y, l, 0);
    }

    /// [`FilmTile::add_sample`] for a sample of error batch `batch`.
    #[inline(always)]
    pub fn add_sample_in_batch(&mut self, x: u32, y: u32, l: Vec3, batch: u32) {
        let inside = (self.x0..self.x1).contains(&x) && (self.y0..self.y1).contains(&y);
        if !inside {
            self.out_of_bounds += 1;
            return;
        }
        let i = (y - self.y0) as usize * (self.x1 - self.x0) as usize + (x - self.x0) as usize;
        let mut b = Buffers {
            sums: &mut self.sums,
            counts: &mut self.counts,
            model: self.model,
            moments: &mut self.moments,
        };
        if b.accumulate(i, l, batch) {
            self.rejected += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_is_sum_over_count_and_empty_pixels_are_black() {
        let mut film = Film::new(2, 2);
        film.add_sample(0, 0, Vec3::new(1.0, 2.0, 3.0));
        film.add_sample(0, 0, Vec3::new(3.0, 2.0, 1.0));
        film.add_sample(1, 1, Vec3::splat(0.5));
        let im = film.to_image();
        assert_eq!(im.get(0, 0), Vec3::splat(2.0));
        assert_eq!(im.get(1, 1), Vec3::splat(0.5));
        assert_eq!(im.get(1, 0), Vec3::ZERO);
        assert_eq!(film.counts(), &[2, 0, 0, 1]);
        assert_eq!(film.total_samples(), 3);
    }

    #[test]
    fn reset_empties_the_film_in_its_own_buffers() {
        let model = ErrorModel::Batches(4);
        let mut film = Film::with_model(8, 4, model);
        film.add_sample_in_batch(1, 2, Vec3::new(1.0, 2.0, 3.0), 3);
        film.add_sample(0, 0, Vec3::new(f32::NAN, 0.0, 0.0));
        film.add_sample(99, 0, Vec3::ONE);
        let sums = film.sums().as_ptr();
        film.reset(4, 8, model);
        assert_eq!(film, Film::with_model(4, 8, model));
        assert_eq!(film.sums().as_ptr(), sums, "the same allocation");
        film.reset(2, 3, ErrorModel::Iid);
        assert_eq!(film, Film::with_model(2, 3, ErrorModel::Iid));
    }

    #[test]
    fn bad_samples_are_rejected_but_counted() {
        let mut film = Film::new(1, 1);
        film.add_sample(0, 0, Vec3::splat(4.0));
        for bad in [
            Vec3::new(f32::NAN, 0.0, 0.0),
            Vec3::new(0.0, f32::INFINITY, 0.0),
            Vec3::new(0.0, 0.0, f32::NEG_INFINITY),
            Vec3::new(1.0, -1e-6, 1.0),
        ] {
            film.add_sample(0, 0, bad);
        }
        assert_eq!(film.rejected(), 4);
        assert_eq!(film.counts(), &[5]);
        assert_eq!(film.sums(), &[DVec3::splat(4.0)]);
        // 4 / 5: the rejected samples count as zeros.
        assert_eq!(film.to_image().get(0, 0), Vec3::splat(0.8));
        assert!(film.to_image().data.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn out_of_bounds_samples_are_dropped() {
        let mut film = Film::new(2, 1);
        film.add_sample(2, 0, Vec3::ONE);
        film.add_sample(0, 1, Vec3::ONE);
        assert_eq!(film.out_of_bounds(), 2);
        assert_eq!(film.total_samples(), 0);
    }

    #[test]
    fn f64_sums_keep_small_contributions() {
        let mut film = Film::new(1, 1);
        film.add_sample(0, 0, Vec3::splat(1e8));
        for _ in 0..1000 {
            film.add_sample(0, 0, Vec3::splat(1.0));
        }
        // In f32, 1e8 + 1 == 1e8: the thousand ones would vanish.
        assert_eq!(film.sums()[0], DVec3::splat(1e8 + 1000.0));
    }

    /// Deterministic pseudo-random values for the tests (splitmix64).
    fn rng(state: &mut u64) -> f32 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }

    #[test]
    fn tiles_merge_to_the_same_film_as_direct_accumulation() {
        let (w, h) = (13, 7);
        let mut direct = Film::new(w, h);
        let mut tiled = Film::new(w, h);
        let mut tiles = tiled.tiles(4);
        assert_eq!(tiles.len(), 4 * 2);
        let mut state = 1;
        for tile in &mut tiles {
            let (x0, y0, x1, y1) = tile.bounds();
            for y in y0..y1 {
                for x in x0..x1 {
                    for _ in 0..3 {
                        let l = Vec3::new(rng(&mut state), rng(&mut state), rng(&mut state));
                        tile.add_sample(x, y, l);
                        direct.add_sample(x, y, l);
                    }
                }
            }
            tile.add_sample(x0, y0, Vec3::NAN);
            direct.add_sample(x0, y0, Vec3::NAN);
        }
        for tile in tiles {
            tiled.merge_tile(tile);
        }
        assert_eq!(tiled, direct);
        assert_eq!(tiled.rejected(), 8);
        assert!(tiled.counts().iter().all(|&c| c >= 3));
    }

    #[test]
    fn rayon_tiles_accumulate_privately_and_merge() {
        use rayon::prelude::*;
        let mut film = Film::new(37, 23);
        let mut tiles = film.tiles(8);
        tiles.par_iter_mut().for_each(|tile| {
            let (x0, y0, x1, y1) = tile.bounds();
            for y in y0..y1 {
                for x in x0..x1 {
                    tile.add_sample(x, y, Vec3::new(x as f32, y as f32, 1.0));
                }
            }
        });
        for tile in tiles {
            film.merge_tile(tile);
        }
        assert!(film.counts().iter().all(|&c| c == 1));
        assert_eq!(film.to_image().get(36, 22), Vec3::new(36.0, 22.0, 1.0));
    }

    #[test]
    fn tile_is_clipped_and_drops_foreign_pixels() {
        let film = Film::new(4, 4);
        let mut tile = film.tile(2, 3, 10, 10);
        assert_eq!(tile.bounds(), (2, 3, 4, 4));
        tile.add_sample(0, 0, Vec3::ONE);
        tile.add_sample(3, 3, Vec3::ONE);
        assert_eq!(tile.out_of_bounds, 1);
        assert!(film.tile(5, 5, 9, 9).is_empty());
        assert!(film.tile(3, 3, 1, 1).is_empty());
    }

    #[test]
    fn tile_from_a_larger_film_is_clipped_when_merged() {
        let big = Film::new(4, 4);
        let mut tile = big.tile(2, 2, 4, 4);
        tile.add_sample(2, 2, Vec3::ONE);
        tile.add_sample(3, 3, Vec3::ONE);
        let mut small = Film::new(3, 3);
        small.merge_tile(tile);
        assert_eq!(small.pixel(2, 2), Some((DVec3::ONE, 1)));
        assert_eq!(small.out_of_bounds(), 1);
    }

    #[test]
    fn add_film_sums_sums_and_counts() {
        let mut a = Film::new(2, 1);
        let mut b = Film::new(2, 1);
        a.add_sample(0, 0, Vec3::splat(1.0));
        b.add_sample(0, 0, Vec3::splat(3.0));
        b.add_sample(1, 0, Vec3::splat(f32::NAN));
        a.add_film(&b).unwrap();
        assert_eq!(a.pixel(0, 0), Some((DVec3::splat(4.0), 2)));
        assert_eq!(a.pixel(1, 0), Some((DVec3::ZERO, 1)));
        assert_eq!(a.rejected(), 1);
        assert_eq!(a.to_image().get(0, 0), Vec3::splat(2.0));
    }

    #[test]
    fn add_film_refuses_other_sizes_and_changes_nothing() {
        let mut a = Film::new(2, 1);
        a.add_sample(0, 0, Vec3::ONE);
        let before = a.clone();
        let err = a.add_film(&Film::new(1, 2)).unwrap_err();
        assert!(err.to_string().contains("2x1 vs 1x2"), "{err}");
        assert_eq!(a, before);
    }

    #[test]
    fn from_raw_checks_lengths() {
        assert!(Film::from_raw(2, 1, vec![DVec3::ZERO; 2], vec![0; 2]).is_ok());
        assert!(Film::from_raw(2, 1, vec![DVec3::ZERO; 2], vec![0; 1]).is_err());
    }
}
