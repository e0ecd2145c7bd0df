//! Standing waves in the full basis and the bifurcations along a branch of
//! either wave (Seydel, *Practical Bifurcation and Stability Analysis*, §5.4
//! test functions, §7.4–7.6 branching of periodic orbits; Golubitsky,
//! Stewart & Schaeffer vol. II ch. XVII: the O(2) Hopf bifurcation).
//!
//! A standing wave of cos nθ lies in the subspace the reflection κ fixes; it
//! is solved there ([`FixedSubspace`]) and its monodromy integrated in the
//! whole basis. At a κ-fixed state the Jacobian commutes with κ, so the
//! monodromy splits into the symmetric block (cos families and n = 0, the
//! subspace's own multipliers) and the companion block (sin families):
//!
//! ```text
//! M = diag(M_sym, M_comp);  trivial: μ = 1 of M_sym (time shift, ẏ) and of M_comp (rotation, G y)
//! stable in the full basis: every other |μ| < 1
//! ```
//!
//! The trivial multipliers are set aside by deflating each block's monodromy
//! by its known eigenvector ([`deflated`]): picking the multiplier nearest 1
//! would take a critical one for it near a branch point.
//!
//! Test functions (continuous in the multipliers μ, or the rotating frame's
//! eigenvalues λ of a travelling wave; the trivial ones left out), each
//! changing sign where its bifurcation lies, written as sign(∏)·min |factor|
//! (zero where a factor is and linear in it there, so the bracketing secant
//! converges in a few orbits; a geometric mean |∏|^{1/m} of m factors would
//! flatten the critical one to its m-th root):
//!
//! ```text
//! fold                 standing: ∏ (μ − 1) over M_sym     travelling: dp/ds = 0 (the bordered tangent)
//! branch point         standing: ∏ (μ − 1) over M_comp    travelling: ∏ λ (a real λ through 0, not a fold)
//! period doubling      standing: ∏ (μ + 1) over all
//! torus                standing: ∏_{i<j} (μ_i μ_j − 1)     travelling: ∏_{i<j} (λ_i + λ_j)
//! ```
//!
//! A sign change between two orbits of a branch is located by the
//! bracketing search ([`super::travelling::bracketed_zero`]: inverse quadratic
//! steps, the Illinois secant where they fail) on q_lead(0)/h over
//! amplitude-prescribed orbits. The torus functions also vanish at a real
//! pair μ, 1/μ (λ, −λ: a neutral saddle, no bifurcation): a sign change
//! whose nearest factor is such a pair at both orbits is not located, and a
//! located point whose nearest factor is one is dropped.

use super::symmetry::FixedSubspace;
use super::travelling::{TravellingWave, WaveProblem, bracketed_zero};
use crate::error::{Error, Result};
use crate::nonlinear::orbits::continuation::{ContinuationOptions, orbit_with_amplitude_between};
use crate::nonlinear::orbits::fourier::FourierSeries;
use crate::nonlinear::orbits::harmonic_balance::{monodromy, monodromy_interpolated};
use crate::nonlinear::orbits::periodic::{
    PeriodicOrbit, PeriodicSystem, deflated, floquet_multipliers,
};
use faer::Mat;
use num_complex::Complex64;

/// Which bifurcation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BifurcationKind {
    Fold,
    BranchPoint,
    PeriodDoubling,
    Torus,
}

impl BifurcationKind {
    pub fn as_str(self) -> &'static str {
        match self {
            BifurcationKind::Fold => "fold",
            BifurcationKind::BranchPoint => "branch-point",
            BifurcationKind::PeriodDoubling => "period-doubling",
            BifurcationKind::Torus => "torus",
        }
    }
}

/// One located bifurcation of a branch.
#[derive(Debug, Clone, PartialEq)]
pub struct Bifurcation {
    pub kind: BifurcationKind,
    /// It lies between orbits `orbit` and `orbit + 1` of the branch.
    pub orbit: usize,
    pub p_inf: f64,
    /// A/h (max |q_lead| / h) and frequency (Hz) of the orbit there.
    pub amplitude: f64,
    pub freq_hz: f64,
    /// The critical Floquet multiplier (a travelling wave's exp(λT)).
    pub multiplier: Complex64,
}

