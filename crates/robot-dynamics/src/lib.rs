#![doc = include_str!("../README.md")]

mod chain;
mod checks;
mod dual;
mod dynamics;
mod error;
#[cfg(feature = "faer")]
mod faer_backend;
mod friction;
mod recursive;
mod rigid;
mod spatial;
mod two_link;
#[cfg(feature = "urdf")]
pub mod urdf;

pub use chain::{ChainSpec, ChainWorkspace, JointKind, JointSpec, LinkSpec, Origin, SerialChain};
pub use checks::{
    InertiaDerivative, check_positive_definite, check_symmetric, skew_residual, skew_residual_at,
    symmetry_residual,
};
pub use dynamics::{
    CholeskyBackend, DenseScratch, DynamicsWorkspace, FAER_MIN_DOF, SINGULAR_PIVOT_RATIO,
    forward_dynamics, forward_dynamics_into, inverse_dynamics, inverse_dynamics_into, passivity,
    passivity_into,
};
pub use error::DynamicsError;
pub use friction::{
    CoulombFriction, FrictionModel, FrictionSum, NoFriction, SmoothCoulomb, ViscousFriction,
};
pub use two_link::TwoLinkArm;
#[cfg(feature = "urdf")]
pub use urdf::{JointLimits, UrdfChain, UrdfError, UrdfNote, UrdfOptions};

use nalgebra::DMatrix;

/// Shape of a model: its degrees of freedom and the scratch memory it needs.
///
/// The model/workspace split (as in Pinocchio's `Model`/`Data`) keeps every
/// evaluation free of heap allocation: allocate a [`Model::Workspace`] once,
/// then pass it to the `_into` methods.
///
/// ```
/// use robot_dynamics::{Model, SerialChain, TwoLinkArm};
/// assert_eq!(TwoLinkArm::paper().dof(), 2);
/// let chain = SerialChain::paper_arm();
/// let _ws = chain.workspace(); // allocate once, reuse for every evaluation
/// assert_eq!(chain.dof(), 2);
/// ```
pub trait Model {
    /// Scratch memory reused across evaluations.
    type Workspace;
    /// Number of joints `n`.
    fn dof(&self) -> usize;
    /// Allocates a workspace for this model.
    fn workspace(&self) -> Self::Workspace;
}

/// The inertia matrix `M(q)` of Eq. (1).
///
/// ```
/// use nalgebra::DMatrix;
/// use robot_dynamics::{Inertia, Model, TwoLinkArm};
/// let arm = TwoLinkArm::paper();
/// let mut ws = arm.workspace();
/// let mut m = DMatrix::zeros(2, 2);
/// arm.inertia_into(&mut ws, &[0.0, 0.0], &mut m).unwrap();
/// // M22 = m2 l2² (the paper prints l2 m2, see docs/paper-errata.md).
/// assert!((m[(1, 1)] - 2.3).abs() < 1e-15);
/// ```
pub trait Inertia: Model {
    /// Writes `M(q)` into `m` (`n x n`).
    fn inertia_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        m: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError>;

    /// Allocating convenience wrapper around [`Inertia::inertia_into`].
    fn inertia(&self, q: &[f64]) -> Result<DMatrix<f64>, DynamicsError> {
        let n = self.dof();
        let mut ws = self.workspace();
        let mut m = DMatrix::zeros(n, n);
        self.inertia_into(&mut ws, q, &mut m)?;
        Ok(m)
    }
}

/// The Coriolis/centripetal matrix `V(q, q̇)` of Eq. (1) in the
/// Christoffel-symbol convention: `V q̇` is the Coriolis/centripetal torque and
/// `Ṁ − 2V` is skew-symmetric.
///
/// ```
/// use robot_dynamics::{Coriolis, TwoLinkArm};
/// let arm = TwoLinkArm::paper();
/// let v = arm.coriolis(&[0.0, std::f64::consts::FRAC_PI_2], &[1.0, 0.0]).unwrap();
/// // V21 = m2 l1 l2 q̇1 sin q2.
/// assert!((v[(1, 0)] - 2.3).abs() < 1e-15);
/// ```
pub trait Coriolis: Model {
    /// Writes `V(q, q̇)` into `v` (`n x n`).
    fn coriolis_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
        v: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError>;

