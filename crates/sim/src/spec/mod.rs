//! The spec layer: scenario files (TOML), everything a closed-loop run
//! needs, parsed into a checked [`Scenario`].
//!
//! Unknown keys are errors, wrong types are errors, and every value is
//! range-checked when a [`Scenario`] is made ([`Scenario::new`],
//! [`Scenario::load`], [`Scenario::edit`]); each error names the dotted key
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
//! | `plant.model` | `{ two_link = { l1, l2, m1, m2, g } }`, `{ chain = { joints, links, gravity } }` (`robot_dynamics::ChainSpec`) or `{ urdf = { path, base, tip, locked, gravity, project_inertia } }` (a URDF file, [`UrdfModel`]) | required |
//! | `plant.friction` | `robot_dynamics::FrictionModel`: `"none"`, `{ coulomb = { c = [...] } }`, `{ viscous = { b = [...] } }`, `{ smooth_coulomb = {...} }`, `{ sum = [...] }` | `"none"` |
//! | `plant.disturbance` | `"none"` or `{ sine = { amplitude, frequency, phase?, offset? } }` | `"none"` |
//! | `reference` | `{ sine = { amplitude, frequency, phase, offset } }` (`adaptive_control::SineReference`) or `{ min_jerk = { waypoints = [[...], ...], durations = [...] } }` (`adaptive_control::MinJerkReference`) | required |
//! | `initial_state.q`, `.dq` | plant's `q(0)`, `q̇(0)` | required |
//! | `metrics.settling_time` | start of the max-error window (s) | `1.0` |
//! | `metrics.band` | convergence band on `max_j |e_j|` (rad) | `0.005` |
//! | `controllers[i].name` | unique name, `[a-z0-9_-]+` | required |
//! | `controllers[i].kind` | `"pd"`, `"computed-torque"`, `"neural"` | required |
//! | `controllers[i].gains` | `adaptive_control::Gains`: `kv`, `lambda`, `mu` | required |
//! | `controllers[i].options` | `adaptive_control::AdaptOptions` (robust term, projection, leakage, torque limit); `computed-torque` uses only `robust` | all off, robust `"sign"` |
//! | `controllers[i].input` | NN input `"lewis"` (`[e, ė, q_d, q̇_d, q̈_d]`) or `"state"` (`[q, q̇]`); `neural` only | `"lewis"` |
//! | `controllers[i].rates` | `adaptive_control::LearningRates`; `neural` only | required for `neural` |
//! | `faults` | faults and uncertainty: payload change, model mismatch, disturbance steps and bursts, noise, delay, torque limits, error bound (table in [`faults`]) | none (nominal run) |
//! | `sweep` | Monte Carlo distributions for `sim sweep` (see [`sweep`]) | none |
//! | `controllers[i].approximator` | `{ tfcmac = {...} }`, `{ cmac = {...} }`, `{ rcmac = {...} }`, `{ rbf = {...} }` (the `fcmac` specs); `neural` only | required for `neural` |
//! | `controllers[i].multi_output` | how the approximator serves `n` joints: `"shared"` (one network, receptive fields shared by the joints, a consequent set per joint) or `"per-joint"` (a complete network per joint, `fcmac::PerOutput`); `neural` only | `"shared"` |
//!
//! The `computed-torque` controller uses the exact plant model (rigid body
//! and friction, not the disturbance): it is the upper bracket of the
//! comparison.
//!
//! # Composition
//!
//! A file may start from another: `extends = "paper.toml"` (a path relative
//! to the file; read it with [`Scenario::load`]) takes every table of that
//! scenario and lays the file's own keys over it.
//!
//! * Tables merge key by key, recursively; any other value (a number, a
//!   string, an array) replaces the inherited one whole.
//! * `controllers` merge by `name`: a controller the base has is merged into
//!   key by key (so `[[controllers]] name = "tfcmac"` with
//!   `rates.consequents = 5e3` changes that one rate); a new name is
//!   appended.
//! * A table that selects a variant is replaced whole when the file selects
//!   another one: its `kind` or `method` changes (a controller, the
//!   integrator, an `init`), or its one key does (`[plant.model.chain]` over
//!   `[plant.model.two_link]`, `plant.friction`, `plant.disturbance`,
//!   `reference`, an `approximator`, `options.robust`, `options.leakage`,
//!   `faults.controller_friction`). Selecting the same variant merges its
//!   keys.
//! * A base may extend another file in turn; a cycle is an error at
//!   `extends`.
//!
//! An error about a key names the file and key path that set it, as written
//! there, and says which file inherited it. The shipped fault and sweep
//! scenarios all extend `paper.toml`, so they run the controllers of
//! Table 1.
//! The arm scenarios (`ur5.toml`, `panda.toml`: a URDF plant, see
//! [`UrdfModel`] and `docs/robots.md`) stand alone.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use adaptive_control::{MinJerkReference, ReferenceTrajectory, SineReference};
use robot_dynamics::{
    FrictionModel, JointLimits, Model, RigidBody, SerialChain, TwoLinkArm, UrdfChain, UrdfError,
    UrdfOptions,
};
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::engine::{DisturbanceModel, Integrator, MetricsSpec, Trace};

