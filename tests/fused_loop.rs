//! The fused path loop (`--loop fused`) renders the staged loop's image: each lane draws its
//! random numbers in the staged loop's order and runs the same one-sample code, so the images
//! agree up to float rounding (relMSE ≤ 1e-10, where a single wrong sample or a shifted random
//! number would give ~1e-3 and more at these sample counts) and every stats counter is equal.
//! Over the Cornell box, the glossy box, the point-light box and the instanced scene; MIS at
//! depth 1 and 5, area at depth 5; the lecture's direction estimators; every instruction set
//! this CPU has (16, 8 and 1 lanes); Embree and obvhs; crop and sample-range parts.

#[path = "common/temp_dir.rs"]
mod temp_dir;

use std::process::{Command, Output};
use temp_dir::TempDir;

const SCENES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
/// Float rounding only: differently ordered sums of the same terms.
const MAX_REL_MSE: f64 = 1e-10;

fn lumiere(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lumiere"))
        .args(args)
        .output()
        .expect("running lumiere")
}

/// Renders with `--loop path_loop` and returns the image's path and the stats JSON.
fn render(dir: &TempDir, tag: &str, args: &[&str], path_loop: &str) -> (String, serde_json::Value) {
    let (exr, json) = (
        dir.path(&format!("{tag}-{path_loop}.exr")),
        dir.path("s.json"),
    );
    let mut all = vec!["render", "-q", "--loop", path_loop, "--threads", "2"];
    all.extend(args);
    all.extend([
        "--out",
        exr.to_str().unwrap(),
        "--stats",
        json.to_str().unwrap(),
    ]);
    let o = lumiere(&all);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["path_loop"]["used"], path_loop, "{args:?}: {v}");
    (exr.to_str().unwrap().to_owned(), v)
}

/// The fused and staged images of `args` agree within rounding, with equal counters.
fn same(dir: &TempDir, tag: &str, args: &[&str]) {
    let (fused, f) = render(dir, tag, args, "fused");
    let (staged, s) = render(dir, tag, args, "staged");
    assert_eq!(f["counters"], s["counters"], "{args:?}");
    assert!(s["rays"].as_u64().unwrap() > 0);
    let o = lumiere(&["compare", &fused, &staged, "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rel_mse = c["rel_mse"].as_f64().unwrap();
    assert!(rel_mse <= MAX_REL_MSE, "{args:?}: relMSE {rel_mse:e}");
}

fn scene(name: &str) -> String {
    format!("{SCENES}/{name}")
}

#[test]
fn fused_equals_staged_on_every_scene_and_estimator() {
    let dir = TempDir::new("fused-loop", "scenes");
    let size = ["--size", "48x48", "--spp", "4"];
    let configs: [&[&str]; 3] = [
        &["--direct", "mis", "--samples", "1", "--max-depth", "1"],
        &["--direct", "mis", "--samples", "1", "--max-depth", "5"],
        &["--direct", "area", "--samples", "1", "--max-depth", "5"],
    ];
    for name in [
        "cornell-box.toml",
        "cornell-box-glossy.toml",
        "cornell-box-point-light.toml",
        "cornell-instances.toml",
    ] {
        let s = scene(name);
        for (i, c) in configs.iter().enumerate() {
            let mut args = vec![s.as_str()];
            args.extend(size);
            args.extend(*c);
            same(&dir, &format!("{name}-{i}"), &args);
        }
    }
    // The point-light box without roulette (the peers' row), N > 1, and the scene file's own
    // settings (area, 16 light points).
    let point = scene("cornell-box-point-light.toml");
    let mut args = vec![
        point.as_str(),
        "--russian-roulette",
        "off",
        "--max-depth",
        "5",
    ];
    args.extend(["--direct", "area", "--samples", "1"]);
    args.extend(size);
    same(&dir, "point-rr-off", &args);
    let cb = scene("cornell-box.toml");
    for direct in [
        "mis",
        "solid-angle",
        "area",
        "grid",
        "fibonacci-rotated",
        "uniform",
        "cosine",
    ] {
        let mut args = vec![
            cb.as_str(),
            "--direct",
            direct,
            "--samples",
            "4",
            "--max-depth",
            "3",
        ];
        args.extend(["--size", "32x32", "--spp", "2"]);
        same(&dir, direct, &args);
    }
    let mut args = vec![cb.as_str()];
    args.extend(size);
    same(&dir, "scene-file", &args);
}

#[test]
fn fused_equals_staged_for_every_width_backend_sampler_and_part() {
    let dir = TempDir::new("fused-loop", "widths");
    let cb = scene("cornell-box-glossy.toml");
    let base = [
        cb.as_str(),
        "--size",
        "40x24",
        "--spp",
        "4",
        "--direct",
        "mis",
        "--samples",
        "1",
        "--max-depth",
        "5",
    ];
    let probe = dir.path("probe.png");
    let probe = probe.to_str().unwrap();
    let simd: Vec<&str> = ["scalar", "avx2", "avx512"]
        .into_iter()
        .filter(|isa| {
            let args = [
                "render", &cb, "--size", "4x4", "--spp", "1", "-q", "--out", probe,
            ];
            lumiere(&[&args[..], &["--simd", isa]].concat())
                .status
                .success()
        })
        .collect();
    assert!(simd.contains(&"scalar"));
    for isa in &simd {
        let mut args = base.to_vec();
        args.extend(["--simd", isa]);
        same(&dir, isa, &args);
    }
    for extra in [
        &["--accel", "obvhs"][..],
        &["--sampler", "independent"],
        &["--sampler", "sobol"],
        &["--crop", "5,3,31,20"],
        &["--sample-range", "1..3"],
        &["--error-batches", "2"],
    ] {
        let mut args = base.to_vec();
        args.extend(extra);
        same(&dir, &extra.join("_").replace(['.', ','], "-"), &args);
    }
}
