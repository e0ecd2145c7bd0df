//! Pseudo-arclength continuation in p∞ of periodic orbits from the Hopf
//! point, each orbit found by either solver of [`PeriodicSolver`]: harmonic
//! balance ([`hb`], the default) or shooting (below, its independent check),
//! with their Floquet multipliers (Seydel, *Practical Bifurcation and Stability Analysis*,
//! 3rd ed., §7.3–7.5; Nayfeh & Balachandran, *Applied Nonlinear Dynamics*, §6).
//!
//! ```text
//! ẏ = f(y, p),  y = (q, q̇),   φ_T(y₀, p): the RK4 flow over T in K fixed steps (dt = T/K)
//! R(y₀, T, p) = [ φ_T(y₀) − y₀ ;  y₀[q̇_lead] ] = 0          (periodicity + phase: q̇_lead(0) = 0)
//! ∂R/∂(y₀, T) = [ M − I , f(φ_T) ; e_{q̇ lead}ᵀ , 0 ],   M = ∂φ_T/∂y₀ (variational equations
//!               Ẏ = J(y) Y in the same RK4, J exact from the tensors' entries)
//! continuation: X = (y₀/h, T/T₀, p/p_c), [R(X) ; τᵀ(X − X_k) − Δs] = 0, τ the unit secant
//!               of (q_lead/h, T/T₀, p/p_c) (the other components of τ are 0)
//! amplitude:    the same system with τ = e_{q lead}, X_k = 0, Δs = a: q_lead(0)/h = a, p free
//! ```
//!
//! The harmonic balance closes its equations with the same two conditions
//! on the same observables (q̇_lead(0) = 0; τ·(q_lead(0)/h, T/T₀, p/p_c) =
//! τ·X_k + Δs, or q_lead(0)/h = a), so both solvers sample one branch the
//! same way; its predictor is the secant of the whole orbit (series, T, p).
//!
//! Start (Seydel ch. 7; Kuznetsov, *Elements of Applied Bifurcation Theory*,
//! ch. 3 and 10): the first orbit has its amplitude prescribed (q_lead(0)/h =
//! `first_amplitude`, from the Hopf eigenvector) and p free, which is regular
//! on both sides of the Hopf point. Its side tells the Hopf point's type: p > p_c
//! supercritical, p < p_c subcritical (the small orbits exist before the onset
//! and are unstable; the branch turns back at a fold to larger, stable ones).
//! Past a supercritical point the branch then starts as it always did, at
//! the fixed p = p_c(1 + 10⁻³), p_c(1 + 2·10⁻³) (the harmonic balance from the
//! probe scaled by the normal form: from the eigenvector's size it can fall
//! onto the trivial solution); before a subcritical one its first two orbits are the
//! amplitude-prescribed ones at a and √2 a (if the amplitude-prescribed orbit
//! does not converge, the fixed-p start is tried, and both reasons reported
//! if it fails too). Pseudo-arclength then passes folds;
//! [`fold_point`] locates one (the extremum of p along the branch) by
//! successive parabolic interpolation of p(a) over amplitude-prescribed orbits.
//!
//! Floquet multipliers: the eigenvalues μ of the monodromy matrix M; one is
//! the trivial μ = 1 (the phase shift), the orbit is stable when every other
//! |μ| < 1 (`floquet_max`). A fold is where the branch's dp/ds changes sign.
//!
//! The kernel works on any [`PeriodicSystem`] (the shell's
//! [`crate::nonlinear::NonlinearModalSystem`], or a given small system in the tests).

pub use super::branch_end::{BranchEnd, BranchStop, StopRule};
use super::fourier::FourierSeries;
use super::harmonic_balance::{self as hb, Closure, HarmonicBalanceOptions, HbGuess};
use super::periodic::{PeriodicOrbit, PeriodicSystem, Scales, floquet_max};
use super::rk4::Rk4;
use super::whole_series::{whole_step, whole_tangent};
use crate::error::{Error, Result};
use faer::Mat;
use faer::linalg::solvers::Solve;
use std::f64::consts::PI;

/// Which side of the Hopf point the small orbits lie on (normal form,
/// Kuznetsov ch. 3: the sign of the first Lyapunov coefficient).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HopfType {
    /// Small orbits for p > p_c, stable: the amplitude grows like √(p − p_c).
    Supercritical,
    /// Small orbits for p < p_c, unstable: flutter jumps to a large orbit.
    Subcritical,
}

impl HopfType {
    /// From the Hopf point and the first (small) orbit of its branch.
    pub fn from_first_orbit(p_c: f64, first_p: f64) -> Self {
        if first_p >= p_c {
            HopfType::Supercritical
        } else {
            HopfType::Subcritical
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            HopfType::Supercritical => "supercritical",
            HopfType::Subcritical => "subcritical",
        }
    }
}

/// Options of the shooting and the continuation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuationOptions {
    /// Newton tolerance on the scaled residual |R| / h.
    pub tol: f64,
    pub max_iterations: usize,
    /// Orbits on the branch.
    pub orbits: usize,
    /// Arclength step in the scaled variables (y/h, T/T₀, p/p_c).
    pub step: f64,
    /// A/h of the first orbit (from the Hopf eigenvector).
    pub first_amplitude: f64,
    /// How each orbit is found (`tol` and `max_iterations` are the
    /// shooting's; the harmonic balance has its own).
    pub solver: PeriodicSolver,
    /// Where the branch ends before `orbits` ([`BranchStop`]); `None`: at
    /// `orbits` (or a failed corrector).
    pub stop: Option<BranchStop>,
    /// Every arclength step measured in the whole series `(Q/h, T/T₀,
    /// p/p_c)` from the first (harmonic balance only); `false`: in the
    /// observed triple `(q_lead/h, T/T₀, p/p_c)` until both of its restarts
    /// fail, in the whole series from there ([`continue_branch_until`]).
    pub whole_series: bool,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        Self {
            tol: 1e-9,
            max_iterations: 12,
            orbits: 20,
            step: 0.05,
            first_amplitude: 0.05,
            solver: PeriodicSolver::HarmonicBalance(HarmonicBalanceOptions::default()),
            stop: None,
            whole_series: false,
        }
    }
}

/// The periodic-orbit solver of a branch (`[nonlinear] periodic_solver`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PeriodicSolver {
    /// Fourier coefficients of q, ω and p by Newton ([`hb`]); Floquet
    /// multipliers from one RK4 pass of the variational equations on it.
    HarmonicBalance(HarmonicBalanceOptions),
    /// Newton on the RK4 period map with its variational equations.
    Shooting,
}

