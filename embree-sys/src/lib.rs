//! Raw bindings to Intel Embree, generated at build time by bindgen from the headers that
//! `build.rs` found (Embree 3 or Embree 4), plus a tiny C shim for Embree's `RTC_FORCEINLINE`
//! helpers. Nothing here is safe to call without reading Embree's documentation: the safe
//! wrapper lives in the `lumiere` crate (`src/embree/`).
#![allow(
    non_upper_case_globals,
    non_camel_case_types,
    non_snake_case,
    dead_code
)]
#![allow(clippy::all)]

include!(concat!(env!("OUT_DIR"), "/bindings.rs"));

/// The Embree version the bindings were generated from, e.g. `"3.13.5"`.
pub const EMBREE_VERSION: &str = env!("EMBREE_SYS_VERSION");
/// The Embree major version the bindings were generated from (3 or 4).
pub const EMBREE_MAJOR: u32 = parse_major(EMBREE_VERSION);

const fn parse_major(v: &str) -> u32 {
    let b = v.as_bytes();
    let mut i = 0;
    let mut n = 0u32;
    while i < b.len() && b[i] != b'.' {
        n = n * 10 + (b[i] - b'0') as u32;
        i += 1;
    }
    n
}
