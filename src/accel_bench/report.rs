//! `bench-accel`'s files: `accel-build.csv`, `accel-trace.csv`, `accel-parity.csv` (one row per
//! measurement), `accel.md` (the tables), `accel-parity.txt` (the disagreements, listed) and the
//! plots ([`super::plot`]).

#![forbid(unsafe_code)]

use super::{BenchError, BuildRow, MeshResult, Parity, RayKind, Spread, TraceRow};
use crate::accel::Backend;
use std::fmt::Write as _;
use std::path::Path;

pub const BUILD_HEADER: &str = "mesh,backend,triangles,threads,median_s,min_s,max_s,bytes";
pub const TRACE_HEADER: &str =
    "mesh,backend,triangles,kind,packets,rays,median_mrays,min_mrays,max_mrays,hit_fraction";
pub const PARITY_HEADER: &str =
    "mesh,backend,triangles,kind,rays,same,ties,grazing,other,same_fraction";

/// The three CSV texts of `results`: builds, traces, parity.
pub fn csv(results: &[MeshResult]) -> [String; 3] {
    let mut b = format!("{BUILD_HEADER}\n");
    let mut t = format!("{TRACE_HEADER}\n");
    let mut p = format!("{PARITY_HEADER}\n");
    for m in results {
        for r in &m.builds {
            let _ = writeln!(
                b,
                "{},{},{},{},{:.5},{:.5},{:.5},{}",
                m.label,
                r.backend,
                r.triangles,
                r.threads,
                r.seconds.median,
                r.seconds.min,
                r.seconds.max,
                r.bytes
            );
        }
        for r in &m.traces {
            let _ = writeln!(
                t,
                "{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.5}",
                m.label,
                r.backend,
                r.triangles,
                r.kind.name(),
                r.packets,
                r.rays,
                r.mrays.median,
                r.mrays.min,
                r.mrays.max,
                r.hit_fraction
            );
        }
        for r in &m.parity {
            let q = &r.parity;
            let _ = writeln!(
                p,
                "{},{},{},{},{},{},{},{},{},{:.6}",
                m.label,
                r.backend,
                r.triangles,
                r.kind.name(),
                q.rays,
                q.same,
                q.ties,
                q.grazing,
                q.other,
                q.fraction()
            );
        }
    }
    [b, t, p]
}

fn fields(line: &str, n: usize, at: usize) -> Result<Vec<&str>, String> {
    let f: Vec<&str> = line.split(',').collect();
    if f.len() != n {
        return Err(format!("line {at}: {} fields, expected {n}", f.len()));
    }
    Ok(f)
}

fn num<T: std::str::FromStr>(s: &str, at: usize) -> Result<T, String> {
    s.parse()
        .map_err(|_| format!("line {at}: bad number {s:?}"))
}

fn backend(s: &str, at: usize) -> Result<Backend, String> {
    s.parse()
        .map_err(|_| format!("line {at}: unknown backend {s:?}"))
}

/// Rows of `accel-build.csv` and `accel-trace.csv` back, for plotting a finished run; a result
/// per mesh label, in first-seen order.
/// The non-blank rows of a CSV whose first line must be `header`, each with its line number and
/// its `n` fields.
fn rows<'a>(
    text: &'a str,
    header: &str,
    what: &str,
    n: usize,
) -> Result<Vec<(usize, Vec<&'a str>)>, String> {
    let mut lines = text.lines();
    if lines.next() != Some(header) {
        return Err(format!("not a bench-accel {what} CSV (header differs)"));
    }
    let rows = lines.enumerate().filter(|(_, l)| !l.trim().is_empty());
    rows.map(|(i, l)| Ok((i + 2, fields(l, n, i + 2)?)))
        .collect()
}

