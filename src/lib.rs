//! lumiere: a physically based renderer that traces rays with Intel Embree and measures how the
//! choice of integration method trades run time against error.

pub mod accel;
pub mod accel_bench;
pub mod bench;
pub mod dataset;
pub mod embree;
pub mod film;
pub mod fsutil;
pub mod geometry;
pub mod integrator;
pub mod metrics;
pub mod procstat;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod simd;
pub mod stability;
pub mod threads;
