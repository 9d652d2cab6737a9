//! The adapter between xtask and the `sim` library: the one module that
//! knows the scenario schema. Everything else in xtask works on
//! [`Outcome`]s, [`crate::tune::Axis`] lists and parameter rows.

use std::path::Path;

use adaptive_control::InputVector;
use fcmac::RbfCentres;
use robot_dynamics::{RigidBody, TwoLinkArm};
use sim::engine::DisturbanceModel;
use sim::spec::{ApproximatorSpec, ControllerKind, ControllerSpec, MultiOutput};
use sim::spec::{ModelSpec, ReferenceSpec};
use sim::{Experiment, RunOptions, Scenario, ScenarioSpec, SimError, Trace};

use crate::check::Failure;
use crate::error::Error;
use crate::files::scenario_path;
use crate::params::{self, ParamRow};
use crate::tune::Axis;

/// The result of one closed-loop run.
#[derive(Debug, Clone)]
pub(crate) struct Outcome {
    /// Controller name.
    pub(crate) controller: String,
    /// RMSE of joint positions (rad).
    pub(crate) rmse_q: [f64; 2],
    /// RMSE of joint velocities (rad/s).
    pub(crate) rmse_dq: [f64; 2],
    /// The recorded run.
    pub(crate) trace: Trace,
}

/// A loaded scenario, with the variations the report and the tuner need.
#[derive(Debug, Clone)]
pub(crate) struct Setup {
    scenario: Scenario,
}

/// The schemes' free parameters: where each lives in a [`ControllerSpec`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Free {
    /// `input`: the NN input vector X (categorical, [`INPUTS`]), together
    /// with the input ranges of the approximator derived for it
    /// ([`ranges_for`]).
    Input,
    /// `rates.consequents` (η₁).
    Eta1,
    /// `rates.means` (η₂).
    Eta2,
    /// `rates.widths` (η₃).
    Eta3,
    /// `rates.recurrent`.
    Recurrent,
    /// `approximator.*.width_scale`.
    WidthScale,
    /// `approximator.*.layers` (CMAC family).
    Layers,
    /// `approximator.*.blocks` (CMAC family).
    Blocks,
    /// Number of RBF centres (`centres.count` or `centres.points`).
    Centres,
    /// `options.robust`: the paper's `sign` or a `boundary_layer`
    /// (categorical, [`ROBUST_TERMS`]; robust objective only).
    Robust,
    /// `options.robust.boundary_layer.phi` (used with a boundary layer).
    Phi,
    /// `options.leakage`: none, σ- or e-modification (categorical,
    /// [`LEAKAGES`]; robust objective only).
    Leakage,
    /// The leakage gain σ or κ (used with a leakage).
    LeakageGain,
    /// `options.param_bound`: the box projection of every parameter; the
    /// top of its range means none ([`PARAM_BOUND_RANGE`]).
    ParamBound,
}

impl Free {
    fn name(self) -> &'static str {
        match self {
            Free::Input => INPUT_AXIS,
            Free::Eta1 => "rates.consequents (η₁)",
            Free::Eta2 => "rates.means (η₂)",
            Free::Eta3 => "rates.widths (η₃)",
            Free::Recurrent => "rates.recurrent",
            Free::WidthScale => "approximator.width_scale",
            Free::Layers => "approximator.layers",
            Free::Blocks => "approximator.blocks",
            Free::Centres => "approximator.centres",
            Free::Robust => ROBUST_AXIS,
            Free::Phi => "options.robust.phi (boundary layer)",
            Free::Leakage => "options.leakage",
            Free::LeakageGain => "options.leakage gain (σ or κ)",
            Free::ParamBound => "options.param_bound (projection)",
        }
    }
}

/// The name of the NN-input axis ([`Free::Input`]).
pub(crate) const INPUT_AXIS: &str = "input (NN input vector X)";

/// The name of the robust-term axis ([`Free::Robust`], values
/// [`ROBUST_TERMS`]).
pub(crate) const ROBUST_AXIS: &str = "options.robust (u_R)";

/// The search box, the same for every scheme and fixed (so that re-running
/// the tuner searches the same box; the scenario's current value is always
/// candidate 0). Output-weight / consequent rate `η₁` (log scale): two
/// decades below and three above the common initial value 20.
const ETA1_RANGE: (f64, f64) = (0.2, 20000.0);
/// Rates of means, widths and recurrent weights (log scale).
const ETA_OTHER_RANGE: (f64, f64) = (1e-4, 1.0);
/// `width_scale` (log scale).
const WIDTH_RANGE: (f64, f64) = (0.5, 6.0);
/// Layers and blocks of the CMAC family (integer).
const LAYERS_BLOCKS_RANGE: (usize, usize) = (2, 8);
/// Number of RBF centres along the diagonal (integer).
const CENTRES_RANGE: (usize, usize) = (4, 64);

