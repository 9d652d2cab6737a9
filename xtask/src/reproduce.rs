//! `cargo xtask reproduce-paper`: runs, table, figures, sensitivity, report,
//! checks.

use std::path::{Path, PathBuf};

use sim::plot::{self, Labelled};

use crate::check::{self, ErrataTables, ExpectedResults, Failure, Ranking, RmseTable};
use crate::doc::{self, Block};
use crate::errata;
use crate::paper;
use crate::parallel;
use crate::setup::{self, Error, Outcome, Setup};
use crate::tune::TuningRecord;

/// Path of the committed expected-results file.
pub(crate) fn expected_path(root: &Path) -> PathBuf {
    root.join("xtask/expected-results.json")
}

/// Path of the committed tuning record.
pub(crate) fn tuning_record_path(root: &Path) -> PathBuf {
    root.join("xtask/tuning-record.json")
}

/// All controllers of the report: the four schemes, then the references.
fn all_controllers() -> Vec<&'static str> {
    paper::SCHEMES
        .iter()
        .chain(paper::REFERENCES.iter())
        .map(|(n, _)| *n)
        .collect()
}

/// One closed-loop run of the report's parallel batch.
#[derive(Debug, Clone, Copy)]
enum Job<'a> {
    /// A controller of Table 1 on the shipped scenario.
    Main(&'a str),
    /// A scheme under sensitivity variation `.0`.
    Variation(usize, &'a str),
    /// The affine-consequent TFCMAC diagnostic.
    Affine,
    /// A controller on the plant of `errata::VARIANTS[.0]`.
    Errata(usize, &'a str),
}

/// The runs of one printed-Eq. (29) variant (the errata diagnostic).
struct ErrataRun {
    /// Which terms are printed.
    label: &'static str,
    /// RMSE of the controllers whose run succeeded.
    table: RmseTable,
    /// `label: reason` of the runs that failed.
    failures: Vec<String>,
}

/// The durations of the sensitivity study (s).
const DURATIONS: [f64; 3] = [10.0, 20.0, 40.0];

/// One variation of the sensitivity study.
struct Variation {
    /// `Some((v, t))`: derived from variation `v`'s runs by keeping `t ≤ t`.
    prefix: Option<(usize, f64)>,
    /// What is varied (`duration`, `sample time`, `learning rates`).
    axis: &'static str,
    /// The value, as shown.
    value: String,
    /// The scenario.
    setup: Setup,
}

/// What `reproduce-paper` checks, and so when it exits non-zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum CheckMode {
    /// No check: always exits 0 (after a successful run).
    None,
    /// `--check`: the regression guard, the stated-settings guard and the
    /// paper's TFCMAC bound.
    Full,
    /// `--check-regression`: the regression guard, the stated-settings guard
    /// and a verdict (paper bound, ranking) that differs from the one
    /// recorded in the expected results. Not the bound itself.
    Regression,
}

/// Runs everything, writes the report into `out`, prints the table and the
/// verdicts. Returns `Ok(false)` when `mode` is a check and it fails.
pub(crate) fn reproduce(
    root: &Path,
    out: &Path,
    mode: CheckMode,
    bless: bool,
) -> Result<bool, Error> {
    let start = std::time::Instant::now();
    let setup = Setup::load(root)?;
    let names = all_controllers();
    let available = setup.controllers();
    if let Some(missing) = names.iter().find(|n| !available.iter().any(|a| a == *n)) {
        return Err(Error::Sim(sim::SimError::UnknownController {
            name: (*missing).to_owned(),
            available,
        }));
    }

    // The main runs and the sensitivity variations, all in one parallel batch.
    // The 10 s and 20 s rows are prefixes of the 40 s runs: the loop is
    // causal and fixed-step, so the first 10 s of a 40 s run are the 10 s
    // run (checked in the report against the main runs).
    let mut variations = Vec::new();
    let longest = *DURATIONS.last().expect("durations");
    let long_index = DURATIONS.len() - 1;
    for d in DURATIONS {
        variations.push(Variation {
            axis: "duration",
            value: format!("{d} s"),
            setup: setup.with_duration(longest),
            prefix: (d < longest).then_some((long_index, d)),
        });
    }
    let ts = setup.sample_time();
    for f in [0.5, 2.0] {
        variations.push(Variation {
            axis: "sample time",
            value: format!("{} ms", ts * f * 1e3),
            setup: setup.with_sample_time(ts * f),
            prefix: None,
        });
    }
    for f in [0.5, 2.0] {
        variations.push(Variation {
            axis: "learning rates",
            value: format!("× {f}"),
            setup: setup.with_rates_scaled(f),
            prefix: None,
        });
    }
    let schemes: Vec<&str> = paper::SCHEMES.iter().map(|(n, _)| *n).collect();
    let mut jobs: Vec<Job<'_>> = names.iter().map(|n| Job::Main(n)).collect();
    for (i, v) in variations.iter().enumerate() {
        if v.prefix.is_none() {
            jobs.extend(schemes.iter().map(|n| Job::Variation(i, n)));
        }
    }
    // The diagnostic TFCMAC with an affine consequent, then every controller
    // on each printed-Eq. (29) plant (skipped for a plant that is not the
    // two-link arm, which the stated-settings guard reports anyway).
    let affine_setup = setup.with_affine_tfcmac();
    jobs.push(Job::Affine);
    let arm = setup.two_link_arm();
    if arm.is_some() {
        for k in 0..errata::VARIANTS.len() {
            jobs.extend(names.iter().map(|n| Job::Errata(k, n)));
        }
    }
    let results = parallel::map(&jobs, |job| match *job {
        Job::Main(name) => setup.run(name),
        Job::Variation(v, name) => variations[v].setup.run(name),
        Job::Affine => affine_setup.run("tfcmac"),
        Job::Errata(k, name) => {
            let arm = arm.expect("errata jobs only for the two-link arm");
            let body = errata::PrintedArm {
                arm,
                printed: errata::VARIANTS[k].0,
            };
            setup.run_on_body(name, body)
        }
    });
    eprintln!("runs: {:.2} s", start.elapsed().as_secs_f64());
    let mut outcomes = Vec::new();
    let mut per_variation: Vec<Vec<Result<Outcome, String>>> = vec![Vec::new(); variations.len()];
    let mut affine = None;
    let mut errata_runs: Vec<ErrataRun> = errata::VARIANTS
        .iter()
        .take(if arm.is_some() {
            errata::VARIANTS.len()
        } else {
            0
        })
        .map(|(_, label)| ErrataRun {
            label,
            table: RmseTable::new(),
            failures: Vec::new(),
        })
        .collect();
    for (job, r) in jobs.iter().zip(&results) {
        match *job {
            Job::Main(name) => match r {
                Ok(o) => outcomes.push(o.clone()),
                Err(e) => {
                    return Err(Error::RunFailed {
                        controller: name.to_owned(),
                        reason: e.to_string(),
                    });
                }
            },
            Job::Variation(v, _) => per_variation[v].push(match r {
                Ok(o) => Ok(o.clone()),
                Err(e) => Err(e.to_string()),
            }),
            Job::Affine => affine = r.as_ref().ok().map(|o| o.rmse_q),
            Job::Errata(k, name) => match r {
                Ok(o) => {
                    errata_runs[k].table.insert(name.to_owned(), o.rmse_q);
                }
                Err(e) => errata_runs[k]
                    .failures
                    .push(format!("{}: {e}", paper::label(name))),
            },
        }
    }
    drop(results);
    for (i, v) in variations.iter().enumerate() {
        if let Some((source, t_end)) = v.prefix {
            per_variation[i] = per_variation[source]
                .iter()
                .map(|r| {
                    r.as_ref()
                        .map(|o| setup.prefix(o, t_end))
                        .map_err(Clone::clone)
                })
                .collect();
        }
    }
    // The prefix of the long runs at the shipped duration must reproduce the
    // main runs.
    let prefix_check: Vec<String> = per_variation[long_index]
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .filter_map(|long| {
            let main = outcomes.iter().find(|o| o.controller == long.controller)?;
            let p = setup.prefix(long, setup.duration());
            let d = (0..2)
                .map(|j| (p.rmse_q[j] - main.rmse_q[j]).abs())
                .fold(0.0, f64::max);
            Some(format!("{} |Δ| = {d:.1e}", paper::label(&long.controller)))
        })
        .collect();
    let sensitivity: Vec<(&Variation, RmseTable, Vec<String>)> = variations
        .iter()
        .zip(&per_variation)
        .map(|(v, runs)| {
            let failures = runs
                .iter()
                .zip(&schemes)
                .filter_map(|(r, n)| r.as_ref().err().map(|e| format!("{n}: {e}")))
                .collect();
            let table = runs
                .iter()
                .filter_map(|r| r.as_ref().ok())
                .map(|o| (o.controller.clone(), o.rmse_q))
                .collect();
            (v, table, failures)
        })
        .collect();

    let table: RmseTable = outcomes
        .iter()
        .map(|o| (o.controller.clone(), o.rmse_q))
        .collect();
    let ranking = check::ranking(&table);
    let stated = setup.stated_mismatches();
    let mut bound = stated.clone();
    bound.extend(check::paper_bound(&table));

    let errata_tables: ErrataTables = errata_runs
        .iter()
        .map(|r| (r.label.to_owned(), r.table.clone()))
        .collect();
    let expected_file = expected_path(root);
    if bless {
        let e = ExpectedResults::from_results(&table).with_errata(&errata_tables);
        let json = serde_json::to_string_pretty(&e).expect("expected results serialise");
        setup::write(&expected_file, &(json + "\n"))?;
        println!("blessed {}", expected_file.display());
    }
    let regression = match setup::read(&expected_file) {
        Ok(text) => {
            let expected: ExpectedResults =
                serde_json::from_str(&text).map_err(|source| Error::Json {
                    path: expected_file.clone(),
                    source,
                })?;
            let verdicts = check::verdict_changes(&expected, &table);
            let mut failures = check::regression(&expected, &table);
            failures.extend(check::errata_regression(&expected, &errata_tables));
            Some((expected.clone(), failures, verdicts))
        }
        Err(_) => None,
    };
    let tuning: Option<TuningRecord> = match setup::read(&tuning_record_path(root)) {
        Ok(text) => Some(serde_json::from_str(&text).map_err(|source| Error::Json {
            path: tuning_record_path(root),
            source,
        })?),
        Err(_) => None,
    };

    // Figures.
    let fig_dir = out.join("figures");
    let figures = draw_figures(&outcomes, &fig_dir)?;
    eprintln!("figures: {:.2} s", start.elapsed().as_secs_f64());

    // Report.
    let blocks = report_blocks(&ReportInput {
        setup: &setup,
        outcomes: &outcomes,
        table: &table,
        ranking: &ranking,
        bound: &bound,
        regression: regression
            .as_ref()
            .map(|(e, f, v)| (e, f.as_slice(), v.as_slice())),
        sensitivity: &sensitivity,
        prefix_check: &prefix_check,
        affine,
        errata: &errata_runs,
        tuning: tuning.as_ref(),
        figures: &figures,
    })?;
    setup::write(&out.join("report.md"), &doc::markdown(&blocks))?;
    setup::write(
        &out.join("report.html"),
        &doc::html("Reproduction of Guan, Lin et al. (2018)", &blocks),
    )?;

    // Console.
    println!("{}", console_table(&table));
    println!("{}", ranking_sentence(&ranking));
    if bound.is_empty() {
        println!(
            "paper bound: TFCMAC RMSE ≤ 0.0047 / 0.0032 under the paper's gains, plant and initial state: PASS"
        );
    } else {
        for f in &bound {
            println!("{f}");
        }
    }
    let mut regression_ok = true;
    let mut verdicts_ok = true;
    match &regression {
        Some((e, failures, _)) if failures.is_empty() => println!(
            "regression guard ({}): PASS (rel {:.0e}, abs {:.0e})",
            expected_file.display(),
            e.rel_tol,
            e.abs_tol
        ),
        Some((_, failures, _)) => {
            regression_ok = false;
            for f in failures {
                println!("{f}");
            }
        }
        None => {
            regression_ok = false;
            verdicts_ok = false;
            println!(
                "regression guard: no expected results at {} (create with --bless)",
                expected_file.display()
            );
        }
    }
    if let Some((_, _, changes)) = &regression {
        if changes.is_empty() {
            println!(
                "verdicts: the same as recorded in {}",
                expected_file.display()
            );
        } else {
            verdicts_ok = false;
            for f in changes {
                println!("{f}");
            }
        }
    }
    let ok = match mode {
        CheckMode::None => true,
        CheckMode::Full => bound.is_empty() && regression_ok,
        // The tested combination of the three guards (`check::check_regression`).
        CheckMode::Regression => {
            verdicts_ok
                && regression_ok
                && regression
                    .as_ref()
                    .is_some_and(|(e, _, _)| check::check_regression(e, &table, &stated).is_empty())
        }
    };
    println!("report: {}", out.join("report.html").display());
    eprintln!(
        "reproduce-paper took {:.2} s",
        start.elapsed().as_secs_f64()
    );
    let flag = match mode {
        CheckMode::None => return Ok(true),
        CheckMode::Full => "--check",
        CheckMode::Regression => "--check-regression",
    };
    if mode == CheckMode::Regression {
        println!(
            "--check-regression: judges the regression guard, the stated-settings guard and \
             whether the verdicts above match the recorded ones; the paper bound verdict is \
             `{}`, the ranking verdict `{}`",
            if check::paper_bound(&table).is_empty() {
                "PASS"
            } else {
                "FAIL"
            },
            if ranking.holds_on_both() {
                "holds"
            } else {
                "does NOT hold"
            }
        );
    }
    println!("{flag}: {}", if ok { "PASS" } else { "FAILED" });
    Ok(ok)
}

/// `holds` / `no` per joint, as in the sensitivity table.
fn ranking_cell(r: &Ranking) -> String {
    let v = |b: bool| if b { "holds" } else { "no" };
    format!("j1 {}, j2 {}", v(r.holds[0]), v(r.holds[1]))
}

/// The scheme order per joint, best first.
fn order_cell(r: &Ranking, j: usize) -> String {
    r.order[j]
        .iter()
        .map(|n| paper::label(n))
        .collect::<Vec<_>>()
        .join(" < ")
}

/// TFCMAC against the paper's bound, per joint.
fn bound_cell(table: &RmseTable) -> String {
    let Some(t) = table.get("tfcmac") else {
        return "no TFCMAC run".to_owned();
    };
    let failing: Vec<usize> = check::paper_bound(table)
        .iter()
        .filter_map(|f| match f {
            Failure::AbovePaper { joint, .. } => Some(*joint),
            _ => None,
        })
        .collect();
    let v = |j: usize| {
        if failing.contains(&j) {
            "above"
        } else {
            "within"
        }
    };
    format!(
        "{} / {}: j1 {}, j2 {}",
        fmt_rmse(t[0]),
        fmt_rmse(t[1]),
        v(1),
        v(2)
    )
}

/// The report's "Effect of the errata" section: every controller on the
/// arm of Eq. (29) as printed, per variant, against the corrected runs of
/// Table 1 (`corrected`).
fn errata_section(b: &mut Vec<Block>, corrected: &RmseTable, runs: &[ErrataRun]) {
    b.push(Block::Heading(
        2,
        "Effect of the errata (diagnostic: non-physical plants, not part of Table 1)".to_owned(),
    ));
    if runs.is_empty() {
        b.push(Block::Para(
            "Not run: the scenario's plant is not the paper's two-link arm.".to_owned(),
        ));
        return;
    }
    b.push(Block::Para(
        "Eq. (29) prints three terms that are not the dynamics of the arm it describes \
         (`docs/paper-errata.md`): `M22 = l2 m2`, `V21 = m2 l1 l2 sin q2` (no `q̇1`) and \
         `G1 = (m1+m2) l1 g cos q1 + l2 m2 cos(q1+q2)` (no `g` in the second term). Table 1 \
         uses the corrected equations. To measure what the printed ones would change, every \
         controller is run again with the plant's rigid body replaced by Eq. (29) as printed, \
         one variant per row below. Computed torque then uses the plant's own printed model, \
         so it stays exact for that plant. The four schemes keep the shipped tuned parameters, \
         which were not re-tuned for these plants. Friction, disturbance, reference, initial \
         state, gains and timing are as shipped."
            .to_owned(),
    ));
    b.push(Block::Para(
        "**These plants are not physical.** With the printed `V21`, `Ṁ − 2V` is not skew, so \
         the unforced arm does not conserve energy and the stability argument of the paper does \
         not apply. The printed `G` is not the gradient of any potential, because \
         `∂G1/∂q2 ≠ ∂G2/∂q1`. At the paper's `l2 = 1 m` the printed `M22` is the same number as \
         `m2 l2²`, so it changes nothing here. The printed arm lives in `xtask/src/errata.rs`, \
         not in `robot-dynamics`. None of these numbers is part of Table 1, of `--check`, or of \
         the ranking and bound verdicts."
            .to_owned(),
    ));
    let corrected_rk = check::ranking(corrected);
    let corrected_bound = check::paper_bound(corrected).is_empty();
    let mut rows = vec![vec![
        "corrected (Table 1)".to_owned(),
        order_cell(&corrected_rk, 0),
        order_cell(&corrected_rk, 1),
        ranking_cell(&corrected_rk),
        bound_cell(corrected),
        "—".to_owned(),
    ]];
    for run in runs {
        let rk = check::ranking(&run.table);
        let changes: Vec<&str> = [
            (rk.order != corrected_rk.order, "order of the schemes"),
            (rk.holds != corrected_rk.holds, "paper's ranking verdict"),
            (
                check::paper_bound(&run.table).is_empty() != corrected_bound,
                "TFCMAC bound verdict",
            ),
        ]
        .into_iter()
        .filter_map(|(changed, what)| changed.then_some(what))
        .collect();
        let change = if changes.is_empty() {
            "none".to_owned()
        } else {
            changes.join(", ")
        };
        rows.push(vec![
            run.label.to_owned(),
            order_cell(&rk, 0),
            order_cell(&rk, 1),
            ranking_cell(&rk),
            bound_cell(&run.table),
            change,
        ]);
    }
    b.push(Block::Table {
        header: [
            "Plant",
            "Order, joint 1",
            "Order, joint 2",
            "Paper's ranking",
            "TFCMAC against 0.0047 / 0.0032",
            "Change against Table 1",
        ]
        .iter()
        .map(|s| (*s).to_owned())
        .collect(),
        rows,
    });
    for run in runs {
        b.push(Block::Heading(3, format!("Plant: {}", run.label)));
        let rows = paper::SCHEMES
            .iter()
            .chain(paper::REFERENCES.iter())
            .map(|(name, label)| {
                let mut row = vec![(*label).to_owned()];
                for j in 0..2 {
                    match run.table.get(*name) {
                        Some(x) => {
                            row.push(fmt_rmse(x[j]));
                            row.push(match paper::published(name) {
                                Some(p) => ratio(x[j], p[j]),
                                None => "—".to_owned(),
                            });
                            row.push(match corrected.get(*name) {
                                Some(c) => ratio(x[j], c[j]),
                                None => "—".to_owned(),
                            });
                        }
                        None => row.extend(["failed".to_owned(), "—".to_owned(), "—".to_owned()]),
                    }
                }
                row
            })
            .collect();
        b.push(Block::Table {
            header: [
                "Controller",
                "RMSE joint 1",
                "/ paper",
                "/ corrected",
                "RMSE joint 2",
                "/ paper",
                "/ corrected",
            ]
            .iter()
            .map(|s| (*s).to_owned())
            .collect(),
            rows,
        });
        if !run.failures.is_empty() {
            b.push(Block::Para(format!(
                "Failed runs: {}.",
                run.failures.join("; ")
            )));
        }
    }
}

/// A figure to draw: file stem, caption, and the drawing routine.
type FigureJob<'a> = (
    String,
    String,
    Box<dyn Fn(&Path) -> Result<(), sim::SimError> + Sync + 'a>,
);

