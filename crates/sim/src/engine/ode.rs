//! Fixed-step RK4 and error-controlled Dormand–Prince 5(4) integrators for
//! `ẋ = f(t, x)`, with all scratch memory allocated at construction.

use crate::SimError;

/// A first-order ODE `ẋ = f(t, x)` of fixed dimension.
///
/// ```
/// use sim::engine::ode::{OdeSystem, Rk4};
/// use sim::SimError;
///
/// /// ẋ = −x, so x(t) = e^{−t}.
/// struct Decay;
/// impl OdeSystem for Decay {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
///         dx[0] = -x[0];
///         Ok(())
///     }
/// }
///
/// let mut rk4 = Rk4::new(1);
/// let mut x = [1.0];
/// for k in 0..100 {
///     rk4.step(&mut Decay, k as f64 * 0.01, 0.01, &mut x).unwrap();
/// }
/// assert!((x[0] - (-1.0f64).exp()).abs() < 1e-9);
/// ```
pub trait OdeSystem {
    /// Dimension of the state `x`.
    fn dim(&self) -> usize;
    /// Writes `f(t, x)` into `dx` (both of length [`OdeSystem::dim`]).
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError>;
}

/// The classical fourth-order Runge–Kutta method with a fixed step.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    /// Allocates the stages for a system of dimension `dim`.
    pub fn new(dim: usize) -> Self {
        Self {
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
        }
    }

    /// Advances `x` from `t` to `t + h` in one step (no heap allocation).
    #[track_caller]
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        x: &mut [f64],
    ) -> Result<(), SimError> {
        let n = x.len();
        assert_eq!(
            n,
            self.k1.len(),
            "RK4 built for dimension {}",
            self.k1.len()
        );
        sys.rhs(t, x, &mut self.k1)?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k1[i];
        }
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k2)?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k2[i];
        }
        sys.rhs(t + 0.5 * h, &self.tmp, &mut self.k3)?;
        for i in 0..n {
            self.tmp[i] = x[i] + h * self.k3[i];
        }
        sys.rhs(t + h, &self.tmp, &mut self.k4)?;
        for i in 0..n {
            x[i] += h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        Ok(())
    }
}

// Dormand & Prince (1980) RK5(4)7M coefficients (Hairer, Nørsett & Wanner,
// "Solving ODEs I", Table 5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error weights: fifth-order minus embedded fourth-order solution.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Counters of a [`DormandPrince`] integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
}

/// The Dormand–Prince 5(4) method with local error control (fifth-order
/// solution propagated, embedded fourth-order solution for the estimate).
///
/// A step of size `h` is accepted when
/// `err = sqrt(mean_i (δ_i / (atol + rtol · max(|x_i|, |x_i^new|)))²) ≤ 1`;
/// the next step is `h · min(5, max(0.2, 0.9 · err^(−1/5)))`.
#[derive(Debug, Clone)]
pub struct DormandPrince {
    rtol: f64,
    atol: f64,
    max_steps: usize,
    h: f64,
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    x_new: Vec<f64>,
    stats: StepStats,
}

impl DormandPrince {
    /// Builds an integrator for dimension `dim` with relative and absolute
    /// tolerances (both finite and positive) and a cap on the steps of one
    /// [`DormandPrince::integrate`] call.
    #[track_caller]
    pub fn new(dim: usize, rtol: f64, atol: f64, max_steps: usize) -> Self {
        assert!(rtol.is_finite() && rtol > 0.0, "rtol must be positive");
        assert!(atol.is_finite() && atol > 0.0, "atol must be positive");
        Self {
            rtol,
            atol,
            max_steps,
            h: 0.0,
            k: std::array::from_fn(|_| vec![0.0; dim]),
            tmp: vec![0.0; dim],
            x_new: vec![0.0; dim],
            stats: StepStats::default(),
        }
    }

    /// Steps taken so far, over all calls.
    pub fn stats(&self) -> StepStats {
        self.stats
    }

