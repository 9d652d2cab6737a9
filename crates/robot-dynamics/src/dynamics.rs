//! Forward and inverse dynamics of Eq. (1) and the passivity-form term `f*`
//! of Eq. (5), built on the model traits, with a reusable
//! [`DynamicsWorkspace`] so that an evaluation does no heap allocation.
//!
//! Each entry point computes the friction `F(q̇)` and hands the rigid-body
//! part to a hook of [`Coriolis`]: [`Coriolis::forward_dynamics_terms_into`]
//! and [`Coriolis::passivity_terms_into`]. Their provided implementations
//! (`dense_forward`, `dense_passivity` below) use the dense `M`, `V`, `G`
//! (the closed-form [`TwoLinkArm`](crate::TwoLinkArm)); a
//! [`SerialChain`](crate::SerialChain) overrides them with its `O(n)`
//! recursions (CRBA, RNEA, passivity RNEA).

use nalgebra::{Cholesky, DMatrix, DVector};

use crate::{
    Coriolis, DynamicsError, Friction, Gravity, Inertia, Model, RigidBody, check_len, check_vector,
};

/// Up to how many joints forward dynamics solves by [`cholesky_in_place`]
/// and [`cholesky_solve_in_place`] with the size a compile-time constant
/// (unrolled); beyond it by `nalgebra::Cholesky` itself, whose loops the
/// `solve` bench measures against faer. The same bits either way.
pub(crate) const UNROLLED_MAX_DOF: usize = 8;

/// Runs `$body` (a closure-like `|n| expr`) with `n` a compile-time
/// constant for 1 to 8 joints, so that the loops in it unroll, and with `n`
/// as is beyond (the same expression either way, hence the same bits).
macro_rules! with_dof {
    ($n:expr, |$v:ident| $body:expr) => {
        with_dof!(@arms $n, $v, $body, 1 2 3 4 5 6 7 8)
    };
    (@arms $n:expr, $v:ident, $body:expr, $($k:literal)*) => {
        match $n {
            $($k => {
                let $v = $k;
                $body
            })*
            other => {
                let $v = other;
                $body
            }
        }
    };
}

/// Smallest admissible Cholesky pivot `L_jj²` relative to the largest diagonal
/// entry of `M`; below it `M` is treated as singular.
pub const SINGULAR_PIVOT_RATIO: f64 = 1e-12;

/// Degrees of freedom from which [`DynamicsWorkspace::new`] picks faer's
/// Cholesky over nalgebra's when the `faer` feature is on (the crossover
/// measured by `benches/solve.rs`, see `docs/performance.md`).
pub const FAER_MIN_DOF: usize = 50;

/// Which dense Cholesky factorisation forward dynamics uses. Both are
/// allocation-free with a workspace.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum CholeskyBackend {
    /// `nalgebra::Cholesky` (faster below [`FAER_MIN_DOF`] joints; the only
    /// backend without the `faer` feature). Up to 8 joints its operations
    /// run in this crate's unrolled copy of them, the same bits.
    Nalgebra,
    /// `faer`'s in-place `LLᵀ` with a preallocated `MemBuffer` (faster from
    /// [`FAER_MIN_DOF`] joints). Needs the `faer` feature.
    #[cfg(feature = "faer")]
    Faer,
}

/// `nalgebra::Cholesky::new` of the symmetric `n × n` matrix in the
/// column-major buffer `a`, with every entry's operations in its order, so
/// that the factor is the same bits: `a_ij ← (−L_jk) L_ik + a_ij` for
/// `k = 0, 1, …, j − 1` (its `axpy`, column by column there, entry by entry
/// here: each entry sees the same sequence; `x + y` and `y + x` are the same
/// bits), then `L_jj = √a_jj` and
/// `L_ij = a_ij / L_jj` for `i > j`. Like nalgebra it reads and writes only
/// the lower triangle. `false` (the buffer then partly factorised) where
/// nalgebra refuses: a diagonal that is zero, negative or NaN.
///
/// Up to eight joints the size is a constant of the compiled loop
/// ([`with_dof`]), which unrolls it: at `n = 7` the loops are a few steps
/// each, and their set-up, not the arithmetic, was the cost.
pub(crate) fn cholesky_in_place(n: usize, a: &mut [f64]) -> bool {
    with_dof!(n, |n| cholesky_body(n, a))
}

