//! The Lyapunov functions (8), (26) and their derivative identities (9),
//! (27)–(28), as code for analyses and tests.
//!
//! ```text
//! L₁ = ½ αᵀ M α                                                    (8)
//! L̇₁ = αᵀ ξ₀ − αᵀ K_v α,   ξ₀ = f̃ + τ_d,  f̃ = f* − f̂              (9)
//! L₂ = L₁ + 1/(2η₁) tr(P̃ᵀ Γ⁻¹ P̃) + 1/(2η₂) m̃ᵀm̃ + 1/(2η₃) ṽᵀṽ     (26)
//! L̇₂ = −αᵀ K_v α + αᵀ (ε + u_R + τ_d)                              (27)
//!    = −αᵀ K_v α + αᵀ (ε + τ_d) − μ ‖α‖₁ ≤ 0  if μ ≥ |ε + τ_d|     (28)
//! ```
//!
//! (9) uses the skew symmetry of `Ṁ − 2V` and the closed loop
//! `M α̇ = −(K_v + V) α + f̃ + τ_d` of the law `τ = f̂ + K_v α` (with `u_R`
//! counted in `f̃`, as the paper does in (20)); (27) holds exactly when `f̃`
//! is linear in the adapted parameters (e.g. TSK consequents with means and
//! widths at their optimal values) and the parameters follow the
//! [`AdaptationLaw`]; otherwise the higher-order
//! terms `O_t` of (21) remain. Note (28) writes `‖α‖μ`; with the
//! componentwise `sgn` of (25), `αᵀu_R = −μ‖α‖₁`.

use nalgebra::DMatrix;

use crate::check::check_len;
use crate::{AdaptationLaw, ControlError};

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn quad_diag(alpha: &[f64], kv: &[f64]) -> f64 {
    alpha.iter().zip(kv).map(|(a, k)| k * a * a).sum()
}

/// `L₁ = ½ αᵀ M α` (8).
pub fn l1(m: &DMatrix<f64>, alpha: &[f64]) -> Result<f64, ControlError> {
    let n = alpha.len();
    check_len("M rows", m.nrows(), n)?;
    check_len("M cols", m.ncols(), n)?;
    let mut v = 0.0;
    for i in 0..n {
        for j in 0..n {
            v += alpha[i] * m[(i, j)] * alpha[j];
        }
    }
    Ok(0.5 * v)
}

/// `L̇₁ = αᵀ ξ₀ − αᵀ K_v α` (9), `K_v = diag(kv)`.
pub fn l1_dot(alpha: &[f64], kv: &[f64], xi0: &[f64]) -> Result<f64, ControlError> {
    check_len("kv", kv.len(), alpha.len())?;
    check_len("xi0", xi0.len(), alpha.len())?;
    Ok(dot(alpha, xi0) - quad_diag(alpha, kv))
}

/// `L₂` (26): `L₁` plus the [`AdaptationLaw::parameter_energy`] of the
/// estimate `theta_hat` relative to the optimum `theta_star`.
pub fn l2(
    m: &DMatrix<f64>,
    alpha: &[f64],
    law: &AdaptationLaw,
    theta_hat: &[f64],
    theta_star: &[f64],
) -> Result<f64, ControlError> {
    Ok(l1(m, alpha)? + law.parameter_energy(theta_hat, theta_star)?)
}

/// `L̇₂ = −αᵀ K_v α + αᵀ (ε + u_R + τ_d)` (27), `K_v = diag(kv)`.
pub fn l2_dot(
    alpha: &[f64],
    kv: &[f64],
    epsilon: &[f64],
    u_r: &[f64],
    tau_d: &[f64],
) -> Result<f64, ControlError> {
    let n = alpha.len();
    check_len("kv", kv.len(), n)?;
    check_len("epsilon", epsilon.len(), n)?;
    check_len("u_r", u_r.len(), n)?;
    check_len("tau_d", tau_d.len(), n)?;
    let mut s = 0.0;
    for i in 0..n {
        s += alpha[i] * (epsilon[i] + u_r[i] + tau_d[i]);
    }
    Ok(s - quad_diag(alpha, kv))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn closed_forms() {
        let m = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let a = [1.0, -2.0];
        // ½ (2·1 + 2·0.5·1·(−2) + 1·4) = ½ (2 − 2 + 4) = 2
        assert_relative_eq!(l1(&m, &a).unwrap(), 2.0);
        // αᵀξ₀ − αᵀK_vα = (1·3 − 2·1) − (4·1 + 5·4) = 1 − 24
        assert_relative_eq!(l1_dot(&a, &[4.0, 5.0], &[3.0, 1.0]).unwrap(), -23.0);
        // −αᵀK_vα + αᵀ(ε + u_R + τ_d) with u_R = −μ sgn α = [−0.3, 0.3]
        let v = l2_dot(&a, &[4.0, 5.0], &[0.1, 0.0], &[-0.3, 0.3], &[0.1, 0.1]).unwrap();
        assert_relative_eq!(v, -24.0 + (0.1 - 0.3 + 0.1) - 2.0 * (0.3 + 0.1));
    }

    #[test]
    fn dimension_errors() {
        let m = DMatrix::zeros(3, 3);
        assert!(matches!(
            l1(&m, &[1.0, 2.0]),
            Err(ControlError::DimensionMismatch { what: "M rows", .. })
        ));
        assert!(l1_dot(&[1.0], &[1.0, 2.0], &[0.0]).is_err());
        assert!(l2_dot(&[1.0], &[1.0], &[0.0], &[0.0, 1.0], &[0.0]).is_err());
    }
}
