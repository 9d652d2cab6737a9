//! The closed-form two-link arm against independent references, the paper's
//! errata, friction models, forward/inverse dynamics and bad input.

// Exact comparisons are intended here: exact zeros, sgn outputs and untouched buffers.
#![allow(clippy::float_cmp)]

use approx::assert_relative_eq;
use nalgebra::DMatrix;
use robot_dynamics::{
    Coriolis, CoulombFriction, DynamicsError, DynamicsWorkspace, Friction, FrictionModel,
    FrictionSum, Gravity, Inertia, InertiaDerivative, Model, NoFriction, SmoothCoulomb, TwoLinkArm,
    ViscousFriction, check_positive_definite, check_symmetric, forward_dynamics,
    forward_dynamics_into, inverse_dynamics, skew_residual, skew_residual_at, symmetry_residual,
};

/// Positions of the two point masses (independent forward kinematics).
fn positions(a: &TwoLinkArm, q: &[f64]) -> [[f64; 2]; 2] {
    let p1 = [a.l1 * q[0].cos(), a.l1 * q[0].sin()];
    let p2 = [
        p1[0] + a.l2 * (q[0] + q[1]).cos(),
        p1[1] + a.l2 * (q[0] + q[1]).sin(),
    ];
    [p1, p2]
}

/// Kinetic energy from point-mass velocities by central differences of positions.
fn kinetic_fd(a: &TwoLinkArm, q: &[f64], qd: &[f64]) -> f64 {
    let h = 1e-6;
    let qp = [q[0] + h * qd[0], q[1] + h * qd[1]];
    let qm = [q[0] - h * qd[0], q[1] - h * qd[1]];
    let (pp, pm) = (positions(a, &qp), positions(a, &qm));
    let mut t = 0.0;
    for (k, m) in [a.m1, a.m2].into_iter().enumerate() {
        let vx = (pp[k][0] - pm[k][0]) / (2.0 * h);
        let vy = (pp[k][1] - pm[k][1]) / (2.0 * h);
        t += 0.5 * m * (vx * vx + vy * vy);
    }
    t
}

fn potential(a: &TwoLinkArm, q: &[f64]) -> f64 {
    let p = positions(a, q);
    a.g * (a.m1 * p[0][1] + a.m2 * p[1][1])
}

fn quad(m: &DMatrix<f64>, x: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..x.len() {
        for j in 0..x.len() {
            s += x[i] * m[(i, j)] * x[j];
        }
    }
    s
}

const STATES: [([f64; 2], [f64; 2]); 4] = [
    ([0.3, 0.7], [1.1, -0.4]),
    ([-1.2, 2.5], [-0.3, 2.0]),
    ([0.0, 0.0], [0.5, 0.5]),
    ([2.9, -3.0], [3.0, -1.7]),
];

/// A non-paper arm, so that `l2 ≠ 1` exposes the `M22` typo.
fn odd_arm() -> TwoLinkArm {
    TwoLinkArm::new(0.9, 0.7, 1.3, 0.6, 9.81).unwrap()
}

/// The equations as printed in the paper, Eq. (29), typos included.
struct PrintedArm(TwoLinkArm);

impl Model for PrintedArm {
    type Workspace = ();
    fn dof(&self) -> usize {
        2
    }
    fn workspace(&self) {}
}
impl Inertia for PrintedArm {
    fn inertia_into(
        &self,
        ws: &mut (),
        q: &[f64],
        m: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        self.0.inertia_into(ws, q, m)?;
        m[(1, 1)] = self.0.l2 * self.0.m2; // printed: l2 m2
        Ok(())
    }
}
impl InertiaDerivative for PrintedArm {
    fn inertia_derivative_into(
        &self,
        ws: &mut (),
        q: &[f64],
        qd: &[f64],
        mdot: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        // M22 is constant either way, so Ṁ is the same.
        self.0.inertia_derivative_into(ws, q, qd, mdot)
    }
}
impl Coriolis for PrintedArm {
    fn coriolis_into(
        &self,
        ws: &mut (),
        q: &[f64],
        qd: &[f64],
        v: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        self.0.coriolis_into(ws, q, qd, v)?;
        let a = &self.0;
        v[(1, 0)] = a.m2 * a.l1 * a.l2 * q[1].sin(); // printed: no q̇1
        Ok(())
    }
}
impl Gravity for PrintedArm {
    fn gravity_into(&self, ws: &mut (), q: &[f64], g: &mut [f64]) -> Result<(), DynamicsError> {
        self.0.gravity_into(ws, q, g)?;
        let a = &self.0;
        g[0] = (a.m1 + a.m2) * a.l1 * a.g * q[0].cos() + a.l2 * a.m2 * (q[0] + q[1]).cos(); // printed: no g
        Ok(())
    }
}

