//! Drawing routines, generic over the plotters backend: the figure layouts,
//! the panels, decimation and the trace check.

use std::ops::Range;
use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::axes::{SymLog, bounds, decades, format_tick, log_range};
use super::style::{LineStyle, PixelRect, draw_stroke};
use super::text::{Align, Entry, FONT, draw_legend, draw_text, legend_height, text_width};
use super::{ImageFormat, Labelled, fonts};
use crate::SimError;
use crate::engine::Trace;

/// The most points drawn per curve and panel; longer signals are reduced by
/// keeping each bucket's minimum and maximum.
pub const MAX_POINTS: usize = 2000;

/// Pixel size of the six-panel tracking figure.
pub(super) const TRACKING_SIZE: (u32, u32) = (1200, 1100);
/// Pixel size of a two-panel (per-joint) figure.
pub(super) const COMPARISON_SIZE: (u32, u32) = (1200, 800);
/// Pixel size of a one-panel figure.
pub(super) const SINGLE_SIZE: (u32, u32) = (1100, 600);
/// Pixel size of the Lyapunov figure with its parameter-norm panel.
pub(super) const LYAPUNOV_SIZE: (u32, u32) = (1100, 950);

/// Floor of the logarithmic `L₁` axis.
const LOG_FLOOR: f64 = 1e-14;

/// End of the transient drawn on its own panel (s after the first sample).
pub const TRANSIENT: f64 = 0.5;
/// Traces shorter than this many transients are drawn on one panel.
const SPLIT_FACTOR: f64 = 4.0;
/// Quantile of `|e|` at the bottom of the log-`|e|` axis: the deepest dips of
/// an error through zero are drawn at the axis floor instead of stretching
/// the axis over decades that carry no information.
const ERROR_FLOOR_QUANTILE: f64 = 0.01;

const TITLE_SIZE: u32 = 26;
const CAPTION_SIZE: u32 = 19;
const DESC_SIZE: u32 = 16;
const LABEL_SIZE: u32 = 14;
const LEGEND_SIZE: u32 = 16;
const NOTE_SIZE: u32 = 15;

/// Desired signals: black, dashed (drawn over the actual one, so both show
/// where they coincide).
const DESIRED: LineStyle = LineStyle {
    color: RGBColor(0, 0, 0),
    width: 2.0,
    dash: &[9.0, 5.0],
};
/// Actual signals: Okabe–Ito vermillion, solid.
const ACTUAL: LineStyle = LineStyle {
    color: RGBColor(213, 94, 0),
    width: 2.0,
    dash: &[],
};

/// What the Lyapunov figure says about `L₂` (Eq. (26)), under its panels.
pub(super) const L2_NOTE: &str = "L₂ of Eq. (26) is L₁ plus parameter-error terms in P* − P, m* − m \
     and v* − v. The ideal parameters P*, m*, v* are unknown, so L₂ cannot be computed from a \
     trace and is not drawn. The proof (Eqs. (27)–(28), continuous time, μ ≥ |ε + τ_d|) promises \
     dL₂/dt ≤ −αᵀKᵥα ≤ 0: L₂ never increases, hence L₁(t) ≤ L₂(0) and the parameters stay \
     bounded; L₁ itself may rise and fall.";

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
            figure.draw(&root, false).map_err(plot_err)?;
            root.present().map_err(|e| plot_err(e.to_string()))
        }
        ImageFormat::Png => {
            let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                figure.draw(&root, true).map_err(plot_err)?;
                root.present().map_err(|e| plot_err(e.to_string()))?;
            }
            crate::atomic::write_atomic(path, |w| encode_png(w, size, &rgb))
        }
    }
}

/// Encodes an 8-bit RGB buffer as PNG: fast deflate with adaptive
/// filtering, the settings of the `image` crate's encoder that plotters'
/// file backend used, so that figures are the same bytes either way.
fn encode_png(w: &mut dyn std::io::Write, size: (u32, u32), rgb: &[u8]) -> std::io::Result<()> {
    let mut encoder = png::Encoder::new(w, size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::FilterType::Sub);
    encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(rgb)
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}