    /// Allocating convenience wrapper around [`Coriolis::coriolis_into`].
    fn coriolis(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>, DynamicsError> {
        let n = self.dof();
        let mut ws = self.workspace();
        let mut v = DMatrix::zeros(n, n);
        self.coriolis_into(&mut ws, q, qd, &mut v)?;
        Ok(v)
    }

    /// The hook behind [`passivity_into`] and [`inverse_dynamics_into`]:
    /// writes `out_i = (G_i + bias_i) + Σ_j (M_ij q̈_r,j + V_ij(q, q̇) q̇_r,j)`
    /// (`bias` is the friction `F(q̇)`), and, with `keep_inertia`, leaves
    /// `M(q)` in `dense` (`DynamicsWorkspace::last_inertia`).
    ///
    /// The provided implementation evaluates the dense `M`, `V`, `G` into
    /// `dense` and sums in exactly that order. A model with a recursive form
    /// overrides it ([`SerialChain`]: one `O(n)` passivity-RNEA pass, the
    /// same sum up to round-off). Errors: wrong lengths, non-finite `q` or
    /// `qd` (`qd_r`, `qdd_r` are checked for length only).
    fn passivity_terms_into(
        &self,
        ws: &mut Self::Workspace,
        dense: &mut DenseScratch,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
        bias: &[f64],
        keep_inertia: bool,
        out: &mut [f64],
    ) -> Result<(), DynamicsError>
    where
        Self: Inertia + Gravity,
    {
        let _ = keep_inertia; // the dense sum needs M anyway
        dynamics::dense_passivity(self, ws, dense, q, qd, qd_r, qdd_r, bias, out)
    }

    /// The hook behind [`forward_dynamics_into`]: writes
    /// `q̈ = M(q)⁻¹ (τ − V(q, q̇) q̇ − G(q) − friction − τ_d)`.
    ///
    /// The provided implementation evaluates the dense `M`, `V`, `G` into
    /// `dense` and solves with its Cholesky backend, the right-hand side
    /// summed as `(((τ_i − G_i) − F_i) − τ_d,i) − Σ_j V_ij q̇_j`. A model with
    /// a recursive form overrides it ([`SerialChain`]: `M` by the CRBA and
    /// `V q̇ + G` by the RNEA, then the same solve). Errors: wrong lengths, non-finite input, a
    /// singular `M` ([`DynamicsError::SingularInertia`]); `qdd` is not
    /// checked for finiteness (the caller does).
    fn forward_dynamics_terms_into(
        &self,
        ws: &mut Self::Workspace,
        dense: &mut DenseScratch,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        friction: &[f64],
        tau_d: Option<&[f64]>,
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError>
    where
        Self: Inertia + Gravity,
    {
        dynamics::dense_forward(self, ws, dense, q, qd, tau, friction, tau_d, qdd)
    }
}

/// The gravity torque `G(q) = ∂U/∂q` of Eq. (1).
///
/// ```
/// use robot_dynamics::{Gravity, TwoLinkArm};
/// let g = TwoLinkArm::paper().gravity(&[0.0, 0.0]).unwrap();
/// // Horizontal arm: G1 = (m1 + m2) l1 g + m2 l2 g, G2 = m2 l2 g.
/// assert!((g[0] - (3.1 + 2.3) * 9.8).abs() < 1e-12 && (g[1] - 2.3 * 9.8).abs() < 1e-12);
/// ```
pub trait Gravity: Model {
    /// Writes `G(q)` into `g` (length `n`).
    fn gravity_into(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        g: &mut [f64],
    ) -> Result<(), DynamicsError>;

    /// Allocating convenience wrapper around [`Gravity::gravity_into`].
    fn gravity(&self, q: &[f64]) -> Result<Vec<f64>, DynamicsError> {
        let mut ws = self.workspace();
        let mut g = vec![0.0; self.dof()];
        self.gravity_into(&mut ws, q, &mut g)?;
        Ok(g)
    }
}

/// The potential energy `U(q)` whose gradient is [`Gravity`]'s `G(q)`.
///
/// ```
/// use robot_dynamics::{PotentialEnergy, TwoLinkArm};
/// // Both point masses at height 0 when the arm is horizontal.
/// assert_eq!(TwoLinkArm::paper().potential_energy(&[0.0, 0.0]).unwrap(), 0.0);
/// ```
pub trait PotentialEnergy: Model {
    /// `U(q)`, using the workspace for scratch memory.
    fn potential_energy_with(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
    ) -> Result<f64, DynamicsError>;

    /// Allocating convenience wrapper around [`PotentialEnergy::potential_energy_with`].
    fn potential_energy(&self, q: &[f64]) -> Result<f64, DynamicsError> {
        let mut ws = self.workspace();
        self.potential_energy_with(&mut ws, q)
    }
}

/// Everything needed for forward and inverse dynamics; implemented for every
/// type that has an inertia matrix, a Coriolis matrix and gravity.
///
/// ```
/// use robot_dynamics::{NoFriction, RigidBody, SerialChain, TwoLinkArm, forward_dynamics};
/// fn accel<R: RigidBody>(r: &R) -> Vec<f64> {
///     forward_dynamics(r, &NoFriction, &[0.1, 0.2], &[0.0, 0.0], &[0.0, 0.0], None).unwrap()
/// }
/// let (a, b) = (accel(&TwoLinkArm::paper()), accel(&SerialChain::paper_arm()));
/// assert!((a[0] - b[0]).abs() < 1e-10 && (a[1] - b[1]).abs() < 1e-10);
/// ```
pub trait RigidBody: Inertia + Coriolis + Gravity {}
impl<T: Inertia + Coriolis + Gravity> RigidBody for T {}

/// Joint friction `F(q̇)` of Eq. (1), a term of its own so that it can be
/// swapped independently of the rigid-body model.
///
/// ```
/// use robot_dynamics::{DynamicsError, Friction, check_vector};
/// /// A custom model: quadratic drag.
/// struct Drag(f64);
/// impl Friction for Drag {
///     fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
///         check_vector("qd", qd, f.len())?;
///         for (fi, v) in f.iter_mut().zip(qd) {
///             *fi = self.0 * v * v.abs();
///         }
///         Ok(())
///     }
/// }
/// assert_eq!(Drag(0.5).friction(&[2.0, -1.0]).unwrap(), vec![2.0, -0.5]);
/// ```
pub trait Friction {
    /// Writes `F(q̇)` into `f` (same length as `qd`).
    fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError>;

    /// Allocating convenience wrapper around [`Friction::friction_into`].
    fn friction(&self, qd: &[f64]) -> Result<Vec<f64>, DynamicsError> {
        let mut f = vec![0.0; qd.len()];
        self.friction_into(qd, &mut f)?;
        Ok(f)
    }

    /// Adds `F(q̇)` to `f` (used by sums of models).
    ///
    /// The provided implementation evaluates into a stack buffer for up to
    /// [`STACK_DOF`] joints (no heap allocation) and into a temporary vector
    /// beyond; every model of this crate overrides it with an in-place sum.
    fn add_friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        if f.len() != qd.len() {
            return Err(DynamicsError::DimensionMismatch {
                what: "F",
                expected: qd.len(),
                got: f.len(),
            });
        }
        let n = qd.len();
        let mut stack = [0.0; STACK_DOF];
        let mut heap = Vec::new();
        let buf = if n <= STACK_DOF {
            &mut stack[..n]
        } else {
            heap.resize(n, 0.0);
            &mut heap[..]
        };
        self.friction_into(qd, buf)?;
        for (fi, bi) in f.iter_mut().zip(buf.iter()) {
            *fi += bi;
        }
        Ok(())
    }
}

/// Number of joints up to which the provided [`Friction::add_friction_into`]
/// works without heap allocation.
pub const STACK_DOF: usize = 16;

/// Checks that `x` has length `expected` and only finite entries.
///
/// ```
/// use robot_dynamics::{DynamicsError, check_vector};
/// assert!(check_vector("q", &[0.0, 1.0], 2).is_ok());
/// assert!(matches!(check_vector("q", &[0.0, f64::NAN], 2), Err(DynamicsError::NonFinite { index: 1, .. })));
/// ```
pub fn check_vector(what: &'static str, x: &[f64], expected: usize) -> Result<(), DynamicsError> {
    check_len(what, x, expected)?;
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(DynamicsError::NonFinite {
            what,
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}

/// Errors unless `x` has length `expected` (an output, or an input checked
/// for its length only).
pub(crate) fn check_len(
    what: &'static str,
    x: &[f64],
    expected: usize,
) -> Result<(), DynamicsError> {
    if x.len() != expected {
        return Err(DynamicsError::DimensionMismatch {
            what,
            expected,
            got: x.len(),
        });
    }
    Ok(())
}
