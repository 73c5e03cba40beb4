//! The one chart model of the workspace: panels of series with linear or logarithmic
//! axes, vertical markers (the harmonic frequencies of a sensitivity plot), solid, thin,
//! dashed, point and stem series. The PNG of a run ([`crate::plot`]) and every figure of
//! the project's study and design analysis are drawn with it. The font is the DejaVu Sans
//! embedded in the binary ([`crate::plot::register_font`]); PNGs are written by
//! [`crate::png_out::save_png`].

use std::path::Path;

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use crate::plot::register_font;
use crate::png_out::{Compression, save_png};
use crate::text_cache::{CachedText, TextCache};

/// A qualitative palette (matplotlib's tab10).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(127, 127, 127),
];

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Solid line.
    Solid,
    /// Dashed line.
    Dashed,
    /// Unconnected points (small crosses).
    Points,
    /// Thin solid line (dense time series).
    Thin,
    /// A stem from 0 to each point with a dot (sequences).
    Stems,
}

/// One data series of a panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Line or points.
    pub style: Style,
    /// (x, y) data; non-finite y values break the line.
    pub data: Vec<(f64, f64)>,
}

impl Series {
    /// A series with `label`, palette colour `i` and `style`.
    pub fn new(label: impl Into<String>, i: usize, style: Style, data: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            color: PALETTE[i % PALETTE.len()],
            style,
            data,
        }
    }
}

/// Where the legend goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Legend {
    /// Upper right corner.
    #[default]
    UpperRight,
    /// Lower right corner.
    LowerRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower left corner.
    LowerLeft,
}

/// Tick label: up to 4 significant digits without trailing zeros, powers of ten as `1e6`.
pub fn tick(v: f64) -> String {
    // Ticks of a linear axis through 0 come out as ±1e-16 and the like.
    if v.abs() < 1e-12 || !v.is_finite() {
        return if v.is_finite() {
            "0".into()
        } else {
            format!("{v}")
        };
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let e = a.log10().floor();
        let m = v / 10f64.powf(e);
        let m = (m * 100.0).round() / 100.0;
        return format!("{}e{}", trim_zeros(&format!("{m:.2}")), e as i32);
    }
    let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    trim_zeros(&format!("{v:.digits$}"))
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// One panel (a chart).
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Caption.
    pub title: String,
    /// x axis label.
    pub xlabel: String,
    /// y axis label.
    pub ylabel: String,
    /// Logarithmic x axis.
    pub xlog: bool,
    /// Logarithmic y axis.
    pub ylog: bool,
    /// Fixed x range (default: the data's).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (default: the data's, padded); values outside are clipped.
    pub y_range: Option<(f64, f64)>,
    /// Vertical marker lines at these x values (light grey).
    pub vlines: Vec<f64>,
    /// Same scale on both axes (pole maps).
    pub equal_aspect: bool,
    /// Legend position.
    pub legend: Legend,
    /// Tick labels per axis (None: plotters' default); fewer keep long labels apart.
    pub ticks: Option<(usize, usize)>,
    /// The series.
    pub series: Vec<Series>,
}

/// Writes `panels` as a grid with `cols` columns (each panel `panel_w` × `panel_h` pixels)
/// under the figure title `title` to the PNG file `path`.
pub fn write_figure(
    path: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    (panel_w, panel_h): (u32, u32),
) -> Result<()> {
    register_font();
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let title_h = 44u32;
    let width = panel_w * cols as u32;
    let height = title_h + panel_h * rows as u32;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let text = TextCache::new();
        let root = CachedText::new(BitMapBackend::with_buffer(&mut buf, (width, height)), &text)
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
        let (head, body) = root.split_vertically(title_h);
        head.titled(title, ("sans-serif", 22))
            .map_err(|e| anyhow!("plot: {e}"))?;
        let cells = body.split_evenly((rows, cols));
        for (p, cell) in panels.iter().zip(cells.iter()) {
            draw_panel(cell, p)?;
        }
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
    }
    save_png(path, &buf, width, height, Compression::Small)
}

