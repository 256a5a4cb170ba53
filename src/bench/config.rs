//! The bench's command-line arguments and the resolved configuration they give.

use super::{BenchError, DEFAULT_REFERENCE_SAMPLES};
use crate::integrator::DirectMethod;
use crate::sampling::SamplerKind;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// The default budget ladder: N = 4^k directions or light points per shading point.
pub const DEFAULT_LADDER: [u32; 5] = [1, 4, 16, 64, 256];

/// The lecture preset's ladder: up to the baseline's 1024 directions.
pub const LECTURE_LADDER: [u32; 6] = [1, 4, 16, 64, 256, 1024];

/// The lecture preset's order: the lecture's estimators, then ours.
pub const LECTURE_METHODS: [DirectMethod; 8] = [
    DirectMethod::Grid,
    DirectMethod::Fibonacci,
    DirectMethod::FibonacciRotated,
    DirectMethod::Uniform,
    DirectMethod::Area,
    DirectMethod::Cosine,
    DirectMethod::SolidAngle,
    DirectMethod::Mis,
];

/// The lecture preset's samplers: independent streams against Morton-ordered Owen-scrambled Sobol.
pub const LECTURE_SAMPLERS: [SamplerKind; 2] = [SamplerKind::Independent, SamplerKind::ZSobol];
/// The default target of `summary.md`'s time-to-error table.
pub const DEFAULT_TARGET_RELMSE: f64 = 0.01;

/// A named set of defaults.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Preset {
    /// The lecture's study: grid, fibonacci, fibonacci-rotated, uniform, area, then cosine,
    /// solid-angle, mis; N = 1..1024 (×4); 256x256, 1 spp, 2 repeats.
    Lecture,
}

/// `lumiere bench SCENE`: time against error for each estimator.
#[derive(Args, Clone, Debug)]
pub struct BenchArgs {
    /// The scene: a .toml scene file (camera from it) or an .obj (default camera).
    pub scene: PathBuf,
    /// Directory for results.csv, the plots, the contact sheet, summary.md and cached references.
    #[arg(long = "out-dir", default_value = "bench-out")]
    pub out_dir: PathBuf,
    /// Defaults for a known study; explicit options override it.
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// Estimators, comma-separated (default: all eight, in the lecture's order).
    #[arg(long, value_delimiter = ',')]
    pub estimators: Vec<String>,
    /// The budget ladder: N per shading point, comma-separated, increasing (default 1,4,16,64,256).
    #[arg(long, value_delimiter = ',')]
    pub samples: Vec<u32>,
    /// Samplers, comma-separated: each estimator runs with each (default: the renderer's, zsobol;
    /// the lecture preset: independent,zsobol). With more than one, curves are named
    /// "estimator (sampler)".
    #[arg(long, value_delimiter = ',')]
    pub samplers: Vec<String>,
    /// Camera samples per pixel, the same for every run (default 1).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Image size WxH (default: the scene file's, else 128x128; the lecture preset: 256x256).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Runs per (estimator, N) with seeds seed, seed+1, ... (default 1; the lecture preset: 2).
    #[arg(long)]
    pub repeats: Option<u32>,
    /// The first seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A converged reference image (.exr/.pfm) used for every seed instead of rendering one.
    #[arg(long, value_name = "FILE")]
    pub reference: Option<PathBuf>,
    /// Light points per shading point of the rendered area reference.
    #[arg(long = "reference-samples", default_value_t = DEFAULT_REFERENCE_SAMPLES)]
    pub reference_samples: u32,
    /// The relMSE that summary.md's time-to-error column aims at.
    #[arg(long = "target-relmse", default_value_t = DEFAULT_TARGET_RELMSE)]
    pub target_relmse: f64,
    /// The contact sheet's time budget in seconds (default: the fastest estimator's top rung).
    #[arg(long = "equal-time", value_name = "SECONDS")]
    pub equal_time: Option<f64>,
    /// Worker threads (default or 0: one per core; more than 8 per core are lowered to that).
    #[arg(long, value_parser = crate::threads::parse_threads)]
    pub threads: Option<usize>,
    /// No progress lines.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Where the reference comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceSpec {
    /// Render `area` with this many light points per seed (cached in the output directory).
    Render { samples: u32 },
    /// One image for every seed.
    File(PathBuf),
}

/// A bench with every default resolved and checked.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    pub scene: PathBuf,
    pub out_dir: PathBuf,
    /// `None`: the scene file's size, else 128x128.
    pub size: Option<(u32, u32)>,
    pub estimators: Vec<DirectMethod>,
    pub samplers: Vec<SamplerKind>,
    pub ladder: Vec<u32>,
    pub spp: u32,
    pub seeds: Vec<u64>,
    pub reference: ReferenceSpec,
    pub target_relmse: f64,
    pub equal_time: Option<f64>,
    pub threads: Option<usize>,
    pub quiet: bool,
}

fn bad(m: String) -> BenchError {
    BenchError::Args(m)
}

/// Parses "WxH".
pub fn parse_size(s: &str) -> Result<(u32, u32), BenchError> {
    let parsed = s
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?)));
    match parsed {
        Some((w, h)) if (1..=1 << 15).contains(&w) && (1..=1 << 15).contains(&h) => Ok((w, h)),
        _ => Err(bad(format!(
            "--size {s:?}: expected WxH with sides from 1 to 32768, e.g. 256x256"
        ))),
    }
}