/// The robust term's choices, in the order of the `options.robust` axis.
pub(crate) const ROBUST_TERMS: [&str; 2] = ["sign", "boundary_layer"];
/// The leakage choices, in the order of the `options.leakage` axis.
pub(crate) const LEAKAGES: [&str; 3] = ["none", "sigma", "e_modification"];
/// Boundary-layer half-width `φ` of `α` (rad/s, log scale): from a layer far
/// inside the tracking errors of the paper run (`|α| ~ 1e-2`) to one that
/// makes `u_R` linear over the whole transient.
const PHI_RANGE: (f64, f64) = (1e-3, 1.0);
/// σ or κ (log scale): from negligible against the learning term to one
/// that pulls the parameters back within a second.
const LEAKAGE_RANGE: (f64, f64) = (1e-4, 1.0);
/// The projection box `|θ_i| ≤ param_bound` (log scale); the top of the
/// range stands for no projection, so that the nominal controller (no
/// bound) is a point of the box (its start).
pub(crate) const PARAM_BOUND_RANGE: (f64, f64) = (1.0, 1e4);
/// The value a categorical or unused axis takes when the scenario does not
/// use it (`φ`, a leakage gain): the geometric middle of its range.
fn log_middle((lo, hi): (f64, f64)) -> f64 {
    (lo * hi).sqrt()
}

/// The NN input vectors searched (categorical), in the order of the axis's
/// values `0, 1, …`: `lewis` is `X = [e, ė, q_d, q̇_d, q̈_d]`, `state` is
/// `X = [q, q̇]`.
pub(crate) const INPUTS: [(InputVector, &str); 2] =
    [(InputVector::Lewis, "lewis"), (InputVector::State, "state")];

/// Half-widths of the input box per signal, the same for both joints and
/// every scheme: `|e| ≤ 0.1 rad` (covers `|e(0)| = 0.09`), `|ė| ≤ 0.5 rad/s`
/// (the transient), and `0.12` for `q_d`, `q̇_d`, `q̈_d` (amplitude 0.1 of
/// `0.1 sin t` plus 20 %).
const E_HALF: f64 = 0.1;
const ED_HALF: f64 = 0.5;
const REF_HALF: f64 = 0.12;
/// For `X = [q, q̇]` the box follows from the same bounds through
/// `q = q_d − e` and `q̇ = q̇_d − ė`: `|q| ≤ REF_HALF + E_HALF = 0.22 rad`
/// and `|q̇| ≤ REF_HALF + ED_HALF = 0.62 rad/s` (written out so the file
/// holds short decimals; a test checks the sums).
const Q_HALF: f64 = 0.22;
const QD_HALF: f64 = 0.62;

/// The input ranges of an approximator for the input `x` and `dof` joints,
/// in the order of X: derived the same way for every scheme.
pub(crate) fn ranges_for(x: InputVector, dof: usize) -> Vec<[f64; 2]> {
    let halves: &[f64] = match x {
        InputVector::Lewis => &[E_HALF, ED_HALF, REF_HALF, REF_HALF, REF_HALF],
        InputVector::State => &[Q_HALF, QD_HALF],
    };
    halves
        .iter()
        .flat_map(|&h| std::iter::repeat_n([-h, h], dof))
        .collect()
}

/// One run of a candidate on one scenario of the robust set
/// (`crate::tune_robust`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Trial {
    /// `RMSE(q₁) + RMSE(q₂)` over the run (rad).
    pub(crate) rmse: f64,
    /// RMSE per joint (rad).
    pub(crate) rmse_q: [f64; 2],
    /// Peak applied `|τ_j|` (N·m).
    pub(crate) peak_tau: Vec<f64>,
    /// Samples at which `faults.torque_limit` clipped the commanded torque,
    /// summed over the joints.
    pub(crate) saturated: usize,
}

impl Setup {
    /// Loads the scenario file at `path` (any shipped scenario).
    pub(crate) fn load_file(path: &Path) -> Result<Self, Error> {
        Ok(Self {
            scenario: Scenario::load(path)?,
        })
    }

    /// The scenario.
    pub(crate) fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// A setup of an already checked scenario.
    pub(crate) fn of(scenario: Scenario) -> Self {
        Self { scenario }
    }

    /// Runs `controller` with the scenario's faults; a run that stops early
    /// (error bound, non-finite state or torque) is `Err` with the reason.
    pub(crate) fn trial(&self, controller: &str) -> Result<Trial, String> {
        let run = Experiment::new(&self.scenario)
            .run(controller, RunOptions::new())
            .map_err(|e| e.to_string())?;
        if let Some(f) = &run.failure {
            return Err(f.to_string());
        }
        let m = run.metrics.as_ref().ok_or("too short")?;
        let n = run.trace.dof;
        let mut peak_tau = vec![0.0_f64; n];
        for row in run.trace.tau.chunks(n) {
            for (p, t) in peak_tau.iter_mut().zip(row) {
                *p = p.max(t.abs());
            }
        }
        let rmse_q = two(&m.rmse_q);
        Ok(Trial {
            rmse: rmse_q[0] + rmse_q[1],
            rmse_q,
            peak_tau,
            saturated: run.saturated_samples.iter().sum(),
        })
    }

