//! Periodic orbits of the imperfect shell ([`ImperfectShell`]): the branches
//! born at each of its Hopf points, in the whole basis, with their Floquet
//! multipliers there, and the lowest stable limit cycle over them.
//!
//! ```text
//! system   ImperfectOscillation: ẋ = f(x + y_s(p), p), x the displacement from the static
//!          equilibrium y_s(p∞) (model::imperfection); amplitudes are those of x
//! start    each Hopf point of ImperfectShell::hopf_points (a split pair gives two); the
//!          critical eigenvector about y_s is the first harmonic, x = 0 (q = q_s) the mean
//!          (continuation::continue_branch_until, the perfect shell's start and steps)
//! lead     the lead mode or its sin companion, whichever the critical eigenvector moves more
//! orbits   harmonic balance (on a kept reflection's fixed subspace where there is one);
//!          stability: the whole basis' monodromy
//! bifurcations  test functions of all multipliers but the time shift's (bifurcation.rs):
//!          μ through +1 (fold or branch point), −1 (period doubling), a complex pair
//!          through |μ| = 1 (torus), located between orbits by bracketing on q_lead(0)/h
//! ```
//!
//! The multipliers: the whole monodromy deflated by its one trivial
//! eigenvector ẏ(0) (the time shift). The perfect shell's companion block
//! has a second, the rotation's (symmetry.rs); an imperfection of k > 0
//! takes it away, so none is set aside for it here (the perfect shell's
//! `standing_wave_stability` would wrongly drop a multiplier near 1).
//!
//! **What the imperfection leaves of O(2).** The perfect shell is equivariant
//! under every rotation R(φ) and the reflection κ: θ → −θ (symmetry.rs). A
//! single shape w₀ = A cos kθ keeps κ and the rotations by multiples of
//! 2π/k; R(π/k) maps w₀ to −w₀, so it maps the model of A to the model of
//! −A (a shape's sign is a rotation); a sin kθ shape keeps the reflection
//! about θ = π/(2k) instead of κ; shapes of several k keep what they share.
//! For k = 2n (the shape that splits the (cos nθ, sin nθ) pair at first
//! order) two reflections survive, κ and R(π/n) κ (θ → π/n − θ), whose fixed
//! subspaces hold the two split Hopf points' eigenvectors: {cos nθ, cos 2nθ,
//! n = 0} and {sin nθ, cos 2nθ, n = 0}. Of the perfect shell's circle of
//! standing waves (one per orientation) these two survive, pinned to the
//! imperfection with their antinodes on its crests or a quarter wave
//! away, now two branches from two Hopf points.
//!
//! **What replaces the relative-equilibrium shortcut.** A travelling wave of
//! the perfect shell is a relative equilibrium, `q(t) = R(c t) q₀`: one
//! algebraic solve for (q₀, c) instead of an orbit (travelling.rs). It rests
//! on the continuous rotations, which an imperfection of k > 0 breaks: a
//! pattern rotating past w₀ sees its stiffness change with the angle, so
//! there is no travelling wave of constant shape; what is left of it is
//! genuinely periodic (or quasi-periodic) in the whole basis. Every branch
//! here is therefore an orbit of the harmonic balance. Where the shell keeps
//! a reflection that the Hopf eigenvector has (κ or θ → π/n − θ, checked on
//! the field to round-off), the orbits are solved on its fixed subspace, as
//! the perfect shell's standing waves are, and their monodromy assembled in
//! the whole basis from the subspace's and the other block's
//! ([`OrbitSpace::Symmetric`], the default); otherwise, and as its check
//! ([`OrbitSpace::Whole`]), in the whole basis. The other block has no
//! neutral multiplier (the perfect shell's companion block has the
//! rotation's). An axisymmetric shape (k = 0) keeps O(2): there the perfect
//! shell's wave analysis applies unchanged to the imperfect field.
//!
//! Where a branch loses stability is the point of the modal interactions:
//! on the seed case (`tests/nonlinear_imperfect_orbits.rs`) the first
//! branch's stable stretch ends at a torus with |arg μ| = 4e-4 (a slow
//! modulation of the standing wave; whether the motion beyond it is what
//! is left of the perfect shell's travelling wave is not followed here), and the
//! second branch has a branch point (a real μ through 1 off its subspace:
//! orbits that are neither standing wave bifurcate there).

