//! The real `sim` binary as a subprocess: exit codes, messages on stderr,
//! the comparison table on stdout, `--help` on every subcommand.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(args)
        .output()
        .expect("sim binary runs")
}

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim/scenarios/paper.toml")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sim-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn check_and_compare_succeed_on_the_shipped_scenario() {
    let p = paper();
    let out = sim(&["check", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("ok (2 joints, 10001 samples"));
    let out = sim(&["compare", p.to_str().unwrap(), "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    let lines: Vec<&str> = table.lines().collect();
    assert!(
        lines[0].starts_with("controller") && lines[0].contains("rmse_q1"),
        "{table}"
    );
    assert_eq!(lines.len(), 7, "{table}");
    for (line, name) in
        lines[1..]
            .iter()
            .zip(["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"])
    {
        assert!(line.starts_with(name), "{line}");
    }
    // --quiet: nothing on stderr.
    assert!(out.stderr.is_empty(), "{}", text(&out.stderr));
}

#[test]
fn run_writes_files_and_reports_them() {
    let dir = scratch("run");
    let p = paper();
    let out = sim(&[
        "run",
        p.to_str().unwrap(),
        "-c",
        "pd",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("pd.csv"));
    assert!(dir.join("pd.csv").is_file() && dir.join("pd.json").is_file());
}

#[test]
fn bad_input_exits_2_with_the_key_path_on_stderr() {
    let dir = scratch("bad");
    let body = std::fs::read_to_string(paper())
        .unwrap()
        .replace("m1 = 0.8", "m1 = 0.8\nmass3 = 1.0");
    let f = dir.join("bad.toml");
    std::fs::write(&f, body).unwrap();
    let out = sim(&["check", f.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("plant.model.two_link") && err.contains("mass3"),
        "{err}"
    );
    let out = sim(&["run", paper().to_str().unwrap(), "--controller", "lqr"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("available: pd, computed-torque"));
    assert_eq!(sim(&["compare"]).status.code(), Some(2));
    assert_eq!(sim(&["nonsense"]).status.code(), Some(2));
}

/// A scenario file with the paper's controllers, shortened to `duration`.
fn short_scenario(dir: &Path, duration: f64) -> PathBuf {
    let mut s = sim::Scenario::load(&paper()).unwrap().into_spec();
    s.duration = duration;
    let f = dir.join("short.toml");
    std::fs::write(&f, s.to_toml_string().unwrap()).unwrap();
    f
}

#[test]
fn missing_or_unreadable_inputs_are_bad_input_and_exit_2() {
    let dir = scratch("inputs");
    let missing = dir.join("absent.toml");
    let m = missing.to_str().unwrap();
    let o = dir.join("o");
    let o = o.to_str().unwrap();
    // A missing scenario, for every subcommand that reads one.
    for args in [
        vec!["check", m],
        vec!["run", m, "-o", o],
        vec!["compare", m],
        vec!["sweep", m, "-n", "1", "-o", o],
    ] {
        let out = sim(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = text(&out.stderr);
        assert!(
            err.contains("cannot read input file") && err.contains("absent.toml"),
            "{err}"
        );
    }
    // Unreadable: a directory, and a file that is not UTF-8.
    assert_eq!(
        sim(&["check", dir.to_str().unwrap()]).status.code(),
        Some(2)
    );
    let binary = dir.join("binary.toml");
    std::fs::write(&binary, [0xff, 0xfe, 0x00, 0x80]).unwrap();
    assert_eq!(
        sim(&["check", binary.to_str().unwrap()]).status.code(),
        Some(2)
    );
    // A missing trace for `plot`: bad input, and no output directory made.
    let figs = dir.join("figs");
    let out = sim(&[
        "plot",
        dir.join("absent.csv").to_str().unwrap(),
        "-o",
        figs.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("absent.csv"));
    assert!(!figs.exists());
    // A missing shard for `merge`.
    let out = sim(&["merge", dir.join("samples-absent.csv").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("samples-absent.csv"));
    // Nothing was created for the failed commands.
    assert!(!dir.join("o").exists());
}

#[test]
fn an_unwritable_output_directory_exits_1() {
    let dir = scratch("outputs");
    let scn = short_scenario(&dir, 0.05);
    let scn = scn.to_str().unwrap();
    // `--out` names a regular file: the directory cannot be created.
    let file = dir.join("a-file");
    std::fs::write(&file, b"not a directory").unwrap();
    let below = file.join("sub");
    for out_dir in [file.to_str().unwrap(), below.to_str().unwrap()] {
        for args in [
            vec!["run", scn, "-c", "pd", "-o", out_dir],
            vec!["compare", scn, "-o", out_dir],
        ] {
            let out = sim(&args);
            assert_eq!(
                out.status.code(),
                Some(1),
                "{args:?}: {}",
                text(&out.stderr)
            );
            assert!(
                text(&out.stderr).contains("i/o error"),
                "{}",
                text(&out.stderr)
            );
        }
    }
    // `plot` of a good trace into an unwritable directory.
    let good = dir.join("good");
    assert_eq!(
        sim(&["run", scn, "-c", "pd", "-o", good.to_str().unwrap(), "-q"])
            .status
            .code(),
        Some(0)
    );
    let trace = good.join("pd.csv");
    let out = sim(&[
        "plot",
        trace.to_str().unwrap(),
        "-o",
        below.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
}

#[test]
fn help_documents_the_exit_codes() {
    let out = sim(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
    let help = text(&out.stdout);
    for needle in [
        "Exit codes",
        "2 bad input",
        "missing, unreadable or malformed",
        "3 a run failed",
        "1 an output could not be written",
        "--progress",
    ] {
        assert!(help.contains(needle), "`{needle}` not in --help:\n{help}");
    }
}

/// The stderr of `sim run` of the pd controller (10 s, 10001 samples) with
/// `flags`; stderr is a pipe here, not a terminal.
fn run_pd_stderr(dir: &Path, flags: &[&str]) -> (Option<i32>, String) {
    let p = paper();
    let mut args = vec![
        "run",
        p.to_str().unwrap(),
        "-c",
        "pd",
        "-o",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(flags);
    let out = sim(&args);
    (out.status.code(), text(&out.stderr))
}

#[test]
fn progress_bar_is_drawn_when_forced_and_never_with_quiet() {
    let dir = scratch("progress");
    // Forced: the bar (controller, bar, sample count) is on stderr, as
    // plain lines since stderr is not a terminal.
    let (code, err) = run_pd_stderr(&dir, &["--progress", "always"]);
    assert_eq!(code, Some(0), "{err}");
    let bar = err
        .lines()
        .find(|l| l.contains("/10001 samples"))
        .unwrap_or_else(|| panic!("no progress line in {err:?}"));
    assert!(
        bar.trim_start().starts_with("pd [") && bar.contains(']'),
        "{bar:?}"
    );
    assert!(
        !err.contains('\u{1b}'),
        "escape codes in a plain log: {err:?}"
    );
    // Automatic on a non-terminal, never, and quiet: no bar.
    for flags in [
        &[][..],
        &["--progress", "never"][..],
        &["--progress", "auto"][..],
    ] {
        let (code, err) = run_pd_stderr(&dir, flags);
        assert_eq!(code, Some(0), "{err}");
        assert!(!err.contains("samples"), "{flags:?}: {err}");
        assert!(err.contains("wrote"), "{flags:?}: {err}");
    }
    let (code, err) = run_pd_stderr(&dir, &["--quiet"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.is_empty(), "{err}");
    // `--quiet` contradicts a forced bar: a usage error.
    let (code, _) = run_pd_stderr(&dir, &["--quiet", "--progress", "always"]);
    assert_eq!(code, Some(2));
    let (code, _) = run_pd_stderr(&dir, &["--progress", "sometimes"]);
    assert_eq!(code, Some(2));
}

#[test]
fn sweep_progress_bar_is_drawn_when_forced() {
    let dir = scratch("sweep-progress");
    let mut s = sim::Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim/scenarios/sweep-paper.toml"),
    )
    .unwrap()
    .into_spec();
    s.duration = 0.05;
    s.controllers.retain(|c| c.name == "pd");
    let f = dir.join("s.toml");
    std::fs::write(&f, s.to_toml_string().unwrap()).unwrap();
    let o = dir.join("o");
    let args = |extra: &str| {
        let mut v = vec![
            "sweep".to_owned(),
            f.to_str().unwrap().to_owned(),
            "-n".to_owned(),
            "3".to_owned(),
            "-o".to_owned(),
            o.to_str().unwrap().to_owned(),
        ];
        v.extend(extra.split_whitespace().map(str::to_owned));
        v
    };
    let run = |extra: &str| {
        let a = args(extra);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        sim(&a)
    };
    let out = run("--progress always");
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(
        err.lines()
            .any(|l| l.starts_with("sweep [") && l.contains("/3 runs")),
        "{err}"
    );
    let out = run("--quiet");
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stderr.is_empty(), "{}", text(&out.stderr));
    let out = run("");
    assert!(!text(&out.stderr).contains("runs"), "{}", text(&out.stderr));
}

#[test]
fn compare_runs_every_controller_and_reports_each_failure() {
    let dir = scratch("compare-fail");
    // The tfcmac diverges (absurd learning rate); it is moved to the front
    // so that the controllers after it must still be run.
    let mut s = sim::Scenario::load(&paper()).unwrap().into_spec();
    let c = s
        .controllers
        .iter_mut()
        .find(|c| c.name == "tfcmac")
        .unwrap();
    c.rates.as_mut().unwrap().consequents = 1e12;
    c.options.width_floor = None;
    s.controllers.rotate_right(1);
    let f = dir.join("diverge.toml");
    std::fs::write(&f, s.to_toml_string().unwrap()).unwrap();
    let o = dir.join("o");
    let out = sim(&[
        "compare",
        f.to_str().unwrap(),
        "-o",
        o.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 7, "{table}");
    assert!(lines[0].starts_with("controller"), "{table}");
    let names = ["tfcmac", "pd", "computed-torque", "rbf", "cmac", "rcmac"];
    for (line, name) in lines[1..].iter().zip(names) {
        assert!(line.starts_with(name), "{line}");
    }
    assert!(
        lines[1].contains("FAILED: run stopped at t = "),
        "{}",
        lines[1]
    );
    for line in &lines[2..] {
        assert!(!line.contains("FAILED") && line.contains('e'), "{line}");
    }
    let err = text(&out.stderr);
    assert!(err.contains("1 of 6 runs failed: tfcmac"), "{err}");
    // `--quiet` keeps the notes off stderr; without it, the partial trace
    // is announced.
    assert!(!err.contains("wrote"), "{err}");
    let loud = sim(&["compare", f.to_str().unwrap(), "-o", o.to_str().unwrap()]);
    assert_eq!(loud.status.code(), Some(3));
    let loud_err = text(&loud.stderr);
    assert!(
        loud_err.contains(&format!(
            "wrote the trace up to the failure to {}",
            o.join("tfcmac.partial.csv").display()
        )),
        "{loud_err}"
    );
    // What could be written was: five traces and summaries, the failed
    // run's partial trace, and compare.json with an entry for each.
    for name in &names[1..] {
        assert!(o.join(format!("{name}.csv")).is_file(), "{name}");
        assert!(o.join(format!("{name}.json")).is_file(), "{name}");
    }
    assert!(!o.join("tfcmac.csv").exists());
    assert!(o.join("tfcmac.partial.csv").is_file());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("compare.json")).unwrap()).unwrap();
    let entries = json.as_array().unwrap();
    assert_eq!(entries.len(), 6);
    assert_eq!(entries[0]["controller"], "tfcmac");
    assert!(
        entries[0]["failure"]
            .as_str()
            .unwrap()
            .contains("run stopped")
    );
    assert!(entries[0].get("metrics").is_none());
    for (e, name) in entries[1..].iter().zip(&names[1..]) {
        assert_eq!(e["controller"], *name);
        assert!(e["metrics"]["rmse_q"].is_array() && e.get("failure").is_none());
    }
    // `run` of every controller behaves the same way.
    let r = dir.join("r");
    let out = sim(&["run", f.to_str().unwrap(), "-o", r.to_str().unwrap(), "-q"]);
    assert_eq!(out.status.code(), Some(3));
    assert!(text(&out.stderr).contains("tfcmac: run stopped"));
    for name in &names[1..] {
        assert!(r.join(format!("{name}.csv")).is_file(), "{name}");
    }
}

#[test]
fn failed_run_exits_3() {
    let dir = scratch("diverge");
    let mut s = sim::Scenario::load(&paper()).unwrap().into_spec();
    let c = s
        .controllers
        .iter_mut()
        .find(|c| c.name == "tfcmac")
        .unwrap();
    c.rates.as_mut().unwrap().consequents = 1e12;
    c.options.width_floor = None;
    let f = dir.join("diverge.toml");
    std::fs::write(&f, s.to_toml_string().unwrap()).unwrap();
    assert_eq!(sim(&["check", f.to_str().unwrap()]).status.code(), Some(0));
    let out = sim(&[
        "run",
        f.to_str().unwrap(),
        "-c",
        "tfcmac",
        "-o",
        dir.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
    // Nothing was written for the failed run.
    assert!(!dir.join("tfcmac.csv").exists());
}

#[test]
fn the_shipped_sweep_runs_through_the_command_line() {
    let dir = scratch("sweep-cli");
    let mut s = sim::Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim/scenarios/sweep-paper.toml"),
    )
    .unwrap()
    .into_spec();
    s.duration = 0.1;
    s.controllers
        .retain(|c| c.name == "pd" || c.name == "tfcmac");
    let f = dir.join("s.toml");
    std::fs::write(&f, s.to_toml_string().unwrap()).unwrap();
    let f = f.to_str().unwrap();
    let out = dir.join("o");
    let o = out.to_str().unwrap();
    let code = |args: &[&str]| {
        let mut v = vec!["sim"];
        v.extend_from_slice(args);
        v.push("-q");
        sim_cli::main_with_args_to(v, &mut Vec::new(), &mut Vec::new())
    };
    assert_eq!(
        code(&["sweep", f, "-n", "4", "--seed", "9", "-j", "2", "-o", o]),
        0
    );
    for i in 0..2 {
        let shard = format!("{i}/2");
        assert_eq!(
            code(&[
                "sweep", f, "-n", "4", "--seed", "9", "--shard", &shard, "-o", o
            ]),
            0
        );
    }
    let m = dir.join("m");
    assert_eq!(
        code(&[
            "merge",
            out.join("samples-shard-0-of-2.csv").to_str().unwrap(),
            out.join("samples-shard-1-of-2.csv").to_str().unwrap(),
            "-o",
            m.to_str().unwrap()
        ]),
        0
    );
    assert_eq!(
        std::fs::read_to_string(out.join("summary.json")).unwrap(),
        std::fs::read_to_string(m.join("summary.json")).unwrap()
    );
    // Bad shard, zero threads, zero samples: bad input (2).
    assert_eq!(code(&["sweep", f, "-n", "4", "--shard", "2/2", "-o", o]), 2);
    assert_eq!(code(&["sweep", f, "-n", "4", "-j", "0", "-o", o]), 2);
    assert_eq!(code(&["sweep", f, "-n", "0", "-o", o]), 2);
    // A scenario without [sweep]: bad input.
    let p = paper();
    assert_eq!(code(&["sweep", p.to_str().unwrap(), "-n", "1", "-o", o]), 2);
}

/// Traces of `pd` and `computed-torque` over 0.3 s, written by `sim run`.
fn short_traces(dir: &Path) -> (PathBuf, PathBuf) {
    let scn = short_scenario(dir, 0.3);
    let runs = dir.join("runs");
    for c in ["pd", "computed-torque"] {
        let out = sim(&[
            "run",
            scn.to_str().unwrap(),
            "-c",
            c,
            "-o",
            runs.to_str().unwrap(),
            "-q",
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    }
    (runs.join("pd.csv"), runs.join("computed-torque.csv"))
}

/// `csv` with the field of `column` replaced by `value` on the data lines
/// `rows` (0-based sample numbers).
fn with_value(csv: &Path, column: &str, rows: &[usize], value: &str) -> String {
    let body = std::fs::read_to_string(csv).unwrap();
    let mut lines: Vec<String> = body.lines().map(str::to_owned).collect();
    let col = lines[0].split(',').position(|c| c == column).unwrap();
    for &r in rows {
        let mut fields: Vec<String> = lines[r + 1].split(',').map(str::to_owned).collect();
        fields[col] = value.to_owned();
        lines[r + 1] = fields.join(",");
    }
    lines.join("\n") + "\n"
}

#[test]
fn plot_draws_a_partial_trace_up_to_its_last_finite_sample() {
    let dir = scratch("plot-partial");
    let (pd, _) = short_traces(&dir);
    let samples = std::fs::read_to_string(&pd).unwrap().lines().count() - 1;
    let partial = dir.join("pd.partial.csv");
    let last = [samples - 2, samples - 1];
    std::fs::write(&partial, with_value(&pd, "tau1", &last, "NaN")).unwrap();
    let figs = dir.join("figs");
    for quiet in [false, true] {
        let mut args = vec![
            "plot",
            partial.to_str().unwrap(),
            "-o",
            figs.to_str().unwrap(),
        ];
        if quiet {
            args.push("-q");
        }
        let out = sim(&args);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let err = text(&out.stderr);
        // The cut is said, also with --quiet.
        assert!(
            err.contains("pd.partial.csv")
                && err.contains("drawn up to its last finite sample")
                && err.contains(&format!("{} of {samples} samples", samples - 2))
                && err.contains("`tau1`"),
            "{err}"
        );
        assert_eq!(err.contains("wrote"), !quiet, "{err}");
    }
    for kind in ["tracking", "torque", "lyapunov"] {
        assert!(
            figs.join(format!("pd.partial-{kind}.png")).is_file(),
            "{kind}"
        );
        assert!(
            figs.join(format!("pd.partial-{kind}.svg")).is_file(),
            "{kind}"
        );
    }
}

#[test]
fn plot_of_a_non_finite_trace_is_bad_input_naming_the_file_and_signal() {
    let dir = scratch("plot-nan");
    let (pd, _) = short_traces(&dir);
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, with_value(&pd, "e2", &[100], "inf")).unwrap();
    let figs = dir.join("figs");
    let out = sim(&["plot", bad.to_str().unwrap(), "-o", figs.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(
        err.contains("bad.csv") && err.contains("`e2`") && err.contains("line 102"),
        "{err}"
    );
    assert!(!figs.exists(), "no output for bad input");
    // A partial trace that is not finite from its first sample has nothing
    // to draw: bad input too.
    let empty = dir.join("pd.partial.csv");
    std::fs::write(&empty, with_value(&pd, "q1", &[0], "NaN")).unwrap();
    let out = sim(&[
        "plot",
        empty.to_str().unwrap(),
        "-o",
        figs.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("no finite sample"));
}

#[test]
fn plot_of_several_traces_overlays_them_with_legends_from_the_stems() {
    let dir = scratch("plot-many");
    let (pd, ct) = short_traces(&dir);
    let figs = dir.join("figs");
    let out = sim(&[
        "plot",
        pd.to_str().unwrap(),
        ct.to_str().unwrap(),
        "-o",
        figs.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    for kind in ["errors", "torque", "lyapunov"] {
        for ext in ["svg", "png"] {
            let f = figs.join(format!("compare-{kind}.{ext}"));
            assert!(f.is_file(), "{}", f.display());
            assert!(text(&out.stderr).contains(&f.display().to_string()));
        }
        let svg = std::fs::read_to_string(figs.join(format!("compare-{kind}.svg"))).unwrap();
        assert!(
            svg.contains(">\npd\n</text>") && svg.contains(">\ncomputed-torque\n</text>"),
            "{kind}: legends from the stems"
        );
    }
    // No per-run figures for an overlay.
    assert!(!figs.join("pd-tracking.svg").exists());
    // Traces with different joints cannot be overlaid: bad input.
    let one = dir.join("one.csv");
    std::fs::write(
        &one,
        "t,q1,qd1,q_des1,qd_des1,e1,alpha1,tau1,l1\n0,0,0,0,0,0,0,0,0\n0.001,0,0,0,0,0,0,0,0\n",
    )
    .unwrap();
    let out = sim(&[
        "plot",
        pd.to_str().unwrap(),
        one.to_str().unwrap(),
        "-o",
        dir.join("f2").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("one.csv") && err.contains("1 joints"), "{err}");
    assert!(!dir.join("f2").exists());
    // `plot` needs at least one trace.
    assert_eq!(sim(&["plot"]).status.code(), Some(2));
}

#[test]
fn init_writes_an_arm_scenario_that_check_accepts_and_refuses_bad_input() {
    let dir = scratch("init");
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robot-dynamics/robots/panda.urdf");
    let urdf = urdf.to_str().unwrap();
    let file = dir.join("arms").join("panda.toml");
    let file_s = file.to_str().unwrap();
    let args = [
        "init",
        urdf,
        "--base",
        "panda_link0",
        "--tip",
        "panda_link7",
        "-o",
        file_s,
    ];
    let out = sim(&args);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("7 joints"),
        "{}",
        text(&out.stdout)
    );
    let out = sim(&["check", file_s]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("ok (7 joints, 10001 samples"));
    // An existing file is kept unless --force.
    let before = std::fs::read_to_string(&file).unwrap();
    let out = sim(&args);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("--force"),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), before);
    let mut forced = args.to_vec();
    forced.push("--force");
    assert_eq!(sim(&forced).status.code(), Some(0));
    // Bad input: exit 2, naming the option.
    let other = dir.join("other.toml");
    let other = other.to_str().unwrap();
    let out = sim(&["init", urdf, "--tip", "nowhere", "-o", other]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("option `tip`") && err.contains("nowhere"),
        "{err}"
    );
    let out = sim(&[
        "init",
        urdf,
        "--tip",
        "panda_link7",
        "--lock",
        "panda_finger_joint1",
        "-o",
        other,
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("JOINT=POSITION"),
        "{}",
        text(&out.stderr)
    );
    assert!(!Path::new(other).exists(), "nothing written on bad input");
}