impl BenchArgs {
    /// Applies the preset and the defaults, and checks every value.
    pub fn resolve(&self) -> Result<BenchConfig, BenchError> {
        let lecture = self.preset == Some(Preset::Lecture);
        let estimators: Vec<DirectMethod> = if self.estimators.is_empty() {
            // All eight either way (the lecture's order); the integrator does not export its list.
            LECTURE_METHODS.to_vec()
        } else {
            let mut v = Vec::new();
            for name in &self.estimators {
                let m: DirectMethod = name
                    .trim()
                    .parse()
                    .map_err(|e| bad(format!("--estimators: {e}")))?;
                if v.contains(&m) {
                    return Err(bad(format!("--estimators: {m} is listed twice")));
                }
                v.push(m);
            }
            v
        };
        let ladder = if !self.samples.is_empty() {
            self.samples.clone()
        } else if lecture {
            LECTURE_LADDER.to_vec()
        } else {
            DEFAULT_LADDER.to_vec()
        };
        if ladder.contains(&0) {
            return Err(bad("--samples: every rung needs N ≥ 1".into()));
        }
        if ladder.windows(2).any(|w| w[0] >= w[1]) {
            return Err(bad(format!(
                "--samples {ladder:?}: the ladder must increase strictly"
            )));
        }
        let samplers = if !self.samplers.is_empty() {
            let mut v = Vec::new();
            for name in &self.samplers {
                let k: SamplerKind = name
                    .trim()
                    .parse()
                    .map_err(|e| bad(format!("--samplers: {e}")))?;
                if v.contains(&k) {
                    return Err(bad(format!("--samplers: {k} is listed twice")));
                }
                v.push(k);
            }
            v
        } else if lecture {
            LECTURE_SAMPLERS.to_vec()
        } else {
            vec![crate::sampling::DEFAULT_SAMPLER]
        };
        let spp = self.spp.unwrap_or(1);
        if spp == 0 {
            return Err(bad("--spp 0: at least one camera sample per pixel".into()));
        }
        let repeats = self.repeats.unwrap_or(if lecture { 2 } else { 1 });
        if repeats == 0 {
            return Err(bad("--repeats 0: at least one run per rung".into()));
        }
        let size = match &self.size {
            Some(s) => Some(parse_size(s)?),
            None if lecture => Some((256, 256)),
            None => None,
        };
        let reference = match &self.reference {
            Some(p) => ReferenceSpec::File(p.clone()),
            None if self.reference_samples == 0 => {
                return Err(bad(
                    "--reference-samples 0: the reference needs light points".into(),
                ))
            }
            None => ReferenceSpec::Render {
                samples: self.reference_samples,
            },
        };
        if !(self.target_relmse.is_finite() && self.target_relmse > 0.0) {
            return Err(bad(format!(
                "--target-relmse {}: must be a positive number",
                self.target_relmse
            )));
        }
        if let Some(t) = self.equal_time {
            if !(t.is_finite() && t > 0.0) {
                return Err(bad(format!(
                    "--equal-time {t}: must be a positive number of seconds"
                )));
            }
        }
        Ok(BenchConfig {
            scene: self.scene.clone(),
            out_dir: self.out_dir.clone(),
            size,
            estimators,
            samplers,
            ladder,
            spp,
            seeds: (0..u64::from(repeats)).map(|i| self.seed + i).collect(),
            reference,
            target_relmse: self.target_relmse,
            equal_time: self.equal_time,
            threads: self.threads,
            quiet: self.quiet,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        bench: BenchArgs,
    }

    fn resolve(args: &[&str]) -> Result<BenchConfig, BenchError> {
        let mut v = vec!["bench", "scene.toml"];
        v.extend_from_slice(args);
        Cli::try_parse_from(v).unwrap().bench.resolve()
    }

    #[test]
    fn lecture_preset_and_overrides() {
        let c = resolve(&["--preset", "lecture"]).unwrap();
        assert_eq!(c.estimators, LECTURE_METHODS.to_vec());
        assert_eq!(c.ladder, LECTURE_LADDER.to_vec());
        assert_eq!((c.size, c.seeds.len()), (Some((256, 256)), 2));
        let c = resolve(&["--preset", "lecture", "--size", "32x16", "--repeats", "3"]).unwrap();
        assert_eq!((c.size, c.seeds.clone()), (Some((32, 16)), vec![1, 2, 3]));
        let c = resolve(&["--estimators", "area,uniform", "--samples", "2,8"]).unwrap();
        assert_eq!(
            c.estimators,
            vec![DirectMethod::Area, DirectMethod::Uniform]
        );
        assert_eq!(c.ladder, vec![2, 8]);
    }

    #[test]
    fn thread_counts_beyond_the_machine_are_lowered() {
        let most = crate::threads::available_cores() * crate::threads::PER_CORE_LIMIT;
        assert_eq!(
            resolve(&["--threads", "100000"]).unwrap().threads,
            Some(most.min(100_000))
        );
        assert_eq!(resolve(&["--threads", "1"]).unwrap().threads, Some(1));
        assert_eq!(resolve(&[]).unwrap().threads, None);
    }

    #[test]
    fn bad_values_are_refused() {
        for args in [
            &["--samples", "4,4"][..],
            &["--samples", "0,4"],
            &["--estimators", "area,nope"],
            &["--estimators", "area,area"],
            &["--spp", "0"],
            &["--repeats", "0"],
            &["--size", "0x4"],
            &["--target-relmse", "0"],
        ] {
            assert!(
                matches!(resolve(args), Err(BenchError::Args(_))),
                "{args:?}"
            );
        }
    }
}
