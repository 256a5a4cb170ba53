//! Geometry shared by every part of the renderer: rays, hits, the triangle mesh, transforms and
//! the instances that place meshes in a scene.

mod instance;
mod mesh;
mod offset;
mod ray;
mod transform;

pub use instance::{mesh_bounds, Instance, InstanceError, Instances};
pub use mesh::{MeshError, TriangleMesh};
pub use offset::{
    offset_ray_origin, offset_ray_origin_lanes, offset_ray_origin_scaled, triangle_scale,
};
pub use ray::{Hit, Ray, NO_INSTANCE};
pub use transform::{Transform, TransformError, MIN_VOLUME_RATIO};
