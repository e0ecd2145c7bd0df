//! Continuation through a subcritical Hopf point and its fold
//! (`src/nonlinear/orbits/continuation.rs`), on a small modal system
//! with a known answer that shares no code with the shell's physics: a
//! flutter-like lead mode q₁ with cubic and quintic restoring terms and a
//! cubic–quintic (Bautin) energy input, and a stiff mode q₂ driven by q₁²
//! (as the shell's axisymmetric modes are by w²) that does not act back:
//!
//! ```text
//! q̈₁ + ω₁² q₁ + k₃ q₁³ + k₅ q₁⁵ = ε ω₁ q̇₁ [ (p − 1) + a ρ² − b ρ⁴ ],   ρ = q₁/h
//! q̈₂ + 2ζ₂ω₂ q̇₂ + ω₂² q₂ = β q₁²,      k₃ = c₃ ω₁²/h²,  k₅ = c₅ ω₁²/h⁴
//! ```
//!
//! Closed form (first-order averaging, q₁ = r cos φ, Nayfeh & Mook,
//! *Nonlinear Oscillations*, ch. 4; Kuznetsov, *Elements of Applied
//! Bifurcation Theory*, §8.3 for the Bautin normal form):
//!
//! ```text
//! ṙ = ε ω₁ r [ (p − 1)/2 + a ρ²/8 − b ρ⁴/16 ]
//! Hopf:     p_c = 1, ω = ω₁; a > 0: subcritical (orbits for p < 1, unstable)
//! branch:   p(ρ) = 1 − a ρ²/4 + b ρ⁴/8
//! fold:     ρ_f = √(a/b),   p_f = 1 − a²/(8b)
//! Floquet:  μ(ρ) = exp(π ε ρ² (a − b ρ²)/2)  (> 1 below the fold, < 1 above)
//! frequency ω(ρ) = ω₁ [1 + 3c₃ρ²/8 + 5c₅ρ⁴/16]    (Lindstedt, first order in c₃, c₅)
//! q₂'s multipliers: |μ| = exp(−2π ζ₂ ω₂/ω)  (0.15 here: below the lead's)
//! ```
//!
//! Tolerances and why:
//! - Hopf point: the eigenvalue crossing of the linearisation (bisection to
//!   1e-12): 1e-9 in p and ω (measured: exact to print precision).
//! - Without restoring terms (c₃ = c₅ = 0) the averaged fold is exact to
//!   O(ε²) (the O(ε) correction of a force odd in q̇ averages out) plus RK4
//!   and Newton errors: 1e-5 relative in ρ_f and 1 − p_f at ε = 10⁻³, 5·10⁻⁴
//!   (measured ≤ 5.7e-7).
//! - With c₃ = −0.01, c₅ = 10⁻³ the orbit carries harmonics of relative size
//!   ~|c₃|ρ²/32 and the averaged amplitude equation errs by about
//!   (|c₃|ρ² + c₅ρ⁴)/8 (3e-3 at the fold): 3e-3 on ρ_f and 1 − p_f (measured 1.4e-4, 5.1e-4,
//!   the same at ε/2: not an O(ε) error); ln μ within 2 % (+2e-6) of the
//!   closed form (c₃ρ², c₅ρ⁴ reach 0.06 at ρ = 2.5; measured ≤ 1.3 %); the
//!   frequency within 2e-4 relative (the neglected (c₃ρ²)² terms, measured
//!   ≤ 6.7e-5); the stability changes exactly at the fold (|μ| = 1 there to 1e-5);
//!   the exponent of A in p_c − p from the first two orbits within 0.02 of ½.
//! - The study's record of the branch (`study::record::ContinuedBranch`)
//!   finds the same fold and says `hopf_type = "subcritical"`.
//! - The supercritical mirror (a < 0) keeps the fixed-p start (first orbits
//!   at p_c(1 + 10⁻³), p_c(1 + 2·10⁻³) exactly, as before this start existed),
//!   has no fold, and its orbits lie on p(ρ) within 1e-3 relative.