pub mod arm;
mod compose;
mod controller;
pub mod faults;
mod keys;
mod parse;
pub mod sweep;
#[cfg(test)]
mod tests;

pub use controller::{ApproximatorSpec, ControllerKind, ControllerSpec, MultiOutput};
pub use faults::{FaultSpec, ModelScale, PayloadChange};
pub use sweep::{Distribution, SweepParam, SweepSpec};

pub(crate) use keys::{control_key, dynamics_key};

/// A scenario as written: every table of the file, not yet checked.
///
/// Fields are public so that tools can vary them; a [`Scenario`] (what the
/// rest of the crate takes) is made from one by [`Scenario::new`], which
/// checks it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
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
    /// Faults and uncertainty (`[faults]`, see [`FaultSpec`]); absent
    /// means the nominal run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faults: Option<FaultSpec>,
    /// Monte Carlo distributions (`[sweep]`, see [`SweepSpec`]); used only
    /// by `sim sweep`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<SweepSpec>,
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
    /// A serial chain loaded from a URDF file when parsed (see
    /// [`UrdfModel`]).
    Urdf(UrdfModel),
}

/// `plant.model.urdf`: a serial chain loaded from a URDF file by
/// `robot_dynamics::SerialChain::from_urdf_file`, with the joint limits the
/// file gives.
///
/// | key | meaning | default |
/// |---|---|---|
/// | `path` | the URDF file, relative to the scenario file that sets the key ([`Scenario::load`]; for [`Scenario::from_toml_str`], relative to the current directory) | required |
/// | `base` | the link fixed to the ground | the single root link |
/// | `tip` | the last link of the chain | the end of the chain, when the tree below the base has one |
/// | `locked` | `{ joint = position, … }`: joints held at a position (rad or m); joints off the base→tip path are always locked, at 0 unless given here | none |
/// | `gravity` | gravity in the base frame (m/s²) | `[0, 0, -9.81]` |
/// | `project_inertia` | project non-physical link inertias to the nearest physical ones instead of refusing the file | `false` |
///
/// The file is read when the scenario is parsed, so a `UrdfModel` always
/// holds its chain; an error names the key (`plant.model.urdf.tip`) and
/// says what the URDF loader found (the URDF file and the element). A
/// scenario written back ([`ScenarioSpec::to_toml_string`]) keeps this
/// table, not the chain, with `path` the file that was read (relative to the
/// current directory unless the scenario's own path was absolute), which is
/// how [`Scenario::from_toml_str`] reads it back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "UrdfTable", into = "UrdfTable")]
pub struct UrdfModel {
    /// Shared: scenarios are cloned for every run of a sweep.
    inner: Arc<LoadedUrdf>,
}

/// What a [`UrdfModel`] holds.
#[derive(Debug, PartialEq)]
struct LoadedUrdf {
    /// The file read: `path` joined to the directory of the scenario file.
    file: PathBuf,
    options: UrdfOptions,
    loaded: UrdfChain,
}

