//! A generic n-link serial chain of revolute and prismatic joints, each with a
//! URDF-like fixed placement (`origin`: translation `xyz`, rotation `rpy`) and
//! an axis, each link with a mass, a centre of mass and a 3×3 inertia tensor
//! about its centre of mass (both in the link frame).
//!
//! * `M(q) = Σ_i m_i J_vᵢᵀ J_vᵢ + J_ωᵢᵀ (R_i I_i R_iᵀ) J_ωᵢ` from the link
//!   Jacobians (`J_vᵢ` at the centre of mass of link `i`).
//! * `G(q) = ∂U/∂q = −Σ_i m_i J_vᵢᵀ g` with `U = −Σ_i m_i gᵀ c_i(q)`, exactly.
//! * `Ṁ` and the partials `D_j = ∂M/∂q_j` are exact, by forward-mode dual
//!   numbers through the kinematics; `V` is the Christoffel matrix
//!   `V_kj = Σ_i c_ijk q̇_i`, `c_ijk = ½(∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)`,
//!   assembled as `V = ½(Ṁ + W − Wᵀ)` with columns `W_{:,j} = D_j q̇`
//!   (`V_kj = ½(Ṁ_kj + Σ_i ∂M_ki/∂q_j q̇_i − Σ_i ∂M_ji/∂q_k q̇_i)`), where
//!   `W` is the exact Jacobian of the momentum `M(q) q̇` (one dual pass per
//!   joint, `O(n²)` each), so `V` costs `O(n³)`.

use nalgebra::{DMatrix, Matrix3};
use serde::{Deserialize, Serialize};

use crate::dual::{Dual, Real};
use crate::{
    Coriolis, DynamicsError, Gravity, Inertia, InertiaDerivative, Model, PotentialEnergy,
    TwoLinkArm, check_vector,
};

type V3<S> = [S; 3];
type M3<S> = [[S; 3]; 3];

/// Kind of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation by `q` (rad) about the axis.
    Revolute,
    /// Translation by `q` (m) along the axis.
    Prismatic,
}

/// A fixed placement of a joint frame in its parent link's frame, as a URDF
/// `<origin xyz rpy>`: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    /// Translation (m).
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad).
    #[serde(default)]
    pub rpy: [f64; 3],
}

/// One joint: its kind, placement in the parent frame and axis (in the joint
/// frame; normalised at construction).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Placement in the parent link frame.
    #[serde(default)]
    pub origin: Origin,
    /// Joint axis (non-zero).
    pub axis: [f64; 3],
}

/// One link (the body moved by the joint of the same index).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Mass (kg), non-negative. A massless tail (a link and all links after
    /// it massless) is rejected, since `M` would be singular.
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    #[serde(default)]
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, in the link frame (kg·m²),
    /// row-major; symmetric positive semi-definite with principal moments
    /// satisfying the triangle inequality (all zero for a point mass).
    #[serde(default)]
    pub inertia: [[f64; 3]; 3],
}

/// Serialisable description of a [`SerialChain`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainSpec {
    /// Joints, base to tip.
    pub joints: Vec<JointSpec>,
    /// Links, one per joint.
    pub links: Vec<LinkSpec>,
    /// Gravity vector in the base frame (m/s²); `[0, 0, −9.81]` if omitted.
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

#[derive(Debug, Clone, Copy)]
struct Joint {
    kind: JointKind,
    rot: M3<f64>,
    pos: V3<f64>,
    axis: V3<f64>,
}

#[derive(Debug, Clone, Copy)]
struct Link {
    mass: f64,
    com: V3<f64>,
    inertia: M3<f64>,
}

