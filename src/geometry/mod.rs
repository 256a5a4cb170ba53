//! Geometry shared by every part of the renderer: rays, hits and the triangle mesh.

mod mesh;
mod ray;

pub use mesh::{MeshError, TriangleMesh};
pub use ray::{Hit, Ray};
