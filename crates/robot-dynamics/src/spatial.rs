//! Spatial (6-D) algebra in the style of Featherstone's *Rigid Body Dynamics
//! Algorithms* and Pinocchio, on fixed-size arrays: motion vectors
//! `(ω, v)`, force vectors `(n, f)`, body inertias, and dense 6×6 matrices
//! for the Coriolis-matrix recursion.
//!
//! Every quantity is in Plücker coordinates of one frame (the recursions of
//! `recursive.rs` use the base frame throughout): `v` is the velocity of the
//! body-fixed point at the frame origin, `n` the moment about the origin.
//! The pairing of a motion and a force is `m · f = ω·n + v·f` (power).

use std::ops::{Add, AddAssign, Sub};

pub(crate) type V3 = [f64; 3];
pub(crate) type M3 = [[f64; 3]; 3];
/// A dense 6×6 matrix, row-major, mapping motion coordinates `(ω, v)` to
/// force coordinates `(n, f)`.
pub(crate) type M6 = [[f64; 6]; 6];

#[inline]
pub(crate) fn cross3(a: &V3, b: &V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
pub(crate) fn dot3(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn add3(a: &V3, b: &V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
fn sub3(a: &V3, b: &V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn scale3(a: &V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// `m v` for a symmetric 3×3 `m`.
#[inline]
fn mv3(m: &M3, v: &V3) -> V3 {
    std::array::from_fn(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// A spatial motion vector (velocity, acceleration, joint axis): angular part
/// `w`, linear part `v`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Motion {
    pub(crate) w: V3,
    pub(crate) v: V3,
}

/// A spatial force vector (wrench): moment `n` about the origin, force `f`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Force {
    pub(crate) n: V3,
    pub(crate) f: V3,
}

impl Motion {
    /// `k · self`.
    #[inline]
    pub(crate) fn scale(&self, k: f64) -> Self {
        Self {
            w: scale3(&self.w, k),
            v: scale3(&self.v, k),
        }
    }

    /// The motion cross product `self × m` (the derivative of a motion `m`
    /// fixed in a body moving with velocity `self`).
    #[inline]
    pub(crate) fn cross(&self, m: &Motion) -> Motion {
        Motion {
            w: cross3(&self.w, &m.w),
            v: add3(&cross3(&self.w, &m.v), &cross3(&self.v, &m.w)),
        }
    }

    /// The force cross product `self ×* f` (the derivative of a force `f`
    /// fixed in a body moving with velocity `self`).
    #[inline]
    pub(crate) fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: add3(&cross3(&self.w, &f.n), &cross3(&self.v, &f.f)),
            f: cross3(&self.w, &f.f),
        }
    }

    /// The power pairing `self · f = ω·n + v·f`.
    #[inline]
    pub(crate) fn dot(&self, f: &Force) -> f64 {
        dot3(&self.w, &f.n) + dot3(&self.v, &f.f)
    }

    /// The six coordinates `(ω, v)`.
    #[inline]
    fn to_array(self) -> [f64; 6] {
        [
            self.w[0], self.w[1], self.w[2], self.v[0], self.v[1], self.v[2],
        ]
    }

    /// The unit motion along coordinate `k` of `(ω, v)`.
    #[inline]
    fn basis(k: usize) -> Motion {
        let mut a = [0.0; 6];
        a[k] = 1.0;
        Motion {
            w: [a[0], a[1], a[2]],
            v: [a[3], a[4], a[5]],
        }
    }
}

impl Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            w: add3(&self.w, &o.w),
            v: add3(&self.v, &o.v),
        }
    }
}

impl AddAssign for Motion {
    #[inline]
    fn add_assign(&mut self, o: Motion) {
        *self = *self + o;
    }
}

impl Force {
    /// `k · self`.
    #[inline]
    pub(crate) fn scale(&self, k: f64) -> Self {
        Self {
            n: scale3(&self.n, k),
            f: scale3(&self.f, k),
        }
    }

    /// The six coordinates `(n, f)`.
    #[inline]
    pub(crate) fn to_array(self) -> [f64; 6] {
        [
            self.n[0], self.n[1], self.n[2], self.f[0], self.f[1], self.f[2],
        ]
    }

    /// The force with coordinates `a = (n, f)`.
    #[inline]
    pub(crate) fn from_array(a: &[f64; 6]) -> Self {
        Self {
            n: [a[0], a[1], a[2]],
            f: [a[3], a[4], a[5]],
        }
    }
}

impl Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            n: add3(&self.n, &o.n),
            f: add3(&self.f, &o.f),
        }
    }
}

impl AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        *self = *self + o;
    }
}

impl Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force {
            n: sub3(&self.n, &o.n),
            f: sub3(&self.f, &o.f),
        }
    }
}

