//! Limit cycles with the Donnell structure, by the existing time
//! simulation (`lco = true` semantics, `NonlinearModalSystem::limit_cycle`):
//! the seed's shell, SS, 40 elements, pm = 0.5 psi, n = 23, Mach 3, basis of
//! 2 axial modes of cos nθ and cos 2nθ and 3 axisymmetric (Ritz) modes.
//!
//! With the linear structure these runs diverge past 1000 h
//! (`results/reference/olson-fung-nonlinear-lco.md`); with Donnell's strains
//! they settle. Near a supercritical Hopf point the amplitude grows like
//! √(p − p_c) (normal form): the exponent from p/p_c = 1.1 and 1.2 must be
//! ½ within 0.05 (measured 0.500); amplitudes below h (A/h 0.28, 0.40).
//! Heavier: `cargo test --release --test nonlinear_structure_lco -- --ignored`
//! adds p/p_c = 1.05 (3900 periods to settle).

use shellflutter::nonlinear::*;

fn setup() -> (NonlinearModalSystem, f64) {
    shellflutter::samples::seed_donnell_lco(0.5).unwrap()
}

fn amplitude(m: &NonlinearModalSystem, p: f64) -> f64 {
    let c = m
        .limit_cycle(
            p,
            &LcoOptions {
                max_periods: 4000,
                ..Default::default()
            },
        )
        .unwrap();
    println!(
        "p = {p:.5}: {:?}, A/h = {:.5}, {:.3} Hz, {:.0} periods",
        c.status, c.amplitude, c.freq_hz, c.periods
    );
    assert_eq!(c.status, LcoStatus::Settled);
    assert!(c.amplitude < 1.0);
    c.amplitude
}

#[test]
fn donnell_structure_bounds_the_limit_cycle_and_the_hopf_is_supercritical() {
    let (m, pc) = setup();
    let (a1, a2) = (amplitude(&m, 1.1 * pc), amplitude(&m, 1.2 * pc));
    let exponent = (a2 / a1).ln() / 2.0f64.ln();
    println!("onset {pc:.5}: exponent of A against p − p_c: {exponent:.4}");
    assert!((exponent - 0.5).abs() < 0.05, "{exponent}");
}

#[test]
#[ignore]
fn closer_to_the_hopf_point() {
    let (m, pc) = setup();
    let a = [1.05, 1.1, 1.2].map(|f| amplitude(&m, f * pc));
    for (f, a) in [1.05, 1.1, 1.2].iter().zip(a) {
        println!(
            "p/p_c = {f}: A/h / √(p/p_c − 1) = {:.4}",
            a / (f - 1.0f64).sqrt()
        );
    }
}
