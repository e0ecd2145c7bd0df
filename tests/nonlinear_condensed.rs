//! The axisymmetric family condensed quasi-statically for periodic orbits
//! (`nonlinear::model::condensed`; converge the limit cycles in the
//! axisymmetric modes). Case: the seed shell, simply supported, 20 elements,
//! n = 23, pm = 0.5, Mach 3, 4 axial modes of cos nθ and of cos 2nθ plus
//! axisymmetric modes, Donnell structure, ζ = 0.002.
//!
//! - Hopf point: the families decouple in the linear part, so condensing
//!   n = 0 leaves the linearisation of the others, and the Hopf point, as
//!   they were (tolerance 1e-9 relative, ten times the bisection's 1e-10;
//!   measured equal to the printed digits since the linearisation is exact
//!   and balanced).
//! - Against the dynamic model with 3 axisymmetric modes (which do not
//!   flutter on their own): the first two orbits of the branch, at p_c(1 +
//!   1e-3) and p_c(1 + 2e-3), within 21 % in A/h — the dynamic amplification
//!   of the axisymmetric response at twice the flutter frequency,
//!   1/(1 − (2 · 574.6/2757)²) − 1, that the condensation neglects (measured
//!   1.4 %).
//! - The reduced Jacobian (implicit function theorem, with the chord Newton
//!   and the predicted start of the solve) against central differences of
//!   the reduced field at an orbit-sized state: within 1e-9 of the largest
//!   entry (differences of 1e-6 relative: rounding ~1e-10, the Newton
//!   tolerance 1e-13 of the ring stiffness; measured 2.4e-12); the combined
//!   call equals the separate ones.
//! - The reduced ∂f/∂p (explicit piston term carried through the condensed
//!   coordinates' sensitivity) against central differences in p∞ (step 1e-5
//!   relative: truncation ~1e-10, rounding ~1e-10 of the field) within 1e-7
//!   of its largest entry, and the uncondensed system's exact ∂f/∂p
//!   likewise; the harmonic balance's Newton converges on either.
//! - A stable condensed orbit against the settled RK4 run of the same
//!   condensed field (`lco::settle`, from the orbit's state with the lead
//!   2 % off, envelope settled to 1e-6): amplitude (the run's last extremum
//!   against the same side of the orbit) and frequency within 1e-3.
//! - The shipped study's basis (ignored, 30 minutes): the fold of n = 26,
//!   pm = 0.5 with 16, 20 and 24 condensed modes; 20 within 3e-3 p_c of 24
//!   (the whole Ritz space).
//! - Convergence (ignored, 3 minutes): with 10, 12 and 16 condensed modes the
//!   Hopf point is subcritical and the p/p_c of the orbit of A/h = 0.05
//!   converges (measured 0.99801, 0.99686, 0.99646; 12 against 16 within
//!   1e-3), where 2–8 modes gave supercritical branches of scattered
//!   amplitudes.

use shellflutter::nonlinear::NonlinearModalSystem;
use shellflutter::nonlinear::model::condensed::QuasiStaticAxisymmetric;
use shellflutter::nonlinear::orbits::continuation::{
    ContinuationOptions, continue_branch, hopf_point,
};
use shellflutter::nonlinear::orbits::periodic::PeriodicSystem;

fn modal(axi: usize) -> NonlinearModalSystem {
    shellflutter::samples::seed_donnell_basis(23, 0.5, 20, 4, axi, 0.002, None).unwrap()
}

fn two_orbits() -> ContinuationOptions {
    ContinuationOptions {
        orbits: 2,
        ..Default::default()
    }
}

#[test]
fn condensed_axisymmetric_family_keeps_the_hopf_point_and_the_small_orbits() {
    let m = modal(3);
    let c = QuasiStaticAxisymmetric::new(&m, 150).unwrap();
    assert_eq!(c.slaved().len(), 3);
    let (pd, wd) = m.hopf_point(4.0, 1e-10).unwrap();
    let (pc, wc) = hopf_point(&c, 4.0, 1e-10).unwrap();
    println!("Hopf: dynamic {pd:.9} psi at {wd:.6} rad/s, condensed {pc:.9} at {wc:.6}");
    assert!((pc / pd - 1.0).abs() < 1e-9 && (wc / wd - 1.0).abs() < 1e-9);
    let dynamic = m.continue_branch(pd, wd, &two_orbits()).unwrap();
    let condensed = continue_branch(&c, pc, wc, &two_orbits()).unwrap();
    let bound = 1.0 / (1.0 - (2.0f64 * 574.6 / 2757.2).powi(2)) - 1.0;
    for (d, q) in dynamic.iter().zip(&condensed) {
        let diff = (q.amplitude / d.amplitude - 1.0).abs();
        println!(
            "p/p_c {:.4}: A/h dynamic {:.5e}, condensed {:.5e} ({diff:.2e}; bound {bound:.3})",
            d.p_inf / pd,
            d.amplitude,
            q.amplitude
        );
        // The same fixed p of the start, p_c(1 + 1e-3) of each (Hopf points within 1e-9).
        assert!(
            (q.p_inf / d.p_inf - 1.0).abs() < 1e-7,
            "{} vs {}",
            q.p_inf,
            d.p_inf
        );
        assert!(diff < bound, "{diff}");
    }
}

