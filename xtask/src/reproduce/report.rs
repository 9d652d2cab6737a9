//! The report phase of `reproduce-paper`: `report.md` and `report.html`,
//! one small function per section.

use std::path::Path;

use crate::check::{self, RmseTable};
use crate::doc::{self, Block};
use crate::error::Error;
use crate::files;
use crate::format::{
    PARAMETER_DIGITS, TABLE1_HEADER, fmt_rmse, ranking_cell, ranking_sentence, readable_value,
    table1_rows,
};
use crate::paper;
use crate::setup::{Outcome, Setup};
use crate::tune::{Search, TuningRecord};

use super::checks::Checks;
use super::errata_report;
use super::figures::Figure;
use super::runs::{Runs, Sensitivity};

/// Everything the report shows.
pub(crate) struct Input<'a> {
    /// The shipped scenario.
    pub(crate) setup: &'a Setup,
    /// The runs.
    pub(crate) runs: &'a Runs,
    /// Their verdicts.
    pub(crate) checks: &'a Checks,
    /// The committed tuning record, if any.
    pub(crate) tuning: Option<&'a TuningRecord>,
    /// The committed robust tuning record, if any.
    pub(crate) robust_tuning: Option<&'a TuningRecord>,
    /// The robust search's Pareto figure (with the record).
    pub(crate) pareto: Option<&'a Figure>,
    /// The nominal search's Pareto figure (with peak torques in its record).
    pub(crate) pareto_nominal: Option<&'a Figure>,
    /// The figures drawn.
    pub(crate) figures: &'a [Figure],
    /// The arms' record (`cargo xtask arms`), if committed.
    pub(crate) arms: Option<&'a crate::arms::ArmsRecord>,
    /// The arms' robustness record (`cargo xtask arms-robustness`), if
    /// committed.
    pub(crate) arms_robust: Option<&'a crate::arms_robust::Record>,
    /// The arms' figures copied next to the report: caption, path relative
    /// to the report, SVG text.
    pub(crate) arm_figures: &'a [(String, String, String)],
}

/// Writes `report.md` and `report.html` into `out`.
pub(crate) fn write(out: &Path, input: &Input<'_>) -> Result<(), Error> {
    let blocks = blocks(input)?;
    files::write(&out.join("report.md"), &doc::markdown(&blocks))?;
    files::write(
        &out.join("report.html"),
        &doc::html("Reproduction of Guan, Lin et al. (2018)", &blocks),
    )
}

/// The report, section by section.
fn blocks(r: &Input<'_>) -> Result<Vec<Block>, Error> {
    let mut b = Vec::new();
    let table = &r.checks.table;
    intro(&mut b);
    b.push(Block::Contents);
    table1(&mut b, table, &r.runs.outcomes);
    effort(&mut b, &r.runs.outcomes);
    verdicts(&mut b, r.checks);
    robust_table(&mut b, r.runs, r.robust_tuning);
    let robust_pareto = r.pareto.filter(|_| !r.runs.robust.is_empty());
    for fig in r.pareto_nominal.into_iter().chain(robust_pareto) {
        b.push(Block::Figure {
            caption: fig.caption.clone(),
            png: format!("figures/{}.svg", fig.stem),
            svg: format!("figures/{}.svg", fig.stem),
            svg_text: files::read(&fig.svg)?,
        });
    }
    if let (Some(_), Some(t)) = (r.pareto_nominal, r.tuning) {
        b.push(para(&nominal_torque_ranks(t)));
    }
    if let Some(a) = r.arms {
        arms(&mut b, a, r.arm_figures);
        if let Some(rob) = r.arms_robust {
            arms_robustness(&mut b, rob);
        }
    }
    figures(&mut b, r.figures)?;
    b.extend(collapsed(|s| parameters(s, r.setup))?);
    b.extend(collapsed(|s| {
        sensitivity(
            s,
            &r.runs.sensitivity,
            r.setup.duration(),
            &r.runs.prefix_check,
        );
        Ok(())
    })?);
    b.extend(collapsed(|s| {
        affine(s, r.runs.affine, table);
        Ok(())
    })?);
    b.extend(collapsed(|s| {
        per_joint(s, r.runs);
        Ok(())
    })?);
    b.extend(collapsed(|s| {
        errata_report::section(s, table, &r.runs.errata);
        Ok(())
    })?);
    b.extend(collapsed(|s| {
        tuning(s, r.tuning);
        Ok(())
    })?);
    how_to_reproduce(&mut b);
    Ok(b)
}

/// The blocks `section` writes, headed by their heading, as one closed
/// section ([`Block::Collapsed`]); without a leading heading, as written.
fn collapsed(
    section: impl FnOnce(&mut Vec<Block>) -> Result<(), Error>,
) -> Result<Vec<Block>, Error> {
    let mut blocks = Vec::new();
    section(&mut blocks)?;
    let mut it = blocks.into_iter();
    Ok(match it.next() {
        Some(Block::Heading(level, title)) => vec![Block::Collapsed {
            level,
            title,
            blocks: it.collect(),
        }],
        first => first.into_iter().chain(it).collect(),
    })
}

fn heading(level: u8, s: &str) -> Block {
    Block::Heading(level, s.to_owned())
}

fn para(s: &str) -> Block {
    Block::Para(s.to_owned())
}

fn header(titles: &[&str]) -> Vec<String> {
    titles.iter().map(|s| (*s).to_owned()).collect()
}

fn intro(b: &mut Vec<Block>) {
    b.push(heading(
        1,
        "Reproduction of Guan, Lin et al. (2018), Table 1 and Figs. 4–8",
    ));
    b.push(para(
        "Robust adaptive tracking control of a two-link manipulator with a TSK fuzzy CMAC \
         (RATFC), compared with RBF, CMAC and recurrent CMAC approximators in the same \
         computed-torque loop (Section V of the paper), plus a PD loop and computed torque with \
         the exact model as references. Generated by `cargo xtask reproduce-paper`; every \
         number below comes from this run.",
    ));
}