/// The body of [`cholesky_in_place`] (inlined with `n` constant where
/// [`with_dof`] gives it).
#[inline(always)]
fn cholesky_body(n: usize, a: &mut [f64]) -> bool {
    let a = &mut a[..n * n];
    for j in 0..n {
        let mut diag = a[j * n + j];
        for k in 0..j {
            let l_jk = a[k * n + j];
            diag += -l_jk * l_jk;
        }
        // `Cholesky::new`: zero, or no square root (negative, NaN).
        if diag <= 0.0 || diag.is_nan() {
            return false;
        }
        let denom = diag.sqrt();
        a[j * n + j] = denom;
        for i in j + 1..n {
            let mut v = a[j * n + i];
            for k in 0..j {
                v += -a[k * n + j] * a[k * n + i];
            }
            a[j * n + i] = v / denom;
        }
    }
    true
}

/// `nalgebra::Cholesky::solve_mut` with the factor of [`cholesky_in_place`]
/// (column-major, lower triangle), every entry's operations in its order:
/// `L y = b` (`y_r = ((−y_i) L_ri + ⋯ + b_r) / L_rr` over `i < r` in
/// increasing order, its column `axpy`s entry by entry), then `Lᵀ x = y`
/// from the last row (`x_i = (y_i − L_(i+1.., i) · x_(i+1..)) / L_ii`, the
/// dot product in nalgebra's order, [`nalgebra_dot`]).
pub(crate) fn cholesky_solve_in_place(n: usize, l: &[f64], b: &mut [f64]) {
    with_dof!(n, |n| solve_body(n, l, b))
}

/// The body of [`cholesky_solve_in_place`].
#[inline(always)]
fn solve_body(n: usize, l: &[f64], b: &mut [f64]) {
    let (l, b) = (&l[..n * n], &mut b[..n]);
    for r in 0..n {
        let mut v = b[r];
        for i in 0..r {
            v += -b[i] * l[i * n + r];
        }
        b[r] = v / l[r * n + r];
    }
    for i in (0..n).rev() {
        let col = &l[i * n..(i + 1) * n];
        let dot = nalgebra_dot(&col[i + 1..], &b[i + 1..]);
        b[i] = (b[i] - dot) / col[i];
    }
}

/// The dot product of two equally long slices in the order of nalgebra's
/// `dot` for dynamically sized vectors (`Matrix::dotx`): eight lanes over
/// whole chunks of eight, summed pairwise into a zero, then the rest one by
/// one.
#[inline(always)]
fn nalgebra_dot(x: &[f64], y: &[f64]) -> f64 {
    let mut res = 0.0;
    let whole = x.len() / 8 * 8;
    if whole > 0 {
        let mut acc = [0.0f64; 8];
        for (cx, cy) in x[..whole].chunks_exact(8).zip(y[..whole].chunks_exact(8)) {
            for k in 0..8 {
                acc[k] += cx[k] * cy[k];
            }
        }
        res += acc[0] + acc[4];
        res += acc[1] + acc[5];
        res += acc[2] + acc[6];
        res += acc[3] + acc[7];
    }
    // (Without a whole chunk the lanes are zeros, and `0 + (0 + 0)` leaves
    // `res` at `+0`.)
    for k in whole..x.len() {
        res += x[k] * y[k];
    }
    res
}

