//! A generic n-link serial chain of revolute and prismatic joints, each with a
//! URDF-like fixed placement (`origin`: translation `xyz`, rotation `rpy`) and
//! an axis, each link with a mass, a centre of mass and a 3×3 inertia tensor
//! about its centre of mass (both in the link frame).
//!
//! The model traits use the recursive algorithms of `recursive.rs` on
//! base-frame spatial quantities (RNEA, CRBA, ABA, the `O(n²)` Christoffel
//! Coriolis matrix, the passivity RNEA). The Jacobian and dual-number forms
//! below are kept as the independent reference (`SerialChain::oracle_*`):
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
//!   joint, `O(n²)` each), so `V` costs `O(n³)`. `Ṁ`
//!   ([`InertiaDerivative`]) and `U` ([`PotentialEnergy`]) use this form.

use nalgebra::{DMatrix, Matrix3};
use serde::{Deserialize, Serialize};

use crate::dual::{Dual, Real};
use crate::recursive::{self, Bodies, LocalBody, LocalBuffers};
use crate::rigid::Body;
use crate::spatial::{BodyInertia, Motion};
use crate::{
    Coriolis, DenseScratch, DynamicsError, Gravity, Inertia, InertiaDerivative, Model,
    PotentialEnergy, TwoLinkArm, check_len, check_vector,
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

/// Joint `i` and link `i` in the *aligned* frame of link `i`, the link frame
/// turned by a constant rotation `Q_i` whose `z` axis is the joint axis
/// (`Q_i e_z = axis_i`), so that every joint moves about or along `z`: the
/// link frame's rotation is `R_i = R'_i Q_iᵀ` with
/// `R'_i = R'_{i−1} rot Rz(q_i)` (revolute) or `R'_{i−1} rot` (prismatic).
/// `Q_i` is a signed permutation for an axis along a coordinate axis, so
/// that those constants are exact.
#[derive(Debug, Clone, Copy)]
struct Aligned {
    kind: JointKind,
    /// `Q_{i−1}ᵀ R_origin Q_i` (`Q_{−1} = 1`).
    rot: M3<f64>,
    /// `Q_{i−1}ᵀ xyz`.
    pos: V3<f64>,
    mass: f64,
    /// `Q_iᵀ com`.
    com: V3<f64>,
    /// `Q_iᵀ I Q_i` (about the centre of mass).
    inertia: M3<f64>,
}

/// A rotation `Q` with `Q e_z = a` for the unit vector `a`: columns
/// `(x', a × x', a)`, `x'` the unit part of the coordinate axis least aligned
/// with `a` orthogonal to `a` (for `a = ±e_k`, `x' = e_{k+1}` exactly).
fn z_to_axis(a: &V3<f64>) -> M3<f64> {
    let k = (0..3)
        .min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs()))
        .unwrap_or(0);
    // Exactly a signed coordinate axis (then Q is a signed permutation).
    #[allow(clippy::float_cmp)]
    let aligned =
        (0..3).find(|&i| a[i].abs() == 1.0 && a[(i + 1) % 3] == 0.0 && a[(i + 2) % 3] == 0.0);
    let x = match aligned {
        Some(i) => {
            let mut e = [0.0; 3];
            e[(i + 1) % 3] = 1.0;
            e
        }
        None => {
            let mut e = [0.0; 3];
            e[k] = 1.0;
            let x = sub(&e, &a.map(|c| c * a[k]));
            let norm = dot(&x, &x).sqrt();
            x.map(|c| c / norm)
        }
    };
    let y = cross(a, &x);
    std::array::from_fn(|r| [x[r], y[r], a[r]])
}

/// `Aᵀ B`.
fn mtm(a: &M3<f64>, b: &M3<f64>) -> M3<f64> {
    std::array::from_fn(|r| {
        std::array::from_fn(|c| a[0][r] * b[0][c] + a[1][r] * b[1][c] + a[2][r] * b[2][c])
    })
}

/// `Aᵀ v`.
fn mtv(a: &M3<f64>, v: &V3<f64>) -> V3<f64> {
    std::array::from_fn(|r| a[0][r] * v[0] + a[1][r] * v[1] + a[2][r] * v[2])
}

fn aligned_frames(joints: &[Joint], links: &[Link]) -> Vec<Aligned> {
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut prev = id;
    joints
        .iter()
        .zip(links)
        .map(|(j, l)| {
            let qi = z_to_axis(&j.axis);
            let a = Aligned {
                kind: j.kind,
                rot: mm(&mtm(&prev, &j.rot), &qi),
                pos: mtv(&prev, &j.pos),
                mass: l.mass,
                com: mtv(&qi, &l.com),
                inertia: mm(&mtm(&qi, &l.inertia), &qi),
            };
            prev = qi;
            a
        })
        .collect()
}

