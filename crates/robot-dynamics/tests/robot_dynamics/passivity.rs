//! The passivity-form term `f* = M q̈_r + V q̇_r + G + F`
//! (`passivity_into`) against inverse dynamics (bit for bit at `q̇_r = q̇`),
//! against the term-by-term formula its callers wrote before (bit for bit:
//! the order of operations is part of the contract), against Pinocchio's `M`,
//! `C`, `G`, and against a central-difference form of the Christoffel
//! identity that uses only `M(q)` and `U(q)`.

// Bit-for-bit comparisons are the point of this module.
#![allow(clippy::float_cmp)]

use nalgebra::DMatrix;
use robot_dynamics::{
    CoulombFriction, DynamicsError, DynamicsWorkspace, Friction, FrictionModel, FrictionSum, Model,
    NoFriction, PotentialEnergy, RigidBody, SerialChain, SmoothCoulomb, TwoLinkArm,
    ViscousFriction, inverse_dynamics_into, passivity, passivity_into,
};

use super::pinocchio::fixtures;

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// A deterministic state `(q, q̇, q̇_r, q̈_r)` number `k` for `n` joints.
fn state(n: usize, k: usize) -> [Vec<f64>; 4] {
    let s = k as f64;
    let f = |a: f64, b: f64, c: f64| -> Vec<f64> {
        (0..n)
            .map(|i| a * (b * i as f64 + c * s + 0.3).sin())
            .collect()
    };
    [
        f(2.5, 0.7, 1.3),
        f(1.8, 1.1, 0.4),
        f(1.5, 0.3, 2.1),
        f(4.0, 1.9, 0.8),
    ]
}

/// The term as callers wrote it before `passivity_into` existed: the model's
/// `M`, `V`, `G`, `F`, then `(G_i + F_i) + Σ_j (M_ij q̈_r,j + V_ij q̇_r,j)`.
fn term_by_term<R: RigidBody, F: Friction>(
    model: &R,
    friction: &F,
    [q, qd, qd_r, qdd_r]: &[Vec<f64>; 4],
) -> Vec<f64> {
    let n = model.dof();
    let mut ws = model.workspace();
    let (mut m, mut v) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let (mut g, mut fr) = (vec![0.0; n], vec![0.0; n]);
    model.inertia_into(&mut ws, q, &mut m).unwrap();
    model.coriolis_into(&mut ws, q, qd, &mut v).unwrap();
    model.gravity_into(&mut ws, q, &mut g).unwrap();
    friction.friction_into(qd, &mut fr).unwrap();
    let mut out = vec![0.0; n];
    for i in 0..n {
        let mut acc = g[i] + fr[i];
        for j in 0..n {
            acc += m[(i, j)] * qdd_r[j] + v[(i, j)] * qd_r[j];
        }
        out[i] = acc;
    }
    out
}

/// Checks one model and friction over a few states: bit for bit against
/// inverse dynamics (at `q̇_r = q̇`) and the allocating wrapper, and against
/// the term-by-term formula bit for bit for a model in dense form (`dense`)
/// and to round-off (`1e-12` relative) for one with a recursive passivity
/// pass ([`SerialChain`]).
fn check_bitwise<R: RigidBody, F: Friction>(model: &R, friction: &F) {
    check(model, friction, true);
}

fn check<R: RigidBody, F: Friction>(model: &R, friction: &F, dense: bool) {
    let n = model.dof();
    let mut ws = DynamicsWorkspace::new(model);
    let mut out = vec![0.0; n];
    let mut tau = vec![0.0; n];
    for k in 0..8 {
        let x = state(n, k);
        let [q, qd, qd_r, qdd_r] = &x;
        passivity_into(model, friction, &mut ws, q, qd, qd_r, qdd_r, &mut out).unwrap();
        let want = term_by_term(model, friction, &x);
        if dense {
            assert_eq!(bits(&out), bits(&want), "state {k}");
        } else {
            let scale = want.iter().fold(1.0, |a: f64, v| a.max(v.abs()));
            for i in 0..n {
                assert!(
                    (out[i] - want[i]).abs() <= 1e-12 * scale,
                    "state {k} joint {i}: {} vs {}",
                    out[i],
                    want[i]
                );
            }
        }
        assert_eq!(
            bits(&out),
            bits(&passivity(model, friction, q, qd, qd_r, qdd_r).unwrap())
        );
        assert_eq!(
            bits(ws.last_inertia().as_slice()),
            bits(model.inertia(q).unwrap().as_slice())
        );
        // q̇_r = q̇, q̈_r = q̈: inverse dynamics.
        passivity_into(model, friction, &mut ws, q, qd, qd, qdd_r, &mut out).unwrap();
        inverse_dynamics_into(model, friction, &mut ws, q, qd, qdd_r, &mut tau).unwrap();
        assert_eq!(bits(&out), bits(&tau), "state {k}");
    }
}

