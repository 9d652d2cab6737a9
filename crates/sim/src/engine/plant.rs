//! The simulated plant: a rigid-body model, joint friction and an external
//! disturbance, `M(q) q̈ + V(q, q̇) q̇ + G(q) + F(q̇) + τ_d(t) = τ` (Eq. (1)).

use nalgebra::DMatrix;
use robot_dynamics::{
    DynamicsWorkspace, Friction, RigidBody, forward_dynamics_into, passivity_into,
};
use serde::{Deserialize, Serialize};

use crate::SimError;

/// An external disturbance torque `τ_d(t)` (Eq. (31)), entering Eq. (1) on
/// the same side as friction. It must be a pure function of `t`: the plant
/// reuses the last value when evaluated twice at the same time.
///
/// ```
/// use sim::engine::{Disturbance, SineDisturbance};
///
/// let d = SineDisturbance::paper();
/// let mut tau = [0.0; 2];
/// d.torque_into(std::f64::consts::FRAC_PI_2, &mut tau);
/// assert!((tau[0] - 0.2).abs() < 1e-15 && (tau[1] - 0.2).abs() < 1e-15);
/// ```
pub trait Disturbance {
    /// Writes `τ_d(t)` into `tau` (length = number of joints).
    fn torque_into(&self, t: f64, tau: &mut [f64]);
}

/// No disturbance.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoDisturbance;

impl Disturbance for NoDisturbance {
    fn torque_into(&self, _t: f64, tau: &mut [f64]) {
        tau.fill(0.0);
    }
}

/// `τ_d,j(t) = a_j sin(ω_j t + φ_j) + b_j` per joint. In files, `phase` and
/// `offset` may be left out (zeros).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineDisturbance {
    /// Amplitudes `a_j` (N·m).
    pub amplitude: Vec<f64>,
    /// Angular frequencies `ω_j` (rad/s).
    pub frequency: Vec<f64>,
    /// Phases `φ_j` (rad); empty means zeros.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phase: Vec<f64>,
    /// Constant offsets `b_j` (N·m); empty means zeros.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub offset: Vec<f64>,
}

impl SineDisturbance {
    /// The paper's disturbance, Eq. (31): `τ_d = [0.2 sin t, 0.2 sin t]`.
    pub fn paper() -> Self {
        Self {
            amplitude: vec![0.2, 0.2],
            frequency: vec![1.0, 1.0],
            phase: Vec::new(),
            offset: Vec::new(),
        }
    }

    /// Checks lengths (`amplitude` and `frequency` of length `dof`, `phase`
    /// and `offset` empty or of length `dof`) and finiteness; the error is
    /// [`SimError::InvalidScenario`] naming the field (`amplitude[1]`).
    pub fn validate(&self, dof: usize) -> Result<(), SimError> {
        for (name, v, optional) in [
            ("amplitude", &self.amplitude, false),
            ("frequency", &self.frequency, false),
            ("phase", &self.phase, true),
            ("offset", &self.offset, true),
        ] {
            if !(v.len() == dof || (optional && v.is_empty())) {
                return Err(SimError::invalid(
                    name,
                    format!("needs {dof} entries (one per joint), got {}", v.len()),
                ));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(SimError::invalid(
                    format!("{name}[{i}]"),
                    format!("must be finite, got {}", v[i]),
                ));
            }
        }
        Ok(())
    }
}

impl Disturbance for SineDisturbance {
    #[track_caller]
    fn torque_into(&self, t: f64, tau: &mut [f64]) {
        assert_eq!(tau.len(), self.amplitude.len(), "disturbance dimension");
        // Joints with the same angle (the paper's disturbance is the same on
        // both joints) share one `sin`: same argument bits, same value.
        let mut last: Option<(u64, f64)> = None;
        for (j, out) in tau.iter_mut().enumerate() {
            let phase = self.phase.get(j).copied().unwrap_or(0.0);
            let offset = self.offset.get(j).copied().unwrap_or(0.0);
            let arg = self.frequency[j] * t + phase;
            let s = match last {
                Some((bits, s)) if bits == arg.to_bits() => s,
                _ => {
                    let s = arg.sin();
                    last = Some((arg.to_bits(), s));
                    s
                }
            };
            *out = self.amplitude[j] * s + offset;
        }
    }
}

