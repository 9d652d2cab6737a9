//! The error type of URDF loading.

use std::path::PathBuf;

use crate::DynamicsError;

/// `"path: "` when the error came from a file, nothing otherwise.
fn at(file: &Option<PathBuf>) -> String {
    file.as_ref()
        .map(|f| format!("{}: ", f.display()))
        .unwrap_or_default()
}

/// Everything that can go wrong when loading a [`SerialChain`](crate::SerialChain)
/// from URDF. Each variant names the file (when loading from one) and the
/// element, link, joint or attribute at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read.
    #[error("{}cannot read the URDF file: {reason}", at(file))]
    Read {
        /// The file.
        file: Option<PathBuf>,
        /// The operating system's message.
        reason: String,
    },
    /// The text is not well-formed URDF (malformed or truncated XML, a
    /// missing required element or attribute, a number that does not parse).
    #[error("{}malformed URDF: {reason}", at(file))]
    Parse {
        /// The file.
        file: Option<PathBuf>,
        /// The parser's message.
        reason: String,
    },
    /// The robot has no links.
    #[error("{}the robot has no links", at(file))]
    NoLinks {
        /// The file.
        file: Option<PathBuf>,
    },
    /// Two links or two joints have the same name.
    #[error("{}two {element}s are named `{name}`", at(file))]
    DuplicateName {
        /// The file.
        file: Option<PathBuf>,
        /// `"link"` or `"joint"`.
        element: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A link named by a joint or by the options does not exist.
    #[error("{}unknown link `{link}` (named by {element})", at(file))]
    UnknownLink {
        /// The file.
        file: Option<PathBuf>,
        /// The missing link.
        link: String,
        /// Who names it, e.g. ``joint `elbow` parent`` or `options.tip`.
        element: String,
    },
    /// A joint named in [`UrdfOptions::locked`](super::UrdfOptions::locked)
    /// does not exist.
    #[error("{}unknown joint `{joint}` (named by {element})", at(file))]
    UnknownJoint {
        /// The file.
        file: Option<PathBuf>,
        /// The missing joint.
        joint: String,
        /// Who names it (`options.locked`).
        element: String,
    },
    /// A link is the child of more than one joint (the links do not form a tree).
    #[error("{}link `{link}` has several parent joints: {}", at(file), joints.join(", "))]
    MultipleParents {
        /// The file.
        file: Option<PathBuf>,
        /// The link.
        link: String,
        /// Its parent joints.
        joints: Vec<String>,
    },
    /// The joints form a closed loop through this link.
    #[error("{}the joints form a loop through link `{link}`", at(file))]
    Loop {
        /// The file.
        file: Option<PathBuf>,
        /// A link on the loop.
        link: String,
    },
    /// No base was given and the links have several roots.
    #[error("{}several root links ({}): name the base in the options", at(file), roots.join(", "))]
    MultipleRoots {
        /// The file.
        file: Option<PathBuf>,
        /// The links without a parent joint.
        roots: Vec<String>,
    },
    /// No tip was given and the tree below the base has several branches
    /// with moving joints.
    #[error("{}the tree has several leaves ({}): name the tip in the options", at(file), leaves.join(", "))]
    AmbiguousTip {
        /// The file.
        file: Option<PathBuf>,
        /// The leaf links below the base.
        leaves: Vec<String>,
    },
    /// The tip is not below the base.
    #[error("{}link `{tip}` is not below the base `{base}`", at(file))]
    TipNotBelowBase {
        /// The file.
        file: Option<PathBuf>,
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// No revolute, continuous or prismatic joint between base and tip.
    #[error("{}no moving joint between `{base}` and `{tip}`", at(file))]
    NoMovingJoint {
        /// The file.
        file: Option<PathBuf>,
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// A joint that cannot be represented: a floating, planar or spherical
    /// joint or a mimic joint between base and tip, a locked position for a
    /// joint without a scalar position.
    #[error("{}joint `{joint}` ({joint_type}): {reason}", at(file))]
    UnsupportedJoint {
        /// The file.
        file: Option<PathBuf>,
        /// The joint.
        joint: String,
        /// Its URDF type.
        joint_type: String,
        /// What is not supported.
        reason: &'static str,
    },
    /// A numeric attribute is NaN, infinite or out of range.
    #[error("{}{element}: `{attribute}` = {value} {reason}", at(file))]
    InvalidAttribute {
        /// The file.
        file: Option<PathBuf>,
        /// The element, e.g. ``joint `elbow` `` or ``link `forearm` ``.
        element: String,
        /// The attribute, e.g. `origin xyz` or `inertial mass`.
        attribute: String,
        /// The offending value (the first offending entry of a vector).
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// An option is NaN, infinite or out of range.
    #[error("{}option `{option}` = {value} {reason}", at(file))]
    InvalidOption {
        /// The file.
        file: Option<PathBuf>,
        /// The option, e.g. `gravity` or ``locked[`j1`]``.
        option: String,
        /// The offending value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A link's inertia tensor is not physical (and
    /// [`UrdfOptions::project_inertia`](super::UrdfOptions::project_inertia)
    /// is off).
    #[error("{}link `{link}`: inertia {reason} (value {value})", at(file))]
    NonPhysicalInertia {
        /// The file.
        file: Option<PathBuf>,
        /// The URDF link.
        link: String,
        /// The offending value (see `reason`).
        value: f64,
        /// The condition violated.
        reason: &'static str,
    },
    /// Every link moved by this joint (and by the joints after it) is
    /// massless, so the inertia matrix would be singular.
    #[error(
        "{}joint `{joint}` moves only massless links: the inertia matrix would be singular",
        at(file)
    )]
    MasslessSubchain {
        /// The file.
        file: Option<PathBuf>,
        /// The first joint of the massless part.
        joint: String,
    },
    /// The chain built from the URDF was rejected by [`SerialChain::new`](crate::SerialChain::new).
    #[error("{}the chain is invalid: {source}", at(file))]
    Chain {
        /// The file.
        file: Option<PathBuf>,
        /// The chain's error (its names index the moving joints).
        #[source]
        source: DynamicsError,
    },
}

/// `match $e { every variant's `file` field bound as `$file` => $body }`:
/// one list of the variants for the getter and the setter.
macro_rules! with_file {
    ($e:expr, $file:ident => $body:expr) => {
        match $e {
            UrdfError::Read { $file, .. }
            | UrdfError::Parse { $file, .. }
            | UrdfError::NoLinks { $file }
            | UrdfError::DuplicateName { $file, .. }
            | UrdfError::UnknownLink { $file, .. }
            | UrdfError::UnknownJoint { $file, .. }
            | UrdfError::MultipleParents { $file, .. }
            | UrdfError::Loop { $file, .. }
            | UrdfError::MultipleRoots { $file, .. }
            | UrdfError::AmbiguousTip { $file, .. }
            | UrdfError::TipNotBelowBase { $file, .. }
            | UrdfError::NoMovingJoint { $file, .. }
            | UrdfError::UnsupportedJoint { $file, .. }
            | UrdfError::InvalidAttribute { $file, .. }
            | UrdfError::InvalidOption { $file, .. }
            | UrdfError::NonPhysicalInertia { $file, .. }
            | UrdfError::MasslessSubchain { $file, .. }
            | UrdfError::Chain { $file, .. } => $body,
        }
    };
}

impl UrdfError {
    /// The file the error came from, if loading from one.
    pub fn file(&self) -> Option<&std::path::Path> {
        with_file!(self, file => file.as_deref())
    }

    /// The same error, attributed to `path`.
    pub(super) fn in_file(mut self, path: PathBuf) -> Self {
        with_file!(&mut self, file => *file = Some(path));
        self
    }
}
