//! The `[faults]` table: faults and uncertainty of a run.
//!
//! A scenario may carry an optional `[faults]` table. Every key is optional;
//! with the table absent (or empty) a run is the nominal one.
//!
//! | key | meaning | default |
//! |---|---|---|
//! | `faults.payload` | a payload change from the first sample `t_k ≥ at`: on a `two_link` plant `{ at = t, m1_factor = s1, m2_factor = s2 }`, the point masses become `m1·s1`, `m2·s2`; on a `chain` or `urdf` plant `{ at = t, mass = m, com = [x, y, z] }`, a point mass of `m` kg at `com` (m, in the tip link's frame; default the frame's origin) joins the last link (`robot_dynamics::SerialChain::with_point_mass`) | none |
//! | `faults.controller_model` | `{ l1_factor, l2_factor, m1_factor, m2_factor }` scale factors of the rigid-body model the `computed-torque` controller uses (plant/model mismatch; `two_link` only; each defaults to `1.0`) | exact model |
//! | `faults.controller_friction` | friction model (`robot_dynamics::FrictionModel`) the `computed-torque` controller uses instead of the plant's | the plant's |
//! | `faults.disturbances` | list of `{ start, duration?, torque = [...], frequency? }`: `τ_d += torque·cos(frequency·(t − start))` on `start ≤ t < start + duration` (a step when `frequency = 0`, a burst when `duration` is finite) | none |
//! | `faults.noise` | `{ q_std = [...], qd_std = [...], seed = 0 }`: zero-mean Gaussian noise on the measured `q`, `q̇` (seeded, reproducible) | none |
//! | `faults.delay_samples` | the controller at `t_k` sees the measurement of `t_{k−d}` (of `t_0` while `k < d`) | `0` |
//! | `faults.torque_limit` | per joint `τ_max,j > 0`: the applied torque is `clamp(τ_j, −τ_max,j, τ_max,j)`; saturated samples are counted | none |
//! | `faults.error_bound` | stop the run when `max_j |e_j(t_k)| > bound` (rad) | none |
//!
//!
//! The sample loop that injects them is [`crate::engine::simulate_faulted`];
//! the build layer (`Experiment`) makes the faulted plant and controller
//! from this table.

use robot_dynamics::{Friction, FrictionModel, Model, SerialChain, TwoLinkArm};
use serde::{Deserialize, Serialize};

use super::ModelSpec;
use super::keys::dynamics_key;
use crate::SimError;
use crate::engine::{DisturbanceEvent, LoopFaults, NoiseSpec};

/// The optional `[faults]` table of a scenario (see the module docs).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// Payload change of the plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadChange>,
    /// Scale factors of the model the `computed-torque` controller uses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_model: Option<ModelScale>,
    /// Friction model the `computed-torque` controller uses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_friction: Option<FrictionModel>,
    /// Extra disturbance steps and bursts.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub disturbances: Vec<DisturbanceEvent>,
    /// Measurement noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseSpec>,
    /// Measurement delay in samples.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub delay_samples: usize,
    /// Actuator torque limits per joint (N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<Vec<f64>>,
    /// Stop when `max_j |e_j| > error_bound` (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_bound: Option<f64>,
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

impl FaultSpec {
    /// True when no fault is configured (the run is the nominal one).
    pub fn is_empty(&self) -> bool {
        self == &Self::default()
    }
}

/// A step change of the plant's masses at time `at`: the two-link arm's
/// point masses scaled (`m1_factor`, `m2_factor`), or a point mass added to
/// a chain's last link (`mass`, `com`). Which keys apply depends on the
/// plant; the others must keep their defaults (checked with the scenario).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadChange {
    /// Time of the change (s); applies from the first sample `t_k ≥ at`.
    pub at: f64,
    /// Factor on `m1` (key `m1_factor`; `m1` is read as its former
    /// name). Default `1.0`. Two-link plants only.
    #[serde(default = "one", rename = "m1_factor", alias = "m1")]
    pub m1: f64,
    /// Factor on `m2` (key `m2_factor`; `m2` is read as its former
    /// name). Default `1.0`. Two-link plants only.
    #[serde(default = "one", rename = "m2_factor", alias = "m2")]
    pub m2: f64,
    /// The point mass joining a chain's last link (kg). Default `0`.
    /// Chain and URDF plants only.
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub mass: f64,
    /// Where that mass sits, in the last link's frame (m). Default the
    /// frame's origin.
    #[serde(default, skip_serializing_if = "is_origin")]
    pub com: [f64; 3],
}

