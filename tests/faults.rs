//! Faults: the Embree memory limit (`--max-memory`) and Ctrl-C (a real SIGINT to a child
//! process) during a render.

#[path = "common/cli.rs"]
mod cli;
use cli::{lumiere, stderr};

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[path = "common/temp_dir.rs"]
mod temp_dir;
use temp_dir::TempDir;

fn scene() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/cornell-box.toml")
        .display()
        .to_string()
}

#[test]
fn max_memory_is_a_clean_error() {
    let dir = TempDir::new("faults", "mem");
    let out = dir.path("m.png");
    let (scene, out_s) = (scene(), out.display().to_string());
    let base = [
        "render", &scene, "--size", "8x8", "--spp", "1", "-q", "--out", &out_s,
    ];
    let with = |limit: &str| {
        let mut a = base.to_vec();
        a.extend(["--max-memory", limit]);
        lumiere(&a)
    };
    let o = with("4K");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("memory limit of 4096 bytes"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    assert!(!out.exists());
    for bad in ["12Q", "0", "5X", "M", "99999999999T"] {
        let o = with(bad);
        assert_eq!(o.status.code(), Some(1), "{bad}");
        assert!(stderr(&o).contains("--max-memory"), "{bad}: {}", stderr(&o));
        assert!(!out.exists());
    }
    for fine in ["1G", "512M", "2GiB", "1073741824"] {
        let o = with(fine);
        assert!(o.status.success(), "{fine}: {}", stderr(&o));
        assert!(out.exists());
    }
}

/// Sends SIGINT to a child through the shell's `kill` builtin (no unsafe code in tests, and no
/// need for procps).
fn sigint(pid: u32) {
    let s = Command::new("sh")
        .args(["-c", &format!("kill -INT {pid}")])
        .status()
        .expect("running sh -c kill");
    assert!(s.success());
}

/// Waits for the child at most `limit`; kills it and fails if it takes longer.
fn wait_within(child: &mut std::process::Child, limit: Duration) -> Duration {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("the render did not stop within {limit:?} of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    start.elapsed()
}

fn spawn_long_render(out: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_lumiere"))
        .args([
            "render",
            &scene(),
            "--size",
            "1024x1024",
            "--spp",
            "256",
            "--threads",
            "2",
            "-q",
            "--out",
            &out.display().to_string(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("running lumiere")
}

#[test]
fn sigint_stops_the_render_and_writes_the_samples_done() {
    let dir = TempDir::new("faults", "sigint");
    let out = dir.path("big.exr");
    std::fs::write(&out, b"old").unwrap();
    let mut child = spawn_long_render(&out);
    // Let a few tiles finish: load and build take milliseconds, a tile well under a second.
    std::thread::sleep(Duration::from_secs(3));
    assert!(child.try_wait().unwrap().is_none(), "finished too early");
    sigint(child.id());
    let took = wait_within(&mut child, Duration::from_secs(10));
    let o = child.wait_with_output().unwrap();
    let e = stderr(&o);
    eprintln!("stopped {took:?} after SIGINT");
    // One second asked for; the margin is for a loaded two-core CI machine.
    assert!(took < Duration::from_secs(3), "took {took:?}");
    assert_eq!(o.status.code(), Some(130), "{e}");
    assert!(e.contains("interrupted: wrote"), "{e}");
    assert!(!e.contains("panicked"), "{e}");

    // The image is whole and readable, and its sidecar says what it holds.
    let img = lumiere::film::read_image(&out).unwrap();
    assert_eq!((img.width, img.height), (1024, 1024));
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path("big.exr.json")).unwrap()).unwrap();
    assert_eq!(meta["interrupted"], serde_json::json!(true));
    assert_eq!(meta["spp"], serde_json::json!(256));
    assert_eq!(meta["samples"], serde_json::json!([0, 256]));
    let done = meta["pixels_done"].as_u64().unwrap();
    assert!(done > 0 && done < 1024 * 1024, "{done}");
    let lit = img.data.iter().filter(|v| v.x > 0.0).count() as u64;
    assert!(
        lit <= done,
        "only finished pixels have light: {lit} > {done}"
    );

    // An interrupted part is refused by merge, by name.
    let merged = dir.path("m.exr");
    let o = lumiere(&[
        "merge",
        &out.display().to_string(),
        "--out",
        &merged.display().to_string(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("big.exr was interrupted"),
        "{}",
        stderr(&o)
    );
    assert!(!merged.exists());
}

#[test]
fn sigint_at_once_leaves_the_old_file_untouched() {
    let dir = TempDir::new("faults", "sigint-early");
    let out = dir.path("big.exr");
    std::fs::write(&out, b"old").unwrap();
    let mut child = spawn_long_render(&out);
    // Before any tile can finish (the handler may not even be installed yet: then the signal
    // ends the process, which must not leave a partial file either).
    std::thread::sleep(Duration::from_millis(50));
    sigint(child.id());
    wait_within(&mut child, Duration::from_secs(10));
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success());
    if o.status.code() == Some(130) {
        let e = stderr(&o);
        assert!(
            e.contains("nothing written") || e.contains("interrupted: wrote"),
            "{e}"
        );
        if e.contains("interrupted: wrote") {
            // A tile did finish: the file is a whole image.
            lumiere::film::read_image(&out).unwrap();
            return;
        }
    }
    assert_eq!(std::fs::read(&out).unwrap(), b"old");
    let stray: Vec<_> = std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().contains(".tmp"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
}