/// Scratch memory for [`forward_dynamics_into`], [`inverse_dynamics_into`] and
/// [`passivity_into`]: the model's own workspace, the dense terms
/// ([`DenseScratch`]) and `F`.
///
/// Allocate it once per model (`DynamicsWorkspace::new(&model)`), then reuse it.
///
/// ```
/// use robot_dynamics::{CholeskyBackend, DynamicsWorkspace, TwoLinkArm};
/// let ws = DynamicsWorkspace::new(&TwoLinkArm::paper());
/// assert_eq!((ws.dof(), ws.backend()), (2, CholeskyBackend::Nalgebra));
/// ```
#[derive(Debug, Clone)]
pub struct DynamicsWorkspace<W> {
    /// The model's own scratch memory.
    pub model: W,
    pub(crate) dense: DenseScratch,
    f: Vec<f64>,
}

/// The dense scratch terms of a [`DynamicsWorkspace`]: `M`, `V`, `G`, a
/// right-hand side and the Cholesky backend's buffers, handed to the hooks
/// [`Coriolis::passivity_terms_into`] and
/// [`Coriolis::forward_dynamics_terms_into`]. Their provided (dense)
/// implementations fill it; a model with a recursive form uses what it needs.
#[derive(Debug, Clone)]
pub struct DenseScratch {
    m: DMatrix<f64>,
    v: DMatrix<f64>,
    g: Vec<f64>,
    rhs: DVector<f64>,
    #[cfg(feature = "faer")]
    faer: Option<crate::faer_backend::FaerScratch>,
}

impl DenseScratch {
    /// Degrees of freedom this scratch was built for.
    pub fn dof(&self) -> usize {
        self.g.len()
    }

    /// The `n×n` inertia buffer (what [`DynamicsWorkspace::last_inertia`] shows).
    pub fn inertia_mut(&mut self) -> &mut DMatrix<f64> {
        &mut self.m
    }

    /// The length-`n` right-hand-side buffer.
    pub fn rhs_mut(&mut self) -> &mut [f64] {
        self.rhs.as_mut_slice()
    }

    /// Solves `M x = rhs` by the Cholesky backend, with `M` and the
    /// right-hand side in this scratch, into `qdd`; `M` is overwritten with
    /// its factor. A pivot `L_jj²` below [`SINGULAR_PIVOT_RATIO`] times the
    /// largest diagonal entry of `M` is [`DynamicsError::SingularInertia`]
    /// (`qdd` is then left as is).
    pub(crate) fn cholesky_solve_into(&mut self, qdd: &mut [f64]) -> Result<(), DynamicsError> {
        let n = self.dof();
        let scale = (0..n).map(|i| self.m[(i, i)]).fold(0.0_f64, f64::max);
        let is_singular = |l: &DMatrix<f64>| {
            !(scale.is_finite() && scale > 0.0)
                || (0..n).any(|j| {
                    let pivot = l[(j, j)] * l[(j, j)];
                    pivot.is_nan() || pivot < SINGULAR_PIVOT_RATIO * scale
                })
        };
        #[cfg(feature = "faer")]
        let solved_by_faer = match &mut self.faer {
            Some(scratch) => {
                if !scratch.solve_in_place(&mut self.m, &mut self.rhs, is_singular) {
                    return Err(DynamicsError::SingularInertia);
                }
                true
            }
            None => false,
        };
        #[cfg(not(feature = "faer"))]
        let solved_by_faer = false;
        if !solved_by_faer && n <= UNROLLED_MAX_DOF {
            if !cholesky_in_place(n, self.m.as_mut_slice()) || is_singular(&self.m) {
                return Err(DynamicsError::SingularInertia);
            }
            cholesky_solve_in_place(n, self.m.as_slice(), self.rhs.as_mut_slice());
        } else if !solved_by_faer {
            // `Cholesky::new` consumes its matrix and factorises in place;
            // `unpack_dirty` hands the buffer back, so that the workspace keeps its
            // allocation.
            let m = std::mem::replace(&mut self.m, DMatrix::zeros(0, 0));
            let Some(chol) = Cholesky::new(m) else {
                // Error path only: the consumed buffer is re-allocated.
                self.m = DMatrix::zeros(n, n);
                return Err(DynamicsError::SingularInertia);
            };
            let singular = is_singular(chol.l_dirty());
            if !singular {
                chol.solve_mut(&mut self.rhs);
            }
            self.m = chol.unpack_dirty();
            if singular {
                return Err(DynamicsError::SingularInertia);
            }
        }
        for (a, r) in qdd.iter_mut().zip(self.rhs.iter()) {
            *a = *r;
        }
        Ok(())
    }

