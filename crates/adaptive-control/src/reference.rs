//! Reference trajectories (the paper's sinusoid, a minimum-jerk sequence of
//! waypoints) and the sliding variable of Eqs. (2)–(4).

use serde::{Deserialize, Serialize};

use crate::check::{check_len, check_signal, non_negative, positive};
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

/// A minimum-jerk sequence of waypoints: the joints move from
/// `waypoints[k]` to `waypoints[k + 1]` during `durations[k]` along the
/// quintic `q = w_k + (w_{k+1} − w_k) p(s)`, `s = (t − t_k)/T_k`,
/// `p(s) = 10s³ − 15s⁴ + 6s⁵` (Flash and Hogan 1985), which starts and ends
/// at rest (`p′ = p″ = 0` at `s = 0, 1`), so `q_d`, `q̇_d` and `q̈_d` are
/// continuous and the arm holds still at every waypoint. Before `t = 0` the
/// reference holds the first waypoint, after the last segment the last one;
/// a segment between equal waypoints is a pause.
///
/// On a segment of length `Δ = |w_{k+1} − w_k|` the largest velocity is
/// `1.875 Δ/T_k` (at `s = ½`) and the largest acceleration `(10/√3) Δ/T_k²`
/// (at `s = ½ ± √3/6`); positions stay between the two waypoints.
///
/// ```
/// use adaptive_control::{MinJerkReference, ReferenceTrajectory};
///
/// let r = MinJerkReference::new(vec![vec![0.0], vec![1.0]], vec![2.0]).unwrap();
/// let (mut q, mut dq, mut ddq) = ([0.0], [0.0], [0.0]);
/// r.sample_into(1.0, &mut q, &mut dq, &mut ddq); // the middle of the move
/// assert!((q[0] - 0.5).abs() < 1e-15 && (dq[0] - 1.875 / 2.0).abs() < 1e-15);
/// r.sample_into(5.0, &mut q, &mut dq, &mut ddq); // holds the last waypoint
/// assert_eq!((q[0], dq[0], ddq[0]), (1.0, 0.0, 0.0));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MinJerkReference {
    /// The waypoints (rad or m), at least two, one position per joint each.
    pub waypoints: Vec<Vec<f64>>,
    /// Duration of each segment `T_k > 0` (s): one fewer than the waypoints.
    pub durations: Vec<f64>,
}

impl MinJerkReference {
    /// Builds a validated reference (see [`MinJerkReference::validate`]).
    pub fn new(waypoints: Vec<Vec<f64>>, durations: Vec<f64>) -> Result<Self, ControlError> {
        let r = Self {
            waypoints,
            durations,
        };
        r.validate()?;
        Ok(r)
    }

    /// Checks the invariants: at least two waypoints, all with the same
    /// number (≥ 1) of finite entries, and one finite, positive duration per
    /// segment. Errors name the entry (`waypoints[2]`, `durations[0]`).
    pub fn validate(&self) -> Result<(), ControlError> {
        if self.waypoints.len() < 2 {
            return Err(ControlError::DimensionMismatch {
                what: "waypoints",
                expected: 2,
                got: self.waypoints.len(),
            });
        }
        let n = self.waypoints[0].len();
        if n == 0 {
            return Err(ControlError::DimensionMismatch {
                what: "waypoints[0]",
                expected: 1,
                got: 0,
            });
        }
        for (k, w) in self.waypoints.iter().enumerate() {
            if w.len() != n {
                return Err(ControlError::InvalidParameter {
                    name: format!("waypoints[{k}]"),
                    value: w.len() as f64,
                    reason: "must have as many entries as waypoints[0] (one per joint)",
                });
            }
            if let Some(i) = w.iter().position(|x| !x.is_finite()) {
                return Err(ControlError::InvalidParameter {
                    name: format!("waypoints[{k}][{i}]"),
                    value: w[i],
                    reason: "must be finite",
                });
            }
        }
        check_len("durations", self.durations.len(), self.waypoints.len() - 1)?;
        for (k, &d) in self.durations.iter().enumerate() {
            positive(format!("durations[{k}]"), d)?;
        }
        Ok(())
    }

    /// The time the last waypoint is reached (s): the sum of the durations.
    pub fn end_time(&self) -> f64 {
        self.durations.iter().sum()
    }
}