    /// Loads the shipped paper scenario.
    pub(crate) fn load(root: &Path) -> Result<Self, Error> {
        let scenario = Scenario::load(&scenario_path(root))?;
        Ok(Self { scenario })
    }

    /// Controller names, in the scenario's order.
    pub(crate) fn controllers(&self) -> Vec<String> {
        self.scenario.controller_names()
    }

    /// Runs `controller`.
    pub(crate) fn run(&self, controller: &str) -> Result<Outcome, Error> {
        let run = Experiment::new(&self.scenario).run(controller, RunOptions::new())?;
        Ok(outcome(run.completed()?))
    }

    /// The shipped plant's two-link arm (`None` for another plant model).
    pub(crate) fn two_link_arm(&self) -> Option<TwoLinkArm> {
        self.scenario.plant.model.two_link().copied()
    }

    /// Runs `controller` on the scenario with the plant's rigid body replaced
    /// by `body`, through `sim::Experiment::with_body`: friction, disturbance,
    /// reference, initial state, timing and the controller as in the
    /// scenario, and `computed-torque` given `body` (with the scenario's
    /// friction) as its model. With the shipped arm as `body` this is
    /// [`Setup::run`] bit for bit (tested).
    pub(crate) fn run_on_body<R>(&self, controller: &str, body: R) -> Result<Outcome, Error>
    where
        R: RigidBody + Clone + Send + Sync + 'static,
        R::Workspace: Send,
    {
        let run = Experiment::new(&self.scenario)
            .with_body(body)?
            .run(controller, RunOptions::new())?;
        Ok(outcome(run.completed()?))
    }

    /// The RMSE of every joint of `outcome` (`Outcome::rmse_q` keeps two),
    /// by `sim::Metrics` with this scenario's metrics settings.
    pub(crate) fn rmse_per_joint(&self, outcome: &Outcome) -> Vec<f64> {
        sim::Metrics::from_trace(&outcome.trace, &self.scenario.metrics).rmse_q
    }

    /// The simulated duration (s).
    pub(crate) fn duration(&self) -> f64 {
        self.scenario.duration
    }

    /// `outcome` restricted to the samples with `t ≤ t_end`, with its RMSE
    /// recomputed by `sim::Metrics` over that window.
    pub(crate) fn prefix(&self, outcome: &Outcome, t_end: f64) -> Outcome {
        let tr = &outcome.trace;
        let k =
            tr.t.iter()
                .take_while(|&&t| t <= t_end + 1e-9 * t_end.abs().max(1.0))
                .count();
        let trace = samples(tr, 0..k);
        let m = sim::Metrics::from_trace(&trace, &self.scenario.metrics);
        Outcome {
            controller: outcome.controller.clone(),
            rmse_q: two(&m.rmse_q),
            rmse_dq: two(&m.rmse_dq),
            trace,
        }
    }

    /// The controller sample time (s).
    pub(crate) fn sample_time(&self) -> f64 {
        self.scenario.sample_time
    }

    /// The same setup with the scenario changed by `change` (and checked).
    pub(crate) fn edited(&self, change: impl FnOnce(&mut ScenarioSpec)) -> Result<Self, Error> {
        Ok(Self {
            scenario: self.scenario.edit(change)?,
        })
    }

    /// The same scenario with another duration (s).
    pub(crate) fn with_duration(&self, duration: f64) -> Result<Self, Error> {
        self.edited(|s| s.duration = duration)
    }

    /// The same scenario with another sample time (s).
    pub(crate) fn with_sample_time(&self, sample_time: f64) -> Result<Self, Error> {
        self.edited(|s| s.sample_time = sample_time)
    }

    /// The same scenario with every learning rate of every scheme scaled by
    /// `factor`.
    pub(crate) fn with_rates_scaled(&self, factor: f64) -> Result<Self, Error> {
        self.edited(|s| {
            for c in &mut s.controllers {
                if let Some(r) = &mut c.rates {
                    r.consequents *= factor;
                    r.means *= factor;
                    r.widths *= factor;
                    r.recurrent *= factor;
                }
            }
        })
    }

    fn spec(&self, controller: &str) -> Option<&ControllerSpec> {
        self.scenario
            .controllers
            .iter()
            .find(|c| c.name == controller)
    }

