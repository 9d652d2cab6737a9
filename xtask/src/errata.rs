//! The paper's two-link arm with Eq. (29) **as printed**, for the report's
//! "Effect of the errata" diagnostic only.
//!
//! Eq. (29) prints three terms that are not the Lagrangian dynamics of the
//! arm it describes (`docs/paper-errata.md`):
//!
//! ```text
//! M22 = l2 m2                                        (correct: m2 l2²)
//! V21 = m2 l1 l2 sin q2                              (correct: m2 l1 l2 q̇1 sin q2)
//! G1  = (m1+m2) l1 g cos q1 + l2 m2 cos(q1+q2)       (correct: … + m2 l2 g cos(q1+q2))
//! ```
//!
//! [`PrintedArm`] wraps the corrected [`robot_dynamics::TwoLinkArm`] and
//! overwrites only the printed terms, each switchable ([`Printed`]); every
//! other entry is the corrected arm's, bit for bit. It implements the
//! `robot-dynamics` model traits so that `sim`'s generic closed loop can run
//! it, but it is **not physical**: the printed `V21` breaks the skew symmetry
//! of `Ṁ − 2V` (so the unforced arm does not conserve energy), and the
//! printed `G` is not the gradient of any potential (`∂G1/∂q2 ≠ ∂G2/∂q1`).
//! It lives here, in `xtask`, and not in `robot-dynamics`, which ships only
//! the corrected model ([`robot_dynamics::TwoLinkArm`]).

use nalgebra::DMatrix;
use robot_dynamics::{
    Coriolis, DynamicsError, Gravity, Inertia, InertiaDerivative, Model, TwoLinkArm,
};

/// Which terms of Eq. (29) are taken as printed (the others corrected).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Printed {
    /// `M22 = l2 m2` instead of `m2 l2²` (the same number at `l2 = 1 m`).
    pub(crate) m22: bool,
    /// `V21 = m2 l1 l2 sin q2` instead of `m2 l1 l2 q̇1 sin q2`.
    pub(crate) v21: bool,
    /// `G1` without `g` in its second term.
    pub(crate) g1: bool,
}

/// The variants the report runs, as `(printed terms, label)`.
pub(crate) const VARIANTS: [(Printed, &str); 3] = [
    (
        Printed {
            m22: false,
            v21: false,
            g1: true,
        },
        "printed G1 only",
    ),
    (
        Printed {
            m22: false,
            v21: true,
            g1: false,
        },
        "printed V21 only",
    ),
    (
        Printed {
            m22: true,
            v21: true,
            g1: true,
        },
        "all three printed (M22, V21, G1)",
    ),
];

/// The arm of Eq. (29) with the terms selected by [`Printed`] as printed.
/// Every entry but the printed ones comes from [`TwoLinkArm`] (the
/// corrected Eq. (29)); only the selected terms are overwritten with their
/// printed form. Non-physical: see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PrintedArm {
    /// The corrected arm: lengths, masses and gravity (Eq. (30)), and every
    /// term that is not taken as printed.
    pub(crate) arm: TwoLinkArm,
    /// Which terms are taken as printed.
    pub(crate) printed: Printed,
}

impl Model for PrintedArm {
    type Workspace = <TwoLinkArm as Model>::Workspace;
    fn dof(&self) -> usize {
        self.arm.dof()
    }
    fn workspace(&self) -> Self::Workspace {
        self.arm.workspace()
    }
}

impl Inertia for PrintedArm {
    /// The corrected `M`, with `M22 = l2 m2` when printed.
    fn inertia_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        m: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        self.arm.inertia_into(ws, q, m)?;
        if self.printed.m22 {
            m[(1, 1)] = self.arm.l2 * self.arm.m2;
        }
        Ok(())
    }
}

impl Coriolis for PrintedArm {
    /// The corrected `V`, with `V21 = m2 l1 l2 sin q2` (no `q̇1`) when
    /// printed.
    fn coriolis_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
        v: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        self.arm.coriolis_into(ws, q, qd, v)?;
        if self.printed.v21 {
            v[(1, 0)] = self.arm.m2 * self.arm.l1 * self.arm.l2 * q[1].sin();
        }
        Ok(())
    }
}

