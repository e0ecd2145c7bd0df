//! Periodic orbits of `ÿ`-form systems by harmonic balance with alternating
//! frequency–time evaluation (AFT; Cameron & Griffin, *J. Appl. Mech.* 56,
//! 1989; Krack & Gross, *Harmonic Balance for Nonlinear Vibration Problems*,
//! Springer 2019, ch. 2–4), their Floquet multipliers, and the orbit at a
//! prescribed amplitude or on an arclength constraint for the continuation.
//!
//! The state of a [`PeriodicSystem`] is `y = (q, q̇)` with `ẏ = (q̇, g(q, q̇, p))`;
//! the unknowns are the Fourier coefficients of `q` alone (the velocity is
//! `ω dq/dτ`, exact, so the kinematic half of the equations needs no
//! unknowns: half the size, an eighth of the LU of the state's coefficients),
//! the frequency and p:
//!
//! ```text
//! q(τ) = Q₀ + Σ_{k=1..H} (Q_ck cos kτ + Q_sk sin kτ),   τ = ω t,   q̇ = ω q'(τ)
//! R(Q, ω, p) = ω² D² Q − G(Q, ω, p) = 0,   D² = diag(0, −k², −k²)       (Galerkin on 1, cos kτ, sin kτ)
//! G_b = (w_b / N) Σ_j γ_b(τ_j) g(q(τ_j), ω q'(τ_j), p),   τ_j = 2πj/N,  w₀ = 1, w_b = 2   (AFT)
//! ∂R_b/∂Q_l = ω² D²_b δ_bl − (w_b/N) Σ_j γ_b(τ_j) [γ_l(τ_j) J_q(τ_j) + ω γ_l'(τ_j) J_q̇(τ_j)]
//! ∂R_b/∂ω   = 2ω D²_b Q_b − (w_b/N) Σ_j γ_b(τ_j) J_q̇(τ_j) q'(τ_j)
//! phase:      q̇_lead(0) = ω Σ_k k Q_sk,lead = 0          (the shooting's condition)
//! amplitude:  q_lead(0) = Q₀,lead + Σ_k Q_ck,lead
//! ```
//!
//! J_q, J_q̇ are the lower blocks of the system's exact `∂f/∂y` at each sample
//! (no finite differences; `∂f/∂p` is the system's, from the same call:
//! [`PeriodicSystem::linearization`]).
//!
//! Aliasing rule: a force polynomial of degree d in (q, q̇) has harmonics up to
//! dH; sampled at N points, harmonic m appears at |m − N| as well, which
//! spares the retained ones (≤ H) when N − dH > H. So N = (d + 1) H + 1
//! (d = 3, the cubic piston and structural forces: N = 4H + 1); terms of
//! higher degree (the condensed axisymmetric family) alias only their
//! harmonics above 3H, far below the truncation.
//!
//! Harmonics: Newton at H, then the share of the two top harmonics
//! `max_{k∈{H−1,H}} ‖(Q_ck, Q_sk)‖ / ‖Q‖` (two: odd systems have no even
//! harmonics) against `share_tol`; above it H grows by max(2, H/2) from the
//! converged orbit until it holds or `max_harmonics` is passed (a typed error).
//!
//! Floquet multipliers: the monodromy `Ẏ = J(y(t)) Y, Y(0) = I` integrated
//! once by RK4 along the converged orbit (J at the Fourier series' states;
//! the same steps as the shooting's monodromy), eigenvalues as in
//! [`super::continuation`].

use super::fourier::{FourierSeries, basis, k2};
use super::periodic::{PeriodicOrbit, PeriodicSystem, Scales, floquet_max};
use crate::error::{Error, Result};
use faer::linalg::matmul::matmul;
use faer::linalg::solvers::Solve;
use faer::{Accum, Mat, Par};
use std::f64::consts::PI;

/// Options of the harmonic balance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicBalanceOptions {
    /// Harmonics of the first orbit solved (a branch starts each orbit from
    /// its predecessor's).
    pub first_harmonics: usize,
    /// The most harmonics tried before [`Error::HarmonicsNotConverged`].
    pub max_harmonics: usize,
    /// Largest share of the two top harmonics in the orbit (module docs).
    pub share_tol: f64,
    /// Newton's tolerance on the scaled residual `|R| / (h ω₀²)` (near a
    /// Hopf point the orbit's size is ill-conditioned in p: a residual of
    /// 1e-10 left p∞ off by 1.2e-7 at p_c(1 + 10⁻³); 1e-12 matches the
    /// shooting to its RK4 error). A residual within 100 tol after a step
    /// below 1e-13 of the unknowns is the round-off floor, and converged.
    pub tol: f64,
    pub max_iterations: usize,
    /// Degree of the force polynomial the sampling does not alias (N = (d+1)H+1).
    pub degree: usize,
}

impl Default for HarmonicBalanceOptions {
    fn default() -> Self {
        Self {
            first_harmonics: 4,
            max_harmonics: 40,
            share_tol: 1e-8,
            tol: 1e-12,
            max_iterations: 20,
            degree: 3,
        }
    }
}

/// The condition that closes the system besides R = 0 and the phase.
#[derive(Debug, Clone, Copy)]
pub enum Closure {
    /// p∞ given (it is not an unknown).
    FixedP(f64),
    /// `c · (q_lead(0)/h, T/T₀, p/p_c) = rhs` with p free (amplitude
    /// prescribed: c = (1, 0, 0); arclength: the secant).
    Linear { c: [f64; 3], rhs: f64 },
}

