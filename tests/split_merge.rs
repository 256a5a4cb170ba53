//! Split renders (`--crop`, `--sample-range`) merged with `lumiere merge` equal one full render,
//! bit for bit; incomplete, overlapping and incompatible parts are refused with a clear error.

#[path = "common/cli.rs"]
mod cli;
use cli::{lumiere, stderr};

use std::path::{Path, PathBuf};
use std::process::Output;

const SIZE: &str = "64x48";
const SPP: &str = "4";

/// A fresh directory under the target's temporary directory, removed on drop.
#[path = "common/temp_dir.rs"]
mod temp_dir;
use temp_dir::TempDir;

fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml")
}

/// Renders the Cornell box with the common settings and `extra` flags to `out`.
fn render(out: &Path, extra: &[&str]) {
    let scene = scene();
    let seed = if extra.contains(&"--seed") {
        &[][..]
    } else {
        &["--seed", "7"][..]
    };
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "--size",
        SIZE,
        "--spp",
        SPP,
    ];
    args.extend_from_slice(seed);
    if !extra.contains(&"--threads") {
        args.extend(["--threads", "2"]);
    }
    args.extend(["-q", "--out", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    let o = lumiere(&args);
    assert!(
        o.status.success(),
        "render {extra:?} failed: {}",
        stderr(&o)
    );
}

/// Four tiles (edges not on the 16-pixel tile grid) times two sample ranges.
const WINDOWS: [&str; 4] = ["0,0,23,17", "23,0,64,17", "0,17,23,48", "23,17,64,48"];
const RANGES: [&str; 2] = ["0..1", "1..4"];

fn render_parts(dir: &TempDir, extra: &[&str]) -> Vec<PathBuf> {
    let mut parts = Vec::new();
    for (i, w) in WINDOWS.iter().enumerate() {
        for (j, r) in RANGES.iter().enumerate() {
            let p = dir.path(&format!("part-{i}-{j}.exr"));
            let mut args = vec!["--crop", w, "--sample-range", r];
            args.extend_from_slice(extra);
            render(&p, &args);
            parts.push(p);
        }
    }
    parts
}

fn merge(parts: &[PathBuf], out: &Path) -> Output {
    let mut args: Vec<&str> = vec!["merge"];
    args.extend(parts.iter().map(|p| p.to_str().unwrap()));
    args.extend(["--out", out.to_str().unwrap()]);
    lumiere(&args)
}

fn exr_bits(path: &Path) -> (u32, u32, Vec<u32>) {
    let img = lumiere::film::read_image(path).unwrap();
    let bits = img
        .data
        .iter()
        .flat_map(|v| v.to_array().map(f32::to_bits))
        .collect();
    (img.width, img.height, bits)
}

#[test]
fn four_tiles_times_two_sample_ranges_equal_one_full_render_bit_for_bit() {
    for sampler in ["independent", "sobol", "zsobol"] {
        split_equals_full(&["--sampler", sampler]);
    }
}

fn split_equals_full(extra: &[&str]) {
    let dir = TempDir::new("split-merge", &format!("exact-{}", extra.join("")));
    let parts = render_parts(&dir, extra);
    // A crop part's image holds its window only.
    let (w, h, _) = exr_bits(&parts[2]);
    assert_eq!((w, h), (41, 17));
    let merged = dir.path("merged.exr");
    let o = merge(&parts, &merged);
    assert!(o.status.success(), "{}", stderr(&o));

    // The same render in one go, plain and as a part holding everything (for its .film).
    let full = dir.path("full.exr");
    render(&full, extra);
    let full_part = dir.path("full-part.exr");
    render(&full_part, &[&["--sample-range", "0..4"], extra].concat());

    // Sums and counts: the .film files are equal byte for byte (f64 sums, u64 counts).
    let film_of = |p: &Path| std::fs::read(format!("{}.film", p.display())).unwrap();
    let (a, b) = (film_of(&merged), film_of(&full_part));
    // Header, then per pixel 3 f64 sums, a u64 count and one f64 error statistic (i.i.d.
    // samples: their sum of squares; Sobol without error batches: the one batch's sum).
    assert_eq!(a.len(), 8 + 28 + 64 * 48 * 40);
    assert_eq!(a.len(), b.len());
    let pixels = |f: &[u8]| {
        f[36..]
            .chunks_exact(40)
            .map(<[u8]>::to_vec)
            .collect::<Vec<_>>()
    };
    for (pa, pb) in pixels(&a).iter().zip(pixels(&b)) {
        // Sums and counts bit for bit; a sum of squares (a sum of products) to f64 rounding.
        assert!(
            pa[..32] == pb[..32],
            "{extra:?}: merged sums and counts differ from the full render's"
        );
        let stat = |p: &[u8]| f64::from_le_bytes(p[32..40].try_into().unwrap());
        let (sa, sb) = (stat(pa), stat(&pb));
        assert!(
            (sa - sb).abs() <= 1e-12 * sa.abs().max(sb.abs()),
            "{extra:?}: error statistic {sa} vs {sb}"
        );
    }
    let counts_ok = a[36..]
        .chunks_exact(40)
        .all(|px| u64::from_le_bytes(px[24..32].try_into().unwrap()) == 4);
    assert!(counts_ok, "every pixel holds 4 samples");
    let lit = a[36..]
        .chunks_exact(40)
        .filter(|px| f64::from_le_bytes(px[..8].try_into().unwrap()) > 0.0)
        .count();
    assert!(lit > 64 * 48 / 2, "the image is mostly lit: {lit}");

    // And the EXR pixels, against the plain render.
    let (fw, fh, full_bits) = exr_bits(&full);
    let (mw, mh, merged_bits) = exr_bits(&merged);
    assert_eq!((fw, fh), (64, 48));
    assert_eq!((mw, mh), (64, 48));
    assert!(
        full_bits == merged_bits,
        "{extra:?}: merged EXR differs from the full render"
    );

    // One thread renders the same image as two.
    let one = dir.path("one-thread.exr");
    render(&one, &[&["--threads", "1"], extra].concat());
    assert!(
        exr_bits(&one).2 == full_bits,
        "{extra:?}: one thread and two render different images"
    );

    // The merged sidecar describes a complete render.
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path("merged.exr.json")).unwrap()).unwrap();
    assert_eq!(meta["window"], serde_json::json!([0, 0, 64, 48]));
    assert_eq!(meta["samples"], serde_json::json!([0, 4]));
    assert_eq!(meta["interrupted"], serde_json::json!(false));
}

