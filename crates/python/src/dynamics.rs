//! `ratfc.Chain`: a serial chain (`robot_dynamics::SerialChain`) and its
//! model terms.

use std::collections::BTreeMap;
use std::path::PathBuf;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use robot_dynamics::{
    Coriolis, Gravity, Inertia, Model, NoFriction, SerialChain, UrdfOptions, forward_dynamics,
    inverse_dynamics,
};

use crate::convert::{finite_scalar, floats, matrix, vector};
use crate::errors::{dynamics_error, guard, urdf_error};

/// A serial chain of revolute and prismatic joints, its rigid-body model
/// `M(q) q̈ + V(q, q̇) q̇ + G(q) = τ` (no friction).
///
/// Build one with `Chain.from_urdf(path)` or `Chain.paper_arm()`. Every
/// method takes 1-D float arrays (or sequences) of length `dof` and returns
/// new `float64` numpy arrays.
///
/// Example:
///     >>> import ratfc
///     >>> arm = ratfc.Chain.paper_arm()
///     >>> arm.inertia([0.0, 0.0]).shape
///     (2, 2)
#[pyclass(module = "ratfc", frozen)]
pub(crate) struct Chain {
    chain: SerialChain,
    joint_names: Option<Vec<String>>,
}

#[pymethods]
impl Chain {
    /// Loads the chain from `base` to `tip` of a URDF file.
    ///
    /// `base`: the link fixed to the ground (default: the root link);
    /// `tip`: the last link (default: the end of the single chain);
    /// `locked`: positions of joints to lock, by name; `gravity`: the
    /// gravity vector in the base frame (default `[0, 0, -9.81]`);
    /// `project_inertia`: project non-physical link inertias instead of
    /// refusing them. Fixed joints and side branches are merged into the
    /// chain's bodies.
    ///
    /// Raises `FileNotFoundError` for a missing file and `RatfcError` for a
    /// URDF that cannot be made a chain (the message names the file).
    ///
    /// Example:
    ///     >>> panda = ratfc.Chain.from_urdf("crates/robot-dynamics/robots/panda.urdf",
    ///     ...                               base="panda_link0", tip="panda_link8")
    ///     >>> panda.dof
    ///     7
    #[staticmethod]
    #[pyo3(signature = (path, base=None, tip=None, *, locked=None, gravity=None, project_inertia=false))]
    fn from_urdf(
        path: PathBuf,
        base: Option<String>,
        tip: Option<String>,
        locked: Option<BTreeMap<String, f64>>,
        gravity: Option<&Bound<'_, PyAny>>,
        project_inertia: bool,
    ) -> PyResult<Self> {
        let mut options = UrdfOptions {
            base,
            tip,
            project_inertia,
            ..UrdfOptions::default()
        };
        if let Some(g) = gravity {
            let g = floats(g, "gravity", 3)?;
            options.gravity.copy_from_slice(g.as_slice());
        }
        if let Some(locked) = locked {
            for (joint, &q) in &locked {
                finite_scalar(&format!("locked[{joint:?}]"), q)?;
            }
            options.locked = locked;
        }
        guard(|| {
            let loaded =
                SerialChain::from_urdf_file(&path, &options).map_err(|e| urdf_error(&e, &path))?;
            Ok(Self {
                joint_names: Some(loaded.joint_names.clone()),
                chain: loaded.chain,
            })
        })
    }

