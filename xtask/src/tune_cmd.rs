//! `cargo xtask tune`: the same search, budget and objective for each of
//! RBF, CMAC, RCMAC and TFCMAC over the parameters the paper leaves free.

use std::path::Path;

use rayon::prelude::*;

use crate::check::{self, RmseTable};
use crate::error::Error;
use crate::files::{self, scenario_path, tuning_record_path};
use crate::format::ranking_sentence;
use crate::paper;
use crate::setup::Setup;
use crate::tune::{self, Search, TuningRecord};

/// Closed-loop runs per controller unless `--budget` says otherwise.
pub(crate) const DEFAULT_BUDGET: usize = 48;

/// A candidate's run: RMSE of the two joints and the peak torque per joint.
type RunSummary = ([f64; 2], Vec<f64>);

/// Runs the search for every scheme, writes the chosen values into the
/// scenario file and the record into `xtask/tuning-record.json` (unless
/// `dry_run`).
pub(crate) fn tune(root: &Path, budget: usize, dry_run: bool) -> Result<bool, Error> {
    let setup = Setup::load(root)?;
    let mut searches: Vec<Search> = Vec::new();
    for (name, label) in paper::SCHEMES {
        let (axes, start) = setup.free_parameters(name);
        let points = tune::design(&axes, &start, budget);
        // Evaluate in parallel, then let `tune::search` pick from the
        // precomputed results in the same order.
        let results: Vec<Result<RunSummary, String>> = points
            .par_iter()
            .map(|values| {
                setup
                    .with_free_parameters(name, values)
                    .and_then(|s| s.run(name))
                    .map(|o| (o.rmse_q, peak_tau(&o)))
                    .map_err(|e| e.to_string())
            })
            .collect();
        let peaks: Vec<Option<Vec<f64>>> = results
            .iter()
            .map(|r| r.as_ref().ok().map(|(_, p)| p.clone()))
            .collect();
        let mut it = results.into_iter();
        let mut search = tune::search(name, axes, &start, budget, |_| {
            it.next()
                .expect("one result per design point")
                .map(|(r, _)| r)
        });
        for (c, p) in search.candidates.iter_mut().zip(peaks) {
            c.peak_tau = p.filter(|_| c.failure.is_none());
        }
        let c = search.chosen();
        println!(
            "{label}: chose candidate {} of {} ({}), objective {:.6}",
            search.best,
            search.candidates.len(),
            search
                .axes
                .iter()
                .zip(&c.values)
                .map(|(a, v)| format!("{} = {}", a.name, a.display(*v)))
                .collect::<Vec<_>>()
                .join(", "),
            c.objective()
        );
        searches.push(search);
    }
    print!("{}", summary(&searches, budget));
    let mut tuned = setup;
    for s in &searches {
        tuned = tuned.with_free_parameters(&s.controller, &s.chosen().values)?;
    }
    let record = TuningRecord {
        budget,
        objective: "RMSE(q₁) + RMSE(q₂) over the shipped scenario (rad)".to_owned(),
        design: "the scenario's values before tuning, the same values with the other NN input, \
                 then the first budget − 2 points of a \
                 Halton sequence (bases 2, 3, 5, …) over each free parameter's range, log-scaled \
                 for rates and widths, integer for layers and blocks, categorical (base 2: \
                 alternating, half the budget each) for the NN input lewis | state, whose input \
                 box is derived the same way for every scheme; no randomness"
            .to_owned(),
        searches,
    };
    if dry_run {
        println!("--dry-run: nothing written");
        return Ok(true);
    }
    let path = scenario_path(root);
    let original = files::read(&path)?;
    let text = match patch_scenario(&original, &tuned, &record.searches) {
        Some(text) => text,
        None => {
            // The comments cannot be kept: write the whole scenario.
            eprintln!("could not patch the values in place; rewriting the whole file");
            format!(
                "# Written by `cargo xtask tune` (the reasons for every value are in\n\
                 # target/reproduce-paper/report.md and docs/reproduction.md).\n{}",
                tuned.to_toml()?
            )
        }
    };
    files::write(&path, &text)?;
    files::write_json(&tuning_record_path(root), &record)?;
    println!(
        "wrote {} and {}; refresh the regression baseline with \
         `cargo xtask reproduce-paper --bless`",
        scenario_path(root).display(),
        tuning_record_path(root).display()
    );
    Ok(true)
}

