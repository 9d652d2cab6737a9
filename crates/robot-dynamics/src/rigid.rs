//! Rigid placements and rigid-body inertias: the arithmetic of merging links
//! (fixed URDF joints, [`crate::SerialChain::with_point_mass`]).
// Without `urdf`, only the chain's point-mass merge uses this module.
#![cfg_attr(not(feature = "urdf"), allow(dead_code))]

use nalgebra::Matrix3;

use crate::chain::rpy_matrix;

pub(crate) type V3 = [f64; 3];
pub(crate) type M3 = [[f64; 3]; 3];

const IDENTITY: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn mat_mul(a: &M3, b: &M3) -> M3 {
    std::array::from_fn(|r| {
        std::array::from_fn(|c| a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c])
    })
}

fn mat_vec(a: &M3, v: &V3) -> V3 {
    std::array::from_fn(|r| a[r][0] * v[0] + a[r][1] * v[1] + a[r][2] * v[2])
}

/// `R I Rᵀ`.
fn rotate_tensor(rot: &M3, i: &M3) -> M3 {
    let ri = mat_mul(rot, i);
    std::array::from_fn(|r| {
        std::array::from_fn(|c| ri[r][0] * rot[c][0] + ri[r][1] * rot[c][1] + ri[r][2] * rot[c][2])
    })
}

pub(crate) fn norm(v: &V3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// A rigid placement of a child frame in a parent frame:
/// `x_parent = rot · x_child + pos`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Pose {
    pub(crate) rot: M3,
    pub(crate) pos: V3,
}

impl Pose {
    pub(crate) const IDENTITY: Self = Self {
        rot: IDENTITY,
        pos: [0.0; 3],
    };

    /// A URDF `<origin xyz rpy>` (`rot = Rz(yaw) Ry(pitch) Rx(roll)`).
    pub(crate) fn from_xyz_rpy(xyz: V3, rpy: V3) -> Self {
        Self {
            rot: rpy_matrix(rpy),
            pos: xyz,
        }
    }

    /// Rotation by `angle` about the unit `axis` (Rodrigues).
    pub(crate) fn rotation(axis: &V3, angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        let k = axis;
        let skew = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
        let rot = std::array::from_fn(|r| {
            std::array::from_fn(|col| {
                let id = if r == col { 1.0 } else { 0.0 };
                id + s * skew[r][col] + (1.0 - c) * (k[r] * k[col] - id)
            })
        });
        Self { rot, pos: [0.0; 3] }
    }

    /// Translation by `d`.
    pub(crate) fn translation(d: V3) -> Self {
        Self {
            rot: IDENTITY,
            pos: d,
        }
    }

    /// `self ∘ child`: the placement of `child`'s frame in `self`'s parent.
    pub(crate) fn then(&self, child: &Self) -> Self {
        let p = mat_vec(&self.rot, &child.pos);
        Self {
            rot: mat_mul(&self.rot, &child.rot),
            pos: [p[0] + self.pos[0], p[1] + self.pos[1], p[2] + self.pos[2]],
        }
    }

    pub(crate) fn apply(&self, v: &V3) -> V3 {
        let p = mat_vec(&self.rot, v);
        [p[0] + self.pos[0], p[1] + self.pos[1], p[2] + self.pos[2]]
    }

    /// Roll, pitch, yaw with `rot = Rz(yaw) Ry(pitch) Rx(roll)`, pitch in
    /// `[−π/2, π/2]`. Roll is computed from the rows that stay well
    /// conditioned at `pitch = ±π/2` (after yaw), so the angles reproduce
    /// `rot` to round-off everywhere, gimbal lock included.
    pub(crate) fn rpy(&self) -> V3 {
        let r = &self.rot;
        let yaw = r[1][0].atan2(r[0][0]);
        let pitch = (-r[2][0]).atan2(r[0][0].hypot(r[1][0]));
        let (s, c) = yaw.sin_cos();
        let roll = (s * r[0][2] - c * r[1][2]).atan2(c * r[1][1] - s * r[0][1]);
        [roll, pitch, yaw]
    }
}

/// Mass, centre of mass and inertia about the centre of mass of a rigid body,
/// in some body frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Body {
    pub(crate) mass: f64,
    pub(crate) com: V3,
    pub(crate) inertia: M3,
}

/// `|d|² 1 − d dᵀ`: the parallel-axis term per unit mass.
fn parallel_axis(d: &V3) -> M3 {
    let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    std::array::from_fn(|r| std::array::from_fn(|c| if r == c { dd } else { 0.0 } - d[r] * d[c]))
}

impl Body {
    fn is_empty(&self) -> bool {
        self.mass == 0.0 && self.inertia.iter().flatten().all(|&v| v == 0.0)
    }

    /// The same body seen from a frame in which this body's frame sits at
    /// `pose`: `com ← pose · com`, `I ← R I Rᵀ`.
    pub(crate) fn placed(&self, pose: &Pose) -> Self {
        Self {
            mass: self.mass,
            com: pose.apply(&self.com),
            inertia: rotate_tensor(&pose.rot, &self.inertia),
        }
    }