use super::bifurcation::{Bifurcation, BifurcationKind, pairs, signed_nearest};
use super::symmetry::FixedSubspace;
use super::travelling::bracketed_zero;
use crate::error::{Error, Result};
use crate::nonlinear::model::imperfection::{ImperfectOscillation, ImperfectShell};
use crate::nonlinear::orbits::continuation::{
    BranchEnd, ContinuationOptions, HopfType, PeriodicSolver, continue_branch_until,
    orbit_with_amplitude_between,
};
use crate::nonlinear::orbits::fourier::FourierSeries;
use crate::nonlinear::orbits::harmonic_balance::monodromy_interpolated;
use crate::nonlinear::orbits::periodic::{
    PeriodicOrbit, PeriodicSystem, Scales, deflated, floquet_max, floquet_multipliers,
};
use faer::Mat;
use num_complex::Complex64;

/// The branch born at one Hopf point of the imperfect shell.
#[derive(Debug, Clone)]
pub struct ImperfectBranch {
    /// The Hopf point: p∞ and ω (rad/s).
    pub p_c: f64,
    pub omega: f64,
    /// The basis coordinate the amplitudes are measured on.
    pub lead: usize,
    pub hopf_type: HopfType,
    /// The coordinates of the fixed subspace its orbits were solved on
    /// (`None`: the whole basis); its orbits are given in the whole basis.
    pub subspace: Option<Vec<usize>>,
    /// Orbits of x (about the static equilibrium), stability in the whole basis.
    pub orbits: Vec<PeriodicOrbit>,
    pub end: BranchEnd,
    /// Its located bifurcations (by orbit), and why others were not located.
    pub bifurcations: Vec<Bifurcation>,
    pub notes: Vec<String>,
}

/// The lowest stable limit cycle over the branches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImperfectStable {
    /// Index of the branch (0: born at the first Hopf point).
    pub branch: usize,
    pub p_inf: f64,
    /// A/h about the static equilibrium (0: the Hopf point of a
    /// supercritical branch whose first orbit is stable).
    pub amplitude: f64,
    pub freq_hz: f64,
}

/// The critical eigenvector (2N entries) of the linearisation of `osc`
/// about its static equilibrium at the Hopf point `(p_c, ω)`: the
/// eigenvalue nearest iω.
fn hopf_eigenvector(
    osc: &ImperfectOscillation<'_>,
    p_c: f64,
    omega: f64,
) -> Result<Vec<Complex64>> {
    let n2 = 2 * osc.coordinates();
    let a = osc.vector_field_jacobian(p_c, &vec![0.0; n2]);
    let evd = a.eigen().map_err(|e| Error::Eigen(format!("{e:?}")))?;
    let ev = evd.S().column_vector();
    let best = (0..n2)
        .min_by(|&i, &j| {
            let d = |k: usize| ev[k].re.abs() + (ev[k].im - omega).abs();
            d(i).total_cmp(&d(j))
        })
        .ok_or_else(|| Error::Other("imperfection: empty basis".into()))?;
    let u = evd.U();
    Ok((0..n2).map(|i| u[(i, best)]).collect())
}

/// The coordinate an orbit born at `(p_c, ω)` of `osc` is measured on: of
/// the shell's lead mode and its sin companion (same n and axial shape),
/// the one with the larger component in the critical eigenvector about the
/// static equilibrium (for a cos-only shape the eigenvector is even or odd
/// under κ, so one of the two is zero).
pub fn branch_lead(osc: &ImperfectOscillation<'_>, p_c: f64, omega: f64) -> Result<usize> {
    let shell = osc.shell();
    let basis = &shell.system.basis;
    let lead = shell.system.lead;
    let l = &basis[lead];
    let companion = basis
        .iter()
        .position(|m| m.n == l.n && m.axial == l.axial && m.trig != l.trig && m.n > 0);
    let Some(companion) = companion else {
        return Ok(lead);
    };
    let v = hopf_eigenvector(osc, p_c, omega)?;
    Ok(if v[companion].norm() > v[lead].norm() {
        companion
    } else {
        lead
    })
}

