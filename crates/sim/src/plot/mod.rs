//! Figures from traces, as SVG and PNG.
//!
//! Every figure is drawn by one generic routine into either backend, so the
//! SVG and the PNG of a figure show the same thing. Text is laid out (and,
//! for PNG, rasterised) with the DejaVu Sans font bundled in `plot/fonts/`
//! through `ab_glyph`: no system font library (fontconfig, freetype) is
//! needed at build or run time.
//!
//! The figures:
//!
//! * [`tracking_figure`]: the six panels of the paper's Figs. 4–7 — position
//!   tracking, speed tracking and tracking error for links 1 and 2, desired
//!   against actual;
//! * [`error_comparison_figure`]: the paper's Fig. 8 — the tracking error of
//!   several schemes on common axes, per joint;
//! * [`torque_figure`]: the control torques `τ₁`, `τ₂` of several schemes;
//! * [`approximation_figure`]: the approximator output `f̂` against the true
//!   model term `f*`, per joint;
//! * [`lyapunov_figure`]: `L₁(t) = ½ αᵀ M α` of several schemes on a log
//!   axis, the norm of their adaptive parameters, and a note on `L₂`.
//!
//! # How the figures are made readable
//!
//! * **Transient and steady state.** The comparison figures and the
//!   approximation figure split each joint's row in time: the first [`TRANSIENT`] seconds on a linear axis at
//!   full scale (the peaks are read off in their units), the rest on its own
//!   panel, twice as wide. The torque's (and `f̂`/`f*`'s) second panel has a
//!   *symmetric-logarithmic* axis (`sign(τ) · log₁₀(1 + |τ|/c)`, `c` a decade
//!   below the median `|τ|`): after the start-up spikes, a disturbance can
//!   still drive one controller to hundreds of N·m (CMAC at 4 s in the
//!   paper's scenario), which on any linear axis flattens the steady torques
//!   of tens of N·m again; the symmetric-log axis shows both, keeps the sign,
//!   and passes through zero without a break. Fig. 8's second panel draws
//!   `|e|` on a logarithmic axis, where the sub-millimetre differences that
//!   decide the ranking are decades apart; the bottom of the axis is the
//!   decade of the 1 % quantile of `|e|`, so the momentary dips of `|e|`
//!   through zero are drawn at the floor rather than stretching the axis.
//!   Traces shorter than four transients are drawn on one linear panel.
//! * **Telling series apart.** One palette (Okabe–Ito, colour-blind safe)
//!   and a distinct dash pattern per series, so the series can be told apart
//!   in greyscale, and a curve under another still shows through its gaps;
//!   the legend is a strip under the title, never over the data.
//! * **Lines without gaps.** plotters' bitmap line routines leave gaps
//!   (see `style.rs`); PNG curves are rasterised by this module instead.
//! * **`f̂`.** Written with the combining circumflex; in PNG the accent is
//!   drawn over the letter (see `text.rs`), because the bitmap text path
//!   cannot place combining marks.
//! * **`L₂`.** The Lyapunov function of the proof, `L₂` of Eq. (26), adds
//!   parameter-error terms in the unknown ideal parameters to `L₁`: it
//!   cannot be computed from a trace. The figure says so in a note and
//!   shows what can be checked: `L₁` and the boundedness of `‖θ‖`.
//!
//! Long traces are reduced to at most [`MAX_POINTS`] points per curve and
//! panel by keeping the minimum and the maximum of each bucket of samples,
//! so peaks and transients survive while the files stay small.
//!
//! Trace files: [`read_trace_file`] reads a CSV for drawing (a failed run's
//! `NAME.partial.csv` up to its last finite sample); [`plot_trace_file`]
//! draws one run's figures, [`comparison_figures`] overlay several runs.

mod axes;
pub mod boxplot;
mod draw;
mod fonts;
mod input;
pub mod pareto;
mod style;
mod text;

use std::path::{Path, PathBuf};

pub use draw::{MAX_POINTS, TRANSIENT};
pub use input::{NonFinite, PARTIAL_SUFFIX, TraceFile, first_non_finite, read_trace_file};

use crate::SimError;
use crate::engine::Trace;

/// An output image format, chosen from a file's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ImageFormat {
    /// Scalable vector graphics (`.svg`); text stays text.
    Svg,
    /// Portable network graphics (`.png`), rasterised with the bundled font.
    Png,
}

