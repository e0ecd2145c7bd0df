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
use super::symmetry::{FixedSubspace, O2Action};
use super::travelling::{TravellingWave, WaveProblem};
use crate::error::Result;
use crate::nonlinear::orbits::continuation::{BranchEnd, ContinuationOptions, HopfType};
use crate::nonlinear::orbits::periodic::{PeriodicOrbit, PeriodicSystem};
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
    crate::nonlinear::orbits::periodic::Scales::of_hopf(s, 0.0, omega).steps
}

/// A standing-wave branch in the full basis ([`standing_in_full_basis`]).
#[derive(Debug, Clone)]
pub struct StandingBranch {
    /// Each orbit's multipliers in the full basis.
    pub stability: Vec<StandingWaveStability>,
    /// Its folds, branch points, period doublings and tori, by orbit.
    pub bifurcations: Vec<Bifurcation>,
    /// Why a bifurcation between two orbits was not located.
    pub notes: Vec<String>,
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
) -> Result<StandingBranch> {
    standing_in_full_basis_from(full, sub, branch, Vec::new(), folds, p_c, omega, opts)
}

/// [`standing_in_full_basis`] with the multipliers of the branch's first
/// orbits already known (`known`, in order: those the continuation took
/// to decide where to stop); the others are computed.
#[allow(clippy::too_many_arguments)]
pub fn standing_in_full_basis_from<S: PeriodicSystem + ?Sized>(
    full: &S,
    sub: &FixedSubspace<'_, S>,
    branch: &[PeriodicOrbit],
    known: Vec<StandingWaveStability>,
    folds: &[(usize, PeriodicOrbit)],
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<StandingBranch> {
    let steps = monodromy_steps(sub, omega);
    let mut stability = known;
    stability.truncate(branch.len());
    for o in &branch[stability.len()..] {
        stability.push(standing_wave_stability(full, sub, o, steps)?);
    }
    let located =
        standing_wave_bifurcations(full, sub, branch, &stability, p_c, omega, steps, opts)?;
    let mut bifurcations = located.bifurcations;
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
    Ok(StandingBranch {
        stability,
        bifurcations,
        notes: located.failed,
    })
}

/// A travelling-wave branch ([`travelling_branch`]).
#[derive(Debug, Clone)]
pub struct TravellingBranch {
    pub waves: Vec<TravellingWave>,
    pub hopf_type: HopfType,
    /// Why the branch ended.
    pub end: BranchEnd,
    pub bifurcations: Vec<Bifurcation>,
    /// Why the branch stopped short of its orbits, and why a bifurcation
    /// between two waves was not located.
    pub notes: Vec<String>,
}

/// The travelling-wave branch born at the Hopf point `(p_c, ω)` of `full`
/// (a basis with companions), its Hopf type and bifurcations. A corrector
/// that fails past the first two waves ends the branch there (the waves
/// found are kept, the reason is a note).
pub fn travelling_branch<S: PeriodicSystem + ?Sized>(
    full: &S,
    action: &O2Action,
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<TravellingBranch> {
    let problem = WaveProblem::new(full, action)?;
    let (waves, hopf_type, end) = problem.continue_branch_until(p_c, omega, opts)?;
    let located = travelling_wave_bifurcations(&problem, &waves, p_c, omega, opts)?;
    let stopped = end.failure().map(str::to_string);
    Ok(TravellingBranch {
        waves,
        hopf_type,
        end,
        bifurcations: located.bifurcations,
        notes: stopped.into_iter().chain(located.failed).collect(),
    })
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

/// One cycle of a time simulation (between two upward zero crossings of
/// the lead), measured on the lead pair: the driven coordinate q_c (the
/// lead, cos) and its companion q_s (sin).
///
/// ```text
/// q_c = A cos ωt,  q_s = B cos(ωt − φ):   ⟨q_c q_s⟩ = AB/2 cos φ,   ⟨q_c q̇_s⟩ = ABω/2 sin φ
/// travelling wave:  B = A, φ = ±π/2 (the pattern R(ct) q₀: r = √(q_c² + q_s²) constant)
/// standing wave:    φ = 0 or π (q_c : q_s fixed by the nodal pattern's orientation)
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveCycle {
    /// Time at the end of the cycle and its length (s).
    pub time: f64,
    pub period: f64,
    /// max |q_c| / h over the cycle (the continuation's amplitude).
    pub amplitude: f64,
    /// max |q_s| / max |q_c|.
    pub companion_ratio: f64,
    /// φ / 2π in (−½, ½]: ¼ for a wave travelling towards +θ, −¼ towards −θ,
    /// 0 or ½ for a standing wave.
    pub lag: f64,
    /// min r / max r over the cycle's steps (1 for a travelling wave).
    pub radius_ratio: f64,
}

impl WaveCycle {
    /// The wave the cycle is, to `tol`: travelling when the companion has
    /// the lead's amplitude a quarter period apart, standing when it is in
    /// phase or antiphase; `None` for anything else.
    pub fn wave(&self, tol: f64) -> Option<Wave> {
        let (s, c) = (2.0 * PI * self.lag).sin_cos();
        if (self.companion_ratio - 1.0).abs() < tol && c.abs() < tol {
            Some(Wave::Travelling)
        } else if s.abs() < tol {
            Some(Wave::Standing)
        } else {
            None
        }
    }
}

/// How a simulation witness ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WitnessEnd {
    /// Amplitude, companion ratio and lag stopped changing (to `tol`).
    Settled,
    /// The lead pair fell below 1 % of its start: the equilibrium.
    Decayed,
    /// The state overflowed or passed 10³ h.
    Diverged,
    /// `max_cycles` passed first.
    NotSettled,
}

/// Where a time simulation went: its last cycle and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveWitness {
    pub end: WitnessEnd,
    pub cycles: usize,
    pub last: Option<WaveCycle>,
}

/// Integrates `s` at p by RK4 (its own step) from `y` (2N entries), cycle
/// by cycle of the lead, until the lead pair settles (`companion` the
/// lead's companion coordinate): each of amplitude, companion ratio and
/// lag, compared over windows of W = 10 cycles, changes by c₁ over the last
/// window and c₂ over the one before, and the geometric tail
/// |c₁| + |c₁| ρ/(1 − ρ) (ρ = c₁/c₂ ∈ [0, 1)) is below `tol` (relative
/// for the amplitude, absolute for the others), or both |c₁|, |c₂| are
/// below `tol`/10. A saddle orbit the start passes near can hold the
/// motion for long: the witness tells where it is after `max_cycles` at most.
pub fn simulation_witness<S: PeriodicSystem + ?Sized>(
    s: &S,
    p: f64,
    companion: usize,
    mut y: Vec<f64>,
    tol: f64,
    max_cycles: usize,
) -> WaveWitness {
    const W: usize = 10;
    let n = s.coordinates();
    let (lead, h, dt) = (s.lead(), s.length_scale(), s.time_step());
    let (c, sn) = (lead, companion);
    let radius = |y: &[f64]| y[c].hypot(y[sn]);
    let start = radius(&y).max(f64::MIN_POSITIVE);
    let mut rk = crate::nonlinear::orbits::rk4::Rk4::new(2 * n);
    let mut f = |y: &[f64], dy: &mut [f64]| s.vector_field(p, y, dy);
    let mut cycles: Vec<WaveCycle> = Vec::new();
    // Sums over the current cycle: ⟨q_c q_s⟩, ⟨q_c q̇_s⟩ and the extrema.
    let (mut cs, mut cvs) = (0.0f64, 0.0f64);
    let (mut max_c, mut max_s) = (0.0f64, 0.0f64);
    let (mut r_min, mut r_max) = (f64::INFINITY, 0.0f64);
    let mut t_start: Option<f64> = None;
    let mut step = 0usize;
    let settled = |v: &[f64], relative: bool| {
        let k = v.len();
        if k < 2 * W + 1 {
            return false;
        }
        let d = |a: f64, b: f64| if relative { a / b - 1.0 } else { a - b };
        let c1 = d(v[k - 1], v[k - 1 - W]);
        let c2 = d(v[k - 1 - W], v[k - 1 - 2 * W]);
        let rho = c1 / c2;
        let tail = if (0.0..1.0).contains(&rho) {
            c1.abs() * rho / (1.0 - rho)
        } else {
            f64::INFINITY
        };
        // A change at the measurement's noise has no geometric tail (ρ
        // outside [0, 1)): a tenth of the tolerance over both windows is rest.
        c1.abs() + tail < tol || (c1.abs() < 0.1 * tol && c2.abs() < 0.1 * tol)
    };
    let end = loop {
        if cycles.len() >= max_cycles {
            break WitnessEnd::NotSettled;
        }
        let (x0, v0) = (y[c], y[n + c]);
        let (s0, w0) = (y[sn], y[n + sn]);
        rk.step(&mut f, &mut y, dt);
        step += 1;
        let (x1, v1) = (y[c], y[n + c]);
        if !y.iter().all(|v| v.is_finite()) || radius(&y) > 1e3 * h {
            break WitnessEnd::Diverged;
        }
        // Trapezoidal sums over the step.
        cs += 0.5 * dt * (x0 * s0 + x1 * y[sn]);
        cvs += 0.5 * dt * (x0 * w0 + x1 * y[n + sn]);
        max_s = max_s.max(y[sn].abs());
        max_c = max_c.max(x1.abs());
        if (v0 > 0.0) != (v1 > 0.0) {
            max_c = max_c
                .max(crate::nonlinear::orbits::rk4::hermite_extremum(x0, v0, x1, v1, dt).abs());
        }
        if (w0 > 0.0) != (y[n + sn] > 0.0) {
            let e = crate::nonlinear::orbits::rk4::hermite_extremum(s0, w0, y[sn], y[n + sn], dt);
            max_s = max_s.max(e.abs());
        }
        let r = radius(&y);
        r_min = r_min.min(r);
        r_max = r_max.max(r);
        if !(x0 < 0.0 && x1 >= 0.0) {
            continue;
        }
        let t = (step as f64 - 1.0
            + crate::nonlinear::orbits::rk4::hermite_root(x0, v0, x1, v1, dt))
            * dt;
        if let Some(t0) = t_start {
            let period = t - t0;
            let omega = 2.0 * PI / period;
            cycles.push(WaveCycle {
                time: t,
                period,
                amplitude: max_c / h,
                companion_ratio: max_s / max_c,
                lag: (cvs / omega).atan2(cs) / (2.0 * PI),
                radius_ratio: r_min / r_max,
            });
            if r_max < 0.01 * start {
                break WitnessEnd::Decayed;
            }
            let col = |g: fn(&WaveCycle) -> f64| cycles.iter().map(g).collect::<Vec<f64>>();
            if cycles.len() % W == 0
                && settled(&col(|c| c.amplitude), true)
                && settled(&col(|c| c.companion_ratio), false)
                && settled(&col(|c| c.lag.abs()), false)
            {
                break WitnessEnd::Settled;
            }
        }
        t_start = Some(t);
        (cs, cvs, max_c, max_s, r_min, r_max) = (0.0, 0.0, 0.0, 0.0, f64::INFINITY, 0.0);
    };
    WaveWitness {
        end,
        cycles: cycles.len(),
        last: cycles.last().copied(),
    }
}