/// The bifurcations located along a branch, and why the location of the
/// others failed (a sign change whose orbits did not converge).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Located {
    pub bifurcations: Vec<Bifurcation>,
    pub failed: Vec<String>,
}

/// A standing wave's Floquet multipliers in the full basis (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct StandingWaveStability {
    /// M_sym and M_comp without their trivial multiplier.
    pub symmetric: Vec<Complex64>,
    pub companion: Vec<Complex64>,
    /// The trivial multipliers (time shift, rotation): 1 to the monodromy's error.
    pub trivial: [Complex64; 2],
    pub floquet_max: f64,
    pub stable: bool,
}

/// The multipliers of `m` without the one nearest 1 (returned apart).
fn without_trivial(mu: Vec<Complex64>) -> (Vec<Complex64>, Complex64) {
    let k = (0..mu.len())
        .min_by(|&a, &b| (mu[a] - 1.0).norm().total_cmp(&(mu[b] - 1.0).norm()))
        .unwrap_or(0);
    let t = mu.get(k).copied().unwrap_or(Complex64::new(1.0, 0.0));
    let rest = mu
        .into_iter()
        .enumerate()
        .filter(|(i, _)| *i != k)
        .map(|(_, z)| z)
        .collect();
    (rest, t)
}

/// The series of a subspace orbit in the whole system's coordinates.
fn embedded<S: PeriodicSystem + ?Sized>(
    sub: &FixedSubspace<'_, S>,
    full_coordinates: usize,
    series: &FourierSeries,
) -> FourierSeries {
    let m = series.coordinates;
    let mut out = FourierSeries::zeros(full_coordinates, series.harmonics);
    for b in 0..2 * series.harmonics + 1 {
        for (k, &i) in sub.kept().iter().enumerate() {
            out.coef[b * full_coordinates + i] = series.coef[b * m + k];
        }
    }
    out
}