use faer::Mat;
use shellflutter::nonlinear::orbits::continuation::{self, ContinuationOptions, HopfType};
use shellflutter::nonlinear::orbits::periodic::{PeriodicOrbit, PeriodicSystem};
use shellflutter::study::record::{ContinuedBranch, OrbitPoint};
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy)]
struct Bautin {
    w1: f64,
    eps: f64,
    a: f64,
    b: f64,
    c3: f64,
    c5: f64,
    h: f64,
    w2: f64,
    zeta2: f64,
    beta: f64,
}

impl Bautin {
    fn new(eps: f64, a: f64, b: f64) -> Self {
        Self::with_restoring(eps, a, b, -0.01, 1e-3)
    }
    fn with_restoring(eps: f64, a: f64, b: f64, c3: f64, c5: f64) -> Self {
        let w1 = 2.0 * PI * 100.0;
        Self {
            w1,
            eps,
            a,
            b,
            c3,
            c5,
            h: 1e-3,
            w2: 5.0 * w1,
            zeta2: 0.06,
            beta: 0.3 * w1 * w1 / 1e-3,
        }
    }
    fn g(&self, p: f64, q1: f64) -> f64 {
        let r2 = (q1 / self.h).powi(2);
        (p - 1.0) + self.a * r2 - self.b * r2 * r2
    }
    /// Closed forms of the module docs.
    fn p_of(&self, rho: f64) -> f64 {
        1.0 - self.a * rho * rho / 4.0 + self.b * rho.powi(4) / 8.0
    }
    fn mu_of(&self, rho: f64) -> f64 {
        (PI * self.eps * rho * rho * (self.a - self.b * rho * rho) / 2.0).exp()
    }
    fn freq_of(&self, rho: f64) -> f64 {
        self.w1 * (1.0 + 3.0 * self.c3 * rho * rho / 8.0 + 5.0 * self.c5 * rho.powi(4) / 16.0)
            / (2.0 * PI)
    }
}

impl PeriodicSystem for Bautin {
    fn coordinates(&self) -> usize {
        2
    }
    fn lead(&self) -> usize {
        0
    }
    fn length_scale(&self) -> f64 {
        self.h
    }
    fn time_step(&self) -> f64 {
        2.0 * PI / (self.w2 * 100.0)
    }
    fn vector_field(&self, p: f64, y: &[f64], dy: &mut [f64]) {
        let (q1, q2, v1, v2) = (y[0], y[1], y[2], y[3]);
        let (k3, k5) = (
            self.c3 * self.w1.powi(2) / self.h.powi(2),
            self.c5 * self.w1.powi(2) / self.h.powi(4),
        );
        dy[0] = v1;
        dy[1] = v2;
        dy[2] = -self.w1 * self.w1 * q1 - k3 * q1.powi(3) - k5 * q1.powi(5)
            + self.eps * self.w1 * v1 * self.g(p, q1);
        dy[3] = -self.w2 * self.w2 * q2 - 2.0 * self.zeta2 * self.w2 * v2 + self.beta * q1 * q1;
    }
    fn vector_field_jacobian(&self, p: f64, y: &[f64]) -> Mat<f64> {
        let (q1, v1) = (y[0], y[2]);
        let (k3, k5) = (
            self.c3 * self.w1.powi(2) / self.h.powi(2),
            self.c5 * self.w1.powi(2) / self.h.powi(4),
        );
        let h2 = self.h * self.h;
        let dg = 2.0 * self.a * q1 / h2 - 4.0 * self.b * q1.powi(3) / (h2 * h2);
        let mut j = Mat::<f64>::zeros(4, 4);
        j[(0, 2)] = 1.0;
        j[(1, 3)] = 1.0;
        j[(2, 0)] = -self.w1 * self.w1 - 3.0 * k3 * q1 * q1 - 5.0 * k5 * q1.powi(4)
            + self.eps * self.w1 * v1 * dg;
        j[(2, 2)] = self.eps * self.w1 * self.g(p, q1);
        j[(3, 0)] = 2.0 * self.beta * q1;
        j[(3, 1)] = -self.w2 * self.w2;
        j[(3, 3)] = -2.0 * self.zeta2 * self.w2;
        j
    }
}