impl Figure<'_> {
    /// Draws the figure; `raster` is true for the bitmap backend.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> Draw {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        match *self {
            Figure::Tracking { trace, title } => tracking(root, trace, title, raster),
            Figure::PerJoint {
                runs,
                title,
                signal,
            } => per_joint(root, runs, title, signal, raster),
            Figure::Approximation { trace, title } => approximation(root, trace, title, raster),
            Figure::Lyapunov { runs, title } => lyapunov(root, runs, title, raster),
        }
    }
}

/// One curve of a panel: points in data coordinates.
struct Curve {
    points: Vec<(f64, f64)>,
    line: LineStyle,
}

/// How a panel's y axis maps values.
enum Scale {
    Linear,
    /// Logarithmic over `lo..hi` (values are drawn clamped to it).
    Log(f64, f64),
    SymLog(SymLog),
}

/// One panel: caption, y-axis description, x range, scale and curves.
struct Panel {
    caption: String,
    y_desc: String,
    x: (f64, f64),
    scale: Scale,
    curves: Vec<Curve>,
}

/// Draws the title at the top, the legend strip under it and, when given,
/// the note at the bottom; returns the area left for the panels.
fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    entries: &[Entry],
    note: Option<&str>,
    raster: bool,
) -> Result<DrawingArea<DB, Shift>, String> {
    let (w, _) = root.dim_in_pixel();
    draw_text(
        root,
        title,
        (w as i32 / 2, 14),
        TITLE_SIZE,
        BLACK,
        Align::Center,
        raster,
    )?;
    let (_, rest) = root.split_vertically(TITLE_SIZE + 22);
    let legend_h = legend_height(&rest, entries, LEGEND_SIZE)?;
    let (legend, mut body) = rest.split_vertically(legend_h);
    if !entries.is_empty() {
        draw_legend(&legend, entries, LEGEND_SIZE, raster)?;
    }
    if let Some(note) = note {
        let lines = wrap(&body, note, NOTE_SIZE, w.saturating_sub(60))?;
        let line_h = NOTE_SIZE as i32 + 6;
        let h = body.dim_in_pixel().1 as i32 - lines.len() as i32 * line_h - 12;
        let (upper, lower) = body.split_vertically(h.max(0));
        for (k, line) in lines.iter().enumerate() {
            draw_text(
                &lower,
                line,
                (30, 4 + k as i32 * line_h),
                NOTE_SIZE,
                RGBColor(60, 60, 60),
                Align::Left,
                raster,
            )?;
        }
        body = upper;
    }
    Ok(body)
}

/// `text` broken into lines of at most `width` pixels at `size`.
fn wrap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: u32,
    width: u32,
) -> Result<Vec<String>, String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_owned()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && text_width(area, &candidate, size)? > width {
            lines.push(std::mem::replace(&mut line, word.to_owned()));
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    Ok(lines)
}

