//! Time series recorded by a closed-loop run.

use serde::{Deserialize, Serialize};

/// Signals recorded at every controller sample. Each multi-joint signal is
/// stored sample-major: entry `k * dof + j` is joint `j` at sample `k`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Number of joints.
    pub dof: usize,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Joint positions `q` (rad).
    pub q: Vec<f64>,
    /// Joint velocities `q̇` (rad/s).
    pub qd: Vec<f64>,
    /// Desired positions `q_d` (rad).
    pub q_des: Vec<f64>,
    /// Desired velocities `q̇_d` (rad/s).
    pub qd_des: Vec<f64>,
    /// Tracking error `e = q_d − q` (rad).
    pub e: Vec<f64>,
    /// Sliding variable `α = ė + Λe` (rad/s).
    pub alpha: Vec<f64>,
    /// Applied torque `τ` (N·m).
    pub tau: Vec<f64>,
    /// Approximator output `f̂` (N·m); empty for controllers without one.
    pub f_hat: Vec<f64>,
    /// True model term `f* = M q̈_r + V q̇_r + G + F` (N·m); empty when unknown.
    pub f_star: Vec<f64>,
    /// Lyapunov function `L₁ = ½ αᵀ M α`, one per sample.
    pub l1: Vec<f64>,
}

impl Trace {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no sample was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Joint `j` of a sample-major signal such as [`Trace::q`].
    #[track_caller]
    pub fn joint<'a>(&self, signal: &'a [f64], j: usize) -> impl Iterator<Item = f64> + 'a {
        assert!(j < self.dof, "joint {j} out of range for dof {}", self.dof);
        signal.iter().skip(j).step_by(self.dof.max(1)).copied()
    }
}
