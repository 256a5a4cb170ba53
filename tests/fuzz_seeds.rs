//! The fuzz targets' checks, on stable, over the committed corpora (`fuzz/corpus/scene_loader/`,
//! `fuzz/corpus/ply_loader/`): seeds and every finding of past fuzz runs stay regression tests.

use std::path::Path;

#[path = "../fuzz/scene_check.rs"]
mod scene_check;

#[path = "../fuzz/ply_check.rs"]
mod ply_check;

#[test]
fn committed_fuzz_corpus_loads_without_panics() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/scene_loader");
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-seeds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut n = 0;
    for entry in std::fs::read_dir(&corpus).unwrap() {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let ok = std::panic::catch_unwind(|| scene_check::check(&data, &dir));
        assert!(ok.is_ok(), "{} breaks the scene loader", path.display());
        n += 1;
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(n >= 3, "only {n} corpus files");
}

#[test]
fn committed_ply_fuzz_corpus_loads_without_panics() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/ply_loader");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("fuzz-ply-seeds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut n = 0;
    for entry in std::fs::read_dir(&corpus).unwrap() {
        let path = entry.unwrap().path();
        let data = std::fs::read(&path).unwrap();
        let ok = std::panic::catch_unwind(|| ply_check::check(&data, &dir));
        assert!(ok.is_ok(), "{} breaks the PLY loader", path.display());
        n += 1;
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(n >= 3, "only {n} corpus files");
}
