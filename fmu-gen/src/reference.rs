//! The one-period reference file of a generated controller: CSV with the header
//! `time,<one column per output, in model order>` and one row per sample, at
//! t = 0, Ts, 2Ts, … (the period is rows·Ts; Ts is the file's step).

use std::path::Path;

use crate::manifest::{self, Generated};

/// The reference file of a generated FMU, read from its resources (`None`: generated
/// without one).
pub fn of(g: &Generated) -> Result<Option<PeriodReference>, String> {
    let Some(file) = &g.manifest.reference else {
        return Ok(None);
    };
    let path = manifest::resource(&g.dir, file).map_err(|e| format!("reference: {e}"))?;
    PeriodReference::from_file(&path, &g.model.outputs)
        .map(Some)
        .map_err(|e| format!("reference resources/{file}: {e}"))
}

/// One period of a reference, sampled at Ts.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodReference {
    /// The sample time: the step of the file's time column.
    pub ts: f64,
    /// Number of outputs p (columns after `time`).
    pub outputs: usize,
    /// r(k) for k = 0..N, row-major (N·p values).
    pub values: Vec<f64>,
}

impl PeriodReference {
    /// Samples N in one period.
    pub fn samples(&self) -> usize {
        self.values.len() / self.outputs
    }

    /// The period N·Ts.
    pub fn period(&self) -> f64 {
        self.samples() as f64 * self.ts
    }

    /// r(k) (periodic in k) into `r`.
    pub fn at(&self, k: u64, r: &mut [f64]) {
        let n = self.samples() as u64;
        let row = (k % n) as usize * self.outputs;
        r.copy_from_slice(&self.values[row..row + self.outputs]);
    }

    /// Parses the text of a reference file for a model with the outputs `outputs`. Every
    /// malformed place is named (`line 3, column 2`).
    pub fn parse(text: &str, outputs: &[String]) -> Result<PeriodReference, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err("empty file: expected the header time,<outputs>".into());
        };
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        if cols.first() != Some(&"time") || cols.len() != outputs.len() + 1 {
            return Err(format!(
                "line 1: header '{header}': expected time and one column per output of the model ({}), in model order",
                outputs.join(", ")
            ));
        }
        let p = outputs.len();
        let mut times = Vec::new();
        let mut values = Vec::new();
        for (i, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != p + 1 {
                return Err(format!(
                    "line {}: {} fields, expected {}",
                    i + 1,
                    fields.len(),
                    p + 1
                ));
            }
            for (c, f) in fields.iter().enumerate() {
                let x: f64 = f.parse().map_err(|_| {
                    format!("line {}, column {}: '{f}' is not a number", i + 1, c + 1)
                })?;
                if !x.is_finite() {
                    return Err(format!("line {}, column {}: not finite", i + 1, c + 1));
                }
                if c == 0 {
                    times.push((i + 1, x));
                } else {
                    values.push(x);
                }
            }
        }
        if times.len() < 2 {
            return Err("fewer than two rows: one period needs at least two samples".into());
        }
        if times[0].1 != 0.0 {
            return Err(format!("line {}: the first time must be 0", times[0].0));
        }
        let ts = times[1].1;
        if ts <= 0.0 {
            return Err(format!("line {}: the time must increase", times[1].0));
        }
        for (k, &(line, t)) in times.iter().enumerate() {
            // Uniform within rounding of the written times (k·Ts printed in decimal).
            if (t - k as f64 * ts).abs() > 1e-9 * ts.max(k as f64 * ts) {
                return Err(format!(
                    "line {line}: time {t} is not {k}·Ts = {} (rows must be at t = 0, Ts, 2Ts, … with Ts = {ts}, the file's first step)",
                    k as f64 * ts
                ));
            }
        }
        Ok(PeriodReference {
            ts,
            outputs: p,
            values,
        })
    }

    /// Reads and parses a reference file.
    pub fn from_file(path: &Path, outputs: &[String]) -> Result<PeriodReference, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read it: {e}", path.display()))?;
        Self::parse(&text, outputs).map_err(|e| format!("{}: {e}", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: usize) -> Vec<String> {
        (1..=n).map(|i| format!("y{i}")).collect()
    }

    #[test]
    fn a_period_is_read_and_repeats() {
        let r = PeriodReference::parse("time,y1,y2\n0,1,2\n0.1,3,4\n0.2,5,6\n", &names(2)).unwrap();
        assert_eq!((r.ts, r.samples()), (0.1, 3));
        assert!((r.period() - 0.3).abs() < 1e-15);
        let mut x = [0.0; 2];
        r.at(4, &mut x);
        assert_eq!(x, [3.0, 4.0]);
    }

    #[test]
    fn malformed_files_name_the_place() {
        let p = |t: &str| PeriodReference::parse(t, &names(1)).unwrap_err();
        assert!(p("t,y1\n0,1\n").starts_with("line 1: header"));
        assert_eq!(
            p("time,y1\n0,1\n0.1,x\n"),
            "line 3, column 2: 'x' is not a number"
        );
        assert_eq!(p("time,y1\n0,1\n0.1\n"), "line 3: 1 fields, expected 2");
        assert!(p("time,y1\n0,1\n0.1,1\n0.25,1\n").starts_with("line 4: time 0.25"));
        assert!(p("time,y1\n0.5,1\n1,1\n").starts_with("line 2: the first time"));
        assert!(p("time,y1\n0,1\n").starts_with("fewer than two rows"));
    }
}
