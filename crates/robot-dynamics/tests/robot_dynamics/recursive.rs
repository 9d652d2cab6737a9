//! The recursive algorithms of the serial chain (RNEA, passivity RNEA, CRBA,
//! the `O(n²)` Coriolis matrix, ABA), through the model traits, the generic
//! entry points and `SerialChain`'s own methods, against the dual-number /
//! Jacobian oracle (`SerialChain::oracle_*`) over random 2–8-joint chains.

// Exact comparisons (outputs left untouched, identical paths) are the point
// in places.
#![allow(clippy::float_cmp)]

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use robot_dynamics::{
    ChainSpec, Coriolis, DynamicsError, DynamicsWorkspace, Gravity, Inertia, JointKind, JointSpec,
    LinkSpec, Model, NoFriction, Origin, SerialChain, forward_dynamics_into, inverse_dynamics_into,
    passivity_into,
};

use super::chain::{chain_strategy_up_to, config, state_strategy};

/// A chain, `(q, q̇)`, `(q̇_r, q̈_r)` and `τ`.
type Case = (ChainSpec, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn amax(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |a: f64, v| a.max(v.abs()))
}

/// `|a − b|∞ ≤ 1e-10 (1 + |b|∞)`.
fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= 1e-10 * (1.0 + amax(b)))
}

/// `M x + V y + G` from the oracle.
fn oracle_sum(chain: &SerialChain, q: &[f64], qd: &[f64], y: &[f64], x: &[f64]) -> Vec<f64> {
    let m = chain.oracle_inertia(q).unwrap();
    let v = chain.oracle_coriolis(q, qd).unwrap();
    let g = DVector::from_vec(chain.oracle_gravity(q).unwrap());
    let r = m * DVector::from_column_slice(x) + v * DVector::from_column_slice(y) + g;
    r.as_slice().to_vec()
}

/// A chain, a state `(q, q̇)` and three more vectors (`q̇_r`, `q̈_r`, `τ`).
fn case() -> impl Strategy<Value = Case> {
    chain_strategy_up_to(8)
        .prop_flat_map(|spec| {
            let n = spec.joints.len();
            (
                Just(spec),
                state_strategy(n),
                state_strategy(n),
                prop::collection::vec(-5.0..5.0f64, n),
            )
        })
        .prop_map(|(spec, (q, qd), (qd_r, qdd_r), tau)| (spec, q, qd, qd_r, qdd_r, tau))
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn every_recursion_matches_the_oracle((spec, q, qd, qd_r, qdd_r, tau) in case()) {
        let chain = SerialChain::new(spec).unwrap();
        let n = chain.dof();
        let mut ws = chain.workspace();
        let mut m = DMatrix::zeros(n, n);
        let mut v = DMatrix::zeros(n, n);
        let mut g = vec![0.0; n];
        let mut out = vec![0.0; n];

        chain.inertia_into(&mut ws, &q, &mut m).unwrap();
        let m_o = chain.oracle_inertia(&q).unwrap();
        prop_assert!(close(m.as_slice(), m_o.as_slice()), "M {} vs {}", m, m_o);

        chain.coriolis_into(&mut ws, &q, &qd, &mut v).unwrap();
        let v_o = chain.oracle_coriolis(&q, &qd).unwrap();
        prop_assert!(close(v.as_slice(), v_o.as_slice()), "V {} vs {}", v, v_o);

        chain.gravity_into(&mut ws, &q, &mut g).unwrap();
        let g_o = chain.oracle_gravity(&q).unwrap();
        prop_assert!(close(&g, &g_o), "G {:?} vs {:?}", g, g_o);

        chain.rnea_into(&mut ws, &q, &qd, &qdd_r, &mut out).unwrap();
        let want = oracle_sum(&chain, &q, &qd, &qd, &qdd_r);
        prop_assert!(close(&out, &want), "RNEA {:?} vs {:?}", out, want);

        chain.nonlinear_effects_into(&mut ws, &q, &qd, &mut out).unwrap();
        let want = oracle_sum(&chain, &q, &qd, &qd, &vec![0.0; n]);
        prop_assert!(close(&out, &want), "V q̇ + G {:?} vs {:?}", out, want);

        chain.passivity_rnea_into(&mut ws, &q, &qd, &qd_r, &qdd_r, &mut out).unwrap();
        let want = oracle_sum(&chain, &q, &qd, &qd_r, &qdd_r);
        prop_assert!(close(&out, &want), "passivity {:?} vs {:?}", out, want);

        // ABA: the oracle's residual M q̈ + V q̇ + G − τ, relative to its terms.
        let mut qdd = vec![0.0; n];
        chain.aba_into(&mut ws, &q, &qd, &tau, &mut qdd).unwrap();
        let r = oracle_sum(&chain, &q, &qd, &qd, &qdd);
        let size = m_o.amax() * amax(&qdd) + amax(&tau) + amax(&g_o) + 1.0;
        for i in 0..n {
            prop_assert!((r[i] - tau[i]).abs() <= 1e-10 * size, "ABA joint {}: {} vs {}", i, r[i], tau[i]);
        }

        // The generic entry points take the recursive paths (forward
        // dynamics: CRBA + RNEA + Cholesky, the same residual bound).
        let mut dws = DynamicsWorkspace::new(&chain);
        let mut a = vec![0.0; n];
        forward_dynamics_into(&chain, &NoFriction, &mut dws, &q, &qd, &tau, None, &mut a).unwrap();
        let r = oracle_sum(&chain, &q, &qd, &qd, &a);
        for i in 0..n {
            prop_assert!((r[i] - tau[i]).abs() <= 1e-10 * size, "forward joint {}: {} vs {}", i, r[i], tau[i]);
        }
        inverse_dynamics_into(&chain, &NoFriction, &mut dws, &q, &qd, &qdd_r, &mut out).unwrap();
        let mut b = vec![0.0; n];
        chain.rnea_into(&mut ws, &q, &qd, &qdd_r, &mut b).unwrap();
        prop_assert_eq!(&out, &b);
        passivity_into(&chain, &NoFriction, &mut dws, &q, &qd, &qd_r, &qdd_r, &mut out).unwrap();
        chain.passivity_rnea_into(&mut ws, &q, &qd, &qd_r, &qdd_r, &mut b).unwrap();
        prop_assert_eq!(&out, &b);
        prop_assert_eq!(dws.last_inertia(), &m);
    }
}