/// An n-link serial chain of revolute and prismatic joints.
///
/// The model terms are recursive rigid-body algorithms on spatial vectors,
/// in the base frame (the RNEA: in the link frames) (Featherstone; as in
/// Pinocchio):
///
/// * `M(q)` by the composite-rigid-body algorithm (CRBA), `O(n²)`;
/// * `V(q, q̇)`, the Christoffel matrix
///   `V_kj = Σ_i c_ijk q̇_i`, `c_ijk = ½(∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)`,
///   by the recursion behind Pinocchio's `computeCoriolisMatrix`, `O(n²)`;
/// * `G(q)`, inverse dynamics and the passivity term `M q̈_r + V q̇_r + G`
///   by the recursive Newton–Euler algorithm (RNEA, and its passivity form),
///   `O(n)` ([`SerialChain::rnea_into`], [`SerialChain::passivity_rnea_into`]);
///   inverse dynamics (and the passivity term at `q̇_r = q̇`) in link-local
///   coordinates, with the inertias constant in their frames;
/// * forward dynamics by CRBA + RNEA + Cholesky (the faster at 6–7 joints),
///   and by the articulated-body algorithm (ABA), `O(n)`
///   ([`SerialChain::aba_into`]);
/// * `Ṁ = ∂M/∂q · q̇` exactly by forward-mode dual numbers through the
///   kinematics, independently of `V`, and `U = −Σ_i m_i gᵀ c_i(q)`.
///
/// The Jacobian/dual-number forms of `M`, `V` and `G`
/// ([`SerialChain::oracle_inertia`] and friends) are the reference the
/// recursions are tested against.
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
    aligned: Vec<Aligned>,
    /// The aligned frames' constants for the local-frame RNEA.
    local: Vec<LocalBody>,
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
        let aligned = aligned_frames(&joints, &links);
        let local = aligned
            .iter()
            .map(|a| LocalBody {
                revolute: a.kind == JointKind::Revolute,
                rot: a.rot,
                pos: a.pos,
                y: BodyInertia::from_com(a.mass, &a.com, &a.inertia),
            })
            .collect();
        Ok(Self {
            spec,
            joints,
            links,
            aligned,
            local,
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

    /// The same chain with a point mass of `mass` kg rigidly attached to link
    /// `link` at `at` (m, in that link's frame): a payload in the gripper, a
    /// tool, a sensor. The link becomes the composite rigid body: mass
    /// `m + m_p`, centre of mass `(m c + m_p at)/(m + m_p)`, inertia about it
    /// by the parallel-axis theorem (the arithmetic that merges the links of
    /// fixed URDF joints). A mass of zero gives an equal chain.
    ///
    /// ```
    /// use robot_dynamics::SerialChain;
    /// // The paper's arm with 1 kg more at the tip of link 2 (at l2 = 1 m).
    /// let arm = SerialChain::paper_arm();
    /// let loaded = arm.with_point_mass(1, 1.0, [1.0, 0.0, 0.0]).unwrap();
    /// assert_eq!(loaded.spec().links[1].mass, arm.spec().links[1].mass + 1.0);
    /// assert!(arm.with_point_mass(2, 1.0, [0.0; 3]).is_err()); // no link 2
    /// ```
    ///
    /// # Errors
    ///
    /// [`DynamicsError::InvalidParameter`] naming `link` when the chain has
    /// no such link, `mass` when it is negative or not finite, `at[i]` when a
    /// coordinate is not finite; and any error of [`SerialChain::new`] for
    /// the composite chain.
    pub fn with_point_mass(
        &self,
        link: usize,
        mass: f64,
        at: [f64; 3],
    ) -> Result<Self, DynamicsError> {
        let n = self.spec.links.len();
        if link >= n {
            return Err(invalid(
                "link".to_owned(),
                link as f64,
                "is not a link of the chain (links are numbered from 0, base to tip)",
            ));
        }
        if !(mass.is_finite() && mass >= 0.0) {
            return Err(invalid(
                "mass".to_owned(),
                mass,
                "must be finite and non-negative",
            ));
        }
        check_finite("at", &at)?;
        let l = &self.spec.links[link];
        let mut body = Body {
            mass: l.mass,
            com: l.com,
            inertia: l.inertia,
        };
        body.merge(&Body {
            mass,
            com: at,
            inertia: [[0.0; 3]; 3],
        });
        let mut spec = self.spec.clone();
        spec.links[link] = LinkSpec {
            mass: body.mass,
            com: body.com,
            inertia: body.inertia,
        };
        Self::new(spec)
    }
}

/// Scratch memory of a [`SerialChain`].
#[derive(Debug, Clone)]
pub struct ChainWorkspace {
    bodies: Bodies,
    local: LocalBuffers,
    kin_f: Vec<Kin<f64>>,
    kin_d: Vec<Kin<Dual>>,
    jac_f: Vec<(V3<f64>, V3<f64>)>,
    jac_d: Vec<(V3<Dual>, V3<Dual>)>,
    q_d: Vec<Dual>,
    m_d: Vec<Dual>,
    p_d: Vec<Dual>,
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
            bodies: Bodies::new(n),
            local: LocalBuffers::new(n),
            kin_f: vec![Kin::default(); n],
            kin_d: vec![Kin::default(); n],
            jac_f: vec![Default::default(); n],
            jac_d: vec![Default::default(); n],
            q_d: vec![Dual::default(); n],
            m_d: vec![Dual::default(); n * n],
            p_d: vec![Dual::default(); n],
        }
    }
}