#[test]
fn missing_overlapping_and_incompatible_parts_are_refused() {
    let dir = TempDir::new("split-merge", "refuse");
    let parts = render_parts(&dir, &[]);
    let out = dir.path("merged.exr");

    // Missing: leave out tile 2's second sample range.
    let mut missing = parts.clone();
    missing.remove(5);
    let o = merge(&missing, &out);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("missing part"), "{e}");
    assert!(e.contains("0,17,23,48") && e.contains("1..4"), "{e}");
    assert!(!out.exists(), "no output on failure");

    // Overlapping: a part covering part of tile 0 again.
    let extra = dir.path("extra.exr");
    render(&extra, &["--crop", "10,5,30,9", "--sample-range", "1..2"]);
    let mut over = parts.clone();
    over.push(extra);
    let o = merge(&over, &out);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("overlapping parts"), "{e}");
    assert!(e.contains("extra.exr") && e.contains("part-0-1.exr"), "{e}");
    assert!(!out.exists());

    // Incompatible: another seed.
    let seeded = dir.path("seeded.exr");
    render(
        &seeded,
        &[
            "--crop",
            WINDOWS[0],
            "--sample-range",
            RANGES[0],
            "--seed",
            "8",
        ],
    );
    let mut mixed = parts.clone();
    mixed[0] = seeded;
    let o = merge(&mixed, &out);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("seed"), "{e}");

    // Incompatible: another sampler changes the scene hash.
    let other = dir.path("other-sampler.exr");
    render(
        &other,
        &[
            "--crop",
            WINDOWS[0],
            "--sample-range",
            RANGES[0],
            "--sampler",
            "sobol",
        ],
    );
    let mut mixed = parts.clone();
    mixed[0] = other;
    let o = merge(&mixed, &out);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("scene hash"), "{}", stderr(&o));

    // Incompatible: another scene setting (here the field of view) changes the scene hash.
    let fov = dir.path("fov.exr");
    render(
        &fov,
        &[
            "--crop",
            WINDOWS[0],
            "--sample-range",
            RANGES[0],
            "--fov",
            "50",
        ],
    );
    let mut mixed = parts.clone();
    mixed[0] = fov;
    let o = merge(&mixed, &out);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("scene hash"), "{}", stderr(&o));

    // A part whose .film was damaged.
    let film = format!("{}.film", parts[3].display());
    let mut bytes = std::fs::read(&film).unwrap();
    bytes[40] ^= 1;
    std::fs::write(&film, &bytes).unwrap();
    let o = merge(&parts, &out);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("part-1-1.exr"), "{}", stderr(&o));

    // A name that is not a part at all.
    let o = merge(&[dir.path("nothing.exr")], &out);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("nothing.exr.json"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn crop_and_sample_range_are_validated() {
    let dir = TempDir::new("split-merge", "validate");
    let out = dir.path("p.exr");
    let scene = scene();
    let scene = scene.to_str().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["--crop", "0,0,65,10"], "outside the 64x48 image"),
        (&["--crop", "5,0,5,10"], "empty"),
        (&["--crop", "1,2,3"], "four"),
        (&["--sample-range", "2..2"], "empty"),
        (&["--sample-range", "0..5"], "--spp 4"),
        (&["--sample-range", "3"], "A..B"),
        (&["--sample-range", "a..2"], "not a whole number"),
    ];
    for (extra, needle) in cases {
        let mut args = vec![
            "render",
            scene,
            "--size",
            SIZE,
            "--spp",
            SPP,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = lumiere(&args);
        assert!(!o.status.success(), "{extra:?} should fail");
        assert!(stderr(&o).contains(needle), "{extra:?}: {}", stderr(&o));
        assert!(!out.exists(), "{extra:?} left a file");
    }
}