fn tracking<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    trace: &Trace,
    title: &str,
    raster: bool,
) -> Draw {
    let entries = [
        Entry {
            label: "desired".to_owned(),
            line: DESIRED,
        },
        Entry {
            label: "actual".to_owned(),
            line: ACTUAL,
        },
    ];
    let body = frame(root, title, &entries, None, raster)?;
    let panels = body.split_evenly((3, 2));
    let t = &trace.t;
    let x = time_range(t);
    let j = |signal: &[f64], joint: usize| trace.joint(signal, joint).collect::<Vec<_>>();
    let letters = ["a", "b", "c", "d", "e", "f"];
    for joint in 0..2 {
        let n = joint + 1;
        // The actual signal first, the dashed desired one over it.
        let pair = |actual: &[f64], desired: &[f64]| {
            vec![
                Curve {
                    points: decimate(t, &j(actual, joint)),
                    line: ACTUAL,
                },
                Curve {
                    points: decimate(t, &j(desired, joint)),
                    line: DESIRED,
                },
            ]
        };
        let rows: [(String, String, Vec<Curve>); 3] = [
            (
                format!("Position tracking for link {n}"),
                format!("q{} (rad)", sub(n)),
                pair(&trace.q, &trace.q_des),
            ),
            (
                format!("Speed tracking for link {n}"),
                format!("dq{}/dt (rad/s)", sub(n)),
                pair(&trace.dq, &trace.dq_des),
            ),
            (
                format!("Tracking error for link {n}"),
                format!("e{0} = q{0}d − q{0} (rad)", sub(n)),
                vec![Curve {
                    points: decimate(t, &j(&trace.e, joint)),
                    line: ACTUAL,
                }],
            ),
        ];
        for (row, (caption, y_desc, curves)) in rows.into_iter().enumerate() {
            let idx = row * 2 + joint;
            let panel = Panel {
                caption: format!("({}) {caption}", letters[idx]),
                y_desc,
                x,
                scale: Scale::Linear,
                curves,
            };
            draw_panel(&panels[idx], &panel, raster)?;
        }
    }
    Ok(())
}

/// The legend entries of several runs, in the series styles.
fn run_entries(runs: &[Labelled<'_>]) -> Vec<Entry> {
    runs.iter()
        .enumerate()
        .map(|(i, r)| Entry {
            label: r.label.to_owned(),
            line: LineStyle::series(i),
        })
        .collect()
}

/// The time span `(t0, t_split, t1)` of traces with the times `ts`, with
/// `t_split` the end of the transient panel when they are long enough to
/// split.
fn time_split<'a>(ts: impl Iterator<Item = &'a [f64]>) -> ((f64, f64), Option<f64>) {
    let (t0, t1) = bounds(ts.flat_map(|t| [t[0], t[t.len() - 1]]));
    (
        (t0, t1),
        (t1 - t0 >= SPLIT_FACTOR * TRANSIENT).then_some(t0 + TRANSIENT),
    )
}

/// The samples of the sorted times `t` within `lo..=hi`.
fn window(t: &[f64], lo: f64, hi: f64) -> Range<usize> {
    t.partition_point(|&v| v < lo)..t.partition_point(|&v| v <= hi)
}

/// How the panel after the transient draws a signal.
#[derive(Debug, Clone, Copy)]
enum After {
    /// `|y|` on a logarithmic axis (tracking errors).
    Magnitude,
    /// `y` on a symmetric-logarithmic axis (torques, model terms).
    SymLog,
}

/// One joint's row of a per-joint figure: its curves and how to label them.
struct Row<'a> {
    /// 1-based joint number.
    joint: usize,
    /// What the row shows, for captions (`control torque`).
    what: &'a str,
    /// The signal's symbol with its joint subscript (`τ₁`).
    symbol: String,
    /// Its unit (`rad`, `N·m`).
    unit: &'a str,
    after: After,
    /// Style, sample times and values of each curve, in drawing order.
    curves: Vec<(LineStyle, &'a [f64], Vec<f64>)>,
}