impl PeriodicSolver {
    pub fn as_str(&self) -> &'static str {
        match self {
            PeriodicSolver::HarmonicBalance(_) => "harmonic-balance",
            PeriodicSolver::Shooting => "shooting",
        }
    }
}

/// A start for either solver: a state y(0) (q̇_lead = 0) and, from a
/// harmonic-balance orbit, its series; both unscaled.
#[derive(Debug, Clone)]
struct Guess {
    y0: Vec<f64>,
    series: Option<FourierSeries>,
    period: f64,
    p_inf: f64,
}

impl Guess {
    fn of(o: &PeriodicOrbit) -> Self {
        Self {
            y0: o.y0.clone(),
            series: o.series.clone(),
            period: o.period,
            p_inf: o.p_inf,
        }
    }

    /// The guess with its state times `f` (its series by the normal form's
    /// orders: [`FourierSeries::scaled_as_hopf_orbit`]).
    fn scaled(mut self, f: f64) -> Self {
        self.y0.iter_mut().for_each(|v| *v *= f);
        if let Some(se) = &mut self.series {
            *se = se.scaled_as_hopf_orbit(f);
        }
        self
    }

    /// The harmonic balance's start: its series, or the harmonic motion
    /// through y(0) at the guess' frequency.
    fn hb(&self, n: usize, opts: &HarmonicBalanceOptions) -> HbGuess {
        let series = match &self.series {
            Some(se) => se.clone(),
            None => FourierSeries::harmonic(
                &self.y0[..n],
                &self.y0[n..],
                2.0 * PI / self.period,
                opts.first_harmonics,
            ),
        };
        HbGuess {
            series,
            period: self.period,
            p_inf: self.p_inf,
        }
    }
}

/// (q_lead(0)/h, T/T₀, p/p_c) of an orbit: what the arclength measures.
fn observed<S: PeriodicSystem + ?Sized>(s: &S, sc: &Scales, o: &PeriodicOrbit) -> [f64; 3] {
    [
        o.y0[s.lead()] / s.length_scale(),
        o.period / sc.t0,
        o.p_inf / sc.p_c,
    ]
}

/// The orbit at fixed p∞ from `g` with the branch's solver.
fn orbit_at_p<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    g: &Guess,
    p_inf: f64,
    opts: &ContinuationOptions,
) -> Result<PeriodicOrbit> {
    match &opts.solver {
        PeriodicSolver::Shooting => periodic_orbit(s, p_inf, &g.y0, g.period, sc.steps, opts),
        PeriodicSolver::HarmonicBalance(o) => hb_orbit(s, sc, g, Closure::FixedP(p_inf), o, || {
            format!("harmonic balance at p_inf = {p_inf}")
        }),
    }
}

/// The harmonic balance's orbit from `g`; an error naming the orbit
/// (`what`) when Newton leaves the physical range.
fn hb_orbit<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    g: &Guess,
    closure: Closure,
    o: &HarmonicBalanceOptions,
    what: impl Fn() -> String,
) -> Result<PeriodicOrbit> {
    hb::solve(s, sc, g.hb(s.coordinates(), o), closure, o)?
        .ok_or_else(|| Error::Other(format!("{}: Newton left the physical range", what())))
}

/// The orbit with q_lead(0)/h = a and p free, from `g` (module docs).
fn orbit_with_amplitude<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    g: &Guess,
    a: f64,
    opts: &ContinuationOptions,
) -> Result<PeriodicOrbit> {
    match &opts.solver {
        PeriodicSolver::Shooting => {
            let h = s.length_scale();
            let mut x: Vec<f64> = g.y0.iter().map(|v| v / h).collect();
            x.push(g.period / sc.t0);
            x.push(g.p_inf / sc.p_c);
            orbit_at_amplitude(s, sc, x, a, opts)
        }
        PeriodicSolver::HarmonicBalance(o) => {
            let closure = Closure::Linear {
                c: [1.0, 0.0, 0.0],
                rhs: a,
            };
            hb_orbit(s, sc, g, closure, o, || {
                format!("continuation: the orbit of amplitude q_lead/h = {a}")
            })
        }
    }
}

/// One pseudo-arclength step of length `ds` past `b` along the secant from
/// `a`; `None` when the corrector does not converge, or converges farther
/// than 2 ds from `b` (the arclength condition is a hyperplane, which a
/// turning branch can cross again elsewhere: the corrector has jumped to
/// another part of the branch, and the step is halved as for a failure).
fn arclength_step<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    a: &PeriodicOrbit,
    b: &PeriodicOrbit,
    tau: [f64; 3],
    ds: f64,
    opts: &ContinuationOptions,
) -> Result<Option<PeriodicOrbit>> {
    let ob = observed(s, sc, b);
    Ok(arclength_corrector(s, sc, a, b, tau, ds, opts)?
        .filter(|o| distance(&observed(s, sc, o), &ob) <= 2.0 * ds))
}

/// A branch's tangent at one harmonic-balance orbit ([`hb::tangent`]): the
/// step of the unknowns (series, T, p, unscaled) per unit of observed
/// arclength, and its unit observed direction; `None` for shooting orbits
/// or where the bordered system is singular.
struct Tangent {
    series: FourierSeries,
    period: f64,
    p_inf: f64,
    observed: [f64; 3],
}

fn tangent_at<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    b: &PeriodicOrbit,
    secant: [f64; 3],
    opts: &ContinuationOptions,
) -> Option<Tangent> {
    let PeriodicSolver::HarmonicBalance(o) = &opts.solver else {
        return None;
    };
    let g = Guess::of(b).hb(s.coordinates(), o);
    let (dq, dt, dp) = hb::tangent(s, sc, &g, secant, o)?;
    let n = s.coordinates();
    let lead = s.lead();
    let da = dq.coef[lead]
        + (1..=dq.harmonics)
            .map(|k| dq.coef[(2 * k - 1) * n + lead])
            .sum::<f64>();
    let norm = (da * da + dt * dt + dp * dp).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return None;
    }
    let h = s.length_scale();
    let mut series = dq;
    series.coef.iter_mut().for_each(|v| *v *= h / norm);
    Some(Tangent {
        series,
        period: dt * sc.t0 / norm,
        p_inf: dp * sc.p_c / norm,
        observed: [da / norm, dt / norm, dp / norm],
    })
}