fn table1(b: &mut Vec<Block>, table: &RmseTable, outcomes: &[Outcome]) {
    b.push(heading(2, "Table 1, side by side"));
    b.push(Block::Table {
        header: header(&TABLE1_HEADER),
        rows: table1_rows(table),
    });
    b.push(para(&format!(
        "RMSE of the joint positions over the whole run (rad); ratio = ours / paper. Velocity \
         RMSE (rad/s): {}.",
        outcomes
            .iter()
            .map(|o| format!(
                "{} {:.5} / {:.5}",
                paper::label(&o.controller),
                o.rmse_dq[0],
                o.rmse_dq[1]
            ))
            .collect::<Vec<_>>()
            .join("; ")
    )));
}

/// Peak and RMS torque per joint of `o`, as table cells: peaks, then RMS.
fn effort_row(o: &Outcome) -> Vec<String> {
    let tr = &o.trace;
    let mut row = vec![paper::label(&o.controller).to_owned()];
    let stats: Vec<(f64, f64)> = (0..tr.dof.min(2))
        .map(|j| {
            let (peak, sq, n) = tr
                .joint(&tr.tau, j)
                .fold((0.0f64, 0.0, 0usize), |(p, s, n), v| {
                    (p.max(v.abs()), s + v * v, n + 1)
                });
            (peak, (sq / n.max(1) as f64).sqrt())
        })
        .collect();
    row.extend(stats.iter().map(|s| format!("{:.1}", s.0)));
    row.extend(stats.iter().map(|s| format!("{:.1}", s.1)));
    row
}

fn effort(b: &mut Vec<Block>, outcomes: &[Outcome]) {
    b.push(para(
        "Control effort (not in the paper; Table 1 scores tracking only): peak and RMS torque \
         per joint. Low RMSE bought with large, chattering torques is visible here and in the \
         torque figure.",
    ));
    b.push(Block::Table {
        header: header(&[
            "Controller",
            "peak |τ₁| (N·m)",
            "peak |τ₂| (N·m)",
            "RMS τ₁ (N·m)",
            "RMS τ₂ (N·m)",
        ]),
        rows: outcomes.iter().map(effort_row).collect(),
    });
}

/// Peak `|τ_j|` of `o` per joint.
fn peak_tau(o: &Outcome) -> Vec<f64> {
    let tr = &o.trace;
    (0..tr.dof)
        .map(|j| tr.joint(&tr.tau, j).fold(0.0f64, |p, v| p.max(v.abs())))
        .collect()
}

/// `a / b` N·m cells.
fn torque_cell(t: &[f64]) -> String {
    crate::format::joined(t, " / ", |v| format!("{v:.0}"))
}

/// The robust-set score of candidate `k` of `s`: the worst RMSE sum, or
/// why it is infeasible.
fn robust_cell(s: Option<&Search>, k: Option<usize>) -> String {
    let Some(c) = s.and_then(|s| s.candidates.get(k.unwrap_or(s.best))) else {
        return "—".to_owned();
    };
    match (&c.failure, &c.robust) {
        (None, Some(r)) => format!("{:.2}× ({})", r.worst, r.worst_run),
        (Some(why), _) => {
            let run = why.split(':').next().unwrap_or("a run");
            if why.contains("actuator limit") {
                format!("infeasible: {run} saturates")
            } else {
                format!("infeasible: {run} fails")
            }
        }
        _ => "—".to_owned(),
    }
}

/// Table 1 under the nominal and the robust tuning, side by side
/// (`paper-robust.toml`, `xtask/tuning-record-robust.json`).
fn robust_table(b: &mut Vec<Block>, runs: &Runs, record: Option<&TuningRecord>) {
    if runs.robust.is_empty() {
        return;
    }
    b.push(heading(2, "Table 1 under robust tuning"));
    b.push(para(
        "The same four schemes tuned by `cargo xtask tune --objective robust`: the same design \
         and budget for every scheme, each candidate scored on 19 runs (the nominal run, 16 \
         draws of masses ±20 %, disturbance 0–0.6 N·m and `q(0)` within ±0.2 rad, a 2-sample \
         measurement delay and measurement noise; `crates/sim/scenarios/tune-robust.toml`) \
         under an actuator limit of 150 / 250 N·m (twice what the exact-model computed torque \
         needs on the nominal run), infeasible if any run fails or the nominal run reaches the \
         limit, and ranked by the worst over the 19 runs of its RMSE sum divided by the \
         exact-model computed torque's on the same run (so that a hard start and an easy one \
         count on the same scale). The robust-tuned \
         controllers are `crates/sim/scenarios/paper-robust.toml`; below, both tunings run \
         the paper scenario (no limit, no perturbation). The robust-set score is read from \
         the committed search records, not rerun: for the nominal tuning it is candidate 0 \
         of the robust search, which is the nominal tuning's point.",
    ));
    let search = |name: &str| record.and_then(|r| r.searches.iter().find(|s| s.controller == name));
    let mut rows = Vec::new();
    for (name, label) in paper::SCHEMES {
        let nominal = runs.outcomes.iter().find(|o| o.controller == *name);
        let robust = runs.robust.iter().find(|o| o.controller == *name);
        let (Some(n), Some(r)) = (nominal, robust) else {
            continue;
        };
        rows.push(vec![
            (*label).to_owned(),
            format!("{} / {}", fmt_rmse(n.rmse_q[0]), fmt_rmse(n.rmse_q[1])),
            format!("{} / {}", fmt_rmse(r.rmse_q[0]), fmt_rmse(r.rmse_q[1])),
            torque_cell(&peak_tau(n)),
            torque_cell(&peak_tau(r)),
            robust_cell(search(name), Some(0)),
            robust_cell(search(name), None),
        ]);
    }
    b.push(Block::Table {
        header: header(&[
            "Scheme",
            "RMSE j1 / j2, nominal tuning (rad)",
            "RMSE j1 / j2, robust tuning (rad)",
            "peak |τ| nominal tuning (N·m)",
            "peak |τ| robust tuning (N·m)",
            "robust-set worst ÷ computed torque, nominal tuning",
            "robust-set worst ÷ computed torque, robust tuning",
        ]),
        rows,
    });
    let lead = |table: &RmseTable| -> String {
        table
            .iter()
            .filter(|(n, _)| paper::SCHEMES.iter().any(|(s, _)| s == n))
            .min_by(|a, b| (a.1[0] + a.1[1]).total_cmp(&(b.1[0] + b.1[1])))
            .map_or("—".to_owned(), |(n, _)| paper::label(n).to_owned())
    };
    let robust_lead = record
        .and_then(|r| {
            r.searches
                .iter()
                .filter(|s| s.chosen().failure.is_none())
                .min_by(|a, b| a.chosen().objective().total_cmp(&b.chosen().objective()))
        })
        .map_or("—", |s| paper::label(&s.controller));
    let infeasible: Vec<&str> = record
        .map(|r| {
            r.searches
                .iter()
                .filter(|s| s.chosen().failure.is_some())
                .map(|s| paper::label(&s.controller))
                .collect()
        })
        .unwrap_or_default();
    let mut v = format!(
        "**Who leads.** On the nominal objective (the paper run's RMSE sum) {} leads under the \
         nominal tuning and {} under the robust tuning; on the robust objective (the worst of \
         the 19 runs) {} leads. Ranking of the robust-tuned schemes on the paper run: {}.",
        lead(&runs.table()),
        lead(&runs.robust_table()),
        robust_lead,
        ranking_sentence(&check::ranking(&runs.robust_table()))
    );
    if !infeasible.is_empty() {
        v.push_str(&format!(
            " No candidate of {} was feasible: it keeps its nominal tuning.",
            infeasible.join(", ")
        ));
    }
    b.push(para(&v));
}