/// A figure written in both formats.
struct Figure {
    caption: String,
    stem: String,
    svg: PathBuf,
}

fn draw_figures(outcomes: &[Outcome], dir: &Path) -> Result<Vec<Figure>, Error> {
    let find = |n: &str| outcomes.iter().find(|o| o.controller == n);
    let mut jobs: Vec<FigureJob<'_>> = Vec::new();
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
    let schemes: Vec<Labelled<'_>> = paper::SCHEMES
        .iter()
        .filter_map(|(n, l)| find(n).map(|o| Labelled::new(l, &o.trace)))
        .collect();
    let everything: Vec<Labelled<'_>> = paper::SCHEMES
        .iter()
        .chain(paper::REFERENCES.iter())
        .filter_map(|(n, l)| find(n).map(|o| Labelled::new(l, &o.trace)))
        .collect();
    {
        let s = schemes.clone();
        jobs.push((
            "fig8-errors".to_owned(),
            "Fig. 8 — tracking error of the four schemes on common axes: (a) joint 1, (b) joint 2."
                .to_owned(),
            Box::new(move |p: &Path| {
                plot::error_comparison_figure(&s, "Fig. 8: tracking error of the four schemes", p)
            }),
        ));
    }
    {
        let s = everything.clone();
        jobs.push((
            "torques".to_owned(),
            "Control torques τ₁, τ₂ of every controller (not in the paper).".to_owned(),
            Box::new(move |p: &Path| plot::torque_figure(&s, "Control torques", p)),
        ));
    }
    {
        let s = everything.clone();
        jobs.push((
            "lyapunov".to_owned(),
            "Lyapunov function L₁(t) = ½ αᵀ M α on a log axis (not in the paper).".to_owned(),
            Box::new(move |p: &Path| plot::lyapunov_figure(&s, "Lyapunov function L₁(t)", p)),
        ));
    }
    for (name, label) in paper::SCHEMES.iter() {
        let Some(o) = find(name) else { continue };
        if o.trace.f_hat.is_empty() || o.trace.f_star.is_empty() {
            continue;
        }
        let title = format!("{label}: approximator output fˆ against the true term f*");
        jobs.push((
            format!("approximation-{name}"),
            format!("{label}: approximator output f̂ against the true model term f* = M q̈_r + V q̇_r + G + F (not in the paper)."),
            Box::new(move |p: &Path| plot::approximation_figure(&o.trace, &title, p)),
        ));
    }
    let mut tasks: Vec<(usize, plot::ImageFormat)> = Vec::new();
    for i in 0..jobs.len() {
        for f in plot::ImageFormat::ALL {
            tasks.push((i, f));
        }
    }
    let results = parallel::map(&tasks, |&(i, f)| {
        let path = dir.join(format!("{}.{}", jobs[i].0, f.extension()));
        (jobs[i].2)(&path)
    });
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

fn fmt_rmse(v: f64) -> String {
    format!("{v:.5}")
}

fn ratio(ours: f64, theirs: f64) -> String {
    format!("{:.2}", ours / theirs)
}

/// Table 1 side by side, as rows: scheme, ours j1, paper j1, ratio, ours j2,
/// paper j2, ratio.
fn table_rows(table: &RmseTable) -> Vec<Vec<String>> {
    paper::SCHEMES
        .iter()
        .chain(paper::REFERENCES.iter())
        .filter_map(|(name, label)| {
            let ours = table.get(*name)?;
            let mut row = vec![(*label).to_owned()];
            for j in 0..2 {
                row.push(fmt_rmse(ours[j]));
                match paper::published(name) {
                    Some(p) => {
                        row.push(format!("{:.4}", p[j]));
                        row.push(ratio(ours[j], p[j]));
                    }
                    None => {
                        row.push("—".to_owned());
                        row.push("—".to_owned());
                    }
                }
            }
            Some(row)
        })
        .collect()
}

const TABLE_HEADER: [&str; 7] = [
    "Controller",
    "RMSE joint 1 (ours)",
    "joint 1 (paper)",
    "ratio",
    "RMSE joint 2 (ours)",
    "joint 2 (paper)",
    "ratio",
];

fn console_table(table: &RmseTable) -> String {
    let mut s = String::from("Table 1 — RMSE of joint positions (rad), ours against the paper's\n");
    s.push_str(&format!(
        "{:<32} {:>10} {:>9} {:>6}   {:>10} {:>9} {:>6}\n",
        "controller", "ours j1", "paper j1", "ratio", "ours j2", "paper j2", "ratio"
    ));
    for row in table_rows(table) {
        s.push_str(&format!(
            "{:<32} {:>10} {:>9} {:>6}   {:>10} {:>9} {:>6}\n",
            row[0], row[1], row[2], row[3], row[4], row[5], row[6]
        ));
    }
    s
}

pub(crate) fn ranking_sentence(r: &Ranking) -> String {
    let order = |j: usize| {
        r.order[j]
            .iter()
            .map(|n| paper::label(n))
            .collect::<Vec<_>>()
            .join(" < ")
    };
    let verdict = |b: bool| if b { "holds" } else { "does NOT hold" };
    format!(
        "paper's ranking TFCMAC < RCMAC < CMAC < RBF: joint 1 {} (ours: {}), joint 2 {} (ours: {})",
        verdict(r.holds[0]),
        order(0),
        verdict(r.holds[1]),
        order(1)
    )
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

struct ReportInput<'a> {
    setup: &'a Setup,
    outcomes: &'a [Outcome],
    table: &'a RmseTable,
    ranking: &'a Ranking,
    bound: &'a [Failure],
    /// The expected results, the regression failures and the verdict changes.
    regression: Option<(&'a ExpectedResults, &'a [Failure], &'a [Failure])>,
    sensitivity: &'a [(&'a Variation, RmseTable, Vec<String>)],
    prefix_check: &'a [String],
    affine: Option<[f64; 2]>,
    errata: &'a [ErrataRun],
    tuning: Option<&'a TuningRecord>,
    figures: &'a [Figure],
}

