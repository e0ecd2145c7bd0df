//! Both wave branches of a shell with its companions, and the nonlinear
//! flutter boundary: the lowest p∞ at which a limit cycle stable in the
//! full basis exists.
//!
//! ```text
//! standing wave:   today's branch on the reflection-fixed subspace (cos families, n = 0),
//!                  Floquet multipliers in the full basis (bifurcation.rs), its folds refined
//! travelling wave: relative equilibria continued from the same Hopf point (travelling.rs)
//! boundary:        min p∞ over the orbits stable in the full basis of either branch and the
//!                  located bifurcations that end a stable stretch (the limit of its orbits)
//! ```
//!
//! Golubitsky, Stewart & Schaeffer vol. II ch. XVII: at the Hopf point of an
//! O(2)-symmetric system both waves are born; near onset at most one is
//! stable (Evensen & Olson, NASA TN D-4265, 1967, saw standing-wave flutter
//! of a shell turn into travelling-wave flutter).

use super::bifurcation::{
    Bifurcation, BifurcationKind, StandingWaveStability, standing_wave_bifurcations,
    standing_wave_stability, travelling_wave_bifurcations,
};
use super::continuation::{ContinuationOptions, HopfType, PeriodicOrbit};
use super::periodic::PeriodicSystem;
use super::symmetry::{FixedSubspace, O2Action};
use super::travelling::{TravellingWave, WaveProblem};
use crate::error::Result;
use std::f64::consts::PI;

/// The wave of a branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wave {
    /// A fixed nodal pattern (the reflection-fixed subspace's orbits).
    Standing,
    /// The pattern rotating round the shell (relative equilibria).
    Travelling,
}

impl Wave {
    pub fn as_str(self) -> &'static str {
        match self {
            Wave::Standing => "standing",
            Wave::Travelling => "travelling",
        }
    }
}

impl std::str::FromStr for Wave {
    type Err = ();
    fn from_str(s: &str) -> std::result::Result<Self, ()> {
        match s {
            "standing" => Ok(Wave::Standing),
            "travelling" => Ok(Wave::Travelling),
            _ => Err(()),
        }
    }
}

/// RK4 steps of a branch's monodromies: a Hopf period in steps of the
/// system's time step, at least 50 (the continuation's).
pub fn monodromy_steps<S: PeriodicSystem + ?Sized>(s: &S, omega: f64) -> usize {
    ((2.0 * PI / omega / s.time_step()).ceil() as usize).max(50)
}

/// The standing-wave branch's multipliers in the full basis, orbit by orbit,
/// and its bifurcations: the folds (the refined fold orbits `folds`, each
/// with the index of its sampled orbit) and the branch points, period
/// doublings and tori located between orbits.
#[allow(clippy::too_many_arguments)]
pub fn standing_in_full_basis<S: PeriodicSystem + ?Sized>(
    full: &S,
    sub: &FixedSubspace<'_, S>,
    branch: &[PeriodicOrbit],
    folds: &[(usize, PeriodicOrbit)],
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<(Vec<StandingWaveStability>, Vec<Bifurcation>)> {
    let steps = monodromy_steps(sub, omega);
    let stability = branch
        .iter()
        .map(|o| standing_wave_stability(full, sub, o, steps))
        .collect::<Result<Vec<_>>>()?;
    let mut bifurcations =
        standing_wave_bifurcations(full, sub, branch, &stability, p_c, omega, steps, opts)?;
    for (k, o) in folds {
        let st = standing_wave_stability(full, sub, o, steps)?;
        let mu = st
            .symmetric
            .iter()
            .copied()
            .min_by(|a, b| (a - 1.0).norm().total_cmp(&(b - 1.0).norm()))
            .unwrap_or(num_complex::Complex64::new(1.0, 0.0));
        bifurcations.push(Bifurcation {
            kind: BifurcationKind::Fold,
            orbit: *k,
            p_inf: o.p_inf,
            amplitude: o.amplitude,
            freq_hz: o.freq_hz(),
            multiplier: mu,
        });
    }
    bifurcations.sort_by_key(|b| b.orbit);
    Ok((stability, bifurcations))
}

/// The travelling-wave branch born at the Hopf point `(p_c, ω)` of `full`
/// (a basis with companions), its Hopf type and bifurcations.
pub fn travelling_branch<S: PeriodicSystem + ?Sized>(
    full: &S,
    action: &O2Action,
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<(Vec<TravellingWave>, HopfType, Vec<Bifurcation>)> {
    let problem = WaveProblem::new(full, action)?;
    let (waves, side) = problem.continue_branch(p_c, omega, opts)?;
    let bifurcations = travelling_wave_bifurcations(&problem, &waves, p_c, omega, opts)?;
    Ok((waves, side, bifurcations))
}

/// A point of the nonlinear flutter boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StablePoint {
    pub p_inf: f64,
    pub wave: Wave,
    pub amplitude: f64,
    pub freq_hz: f64,
}

/// One branch's orbits for [`lowest_stable`]: (p∞, A/h, Hz, stable) each,
/// its located bifurcations, and its Hopf point (p_c, Hz, type).
pub struct BranchStability<'a> {
    pub wave: Wave,
    pub hopf: (f64, f64, HopfType),
    pub orbits: Vec<(f64, f64, f64, bool)>,
    pub bifurcations: &'a [Bifurcation],
}

/// The lowest p∞ of a stable orbit over the branches, or of a located
/// bifurcation next to a stable orbit (a stable stretch ends there), or the
/// Hopf point of a supercritical branch whose first orbit is stable (its
/// stable orbits shrink onto it: amplitude 0); `None` when no orbit is stable.
pub fn lowest_stable(branches: &[BranchStability<'_>]) -> Option<StablePoint> {
    let mut best: Option<StablePoint> = None;
    let mut offer = |p: StablePoint| {
        if best.is_none_or(|b| p.p_inf < b.p_inf) {
            best = Some(p);
        }
    };
    for b in branches {
        let (p_c, hopf_hz, side) = b.hopf;
        if side == HopfType::Supercritical && b.orbits.first().is_some_and(|o| o.3) {
            offer(StablePoint {
                p_inf: p_c,
                wave: b.wave,
                amplitude: 0.0,
                freq_hz: hopf_hz,
            });
        }
        for &(p_inf, amplitude, freq_hz, stable) in &b.orbits {
            if stable {
                offer(StablePoint {
                    p_inf,
                    wave: b.wave,
                    amplitude,
                    freq_hz,
                });
            }
        }
        for f in b.bifurcations {
            let next = |k: usize| b.orbits.get(k).is_some_and(|o| o.3);
            // A fold at orbit k is bounded by k − 1 and k + 1; the others lie
            // between k and k + 1.
            let near = match f.kind {
                BifurcationKind::Fold => next(f.orbit.wrapping_sub(1)) || next(f.orbit + 1),
                _ => next(f.orbit) || next(f.orbit + 1),
            };
            if near {
                offer(StablePoint {
                    p_inf: f.p_inf,
                    wave: b.wave,
                    amplitude: f.amplitude,
                    freq_hz: f.freq_hz,
                });
            }
        }
    }
    best
}
