//! Reference trajectories and the sliding variable of Eqs. (2)–(4).

use serde::{Deserialize, Serialize};

use crate::check::{check_len, check_signal, non_negative};
use crate::{ControlError, Measurement, ReferenceSample, ReferenceTrajectory};

/// A sinusoid per joint: `q_d,i(t) = offset_i + amplitude_i · sin(frequency_i · t + phase_i)`
/// (angular frequency in rad/s), with its exact first and second derivatives.
///
/// The paper's reference, Eqs. (32)–(33), is `0.1 sin t` on both joints:
/// [`SineReference::paper`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineReference {
    /// Amplitudes (rad).
    pub amplitude: Vec<f64>,
    /// Angular frequencies `ω ≥ 0` (rad/s).
    pub frequency: Vec<f64>,
    /// Phases (rad).
    pub phase: Vec<f64>,
    /// Offsets (rad).
    pub offset: Vec<f64>,
}

impl SineReference {
    /// The paper's `q_d = 0.1 sin t` on both joints.
    pub fn paper() -> Self {
        Self {
            amplitude: vec![0.1, 0.1],
            frequency: vec![1.0, 1.0],
            phase: vec![0.0, 0.0],
            offset: vec![0.0, 0.0],
        }
    }

    /// Builds a validated reference (equal lengths, at least one joint,
    /// finite entries, non-negative frequencies).
    pub fn new(
        amplitude: Vec<f64>,
        frequency: Vec<f64>,
        phase: Vec<f64>,
        offset: Vec<f64>,
    ) -> Result<Self, ControlError> {
        let r = Self {
            amplitude,
            frequency,
            phase,
            offset,
        };
        r.validate()?;
        Ok(r)
    }

    /// Checks the invariants listed on [`SineReference::new`].
    pub fn validate(&self) -> Result<(), ControlError> {
        let n = self.amplitude.len();
        if n == 0 {
            return Err(ControlError::DimensionMismatch {
                what: "amplitude",
                expected: 1,
                got: 0,
            });
        }
        check_signal("amplitude", &self.amplitude, n)?;
        check_signal("frequency", &self.frequency, n)?;
        check_signal("phase", &self.phase, n)?;
        check_signal("offset", &self.offset, n)?;
        for (i, &w) in self.frequency.iter().enumerate() {
            non_negative(format!("frequency[{i}]"), w)?;
        }
        Ok(())
    }
}

impl ReferenceTrajectory for SineReference {
    fn dof(&self) -> usize {
        self.amplitude.len()
    }

    #[track_caller]
    fn sample_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let n = self.dof();
        assert!(
            q.len() == n && qd.len() == n && qdd.len() == n,
            "SineReference::sample_into: buffers must have length {n}"
        );
        // Joints with the same angle (the paper's reference is the same on
        // every joint) share one `sin_cos`: same argument bits, same values.
        let mut last: Option<(u64, (f64, f64))> = None;
        for i in 0..n {
            let (a, w) = (self.amplitude[i], self.frequency[i]);
            let arg = w * t + self.phase[i];
            let (s, c) = match last {
                Some((bits, sc)) if bits == arg.to_bits() => sc,
                _ => {
                    let sc = arg.sin_cos();
                    last = Some((arg.to_bits(), sc));
                    sc
                }
            };
            q[i] = self.offset[i] + a * s;
            qd[i] = a * w * c;
            qdd[i] = -a * w * w * s;
        }
    }
}

/// The tracking signals of Eqs. (2)–(4) and (5): `e = q_d − q`, `ė = q̇_d − q̇`,
/// `α = ė + Λe`, `q̇_r = q̇_d + Λe`, `q̈_r = q̈_d + Λė`.
///
/// Owns its buffers (allocated once by [`Sliding::new`]); [`Sliding::compute`]
/// does not allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct Sliding {
    /// Tracking error `e = q_d − q` (2).
    pub e: Vec<f64>,
    /// Its derivative `ė = q̇_d − q̇`.
    pub ed: Vec<f64>,
    /// Sliding variable `α = ė + Λe` (3).
    pub alpha: Vec<f64>,
    /// Reference velocity `q̇_r = q̇_d + Λe`.
    pub qd_r: Vec<f64>,
    /// Reference acceleration `q̈_r = q̈_d + Λė`.
    pub qdd_r: Vec<f64>,
}

