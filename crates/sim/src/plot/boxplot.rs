//! Box plot of a Monte Carlo sweep: one box per controller of the RMSE over
//! the successful samples, on a log₁₀ axis.
//!
//! Box: first quartile to third quartile (linear interpolation between order
//! statistics, the "type 7" definition), line at the median; whiskers to the
//! most extreme values within 1.5 IQR of the box; values beyond are drawn as
//! points; the number of failed samples is written under each box.

use std::path::Path;

use plotters::prelude::*;

use crate::SimError;
use crate::build::Record;

/// Quantile `p ∈ [0, 1]` of sorted `v` by linear interpolation between order
/// statistics (`h = (m − 1) p`).
pub fn quantile(v: &[f64], p: f64) -> f64 {
    let h = (v.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

/// Whisker low, first quartile, median, third quartile, whisker high; and
/// the outliers.
type BoxStats = ([f64; 5], Vec<f64>);

/// The five numbers of one box: `(whisker_lo, q1, median, q3, whisker_hi)`
/// and the outliers, of the positive values `v` (any order).
pub fn box_stats(v: &[f64]) -> Option<BoxStats> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return None;
    }
    s.sort_by(f64::total_cmp);
    let (q1, q2, q3) = (quantile(&s, 0.25), quantile(&s, 0.5), quantile(&s, 0.75));
    let iqr = q3 - q1;
    let (lo_lim, hi_lim) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let inside: Vec<f64> = s
        .iter()
        .copied()
        .filter(|x| *x >= lo_lim && *x <= hi_lim)
        .collect();
    let wl = inside.first().copied().unwrap_or(q1);
    let wh = inside.last().copied().unwrap_or(q3);
    let out = s
        .iter()
        .copied()
        .filter(|x| *x < lo_lim || *x > hi_lim)
        .collect();
    Some(([wl, q1, q2, q3, wh], out))
}

/// Draws the box plot of `records` (per controller, in first-appearance
/// order) as SVG into `path`, atomically.
pub fn sweep_boxplot(records: &[Record], title: &str, path: &Path) -> Result<(), SimError> {
    let plot_err = |message: String| SimError::Plot {
        path: path.to_path_buf(),
        message,
    };
    if !super::fonts::ensure_registered() {
        return Err(plot_err("the bundled font could not be parsed".to_owned()));
    }
    let mut names: Vec<&str> = Vec::new();
    for r in records {
        if !names.contains(&r.controller.as_str()) {
            names.push(&r.controller);
        }
    }
    let groups: Vec<(String, Option<BoxStats>, usize)> = names
        .iter()
        .map(|n| {
            let ok: Vec<f64> = records
                .iter()
                .filter(|r| r.controller == *n && r.failure.is_none() && r.rmse > 0.0)
                .map(|r| r.rmse.log10())
                .collect();
            let failed = records
                .iter()
                .filter(|r| r.controller == *n && r.failure.is_some())
                .count();
            ((*n).to_owned(), box_stats(&ok), failed)
        })
        .collect();
    let all: Vec<f64> = groups
        .iter()
        .filter_map(|g| g.1.as_ref())
        .flat_map(|(b, o)| b.iter().chain(o.iter()).copied().collect::<Vec<_>>())
        .collect();
    let ymin = all.iter().copied().fold(f64::INFINITY, f64::min).floor();
    let ymax = all.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil();
    let (ymin, ymax) = if ymin.is_finite() && ymax > ymin {
        (ymin, ymax)
    } else {
        (-4.0, 0.0)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (160 + 110 * names.len() as u32, 480))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(e.to_string()))?;
        let n = names.len() as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..n - 0.5, ymin..ymax)
            .map_err(|e| plot_err(e.to_string()))?;
        let labels = names.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(names.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-9 && i >= 0.0 && (i as usize) < labels.len() {
                    labels[i as usize].to_owned()
                } else {
                    String::new()
                }
            })
            .y_labels((ymax - ymin) as usize + 1)
            .y_label_formatter(&|y| format!("1e{}", y.round() as i64))
            .y_desc("RMSE (rad), log scale")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| plot_err(e.to_string()))?;
        let colour = RGBColor(31, 119, 180);
        for (i, (_, stats, failed)) in groups.iter().enumerate() {
            let x = i as f64;
            if let Some(([wl, q1, q2, q3, wh], out)) = stats {
                let w = 0.3;
                let elems: Vec<PathElement<(f64, f64)>> = vec![
                    PathElement::new(vec![(x, *wl), (x, *q1)], colour),
                    PathElement::new(vec![(x, *q3), (x, *wh)], colour),
                    PathElement::new(vec![(x - w / 2.0, *wl), (x + w / 2.0, *wl)], colour),
                    PathElement::new(vec![(x - w / 2.0, *wh), (x + w / 2.0, *wh)], colour),
                    PathElement::new(vec![(x - w, *q2), (x + w, *q2)], colour.stroke_width(3)),
                ];
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x - w, *q1), (x + w, *q3)],
                        colour.mix(0.25).filled(),
                    )))
                    .map_err(|e| plot_err(e.to_string()))?;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x - w, *q1), (x + w, *q3)],
                        colour,
                    )))
                    .map_err(|e| plot_err(e.to_string()))?;
                chart
                    .draw_series(elems)
                    .map_err(|e| plot_err(e.to_string()))?;
                chart
                    .draw_series(out.iter().map(|y| Circle::new((x, *y), 3, colour)))
                    .map_err(|e| plot_err(e.to_string()))?;
            }
            if *failed > 0 {
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{failed} failed"),
                        (x - 0.3, ymin + 0.05 * (ymax - ymin)),
                        ("sans-serif", 13).into_font().color(&RED),
                    )))
                    .map_err(|e| plot_err(e.to_string()))?;
            }
        }
        root.present().map_err(|e| plot_err(e.to_string()))?;
    }
    crate::atomic::write_atomic(path, |w| w.write_all(svg.as_bytes()))
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "the quartiles of small integers are exact in binary"
)]
mod tests {
    use super::*;

    #[test]
    fn quartiles_and_whiskers_match_their_definition() {
        // 1 … 9 and an outlier 100: q1 = 3.25, median = 5.5, q3 = 7.75
        // (h = 9p), IQR = 4.5, fences −3.5 and 14.5.
        let mut v: Vec<f64> = (1..=9).map(f64::from).collect();
        v.push(100.0);
        let ([wl, q1, q2, q3, wh], out) = box_stats(&v).unwrap();
        assert_eq!([wl, q1, q2, q3, wh], [1.0, 3.25, 5.5, 7.75, 9.0]);
        assert_eq!(out, [100.0]);
        assert!(box_stats(&[]).is_none());
    }
}
