//! RK4 order and zero-crossing frequency extraction on textbook oscillators.
//!
//! - Linear oscillator ẍ + x = 0, x(0) = 1: exact x = cos t; RK4's global error
//!   at t = 10 falls as dt⁴ (Butcher 2008, §32): fitted log–log slope within
//!   0.1 of 4 over dt = 0.2 … 0.025.
//! - Duffing ẍ + ω²x + εx³ = 0, x(0) = A, ẋ(0) = 0: Lindstedt–Poincaré to second
//!   order (Nayfeh & Mook 1979, Nonlinear Oscillations, §4.1.1) with ε̃ = εA²/ω²,
//!   `ω_NL/ω = 1 + 3ε̃/8 − 21ε̃²/256 + O(ε̃³)`; at ε̃ = 1e-3 the ratio must match
//!   to 1e-9 (the O(ε̃³) remainder is ~1e-10, the measurement noise below 1e-11).
//! - Quadratic–cubic ẍ + ω²x + α₂x² + α₃x³ = 0 (Nayfeh & Mook 1979, §4.1.2,
//!   Eq. 4.1.32): `ω_NL/ω ≈ 1 + (3α₃/(8ω²) − 5α₂²/(12ω⁴)) a²` for the
//!   first-harmonic amplitude a; x(0) = A gives a = A + O(A²), so the shift
//!   `ω_NL/ω − 1` must match to a relative O(A) = 2 % at A = 0.01.

use shellflutter::nonlinear::orbits::rk4::rk4_integrate;
use shellflutter::nonlinear::time::frequency::zero_crossing_frequency;
use shellflutter::quadrature::gauss_legendre_unit;

#[test]
fn rk4_global_error_falls_as_dt_to_the_fourth() {
    let t_end = 10.0;
    let mut points = Vec::new();
    for steps in [50usize, 100, 200, 400] {
        let dt = t_end / steps as f64;
        let y = rk4_integrate(
            |y, dy| {
                dy[0] = y[1];
                dy[1] = -y[0];
            },
            &[1.0, 0.0],
            dt,
            steps,
        );
        let err = ((y[0] - t_end.cos()).powi(2) + (y[1] + t_end.sin()).powi(2)).sqrt();
        points.push((dt.ln(), err.ln()));
        println!("dt = {dt:.4}  error = {err:.3e}");
    }
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n, sy / n);
    let slope = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / points.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    println!("RK4 log-log slope = {slope:.4}");
    assert!((slope - 4.0).abs() < 0.1, "slope {slope}");
}

#[test]
fn gauss_legendre_integrates_degree_2k_minus_1() {
    for k in [2usize, 5, 8, 16] {
        let rule = gauss_legendre_unit(k);
        let total: f64 = rule.iter().map(|p| p.1).sum();
        assert!((total - 1.0).abs() < 1e-14);
        let d = 2 * k - 1;
        let val: f64 = rule.iter().map(|p| p.1 * p.0.powi(d as i32)).sum();
        assert!((val - 1.0 / (d as f64 + 1.0)).abs() < 1e-14, "k={k}");
    }
}

/// omega_ratio of ẍ + ω²x + α₂x² + α₃x³ = 0 measured like the shell's.
fn ratio(omega: f64, a2: f64, a3: f64, amp: f64, steps_per_period: usize) -> f64 {
    let dt = 2.0 * std::f64::consts::PI / (omega * steps_per_period as f64);
    let measure = |nl: f64| {
        zero_crossing_frequency(
            |y, dy| {
                dy[0] = y[1];
                dy[1] = -omega * omega * y[0] - nl * (a2 * y[0] * y[0] + a3 * y[0].powi(3));
            },
            &[amp, 0.0],
            0,
            1,
            dt,
            7,
            100 * steps_per_period,
        )
        .unwrap()
        .omega
    };
    measure(1.0) / measure(0.0)
}

#[test]
fn duffing_matches_lindstedt_to_second_order() {
    let omega = 2.0 * std::f64::consts::PI * 500.0;
    let eps = 1e-3 * omega * omega; // ε̃ = εA²/ω² = 1e-3 at A = 1
    let e = 1e-3;
    let lindstedt = 1.0 + 3.0 * e / 8.0 - 21.0 * e * e / 256.0;
    for spp in [100, 200, 400] {
        let r = ratio(omega, 0.0, eps, 1.0, spp);
        println!(
            "Duffing, {spp} steps/period: ratio − 1 = {:.12e}  Lindstedt {:.12e}  diff {:.2e}",
            r - 1.0,
            lindstedt - 1.0,
            r - lindstedt
        );
        assert!((r - lindstedt).abs() < 1e-9, "{r} vs {lindstedt}");
    }
    // Softening sign and a tiny shift: ε̃ = −1e-7 must be resolved to 1 %.
    let r = ratio(omega, 0.0, -1e-7 * omega * omega, 1.0, 100);
    let expect = 1.0 - 3.0e-7 / 8.0;
    println!(
        "Duffing ε̃ = −1e-7: ratio − 1 = {:.6e} (expected {:.6e})",
        r - 1.0,
        expect - 1.0
    );
    assert!(((r - 1.0) / (expect - 1.0) - 1.0).abs() < 1e-2);
}

#[test]
fn quadratic_cubic_matches_harmonic_balance() {
    let omega = 1.0;
    let (a2, a3, amp) = (1.0, 1.0, 0.01);
    let r = ratio(omega, a2, a3, amp, 200);
    let shift =
        (3.0 * a3 / (8.0 * omega * omega) - 5.0 * a2 * a2 / (12.0 * omega.powi(4))) * amp * amp;
    println!(
        "quadratic–cubic: ratio − 1 = {:.6e}, estimate {:.6e}",
        r - 1.0,
        shift
    );
    assert!(((r - 1.0) / shift - 1.0).abs() < 0.02);
}
