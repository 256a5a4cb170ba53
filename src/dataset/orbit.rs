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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fitted_orbit_looks_at_the_centre_and_the_bounding_sphere_touches_the_frame() {
        let (lo, hi) = (Vec3::new(-1.0, 0.0, 2.0), Vec3::new(3.0, 2.0, 4.0));
        let o = Orbit {
            views: 8,
            elevation_degrees: 30.0,
            radius: None,
            fov_degrees: 40.0,
        };
        let views = orbit_views(&o, (lo, hi), (64, 48)).unwrap();
        assert_eq!(views.len(), 8);
        let centre = 0.5 * (lo + hi);
        let r = 0.5 * (hi - lo).length();
        for (i, v) in views.iter().enumerate() {
            let c = &v.camera;
            let to_centre = (centre - c.eye()).normalize();
            assert!((to_centre - c.forward()).length() < 1e-5, "view {i}");
            // Elevation: the eye is 30 degrees above the centre's horizontal plane.
            let e = (c.eye() - centre).normalize();
            assert!((e.y.asin().to_degrees() - 30.0).abs() < 1e-3);
            // The narrower (vertical) half-angle sees the sphere's edge: sin(half) = r / d.
            let d = (c.eye() - centre).length();
            let half = (0.5 * c.vfov_degrees().to_radians()).min(0.5 * 40f32.to_radians());
            assert!((half.sin() * d - r).abs() < 1e-4 * r, "view {i}: d {d}");
            assert_eq!(v.file_path, format!("r_{i:03}"));
        }
        assert!(orbit_views(
            &Orbit {
                elevation_degrees: 90.0,
                ..o
            },
            (lo, hi),
            (8, 8)
        )
        .is_err());
        assert!(orbit_views(&Orbit { views: 0, ..o }, (lo, hi), (8, 8)).is_err());
    }
}
