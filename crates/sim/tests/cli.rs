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
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper.toml")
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

#[test]
fn io_failure_exits_1() {
    let out = sim(&["check", "/nonexistent/scenario.toml"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("/nonexistent/scenario.toml"));
}

#[test]
fn every_subcommand_has_help() {
    for sub in ["run", "compare", "plot", "check"] {
        let out = sim(&[sub, "--help"]);
        assert_eq!(out.status.code(), Some(0), "{sub}");
        assert!(text(&out.stdout).contains("Usage: sim "), "{sub}");
    }
    let out = sim(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(text(&out.stdout).contains("Exit codes"));
}

#[test]
fn failed_run_exits_3() {
    let dir = scratch("diverge");
    let mut s = sim::Scenario::load(&paper()).unwrap();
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
