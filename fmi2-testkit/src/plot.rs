//! Reading curves back out of a PNG plot, independently of the code that drew it (the
//! same method as the Python tests' `tests/png_curves.py`).
//!
//! A curve's pixels are those showing the series colour over white (anti-aliased ones
//! with at least half its strength; two colours drawn over each other also as their
//! blend), inside the box the first colour alone reaches. The map from data to pixels is
//! not taken from the plotting code: it is recovered from the pixels (leftmost and
//! rightmost pixel = first and last sample, top and bottom = largest and smallest value)
//! and must then hold for every sample: each sample has a pixel within [`TOL`] of where
//! the map puts it, and every pixel lies within [`TOL`] (plus half the extra line width)
//! of the polyline through the mapped samples.

use std::path::Path;

/// How far (pixels) a pixel may be from its curve, and a sample from a pixel.
pub const TOL: f64 = 2.5;

/// An RGB image.
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    rgb: Vec<[f64; 3]>,
}

/// A decoded PNG (8-bit RGB or RGBA; the alpha channel is ignored).
pub fn read_png(path: &Path) -> Result<Image, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        c => return Err(format!("colour type {c:?}")),
    };
    if info.bit_depth != png::BitDepth::Eight {
        return Err(format!("bit depth {:?}", info.bit_depth));
    }
    let rgb = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])])
        .collect();
    Ok(Image {
        width: info.width as usize,
        height: info.height as usize,
        rgb,
    })
}

const WHITE: [f64; 3] = [255.0; 3];

/// t with `c` = p + t·(q − p) to within 6 levels per channel, if there is one in [0, 1].
fn on_segment(c: [f64; 3], p: [f64; 3], q: [f64; 3]) -> Option<f64> {
    let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
    let dd: f64 = d.iter().map(|x| x * x).sum();
    let t = (0..3).map(|i| (c[i] - p[i]) * d[i]).sum::<f64>() / dd;
    let resid = (0..3)
        .map(|i| (c[i] - (p[i] + t * d[i])).abs())
        .fold(0.0, f64::max);
    (resid < 6.0 && (-0.05..=1.05).contains(&t)).then_some(t)
}

fn rgb(c: (u8, u8, u8)) -> [f64; 3] {
    [f64::from(c.0), f64::from(c.1), f64::from(c.2)]
}

impl Image {
    fn at(&self, x: usize, y: usize) -> [f64; 3] {
        self.rgb[y * self.width + x]
    }

    /// Whether the pixel shows one of `colors` over white (at least half of it), or a
    /// blend of the two when there are two.
    fn is_curve(&self, x: usize, y: usize, colors: &[(u8, u8, u8)]) -> bool {
        let c = self.at(x, y);
        colors
            .iter()
            .any(|&k| on_segment(c, WHITE, rgb(k)).is_some_and(|t| t >= 0.5))
            || (colors.len() == 2 && on_segment(c, rgb(colors[0]), rgb(colors[1])).is_some())
    }

    /// (x, y) of the pixels of `colors` in the columns `cols`, inside the box the first
    /// colour alone reaches (its plot area: a blend of two colours also matches some of
    /// the grey text around it).
    pub fn curve_pixels(
        &self,
        colors: &[(u8, u8, u8)],
        cols: std::ops::Range<usize>,
    ) -> Vec<(f64, f64)> {
        let in_cols = |c: &[(u8, u8, u8)]| -> Vec<(usize, usize)> {
            (0..self.height)
                .flat_map(|y| cols.clone().map(move |x| (x, y)))
                .filter(|&(x, y)| self.is_curve(x, y, c))
                .collect()
        };
        let first = in_cols(&colors[..1]);
        let Some(x0) = first.iter().map(|p| p.0).min() else {
            return Vec::new();
        };
        let x1 = first.iter().map(|p| p.0).max().unwrap_or(x0);
        let y0 = first.iter().map(|p| p.1).min().unwrap_or(0);
        let y1 = first.iter().map(|p| p.1).max().unwrap_or(0);
        in_cols(colors)
            .into_iter()
            .filter(|&(x, y)| x + 3 >= x0 && x <= x1 + 3 && y + 3 >= y0 && y <= y1 + 3)
            .map(|(x, y)| (x as f64, y as f64))
            .collect()
    }
}