/// The full-basis multipliers of a standing-wave orbit of `sub` (a
/// harmonic-balance orbit: its series). The whole basis' Jacobian is
/// evaluated at the harmonic balance's N = 4H + 1 samples of the orbit only;
/// each block's monodromy is integrated in `steps` RK4 steps on the
/// trigonometric interpolant of its samples (as the subspace orbit's own
/// multipliers are: exact for cubic forces), the companion block at the size
/// of the sin families. The symmetric block is the subspace orbit's own
/// monodromy where the orbit keeps it (in `steps` steps); then only the
/// first sample is the whole basis' Jacobian, the others its companion
/// block alone ([`PeriodicSystem::decoupled_block_at_sample`]: no
/// condensation term through the companions, which vanishes at a
/// reflection-fixed state). Where a whole-basis sample is not
/// block-diagonal to 1e-9 of its largest entry (a system the reflection
/// does not fix), the whole basis' monodromy is integrated on evaluated
/// Jacobians instead ([`standing_wave_stability_evaluated`]).
pub fn standing_wave_stability<S: PeriodicSystem + ?Sized>(
    full: &S,
    sub: &FixedSubspace<'_, S>,
    orbit: &PeriodicOrbit,
    steps: usize,
) -> Result<StandingWaveStability> {
    let series = sw_series(orbit)?;
    let n = full.coordinates();
    let (sym, comp) = sw_blocks(sub, n);
    let embedded = embedded(sub, n, series);
    let samples = 4 * series.harmonics + 1;
    let omega = 2.0 * std::f64::consts::PI / orbit.period;
    let known = orbit
        .monodromy
        .as_ref()
        .filter(|(s, m)| *s == steps && m.nrows() == sym.len())
        .map(|(_, m)| m);
    let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
    let (mut qs, mut dqs) = (vec![0.0; series.coordinates], vec![0.0; series.coordinates]);
    let (mut js, mut jc) = (
        Vec::with_capacity(if known.is_some() {
            0
        } else {
            samples * sym.len() * sym.len()
        }),
        Vec::with_capacity(samples * comp.len() * comp.len()),
    );
    let (mut largest, mut coupling) = (0.0f64, 0.0f64);
    let mut neutral = None;
    for k in 0..samples {
        let tau = 2.0 * std::f64::consts::PI * k as f64 / samples as f64;
        embedded.eval(tau, &mut q, &mut dq);
        let mut y = q.clone();
        y.extend(dq.iter().map(|v| omega * v));
        if k > 0 && known.is_some() {
            if !comp.is_empty() {
                // The condensed coordinates as the subspace solved them at
                // the same sample (its harmonic balance's last pass).
                series.eval(tau, &mut qs, &mut dqs);
                let mut ys = qs.clone();
                ys.extend(dqs.iter().map(|v| omega * v));
                let model = sub.model_state_at_sample(orbit.p_inf, &ys, k);
                let b = full.decoupled_block_at_sample(orbit.p_inf, &y, &comp, k, model.as_deref());
                for r in 0..comp.len() {
                    jc.extend((0..comp.len()).map(|c| b[(r, c)]));
                }
            }
            continue;
        }
        let mut f = vec![0.0; 2 * n];
        let j = full.linearization_at_sample(orbit.p_inf, &y, &mut f, None, k);
        if k == 0 {
            neutral = Some(neutral_directions(sub, &y, &f, &sym, &comp));
        }
        for r in 0..2 * n {
            for c in 0..2 * n {
                largest = largest.max(j[(r, c)].abs());
            }
        }
        for &r in &sym {
            for &c in &comp {
                coupling = coupling.max(j[(r, c)].abs()).max(j[(c, r)].abs());
            }
        }
        if known.is_none() {
            for &r in sym.iter() {
                js.extend(sym.iter().map(|&c| j[(r, c)]));
            }
        }
        for &r in comp.iter() {
            jc.extend(comp.iter().map(|&c| j[(r, c)]));
        }
    }
    if coupling > 1e-9 * largest {
        return standing_wave_stability_evaluated(full, sub, orbit, steps);
    }
    let m_sym = match known {
        Some(m) => m.clone(),
        None => monodromy_interpolated(sym.len() / 2, &js, samples, orbit.period, steps),
    };
    let m_comp = monodromy_interpolated(comp.len() / 2, &jc, samples, orbit.period, steps);
    let (v_sym, v_comp) = neutral.unwrap_or_default();
    sw_stability(
        orbit,
        (m_sym, Some(v_sym)),
        (!comp.is_empty()).then_some((m_comp, v_comp)),
    )
}

/// [`standing_wave_stability`] by the whole basis' monodromy in `steps` RK4
/// steps with the Jacobian evaluated at every step (two evaluations a step):
/// the independent check of the interpolated blocks.
pub fn standing_wave_stability_evaluated<S: PeriodicSystem + ?Sized>(
    full: &S,
    sub: &FixedSubspace<'_, S>,
    orbit: &PeriodicOrbit,
    steps: usize,
) -> Result<StandingWaveStability> {
    let series = sw_series(orbit)?;
    let n = full.coordinates();
    let embedded = embedded(sub, n, series);
    let m = monodromy(full, orbit.p_inf, &embedded, orbit.period, steps);
    let (sym, comp) = sw_blocks(sub, n);
    let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
    embedded.eval(0.0, &mut q, &mut dq);
    let omega = 2.0 * std::f64::consts::PI / orbit.period;
    let mut y = q;
    y.extend(dq.iter().map(|v| omega * v));
    let mut f = vec![0.0; 2 * n];
    full.vector_field(orbit.p_inf, &y, &mut f);
    let (v_sym, v_comp) = neutral_directions(sub, &y, &f, &sym, &comp);
    let block = |idx: &[usize]| Mat::from_fn(idx.len(), idx.len(), |r, c| m[(idx[r], idx[c])]);
    sw_stability(
        orbit,
        (block(&sym), Some(v_sym)),
        (!comp.is_empty()).then(|| (block(&comp), v_comp)),
    )
}

