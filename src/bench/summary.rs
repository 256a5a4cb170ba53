//! Curves (mean error against mean time per rung, over seeds) and `summary.md`: the time each
//! estimator needs to reach a target relMSE, interpolated linearly in log-log between the two
//! rungs that bracket it, and the speed-up against the lecture's baseline (Fibonacci with
//! [`BASELINE_SAMPLES`] directions): how much sooner an estimator reaches the baseline's error.

use super::{Row, BASELINE_SAMPLES};
use std::fmt::Write as _;

/// One rung of one estimator, over its seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvePoint {
    pub samples: u32,
    pub seconds: f64,
    pub relmse: f64,
    pub relmse_min: f64,
    pub relmse_max: f64,
    pub runs: usize,
}

/// One estimator's rungs in ladder order.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub estimator: String,
    pub points: Vec<CurvePoint>,
}

/// Groups rows by estimator (first-seen order) and rung (increasing N); means over seeds.
pub fn curves(rows: &[Row]) -> Vec<Curve> {
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if !names.contains(&r.estimator.as_str()) {
            names.push(&r.estimator);
        }
    }
    names
        .into_iter()
        .map(|name| {
            let mut ns: Vec<u32> = rows
                .iter()
                .filter(|r| r.estimator == name)
                .map(|r| r.samples)
                .collect();
            ns.sort_unstable();
            ns.dedup();
            let points = ns
                .into_iter()
                .map(|n| {
                    let runs: Vec<&Row> = rows
                        .iter()
                        .filter(|r| r.estimator == name && r.samples == n)
                        .collect();
                    let k = runs.len() as f64;
                    CurvePoint {
                        samples: n,
                        seconds: runs.iter().map(|r| r.seconds).sum::<f64>() / k,
                        relmse: runs.iter().map(|r| r.relmse).sum::<f64>() / k,
                        relmse_min: runs.iter().map(|r| r.relmse).fold(f64::INFINITY, f64::min),
                        relmse_max: runs.iter().map(|r| r.relmse).fold(0.0, f64::max),
                        runs: runs.len(),
                    }
                })
                .collect();
            Curve {
                estimator: name.to_string(),
                points,
            }
        })
        .collect()
}

/// When a curve reaches an error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeTo {
    /// Between two rungs, interpolated in log-log.
    Interpolated(f64),
    /// Already at the first rung, which took this long: the time is at most this.
    AtMost(f64),
    /// No rung reaches it; the best error seen.
    NotReached { best: f64 },
}

/// The time `curve` needs to reach `target` relMSE: the first pair of consecutive rungs whose
/// errors bracket the target, with log(seconds) linear in log(relMSE) between them.
pub fn time_to_error(curve: &Curve, target: f64) -> TimeTo {
    let p = &curve.points;
    let Some(first) = p.first() else {
        return TimeTo::NotReached { best: f64::NAN };
    };
    if first.relmse <= target {
        return TimeTo::AtMost(first.seconds);
    }
    for w in p.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if a.relmse > target && b.relmse <= target {
            let (la, lb) = (a.relmse.ln(), b.relmse.ln());
            let f = if la == lb {
                1.0
            } else {
                (target.ln() - la) / (lb - la)
            };
            let ls = a.seconds.ln() + f * (b.seconds.ln() - a.seconds.ln());
            return TimeTo::Interpolated(ls.exp());
        }
    }
    TimeTo::NotReached {
        best: p.iter().map(|q| q.relmse).fold(f64::INFINITY, f64::min),
    }
}

fn fmt_time(t: TimeTo) -> String {
    match t {
        TimeTo::Interpolated(s) => format!("{s:.3} s"),
        TimeTo::AtMost(s) => format!("≤ {s:.3} s (first rung)"),
        TimeTo::NotReached { best } => format!("not reached (best {best:.3e})"),
    }
}

/// The baseline point: Fibonacci at [`BASELINE_SAMPLES`] directions (with the first sampler
/// when curves are named by sampler too), if it was run.
pub fn baseline(curves: &[Curve]) -> Option<CurvePoint> {
    curves
        .iter()
        .find(|c| c.estimator == "fibonacci" || c.estimator.starts_with("fibonacci ("))?
        .points
        .iter()
        .find(|p| p.samples == BASELINE_SAMPLES)
        .cloned()
}

/// The speed-up of `curve` over the baseline: baseline seconds / the time `curve` needs to reach
/// the baseline's relMSE. `(value, is_lower_bound)`; `None` when `curve` never gets there.
pub fn speedup(curve: &Curve, base: &CurvePoint) -> Option<(f64, bool)> {
    match time_to_error(curve, base.relmse) {
        TimeTo::Interpolated(t) => Some((base.seconds / t, false)),
        TimeTo::AtMost(t) => Some((base.seconds / t, true)),
        TimeTo::NotReached { .. } => None,
    }
}

/// What summary.md states about the run besides the numbers.
pub struct SummaryContext<'a> {
    pub scene: &'a str,
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seeds: &'a [u64],
    pub reference: &'a str,
    pub target: f64,
    pub threads: usize,
    pub equal_time: Option<f64>,
}

