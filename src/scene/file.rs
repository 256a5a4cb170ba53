//! `.toml` scene files: an OBJ file plus camera, render settings and extra lights.
//!
//! ```toml
//! obj = "cornell-box.obj"            # required; relative to the .toml file's directory
//! [camera]
//! eye = [278, 273, -800]
//! look_at = [278, 273, 0]
//! up = [0, 1, 0]
//! fov = 39.3077                      # vertical, degrees
//! [render]
//! width = 512
//! height = 512
//! spp = 16
//! seed = 0
//! direct = "area"                    # estimator name, parsed by the integrator
//! samples = 16
//! max_depth = 1
//! onb = "duff"
//! sampler = "zsobol"                # independent, sobol or zsobol
//! [[point_light]]
//! position = [278, 500, 279]
//! intensity = [1000, 1000, 1000]
//! [[emit]]
//! material = "light"
//! radiance = [17, 12, 4]
//! ```
//! Every field but `obj` is optional; unknown keys are errors (naming the key and line).

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;

use super::light::PointLight;
use super::obj::LoadOptions;
use super::SceneError;

/// A parsed scene file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// The OBJ file, as written (see [`SceneFile::obj_path`]).
    pub obj: PathBuf,
    #[serde(default)]
    pub camera: CameraSpec,
    #[serde(default)]
    pub render: RenderSpec,
    #[serde(default, rename = "point_light")]
    pub point_lights: Vec<PointLightSpec>,
    #[serde(default)]
    pub emit: Vec<EmitSpec>,
    /// The directory of the .toml file (empty if it has none).
    #[serde(skip)]
    pub dir: PathBuf,
}

/// `[camera]`; missing fields are left to the command line's defaults.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    pub eye: Option<[f32; 3]>,
    pub look_at: Option<[f32; 3]>,
    pub up: Option<[f32; 3]>,
    /// Vertical field of view in degrees.
    pub fov: Option<f32>,
}

/// `[render]`; estimator and frame names stay strings, parsed by the integrator.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RenderSpec {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub spp: Option<u32>,
    pub seed: Option<u64>,
    pub direct: Option<String>,
    pub samples: Option<u32>,
    pub max_depth: Option<u32>,
    pub onb: Option<String>,
    /// Sampler name, parsed by the sampling module.
    pub sampler: Option<String>,
}

/// `[[point_light]]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PointLightSpec {
    pub position: [f32; 3],
    pub intensity: [f32; 3],
}

/// `[[emit]]`: like `--emit MATERIAL=R,G,B`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EmitSpec {
    pub material: String,
    pub radiance: [f32; 3],
}

impl SceneFile {
    /// Reads and parses a scene file.
    pub fn load(path: &Path) -> Result<SceneFile, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut file = Self::parse(&text, path)?;
        file.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(file)
    }

    /// Parses scene-file text; `path` is only used in messages (the directory stays empty).
    pub fn parse(text: &str, path: &Path) -> Result<SceneFile, SceneError> {
        toml::from_str(text).map_err(|e: toml::de::Error| SceneError::Toml {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })
    }

    /// The OBJ file's path, resolved against the scene file's directory (absolute paths stay).
    pub fn obj_path(&self) -> PathBuf {
        self.dir.join(&self.obj)
    }

    /// The `[[emit]]` and `[[point_light]]` entries as load options (checked when loading).
    pub fn load_options(&self) -> LoadOptions {
        LoadOptions {
            emit: self
                .emit
                .iter()
                .map(|e| (e.material.clone(), Vec3::from(e.radiance)))
                .collect(),
            point_lights: self
                .point_lights
                .iter()
                .map(|l| PointLight {
                    position: Vec3::from(l.position),
                    intensity: Vec3::from(l.intensity),
                })
                .collect(),
            ..Default::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::test_util::TempDir;

    #[test]
    fn committed_cornell_box_toml() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml");
        let f = SceneFile::load(&path).unwrap();
        assert!(f.obj_path().is_file(), "{}", f.obj_path().display());
        assert_eq!(f.camera.eye, Some([278.0, 273.0, -800.0]));
        assert_eq!(f.camera.look_at, Some([278.0, 273.0, 0.0]));
        assert_eq!(f.camera.up, Some([0.0, 1.0, 0.0]));
        let expected_fov = 2.0 * (0.0125f32 / 0.035).atan().to_degrees();
        assert!((f.camera.fov.unwrap() - expected_fov).abs() < 1e-3);
        let r = &f.render;
        assert_eq!(
            (r.width, r.height, r.spp, r.seed),
            (Some(512), Some(512), Some(16), Some(0))
        );
        assert_eq!(
            (r.direct.as_deref(), r.samples, r.max_depth),
            (Some("area"), Some(16), Some(1))
        );
        assert!(f.point_lights.is_empty() && f.emit.is_empty());
    }

    #[test]
    fn lights_and_paths_relative_to_the_file() {
        let dir = TempDir::new("toml");
        let p = dir.write(
            "s.toml",
            "obj = \"sub/m.obj\"\n[[point_light]]\nposition = [1, 2, 3]\nintensity = [4, 5, 6]\n\
             [[emit]]\nmaterial = \"lamp\"\nradiance = [1, 1, 1]\n",
        );
        let f = SceneFile::load(&p).unwrap();
        assert_eq!(f.obj_path(), dir.path().join("sub/m.obj"));
        let o = f.load_options();
        assert_eq!(
            o.point_lights,
            vec![PointLight {
                position: Vec3::new(1.0, 2.0, 3.0),
                intensity: Vec3::new(4.0, 5.0, 6.0)
            }]
        );
        assert_eq!(o.emit, vec![("lamp".to_string(), Vec3::ONE)]);
    }

    #[test]
    fn unknown_key_is_an_error_naming_key_and_line() {
        let e = SceneFile::parse(
            "obj = \"a.obj\"\n[camera]\neye = [0, 0, 0]\nfocal = 3\n",
            Path::new("x.toml"),
        )
        .unwrap_err();
        let SceneError::Toml { message, path } = e else {
            panic!("expected a TOML error")
        };
        assert_eq!(path, Path::new("x.toml"));
        assert!(message.contains("focal"), "{message}");
        assert!(message.contains("line 4"), "{message}");
    }

    #[test]
    fn missing_obj_and_bad_types_are_errors() {
        assert!(matches!(
            SceneFile::parse("[render]\nspp = 4\n", Path::new("x")),
            Err(SceneError::Toml { .. })
        ));
        let e = SceneFile::parse("obj = \"a\"\n[render]\nspp = \"many\"\n", Path::new("x"))
            .unwrap_err();
        assert!(e.to_string().contains("spp"), "{e}");
        assert!(matches!(
            SceneFile::load(Path::new("/nonexistent/x.toml")),
            Err(SceneError::Io { .. })
        ));
    }
}