/// A disturbance model as written in scenario files (externally tagged, snake
/// case): `"none"` or `{ sine = { amplitude = [...], frequency = [...] } }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum DisturbanceModel {
    /// `τ_d = 0`.
    None,
    /// [`SineDisturbance`].
    Sine(SineDisturbance),
}

impl Disturbance for DisturbanceModel {
    fn torque_into(&self, t: f64, tau: &mut [f64]) {
        match self {
            Self::None => tau.fill(0.0),
            Self::Sine(s) => s.torque_into(t, tau),
        }
    }
}

impl<D: Disturbance + ?Sized> Disturbance for Box<D> {
    fn torque_into(&self, t: f64, tau: &mut [f64]) {
        (**self).torque_into(t, tau);
    }
}

/// A plant: rigid body `R`, friction `F`, disturbance `D`.
#[derive(Debug, Clone)]
pub struct Plant<R, F, D> {
    /// Rigid-body model (`M`, `V`, `G`).
    pub body: R,
    /// Joint friction `F(q̇)`.
    pub friction: F,
    /// External disturbance `τ_d(t)`.
    pub disturbance: D,
}

/// Scratch memory for the evaluations of a [`Plant`]; allocate once with
/// [`Plant::workspace`], reuse for every evaluation.
#[derive(Debug)]
pub struct PlantWorkspace<W> {
    /// Workspace of `robot_dynamics::forward_dynamics_into` (holds the
    /// model's own workspace).
    pub dynamics: DynamicsWorkspace<W>,
    /// `M(q)`.
    pub m: DMatrix<f64>,
    /// `τ_d(t)`.
    pub d: Vec<f64>,
    /// The time `d` was evaluated at (NaN: none yet). RK4 evaluates the
    /// right-hand side twice at `t + h/2` and at the end of one step and the
    /// start of the next: the cache halves the disturbance evaluations.
    d_t: f64,
}

/// `½ αᵀ M α` (the `L₁` of Eq. (8)), summed in row-major order.
fn half_quadratic_form(m: &DMatrix<f64>, alpha: &[f64], n: usize) -> f64 {
    let mut acc = 0.0;
    for i in 0..n {
        for j in 0..n {
            acc += alpha[i] * m[(i, j)] * alpha[j];
        }
    }
    0.5 * acc
}

impl<R: RigidBody, F: Friction, D: Disturbance> Plant<R, F, D> {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.body.dof()
    }

    /// Allocates a workspace for [`Plant::forward_dynamics_into`] and friends.
    pub fn workspace(&self) -> PlantWorkspace<R::Workspace> {
        let n = self.dof();
        PlantWorkspace {
            dynamics: DynamicsWorkspace::new(&self.body),
            m: DMatrix::zeros(n, n),
            d: vec![0.0; n],
            d_t: f64::NAN,
        }
    }

    /// Forward dynamics: writes `q̈ = M⁻¹ (τ − V q̇ − G − F − τ_d(t))` into
    /// `qdd` (through `robot_dynamics::forward_dynamics_into`, no heap
    /// allocation).
    pub fn forward_dynamics_into(
        &self,
        ws: &mut PlantWorkspace<R::Workspace>,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), SimError> {
        // `t` compared bit for bit: a hit reuses exactly the value computed.
        if ws.d_t.to_bits() != t.to_bits() {
            self.disturbance.torque_into(t, &mut ws.d);
            ws.d_t = t;
        }
        forward_dynamics_into(
            &self.body,
            &self.friction,
            &mut ws.dynamics,
            q,
            qd,
            tau,
            Some(&ws.d),
            qdd,
        )?;
        Ok(())
    }

    /// The true model term `f* = M q̈_r + V q̇_r + G + F(q̇)` of Eq. (5), with
    /// `q̇_r = q̇_d + Λ e` and `q̈_r = q̈_d + Λ ė`; written into `out`
    /// (`robot_dynamics::passivity_into`, as computed torque uses it).
    pub fn f_star_into(
        &self,
        ws: &mut PlantWorkspace<R::Workspace>,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
        out: &mut [f64],
    ) -> Result<(), SimError> {
        passivity_into(
            &self.body,
            &self.friction,
            &mut ws.dynamics,
            q,
            qd,
            qd_r,
            qdd_r,
            out,
        )?;
        Ok(())
    }

    /// [`Plant::f_star_into`] and [`Plant::l1`] in one pass (one evaluation
    /// of `M(q)`); returns `L₁`.
    pub fn f_star_and_l1_into(
        &self,
        ws: &mut PlantWorkspace<R::Workspace>,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
        alpha: &[f64],
        out: &mut [f64],
    ) -> Result<f64, SimError> {
        self.f_star_into(ws, q, qd, qd_r, qdd_r, out)?;
        let n = self.dof();
        Ok(half_quadratic_form(ws.dynamics.last_inertia(), alpha, n))
    }

    /// The Lyapunov function `L₁ = ½ αᵀ M(q) α` of Eq. (8).
    pub fn l1(
        &self,
        ws: &mut PlantWorkspace<R::Workspace>,
        q: &[f64],
        alpha: &[f64],
    ) -> Result<f64, SimError> {
        let n = self.dof();
        self.body
            .inertia_into(&mut ws.dynamics.model, q, &mut ws.m)?;
        Ok(half_quadratic_form(&ws.m, alpha, n))
    }
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "tests check exact (bit-identical) values on purpose"
)]
mod tests {
    use super::*;
    use robot_dynamics::{Coriolis, CoulombFriction, DynamicsError, Gravity, Inertia, TwoLinkArm};

