//! The two-link planar arm of the paper, Eqs. (29)–(30), in closed form
//! (with the errata of `docs/paper-errata.md` corrected).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::{Coriolis, DynamicsError, Gravity, Inertia, Model, check_vector};

/// Two-link planar arm with point masses at the link ends; joint angles are
/// measured from the horizontal, gravity acts along `−y`.
///
/// ```text
/// M11 = (m1 + m2) l1² + m2 l2² + 2 m2 l1 l2 cos q2
/// M12 = M21 = m2 l2² + m2 l1 l2 cos q2
/// M22 = m2 l2²
/// V   = m2 l1 l2 sin q2 · [ −q̇2  −(q̇1 + q̇2) ; q̇1  0 ]
/// G   = [ (m1 + m2) l1 g cos q1 + m2 l2 g cos(q1 + q2) ;  m2 l2 g cos(q1 + q2) ]
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoLinkArm {
    /// Length of link 1 (m).
    pub l1: f64,
    /// Length of link 2 (m).
    pub l2: f64,
    /// Point mass at the end of link 1 (kg).
    pub m1: f64,
    /// Point mass at the end of link 2 (kg).
    pub m2: f64,
    /// Gravitational acceleration (m/s²).
    pub g: f64,
}

impl TwoLinkArm {
    /// Builds an arm, rejecting non-physical parameters.
    pub fn new(l1: f64, l2: f64, m1: f64, m2: f64, g: f64) -> Result<Self, DynamicsError> {
        for (name, value) in [("l1", l1), ("l2", l2), ("m1", m1), ("m2", m2)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DynamicsError::InvalidParameter {
                    name: name.to_owned(),
                    value,
                    reason: "must be finite and positive",
                });
            }
        }
        if !g.is_finite() {
            return Err(DynamicsError::InvalidParameter {
                name: "g".to_owned(),
                value: g,
                reason: "must be finite",
            });
        }
        Ok(Self { l1, l2, m1, m2, g })
    }

    /// The paper's parameters, Eq. (30): `l1 = l2 = 1 m`, `m1 = 0.8 kg`,
    /// `m2 = 2.3 kg`, `g = 9.8 m/s²`.
    pub fn paper() -> Self {
        Self {
            l1: 1.0,
            l2: 1.0,
            m1: 0.8,
            m2: 2.3,
            g: 9.8,
        }
    }

    /// Re-checks the parameters (useful after deserialising).
    pub fn validate(&self) -> Result<(), DynamicsError> {
        Self::new(self.l1, self.l2, self.m1, self.m2, self.g).map(|_| ())
    }
}

fn check_matrix(what: &'static str, m: &DMatrix<f64>) -> Result<(), DynamicsError> {
    if m.nrows() != 2 || m.ncols() != 2 {
        return Err(DynamicsError::DimensionMismatch {
            what,
            expected: 2,
            got: if m.nrows() != 2 { m.nrows() } else { m.ncols() },
        });
    }
    Ok(())
}

impl Model for TwoLinkArm {
    type Workspace = ();
    fn dof(&self) -> usize {
        2
    }
    fn workspace(&self) -> Self::Workspace {}
}

impl Inertia for TwoLinkArm {
    fn inertia_into(
        &self,
        _: &mut (),
        q: &[f64],
        m: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        check_vector("q", q, 2)?;
        check_matrix("M", m)?;
        let Self { l1, l2, m1, m2, .. } = *self;
        let c2 = q[1].cos();
        m[(0, 0)] = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2;
        m[(0, 1)] = m2 * l2 * l2 + m2 * l1 * l2 * c2;
        m[(1, 0)] = m[(0, 1)];
        m[(1, 1)] = m2 * l2 * l2;
        Ok(())
    }
}

impl Coriolis for TwoLinkArm {
    fn coriolis_into(
        &self,
        _: &mut (),
        q: &[f64],
        qd: &[f64],
        v: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        check_vector("q", q, 2)?;
        check_vector("qd", qd, 2)?;
        check_matrix("V", v)?;
        let h = self.m2 * self.l1 * self.l2 * q[1].sin();
        v[(0, 0)] = -h * qd[1];
        v[(0, 1)] = -h * (qd[0] + qd[1]);
        v[(1, 0)] = h * qd[0];
        v[(1, 1)] = 0.0;
        Ok(())
    }
}

impl Gravity for TwoLinkArm {
    fn gravity_into(&self, _: &mut (), q: &[f64], g: &mut [f64]) -> Result<(), DynamicsError> {
        check_vector("q", q, 2)?;
        if g.len() != 2 {
            return Err(DynamicsError::DimensionMismatch {
                what: "G",
                expected: 2,
                got: g.len(),
            });
        }
        let Self {
            l1,
            l2,
            m1,
            m2,
            g: grav,
        } = *self;
        let c12 = (q[0] + q[1]).cos();
        g[0] = (m1 + m2) * l1 * grav * q[0].cos() + m2 * l2 * grav * c12;
        g[1] = m2 * l2 * grav * c12;
        Ok(())
    }
}

impl crate::InertiaDerivative for TwoLinkArm {
    /// `Ṁ11 = −2 m2 l1 l2 sin q2 q̇2`, `Ṁ12 = Ṁ21 = −m2 l1 l2 sin q2 q̇2`,
    /// `Ṁ22 = 0` (differentiated from `M`, not from `V`).
    fn inertia_derivative_into(
        &self,
        _: &mut (),
        q: &[f64],
        qd: &[f64],
        mdot: &mut DMatrix<f64>,
    ) -> Result<(), DynamicsError> {
        check_vector("q", q, 2)?;
        check_vector("qd", qd, 2)?;
        check_matrix("Mdot", mdot)?;
        let d12 = -self.m2 * self.l1 * self.l2 * q[1].sin() * qd[1];
        mdot[(0, 0)] = 2.0 * d12;
        mdot[(0, 1)] = d12;
        mdot[(1, 0)] = d12;
        mdot[(1, 1)] = 0.0;
        Ok(())
    }
}

impl crate::PotentialEnergy for TwoLinkArm {
    /// `U = g (m1 l1 sin q1 + m2 (l1 sin q1 + l2 sin(q1 + q2)))`.
    fn potential_energy_with(&self, _: &mut (), q: &[f64]) -> Result<f64, DynamicsError> {
        check_vector("q", q, 2)?;
        let y1 = self.l1 * q[0].sin();
        let y2 = y1 + self.l2 * (q[0] + q[1]).sin();
        Ok(self.g * (self.m1 * y1 + self.m2 * y2))
    }
}
