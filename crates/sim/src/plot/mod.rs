//! Figures from traces, as SVG and PNG.
//!
//! Every figure is drawn by one generic routine into either backend, so the
//! SVG and the PNG of a figure always show the same thing. Text is laid out
//! (and, for PNG, rasterised) with the DejaVu Sans font bundled in
//! `plot/fonts/` through `ab_glyph`: no system font library (fontconfig,
//! freetype) is needed at build or run time.
//!
//! The figures:
//!
//! * [`tracking_figure`]: the six panels of the paper's Figs. 4–7 — position
//!   tracking, speed tracking and tracking error for links 1 and 2, desired
//!   against actual;
//! * [`error_comparison_figure`]: the paper's Fig. 8 — the tracking error of
//!   several schemes on common axes, one panel per joint;
//! * [`torque_figure`]: the control torques `τ₁`, `τ₂` of several schemes;
//! * [`approximation_figure`]: the approximator output `f̂` against the true
//!   model term `f*`, per joint;
//! * [`lyapunov_figure`]: `L₁(t) = ½ αᵀ M α` of several schemes on a log axis.
//!
//! Long traces are reduced to at most [`MAX_POINTS`] points per curve by
//! keeping the minimum and the maximum of each bucket of samples, so peaks
//! and transients survive while the files stay small.

pub mod boxplot;
mod draw;
mod fonts;

use std::path::{Path, PathBuf};

pub use draw::MAX_POINTS;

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

/// Draws the tracking error of several runs on common axes, one panel per
/// joint (the paper's Fig. 8), into `path`.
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

/// Draws the control torques of several runs, one panel per joint, into
/// `path`.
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
/// run, one panel per joint, into `path`. Fails with [`SimError::Plot`] when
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
/// into `path`. Values at or below `1e-14` are drawn at the axis floor.
pub fn lyapunov_figure(runs: &[Labelled<'_>], title: &str, path: &Path) -> Result<(), SimError> {
    check_runs(runs, path)?;
    if let Some(run) = runs.iter().find(|r| r.trace.l1.is_empty()) {
        return Err(SimError::Plot {
            path: path.to_path_buf(),
            message: format!("the trace `{}` records no L1 signal", run.label),
        });
    }
    draw::render(
        path,
        draw::SINGLE_SIZE,
        &draw::Figure::Lyapunov { runs, title },
    )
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
            approximation_figure(trace, &format!("{label}: approximation fˆ against f*"), &p)?;
            written.push(p);
        }
    }
    Ok(written)
}

/// Draws the standard figures for the trace stored in the CSV file
/// `trace_csv` into `out_dir` and returns the files written (see
/// [`run_figures`]; the file stem and legend are the CSV's file stem).
pub fn plot_trace_file(trace_csv: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    let trace = Trace::read_csv(trace_csv)?;
    let stem = trace_csv
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("trace")
        .to_owned();
    run_figures(&trace, &stem, &stem, out_dir)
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
