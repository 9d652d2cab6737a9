//! The generic serial chain: agreement with the closed-form arm, property
//! tests over random 2–7-link chains (against central finite differences and
//! conservation laws), and validation of specs.

use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use robot_dynamics::{
    ChainSpec, Coriolis, DynamicsError, DynamicsWorkspace, Friction, Gravity, Inertia,
    InertiaDerivative, JointKind, JointSpec, LinkSpec, Model, NoFriction, Origin, PotentialEnergy,
    SerialChain, TwoLinkArm, ViscousFriction, check_positive_definite, forward_dynamics_into,
    inverse_dynamics_into, skew_residual, symmetry_residual,
};

fn quad(m: &DMatrix<f64>, x: &[f64]) -> f64 {
    (m * nalgebra::DVector::from_column_slice(x)).dot(&nalgebra::DVector::from_column_slice(x))
}

#[test]
fn paper_arm_as_chain_matches_closed_form() {
    for arm in [
        TwoLinkArm::paper(),
        TwoLinkArm::new(0.9, 0.7, 1.3, 0.6, 9.81).unwrap(),
    ] {
        let chain = SerialChain::from_two_link_arm(&arm).unwrap();
        assert_eq!(chain.dof(), 2);
        let mut ws = chain.workspace();
        let mut m = DMatrix::zeros(2, 2);
        let mut v = DMatrix::zeros(2, 2);
        let mut md = DMatrix::zeros(2, 2);
        let mut g = [0.0; 2];
        for k in 0..50 {
            let t = f64::from(k);
            let q = [(1.3 * t).sin() * 3.0, (0.7 * t + 1.0).cos() * 3.0];
            let qd = [(0.3 * t).cos() * 4.0, (1.1 * t).sin() * 4.0];
            chain.inertia_into(&mut ws, &q, &mut m).unwrap();
            chain.coriolis_into(&mut ws, &q, &qd, &mut v).unwrap();
            chain
                .inertia_derivative_into(&mut ws, &q, &qd, &mut md)
                .unwrap();
            chain.gravity_into(&mut ws, &q, &mut g).unwrap();
            assert!((&m - arm.inertia(&q).unwrap()).amax() < 1e-12);
            assert!((&v - arm.coriolis(&q, &qd).unwrap()).amax() < 1e-12);
            assert!((&md - arm.inertia_derivative(&q, &qd).unwrap()).amax() < 1e-12);
            let gc = arm.gravity(&q).unwrap();
            assert!((g[0] - gc[0]).abs() < 1e-12 && (g[1] - gc[1]).abs() < 1e-12);
            let u = chain.potential_energy_with(&mut ws, &q).unwrap();
            assert!((u - arm.potential_energy(&q).unwrap()).abs() < 1e-12);
        }
    }
}

/// Random chain description: 2 to 7 links, mostly revolute, random axes,
/// placements, masses, centres of mass and inertia tensors `R diag(a,b,c) Rᵀ`
/// with `(a, b, c)` satisfying the triangle inequality strictly.
fn chain_strategy() -> impl Strategy<Value = ChainSpec> {
    chain_strategy_up_to(7)
}

