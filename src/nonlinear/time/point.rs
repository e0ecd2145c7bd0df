//! Frequency–amplitude points (seed Eq. 22–23, SPEC §2): the lead mode released
//! at A/h, the frequency measured from zero crossings of an RK4 run with the
//! nonlinear terms on and off; `omega_ratio = ω_NL / ω_L`, both measured the
//! same way (same step, same crossings) on the same model.

use super::frequency::{self, Crossings, zero_crossing_frequency};
use crate::aero::Flow;
use crate::error::{Error, Result};
use crate::nonlinear::model::system::{
    NonlinearModalSystem, NonlinearModel, NonlinearOptions, Start, linear_onset,
};
use crate::nonlinear::model::uncoupled::UncoupledCoefficients;
use crate::shell::{Prestress, StructuralSystem, invalid};
use serde::Serialize;
use std::f64::consts::PI;

/// One frequency–amplitude point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NonlinearPoint {
    pub model: &'static str,
    /// Freestream static pressure used.
    pub p_inf: f64,
    /// A/h of the lead mode at t = 0.
    pub amplitude: f64,
    /// Frequency with the nonlinear terms off (same step, same measurement), Hz.
    pub omega_linear_hz: f64,
    /// Frequency with them on, Hz.
    pub omega_nl_hz: f64,
    /// omega_nl_hz / omega_linear_hz.
    pub omega_ratio: f64,
    /// Spread of the frequency ratio period by period over the measurement
    /// window ([`frequency::ratio_spread`]): 0 for a motion of one frequency,
    /// large where other modes beat with the lead (`None`: one period only).
    pub omega_spread: Option<f64>,
    /// RK4 step (s) and steps of the nonlinear run.
    pub dt: f64,
    pub steps: usize,
    pub basis_size: usize,
    /// The nine coefficients of seed Eq. (23)–(24) at p∞ (uncoupled model only).
    pub coefficients: Option<UncoupledCoefficients>,
}

impl NonlinearModalSystem {
    fn measure(
        &self,
        p_inf: f64,
        a_over_h: f64,
        nonlinear: bool,
        coeffs: &UncoupledCoefficients,
    ) -> Result<Crossings> {
        let count = 2 * self.periods + 1;
        let omega_lead = self.basis[self.lead].omega2.max(0.0).sqrt();
        // Generous bound: the lead period times (4·periods + 8).
        let max_steps =
            ((4 * self.periods + 8) as f64 * 2.0 * PI / (omega_lead * self.dt)) as usize;
        let found = match self.model {
            NonlinearModel::Uncoupled => zero_crossing_frequency(
                |y, dy| coeffs.rhs(a_over_h, nonlinear, y, dy),
                &[1.0, 0.0],
                0,
                1,
                self.dt,
                count,
                max_steps,
            ),
            NonlinearModel::Coupled => {
                let n = self.basis.len();
                let y0 = match self.start {
                    Start::LeadOnly => {
                        let mut y0 = vec![0.0; 2 * n];
                        y0[self.lead] = a_over_h * self.h;
                        y0
                    }
                    Start::QuasiStatic => self.quasi_static_state(p_inf, a_over_h, nonlinear)?,
                };
                zero_crossing_frequency(
                    |y, dy| self.lead_rhs(p_inf, nonlinear, y, dy),
                    &y0,
                    self.lead,
                    n + self.lead,
                    self.dt,
                    count,
                    max_steps,
                )
            }
        };
        found.filter(|c| c.times.len() == count && c.omega.is_finite()).ok_or_else(|| {
            // From the quasi-static start the shell is released on its slow
            // manifold; past the top of the energy along it (a softening
            // basis at large A/h) it does not come back through zero.
            let hint = if nonlinear && self.model == NonlinearModel::Coupled && self.start == Start::QuasiStatic {
                " (quasi-static start: past the top of the energy along the relaxed shape, the \
                 shell released at this A/h does not swing back through zero)"
            } else {
                ""
            };
            Error::Other(format!(
                "nonlinear: the lead coordinate did not oscillate ({count} zero crossings not found in \
                 {max_steps} steps) at p_inf = {p_inf}, A/h = {a_over_h}, nonlinear = {nonlinear}{hint}"
            ))
        })
    }

    /// `y = (q, 0)` with `q_lead = A` and the other coordinates at rest where

    /// omega_NL / omega_L at p∞ and A/h (seed Eq. 22–23, SPEC §2).
    pub fn frequency_point(&self, p_inf: f64, a_over_h: f64) -> Result<NonlinearPoint> {
        if !(p_inf.is_finite() && p_inf >= 0.0) {
            return Err(invalid("grid.p_inf", p_inf, "must be finite and ≥ 0"));
        }
        if !(a_over_h.is_finite() && a_over_h > 0.0) {
            return Err(invalid(
                "grid.amplitude",
                a_over_h,
                "must be finite and > 0",
            ));
        }
        let coeffs = self.uncoupled_coefficients(p_inf);
        let lin = self.measure(p_inf, a_over_h, false, &coeffs)?;
        let nl = self.measure(p_inf, a_over_h, true, &coeffs)?;
        Ok(NonlinearPoint {
            model: self.model.as_str(),
            p_inf,
            amplitude: a_over_h,
            omega_linear_hz: lin.omega / (2.0 * PI),
            omega_nl_hz: nl.omega / (2.0 * PI),
            omega_ratio: nl.omega / lin.omega,
            omega_spread: frequency::ratio_spread(&lin, &nl),
            dt: self.dt,
            steps: nl.steps,
            basis_size: self.basis.len(),
            coefficients: (self.model == NonlinearModel::Uncoupled).then_some(coeffs),
        })
    }
}

/// One nonlinear job: frequency ratio at A/h and p∞ (`None`: the job's own
/// linear onset). Builds the [`NonlinearModalSystem`]; sweeps over amplitude
/// should build it once and call [`NonlinearModalSystem::frequency_point`].
pub fn nonlinear_point(
    sys: &StructuralSystem,
    prestress: Prestress,
    flow: &Flow,
    p_inf: Option<f64>,
    amplitude_over_h: f64,
    model: NonlinearModel,
    opts: &NonlinearOptions,
) -> Result<NonlinearPoint> {
    let system = NonlinearModalSystem::new(sys, prestress, flow, model, opts)?;
    let p = match p_inf {
        Some(p) => p,
        None => linear_onset(sys, prestress, flow, &opts.flutter)?,
    };
    system.frequency_point(p, amplitude_over_h)
}
