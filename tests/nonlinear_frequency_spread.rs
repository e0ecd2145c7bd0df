//! `omega_spread` (`nonlinear::time::frequency::ratio_spread`): the spread of the
//! frequency ratio period by period over the measurement window.
//!
//! Source: closed form. The measured coordinate `x(t) = cos t + ε cos(k t)`
//! (two uncoupled linear oscillators, x their sum) against the reference
//! `cos t`, whose full periods are exactly 2π; its zero crossings are found on
//! the closed form by bisection to 1e-15, independently of RK4 and the Hermite
//! interpolant. Tolerance: 1e-9 absolute on the spread (RK4 at 2000 steps per
//! period of cos t places a crossing to ~1e-12 of a period; the spreads
//! compared are 1e-3 to 1e-1).

use shellflutter::nonlinear::time::frequency::{
    OMEGA_SPREAD_TOLERANCE, ratio_spread, single_frequency, zero_crossing_frequency,
};
use std::f64::consts::PI;

/// `y = (x, x₂, ẋ, ẋ₂)` with `x = y₁ + y₂`, `x₂ = y₂`: `ẍ = −x − (k² − 1) x₂`,
/// `ẍ₂ = −k² x₂`; from `x = 1 + ε`, `x₂ = ε` at rest, `x(t) = cos t + ε cos kt`.
fn measured(
    eps: f64,
    k: f64,
    crossings: usize,
) -> shellflutter::nonlinear::time::frequency::Crossings {
    let rhs = |y: &[f64], dy: &mut [f64]| {
        dy[0] = y[2];
        dy[1] = y[3];
        dy[2] = -y[0] - (k * k - 1.0) * y[1];
        dy[3] = -k * k * y[1];
    };
    let dt = 2.0 * PI / (2000.0 * k.max(1.0));
    zero_crossing_frequency(
        rhs,
        &[1.0 + eps, eps, 0.0, 0.0],
        0,
        2,
        dt,
        crossings,
        1_000_000,
    )
    .expect("x oscillates")
}

/// The crossings of `cos t + ε cos kt` by bisection between the sign changes
/// of a fine sampling.
fn closed_form_crossings(eps: f64, k: f64, count: usize) -> Vec<f64> {
    let x = |t: f64| t.cos() + eps * (k * t).cos();
    let h = 1e-3;
    let mut out = Vec::new();
    let mut t = 0.0;
    while out.len() < count {
        let (a, b) = (t, t + h);
        if x(a) > 0.0 && x(b) <= 0.0 || x(a) < 0.0 && x(b) >= 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if (x(mid) > 0.0) == (x(lo) > 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            out.push(0.5 * (lo + hi));
        }
        t = b;
    }
    out
}

#[test]
fn one_frequency_has_no_spread() {
    let c = measured(0.0, 3.7, 7);
    let s = ratio_spread(&c, &c).unwrap();
    assert_eq!(s, 0.0);
    // Against the exact reference, a pure cosine spreads by RK4's error only.
    let exact = shellflutter::nonlinear::time::frequency::Crossings {
        times: (0..7).map(|j| PI / 2.0 + j as f64 * PI).collect(),
        omega: 1.0,
        steps: 0,
    };
    let s = ratio_spread(&exact, &c).unwrap();
    assert!(s < 1e-9, "{s:e}");
    assert!(single_frequency(s));
}

#[test]
fn a_beat_spreads_as_the_closed_form_crossings() {
    let reference = shellflutter::nonlinear::time::frequency::Crossings {
        times: (0..7).map(|j| PI / 2.0 + j as f64 * PI).collect(),
        omega: 1.0,
        steps: 0,
    };
    for (eps, k) in [(0.01, 3.7), (0.05, 12.2), (0.2, 5.3)] {
        let c = measured(eps, k, 7);
        let exact = closed_form_crossings(eps, k, 7);
        let periods: Vec<f64> = exact.windows(3).map(|w| w[2] - w[0]).collect();
        let ratios: Vec<f64> = periods.iter().map(|t| 2.0 * PI / t).collect();
        let want = ratios.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - ratios.iter().cloned().fold(f64::INFINITY, f64::min);
        let got = ratio_spread(&reference, &c).unwrap();
        println!(
            "eps = {eps}, k = {k}: spread {got:.6e} (closed form {want:.6e}, difference {:.1e})",
            (got - want).abs()
        );
        assert!(
            (got - want).abs() < 1e-9,
            "eps = {eps}, k = {k}: {got:e} against {want:e}"
        );
        assert!(got > 1e-3, "a beat of {eps} spreads the periods: {got:e}");
    }
    // The flag's threshold.
    assert!(single_frequency(OMEGA_SPREAD_TOLERANCE));
    assert!(!single_frequency(1.0001 * OMEGA_SPREAD_TOLERANCE));
}

#[test]
fn a_beat_in_both_runs_cancels() {
    // The same beat in the reference and the measured run (linear modes coupled
    // by the flow, seen by both): the ratio is one number.
    let c = measured(0.1, 4.3, 7);
    assert_eq!(ratio_spread(&c, &c), Some(0.0));
}

#[test]
fn one_period_or_unequal_windows_have_no_spread() {
    let three = measured(0.0, 2.0, 3);
    assert_eq!(ratio_spread(&three, &three), None);
    let seven = measured(0.0, 2.0, 7);
    let five = measured(0.0, 2.0, 5);
    assert_eq!(ratio_spread(&seven, &five), None);
    assert!(ratio_spread(&five, &five).is_some());
}