impl ImageFormat {
    /// Both formats, in the order figures are written.
    pub const ALL: [ImageFormat; 2] = [ImageFormat::Svg, ImageFormat::Png];

    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Svg => "svg",
            ImageFormat::Png => "png",
        }
    }

    /// The format named by `path`'s extension (`svg` or `png`, any case).
    pub fn from_path(path: &Path) -> Result<Self, SimError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("svg") => Ok(ImageFormat::Svg),
            Some("png") => Ok(ImageFormat::Png),
            _ => Err(SimError::Plot {
                path: path.to_path_buf(),
                message: "unsupported figure extension: expected `.svg` or `.png`".to_owned(),
            }),
        }
    }
}

/// A trace with the name it has in legends (for example `"TFCMAC"`).
#[derive(Debug, Clone, Copy)]
pub struct Labelled<'a> {
    /// Legend entry.
    pub label: &'a str,
    /// The recorded run.
    pub trace: &'a Trace,
}

impl<'a> Labelled<'a> {
    /// Pairs a trace with its legend entry.
    pub fn new(label: &'a str, trace: &'a Trace) -> Self {
        Self { label, trace }
    }
}

/// Checks that `trace` can be drawn: at least one sample, `dof ≥ 1`, every
/// sample-major signal of length `len · dof` (`f_hat` and `f_star` may be
/// empty), `l1` of length `len` (or empty), times finite and increasing,
/// and all values finite. `path` names the figure in the error.
pub fn check_trace(trace: &Trace, path: &Path) -> Result<(), SimError> {
    draw::check_trace(trace).map_err(|message| SimError::Plot {
        path: path.to_path_buf(),
        message,
    })
}

/// Draws the six-panel tracking figure of one run (the paper's Figs. 4–7)
/// into `path` (`.svg` or `.png`): (a)/(b) position tracking of links 1 and
/// 2, (c)/(d) speed tracking, (e)/(f) tracking error; desired against actual.
///
/// The trace must have at least two joints; only joints 1 and 2 are drawn.
pub fn tracking_figure(trace: &Trace, title: &str, path: &Path) -> Result<(), SimError> {
    check_trace(trace, path)?;
    need_joints(trace, 2, path)?;
    draw::render(
        path,
        draw::TRACKING_SIZE,
        &draw::Figure::Tracking { trace, title },
    )
}

