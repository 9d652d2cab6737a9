//! Drawing routines, generic over the plotters backend.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{ImageFormat, Labelled, fonts};
use crate::SimError;
use crate::engine::Trace;

/// The most points drawn per curve; longer signals are reduced by keeping
/// each bucket's minimum and maximum.
pub const MAX_POINTS: usize = 2000;

/// Pixel size of the six-panel tracking figure.
pub(super) const TRACKING_SIZE: (u32, u32) = (1200, 1100);
/// Pixel size of a two-panel (per-joint) figure.
pub(super) const COMPARISON_SIZE: (u32, u32) = (1200, 800);
/// Pixel size of a one-panel figure.
pub(super) const SINGLE_SIZE: (u32, u32) = (1100, 600);

/// Floor of the logarithmic `L₁` axis.
const LOG_FLOOR: f64 = 1e-14;

const FONT: &str = "sans-serif";
const TITLE_SIZE: u32 = 26;
const CAPTION_SIZE: u32 = 20;
const DESC_SIZE: u32 = 16;
const LABEL_SIZE: u32 = 14;
const LEGEND_SIZE: u32 = 15;

/// Colours for several schemes (colour-blind friendly, Okabe–Ito).
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];
const DESIRED: RGBColor = RGBColor(0, 0, 0);
const ACTUAL: RGBColor = RGBColor(213, 40, 40);

type Draw = Result<(), String>;

/// The per-joint signals drawn for several runs.
#[derive(Debug, Clone, Copy)]
pub(super) enum Signal {
    /// Tracking error `e`.
    Error,
    /// Control torque `τ`.
    Torque,
}

/// A figure to draw.
pub(super) enum Figure<'a> {
    Tracking {
        trace: &'a Trace,
        title: &'a str,
    },
    PerJoint {
        runs: &'a [Labelled<'a>],
        title: &'a str,
        signal: Signal,
    },
    Approximation {
        trace: &'a Trace,
        title: &'a str,
    },
    Lyapunov {
        runs: &'a [Labelled<'a>],
        title: &'a str,
    },
}

/// Writes `figure` into `path` in the format named by its extension.
pub(super) fn render(path: &Path, size: (u32, u32), figure: &Figure<'_>) -> Result<(), SimError> {
    let format = ImageFormat::from_path(path)?;
    let plot_err = |message: String| SimError::Plot {
        path: path.to_path_buf(),
        message,
    };
    if !fonts::ensure_registered() {
        return Err(plot_err("the bundled font could not be parsed".to_owned()));
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| SimError::Io {
            path: parent.to_path_buf(),
            source,
        })?;
    }
    match format {
        ImageFormat::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            figure.draw(&root).map_err(plot_err)?;
            root.present().map_err(|e| plot_err(e.to_string()))
        }
        ImageFormat::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            figure.draw(&root).map_err(plot_err)?;
            root.present().map_err(|e| plot_err(e.to_string()))
        }
    }
}

impl Figure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Draw {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        match *self {
            Figure::Tracking { trace, title } => tracking(root, trace, title),
            Figure::PerJoint {
                runs,
                title,
                signal,
            } => per_joint(root, runs, title, signal),
            Figure::Approximation { trace, title } => approximation(root, trace, title),
            Figure::Lyapunov { runs, title } => lyapunov(root, runs, title),
        }
    }
}

/// One curve of a panel.
struct Curve {
    label: String,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    width: u32,
}

impl Curve {
    fn new(label: impl Into<String>, t: &[f64], y: Vec<f64>, color: RGBColor, width: u32) -> Self {
        Self {
            label: label.into(),
            points: decimate(t, &y),
            color,
            width,
        }
    }
}

fn tracking<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, trace: &Trace, title: &str) -> Draw {
    let body = root
        .titled(title, (FONT, TITLE_SIZE))
        .map_err(|e| e.to_string())?;
    let panels = body.split_evenly((3, 2));
    let t = &trace.t;
    let j = |signal: &[f64], joint: usize| trace.joint(signal, joint).collect::<Vec<_>>();
    let letters = ["a", "b", "c", "d", "e", "f"];
    for joint in 0..2 {
        let n = joint + 1;
        let rows: [(String, String, Vec<Curve>); 3] = [
            (
                format!("Position tracking for link {n}"),
                format!("q{} (rad)", sub(n)),
                vec![
                    Curve::new("desired", t, j(&trace.q_des, joint), DESIRED, 2),
                    Curve::new("actual", t, j(&trace.q, joint), ACTUAL, 2),
                ],
            ),
            (
                format!("Speed tracking for link {n}"),
                format!("dq{}/dt (rad/s)", sub(n)),
                vec![
                    Curve::new("desired", t, j(&trace.dq_des, joint), DESIRED, 2),
                    Curve::new("actual", t, j(&trace.dq, joint), ACTUAL, 2),
                ],
            ),
            (
                format!("Tracking error for link {n}"),
                format!("e{0} = q{0}d − q{0} (rad)", sub(n)),
                vec![Curve::new("error", t, j(&trace.e, joint), ACTUAL, 2)],
            ),
        ];
        for (row, (caption, y_desc, curves)) in rows.into_iter().enumerate() {
            let idx = row * 2 + joint;
            let caption = format!("({}) {caption}", letters[idx]);
            panel(&panels[idx], &caption, &y_desc, &curves)?;
        }
    }
    Ok(())
}

