//! `results.csv`: one row per run. Plain comma-separated values; no field needs quoting (names
//! are estimator names, numbers are written with Rust's shortest round-trip formatting).

use super::BenchError;
use crate::fsutil::write_atomic;
use std::path::Path;

/// The header line, in column order.
pub const CSV_HEADER: &str = "estimator,samples,spp,seed,seconds,rays,rmse,relmse,flip,efficiency";

/// One run of one estimator at one budget and seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub estimator: String,
    /// N: directions or light points per shading point.
    pub samples: u32,
    pub spp: u32,
    pub seed: u64,
    /// Wall time of the render loop.
    pub seconds: f64,
    pub rays: u64,
    pub rmse: f64,
    pub relmse: f64,
    /// Mean LDR FLIP; NaN when not computed.
    pub flip: f64,
}

impl Row {
    /// 1 / (relMSE × seconds): higher is better; infinite for an exact image.
    pub fn efficiency(&self) -> f64 {
        1.0 / (self.relmse * self.seconds)
    }

    fn to_line(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{}",
            self.estimator,
            self.samples,
            self.spp,
            self.seed,
            self.seconds,
            self.rays,
            self.rmse,
            self.relmse,
            self.flip,
            self.efficiency()
        )
    }

    fn parse(line: &str) -> Option<Row> {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 10 {
            return None;
        }
        Some(Row {
            estimator: f[0].to_string(),
            samples: f[1].parse().ok()?,
            spp: f[2].parse().ok()?,
            seed: f[3].parse().ok()?,
            seconds: f[4].parse().ok()?,
            rays: f[5].parse().ok()?,
            rmse: f[6].parse().ok()?,
            relmse: f[7].parse().ok()?,
            flip: f[8].parse().ok()?,
        })
    }
}

/// Renders rows as CSV text, header first.
pub fn csv_text(rows: &[Row]) -> String {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&r.to_line());
        s.push('\n');
    }
    s
}

/// Writes `rows` to `path` (through a temporary file and a rename).
pub fn write_csv(path: &Path, rows: &[Row]) -> Result<(), BenchError> {
    write_atomic(path, csv_text(rows).as_bytes()).map_err(|e| BenchError::io(path, e.source))
}

/// Reads a `results.csv` back; a malformed line is an error naming its number.
pub fn read_csv(path: &Path) -> Result<Vec<Row>, BenchError> {
    let text = std::fs::read_to_string(path).map_err(|e| BenchError::io(path, e))?;
    let mut lines = text.lines();
    if lines.next() != Some(CSV_HEADER) {
        return Err(BenchError::Args(format!(
            "{}: the first line is not the header {CSV_HEADER:?}",
            path.display()
        )));
    }
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            Row::parse(l).ok_or_else(|| {
                BenchError::Args(format!("{}:{}: malformed row {l:?}", path.display(), i + 2))
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_through_text() {
        let r = Row {
            estimator: "fibonacci-rotated".into(),
            samples: 64,
            spp: 2,
            seed: 7,
            seconds: 0.125,
            rays: 123456,
            rmse: 0.1,
            relmse: 0.5,
            flip: f64::NAN,
        };
        assert_eq!(r.efficiency(), 16.0);
        let text = csv_text(std::slice::from_ref(&r));
        let line = text.lines().nth(1).unwrap();
        assert!(line.ends_with(",NaN,16"), "{line}");
        let back = Row::parse(line).unwrap();
        assert_eq!(back.estimator, r.estimator);
        assert_eq!((back.samples, back.rays, back.relmse), (64, 123456, 0.5));
        assert!(back.flip.is_nan());
        assert!(Row::parse("area,1,1,1").is_none());
    }
}
