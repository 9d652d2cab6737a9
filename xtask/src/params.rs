//! The parameter table of the report: every value the run uses, whether the
//! paper states it, and — where it does not — why this value.

use sim::Scenario;
use sim::spec::{ApproximatorSpec, ControllerKind};

use crate::paper;

/// One row of the parameter table of the report.
#[derive(Debug, Clone)]
pub(crate) struct ParamRow {
    /// Parameter.
    pub(crate) name: String,
    /// Value used.
    pub(crate) value: String,
    /// Where it comes from: `paper` or `chosen`.
    pub(crate) source: &'static str,
    /// Why this value (empty for stated values).
    pub(crate) reason: String,
}

fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|e| format!("<{e}>"))
}

fn stated(name: &str, value: String) -> ParamRow {
    ParamRow {
        name: name.to_owned(),
        value,
        source: "paper",
        reason: String::new(),
    }
}

fn chosen(name: &str, value: String, reason: &str) -> ParamRow {
    ParamRow {
        name: name.to_owned(),
        value,
        source: "chosen",
        reason: reason.to_owned(),
    }
}

/// The rows for `scenario`.
pub(crate) fn rows(sc: &Scenario) -> Vec<ParamRow> {
    let mut rows = vec![
        stated("plant model (Eqs. 29–30)", json(&sc.plant.model)),
        stated("friction F(q̇) (Eq. 31)", json(&sc.plant.friction)),
        stated("disturbance τ_d (Eq. 31)", json(&sc.plant.disturbance)),
        stated("reference q_d(t) (Eqs. 32–33)", json(&sc.reference)),
        stated(
            "faults (payload, mismatch, noise, delay, torque limit)",
            match &sc.faults {
                Some(f) if !f.is_empty() => json(f),
                _ => "none (nominal run, as in the paper)".to_owned(),
            },
        ),
        ParamRow {
            name: "initial state q(0), q̇(0)".to_owned(),
            value: format!(
                "q = {:?}, q̇ = {:?}",
                sc.initial_state.q, sc.initial_state.dq
            ),
            source: "paper",
            reason: "The paper prints it as [q₁d, q̇₁d, q₂d, q̇₂d] = [0.09, 0, −0.09, 0], but \
                     q_d(0) = 0.1 sin 0 = 0, so it can only be the plant's initial state."
                .to_owned(),
        },
        chosen(
            "duration",
            format!("{} s", sc.duration),
            "Not stated. 10 s holds the initial transient and about 1.6 periods (2π s) of the \
             reference; the RMSE falls roughly as 1/√T because the transient dominates it, so \
             the sensitivity section gives 10, 20 and 40 s.",
        ),
        chosen(
            "sample time T_s",
            format!("{} s", sc.sample_time),
            "Not stated. 1 kHz is a usual rate for manipulator torque control and small against \
             the closed-loop time constants (1/Λ = 25 ms, M/K_v); the sensitivity section halves \
             and doubles it.",
        ),
        chosen(
            "integrator",
            json(&sc.integrator),
            "Not stated. The controller holds τ over each sample (zero-order hold) and the plant \
             is integrated between samples; RK4 with fixed steps is deterministic and accurate \
             far below the RMSE values compared (the sim crate cross-checks it against \
             Dormand–Prince).",
        ),
        chosen(
            "RMSE window",
            "all controller samples t_k = k·T_s, k = 0…N (t = 0 included)".to_owned(),
            "Not stated. Table 1's values are of the order of the initial error 0.09 rad spread \
             over the run, so the initial transient is included; the duration sensitivity shows \
             how much the window matters.",
        ),
    ];
    for c in &sc.controllers {
        let label = paper::label(&c.name);
        rows.push(stated(
            &format!("{label}: K_v, Λ, μ"),
            format!(
                "K_v = {:?}, Λ = {:?}, μ = {}",
                c.gains.kv, c.gains.lambda, c.gains.mu
            ),
        ));
        let options_reason = if c.kind == ControllerKind::Pd {
            "PD uses none of these.".to_owned()
        } else {
            let o = &c.options;
            let mut parts = vec![format!(
                "Robust term {}: {}.",
                json(&o.robust),
                if o.robust == adaptive_control::RobustTerm::Sign {
                    "the paper's u_R = −μ sgn(α), Eq. (25)"
                } else {
                    "NOT the paper's sign term"
                }
            )];
            if let Some(w) = o.width_floor {
                parts.push(format!(
                    "width_floor = {w}: keeps the adapted Gaussian widths positive, a safeguard \
                     law (24) lacks (a width through zero makes r undefined)."
                ));
            }
            if o.param_bound.is_some() || o.leakage != adaptive_control::Leakage::None {
                parts.push("Projection or leakage on: a departure from laws (22)–(24).".to_owned());
            } else {
                parts.push("No projection or leakage, as in laws (22)–(24).".to_owned());
            }
            if o.torque_limit.is_some() {
                parts.push("A torque limit, which the paper does not have.".to_owned());
            }
            parts.join(" ")
        };
        rows.push(chosen(
            &format!("{label}: robust term, projection, leakage, torque limit"),
            json(&c.options),
            &options_reason,
        ));
        if let Some(x) = &c.input {
            rows.push(chosen(
                &format!("{label}: NN input vector X"),
                json(x),
                "Not stated; searched by `cargo xtask tune` for every scheme alike (categorical, \
                 half the budget each). `lewis` is X = [e, ė, q_d, q̇_d, q̈_d], the input of Lewis \
                 et al. (the reference [22] the paper cites for the control law (6)); f*(x) = M \
                 q̈_r + V q̇_r + G + F depends on exactly these signals. `state` is X = [q, q̇]. \
                 The input ranges follow from the input by the same rule for every scheme.",
            ));
        }
        if let Some(r) = &c.rates {
            rows.push(chosen(
                &format!(
                    "{label}: learning rates η₁ (consequents), η₂ (means), η₃ (widths), recurrent"
                ),
                format!(
                    "η₁ = {}, η₂ = {}, η₃ = {}, recurrent = {}",
                    r.consequents, r.means, r.widths, r.recurrent
                ),
                "Not stated. Chosen by `cargo xtask tune` with the same budget and objective as \
                 every other scheme (see the tuning record); a zero rate holds that group fixed.",
            ));
            rows.push(chosen(
                &format!("{label}: adaptive gain Γ"),
                match &r.gamma {
                    Some(g) => format!("diag {g:?}"),
                    None => "I (identity)".to_owned(),
                },
                "Not stated beyond Γ = Γᵀ > 0. The identity, since η₁ already scales the \
                 consequent law and a non-uniform Γ would be a further free choice per rule.",
            ));
        }
        if let Some(a) = &c.approximator {
            let (structure, reason) = match a {
                ApproximatorSpec::Tfcmac(s) => (
                    format!(
                        "n_j = {} layers, n_k = {} blocks, width_scale = {}, consequent {:?}, init {}",
                        s.layers,
                        s.blocks,
                        s.width_scale,
                        s.consequent,
                        json(&s.init)
                    ),
                    "Not stated (Fig. 3 only illustrates 4 layers × 2 blocks). Layers, blocks and \
                     width chosen by the equal-budget tuner; the consequents start at zero so \
                     that f̂ = 0 at t = 0 and all knowledge is learnt online; means are placed \
                     CMAC-style (each layer's blocks shifted) over the input ranges and widths \
                     are width_scale × one block.",
                ),
                ApproximatorSpec::Cmac(s) => (
                    format!(
                        "n_j = {} layers, n_k = {} blocks, width_scale = {}, init {}",
                        s.layers,
                        s.blocks,
                        s.width_scale,
                        json(&s.init)
                    ),
                    "Not stated (the paper only cites [29]). Same placement rule and the same \
                     tuner as TFCMAC; singleton weights start at zero.",
                ),
                ApproximatorSpec::Rcmac(s) => (
                    format!(
                        "n_j = {} layers, n_k = {} blocks, width_scale = {}, init {}, recurrent init {}",
                        s.layers,
                        s.blocks,
                        s.width_scale,
                        json(&s.init),
                        json(&s.recurrent_init)
                    ),
                    "Not stated (the paper only cites [30]). Same placement rule and tuner as \
                     CMAC, plus recurrent weights.",
                ),
                ApproximatorSpec::Rbf(s) => (
                    format!(
                        "centres {}, width_scale = {}, adaptive centres {}, init {}",
                        json(&s.centres),
                        s.width_scale,
                        s.adaptive_centres,
                        json(&s.init)
                    ),
                    "Not stated (the paper cites [18]). Fixed Gaussian centres with adaptive \
                     output weights, as in Lewis-style RBF robot control; number of centres and \
                     width chosen by the same tuner.",
                ),
            };
            rows.push(chosen(
                &format!("{label}: structure and initial values"),
                structure,
                reason,
            ));
            let ranges = a.ranges();
            rows.push(chosen(
                &format!("{label}: input ranges (quantisation of X)"),
                format!("{ranges:?}"),
                "Not stated. Derived from the input by one rule for every scheme, to cover the \
                 signals of this scenario. For `lewis`: |e| ≤ 0.1 rad (|e(0)| = 0.09), |ė| ≤ 0.5 \
                 rad/s (the initial transient), |q_d|, |q̇_d|, |q̈_d| ≤ 0.12 (amplitude 0.1 plus \
                 20 %). For `state`, through q = q_d − e and q̇ = q̇_d − ė: |q| ≤ 0.12 + 0.1 = 0.22 \
                 rad and |q̇| ≤ 0.12 + 0.5 = 0.62 rad/s.",
            ));
        }
    }
    rows
}
