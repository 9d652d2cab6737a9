//! Scenario files (TOML): everything a closed-loop run needs.
//!
//! Unknown keys are errors, wrong types are errors, and every value is
//! range-checked by [`Scenario::validate`]; each error names the dotted key
//! path (`controllers[5].rates.consequents`, `integrator.rtol`,
//! `plant.friction.coulomb.c[1]`) and the reason.
//!
//! # Schema and defaults
//!
//! This table is the one place where defaults are documented. A key without
//! a default is required.
//!
//! | key | meaning | default |
//! |---|---|---|
//! | `description` | free text | `""` |
//! | `duration` | simulated time `t_end` (s), a multiple of `sample_time` | `10.0` |
//! | `sample_time` | controller period `T_s` (s) | `0.001` |
//! | `integrator` | the plant integrator; without the table, `{ method = "rk4", substeps = 1 }` | RK4, 1 substep |
//! | `integrator.method` | `"rk4"` or `"dormand-prince"` | required in the table |
//! | `integrator.substeps` | RK4 steps per `T_s` (≥ 1) | required with `"rk4"` |
//! | `integrator.rtol`, `.atol`, `.max_steps` | Dormand–Prince tolerances (> 0) and step cap (≥ 1) | required with `"dormand-prince"` |
//! | `plant.model` | `{ two_link = { l1, l2, m1, m2, g } }` or `{ chain = { joints, links, gravity } }` (`robot_dynamics::ChainSpec`) | required |
//! | `plant.friction` | `robot_dynamics::FrictionModel`: `"none"`, `{ coulomb = { c = [...] } }`, `{ viscous = { b = [...] } }`, `{ smooth_coulomb = {...} }`, `{ sum = [...] }` | `"none"` |
//! | `plant.disturbance` | `"none"` or `{ sine = { amplitude, frequency, phase?, offset? } }` | `"none"` |
//! | `reference` | `{ sine = { amplitude, frequency, phase, offset } }` (`adaptive_control::SineReference`) | required |
//! | `initial_state.q`, `.qd` | plant's `q(0)`, `q̇(0)` | required |
//! | `metrics.settling_time` | start of the max-error window (s) | `1.0` |
//! | `metrics.band` | convergence band on `max_j |e_j|` (rad) | `0.005` |
//! | `controllers[i].name` | unique name, `[a-z0-9_-]+` | required |
//! | `controllers[i].kind` | `"pd"`, `"computed-torque"`, `"neural"` | required |
//! | `controllers[i].gains` | `adaptive_control::Gains`: `kv`, `lambda`, `mu` | required |
//! | `controllers[i].options` | `adaptive_control::AdaptOptions` (robust term, projection, leakage, torque limit); `computed-torque` uses only `robust` | all off, robust `"sign"` |
//! | `controllers[i].input` | NN input `"lewis"` (`[e, ė, q_d, q̇_d, q̈_d]`) or `"state"` (`[q, q̇]`); `neural` only | `"lewis"` |
//! | `controllers[i].rates` | `adaptive_control::LearningRates`; `neural` only | required for `neural` |
//! | `faults` | faults and uncertainty: payload change, model mismatch, disturbance steps and bursts, noise, delay, torque limits, error bound (table in [`crate::faults`]) | none (nominal run) |
//! | `sweep` | Monte Carlo distributions for `sim sweep` (see [`crate::sweep`]) | none |
//! | `controllers[i].approximator` | `{ tfcmac = {...} }`, `{ cmac = {...} }`, `{ rcmac = {...} }`, `{ rbf = {...} }` (the `fcmac` specs); `neural` only | required for `neural` |
//!
//! The `computed-torque` controller uses the exact plant model (rigid body
//! and friction, not the disturbance): it is the upper bracket of the
//! comparison.

use std::path::Path;

use adaptive_control::{
    AdaptOptions, ControlError, Gains, InputVector, LearningRates, SineReference,
};
use fcmac::{CmacSpec, FcmacError, RbfSpec, RecurrentCmacSpec, TfcmacSpec};
use robot_dynamics::{DynamicsError, FrictionModel, Model, SerialChain, TwoLinkArm};
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::closed_loop::Integrator;
use crate::metrics::MetricsSpec;
use crate::plant::DisturbanceModel;

/// A complete closed-loop scenario. Fields are public so that tools can vary
/// them programmatically; call [`Scenario::validate`] after changing them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Simulated time (s).
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// Controller sample time `T_s` (s).
    #[serde(default = "default_sample_time")]
    pub sample_time: f64,
    /// Plant integrator between samples.
    #[serde(default)]
    pub integrator: Integrator,
    /// The plant.
    pub plant: PlantSpec,
    /// The desired trajectory.
    pub reference: ReferenceSpec,
    /// The plant's initial state.
    pub initial_state: InitialState,
    /// Thresholds of the metrics.
    #[serde(default)]
    pub metrics: MetricsSpec,
    /// The controllers to run, each on the same plant and reference.
    pub controllers: Vec<ControllerSpec>,
    /// Faults and uncertainty (`[faults]`, see [`crate::faults`]); absent
    /// means the nominal run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faults: Option<crate::faults::FaultSpec>,
    /// Monte Carlo distributions (`[sweep]`, see [`crate::sweep`]); used only
    /// by `sim sweep`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<crate::sweep::SweepSpec>,
}