#[test]
fn reduced_jacobian_matches_central_differences() {
    let m = modal(4);
    let c = QuasiStaticAxisymmetric::new(&m, 150).unwrap();
    let nf = c.coordinates();
    let h = m.h;
    let p = 1.2;
    // An orbit-sized state: the lead at 0.3 h, the others smaller, with velocities.
    let omega = m.basis[m.lead].omega2.sqrt();
    let y: Vec<f64> = (0..2 * nf)
        .map(|k| {
            let a = if k == c.lead() {
                0.3
            } else {
                0.02 * ((k as f64 * 1.7).sin())
            };
            if k < nf { a * h } else { a * h * omega * 0.5 }
        })
        .collect();
    let mut f0 = vec![0.0; 2 * nf];
    let j = c.vector_field_and_jacobian(p, &y, &mut f0);
    let mut f1 = vec![0.0; 2 * nf];
    c.vector_field(p, &y, &mut f1);
    let j1 = c.vector_field_jacobian(p, &y);
    let scale = j.norm_max();
    let mut worst = 0.0f64;
    for k in 0..2 * nf {
        let eps = 1e-6 * if k < nf { h } else { h * omega };
        let (mut yp, mut ym) = (y.clone(), y.clone());
        yp[k] += eps;
        ym[k] -= eps;
        let (mut fp, mut fm) = (vec![0.0; 2 * nf], vec![0.0; 2 * nf]);
        c.vector_field(p, &yp, &mut fp);
        c.vector_field(p, &ym, &mut fm);
        for r in 0..2 * nf {
            let d = (fp[r] - fm[r]) / (2.0 * eps);
            worst = worst.max((d - j[(r, k)]).abs() / scale);
        }
    }
    println!("reduced Jacobian vs central differences: {worst:.2e} of its largest entry");
    assert!(worst < 1e-9, "{worst}");
    let fscale = f0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for (a, b) in f0.iter().zip(&f1) {
        assert!((a - b).abs() <= 1e-12 * fscale, "{a} vs {b}");
    }
    assert!((&j - &j1).norm_max() <= 1e-12 * scale);
}

#[test]
fn parameter_derivative_matches_central_differences() {
    let m = modal(4);
    let c = QuasiStaticAxisymmetric::new(&m, 150).unwrap();
    let h = m.h;
    let omega = m.basis[m.lead].omega2.sqrt();
    let state = |nf: usize, lead: usize| -> Vec<f64> {
        (0..2 * nf)
            .map(|k| {
                let a = if k % nf == lead {
                    0.3
                } else {
                    0.02 * ((k as f64 * 1.7).sin())
                };
                if k < nf { a * h } else { a * h * omega * 0.5 }
            })
            .collect()
    };
    fn check(s: &dyn PeriodicSystem, y: &[f64], p: f64, what: &str) {
        let n2 = y.len();
        let mut f = vec![0.0; n2];
        let mut exact = vec![0.0; n2];
        s.linearization(p, y, &mut f, Some(&mut exact));
        let dp = 1e-5 * p;
        let (mut fp, mut fm) = (vec![0.0; n2], vec![0.0; n2]);
        s.vector_field(p + dp, y, &mut fp);
        s.vector_field(p - dp, y, &mut fm);
        let scale = exact.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let worst = (0..n2)
            .map(|r| ((fp[r] - fm[r]) / (2.0 * dp) - exact[r]).abs() / scale)
            .fold(0.0f64, f64::max);
        println!("{what}: df/dp vs central differences {worst:.2e} of its largest entry");
        assert!(scale > 0.0 && worst < 1e-7, "{what}: {worst}");
    }
    check(&c, &state(c.coordinates(), c.lead()), 1.2, "condensed");
    check(&m, &state(m.basis_size(), m.lead), 1.2, "dynamic");
}

