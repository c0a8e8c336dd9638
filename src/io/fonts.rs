//! The font of every figure, bundled: DejaVu Sans (`assets/fonts/`, Bitstream Vera licence with
//! DejaVu's public-domain changes, `assets/fonts/DejaVuSans.LICENSE`) registered with plotters'
//! `ab_glyph` text backend as "sans-serif", so drawing text needs no system font library.
//!
//! Plotters 0.3.7's `ab_glyph` backend measures a string right (advances and the font's kerning
//! pairs) but draws each glyph's ink box at the pen, ignoring the glyph's left side bearing: a
//! glyph with a small or negative bearing (`J`) moves right, one with a large bearing (`I`)
//! moves left, and "DJI" reads "D JI". [`draw_text`] lays a string out itself — the pen of each
//! glyph from plotters' kerned measure of the text before it, plus the glyph's bearing from the
//! font's `hmtx` table (read with ttf-parser) — and draws it a glyph at a time; every word of a figure (titles,
//! axis names, legends, bar labels) goes through it. Tick labels (digits, signs and points,
//! whose bearings differ by under half a pixel) are plotters' own.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontTransform, IntoFont};
use std::sync::OnceLock;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font (once per process).
pub(crate) fn register() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        for style in [
            plotters::style::FontStyle::Normal,
            plotters::style::FontStyle::Bold,
        ] {
            plotters::style::register_font("sans-serif", style, FONT)
                .map_err(|_| "the bundled font DejaVuSans.ttf does not load".to_string())?;
        }
        Ok(())
    })
    .clone()
}

/// The bundled font parsed (once per process) by ttf-parser, for its glyphs' metrics.
fn face() -> Option<&'static ttf_parser::Face<'static>> {
    static FACE: OnceLock<Option<ttf_parser::Face<'static>>> = OnceLock::new();
    FACE.get_or_init(|| ttf_parser::Face::parse(FONT, 0).ok())
        .as_ref()
}

/// The advance and left side bearing of `c`, in font units (the missing glyph's for a
/// character the font lacks).
fn metrics(c: char) -> Option<(f64, f64)> {
    let f = face()?;
    let g = f.glyph_index(c).unwrap_or(ttf_parser::GlyphId(0));
    Some((
        f64::from(f.glyph_hor_advance(g)?),
        f64::from(f.glyph_hor_side_bearing(g)?),
    ))
}

/// Measures text at 16 times the size drawn, so that plotters' whole-pixel measure is exact to
/// a sixteenth of a pixel.
const FINE: f64 = 16.0;

/// `text`'s width in pixels at `size`, as laid out by [`draw_text`].
pub(crate) fn text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
) -> f64 {
    let fine: TextStyle = ("sans-serif", size * FINE).into();
    area.estimate_text_size(text, &fine)
        .map_or(0.0, |(w, _)| f64::from(w) / FINE)
}

/// Draws `text` in the bundled font at `pos` (pixels in `area`), anchored at `anchor` along
/// its run and across it, turned to read upwards when `upright` is false (a y axis's name),
/// each glyph where the font puts it (see the module's notes).
pub(crate) fn draw_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    pos: (i32, i32),
    size: f64,
    color: RGBColor,
    anchor: (HPos, VPos),
    upright: bool,
) -> Result<(), String> {
    register()?;
    let fine: TextStyle = ("sans-serif", size * FINE).into();
    let measure = |s: &str| {
        area.estimate_text_size(s, &fine)
            .map_or(0.0, |(w, _)| f64::from(w) / FINE)
    };
    // Pixels per font unit, from plotters' own measure of a run of zeros.
    let probe = "0".repeat(16);
    let px_per_unit = metrics('0').map_or(0.0, |(adv, _)| measure(&probe) / (16.0 * adv));
    let width = measure(text);
    let start = match anchor.0 {
        HPos::Left => 0.0,
        HPos::Center => -0.5 * width,
        HPos::Right => -width,
    };
    let mut style = ("sans-serif", size)
        .into_font()
        .color(&color)
        .pos(Pos::new(HPos::Left, anchor.1));
    if !upright {
        style = style.transform(FontTransform::Rotate270);
    }
    let mut buf = [0u8; 4];
    for (i, c) in text.char_indices() {
        if c.is_whitespace() {
            continue;
        }
        let end = i + c.len_utf8();
        // The pen at this glyph: the kerned width up to and including it, less its advance.
        let pen = measure(&text[..end]) - measure(&text[i..end]);
        let bearing = metrics(c).map_or(0.0, |(_, lsb)| (lsb * px_per_unit).floor());
        let along = (start + pen).round() as i32 + bearing as i32;
        let at = if upright {
            (pos.0 + along, pos.1)
        } else {
            (pos.0, pos.1 - along)
        };
        area.draw(&Text::new(c.encode_utf8(&mut buf).to_string(), at, &style))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_font_tables_give_dejavu_sans_metrics() {
        // DejaVu Sans: `D` advance 1577 and bearing 201 (of 2048 units an em), `J` 604 and
        // −106 (its hook reaches left of the pen), `I` 604 and 201; a character the font lacks
        // is the missing glyph.
        assert_eq!(metrics('D'), Some((1577.0, 201.0)));
        assert_eq!(metrics('J'), Some((604.0, -106.0)));
        assert_eq!(metrics('I'), Some((604.0, 201.0)));
        let f = face().expect("the bundled font parses");
        assert_eq!(f.glyph_index('D'), Some(ttf_parser::GlyphId(39)));
        assert_eq!(f.glyph_index('\u{10FFFF}'), None);
    }
}
