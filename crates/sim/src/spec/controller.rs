//! Controller tables: the one place where a controller of each kind is
//! constructed from its spec ([`ControllerSpec::build`]).

use adaptive_control::{
    AdaptOptions, ComputedTorque, Controller, Gains, InputVector, LearningRates, NeuralController,
    Pd,
};
use fcmac::{
    Approximator, Cmac, CmacSpec, FcmacError, PerOutput, Rbf, RbfSpec, RecurrentCmac,
    RecurrentCmacSpec, Tfcmac, TfcmacSpec,
};
use robot_dynamics::{FrictionModel, RigidBody};
use serde::{Deserialize, Serialize};

use super::keys::{approximator_key, control_key};
use super::{BodyVisitor, ScenarioSpec};
use crate::SimError;

/// Which control law a [`ControllerSpec`] builds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// `τ = K_v α` (`adaptive_control::Pd`).
    Pd,
    /// `τ = f* + K_v α − u_R` with the exact plant model
    /// (`adaptive_control::ComputedTorque`).
    ComputedTorque,
    /// `τ = f̂(X) + K_v α − u_R` with an adaptive approximator
    /// (`adaptive_control::NeuralController`).
    Neural,
}

/// Approximators of a `neural` controller (externally tagged, snake case).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ApproximatorSpec {
    /// TSK fuzzy CMAC (the paper's TFCMAC).
    Tfcmac(TfcmacSpec),
    /// Singleton-weight CMAC.
    Cmac(CmacSpec),
    /// Recurrent CMAC.
    Rcmac(RecurrentCmacSpec),
    /// Gaussian RBF network.
    Rbf(RbfSpec),
}

/// How one approximator serves `n` joints: the paper writes Eqs. (17) and
/// (22)–(24) for one output and leaves the multi-output case open.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MultiOutput {
    /// One network: the receptive fields (means, widths) are shared by the
    /// joints, each joint has its own consequents (the default, and the
    /// reading of Table 1).
    #[default]
    Shared,
    /// A complete single-output network per joint, each with its own means,
    /// widths and consequents ([`fcmac::PerOutput`]), all built from the
    /// same spec (so they start equal and differ as they adapt).
    PerJoint,
}

impl MultiOutput {
    fn is_shared(&self) -> bool {
        *self == Self::Shared
    }
}

/// One controller of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Unique name (`[a-z0-9_-]+`), used by `sim run --controller`.
    pub name: String,
    /// Control law.
    pub kind: ControllerKind,
    /// `K_v`, `Λ`, `μ`.
    pub gains: Gains,
    /// Robust term, projection, leakage, torque limit.
    #[serde(default)]
    pub options: AdaptOptions,
    /// NN input vector (`neural` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<InputVector>,
    /// Learning rates (`neural` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rates: Option<LearningRates>,
    /// The approximator (`neural` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approximator: Option<ApproximatorSpec>,
    /// How the approximator serves the joints (`neural` only).
    #[serde(default, skip_serializing_if = "MultiOutput::is_shared")]
    pub multi_output: MultiOutput,
}

