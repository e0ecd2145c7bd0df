//! A branch of periodic orbits (`[nonlinear] lco = "continuation"`): the Hopf
//! point of the modal system in (0, `p_inf_max`], then periodic orbits by
//! pseudo-arclength continuation in p∞ (`nonlinear::orbits::continuation`), its
//! folds refined to the extremum of p∞ along the branch.
//!
//! With `companions` (the default) the basis holds sin nθ and sin 2nθ beside
//! the cos families and is O(2)-symmetric; `waves` asks for (`nonlinear::waves::branches`):
//!
//! ```text
//! standing    the branch of the reflection-fixed subspace (the cos families: the branch
//!             above, on operators with the sin rows dropped), each orbit's Floquet
//!             multipliers in the whole basis (companion perturbations included), its
//!             folds, branch points, period doublings and tori
//! travelling  relative equilibria f(y₀) = c G y₀ continued from the same Hopf point,
//!             stability from the rotating frame's eigenvalues, folds, branch points, tori
//! boundary    the lowest p∞ at which an orbit stable in the whole basis exists
//! ```
//!
//! Without companions the branch is the standing wave of the cos families
//! alone and its verdicts hold inside that subspace only.

use super::nonlinear::{NonlinearSettings, PreparedNonlinear};
use super::{AnalysisError, OnMesh, Result};
use crate::nonlinear::model::condensed::QuasiStaticAxisymmetric;
use crate::nonlinear::orbits::continuation::{
    BranchStop, ContinuationOptions, HopfType, PeriodicSolver, continue_branch,
    continue_branch_until, fold_point, hopf_point,
};
use crate::nonlinear::orbits::periodic::{PeriodicOrbit, PeriodicSystem};
use crate::nonlinear::waves::bifurcation::{Bifurcation, BifurcationKind, standing_wave_stability};
use crate::nonlinear::waves::branches::{
    BranchStability, StablePoint, Wave, lowest_stable, standing_in_full_basis_from,
    travelling_branch,
};
use crate::nonlinear::waves::symmetry::{FixedSubspace, O2Action, reflection_fixed_operators};
use crate::study::spec::ContinuationSpec;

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
    /// With companions: every wave's branch and the boundary (the fields
    /// above are then the standing wave's, or the travelling wave's when it
    /// is the only one asked for).
    pub waves: Option<Waves>,
}

/// The wave branches of a basis with companions and the nonlinear flutter
/// boundary (`branches`, `lowest_stable_lco` in the record).
#[derive(Debug, Clone, PartialEq)]
pub struct Waves {
    pub branches: Vec<WaveBranch>,
    /// The lowest p∞ of a limit cycle stable in the whole basis, or why
    /// there is none (the record's `note`).
    pub lowest_stable: std::result::Result<StablePoint, String>,
    /// The lowest stable limit cycle recomputed in a larger basis
    /// (`[nonlinear] basis_check`; `None`: not checked, or no stable cycle).
    pub check: Option<BasisCheck>,
}

/// The lowest stable limit cycle recomputed in a larger basis (`[nonlinear]
/// basis_check`, [`super::basis_check`]; the record's `lowest_stable_lco.basis_change`, `converged`, …).
#[derive(Debug, Clone, PartialEq)]
pub struct BasisCheck {
    /// The larger basis: axial, cos 2nθ and axisymmetric modes.
    pub basis: [usize; 3],
    /// The Legendre degree of its in-plane fields.
    pub inplane_degree: usize,
    /// Its lowest stable limit cycle near the job's (`None`: none found).
    pub lowest: Option<StablePoint>,
    /// |p' − p| / p, |A' − A| / A, |f' − f| / f (with `lowest`).
    pub basis_change: Option<f64>,
    pub amplitude_change: Option<f64>,
    pub frequency_change: Option<f64>,
    /// Why the cycle is not converged (empty: converged).
    pub unconverged: Vec<String>,
    /// What the check left out that does not bear on it (orbits above the
    /// lowest stable point that did not converge).
    pub notes: Vec<String>,
}

impl BasisCheck {
    pub fn converged(&self) -> bool {
        self.unconverged.is_empty()
    }
}