    fn plant() -> Plant<TwoLinkArm, CoulombFriction, SineDisturbance> {
        Plant {
            body: TwoLinkArm::paper(),
            friction: CoulombFriction::paper(),
            disturbance: SineDisturbance::paper(),
        }
    }

    /// Joints that share an angle share one `sin`; every joint still gets
    /// exactly the value of its own formula.
    #[test]
    fn disturbance_with_shared_angles_is_each_joints_own_formula() {
        let d = SineDisturbance {
            amplitude: vec![0.2, 0.3, 0.2],
            frequency: vec![1.0, 1.0, 3.0],
            phase: vec![0.0, 0.0, 0.1],
            offset: vec![0.0, 0.5, 0.0],
        };
        let mut tau = [0.0; 3];
        for t in [0.0, 0.0005, 1.25, 9.9995] {
            d.torque_into(t, &mut tau);
            for j in 0..3 {
                let ex = d.amplitude[j] * (d.frequency[j] * t + d.phase[j]).sin() + d.offset[j];
                assert_eq!(tau[j].to_bits(), ex.to_bits());
            }
        }
    }

    #[test]
    fn forward_dynamics_inverts_the_equation_of_motion() {
        let p = plant();
        let mut ws = p.workspace();
        let (q, qd, tau, t) = ([0.3, -0.7], [0.4, -1.1], [3.0, -2.0], 0.8);
        let mut qdd = [0.0; 2];
        p.forward_dynamics_into(&mut ws, t, &q, &qd, &tau, &mut qdd)
            .unwrap();
        // Independent reference: closed-form 2x2 inverse of M.
        let m = p.body.inertia(&q).unwrap();
        let v = p.body.coriolis(&q, &qd).unwrap();
        let g = p.body.gravity(&q).unwrap();
        let f = p.friction.friction(&qd).unwrap();
        let d = [0.2 * t.sin(), 0.2 * t.sin()];
        let r: Vec<f64> = (0..2)
            .map(|i| tau[i] - v[(i, 0)] * qd[0] - v[(i, 1)] * qd[1] - g[i] - f[i] - d[i])
            .collect();
        let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
        let ex0 = (m[(1, 1)] * r[0] - m[(0, 1)] * r[1]) / det;
        let ex1 = (-m[(1, 0)] * r[0] + m[(0, 0)] * r[1]) / det;
        approx::assert_relative_eq!(qdd[0], ex0, epsilon = 1e-12, max_relative = 1e-12);
        approx::assert_relative_eq!(qdd[1], ex1, epsilon = 1e-12, max_relative = 1e-12);
    }

