//! Materials: a diffuse albedo `kd`, a glossy (Phong) albedo `ks` with exponent `ns`, and an emitted
//! radiance `ke`, as the MTL format names them.

use glam::Vec3;

/// The albedo of the material given to faces without one, and of every face when the `.mtl` file is
/// missing: a mid grey.
pub const DEFAULT_KD: f32 = 0.5;

/// The name of that default material.
pub const DEFAULT_MATERIAL_NAME: &str = "(default)";

/// A surface material. All colours are linear RGB.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Diffuse albedo (MTL `Kd`).
    pub kd: Vec3,
    /// Specular albedo (MTL `Ks`).
    pub ks: Vec3,
    /// Phong exponent (MTL `Ns`), at least 0.
    pub ns: f32,
    /// Emitted radiance (MTL `Ke`), the same in every direction on the emitting side.
    pub ke: Vec3,
}

impl Material {
    /// A black, non-emissive material with the given name.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            kd: Vec3::ZERO,
            ks: Vec3::ZERO,
            ns: 0.0,
            ke: Vec3::ZERO,
        }
    }

    /// The grey material used where a face has no material.
    pub fn default_grey() -> Self {
        Self {
            kd: Vec3::splat(DEFAULT_KD),
            ..Self::new(DEFAULT_MATERIAL_NAME)
        }
    }

    /// True if the material emits light (some channel of `ke` is positive).
    pub fn is_emissive(&self) -> bool {
        self.ke.max_element() > 0.0
    }

    /// True if the material reflects nothing (`kd` and `ks` are zero).
    pub fn is_black(&self) -> bool {
        self.kd == Vec3::ZERO && self.ks == Vec3::ZERO
    }

    /// Enforces energy conservation: if some channel of `kd + ks` exceeds 1, scales `kd` and `ks`
    /// down by the same factor so that the largest channel is 1. Returns a warning if it did.
    pub fn conserve_energy(&mut self) -> Option<String> {
        let max = (self.kd + self.ks).max_element();
        if max > 1.0 {
            let scale = 1.0 / max;
            self.kd *= scale;
            self.ks *= scale;
            Some(format!(
                "material {:?}: Kd + Ks reaches {max} (> 1, reflects more than it receives); \
                 both scaled by {scale}",
                self.name
            ))
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emissive_and_black() {
        let mut m = Material::new("m");
        assert!(m.is_black());
        assert!(!m.is_emissive());
        m.ke = Vec3::new(0.0, 0.1, 0.0);
        assert!(m.is_emissive());
        m.ks = Vec3::X;
        assert!(!m.is_black());
    }

    #[test]
    fn energy_conservation_scales_both() {
        let mut m = Material {
            kd: Vec3::new(0.8, 0.2, 0.2),
            ks: Vec3::new(0.4, 0.0, 0.0),
            ..Material::new("shiny")
        };
        let w = m.conserve_energy();
        assert!(w.is_some_and(|w| w.contains("shiny")));
        assert!(((m.kd + m.ks).max_element() - 1.0).abs() < 1e-6);
        assert!((m.kd.x / m.ks.x - 2.0).abs() < 1e-6);
        let mut ok = Material {
            kd: Vec3::splat(0.5),
            ks: Vec3::splat(0.5),
            ..Material::new("ok")
        };
        assert_eq!(ok.conserve_energy(), None);
        assert_eq!(ok.kd, Vec3::splat(0.5));
    }
}