/// Peak `|τ_j|` of a run (N·m).
fn peak_tau(o: &crate::setup::Outcome) -> Vec<f64> {
    let tr = &o.trace;
    (0..tr.dof)
        .map(|j| tr.joint(&tr.tau, j).fold(0.0f64, |p, v| p.max(v.abs())))
        .collect()
}

/// Adds each feasible candidate's peak torque to the committed nominal
/// record, rerunning it on the shipped scenario with its values: the rerun
/// must reproduce the recorded RMSE (else the record is not of this code
/// and scenario, and nothing is written). The chosen values and the
/// scenario are not touched.
pub(crate) fn record_torques(root: &Path) -> Result<bool, Error> {
    let setup = Setup::load(root)?;
    let path = tuning_record_path(root);
    let mut record: TuningRecord = files::read_json_if_present(&path)?
        .ok_or_else(|| Error::Invalid(format!("no tuning record at {}", path.display())))?;
    for s in &mut record.searches {
        let name = s.controller.clone();
        let peaks: Vec<Result<Option<Vec<f64>>, String>> = s
            .candidates
            .par_iter()
            .map(|c| {
                let Some(recorded) = c.rmse_q.filter(|_| c.failure.is_none()) else {
                    return Ok(None);
                };
                let o = setup
                    .with_free_parameters(&name, &c.values)
                    .and_then(|s| s.run(&name))
                    .map_err(|e| e.to_string())?;
                let off = (0..2)
                    .map(|j| (o.rmse_q[j] - recorded[j]).abs() / recorded[j].abs().max(1e-300))
                    .fold(0.0, f64::max);
                if off > 1e-9 {
                    return Err(format!(
                        "{name}: a candidate reruns to RMSE {:?}, recorded {recorded:?}",
                        o.rmse_q
                    ));
                }
                Ok(Some(peak_tau(&o)))
            })
            .collect();
        for (c, p) in s.candidates.iter_mut().zip(peaks) {
            c.peak_tau = p.map_err(|why| {
                Error::Invalid(format!(
                    "{why}: the record is not of this scenario; nothing written"
                ))
            })?;
        }
        println!(
            "{}: peak torque of {} candidates recorded",
            paper::label(&name),
            s.candidates.iter().filter(|c| c.peak_tau.is_some()).count()
        );
    }
    files::write_json(&path, &record)?;
    println!("wrote {}", path.display());
    Ok(true)
}

/// The chosen candidate of every search, its RMSE per joint and the
/// paper's-ranking verdict on those choices; when `budget` exceeds
/// [`DEFAULT_BUDGET`], the same for the choice among the first
/// `DEFAULT_BUDGET` candidates, which is what a search with the default
/// budget from the same start chooses (the designs are nested:
/// `tune::design`).
fn summary(searches: &[Search], budget: usize) -> String {
    let mut budgets = vec![budget];
    if budget > DEFAULT_BUDGET {
        budgets.insert(0, DEFAULT_BUDGET);
    }
    let mut out = String::new();
    for n in budgets {
        out.push_str(&format!("best of the first {n} runs per scheme:\n"));
        let mut table = RmseTable::new();
        for s in searches {
            let k = s.best_of_first(n);
            let c = &s.candidates[k];
            let input = s
                .axes
                .iter()
                .zip(&c.values)
                .find_map(|(a, v)| a.choice(*v))
                .unwrap_or("—");
            let rmse = match c.rmse_q {
                Some(r) => {
                    table.insert(s.controller.clone(), r);
                    format!("{:.5} / {:.5}", r[0], r[1])
                }
                None => "failed".to_owned(),
            };
            out.push_str(&format!(
                "  {:<7} candidate {k:>3}  input {input:<5}  RMSE j1 / j2 {rmse}  objective {:.5}\n",
                paper::label(&s.controller),
                c.objective()
            ));
        }
        out.push_str(&format!(
            "  {}\n",
            ranking_sentence(&check::ranking(&table))
        ));
    }
    out
}