fn verdicts(b: &mut Vec<Block>, c: &Checks) {
    b.push(heading(2, "Verdicts"));
    let mut v = vec![format!("**Ranking.** {}.", ranking_sentence(&c.ranking))];
    if c.ranking.holds_on_both() {
        v.push("The paper's ranking is reproduced on both joints under equal tuning.".to_owned());
    } else {
        v.push(
            "**The paper's ranking is not reproduced under equal tuning** on the joint(s) marked \
             above."
                .to_owned(),
        );
        v.push(why_not(&c.table));
    }
    if c.bound.is_empty() {
        v.push(
            "**Paper bound.** TFCMAC's RMSE is at or below the paper's 0.0047 / 0.0032 under the \
             paper's stated gains, plant and initial state: pass."
                .to_owned(),
        );
    } else {
        v.extend(c.bound.iter().map(|f| format!("**Failed:** {f}.")));
    }
    match &c.regression {
        Some(r) if r.failures.is_empty() => v.push(format!(
            "**Regression guard.** Table 1 and the errata diagnostic match \
             `xtask/expected-results.json` within |Δ| ≤ {:.0e} + {:.0e}·|expected|: pass.",
            r.expected.abs_tol, r.expected.rel_tol
        )),
        Some(r) => v.extend(
            r.failures
                .iter()
                .map(|x| format!("**Regression guard failed.** {x}")),
        ),
        None => v.push("**Regression guard.** No expected-results file.".to_owned()),
    }
    match &c.regression {
        Some(r) if r.changes.is_empty() => v.push(
            "**Recorded verdicts.** The paper-bound and ranking verdicts are the ones \
             `xtask/expected-results.json` records: pass (`--check-regression`)."
                .to_owned(),
        ),
        Some(r) => v.extend(
            r.changes
                .iter()
                .map(|x| format!("**Recorded verdicts failed.** {x}.")),
        ),
        None => {}
    }
    b.push(Block::List(v));
}

/// Why the ranking can differ, with the facts of this run.
fn why_not(table: &RmseTable) -> String {
    let ct = table.get("computed-torque").copied();
    let beating: Vec<&str> = paper::SCHEMES
        .iter()
        .filter(|(n, _)| match (table.get(*n), ct) {
            (Some(x), Some(c)) => x[0] < c[0] && x[1] < c[1],
            _ => false,
        })
        .map(|(_, l)| *l)
        .collect();
    let mut s = String::from("**Why.** ");
    if !beating.is_empty() {
        s.push_str(&format!(
            "{} beat computed torque with the exact model on both joints, which no pure model \
             approximation can do: at the rates the equal-budget tuner chose, the networks act \
             as fast adaptive feedback on the measured signals in X, so the table ranks how much extra loop \
             gain each approximator adds rather than how well it models f*. ",
            beating.join(", ")
        ));
    }
    s.push_str(
        "The paper-literal TSK consequent w = Σ pᵢXᵢ has no constant term, while the dominant \
         part of f* is gravity (near-constant, see the f̂ against f* figures); a singleton CMAC \
         learns that offset with gradient r·α, the TFCMAC only through r·Xᵀα, smaller by the \
         order of |X| (see the affine-consequent diagnostic below). The RBF's centres lie on the diagonal of its input box, which the \
         trajectory does not follow, so it learns less. The paper's own learning rates and structures are \
         unknown. Details in `docs/reproduction.md`.",
    );
    s
}

/// Title of the closed section that holds the figures beyond Figs. 4–8.
const FURTHER_FIGURES: &str = "Further figures (not in the paper)";

/// Whether `fig` is one of the paper's figures (`fig4-rbf`, …, `fig8-errors`).
fn is_paper_figure(fig: &Figure) -> bool {
    fig.stem
        .strip_prefix("fig")
        .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit()))
}

