//! Forward-mode dual numbers `a + b ε` (`ε² = 0`) for exact directional
//! derivatives of the inertia matrix: `M(q + ε d) = M(q) + ε (∂M/∂q · d)`.

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// The scalar operations the kinematics needs, for `f64` and [`Dual`].
pub(crate) trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self> + AddAssign
{
    /// A constant.
    fn cst(x: f64) -> Self;
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// `k · self` for a constant `k`.
    fn scale(self, k: f64) -> Self;
}

impl Real for f64 {
    #[inline]
    fn cst(x: f64) -> Self {
        x
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline]
    fn scale(self, k: f64) -> Self {
        k * self
    }
}

/// A dual number `re + du ε`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Dual {
    pub(crate) re: f64,
    pub(crate) du: f64,
}

impl Add for Dual {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            re: self.re + o.re,
            du: self.du + o.du,
        }
    }
}
impl AddAssign for Dual {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.re += o.re;
        self.du += o.du;
    }
}
impl Sub for Dual {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self {
            re: self.re - o.re,
            du: self.du - o.du,
        }
    }
}
impl Mul for Dual {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self {
            re: self.re * o.re,
            du: self.re * o.du + self.du * o.re,
        }
    }
}
impl Neg for Dual {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self {
            re: -self.re,
            du: -self.du,
        }
    }
}

impl Real for Dual {
    #[inline]
    fn cst(x: f64) -> Self {
        Self { re: x, du: 0.0 }
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (
            Self {
                re: s,
                du: c * self.du,
            },
            Self {
                re: c,
                du: -s * self.du,
            },
        )
    }
    #[inline]
    fn scale(self, k: f64) -> Self {
        Self {
            re: k * self.re,
            du: k * self.du,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_derivatives_match_calculus() {
        // f(x) = x · sin x · cos x + 3x, f'(x) = sin x cos x + x cos 2x + 3.
        let x = 0.7;
        let d = Dual { re: x, du: 1.0 };
        let (s, c) = d.sin_cos();
        let f = d * s * c + d.scale(3.0) - Dual::cst(1.0);
        let expected = x.sin() * x.cos() + x * (2.0 * x).cos() + 3.0;
        assert!((f.du - expected).abs() < 1e-15);
        assert!((f.re - (x * x.sin() * x.cos() + 3.0 * x - 1.0)).abs() < 1e-15);
        assert!(((-d).du + 1.0).abs() < 1e-15);
    }
}
