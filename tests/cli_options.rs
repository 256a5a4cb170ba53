//! `lumiere render`'s command line: the defaults a scene without settings renders with (as
//! README states them), and list-valued options that start with a minus sign.

#[path = "common/cli.rs"]
mod cli;
use cli::{lumiere, stderr};

#[path = "common/temp_dir.rs"]
mod temp_dir;

use temp_dir::TempDir;

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.toml");
const OBJ: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.obj");

/// Renders `scene` at 8x8, 1 spp, into `dir` and returns the `--stats` JSON.
fn stats(dir: &TempDir, scene: &str, extra: &[&str]) -> serde_json::Value {
    let (png, json) = (dir.path("x.png"), dir.path("s.json"));
    let mut args = vec!["render", scene, "--size", "8x8", "--spp", "1", "-q"];
    args.extend(["--out", png.to_str().unwrap()]);
    args.extend(["--stats", json.to_str().unwrap()]);
    args.extend(extra);
    let o = lumiere(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
}

/// README: a scene without settings renders with `--direct mis --samples 1 --max-depth 8`; the
/// lecture's scene file keeps its own 16 light points and depth 1.
#[test]
fn a_scene_without_settings_renders_with_the_readme_defaults() {
    let dir = TempDir::new("cli-options", "defaults");
    let bare = dir.write("bare.toml", &format!("obj = {OBJ:?}\n"));
    for scene in [OBJ, bare.to_str().unwrap()] {
        let v = stats(&dir, scene, &[]);
        assert_eq!(v["direct"], "mis", "{scene}: {v}");
        assert_eq!(v["samples"], 1, "{scene}: {v}");
        assert_eq!(v["max_depth"], 8, "{scene}: {v}");
    }
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    assert!(
        readme.contains("(`--direct mis --samples 1 --max-depth 8`)"),
        "README no longer states the defaults this test holds"
    );
    let v = stats(&dir, SCENE, &[]);
    assert_eq!((&v["direct"], &v["samples"]), (&"area".into(), &16.into()));
    assert_eq!(v["max_depth"], 1);
}

/// `--eye -1,2,3` means the same as `--eye=-1,2,3` for every option whose value is a list of
/// numbers: the images are byte for byte those of the `=` spelling, and not the image without
/// the option. The scene is a wall around the origin facing the default camera (on -Z), so
/// negative coordinates are in front of it.
#[test]
fn list_values_may_start_with_a_minus_sign() {
    let dir = TempDir::new("cli-options", "minus");
    let floor = dir.write(
        "wall.obj",
        "v -5 -5 0\nv 5 -5 0\nv 5 5 0\nv -5 5 0\nf 1 3 2\nf 1 4 3\n",
    );
    let cases: [(&str, &str); 5] = [
        ("--eye", "-2,1,-9"),
        ("--look-at", "-1,-1,0"),
        ("--up", "0,-1,0"),
        ("--point-light", "-3,-2,-3,10,10,10"),
        ("--exposure", "-1.5"),
    ];
    for (option, value) in cases {
        let render = |args: &[&str], name: &str| {
            let png = dir.path(name);
            let mut all = vec![
                "render",
                floor.to_str().unwrap(),
                "--size",
                "16x16",
                "--spp",
                "1",
                "-q",
                "--point-light=1,1,-3,10,10,10",
            ];
            all.extend(["--out", png.to_str().unwrap()]);
            all.extend(args);
            let o = lumiere(&all);
            assert!(o.status.success(), "{option} {value}: {}", stderr(&o));
            std::fs::read(png).unwrap()
        };
        let spaced = render(&[option, value], "spaced.png");
        let joined = render(&[&format!("{option}={value}")], "joined.png");
        let without = render(&[], "without.png");
        assert_eq!(spaced, joined, "{option} {value}");
        assert_ne!(spaced, without, "{option} {value} was ignored");
    }
    // A crop with a minus sign reaches the crop's own check instead of clap's.
    let png = dir.path("crop.png");
    let o = lumiere(&[
        "render",
        SCENE,
        "--size",
        "16x16",
        "--crop",
        "-1,0,8,8",
        "-q",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("--crop \"-1,0,8,8\""), "{e}");
    assert!(!png.exists());
}

/// `--floor` replays the render's own queries: with no more samples than it captures, it replays
/// exactly the render's rays (path tracing: camera, shadow and bounce rays), and it scales its
/// time to the render's samples; adaptive renders are refused.
#[test]
fn the_floor_replays_the_renders_own_rays() {
    let dir = TempDir::new("cli-options", "floor");
    let (png, json) = (dir.path("f.png"), dir.path("f.json"));
    let render = |spp: &str, threads: &str| -> serde_json::Value {
        let o = lumiere(&[
            "render",
            SCENE,
            "--size",
            "16x16",
            "--spp",
            spp,
            "--threads",
            threads,
            "--direct",
            "mis",
            "--max-depth",
            "4",
            "--floor",
            "-q",
            "--out",
            png.to_str().unwrap(),
            "--stats",
            json.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
    };
    // The fused loop's queries are packets of lanes, some inactive: only the active lanes count.
    for (spp, threads) in [("4", "1"), ("3", "2"), ("4", "2")] {
        let v = render(spp, threads);
        let f = &v["floor"];
        assert_eq!(f["rays"], v["rays"], "spp {spp}: {v}");
        assert_eq!(f["captured_samples"].as_u64(), spp.parse().ok());
        assert!(
            v["seconds"]["floor"].as_f64().is_some_and(|s| s > 0.0),
            "{v}"
        );
    }
    let v = render("12", "2");
    let f = &v["floor"];
    assert_eq!(
        (&f["captured_samples"], &f["render_samples"]),
        (&4.into(), &12.into())
    );
    let mut replays: Vec<f64> = f["replays"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    replays.sort_by(f64::total_cmp);
    let scaled = v["seconds"]["floor"].as_f64().unwrap();
    let median = replays[replays.len() / 2];
    assert!(
        (scaled / median - 3.0).abs() < 1e-9,
        "{scaled} against {median}"
    );
    let o = lumiere(&[
        "render",
        SCENE,
        "--size",
        "8x8",
        "--floor",
        "--target-error",
        "0.1",
        "--max-spp",
        "32",
        "-q",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--floor measures a uniform render"),
        "{}",
        stderr(&o)
    );
}
