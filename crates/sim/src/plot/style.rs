//! How a curve looks: the one palette, the dash patterns, and the stroke
//! element that draws a curve without gaps in both backends.
//!
//! Series `i` of a figure gets colour `PALETTE[i]` *and* dash pattern
//! `DASHES[i]`, so the series are told apart by colour-blind readers and in
//! greyscale prints alike. The palette is Okabe–Ito's (Okabe & Ito, *Color
//! Universal Design*, 2008), ordered so that its two hard-to-tell pairs
//! (blue / sky blue, vermillion / orange) are far apart, and always with
//! different dashes.
//!
//! # Why curves are rasterised here
//!
//! plotters' bitmap backend draws curves with visible gaps. Its one-pixel
//! line anti-aliases by splitting each column between the two nearest rows,
//! so a nearly horizontal stretch that runs between two rows is drawn at
//! half intensity in both, which for a light colour on white reads as a gap
//! (and the last pixel of a polyline is never drawn). A wider polyline is
//! filled as one polygon whose outline crosses itself wherever a
//! min/max-decimated signal zig-zags, and the scan fill pairs crossings
//! even–odd, which punches holes into it. [`draw_stroke`] therefore
//! rasterises curves itself for PNG: every pixel within half the line width
//! of any segment is painted with its anti-aliased coverage (the maximum over
//! the segments, so overlaps do not darken), which gives round joins and, at
//! the width used, a fully covered pixel in every column or row the curve
//! crosses. SVG keeps plain `<polyline>`s, which every renderer strokes
//! correctly.

use plotters::coord::Shift;
use plotters::prelude::*;

/// Okabe–Ito colours: blue, vermillion, bluish green, reddish purple, black,
/// sky blue, orange.
pub(super) const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(0, 0, 0),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
];

/// Dash patterns (on, off, on, off … in pixels), one per series; empty is
/// solid.
pub(super) const DASHES: [&[f64]; 7] = [
    &[],
    &[14.0, 5.0],
    &[3.0, 4.0],
    &[14.0, 4.0, 3.0, 4.0],
    &[7.0, 5.0],
    &[14.0, 3.0, 3.0, 3.0, 3.0, 3.0],
    &[24.0, 6.0],
];

/// Line width of every curve, in pixels.
pub(super) const LINE_WIDTH: f64 = 2.0;

/// Colour, width and dash pattern of one curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LineStyle {
    pub(super) color: RGBColor,
    pub(super) width: f64,
    pub(super) dash: &'static [f64],
}

impl LineStyle {
    /// The style of series `i` of a figure.
    pub(super) fn series(i: usize) -> Self {
        Self {
            color: PALETTE[i % PALETTE.len()],
            width: LINE_WIDTH,
            dash: DASHES[i % DASHES.len()],
        }
    }
}

/// A rectangle of backend pixels, `x0..x1` by `y0..y1`.
pub(super) type PixelRect = (std::ops::Range<i32>, std::ops::Range<i32>);

