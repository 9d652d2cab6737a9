//! The generic chain against fixtures produced by Pinocchio
//! (`fixtures/make_fixtures.py`, an independent rigid-body library): `M`
//! (CRBA), `C` (`computeCoriolisMatrix`), `G` and forward dynamics (ABA).

use nalgebra::DMatrix;
use robot_dynamics::{
    ChainSpec, Coriolis, Gravity, Inertia, InertiaDerivative, NoFriction, SerialChain, TwoLinkArm,
    forward_dynamics, skew_residual,
};
use serde::Deserialize;

/// `fixtures/pinocchio.json` (also read by the passivity and no-alloc tests).
#[derive(Deserialize)]
pub(super) struct Fixtures {
    generator: String,
    pub(super) robots: Vec<Robot>,
}

#[derive(Deserialize)]
pub(super) struct Robot {
    pub(super) name: String,
    pub(super) spec: ChainSpec,
    pub(super) states: Vec<State>,
}

/// One state with Pinocchio's results.
#[derive(Deserialize)]
pub(super) struct State {
    pub(super) q: Vec<f64>,
    pub(super) v: Vec<f64>,
    tau: Vec<f64>,
    #[serde(rename = "M")]
    pub(super) m: Vec<Vec<f64>>,
    #[serde(rename = "C")]
    pub(super) c: Vec<Vec<f64>>,
    #[serde(rename = "G")]
    pub(super) g: Vec<f64>,
    qdd: Vec<f64>,
}

fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows.len(), |r, c| rows[r][c])
}

pub(super) fn fixtures() -> Fixtures {
    serde_json::from_str(include_str!("../../fixtures/pinocchio.json")).unwrap()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0, |m, (x, y)| f64::max(m, (x - y).abs()))
}

#[test]
fn chain_matches_pinocchio() {
    let f = fixtures();
    assert!(f.generator.starts_with("pinocchio"));
    assert_eq!(f.robots.len(), 3);
    for robot in &f.robots {
        let chain = SerialChain::new(robot.spec.clone()).unwrap();
        assert!(robot.states.len() >= 5);
        for (k, s) in robot.states.iter().enumerate() {
            let what = format!("{} state {k}", robot.name);
            let m = chain.inertia(&s.q).unwrap();
            let m_ref = matrix(&s.m);
            let tol = 1e-12 * (1.0 + m_ref.amax());
            assert!((&m - &m_ref).amax() < tol, "{what}: M\n{m}\nvs\n{m_ref}");
            let c = chain.coriolis(&s.q, &s.v).unwrap();
            let c_ref = matrix(&s.c);
            let tol =
                1e-12 * (1.0 + m_ref.amax()) * (1.0 + s.v.iter().map(|x| x.abs()).sum::<f64>());
            assert!((&c - &c_ref).amax() < tol, "{what}: C\n{c}\nvs\n{c_ref}");
            let g = chain.gravity(&s.q).unwrap();
            assert!(
                max_diff(&g, &s.g)
                    < 1e-11 * (1.0 + s.g.iter().fold(0.0, |a, x| f64::max(a, x.abs()))),
                "{what}: G"
            );
            let qdd = forward_dynamics(&chain, &NoFriction, &s.q, &s.v, &s.tau, None).unwrap();
            assert!(
                max_diff(&qdd, &s.qdd)
                    < 1e-9 * (1.0 + s.qdd.iter().fold(0.0, |a, x| f64::max(a, x.abs()))),
                "{what}: qdd {qdd:?} vs {:?}",
                s.qdd
            );
            // Pinocchio's C also passes our skew check with our Ṁ.
            let mdot = chain.inertia_derivative(&s.q, &s.v).unwrap();
            assert!(skew_residual(&mdot, &c_ref) < 1e-10 * (1.0 + m_ref.amax()));
        }
    }
}

#[test]
fn closed_form_paper_arm_matches_pinocchio() {
    let f = fixtures();
    let robot = f.robots.iter().find(|r| r.name == "paper_arm").unwrap();
    let arm = TwoLinkArm::paper();
    for s in &robot.states {
        assert!((arm.inertia(&s.q).unwrap() - matrix(&s.m)).amax() < 1e-12);
        assert!((arm.coriolis(&s.q, &s.v).unwrap() - matrix(&s.c)).amax() < 1e-12);
        assert!(max_diff(&arm.gravity(&s.q).unwrap(), &s.g) < 1e-12);
    }
}
