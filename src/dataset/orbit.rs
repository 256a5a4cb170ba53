//! Views on a circle around the scene, for users without a camera file: `n` cameras at equal
//! azimuth steps, all at one elevation above the horizontal plane (+Y up), looking at the centre
//! of the scene's bounds. The default distance fits the bounding sphere (radius `r`) into the
//! narrower field of view: `d = r / sin(fov / 2)`, so the sphere touches the frame's edges and
//! the mesh fills most of it.

#![forbid(unsafe_code)]

use super::transforms::View;
use crate::scene::{Camera, SceneError};
use glam::Vec3;

/// Default elevation of the orbit in degrees.
pub const DEFAULT_ELEVATION_DEGREES: f32 = 20.0;

/// An orbit's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub views: u32,
    /// Degrees above the horizontal plane, in (−90, 90).
    pub elevation_degrees: f32,
    /// Distance from the centre; `None`: fitted to the bounds.
    pub radius: Option<f32>,
    /// Vertical field of view in degrees.
    pub fov_degrees: f32,
}

/// The distance at which a sphere of radius `r` fits the narrower of the two fields of view.
pub fn fitted_radius(r: f32, vfov_degrees: f32, width: u32, height: u32) -> f32 {
    let tan_v = (0.5 * vfov_degrees.to_radians()).tan();
    let tan_h = tan_v * width as f32 / height as f32;
    let half = tan_v.min(tan_h).atan();
    r / half.sin()
}

/// The orbit's views of the scene bounded by `(lo, hi)`, named `r_000`, `r_001`, ….
pub fn orbit_views(
    o: &Orbit,
    (lo, hi): (Vec3, Vec3),
    (width, height): (u32, u32),
) -> Result<Vec<View>, SceneError> {
    if o.views == 0 {
        return Err(SceneError::Camera(
            "an orbit needs at least one view".into(),
        ));
    }
    if o.elevation_degrees.is_nan() || o.elevation_degrees.abs() >= 90.0 {
        return Err(SceneError::Camera(format!(
            "orbit elevation {} degrees is outside (-90, 90)",
            o.elevation_degrees
        )));
    }
    let centre = 0.5 * (lo + hi);
    let r = (0.5 * (hi - lo).length()).max(1e-3);
    let d = o
        .radius
        .unwrap_or_else(|| fitted_radius(r, o.fov_degrees, width, height));
    if !(d.is_finite() && d > 0.0) {
        return Err(SceneError::Camera(format!(
            "orbit radius {d} must be positive"
        )));
    }
    let el = o.elevation_degrees.to_radians();
    (0..o.views)
        .map(|i| {
            let az = std::f32::consts::TAU * i as f32 / o.views as f32;
            let dir = Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
            let cam = Camera::look_at(
                centre + d * dir,
                centre,
                Vec3::Y,
                o.fov_degrees,
                width,
                height,
            )?;
            Ok(View::of_camera(format!("r_{i:03}"), &cam))
        })
        .collect()
}
