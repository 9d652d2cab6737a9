//! Property tests (proptest, fixed seed): the CSV form of a trace round-trips
//! bit for bit, and the metrics obey their defining inequalities.

#![allow(
    clippy::float_cmp,
    reason = "bit-identical round trips and an exact maximum are the point"
)]

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use sim::{Metrics, MetricsSpec, Trace};

fn config() -> Config {
    Config {
        cases: 64,
        rng_seed: RngSeed::Fixed(0x51D_2018),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Any finite f64, including subnormals, negative zero and extremes.
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>().prop_filter("finite", |v| v.is_finite()),
        Just(-0.0),
        Just(f64::MIN_POSITIVE / 4.0),
        Just(f64::MAX),
        -1.0..1.0f64,
    ]
}

/// A trace of `dof` joints and `k` samples on a 1 ms grid with arbitrary
/// finite signals; `optional` adds f̂, f* and the parameter norm.
fn trace(dof: usize, k: usize, optional: bool) -> impl Strategy<Value = Trace> {
    let per = dof * k;
    let n_signals = if optional { 9 } else { 7 };
    (
        proptest::collection::vec(finite(), per * n_signals),
        proptest::collection::vec(finite(), k * 2),
    )
        .prop_map(move |(v, w)| {
            let mut chunks = v.chunks(per).map(<[f64]>::to_vec);
            let mut tr = Trace {
                dof,
                t: (0..k).map(|i| i as f64 * 1e-3).collect(),
                ..Trace::default()
            };
            tr.q = chunks.next().unwrap();
            tr.dq = chunks.next().unwrap();
            tr.q_des = chunks.next().unwrap();
            tr.dq_des = chunks.next().unwrap();
            tr.e = chunks.next().unwrap();
            tr.alpha = chunks.next().unwrap();
            tr.tau = chunks.next().unwrap();
            if optional {
                tr.f_hat = chunks.next().unwrap();
                tr.f_star = chunks.next().unwrap();
                tr.param_norm = w[k..].to_vec();
            }
            tr.l1 = w[..k].to_vec();
            tr
        })
}

fn scratch() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sim-prop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn csv_round_trip_is_bit_identical(
        tr in (1usize..4, 2usize..20, any::<bool>()).prop_flat_map(|(d, k, o)| trace(d, k, o)),
    ) {
        let p = scratch().join(format!("rt-{}-{}-{}.csv", tr.dof, tr.len(), tr.f_hat.len()));
        tr.write_csv(&p).unwrap();
        let back = Trace::read_csv(&p).unwrap();
        std::fs::remove_file(&p).unwrap();
        prop_assert_eq!(
            back.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            tr.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        prop_assert_eq!(back, tr);
    }

    #[test]
    fn metrics_obey_their_inequalities(
        e in proptest::collection::vec(-1.0..1.0f64, 10..200),
        tau in proptest::collection::vec(-50.0..50.0f64, 200),
    ) {
        let k = e.len();
        let tr = Trace {
            dof: 1,
            t: (0..k).map(|i| i as f64 * 1e-3).collect(),
            q: vec![0.0; k],
            dq: vec![0.0; k],
            q_des: e.clone(),
            dq_des: vec![0.0; k],
            e: e.clone(),
            alpha: vec![0.0; k],
            tau: tau[..k].to_vec(),
            l1: vec![0.0; k],
            ..Trace::default()
        };
        let m = Metrics::from_trace(&tr, &MetricsSpec { settling_time: 0.0, band: 0.5 });
        let max_abs = e.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        // RMS ≤ max, and the max after settling (from t = 0) is the max.
        prop_assert!(m.rmse_q[0] <= max_abs * (1.0 + 1e-12));
        prop_assert_eq!(m.max_error_after_settling[0], max_abs);
        // IAE ≤ (duration) · max.
        prop_assert!(m.iae[0] <= (k - 1) as f64 * 1e-3 * max_abs * (1.0 + 1e-12));
        // Total variation ≥ |τ_N − τ_0|.
        prop_assert!(m.tau_total_variation[0] >= (tau[k - 1] - tau[0]).abs() * (1.0 - 1e-12));
        // Convergence time: after it every |e| is in the band; just before it
        // (if not at t = 0) one is outside.
        match m.convergence_time {
            Some(tc) => {
                let kc = (tc / 1e-3).round() as usize;
                prop_assert!(e[kc..].iter().all(|v| v.abs() <= 0.5));
                if kc > 0 {
                    prop_assert!(e[kc - 1].abs() > 0.5);
                }
            }
            None => prop_assert!(e[k - 1].abs() > 0.5),
        }
    }
}
