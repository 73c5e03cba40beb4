//! The PNG plot, laid out like the paper's Figure 2: one column per tracking pair
//! (joint), with output and reference on top, the tracking error e = y − r below, and
//! the matching control signal at the bottom (when there are as many controls as
//! tracking pairs; otherwise all controls share one full-width panel).
//!
//! By default the plot shows the last period of the run (the window of the error
//! table); `[report] plot = "all"` (or `cosim run --plot all`) shows the whole run. A
//! system without a `[report]` gets one panel per recorded Real variable over the whole
//! run. Text uses the DejaVu Sans font embedded in the binary, so no system fonts are
//! needed.

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::recording::Recording;
use crate::report::last_period;
use crate::system::{Node, System};

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Register the embedded DejaVu Sans as plotters' "sans-serif" (once per process); every
/// chart of the workspace draws its text with it.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const RED: RGBColor = RGBColor(214, 39, 40);
const GREEN: RGBColor = RGBColor(44, 160, 44);

struct Series {
    label: String,
    color: RGBColor,
    dashed: bool,
    data: Vec<(f64, f64)>,
}

struct Panel {
    title: String,
    ylabel: String,
    series: Vec<Series>,
}

/// Draw the plot of `rec` into `path`. `period` is the report period (seconds).
pub fn write_png(
    sys: &System,
    rec: &Recording,
    period: Option<f64>,
    plot_all: bool,
    path: &Path,
) -> Result<()> {
    register_font();
    if rec.time.is_empty() {
        return Err(anyhow!("nothing was recorded"));
    }
    let first = match (period, plot_all) {
        (Some(p), false) => {
            let (f, _) = last_period(rec, sys.step, p);
            f.saturating_sub(1)
        }
        _ => 0,
    };
    let window = first..rec.time.len();
    let col = |n: Node| rec.column(&sys.node_name(n));
    let data = |n: Node| -> Vec<(f64, f64)> {
        match col(n) {
            Some(c) => window.clone().map(|k| (rec.time[k], c.get(k))).collect(),
            None => Vec::new(),
        }
    };
    let unit = |n: Node| {
        sys.node_unit(n)
            .map(|u| format!(" [{u}]"))
            .unwrap_or_default()
    };
    let series = |label: String, color, dashed, data| Series {
        label,
        color,
        dashed,
        data,
    };

    // (columns of panels, full-width bottom panel)
    let mut columns: Vec<Vec<Panel>> = Vec::new();
    let mut bottom: Option<Panel> = None;
    match sys.report.as_ref().filter(|r| !r.tracking.is_empty()) {
        Some(r) => {
            let paired = r.controls.len() == r.tracking.len();
            for (i, t) in r.tracking.iter().enumerate() {
                let y = data(t.output);
                let rf = data(t.reference);
                let e: Vec<(f64, f64)> = y.iter().zip(&rf).map(|(a, b)| (a.0, a.1 - b.1)).collect();
                let mut panels = vec![
                    Panel {
                        title: format!("{}: output and reference", t.label),
                        ylabel: format!("{}{}", short(&sys.node_name(t.output)), unit(t.output)),
                        series: vec![
                            series(
                                format!("reference {}", sys.node_name(t.reference)),
                                ORANGE,
                                true,
                                rf,
                            ),
                            series(
                                format!("output {}", sys.node_name(t.output)),
                                BLUE,
                                false,
                                y,
                            ),
                        ],
                    },
                    Panel {
                        title: format!("{}: tracking error", t.label),
                        ylabel: format!("e{}", unit(t.output)),
                        series: vec![series(
                            format!(
                                "e = {} − {}",
                                short(&sys.node_name(t.output)),
                                short(&sys.node_name(t.reference))
                            ),
                            RED,
                            false,
                            e,
                        )],
                    },
                ];
                if paired {
                    let u = r.controls[i];
                    panels.push(Panel {
                        title: format!("{}: control signal", t.label),
                        ylabel: format!("{}{}", short(&sys.node_name(u)), unit(u)),
                        series: vec![series(sys.node_name(u), GREEN, false, data(u))],
                    });
                }
                columns.push(panels);
            }
            if !paired && !r.controls.is_empty() {
                let colors = [GREEN, BLUE, ORANGE, RED];
                bottom = Some(Panel {
                    title: "control signals".into(),
                    ylabel: "u".into(),
                    series: r
                        .controls
                        .iter()
                        .enumerate()
                        .map(|(i, &u)| series(sys.node_name(u), colors[i % 4], false, data(u)))
                        .collect(),
                });
            }
        }
        None => {
            let panels = sys
                .record
                .iter()
                .take(12)
                .map(|&n| Panel {
                    title: sys.node_name(n),
                    ylabel: format!("{}{}", short(&sys.node_name(n)), unit(n)),
                    series: vec![series(sys.node_name(n), BLUE, false, data(n))],
                })
                .collect();
            columns.push(panels);
        }
    }

    let ncols = columns.len().max(1) as u32;
    let nrows = columns.iter().map(Vec::len).max().unwrap_or(1) as u32;
    let panel_h = 300u32;
    let width = 700 * ncols;
    let title_h = 50u32;
    let height = title_h + panel_h * nrows + if bottom.is_some() { panel_h } else { 0 };
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
        let (head, body) = root.split_vertically(title_h);
        let span = format!(
            "{} — t = {} s … {} s",
            sys.name,
            trim(rec.time[window.start]),
            trim(rec.time[window.end - 1])
        );
        head.titled(&span, ("sans-serif", 24))
            .map_err(|e| anyhow!("plot: {e}"))?;
        let (grid, bottom_area) = match &bottom {
            Some(_) => {
                let (g, b) = body.split_vertically(panel_h * nrows);
                (g, Some(b))
            }
            None => (body, None),
        };
        let cells = grid.split_evenly((nrows as usize, ncols as usize));
        for (c, panels) in columns.iter().enumerate() {
            for (r, p) in panels.iter().enumerate() {
                draw_panel(&cells[r * ncols as usize + c], p)?;
            }
        }
        if let (Some(b), Some(area)) = (&bottom, bottom_area) {
            draw_panel(&area, b)?;
        }
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
    }
    save_png(path, &buf, width, height, Compression::Fast)
}