/// One wave's branch, or why it failed.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveBranch {
    pub wave: Wave,
    pub result: std::result::Result<WaveOrbits, String>,
}

/// The orbits of one wave from the Hopf point of the basis.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveOrbits {
    pub hopf_type: HopfType,
    /// Stability in the whole basis.
    pub orbits: Vec<WaveOrbit>,
    /// Sampled folds (index into `orbits`) and their refined orbits.
    pub folds: Vec<usize>,
    pub fold_points: Vec<std::result::Result<OrbitPoint, String>>,
    /// Located folds, branch points, period doublings and tori.
    pub bifurcations: Vec<Bifurcation>,
    /// Why the branch stopped short of its orbits or a bifurcation was not
    /// located (the record's `note` of the wave).
    pub notes: Vec<String>,
    /// Why the branch ended (`BranchEnd::as_str`; the record's `end`), when
    /// it was continued with a stop (`None`: to its orbit count).
    pub end: Option<&'static str>,
    /// A standing wave's orbits as solved on the reflection-fixed subspace
    /// (their Fourier series), for the basis check
    /// ([`super::basis_check`]); not written.
    pub solved: Option<Vec<PeriodicOrbit>>,
}

/// One orbit of a wave branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveOrbit {
    /// Its Floquet maximum and verdict are the whole basis'.
    pub point: OrbitPoint,
    /// Travelling wave: the pattern's angular speed dθ/dt (rad/s).
    pub wave_speed: Option<f64>,
    /// Standing wave: the largest |μ| within the reflection-fixed subspace
    /// (the verdict of a basis without companions).
    pub subspace_floquet_max: Option<f64>,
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

impl From<&crate::nonlinear::orbits::periodic::PeriodicOrbit> for OrbitPoint {
    fn from(o: &crate::nonlinear::orbits::periodic::PeriodicOrbit) -> Self {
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
            Some(o) => crate::nonlinear::orbits::continuation::HopfType::from_first_orbit(
                self.hopf_p_inf,
                o.p_inf,
            )
            .as_str(),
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
    if c.companions {
        return waves(prepared, opts);
    }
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
            waves: None,
        },
        mesh: prepared.mesh,
    })
}

/// The continuation options of a branch: with companions (the boundary),
/// each wave's branch ends at the limits of the spec ([`BranchStop`]).
pub(super) fn continuation_options(c: &ContinuationSpec) -> ContinuationOptions {
    let mut copts = ContinuationOptions {
        orbits: c.orbits,
        step: c.step,
        stop: c.companions.then_some(BranchStop {
            p_min: c.p_min,
            amplitude_max: c.amplitude_max,
        }),
        ..Default::default()
    };
    if c.shooting {
        copts.solver = PeriodicSolver::Shooting;
    }
    copts
}