/// The trivial eigenvectors of the two blocks at the orbit's start y₀
/// (f = ẏ₀): the time shift ẏ₀ of the symmetric block and the rotation
/// G y₀ of the companion block (`None` without the subspace's symmetry).
fn neutral_directions<S: PeriodicSystem + ?Sized>(
    sub: &FixedSubspace<'_, S>,
    y: &[f64],
    f: &[f64],
    sym: &[usize],
    comp: &[usize],
) -> (Vec<f64>, Option<Vec<f64>>) {
    let v_sym = sym.iter().map(|&i| f[i]).collect();
    let v_comp = sub.action().map(|a| {
        let gy = a.generate(y);
        comp.iter().map(|&i| gy[i]).collect()
    });
    (v_sym, v_comp)
}

fn sw_series(orbit: &PeriodicOrbit) -> Result<&FourierSeries> {
    orbit.series.as_ref().ok_or_else(|| {
        Error::Other("standing wave in the full basis: the orbit has no Fourier series".into())
    })
}

/// The state indices (coordinates, then their velocities) of the symmetric
/// block (the subspace's) and of the companion block (the rest).
fn sw_blocks<S: PeriodicSystem + ?Sized>(
    sub: &FixedSubspace<'_, S>,
    n: usize,
) -> (Vec<usize>, Vec<usize>) {
    let sym: Vec<usize> = sub
        .kept()
        .iter()
        .copied()
        .chain(sub.kept().iter().map(|i| n + i))
        .collect();
    let comp: Vec<usize> = (0..n)
        .filter(|i| !sub.kept().contains(i))
        .chain((0..n).filter(|i| !sub.kept().contains(i)).map(|i| n + i))
        .collect();
    (sym, comp)
}

/// The multipliers of a block's monodromy `m` (states: coordinates, then
/// velocities; period `t`) without its trivial one, and the trivial one:
/// the monodromy deflated by the trivial eigenvector `v` where it is known
/// ([`deflated`], on velocities scaled by 1/ω₀ so the reflector mixes
/// entries of one order), else the multiplier nearest 1.
fn block_multipliers(
    m: Mat<f64>,
    v: Option<&[f64]>,
    t: f64,
    p_inf: f64,
) -> Result<(Vec<Complex64>, Complex64)> {
    let eig = |b: &Mat<f64>| {
        floquet_multipliers(b, t).ok_or_else(|| {
            Error::Eigen(format!(
                "Floquet multipliers at p_inf = {p_inf} (full basis): no convergence"
            ))
        })
    };
    let half = m.nrows() / 2;
    let w0 = 2.0 * std::f64::consts::PI / t;
    let s = |i: usize| if i < half { 1.0 } else { 1.0 / w0 };
    if let Some(v) = v {
        let scaled = Mat::from_fn(m.nrows(), m.ncols(), |r, c| m[(r, c)] * s(r) / s(c));
        let sv: Vec<f64> = v.iter().enumerate().map(|(i, x)| x * s(i)).collect();
        if let Some((trivial, rest, _)) = deflated(&scaled, &sv) {
            return Ok((eig(&rest)?, Complex64::new(trivial, 0.0)));
        }
    }
    Ok(without_trivial(eig(&m)?))
}

/// The multipliers of the two blocks' monodromies, each with its trivial
/// eigenvector where known, the trivial one of each set aside.
fn sw_stability(
    orbit: &PeriodicOrbit,
    sym: (Mat<f64>, Option<Vec<f64>>),
    comp: Option<(Mat<f64>, Option<Vec<f64>>)>,
) -> Result<StandingWaveStability> {
    let (t, p) = (orbit.period, orbit.p_inf);
    let (symmetric, t0) = block_multipliers(sym.0, sym.1.as_deref(), t, p)?;
    let (companion, t1) = match comp {
        None => (Vec::new(), Complex64::new(1.0, 0.0)),
        Some((m, v)) => block_multipliers(m, v.as_deref(), t, p)?,
    };
    let floquet_max = symmetric
        .iter()
        .chain(&companion)
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    Ok(StandingWaveStability {
        symmetric,
        companion,
        trivial: [t0, t1],
        floquet_max,
        stable: floquet_max < 1.0 + 1e-6,
    })
}

