//! plotters' bitmap backend with its glyphs kept: each glyph of the embedded font is
//! rasterized once per size, and every text is drawn from the kept coverage.
//!
//! plotters draws text glyph by glyph at whole-pixel offsets (its ab_glyph font data
//! rounds each glyph's position down), so a glyph's coverage depends only on the
//! character and the size; but it outlines and rasterizes every glyph of every text
//! anew, which on the run plot (about 900 glyphs of some 40 distinct ones) was a quarter
//! of the PNG's work. [`CachedText::draw_text`] lays the text out as plotters does —
//! `DrawingBackend::draw_text`'s default (which the bitmap backend uses) around
//! plotters' ab_glyph `FontData::draw` — and blends the same pixels with the same
//! colours, so the image is the same (the run plot's test compares it with plotters'
//! own path). Texts in other families than the embedded "sans-serif" go through
//! plotters' path.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use ab_glyph::{Font, FontRef, ScaleFont};
use plotters::prelude::BitMapBackend;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// One glyph's pixels at its origin: the top of its pixel bounds (plotters places the
/// glyph by it) and the covered pixels (x, y, coverage > 0).
struct Glyph {
    min_y: f32,
    pixels: Vec<(u32, u32, f32)>,
}

/// A character at a size (the f64 bits of pixels per em).
type GlyphKey = (char, u64);

/// The glyphs rasterized so far, shared by the threads drawing one figure.
pub struct TextCache {
    font: FontRef<'static>,
    glyphs: Mutex<HashMap<GlyphKey, Option<Arc<Glyph>>>>,
}

impl TextCache {
    /// A cache for the embedded font ([`crate::plot::register_font`]'s "sans-serif").
    pub fn new() -> TextCache {
        TextCache {
            font: crate::plot::font(),
            glyphs: Mutex::new(HashMap::new()),
        }
    }

    /// Glyph `c` at `size` (pixels per em as plotters passes it), None for a glyph
    /// without an outline (a space).
    fn glyph(&self, c: char, size: f64) -> Option<Arc<Glyph>> {
        let key = (c, size.to_bits());
        if let Some(g) = crate::lock(&self.glyphs).get(&key) {
            return g.clone();
        }
        let font = self.font.as_scaled(size as f32);
        let glyph = font.outline_glyph(font.scaled_glyph(c)).map(|q| {
            let mut pixels = Vec::new();
            q.draw(|x, y, a| {
                // A pixel of zero coverage is left as it is by the blend.
                if a > 0.0 {
                    pixels.push((x, y, a));
                }
            });
            Arc::new(Glyph {
                min_y: q.px_bounds().min.y,
                pixels,
            })
        });
        crate::lock(&self.glyphs).insert(key, glyph.clone());
        glyph
    }
}

impl Default for TextCache {
    fn default() -> Self {
        TextCache::new()
    }
}

/// [`BitMapBackend`] drawing the embedded font's text from a [`TextCache`]; everything
/// else is the bitmap backend's own.
pub struct CachedText<'a, 'c> {
    inner: BitMapBackend<'a>,
    cache: &'c TextCache,
}

impl<'a, 'c> CachedText<'a, 'c> {
    /// `inner` with its glyphs kept in `cache`.
    pub fn new(inner: BitMapBackend<'a>, cache: &'c TextCache) -> Self {
        CachedText { inner, cache }
    }
}

type Error<'a> = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

