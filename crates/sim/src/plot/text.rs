//! Text: titles, captions, notes and the legend strip, with `f̂` that looks
//! right in both formats.
//!
//! Labels are written with the combining circumflex (`"f\u{302}"`, f̂). An
//! SVG viewer shapes the string and places the accent over the `f`. The
//! bitmap backend cannot: plotters' `ab_glyph` text path advances glyph by
//! glyph and draws every outline from the pen position, ignoring bearings,
//! so a zero-width combining mark lands *after* its letter ("fˆ"). For PNG
//! the accent is therefore removed from the string, the string drawn, and
//! the font's spacing circumflex `ˆ` (U+02C6) drawn over the letter, at the
//! position the same font metrics give.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::{LineStyle, PixelRect, draw_stroke};

/// The font family registered by `fonts`.
pub(super) const FONT: &str = "sans-serif";

/// The combining circumflex.
const COMBINING_HAT: char = '\u{302}';

type Draw = Result<(), String>;

/// Horizontal placement of a line of text relative to its anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Align {
    /// The anchor is the left end of the text.
    Left,
    /// The anchor is the middle of the text.
    Center,
}

/// Draws `text` at `pos` (the top of the text; horizontally per `align`) in
/// `size` pixels and `color`. With `raster`, combining circumflexes are drawn
/// as separate accents over their letters (see the module docs).
pub(super) fn draw_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    pos: (i32, i32),
    size: u32,
    color: RGBColor,
    align: Align,
    raster: bool,
) -> Draw {
    let h = match align {
        Align::Left => HPos::Left,
        Align::Center => HPos::Center,
    };
    let style = (FONT, size)
        .into_font()
        .color(&color)
        .pos(Pos::new(h, VPos::Top));
    if !raster || !text.contains(COMBINING_HAT) {
        return area
            .draw(&Text::new(text.to_owned(), pos, style))
            .map_err(|e| e.to_string());
    }
    let plain: String = text.chars().filter(|&c| c != COMBINING_HAT).collect();
    let width = |s: &str| -> Result<i32, String> {
        let (w, _) = area
            .estimate_text_size(s, &style)
            .map_err(|e| e.to_string())?;
        Ok(w as i32)
    };
    let total = width(&plain)?;
    let left = match align {
        Align::Left => pos.0,
        Align::Center => pos.0 - total / 2,
    };
    area.draw(&Text::new(
        plain,
        (left, pos.1),
        style.pos(Pos::new(HPos::Left, VPos::Top)),
    ))
    .map_err(|e| e.to_string())?;
    // Each accent goes over the letter before it: centred on the letter's
    // advance, raised so that it clears an ascender.
    let mut prefix = String::new();
    let mut previous: Option<char> = None;
    let hat_style = style.pos(Pos::new(HPos::Center, VPos::Top));
    for c in text.chars() {
        if c == COMBINING_HAT {
            if let Some(base) = previous {
                let before = width(&prefix[..prefix.len() - base.len_utf8()])?;
                let base_w = width(&base.to_string())?;
                let x = left + before + base_w / 2 + (size as i32) / 12;
                let y = pos.1 - (size as i32) * 11 / 50;
                area.draw(&Text::new("\u{2c6}", (x, y), hat_style.clone()))
                    .map_err(|e| e.to_string())?;
            }
            continue;
        }
        prefix.push(c);
        previous = Some(c);
    }
    Ok(())
}

/// Width in pixels of `text` at `size` (the combining circumflex takes no
/// room).
pub(super) fn text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: u32,
) -> Result<u32, String> {
    let plain: String = text.chars().filter(|&c| c != COMBINING_HAT).collect();
    area.estimate_text_size(&plain, &(FONT, size).into_font().into())
        .map(|(w, _)| w)
        .map_err(|e| e.to_string())
}

/// One legend entry: a line sample and its label.
pub(super) struct Entry {
    pub(super) label: String,
    pub(super) line: LineStyle,
}

/// Length of a legend's line sample, in pixels: long enough to show two
/// periods of the longest dash pattern.
const SAMPLE: i32 = 52;
const GAP: i32 = 8;
const SPACING: i32 = 30;

/// The rows of a legend strip of `width` pixels: indices into `entries`.
fn legend_rows<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    size: u32,
    width: i32,
) -> Result<Vec<(Vec<usize>, i32)>, String> {
    let mut rows: Vec<(Vec<usize>, i32)> = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let w = SAMPLE + GAP + text_width(area, &e.label, size)? as i32;
        match rows.last_mut() {
            Some((row, used)) if *used + SPACING + w <= width => {
                row.push(i);
                *used += SPACING + w;
            }
            _ => rows.push((vec![i], w)),
        }
    }
    Ok(rows)
}

/// Height in pixels that [`draw_legend`] needs for `entries` across `area`.
pub(super) fn legend_height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    size: u32,
) -> Result<u32, String> {
    if entries.is_empty() {
        return Ok(0);
    }
    let width = area.dim_in_pixel().0 as i32 - 40;
    let rows = legend_rows(area, entries, size, width)?.len() as u32;
    Ok(rows * (size + 12) + 10)
}

/// Draws the legend strip: entries side by side, rows centred, each a line
/// sample in the series' style and its label.
pub(super) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    size: u32,
    raster: bool,
) -> Draw {
    let (w, _) = area.dim_in_pixel();
    let rows = legend_rows(area, entries, size, w as i32 - 40)?;
    let (bx, by) = area.get_base_pixel();
    let (xr, yr) = area.get_pixel_range();
    let clip: PixelRect = (xr, yr);
    for (r, (row, used)) in rows.iter().enumerate() {
        let mut x = (w as i32 - used) / 2;
        let y = 5 + r as i32 * (size as i32 + 12);
        for &i in row {
            let e = &entries[i];
            let mid = f64::from(by + y) + f64::from(size) * 0.3;
            let sample = [(f64::from(bx + x), mid), (f64::from(bx + x + SAMPLE), mid)];
            draw_stroke(area, &sample, e.line, raster, &clip)?;
            let tx = x + SAMPLE + GAP;
            draw_text(area, &e.label, (tx, y), size, BLACK, Align::Left, raster)?;
            x = tx + text_width(area, &e.label, size)? as i32 + SPACING;
        }
    }
    Ok(())
}
