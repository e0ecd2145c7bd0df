//! The nonlinear flutter boundary checked in a larger basis (`[nonlinear]
//! basis_check`, on by default with companions): the lowest stable limit
//! cycle of a job recomputed in a basis enlarged in each of its three
//! truncated directions, started from the job's own orbits.
//!
//! ```text
//! basis       N_x axial, N_2 cos 2nθ, N_0 axisymmetric modes  →  N_x + 4, N_2 + 1, N_0 + 10;
//!             the in-plane fields' Legendre degree D → D + 14 (the rule
//!             N_x + N_0 of `InplaneBasis::degree_for`, at most 60)
//! standing    the job's standing orbits from two before the lowest stable point to one past
//!             the end of its stable stretch (at most 12), each padded into the larger basis
//!             (the new modes at zero) and solved there at its own q_lead(0)/h, p∞ free
//!             (harmonic balance); their multipliers in the whole larger basis, the folds
//!             among them refined, the change of stability at the stretch's lower end
//!             located; where none of them is stable, the midpoints too
//! travelling  the travelling branch of the larger basis from its Hopf point (relative
//!             equilibria: a few % of a job)
//! Hopf point  (a supercritical wave whose first orbits are stable) the larger basis' Hopf
//!             point, and its first orbits' stability
//! change      basis_change = |p' − p| / p,  amplitude_change = |A' − A| / A,
//!             frequency_change = |f' − f| / f   (primed: the larger basis)
//! converged   basis_change ≤ basis_tolerance, the same wave, and the larger basis' lowest
//!             stable point inside the stretch computed (not at its first orbit, where it
//!             may lie lower still)
//! ```
//!
//! The cost is a short stretch of orbits, not a branch from the Hopf point:
//! about one job's (the larger basis costs ~2–3× an orbit, the stretch is
//! a fraction of the branch).

use super::branch::{
    BasisCheck, BranchOptions, ContinuedBranch, WaveOrbits, branch, continuation_options,
};
use super::nonlinear::{NonlinearKind, NonlinearSettings, PreparedNonlinear, prepare};
use super::{AnalysisError, Conditions, OnMesh, Result, ShellModel, WaveContext};
use crate::nonlinear::model::condensed::QuasiStaticAxisymmetric;
use crate::nonlinear::orbits::continuation::{
    ContinuationOptions, HopfType, continue_branch_until, fold_point, hopf_point,
    orbit_with_amplitude_near,
};
use crate::nonlinear::orbits::fourier::FourierSeries;
use crate::nonlinear::orbits::periodic::{PeriodicOrbit, PeriodicSystem};
use crate::nonlinear::waves::bifurcation::{
    Bifurcation, BifurcationKind, StandingWaveStability, standing_wave_bifurcations,
    standing_wave_stability,
};
use crate::nonlinear::waves::branches::{
    BranchStability, StablePoint, Wave, lowest_stable, monodromy_steps, travelling_branch,
};
use crate::nonlinear::waves::symmetry::{FixedSubspace, O2Action, reflection_fixed_operators};
use crate::nonlinear::{NonlinearModalSystem, Trig};
use crate::study::spec::Flow;
use crate::study::spec::NonlinearOptions;

/// Axial modes, cos 2nθ modes and axisymmetric modes the check adds.
pub const ENLARGED_BY: [usize; 3] = [4, 1, 10];

/// Orbits of the standing stretch recomputed, at most.
const STRETCH_MAX: usize = 12;

/// The basis of the check: [`ENLARGED_BY`] more modes of each truncated
/// family than `nl` (a family without its own count has `axial_modes`).
pub fn enlarged(nl: &NonlinearOptions) -> NonlinearOptions {
    let [ax, dbl, axi] = basis_of(nl);
    NonlinearOptions {
        axial_modes: ax + ENLARGED_BY[0],
        double_modes: Some(dbl + ENLARGED_BY[1]),
        axisymmetric_modes: Some(axi + ENLARGED_BY[2]),
        // The in-plane fields grow with the products they hold (an explicit
        // degree by as much as the rule's would).
        inplane_degree: nl.inplane_degree.map(|d| {
            (d + ENLARGED_BY[0] + ENLARGED_BY[2]).min(crate::nonlinear::InplaneBasis::MAX_DEGREE)
        }),
        ..*nl
    }
}