/// How hard to compress a PNG.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// Fast deflate: the plot of a run, written while the user waits.
    Fast,
    /// Best deflate: figures committed to the repository (several times slower).
    Small,
}

/// Write an RGB buffer as a PNG, creating the directory (shared by every chart of the
/// workspace). Plots are a few flat colours: adaptive filtering makes them small even
/// with fast deflate.
pub fn save_png(
    path: &Path,
    buf: &[u8],
    width: u32,
    height: u32,
    compression: Compression,
) -> Result<()> {
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(match compression {
        Compression::Fast => png::Compression::Default,
        Compression::Small => png::Compression::Best,
    });
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut w = enc
        .write_header()
        .with_context(|| format!("cannot write {}", path.display()))?;
    w.write_image_data(buf)
        .with_context(|| format!("cannot write {}", path.display()))?;
    w.finish()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

fn short(name: &str) -> &str {
    name.split_once('.').map_or(name, |(_, v)| v)
}

fn trim(t: f64) -> String {
    format!("{}", (t * 1e6).round() / 1e6)
}

fn draw_panel(area: &DrawingArea<BitMapBackend<'_>, Shift>, p: &Panel) -> Result<()> {
    let pts = p.series.iter().flat_map(|s| s.data.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        if y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, -1.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.08)
        .max(1e-12 * y0.abs().max(y1.abs()))
        .max(1e-300);
    let (y0, y1) = if y1 - y0 < 1e-300 {
        (y0 - 1.0, y1 + 1.0)
    } else {
        (y0 - pad, y1 + pad)
    };
    let e = |e: DrawingAreaErrorKind<_>| anyhow!("plot: {e}");
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(p.ylabel.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for s in &p.series {
        let color = s.color;
        let style = color.stroke_width(if s.dashed { 2 } else { 1 });
        if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(s.data.iter().copied(), 6, 4, style))
                .map_err(e)?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        } else {
            chart
                .draw_series(LineSeries::new(s.data.iter().copied(), style))
                .map_err(e)?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.8))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(e)?;
    Ok(())
}