fn report_blocks(r: &ReportInput<'_>) -> Result<Vec<Block>, Error> {
    let mut b = Vec::new();
    let h = |l: u8, s: &str| Block::Heading(l, s.to_owned());
    let p = |s: &str| Block::Para(s.to_owned());
    b.push(h(
        1,
        "Reproduction of Guan, Lin et al. (2018), Table 1 and Figs. 4–8",
    ));
    b.push(p(
        "Robust adaptive tracking control of a two-link manipulator with a TSK fuzzy CMAC \
         (RATFC), compared with RBF, CMAC and recurrent CMAC approximators in the same \
         computed-torque loop (Section V of the paper), plus a PD loop and computed torque with \
         the exact model as references. Generated by `cargo xtask reproduce-paper`; every \
         number below comes from this run.",
    ));
    b.push(h(2, "Table 1, side by side"));
    b.push(Block::Table {
        header: TABLE_HEADER.iter().map(|s| (*s).to_owned()).collect(),
        rows: table_rows(r.table),
    });
    b.push(p(&format!(
        "RMSE of the joint positions over the whole run (rad); ratio = ours / paper. Velocity \
         RMSE (rad/s): {}.",
        r.outcomes
            .iter()
            .map(|o| format!(
                "{} {:.5} / {:.5}",
                paper::label(&o.controller),
                o.rmse_qd[0],
                o.rmse_qd[1]
            ))
            .collect::<Vec<_>>()
            .join("; ")
    )));
    b.push(p(
        "Control effort (not in the paper; Table 1 scores tracking only): peak and RMS torque \
         per joint. Low RMSE bought with large, chattering torques is visible here and in the \
         torque figure.",
    ));
    b.push(Block::Table {
        header: [
            "Controller",
            "peak |τ₁| (N·m)",
            "peak |τ₂| (N·m)",
            "RMS τ₁ (N·m)",
            "RMS τ₂ (N·m)",
        ]
        .iter()
        .map(|s| (*s).to_owned())
        .collect(),
        rows: r
            .outcomes
            .iter()
            .map(|o| {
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
            })
            .collect(),
    });
    b.push(h(2, "Verdicts"));
    let mut verdicts = vec![format!("**Ranking.** {}.", ranking_sentence(r.ranking))];
    if r.ranking.holds_on_both() {
        verdicts.push(
            "The paper's ranking is reproduced on both joints under equal tuning.".to_owned(),
        );
    } else {
        verdicts.push(
            "**The paper's ranking is not reproduced under equal tuning** on the joint(s) marked \
             above."
                .to_owned(),
        );
        verdicts.push(why_not(r.table));
    }
    if r.bound.is_empty() {
        verdicts.push(
            "**Paper bound.** TFCMAC's RMSE is at or below the paper's 0.0047 / 0.0032 under the \
             paper's stated gains, plant and initial state: pass."
                .to_owned(),
        );
    } else {
        for f in r.bound {
            verdicts.push(format!("**Failed:** {f}."));
        }
    }
    match r.regression {
        Some((e, [], _)) => verdicts.push(format!(
            "**Regression guard.** Table 1 and the errata diagnostic match \
             `xtask/expected-results.json` within |Δ| ≤ {:.0e} + {:.0e}·|expected|: pass.",
            e.abs_tol, e.rel_tol
        )),
        Some((_, f, _)) => {
            for x in f {
                verdicts.push(format!("**Regression guard failed.** {x}"));
            }
        }
        None => verdicts.push("**Regression guard.** No expected-results file.".to_owned()),
    }
    match r.regression {
        Some((_, _, [])) => verdicts.push(
            "**Recorded verdicts.** The paper-bound and ranking verdicts are the ones \
             `xtask/expected-results.json` records: pass (`--check-regression`)."
                .to_owned(),
        ),
        Some((_, _, v)) => {
            for x in v {
                verdicts.push(format!("**Recorded verdicts failed.** {x}."));
            }
        }
        None => {}
    }
    b.push(Block::List(verdicts));

    b.push(h(2, "Figures"));
    for fig in r.figures {
        let svg_text = setup::read(&fig.svg)?;
        b.push(Block::Figure {
            caption: fig.caption.clone(),
            png: format!("figures/{}.png", fig.stem),
            svg: format!("figures/{}.svg", fig.stem),
            svg_text,
        });
    }

    b.push(h(2, "Parameters"));
    b.push(p(
        "Every parameter of the run. `paper` marks values Section V states; `chosen` marks \
         values the paper leaves unstated, with the reason for the choice.",
    ));
    b.push(Block::Table {
        header: ["Parameter", "Value", "Source", "Why this value"]
            .iter()
            .map(|s| (*s).to_owned())
            .collect(),
        rows: r
            .setup
            .parameter_rows()
            .into_iter()
            .map(|row| vec![row.name, row.value, row.source.to_owned(), row.reason])
            .collect(),
    });
    b.push(h(3, "The scenario file as run"));
    b.push(Block::Code(r.setup.to_toml()?));

    b.push(h(2, "Sensitivity"));
    b.push(p(
        "The RMSE table of the four schemes when one unstated setting changes, everything else \
         as shipped. A conclusion is robust when the ranking column stays the same.",
    ));
    let mut rows = Vec::new();
    for (v, table, failures) in r.sensitivity {
        let rk = check::ranking(table);
        let mut row = vec![format!("{} = {}", v.axis, v.value)];
        for (name, _) in paper::SCHEMES.iter() {
            row.push(match table.get(*name) {
                Some(x) => format!("{} / {}", fmt_rmse(x[0]), fmt_rmse(x[1])),
                None => "failed".to_owned(),
            });
        }
        row.push(format!(
            "j1 {}, j2 {}",
            if rk.holds[0] { "holds" } else { "no" },
            if rk.holds[1] { "holds" } else { "no" }
        ));
        rows.push(row);
        if !failures.is_empty() {
            rows.push(vec![format!("  failures: {}", failures.join("; "))]);
        }
    }
    let mut header = vec!["Variation".to_owned()];
    header.extend(paper::SCHEMES.iter().map(|(_, l)| format!("{l} (j1 / j2)")));
    header.push("Paper's ranking".to_owned());
    for row in &mut rows {
        row.resize(header.len(), String::new());
    }
    b.push(Block::Table { header, rows });
    b.push(p(&format!(
        "The 10 s and 20 s rows are the first 10 s and 20 s of the 40 s runs (the loop is \
         causal and fixed-step). Check: the first {} s of each 40 s run against the main run: {}.",
        r.setup.duration(),
        r.prefix_check.join(", ")
    )));

    b.push(h(
        2,
        "Diagnostic: TFCMAC with an affine consequent (not the paper's)",
    ));
    match r.affine {
        Some(a) => {
            let row =
                |label: &str, x: [f64; 2]| vec![label.to_owned(), fmt_rmse(x[0]), fmt_rmse(x[1])];
            let mut rows = vec![row("TFCMAC with affine consequent w = p₀ + Σ pᵢXᵢ", a)];
            for (name, label) in [
                ("tfcmac", "TFCMAC as shipped (paper's w = Σ pᵢXᵢ)"),
                ("cmac", "CMAC"),
            ] {
                if let Some(x) = r.table.get(name) {
                    rows.push(row(label, *x));
                }
            }
            b.push(p(
                "To test the explanation that the paper-literal consequent, which has no \
                 constant term, holds TFCMAC back, the shipped TFCMAC is run again with only \
                 the consequent form changed. Everything else, tuned values included, is kept. \
                 This is not the paper's Eq. (11) and is not part of Table 1.",
            ));
            b.push(Block::Table {
                header: ["Run", "RMSE joint 1", "RMSE joint 2"]
                    .iter()
                    .map(|s| (*s).to_owned())
                    .collect(),
                rows,
            });
        }
        None => b.push(p("The affine-consequent diagnostic run failed.")),
    }

    errata_section(&mut b, r.table, r.errata);

    b.push(h(2, "Tuning record"));
    match r.tuning {
        None => b.push(p(
            "No tuning record (`xtask/tuning-record.json`): the shipped values are the initial \
             choices explained in the parameter table.",
        )),
        Some(t) => {
            b.push(p(&format!(
                "`cargo xtask tune` gave every scheme the same budget of {} closed-loop runs and \
                 the same objective ({}). Design: {}. The chosen values were written into \
                 `crates/sim/scenarios/paper.toml`.",
                t.budget, t.objective, t.design
            )));
            for s in &t.searches {
                b.push(h(3, paper::label(&s.controller)));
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
                        row.extend(c.values.iter().map(|v| format!("{v:.4e}")));
                        match (c.rmse_q, &c.failure) {
                            (Some(x), _) => {
                                row.push(format!("{} / {}", fmt_rmse(x[0]), fmt_rmse(x[1])));
                                row.push(format!("{:.5}", c.objective()));
                            }
                            (None, why) => {
                                row.push(format!(
                                    "failed: {}",
                                    why.as_deref().unwrap_or("unknown")
                                ));
                                row.push("∞".to_owned());
                            }
                        }
                        row
                    })
                    .collect();
                b.push(Block::Table { header, rows });
            }
        }
    }
    b.push(h(2, "How to reproduce"));
    b.push(Block::Code(
        "cargo xtask reproduce-paper            # this report\ncargo xtask reproduce-paper --check    # exits non-zero on a regression or above the paper's bound\ncargo xtask reproduce-paper --check-regression  # CI: exits non-zero on a regression, a departure from the stated settings or a changed verdict\ncargo xtask tune                       # equal-effort search; rewrites the scenario and the record"
            .to_owned(),
    ));
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(values: &[(&str, [f64; 2])]) -> RmseTable {
        values.iter().map(|(n, v)| ((*n).to_owned(), *v)).collect()
    }

    fn corrected() -> RmseTable {
        table(&[
            ("rbf", [0.011, 0.006]),
            ("cmac", [0.0048, 0.0035]),
            ("rcmac", [0.0050, 0.0039]),
            ("tfcmac", [0.0055, 0.0037]),
            ("pd", [0.068, 0.029]),
            ("computed-torque", [0.0078, 0.0044]),
        ])
    }

    /// The summary table's rows of `errata_section`.
    fn summary_rows(runs: &[ErrataRun]) -> Vec<Vec<String>> {
        let mut b = Vec::new();
        errata_section(&mut b, &corrected(), runs);
        let Some(Block::Table { rows, .. }) = b.iter().find(|x| matches!(x, Block::Table { .. }))
        else {
            panic!("no summary table: {b:?}");
        };
        rows.clone()
    }

    #[test]
    fn the_errata_summary_names_exactly_what_changed() {
        let run = |label: &'static str, t: RmseTable| ErrataRun {
            label,
            table: t,
            failures: Vec::new(),
        };
        let mut swapped = corrected();
        swapped.insert("rcmac".to_owned(), [0.0047, 0.0039]);
        let mut within = corrected();
        within.insert("tfcmac".to_owned(), [0.0046, 0.0031]);
        let mut paper = corrected();
        for (n, v) in [
            ("tfcmac", [0.0040, 0.0030]),
            ("rcmac", [0.0041, 0.0031]),
            ("cmac", [0.0042, 0.0032]),
        ] {
            paper.insert(n.to_owned(), v);
        }
        let rows = summary_rows(&[
            run("same", corrected()),
            run("swapped", swapped),
            run("within", within),
            run("paper", paper),
        ]);
        let change = |i: usize| rows[i].last().unwrap().clone();
        assert_eq!(rows[0][0], "corrected (Table 1)");
        assert_eq!(change(1), "none");
        assert_eq!(rows[2][1], "RCMAC < CMAC < TFCMAC < RBF");
        assert_eq!(change(2), "order of the schemes");
        assert_eq!(rows[3][4], "0.00460 / 0.00310: j1 within, j2 within");
        assert_eq!(change(3), "order of the schemes, TFCMAC bound verdict");
        assert_eq!(rows[4][3], "j1 holds, j2 holds");
        assert_eq!(
            change(4),
            "order of the schemes, paper's ranking verdict, TFCMAC bound verdict"
        );
    }

    #[test]
    fn failed_errata_runs_are_reported_and_a_non_two_link_plant_skips_the_section() {
        let mut t = corrected();
        t.remove("pd");
        let runs = [ErrataRun {
            label: "printed G1 only",
            table: t,
            failures: vec!["PD: diverged".to_owned()],
        }];
        let mut b = Vec::new();
        errata_section(&mut b, &corrected(), &runs);
        let md = doc::markdown(&b);
        assert!(
            md.contains("| PD | failed | — | — | failed | — | — |"),
            "{md}"
        );
        assert!(md.contains("Failed runs: PD: diverged."), "{md}");
        assert!(md.contains("not physical"), "{md}");
        let mut none = Vec::new();
        errata_section(&mut none, &corrected(), &[]);
        assert!(doc::markdown(&none).contains("Not run"));
    }
}
