//! `lumiere bench` end to end on the Cornell box at 32x32: every output file, and a CSV whose
//! rows agree with each other (errors of the random estimators fall as the budget grows).

#[path = "common/cli.rs"]
mod cli;
use cli::lumiere;

use lumiere::bench::{read_csv, Row};
use std::path::{Path, PathBuf};
use std::process::Output;

const RANDOM: [&str; 4] = ["uniform", "cosine", "fibonacci-rotated", "area"];
const LADDER: [u32; 4] = [1, 4, 16, 64];
const SEEDS: u64 = 3;

fn scene() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/cornell-box.toml")
        .display()
        .to_string()
}

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn tiny_bench(dir: &Path, extra: &[&str]) -> Output {
    let ladder = LADDER.map(|n| n.to_string()).join(",");
    let estimators = format!("{},fibonacci", RANDOM.join(","));
    let mut args = vec![
        "bench",
        "--size",
        "32x32",
        "--estimators",
        &estimators,
        "--samples",
        &ladder,
        "--repeats",
        "3",
        "--reference-samples",
        "2048",
        // The checks below are the estimators' behaviour under i.i.d. samples (relMSE ∝ 1/N).
        "--samplers",
        "independent",
        "--quiet",
        "--out-dir",
    ];
    let d = dir.display().to_string();
    args.push(&d);
    let s = scene();
    args.push(&s);
    args.extend_from_slice(extra);
    lumiere(&args)
}

fn mean_relmse(rows: &[Row], est: &str, n: u32) -> f64 {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| r.estimator == est && r.samples == n)
        .map(|r| r.relmse)
        .collect();
    assert_eq!(v.len() as u64, SEEDS, "{est} N={n}");
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn bench_writes_every_file_with_consistent_rows() {
    let dir = out_dir("bench-tiny");
    let out = tiny_bench(&dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "results.csv",
        "error-vs-time.svg",
        "error-vs-time.png",
        "equal-time.png",
        "summary.md",
    ] {
        let len = std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 100, "{f}: {len} bytes");
    }
    for f in ["error-vs-time.png", "equal-time.png"] {
        let bytes = std::fs::read(dir.join(f)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f}");
    }
    let svg = std::fs::read_to_string(dir.join("error-vs-time.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    // One reference per seed, cached.
    for seed in 1..=SEEDS {
        let r = dir.join(format!(
            "reference-cornell-box-32x32-spp1-seed{seed}-area2048-independent.pfm"
        ));
        assert!(r.exists(), "{}", r.display());
    }

    let rows = read_csv(&dir.join("results.csv")).unwrap();
    assert_eq!(rows.len(), 5 * LADDER.len() * SEEDS as usize);
    for r in &rows {
        assert_eq!(r.spp, 1);
        assert!(r.seconds > 0.0 && r.rays > 0, "{r:?}");
        assert!(r.relmse.is_finite() && r.relmse > 0.0, "{r:?}");
        assert!(r.rmse.is_finite() && r.rmse > 0.0, "{r:?}");
        assert!((0.0..=1.0).contains(&r.flip), "{r:?}");
    }
    // Rays grow with N for each estimator and seed: the budget is what was traced.
    for est in RANDOM.iter().chain(&["fibonacci"]) {
        for seed in 1..=SEEDS {
            let rays: Vec<u64> = LADDER
                .iter()
                .map(|&n| {
                    rows.iter()
                        .find(|r| r.estimator == *est && r.samples == n && r.seed == seed)
                        .unwrap()
                        .rays
                })
                .collect();
            assert!(rays.windows(2).all(|w| w[0] < w[1]), "{est}: {rays:?}");
        }
    }
    // Error falls with the budget for the random estimators, by well over noise: relMSE ∝ 1/N
    // predicts a factor 4 per rung; ask for 2.
    for est in RANDOM {
        let e: Vec<f64> = LADDER.iter().map(|&n| mean_relmse(&rows, est, n)).collect();
        assert!(e.windows(2).all(|w| w[1] < 0.5 * w[0]), "{est}: {e:?}");
    }
    // Light sampling beats direction sampling at equal N by a wide margin.
    for n in LADDER {
        assert!(
            10.0 * mean_relmse(&rows, "area", n) < mean_relmse(&rows, "uniform", n),
            "N={n}"
        );
    }
    // The summary has one line per estimator and its target.
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(md.contains("time to relMSE 1e-2"), "{md}");
    for est in RANDOM.iter().chain(&["fibonacci"]) {
        assert!(
            md.contains(&format!("\n| {est} | ")),
            "{est} missing:\n{md}"
        );
    }

    // A second run reuses a given reference; one of another size is refused, naming both sizes.
    let reference = dir.join("reference-cornell-box-32x32-spp1-seed1-area2048-independent.pfm");
    let r = reference.display().to_string();
    let again = out_dir("bench-tiny-again");
    let a = again.display().to_string();
    let out = lumiere(&[
        "bench",
        &scene(),
        "--size",
        "32x32",
        "--estimators",
        "area",
        "--samples",
        "1,4",
        "--reference",
        &r,
        "--quiet",
        "--out-dir",
        &a,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(read_csv(&again.join("results.csv")).unwrap().len(), 2);
    assert!(!std::fs::read_dir(&again).unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .starts_with("reference-")));
    let out = lumiere(&[
        "bench",
        &scene(),
        "--size",
        "16x16",
        "--estimators",
        "area",
        "--samples",
        "1",
        "--reference",
        &r,
        "--quiet",
        "--out-dir",
        &a,
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("16x16") && err.contains("32x32"), "{err}");
}

#[test]
fn bad_ladders_and_names_are_refused_before_rendering() {
    let dir = out_dir("bench-bad");
    let d = dir.display().to_string();
    for (args, needle) in [
        (&["--samples", "4,2"][..], "increase strictly"),
        (
            &["--estimators", "area,fib"],
            "unknown direct-light estimator",
        ),
        (&["--repeats", "0"], "--repeats 0"),
    ] {
        let mut v = vec!["bench", "--out-dir", &d];
        let s = scene();
        v.push(&s);
        v.extend_from_slice(args);
        let out = lumiere(&v);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!dir.join("results.csv").exists());
}
