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

use anyhow::{Result, anyhow};
use plotters::prelude::*;

use crate::chart::{Panel, Series, Style, draw_panel};
use crate::png_out::save_strips_png_on;
pub use crate::png_out::{Canvases, Compression, save_png};
use crate::recording::Recording;
use crate::report::last_period;
use crate::system::{Node, Report, System};
use crate::text_cache::{CachedText, TextCache};

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family the embedded font is registered as.
pub(crate) const FONT_FAMILY: &str = "sans-serif";

/// The embedded font, parsed (for [`crate::text_cache`]).
pub(crate) fn font() -> ab_glyph::FontRef<'static> {
    ab_glyph::FontRef::try_from_slice(FONT).expect("the embedded DejaVu Sans parses")
}

/// Register the embedded DejaVu Sans as plotters' "sans-serif" (once per process); every
/// chart of the workspace draws its text with it.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT);
    });
}

/// The run plot as panels of the workspace's chart model ([`crate::chart`]): one column
/// per tracking pair (output and reference, error, control) and an optional full-width
/// bottom panel. Callers may change any panel (labels, a log axis, a zoom) before
/// [`RunFigure::write`].
#[derive(Clone, Debug)]
pub struct RunFigure {
    /// Figure title (system name and time span).
    pub title: String,
    /// Panels per column, top to bottom.
    pub columns: Vec<Vec<Panel>>,
    /// Full-width panel below the columns.
    pub bottom: Option<Panel>,
}

/// Builds the plot of `rec` (see the module docs). `period` is the report period (seconds).
pub fn run_figure(
    sys: &System,
    rec: &Recording,
    period: Option<f64>,
    plot_all: bool,
) -> Result<RunFigure> {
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
    let panel = |title: String, ylabel: String, series: Vec<Series>| Panel {
        title,
        xlabel: "t [s]".into(),
        ylabel,
        series,
        ..Panel::default()
    };
    // Palette: 0 blue, 1 orange, 2 green, 3 red.
    let mut columns: Vec<Vec<Panel>> = Vec::new();
    let mut bottom: Option<Panel> = None;
    match tracking(sys) {
        Some(Tracking {
            report: r,
            paired,
            shared_controls,
        }) => {
            for (i, t) in r.tracking.iter().enumerate() {
                let y = data(t.output);
                let rf = data(t.reference);
                let e: Vec<(f64, f64)> = y.iter().zip(&rf).map(|(a, b)| (a.0, a.1 - b.1)).collect();
                let mut panels = vec![
                    panel(
                        format!("{}: output and reference", t.label),
                        format!("{}{}", short(&sys.node_name(t.output)), unit(t.output)),
                        vec![
                            Series::new(
                                format!("reference {}", sys.node_name(t.reference)),
                                1,
                                Style::Dashed,
                                rf,
                            ),
                            Series::new(
                                format!("output {}", sys.node_name(t.output)),
                                0,
                                Style::Thin,
                                y,
                            ),
                        ],
                    ),
                    panel(
                        format!("{}: tracking error", t.label),
                        format!("e{}", unit(t.output)),
                        vec![Series::new(
                            format!(
                                "e = {} − {}",
                                short(&sys.node_name(t.output)),
                                short(&sys.node_name(t.reference))
                            ),
                            3,
                            Style::Thin,
                            e,
                        )],
                    ),
                ];
                if paired {
                    let u = r.controls[i];
                    panels.push(panel(
                        format!("{}: control signal", t.label),
                        format!("{}{}", short(&sys.node_name(u)), unit(u)),
                        vec![Series::new(sys.node_name(u), 2, Style::Thin, data(u))],
                    ));
                }
                columns.push(panels);
            }
            if shared_controls {
                bottom = Some(panel(
                    "control signals".into(),
                    "u".into(),
                    r.controls
                        .iter()
                        .enumerate()
                        .map(|(i, &u)| {
                            Series::new(sys.node_name(u), [2, 0, 1, 3][i % 4], Style::Thin, data(u))
                        })
                        .collect(),
                ));
            }
        }
        None => {
            let panels = sys
                .record
                .iter()
                .take(MAX_PANELS)
                .map(|&n| {
                    panel(
                        sys.node_name(n),
                        format!("{}{}", short(&sys.node_name(n)), unit(n)),
                        vec![Series::new(sys.node_name(n), 0, Style::Thin, data(n))],
                    )
                })
                .collect();
            columns.push(panels);
        }
    }
    Ok(RunFigure {
        title: format!(
            "{} — t = {} s … {} s",
            sys.name,
            trim(rec.time[window.start]),
            trim(rec.time[window.end - 1])
        ),
        columns,
        bottom,
    })
}