/// A rigid-body spatial inertia about the frame origin: mass `m`, first
/// moment `h = m c` (`c` the centre of mass) and rotational inertia `io`
/// about the origin. Sums of inertias are composite inertias.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct BodyInertia {
    pub(crate) m: f64,
    pub(crate) h: V3,
    pub(crate) io: M3,
}

impl BodyInertia {
    /// The inertia of a body of mass `m` with centre of mass `c` and
    /// rotational inertia `ic` about `c` (both in this frame):
    /// `io = ic + m (|c|² 1 − c cᵀ)`.
    pub(crate) fn from_com(m: f64, c: &V3, ic: &M3) -> Self {
        let cc = dot3(c, c);
        let io = std::array::from_fn(|r| {
            std::array::from_fn(|k| {
                let id = if r == k { cc } else { 0.0 };
                ic[r][k] + m * (id - c[r] * c[k])
            })
        });
        Self {
            m,
            h: scale3(c, m),
            io,
        }
    }

    /// The momentum `I m = (io ω + h × v, m v − h × ω)`.
    #[inline]
    pub(crate) fn apply(&self, x: &Motion) -> Force {
        Force {
            n: add3(&mv3(&self.io, &x.w), &cross3(&self.h, &x.v)),
            f: sub3(&scale3(&x.v, self.m), &cross3(&self.h, &x.w)),
        }
    }

    /// The rate of change `Ẏ = v ×* Y − Y v×` of this inertia, fixed in a
    /// body moving with velocity `v`, in the same (fixed) frame: an inertia
    /// of mass `0` with first moment `ḣ = ω × h + m v` and rotational part
    /// `[ω×] io − io [ω×] − h vᵀ − v hᵀ + 2 (v·h) 1` (with `v` the linear
    /// part of the motion).
    #[inline]
    pub(crate) fn rate(&self, x: &Motion) -> BodyInertia {
        let (w, u, h) = (&x.w, &x.v, &self.h);
        // P = [ω×] io, column by column; [ω×] io − io [ω×] = P + Pᵀ.
        let cols: [V3; 3] =
            std::array::from_fn(|k| cross3(w, &[self.io[0][k], self.io[1][k], self.io[2][k]]));
        let uh2 = 2.0 * dot3(u, h);
        let io = std::array::from_fn(|r| {
            std::array::from_fn(|k| {
                let id = if r == k { uh2 } else { 0.0 };
                cols[k][r] + cols[r][k] - h[r] * u[k] - u[r] * h[k] + id
            })
        });
        BodyInertia {
            m: 0.0,
            h: add3(&cross3(w, h), &scale3(u, self.m)),
            io,
        }
    }

    /// The dense 6×6 matrix of [`BodyInertia::apply`].
    pub(crate) fn matrix(&self) -> M6 {
        let mut out = [[0.0; 6]; 6];
        for k in 0..6 {
            let col = self.apply(&Motion::basis(k)).to_array();
            for r in 0..6 {
                out[r][k] = col[r];
            }
        }
        out
    }
}

impl Add for BodyInertia {
    type Output = BodyInertia;
    #[inline]
    fn add(self, o: BodyInertia) -> BodyInertia {
        BodyInertia {
            m: self.m + o.m,
            h: add3(&self.h, &o.h),
            io: std::array::from_fn(|r| add3(&self.io[r], &o.io[r])),
        }
    }
}

/// `B(I, v) x = ½ (v ×* (I x) − I (v × x) + x ×* (I v))`, the body term of
/// the Christoffel-consistent Coriolis factorisation (Echeandia & Wensing;
/// behind Pinocchio's `computeCoriolisMatrix` and `passivityRNEA`):
/// `B(I, v) v = v ×* (I v)` and `B + Bᵀ = v ×* I − I v×`, the rate of change
/// of `I` in a fixed frame. `iv` is `I v`, precomputed.
#[inline]
pub(crate) fn coriolis_body_apply(
    inertia: &BodyInertia,
    v: &Motion,
    iv: &Force,
    x: &Motion,
) -> Force {
    let a = v.cross_force(&inertia.apply(x));
    let b = inertia.apply(&v.cross(x));
    let c = x.cross_force(iv);
    (a - b + c).scale(0.5)
}

/// The dense 6×6 matrix of [`coriolis_body_apply`] (tests only: the
/// recursions apply `B` through [`BodyInertia::rate`]).
#[cfg(test)]
pub(crate) fn coriolis_body_matrix(inertia: &BodyInertia, v: &Motion) -> M6 {
    let iv = inertia.apply(v);
    let mut out = [[0.0; 6]; 6];
    for k in 0..6 {
        let col = coriolis_body_apply(inertia, v, &iv, &Motion::basis(k)).to_array();
        for r in 0..6 {
            out[r][k] = col[r];
        }
    }
    out
}

/// `a += b`.
#[inline]
pub(crate) fn add6_assign(a: &mut M6, b: &M6) {
    for r in 0..6 {
        for k in 0..6 {
            a[r][k] += b[r][k];
        }
    }
}

