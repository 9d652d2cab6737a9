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

// ------------------------------------------------------------ strokes

/// The points of `runs` (sampled every quarter pixel) whose nearest pixel is
/// not covered to at least 0.75: with a stroke 2 px wide, every point of the
/// curve is within 0.71 px of its nearest pixel centre, which is then
/// covered to at least 0.79, so a gap-free stroke has none.
fn gaps(cov: &[((i32, i32), f32)], runs: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    let map: std::collections::HashMap<(i32, i32), f32> = cov.iter().copied().collect();
    let mut out = Vec::new();
    for run in runs {
        for seg in run.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            let steps = ((b.0 - a.0).hypot(b.1 - a.1) * 4.0).ceil().max(1.0) as usize;
            for k in 0..=steps {
                let s = k as f64 / steps as f64;
                let p = (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
                let px = (p.0.round() as i32, p.1.round() as i32);
                if map.get(&px).copied().unwrap_or(0.0) < 0.75 {
                    out.push(p);
                }
            }
        }
    }
    out
}

#[test]
fn strokes_cover_every_point_of_the_curve() {
    use super::style::{LINE_WIDTH, coverage};
    // The shapes plotters' bitmap lines break on: long shallow slopes up
    // and down, a zig-zag of a decimated chattering signal, a steep line,
    // and a segment that starts between pixels.
    let zigzag: Vec<(f64, f64)> = (0..60)
        .map(|k| {
            (
                20.0 + f64::from(k) * 1.5,
                if k % 2 == 0 { 40.0 } else { 140.0 },
            )
        })
        .collect();
    let shapes = vec![
        vec![(10.0, 20.0), (190.0, 22.0), (300.0, 19.0)],
        zigzag,
        vec![(50.0, 10.0), (53.0, 190.0)],
        vec![(10.5, 150.25), (200.75, 160.5)],
    ];
    let clip = (0..400, 0..200);
    for shape in &shapes {
        let runs = vec![shape.clone()];
        let cov = coverage(&runs, LINE_WIDTH, &clip);
        assert!(gaps(&cov, &runs).is_empty(), "{:?}", gaps(&cov, &runs));
        assert!(cov.iter().all(|&(_, c)| c > 0.0 && c <= 1.0));
        // The check finds a hole when one pixel on the curve is missing.
        let (a, b) = (shape[0], shape[1]);
        let hole = (
            (a.0 + 0.25 * (b.0 - a.0)).round() as i32,
            (a.1 + 0.25 * (b.1 - a.1)).round() as i32,
        );
        let holed: Vec<_> = cov.iter().copied().filter(|&(p, _)| p != hole).collect();
        assert_eq!(holed.len() + 1, cov.len());
        assert!(
            !gaps(&holed, &runs).is_empty(),
            "a missing pixel must be found"
        );
    }
    // Nothing is painted outside the clip rectangle.
    let runs = vec![vec![(-50.0, -50.0), (500.0, 300.0)]];
    let cov = coverage(&runs, LINE_WIDTH, &(10..100, 20..80));
    assert!(!cov.is_empty());
    assert!(
        cov.iter()
            .all(|&((x, y), _)| (10..100).contains(&x) && (20..80).contains(&y))
    );
}

#[test]
fn dashes_alternate_and_every_series_has_its_own_look() {
    use super::style::{DASHES, LineStyle, PALETTE, dash_runs};
    let line = [(0.0, 0.0), (60.0, 0.0), (60.0, 40.0)];
    let solid = dash_runs(&line, &[]);
    assert_eq!(solid, vec![line.to_vec()]);
    // 10 on, 5 off over 100 px: on at 0–10, 15–25, … , 90–100, the pattern
    // running on across the corner at 60.
    let runs = dash_runs(&line, &[10.0, 5.0]);
    assert_eq!(runs.len(), 7, "{runs:?}");
    let on: f64 = runs
        .iter()
        .flat_map(|r| {
            r.windows(2)
                .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        })
        .sum();
    assert!((on - 70.0).abs() < 1e-9, "{on}");
    // A dash that reaches the corner turns it.
    let runs = dash_runs(&line, &[12.0, 5.0]);
    assert_eq!(runs[3], vec![(51.0, 0.0), (60.0, 0.0), (60.0, 3.0)]);
    // A single point is still drawn (as a dot); no point, nothing.
    assert_eq!(dash_runs(&[(3.0, 4.0)], &[5.0, 5.0]).len(), 1);
    assert!(dash_runs(&[], &[]).is_empty());
    // Seven series: seven colours and seven dash patterns, all different.
    let styles: Vec<LineStyle> = (0..7).map(LineStyle::series).collect();
    for (i, a) in styles.iter().enumerate() {
        for b in &styles[i + 1..] {
            assert!(a.color != b.color && a.dash != b.dash, "{a:?} {b:?}");
        }
    }
    assert_eq!(PALETTE.len(), DASHES.len());
}

