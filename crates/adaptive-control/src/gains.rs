//! Feedback gains and the robust term `u_R` (Eq. (25)).

use serde::{Deserialize, Serialize};

use crate::ControlError;
use crate::check::{non_negative, positive};

/// The gains shared by every controller of the paper: diagonal `K_v` and `Λ`
/// and the robust gain `μ` of `u_R = −μ sgn(α)`.
///
/// Validated by [`Gains::validate`] (called by every controller
/// constructor): `kv` and `lambda` have the same length (the number of
/// joints), all entries finite and strictly positive (a diagonal matrix is
/// positive definite iff its entries are), and `mu` finite and non-negative.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Diagonal of `K_v = K_vᵀ > 0`.
    pub kv: Vec<f64>,
    /// Diagonal of `Λ = Λᵀ > 0`.
    pub lambda: Vec<f64>,
    /// Robust gain `μ ≥ 0`, a bound on `|ε + τ_d|`.
    pub mu: f64,
}

impl Gains {
    /// The paper's gains (Section V): `K_v = diag{20, 20}`, `Λ = diag{40, 40}`,
    /// `μ = 0.3`.
    pub fn paper() -> Self {
        Self {
            kv: vec![20.0, 20.0],
            lambda: vec![40.0, 40.0],
            mu: 0.3,
        }
    }

    /// Builds validated gains.
    pub fn new(kv: Vec<f64>, lambda: Vec<f64>, mu: f64) -> Result<Self, ControlError> {
        let g = Self { kv, lambda, mu };
        g.validate()?;
        Ok(g)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.kv.len()
    }

    /// Checks the invariants listed on the type.
    pub fn validate(&self) -> Result<(), ControlError> {
        if self.kv.is_empty() {
            return Err(ControlError::DimensionMismatch {
                what: "kv",
                expected: 1,
                got: 0,
            });
        }
        crate::check::check_len("lambda", self.lambda.len(), self.kv.len())?;
        for (i, &k) in self.kv.iter().enumerate() {
            positive(format!("kv[{i}]"), k)?;
        }
        for (i, &l) in self.lambda.iter().enumerate() {
            positive(format!("lambda[{i}]"), l)?;
        }
        non_negative("mu", self.mu)
    }
}

impl Default for Gains {
    /// [`Gains::paper`].
    fn default() -> Self {
        Self::paper()
    }
}

/// The robust compensator `u_R`, entering the torque as `τ = … − u_R`.
///
/// ```text
/// Sign:                 u_R = −μ sgn(α)          (Eq. (25), sgn(0) = 0)
/// BoundaryLayer { φ }:  u_R = −μ sat(α / φ)      sat(s) = max(−1, min(1, s))
/// ```
///
/// Serialised externally tagged in snake case: `"sign"` or
/// `{ "boundary_layer": { "phi": 0.05 } }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum RobustTerm {
    /// The paper's discontinuous term `−μ sgn(α)` (default).
    #[default]
    Sign,
    /// A boundary layer of half-width `φ > 0` against chattering; inside
    /// the layer the term is linear in `α`, so the Lyapunov bound (28) holds
    /// only outside it (uniform ultimate boundedness instead of asymptotic
    /// convergence).
    BoundaryLayer {
        /// Boundary-layer half-width `φ > 0`.
        phi: f64,
    },
}

impl RobustTerm {
    /// Checks `φ > 0` for the boundary layer; the error names the key as
    /// serialised (`robust.boundary_layer.phi`).
    pub fn validate(&self) -> Result<(), ControlError> {
        match *self {
            RobustTerm::Sign => Ok(()),
            RobustTerm::BoundaryLayer { phi } => positive("robust.boundary_layer.phi", phi),
        }
    }

