//! The options and the result of URDF loading.

use std::collections::BTreeMap;
use std::fmt;

use crate::SerialChain;

/// How to turn a URDF tree into a serial chain.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfOptions {
    /// The link fixed to the ground; `None`: the single root link. Links above
    /// it are ignored; links attached to it by fixed joints do not move, so
    /// their mass is ignored too.
    pub base: Option<String>,
    /// The last link of the chain; `None`: the link moved by the last moving
    /// joint, when every leaf of the tree below the base that hangs below a
    /// moving joint agrees on it (a chain, possibly ending in fixed
    /// tool/flange frames); otherwise an [`AmbiguousTip`](super::UrdfError::AmbiguousTip)
    /// error listing the leaves.
    pub tip: Option<String>,
    /// Positions of locked joints (rad or m) by joint name. Joints off the
    /// base→tip path are always locked (at 0 unless given here); a path joint
    /// named here is locked too instead of becoming a chain joint.
    pub locked: BTreeMap<String, f64>,
    /// Gravity in the base frame (m/s²).
    pub gravity: [f64; 3],
    /// Project non-physical link inertias (a negative principal moment, a
    /// violated triangle inequality) to the nearest physical tensor, with a
    /// [`UrdfNote::ProjectedInertia`], instead of rejecting them.
    pub project_inertia: bool,
}

impl Default for UrdfOptions {
    /// Single root as base, the chain's end as tip, nothing locked beyond the
    /// side branches, gravity `[0, 0, −9.81]`, no projection.
    fn default() -> Self {
        Self {
            base: None,
            tip: None,
            locked: BTreeMap::new(),
            gravity: [0.0, 0.0, -9.81],
            project_inertia: false,
        }
    }
}

/// The limits of one moving joint as the URDF gives them; `None` where the
/// URDF gives none.
///
/// Continuous joints have no position limits. A `<limit>` element that is
/// absent reads, in URDF 1.0, as zeros: `lower = upper = 0` and a zero
/// velocity or effort are taken as absent; infinite values (URDF 1.2's
/// meaning of an omitted limit) are absent too.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: Option<f64>,
    /// Upper position limit (rad or m).
    pub upper: Option<f64>,
    /// Velocity limit (rad/s or m/s).
    pub velocity: Option<f64>,
    /// Effort limit (N·m or N).
    pub effort: Option<f64>,
    /// Viscous damping of `<dynamics>` (N·m·s/rad or N·s/m).
    pub damping: Option<f64>,
    /// Coulomb friction of `<dynamics>` (N·m or N).
    pub friction: Option<f64>,
}

/// Something the loader did to the URDF tree, for callers to report.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum UrdfNote {
    /// A link rigidly attached to a chain body (by a fixed or locked joint)
    /// was merged into it: its inertia added by the parallel-axis theorem.
    Merged {
        /// The merged URDF link.
        link: String,
        /// The URDF link that names the chain body (or the base, whose
        /// merged links do not move and whose mass is therefore ignored).
        into: String,
    },
    /// A joint was locked at a position.
    Locked {
        /// The joint.
        joint: String,
        /// Its position (rad or m; 0 for a floating, planar or spherical joint
        /// off the path, locked at its origin).
        position: f64,
    },
    /// A link's inertia tensor was projected to the nearest physical one.
    ProjectedInertia {
        /// The URDF link.
        link: String,
        /// Frobenius norm of the change (kg·m²).
        change: f64,
    },
}

impl fmt::Display for UrdfNote {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Merged { link, into } => write!(f, "link `{link}` merged into `{into}`"),
            Self::Locked { joint, position } => write!(f, "joint `{joint}` locked at {position}"),
            Self::ProjectedInertia { link, change } => write!(
                f,
                "inertia of link `{link}` projected to the nearest physical tensor (change {change:e} kg·m²)"
            ),
        }
    }
}

/// A chain loaded from URDF, with what the URDF says about its joints.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct UrdfChain {
    /// The chain (joint `k` is `joint_names[k]`).
    pub chain: SerialChain,
    /// The `<robot name>`.
    pub robot: String,
    /// The base link used.
    pub base: String,
    /// The tip link used.
    pub tip: String,
    /// The moving joints, base to tip.
    pub joint_names: Vec<String>,
    /// The URDF link that names each chain body (the child of each moving
    /// joint; the links merged into it are in the notes).
    pub link_names: Vec<String>,
    /// Limits of each moving joint.
    pub limits: Vec<JointLimits>,
    /// What was merged, locked and projected, in order.
    pub notes: Vec<UrdfNote>,
}
