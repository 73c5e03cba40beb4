//! The sweep's tables (CSV, `.` decimal separator, Reals in the shortest text that reads
//! back to the same f64):
//!
//! - `sweep.csv`, one row per run in run order: `run`, one column per swept parameter
//!   (`Component.parameter`), per tracking pair of the system's `[report]`
//!   `rms_last:<output>` and `max_last:<output>`, then `diverged` (0/1), `error` (empty
//!   or the message on one line), `wall_s`, and the phases of the run `load_s`, `init_s`,
//!   `step_s`, `metrics_s`. Metric cells are empty for a failed run. Everything but the
//!   five timing columns is identical whatever the number of jobs or hosts.
//! - `sweep_periods.csv`, long format: `run,output,period,rms` — the RMS of every full
//!   period of every tracking pair (periods 1, 2, …; rows of a failed run are absent).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};

use super::expand::cell;
use super::metrics::tracking_outputs;
use super::run::RunResult;
use super::spec::Sweep;

/// Names of the columns that hold timings (they differ from run to run of the sweep).
pub const TIMING_COLUMNS: [&str; 5] = ["wall_s", "load_s", "init_s", "step_s", "metrics_s"];

/// A CSV text cell: as is, or quoted (RFC 4180) when it holds a comma, quote or line break.
pub fn text_cell(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

fn num(x: f64) -> String {
    ryu::Buffer::new().format(x).to_owned()
}

fn secs(d: std::time::Duration) -> String {
    format!("{:.6}", d.as_secs_f64())
}

/// The header of `sweep.csv`.
pub fn header(sweep: &Sweep) -> Vec<String> {
    let mut h = vec!["run".to_owned()];
    h.extend(sweep.params().iter().map(|p| p.name.clone()));
    for o in tracking_outputs(&sweep.base) {
        h.push(format!("rms_last:{o}"));
        h.push(format!("max_last:{o}"));
    }
    h.extend(["diverged", "error"].map(String::from));
    h.extend(TIMING_COLUMNS.map(String::from));
    h
}

/// The cells of one row of `sweep.csv`.
pub fn row(sweep: &Sweep, r: &RunResult) -> Vec<String> {
    let mut c = vec![r.run.to_string()];
    c.extend(sweep.run_values(r.run).iter().map(|v| text_cell(&cell(v))));
    let n = tracking_outputs(&sweep.base).len();
    for i in 0..n {
        match &r.metrics {
            Some(m) if i < m.rms_last.len() => {
                c.push(num(m.rms_last[i]));
                c.push(num(m.max_last[i]));
            }
            _ => c.extend([String::new(), String::new()]),
        }
    }
    c.push(u8::from(r.diverged).to_string());
    c.push(text_cell(r.error.as_deref().unwrap_or("")));
    c.extend([r.wall, r.load, r.init, r.step, r.metrics_time].map(secs));
    c
}

/// The text of `sweep.csv` for `results` (in run order).
pub fn sweep_csv(sweep: &Sweep, results: &[RunResult]) -> String {
    let mut s = header(sweep).join(",");
    s.push('\n');
    for r in results {
        s += &row(sweep, r).join(",");
        s.push('\n');
    }
    s
}

/// The text of `sweep_periods.csv` for `results`.
pub fn periods_csv(sweep: &Sweep, results: &[RunResult]) -> String {
    let outputs = tracking_outputs(&sweep.base);
    let mut s = String::from("run,output,period,rms\n");
    for r in results {
        let Some(m) = &r.metrics else { continue };
        for (o, per) in outputs.iter().zip(&m.rms_periods) {
            for (k, v) in per.iter().enumerate() {
                let _ = writeln!(s, "{},{},{},{}", r.run, text_cell(o), k + 1, num(*v));
            }
        }
    }
    s
}

/// Writes `text` to `path`, creating its folder.
pub fn write(path: &Path, text: &str) -> Result<()> {
    if let Some(d) = path.parent()
        && !d.as_os_str().is_empty()
    {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// A CSV table read back: header and rows of text cells.
#[derive(Clone, Debug, Default)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Reads a CSV file.
    pub fn read(path: &Path) -> Result<Table> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_path(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let header = r.headers()?.iter().map(String::from).collect();
        let mut rows = Vec::new();
        for rec in r.records() {
            let rec = rec.with_context(|| format!("{}: malformed row", path.display()))?;
            rows.push(rec.iter().map(String::from).collect());
        }
        Ok(Table { header, rows })
    }

    /// Index of column `name`.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// Column `i` of every row as numbers (NaN for empty or non-numeric cells).
    pub fn numbers(&self, i: usize) -> Vec<f64> {
        self.rows
            .iter()
            .map(|r| r.get(i).and_then(|c| c.parse().ok()).unwrap_or(f64::NAN))
            .collect()
    }
}