/// Draws `row` into `area`: one linear panel (caption letter `first`) when
/// `split` is `None`, else the transient on a linear panel and the rest,
/// twice as wide, per [`Row::after`] (letters `first` and the next).
fn joint_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    row: &Row<'_>,
    span: (f64, f64),
    split: Option<f64>,
    first: usize,
    raster: bool,
) -> Draw {
    let (n, what, sym, unit) = (row.joint, row.what, &row.symbol, row.unit);
    let linear = |lo: f64, hi: f64| -> Vec<Curve> {
        row.curves
            .iter()
            .map(|(line, t, y)| {
                let w = window(t, lo, hi);
                Curve {
                    points: decimate(&t[w.clone()], &y[w]),
                    line: *line,
                }
            })
            .collect()
    };
    let y_desc = format!("{sym} ({unit})");
    let Some(ts) = split else {
        let panel = Panel {
            caption: format!("({}) Joint {n}: {what}", letter(first)),
            y_desc,
            x: span,
            scale: Scale::Linear,
            curves: linear(span.0, span.1),
        };
        return draw_panel(area, &panel, raster);
    };
    let (w, _) = area.dim_in_pixel();
    let (left, right) = area.split_horizontally(w / 3);
    let transient = Panel {
        caption: format!(
            "({}) Joint {n}: {what}, {}–{} s",
            letter(first),
            format_tick(span.0),
            format_tick(ts)
        ),
        y_desc: y_desc.clone(),
        x: (span.0, ts),
        scale: Scale::Linear,
        curves: linear(span.0, ts),
    };
    draw_panel(&left, &transient, raster)?;
    let after = (ts, span.1);
    let windows: Vec<(LineStyle, &[f64], &[f64])> = row
        .curves
        .iter()
        .map(|(line, t, y)| {
            let w = window(t, after.0, after.1);
            (*line, &t[w.clone()], &y[w])
        })
        .collect();
    let pooled: Vec<f64> = windows
        .iter()
        .flat_map(|(_, _, y)| y.iter().copied())
        .collect();
    let rest = match row.after {
        After::Magnitude => {
            let mags: Vec<f64> = pooled.iter().map(|v| v.abs()).collect();
            let (lo, hi) = log_range(&mags, ERROR_FLOOR_QUANTILE, LOG_FLOOR);
            Panel {
                caption: format!(
                    "({}) Joint {n}: |{sym}| after {} s, log axis",
                    letter(first + 1),
                    format_tick(ts)
                ),
                y_desc: format!("|{sym}| ({unit})"),
                x: after,
                scale: Scale::Log(lo, hi),
                curves: windows
                    .iter()
                    .map(|(line, t, y)| Curve {
                        points: decimate(t, &y.iter().map(|v| v.abs()).collect::<Vec<_>>()),
                        line: *line,
                    })
                    .collect(),
            }
        }
        After::SymLog => {
            let axis = SymLog::fit(&pooled);
            Panel {
                caption: format!(
                    "({}) Joint {n}: {sym} after {} s, symmetric log axis (linear within ±{} {unit})",
                    letter(first + 1),
                    format_tick(ts),
                    format_tick(axis.scale())
                ),
                y_desc,
                x: after,
                scale: Scale::SymLog(axis),
                curves: windows
                    .iter()
                    .map(|(line, t, y)| Curve {
                        points: decimate(t, y),
                        line: *line,
                    })
                    .collect(),
            }
        }
    };
    draw_panel(&right, &rest, raster)
}

fn per_joint<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[Labelled<'_>],
    title: &str,
    signal: Signal,
    raster: bool,
) -> Draw {
    let body = frame(root, title, &run_entries(runs), None, raster)?;
    let dof = runs[0].trace.dof;
    let areas = body.split_evenly((dof, 1));
    let (span, split) = time_split(runs.iter().map(|r| r.trace.t.as_slice()));
    let per_row = if split.is_some() { 2 } else { 1 };
    for (joint, area) in areas.iter().enumerate() {
        let n = joint + 1;
        let (what, symbol, unit, after) = match signal {
            Signal::Error => (
                "tracking error",
                format!("e{}", sub(n)),
                "rad",
                After::Magnitude,
            ),
            Signal::Torque => (
                "control torque",
                format!("τ{}", sub(n)),
                "N·m",
                After::SymLog,
            ),
        };
        let row = Row {
            joint: n,
            what,
            symbol,
            unit,
            after,
            curves: runs
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let d = match signal {
                        Signal::Error => &r.trace.e,
                        Signal::Torque => &r.trace.tau,
                    };
                    (
                        LineStyle::series(i),
                        r.trace.t.as_slice(),
                        r.trace.joint(d, joint).collect(),
                    )
                })
                .collect(),
        };
        joint_row(area, &row, span, split, per_row * joint, raster)?;
    }
    Ok(())
}