fn default_duration() -> f64 {
    10.0
}
fn default_sample_time() -> f64 {
    1e-3
}

/// The plant: rigid-body model, friction and disturbance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Rigid-body model.
    pub model: ModelSpec,
    /// Joint friction `F(q̇)`.
    #[serde(default = "no_friction")]
    pub friction: FrictionModel,
    /// External disturbance `τ_d(t)`.
    #[serde(default = "no_disturbance")]
    pub disturbance: DisturbanceModel,
}

fn no_friction() -> FrictionModel {
    FrictionModel::None
}
fn no_disturbance() -> DisturbanceModel {
    DisturbanceModel::None
}

/// Rigid-body models (externally tagged, snake case).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum ModelSpec {
    /// The closed-form two-link arm of Eq. (29).
    TwoLink(TwoLinkArm),
    /// A generic serial chain (`robot_dynamics::ChainSpec`: `joints`,
    /// `links`, `gravity`), validated when parsed.
    Chain(SerialChain),
}

impl ModelSpec {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        match self {
            Self::TwoLink(a) => a.dof(),
            Self::Chain(c) => c.dof(),
        }
    }
}

/// Reference trajectories (externally tagged, snake case).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum ReferenceSpec {
    /// Sinusoid per joint, Eqs. (32)–(33).
    Sine(SineReference),
}

/// The plant's initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// `q(0)` (rad).
    pub q: Vec<f64>,
    /// `q̇(0)` (rad/s).
    pub qd: Vec<f64>,
}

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
}

impl Scenario {
    /// Parses and validates a scenario from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, SimError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| parse_error(text, &e))?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file. A file that is missing
    /// or cannot be read is [`SimError::Input`] (bad input, like a malformed
    /// file).
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::input(path, e))?;
        Self::from_toml_str(&text)
    }

    /// Serialises the scenario back to TOML (comments are not kept).
    pub fn to_toml_string(&self) -> Result<String, SimError> {
        Ok(toml::to_string(self)?)
    }

    /// The controller names, in file order.
    pub fn controller_names(&self) -> Vec<String> {
        self.controllers.iter().map(|c| c.name.clone()).collect()
    }

    /// The controller called `name`.
    pub fn controller(&self, name: &str) -> Result<&ControllerSpec, SimError> {
        self.controllers
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| SimError::UnknownController {
                name: name.to_owned(),
                available: self.controller_names(),
            })
    }

    /// Number of joints (from the plant model).
    pub fn dof(&self) -> usize {
        self.plant.model.dof()
    }

    /// Checks every value and the consistency of the whole scenario (dof of
    /// every part, timing, unique controller names); every controller is
    /// built once to run its own checks. Errors name the key path.
    pub fn validate(&self) -> Result<(), SimError> {
        let n = self.dof();
        positive_finite("duration", self.duration)?;
        positive_finite("sample_time", self.sample_time)?;
        let ratio = self.duration / self.sample_time;
        if (ratio - ratio.round()).abs() > 1e-6 * ratio.max(1.0) {
            return Err(SimError::invalid(
                "duration",
                format!(
                    "must be a whole multiple of sample_time = {}",
                    self.sample_time
                ),
            ));
        }
        if ratio.round() > 1e8 {
            return Err(SimError::invalid(
                "duration",
                "more than 10⁸ controller samples; shorten the run or raise sample_time",
            ));
        }
        match self.integrator {
            Integrator::Rk4 { substeps } => {
                if substeps == 0 {
                    return Err(SimError::invalid(
                        "integrator.substeps",
                        "must be at least 1",
                    ));
                }
            }
            Integrator::DormandPrince {
                rtol,
                atol,
                max_steps,
            } => {
                positive_finite("integrator.rtol", rtol)?;
                positive_finite("integrator.atol", atol)?;
                if max_steps == 0 {
                    return Err(SimError::invalid(
                        "integrator.max_steps",
                        "must be at least 1",
                    ));
                }
            }
        }
        match &self.plant.model {
            ModelSpec::TwoLink(arm) => arm
                .validate()
                .map_err(|e| dynamics_key("plant.model.two_link", e))?,
            // Validated by its constructor when parsed; fields are private.
            ModelSpec::Chain(_) => {}
        }
        friction_lengths(&self.plant.friction, "plant.friction", n)?;
        let fr = vec![0.0; n];
        let mut out = vec![0.0; n];
        {
            use robot_dynamics::Friction;
            self.plant
                .friction
                .friction_into(&fr, &mut out)
                .map_err(|e| dynamics_key("plant.friction", e))?;
        }
        match &self.plant.disturbance {
            DisturbanceModel::None => {}
            DisturbanceModel::Sine(s) => s.validate(n).map_err(|e| match e {
                SimError::InvalidScenario { key, reason } => {
                    SimError::invalid(format!("plant.disturbance.sine.{key}"), reason)
                }
                other => other,
            })?,
        }
        match &self.reference {
            ReferenceSpec::Sine(r) => {
                r.validate().map_err(|e| control_key("reference.sine", e))?;
                if r.amplitude.len() != n {
                    return Err(SimError::invalid(
                        "reference.sine.amplitude",
                        format!(
                            "needs {n} entries (one per joint), got {}",
                            r.amplitude.len()
                        ),
                    ));
                }
            }
        }
        for (name, v) in [
            ("initial_state.q", &self.initial_state.q),
            ("initial_state.qd", &self.initial_state.qd),
        ] {
            if v.len() != n {
                return Err(SimError::invalid(
                    name,
                    format!("needs {n} entries (one per joint), got {}", v.len()),
                ));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(SimError::invalid(
                    format!("{name}[{i}]"),
                    format!("must be finite, got {}", v[i]),
                ));
            }
        }
        if !(self.metrics.settling_time.is_finite() && self.metrics.settling_time >= 0.0) {
            return Err(SimError::invalid(
                "metrics.settling_time",
                "must be finite and non-negative",
            ));
        }
        positive_finite("metrics.band", self.metrics.band)?;
        if self.controllers.is_empty() {
            return Err(SimError::invalid(
                "controllers",
                "at least one controller is required",
            ));
        }
        for (i, c) in self.controllers.iter().enumerate() {
            let key = format!("controllers[{i}]");
            if c.name.is_empty()
                || !c
                    .name
                    .bytes()
                    .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-' || b == b'_')
            {
                return Err(SimError::invalid(
                    format!("{key}.name"),
                    format!(
                        "`{}` must be non-empty and use only a-z, 0-9, `-`, `_`",
                        c.name
                    ),
                ));
            }
            if let Some(j) = self.controllers[..i].iter().position(|o| o.name == c.name) {
                return Err(SimError::invalid(
                    format!("{key}.name"),
                    format!("`{}` is already used by controllers[{j}]", c.name),
                ));
            }
            crate::runner::check_controller(self, i)?;
        }
        if let Some(f) = &self.faults {
            crate::faults::validate(f, self)?;
        }
        if let Some(sw) = &self.sweep {
            crate::sweep::validate(sw, self)?;
        }
        Ok(())
    }
}

