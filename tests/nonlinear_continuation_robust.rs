//! Continuation on bases where the start or the steps are hard (continuation failures
//! are a record's error with the reason, never a silent gap), found by the 8-branch study bench (`benches/study.rs`): the
//! seed shell, simply supported, 20 elements, Mach 3, pm = 0.5, the 12-mode
//! Donnell basis of the nonlinear benches (4 axial modes of cos nθ and of
//! cos 2nθ, 4 axisymmetric), default step.
//!
//! - n = 22: the basis' lowest Hopf point (1.1164 psi, 1308 Hz) is the cos 2nθ
//!   family's; its eigenvector has no lead component (the linear part
//!   decouples by family: share 2e-18), and scaling it to a lead amplitude
//!   overflowed the period map (NaN monodromy, "Floquet multipliers: no
//!   convergence"). Expected: an error that names the other coordinate.
//! - n = 26: a coalescence onset (the critical pair at 652.7 Hz, its partner
//!   at 639.9 Hz with Re s = −3.05: the second multiplier within 0.12 of 1);
//!   the amplitude-prescribed first orbit at the default 0.05 h does not
//!   converge, a quarter of it does. Expected: a supercritical branch.
//! - n = 25: the corrector failed after orbit 3 at the full arclength step;
//!   halving the step passes. Expected: the 6 orbits asked for.
//!
//! Tolerances: exact (the kind of outcome); on the supercritical branches
//! p∞ stays above the Hopf point and the first two amplitudes are in the
//! ratio √2 of the normal form within 5 %.

use shellflutter::aero::Flow;
use shellflutter::nonlinear::NonlinearModalSystem;
use shellflutter::nonlinear::orbits::continuation::ContinuationOptions;
use shellflutter::samples::{seed_donnell_basis, seed_shell};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};

fn system(n: usize) -> (NonlinearModalSystem, f64, f64) {
    let m = seed_donnell_basis(n, 0.5, 20, 4, 4, 0.0, None).unwrap();
    let (pc, w) = m.hopf_point(4.0, 1e-10).unwrap();
    (m, pc, w)
}