/// The minimum-jerk profile `p(s)` and its derivatives `p′(s)`, `p″(s)`.
fn min_jerk(s: f64) -> (f64, f64, f64) {
    let s2 = s * s;
    let s3 = s2 * s;
    (
        s3 * (10.0 + s * (-15.0 + 6.0 * s)),
        s2 * (30.0 + s * (-60.0 + 30.0 * s)),
        s * (60.0 + s * (-180.0 + 120.0 * s)),
    )
}

impl ReferenceTrajectory for MinJerkReference {
    fn dof(&self) -> usize {
        self.waypoints.first().map_or(0, Vec::len)
    }

    #[track_caller]
    fn sample_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let n = self.dof();
        assert!(
            q.len() == n && qd.len() == n && qdd.len() == n,
            "MinJerkReference::sample_into: buffers must have length {n}"
        );
        // The segment that holds `t` (the start times are the running sums
        // of the durations, recomputed here so that no state is kept).
        let mut start = 0.0;
        let mut segment = None;
        if t > 0.0 {
            for (k, &d) in self.durations.iter().enumerate() {
                if t < start + d {
                    segment = Some((k, (t - start) / d, d));
                    break;
                }
                start += d;
            }
        }
        if let Some((k, s, d)) = segment {
            let (p, dp, ddp) = min_jerk(s);
            let (a, b) = (&self.waypoints[k], &self.waypoints[k + 1]);
            for i in 0..n {
                let delta = b[i] - a[i];
                q[i] = a[i] + delta * p;
                qd[i] = delta * dp / d;
                qdd[i] = delta * ddp / (d * d);
            }
            return;
        }
        let hold = if t > 0.0 {
            &self.waypoints[self.waypoints.len() - 1]
        } else {
            &self.waypoints[0]
        };
        q.copy_from_slice(hold);
        qd.fill(0.0);
        qdd.fill(0.0);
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

    fn three_joint_moves() -> MinJerkReference {
        MinJerkReference::new(
            vec![
                vec![0.0, 1.0, -0.5],
                vec![0.8, 1.0, 0.5],
                vec![-0.4, -1.0, 0.5],
                vec![-0.4, -1.0, 0.5],
            ],
            vec![2.0, 1.5, 0.5],
        )
        .unwrap()
    }

    fn sample(r: &MinJerkReference, t: f64) -> [Vec<f64>; 3] {
        let n = r.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        r.sample_into(t, &mut q, &mut qd, &mut qdd);
        [q, qd, qdd]
    }

    /// At every segment boundary `t_k` the reference is at the waypoint at
    /// rest (`q̇ = q̈ = 0`), approached from either side; before the start
    /// and after the end it holds the first and the last waypoint.
    #[test]
    fn min_jerk_is_at_rest_on_each_waypoint_and_continuous_there() {
        let r = three_joint_moves();
        let starts = [0.0, 2.0, 3.5, 4.0];
        for (k, &tk) in starts.iter().enumerate() {
            let [q, qd, qdd] = sample(&r, tk);
            for i in 0..3 {
                assert_relative_eq!(q[i], r.waypoints[k][i], epsilon = 1e-15);
                assert_eq!((qd[i], qdd[i]), (0.0, 0.0), "t = {tk}, joint {i}");
            }
            // Continuity: both one-sided limits tend to the boundary values
            // (q̈ is O(h) near a rest point, q̇ O(h²), q O(h³)).
            for h in [1e-4, -1e-4] {
                let [qh, qdh, qddh] = sample(&r, tk + h);
                for i in 0..3 {
                    assert!((qh[i] - q[i]).abs() < 1e-10, "q at {tk}{h:+}");
                    assert!(qdh[i].abs() < 1e-6, "q̇ at {tk}{h:+}");
                    assert!(qddh[i].abs() < 1e-2, "q̈ at {tk}{h:+}");
                }
            }
        }
        for t in [-1.0, f64::NAN] {
            assert_eq!(
                sample(&r, t),
                [vec![0.0, 1.0, -0.5], vec![0.0; 3], vec![0.0; 3]]
            );
        }
        for t in [4.0, 7.5, f64::INFINITY] {
            assert_eq!(
                sample(&r, t),
                [vec![-0.4, -1.0, 0.5], vec![0.0; 3], vec![0.0; 3]]
            );
        }
        assert_relative_eq!(r.end_time(), 4.0);
    }

