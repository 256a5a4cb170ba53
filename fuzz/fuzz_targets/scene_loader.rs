//! Fuzzes the scene loader (OBJ + MTL + TOML) as the command line loads it; see
//! `../scene_check.rs` for the input layout and what counts as a finding.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

#[path = "../scene_check.rs"]
mod scene_check;

fn dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("lumiere-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("temporary directory");
        d
    })
}

fuzz_target!(|data: &[u8]| scene_check::check(data, dir()));