/// Axial, cos 2nθ and axisymmetric modes of `nl`'s basis.
pub fn basis_of(nl: &NonlinearOptions) -> [usize; 3] {
    [
        nl.axial_modes,
        nl.double_modes.unwrap_or(nl.axial_modes),
        nl.axisymmetric_modes.unwrap_or(nl.axial_modes),
    ]
}

/// `branch` with its lowest stable limit cycle checked in the larger basis
/// (when `[nonlinear] basis_check` asks and there is one), that basis
/// prepared by `prepare` from [`enlarged`] settings.
pub fn checked(
    mut branch: OnMesh<ContinuedBranch>,
    prepared: &PreparedNonlinear,
    opts: &BranchOptions,
    settings: &NonlinearSettings,
    prepare: impl FnOnce(&NonlinearSettings) -> Result<PreparedNonlinear>,
) -> OnMesh<ContinuedBranch> {
    let Some(tolerance) = opts.continuation.basis_check else {
        return branch;
    };
    let has_lowest = branch
        .result
        .waves
        .as_ref()
        .is_some_and(|w| w.lowest_stable.is_ok());
    if !has_lowest {
        return branch;
    }
    let big = NonlinearSettings {
        nonlinear: enlarged(&settings.nonlinear),
        ..*settings
    };
    let result = check(
        prepare(&big),
        (basis_of(&big.nonlinear), big.nonlinear.inplane_degree()),
        opts,
        &branch.result,
        &prepared.system,
        tolerance,
    );
    if let Some(w) = branch.result.waves.as_mut() {
        w.check = result;
    }
    branch
}

/// The check of `small`'s lowest stable limit cycle in the larger basis
/// `big` (prepared from [`enlarged`] settings), against `tolerance`;
/// `None` when `small` has none. A check that fails is unconverged with its
/// reason.
pub fn check(
    big: std::result::Result<PreparedNonlinear, AnalysisError>,
    (basis, inplane_degree): ([usize; 3], usize),
    opts: &BranchOptions,
    small: &ContinuedBranch,
    small_system: &NonlinearModalSystem,
    tolerance: f64,
) -> Option<BasisCheck> {
    let waves = small.waves.as_ref()?;
    let lowest = *waves.lowest_stable.as_ref().ok()?;
    let found = big.and_then(|big| {
        let r = recompute(
            &big.system,
            opts,
            small,
            small_system,
            waves
                .branches
                .iter()
                .find(|b| b.wave == Wave::Standing)
                .and_then(|b| b.result.as_ref().ok()),
            &lowest,
        )?;
        if r.stretch_failed {
            own_standing_branch(&big, opts, r)
        } else {
            Ok(r)
        }
    });
    let mut unconverged = Vec::new();
    let mut notes = Vec::new();
    let (mut point, mut changes) = (None, [None; 3]);
    match found {
        Err(e) => unconverged.push(format!("the check in the larger basis failed: {e}")),
        Ok(Recomputed {
            lowest: None, why, ..
        }) => unconverged.extend(why),
        Ok(Recomputed {
            lowest: Some(p),
            why,
            notes: n,
            ..
        }) => {
            notes = n;
            let rel = |a: f64, b: f64| ((a - b) / b).abs();
            let c = rel(p.p_inf, lowest.p_inf);
            changes = [
                Some(c),
                (lowest.amplitude > 0.0).then(|| rel(p.amplitude, lowest.amplitude)),
                Some(rel(p.freq_hz, lowest.freq_hz)),
            ];
            if !(c <= tolerance) {
                unconverged.push(format!(
                    "p_inf moves by {c:.2e} (relative) in the larger basis ({:.6} psi), above \
                     basis_tolerance {tolerance:.1e}",
                    p.p_inf
                ));
            }
            if p.wave != lowest.wave {
                unconverged.push(format!(
                    "the lowest stable cycle of the larger basis is a {} wave",
                    p.wave.as_str()
                ));
            }
            unconverged.extend(why);
            point = Some(p);
        }
    }
    Some(BasisCheck {
        basis,
        inplane_degree,
        lowest: point,
        basis_change: changes[0],
        amplitude_change: changes[1],
        frequency_change: changes[2],
        unconverged,
        notes,
    })
}

