//! Loading the many-mesh form of a scene file: each distinct mesh file once (through
//! [`load_mesh`], so OBJ or PLY by its extension), one material list for all of them, one instance per placement
//! (pbrt-v4 §7.1.4), then [`Scene::instanced`].
//!
//! Materials are the meshes' own (mesh after mesh, each mesh's indices offset into the list) and
//! then the scene file's `[[material]]` tables. `[[emit]]` and `--emit` apply to every material of
//! their name after that, and name a material of some mesh or table or fail. A placement's
//! `material` override is looked up among the `[[material]]` tables first, then among the
//! placement's mesh's own materials (the last definition of a name wins in both).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use super::assemble::{is_light_warning, MeshPart, Placement};
use super::file::SceneFile;
use super::material::Material;
use super::obj::{apply_emit, LoadOptions};
use super::{load_mesh, Scene, SceneError};
use crate::geometry::Transform;

/// Loads the scene a scene file describes: its `obj` through [`load_mesh`], or its
/// `[[mesh]]` tables as instances. `opts` are the file's lights and emission overrides with the
/// command line's added ([`SceneFile::load_options`] and more).
pub fn load_scene_file(file: &SceneFile, opts: &LoadOptions) -> Result<Scene, SceneError> {
    if file.obj.is_some() {
        return load_mesh(&file.obj_path(), opts);
    }
    // Meshes are loaded without the scene's lights and emission overrides: those apply to the
    // whole scene below.
    let mesh_opts = LoadOptions {
        parser: opts.parser,
        ..LoadOptions::default()
    };
    let mut parts: Vec<MeshPart> = Vec::new();
    let mut mesh_materials: Vec<(usize, usize)> = Vec::new();
    let mut materials: Vec<Material> = Vec::new();
    let mut warnings = Vec::new();
    let mut index_of: HashMap<PathBuf, u32> = HashMap::new();
    let mut mesh_of_spec = Vec::with_capacity(file.meshes.len());
    for spec in &file.meshes {
        let path = file.dir.join(&spec.file);
        // Two spellings of one file are one mesh.
        let key = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        if let Some(&k) = index_of.get(&key) {
            mesh_of_spec.push(k);
            continue;
        }
        let loaded = load_mesh(&path, &mesh_opts)?;
        let base = materials.len();
        let k = u32::try_from(parts.len())
            .map_err(|_| SceneError::Invalid("too many mesh files".into()))?;
        parts.push(MeshPart {
            mesh: Arc::clone(&loaded.mesh),
            material_base: u32::try_from(base)
                .map_err(|_| SceneError::Invalid("too many materials".into()))?,
        });
        mesh_materials.push((base, loaded.materials.len()));
        warnings.extend(loaded.warnings.into_iter().filter(|w| !is_light_warning(w)));
        materials.extend(loaded.materials);
        index_of.insert(key, k);
        mesh_of_spec.push(k);
    }
    let scene_base = materials.len();
    for (j, m) in file.materials.iter().enumerate() {
        if file.materials[j + 1..]
            .iter()
            .any(|later| later.name == m.name)
        {
            warnings.push(format!(
                "[[material]] {:?} is defined twice; the last definition is used",
                m.name
            ));
        }
        materials.push(m.to_material());
    }
    apply_emit(&mut materials, &opts.emit)?;

    let mut placements = Vec::new();
    for (spec, &mesh) in file.meshes.iter().zip(&mesh_of_spec) {
        let (base, count) = mesh_materials[mesh as usize];
        for (k, inst) in spec.instances.iter().enumerate() {
            let where_ = || format!("mesh {} (instance {k})", spec.file.display());
            let transform = Transform::new(inst.transform * spec.transform)
                .map_err(|e| SceneError::Invalid(format!("{}: {e}", where_())))?;
            let material = match inst.material.as_ref().or(spec.material.as_ref()) {
                None => None,
                Some(name) => {
                    let scene_level = materials[scene_base..]
                        .iter()
                        .rposition(|m| &m.name == name)
                        .map(|j| scene_base + j);
                    let own = || {
                        materials[base..base + count]
                            .iter()
                            .rposition(|m| &m.name == name)
                            .map(|j| base + j)
                    };
                    let index =
                        scene_level
                            .or_else(own)
                            .ok_or_else(|| SceneError::UnknownMaterial {
                                name: name.clone(),
                                available: materials[scene_base..]
                                    .iter()
                                    .chain(&materials[base..base + count])
                                    .map(|m| m.name.clone())
                                    .collect(),
                            })?;
                    Some(index as u32)
                }
            };
            placements.push(Placement {
                mesh,
                transform,
                material,
            });
        }
    }
    Scene::instanced(
        parts,
        placements,
        materials,
        opts.point_lights.clone(),
        warnings,
    )
}

