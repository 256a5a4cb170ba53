//! The Embree build for large meshes: the `auto` policy (Morton + compact from
//! `LARGE_MESH_TRIANGLES` on, `high` below), its overrides on the command line, the settings
//! `--stats` records, and that `low` really reaches Embree's Morton builder.

use lumiere::accel::{auto_build, gen, EmbreeOptions, EmbreeTracer, LARGE_MESH_TRIANGLES};
use lumiere::embree::{BuildQuality, SceneFlags};
use std::process::Command;
use std::sync::Arc;

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.toml");

#[test]
fn auto_switches_to_the_large_mesh_build_at_the_threshold() {
    let below = LARGE_MESH_TRIANGLES - 1;
    assert_eq!(auto_build(0, None, None), (BuildQuality::High, false));
    assert_eq!(auto_build(below, None, None), (BuildQuality::High, false));
    assert_eq!(
        auto_build(LARGE_MESH_TRIANGLES, None, None),
        (BuildQuality::Low, true)
    );
    assert_eq!(
        auto_build(14_000_000, None, None),
        (BuildQuality::Low, true)
    );
}

#[test]
fn explicit_settings_win_over_auto() {
    let large = LARGE_MESH_TRIANGLES * 4;
    assert_eq!(
        auto_build(large, Some(BuildQuality::Medium), None),
        (BuildQuality::Medium, true)
    );
    assert_eq!(
        auto_build(large, None, Some(false)),
        (BuildQuality::Low, false)
    );
    assert_eq!(
        auto_build(10, Some(BuildQuality::Low), Some(true)),
        (BuildQuality::Low, true)
    );
    assert_eq!(auto_build(10, None, Some(true)), (BuildQuality::High, true));
}

fn bvh_bytes(mesh: &Arc<lumiere::geometry::TriangleMesh>, quality: BuildQuality) -> usize {
    let options = EmbreeOptions {
        quality,
        flags: SceneFlags {
            compact: false,
            robust: true,
        },
        ..EmbreeOptions::default()
    };
    EmbreeTracer::build(Arc::clone(mesh), &options)
        .unwrap()
        .memory_bytes()
}

/// At scene quality `low` Embree 3 builds a two-level BVH whose per-mesh builder follows the
/// *geometry's* quality: left at its default (`medium`) that is the same binned SAH build as
/// `medium`, byte for byte; set to `low` too it is the Morton builder, whose BVH differs.
#[test]
fn low_quality_reaches_the_morton_builder() {
    let mesh = Arc::new(gen::displaced_sphere(50_000));
    let low = bvh_bytes(&mesh, BuildQuality::Low);
    let medium = bvh_bytes(&mesh, BuildQuality::Medium);
    assert!(low > 0 && medium > 0);
    assert_ne!(
        low, medium,
        "a low-quality build has exactly the size of the SAH build: not the Morton builder"
    );
}

fn render_stats(extra: &[&str]) -> serde_json::Value {
    let dir = std::env::temp_dir().join(format!(
        "lumiere-large-mesh-build-{}-{}",
        std::process::id(),
        extra.join("_").replace(['=', '-'], "")
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let stats = dir.join("s.json");
    let out = Command::new(env!("CARGO_BIN_EXE_lumiere"))
        .args(["render", SCENE, "--size", "8x8", "--spp", "1", "-q", "-o"])
        .arg(dir.join("i.pfm"))
        .arg("--stats")
        .arg(&stats)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{extra:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    json["embree_build"].clone()
}

#[test]
fn stats_record_the_resolved_embree_build() {
    let expect = |q: &str, compact: bool, robust: bool| serde_json::json!({ "quality": q, "compact": compact, "robust": robust });
    // The Cornell box is far below the threshold: the old default (high, not compact, robust).
    assert_eq!(render_stats(&[]), expect("high", false, true));
    assert_eq!(
        render_stats(&["--embree-quality", "low", "--embree-compact"]),
        expect("low", true, true)
    );
    assert_eq!(
        render_stats(&["--embree-compact=on", "--embree-robust", "off"]),
        expect("high", true, false)
    );
    assert_eq!(
        render_stats(&["--embree-quality", "medium", "--embree-compact=off"]),
        expect("medium", false, true)
    );
    assert_eq!(
        render_stats(&["--embree-quality=auto", "--embree-compact=auto"]),
        expect("high", false, true)
    );
}

#[test]
fn bad_embree_settings_are_refused() {
    for (args, message) in [
        (&["--embree-compact=maybe"][..], "--embree-compact"),
        (&["--embree-quality", "fast"][..], "--embree-quality"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_lumiere"))
            .args(["render", SCENE, "--size", "8x8", "--spp", "1", "-q"])
            .arg("-o")
            .arg(std::env::temp_dir().join(format!(
                "lumiere-large-mesh-build-refused-{}.pfm",
                std::process::id()
            )))
            .args(args)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?} was accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{args:?}: {err}");
    }
}
