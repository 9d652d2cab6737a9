//! Recursive rigid-body algorithms over a serial chain (Featherstone;
//! Pinocchio's `rnea`, `crba`, `aba`, `computeCoriolisMatrix`,
//! `passivityRNEA`), all in base-frame Plücker coordinates: joint `i`'s
//! motion axis `s_i` and body `i`'s spatial inertia `Y_i` (both in the base
//! frame) are loaded into a [`Bodies`] by the caller; then
//!
//! * velocities `v_i = v_{i−1} + s_i q̇_i`, axis rates `ṡ_i = v_{i−1} × s_i`;
//! * [`passivity`]: `f_i = Y_i a_r,i + B(Y_i, v_i) v_r,i` with
//!   `a_r,i = a_r,i−1 + s_i q̈_r,i + ṡ_i q̇_r,i` (`a_r,−1 = −g`) and
//!   `B(Y, v) x = ½ (v ×* Y x − Y (v × x) + x ×* Y v)`; `τ_i = s_i · Σ_{j≥i} f_j`,
//!   `O(n)`. At `q̇_r = q̇` it is the RNEA `f_i = Y_i a_i + v_i ×* Y_i v_i`;
//! * [`crba`]: `M_jk = s_j · Yc_k s_k` (`j ≤ k`, `Yc_k = Σ_{i≥k} Y_i`), `O(n²)`;
//! * [`coriolis`]: `V = Σ_i J_iᵀ (Y_i J̇_i + B(Y_i, v_i) J_i)`, i.e.
//!   `V_jk = s_j · (Yc_m ṡ_k + Bc_m s_k)` with `m = max(j, k)` and
//!   `Bc_m = Σ_{i≥m} B(Y_i, v_i)`, `O(n²)`: exactly the Christoffel matrix
//!   (`B + Bᵀ` is the rate of change of `Y`, so `Ṁ − 2V` is skew, and
//!   `B(Y, v) v = v ×* Y v`, so `V q̇` is the Coriolis force);
//! * [`aba`]: the articulated-body algorithm, `q̈` in `O(n)`.
//!
//! Inverse dynamics itself ([`rnea_local`]) runs in link-local coordinates
//! instead, as Pinocchio's `rnea`: constant inertias, transformed `v`, `a`, `f`.
//!
//! Nothing here allocates: every buffer is in [`Bodies`] or [`LocalBuffers`],
//! sized once.

use crate::spatial::{
    BodyInertia, Force, M3, M6, Motion, V3, add6_assign, coriolis_body_apply, cross3, m6_apply,
};
use crate::{DynamicsError, SINGULAR_PIVOT_RATIO};

/// Joint `i` and body `i` in the aligned frame of link `i` (whose `z` is the
/// joint axis), for the local-frame [`rnea_local`]: constant, made once when
/// the chain is built.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LocalBody {
    /// Revolute (about `z`) or prismatic (along `z`).
    pub(crate) revolute: bool,
    /// The parent's aligned frame to this joint's frame at `q = 0`.
    pub(crate) rot: M3,
    /// The joint origin in the parent's aligned frame.
    pub(crate) pos: V3,
    /// The body's spatial inertia about this frame's origin, in this frame.
    pub(crate) y: BodyInertia,
}

/// Per-body buffers of [`rnea_local`], sized once.
#[derive(Debug, Clone)]
pub(crate) struct LocalBuffers {
    /// Rotation `E_i` of frame `i` in its parent's coordinates.
    e: Vec<M3>,
    /// Origin `p_i` of frame `i` in its parent's coordinates.
    p: Vec<V3>,
    /// Body forces `f_i`, then their suffix sums, in frame `i`.
    f: Vec<Force>,
}

impl LocalBuffers {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            e: vec![[[0.0; 3]; 3]; n],
            p: vec![[0.0; 3]; n],
            f: vec![Force::default(); n],
        }
    }
}

