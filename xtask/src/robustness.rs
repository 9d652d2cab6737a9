//! `cargo xtask robustness`: runs the shipped fault scenarios, the Monte
//! Carlo sweep and its one-factor-at-a-time variants, and writes
//! `docs/robustness.md` (and its box plot) from the results, so that the page
//! always describes the controllers of `paper.toml`.

use std::path::Path;
use std::time::Instant;

use sim::spec::{SweepParam, SweepSpec};
use sim::{Experiment, RunOptions, Scenario};

use crate::doc::{self, Block};
use crate::error::Error;
use crate::files;
use crate::format::significant;

/// The shipped fault scenarios with the fault each one adds, in table order.
const FAULTS: &[(&str, &str)] = &[
    (
        "faults-payload.toml",
        "`m2` +50 % (2.3 → 3.45 kg) from t = 5 s; computed-torque keeps the nominal model",
    ),
    (
        "faults-mismatch.toml",
        "computed-torque's model: `m1` −20 %, `m2` +30 %, `l2` +10 % (the other controllers use no model)",
    ),
    (
        "faults-friction.toml",
        "Coulomb 0.02 → 0.5 N·m plus viscous 1.0 N·m·s/rad; computed-torque keeps the paper's friction",
    ),
    (
        "faults-disturbance.toml",
        "+2 N·m step on joint 1 from 3 s; 5 N·m, 20 rad/s burst on both joints for 6–6.5 s (on top of Eq. (31))",
    ),
    (
        "faults-noise.toml",
        "Gaussian noise, σ = 1e-4 rad on `q`, 1e-3 rad/s on `q̇`, seed 7",
    ),
    (
        "faults-delay.toml",
        "the controller at `t_k` sees the state of `t_(k−2)` (2 ms)",
    ),
    (
        "faults-torque-limit.toml",
        "applied torque clipped to ±60 N·m (joint 1), ±30 N·m (joint 2)",
    ),
];

/// The factors of the one-factor-at-a-time sweeps: a name and the prefix
/// of the sweep keys it keeps.
const FACTORS: &[(&str, &str)] = &[
    ("masses only", "plant.model."),
    ("disturbance only", "plant.disturbance."),
    ("initial position only", "initial_state."),
];

/// Default sample counts: the Monte Carlo sweep and each one-factor sweep.
pub(crate) const DEFAULT_SAMPLES: usize = 1000;
pub(crate) const DEFAULT_FACTOR_SAMPLES: usize = 100;
/// The master seed of every sweep on the page.
const SEED: u64 = 1;
/// The longest measurement delay of the delay-margin table (samples).
const MAX_DELAY: usize = 5;

/// One controller's outcome in one fault scenario.
struct Cell {
    /// Joint-averaged RMSE, or the time the run was stopped.
    rmse: Result<f64, f64>,
    max_after: Option<f64>,
    peak_tau: f64,
}