    /// Whether the solves go to faer (`CholeskyBackend::Faer`).
    pub(crate) fn uses_faer(&self) -> bool {
        #[cfg(feature = "faer")]
        return self.faer.is_some();
        #[cfg(not(feature = "faer"))]
        false
    }

    /// Errors unless this scratch is for `n` joints.
    pub fn check_dof(&self, n: usize) -> Result<(), DynamicsError> {
        if self.dof() != n {
            return Err(DynamicsError::DimensionMismatch {
                what: "workspace",
                expected: n,
                got: self.dof(),
            });
        }
        Ok(())
    }
}

impl<W> DynamicsWorkspace<W> {
    /// Allocates a workspace for `model`, with the faster Cholesky backend for
    /// its size: faer from [`FAER_MIN_DOF`] joints when the `faer` feature is
    /// on, nalgebra otherwise.
    pub fn new<R: Model<Workspace = W> + ?Sized>(model: &R) -> Self {
        #[cfg(feature = "faer")]
        if model.dof() >= FAER_MIN_DOF {
            return Self::with_backend(model, CholeskyBackend::Faer);
        }
        Self::with_backend(model, CholeskyBackend::Nalgebra)
    }

    /// Allocates a workspace for `model` with the given Cholesky backend.
    pub fn with_backend<R: Model<Workspace = W> + ?Sized>(
        model: &R,
        backend: CholeskyBackend,
    ) -> Self {
        let n = model.dof();
        #[cfg(not(feature = "faer"))]
        let CholeskyBackend::Nalgebra = backend;
        Self {
            model: model.workspace(),
            dense: DenseScratch {
                m: DMatrix::zeros(n, n),
                v: DMatrix::zeros(n, n),
                g: vec![0.0; n],
                rhs: DVector::zeros(n),
                #[cfg(feature = "faer")]
                faer: (backend == CholeskyBackend::Faer)
                    .then(|| crate::faer_backend::FaerScratch::new(n)),
            },
            f: vec![0.0; n],
        }
    }

    /// The Cholesky backend in use.
    pub fn backend(&self) -> CholeskyBackend {
        #[cfg(feature = "faer")]
        if self.dense.faer.is_some() {
            return CholeskyBackend::Faer;
        }
        CholeskyBackend::Nalgebra
    }

    /// Degrees of freedom this workspace was built for.
    pub fn dof(&self) -> usize {
        self.f.len()
    }

    /// `M(q)` as evaluated by the last successful [`passivity_into`] with
    /// this workspace (zeros before any), so that a caller that also needs
    /// `M` (`L₁ = ½ αᵀ M α`) does not evaluate it twice. After
    /// [`inverse_dynamics_into`] or [`forward_dynamics_into`] its content is
    /// unspecified (the dense forms leave `M` or its Cholesky factor there;
    /// [`SerialChain`](crate::SerialChain)'s recursions do not evaluate `M`).
    pub fn last_inertia(&self) -> &DMatrix<f64> {
        &self.dense.m
    }

    fn check_dof(&self, n: usize) -> Result<(), DynamicsError> {
        if self.dof() != n {
            return Err(DynamicsError::DimensionMismatch {
                what: "workspace",
                expected: n,
                got: self.dof(),
            });
        }
        Ok(())
    }
}

