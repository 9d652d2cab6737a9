//! The neural/fuzzy adaptive controller of Eq. (19) and its gradient-form
//! update laws (22)–(24), generic over [`fcmac::Approximator`].

use fcmac::{ApproxWorkspace, Approximator, ParamKind, StepRule};
use serde::{Deserialize, Serialize};

use crate::check::{check_len, check_update, non_negative, positive};
use crate::{
    ControlError, Controller, Gains, Measurement, ReferenceSample, RobustTerm, Sliding, Telemetry,
};

/// What the approximator sees: the NN input `X` (the paper does not state it).
///
/// Serialised as `"lewis"` or `"state"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InputVector {
    /// Lewis et al. (1995): `X = [e, ė, q_d, q̇_d, q̈_d]` (5n inputs, in
    /// blocks of n: all `e` first, then all `ė`, …). The default: `f*(x)`
    /// depends on `q̈_r = q̈_d + Λė` and `q̇_r = q̇_d + Λe`, which this input
    /// contains linearly, and it is the input of the reference \[22\] the paper
    /// cites for Eq. (6).
    #[default]
    Lewis,
    /// The joint state `X = [q, q̇]` (2n inputs).
    State,
}

impl InputVector {
    /// Length of `X` for `dof` joints.
    pub fn len(&self, dof: usize) -> usize {
        match self {
            InputVector::Lewis => 5 * dof,
            InputVector::State => 2 * dof,
        }
    }

    /// Fills `x` (length [`InputVector::len`]).
    pub(crate) fn fill(
        &self,
        sliding: &Sliding,
        measured: &Measurement<'_>,
        reference: &ReferenceSample<'_>,
        x: &mut [f64],
    ) {
        let n = sliding.dof();
        match self {
            InputVector::Lewis => {
                x[..n].copy_from_slice(&sliding.e);
                x[n..2 * n].copy_from_slice(&sliding.ed);
                x[2 * n..3 * n].copy_from_slice(reference.q);
                x[3 * n..4 * n].copy_from_slice(reference.dq);
                x[4 * n..5 * n].copy_from_slice(reference.ddq);
            }
            InputVector::State => {
                x[..n].copy_from_slice(measured.q);
                x[n..2 * n].copy_from_slice(measured.dq);
            }
        }
    }
}

/// Learning rates per parameter group, `η_g ≥ 0` (a zero rate holds the
/// group fixed), and the diagonal adaptive gain `Γ` over rules of Eq. (22).
///
/// Serde: `consequents` is required; the other fields default to `0.0`
/// (fixed) and `gamma` to `None` (identity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearningRates {
    /// `η₁`: consequents `P` (TSK), singleton weights (CMAC), output weights (RBF).
    pub consequents: f64,
    /// `η₂`: receptive-field means `m`.
    #[serde(default)]
    pub means: f64,
    /// `η₃`: receptive-field widths `v`.
    #[serde(default)]
    pub widths: f64,
    /// Recurrent weights of the recurrent CMAC.
    #[serde(default)]
    pub recurrent: f64,
    /// Diagonal of `Γ = Γᵀ > 0` over the `n_l` rules (default identity).
    #[serde(default)]
    pub gamma: Option<Vec<f64>>,
}

impl LearningRates {
    /// RATFC, Eqs. (22)–(24): `η₁` on consequents, `η₂` on means, `η₃` on widths, `Γ = I`.
    pub fn ratfc(eta1: f64, eta2: f64, eta3: f64) -> Self {
        Self {
            consequents: eta1,
            means: eta2,
            widths: eta3,
            recurrent: 0.0,
            gamma: None,
        }
    }

    /// CMAC with adaptive singleton weights, means and widths (Lin and Peng 2004, ref. \[29\]).
    pub fn cmac(weights: f64, means: f64, widths: f64) -> Self {
        Self::ratfc(weights, means, widths)
    }

    /// Recurrent CMAC: as [`LearningRates::cmac`] plus adaptive recurrent weights (Lin et al. 2007, ref. \[30\]).
    pub fn rcmac(weights: f64, means: f64, widths: f64, recurrent: f64) -> Self {
        Self {
            recurrent,
            ..Self::ratfc(weights, means, widths)
        }
    }

    /// Output weights only (fixed centres and widths), e.g. the RBF controller
    /// of Lewis et al. (1995): `F = f·I`.
    pub fn consequents_only(rate: f64) -> Self {
        Self::ratfc(rate, 0.0, 0.0)
    }

    /// The rate of a parameter group.
    pub fn rate(&self, kind: ParamKind) -> f64 {
        match kind {
            ParamKind::Consequents => self.consequents,
            ParamKind::Means => self.means,
            ParamKind::Widths => self.widths,
            ParamKind::RecurrentWeights => self.recurrent,
            // `ParamKind` is non-exhaustive: an unknown group is held fixed.
            _ => 0.0,
        }
    }

    /// Checks every rate finite and `≥ 0`, and `gamma` (if given) of length
    /// `n_rules` with finite positive entries.
    pub fn validate(&self, n_rules: usize) -> Result<(), ControlError> {
        non_negative("rates.consequents", self.consequents)?;
        non_negative("rates.means", self.means)?;
        non_negative("rates.widths", self.widths)?;
        non_negative("rates.recurrent", self.recurrent)?;
        if let Some(g) = &self.gamma {
            check_len("rates.gamma", g.len(), n_rules)?;
            for (i, &v) in g.iter().enumerate() {
                positive(format!("rates.gamma[{i}]"), v)?;
            }
        }
        Ok(())
    }
}

