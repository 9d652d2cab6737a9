//! Structural checks of a model, as public API: `Ṁ` along `q̇` computed
//! independently of `V`, the skew residual of `Ṁ − 2V`, and symmetry and
//! positive definiteness of `M`.

use nalgebra::DMatrix;

use crate::{DynamicsError, Inertia, RigidBody};

/// The time derivative `Ṁ(q, q̇) = Σ_i (∂M/∂q_i) q̇_i` of the inertia matrix,
/// computed independently of the Coriolis matrix (analytically, or by
/// forward-mode dual numbers: exact, no finite differences).
///
/// ```
/// use robot_dynamics::{InertiaDerivative, TwoLinkArm};
/// let arm = TwoLinkArm::paper();
/// let mdot = arm.inertia_derivative(&[0.3, 0.7], &[0.0, 0.0]).unwrap();
/// assert_eq!(mdot.amax(), 0.0); // at rest M does not change
/// ```
pub trait InertiaDerivative: Inertia {
    /// Writes `Ṁ(q, q̇)` into `mdot` (`n x n`).
    fn inertia_derivative_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
        mdot: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError>;

    /// Allocating wrapper around [`InertiaDerivative::inertia_derivative_into`].
    fn inertia_derivative(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>, DynamicsError> {
        let n = self.dof();
        let mut ws = self.workspace();
        let mut mdot = DMatrix::zeros(n, n);
        self.inertia_derivative_into(&mut ws, q, qd, &mut mdot)?;
        Ok(mdot)
    }
}

#[track_caller]
fn assert_square(what: &str, a: &DMatrix<f64>) {
    assert!(
        a.is_square(),
        "`{what}` must be square, got {}x{}",
        a.nrows(),
        a.ncols()
    );
}

/// `max_ij |A_ij − A_ji|`; `0` for a symmetric matrix, NaN if `A` holds NaN.
///
/// # Panics
/// If `a` is not square (programmer error).
#[track_caller]
pub fn symmetry_residual(a: &DMatrix<f64>) -> f64 {
    assert_square("A", a);
    let n = a.nrows();
    let mut r = 0.0_f64;
    for i in 0..n {
        for j in 0..i {
            let d = (a[(i, j)] - a[(j, i)]).abs();
            if d.is_nan() {
                return f64::NAN;
            }
            r = r.max(d);
        }
    }
    r
}

/// The skew residual `max_ij |S_ij + S_ji|` of `S = Ṁ − 2V`: zero exactly when
/// `Ṁ − 2V` is skew-symmetric (the property behind the Lyapunov analysis of
/// the paper). Allocation-free.
///
/// ```
/// use robot_dynamics::{Coriolis, InertiaDerivative, TwoLinkArm, skew_residual};
/// let arm = TwoLinkArm::paper();
/// let (q, qd) = ([0.3, 0.7], [1.1, -0.4]);
/// let r = skew_residual(&arm.inertia_derivative(&q, &qd).unwrap(), &arm.coriolis(&q, &qd).unwrap());
/// assert!(r < 1e-14);
/// ```
///
/// # Panics
/// If the matrices are not square or differ in size (programmer error).
#[track_caller]
pub fn skew_residual(mdot: &DMatrix<f64>, v: &DMatrix<f64>) -> f64 {
    assert_square("Mdot", mdot);
    assert!(mdot.shape() == v.shape(), "`Mdot` and `V` differ in shape");
    let n = mdot.nrows();
    let mut r = 0.0_f64;
    for i in 0..n {
        for j in 0..=i {
            let s = (mdot[(i, j)] - 2.0 * v[(i, j)]) + (mdot[(j, i)] - 2.0 * v[(j, i)]);
            if s.is_nan() {
                return f64::NAN;
            }
            r = r.max(s.abs());
        }
    }
    r
}

/// Evaluates `Ṁ` and `V` of `model` at `(q, q̇)` and returns their
/// [`skew_residual`].
pub fn skew_residual_at<R: RigidBody + InertiaDerivative + ?Sized>(
    model: &R,
    q: &[f64],
    qd: &[f64],
) -> Result<f64, DynamicsError> {
    let mdot = model.inertia_derivative(q, qd)?;
    let v = model.coriolis(q, qd)?;
    Ok(skew_residual(&mdot, &v))
}

/// Fails with [`DynamicsError::NotSymmetric`] unless
/// `max |A − Aᵀ| ≤ tolerance`.
pub fn check_symmetric(what: &str, a: &DMatrix<f64>, tolerance: f64) -> Result<(), DynamicsError> {
    if !a.is_square() {
        return Err(DynamicsError::DimensionMismatch {
            what: "A",
            expected: a.nrows(),
            got: a.ncols(),
        });
    }
    let residual = symmetry_residual(a);
    if residual <= tolerance {
        Ok(())
    } else {
        Err(DynamicsError::NotSymmetric {
            what: what.to_owned(),
            residual,
            tolerance,
        })
    }
}

/// Fails with [`DynamicsError::NotPositiveDefinite`] unless the symmetric part
/// of `A` has all eigenvalues `> 0` (and finite entries). Allocates.
///
/// ```
/// use nalgebra::DMatrix;
/// use robot_dynamics::check_positive_definite;
/// assert!(check_positive_definite("A", &DMatrix::identity(3, 3)).is_ok());
/// assert!(check_positive_definite("A", &DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0])).is_err());
/// ```
pub fn check_positive_definite(what: &str, a: &DMatrix<f64>) -> Result<(), DynamicsError> {
    if !a.is_square() {
        return Err(DynamicsError::DimensionMismatch {
            what: "A",
            expected: a.nrows(),
            got: a.ncols(),
        });
    }
    if a.iter().any(|x| !x.is_finite()) {
        return Err(DynamicsError::NotPositiveDefinite {
            what: what.to_owned(),
            min_eigenvalue: f64::NAN,
        });
    }
    let sym = (a + a.transpose()) * 0.5;
    let min_eigenvalue = sym.symmetric_eigenvalues().min();
    if min_eigenvalue > 0.0 {
        Ok(())
    } else {
        Err(DynamicsError::NotPositiveDefinite {
            what: what.to_owned(),
            min_eigenvalue,
        })
    }
}