// ------------------------------------------------------------ axes

#[test]
fn the_symmetric_log_axis_is_odd_monotone_and_ticked_at_decades() {
    use super::axes::SymLog;
    use plotters::coord::ranged1d::{BoldPoints, Ranged};
    // Torques: steady near 50 N·m, one excursion to −900.
    let mut y: Vec<f64> = (0..1000)
        .map(|k| 50.0 + (f64::from(k) * 0.1).sin())
        .collect();
    y[500] = -900.0;
    let axis = SymLog::fit(&y);
    assert_eq!(
        axis.scale().to_bits(),
        1f64.to_bits(),
        "a decade below the median"
    );
    let r = axis.range();
    assert!(r.start < -900.0 && r.end > 51.0, "{r:?}");
    let px: Vec<i32> = [-900.0, -10.0, -1.0, 0.0, 1.0, 10.0, 50.0]
        .iter()
        .map(|v| axis.map(v, (0, 1000)))
        .collect();
    assert!(px.windows(2).all(|w| w[0] < w[1]), "{px:?}");
    // Odd: ±10 lie equally far from 0.
    let z = axis.map(&0.0, (0, 1000));
    assert!((axis.map(&10.0, (0, 1000)) - z + axis.map(&-10.0, (0, 1000)) - z).abs() <= 1);
    let ticks = axis.key_points(BoldPoints(10));
    for v in [-100.0, -10.0, 0.0, 10.0] {
        assert!(ticks.contains(&v), "{v} not in {ticks:?}");
    }
    assert!(!ticks.contains(&1.0), "±c is not labelled: {ticks:?}");
    // A narrow range still gets labelled ticks; no data, no panic.
    let narrow = SymLog::fit(&[40.0, 60.0]);
    assert!(narrow.key_points(BoldPoints(10)).len() >= 2);
    assert_eq!(SymLog::fit(&[]).scale().to_bits(), 1f64.to_bits());
    assert_eq!(SymLog::fit(&[0.0, 0.0]).scale().to_bits(), 1f64.to_bits());
}

#[test]
fn the_log_range_floors_at_a_quantile_in_whole_decades() {
    use super::axes::log_range;
    // |e| around 1e-3 with a few dips to 1e-9 (zero crossings).
    let mut e: Vec<f64> = (0..1000).map(|k| 1e-3 * (1.0 + f64::from(k % 7))).collect();
    for k in [100, 400, 700] {
        e[k] = 1e-9;
    }
    e.push(0.0);
    let (lo, hi) = log_range(&e, 0.01, 1e-14);
    assert!(
        (lo / 1e-3 - 1.0).abs() < 1e-6 && (hi / 1e-2 - 1.0).abs() < 1e-6,
        "{lo} {hi}"
    );
    // With the 0 quantile the dips set the floor, and `min` bounds it.
    let (lo, _) = log_range(&e, 0.0, 1e-14);
    assert!((lo / 1e-9 - 1.0).abs() < 1e-6, "{lo}");
    let (lo, _) = log_range(&e, 0.0, 1e-6);
    assert!((lo / 1e-6 - 1.0).abs() < 1e-6, "{lo}");
    let (lo, hi) = log_range(&[0.0], 0.5, 1e-14);
    assert!(lo > 0.0 && hi > lo);
}

// ------------------------------------------------------------ figures