/// Leakage against parameter drift, applied to the output weights
/// (consequents) and recurrent weights only — never to means and widths,
/// which a pull towards zero would destroy.
///
/// ```text
/// None:                    θ̇ = η Γ (∂f̂/∂θ)ᵀ α
/// Sigma { σ }:             θ̇ = η Γ [(∂f̂/∂θ)ᵀ α − σ θ]         (Ioannou's σ-modification)
/// EModification { κ }:     θ̇ = η Γ [(∂f̂/∂θ)ᵀ α − κ ‖α‖ θ]     (Narendra's e-modification,
///                                                             Lewis 1995's −κ‖α‖F Ŵ)
/// ```
///
/// Serialised as `"none"`, `{ "sigma": { "sigma": 0.01 } }` or
/// `{ "e_modification": { "kappa": 0.1 } }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Leakage {
    /// No leakage (the paper).
    #[default]
    None,
    /// σ-modification with `σ ≥ 0`.
    Sigma {
        /// Leakage gain.
        sigma: f64,
    },
    /// e-modification with `κ ≥ 0`.
    EModification {
        /// Leakage gain.
        kappa: f64,
    },
}

impl Leakage {
    /// Checks the gain; an error names its key as serialised
    /// (`leakage.sigma.sigma`, `leakage.e_modification.kappa`).
    fn validate(&self) -> Result<(), ControlError> {
        match *self {
            Leakage::None => Ok(()),
            Leakage::Sigma { sigma } => non_negative("leakage.sigma.sigma", sigma),
            Leakage::EModification { kappa } => non_negative("leakage.e_modification.kappa", kappa),
        }
    }

    /// The leakage coefficient `c` of `−c θ` for sliding variable `alpha`.
    fn coefficient(&self, alpha: &[f64]) -> f64 {
        match *self {
            Leakage::None => 0.0,
            Leakage::Sigma { sigma } => sigma,
            Leakage::EModification { kappa } => {
                kappa * alpha.iter().map(|a| a * a).sum::<f64>().sqrt()
            }
        }
    }
}

/// Options users of such controllers ask for. [`Default`] is the
/// paper-literal configuration: `Sign` robust term and everything else off.
///
/// Serde: every field is optional (`#[serde(default)]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptOptions {
    /// The robust term `u_R` (default `Sign`, Eq. (25)).
    pub robust: RobustTerm,
    /// Projection: widths are kept `≥ width_floor > 0` after each step.
    pub width_floor: Option<f64>,
    /// Projection: every parameter is kept in `[−param_bound, param_bound]`
    /// after each step (a box projection, componentwise).
    pub param_bound: Option<f64>,
    /// Leakage against parameter drift (default none).
    pub leakage: Leakage,
    /// Torque saturation `|τ_i| ≤ torque_limit[i]`; clipping is reported in
    /// [`Telemetry::saturated`].
    pub torque_limit: Option<Vec<f64>>,
}

impl AdaptOptions {
    /// Checks the options for `dof` joints.
    pub fn validate(&self, dof: usize) -> Result<(), ControlError> {
        self.robust.validate()?;
        if let Some(f) = self.width_floor {
            positive("width_floor", f)?;
        }
        if let Some(b) = self.param_bound {
            positive("param_bound", b)?;
        }
        if let (Some(f), Some(b)) = (self.width_floor, self.param_bound)
            && f > b
        {
            return Err(ControlError::InvalidParameter {
                name: "width_floor".to_owned(),
                value: f,
                reason: "must not exceed param_bound",
            });
        }
        self.leakage.validate()?;
        if let Some(l) = &self.torque_limit {
            check_len("torque_limit", l.len(), dof)?;
            for (i, &v) in l.iter().enumerate() {
                positive(format!("torque_limit[{i}]"), v)?;
            }
        }
        Ok(())
    }
}

/// One parameter group with its learning rate.
#[derive(Debug, Clone, PartialEq)]
struct Group {
    kind: ParamKind,
    start: usize,
    end: usize,
    rate: f64,
}

/// The continuous-time gradient update law shared by every adaptive
/// controller here:
///
/// ```text
/// θ̇_g = η_g Γ_g [ (∂f̂/∂θ_g)ᵀ α − c θ_g ]
/// ```
///
/// with `c` the [`Leakage`] coefficient (output and recurrent weights only)
/// and `Γ_g` the diagonal `Γ` over rules on the consequents (identity
/// elsewhere). For the TSK fuzzy CMAC `f̂_j = (P_j X)ᵀ r` this is exactly
/// Eqs. (22)–(24) written for several outputs: `Ṗ_j = η₁ Γ r Xᵀ α_j`,
/// `ṁ = η₂ Σ_j r_m P_j X α_j`, `v̇ = η₃ Σ_j r_v P_j X α_j`; for CMAC, RCMAC
/// and RBF it is their published gradient laws.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptationLaw {
    groups: Vec<Group>,
    gamma: Vec<f64>,
    n_rules: usize,
    n_terms: usize,
    consequent_start: usize,
    leakage: Leakage,
    grad: Vec<f64>,
}

/// The projection `Π` of [`AdaptOptions`] (box, then width floor).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Projection {
    bound: Option<f64>,
    floor: Option<f64>,
}

impl Projection {
    /// No projection.
    const NONE: Self = Self {
        bound: None,
        floor: None,
    };

    fn of(options: &AdaptOptions) -> Self {
        Self {
            bound: options.param_bound,
            floor: options.width_floor,
        }
    }

    fn is_active(&self) -> bool {
        self.bound.is_some() || self.floor.is_some()
    }
}