fn chains() -> Vec<(String, SerialChain)> {
    fixtures()
        .robots
        .into_iter()
        .map(|r| (r.name, SerialChain::new(r.spec).unwrap()))
        .collect()
}

#[test]
fn equals_inverse_dynamics_and_the_term_by_term_formula_bit_for_bit() {
    let odd = TwoLinkArm::new(0.9, 0.7, 1.3, 0.6, 9.81).unwrap();
    for arm in [TwoLinkArm::paper(), odd] {
        check_bitwise(&arm, &NoFriction);
        check_bitwise(&arm, &CoulombFriction::paper());
        check_bitwise(
            &arm,
            &FrictionSum(
                CoulombFriction::paper(),
                ViscousFriction::new(vec![0.3, 0.1]).unwrap(),
            ),
        );
        check(
            &SerialChain::from_two_link_arm(&arm).unwrap(),
            &CoulombFriction::paper(),
            false,
        );
    }
    for (_, chain) in chains() {
        let n = chain.dof();
        check(&chain, &NoFriction, false);
        check(
            &chain,
            &FrictionModel::Sum(vec![
                FrictionModel::Coulomb(CoulombFriction::uniform(n, 0.05).unwrap()),
                FrictionModel::SmoothCoulomb(SmoothCoulomb::new(vec![0.02; n], 1e-3).unwrap()),
            ]),
            false,
        );
    }
}

#[test]
fn matches_pinocchio_m_c_g() {
    for robot in fixtures().robots {
        let chain = SerialChain::new(robot.spec).unwrap();
        let n = chain.dof();
        let mut ws = DynamicsWorkspace::new(&chain);
        let mut out = vec![0.0; n];
        for (k, s) in robot.states.iter().enumerate() {
            let [_, _, qd_r, qdd_r] = state(n, k);
            passivity_into(
                &chain,
                &NoFriction,
                &mut ws,
                &s.q,
                &s.v,
                &qd_r,
                &qdd_r,
                &mut out,
            )
            .unwrap();
            let m_max = s.m.iter().flatten().fold(0.0, |a: f64, x| a.max(x.abs()));
            let l1 = |x: &[f64]| x.iter().map(|v| v.abs()).sum::<f64>();
            let g_max = s.g.iter().fold(0.0, |a: f64, x| a.max(x.abs()));
            // The tolerances of `chain_matches_pinocchio` for M, C and G,
            // carried through the products.
            let tol = 1e-12 * (1.0 + m_max) * (1.0 + l1(&s.v)) * (l1(&qd_r) + l1(&qdd_r))
                + 1e-11 * (1.0 + g_max);
            for i in 0..n {
                let mut expected = s.g[i];
                for j in 0..n {
                    expected += s.m[i][j] * qdd_r[j] + s.c[i][j] * qd_r[j];
                }
                assert!(
                    (out[i] - expected).abs() < tol,
                    "{} state {k} joint {i}: {} vs {expected}",
                    robot.name,
                    out[i]
                );
            }
        }
    }
}

/// `f*` with `V(q, q̇) y` from the Christoffel identity
/// `V y = ½ (Ṁ y + (∂M/∂q · y) q̇ − ∂(q̇ᵀ M y)/∂q)` and `G = ∂U/∂q`, every
/// derivative a central difference of `M(q)` or `U(q)`, plus `F(q̇)`.
fn by_central_differences<R: RigidBody + PotentialEnergy, F: Friction>(
    model: &R,
    friction: &F,
    [q, qd, qd_r, qdd_r]: &[Vec<f64>; 4],
) -> Vec<f64> {
    let n = model.dof();
    let h = 1e-6;
    let shifted =
        |d: &[f64], s: f64| -> Vec<f64> { q.iter().zip(d).map(|(a, b)| a + s * b).collect() };
    let dm = |d: &[f64]| {
        (model.inertia(&shifted(d, h)).unwrap() - model.inertia(&shifted(d, -h)).unwrap())
            / (2.0 * h)
    };
    let m = model.inertia(q).unwrap();
    let m_dot = dm(qd); // Ṁ along q̇
    let m_y = dm(qd_r); // ∂M/∂q · q̇_r
    let y = nalgebra::DVector::from_column_slice(qd_r);
    let v = nalgebra::DVector::from_column_slice(qd);
    let f = friction.friction(qd).unwrap();
    (0..n)
        .map(|k| {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let (qp, qm) = (shifted(&e, h), shifted(&e, -h));
            let d_quad = ((v.transpose() * model.inertia(&qp).unwrap() * &y)[0]
                - (v.transpose() * model.inertia(&qm).unwrap() * &y)[0])
                / (2.0 * h);
            let d_u = (model.potential_energy(&qp).unwrap() - model.potential_energy(&qm).unwrap())
                / (2.0 * h);
            let vy = 0.5 * ((&m_dot * &y)[k] + (&m_y * &v)[k] - d_quad);
            let mut mq = 0.0;
            for j in 0..n {
                mq += m[(k, j)] * qdd_r[j];
            }
            mq + vy + d_u + f[k]
        })
        .collect()
}