/// The larger basis' lowest stable point near the job's, and what makes it
/// uncertain (a reason each).
struct Recomputed {
    lowest: Option<StablePoint>,
    why: Vec<String>,
    /// What the check left out without doubt on its result.
    notes: Vec<String>,
    /// Fewer than three of the stretch's orbits converged in the larger
    /// basis from the job's (their padded series too far from the larger
    /// basis' orbits of the same amplitude): the stretch says nothing.
    stretch_failed: bool,
}

/// The larger basis' own standing branch from its Hopf point, continued as
/// the job's was (its stop rules, its multipliers in the whole larger
/// basis), and its lowest stable cycle: the check where the job's stretch
/// does not converge there (`stretch`'s reasons become notes). About the
/// job's standing wave in the larger basis, 2–3× its cost.
fn own_standing_branch(
    big: &PreparedNonlinear,
    opts: &BranchOptions,
    stretch: Recomputed,
) -> Result<Recomputed> {
    let mut standing = opts.clone();
    standing.continuation.waves.travelling = false;
    standing.continuation.waves.standing = true;
    let b = branch(big, &standing)?;
    let Some(w) = b.result.waves.as_ref() else {
        return Ok(stretch);
    };
    let orbits = w
        .branches
        .iter()
        .find(|b| b.wave == Wave::Standing)
        .and_then(|b| b.result.as_ref().ok());
    let how = match orbits {
        Some(o) => format!(
            "{} orbits up to A/h {:.3}, ending {}",
            o.orbits.len(),
            o.orbits
                .iter()
                .map(|x| x.point.amplitude)
                .fold(0.0, f64::max),
            o.end.unwrap_or("at its orbit budget")
        ),
        None => "no orbits".into(),
    };
    let note = format!(
        "the job's stretch did not converge in the larger basis ({}); its own standing branch \
         from its Hopf point instead: {how}",
        stretch.why.join("; ")
    );
    Ok(match &w.lowest_stable {
        Ok(p) => Recomputed {
            lowest: Some(*p),
            why: Vec::new(),
            notes: vec![note],
            stretch_failed: false,
        },
        Err(e) => Recomputed {
            lowest: None,
            why: vec![format!("{note}: {e}")],
            notes: Vec::new(),
            stretch_failed: false,
        },
    })
}