impl AdaptationLaw {
    /// Builds the law for an approximator's parameter layout, validating the
    /// rates and leakage.
    pub fn new<A: Approximator>(
        approx: &A,
        rates: &LearningRates,
        leakage: Leakage,
    ) -> Result<Self, ControlError> {
        let n_rules = approx.n_rules();
        rates.validate(n_rules)?;
        leakage.validate()?;
        let n_params = approx.params().len();
        let mut groups = Vec::with_capacity(approx.param_groups().len());
        let mut n_terms = 0;
        let mut consequent_start = 0;
        for g in approx.param_groups() {
            if g.range.start > g.range.end || g.range.end > n_params {
                return Err(ControlError::ParamLayout {
                    reason: "parameter group out of range",
                    len: g.range.end,
                });
            }
            if g.kind == ParamKind::Consequents {
                let per = approx.n_outputs() * n_rules;
                let len = g.range.len();
                if per == 0 || len % per != 0 || len == 0 {
                    return Err(ControlError::ParamLayout {
                        reason: "consequent block is not n_outputs · n_rules · n_terms long",
                        len,
                    });
                }
                n_terms = len / per;
                consequent_start = g.range.start;
            }
            groups.push(Group {
                kind: g.kind,
                start: g.range.start,
                end: g.range.end,
                rate: rates.rate(g.kind),
            });
        }
        let gamma = rates.gamma.clone().unwrap_or_else(|| vec![1.0; n_rules]);
        Ok(Self {
            groups,
            gamma,
            n_rules,
            n_terms,
            consequent_start,
            leakage,
            grad: vec![0.0; n_params],
        })
    }

    /// Whether any group adapts (some rate is positive).
    pub fn is_adaptive(&self) -> bool {
        self.groups.iter().any(|g| g.rate > 0.0)
    }

    /// The `Γ` entry of consequent parameter `index` (flat index into θ).
    #[inline]
    fn gamma_at(&self, index: usize) -> f64 {
        let k = index - self.consequent_start;
        self.gamma[(k / self.n_terms) % self.n_rules]
    }

    /// Writes the continuous-time parameter rate `θ̇` at input `x` and
    /// sliding variable `alpha` into `theta_dot` (length `params().len()`),
    /// with `ws` the approximator's workspace. Does not allocate.
    pub fn rate_into<A: Approximator>(
        &mut self,
        approx: &A,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        alpha: &[f64],
        theta_dot: &mut [f64],
    ) -> Result<(), ControlError> {
        self.scaled_rate_into(approx, ws, x, alpha, 1.0, theta_dot)
    }

    /// `scale · θ̇` into `out` (the forward-Euler step for `scale = T_s`).
    pub(crate) fn scaled_rate_into<A: Approximator>(
        &mut self,
        approx: &A,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        alpha: &[f64],
        scale: f64,
        theta_dot: &mut [f64],
    ) -> Result<(), ControlError> {
        self.step_into(approx, ws, x, alpha, scale, Projection::NONE, theta_dot)
    }

    /// The whole parameter step of one update in one pass over θ: `scale · θ̇`
    /// (the forward-Euler step for `scale = T_s`), projected by `proj`
    /// (`Π(θ + step) − θ`), into `step`.
    pub(crate) fn step_into<A: Approximator>(
        &mut self,
        approx: &A,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        alpha: &[f64],
        scale: f64,
        proj: Projection,
        step: &mut [f64],
    ) -> Result<(), ControlError> {
        check_len("theta_dot", step.len(), self.grad.len())?;
        check_len("theta", approx.params().len(), self.grad.len())?;
        approx.vjp_into(ws, x, alpha, &mut self.grad)?;
        let c = self.leakage.coefficient(alpha);
        let theta = approx.params();
        for g in &self.groups {
            let leaky = matches!(g.kind, ParamKind::Consequents | ParamKind::RecurrentWeights);
            let range = g.start..g.end;
            let (grad, th, out) = (
                &self.grad[range.clone()],
                &theta[range.clone()],
                &mut step[range],
            );
            let floor = if g.kind == ParamKind::Widths {
                proj.floor
            } else {
                None
            };
            // One monomorphic loop per (leakage, projection) case, so the
            // per-entry work has no branch on the options. The projections
            // are those of `Π`: the box, then the width floor, then the
            // difference to θ (all of them are `(θ + s) − θ` when any
            // projection is on, even for a group that neither bound moves).
            match (proj.is_active(), proj.bound, floor) {
                (false, _, _) => self.group_pass(g, leaky, c, scale, grad, th, out, |_, s| s),
                (true, None, None) => {
                    self.group_pass(g, leaky, c, scale, grad, th, out, |t, s| (t + s) - t)
                }
                (true, Some(b), None) => {
                    self.group_pass(g, leaky, c, scale, grad, th, out, |t, s| {
                        (t + s).clamp(-b, b) - t
                    })
                }
                (true, None, Some(f)) => {
                    self.group_pass(g, leaky, c, scale, grad, th, out, |t, s| (t + s).max(f) - t)
                }
                (true, Some(b), Some(f)) => {
                    self.group_pass(g, leaky, c, scale, grad, th, out, |t, s| {
                        (t + s).clamp(-b, b).max(f) - t
                    })
                }
            }
        }
        Ok(())
    }