/// Draws the tracking error of several runs on common axes (the paper's
/// Fig. 8) into `path`: per joint, the first [`TRANSIENT`] seconds of `e` on
/// a linear axis and `|e|` after it on a logarithmic one (one linear panel
/// for traces shorter than four transients).
pub fn error_comparison_figure(
    runs: &[Labelled<'_>],
    title: &str,
    path: &Path,
) -> Result<(), SimError> {
    check_runs(runs, path)?;
    draw::render(
        path,
        draw::COMPARISON_SIZE,
        &draw::Figure::PerJoint {
            runs,
            title,
            signal: draw::Signal::Error,
        },
    )
}

/// Draws the control torques of several runs into `path`: per joint, the
/// first [`TRANSIENT`] seconds on a linear axis and the rest on a
/// symmetric-logarithmic one (one linear panel for traces shorter than four
/// transients).
pub fn torque_figure(runs: &[Labelled<'_>], title: &str, path: &Path) -> Result<(), SimError> {
    check_runs(runs, path)?;
    draw::render(
        path,
        draw::COMPARISON_SIZE,
        &draw::Figure::PerJoint {
            runs,
            title,
            signal: draw::Signal::Torque,
        },
    )
}

/// Draws the approximator output `f̂` against the true model term `f*` of one
/// run into `path`, per joint split as [`torque_figure`] is. Fails with [`SimError::Plot`] when
/// the trace records no `f̂` or no `f*`.
pub fn approximation_figure(trace: &Trace, title: &str, path: &Path) -> Result<(), SimError> {
    check_trace(trace, path)?;
    if trace.f_hat.is_empty() || trace.f_star.is_empty() {
        return Err(SimError::Plot {
            path: path.to_path_buf(),
            message: "the trace records no approximator output f_hat or no model term f_star"
                .to_owned(),
        });
    }
    draw::render(
        path,
        draw::COMPARISON_SIZE,
        &draw::Figure::Approximation { trace, title },
    )
}

/// Draws the Lyapunov function `L₁(t)` of several runs on a logarithmic axis
/// into `path`, with a note on why `L₂` (Eq. (26)) is not drawn and what the
/// proof promises; values at or below `1e-14` are drawn at the axis floor.
/// When some trace records `param_norm`, a second panel shows `‖θ(t)‖` of
/// those runs (the proof's `L₂` never increasing implies it stays bounded).
pub fn lyapunov_figure(runs: &[Labelled<'_>], title: &str, path: &Path) -> Result<(), SimError> {
    check_runs(runs, path)?;
    if let Some(run) = runs.iter().find(|r| r.trace.l1.is_empty()) {
        return Err(SimError::Plot {
            path: path.to_path_buf(),
            message: format!("the trace `{}` records no L1 signal", run.label),
        });
    }
    let size = if draw::has_param_panel(runs) {
        draw::LYAPUNOV_SIZE
    } else {
        draw::SINGLE_SIZE
    };
    draw::render(path, size, &draw::Figure::Lyapunov { runs, title })
}

/// Writes every figure that one run supports into `out_dir`, in both
/// formats, with file names starting `stem`: `STEM-tracking`, `STEM-torque`,
/// `STEM-lyapunov` (when `L₁` is recorded) and `STEM-approximation` (when
/// both `f̂` and `f*` are). Returns the files written.
pub fn run_figures(
    trace: &Trace,
    label: &str,
    stem: &str,
    out_dir: &Path,
) -> Result<Vec<PathBuf>, SimError> {
    check_trace(trace, out_dir)?;
    create_dir(out_dir)?;
    let run = [Labelled::new(label, trace)];
    let mut written = Vec::new();
    for format in ImageFormat::ALL {
        let file = |kind: &str| out_dir.join(format!("{stem}-{kind}.{}", format.extension()));
        let p = file("tracking");
        tracking_figure(trace, &format!("{label}: tracking"), &p)?;
        written.push(p);
        let p = file("torque");
        torque_figure(&run, &format!("{label}: control torque"), &p)?;
        written.push(p);
        if !trace.l1.is_empty() {
            let p = file("lyapunov");
            lyapunov_figure(&run, &format!("{label}: Lyapunov function L₁"), &p)?;
            written.push(p);
        }
        if !trace.f_hat.is_empty() && !trace.f_star.is_empty() {
            let p = file("approximation");
            approximation_figure(
                trace,
                &format!("{label}: approximation f\u{302} against f*"),
                &p,
            )?;
            written.push(p);
        }
    }
    Ok(written)
}

/// Draws the standard figures for the trace stored in the CSV file
/// `trace_csv` into `out_dir` and returns the files written (see
/// [`run_figures`]; the file stem and legend are the CSV's file stem). The
/// file is read by [`read_trace_file`]: a `NAME.partial.csv` is drawn up to
/// its last finite sample, any other non-finite value is an error.
pub fn plot_trace_file(trace_csv: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    let file = read_trace_file(trace_csv)?;
    run_figures(&file.trace, &file.label, &file.label, out_dir)
}

/// Overlays several runs on common axes in `out_dir`, in both formats, with
/// file names starting `stem`: `STEM-errors` (as Fig. 8), `STEM-torque` and,
/// when every run records `L₁`, `STEM-lyapunov`. The runs must have the same
/// number of joints. Returns the files written.
pub fn comparison_figures(
    runs: &[Labelled<'_>],
    stem: &str,
    out_dir: &Path,
) -> Result<Vec<PathBuf>, SimError> {
    check_runs(runs, out_dir)?;
    create_dir(out_dir)?;
    let mut written = Vec::new();
    for format in ImageFormat::ALL {
        let file = |kind: &str| out_dir.join(format!("{stem}-{kind}.{}", format.extension()));
        let p = file("errors");
        error_comparison_figure(runs, "Tracking error", &p)?;
        written.push(p);
        let p = file("torque");
        torque_figure(runs, "Control torque", &p)?;
        written.push(p);
        if runs.iter().all(|r| !r.trace.l1.is_empty()) {
            let p = file("lyapunov");
            lyapunov_figure(runs, "Lyapunov function L₁", &p)?;
            written.push(p);
        }
    }
    Ok(written)
}

fn create_dir(dir: &Path) -> Result<(), SimError> {
    std::fs::create_dir_all(dir).map_err(|source| SimError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

fn need_joints(trace: &Trace, n: usize, path: &Path) -> Result<(), SimError> {
    if trace.dof < n {
        return Err(SimError::Plot {
            path: path.to_path_buf(),
            message: format!("the figure needs {n} joints, the trace has {}", trace.dof),
        });
    }
    Ok(())
}

fn check_runs(runs: &[Labelled<'_>], path: &Path) -> Result<(), SimError> {
    let Some(first) = runs.first() else {
        return Err(SimError::Plot {
            path: path.to_path_buf(),
            message: "no trace to draw".to_owned(),
        });
    };
    for run in runs {
        draw::check_trace(run.trace).map_err(|message| SimError::Plot {
            path: path.to_path_buf(),
            message: format!("trace `{}`: {message}", run.label),
        })?;
        if run.trace.dof != first.trace.dof {
            return Err(SimError::Plot {
                path: path.to_path_buf(),
                message: format!(
                    "trace `{}` has {} joints, trace `{}` has {}",
                    run.label, run.trace.dof, first.label, first.trace.dof
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
