//! Runs the `bench-accel` sweep until the CLI subcommand is wired:
//! `cargo run --release --example bench_accel -- OUT_DIR SIZE...` (sizes in triangles).

use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "target/bench-accel".into()));
    let sizes: Vec<usize> = args
        .map(|s| s.replace('_', "").parse())
        .collect::<Result<_, _>>()?;
    let sizes = if sizes.is_empty() {
        vec![10_000, 100_000, 1_000_000]
    } else {
        sizes
    };
    lumiere::accel_bench::run_bench_accel(&sizes, &out)?;
    eprintln!("wrote {}/accel.csv and accel.md", out.display());
    Ok(())
}