/// Where p turns back along the branch (the study's `find_folds`).
fn folds(branch: &[PeriodicOrbit]) -> Vec<usize> {
    (1..branch.len() - 1)
        .filter(|&k| {
            (branch[k].p_inf - branch[k - 1].p_inf) * (branch[k + 1].p_inf - branch[k].p_inf) < 0.0
        })
        .collect()
}

fn opts(orbits: usize) -> ContinuationOptions {
    ContinuationOptions {
        orbits,
        step: 0.1,
        ..Default::default()
    }
}

/// Hopf point, branch and fold of one ε; returns (ρ_f, p_f) measured.
fn subcritical_case(s: Bautin, check_all: bool) -> (f64, f64) {
    let eps = s.eps;
    let (pc, w) = continuation::hopf_point(&s, 1.7, 1e-12).unwrap();
    println!(
        "ε = {eps}: Hopf p_c = {pc:.12} (exact 1), ω/ω₁ − 1 = {:+.2e}",
        w / s.w1 - 1.0
    );
    assert!((pc - 1.0).abs() < 1e-9 && (w / s.w1 - 1.0).abs() < 1e-9);
    let branch = continuation::continue_branch(&s, pc, w, &opts(30)).unwrap();
    for (k, o) in branch.iter().enumerate() {
        println!(
            "  {k:2}  p = {:.6}  A/h = {:.5}  (closed form p {:.6})  {:.4} Hz ({:.4})  μ_max {:.7} ({:.7})  {}",
            o.p_inf,
            o.amplitude,
            s.p_of(o.amplitude),
            o.freq_hz(),
            s.freq_of(o.amplitude),
            o.floquet_max,
            s.mu_of(o.amplitude),
            if o.stable { "stable" } else { "unstable" }
        );
    }
    assert_eq!(
        HopfType::from_first_orbit(pc, branch[0].p_inf),
        HopfType::Subcritical
    );
    assert!(!branch[0].stable && !branch[1].stable);
    let f = folds(&branch);
    assert_eq!(f.len(), 1, "one fold: {f:?}");
    let k = f[0];
    // The study's record of this branch says the same.
    let orbits: Vec<OrbitPoint> = branch.iter().map(OrbitPoint::from).collect();
    let record = ContinuedBranch {
        hopf_p_inf: pc,
        hopf_freq_hz: w / (2.0 * PI),
        basis_size: 2,
        folds: ContinuedBranch::find_folds(&orbits),
        fold_points: Vec::new(),
        orbits,
        waves: None,
    };
    assert_eq!(record.folds, f);
    assert_eq!(record.hopf_type(), "subcritical");
    let fold = continuation::fold_point(&s, &branch, k, pc, w, &opts(30)).unwrap();
    let (rho_f, p_f) = ((s.a / s.b).sqrt(), 1.0 - s.a * s.a / (8.0 * s.b));
    println!(
        "  fold near orbit {k}: p_f = {:.7} (closed form {p_f:.7}, 1 − p_f {:+.3e} rel), A/h = {:.6} ({rho_f:.6}, {:+.3e} rel), μ_max {:.8}",
        fold.p_inf,
        (1.0 - fold.p_inf) / (1.0 - p_f) - 1.0,
        fold.amplitude,
        fold.amplitude / rho_f - 1.0,
        fold.floquet_max
    );
    if check_all {
        assert!(((1.0 - fold.p_inf) / (1.0 - p_f) - 1.0).abs() < 3e-3);
        assert!((fold.amplitude / rho_f - 1.0).abs() < 3e-3);
        // The stability changes at the fold: unstable before, stable after.
        assert!(branch[..k].iter().all(|o| !o.stable));
        assert!(branch[k + 1..].iter().all(|o| o.stable));
        assert!((fold.floquet_max - 1.0).abs() < 1e-5);
        // p turns back past the fold and recrosses p_c (ρ = 2 at p = 1).
        assert!(branch.last().unwrap().p_inf > 1.0);
        for o in &branch {
            let (lm, lc) = (o.floquet_max.ln(), s.mu_of(o.amplitude).ln());
            assert!((lm - lc).abs() <= 0.02 * lc.abs() + 2e-6, "{lm} vs {lc}");
            assert!((o.freq_hz() / s.freq_of(o.amplitude) - 1.0).abs() < 2e-4);
        }
        // Near the Hopf point: p_c − p ∝ A² (the exponent ½ of A in p_c − p).
        let (o1, o2) = (&branch[0], &branch[1]);
        let e = (o2.amplitude / o1.amplitude).ln() / ((pc - o2.p_inf) / (pc - o1.p_inf)).ln();
        println!("  exponent of A in (p_c − p): {e:.5}");
        assert!((e - 0.5).abs() < 0.02);
    }
    (fold.amplitude, fold.p_inf)
}

