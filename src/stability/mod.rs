//! Numerical stability under stress: the measurements behind `docs/stability.md`, shared
//! by the `stability` example (full-size sweeps, tables, the seam image) and the
//! `tests/stability_*.rs` tests (the same code at a size that runs in seconds, with the bounds).
//!
//! - [`frames`]: orthonormality of the naive, Frisvad and Duff frames over stress sets of normals;
//! - [`points`]: distinctness and minimum spacing of large spherical Fibonacci sets (spatial hash);
//! - [`acne`]: self-intersection ("acne") rates of shadow and direction rays on a scaled or
//!   translated Cornell box.

#![forbid(unsafe_code)]

pub mod acne;
pub mod frames;
pub mod points;
