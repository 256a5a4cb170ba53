//! End to end: thread-count independence through `render::render`, and the built `lumiere` binary
//! on the Cornell box (outputs, `--stats` JSON, a bad `--direct` name).

use glam::Vec3;
use lumiere::accel::{EmbreeOptions, EmbreeTracer};
use lumiere::integrator::{Context, DirectMethod, Settings, ALL_METHODS};
use lumiere::render::{render, RenderOptions};
use lumiere::scene::{load_obj, Camera, LoadOptions};
use std::path::Path;
use std::process::Command;
use std::sync::Arc;

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.toml");
const OBJ: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.obj");

#[test]
fn same_seed_same_image_with_one_and_two_threads() {
    let scene = load_obj(Path::new(OBJ), &LoadOptions::default()).unwrap();
    let tracer = EmbreeTracer::build(Arc::clone(&scene.mesh), &EmbreeOptions::default()).unwrap();
    let camera = Camera::look_at(
        Vec3::new(278.0, 273.0, -800.0),
        Vec3::new(278.0, 273.0, 0.0),
        Vec3::Y,
        39.3077,
        40,
        36, // not a multiple of the 16-pixel tile: partial tiles too
    )
    .unwrap();
    for direct in [
        DirectMethod::Area,
        DirectMethod::FibonacciRotated,
        DirectMethod::Uniform,
    ] {
        let settings = Settings {
            direct,
            samples: 4,
            seed: 42,
            ..Settings::default()
        };
        let ctx = Context::new(&scene, &tracer, settings);
        let run = |threads| {
            let opts = RenderOptions {
                samples: 0..3,
                spp: 3,
                crop: None,
                threads: Some(threads),
                progress: false,
                ..Default::default()
            };
            render(&ctx, &camera, &opts, None).unwrap()
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(b.threads, 2);
        assert!(
            a.film.sums().iter().any(|s| s.x > 0.0),
            "{direct}: black image"
        );
        let same = a.film.sums().iter().zip(b.film.sums()).all(|(x, y)| {
            x.x.to_bits() == y.x.to_bits()
                && x.y.to_bits() == y.y.to_bits()
                && x.z.to_bits() == y.z.to_bits()
        });
        assert!(same, "{direct}: 1 and 2 threads differ");
        assert_eq!(a.film.counts(), b.film.counts());
        assert_eq!(a.stats, b.stats);
        // A different seed changes the image (the test would pass trivially otherwise).
        let other = Context::new(
            &scene,
            &tracer,
            Settings {
                direct,
                samples: 4,
                seed: 43,
                ..Settings::default()
            },
        );
        let opts = RenderOptions {
            samples: 0..3,
            spp: 3,
            crop: None,
            threads: Some(2),
            progress: false,
            ..Default::default()
        };
        let c = render(&other, &camera, &opts, None).unwrap();
        assert_ne!(
            a.film.sums(),
            c.film.sums(),
            "{direct}: the seed has no effect"
        );
    }
}

fn lumiere() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lumiere"))
}

#[test]
fn cli_renders_the_cornell_box_with_stats() {
    let dir = std::env::temp_dir().join(format!("lumiere-direct-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (png, exr, json) = (dir.join("x.png"), dir.join("x.exr"), dir.join("s.json"));
    let out = lumiere()
        .args([
            "render",
            SCENE,
            "--direct",
            "area",
            "--samples",
            "4",
            "--spp",
            "2",
        ])
        .args(["--size", "64x64", "--threads", "2", "--quiet"])
        .arg("--out")
        .arg(&png)
        .arg("--out")
        .arg(&exr)
        .arg("--stats")
        .arg(&json)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [&png, &exr, &json] {
        assert!(
            std::fs::metadata(f).map(|m| m.len() > 0).unwrap_or(false),
            "{} missing",
            f.display()
        );
    }
    let img = lumiere::film::read_image(&exr).unwrap();
    assert_eq!((img.width, img.height), (64, 64));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v["rays"].as_u64().unwrap() > 0, "{v}");
    assert_eq!(v["film_rejected_samples"].as_u64(), Some(0), "{v}");
    assert_eq!(
        v["counters"]["camera_rays"].as_u64(),
        Some(64 * 64 * 2),
        "{v}"
    );
    assert!(v["counters"]["shadow_rays"].as_u64().unwrap() > 0, "{v}");
    assert!(v["mrays_per_second"].as_f64().unwrap() > 0.0, "{v}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn cli_rejects_an_unknown_estimator_and_lists_the_names() {
    let dir = std::env::temp_dir().join(format!("lumiere-direct-cli-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = lumiere()
        .args([
            "render", SCENE, "--direct", "fibonaci", "--size", "8x8", "--spp", "1", "--quiet",
        ])
        .arg("--out")
        .arg(dir.join("bad.png"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    for name in ALL_METHODS.map(DirectMethod::name) {
        assert!(err.contains(name), "stderr does not list {name}: {err}");
    }
    assert!(!dir.join("bad.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