fn per_joint<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[Labelled<'_>],
    title: &str,
    signal: Signal,
) -> Draw {
    let body = root
        .titled(title, (FONT, TITLE_SIZE))
        .map_err(|e| e.to_string())?;
    let dof = runs[0].trace.dof;
    let panels = body.split_evenly((dof, 1));
    for (joint, area) in panels.iter().enumerate() {
        let n = joint + 1;
        let (caption, y_desc) = match signal {
            Signal::Error => (
                format!("({}) Tracking error for joint {n}", letter(joint)),
                format!("e{} (rad)", sub(n)),
            ),
            Signal::Torque => (
                format!("({}) Control torque for joint {n}", letter(joint)),
                format!("τ{} (N·m)", sub(n)),
            ),
        };
        let curves: Vec<Curve> = runs
            .iter()
            .enumerate()
            .map(|(i, run)| {
                let data = match signal {
                    Signal::Error => &run.trace.e,
                    Signal::Torque => &run.trace.tau,
                };
                let y = run.trace.joint(data, joint).collect();
                // Torques chatter: thin lines keep the bitmap backend's
                // wide-line miter joins from spiking past the axes.
                let width = match signal {
                    Signal::Error => 2,
                    Signal::Torque => 1,
                };
                Curve::new(
                    run.label,
                    &run.trace.t,
                    y,
                    PALETTE[i % PALETTE.len()],
                    width,
                )
            })
            .collect();
        panel(area, &caption, &y_desc, &curves)?;
    }
    Ok(())
}

fn approximation<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    trace: &Trace,
    title: &str,
) -> Draw {
    let body = root
        .titled(title, (FONT, TITLE_SIZE))
        .map_err(|e| e.to_string())?;
    let panels = body.split_evenly((trace.dof, 1));
    for (joint, area) in panels.iter().enumerate() {
        let n = joint + 1;
        let curves = [
            Curve::new(
                format!("f*{} (true model term)", sub(n)),
                &trace.t,
                trace.joint(&trace.f_star, joint).collect(),
                DESIRED,
                2,
            ),
            Curve::new(
                format!("fˆ{} (approximator output)", sub(n)),
                &trace.t,
                trace.joint(&trace.f_hat, joint).collect(),
                ACTUAL,
                2,
            ),
        ];
        let caption = format!("({}) Approximation of f* for joint {n}", letter(joint));
        panel(area, &caption, &format!("f{} (N·m)", sub(n)), &curves)?;
    }
    Ok(())
}

fn lyapunov<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[Labelled<'_>],
    title: &str,
) -> Draw {
    let curves: Vec<Curve> = runs
        .iter()
        .enumerate()
        .map(|(i, run)| {
            let y = run.trace.l1.iter().map(|&v| v.max(LOG_FLOOR)).collect();
            // Width 1: on a log axis the dips are sharp V's, and the bitmap
            // backend's wide-line miter joins would spike past the axis.
            Curve::new(run.label, &run.trace.t, y, PALETTE[i % PALETTE.len()], 1)
        })
        .collect();
    let (x0, x1) = x_bounds(&curves);
    let (lo, hi) = y_bounds(&curves);
    let lo = lo.max(LOG_FLOOR);
    let hi = hi.max(lo * 10.0);
    // Whole decades around the data.
    let (lo, hi) = (
        10f64.powf(lo.log10().floor()),
        10f64.powf(hi.log10().ceil()),
    );
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, TITLE_SIZE))
        .margin(12)
        .margin_right(26)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, (lo..hi).log_scale())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("L₁ = ½ αᵀMα (J)")
        .axis_desc_style((FONT, DESC_SIZE))
        .label_style((FONT, LABEL_SIZE))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|e| e.to_string())?;
    for curve in &curves {
        let color = curve.color;
        chart
            .draw_series(LineSeries::new(
                curve.points.iter().copied(),
                color.stroke_width(curve.width),
            ))
            .map_err(|e| e.to_string())?
            .label(curve.label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
    }
    legend(&mut chart)
}