    /// The step of [`AdaptationLaw::step_into`] as an [`fcmac::StepRule`],
    /// for the approximators' fused kernel ([`Approximator::adapt_fused`]).
    fn rule(&self, alpha: &[f64], scale: f64, proj: Projection) -> StepRule<'_> {
        let rate = |kind| {
            self.groups
                .iter()
                .find(|g| g.kind == kind)
                .map_or(0.0, |g| g.rate)
        };
        StepRule {
            scale,
            consequents: rate(ParamKind::Consequents),
            means: rate(ParamKind::Means),
            widths: rate(ParamKind::Widths),
            recurrent: rate(ParamKind::RecurrentWeights),
            gamma: &self.gamma,
            leakage: self.leakage.coefficient(alpha),
            bound: proj.bound,
            floor: proj.floor,
        }
    }

    /// One adaptation step `θ ← θ + Π(θ + T_s θ̇) − θ` of `approx`: its fused
    /// kernel when it has one ([`Approximator::adapt_fused`], the same
    /// bits), otherwise [`AdaptationLaw::step_into`] into `step`, then
    /// [`Approximator::apply_step`].
    pub(crate) fn adapt<A: Approximator>(
        &mut self,
        approx: &mut A,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        alpha: &[f64],
        scale: f64,
        proj: Projection,
        step: &mut [f64],
    ) -> Result<(), ControlError> {
        if approx.adapt_fused(ws, x, alpha, &self.rule(alpha, scale, proj))? {
            return Ok(());
        }
        self.step_into(approx, ws, x, alpha, scale, proj, step)?;
        approx.apply_step(ws, step)?;
        Ok(())
    }

    /// One group of [`AdaptationLaw::step_into`]: `out_k = proj(θ_k, gain_k (d_k − c θ_k))`
    /// (`gain_k d_k` for groups without leakage).
    #[inline(always)]
    fn group_pass(
        &self,
        g: &Group,
        leaky: bool,
        c: f64,
        scale: f64,
        grad: &[f64],
        th: &[f64],
        out: &mut [f64],
        proj: impl Fn(f64, f64) -> f64,
    ) {
        let entry = |o: &mut f64, s: f64, t: f64| *o = proj(t, s);
        if g.kind == ParamKind::Consequents {
            // Blocks of `n_terms` entries share one rule `l` and one Γ_l
            // (layout `(o · n_rules + l) · n_terms + t`).
            // `l` = block index mod n_rules, kept by a wrapping counter
            // (no integer division per block).
            let mut l = 0;
            for ((out, grad), th) in out
                .chunks_exact_mut(self.n_terms)
                .zip(grad.chunks_exact(self.n_terms))
                .zip(th.chunks_exact(self.n_terms))
            {
                let gain = scale * g.rate * self.gamma[l];
                l += 1;
                if l == self.n_rules {
                    l = 0;
                }
                for ((o, d), &t) in out.iter_mut().zip(grad).zip(th) {
                    entry(o, gain * (d - c * t), t);
                }
            }
        } else if leaky {
            let gain = scale * g.rate;
            for ((o, d), &t) in out.iter_mut().zip(grad).zip(th) {
                entry(o, gain * (d - c * t), t);
            }
        } else {
            let gain = scale * g.rate;
            for ((o, d), &t) in out.iter_mut().zip(grad).zip(th) {
                entry(o, gain * d, t);
            }
        }
    }

    /// The parameter part of the Lyapunov function (26):
    /// `Σ_g 1/(2η_g) θ̃_gᵀ Γ_g⁻¹ θ̃_g` with `θ̃ = θ* − θ̂`, over the groups that
    /// adapt (`η_g > 0`); fixed groups contribute nothing (the analysis
    /// assumes them at their optimal values). For the TSK consequents this
    /// is `1/(2η₁) Σ_j tr(P̃_jᵀ Γ⁻¹ P̃_j)`.
    pub fn parameter_energy(
        &self,
        theta_hat: &[f64],
        theta_star: &[f64],
    ) -> Result<f64, ControlError> {
        check_len("theta_hat", theta_hat.len(), self.grad.len())?;
        check_len("theta_star", theta_star.len(), self.grad.len())?;
        let mut v = 0.0;
        for g in self.groups.iter().filter(|g| g.rate > 0.0) {
            for i in g.start..g.end {
                let d = theta_star[i] - theta_hat[i];
                let gamma = if g.kind == ParamKind::Consequents {
                    self.gamma_at(i)
                } else {
                    1.0
                };
                v += d * d / (2.0 * g.rate * gamma);
            }
        }
        Ok(v)
    }
}

/// The adaptive controller of Eq. (19), `τ = f̂(X) + K_v α − u_R`, with an
/// approximator `A` and the [`AdaptationLaw`] discretised at the controller
/// period by forward Euler:
///
/// ```text
/// θ_{k+1} = Π( θ_k + T_s θ̇(X_k, α_k, θ_k) )
/// ```
///
/// where `θ̇` is evaluated at the same `X_k` and `α_k` as the torque `τ_k`
/// (so `τ_k` uses `θ_k`), `T_s` is the `period` passed to
/// [`Controller::update`] (`0` evaluates without adapting) and `Π` is the
/// optional projection of [`AdaptOptions`]. After each update
/// [`Approximator::advance`] shifts the recurrent memory.
///
/// The controller owns the approximator (the model) and its
/// [`ApproxWorkspace`] (the scratch), allocated once in
/// [`NeuralController::new`], so that an update does not allocate.
///
/// The paper's four controllers are this type with different approximators
/// and rates (one generic law; see [`AdaptationLaw`]):
/// RATFC (TSK fuzzy CMAC, [`LearningRates::ratfc`]), CMAC
/// ([`LearningRates::cmac`]), RCMAC ([`LearningRates::rcmac`]) and the RBF
/// controller of Lewis et al. (1995) ([`NeuralController::rbf_lewis`]).
///
/// If an update fails (non-finite approximator output or torque, or a
/// rejected parameter step), `tau` is left untouched and the parameters are
/// unchanged.
#[derive(Debug)]
pub struct NeuralController<A: Approximator> {
    approx: A,
    /// Scratch of `approx` (evaluation, VJP, validated step).
    ws: ApproxWorkspace,
    input: InputVector,
    gains: Gains,
    rates: LearningRates,
    options: AdaptOptions,
    law: AdaptationLaw,
    theta0: Vec<f64>,
    sliding: Sliding,
    x: Vec<f64>,
    f_hat: Vec<f64>,
    u_r: Vec<f64>,
    tau: Vec<f64>,
    theta_dot: Vec<f64>,
    saturated: bool,
    param_norm: f64,
}

