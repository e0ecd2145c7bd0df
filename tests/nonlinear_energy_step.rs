//! Energy conservation of the nonlinear structure at the default RK4 step
//! ("Energy": flow off, no damping, the total energy — kinetic +
//! quadratic + cubic + quartic strain energy — constant to 1e-8 relative over
//! 100 periods at the default step). The default step depends on the start
//! (`nonlinear::default_steps_per_period`): 150 steps per shortest period from
//! the quasi-static start (the default of a nonlinear structure), 700 from the
//! lead-only one; both are checked at their own default.
//!
//! Case: the seed shell (`samples::seed_shell`), simply supported, 20 elements
//! (the energy balance does not depend on the mesh's accuracy, only on RK4; 20
//! keeps the test at a few seconds), n = 23, Donnell structure, basis: the
//! (1, 23) cos mode, its sin companion and 3 axisymmetric Ritz modes (m = 1,
//! 2, 3: the family that makes the mode soften). p∞ = 0, ζ = 0. Both starts
//! of a frequency run: lead-only (the ring-frequency modes oscillate freely
//! and carry a large share of the energy) and quasi-static (they start at rest
//! on the lead's static load), A/h = 0.5, 1, 2.
//!
//! Source of the expected value: the equations conserve
//! `E = Σ ½ m_j (q̇_j² + ω_j² q_j²) + U_NL(q)` exactly (no flow, no damping,
//! forces the gradient of one potential: `tests/nonlinear_structure.rs`), so
//! any change is RK4's error. Tolerance: the 1e-8 relative, as the
//! largest |E(t) − E(0)| / E(0) over every step of 100 lead periods. RK4's
//! energy error on an oscillator of frequency ω is `|R(iωdt)|² − 1 =
//! −(ωdt)⁶/72 + O((ωdt)⁸)` per step, i.e. `(2π)⁶/(72 N⁵)` per period at N
//! steps per period: the drift falls as N⁻⁵ (checked by the ignored table
//! `energy_drift_table`, which prints the drift against N).

use shellflutter::aero::Flow;
use shellflutter::nonlinear::orbits::rk4::Rk4;
use shellflutter::nonlinear::{
    BasisSpec, NonlinearModalSystem, NonlinearModel, NonlinearOptions, Start, StructureOptions,
    default_steps_per_period,
};
use shellflutter::samples::seed_shell;
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};
use std::f64::consts::PI;

fn system() -> StructuralSystem {
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, 20).unwrap();
    StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, 23).unwrap()
}