#[test]
fn subcritical_hopf_fold_and_stability_match_the_closed_form() {
    let s = Bautin::new(1e-3, 0.8, 0.4);
    let (rf, pf) = ((s.a / s.b).sqrt(), 1.0 - s.a * s.a / (8.0 * s.b));
    let (r1, p1) = subcritical_case(s, true);
    let (r2, p2) = subcritical_case(Bautin::new(5e-4, 0.8, 0.4), false);
    println!(
        "fold error ε = 1e-3: ρ {:+.3e}, 1 − p {:+.3e};  ε = 5e-4: ρ {:+.3e}, 1 − p {:+.3e}",
        r1 / rf - 1.0,
        (1.0 - p1) / (1.0 - pf) - 1.0,
        r2 / rf - 1.0,
        (1.0 - p2) / (1.0 - pf) - 1.0
    );
}

/// Without the restoring terms (c₃ = c₅ = 0) the orbit is a pure harmonic
/// to O(ε) and the fold of the averaged equation is exact to O(ε²)
/// (the O(ε) correction of the amplitude equation averages to zero for a
/// force odd in q̇): 1e-5 relative (module docs).
#[test]
fn fold_without_restoring_terms_is_the_averaged_one() {
    for eps in [1e-3, 5e-4] {
        let s = Bautin::with_restoring(eps, 0.8, 0.4, 0.0, 0.0);
        let (rf, pf) = ((s.a / s.b).sqrt(), 1.0 - s.a * s.a / (8.0 * s.b));
        let (r, p) = subcritical_case(s, false);
        println!(
            "c = 0, ε = {eps}: fold ρ {:+.3e}, 1 − p {:+.3e}",
            r / rf - 1.0,
            (1.0 - p) / (1.0 - pf) - 1.0
        );
        assert!((r / rf - 1.0).abs() < 1e-5 && ((1.0 - p) / (1.0 - pf) - 1.0).abs() < 1e-5);
    }
}

