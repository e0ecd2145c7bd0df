//! A branch of periodic orbits (`[nonlinear] lco = "continuation"`): the Hopf
//! point of the modal system in (0, `p_inf_max`], then periodic orbits by
//! pseudo-arclength continuation in p∞ (`nonlinear::continuation`), its
//! folds refined to the extremum of p∞ along the branch.

use super::nonlinear::{NonlinearKind, NonlinearSettings, PreparedNonlinear, prepare};
use super::{AnalysisError, Conditions, OnMesh, Result, ShellModel, WaveContext};
use crate::nonlinear::condensed::QuasiStaticAxisymmetric;
use crate::nonlinear::continuation::{
    ContinuationOptions, PeriodicSolver, PeriodicSystem, continue_branch, fold_point, hopf_point,
};
use crate::study::spec::{ContinuationSpec, Flow};

/// The options of a branch: the `[nonlinear]` continuation keys and the
/// bounds the study's other sections give.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BranchOptions {
    pub continuation: ContinuationSpec,
    /// Upper end of the Hopf search (`[flutter] p_inf_max`).
    pub p_inf_max: f64,
    /// RK4 steps per shortest period (`[nonlinear] steps_per_period`): the
    /// step of the quasi-static condensation and of shooting.
    pub steps_per_period: usize,
}

impl BranchOptions {
    /// The branch options of nonlinear settings with a continuation.
    pub fn of(settings: &NonlinearSettings) -> Option<Self> {
        Some(Self {
            continuation: settings.nonlinear.continuation?,
            p_inf_max: settings.flutter.p_inf_max,
            steps_per_period: settings.nonlinear.steps_per_period,
        })
    }
}

/// One continued branch: the Hopf point of the basis and its orbits in
/// continuation order (`branch` in the record).
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuedBranch {
    /// Lowest p∞ where a pair of the linearised modal system crosses (psi).
    pub hopf_p_inf: f64,
    pub hopf_freq_hz: f64,
    pub basis_size: usize,
    pub orbits: Vec<OrbitPoint>,
    /// Indices into `orbits` where p∞ turns back along the branch.
    pub folds: Vec<usize>,
    /// The folds refined by `continuation::fold_point`, one per entry of
    /// `folds` (the reason where the refinement failed: the sampled orbit is
    /// written, with `refined: false` and `refine_error`); empty when not
    /// refined.
    pub fold_points: Vec<std::result::Result<OrbitPoint, String>>,
}

/// One periodic orbit of a branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitPoint {
    pub p_inf: f64,
    /// max |q_lead| / h over the orbit.
    pub amplitude: f64,
    /// max q_lead / h and min q_lead / h.
    pub q_max: f64,
    pub q_min: f64,
    pub lco_freq_hz: f64,
    /// Largest |μ| of the Floquet multipliers other than the trivial one.
    pub floquet_max: f64,
    pub stable: bool,
    /// Harmonics of the harmonic balance (`None`: shooting).
    pub harmonics: Option<usize>,
}

impl From<&crate::nonlinear::continuation::PeriodicOrbit> for OrbitPoint {
    fn from(o: &crate::nonlinear::continuation::PeriodicOrbit) -> Self {
        Self {
            p_inf: o.p_inf,
            amplitude: o.amplitude,
            q_max: o.q_max,
            q_min: o.q_min,
            lco_freq_hz: o.freq_hz(),
            floquet_max: o.floquet_max,
            stable: o.stable,
            harmonics: (o.harmonics > 0).then_some(o.harmonics),
        }
    }
}

impl ContinuedBranch {
    /// Where dp∞/ds changes sign between consecutive orbits (the kernel's fold).
    pub fn find_folds(orbits: &[OrbitPoint]) -> Vec<usize> {
        (1..orbits.len().saturating_sub(1))
            .filter(|&k| {
                let (a, b) = (
                    orbits[k].p_inf - orbits[k - 1].p_inf,
                    orbits[k + 1].p_inf - orbits[k].p_inf,
                );
                a * b < 0.0
            })
            .collect()
    }

    /// The small orbits near a Hopf point lie past a supercritical one
    /// (p > p_c, stable) and before a subcritical one (p < p_c, unstable):
    /// the side of the first orbit (normal form; Seydel §2.6), not its
    /// stability, which other unstable modes of the basis can spoil.
    pub fn hopf_type(&self) -> &'static str {
        match self.orbits.first() {
            Some(o) => {
                crate::nonlinear::continuation::HopfType::from_first_orbit(self.hopf_p_inf, o.p_inf)
                    .as_str()
            }
            None => "unknown",
        }
    }
}

/// The branch of the prepared system (built with a continuation: the
/// standing-wave basis, no onset). A missing Hopf point or a failed
/// corrector is the error. With `continuation_axisymmetric =
/// "quasi-static"` the branch is that of [`QuasiStaticAxisymmetric`] (its
/// step: `steps_per_period` per period of the fastest non-axisymmetric mode).
pub fn branch(
    prepared: &PreparedNonlinear,
    opts: &BranchOptions,
) -> Result<OnMesh<ContinuedBranch>> {
    let system = &prepared.system;
    let c = &opts.continuation;
    let condensed = if c.quasi_static_axisymmetric {
        Some(
            QuasiStaticAxisymmetric::new(system, opts.steps_per_period)
                .map_err(AnalysisError::QuasiStatic)?,
        )
    } else {
        None
    };
    let periodic: &dyn PeriodicSystem = match &condensed {
        Some(q) => q,
        None => system,
    };
    let (p_c, omega) =
        hopf_point(periodic, opts.p_inf_max, 1e-10).map_err(AnalysisError::NoHopfPoint)?;
    let mut copts = ContinuationOptions {
        orbits: c.orbits,
        step: c.step,
        ..Default::default()
    };
    if c.shooting {
        copts.solver = PeriodicSolver::Shooting;
    }
    let branch = continue_branch(periodic, p_c, omega, &copts)
        .map_err(|source| AnalysisError::Continuation { p_inf: p_c, source })?;
    let orbits: Vec<OrbitPoint> = branch.iter().map(Into::into).collect();
    let folds = ContinuedBranch::find_folds(&orbits);
    // Each sampled fold refined to the extremum of p along the branch; one
    // that does not settle keeps its sampled orbit (`refined: false`) and
    // says why (`refine_error`).
    let fold_points = folds
        .iter()
        .map(|&k| {
            fold_point(periodic, &branch, k, p_c, omega, &copts)
                .map(|o| (&o).into())
                .map_err(|e| e.to_string())
        })
        .collect();
    Ok(OnMesh {
        result: ContinuedBranch {
            hopf_p_inf: p_c,
            hopf_freq_hz: omega / (2.0 * std::f64::consts::PI),
            basis_size: system.basis_size(),
            folds,
            fold_points,
            orbits,
        },
        mesh: prepared.mesh,
    })
}

/// [`branch`] for one job: prepares its own modal system (`settings` as
/// given, continued: its `continuation`, or the default one).
pub fn branch_of(
    model: &ShellModel,
    flow: &Flow,
    c: &Conditions,
    settings: &NonlinearSettings,
) -> Result<OnMesh<ContinuedBranch>> {
    let settings = settings.with_kind(NonlinearKind::Branch);
    let opts = BranchOptions::of(&settings).expect("a continuation is set");
    branch(
        &prepare(&WaveContext::new(model, c.n), flow, c, &settings)?,
        &opts,
    )
}
