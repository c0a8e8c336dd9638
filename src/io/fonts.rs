//! The font of every figure, bundled: DejaVu Sans (`assets/fonts/`, Bitstream Vera licence with
//! DejaVu's public-domain changes, `assets/fonts/DejaVuSans.LICENSE`) registered with plotters'
//! `ab_glyph` text backend as "sans-serif", so drawing text needs no system font library.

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