/// `Eᵀ x`.
#[inline(always)]
fn mtv3(e: &M3, x: &V3) -> V3 {
    std::array::from_fn(|c| e[0][c] * x[0] + e[1][c] * x[1] + e[2][c] * x[2])
}

/// `E x`.
#[inline(always)]
fn mv3e(e: &M3, x: &V3) -> V3 {
    std::array::from_fn(|r| e[r][0] * x[0] + e[r][1] * x[1] + e[r][2] * x[2])
}

/// A parent motion `(ω, v)` in the child frame `(E, p)`:
/// `(Eᵀ ω, Eᵀ (v − p × ω))`.
#[inline(always)]
fn motion_to_child(e: &M3, p: &V3, m: &Motion) -> Motion {
    let v = cross3(p, &m.w);
    Motion {
        w: mtv3(e, &m.w),
        v: mtv3(e, &[m.v[0] - v[0], m.v[1] - v[1], m.v[2] - v[2]]),
    }
}

/// Inverse dynamics `τ = M q̈ + V q̇ + G` (`qdd = None`: `q̈ = 0`) by the
/// recursive Newton–Euler algorithm in link-local coordinates (Pinocchio's
/// `rnea`): the inertias stay constant in their frames, and the velocities,
/// accelerations and forces are carried between frames instead, each
/// joint's transform `E_i = rot_i Rz(q_i)` costing one `sin_cos`. Every
/// joint moves about or along its frame's `z`, so the joint terms are
/// coordinate picks: `v_i = X_i v_{i−1} + e_z q̇_i`,
/// `a_i = X_i a_{i−1} + e_z q̈_i + v_i × e_z q̇_i`, `f_i = Y_i a_i + v_i ×* Y_i v_i`,
/// `τ_i = (Σ_{j≥i} f_j)_z`. The caller checks every argument (lengths,
/// finiteness).
pub(crate) fn rnea_local(
    bodies: &[LocalBody],
    buf: &mut LocalBuffers,
    gravity: &V3,
    q: &[f64],
    qd: &[f64],
    qdd: Option<&[f64]>,
    tau: &mut [f64],
) {
    let n = bodies.len();
    let (q, qd, tau) = (&q[..n], &qd[..n], &mut tau[..n]);
    let qdd = qdd.map(|a| &a[..n]);
    let (es, ps, fs) = (&mut buf.e[..n], &mut buf.p[..n], &mut buf.f[..n]);
    let mut v = Motion::default();
    let mut a = base_acceleration(gravity);
    for i in 0..n {
        let b = &bodies[i];
        let (e, p) = if b.revolute {
            let (sn, cs) = q[i].sin_cos();
            // rot Rz(q): columns (r₀ c + r₁ s, r₁ c − r₀ s, r₂).
            let e = b
                .rot
                .map(|r| [r[0] * cs + r[1] * sn, r[1] * cs - r[0] * sn, r[2]]);
            (e, b.pos)
        } else {
            let z = [b.rot[0][2], b.rot[1][2], b.rot[2][2]];
            (
                b.rot,
                [
                    b.pos[0] + z[0] * q[i],
                    b.pos[1] + z[1] * q[i],
                    b.pos[2] + z[2] * q[i],
                ],
            )
        };
        let mut vi = motion_to_child(&e, &p, &v);
        let mut ai = motion_to_child(&e, &p, &a);
        let (w, u) = (qd[i], qdd.map_or(0.0, |x| x[i]));
        if b.revolute {
            vi.w[2] += w;
            // v_i × (e_z q̇, 0) = (ω × e_z q̇, v × e_z q̇).
            ai.w[0] += vi.w[1] * w;
            ai.w[1] -= vi.w[0] * w;
            ai.w[2] += u;
            ai.v[0] += vi.v[1] * w;
            ai.v[1] -= vi.v[0] * w;
        } else {
            vi.v[2] += w;
            // v_i × (0, e_z q̇) = (0, ω × e_z q̇).
            ai.v[0] += vi.w[1] * w;
            ai.v[1] -= vi.w[0] * w;
            ai.v[2] += u;
        }
        let y = &b.y;
        fs[i] = y.apply(&ai) + vi.cross_force(&y.apply(&vi));
        es[i] = e;
        ps[i] = p;
        v = vi;
        a = ai;
    }
    for i in (0..n).rev() {
        let f = fs[i];
        tau[i] = if bodies[i].revolute { f.n[2] } else { f.f[2] };
        if i > 0 {
            // X_iᵀ f: (E n + p × E f, E f) in the parent frame.
            let (e, p) = (&es[i], &ps[i]);
            let ef = mv3e(e, &f.f);
            let en = mv3e(e, &f.n);
            let pf = cross3(p, &ef);
            let parent = &mut fs[i - 1];
            parent.n = [
                parent.n[0] + (en[0] + pf[0]),
                parent.n[1] + (en[1] + pf[1]),
                parent.n[2] + (en[2] + pf[2]),
            ];
            parent.f = [
                parent.f[0] + ef[0],
                parent.f[1] + ef[1],
                parent.f[2] + ef[2],
            ];
        }
    }
}