/// [`chain_strategy`] with 2 to `max_joints` links.
pub(super) fn chain_strategy_up_to(max_joints: usize) -> impl Strategy<Value = ChainSpec> {
    let axis = (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_filter("axis away from zero", |(x, y, z)| {
            x * x + y * y + z * z > 0.05
        })
        .prop_map(|(x, y, z)| [x, y, z]);
    let joint = (
        prop::bool::weighted(0.75),
        prop::array::uniform3(-0.5..0.5f64),
        prop::array::uniform3(-3.1..3.1f64),
        axis,
    )
        .prop_map(|(rev, xyz, rpy, axis)| JointSpec {
            kind: if rev {
                JointKind::Revolute
            } else {
                JointKind::Prismatic
            },
            origin: Origin { xyz, rpy },
            axis,
        });
    let link = (
        0.2..5.0f64,
        prop::array::uniform3(-0.3..0.3f64),
        (0.01..0.3f64, 0.01..0.3f64, 0.1..0.9f64),
        prop::array::uniform3(-3.1..3.1f64),
    )
        .prop_map(|(mass, com, (a, b, u), rpy)| {
            let c = (a - b).abs() + u * (a + b - (a - b).abs());
            let r = nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
            let i = r.matrix()
                * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(a, b, c))
                * r.matrix().transpose();
            let i = (i + i.transpose()) * 0.5;
            LinkSpec {
                mass,
                com,
                inertia: std::array::from_fn(|row| std::array::from_fn(|col| i[(row, col)])),
            }
        });
    let gravity = prop::array::uniform3(-10.0..10.0f64);
    (2usize..=max_joints)
        .prop_flat_map(move |n| {
            (
                prop::collection::vec(joint.clone(), n),
                prop::collection::vec(link.clone(), n),
                gravity.clone(),
            )
        })
        .prop_map(|(joints, links, gravity)| ChainSpec {
            joints,
            links,
            gravity,
        })
}

pub(super) fn state_strategy(n: usize) -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(-3.0..3.0f64, n),
        prop::collection::vec(-2.0..2.0f64, n),
    )
}

fn case() -> impl Strategy<Value = (ChainSpec, Vec<f64>, Vec<f64>)> {
    chain_strategy()
        .prop_flat_map(|spec| {
            let n = spec.joints.len();
            (Just(spec), state_strategy(n))
        })
        .prop_map(|(spec, (q, qd))| (spec, q, qd))
}

/// Size of the problem: total mass times squared reach plus rotational
/// inertia, the scale of `M`'s entries.
pub(super) fn inertia_scale(spec: &ChainSpec, q: &[f64]) -> f64 {
    let reach: f64 = spec
        .joints
        .iter()
        .zip(&spec.links)
        .zip(q)
        .map(|((j, l), qi)| {
            let norm = |v: &[f64; 3]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
            norm(&j.origin.xyz)
                + norm(&l.com)
                + if j.kind == JointKind::Prismatic {
                    qi.abs()
                } else {
                    0.0
                }
        })
        .sum();
    let mass: f64 = spec.links.iter().map(|l| l.mass).sum();
    let rot: f64 = spec
        .links
        .iter()
        .map(|l| l.inertia[0][0] + l.inertia[1][1] + l.inertia[2][2])
        .sum();
    mass * reach.max(1.0).powi(2) + rot
}

