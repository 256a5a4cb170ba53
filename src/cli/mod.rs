//! The subcommands of the `lumiere` binary: their arguments and bodies, a file each; `main.rs`
//! only parses and dispatches.

pub mod accel;
pub mod dataset;
pub mod inspect;
pub mod render;
pub mod scene;
pub mod tools;