fn supercritical(n: usize, orbits: usize) {
    let (m, pc, w) = system(n);
    let branch = m
        .continue_branch(
            pc,
            w,
            &ContinuationOptions {
                orbits,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("n = {n}: {e}"));
    assert_eq!(branch.len(), orbits);
    for (k, o) in branch.iter().enumerate() {
        println!(
            "n = {n}, orbit {k}: p = {:.6} psi (p/p_c = {:.5}), A/h = {:.4e}, {:.2} Hz, stable {}",
            o.p_inf,
            o.p_inf / pc,
            o.amplitude,
            o.freq_hz(),
            o.stable
        );
        assert!(o.p_inf > pc, "n = {n}: orbit {k} below the Hopf point");
    }
    // Near a supercritical Hopf point A² grows like p − p_c: the first two
    // orbits (p/p_c − 1 = 1e-3 and 2e-3) have amplitudes in the ratio √2
    // (within 5 %). Further on the lead's share of the orbit may fall (n = 25:
    // A/h peaks at 0.0247 near 1.05 p_c while p∞ still rises).
    let ratio = branch[1].amplitude / branch[0].amplitude;
    assert!(
        (ratio / std::f64::consts::SQRT_2 - 1.0).abs() < 0.05,
        "n = {n}: amplitude ratio {ratio} of the first two orbits"
    );
}

#[test]
fn a_hopf_point_of_another_family_is_an_error_naming_it() {
    let (m, pc, w) = system(22);
    println!(
        "n = 22: Hopf {pc:.6} psi at {:.2} Hz",
        w / (2.0 * std::f64::consts::PI)
    );
    let err = m
        .continue_branch(pc, w, &ContinuationOptions::default())
        .unwrap_err()
        .to_string();
    println!("{err}");
    assert!(
        err.contains("is not the lead mode's") && err.contains("coordinate 10"),
        "{err}"
    );
}

#[test]
fn a_coalescence_onset_starts_at_a_smaller_first_amplitude() {
    supercritical(26, 4);
}

#[test]
fn a_failed_corrector_step_is_halved_and_retried() {
    supercritical(25, 6);
}

/// Limit cycles with and without modal damping ("show the
/// limit cycles with and without it"), n = 23, pm = 0.5: the 12-mode basis
/// (4 axisymmetric modes, whose breathing modes do not flutter) undamped and
/// at ζ = 0.002, and a 16-mode basis with 8 axisymmetric modes, whose own
/// flutter (Hopf at ~0.05 psi, 2757 Hz) is the basis' lowest without damping —
/// continuation refuses it as another family's — and is removed by ζ = 0.002.
/// Prints the first orbits of each branch (p/p_c, A/h, frequency). About a
/// minute: `cargo test --release --test nonlinear_continuation_robust -- --ignored --nocapture`
#[test]
#[ignore]
fn limit_cycles_with_and_without_damping() {
    let build =
        |axi: usize, zeta: f64| seed_donnell_basis(23, 0.5, 20, 4, axi, zeta, None).unwrap();
    let copts = ContinuationOptions {
        orbits: 5,
        ..Default::default()
    };
    let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
    let mut last = Vec::new();
    for (axi, zeta) in [(4usize, 0.0), (4, 0.002), (8, 0.0), (8, 0.002)] {
        let m = build(axi, zeta);
        let (pc, w) = m.hopf_point(4.0, 1e-10).unwrap();
        println!(
            "{} modes ({axi} axisymmetric), ζ = {zeta}: Hopf {pc:.6} psi at {:.2} Hz",
            m.basis_size(),
            hz(w)
        );
        match m.continue_branch(pc, w, &copts) {
            Ok(b) => {
                for o in &b {
                    println!(
                        "  p/p_c {:.5}  p {:.6} psi  A/h {:.4e}  {:.2} Hz  stable {}",
                        o.p_inf / pc,
                        o.p_inf,
                        o.amplitude,
                        o.freq_hz(),
                        o.stable
                    );
                }
                last.push((axi, zeta, Some(b.last().unwrap().amplitude), pc));
            }
            Err(e) => {
                println!("  {e}");
                assert!(
                    axi == 8 && zeta == 0.0,
                    "only the undamped 8-mode family fails: {e}"
                );
                assert!(e.to_string().contains("is not the lead mode's"), "{e}");
                last.push((axi, zeta, None, pc));
            }
        }
    }
    // Undamped 8 axisymmetric modes: their own flutter first, far below n's.
    assert!(last[2].2.is_none() && last[2].3 < 0.1 * last[0].3);
    // Damped, the 8-mode basis has the lead's branch again.
    assert!(last[3].2.is_some());
}

/// The limit cycles' convergence in the axisymmetric modes (their
/// difference shown and converged), with the modal damping that keeps
/// more than ~5 of them from fluttering on their own (ζ = 0.002): n = 23,
/// pm = 0.5, 20 and 100 elements, 4 axial modes of cos nθ and cos 2nθ, 2..8
/// axisymmetric modes. Prints A/h at p/p_c = 1.01, 1.02, 1.04 (A² linear in p
/// between the continued orbits). Measured (the table in docs/analyses.md): the mesh
/// moves A/h by ≤ 4 %, the axisymmetric count by 2× and not monotonically
/// (1.02 p_c: 0.033, 0.038, 0.030, 0.072, 0.056 for 2, 3, 4, 6, 8 modes on
/// 20 elements), i.e. **not converged**; with 10 modes the breathing family
/// flutters first even at ζ = 0.002 (0.934 psi, 2759 Hz). At ζ = 0.01 the
/// Hopf point is supercritical up to 8 modes and subcritical with 10 and 12.
/// About seven minutes:
/// `cargo test --release --test nonlinear_continuation_robust -- --ignored --nocapture axisymmetric`
#[test]
#[ignore]
fn limit_cycle_amplitudes_against_the_axisymmetric_modes() {
    println!(
        "| elements | ζ | axisymmetric modes | Hopf (psi) | Hopf type | lowest p/p_c | A/h at 1.01 p_c | 1.02 p_c | 1.04 p_c |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut rows: Vec<(usize, f64, usize)> = Vec::new();
    for (elements, zeta, counts) in [
        (20, 0.002, &[2usize, 3, 4, 6, 8][..]),
        (100, 0.002, &[2, 3, 4, 6, 8][..]),
        (20, 0.01, &[2, 3, 4, 6, 8, 10, 12][..]),
    ] {
        rows.extend(counts.iter().map(|&a| (elements, zeta, a)));
    }
    for (elements, zeta, axi) in rows {
        let m = seed_donnell_basis(23, 0.5, elements, 4, axi, zeta, None).unwrap();
        let (pc, w) = m.hopf_point(4.0, 1e-10).unwrap();
        let b = match m.continue_branch(
            pc,
            w,
            &ContinuationOptions {
                orbits: 6,
                ..Default::default()
            },
        ) {
            Ok(b) => b,
            Err(e) => {
                println!("| {elements} | {zeta} | {axi} | {pc:.6} | {e} | | | | |");
                continue;
            }
        };
        let at = |r: f64| {
            let p = r * pc;
            b.windows(2)
                .find(|w| w[0].p_inf <= p && p <= w[1].p_inf)
                .map(|w| {
                    let (a0, a1) = (w[0].amplitude.powi(2), w[1].amplitude.powi(2));
                    (a0 + (a1 - a0) * (p - w[0].p_inf) / (w[1].p_inf - w[0].p_inf)).sqrt()
                })
                .map_or("-".to_string(), |a| format!("{a:.4e}"))
        };
        println!(
            "| {elements} | {zeta} | {axi} | {pc:.6} | {} | {:.4} | {} | {} | {} |",
            if b[0].p_inf < pc {
                "subcritical"
            } else {
                "supercritical"
            },
            b.iter().map(|o| o.p_inf / pc).fold(f64::INFINITY, f64::min),
            at(1.01),
            at(1.02),
            at(1.04)
        );
    }
}

/// Why the axisymmetric family does not converge under flow: its own flutter.
/// The linear onset of the n = 0 family alone (seed shell, 160 elements,
/// pm = 0.5, Mach 3, the lowest k FE modes of n = 0) against k and ζ. Measured:
/// no flutter up to p∞ = 20 psi with ≤ 8 modes; from 10 modes the breathing
/// modes flutter, and the onset falls as modes are added (ζ = 0: 0.39, 0.15,
/// 0.19, 0.25, 0.29 psi at 10, 12, 16, 20, 24 modes; ζ = 0.01: 18.7, 7.39,
/// 4.56, 0.21, 2.00) — within reach of the onset of n (1.4–1.6 psi) whatever
/// the damping. `cargo test --release --test nonlinear_continuation_robust -- --ignored --nocapture breathing`
#[test]
#[ignore]
fn breathing_family_flutters_on_its_own_with_enough_modes() {
    use shellflutter::solve::flutter::FlutterOptions;
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, 160).unwrap();
    let sys =
        StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, 0).unwrap();
    let flow = Flow::classical(3.0, 8400.0);
    println!("| n = 0 modes | onset, ζ = 0 | ζ = 0.002 | ζ = 0.01 |");
    println!("|---|---|---|---|");
    let mut first_unstable = None;
    for k in [2usize, 3, 4, 6, 8, 10, 12, 16, 20, 24] {
        let mut row = format!("| {k} |");
        for z in [0.0, 0.002, 0.01] {
            let o = FlutterOptions {
                modes: k,
                p_inf_max: 20.0,
                ..Default::default()
            };
            match shellflutter::nonlinear::linear_onset_damped(
                &sys,
                Prestress::new(0.5, 0.0),
                &flow,
                &o,
                z,
            ) {
                Ok(p) => {
                    row += &format!(" {p:.4} |");
                    if z == 0.0 && first_unstable.is_none() {
                        first_unstable = Some(k);
                    }
                }
                Err(_) => row += " none ≤ 20 psi |",
            }
        }
        println!("{row}");
    }
    assert_eq!(
        first_unstable,
        Some(10),
        "the breathing family flutters from 10 modes"
    );
}