    /// Merges `other` (given in the same frame) into `self`: the composite
    /// rigid body with mass `m = m₁ + m₂`, centre of mass
    /// `c = (m₁ c₁ + m₂ c₂)/m` and, by the parallel-axis theorem,
    /// `I = Σ_k I_k + m_k (|d_k|² 1 − d_k d_kᵀ)` with `d_k = c_k − c`.
    /// Massless bodies add their rotational inertia only; merging into an
    /// empty body copies the other exactly.
    pub(crate) fn merge(&mut self, other: &Self) {
        if other.is_empty() {
            return;
        }
        if self.is_empty() {
            *self = *other;
            return;
        }
        let m = self.mass + other.mass;
        let (c, pa1, pa2) = if m > 0.0 {
            let c: V3 =
                std::array::from_fn(|a| (self.mass * self.com[a] + other.mass * other.com[a]) / m);
            let d1: V3 = std::array::from_fn(|a| self.com[a] - c[a]);
            let d2: V3 = std::array::from_fn(|a| other.com[a] - c[a]);
            (c, parallel_axis(&d1), parallel_axis(&d2))
        } else {
            (self.com, [[0.0; 3]; 3], [[0.0; 3]; 3])
        };
        self.inertia = std::array::from_fn(|r| {
            std::array::from_fn(|col| {
                self.inertia[r][col]
                    + other.inertia[r][col]
                    + self.mass * pa1[r][col]
                    + other.mass * pa2[r][col]
            })
        });
        self.mass = m;
        self.com = c;
    }
}

/// The nearest physically consistent inertia tensor about the centre of mass.
///
/// A tensor `I` is physical exactly when its second-moment matrix
/// `Σ = ½ tr(I) 1 − I` (`Σ = ∫ r rᵀ dm` for a real body) is positive
/// semi-definite: its eigenvalues `σ_i = ½(λ_j + λ_k − λ_i)` are the
/// triangle-inequality margins of the principal moments `λ`, and
/// `λ_i = σ_j + σ_k ≥ 0` follows. The projection clips the negative
/// eigenvalues of `Σ` to zero (the nearest positive semi-definite `Σ` in the
/// Frobenius norm) and maps back by `I = tr(Σ) 1 − Σ`, which clips negative
/// principal moments and restores the triangle inequality in one step; a
/// physical tensor is returned unchanged (up to round-off of the eigen
/// decomposition). Returns the projected tensor and the Frobenius norm of the
/// change.
pub(crate) fn project_inertia(i: &M3) -> (M3, f64) {
    let sym = Matrix3::from_fn(|r, c| 0.5 * (i[r][c] + i[c][r]));
    let half_trace = 0.5 * sym.trace();
    let sigma = Matrix3::identity() * half_trace - sym;
    let eig = sigma.symmetric_eigen();
    let clipped = eig.eigenvalues.map(|v| v.max(0.0));
    let sigma_p =
        eig.eigenvectors * Matrix3::from_diagonal(&clipped) * eig.eigenvectors.transpose();
    let i_p = Matrix3::identity() * sigma_p.trace() - sigma_p;
    let i_p = 0.5 * (i_p + i_p.transpose());
    let out: M3 = std::array::from_fn(|r| std::array::from_fn(|c| i_p[(r, c)]));
    let change = (0..3)
        .flat_map(|r| (0..3).map(move |c| (r, c)))
        .map(|(r, c)| (out[r][c] - i[r][c]).powi(2))
        .sum::<f64>()
        .sqrt();
    (out, change)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_round_trip_including_gimbal_lock() {
        for rpy in [
            [0.1, 0.2, 0.3],
            [-2.0, 1.2, 3.0],
            [0.4, std::f64::consts::FRAC_PI_2, -0.7],
            [0.4, -std::f64::consts::FRAC_PI_2, 2.5],
            [0.3, std::f64::consts::FRAC_PI_2 - 1e-9, 0.2],
        ] {
            let p = Pose::from_xyz_rpy([0.0; 3], rpy);
            let back = Pose::from_xyz_rpy([0.0; 3], p.rpy());
            for r in 0..3 {
                for c in 0..3 {
                    assert!((p.rot[r][c] - back.rot[r][c]).abs() < 1e-15, "{rpy:?}");
                }
            }
        }
    }

    #[test]
    fn projection_fixes_non_physical_and_keeps_physical() {
        let good = [[0.02, 0.001, 0.0], [0.001, 0.03, 0.0], [0.0, 0.0, 0.04]];
        let (p, change) = project_inertia(&good);
        assert!(change < 1e-15, "{change}");
        assert!((p[0][1] - 0.001).abs() < 1e-16);
        // Triangle inequality violated: 0.01 + 0.01 < 0.05.
        let bad = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.05]];
        let (p, change) = project_inertia(&bad);
        assert!(change > 1e-3);
        assert!(p[0][0] + p[1][1] >= p[2][2] - 1e-15, "{p:?}");
        // Negative principal moment.
        let bad = [[-0.01, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]];
        let (p, _) = project_inertia(&bad);
        assert!(
            p[0][0] >= -1e-15 && p[1][1] + p[0][0] >= p[2][2] - 1e-15,
            "{p:?}"
        );
    }
}