#[test]
fn matches_the_christoffel_identity_by_central_differences() {
    let odd = TwoLinkArm::new(0.9, 0.7, 1.3, 0.6, 9.81).unwrap();
    let friction = CoulombFriction::paper();
    let mut models: Vec<(String, SerialChain)> = chains();
    models.push((
        "odd arm".into(),
        SerialChain::from_two_link_arm(&odd).unwrap(),
    ));
    for k in 0..6 {
        for arm in [TwoLinkArm::paper(), odd] {
            let x = state(2, k);
            let got = passivity(&arm, &friction, &x[0], &x[1], &x[2], &x[3]).unwrap();
            let want = by_central_differences(&arm, &friction, &x);
            for i in 0..2 {
                let tol = 1e-6 * (1.0 + want[i].abs());
                assert!(
                    (got[i] - want[i]).abs() < tol,
                    "arm state {k}: {got:?} vs {want:?}"
                );
            }
        }
        for (name, chain) in &models {
            let n = chain.dof();
            let x = state(n, k);
            let got = passivity(chain, &NoFriction, &x[0], &x[1], &x[2], &x[3]).unwrap();
            let want = by_central_differences(chain, &NoFriction, &x);
            let scale = 1.0 + want.iter().fold(0.0, |a: f64, v| a.max(v.abs()));
            for i in 0..n {
                assert!(
                    (got[i] - want[i]).abs() < 1e-6 * scale,
                    "{name} state {k} joint {i}: {} vs {}",
                    got[i],
                    want[i]
                );
            }
        }
    }
}

#[test]
fn the_checks_can_fail() {
    // V(q, q̇_r) in place of V(q, q̇), the slip the passivity form invites:
    // the central-difference reference tells them apart.
    let arm = TwoLinkArm::paper();
    let x = state(2, 3);
    let want = by_central_differences(&arm, &NoFriction, &x);
    let slipped = passivity(&arm, &NoFriction, &x[0], &x[2], &x[2], &x[3]).unwrap();
    assert!((0..2).any(|i| (slipped[i] - want[i]).abs() > 1e-2 * (1.0 + want[i].abs())));
}

#[test]
fn bad_input_is_an_error_and_leaves_the_output() {
    let arm = TwoLinkArm::paper();
    let mut ws = DynamicsWorkspace::new(&arm);
    let ok = [0.1, 0.2];
    let short = [0.1];
    let nan = [0.0, f64::NAN];
    let mut out = [7.0; 2];
    let run =
        |ws: &mut DynamicsWorkspace<()>,
         a: &[f64],
         b: &[f64],
         c: &[f64],
         d: &[f64],
         out: &mut [f64]| { passivity_into(&arm, &NoFriction, ws, a, b, c, d, out) };
    for (what, r) in [
        ("q", run(&mut ws, &short, &ok, &ok, &ok, &mut out)),
        ("qd", run(&mut ws, &ok, &short, &ok, &ok, &mut out)),
        ("qd_r", run(&mut ws, &ok, &ok, &short, &ok, &mut out)),
        ("qdd_r", run(&mut ws, &ok, &ok, &ok, &short, &mut out)),
    ] {
        assert!(
            matches!(r, Err(DynamicsError::DimensionMismatch { what: w, expected: 2, got: 1 }) if w == what),
            "{what}: {r:?}"
        );
    }
    for (what, r) in [
        ("q", run(&mut ws, &nan, &ok, &ok, &ok, &mut out)),
        ("qd", run(&mut ws, &ok, &nan, &ok, &ok, &mut out)),
    ] {
        assert!(
            matches!(r, Err(DynamicsError::NonFinite { what: w, index: 1, .. }) if w == what),
            "{what}: {r:?}"
        );
    }
    assert_eq!(out, [7.0; 2], "output written on error");
    let mut wrong = [0.0; 3];
    assert!(matches!(
        run(&mut ws, &ok, &ok, &ok, &ok, &mut wrong),
        Err(DynamicsError::DimensionMismatch {
            what: "f_star",
            expected: 2,
            got: 3
        })
    ));
    // Friction sized for another robot.
    assert!(
        passivity(
            &arm,
            &CoulombFriction::uniform(3, 0.1).unwrap(),
            &ok,
            &ok,
            &ok,
            &ok
        )
        .is_err()
    );
    // A non-finite reference is not checked: it reaches the output, for the
    // caller's check of the torque it builds.
    let r = run(&mut ws, &ok, &ok, &nan, &ok, &mut out);
    assert!(r.is_ok());
    assert!(out.iter().any(|v| v.is_nan()));
}
