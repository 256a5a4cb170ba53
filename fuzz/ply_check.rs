//! The PLY-loader check shared by the fuzz target (`fuzz_targets/ply_loader.rs`) and the stable
//! regression test over the committed corpus (`tests/fuzz_seeds.rs` of the main crate).
//!
//! The input is the whole file: it is written to `s.ply` in `dir` and loaded as `lumiere render`
//! loads it (the parallel reader where the layout allows, else or after it the record reader).
//! Any `Err` is fine; a panic, an abort, or a
//! scene that breaks the loader's promises (at least one triangle, finite bounds and normals,
//! colours in [0, 1], indices in range) is a finding.

use lumiere::scene::{load_mesh, LoadOptions};
use std::path::Path;

/// Loads one fuzz input; panics on a broken promise.
pub fn check(data: &[u8], dir: &Path) {
    let path = dir.join("s.ply");
    std::fs::write(&path, data).expect("writing s.ply");
    if let Ok(scene) = load_mesh(&path, &LoadOptions::default()) {
        assert!(scene.triangle_count() > 0);
        assert!(scene.bounds_min.is_finite() && scene.bounds_max.is_finite());
        let nv = scene.mesh.vertex_count();
        assert!(scene
            .mesh
            .indices()
            .iter()
            .flatten()
            .all(|&i| (i as usize) < nv));
        for prim in 0..scene.triangle_count() as u32 {
            let _ = scene.material_of(prim);
            assert!(scene.geometric_normal(prim).is_finite());
        }
        if let Some(c) = scene.mesh.colors() {
            assert!(c
                .iter()
                .all(|c| c.min_element() >= 0.0 && c.max_element() <= 1.0));
        }
        if let Some(n) = scene.mesh.normals() {
            assert!(n.iter().all(|n| n.is_finite()));
        }
    }
}