/// One pseudo-arclength step of length `ds` from `b` along its tangent `t`
/// (the predictor and the hyperplane's normal both the tangent at `b`:
/// the restart after a failed secant step), filtered as [`arclength_step`].
fn tangent_step<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    b: &PeriodicOrbit,
    t: &Tangent,
    ds: f64,
    opts: &ContinuationOptions,
) -> Result<Option<PeriodicOrbit>> {
    let PeriodicSolver::HarmonicBalance(o) = &opts.solver else {
        return Ok(None);
    };
    let ob = observed(s, sc, b);
    let gb = Guess::of(b).hb(s.coordinates(), o);
    let mut series = gb.series.clone();
    for (v, d) in series.coef.iter_mut().zip(&t.series.coef) {
        *v += ds * d;
    }
    let guess = HbGuess {
        series,
        period: b.period + ds * t.period,
        p_inf: b.p_inf + ds * t.p_inf,
    };
    let c = t.observed;
    let rhs = c.iter().zip(&ob).map(|(t, o)| t * o).sum::<f64>() + ds;
    let orbit = match hb::solve(s, sc, guess, Closure::Linear { c, rhs }, o) {
        Ok(orbit) => orbit,
        Err(Error::HarmonicBalanceNotConverged { .. }) => None,
        Err(e) => return Err(e),
    };
    Ok(orbit.filter(|o| distance(&observed(s, sc, o), &ob) <= 2.0 * ds))
}

/// The harmonic balance's options of a branch (`None`: shooting, which has
/// no whole-series steps).
fn hb_options(opts: &ContinuationOptions) -> Option<&HarmonicBalanceOptions> {
    match &opts.solver {
        PeriodicSolver::HarmonicBalance(o) => Some(o),
        PeriodicSolver::Shooting => None,
    }
}

/// The Euclidean distance of two observed triples.
pub(crate) fn distance(x: &[f64; 3], y: &[f64; 3]) -> f64 {
    x.iter()
        .zip(y)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt()
}

/// The unit secant from the observed triple `xa` to `xb` and the chord's
/// length: the tangent of an arclength step past `xb`.
pub fn unit_secant(xa: &[f64; 3], xb: &[f64; 3]) -> ([f64; 3], f64) {
    let norm = distance(xa, xb);
    ([0, 1, 2].map(|i| (xb[i] - xa[i]) / norm), norm)
}

/// [`arclength_step`]'s corrector.
fn arclength_corrector<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    a: &PeriodicOrbit,
    b: &PeriodicOrbit,
    tau: [f64; 3],
    ds: f64,
    opts: &ContinuationOptions,
) -> Result<Option<PeriodicOrbit>> {
    match &opts.solver {
        PeriodicSolver::Shooting => {
            let n2 = 2 * s.coordinates();
            let xb = pack(sc, s, b);
            let mut t = vec![0.0; xb.len()];
            (t[s.lead()], t[n2], t[n2 + 1]) = (tau[0], tau[1], tau[2]);
            let x: Vec<f64> = xb.iter().zip(&t).map(|(b, t)| b + ds * t).collect();
            correct(s, sc, x, &xb, &t, ds, opts)
        }
        PeriodicSolver::HarmonicBalance(o) => {
            // Predictor: the secant of the whole orbit (series, T, p), of
            // the length that moves the observed triple by ds.
            let n = s.coordinates();
            let (ga, gb) = (Guess::of(a).hb(n, o), Guess::of(b).hb(n, o));
            let nh = ga.series.harmonics.max(gb.series.harmonics);
            let (sa, sb) = (ga.series.resized(nh), gb.series.resized(nh));
            let (oa, ob) = (observed(s, sc, a), observed(s, sc, b));
            let chord = distance(&oa, &ob);
            let f = ds / chord;
            let mut series = sb.clone();
            for (v, (x, y)) in series.coef.iter_mut().zip(sa.coef.iter().zip(&sb.coef)) {
                *v = y + f * (y - x);
            }
            let guess = HbGuess {
                series,
                period: b.period + f * (b.period - a.period),
                p_inf: b.p_inf + f * (b.p_inf - a.p_inf),
            };
            let rhs = tau.iter().zip(&ob).map(|(t, o)| t * o).sum::<f64>() + ds;
            match hb::solve(s, sc, guess, Closure::Linear { c: tau, rhs }, o) {
                Ok(orbit) => Ok(orbit),
                // A corrector that does not converge is a failed step: the
                // branch halves it and retries.
                Err(Error::HarmonicBalanceNotConverged { .. }) => Ok(None),
                Err(e) => Err(e),
            }
        }
    }
}

/// State-space matrix of the linearised system at y = 0: the exact Jacobian
/// of the vector field (central differences resolved Re s only to ~4e-4 1/s
/// and put noise of 1e-8 to 1e-6 on Hopf points).
fn linear_matrix<S: PeriodicSystem + ?Sized>(s: &S, p_inf: f64) -> Mat<f64> {
    s.vector_field_jacobian(p_inf, &vec![0.0; 2 * s.coordinates()])
}

/// `D J D⁻¹` of a state matrix `J = [[0, I], [−K, −C]]` of `m` coordinates,
/// `D = diag(√|K_ii|, 1)`: `[[0, S], [−K S⁻¹, −C]]`, the same eigenvalues at
/// a norm of ω_max instead of ω_max² (the axisymmetric modes' ω² reach 1e10:
/// unscaled, the eigenvalues' round-off ε‖J‖ of 1e-6 1/s put noise of 1e-8
/// on Hopf points).
pub(crate) fn balanced(mut j: Mat<f64>, m: usize) -> Mat<f64> {
    let s: Vec<f64> = (0..m)
        .map(|i| {
            let k = j[(m + i, i)].abs().sqrt();
            if k.is_finite() && k > 0.0 { k } else { 1.0 }
        })
        .collect();
    for r in 0..2 * m {
        for c in 0..2 * m {
            let dr = if r < m { s[r] } else { 1.0 };
            let dc = if c < m { s[c] } else { 1.0 };
            j[(r, c)] *= dr / dc;
        }
    }
    j
}