/// Where a branch's orbits are solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrbitSpace {
    /// On the fixed subspace of a reflection the shell keeps and the Hopf
    /// eigenvector has, where there is one (else the whole basis); the
    /// multipliers always the whole basis'.
    Symmetric,
    /// The whole basis (the check of the symmetric one).
    Whole,
}

/// The fixed subspace (coordinates, ascending, holding `lead`) of a
/// reflection `osc` is equivariant under and the critical eigenvector `v`
/// is fixed by: of κ (θ → −θ) and R(π/n)κ (θ → π/n − θ, n the lead's wave
/// number), the first that maps every coordinate to ± itself (to 1e-12),
/// keeps the field at a test state at p_c to 1e-12 of it (as the symmetry
/// tests measure: round-off) and fixes v to 1e-8 of it; `None` without one.
fn kept_reflection(
    osc: &ImperfectOscillation<'_>,
    p_c: f64,
    v: &[Complex64],
    lead: usize,
) -> Option<Vec<usize>> {
    let sys = &osc.shell().system;
    let n = sys.basis_size();
    let act = super::symmetry::O2Action::of_system(sys);
    let k = sys.basis[lead].n as f64;
    let turn = act.check_rotations().is_ok() && k > 0.0;
    type Reflection<'a> = Box<dyn Fn(&[f64]) -> Vec<f64> + 'a>;
    let candidates: Vec<Reflection<'_>> = {
        let mut c: Vec<Reflection<'_>> = vec![Box::new(|z: &[f64]| act.reflect(z))];
        if turn {
            let act = &act;
            c.push(Box::new(move |z: &[f64]| {
                act.rotate(std::f64::consts::PI / k, &act.reflect(z))
            }));
        }
        c
    };
    let h = osc.length_scale();
    let y: Vec<f64> = (0..2 * n)
        .map(|i| 0.1 * h * (0.3 + 0.37 * i as f64).sin() * if i < n { 1.0 } else { 3e3 })
        .collect();
    let mut f = vec![0.0; 2 * n];
    osc.vector_field(p_c, &y, &mut f);
    let size = f.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    'next: for g in &candidates {
        let mut keep = Vec::new();
        for i in 0..n {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            let ge = g(&e);
            let sign = ge[i];
            if (sign.abs() - 1.0).abs() > 1e-12
                || ge
                    .iter()
                    .enumerate()
                    .any(|(j, x)| j != i && x.abs() > 1e-12)
            {
                continue 'next;
            }
            if sign > 0.0 {
                keep.push(i);
            }
        }
        if !keep.contains(&lead) {
            continue;
        }
        let mut a = vec![0.0; 2 * n];
        osc.vector_field(p_c, &g(&y), &mut a);
        let gf = g(&f);
        let defect = a
            .iter()
            .zip(&gf)
            .fold(0.0f64, |m, (x, z)| m.max((x - z).abs()));
        // NaN (an equilibrium that did not converge) is no symmetry either.
        if defect.is_nan() || defect > 1e-12 * size {
            continue;
        }
        let (re, im): (Vec<f64>, Vec<f64>) = v.iter().map(|z| (z.re, z.im)).unzip();
        let vsize = v.iter().fold(0.0f64, |m, z| m.max(z.norm()));
        let moved = |w: &[f64]| {
            g(w).iter()
                .zip(w)
                .fold(0.0f64, |m, (x, z)| m.max((x - z).abs()))
        };
        if moved(&re).max(moved(&im)) <= 1e-8 * vsize {
            return Some(keep);
        }
    }
    None
}

