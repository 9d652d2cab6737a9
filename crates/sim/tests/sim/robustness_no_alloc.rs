//! The fault loop does not allocate per sample either: with every fault on
//! (noise, delay, torque limit, disturbance events, payload switch, error
//! bound), the allocations of a whole `simulate_faulted` call are the same
//! for 100 and for 2000 samples.

use adaptive_control::{Gains, Pd, SineReference};
use robot_dynamics::{CoulombFriction, TwoLinkArm};
use sim::engine::{
    DisturbanceEvent, DisturbanceModel, FaultedDisturbance, NoiseSpec, Plant, SineDisturbance,
    simulate_faulted,
};
use sim::spec::FaultSpec;
use sim::{Integrator, LoopConfig};

fn allocations(duration: f64, faults: &FaultSpec) -> (u64, usize) {
    let d = FaultedDisturbance {
        base: DisturbanceModel::Sine(SineDisturbance::paper()),
        events: faults.disturbances.clone(),
    };
    let plant = Plant {
        body: TwoLinkArm::paper(),
        friction: CoulombFriction::paper(),
        disturbance: d.clone(),
    };
    let heavy = Plant {
        body: TwoLinkArm {
            m2: 3.45,
            ..TwoLinkArm::paper()
        },
        friction: CoulombFriction::paper(),
        disturbance: d,
    };
    let cfg = LoopConfig {
        duration,
        sample_time: 1e-3,
        integrator: Integrator::Rk4 { substeps: 1 },
        q0: vec![0.09, -0.09],
        dq0: vec![0.0, 0.0],
        lambda: vec![40.0, 40.0],
    };
    let reference = SineReference::paper();
    let mut c = Pd::new(Gains::paper()).unwrap();
    let loop_faults = faults.loop_faults();
    let mut kept = 0;
    let info = allocation_counter::measure(|| {
        let (trace, failure, _) = simulate_faulted(
            &plant,
            Some((0.05, &heavy)),
            &mut c,
            &reference,
            &cfg,
            &loop_faults,
            &mut |_, _| {},
        );
        assert!(failure.is_none(), "{failure:?}");
        kept = trace.len();
    });
    (info.count_total, kept)
}

#[test]
fn fault_loop_allocations_do_not_grow_with_the_number_of_samples() {
    let faults = FaultSpec {
        disturbances: vec![DisturbanceEvent {
            start: 0.02,
            duration: Some(0.05),
            torque: vec![1.0, 1.0],
            frequency: 10.0,
        }],
        noise: Some(NoiseSpec {
            q_std: vec![1e-4, 1e-4],
            qd_std: vec![1e-3, 1e-3],
            seed: 3,
        }),
        delay_samples: 2,
        torque_limit: Some(vec![100.0, 60.0]),
        error_bound: Some(1.0),
        ..FaultSpec::default()
    };
    let (short, n_short) = allocations(0.1, &faults);
    let (long, n_long) = allocations(2.0, &faults);
    assert_eq!((n_short, n_long), (101, 2001));
    assert_eq!(short, long);
    assert!(
        short > 0,
        "the trace is allocated, so the counter must see it"
    );
}
