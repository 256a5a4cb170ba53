//! The subcommands of the `lumiere` binary: their arguments and bodies, a file each; `main.rs`
//! only parses and dispatches.

/// `println!` for the subcommands' output: where the reader of standard output has gone (a pipe
/// into `head`), `println!` panics; this ends the process quietly instead, with the status a
/// shell reports for a process ended by SIGPIPE (128 + 13).
macro_rules! outln {
    ($($arg:tt)+) => {
        $crate::cli::print_line(format_args!($($arg)+))
    };
}

pub(crate) fn print_line(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out
        .write_fmt(args)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush())
    {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(141);
        }
        eprintln!("error: writing to standard output: {e}");
        std::process::exit(1);
    }
}

pub mod accel;
pub mod dataset;
pub mod inspect;
pub mod render;
pub mod scene;
pub mod tools;
