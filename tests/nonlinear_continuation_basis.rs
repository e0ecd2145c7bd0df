//! Convergence of the modal basis of `studies/olson-fung-lco-continuation.toml`:
//! the Hopf point of the nonlinear modal system (its linear onset,
//! `hopf_point`) against the converged linear flutter onset of the flutter
//! study (`results/reference/olson-fung-flutter.md`: 20 in-vacuo modes of n,
//! checked against 30 to < 1e-4; 160 elements, mesh error < 4e-5).
//!
//! The linear part of the modal system decouples by circumferential family, so
//! its Hopf point is the lowest of the onsets of the cos nθ family (which
//! converges to the flutter study's onset as its axial modes grow), of the
//! cos 2nθ family and of the axisymmetric one (which, with too many modes,
//! flutter on their own). The Hopf points are computed with the linear
//! structure and the Ritz axisymmetric modes that `structure = "donnell"`
//! selects: the same linearisation (measured: 1.223724 psi both ways, n = 26,
//! pm = 0.5), without building the Donnell tensors.
//!
//! Sources and tolerances:
//! - The study's basis (160 elements, 12 axial modes of cos nθ, 2 of cos 2nθ,
//!   3 axisymmetric, ζ = 0): Hopf point within 1e-3 relative of the flutter
//!   study's onset at each of its four (n, pm) (measured 2.0e-4 to 8.7e-4;
//!   the flutter study's table: 0.596752, 1.25514, 0.624016, 1.22267 psi), at
//!   the frequency of n (within 1e-3 of the flutter frequency).
//! - The ignored `basis_convergence_table` prints the table kept in the
//!   study's comments and docs/analyses.md (no assertion beyond the shipped basis).

use shellflutter::nonlinear::*;
use shellflutter::samples::{seed_flow, seed_shell};
use shellflutter::shell::*;
use shellflutter::solve::flutter::FlutterOptions;

/// Hopf point (psi) and its frequency (Hz) of the continuation basis.
fn hopf(
    n: usize,
    pm: f64,
    elements: usize,
    axial: usize,
    double: usize,
    axisymmetric: usize,
    zeta: f64,
) -> (f64, f64) {
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, elements).unwrap();
    let sys =
        StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, n).unwrap();
    let opts = NonlinearOptions {
        basis: BasisSpec {
            axial_modes: axial,
            companion: false,
            double: double > 0,
            double_modes: Some(double.max(1)),
            axisymmetric: axisymmetric > 0,
            axisymmetric_modes: Some(axisymmetric.max(1)),
            axisymmetric_ritz: true,
            double_companion: false,
        },
        damping_ratio: zeta,
        ..Default::default()
    };
    let m = NonlinearModalSystem::new(
        &sys,
        Prestress::new(pm, 0.0),
        &seed_flow(),
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap();
    let (p, w) = m.hopf_point(4.0, 1e-8).unwrap();
    (p, w / (2.0 * std::f64::consts::PI))
}

/// The flutter study's converged onset: 20 modes of n, 160 elements.
fn converged_onset(n: usize, pm: f64, zeta: f64) -> f64 {
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, 160).unwrap();
    let sys =
        StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, n).unwrap();
    linear_onset_damped(
        &sys,
        Prestress::new(pm, 0.0),
        &seed_flow(),
        &FlutterOptions {
            modes: 20,
            p_inf_max: 4.0,
            ..Default::default()
        },
        zeta,
    )
    .unwrap()
}

const CASES: [(usize, f64, f64, f64); 4] = [
    // n, pm, flutter study's p_inf_crit, flutter_freq_hz
    (24, 0.0, 0.596752, 252.578),
    (24, 0.5, 1.25514, 584.597),
    (26, 0.0, 0.624016, 294.476),
    (26, 0.5, 1.22267, 642.361),
];

#[test]
fn study_basis_hopf_points_are_converged_onsets() {
    for (n, pm, table, freq) in CASES {
        let onset = converged_onset(n, pm, 0.0);
        assert!(
            (onset / table - 1.0).abs() < 1e-5,
            "{onset} vs table {table}"
        );
        let (p, f) = hopf(n, pm, 160, 12, 2, 3, 0.0);
        println!(
            "n = {n}, pm = {pm}: Hopf {p:.6} psi at {f:.3} Hz, converged onset {onset:.6} ({:+.2e})",
            p / onset - 1.0
        );
        assert!((p / onset - 1.0).abs() < 1e-3);
        assert!(
            (f / freq - 1.0).abs() < 1e-3,
            "{f} Hz: not the flutter of n"
        );
    }
}

/// The convergence table: Hopf point against axial modes of n, elements,
/// modes of cos 2nθ, axisymmetric modes and ζ (about 3 minutes on one core).
#[test]
#[ignore]
fn basis_convergence_table() {
    let row = |n: usize, pm: f64, el: usize, ax: usize, dm: usize, axi: usize, z: f64, r: f64| {
        let (p, f) = hopf(n, pm, el, ax, dm, axi, z);
        println!(
            "| {n} | {pm} | {el} | {ax} | {dm} | {axi} | {z} | {p:.6} | {f:.1} | {r:.6} | {:+.2e} |",
            p / r - 1.0
        );
    };
    println!(
        "| n | pm | elements | axial | cos 2nθ | axisym. | ζ | Hopf psi | Hz | converged | rel |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (n, pm, _, _) in CASES {
        let r = converged_onset(n, pm, 0.0);
        for el in [40, 80, 160] {
            for ax in [2, 4, 6, 8, 10, 12, 14] {
                row(n, pm, el, ax, 0, 0, 0.0, r);
            }
        }
    }
    for (n, pm) in [(24, 0.0), (26, 0.5)] {
        let r = converged_onset(n, pm, 0.0);
        for dm in [2, 4, 6, 8, 12] {
            row(n, pm, 160, 12, dm, 3, 0.0, r);
        }
        for z in [0.0, 0.001, 0.002, 0.005] {
            let r = converged_onset(n, pm, z);
            for axi in [3, 4, 5, 6, 8] {
                row(n, pm, 160, 12, 2, axi, z, r);
            }
        }
    }
}
