//! Sampling: random numbers, local frames, point sets in [0, 1)² and the warps that turn them into
//! directions or surface points with their densities (and inverses where they exist), discrete
//! sampling and MIS weights. Pure Rust on glam; one small file per method, each naming its source.
//!
//! Conventions: local frames have z as the normal, so a local direction has cos θ = z. Point sets
//! ([`theta_phi_grid`], [`fibonacci_point`], [`Rng::next_2d`]) yield u ∈ [0, 1)²; any of them feeds
//! any warp. Densities are with respect to solid angle for directions and area for points.

#![forbid(unsafe_code)]

mod alias;
pub mod chi2;
mod concentric_disk;
mod cosine_hemisphere;
mod fibonacci;
mod grid;
mod mis;
mod onb;
mod phong_lobe;
mod rng;
mod sampler;
mod sobol;
mod spherical_triangle;
mod triangle;
pub mod trig;
mod uniform_hemisphere;

#[cfg(test)]
mod test_support;

pub use alias::{AliasError, AliasTable};
pub use concentric_disk::{concentric_disk_pdf, invert_concentric_disk, sample_concentric_disk};
pub use cosine_hemisphere::{
    cosine_hemisphere_pdf, invert_cosine_hemisphere, sample_cosine_hemisphere,
};
pub use fibonacci::{fibonacci_point, fibonacci_points};
pub use grid::{
    grid_dims, invert_spherical_coords, sample_spherical_coords, spherical_coords_pdf,
    theta_phi_grid,
};
pub use mis::{balance_heuristic, power_heuristic};
pub use onb::{Frame, OnbKind, ParseOnbKindError};
pub use phong_lobe::{invert_phong_lobe, phong_lobe_pdf, sample_phong_lobe};
pub use rng::{splitmix64, Rng};
pub use sampler::{
    get_1d_lanes, get_2d_lanes, morton_2d, Batch, ParseSamplerError, SampleStream, Sampler,
    SamplerError, SamplerKind, TileStreams, ALL_SAMPLERS, DEFAULT_SAMPLER,
};
pub use sobol::{
    owen_scramble, owen_scramble_reversed, scramble_index, scramble_index_32, sobol,
    sobol_reversed, sobol_reversed_32, to_unit_f32, SOBOL_DIMENSIONS,
};
pub use spherical_triangle::{
    sample_spherical_triangle, spherical_triangle_solid_angle, SphericalTriangle, MIN_SOLID_ANGLE,
};
pub use triangle::{
    invert_uniform_triangle, sample_uniform_triangle, sample_uniform_triangle_lanes, triangle_area,
    triangle_point, triangle_point_lanes, uniform_triangle_pdf,
};
pub use uniform_hemisphere::{
    invert_uniform_hemisphere, sample_uniform_hemisphere, uniform_hemisphere_pdf,
};

/// The largest f32 below 1 (1 − 2^-24): where rounding could reach 1.0, results are clamped here
/// so that point sets stay in the half-open [0, 1).
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;
