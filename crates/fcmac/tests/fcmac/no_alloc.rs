//! The hot paths do not heap-allocate once a network and its workspace exist
//! (counting allocator from `allocation-counter`, which replaces the global
//! allocator in this test binary only; see `main.rs`).

use fcmac::{
    Approximator, Cmac, CmacSpec, ConsequentForm, Init, PerOutput, Rbf, RbfCentres, RbfSpec,
    RecurrentCmac, RecurrentCmacSpec, Tfcmac, TfcmacSpec,
};

fn nets() -> Vec<Box<dyn Approximator>> {
    let ranges = vec![[-1.0, 1.0]; 10];
    let part = |seed| {
        RecurrentCmac::from_spec(&RecurrentCmacSpec {
            ranges: ranges.clone(),
            layers: 4,
            blocks: 5,
            n_outputs: 1,
            width_scale: 1.0,
            init: Init::Uniform {
                amplitude: 0.1,
                seed,
            },
            recurrent_init: Init::Uniform {
                amplitude: 0.1,
                seed: seed + 1,
            },
        })
        .unwrap()
    };
    let per_output = PerOutput::new(vec![part(1), part(3)]).unwrap();
    vec![
        Box::new(
            Tfcmac::from_spec(&TfcmacSpec {
                ranges: ranges.clone(),
                layers: 4,
                blocks: 5,
                n_outputs: 2,
                width_scale: 1.0,
                consequent: ConsequentForm::Affine,
                init: Init::Uniform {
                    amplitude: 0.1,
                    seed: 1,
                },
            })
            .unwrap(),
        ),
        Box::new(
            Tfcmac::from_spec(&TfcmacSpec {
                ranges: ranges.clone(),
                layers: 4,
                blocks: 5,
                n_outputs: 2,
                width_scale: 1.0,
                consequent: ConsequentForm::PaperLinear,
                init: Init::Uniform {
                    amplitude: 0.1,
                    seed: 1,
                },
            })
            .unwrap(),
        ),
        Box::new(
            Cmac::from_spec(&CmacSpec {
                ranges: ranges.clone(),
                layers: 4,
                blocks: 5,
                n_outputs: 2,
                width_scale: 1.0,
                init: Init::Uniform {
                    amplitude: 0.1,
                    seed: 1,
                },
            })
            .unwrap(),
        ),
        Box::new(
            RecurrentCmac::from_spec(&RecurrentCmacSpec {
                ranges: ranges.clone(),
                layers: 4,
                blocks: 5,
                n_outputs: 2,
                width_scale: 1.0,
                init: Init::Uniform {
                    amplitude: 0.1,
                    seed: 1,
                },
                recurrent_init: Init::Uniform {
                    amplitude: 0.1,
                    seed: 2,
                },
            })
            .unwrap(),
        ),
        Box::new(
            Rbf::from_spec(&RbfSpec {
                ranges,
                centres: RbfCentres::Diagonal { count: 20 },
                n_outputs: 2,
                width_scale: 2.0,
                adaptive_centres: true,
                init: Init::Uniform {
                    amplitude: 0.1,
                    seed: 1,
                },
            })
            .unwrap(),
        ),
        Box::new(per_output),
    ]
}

#[test]
fn hot_paths_do_not_allocate() {
    for mut net in nets() {
        let x = [0.1, -0.2, 0.3, 0.0, 0.5, -0.6, 0.7, 0.1, -0.9, 0.2];
        let c = [0.3, -0.7];
        let mut y = [0.0; 2];
        let mut g = vec![0.0; net.n_params()];
        let step = vec![1e-6; net.n_params()];
        let mut bad_step = step.clone();
        bad_step[0] = f64::NAN;
        let theta = net.params().to_vec();
        let mut ws = net.workspace();
        let info = allocation_counter::measure(|| {
            for _ in 0..10 {
                net.evaluate_into(&mut ws, &x, &mut y).unwrap();
                net.vjp_into(&mut ws, &x, &c, &mut g).unwrap();
                net.apply_step(&mut ws, &step).unwrap();
                net.advance(&ws);
            }
            net.set_params(&theta).unwrap();
            net.reset_state();
            // The error path for a non-finite step does not allocate either.
            assert!(net.apply_step(&mut ws, &bad_step).is_err());
        });
        assert_eq!(info.count_total, 0, "{} allocations", info.count_total);
        assert!(y.iter().all(|v| v.is_finite()));
    }
}

/// The counter does see allocations: the allocating wrapper is caught.
#[test]
fn counter_detects_allocating_wrapper() {
    let net = nets().remove(0);
    let x = [0.0; 10];
    let info = allocation_counter::measure(|| {
        let y = net.evaluate(&x).unwrap();
        assert_eq!(y.len(), 2);
    });
    assert!(info.count_total >= 1);
}