#[test]
fn inertia_matches_kinetic_energy_of_point_masses() {
    for arm in [TwoLinkArm::paper(), odd_arm()] {
        for (q, qd) in STATES {
            let m = arm.inertia(&q).unwrap();
            let t = 0.5 * quad(&m, &qd);
            assert_relative_eq!(
                t,
                kinetic_fd(&arm, &q, &qd),
                max_relative = 1e-8,
                epsilon = 1e-9
            );
        }
    }
}

#[test]
fn printed_m22_fails_kinetic_energy_check() {
    let printed = PrintedArm(odd_arm());
    let (q, qd) = ([0.3, 0.7], [0.0, 1.0]); // q̇1 = 0 isolates M22
    let t = 0.5 * quad(&printed.inertia(&q).unwrap(), &qd);
    let t_ref = kinetic_fd(&printed.0, &q, &qd);
    assert!(
        (t - t_ref).abs() > 0.05 * t_ref,
        "printed M22 passed: {t} vs {t_ref}"
    );
}

#[test]
fn gravity_is_gradient_of_potential() {
    let h = 1e-6;
    for arm in [TwoLinkArm::paper(), odd_arm()] {
        for (q, _) in STATES {
            let g = arm.gravity(&q).unwrap();
            for i in 0..2 {
                let mut qp = q;
                let mut qm = q;
                qp[i] += h;
                qm[i] -= h;
                let fd = (potential(&arm, &qp) - potential(&arm, &qm)) / (2.0 * h);
                assert_relative_eq!(g[i], fd, epsilon = 1e-7);
            }
        }
    }
}

#[test]
fn printed_g1_fails_gradient_check() {
    let printed = PrintedArm(TwoLinkArm::paper());
    let q = [0.3, 0.7];
    let g = printed.gravity(&q).unwrap();
    let h = 1e-6;
    let fd = (potential(&printed.0, &[q[0] + h, q[1]]) - potential(&printed.0, &[q[0] - h, q[1]]))
        / (2.0 * h);
    assert!(
        (g[0] - fd).abs() > 1.0,
        "printed G1 passed: {} vs {fd}",
        g[0]
    );
}

#[test]
fn inertia_derivative_matches_central_difference() {
    let h = 1e-6;
    for arm in [TwoLinkArm::paper(), odd_arm()] {
        for (q, qd) in STATES {
            let mdot = arm.inertia_derivative(&q, &qd).unwrap();
            let qp = [q[0] + h * qd[0], q[1] + h * qd[1]];
            let qm = [q[0] - h * qd[0], q[1] - h * qd[1]];
            let fd = (arm.inertia(&qp).unwrap() - arm.inertia(&qm).unwrap()) / (2.0 * h);
            assert!((mdot - fd).amax() < 1e-7);
        }
    }
}

/// Skew-symmetry tolerance: machine epsilon times the size of the terms,
/// `m2 l1 l2 |q̇|` (the scale of `V`).
fn skew_tol(a: &TwoLinkArm, qd: &[f64]) -> f64 {
    let speed = qd.iter().map(|v| v.abs()).fold(0.0, f64::max);
    16.0 * f64::EPSILON * (a.m1 + a.m2) * a.l1.max(a.l2).powi(2) * speed.max(1.0)
}