/// Figs. 4–8 shown, every other figure in a closed section after them.
fn figures(b: &mut Vec<Block>, figures: &[Figure]) -> Result<(), Error> {
    b.push(heading(2, "Figures"));
    let figure = |fig: &Figure| -> Result<Block, Error> {
        Ok(Block::Figure {
            caption: fig.caption.clone(),
            png: format!("figures/{}.png", fig.stem),
            svg: format!("figures/{}.svg", fig.stem),
            svg_text: files::read(&fig.svg)?,
        })
    };
    let (paper, further): (Vec<&Figure>, Vec<&Figure>) =
        figures.iter().partition(|f| is_paper_figure(f));
    for fig in paper {
        b.push(figure(fig)?);
    }
    if !further.is_empty() {
        b.push(Block::Collapsed {
            level: 3,
            title: FURTHER_FIGURES.to_owned(),
            blocks: further.into_iter().map(figure).collect::<Result<_, _>>()?,
        });
    }
    Ok(())
}

fn parameters(b: &mut Vec<Block>, setup: &Setup) -> Result<(), Error> {
    b.push(heading(2, "Parameters"));
    b.push(para(&format!(
        "Every parameter of the run. `paper` marks values Section V states; `chosen` marks \
         values the paper leaves unstated, with the reason for the choice. Values are shown \
         to {PARAMETER_DIGITS} significant digits; the scenario file below has every digit.",
    )));
    b.push(Block::Table {
        header: header(&["Parameter", "Value", "Source", "Why this value"]),
        rows: setup
            .parameter_rows()
            .into_iter()
            .map(|row| {
                vec![
                    row.name,
                    readable_value(&row.value),
                    row.source.to_owned(),
                    row.reason,
                ]
            })
            .collect(),
    });
    b.push(Block::Collapsed {
        level: 3,
        title: "The scenario file as run".to_owned(),
        blocks: vec![Block::Code(setup.to_toml()?)],
    });
    Ok(())
}

fn sensitivity(
    b: &mut Vec<Block>,
    rows_in: &[Sensitivity],
    duration: f64,
    prefix_check: &[String],
) {
    b.push(heading(2, "Sensitivity"));
    b.push(para(
        "The RMSE table of the four schemes when one unstated setting changes, everything else \
         as shipped. A conclusion is robust when the ranking column stays the same.",
    ));
    let mut header = vec!["Variation".to_owned()];
    header.extend(paper::SCHEMES.iter().map(|(_, l)| format!("{l} (j1 / j2)")));
    header.push("Paper's ranking".to_owned());
    let mut rows = Vec::new();
    for s in rows_in {
        let mut row = vec![format!("{} = {}", s.axis, s.value)];
        for (name, _) in paper::SCHEMES.iter() {
            row.push(match s.table.get(*name) {
                Some(x) => format!("{} / {}", fmt_rmse(x[0]), fmt_rmse(x[1])),
                None => "failed".to_owned(),
            });
        }
        row.push(ranking_cell(&check::ranking(&s.table)));
        rows.push(row);
        if !s.failures.is_empty() {
            rows.push(vec![format!("  failures: {}", s.failures.join("; "))]);
        }
    }
    for row in &mut rows {
        row.resize(header.len(), String::new());
    }
    b.push(Block::Table { header, rows });
    b.push(para(&format!(
        "The 10 s and 20 s rows are the first 10 s and 20 s of the 40 s runs (the loop is \
         causal and fixed-step). Check: the first {duration} s of each 40 s run against the main run: {}.",
        prefix_check.join(", ")
    )));
}

fn affine(b: &mut Vec<Block>, affine: Option<[f64; 2]>, table: &RmseTable) {
    b.push(heading(
        2,
        "Diagnostic: TFCMAC with an affine consequent (not the paper's)",
    ));
    let Some(a) = affine else {
        b.push(para("The affine-consequent diagnostic run failed."));
        return;
    };
    let row = |label: &str, x: [f64; 2]| vec![label.to_owned(), fmt_rmse(x[0]), fmt_rmse(x[1])];
    let mut rows = vec![row("TFCMAC with affine consequent w = p₀ + Σ pᵢXᵢ", a)];
    for (name, label) in [
        ("tfcmac", "TFCMAC as shipped (paper's w = Σ pᵢXᵢ)"),
        ("cmac", "CMAC"),
    ] {
        if let Some(x) = table.get(name) {
            rows.push(row(label, *x));
        }
    }
    b.push(para(
        "To test the explanation that the paper-literal consequent, which has no \
         constant term, holds TFCMAC back, the shipped TFCMAC is run again with only \
         the consequent form changed. Everything else, tuned values included, is kept. \
         This is not the paper's Eq. (11) and is not part of Table 1.",
    ));
    b.push(Block::Table {
        header: header(&["Run", "RMSE joint 1", "RMSE joint 2"]),
        rows,
    });
}

/// Where each scheme's chosen nominal candidate lies among its candidates'
/// peak torques.
fn nominal_torque_ranks(t: &TuningRecord) -> String {
    let ranks: Vec<String> = t
        .searches
        .iter()
        .filter_map(|s| {
            let peak = |c: &crate::tune::Candidate| {
                c.peak_tau
                    .as_ref()
                    .filter(|_| c.failure.is_none())
                    .map(|p| p.iter().copied().fold(0.0, f64::max))
            };
            let chosen = peak(s.chosen())?;
            let all: Vec<f64> = s.candidates.iter().filter_map(peak).collect();
            let below = all.iter().filter(|&&p| p < chosen).count();
            Some(format!(
                "{} {:.0} N·m, above {below} of its {} other completed candidates",
                paper::label(&s.controller),
                chosen,
                all.len() - 1
            ))
        })
        .collect();
    format!(
        "Peak torque of the chosen nominal candidates (the nominal objective does not see \
         it): {}.",
        ranks.join("; ")
    )
}

