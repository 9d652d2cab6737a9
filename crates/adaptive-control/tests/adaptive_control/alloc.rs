//! The control step does not allocate (Architecture Invariant), measured
//! with the counting global allocator that `main.rs` installs for this test
//! binary (it counts per thread, so the other tests running beside these do
//! not disturb the counts).

use super::common;

use adaptive_control::{
    AdaptOptions, ComputedTorque, Controller, Gains, InputVector, Leakage, LearningRates,
    Measurement, NeuralController, Pd, ReferenceSample, ReferenceTrajectory, RobustTerm,
    SineReference,
};
use fcmac::{Cmac, CmacSpec, Init, Rbf, RbfCentres, RbfSpec, RecurrentCmac, RecurrentCmacSpec};
use robot_dynamics::{CoulombFriction, TwoLinkArm};

/// Runs 200 updates of `ctl` along the paper's reference and returns the
/// number of heap allocations they made (after one warm-up update).
fn allocations(ctl: &mut dyn Controller) -> u64 {
    let reference = SineReference::paper();
    let (mut rq, mut rqd, mut rqdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let (mut q, mut qd) = ([0.09, -0.09], [0.0, 0.0]);
    let mut tau = [0.0; 2];
    reference.sample_into(0.0, &mut rq, &mut rqd, &mut rqdd);
    ctl.update(
        0.0,
        1e-3,
        Measurement { q: &q, dq: &qd },
        ReferenceSample {
            q: &rq,
            dq: &rqd,
            ddq: &rqdd,
        },
        &mut tau,
    )
    .unwrap();
    let info = allocation_counter::measure(|| {
        for k in 1..=200 {
            let t = k as f64 * 1e-3;
            reference.sample_into(t, &mut rq, &mut rqd, &mut rqdd);
            ctl.update(
                t,
                1e-3,
                Measurement { q: &q, dq: &qd },
                ReferenceSample {
                    q: &rq,
                    dq: &rqd,
                    ddq: &rqdd,
                },
                &mut tau,
            )
            .unwrap();
            // A crude plant so that the state moves.
            for i in 0..2 {
                qd[i] += 1e-3 * (0.01 * tau[i]).clamp(-10.0, 10.0);
                q[i] += 1e-3 * qd[i];
            }
            let _ = ctl.telemetry();
        }
    });
    info.count_total
}

fn all_options() -> AdaptOptions {
    AdaptOptions {
        robust: RobustTerm::BoundaryLayer { phi: 0.05 },
        width_floor: Some(1e-3),
        param_bound: Some(100.0),
        leakage: Leakage::EModification { kappa: 0.1 },
        torque_limit: Some(vec![50.0, 50.0]),
    }
}

#[test]
fn checker_counts_allocations() {
    let info = allocation_counter::measure(|| {
        std::hint::black_box(vec![1.0f64; 16]);
    });
    assert!(info.count_total > 0, "the counter must see an allocation");
}

#[test]
fn reference_controllers_do_not_allocate() {
    let mut pd = Pd::new(Gains::paper()).unwrap();
    assert_eq!(allocations(&mut pd), 0);
    let mut ct = ComputedTorque::new(
        TwoLinkArm::paper(),
        CoulombFriction::paper(),
        Gains::paper(),
    )
    .unwrap();
    assert_eq!(allocations(&mut ct), 0);
}

#[test]
fn ratfc_update_does_not_allocate() {
    for opts in [AdaptOptions::default(), all_options()] {
        let net = common::tfcmac(10, 2, 4, 5, 1.0, Init::Zeros);
        let mut ctl = NeuralController::new(
            net,
            InputVector::Lewis,
            Gains::paper(),
            LearningRates {
                gamma: Some(vec![1.0; 20]),
                ..LearningRates::ratfc(10.0, 0.1, 0.1)
            },
            opts,
        )
        .unwrap();
        assert_eq!(allocations(&mut ctl), 0);
    }
}

#[test]
fn baseline_updates_do_not_allocate() {
    let ranges = vec![[-1.0, 1.0]; 4];
    let cmac = Cmac::from_spec(&CmacSpec {
        ranges: ranges.clone(),
        layers: 4,
        blocks: 5,
        n_outputs: 2,
        width_scale: 1.0,
        init: Init::Zeros,
    })
    .unwrap();
    let mut c = NeuralController::new(
        cmac,
        InputVector::State,
        Gains::paper(),
        LearningRates::cmac(10.0, 0.1, 0.1),
        all_options(),
    )
    .unwrap();
    assert_eq!(allocations(&mut c), 0);
    let rcmac = RecurrentCmac::from_spec(&RecurrentCmacSpec {
        ranges: ranges.clone(),
        layers: 4,
        blocks: 5,
        n_outputs: 2,
        width_scale: 1.0,
        init: Init::Zeros,
        recurrent_init: Init::Constant { value: 0.1 },
    })
    .unwrap();
    let mut r = NeuralController::new(
        rcmac,
        InputVector::State,
        Gains::paper(),
        LearningRates::rcmac(10.0, 0.1, 0.1, 0.1),
        AdaptOptions::default(),
    )
    .unwrap();
    assert_eq!(allocations(&mut r), 0);
    let rbf = Rbf::from_spec(&RbfSpec {
        ranges,
        centres: RbfCentres::Grid { points: 3 },
        n_outputs: 2,
        width_scale: 1.0,
        adaptive_centres: false,
        init: Init::Zeros,
    })
    .unwrap();
    let mut b =
        NeuralController::rbf_lewis(rbf, InputVector::State, Gains::paper(), 10.0, 0.1).unwrap();
    assert_eq!(allocations(&mut b), 0);
}