/// Data range of the panel's series on one axis (finite values, positive on a log axis).
fn data_range(p: &Panel, x_axis: bool) -> Option<(f64, f64)> {
    let log = if x_axis { p.xlog } else { p.ylog };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &p.series {
        for &(x, y) in &s.data {
            let v = if x_axis { x } else { y };
            if v.is_finite() && (!log || v > 0.0) && x.is_finite() && y.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    lo.is_finite().then_some((lo, hi))
}

fn padded(lo: f64, hi: f64, log: bool) -> (f64, f64) {
    if log {
        let (l, h) = (lo.log10(), hi.log10());
        let pad = ((h - l) * 0.05).max(0.1);
        (10f64.powf(l - pad), 10f64.powf(h + pad))
    } else if hi - lo < 1e-300 {
        (lo - 1.0, hi + 1.0)
    } else {
        let pad = (hi - lo) * 0.06;
        (lo - pad, hi + pad)
    }
}

/// Draws panel `p` into `area` (one cell of a figure).
pub fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()> {
    let (mut x0, mut x1) = p
        .x_range
        .or_else(|| data_range(p, true))
        .unwrap_or((1.0, 10.0));
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let (mut y0, mut y1) = match p.y_range {
        Some(r) => r,
        None => {
            let (a, b) = data_range(p, false).unwrap_or((1.0, 10.0));
            padded(a, b, p.ylog)
        }
    };
    if p.equal_aspect {
        let (w, h) = area.dim_in_pixel();
        let (w, h) = (
            f64::from(w.saturating_sub(90)),
            f64::from(h.saturating_sub(70)),
        );
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let scale = ((x1 - x0) / w).max((y1 - y0) / h) * 1.05;
        (x0, x1) = (cx - scale * w / 2.0, cx + scale * w / 2.0);
        (y0, y1) = (cy - scale * h / 2.0, cy + scale * h / 2.0);
    }
    match (p.xlog, p.ylog) {
        (false, false) => draw_with(area, p, x0..x1, y0..y1),
        (true, false) => draw_with(area, p, (x0..x1).log_scale(), y0..y1),
        (false, true) => draw_with(area, p, x0..x1, (y0..y1).log_scale()),
        (true, true) => draw_with(area, p, (x0..x1).log_scale(), (y0..y1).log_scale()),
    }
}

fn draw_with<DB: DrawingBackend, X, Y>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    x: X,
    y: Y,
) -> Result<()>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let e = |e: DrawingAreaErrorKind<_>| anyhow!("plot: {e}");
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(72)
        .build_cartesian_2d(x, y)
        .map_err(e)?;
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let mut mesh = chart.configure_mesh();
    if let Some((nx, ny)) = p.ticks {
        mesh.x_labels(nx).y_labels(ny);
    }
    mesh.x_desc(p.xlabel.as_str())
        .y_desc(p.ylabel.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .x_label_formatter(&|v: &f64| tick(*v))
        .y_label_formatter(&|v: &f64| tick(*v))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(e)?;
    let grey = RGBColor(170, 170, 215);
    for &v in &p.vlines {
        if v >= xr.start && v <= xr.end {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(v, yr.start), (v, yr.end)],
                    grey.stroke_width(1),
                )))
                .map_err(e)?;
        }
    }
    let (ylo, yhi) = (yr.start, yr.end);
    let inside = |y: f64| y >= ylo && y <= yhi;
    let in_x = |x: f64| x >= xr.start && x <= xr.end;
    let mut any_label = false;
    for s in &p.series {
        let color = s.color;
        // Split at non-finite points and where the data leave the y range (a line ends at
        // the interpolated crossing of the frame), so nothing is drawn outside the panel.
        let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        let mut prev: Option<(f64, f64)> = None;
        for &(x, y) in &s.data {
            let ok = x.is_finite() && y.is_finite() && !(p.ylog && y <= 0.0) && in_x(x);
            if !ok {
                if !segments.last().unwrap().is_empty() {
                    segments.push(Vec::new());
                }
                prev = None;
                continue;
            }
            if matches!(s.style, Style::Points | Style::Stems) {
                if inside(y) {
                    segments.last_mut().unwrap().push((x, y));
                }
                continue;
            }
            let cross = |(x0, y0): (f64, f64), bound: f64| {
                let t = (bound - y0) / (y - y0);
                (x0 + t * (x - x0), bound)
            };
            match prev {
                Some(q) if inside(q.1) && !inside(y) => {
                    let b = if y > yhi { yhi } else { ylo };
                    segments.last_mut().unwrap().push(cross(q, b));
                    segments.push(Vec::new());
                }
                Some(q) if !inside(q.1) && inside(y) => {
                    let b = if q.1 > yhi { yhi } else { ylo };
                    segments.last_mut().unwrap().push(cross(q, b));
                    segments.last_mut().unwrap().push((x, y));
                }
                Some(q) if !inside(q.1) && !inside(y) => {
                    // Passing through the whole range between two samples.
                    if (q.1 > yhi && y < ylo) || (q.1 < ylo && y > yhi) {
                        let (b0, b1) = if q.1 > yhi { (yhi, ylo) } else { (ylo, yhi) };
                        segments.last_mut().unwrap().push(cross(q, b0));
                        segments.last_mut().unwrap().push(cross(q, b1));
                        segments.push(Vec::new());
                    }
                }
                _ => {
                    if inside(y) {
                        segments.last_mut().unwrap().push((x, y));
                    }
                }
            }
            prev = Some((x, y));
        }
        let mut first = true;
        for seg in segments.into_iter().filter(|s| !s.is_empty()) {
            let anno = match s.style {
                Style::Solid => chart
                    .draw_series(LineSeries::new(seg, color.stroke_width(2)))
                    .map_err(e)?,
                Style::Thin => chart
                    .draw_series(LineSeries::new(seg, color.stroke_width(1)))
                    .map_err(e)?,
                Style::Stems => {
                    let base = if p.ylog { ylo } else { 0.0f64.clamp(ylo, yhi) };
                    chart
                        .draw_series(seg.iter().map(|&(x, y)| {
                            PathElement::new(vec![(x, base), (x, y)], color.stroke_width(2))
                        }))
                        .map_err(e)?;
                    chart
                        .draw_series(seg.into_iter().map(|pt| Circle::new(pt, 3, color.filled())))
                        .map_err(e)?
                }
                Style::Dashed => chart
                    .draw_series(DashedLineSeries::new(seg, 7, 4, color.stroke_width(2)))
                    .map_err(e)?,
                Style::Points => chart
                    .draw_series(
                        seg.into_iter()
                            .map(|pt| Cross::new(pt, 3, color.stroke_width(1))),
                    )
                    .map_err(e)?,
            };
            if first && !s.label.is_empty() {
                any_label = true;
                let style = s.style;
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    let st = color.stroke_width(2);
                    match style {
                        Style::Points => {
                            PathElement::new(vec![(x + 6, y - 3), (x + 12, y + 3)], st)
                        }
                        Style::Dashed => PathElement::new(vec![(x, y), (x + 8, y)], st),
                        Style::Stems => PathElement::new(vec![(x + 9, y - 5), (x + 9, y + 5)], st),
                        Style::Solid | Style::Thin => {
                            PathElement::new(vec![(x, y), (x + 20, y)], st)
                        }
                    }
                });
            }
            first = false;
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .position(match p.legend {
                Legend::UpperRight => SeriesLabelPosition::UpperRight,
                Legend::LowerRight => SeriesLabelPosition::LowerRight,
                Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
            })
            .label_font(("sans-serif", 12))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick(1_000_000.0), "1e6");
        assert_eq!(tick(0.6000000000001), "0.6");
        assert_eq!(tick(20.0), "20");
        assert_eq!(tick(-120.0), "-120");
        assert_eq!(tick(0.05), "0.05");
        assert_eq!(tick(2.5e-5), "2.5e-5");
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(-1.11e-16), "0");
    }
}