/// Checks that every coefficient vector of a friction model has one entry
/// per joint, naming its key (`plant.friction.sum[1].viscous.b`).
fn friction_lengths(f: &FrictionModel, key: &str, n: usize) -> Result<(), SimError> {
    let check = |what: &str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(SimError::invalid(
                format!("{key}.{what}"),
                format!("needs {n} entries (one per joint), got {len}"),
            ))
        }
    };
    match f {
        FrictionModel::Coulomb(c) => check("coulomb.c", c.coefficients().len()),
        FrictionModel::Viscous(v) => check("viscous.b", v.coefficients().len()),
        FrictionModel::SmoothCoulomb(c) => check("smooth_coulomb.c", c.coefficients().len()),
        FrictionModel::Sum(terms) => terms
            .iter()
            .enumerate()
            .try_for_each(|(i, t)| friction_lengths(t, &format!("{key}.sum[{i}]"), n)),
        // `None`, and any model added upstream later: checked by evaluation.
        _ => Ok(()),
    }
}

fn positive_finite(key: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(
            key,
            format!("must be finite and positive, got {v}"),
        ))
    }
}

/// Maps a plant-construction error onto a key under `prefix`.
pub(crate) fn dynamics_key(prefix: &str, e: DynamicsError) -> SimError {
    match &e {
        DynamicsError::InvalidParameter {
            name,
            reason,
            value,
        } => SimError::invalid(
            format!("{prefix}.{name}"),
            format!("{reason} (got {value})"),
        ),
        _ => SimError::invalid(prefix, e.to_string()),
    }
}

/// Maps a controller-construction error onto a key under `prefix`.
pub(crate) fn control_key(prefix: &str, e: ControlError) -> SimError {
    match &e {
        ControlError::InvalidParameter {
            name,
            reason,
            value,
        } => SimError::invalid(
            format!("{prefix}.{name}"),
            format!("{reason} (got {value})"),
        ),
        ControlError::DimensionMismatch {
            what,
            expected,
            got,
        } => SimError::invalid(
            format!("{prefix}.{what}"),
            format!("needs {expected} entries, got {got}"),
        ),
        ControlError::NonFinite { what, index, value } => SimError::invalid(
            format!("{prefix}.{what}[{index}]"),
            format!("must be finite, got {value}"),
        ),
        ControlError::Approximator(f) => approximator_key(prefix, f.clone()),
        _ => SimError::invalid(prefix, e.to_string()),
    }
}

/// Maps an approximator-construction error onto a key under `prefix`.
pub(crate) fn approximator_key(prefix: &str, e: FcmacError) -> SimError {
    match &e {
        FcmacError::InvalidSpec {
            field,
            value,
            reason,
        } => SimError::invalid(
            format!("{prefix}.{field}"),
            format!("{reason} (got {value})"),
        ),
        _ => SimError::invalid(prefix, e.to_string()),
    }
}

/// Turns a TOML error into [`SimError::ScenarioParse`] with the key path at
/// the error's position, refined to the offending key inside the table when
/// the parser could only point at the table (see [`refine`]).
fn parse_error(text: &str, e: &toml::de::Error) -> SimError {
    let message = e.message().trim().to_owned();
    let (line, column, key) = match e.span() {
        Some(span) => {
            let entries = entries(text).unwrap_or_default();
            match key_path_at(&entries, span.start) {
                Some(key) => {
                    let (key, at) = refine(&entries, &key, &message)
                        .map_or((key, span.start), |(k, at)| (k, at));
                    let (l, c) = line_column(text, at);
                    (l, c, Some(key))
                }
                None => {
                    let (l, c) = line_column(text, span.start);
                    (l, c, None)
                }
            }
        }
        None => (0, 0, None),
    };
    SimError::ScenarioParse {
        key,
        line,
        column,
        message,
    }
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |p| before.len() - p - 1)
        + 1;
    (line, column)
}