/// [`check`]'s recomputation (module docs).
fn recompute(
    big: &NonlinearModalSystem,
    opts: &BranchOptions,
    small: &ContinuedBranch,
    small_system: &NonlinearModalSystem,
    standing: Option<&WaveOrbits>,
    lowest: &StablePoint,
) -> Result<Recomputed> {
    let c = &opts.continuation;
    let copts = continuation_options(c);
    let even_ops = reflection_fixed_operators(big);
    let (full_q, even_q) = if c.quasi_static_axisymmetric {
        let q = |s| QuasiStaticAxisymmetric::new(s, opts.steps_per_period);
        (
            Some(q(big).map_err(AnalysisError::QuasiStatic)?),
            Some(q(&even_ops).map_err(AnalysisError::QuasiStatic)?),
        )
    } else {
        (None, None)
    };
    let (full, even, action): (&dyn PeriodicSystem, &dyn PeriodicSystem, O2Action) =
        match (&full_q, &even_q) {
            (Some(f), Some(e)) => (f, e, O2Action::of_condensed(f)),
            _ => (big, &even_ops, O2Action::of_system(big)),
        };
    let sub = FixedSubspace::reflection_fixed(even, &action)?;
    let (p_c, omega) =
        hopf_point(&sub, opts.p_inf_max, 1e-10).map_err(AnalysisError::NoHopfPoint)?;
    let hopf_hz = omega / (2.0 * std::f64::consts::PI);
    let fail = |source| AnalysisError::Continuation { p_inf: p_c, source };
    let steps = monodromy_steps(&sub, omega);
    if lowest.amplitude == 0.0 {
        // The Hopf point itself: its first orbits stable in the larger basis too.
        let first = ContinuationOptions {
            orbits: 2,
            stop: None,
            ..copts
        };
        let (orbits, _) = match lowest.wave {
            Wave::Standing => continue_branch_until(&sub, p_c, omega, &first, |_| Ok(true)),
            Wave::Travelling => {
                return travelling(full, &action, p_c, omega, hopf_hz, &copts);
            }
        }
        .map_err(fail)?;
        let st = standing_wave_stability(full, &sub, &orbits[0], steps).map_err(fail)?;
        let supercritical = HopfType::from_first_orbit(p_c, orbits[0].p_inf);
        return Ok(if st.stable && supercritical == HopfType::Supercritical {
            Recomputed {
                stretch_failed: false,
                lowest: Some(StablePoint {
                    p_inf: p_c,
                    wave: Wave::Standing,
                    amplitude: 0.0,
                    freq_hz: hopf_hz,
                }),
                why: Vec::new(),
                notes: Vec::new(),
            }
        } else {
            Recomputed {
                stretch_failed: false,
                lowest: None,
                why: vec![format!(
                    "the Hopf point of the larger basis ({p_c:.6} psi) is {} and its first \
                     orbit {}",
                    supercritical.as_str(),
                    if st.stable { "stable" } else { "unstable" }
                )],
                notes: Vec::new(),
            }
        });
    }
    if lowest.wave == Wave::Travelling {
        return travelling(full, &action, p_c, omega, hopf_hz, &copts);
    }
    let Some(orbits) = standing.and_then(|s| s.solved.as_deref()) else {
        return Err(AnalysisError::Kernel(crate::Error::Other(
            "the standing wave's orbits were not kept".into(),
        )));
    };
    let stable: Vec<bool> = standing
        .map(|s| s.orbits.iter().map(|o| o.point.stable).collect())
        .unwrap_or_default();
    let map = coordinate_map(small_system, big, c.quasi_static_axisymmetric)?;
    let stretch = stretch(orbits, &stable, lowest, small.hopf_p_inf);
    let mut solved: Vec<(f64, PeriodicOrbit, StandingWaveStability)> = Vec::new();
    let nb = sub.coordinates();
    let attempt = |guess: &PeriodicOrbit, a: f64| {
        let b = orbit_with_amplitude_near(&sub, guess, a, p_c, omega, &copts)?;
        let st = standing_wave_stability(full, &sub, &b, steps)?;
        Ok::<_, crate::Error>((a, b, st))
    };
    let h = sub.length_scale();
    let a_of = |o: &PeriodicOrbit| o.y0[sub.lead()] / h;
    let taken = &orbits[stretch];
    // Each orbit from the padded job orbit plus the larger basis' correction
    // of the one before (the bases differ smoothly along the branch), else
    // from the padded orbit alone; one that converges from neither is left
    // out (with its position in the stretch, for `notes`).
    let mut skipped: Vec<(usize, String)> = Vec::new();
    let mut last: Option<(PeriodicOrbit, PeriodicOrbit)> = None;
    for (k, o) in taken.iter().enumerate() {
        let pad = padded(o, &map, nb);
        let carried = last.as_ref().map(|(pp, pb)| shifted(&pad, pp, pb));
        let found = match carried.map(|g| attempt(&g, a_of(o))) {
            Some(Ok(x)) => Ok(x),
            _ => attempt(&pad, a_of(o)),
        };
        match found {
            Ok(x) => {
                last = Some((pad, x.1.clone()));
                solved.push(x);
            }
            Err(e) => skipped.push((k, format!("its orbit of A/h {:.4}: {e}", o.amplitude))),
        }
    }
    // A stable window narrower than the job's sampling: the midpoints too
    // (each from the larger basis' orbit before it), in branch order.
    if !solved.is_empty() && !solved.iter().any(|s| s.2.stable) {
        let mut finer = Vec::with_capacity(2 * solved.len());
        let mut before: Option<(f64, PeriodicOrbit)> = None;
        for s in std::mem::take(&mut solved) {
            if let Some((a, o)) = &before {
                if let Ok(x) = attempt(o, 0.5 * (a + s.0)) {
                    finer.push(x);
                }
            }
            before = Some((s.0, s.1.clone()));
            finer.push(s);
        }
        solved = finer;
    }
    if solved.len() < 3 {
        return Ok(Recomputed {
            stretch_failed: true,
            lowest: None,
            why: std::iter::once(format!(
                "{} of the {} orbits of the stretch converged in the larger basis",
                solved.len(),
                taken.len()
            ))
            .chain(skipped.into_iter().map(|s| s.1))
            .collect(),
            notes: Vec::new(),
        });
    }
    let branch: Vec<PeriodicOrbit> = solved.iter().map(|s| s.1.clone()).collect();
    let stability: Vec<StandingWaveStability> = solved.iter().map(|s| s.2.clone()).collect();
    let points: Vec<super::branch::OrbitPoint> = branch.iter().map(Into::into).collect();
    let mut bifurcations: Vec<Bifurcation> = Vec::new();
    let mut why = Vec::new();
    let mut notes = Vec::new();
    // Folds next to a stable orbit, refined. One that cannot be refined
    // (p∞ flat to the correctors' tolerance across its three orbits, the
    // parabola through them noise) stands by its sampled orbits when their
    // p∞ agree within a tenth of the tolerance: the lowest stable orbit is
    // then within that of the fold.
    let tolerance = c
        .basis_check
        .unwrap_or(crate::study::spec::NONLINEAR_BASIS_TOLERANCE);
    for k in ContinuedBranch::find_folds(&points) {
        if !(stability[k - 1].stable || stability[k + 1].stable) {
            continue;
        }
        match fold_point(&sub, &branch, k, p_c, omega, &copts) {
            Ok(o) => bifurcations.push(Bifurcation {
                kind: BifurcationKind::Fold,
                orbit: k,
                p_inf: o.p_inf,
                amplitude: o.amplitude,
                freq_hz: o.freq_hz(),
                multiplier: num_complex::Complex64::new(1.0, 0.0),
            }),
            Err(e) => {
                let p = [k - 1, k, k + 1].map(|i| points[i].p_inf);
                let low = p.iter().copied().fold(f64::INFINITY, f64::min);
                let spread = (p.iter().copied().fold(0.0, f64::max) - low) / low;
                let msg = format!(
                    "the fold near orbit {k} of the stretch not refined ({e}); the p_inf of its \
                     three orbits lie within {spread:.1e} of each other"
                );
                if spread <= 0.1 * tolerance {
                    notes.push(format!("{msg}: the sampled orbits stand for it"));
                } else {
                    why.push(msg);
                }
            }
        }
    }
    // The change of stability that bounds the lowest stable orbit from below.
    let candidate = |b: &[Bifurcation]| {
        points
            .iter()
            .zip(&stability)
            .filter(|(_, s)| s.stable)
            .map(|(o, _)| o.p_inf)
            .chain(b.iter().map(|f| f.p_inf))
            .fold(f64::INFINITY, f64::min)
    };
    for k in 0..branch.len().saturating_sub(1) {
        let (a, b) = (stability[k].stable, stability[k + 1].stable);
        let folded = bifurcations
            .iter()
            .any(|f| f.orbit == k || f.orbit == k + 1);
        if a == b
            || folded
            || !(points[k].p_inf.min(points[k + 1].p_inf) < candidate(&bifurcations))
        {
            continue;
        }
        let located = standing_wave_bifurcations(
            full,
            &sub,
            &branch[k..=k + 1],
            &stability[k..=k + 1],
            p_c,
            omega,
            steps,
            &copts,
        )
        .map_err(fail)?;
        why.extend(located.failed);
        bifurcations.extend(located.bifurcations.into_iter().map(|mut f| {
            f.orbit += k;
            f
        }));
    }
    bifurcations.sort_by_key(|b| b.orbit);
    // The stretch does not start at the Hopf point: its type is not offered
    // (a Hopf point checks above).
    let found = lowest_stable(&[BranchStability {
        wave: Wave::Standing,
        hopf: (p_c, hopf_hz, HopfType::Subcritical),
        orbits: points
            .iter()
            .zip(&stability)
            .map(|(o, s)| (o.p_inf, o.amplitude, o.lco_freq_hz, s.stable))
            .collect(),
        bifurcations: &bifurcations,
    }]);
    match found {
        None => why.push(format!(
            "no standing orbit stable in the larger basis among {} of A/h {:.3} to {:.3} \
             (p/p_c {:.4} to {:.4})",
            points.len(),
            points
                .iter()
                .map(|o| o.amplitude)
                .fold(f64::INFINITY, f64::min),
            points.iter().map(|o| o.amplitude).fold(0.0, f64::max),
            points
                .iter()
                .map(|o| o.p_inf / p_c)
                .fold(f64::INFINITY, f64::min),
            points.iter().map(|o| o.p_inf / p_c).fold(0.0, f64::max),
        )),
        Some(_) if stability[0].stable => why.push(
            "the stretch's first orbit is stable in the larger basis: its lowest stable cycle \
             may lie below the stretch"
                .into(),
        ),
        Some(_) => {}
    }
    // An orbit left out below the lowest stable point found could hide a
    // lower one; above it, it is a note.
    for (k, e) in skipped {
        let msg = format!("orbit {k} of the stretch not recomputed: {e}");
        match found {
            Some(f) if taken[k].p_inf > f.p_inf => notes.push(msg),
            _ => why.push(msg),
        }
    }
    Ok(Recomputed {
        stretch_failed: false,
        lowest: found,
        why,
        notes,
    })
}