pub(super) fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_2018),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn inertia_is_symmetric_positive_definite((spec, q, _qd) in case()) {
        let chain = SerialChain::new(spec).unwrap();
        let m = chain.inertia(&q).unwrap();
        prop_assert!(symmetry_residual(&m) <= 0.0);
        prop_assert!(check_positive_definite("M", &m).is_ok(), "M = {m}");
    }

    #[test]
    fn skew_residual_is_small((spec, q, qd) in case()) {
        let chain = SerialChain::new(spec.clone()).unwrap();
        let mdot = chain.inertia_derivative(&q, &qd).unwrap();
        let v = chain.coriolis(&q, &qd).unwrap();
        let speed = qd.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        // Tolerance: 64 n ε × (scale of M) × (1 + |q̇|∞), the rounding level of Ṁ and V.
        let tol = 64.0 * q.len() as f64 * f64::EPSILON * inertia_scale(&spec, &q) * (1.0 + speed);
        let r = skew_residual(&mdot, &v);
        prop_assert!(r <= tol, "residual {} > {}", r, tol);
    }

    #[test]
    fn mdot_and_christoffel_v_match_central_differences((spec, q, qd) in case()) {
        let chain = SerialChain::new(spec.clone()).unwrap();
        let n = q.len();
        let h = 1e-5;
        // ∂M/∂q_i by central differences.
        let dm: Vec<DMatrix<f64>> = (0..n).map(|i| {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            (chain.inertia(&qp).unwrap() - chain.inertia(&qm).unwrap()) / (2.0 * h)
        }).collect();
        let scale = inertia_scale(&spec, &q);
        let tol = 1e-7 * scale * (1.0 + qd.iter().map(|v| v.abs()).sum::<f64>());
        let mdot = chain.inertia_derivative(&q, &qd).unwrap();
        let mdot_fd = (0..n).fold(DMatrix::zeros(n, n), |acc, i| acc + &dm[i] * qd[i]);
        prop_assert!((&mdot - &mdot_fd).amax() <= tol, "Mdot {} vs {}", mdot, mdot_fd);
        // V_kj = Σ_i ½(∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i
        let v = chain.coriolis(&q, &qd).unwrap();
        let v_fd = DMatrix::from_fn(n, n, |k, j| {
            (0..n).map(|i| 0.5 * (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * qd[i]).sum::<f64>()
        });
        prop_assert!((&v - &v_fd).amax() <= tol, "V {} vs {}", v, v_fd);
    }

    #[test]
    fn gravity_is_gradient_of_potential((spec, q, _qd) in case()) {
        let chain = SerialChain::new(spec.clone()).unwrap();
        let g = chain.gravity(&q).unwrap();
        let h = 1e-6;
        let gmag = spec.gravity.iter().map(|a| a * a).sum::<f64>().sqrt();
        let mass: f64 = spec.links.iter().map(|l| l.mass).sum();
        for i in 0..q.len() {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let fd = (chain.potential_energy(&qp).unwrap() - chain.potential_energy(&qm).unwrap()) / (2.0 * h);
            prop_assert!((g[i] - fd).abs() <= 1e-7 * (1.0 + gmag * mass * inertia_scale(&spec, &q).sqrt()));
        }
    }

    #[test]
    fn inverse_of_forward_dynamics_round_trips((spec, q, qd) in case(), seed in prop::collection::vec(-5.0..5.0f64, 7)) {
        let chain = SerialChain::new(spec).unwrap();
        let n = q.len();
        let friction = ViscousFriction::new(vec![0.3; n]).unwrap();
        let tau = &seed[..n];
        let mut ws = DynamicsWorkspace::new(&chain);
        let mut qdd = vec![0.0; n];
        forward_dynamics_into(&chain, &friction, &mut ws, &q, &qd, tau, None, &mut qdd).unwrap();
        let mut back = vec![0.0; n];
        inverse_dynamics_into(&chain, &friction, &mut ws, &q, &qd, &qdd, &mut back).unwrap();
        // Every other backend gives the same accelerations.
        let amax = qdd.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        for backend in crate::backends() {
            let mut ws_b = DynamicsWorkspace::with_backend(&chain, backend);
            let mut qdd_b = vec![0.0; n];
            forward_dynamics_into(&chain, &friction, &mut ws_b, &q, &qd, tau, None, &mut qdd_b).unwrap();
            for i in 0..n {
                prop_assert!((qdd[i] - qdd_b[i]).abs() <= 1e-9 * amax, "{backend:?} {} vs nalgebra {}", qdd_b[i], qdd[i]);
            }
        }
        // Backward stability of the Cholesky solve: |τ' − τ| ≲ n ε |M| |q̈| + |rhs|.
        let m = chain.inertia(&q).unwrap();
        let size = m.amax() * qdd.iter().fold(0.0f64, |a, v| a.max(v.abs()))
            + tau.iter().fold(0.0f64, |a, v| a.max(v.abs()))
            + chain.gravity(&q).unwrap().iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..n {
            prop_assert!((back[i] - tau[i]).abs() <= 1e3 * n as f64 * f64::EPSILON * (1.0 + size),
                "joint {}: {} vs {}", i, back[i], tau[i]);
        }
    }

    #[test]
    fn power_balance((spec, q, qd) in case(), seed in prop::collection::vec(-5.0..5.0f64, 7)) {
        // d/dt(½ q̇ᵀMq̇ + U) = q̇ᵀ(τ − F), the left side by central differences in
        // time along the second-order Taylor expansion of the trajectory.
        let chain = SerialChain::new(spec.clone()).unwrap();
        let n = q.len();
        let friction = ViscousFriction::new(vec![0.5; n]).unwrap();
        let tau = &seed[..n];
        let mut ws = DynamicsWorkspace::new(&chain);
        let mut qdd = vec![0.0; n];
        forward_dynamics_into(&chain, &friction, &mut ws, &q, &qd, tau, None, &mut qdd).unwrap();
        let energy = |s: f64| {
            let qs: Vec<f64> = (0..n).map(|i| q[i] + s * qd[i] + 0.5 * s * s * qdd[i]).collect();
            let vs: Vec<f64> = (0..n).map(|i| qd[i] + s * qdd[i]).collect();
            0.5 * quad(&chain.inertia(&qs).unwrap(), &vs) + chain.potential_energy(&qs).unwrap()
        };
        let h = 1e-4 / (1.0 + qdd.iter().fold(0.0f64, |a, v| a.max(v.abs()))).sqrt();
        let de = (energy(h) - energy(-h)) / (2.0 * h);
        let f = friction.friction(&qd).unwrap();
        let p: f64 = (0..n).map(|i| qd[i] * (tau[i] - f[i])).sum();
        let scale = p.abs() + qd.iter().zip(tau).map(|(v, t)| (v * t).abs()).sum::<f64>() + 1.0;
        prop_assert!((de - p).abs() <= 1e-5 * scale, "dE/dt {} vs power {}", de, p);
    }
}