/// Forward dynamics `q̈ = M(q)⁻¹ (τ − V(q, q̇) q̇ − G(q) − F(q̇) − τ_d)`,
/// without heap allocation: a Cholesky solve of the dense `M` (the
/// workspace's [`CholeskyBackend`]), with `M` by the CRBA and `V q̇ + G` by
/// the RNEA for a [`SerialChain`](crate::SerialChain) (through
/// [`Coriolis::forward_dynamics_terms_into`]).
///
/// `tau_d` is the disturbance torque of Eq. (1) (`None` for zero).
/// Errors: wrong lengths, non-finite inputs, a singular `M`
/// ([`DynamicsError::SingularInertia`]) or a non-finite result.
///
/// ```
/// use robot_dynamics::{CoulombFriction, DynamicsWorkspace, TwoLinkArm, forward_dynamics_into};
///
/// let arm = TwoLinkArm::paper();
/// let friction = CoulombFriction::paper();
/// let mut ws = DynamicsWorkspace::new(&arm);
/// let mut qdd = [0.0; 2];
/// forward_dynamics_into(&arm, &friction, &mut ws, &[0.1, -0.2], &[0.0, 0.3], &[1.0, 0.5], None, &mut qdd)
///     .unwrap();
/// assert!(qdd.iter().all(|a| a.is_finite()));
/// ```
pub fn forward_dynamics_into<R, F>(
    model: &R,
    friction: &F,
    ws: &mut DynamicsWorkspace<R::Workspace>,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    tau_d: Option<&[f64]>,
    qdd: &mut [f64],
) -> Result<(), DynamicsError>
where
    R: RigidBody + ?Sized,
    F: Friction + ?Sized,
{
    let n = model.dof();
    ws.check_dof(n)?;
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("tau", tau, n)?;
    if let Some(d) = tau_d {
        check_vector("tau_d", d, n)?;
    }
    check_len("qdd", qdd, n)?;

    friction.friction_into(qd, &mut ws.f)?;
    model.forward_dynamics_terms_into(
        &mut ws.model,
        &mut ws.dense,
        q,
        qd,
        tau,
        &ws.f,
        tau_d,
        qdd,
    )?;
    if qdd.iter().any(|a| !a.is_finite()) {
        return Err(DynamicsError::NonFiniteResult { what: "qdd" });
    }
    Ok(())
}

