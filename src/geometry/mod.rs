//! Geometry shared by every part of the renderer: rays, hits and the triangle mesh.

mod mesh;
mod offset;
mod ray;

pub use mesh::{MeshError, TriangleMesh};
pub use offset::offset_ray_origin;
pub use ray::{Hit, Ray};