/// The scenario text `original` with every searched value of `searches`
/// replaced in place (comments and layout kept), or `None` when the result
/// does not parse back to exactly `tuned`.
fn patch_scenario(original: &str, tuned: &Setup, searches: &[Search]) -> Option<String> {
    let mut text = original.to_owned();
    for s in searches {
        for (axis, value) in s.axes.iter().zip(&s.chosen().values) {
            let key = toml_key(&axis.name)?;
            if !axis.choices.is_empty() {
                // The input, and the input ranges derived for it.
                let quoted = format!("\"{}\"", axis.choice(*value)?);
                text = set_in_controller(&text, &s.controller, key, &quoted)?;
                let ranges = tuned
                    .ranges_of(&s.controller)?
                    .iter()
                    .map(|[lo, hi]| format!("[{lo:?}, {hi:?}]"))
                    .collect::<Vec<_>>()
                    .join(", ");
                let order = match axis.choice(*value)? {
                    "state" => "[q1, q2, q1', q2']",
                    _ => "[e1, e2, e1', e2', q1d, q2d, q1d', q2d', q1d'', q2d'']",
                };
                let line = format!(
                    "[{ranges}]   # X = {order}; derived for this input by `cargo xtask tune`"
                );
                text = set_in_controller(&text, &s.controller, "ranges", &line)?;
                continue;
            }
            let value = if axis.integer {
                format!("{}", value.round() as i64)
            } else {
                format!("{value:?}")
            };
            text = set_in_controller(&text, &s.controller, key, &value)?;
        }
    }
    tuned.same_as_toml(&text).then_some(text)
}

/// The TOML key of a free parameter's axis name (`rates.means (η₂)` → `means`).
fn toml_key(axis: &str) -> Option<&'static str> {
    const KEYS: [(&str, &str); 9] = [
        ("input", "input"),
        ("rates.consequents", "consequents"),
        ("rates.means", "means"),
        ("rates.widths", "widths"),
        ("rates.recurrent", "recurrent"),
        ("approximator.width_scale", "width_scale"),
        ("approximator.layers", "layers"),
        ("approximator.blocks", "blocks"),
        ("approximator.centres", "count"),
    ];
    KEYS.iter()
        .find(|(prefix, _)| axis.starts_with(prefix))
        .map(|(_, k)| *k)
}