/// sign(Re ∏ z)·min |z| over factors whose product is real (closed under
/// conjugation), None when there are none (module docs): continuous, zero
/// exactly where a factor is, and linear in the critical factor near its
/// zero (the bracketing secant converges as on a smooth function).
pub(super) fn signed_nearest(factors: impl Iterator<Item = Complex64>) -> Option<f64> {
    let (mut prod_arg, mut nearest, mut any) = (0.0f64, f64::INFINITY, false);
    for f in factors {
        if f.norm() == 0.0 {
            return Some(0.0);
        }
        prod_arg += f.arg();
        nearest = nearest.min(f.norm());
        any = true;
    }
    any.then(|| prod_arg.cos().signum() * nearest)
}

pub(super) fn pairs(z: &[Complex64]) -> impl Iterator<Item = (Complex64, Complex64)> + '_ {
    (0..z.len()).flat_map(move |i| (i + 1..z.len()).map(move |j| (z[i], z[j])))
}

/// The standing wave's test function of `kind` (module docs).
fn standing_test(kind: BifurcationKind, st: &StandingWaveStability) -> Option<f64> {
    let all: Vec<Complex64> = st.symmetric.iter().chain(&st.companion).copied().collect();
    match kind {
        BifurcationKind::Fold => signed_nearest(st.symmetric.iter().map(|z| z - 1.0)),
        BifurcationKind::BranchPoint => signed_nearest(st.companion.iter().map(|z| z - 1.0)),
        BifurcationKind::PeriodDoubling => signed_nearest(all.iter().map(|z| z + 1.0)),
        BifurcationKind::Torus => signed_nearest(pairs(&all).map(|(a, b)| a * b - 1.0)),
    }
}

/// The critical multiplier of `kind` at a located point, `None` for a
/// torus whose nearest factor is a real pair (a neutral saddle).
fn standing_critical(kind: BifurcationKind, st: &StandingWaveStability) -> Option<Complex64> {
    let nearest = |z: &[Complex64], target: f64| {
        z.iter()
            .copied()
            .min_by(|a, b| (a - target).norm().total_cmp(&(b - target).norm()))
    };
    let all: Vec<Complex64> = st.symmetric.iter().chain(&st.companion).copied().collect();
    match kind {
        BifurcationKind::Fold => nearest(&st.symmetric, 1.0),
        BifurcationKind::BranchPoint => nearest(&st.companion, 1.0),
        BifurcationKind::PeriodDoubling => nearest(&all, -1.0),
        BifurcationKind::Torus => {
            let (a, _) = pairs(&all).min_by(|x, y| {
                (x.0 * x.1 - 1.0)
                    .norm()
                    .total_cmp(&(y.0 * y.1 - 1.0).norm())
            })?;
            (a.im.abs() > 1e-6 * a.norm()).then_some(if a.im < 0.0 { a.conj() } else { a })
        }
    }
}