/// The Hopf point: the lowest p∞ in (0, p_max] where a complex pair of the
/// linearised system crosses to Re s > 0 (200 samples, then bisection to
/// `rel` relative), and ω = Im s there.
pub fn hopf_point<S: PeriodicSystem + ?Sized>(s: &S, p_max: f64, rel: f64) -> Result<(f64, f64)> {
    let growth = |p: f64| -> Result<(f64, f64)> {
        let ev = balanced(linear_matrix(s, p), s.coordinates())
            .eigenvalues()
            .map_err(|e| Error::Eigen(format!("{e:?}")))?;
        let best = ev
            .iter()
            .filter(|z| z.im.abs() > 0.0)
            .max_by(|a, b| a.re.total_cmp(&b.re))
            .copied()
            .ok_or_else(|| Error::Other("no oscillatory eigenvalue".into()))?;
        Ok((best.re, best.im.abs()))
    };
    let samples = 200;
    let mut lo = 0.0;
    let mut hi = None;
    for k in 1..=samples {
        let p = p_max * k as f64 / samples as f64;
        if growth(p)?.0 > 0.0 {
            hi = Some(p);
            break;
        }
        lo = p;
    }
    let mut hi = hi.ok_or(Error::FlutterNotBracketed { p_inf_max: p_max })?;
    while hi - lo > rel * hi {
        let mid = 0.5 * (lo + hi);
        if growth(mid)?.0 > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let p = 0.5 * (lo + hi);
    Ok((p, growth(p)?.1))
}

/// RK4 over one period T in `steps` steps from y0, with the monodromy
/// matrix when `variational`; returns (y(T), M, (max, min) of q_lead).
fn period_map<S: PeriodicSystem + ?Sized>(
    s: &S,
    p_inf: f64,
    y0: &[f64],
    period: f64,
    steps: usize,
    variational: bool,
) -> (Vec<f64>, Option<Mat<f64>>, (f64, f64)) {
    let n2 = y0.len();
    let lead = s.lead();
    let dt = period / steps as f64;
    let f = |y: &[f64], dy: &mut [f64]| s.vector_field(p_inf, y, dy);
    let mut peak = (y0[lead], y0[lead]);
    if !variational {
        let mut y = y0.to_vec();
        let mut rk = Rk4::new(n2);
        let mut g = f;
        for _ in 0..steps {
            rk.step(&mut g, &mut y, dt);
            peak = (peak.0.max(y[lead]), peak.1.min(y[lead]));
        }
        return (y, None, peak);
    }
    // Augmented state (y, Y), Y = ∂y/∂y0 column-major, Ẏ = J(y) Y.
    let mut aug = vec![0.0; n2 * (n2 + 1)];
    aug[..n2].copy_from_slice(y0);
    for i in 0..n2 {
        aug[n2 + i * n2 + i] = 1.0;
    }
    let mut g = |z: &[f64], dz: &mut [f64]| {
        let (y, yy) = z.split_at(n2);
        let (dy, dyy) = dz.split_at_mut(n2);
        let j = s.vector_field_and_jacobian(p_inf, y, dy);
        for c in 0..n2 {
            for r in 0..n2 {
                let mut s = 0.0;
                for k in 0..n2 {
                    s += j[(r, k)] * yy[c * n2 + k];
                }
                dyy[c * n2 + r] = s;
            }
        }
    };
    let mut rk = Rk4::new(aug.len());
    for _ in 0..steps {
        rk.step(&mut g, &mut aug, dt);
        peak = (peak.0.max(aug[lead]), peak.1.min(aug[lead]));
    }
    let m = Mat::from_fn(n2, n2, |r, c| aug[n2 + c * n2 + r]);
    (aug[..n2].to_vec(), Some(m), peak)
}

/// Newton on the period map at fixed p∞ (shooting) from (y0, T).
pub fn periodic_orbit<S: PeriodicSystem + ?Sized>(
    s: &S,
    p_inf: f64,
    y0: &[f64],
    period: f64,
    steps: usize,
    opts: &ContinuationOptions,
) -> Result<PeriodicOrbit> {
    let n2 = y0.len();
    let h = s.length_scale();
    let vel = s.coordinates() + s.lead();
    let mut y = y0.to_vec();
    let mut t = period;
    for it in 0..opts.max_iterations {
        if !(t > 0.0 && y.iter().all(|v| v.is_finite())) {
            break;
        }
        let (yt, m, _) = period_map(s, p_inf, &y, t, steps, true);
        let m = m.expect("variational");
        if !(yt.iter().all(|v| v.is_finite()) && m.norm_max().is_finite()) {
            return Err(Error::Other(format!(
                "shooting diverged at p_inf = {p_inf}: the period map overflowed (iteration {it})"
            )));
        }
        let mut ft = vec![0.0; n2];
        s.vector_field(p_inf, &yt, &mut ft);
        let res: Vec<f64> = (0..n2).map(|i| yt[i] - y[i]).collect();
        let norm = res.iter().fold(y[vel].abs(), |a, v| a.max(v.abs())) / h;
        let jac = Mat::from_fn(n2 + 1, n2 + 1, |r, c| match (r < n2, c < n2) {
            (true, true) => m[(r, c)] - if r == c { 1.0 } else { 0.0 },
            (true, false) => ft[r],
            (false, true) => (c == vel) as u8 as f64,
            (false, false) => 0.0,
        });
        if norm < opts.tol {
            return finish(s, p_inf, y, t, steps, &m, it);
        }
        let rhs = Mat::from_fn(n2 + 1, 1, |r, _| if r < n2 { -res[r] } else { -y[vel] });
        let dx = jac.partial_piv_lu().solve(&rhs);
        for i in 0..n2 {
            y[i] += dx[(i, 0)];
        }
        t += dx[(n2, 0)];
    }
    Err(Error::Other(format!(
        "shooting did not converge at p_inf = {p_inf} in {} iterations",
        opts.max_iterations
    )))
}

fn finish<S: PeriodicSystem + ?Sized>(
    s: &S,
    p_inf: f64,
    y: Vec<f64>,
    t: f64,
    steps: usize,
    m: &Mat<f64>,
    it: usize,
) -> Result<PeriodicOrbit> {
    let h = s.length_scale();
    let (_, _, peak) = period_map(s, p_inf, &y, t, steps, false);
    let finite = y.iter().all(|v| v.is_finite()) && t.is_finite() && t > 0.0;
    if !finite || !(peak.0.is_finite() && peak.1.is_finite()) {
        return Err(Error::Other(format!(
            "continuation: the orbit at p_inf = {p_inf} is not finite (period {t})"
        )));
    }
    let floquet_max = floquet_max(m, t, p_inf)?;
    Ok(PeriodicOrbit {
        p_inf,
        y0: y,
        period: t,
        amplitude: peak.0.abs().max(peak.1.abs()) / h,
        q_max: peak.0 / h,
        q_min: peak.1 / h,
        floquet_max,
        stable: floquet_max < 1.0 + 1e-6,
        iterations: it,
        harmonics: 0,
        series: None,
        monodromy: None,
    })
}

/// The shooting's scaled unknowns X = (y₀/h, T/T₀, p/p_c) of an orbit.
fn pack<S: PeriodicSystem + ?Sized>(sc: &Scales, s: &S, o: &PeriodicOrbit) -> Vec<f64> {
    let mut x: Vec<f64> = o.y0.iter().map(|v| v / s.length_scale()).collect();
    x.push(o.period / sc.t0);
    x.push(o.p_inf / sc.p_c);
    x
}

/// Newton on `[R(X) ; τᵀ(X − X_b) − Δs] = 0` from the predictor `x`
/// (module docs); `None` when it does not converge in `max_iterations`.
#[allow(clippy::too_many_arguments)]
fn correct<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    mut x: Vec<f64>,
    xb: &[f64],
    tau: &[f64],
    ds: f64,
    opts: &ContinuationOptions,
) -> Result<Option<PeriodicOrbit>> {
    let n2 = 2 * s.coordinates();
    let h = s.length_scale();
    let vel = s.coordinates() + s.lead();
    let (p_c, t0, steps) = (sc.p_c, sc.t0, sc.steps);
    for it in 0..opts.max_iterations {
        let y: Vec<f64> = x[..n2].iter().map(|v| v * h).collect();
        let (t, p) = (x[n2] * t0, x[n2 + 1] * p_c);
        // Newton that left the physical range (p∞ ≤ 0, T ≤ 0) or overflowed
        // the period map has diverged.
        if !(p > 0.0 && t > 0.0 && y.iter().all(|v| v.is_finite())) {
            return Ok(None);
        }
        let (yt, m, _) = period_map(s, p, &y, t, steps, true);
        let m = m.expect("variational");
        if !(yt.iter().all(|v| v.is_finite()) && m.norm_max().is_finite()) {
            return Ok(None);
        }
        let mut ft = vec![0.0; n2];
        s.vector_field(p, &yt, &mut ft);
        // ∂φ/∂p by a forward difference (one more period).
        let dp = 1e-6 * p_c;
        let (yp, _, _) = period_map(s, p + dp, &y, t, steps, false);
        let res: Vec<f64> = (0..n2).map(|i| (yt[i] - y[i]) / h).collect();
        let arc: f64 = x
            .iter()
            .zip(xb)
            .zip(tau)
            .map(|((xi, bi), ti)| ti * (xi - bi))
            .sum::<f64>()
            - ds;
        let norm = res
            .iter()
            .fold(y[vel].abs() / h, |a, v| a.max(v.abs()))
            .max(arc.abs());
        if norm < opts.tol {
            return finish(s, p, y, t, steps, &m, it).map(Some);
        }
        let dim = n2 + 2;
        let jac = Mat::from_fn(dim, dim, |r, c| {
            if r < n2 {
                if c < n2 {
                    m[(r, c)] - if r == c { 1.0 } else { 0.0 }
                } else if c == n2 {
                    ft[r] * t0 / h
                } else {
                    (yp[r] - yt[r]) / dp * p_c / h
                }
            } else if r == n2 {
                (c == vel) as u8 as f64
            } else {
                tau[c]
            }
        });
        let rhs = Mat::from_fn(dim, 1, |r, _| {
            if r < n2 {
                -res[r]
            } else if r == n2 {
                -y[vel] / h
            } else {
                -arc
            }
        });
        let dx = jac.partial_piv_lu().solve(&rhs);
        for i in 0..dim {
            x[i] += dx[(i, 0)];
        }
    }
    Ok(None)
}