fn approximation<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    trace: &Trace,
    title: &str,
    raster: bool,
) -> Draw {
    let entries = [
        Entry {
            label: "f* (true model term)".to_owned(),
            line: DESIRED,
        },
        Entry {
            label: "f\u{302} (approximator output)".to_owned(),
            line: ACTUAL,
        },
    ];
    let body = frame(root, title, &entries, None, raster)?;
    let areas = body.split_evenly((trace.dof, 1));
    let t = trace.t.as_slice();
    let (span, split) = time_split(std::iter::once(t));
    let per_row = if split.is_some() { 2 } else { 1 };
    for (joint, area) in areas.iter().enumerate() {
        let n = joint + 1;
        let row = Row {
            joint: n,
            what: "approximation of f*",
            symbol: format!("f{}", sub(n)),
            unit: "N·m",
            after: After::SymLog,
            // The approximator output first, the dashed true term over it.
            curves: vec![
                (ACTUAL, t, trace.joint(&trace.f_hat, joint).collect()),
                (DESIRED, t, trace.joint(&trace.f_star, joint).collect()),
            ],
        };
        joint_row(area, &row, span, split, per_row * joint, raster)?;
    }
    Ok(())
}

/// Whether the Lyapunov figure of `runs` has the parameter-norm panel.
pub(super) fn has_param_panel(runs: &[Labelled<'_>]) -> bool {
    runs.iter()
        .any(|r| r.trace.param_norm.len() == r.trace.len() && !r.trace.param_norm.is_empty())
}

fn lyapunov<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[Labelled<'_>],
    title: &str,
    raster: bool,
) -> Draw {
    let body = frame(root, title, &run_entries(runs), Some(L2_NOTE), raster)?;
    let x = bounds(runs.iter().flat_map(|r| r.trace.t.iter().copied()));
    let with_theta = has_param_panel(runs);
    let areas = if with_theta {
        body.split_evenly((2, 1))
    } else {
        vec![body]
    };
    let l1: Vec<f64> = runs
        .iter()
        .flat_map(|r| r.trace.l1.iter().copied())
        .collect();
    let (lo, hi) = bounds(l1.iter().map(|v| v.max(LOG_FLOOR)));
    let (lo, hi) = decades(lo.max(LOG_FLOOR), hi.max(LOG_FLOOR));
    let panel = Panel {
        caption: format!(
            "{}L₁ = ½ αᵀMα (Eq. (8)), log axis",
            if with_theta { "(a) " } else { "" }
        ),
        y_desc: "L₁ (J)".to_owned(),
        x,
        scale: Scale::Log(lo, hi),
        curves: runs
            .iter()
            .enumerate()
            .map(|(i, r)| Curve {
                points: decimate(&r.trace.t, &r.trace.l1),
                line: LineStyle::series(i),
            })
            .collect(),
    };
    draw_panel(&areas[0], &panel, raster)?;
    if with_theta {
        let with: Vec<(usize, &Trace)> = runs
            .iter()
            .enumerate()
            .filter(|(_, r)| r.trace.param_norm.len() == r.trace.len())
            .map(|(i, r)| (i, r.trace))
            .collect();
        let norms: Vec<f64> = with
            .iter()
            .flat_map(|(_, t)| t.param_norm.iter().copied())
            .collect();
        let (lo, hi) = log_range(&norms, 0.0, LOG_FLOOR);
        let panel = Panel {
            caption: "(b) ‖θ(t)‖, norm of the adaptive parameters (bounded if L₂ never increases), log axis"
                .to_owned(),
            y_desc: "‖θ‖".to_owned(),
            x,
            scale: Scale::Log(lo, hi),
            curves: with
                .iter()
                .map(|&(i, t)| Curve {
                    points: decimate(&t.t, &t.param_norm),
                    line: LineStyle::series(i),
                })
                .collect(),
        };
        draw_panel(&areas[1], &panel, raster)?;
    }
    Ok(())
}

/// Draws one panel: its caption above, then the chart.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    raster: bool,
) -> Draw {
    let (w, _) = area.dim_in_pixel();
    draw_text(
        area,
        &panel.caption,
        (w as i32 / 2, 6),
        CAPTION_SIZE,
        BLACK,
        Align::Center,
        raster,
    )?;
    let (_, plot) = area.split_vertically(CAPTION_SIZE + 14);
    let (x0, x1) = panel.x;
    let mut builder = ChartBuilder::on(&plot);
    builder
        .margin(6)
        .margin_right(22)
        .x_label_area_size(42)
        .y_label_area_size(82);
    let err = |e: plotters::drawing::DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    match &panel.scale {
        Scale::Linear => {
            let (y0, y1) = bounds(
                panel
                    .curves
                    .iter()
                    .flat_map(|c| c.points.iter().map(|p| p.1)),
            );
            let pad = 0.06 * (y1 - y0);
            let chart = builder
                .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
                .map_err(err)?;
            finish(chart, panel, &|v: &f64| format_tick(*v), |y| y, raster)
        }
        Scale::Log(lo, hi) => {
            let (lo, hi) = (*lo, *hi);
            let chart = builder
                .build_cartesian_2d(x0..x1, (lo..hi).log_scale())
                .map_err(err)?;
            finish(
                chart,
                panel,
                &|v: &f64| format!("{v:.0e}"),
                move |y| y.clamp(lo, hi),
                raster,
            )
        }
        Scale::SymLog(axis) => {
            let chart = builder.build_cartesian_2d(x0..x1, *axis).map_err(err)?;
            finish(chart, panel, &|v: &f64| format_tick(*v), |y| y, raster)
        }
    }
}

