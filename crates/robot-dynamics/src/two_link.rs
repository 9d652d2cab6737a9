//! The two-link planar arm of the paper, Eqs. (29)–(30), in closed form
//! (with the errata of `docs/paper-errata.md` corrected).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::dynamics::{self, DenseScratch};
use crate::{Coriolis, DynamicsError, Gravity, Inertia, Model, SINGULAR_PIVOT_RATIO, check_vector};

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

    /// `[M11, M12, M22]` at joint angle `q2` (the one expression of each entry).
    fn inertia_entries(&self, q2: f64) -> [f64; 3] {
        let Self { l1, l2, m1, m2, .. } = *self;
        let c2 = q2.cos();
        [
            (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2,
            m2 * l2 * l2 + m2 * l1 * l2 * c2,
            m2 * l2 * l2,
        ]
    }

    /// `V(q, q̇)` row by row (`V22 = 0`).
    fn coriolis_entries(&self, q2: f64, qd: &[f64]) -> [[f64; 2]; 2] {
        let h = self.m2 * self.l1 * self.l2 * q2.sin();
        [[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]]
    }

    /// `G(q)`.
    fn gravity_entries(&self, q: &[f64]) -> [f64; 2] {
        let Self {
            l1,
            l2,
            m1,
            m2,
            g: grav,
        } = *self;
        let c12 = (q[0] + q[1]).cos();
        [
            (m1 + m2) * l1 * grav * q[0].cos() + m2 * l2 * grav * c12,
            m2 * l2 * grav * c12,
        ]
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
        let [m11, m12, m22] = self.inertia_entries(q[1]);
        m[(0, 0)] = m11;
        m[(0, 1)] = m12;
        m[(1, 0)] = m12;
        m[(1, 1)] = m22;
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
        let e = self.coriolis_entries(q[1], qd);
        for (i, row) in e.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                v[(i, j)] = *x;
            }
        }
        Ok(())
    }

    /// The closed form of the provided dense sum, the same operations in the
    /// same order on stack values (so the same bits), without the dense
    /// buffers; `M` is written to `dense` only with `keep_inertia`.
    fn passivity_terms_into(
        &self,
        ws: &mut (),
        dense: &mut DenseScratch,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
        bias: &[f64],
        keep_inertia: bool,
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        if dense.uses_faer() {
            return dynamics::dense_passivity(self, ws, dense, q, qd, qd_r, qdd_r, bias, out);
        }
        dense.check_dof(2)?;
        crate::check_len("qd_r", qd_r, 2)?;
        crate::check_len("qdd_r", qdd_r, 2)?;
        crate::check_len("bias", bias, 2)?;
        crate::check_len("f_star", out, 2)?;
        check_vector("q", q, 2)?;
        check_vector("qd", qd, 2)?;
        let [m11, m12, m22] = self.inertia_entries(q[1]);
        let v = self.coriolis_entries(q[1], qd);
        let g = self.gravity_entries(q);
        let m = [[m11, m12], [m12, m22]];
        if keep_inertia {
            let buf = dense.inertia_mut();
            for (i, row) in m.iter().enumerate() {
                for (j, x) in row.iter().enumerate() {
                    buf[(i, j)] = *x;
                }
            }
        }
        for i in 0..2 {
            let mut acc = g[i] + bias[i];
            for j in 0..2 {
                acc += m[i][j] * qdd_r[j] + v[i][j] * qd_r[j];
            }
            out[i] = acc;
        }
        Ok(())
    }

    /// `q̈` by the provided dense path's operations written out for `2 × 2`
    /// (the same bits): the right-hand side
    /// `(((τ_i − G_i) − F_i) − τ_d,i) − Σ_j V_ij q̇_j`, then nalgebra's
    /// Cholesky factorisation and its two triangular solves, with the same
    /// singularity test ([`SINGULAR_PIVOT_RATIO`]). With the faer backend
    /// (`DynamicsWorkspace::with_backend`) it is the provided dense path.
    fn forward_dynamics_terms_into(
        &self,
        ws: &mut (),
        dense: &mut DenseScratch,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        friction: &[f64],
        tau_d: Option<&[f64]>,
        qdd: &mut [f64],
    ) -> Result<(), DynamicsError> {
        if dense.uses_faer() {
            return dynamics::dense_forward(self, ws, dense, q, qd, tau, friction, tau_d, qdd);
        }
        dense.check_dof(2)?;
        check_vector("tau", tau, 2)?;
        crate::check_len("F", friction, 2)?;
        if let Some(d) = tau_d {
            check_vector("tau_d", d, 2)?;
        }
        crate::check_len("qdd", qdd, 2)?;
        check_vector("q", q, 2)?;
        check_vector("qd", qd, 2)?;
        let [m11, m12, m22] = self.inertia_entries(q[1]);
        let v = self.coriolis_entries(q[1], qd);
        let g = self.gravity_entries(q);
        let mut r = [0.0; 2];
        for i in 0..2 {
            let mut ri = tau[i] - g[i] - friction[i];
            if let Some(d) = tau_d {
                ri -= d[i];
            }
            for j in 0..2 {
                ri -= v[i][j] * qd[j];
            }
            r[i] = ri;
        }
        let [x0, x1] = cholesky_solve_2x2(m11, m12, m22, r)?;
        qdd[0] = x0;
        qdd[1] = x1;
        Ok(())
    }
}