#[test]
fn corrected_v_passes_skew_check_printed_v_fails() {
    for arm in [TwoLinkArm::paper(), odd_arm()] {
        let printed = PrintedArm(arm);
        for (q, qd) in STATES {
            let tol = skew_tol(&arm, &qd);
            let good = skew_residual_at(&arm, &q, &qd).unwrap();
            assert!(good <= tol, "corrected V: residual {good} > {tol}");
            let bad = skew_residual_at(&printed, &q, &qd).unwrap();
            // The printed V21 lacks q̇1: the residual is 2 m2 l1 l2 |sin q2 (1 − q̇1)|.
            let expected = 2.0 * arm.m2 * arm.l1 * arm.l2 * (q[1].sin() * (1.0 - qd[0])).abs();
            assert_relative_eq!(bad, expected, max_relative = 1e-12);
            if expected > 1e-3 {
                assert!(bad > 1e3 * tol, "printed V passed the skew check: {bad}");
            }
        }
    }
}

#[test]
fn coriolis_torque_matches_lagrange_equations() {
    // V q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, the latter by central differences of M.
    let h = 1e-6;
    for arm in [TwoLinkArm::paper(), odd_arm()] {
        for (q, qd) in STATES {
            let v = arm.coriolis(&q, &qd).unwrap();
            let mdot = arm.inertia_derivative(&q, &qd).unwrap();
            for k in 0..2 {
                let mut qp = q;
                let mut qm = q;
                qp[k] += h;
                qm[k] -= h;
                let dk = (quad(&arm.inertia(&qp).unwrap(), &qd)
                    - quad(&arm.inertia(&qm).unwrap(), &qd))
                    / (2.0 * h);
                let lagrange = (mdot[(k, 0)] * qd[0] + mdot[(k, 1)] * qd[1]) - 0.5 * dk;
                let vqd = v[(k, 0)] * qd[0] + v[(k, 1)] * qd[1];
                assert_relative_eq!(vqd, lagrange, epsilon = 1e-7);
            }
        }
    }
}

#[test]
fn symmetry_and_positive_definiteness_checks_can_fail() {
    let arm = TwoLinkArm::paper();
    let m = arm.inertia(&[0.4, 1.0]).unwrap();
    assert_eq!(symmetry_residual(&m), 0.0);
    assert!(check_symmetric("M", &m, 0.0).is_ok());
    assert!(check_positive_definite("M", &m).is_ok());
    let mut bad = m.clone();
    bad[(0, 1)] += 1e-3;
    assert_relative_eq!(symmetry_residual(&bad), 1e-3, max_relative = 1e-9);
    assert!(matches!(
        check_symmetric("M", &bad, 1e-6),
        Err(DynamicsError::NotSymmetric { .. })
    ));
    let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1e-9]);
    assert!(matches!(
        check_positive_definite("M", &indefinite),
        Err(DynamicsError::NotPositiveDefinite { .. })
    ));
    let nan = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, f64::NAN]);
    assert!(check_positive_definite("M", &nan).is_err());
    assert!(symmetry_residual(&DMatrix::from_row_slice(2, 2, &[1.0, f64::NAN, 0.0, 1.0])).is_nan());
    // skew_residual of a non-skew pair.
    let z = DMatrix::zeros(2, 2);
    assert_eq!(skew_residual(&z, &z), 0.0);
    assert_eq!(skew_residual(&z, &DMatrix::identity(2, 2)), 4.0);
}

#[test]
fn inverse_of_forward_dynamics_round_trips() {
    let friction = FrictionSum(
        CoulombFriction::paper(),
        ViscousFriction::new(vec![0.3, 0.1]).unwrap(),
    );
    for arm in [TwoLinkArm::paper(), odd_arm()] {
        let mut ws = DynamicsWorkspace::new(&arm);
        for (q, qd) in STATES {
            let tau = [3.0 * q[0].sin() + 1.0, -2.0 + qd[1]];
            let mut qdd = [0.0; 2];
            forward_dynamics_into(&arm, &friction, &mut ws, &q, &qd, &tau, None, &mut qdd).unwrap();
            let back = inverse_dynamics(&arm, &friction, &q, &qd, &qdd).unwrap();
            assert_relative_eq!(back[0], tau[0], epsilon = 1e-11);
            assert_relative_eq!(back[1], tau[1], epsilon = 1e-11);
            // The disturbance enters with a minus sign: τ_d ≡ τ gives q̈ of the unforced arm.
            let free = forward_dynamics(&arm, &friction, &q, &qd, &[0.0, 0.0], None).unwrap();
            let dist = forward_dynamics(&arm, &friction, &q, &qd, &tau, Some(&tau)).unwrap();
            assert_relative_eq!(free[0], dist[0], epsilon = 1e-12);
            assert_relative_eq!(free[1], dist[1], epsilon = 1e-12);
        }
    }
}