/// The (1, 23) Donnell basis with the axisymmetric family, from `start`
/// (`None`: the default start) at `steps` (`None`: the default step).
fn modal(
    sys: &StructuralSystem,
    start: Option<Start>,
    steps: Option<usize>,
) -> NonlinearModalSystem {
    let opts = NonlinearOptions {
        basis: BasisSpec {
            axial_modes: 1,
            companion: true,
            axisymmetric: true,
            double: false,
            axisymmetric_modes: Some(3),
            double_modes: None,
            axisymmetric_ritz: true,
            double_companion: false,
        },
        structure: StructureOptions::donnell(),
        steps_per_period: steps,
        start,
        ..Default::default()
    };
    NonlinearModalSystem::new(
        sys,
        Prestress::default(),
        &Flow::classical(3.0, 8400.0),
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap()
}

/// Largest relative energy change over 100 lead periods from `start` at A/h.
fn drift(m: &NonlinearModalSystem, start: Start, a_over_h: f64) -> f64 {
    let n = m.basis_size();
    let mut y = match start {
        Start::LeadOnly => {
            let mut y = vec![0.0; 2 * n];
            y[m.lead] = a_over_h * m.h;
            y
        }
        Start::QuasiStatic => m.quasi_static_state(0.0, a_over_h, true).unwrap(),
    };
    let period = 2.0 * PI / m.basis[m.lead].omega2.sqrt();
    let steps = (100.0 * period / m.dt).ceil() as usize;
    let e0 = m.energy(&y);
    let mut rk = Rk4::new(2 * n);
    let mut f = |y: &[f64], dy: &mut [f64]| m.coupled_rhs(0.0, true, y, dy);
    let mut worst = 0.0f64;
    for _ in 0..steps {
        rk.step(&mut f, &mut y, m.dt);
        worst = worst.max(((m.energy(&y) - e0) / e0).abs());
    }
    worst
}

fn omega_max(m: &NonlinearModalSystem) -> f64 {
    m.basis
        .iter()
        .map(|b| b.omega2.max(0.0).sqrt())
        .fold(0.0, f64::max)
}

#[test]
fn energy_is_conserved_to_1e8_over_100_periods_at_the_default_step() {
    use shellflutter::nonlinear::StructureModel::Donnell;
    let sys = system();
    assert_eq!(
        NonlinearOptions {
            structure: StructureOptions::donnell(),
            ..Default::default()
        }
        .start(),
        Start::QuasiStatic
    );
    let mut worst = 0.0f64;
    for start in [Start::QuasiStatic, Start::LeadOnly] {
        // The quasi-static start is the default (None); lead-only is asked for.
        let m = modal(&sys, (start == Start::LeadOnly).then_some(start), None);
        let spp = default_steps_per_period(Donnell, start);
        let w_lead = m.basis[m.lead].omega2.sqrt();
        assert!((m.dt * omega_max(&m) * spp as f64 / (2.0 * PI) - 1.0).abs() < 1e-12);
        println!(
            "{start:?}: default {spp} steps per shortest period (f_max = {:.1} Hz, f_lead = {:.1} Hz, dt = {:.3e} s)",
            omega_max(&m) / (2.0 * PI),
            w_lead / (2.0 * PI),
            m.dt
        );
        for a in [0.5, 1.0, 2.0] {
            let d = drift(&m, start, a);
            println!(
                "{start:?}, A/h = {a}: largest relative energy change over 100 periods {d:.3e}"
            );
            worst = worst.max(d);
        }
    }
    assert!(worst < 1e-8, "energy drift {worst:e} over 100 periods");
}

/// The measurement behind the default: drift against steps per shortest
/// period, both starts, A/h = 0.5, 1, 2 (about a minute).
/// `cargo test --release --test nonlinear_energy_step -- --ignored --nocapture`
#[test]
#[ignore]
fn energy_drift_table() {
    let sys = system();
    println!("| steps per shortest period | start | A/h = 0.5 | A/h = 1 | A/h = 2 |");
    println!("|---|---|---|---|---|");
    let mut rows = Vec::new();
    for spp in [100usize, 150, 200, 300, 400, 500, 600, 700, 800] {
        let m = modal(&sys, None, Some(spp));
        for start in [Start::LeadOnly, Start::QuasiStatic] {
            let d: Vec<f64> = [0.5, 1.0, 2.0]
                .iter()
                .map(|&a| drift(&m, start, a))
                .collect();
            println!(
                "| {spp} | {start:?} | {:.2e} | {:.2e} | {:.2e} |",
                d[0], d[1], d[2]
            );
            rows.push((spp, start, d));
        }
    }
    // RK4: the drift falls as N⁻⁵ (ratio 32 per doubling, lead-only start
    // where the drift is well above round-off).
    let at = |spp: usize| {
        rows.iter()
            .find(|r| r.0 == spp && r.1 == Start::LeadOnly)
            .map(|r| r.2[1])
            .unwrap()
    };
    let order = (at(100) / at(200)).log2();
    println!("measured order of the drift (A/h = 1, lead-only, 100 -> 200): {order:.2}");
    assert!((order - 5.0).abs() < 0.7, "drift order {order}");
}

/// Why the shipped continuation study keeps 100 steps per shortest period:
/// the orbits of a short branch (seed n = 23, pm = 0.5, 40 elements, 2 axial
/// modes of cos nθ and cos 2nθ, 3 axisymmetric: `samples::seed_donnell_lco`)
/// at 100 and at 700 steps (the lead-only default), 8 orbits from the Hopf point (p/p_c
/// up to 1.12). Bound 1e-5 relative in p∞, amplitude and frequency (measured:
/// 4.0e-7 in amplitude at the first, smallest orbit, 2e-10 in frequency; RK4's
/// phase error is (2π)⁵/(120 N⁴) per period of the fastest mode, 8e-7 at 100).
/// `cargo test --release --test nonlinear_energy_step -- --ignored --nocapture`
#[test]
#[ignore]
fn continued_orbits_at_100_and_700_steps() {
    use shellflutter::nonlinear::orbits::continuation::ContinuationOptions;
    let (m100, _) = shellflutter::samples::seed_donnell_lco(0.5).unwrap();
    let (m700, _) = shellflutter::samples::seed_donnell_lco_with_step(0.5, Some(700)).unwrap();
    assert!((m100.dt / m700.dt - 7.0).abs() < 1e-12);
    let copts = ContinuationOptions {
        orbits: 8,
        ..Default::default()
    };
    let branch = |m: &NonlinearModalSystem| {
        let (pc, w) = m.hopf_point(4.0, 1e-10).unwrap();
        m.continue_branch(pc, w, &copts).unwrap()
    };
    let (a, b) = (branch(&m100), branch(&m700));
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(&b) {
        let da = (x.amplitude / y.amplitude - 1.0).abs();
        let df = (x.freq_hz() / y.freq_hz() - 1.0).abs();
        let dp = (x.p_inf / y.p_inf - 1.0).abs();
        println!(
            "p = {:.6} / {:.6} psi: A/h {:.8} / {:.8} ({da:.1e}), {:.6} / {:.6} Hz ({df:.1e})",
            x.p_inf,
            y.p_inf,
            x.amplitude,
            y.amplitude,
            x.freq_hz(),
            y.freq_hz()
        );
        worst = worst.max(da).max(df).max(dp);
    }
    println!("largest relative difference, 100 against 700 steps: {worst:.2e}");
    assert!(worst < 1e-5, "{worst}");
}