#[test]
fn stable_condensed_orbit_matches_the_settled_run() {
    use shellflutter::nonlinear::time::lco::settle;
    use shellflutter::nonlinear::{LcoOptions, LcoStatus};
    let m = modal(3);
    let c = QuasiStaticAxisymmetric::new(&m, 150).unwrap();
    let (pc, w) = hopf_point(&c, 4.0, 1e-10).unwrap();
    let branch = continue_branch(
        &c,
        pc,
        w,
        &ContinuationOptions {
            orbits: 5,
            ..Default::default()
        },
    )
    .unwrap();
    // The most stable orbit (this branch loses stability near 1.14 p_c,
    // floquet_max 1.006: a secondary bifurcation of the 3-mode basis).
    let orbit = branch
        .iter()
        .filter(|o| o.stable)
        .min_by(|a, b| a.floquet_max.total_cmp(&b.floquet_max))
        .expect("the first orbits of the supercritical 3-mode branch are stable");
    let mut y = orbit.y0.clone();
    y[c.lead()] *= 1.02;
    let run = settle(
        &c,
        orbit.p_inf,
        y,
        orbit.period,
        &LcoOptions {
            disturbance_over_h: orbit.amplitude,
            settle_tol: 1e-6,
            max_periods: 8000,
            ..Default::default()
        },
    );
    let side = [orbit.q_max, -orbit.q_min]
        .into_iter()
        .map(|a| (a / run.amplitude - 1.0).abs())
        .fold(f64::INFINITY, f64::min);
    let df = (orbit.freq_hz() / run.freq_hz - 1.0).abs();
    println!(
        "p/p_c {:.4}: orbit A/h in [{:.6}, {:.6}], {:.5} Hz, floquet_max {:.5}; settled ({:?}, {:.0} periods) A/h {:.6}, {:.5} Hz: {side:.2e}, {df:.2e}",
        orbit.p_inf / pc,
        orbit.q_min,
        orbit.q_max,
        orbit.freq_hz(),
        orbit.floquet_max,
        run.status,
        run.periods,
        run.amplitude,
        run.freq_hz
    );
    assert_eq!(run.status, LcoStatus::Settled);
    assert!(side < 1e-3, "{side}");
    assert!(df < 1e-3, "{df}");
}

/// `cargo test --release --test nonlinear_condensed -- --ignored --nocapture`
#[test]
#[ignore]
fn condensed_axisymmetric_family_converges_to_a_subcritical_hopf_point() {
    let mut ratios = Vec::new();
    for axi in [10usize, 12, 16] {
        let m = modal(axi);
        let c = QuasiStaticAxisymmetric::new(&m, 150).unwrap();
        let (pc, w) = hopf_point(&c, 4.0, 1e-10).unwrap();
        let b = continue_branch(&c, pc, w, &two_orbits()).unwrap();
        let r = b[0].p_inf / pc;
        println!(
            "{axi} condensed modes: Hopf {pc:.6} psi; orbit of A/h {:.3}: p/p_c = {r:.6}, stable {}",
            b[0].amplitude, b[0].stable
        );
        assert!(
            r < 1.0 && !b[0].stable,
            "subcritical: small unstable orbits below p_c"
        );
        ratios.push(r);
    }
    assert!((ratios[1] - ratios[2]).abs() < 1e-3, "{ratios:?}");
}