/// The `plant.model.urdf` table as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct UrdfTable {
    path: PathBuf,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    base: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tip: Option<String>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    locked: BTreeMap<String, f64>,
    #[serde(
        default = "default_gravity",
        skip_serializing_if = "is_default_gravity"
    )]
    gravity: [f64; 3],
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    project_inertia: bool,
}

fn default_gravity() -> [f64; 3] {
    UrdfOptions::default().gravity
}
fn is_default_gravity(g: &[f64; 3]) -> bool {
    g.iter()
        .zip(default_gravity())
        .all(|(a, b)| a.to_bits() == b.to_bits())
}

impl UrdfModel {
    /// Loads `file` with `options` (what parsing `plant.model.urdf` does,
    /// for code that builds a scenario, e.g. in [`Scenario::edit`]).
    pub fn load(file: impl Into<PathBuf>, options: UrdfOptions) -> Result<Self, UrdfError> {
        let file = file.into();
        let loaded = SerialChain::from_urdf_file(&file, &options)?;
        Ok(Self {
            inner: Arc::new(LoadedUrdf {
                file,
                options,
                loaded,
            }),
        })
    }

    /// The URDF file that was read.
    pub fn file(&self) -> &Path {
        &self.inner.file
    }

    /// The loading options (`base`, `tip`, `locked`, `gravity`,
    /// `project_inertia`).
    pub fn options(&self) -> &UrdfOptions {
        &self.inner.options
    }

    /// The loaded chain with its joint and link names, limits and the
    /// loader's notes.
    pub fn chain(&self) -> &UrdfChain {
        &self.inner.loaded
    }

    /// The key under `plant.model.urdf` that a loading error is about.
    fn key_of(e: &UrdfError) -> &'static str {
        match e {
            UrdfError::UnknownLink { element, .. } if element == "options.base" => "base",
            UrdfError::UnknownLink { element, .. } if element == "options.tip" => "tip",
            UrdfError::MultipleRoots { .. } => "base",
            UrdfError::AmbiguousTip { .. }
            | UrdfError::TipNotBelowBase { .. }
            | UrdfError::NoMovingJoint { .. } => "tip",
            UrdfError::UnknownJoint { .. } => "locked",
            UrdfError::InvalidOption { option, .. } if option.starts_with("gravity") => "gravity",
            UrdfError::InvalidOption { .. } => "locked",
            _ => "path",
        }
    }
}

thread_local! {
    /// The directory relative `plant.model.urdf.path`s are read from while
    /// a scenario file is parsed (`None`: the current directory).
    static URDF_DIR: RefCell<Option<PathBuf>> = const { RefCell::new(None) };
    /// The typed error of the last URDF that failed to load during the
    /// current parse (serde carries only its message), for
    /// `SimError::ScenarioParse::urdf`.
    static URDF_ERROR: RefCell<Option<Box<UrdfError>>> = const { RefCell::new(None) };
}

/// The typed error of the URDF that failed to load in the last parse, if
/// one did (taken: a second call gives `None`).
pub(super) fn take_urdf_error() -> Option<Box<UrdfError>> {
    URDF_ERROR.with(|e| e.borrow_mut().take())
}

/// Runs `parse` with relative URDF paths read from `dir` (the directory of
/// the scenario file being parsed), restoring the previous directory after.
pub(super) fn with_urdf_dir<T>(dir: Option<&Path>, parse: impl FnOnce() -> T) -> T {
    struct Restore(Option<PathBuf>);
    impl Drop for Restore {
        fn drop(&mut self) {
            URDF_DIR.with(|d| *d.borrow_mut() = self.0.take());
        }
    }
    let previous = URDF_DIR.with(|d| d.replace(dir.map(Path::to_path_buf)));
    // No error of an earlier parse may be attributed to this one.
    URDF_ERROR.with(|e| e.borrow_mut().take());
    let _restore = Restore(previous);
    parse()
}

impl TryFrom<UrdfTable> for UrdfModel {
    type Error = String;

