//! The simulated plant: a rigid-body model, joint friction and an external
//! disturbance, `M(q) q̈ + V(q, q̇) q̇ + G(q) + F(q̇) + τ_d(t) = τ` (Eq. (1)).

use nalgebra::DMatrix;
use robot_dynamics::{DynamicsError, Friction, RigidBody};

use crate::SimError;

/// An external disturbance torque `τ_d(t)` (Eq. (31)), entering Eq. (1) on
/// the same side as friction.
///
/// ```
/// use sim::plant::{Disturbance, SineDisturbance};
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

/// `τ_d,j(t) = a_j sin(ω_j t + φ_j) + b_j` per joint.
#[derive(Debug, Clone, PartialEq)]
pub struct SineDisturbance {
    /// Amplitudes `a_j` (N·m).
    pub amplitude: Vec<f64>,
    /// Angular frequencies `ω_j` (rad/s).
    pub frequency: Vec<f64>,
    /// Phases `φ_j` (rad).
    pub phase: Vec<f64>,
    /// Constant offsets `b_j` (N·m).
    pub offset: Vec<f64>,
}

impl SineDisturbance {
    /// The paper's disturbance, Eq. (31): `τ_d = [0.2 sin t, 0.2 sin t]`.
    pub fn paper() -> Self {
        Self {
            amplitude: vec![0.2, 0.2],
            frequency: vec![1.0, 1.0],
            phase: vec![0.0, 0.0],
            offset: vec![0.0, 0.0],
        }
    }
}

impl Disturbance for SineDisturbance {
    #[track_caller]
    fn torque_into(&self, t: f64, tau: &mut [f64]) {
        assert_eq!(tau.len(), self.amplitude.len(), "disturbance dimension");
        for (j, out) in tau.iter_mut().enumerate() {
            *out =
                self.amplitude[j] * (self.frequency[j] * t + self.phase[j]).sin() + self.offset[j];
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

/// Scratch memory for [`PlantWorkspace`]-based evaluations of a plant with
/// `n` joints; allocate once, reuse for every evaluation.
#[derive(Debug)]
pub struct PlantWorkspace<W> {
    /// The rigid-body model's own workspace.
    pub model: W,
    /// `M(q)`, then its Cholesky factor.
    pub m: DMatrix<f64>,
    /// `V(q, q̇)`.
    pub v: DMatrix<f64>,
    /// `G(q)`.
    pub g: Vec<f64>,
    /// `F(q̇)`.
    pub f: Vec<f64>,
    /// `τ_d(t)`.
    pub d: Vec<f64>,
    /// Right-hand side / solution buffer.
    pub rhs: Vec<f64>,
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
            model: self.body.workspace(),
            m: DMatrix::zeros(n, n),
            v: DMatrix::zeros(n, n),
            g: vec![0.0; n],
            f: vec![0.0; n],
            d: vec![0.0; n],
            rhs: vec![0.0; n],
        }
    }

    /// Forward dynamics: writes `q̈ = M⁻¹ (τ − V q̇ − G − F − τ_d(t))` into
    /// `qdd`. No heap allocation (Cholesky factorisation in place).
    pub fn forward_dynamics_into(
        &self,
        ws: &mut PlantWorkspace<R::Workspace>,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), SimError> {
        let n = self.dof();
        self.body.inertia_into(&mut ws.model, q, &mut ws.m)?;
        self.body.coriolis_into(&mut ws.model, q, qd, &mut ws.v)?;
        self.body.gravity_into(&mut ws.model, q, &mut ws.g)?;
        self.friction.friction_into(qd, &mut ws.f)?;
        self.disturbance.torque_into(t, &mut ws.d);
        for i in 0..n {
            let mut vq = 0.0;
            for j in 0..n {
                vq += ws.v[(i, j)] * qd[j];
            }
            qdd[i] = tau[i] - vq - ws.g[i] - ws.f[i] - ws.d[i];
        }
        cholesky_in_place(&mut ws.m)?;
        cholesky_solve_in_place(&ws.m, qdd);
        Ok(())
    }

    /// The true model term `f* = M q̈_r + V q̇_r + G + F(q̇)` of Eq. (5), with
    /// `q̇_r = q̇_d + Λ e` and `q̈_r = q̈_d + Λ ė`; written into `out`.
    pub fn f_star_into(
        &self,
        ws: &mut PlantWorkspace<R::Workspace>,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
        out: &mut [f64],
    ) -> Result<(), SimError> {
        let n = self.dof();
        self.body.inertia_into(&mut ws.model, q, &mut ws.m)?;
        self.body.coriolis_into(&mut ws.model, q, qd, &mut ws.v)?;
        self.body.gravity_into(&mut ws.model, q, &mut ws.g)?;
        self.friction.friction_into(qd, &mut ws.f)?;
        for i in 0..n {
            let mut acc = ws.g[i] + ws.f[i];
            for j in 0..n {
                acc += ws.m[(i, j)] * qdd_r[j] + ws.v[(i, j)] * qd_r[j];
            }
            out[i] = acc;
        }
        Ok(())
    }

    /// The Lyapunov function `L₁ = ½ αᵀ M(q) α` of Eq. (8).
    pub fn l1(
        &self,
        ws: &mut PlantWorkspace<R::Workspace>,
        q: &[f64],
        alpha: &[f64],
    ) -> Result<f64, SimError> {
        let n = self.dof();
        self.body.inertia_into(&mut ws.model, q, &mut ws.m)?;
        let mut acc = 0.0;
        for i in 0..n {
            for j in 0..n {
                acc += alpha[i] * ws.m[(i, j)] * alpha[j];
            }
        }
        Ok(0.5 * acc)
    }
}

/// Overwrites the lower triangle of the symmetric matrix `a` with its
/// Cholesky factor `L` (`a = L Lᵀ`).
fn cholesky_in_place(a: &mut DMatrix<f64>) -> Result<(), DynamicsError> {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0) || !d.is_finite() {
            return Err(DynamicsError::SingularInertia);
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place given the factor from [`cholesky_in_place`].
fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot_dynamics::{Coriolis, Gravity, Inertia, TwoLinkArm};

    struct Coulomb(f64);
    impl Friction for Coulomb {
        fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
            for (o, v) in f.iter_mut().zip(qd) {
                *o = self.0 * v.signum() * f64::from(u8::from(*v != 0.0));
            }
            Ok(())
        }
    }

    fn plant() -> Plant<TwoLinkArm, Coulomb, SineDisturbance> {
        Plant {
            body: TwoLinkArm::paper(),
            friction: Coulomb(0.02),
            disturbance: SineDisturbance::paper(),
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
    fn cholesky_solves_a_3x3_system_and_rejects_indefinite() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0]);
        let x_true = [1.0, -2.0, 0.5];
        let mut b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| a[(i, j)] * x_true[j]).sum())
            .collect();
        let mut l = a.clone();
        cholesky_in_place(&mut l).unwrap();
        cholesky_solve_in_place(&l, &mut b);
        for i in 0..3 {
            approx::assert_abs_diff_eq!(b[i], x_true[i], epsilon = 1e-13);
        }
        let mut bad = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert_eq!(
            cholesky_in_place(&mut bad),
            Err(DynamicsError::SingularInertia)
        );
    }

    #[test]
    fn f_star_equals_torque_that_produces_reference_acceleration() {
        // If q̇ = q̇_r and the plant is driven by τ = f* (no disturbance), then
        // q̈ = q̈_r: f* is exactly the inverse dynamics at (q, q̇_r, q̈_r).
        let p = Plant {
            body: TwoLinkArm::paper(),
            friction: Coulomb(0.02),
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