    /// The closed-form values inside a segment: the midpoint with the peak
    /// velocity `1.875 Δ/T` and zero acceleration at `s = ½`, the peak
    /// acceleration `(10/√3) Δ/T²` at `s = ½ − √3/6`.
    #[test]
    fn min_jerk_has_the_closed_form_peaks() {
        let r = three_joint_moves();
        // Segment 1: from waypoint 1 to 2 in T = 1.5 s, starting at t = 2.
        let (t0, big_t) = (2.0, 1.5);
        let delta = [-1.2, -2.0, 0.0];
        let [q, qd, qdd] = sample(&r, t0 + 0.5 * big_t);
        for i in 0..3 {
            let mid = 0.5 * (r.waypoints[1][i] + r.waypoints[2][i]);
            assert_relative_eq!(q[i], mid, epsilon = 1e-15);
            assert_relative_eq!(qd[i], 1.875 * delta[i] / big_t, epsilon = 1e-14);
            assert!(qdd[i].abs() < 1e-13);
        }
        let s = 0.5 - 3f64.sqrt() / 6.0;
        let [_, _, qdd] = sample(&r, t0 + s * big_t);
        for i in 0..3 {
            let peak = 10.0 / 3f64.sqrt() * delta[i] / (big_t * big_t);
            assert_relative_eq!(qdd[i], peak, epsilon = 1e-12);
        }
        // Dense sampling never exceeds the closed-form peaks of any segment.
        let segs: Vec<(Vec<f64>, f64)> = (0..3)
            .map(|k| {
                let d: Vec<f64> = (0..3)
                    .map(|i| (r.waypoints[k + 1][i] - r.waypoints[k][i]).abs())
                    .collect();
                (d, r.durations[k])
            })
            .collect();
        for j in 0..=4000 {
            let t = f64::from(j) * 1e-3;
            let [_, qd, qdd] = sample(&r, t);
            for i in 0..3 {
                let vmax = segs
                    .iter()
                    .map(|(d, tk)| 1.875 * d[i] / tk)
                    .fold(0.0, f64::max);
                let amax = segs
                    .iter()
                    .map(|(d, tk)| 10.0 / 3f64.sqrt() * d[i] / (tk * tk))
                    .fold(0.0, f64::max);
                assert!(qd[i].abs() <= vmax * (1.0 + 1e-12), "q̇ at {t}");
                assert!(qdd[i].abs() <= amax * (1.0 + 1e-12), "q̈ at {t}");
            }
        }
    }

    #[test]
    fn min_jerk_derivatives_match_central_differences() {
        let r = three_joint_moves();
        let h = 1e-5;
        for &t in &[0.3, 1.0, 1.999, 2.2, 3.0, 3.7] {
            let [_, qd, qdd] = sample(&r, t);
            let [qp, qdp, _] = sample(&r, t + h);
            let [qm, qdm, _] = sample(&r, t - h);
            for i in 0..3 {
                assert_relative_eq!(qd[i], (qp[i] - qm[i]) / (2.0 * h), epsilon = 1e-8);
                assert_relative_eq!(qdd[i], (qdp[i] - qdm[i]) / (2.0 * h), epsilon = 1e-6);
            }
        }
    }

    #[test]
    fn bad_min_jerk_references_are_rejected() {
        let two = || vec![vec![0.0, 0.0], vec![1.0, 1.0]];
        let err = |w: Vec<Vec<f64>>, d: Vec<f64>| MinJerkReference::new(w, d).unwrap_err();
        assert!(matches!(
            err(vec![vec![0.0]], vec![]),
            ControlError::DimensionMismatch {
                what: "waypoints",
                ..
            }
        ));
        assert!(matches!(
            err(vec![vec![], vec![]], vec![1.0]),
            ControlError::DimensionMismatch {
                what: "waypoints[0]",
                ..
            }
        ));
        let e = err(vec![vec![0.0, 0.0], vec![1.0]], vec![1.0]);
        assert!(
            matches!(&e, ControlError::InvalidParameter { name, .. } if name == "waypoints[1]"),
            "{e}"
        );
        let e = err(vec![vec![0.0, 0.0], vec![1.0, f64::INFINITY]], vec![1.0]);
        assert!(
            matches!(&e, ControlError::InvalidParameter { name, .. } if name == "waypoints[1][1]"),
            "{e}"
        );
        assert!(matches!(
            err(two(), vec![1.0, 1.0]),
            ControlError::DimensionMismatch {
                what: "durations",
                expected: 1,
                got: 2
            }
        ));
        for bad in [0.0, -1.0, f64::NAN] {
            let e = err(two(), vec![bad]);
            assert!(
                matches!(&e, ControlError::InvalidParameter { name, .. } if name == "durations[0]"),
                "{e}"
            );
        }
        assert!(MinJerkReference::new(two(), vec![0.5]).is_ok());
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
