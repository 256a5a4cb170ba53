//! The `lumiere` command line: render, compare, info, bench.

use anyhow::Result;
use clap::{Parser, Subcommand};

#[macro_use]
mod cli;
mod split;

use cli::accel::{cmd_bench_accel, BenchAccelArgs};
use cli::inspect::*;
use cli::render::*;
use cli::tools::*;

#[derive(Parser)]
#[command(
    name = "lumiere",
    version,
    about = "A physically based renderer on Intel Embree"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// Parsed once per run: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Render a scene (.obj with its .mtl, or a .toml scene file) to one or more images.
    Render(Box<RenderArgs>),
    /// Compare an image against a reference: RMSE, relMSE, MAE, max error, FLIP.
    Compare(CompareArgs),
    /// Print what a scene holds: triangles, emitters, bounds, memory, build time.
    Info(InfoArgs),
    /// Write a procedural test mesh (a displaced sphere) as OBJ.
    Gen(GenArgs),
    /// Embree against the pure-Rust BVH: build time, rays/s and memory per mesh size.
    BenchAccel(BenchAccelArgs),
    /// Time against error for each estimator: results.csv, plots, contact sheet, summary.md.
    Bench(lumiere::bench::BenchArgs),
    /// Print the version of lumiere and of the Embree it was built against.
    Version,
    /// Merge the parts of a split render (--crop / --sample-range) into one image.
    Merge(MergeArgs),
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        // The causes, each once: many errors already repeat their source in their own message.
        let mut text = String::new();
        for cause in e.chain() {
            let c = cause.to_string();
            if !text.ends_with(&c) {
                if !text.is_empty() {
                    text.push_str(": ");
                }
                text.push_str(&c);
            }
        }
        eprintln!("error: {text}");
        let interrupted = e.downcast_ref::<split::Interrupted>().is_some();
        std::process::exit(if interrupted { 130 } else { 1 });
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render(a) => cmd_render(*a),
        Command::Compare(a) => cmd_compare(a),
        Command::Info(a) => cmd_info(a),
        Command::Gen(a) => cmd_gen(a),
        Command::BenchAccel(a) => cmd_bench_accel(a),
        Command::Bench(a) => lumiere::bench::run(&a).map(|_| ()).map_err(Into::into),
        Command::Merge(a) => cmd_merge(a),
        Command::Version => cmd_version(),
    }
}