/// A subspace orbit of `sub` in the whole basis: its state and series
/// embedded, and its monodromy the whole basis'. The field keeps the
/// subspace's reflection, so at the orbit's states the Jacobian is block
/// diagonal (the subspace's coordinates and the others): the subspace's
/// block is the orbit's own monodromy (the harmonic balance's, in `steps`
/// steps), the other block is integrated in `steps` RK4 steps on the
/// trigonometric interpolant of the whole Jacobian at the harmonic
/// balance's N = (d + 1)H + 1 samples (as the perfect shell's companion
/// block, `standing_wave_stability`). Where a sample couples the blocks by
/// more than 1e-9 of its largest entry, the whole monodromy is integrated
/// on the samples instead.
fn in_whole_basis(
    full: &ImperfectOscillation<'_>,
    sub: &FixedSubspace<'_, ImperfectOscillation<'_>>,
    o: &PeriodicOrbit,
    steps: usize,
    degree: usize,
) -> Result<PeriodicOrbit> {
    let n = full.coordinates();
    let se = o.series.as_ref().ok_or_else(|| {
        Error::Other(
            "imperfect orbit on a subspace: no Fourier series (harmonic balance only)".into(),
        )
    })?;
    let m = se.coordinates;
    let mut series = FourierSeries::zeros(n, se.harmonics);
    for b in 0..2 * se.harmonics + 1 {
        for (k, &i) in sub.kept().iter().enumerate() {
            series.coef[b * n + i] = se.coef[b * m + k];
        }
    }
    let kept = sub.kept();
    let sym: Vec<usize> = kept
        .iter()
        .copied()
        .chain(kept.iter().map(|i| n + i))
        .collect();
    let rest: Vec<usize> = (0..n).filter(|i| !kept.contains(i)).collect();
    let off: Vec<usize> = rest
        .iter()
        .copied()
        .chain(rest.iter().map(|i| n + i))
        .collect();
    let samples = (degree + 1) * se.harmonics + 1;
    let omega = 2.0 * std::f64::consts::PI / o.period;
    let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
    let (mut js, mut jo) = (Vec::new(), Vec::new());
    let (mut largest, mut coupling) = (0.0f64, 0.0f64);
    for k in 0..samples {
        series.eval(
            2.0 * std::f64::consts::PI * k as f64 / samples as f64,
            &mut q,
            &mut dq,
        );
        let mut y = q.clone();
        y.extend(dq.iter().map(|v| omega * v));
        let j = full.vector_field_jacobian(o.p_inf, &y);
        for r in 0..2 * n {
            js.extend((0..2 * n).map(|c| j[(r, c)]));
            for c in 0..2 * n {
                largest = largest.max(j[(r, c)].abs());
            }
        }
        for &r in &sym {
            for &c in &off {
                coupling = coupling.max(j[(r, c)].abs()).max(j[(c, r)].abs());
            }
        }
        for &r in &off {
            jo.extend(off.iter().map(|&c| j[(r, c)]));
        }
    }
    let own = o
        .monodromy
        .as_ref()
        .filter(|(st, mm)| *st == steps && mm.nrows() == sym.len());
    let mono = match own {
        Some((_, ms)) if coupling <= 1e-9 * largest => {
            let mo = monodromy_interpolated(rest.len(), &jo, samples, o.period, steps);
            let mut whole = Mat::<f64>::zeros(2 * n, 2 * n);
            for (a, &r) in sym.iter().enumerate() {
                for (b, &c) in sym.iter().enumerate() {
                    whole[(r, c)] = ms[(a, b)];
                }
            }
            for (a, &r) in off.iter().enumerate() {
                for (b, &c) in off.iter().enumerate() {
                    whole[(r, c)] = mo[(a, b)];
                }
            }
            whole
        }
        _ => monodromy_interpolated(n, &js, samples, o.period, steps),
    };
    let fm = floquet_max(&mono, o.period, o.p_inf)?;
    Ok(PeriodicOrbit {
        y0: sub.embed(&o.y0),
        floquet_max: fm,
        stable: fm < 1.0 + 1e-6,
        series: Some(series),
        monodromy: Some((steps, mono)),
        ..o.clone()
    })
}

/// The branches born at the first `count` Hopf points of `shell` in
/// (0, `p_max`] (bisected to `rel`), each continued by `opts` (with
/// `opts.stop`, ending where [`crate::nonlinear::orbits::continuation::BranchStop`]
/// says, each orbit's stability the whole basis'), solved on the kept
/// reflection's fixed subspace where there is one ([`OrbitSpace::Symmetric`]).
/// An error for the perfect shell (every amplitude zero): its pair is
/// double, the waves of [`super::branches`] are its orbits.
pub fn imperfect_branches(
    shell: &ImperfectShell,
    p_max: f64,
    count: usize,
    rel: f64,
    opts: &ContinuationOptions,
) -> Result<Vec<ImperfectBranch>> {
    imperfect_branches_in(shell, p_max, count, rel, opts, OrbitSpace::Symmetric)
}