/// A chain's joint axes and body inertias in the base frame, and the
/// per-body buffers of the recursions.
#[derive(Debug, Clone)]
pub(crate) struct Bodies {
    /// Joint motion axes `s_i`.
    pub(crate) s: Vec<Motion>,
    /// Body inertias `Y_i` about the base origin.
    pub(crate) y: Vec<BodyInertia>,
    v: Vec<Motion>,
    sdot: Vec<Motion>,
    f: Vec<Force>,
    ia: Vec<M6>,
    pa: Vec<Force>,
    u: Vec<Force>,
    d: Vec<f64>,
    uu: Vec<f64>,
}

impl Bodies {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            s: vec![Motion::default(); n],
            y: vec![BodyInertia::default(); n],
            v: vec![Motion::default(); n],
            sdot: vec![Motion::default(); n],
            f: vec![Force::default(); n],
            ia: vec![[[0.0; 6]; 6]; n],
            pa: vec![Force::default(); n],
            u: vec![Force::default(); n],
            d: vec![0.0; n],
            uu: vec![0.0; n],
        }
    }

    fn dof(&self) -> usize {
        self.s.len()
    }
}

/// The base acceleration `(0, −g)` that stands for gravity.
fn base_acceleration(gravity: &V3) -> Motion {
    Motion {
        w: [0.0; 3],
        v: [-gravity[0], -gravity[1], -gravity[2]],
    }
}

/// Velocities `v_i` and axis rates `ṡ_i = v_{i−1} × s_i` from `q̇`.
fn velocities(b: &mut Bodies, qd: &[f64]) {
    let mut vp = Motion::default();
    for i in 0..b.dof() {
        let s = b.s[i];
        b.sdot[i] = vp.cross(&s);
        vp += s.scale(qd[i]);
        b.v[i] = vp;
    }
}

