//! Harmonic balance against shooting on the shell's periodic orbits
//! (`nonlinear::orbits::harmonic_balance` against the RK4 period map of
//! `nonlinear::orbits::continuation`), orbit by orbit along the same continued branch.
//!
//! The two solvers answer the same equations with different errors: the
//! harmonic balance's truncation at H (top share below 1e-8) and the
//! shooting's RK4 step, O(dt⁴). So the shooting is run at two steps (100
//! and 200 RK4 steps per shortest period) and extrapolated (Richardson,
//! X₂₀₀ + (X₂₀₀ − X₁₀₀)/15). Each harmonic-balance orbit is compared with
//! the shooting's orbit of the same q_lead(0)/h (the turning point both
//! solvers place at t = 0), so the amplitude is equal by construction
//! (`amplitude`, the max |q_lead|, within 1e-4: the shooting's other
//! extremum is an RK4 step's sample, off by O(dt²)); then:
//! - frequency 1e-8 relative, p∞ 1e-7 relative (the tolerances);
//! - the same stability verdict, and `floquet_max` within 1e-6 of the
//!   shooting's at 100 steps (the same RK4 steps of the variational
//!   equations on either orbit) where |μ| − 1 > 1e-4.
//!
//! Small basis (in the suite): the seed shell, 40 elements, n = 23,
//! pm = 0.5, 2 axial modes of cos nθ and cos 2nθ, 3 axisymmetric modes
//! (`samples::seed_donnell_lco`), 8 orbits of its supercritical branch
//! (measured: frequency 1.6e-15, p∞ 3.0e-11, floquet_max 1.4e-9 of the
//! extrapolated shooting; the shooting's own RK4 change 100 → 200 steps is
//! 8e-10 in p∞).
//! The shipped continuation bases (`samples::seed_continuation_basis`,
//! condensed, n = 26 pm = 0.5 and n = 24 pm = 0, subcritical through their
//! folds): every fifth orbit of the 26 and the refined fold, shooting from
//! the harmonic balance's orbits (measured, n = 26 pm = 0.5: frequency
//! ≤ 7.1e-12, p∞ ≤ 3.7e-10, floquet_max ≤ 1.1e-7; the orbits took ~25 min on a
//! loaded machine, the fold by shooting at two steps did not finish in 50
//! more); ignored,
//! `cargo test --release --test nonlinear_hb_shell -- --ignored --nocapture`.

use shellflutter::nonlinear::model::condensed::QuasiStaticAxisymmetric;
use shellflutter::nonlinear::orbits::continuation::{
    self, ContinuationOptions, PeriodicSolver, continue_branch, fold_point, hopf_point,
};
use shellflutter::nonlinear::orbits::periodic::{PeriodicOrbit, PeriodicSystem};