    /// Which free parameters `spec` has, and their current values. Rates
    /// that are zero (held fixed by design: e.g. RBF centres) are not
    /// searched.
    fn free_of(spec: &ControllerSpec, robust: bool) -> Vec<(Free, f64)> {
        let mut out = Vec::new();
        if spec.approximator.is_some() {
            let x = spec.input.unwrap_or_default();
            let k = INPUTS.iter().position(|(i, _)| *i == x).unwrap_or(0);
            out.push((Free::Input, k as f64));
        }
        if let Some(r) = &spec.rates {
            for (f, v) in [
                (Free::Eta1, r.consequents),
                (Free::Eta2, r.means),
                (Free::Eta3, r.widths),
                (Free::Recurrent, r.recurrent),
            ] {
                if v > 0.0 {
                    out.push((f, v));
                }
            }
        }
        match &spec.approximator {
            Some(ApproximatorSpec::Tfcmac(a)) => out.extend([
                (Free::WidthScale, a.width_scale),
                (Free::Layers, a.layers as f64),
                (Free::Blocks, a.blocks as f64),
            ]),
            Some(ApproximatorSpec::Cmac(a)) => out.extend([
                (Free::WidthScale, a.width_scale),
                (Free::Layers, a.layers as f64),
                (Free::Blocks, a.blocks as f64),
            ]),
            Some(ApproximatorSpec::Rcmac(a)) => out.extend([
                (Free::WidthScale, a.width_scale),
                (Free::Layers, a.layers as f64),
                (Free::Blocks, a.blocks as f64),
            ]),
            Some(ApproximatorSpec::Rbf(a)) => {
                out.push((Free::WidthScale, a.width_scale));
                match &a.centres {
                    RbfCentres::Diagonal { count } => out.push((Free::Centres, *count as f64)),
                    RbfCentres::Grid { points } => out.push((Free::Centres, *points as f64)),
                    _ => {}
                }
            }
            None => {}
        }
        if robust && spec.approximator.is_some() {
            use adaptive_control::{Leakage, RobustTerm};
            let o = &spec.options;
            let (kind, phi) = match o.robust {
                RobustTerm::BoundaryLayer { phi } => (1.0, phi),
                _ => (0.0, log_middle(PHI_RANGE)),
            };
            let (leak, gain) = match o.leakage {
                Leakage::Sigma { sigma } => (1.0, sigma),
                Leakage::EModification { kappa } => (2.0, kappa),
                _ => (0.0, log_middle(LEAKAGE_RANGE)),
            };
            out.extend([
                (Free::Robust, kind),
                (Free::Phi, phi),
                (Free::Leakage, leak),
                (Free::LeakageGain, gain),
                (
                    Free::ParamBound,
                    o.param_bound.unwrap_or(PARAM_BOUND_RANGE.1),
                ),
            ]);
        }
        out
    }

    /// The free parameters of `controller` (those the paper leaves
    /// unstated) and their current values.
    pub(crate) fn free_parameters(&self, controller: &str) -> (Vec<Axis>, Vec<f64>) {
        self.free_parameters_for(controller, false)
    }

    /// [`Setup::free_parameters`], with the robust modifications
    /// ([`Free::Robust`] … [`Free::ParamBound`]) appended when `robust`.
    pub(crate) fn free_parameters_for(
        &self,
        controller: &str,
        robust: bool,
    ) -> (Vec<Axis>, Vec<f64>) {
        let Some(spec) = self.spec(controller) else {
            return (Vec::new(), Vec::new());
        };
        let grid = matches!(
            &spec.approximator,
            Some(ApproximatorSpec::Rbf(a)) if matches!(a.centres, RbfCentres::Grid { .. })
        );
        Self::free_of(spec, robust)
            .into_iter()
            .map(|(f, v)| {
                let axis = match f {
                    Free::Input => Axis::categorical(f.name(), &INPUTS.map(|(_, n)| n)),
                    Free::Eta1 => Axis::log(f.name(), ETA1_RANGE.0, ETA1_RANGE.1),
                    Free::Eta2 | Free::Eta3 | Free::Recurrent => {
                        Axis::log(f.name(), ETA_OTHER_RANGE.0, ETA_OTHER_RANGE.1)
                    }
                    Free::WidthScale => Axis::log(f.name(), WIDTH_RANGE.0, WIDTH_RANGE.1),
                    Free::Layers | Free::Blocks => {
                        Axis::int(f.name(), LAYERS_BLOCKS_RANGE.0, LAYERS_BLOCKS_RANGE.1)
                    }
                    // A grid has points^n_i centres: keep it small.
                    Free::Centres if grid => Axis::int(f.name(), 2, 3),
                    Free::Centres => Axis::int(f.name(), CENTRES_RANGE.0, CENTRES_RANGE.1),
                    Free::Robust => Axis::categorical(f.name(), &ROBUST_TERMS),
                    Free::Phi => Axis::log(f.name(), PHI_RANGE.0, PHI_RANGE.1),
                    Free::Leakage => Axis::categorical(f.name(), &LEAKAGES),
                    Free::LeakageGain => Axis::log(f.name(), LEAKAGE_RANGE.0, LEAKAGE_RANGE.1),
                    Free::ParamBound => {
                        Axis::log(f.name(), PARAM_BOUND_RANGE.0, PARAM_BOUND_RANGE.1)
                    }
                };
                (axis, v)
            })
            .unzip()
    }