impl<A: Approximator> NeuralController<A> {
    /// Builds the controller. Checks that the gains, rates and options are
    /// valid, that `approx` has `gains.dof()` outputs and
    /// `input.len(gains.dof())` inputs, and (with a width floor) that the
    /// initial widths respect it.
    pub fn new(
        approx: A,
        input: InputVector,
        gains: Gains,
        rates: LearningRates,
        options: AdaptOptions,
    ) -> Result<Self, ControlError> {
        gains.validate()?;
        let n = gains.dof();
        options.validate(n)?;
        check_len("approximator outputs", approx.n_outputs(), n)?;
        check_len("approximator inputs", approx.n_inputs(), input.len(n))?;
        let law = AdaptationLaw::new(&approx, &rates, options.leakage)?;
        let theta0 = approx.params().to_vec();
        if let Some(i) = theta0.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "initial parameters",
                index: i,
                value: theta0[i],
            });
        }
        if let Some(floor) = options.width_floor {
            for g in approx
                .param_groups()
                .iter()
                .filter(|g| g.kind == ParamKind::Widths)
            {
                for i in g.range.clone() {
                    if theta0[i] < floor {
                        return Err(ControlError::InvalidParameter {
                            name: format!("initial width θ[{i}]"),
                            value: theta0[i],
                            reason: "below width_floor",
                        });
                    }
                }
            }
        }
        let p = theta0.len();
        let param_norm = norm(&theta0);
        Ok(Self {
            x: vec![0.0; input.len(n)],
            ws: approx.workspace(),
            approx,
            input,
            gains,
            rates,
            options,
            law,
            theta0,
            sliding: Sliding::new(n),
            f_hat: vec![0.0; n],
            u_r: vec![0.0; n],
            tau: vec![0.0; n],
            theta_dot: vec![0.0; p],
            saturated: false,
            param_norm,
        })
    }

    /// The RBF controller of Lewis et al. (1995): output weights only
    /// (`F = f·I`, centres and widths fixed) with the e-modification
    /// `Ŵ̇ = F φ αᵀ − κ ‖α‖ F Ŵ`, and the other options paper-literal.
    pub fn rbf_lewis(
        approx: A,
        input: InputVector,
        gains: Gains,
        f: f64,
        kappa: f64,
    ) -> Result<Self, ControlError> {
        let options = AdaptOptions {
            leakage: Leakage::EModification { kappa },
            ..AdaptOptions::default()
        };
        Self::new(
            approx,
            input,
            gains,
            LearningRates::consequents_only(f),
            options,
        )
    }

    /// Approximator output `f̂(X)` at the last update.
    pub fn f_hat(&self) -> &[f64] {
        &self.f_hat
    }

    /// The approximator.
    pub fn approximator(&self) -> &A {
        &self.approx
    }

    /// Mutable access to the approximator (e.g. to set parameters in a
    /// test); [`Controller::reset`] restores the parameters held at
    /// construction.
    pub fn approximator_mut(&mut self) -> &mut A {
        &mut self.approx
    }

    /// The NN input `X` of the last update.
    pub fn input(&self) -> &[f64] {
        &self.x
    }

    /// Which NN input is used.
    pub fn input_vector(&self) -> InputVector {
        self.input
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The learning rates.
    pub fn rates(&self) -> &LearningRates {
        &self.rates
    }

    /// The options.
    pub fn options(&self) -> &AdaptOptions {
        &self.options
    }

    /// The update law (for Lyapunov analyses: [`AdaptationLaw::parameter_energy`]).
    pub fn law(&self) -> &AdaptationLaw {
        &self.law
    }

    /// Writes the continuous-time parameter rate `θ̇` at the `X` and `α` of
    /// the last update into `theta_dot`, without changing anything (for
    /// continuous-time closed-loop analyses; `update` with `period = 0`
    /// computes `X` and `α` without adapting).
    pub fn parameter_rate_into(&mut self, theta_dot: &mut [f64]) -> Result<(), ControlError> {
        self.law.rate_into(
            &self.approx,
            &mut self.ws,
            &self.x,
            &self.sliding.alpha,
            theta_dot,
        )
    }
}

/// ‖x‖ with the workspace's one sum of squares (so it equals the
/// approximators' cached `param_norm_squared().sqrt()` bit for bit).
fn norm(x: &[f64]) -> f64 {
    fcmac::sum_of_squares(x).sqrt()
}

impl<A: Approximator> Controller for NeuralController<A> {
    fn dof(&self) -> usize {
        self.gains.dof()
    }

