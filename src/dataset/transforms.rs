//! nerfstudio / instant-ngp `transforms.json`: a pinhole camera per frame.
//!
//! Intrinsics are `camera_angle_x` (the horizontal field of view in radians, as in the NeRF
//! synthetic scenes) or `fl_x`, `fl_y`, `cx`, `cy` in pixels, with the image size `w`, `h`; each
//! may be given for the whole file or per frame (the frame's wins). Without `fl_y` (or
//! `camera_angle_y`) pixels are square; without `cx`, `cy` the principal point is the centre.
//! Each frame has a `file_path` (an extension is optional) and a `transform_matrix`: camera to
//! world, OpenGL axes (the camera looks down its −Z, +Y is the image's up, +X its right). Its
//! rotation part may carry a uniform scale (removed), never a shear or a mirror. Lens distortion
//! (`k1`…`p2` not zero, `OPENCV_FISHEYE`, any model but `PINHOLE` and `OPENCV`) is refused.
//!
//! [`CameraList::write`] writes the document back with the paths of the images written, each
//! frame's resolved intrinsics and unchanged values otherwise, so reading what it wrote gives the
//! same cameras bit for bit (`serde_json` prints the shortest decimal that reads back exactly).

#![forbid(unsafe_code)]

use super::{DatasetError, Location};
use crate::scene::Camera;
use glam::{DVec3, Vec3};
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};

/// Tolerance on `RᵀR = s² I` (relative to s²) for a rotation with uniform scale `s`: f32
/// matrices printed with 7 digits pass, a shear of 1e-3 does not.
const RIGID_TOLERANCE: f64 = 1e-5;
/// Distortion coefficients that must be zero (or absent) for a pinhole camera.
const DISTORTION_KEYS: [&str; 6] = ["k1", "k2", "k3", "k4", "p1", "p2"];
/// Camera models that are a pinhole when their distortion coefficients are zero.
const PINHOLE_MODELS: [&str; 2] = ["PINHOLE", "OPENCV"];

/// A pinhole camera's intrinsics in pixels (x right, y down from the top-left corner).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    pub fl_x: f64,
    pub fl_y: f64,
    pub cx: f64,
    pub cy: f64,
    pub w: u32,
    pub h: u32,
}

/// One frame: where its image goes and its camera.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    /// As given (relative to the output directory); may lack an extension.
    pub file_path: String,
    /// Camera to world, rows of a 4×4 matrix, OpenGL axes.
    pub transform: [[f64; 4]; 4],
    pub intrinsics: Intrinsics,
    pub camera: Camera,
}

/// The frames of a camera file and the document they came from (written back with the
/// output paths).
#[derive(Clone, Debug)]
pub struct CameraList {
    pub source: PathBuf,
    pub views: Vec<View>,
    doc: Map<String, Value>,
}

fn field_error(path: &Path, frame: Option<usize>, field: &str, reason: String) -> DatasetError {
    DatasetError::Field {
        at: Location {
            path: path.to_path_buf(),
            frame,
            field: field.to_string(),
        },
        reason,
    }
}

/// The value of `key` in the frame, else in the document.
fn lookup<'a>(
    frame: &'a Map<String, Value>,
    doc: &'a Map<String, Value>,
    key: &str,
) -> Option<(&'a Value, bool)> {
    frame
        .get(key)
        .map(|v| (v, true))
        .or_else(|| doc.get(key).map(|v| (v, false)))
}

impl View {
    /// The view of a camera: its frame as an OpenGL camera-to-world matrix and its intrinsics.
    pub fn of_camera(file_path: String, camera: &Camera) -> View {
        let [fx, fy] = camera.focal_lengths();
        let [cx, cy] = camera.principal_point();
        let (r, u, b, e) = (
            camera.right().as_dvec3(),
            camera.up().as_dvec3(),
            -camera.forward().as_dvec3(),
            camera.eye().as_dvec3(),
        );
        View {
            file_path,
            transform: [
                [r.x, u.x, b.x, e.x],
                [r.y, u.y, b.y, e.y],
                [r.z, u.z, b.z, e.z],
                [0.0, 0.0, 0.0, 1.0],
            ],
            intrinsics: Intrinsics {
                fl_x: fx.into(),
                fl_y: fy.into(),
                cx: cx.into(),
                cy: cy.into(),
                w: camera.width(),
                h: camera.height(),
            },
            camera: *camera,
        }
    }

