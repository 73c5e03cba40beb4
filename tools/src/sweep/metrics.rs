//! The metrics of one run, from its recording: per tracking pair of the system's
//! `[report]`, e = output − reference;
//!
//! - `rms_last`, `max_last`: RMS and max |e| over the last period, the window of
//!   `cosim run`'s table (`cosim::report::error_table`: the last P = round(period/step)
//!   rows, or the whole run when it is shorter than a period);
//! - the RMS of every full period p = 1, 2, … (rows (p−1)·P+1 ..= p·P, row 0 is t = start);
//! - diverged: a non-finite e anywhere, or (with ≥ 2 full periods) the last full
//!   period's RMS above `growth` × the smallest RMS of the earlier full periods and above
//!   `floor`, for any pair.

use cosim::recording::Recording;
use cosim::report;
use cosim::system::System;

use super::spec::Divergence;

/// Metrics of one run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Metrics {
    /// Per tracking pair: last-period RMS.
    pub rms_last: Vec<f64>,
    /// Per tracking pair: last-period max |e|.
    pub max_last: Vec<f64>,
    /// Per tracking pair: RMS of each full period.
    pub rms_periods: Vec<Vec<f64>>,
    /// Whether the run diverged.
    pub diverged: bool,
}

/// The names of the tracking outputs of `sys` (`ArmPlant.y1`, …), in report order.
pub fn tracking_outputs(sys: &System) -> Vec<String> {
    sys.report
        .as_ref()
        .map(|r| r.tracking.iter().map(|t| sys.node_name(t.output)).collect())
        .unwrap_or_default()
}

/// The errors e = y − r of each tracking pair (empty for a pair whose columns are missing).
fn errors(sys: &System, rec: &Recording) -> Vec<Vec<f64>> {
    let Some(r) = &sys.report else {
        return Vec::new();
    };
    r.tracking
        .iter()
        .map(|t| {
            match (
                rec.column(&sys.node_name(t.output)),
                rec.column(&sys.node_name(t.reference)),
            ) {
                (Some(y), Some(r)) => (0..rec.time.len()).map(|k| y.get(k) - r.get(k)).collect(),
                _ => Vec::new(),
            }
        })
        .collect()
}

/// Whether the per-period RMS `p` shows growth.
fn growing(p: &[f64], d: Divergence) -> bool {
    if p.len() < 2 {
        return false;
    }
    let last = p[p.len() - 1];
    let min_before = p[..p.len() - 1]
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    last > d.floor && last > d.growth * min_before
}

/// The metrics of a run of `sys` with the report period `period` (seconds). With
/// `complete = false` (the run stopped early) only the divergence flag is meaningful.
pub fn compute(sys: &System, rec: &Recording, period: f64, d: Divergence) -> Metrics {
    let es = errors(sys, rec);
    let mut m = Metrics::default();
    if let Some(t) = report::error_table(sys, rec, period) {
        m.rms_last = t.rows.iter().map(|r| r.rms).collect();
        m.max_last = t.rows.iter().map(|r| r.max_abs).collect();
    }
    let p = (period / sys.step).round().max(1.0) as usize;
    let n = rec.time.len();
    let full = n.saturating_sub(1) / p;
    for e in &es {
        let per: Vec<f64> = (1..=full)
            .map(|k| {
                let w = &e[(k - 1) * p + 1..=k * p];
                (w.iter().map(|x| x * x).sum::<f64>() / w.len() as f64).sqrt()
            })
            .collect();
        m.diverged |= e.iter().any(|x| !x.is_finite()) || growing(&per, d);
        m.rms_periods.push(per);
    }
    // f64::max skips NaN: a window with a NaN error has no maximum either.
    for (mx, rms) in m.max_last.iter_mut().zip(&m.rms_last) {
        if rms.is_nan() {
            *mx = f64::NAN;
        }
    }
    m
}