/// Draw the plot of `rec` into `path`. `period` is the report period (seconds);
/// `canvases`, made ahead for [`canvas_sizes`], spare the drawing their setup.
pub fn write_png(
    sys: &System,
    rec: &Recording,
    period: Option<f64>,
    plot_all: bool,
    path: &Path,
    canvases: Option<Canvases>,
) -> Result<()> {
    run_figure(sys, rec, period, plot_all)?.write_on(path, Compression::Fast, canvases)
}

/// The image width and the strips' heights of the run plot of `sys` ([`run_figure`]'s
/// panels depend only on the system's `[report]` and recorded variables), to make its
/// [`Canvases`] ahead of the drawing: the CLI makes them while the FMUs initialize.
pub fn canvas_sizes(sys: &System) -> (u32, Vec<u32>) {
    let (ncols, nrows, bottom) = match tracking(sys) {
        Some(t) => (
            t.report.tracking.len(),
            2 + usize::from(t.paired),
            t.shared_controls,
        ),
        None => (1, sys.record.len().min(MAX_PANELS), false),
    };
    strip_sizes(ncols, nrows, bottom)
}

/// How the run figure lays out a report with tracking pairs (for [`run_figure`] and
/// [`canvas_sizes`] alike).
struct Tracking<'a> {
    report: &'a Report,
    /// As many controls as pairs: each column ends with its own control panel.
    paired: bool,
    /// Otherwise the controls (if any) share a full-width bottom panel.
    shared_controls: bool,
}

/// The system's report, when it has tracking pairs, and how the figure lays it out.
fn tracking(sys: &System) -> Option<Tracking<'_>> {
    let r = sys.report.as_ref().filter(|r| !r.tracking.is_empty())?;
    let paired = r.controls.len() == r.tracking.len();
    Some(Tracking {
        report: r,
        paired,
        shared_controls: !paired && !r.controls.is_empty(),
    })
}

/// Most panels of a run without a `[report]` (its first recorded variables).
const MAX_PANELS: usize = 12;

/// The image width and the strips' heights (title, panel rows, bottom panel) of a figure
/// of `ncols` columns of at most `nrows` panels.
fn strip_sizes(ncols: usize, nrows: usize, bottom: bool) -> (u32, Vec<u32>) {
    let mut heights = vec![TITLE_H];
    heights.extend(std::iter::repeat_n(PANEL_H, nrows.max(1)));
    if bottom {
        heights.push(PANEL_H);
    }
    (PANEL_W * ncols.max(1) as u32, heights)
}

impl RunFigure {
    /// Writes the figure as a PNG (700 px per column, 300 px per panel row, under a
    /// 50 px title strip).
    ///
    /// The title strip, every row of panels and the bottom panel are strips drawn each on
    /// a canvas of its own by one pool of threads that also deflates the strips drawn
    /// while others are still being drawn ([`save_strips_png`]); every glyph is rasterized once
    /// ([`crate::text_cache`]). A panel draws only inside its own cell's rows, so the
    /// pixels are those of drawing the whole figure on one canvas with plotters' own text.
    pub fn write(&self, path: &Path, compression: Compression) -> Result<()> {
        self.write_on(path, compression, None)
    }

    /// [`RunFigure::write`] on canvases made ahead (used where they fit the figure).
    pub fn write_on(
        &self,
        path: &Path,
        compression: Compression,
        canvases: Option<Canvases>,
    ) -> Result<()> {
        register_font();
        let (ncols, nrows) = self.grid();
        let (width, heights) = strip_sizes(ncols, nrows, self.bottom.is_some());
        // Each glyph is rasterized once for the whole figure.
        let text = TextCache::new();
        let draw = |s: usize, buf: &mut [u8], w: u32, h: u32| -> Result<()> {
            let root =
                CachedText::new(BitMapBackend::with_buffer(buf, (w, h)), &text).into_drawing_area();
            if s == 0 {
                root.titled(&self.title, ("sans-serif", 24))
                    .map_err(|e| anyhow!("plot: {e}"))?;
            } else if s <= nrows {
                let cells = root.split_evenly((1, ncols));
                for (c, panels) in self.columns.iter().enumerate() {
                    if let Some(p) = panels.get(s - 1) {
                        draw_panel(&cells[c], p)?;
                    }
                }
            } else if let Some(p) = &self.bottom {
                draw_panel(&root, p)?;
            }
            root.present().map_err(|e| anyhow!("plot: {e}"))
        };
        save_strips_png_on(path, width, &heights, compression, canvases, draw)
    }

    /// Whether `canvases` fit this figure's strips.
    pub fn fits(&self, canvases: &Canvases) -> bool {
        let (ncols, nrows) = self.grid();
        let (width, heights) = strip_sizes(ncols, nrows, self.bottom.is_some());
        canvases.fits(width, &heights)
    }

    /// Columns and panel rows (at least one of each).
    fn grid(&self) -> (usize, usize) {
        let nrows = self.columns.iter().map(Vec::len).max().unwrap_or(1);
        (self.columns.len().max(1), nrows.max(1))
    }
}

