//! `elements = "auto"` (mesh by tolerance), through the binary.
//!
//! With `mesh_tolerance = 1e-4`:
//! - simply supported: the six lowest frequencies of every n in 1..40 of the
//!   seed shell (pm 0 and 0.5 psi) and of every n in 1..20 of the thick shell
//!   (h/R = 0.01) within 2e-4 of the exact Sanders solution
//!   (`src/reference/ss_closed_form.rs`); 2e-4 because the tolerance bounds an
//!   *estimate* (Richardson with the measured order), which may be off by a
//!   factor ~2 in the pre-asymptotic range of this element;
//! - clamped–clamped and clamped–free (no closed form): within 2e-4 of the
//!   640-element values (the finest mesh "auto" may choose);
//! - every record says what it used: `elements_used` (a mesh of the doubling
//!   sequence 20, 40, … 640) and `mesh_error` ≤ the tolerance.

mod study_support;

use shellflutter::samples::{closed_form_lowest_hz, seed_shell, thick_shell};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, Shell, StructuralSystem};
use study_support::*;

fn section(shell: &Shell, ends: [&str; 2]) -> String {
    format!(
        "[shell]\nE = {:e}\nnu = {}\nh = {}\nL = {}\nR = {}\nrho = {}\nends = [{:?}, {:?}]\nelements = \"auto\"\nmesh_tolerance = 1e-4\n",
        shell.e, shell.nu, shell.h, shell.length, shell.radius, shell.rho, ends[0], ends[1]
    )
}

/// Runs a modes study with "auto" and returns (n, pm, freqs, elements, mesh_error) per record.
fn auto_modes(
    name: &str,
    shell: &Shell,
    ends: [&str; 2],
    n: &str,
    pm: &str,
) -> Vec<(usize, f64, Vec<f64>, u64, f64)> {
    let dir = tmpdir(name);
    let text = format!(
        "name = \"{name}\"\nanalysis = \"modes\"\n\n{}\n[grid]\nn = {n}\npm = {pm}\npx = [0.0]\n",
        section(shell, ends)
    );
    let study = write(&dir, "s.toml", &text);
    let out = dir.join("out.jsonl");
    run_ok(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    records(&[&out])
        .values()
        .map(|r| {
            assert_eq!(r["status"], "ok", "{r}");
            let f: Vec<f64> = r["freqs_hz"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let e = r["elements_used"].as_u64().unwrap();
            let err = r["mesh_error"].as_f64().unwrap();
            assert!([20, 40, 80, 160, 320, 640].contains(&e), "{r}");
            assert!(err <= 1e-4, "estimated error above the tolerance: {r}");
            (
                r["n"].as_u64().unwrap() as usize,
                r["pm"].as_f64().unwrap(),
                f,
                e,
                err,
            )
        })
        .collect()
}

#[test]
fn simply_supported_six_lowest_within_2e_4_of_the_exact_solution() {
    for (name, shell, n, pm) in [
        (
            "auto-seed",
            seed_shell(),
            "{ from = 1, to = 40, step = 1 }",
            "[0.0, 0.5]",
        ),
        (
            "auto-thick",
            thick_shell(),
            "{ from = 1, to = 20, step = 1 }",
            "[0.0]",
        ),
    ] {
        let rows = auto_modes(
            name,
            &shell,
            ["simply-supported", "simply-supported"],
            n,
            pm,
        );
        let mut worst = (0.0f64, 0, 0.0);
        for (n, pm, f, _, _) in &rows {
            let exact = closed_form_lowest_hz(&shell, *n, Prestress::new(*pm, 0.0), 6);
            for (a, b) in f.iter().zip(&exact) {
                let e = (a - b).abs() / b;
                if e > worst.0 {
                    worst = (e, *n, *pm);
                }
            }
        }
        let meshes: Vec<u64> = rows.iter().map(|r| r.3).collect();
        eprintln!(
            "{name}: worst {:.2e} (n = {}, pm = {}); elements used {meshes:?}",
            worst.0, worst.1, worst.2
        );
        assert!(
            worst.0 <= 2e-4,
            "{name}: worst error {:.2e} at n = {}, pm = {}",
            worst.0,
            worst.1,
            worst.2
        );
    }
}

#[test]
fn clamped_ends_within_2e_4_of_640_elements() {
    let shell = seed_shell();
    for (name, ends, cond) in [
        (
            "auto-cc",
            ["clamped", "clamped"],
            Ends::both(EndCondition::Clamped),
        ),
        (
            "auto-cf",
            ["clamped", "free"],
            Ends::new(EndCondition::Clamped, EndCondition::Free),
        ),
    ] {
        let rows = auto_modes(name, &shell, ends, "[1, 2, 4, 8, 15, 23, 30, 40]", "[0.0]");
        let mesh = Mesh::uniform(shell.length, 640).unwrap();
        let mut worst = 0.0f64;
        for (n, _, f, _, _) in &rows {
            let sys = StructuralSystem::new(&shell, cond, &mesh, *n).unwrap();
            let fine = sys.lowest_frequencies_hz(Prestress::default(), 6).unwrap();
            for (a, b) in f.iter().zip(&fine) {
                worst = worst.max((a - b).abs() / b);
            }
        }
        eprintln!("{name}: worst {worst:.2e} against 640 elements");
        assert!(worst <= 2e-4, "{name}: worst error {worst:.2e}");
    }
}
