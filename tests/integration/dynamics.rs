//! Integration tests: dynamics.
//!
//! The paper's plant assembled from configuration text the way the other
//! crates load it (TOML chain spec + friction model), checked against the
//! closed-form arm along a simulated trajectory with the paper's friction and
//! disturbance, Eq. (31).

use robot_dynamics::{
    CoulombFriction, DynamicsError, DynamicsWorkspace, FrictionModel, RigidBody, SerialChain,
    TwoLinkArm, forward_dynamics_into,
};

const PAPER_ARM_TOML: &str = r#"
gravity = [0.0, -9.8, 0.0]

[[joints]]
kind = "revolute"
axis = [0.0, 0.0, 1.0]

[[joints]]
kind = "revolute"
axis = [0.0, 0.0, 1.0]
origin = { xyz = [1.0, 0.0, 0.0] }

[[links]]
mass = 0.8
com = [1.0, 0.0, 0.0]

[[links]]
mass = 2.3
com = [1.0, 0.0, 0.0]
"#;

const PAPER_FRICTION_TOML: &str = r#"
[coulomb]
c = [0.02, 0.02]
"#;

/// Integrates `q̈ = f(q, q̇, τ, τ_d(t))` with RK4 under a smooth torque profile.
fn simulate<R: RigidBody, F: robot_dynamics::Friction>(model: &R, friction: &F) -> Vec<[f64; 4]> {
    let mut ws = DynamicsWorkspace::new(model);
    let mut x = [0.09, -0.09, 0.0, 0.0]; // the paper's initial state
    let dt = 1e-3;
    let mut out = vec![x];
    let rhs = |ws: &mut DynamicsWorkspace<R::Workspace>, t: f64, x: &[f64; 4]| -> [f64; 4] {
        let tau = [20.0 * t.sin() + 25.0, 8.0 * (2.0 * t).cos() + 10.0];
        let tau_d = [0.2 * t.sin(), 0.2 * t.sin()];
        let mut a = [0.0; 2];
        forward_dynamics_into(
            model,
            friction,
            ws,
            &x[..2],
            &x[2..],
            &tau,
            Some(&tau_d),
            &mut a,
        )
        .expect("finite state");
        [x[2], x[3], a[0], a[1]]
    };
    for step in 0..1000 {
        let t = step as f64 * dt;
        let k1 = rhs(&mut ws, t, &x);
        let k2 = rhs(
            &mut ws,
            t + dt / 2.0,
            &std::array::from_fn(|i| x[i] + dt / 2.0 * k1[i]),
        );
        let k3 = rhs(
            &mut ws,
            t + dt / 2.0,
            &std::array::from_fn(|i| x[i] + dt / 2.0 * k2[i]),
        );
        let k4 = rhs(&mut ws, t + dt, &std::array::from_fn(|i| x[i] + dt * k3[i]));
        for i in 0..4 {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out.push(x);
    }
    out
}

#[test]
fn paper_plant_from_config_matches_closed_form_along_a_trajectory() {
    let chain: SerialChain = toml::from_str(PAPER_ARM_TOML).expect("valid chain spec");
    let friction: FrictionModel = toml::from_str(PAPER_FRICTION_TOML).expect("valid friction");
    let a = simulate(&chain, &friction);
    let b = simulate(&TwoLinkArm::paper(), &CoulombFriction::paper());
    let mut max_diff = 0.0f64;
    let mut moved = 0.0f64;
    for (x, y) in a.iter().zip(&b) {
        for i in 0..4 {
            max_diff = max_diff.max((x[i] - y[i]).abs());
        }
        moved = moved.max((y[0] - 0.09).abs());
    }
    assert!(moved > 0.1, "the arm should move under the torque profile");
    assert!(
        max_diff < 1e-9,
        "chain and closed form diverge by {max_diff}"
    );
    assert!(b.iter().flatten().all(|v| v.is_finite()));
}

#[test]
fn invalid_config_is_rejected_with_the_parameter_named() {
    let bad = PAPER_ARM_TOML.replace("mass = 2.3", "mass = -2.3");
    let err = toml::from_str::<SerialChain>(&bad).unwrap_err();
    assert!(err.to_string().contains("links[1].mass"), "{err}");
    let bad = PAPER_FRICTION_TOML.replace("0.02]", "-0.02]");
    let err = toml::from_str::<FrictionModel>(&bad).unwrap_err();
    assert!(err.to_string().contains("c[1]"), "{err}");
    let unknown = format!("{PAPER_FRICTION_TOML}\nstiction = 1.0\n");
    assert!(toml::from_str::<FrictionModel>(&unknown).is_err());
    // Evaluation errors are typed.
    let arm = TwoLinkArm::paper();
    let mut ws = DynamicsWorkspace::new(&arm);
    let mut qdd = [0.0; 2];
    let r = forward_dynamics_into(
        &arm,
        &CoulombFriction::paper(),
        &mut ws,
        &[0.0, 0.0],
        &[f64::INFINITY, 0.0],
        &[0.0, 0.0],
        None,
        &mut qdd,
    );
    assert!(matches!(
        r,
        Err(DynamicsError::NonFinite {
            what: "qd",
            index: 0,
            ..
        })
    ));
}
