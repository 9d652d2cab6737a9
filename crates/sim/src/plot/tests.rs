use std::path::{Path, PathBuf};

use super::draw::{self, MAX_POINTS};
use super::*;

/// A two-joint trace of sinusoids with `n` samples at 1 ms.
fn synthetic(n: usize, with_approximator: bool) -> Trace {
    let dof = 2;
    let mut tr = Trace {
        dof,
        ..Trace::default()
    };
    for k in 0..n {
        let t = k as f64 * 1e-3;
        tr.t.push(t);
        for j in 0..dof {
            let phase = j as f64;
            let qd = 0.1 * t.sin();
            let q = qd - 0.09 * (-5.0 * t).exp() * (1.0 - 2.0 * phase);
            tr.q_des.push(qd);
            tr.dq_des.push(0.1 * t.cos());
            tr.q.push(q);
            tr.dq.push(0.1 * t.cos() + 0.45 * (-5.0 * t).exp());
            tr.e.push(qd - q);
            tr.alpha.push(40.0 * (qd - q));
            tr.tau.push(10.0 * (t + phase).sin());
            if with_approximator {
                tr.f_star.push(5.0 * (t + phase).cos());
                tr.f_hat.push(5.0 * (t + phase).cos() * (1.0 - (-t).exp()));
            }
        }
        tr.l1.push(0.5 * (-8.0 * t).exp());
    }
    tr
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sim-plot-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

fn plot_message(err: SimError) -> String {
    match err {
        SimError::Plot { message, .. } => message,
        other => panic!("expected SimError::Plot, got {other:?}"),
    }
}

#[test]
fn run_figures_writes_every_figure_in_both_formats() {
    let dir = scratch("run");
    let trace = synthetic(5000, true);
    let files = run_figures(&trace, "TFCMAC", "tfcmac", &dir).unwrap();
    assert_eq!(files.len(), 8);
    for f in &files {
        let len = std::fs::metadata(f).unwrap().len();
        assert!(len > 2000, "{} has only {len} bytes", f.display());
    }
    let svg = std::fs::read_to_string(dir.join("tfcmac-tracking.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    for text in [
        "TFCMAC: tracking",
        "(a) Position tracking for link 1",
        "(f) Tracking error for link 2",
        "t (s)",
        "q₁ (rad)",
        "desired",
        "actual",
    ] {
        assert!(svg.contains(text), "the SVG lacks `{text}`");
    }
    assert_eq!(
        png_size(&dir.join("tfcmac-tracking.png")),
        draw::TRACKING_SIZE
    );
    assert_eq!(
        png_size(&dir.join("tfcmac-lyapunov.png")),
        draw::SINGLE_SIZE
    );
    let approx = std::fs::read_to_string(dir.join("tfcmac-approximation.svg")).unwrap();
    assert!(approx.contains("approximator output") && approx.contains("true model term"));
}

#[test]
fn run_figures_skips_the_approximation_figure_without_f_hat() {
    let dir = scratch("pd");
    let trace = synthetic(100, false);
    let files = run_figures(&trace, "PD", "pd", &dir).unwrap();
    assert_eq!(files.len(), 6);
    assert!(
        files
            .iter()
            .all(|f| !f.to_string_lossy().contains("approximation"))
    );
    let err = approximation_figure(&trace, "x", &dir.join("a.svg")).unwrap_err();
    assert!(plot_message(err).contains("f_hat"));
}

#[test]
fn comparison_figures_take_several_labelled_runs() {
    let dir = scratch("cmp");
    let a = synthetic(3000, true);
    let mut b = synthetic(3000, true);
    b.e.iter_mut().for_each(|e| *e *= 0.5);
    // A run that converges exactly: L₁ = 0 must be drawn at the log floor.
    b.l1.iter_mut().skip(100).for_each(|v| *v = 0.0);
    let runs = [Labelled::new("RBF", &a), Labelled::new("TFCMAC", &b)];
    for ext in ["svg", "png"] {
        let p = dir.join(format!("fig8.{ext}"));
        error_comparison_figure(&runs, "Fig. 8", &p).unwrap();
        let p = dir.join(format!("torque.{ext}"));
        torque_figure(&runs, "Torques", &p).unwrap();
        let p = dir.join(format!("l1.{ext}"));
        lyapunov_figure(&runs, "L1", &p).unwrap();
    }
    let svg = std::fs::read_to_string(dir.join("fig8.svg")).unwrap();
    assert!(svg.contains("RBF") && svg.contains("TFCMAC") && svg.contains("e₂ (rad)"));
    let svg = std::fs::read_to_string(dir.join("l1.svg")).unwrap();
    assert!(svg.contains("1e-14"), "the log axis reaches its floor");
}

#[test]
fn empty_trace_is_an_error_not_a_panic() {
    let dir = scratch("empty");
    let empty = Trace {
        dof: 2,
        ..Trace::default()
    };
    let err = tracking_figure(&empty, "x", &dir.join("t.svg")).unwrap_err();
    assert!(plot_message(err).contains("no samples"));
    let err = run_figures(&Trace::default(), "x", "x", &dir).unwrap_err();
    assert!(plot_message(err).contains("dof = 0"));
    let err = error_comparison_figure(&[], "x", &dir.join("c.svg")).unwrap_err();
    assert!(plot_message(err).contains("no trace"));
    assert!(!dir.join("t.svg").exists());
}

#[test]
fn mismatched_lengths_name_the_signal() {
    let dir = scratch("mismatch");
    let mut tr = synthetic(50, true);
    tr.dq.pop();
    let err = tracking_figure(&tr, "x", &dir.join("t.png")).unwrap_err();
    let msg = plot_message(err);
    assert!(
        msg.contains("`dq`") && msg.contains("99") && msg.contains("100"),
        "{msg}"
    );

    let mut tr = synthetic(50, true);
    tr.f_hat.truncate(10);
    let msg = plot_message(tracking_figure(&tr, "x", &dir.join("t.png")).unwrap_err());
    assert!(msg.contains("`f_hat`"), "{msg}");

    let mut tr = synthetic(50, true);
    tr.l1.push(1.0);
    let msg = plot_message(tracking_figure(&tr, "x", &dir.join("t.png")).unwrap_err());
    assert!(msg.contains("`l1`"), "{msg}");

    let a = synthetic(50, true);
    let mut b = synthetic(50, true);
    b.dof = 1;
    b.q.truncate(50);
    let runs = [Labelled::new("a", &a), Labelled::new("b", &b)];
    let msg = plot_message(torque_figure(&runs, "x", &dir.join("t.svg")).unwrap_err());
    assert!(msg.contains("trace `b`"), "{msg}");
}

#[test]
fn non_finite_values_and_decreasing_times_are_rejected() {
    let dir = scratch("nan");
    let mut tr = synthetic(50, true);
    tr.tau[7] = f64::NAN;
    let msg = plot_message(
        torque_figure(&[Labelled::new("x", &tr)], "x", &dir.join("t.svg")).unwrap_err(),
    );
    assert!(msg.contains("`tau`") && msg.contains("index 7"), "{msg}");
    let mut tr = synthetic(50, true);
    tr.t[20] = 0.0;
    let msg = plot_message(tracking_figure(&tr, "x", &dir.join("t.svg")).unwrap_err());
    assert!(msg.contains("decrease"), "{msg}");
}

#[test]
fn a_one_joint_trace_cannot_make_the_two_link_tracking_figure() {
    let dir = scratch("onejoint");
    let tr = Trace {
        dof: 1,
        t: vec![0.0, 1.0],
        q: vec![0.0, 1.0],
        dq: vec![0.0, 1.0],
        q_des: vec![0.0, 1.0],
        dq_des: vec![0.0, 1.0],
        e: vec![0.0, 0.0],
        alpha: vec![0.0, 0.0],
        tau: vec![0.0, 0.0],
        ..Trace::default()
    };
    let msg = plot_message(tracking_figure(&tr, "x", &dir.join("t.svg")).unwrap_err());
    assert!(msg.contains("needs 2 joints"), "{msg}");
    // A flat signal still gets a non-empty axis range.
    torque_figure(&[Labelled::new("x", &tr)], "flat", &dir.join("flat.png")).unwrap();
}

#[test]
fn unknown_extension_and_unwritable_path_are_errors() {
    let dir = scratch("paths");
    let tr = synthetic(20, true);
    let msg = plot_message(tracking_figure(&tr, "x", &dir.join("t.jpg")).unwrap_err());
    assert!(msg.contains("extension"), "{msg}");
    std::fs::write(dir.join("file"), b"not a directory").unwrap();
    let err = tracking_figure(&tr, "x", &dir.join("file").join("t.svg")).unwrap_err();
    assert!(
        matches!(err, SimError::Io { .. } | SimError::Plot { .. }),
        "{err:?}"
    );
    assert_eq!(
        ImageFormat::from_path(Path::new("A.PNG")).unwrap(),
        ImageFormat::Png
    );
}

#[test]
fn decimation_keeps_extremes_and_order() {
    let n = 100_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64).collect();
    let mut y: Vec<f64> = t.iter().map(|&x| (x * 1e-3).sin()).collect();
    y[12_345] = 7.0;
    y[67_890] = -9.0;
    let d = draw::decimate(&t, &y);
    assert!(d.len() <= MAX_POINTS + 2, "{} points", d.len());
    assert!(d.contains(&(12_345.0, 7.0)) && d.contains(&(67_890.0, -9.0)));
    assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
    assert_eq!(d[0].0.to_bits(), 0f64.to_bits(), "the first sample is kept");
    // Short signals pass through unchanged.
    let short = draw::decimate(&t[..10], &y[..10]);
    assert_eq!(short.len(), 10);
    assert_eq!(short[3], (3.0, y[3]));
}

#[test]
fn plot_trace_file_reads_a_csv_and_reports_a_missing_one() {
    let dir = scratch("csv");
    let trace = synthetic(500, true);
    let csv = dir.join("run1.csv");
    trace.write_csv(&csv).unwrap();
    let files = plot_trace_file(&csv, &dir.join("figs")).unwrap();
    assert_eq!(files.len(), 8);
    assert!(files.iter().all(|f| f.exists()));
    assert!(dir.join("figs").join("run1-tracking.png").exists());
    let err = plot_trace_file(&dir.join("missing.csv"), &dir).unwrap_err();
    assert!(!matches!(err, SimError::Plot { .. }), "{err:?}");
}
