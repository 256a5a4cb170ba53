//! `.toml` scene files: one mesh file, or many meshes placed by instances, plus camera, render
//! settings and extra lights.
//!
//! The one-mesh form names a mesh file (OBJ, or PLY by its extension, as for
//! [`load_mesh`](super::load_mesh)):
//!
//! ```toml
//! obj = "cornell-box.obj"            # relative to the .toml file's directory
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
//!
//! The many-mesh form lists `[[mesh]]` tables instead of `obj` (the two are exclusive); each
//! distinct file is loaded once and shared by every placement of it (instancing):
//!
//! ```toml
//! [[material]]                       # scene-level materials, for overrides
//! name = "granite"
//! kd = [0.4, 0.4, 0.38]              # each of kd, ks, ke defaults to [0, 0, 0], ns to 0
//! ks = [0.05, 0.05, 0.05]
//! ns = 40
//! ke = [0, 0, 0]
//!
//! [[mesh]]
//! file = "floor.obj"                 # placed once; transform keys optional
//! scale = [10, 1, 10]
//!
//! [[mesh]]
//! file = "rock.obj"
//! scale = 0.01                       # the mesh's own transform, applied before each instance's
//! [[mesh.instance]]
//! translate = [1, 0, 2]
//! [[mesh.instance]]
//! translate = [-3, 0, 1]
//! rotate = { axis = [0, 1, 0], degrees = 30 }
//! scale = [1, 2, 1]
//! material = "granite"               # this placement only
//! [[mesh.instance]]
//! matrix = [[1, 0, 0, 4], [0, 1, 0, 0], [0, 0, -1, 0]]   # mirrored in z
//! ```
//!
//! - `file`: a mesh file, relative to the scene file, loaded as `obj` is: OBJ (with its MTL
//!   libraries) or PLY (with its vertex colours), by the extension.
//! - Transform keys (`[[mesh]]` and `[[mesh.instance]]` alike): `translate = [x, y, z]`;
//!   `rotate = [rx, ry, rz]` (degrees about the fixed X, then Y, then Z axis) or
//!   `rotate = { axis = [x, y, z], degrees = a }` (right-handed); `scale = s` or `[sx, sy, sz]`;
//!   or a full `matrix` of three rows of four (optionally a fourth `[0, 0, 0, 1]`), rows as
//!   written, applied to column vectors, not combinable with the other three. Without `matrix`
//!   a table's map is `translate · rotate · scale` (scale first). A placement's object-to-world
//!   map is the instance's map times the mesh's: `world = instance · mesh`. Singular (a zero
//!   scale) and non-finite maps are errors.
//! - `material = "name"` on a `[[mesh]]` (every placement) or a `[[mesh.instance]]` (that one):
//!   every triangle of the placement gets that material instead of its MTL's, looked up first
//!   among the `[[material]]` tables, then among the mesh's own MTL materials. An emissive
//!   override makes every triangle of the placement an emitter.
//! - A `[[mesh]]` without `[[mesh.instance]]` entries is placed once with its own transform; an
//!   explicitly empty list (`instance = []`) is an error. `instance = [{ translate = [...] }, ...]`
//!   is the same list written inline.
//! - `[[emit]]` (and `--emit`) sets `ke` of every material of that name, scene-level or from any
//!   mesh; `[[point_light]]`, `[camera]` and `[render]` are as in the one-mesh form.
//!
//! Unknown keys are errors (naming the key and line), in every table.

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;

use super::light::PointLight;
use super::obj::LoadOptions;
use super::placement::{Rotation, Scale, TransformKeys};
use super::SceneError;

/// A parsed scene file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// The mesh file of the one-mesh form, as written (see [`SceneFile::obj_path`]).
    #[serde(default)]
    pub obj: Option<PathBuf>,
    /// The `[[mesh]]` tables of the many-mesh form.
    #[serde(default, rename = "mesh")]
    pub meshes: Vec<MeshSpec>,
    /// The `[[material]]` tables (many-mesh form only).
    #[serde(default, rename = "material")]
    pub materials: Vec<MaterialSpec>,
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

/// A `[[mesh]]` table, checked: its file, optional material override, its own transform and its
/// placements.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(try_from = "RawMesh")]
pub struct MeshSpec {
    /// The mesh file, as written (relative to the scene file's directory).
    pub file: PathBuf,
    /// The material of every placement without its own.
    pub material: Option<String>,
    /// The mesh's own object-to-scene map (identity without transform keys).
    pub transform: glam::DAffine3,
    /// The `[[mesh.instance]]` entries, or one identity placement when there are none.
    pub instances: Vec<InstanceSpec>,
}

/// A `[[mesh.instance]]` entry, checked.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(try_from = "RawInstance")]
pub struct InstanceSpec {
    /// The placement's map, applied after the mesh's own.
    pub transform: glam::DAffine3,
    pub material: Option<String>,
}

/// A `[[material]]` table; missing colours are black, a missing `ns` 0 (as in MTL files).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub name: String,
    pub kd: Option<[f32; 3]>,
    pub ks: Option<[f32; 3]>,
    pub ns: Option<f32>,
    pub ke: Option<[f32; 3]>,
}