#[test]
fn supercritical_mirror_keeps_the_fixed_p_start_and_has_no_fold() {
    let s = Bautin::new(1e-3, -0.8, 0.4);
    let (pc, w) = continuation::hopf_point(&s, 1.7, 1e-12).unwrap();
    let branch = continuation::continue_branch(&s, pc, w, &opts(8)).unwrap();
    for o in &branch {
        println!(
            "  p = {:.6}  A/h = {:.5}  (closed form p {:.6})  μ_max {:.7} ({:.7})",
            o.p_inf,
            o.amplitude,
            s.p_of(o.amplitude),
            o.floquet_max,
            s.mu_of(o.amplitude)
        );
    }
    assert_eq!(branch[0].p_inf, pc * (1.0 + 1e-3));
    assert_eq!(branch[1].p_inf, pc * (1.0 + 2e-3));
    assert_eq!(
        HopfType::from_first_orbit(pc, branch[0].p_inf),
        HopfType::Supercritical
    );
    assert!(folds(&branch).is_empty());
    assert!(branch.iter().all(|o| o.stable));
    for o in &branch {
        assert!((o.p_inf / s.p_of(o.amplitude) - 1.0).abs() < 1e-3);
    }
}

/// The whole-series arclength (`ContinuationOptions::whole_series`: the
/// metric a branch falls back to where the observed triple (q_lead/h,
/// T/T₀, p/p_c) stops parametrising it) follows the same branch by other
/// steps: each of its orbits is the observed branch's orbit of the same
/// q_lead(0)/h (found from the nearest observed orbit), p∞ and period to
/// 1e-10 relative (both are Newton solutions of the same equations to
/// 1e-12), and the fold refined from either branch is the same: p∞ to
/// 1e-10, A/h to 1e-6 (at a fold dp∞/dA = 0, so A is fixed only to the
/// square root of p∞'s relative error, ~3e-7 for 1e-13).
#[test]
fn whole_series_steps_follow_the_same_branch() {
    let s = Bautin::with_restoring(1e-3, 0.8, 0.4, -0.01, 1e-3);
    let (pc, w) = continuation::hopf_point(&s, 1.7, 1e-12).unwrap();
    let observed = continuation::continue_branch(&s, pc, w, &opts(30)).unwrap();
    let whole_opts = ContinuationOptions {
        whole_series: true,
        ..opts(30)
    };
    let whole = continuation::continue_branch(&s, pc, w, &whole_opts).unwrap();
    // The same start, then other steps.
    assert_eq!(whole[..2], observed[..2]);
    assert!((whole[2].amplitude - observed[2].amplitude).abs() > 1e-6);
    let h = s.length_scale();
    let mut worst = (0.0f64, 0.0f64);
    for o in &whole[2..] {
        let a = o.y0[s.lead()] / h;
        let near = observed
            .iter()
            .min_by(|x, y| {
                let d = |z: &PeriodicOrbit| (z.y0[s.lead()] / h - a).abs();
                d(x).total_cmp(&d(y))
            })
            .unwrap();
        let r = continuation::orbit_with_amplitude_near(&s, near, a, pc, w, &opts(30)).unwrap();
        worst.0 = worst.0.max((r.p_inf / o.p_inf - 1.0).abs());
        worst.1 = worst.1.max((r.period / o.period - 1.0).abs());
    }
    println!(
        "{} observed and {} whole-series orbits; worst difference at equal q_lead(0): p∞ {:.1e}, period {:.1e}",
        observed.len(),
        whole.len(),
        worst.0,
        worst.1
    );
    assert!(worst.0 < 1e-10 && worst.1 < 1e-10, "{worst:?}");
    let (fo, fw) = (folds(&observed), folds(&whole));
    assert_eq!((fo.len(), fw.len()), (1, 1));
    let a = continuation::fold_point(&s, &observed, fo[0], pc, w, &opts(30)).unwrap();
    let b = continuation::fold_point(&s, &whole, fw[0], pc, w, &whole_opts).unwrap();
    println!(
        "fold: p∞ {:.12} / {:.12}, A/h {:.10} / {:.10}",
        a.p_inf, b.p_inf, a.amplitude, b.amplitude
    );
    assert!((a.p_inf / b.p_inf - 1.0).abs() < 1e-10);
    assert!((a.amplitude / b.amplitude - 1.0).abs() < 1e-6);
}