/// Sets `key = value` inside the `[[controllers]]` block named
/// `controller`: on a line `key = …` (keeping a trailing comment) or inside
/// an inline table `{ …, key = …, … }`. `None` when the key occurs not
/// exactly once in the block.
fn set_in_controller(text: &str, controller: &str, key: &str, value: &str) -> Option<String> {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let starts: Vec<usize> = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.trim_start().starts_with("[[controllers]]"))
        .map(|(i, _)| i)
        .collect();
    let named = format!("\"{controller}\"");
    let (begin, end) = starts.iter().enumerate().find_map(|(k, &b)| {
        let e = starts.get(k + 1).copied().unwrap_or(lines.len());
        lines[b..e]
            .iter()
            .any(|l| {
                let t = l.trim_start();
                t.starts_with("name") && t.split('#').next().is_some_and(|c| c.contains(&named))
            })
            .then_some((b, e))
    })?;
    let mut hits = 0;
    let mut out: Vec<String> = lines.iter().map(|l| (*l).to_owned()).collect();
    for line in &mut out[begin..end] {
        let (code, comment) = match line.find('#') {
            Some(i) => (line[..i].to_owned(), line[i..].to_owned()),
            None => (line.clone(), String::new()),
        };
        let trimmed = code.trim_start();
        let indent = &code[..code.len() - trimmed.len()];
        let is_key_line = trimmed
            .strip_prefix(key)
            .is_some_and(|rest| rest.trim_start().starts_with('='));
        if is_key_line {
            let newline = if code.ends_with('\n') || comment.ends_with('\n') {
                "\n"
            } else {
                ""
            };
            // A value that brings its own comment replaces the old one.
            let comment = if value.contains("   # ") {
                ""
            } else {
                comment.trim_end_matches('\n')
            };
            let pad = if comment.is_empty() { "" } else { "   " };
            *line = format!("{indent}{key} = {value}{pad}{comment}{newline}");
            hits += 1;
        } else if let Some(pos) = find_inline_key(&code, key) {
            // `{ kind = "diagonal", count = 20 }`: replace the value up to `,` or `}`.
            let after = &code[pos..];
            let eq = after.find('=')?;
            let tail = &after[eq + 1..];
            let stop = tail.find([',', '}']).unwrap_or(tail.len());
            let rest = &tail[stop..];
            let space = if rest.starts_with('}') { " " } else { "" };
            *line = format!("{}{key} = {value}{space}{rest}{comment}", &code[..pos]);
            hits += 1;
        }
    }
    (hits == 1).then(|| out.concat())
}