#[test]
fn comparison_figures_split_the_transient_from_the_rest() {
    let dir = scratch("split");
    let a = synthetic(5000, true);
    let mut b = synthetic(5000, true);
    b.tau.iter_mut().for_each(|v| *v *= 3.0);
    let runs = [Labelled::new("RBF", &a), Labelled::new("TFCMAC", &b)];
    let files = comparison_figures(&runs, "cmp", &dir).unwrap();
    assert_eq!(files.len(), 6);
    let torque = std::fs::read_to_string(dir.join("cmp-torque.svg")).unwrap();
    for text in [
        "(a) Joint 1: control torque, 0–0.5 s",
        "(b) Joint 1: τ₁ after 0.5 s, symmetric log axis",
        "(d) Joint 2",
        "RBF",
        "TFCMAC",
    ] {
        assert!(torque.contains(text), "the torque SVG lacks `{text}`");
    }
    let errors = std::fs::read_to_string(dir.join("cmp-errors.svg")).unwrap();
    assert!(errors.contains("|e₂| (rad)") && errors.contains("log axis"));
    assert_eq!(png_size(&dir.join("cmp-torque.png")), draw::COMPARISON_SIZE);
    // A trace shorter than four transients keeps one linear panel per joint.
    let short = synthetic(1500, true);
    let p = dir.join("short.svg");
    torque_figure(&[Labelled::new("x", &short)], "short", &p).unwrap();
    let svg = std::fs::read_to_string(&p).unwrap();
    assert!(svg.contains("(b) Joint 2: control torque") && !svg.contains("symmetric"));
}

#[test]
fn the_lyapunov_figure_says_why_l2_is_missing_and_shows_the_parameter_norm() {
    let dir = scratch("lyap");
    let mut a = synthetic(3000, true);
    a.param_norm = (0..3000).map(|k| 10.0 + f64::from(k).sqrt()).collect();
    let b = synthetic(3000, false);
    let runs = [Labelled::new("TFCMAC", &a), Labelled::new("PD", &b)];
    for ext in ["svg", "png"] {
        lyapunov_figure(&runs, "L", &dir.join(format!("l.{ext}"))).unwrap();
    }
    assert_eq!(png_size(&dir.join("l.png")), draw::LYAPUNOV_SIZE);
    let svg = std::fs::read_to_string(dir.join("l.svg")).unwrap();
    for text in ["L₂ of Eq. (26)", "(a) L₁ = ½ αᵀMα", "(b) ‖θ(t)‖", "PD"] {
        assert!(svg.contains(text), "the Lyapunov SVG lacks `{text}`");
    }
    // A parameter norm of the wrong length is named.
    a.param_norm.pop();
    let runs = [Labelled::new("TFCMAC", &a)];
    let msg = plot_message(lyapunov_figure(&runs, "L", &dir.join("m.svg")).unwrap_err());
    assert!(msg.contains("`param_norm`"), "{msg}");
}

/// The ink of `text` drawn at (20, 30) in 40 px on a 200 × 100 white
/// bitmap: one flag per pixel.
fn ink(text: &str, through_plotters: bool) -> Vec<bool> {
    use plotters::prelude::*;
    assert!(super::fonts::ensure_registered());
    let (w, h) = (200u32, 100u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        if through_plotters {
            let style = ("sans-serif", 40).into_font();
            root.draw(&Text::new(text, (20, 30), style)).unwrap();
        } else {
            super::text::draw_text(
                &root,
                text,
                (20, 30),
                40,
                BLACK,
                super::text::Align::Left,
                true,
            )
            .unwrap();
        }
        root.present().unwrap();
    }
    buf.chunks(3).map(|p| p[0] < 160).collect()
}

/// Whether the ink `with` adds to `plain` lies over the letter: within its
/// columns and above its top row.
fn accent_over_letter(plain: &[bool], with: &[bool]) -> bool {
    let w = 200;
    let cols: Vec<usize> = (0..plain.len())
        .filter(|&i| plain[i])
        .map(|i| i % w)
        .collect();
    let top = (0..plain.len()).find(|&i| plain[i]).map(|i| i / w).unwrap();
    let (c0, c1) = (*cols.iter().min().unwrap(), *cols.iter().max().unwrap());
    let added: Vec<usize> = (0..plain.len()).filter(|&i| with[i] && !plain[i]).collect();
    !added.is_empty()
        && added
            .iter()
            .all(|&i| (c0..=c1).contains(&(i % w)) && i / w < top)
}

