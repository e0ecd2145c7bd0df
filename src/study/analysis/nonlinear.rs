//! What the nonlinear analyses share: the nonlinear modal system of one
//! (n, pm, px, M) (its basis, modal tensors and step,
//! [`crate::nonlinear::NonlinearModalSystem`]) and, for jobs without a p∞
//! of their own, the linear flutter onset of that basis.

use super::flutter::kernel_flow;
use super::modes::MODES_KEPT;
use super::{Conditions, MeshUsed, Result, WaveContext};
use crate::nonlinear::NonlinearModalSystem;
use crate::study::spec::{Flow, FlutterOptions, NonlinearOptions};

/// The options of a nonlinear analysis: the study's `[nonlinear]` section
/// (its `lco` and `continuation` say which analysis) and the `[flutter]`
/// section, whose `p_inf_max` bounds the onset and Hopf searches and whose
/// `flutter_modes` is the basis of a frequency point's onset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NonlinearSettings {
    pub nonlinear: NonlinearOptions,
    pub flutter: FlutterOptions,
}

/// Which nonlinear analysis a modal system is built for: it sets the basis
/// (a branch has no companion family) and the onset's basis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NonlinearKind {
    FrequencyPoint,
    LimitCycle,
    Branch,
    /// The Hopf points of the basis (`lco = "hopf"`).
    Hopf,
}

impl NonlinearSettings {
    /// The analysis the `[nonlinear]` section asks for.
    pub fn kind(&self) -> NonlinearKind {
        match (self.nonlinear.continuation, self.nonlinear.lco) {
            (Some(_), _) => NonlinearKind::Branch,
            (None, true) => NonlinearKind::LimitCycle,
            (None, false) if self.nonlinear.hopf => NonlinearKind::Hopf,
            (None, false) => NonlinearKind::FrequencyPoint,
        }
    }

    /// The settings as `kind` (a branch keeps its continuation keys, or
    /// takes the default ones).
    pub fn with_kind(&self, kind: NonlinearKind) -> Self {
        let nl = self.nonlinear;
        let continuation = match kind {
            NonlinearKind::Branch => Some(nl.continuation.unwrap_or_default()),
            _ => None,
        };
        Self {
            nonlinear: NonlinearOptions {
                lco: kind == NonlinearKind::LimitCycle,
                continuation,
                hopf: kind == NonlinearKind::Hopf,
                ..nl
            },
            ..*self
        }
    }

    /// The kernel's options, with ζ of every basis mode.
    pub fn kernel_options(&self, damping_ratio: f64) -> crate::nonlinear::NonlinearOptions {
        let d = crate::nonlinear::NonlinearOptions::default();
        let nl = &self.nonlinear;
        // A continued branch without companions is the standing wave of the
        // cos families alone. With them (sin nθ and sin 2nθ) the basis is
        // O(2)-symmetric: the rotations of an orbit are orbits too, so the
        // standing wave is solved on the reflection-fixed subspace and the
        // travelling wave as a relative equilibrium (`branch`).
        // The Hopf points of `lco = "hopf"` are those of the whole companion
        // basis: what an imperfection splits.
        let companions = nl.continuation.is_none_or(|c| c.companions);
        let basis = crate::nonlinear::BasisSpec {
            axial_modes: nl.axial_modes,
            axisymmetric_modes: nl.axisymmetric_modes,
            double_modes: nl.double_modes,
            companion: companions && d.basis.companion,
            double_companion: (nl.continuation.is_some() || nl.hopf) && companions,
            ..d.basis
        };
        // A limit cycle's onset must come from the same basis as its dynamics
        // (a smaller basis can flutter below the 10-mode onset).
        let modes = if nl.lco || nl.continuation.is_some() || nl.hopf {
            basis.axial_modes
        } else {
            self.flutter.flutter_modes
        };
        crate::nonlinear::NonlinearOptions {
            basis,
            steps_per_period: Some(nl.steps_per_period),
            structure: crate::nonlinear::StructureOptions {
                model: nl.structure,
                inplane: crate::nonlinear::InplaneBasis::Legendre {
                    degree: nl.inplane_degree(),
                },
                ..Default::default()
            },
            start: Some(nl.start),
            damping_ratio,
            flutter: crate::solve::flutter::FlutterOptions {
                modes,
                p_inf_max: self.flutter.p_inf_max,
                ..Default::default()
            },
            ..d
        }
    }
}

/// The nonlinear modal system of one (n, pm, px, M), shared by every
/// amplitude and p∞ of it.
pub struct PreparedNonlinear {
    pub system: NonlinearModalSystem,
    /// Linear flutter onset of the basis, for jobs without their own p∞
    /// (`None` when the conditions give p∞, and for a continued branch or
    /// a Hopf job, which find their own Hopf points).
    pub onset: Option<Result<f64>>,
    pub mesh: MeshUsed,
}

impl PreparedNonlinear {
    /// The p∞ of a job: its own, or the onset of the basis.
    pub fn p_inf(&self, c: &Conditions) -> Result<f64> {
        match (c.p_inf, &self.onset) {
            (Some(p), _) => Ok(p),
            (None, Some(onset)) => onset.clone(),
            (None, None) => Err(super::AnalysisError::NoPInf),
        }
    }
}

/// Builds the modal system of (n, pm, px, M) on the model's mesh: the fixed
/// mesh, or under "auto" the mesh that converges the lowest in-vacuo
/// frequencies of n at the prestress (the basis' own; its modal tensors are
/// not refined). ζ is the model's first: a nonlinear analysis takes one ζ
/// for every mode of its basis.
pub fn prepare(
    ctx: &WaveContext,
    flow: &Flow,
    c: &Conditions,
    settings: &NonlinearSettings,
) -> Result<PreparedNonlinear> {
    let prestress = c.prestress();
    let (_, _, sys) =
        ctx.on_mesh(|sys| Ok(((), sys.lowest_frequencies_hz(prestress, MODES_KEPT)?)))?;
    let flow = kernel_flow(flow, c)?;
    let opts = settings.kernel_options(ctx.model.damping_ratio(0));
    let system =
        NonlinearModalSystem::new(&sys, prestress, &flow, settings.nonlinear.model, &opts)?;
    let finds_own = settings.nonlinear.continuation.is_some() || settings.nonlinear.hopf;
    let onset = (c.p_inf.is_none() && !finds_own).then(|| {
        Ok(crate::nonlinear::linear_onset_damped(
            &sys,
            prestress,
            &flow,
            &opts.flutter,
            opts.damping_ratio,
        )?)
    });
    let mesh = MeshUsed {
        elements: sys.mesh.elements(),
        error: None,
        converged: true,
    };
    Ok(PreparedNonlinear {
        system,
        onset,
        mesh,
    })
}