    /// The same scenario with `controller`'s free parameters set to `values`
    /// (in the order of [`Setup::free_parameters`]).
    pub(crate) fn with_free_parameters(
        &self,
        controller: &str,
        values: &[f64],
    ) -> Result<Self, Error> {
        self.with_free_parameters_for(controller, values, false)
    }

    /// [`Setup::with_free_parameters`] for the axes of
    /// [`Setup::free_parameters_for`]`(controller, robust)`.
    pub(crate) fn with_free_parameters_for(
        &self,
        controller: &str,
        values: &[f64],
        robust: bool,
    ) -> Result<Self, Error> {
        let mut s = self.scenario.spec().clone();
        let dof = s.dof();
        let Some(spec) = s.controllers.iter_mut().find(|c| c.name == controller) else {
            return Err(Error::Sim(SimError::UnknownController {
                name: controller.to_owned(),
                available: self.controllers(),
            }));
        };
        let free = Self::free_of(spec, robust);
        assert_eq!(free.len(), values.len(), "one value per free parameter");
        let value_of = |want: Free| free.iter().zip(values).find(|((f, _), _)| *f == want);
        if robust && let Some((_, &kind)) = value_of(Free::Robust) {
            use adaptive_control::{Leakage, RobustTerm};
            let phi = value_of(Free::Phi).map_or(log_middle(PHI_RANGE), |(_, v)| *v);
            let gain = value_of(Free::LeakageGain).map_or(log_middle(LEAKAGE_RANGE), |(_, v)| *v);
            let leak = value_of(Free::Leakage).map_or(0.0, |(_, v)| *v);
            let bound = value_of(Free::ParamBound).map_or(PARAM_BOUND_RANGE.1, |(_, v)| *v);
            let o = &mut spec.options;
            o.robust = if kind.round() >= 1.0 {
                RobustTerm::BoundaryLayer { phi }
            } else {
                RobustTerm::Sign
            };
            o.leakage = match leak.round() as i64 {
                1 => Leakage::Sigma { sigma: gain },
                2 => Leakage::EModification { kappa: gain },
                _ => Leakage::None,
            };
            o.param_bound = (bound < PARAM_BOUND_RANGE.1).then_some(bound);
        }
        for ((f, _), &v) in free.iter().zip(values) {
            if *f == Free::Input {
                let k = (v.round().max(0.0) as usize).min(INPUTS.len() - 1);
                let x = INPUTS[k].0;
                // Keep an absent key absent when it means the same.
                if spec.input.is_some() || x != InputVector::default() {
                    spec.input = Some(x);
                }
                if let Some(a) = &mut spec.approximator {
                    *a.ranges_mut() = ranges_for(x, dof);
                }
                continue;
            }
            let n = v.round().max(1.0) as usize;
            if let Some(r) = &mut spec.rates {
                match f {
                    Free::Eta1 => r.consequents = v,
                    Free::Eta2 => r.means = v,
                    Free::Eta3 => r.widths = v,
                    Free::Recurrent => r.recurrent = v,
                    _ => {}
                }
            }
            match &mut spec.approximator {
                Some(ApproximatorSpec::Tfcmac(a)) => {
                    set_cmac_like(*f, v, n, &mut a.width_scale, &mut a.layers, &mut a.blocks)
                }
                Some(ApproximatorSpec::Cmac(a)) => {
                    set_cmac_like(*f, v, n, &mut a.width_scale, &mut a.layers, &mut a.blocks)
                }
                Some(ApproximatorSpec::Rcmac(a)) => {
                    set_cmac_like(*f, v, n, &mut a.width_scale, &mut a.layers, &mut a.blocks)
                }
                Some(ApproximatorSpec::Rbf(a)) => match f {
                    Free::WidthScale => a.width_scale = v,
                    Free::Centres => match &mut a.centres {
                        RbfCentres::Diagonal { count } => *count = n,
                        RbfCentres::Grid { points } => *points = n,
                        _ => {}
                    },
                    _ => {}
                },
                None => {}
            }
        }
        Ok(Self {
            scenario: Scenario::new(s)?,
        })
    }