impl Sliding {
    /// Zeroed buffers for `n` joints.
    pub fn new(n: usize) -> Self {
        Self {
            e: vec![0.0; n],
            ed: vec![0.0; n],
            alpha: vec![0.0; n],
            qd_r: vec![0.0; n],
            qdd_r: vec![0.0; n],
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.e.len()
    }

    /// Zeroes every signal (no allocation).
    pub fn clear(&mut self) {
        for v in [
            &mut self.e,
            &mut self.ed,
            &mut self.alpha,
            &mut self.qd_r,
            &mut self.qdd_r,
        ] {
            v.fill(0.0);
        }
    }

    /// Computes every signal from a measurement, a reference sample and the
    /// diagonal of `Λ`. Checks dimensions (not finiteness; the controllers
    /// check that before).
    pub fn compute(
        &mut self,
        lambda: &[f64],
        measured: &Measurement<'_>,
        reference: &ReferenceSample<'_>,
    ) -> Result<(), ControlError> {
        let n = self.dof();
        check_len("lambda", lambda.len(), n)?;
        check_len("q", measured.q.len(), n)?;
        check_len("dq", measured.dq.len(), n)?;
        check_len("reference.q", reference.q.len(), n)?;
        check_len("reference.dq", reference.dq.len(), n)?;
        check_len("reference.ddq", reference.ddq.len(), n)?;
        for i in 0..n {
            let e = reference.q[i] - measured.q[i];
            let ed = reference.dq[i] - measured.dq[i];
            self.e[i] = e;
            self.ed[i] = ed;
            self.alpha[i] = ed + lambda[i] * e;
            self.qd_r[i] = reference.dq[i] + lambda[i] * e;
            self.qdd_r[i] = reference.ddq[i] + lambda[i] * ed;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Joints that share an angle share one `sin_cos`; every joint still gets
    /// exactly the value of its own formula.
    #[test]
    fn shared_angles_give_each_joints_own_values_bit_for_bit() {
        let r = SineReference::new(
            vec![0.1, 0.1, -0.3, 0.1],
            vec![1.0, 1.0, 1.0, 2.0],
            vec![0.0, 0.0, 0.0, 0.0],
            vec![0.0, 0.5, 0.0, 0.0],
        )
        .unwrap();
        let (mut q, mut qd, mut qdd) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        for t in [0.0, 0.37, 2.0, 9.999] {
            r.sample_into(t, &mut q, &mut qd, &mut qdd);
            for i in 0..4 {
                let (a, w) = (r.amplitude[i], r.frequency[i]);
                let (s, c) = (w * t + r.phase[i]).sin_cos();
                assert_eq!(q[i].to_bits(), (r.offset[i] + a * s).to_bits());
                assert_eq!(qd[i].to_bits(), (a * w * c).to_bits());
                assert_eq!(qdd[i].to_bits(), (-a * w * w * s).to_bits());
            }
        }
    }

    #[test]
    fn sine_derivatives_match_central_differences() {
        let r = SineReference::new(
            vec![0.1, -0.3, 0.7],
            vec![1.0, 2.5, 0.3],
            vec![0.0, 0.4, -1.0],
            vec![0.0, 0.2, -0.5],
        )
        .unwrap();
        let h = 1e-5;
        let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        let (mut qp, mut qdp, mut qddp) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        let (mut qm, mut qdm, mut qddm) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        for &t in &[0.0, 0.37, 2.0, 10.0] {
            r.sample_into(t, &mut q, &mut qd, &mut qdd);
            r.sample_into(t + h, &mut qp, &mut qdp, &mut qddp);
            r.sample_into(t - h, &mut qm, &mut qdm, &mut qddm);
            for i in 0..3 {
                assert_relative_eq!(qd[i], (qp[i] - qm[i]) / (2.0 * h), epsilon = 1e-8);
                assert_relative_eq!(qdd[i], (qdp[i] - qdm[i]) / (2.0 * h), epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn paper_reference_is_point_one_sin_t() {
        let r = SineReference::paper();
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        r.sample_into(1.3, &mut q, &mut qd, &mut qdd);
        for i in 0..2 {
            assert_relative_eq!(q[i], 0.1 * 1.3f64.sin());
            assert_relative_eq!(qd[i], 0.1 * 1.3f64.cos());
            assert_relative_eq!(qdd[i], -0.1 * 1.3f64.sin());
        }
    }

    #[test]
    fn bad_references_are_rejected() {
        assert!(matches!(
            SineReference::new(vec![0.1], vec![1.0, 1.0], vec![0.0], vec![0.0]),
            Err(ControlError::DimensionMismatch {
                what: "frequency",
                ..
            })
        ));
        assert!(matches!(
            SineReference::new(vec![f64::NAN], vec![1.0], vec![0.0], vec![0.0]),
            Err(ControlError::NonFinite {
                what: "amplitude",
                ..
            })
        ));
        assert!(matches!(
            SineReference::new(vec![0.1], vec![-1.0], vec![0.0], vec![0.0]),
            Err(ControlError::InvalidParameter { .. })
        ));
    }

    #[test]
    fn sliding_variable_satisfies_eq_4() {
        // q̇ = −α + q̇_d + Λe  (4), and α = q̇_r − q̇.
        let lambda = [40.0, 3.0];
        let (q, qd) = ([0.3, -0.2], [1.0, 0.5]);
        let (rq, rqd, rqdd) = ([0.1, 0.4], [-0.2, 0.7], [0.9, -1.1]);
        let mut s = Sliding::new(2);
        s.compute(
            &lambda,
            &Measurement { q: &q, dq: &qd },
            &ReferenceSample {
                q: &rq,
                dq: &rqd,
                ddq: &rqdd,
            },
        )
        .unwrap();
        for i in 0..2 {
            assert_relative_eq!(
                qd[i],
                -s.alpha[i] + rqd[i] + lambda[i] * s.e[i],
                epsilon = 1e-14
            );
            assert_relative_eq!(s.alpha[i], s.qd_r[i] - qd[i], epsilon = 1e-14);
            assert_relative_eq!(s.e[i], rq[i] - q[i]);
            assert_relative_eq!(s.qdd_r[i], rqdd[i] + lambda[i] * (rqd[i] - qd[i]));
        }
    }
}
