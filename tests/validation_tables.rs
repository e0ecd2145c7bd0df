//! Validation tables (heavy; `#[ignore]`d): the numbers quoted in the issue
//! notes and docs/validation.md, printed.
//!
//! `cargo test --release --test validation_tables -- --ignored --nocapture`
//! (or one of them by name, e.g. `... -- --ignored --nocapture flutter_table`).

use shellflutter::reference::galerkin_flutter::{GalerkinFlow, galerkin_flutter_modal};
use shellflutter::reference::ss_closed_form::RefShell;
use shellflutter::samples::{
    closed_form_lowest_hz, seed_flow, seed_flutter, seed_shell, thick_shell,
};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, Shell, StructuralSystem};

/// Mesh convergence of the hybrid element against the exact shear-diaphragm
/// frequencies: the largest relative error of the lowest and of the six lowest
/// frequencies over n = 1..40, pm = 0 and 0.5 psi.
#[test]
#[ignore]
fn convergence_table() {
    for shell in [seed_shell(), thick_shell()] {
        println!("h/R = {:e}", shell.h / shell.radius);
        println!(
            "{:>9} {:>12} {:>5} {:>14} {:>5}",
            "elements", "max err f1", "at n", "max err f1..6", "at n"
        );
        for elements in [10, 20, 40, 80, 160] {
            let mesh = Mesh::uniform(shell.length, elements).unwrap();
            let (mut worst1, mut worst6) = ((0.0f64, 0), (0.0f64, 0));
            for n in 1..=40 {
                let sys = StructuralSystem::new(
                    &shell,
                    Ends::both(EndCondition::SimplySupported),
                    &mesh,
                    n,
                )
                .unwrap();
                for pm in [0.0, 0.5] {
                    let p = Prestress::new(pm, 0.0);
                    let fe = sys.frequencies_hz(p).unwrap();
                    for (i, (a, b)) in fe
                        .iter()
                        .zip(&closed_form_lowest_hz(&shell, n, p, 6))
                        .enumerate()
                    {
                        let err = (a - b).abs() / b;
                        if i == 0 && err > worst1.0 {
                            worst1 = (err, n);
                        }
                        if err > worst6.0 {
                            worst6 = (err, n);
                        }
                    }
                }
            }
            println!(
                "{elements:>9} {:>12.3e} {:>5} {:>14.3e} {:>5}",
                worst1.0, worst1.1, worst6.0, worst6.1
            );
        }
    }
}

fn fe_onset(elements: usize, modes: usize, n: usize, pm: f64) -> (f64, f64, usize) {
    let ends = Ends::both(EndCondition::SimplySupported);
    let r = seed_flutter(ends, elements, modes, n, pm, seed_flow())
        .unwrap()
        .1;
    (
        r.p_inf_crit.unwrap_or(f64::NAN),
        r.flutter_freq_hz.unwrap_or(f64::NAN),
        r.eigen_solves,
    )
}

/// Flutter onset of the seed's shell by the FE (80 elements, 10 modes) and the
/// Galerkin reference (40 axial modes, 10 in-vacuo modes), n = 15..30.
#[test]
#[ignore]
fn flutter_table() {
    let gflow = GalerkinFlow {
        mach: 3.0,
        a_inf: 8400.0,
        gamma: 1.4,
        modified: false,
    };
    println!(
        "{:>3} {:>4} {:>11} {:>9} {:>11} {:>9} {:>9} {:>6}",
        "n", "pm", "p FE", "f FE", "p Gal", "f Gal", "rel", "solves"
    );
    for pm in [0.0, 0.5] {
        for n in 15..=30 {
            let (p, f, solves) = fe_onset(80, 10, n, pm);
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
                "{n:>3} {pm:>4} {p:>11.6} {f:>9.3} {pg:>11.6} {fg:>9.3} {:>9.2e} {solves:>6}",
                (p - pg) / pg
            );
        }
    }
}

/// Largest relative change of the onset over n = 15..30, pm = 0 and 0.5, when
/// the mesh or the modal basis is refined.
#[test]
#[ignore]
fn flutter_convergence() {
    let pairs = [
        ("elements 20 -> 40, 10 modes", (20, 10), (40, 10)),
        ("elements 40 -> 80, 10 modes", (40, 10), (80, 10)),
        ("elements 80 -> 160, 10 modes", (80, 10), (160, 10)),
        ("modes 10 -> 14, 80 elements", (80, 10), (80, 14)),
        ("modes 10 -> 20, 80 elements", (80, 10), (80, 20)),
        ("modes 20 -> 30, 80 elements", (80, 20), (80, 30)),
        ("modes 20 -> 40, 80 elements", (80, 20), (80, 40)),
    ];
    for (label, a, b) in pairs {
        let mut worst = (0.0f64, 0usize, 0.0f64);
        for pm in [0.0, 0.5] {
            for n in 15..=30 {
                let (pa, pb) = (fe_onset(a.0, a.1, n, pm).0, fe_onset(b.0, b.1, n, pm).0);
                let change = ((pb - pa) / pb).abs();
                if change > worst.0 {
                    worst = (change, n, pm);
                }
            }
        }
        println!(
            "{label:<30} worst change {:.2e} (n = {}, pm = {})",
            worst.0, worst.1, worst.2
        );
    }
}