/// The shipped continuation study's basis (`samples::seed_continuation_basis`:
/// 160 elements, 12 + 2 modes of cos nθ and cos 2nθ) at n = 26, pm = 0.5, with
/// 16, 20 and 24 condensed axisymmetric modes (24: the whole Ritz space of
/// degree 24): 24 orbits from the Hopf point, the fold refined by
/// `fold_point`. About 30 minutes on one core:
/// `cargo test --release --test nonlinear_condensed -- --ignored --nocapture shipped_basis`
#[test]
#[ignore]
fn shipped_basis_fold_in_the_axisymmetric_modes() {
    use shellflutter::nonlinear::orbits::continuation::fold_point;
    let opts = ContinuationOptions {
        orbits: 24,
        ..Default::default()
    };
    let mut folds = Vec::new();
    for axi in [16usize, 20, 24] {
        let t = std::time::Instant::now();
        let m = shellflutter::samples::seed_continuation_basis(26, 0.5, axi).unwrap();
        let c = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
        let (pc, w) = hopf_point(&c, 4.0, 1e-10).unwrap();
        let b = continue_branch(&c, pc, w, &opts).unwrap();
        assert!(b[0].p_inf < pc && !b[0].stable, "subcritical");
        let k = (1..b.len() - 1)
            .find(|&k| b[k].p_inf < b[k - 1].p_inf && b[k].p_inf <= b[k + 1].p_inf)
            .expect("the branch turns at a fold within 24 orbits");
        let f = fold_point(&c, &b, k, pc, w, &opts).unwrap();
        let after = b.last().unwrap();
        println!(
            "{axi} condensed modes: Hopf {pc:.6} psi, fold p/p_c {:.5} ({:.5} psi) at A/h {:.4}, |mu| {:.6}; \
             last orbit p/p_c {:.4}, A/h {:.3}, stable {} ({:.0} s)",
            f.p_inf / pc,
            f.p_inf,
            f.amplitude,
            f.floquet_max,
            after.p_inf / pc,
            after.amplitude,
            after.stable,
            t.elapsed().as_secs_f64()
        );
        assert!(
            !b[k - 1].stable && after.stable,
            "unstable below the fold, stable past it"
        );
        folds.push(f.p_inf / pc);
    }
    println!("fold p/p_c: {folds:?}");
    // The shipped study's 20 modes against the whole Ritz space (24): within
    // 3e-3 of p_c (the branches' lowest orbits, 0.8716 and 0.8703, differ by
    // 1.3e-3); the fold falls as modes are added (16: 0.8823). Those numbers
    // were measured at the fixed in-plane degree 16; the default now sizes
    // it to the basis (28, 32, 36 here), which lowers every fold (n = 26,
    // pm = 0.5, 20 modes: 0.8742 -> 0.8707 in the study).
    assert!(folds[0] > folds[1] && folds[1] > folds[2], "{folds:?}");
    assert!(folds[1] - folds[2] < 3e-3, "{folds:?}");
}

/// The axisymmetric Ritz space follows the count: a degree-d space holds
/// d + 1 modes, and more than `RITZ_DEGREE + 1` raise the degree. Nested
/// spaces (Rayleigh–Ritz with the in-plane field minimised in each): every
/// ω² of the larger is at most that of the smaller (to 1e-10 relative,
/// round-off of the generalised eigen solve). Measured (seed shell, 40
/// elements, pm = 0.5): degree 31 leaves the lowest 11 of degree 24 within
/// 1e-6 and lowers the 15th by 1.1e-3 and the top ones by up to 94 %: the
/// top of a polynomial space is not converged.
#[test]
fn axisymmetric_ritz_space_follows_the_count() {
    use shellflutter::nonlinear::AxialRule;
    use shellflutter::nonlinear::model::basis::{RITZ_DEGREE, ritz_axisymmetric_modes};
    use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};
    let shell = shellflutter::samples::seed_shell();
    let mesh = Mesh::uniform(shell.length, 40).unwrap();
    let sys =
        StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, 0).unwrap();
    let rule = AxialRule::new(&sys, 16);
    let p = Prestress::new(0.5, 0.0);
    let small = ritz_axisymmetric_modes(&sys, p, &rule, RITZ_DEGREE, RITZ_DEGREE + 1).unwrap();
    let large = ritz_axisymmetric_modes(&sys, p, &rule, 31, 32).unwrap();
    assert_eq!((small.len(), large.len()), (RITZ_DEGREE + 1, 32));
    let drop: Vec<f64> = small
        .iter()
        .zip(&large)
        .map(|(a, b)| {
            assert!(
                b.omega2 <= a.omega2 * (1.0 + 1e-10),
                "{} > {}",
                b.omega2,
                a.omega2
            );
            1.0 - b.omega2 / a.omega2
        })
        .collect();
    let converged = drop.iter().position(|&d| d >= 1e-6).unwrap_or(drop.len());
    let worst = drop.iter().copied().fold(0.0, f64::max);
    let shown: Vec<String> = drop.iter().map(|d| format!("{d:.1e}")).collect();
    println!("relative decrease of ω² by mode: {}", shown.join(" "));
    println!(
        "degree 31 against {RITZ_DEGREE}: the lowest {converged} ω² within 1e-6; largest decrease over the first {} {worst:.2e}",
        small.len()
    );
    // Through the basis: 32 axisymmetric modes were an error before.
    let m = shellflutter::samples::seed_donnell_basis(23, 0.5, 20, 1, 32, 0.0, None).unwrap();
    assert_eq!(m.basis.iter().filter(|b| b.n == 0).count(), 32);
}