fn rk4(
    chain: &SerialChain,
    ws: &mut DynamicsWorkspace<robot_dynamics::ChainWorkspace>,
    x: &mut [f64],
    dt: f64,
    k: &mut [Vec<f64>; 5],
) {
    let n = chain.dof();
    let zero = vec![0.0; n];
    let eval = |ws: &mut DynamicsWorkspace<_>, x: &[f64], out: &mut [f64]| {
        out[..n].copy_from_slice(&x[n..]);
        forward_dynamics_into(
            chain,
            &NoFriction,
            ws,
            &x[..n],
            &x[n..],
            &zero,
            None,
            &mut out[n..],
        )
        .unwrap();
    };
    let [k1, k2, k3, k4, tmp] = k;
    eval(ws, x, k1);
    for i in 0..2 * n {
        tmp[i] = x[i] + 0.5 * dt * k1[i];
    }
    eval(ws, tmp, k2);
    for i in 0..2 * n {
        tmp[i] = x[i] + 0.5 * dt * k2[i];
    }
    eval(ws, tmp, k3);
    for i in 0..2 * n {
        tmp[i] = x[i] + dt * k3[i];
    }
    eval(ws, tmp, k4);
    for i in 0..2 * n {
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

fn total_energy(chain: &SerialChain, x: &[f64]) -> f64 {
    let n = chain.dof();
    0.5 * quad(&chain.inertia(&x[..n]).unwrap(), &x[n..]) + chain.potential_energy(&x[..n]).unwrap()
}

proptest! {
    #![proptest_config(config(32))]

    #[test]
    fn unforced_frictionless_chain_conserves_energy((spec, q, qd) in case()) {
        let chain = SerialChain::new(spec).unwrap();
        let n = chain.dof();
        let mut ws = DynamicsWorkspace::new(&chain);
        let mut x: Vec<f64> = q.iter().chain(&qd).copied().collect();
        let mut k = std::array::from_fn(|_| vec![0.0; 2 * n]);
        let e0 = total_energy(&chain, &x);
        let kinetic0 = 0.5 * quad(&chain.inertia(&q).unwrap(), &qd);
        let steps = 200;
        let dt = 1e-3;
        let mut max_drift = 0.0f64;
        let mut max_kinetic = kinetic0;
        for _ in 0..steps {
            rk4(&chain, &mut ws, &mut x, dt, &mut k);
            let e = total_energy(&chain, &x);
            max_drift = max_drift.max((e - e0).abs());
            max_kinetic = max_kinetic.max(e - chain.potential_energy(&x[..n]).unwrap());
        }
        // Integrator accuracy: RK4 at dt = 1e-3 over 0.2 s; the local error
        // grows with the fastest time scale, bounded here through the peak
        // kinetic energy. `energy_check_detects_a_wrong_coriolis_term` shows
        // that a wrong V breaks this check.
        prop_assert!(max_drift <= 1e-7 * (1.0 + max_kinetic), "drift {} (kinetic {})", max_drift, max_kinetic);
    }
}

#[test]
fn energy_check_detects_a_wrong_coriolis_term() {
    // The same integration with V replaced by 2V must break conservation.
    struct Doubled(SerialChain);
    impl Model for Doubled {
        type Workspace = robot_dynamics::ChainWorkspace;
        fn dof(&self) -> usize {
            self.0.dof()
        }
        fn workspace(&self) -> Self::Workspace {
            self.0.workspace()
        }
    }
    impl Inertia for Doubled {
        fn inertia_into(
            &self,
            ws: &mut Self::Workspace,
            q: &[f64],
            m: &mut DMatrix<f64>,
        ) -> Result<(), DynamicsError> {
            self.0.inertia_into(ws, q, m)
        }
    }
    impl Coriolis for Doubled {
        fn coriolis_into(
            &self,
            ws: &mut Self::Workspace,
            q: &[f64],
            qd: &[f64],
            v: &mut DMatrix<f64>,
        ) -> Result<(), DynamicsError> {
            self.0.coriolis_into(ws, q, qd, v)?;
            *v *= 2.0;
            Ok(())
        }
    }
    impl Gravity for Doubled {
        fn gravity_into(
            &self,
            ws: &mut Self::Workspace,
            q: &[f64],
            g: &mut [f64],
        ) -> Result<(), DynamicsError> {
            self.0.gravity_into(ws, q, g)
        }
    }
    let chain = SerialChain::paper_arm();
    let bad = Doubled(chain.clone());
    let mut ws = DynamicsWorkspace::new(&bad);
    let mut x = [0.3, 0.5, 1.0, -1.0];
    let e0 = total_energy(&chain, &x);
    for _ in 0..500 {
        let mut a = [0.0; 2];
        forward_dynamics_into(
            &bad,
            &NoFriction,
            &mut ws,
            &x[..2],
            &x[2..],
            &[0.0, 0.0],
            None,
            &mut a,
        )
        .unwrap();
        let dt = 1e-3;
        for i in 0..2 {
            x[i] += dt * x[i + 2];
            x[i + 2] += dt * a[i];
        }
    }
    assert!((total_energy(&chain, &x) - e0).abs() > 1e-2);
}

fn simple_spec() -> ChainSpec {
    serde_json::from_str(r#"{
        "joints": [
            {"kind": "revolute", "axis": [0, 0, 1]},
            {"kind": "prismatic", "origin": {"xyz": [0.5, 0, 0], "rpy": [0.1, 0.2, 0.3]}, "axis": [1, 0, 0]}
        ],
        "links": [
            {"mass": 1.0, "com": [0.25, 0, 0], "inertia": [[0.01, 0, 0], [0, 0.02, 0], [0, 0, 0.02]]},
            {"mass": 0.5}
        ]
    }"#).unwrap()
}

#[test]
fn spec_round_trips_and_denies_unknown_fields() {
    let spec = simple_spec();
    assert!(
        spec.gravity
            .iter()
            .zip([0.0, 0.0, -9.81])
            .all(|(a, b)| (a - b).abs() < 1e-15)
    );
    let chain: SerialChain = serde_json::from_value(serde_json::to_value(&spec).unwrap()).unwrap();
    assert_eq!(chain.spec(), &spec);
    let json = serde_json::to_string(&chain).unwrap();
    let back: SerialChain = serde_json::from_str(&json).unwrap();
    assert_eq!(back.spec(), &spec);
    assert!(
        serde_json::from_str::<ChainSpec>(r#"{"joints": [], "links": [], "colour": 1}"#).is_err()
    );
    assert!(serde_json::from_str::<ChainSpec>(
        r#"{"joints": [{"kind": "revolute", "axis": [0,0,1], "limit": 1}], "links": [{"mass": 1}]}"#
    ).is_err());
    assert!(
        serde_json::from_str::<ChainSpec>(
            r#"{"joints": [{"kind": "helical", "axis": [0,0,1]}], "links": [{"mass": 1}]}"#
        )
        .is_err()
    );
    // Deserialising a chain validates it.
    let e = serde_json::from_str::<SerialChain>(
        r#"{"joints": [{"kind": "revolute", "axis": [0,0,1]}], "links": [{"mass": -1}]}"#,
    )
    .unwrap_err();
    assert!(e.to_string().contains("links[0].mass"), "{e}");
}

fn name_of(r: Result<SerialChain, DynamicsError>) -> String {
    match r {
        Err(DynamicsError::InvalidParameter { name, .. }) => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn construction_rejects_bad_parameters_by_name() {
    let base = simple_spec();
    let mut s = base.clone();
    s.links[1].mass = 0.0;
    assert_eq!(name_of(SerialChain::new(s)), "links[1].mass");
    let mut s = base.clone();
    s.links[0].mass = f64::NAN;
    assert_eq!(name_of(SerialChain::new(s)), "links[0].mass");
    let mut s = base.clone();
    s.joints[1].axis = [0.0; 3];
    assert_eq!(name_of(SerialChain::new(s)), "joints[1].axis");
    let mut s = base.clone();
    s.joints[0].axis = [0.0, f64::INFINITY, 0.0];
    assert_eq!(name_of(SerialChain::new(s)), "joints[0].axis[1]");
    let mut s = base.clone();
    s.links[0].inertia[0][1] = 0.001; // not symmetric
    assert_eq!(name_of(SerialChain::new(s)), "links[0].inertia");
    let mut s = base.clone();
    s.links[0].inertia = [[-0.01, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]]; // negative moment
    assert_eq!(name_of(SerialChain::new(s)), "links[0].inertia");
    let mut s = base.clone();
    s.links[0].inertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.05]]; // triangle inequality
    assert_eq!(name_of(SerialChain::new(s)), "links[0].inertia");
    let mut s = base.clone();
    s.links[1].com = [0.0, f64::NAN, 0.0];
    assert_eq!(name_of(SerialChain::new(s)), "links[1].com[1]");
    let mut s = base.clone();
    s.joints[1].origin.rpy[2] = f64::NAN;
    assert_eq!(name_of(SerialChain::new(s)), "joints[1].origin.rpy[2]");
    let mut s = base.clone();
    s.gravity[0] = f64::INFINITY;
    assert_eq!(name_of(SerialChain::new(s)), "gravity[0]");
    let mut s = base.clone();
    s.links.pop();
    assert!(matches!(
        SerialChain::new(s),
        Err(DynamicsError::DimensionMismatch {
            what: "links",
            expected: 2,
            got: 1
        })
    ));
    let s = ChainSpec {
        joints: vec![],
        links: vec![],
        gravity: [0.0; 3],
    };
    assert_eq!(name_of(SerialChain::new(s)), "joints");
    // An edited (invalid) closed-form arm is rejected too.
    let mut arm = TwoLinkArm::paper();
    arm.m2 = -1.0;
    assert_eq!(name_of(SerialChain::from_two_link_arm(&arm)), "m2");
    // The valid spec itself is accepted.
    SerialChain::new(base).unwrap();
}

#[test]
fn evaluation_rejects_bad_input() {
    let chain = SerialChain::new(simple_spec()).unwrap();
    let mut ws = chain.workspace();
    let mut m = DMatrix::zeros(2, 2);
    assert!(matches!(
        chain.inertia_into(&mut ws, &[0.0, f64::NAN], &mut m),
        Err(DynamicsError::NonFinite {
            what: "q",
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        chain.coriolis(&[0.0, 0.0], &[f64::INFINITY, 0.0]),
        Err(DynamicsError::NonFinite {
            what: "qd",
            index: 0,
            ..
        })
    ));
    assert!(matches!(
        chain.gravity(&[0.0, 0.0, 0.0]),
        Err(DynamicsError::DimensionMismatch {
            what: "q",
            expected: 2,
            got: 3
        })
    ));
    let mut small = DMatrix::zeros(1, 1);
    assert!(
        chain
            .inertia_into(&mut ws, &[0.0, 0.0], &mut small)
            .is_err()
    );
    // A workspace of another chain is rejected, not indexed out of bounds.
    let other = SerialChain::paper_arm();
    let three = {
        let mut s = simple_spec();
        s.joints.push(s.joints[0]);
        s.links.push(s.links[0]);
        SerialChain::new(s).unwrap()
    };
    let mut ws3 = three.workspace();
    assert!(matches!(
        other.inertia_into(&mut ws3, &[0.0, 0.0], &mut m),
        Err(DynamicsError::DimensionMismatch {
            what: "workspace",
            ..
        })
    ));
}

/// A long chain (`FAER_MIN_DOF` joints or more), where the default backend is faer.
#[cfg(feature = "faer")]
fn long_chain(n: usize) -> SerialChain {
    let joints = (0..n)
        .map(|k| JointSpec {
            kind: if k % 5 == 4 {
                JointKind::Prismatic
            } else {
                JointKind::Revolute
            },
            origin: Origin {
                xyz: [0.05, 0.01 * (k % 3) as f64, 0.1],
                rpy: [0.3 * (k as f64).sin(), 0.2, -0.1 * k as f64],
            },
            axis: [(k as f64).cos(), (1.7 * k as f64).sin(), 1.0],
        })
        .collect();
    let links = (0..n)
        .map(|k| LinkSpec {
            mass: 1.0 + 0.1 * k as f64,
            com: [0.02, 0.0, 0.05],
            inertia: [[0.01, 0.001, 0.0], [0.001, 0.012, 0.0], [0.0, 0.0, 0.008]],
        })
        .collect();
    SerialChain::new(ChainSpec {
        joints,
        links,
        gravity: [0.0, 0.0, -9.81],
    })
    .unwrap()
}

#[cfg(feature = "faer")]
#[test]
fn long_chain_uses_faer_and_agrees_with_nalgebra() {
    let n = robot_dynamics::FAER_MIN_DOF + 4;
    let chain = long_chain(n);
    let q: Vec<f64> = (0..n).map(|i| (0.7 * i as f64).sin()).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.3 * (1.3 * i as f64).cos()).collect();
    let tau: Vec<f64> = (0..n).map(|i| (0.4 * i as f64).cos()).collect();
    let mut ws = DynamicsWorkspace::new(&chain);
    assert_eq!(ws.backend(), robot_dynamics::CholeskyBackend::Faer);
    let mut ws_na =
        DynamicsWorkspace::with_backend(&chain, robot_dynamics::CholeskyBackend::Nalgebra);
    let (mut a, mut b, mut back) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    forward_dynamics_into(&chain, &NoFriction, &mut ws, &q, &qd, &tau, None, &mut a).unwrap();
    forward_dynamics_into(&chain, &NoFriction, &mut ws_na, &q, &qd, &tau, None, &mut b).unwrap();
    let amax = a.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for i in 0..n {
        assert!(
            (a[i] - b[i]).abs() <= 1e-8 * amax,
            "joint {i}: {} vs {}",
            a[i],
            b[i]
        );
    }
    inverse_dynamics_into(&chain, &NoFriction, &mut ws, &q, &qd, &a, &mut back).unwrap();
    for i in 0..n {
        assert!((back[i] - tau[i]).abs() <= 1e-8 * (1.0 + amax), "joint {i}");
    }
}

/// A point mass at the tip of either link of the paper's arm (its point masses
/// sit there) is the closed-form arm with that mass added to `m1` or `m2`.
#[test]
fn point_mass_at_a_link_tip_matches_the_heavier_closed_form_arm() {
    let arm = TwoLinkArm::new(0.9, 0.7, 1.3, 0.6, 9.81).unwrap();
    let chain = SerialChain::from_two_link_arm(&arm).unwrap();
    for (link, at, heavier) in [
        (
            1,
            [arm.l2, 0.0, 0.0],
            TwoLinkArm {
                m2: arm.m2 + 0.4,
                ..arm
            },
        ),
        (
            0,
            [arm.l1, 0.0, 0.0],
            TwoLinkArm {
                m1: arm.m1 + 0.4,
                ..arm
            },
        ),
    ] {
        let loaded = chain.with_point_mass(link, 0.4, at).unwrap();
        let mut ws = loaded.workspace();
        let (mut m, mut v, mut g) = (DMatrix::zeros(2, 2), DMatrix::zeros(2, 2), [0.0; 2]);
        for k in 0..20 {
            let t = f64::from(k);
            let q = [(1.3 * t).sin() * 3.0, (0.7 * t + 1.0).cos() * 3.0];
            let qd = [(0.3 * t).cos() * 4.0, (1.1 * t).sin() * 4.0];
            loaded.inertia_into(&mut ws, &q, &mut m).unwrap();
            loaded.coriolis_into(&mut ws, &q, &qd, &mut v).unwrap();
            loaded.gravity_into(&mut ws, &q, &mut g).unwrap();
            assert!(
                (&m - heavier.inertia(&q).unwrap()).amax() < 1e-12,
                "link {link}"
            );
            assert!((&v - heavier.coriolis(&q, &qd).unwrap()).amax() < 1e-12);
            let gc = heavier.gravity(&q).unwrap();
            assert!((g[0] - gc[0]).abs() < 1e-12 && (g[1] - gc[1]).abs() < 1e-12);
        }
    }
}

/// Off the tip, the composite body holds the payload's first and second
/// moments: on link 2 at `r`, `G₂ = (m₂ l₂ + m_p r) g cos(q₁ + q₂)` and
/// `M₂₂ = m₂ l₂² + m_p r²` (both point masses on link 2's `x` axis).
#[test]
fn point_mass_off_the_tip_adds_its_moments() {
    let arm = TwoLinkArm::paper();
    let (mp, r) = (0.7, 0.3 * arm.l2);
    let loaded = SerialChain::from_two_link_arm(&arm)
        .unwrap()
        .with_point_mass(1, mp, [r, 0.0, 0.0])
        .unwrap();
    let spec = &loaded.spec().links[1];
    assert!((spec.mass - (arm.m2 + mp)).abs() < 1e-15);
    for q in [[0.3, -0.4], [1.2, 2.0], [-2.5, 0.1]] {
        let g = loaded.gravity(&q).unwrap();
        let want = (arm.m2 * arm.l2 + mp * r) * arm.g * (q[0] + q[1]).cos();
        assert!((g[1] - want).abs() < 1e-12, "{} vs {want}", g[1]);
        let m = loaded.inertia(&q).unwrap();
        let want = arm.m2 * arm.l2 * arm.l2 + mp * r * r;
        assert!((m[(1, 1)] - want).abs() < 1e-12, "{} vs {want}", m[(1, 1)]);
    }
}

#[test]
fn point_mass_of_zero_is_the_same_chain_and_bad_ones_are_named() {
    let chain = SerialChain::paper_arm();
    assert_eq!(
        chain.with_point_mass(1, 0.0, [0.2, 0.0, 0.0]).unwrap(),
        chain
    );
    let name = |r: Result<SerialChain, DynamicsError>| match r {
        Err(DynamicsError::InvalidParameter { name, .. }) => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    };
    assert_eq!(name(chain.with_point_mass(2, 1.0, [0.0; 3])), "link");
    assert_eq!(name(chain.with_point_mass(0, -1.0, [0.0; 3])), "mass");
    assert_eq!(name(chain.with_point_mass(0, f64::NAN, [0.0; 3])), "mass");
    assert_eq!(
        name(chain.with_point_mass(0, 1.0, [0.0, f64::INFINITY, 0.0])),
        "at[1]"
    );
}