#[test]
fn adaptive_renders_split_by_window_merge_exactly_and_refuse_sample_ranges() {
    let dir = TempDir::new("split-merge", "adaptive");
    // The image-level planner (its pilot pass covers the whole image in every part) and the
    // per-pixel one. The third runs the planner's passes (4 -> 16 -> 64 -> 256 spp at most, 5
    // passes with the last re-plan's counts below 4× the counts before it), each pass before the
    // last over the whole image also in a crop render.
    for (goal, e, min, max) in [
        ("--target-error", "0.05", "8", "32"),
        ("--pixel-error", "0.05", "8", "32"),
        ("--target-error", "0.3", "4", "256"),
    ] {
        let adaptive = [goal, e, "--min-spp", min, "--max-spp", max];
        let full = dir.path("full.exr");
        let stats = dir.path("full.json");
        render(
            &full,
            &[&adaptive[..], &["--stats", stats.to_str().unwrap()]].concat(),
        );
        if max == "256" {
            let s: serde_json::Value =
                serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
            let passes = s["adaptive"]["plan"]["passes"].as_u64().unwrap();
            assert!(passes >= 3, "{passes} passes: no re-plan was tested");
        }
        let mut parts = Vec::new();
        for (i, w) in WINDOWS.iter().enumerate() {
            let p = dir.path(&format!("a-{i}.exr"));
            render(&p, &[&["--crop", w][..], &adaptive].concat());
            parts.push(p);
        }
        let merged = dir.path("merged.exr");
        let o = merge(&parts, &merged);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            exr_bits(&merged).2 == exr_bits(&full).2,
            "{goal}: adaptive parts merge to a different image"
        );
        let meta: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path("merged.exr.json")).unwrap()).unwrap();
        assert_eq!(meta["adaptive"], serde_json::json!(true));
    }
    let adaptive = [
        "--target-error",
        "0.05",
        "--min-spp",
        "8",
        "--max-spp",
        "32",
    ];
    let scene = scene();
    let o = lumiere(
        &[
            &[
                "render",
                scene.to_str().unwrap(),
                "--size",
                SIZE,
                "--spp",
                "32",
                "--sample-range",
                "0..8",
                "--out",
                dir.path("x.exr").to_str().unwrap(),
            ][..],
            &adaptive,
        ]
        .concat(),
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--sample-range cannot be combined with --target-error"));
}
