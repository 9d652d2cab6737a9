//! From the loop's reason to stop to the [`Failure`] a run reports.

use super::closed_loop::Halt;
use super::trace::Trace;
use crate::SimError;
use crate::error::{Failure, FailureKind};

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
                        "dq" => Some(&trace.dq),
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
                    ("dq", &trace.dq)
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