/// Draws the mesh and the curves of `panel` into `chart`; `clamp` maps a
/// value into the drawable range of the y axis.
fn finish<DB, Y>(
    mut chart: ChartContext<'_, DB, Cartesian2d<RangedCoordf64, Y>>,
    panel: &Panel,
    y_format: &dyn Fn(&f64) -> String,
    clamp: impl Fn(f64) -> f64,
    raster: bool,
) -> Draw
where
    DB: DrawingBackend,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(panel.y_desc.as_str())
        .axis_desc_style((FONT, DESC_SIZE))
        .label_style((FONT, LABEL_SIZE))
        .x_label_formatter(&|v| format_tick(*v))
        .y_label_formatter(y_format)
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(200, 200, 200))
        .draw()
        .map_err(|e| e.to_string())?;
    let area = chart.plotting_area().strip_coord_spec();
    let (xr, yr) = area.get_pixel_range();
    let clip: PixelRect = (xr, yr);
    for curve in &panel.curves {
        let pixels: Vec<(f64, f64)> = curve
            .points
            .iter()
            .map(|&(t, y)| {
                let (px, py) = chart.backend_coord(&(t, clamp(y)));
                (f64::from(px), f64::from(py))
            })
            .collect();
        draw_stroke(&area, &pixels, curve.line, raster, &clip)?;
    }
    Ok(())
}

fn sub(n: usize) -> char {
    const SUB: [char; 10] = ['₀', '₁', '₂', '₃', '₄', '₅', '₆', '₇', '₈', '₉'];
    SUB.get(n).copied().unwrap_or('ₙ')
}

fn letter(i: usize) -> char {
    (b'a' + (i % 26) as u8) as char
}

fn time_range(t: &[f64]) -> (f64, f64) {
    bounds(t.iter().copied())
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
    for (name, data) in [("l1", &trace.l1), ("param_norm", &trace.param_norm)] {
        if data.len() != n && !data.is_empty() {
            return Err(format!(
                "signal `{name}` has {} values, expected {n} (one per sample)",
                data.len()
            ));
        }
    }
    let all: [(&str, &[f64]); 12] = [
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
        ("param_norm", &trace.param_norm),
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