    /// The two-link arm of the paper's Section V (Eq. (30): `l1 = l2 = 1 m`,
    /// `m1 = 0.8 kg`, `m2 = 2.3 kg` point masses, `g = 9.8`), as a chain.
    ///
    /// Example:
    ///     >>> ratfc.Chain.paper_arm().gravity([0.0, 0.0])
    ///     array([52.92, 22.54])
    #[staticmethod]
    fn paper_arm() -> PyResult<Self> {
        guard(|| {
            Ok(Self {
                chain: SerialChain::paper_arm(),
                joint_names: None,
            })
        })
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The URDF names of the moving joints, base to tip (`None` for
    /// `paper_arm()`).
    #[getter]
    fn joint_names(&self) -> Option<Vec<String>> {
        self.joint_names.clone()
    }

    /// The inertia matrix `M(q)`, shape `(dof, dof)`.
    ///
    /// Example:
    ///     >>> ratfc.Chain.paper_arm().inertia([0.0, 0.0])
    ///     array([[10. ,  4.6],
    ///            [ 4.6,  2.3]])
    fn inertia<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.chain.dof();
        let q = floats(q, "q", n)?;
        let m = guard(|| {
            self.chain
                .inertia(q.as_slice())
                .map_err(|e| dynamics_error(&e))
        })?;
        Ok(matrix(py, &m))
    }

    /// The Coriolis/centripetal matrix `V(q, q̇)` (Christoffel convention:
    /// `V q̇` is the Coriolis torque, `Ṁ − 2V` is skew-symmetric), shape
    /// `(dof, dof)`.
    ///
    /// Example:
    ///     >>> v = ratfc.Chain.paper_arm().coriolis([0.0, 1.5707963267948966], [1.0, 0.0])
    ///     >>> float(round(v[1, 0], 12))
    ///     2.3
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.chain.dof();
        let (q, qd) = (floats(q, "q", n)?, floats(qd, "qd", n)?);
        let v = guard(|| {
            self.chain
                .coriolis(q.as_slice(), qd.as_slice())
                .map_err(|e| dynamics_error(&e))
        })?;
        Ok(matrix(py, &v))
    }

    /// The gravity torque `G(q)`, shape `(dof,)`.
    ///
    /// Example:
    ///     >>> ratfc.Chain.paper_arm().gravity([0.0, 0.0])
    ///     array([52.92, 22.54])
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = floats(q, "q", self.chain.dof())?;
        let g = guard(|| {
            self.chain
                .gravity(q.as_slice())
                .map_err(|e| dynamics_error(&e))
        })?;
        Ok(vector(py, g))
    }

    /// Forward dynamics `q̈ = M(q)⁻¹ (τ − V(q, q̇) q̇ − G(q))`, shape `(dof,)`.
    ///
    /// Example:
    ///     >>> arm = ratfc.Chain.paper_arm()
    ///     >>> arm.forward_dynamics([0.0, 0.0], [0.0, 0.0], arm.gravity([0.0, 0.0]))
    ///     array([0., 0.])
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.chain.dof();
        let (q, qd, tau) = (
            floats(q, "q", n)?,
            floats(qd, "qd", n)?,
            floats(tau, "tau", n)?,
        );
        let qdd = guard(|| {
            forward_dynamics(
                &self.chain,
                &NoFriction,
                q.as_slice(),
                qd.as_slice(),
                tau.as_slice(),
                None,
            )
            .map_err(|e| dynamics_error(&e))
        })?;
        Ok(vector(py, qdd))
    }

    /// Inverse dynamics `τ = M(q) q̈ + V(q, q̇) q̇ + G(q)`, shape `(dof,)`.
    ///
    /// Example:
    ///     >>> ratfc.Chain.paper_arm().inverse_dynamics([0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    ///     array([52.92, 22.54])
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.chain.dof();
        let (q, qd, qdd) = (
            floats(q, "q", n)?,
            floats(qd, "qd", n)?,
            floats(qdd, "qdd", n)?,
        );
        let tau = guard(|| {
            inverse_dynamics(
                &self.chain,
                &NoFriction,
                q.as_slice(),
                qd.as_slice(),
                qdd.as_slice(),
            )
            .map_err(|e| dynamics_error(&e))
        })?;
        Ok(vector(py, tau))
    }

    fn __repr__(&self) -> String {
        match &self.joint_names {
            Some(names) => format!("Chain(dof={}, joints={names:?})", self.chain.dof()),
            None => format!("Chain.paper_arm(dof={})", self.chain.dof()),
        }
    }
}
