//! A frequency–amplitude point (seed Eq. 22–24, SPEC §2): omega_NL/omega of
//! the lead mode at A/h, both measured from RK4 time histories
//! ([`crate::nonlinear::NonlinearModalSystem::frequency_point`]).

use super::nonlinear::{NonlinearKind, NonlinearSettings, PreparedNonlinear, prepare};
use super::{AnalysisError, Conditions, OnMesh, Result, ShellModel, WaveContext};
use crate::nonlinear::UncoupledCoefficients;
use crate::study::spec::Flow;

/// The record fields of a frequency–amplitude job.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyPoint {
    /// The p∞ used (the job's, or the linear flutter onset).
    pub p_inf: f64,
    pub omega_linear_hz: f64,
    pub omega_ratio: f64,
    pub omega_nl_hz: f64,
    /// Spread of omega_ratio period by period over the measurement window
    /// (`nonlinear::time::frequency::ratio_spread`; `None`: one period only).
    pub omega_spread: Option<f64>,
    pub basis_size: usize,
    /// The nine coefficients of seed Eq. 23–24 (uncoupled model only).
    pub coefficients: Option<UncoupledCoefficients>,
}

/// omega_NL/omega at the conditions' A/h and p∞ (or, without p∞, at the
/// linear onset of the basis).
pub fn frequency_point(
    prepared: &PreparedNonlinear,
    c: &Conditions,
) -> Result<OnMesh<FrequencyPoint>> {
    let p_inf = prepared.p_inf(c)?;
    let amplitude = c.amplitude.ok_or(AnalysisError::NoAmplitude)?;
    let point = prepared.system.frequency_point(p_inf, amplitude)?;
    Ok(OnMesh {
        result: FrequencyPoint {
            p_inf: point.p_inf,
            omega_linear_hz: point.omega_linear_hz,
            omega_ratio: point.omega_ratio,
            omega_nl_hz: point.omega_nl_hz,
            omega_spread: point.omega_spread,
            basis_size: point.basis_size,
            coefficients: point.coefficients,
        },
        mesh: prepared.mesh,
    })
}

/// [`frequency_point`] for one job: prepares its own modal system
/// (`settings` as given, as a frequency point: `lco = false`, no continuation).
pub fn frequency_point_of(
    model: &ShellModel,
    flow: &Flow,
    c: &Conditions,
    settings: &NonlinearSettings,
) -> Result<OnMesh<FrequencyPoint>> {
    let settings = settings.with_kind(NonlinearKind::FrequencyPoint);
    let prepared = prepare(&WaveContext::new(model, c.n), flow, c, &settings)?;
    frequency_point(&prepared, c)
}