impl Gravity for PrintedArm {
    /// The corrected `G`, with `G1 = (m1+m2) l1 g cos q1 + l2 m2 cos(q1+q2)`
    /// (no `g` in the second term) when printed.
    fn gravity_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        g: &mut [f64],
    ) -> Result<(), DynamicsError> {
        self.arm.gravity_into(ws, q, g)?;
        if self.printed.g1 {
            let TwoLinkArm {
                l1,
                l2,
                m1,
                m2,
                g: grav,
            } = self.arm;
            g[0] = (m1 + m2) * l1 * grav * q[0].cos() + l2 * m2 * (q[0] + q[1]).cos();
        }
        Ok(())
    }
}

impl InertiaDerivative for PrintedArm {
    /// The corrected `Ṁ`: the printed `M22` is constant like the correct
    /// one, so `Ṁ` is the same for every variant.
    fn inertia_derivative_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
        mdot: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        self.arm.inertia_derivative_into(ws, q, qd, mdot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot_dynamics::{PotentialEnergy, skew_residual_at};

    const NONE: Printed = Printed {
        m22: false,
        v21: false,
        g1: false,
    };
    const ALL: Printed = Printed {
        m22: true,
        v21: true,
        g1: true,
    };

    /// Deterministic states covering both signs and `q̇1` on either side of 1.
    fn states() -> Vec<([f64; 2], [f64; 2])> {
        let mut out = Vec::new();
        for i in 0..7 {
            let x = f64::from(i);
            out.push((
                [0.3 * x - 0.9, 1.1 - 0.37 * x],
                [0.45 * x - 1.2, 0.8 - 0.21 * x],
            ));
        }
        out
    }

    fn arm_with_l2(l2: f64) -> TwoLinkArm {
        TwoLinkArm::new(1.0, l2, 0.8, 2.3, 9.8).unwrap()
    }

    #[test]
    fn with_no_term_printed_it_is_the_corrected_arm_bit_for_bit() {
        for l2 in [1.0, 0.7] {
            let arm = arm_with_l2(l2);
            let p = PrintedArm { arm, printed: NONE };
            for (q, qd) in states() {
                assert_eq!(p.inertia(&q).unwrap(), arm.inertia(&q).unwrap());
                assert_eq!(p.coriolis(&q, &qd).unwrap(), arm.coriolis(&q, &qd).unwrap());
                assert_eq!(p.gravity(&q).unwrap(), arm.gravity(&q).unwrap());
                assert_eq!(
                    p.inertia_derivative(&q, &qd).unwrap(),
                    arm.inertia_derivative(&q, &qd).unwrap()
                );
            }
        }
    }

    #[test]
    fn each_printed_term_differs_from_the_corrected_one_exactly_there() {
        // l2 = 0.7 so that the printed M22 differs too.
        let arm = arm_with_l2(0.7);
        let TwoLinkArm { l1, l2, m2, g, .. } = arm;
        for (printed, _) in VARIANTS.iter().copied().chain([(ALL, "")]) {
            let p = PrintedArm { arm, printed };
            for (q, qd) in states() {
                let (dm, dv) = (
                    p.inertia(&q).unwrap() - arm.inertia(&q).unwrap(),
                    p.coriolis(&q, &qd).unwrap() - arm.coriolis(&q, &qd).unwrap(),
                );
                let dg: Vec<f64> = p
                    .gravity(&q)
                    .unwrap()
                    .iter()
                    .zip(arm.gravity(&q).unwrap())
                    .map(|(a, b)| a - b)
                    .collect();
                // M22: l2 m2 − m2 l2² = m2 l2 (1 − l2).
                let want_m22 = if printed.m22 {
                    m2 * l2 * (1.0 - l2)
                } else {
                    0.0
                };
                // V21: h − h q̇1 = m2 l1 l2 sin q2 (1 − q̇1).
                let want_v21 = if printed.v21 {
                    m2 * l1 * l2 * q[1].sin() * (1.0 - qd[0])
                } else {
                    0.0
                };
                // G1: l2 m2 c12 − m2 l2 g c12 = m2 l2 c12 (1 − g).
                let want_g1 = if printed.g1 {
                    m2 * l2 * (q[0] + q[1]).cos() * (1.0 - g)
                } else {
                    0.0
                };
                assert!((dm[(1, 1)] - want_m22).abs() < 1e-14, "{printed:?} M22");
                assert!((dv[(1, 0)] - want_v21).abs() < 1e-14, "{printed:?} V21");
                assert!((dg[0] - want_g1).abs() < 1e-13, "{printed:?} G1");
                // Every other entry is bitwise the corrected one.
                for (i, j) in [(0, 0), (0, 1), (1, 0)] {
                    assert_eq!(dm[(i, j)].to_bits(), 0f64.to_bits(), "{printed:?} M{i}{j}");
                }
                for (i, j) in [(0, 0), (0, 1), (1, 1)] {
                    assert_eq!(dv[(i, j)].to_bits(), 0f64.to_bits(), "{printed:?} V{i}{j}");
                }
                assert_eq!(dg[1].to_bits(), 0f64.to_bits(), "{printed:?} G2");
            }
            // At the paper's l2 = 1 m the printed M22 is the same number.
            let paper = PrintedArm {
                arm: TwoLinkArm::paper(),
                printed,
            };
            assert_eq!(
                paper.inertia(&[0.2, 0.3]).unwrap(),
                TwoLinkArm::paper().inertia(&[0.2, 0.3]).unwrap()
            );
        }
    }

    #[test]
    fn the_printed_v21_breaks_the_skew_symmetry_of_mdot_minus_2v() {
        let arm = TwoLinkArm::paper();
        let TwoLinkArm { l1, l2, m2, .. } = arm;
        for (printed, label) in VARIANTS {
            let p = PrintedArm { arm, printed };
            for (q, qd) in states() {
                let r = skew_residual_at(&p, &q, &qd).unwrap();
                let corrected = skew_residual_at(&arm, &q, &qd).unwrap();
                assert!(corrected < 1e-13, "the corrected arm is skew: {corrected}");
                if printed.v21 {
                    // (Ṁ − 2V) + (Ṁ − 2V)ᵀ has off-diagonal −2 (V21 − V21_correct).
                    let want = 2.0 * m2 * l1 * l2 * (q[1].sin() * (1.0 - qd[0])).abs();
                    assert!((r - want).abs() < 1e-12, "{label}: {r} vs {want}");
                    assert!(r > 1e-3, "{label}: not skew at {q:?}, {qd:?}");
                } else {
                    assert!(r < 1e-13, "{label}: {r}");
                }
            }
        }
    }

    #[test]
    fn the_printed_g_is_not_a_gradient_and_not_the_gradient_of_u() {
        let arm = TwoLinkArm::paper();
        let h = 1e-6;
        for (printed, label) in VARIANTS {
            let p = PrintedArm { arm, printed };
            for (q, _) in states() {
                let g = p.gravity(&q).unwrap();
                let at = |dq: [f64; 2]| p.gravity(&[q[0] + dq[0], q[1] + dq[1]]).unwrap();
                // Jacobian entries ∂G1/∂q2 and ∂G2/∂q1 by central differences.
                let dg1_dq2 = (at([0.0, h])[0] - at([0.0, -h])[0]) / (2.0 * h);
                let dg2_dq1 = (at([h, 0.0])[1] - at([-h, 0.0])[1]) / (2.0 * h);
                let u = |dq: [f64; 2]| arm.potential_energy(&[q[0] + dq[0], q[1] + dq[1]]).unwrap();
                let du_dq1 = (u([h, 0.0]) - u([-h, 0.0])) / (2.0 * h);
                let gap = (g[0] - du_dq1).abs();
                let s = (q[0] + q[1]).sin().abs();
                if printed.g1 {
                    // A conservative G has a symmetric Jacobian; this one's
                    // off-diagonal entries differ by m2 l2 (g − 1) |sin(q1+q2)|.
                    let want = arm.m2 * arm.l2 * (arm.g - 1.0) * s;
                    assert!(((dg1_dq2 - dg2_dq1).abs() - want).abs() < 1e-6, "{label}");
                    assert!(gap > 1.0, "{label}: G1 − ∂U/∂q1 = {gap}");
                } else {
                    assert!((dg1_dq2 - dg2_dq1).abs() < 1e-6, "{label}");
                    assert!(gap < 1e-6, "{label}: {gap}");
                }
            }
        }
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let p = PrintedArm {
            arm: TwoLinkArm::paper(),
            printed: ALL,
        };
        assert!(matches!(
            p.gravity(&[0.0, f64::NAN]),
            Err(DynamicsError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            p.coriolis(&[0.0], &[0.0, 0.0]),
            Err(DynamicsError::DimensionMismatch { .. })
        ));
        let mut m = DMatrix::zeros(3, 3);
        assert!(p.inertia_into(&mut (), &[0.0, 0.0], &mut m).is_err());
    }
}