impl SerialChain {
    /// Base-frame joint axes `s_i` and body inertias `Y_i` at `q` into
    /// `ws.bodies` (one forward-kinematics pass in the aligned frames, see
    /// [`Aligned`]). With `first_moments_only`, the rotational inertias of
    /// `Y_i` are left as they are (what [`recursive::gravity`] reads is the
    /// masses and first moments).
    fn load_bodies(&self, ws: &mut ChainWorkspace, q: &[f64], first_moments_only: bool) {
        let b = &mut ws.bodies;
        let mut rot = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut pos = [0.0; 3];
        for (i, j) in self.aligned.iter().enumerate() {
            let pj = add(&pos, &mv(&rot, &j.pos));
            let a = mm(&rot, &j.rot);
            let z = [a[0][2], a[1][2], a[2][2]];
            match j.kind {
                JointKind::Revolute => {
                    let (sn, cs) = q[i].sin_cos();
                    // a Rz(q): columns (a₀ c + a₁ s, a₁ c − a₀ s, a₂).
                    rot = a.map(|r| [r[0] * cs + r[1] * sn, r[1] * cs - r[0] * sn, r[2]]);
                    pos = pj;
                    // The axis through the joint origin p: (z, p × z).
                    b.s[i] = Motion {
                        w: z,
                        v: cross(&pj, &z),
                    };
                }
                JointKind::Prismatic => {
                    rot = a;
                    pos = add(&pj, &z.map(|c| c * q[i]));
                    b.s[i] = Motion { w: [0.0; 3], v: z };
                }
            }
            let c = add(&pos, &mv(&rot, &j.com));
            let y = &mut b.y[i];
            if first_moments_only {
                y.m = j.mass;
                y.h = c.map(|x| x * j.mass);
            } else {
                // R I Rᵀ, symmetric: the upper triangle, mirrored.
                let ri = mm(&rot, &j.inertia);
                let mut iw = [[0.0; 3]; 3];
                for r in 0..3 {
                    for k in r..3 {
                        let x = dot(&ri[r], &rot[k]);
                        iw[r][k] = x;
                        iw[k][r] = x;
                    }
                }
                *y = BodyInertia::from_com(j.mass, &c, &iw);
            }
        }
    }

    /// Inverse dynamics `τ = M(q) q̈ + V(q, q̇) q̇ + G(q)` (no friction) by the
    /// recursive Newton–Euler algorithm, `O(n)`, without heap allocation.
    ///
    /// ```
    /// use robot_dynamics::{Coriolis, Gravity, Inertia, Model, SerialChain};
    /// let chain = SerialChain::paper_arm();
    /// let mut ws = chain.workspace();
    /// let (q, qd, qdd) = ([0.3, -0.4], [1.0, 0.5], [0.2, -0.7]);
    /// let mut tau = [0.0; 2];
    /// chain.rnea_into(&mut ws, &q, &qd, &qdd, &mut tau).unwrap();
    /// let (m, v, g) = (chain.inertia(&q).unwrap(), chain.coriolis(&q, &qd).unwrap(), chain.gravity(&q).unwrap());
    /// for i in 0..2 {
    ///     let want = g[i] + (0..2).map(|j| m[(i, j)] * qdd[j] + v[(i, j)] * qd[j]).sum::<f64>();
    ///     assert!((tau[i] - want).abs() < 1e-12);
    /// }
    /// ```
    pub fn rnea_into(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        check_vector("qdd", qdd, n)?;
        check_len("tau", tau, n)?;
        Self::check_ws(ws, n)?;
        self.rnea_unchecked(ws, q, qd, Some(qdd), tau);
        Ok(())
    }