/// Runs everything and writes the page (or prints it with `dry_run`).
pub(crate) fn robustness(
    root: &Path,
    samples: usize,
    factor_samples: usize,
    dry_run: bool,
) -> Result<bool, Error> {
    let dir = root.join("crates/sim/scenarios");
    let started = Instant::now();
    let paper = Scenario::load(&dir.join("paper.toml"))?;
    let names = paper.controller_names();
    let mut rows = vec![("nominal (`paper.toml`)".to_owned(), fault_row(&paper)?)];
    for (file, _) in FAULTS {
        let s = Scenario::load(&dir.join(file))?;
        rows.push((format!("`{file}`"), fault_row(&s)?));
    }
    eprintln!("fault runs: {:.1} s", started.elapsed().as_secs_f64());

    let started = Instant::now();
    let sweep_scn = Scenario::load(&dir.join("sweep-paper.toml"))?;
    let spec = sweep_scn
        .sweep
        .clone()
        .expect("sweep-paper.toml has a [sweep] table");
    let records = run_sweep(&sweep_scn, samples)?;
    let summary = sim::build::summarize(SEED, &keys(&spec), &records);
    eprintln!(
        "sweep ({samples} samples): {:.1} s",
        started.elapsed().as_secs_f64()
    );

    let mut factors = Vec::new();
    for (name, prefix) in FACTORS {
        let started = Instant::now();
        let params: Vec<SweepParam> = spec
            .params
            .iter()
            .filter(|p| p.key.starts_with(prefix))
            .cloned()
            .collect();
        let one = sweep_scn.edit(|s| {
            s.sweep = Some(SweepSpec {
                controllers: spec.controllers.clone(),
                params: params.clone(),
            });
        })?;
        let keys: Vec<String> = params.iter().map(|p| p.key.clone()).collect();
        let recs = run_sweep(&one, factor_samples)?;
        factors.push((
            *name,
            keys.clone(),
            sim::build::summarize(SEED, &keys, &recs),
        ));
        eprintln!(
            "{name} ({factor_samples} samples): {:.1} s",
            started.elapsed().as_secs_f64()
        );
    }

    // The robust-tuned controllers (`paper-robust.toml`), when tuned: the
    // same fault scenarios and sweep with their controller blocks.
    let started = Instant::now();
    let robust_file = root.join(crate::tune_robust::ROBUST_SCENARIO);
    let robust = if robust_file.exists() {
        let controllers = Scenario::load(&robust_file)?.controllers.clone();
        let with = move |s: &Scenario| s.edit(|x| x.controllers.clone_from(&controllers));
        let mut rows = vec![(
            "nominal (`paper-robust.toml`)".to_owned(),
            fault_row(&with(&paper)?)?,
        )];
        for (file, _) in FAULTS {
            let s = Scenario::load(&dir.join(file))?;
            rows.push((format!("`{file}`"), fault_row(&with(&s)?)?));
        }
        let records = run_sweep(&with(&sweep_scn)?, samples)?;
        let summary = sim::build::summarize(SEED, &keys(&spec), &records);
        Some((rows, records, summary, with))
    } else {
        None
    };
    // Delay margin: the delay scenario with 0 … MAX_DELAY samples, both tunings.
    let delay_scn = Scenario::load(&dir.join("faults-delay.toml"))?;
    let mut delays = Vec::new();
    for tuning in ["nominal", "robust"] {
        let mut rows = Vec::new();
        for d in 0..=MAX_DELAY {
            let s = delay_scn.edit(|x| {
                if let Some(f) = &mut x.faults {
                    f.delay_samples = d;
                }
            })?;
            let s = match (&robust, tuning) {
                (Some((.., with)), "robust") => with(&s)?,
                (None, "robust") => continue,
                _ => s,
            };
            rows.push((format!("{d} ({d} ms)"), fault_row(&s)?));
        }
        if !rows.is_empty() {
            delays.push((tuning, rows));
        }
    }
    eprintln!(
        "robust-tuned runs and delay margins: {:.1} s",
        started.elapsed().as_secs_f64()
    );
    let robust_parts = robust
        .as_ref()
        .map(|(rows, _, summary, _)| (rows.as_slice(), summary));

    let page = render(
        &names,
        &rows,
        &spec,
        samples,
        &summary,
        factor_samples,
        &factors,
        robust_parts,
        &delays,
    );
    // The nominal runs must be Table 1 as recorded; if not, `paper.toml`
    // changed without `reproduce-paper --bless`, and the page would describe
    // controllers the reproduction does not.
    let path = files::expected_path(root);
    let expected: crate::check::ExpectedResults = serde_json::from_str(&files::read(&path)?)
        .map_err(|source| Error::Json { path, source })?;
    if let Err(why) = nominal_row_matches(&page, &names, &expected.rmse_q) {
        eprintln!(
            "the nominal runs are not Table 1 as recorded ({why}); bless the reproduction first"
        );
        return Ok(false);
    }
    if dry_run {
        println!("{page}");
        return Ok(true);
    }
    let docs = root.join("docs");
    sim::plot::boxplot::sweep_boxplot(
        &records,
        &format!("RMSE over {samples} samples of sweep-paper.toml (seed {SEED})"),
        &docs.join("robustness-boxplot.svg"),
    )?;
    if let Some((_, records, ..)) = &robust {
        sim::plot::boxplot::sweep_boxplot(
            records,
            &format!(
                "RMSE over {samples} samples of sweep-paper.toml (seed {SEED}), robust-tuned controllers"
            ),
            &docs.join("robustness-boxplot-robust.svg"),
        )?;
    }
    files::write(&docs.join("robustness.md"), &page)?;
    eprintln!("wrote docs/robustness.md and docs/robustness-boxplot.svg");
    Ok(true)
}

