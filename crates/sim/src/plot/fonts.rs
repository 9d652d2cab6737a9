//! The bundled font (DejaVu Sans, Bitstream Vera licence: see
//! `fonts/LICENSE-DejaVu.txt`), registered with plotters' `ab_glyph` text
//! path once per process.

use std::sync::OnceLock;

use plotters::style::FontStyle;

/// DejaVu Sans 2.37, from Debian's `fonts-dejavu-core` 2.37-6.
static DEJAVU_SANS: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");

/// Registers the bundled font as plotters' `sans-serif` family (every style
/// falls back to it). Returns whether the font could be parsed; the answer
/// is computed once.
pub(super) fn ensure_registered() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, DEJAVU_SANS).is_ok()
    })
}
