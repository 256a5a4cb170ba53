//! The lane kernels (`--simd auto`, AVX-512 or AVX2 where the CPU has them: packets of 16 or 8
//! paths) render the image of the scalar path (`--simd scalar`, one path at a time) bit for bit:
//! every sampler, the direction and light-sample estimators, direct light and paths, emitters and
//! point lights, whole and cropped windows, uniform and adaptive sampling. On a CPU without AVX2 both are scalar and
//! the test says so.

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "common/temp_dir.rs"]
mod temp_dir;
use temp_dir::TempDir;

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

fn render(out: &Path, simd: &str, args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_lumiere"))
        .arg("render")
        .args(args)
        .args(["--simd", simd, "-q", "--out", out.to_str().unwrap()])
        .output()
        .expect("running lumiere");
    assert!(
        o.status.success(),
        "render {args:?} --simd {simd}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn lanes_render_the_scalar_image() {
    let widest = lumiere::simd::Isa::detect();
    if !widest.has_lanes() {
        eprintln!("this CPU has no AVX2: both renders are scalar");
    }
    let dir = TempDir::new("simd", "lanes");
    let box_ = scene("cornell-box.toml");
    let glossy = scene("cornell-box-glossy.toml");
    let point = scene("cornell-box-point-light.toml");
    let (b, g) = (box_.to_str().unwrap(), glossy.to_str().unwrap());
    let p = point.to_str().unwrap();
    let cases: Vec<Vec<&str>> = vec![
        vec![b, "--direct", "area", "--max-depth", "1"],
        vec![b, "--direct", "mis", "--samples", "2", "--max-depth", "1"],
        vec![b, "--direct", "solid-angle", "--max-depth", "5"],
        vec![g, "--direct", "mis", "--max-depth", "4"],
        vec![
            b,
            "--direct",
            "cosine",
            "--samples",
            "4",
            "--max-depth",
            "1",
        ],
        vec![b, "--direct", "grid", "--samples", "16", "--max-depth", "2"],
        vec![
            b,
            "--direct",
            "fibonacci-rotated",
            "--samples",
            "8",
            "--max-depth",
            "3",
        ],
        vec![
            g,
            "--direct",
            "uniform",
            "--samples",
            "4",
            "--max-depth",
            "3",
        ],
        vec![p, "--direct", "area", "--samples", "2", "--max-depth", "5"],
        vec![b, "--crop", "5,3,41,30", "--max-depth", "3"],
        vec![
            g,
            "--target-error",
            "0.3",
            "--min-spp",
            "8",
            "--max-spp",
            "32",
        ],
        vec![b, "--error-batches", "4", "--spp", "12", "--max-depth", "2"],
    ];
    for sampler in ["independent", "sobol", "zsobol"] {
        for case in &cases {
            let mut args = case.clone();
            if !args.contains(&"--spp") && !args.contains(&"--max-spp") {
                args.extend(["--spp", "8"]);
            }
            args.extend(["--size", "48x36", "--seed", "3", "--sampler", sampler]);
            let (a, s) = (dir.path("lanes.pfm"), dir.path("scalar.pfm"));
            render(&a, "auto", &args);
            render(&s, "scalar", &args);
            let (la, ls) = (std::fs::read(&a).unwrap(), std::fs::read(&s).unwrap());
            assert!(la == ls, "{widest} and scalar differ: {args:?}");
        }
    }
}

#[test]
fn an_unknown_or_missing_instruction_set_is_a_clear_error() {
    let o = Command::new(env!("CARGO_BIN_EXE_lumiere"))
        .args(["render", "--simd", "sse9", "--out", "/dev/null"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("unknown instruction set"), "{err}");
}