#[test]
fn f_hat_has_its_accent_over_the_f_in_png_and_svg() {
    let plain = ink("f", false);
    assert!(accent_over_letter(&plain, &ink("f\u{302}", false)));
    // plotters' own text path puts the combining mark after the letter:
    // the check rejects it.
    assert!(!accent_over_letter(&plain, &ink("f\u{302}", true)));
    // In SVG the string keeps the combining mark for the viewer to place.
    let dir = scratch("hat");
    run_figures(&synthetic(200, true), "T", "t", &dir).unwrap();
    let svg = std::fs::read_to_string(dir.join("t-approximation.svg")).unwrap();
    assert!(svg.contains("f\u{302}") && !svg.contains("f\u{2c6}"));
}

// ------------------------------------------------------------ trace files

#[test]
fn a_partial_trace_is_cut_before_its_first_non_finite_sample() {
    let dir = scratch("partial");
    let mut tr = synthetic(100, true);
    tr.tau[2 * 97 + 1] = f64::NAN;
    tr.l1[98] = f64::INFINITY;
    tr.q[2 * 99] = f64::NEG_INFINITY;
    let p = dir.join("tfcmac.partial.csv");
    tr.write_csv(&p).unwrap();
    let f = read_trace_file(&p).unwrap();
    assert_eq!(f.label, "tfcmac.partial");
    assert_eq!(f.trace.len(), 97);
    check_trace(&f.trace, &p).unwrap();
    let (bad, total) = f.truncated.clone().unwrap();
    assert_eq!(
        (bad.column.as_str(), bad.sample, bad.line(), total),
        ("tau2", 97, 99, 100)
    );
    assert!(bad.value.is_nan());
    // Its figures are drawn.
    let files = plot_trace_file(&p, &dir.join("figs")).unwrap();
    assert!(
        dir.join("figs")
            .join("tfcmac.partial-tracking.png")
            .exists()
    );
    assert_eq!(files.len(), 8);

    // The same values in any other trace are bad input naming the file,
    // the line and the column.
    let q = dir.join("tfcmac.csv");
    tr.write_csv(&q).unwrap();
    let err = read_trace_file(&q).unwrap_err();
    assert_eq!(err.kind(), crate::ErrorKind::BadInput);
    let msg = err.to_string();
    assert!(
        msg.contains("tfcmac.csv") && msg.contains("line 99") && msg.contains("`tau2`"),
        "{msg}"
    );
    assert!(plot_trace_file(&q, &dir.join("no")).is_err());
    assert!(!dir.join("no").exists());

    // A partial trace without a finite sample has nothing to draw.
    let mut first = synthetic(10, false);
    first.t[0] = f64::NAN;
    let r = dir.join("x.partial.csv");
    first.write_csv(&r).unwrap();
    let msg = read_trace_file(&r).unwrap_err().to_string();
    assert!(
        msg.contains("`t`") && msg.contains("no finite sample"),
        "{msg}"
    );
    // A finite trace is read as it is.
    let ok = dir.join("ok.csv");
    synthetic(10, false).write_csv(&ok).unwrap();
    let f = read_trace_file(&ok).unwrap();
    assert!(f.truncated.is_none() && f.trace.len() == 10 && f.label == "ok");
}

#[test]
fn the_first_non_finite_value_is_the_earliest_in_csv_order() {
    let mut tr = synthetic(20, true);
    assert!(first_non_finite(&tr).is_none());
    tr.l1[5] = f64::NAN;
    tr.e[2 * 5 + 1] = f64::NAN;
    tr.f_star[2 * 6] = f64::NAN;
    let b = first_non_finite(&tr).unwrap();
    assert_eq!((b.column.as_str(), b.sample), ("e2", 5));
    tr.t[3] = f64::INFINITY;
    assert_eq!(first_non_finite(&tr).unwrap().column, "t");
}
