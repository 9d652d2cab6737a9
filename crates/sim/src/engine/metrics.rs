//! Scalar summaries of a [`Trace`].
//!
//! Every metric is computed over the controller samples `t_k = k T_s`,
//! `k = 0 … N`, of the run (all `N + 1` recorded rows, `t_0 = 0` included).

use serde::{Deserialize, Serialize};

use super::trace::Trace;

/// Settings of the metrics that need a threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// Time after which the maximum error is taken (s). Default `1.0`.
    #[serde(default = "default_settling_time")]
    pub settling_time: f64,
    /// Half-width of the convergence band on `max_j |e_j|` (rad). Default `0.005`.
    #[serde(default = "default_band")]
    pub band: f64,
}

fn default_settling_time() -> f64 {
    1.0
}
fn default_band() -> f64 {
    0.005
}

impl Default for MetricsSpec {
    fn default() -> Self {
        Self {
            settling_time: default_settling_time(),
            band: default_band(),
        }
    }
}

/// The JSON summary of one run. Per-joint vectors have one entry per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metrics {
    /// Number of controller samples `K = N + 1` the metrics are taken over.
    pub samples: usize,
    /// RMSE of the position error per joint:
    /// `sqrt( (1/K) Σ_{k=0}^{N} e_j(t_k)² )` over all controller samples (rad).
    pub rmse_q: Vec<f64>,
    /// RMSE of the speed error `ė_j = q̇_d,j − q̇_j`, same definition (rad/s).
    #[serde(alias = "rmse_qd")]
    pub rmse_dq: Vec<f64>,
    /// `max |e_j(t_k)|` over the samples with `t_k ≥ settling_time` (rad).
    pub max_error_after_settling: Vec<f64>,
    /// Integral of absolute error `Σ_{k=0}^{N−1} |e_j(t_k)| T_s`, the
    /// left-rectangle rule on the sample grid (rad·s).
    pub iae: Vec<f64>,
    /// RMS torque `sqrt( (1/K) Σ_k τ_j(t_k)² )` (N·m).
    pub rms_tau: Vec<f64>,
    /// Total variation `Σ_{k=1}^{N} |τ_j(t_k) − τ_j(t_{k−1})|`, a chattering
    /// index (N·m).
    pub tau_total_variation: Vec<f64>,
    /// First sample time after which `max_j |e_j|` stays within the band for
    /// the rest of the run (s); `None` when the last sample is outside it.
    pub convergence_time: Option<f64>,
    /// Euclidean norm of the adaptive parameters at the last sample; `None`
    /// for non-adaptive controllers.
    pub final_param_norm: Option<f64>,
}

impl Metrics {
    /// Computes the metrics of `trace` (sample time taken from `t`).
    #[track_caller]
    pub fn from_trace(trace: &Trace, spec: &MetricsSpec) -> Self {
        let n = trace.dof;
        let k_total = trace.len();
        assert!(k_total >= 2, "metrics need at least two samples");
        let ts = trace.t[1] - trace.t[0];
        let kf = k_total as f64;
        let mut rmse_q = vec![0.0; n];
        let mut rmse_dq = vec![0.0; n];
        let mut max_err = vec![0.0f64; n];
        let mut iae = vec![0.0; n];
        let mut rms_tau = vec![0.0; n];
        let mut tv = vec![0.0; n];
        let mut last_outside: Option<usize> = None;
        for k in 0..k_total {
            let mut outside = false;
            for j in 0..n {
                let i = k * n + j;
                let e = trace.e[i];
                let ed = trace.dq_des[i] - trace.dq[i];
                rmse_q[j] += e * e;
                rmse_dq[j] += ed * ed;
                rms_tau[j] += trace.tau[i] * trace.tau[i];
                if trace.t[k] >= spec.settling_time {
                    max_err[j] = max_err[j].max(e.abs());
                }
                if k + 1 < k_total {
                    iae[j] += e.abs() * ts;
                }
                if k > 0 {
                    tv[j] += (trace.tau[i] - trace.tau[i - n]).abs();
                }
                // Written so that a NaN error counts as outside the band.
                outside |= e.is_nan() || e.abs() > spec.band;
            }
            if outside {
                last_outside = Some(k);
            }
        }
        for j in 0..n {
            rmse_q[j] = (rmse_q[j] / kf).sqrt();
            rmse_dq[j] = (rmse_dq[j] / kf).sqrt();
            rms_tau[j] = (rms_tau[j] / kf).sqrt();
        }
        let convergence_time = match last_outside {
            None => Some(trace.t[0]),
            Some(k) if k + 1 < k_total => Some(trace.t[k + 1]),
            Some(_) => None,
        };
        Self {
            samples: k_total,
            rmse_q,
            rmse_dq,
            max_error_after_settling: max_err,
            iae,
            rms_tau,
            tau_total_variation: tv,
            convergence_time,
            final_param_norm: trace.param_norm.last().copied(),
        }
    }
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "tests check exact (bit-identical) values on purpose"
)]
mod tests {
    use super::*;