    /// `u_R` for one joint with sliding variable `alpha` and gain `mu`.
    #[inline]
    pub fn u_r(&self, mu: f64, alpha: f64) -> f64 {
        match *self {
            RobustTerm::Sign => -mu * sgn(alpha),
            RobustTerm::BoundaryLayer { phi } => -mu * (alpha / phi).clamp(-1.0, 1.0),
        }
    }

    /// Writes `u_R` for every joint into `u_r`.
    pub fn u_r_into(&self, mu: f64, alpha: &[f64], u_r: &mut [f64]) {
        for (u, &a) in u_r.iter_mut().zip(alpha) {
            *u = self.u_r(mu, a);
        }
    }
}

/// The signum with `sgn(0) = 0` (unlike `f64::signum`, which gives `±1` at `±0`).
#[inline]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
// The robust term's saturated values are exact (±μ, 0), so exact comparison is intended.
#[allow(clippy::float_cmp)]
mod tests {
    use super::*;

    #[test]
    fn paper_gains_validate() {
        Gains::paper().validate().unwrap();
        assert_eq!(Gains::paper().dof(), 2);
    }

    #[test]
    fn bad_gains_are_typed_errors() {
        let bad = [
            (Gains::new(vec![20.0, 0.0], vec![40.0, 40.0], 0.3), "kv[1]"),
            (
                Gains::new(vec![20.0, 20.0], vec![-1.0, 40.0], 0.3),
                "lambda[0]",
            ),
            (
                Gains::new(vec![20.0, f64::NAN], vec![40.0, 40.0], 0.3),
                "kv[1]",
            ),
            (Gains::new(vec![20.0, 20.0], vec![40.0, 40.0], -0.1), "mu"),
            (
                Gains::new(vec![20.0, 20.0], vec![40.0, f64::INFINITY], 0.3),
                "lambda[1]",
            ),
        ];
        for (r, name) in bad {
            match r {
                Err(ControlError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("expected InvalidParameter({name}), got {other:?}"),
            }
        }
        assert!(matches!(
            Gains::new(vec![20.0, 20.0], vec![40.0], 0.3),
            Err(ControlError::DimensionMismatch {
                what: "lambda",
                expected: 2,
                got: 1
            })
        ));
        assert!(matches!(
            Gains::new(vec![], vec![], 0.3),
            Err(ControlError::DimensionMismatch { what: "kv", .. })
        ));
    }

    #[test]
    fn robust_terms() {
        let s = RobustTerm::Sign;
        assert_eq!(s.u_r(0.3, 2.0), -0.3);
        assert_eq!(s.u_r(0.3, -1e-12), 0.3);
        assert_eq!(s.u_r(0.3, 0.0), 0.0);
        let b = RobustTerm::BoundaryLayer { phi: 0.1 };
        approx::assert_relative_eq!(b.u_r(0.3, 0.05), -0.15);
        assert_eq!(b.u_r(0.3, 5.0), -0.3);
        assert_eq!(b.u_r(0.3, -5.0), 0.3);
        assert!(RobustTerm::BoundaryLayer { phi: 0.0 }.validate().is_err());
        assert!(
            RobustTerm::BoundaryLayer { phi: f64::NAN }
                .validate()
                .is_err()
        );
    }

    #[test]
    fn serde_forms() {
        let g: Gains = serde_json::from_str(r#"{"kv":[1,2],"lambda":[3,4],"mu":0.5}"#).unwrap();
        assert_eq!(g.kv, vec![1.0, 2.0]);
        assert!(
            serde_json::from_str::<Gains>(r#"{"kv":[1],"lambda":[3],"mu":0.5,"x":1}"#).is_err()
        );
        let r: RobustTerm = serde_json::from_str(r#""sign""#).unwrap();
        assert_eq!(r, RobustTerm::Sign);
        let r: RobustTerm = serde_json::from_str(r#"{"boundary_layer":{"phi":0.05}}"#).unwrap();
        assert_eq!(r, RobustTerm::BoundaryLayer { phi: 0.05 });
    }
}