/// The orbit with `q_lead(0)/h = a` and p free, by Newton from the scaled
/// predictor `x` (module docs: the amplitude condition).
fn orbit_at_amplitude<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    mut x: Vec<f64>,
    a: f64,
    opts: &ContinuationOptions,
) -> Result<PeriodicOrbit> {
    let lead = s.lead();
    let mut tau = vec![0.0; x.len()];
    tau[lead] = 1.0;
    x[lead] = a;
    let zero = vec![0.0; x.len()];
    correct(s, sc, x, &zero, &tau, a, opts)?.ok_or_else(|| {
        Error::Other(format!(
            "continuation: the orbit of amplitude q_lead/h = {a} did not converge in {} iterations",
            opts.max_iterations
        ))
    })
}

/// The Hopf eigenvector as a real initial state: `A v = iω v`, phased so that
/// q̇_lead = 0 and q_lead > 0 (unscaled; the caller scales it).
fn hopf_state<S: PeriodicSystem + ?Sized>(s: &S, p_c: f64, omega: f64) -> Result<Vec<f64>> {
    let n2 = 2 * s.coordinates();
    let (lead, vel) = (s.lead(), s.coordinates() + s.lead());
    let a = linear_matrix(s, p_c);
    let evd = a.eigen().map_err(|e| Error::Eigen(format!("{e:?}")))?;
    let ev = evd.S().column_vector();
    let (mut best, mut dist) = (0, f64::INFINITY);
    for k in 0..n2 {
        let z = ev[k];
        let d = (z.re).abs() + (z.im - omega).abs();
        if d < dist {
            dist = d;
            best = k;
        }
    }
    let u = evd.U();
    let v: Vec<num_complex::Complex64> = (0..n2).map(|i| u[(i, best)]).collect();
    let phase = num_complex::Complex64::new(0.0, 1.0) * v[vel].conj();
    let phase = if phase.norm() > 0.0 {
        phase / phase.norm()
    } else {
        phase + 1.0
    };
    let mut y0: Vec<f64> = v.iter().map(|z| (z * phase).re).collect();
    if y0[lead] < 0.0 {
        y0.iter_mut().for_each(|x| *x = -*x);
    }
    y0[vel] = 0.0;
    Ok(y0)
}

