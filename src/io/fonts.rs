//! The font of every figure, bundled: DejaVu Sans (`assets/fonts/`, Bitstream Vera licence with
//! DejaVu's public-domain changes, `assets/fonts/DejaVuSans.LICENSE`) registered with plotters'
//! `ab_glyph` text backend as "sans-serif", so drawing text needs no system font library.
//!
//! Plotters 0.3.7's `ab_glyph` backend measures a string right (advances and the font's kerning
//! pairs) but draws each glyph's ink box at the pen, ignoring the glyph's left side bearing: a
//! glyph with a small or negative bearing (`J`) moves right, one with a large bearing (`I`)
//! moves left, and "DJI" reads "D JI". [`draw_text`] lays a string out itself — the pen of each
//! glyph from plotters' kerned measure of the text before it, plus the glyph's bearing read from
//! the font's `hmtx` table — and draws it a glyph at a time; every word of a figure (titles,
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

/// The tables of the bundled font that place a glyph: where `cmap`'s Unicode BMP subtable
/// (format 4) and `hmtx` start, and `hhea`'s count of long metrics.
struct Tables {
    cmap4: usize,
    hmtx: usize,
    long_metrics: usize,
}

fn u16_at(b: &[u8], i: usize) -> Option<u16> {
    Some(u16::from_be_bytes([*b.get(i)?, *b.get(i + 1)?]))
}

fn u32_at(b: &[u8], i: usize) -> Option<u32> {
    Some(u32::from_be_bytes([
        *b.get(i)?,
        *b.get(i + 1)?,
        *b.get(i + 2)?,
        *b.get(i + 3)?,
    ]))
}

fn tables() -> Option<&'static Tables> {
    static T: OnceLock<Option<Tables>> = OnceLock::new();
    T.get_or_init(|| {
        let b = FONT;
        let table = |tag: &[u8; 4]| {
            (0..usize::from(u16_at(b, 4)?))
                .map(|i| 12 + 16 * i)
                .find(|&r| b.get(r..r + 4) == Some(tag))
                .and_then(|r| u32_at(b, r + 8))
                .map(|o| o as usize)
        };
        let cmap = table(b"cmap")?;
        let cmap4 = (0..usize::from(u16_at(b, cmap + 2)?))
            .map(|i| cmap + 4 + 8 * i)
            .filter(|&r| {
                matches!(
                    (u16_at(b, r), u16_at(b, r + 2)),
                    (Some(3), Some(1)) | (Some(0), Some(3))
                )
            })
            .filter_map(|r| Some(cmap + u32_at(b, r + 4)? as usize))
            .find(|&s| u16_at(b, s) == Some(4))?;
        Some(Tables {
            cmap4,
            hmtx: table(b"hmtx")?,
            long_metrics: usize::from(u16_at(b, table(b"hhea")? + 34)?),
        })
    })
    .as_ref()
}

/// The glyph of `c` (0, the missing glyph, for a character the font lacks).
fn glyph(t: &Tables, c: char) -> u16 {
    let b = FONT;
    let Ok(c) = u16::try_from(u32::from(c)) else {
        return 0;
    };
    let s = t.cmap4;
    let Some(segs) = u16_at(b, s + 6).map(|n| usize::from(n / 2)) else {
        return 0;
    };
    let (ends, starts) = (s + 14, s + 16 + 2 * segs);
    let (deltas, ranges) = (starts + 2 * segs, starts + 4 * segs);
    for i in 0..segs {
        let (Some(end), Some(start)) = (u16_at(b, ends + 2 * i), u16_at(b, starts + 2 * i)) else {
            return 0;
        };
        if c > end {
            continue;
        }
        if c < start {
            return 0;
        }
        let delta = u16_at(b, deltas + 2 * i).unwrap_or(0);
        let range = usize::from(u16_at(b, ranges + 2 * i).unwrap_or(0));
        if range == 0 {
            return c.wrapping_add(delta);
        }
        let at = ranges + 2 * i + range + 2 * usize::from(c - start);
        return match u16_at(b, at) {
            Some(0) | None => 0,
            Some(g) => g.wrapping_add(delta),
        };
    }
    0
}

/// The advance and left side bearing of `c`, in font units.
fn metrics(c: char) -> Option<(f64, f64)> {
    let t = tables()?;
    let g = usize::from(glyph(t, c));
    let last = t.long_metrics.checked_sub(1)?;
    let adv = u16_at(FONT, t.hmtx + 4 * g.min(last))?;
    let lsb = if g < t.long_metrics {
        u16_at(FONT, t.hmtx + 4 * g + 2)?
    } else {
        u16_at(FONT, t.hmtx + 4 * t.long_metrics + 2 * (g - t.long_metrics))?
    };
    Some((f64::from(adv), f64::from(lsb as i16)))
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
        let t = tables().expect("the font's tables");
        assert_eq!((glyph(t, 'D'), glyph(t, '\u{10FFFF}')), (39, 0));
    }
}