/// What a key or value of the document is, as far as error messages need.
#[derive(Debug, Clone, PartialEq)]
enum Leaf {
    /// A key (its span is the key's text).
    Key,
    Str(String),
    Int(Option<i128>),
    Float(Option<f64>),
    Bool(bool),
    Array,
    Table,
    Other,
}

/// One key or value of the document: its span, dotted path and kind.
#[derive(Debug, Clone)]
struct Entry {
    span: std::ops::Range<usize>,
    path: String,
    leaf: Leaf,
}

/// Every key and value of the document, in document order (`None` when
/// the text is not TOML at all).
fn entries(text: &str) -> Option<Vec<Entry>> {
    let doc = toml::de::DeTable::parse(text).ok()?;
    let mut out = Vec::new();
    collect_table(doc.get_ref(), "", &mut out);
    Some(out)
}

/// The dotted key path of the innermost key or value whose source span
/// contains `offset` (or, failing that, the last one that starts before it).
fn key_path_at(entries: &[Entry], offset: usize) -> Option<String> {
    let containing = entries
        .iter()
        .filter(|e| e.span.start <= offset && offset < e.span.end.max(e.span.start + 1))
        .min_by_key(|e| e.span.end - e.span.start);
    let chosen = containing.or_else(|| {
        entries
            .iter()
            .filter(|e| e.span.start <= offset)
            .max_by_key(|e| (e.span.start, std::cmp::Reverse(e.span.end)))
    })?;
    Some(chosen.path.clone())
}

/// The first `` `quoted` `` word of a message.
fn first_quoted(message: &str) -> Option<&str> {
    let rest = &message[message.find('`')? + 1..];
    Some(&rest[..rest.find('`')?])
}

/// Does `leaf` render as serde's `Unexpected` text `what` (`string "x"`,
/// ``integer `-1` ``, ``floating point `1.5` ``, ``boolean `true` ``,
/// `sequence`, `map`)?
fn renders_as(leaf: &Leaf, what: &str) -> bool {
    let quoted = || first_quoted(what).unwrap_or_default();
    match leaf {
        Leaf::Str(s) => what == format!("string {s:?}"),
        Leaf::Int(i) => {
            what.starts_with("integer ") && i.is_some() && quoted().parse::<i128>().ok() == *i
        }
        Leaf::Float(f) => {
            what.starts_with("floating point ")
                && match (f, quoted().parse::<f64>()) {
                    (Some(a), Ok(b)) => a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    _ => false,
                }
        }
        Leaf::Bool(b) => what == format!("boolean `{b}`"),
        Leaf::Array => what == "sequence",
        Leaf::Table => what == "map",
        Leaf::Key | Leaf::Other => false,
    }
}

/// Refines an error reported at the table `key` to the key inside it that
/// the message is about, with that key's position. Tables the TOML
/// deserialiser only sees as a whole (internally tagged enums such as
/// `[integrator]`, upstream types validated while they are deserialised such
/// as `plant.friction`) report their errors at the table; the message then
/// names the key (`unknown field`, `missing field`, a parameter name in
/// backquotes) or shows the offending value (`invalid type: string "x"`),
/// which identifies it when exactly one key under the table fits.
fn refine(entries: &[Entry], key: &str, message: &str) -> Option<(String, usize)> {
    let under = |e: &&Entry| {
        e.path.len() > key.len()
            && e.path.starts_with(key)
            && matches!(e.path.as_bytes()[key.len()], b'.' | b'[')
    };
    let unique = |matches: &mut dyn Iterator<Item = &Entry>| -> Option<(String, usize)> {
        let mut found: Option<&Entry> = None;
        for e in matches {
            match found {
                Some(f) if f.path != e.path => return None,
                Some(_) => {}
                None => found = Some(e),
            }
        }
        found.map(|e| (e.path.clone(), e.span.start))
    };
    if let Some(rest) = message.strip_prefix("unknown field ") {
        let name = first_quoted(rest)?;
        let last = |p: &str| p.rsplit('.').next().map(str::to_owned);
        return unique(
            &mut entries
                .iter()
                .filter(under)
                .filter(|e| last(&e.path).as_deref() == Some(name)),
        );
    }
    if let Some(rest) = message.strip_prefix("missing field ") {
        let name = first_quoted(rest)?;
        let table = entries
            .iter()
            .find(|e| e.path == key && e.leaf == Leaf::Table)?;
        return Some((format!("{key}.{name}"), table.span.start));
    }
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some(rest) = message.strip_prefix(prefix) {
            let what = rest.split(", expected").next().unwrap_or(rest);
            return unique(
                &mut entries
                    .iter()
                    .filter(under)
                    .filter(|e| renders_as(&e.leaf, what)),
            );
        }
    }
    // A validating deserialiser names the parameter: `c[1]`, `links[0].mass`.
    let name = first_quoted(message)?;
    let tail = format!(".{name}");
    unique(
        &mut entries
            .iter()
            .filter(under)
            .filter(|e| e.path.ends_with(&tail)),
    )
}

fn collect_table(table: &toml::de::DeTable<'_>, prefix: &str, out: &mut Vec<Entry>) {
    for (k, v) in table.iter() {
        let path = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        out.push(Entry {
            span: k.span(),
            path: path.clone(),
            leaf: Leaf::Key,
        });
        collect_value(v, &path, out);
    }
}