/// `M q̈_r + V(q, q̇) q̇_r + G` into `tau` (Pinocchio's `passivityRNEA`;
/// `qdd_r = None` for `q̈_r = 0`);
/// with `qd_r` equal to `qd` the RNEA `M q̈ + V q̇ + G` (the same bits: the
/// general body term reduces exactly to the RNEA's there).
pub(crate) fn passivity(
    b: &mut Bodies,
    gravity: &V3,
    qd: &[f64],
    qd_r: &[f64],
    qdd_r: Option<&[f64]>,
    tau: &mut [f64],
) {
    let n = b.dof();
    // Reslicing to `n` lets the compiler drop the bounds checks below.
    let (qd, qd_r, tau) = (&qd[..n], &qd_r[..n], &mut tau[..n]);
    let qdd_r = qdd_r.map(|a| &a[..n]);
    let (axes, inertias, forces) = (&b.s[..n], &b.y[..n], &mut b.f[..n]);
    let mut vp = Motion::default();
    let mut arp = base_acceleration(gravity);
    if qd_r == qd {
        // The RNEA: f_i = Y_i a_i + v_i ×* Y_i v_i.
        for i in 0..n {
            let s = axes[i];
            let sdot = vp.cross(&s);
            let v = vp + s.scale(qd[i]);
            let ar = arp + s.scale(qdd_r.map_or(0.0, |a| a[i])) + sdot.scale(qd[i]);
            let y = &inertias[i];
            forces[i] = y.apply(&ar) + v.cross_force(&y.apply(&v));
            vp = v;
            arp = ar;
        }
    } else {
        let mut vrp = Motion::default();
        for i in 0..n {
            let s = axes[i];
            let sdot = vp.cross(&s);
            let v = vp + s.scale(qd[i]);
            let ar = arp + s.scale(qdd_r.map_or(0.0, |a| a[i])) + sdot.scale(qd_r[i]);
            let vr = vrp + s.scale(qd_r[i]);
            let y = &inertias[i];
            let yv = y.apply(&v);
            forces[i] = y.apply(&ar) + coriolis_body_apply(y, &v, &yv, &vr);
            vp = v;
            vrp = vr;
            arp = ar;
        }
    }
    let mut acc = Force::default();
    for i in (0..n).rev() {
        acc += forces[i];
        tau[i] = axes[i].dot(&acc);
    }
}

/// `G(q)` into `g`: the body forces `Y_i (0, −g) = (−h_i × g, −m_i g)`
/// projected, `G_i = s_i · (−hc_i × g, −mc_i g)` with the suffix sums
/// `hc_i = Σ_{j≥i} h_j`, `mc_i = Σ_{j≥i} m_j`. Reads only the masses and first
/// moments of `b.y` (see `load_bodies`' `first_moments_only`).
pub(crate) fn gravity(b: &Bodies, gravity: &V3, g: &mut [f64]) {
    let mut mc = 0.0;
    let mut hc = [0.0; 3];
    for i in (0..b.dof()).rev() {
        let y = &b.y[i];
        mc += y.m;
        hc = [hc[0] + y.h[0], hc[1] + y.h[1], hc[2] + y.h[2]];
        let f = Force {
            n: cross3(gravity, &hc),
            f: [-mc * gravity[0], -mc * gravity[1], -mc * gravity[2]],
        };
        g[i] = b.s[i].dot(&f);
    }
}

/// `M(q)` into the column-major `n×n` slice `m` (CRBA): column `k`'s upper
/// part `M_jk = s_j · Yc_k s_k` (`j ≤ k`), then the lower triangle mirrored.
pub(crate) fn crba(b: &Bodies, m: &mut [f64]) {
    let n = b.dof();
    let m = &mut m[..n * n];
    let mut yc = BodyInertia::default();
    for k in (0..n).rev() {
        yc = yc + b.y[k];
        let f = yc.apply(&b.s[k]);
        let col = &mut m[k * n..k * n + k + 1];
        for (x, s) in col.iter_mut().zip(&b.s[..=k]) {
            *x = s.dot(&f);
        }
    }
    mirror_upper(m, n);
}

/// Copies the upper triangle of the column-major `n×n` slice `m` into its
/// lower triangle.
fn mirror_upper(m: &mut [f64], n: usize) {
    for k in 1..n {
        for j in 0..k {
            m[k + j * n] = m[j + k * n];
        }
    }
}