#[test]
fn the_oracle_comparisons_can_fail() {
    // A wrong velocity for V, a wrong torque for ABA: both are caught.
    let chain = SerialChain::new(
        serde_json::from_str(
            r#"{"joints": [
                {"kind": "revolute", "axis": [0, 0, 1]},
                {"kind": "revolute", "origin": {"xyz": [0.3, 0, 0.1], "rpy": [0.4, 0, 0]}, "axis": [0, 1, 0]},
                {"kind": "prismatic", "origin": {"xyz": [0.2, 0, 0]}, "axis": [1, 0, 1]}],
              "links": [
                {"mass": 1.0, "com": [0.1, 0, 0], "inertia": [[0.02, 0, 0], [0, 0.03, 0], [0, 0, 0.04]]},
                {"mass": 2.0, "com": [0.1, 0.05, 0], "inertia": [[0.02, 0, 0], [0, 0.03, 0], [0, 0, 0.04]]},
                {"mass": 0.5, "com": [0, 0.1, 0], "inertia": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]}]}"#,
        )
        .unwrap(),
    )
    .unwrap();
    let (q, qd) = ([0.3, -0.7, 0.2], [1.0, -0.5, 0.8]);
    let v = chain.coriolis(&q, &qd).unwrap();
    let slipped = chain.oracle_coriolis(&q, &[1.01, -0.5, 0.8]).unwrap();
    assert!(!close(v.as_slice(), slipped.as_slice()));
    assert!(close(
        v.as_slice(),
        chain.oracle_coriolis(&q, &qd).unwrap().as_slice()
    ));
    let mut ws = chain.workspace();
    let mut qdd = [0.0; 3];
    chain
        .aba_into(&mut ws, &q, &qd, &[0.5, 0.0, -1.0], &mut qdd)
        .unwrap();
    let r = oracle_sum(&chain, &q, &qd, &qd, &qdd);
    assert!(close(&r, &[0.5, 0.0, -1.0]));
    assert!(!close(&r, &[0.5, 0.0, -1.001]));
}