    /// Reads the file; the message starts with the key it is about in
    /// backquotes (`` `tip`: … ``), which the parse-error locator uses.
    fn try_from(t: UrdfTable) -> Result<Self, String> {
        let file = URDF_DIR.with(|d| match &*d.borrow() {
            Some(dir) => dir.join(&t.path),
            None => t.path.clone(),
        });
        let options = UrdfOptions {
            base: t.base,
            tip: t.tip,
            locked: t.locked,
            gravity: t.gravity,
            project_inertia: t.project_inertia,
        };
        Self::load(file, options).map_err(|e| {
            let message = format!("`{}`: {e}", Self::key_of(&e));
            URDF_ERROR.with(|slot| *slot.borrow_mut() = Some(Box::new(e)));
            message
        })
    }
}

impl From<UrdfModel> for UrdfTable {
    fn from(m: UrdfModel) -> Self {
        let UrdfOptions {
            base,
            tip,
            locked,
            gravity,
            project_inertia,
        } = m.inner.options.clone();
        Self {
            path: m.inner.file.clone(),
            base,
            tip,
            locked,
            gravity,
            project_inertia,
        }
    }
}

/// Something to do with the concrete rigid body of a [`ModelSpec`]
/// ([`ModelSpec::visit`]): the one place where the closed enum is matched,
/// so that everything downstream is generic over the body (no dispatch per
/// dynamics call).
pub trait BodyVisitor {
    /// What the visit returns.
    type Output;
    /// Called with the model's rigid body.
    fn visit<R>(self, body: &R) -> Self::Output
    where
        R: RigidBody + Clone + Send + 'static,
        R::Workspace: Send;
}

impl ModelSpec {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        match self {
            Self::TwoLink(a) => a.dof(),
            Self::Chain(c) => c.dof(),
            Self::Urdf(u) => u.chain().chain.dof(),
        }
    }

    /// Calls `v` with the concrete rigid body.
    pub fn visit<V: BodyVisitor>(&self, v: V) -> V::Output {
        match self {
            Self::TwoLink(a) => v.visit(a),
            Self::Chain(c) => v.visit(c),
            Self::Urdf(u) => v.visit(&u.chain().chain),
        }
    }

    /// The two-link arm, when the model is one.
    pub fn two_link(&self) -> Option<&TwoLinkArm> {
        match self {
            Self::TwoLink(a) => Some(a),
            Self::Chain(_) | Self::Urdf(_) => None,
        }
    }

    /// The serial chain, when the model is one (`chain`, or `urdf` loaded).
    pub fn chain(&self) -> Option<&SerialChain> {
        match self {
            Self::TwoLink(_) => None,
            Self::Chain(c) => Some(c),
            Self::Urdf(u) => Some(&u.chain().chain),
        }
    }

    /// The URDF model, when the model is one.
    pub fn urdf(&self) -> Option<&UrdfModel> {
        match self {
            Self::Urdf(u) => Some(u),
            Self::TwoLink(_) | Self::Chain(_) => None,
        }
    }

    /// The joint limits (position, velocity, effort, damping, friction) the
    /// model's description gives, one per joint: those of the URDF file;
    /// `None` for the models that state none.
    pub fn joint_limits(&self) -> Option<&[JointLimits]> {
        self.urdf().map(|u| u.chain().limits.as_slice())
    }

    /// The key of the model's table (`plant.model.two_link`).
    pub fn key(&self) -> &'static str {
        match self {
            Self::TwoLink(_) => "plant.model.two_link",
            Self::Chain(_) => "plant.model.chain",
            Self::Urdf(_) => "plant.model.urdf",
        }
    }

    /// Checks the model's parameters (a chain and a URDF model are checked
    /// when parsed).
    fn check(&self) -> Result<(), SimError> {
        match self {
            Self::TwoLink(arm) => arm.validate().map_err(|e| dynamics_key(self.key(), e)),
            Self::Chain(_) | Self::Urdf(_) => Ok(()),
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
    /// Minimum-jerk moves through `waypoints` in `durations`, at rest at
    /// every waypoint (`adaptive_control::MinJerkReference`).
    MinJerk(MinJerkReference),
}

impl ReferenceSpec {
    /// The trajectory.
    pub fn trajectory(&self) -> &(dyn ReferenceTrajectory + Sync) {
        match self {
            Self::Sine(r) => r,
            Self::MinJerk(r) => r,
        }
    }

    /// Checks the trajectory for `n` joints.
    fn check(&self, n: usize) -> Result<(), SimError> {
        match self {
            Self::Sine(r) => {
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
                Ok(())
            }
            Self::MinJerk(r) => {
                r.validate()
                    .map_err(|e| control_key("reference.min_jerk", e))?;
                if r.dof() != n {
                    return Err(SimError::invalid(
                        "reference.min_jerk.waypoints",
                        format!(
                            "each waypoint needs {n} entries (one per joint), got {}",
                            r.dof()
                        ),
                    ));
                }
                Ok(())
            }
        }
    }
}

/// The plant's initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// `q(0)` (rad).
    pub q: Vec<f64>,
    /// `q̇(0)` (rad/s); `qd` is read as a former name of this key.
    #[serde(alias = "qd")]
    pub dq: Vec<f64>,
}