impl SceneFile {
    /// Loads the scene: the mesh file, or every `[[mesh]]` placed as instances (see
    /// [`load_scene_file`]); `opts` as [`SceneFile::load_options`] gives them, with any
    /// command-line additions. (Here rather than in the file module, which then needs nothing of
    /// this one.)
    pub fn load_scene(&self, opts: &LoadOptions) -> Result<Scene, SceneError> {
        load_scene_file(self, opts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::test_util::TempDir;
    use glam::Vec3;
    use std::path::Path;

    const QUAD: &str =
        "mtllib q.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl white\nf 1 2 3 4\n";
    const MTL: &str = "newmtl white\nKd 0.8 0.8 0.8\nnewmtl lamp\nKe 2 2 2\n";

    fn load(dir: &TempDir, toml: &str) -> Result<Scene, SceneError> {
        let p = dir.write("s.toml", toml);
        let f = SceneFile::load(&p)?;
        load_scene_file(&f, &f.load_options())
    }

    #[test]
    fn one_file_is_loaded_once_and_placed_many_times() {
        let dir = TempDir::new("compose");
        dir.write("q.obj", QUAD);
        dir.write("q.mtl", MTL);
        let s = load(
            &dir,
            "[[mesh]]\nfile = \"q.obj\"\n[[mesh.instance]]\ntranslate = [0, 0, 1]\n\
             [[mesh.instance]]\nscale = [2, 1, 1]\nmaterial = \"lamp\"\n\
             [[mesh]]\nfile = \"./q.obj\"\nrotate = [90, 0, 0]\n",
        )
        .unwrap();
        assert_eq!(s.geometry.meshes.len(), 1, "two spellings of one file");
        assert_eq!(s.geometry.instances.len(), 3);
        assert_eq!(s.triangle_count(), 2);
        assert_eq!(s.instanced_triangle_count(), 6);
        // Only the overridden placement emits: its two triangles, of twice the area.
        assert_eq!(s.emitters.len(), 2);
        assert!(s.emitters.iter().all(|e| e.instance == 1 && e.area == 1.0));
        assert_eq!(s.emitter_index_at(1, 1), Some(1));
        assert_eq!(s.emitter_index_at(0, 1), None);
        assert_eq!(s.material_at(0, 0).name, "white");
        assert_eq!(s.material_at(1, 0).name, "lamp");
        // The third placement stands the quad up: y → z.
        let c = s.world_triangle(2, 0)[2];
        assert!((c - Vec3::new(1.0, 0.0, 1.0)).length() < 1e-6, "{c}");
        assert!(
            (s.bounds_max - Vec3::new(2.0, 1.0, 1.0)).length() < 1e-5,
            "{}",
            s.bounds_max
        );
        assert!(
            !s.warnings.iter().any(|w| w.contains("black")),
            "{:?}",
            s.warnings
        );
    }

    #[test]
    fn ply_and_obj_meshes_mix_and_keep_their_vertex_colours() {
        let dir = TempDir::new("compose-ply");
        dir.write("q.obj", QUAD);
        dir.write("q.mtl", MTL);
        dir.write(
            "c.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
             element face 1\nproperty list uchar int vertex_indices\nend_header\n\
             0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n",
        );
        let s = load(
            &dir,
            "[[material]]\nname = \"glow\"\nke = [1, 1, 1]\n\
             [[mesh]]\nfile = \"q.obj\"\n[[mesh]]\nfile = \"c.ply\"\n\
             [[mesh.instance]]\ntranslate = [0, 0, 2]\n[[mesh.instance]]\nscale = 2\n\
             material = \"glow\"\n",
        )
        .unwrap();
        assert_eq!(s.geometry.meshes.len(), 2);
        assert_eq!(s.geometry.instances.len(), 3);
        let ply = &s.geometry.meshes[1];
        assert_eq!(ply.colors().map(<[Vec3]>::len), Some(3));
        // The PLY's default material follows the OBJ's two; the override is the table's.
        assert_eq!(s.material_index_at(1, 0), 2);
        assert_eq!(s.material_at(2, 0).name, "glow");
        assert_eq!(s.emitters.len(), 1);
        assert_eq!((s.emitters[0].instance, s.emitters[0].area), (2, 2.0));
    }

    #[test]
    fn scene_materials_emit_and_errors() {
        let dir = TempDir::new("compose-err");
        dir.write("q.obj", QUAD);
        dir.write("q.mtl", MTL);
        let s = load(
            &dir,
            "[[material]]\nname = \"white\"\nkd = [0.1, 0.2, 0.3]\n\
             [[emit]]\nmaterial = \"white\"\nradiance = [1, 1, 1]\n\
             [[mesh]]\nfile = \"q.obj\"\nmaterial = \"white\"\n",
        )
        .unwrap();
        // The scene-level "white" wins over the MTL's, and --emit reaches both.
        assert_eq!(s.material_at(0, 0).kd, Vec3::new(0.1, 0.2, 0.3));
        assert_eq!(s.emitters.len(), 2);
        let e = load(&dir, "[[mesh]]\nfile = \"q.obj\"\nmaterial = \"marble\"\n").unwrap_err();
        assert!(
            matches!(&e, SceneError::UnknownMaterial { name, available } if name == "marble"
                && available.contains(&"lamp".to_string())),
            "{e}"
        );
        let e = load(&dir, "[[mesh]]\nfile = \"gone.obj\"\n").unwrap_err();
        assert!(
            matches!(&e, SceneError::Io { path, .. } if path.ends_with("gone.obj")),
            "{e}"
        );
        // A composite that single precision cannot hold.
        let e = load(
            &dir,
            "[[mesh]]\nfile = \"q.obj\"\nscale = 1e30\n[[mesh.instance]]\nscale = 1e30\n",
        )
        .unwrap_err();
        assert!(e.to_string().contains("instance 0"), "{e}");
        assert!(Path::new(&dir.path()).is_dir());
    }
}