/// One linear panel with a caption, axis descriptions and a legend.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    curves: &[Curve],
) -> Draw {
    let (x0, x1) = x_bounds(curves);
    let (y0, y1) = y_bounds(curves);
    let pad = 0.08 * (y1 - y0);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, CAPTION_SIZE))
        .margin(10)
        .margin_right(26)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_desc)
        .axis_desc_style((FONT, DESC_SIZE))
        .label_style((FONT, LABEL_SIZE))
        .y_label_formatter(&|v| format_tick(*v))
        .draw()
        .map_err(|e| e.to_string())?;
    for curve in curves {
        let color = curve.color;
        chart
            .draw_series(LineSeries::new(
                curve.points.iter().copied(),
                color.stroke_width(curve.width),
            ))
            .map_err(|e| e.to_string())?
            .label(curve.label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
    }
    legend(&mut chart)
}

fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Draw {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.6))
        .label_font((FONT, LEGEND_SIZE))
        .draw()
        .map_err(|e| e.to_string())
}

/// Tick labels: plain decimals in a sensible range, scientific otherwise.
fn format_tick(v: f64) -> String {
    let a = v.abs();
    // Ticks near zero carry rounding noise (1.4e-17): they are zero.
    if a < 1e-12 {
        "0".to_owned()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_owned()
    }
}

fn sub(n: usize) -> char {
    const SUB: [char; 10] = ['₀', '₁', '₂', '₃', '₄', '₅', '₆', '₇', '₈', '₉'];
    SUB.get(n).copied().unwrap_or('ₙ')
}

fn letter(i: usize) -> char {
    (b'a' + (i % 26) as u8) as char
}

fn x_bounds(curves: &[Curve]) -> (f64, f64) {
    bounds(curves.iter().flat_map(|c| c.points.iter().map(|p| p.0)))
}

fn y_bounds(curves: &[Curve]) -> (f64, f64) {
    bounds(curves.iter().flat_map(|c| c.points.iter().map(|p| p.1)))
}

/// Smallest and largest value, widened when they coincide so that a range is
/// never empty.
fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let w = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - w, hi + w);
    }
    (lo, hi)
}

/// At most [`MAX_POINTS`] points of `(t, y)`: each bucket of consecutive
/// samples contributes its minimum and its maximum, in time order.
pub(super) fn decimate(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= MAX_POINTS {
        return t.iter().copied().zip(y.iter().copied()).take(n).collect();
    }
    let buckets = MAX_POINTS / 2;
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let mut start = 0;
    while start < n {
        let end = (start + size).min(n);
        let (mut imin, mut imax) = (start, start);
        for i in start..end {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((t[a], y[a]));
        if b != a {
            out.push((t[b], y[b]));
        }
        start = end;
    }
    out
}

/// Why `trace` cannot be drawn, if it cannot.
pub(super) fn check_trace(trace: &Trace) -> Result<(), String> {
    let n = trace.len();
    let dof = trace.dof;
    if dof == 0 {
        return Err("the trace has dof = 0".to_owned());
    }
    if n == 0 {
        return Err("the trace has no samples".to_owned());
    }
    let want = n * dof;
    let joint_signals: [(&str, &[f64], bool); 9] = [
        ("q", &trace.q, false),
        ("dq", &trace.dq, false),
        ("q_des", &trace.q_des, false),
        ("dq_des", &trace.dq_des, false),
        ("e", &trace.e, false),
        ("alpha", &trace.alpha, false),
        ("tau", &trace.tau, false),
        ("f_hat", &trace.f_hat, true),
        ("f_star", &trace.f_star, true),
    ];
    for (name, data, optional) in joint_signals {
        if data.len() != want && !(optional && data.is_empty()) {
            return Err(format!(
                "signal `{name}` has {} values, expected {want} ({n} samples × {dof} joints)",
                data.len()
            ));
        }
    }
    if trace.l1.len() != n && !trace.l1.is_empty() {
        return Err(format!(
            "signal `l1` has {} values, expected {n} (one per sample)",
            trace.l1.len()
        ));
    }
    let all: [(&str, &[f64]); 11] = [
        ("t", &trace.t),
        ("q", &trace.q),
        ("dq", &trace.dq),
        ("q_des", &trace.q_des),
        ("dq_des", &trace.dq_des),
        ("e", &trace.e),
        ("alpha", &trace.alpha),
        ("tau", &trace.tau),
        ("f_hat", &trace.f_hat),
        ("f_star", &trace.f_star),
        ("l1", &trace.l1),
    ];
    for (name, data) in all {
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(format!("signal `{name}` is not finite at index {i}"));
        }
    }
    if let Some(k) = trace.t.windows(2).position(|w| w[1] < w[0]) {
        return Err(format!(
            "sample times decrease at sample {}: {} after {}",
            k + 1,
            trace.t[k + 1],
            trace.t[k]
        ));
    }
    Ok(())
}