    fn update(
        &mut self,
        t: f64,
        period: f64,
        measured: Measurement<'_>,
        reference: ReferenceSample<'_>,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        let _ = t;
        let n = self.dof();
        check_update(n, period, &measured, &reference, tau)?;
        self.sliding
            .compute(&self.gains.lambda, &measured, &reference)?;
        self.input
            .fill(&self.sliding, &measured, &reference, &mut self.x);
        self.approx
            .evaluate_into(&mut self.ws, &self.x, &mut self.f_hat)?;
        if let Some(i) = self.f_hat.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "f_hat",
                index: i,
                value: self.f_hat[i],
            });
        }
        self.options
            .robust
            .u_r_into(self.gains.mu, &self.sliding.alpha, &mut self.u_r);
        let mut saturated = false;
        for i in 0..n {
            let mut v = self.f_hat[i] + self.gains.kv[i] * self.sliding.alpha[i] - self.u_r[i];
            if !v.is_finite() {
                return Err(ControlError::NonFinite {
                    what: "tau",
                    index: i,
                    value: v,
                });
            }
            if let Some(lim) = &self.options.torque_limit
                && v.abs() > lim[i]
            {
                v = v.clamp(-lim[i], lim[i]);
                saturated = true;
            }
            self.tau[i] = v;
        }
        if period > 0.0 && self.law.is_adaptive() {
            // The VJP, the step, its projection `Π` and θ + step in one pass.
            self.law.adapt(
                &mut self.approx,
                &mut self.ws,
                &self.x,
                &self.sliding.alpha,
                period,
                Projection::of(&self.options),
                &mut self.theta_dot,
            )?;
            // ‖θ‖ for the telemetry: the sum of squares comes from the pass
            // that applied the step (`fcmac::sum_of_squares`, the same bits as `norm`).
            self.param_norm = self.approx.param_norm_squared().sqrt();
        }
        self.approx.advance(&self.ws);
        self.saturated = saturated;
        tau.copy_from_slice(&self.tau);
        Ok(())
    }

    fn reset(&mut self) {
        // The initial parameters were accepted by the approximator when it was
        // built (and checked finite in `new`), so setting them back cannot fail.
        self.approx
            .set_params(&self.theta0)
            .expect("initial parameters are valid");
        self.approx.reset_state();
        self.sliding.clear();
        self.x.fill(0.0);
        self.f_hat.fill(0.0);
        self.u_r.fill(0.0);
        self.tau.fill(0.0);
        self.saturated = false;
        self.param_norm = norm(&self.theta0);
    }

    fn telemetry(&self) -> Telemetry<'_> {
        Telemetry {
            alpha: &self.sliding.alpha,
            f_hat: &self.f_hat,
            u_r: &self.u_r,
            saturated: self.saturated,
            param_norm: Some(self.param_norm),
        }
    }
}

#[cfg(test)]
mod tests {
    use fcmac::{ConsequentForm, FcmacError, Init, ParamGroup, Tfcmac, TfcmacSpec};

    use super::*;

    fn net() -> Tfcmac {
        Tfcmac::from_spec(&TfcmacSpec {
            ranges: vec![[-0.5, 0.5]; 10],
            layers: 2,
            blocks: 3,
            n_outputs: 2,
            width_scale: 2.0,
            consequent: ConsequentForm::PaperLinear,
            init: Init::Uniform {
                amplitude: 0.3,
                seed: 7,
            },
        })
        .unwrap()
    }

    /// A TFCMAC that lists its parameter groups in reverse order (a valid
    /// layout that does not tile θ in index order).
    struct Reversed {
        net: Tfcmac,
        groups: Vec<ParamGroup>,
    }

    impl Approximator for Reversed {
        fn n_inputs(&self) -> usize {
            self.net.n_inputs()
        }
        fn n_outputs(&self) -> usize {
            self.net.n_outputs()
        }
        fn n_rules(&self) -> usize {
            self.net.n_rules()
        }
        fn params(&self) -> &[f64] {
            self.net.params()
        }
        fn param_groups(&self) -> &[ParamGroup] {
            &self.groups
        }
        fn workspace(&self) -> ApproxWorkspace {
            self.net.workspace()
        }
        fn evaluate_into(
            &self,
            ws: &mut ApproxWorkspace,
            x: &[f64],
            y: &mut [f64],
        ) -> Result<(), FcmacError> {
            self.net.evaluate_into(ws, x, y)
        }
        fn vjp_into(
            &self,
            ws: &mut ApproxWorkspace,
            x: &[f64],
            c: &[f64],
            grad: &mut [f64],
        ) -> Result<(), FcmacError> {
            self.net.vjp_into(ws, x, c, grad)
        }
        fn set_params(&mut self, theta: &[f64]) -> Result<(), FcmacError> {
            self.net.set_params(theta)
        }
        fn apply_step(&mut self, ws: &mut ApproxWorkspace, step: &[f64]) -> Result<(), FcmacError> {
            self.net.apply_step(ws, step)
        }
    }

    fn drive<A: Approximator>(ctl: &mut NeuralController<A>, k: usize) {
        let t = k as f64 * 1e-3;
        let q = [0.1 * (3.0 * t).sin() + 0.05, -0.08 * t.cos()];
        let qd = [0.3 * (3.0 * t).cos(), 0.08 * t.sin()];
        let (qr, qdr, qddr) = ([0.1 * t.sin(); 2], [0.1 * t.cos(); 2], [-0.1 * t.sin(); 2]);
        let mut tau = [0.0; 2];
        ctl.update(
            t,
            1e-3,
            Measurement { q: &q, dq: &qd },
            ReferenceSample {
                q: &qr,
                dq: &qdr,
                ddq: &qddr,
            },
            &mut tau,
        )
        .unwrap();
    }

    /// The one-pass step (law and projection fused) gives the same θ
    /// whatever the order of the parameter groups, and the telemetry ‖θ‖ is
    /// `norm(params())` of the new θ to the last bit, with and without each
    /// projection and leakage.
    #[test]
    fn telemetry_norm_is_the_norm_of_the_new_parameters_bit_for_bit() {
        let cases = [
            AdaptOptions::default(),
            AdaptOptions {
                width_floor: Some(0.3),
                ..AdaptOptions::default()
            },
            AdaptOptions {
                param_bound: Some(0.31),
                ..AdaptOptions::default()
            },
            AdaptOptions {
                param_bound: Some(0.31),
                width_floor: Some(0.3),
                leakage: Leakage::Sigma { sigma: 0.5 },
                ..AdaptOptions::default()
            },
        ];
        let rates = LearningRates::ratfc(50.0, 0.5, 0.5);
        for options in cases {
            let mut tiled = NeuralController::new(
                net(),
                InputVector::Lewis,
                Gains::paper(),
                rates.clone(),
                options.clone(),
            )
            .unwrap();
            let n = net();
            let mut groups = n.param_groups().to_vec();
            groups.reverse();
            let mut reversed = NeuralController::new(
                Reversed { net: n, groups },
                InputVector::Lewis,
                Gains::paper(),
                rates.clone(),
                options.clone(),
            )
            .unwrap();
            let theta0 = tiled.approximator().params().to_vec();
            for k in 0..200 {
                drive(&mut tiled, k);
                drive(&mut reversed, k);
                let p = tiled.approximator().params();
                let expected = norm(p).to_bits();
                assert_eq!(
                    tiled.telemetry().param_norm.map(f64::to_bits),
                    Some(expected)
                );
                assert_eq!(
                    reversed.telemetry().param_norm.map(f64::to_bits),
                    Some(expected)
                );
                assert_eq!(reversed.approximator().params(), p);
            }
            assert_ne!(tiled.approximator().params(), &theta0[..], "{options:?}");
        }
    }