/// The branch of periodic orbits born at the Hopf point `(p_c, ω)`, by
/// pseudo-arclength continuation from the start of the module docs (either
/// side of p_c); its first orbit's side is the Hopf point's [`HopfType`].
pub fn continue_branch<S: PeriodicSystem + ?Sized>(
    s: &S,
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<Vec<PeriodicOrbit>> {
    match continue_branch_partial(s, p_c, omega, opts)? {
        (branch, None) => Ok(branch),
        (_, Some(why)) => Err(Error::Other(why)),
    }
}

/// [`continue_branch`], keeping the orbits found when the corrector fails
/// past the first two: those, and why the branch stopped short (`None`:
/// all `orbits` orbits, or a limit of `opts.stop`).
pub fn continue_branch_partial<S: PeriodicSystem + ?Sized>(
    s: &S,
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<(Vec<PeriodicOrbit>, Option<String>)> {
    let (branch, end) = continue_branch_until(s, p_c, omega, opts, |o| Ok(o.stable))?;
    Ok((branch, end.failure().map(str::to_string)))
}

/// [`continue_branch_partial`] ending where `opts.stop` says
/// ([`BranchStop`]), each orbit's stability given by `stable` (called once
/// per orbit, in order, only with a stop: the whole basis' verdict of an
/// orbit found on a subspace); the orbits and why the branch ended.
///
/// The arclength step: the secant of the last two orbits predicts; a
/// failed step (the corrector does not converge, lands farther than two
/// steps away, falls onto the trivial equilibrium, or needs 40 % more
/// harmonics than the last orbit: the orbit changing faster than the step)
/// is halved, down to 1/32 of the step, as a branch always did; where that
/// fails too the predictor restarts from the last orbit alone, along its
/// tangent (the bordered Jacobian's null vector, [`hb::tangent`]; the
/// arclength's hyperplane normal to it), at the whole step and halved again
/// down to 1/32; from then on the step grows back only when the corrector
/// contracts fast (at most 5 iterations). Where that fails as well, the
/// branch turns in coordinates the observed triple does not see (the lead's
/// amplitude, period and p nearly still while other modes take the motion
/// over: the seed shell's n = 23 standing wave at A/h 1.78, where the
/// series moves 13× farther than the triple in a step): from there on each
/// step is a pseudo-arclength step of the whole series `(Q/h, T/T₀, p/p_c)`
/// along its tangent at the last orbit ([`hb::tangent_on`], bordered by
/// the last secant of the whole series; the hyperplane normal to it,
/// [`hb::solve_on`]), halved down to 1/32 where it fails. Branches the
/// triple follows take the same steps as before.
pub fn continue_branch_until<S, F>(
    s: &S,
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
    mut stable: F,
) -> Result<(Vec<PeriodicOrbit>, BranchEnd)>
where
    S: PeriodicSystem + ?Sized,
    F: FnMut(&PeriodicOrbit) -> Result<bool>,
{
    let h = s.length_scale();
    let lead = s.lead();
    let sc = Scales::of_hopf(s, p_c, omega);
    let v = hopf_state(s, p_c, omega)?;
    let vel = s.coordinates() + lead;
    // The lowest Hopf point of a basis may belong to another family (the
    // linear part decouples by family, e.g. cos 2nθ fluttering first): its
    // orbits leave the lead coordinate at zero, and scaling them to a lead
    // amplitude would blow them up. That is an error with its reason.
    let (dominant, big) = (0..s.coordinates())
        .map(|i| (i, v[i].abs()))
        .fold((lead, 0.0f64), |a, b| if b.1 > a.1 { b } else { a });
    if !(v[lead].abs() > 1e-3 * big) {
        return Err(Error::Other(format!(
            "continuation: the Hopf point p_inf = {p_c:.6} ({:.2} Hz) is not the lead mode's: \
             coordinate {dominant} dominates its eigenvector and the lead's share is {:.1e}, so \
             its orbits do not move the lead mode (another family flutters first: fewer \
             double_modes or axisymmetric_modes, or damping_ratio, leave the lead's onset lowest)",
            omega / (2.0 * PI),
            v[lead].abs() / big
        )));
    }
    // Which side: the orbit of the prescribed amplitude, p free. Where it
    // does not converge (near a coalescence the second multiplier is close
    // to 1 and the nonlinear frequency shift moves the orbit towards it),
    // a quarter and a sixteenth of that amplitude are tried.
    let mut a1 = opts.first_amplitude;
    let mut probe = Err(Error::Other("no amplitude tried".into()));
    let hopf = Guess {
        y0: v.clone(),
        series: None,
        period: sc.t0,
        p_inf: p_c,
    };
    for _ in 0..3 {
        let g = hopf.clone().scaled(a1 * h / v[lead].abs());
        probe = orbit_with_amplitude(s, &sc, &g, a1, opts);
        if probe.is_ok() {
            break;
        }
        a1 *= 0.25;
    }
    if probe.is_err() {
        a1 = opts.first_amplitude;
    }
    // If no such orbit converges, the branch tries the start it always had
    // (past the Hopf point), and reports both failures if that fails too.
    let side = match &probe {
        Ok(o) => HopfType::from_first_orbit(p_c, o.p_inf),
        Err(_) => HopfType::Supercritical,
    };
    // The amplitude-prescribed pair: the probe at a and its neighbour at
    // √2 a (p − p_c ∝ a² near the Hopf point: the predictor at √2 a is
    // 2 (p₁ − p_c)).
    let amplitude_pair = |probe: PeriodicOrbit| -> Result<Vec<PeriodicOrbit>> {
        let a2 = std::f64::consts::SQRT_2 * a1;
        let mut g = Guess::of(&probe).scaled(std::f64::consts::SQRT_2);
        g.p_inf = p_c + 2.0 * (probe.p_inf - p_c);
        let second = orbit_with_amplitude(s, &sc, &g, a2, opts)?;
        Ok(vec![probe, second])
    };
    let mut branch = match side {
        HopfType::Supercritical => {
            // Shooting at fixed p slightly above p_c, then a second one.
            let fixed_p = || -> Result<Vec<PeriodicOrbit>> {
                let mut g = hopf.clone().scaled(a1 * h / v[lead].abs());
                g.y0[vel] = 0.0;
                // The harmonic balance at fixed p from a start several times
                // the orbit's size can fall onto the trivial solution (it
                // balances every harmonic); its start is the probe scaled to
                // the normal form's amplitude at p, a ∝ √(p − p_c).
                if let (PeriodicSolver::HarmonicBalance(_), Ok(o)) = (&opts.solver, &probe) {
                    if o.p_inf > p_c {
                        let f = (1e-3 * p_c / (o.p_inf - p_c)).sqrt().min(1.0);
                        g = Guess::of(o).scaled(f);
                    }
                }
                let first = orbit_at_p(s, &sc, &g, p_c * (1.0 + 1e-3), opts)?;
                let g = Guess::of(&first).scaled(1.3);
                let second = orbit_at_p(s, &sc, &g, p_c * (1.0 + 2e-3), opts)?;
                if let Some(o) = [&first, &second].into_iter().find(|o| o.amplitude < 1e-9) {
                    return Err(Error::Other(format!(
                        "continuation: the start at fixed p_inf = {:.6} converged onto the \
                         trivial equilibrium (A/h {:.1e}); a larger first amplitude may reach \
                         the branch",
                        o.p_inf, o.amplitude
                    )));
                }
                Ok(vec![first, second])
            };
            // Where the fixed-p start fails but the probe converged, the
            // branch starts from the amplitude-prescribed pair instead.
            match (fixed_p(), probe) {
                (Ok(b), _) => b,
                (Err(_), Ok(o)) => amplitude_pair(o)?,
                (Err(e), Err(p)) => {
                    return Err(Error::Other(format!(
                        "no first orbit: with the amplitude prescribed: {p}; at p = p_c(1 + 1e-3): {e}"
                    )));
                }
            }
        }
        HopfType::Subcritical => amplitude_pair(probe?)?,
    };
    let mut rule = opts.stop.map(StopRule::new);
    let mut judge = |o: &PeriodicOrbit| -> Result<Option<BranchEnd>> {
        match &mut rule {
            Some(r) => {
                let st = stable(o)?;
                Ok(r.after(o.p_inf / p_c, o.amplitude, st))
            }
            None => Ok(None),
        }
    };
    for k in 0..branch.len() {
        if let Some(end) = judge(&branch[k])? {
            branch.truncate(k + 1);
            return Ok((branch, end));
        }
    }
    // The arclength step: halved (down to 1/32 of the option) when the
    // corrector fails or lands on the trivial equilibrium, doubled back
    // towards the option after each orbit it converges (after a failure,
    // only when it contracts fast).
    let mut shrink = 1.0f64;
    let mut tangent: Option<Tangent> = None;
    let mut failed_before = false;
    // Once both restarts in the observed triple fail, the branch turns in
    // coordinates the triple does not see (the lead's amplitude, period
    // and p nearly still while other modes grow): from there on every step
    // is measured in the whole series, along the tangent at the last orbit.
    let mut whole: Option<Option<hb::Hyperplane>> = opts
        .whole_series
        .then(|| hb_options(opts).and_then(|o| whole_tangent(s, &sc, &branch[0], &branch[1], o)));
    while branch.len() < opts.orbits {
        let k = branch.len();
        let (xa, xb) = (
            observed(s, &sc, &branch[k - 2]),
            observed(s, &sc, &branch[k - 1]),
        );
        // The arclength is measured in (q_lead/h, T/T₀, p/p_c) only: the
        // other coordinates include membrane-stiff modes whose multipliers
        // can lie near 1 (ring frequency ≈ 5 ω here), so their components of
        // the secant are ill-determined and would absorb the step.
        let (tau, norm) = unit_secant(&xa, &xb);
        let full = if k == 2 {
            norm.max(opts.step.min(norm * 4.0))
        } else {
            opts.step
        };
        let ds = if whole.is_some() { opts.step } else { full } * shrink;
        let step = match (&whole, &tangent) {
            (Some(Some(t)), _) => match hb_options(opts) {
                Some(o) => whole_step(s, &sc, &branch[k - 1], t, ds, o)?,
                None => None,
            },
            (Some(None), _) => None,
            (None, None) => arclength_step(s, &sc, &branch[k - 2], &branch[k - 1], tau, ds, opts)?,
            (None, Some(t)) => tangent_step(s, &sc, &branch[k - 1], t, ds, opts)?,
        };
        let last = &branch[k - 1];
        let failure = match step {
            // The trivial equilibrium q = 0 is a "periodic orbit" of every
            // period, and a long step can land the corrector on it: a branch
            // does not lose three decades of amplitude in one step, so that
            // is a failed step, not an orbit.
            Some(o) if o.amplitude < 1e-3 * last.amplitude || o.amplitude < 1e-9 => {
                format!(
                    "the corrector fell onto the trivial equilibrium after orbit {k} (p_inf = \
                     {:.6}, A/h {:.3e} -> {:.3e})",
                    last.p_inf, last.amplitude, o.amplitude
                )
            }
            // The orbit's shape changing faster than the step follows it
            // (harmonics grown by 40 % or more in one step: a sharp turn of
            // the branch in the coordinates the arclength does not measure).
            Some(o)
                if shrink > 0.125 && o.harmonics >= 10 && 5 * o.harmonics >= 7 * last.harmonics =>
            {
                format!(
                    "the harmonics needed jumped from {} to {} after orbit {k} (p_inf = {:.6})",
                    last.harmonics, o.harmonics, last.p_inf
                )
            }
            Some(o) => {
                let fast = o.iterations <= 5;
                branch.push(o);
                if let Some(end) = judge(&branch[k])? {
                    return Ok((branch, end));
                }
                if !failed_before || fast {
                    shrink = (2.0 * shrink).min(1.0);
                }
                tangent = None;
                if whole.is_some() {
                    whole = Some(
                        hb_options(opts)
                            .and_then(|o| whole_tangent(s, &sc, &branch[k - 1], &branch[k], o)),
                    );
                }
                continue;
            }
            None => format!(
                "corrector did not converge within 2 steps of orbit {k} (p_inf = {:.6})",
                last.p_inf
            ),
        };
        // A failed step: halved from the secant, as a branch always did (so
        // a branch that recovers takes the same steps), down to 1/32; then
        // from the last orbit alone, along its tangent, at the whole step and
        // halved again.
        if shrink <= 1.0 / 32.0 && tangent.is_none() && whole.is_none() {
            if let Some(t) = tangent_at(s, &sc, last, tau, opts) {
                tangent = Some(t);
                failed_before = true;
                shrink = 1.0;
                continue;
            }
        }
        if shrink <= 1.0 / 32.0 && whole.is_none() {
            if let Some(t) =
                hb_options(opts).and_then(|o| whole_tangent(s, &sc, &branch[k - 2], last, o))
            {
                whole = Some(Some(t));
                failed_before = true;
                shrink = 1.0;
                continue;
            }
        }
        if shrink <= 1.0 / 32.0 {
            let why = format!(
                "continuation: {failure}, down to 1/32 of the arclength step from the tangent at \
                 the last orbit, in the observed triple and in the whole series; use a smaller \
                 continuation_step"
            );
            return Ok((branch, BranchEnd::CorrectorFailed(why)));
        }
        shrink *= 0.5;
    }
    Ok((branch, BranchEnd::OrbitBudget))
}

/// The orbit with q_lead(0)/h = `a` and p free, by the solver of `opts`
/// from the orbit `near` of the branch of the Hopf point `(p_c, ω)` (the
/// branch's scales): the unique orbit of that amplitude on the branch,
/// whatever the path that sampled it (solvers are compared on it).
pub fn orbit_with_amplitude_near<S: PeriodicSystem + ?Sized>(
    s: &S,
    near: &PeriodicOrbit,
    a: f64,
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<PeriodicOrbit> {
    let sc = Scales::of_hopf(s, p_c, omega);
    orbit_with_amplitude(s, &sc, &Guess::of(near), a, opts)
}

/// The orbit with q_lead(0)/h = `a` between two orbits `lo` and `hi` of a
/// branch (harmonic-balance orbits: `a` between their amplitudes), from
/// their linear interpolation in q_lead(0)/h: a start second-order close
/// where [`orbit_with_amplitude_near`]'s is first-order.
pub fn orbit_with_amplitude_between<S: PeriodicSystem + ?Sized>(
    s: &S,
    lo: &PeriodicOrbit,
    hi: &PeriodicOrbit,
    a: f64,
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<PeriodicOrbit> {
    let (lead, h) = (s.lead(), s.length_scale());
    let (xa, xb) = (lo.y0[lead] / h, hi.y0[lead] / h);
    let near = if (a - xa).abs() <= (a - xb).abs() {
        lo
    } else {
        hi
    };
    let t = (a - xa) / (xb - xa);
    let (Some(sa), Some(sb)) = (&lo.series, &hi.series) else {
        return orbit_with_amplitude_near(s, near, a, p_c, omega, opts);
    };
    if !(t.is_finite() && (0.0..=1.0).contains(&t)) {
        return orbit_with_amplitude_near(s, near, a, p_c, omega, opts);
    }
    let harmonics = sa.harmonics.max(sb.harmonics);
    let (ra, rb) = (sa.resized(harmonics), sb.resized(harmonics));
    let mix = |x: f64, y: f64| x + t * (y - x);
    let mut series = ra.clone();
    for (c, (x, y)) in series.coef.iter_mut().zip(ra.coef.iter().zip(&rb.coef)) {
        *c = mix(*x, *y);
    }
    let guess = Guess {
        y0: lo.y0.iter().zip(&hi.y0).map(|(x, y)| mix(*x, *y)).collect(),
        series: Some(series),
        period: mix(lo.period, hi.period),
        p_inf: mix(lo.p_inf, hi.p_inf),
    };
    let sc = Scales::of_hopf(s, p_c, omega);
    orbit_with_amplitude(s, &sc, &guess, a, opts)
}

/// The fold of a branch near its orbit `k` (an extremum of p along it, as
/// `find_folds` of the study reports): successive parabolic interpolation of
/// p(a) over amplitude-prescribed orbits (a = q_lead(0)/h), from orbits
/// k − 1, k, k + 1, until a moves by less than `1e-9 (1 + |a|)` or the
/// parabola's vertex lies within 1e-11 of p of the orbit nearest it (p at
/// the fold is then settled to the correctors' spread; a is not: p is flat
/// there). Returns the orbit at the fold (its largest non-trivial |μ| is 1
/// there).
pub fn fold_point<S: PeriodicSystem + ?Sized>(
    s: &S,
    branch: &[PeriodicOrbit],
    k: usize,
    p_c: f64,
    omega: f64,
    opts: &ContinuationOptions,
) -> Result<PeriodicOrbit> {
    if k == 0 || k + 1 >= branch.len() {
        return Err(Error::Other(format!(
            "fold_point: orbit {k} has no neighbours on a branch of {}",
            branch.len()
        )));
    }
    let lead = s.lead();
    let sc = Scales::of_hopf(s, p_c, omega);
    let h = s.length_scale();
    let mut pts: Vec<PeriodicOrbit> = branch[k - 1..=k + 1].to_vec();
    let a_of = |o: &PeriodicOrbit| o.y0[lead] / h;
    let mut last = f64::NAN;
    for _ in 0..30 {
        pts.sort_by(|u, v| a_of(u).total_cmp(&a_of(v)));
        let (a, b, c) = (a_of(&pts[0]), a_of(&pts[1]), a_of(&pts[2]));
        let (fa, fb, fc) = (pts[0].p_inf, pts[1].p_inf, pts[2].p_inf);
        // Vertex of the parabola through (a, fa), (b, fb), (c, fc).
        let num = (b - a).powi(2) * (fb - fc) - (b - c).powi(2) * (fb - fa);
        let den = (b - a) * (fb - fc) - (b - c) * (fb - fa);
        if den == 0.0 || !num.is_finite() {
            break;
        }
        let v = b - 0.5 * num / den;
        // Near the fold p(a) is flat: the correctors' tolerance sets a floor
        // on the spacing of a below which the parabola is noise (seen at
        // 4.5e-6 on the shipped basis, n = 24, pm = 0.5). Three orbits within
        // 1e-5 (1 + |a|) are the fold: p(a) = p_f + κ (a − a_f)², so the
        // middle one's p is within κ 1e-10 (1 + |a|)² of the fold's.
        if !(v.is_finite() && v > a - (c - a) && v < c + (c - a)) && c - a < 1e-5 * (1.0 + b.abs())
        {
            return Ok(pts.swap_remove(1));
        }
        if !(v.is_finite() && v > a - (c - a) && v < c + (c - a)) {
            return Err(Error::Other(format!(
                "fold_point: no extremum of p between a = {a} and {c}"
            )));
        }
        let near = pts
            .iter()
            .min_by(|u, w| (a_of(u) - v).abs().total_cmp(&(a_of(w) - v).abs()))
            .expect("three points");
        // p at the vertex differs from the nearest orbit's by κ (a − v)²
        // (κ the parabola's second divided difference): below 1e-11 of p,
        // the spread of p over orbits at the fold that the correctors'
        // tolerance leaves (measured ±1e-11 on the shipped basis, n = 24,
        // pm = 0, while a wandered by 1e-6), another orbit would not move
        // the fold's p: the nearest is the fold.
        let kappa = ((fc - fb) / (c - b) - (fb - fa) / (b - a)) / (c - a);
        if (kappa * (a_of(near) - v).powi(2)).abs() < 1e-11 * near.p_inf.abs() {
            return Ok(near.clone());
        }
        let o = orbit_with_amplitude(s, &sc, &Guess::of(near), v, opts)?;
        let done = (v - last).abs() < 1e-9 * (1.0 + v.abs());
        last = v;
        if done {
            return Ok(o);
        }
        // Keep the three points nearest the vertex.
        pts.push(o);
        pts.sort_by(|u, w| (a_of(u) - v).abs().total_cmp(&(a_of(w) - v).abs()));
        pts.truncate(3);
    }
    Err(Error::Other(format!(
        "fold_point: the parabolic search near orbit {k} did not settle (last a = {last})"
    )))
}