    /// Where the scenario departs from the gains, plant and initial state
    /// the paper states.
    pub(crate) fn stated_mismatches(&self) -> Vec<Failure> {
        use crate::paper::stated;
        let mut out = Vec::new();
        let mut expect = |parameter: &'static str, found: String, wanted: String| {
            if found != wanted {
                out.push(Failure::NotPaperSetting {
                    parameter,
                    found,
                    stated: wanted,
                });
            }
        };
        let sc = &self.scenario;
        let ModelSpec::TwoLink(arm) = &sc.plant.model else {
            expect(
                "plant model",
                "not the two-link arm".into(),
                "two-link arm".into(),
            );
            return out;
        };
        expect(
            "l1, l2 (m)",
            format!("{:?}", [arm.l1, arm.l2]),
            format!("{:?}", stated::LENGTHS),
        );
        expect(
            "m1, m2 (kg)",
            format!("{:?}", [arm.m1, arm.m2]),
            format!("{:?}", stated::MASSES),
        );
        expect(
            "g (m/s²)",
            format!("{:?}", arm.g),
            format!("{:?}", stated::G),
        );
        expect(
            "friction F(q̇)",
            serde_json::to_string(&sc.plant.friction).unwrap_or_default(),
            format!("{{\"coulomb\":{{\"c\":[{0:?},{0:?}]}}}}", stated::COULOMB),
        );
        match &sc.plant.disturbance {
            DisturbanceModel::Sine(d) => {
                let zero = |v: &[f64]| v.iter().all(|x| *x == 0.0);
                expect(
                    "disturbance τ_d",
                    format!(
                        "{:?} sin({:?} t), phase zero {}, offset zero {}",
                        d.amplitude,
                        d.frequency,
                        zero(&d.phase),
                        zero(&d.offset)
                    ),
                    format!(
                        "{:?} sin({:?} t), phase zero true, offset zero true",
                        [stated::DISTURBANCE_AMPLITUDE; 2],
                        [1.0, 1.0]
                    ),
                );
            }
            other => expect("disturbance τ_d", format!("{other:?}"), "0.2 sin t".into()),
        }
        let ReferenceSpec::Sine(r) = &sc.reference else {
            expect("reference", "not a sine".into(), "0.1 sin t".into());
            return out;
        };
        expect(
            "reference q_d(t)",
            format!(
                "{:?} sin({:?} t + {:?}) + {:?}",
                r.amplitude, r.frequency, r.phase, r.offset
            ),
            format!(
                "{:?} sin({:?} t + {:?}) + {:?}",
                [stated::REFERENCE_AMPLITUDE; 2],
                [1.0, 1.0],
                [0.0, 0.0],
                [0.0, 0.0]
            ),
        );
        expect(
            "faults (none in the paper)",
            format!("{}", sc.faults.as_ref().is_none_or(|f| f.is_empty())),
            "true".into(),
        );
        expect(
            "initial q(0) (rad)",
            format!("{:?}", sc.initial_state.q),
            format!("{:?}", stated::Q0),
        );
        expect(
            "initial q̇(0) (rad/s)",
            format!("{:?}", sc.initial_state.dq),
            format!("{:?}", stated::QD0),
        );
        for c in &sc.controllers {
            if c.kind == ControllerKind::Pd {
                // PD has no μ; its K_v and Λ are still the paper's.
                expect(
                    "PD K_v",
                    format!("{:?}", c.gains.kv),
                    format!("{:?}", stated::KV),
                );
                expect(
                    "PD Λ",
                    format!("{:?}", c.gains.lambda),
                    format!("{:?}", stated::LAMBDA),
                );
                continue;
            }
            expect(
                "K_v",
                format!("{} {:?}", c.name, c.gains.kv),
                format!("{} {:?}", c.name, stated::KV),
            );
            expect(
                "Λ",
                format!("{} {:?}", c.name, c.gains.lambda),
                format!("{} {:?}", c.name, stated::LAMBDA),
            );
            expect(
                "μ",
                format!("{} {:?}", c.name, c.gains.mu),
                format!("{} {:?}", c.name, stated::MU),
            );
        }
        out
    }

    /// Every parameter used, with its source and, when chosen, the reason.
    pub(crate) fn parameter_rows(&self) -> Vec<ParamRow> {
        params::rows(&self.scenario)
    }

    /// The same scenario with TFCMAC's consequents made affine
    /// (`w = p₀ + Σ pᵢXᵢ`, not the paper's Eq. (11)), for the diagnostic of
    /// the report. Returns the scenario unchanged when there is no TFCMAC.
    pub(crate) fn with_affine_tfcmac(&self) -> Result<Self, Error> {
        self.edited(|s| {
            for c in &mut s.controllers {
                if let Some(ApproximatorSpec::Tfcmac(a)) = &mut c.approximator {
                    a.consequent = fcmac::ConsequentForm::Affine;
                }
            }
        })
    }

    /// The same scenario with every neural controller's approximator read
    /// as `multi_output` (`sim::spec::MultiOutput`).
    pub(crate) fn with_multi_output(&self, multi_output: MultiOutput) -> Result<Self, Error> {
        self.edited(|s| {
            for c in &mut s.controllers {
                if c.approximator.is_some() {
                    c.multi_output = multi_output;
                }
            }
        })
    }

    /// The NN input of `controller` (`None` for a controller without one).
    #[cfg(test)]
    pub(crate) fn input_of(&self, controller: &str) -> Option<InputVector> {
        self.spec(controller)
            .filter(|s| s.approximator.is_some())
            .map(|s| s.input.unwrap_or_default())
    }

    /// The input ranges of `controller`'s approximator.
    pub(crate) fn ranges_of(&self, controller: &str) -> Option<Vec<[f64; 2]>> {
        let a = self.spec(controller)?.approximator.as_ref()?;
        Some(a.ranges().to_vec())
    }

    /// Whether `text` parses (and validates) to exactly this scenario.
    pub(crate) fn same_as_toml(&self, text: &str) -> bool {
        Scenario::from_toml_str(text).is_ok_and(|s| s == self.scenario)
    }

    /// The scenario as TOML.
    pub(crate) fn to_toml(&self) -> Result<String, Error> {
        Ok(self.scenario.to_toml_string()?)
    }
}