/// The branch points, period doublings and tori of a standing-wave branch
/// of `sub` (its orbits' full-basis multipliers `stability`), each located
/// between the orbits where its test function changes sign. Folds are the
/// continuation's ([`crate::nonlinear::orbits::continuation::fold_point`]).
#[allow(clippy::too_many_arguments)]
pub fn standing_wave_bifurcations<S: PeriodicSystem + ?Sized>(
    full: &S,
    sub: &FixedSubspace<'_, S>,
    branch: &[PeriodicOrbit],
    stability: &[StandingWaveStability],
    p_c: f64,
    omega: f64,
    steps: usize,
    opts: &ContinuationOptions,
) -> Result<Located> {
    let lead = sub.lead();
    let h = sub.length_scale();
    let mut out = Located::default();
    for kind in [
        BifurcationKind::BranchPoint,
        BifurcationKind::PeriodDoubling,
        BifurcationKind::Torus,
    ] {
        for k in 0..branch.len().saturating_sub(1) {
            let (Some(ga), Some(gb)) = (
                standing_test(kind, &stability[k]),
                standing_test(kind, &stability[k + 1]),
            ) else {
                continue;
            };
            // A torus factor through 0 whose pair is real at both ends is a
            // neutral saddle (no bifurcation): not located.
            if ga * gb >= 0.0
                || (kind == BifurcationKind::Torus
                    && standing_critical(kind, &stability[k]).is_none()
                    && standing_critical(kind, &stability[k + 1]).is_none())
            {
                continue;
            }
            type Point = (PeriodicOrbit, StandingWaveStability);
            let at = |near: &Point, other: &Point, a: f64| -> Result<Point> {
                let o = orbit_with_amplitude_between(sub, &near.0, &other.0, a, p_c, omega, opts)?;
                let st = standing_wave_stability(full, sub, &o, steps)?;
                Ok((o, st))
            };
            let located = match bracketed_zero(
                (branch[k].clone(), stability[k].clone()),
                (branch[k + 1].clone(), stability[k + 1].clone()),
                |pt: &Point| standing_test(kind, &pt.1).unwrap_or(0.0),
                |pt: &Point| pt.0.y0[lead] / h,
                at,
            ) {
                Ok(l) => l,
                Err(e) => {
                    out.failed.push(not_located(kind, k, &e));
                    continue;
                }
            };
            if let Some(mu) = standing_critical(kind, &located.1) {
                out.bifurcations.push(Bifurcation {
                    kind,
                    orbit: k,
                    p_inf: located.0.p_inf,
                    amplitude: located.0.amplitude,
                    freq_hz: located.0.freq_hz(),
                    multiplier: mu,
                });
            }
        }
    }
    out.bifurcations.sort_by_key(|b| b.orbit);
    Ok(out)
}

/// Why the bifurcation of `kind` between orbits k and k + 1 was not located.
fn not_located(kind: BifurcationKind, k: usize, e: &Error) -> String {
    format!(
        "{} between orbits {k} and {} not located: {e}",
        kind.as_str(),
        k + 1
    )
}

/// The travelling wave's test function of `kind` (module docs; folds by dp/ds).
fn travelling_test(kind: BifurcationKind, w: &TravellingWave) -> Option<f64> {
    match kind {
        BifurcationKind::Fold => Some(w.dp_dclosure),
        BifurcationKind::BranchPoint => signed_nearest(w.eigenvalues.iter().copied()),
        BifurcationKind::Torus => signed_nearest(pairs(&w.eigenvalues).map(|(a, b)| a + b)),
        BifurcationKind::PeriodDoubling => None,
    }
}

/// The eigenvalue (Im > 0) of the pair nearest a torus of a travelling
/// wave (the pair λ_i + λ_j nearest 0), `None` when that pair is real (a
/// neutral saddle).
fn torus_pair(w: &TravellingWave) -> Option<Complex64> {
    pairs(&w.eigenvalues)
        .min_by(|x, y| (x.0 + x.1).norm().total_cmp(&(y.0 + y.1).norm()))
        .map(|(a, _)| a)
        .filter(|a| a.im.abs() > 1e-6 * a.norm())
        .map(|a| if a.im < 0.0 { a.conj() } else { a })
}

