//! The figures phase of `reproduce-paper`: Figs. 4–8 and the extra figures,
//! each as PNG and SVG, drawn in parallel.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use sim::plot::{self, Labelled};

use crate::error::Error;
use crate::paper;
use crate::setup::Outcome;
use crate::tune::TuningRecord;

/// A figure to draw: file stem, caption, and the drawing routine.
type FigureJob<'a> = (
    String,
    String,
    Box<dyn Fn(&Path) -> Result<(), sim::SimError> + Sync + 'a>,
);

/// A figure written in both formats.
#[derive(Debug, Clone)]
pub(crate) struct Figure {
    /// Caption.
    pub(crate) caption: String,
    /// File name without extension, in the figures directory.
    pub(crate) stem: String,
    /// Path of the SVG file.
    pub(crate) svg: PathBuf,
}

/// Figs. 4–7: one tracking figure per scheme.
fn tracking_jobs<'a>(find: &impl Fn(&str) -> Option<&'a Outcome>, jobs: &mut Vec<FigureJob<'a>>) {
    for (k, (name, label)) in paper::SCHEMES.iter().enumerate() {
        let Some(o) = find(name) else { continue };
        let title = format!("Fig. {}: {label}, tracking of links 1 and 2", k + 4);
        jobs.push((
            format!("fig{}-{name}", k + 4),
            format!(
                "Fig. {} — {label}: (a), (b) position tracking, (c), (d) speed tracking, (e), (f) tracking error for links 1 and 2, desired against actual.",
                k + 4
            ),
            Box::new(move |p: &Path| plot::tracking_figure(&o.trace, &title, p)),
        ));
    }
}

/// Fig. 8 and the torque and Lyapunov figures, on common axes.
fn comparison_jobs<'a>(find: &impl Fn(&str) -> Option<&'a Outcome>, jobs: &mut Vec<FigureJob<'a>>) {
    let schemes: Vec<Labelled<'a>> = paper::SCHEMES
        .iter()
        .filter_map(|(n, l)| find(n).map(|o| Labelled::new(l, &o.trace)))
        .collect();
    let everything: Vec<Labelled<'a>> = paper::SCHEMES
        .iter()
        .chain(paper::REFERENCES.iter())
        .filter_map(|(n, l)| find(n).map(|o| Labelled::new(l, &o.trace)))
        .collect();
    jobs.push((
        "fig8-errors".to_owned(),
        "Fig. 8 — tracking error of the four schemes on common axes: (a) e₁ and (c) e₂ over the \
         first 0.5 s on a linear axis, (b) |e₁| and (d) |e₂| after it on a log axis, where the \
         differences that decide the ranking show."
            .to_owned(),
        Box::new(move |p: &Path| {
            plot::error_comparison_figure(&schemes, "Fig. 8: tracking error of the four schemes", p)
        }),
    ));
    {
        let s = everything.clone();
        jobs.push((
            "torques".to_owned(),
            "Control torques τ₁, τ₂ of every controller (not in the paper): per joint, the first \
             0.5 s on a linear axis at full scale, the rest on a symmetric-log axis (linear near \
             zero, logarithmic beyond), so the start-up spikes, later disturbance responses and \
             the steady torques all show."
                .to_owned(),
            Box::new(move |p: &Path| plot::torque_figure(&s, "Control torques", p)),
        ));
    }
    jobs.push((
        "lyapunov".to_owned(),
        "(a) Lyapunov function L₁(t) = ½ αᵀ M α (Eq. (8)) on a log axis, (b) the norm ‖θ(t)‖ of \
         the adaptive parameters (not in the paper). The proof's Lyapunov function L₂ (Eq. (26)) \
         adds parameter-error terms in the unknown ideal parameters P*, m*, v* and cannot be \
         computed from a trace, so it is not drawn. What the proof promises is that L₂ never \
         increases (Eqs. (27)–(28)), hence L₁(t) ≤ L₂(0) and bounded parameters, not that L₁ \
         itself decreases."
            .to_owned(),
        Box::new(move |p: &Path| {
            plot::lyapunov_figure(
                &everything,
                "Lyapunov function L₁(t); L₂ of Eq. (26) is not computable from a trace",
                p,
            )
        }),
    ));
}

/// One approximation figure (f̂ against f*) per scheme that records both.
fn approximation_jobs<'a>(
    find: &impl Fn(&str) -> Option<&'a Outcome>,
    jobs: &mut Vec<FigureJob<'a>>,
) {
    for (name, label) in paper::SCHEMES.iter() {
        let Some(o) = find(name) else { continue };
        if o.trace.f_hat.is_empty() || o.trace.f_star.is_empty() {
            continue;
        }
        let title = format!("{label}: approximator output f\u{302} against the true term f*");
        jobs.push((
            format!("approximation-{name}"),
            format!("{label}: approximator output f̂ against the true model term f* = M q̈_r + V q̇_r + G + F (not in the paper)."),
            Box::new(move |p: &Path| plot::approximation_figure(&o.trace, &title, p)),
        ));
    }
}

