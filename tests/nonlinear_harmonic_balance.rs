//! Harmonic balance (`src/nonlinear/orbits/harmonic_balance.rs`) on oscillators
//! whose periodic orbits are known, and its Floquet multipliers on the
//! Mathieu equation.
//!
//! Sources and tolerances:
//! - van der Pol `ẍ − μ(1 − x²)ẋ + x = 0`, μ = 1: period 6.6632868593231301897
//!   and amplitude 2.0086198608748431365 (Hairer, Nørsett & Wanner, *Solving
//!   Ordinary Differential Equations I*, §II.10, the periodic orbit of their
//!   test problem; Amore, arXiv:2111.12198, to 30 digits). Harmonic balance
//!   converges exponentially in H: with the top harmonics' share below 1e-12
//!   the period within 1e-11 relative and the amplitude within 1e-10 (measured
//!   in the test's output).
//! - van der Pol μ = 3: the strongly non-harmonic orbit (relaxation begins),
//!   against an independent method, shooting with RK4 at two steps and
//!   Richardson extrapolation (error O(dt⁴): the extrapolated period is good
//!   to ~1e-10): 1e-9 relative in the period. (A published high-precision
//!   value for μ = 3 was not found in the references at hand; the literature
//!   value T ≈ 8.8591 of the period tables, e.g. Andersen & Geer, SIAM J.
//!   Appl. Math. 42 (1982), agrees to its printed digits.)
//! - undamped Duffing `ẍ + x + β x³ = 0` at prescribed amplitude, against
//!   its elliptic-integral period (`reference::oscillators`, written
//!   independently): 1e-11 relative; the unfolding parameter λ of
//!   `λ ẋ` (which makes the conservative family's orbit isolated) is 0 to 1e-12.
//! - Mathieu: an autonomous system whose orbit q = cos t (exact, period 2π)
//!   drives x parametrically, `ẍ + (δ + ε q) x = 0`: x's Floquet multipliers
//!   are those of Mathieu's equation `y'' + (a − 2q̃ cos 2z) y = 0`
//!   (z = t/2, a = 4δ, q̃ = 2ε). Its first instability tongue b₁(q̃) < a <
//!   a₁(q̃) (A&S Table 20.1 at q̃ = 1: a₁ = 1.8591080725, b₁ = −0.1102488170,
//!   checked to 1e-9 by `reference::oscillators::mathieu_first_tongue`):
//!   unstable inside, |μ| = 1 (stable to the verdict's 1e-6) outside, at
//!   ±5e-3 from each boundary.

use faer::Mat;
use shellflutter::nonlinear::orbits::fourier::FourierSeries;
use shellflutter::nonlinear::orbits::harmonic_balance::{
    self as hb, Closure, HarmonicBalanceOptions, HbGuess,
};
use shellflutter::nonlinear::orbits::periodic::{PeriodicOrbit, PeriodicSystem, Scales};
use shellflutter::reference::oscillators::{duffing_period, mathieu_first_tongue};
use std::f64::consts::PI;

/// `ẍ = g(x, ẋ, p)`, one coordinate, with ∂g/∂(x, ẋ).
struct OneDof {
    g: fn(f64, f64, f64) -> f64,
    dg: fn(f64, f64, f64) -> (f64, f64),
}

impl PeriodicSystem for OneDof {
    fn coordinates(&self) -> usize {
        1
    }
    fn lead(&self) -> usize {
        0
    }
    fn length_scale(&self) -> f64 {
        1.0
    }
    fn time_step(&self) -> f64 {
        2.0 * PI / 400.0
    }
    fn vector_field(&self, p: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = (self.g)(y[0], y[1], p);
    }
    fn vector_field_jacobian(&self, p: f64, y: &[f64]) -> Mat<f64> {
        let (gx, gv) = (self.dg)(y[0], y[1], p);
        let mut j = Mat::zeros(2, 2);
        j[(0, 1)] = 1.0;
        j[(1, 0)] = gx;
        j[(1, 1)] = gv;
        j
    }
}