/// Inverse dynamics `τ = M(q) q̈ + V(q, q̇) q̇ + G(q) + F(q̇)` (no
/// disturbance), without heap allocation: [`passivity_into`] at `q̇_r = q̇`,
/// `q̈_r = q̈` without keeping `M` (for a [`SerialChain`](crate::SerialChain)
/// the RNEA, `O(n)`).
///
/// ```
/// use robot_dynamics::{DynamicsWorkspace, NoFriction, TwoLinkArm, inverse_dynamics_into};
///
/// let arm = TwoLinkArm::paper();
/// let mut ws = DynamicsWorkspace::new(&arm);
/// let mut tau = [0.0; 2];
/// // At rest with the arm horizontal, τ balances gravity.
/// inverse_dynamics_into(&arm, &NoFriction, &mut ws, &[0.0, 0.0], &[0.0, 0.0], &[0.0, 0.0], &mut tau)
///     .unwrap();
/// assert!((tau[1] - 2.3 * 9.8).abs() < 1e-12);
/// ```
pub fn inverse_dynamics_into<R, F>(
    model: &R,
    friction: &F,
    ws: &mut DynamicsWorkspace<R::Workspace>,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<(), DynamicsError>
where
    R: RigidBody + ?Sized,
    F: Friction + ?Sized,
{
    let n = model.dof();
    ws.check_dof(n)?;
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("qdd", qdd, n)?;
    check_len("tau", tau, n)?;
    // Inverse dynamics is the passivity form at q̇_r = q̇, q̈_r = q̈ (without
    // keeping M).
    friction.friction_into(qd, &mut ws.f)?;
    model.passivity_terms_into(
        &mut ws.model,
        &mut ws.dense,
        q,
        qd,
        qd,
        qdd,
        &ws.f,
        false,
        tau,
    )?;
    if tau.iter().any(|t| !t.is_finite()) {
        return Err(DynamicsError::NonFiniteResult { what: "tau" });
    }
    Ok(())
}

/// The passivity-form term `f* = M(q) q̈_r + V(q, q̇) q̇_r + G(q) + F(q̇)` of
/// Eq. (5) (Pinocchio's `passivityRNEA`, plus friction), without heap
/// allocation.
///
/// `q̇_r = q̇_d + Λ e` and `q̈_r = q̈_d + Λ ė` are the reference velocity and
/// acceleration of the sliding variable `α = q̇_r − q̇`; with `V` in the
/// Christoffel convention, `τ = f* + K_v α` gives the closed loop
/// `M α̇ = −(K_v + V) α`. Pass [`NoFriction`](crate::NoFriction) to leave `F`
/// out. With `q̇_r = q̇` and `q̈_r = q̈` it is [`inverse_dynamics_into`], bit
/// for bit.
///
/// For a model in dense form each entry is evaluated in the order
/// `(G_i + F_i) + Σ_j (M_ij q̈_r,j + V_ij q̇_r,j)`, `j` ascending; a
/// [`SerialChain`](crate::SerialChain) computes `M q̈_r + V q̇_r + G` in one
/// `O(n)` passivity-RNEA pass, then adds `F` (and evaluates `M` by the CRBA
/// for [`DynamicsWorkspace::last_inertia`]); see
/// [`Coriolis::passivity_terms_into`].
///
/// Errors: wrong lengths (of the workspace, `q`, `qd`, `qd_r`, `qdd_r` or
/// `out`) and non-finite `q` or `qd`. `qd_r` and `qdd_r` are checked for
/// length only and `out` is not checked for finiteness: a non-finite
/// reference (an overflow upstream) propagates into `out`, to be reported by
/// the caller's check of the torque it builds from it.
///
/// ```
/// use robot_dynamics::{
///     CoulombFriction, DynamicsWorkspace, NoFriction, TwoLinkArm, inverse_dynamics_into,
///     passivity_into,
/// };
///
/// let arm = TwoLinkArm::paper();
/// let mut ws = DynamicsWorkspace::new(&arm);
/// let (q, qd) = ([0.3, -0.2], [0.5, 1.0]);
/// let (qd_r, qdd_r) = ([0.4, 0.9], [-1.0, 2.0]);
/// let mut f_star = [0.0; 2];
/// passivity_into(&arm, &CoulombFriction::paper(), &mut ws, &q, &qd, &qd_r, &qdd_r, &mut f_star)
///     .unwrap();
/// assert!(f_star.iter().all(|f| f.is_finite()));
///
/// // With q̇_r = q̇ the term is the inverse dynamics at q̈ = q̈_r.
/// let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
/// passivity_into(&arm, &NoFriction, &mut ws, &q, &qd, &qd, &qdd_r, &mut a).unwrap();
/// inverse_dynamics_into(&arm, &NoFriction, &mut ws, &q, &qd, &qdd_r, &mut b).unwrap();
/// assert_eq!(a, b);
/// ```
pub fn passivity_into<R, F>(
    model: &R,
    friction: &F,
    ws: &mut DynamicsWorkspace<R::Workspace>,
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    out: &mut [f64],
) -> Result<(), DynamicsError>
where
    R: RigidBody + ?Sized,
    F: Friction + ?Sized,
{
    let n = model.dof();
    ws.check_dof(n)?;
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_len("qd_r", qd_r, n)?;
    check_len("qdd_r", qdd_r, n)?;
    check_len("f_star", out, n)?;

    friction.friction_into(qd, &mut ws.f)?;
    model.passivity_terms_into(
        &mut ws.model,
        &mut ws.dense,
        q,
        qd,
        qd_r,
        qdd_r,
        &ws.f,
        true,
        out,
    )
}

/// Allocating wrapper around [`passivity_into`].
pub fn passivity<R, F>(
    model: &R,
    friction: &F,
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
) -> Result<Vec<f64>, DynamicsError>
where
    R: RigidBody + ?Sized,
    F: Friction + ?Sized,
{
    let mut ws = DynamicsWorkspace::new(model);
    let mut out = vec![0.0; model.dof()];
    passivity_into(model, friction, &mut ws, q, qd, qd_r, qdd_r, &mut out)?;
    Ok(out)
}

/// Allocating wrapper around [`forward_dynamics_into`].
pub fn forward_dynamics<R, F>(
    model: &R,
    friction: &F,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    tau_d: Option<&[f64]>,
) -> Result<Vec<f64>, DynamicsError>
where
    R: RigidBody + ?Sized,
    F: Friction + ?Sized,
{
    let mut ws = DynamicsWorkspace::new(model);
    let mut qdd = vec![0.0; model.dof()];
    forward_dynamics_into(model, friction, &mut ws, q, qd, tau, tau_d, &mut qdd)?;
    Ok(qdd)
}

/// Allocating wrapper around [`inverse_dynamics_into`].
pub fn inverse_dynamics<R, F>(
    model: &R,
    friction: &F,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<Vec<f64>, DynamicsError>
where
    R: RigidBody + ?Sized,
    F: Friction + ?Sized,
{
    let mut ws = DynamicsWorkspace::new(model);
    let mut tau = vec![0.0; model.dof()];
    inverse_dynamics_into(model, friction, &mut ws, q, qd, qdd, &mut tau)?;
    Ok(tau)
}

/// Evaluates the dense `M(q)`, `V(q, q̇)` and `G(q)` into `dense`: the terms
/// of the provided (dense) forward-dynamics and passivity hooks.
fn dense_terms<R>(
    model: &R,
    ws: &mut R::Workspace,
    dense: &mut DenseScratch,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DynamicsError>
where
    R: Inertia + Coriolis + Gravity + ?Sized,
{
    model.inertia_into(ws, q, &mut dense.m)?;
    model.coriolis_into(ws, q, qd, &mut dense.v)?;
    model.gravity_into(ws, q, &mut dense.g)
}

/// The provided [`Coriolis::forward_dynamics_terms_into`]: dense `M`, `V`,
/// `G` and a Cholesky solve.
pub(crate) fn dense_forward<R>(
    model: &R,
    ws: &mut R::Workspace,
    dense: &mut DenseScratch,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    f: &[f64],
    tau_d: Option<&[f64]>,
    qdd: &mut [f64],
) -> Result<(), DynamicsError>
where
    R: Inertia + Coriolis + Gravity + ?Sized,
{
    let n = model.dof();
    dense.check_dof(n)?;
    check_vector("tau", tau, n)?;
    check_len("F", f, n)?;
    if let Some(d) = tau_d {
        check_vector("tau_d", d, n)?;
    }
    check_len("qdd", qdd, n)?;
    dense_terms(model, ws, dense, q, qd)?;

    for i in 0..n {
        let mut r = tau[i] - dense.g[i] - f[i];
        if let Some(d) = tau_d {
            r -= d[i];
        }
        for j in 0..n {
            r -= dense.v[(i, j)] * qd[j];
        }
        dense.rhs[i] = r;
    }

    dense.cholesky_solve_into(qdd)
}

/// The provided [`Coriolis::passivity_terms_into`]: dense `M`, `V`, `G`,
/// then `(G_i + bias_i) + Σ_j (M_ij q̈_r,j + V_ij q̇_r,j)`, `j` ascending.
pub(crate) fn dense_passivity<R>(
    model: &R,
    ws: &mut R::Workspace,
    dense: &mut DenseScratch,
    q: &[f64],
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: &[f64],
    bias: &[f64],
    out: &mut [f64],
) -> Result<(), DynamicsError>
where
    R: Inertia + Coriolis + Gravity + ?Sized,
{
    let n = model.dof();
    dense.check_dof(n)?;
    check_len("qd_r", qd_r, n)?;
    check_len("qdd_r", qdd_r, n)?;
    check_len("bias", bias, n)?;
    check_len("f_star", out, n)?;
    dense_terms(model, ws, dense, q, qd)?;
    for i in 0..n {
        let mut acc = dense.g[i] + bias[i];
        for j in 0..n {
            acc += dense.m[(i, j)] * qdd_r[j] + dense.v[(i, j)] * qd_r[j];
        }
        out[i] = acc;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// nalgebra's factor and solution, or `None` where it refuses.
    fn nalgebra_solve(m: &DMatrix<f64>, b: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
        let chol = Cholesky::new(m.clone())?;
        let mut x = DVector::from_column_slice(b);
        chol.solve_mut(&mut x);
        Some((
            chol.unpack_dirty().as_slice().to_vec(),
            x.as_slice().to_vec(),
        ))
    }

    fn ours(m: &DMatrix<f64>, b: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
        let n = m.nrows();
        let mut a = m.as_slice().to_vec();
        if !cholesky_in_place(n, &mut a) {
            return None;
        }
        let mut x = b.to_vec();
        cholesky_solve_in_place(n, &a, &mut x);
        Some((a, x))
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// `A Aᵀ + d I`, with the entries of `A` that `zeros` marks set to zero
    /// of either sign (so that products and sums meet signed zeros).
    fn spd(n: usize, a: &[f64], zeros: &[i8], d: f64) -> DMatrix<f64> {
        let a = DMatrix::from_fn(n, n, |i, j| match zeros[i * n + j] {
            1 => 0.0,
            -1 => -0.0,
            _ => a[i * n + j],
        });
        &a * a.transpose() + DMatrix::identity(n, n) * d
    }

    proptest! {
        /// The factor (lower triangle and the untouched upper one) and the
        /// solution are nalgebra's, bit for bit, from 1 to 12 joints (past
        /// the eight lanes of its dot product), including diagonals that are
        /// refused (`d < 0` makes some `M` indefinite).
        #[test]
        fn the_in_place_cholesky_is_nalgebras_bit_for_bit(
            n in 1usize..=12,
            a in proptest::collection::vec(-3.0f64..3.0, 144),
            zeros in proptest::collection::vec(prop_oneof![Just(0i8), Just(0), Just(1), Just(-1)], 144),
            b in proptest::collection::vec(-10.0f64..10.0, 12),
            d in -0.5f64..2.0,
        ) {
            let m = spd(n, &a, &zeros, d);
            let (want, got) = (nalgebra_solve(&m, &b[..n]), ours(&m, &b[..n]));
            prop_assert_eq!(want.is_some(), got.is_some());
            if let (Some((lw, xw)), Some((lg, xg))) = (want, got) {
                prop_assert_eq!(bits(&lw), bits(&lg));
                prop_assert_eq!(bits(&xw), bits(&xg));
            }
        }
    }

    #[test]
    fn zero_negative_and_nan_diagonals_are_refused_as_nalgebra_refuses_them() {
        for d in [0.0, -0.0, -1.0, f64::NAN] {
            let m = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 1.0 + d]);
            // [4 2; 2 1] is singular: the second pivot is 1 + d − 1 = d.
            assert_eq!(
                ours(&m, &[1.0, 1.0]).is_some(),
                nalgebra_solve(&m, &[1.0, 1.0]).is_some()
            );
            assert!(ours(&m, &[1.0, 1.0]).is_none(), "{d}");
        }
        // A signed zero in the rhs and the factor: the dot product's leading
        // `0 +` makes `−0` products `+0`, as in nalgebra.
        let m = DMatrix::from_row_slice(3, 3, &[1.0, -0.0, 0.0, -0.0, 1.0, -0.0, 0.0, -0.0, 1.0]);
        let b = [-0.0, 0.0, -0.0];
        let (want, got) = (nalgebra_solve(&m, &b).unwrap(), ours(&m, &b).unwrap());
        assert_eq!(bits(&want.1), bits(&got.1));
        assert_eq!(bits(&want.0), bits(&got.0));
    }
}
