//! The film: where radiance samples are accumulated, and how images leave and enter the renderer.
//!
//! - [`Film`] keeps per-pixel sums in f64 and a sample count per pixel; [`FilmTile`]s let rayon
//!   workers accumulate privately and merge without locks.
//! - [`Image`] is a plain linear-radiance RGB image (row 0 at the top), the film's mean.
//! - [`tonemap`] turns linear radiance into 8-bit sRGB (exposure in stops, clamp, IEC 61966-2-1
//!   OETF) and back.
//! - [`write_image`] / [`read_image`] move images to and from `.png`, `.exr` and `.pfm` files;
//!   writes are atomic (temporary file in the same directory, then `rename`).
//! - [`part`] writes and reads the parts of a split render (`--crop`, `--sample-range`) and
//!   merges them exactly.
//! - [`pooled`] reads each pixel's error from its 3×3 neighbourhood (the adaptive planner's
//!   input) and corrects the image's error estimate for the planner's selection.

mod accumulate;
mod error;
mod image;
mod io;
pub mod part;
mod pfm;
pub mod pooled;
pub mod tonemap;
pub mod variance;

pub use self::accumulate::{Film, FilmTile};
pub use self::error::FilmError;
pub use self::image::Image;
pub use self::io::{read_image, write_image, SUPPORTED_EXTENSIONS};
pub use self::tonemap::{tonemap, untonemap};
pub use self::variance::{summarize, ErrorModel, ErrorSummary};