/// van der Pol with μ = p.
#[allow(non_upper_case_globals)]
const VanDerPol: OneDof = OneDof {
    g: |x, v, p| p * (1.0 - x * x) * v - x,
    dg: |x, v, p| (-2.0 * p * x * v - 1.0, p * (1.0 - x * x)),
};

fn tight() -> HarmonicBalanceOptions {
    HarmonicBalanceOptions {
        share_tol: 1e-12,
        tol: 1e-12,
        max_harmonics: 80,
        ..Default::default()
    }
}

/// The orbit at μ, reached from the harmonic orbit of μ = 0 in steps of
/// μ of 0.5 at most (Newton from a harmonic start converges up to μ ≈ 1).
fn vdp_orbit(mu: f64, opts: &HarmonicBalanceOptions) -> PeriodicOrbit {
    let t0 = 2.0 * PI;
    let sc = Scales {
        p_c: 1.0,
        t0,
        steps: 2000,
    };
    let mut guess = HbGuess {
        series: FourierSeries::harmonic(&[2.0], &[0.0], 1.0, opts.first_harmonics),
        period: t0,
        p_inf: mu,
    };
    let stages = (mu / 0.5).ceil().max(1.0) as usize;
    let mut orbit = None;
    for k in 1..=stages {
        let m = mu * k as f64 / stages as f64;
        let o = hb::solve(&VanDerPol, &sc, guess.clone(), Closure::FixedP(m), opts)
            .unwrap()
            .unwrap();
        guess = HbGuess {
            series: o.series.clone().unwrap(),
            period: o.period,
            p_inf: m,
        };
        orbit = Some(o);
    }
    orbit.unwrap()
}

#[test]
fn van_der_pol_mu_1_period_and_amplitude() {
    let o = vdp_orbit(1.0, &tight());
    let (t, a) = (6.663_286_859_323_130_2, 2.008_619_860_874_843_1);
    println!(
        "μ = 1: H = {}, T = {:.16} ({:+.2e}), A = {:.16} ({:+.2e}), floquet_max {:.6}",
        o.harmonics,
        o.period,
        o.period / t - 1.0,
        o.amplitude,
        o.amplitude / a - 1.0,
        o.floquet_max
    );
    assert!((o.period / t - 1.0).abs() < 1e-11);
    assert!((o.amplitude / a - 1.0).abs() < 1e-10);
    // The limit cycle attracts: its non-trivial multiplier exp(∮ div f) < 1.
    assert!(o.stable && o.floquet_max < 0.1);
}