    /// The nonlinear effects `V(q, q̇) q̇ + G(q)` (RNEA at `q̈ = 0`), `O(n)`.
    pub fn nonlinear_effects_into(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        check_len("nle", out, n)?;
        Self::check_ws(ws, n)?;
        self.rnea_unchecked(ws, q, qd, None, out);
        Ok(())
    }

    /// The passivity term `M(q) q̈_r + V(q, q̇) q̇_r + G(q)` (no friction) in
    /// one `O(n)` pass (Pinocchio's `passivityRNEA`): the velocity products
    /// use `q̇`, their other factor `q̇_r`, which gives exactly the
    /// Christoffel `V`. `q_d_r`, `qdd_r` and `out` are checked for length only.
    pub fn passivity_rnea_into(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        check_len("qd_r", qd_r, n)?;
        check_len("qdd_r", qdd_r, n)?;
        check_len("f_star", out, n)?;
        Self::check_ws(ws, n)?;
        self.passivity_unchecked(ws, q, qd, qd_r, qdd_r, out);
        Ok(())
    }

    /// `M q̈_r + V q̇_r + G` on checked arguments: at `q̇_r = q̇` the
    /// local-frame RNEA (inverse dynamics, bit for bit), else the passivity
    /// RNEA on the base-frame bodies. Returns whether the base-frame bodies
    /// were loaded (the RNEA leaves them stale).
    fn passivity_unchecked(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
        out: &mut [f64],
    ) -> bool {
        if qd_r == qd {
            self.rnea_unchecked(ws, q, qd, Some(qdd_r), out);
            false
        } else {
            self.load_bodies(ws, q, false);
            recursive::passivity(
                &mut ws.bodies,
                &self.spec.gravity,
                qd,
                qd_r,
                Some(qdd_r),
                out,
            );
            true
        }
    }

    /// The local-frame RNEA ([`recursive::rnea_local`]) with every argument
    /// already checked: lengths `n` (and the workspace's), `q`, `qd` (and
    /// `qdd`) finite.
    pub(crate) fn rnea_unchecked(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        qd: &[f64],
        qdd: Option<&[f64]>,
        tau: &mut [f64],
    ) {
        recursive::rnea_local(
            &self.local,
            &mut ws.local,
            &self.spec.gravity,
            q,
            qd,
            qdd,
            tau,
        );
    }

    /// Forward dynamics `q̈ = M(q)⁻¹ (τ − V(q, q̇) q̇ − G(q))` (no friction) by
    /// the articulated-body algorithm, `O(n)`, without heap allocation.
    ///
    /// Errors: wrong lengths, non-finite inputs,
    /// [`DynamicsError::SingularInertia`] when an articulated pivot is below
    /// [`SINGULAR_PIVOT_RATIO`](crate::SINGULAR_PIVOT_RATIO) times the
    /// largest diagonal entry of `M`, a non-finite result.
    pub fn aba_into(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        check_vector("tau", tau, n)?;
        check_len("qdd", qdd, n)?;
        Self::check_ws(ws, n)?;
        self.load_bodies(ws, q, false);
        recursive::aba(&mut ws.bodies, &self.spec.gravity, qd, tau, qdd)?;
        if qdd.iter().any(|a| !a.is_finite()) {
            return Err(DynamicsError::NonFiniteResult { what: "qdd" });
        }
        Ok(())
    }

    /// `M(q)` from the link Jacobians, the reference the CRBA of
    /// [`Inertia::inertia_into`] is tested against (allocates).
    pub fn oracle_inertia(&self, q: &[f64]) -> Result<DMatrix<f64>, DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        let mut ws = self.workspace();
        let mut m = DMatrix::zeros(n, n);
        self.kinematics(q, &mut ws.kin_f);
        self.mass_matrix(&ws.kin_f, &mut ws.jac_f, m.as_mut_slice(), 0);
        Ok(m)
    }

    /// The Christoffel `V(q, q̇) = ½(Ṁ + W − Wᵀ)` from exact dual-number
    /// derivatives of `M` (`O(n³)`), the reference the recursion of
    /// [`Coriolis::coriolis_into`] is tested against (allocates).
    ///
    /// `Ṁ = ∂M/∂q · q̇` (one dual pass) and `W_{:,j} = (∂M/∂q_j) q̇ =
    /// ∂(M q̇)/∂q_j` (one dual pass over the momentum `M q̇` per joint).
    pub fn oracle_coriolis(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>, DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        let mut ws = self.workspace();
        let mut v = DMatrix::zeros(n, n);
        self.directional_inertia_derivative(&mut ws, q, |i| qd[i], 0, &mut v);
        let mut w = DMatrix::zeros(n, n);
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
        Ok(v)
    }

    /// `G(q) = −Σ_i m_i J_vᵢᵀ g` from the link Jacobians, the reference the
    /// RNEA of [`Gravity::gravity_into`] is tested against (allocates).
    pub fn oracle_gravity(&self, q: &[f64]) -> Result<Vec<f64>, DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        let mut ws = self.workspace();
        self.kinematics(q, &mut ws.kin_f);
        let mut g = vec![0.0; n];
        let grav = &self.spec.gravity;
        for i in 0..n {
            self.link_jacobian(&ws.kin_f, i, &mut ws.jac_f);
            let m = self.links[i].mass;
            for j in 0..=i {
                g[j] -= m * dot(grav, &ws.jac_f[j].0);
            }
        }
        Ok(g)
    }
}