    /// Any approximator, without its fused kernel: `update` takes the
    /// unfused path (VJP, `step_into`, `apply_step`).
    struct Unfused<A>(A);

    impl<A: Approximator> Approximator for Unfused<A> {
        fn n_inputs(&self) -> usize {
            self.0.n_inputs()
        }
        fn n_outputs(&self) -> usize {
            self.0.n_outputs()
        }
        fn n_rules(&self) -> usize {
            self.0.n_rules()
        }
        fn params(&self) -> &[f64] {
            self.0.params()
        }
        fn param_groups(&self) -> &[ParamGroup] {
            self.0.param_groups()
        }
        fn workspace(&self) -> ApproxWorkspace {
            self.0.workspace()
        }
        fn evaluate_into(
            &self,
            ws: &mut ApproxWorkspace,
            x: &[f64],
            y: &mut [f64],
        ) -> Result<(), FcmacError> {
            self.0.evaluate_into(ws, x, y)
        }
        fn vjp_into(
            &self,
            ws: &mut ApproxWorkspace,
            x: &[f64],
            c: &[f64],
            grad: &mut [f64],
        ) -> Result<(), FcmacError> {
            self.0.vjp_into(ws, x, c, grad)
        }
        fn set_params(&mut self, theta: &[f64]) -> Result<(), FcmacError> {
            self.0.set_params(theta)
        }
        fn apply_step(&mut self, ws: &mut ApproxWorkspace, step: &[f64]) -> Result<(), FcmacError> {
            self.0.apply_step(ws, step)
        }
        fn advance(&mut self, ws: &ApproxWorkspace) {
            self.0.advance(ws)
        }
        fn reset_state(&mut self) {
            self.0.reset_state()
        }
    }