/// `A x` as a force.
#[inline]
pub(crate) fn m6_apply(a: &M6, x: &Motion) -> Force {
    let x = x.to_array();
    Force::from_array(&std::array::from_fn(|r| {
        a[r].iter().zip(&x).map(|(p, q)| p * q).sum()
    }))
}

/// `Aᵀ x` as a force (tests only).
#[cfg(test)]
pub(crate) fn m6_apply_transpose(a: &M6, x: &Motion) -> Force {
    let x = x.to_array();
    Force::from_array(&std::array::from_fn(|k| {
        (0..6).map(|r| a[r][k] * x[r]).sum()
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body() -> BodyInertia {
        BodyInertia::from_com(
            1.7,
            &[0.2, -0.1, 0.3],
            &[[0.3, 0.01, 0.02], [0.01, 0.2, -0.03], [0.02, -0.03, 0.25]],
        )
    }

    fn motion(s: f64) -> Motion {
        Motion {
            w: [0.3 * s, -1.1, 0.7],
            v: [0.5, 0.2 * s, -0.4],
        }
    }

    #[test]
    fn inertia_is_symmetric_and_pairs_as_kinetic_energy() {
        let i = body();
        let m = i.matrix();
        for r in 0..6 {
            for k in 0..6 {
                assert!((m[r][k] - m[k][r]).abs() < 1e-15, "{r} {k}");
            }
        }
        // ½ vᵀ I v = ½ m |v_c|² + ½ ωᵀ I_c ω with v_c = v + ω × c.
        let v = motion(1.0);
        let c = [0.2, -0.1, 0.3];
        let vc = add3(&v.v, &cross3(&v.w, &c));
        let ic = [[0.3, 0.01, 0.02], [0.01, 0.2, -0.03], [0.02, -0.03, 0.25]];
        let want = 1.7 * dot3(&vc, &vc) + dot3(&v.w, &mv3(&ic, &v.w));
        assert!((v.dot(&i.apply(&v)) - want).abs() < 1e-14);
    }

    #[test]
    fn coriolis_body_term_reduces_to_the_bias_force_and_is_consistent() {
        let i = body();
        let v = motion(1.0);
        let iv = i.apply(&v);
        let b = coriolis_body_apply(&i, &v, &iv, &v);
        let want = v.cross_force(&iv);
        for (x, y) in b.to_array().iter().zip(want.to_array()) {
            assert!((x - y).abs() < 1e-14);
        }
        // B + Bᵀ = v×* I − I v× (symmetric), checked on two motions.
        let bm = coriolis_body_matrix(&i, &v);
        let (x, y) = (motion(2.0), motion(-0.5));
        let sym = |a: &Motion, b: &Motion| a.dot(&m6_apply(&bm, b)) + b.dot(&m6_apply(&bm, a));
        let idot = |a: &Motion, b: &Motion| {
            a.dot(&v.cross_force(&i.apply(b))) - a.dot(&i.apply(&v.cross(b)))
        };
        assert!((sym(&x, &y) - idot(&x, &y)).abs() < 1e-13);
        assert!(sym(&x, &y).abs() > 1e-3, "a vacuous check");
        // The transpose: yᵀ (Bᵀ x) = xᵀ (B y).
        let t = y.dot(&m6_apply_transpose(&bm, &x)) - x.dot(&m6_apply(&bm, &y));
        assert!(t.abs() < 1e-13);
    }

    #[test]
    fn inertia_rate_is_the_derivative_and_gives_the_coriolis_body_term() {
        let i = body();
        let v = motion(1.0);
        let rate = i.rate(&v);
        assert!(rate.m.abs() < f64::MIN_POSITIVE, "massless");
        let iv = i.apply(&v);
        for s in [2.0, -0.5, 0.0, 3.0] {
            let x = motion(s);
            // Ẏ x = v ×* (Y x) − Y (v × x).
            let want = v.cross_force(&i.apply(&x)) - i.apply(&v.cross(&x));
            let got = rate.apply(&x);
            for (a, b) in got.to_array().iter().zip(want.to_array()) {
                assert!((a - b).abs() < 1e-13, "{a} {b}");
            }
            // B(Y, v) x = ½ (Ẏ x + x ×* (Y v)).
            let b = coriolis_body_apply(&i, &v, &iv, &x);
            let half = (got + x.cross_force(&iv)).scale(0.5);
            for (a, b) in half.to_array().iter().zip(b.to_array()) {
                assert!((a - b).abs() < 1e-13, "{a} {b}");
            }
        }
        // Ẏ is symmetric (io part) and not vacuous.
        for r in 0..3 {
            for k in 0..3 {
                assert!((rate.io[r][k] - rate.io[k][r]).abs() < 1e-15);
            }
        }
        assert!(rate.io.iter().flatten().any(|x| x.abs() > 1e-2));
    }
}