/// The [`Outcome`] of a `sim` run: its trace and the first two joints' RMSE.
fn outcome(out: sim::RunOutput) -> Outcome {
    Outcome {
        controller: out.controller,
        rmse_q: two(&out.metrics.rmse_q),
        rmse_dq: two(&out.metrics.rmse_dq),
        trace: out.trace,
    }
}

/// The samples `keep` (ascending indices) of `tr`, every signal cut alike.
pub(crate) fn samples(tr: &Trace, keep: impl Iterator<Item = usize> + Clone) -> Trace {
    let rows = |v: &[f64], per: usize| -> Vec<f64> {
        keep.clone()
            .flat_map(|i| v.get(i * per..(i + 1) * per).unwrap_or(&[]).iter().copied())
            .collect()
    };
    let n = tr.dof;
    Trace {
        dof: n,
        t: rows(&tr.t, 1),
        q: rows(&tr.q, n),
        dq: rows(&tr.dq, n),
        q_des: rows(&tr.q_des, n),
        dq_des: rows(&tr.dq_des, n),
        e: rows(&tr.e, n),
        alpha: rows(&tr.alpha, n),
        tau: rows(&tr.tau, n),
        f_hat: rows(&tr.f_hat, n),
        f_star: rows(&tr.f_star, n),
        l1: rows(&tr.l1, 1),
        param_norm: rows(&tr.param_norm, 1),
    }
}

/// The first two entries of a per-joint vector (NaN where missing).
fn two(v: &[f64]) -> [f64; 2] {
    [
        v.first().copied().unwrap_or(f64::NAN),
        v.get(1).copied().unwrap_or(f64::NAN),
    ]
}