fn collect_value(v: &toml::Spanned<toml::de::DeValue<'_>>, path: &str, out: &mut Vec<Entry>) {
    use toml::de::DeValue;
    let leaf = match v.get_ref() {
        DeValue::String(s) => Leaf::Str(s.to_string()),
        DeValue::Integer(i) => Leaf::Int(i128::from_str_radix(i.as_str(), i.radix()).ok()),
        DeValue::Float(f) => Leaf::Float(f.as_str().parse().ok()),
        DeValue::Boolean(b) => Leaf::Bool(*b),
        DeValue::Array(_) => Leaf::Array,
        DeValue::Table(_) => Leaf::Table,
        _ => Leaf::Other,
    };
    out.push(Entry {
        span: v.span(),
        path: path.to_owned(),
        leaf,
    });
    match v.get_ref() {
        DeValue::Table(t) => collect_table(t, path, out),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                collect_value(item, &format!("{path}[{i}]"), out);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "tests check exact (bit-identical) values on purpose"
)]
mod tests {
    use super::*;

    const PAPER: &str = include_str!("../scenarios/paper.toml");

    /// Inserts `line` after the first line of `text` that starts with `prefix`.
    fn insert_after(text: &str, prefix: &str, line: &str) -> String {
        let mut out = String::new();
        let mut done = false;
        for l in text.lines() {
            out.push_str(l);
            out.push('\n');
            if !done && l.starts_with(prefix) {
                out.push_str(line);
                out.push('\n');
                done = true;
            }
        }
        assert!(done, "no line starts with {prefix}");
        out
    }

    fn parse_err(text: &str) -> SimError {
        Scenario::from_toml_str(text).expect_err("must be rejected")
    }

    /// Asserts that `text` is rejected with an error naming `key` (a prefix
    /// match on the reported key path) and whose message contains `reason`.
    #[track_caller]
    fn assert_rejected(text: &str, key: &str, reason: &str) {
        let err = parse_err(text);
        let (k, msg) = match &err {
            SimError::ScenarioParse { key, message, .. } => {
                (key.clone().unwrap_or_default(), message.clone())
            }
            SimError::InvalidScenario { key, reason } => (key.clone(), reason.clone()),
            other => panic!("unexpected error kind: {other:?}"),
        };
        assert!(
            k.starts_with(key),
            "key `{k}` does not start with `{key}` ({err})"
        );
        assert!(msg.contains(reason), "message `{msg}` lacks `{reason}`");
        assert_eq!(err.exit_code(), 2);
    }

    #[test]
    fn paper_scenario_parses_with_the_papers_values() {
        let s = Scenario::from_toml_str(PAPER).unwrap();
        assert_eq!(
            s.controller_names(),
            ["pd", "computed-torque", "rbf", "cmac", "rcmac", "tfcmac"]
        );
        assert_eq!(s.dof(), 2);
        assert_eq!(s.plant.model, ModelSpec::TwoLink(TwoLinkArm::paper()));
        assert_eq!(s.initial_state.q, [0.09, -0.09]);
        for c in &s.controllers {
            assert_eq!(c.gains, Gains::paper(), "{}", c.name);
        }
        assert_eq!(s.duration, 10.0);
        assert_eq!(s.sample_time, 1e-3);
    }

