//! What the paper publishes: Table 1, the stated gains, plant and initial
//! state (Guan, Lin et al. 2018, Section V).

/// The four neural-network schemes of Table 1, in the paper's row order, as
/// `(scenario controller name, label)`.
pub(crate) const SCHEMES: [(&str, &str); 4] = [
    ("rbf", "RBF"),
    ("cmac", "CMAC"),
    ("rcmac", "RCMAC"),
    ("tfcmac", "TFCMAC"),
];

/// The two references run beside the schemes, as `(name, label)`.
pub(crate) const REFERENCES: [(&str, &str); 2] = [
    ("pd", "PD"),
    ("computed-torque", "Computed torque (exact model)"),
];

/// Table 1 of the paper: RMSE of joint 1 and joint 2 (rad), per scheme.
pub(crate) const TABLE1: [(&str, [f64; 2]); 4] = [
    ("rbf", [0.0178, 0.0079]),
    ("cmac", [0.0094, 0.0065]),
    ("rcmac", [0.0063, 0.0060]),
    ("tfcmac", [0.0047, 0.0032]),
];

/// The paper's RMSE for `controller`, if Table 1 lists it.
pub(crate) fn published(controller: &str) -> Option<[f64; 2]> {
    TABLE1
        .iter()
        .find(|(name, _)| *name == controller)
        .map(|(_, v)| *v)
}

/// The display label of a controller name.
pub(crate) fn label(controller: &str) -> &str {
    SCHEMES
        .iter()
        .chain(REFERENCES.iter())
        .find(|(name, _)| *name == controller)
        .map(|(_, l)| *l)
        .unwrap_or(controller)
}

/// The values Section V states, which tuning must never change and under
/// which the `--check` bound applies.
pub(crate) mod stated {
    /// Feedback gain `K_v = diag{20, 20}`.
    pub(crate) const KV: [f64; 2] = [20.0, 20.0];
    /// Sliding-surface gain `Λ = diag{40, 40}`.
    pub(crate) const LAMBDA: [f64; 2] = [40.0, 40.0];
    /// Robust-term bound `μ = 0.3`.
    pub(crate) const MU: f64 = 0.3;
    /// Link lengths `l₁ = l₂ = 1 m`.
    pub(crate) const LENGTHS: [f64; 2] = [1.0, 1.0];
    /// Link masses `m₁ = 0.8 kg`, `m₂ = 2.3 kg`.
    pub(crate) const MASSES: [f64; 2] = [0.8, 2.3];
    /// Gravity `g = 9.8 m/s²`.
    pub(crate) const G: f64 = 9.8;
    /// Friction `F(q̇) = 0.02 sgn(q̇)`.
    pub(crate) const COULOMB: f64 = 0.02;
    /// Disturbance `τ_d = 0.2 sin t` on both joints.
    pub(crate) const DISTURBANCE_AMPLITUDE: f64 = 0.2;
    /// Initial state `[q₁, q̇₁, q₂, q̇₂] = [0.09, 0, −0.09, 0]`.
    pub(crate) const Q0: [f64; 2] = [0.09, -0.09];
    /// Initial velocities.
    pub(crate) const QD0: [f64; 2] = [0.0, 0.0];
    /// Reference `q_d(t) = 0.1 sin t` on both joints.
    pub(crate) const REFERENCE_AMPLITUDE: f64 = 0.1;
}