/// The data-to-pixel map of one panel, recovered from a curve's pixel extent.
pub struct AffineMap {
    x: (f64, f64),
    y: (f64, f64),
    t: (f64, f64),
    v: (f64, f64),
}

impl AffineMap {
    /// The map that puts samples `t[0]`, `t[last]` at the leftmost and rightmost pixel
    /// and the extremes of `values` at the bottom and top pixel.
    pub fn from_extent(pixels: &[(f64, f64)], t: &[f64], values: &[f64]) -> Result<Self, String> {
        let ext = |f: &dyn Fn(&(f64, f64)) -> f64| {
            pixels
                .iter()
                .map(f)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                })
        };
        let x = ext(&|p| p.0);
        let y = ext(&|p| p.1);
        let v = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        if x.1 - x.0 < 100.0 || y.1 - y.0 < 20.0 || v.1 <= v.0 {
            return Err(format!(
                "curve too small to read: x {x:?}, y {y:?}, values {v:?}"
            ));
        }
        Ok(Self {
            x,
            y,
            t: (t[0], t[t.len() - 1]),
            v,
        })
    }

    /// Where the map puts the samples (t, v).
    pub fn map(&self, t: &[f64], v: &[f64]) -> Vec<(f64, f64)> {
        t.iter()
            .zip(v)
            .map(|(&t, &v)| {
                (
                    self.x.0 + (t - self.t.0) / (self.t.1 - self.t.0) * (self.x.1 - self.x.0),
                    self.y.1 - (v - self.v.0) / (self.v.1 - self.v.0) * (self.y.1 - self.y.0),
                )
            })
            .collect()
    }
}

fn distance_to_polyline(p: (f64, f64), line: &[(f64, f64)]) -> f64 {
    line.windows(2)
        .filter(|s| s[0].0.min(s[1].0) <= p.0 + 2.0 * TOL && s[0].0.max(s[1].0) >= p.0 - 2.0 * TOL)
        .map(|s| {
            let (a, b) = (s[0], s[1]);
            let d = (b.0 - a.0, b.1 - a.1);
            let len = (d.0 * d.0 + d.1 * d.1).max(1e-12);
            let u = (((p.0 - a.0) * d.0 + (p.1 - a.1) * d.1) / len).clamp(0.0, 1.0);
            ((a.0 + u * d.0 - p.0).powi(2) + (a.1 + u * d.1 - p.1).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// One curve drawn with a set of pixels.
pub struct Curve<'a> {
    /// Name in messages.
    pub name: &'a str,
    /// The samples where the map puts them.
    pub mapped: Vec<(f64, f64)>,
    /// The share of samples that must have a pixel within [`TOL`] (below 1 for dashes).
    pub coverage: f64,
    /// Line width in pixels.
    pub width: f64,
}

/// Checks that `pixels` draw `curves` (see the module docs); returns the worst pixel
/// distance in units of its curve's tolerance (at most 1).
pub fn check_curves(pixels: &[(f64, f64)], curves: &[Curve<'_>]) -> Result<f64, String> {
    if pixels.len() < 50 {
        return Err(format!("only {} pixels", pixels.len()));
    }
    let mut worst = 0.0f64;
    for &p in pixels {
        let d = curves
            .iter()
            .map(|c| distance_to_polyline(p, &c.mapped) / (TOL + (c.width - 1.0) / 2.0))
            .fold(f64::INFINITY, f64::min);
        if d > 1.0 {
            return Err(format!(
                "the pixel {p:?} is {d:.2} tolerances from every curve"
            ));
        }
        worst = worst.max(d);
    }
    for c in curves {
        let hit = c
            .mapped
            .iter()
            .filter(|m| {
                pixels
                    .iter()
                    .any(|p| (p.0 - m.0).abs().max((p.1 - m.1).abs()) <= TOL)
            })
            .count();
        let share = hit as f64 / c.mapped.len() as f64;
        if share < c.coverage {
            return Err(format!(
                "{}: only {:.1}% of the samples are drawn",
                c.name,
                100.0 * share
            ));
        }
    }
    Ok(worst)
}
