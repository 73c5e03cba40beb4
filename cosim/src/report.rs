//! The tracking-error table: for each `[report] tracking` pair, e = output − reference
//! over the last period of the run, its RMS and its largest magnitude.
//!
//! The last period is the last P = round(period / step) communication points, i.e.
//! t ∈ (stop − period, stop] (for the demo: 400 samples, t = 40.05 … 60 s). A run shorter
//! than one period (or stopped early) uses what it has.

use std::fmt::Write;

use crate::recording::Recording;
use crate::system::System;

/// Errors of one tracking pair.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingError {
    /// Label ("joint 1").
    pub label: String,
    /// RMS of e over the window.
    pub rms: f64,
    /// max |e| over the window.
    pub max_abs: f64,
}

/// The table.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorTable {
    /// Start of the window: the samples are those after it, t ∈ (from, to] (for a
    /// run shorter than a period: from its first sample on).
    pub from: f64,
    /// Last time of the window.
    pub to: f64,
    /// Whether the window is a full period.
    pub full_period: bool,
    /// Unit of the errors (of the first output), if declared.
    pub unit: Option<String>,
    /// One row per tracking pair.
    pub rows: Vec<TrackingError>,
}

/// The period used when a report's period does not resolve to a positive number [s].
pub const FALLBACK_PERIOD: f64 = 20.0;

/// Samples in a period: P = round(period / step), at least 1.
fn period_samples(step: f64, period: f64) -> usize {
    (period / step).round().max(1.0) as usize
}

/// The window of the last period: rows `first..rec.time.len()`, and whether it is full.
pub fn last_period(rec: &Recording, step: f64, period: f64) -> (usize, bool) {
    let n = rec.time.len();
    let p = period_samples(step, period);
    if n > p { (n - p, true) } else { (0, false) }
}

/// The rows the table and the last-period plot read: the P rows of the last period and
/// the one before it (the window's open left end), P + 1. A recording of the last P + 1
/// rows of a run gives the same table and plot as one of all its rows.
pub fn window_rows(step: f64, period: f64) -> usize {
    period_samples(step, period) + 1
}

/// Compute the table (None without tracking pairs or rows).
pub fn error_table(sys: &System, rec: &Recording, period: f64) -> Option<ErrorTable> {
    let report = sys.report.as_ref()?;
    if report.tracking.is_empty() || rec.time.is_empty() {
        return None;
    }
    let (first, full) = last_period(rec, sys.step, period);
    let mut rows = Vec::new();
    for t in &report.tracking {
        let y = rec.column(&sys.node_name(t.output))?;
        let r = rec.column(&sys.node_name(t.reference))?;
        let (mut sum, mut max) = (0.0, 0.0f64);
        let count = rec.time.len() - first;
        for k in first..rec.time.len() {
            let e = y.get(k) - r.get(k);
            sum += e * e;
            max = max.max(e.abs());
        }
        rows.push(TrackingError {
            label: t.label.clone(),
            rms: (sum / count as f64).sqrt(),
            max_abs: max,
        });
    }
    Some(ErrorTable {
        // The window (stop − period, stop]: its open left end is the row before it.
        from: if full {
            rec.time[first - 1]
        } else {
            rec.time[0]
        },
        to: *rec.time.last().unwrap(),
        full_period: full,
        unit: sys.node_unit(report.tracking[0].output).map(str::to_owned),
        rows,
    })
}

fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e5).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.3e}")
    }
}

impl ErrorTable {
    /// The table as text.
    pub fn render(&self) -> String {
        let unit = self
            .unit
            .as_deref()
            .map(|u| format!(" [{u}]"))
            .unwrap_or_default();
        let title = if self.full_period {
            format!(
                "last period ({} s – {} s)",
                num_t(self.from),
                num_t(self.to)
            )
        } else {
            format!(
                "whole run, shorter than a period ({} s – {} s)",
                num_t(self.from),
                num_t(self.to)
            )
        };
        let c1 = format!("RMS{unit}");
        let c2 = format!("max |e|{unit}");
        let w0 = self
            .rows
            .iter()
            .map(|r| r.label.chars().count())
            .chain([title.chars().count()])
            .max()
            .unwrap_or(0)
            + 3;
        let w1 = c1.chars().count().max(10) + 3;
        let mut s = String::new();
        let _ = writeln!(s, "{title:<w0$}{c1:<w1$}{c2}");
        for r in &self.rows {
            let _ = writeln!(s, "{:<w0$}{:<w1$}{}", r.label, num(r.rms), num(r.max_abs));
        }
        s
    }
}

fn num_t(t: f64) -> String {
    let r = (t * 1e6).round() / 1e6;
    format!("{r}")
}