/// A checked scenario: what runs, sweeps and the `sim` command take.
///
/// Made only by [`Scenario::new`] (or [`Scenario::load`],
/// [`Scenario::from_toml_str`], [`Scenario::edit`]), which check every value;
/// its fields are read through [`ScenarioSpec`] (`Deref`) and cannot be
/// changed in place, so a `Scenario` is always valid.
///
/// ```
/// # fn main() -> Result<(), sim::SimError> {
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/paper.toml");
/// let paper = sim::Scenario::load(std::path::Path::new(path))?;
/// assert_eq!((paper.dof(), paper.intervals()), (2, 10_000));
/// // A change is checked like a file: this one is refused.
/// let err = paper.edit(|s| s.sample_time = -1.0).unwrap_err();
/// assert!(err.to_string().contains("sample_time"));
/// let short = paper.edit(|s| s.duration = 0.5)?;
/// assert_eq!(short.intervals(), 500);
/// # Ok(())
/// # }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Scenario {
    spec: ScenarioSpec,
}

impl Deref for Scenario {
    type Target = ScenarioSpec;
    fn deref(&self) -> &ScenarioSpec {
        &self.spec
    }
}

/// The largest trace one run may hold in memory (1 GiB; the paper's 10 s run
/// takes 1.7 MB). [`Scenario::new`] refuses a longer run at `duration`.
pub const MAX_TRACE_BYTES: u64 = 1 << 30;

/// `scenarios/paper.toml`, embedded.
const PAPER_TOML: &str = include_str!("../../scenarios/paper.toml");

impl Scenario {
    /// Checks `spec` and makes it a scenario; errors name the key path.
    pub fn new(spec: ScenarioSpec) -> Result<Self, SimError> {
        spec.check()?;
        Ok(Self { spec })
    }

    /// Parses and checks a scenario from TOML text.
    ///
    /// A scenario that `extends` another must be read with
    /// [`Scenario::load`]: the path it names is relative to its file.
    pub fn from_toml_str(text: &str) -> Result<Self, SimError> {
        if compose::has_extends(text) {
            return Err(SimError::invalid(
                "extends",
                "is a path relative to the scenario file: read this scenario with \
                 `Scenario::load` (or `sim` on the file)",
            ));
        }
        Self::parse(text, None)
    }

    /// Parses and checks `text`, reading relative URDF paths from `dir`
    /// (`None`: the current directory).
    fn parse(text: &str, dir: Option<&Path>) -> Result<Self, SimError> {
        let spec: ScenarioSpec = with_urdf_dir(dir, || toml::from_str(text))
            .map_err(|e| parse::parse_error(text, &e))?;
        Self::new(spec)
    }