#[test]
fn a_point_mass_tip_on_its_own_axis_is_singular() {
    // The tip is a point mass on its own revolute axis: M₂₂ = 0.
    let joint = |x: f64| JointSpec {
        kind: JointKind::Revolute,
        origin: Origin {
            xyz: [x, 0.0, 0.0],
            rpy: [0.0; 3],
        },
        axis: [0.0, 0.0, 1.0],
    };
    let link = |com: f64| LinkSpec {
        mass: 1.0,
        com: [com, 0.0, 0.0],
        inertia: [[0.0; 3]; 3],
    };
    let chain = SerialChain::new(ChainSpec {
        joints: vec![joint(0.0), joint(0.5)],
        links: vec![link(0.5), link(0.0)],
        gravity: [0.0, -9.81, 0.0],
    })
    .unwrap();
    let mut ws = chain.workspace();
    let mut qdd = [7.0; 2];
    let (q, qd, tau) = ([0.1, 0.2], [0.3, 0.4], [1.0, 0.0]);
    assert!(matches!(
        chain.aba_into(&mut ws, &q, &qd, &tau, &mut qdd),
        Err(DynamicsError::SingularInertia)
    ));
    assert_eq!(qdd, [7.0; 2], "output written on error");
    let mut dws = DynamicsWorkspace::new(&chain);
    assert!(matches!(
        forward_dynamics_into(&chain, &NoFriction, &mut dws, &q, &qd, &tau, None, &mut qdd),
        Err(DynamicsError::SingularInertia)
    ));
    // With a second body mass off the axis the same chain solves.
    let ok = SerialChain::new(ChainSpec {
        links: vec![link(0.5), link(0.2)],
        ..chain.spec().clone()
    })
    .unwrap();
    assert!(ok.aba_into(&mut ws, &q, &qd, &tau, &mut qdd).is_ok());
}

#[test]
fn the_recursions_reject_bad_input_by_name() {
    let chain = SerialChain::paper_arm();
    let mut ws = chain.workspace();
    let (ok, short, nan) = ([0.1, 0.2], [0.1], [0.0, f64::NAN]);
    let mut out = [0.0; 2];
    let mismatch = |r: Result<(), DynamicsError>, what: &str| matches!(r, Err(DynamicsError::DimensionMismatch { what: w, .. }) if w == what);
    let non_finite = |r: Result<(), DynamicsError>, what: &str| matches!(r, Err(DynamicsError::NonFinite { what: w, index: 1, .. }) if w == what);
    assert!(mismatch(
        chain.rnea_into(&mut ws, &short, &ok, &ok, &mut out),
        "q"
    ));
    assert!(non_finite(
        chain.rnea_into(&mut ws, &ok, &ok, &nan, &mut out),
        "qdd"
    ));
    assert!(mismatch(
        chain.rnea_into(&mut ws, &ok, &ok, &ok, &mut [0.0; 3]),
        "tau"
    ));
    assert!(non_finite(
        chain.nonlinear_effects_into(&mut ws, &ok, &nan, &mut out),
        "qd"
    ));
    assert!(mismatch(
        chain.passivity_rnea_into(&mut ws, &ok, &ok, &short, &ok, &mut out),
        "qd_r"
    ));
    assert!(mismatch(
        chain.passivity_rnea_into(&mut ws, &ok, &ok, &ok, &short, &mut out),
        "qdd_r"
    ));
    assert!(non_finite(
        chain.aba_into(&mut ws, &ok, &ok, &nan, &mut out),
        "tau"
    ));
    assert!(mismatch(
        chain.aba_into(&mut ws, &ok, &ok, &ok, &mut [0.0; 1]),
        "qdd"
    ));
    let mut ws3 = {
        let mut s = chain.spec().clone();
        s.joints.push(s.joints[1]);
        s.links.push(s.links[1]);
        SerialChain::new(s).unwrap().workspace()
    };
    assert!(mismatch(
        chain.aba_into(&mut ws3, &ok, &ok, &ok, &mut out),
        "workspace"
    ));
    assert!(mismatch(chain.oracle_inertia(&short).map(|_| ()), "q"));
    assert!(non_finite(
        chain.oracle_coriolis(&ok, &nan).map(|_| ()),
        "qd"
    ));
    assert_eq!(out, [0.0; 2], "output written on error");
}