/// [`branch`] with companions: the waves of `opts.continuation.waves` from
/// the Hopf point of the reflection-fixed subspace (that of the whole basis:
/// its linear part is two copies of the cos families'), and the boundary.
fn waves(prepared: &PreparedNonlinear, opts: &BranchOptions) -> Result<OnMesh<ContinuedBranch>> {
    let system = &prepared.system;
    let c = &opts.continuation;
    let copts = continuation_options(c);
    // The standing wave's orbits on operators without the sin rows (exact on
    // the subspace, at the cost of the cos basis); the whole basis for its
    // multipliers and for the travelling wave.
    let even_ops = reflection_fixed_operators(system);
    // The travelling wave on a condensed system of its own: no inner-solve
    // state shared with the standing wave's, so that each branch's numbers
    // do not depend on what the other computed before.
    let (full_q, even_q, travelling_q) = if c.quasi_static_axisymmetric {
        let q = |s| QuasiStaticAxisymmetric::new(s, opts.steps_per_period);
        (
            Some(q(system).map_err(AnalysisError::QuasiStatic)?),
            Some(q(&even_ops).map_err(AnalysisError::QuasiStatic)?),
            Some(q(system).map_err(AnalysisError::QuasiStatic)?),
        )
    } else {
        (None, None, None)
    };
    type Shared<'s> = &'s (dyn PeriodicSystem + Sync);
    let (full, even, action): (Shared<'_>, Shared<'_>, O2Action) = match (&full_q, &even_q) {
        (Some(f), Some(e)) => (f, e, O2Action::of_condensed(f)),
        _ => (system, &even_ops, O2Action::of_system(system)),
    };
    let sub = FixedSubspace::reflection_fixed(even, &action)?;
    let (p_c, omega) =
        hopf_point(&sub, opts.p_inf_max, 1e-10).map_err(AnalysisError::NoHopfPoint)?;
    let hopf_hz = omega / (2.0 * std::f64::consts::PI);
    // The two waves side by side when the pool has a thread to spare (one
    // job of a study, more threads): they share no mutable state, so their
    // numbers do not depend on it.
    let standing = || -> Result<Option<WaveBranch>> {
        if !c.waves.standing {
            return Ok(None);
        }
        // Each orbit's whole-basis multipliers as it is found: they decide
        // where the branch ends, and are kept for its bifurcations.
        let steps = crate::nonlinear::waves::branches::monodromy_steps(&sub, omega);
        let mut known = Vec::new();
        let (orbits, end) = continue_branch_until(&sub, p_c, omega, &copts, |o| {
            let st = standing_wave_stability(full, &sub, o, steps)?;
            let stable = st.stable;
            known.push(st);
            Ok(stable)
        })
        .map_err(|source| AnalysisError::Continuation { p_inf: p_c, source })?;
        let stopped = end.failure().map(str::to_string);
        let points: Vec<OrbitPoint> = orbits.iter().map(Into::into).collect();
        let subspace_orbits: Vec<PeriodicOrbit> = orbits.clone();
        let folds = ContinuedBranch::find_folds(&points);
        let refined: Vec<_> = folds
            .iter()
            .map(|&k| fold_point(&sub, &orbits, k, p_c, omega, &copts))
            .collect();
        let at_folds: Vec<_> = folds
            .iter()
            .zip(&refined)
            .filter_map(|(&k, r)| r.as_ref().ok().map(|o| (k, o.clone())))
            .collect();
        let sw =
            standing_in_full_basis_from(full, &sub, &orbits, known, &at_folds, p_c, omega, &copts)
                .map_err(|source| AnalysisError::Continuation { p_inf: p_c, source })?;
        let orbits = points
            .iter()
            .zip(&sw.stability)
            .map(|(o, st)| WaveOrbit {
                point: OrbitPoint {
                    floquet_max: st.floquet_max,
                    stable: st.stable,
                    ..*o
                },
                wave_speed: None,
                subspace_floquet_max: Some(o.floquet_max),
            })
            .collect();
        Ok(Some(WaveBranch {
            wave: Wave::Standing,
            result: Ok(WaveOrbits {
                hopf_type: HopfType::from_first_orbit(p_c, points[0].p_inf),
                orbits,
                folds,
                fold_points: refined
                    .into_iter()
                    .map(|r| r.map(|o| (&o).into()).map_err(|e| e.to_string()))
                    .collect(),
                bifurcations: sw.bifurcations,
                notes: stopped.into_iter().chain(sw.notes).collect(),
                end: copts.stop.map(|_| end.as_str()),
                solved: Some(subspace_orbits),
            }),
        }))
    };
    let travelling = || -> Option<WaveBranch> {
        if !c.waves.travelling {
            return None;
        }
        let tw: Shared<'_> = match &travelling_q {
            Some(q) => q,
            None => full,
        };
        let result = travelling_branch(tw, &action, p_c, omega, &copts)
            .map(|tw| {
                let orbits: Vec<WaveOrbit> = tw
                    .waves
                    .iter()
                    .map(|w| WaveOrbit {
                        point: OrbitPoint {
                            p_inf: w.p_inf,
                            amplitude: w.amplitude,
                            q_max: w.amplitude,
                            q_min: -w.amplitude,
                            lco_freq_hz: w.freq_hz(),
                            floquet_max: w.floquet_max,
                            stable: w.stable,
                            harmonics: None,
                        },
                        wave_speed: Some(w.wave_speed),
                        subspace_floquet_max: None,
                    })
                    .collect();
                let located: Vec<&Bifurcation> = tw
                    .bifurcations
                    .iter()
                    .filter(|b| b.kind == BifurcationKind::Fold)
                    .collect();
                WaveOrbits {
                    hopf_type: tw.hopf_type,
                    folds: located.iter().map(|b| b.orbit).collect(),
                    fold_points: located
                        .iter()
                        .map(|b| {
                            Ok(OrbitPoint {
                                p_inf: b.p_inf,
                                amplitude: b.amplitude,
                                q_max: b.amplitude,
                                q_min: -b.amplitude,
                                lco_freq_hz: b.freq_hz,
                                floquet_max: b.multiplier.norm(),
                                stable: false,
                                harmonics: None,
                            })
                        })
                        .collect(),
                    orbits,
                    bifurcations: tw.bifurcations.clone(),
                    notes: tw.notes.clone(),
                    end: copts.stop.map(|_| tw.end.as_str()),
                    solved: None,
                }
            })
            .map_err(|e| e.to_string());
        Some(WaveBranch {
            wave: Wave::Travelling,
            result,
        })
    };
    let (standing, travelling) = rayon::join(standing, travelling);
    let branches: Vec<WaveBranch> = standing?.into_iter().chain(travelling).collect();
    let lowest_stable = boundary(&branches, p_c, hopf_hz);
    // The top-level fields: the first wave's (the standing wave's when asked).
    let first = match &branches[0].result {
        Ok(b) => b,
        Err(e) => {
            return Err(AnalysisError::Continuation {
                p_inf: p_c,
                source: crate::Error::Other(format!("{} wave: {e}", branches[0].wave.as_str())),
            });
        }
    };
    let result = ContinuedBranch {
        hopf_p_inf: p_c,
        hopf_freq_hz: hopf_hz,
        basis_size: system.basis_size(),
        orbits: first.orbits.iter().map(|o| o.point).collect(),
        folds: first.folds.clone(),
        fold_points: first.fold_points.clone(),
        waves: Some(Waves {
            lowest_stable,
            branches,
            check: None,
        }),
    };
    Ok(OnMesh {
        result,
        mesh: prepared.mesh,
    })
}