/// The Christoffel `V(q, q̇)` into the column-major `n×n` slice `c`.
///
/// `Bc_m = Σ_{i≥m} B(Y_i, v_i)` is applied without forming it:
/// `B(Y, v) x = ½ (Ẏ x + x ×* (Y v))` with `Ẏ = v ×* Y − Y v×`
/// ([`BodyInertia::rate`], an inertia itself), so `Bc_m x = ½ (Ẏc_m x + x ×*
/// hc_m)` and `Bc_mᵀ x = ½ (Ẏc_m x − x ×* hc_m)` with the suffix sums
/// `Ẏc_m = Σ_{i≥m} Ẏ_i` and `hc_m = Σ_{i≥m} Y_i v_i`.
pub(crate) fn coriolis(b: &mut Bodies, qd: &[f64], c: &mut [f64]) {
    let n = b.dof();
    velocities(b, qd);
    let mut yc = BodyInertia::default();
    let mut ydc = BodyInertia::default();
    let mut hc = Force::default();
    for m in (0..n).rev() {
        let (y, v) = (&b.y[m], &b.v[m]);
        yc = yc + *y;
        ydc = ydc + y.rate(v);
        hc += y.apply(v);
        let (s, sdot) = (b.s[m], b.sdot[m]);
        let ys = ydc.apply(&s);
        let xs = s.cross_force(&hc);
        // Column m, rows j ≤ m: s_j · (Yc_m ṡ_m + Bc_m s_m).
        let col = yc.apply(&sdot) + (ys + xs).scale(0.5);
        for j in 0..=m {
            c[j + m * n] = b.s[j].dot(&col);
        }
        // Row m, columns k < m: ṡ_k · Yc_m s_m + s_k · Bc_mᵀ s_m.
        let g1 = yc.apply(&s);
        let g2 = (ys - xs).scale(0.5);
        for k in 0..m {
            c[m + k * n] = b.sdot[k].dot(&g1) + b.s[k].dot(&g2);
        }
    }
}

/// Forward dynamics `q̈ = M⁻¹ (τ − V q̇ − G)` by the articulated-body
/// algorithm. A pivot `D_i = s_iᵀ I^A_i s_i` below
/// [`SINGULAR_PIVOT_RATIO`] times the largest diagonal entry of `M` (or not
/// finite) is [`DynamicsError::SingularInertia`]; `qdd` is then left as is.
pub(crate) fn aba(
    b: &mut Bodies,
    gravity: &V3,
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> Result<(), DynamicsError> {
    let n = b.dof();
    velocities(b, qd);
    for i in 0..n {
        let y = &b.y[i];
        b.ia[i] = y.matrix();
        b.pa[i] = b.v[i].cross_force(&y.apply(&b.v[i]));
    }
    let mut yc = BodyInertia::default();
    let mut scale = 0.0_f64;
    for i in (0..n).rev() {
        yc = yc + b.y[i];
        let s = b.s[i];
        scale = scale.max(s.dot(&yc.apply(&s)));
        let u = m6_apply(&b.ia[i], &s);
        let d = s.dot(&u);
        let uu = tau[i] - s.dot(&b.pa[i]);
        b.u[i] = u;
        b.d[i] = d;
        b.uu[i] = uu;
        if i > 0 {
            let ua = u.to_array();
            let mut ia = b.ia[i];
            for r in 0..6 {
                for k in 0..6 {
                    ia[r][k] -= ua[r] * ua[k] / d;
                }
            }
            let c = b.sdot[i].scale(qd[i]);
            let pa = b.pa[i] + m6_apply(&ia, &c) + u.scale(uu / d);
            add6_assign(&mut b.ia[i - 1], &ia);
            b.pa[i - 1] += pa;
        }
    }
    if !(scale.is_finite() && scale > 0.0)
        || b.d
            .iter()
            .any(|d| d.is_nan() || *d < SINGULAR_PIVOT_RATIO * scale)
    {
        return Err(DynamicsError::SingularInertia);
    }
    let mut a = base_acceleration(gravity);
    for i in 0..n {
        let ap = a + b.sdot[i].scale(qd[i]);
        let x = (b.uu[i] - ap.dot(&b.u[i])) / b.d[i];
        qdd[i] = x;
        a = ap + b.s[i].scale(x);
    }
    Ok(())
}