/// An orbit of the harmonic balance: its series (unscaled q), period and p.
#[derive(Debug, Clone)]
pub struct HbGuess {
    pub series: FourierSeries,
    pub period: f64,
    pub p_inf: f64,
}

/// A hyperplane of the whole scaled unknowns, p free: `normal · x = rhs`
/// with `x = (Q/h, T/T₀, p/p_c)` — the pseudo-arclength condition where the
/// observed triple of [`Closure::Linear`] no longer parametrises the
/// branch (it turns in the coordinates the triple does not see). `series`
/// is over the blocks of its own harmonics, in [`FourierSeries`]'s layout;
/// an orbit with more harmonics has zero normal there.
#[derive(Debug, Clone, PartialEq)]
pub struct Hyperplane {
    pub series: Vec<f64>,
    pub period: f64,
    pub p_inf: f64,
    pub rhs: f64,
}

impl Hyperplane {
    /// `normal · x` at (Q, T, p), Q unscaled.
    pub fn dot(&self, sc: &Scales, h: f64, series: &FourierSeries, period: f64, p_inf: f64) -> f64 {
        self.series
            .iter()
            .zip(&series.coef)
            .map(|(c, q)| c * q / h)
            .sum::<f64>()
            + self.period * period / sc.t0
            + self.p_inf * p_inf / sc.p_c
    }
}

/// The condition beside R = 0 and the phase, as Newton sees it.
#[derive(Debug, Clone, Copy)]
enum Constraint<'a> {
    Closure(Closure),
    Plane(&'a Hyperplane),
}

impl Constraint<'_> {
    fn free_p(&self) -> bool {
        !matches!(self, Constraint::Closure(Closure::FixedP(_)))
    }
}

/// Samples, residual and Jacobian of one Newton step (module docs).
struct Evaluation {
    /// Scaled residual R / (h ω₀²).
    residual: Vec<f64>,
    /// ∂R/∂Q (scaled: ∂R/∂Q / ω₀²) and ∂R/∂ω (unscaled).
    jq: Mat<f64>,
    domega: Vec<f64>,
    /// The system's ∂f/∂y at the samples (row-major 2n × 2n each).
    samples: Vec<f64>,
    /// The system's ∂f/∂p at the samples (2n each; empty when p is fixed).
    dfdp: Vec<f64>,
}

fn evaluate<S: PeriodicSystem + ?Sized>(
    s: &S,
    series: &FourierSeries,
    omega: f64,
    p: f64,
    omega0: f64,
    degree: usize,
    free_p: bool,
) -> Option<Evaluation> {
    let n = s.coordinates();
    let h = s.length_scale();
    let nb = 2 * series.harmonics + 1;
    let samples = (degree + 1) * series.harmonics + 1;
    let dim = n * nb;
    let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
    let mut y = vec![0.0; 2 * n];
    let mut dy = vec![0.0; 2 * n];
    let mut g_coef = vec![0.0; dim];
    let mut dfdp = vec![0.0; if free_p { samples * 2 * n } else { 0 }];
    let mut gw_coef = vec![0.0; dim];
    let mut jac = Mat::<f64>::zeros(dim, dim);
    let mut gam = vec![0.0; nb];
    // Per sample: Jq and Jv (n × n, row-major) and their products with q'.
    let mut jq = vec![0.0; n * n];
    let mut jv = vec![0.0; n * n];
    let mut jv_dq = vec![0.0; n];
    let m2 = 4 * n * n;
    let mut jsamples = vec![0.0; samples * m2];
    let (mut jq_all, mut jv_all) = (vec![0.0; samples * n * n], vec![0.0; samples * n * n]);
    for j in 0..samples {
        let tau = 2.0 * PI * j as f64 / samples as f64;
        for (b, g) in gam.iter_mut().enumerate() {
            *g = basis(b, tau).0;
        }
        series.eval(tau, &mut q, &mut dq);
        y[..n].copy_from_slice(&q);
        for i in 0..n {
            y[n + i] = omega * dq[i];
        }
        let dp = free_p.then(|| &mut dfdp[j * 2 * n..(j + 1) * 2 * n]);
        let jm = s.linearization_at_sample(p, &y, &mut dy, dp, j);
        for r in 0..2 * n {
            for c in 0..2 * n {
                jsamples[j * m2 + r * 2 * n + c] = jm[(r, c)];
            }
        }
        for r in 0..n {
            for c in 0..n {
                jq[r * n + c] = jm[(n + r, c)];
                jv[r * n + c] = jm[(n + r, n + c)];
            }
            jv_dq[r] = (0..n).map(|c| jv[r * n + c] * dq[c]).sum();
        }
        if !(dy.iter().all(|v| v.is_finite()) && jq.iter().chain(&jv).all(|v| v.is_finite())) {
            return None;
        }
        for b in 0..nb {
            let wb = if b == 0 { 1.0 } else { 2.0 } * gam[b] / samples as f64;
            for i in 0..n {
                g_coef[b * n + i] += wb * dy[n + i];
                gw_coef[b * n + i] += wb * jv_dq[i];
            }
        }
        jq_all[j * n * n..(j + 1) * n * n].copy_from_slice(&jq);
        jv_all[j * n * n..(j + 1) * n * n].copy_from_slice(&jv);
    }
    galerkin_blocks(
        n,
        series.harmonics,
        samples,
        omega,
        &jq_all,
        &jv_all,
        &mut jac,
    );
    let w2 = omega * omega;
    let mut residual = vec![0.0; dim];
    let mut domega = vec![0.0; dim];
    for b in 0..nb {
        let kk = k2(b);
        for i in 0..n {
            let r = b * n + i;
            let qb = series.coef[r];
            residual[r] = (-kk * w2 * qb - g_coef[r]) / (h * omega0 * omega0);
            domega[r] = -2.0 * kk * omega * qb - gw_coef[r];
            jac[(r, r)] -= kk * w2;
        }
    }
    let scale = 1.0 / (omega0 * omega0);
    for c in 0..dim {
        for r in 0..dim {
            jac[(r, c)] *= scale;
        }
    }
    Some(Evaluation {
        residual,
        jq: jac,
        domega,
        samples: jsamples,
        dfdp,
    })
}