/// Byte offset of `key` as a key inside an inline table on `code`.
fn find_inline_key(code: &str, key: &str) -> Option<usize> {
    let open = code.find('{')?;
    let mut from = open;
    while let Some(i) = code[from..].find(key) {
        let pos = from + i;
        let before = code[..pos].trim_end();
        let after = code[pos + key.len()..].trim_start();
        if (before.ends_with('{') || before.ends_with(',')) && after.starts_with('=') {
            return Some(pos);
        }
        from = pos + key.len();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "top = 1\n\n[[controllers]]\nname = \"a\"\n[controllers.rates]  # c\nmeans = 0.01     # not in paper\n\n[[controllers]]\nname = \"b\"  # x\n[controllers.rates]\nmeans = 0.02\ncentres = { kind = \"diagonal\", count = 20 }\nlayers = 4\n";

    #[test]
    fn values_are_replaced_in_their_own_block_only_and_comments_kept() {
        let t = set_in_controller(TEXT, "b", "means", "0.5").unwrap();
        assert!(t.contains("means = 0.01     # not in paper\n"), "{t}");
        assert!(
            t.contains("name = \"b\"  # x\n[controllers.rates]\nmeans = 0.5\n"),
            "{t}"
        );
        let t = set_in_controller(&t, "a", "means", "0.25").unwrap();
        assert!(t.contains("means = 0.25   # not in paper\n"), "{t}");
        let t = set_in_controller(&t, "b", "count", "12").unwrap();
        assert!(
            t.contains("centres = { kind = \"diagonal\", count = 12 }\n"),
            "{t}"
        );
        let t = set_in_controller(&t, "b", "layers", "6").unwrap();
        assert!(t.ends_with("layers = 6\n"), "{t}");
    }

    #[test]
    fn the_summary_reports_the_smaller_budgets_choice_and_the_ranking() {
        use crate::tune::{Axis, Candidate};
        let search = |name: &str, objectives: &[[f64; 2]]| Search {
            controller: name.to_owned(),
            axes: vec![Axis::categorical("input", &["lewis", "state"])],
            candidates: objectives
                .iter()
                .enumerate()
                .map(|(i, r)| Candidate {
                    values: vec![(i % 2) as f64],
                    rmse_q: Some(*r),
                    failure: None,
                    robust: None,
                    peak_tau: None,
                })
                .collect(),
            best: 0,
        };
        // TFCMAC becomes best on both joints only after candidate 48.
        let mut t = vec![[0.02, 0.02]; 60];
        t[55] = [0.001, 0.001];
        let searches = vec![
            search("rbf", &vec![[0.01, 0.01]; 60]),
            search("cmac", &vec![[0.003, 0.003]; 60]),
            search("rcmac", &vec![[0.005, 0.005]; 60]),
            search("tfcmac", &t),
        ];
        let s = summary(&searches, 60);
        let (first, second) = s.split_once("best of the first 60").expect("two blocks");
        assert!(first.starts_with("best of the first 48 runs"), "{s}");
        assert!(
            first.contains("TFCMAC  candidate   0  input lewis  RMSE j1 / j2 0.02000 / 0.02000"),
            "{s}"
        );
        assert!(first.contains("joint 1 does NOT hold"), "{s}");
        assert!(
            second.contains("TFCMAC  candidate  55  input state  RMSE j1 / j2 0.00100 / 0.00100"),
            "{s}"
        );
        assert!(
            second.contains("joint 1 does NOT hold (ours: TFCMAC < CMAC"),
            "{s}"
        );
        // At the default budget there is one block.
        assert_eq!(
            summary(&searches, DEFAULT_BUDGET)
                .matches("best of the first")
                .count(),
            1
        );
    }

    #[test]
    fn a_missing_key_or_controller_is_refused() {
        assert_eq!(set_in_controller(TEXT, "a", "layers", "6"), None);
        assert_eq!(set_in_controller(TEXT, "zz", "means", "6"), None);
        assert_eq!(toml_key("rates.means (η₂)"), Some("means"));
        assert_eq!(toml_key("gains.kv"), None, "stated gains are never tuned");
    }
}

#[cfg(test)]
mod file_tests {
    use super::*;
    use crate::tune::{Axis, Candidate};

    #[test]
    fn the_shipped_file_is_patched_in_place_and_parses_to_the_tuned_scenario() {
        let root = crate::project_root();
        let original = files::read(&scenario_path(&root)).unwrap();
        let base = Setup::load(&root).unwrap();
        let mut searches = Vec::new();
        let mut tuned = base.clone();
        for (name, _) in paper::SCHEMES {
            let (axes, mut values): (Vec<Axis>, Vec<f64>) = base.free_parameters(name);
            // Flip the input (axis 0), scale the first rate, bump the first count.
            values[0] = 1.0 - values[0];
            values[1] *= 1.5;
            if let Some(k) = axes.iter().position(|a| a.integer && a.choices.is_empty()) {
                values[k] += 1.0;
            }
            tuned = tuned.with_free_parameters(name, &values).unwrap();
            searches.push(Search {
                controller: name.to_owned(),
                axes,
                candidates: vec![Candidate {
                    values,
                    rmse_q: Some([0.0, 0.0]),
                    failure: None,
                    robust: None,
                    peak_tau: None,
                }],
                best: 0,
            });
        }
        let text = patch_scenario(&original, &tuned, &searches).expect("patchable");
        assert!(tuned.same_as_toml(&text));
        assert!(!base.same_as_toml(&text));
        // Comments survive (the ranges lines get their own, which replaces
        // the one a previous tune wrote).
        for l in original.lines().filter(|l| l.contains('#')) {
            let c = &l[l.find('#').unwrap()..];
            assert!(
                c.contains("derived for this input") || text.contains(c),
                "{c}"
            );
        }
        for l in text.lines().filter(|l| l.starts_with("ranges")) {
            assert_eq!(l.matches('#').count(), 1, "{l}");
            assert!(
                l.contains("X = [q1, q2, q1', q2']") || l.contains("X = [e1"),
                "{l}"
            );
        }
        // Patching the patched file again keeps one comment per line.
        let again = patch_scenario(&text, &tuned, &searches).expect("patchable twice");
        assert_eq!(again, text);
        // A patch that does not reproduce the scenario is refused.
        assert_eq!(patch_scenario(&original, &tuned, &[]), None);
    }
}
