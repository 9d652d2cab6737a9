//! The closed loop does not allocate per sample: the number of heap
//! allocations of a whole `simulate` call (trace storage and integrator
//! stages, allocated up front) is the same for 100 and for 2000 samples.
//! Counted with the global allocator of `allocation-counter` (this test
//! binary only).

use adaptive_control::{
    ControlError, Controller, Gains, Measurement, Pd, ReferenceSample, SineReference,
};
use robot_dynamics::{CoulombFriction, TwoLinkArm};
use sim::engine::{Plant, SineDisturbance};
use sim::{Integrator, LoopConfig, Scenario};

fn allocations<C: Controller>(controller: &mut C, duration: f64, integrator: Integrator) -> u64 {
    let plant = Plant {
        body: TwoLinkArm::paper(),
        friction: CoulombFriction::paper(),
        disturbance: SineDisturbance::paper(),
    };
    let cfg = LoopConfig {
        duration,
        sample_time: 1e-3,
        integrator,
        q0: vec![0.09, -0.09],
        dq0: vec![0.0, 0.0],
        lambda: vec![40.0, 40.0],
    };
    let reference = SineReference::paper();
    let info = allocation_counter::measure(|| {
        let trace =
            sim::engine::simulate(&plant, controller, &reference, &cfg, &mut |_, _| {}).unwrap();
        assert_eq!(trace.len(), (duration / 1e-3).round() as usize + 1);
    });
    info.count_total
}

#[test]
fn pd_loop_allocations_do_not_grow_with_the_number_of_samples() {
    for integrator in [
        Integrator::Rk4 { substeps: 2 },
        Integrator::DormandPrince {
            rtol: 1e-6,
            atol: 1e-8,
            max_steps: 100_000,
        },
    ] {
        let short = allocations(&mut Pd::new(Gains::paper()).unwrap(), 0.1, integrator);
        let long = allocations(&mut Pd::new(Gains::paper()).unwrap(), 2.0, integrator);
        assert_eq!(short, long, "{integrator:?}");
        assert!(
            short > 0,
            "the trace is allocated, so the counter must see it"
        );
    }
}

/// A controller of `dof` joints that allocates at every update: the
/// allocation checks of this module and of `no_alloc_chain` must catch it.
pub(crate) struct Leaky {
    dof: usize,
    kept: Vec<Vec<f64>>,
}

impl Leaky {
    pub(crate) fn new(dof: usize) -> Self {
        Self {
            dof,
            kept: Vec::new(),
        }
    }
}

impl Controller for Leaky {
    fn dof(&self) -> usize {
        self.dof
    }
    fn update(
        &mut self,
        _t: f64,
        _p: f64,
        _m: Measurement<'_>,
        _r: ReferenceSample<'_>,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        self.kept.push(vec![0.0; 4]);
        tau.fill(0.0);
        Ok(())
    }
    fn reset(&mut self) {}
}

#[test]
fn the_check_detects_a_per_sample_allocation() {
    let rk4 = Integrator::Rk4 { substeps: 1 };
    let short = allocations(&mut Leaky::new(2), 0.1, rk4);
    let long = allocations(&mut Leaky::new(2), 2.0, rk4);
    assert!(long > short + 1000, "{short} vs {long}");
}

#[test]
fn tfcmac_loop_allocations_do_not_grow_with_the_number_of_samples() {
    // The shipped TFCMAC controller, built from the scenario, run directly.
    let text = include_str!("../../scenarios/paper.toml");
    let count = |duration: f64| {
        let s = Scenario::from_toml_str(text)
            .unwrap()
            .edit(|s| s.duration = duration)
            .unwrap();
        let before = allocation_counter::measure(|| {
            let _ = crate::run(&s, "tfcmac").unwrap();
        });
        before.count_total
    };
    // The run also builds the controller; those allocations do not depend
    // on the duration either.
    assert_eq!(count(0.1), count(2.0));
}
