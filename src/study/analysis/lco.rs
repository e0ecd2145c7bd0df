//! A limit cycle by time simulation (`[nonlinear] lco = true`): the coupled
//! model from a small disturbance of the lead mode, integrated until its
//! envelope settles or diverges ([`crate::nonlinear::NonlinearModalSystem::limit_cycle`]).

use super::nonlinear::{NonlinearKind, NonlinearSettings, PreparedNonlinear, prepare};
use super::{Conditions, OnMesh, Result, ShellModel, WaveContext};
use crate::nonlinear::{LcoOptions, LimitCycle};
use crate::study::spec::Flow;

/// The limit cycle at the conditions' p∞ (or the onset of the basis), from
/// a disturbance of A/h = `amplitude` (default [`LcoOptions`]'s).
pub fn limit_cycle(prepared: &PreparedNonlinear, c: &Conditions) -> Result<OnMesh<LimitCycle>> {
    let p_inf = prepared.p_inf(c)?;
    let opts = LcoOptions {
        disturbance_over_h: c
            .amplitude
            .unwrap_or(LcoOptions::default().disturbance_over_h),
        ..Default::default()
    };
    Ok(OnMesh {
        result: prepared.system.limit_cycle(p_inf, &opts)?,
        mesh: prepared.mesh,
    })
}

/// [`limit_cycle`] for one job: prepares its own modal system (`settings`
/// as given, as a limit cycle: `lco = true`, no continuation).
pub fn limit_cycle_of(
    model: &ShellModel,
    flow: &Flow,
    c: &Conditions,
    settings: &NonlinearSettings,
) -> Result<OnMesh<LimitCycle>> {
    let settings = settings.with_kind(NonlinearKind::LimitCycle);
    let prepared = prepare(&WaveContext::new(model, c.n), flow, c, &settings)?;
    limit_cycle(&prepared, c)
}
