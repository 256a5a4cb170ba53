//! The safe wrapper over Intel Embree: the only module of the renderer that writes `unsafe`.
//!
//! Three types carry the whole API, following Embree's own life cycle:
//! [`Device`] (a refcounted handle whose errors become [`Error`]s), [`SceneBuilder`] (attach
//! triangle meshes that Embree reads in place through shared buffers, and instances of committed
//! scenes: `RTC_GEOMETRY_TYPE_INSTANCE`, see Embree's instancing documentation) and [`Scene`]
//! (committed, query-only, `Send + Sync`). Rays and hits are glam types from [`crate::geometry`]; no sys
//! struct appears in a public signature. Device errors are checked after create, attach and
//! commit, never per ray. The Embree 3 and Embree 4 call forms are chosen by the `embree4` cfg
//! that the root `build.rs` sets from the version `embree-sys` found.

mod device;
mod error;
mod ftz;
mod packet;
mod scene;

pub use device::Device;
pub use error::{Error, ErrorCode};
pub use ftz::{enable_flush_to_zero, flush_to_zero_enabled};
pub use packet::{RayHitPacket16, RayHitPacket8, RayPacket16, RayPacket8, Valid16, Valid8};
pub use scene::{BuildQuality, Scene, SceneBuilder, SceneFlags, TriangleSource, MAX_GEOMETRY_ID};

/// The Embree version the bindings were generated from, e.g. `"3.13.5"`.
pub fn version() -> &'static str {
    embree_sys::EMBREE_VERSION
}

/// The Embree major version the bindings were generated from (3 or 4).
pub fn major_version() -> u32 {
    embree_sys::EMBREE_MAJOR
}