/// Shooting with RK4 (period map, Newton on x(0) and T with ẋ(0) = 0),
/// independent of the harmonic balance.
fn vdp_shooting_period(mu: f64, steps: usize, t_guess: f64, x_guess: f64) -> f64 {
    let f = |y: [f64; 2]| [y[1], mu * (1.0 - y[0] * y[0]) * y[1] - y[0]];
    let flow = |x0: f64, t: f64| -> [f64; 2] {
        let mut y = [x0, 0.0];
        let dt = t / steps as f64;
        for _ in 0..steps {
            let k1 = f(y);
            let k2 = f([y[0] + 0.5 * dt * k1[0], y[1] + 0.5 * dt * k1[1]]);
            let k3 = f([y[0] + 0.5 * dt * k2[0], y[1] + 0.5 * dt * k2[1]]);
            let k4 = f([y[0] + dt * k3[0], y[1] + dt * k3[1]]);
            for i in 0..2 {
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        y
    };
    let (mut x, mut t) = (x_guess, t_guess);
    for _ in 0..30 {
        let r = flow(x, t);
        let res = [r[0] - x, r[1]];
        if res[0].abs().max(res[1].abs()) < 1e-14 {
            break;
        }
        let (dx, dt) = (1e-7, 1e-7);
        let rx = flow(x + dx, t);
        let rt = flow(x, t + dt);
        let j = [
            [(rx[0] - r[0]) / dx - 1.0, (rt[0] - r[0]) / dt],
            [(rx[1] - r[1]) / dx, (rt[1] - r[1]) / dt],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        x -= (j[1][1] * res[0] - j[0][1] * res[1]) / det;
        t -= (j[0][0] * res[1] - j[1][0] * res[0]) / det;
    }
    t
}

#[test]
fn van_der_pol_mu_3_against_extrapolated_shooting() {
    // The relaxing orbit's harmonics decay slower: share 1e-10 needs H ≈ 100.
    let opts = HarmonicBalanceOptions {
        share_tol: 1e-10,
        max_harmonics: 200,
        ..tight()
    };
    let o = vdp_orbit(3.0, &opts);
    let (t1, t2) = (
        vdp_shooting_period(3.0, 4000, o.period, o.y0[0]),
        vdp_shooting_period(3.0, 8000, o.period, o.y0[0]),
    );
    let t = t2 + (t2 - t1) / 15.0;
    println!(
        "μ = 3: H = {}, T = {:.13} (shooting {t1:.13}, {t2:.13}, extrapolated {t:.13}: {:+.2e}), A = {:.10}",
        o.harmonics,
        o.period,
        o.period / t - 1.0,
        o.amplitude
    );
    assert!((o.period / t - 1.0).abs() < 1e-9);
}

/// `ẍ + x + β x³ = λ ẋ`, λ = p − 1: the undamped Duffing oscillator at
/// p = 1, where the amplitude-prescribed orbit is isolated by λ.
fn duffing(beta: f64) -> impl PeriodicSystem {
    struct Duffing {
        beta: f64,
        base: OneDof,
    }
    impl PeriodicSystem for Duffing {
        fn coordinates(&self) -> usize {
            1
        }
        fn lead(&self) -> usize {
            0
        }
        fn length_scale(&self) -> f64 {
            1.0
        }
        fn time_step(&self) -> f64 {
            self.base.time_step()
        }
        fn vector_field(&self, p: f64, y: &[f64], dy: &mut [f64]) {
            self.base.vector_field(p, y, dy);
            dy[1] -= self.beta * y[0].powi(3);
        }
        fn vector_field_jacobian(&self, p: f64, y: &[f64]) -> Mat<f64> {
            let mut j = self.base.vector_field_jacobian(p, y);
            j[(1, 0)] -= 3.0 * self.beta * y[0] * y[0];
            j
        }
    }
    Duffing {
        beta,
        base: OneDof {
            g: |x, v, p| -x + (p - 1.0) * v,
            dg: |_, _, p| (-1.0, p - 1.0),
        },
    }
}

#[test]
fn undamped_duffing_against_its_elliptic_period() {
    for (beta, a) in [(1.0, 0.5), (1.0, 2.0), (10.0, 1.5)] {
        let s = duffing(beta);
        let sc = Scales {
            p_c: 1.0,
            t0: 2.0 * PI,
            steps: 1000,
        };
        let opts = tight();
        // Start: the first-order harmonic balance's frequency ω² = 1 + ¾βA².
        let w = (1.0 + 0.75 * beta * a * a).sqrt();
        let guess = HbGuess {
            series: FourierSeries::harmonic(&[a], &[0.0], w, opts.first_harmonics),
            period: 2.0 * PI / w,
            p_inf: 1.05,
        };
        let closure = Closure::Linear {
            c: [1.0, 0.0, 0.0],
            rhs: a,
        };
        let o = hb::solve(&s, &sc, guess, closure, &opts).unwrap().unwrap();
        let t = duffing_period(1.0, beta, a);
        println!(
            "β = {beta}, A = {a}: H = {}, T = {:.15} (elliptic {t:.15}, {:+.2e}), λ = {:+.1e}, A = {:.15}",
            o.harmonics,
            o.period,
            o.period / t - 1.0,
            o.p_inf - 1.0,
            o.amplitude
        );
        assert!((o.period / t - 1.0).abs() < 1e-11);
        assert!((o.p_inf - 1.0).abs() < 1e-12);
        assert!((o.amplitude - a).abs() < 1e-12);
    }
}

/// The orbit q = cos t of `q̈ + q = μ_d (1 − q² − q̇²) q̇` (exact, period 2π)
/// driving `ẍ + (δ + ε q) x = 0`; p = δ.
struct ParametricDrive {
    eps: f64,
}

impl PeriodicSystem for ParametricDrive {
    fn coordinates(&self) -> usize {
        2
    }
    fn lead(&self) -> usize {
        0
    }
    fn length_scale(&self) -> f64 {
        1.0
    }
    fn time_step(&self) -> f64 {
        2.0 * PI / 1000.0
    }
    fn vector_field(&self, p: f64, y: &[f64], dy: &mut [f64]) {
        let (q, x, v, w) = (y[0], y[1], y[2], y[3]);
        dy[0] = v;
        dy[1] = w;
        dy[2] = -q + 0.5 * (1.0 - q * q - v * v) * v;
        dy[3] = -(p + self.eps * q) * x;
    }
    fn vector_field_jacobian(&self, p: f64, y: &[f64]) -> Mat<f64> {
        let (q, x, v) = (y[0], y[1], y[2]);
        let mut j = Mat::zeros(4, 4);
        j[(0, 2)] = 1.0;
        j[(1, 3)] = 1.0;
        j[(2, 0)] = -1.0 - q * v;
        j[(2, 2)] = 0.5 * (1.0 - q * q - 3.0 * v * v);
        j[(3, 0)] = -self.eps * x;
        j[(3, 1)] = -(p + self.eps * q);
        j
    }
}

#[test]
fn mathieu_stability_boundaries() {
    let qt = 1.0;
    let (a1, b1) = mathieu_first_tongue(qt);
    println!("q = 1: a1 = {a1:.10} (A&S 1.8591080725), b1 = {b1:.10} (A&S −0.1102488170)");
    assert!((a1 - 1.859_108_072_5).abs() < 1e-9 && (b1 + 0.110_248_817_0).abs() < 1e-9);
    let s = ParametricDrive { eps: qt / 2.0 };
    let opts = HarmonicBalanceOptions::default();
    let sc = Scales {
        p_c: 1.0,
        t0: 2.0 * PI,
        steps: 1000,
    };
    let (lo, hi) = (b1 / 4.0, a1 / 4.0);
    for (delta, unstable) in [
        (lo - 5e-3, false),
        (lo + 5e-3, true),
        (0.2, true),
        (hi - 5e-3, true),
        (hi + 5e-3, false),
        (0.7, false),
    ] {
        let guess = HbGuess {
            series: FourierSeries::harmonic(&[1.0, 0.0], &[0.0, 0.0], 1.0, 2),
            period: 2.0 * PI,
            p_inf: delta,
        };
        let o = hb::solve(&s, &sc, guess, Closure::FixedP(delta), &opts)
            .unwrap()
            .unwrap();
        println!(
            "δ = {delta:+.5} (a = {:+.5}): T/2π − 1 = {:+.1e}, H = {}, floquet_max = {:.8}, {}",
            4.0 * delta,
            o.period / (2.0 * PI) - 1.0,
            o.harmonics,
            o.floquet_max,
            if o.stable { "stable" } else { "unstable" }
        );
        assert!((o.period / (2.0 * PI) - 1.0).abs() < 1e-12);
        assert_eq!(o.stable, !unstable, "δ = {delta}");
        if !unstable {
            assert!((o.floquet_max - 1.0).abs() < 1e-6);
        } else {
            assert!(o.floquet_max > 1.0 + 1e-3);
        }
    }
}
