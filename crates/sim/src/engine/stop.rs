//! Why a run stopped before its last sample: the one representation.

use serde::{Deserialize, Serialize};

use super::closed_loop::Halt;
use super::trace::Trace;
use crate::SimError;

/// What stopped a run early.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// A signal became NaN or infinite.
    NonFinite,
    /// `|e_j|` exceeded `faults.error_bound`.
    ErrorBound {
        /// The bound (rad).
        bound: f64,
    },
    /// The controller, plant model or integrator returned an error.
    RunError {
        /// Its message.
        message: String,
    },
}

/// The diagnosis of a run that stopped early.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// What happened.
    pub kind: FailureKind,
    /// Time at which it was detected (s).
    pub t: f64,
    /// The signal: `q`, `qd`, `tau`, `e` (or `run` for a [`FailureKind::RunError`]).
    pub signal: String,
    /// Joint index (0-based).
    pub index: usize,
    /// The offending value.
    pub value: f64,
    /// The last finite values of `signal` (all joints), at the last good
    /// sample; empty when there was none.
    pub last_finite: Vec<f64>,
    /// Number of samples kept in the trace.
    pub samples_kept: usize,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.kind {
            FailureKind::NonFinite => write!(
                f,
                "run stopped at t = {} s: `{}`[{}] = {} is not finite",
                self.t, self.signal, self.index, self.value
            )?,
            FailureKind::ErrorBound { bound } => write!(
                f,
                "run stopped at t = {} s: |`{}`[{}]| = {} exceeds error_bound = {bound}",
                self.t,
                self.signal,
                self.index,
                self.value.abs()
            )?,
            FailureKind::RunError { message } => {
                write!(f, "run stopped at t = {} s: {message}", self.t)?;
            }
        }
        write!(
            f,
            "; last finite {} = {:?}; trace kept up to sample {}",
            self.signal,
            self.last_finite,
            self.samples_kept.saturating_sub(1)
        )
    }
}


pub(super) fn run_error(t: f64, e: &SimError, kept: usize) -> Failure {
    Failure {
        kind: FailureKind::RunError {
            message: e.to_string(),
        },
        t,
        signal: "run".to_owned(),
        index: 0,
        value: f64::NAN,
        last_finite: Vec::new(),
        samples_kept: kept,
    }
}


impl Halt<Failure> {
    /// The diagnosis of a loop that ended early, from the trace it kept: a
    /// controller that refuses a non-finite value is a non-finite signal,
    /// a diverged state names `q` or `qd`, anything else is a run error.
    pub(super) fn into_failure(self, trace: &Trace) -> Failure {
        let n = trace.dof;
        let kept = trace.len();
        match self {
            Halt::Control { t, k, err } => match err {
                adaptive_control::ControlError::NonFinite { what, index, value } => {
                    let src = match what {
                        "tau" => Some(&trace.tau),
                        "q" => Some(&trace.q),
                        "qd" => Some(&trace.qd),
                        _ => None,
                    };
                    Failure {
                        kind: FailureKind::NonFinite,
                        t,
                        signal: what.to_owned(),
                        index,
                        value,
                        last_finite: match src {
                            Some(v) if k > 0 => v[(k - 1) * n..k * n].to_vec(),
                            _ => Vec::new(),
                        },
                        samples_kept: kept,
                    }
                }
                other => run_error(t, &SimError::from(other), kept),
            },
            Halt::Plant { t, err } | Halt::Integrator { t, err } => run_error(t, &err, kept),
            Halt::Diverged { t, k, i, value } => {
                let (sig, src) = if i < n {
                    ("q", &trace.q)
                } else {
                    ("qd", &trace.qd)
                };
                Failure {
                    kind: FailureKind::NonFinite,
                    t,
                    signal: sig.to_owned(),
                    index: i % n,
                    value,
                    last_finite: src[k * n..(k + 1) * n].to_vec(),
                    samples_kept: kept,
                }
            }
            Halt::Hook(f) => f,
        }
    }
}