/// [`imperfect_branches`] with the orbits solved in `space`.
pub fn imperfect_branches_in(
    shell: &ImperfectShell,
    p_max: f64,
    count: usize,
    rel: f64,
    opts: &ContinuationOptions,
    space: OrbitSpace,
) -> Result<Vec<ImperfectBranch>> {
    if shell.terms.is_none() {
        return Err(Error::Other(
            "imperfection: every amplitude is zero; the perfect shell's double Hopf point has \
             the standing and travelling waves of its O(2) symmetry"
                .into(),
        ));
    }
    let hopf = shell.hopf_points(p_max, count, rel)?;
    hopf.into_iter()
        .map(|(p_c, omega)| {
            let lead = branch_lead(&ImperfectOscillation::new(shell), p_c, omega)?;
            let osc = ImperfectOscillation::new(shell).with_lead(lead);
            let degree = match &opts.solver {
                PeriodicSolver::HarmonicBalance(o) => Some(o.degree),
                PeriodicSolver::Shooting => None,
            };
            let keep = match (space, degree) {
                (OrbitSpace::Symmetric, Some(_)) => {
                    let v = hopf_eigenvector(&osc, p_c, omega)?;
                    kept_reflection(&osc, p_c, &v, lead)
                }
                _ => None,
            };
            let (orbits, end, subspace, located) = match keep {
                None => {
                    let (o, e) = continue_branch_until(&osc, p_c, omega, opts, |o| Ok(o.stable))?;
                    (o, e, None, None)
                }
                Some(keep) => {
                    let sub = FixedSubspace::new(&osc, keep.clone())?;
                    let steps = Scales::of_hopf(&sub, p_c, omega).steps;
                    let degree = degree.expect("harmonic balance");
                    // Each orbit in the whole basis once: inside the stop
                    // rule's verdicts (in order) where there is one, after.
                    let mut whole: Vec<PeriodicOrbit> = Vec::new();
                    let (orbits, end) = continue_branch_until(&sub, p_c, omega, opts, |o| {
                        let w = in_whole_basis(&osc, &sub, o, steps, degree)?;
                        let st = w.stable;
                        whole.push(w);
                        Ok(st)
                    })?;
                    whole.truncate(orbits.len());
                    for o in &orbits[whole.len()..] {
                        whole.push(in_whole_basis(&osc, &sub, o, steps, degree)?);
                    }
                    // Located on the subspace, judged in the whole basis.
                    let located = bifurcations_on(
                        &sub,
                        &|o: &PeriodicOrbit| in_whole_basis(&osc, &sub, o, steps, degree),
                        &osc,
                        &orbits,
                        &whole,
                        p_c,
                        omega,
                        opts,
                    )?;
                    (whole, end, Some(keep), Some(located))
                }
            };
            let hopf_type = HopfType::from_first_orbit(p_c, orbits[0].p_inf);
            let (bifurcations, mut notes) = match located {
                Some(l) => l,
                None => branch_bifurcations(&osc, &orbits, p_c, omega, opts)?,
            };
            if let Some(why) = end.failure() {
                notes.insert(0, why.to_string());
            }
            Ok(ImperfectBranch {
                p_c,
                omega,
                lead,
                hopf_type,
                subspace,
                orbits,
                end,
                bifurcations,
                notes,
            })
        })
        .collect()
}

/// The lowest p∞ of an orbit stable in the whole basis over `branches`, of
/// a located bifurcation next to a stable orbit (a stable stretch ends
/// there), or the Hopf point of a supercritical branch whose first orbit is
/// stable (its stable orbits shrink onto it); `None` when no orbit is
/// stable: the perfect shell's rule ([`super::branches::lowest_stable`]).
pub fn lowest_stable_imperfect(branches: &[ImperfectBranch]) -> Option<ImperfectStable> {
    let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
    let mut best: Option<ImperfectStable> = None;
    for (k, b) in branches.iter().enumerate() {
        let mut offer = |p: ImperfectStable| {
            if best.is_none_or(|x| p.p_inf < x.p_inf) {
                best = Some(p);
            }
        };
        if b.hopf_type == HopfType::Supercritical && b.orbits.first().is_some_and(|o| o.stable) {
            offer(ImperfectStable {
                branch: k,
                p_inf: b.p_c,
                amplitude: 0.0,
                freq_hz: hz(b.omega),
            });
        }
        for o in b.orbits.iter().filter(|o| o.stable) {
            offer(ImperfectStable {
                branch: k,
                p_inf: o.p_inf,
                amplitude: o.amplitude,
                freq_hz: o.freq_hz(),
            });
        }
        let stable = |i: usize| b.orbits.get(i).is_some_and(|o| o.stable);
        for f in &b.bifurcations {
            if stable(f.orbit) || stable(f.orbit + 1) {
                offer(ImperfectStable {
                    branch: k,
                    p_inf: f.p_inf,
                    amplitude: f.amplitude,
                    freq_hz: f.freq_hz,
                });
            }
        }
    }
    best
}