/// Block (b, l) of `∂R/∂Q`'s sampled part, subtracted from `jac`:
///
/// ```text
/// −(w_b/N) Σ_j γ_b(τ_j) [γ_l(τ_j) J_q(τ_j) + ω γ_l'(τ_j) J_q̇(τ_j)]
/// ```
///
/// from the discrete Fourier sums `C_m = Σ_j cos(mτ_j) J(τ_j)`, `S_m = Σ_j
/// sin(mτ_j) J(τ_j)` (m ≤ 2H: one matrix product of the samples with the
/// trigonometric table) and the product-to-sum identities γ_b γ_l = ½ (γ_{k−l} ±
/// γ_{k+l}): O(n² N H + n² H²) instead of the O(n² N H²) sum per block, the
/// same sums to round-off. `jq`, `jv`: the N samples' n × n blocks, row-major.
fn galerkin_blocks(
    n: usize,
    harmonics: usize,
    samples: usize,
    omega: f64,
    jq: &[f64],
    jv: &[f64],
    jac: &mut Mat<f64>,
) {
    let nb = 2 * harmonics + 1;
    // Trigonometric table up to order 2H, its columns as the blocks' basis.
    let orders = 4 * harmonics + 1;
    let table = Mat::<f64>::from_fn(samples, orders, |j, b| {
        basis(b, 2.0 * PI * j as f64 / samples as f64).0
    });
    let sums = |x: &[f64]| {
        let xs = faer::MatRef::from_column_major_slice(x, n * n, samples);
        let mut out = Mat::<f64>::zeros(n * n, orders);
        matmul(&mut out, Accum::Replace, xs, &table, 1.0, Par::Seq);
        out
    };
    let (tq, tv) = (sums(jq), sums(jv));
    for b in 0..nb {
        let wb = if b == 0 { 1.0 } else { 2.0 } / samples as f64;
        for l in 0..nb {
            let pq = trig_product(b, l);
            // γ_l' = k_l γ_{l'} with γ_{l'} the other function of the same order.
            let (dl, lp) = trig_derivative(l);
            let pv = trig_product(b, lp);
            let mut terms: [(f64, &Mat<f64>, usize); 4] = [(0.0, &tq, 0); 4];
            terms[0] = (wb * pq[0].0, &tq, pq[0].1);
            terms[1] = (wb * pq[1].0, &tq, pq[1].1);
            terms[2] = (wb * omega * dl * pv[0].0, &tv, pv[0].1);
            terms[3] = (wb * omega * dl * pv[1].0, &tv, pv[1].1);
            for (coef, t, col) in terms {
                if coef == 0.0 {
                    continue;
                }
                let col = t.col(col);
                for r in 0..n {
                    for c in 0..n {
                        jac[(b * n + r, l * n + c)] -= coef * col[r * n + c];
                    }
                }
            }
        }
    }
}

/// The block of cos mτ (sin mτ with `sine`) for a signed order m, and its
/// sign: cos(−m) = cos m, sin(−m) = −sin m, sin 0 = 0 (coefficient 0).
fn trig_block(sine: bool, m: i64) -> (f64, usize) {
    let k = m.unsigned_abs() as usize;
    match (sine, k) {
        (false, 0) => (1.0, 0),
        (false, _) => (1.0, 2 * k - 1),
        (true, 0) => (0.0, 0),
        (true, _) => (m.signum() as f64, 2 * k),
    }
}

/// γ_b γ_l as Σ coefficient · γ_block over two blocks (product to sum).
fn trig_product(b: usize, l: usize) -> [(f64, usize); 2] {
    let order = |b: usize| b.div_ceil(2) as i64;
    let sine = |b: usize| b != 0 && b % 2 == 0;
    if b == 0 {
        return [(1.0, l), (0.0, 0)];
    }
    if l == 0 {
        return [(1.0, b), (0.0, 0)];
    }
    let (kb, kl) = (order(b), order(l));
    let half = |sign: f64, (s, i): (f64, usize)| (0.5 * sign * s, i);
    match (sine(b), sine(l)) {
        // cos·cos = ½ cos(kb−kl) + ½ cos(kb+kl)
        (false, false) => [
            half(1.0, trig_block(false, kb - kl)),
            half(1.0, trig_block(false, kb + kl)),
        ],
        // cos kb · sin kl = ½ sin(kb+kl) + ½ sin(kl−kb)
        (false, true) => [
            half(1.0, trig_block(true, kb + kl)),
            half(1.0, trig_block(true, kl - kb)),
        ],
        // sin kb · cos kl = ½ sin(kb+kl) + ½ sin(kb−kl)
        (true, false) => [
            half(1.0, trig_block(true, kb + kl)),
            half(1.0, trig_block(true, kb - kl)),
        ],
        // sin·sin = ½ cos(kb−kl) − ½ cos(kb+kl)
        (true, true) => [
            half(1.0, trig_block(false, kb - kl)),
            half(-1.0, trig_block(false, kb + kl)),
        ],
    }
}