/// An n-link serial chain of revolute and prismatic joints.
///
/// * `M(q) = Σ_i m_i J_vᵢᵀ J_vᵢ + J_ωᵢᵀ (R_i I_i R_iᵀ) J_ωᵢ` from the link
///   Jacobians (`J_vᵢ` at the centre of mass of link `i`);
/// * `Ṁ = ∂M/∂q · q̇` and `W_{:,j} = (∂M/∂q_j) q̇ = ∂(M q̇)/∂q_j` exactly, by
///   forward-mode dual numbers through the kinematics;
/// * `V = ½(Ṁ + W − Wᵀ)`, the Christoffel matrix
///   `V_kj = Σ_i c_ijk q̇_i`, `c_ijk = ½(∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)`;
/// * `G(q) = ∂U/∂q = −Σ_i m_i J_vᵢᵀ g` with `U = −Σ_i m_i gᵀ c_i(q)`.
///
/// Joint `i` sits at `origin` (URDF `xyz`, `rpy = Rz Ry Rx`) in the frame of
/// link `i − 1` (the base for `i = 0`), rotates about or slides along its unit
/// `axis` (joint frame), and carries link `i`, whose centre of mass and
/// inertia tensor are given in that frame.
///
/// ```
/// use robot_dynamics::{Inertia, SerialChain, TwoLinkArm};
///
/// let chain = SerialChain::paper_arm();
/// let (a, b) = (chain.inertia(&[0.3, 0.4]).unwrap(), TwoLinkArm::paper().inertia(&[0.3, 0.4]).unwrap());
/// assert!((a - b).amax() < 1e-12);
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "ChainSpec", into = "ChainSpec")]
pub struct SerialChain {
    spec: ChainSpec,
    joints: Vec<Joint>,
    links: Vec<Link>,
}

/// Two chains are equal when built from equal specs (the rest is derived).
impl PartialEq for SerialChain {
    fn eq(&self, other: &Self) -> bool {
        self.spec == other.spec
    }
}

impl TryFrom<ChainSpec> for SerialChain {
    type Error = DynamicsError;
    fn try_from(spec: ChainSpec) -> Result<Self, DynamicsError> {
        Self::new(spec)
    }
}
impl From<SerialChain> for ChainSpec {
    fn from(c: SerialChain) -> Self {
        c.spec
    }
}

fn invalid(name: String, value: f64, reason: &'static str) -> DynamicsError {
    DynamicsError::InvalidParameter {
        name,
        value,
        reason,
    }
}

fn check_finite(name: &str, x: &[f64]) -> Result<(), DynamicsError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(invalid(format!("{name}[{i}]"), x[i], "must be finite")),
        None => Ok(()),
    }
}