/// The lowest stable limit cycle over the branches computed, or why there
/// is none.
fn boundary(
    branches: &[WaveBranch],
    p_c: f64,
    hopf_hz: f64,
) -> std::result::Result<StablePoint, String> {
    let ok: Vec<(Wave, &WaveOrbits)> = branches
        .iter()
        .filter_map(|b| b.result.as_ref().ok().map(|r| (b.wave, r)))
        .collect();
    let stability: Vec<BranchStability<'_>> = ok
        .iter()
        .map(|(wave, r)| BranchStability {
            wave: *wave,
            hopf: (p_c, hopf_hz, r.hopf_type),
            orbits: r
                .orbits
                .iter()
                .map(|o| {
                    (
                        o.point.p_inf,
                        o.point.amplitude,
                        o.point.lco_freq_hz,
                        o.point.stable,
                    )
                })
                .collect(),
            bifurcations: &r.bifurcations,
        })
        .collect();
    lowest_stable(&stability).ok_or_else(|| {
        let mut why: Vec<String> = ok
            .iter()
            .map(|(wave, r)| {
                let p = r.orbits.iter().map(|o| o.point.p_inf / p_c);
                let (lo, hi) = p.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                    (lo.min(x), hi.max(x))
                });
                // A branch that stopped short may have stable orbits beyond.
                let stopped = r.notes.iter().any(|n| n.contains("continuation:"));
                format!(
                    "no {} orbit stable in the whole basis ({} orbits, p/p_c {lo:.4} to \
                     {hi:.4}{})",
                    wave.as_str(),
                    r.orbits.len(),
                    if stopped {
                        "; the branch stopped short, its note says where"
                    } else {
                        ""
                    }
                )
            })
            .collect();
        why.extend(branches.iter().filter_map(|b| {
            b.result
                .as_ref()
                .err()
                .map(|e| format!("{} wave failed: {e}", b.wave.as_str()))
        }));
        why.join("; ")
    })
}