/// The Floquet multipliers of a harmonic-balance orbit of `s` in the whole
/// basis without the trivial one: its monodromy (the harmonic balance's)
/// deflated by ẏ(0) = f(y(0)), velocities scaled by 1/ω₀ so the reflector
/// mixes entries of one order ([`deflated`]).
pub fn nontrivial_multipliers<S: PeriodicSystem + ?Sized>(
    s: &S,
    o: &PeriodicOrbit,
) -> Result<Vec<Complex64>> {
    let (_, m) = o.monodromy.as_ref().ok_or_else(|| {
        Error::Other("imperfect orbit: no monodromy (a harmonic-balance orbit has one)".into())
    })?;
    let n2 = m.nrows();
    let w0 = 2.0 * std::f64::consts::PI / o.period;
    let sc = |i: usize| if i < n2 / 2 { 1.0 } else { 1.0 / w0 };
    let mut f = vec![0.0; n2];
    s.vector_field(o.p_inf, &o.y0, &mut f);
    let scaled = Mat::from_fn(n2, n2, |r, c| m[(r, c)] * sc(r) / sc(c));
    let v: Vec<f64> = f.iter().enumerate().map(|(i, x)| x * sc(i)).collect();
    let eig = |b: &Mat<f64>| {
        floquet_multipliers(b, o.period).ok_or_else(|| {
            Error::Eigen(format!(
                "Floquet multipliers at p_inf = {}: no convergence",
                o.p_inf
            ))
        })
    };
    match deflated(&scaled, &v) {
        Some((_, rest, _)) => eig(&rest),
        None => {
            let mut mu = eig(m)?;
            if let Some(k) =
                (0..mu.len()).min_by(|&a, &b| (mu[a] - 1.0).norm().total_cmp(&(mu[b] - 1.0).norm()))
            {
                mu.remove(k);
            }
            Ok(mu)
        }
    }
}

/// The test function of `kind` on the non-trivial multipliers `mu`
/// (bifurcation.rs: sign(∏)·min |factor|); the fold's stands for a real
/// multiplier through +1 (a fold of p or a branch point: without the
/// rotation's neutral direction the two are told apart by p along the branch).
fn test_function(kind: BifurcationKind, mu: &[Complex64]) -> Option<f64> {
    match kind {
        BifurcationKind::Fold | BifurcationKind::BranchPoint => {
            signed_nearest(mu.iter().map(|z| z - 1.0))
        }
        BifurcationKind::PeriodDoubling => signed_nearest(mu.iter().map(|z| z + 1.0)),
        BifurcationKind::Torus => signed_nearest(pairs(mu).map(|(a, b)| a * b - 1.0)),
    }
}

/// The critical multiplier of `kind` at a located point; `None` for a torus
/// factor whose pair is real (a neutral saddle, no bifurcation).
fn critical(kind: BifurcationKind, mu: &[Complex64]) -> Option<Complex64> {
    let nearest = |target: f64| {
        mu.iter()
            .copied()
            .min_by(|a, b| (a - target).norm().total_cmp(&(b - target).norm()))
    };
    match kind {
        BifurcationKind::Fold | BifurcationKind::BranchPoint => nearest(1.0),
        BifurcationKind::PeriodDoubling => nearest(-1.0),
        BifurcationKind::Torus => {
            let (a, _) = pairs(mu).min_by(|x, y| {
                (x.0 * x.1 - 1.0)
                    .norm()
                    .total_cmp(&(y.0 * y.1 - 1.0).norm())
            })?;
            (a.im.abs() > 1e-6 * a.norm()).then_some(if a.im < 0.0 { a.conj() } else { a })
        }
    }
}