/// γ_l' = d · γ_l* : (d, l*) with cos kτ → −k sin kτ, sin kτ → k cos kτ, 1 → 0.
fn trig_derivative(l: usize) -> (f64, usize) {
    if l == 0 {
        return (0.0, 0);
    }
    let k = l.div_ceil(2);
    if l % 2 == 1 {
        (-(k as f64), 2 * k)
    } else {
        (k as f64, 2 * k - 1)
    }
}

/// ∂R/∂p = −(w_b/N) Σ_j γ_b(τ_j) ∂g/∂p(y_j) from the samples of `ev`.
fn parameter_column(n: usize, ev: &Evaluation, nb: usize) -> Vec<f64> {
    let samples = ev.dfdp.len() / (2 * n);
    let mut out = vec![0.0; n * nb];
    for j in 0..samples {
        let tau = 2.0 * PI * j as f64 / samples as f64;
        let dfdp = &ev.dfdp[j * 2 * n..(j + 1) * 2 * n];
        for b in 0..nb {
            let wb = if b == 0 { 1.0 } else { 2.0 } * basis(b, tau).0 / samples as f64;
            for i in 0..n {
                out[b * n + i] -= wb * dfdp[n + i];
            }
        }
    }
    out
}

/// Newton's matrix at an evaluation: the rows of R = 0 and of the phase in
/// the unknowns (Q/h, T/T₀, and p/p_c when free), and the closure's row
/// (module docs; all scaled).
fn bordered_jacobian(
    sc: &Scales,
    ev: &Evaluation,
    n: usize,
    lead: usize,
    h: f64,
    nh: usize,
    period: f64,
    closure: Constraint<'_>,
) -> Mat<f64> {
    let nb = 2 * nh + 1;
    let dim = n * nb;
    let free_p = closure.free_p();
    let size = dim + 1 + free_p as usize;
    let omega0 = 2.0 * PI / sc.t0;
    let omega = 2.0 * PI / period;
    // Unknowns: Q/h (dim), T/T₀, and p/p_c when free.
    let mut jac = Mat::<f64>::zeros(size, size);
    let sres = 1.0 / (h * omega0 * omega0);
    for c in 0..dim {
        for r in 0..dim {
            jac[(r, c)] = ev.jq[(r, c)];
        }
    }
    // ∂/∂(T/T₀) = ∂R/∂ω · dω/d(T/T₀) = ∂R/∂ω · (−ω² T₀ / 2π) (scaled).
    let dw = -omega * omega * sc.t0 / (2.0 * PI);
    let dp = if free_p {
        parameter_column(n, ev, nb)
    } else {
        Vec::new()
    };
    for r in 0..dim {
        jac[(r, dim)] = ev.domega[r] * dw * sres;
        if free_p {
            jac[(r, dim + 1)] = dp[r] * sc.p_c * sres;
        }
    }
    for k in 1..=nh {
        jac[(dim, 2 * k * n + lead)] = k as f64;
    }
    match closure {
        Constraint::Closure(Closure::FixedP(_)) => {}
        Constraint::Closure(Closure::Linear { c, .. }) => {
            jac[(dim + 1, lead)] = c[0];
            for k in 1..=nh {
                jac[(dim + 1, (2 * k - 1) * n + lead)] = c[0];
            }
            jac[(dim + 1, dim)] = c[1];
            jac[(dim + 1, dim + 1)] = c[2];
        }
        Constraint::Plane(plane) => {
            for (r, c) in plane.series.iter().take(dim).enumerate() {
                jac[(dim + 1, r)] = *c;
            }
            jac[(dim + 1, dim)] = plane.period;
            jac[(dim + 1, dim + 1)] = plane.p_inf;
        }
    }
    jac
}

/// The branch's tangent at a converged orbit (series, T, p), from the orbit
/// alone: the null vector of the rows of R = 0 and of the phase, bordered
/// by the row `c` of the observed triple (q_lead(0)/h, T/T₀, p/p_c),
///
/// ```text
/// [ ∂(R, phase)/∂(Q/h, T/T₀, p/p_c) ; c·∂obs ] t = [0 ; 1]
/// ```
///
/// so that c · obs(t) = 1 (c the last secant: the tangent keeps the branch's
/// direction); `None` when the evaluation leaves the physical range.
/// Returned as (dQ/h series, dT/T₀, dp/p_c).
pub fn tangent<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    orbit: &HbGuess,
    c: [f64; 3],
    opts: &HarmonicBalanceOptions,
) -> Option<(FourierSeries, f64, f64)> {
    tangent_with(
        s,
        sc,
        orbit,
        Constraint::Closure(Closure::Linear { c, rhs: 0.0 }),
        opts,
    )
}

