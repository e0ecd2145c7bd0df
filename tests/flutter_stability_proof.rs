//! The flutter scan's stability proof (`AeroelasticSystem::proved_stable`,
//! scaled Gershgorin discs in the basis of the uncoupled modes) and the
//! search that uses it (fewer state-space eigen solves a job).
//!
//! - Soundness: wherever an interval of p∞ is proved stable, the eigenvalues
//!   solved at its ends and at five interior points all have Re s < 0 (exact
//!   statement of the proof; the solver's round-off is ~1e-15 ω_max).
//! - The proof changes no step of the search: on every case the onset, its
//!   frequency, the participating modes and the note are bit for bit those of
//!   the search that solves every scan point, with fewer or as many solves.
//!
//! Cases: seed shell (h/R = 5e-4) and a thin one (h/R = 1e-4), ends SS–SS,
//! C–C, C–F and F–F (rigid modes), n from 1 to 60, pm 0 and 0.5, a px, modal
//! damping 0 and 0.5 %, bases of 10 and 20 modes.

use shellflutter::aero::Flow;
use shellflutter::samples::seed_shell;
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, Shell, StructuralSystem};
use shellflutter::solve::flutter::{AeroelasticSystem, FlutterOptions};

use EndCondition::{Clamped as C, Free as F, SimplySupported as S};

struct Case {
    shell: Shell,
    ends: Ends,
    n: usize,
    prestress: Prestress,
    zeta: f64,
    modes: usize,
}

fn system(c: &Case) -> Option<AeroelasticSystem> {
    let mesh = Mesh::uniform(c.shell.length, 20).unwrap();
    let sys = StructuralSystem::new(&c.shell, c.ends, &mesh, c.n).unwrap();
    // A buckled case is refused before any flutter search: nothing to prove.
    let aero =
        AeroelasticSystem::new(&sys, c.prestress, &Flow::classical(3.0, 8400.0), c.modes).ok()?;
    Some(aero.with_damping(|_| c.zeta))
}

fn cases() -> Vec<Case> {
    let thin = Shell {
        h: 0.2 * seed_shell().h,
        ..seed_shell()
    };
    let mut out = Vec::new();
    for (shell, ends) in [
        (seed_shell(), Ends::both(S)),
        (seed_shell(), Ends::both(C)),
        (seed_shell(), Ends::new(C, F)),
        (seed_shell(), Ends::both(F)),
        (thin, Ends::both(S)),
    ] {
        for n in [1, 6, 14, 23, 40, 60] {
            for (pm, px, zeta, modes) in [
                (0.5, 0.0, 0.0, 10),
                (0.0, 0.0, 0.005, 20),
                (0.5, -2.0, 0.0, 20),
            ] {
                out.push(Case {
                    shell,
                    ends,
                    n,
                    prestress: Prestress::new(pm, px),
                    zeta,
                    modes,
                });
            }
        }
    }
    out
}

/// The scan's grid of the default options (`critical_p_inf`).
fn grid(opts: &FlutterOptions) -> Vec<f64> {
    let lo = 1e-4 * opts.p_inf_max;
    let ratio = (opts.p_inf_max / lo).powf(1.0 / (opts.scan_points - 1) as f64);
    (0..opts.scan_points)
        .map(|k| lo * ratio.powi(k as i32))
        .collect()
}

#[test]
fn proved_intervals_have_no_unstable_eigenvalue() {
    let opts = FlutterOptions::default();
    let grid = grid(&opts);
    let (mut proved, mut tried) = (0, 0);
    for c in cases() {
        let Some(aero) = system(&c) else { continue };
        for k in 0..grid.len() {
            let (a, b) = (if k == 0 { grid[0] } else { grid[k - 1] }, grid[k]);
            tried += 1;
            if !aero.proved_stable(a, b) {
                continue;
            }
            proved += 1;
            for t in [0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0] {
                let p = a + t * (b - a);
                let g = aero.growth_rate(p).unwrap();
                assert!(
                    g < 0.0,
                    "n = {} modes {} ζ {}: [{a}, {b}] proved stable, Re s = {g:e} at {p}",
                    c.n,
                    c.modes,
                    c.zeta
                );
            }
        }
    }
    // The proof must carry weight: a good share of the scan intervals.
    println!("proved {proved} of {tried} scan intervals");
    assert!(proved * 5 > tried, "proved only {proved} of {tried}");
}

#[test]
fn the_proof_changes_no_step_of_the_search() {
    let opts = FlutterOptions::default();
    let (mut fewer, mut all, mut onsets, mut searched) = (0, 0, 0, 0);
    for c in cases() {
        let Some(aero) = system(&c) else { continue };
        searched += 1;
        let opts = FlutterOptions {
            modes: c.modes,
            ..opts
        };
        let with = aero.critical_p_inf(&opts).unwrap();
        let without = aero.critical_p_inf_solving_every_point(&opts).unwrap();
        let what = format!("n = {} modes {} ζ {} {:?}", c.n, c.modes, c.zeta, c.ends);
        assert_eq!(
            with.p_inf_crit.map(f64::to_bits),
            without.p_inf_crit.map(f64::to_bits),
            "{what}"
        );
        assert_eq!(
            with.flutter_freq_hz.map(f64::to_bits),
            without.flutter_freq_hz.map(f64::to_bits),
            "{what}"
        );
        assert_eq!(
            with.participating_modes, without.participating_modes,
            "{what}"
        );
        assert_eq!(with.note, without.note, "{what}");
        assert!(with.eigen_solves <= without.eigen_solves, "{what}");
        fewer += with.eigen_solves;
        all += without.eigen_solves;
        onsets += usize::from(with.p_inf_crit.is_some());
    }
    println!(
        "{searched} searches ({onsets} onsets): {fewer} eigen solves with the proof, {all} without"
    );
    assert!(
        onsets > 10,
        "too few cases flutter to test the search: {onsets}"
    );
    assert!(fewer < all, "the proof saved no solve");
}