impl ApproximatorSpec {
    /// The table's tag (`tfcmac`, `cmac`, `rcmac`, `rbf`).
    pub fn tag(&self) -> &'static str {
        match self {
            Self::Tfcmac(_) => "tfcmac",
            Self::Cmac(_) => "cmac",
            Self::Rcmac(_) => "rcmac",
            Self::Rbf(_) => "rbf",
        }
    }

    /// Input ranges, one `[lo, hi]` per input.
    pub fn ranges(&self) -> &[[f64; 2]] {
        match self {
            Self::Tfcmac(s) => &s.ranges,
            Self::Cmac(s) => &s.ranges,
            Self::Rcmac(s) => &s.ranges,
            Self::Rbf(s) => &s.ranges,
        }
    }

    /// Input ranges, to change.
    pub fn ranges_mut(&mut self) -> &mut Vec<[f64; 2]> {
        match self {
            Self::Tfcmac(s) => &mut s.ranges,
            Self::Cmac(s) => &mut s.ranges,
            Self::Rcmac(s) => &mut s.ranges,
            Self::Rbf(s) => &mut s.ranges,
        }
    }

    /// Sets the number of outputs (one per joint for a shared network).
    pub fn set_n_outputs(&mut self, n: usize) {
        match self {
            Self::Tfcmac(s) => s.n_outputs = n,
            Self::Cmac(s) => s.n_outputs = n,
            Self::Rcmac(s) => s.n_outputs = n,
            Self::Rbf(s) => s.n_outputs = n,
        }
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        match self {
            Self::Tfcmac(s) => s.n_outputs,
            Self::Cmac(s) => s.n_outputs,
            Self::Rcmac(s) => s.n_outputs,
            Self::Rbf(s) => s.n_outputs,
        }
    }

    /// The neural controller with this approximator; `key` is the
    /// controller's key (`controllers[5]`) for errors.
    fn build_neural(
        &self,
        spec: &ControllerSpec,
        input: InputVector,
        key: &str,
    ) -> Result<Box<dyn Controller + Send>, SimError> {
        let akey = format!("{key}.approximator.{}", self.tag());
        let e = |e| approximator_key(&akey, e);
        let per_joint = spec.multi_output == MultiOutput::PerJoint;
        match self {
            Self::Tfcmac(s) if per_joint => {
                let one = TfcmacSpec {
                    n_outputs: 1,
                    ..s.clone()
                };
                let net = parts(s.n_outputs, || Tfcmac::from_spec(&one)).map_err(e)?;
                neural(net, input, spec, key)
            }
            Self::Cmac(s) if per_joint => {
                let one = CmacSpec {
                    n_outputs: 1,
                    ..s.clone()
                };
                let net = parts(s.n_outputs, || Cmac::from_spec(&one)).map_err(e)?;
                neural(net, input, spec, key)
            }
            Self::Rcmac(s) if per_joint => {
                let one = RecurrentCmacSpec {
                    n_outputs: 1,
                    ..s.clone()
                };
                let net = parts(s.n_outputs, || RecurrentCmac::from_spec(&one)).map_err(e)?;
                neural(net, input, spec, key)
            }
            Self::Rbf(s) if per_joint => {
                let one = RbfSpec {
                    n_outputs: 1,
                    ..s.clone()
                };
                let net = parts(s.n_outputs, || Rbf::from_spec(&one)).map_err(e)?;
                neural(net, input, spec, key)
            }
            Self::Tfcmac(s) => neural(Tfcmac::from_spec(s).map_err(e)?, input, spec, key),
            Self::Cmac(s) => neural(Cmac::from_spec(s).map_err(e)?, input, spec, key),
            Self::Rcmac(s) => neural(RecurrentCmac::from_spec(s).map_err(e)?, input, spec, key),
            Self::Rbf(s) => neural(Rbf::from_spec(s).map_err(e)?, input, spec, key),
        }
    }
}

/// `n` single-output networks from `part`, as one [`PerOutput`].
fn parts<A: Approximator>(
    n: usize,
    part: impl Fn() -> Result<A, FcmacError>,
) -> Result<PerOutput<A>, FcmacError> {
    PerOutput::new((0..n).map(|_| part()).collect::<Result<Vec<_>, _>>()?)
}

fn neural<A: Approximator + Send + 'static>(
    approx: A,
    input: InputVector,
    spec: &ControllerSpec,
    key: &str,
) -> Result<Box<dyn Controller + Send>, SimError> {
    let rates = spec.rates.clone().ok_or_else(|| {
        SimError::invalid(format!("{key}.rates"), "required for kind = \"neural\"")
    })?;
    rates
        .validate(approx.n_rules())
        .map_err(|e| control_key(key, e))?;
    let c = NeuralController::new(
        approx,
        input,
        spec.gains.clone(),
        rates,
        spec.options.clone(),
    )
    .map_err(|e| control_key(key, e))?;
    Ok(Box::new(c))
}