    /// This view as a `transforms.json` frame.
    fn to_json(&self) -> Map<String, Value> {
        let i = &self.intrinsics;
        let mut m = Map::new();
        m.insert("file_path".into(), self.file_path.clone().into());
        m.insert("transform_matrix".into(), serde_json::json!(self.transform));
        for (k, v) in [
            ("fl_x", i.fl_x),
            ("fl_y", i.fl_y),
            ("cx", i.cx),
            ("cy", i.cy),
        ] {
            m.insert(k.into(), v.into());
        }
        m.insert("w".into(), i.w.into());
        m.insert("h".into(), i.h.into());
        m
    }
}

impl CameraList {
    /// Reads a `transforms.json`. `size` is `--size` (checked against `w`, `h`); `default_size`
    /// applies when neither gives one.
    pub fn read(
        path: &Path,
        size: Option<(u32, u32)>,
        default_size: (u32, u32),
    ) -> Result<CameraList, DatasetError> {
        let text = std::fs::read_to_string(path).map_err(|e| DatasetError::Read {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let value: Value = serde_json::from_str(&text).map_err(|e| DatasetError::Read {
            path: path.to_path_buf(),
            reason: format!("not valid JSON: {e}"),
        })?;
        Self::from_json(path, value, size, default_size)
    }

    /// [`CameraList::read`] of a parsed document; `path` names it in errors.
    pub fn from_json(
        path: &Path,
        value: Value,
        size: Option<(u32, u32)>,
        default_size: (u32, u32),
    ) -> Result<CameraList, DatasetError> {
        let Value::Object(doc) = value else {
            return Err(field_error(
                path,
                None,
                "",
                "expected a JSON object with \"frames\"".into(),
            ));
        };
        let frames = match doc.get("frames") {
            None => return Err(field_error(path, None, "frames", "missing".into())),
            Some(Value::Array(f)) if f.is_empty() => {
                return Err(field_error(path, None, "frames", "is empty".into()))
            }
            Some(Value::Array(f)) => f,
            Some(_) => return Err(field_error(path, None, "frames", "is not a list".into())),
        };
        let mut views = Vec::with_capacity(frames.len());
        for (i, f) in frames.iter().enumerate() {
            let Value::Object(frame) = f else {
                return Err(field_error(
                    path,
                    Some(i),
                    "",
                    "is not a JSON object".into(),
                ));
            };
            views.push(parse_frame(path, i, frame, &doc, size, default_size)?);
        }
        Ok(CameraList {
            source: path.to_path_buf(),
            views,
            doc,
        })
    }

    /// A camera list of views made here (an orbit, a `.toml` camera list); its document holds
    /// every frame's intrinsics.
    pub fn from_views(source: PathBuf, views: Vec<View>) -> CameraList {
        let mut doc = Map::new();
        doc.insert("camera_model".into(), "PINHOLE".into());
        if let Some(v) = views.first() {
            let i = v.intrinsics;
            if views.iter().all(|v| v.intrinsics == i) {
                let angle_x = 2.0 * (0.5 * f64::from(i.w) / i.fl_x).atan();
                doc.insert("camera_angle_x".into(), angle_x.into());
            }
        }
        let frames = views.iter().map(|v| Value::Object(v.to_json())).collect();
        doc.insert("frames".into(), Value::Array(frames));
        CameraList { source, views, doc }
    }

    /// The document with frame `k`'s `file_path` replaced by `outputs[k].0` and, when given, a
    /// `layers_file_path` of `outputs[k].1`; every frame gets its resolved `fl_x`, `fl_y`, `cx`,
    /// `cy`, `w`, `h` where it had none of its own.
    pub fn to_json(&self, outputs: &[(String, Option<String>)]) -> Value {
        let mut doc = self.doc.clone();
        if let Some(Value::Array(frames)) = doc.get_mut("frames") {
            for (k, f) in frames.iter_mut().enumerate() {
                let Value::Object(m) = f else { continue };
                if let Some((rgb, layers)) = outputs.get(k) {
                    m.insert("file_path".into(), rgb.clone().into());
                    if let Some(l) = layers {
                        m.insert("layers_file_path".into(), l.clone().into());
                    }
                }
                if let Some(v) = self.views.get(k) {
                    for (key, val) in v.to_json() {
                        if key != "file_path" && key != "transform_matrix" {
                            m.entry(key).or_insert(val);
                        }
                    }
                }
            }
        }
        Value::Object(doc)
    }

    /// Writes [`CameraList::to_json`] to `path`, atomically.
    pub fn write(
        &self,
        path: &Path,
        outputs: &[(String, Option<String>)],
    ) -> Result<(), DatasetError> {
        let text = serde_json::to_string_pretty(&self.to_json(outputs)).map_err(|e| {
            DatasetError::Write {
                path: path.to_path_buf(),
                reason: e.to_string(),
            }
        })?;
        crate::fsutil::write_atomic(path, text.as_bytes()).map_err(|e| DatasetError::Write {
            path: path.to_path_buf(),
            reason: format!("{}: {}", e.step.action(), e.source),
        })
    }
}

/// A number field of the frame (or the document); `None` when absent.
fn number(
    path: &Path,
    i: usize,
    frame: &Map<String, Value>,
    doc: &Map<String, Value>,
    key: &str,
) -> Result<Option<f64>, DatasetError> {
    match lookup(frame, doc, key) {
        None => Ok(None),
        Some((v, own)) => {
            let at = if own { Some(i) } else { None };
            let x = v
                .as_f64()
                .ok_or_else(|| field_error(path, at, key, format!("{v} is not a number")))?;
            if !x.is_finite() {
                return Err(field_error(path, at, key, format!("{x} is not finite")));
            }
            Ok(Some(x))
        }
    }
}

/// A whole, positive pixel count.
fn pixels(
    path: &Path,
    i: usize,
    frame: &Map<String, Value>,
    doc: &Map<String, Value>,
    key: &str,
) -> Result<Option<u32>, DatasetError> {
    let Some(x) = number(path, i, frame, doc, key)? else {
        return Ok(None);
    };
    if x.fract() != 0.0 || x < 1.0 || x > f64::from(1u32 << 15) {
        return Err(field_error(
            path,
            Some(i),
            key,
            format!("{x} is not a whole number of pixels in 1..=32768"),
        ));
    }
    Ok(Some(x as u32))
}

fn parse_frame(
    path: &Path,
    i: usize,
    frame: &Map<String, Value>,
    doc: &Map<String, Value>,
    size: Option<(u32, u32)>,
    default_size: (u32, u32),
) -> Result<View, DatasetError> {
    let err = |field: &str, reason: String| field_error(path, Some(i), field, reason);
    // Lens model.
    if let Some((v, _)) = lookup(frame, doc, "camera_model") {
        let model = v
            .as_str()
            .ok_or_else(|| err("camera_model", format!("{v} is not a string")))?;
        if !PINHOLE_MODELS.contains(&model) {
            return Err(err("camera_model", format!("{model:?}: only pinhole cameras are supported (PINHOLE, or OPENCV without distortion)")));
        }
    }
    for key in DISTORTION_KEYS {
        if let Some(k) = number(path, i, frame, doc, key)? {
            if k != 0.0 {
                return Err(err(
                    key,
                    format!("{k}: lens distortion is not supported (only pinhole cameras)"),
                ));
            }
        }
    }
    // Size: the file's, checked against --size.
    let (w, h) = match (
        pixels(path, i, frame, doc, "w")?,
        pixels(path, i, frame, doc, "h")?,
    ) {
        (Some(w), Some(h)) => {
            if let Some((sw, sh)) = size.filter(|&s| s != (w, h)) {
                return Err(err(
                    "w",
                    format!("the file gives {w}x{h} but --size is {sw}x{sh}"),
                ));
            }
            (w, h)
        }
        (None, None) => size.unwrap_or(default_size),
        (Some(_), None) => return Err(err("h", "missing (w is given)".into())),
        (None, Some(_)) => return Err(err("w", "missing (h is given)".into())),
    };
    let (wf, hf) = (f64::from(w), f64::from(h));
    // Focal lengths: fl_x, else from camera_angle_x.
    let angle = |key: &str| -> Result<Option<f64>, DatasetError> {
        let a = number(path, i, frame, doc, key)?;
        if let Some(a) = a {
            if !(a > 0.0 && a < std::f64::consts::PI) {
                return Err(err(
                    key,
                    format!("{a} radians: the field of view must be in (0, 180) degrees"),
                ));
            }
        }
        Ok(a)
    };
    let focal = |key: &str| -> Result<Option<f64>, DatasetError> {
        let f = number(path, i, frame, doc, key)?;
        if let Some(f) = f {
            if f <= 0.0 {
                return Err(err(
                    key,
                    format!(
                        "{f}: a focal length must be positive (a field of view below 180 degrees)"
                    ),
                ));
            }
        }
        Ok(f)
    };
    let fl_x = match (focal("fl_x")?, angle("camera_angle_x")?) {
        (Some(f), _) => f,
        (None, Some(a)) => 0.5 * wf / (0.5 * a).tan(),
        (None, None) => return Err(err("fl_x", "missing: give camera_angle_x or fl_x".into())),
    };
    let fl_y = match (focal("fl_y")?, angle("camera_angle_y")?) {
        (Some(f), _) => f,
        (None, Some(a)) => 0.5 * hf / (0.5 * a).tan(),
        (None, None) => fl_x,
    };
    let cx = number(path, i, frame, doc, "cx")?.unwrap_or(0.5 * wf);
    let cy = number(path, i, frame, doc, "cy")?.unwrap_or(0.5 * hf);
    let intrinsics = Intrinsics {
        fl_x,
        fl_y,
        cx,
        cy,
        w,
        h,
    };
    // The image's name.
    let file_path = match frame.get("file_path") {
        None => return Err(err("file_path", "missing".into())),
        Some(Value::String(s)) if s.is_empty() => return Err(err("file_path", "is empty".into())),
        Some(Value::String(s)) => s.clone(),
        Some(v) => return Err(err("file_path", format!("{v} is not a string"))),
    };
    let transform = matrix(path, i, frame)?;
    let camera = camera_of(&transform, &intrinsics).map_err(|r| err("transform_matrix", r))?;
    Ok(View {
        file_path,
        transform,
        intrinsics,
        camera,
    })
}

/// The frame's `transform_matrix`: 4 rows of 4 finite numbers (or 3 rows, the fourth being
/// `[0, 0, 0, 1]`).
fn matrix(
    path: &Path,
    i: usize,
    frame: &Map<String, Value>,
) -> Result<[[f64; 4]; 4], DatasetError> {
    let err = |reason: String| field_error(path, Some(i), "transform_matrix", reason);
    let rows = match frame.get("transform_matrix") {
        None => return Err(err("missing".into())),
        Some(Value::Array(r)) => r,
        Some(v) => return Err(err(format!("{v} is not a list of rows"))),
    };
    if rows.len() != 4 && rows.len() != 3 {
        return Err(err(format!("has {} rows, expected 4 (or 3)", rows.len())));
    }
    let mut m = [[0.0, 0.0, 0.0, 1.0]; 4];
    for (r, row) in rows.iter().enumerate() {
        let Some(row) = row.as_array().filter(|row| row.len() == 4) else {
            return Err(err(format!("row {r} is not 4 numbers")));
        };
        for (c, v) in row.iter().enumerate() {
            let x = v
                .as_f64()
                .ok_or_else(|| err(format!("row {r}, column {c}: {v} is not a number")))?;
            if !x.is_finite() {
                return Err(err(format!("row {r}, column {c}: {x} is not finite")));
            }
            m[r][c] = x;
        }
    }
    if m[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(err(format!(
            "the last row {:?} is not [0, 0, 0, 1]: not an affine camera pose",
            m[3]
        )));
    }
    Ok(m)
}

/// The camera of a camera-to-world matrix (OpenGL axes) and intrinsics. The rotation part
/// must be a rotation times a uniform scale `s > 0`: `RᵀR = s² I` and `det R > 0`.
pub fn camera_of(m: &[[f64; 4]; 4], k: &Intrinsics) -> Result<Camera, String> {
    let col = |c: usize| DVec3::new(m[0][c], m[1][c], m[2][c]);
    let (c0, c1, c2, eye) = (col(0), col(1), col(2), col(3));
    let det = c0.dot(c1.cross(c2));
    if det.is_nan() || det.abs() <= 1e-12 {
        return Err(format!(
            "the rotation part is singular (determinant {det:e})"
        ));
    }
    if det < 0.0 {
        return Err(format!(
            "the rotation part mirrors (determinant {det:e} < 0): a camera pose is a rotation"
        ));
    }
    let s2 = det.cbrt().powi(2);
    let gram = [
        [c0.dot(c0), c0.dot(c1), c0.dot(c2)],
        [c1.dot(c0), c1.dot(c1), c1.dot(c2)],
        [c2.dot(c0), c2.dot(c1), c2.dot(c2)],
    ];
    for (r, row) in gram.iter().enumerate() {
        for (c, &g) in row.iter().enumerate() {
            let want = if r == c { s2 } else { 0.0 };
            if (g - want).abs() > RIGID_TOLERANCE * s2 {
                return Err(format!(
                    "the rotation part is not a rotation with uniform scale (column {r} · column {c} = {g}, expected {want}): shear and non-uniform scale are refused"
                ));
            }
        }
    }
    // Gram-Schmidt in f64, so the f32 frame is orthonormal to rounding.
    let forward = (-c2).normalize();
    let right = (c0 - forward * c0.dot(forward)).normalize();
    let up = right.cross(forward);
    let f32v = |v: DVec3| Vec3::new(v.x as f32, v.y as f32, v.z as f32);
    Camera::from_frame(
        f32v(eye),
        [f32v(right), f32v(up), f32v(forward)],
        [k.fl_x as f32, k.fl_y as f32],
        [k.cx as f32, k.cy as f32],
        k.w,
        k.h,
    )
    .map_err(|e| e.to_string())
}