/// The larger basis' travelling branch from its Hopf point and its lowest
/// stable point.
fn travelling(
    full: &dyn PeriodicSystem,
    action: &O2Action,
    p_c: f64,
    omega: f64,
    hopf_hz: f64,
    copts: &ContinuationOptions,
) -> Result<Recomputed> {
    let tw = travelling_branch(full, action, p_c, omega, copts)
        .map_err(|source| AnalysisError::Continuation { p_inf: p_c, source })?;
    let found = lowest_stable(&[BranchStability {
        wave: Wave::Travelling,
        hopf: (p_c, hopf_hz, tw.hopf_type),
        orbits: tw
            .waves
            .iter()
            .map(|w| (w.p_inf, w.amplitude, w.freq_hz(), w.stable))
            .collect(),
        bifurcations: &tw.bifurcations,
    }]);
    let why = if found.is_none() {
        vec![format!(
            "no travelling wave stable in the larger basis ({} waves, ended: {})",
            tw.waves.len(),
            tw.end.as_str()
        )]
    } else {
        Vec::new()
    };
    Ok(Recomputed {
        stretch_failed: false,
        lowest: found,
        why,
        notes: Vec::new(),
    })
}

/// The job's standing orbits the check recomputes: from two before the one
/// nearest the lowest stable point to one past the end of the stable
/// stretch there (at most [`STRETCH_MAX`]).
fn stretch(
    orbits: &[PeriodicOrbit],
    stable: &[bool],
    lowest: &StablePoint,
    p_c: f64,
) -> std::ops::Range<usize> {
    let distance =
        |o: &PeriodicOrbit| ((o.p_inf - lowest.p_inf) / p_c).hypot(o.amplitude - lowest.amplitude);
    let j = (0..orbits.len())
        .min_by(|&a, &b| distance(&orbits[a]).total_cmp(&distance(&orbits[b])))
        .unwrap_or(0);
    let lo = j.saturating_sub(2);
    // Past the stable stretch from j: the first unstable orbit after a stable one.
    let mut hi = j;
    let mut seen = false;
    while hi + 1 < orbits.len() && hi + 1 - lo < STRETCH_MAX {
        hi += 1;
        let s = stable.get(hi).copied().unwrap_or(false);
        if s {
            seen = true;
        } else if seen {
            break;
        }
    }
    lo..hi + 1
}

