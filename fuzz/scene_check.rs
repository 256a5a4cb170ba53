//! The scene-loader check shared by the fuzz target (`fuzz_targets/scene_loader.rs`) and the
//! stable regression test over the committed corpus (`tests/fuzz_seeds.rs` of the main crate).
//!
//! The input is split at the first two NUL bytes into OBJ text, MTL text and TOML text (missing
//! parts are empty). The MTL text is written to `m.mtl` in `dir`, so an OBJ that says
//! `mtllib m.mtl` reads it through the real file path; the TOML is parsed as a scene file and its
//! lights, emission and camera are applied. Any `Err` is fine; a panic, an abort or a scene that
//! breaks the loader's promises (finite bounds and normals, at least one triangle, a material per
//! triangle, finite emitter power) is a finding.

use glam::Vec3;
use lumiere::integrator::DirectMethod;
use lumiere::sampling::OnbKind;
use lumiere::scene::{load_obj_str, Camera, LoadOptions, SceneFile};
use std::path::Path;

/// Loads one fuzz input; panics on a broken promise.
pub fn check(data: &[u8], dir: &Path) {
    let mut parts = data.splitn(3, |&b| b == 0);
    let obj = String::from_utf8_lossy(parts.next().unwrap_or_default());
    let mtl = parts.next().unwrap_or_default();
    let toml_text = String::from_utf8_lossy(parts.next().unwrap_or_default());
    std::fs::write(dir.join("m.mtl"), mtl).expect("writing m.mtl");

    let mut opts = LoadOptions::default();
    if let Ok(file) = SceneFile::parse(&toml_text, &dir.join("s.toml")) {
        opts = file.load_options();
        let c = &file.camera;
        let r = &file.render;
        let _ = Camera::look_at(
            Vec3::from(c.eye.unwrap_or([0.0, 0.0, -1.0])),
            Vec3::from(c.look_at.unwrap_or([0.0; 3])),
            Vec3::from(c.up.unwrap_or([0.0, 1.0, 0.0])),
            c.fov.unwrap_or(40.0),
            r.width.unwrap_or(8).min(1 << 15),
            r.height.unwrap_or(8).min(1 << 15),
        );
        if let Some(d) = &r.direct {
            let _ = d.parse::<DirectMethod>();
        }
        if let Some(o) = &r.onb {
            let _ = o.parse::<OnbKind>();
        }
    }
    if let Ok(scene) = load_obj_str(&obj, &dir.join("s.obj"), &opts) {
        assert!(scene.triangle_count() > 0);
        assert!(scene.bounds_min.is_finite() && scene.bounds_max.is_finite());
        for prim in 0..scene.triangle_count() as u32 {
            let _ = scene.material_of(prim);
            assert!(scene.geometric_normal(prim).is_finite());
        }
        for e in &scene.emitters {
            assert!(e.power().is_finite() && e.power() >= 0.0);
        }
    }
}
