//! The summary PNG of a sweep, drawn from its table (so a table collected from a cluster
//! is drawn the same way): one panel per tracking pair, the metric (`rms_last` by default)
//! against the x parameter (the first axis); with a series parameter (the second axis)
//! one line per value of it, through the median over the other parameters' runs at each
//! x, with every run as a point. Diverged and failed runs are not drawn (their count is in
//! the title). Axes are logarithmic when all values are positive and span ≥ 20×.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Result, bail};

use super::table::Table;
use cosim::chart::{Legend, Panel, Series, Style, write_figure};

/// What to draw: the parameter names from the sweep and its `[plot]` table.
#[derive(Clone, Debug)]
pub struct Choice {
    /// x parameter column.
    pub x: String,
    /// Series parameter column, if any.
    pub series: Option<String>,
    /// `rms_last` or `max_last`.
    pub metric: String,
    /// Whether x is a grid axis (else drawn points only).
    pub x_is_axis: bool,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn wide(v: impl Iterator<Item = f64>) -> bool {
    let (mut lo, mut hi, mut all_pos) = (f64::INFINITY, 0.0f64, true);
    for x in v.filter(|x| x.is_finite()) {
        all_pos &= x > 0.0;
        lo = lo.min(x);
        hi = hi.max(x);
    }
    all_pos && lo.is_finite() && hi / lo >= 20.0
}

/// Writes the summary PNG of `table` to `path`.
pub fn write_png(table: &Table, choice: &Choice, title: &str, path: &Path) -> Result<()> {
    let prefix = format!("{}:", choice.metric);
    let metric_cols: Vec<(usize, String)> = table
        .header
        .iter()
        .enumerate()
        .filter_map(|(i, h)| h.strip_prefix(&prefix).map(|o| (i, o.to_owned())))
        .collect();
    let Some(xi) = table.col(&choice.x) else {
        bail!("the table has no column {}", choice.x);
    };
    if metric_cols.is_empty() {
        bail!(
            "the table has no {} columns (no [report] tracking pairs)",
            choice.metric
        );
    }
    let si = choice.series.as_deref().and_then(|s| table.col(s));
    let (di, ei) = (table.col("diverged"), table.col("error"));
    let ok: Vec<bool> = table
        .rows
        .iter()
        .map(|r| di.is_none_or(|d| r[d] == "0") && ei.is_none_or(|e| r[e].is_empty()))
        .collect();
    let failed = ei.map_or(0, |e| {
        table.rows.iter().filter(|r| !r[e].is_empty()).count()
    });
    let diverged = di.map_or(0, |d| {
        table
            .rows
            .iter()
            .filter(|r| r[d] == "1" && ei.is_none_or(|e| r[e].is_empty()))
            .count()
    });
    let xs = table.numbers(xi);
    let mut panels = Vec::new();
    for (mi, output) in &metric_cols {
        let ys = table.numbers(*mi);
        // series value (text) → (x, y) of the drawn runs, in order of appearance
        let mut groups: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for k in 0..table.rows.len() {
            if ok[k] && xs[k].is_finite() && ys[k].is_finite() {
                let label = si.map_or(String::new(), |s| table.rows[k][s].clone());
                match groups.iter_mut().find(|g| g.0 == label) {
                    Some(g) => g.1.push((xs[k], ys[k])),
                    None => groups.push((label, vec![(xs[k], ys[k])])),
                }
            }
        }
        // Numeric series values in increasing order.
        if groups.iter().all(|g| g.0.parse::<f64>().is_ok()) {
            groups.sort_by(|a, b| {
                let v = |s: &str| s.parse::<f64>().unwrap_or(0.0);
                v(&a.0).total_cmp(&v(&b.0))
            });
        }
        let mut series = Vec::new();
        for (i, (label, pts)) in groups.into_iter().enumerate() {
            let name = match &choice.series {
                Some(s) if si.is_some() => format!("{s} = {label}"),
                _ => String::new(),
            };
            if choice.x_is_axis {
                let mut by_x: BTreeMap<u64, (f64, Vec<f64>)> = BTreeMap::new();
                for &(x, y) in &pts {
                    by_x.entry(x.to_bits() ^ (1 << 63))
                        .or_insert((x, Vec::new()))
                        .1
                        .push(y);
                }
                let mut line: Vec<(f64, f64)> = by_x
                    .into_values()
                    .map(|(x, mut v)| (x, median(&mut v)))
                    .collect();
                line.sort_by(|a, b| a.0.total_cmp(&b.0));
                let repeated = line.len() < pts.len();
                series.push(Series::new(name, i, Style::Solid, line));
                if repeated {
                    series.push(Series::new("", i, Style::Points, pts));
                }
            } else {
                series.push(Series::new(name, i, Style::Points, pts));
            }
        }
        let all: Vec<(f64, f64)> = series.iter().flat_map(|s| s.data.clone()).collect();
        panels.push(Panel {
            title: format!("{} of {output}", choice.metric),
            xlabel: choice.x.clone(),
            ylabel: choice.metric.clone(),
            xlog: wide(all.iter().map(|p| p.0)),
            ylog: wide(all.iter().map(|p| p.1)),
            legend: Legend::UpperRight,
            series,
            ..Panel::default()
        });
    }
    let mut head = format!("{title} — {} runs", table.rows.len());
    if failed + diverged > 0 {
        head += &format!(" ({diverged} diverged, {failed} failed: not drawn)");
    }
    let cols = panels.len().min(2);
    write_figure(path, &head, &panels, cols, (640, 420))
}