    /// One joint, e(t_k) = a e^{−t_k}, τ alternating ±1, on a 1 ms grid.
    fn trace(samples: usize) -> Trace {
        let mut tr = Trace::with_capacity(1, samples);
        for k in 0..samples {
            let t = k as f64 * 1e-3;
            tr.t.push(t);
            let e = 0.1 * (-t).exp();
            tr.e.push(e);
            tr.q.push(-e);
            tr.q_des.push(0.0);
            tr.dq_des.push(0.0);
            tr.dq.push(2.0);
            tr.alpha.push(0.0);
            tr.tau.push(if k % 2 == 0 { 1.0 } else { -1.0 });
            tr.l1.push(0.0);
        }
        tr
    }

    #[test]
    fn metrics_match_closed_forms() {
        let tr = trace(5001); // t ∈ [0, 5]
        let m = Metrics::from_trace(
            &tr,
            &MetricsSpec {
                settling_time: 1.0,
                band: 0.01,
            },
        );
        assert_eq!(m.samples, 5001);
        // Mean of e² over the grid ≈ (1/5)∫₀⁵ 0.01 e^{−2t} dt.
        let mean_sq = 0.01 * (1.0 - (-10.0f64).exp()) / 2.0 / 5.0;
        approx::assert_relative_eq!(m.rmse_q[0], mean_sq.sqrt(), max_relative = 1e-3);
        approx::assert_relative_eq!(m.rmse_dq[0], 2.0, max_relative = 1e-14);
        approx::assert_relative_eq!(
            m.max_error_after_settling[0],
            0.1 * (-1.0f64).exp(),
            max_relative = 1e-12
        );
        approx::assert_relative_eq!(m.iae[0], 0.1 * (1.0 - (-5.0f64).exp()), max_relative = 1e-3);
        approx::assert_relative_eq!(m.rms_tau[0], 1.0, max_relative = 1e-14);
        approx::assert_relative_eq!(m.tau_total_variation[0], 2.0 * 5000.0, max_relative = 1e-14);
        // 0.1 e^{−t} ≤ 0.01 from t = ln 10 on; first grid point at or after it.
        let tc = m.convergence_time.unwrap();
        assert!(tc >= 10f64.ln() && tc < 10f64.ln() + 1.001e-3, "{tc}");
        assert_eq!(m.final_param_norm, None);
    }

    #[test]
    fn convergence_none_when_last_sample_outside_band_and_zero_when_always_inside() {
        let tr = trace(1001);
        let never = Metrics::from_trace(
            &tr,
            &MetricsSpec {
                settling_time: 0.0,
                band: 1e-3,
            },
        );
        assert_eq!(never.convergence_time, None);
        let always = Metrics::from_trace(
            &tr,
            &MetricsSpec {
                settling_time: 0.0,
                band: 1.0,
            },
        );
        assert_eq!(always.convergence_time, Some(0.0));
    }

    #[test]
    fn nan_error_counts_as_outside_band() {
        let mut tr = trace(11);
        let last = tr.e.len() - 1;
        tr.e[last] = f64::NAN;
        let m = Metrics::from_trace(
            &tr,
            &MetricsSpec {
                settling_time: 0.0,
                band: 1.0,
            },
        );
        assert_eq!(m.convergence_time, None);
    }
}