/// The text of summary.md.
pub fn summary_markdown(rows: &[Row], cx: &SummaryContext) -> String {
    let cs = curves(rows);
    let base = baseline(&cs);
    let mut s = String::new();
    let _ = writeln!(s, "# Run time against error: {}\n", cx.scene);
    let _ = writeln!(
        s,
        "{}x{} pixels, {} spp, seeds {:?}, {} render threads. Reference: {}.",
        cx.width, cx.height, cx.spp, cx.seeds, cx.threads, cx.reference
    );
    let _ = writeln!(
        s,
        "Budget N = directions or light points per shading point; seconds = wall time of the render \
         loop, mean over seeds; relMSE = mean over pixels and channels of (v − ref)² / (|ref| + 0.01)², \
         mean over seeds. Times to an error are interpolated linearly in log-log between the two rungs \
         that bracket it.\n"
    );
    match &base {
        Some(b) => {
            let _ = writeln!(
                s,
                "Baseline (the lecture's): fibonacci with {} directions, {:.3} s, relMSE {:.3e}. \
                 Speed-up = baseline seconds / seconds the estimator needs to reach the baseline's relMSE.\n",
                b.samples, b.seconds, b.relmse
            );
        }
        None => {
            let _ = writeln!(
                s,
                "Baseline: fibonacci with {BASELINE_SAMPLES} directions was not run, so no speed-up is given.\n"
            );
        }
    }
    let _ = writeln!(
        s,
        "| estimator | time to relMSE {:.0e} | time to baseline's relMSE | speed-up vs baseline | best relMSE (N) |",
        cx.target
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for c in &cs {
        let to_target = fmt_time(time_to_error(c, cx.target));
        let (to_base, sp) = match &base {
            Some(b) => (
                fmt_time(time_to_error(c, b.relmse)),
                match speedup(c, b) {
                    Some((v, true)) => format!("≥ {v:.1}×"),
                    Some((v, false)) => format!("{v:.1}×"),
                    None => "—".to_string(),
                },
            ),
            None => ("—".into(), "—".into()),
        };
        let best = c.points.iter().min_by(|a, b| a.relmse.total_cmp(&b.relmse));
        let best = best.map_or("—".to_string(), |p| {
            format!("{:.3e} ({})", p.relmse, p.samples)
        });
        let _ = writeln!(
            s,
            "| {} | {to_target} | {to_base} | {sp} | {best} |",
            c.estimator
        );
    }
    let _ = writeln!(s, "\n## Every rung (means over seeds)\n");
    let _ = writeln!(
        s,
        "| estimator | N | seconds | relMSE | min–max relMSE | efficiency 1/(relMSE·s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for c in &cs {
        for p in &c.points {
            let _ = writeln!(
                s,
                "| {} | {} | {:.4} | {:.3e} | {:.3e}–{:.3e} | {:.3e} |",
                c.estimator,
                p.samples,
                p.seconds,
                p.relmse,
                p.relmse_min,
                p.relmse_max,
                1.0 / (p.relmse * p.seconds)
            );
        }
    }
    if let Some(t) = cx.equal_time {
        let _ = writeln!(
            s,
            "\nequal-time.png: for each estimator the rung (first seed) whose time is nearest {t:.3} s in log time."
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(est: &str, n: u32, seed: u64, seconds: f64, relmse: f64) -> Row {
        Row {
            estimator: est.into(),
            samples: n,
            spp: 1,
            seed,
            seconds,
            rays: 0,
            rmse: 0.0,
            relmse,
            flip: 0.0,
        }
    }

    #[test]
    fn curves_average_over_seeds() {
        let rows = [
            row("area", 4, 1, 1.0, 0.2),
            row("area", 1, 1, 0.5, 1.0),
            row("area", 4, 2, 3.0, 0.4),
        ];
        let c = curves(&rows);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].points[0].samples, 1);
        let p = &c[0].points[1];
        assert_eq!((p.seconds, p.runs), (2.0, 2));
        assert!((p.relmse - 0.3).abs() < 1e-12);
        assert_eq!((p.relmse_min, p.relmse_max), (0.2, 0.4));
    }

    #[test]
    fn log_log_interpolation_is_exact_on_a_power_law() {
        // relMSE = 1/t: the time to 0.1 is exactly 10 s, between rungs at 1 s and 100 s.
        let c = Curve {
            estimator: "x".into(),
            points: [(1.0, 1.0), (100.0, 0.01)]
                .iter()
                .enumerate()
                .map(|(i, &(t, e))| CurvePoint {
                    samples: 1 + i as u32,
                    seconds: t,
                    relmse: e,
                    relmse_min: e,
                    relmse_max: e,
                    runs: 1,
                })
                .collect(),
        };
        match time_to_error(&c, 0.1) {
            TimeTo::Interpolated(t) => assert!((t - 10.0).abs() < 1e-9, "{t}"),
            other => panic!("{other:?}"),
        }
        assert_eq!(time_to_error(&c, 2.0), TimeTo::AtMost(1.0));
        assert_eq!(time_to_error(&c, 1e-3), TimeTo::NotReached { best: 0.01 });
    }

    #[test]
    fn speedup_against_fibonacci_1024() {
        let rows = [
            row("fibonacci", 256, 1, 2.0, 0.2),
            row("fibonacci", 1024, 1, 8.0, 0.1),
            row("area", 1, 1, 0.1, 1.0),
            row("area", 16, 1, 1.0, 0.01),
        ];
        let cs = curves(&rows);
        let b = baseline(&cs).unwrap();
        assert_eq!((b.seconds, b.relmse), (8.0, 0.1));
        // area reaches 0.1 half-way in log between 0.1 s and 1 s: at 10^-0.5 s.
        let (v, lower) = speedup(&cs[1], &b).unwrap();
        assert!(!lower && (v - 8.0 / 10f64.powf(-0.5)).abs() < 1e-9, "{v}");
        let md = summary_markdown(
            &rows,
            &SummaryContext {
                scene: "s",
                width: 4,
                height: 4,
                spp: 1,
                seeds: &[1],
                reference: "r",
                target: 0.01,
                threads: 1,
                equal_time: None,
            },
        );
        assert!(
            md.contains("| area | ≤ 1.000 s") || md.contains("| area | 1.000 s"),
            "{md}"
        );
        assert!(md.contains("25.3×"), "{md}");
    }
}
