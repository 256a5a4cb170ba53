//! A camera list as `[[camera]]` tables of a `.toml` file, for users who do not come from NeRF
//! tools: each table is a look-at camera as in a scene file's `[camera]` (`eye`, `look_at`, `up`,
//! `fov`: the vertical field of view in degrees, default 40) with an optional `file_path` (default
//! `view_000`, `view_001`, …). A single `[camera]` table is a list of one.

#![forbid(unsafe_code)]

use super::transforms::View;
use super::{DatasetError, Location};
use crate::scene::Camera;
use glam::Vec3;
use serde::Deserialize;
use std::path::Path;

/// The vertical field of view of a `[[camera]]` without `fov`, as on the command line.
pub const DEFAULT_FOV_DEGREES: f32 = 40.0;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraTable {
    eye: [f32; 3],
    look_at: [f32; 3],
    up: Option<[f32; 3]>,
    fov: Option<f32>,
    file_path: Option<String>,
}

/// Reads the `[[camera]]` tables of `path` as views of `width × height` pixels. Other tables of
/// the file (a scene file's mesh, lights, render settings) are not read here.
pub fn read_toml_cameras(
    path: &Path,
    (width, height): (u32, u32),
) -> Result<Vec<View>, DatasetError> {
    let text = std::fs::read_to_string(path).map_err(|e| DatasetError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let doc: toml::Table = toml::from_str(&text).map_err(|e| DatasetError::Read {
        path: path.to_path_buf(),
        reason: format!("not valid TOML: {e}"),
    })?;
    let at = |frame: Option<usize>, field: &str| Location {
        path: path.to_path_buf(),
        frame,
        field: field.to_string(),
    };
    let tables = match doc.get("camera") {
        None => {
            return Err(DatasetError::Field {
                at: at(None, "camera"),
                reason: "missing: give [[camera]] tables".into(),
            })
        }
        Some(toml::Value::Array(a)) => a.clone(),
        Some(t @ toml::Value::Table(_)) => vec![t.clone()],
        Some(_) => {
            return Err(DatasetError::Field {
                at: at(None, "camera"),
                reason: "is not a table or a list of tables".into(),
            })
        }
    };
    let mut views = Vec::with_capacity(tables.len());
    for (i, t) in tables.into_iter().enumerate() {
        let c: CameraTable = t
            .try_into()
            .map_err(|e: toml::de::Error| DatasetError::Field {
                at: at(Some(i), "[[camera]]"),
                reason: e.message().to_string(),
            })?;
        let camera = Camera::look_at(
            Vec3::from(c.eye),
            Vec3::from(c.look_at),
            Vec3::from(c.up.unwrap_or([0.0, 1.0, 0.0])),
            c.fov.unwrap_or(DEFAULT_FOV_DEGREES),
            width,
            height,
        )
        .map_err(|e| DatasetError::Field {
            at: at(Some(i), "[[camera]]"),
            reason: e.to_string(),
        })?;
        let name = c.file_path.unwrap_or_else(|| format!("view_{i:03}"));
        views.push(View::of_camera(name, &camera));
    }
    Ok(views)
}