impl ControllerSpec {
    /// Builds this controller (entry `index` of `controllers`) for a plant
    /// with `n` joints; `computed-torque` uses `body` and `friction` as its
    /// exact model. Every check of the controller's values happens here, in
    /// the constructors of `adaptive-control` and `fcmac`; errors name the
    /// key path.
    pub fn build<R>(
        &self,
        index: usize,
        n: usize,
        body: &R,
        friction: &FrictionModel,
    ) -> Result<Box<dyn Controller + Send>, SimError>
    where
        R: RigidBody + Clone + Send + 'static,
        R::Workspace: Send,
    {
        let key = format!("controllers[{index}]");
        self.gains
            .validate()
            .map_err(|e| control_key(&format!("{key}.gains"), e))?;
        if self.gains.dof() != n {
            return Err(SimError::invalid(
                format!("{key}.gains.kv"),
                format!(
                    "needs {n} entries (one per joint), got {}",
                    self.gains.dof()
                ),
            ));
        }
        self.options
            .validate(n)
            .map_err(|e| control_key(&format!("{key}.options"), e))?;
        let only_neural = |what: &str, present: bool| {
            if present {
                Err(SimError::invalid(
                    format!("{key}.{what}"),
                    format!(
                        "only allowed with kind = \"neural\" (this is {:?})",
                        self.kind
                    ),
                ))
            } else {
                Ok(())
            }
        };
        match self.kind {
            ControllerKind::Pd | ControllerKind::ComputedTorque => {
                only_neural("input", self.input.is_some())?;
                only_neural("rates", self.rates.is_some())?;
                only_neural("approximator", self.approximator.is_some())?;
                only_neural("multi_output", !self.multi_output.is_shared())?;
            }
            ControllerKind::Neural => {}
        }
        Ok(match self.kind {
            ControllerKind::Pd => {
                Box::new(Pd::new(self.gains.clone()).map_err(|e| control_key(&key, e))?)
            }
            ControllerKind::ComputedTorque => Box::new(
                ComputedTorque::new(body.clone(), friction.clone(), self.gains.clone())
                    .and_then(|c| c.with_robust(self.options.robust))
                    .map_err(|e| control_key(&key, e))?,
            ),
            ControllerKind::Neural => {
                let input = self.input.unwrap_or_default();
                let approx = self.approximator.as_ref().ok_or_else(|| {
                    SimError::invalid(
                        format!("{key}.approximator"),
                        "required for kind = \"neural\"",
                    )
                })?;
                let akey = format!("{key}.approximator.{}", approx.tag());
                let want_in = input.len(n);
                let n_in = approx.ranges().len();
                if n_in != want_in {
                    return Err(SimError::invalid(
                        format!("{akey}.ranges"),
                        format!(
                            "the input {input:?} has {want_in} entries for {n} joints, but {n_in} ranges are given"
                        ),
                    ));
                }
                if approx.n_outputs() != n {
                    return Err(SimError::invalid(
                        format!("{akey}.n_outputs"),
                        format!(
                            "must equal the number of joints {n}, got {}",
                            approx.n_outputs()
                        ),
                    ));
                }
                approx.build_neural(self, input, &key)?
            }
        })
    }

    /// Builds the controller once on the scenario's own plant, to run every
    /// constructor check.
    pub(super) fn check(&self, index: usize, scn: &ScenarioSpec) -> Result<(), SimError> {
        struct Check<'a> {
            spec: &'a ControllerSpec,
            index: usize,
            n: usize,
            friction: &'a FrictionModel,
        }
        impl BodyVisitor for Check<'_> {
            type Output = Result<(), SimError>;
            fn visit<R>(self, body: &R) -> Self::Output
            where
                R: RigidBody + Clone + Send + 'static,
                R::Workspace: Send,
            {
                self.spec
                    .build(self.index, self.n, body, self.friction)
                    .map(drop)
            }
        }
        scn.plant.model.visit(Check {
            spec: self,
            index,
            n: scn.dof(),
            friction: &scn.plant.friction,
        })
    }
}