/// Where the formulation holds: h/R 1e-4..1e-2, L/R 0.2..20, n 0..60, 20 and 80
/// clamped–clamped elements: lowest frequency and cond([A]), or the error.
#[test]
#[ignore]
fn numerics_map() {
    for &h_over_r in &[1e-4, 1e-3, 1e-2] {
        for &l_over_r in &[0.2, 2.0, 20.0] {
            for &elements in &[20usize, 80] {
                println!("h/R = {h_over_r:e}, L/R = {l_over_r}, {elements} elements");
                for n in [0usize, 1, 2, 10, 30, 60] {
                    let shell = Shell {
                        h: h_over_r,
                        length: l_over_r,
                        radius: 1.0,
                        ..Shell::OLSON_FUNG
                    };
                    let mesh = Mesh::uniform(shell.length, elements).unwrap();
                    let out =
                        StructuralSystem::new(&shell, Ends::both(EndCondition::Clamped), &mesh, n)
                            .and_then(|s| {
                                Ok((s.max_condition, s.frequencies_hz(Prestress::default())?[0]))
                            });
                    match out {
                        Ok((c, f)) => {
                            println!("    n = {n:>2}: f1 = {f:.5e} Hz, cond(A) = {c:.1e}")
                        }
                        Err(e) => println!("    n = {n:>2}: error: {e}"),
                    }
                }
            }
        }
    }
}

/// The seed shell's dense band: for n ≤ 14 the onset comes
/// from the crowded axial modes near the ring frequency. Onset p∞ (psi) and
/// frequency against the basis size (ζ = 0) and against modal damping ζ
/// (largest basis), 160 elements, Mach 3, pm = 0 and 0.5 psi; printed as the
/// Markdown of `results/reference/olson-fung-dense-band.md`
/// (`bash .ci/regenerate-results` writes it).
#[test]
#[ignore]
fn dense_band_table() {
    use shellflutter::solve::flutter::{AeroelasticSystem, FlutterOptions};
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, 160).unwrap();
    let bases = [20usize, 40, 60, 80, 100, 120];
    let zetas = [0.0, 0.001, 0.005, 0.01];
    let ns: Vec<usize> = (8..=16).collect();
    let cell =
        |r: &shellflutter::solve::flutter::FlutterResult| match (r.p_inf_crit, r.flutter_freq_hz) {
            (Some(p), Some(f)) => format!("{p:.4} ({f:.0} Hz)"),
            _ => "none".to_string(),
        };
    println!("# Dense band of the seed shell: flutter onset against basis size and damping\n");
    println!("Olson & Fung's shell, simply supported, Mach 3, classical third-order piston");
    println!("theory, 160 elements; cells: p_inf_crit in psi (flutter frequency).");
    println!(
        "Generated by `cargo test --release --test validation_tables -- --ignored --nocapture dense_band_table`.\n"
    );
    for pm in [0.0, 0.5] {
        println!("## pm = {pm} psi: onset against the basis size (no damping)\n");
        print!("| n |");
        for b in bases {
            print!(" {b} modes |");
        }
        println!(" converged (20 → 120 within 0.5 %) |");
        println!("|---:|{}:---:|", "---:|".repeat(bases.len()));
        let mut damped_rows = Vec::new();
        for &n in &ns {
            let sys =
                StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, n)
                    .unwrap();
            let p = Prestress::new(pm, 0.0);
            let eig = AeroelasticSystem::in_vacuo_basis(&sys, p, *bases.last().unwrap()).unwrap();
            let onset = |modes: usize, zeta: f64| {
                AeroelasticSystem::from_eigen(&sys, &eig, modes, &seed_flow())
                    .unwrap()
                    .with_damping(|_| zeta)
                    .critical_p_inf(&FlutterOptions {
                        modes,
                        ..FlutterOptions::default()
                    })
                    .unwrap()
            };
            let results: Vec<_> = bases.iter().map(|&b| onset(b, 0.0)).collect();
            let ps: Vec<Option<f64>> = results.iter().map(|r| r.p_inf_crit).collect();
            // Converged: the last three bases agree within 0.5 % (SPEC §2).
            let tail = &ps[ps.len() - 3..];
            let converged = match (
                tail.iter().flatten().fold(None::<(f64, f64)>, |acc, &p| {
                    Some(acc.map_or((p, p), |(lo, hi)| (lo.min(p), hi.max(p))))
                }),
                tail.iter().all(Option::is_some),
            ) {
                (Some((lo, hi)), true) => (hi - lo) / lo <= 5e-3,
                (None, _) => true, // no flutter in any
                _ => false,
            };
            print!("| {n} |");
            for r in &results {
                print!(" {} |", cell(r));
            }
            println!(" {} |", if converged { "yes" } else { "**no**" });
            let top = *bases.last().unwrap();
            damped_rows.push((n, zetas.iter().map(|&z| onset(top, z)).collect::<Vec<_>>()));
        }
        println!(
            "\n## pm = {pm} psi: onset against modal damping ζ ({} modes)\n",
            bases.last().unwrap()
        );
        print!("| n |");
        for z in zetas {
            print!(" ζ = {} % |", z * 100.0);
        }
        println!();
        println!("|---:|{}", "---:|".repeat(zetas.len()));
        for (n, rs) in damped_rows {
            print!("| {n} |");
            for r in &rs {
                print!(" {} |", cell(r));
            }
            println!();
        }
        println!();
    }
}
