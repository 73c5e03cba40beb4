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
use plotters::prelude::*;

use crate::chart::{Panel, Series, Style, draw_panel};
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
    pub fn write(&self, path: &Path, compression: Compression) -> Result<()> {
        register_font();
        let ncols = self.columns.len().max(1) as u32;
        let nrows = self.columns.iter().map(Vec::len).max().unwrap_or(1) as u32;
        let panel_h = 300u32;
        let width = 700 * ncols;
        let title_h = 50u32;
        let height = title_h + panel_h * nrows + if self.bottom.is_some() { panel_h } else { 0 };
        let mut buf = vec![255u8; (width * height * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
            let (head, body) = root.split_vertically(title_h);
            head.titled(&self.title, ("sans-serif", 24))
                .map_err(|e| anyhow!("plot: {e}"))?;
            let (grid, bottom_area) = match &self.bottom {
                Some(_) => {
                    let (g, b) = body.split_vertically(panel_h * nrows);
                    (g, Some(b))
                }
                None => (body, None),
            };
            let cells = grid.split_evenly((nrows as usize, ncols as usize));
            for (c, panels) in self.columns.iter().enumerate() {
                for (r, p) in panels.iter().enumerate() {
                    draw_panel(&cells[r * ncols as usize + c], p)?;
                }
            }
            if let (Some(b), Some(area)) = (&self.bottom, bottom_area) {
                draw_panel(&area, b)?;
            }
            root.present().map_err(|e| anyhow!("plot: {e}"))?;
        }
        save_png(path, &buf, width, height, compression)
    }
}

/// How hard to compress a PNG.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// Fast deflate: the plot of a run, written while the user waits.
    Fast,
    /// Best deflate: figures committed to the repository (several times slower).
    Small,
}

/// zlib level of [`Compression::Fast`]: on the run plot (1400×950, flat colours and
/// anti-aliased text) unfiltered rows at level 2 take 3–4 ms and 150 kB, against 20+ ms
/// and 127 kB for adaptive filters at level 6, and 730 kB for the png crate's own fast
/// mode (fdeflate).
const FAST_LEVEL: u32 = 2;

/// Write an RGB buffer as a PNG, creating the directory (shared by every chart of the
/// workspace). [`Compression::Small`] uses the png crate's adaptive filters and best
/// deflate; [`Compression::Fast`] writes unfiltered rows through fast zlib (see
/// [`FAST_LEVEL`]). Both are lossless: the pixels are the same.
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
    let written = match compression {
        Compression::Small => {
            enc.set_compression(png::Compression::Best);
            enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
            enc.write_header().and_then(|mut w| {
                w.write_image_data(buf)?;
                w.finish()
            })
        }
        Compression::Fast => {
            // The image data is written as one IDAT chunk of our own.
            enc.validate_sequence(false);
            let idat = zlib_unfiltered_rows(buf, width as usize * 3)
                .with_context(|| format!("cannot compress {}", path.display()))?;
            enc.write_header().and_then(|mut w| {
                w.write_chunk(png::chunk::IDAT, &idat)?;
                w.finish()
            })
        }
    };
    written.with_context(|| format!("cannot write {}", path.display()))
}

/// The zlib stream of PNG image data with filter type 0 (None) on every row of
/// `row_bytes` bytes.
fn zlib_unfiltered_rows(buf: &[u8], row_bytes: usize) -> std::io::Result<Vec<u8>> {
    use std::io::Write;
    let mut z = flate2::write::ZlibEncoder::new(
        Vec::with_capacity(buf.len() / 16),
        flate2::Compression::new(FAST_LEVEL),
    );
    for row in buf.chunks(row_bytes.max(1)) {
        z.write_all(&[0])?;
        z.write_all(row)?;
    }
    z.finish()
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

    /// An RGB test picture like a plot: white, flat bands, lines and a gradient.
    fn picture(width: u32, height: u32) -> Vec<u8> {
        let mut buf = vec![255u8; (width * height * 3) as usize];
        for y in 0..height {
            for x in 0..width {
                let i = ((y * width + x) * 3) as usize;
                let px: [u8; 3] = if y % 37 == 0 || x == (y * 3) % width {
                    [0, 0, 0]
                } else if (100..140).contains(&y) {
                    [200, 30, 40]
                } else if x < 64 {
                    [(x * 4) as u8, (y % 256) as u8, 128]
                } else {
                    continue;
                };
                buf[i..i + 3].copy_from_slice(&px);
            }
        }
        buf
    }

    /// Both compressions decode (with the png crate's decoder) to the very pixels drawn.
    #[test]
    fn png_round_trips_the_pixels() {
        let (width, height) = (301, 203);
        let buf = picture(width, height);
        let dir = tempfile::tempdir().unwrap();
        for compression in [Compression::Fast, Compression::Small] {
            let path = dir.path().join(format!("{compression:?}.png"));
            save_png(&path, &buf, width, height, compression).unwrap();
            let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
            let mut reader = decoder.read_info().unwrap();
            let mut out = vec![0; reader.output_buffer_size()];
            let info = reader.next_frame(&mut out).unwrap();
            assert_eq!((info.width, info.height), (width, height));
            assert_eq!(info.color_type, png::ColorType::Rgb);
            assert_eq!(&out[..info.buffer_size()], &buf[..], "{compression:?}");
        }
    }
}