/// [`tangent`] bordered by a hyperplane's normal of the whole unknowns
/// instead of the observed triple (`plane.normal · t = 1`; its `rhs` is
/// not used): the tangent where the branch turns in coordinates the triple
/// does not see.
pub fn tangent_on<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    orbit: &HbGuess,
    plane: &Hyperplane,
    opts: &HarmonicBalanceOptions,
) -> Option<(FourierSeries, f64, f64)> {
    tangent_with(s, sc, orbit, Constraint::Plane(plane), opts)
}

fn tangent_with<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    orbit: &HbGuess,
    closure: Constraint<'_>,
    opts: &HarmonicBalanceOptions,
) -> Option<(FourierSeries, f64, f64)> {
    let n = s.coordinates();
    let lead = s.lead();
    let omega0 = 2.0 * PI / sc.t0;
    let nh = orbit.series.harmonics;
    let dim = n * (2 * nh + 1);
    let omega = 2.0 * PI / orbit.period;
    let ev = evaluate(
        s,
        &orbit.series,
        omega,
        orbit.p_inf,
        omega0,
        opts.degree,
        true,
    )?;
    let jac = bordered_jacobian(
        sc,
        &ev,
        n,
        lead,
        s.length_scale(),
        nh,
        orbit.period,
        closure,
    );
    let e = Mat::from_fn(dim + 2, 1, |r, _| (r == dim + 1) as u8 as f64);
    let t = jac.partial_piv_lu().solve(&e);
    if !(0..dim + 2).all(|r| t[(r, 0)].is_finite()) {
        return None;
    }
    let series = FourierSeries {
        coordinates: n,
        harmonics: nh,
        coef: (0..dim).map(|r| t[(r, 0)]).collect(),
    };
    Some((series, t[(dim, 0)], t[(dim + 1, 0)]))
}

/// q_lead(0)/h of a scaled series (module docs: the amplitude).
fn lead_at_zero(series: &FourierSeries, lead: usize, h: f64) -> f64 {
    let n = series.coordinates;
    let mut v = series.coef[lead];
    for k in 1..=series.harmonics {
        v += series.coef[(2 * k - 1) * n + lead];
    }
    v / h
}

/// Newton at fixed harmonics from `guess`; `None` when it leaves the
/// physical range (T ≤ 0, p ≤ 0 when free) or overflows, `Err` when it
/// does not converge in `max_iterations`.
fn newton<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    guess: HbGuess,
    closure: Constraint<'_>,
    opts: &HarmonicBalanceOptions,
) -> Result<Option<Newton>> {
    let n = s.coordinates();
    let lead = s.lead();
    let h = s.length_scale();
    let omega0 = 2.0 * PI / sc.t0;
    let HbGuess {
        mut series,
        mut period,
        mut p_inf,
    } = guess;
    let nh = series.harmonics;
    let nb = 2 * nh + 1;
    let dim = n * nb;
    let free_p = closure.free_p();
    let size = dim + 1 + free_p as usize;
    let mut last_norm = f64::INFINITY;
    let mut last_step = f64::INFINITY;
    for it in 0..opts.max_iterations {
        if let Constraint::Closure(Closure::FixedP(p)) = closure {
            p_inf = p;
        }
        if !(period > 0.0 && p_inf.is_finite() && (!free_p || p_inf > 0.0))
            || !series.coef.iter().all(|v| v.is_finite())
        {
            return Ok(None);
        }
        let omega = 2.0 * PI / period;
        let Some(ev) = evaluate(s, &series, omega, p_inf, omega0, opts.degree, free_p) else {
            return Ok(None);
        };
        // Phase: Σ_k k Q_sk,lead / h = 0 (q̇_lead(0) / (ω h)).
        let phase: f64 = (1..=nh)
            .map(|k| k as f64 * series.coef[2 * k * n + lead])
            .sum::<f64>()
            / h;
        let obs = [
            lead_at_zero(&series, lead, h),
            period / sc.t0,
            p_inf / sc.p_c,
        ];
        let extra = match closure {
            Constraint::Closure(Closure::FixedP(_)) => 0.0,
            Constraint::Closure(Closure::Linear { c, rhs }) => {
                c[0] * obs[0] + c[1] * obs[1] + c[2] * obs[2] - rhs
            }
            Constraint::Plane(plane) => plane.dot(sc, h, &series, period, p_inf) - plane.rhs,
        };
        let norm = ev
            .residual
            .iter()
            .fold(phase.abs().max(extra.abs()), |a, v| a.max(v.abs()));
        last_norm = norm;
        let here = |series| HbGuess {
            series,
            period,
            p_inf,
        };
        if norm < opts.tol || (norm < 100.0 * opts.tol && last_step < 1e-13) {
            return Ok(Some(Newton::Converged {
                orbit: here(series),
                iterations: it,
                jacobians: ev.samples,
            }));
        }
        // Nearly converged with too few harmonics: no use polishing it.
        if norm < 1e-5 && nh < opts.max_harmonics && series.top_share() > opts.share_tol {
            return Ok(Some(Newton::Grow {
                orbit: here(series),
                iterations: it,
            }));
        }
        let jac = bordered_jacobian(sc, &ev, n, lead, h, nh, period, closure);
        let rhs = Mat::from_fn(size, 1, |r, _| {
            if r < dim {
                -ev.residual[r]
            } else if r == dim {
                -phase
            } else {
                -extra
            }
        });
        let dx = jac.partial_piv_lu().solve(&rhs);
        last_step = (0..size).fold(0.0f64, |a, r| a.max(dx[(r, 0)].abs()));
        for r in 0..dim {
            series.coef[r] += dx[(r, 0)] * h;
        }
        period += dx[(dim, 0)] * sc.t0;
        if free_p {
            p_inf += dx[(dim + 1, 0)] * sc.p_c;
        }
    }
    Err(Error::HarmonicBalanceNotConverged {
        p_inf,
        harmonics: nh,
        iterations: opts.max_iterations,
        residual: last_norm,
    })
}