fn keys(spec: &SweepSpec) -> Vec<String> {
    spec.params.iter().map(|p| p.key.clone()).collect()
}

fn run_sweep(s: &Scenario, samples: usize) -> Result<Vec<sim::build::Record>, Error> {
    let opts = sim::build::SweepOptions {
        samples,
        seed: SEED,
        shard: sim::build::Shard::ALL,
    };
    Ok(sim::sweep(s, &opts, &|| {})?)
}

/// Every controller of `s`, run once.
fn fault_row(s: &Scenario) -> Result<Vec<Cell>, Error> {
    let exp = Experiment::new(s);
    let n = s.dof();
    let mut out = Vec::new();
    for name in s.controller_names() {
        let run = exp.run(&name, RunOptions::default())?;
        let peak_tau = run.trace.tau.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
        let cell = match (&run.failure, &run.metrics) {
            (None, Some(m)) => Cell {
                rmse: Ok((m.rmse_q.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt()),
                max_after: m.max_error_after_settling.iter().copied().reduce(f64::max),
                peak_tau,
            },
            (Some(f), _) => Cell {
                rmse: Err(f.t),
                max_after: None,
                peak_tau,
            },
            (None, None) => unreachable!("a run without failure has metrics"),
        };
        out.push(cell);
    }
    Ok(out)
}

fn e3(v: f64) -> String {
    format!("{v:.2e}")
}

/// Labelled rows of cells, one cell per controller.
type FaultRows = Vec<(String, Vec<Cell>)>;

/// The fault rows and the sweep summary of the robust-tuned controllers.
type RobustParts<'a> = Option<(&'a [(String, Vec<Cell>)], &'a sim::build::SweepSummary)>;

#[allow(clippy::too_many_arguments)] // one argument per section of the page
fn render(
    names: &[String],
    rows: &[(String, Vec<Cell>)],
    spec: &SweepSpec,
    samples: usize,
    summary: &sim::build::SweepSummary,
    factor_samples: usize,
    factors: &[(&str, Vec<String>, sim::build::SweepSummary)],
    robust: RobustParts<'_>,
    delays: &[(&str, FaultRows)],
) -> String {
    let head = |first: &str| {
        std::iter::once(first.to_owned())
            .chain(names.iter().map(|n| format!("`{n}`")))
            .collect::<Vec<_>>()
    };
    let para = |s: &str| Block::Para(s.to_owned());
    let table_of =
        |first: &str, rows: &[(String, Vec<Cell>)], f: &dyn Fn(&Cell) -> String| Block::Table {
            header: head(first),
            rows: rows
                .iter()
                .map(|(name, cells)| {
                    std::iter::once(name.clone())
                        .chain(cells.iter().map(f))
                        .collect()
                })
                .collect(),
        };
    let fault_table = |f: &dyn Fn(&Cell) -> String| table_of("scenario", rows, f);
    let rmse_cell = |c: &Cell| match c.rmse {
        Ok(v) => e3(v),
        Err(t) => format!("stopped at t = {} s", significant(t, 3)),
    };
    let mut factor_rows = vec![
        std::iter::once(format!("all ({samples} samples)"))
            .chain(summary.controllers.iter().map(factor_cell))
            .collect::<Vec<_>>(),
    ];
    for (name, keys, s) in factors {
        let drawn: Vec<String> = keys.iter().map(|k| format!("`{k}`")).collect();
        factor_rows.push(
            std::iter::once(format!("{name}: {}", drawn.join(", ")))
                .chain(s.controllers.iter().map(factor_cell))
                .collect(),
        );
    }
    let mut readings: Vec<String> = summary
        .controllers
        .iter()
        .enumerate()
        .filter(|(_, c)| c.failures > 0)
        .map(|(i, c)| {
            let causes: Vec<String> = factors
                .iter()
                .filter(|(_, _, s)| s.controllers[i].failures > 0)
                .map(|(name, _, s)| {
                    format!("{name} ({} of {factor_samples})", s.controllers[i].failures)
                })
                .collect();
            format!(
                "`{}` fails on {} of {samples} samples; alone, {}.",
                c.controller,
                c.failures,
                if causes.is_empty() {
                    "no single factor makes it fail (only their combination does)".to_owned()
                } else {
                    format!("these factors make it fail: {}", causes.join("; "))
                }
            )
        })
        .collect();
    if readings.is_empty() {
        readings.push("No controller fails on any sample.".to_owned());
    }
    let blocks = vec![
        Block::Heading(1, "Robustness: faults, uncertainty and a Monte Carlo study".to_owned()),
        para(
            "This page is written by `cargo xtask robustness` from the runs it \
             describes; rerun it after changing a controller (every scenario here \
             extends `crates/sim/scenarios/paper.toml`, so it runs the controllers \
             of Table 1). The paper claims robustness to \"parameter disturbances, \
             external interference and unmodeled dynamics\" but shows one nominal \
             run.",
        ),
        Block::Heading(2, "How to reproduce".to_owned()),
        Block::Code(
            "cargo xtask robustness    # this page; --samples N, --factor-samples N, --dry-run\n\
             cargo run --release -p sim-cli -- compare crates/sim/scenarios/faults-delay.toml -o out   \
             # one fault scenario"
                .to_owned(),
        ),
        para(
            "Every fault scenario is `paper.toml` plus a `[faults]` table (keys: \
             the `sim::spec::faults` module docs); all carry `error_bound = 1.0` \
             rad, so a run whose error leaves ±1 rad is stopped and reported \
             instead of running on.",
        ),
        Block::Table {
            header: vec!["file".to_owned(), "fault".to_owned()],
            rows: FAULTS
                .iter()
                .map(|(f, d)| vec![format!("`{f}`"), (*d).to_owned()])
                .collect(),
        },
        Block::Heading(2, "Fault runs (10 s, 1 kHz)".to_owned()),
        para(
            "Joint-averaged position RMSE `sqrt((RMSE_1² + RMSE_2²)/2)` (rad) over \
             the whole run:",
        ),
        fault_table(&rmse_cell),
        para("Worst error after settling, `max_j max_(t ≥ 1 s) |e_j|` (rad):"),
        fault_table(&|c| c.max_after.map_or_else(|| "—".to_owned(), e3)),
        para(
            "Peak commanded torque `max_(j,k) |τ_j(t_k)|` (N·m; for a stopped run, \
             up to the stop). With torque limits the applied torque is clipped, \
             the commanded one is not:",
        ),
        fault_table(&|c| significant(c.peak_tau, 3)),
        Block::Heading(2, format!("Monte Carlo sweep ({samples} samples)")),
        Block::Para(format!(
            "`crates/sim/scenarios/sweep-paper.toml`, seed {SEED}; each sample draws"
        )),
        Block::List(
            spec.params
                .iter()
                .map(|p| match p.truncate {
                    Some([lo, hi]) => format!("`{}` ~ {} on [{lo}, {hi}]", p.key, dist(&p.dist)),
                    None => format!("`{}` ~ {}", p.key, dist(&p.dist)),
                })
                .collect(),
        ),
        para(
            "Computed-torque is built on each sample's drawn plant (its exact \
             model), so it stays the upper bracket. A failed sample (|e| > 1 rad, \
             or a non-finite state) is excluded from the statistics and counted.",
        ),
        stats_table(summary),
        para("![Box plot of the RMSE per controller](robustness-boxplot.svg)"),
        para(
            "Box plot (`docs/robustness-boxplot.svg`): quartiles with a line at \
             the median, whiskers to 1.5 IQR, outliers as points, failed samples \
             counted under the box.",
        ),
        Block::Heading(
            2,
            format!("What causes the failures: one factor at a time ({factor_samples} samples each)"),
        ),
        Block::Para(format!(
            "The same sweep with only one group of its parameters drawn, the \
             others at their nominal values (seed {SEED}). Failures per controller, \
             then the median and p95 RMSE (rad) of the runs that did not fail:"
        )),
        Block::Table {
            header: head("drawn"),
            rows: factor_rows,
        },
        para("Readings (computed from the tables above):"),
        Block::List(readings),
    ];
    let mut blocks = blocks;
    if let Some((rrows, rsummary)) = robust {
        blocks.extend([
            Block::Heading(2, "Robust-tuned controllers (`paper-robust.toml`)".to_owned()),
            para(
                "The same fault scenarios and Monte Carlo sweep with the controller \
                 blocks of `crates/sim/scenarios/paper-robust.toml`, tuned by `cargo \
                 xtask tune --objective robust` (every candidate scored on perturbed, \
                 delayed and noisy runs under an actuator limit; the reproduction \
                 report's \"Table 1 under robust tuning\" says how). Joint-averaged \
                 position RMSE (rad):",
            ),
            table_of("scenario", rrows, &rmse_cell),
            para("Peak commanded torque (N·m):"),
            table_of("scenario", rrows, &|c| significant(c.peak_tau, 3)),
            Block::Para(format!(
                "Monte Carlo sweep, {samples} samples of `sweep-paper.toml` (seed {SEED}, \
                 the same draws as above):"
            )),
            stats_table(rsummary),
            para("![Box plot of the RMSE per robust-tuned controller](robustness-boxplot-robust.svg)"),
        ]);
    }
    if !delays.is_empty() {
        blocks.push(Block::Heading(
            2,
            format!("Delay margin (0–{MAX_DELAY} samples)"),
        ));
        blocks.push(para(
            "`faults-delay.toml` with the measurement delay set to 0 … 5 samples \
             (the controller at `t_k` sees the state of `t_(k−d)`); joint-averaged \
             RMSE (rad), or when the error left ±1 rad. The delay margin of a \
             controller is the largest delay of the table it survives.",
        ));
        for (tuning, rows) in delays {
            let margin: Vec<String> = (0..names.len())
                .map(|i| {
                    let ok = rows
                        .iter()
                        .take_while(|(_, cells)| cells[i].rmse.is_ok())
                        .count();
                    format!("`{}` {}", names[i], ok.saturating_sub(1))
                })
                .collect();
            blocks.push(Block::Para(format!(
                "{tuning} tuning; delay margin in samples: {}.",
                margin.join(", ")
            )));
            blocks.push(table_of("delay (samples)", rows, &rmse_cell));
        }
    }
    blocks.extend([
        Block::Heading(2, "What the tests check".to_owned()),
        para(
            "`crates/sim/tests/sim/robustness.rs` checks each fault against an \
             independent reconstruction and shows it failing on a wrong input: \
             payload timing, delay (and not a shift of one sample less), noise \
             statistics and seeding, torque limits and saturation counts, model \
             mismatch, disturbance steps and bursts, the error bound and \
             non-finite divergence, and sweeps (identical records for 1–3 \
             threads, shards merging into the unsharded summary). \
             `robustness_input.rs`: every bad `[faults]`/`[sweep]` value is a \
             one-line error naming its key, including a distribution that can \
             draw a value the scenario refuses (a normal on a mass without \
             `truncate`), so a bad input is never counted as a controller \
             failure. `parser_fuzz.rs`: hostile files never \
             panic. `robustness_no_alloc.rs`: the fault loop allocates nothing per \
             sample.",
        ),
    ]);
    doc::markdown(&blocks)
}

fn dist(d: &sim::spec::Distribution) -> String {
    match d {
        sim::spec::Distribution::Uniform([lo, hi]) => format!("U({lo}, {hi})"),
        sim::spec::Distribution::Normal([m, s]) => format!("N({m}, {s}²)"),
    }
}

fn factor_cell(c: &sim::build::ControllerStats) -> String {
    match (c.median_rmse, c.p95_rmse) {
        (Some(m), Some(p)) => format!("{} failed; {} / {}", c.failures, e3(m), e3(p)),
        _ => format!("{} failed", c.failures),
    }
}

fn stats_table(s: &sim::build::SweepSummary) -> Block {
    let head: Vec<String> = [
        "controller",
        "ok",
        "failed",
        "mean RMSE",
        "median",
        "p95",
        "worst (sample)",
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .collect();
    let opt = |v: Option<f64>| v.map_or_else(|| "—".to_owned(), e3);
    let rows: Vec<Vec<String>> = s
        .controllers
        .iter()
        .map(|c| {
            vec![
                format!("`{}`", c.controller),
                c.ok.to_string(),
                c.failures.to_string(),
                opt(c.mean_rmse),
                opt(c.median_rmse),
                opt(c.p95_rmse),
                match (c.worst_rmse, c.worst_sample) {
                    (Some(w), Some(i)) => format!("{} ({i})", e3(w)),
                    _ => "—".to_owned(),
                },
            ]
        })
        .collect();
    Block::Table { header: head, rows }
}

/// Checks that the nominal row of the page's first table is Table 1 of the
/// recorded reproduction (`expected`, per joint), joint-averaged and printed
/// as the page prints it: a page left stale by a retune fails.
fn nominal_row_matches(
    page: &str,
    names: &[String],
    expected: &crate::check::RmseTable,
) -> Result<(), String> {
    let row = page
        .lines()
        .find(|l| l.starts_with("| nominal (`paper.toml`) |"))
        .ok_or("the page has no nominal row")?;
    let cells: Vec<&str> = row
        .split('|')
        .map(str::trim)
        .filter(|c| !c.is_empty())
        .collect();
    if cells.len() != names.len() + 1 {
        return Err(format!("the nominal row has {} cells: {row}", cells.len()));
    }
    for (name, cell) in names.iter().zip(&cells[1..]) {
        let [a, b] = expected
            .get(name)
            .ok_or_else(|| format!("no recorded Table 1 RMSE for `{name}`"))?;
        let want = e3(((a * a + b * b) / 2.0).sqrt());
        if *cell != want {
            return Err(format!(
                "`{name}`: the page says {cell}, Table 1 gives {want}"
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> (String, Vec<String>, crate::check::RmseTable) {
        let root = crate::project_root();
        let page = files::read(&root.join("docs/robustness.md")).unwrap();
        let names = Scenario::paper().controller_names();
        let expected: crate::check::ExpectedResults =
            serde_json::from_str(&files::read(&files::expected_path(&root)).unwrap()).unwrap();
        (page, names, expected.rmse_q)
    }

    #[test]
    fn the_robustness_page_describes_the_controllers_of_table_1() {
        let (page, names, expected) = inputs();
        nominal_row_matches(&page, &names, &expected).unwrap();
    }

    #[test]
    fn a_stale_robustness_page_is_detected() {
        let (page, names, mut expected) = inputs();
        expected.get_mut("tfcmac").unwrap()[0] *= 1.1;
        let err = nominal_row_matches(&page, &names, &expected).unwrap_err();
        assert!(err.contains("tfcmac"), "{err}");
        assert!(nominal_row_matches("no table", &names, &expected).is_err());
    }
}