impl Inertia for SerialChain {
    /// The composite-rigid-body algorithm, `O(n²)`.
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
        self.load_bodies(ws, q, false);
        recursive::crba(&ws.bodies, m.as_mut_slice());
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
    /// The Christoffel matrix by the `O(n²)` recursion behind Pinocchio's
    /// `computeCoriolisMatrix`: `V = Σ_i J_iᵀ (Y_i J̇_i + B(Y_i, v_i) J_i)`.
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
        self.load_bodies(ws, q, false);
        recursive::coriolis(&mut ws.bodies, qd, v.as_mut_slice());
        Ok(())
    }

    /// One passivity-RNEA pass ([`SerialChain::passivity_rnea_into`]) plus
    /// `bias`; with `keep_inertia`, the CRBA on the same kinematics writes
    /// `M(q)` into `dense`.
    fn passivity_terms_into(
        &self,
        ws: &mut ChainWorkspace,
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
        let n = self.dof();
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        check_len("qd_r", qd_r, n)?;
        check_len("qdd_r", qdd_r, n)?;
        check_len("bias", bias, n)?;
        check_len("f_star", out, n)?;
        Self::check_ws(ws, n)?;
        dense.check_dof(n)?;
        let bodies_loaded = self.passivity_unchecked(ws, q, qd, qd_r, qdd_r, out);
        if keep_inertia && !bodies_loaded {
            // The CRBA below needs the base-frame bodies.
            self.load_bodies(ws, q, false);
        }
        for (o, b) in out.iter_mut().zip(bias) {
            *o += b;
        }
        if keep_inertia {
            recursive::crba(&ws.bodies, dense.inertia_mut().as_mut_slice());
        }
        Ok(())
    }

    /// CRBA and the nonlinear effects `V q̇ + G` (RNEA at `q̈ = 0`) on one
    /// forward-kinematics pass, then the Cholesky solve of `dense` (its
    /// backend, its singularity test) with the right-hand side
    /// `((τ_i − (V q̇ + G)_i) − F_i) − τ_d,i`. At 6–7 joints this is faster
    /// than the articulated-body algorithm ([`SerialChain::aba_into`],
    /// `docs/performance.md`).
    fn forward_dynamics_terms_into(
        &self,
        ws: &mut ChainWorkspace,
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
        let n = self.dof();
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        check_vector("tau", tau, n)?;
        check_len("F", friction, n)?;
        if let Some(d) = tau_d {
            check_vector("tau_d", d, n)?;
        }
        check_len("qdd", qdd, n)?;
        Self::check_ws(ws, n)?;
        dense.check_dof(n)?;
        self.load_bodies(ws, q, false);
        recursive::crba(&ws.bodies, dense.inertia_mut().as_mut_slice());
        let rhs = dense.rhs_mut();
        recursive::passivity(&mut ws.bodies, &self.spec.gravity, qd, qd, None, rhs);
        for i in 0..n {
            let mut r = tau[i] - rhs[i] - friction[i];
            if let Some(d) = tau_d {
                r -= d[i];
            }
            rhs[i] = r;
        }
        dense.cholesky_solve_into(qdd)
    }
}

impl Gravity for SerialChain {
    /// The RNEA at rest, `O(n)`.
    fn gravity_into(
        &self,
        ws: &mut ChainWorkspace,
        q: &[f64],
        g: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = self.dof();
        check_vector("q", q, n)?;
        check_len("G", g, n)?;
        Self::check_ws(ws, n)?;
        self.load_bodies(ws, q, true);
        recursive::gravity(&ws.bodies, &self.spec.gravity, g);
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
