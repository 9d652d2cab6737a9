//! The PD reference controller `τ = K_v α`.

use crate::check::check_update;
use crate::{ControlError, Controller, Gains, Measurement, ReferenceSample, Sliding, Telemetry};

/// PD control in sliding-variable form, `τ = K_v α = K_v ė + K_v Λ e`
/// (proportional gain `K_v Λ`, derivative gain `K_v`): the lower bracket of
/// the comparison, Eq. (6) with `f̂ = 0` and no robust term (`μ` is ignored).
#[derive(Debug, Clone)]
pub struct Pd {
    gains: Gains,
    sliding: Sliding,
}

impl Pd {
    /// Builds the controller after validating the gains.
    pub fn new(gains: Gains) -> Result<Self, ControlError> {
        gains.validate()?;
        let sliding = Sliding::new(gains.dof());
        Ok(Self { gains, sliding })
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }
}

impl Controller for Pd {
    fn dof(&self) -> usize {
        self.gains.dof()
    }

    fn update(
        &mut self,
        t: f64,
        period: f64,
        measured: Measurement<'_>,
        reference: ReferenceSample<'_>,
        tau: &mut [f64],
    ) -> Result<(), ControlError> {
        let _ = t;
        check_update(self.dof(), period, &measured, &reference, tau)?;
        self.sliding
            .compute(&self.gains.lambda, &measured, &reference)?;
        for (i, a) in self.sliding.alpha.iter().enumerate() {
            let v = self.gains.kv[i] * a;
            if !v.is_finite() {
                return Err(ControlError::NonFinite {
                    what: "tau",
                    index: i,
                    value: v,
                });
            }
        }
        for (i, a) in self.sliding.alpha.iter().enumerate() {
            tau[i] = self.gains.kv[i] * a;
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.sliding.clear();
    }

    fn telemetry(&self) -> Telemetry<'_> {
        Telemetry {
            alpha: &self.sliding.alpha,
            ..Telemetry::default()
        }
    }
}