    #[test]
    fn toml_round_trip() {
        let s = Scenario::from_toml_str(PAPER).unwrap();
        let text = s.to_toml_string().unwrap();
        let back = Scenario::from_toml_str(&text).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn defaults_apply() {
        let minimal = r#"
[plant.model.two_link]
l1 = 1.0
l2 = 1.0
m1 = 0.8
m2 = 2.3
g = 9.8
[reference.sine]
amplitude = [0.1, 0.1]
frequency = [1.0, 1.0]
phase = [0.0, 0.0]
offset = [0.0, 0.0]
[initial_state]
q = [0.0, 0.0]
qd = [0.0, 0.0]
[[controllers]]
name = "pd"
kind = "pd"
gains = { kv = [20.0, 20.0], lambda = [40.0, 40.0], mu = 0.3 }
"#;
        let s = Scenario::from_toml_str(minimal).unwrap();
        assert_eq!(s.duration, 10.0);
        assert_eq!(s.sample_time, 1e-3);
        assert_eq!(s.integrator, Integrator::Rk4 { substeps: 1 });
        assert_eq!(s.plant.friction, FrictionModel::None);
        assert_eq!(s.plant.disturbance, DisturbanceModel::None);
        assert_eq!(s.metrics, MetricsSpec::default());
    }

    #[test]
    fn unknown_keys_name_their_path() {
        assert_rejected(
            &PAPER.replace("duration = 10.0", "durashun = 10.0"),
            "durashun",
            "unknown field",
        );
        assert_rejected(
            &PAPER.replace("m2 = 2.3", "m2 = 2.3\nm3 = 1.0"),
            "plant.model.two_link",
            "unknown field",
        );
        assert_rejected(
            &insert_after(PAPER, "[controllers.rates]", "etaa = 1.0"),
            "controllers[2].rates",
            "unknown field",
        );
        assert_rejected(
            &insert_after(PAPER, "[controllers.approximator.tfcmac]", "layerz = 3"),
            "controllers[5].approximator",
            "unknown field",
        );
        assert_rejected(
            &PAPER.replace("[plant.friction.coulomb]", "[plant.friction.coulombe]"),
            "plant.friction",
            "unknown variant",
        );
    }

    #[test]
    fn wrong_types_and_syntax_name_their_path() {
        assert_rejected(
            &PAPER.replace("substeps = 1", "substeps = \"one\""),
            "integrator",
            "",
        );
        assert_rejected(
            &PAPER.replace("q = [0.09, -0.09]", "q = 0.09"),
            "initial_state.q",
            "",
        );
        assert_rejected(
            &PAPER.replace("kind = \"pd\"", "kind = \"pid\""),
            "controllers[0].kind",
            "unknown variant",
        );
        // Broken TOML syntax: reported with its line.
        match parse_err(&PAPER.replace("l1 = 1.0", "l1 = = 1.0")) {
            SimError::ScenarioParse { line, .. } => {
                let want = PAPER
                    .lines()
                    .position(|l| l.starts_with("l1 = 1.0"))
                    .unwrap()
                    + 1;
                assert_eq!(line, want);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_values_name_key_and_reason() {
        let cases: &[(&str, &str, &str, &str)] = &[
            (
                "m1 = 0.8",
                "m1 = -0.8",
                "plant.model.two_link.m1",
                "positive",
            ),
            (
                "m1 = 0.8",
                "m1 = nan",
                "plant.model.two_link.m1",
                "positive",
            ),
            ("c = [0.02, 0.02]", "c = [0.02, -1.0]", "plant.friction", ""),
            (
                "amplitude = [0.2, 0.2]",
                "amplitude = [0.2]",
                "plant.disturbance.sine.amplitude",
                "2 entries",
            ),
            (
                "sample_time = 0.001",
                "sample_time = 0.0",
                "sample_time",
                "positive",
            ),
            (
                "duration = 10.0",
                "duration = 10.0005",
                "duration",
                "multiple",
            ),
            ("duration = 10.0", "duration = -1.0", "duration", "positive"),
            (
                "substeps = 1",
                "substeps = 0",
                "integrator.substeps",
                "at least 1",
            ),
            (
                "q = [0.09, -0.09]",
                "q = [0.09]",
                "initial_state.q",
                "2 entries",
            ),
            (
                "qd = [0.0, 0.0]",
                "qd = [0.0, inf]",
                "initial_state.qd[1]",
                "finite",
            ),
            ("band = 0.005", "band = 0.0", "metrics.band", "positive"),
            (
                "amplitude = [0.1, 0.1]",
                "amplitude = [0.1, 0.1, 0.1]",
                "reference.sine",
                "",
            ),
        ];
        for (from, to, key, reason) in cases {
            assert!(PAPER.contains(from), "{from}");
            assert_rejected(&PAPER.replacen(from, to, 1), key, reason);
        }
    }

    #[test]
    fn bad_controller_values_name_key_and_reason() {
        let s = Scenario::from_toml_str(PAPER).unwrap();
        let check = |edit: &dyn Fn(&mut Scenario), key: &str, reason: &str| {
            let mut t = s.clone();
            edit(&mut t);
            match t.validate() {
                Err(SimError::InvalidScenario { key: k, reason: r }) => {
                    assert!(k.starts_with(key), "key `{k}` vs `{key}`");
                    assert!(r.contains(reason), "reason `{r}` lacks `{reason}`");
                }
                other => panic!("expected InvalidScenario at {key}, got {other:?}"),
            }
        };
        check(
            &|t| t.controllers[0].gains.kv = vec![20.0, -1.0],
            "controllers[0].gains.kv[1]",
            "",
        );
        check(
            &|t| t.controllers[1].gains.kv = vec![20.0],
            "controllers[1].gains",
            "",
        );
        check(
            &|t| t.controllers[5].rates.as_mut().unwrap().consequents = -1.0,
            "controllers[5].rates.consequents",
            "",
        );
        check(
            &|t| t.controllers[5].rates = None,
            "controllers[5].rates",
            "required",
        );
        check(
            &|t| t.controllers[5].approximator = None,
            "controllers[5].approximator",
            "required",
        );
        check(
            &|t| t.controllers[0].rates = s.controllers[5].rates.clone(),
            "controllers[0].rates",
            "only allowed",
        );
        check(
            &|t| t.controllers[3].name = "pd".into(),
            "controllers[3].name",
            "already used",
        );
        check(
            &|t| t.controllers[3].name = "Bad Name".into(),
            "controllers[3].name",
            "a-z",
        );
        check(&|t| t.controllers.clear(), "controllers", "at least one");
        check(
            &|t| {
                if let Some(ApproximatorSpec::Tfcmac(a)) = &mut t.controllers[5].approximator {
                    a.ranges.pop();
                }
            },
            "controllers[5].approximator.tfcmac.ranges",
            "ranges",
        );
        check(
            &|t| {
                if let Some(ApproximatorSpec::Tfcmac(a)) = &mut t.controllers[5].approximator {
                    a.layers = 0;
                }
            },
            "controllers[5].approximator.tfcmac.layers",
            "",
        );
        check(
            &|t| {
                if let Some(ApproximatorSpec::Cmac(a)) = &mut t.controllers[3].approximator {
                    a.n_outputs = 3;
                }
            },
            "controllers[3].approximator.cmac.n_outputs",
            "joints",
        );
        check(
            &|t| t.controllers[4].options.width_floor = Some(-1.0),
            "controllers[4].options.width_floor",
            "",
        );
    }

    /// Asserts that `text` is rejected naming exactly `key`, with `reason`
    /// in the message, and (for parse errors) at the line of `line_of`.
    #[track_caller]
    fn assert_key(text: &str, key: &str, reason: &str, line_of: Option<&str>) {
        let err = parse_err(text);
        let (k, msg, line) = match &err {
            SimError::ScenarioParse {
                key, message, line, ..
            } => (
                key.clone().unwrap_or_default(),
                message.clone(),
                Some(*line),
            ),
            SimError::InvalidScenario { key, reason } => (key.clone(), reason.clone(), None),
            other => panic!("unexpected error kind: {other:?}"),
        };
        assert_eq!(k, key, "{err}");
        assert!(msg.contains(reason), "message `{msg}` lacks `{reason}`");
        if let (Some(needle), Some(line)) = (line_of, line) {
            let want = text.lines().position(|l| l.contains(needle)).unwrap() + 1;
            assert_eq!(line, want, "{err}");
        }
        assert_eq!(err.exit_code(), 2);
    }

    const RK4: &str = "method = \"rk4\"\nsubsteps = 1\n";

    /// The paper's scenario with its `[integrator]` body replaced.
    fn with_integrator(body: &str) -> String {
        assert!(PAPER.contains(RK4));
        PAPER.replacen(RK4, body, 1)
    }

    #[test]
    fn every_integrator_error_names_its_key() {
        let dp = |rtol: &str, atol: &str, max_steps: &str| {
            with_integrator(&format!(
                "method = \"dormand-prince\"\nrtol = {rtol}\natol = {atol}\nmax_steps = {max_steps}\n"
            ))
        };
        // Parse errors: the internally tagged table used to be reported as
        // a whole (`integrator`, at its header line).
        let rk4 = |line: &str| with_integrator(&format!("method = \"rk4\"\n{line}\n"));
        let cases: Vec<(String, &str, &str, Option<&str>)> = vec![
            (
                rk4("substeps = \"one\""),
                "integrator.substeps",
                "invalid type: string",
                Some("substeps"),
            ),
            (
                rk4("substeps = -1"),
                "integrator.substeps",
                "integer `-1`",
                Some("substeps"),
            ),
            (
                rk4("substeps = 1.5"),
                "integrator.substeps",
                "floating point `1.5`",
                Some("substeps"),
            ),
            (
                rk4("substepz = 1"),
                "integrator.substepz",
                "unknown field",
                Some("substepz"),
            ),
            (
                rk4("substeps = 1\nrtol = 1e-6"),
                "integrator.rtol",
                "unknown field `rtol`, expected `substeps`",
                Some("rtol"),
            ),
            (
                with_integrator("method = \"dormand-prince\"\natol = 1e-9\nmax_steps = 10\n"),
                "integrator.rtol",
                "missing field `rtol`",
                None,
            ),
            (
                with_integrator("method = \"dormand-prince\"\nsubsteps = 1\n"),
                "integrator.substeps",
                "unknown field `substeps`",
                Some("substeps"),
            ),
            (
                dp("1e-6", "\"tiny\"", "10"),
                "integrator.atol",
                "expected f64",
                Some("atol"),
            ),
            (
                dp("1e-6", "1e-9", "-10"),
                "integrator.max_steps",
                "integer `-10`",
                Some("max_steps"),
            ),
            (
                dp("1e-6", "1e-9", "true"),
                "integrator.max_steps",
                "boolean `true`",
                Some("max_steps"),
            ),
            (
                dp("[1e-6]", "1e-9", "10"),
                "integrator.rtol",
                "sequence",
                Some("rtol"),
            ),
            (
                with_integrator("substeps = 1\n"),
                "integrator.method",
                "missing field `method`",
                None,
            ),
            (
                with_integrator("method = \"euler\"\nsubsteps = 1\n"),
                "integrator.method",
                "unknown variant `euler`",
                Some("euler"),
            ),
            // Validation errors: key and why.
            (
                rk4("substeps = 0"),
                "integrator.substeps",
                "at least 1",
                None,
            ),
            (
                dp("-1e-6", "1e-9", "10"),
                "integrator.rtol",
                "must be finite and positive, got -0.000001",
                None,
            ),
            (
                dp("nan", "1e-9", "10"),
                "integrator.rtol",
                "finite and positive, got NaN",
                None,
            ),
            (
                dp("1e-6", "0.0", "10"),
                "integrator.atol",
                "finite and positive, got 0",
                None,
            ),
            (
                dp("1e-6", "inf", "10"),
                "integrator.atol",
                "finite and positive, got inf",
                None,
            ),
            (
                dp("1e-6", "1e-9", "0"),
                "integrator.max_steps",
                "at least 1",
                None,
            ),
        ];
        for (text, key, reason, line_of) in &cases {
            assert_key(text, key, reason, *line_of);
        }
        // The well-formed Dormand–Prince table is accepted.
        let ok = Scenario::from_toml_str(&dp("1e-6", "1e-9", "10")).unwrap();
        assert_eq!(
            ok.integrator,
            Integrator::DormandPrince {
                rtol: 1e-6,
                atol: 1e-9,
                max_steps: 10
            }
        );
    }

    #[test]
    fn friction_errors_name_the_coefficient() {
        let coulomb = "c = [0.02, 0.02]";
        assert!(PAPER.contains(coulomb));
        // Validated while deserialised upstream: used to be `plant.friction`.
        assert_key(
            &PAPER.replacen(coulomb, "c = [0.02, -1.0]", 1),
            "plant.friction.coulomb.c[1]",
            "non-negative",
            Some("c = [0.02, -1.0]"),
        );
        // One entry per joint: used to be a `qd` dimension mismatch at `plant.friction`.
        assert_key(
            &PAPER.replacen(coulomb, "c = [0.02]", 1),
            "plant.friction.coulomb.c",
            "needs 2 entries (one per joint), got 1",
            None,
        );
        let header =
            "[plant.friction.coulomb] # Eq. (31): F(q') = 0.02 sgn(q')\nc = [0.02, 0.02]\n";
        assert!(PAPER.contains(header));
        let sum = |b: &str| {
            PAPER.replacen(
                header,
                &format!(
                    "[plant.friction]\nsum = [{{ coulomb = {{ c = [0.02, 0.02] }} }}, {{ viscous = {{ b = {b} }} }}]\n"
                ),
                1,
            )
        };
        assert!(Scenario::from_toml_str(&sum("[0.1, 0.1]")).is_ok());
        assert_key(
            &sum("[0.1]"),
            "plant.friction.sum[1].viscous.b",
            "needs 2 entries",
            None,
        );
        assert_key(
            &sum("[0.1, -0.1]"),
            "plant.friction.sum[1].viscous.b[1]",
            "non-negative",
            None,
        );
    }

    #[test]
    fn tagged_approximator_tables_name_the_inner_key() {
        let centres = "centres = { kind = \"diagonal\", count = 9 }";
        let init = "init = { kind = \"zeros\" }";
        assert!(PAPER.contains(centres) && PAPER.contains(init));
        let rbf = "controllers[2].approximator.rbf";
        let cases = [
            (
                PAPER.replacen(
                    centres,
                    "centres = { kind = \"diagonal\", count = \"x\" }",
                    1,
                ),
                format!("{rbf}.centres.count"),
                "invalid type",
            ),
            (
                PAPER.replacen(centres, "centres = { kind = \"diagonal\", cont = 9 }", 1),
                format!("{rbf}.centres.cont"),
                "unknown field",
            ),
            (
                PAPER.replacen(init, "init = { kind = \"constant\", value = \"x\" }", 1),
                format!("{rbf}.init.value"),
                "expected f64",
            ),
            (
                PAPER.replacen(init, "init = { kind = \"constant\" }", 1),
                format!("{rbf}.init.value"),
                "missing field `value`",
            ),
        ];
        for (text, key, reason) in &cases {
            assert_key(text, key, reason, None);
        }
        // A huge diagonal count is an error, not an overflow panic in fcmac.
        assert_key(
            &PAPER.replacen(
                centres,
                "centres = { kind = \"diagonal\", count = 9223372036854775807 }",
                1,
            ),
            &format!("{rbf}.centres.count"),
            "at most",
            None,
        );
    }

    #[test]
    fn refinement_needs_exactly_one_fitting_key() {
        let text = "[t]\nkind = \"k\"\na = \"x\"\nb = \"x\"\nc = 1.5\n[u]\nd = 2\n";
        let all = entries(text).unwrap();
        // Two keys hold the string "x": ambiguous, the table is kept.
        assert_eq!(
            refine(&all, "t", "invalid type: string \"x\", expected f64"),
            None
        );
        let line = |p: Option<(String, usize)>| p.map(|(k, at)| (k, line_column(text, at).0));
        assert_eq!(
            line(refine(
                &all,
                "t",
                "invalid type: floating point `1.5`, expected usize"
            )),
            Some(("t.c".to_owned(), 5))
        );
        // Only keys under the table count (`u.d` is not under `t`).
        assert_eq!(
            refine(&all, "t", "invalid value: integer `2`, expected u8"),
            None
        );
        assert_eq!(
            line(refine(&all, "t", "unknown field `b`, expected `a`")),
            Some(("t.b".to_owned(), 4))
        );
        assert_eq!(
            refine(&all, "t", "missing field `e`").map(|r| r.0),
            Some("t.e".to_owned())
        );
        assert_eq!(refine(&all, "t", "something else entirely"), None);
    }

    #[test]
    fn unknown_controller_lists_the_available_ones() {
        let s = Scenario::from_toml_str(PAPER).unwrap();
        match s.controller("lqr") {
            Err(SimError::UnknownController { name, available }) => {
                assert_eq!(name, "lqr");
                assert_eq!(available.len(), 6);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn key_path_lookup_is_exact_on_known_offsets() {
        let text = "a = 1\n[b]\nc = [1, 2]\n[[d]]\ne = 3\n[[d]]\nf = { g = 4 }\n";
        let all = entries(text).unwrap();
        let at = |needle: &str| key_path_at(&all, text.find(needle).unwrap()).unwrap();
        assert_eq!(at("a ="), "a");
        assert_eq!(at("c ="), "b.c");
        assert_eq!(at("2]"), "b.c[1]");
        assert_eq!(at("e ="), "d[0].e");
        assert_eq!(at("g ="), "d[1].f.g");
        assert_eq!(at("4 }"), "d[1].f.g");
    }
}