fn branch<S: PeriodicSystem + ?Sized>(
    s: &S,
    pc: f64,
    w: f64,
    orbits: usize,
    step: f64,
    solver: PeriodicSolver,
) -> Vec<PeriodicOrbit> {
    let opts = ContinuationOptions {
        orbits,
        step,
        solver,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let b = continue_branch(s, pc, w, &opts).unwrap();
    println!(
        "{}: {orbits} orbits in {:.1} s",
        solver.as_str(),
        t.elapsed().as_secs_f64()
    );
    b
}

/// Orbit-by-orbit comparison (module docs): each harmonic-balance orbit
/// against the shooting's orbit of the same q_lead(0)/h (re-solved with the
/// amplitude prescribed from the shooting branch's orbit of the same index,
/// at both RK4 steps, extrapolated: the k-th orbit of each branch sits where
/// that solver's own earlier orbits put the secant). Returns the largest
/// relative differences (frequency, p∞, floquet_max).
fn compare<S: PeriodicSystem + ?Sized>(
    systems: [&S; 2],
    pc: f64,
    w: f64,
    hb: &[PeriodicOrbit],
    shooting: [&[PeriodicOrbit]; 2],
    which: &[usize],
) -> [f64; 3] {
    let h = systems[0].length_scale();
    let lead = systems[0].lead();
    let opts = ContinuationOptions {
        solver: PeriodicSolver::Shooting,
        tol: 1e-11,
        max_iterations: 20,
        ..Default::default()
    };
    let ext = |a: f64, b: f64| b + (b - a) / 15.0;
    let mut worst = [0.0f64; 3];
    for &k in which {
        let o = &hb[k];
        let a = o.y0[lead] / h;
        let at = |i: usize| {
            continuation::orbit_with_amplitude_near(systems[i], &shooting[i][k], a, pc, w, &opts)
                .unwrap()
        };
        let (s1, s2) = (at(0), at(1));
        let f = ext(s1.freq_hz(), s2.freq_hz());
        let p = ext(s1.p_inf, s2.p_inf);
        let d = [
            (o.freq_hz() / f - 1.0).abs(),
            (o.p_inf / p - 1.0).abs(),
            (o.floquet_max - s1.floquet_max).abs(),
        ];
        println!(
            "  {k:2}  H {:2}  q0/h {a:.6}  p {:.9} ({:+.1e}; RK4 100/200 {:+.1e})  f {:.9} ({:+.1e}; {:+.1e})  A/h {:.6} ({:+.1e})  μ {:.8} ({:+.1e}) {}",
            o.harmonics,
            o.p_inf,
            o.p_inf / p - 1.0,
            s1.p_inf / s2.p_inf - 1.0,
            o.freq_hz(),
            o.freq_hz() / f - 1.0,
            s1.freq_hz() / s2.freq_hz() - 1.0,
            o.amplitude,
            o.amplitude / s2.amplitude - 1.0,
            o.floquet_max,
            o.floquet_max - s1.floquet_max,
            if o.stable { "stable" } else { "unstable" }
        );
        assert_eq!(o.stable, s1.stable, "orbit {k}: stability verdicts differ");
        assert_eq!(s1.stable, s2.stable);
        assert!(d[0] < 1e-8, "orbit {k}: frequency {:e}", d[0]);
        assert!(d[1] < 1e-7, "orbit {k}: p_inf {:e}", d[1]);
        assert!((o.amplitude / s2.amplitude - 1.0).abs() < 1e-4);
        if (s1.floquet_max - 1.0).abs() > 1e-4 {
            assert!(d[2] < 1e-6, "orbit {k}: floquet_max {:e}", d[2]);
            worst[2] = worst[2].max(d[2]);
        }
        for i in 0..2 {
            worst[i] = worst[i].max(d[i]);
        }
    }
    worst
}

#[test]
fn small_basis_branch_matches_shooting() {
    let (m100, _) = shellflutter::samples::seed_donnell_lco_with_step(0.5, Some(100)).unwrap();
    let (m200, _) = shellflutter::samples::seed_donnell_lco_with_step(0.5, Some(200)).unwrap();
    let (pc, w) = m100.hopf_point(2.0, 1e-10).unwrap();
    let hb = branch(&m100, pc, w, 8, 0.05, ContinuationOptions::default().solver);
    let s100 = branch(&m100, pc, w, 8, 0.05, PeriodicSolver::Shooting);
    let s200 = branch(&m200, pc, w, 8, 0.05, PeriodicSolver::Shooting);
    let all: Vec<usize> = (0..hb.len()).collect();
    let worst = compare([&m100, &m200], pc, w, &hb, [&s100, &s200], &all);
    println!(
        "worst: f {:.1e}, p {:.1e}, floquet_max {:.1e}",
        worst[0], worst[1], worst[2]
    );
}

/// One shipped basis: its branch (26 orbits at step 0.1, as the study) by
/// harmonic balance, every fifth orbit and the last against shooting.
fn shipped(n: usize, pm: f64) {
    let m = shellflutter::samples::seed_continuation_basis(n, pm, 20).unwrap();
    let c100 = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
    let c200 = QuasiStaticAxisymmetric::new(&m, 200).unwrap();
    let (pc, w) = hopf_point(&c100, 4.0, 1e-10).unwrap();
    let hb = branch(&c100, pc, w, 26, 0.1, ContinuationOptions::default().solver);
    // Shooting from the harmonic balance's orbits (a shooting branch of 26
    // orbits takes ~15 min a step size): every fifth orbit and the last.
    let which = [0, 5, 10, 15, 20, 25];
    let worst = compare([&c100, &c200], pc, w, &hb, [&hb, &hb], &which);
    println!(
        "n = {n}, pm = {pm}: worst f {:.1e}, p {:.1e}, floquet_max {:.1e}",
        worst[0], worst[1], worst[2]
    );
}

/// The refined fold of a branch by harmonic balance against the same
/// refinement by shooting at 100 and 200 RK4 steps per shortest period,
/// extrapolated: p∞ within 1e-6 relative (the tolerance).
fn fold_matches_shooting<S: PeriodicSystem + ?Sized>(
    systems: [&S; 2],
    pc: f64,
    w: f64,
    orbits: usize,
    step: f64,
) {
    let hb = branch(
        systems[0],
        pc,
        w,
        orbits,
        step,
        ContinuationOptions::default().solver,
    );
    let k = (1..hb.len() - 1)
        .find(|&k| hb[k].p_inf < hb[k - 1].p_inf && hb[k].p_inf <= hb[k + 1].p_inf)
        .expect("a fold");
    let fold = |s: &S, solver| {
        let opts = ContinuationOptions {
            solver,
            ..Default::default()
        };
        let t = std::time::Instant::now();
        let f = fold_point(s, &hb, k, pc, w, &opts).unwrap();
        println!(
            "  {} fold: p/p_c {:.10}, A/h {:.6} ({:.1} s)",
            solver.as_str(),
            f.p_inf / pc,
            f.amplitude,
            t.elapsed().as_secs_f64()
        );
        f.p_inf
    };
    let fh = fold(systems[0], ContinuationOptions::default().solver);
    let f1 = fold(systems[0], PeriodicSolver::Shooting);
    let f2 = fold(systems[1], PeriodicSolver::Shooting);
    let fe = f2 + (f2 - f1) / 15.0;
    println!(
        "fold p/p_c: harmonic balance {:.10}, shooting {:.10} / {:.10}, extrapolated {:.10} ({:+.1e})",
        fh / pc,
        f1 / pc,
        f2 / pc,
        fe / pc,
        fh / fe - 1.0
    );
    assert!((fh / fe - 1.0).abs() < 1e-6, "{:e}", fh / fe - 1.0);
}

/// A small subcritical basis (seed shell, 40 elements, n = 26, pm = 0.5, 6
/// radial modes of cos nθ, 2 of cos 2nθ, 10 axisymmetric modes condensed, no
/// damping: the shipped study's case on a smaller basis, whose branch turns
/// back below p_c and folds at p/p_c ≈ 0.8175, A/h ≈ 0.83): its fold by both
/// solvers (measured: 2.2e-10 from the extrapolated shooting fold).
#[test]
fn small_subcritical_fold_matches_shooting() {
    let basis = shellflutter::nonlinear::BasisSpec {
        axial_modes: 6,
        companion: false,
        double_modes: Some(2),
        axisymmetric_modes: Some(10),
        ..Default::default()
    };
    let m = shellflutter::samples::seed_donnell_system(26, 0.5, 40, basis, 0.0, Some(100)).unwrap();
    let c100 = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
    let c200 = QuasiStaticAxisymmetric::new(&m, 200).unwrap();
    let (pc, w) = hopf_point(&c100, 4.0, 1e-10).unwrap();
    fold_matches_shooting([&c100, &c200], pc, w, 30, 0.05);
}

#[test]
#[ignore]
fn shipped_basis_n26_pm05_matches_shooting() {
    shipped(26, 0.5);
}

#[test]
#[ignore]
fn shipped_basis_n24_pm0_matches_shooting() {
    shipped(24, 0.0);
}

/// The shipped basis' fold (n = 26, pm = 0.5) by both solvers: ignored, the
/// shooting's refinement at two steps is long (hours on a loaded machine).
#[test]
#[ignore]
fn shipped_basis_n26_pm05_fold_matches_shooting() {
    let m = shellflutter::samples::seed_continuation_basis(26, 0.5, 20).unwrap();
    let c100 = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
    let c200 = QuasiStaticAxisymmetric::new(&m, 200).unwrap();
    let (pc, w) = hopf_point(&c100, 4.0, 1e-10).unwrap();
    fold_matches_shooting([&c100, &c200], pc, w, 26, 0.1);
}

/// The convergence in H (a table for the docs): the shipped basis at n = 26,
/// pm = 0.5, the orbits of q_lead(0)/h = 0.05 (near the Hopf point) and 2.0
/// (on the stable branch past the fold) solved at fixed H = 1..14, against
/// H = 20: the changes of p∞, frequency and amplitude, and the top share.
/// `cargo test --release --test nonlinear_hb_shell -- --ignored --nocapture convergence_in_h`
#[test]
#[ignore]
fn convergence_in_h_table() {
    use shellflutter::nonlinear::orbits::harmonic_balance::HarmonicBalanceOptions;
    let m = shellflutter::samples::seed_continuation_basis(26, 0.5, 20).unwrap();
    let c = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
    let (pc, w) = hopf_point(&c, 4.0, 1e-10).unwrap();
    let b = branch(&c, pc, w, 26, 0.1, ContinuationOptions::default().solver);
    let lead = c.lead();
    for a in [0.05, 2.0] {
        let near = b
            .iter()
            .min_by(|x, y| {
                (x.y0[lead] / m.h - a)
                    .abs()
                    .total_cmp(&(y.y0[lead] / m.h - a).abs())
            })
            .unwrap();
        let at = |nh: usize| {
            let o = HarmonicBalanceOptions {
                first_harmonics: nh,
                max_harmonics: nh,
                share_tol: 1.0,
                ..Default::default()
            };
            let opts = ContinuationOptions {
                solver: PeriodicSolver::HarmonicBalance(o),
                ..Default::default()
            };
            let mut g = near.clone();
            g.series = g.series.map(|s| s.resized(nh));
            continuation::orbit_with_amplitude_near(&c, &g, a, pc, w, &opts).unwrap()
        };
        let r = at(20);
        println!(
            "\nq_lead(0)/h = {a}: H = 20: p/p_c = {:.10}, {:.8} Hz, A/h = {:.8}, floquet_max {:.6}",
            r.p_inf / pc,
            r.freq_hz(),
            r.amplitude,
            r.floquet_max
        );
        println!("| H | top share | Δp∞/p∞ | Δf/f | ΔA/A |");
        println!("|---|---|---|---|---|");
        for nh in 1..=14 {
            let o = at(nh);
            println!(
                "| {nh} | {:.1e} | {:+.1e} | {:+.1e} | {:+.1e} |",
                o.series.as_ref().unwrap().top_share(),
                o.p_inf / r.p_inf - 1.0,
                o.freq_hz() / r.freq_hz() - 1.0,
                o.amplitude / r.amplitude - 1.0
            );
        }
    }
}