/// The bifurcations between consecutive orbits of a branch of `osc`: where
/// a test function changes sign, located by [`bracketed_zero`] on
/// q_lead(0)/h over amplitude-prescribed orbits (as the perfect shell's
/// standing waves are); a real +1 crossing is a fold where p∞ turns between
/// the two orbits' neighbours, else a branch point. Returns them and why
/// any sign change was not located.
pub fn branch_bifurcations(
    osc: &ImperfectOscillation<'_>,
    orbits: &[PeriodicOrbit],
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<(Vec<Bifurcation>, Vec<String>)> {
    bifurcations_on(
        osc,
        &|o: &PeriodicOrbit| Ok(o.clone()),
        osc,
        orbits,
        orbits,
        p_c,
        omega,
        opts,
    )
}

/// [`branch_bifurcations`] of a branch solved on `s` (`orbits`; `whole`
/// the same orbits in the whole basis, `to_whole` the map), the
/// amplitude-prescribed orbits of the bracketing solved on `s` and judged
/// by their multipliers in the whole basis.
#[allow(clippy::too_many_arguments)]
fn bifurcations_on<S: PeriodicSystem + ?Sized>(
    s: &S,
    to_whole: &dyn Fn(&PeriodicOrbit) -> Result<PeriodicOrbit>,
    osc: &ImperfectOscillation<'_>,
    orbits: &[PeriodicOrbit],
    whole: &[PeriodicOrbit],
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<(Vec<Bifurcation>, Vec<String>)> {
    let (lead, h) = (s.lead(), s.length_scale());
    let mu: Vec<Vec<Complex64>> = whole
        .iter()
        .map(|o| nontrivial_multipliers(osc, o))
        .collect::<Result<_>>()?;
    let (mut found, mut notes) = (Vec::new(), Vec::new());
    for kind in [
        BifurcationKind::Fold,
        BifurcationKind::PeriodDoubling,
        BifurcationKind::Torus,
    ] {
        for k in 0..orbits.len().saturating_sub(1) {
            let (Some(ga), Some(gb)) =
                (test_function(kind, &mu[k]), test_function(kind, &mu[k + 1]))
            else {
                continue;
            };
            if ga * gb >= 0.0
                || (kind == BifurcationKind::Torus
                    && critical(kind, &mu[k]).is_none()
                    && critical(kind, &mu[k + 1]).is_none())
            {
                continue;
            }
            type Point = (PeriodicOrbit, Vec<Complex64>);
            let at = |near: &Point, other: &Point, a: f64| -> Result<Point> {
                let o = orbit_with_amplitude_between(s, &near.0, &other.0, a, p_c, omega, opts)?;
                let m = nontrivial_multipliers(osc, &to_whole(&o)?)?;
                Ok((o, m))
            };
            let located = match bracketed_zero(
                (orbits[k].clone(), mu[k].clone()),
                (orbits[k + 1].clone(), mu[k + 1].clone()),
                |pt: &Point| test_function(kind, &pt.1).unwrap_or(0.0),
                |pt: &Point| pt.0.y0[lead] / h,
                at,
            ) {
                Ok(l) => l,
                Err(e) => {
                    notes.push(format!(
                        "{} between orbits {k} and {} not located: {e}",
                        kind.as_str(),
                        k + 1
                    ));
                    continue;
                }
            };
            let Some(multiplier) = critical(kind, &located.1) else {
                continue;
            };
            let kind = match kind {
                BifurcationKind::Fold => {
                    let p = |i: usize| orbits[i.min(orbits.len() - 1)].p_inf;
                    let d = [
                        p(k) - p(k.saturating_sub(1)),
                        p(k + 1) - p(k),
                        p(k + 2) - p(k + 1),
                    ];
                    if d[0] * d[1] < 0.0 || d[1] * d[2] < 0.0 || d[0] * d[2] < 0.0 {
                        BifurcationKind::Fold
                    } else {
                        BifurcationKind::BranchPoint
                    }
                }
                other => other,
            };
            found.push(Bifurcation {
                kind,
                orbit: k,
                p_inf: located.0.p_inf,
                amplitude: located.0.amplitude,
                freq_hz: located.0.freq_hz(),
                multiplier,
            });
        }
    }
    found.sort_by_key(|b| b.orbit);
    Ok((found, notes))
}