fn set_cmac_like(
    f: Free,
    v: f64,
    n: usize,
    width: &mut f64,
    layers: &mut usize,
    blocks: &mut usize,
) {
    match f {
        Free::WidthScale => *width = v,
        Free::Layers => *layers = n,
        Free::Blocks => *blocks = n,
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> Setup {
        Setup::load(&crate::project_root()).expect("the shipped scenario loads")
    }

    #[test]
    fn the_shipped_scenario_has_the_papers_stated_settings() {
        assert_eq!(shipped().stated_mismatches(), vec![]);
    }

    #[test]
    fn the_stated_settings_guard_fails_on_each_changed_setting() {
        let base = shipped();
        type Change = Box<dyn Fn(&mut ScenarioSpec)>;
        let cases: Vec<(&str, Change)> = vec![
            ("K_v", Box::new(|s| s.controllers[5].gains.kv[0] = 25.0)),
            ("Λ", Box::new(|s| s.controllers[2].gains.lambda[1] = 30.0)),
            ("μ", Box::new(|s| s.controllers[3].gains.mu = 0.5)),
            (
                "faults (none in the paper)",
                Box::new(|s| {
                    s.faults = Some(sim::spec::FaultSpec {
                        delay_samples: 1,
                        ..Default::default()
                    })
                }),
            ),
            (
                "initial q(0) (rad)",
                Box::new(|s| s.initial_state.q[0] = 0.0),
            ),
            (
                "initial q̇(0) (rad/s)",
                Box::new(|s| s.initial_state.dq[1] = 0.1),
            ),
            (
                "friction F(q̇)",
                Box::new(|s| s.plant.friction = robot_dynamics::FrictionModel::None),
            ),
            (
                "disturbance τ_d",
                Box::new(|s| s.plant.disturbance = DisturbanceModel::None),
            ),
            (
                "m1, m2 (kg)",
                Box::new(|s| {
                    let ModelSpec::TwoLink(a) = &mut s.plant.model else {
                        unreachable!()
                    };
                    a.m2 = 2.0;
                }),
            ),
            (
                "reference q_d(t)",
                Box::new(|s| {
                    let ReferenceSpec::Sine(r) = &mut s.reference else {
                        unreachable!()
                    };
                    r.amplitude[1] = 0.2;
                }),
            ),
        ];
        for (parameter, change) in cases {
            let s = base.edited(|s| change(s)).unwrap();
            let m = s.stated_mismatches();
            assert!(
                m.iter().any(|f| matches!(f, Failure::NotPaperSetting { parameter: p, .. } if *p == parameter)),
                "{parameter}: {m:?}"
            );
        }
    }

    #[test]
    fn free_parameters_round_trip_and_never_include_stated_gains() {
        let base = shipped();
        for (name, _) in crate::paper::SCHEMES {
            let (axes, values) = base.free_parameters(name);
            assert!(!axes.is_empty(), "{name} has free parameters");
            assert!(
                axes.iter()
                    .all(|a| !a.name.contains("kv") && !a.name.contains("lambda"))
            );
            let same = base.with_free_parameters(name, &values).unwrap();
            assert_eq!(same.scenario, base.scenario, "{name}");
            let mut moved = values.clone();
            // Axis 0 is the input; axis 1 the first rate.
            moved[1] *= 2.0;
            let other = base.with_free_parameters(name, &moved).unwrap();
            assert_ne!(other.scenario, base.scenario, "{name}");
            assert_eq!(
                other.stated_mismatches(),
                vec![],
                "tuning keeps the stated settings"
            );
        }
    }

    #[test]
    fn the_input_is_a_free_parameter_of_every_scheme_with_ranges_derived_for_it() {
        assert!((Q_HALF - (REF_HALF + E_HALF)).abs() < 1e-12);
        assert!((QD_HALF - (REF_HALF + ED_HALF)).abs() < 1e-12);
        let base = shipped();
        for (name, _) in crate::paper::SCHEMES {
            let (axes, values) = base.free_parameters(name);
            assert_eq!(axes[0].choices, ["lewis", "state"], "{name}");
            let x = base.input_of(name).unwrap();
            assert_eq!(base.ranges_of(name).unwrap(), ranges_for(x, 2), "{name}");
            for (k, (want, _)) in INPUTS.iter().enumerate() {
                let mut v = values.clone();
                v[0] = k as f64;
                let s = base.with_free_parameters(name, &v).unwrap();
                assert_eq!(s.input_of(name), Some(*want));
                let r = s.ranges_of(name).unwrap();
                assert_eq!(r, ranges_for(*want, 2));
                assert_eq!(r.len(), want.len(2));
                assert_eq!(s.stated_mismatches(), vec![]);
            }
        }
        assert_eq!(
            ranges_for(InputVector::State, 2),
            vec![[-0.22, 0.22], [-0.22, 0.22], [-0.62, 0.62], [-0.62, 0.62]]
        );
    }

    #[test]
    fn a_run_on_the_shipped_arm_through_run_on_body_is_sim_run_bit_for_bit() {
        let base = shipped().with_duration(1.0).unwrap();
        let arm = base
            .two_link_arm()
            .expect("the paper's plant is the two-link arm");
        for name in base.controllers() {
            let ours = base.run_on_body(&name, arm).unwrap();
            let sims = base.run(&name).unwrap();
            assert_eq!(ours.trace, sims.trace, "{name}");
            assert_eq!(ours.rmse_q.map(f64::to_bits), sims.rmse_q.map(f64::to_bits));
            assert_eq!(
                ours.rmse_dq.map(f64::to_bits),
                sims.rmse_dq.map(f64::to_bits)
            );
            assert_eq!(ours.controller, name);
        }
        // A different body gives a different run (the body is used).
        let heavier = TwoLinkArm { m2: 2.5, ..arm };
        let other = base.run_on_body("tfcmac", heavier).unwrap();
        assert_ne!(other.trace, base.run("tfcmac").unwrap().trace);
        assert!(matches!(
            base.run_on_body("nope", arm),
            Err(Error::Sim(SimError::UnknownController { .. }))
        ));
    }

    #[test]
    fn a_prefix_of_a_longer_run_is_the_shorter_run() {
        let base = shipped().with_duration(0.5).unwrap();
        let long = base.with_duration(1.0).unwrap().run("tfcmac").unwrap();
        let short = base.run("tfcmac").unwrap();
        let p = base.prefix(&long, 0.5);
        assert_eq!(p.trace, short.trace);
        // Bit-identical: the same samples through the same metric.
        assert_eq!(p.rmse_q.map(f64::to_bits), short.rmse_q.map(f64::to_bits));
        assert!(
            (long.rmse_q[0] - short.rmse_q[0]).abs() > 1e-9,
            "the windows differ"
        );
    }
}