/// What Newton at fixed harmonics ended with.
enum Newton {
    /// Converged; the system's ∂f/∂y at its samples (for the monodromy).
    Converged {
        orbit: HbGuess,
        iterations: usize,
        jacobians: Vec<f64>,
    },
    /// Nearly converged with a top share above the tolerance.
    Grow { orbit: HbGuess, iterations: usize },
}

/// The harmonics that bring the top share of `series` below `tol`, from
/// the geometric decay of its top harmonics (the norm of harmonic H against
/// H − 2: odd systems skip even harmonics); at least H + 2, and H + H/2
/// where the decay is not measurable.
fn predicted_harmonics(series: &FourierSeries, tol: f64) -> usize {
    let n = series.coordinates;
    let nh = series.harmonics;
    let norm = |k: usize| -> f64 {
        if k == 0 {
            return series.coef[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
        }
        series.coef[(2 * k - 1) * n..(2 * k + 1) * n]
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
    };
    let fallback = nh + (nh / 2).max(2);
    if nh < 3 {
        return fallback;
    }
    let top = norm(nh).max(norm(nh - 1));
    let below = norm(nh - 2).max(norm(nh - 3));
    let total: f64 = (0..=nh).map(|k| norm(k).powi(2)).sum::<f64>().sqrt();
    let r = (top / below).sqrt();
    if !(r.is_finite() && r > 0.0 && r < 0.9 && top > 0.0) {
        return fallback;
    }
    let extra = ((tol * total / top).ln() / r.ln()).ceil();
    if !extra.is_finite() {
        return fallback;
    }
    nh + (extra as usize + 1).max(2)
}

/// The orbit closed by `closure` from `guess`, with H raised until the top
/// harmonics' share is below `share_tol` (module docs), and its Floquet
/// multipliers. `Ok(None)` when Newton leaves the physical range.
pub fn solve<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    guess: HbGuess,
    closure: Closure,
    opts: &HarmonicBalanceOptions,
) -> Result<Option<PeriodicOrbit>> {
    solve_with(s, sc, guess, Constraint::Closure(closure), opts)
}

/// [`solve`] on a hyperplane of the whole unknowns, p free (the
/// pseudo-arclength step of [`Hyperplane`]).
pub fn solve_on<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    guess: HbGuess,
    plane: &Hyperplane,
    opts: &HarmonicBalanceOptions,
) -> Result<Option<PeriodicOrbit>> {
    solve_with(s, sc, guess, Constraint::Plane(plane), opts)
}

fn solve_with<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    guess: HbGuess,
    closure: Constraint<'_>,
    opts: &HarmonicBalanceOptions,
) -> Result<Option<PeriodicOrbit>> {
    let mut guess = guess;
    let mut iterations = 0;
    loop {
        let (orbit, jacobians) = match newton(s, sc, guess, closure, opts)? {
            None => return Ok(None),
            Some(Newton::Converged {
                orbit,
                iterations: it,
                jacobians,
            }) => {
                iterations += it;
                (orbit, Some(jacobians))
            }
            Some(Newton::Grow {
                orbit,
                iterations: it,
            }) => {
                iterations += it;
                (orbit, None)
            }
        };
        let share = orbit.series.top_share();
        let nh = orbit.series.harmonics;
        if let (true, Some(jacobians)) = (share <= opts.share_tol, &jacobians) {
            return finish(s, sc, orbit, iterations, jacobians, opts.degree).map(Some);
        }
        if nh >= opts.max_harmonics {
            return Err(Error::HarmonicsNotConverged {
                p_inf: orbit.p_inf,
                harmonics: nh,
                share,
                share_tol: opts.share_tol,
            });
        }
        let next = predicted_harmonics(&orbit.series, opts.share_tol).min(opts.max_harmonics);
        guess = HbGuess {
            series: orbit.series.resized(next),
            ..orbit
        };
    }
}

/// The record of a converged orbit: y(0), extrema of the lead, monodromy.
fn finish<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    orbit: HbGuess,
    iterations: usize,
    jacobians: &[f64],
    degree: usize,
) -> Result<PeriodicOrbit> {
    let n = s.coordinates();
    let h = s.length_scale();
    let omega = 2.0 * PI / orbit.period;
    let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
    orbit.series.eval(0.0, &mut q, &mut dq);
    let mut y0 = q.clone();
    y0.extend(dq.iter().map(|v| omega * v));
    let (hi, lo) = orbit.series.extrema(s.lead());
    let samples = (degree + 1) * orbit.series.harmonics + 1;
    let m = monodromy_interpolated(n, jacobians, samples, orbit.period, sc.steps);
    let fm = floquet_max(&m, orbit.period, orbit.p_inf)?;
    Ok(PeriodicOrbit {
        p_inf: orbit.p_inf,
        y0,
        period: orbit.period,
        amplitude: hi.abs().max(lo.abs()) / h,
        q_max: hi / h,
        q_min: lo / h,
        floquet_max: fm,
        stable: fm < 1.0 + 1e-6,
        iterations,
        harmonics: orbit.series.harmonics,
        series: Some(orbit.series),
        monodromy: Some((sc.steps, m)),
    })
}