/// `M x = r` for the symmetric `M = [m11 m12; m12 m22]` by the operations of
/// `nalgebra::Cholesky::new` and `solve_mut` at `n = 2`, in their order:
/// `L11 = √M11`, `L21 = M21 / L11`, `L22 = √(M22 − L21 L21)` (a diagonal
/// that is zero, negative or NaN fails, as there); then `y1 = r1 / L11`,
/// `y2 = (r2 − y1 L21) / L22`, `x2 = y2 / L22`, `x1 = (y1 − (0 + L21 x2)) / L11`
/// (nalgebra's dot product starts from zero). Singular, as in
/// `DenseScratch::cholesky_solve_into`, when a pivot `L_jj²` is NaN or below
/// [`SINGULAR_PIVOT_RATIO`] times the largest diagonal entry of `M`.
fn cholesky_solve_2x2(
    m11: f64,
    m12: f64,
    m22: f64,
    r: [f64; 2],
) -> Result<[f64; 2], DynamicsError> {
    // `Cholesky::new` refuses a diagonal that is zero or has no square root
    // (negative, NaN).
    let sqrt_pivot = |d: f64| (d > 0.0).then(|| d.sqrt());
    let scale = [m11, m22].into_iter().fold(0.0_f64, f64::max);
    let l11 = sqrt_pivot(m11).ok_or(DynamicsError::SingularInertia)?;
    let l21 = m12 / l11;
    let l22 = sqrt_pivot(m22 - l21 * l21).ok_or(DynamicsError::SingularInertia)?;
    let singular = !(scale.is_finite() && scale > 0.0)
        || [l11, l22].into_iter().any(|l| {
            let pivot = l * l;
            pivot.is_nan() || pivot < SINGULAR_PIVOT_RATIO * scale
        });
    if singular {
        return Err(DynamicsError::SingularInertia);
    }
    let y0 = r[0] / l11;
    let y1 = (r[1] - y0 * l21) / l22;
    // nalgebra: `(y2 − dot) / L22` with the empty dot product `0`, and
    // `y − 0 = y` for every `y`.
    let x1 = y1 / l22;
    let dot = 0.0 + l21 * x1;
    let x0 = (y0 - dot) / l11;
    Ok([x0, x1])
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
        g.copy_from_slice(&self.gravity_entries(q));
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

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::DynamicsWorkspace;

    /// A result as bits.
    type Bits = Result<Vec<u64>, DynamicsError>;

    /// Bits of a result, so that `-0.0` and `0.0` differ and NaN equals NaN.
    fn bits(r: Result<(), DynamicsError>, x: &[f64]) -> Bits {
        r.map(|()| x.iter().map(|v| v.to_bits()).collect())
    }

    /// The closed-form forward dynamics against the provided dense path
    /// (dense `M`, `V`, `G`, nalgebra's Cholesky), bit for bit.
    fn forward_both(
        arm: &TwoLinkArm,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        f: &[f64],
        tau_d: Option<&[f64]>,
    ) -> (Bits, Bits) {
        let mut ws = DynamicsWorkspace::new(arm);
        let (mut a, mut b) = ([7.0; 2], [7.0; 2]);
        let closed =
            arm.forward_dynamics_terms_into(&mut (), &mut ws.dense, q, qd, tau, f, tau_d, &mut a);
        let dense =
            dynamics::dense_forward(arm, &mut (), &mut ws.dense, q, qd, tau, f, tau_d, &mut b);
        (bits(closed, &a), bits(dense, &b))
    }

    fn passivity_both(
        arm: &TwoLinkArm,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
        bias: &[f64],
    ) -> (Bits, Bits, Vec<u64>) {
        let mut ws = DynamicsWorkspace::new(arm);
        let (mut a, mut b) = ([7.0; 2], [7.0; 2]);
        let closed = arm.passivity_terms_into(
            &mut (),
            &mut ws.dense,
            q,
            qd,
            qd_r,
            qdd_r,
            bias,
            true,
            &mut a,
        );
        let kept: Vec<u64> = ws.dense.inertia_mut().iter().map(|v| v.to_bits()).collect();
        let dense = dynamics::dense_passivity(
            arm,
            &mut (),
            &mut ws.dense,
            q,
            qd,
            qd_r,
            qdd_r,
            bias,
            &mut b,
        );
        let m: Vec<u64> = ws.dense.inertia_mut().iter().map(|v| v.to_bits()).collect();
        assert_eq!(kept, m, "keep_inertia leaves the dense path's M");
        (bits(closed, &a), bits(dense, &b), m)
    }

    fn arm() -> impl Strategy<Value = TwoLinkArm> {
        (0.05..3.0, 0.05..3.0, 1e-3..20.0, 1e-3..20.0, -20.0..20.0)
            .prop_map(|(l1, l2, m1, m2, g)| TwoLinkArm { l1, l2, m1, m2, g })
    }

    proptest! {
        #[test]
        fn closed_form_forward_dynamics_is_the_dense_path_bit_for_bit(
            arm in arm(),
            q in prop::array::uniform2(-10.0..10.0f64),
            qd in prop::array::uniform2(-50.0..50.0f64),
            tau in prop::array::uniform2(-2e3..2e3f64),
            f in prop::array::uniform2(-5.0..5.0f64),
            d in prop::option::of(prop::array::uniform2(-5.0..5.0f64)),
        ) {
            let (closed, dense) = forward_both(&arm, &q, &qd, &tau, &f, d.as_ref().map(|d| &d[..]));
            prop_assert!(dense.is_ok());
            prop_assert_eq!(closed, dense);
        }

        #[test]
        fn closed_form_passivity_is_the_dense_path_bit_for_bit(
            arm in arm(),
            q in prop::array::uniform2(-10.0..10.0f64),
            qd in prop::array::uniform2(-50.0..50.0f64),
            qd_r in prop::array::uniform2(-50.0..50.0f64),
            qdd_r in prop::array::uniform2(-500.0..500.0f64),
            bias in prop::array::uniform2(-5.0..5.0f64),
        ) {
            let (closed, dense, _) = passivity_both(&arm, &q, &qd, &qd_r, &qdd_r, &bias);
            prop_assert!(dense.is_ok());
            prop_assert_eq!(closed, dense);
        }
    }

    #[test]
    fn closed_forms_agree_on_edge_values_and_errors() {
        let paper = TwoLinkArm::paper();
        let z = [0.0, 0.0];
        let nz = [-0.0, -0.0];
        // Signed zeros, overflow to infinity and NaN results must match too.
        for (arm, q, qd, tau) in [
            (paper, z, z, z),
            (paper, nz, nz, nz),
            (paper, [0.3, -0.0], [-0.0, 0.0], [-0.0, -0.0]),
            (paper, [1.0, 2.0], [1e154, -1e154], [1.0, -1.0]),
            (paper, [1.0, 2.0], [1e300, 1e300], [1.0, -1.0]),
            // Nearly singular `M`: `m1` negligible and `q2 = 0`.
            (TwoLinkArm { m1: 1e-16, ..paper }, z, z, [1.0, 1.0]),
            (
                TwoLinkArm { m1: 1e-16, ..paper },
                [0.0, 1e-3],
                z,
                [1.0, 1.0],
            ),
        ] {
            let (closed, dense) = forward_both(&arm, &q, &qd, &tau, &z, None);
            assert_eq!(
                closed, dense,
                "forward at q = {q:?}, q̇ = {qd:?}, arm {arm:?}"
            );
            let (closed, dense, _) = passivity_both(&arm, &q, &qd, &qd, &tau, &z);
            assert_eq!(closed, dense, "passivity at q = {q:?}, q̇ = {qd:?}");
        }
        let singular = forward_both(
            &TwoLinkArm { m1: 1e-16, ..paper },
            &z,
            &z,
            &[1.0, 1.0],
            &z,
            None,
        );
        assert_eq!(singular.0, Err(DynamicsError::SingularInertia));
        // Bad input: the same typed error as the dense path, field by field.
        let nan = [f64::NAN, 0.0];
        for (q, qd, tau, f, qdd_len) in [
            (&nan[..], &z[..], &z[..], &z[..], 2),
            (&z[..], &nan[..], &z[..], &z[..], 2),
            (&z[..], &z[..], &nan[..], &z[..], 2),
            (&z[..1], &z[..], &z[..], &z[..], 2),
            (&z[..], &z[..], &z[..], &z[..1], 2),
            (&z[..], &z[..], &z[..], &z[..], 1),
        ] {
            let mut ws = DynamicsWorkspace::new(&paper);
            let (mut a, mut b) = (vec![0.0; qdd_len], vec![0.0; qdd_len]);
            let closed = paper.forward_dynamics_terms_into(
                &mut (),
                &mut ws.dense,
                q,
                qd,
                tau,
                f,
                None,
                &mut a,
            );
            let dense = dynamics::dense_forward(
                &paper,
                &mut (),
                &mut ws.dense,
                q,
                qd,
                tau,
                f,
                None,
                &mut b,
            );
            assert!(closed.is_err());
            assert_eq!(format!("{closed:?}"), format!("{dense:?}")); // NaN fields
            let closed = paper.passivity_terms_into(
                &mut (),
                &mut ws.dense,
                q,
                qd,
                tau,
                tau,
                f,
                false,
                &mut a,
            );
            let dense = dynamics::dense_passivity(
                &paper,
                &mut (),
                &mut ws.dense,
                q,
                qd,
                tau,
                tau,
                f,
                &mut b,
            );
            assert_eq!(format!("{closed:?}"), format!("{dense:?}")); // NaN fields
        }
    }

    /// `cholesky_solve_2x2` against `nalgebra::Cholesky` itself, including a
    /// right-hand side whose signed zeros only the exact operation order
    /// keeps (`y₂` underflows to `−0`, so `x₁ = (y₁ − (0 + L21 x₂)) / L11`
    /// gives `−0` where `y₁ − L21 x₂` would give `+0`).
    #[test]
    fn two_by_two_solve_is_nalgebras_cholesky_bit_for_bit() {
        let cases = [
            ([1.0, 0.5, 16.25], [-0.0, -5e-324]),
            ([4.0, -1.0, 3.0], [1.0, 2.0]),
            ([2.0, 1.999_999, 2.0], [1e-3, -7.0]),
            ([1e-300, 1e-301, 1e-300], [1.0, 1.0]),
            ([3.7, 0.0, 0.1], [-0.0, 0.0]),
        ];
        for ([m11, m12, m22], r) in cases {
            let m = nalgebra::DMatrix::from_row_slice(2, 2, &[m11, m12, m12, m22]);
            let chol = nalgebra::Cholesky::new(m).expect("positive definite");
            let mut x = nalgebra::DVector::from_column_slice(&r);
            chol.solve_mut(&mut x);
            let ours = cholesky_solve_2x2(m11, m12, m22, r).unwrap();
            assert_eq!(
                [ours[0].to_bits(), ours[1].to_bits()],
                [x[0].to_bits(), x[1].to_bits()],
                "M = [{m11} {m12}; {m12} {m22}], r = {r:?}: {ours:?} against {x:?}"
            );
        }
        // Not positive definite: refused, as `Cholesky::new` refuses it.
        for [m11, m12, m22] in [
            [0.0, 0.0, 1.0],
            [-1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [f64::NAN, 0.0, 1.0],
        ] {
            assert_eq!(
                cholesky_solve_2x2(m11, m12, m22, [1.0, 1.0]),
                Err(DynamicsError::SingularInertia)
            );
        }
    }
}