fn is_zero_f64(v: &f64) -> bool {
    *v == 0.0
}

fn is_origin(v: &[f64; 3]) -> bool {
    v.iter().all(|&x| x == 0.0)
}

impl PayloadChange {
    /// The change of a chain or URDF plant: a point mass of `mass` kg at
    /// `com` (m, in the last link's frame) from `at` s; the two-link factors
    /// at their defaults.
    ///
    /// ```
    /// let p = sim::spec::PayloadChange::point_mass(5.0, 1.5, [0.0, 0.0, 0.21]);
    /// assert_eq!((p.m1, p.m2, p.mass), (1.0, 1.0, 1.5));
    /// ```
    pub fn point_mass(at: f64, mass: f64, com: [f64; 3]) -> Self {
        Self {
            at,
            m1: 1.0,
            m2: 1.0,
            mass,
            com,
        }
    }

    /// `chain` after the change: the point mass on its last link, as the
    /// plant of a run carries it from `at` on.
    ///
    /// # Errors
    ///
    /// [`SimError::InvalidScenario`] under `faults.payload` when the chain
    /// refuses the composite body (`robot_dynamics::SerialChain::with_point_mass`).
    pub fn loaded(&self, chain: &SerialChain) -> Result<SerialChain, SimError> {
        chain
            .with_point_mass(chain.dof() - 1, self.mass, self.com)
            .map_err(|e| dynamics_key("faults.payload", e))
    }
}

/// Scale factors of a two-link model's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelScale {
    /// Factor on `l1` (key `l1_factor`; `l1` is read as its former
    /// name). Default `1.0`.
    #[serde(default = "one", rename = "l1_factor", alias = "l1")]
    pub l1: f64,
    /// Factor on `l2` (key `l2_factor`; `l2` is read as its former
    /// name). Default `1.0`.
    #[serde(default = "one", rename = "l2_factor", alias = "l2")]
    pub l2: f64,
    /// Factor on `m1` (key `m1_factor`; `m1` is read as its former
    /// name). Default `1.0`.
    #[serde(default = "one", rename = "m1_factor", alias = "m1")]
    pub m1: f64,
    /// Factor on `m2` (key `m2_factor`; `m2` is read as its former
    /// name). Default `1.0`.
    #[serde(default = "one", rename = "m2_factor", alias = "m2")]
    pub m2: f64,
}

fn one() -> f64 {
    1.0
}

impl FaultSpec {
    /// What the sample loop injects: noise, delay, torque limit, error bound.
    pub fn loop_faults(&self) -> LoopFaults {
        LoopFaults {
            noise: self.noise.clone(),
            delay_samples: self.delay_samples,
            torque_limit: self.torque_limit.clone(),
            error_bound: self.error_bound,
        }
    }
}

impl ModelScale {
    /// The two-link arm with these factors applied (gravity unchanged).
    pub fn apply(&self, arm: &TwoLinkArm) -> TwoLinkArm {
        TwoLinkArm {
            l1: arm.l1 * self.l1,
            l2: arm.l2 * self.l2,
            m1: arm.m1 * self.m1,
            m2: arm.m2 * self.m2,
            g: arm.g,
        }
    }
}

