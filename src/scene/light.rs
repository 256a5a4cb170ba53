//! Light sources: emissive triangles ([`Emitter`]) and point lights ([`PointLight`]).

use std::f32::consts::PI;

use glam::{DVec3, Vec3};

/// One emissive triangle of one instance, in world space.
///
/// Emitters are **one-sided**: a point on the triangle emits the radiance `le` into every direction
/// `w` of the hemisphere around `n` (`w · n > 0`) and nothing on the other side. `n` is the unit
/// geometric normal `(p1 - p0) × (p2 - p0)` normalized, the orientation Embree's `Ng` has, so an
/// OBJ face emits on the side from which its vertices appear counter-clockwise. An instance whose
/// transform mirrors (negative determinant) reverses every triangle's winding in world space; its
/// emitters keep emitting towards the side the face's front was carried to (the mirror image of
/// the light, as a mirror shows it), so there `n` is the opposite of the world winding normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emitter {
    /// The instance the triangle belongs to (0 in a scene of one mesh).
    pub instance: u32,
    /// The triangle's index in its mesh.
    pub prim: u32,
    /// Its corners in world space, in mesh order.
    pub p: [Vec3; 3],
    /// Unit normal of the emitting side.
    pub n: Vec3,
    /// Area, positive and finite.
    pub area: f32,
    /// Emitted radiance (RGB), the same at every point and in every direction on the emitting side.
    pub le: Vec3,
    /// The triangle's scale (largest corner coordinate magnitude), for offsets off its surface.
    pub scale: f32,
}

impl Emitter {
    /// Builds the emitter of triangle `prim`, computing normal and area in double precision.
    /// `None` if the area is zero or not finite in single precision (the emitter would be useless
    /// for sampling: its pdf `1 / area` would be infinite or zero).
    pub fn new(prim: u32, p: [Vec3; 3], le: Vec3) -> Option<Self> {
        Self::new_in_instance(0, prim, p, le, false)
    }

    /// The emitter of triangle `prim` of instance `instance`, whose world-space corners are `p`;
    /// `mirrored` when the instance's transform has a negative determinant (the emitting side is
    /// then the opposite of the world winding normal, see the type's doc). `None` as for
    /// [`Emitter::new`].
    pub fn new_in_instance(
        instance: u32,
        prim: u32,
        p: [Vec3; 3],
        le: Vec3,
        mirrored: bool,
    ) -> Option<Self> {
        let [a, b, c] = p.map(|v| v.as_dvec3());
        let cross: DVec3 = (b - a).cross(c - a);
        let len = cross.length();
        let area = (0.5 * len) as f32;
        if !(area > 0.0 && area.is_finite()) {
            return None;
        }
        let sign = if mirrored { -1.0 } else { 1.0 };
        let n = (cross / len * sign).as_vec3();
        Some(Self {
            instance,
            prim,
            p,
            n,
            area,
            le,
            scale: crate::geometry::triangle_scale(p),
        })
    }

    /// The emitter's power in the units of `le` × area: `mean(le) · area · π` (the flux of a
    /// one-sided Lambertian emitter, `∫_A ∫_{Ω+} L cos θ dω dA = π L A`), with the channel mean of
    /// `le` rather than its luminance so that a light emitting only in a channel with a small
    /// luminance weight (pure blue) is still chosen often enough. Used to pick lights in proportion
    /// to power (alias table).
    pub fn power(&self) -> f32 {
        (self.le.x + self.le.y + self.le.z) / 3.0 * self.area * PI
    }
}

/// An isotropic point light: radiant intensity `intensity` (RGB, per steradian) in every direction,
/// so irradiance `intensity · cos θ / d²` at distance `d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    pub intensity: Vec3,
}

impl PointLight {
    /// Checks that position and intensity are finite and the intensity is not negative.
    pub fn validate(&self) -> Result<(), String> {
        if !self.position.is_finite() || !self.intensity.is_finite() {
            return Err(format!(
                "point light at {} with intensity {}: values must be finite",
                self.position, self.intensity
            ));
        }
        if self.intensity.min_element() < 0.0 {
            return Err(format!(
                "point light at {}: negative intensity {}",
                self.position, self.intensity
            ));
        }
        Ok(())
    }

    /// Power `4π · mean(intensity)`, comparable with [`Emitter::power`].
    pub fn power(&self) -> f32 {
        (self.intensity.x + self.intensity.y + self.intensity.z) / 3.0 * 4.0 * PI
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emitter_normal_area_power() {
        let p = [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 3.0),
        ];
        let e = Emitter::new(7, p, Vec3::new(3.0, 6.0, 0.0)).unwrap();
        // (2,0,0) × (0,0,3) = (0,-6,0)
        assert_eq!(e.n, Vec3::NEG_Y);
        assert_eq!(e.area, 3.0);
        assert!((e.power() - 3.0 * 3.0 * PI).abs() < 1e-4);
        assert!(Emitter::new(0, [Vec3::ZERO, Vec3::X, Vec3::X * 2.0], Vec3::ONE).is_none());
        let m = Emitter::new_in_instance(3, 7, p, Vec3::ONE, true).unwrap();
        assert_eq!((m.instance, m.prim, m.n, m.area), (3, 7, Vec3::Y, 3.0));
    }

    #[test]
    fn point_light_validation() {
        assert!(PointLight {
            position: Vec3::ZERO,
            intensity: Vec3::ONE
        }
        .validate()
        .is_ok());
        assert!(PointLight {
            position: Vec3::NAN,
            intensity: Vec3::ONE
        }
        .validate()
        .is_err());
        assert!(PointLight {
            position: Vec3::ZERO,
            intensity: -Vec3::ONE
        }
        .validate()
        .is_err());
    }
}