    /// Integrates `x` from `t0` to exactly `t1` (`t1 > t0`). The last accepted
    /// step size is kept as the first guess of the next call. No heap
    /// allocation.
    #[track_caller]
    pub fn integrate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<(), SimError> {
        let n = x.len();
        assert_eq!(
            n,
            self.tmp.len(),
            "Dormand–Prince built for dimension {}",
            self.tmp.len()
        );
        assert!(t1 > t0, "integration interval must be increasing");
        let span = t1 - t0;
        if self.h.is_nan() || self.h <= 0.0 {
            self.h = span;
        }
        let mut t = t0;
        let mut h = self.h.min(span);
        // The right-hand side may change between calls (zero-order hold), so
        // the first stage is evaluated afresh rather than reused (FSAL).
        sys.rhs(t, x, &mut self.k[0])?;
        let mut steps = 0;
        while t < t1 {
            steps += 1;
            if steps > self.max_steps {
                return Err(SimError::Integrator {
                    t,
                    reason: "too many steps in one sample interval (a discontinuous right-hand side, \
                             e.g. Coulomb friction in stiction, defeats error control: use rk4 or \
                             smooth_coulomb friction)",
                });
            }
            let last = t + h >= t1 - 1e-12 * span;
            if last {
                h = t1 - t;
            }
            if h.is_nan() || h <= 1e-14 * t1.abs().max(1.0) {
                return Err(SimError::Integrator {
                    t,
                    reason: "step size underflow",
                });
            }
            self.stage(sys, t, h, x)?;
            let err = self.error_norm(x);
            if err.is_finite() && err <= 1.0 {
                t = if last { t1 } else { t + h };
                x.copy_from_slice(&self.x_new);
                // FSAL: stage 7 is f(t + h, x_new).
                let (first, rest) = self.k.split_at_mut(1);
                first[0].copy_from_slice(&rest[5]);
                self.stats.accepted += 1;
                let factor = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                let h_next = h * factor;
                // A final step clipped to reach `t1` says little about the
                // step size the solution allows: keep the previous proposal.
                if !last || h >= self.h {
                    self.h = h_next;
                }
                h = h_next;
            } else {
                self.stats.rejected += 1;
                let factor = if err.is_finite() {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 1.0)
                } else {
                    0.2
                };
                h *= factor;
                self.h = h;
            }
        }
        Ok(())
    }

    /// Computes stages 2–7 and the fifth-order solution into `x_new`.
    fn stage<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        x: &[f64],
    ) -> Result<(), SimError> {
        let n = x.len();
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let tmp = &mut self.tmp;
        for i in 0..n {
            tmp[i] = x[i] + h * A21 * k1[i];
        }
        sys.rhs(t + C2 * h, tmp, k2)?;
        for i in 0..n {
            tmp[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * h, tmp, k3)?;
        for i in 0..n {
            tmp[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * h, tmp, k4)?;
        for i in 0..n {
            tmp[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * h, tmp, k5)?;
        for i in 0..n {
            tmp[i] =
                x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t + h, tmp, k6)?;
        for i in 0..n {
            self.x_new[i] =
                x[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        sys.rhs(t + h, &self.x_new, k7)?;
        // Error estimate δ = h Σ e_i k_i, kept in `tmp`.
        for i in 0..n {
            tmp[i] =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        }
        Ok(())
    }

    fn error_norm(&self, x: &[f64]) -> f64 {
        let n = x.len();
        if n == 0 {
            return 0.0;
        }
        let mut acc = 0.0;
        for i in 0..n {
            let scale = self.atol + self.rtol * x[i].abs().max(self.x_new[i].abs());
            let r = self.tmp[i] / scale;
            acc += r * r;
        }
        (acc / n as f64).sqrt()
    }
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "tests check exact (bit-identical) values on purpose"
)]
mod tests {
    use super::*;

    /// Harmonic oscillator ẍ = −ω² x.
    struct Oscillator {
        omega: f64,
        evals: usize,
    }
    impl OdeSystem for Oscillator {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
            self.evals += 1;
            dx[0] = x[1];
            dx[1] = -self.omega * self.omega * x[0];
            Ok(())
        }
    }

    /// ẋ = cos t (non-autonomous): x(t) = sin t.
    struct Forced;
    impl OdeSystem for Forced {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
            dx[0] = t.cos();
            Ok(())
        }
    }

    fn rk4_error(h: f64) -> f64 {
        let mut sys = Oscillator {
            omega: 2.0,
            evals: 0,
        };
        let mut rk = Rk4::new(2);
        let mut x = [1.0, 0.0];
        let n = (2.0 / h).round() as usize;
        for k in 0..n {
            rk.step(&mut sys, k as f64 * h, h, &mut x).unwrap();
        }
        let t = n as f64 * h;
        ((x[0] - (2.0 * t).cos()).powi(2) + (x[1] + 2.0 * (2.0 * t).sin()).powi(2)).sqrt()
    }

    /// Observed order p from errors at h and h/2.
    fn order(e_h: f64, e_h2: f64) -> f64 {
        (e_h / e_h2).log2()
    }

    #[test]
    fn rk4_is_fourth_order() {
        let p = order(rk4_error(0.02), rk4_error(0.01));
        assert!((p - 4.0).abs() < 0.1, "observed order {p}");
    }

    #[test]
    fn order_check_rejects_a_first_order_method() {
        // Explicit Euler on the same problem: the order check must not pass.
        let euler = |h: f64| {
            let mut x = [1.0f64, 0.0];
            let n = (2.0 / h).round() as usize;
            for _ in 0..n {
                let v = x[1];
                x[1] -= 4.0 * h * x[0];
                x[0] += h * v;
            }
            let t = n as f64 * h;
            ((x[0] - (2.0 * t).cos()).powi(2) + (x[1] + 2.0 * (2.0 * t).sin()).powi(2)).sqrt()
        };
        let p = order(euler(0.002), euler(0.001));
        assert!((p - 4.0).abs() > 1.0, "Euler looked fourth-order: {p}");
    }

    #[test]
    fn rk4_handles_time_dependence() {
        let mut rk = Rk4::new(1);
        let mut x = [0.0];
        let h = 0.05;
        for k in 0..40 {
            rk.step(&mut Forced, k as f64 * h, h, &mut x).unwrap();
        }
        assert!((x[0] - 2.0f64.sin()).abs() < 1e-7);
    }

    #[test]
    fn dopri_meets_tolerance_and_beats_loose_tolerance() {
        let exact = |t: f64| [(2.0 * t).cos(), -2.0 * (2.0 * t).sin()];
        let run = |rtol: f64| {
            let mut sys = Oscillator {
                omega: 2.0,
                evals: 0,
            };
            let mut dp = DormandPrince::new(2, rtol, rtol * 1e-2, 100_000);
            let mut x = [1.0, 0.0];
            // Many short intervals, like the sampled-data loop.
            for k in 0..100 {
                dp.integrate(&mut sys, k as f64 * 0.05, (k + 1) as f64 * 0.05, &mut x)
                    .unwrap();
            }
            let ex = exact(5.0);
            let err = (x[0] - ex[0]).abs().max((x[1] - ex[1]).abs());
            (err, sys.evals, dp.stats())
        };
        let (e_loose, n_loose, _) = run(1e-4);
        let (e_tight, n_tight, stats) = run(1e-10);
        assert!(e_tight < 1e-8, "tight error {e_tight}");
        assert!(e_loose > e_tight * 10.0, "{e_loose} vs {e_tight}");
        assert!(n_tight > n_loose, "tighter tolerance must cost more steps");
        assert!(stats.accepted >= 100);
    }

    #[test]
    fn dopri_agrees_with_rk4_on_a_long_interval() {
        let mut sys = Oscillator {
            omega: 3.0,
            evals: 0,
        };
        let mut dp = DormandPrince::new(2, 1e-11, 1e-13, 100_000);
        let mut x_dp = [0.3, 1.0];
        dp.integrate(&mut sys, 0.0, 3.0, &mut x_dp).unwrap();
        let stats = dp.stats();
        assert!(stats.accepted > 10, "{stats:?}");
        let mut rk = Rk4::new(2);
        let mut x_rk = [0.3, 1.0];
        for k in 0..30_000 {
            rk.step(&mut sys, k as f64 * 1e-4, 1e-4, &mut x_rk).unwrap();
        }
        let t = 3.0f64;
        let ex0 = 0.3 * (3.0 * t).cos() + (3.0 * t).sin() / 3.0;
        assert!((x_dp[0] - ex0).abs() < 1e-9);
        assert!((x_rk[0] - ex0).abs() < 1e-9);
    }

    #[test]
    fn dopri_rejects_steps_on_a_stiff_transient_and_recovers() {
        struct Fast;
        impl OdeSystem for Fast {
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
                dx[0] = -50.0 * (x[0] - t.cos());
                Ok(())
            }
        }
        let mut dp = DormandPrince::new(1, 1e-8, 1e-10, 100_000);
        let mut x = [1.0];
        dp.integrate(&mut Fast, 0.0, 1.0, &mut x).unwrap();
        // Exact solution of x' = −a(x − cos t), x(0) = 1.
        let a = 50.0f64;
        let t = 1.0f64;
        let c = a / (a * a + 1.0);
        let xp = c * (a * t.cos() + t.sin());
        let x0p = c * a;
        let exact = xp + (1.0 - x0p) * (-a * t).exp();
        assert!((x[0] - exact).abs() < 1e-7, "{} vs {exact}", x[0]);
        assert!(dp.stats().rejected > 0 || dp.stats().accepted > 20);
    }

    #[test]
    fn dopri_reports_step_cap() {
        let mut sys = Oscillator {
            omega: 100.0,
            evals: 0,
        };
        let mut dp = DormandPrince::new(2, 1e-12, 1e-14, 5);
        let mut x = [1.0, 0.0];
        let err = dp.integrate(&mut sys, 0.0, 10.0, &mut x).unwrap_err();
        assert!(matches!(err, SimError::Integrator { .. }), "{err}");
    }
}
