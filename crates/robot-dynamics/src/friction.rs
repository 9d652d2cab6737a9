//! Joint friction models `F(q̇)`: Coulomb `c·sgn(q̇)` (Eq. (31)), viscous
//! `b·q̇`, a smooth Coulomb `c·tanh(q̇/ε)` for stiff-free integration, and sums
//! of these.
//!
//! Every model is validated at construction and when deserialised
//! (`#[serde(try_from = ...)]` with `deny_unknown_fields`), and evaluation
//! checks the length and finiteness of `q̇`.

use serde::{Deserialize, Serialize};

use crate::{DynamicsError, Friction, check_len, check_vector};

fn check_coefficients(name: &str, c: &[f64]) -> Result<(), DynamicsError> {
    if c.is_empty() {
        return Err(DynamicsError::InvalidParameter {
            name: name.to_owned(),
            value: f64::NAN,
            reason: "needs one coefficient per joint (at least one)",
        });
    }
    for (i, &value) in c.iter().enumerate() {
        if !(value.is_finite() && value >= 0.0) {
            return Err(DynamicsError::InvalidParameter {
                name: format!("{name}[{i}]"),
                value,
                reason: "must be finite and non-negative",
            });
        }
    }
    Ok(())
}

/// No friction: `F(q̇) = 0` for any number of joints.
///
/// ```
/// use robot_dynamics::{Friction, NoFriction};
/// assert_eq!(NoFriction.friction(&[1.0, -2.0]).unwrap(), vec![0.0, 0.0]);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoFriction;

impl Friction for NoFriction {
    fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        check_vector("qd", qd, qd.len())?;
        check_len("F", f, qd.len())?;
        f.fill(0.0);
        Ok(())
    }
    fn add_friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        check_vector("qd", qd, qd.len())?;
        check_len("F", f, qd.len())
    }
}

/// `c · sgn(v)` with `sgn(0) = 0`.
/// Checks `qd` against the coefficients and `f` against `qd`, then writes
/// (`add == false`) or adds (`add == true`) `term(c_i, q̇_i)` joint by joint:
/// the shared body of every per-joint friction model.
fn per_joint(
    coeffs: &[f64],
    qd: &[f64],
    f: &mut [f64],
    add: bool,
    term: impl Fn(f64, f64) -> f64,
) -> Result<(), DynamicsError> {
    check_vector("qd", qd, coeffs.len())?;
    check_len("F", f, qd.len())?;
    for ((fi, &v), &c) in f.iter_mut().zip(qd).zip(coeffs) {
        let t = term(c, v);
        if add {
            *fi += t;
        } else {
            *fi = t;
        }
    }
    Ok(())
}

fn coulomb(c: f64, v: f64) -> f64 {
    if v > 0.0 {
        c
    } else if v < 0.0 {
        -c
    } else {
        0.0
    }
}

/// Coulomb friction `F_i = c_i · sgn(q̇_i)` with `sgn(0) = 0`, as in Eq. (31).
///
/// ```
/// use robot_dynamics::{CoulombFriction, Friction};
/// let f = CoulombFriction::paper();
/// assert_eq!(f.friction(&[0.5, 0.0]).unwrap(), vec![0.02, 0.0]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CoulombSpec", into = "CoulombSpec")]
pub struct CoulombFriction {
    c: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CoulombSpec {
    c: Vec<f64>,
}

impl TryFrom<CoulombSpec> for CoulombFriction {
    type Error = DynamicsError;
    fn try_from(s: CoulombSpec) -> Result<Self, DynamicsError> {
        Self::new(s.c)
    }
}
impl From<CoulombFriction> for CoulombSpec {
    fn from(f: CoulombFriction) -> Self {
        Self { c: f.c }
    }
}

impl CoulombFriction {
    /// One non-negative coefficient `c_i` (N·m) per joint.
    pub fn new(c: Vec<f64>) -> Result<Self, DynamicsError> {
        check_coefficients("c", &c)?;
        Ok(Self { c })
    }
    /// The same coefficient on each of `n` joints.
    pub fn uniform(n: usize, c: f64) -> Result<Self, DynamicsError> {
        Self::new(vec![c; n])
    }
    /// The paper's friction, Eq. (31): `F(q̇) = 0.02 sgn(q̇)` on two joints.
    pub fn paper() -> Self {
        Self { c: vec![0.02; 2] }
    }
    /// The coefficients.
    pub fn coefficients(&self) -> &[f64] {
        &self.c
    }
}

impl Friction for CoulombFriction {
    fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        per_joint(&self.c, qd, f, false, coulomb)
    }
    fn add_friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        per_joint(&self.c, qd, f, true, coulomb)
    }
}

/// Viscous friction `F_i = b_i · q̇_i`.
///
/// ```
/// use robot_dynamics::{Friction, ViscousFriction};
/// let f = ViscousFriction::new(vec![0.5, 2.0]).unwrap();
/// assert_eq!(f.friction(&[2.0, -1.0]).unwrap(), vec![1.0, -2.0]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ViscousSpec", into = "ViscousSpec")]
pub struct ViscousFriction {
    b: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ViscousSpec {
    b: Vec<f64>,
}

impl TryFrom<ViscousSpec> for ViscousFriction {
    type Error = DynamicsError;
    fn try_from(s: ViscousSpec) -> Result<Self, DynamicsError> {
        Self::new(s.b)
    }
}
impl From<ViscousFriction> for ViscousSpec {
    fn from(f: ViscousFriction) -> Self {
        Self { b: f.b }
    }
}

impl ViscousFriction {
    /// One non-negative coefficient `b_i` (N·m·s/rad) per joint.
    pub fn new(b: Vec<f64>) -> Result<Self, DynamicsError> {
        check_coefficients("b", &b)?;
        Ok(Self { b })
    }
    /// The coefficients.
    pub fn coefficients(&self) -> &[f64] {
        &self.b
    }
}

impl Friction for ViscousFriction {
    fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        per_joint(&self.b, qd, f, false, |b, v| b * v)
    }
    fn add_friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        per_joint(&self.b, qd, f, true, |b, v| b * v)
    }
}