pub(crate) fn rpy_matrix([r, p, y]: [f64; 3]) -> M3<f64> {
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// Relative tolerance of the inertia checks, see [`inertia_tolerance`].
const INERTIA_RTOL: f64 = 1e-9;

/// The absolute tolerance (kg·m²) of the symmetry, positive semi-definiteness
/// and triangle-inequality checks of a link of mass `mass` and size `size`:
/// `1e-9 · max(mass · size², |trace I|)`.
///
/// The link's contribution to `M` is of order `mass · size² + trace I`
/// (`size`: the larger of the link frame's distances to the centre of mass and
/// to the next joint), so a violation below `1e-9` of that changes `M` by a
/// relative `1e-9` at most, far below the 6–9 significant digits URDF and CAD
/// exports give, and far above round-off: exported tensors such as
/// `ixx = -5.4e-20` on a 1 kg link pass, while a tolerance relative to the
/// entries themselves would reject them (a zero moment has no scale of its
/// own). Genuinely non-physical tensors (a negative moment or a violated
/// triangle inequality of more than that) are rejected.
pub(crate) fn inertia_tolerance(mass: f64, size: f64, i: &[[f64; 3]; 3]) -> f64 {
    let trace = (i[0][0] + i[1][1] + i[2][2]).abs();
    INERTIA_RTOL * (mass * size * size).max(trace).max(f64::MIN_POSITIVE)
}

/// Checks an inertia tensor about the centre of mass: finite, symmetric,
/// positive semi-definite, principal moments satisfying the triangle
/// inequality, each within [`inertia_tolerance`]`(mass, size, i)`. Errors name
/// `name` and the condition violated.
pub(crate) fn validate_inertia(
    name: &str,
    i: &[[f64; 3]; 3],
    mass: f64,
    size: f64,
) -> Result<(), DynamicsError> {
    for r in 0..3 {
        check_finite(&format!("{name}[{r}]"), &i[r])?;
    }
    let tol = inertia_tolerance(mass, size, i);
    for r in 0..3 {
        for c in 0..r {
            if (i[r][c] - i[c][r]).abs() > tol {
                return Err(invalid(
                    name.to_owned(),
                    i[r][c] - i[c][r],
                    "must be symmetric",
                ));
            }
        }
    }
    let m = Matrix3::from_fn(|r, c| 0.5 * (i[r][c] + i[c][r]));
    let mut ev = m.symmetric_eigenvalues();
    ev.as_mut_slice().sort_by(f64::total_cmp);
    if ev[0] < -tol {
        return Err(invalid(
            name.to_owned(),
            ev[0],
            "must be positive semi-definite (smallest principal moment given)",
        ));
    }
    if ev[0] + ev[1] < ev[2] - tol {
        return Err(invalid(
            name.to_owned(),
            ev[2],
            "principal moments must satisfy the triangle inequality (largest given)",
        ));
    }
    Ok(())
}

impl SerialChain {
    /// Validates `spec` and builds the chain. Errors name the offending
    /// parameter, e.g. `links[2].mass` or `joints[0].axis`.
    pub fn new(spec: ChainSpec) -> Result<Self, DynamicsError> {
        let n = spec.joints.len();
        if n == 0 {
            return Err(invalid(
                "joints".to_owned(),
                0.0,
                "needs at least one joint",
            ));
        }
        if spec.links.len() != n {
            return Err(DynamicsError::DimensionMismatch {
                what: "links",
                expected: n,
                got: spec.links.len(),
            });
        }
        check_finite("gravity", &spec.gravity)?;
        let mut joints = Vec::with_capacity(n);
        for (k, j) in spec.joints.iter().enumerate() {
            check_finite(&format!("joints[{k}].origin.xyz"), &j.origin.xyz)?;
            check_finite(&format!("joints[{k}].origin.rpy"), &j.origin.rpy)?;
            check_finite(&format!("joints[{k}].axis"), &j.axis)?;
            let norm = j.axis.iter().map(|a| a * a).sum::<f64>().sqrt();
            if norm < 1e-12 {
                return Err(invalid(
                    format!("joints[{k}].axis"),
                    norm,
                    "must be non-zero",
                ));
            }
            joints.push(Joint {
                kind: j.kind,
                rot: rpy_matrix(j.origin.rpy),
                pos: j.origin.xyz,
                axis: j.axis.map(|a| a / norm),
            });
        }
        let mut links = Vec::with_capacity(n);
        for (k, l) in spec.links.iter().enumerate() {
            if !(l.mass.is_finite() && l.mass >= 0.0) {
                return Err(invalid(
                    format!("links[{k}].mass"),
                    l.mass,
                    "must be finite and non-negative",
                ));
            }
            check_finite(&format!("links[{k}].com"), &l.com)?;
            let norm = |v: &[f64; 3]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
            let next = spec.joints.get(k + 1).map_or(0.0, |j| norm(&j.origin.xyz));
            let size = norm(&l.com).max(next);
            validate_inertia(&format!("links[{k}].inertia"), &l.inertia, l.mass, size)?;
            links.push(Link {
                mass: l.mass,
                com: l.com,
                inertia: l.inertia,
            });
        }
        // Zero-mass links are accepted, but not a massless tail: a joint that
        // moves only massless links has a zero row in M when it is prismatic
        // (and at most rotational inertia when revolute), so the tail is
        // rejected outright, named by its first link. Other singular
        // configurations (a point mass on a revolute axis) are left to
        // forward dynamics' `SingularInertia`.
        if let Some(k) = (0..n).rev().take_while(|&k| links[k].mass == 0.0).last() {
            return Err(invalid(
                format!("links[{k}].mass"),
                0.0,
                "this link and all links after it are massless, so M would be singular",
            ));
        }
        Ok(Self {
            spec,
            joints,
            links,
        })
    }

    /// The two-link planar arm of the paper as a chain: revolute joints about
    /// `z`, joint 2 at `(l1, 0, 0)` in link 1's frame, point masses at
    /// `(l_i, 0, 0)`, gravity `(0, −g, 0)`, so that angles are measured from
    /// the horizontal `x` axis.
    pub fn from_two_link_arm(arm: &TwoLinkArm) -> Result<Self, DynamicsError> {
        arm.validate()?;
        let joint = |x: f64| JointSpec {
            kind: JointKind::Revolute,
            origin: Origin {
                xyz: [x, 0.0, 0.0],
                rpy: [0.0; 3],
            },
            axis: [0.0, 0.0, 1.0],
        };
        let link = |m: f64, l: f64| LinkSpec {
            mass: m,
            com: [l, 0.0, 0.0],
            inertia: [[0.0; 3]; 3],
        };
        let spec = ChainSpec {
            joints: vec![joint(0.0), joint(arm.l1)],
            links: vec![link(arm.m1, arm.l1), link(arm.m2, arm.l2)],
            gravity: [0.0, -arm.g, 0.0],
        };
        Self::new(spec)
    }

    /// The paper's arm ([`TwoLinkArm::paper`]) as a chain.
    pub fn paper_arm() -> Self {
        Self::from_two_link_arm(&TwoLinkArm::paper()).expect("the paper's parameters are valid")
    }

    /// The description this chain was built from.
    pub fn spec(&self) -> &ChainSpec {
        &self.spec
    }
}

/// Scratch memory of a [`SerialChain`].
#[derive(Debug, Clone)]
pub struct ChainWorkspace {
    kin_f: Vec<Kin<f64>>,
    kin_d: Vec<Kin<Dual>>,
    jac_f: Vec<(V3<f64>, V3<f64>)>,
    jac_d: Vec<(V3<Dual>, V3<Dual>)>,
    q_d: Vec<Dual>,
    m_d: Vec<Dual>,
    p_d: Vec<Dual>,
    w: DMatrix<f64>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Kin<S> {
    /// Joint axis in the base frame.
    z: V3<S>,
    /// Joint origin in the base frame.
    p: V3<S>,
    /// Link centre of mass in the base frame.
    c: V3<S>,
    /// Link inertia about its centre of mass, base frame.
    iw: M3<S>,
}

#[inline]
fn mv<S: Real>(m: &M3<S>, v: &V3<S>) -> V3<S> {
    std::array::from_fn(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}
#[inline]
fn mv_c<S: Real>(m: &M3<S>, v: &V3<f64>) -> V3<S> {
    std::array::from_fn(|r| m[r][0].scale(v[0]) + m[r][1].scale(v[1]) + m[r][2].scale(v[2]))
}
#[inline]
fn mm<S: Real>(a: &M3<S>, b: &M3<S>) -> M3<S> {
    std::array::from_fn(|r| {
        std::array::from_fn(|c| a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c])
    })
}
#[inline]
fn mm_c<S: Real>(a: &M3<S>, b: &M3<f64>) -> M3<S> {
    std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            a[r][0].scale(b[0][c]) + a[r][1].scale(b[1][c]) + a[r][2].scale(b[2][c])
        })
    })
}
#[inline]
fn dot<S: Real>(a: &V3<S>, b: &V3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
fn cross<S: Real>(a: &V3<S>, b: &V3<S>) -> V3<S> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
fn add<S: Real>(a: &V3<S>, b: &V3<S>) -> V3<S> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
fn sub<S: Real>(a: &V3<S>, b: &V3<S>) -> V3<S> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Rotation by angle `t` about the unit axis `k` (Rodrigues).
fn axis_angle<S: Real>(k: &V3<f64>, t: S) -> M3<S> {
    let (s, c) = t.sin_cos();
    let one_c = S::cst(1.0) - c;
    let kk = |r: usize, col: usize| k[r] * k[col];
    let skew = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    std::array::from_fn(|r| {
        std::array::from_fn(|col| {
            let id = if r == col { 1.0 } else { 0.0 };
            // I + sin K + (1 − cos) K², with K² = k kᵀ − I.
            S::cst(id) + s.scale(skew[r][col]) + one_c.scale(kk(r, col) - id)
        })
    })
}

impl SerialChain {
    fn kinematics<S: Real>(&self, q: &[S], out: &mut [Kin<S>]) {
        let one = S::cst(1.0);
        let zero = S::cst(0.0);
        let mut rot: M3<S> = [[one, zero, zero], [zero, one, zero], [zero, zero, one]];
        let mut pos: V3<S> = [zero; 3];
        for (i, (j, l)) in self.joints.iter().zip(&self.links).enumerate() {
            let rj = mm_c(&rot, &j.rot);
            let pj = add(&pos, &mv_c(&rot, &j.pos));
            let z = mv_c(&rj, &j.axis);
            match j.kind {
                JointKind::Revolute => {
                    rot = mm(&rj, &axis_angle(&j.axis, q[i]));
                    pos = pj;
                }
                JointKind::Prismatic => {
                    rot = rj;
                    pos = add(&pj, &z.map(|a| a * q[i]));
                }
            }
            let c = add(&pos, &mv_c(&rot, &l.com));
            // R I Rᵀ
            let ri = mm_c(&rot, &l.inertia);
            let iw = std::array::from_fn(|r| {
                std::array::from_fn(|col| {
                    ri[r][0] * rot[col][0] + ri[r][1] * rot[col][1] + ri[r][2] * rot[col][2]
                })
            });
            out[i] = Kin { z, p: pj, c, iw };
        }
    }

    /// Jacobian columns `(J_v, J_ω)` of link `i`'s centre of mass for joints `0..=i`.
    fn link_jacobian<S: Real>(&self, kin: &[Kin<S>], i: usize, jac: &mut [(V3<S>, V3<S>)]) {
        let zero = [S::cst(0.0); 3];
        for j in 0..=i {
            let k = &kin[j];
            jac[j] = match self.joints[j].kind {
                JointKind::Revolute => (cross(&k.z, &sub(&kin[i].c, &k.p)), k.z),
                JointKind::Prismatic => (k.z, zero),
            };
        }
    }

    /// `M` into the column-major `n×n` slice `out`, from kinematics `kin`,
    /// summing the contributions of links `first..n` only (links before
    /// `first` do not depend on a dual seed placed at joint `first` or later).
    fn mass_matrix<S: Real>(
        &self,
        kin: &[Kin<S>],
        jac: &mut [(V3<S>, V3<S>)],
        out: &mut [S],
        first: usize,
    ) {
        let n = self.joints.len();
        out.fill(S::cst(0.0));
        for i in first..n {
            self.link_jacobian(kin, i, jac);
            let m = self.links[i].mass;
            let iw = &kin[i].iw;
            for k in 0..=i {
                let iwk = mv(iw, &jac[k].1);
                for j in k..=i {
                    let val = dot(&jac[j].0, &jac[k].0).scale(m) + dot(&jac[j].1, &iwk);
                    out[j + k * n] += val;
                }
            }
        }
        for k in 0..n {
            for j in 0..k {
                out[j + k * n] = out[k + j * n];
            }
        }
    }

    /// The generalised momentum `M(q) q̇ = Σ_i J_vᵢᵀ m_i J_vᵢ q̇ + J_ωᵢᵀ I_i J_ωᵢ q̇`
    /// into `out` without forming `M`, summing links `first..n` only.
    fn momentum<S: Real>(
        &self,
        kin: &[Kin<S>],
        jac: &mut [(V3<S>, V3<S>)],
        qd: &[f64],
        out: &mut [S],
        first: usize,
    ) {
        let n = self.joints.len();
        out.fill(S::cst(0.0));
        for i in first..n {
            self.link_jacobian(kin, i, jac);
            let zero = S::cst(0.0);
            let mut lin = [zero; 3];
            let mut ang = [zero; 3];
            for j in 0..=i {
                for a in 0..3 {
                    lin[a] += jac[j].0[a].scale(qd[j]);
                    ang[a] += jac[j].1[a].scale(qd[j]);
                }
            }
            let m = self.links[i].mass;
            let lin = lin.map(|x| x.scale(m));
            let ang = mv(&kin[i].iw, &ang);
            for j in 0..=i {
                out[j] += dot(&jac[j].0, &lin) + dot(&jac[j].1, &ang);
            }
        }
    }

    fn check_matrix(what: &'static str, m: &DMatrix<f64>, n: usize) -> Result<(), DynamicsError> {
        if m.nrows() != n || m.ncols() != n {
            return Err(DynamicsError::DimensionMismatch {
                what,
                expected: n,
                got: if m.nrows() != n { m.nrows() } else { m.ncols() },
            });
        }
        Ok(())
    }

    fn check_ws(ws: &ChainWorkspace, n: usize) -> Result<(), DynamicsError> {
        if ws.kin_f.len() != n {
            return Err(DynamicsError::DimensionMismatch {
                what: "workspace",
                expected: n,
                got: ws.kin_f.len(),
            });
        }
        Ok(())
    }

    /// Exact `∂M/∂q · d` (dual-number pass seeded with direction `d`) into
    /// `out`; `d` must vanish on joints `0..first`.
    fn directional_inertia_derivative(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        d: impl Fn(usize) -> f64,
        first: usize,
        out: &mut DMatrix<f64>,
    ) {
        let n = self.joints.len();
        for i in 0..n {
            ws.q_d[i] = Dual { re: q[i], du: d(i) };
        }
        self.kinematics(&ws.q_d, &mut ws.kin_d);
        self.mass_matrix(&ws.kin_d, &mut ws.jac_d, &mut ws.m_d, first);
        for (o, m) in out.as_mut_slice().iter_mut().zip(&ws.m_d) {
            *o = m.du;
        }
    }
}

impl Model for SerialChain {
    type Workspace = ChainWorkspace;
    fn dof(&self) -> usize {
        self.joints.len()
    }
    fn workspace(&self) -> ChainWorkspace {
        let n = self.joints.len();
        ChainWorkspace {
            kin_f: vec![Kin::default(); n],
            kin_d: vec![Kin::default(); n],
            jac_f: vec![Default::default(); n],
            jac_d: vec![Default::default(); n],
            q_d: vec![Dual::default(); n],
            m_d: vec![Dual::default(); n * n],
            p_d: vec![Dual::default(); n],
            w: DMatrix::zeros(n, n),
        }
    }
}

impl Inertia for SerialChain {
    fn inertia_into(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        m: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        Self::check_matrix("M", m, n)?;
        Self::check_ws(ws, n)?;
        self.kinematics(q, &mut ws.kin_f);
        self.mass_matrix(&ws.kin_f, &mut ws.jac_f, m.as_mut_slice(), 0);
        Ok(())
    }
}

impl InertiaDerivative for SerialChain {
    /// One dual-number pass seeded with `q̇`: `Ṁ = ∂M/∂q · q̇` exactly.
    fn inertia_derivative_into(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        qd: &[f64],
        mdot: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        Self::check_matrix("Mdot", mdot, n)?;
        Self::check_ws(ws, n)?;
        self.directional_inertia_derivative(ws, q, |i| qd[i], 0, mdot);
        Ok(())
    }
}

impl Coriolis for SerialChain {
    /// The Christoffel matrix from exact derivatives of `M`:
    /// `V = ½(Ṁ + W − Wᵀ)` with `Ṁ = ∂M/∂q · q̇` (one dual pass) and
    /// `W_{:,j} = (∂M/∂q_j) q̇ = ∂(M q̇)/∂q_j` (one dual pass over the
    /// momentum `M q̇` per joint).
    fn coriolis_into(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        qd: &[f64],
        v: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        Self::check_matrix("V", v, n)?;
        Self::check_ws(ws, n)?;
        // Ṁ into `v`, then W_{:,j} = (∂M/∂q_j) q̇ = ∂(M q̇)/∂q_j column by
        // column, each from one dual pass over M q̇ (O(n²) per pass).
        self.directional_inertia_derivative(ws, q, |i| qd[i], 0, v);
        let mut w = std::mem::replace(&mut ws.w, DMatrix::zeros(0, 0));
        for j in 0..n {
            for i in 0..n {
                ws.q_d[i] = Dual {
                    re: q[i],
                    du: if i == j { 1.0 } else { 0.0 },
                };
            }
            self.kinematics(&ws.q_d, &mut ws.kin_d);
            self.momentum(&ws.kin_d, &mut ws.jac_d, qd, &mut ws.p_d, j);
            for r in 0..n {
                w[(r, j)] = ws.p_d[r].du;
            }
        }
        for c in 0..n {
            for r in 0..n {
                v[(r, c)] = 0.5 * (v[(r, c)] + w[(r, c)] - w[(c, r)]);
            }
        }
        ws.w = w;
        Ok(())
    }
}

impl Gravity for SerialChain {
    fn gravity_into(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        g: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        if g.len() != n {
            return Err(DynamicsError::DimensionMismatch {
                what: "G",
                expected: n,
                got: g.len(),
            });
        }
        Self::check_ws(ws, n)?;
        self.kinematics(q, &mut ws.kin_f);
        g.fill(0.0);
        let grav = &self.spec.gravity;
        for i in 0..n {
            self.link_jacobian(&ws.kin_f, i, &mut ws.jac_f);
            let m = self.links[i].mass;
            for j in 0..=i {
                g[j] -= m * dot(grav, &ws.jac_f[j].0);
            }
        }
        Ok(())
    }
}

impl PotentialEnergy for SerialChain {
    /// `U = −Σ_i m_i gᵀ c_i(q)`.
    fn potential_energy_with(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
    ) -> Result<f64, DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        Self::check_ws(ws, n)?;
        self.kinematics(q, &mut ws.kin_f);
        let grav = &self.spec.gravity;
        Ok(-(0..n)
            .map(|i| self.links[i].mass * dot(grav, &ws.kin_f[i].c))
            .sum::<f64>())
    }
}