    /// Runs `ctl` with and without the fused step for 300 samples and
    /// requires the same θ, telemetry and torque, bit for bit.
    fn fused_matches_unfused<A: Approximator + Clone>(
        approx: A,
        input: InputVector,
        rates: &LearningRates,
        options: &AdaptOptions,
    ) {
        let mk =
            |a| NeuralController::new(a, input, Gains::paper(), rates.clone(), options.clone());
        let mut fused = mk(approx.clone()).unwrap();
        let mut plain = NeuralController::new(
            Unfused(approx),
            input,
            Gains::paper(),
            rates.clone(),
            options.clone(),
        )
        .unwrap();
        let theta0 = fused.approximator().params().to_vec();
        for k in 0..300 {
            drive(&mut fused, k);
            drive(&mut plain, k);
            let (a, b) = (fused.approximator().params(), plain.approximator().params());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(b), "θ at sample {k}, {options:?}");
            assert_eq!(
                fused.telemetry().param_norm.map(f64::to_bits),
                plain.telemetry().param_norm.map(f64::to_bits)
            );
            assert_eq!(bits(fused.f_hat()), bits(plain.f_hat()));
        }
        assert_ne!(fused.approximator().params(), &theta0[..], "{options:?}");
    }

    /// The fused step with a width floor at the smallest initial width: it
    /// binds (some width ends on it) and the step stays the unfused one.
    fn fused_matches_unfused_at_the_floor<A: Approximator + Clone>(
        approx: A,
        input: InputVector,
        rates: &LearningRates,
    ) {
        let Some(w) = approx.group(fcmac::ParamKind::Widths) else {
            return;
        };
        let floor = approx.params()[w.clone()]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let options = AdaptOptions {
            width_floor: Some(floor),
            ..AdaptOptions::default()
        };
        fused_matches_unfused(approx.clone(), input, rates, &options);
        let mk = |options| {
            NeuralController::new(
                approx.clone(),
                input,
                Gains::paper(),
                rates.clone(),
                options,
            )
            .unwrap()
        };
        let (mut floored, mut free) = (mk(options), mk(AdaptOptions::default()));
        for k in 0..300 {
            drive(&mut floored, k);
            drive(&mut free, k);
            let p = &floored.approximator().params()[w.clone()];
            assert!(p.iter().all(|&v| v >= floor));
        }
        let (a, b) = (
            &floored.approximator().params()[w.clone()],
            &free.approximator().params()[w.clone()],
        );
        assert!(
            b.iter().any(|&v| v < floor),
            "without it a width goes below"
        );
        assert!(a.contains(&floor), "with it that width is held on it");
    }

    #[test]
    fn fused_step_is_the_unfused_step_bit_for_bit() {
        use fcmac::{Cmac, CmacSpec, Rbf, RbfCentres, RbfSpec, RecurrentCmac, RecurrentCmacSpec};
        let init = Init::Uniform {
            amplitude: 0.3,
            seed: 3,
        };
        let ranges = |n| vec![[-0.5, 0.5]; n];
        let options = [
            AdaptOptions::default(),
            AdaptOptions {
                width_floor: Some(0.3),
                ..AdaptOptions::default()
            },
            AdaptOptions {
                param_bound: Some(0.31),
                leakage: Leakage::EModification { kappa: 0.7 },
                ..AdaptOptions::default()
            },
            AdaptOptions {
                param_bound: Some(0.31),
                width_floor: Some(0.3),
                leakage: Leakage::Sigma { sigma: 0.5 },
                ..AdaptOptions::default()
            },
        ];
        let gamma: Vec<f64> = (0..6).map(|l| 0.5 + 0.25 * l as f64).collect();
        let rates = LearningRates {
            gamma: Some(gamma),
            ..LearningRates::ratfc(50.0, 0.5, 0.5)
        };
        let rc_rates = LearningRates::rcmac(50.0, 0.5, 0.5, 0.8);
        let affine = Tfcmac::from_spec(&TfcmacSpec {
            ranges: ranges(10),
            layers: 2,
            blocks: 3,
            n_outputs: 2,
            width_scale: 2.0,
            consequent: ConsequentForm::Affine,
            init,
        })
        .unwrap();
        let cmac = Cmac::from_spec(&CmacSpec {
            ranges: ranges(10),
            layers: 2,
            blocks: 3,
            n_outputs: 2,
            width_scale: 2.0,
            init,
        })
        .unwrap();
        let rcmac = RecurrentCmac::from_spec(&RecurrentCmacSpec {
            ranges: ranges(4),
            layers: 2,
            blocks: 3,
            n_outputs: 2,
            width_scale: 2.0,
            init,
            recurrent_init: init,
        })
        .unwrap();
        let rbf = |adaptive_centres| {
            Rbf::from_spec(&RbfSpec {
                ranges: ranges(4),
                centres: RbfCentres::Diagonal { count: 5 },
                n_outputs: 2,
                width_scale: 2.0,
                adaptive_centres,
                init,
            })
            .unwrap()
        };
        for o in &options {
            fused_matches_unfused(net(), InputVector::Lewis, &rates, o);
            fused_matches_unfused(affine.clone(), InputVector::Lewis, &rates, o);
            fused_matches_unfused(cmac.clone(), InputVector::Lewis, &rates, o);
            fused_matches_unfused(rcmac.clone(), InputVector::State, &rc_rates, o);
            let rbf_rates = LearningRates::ratfc(50.0, 0.5, 0.0);
            fused_matches_unfused(rbf(true), InputVector::State, &rbf_rates, o);
            fused_matches_unfused(rbf(false), InputVector::State, &rbf_rates, o);
        }
        // Slow consequents, started negative: the widths' gradient keeps the
        // sign `α` gives it and some widths shrink onto the floor (fast
        // consequents align `w` with `α` and every width grows).
        let neg = Init::Constant { value: -0.3 };
        let slow = LearningRates::ratfc(1e-3, 0.5, 50.0);
        let slow_rc = LearningRates::rcmac(1e-3, 0.5, 50.0, 0.8);
        let tsk = |consequent| {
            Tfcmac::from_spec(&TfcmacSpec {
                ranges: ranges(10),
                layers: 2,
                blocks: 3,
                n_outputs: 2,
                width_scale: 2.0,
                consequent,
                init: neg,
            })
            .unwrap()
        };
        let cmac_neg = Cmac::from_spec(&CmacSpec {
            ranges: ranges(10),
            layers: 2,
            blocks: 3,
            n_outputs: 2,
            width_scale: 2.0,
            init: neg,
        })
        .unwrap();
        let rcmac_neg = RecurrentCmac::from_spec(&RecurrentCmacSpec {
            ranges: ranges(4),
            layers: 2,
            blocks: 3,
            n_outputs: 2,
            width_scale: 2.0,
            init: neg,
            recurrent_init: init,
        })
        .unwrap();
        fused_matches_unfused_at_the_floor(
            tsk(ConsequentForm::PaperLinear),
            InputVector::Lewis,
            &slow,
        );
        fused_matches_unfused_at_the_floor(tsk(ConsequentForm::Affine), InputVector::Lewis, &slow);
        fused_matches_unfused_at_the_floor(cmac_neg, InputVector::Lewis, &slow);
        fused_matches_unfused_at_the_floor(rcmac_neg, InputVector::State, &slow_rc);
    }

    /// The fused kernel applies the step when nothing can fail, and declines
    /// (θ unchanged) where the unfused path reports an error.
    #[test]
    fn fused_step_declines_where_the_unfused_path_fails() {
        let mut n = net();
        let mut ws = n.workspace();
        let x: Vec<f64> = (0..10).map(|i| 0.03 * i as f64 - 0.1).collect();
        let mut y = [0.0; 2];
        n.evaluate_into(&mut ws, &x, &mut y).unwrap();
        let gamma = vec![1.0; n.n_rules()];
        let rule = |widths| StepRule {
            scale: 1e-3,
            consequents: 10.0,
            means: 0.1,
            widths,
            recurrent: 0.0,
            gamma: &gamma,
            leakage: 0.0,
            bound: None,
            floor: None,
        };
        let before = n.params().to_vec();
        assert!(
            n.adapt_fused(&mut ws, &x, &[0.5, -0.2], &rule(0.1))
                .unwrap()
        );
        assert_ne!(n.params(), &before[..]);
        // A huge width rate drives some width negative: declined, θ kept,
        // and the unfused step reports the width.
        let before = n.params().to_vec();
        n.evaluate_into(&mut ws, &x, &mut y).unwrap();
        assert!(
            !n.adapt_fused(&mut ws, &x, &[0.5, -0.2], &rule(-1e12))
                .unwrap()
        );
        assert_eq!(n.params(), &before[..]);
        // A non-finite cotangent is the VJP's own error.
        assert!(matches!(
            n.adapt_fused(&mut ws, &x, &[f64::NAN, 0.0], &rule(0.1)),
            Err(FcmacError::NonFinite { what: "c", .. })
        ));
    }
}
