//! Model evaluations with a workspace do not touch the heap: counted with the
//! global allocator of `allocation-counter` that `main.rs` installs for this
//! test binary (it counts per thread, so the other tests running beside these
//! do not disturb the counts).

use nalgebra::DMatrix;
use robot_dynamics::{
    CholeskyBackend, CoulombFriction, DynamicsWorkspace, Friction, FrictionModel, FrictionSum,
    Inertia, InertiaDerivative, Model, PotentialEnergy, RigidBody, SerialChain, SmoothCoulomb,
    TwoLinkArm, ViscousFriction, forward_dynamics_into, inverse_dynamics_into, passivity_into,
};

use super::pinocchio::fixtures;

fn seven_link() -> SerialChain {
    let spec = fixtures()
        .robots
        .into_iter()
        .find(|r| r.name == "seven_link")
        .unwrap()
        .spec;
    SerialChain::new(spec).unwrap()
}

fn assert_no_alloc<R, F>(model: &R, friction: &F, backend: CholeskyBackend)
where
    R: RigidBody + InertiaDerivative + PotentialEnergy,
    F: Friction,
{
    let n = model.dof();
    let mut ws = model.workspace();
    let mut dws = DynamicsWorkspace::with_backend(model, backend);
    let mut m = DMatrix::zeros(n, n);
    let mut v = DMatrix::zeros(n, n);
    let mut md = DMatrix::zeros(n, n);
    let mut g = vec![0.0; n];
    let mut f = vec![0.0; n];
    let mut qdd = vec![0.0; n];
    let mut tau = vec![0.0; n];
    let mut f_star = vec![0.0; n];
    let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.5).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.7 - 0.2 * i as f64).collect();
    let t: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let mut bad = q.clone();
    bad[0] = f64::NAN;
    let mut errors = 0;
    let info = allocation_counter::measure(|| {
        for _ in 0..3 {
            model.inertia_into(&mut ws, &q, &mut m).unwrap();
            model.coriolis_into(&mut ws, &q, &qd, &mut v).unwrap();
            model.gravity_into(&mut ws, &q, &mut g).unwrap();
            model
                .inertia_derivative_into(&mut ws, &q, &qd, &mut md)
                .unwrap();
            let _ = model.potential_energy_with(&mut ws, &q).unwrap();
            friction.friction_into(&qd, &mut f).unwrap();
            forward_dynamics_into(model, friction, &mut dws, &q, &qd, &t, Some(&t), &mut qdd)
                .unwrap();
            inverse_dynamics_into(model, friction, &mut dws, &q, &qd, &qdd, &mut tau).unwrap();
            passivity_into(model, friction, &mut dws, &q, &qd, &t, &qdd, &mut f_star).unwrap();
            // Rejecting bad input does not allocate either.
            errors += usize::from(
                forward_dynamics_into(model, friction, &mut dws, &bad, &qd, &t, None, &mut qdd)
                    .is_err(),
            );
            errors += usize::from(
                passivity_into(model, friction, &mut dws, &bad, &qd, &t, &qdd, &mut f_star)
                    .is_err(),
            );
        }
    });
    assert_eq!(errors, 6);
    assert_eq!(
        info.count_total, 0,
        "{n}-dof model, {backend:?}, allocated: {info:?}"
    );
    assert!(qdd.iter().chain(&tau).chain(&f_star).all(|x| x.is_finite()));
}

#[test]
fn evaluations_with_a_workspace_do_not_allocate() {
    let arm = TwoLinkArm::paper();
    let coulomb = CoulombFriction::paper();
    for backend in crate::backends() {
        assert_no_alloc(&arm, &coulomb, backend);
    }
    let sum = FrictionSum(
        coulomb.clone(),
        ViscousFriction::new(vec![0.1, 0.2]).unwrap(),
    );
    assert_no_alloc(
        &SerialChain::from_two_link_arm(&arm).unwrap(),
        &sum,
        CholeskyBackend::Nalgebra,
    );
    let seven = seven_link();
    let model = FrictionModel::Sum(vec![
        FrictionModel::Coulomb(CoulombFriction::uniform(7, 0.05).unwrap()),
        FrictionModel::SmoothCoulomb(SmoothCoulomb::new(vec![0.02; 7], 1e-3).unwrap()),
        FrictionModel::Viscous(ViscousFriction::new(vec![0.1; 7]).unwrap()),
    ]);
    for backend in crate::backends() {
        assert_no_alloc(&seven, &model, backend);
    }
    assert_chain_methods_do_not_allocate(&seven);
}

/// `SerialChain`'s own recursions (RNEA, nonlinear effects, passivity RNEA,
/// ABA), bad input included.
fn assert_chain_methods_do_not_allocate(chain: &SerialChain) {
    let n = chain.dof();
    let mut ws = chain.workspace();
    let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.5).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.7 - 0.2 * i as f64).collect();
    let t: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let mut bad = q.clone();
    bad[0] = f64::NAN;
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    let mut errors = 0;
    let info = allocation_counter::measure(|| {
        for _ in 0..3 {
            chain.rnea_into(&mut ws, &q, &qd, &t, &mut a).unwrap();
            chain
                .nonlinear_effects_into(&mut ws, &q, &qd, &mut b)
                .unwrap();
            chain
                .passivity_rnea_into(&mut ws, &q, &qd, &t, &qd, &mut b)
                .unwrap();
            chain.aba_into(&mut ws, &q, &qd, &a, &mut b).unwrap();
            errors += usize::from(chain.aba_into(&mut ws, &bad, &qd, &a, &mut b).is_err());
            errors += usize::from(chain.rnea_into(&mut ws, &bad, &qd, &t, &mut a).is_err());
        }
    });
    assert_eq!(errors, 6);
    assert_eq!(info.count_total, 0, "{n}-dof chain allocated: {info:?}");
    assert!(a.iter().chain(&b).all(|x| x.is_finite()));
}

#[test]
fn the_counter_sees_allocations() {
    // The check can fail: an allocating wrapper is counted.
    let arm = TwoLinkArm::paper();
    let info = allocation_counter::measure(|| {
        let m = arm.inertia(&[0.1, 0.2]).unwrap();
        assert!(m[(0, 0)] > 0.0);
    });
    assert!(info.count_total >= 1);
}