/// `a / b / …` with three significant digits.
fn per_joint_cell(v: &[f64]) -> String {
    crate::format::joined(v, " / ", |x| format!("{x:.2e}"))
}

/// `arms::worst_ratio` over the whole run, with the joint (`—` when missing).
fn chatter_cell(tv: &[f64], ideal: &[f64]) -> String {
    crate::arms::worst_ratio(tv, ideal).map_or_else(
        || "—".to_owned(),
        |(j, r)| format!("{r:.1} (joint {})", j + 1),
    )
}

/// `arms::worst_ratio` over the windows after the first (those the chatter
/// bound applies to one by one, `arms::ChatterBound`), with the window and
/// joint (`—` when either side is missing or they do not match).
fn window_chatter_cell(tv: &[Vec<f64>], ideal: &[Vec<f64>]) -> String {
    match crate::arms::worst_later_window(tv, ideal) {
        Some((w, j, r)) => format!("{r:.1} (joint {}, window {})", j + 1, w + 1),
        None => "—".to_owned(),
    }
}

/// "Robustness on the arms", from the committed record of `cargo xtask
/// arms-robustness`.
fn arms_robustness(b: &mut Vec<Block>, record: &crate::arms_robust::Record) {
    b.push(heading(3, "Robustness on the arms"));
    b.push(para(&format!(
        "Every controller of the tuned arm scenarios once more, with one thing changed per \
         row (`cargo xtask arms-robustness`, read from `{}`; `--check-regression` fails when \
         the tuned scenarios no longer hold the controllers it ran): the start {} rad off the \
         reference on every joint, half and all of the arm's rated payload carried on the \
         last link from t = {} s and unknown to every controller (the computed torque keeps \
         the model without it), measurement noise, and measurement delays. Each cell is \
         Σ_j RMSE(q_j) (rad), with the torque-limit hits in brackets when there are any, or \
         why the run does not pass; the delay margin closes each table (`docs/robots.md` \
         discusses the findings). \"fast\" is reported, not judged: the largest share, over \
         the joints and the windows after the first, of the torque's variation that is left \
         after subtracting its centred {} s moving average (`arms::fast_share`): oscillation \
         and chatter raise it, a torque that is only larger (a heavier load, larger errors) \
         does not; it exceeds 100 % when an oscillation's period is near the average's \
         length (the average then moves against the torque). The criterion: {}",
        crate::arms_robust::RECORD,
        crate::arms_robust::OFFSET,
        crate::arms_robust::PAYLOAD_AT,
        crate::arms::FAST_AVERAGE,
        record.criterion
    )));
    let names: Vec<String> = crate::arms::CONTROLLERS
        .iter()
        .map(|c| crate::arms::label_of(c))
        .collect();
    for a in &record.arms {
        b.push(heading(4, &a.label));
        b.push(para(&format!("Payload: {}.", a.payload)));
        let mut titles = vec!["run".to_owned()];
        titles.extend(names.iter().cloned());
        let rows = a
            .rows
            .iter()
            .map(|r| {
                let mut row = vec![r.perturbation.clone()];
                let fast = |o: &crate::arms_robust::Outcome| {
                    o.fast_share
                        .map_or(String::new(), |f| format!("; fast {:.0} %", 100.0 * f))
                };
                row.extend(r.outcomes.iter().map(|o| match (&o.failure, o.rmse_sum) {
                    (None, Some(s)) if !r.judged => format!(
                        "{s:.2e}; TV_w {}× TV_w(τ*){}{}",
                        o.window_ratio.map_or("—".to_owned(), |w| format!("{w:.0}")),
                        if o.limit_hits > 0 {
                            format!(" ({} hits)", o.limit_hits)
                        } else {
                            String::new()
                        },
                        fast(o)
                    ),
                    (None, Some(s)) if o.limit_hits > 0 => {
                        format!("{s:.2e} ({} hits){}", o.limit_hits, fast(o))
                    }
                    (None, Some(s)) => format!("{s:.2e}{}", fast(o)),
                    (Some(f), _) if f.contains("varies by") => format!(
                        "fails the chatter bound: {}{}{}",
                        o.window_ratio
                            .map_or(String::new(), |w| format!("TV_w {w:.0}× TV_w(τ*), ")),
                        if o.limit_hits > 0 {
                            format!("{} hits", o.limit_hits)
                        } else {
                            "no hits".to_owned()
                        },
                        fast(o)
                    ),
                    (Some(f), _) => format!("stopped: {f}"),
                    (None, None) => "—".to_owned(),
                }));
                row
            })
            .collect();
        b.push(Block::Table {
            header: titles,
            rows,
        });
        b.push(para(&format!(
            "Delay margin on the {} (ms): {}.",
            a.label,
            names
                .iter()
                .zip(&a.delay_margin)
                .map(|(n, d)| format!("{n} {d}"))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
}

/// "Beyond the paper: 6- and 7-joint arms", from the committed record.
fn arms(
    b: &mut Vec<Block>,
    record: &crate::arms::ArmsRecord,
    figures: &[(String, String, String)],
) {
    b.push(heading(2, "Beyond the paper: 6- and 7-joint arms"));
    b.push(para(&format!(
        "Every controller on the shipped UR5 and Franka Panda scenarios \
         (`crates/sim/scenarios/{{ur5,panda}}.toml`, `docs/robots.md`: minimum-jerk moves \
         through five waypoints in 10 s, gravity, the URDF's friction and its effort limits \
         as a torque saturation). Each of RBF, CMAC, RCMAC and TFCMAC was tuned on each arm \
         by `cargo xtask arms` with the same design and budget ({} runs per scheme and arm \
         over the whole box, then {} in a box around the best feasible of them; \
         objective: {}); the tuned scenarios are `crates/sim/scenarios/{{ur5,panda}}-tuned.toml`. \
         The table is read from `xtask/arms-record.json`, not rerun here (the runs take longer \
         than this report): `--check-regression` reruns the first {} s of every controller \
         and fails when they differ from the record.",
        record.budget,
        record.local_budget,
        record.objective,
        crate::arms::PREFIX
    )));
    for a in &record.arms {
        b.push(heading(3, &a.label));
        let mut rows = Vec::new();
        for r in &a.results {
            let search = a.searches.iter().find(|s| s.controller == r.controller);
            let tuned = search.map_or("—".to_owned(), |s| {
                if s.candidates[s.best].failure.is_some() {
                    format!("none feasible of {}", s.candidates.len())
                } else {
                    let stage = if s.best >= s.global {
                        "local"
                    } else {
                        "global"
                    };
                    format!("{} of {} ({stage} stage)", s.best, s.candidates.len())
                }
            });
            let mut name = crate::arms::label_of(&r.controller);
            if let Some(f) = &r.failure {
                name.push_str(&format!(" (stopped: {f})"));
            }
            rows.push(vec![
                name,
                per_joint_cell(&r.rmse_q),
                format!("{:.2e}", r.rmse_q.iter().sum::<f64>()),
                torque_cell(&r.peak_tau),
                crate::format::joined(&r.rms_tau, " / ", |v| format!("{v:.1}")),
                r.limit_hits.iter().sum::<usize>().to_string(),
                chatter_cell(&r.tau_variation, &a.ideal_tau_variation),
                window_chatter_cell(&r.tau_variation_windows, &a.ideal_tau_variation_windows),
                tuned,
            ]);
        }
        b.push(Block::Table {
            header: header(&[
                "Controller",
                "RMSE q₁ / … / qₙ (rad)",
                "Σ RMSE (rad)",
                "peak |τ| per joint (N·m)",
                "RMS τ per joint (N·m)",
                "torque-limit hits (samples)",
                "max_j TV(τ_j) ÷ TV(τ*_j)",
                "max_(j, w ≥ 2) TV_w(τ_j) ÷ TV_w(τ*_j)",
                "tuned candidate",
            ]),
            rows,
        });
        let best = a
            .results
            .iter()
            .filter(|r| paper::SCHEMES.iter().any(|(n, _)| *n == r.controller))
            .filter(|r| r.failure.is_none())
            .min_by(|x, y| {
                x.rmse_q
                    .iter()
                    .sum::<f64>()
                    .total_cmp(&y.rmse_q.iter().sum::<f64>())
            });
        let pd_sum = a
            .results
            .iter()
            .find(|r| r.controller == "pd")
            .map(|r| r.rmse_q.iter().sum::<f64>());
        if let Some(best) = best {
            let versus_pd = pd_sum.map_or(String::new(), |pd| {
                format!(" (PD's ÷ its: {:.2})", pd / best.rmse_q.iter().sum::<f64>())
            });
            b.push(para(&format!(
                "On the {}, {} has the lowest Σ RMSE of the four schemes{versus_pd}; the torque limit is \
                 {} N·m. TV(τ*) per joint, the total variation of the exact inverse-dynamics \
                 torque along the reference (what a perfect tracker applies), is {} N·m; a \
                 tuned candidate's torque may vary by at most {} times as much on every joint, \
                 over the whole run and, in each of the {} windows TV_w after the first, over \
                 that window.",
                a.label,
                crate::arms::label_of(&best.controller),
                torque_cell(&a.torque_limit),
                crate::format::joined(&a.ideal_tau_variation, " / ", |v| format!("{v:.3}")),
                crate::arms::CHATTER_FACTOR,
                crate::arms::CHATTER_WINDOWS
            )));
        }
    }
    // Whether every chosen, feasible candidate uses the boundary layer.
    let layer = crate::setup::ROBUST_TERMS
        .iter()
        .position(|t| *t == "boundary_layer")
        .map(|k| k as f64);
    let all_layer = record.arms.iter().flat_map(|a| &a.searches).all(|s| {
        let c = &s.candidates[s.best];
        c.failure.is_some()
            || s.axes
                .iter()
                .position(|x| x.name == crate::setup::ROBUST_AXIS)
                .is_some_and(|k| Some(c.values[k]) == layer)
    });
    let uses = if all_layer {
        "Every chosen tuning uses the boundary layer the search offers."
    } else {
        "Not every chosen tuning uses the boundary layer the search offers."
    };
    b.push(para(&format!(
        "The chatter bound removes what RMSE hides about the sign term: with \
         the sign term `u_R = −μ sgn(α)` and small errors, `α` changes sign at almost every \
         sample and the torque switches by `2μ` (0.6 N·m at the scenarios' `μ = 0.3`, a total \
         variation near 6 000 N·m over the run against 0.5–180 N·m for `τ*`), and RMSE does \
         not show it. {uses} The window column is what catches an oscillation that starts \
         late, which the whole run's sum dilutes; the first window, the start-up (every \
         controller raises its torque from τ(0) to carry the arm), is left to the whole-run \
         bound. Read the torque figures with the table (`docs/robots.md` says what small \
         ringing remains). The two baselines run as shipped, with the sign term: PD's errors keep \
         `α` of one sign, computed torque's do not, hence its ratio."
    )));
    for (caption, path, svg) in figures {
        b.push(Block::Figure {
            caption: caption.clone(),
            png: path.clone(),
            svg: path.clone(),
            svg_text: svg.clone(),
        });
    }
}

/// The multi-output diagnostic: each scheme as shipped (one network,
/// receptive fields shared by the joints) against a complete network per
/// joint, with the same tuned values.
fn per_joint(b: &mut Vec<Block>, runs: &Runs) {
    b.push(heading(
        2,
        "Diagnostic: the multi-output reading (a network per joint)",
    ));
    b.push(para(
        "Eqs. (17) and (22)–(24) are written for one output. The library reads them for two \
         joints as one network whose receptive fields (means and widths) are shared by both \
         joints, with one consequent set per joint (`multi_output = \"shared\"`, the default \
         and Table 1). The other reading is a complete single-output network per joint, each \
         with its own means, widths and consequents (`multi_output = \"per-joint\"`, \
         `fcmac::PerOutput`): twice the means and widths, and each joint's fields adapt to \
         its own error only. Below, every scheme runs the paper scenario under both readings \
         with everything else (rates, ranges, gains) as tuned for the shared reading; the \
         ratio is per-joint ÷ shared.",
    ));
    let mut rows = Vec::new();
    for robust in [false, true] {
        let shipped = if robust { &runs.robust } else { &runs.outcomes };
        for (name, label) in paper::SCHEMES {
            let Some(run) = runs
                .per_joint
                .iter()
                .find(|p| p.robust == robust && p.controller == name)
            else {
                continue;
            };
            let Some(shared) = shipped.iter().find(|o| o.controller == *name) else {
                continue;
            };
            let tuning = if robust { "robust" } else { "nominal" };
            let rmse = |x: [f64; 2]| format!("{} / {}", fmt_rmse(x[0]), fmt_rmse(x[1]));
            let mut row = vec![
                (*label).to_owned(),
                tuning.to_owned(),
                rmse(shared.rmse_q),
                torque_cell(&peak_tau(shared)),
            ];
            match &run.outcome {
                Ok(o) => row.extend([
                    rmse(o.rmse_q),
                    torque_cell(&peak_tau(o)),
                    format!(
                        "×{:.2} / ×{:.2}",
                        o.rmse_q[0] / shared.rmse_q[0],
                        o.rmse_q[1] / shared.rmse_q[1]
                    ),
                ]),
                Err(e) => row.extend([format!("failed: {e}"), "—".into(), "—".into()]),
            }
            rows.push(row);
        }
    }
    b.push(Block::Table {
        header: header(&[
            "Scheme",
            "tuning",
            "RMSE j1 / j2, shared (rad)",
            "peak |τ|, shared (N·m)",
            "RMSE j1 / j2, per joint (rad)",
            "peak |τ|, per joint (N·m)",
            "RMSE ratio j1 / j2",
        ]),
        rows,
    });
    b.push(para(
        "The per-joint reading is a measured alternative, not Table 1: the tuned values were \
         chosen for the shared reading, so a large ratio says that those values do not carry \
         over, not that the reading is worse at its own best tuning. The RBF network as \
         shipped adapts its output weights only (fixed centres and widths), so its two \
         readings are the same function with the same adaptation and must give the same \
         numbers: a check of the composite network.",
    ));
}

fn tuning(b: &mut Vec<Block>, tuning: Option<&TuningRecord>) {
    b.push(heading(2, "Tuning record"));
    let Some(t) = tuning else {
        b.push(para(
            "No tuning record (`xtask/tuning-record.json`): the shipped values are the initial \
             choices explained in the parameter table.",
        ));
        return;
    };
    b.push(para(&format!(
        "`cargo xtask tune` gave every scheme the same budget of {} closed-loop runs and \
         the same objective ({}). Design: {}. The chosen values were written into \
         `crates/sim/scenarios/paper.toml`.",
        t.budget, t.objective, t.design
    )));
    for s in &t.searches {
        b.push(Block::Collapsed {
            level: 3,
            title: paper::label(&s.controller).to_owned(),
            blocks: vec![search_table(s)],
        });
    }
}

/// Every candidate of one search, the chosen one marked.
fn search_table(s: &Search) -> Block {
    let mut header: Vec<String> = vec!["#".to_owned()];
    header.extend(s.axes.iter().map(|a| a.name.clone()));
    header.push("RMSE j1 / j2".to_owned());
    header.push("objective".to_owned());
    let rows = s
        .candidates
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut row = vec![if i == s.best {
                format!("**{i} (chosen)**")
            } else if i == 0 {
                "0 (before tuning)".to_owned()
            } else {
                i.to_string()
            }];
            row.extend(s.axes.iter().zip(&c.values).map(|(a, v)| a.display(*v)));
            match (c.rmse_q, &c.failure) {
                (Some(x), _) => {
                    row.push(format!("{} / {}", fmt_rmse(x[0]), fmt_rmse(x[1])));
                    row.push(format!("{:.5}", c.objective()));
                }
                (None, why) => {
                    row.push(format!("failed: {}", why.as_deref().unwrap_or("unknown")));
                    row.push("∞".to_owned());
                }
            }
            row
        })
        .collect();
    Block::Table { header, rows }
}

fn how_to_reproduce(b: &mut Vec<Block>) {
    b.push(heading(2, "How to reproduce"));
    b.push(Block::Code(
        "cargo xtask reproduce-paper            # this report\ncargo xtask reproduce-paper --check    # exits non-zero on a regression or above the paper's bound\ncargo xtask reproduce-paper --check-regression  # CI: exits non-zero on a regression, a departure from the stated settings or a changed verdict\ncargo xtask tune                       # equal-effort search; rewrites the scenario and the record"
            .to_owned(),
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> std::path::PathBuf {
        crate::project_root()
    }

    fn record() -> TuningRecord {
        files::read_json_if_present(&files::tuning_record_path(&root()))
            .expect("the committed tuning record parses")
            .expect("a tuning record is committed")
    }

    /// The tables of `blocks`, collapsed sections included.
    fn tables(blocks: &[Block]) -> Vec<(&[String], &[Vec<String>])> {
        let mut out = Vec::new();
        for b in blocks {
            match b {
                Block::Table { header, rows } => out.push((header.as_slice(), rows.as_slice())),
                Block::Collapsed { blocks, .. } => out.extend(tables(blocks)),
                _ => {}
            }
        }
        out
    }

    #[test]
    fn the_parameter_table_shows_no_json_and_short_numbers() {
        let setup = Setup::load(&root()).expect("the shipped scenario loads");
        let mut b = Vec::new();
        parameters(&mut b, &setup).expect("the parameter section");
        let all = tables(&b);
        let (header, rows) = all[0];
        assert_eq!(header[1], "Value");
        assert_eq!(rows.len(), setup.parameter_rows().len());
        for row in rows {
            let value = &row[1];
            assert!(
                !value.contains(['{', '}', '"']) && !value.contains("null"),
                "JSON left in {value:?}"
            );
            for token in value.split([' ', ',', '[', ']', '(', ')']) {
                let mantissa = token.split('e').next().unwrap_or(token);
                let digits = mantissa
                    .chars()
                    .filter(char::is_ascii_digit)
                    .skip_while(|c| *c == '0')
                    .count();
                assert!(
                    !token.contains('.')
                        || token.parse::<f64>().is_err()
                        || digits <= PARAMETER_DIGITS,
                    "{token:?} in {value:?} has more than {PARAMETER_DIGITS} significant digits"
                );
            }
        }
        let options = rows
            .iter()
            .find(|r| r[0].starts_with("TFCMAC: robust term"))
            .expect("TFCMAC's options row");
        assert!(
            options[1].starts_with("robust = sign, width_floor = "),
            "{options:?}"
        );
        // The scenario file keeps every digit, in a closed section.
        assert!(matches!(b.last(), Some(Block::Collapsed { blocks, .. })
            if matches!(blocks.as_slice(), [Block::Code(toml)] if setup.same_as_toml(toml))));
    }

    #[test]
    fn the_tuning_tables_show_choices_integers_and_plain_decimals() {
        let t = record();
        let mut b = Vec::new();
        tuning(&mut b, Some(&t));
        let all = tables(&b);
        assert_eq!(all.len(), t.searches.len());
        for ((header, rows), s) in all.iter().zip(&t.searches) {
            assert_eq!(rows.len(), s.candidates.len());
            for (k, axis) in s.axes.iter().enumerate() {
                assert_eq!(header[k + 1], axis.name);
                for (row, c) in rows.iter().zip(&s.candidates) {
                    let cell = &row[k + 1];
                    if !axis.choices.is_empty() {
                        assert!(
                            axis.choices.contains(cell),
                            "{cell:?} is no choice of {axis:?}"
                        );
                    } else if axis.integer {
                        assert_eq!(cell.parse::<i64>().ok(), Some(c.values[k] as i64), "{cell}");
                    } else {
                        let v: f64 = cell.parse().expect("a number");
                        assert!(!cell.contains('e'), "{cell} in e notation");
                        assert!(
                            (v - c.values[k]).abs() <= 1e-4 * c.values[k].abs(),
                            "{cell}"
                        );
                    }
                }
            }
        }
        // Every search table sits in its own closed section.
        let Some(Block::Collapsed { blocks, .. }) =
            b.iter().find(|x| matches!(x, Block::Collapsed { .. }))
        else {
            panic!("no closed section: {b:?}");
        };
        assert!(matches!(blocks.as_slice(), [Block::Table { .. }]));
    }

    #[test]
    fn headline_results_are_open_and_every_other_section_closed_with_working_links() {
        let dir = std::env::temp_dir().join(format!("xtask-report-test-{}", std::process::id()));
        let svg = |stem: &str| {
            let path = dir.join(format!("{stem}.svg"));
            files::write(&path, "<svg viewBox=\"0 0 1 1\"></svg>").expect("a test figure");
            Figure {
                caption: format!("caption of {stem}"),
                stem: stem.to_owned(),
                svg: path,
            }
        };
        let figs = [svg("fig4-rbf"), svg("torques"), svg("fig8-errors")];
        let setup = Setup::load(&root()).expect("the shipped scenario loads");
        let table: RmseTable = [("tfcmac".to_owned(), [0.005, 0.004])]
            .into_iter()
            .collect();
        let mut b = vec![Block::Heading(1, "Report".to_owned()), Block::Contents];
        table1(&mut b, &table, &[]);
        figures(&mut b, &figs).expect("figures");
        b.extend(collapsed(|s| parameters(s, &setup)).expect("parameters"));
        b.extend(
            collapsed(|s| {
                tuning(s, Some(&record()));
                Ok(())
            })
            .expect("tuning"),
        );
        how_to_reproduce(&mut b);
        let _ = std::fs::remove_dir_all(&dir);

        let h = doc::html("T", &b);
        let ids: Vec<&str> = h
            .split("id=\"")
            .skip(1)
            .filter_map(|s| s.split('"').next())
            .collect();
        let links: Vec<&str> = h
            .split("href=\"#")
            .skip(1)
            .filter_map(|s| s.split('"').next())
            .collect();
        assert!(links.len() >= 9, "{links:?}");
        for l in &links {
            assert!(ids.contains(l), "the link #{l} points at no id");
        }
        let first_details = h.find("<details").expect("closed sections");
        assert!(
            !h[first_details..]
                .split("<details")
                .skip(1)
                .any(|t| t.split('>').next().is_some_and(|tag| tag.contains("open")))
        );
        // Table 1 and Figs. 4 and 8 come before any closed section; the
        // torque figure is inside one.
        for shown in [
            "table-1-side-by-side",
            "caption of fig4-rbf",
            "caption of fig8-errors",
        ] {
            assert!(h.find(shown).is_some_and(|i| i < first_details), "{shown}");
        }
        assert!(
            h.find("caption of torques")
                .is_some_and(|i| i > first_details)
        );
        assert!(h.contains("<details id=\"parameters\">"));
        assert!(h.contains("<details id=\"tuning-record\">"));
        assert!(h.contains("<h2 id=\"how-to-reproduce\">"));
        // The Markdown holds the same sections as headings.
        let md = doc::markdown(&b);
        for heading in [
            "## Parameters",
            "### The scenario file as run",
            "## Tuning record",
            "### TFCMAC",
        ] {
            assert!(md.contains(&format!("\n{heading}\n")), "{heading}");
        }
    }
}
