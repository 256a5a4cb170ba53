//! Geometry shared by every part of the renderer: rays, hits and the triangle mesh.

mod mesh;
mod offset;
mod ray;

pub use mesh::{MeshError, TriangleMesh};
pub use offset::{offset_ray_origin, offset_ray_origin_scaled, triangle_scale};
pub use ray::{Hit, Ray};
