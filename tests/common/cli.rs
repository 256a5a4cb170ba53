//! Running the `lumiere` binary from an integration test.

#![allow(dead_code)] // each test binary uses a different subset

use std::process::{Command, Output};

/// `lumiere ARGS...`, run to its end with its output captured.
pub fn lumiere(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lumiere"))
        .args(args)
        .output()
        .expect("running lumiere")
}

/// What a run wrote to standard error.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