/// Where each coordinate of the job's standing subspace lies in the larger
/// basis' (by family, factor and axial index: the modes of a family are the
/// same lowest radial modes of n in both, normalised alike).
fn coordinate_map(
    small: &NonlinearModalSystem,
    big: &NonlinearModalSystem,
    condensed: bool,
) -> Result<Vec<usize>> {
    let modes = |s: &NonlinearModalSystem| -> Vec<(usize, Trig, usize)> {
        let dynamic: Vec<usize> = (0..s.basis_size())
            .filter(|&i| !condensed || s.basis[i].n != 0)
            .collect();
        let action = O2Action::of_system(s);
        let even = action.even();
        // The subspace keeps the reflection-fixed coordinates of the
        // dynamic ones, in order.
        dynamic
            .into_iter()
            .filter(|i| even.contains(i))
            .map(|i| (s.basis[i].n, s.basis[i].trig, s.basis[i].axial))
            .collect()
    };
    let (a, b) = (modes(small), modes(big));
    a.iter()
        .map(|m| {
            b.iter().position(|x| x == m).ok_or_else(|| {
                AnalysisError::Kernel(crate::Error::Other(format!(
                    "the larger basis has no mode n = {}, {:?}, axial {}",
                    m.0, m.1, m.2
                )))
            })
        })
        .collect()
}

