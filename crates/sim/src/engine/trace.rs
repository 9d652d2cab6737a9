//! Time series recorded by a closed-loop run (their CSV form is in the
//! `io` layer).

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
    #[serde(alias = "qd")]
    pub dq: Vec<f64>,
    /// Desired positions `q_d` (rad).
    pub q_des: Vec<f64>,
    /// Desired velocities `q̇_d` (rad/s).
    #[serde(alias = "qd_des")]
    pub dq_des: Vec<f64>,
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
    /// Euclidean norm of the controller's adaptive parameters, one per
    /// sample; empty for non-adaptive controllers.
    #[serde(default)]
    pub param_norm: Vec<f64>,
}

impl Trace {
    /// Bytes one sample of a `dof`-joint trace takes in memory: `t`, `l1`,
    /// `param_norm` and nine signals of `dof` values each.
    pub fn bytes_per_sample(dof: usize) -> usize {
        (3 + 9 * dof) * std::mem::size_of::<f64>()
    }

    /// An empty trace for `dof` joints with room for `samples` samples.
    pub fn with_capacity(dof: usize, samples: usize) -> Self {
        let v = || Vec::with_capacity(dof * samples);
        Self {
            dof,
            t: Vec::with_capacity(samples),
            q: v(),
            dq: v(),
            q_des: v(),
            dq_des: v(),
            e: v(),
            alpha: v(),
            tau: v(),
            f_hat: v(),
            f_star: v(),
            l1: Vec::with_capacity(samples),
            param_norm: Vec::with_capacity(samples),
        }
    }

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

    /// The column groups present, in CSV order: (name, per-joint?, data).
    pub(crate) fn groups(&self) -> Vec<(&'static str, bool, &[f64])> {
        let mut g: Vec<(&'static str, bool, &[f64])> = vec![
            ("q", true, &self.q),
            ("dq", true, &self.dq),
            ("q_des", true, &self.q_des),
            ("dq_des", true, &self.dq_des),
            ("e", true, &self.e),
            ("alpha", true, &self.alpha),
            ("tau", true, &self.tau),
        ];
        if !self.f_hat.is_empty() {
            g.push(("f_hat", true, &self.f_hat));
        }
        if !self.f_star.is_empty() {
            g.push(("f_star", true, &self.f_star));
        }
        g.push(("l1", false, &self.l1));
        if !self.param_norm.is_empty() {
            g.push(("param_norm", false, &self.param_norm));
        }
        g
    }

    /// The CSV header line (without newline) for this trace.
    pub fn csv_header(&self) -> String {
        let mut cols = vec!["t".to_owned()];
        for (name, per_joint, _) in self.groups() {
            if per_joint {
                cols.extend((1..=self.dof).map(|j| format!("{name}{j}")));
            } else {
                cols.push(name.to_owned());
            }
        }
        cols.join(",")
    }

    /// Checks that every signal has the length implied by `dof` and `t`.
    #[track_caller]
    pub(crate) fn assert_consistent(&self) {
        let k = self.len();
        for (name, per_joint, data) in self.groups() {
            let want = if per_joint { k * self.dof } else { k };
            assert_eq!(
                data.len(),
                want,
                "trace signal `{name}` has the wrong length"
            );
        }
    }

    pub(crate) fn signal_mut(&mut self, name: &str) -> &mut Vec<f64> {
        match name {
            "q" => &mut self.q,
            "dq" => &mut self.dq,
            "q_des" => &mut self.q_des,
            "dq_des" => &mut self.dq_des,
            "e" => &mut self.e,
            "alpha" => &mut self.alpha,
            "tau" => &mut self.tau,
            "f_hat" => &mut self.f_hat,
            "f_star" => &mut self.f_star,
            "l1" => &mut self.l1,
            "param_norm" => &mut self.param_norm,
            other => unreachable!("unknown trace signal {other}"),
        }
    }
}