    /// Reads, parses and checks a scenario file. A file that is missing or
    /// cannot be read is [`SimError::Input`] (bad input, like a malformed
    /// file).
    /// Parse and check errors name the file.
    ///
    /// A file with `extends = "base.toml"` (relative to the file) is the
    /// base scenario with the file's keys laid over it: tables merge key by
    /// key, `controllers` merge by `name`, other values replace (the rules:
    /// [Composition](crate::spec#composition)). Errors about an inherited
    /// key name the file and key path that set it.
    ///
    /// ```
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios");
    /// let delay = sim::Scenario::load(&std::path::Path::new(dir).join("faults-delay.toml")).unwrap();
    /// let paper = sim::Scenario::paper();
    /// assert_eq!(delay.controllers, paper.controllers);
    /// assert_eq!(delay.faults.as_ref().map(|f| f.delay_samples), Some(2));
    /// ```
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::input(path, e))?;
        if compose::has_extends(&text) {
            return compose::Composed::load(path, text)?.scenario();
        }
        Self::parse(&text, Some(file_dir(path))).map_err(|e| e.in_file(path))
    }

    /// The paper's scenario, `scenarios/paper.toml` as shipped with this
    /// crate (embedded at build time): Section V's two-link arm, reference,
    /// timing and every controller with its tuned settings.
    ///
    /// ```
    /// let paper = sim::Scenario::paper();
    /// assert_eq!(paper.sample_time, 1e-3);
    /// assert!(paper.controller("tfcmac").is_ok());
    /// ```
    pub fn paper() -> Self {
        Self::from_toml_str(PAPER_TOML).expect("the shipped paper.toml is checked by the tests")
    }

    /// A copy changed by `change`, checked again.
    pub fn edit(&self, change: impl FnOnce(&mut ScenarioSpec)) -> Result<Self, SimError> {
        let mut spec = self.spec.clone();
        change(&mut spec);
        Self::new(spec)
    }

    /// The scenario as written.
    pub fn spec(&self) -> &ScenarioSpec {
        &self.spec
    }

    /// The scenario as written, to change and check again with
    /// [`Scenario::new`].
    pub fn into_spec(self) -> ScenarioSpec {
        self.spec
    }
}

impl ScenarioSpec {
    /// Serialises the scenario back to TOML (comments are not kept).
    pub fn to_toml_string(&self) -> Result<String, SimError> {
        Ok(toml::to_string(self)?)
    }

    /// Number of sample intervals `N = round(duration / sample_time)`: the
    /// run has `N + 1` controller samples.
    pub fn intervals(&self) -> usize {
        crate::engine::intervals(self.duration, self.sample_time)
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
    fn check(&self) -> Result<(), SimError> {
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
        // The trace of a run is held in memory: refuse a run whose trace
        // would not fit before it starts, not by an allocation failure in
        // its middle.
        let samples = ratio.round() + 1.0;
        let bytes = samples * Trace::bytes_per_sample(n) as f64;
        if bytes > MAX_TRACE_BYTES as f64 {
            return Err(SimError::invalid(
                "duration",
                format!(
                    "the trace of one run would take {:.1} GB ({samples:.0} samples of {n} joints, \
                     {} bytes each); at most {:.1} GB: shorten the run or raise sample_time",
                    bytes / 1e9,
                    Trace::bytes_per_sample(n),
                    MAX_TRACE_BYTES as f64 / 1e9
                ),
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
        self.plant.model.check()?;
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
                SimError::InvalidScenario { key, reason, .. } => {
                    SimError::invalid(format!("plant.disturbance.sine.{key}"), reason)
                }
                other => other,
            })?,
        }
        self.reference.check(n)?;
        for (name, v) in [
            ("initial_state.q", &self.initial_state.q),
            ("initial_state.dq", &self.initial_state.dq),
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
            c.check(i, self)?;
        }
        if let Some(f) = &self.faults {
            faults::validate(f, &self.plant.model, self.intervals())?;
        }
        if let Some(sw) = &self.sweep {
            sweep::validate(sw, self)?;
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

/// The directory of the file `path` (relative paths in it are read from
/// there).
pub(super) fn file_dir(path: &Path) -> &Path {
    path.parent().unwrap_or_else(|| Path::new(""))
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
