//! The closed loop of a 7-joint `SerialChain` plant (the shipped Panda URDF)
//! does not allocate per sample: the heap allocations of a whole `simulate`
//! call are the same for 100 and for 1000 samples, with a computed-torque
//! controller (exact model: the chain's passivity RNEA every update) and a
//! RATFC (TFCMAC, Lewis input, 35 inputs, 20 rules) at 7 joints; a controller
//! that allocates per update is caught at 7 joints too.

use std::path::PathBuf;

use adaptive_control::{
    AdaptOptions, ComputedTorque, Controller, Gains, InputVector, LearningRates, NeuralController,
    SineReference,
};
use fcmac::{ConsequentForm, Init, Tfcmac, TfcmacSpec};
use robot_dynamics::{Model, NoFriction, SerialChain, UrdfOptions};
use sim::engine::{Plant, SineDisturbance};
use sim::{Integrator, LoopConfig};

const N: usize = 7;

/// A posture inside the Panda's joint limits (the reference's offset and the
/// initial state).
const HOME: [f64; N] = [0.0, -0.3, 0.0, -1.8, 0.0, 1.5, 0.7];

fn panda() -> SerialChain {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../robot-dynamics/robots/panda.urdf");
    let arm = SerialChain::from_urdf_file(path, &UrdfOptions::default()).unwrap();
    assert_eq!(arm.chain.dof(), N);
    arm.chain
}

/// Gains small enough for the Panda's light wrist at 1 kHz (`K_v` acts
/// through `M⁻¹`, whose largest eigenvalue is a few hundred per kg·m²).
fn gains() -> Gains {
    Gains::new(vec![1.0; N], vec![5.0; N], 0.1).unwrap()
}

fn ratfc() -> NeuralController<Tfcmac> {
    let net = Tfcmac::from_spec(&TfcmacSpec {
        ranges: vec![[-2.0, 2.0]; 5 * N],
        layers: 4,
        blocks: 5,
        n_outputs: N,
        width_scale: 1.0,
        consequent: ConsequentForm::PaperLinear,
        init: Init::Uniform {
            amplitude: 0.1,
            seed: 1,
        },
    })
    .unwrap();
    NeuralController::new(
        net,
        InputVector::Lewis,
        gains(),
        LearningRates::ratfc(10.0, 0.1, 0.1),
        AdaptOptions::default(),
    )
    .unwrap()
}

/// Heap allocations of one `simulate` call of `duration` seconds at 1 kHz
/// (RK4, two substeps) on the Panda.
fn allocations<C: Controller>(controller: &mut C, duration: f64) -> u64 {
    let plant = Plant {
        body: panda(),
        friction: NoFriction,
        disturbance: SineDisturbance {
            amplitude: vec![0.2; N],
            frequency: vec![1.0; N],
            phase: Vec::new(),
            offset: Vec::new(),
        },
    };
    let reference = SineReference::new(
        vec![0.1; N],
        (0..N).map(|j| 0.5 + 0.1 * j as f64).collect(),
        vec![0.0; N],
        HOME.to_vec(),
    )
    .unwrap();
    let cfg = LoopConfig {
        duration,
        sample_time: 1e-3,
        integrator: Integrator::Rk4 { substeps: 2 },
        q0: HOME.to_vec(),
        dq0: vec![0.0; N],
        lambda: vec![5.0; N],
    };
    let info = allocation_counter::measure(|| {
        let trace =
            sim::engine::simulate(&plant, controller, &reference, &cfg, &mut |_, _| {}).unwrap();
        assert_eq!(trace.len(), (duration / 1e-3).round() as usize + 1);
    });
    info.count_total
}

#[test]
fn computed_torque_on_the_panda_does_not_allocate_per_sample() {
    let make = || ComputedTorque::new(panda(), NoFriction, gains()).unwrap();
    let short = allocations(&mut make(), 0.1);
    let long = allocations(&mut make(), 1.0);
    assert_eq!(short, long);
    assert!(
        short > 0,
        "the trace is allocated, so the counter must see it"
    );
}

#[test]
fn ratfc_on_the_panda_does_not_allocate_per_sample() {
    let short = allocations(&mut ratfc(), 0.1);
    let long = allocations(&mut ratfc(), 1.0);
    assert_eq!(short, long);
}

#[test]
fn the_check_detects_a_per_sample_allocation_at_seven_joints() {
    // The leaky controller of `no_alloc`, at seven joints.
    let short = allocations(&mut crate::no_alloc::Leaky::new(N), 0.1);
    let long = allocations(&mut crate::no_alloc::Leaky::new(N), 1.0);
    assert!(long > short + 800, "{short} vs {long}");
}
