//! Scatter of tuning candidates, one panel per scheme: a cost (tracking)
//! against an effort (peak torque), the chosen candidate marked and the
//! Pareto front (no other candidate is better on both) joined by a line.

use std::path::Path;

use plotters::prelude::*;

use crate::SimError;

/// One panel: a scheme's candidates as `(effort, cost)` points.
#[derive(Debug, Clone, PartialEq)]
pub struct ParetoPanel {
    /// The panel's title (the scheme).
    pub label: String,
    /// `(x, y)` of every feasible candidate.
    pub points: Vec<(f64, f64)>,
    /// The chosen candidate, if it is feasible.
    pub chosen: Option<(f64, f64)>,
    /// Candidates left out because they are infeasible.
    pub infeasible: usize,
}

/// The Pareto front of `points` (minimising both coordinates), sorted by
/// `x`: the points no other point beats or ties on both coordinates.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|l| p.1 < l.1) {
            front.push(p);
        }
    }
    front
}

/// Draws the panels side by side as SVG into `path`, atomically; `y` on a
/// log₁₀ axis.
pub fn pareto_figure(
    panels: &[ParetoPanel],
    x_desc: &str,
    y_desc: &str,
    path: &Path,
) -> Result<(), SimError> {
    let plot_err = |message: String| SimError::Plot {
        path: path.to_path_buf(),
        message,
    };
    if !super::fonts::ensure_registered() {
        return Err(plot_err("the bundled font could not be parsed".to_owned()));
    }
    if panels.is_empty() {
        return Err(plot_err("no panel to draw".to_owned()));
    }
    let mut svg = String::new();
    {
        let width = 340 * panels.len() as u32;
        let root = SVGBackend::with_string(&mut svg, (width, 380)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(e.to_string()))?;
        let areas = root.split_evenly((1, panels.len()));
        for (area, panel) in areas.iter().zip(panels) {
            let pts: Vec<(f64, f64)> = panel
                .points
                .iter()
                .filter(|(x, y)| x.is_finite() && *y > 0.0 && y.is_finite())
                .map(|(x, y)| (*x, y.log10()))
                .collect();
            let (x0, x1) = bounds(pts.iter().map(|p| p.0), (0.0, 1.0));
            let (y0, y1) = bounds(pts.iter().map(|p| p.1), (-1.0, 0.0));
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{} ({} infeasible)", panel.label, panel.infeasible),
                    ("sans-serif", 16),
                )
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| plot_err(e.to_string()))?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .y_label_formatter(&|y| format!("{:.3}", 10f64.powf(*y)))
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(|e| plot_err(e.to_string()))?;
            let colour = RGBColor(31, 119, 180);
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 3, colour.mix(0.6))))
                .map_err(|e| plot_err(e.to_string()))?;
            let front: Vec<(f64, f64)> = pareto_front(&panel.points)
                .into_iter()
                .filter(|(_, y)| *y > 0.0)
                .map(|(x, y)| (x, y.log10()))
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(front, colour)))
                .map_err(|e| plot_err(e.to_string()))?;
            if let Some((x, y)) = panel.chosen.filter(|(_, y)| *y > 0.0) {
                chart
                    .draw_series(std::iter::once(Cross::new(
                        (x, y.log10()),
                        7,
                        RED.stroke_width(2),
                    )))
                    .map_err(|e| plot_err(e.to_string()))?;
            }
        }
        root.present().map_err(|e| plot_err(e.to_string()))?;
    }
    crate::atomic::write_atomic(path, |w| w.write_all(svg.as_bytes()))
}

/// `[min, max]` of `v` widened by 5 % (or `fallback` when empty or flat).
fn bounds(v: impl Iterator<Item = f64>, fallback: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
        (l.min(x), h.max(x))
    });
    if lo.is_finite() && hi > lo {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else if lo.is_finite() {
        (lo - 0.5, lo + 0.5)
    } else {
        fallback
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp, reason = "the points are exact")]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_exactly_the_undominated_points() {
        let pts = [(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (2.0, 6.0)];
        assert_eq!(pareto_front(&pts), [(1.0, 5.0), (2.0, 3.0), (4.0, 1.0)]);
        // A point dominated on both is dropped; a tie in x keeps the lower y.
        assert_eq!(pareto_front(&[(1.0, 1.0), (1.0, 2.0)]), [(1.0, 1.0)]);
        assert!(pareto_front(&[]).is_empty());
    }

    #[test]
    fn a_figure_is_written_and_an_empty_one_refused() {
        let dir = std::env::temp_dir().join(format!("pareto-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.svg");
        let panel = ParetoPanel {
            label: "TFCMAC".into(),
            points: vec![(100.0, 0.01), (200.0, 0.005)],
            chosen: Some((200.0, 0.005)),
            infeasible: 3,
        };
        pareto_figure(&[panel], "peak |τ| (N·m)", "cost", &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("<svg") && svg.contains("TFCMAC (3 infeasible)"));
        assert!(pareto_figure(&[], "x", "y", &path).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
