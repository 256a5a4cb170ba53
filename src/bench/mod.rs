//! `lumiere bench`: run time against error for each direct-light estimator.
//!
//! # The protocol
//! 1. A **reference** per seed: the `area` estimator with [`DEFAULT_REFERENCE_SAMPLES`] light
//!    points per shading point, at the *same* size, spp and seed as the runs it judges. Camera
//!    rays are keyed by (seed, pixel, sample) only, so reference and runs see exactly the same
//!    visible points and the error is that of the direct-light estimator alone (pixel
//!    anti-aliasing noise cancels). References are cached in the output directory. The price:
//!    `area` (and estimators that draw light points the same way) share their first N light
//!    samples with the reference, so their measured MSE is low by the factor 1 − N/N_ref
//!    (25% at N = 1024 against 4096; under 2% for N ≤ 64); estimators that draw differently
//!    see the reference's own variance added instead, by the same order.
//!    `--reference FILE` replaces them with one image for every seed.
//! 2. The **budget** of a run is N, the directions or light points per shading point
//!    (`Settings::samples`), on a geometric ladder (`--samples`, default 1,4,16,64,256); spp is
//!    fixed for the whole bench (`--spp`, default 1), so one pixel costs spp × N estimator
//!    samples. (The grid rounds N to n_θ × n_φ; the CSV's `rays` column counts what was traced.)
//! 3. For every seed, estimator and rung: render, take the render loop's wall time
//!    ([`crate::render::render`]'s own clock; the BVH is built once and not counted), and compare
//!    with the reference ([`crate::metrics`]: RMSE, relMSE with ε = 0.01, mean FLIP).
//!    Efficiency = 1 / (relMSE × seconds).
//! 4. Outputs in `--out-dir`: `results.csv`, `error-vs-time.svg` / `.png` (log-log, mean over
//!    seeds with a min–max band), `equal-time.png` (a contact sheet at one time budget: each
//!    estimator's rung nearest it in log time, by default the fastest top rung's time) and
//!    `summary.md` (time to a target relMSE, speed-up against Fibonacci with 1024 directions).

#![forbid(unsafe_code)]

pub mod capture;
mod config;
mod csv;
pub mod floor;
pub mod font;
pub mod plot;
mod run;
pub mod sheet;
pub mod summary;

pub use self::capture::{CapturedRays, Queries, Query, RecordingTracer};
pub use self::config::{BenchArgs, BenchConfig, Preset, ReferenceSpec};
pub use self::csv::{read_csv, write_csv, Row, CSV_HEADER};
pub use self::floor::Floor;
pub use self::run::{load_bench_scene, run, run_config, BenchOutput, BenchScene};
pub use self::summary::{time_to_error, Curve, CurvePoint};

/// Light points per shading point of the cached `area` reference.
pub const DEFAULT_REFERENCE_SAMPLES: u32 = 4096;

/// The lecture's baseline: Fibonacci with this many directions.
pub const BASELINE_SAMPLES: u32 = 1024;

/// Why a bench could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("{0}")]
    Args(String),
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error(transparent)]
    Embree(#[from] crate::embree::Error),
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
    #[error(transparent)]
    Film(#[from] crate::film::FilmError),
    #[error(transparent)]
    Metrics(#[from] crate::metrics::MetricsError),
    #[error("{}: {source}", path.display())]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("drawing {what}: {message}")]
    Plot { what: String, message: String },
}

impl BenchError {
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        BenchError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