/// The monodromy matrix of the orbit `series` (period T): `Ẏ = J(y(t)) Y`,
/// `Y(0) = I`, by RK4 in `steps` steps with J evaluated by the system at
/// the series' states (two evaluations a step).
pub fn monodromy<S: PeriodicSystem + ?Sized>(
    s: &S,
    p_inf: f64,
    series: &FourierSeries,
    period: f64,
    steps: usize,
) -> Mat<f64> {
    let n = s.coordinates();
    let omega = 2.0 * PI / period;
    let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
    let dt = period / steps as f64;
    variational_rk4(2 * n, period, steps, false, |i: usize, j: &mut Mat<f64>| {
        // The times of the step loop: t_s + dt/2, t_s + dt.
        let t = match i {
            0 => 0.0,
            _ if i % 2 == 1 => (i / 2) as f64 * dt + 0.5 * dt,
            _ => (i / 2 - 1) as f64 * dt + dt,
        };
        series.eval(omega * t, &mut q, &mut dq);
        let mut y = q.clone();
        y.extend(dq.iter().map(|v| omega * v));
        *j = s.vector_field_jacobian(p_inf, &y);
    })
}

/// [`monodromy`] with J(t) the trigonometric interpolant of its values at
/// the harmonic balance's N samples (`jacobians`, row-major 2n × 2n each):
/// `J(τ) = Σ_j J(τ_j) D_N(τ − τ_j)`, `D_N(x) = sin(N x/2) / (N sin(x/2))`
/// (N odd). Exact for a force of degree 3 (J of degree 2 has harmonics up
/// to 2H < N/2); no evaluation of the system.
///
/// RK4 asks for J at the 2·steps + 1 half steps τ_i = π i / steps, the same
/// for every period: the interpolants at all of them are one matrix product
/// `[J(τ_i)]_i = [J(τ_j)]_j · Wᵀ`, `W_ij = D_N(τ_i − τ_j)` (a 2n² × N by
/// N × (2 steps + 1) product instead of a strided sum per entry and step).
pub fn monodromy_interpolated(
    n: usize,
    jacobians: &[f64],
    samples: usize,
    period: f64,
    steps: usize,
) -> Mat<f64> {
    let m = 2 * n;
    let nn = samples as f64;
    let points = 2 * steps + 1;
    let w = Mat::<f64>::from_fn(samples, points, |k, i| {
        let tau = PI * i as f64 / steps as f64;
        let x = tau - 2.0 * PI * k as f64 / nn;
        let sh = (0.5 * x).sin();
        if sh.abs() < 1e-14 {
            1.0
        } else {
            (0.5 * nn * x).sin() / (nn * sh)
        }
    });
    // Column j: the sample j's entries (row-major r·m + c).
    let js = faer::MatRef::from_column_major_slice(&jacobians[..samples * m * m], m * m, samples);
    let mut all = Mat::<f64>::zeros(m * m, points);
    matmul(&mut all, Accum::Replace, js, &w, 1.0, Par::Seq);
    // ÿ-form samples (upper rows (0, I), as every PeriodicSystem's): the
    // interpolant keeps them, and RK4 needs only the lower rows' products.
    let kinematic = (0..samples).all(|k| {
        (0..n)
            .all(|r| (0..m).all(|c| jacobians[k * m * m + r * m + c] == (c == n + r) as u8 as f64))
    });
    variational_rk4(m, period, steps, kinematic, |i: usize, j: &mut Mat<f64>| {
        let col = all.col(i);
        for r in 0..m {
            for c in 0..m {
                j[(r, c)] = col[r * m + c];
            }
        }
    })
}