/// Checks the `[faults]` table against a plant with `n` joints; errors name
/// the key path.
pub(crate) fn validate(f: &FaultSpec, model: &ModelSpec, intervals: usize) -> Result<(), SimError> {
    let n = model.dof();
    let two_link = matches!(model, ModelSpec::TwoLink(_));
    let pos = |key: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(SimError::invalid(
                key,
                format!("must be finite and positive, got {v}"),
            ))
        }
    };
    let len = |key: &str, v: &[f64], allow_empty: bool| {
        if v.len() == n || (allow_empty && v.is_empty()) {
            Ok(())
        } else {
            Err(SimError::invalid(
                key,
                format!("needs {n} entries (one per joint), got {}", v.len()),
            ))
        }
    };
    if let Some(p) = &f.payload {
        if !(p.at.is_finite() && p.at >= 0.0) {
            return Err(SimError::invalid(
                "faults.payload.at",
                format!("must be finite and non-negative, got {}", p.at),
            ));
        }
        pos("faults.payload.m1_factor", p.m1)?;
        pos("faults.payload.m2_factor", p.m2)?;
        if !(p.mass.is_finite() && p.mass >= 0.0) {
            return Err(SimError::invalid(
                "faults.payload.mass",
                format!("must be finite and non-negative, got {}", p.mass),
            ));
        }
        if let Some(i) = p.com.iter().position(|c| !c.is_finite()) {
            return Err(SimError::invalid(
                format!("faults.payload.com[{i}]"),
                format!("must be finite, got {}", p.com[i]),
            ));
        }
        // Exact: a key left at its default (written or not) is unused.
        #[allow(clippy::float_cmp, reason = "the defaults 0 and 1 are exact")]
        let unused = if two_link {
            [("mass", p.mass != 0.0), ("com", !is_origin(&p.com))]
                .into_iter()
                .find(|(_, set)| *set)
                .map(|(k, _)| (k, "is for chain and URDF plants; on a two_link plant scale its masses with m1_factor and m2_factor"))
        } else {
            [("m1_factor", p.m1 != 1.0), ("m2_factor", p.m2 != 1.0)]
                .into_iter()
                .find(|(_, set)| *set)
                .map(|(k, _)| (k, "is for two_link plants; on a chain or URDF plant add a point mass with mass and com"))
        };
        if let Some((key, why)) = unused {
            return Err(SimError::invalid(format!("faults.payload.{key}"), why));
        }
        if let Some(chain) = model.chain() {
            p.loaded(chain)?;
        }
    }
    if let Some(m) = &f.controller_model {
        if !two_link {
            return Err(SimError::invalid(
                "faults.controller_model",
                "needs a plant.model.two_link plant",
            ));
        }
        pos("faults.controller_model.l1_factor", m.l1)?;
        pos("faults.controller_model.l2_factor", m.l2)?;
        pos("faults.controller_model.m1_factor", m.m1)?;
        pos("faults.controller_model.m2_factor", m.m2)?;
    }
    if let Some(fr) = &f.controller_friction {
        let z = vec![0.0; n];
        let mut out = vec![0.0; n];
        fr.friction_into(&z, &mut out)
            .map_err(|e| dynamics_key("faults.controller_friction", e))?;
    }
    for (i, e) in f.disturbances.iter().enumerate() {
        let key = format!("faults.disturbances[{i}]");
        if !(e.start.is_finite() && e.start >= 0.0) {
            return Err(SimError::invalid(
                format!("{key}.start"),
                format!("must be finite and non-negative, got {}", e.start),
            ));
        }
        if let Some(d) = e.duration {
            pos(&format!("{key}.duration"), d)?;
        }
        if !e.frequency.is_finite() {
            return Err(SimError::invalid(
                format!("{key}.frequency"),
                "must be finite",
            ));
        }
        len(&format!("{key}.torque"), &e.torque, false)?;
        finite_all(&format!("{key}.torque"), &e.torque)?;
    }
    if let Some(ns) = &f.noise {
        for (k, v) in [
            ("faults.noise.q_std", &ns.q_std),
            ("faults.noise.qd_std", &ns.qd_std),
        ] {
            len(k, v, true)?;
            if let Some(j) = v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(SimError::invalid(
                    format!("{k}[{j}]"),
                    format!("must be finite and non-negative, got {}", v[j]),
                ));
            }
        }
    }
    if f.delay_samples > intervals {
        return Err(SimError::invalid(
            "faults.delay_samples",
            format!(
                "{} exceeds the run's {intervals} intervals",
                f.delay_samples
            ),
        ));
    }
    if let Some(l) = &f.torque_limit {
        len("faults.torque_limit", l, false)?;
        for (j, v) in l.iter().enumerate() {
            pos(&format!("faults.torque_limit[{j}]"), *v)?;
        }
    }
    if let Some(b) = f.error_bound {
        pos("faults.error_bound", b)?;
    }
    Ok(())
}

fn finite_all(key: &str, v: &[f64]) -> Result<(), SimError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(j) => Err(SimError::invalid(
            format!("{key}[{j}]"),
            format!("must be finite, got {}", v[j]),
        )),
        None => Ok(()),
    }
}