pub fn read_csv(build: &str, trace: &str) -> Result<Vec<MeshResult>, String> {
    let mut out: Vec<MeshResult> = Vec::new();
    fn entry<'a>(out: &'a mut Vec<MeshResult>, label: &str, n: usize) -> &'a mut MeshResult {
        if let Some(i) = out.iter().position(|m| m.label == label) {
            return &mut out[i];
        }
        out.push(MeshResult {
            label: label.to_owned(),
            triangles: n,
            ..MeshResult::default()
        });
        out.last_mut().expect("just pushed")
    }
    for (at, f) in rows(build, BUILD_HEADER, "build", 8)? {
        let n = num(f[2], at)?;
        entry(&mut out, f[0], n).builds.push(BuildRow {
            backend: backend(f[1], at)?,
            triangles: n,
            threads: num(f[3], at)?,
            seconds: Spread {
                median: num(f[4], at)?,
                min: num(f[5], at)?,
                max: num(f[6], at)?,
            },
            bytes: num(f[7], at)?,
        });
    }
    for (at, f) in rows(trace, TRACE_HEADER, "trace", 10)? {
        let n = num(f[2], at)?;
        entry(&mut out, f[0], n).traces.push(TraceRow {
            backend: backend(f[1], at)?,
            triangles: n,
            kind: f[3].parse().map_err(|e| format!("line {at}: {e}"))?,
            packets: num(f[4], at)?,
            rays: num(f[5], at)?,
            mrays: Spread {
                median: num(f[6], at)?,
                min: num(f[7], at)?,
                max: num(f[8], at)?,
            },
            hit_fraction: num(f[9], at)?,
        });
    }
    Ok(out)
}

fn trace(m: &MeshResult, b: Backend, k: RayKind, packets: bool) -> Option<&TraceRow> {
    m.traces
        .iter()
        .find(|t| t.backend == b && t.kind == k && t.packets == packets)
}

fn spread_cell(s: &Spread, digits: usize) -> String {
    format!("{:.d$} ({:.d$}–{:.d$})", s.median, s.min, s.max, d = digits)
}

fn backends(m: &MeshResult) -> Vec<Backend> {
    let mut out = Vec::new();
    for b in m
        .builds
        .iter()
        .map(|b| b.backend)
        .chain(m.traces.iter().map(|t| t.backend))
    {
        if !out.contains(&b) {
            out.push(b);
        }
    }
    out
}

/// The Markdown tables of `results`: per mesh, build and throughput (median, then the fastest
/// and slowest pass), time per ray relative to Embree's, and parity with Embree.
pub fn markdown(results: &[MeshResult]) -> String {
    let mut s = String::new();
    for m in results {
        let rays: Vec<String> = m
            .rays
            .iter()
            .map(|(k, n)| format!("{} {n}", k.name()))
            .collect();
        let _ = writeln!(
            s,
            "### {} triangles{}\n\nRays: {}.\n",
            m.triangles,
            if m.label == m.triangles.to_string() || m.label.parse::<usize>().is_ok() {
                String::new()
            } else {
                format!(" ({})", m.label)
            },
            rays.join(", ")
        );
        let threads: Vec<usize> = {
            let mut t: Vec<usize> = m.builds.iter().map(|b| b.threads).collect();
            t.sort_unstable();
            t.dedup();
            t
        };
        let _ = write!(s, "| backend |");
        for t in &threads {
            let _ = write!(s, " build s, {t} thr |");
        }
        let _ = write!(s, " B/tri |");
        for k in RayKind::ALL {
            let _ = write!(s, " {} Mrays/s |", k.name());
        }
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "|---|{}--:|{}",
            "--:|".repeat(threads.len()),
            "--:|".repeat(RayKind::ALL.len())
        );
        for b in backends(m) {
            for packets in [false, true] {
                if packets && !m.traces.iter().any(|t| t.backend == b && t.packets) {
                    continue;
                }
                let _ = write!(
                    s,
                    "| {}{} |",
                    b.name(),
                    if packets { " (packets)" } else { "" }
                );
                for &t in &threads {
                    let cell = m
                        .builds
                        .iter()
                        .find(|r| r.backend == b && r.threads == t)
                        .filter(|_| !packets)
                        .map_or("".into(), |r| spread_cell(&r.seconds, 3));
                    let _ = write!(s, " {cell} |");
                }
                let bytes = m
                    .builds
                    .iter()
                    .find(|r| r.backend == b)
                    .filter(|_| !packets)
                    .map_or("".into(), |r| {
                        format!("{:.0}", r.bytes as f64 / m.triangles.max(1) as f64)
                    });
                let _ = write!(s, " {bytes} |");
                for k in RayKind::ALL {
                    let cell = trace(m, b, k, packets).map_or("".into(), |r| {
                        spread_cell(&r.mrays, if r.mrays.median < 1.0 { 3 } else { 2 })
                    });
                    let _ = write!(s, " {cell} |");
                }
                let _ = writeln!(s);
            }
        }
        // Time per ray relative to Embree's single rays (median over median).
        let _ = writeln!(
            s,
            "\nTime per ray relative to Embree's single rays (> 1: slower than Embree):\n"
        );
        let _ = write!(s, "| backend |");
        for k in RayKind::ALL {
            let _ = write!(s, " {} |", k.name());
        }
        let _ = writeln!(s, "\n|---|{}", "--:|".repeat(RayKind::ALL.len()));
        for b in backends(m).into_iter().filter(|&b| b != Backend::Embree) {
            let _ = write!(s, "| {} |", b.name());
            for k in RayKind::ALL {
                let cell = match (trace(m, Backend::Embree, k, false), trace(m, b, k, false)) {
                    (Some(e), Some(r)) => format!("{:.2}", e.mrays.median / r.mrays.median),
                    _ => String::new(),
                };
                let _ = write!(s, " {cell} |");
            }
            let _ = writeln!(s);
        }
        if !m.parity.is_empty() {
            let _ = writeln!(
                s,
                "\nParity with Embree: rays with the same closest primitive (camera, bounce) or \
                 the same occlusion (ao, shadow); disagreements as ties / grazing / other:\n"
            );
            let _ = write!(s, "| backend |");
            for k in RayKind::ALL {
                let _ = write!(s, " {} |", k.name());
            }
            let _ = writeln!(s, "\n|---|{}", "--:|".repeat(RayKind::ALL.len()));
            for b in backends(m).into_iter().filter(|&b| b != Backend::Embree) {
                let _ = write!(s, "| {} |", b.name());
                for k in RayKind::ALL {
                    let cell = m
                        .parity
                        .iter()
                        .find(|p| p.backend == b && p.kind == k)
                        .map_or(String::new(), |p| parity_cell(&p.parity));
                    let _ = write!(s, " {cell} |");
                }
                let _ = writeln!(s);
            }
        }
        let _ = writeln!(s);
    }
    s
}

