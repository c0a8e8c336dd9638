//! Stacked time-series panels, grouped bars and tracks seen from above, drawn with plotters in
//! the bundled font. Every word is laid out by [`fonts::draw_text`] (plotters draws only the
//! tick labels), and each PNG carries its title and what it draws as text chunks
//! ([`annotate`]): `Title`, and `Description` with a line per panel (its axes and its lines).

mod bars;
mod frame;
mod time;
mod tracks;

pub(crate) use bars::{Bars, bars};
pub(crate) use frame::{Key, PALETTE, colour, plain};
pub(crate) use time::{Layer, Line, Panel, panels};
pub(crate) use tracks::{Track, tracks};
