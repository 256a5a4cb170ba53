//! `lumiere compare` from the command line: JSON output, the +1% closed form, the diff image
//! and the refusal of images of different sizes.

use glam::Vec3;
use lumiere::film::{write_image, Image};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn lumiere(args: &[&Path]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_lumiere"));
    c.arg("compare");
    for a in args {
        c.arg(a);
    }
    c.output().expect("lumiere runs")
}

fn dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("compare-cli");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ramp(w: u32, h: u32, scale: f32) -> Image {
    let data = (0..w * h)
        .map(|i| Vec3::new(0.1 + i as f32 / 64.0, 0.5, 2.0) * scale)
        .collect();
    Image::from_data(w, h, data).unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

#[test]
fn compare_json_zeros_one_percent_and_size_mismatch() {
    let d = dir();
    let (a, b, c, diff) = (
        d.join("a.pfm"),
        d.join("b.pfm"),
        d.join("c.pfm"),
        d.join("diff.png"),
    );
    let reference = ramp(8, 4, 1.0);
    write_image(&a, &reference, 0.0).unwrap();
    write_image(&b, &ramp(8, 4, 1.01), 0.0).unwrap();
    write_image(&c, &ramp(4, 8, 1.0), 0.0).unwrap();

    let m = json(&lumiere(&[&a, &a, Path::new("--json")]));
    for k in ["rmse", "rel_mse", "mae", "max_abs"] {
        assert_eq!(m[k], 0.0, "{k}: {m}");
    }
    assert_eq!(m["rel_mse_epsilon"], 0.01);

    let m = json(&lumiere(&[
        &b,
        &a,
        Path::new("--json"),
        Path::new("--diff"),
        &diff,
    ]));
    let expected: f64 = reference
        .data
        .iter()
        .flat_map(|v| v.to_array())
        .map(|r| {
            let r = f64::from(r);
            (0.01 * r).powi(2) / (r + 0.01).powi(2)
        })
        .sum::<f64>()
        / (3.0 * 32.0);
    let got = m["rel_mse"].as_f64().unwrap();
    assert!(
        (got - expected).abs() < 1e-4 * expected,
        "{got} vs {expected}"
    );
    assert_eq!(&std::fs::read(&diff).unwrap()[1..4], b"PNG");

    let out = lumiere(&[&c, &a]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("image sizes differ: A is 4x8, reference is 8x4"),
        "{err}"
    );
}

/// Standard output closed before anything is written (a pipe into `head` that has finished):
/// the process ends quietly with the SIGPIPE status 141 instead of panicking in `println!`.
#[test]
fn a_closed_standard_output_ends_the_process_quietly() {
    let d = dir();
    let a = d.join("pipe-a.exr");
    write_image(&a, &ramp(8, 8, 1.0), 0.0).unwrap();
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    for args in [
        &["compare", a.to_str().unwrap(), a.to_str().unwrap()][..],
        &["version"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_lumiere"))
            .args(args)
            .stdout(writer.try_clone().unwrap())
            .stderr(std::process::Stdio::piped())
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(141), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{args:?}: {e}");
    }
}