fn parity_cell(p: &Parity) -> String {
    format!(
        "{:.4} % ({}/{}/{})",
        100.0 * p.fraction(),
        p.ties,
        p.grazing,
        p.other
    )
}

/// Every listed disagreement, per mesh and backend.
pub fn parity_listing(results: &[MeshResult]) -> String {
    let mut s = String::new();
    for m in results {
        for p in &m.parity {
            for e in &p.parity.examples {
                let _ = writeln!(s, "{} {}: {e}", m.label, p.backend);
            }
        }
    }
    s
}

/// Writes every file of `results` into `out_dir` (created if missing).
pub fn write_all(results: &[MeshResult], out_dir: &Path) -> Result<(), BenchError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| BenchError::Io { path, source }
    };
    std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
    let [b, t, p] = csv(results);
    for (name, text) in [
        ("accel-build.csv", b),
        ("accel-trace.csv", t),
        ("accel-parity.csv", p),
        ("accel.md", markdown(results)),
        ("accel-parity.txt", parity_listing(results)),
    ] {
        let path = out_dir.join(name);
        std::fs::write(&path, text).map_err(io(&path))?;
    }
    super::plot::write_plots(results, out_dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<MeshResult> {
        let s = |m| Spread {
            median: m,
            min: m * 0.9,
            max: m * 1.1,
        };
        let mut out = Vec::new();
        for n in [1000usize, 10_000] {
            let mut m = MeshResult {
                label: n.to_string(),
                triangles: n,
                rays: vec![(RayKind::Camera, 10)],
                ..MeshResult::default()
            };
            for b in [Backend::Embree, Backend::Obvhs] {
                m.builds.push(BuildRow {
                    backend: b,
                    triangles: n,
                    threads: 1,
                    seconds: s(0.5),
                    bytes: 64 * n,
                });
                for k in RayKind::ALL {
                    m.traces.push(TraceRow {
                        backend: b,
                        triangles: n,
                        kind: k,
                        packets: false,
                        rays: 10,
                        mrays: s(if b == Backend::Embree { 4.0 } else { 2.0 }),
                        hit_fraction: 0.5,
                    });
                }
            }
            out.push(m);
        }
        out
    }

    #[test]
    fn csv_reads_back_and_markdown_has_the_ratios() {
        let results = sample();
        let [b, t, _] = csv(&results);
        let back = read_csv(&b, &t).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[1].traces, results[1].traces);
        assert_eq!(back[0].builds, results[0].builds);
        let md = markdown(&results);
        // Embree at 4 Mrays/s, obvhs at 2: each ray takes twice Embree's time.
        assert!(md.contains("| obvhs | 2.00 | 2.00 | 2.00 | 2.00 |"), "{md}");
        assert!(md.contains("| embree | 0.500 (0.450–0.550) | 64 |"), "{md}");
        assert!(read_csv("a,b\n", &t).is_err());
    }
}