impl MaterialSpec {
    /// The material (its values are checked when the scene is assembled).
    pub fn to_material(&self) -> super::Material {
        let v = |c: Option<[f32; 3]>| Vec3::from(c.unwrap_or([0.0; 3]));
        super::Material {
            name: self.name.clone(),
            kd: v(self.kd),
            ks: v(self.ks),
            ns: self.ns.unwrap_or(0.0),
            ke: v(self.ke),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    file: PathBuf,
    material: Option<String>,
    translate: Option<[f64; 3]>,
    rotate: Option<Rotation>,
    scale: Option<Scale>,
    matrix: Option<Vec<Vec<f64>>>,
    instance: Option<Vec<InstanceSpec>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInstance {
    material: Option<String>,
    translate: Option<[f64; 3]>,
    rotate: Option<Rotation>,
    scale: Option<Scale>,
    matrix: Option<Vec<Vec<f64>>>,
}

impl TryFrom<RawMesh> for MeshSpec {
    type Error = String;
    fn try_from(r: RawMesh) -> Result<Self, String> {
        let keys = TransformKeys {
            translate: r.translate,
            rotate: r.rotate,
            scale: r.scale,
            matrix: r.matrix,
        };
        let transform = keys
            .to_affine()
            .map_err(|e| format!("mesh {}: {e}", r.file.display()))?;
        let instances = match r.instance {
            None => vec![InstanceSpec {
                transform: glam::DAffine3::IDENTITY,
                material: None,
            }],
            Some(list) if list.is_empty() => {
                return Err(format!(
                "mesh {}: the instance list is empty (leave `instance` out to place the mesh once)",
                r.file.display()
            ))
            }
            Some(list) => list,
        };
        Ok(Self {
            file: r.file,
            material: r.material,
            transform,
            instances,
        })
    }
}

impl TryFrom<RawInstance> for InstanceSpec {
    type Error = String;
    fn try_from(r: RawInstance) -> Result<Self, String> {
        let keys = TransformKeys {
            translate: r.translate,
            rotate: r.rotate,
            scale: r.scale,
            matrix: r.matrix,
        };
        Ok(Self {
            transform: keys.to_affine().map_err(|e| format!("instance: {e}"))?,
            material: r.material,
        })
    }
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
        let err = |message: String| SceneError::Toml {
            path: path.to_path_buf(),
            message,
        };
        let file: SceneFile = toml::from_str(text)
            .map_err(|e: toml::de::Error| err(e.to_string().trim_end().to_string()))?;
        match (&file.obj, file.meshes.is_empty()) {
            (Some(_), false) => {
                return Err(err(
                    "give either `obj = \"...\"` or [[mesh]] tables, not both".into(),
                ))
            }
            (None, true) => {
                return Err(err(
                    "missing field `obj`: a scene file names a mesh file (`obj = \"...\"`) or \
                     lists [[mesh]] tables"
                        .into(),
                ))
            }
            _ => {}
        }
        if file.obj.is_some() && !file.materials.is_empty() {
            return Err(err(
                "[[material]] tables need [[mesh]] tables (the one-mesh form takes its materials \
                 from its mesh file; overrides are `material = \"...\"` on a [[mesh]])"
                    .into(),
            ));
        }
        Ok(file)
    }

    /// The mesh file's path, resolved against the scene file's directory (absolute paths stay).
    /// For the many-mesh form, the first mesh's file ([`SceneFile::mesh_paths`] lists them all;
    /// [`SceneFile::load_scene`] loads the whole scene).
    pub fn obj_path(&self) -> PathBuf {
        match (&self.obj, self.meshes.first()) {
            (Some(obj), _) => self.dir.join(obj),
            (None, Some(m)) => self.dir.join(&m.file),
            (None, None) => self.dir.clone(),
        }
    }

    /// Every mesh file the scene reads, resolved as [`SceneFile::obj_path`] is, each once, in
    /// the order of first mention.
    pub fn mesh_paths(&self) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = Vec::new();
        let all = self
            .obj
            .iter()
            .chain(self.meshes.iter().map(|m| &m.file))
            .map(|f| self.dir.join(f));
        for p in all {
            if !out.contains(&p) {
                out.push(p);
            }
        }
        out
    }

    /// Whether this is the many-mesh form.
    pub fn is_instanced(&self) -> bool {
        self.obj.is_none()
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
    fn committed_instances_toml() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-instances.toml");
        let f = SceneFile::load(&path).unwrap();
        assert!(f.is_instanced());
        assert_eq!(f.mesh_paths(), vec![f.obj_path()]);
        assert!(f.obj_path().is_file());
        assert_eq!(f.meshes[0].instances.len(), 3);
        let s = f.load_scene(&f.load_options()).unwrap();
        assert_eq!(s.geometry.meshes.len(), 1);
        assert_eq!(s.geometry.instances.len(), 3);
        let mirrored: Vec<bool> = s
            .geometry
            .instances
            .iter()
            .map(|i| i.transform.is_mirrored())
            .collect();
        assert_eq!(mirrored, vec![false, true, false]);
        assert_eq!(
            s.emitters.len(),
            3 * 2,
            "the ceiling light of each placement"
        );
    }

    #[test]
    fn many_meshes_form() {
        let f = SceneFile::parse(
            "[[material]]\nname = \"m\"\nkd = [0.5, 0.5, 0.5]\n\
             [[mesh]]\nfile = \"a.obj\"\nscale = 2\n\
             [[mesh.instance]]\ntranslate = [1, 0, 0]\nmaterial = \"m\"\n\
             [[mesh]]\nfile = \"b.obj\"\ninstance = [{ scale = [1, 2, 3] }, { rotate = [0, 90, 0] }]\n",
            Path::new("x.toml"),
        )
        .unwrap();
        assert!(f.obj.is_none());
        assert_eq!(f.meshes.len(), 2);
        assert_eq!(
            f.meshes[0].transform,
            glam::DAffine3::from_scale(glam::DVec3::splat(2.0))
        );
        assert_eq!(f.meshes[0].instances[0].material.as_deref(), Some("m"));
        assert_eq!(f.meshes[1].instances.len(), 2);
        assert_eq!(f.materials[0].to_material().kd, Vec3::splat(0.5));
        assert_eq!(
            f.mesh_paths(),
            vec![PathBuf::from("a.obj"), PathBuf::from("b.obj")]
        );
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