/// The folds, branch points and tori of a travelling-wave branch (module
/// docs), each located between the waves where its test function changes
/// sign; a real eigenvalue through 0 between the waves of a fold is the fold's.
pub fn travelling_wave_bifurcations<S: PeriodicSystem + ?Sized>(
    problem: &WaveProblem<'_, S>,
    branch: &[TravellingWave],
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<Located> {
    let mut out = Located::default();
    let sc = super::travelling::WaveScales {
        p_c,
        omega0: omega,
        c0: omega / problem.action.wave(problem.system.lead()) as f64,
    };
    let solve = |near: &TravellingWave, a: f64| {
        problem.wave_with_amplitude(&sc, &super::travelling::WaveGuess::of(near), a, opts)
    };
    // Along the branch the closure is the arclength (dp/ds) except on its
    // first two waves (dp/da): the fold's sign is that of the p increments.
    let dp: Vec<f64> = branch.windows(2).map(|w| w[1].p_inf - w[0].p_inf).collect();
    let mut folds = Vec::new();
    for k in 1..dp.len() {
        if dp[k - 1] * dp[k] < 0.0 {
            // The extremum of p lies between waves k − 1 and k + 1.
            let located = (|| {
                let a = solve(&branch[k - 1], branch[k - 1].amplitude)?;
                let b = solve(&branch[k], branch[k].amplitude)?;
                let c = solve(&branch[k + 1], branch[k + 1].amplitude)?;
                let (lo, hi, at) = if a.dp_dclosure * b.dp_dclosure <= 0.0 {
                    (a, b, k - 1)
                } else {
                    (b, c, k)
                };
                Ok((
                    bracketed_zero(
                        lo,
                        hi,
                        |w| w.dp_dclosure,
                        |w| w.amplitude,
                        |n, _, a| solve(n, a),
                    )?,
                    at,
                ))
            })();
            let (w, at) = match located {
                Ok(l) => l,
                Err(e) => {
                    folds.extend([k - 1, k]);
                    out.failed
                        .push(not_located(BifurcationKind::Fold, k - 1, &e));
                    continue;
                }
            };
            folds.push(at);
            out.bifurcations.push(Bifurcation {
                kind: BifurcationKind::Fold,
                orbit: at,
                p_inf: w.p_inf,
                amplitude: w.amplitude,
                freq_hz: w.freq_hz(),
                multiplier: w
                    .eigenvalues
                    .iter()
                    .min_by(|a, b| a.norm().total_cmp(&b.norm()))
                    .map_or(Complex64::new(1.0, 0.0), |l| (l * w.period()).exp()),
            });
        }
    }
    for kind in [BifurcationKind::BranchPoint, BifurcationKind::Torus] {
        for k in 0..branch.len().saturating_sub(1) {
            let (Some(ga), Some(gb)) = (
                travelling_test(kind, &branch[k]),
                travelling_test(kind, &branch[k + 1]),
            ) else {
                continue;
            };
            if ga * gb >= 0.0
                || (kind == BifurcationKind::BranchPoint && folds.contains(&k))
                || (kind == BifurcationKind::Torus
                    && torus_pair(&branch[k]).is_none()
                    && torus_pair(&branch[k + 1]).is_none())
            {
                continue;
            }
            let w = match bracketed_zero(
                branch[k].clone(),
                branch[k + 1].clone(),
                |w| travelling_test(kind, w).unwrap_or(0.0),
                |w| w.amplitude,
                |near, _, a| solve(near, a),
            ) {
                Ok(w) => w,
                Err(e) => {
                    out.failed.push(not_located(kind, k, &e));
                    continue;
                }
            };
            let t = w.period();
            let critical = match kind {
                BifurcationKind::BranchPoint => w
                    .eigenvalues
                    .iter()
                    .copied()
                    .min_by(|a, b| a.norm().total_cmp(&b.norm())),
                _ => torus_pair(&w),
            };
            if let Some(l) = critical {
                out.bifurcations.push(Bifurcation {
                    kind,
                    orbit: k,
                    p_inf: w.p_inf,
                    amplitude: w.amplitude,
                    freq_hz: w.freq_hz(),
                    multiplier: (l * t).exp(),
                });
            }
        }
    }
    out.bifurcations.sort_by_key(|b| b.orbit);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// sign(∏)·min |factor|: a conjugate pair counts positive, a real
    /// negative factor flips the sign, and the value is the critical factor
    /// itself near its zero (linear in it, where the geometric mean of m
    /// factors would be its m-th root).
    #[test]
    fn the_test_function_is_the_nearest_factor_signed_by_the_product() {
        let z = |re: f64, im: f64| Complex64::new(re, im);
        let pair = [z(0.1, 0.3), z(0.1, -0.3)];
        let g = |x: f64| signed_nearest(pair.iter().copied().chain([z(-0.5, 0.0), z(x, 0.0)]));
        assert_eq!(g(0.2), Some(-0.2));
        assert_eq!(g(-0.2), Some(0.2));
        assert_eq!(g(1e-9), Some(-1e-9));
        assert_eq!(g(-1e-9), Some(1e-9));
        assert_eq!(g(0.0), Some(0.0));
        assert_eq!(signed_nearest(std::iter::empty()), None);
    }
}
