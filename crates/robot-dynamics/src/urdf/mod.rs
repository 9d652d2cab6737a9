//! Loading a [`SerialChain`] from URDF (feature `urdf`, on by default; the
//! parser is the `urdf-rs` crate).
//!
//! The URDF tree becomes a serial chain from a base link to a tip link:
//!
//! * revolute, continuous and prismatic joints on the base→tip path become
//!   the chain's joints, their `<origin>` and `<axis>` copied (the chain uses
//!   the URDF conventions);
//! * fixed joints are merged: the child link's inertia is added to the body it
//!   is attached to (mass sum, combined centre of mass, parallel-axis theorem,
//!   tensors rotated into the body frame), and the placement of the next
//!   moving joint composed through it;
//! * joints off the path are locked (at 0, or at
//!   [`UrdfOptions::locked`]), their whole subtree merged into the chain body
//!   they hang from; a path joint named in `locked` is locked too;
//! * links above the base are ignored and links rigidly attached to the base
//!   do not move, so their inertia is ignored;
//! * zero-mass links are accepted; non-physical inertia tensors are rejected
//!   ([`UrdfError::NonPhysicalInertia`]) or, with
//!   [`UrdfOptions::project_inertia`], projected to the nearest physical one;
//! * a chain whose last moving joints move only massless links (a singular
//!   inertia matrix) is rejected, naming the first such joint
//!   ([`UrdfError::MasslessSubchain`]); other singular configurations are
//!   left to forward dynamics' [`SingularInertia`](crate::DynamicsError::SingularInertia).
//!
//! Floating, planar and spherical joints and mimic joints between base and
//! tip are errors naming the joint; so is NaN or an infinity in any numeric
//! attribute (limits excepted: an infinite limit is no limit).

mod error;
mod load;
mod types;

use std::path::Path;

pub use error::UrdfError;
pub use types::{JointLimits, UrdfChain, UrdfNote, UrdfOptions};

use crate::SerialChain;

impl SerialChain {
    /// Loads a chain from a URDF file; see [`SerialChain::from_urdf_str`].
    /// Errors name the file.
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        options: &UrdfOptions,
    ) -> Result<UrdfChain, UrdfError> {
        let path = path.as_ref();
        let xml = std::fs::read_to_string(path).map_err(|e| UrdfError::Read {
            file: Some(path.to_owned()),
            reason: e.to_string(),
        })?;
        load::load(&xml, options).map_err(|e| e.in_file(path.to_owned()))
    }

    /// Loads a chain from URDF text: the chain from `options.base` to
    /// `options.tip` with the merges and locks of the [module
    /// documentation](crate::urdf), the joint names, limits and notes.
    ///
    /// ```
    /// use robot_dynamics::{Gravity, Model, SerialChain, UrdfOptions};
    ///
    /// let urdf = r#"<robot name="arm">
    ///   <link name="base"/>
    ///   <link name="upper">
    ///     <inertial><origin xyz="0.25 0 0"/><mass value="1"/>
    ///       <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
    ///   </link>
    ///   <link name="tool">
    ///     <inertial><mass value="0.5"/>
    ///       <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    ///   </link>
    ///   <joint name="shoulder" type="revolute">
    ///     <parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    ///     <limit lower="-2" upper="2" effort="50" velocity="3"/>
    ///   </joint>
    ///   <joint name="flange" type="fixed">
    ///     <parent link="upper"/><child link="tool"/><origin xyz="0.5 0 0"/>
    ///   </joint>
    /// </robot>"#;
    /// let arm = SerialChain::from_urdf_str(urdf, &UrdfOptions::default()).unwrap();
    /// assert_eq!(arm.joint_names, ["shoulder"]);
    /// assert_eq!(arm.limits[0].upper, Some(2.0));
    /// // The tool (0.5 kg at 0.5 m) is merged into the upper arm (1 kg at 0.25 m).
    /// assert_eq!(arm.chain.spec().links[0].mass, 1.5);
    /// assert!((arm.chain.spec().links[0].com[0] - 1.0 / 3.0).abs() < 1e-15);
    /// println!("{}", arm.notes[0]); // link `tool` merged into `upper`
    /// // Horizontal, rotating about y: G = ∂U/∂q = −(m₁ c₁ + m₂ c₂) · 9.81.
    /// let g = arm.chain.gravity(&[0.0]).unwrap();
    /// assert!((g[0] + 0.5 * 9.81).abs() < 1e-12);
    /// assert_eq!(arm.chain.dof(), 1);
    /// ```
    pub fn from_urdf_str(xml: &str, options: &UrdfOptions) -> Result<UrdfChain, UrdfError> {
        load::load(xml, options)
    }
}