/// `Ẏ = J(t) Y`, `Y(0) = I` over one period in `steps` RK4 steps, J from
/// `jac_at(i, J)` at t = i·dt/2 (each half step i = 0..=2·steps evaluated
/// once: the end of a step is the start of the next). `kinematic`: every J
/// has the upper rows (0, I) of a ÿ-form system, so the upper rows of J Y
/// are the lower rows of Y (copied, exact) and only the lower rows are a
/// product: half the flops.
fn variational_rk4(
    m: usize,
    period: f64,
    steps: usize,
    kinematic: bool,
    mut jac_at: impl FnMut(usize, &mut Mat<f64>),
) -> Mat<f64> {
    let dt = period / steps as f64;
    let mut yy = Mat::<f64>::identity(m, m);
    let zeros = || Mat::<f64>::zeros(m, m);
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (zeros(), zeros(), zeros(), zeros(), zeros());
    let (mut j0, mut jm, mut j1) = (zeros(), zeros(), zeros());
    let half = m / 2;
    let product = |dst: &mut Mat<f64>, a: &Mat<f64>, b: &Mat<f64>| {
        if kinematic {
            matmul(
                dst.as_mut().subrows_mut(half, half),
                Accum::Replace,
                a.as_ref().subrows(half, half),
                b,
                1.0,
                Par::Seq,
            );
            for j in 0..m {
                for i in 0..half {
                    dst[(i, j)] = b[(half + i, j)];
                }
            }
        } else {
            matmul(dst, Accum::Replace, a, b, 1.0, Par::Seq)
        }
    };
    // tmp = Y + c K
    let shifted = |tmp: &mut Mat<f64>, yy: &Mat<f64>, k: &Mat<f64>, c: f64| {
        for j in 0..m {
            for i in 0..m {
                tmp[(i, j)] = yy[(i, j)] + c * k[(i, j)];
            }
        }
    };
    jac_at(0, &mut j0);
    for step in 0..steps {
        jac_at(2 * step + 1, &mut jm);
        jac_at(2 * step + 2, &mut j1);
        product(&mut k1, &j0, &yy);
        shifted(&mut tmp, &yy, &k1, 0.5 * dt);
        product(&mut k2, &jm, &tmp);
        shifted(&mut tmp, &yy, &k2, 0.5 * dt);
        product(&mut k3, &jm, &tmp);
        shifted(&mut tmp, &yy, &k3, dt);
        product(&mut k4, &j1, &tmp);
        for j in 0..m {
            for i in 0..m {
                yy[(i, j)] +=
                    dt / 6.0 * (k1[(i, j)] + 2.0 * k2[(i, j)] + 2.0 * k3[(i, j)] + k4[(i, j)]);
            }
        }
        std::mem::swap(&mut j0, &mut j1);
    }
    yy
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random entries in (−1, 1).
    fn entries(len: usize, seed: u64) -> Vec<f64> {
        let mut x = seed;
        (0..len)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
            })
            .collect()
    }

    /// The Galerkin blocks from the transforms equal the direct sum over
    /// samples and block pairs (module docs, ∂R_b/∂Q_l) to round-off, for
    /// arbitrary (not trigonometric) samples: the identity is the discrete one.
    #[test]
    fn galerkin_blocks_equal_the_direct_sum() {
        let (n, harmonics, omega) = (3, 5, 1.7);
        let (nb, samples) = (2 * harmonics + 1, 4 * harmonics + 1);
        let (jq, jv) = (entries(samples * n * n, 1), entries(samples * n * n, 2));
        let mut fast = Mat::<f64>::zeros(n * nb, n * nb);
        galerkin_blocks(n, harmonics, samples, omega, &jq, &jv, &mut fast);
        let mut direct = Mat::<f64>::zeros(n * nb, n * nb);
        for j in 0..samples {
            let tau = 2.0 * PI * j as f64 / samples as f64;
            for b in 0..nb {
                let wb = if b == 0 { 1.0 } else { 2.0 } * basis(b, tau).0 / samples as f64;
                for l in 0..nb {
                    let (g, dg) = basis(l, tau);
                    for r in 0..n {
                        for c in 0..n {
                            let e = j * n * n + r * n + c;
                            direct[(b * n + r, l * n + c)] -= wb * (g * jq[e] + omega * dg * jv[e]);
                        }
                    }
                }
            }
        }
        let err = (0..n * nb)
            .flat_map(|r| (0..n * nb).map(move |c| (r, c)))
            .map(|(r, c)| (fast[(r, c)] - direct[(r, c)]).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-14, "largest difference {err:e}");
    }

    /// RK4 on ÿ-form Jacobians with the half products equals the full
    /// products to round-off (time-varying lower rows).
    #[test]
    fn kinematic_products_equal_the_full_ones() {
        let (n, steps, period) = (3, 40, 0.9);
        let m = 2 * n;
        let lower = entries(steps * 2 * n * m + n * m, 3);
        let jac = |i: usize, j: &mut Mat<f64>| {
            for r in 0..m {
                for c in 0..m {
                    j[(r, c)] = if r < n {
                        (c == n + r) as u8 as f64
                    } else {
                        lower[i * n * m + (r - n) * m + c]
                    };
                }
            }
        };
        let (a, b) = (
            variational_rk4(m, period, steps, true, jac),
            variational_rk4(m, period, steps, false, jac),
        );
        let err = (0..m)
            .flat_map(|r| (0..m).map(move |c| (r, c)))
            .map(|(r, c)| (a[(r, c)] - b[(r, c)]).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-13, "largest difference {err:e}");
    }

    /// The interpolated Jacobians by one matrix product equal the Dirichlet
    /// kernel's sum at every half step (here through the monodromy of a
    /// constant-coefficient sample set, whose exact value is exp(A T)).
    #[test]
    fn interpolated_monodromy_of_constant_samples_is_the_exponential() {
        // ẋ = v, v̇ = −x: J constant at every sample, M = rotation by T.
        let (n, samples, period, steps) = (1, 9, 1.3, 400);
        let one: Vec<f64> = [0.0, 1.0, -1.0, 0.0].repeat(samples);
        let m = monodromy_interpolated(n, &one, samples, period, steps);
        let (s, c) = period.sin_cos();
        let exact = [[c, s], [-s, c]];
        for r in 0..2 {
            for k in 0..2 {
                // RK4 error (T/steps)^4 · T ≈ 1e-13.
                assert!(
                    (m[(r, k)] - exact[r][k]).abs() < 1e-11,
                    "{r},{k}: {}",
                    m[(r, k)]
                );
            }
        }
    }
}