    #[test]
    fn f_star_equals_torque_that_produces_reference_acceleration() {
        // If q̇ = q̇_r and the plant is driven by τ = f* (no disturbance), then
        // q̈ = q̈_r: f* is exactly the inverse dynamics at (q, q̇_r, q̈_r).
        let p = Plant {
            body: TwoLinkArm::paper(),
            friction: CoulombFriction::paper(),
            disturbance: NoDisturbance,
        };
        let mut ws = p.workspace();
        let q = [0.2, 0.5];
        let qd = [0.3, -0.4];
        let qdd_r = [1.5, -0.25];
        let mut fs = [0.0; 2];
        p.f_star_into(&mut ws, &q, &qd, &qd, &qdd_r, &mut fs)
            .unwrap();
        let mut qdd = [0.0; 2];
        p.forward_dynamics_into(&mut ws, 0.0, &q, &qd, &fs, &mut qdd)
            .unwrap();
        approx::assert_abs_diff_eq!(qdd[0], qdd_r[0], epsilon = 1e-12);
        approx::assert_abs_diff_eq!(qdd[1], qdd_r[1], epsilon = 1e-12);
    }

    #[test]
    fn l1_is_half_alpha_m_alpha() {
        let p = plant();
        let mut ws = p.workspace();
        let q = [0.1, 0.9];
        let a = [0.5, -1.5];
        let m = p.body.inertia(&q).unwrap();
        let ex = 0.5
            * (a[0] * (m[(0, 0)] * a[0] + m[(0, 1)] * a[1])
                + a[1] * (m[(1, 0)] * a[0] + m[(1, 1)] * a[1]));
        approx::assert_relative_eq!(p.l1(&mut ws, &q, &a).unwrap(), ex, max_relative = 1e-14);
    }

    #[test]
    fn combined_f_star_and_l1_equal_the_separate_ones() {
        let p = plant();
        let mut ws = p.workspace();
        let (q, qd, qdr, qddr, a) = (
            [0.1, 0.9],
            [0.2, -0.3],
            [0.5, 0.1],
            [-1.0, 2.0],
            [0.5, -1.5],
        );
        let mut f1 = [0.0; 2];
        let mut f2 = [0.0; 2];
        p.f_star_into(&mut ws, &q, &qd, &qdr, &qddr, &mut f1)
            .unwrap();
        let l1 = p.l1(&mut ws, &q, &a).unwrap();
        let l2 = p
            .f_star_and_l1_into(&mut ws, &q, &qd, &qdr, &qddr, &a, &mut f2)
            .unwrap();
        assert_eq!(f1, f2);
        assert_eq!(l1, l2);
    }

    #[test]
    fn disturbance_cache_never_serves_a_stale_time() {
        let p = plant();
        let (q, qd, tau) = ([0.3, -0.7], [0.4, -1.1], [3.0, -2.0]);
        let fresh = |t: f64| {
            let mut ws = p.workspace();
            let mut a = [0.0; 2];
            p.forward_dynamics_into(&mut ws, t, &q, &qd, &tau, &mut a)
                .unwrap();
            a
        };
        let mut ws = p.workspace();
        for t in [0.5, 0.5, 1.5, 0.5, 0.0, -0.0, 2.0] {
            let mut a = [0.0; 2];
            p.forward_dynamics_into(&mut ws, t, &q, &qd, &tau, &mut a)
                .unwrap();
            assert_eq!(a, fresh(t), "t = {t}");
        }
    }

    #[test]
    fn non_finite_state_is_a_typed_error() {
        let p = plant();
        let mut ws = p.workspace();
        let mut qdd = [0.0; 2];
        let err = p
            .forward_dynamics_into(
                &mut ws,
                0.0,
                &[f64::NAN, 0.0],
                &[0.0, 0.0],
                &[0.0, 0.0],
                &mut qdd,
            )
            .unwrap_err();
        assert!(
            matches!(err, SimError::Dynamics(DynamicsError::NonFinite { .. })),
            "{err}"
        );
    }
}