/// `pad + (big − before)`: the padded orbit `pad` carried by the larger
/// basis' correction of the orbit before it (`before` padded, `big` solved).
fn shifted(pad: &PeriodicOrbit, before: &PeriodicOrbit, big: &PeriodicOrbit) -> PeriodicOrbit {
    let series = match (&pad.series, &before.series, &big.series) {
        (Some(a), Some(b), Some(c)) => {
            let h = a.harmonics.max(b.harmonics).max(c.harmonics);
            let (a, b, c) = (a.resized(h), b.resized(h), c.resized(h));
            let mut s = a.clone();
            for (v, (x, y)) in s.coef.iter_mut().zip(b.coef.iter().zip(&c.coef)) {
                *v += y - x;
            }
            Some(s)
        }
        _ => pad.series.clone(),
    };
    PeriodicOrbit {
        y0: pad
            .y0
            .iter()
            .zip(before.y0.iter().zip(&big.y0))
            .map(|(p, (x, y))| p + y - x)
            .collect(),
        series,
        period: pad.period + big.period - before.period,
        p_inf: pad.p_inf + big.p_inf - before.p_inf,
        ..pad.clone()
    }
}

/// The orbit `o` of the job's subspace in the larger one's coordinates
/// (`map`), its new coordinates at zero: a start for the harmonic balance.
fn padded(o: &PeriodicOrbit, map: &[usize], big: usize) -> PeriodicOrbit {
    let n = map.len();
    let mut y0 = vec![0.0; 2 * big];
    for (i, &j) in map.iter().enumerate() {
        y0[j] = o.y0[i];
        y0[big + j] = o.y0[n + i];
    }
    let series = o.series.as_ref().map(|s| {
        let mut t = FourierSeries::zeros(big, s.harmonics);
        for b in 0..2 * s.harmonics + 1 {
            for (i, &j) in map.iter().enumerate() {
                t.coef[b * big + j] = s.coef[b * n + i];
            }
        }
        t
    });
    PeriodicOrbit {
        y0,
        series,
        ..o.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn orbit(p: f64, a: f64, coordinates: usize) -> PeriodicOrbit {
        let mut series = FourierSeries::zeros(coordinates, 2);
        for (k, v) in series.coef.iter_mut().enumerate() {
            *v = a * (k + 1) as f64;
        }
        PeriodicOrbit {
            p_inf: p,
            y0: (0..2 * coordinates).map(|k| a + k as f64).collect(),
            period: 0.004,
            amplitude: a,
            q_max: a,
            q_min: -a,
            floquet_max: 1.0,
            stable: false,
            iterations: 3,
            harmonics: 2,
            series: Some(series),
            monodromy: None,
        }
    }

    #[test]
    fn the_larger_basis_adds_modes_in_every_truncated_direction() {
        let nl = NonlinearOptions {
            axial_modes: 12,
            double_modes: Some(2),
            axisymmetric_modes: Some(20),
            ..Default::default()
        };
        assert_eq!(basis_of(&enlarged(&nl)), [16, 3, 30]);
        // A family without its own count has the axial modes'.
        let nl = NonlinearOptions {
            axial_modes: 3,
            ..Default::default()
        };
        assert_eq!(basis_of(&nl), [3, 3, 3]);
        assert_eq!(basis_of(&enlarged(&nl)), [7, 4, 13]);
    }

    /// Padding places every coordinate, q and q̇ and each Fourier block,
    /// where the map says, the new ones at zero; carrying a correction adds
    /// it exactly.
    #[test]
    fn padding_keeps_each_coefficient_in_its_mode() {
        let o = orbit(0.5, 1.5, 2);
        let map = [0, 3];
        let p = padded(&o, &map, 5);
        assert_eq!(p.y0.len(), 10);
        for (i, &j) in map.iter().enumerate() {
            assert_eq!(p.y0[j], o.y0[i]);
            assert_eq!(p.y0[5 + j], o.y0[2 + i]);
        }
        for j in [1, 2, 4] {
            assert_eq!((p.y0[j], p.y0[5 + j]), (0.0, 0.0));
        }
        let (s, t) = (o.series.as_ref().unwrap(), p.series.as_ref().unwrap());
        assert_eq!((t.coordinates, t.harmonics), (5, 2));
        for b in 0..5 {
            for (i, &j) in map.iter().enumerate() {
                assert_eq!(t.coef[b * 5 + j], s.coef[b * 2 + i]);
            }
            assert_eq!(t.coef[b * 5 + 1], 0.0);
        }
        let (p_inf, period) = (o.p_inf, o.period);
        assert_eq!((p.p_inf, p.period), (p_inf, period));
        // pad + (big − before) with big = before + δ gives pad + δ.
        let mut big = p.clone();
        big.p_inf += 0.01;
        big.y0[4] += 0.25;
        let c = shifted(&p, &p, &big);
        assert!((c.p_inf - (p_inf + 0.01)).abs() < 1e-15);
        assert!((c.y0[4] - 0.25).abs() < 1e-15);
        assert_eq!(c.y0[0], p.y0[0]);
    }

    /// The stretch runs from two orbits before the one nearest the lowest
    /// stable point to the first unstable one after its stable ones.
    #[test]
    fn the_stretch_brackets_the_lowest_stable_orbits() {
        let orbits: Vec<PeriodicOrbit> = (0..20)
            .map(|k| orbit(1.0 - 0.01 * k as f64, 0.1 * k as f64, 2))
            .collect();
        let mut stable = vec![false; 20];
        (8..12).for_each(|k| stable[k] = true);
        let lowest = StablePoint {
            p_inf: orbits[8].p_inf,
            wave: Wave::Standing,
            amplitude: orbits[8].amplitude,
            freq_hz: 250.0,
        };
        assert_eq!(stretch(&orbits, &stable, &lowest, 1.0), 6..13);
        // At most STRETCH_MAX orbits.
        (8..20).for_each(|k| stable[k] = true);
        let r = stretch(&orbits, &stable, &lowest, 1.0);
        assert_eq!((r.start, r.len()), (6, STRETCH_MAX));
    }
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
    let ctx = WaveContext::new(model, c.n);
    let prepared = prepare(&ctx, flow, c, &settings)?;
    let result = branch(&prepared, &opts)?;
    Ok(checked(result, &prepared, &opts, &settings, |s| {
        prepare(&ctx, flow, c, s)
    }))
}