impl<'a> DrawingBackend for CachedText<'a, '_> {
    type ErrorType = Error<'a>;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if style.family().as_str() != crate::plot::FONT_FAMILY {
            return self.inner.draw_text(text, style, pos);
        }
        // From here on, plotters' default `draw_text` with its ab_glyph `draw` inlined.
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        let size = style.size();
        let font = self.cache.font.as_scaled(size as f32);
        let mut x_shift = 0f32;
        let mut prev = None;
        for c in text.chars() {
            if let Some(pc) = prev {
                x_shift += font.kern(font.glyph_id(pc), font.glyph_id(c));
            }
            prev = Some(c);
            if let Some(g) = self.cache.glyph(c, size) {
                let y_shift = ((size as f32) / 2.0 + g.min_y) as i32;
                let x_shift = x_shift as i32;
                for &(x, y, a) in &g.pixels {
                    let (gx, gy) = (x as i32 + x_shift, y as i32 + y_shift);
                    let (tx, ty) = trans.transform(gx + dx - min_x, gy + dy - min_y);
                    let (px, py) = (pos.0 + tx, pos.1 + ty);
                    if px >= 0 && px < w as i32 && py >= 0 && py < h as i32 {
                        let mixed = BackendColor {
                            alpha: color.alpha * f64::from(a),
                            rgb: color.rgb,
                        };
                        self.inner.draw_pixel((px, py), mixed)?;
                    }
                }
            }
            x_shift += font.h_advance(font.glyph_id(c));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;
    use plotters::style::text_anchor::Pos;

    /// One backend's `draw_text`.
    type DrawText<'b> = dyn FnMut(&str, &TextStyle<'_>, (i32, i32)) + 'b;

    /// Texts of several sizes, colours (opaque and translucent), anchors and rotations,
    /// some at the canvas's edges (cut off), drawn twice over a pattern: with plotters'
    /// own text path and with the kept glyphs. The two images are the same.
    #[test]
    fn kept_glyphs_draw_the_pixels_of_plotters_text() {
        crate::plot::register_font();
        let (w, h) = (420u32, 260u32);
        let background = |buf: &mut [u8]| {
            for (i, px) in buf.chunks_exact_mut(3).enumerate() {
                px.copy_from_slice(&[(i % 251) as u8, (i % 241) as u8, 255]);
            }
        };
        let texts = [
            ("t [s]", 14.0, 0),
            ("joint 2: tracking error — ÿ", 17.0, 1),
            ("-0.8 3590 1e-5", 13.0, 2),
            ("demo — t = 3580 s … 3600 s", 24.0, 3),
            ("y1 [deg]", 14.0, 4),
            ("reference PrcController.r1", 12.0, 5),
        ];
        let draw = |cached: bool| -> Vec<u8> {
            let mut buf = vec![0u8; (w * h * 3) as usize];
            background(&mut buf);
            let cache = TextCache::new();
            {
                let bitmap = BitMapBackend::with_buffer(&mut buf, (w, h));
                let mut any: Box<DrawText<'_>> = if cached {
                    let mut b = CachedText::new(bitmap, &cache);
                    Box::new(move |t, s, p| b.draw_text(t, s, p).unwrap())
                } else {
                    let mut b = bitmap;
                    Box::new(move |t, s, p| b.draw_text(t, s, p).unwrap())
                };
                for (i, &(text, size, k)) in texts.iter().enumerate() {
                    let transform = match k % 4 {
                        0 => FontTransform::None,
                        1 => FontTransform::Rotate90,
                        2 => FontTransform::Rotate270,
                        _ => FontTransform::Rotate180,
                    };
                    let anchor = [
                        Pos::new(HPos::Left, VPos::Top),
                        Pos::new(HPos::Center, VPos::Center),
                        Pos::new(HPos::Right, VPos::Bottom),
                    ][k % 3];
                    let color = [
                        BLACK.mix(1.0),
                        RED.mix(0.85),
                        RGBColor(31, 119, 180).mix(0.5),
                    ][i % 3];
                    let style = TextStyle::from(("sans-serif", size).into_font())
                        .transform(transform)
                        .pos(anchor)
                        .color(&color);
                    for &p in &[
                        (40 * i as i32 + 20, 30 * i as i32 + 40),
                        (-5, 120),
                        (w as i32 - 30, h as i32 - 4),
                    ] {
                        any(text, &style, p);
                    }
                }
            }
            buf
        };
        let (plotters, kept) = (draw(false), draw(true));
        let differ = plotters.iter().zip(&kept).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0);
        // The texts did draw something.
        let mut bare = vec![0u8; (w * h * 3) as usize];
        background(&mut bare);
        assert!(bare.iter().zip(&kept).filter(|(a, b)| a != b).count() > 5_000);
    }
}