/// Height of the title strip (pixels).
const TITLE_H: u32 = 50;
/// Width of a panel column (pixels).
const PANEL_W: u32 = 700;
/// Height of a panel row (pixels).
const PANEL_H: u32 = 300;

fn short(name: &str) -> &str {
    name.split_once('.').map_or(name, |(_, v)| v)
}

fn trim(t: f64) -> String {
    format!("{}", (t * 1e6).round() / 1e6)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A figure of `ncols` columns of `nrows` panels of sine curves (with legends), and a
    /// bottom panel if asked.
    fn figure(ncols: usize, nrows: usize, bottom: bool) -> RunFigure {
        let curve = |f: f64, phase: f64| -> Vec<(f64, f64)> {
            (0..400)
                .map(|k| {
                    let t = f64::from(k) * 0.05;
                    (t, (f * t + phase).sin())
                })
                .collect()
        };
        let panel = |i: usize| Panel {
            title: format!("panel {i}: output and reference"),
            xlabel: "t [s]".into(),
            ylabel: "y [rad]".into(),
            series: vec![
                Series::new("reference", 1, Style::Dashed, curve(0.3, 0.0)),
                Series::new(
                    format!("output {i}"),
                    0,
                    Style::Thin,
                    curve(0.3 + 0.1 * i as f64, 0.2),
                ),
            ],
            ..Panel::default()
        };
        RunFigure {
            title: "test — t = 0 s … 20 s".into(),
            columns: (0..ncols)
                .map(|c| (0..nrows).map(|r| panel(c * nrows + r)).collect())
                .collect(),
            bottom: bottom.then(|| panel(99)),
        }
    }

    /// The figure drawn on one canvas, the way it was drawn before it was split into
    /// strips: title strip, an even grid of the panel rows, the bottom panel.
    fn one_canvas(f: &RunFigure) -> (u32, u32, Vec<u8>) {
        register_font();
        let ncols = f.columns.len().max(1) as u32;
        let nrows = f.columns.iter().map(Vec::len).max().unwrap_or(1) as u32;
        let width = 700 * ncols;
        let height = 50 + 300 * nrows + if f.bottom.is_some() { 300 } else { 0 };
        let mut buf = vec![255u8; (width * height * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            let (head, body) = root.split_vertically(50);
            head.titled(&f.title, ("sans-serif", 24)).unwrap();
            let (grid, bottom_area) = match &f.bottom {
                Some(_) => {
                    let (g, b) = body.split_vertically(300 * nrows);
                    (g, Some(b))
                }
                None => (body, None),
            };
            let cells = grid.split_evenly((nrows as usize, ncols as usize));
            for (c, panels) in f.columns.iter().enumerate() {
                for (r, p) in panels.iter().enumerate() {
                    draw_panel(&cells[r * ncols as usize + c], p).unwrap();
                }
            }
            if let (Some(b), Some(area)) = (&f.bottom, bottom_area) {
                draw_panel(&area, b).unwrap();
            }
            root.present().unwrap();
        }
        (width, height, buf)
    }

    /// Drawn in strips on threads (three panel rows; a bottom panel; seven rows; a column
    /// shorter than the others) and written with either compression, the PNG decodes to
    /// the pixels of the same figure drawn on one canvas.
    #[test]
    fn a_figure_drawn_in_strips_has_the_pixels_of_one_canvas() {
        let dir = tempfile::tempdir().unwrap();
        for (ncols, nrows, bottom) in [(2, 3, false), (2, 2, true), (1, 7, true), (3, 3, false)] {
            let mut f = figure(ncols, nrows, bottom);
            if ncols == 3 {
                f.columns[1].pop();
            }
            let (width, height, want) = one_canvas(&f);
            // Also on canvases made ahead (which fit), and on some which do not fit (not
            // used: the strips get their own).
            let (w, mut h) = strip_sizes(ncols, nrows, bottom);
            let fitting = Canvases::new(w, &h);
            assert!(f.fits(&fitting));
            h.push(1);
            let other = Canvases::new(w, &h);
            assert!(!f.fits(&other));
            let runs = [
                (Compression::Fast, None),
                (Compression::Small, None),
                (Compression::Fast, Some(fitting)),
                (Compression::Fast, Some(other)),
            ];
            for (compression, canvases) in runs {
                let path = dir.path().join("f.png");
                f.write_on(&path, compression, canvases).unwrap();
                let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
                let mut reader = decoder.read_info().unwrap();
                let mut got = vec![0; reader.output_buffer_size()];
                let info = reader.next_frame(&mut got).unwrap();
                assert_eq!((info.width, info.height), (width, height));
                let differ = got[..info.buffer_size()]
                    .iter()
                    .zip(&want)
                    .filter(|(a, b)| a != b)
                    .count();
                assert_eq!(differ, 0, "{ncols}x{nrows} bottom {bottom} {compression:?}");
            }
        }
    }
}
