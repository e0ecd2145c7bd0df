//! Linear flutter of the seed's shell (simply supported, Mach 3, a∞ = 8400 in/s,
//! classical piston theory) against the independent Galerkin solution
//! (`src/reference/galerkin_flutter.rs`: trigonometric axial modes, Sanders
//! strains, the same piston theory, the same in-vacuo modal truncation).
//!
//! Tolerance 0.5 % on p∞_crit, once both are converged: 80 elements
//! and 20 in-vacuo modes for the FE, 40 axial modes (120 trigonometric functions)
//! reduced to the same 20 in-vacuo modes for Galerkin. The flutter frequency
//! agrees to 0.1 %.

use shellflutter::aero::Flow;
use shellflutter::reference::galerkin_flutter::{GalerkinFlow, galerkin_flutter_modal};
use shellflutter::reference::ss_closed_form::RefShell;
use shellflutter::samples::{seed_flow, seed_flutter};
use shellflutter::shell::{EndCondition, Ends};
use shellflutter::solve::flutter::AeroelasticSystem;

fn fe_onset(
    ends: Ends,
    elements: usize,
    modes: usize,
    n: usize,
    pm: f64,
) -> (AeroelasticSystem, f64, f64) {
    fe_onset_with(ends, elements, modes, n, pm, seed_flow())
}

fn fe_onset_with(
    ends: Ends,
    elements: usize,
    modes: usize,
    n: usize,
    pm: f64,
    flow: Flow,
) -> (AeroelasticSystem, f64, f64) {
    let (aero, r) = seed_flutter(ends, elements, modes, n, pm, flow).unwrap();
    (aero, r.p_inf_crit.unwrap(), r.flutter_freq_hz.unwrap())
}

#[test]
fn simply_supported_onset_matches_galerkin() {
    let flow = GalerkinFlow {
        mach: 3.0,
        a_inf: 8400.0,
        gamma: 1.4,
        modified: false,
    };
    let mut worst: f64 = 0.0;
    println!(
        "{:>3} {:>4} {:>11} {:>9} {:>11} {:>9} {:>9}",
        "n", "pm", "p FE", "f FE", "p Gal", "f Gal", "rel"
    );
    for pm in [0.0, 0.5] {
        for n in 15..=30 {
            let (_, p, f) = fe_onset(Ends::both(EndCondition::SimplySupported), 80, 10, n, pm);
            let (pg, fg) = galerkin_flutter_modal(
                &RefShell::OLSON_FUNG,
                n as u32,
                pm,
                0.0,
                &flow,
                40,
                10,
                20.0,
            )
            .unwrap();
            let rel = (p - pg) / pg;
            println!("{n:>3} {pm:>4} {p:>11.6} {f:>9.3} {pg:>11.6} {fg:>9.3} {rel:>9.2e}");
            assert!(rel.abs() < 5e-3, "n={n} pm={pm}: FE {p} vs Galerkin {pg}");
            assert!(
                ((f - fg) / fg).abs() < 1e-3,
                "n={n} pm={pm}: frequency FE {f} vs Galerkin {fg}"
            );
            worst = worst.max(rel.abs());
        }
    }
    println!("worst relative difference {worst:e}");
}

#[test]
fn modified_piston_theory_matches_galerkin() {
    let gflow = GalerkinFlow {
        mach: 3.0,
        a_inf: 8400.0,
        gamma: 1.4,
        modified: true,
    };
    let flow = Flow {
        model: shellflutter::aero::PistonModel::Modified,
        ..Flow::classical(3.0, 8400.0)
    };
    for (n, pm) in [(22usize, 0.5), (25, 0.0)] {
        let (_, p, f) = fe_onset_with(
            Ends::both(EndCondition::SimplySupported),
            80,
            10,
            n,
            pm,
            flow,
        );
        let (pg, fg) = galerkin_flutter_modal(
            &RefShell::OLSON_FUNG,
            n as u32,
            pm,
            0.0,
            &gflow,
            40,
            10,
            20.0,
        )
        .unwrap();
        println!(
            "modified n={n} pm={pm}: FE {p:.6} psi {f:.3} Hz, Galerkin {pg:.6} psi {fg:.3} Hz"
        );
        assert!(
            ((p - pg) / pg).abs() < 5e-3,
            "n={n} pm={pm}: FE {p} vs Galerkin {pg}"
        );
    }
}

#[test]
fn growth_rate_changes_sign_at_onset_and_is_damped_at_low_pressure() {
    for (ends, n) in [
        (Ends::both(EndCondition::SimplySupported), 23),
        (Ends::both(EndCondition::Clamped), 23),
        (Ends::new(EndCondition::Clamped, EndCondition::Free), 20),
    ] {
        let (aero, p, f) = fe_onset(ends, 40, 20, n, 0.0);
        assert!(p > 0.0 && f > 0.0);
        // Damped (aerodynamic damping only) just above p∞ = 0; the tolerance is the
        // eigenvalue round-off, 1e-11 ω_max.
        let noise = 1e-11 * aero.omega.last().unwrap();
        assert!(aero.growth_rate(1e-6).unwrap() <= noise, "{ends:?}");
        assert!(
            aero.growth_rate(p * (1.0 - 1e-4)).unwrap() <= noise,
            "{ends:?}: unstable below onset {p}"
        );
        assert!(
            aero.growth_rate(p * (1.0 + 1e-4)).unwrap() > noise,
            "{ends:?}: stable above onset {p}"
        );
        println!("{ends:?} n={n}: p_crit {p:.6} psi, {f:.3} Hz");
    }
}