/// Draws the polyline `pixels` (backend pixel coordinates, as a chart's
/// `backend_coord` gives them) in `line` onto `area` (any area of the
/// figure; its offset is taken into account). With `raster`, the curve is
/// rasterised here, without gaps, and clipped to `clip`; otherwise it is
/// drawn as plain polylines (SVG).
pub(super) fn draw_stroke<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pixels: &[(f64, f64)],
    line: LineStyle,
    raster: bool,
    clip: &PixelRect,
) -> Result<(), String> {
    let runs = dash_runs(pixels, line.dash);
    let (bx, by) = area.get_base_pixel();
    let RGBColor(r, g, b) = line.color;
    if raster {
        for ((x, y), c) in coverage(&runs, line.width, clip) {
            area.draw_pixel((x - bx, y - by), &RGBAColor(r, g, b, f64::from(c)))
                .map_err(|e| e.to_string())?;
        }
    } else {
        let style = ShapeStyle {
            color: line.color.to_rgba(),
            filled: false,
            stroke_width: line.width.round() as u32,
        };
        for run in runs {
            let path: Vec<(i32, i32)> = run
                .iter()
                .map(|&(x, y)| (x.round() as i32 - bx, y.round() as i32 - by))
                .collect();
            area.draw(&PathElement::new(path, style))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// The "on" stretches of the polyline `points` under the dash `pattern`
/// (lengths in the points' unit, alternately on and off; empty or all-zero
/// means solid), each a polyline of at least two points. The pattern runs on
/// continuously across vertices.
pub(super) fn dash_runs(points: &[(f64, f64)], pattern: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut pts: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    for &p in points {
        if pts.last() != Some(&p) {
            pts.push(p);
        }
    }
    if pts.len() < 2 {
        return if pts.is_empty() {
            vec![]
        } else {
            vec![vec![pts[0], pts[0]]]
        };
    }
    let total: f64 = pattern.iter().sum();
    if pattern.is_empty() || total.is_nan() || total <= 0.0 || pattern.iter().any(|d| *d < 0.0) {
        return vec![pts];
    }
    let mut runs = Vec::new();
    let mut current = vec![pts[0]];
    let (mut k, mut left) = (0usize, pattern[0]);
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let mut done = 0.0;
        while len - done > left {
            done += left;
            let s = done / len;
            let p = (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
            if k % 2 == 0 {
                current.push(p);
                if current.len() >= 2 {
                    runs.push(std::mem::take(&mut current));
                }
                current.clear();
            } else {
                current = vec![p];
            }
            k = (k + 1) % pattern.len();
            left = pattern[k];
        }
        left -= len - done;
        if k % 2 == 0 {
            current.push(b);
        }
    }
    if k % 2 == 0 && current.len() >= 2 {
        runs.push(current);
    }
    runs
}

/// The pixels covered by a stroke of `width` along the polylines `runs`,
/// with their coverage in `(0, 1]`: one minus the distance by which the pixel
/// centre lies beyond half the width (anti-aliasing over one pixel), the
/// maximum over all segments. Pixels outside `clip` are left out. Every
/// point of every segment lies within half the width of a fully covered
/// pixel, so the stroke has no gaps.
pub(super) fn coverage(
    runs: &[Vec<(f64, f64)>],
    width: f64,
    clip: &PixelRect,
) -> Vec<((i32, i32), f32)> {
    let r = (width / 2.0).max(0.5);
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in runs.iter().flatten().filter(|p| finite(p)) {
        x0 = x0.min(p.0);
        y0 = y0.min(p.1);
        x1 = x1.max(p.0);
        y1 = y1.max(p.1);
    }
    if x0 > x1 {
        return Vec::new();
    }
    let pad = r + 1.0;
    let bx0 = ((x0 - pad).floor() as i64).max(i64::from(clip.0.start));
    let by0 = ((y0 - pad).floor() as i64).max(i64::from(clip.1.start));
    let bx1 = ((x1 + pad).ceil() as i64).min(i64::from(clip.0.end) - 1);
    let by1 = ((y1 + pad).ceil() as i64).min(i64::from(clip.1.end) - 1);
    if bx0 > bx1 || by0 > by1 {
        return Vec::new();
    }
    let bw = (bx1 - bx0 + 1) as usize;
    let bh = (by1 - by0 + 1) as usize;
    let mut buf = vec![0f32; bw * bh];
    for run in runs {
        for seg in run.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            if !finite(&a) || !finite(&b) {
                continue;
            }
            let sx0 = ((a.0.min(b.0) - pad).floor() as i64).max(bx0);
            let sx1 = ((a.0.max(b.0) + pad).ceil() as i64).min(bx1);
            let sy0 = ((a.1.min(b.1) - pad).floor() as i64).max(by0);
            let sy1 = ((a.1.max(b.1) + pad).ceil() as i64).min(by1);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len2 = dx * dx + dy * dy;
            for y in sy0..=sy1 {
                for x in sx0..=sx1 {
                    let (px, py) = (x as f64, y as f64);
                    let s = if len2 > 0.0 {
                        (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let d = (px - a.0 - s * dx).hypot(py - a.1 - s * dy);
                    let c = (r + 0.5 - d).clamp(0.0, 1.0) as f32;
                    let cell = &mut buf[(y - by0) as usize * bw + (x - bx0) as usize];
                    if c > *cell {
                        *cell = c;
                    }
                }
            }
        }
    }
    let mut out = Vec::new();
    for (i, &c) in buf.iter().enumerate() {
        if c > 0.0 {
            let x = bx0 + (i % bw) as i64;
            let y = by0 + (i / bw) as i64;
            out.push(((x as i32, y as i32), c));
        }
    }
    out
}