/// Draws every figure of `outcomes` into `dir` in every image format.
pub(crate) fn draw(outcomes: &[Outcome], dir: &Path) -> Result<Vec<Figure>, Error> {
    let find = |n: &str| outcomes.iter().find(|o| o.controller == n);
    let mut jobs: Vec<FigureJob<'_>> = Vec::new();
    tracking_jobs(&find, &mut jobs);
    comparison_jobs(&find, &mut jobs);
    approximation_jobs(&find, &mut jobs);
    let tasks: Vec<(usize, plot::ImageFormat)> = (0..jobs.len())
        .flat_map(|i| plot::ImageFormat::ALL.into_iter().map(move |f| (i, f)))
        .collect();
    let results: Vec<Result<(), sim::SimError>> = tasks
        .par_iter()
        .map(|&(i, f)| {
            let path = dir.join(format!("{}.{}", jobs[i].0, f.extension()));
            (jobs[i].2)(&path)
        })
        .collect();
    for r in results {
        r?;
    }
    Ok(jobs
        .iter()
        .map(|(stem, caption, _)| Figure {
            caption: caption.clone(),
            stem: stem.clone(),
            svg: dir.join(format!("{stem}.svg")),
        })
        .collect())
}

/// The stem of the robust search's Pareto figure (SVG only).
pub(crate) const PARETO_STEM: &str = "pareto-robust";
/// The stem of the nominal search's Pareto figure (SVG only).
pub(crate) const PARETO_NOMINAL_STEM: &str = "pareto-nominal";

/// The Pareto figure of the nominal search `record` (`None` when it records
/// no peak torques: `cargo xtask tune --record-torques` adds them): per
/// scheme, every feasible candidate's RMSE sum on the paper run against its
/// peak torque, the chosen one marked.
pub(crate) fn pareto_nominal(record: &TuningRecord, dir: &Path) -> Result<Option<Figure>, Error> {
    let point = |c: &crate::tune::Candidate| {
        let peak = c.peak_tau.as_ref()?.iter().copied().fold(0.0, f64::max);
        let r = c.rmse_q.filter(|_| c.failure.is_none())?;
        Some((peak, r[0] + r[1]))
    };
    if !record
        .searches
        .iter()
        .any(|s| s.candidates.iter().any(|c| c.peak_tau.is_some()))
    {
        return Ok(None);
    }
    let panels: Vec<plot::pareto::ParetoPanel> = record
        .searches
        .iter()
        .map(|s| plot::pareto::ParetoPanel {
            label: paper::label(&s.controller).to_owned(),
            points: s.candidates.iter().filter_map(point).collect(),
            chosen: point(s.chosen()),
            infeasible: s.candidates.iter().filter(|c| c.failure.is_some()).count(),
        })
        .collect();
    let svg = dir.join(format!("{PARETO_NOMINAL_STEM}.svg"));
    plot::pareto::pareto_figure(
        &panels,
        "peak |τ| of the paper run (N·m)",
        "RMSE(q₁) + RMSE(q₂) (rad)",
        &svg,
    )?;
    Ok(Some(Figure {
        caption: "Nominal tuning (Table 1), every candidate of each scheme that completed its \
                  run: the RMSE sum on the paper run (log scale) against its peak torque; the \
                  line is the Pareto front, the red cross the chosen candidate. The nominal \
                  objective ignores the torque."
            .to_owned(),
        stem: PARETO_NOMINAL_STEM.to_owned(),
        svg,
    }))
}

/// The Pareto figure of the robust search `record`: per scheme, every
/// feasible candidate's robust score against its nominal peak torque, the
/// chosen one marked.
pub(crate) fn pareto(record: &TuningRecord, dir: &Path) -> Result<Figure, Error> {
    let panels: Vec<plot::pareto::ParetoPanel> = record
        .searches
        .iter()
        .map(|s| {
            let point = |c: &crate::tune::Candidate| {
                c.robust
                    .as_ref()
                    .filter(|_| c.failure.is_none())
                    .map(|r| (r.peak_tau.iter().copied().fold(0.0, f64::max), r.worst))
            };
            plot::pareto::ParetoPanel {
                label: paper::label(&s.controller).to_owned(),
                points: s.candidates.iter().filter_map(point).collect(),
                chosen: point(s.chosen()),
                infeasible: s.candidates.iter().filter(|c| c.failure.is_some()).count(),
            }
        })
        .collect();
    let svg = dir.join(format!("{PARETO_STEM}.svg"));
    plot::pareto::pareto_figure(
        &panels,
        "peak |τ| of the nominal run (N·m)",
        "worst RMSE ÷ computed torque's",
        &svg,
    )?;
    Ok(Figure {
        caption: "Robust tuning, every feasible candidate of each scheme: the robust score \
                  (worst over the 19 runs of the RMSE sum divided by the exact-model computed \
                  torque's, log scale) against the peak torque of the nominal run; the line is \
                  the Pareto front, the red cross the chosen candidate."
            .to_owned(),
        stem: PARETO_STEM.to_owned(),
        svg,
    })
}
