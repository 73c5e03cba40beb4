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
pub use crate::png_out::{Compression, save_png};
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
    match sys.report.as_ref().filter(|r| !r.tracking.is_empty()) {
        Some(r) => {
            let paired = r.controls.len() == r.tracking.len();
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
            if !paired && !r.controls.is_empty() {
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
                .take(12)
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

/// Draw the plot of `rec` into `path`. `period` is the report period (seconds).
pub fn write_png(
    sys: &System,
    rec: &Recording,
    period: Option<f64>,
    plot_all: bool,
    path: &Path,
) -> Result<()> {
    run_figure(sys, rec, period, plot_all)?.write(path, Compression::Fast)
}

impl RunFigure {
    /// Writes the figure as a PNG (700 px per column, 300 px per panel row).
    ///
    /// The figure is drawn in horizontal bands of whole panel rows (the title with the
    /// first), each on a thread of its own into its part of one buffer; then
    /// [`save_png`] deflates the whole image in parts that its threads take as they come
    /// free (see [`crate::png_out`]). Two phases rather than each band deflating itself:
    /// the bands are whole panel rows (three for the demo), which do not divide evenly
    /// among two cores, while the deflate's parts do. A panel draws only inside its own cell, so the
    /// pixels are those of drawing the whole figure on one canvas.
    pub fn write(&self, path: &Path, compression: Compression) -> Result<()> {
        register_font();
        let ncols = self.columns.len().max(1) as u32;
        let nrows = self.columns.iter().map(Vec::len).max().unwrap_or(1).max(1) as u32;
        let width = 700 * ncols;
        let bands = self.bands(nrows);
        let height: u32 = bands.iter().map(Band::height).sum();
        let row_bytes = width as usize * 3;
        // Zeroed memory comes from the kernel untouched; each band paints its own part
        // white (the page faults and the fill run on the band's thread).
        let mut buf = vec![0u8; row_bytes * height as usize];
        let mut parts: Vec<&mut [u8]> = Vec::with_capacity(bands.len());
        let mut rest = buf.as_mut_slice();
        for b in &bands {
            let (part, tail) = rest.split_at_mut(row_bytes * b.height() as usize);
            parts.push(part);
            rest = tail;
        }
        std::thread::scope(|s| {
            let handles: Vec<_> = bands
                .iter()
                .zip(parts)
                .map(|(b, part)| {
                    s.spawn(move || -> Result<()> {
                        part.fill(255);
                        self.draw_band(b, part, width, ncols)
                    })
                })
                .collect();
            handles.into_iter().try_for_each(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow!("plot: a drawing thread panicked")))
            })
        })?;
        save_png(path, &buf, width, height, compression)
    }

    /// The bands of the figure: panel rows in up to [`MAX_BANDS`] groups, the title on top
    /// of the first, the full-width bottom panel a band of its own.
    fn bands(&self, nrows: u32) -> Vec<Band> {
        let groups = nrows.min(MAX_BANDS);
        let mut bands: Vec<Band> = (0..groups)
            .map(|g| {
                let (first, end) = (g * nrows / groups, (g + 1) * nrows / groups);
                Band {
                    title: g == 0,
                    rows: first..end,
                    bottom: false,
                }
            })
            .collect();
        if self.bottom.is_some() {
            bands.push(Band {
                title: false,
                rows: nrows..nrows,
                bottom: true,
            });
        }
        bands
    }

    /// Draw band `b` into `part` (its rows of the image, white).
    fn draw_band(&self, b: &Band, part: &mut [u8], width: u32, ncols: u32) -> Result<()> {
        let root = BitMapBackend::with_buffer(part, (width, b.height())).into_drawing_area();
        let mut area = root.clone();
        if b.title {
            let (head, body) = area.split_vertically(TITLE_H);
            head.titled(&self.title, ("sans-serif", 24))
                .map_err(|e| anyhow!("plot: {e}"))?;
            area = body;
        }
        if b.bottom {
            if let Some(p) = &self.bottom {
                draw_panel(&area, p)?;
            }
        } else {
            let n = b.rows.len();
            let cells = area.split_evenly((n, ncols as usize));
            for (c, panels) in self.columns.iter().enumerate() {
                for (r, p) in panels
                    .iter()
                    .enumerate()
                    .take(b.rows.end as usize)
                    .skip(b.rows.start as usize)
                {
                    draw_panel(&cells[(r - b.rows.start as usize) * ncols as usize + c], p)?;
                }
            }
        }
        root.present().map_err(|e| anyhow!("plot: {e}"))
    }
}

/// Height of the title strip (pixels).
const TITLE_H: u32 = 50;
/// Height of a panel row (pixels).
const PANEL_H: u32 = 300;
/// Most bands (threads) a figure is drawn in.
const MAX_BANDS: u32 = 4;

/// A horizontal band of the figure, drawn on one thread.
struct Band {
    /// The title strip on top.
    title: bool,
    /// The panel rows (empty for the bottom band).
    rows: std::ops::Range<u32>,
    /// The full-width bottom panel.
    bottom: bool,
}

impl Band {
    fn height(&self) -> u32 {
        u32::from(self.title) * TITLE_H
            + self.rows.len() as u32 * PANEL_H
            + u32::from(self.bottom) * PANEL_H
    }
}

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
    /// bands: title strip, an even grid of the panel rows, the bottom panel.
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

    /// Drawn in bands on threads (three panel rows, a bottom panel; seven rows in four
    /// uneven bands) and written with either compression, the PNG decodes to the pixels of
    /// the same figure drawn on one canvas.
    #[test]
    fn banded_figure_has_the_pixels_of_one_canvas() {
        let dir = tempfile::tempdir().unwrap();
        for (ncols, nrows, bottom) in [(2, 3, false), (2, 2, true), (1, 7, true)] {
            let f = figure(ncols, nrows, bottom);
            let (width, height, want) = one_canvas(&f);
            for compression in [Compression::Fast, Compression::Small] {
                let path = dir.path().join("f.png");
                f.write(&path, compression).unwrap();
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