/// Smooth Coulomb friction `F_i = c_i · tanh(q̇_i / ε)`: tends to
/// `c_i sgn(q̇_i)` as `ε → 0` but is Lipschitz, so that an explicit integrator
/// does not chatter at `q̇ = 0`.
///
/// ```
/// use robot_dynamics::{Friction, SmoothCoulomb};
/// let f = SmoothCoulomb::new(vec![0.02, 0.02], 1e-3).unwrap();
/// let v = f.friction(&[1.0, 0.0]).unwrap();
/// assert!((v[0] - 0.02).abs() < 1e-12 && v[1] == 0.0);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SmoothSpec", into = "SmoothSpec")]
pub struct SmoothCoulomb {
    c: Vec<f64>,
    epsilon: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SmoothSpec {
    c: Vec<f64>,
    epsilon: f64,
}

impl TryFrom<SmoothSpec> for SmoothCoulomb {
    type Error = DynamicsError;
    fn try_from(s: SmoothSpec) -> Result<Self, DynamicsError> {
        Self::new(s.c, s.epsilon)
    }
}
impl From<SmoothCoulomb> for SmoothSpec {
    fn from(f: SmoothCoulomb) -> Self {
        Self {
            c: f.c,
            epsilon: f.epsilon,
        }
    }
}

impl SmoothCoulomb {
    /// One non-negative coefficient `c_i` per joint and a smoothing velocity
    /// `ε > 0` (rad/s).
    pub fn new(c: Vec<f64>, epsilon: f64) -> Result<Self, DynamicsError> {
        check_coefficients("c", &c)?;
        if !(epsilon.is_finite() && epsilon > 0.0) {
            return Err(DynamicsError::InvalidParameter {
                name: "epsilon".to_owned(),
                value: epsilon,
                reason: "must be finite and positive",
            });
        }
        Ok(Self { c, epsilon })
    }
    /// The coefficients.
    pub fn coefficients(&self) -> &[f64] {
        &self.c
    }
    /// The smoothing velocity `ε`.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }
}

impl Friction for SmoothCoulomb {
    fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        per_joint(&self.c, qd, f, false, |c, v| c * (v / self.epsilon).tanh())
    }
    fn add_friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        per_joint(&self.c, qd, f, true, |c, v| c * (v / self.epsilon).tanh())
    }
}

/// The sum `F = F_a + F_b` of two friction models (nest for more).
///
/// ```
/// use robot_dynamics::{CoulombFriction, Friction, FrictionSum, ViscousFriction};
/// let f = FrictionSum(CoulombFriction::paper(), ViscousFriction::new(vec![1.0, 1.0]).unwrap());
/// assert_eq!(f.friction(&[1.0, -1.0]).unwrap(), vec![1.02, -1.02]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrictionSum<A, B>(pub A, pub B);

impl<A: Friction, B: Friction> Friction for FrictionSum<A, B> {
    fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        self.0.friction_into(qd, f)?;
        self.1.add_friction_into(qd, f)
    }
    fn add_friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        self.0.add_friction_into(qd, f)?;
        self.1.add_friction_into(qd, f)
    }
}

/// A friction model given in configuration files: one of the models above or
/// a sum of several.
///
/// ```
/// use robot_dynamics::{Friction, FrictionModel};
/// let f: FrictionModel = serde_json::from_str(
///     r#"{"sum": [{"coulomb": {"c": [0.02, 0.02]}}, {"viscous": {"b": [0.1, 0.1]}}]}"#,
/// ).unwrap();
/// let v = f.friction(&[1.0, 0.0]).unwrap();
/// assert!((v[0] - 0.12).abs() < 1e-15 && v[1] == 0.0);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FrictionModel {
    /// `F = 0`.
    None,
    /// [`CoulombFriction`].
    Coulomb(CoulombFriction),
    /// [`ViscousFriction`].
    Viscous(ViscousFriction),
    /// [`SmoothCoulomb`].
    SmoothCoulomb(SmoothCoulomb),
    /// The sum of the listed models.
    Sum(Vec<FrictionModel>),
}

impl Friction for FrictionModel {
    fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        check_len("F", f, qd.len())?;
        f.fill(0.0);
        self.add_friction_into(qd, f)
    }
    fn add_friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        match self {
            Self::None => NoFriction.add_friction_into(qd, f),
            Self::Coulomb(m) => m.add_friction_into(qd, f),
            Self::Viscous(m) => m.add_friction_into(qd, f),
            Self::SmoothCoulomb(m) => m.add_friction_into(qd, f),
            Self::Sum(terms) => {
                NoFriction.add_friction_into(qd, f)?;
                for t in terms {
                    t.add_friction_into(qd, f)?;
                }
                Ok(())
            }
        }
    }
}

impl<F: Friction + ?Sized> Friction for &F {
    fn friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        (**self).friction_into(qd, f)
    }
    fn add_friction_into(&self, qd: &[f64], f: &mut [f64]) -> Result<(), DynamicsError> {
        (**self).add_friction_into(qd, f)
    }
}