fn energy(arm: &TwoLinkArm, x: &[f64; 4]) -> f64 {
    let m = arm.inertia(&x[..2]).unwrap();
    0.5 * quad(&m, &x[2..]) + potential(arm, &x[..2])
}

fn rk4_step(arm: &TwoLinkArm, ws: &mut DynamicsWorkspace<()>, x: &mut [f64; 4], dt: f64) {
    let f = |ws: &mut DynamicsWorkspace<()>, x: &[f64; 4]| {
        let mut a = [0.0; 2];
        forward_dynamics_into(
            arm,
            &NoFriction,
            ws,
            &x[..2],
            &x[2..],
            &[0.0, 0.0],
            None,
            &mut a,
        )
        .unwrap();
        [x[2], x[3], a[0], a[1]]
    };
    let add =
        |x: &[f64; 4], k: &[f64; 4], s: f64| std::array::from_fn::<f64, 4, _>(|i| x[i] + s * k[i]);
    let k1 = f(ws, x);
    let k2 = f(ws, &add(x, &k1, dt / 2.0));
    let k3 = f(ws, &add(x, &k2, dt / 2.0));
    let k4 = f(ws, &add(x, &k3, dt));
    for i in 0..4 {
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

#[test]
fn unforced_frictionless_arm_conserves_energy() {
    let arm = odd_arm();
    let mut ws = DynamicsWorkspace::new(&arm);
    let mut x = [0.4, -0.9, 1.5, -2.0];
    let e0 = energy(&arm, &x);
    let scale = (arm.m1 + arm.m2) * arm.g * (arm.l1 + arm.l2);
    for _ in 0..2000 {
        rk4_step(&arm, &mut ws, &mut x, 1e-3);
    }
    // RK4 with h = 1e-3 over 2 s: O(h⁴) drift, far below 1e-8 of the energy scale.
    let drift = (energy(&arm, &x) - e0).abs();
    assert!(drift < 1e-8 * scale, "energy drift {drift}");
    // The check can fail: with the printed (wrong) V the same run drifts visibly.
    let printed = PrintedArm(arm);
    let mut ws2 = DynamicsWorkspace::new(&printed);
    let mut y = [0.4, -0.9, 1.5, -2.0];
    for _ in 0..2000 {
        let dt = 1e-3;
        let f = |ws: &mut DynamicsWorkspace<()>, x: &[f64; 4]| {
            let mut a = [0.0; 2];
            forward_dynamics_into(
                &printed,
                &NoFriction,
                ws,
                &x[..2],
                &x[2..],
                &[0.0, 0.0],
                None,
                &mut a,
            )
            .unwrap();
            [x[2], x[3], a[0], a[1]]
        };
        let k1 = f(&mut ws2, &y);
        let mid: [f64; 4] = std::array::from_fn(|i| y[i] + dt / 2.0 * k1[i]);
        let k2 = f(&mut ws2, &mid);
        for i in 0..4 {
            y[i] += dt * k2[i];
        }
    }
    assert!((energy(&arm, &y) - e0).abs() > 1e-3 * scale);
}

#[test]
fn power_balance_with_friction() {
    // d/dt(½ q̇ᵀMq̇ + U) = q̇ᵀ(τ − F), with the left side by central differences
    // of the energy along q(t) ± h (q̇, q̈).
    let arm = odd_arm();
    let friction = ViscousFriction::new(vec![0.7, 0.2]).unwrap();
    for (q, qd) in STATES {
        let tau = [1.5, -0.5];
        let qdd = forward_dynamics(&arm, &friction, &q, &qd, &tau, None).unwrap();
        let h = 1e-5;
        let x = |s: f64| {
            [
                q[0] + s * qd[0] + 0.5 * s * s * qdd[0],
                q[1] + s * qd[1] + 0.5 * s * s * qdd[1],
                qd[0] + s * qdd[0],
                qd[1] + s * qdd[1],
            ]
        };
        let de = (energy(&arm, &x(h)) - energy(&arm, &x(-h))) / (2.0 * h);
        let f = friction.friction(&qd).unwrap();
        let p = qd[0] * (tau[0] - f[0]) + qd[1] * (tau[1] - f[1]);
        assert_relative_eq!(de, p, epsilon = 1e-5, max_relative = 1e-6);
    }
}

#[test]
fn friction_models() {
    let c = CoulombFriction::new(vec![0.02, 0.5]).unwrap();
    assert_eq!(c.friction(&[-3.0, 0.0]).unwrap(), vec![-0.02, 0.0]);
    assert_eq!(c.friction(&[1e-300, -0.0]).unwrap(), vec![0.02, 0.0]);
    let s = SmoothCoulomb::new(vec![0.02, 0.5], 1e-2).unwrap();
    let fs = s.friction(&[1.0, -0.005]).unwrap();
    assert_relative_eq!(fs[0], 0.02 * 100f64.tanh(), max_relative = 1e-15);
    assert_relative_eq!(fs[1], -0.5 * 0.5f64.tanh(), max_relative = 1e-15);
    let v = ViscousFriction::new(vec![1.0, 2.0]).unwrap();
    let sum = FrictionSum(FrictionSum(c.clone(), v.clone()), s.clone());
    let qd = [0.3, -0.2];
    let total = sum.friction(&qd).unwrap();
    for i in 0..2 {
        let parts =
            c.friction(&qd).unwrap()[i] + v.friction(&qd).unwrap()[i] + s.friction(&qd).unwrap()[i];
        assert_relative_eq!(total[i], parts, max_relative = 1e-15);
    }
    let model = FrictionModel::Sum(vec![
        FrictionModel::Coulomb(c),
        FrictionModel::Viscous(v),
        FrictionModel::SmoothCoulomb(s),
    ]);
    let via_enum = model.friction(&qd).unwrap();
    assert_eq!(via_enum, total);
    // Round trip through JSON.
    let json = serde_json::to_string(&model).unwrap();
    let back: FrictionModel = serde_json::from_str(&json).unwrap();
    assert_eq!(back, model);
}

#[test]
fn friction_rejects_bad_parameters_and_input() {
    assert!(matches!(
        CoulombFriction::new(vec![0.1, -0.2]),
        Err(DynamicsError::InvalidParameter { ref name, .. }) if name == "c[1]"
    ));
    assert!(CoulombFriction::new(vec![]).is_err());
    assert!(matches!(
        ViscousFriction::new(vec![f64::NAN]),
        Err(DynamicsError::InvalidParameter { ref name, .. }) if name == "b[0]"
    ));
    assert!(matches!(
        SmoothCoulomb::new(vec![0.1], 0.0),
        Err(DynamicsError::InvalidParameter { ref name, .. }) if name == "epsilon"
    ));
    // Deserialisation validates and denies unknown fields.
    assert!(serde_json::from_str::<CoulombFriction>(r#"{"c": [0.1, -1.0]}"#).is_err());
    assert!(serde_json::from_str::<CoulombFriction>(r#"{"c": [0.1], "d": 1}"#).is_err());
    assert!(serde_json::from_str::<SmoothCoulomb>(r#"{"c": [0.1], "epsilon": -1}"#).is_err());
    assert!(serde_json::from_str::<FrictionModel>(r#"{"viscous": {"b": [1.0]}, "x": 1}"#).is_err());
    let ok: SmoothCoulomb = serde_json::from_str(r#"{"c": [0.1], "epsilon": 0.01}"#).unwrap();
    assert_relative_eq!(ok.epsilon(), 0.01);
    let c = CoulombFriction::paper();
    assert!(matches!(
        c.friction(&[0.0, f64::NAN]),
        Err(DynamicsError::NonFinite {
            what: "qd",
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        c.friction(&[0.0, 1.0, 2.0]),
        Err(DynamicsError::DimensionMismatch {
            what: "qd",
            expected: 2,
            got: 3
        })
    ));
    let mut short = [0.0; 1];
    assert!(c.friction_into(&[0.0, 1.0], &mut short).is_err());
}

#[test]
fn dynamics_reject_bad_input_without_nan() {
    let arm = TwoLinkArm::paper();
    let mut ws = DynamicsWorkspace::new(&arm);
    let mut qdd = [7.0; 2];
    let ok = [0.1, 0.2];
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let b = [0.0, bad];
        for (which, args) in [
            ("q", (b, ok, ok)),
            ("qd", (ok, b, ok)),
            ("tau", (ok, ok, b)),
        ] {
            let r = forward_dynamics_into(
                &arm,
                &NoFriction,
                &mut ws,
                &args.0,
                &args.1,
                &args.2,
                None,
                &mut qdd,
            );
            assert!(
                matches!(r, Err(DynamicsError::NonFinite { what, index: 1, .. }) if what == which),
                "{which}: {r:?}"
            );
        }
        let r = forward_dynamics_into(
            &arm,
            &NoFriction,
            &mut ws,
            &ok,
            &ok,
            &ok,
            Some(&b),
            &mut qdd,
        );
        assert!(matches!(
            r,
            Err(DynamicsError::NonFinite { what: "tau_d", .. })
        ));
        assert!(matches!(
            arm.inertia(&b),
            Err(DynamicsError::NonFinite { what: "q", .. })
        ));
        assert!(matches!(
            arm.coriolis(&ok, &b),
            Err(DynamicsError::NonFinite { what: "qd", .. })
        ));
        assert!(inverse_dynamics(&arm, &NoFriction, &ok, &ok, &b).is_err());
    }
    assert_eq!(qdd, [7.0; 2], "output written on error");
    assert!(matches!(
        forward_dynamics(&arm, &NoFriction, &[0.0], &ok, &ok, None),
        Err(DynamicsError::DimensionMismatch {
            what: "q",
            expected: 2,
            got: 1
        })
    ));
    let mut wrong = [0.0; 3];
    assert!(
        forward_dynamics_into(&arm, &NoFriction, &mut ws, &ok, &ok, &ok, None, &mut wrong).is_err()
    );
    // Friction sized for another robot.
    assert!(
        forward_dynamics(
            &arm,
            &CoulombFriction::uniform(3, 0.1).unwrap(),
            &ok,
            &ok,
            &ok,
            None
        )
        .is_err()
    );
    // Construction.
    for (args, name) in [
        ((0.0, 1.0, 1.0, 1.0, 9.8), "l1"),
        ((1.0, -1.0, 1.0, 1.0, 9.8), "l2"),
        ((1.0, 1.0, f64::NAN, 1.0, 9.8), "m1"),
        ((1.0, 1.0, 1.0, 0.0, 9.8), "m2"),
        ((1.0, 1.0, 1.0, 1.0, f64::INFINITY), "g"),
    ] {
        let r = TwoLinkArm::new(args.0, args.1, args.2, args.3, args.4);
        assert!(matches!(r, Err(DynamicsError::InvalidParameter { name: ref n, .. }) if n == name));
    }
}

/// A model whose inertia matrix is singular (rank one) or indefinite.
struct Degenerate(f64);
impl Model for Degenerate {
    type Workspace = ();
    fn dof(&self) -> usize {
        2
    }
    fn workspace(&self) {}
}
impl Inertia for Degenerate {
    fn inertia_into(
        &self,
        _: &mut (),
        _: &[f64],
        m: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        m.copy_from_slice(&[1.0, 1.0, 1.0, self.0]);
        Ok(())
    }
}
impl Coriolis for Degenerate {
    fn coriolis_into(
        &self,
        _: &mut (),
        _: &[f64],
        _: &[f64],
        v: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        v.fill(0.0);
        Ok(())
    }
}
impl Gravity for Degenerate {
    fn gravity_into(&self, _: &mut (), _: &[f64], g: &mut [f64]) -> Result<(), DynamicsError> {
        g.fill(0.0);
        Ok(())
    }
}

#[test]
fn singular_inertia_is_an_error() {
    let z = [0.0, 0.0];
    for (m22, backend) in [1.0, 1.0 + 1e-15, 0.5]
        .into_iter()
        .flat_map(|m| crate::backends().into_iter().map(move |b| (m, b)))
    {
        let model = Degenerate(m22);
        let mut ws = DynamicsWorkspace::with_backend(&model, backend);
        let mut qdd = [0.0; 2];
        let r = forward_dynamics_into(
            &model,
            &NoFriction,
            &mut ws,
            &z,
            &z,
            &[1.0, 0.0],
            None,
            &mut qdd,
        );
        assert_eq!(
            r,
            Err(DynamicsError::SingularInertia),
            "m22 = {m22}, {backend:?}"
        );
        // The workspace stays usable after the error.
        let good = Degenerate(2.0);
        forward_dynamics_into(
            &good,
            &NoFriction,
            &mut ws,
            &z,
            &z,
            &[1.0, 0.0],
            None,
            &mut qdd,
        )
        .unwrap();
        assert_relative_eq!(qdd[0], 2.0, max_relative = 1e-14);
        assert_relative_eq!(qdd[1], -1.0, max_relative = 1e-14);
    }
}

#[test]
fn overflow_is_a_non_finite_result_not_a_nan() {
    let arm = TwoLinkArm::paper();
    let mut ws = DynamicsWorkspace::new(&arm);
    let mut qdd = [0.0; 2];
    // Finite but huge velocities overflow V q̇.
    let r = forward_dynamics_into(
        &arm,
        &NoFriction,
        &mut ws,
        &[0.1, 0.7],
        &[1e200, 1e200],
        &[0.0, 0.0],
        None,
        &mut qdd,
    );
    assert_eq!(r, Err(DynamicsError::NonFiniteResult { what: "qdd" }));
    let mut tau = [0.0; 2];
    let r = robot_dynamics::inverse_dynamics_into(
        &arm,
        &NoFriction,
        &mut ws,
        &[0.1, 0.7],
        &[0.0, 0.0],
        &[1e308, 1e308],
        &mut tau,
    );
    assert_eq!(r, Err(DynamicsError::NonFiniteResult { what: "tau" }));
}

/// A friction model without its own `add_friction_into`: exercises the
/// provided implementation (stack buffer up to `STACK_DOF` joints, heap beyond).
struct Drag(f64);
impl Friction for Drag {
    fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        robot_dynamics::check_vector("qd", qd, f.len())?;
        for (fi, v) in f.iter_mut().zip(qd) {
            *fi = self.0 * v * v.abs();
        }
        Ok(())
    }
}

#[test]
fn sums_with_custom_models_use_the_provided_accumulation() {
    for n in [2, robot_dynamics::STACK_DOF, robot_dynamics::STACK_DOF + 3] {
        let qd: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
        let sum = FrictionSum(CoulombFriction::uniform(n, 0.1).unwrap(), Drag(0.5));
        let f = sum.friction(&qd).unwrap();
        for i in 0..n {
            let expected = 0.1 * qd[i].signum() + 0.5 * qd[i] * qd[i].abs();
            assert_relative_eq!(f[i], expected, max_relative = 1e-15);
        }
        // Wrong output length is rejected by the provided method.
        let mut short = vec![0.0; n - 1];
        assert!(Drag(0.5).add_friction_into(&qd, &mut short).is_err());
    }
}

#[test]
fn deserialised_arm_is_checked_by_validate() {
    // Deserialising does not validate (callers such as `sim` validate after
    // parsing to report the configuration key); `validate` names the parameter.
    let arm: TwoLinkArm =
        serde_json::from_str(r#"{"l1": 1.0, "l2": 1.0, "m1": 0.8, "m2": 2.3, "g": 9.8}"#).unwrap();
    assert_eq!(arm, TwoLinkArm::paper());
    assert!(arm.validate().is_ok());
    let bad: TwoLinkArm =
        serde_json::from_str(r#"{"l1": 1.0, "l2": 1.0, "m1": -0.8, "m2": 2.3, "g": 9.8}"#).unwrap();
    assert!(
        matches!(bad.validate(), Err(DynamicsError::InvalidParameter { ref name, .. }) if name == "m1")
    );
    assert!(
        serde_json::from_str::<TwoLinkArm>(
            r#"{"l1": 1, "l2": 1, "m1": 1, "m2": 1, "g": 9.8, "l3": 1}"#
        )
        .is_err()
    );
}
