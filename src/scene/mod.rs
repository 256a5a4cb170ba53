//! Scenes: OBJ/MTL loading (our parallel parser, with `tobj` as the checked fallback), PLY
//! loading (binary and ASCII, a parallel reader for the common binary layout), materials,
//! emitters, point lights, the pinhole camera and `.toml` scene files, which place many meshes
//! by instancing. [`load_mesh`] picks the loader by the file's extension; scene files, the
//! command line and instancing load every mesh through it.
//!
//! Everything read from a file is checked here, so the renderer can trust a [`Scene`]: one
//! [`TriangleMesh`](crate::geometry::TriangleMesh) per mesh file (stored once however often it is
//! placed) with finite vertices and no exactly degenerate triangle, checked transforms, a material
//! for every triangle (energy conserving), one [`Emitter`] per emissive triangle of every instance
//! and a list of warnings for the command line to print. Bad input is a
//! [`SceneError`] naming the file and, where there is one, the line; this module never panics on
//! input data and never prints.

#![forbid(unsafe_code)]

mod assemble;
mod camera;
mod compose;
mod dropped;
mod file;
mod light;
mod material;
mod mtl;
mod obj;
mod obj_fast;
mod placement;
mod ply;

#[cfg(test)]
mod test_util;

use std::path::{Path, PathBuf};

pub use assemble::{
    geometric_normal, geometric_normal_f32, geometric_normal_f64, InstanceShading, MeshPart,
    Placement, Scene, NO_OVERRIDE,
};
pub use camera::Camera;
pub use compose::load_scene_file;
pub use file::{
    CameraSpec, EmitSpec, InstanceSpec, MaterialSpec, MeshSpec, PointLightSpec, RenderSpec,
    SceneFile,
};
pub use light::{Emitter, PointLight};
pub use material::Material;
pub use obj::{load_obj, load_obj_str, LoadOptions, ObjParser};
pub use placement::{Rotation, Scale, TransformKeys};
pub use ply::load_ply;

/// Loads a mesh file into a scene: `.ply` (any case) with [`load_ply`], anything else as a
/// Wavefront OBJ with [`load_obj`].
pub fn load_mesh(path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
    let is_ply = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ply"));
    if is_ply {
        load_ply(path, opts)
    } else {
        load_obj(path, opts)
    }
}

use crate::geometry::MeshError;

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file could not be opened or read.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// An OBJ or MTL file is malformed; `line` is 1-based.
    #[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Obj {
        path: PathBuf,
        line: Option<usize>,
        message: String,
    },
    /// A PLY file is malformed; the message says where (header line, element and record).
    #[error("{}: {message}", path.display())]
    Ply { path: PathBuf, message: String },
    /// A `.toml` scene file is malformed; the message (from `toml`) names the line and the key.
    #[error("{}: {message}", path.display())]
    Toml { path: PathBuf, message: String },
    /// The camera cannot be built from the given parameters.
    #[error("camera: {0}")]
    Camera(String),
    /// A light given on the command line or in a scene file is invalid.
    #[error("light: {0}")]
    Light(String),
    /// The file holds no usable triangle.
    #[error("{}: the scene has no triangles", .0.display())]
    NoTriangles(PathBuf),
    /// `--emit` (or `[[emit]]`) names a material that the scene does not have.
    #[error("no material named {name:?}; the scene has: {}", available.join(", "))]
    UnknownMaterial {
        name: String,
        available: Vec<String>,
    },
    /// A scene built in code (or a material) breaks an invariant the renderer relies on.
    #[error("invalid scene: {0}")]
    Invalid(String),
    /// The mesh arrays are inconsistent (an internal error if it comes from `load_obj`).
    #[error("mesh: {0}")]
    Mesh(#[from] MeshError),
}
