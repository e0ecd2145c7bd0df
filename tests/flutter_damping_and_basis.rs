//! Modal damping in the flutter state space, the basis check and the mesh
//! by tolerance of flutter records.
//!
//! - At p∞ → 0 the aeroelastic system is the damped in-vacuo one, whose
//!   eigenvalues are exactly `s = −ζω ± iω√(1 − ζ²)` per mode (a damped
//!   oscillator): within 1e-9 of ω.
//! - A flutter record of a study with `elements = "auto"` carries
//!   `elements_used`, `mesh_error` (≤ mesh_tolerance when `converged`),
//!   `check_basis_size` = ⌈1.5 flutter_modes⌉, `basis_change` and
//!   `converged`, and its onset agrees with a fixed 160-element run within
//!   the 1e-4 tolerance (plus the search's own 1e-6).
//! - The leading block of a larger basis' system (how a study shares one
//!   projection between the search and the check basis) is the system
//!   projected on those modes alone: state-matrix eigenvalues within 1e-12
//!   of the largest, the same onset within 1e-9 (the projections differ in
//!   summation order only).

mod study_support;

use shellflutter::samples::{seed_flow, seed_shell, seed_shell_section};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};
use shellflutter::solve::flutter::AeroelasticSystem;
use study_support::*;

/// The seed shell, simply supported, at n = 23.
fn seed_n23(elements: usize) -> StructuralSystem {
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, elements).unwrap();
    StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, 23).unwrap()
}

#[test]
fn modal_damping_gives_damped_oscillator_eigenvalues_without_flow() {
    let sys = seed_n23(40);
    let zeta = |i: usize| 0.001 * (1 + i) as f64;
    let aero = AeroelasticSystem::new(&sys, Prestress::new(0.5, 0.0), &seed_flow(), 10)
        .unwrap()
        .with_damping(zeta);
    let mut s = aero.eigenvalues(1e-14).unwrap();
    s.retain(|v| v.im > 0.0);
    s.sort_by(|a, b| a.im.total_cmp(&b.im));
    assert_eq!(s.len(), 10);
    for (i, (v, w)) in s.iter().zip(&aero.omega).enumerate() {
        let z = zeta(i);
        let want = (-z * w, w * (1.0 - z * z).sqrt());
        assert!(
            (v.re - want.0).abs() < 1e-9 * w && (v.im - want.1).abs() < 1e-9 * w,
            "mode {i}: {v} vs {want:?}"
        );
    }
}

#[test]
fn leading_block_is_the_smaller_basis_system() {
    let sys = seed_n23(80);
    let eig = AeroelasticSystem::in_vacuo_basis(&sys, Prestress::new(0.5, 0.0), 15).unwrap();
    let zeta = |i: usize| 0.002 + 0.0005 * i as f64;
    let full = AeroelasticSystem::from_eigen(&sys, &eig, 15, &seed_flow())
        .unwrap()
        .with_damping(zeta);
    for modes in [10, 15] {
        let alone = AeroelasticSystem::from_eigen(&sys, &eig, modes, &seed_flow())
            .unwrap()
            .with_damping(zeta);
        let lead = full.leading(modes);
        assert_eq!(lead.basis_size(), modes);
        assert_eq!(lead.omega, alone.omega);
        let sorted = |a: &AeroelasticSystem| {
            let mut s = a.eigenvalues(1.1).unwrap();
            s.sort_by(|x, y| x.im.total_cmp(&y.im).then(x.re.total_cmp(&y.re)));
            s
        };
        let (a, b) = (sorted(&lead), sorted(&alone));
        let top = b.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).norm() < 1e-12 * top, "{modes} modes: {x} vs {y}");
        }
        let opts = shellflutter::solve::flutter::FlutterOptions {
            modes,
            ..Default::default()
        };
        let (p, q) = (
            lead.critical_p_inf(&opts).unwrap().p_inf_crit.unwrap(),
            alone.critical_p_inf(&opts).unwrap().p_inf_crit.unwrap(),
        );
        assert!((p - q).abs() < 1e-9 * q, "{modes} modes: onset {p} vs {q}");
    }
}

fn flutter_study(name: &str, elements: &str) -> String {
    let section = seed_shell_section(["simply-supported", "simply-supported"], 20)
        .replace("elements = 20", elements);
    format!(
        "name = \"{name}\"\nanalysis = \"flutter\"\n\n{section}\n[flow]\na_inf = 8400.0\n\n[grid]\nn = [23]\npm = [0.5]\npx = [0.0]\nmach = [3.0]\n"
    )
}

fn one_record(name: &str, elements: &str) -> serde_json::Value {
    let dir = tmpdir(name);
    let study = write(&dir, "s.toml", &flutter_study(name, elements));
    let out = dir.join("out.jsonl");
    run_ok(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    records(&[&out]).into_values().next().unwrap()
}

#[test]
fn auto_flutter_records_say_mesh_and_basis() {
    let auto = one_record("flutter-auto", "elements = \"auto\"");
    let fixed = one_record("flutter-160", "elements = 160");
    assert_eq!(auto["status"], "ok", "{auto}");
    assert_eq!(auto["check_basis_size"], 15, "{auto}");
    assert!(auto["basis_change"].as_f64().is_some(), "{auto}");
    let mesh_error = auto["mesh_error"].as_f64().unwrap();
    let converged = auto["converged"].as_bool().unwrap();
    let basis_change = auto["basis_change"].as_f64().unwrap();
    assert_eq!(
        converged,
        mesh_error <= 1e-4 && basis_change <= 1e-4,
        "{auto}"
    );
    assert!(
        fixed["mesh_error"].is_null() && fixed["elements_used"] == 160,
        "{fixed}"
    );
    let (pa, pf) = (
        auto["p_inf_crit"].as_f64().unwrap(),
        fixed["p_inf_crit"].as_f64().unwrap(),
    );
    if auto["elements_used"].as_u64().unwrap() >= 160 {
        assert!(
            (pa - pf).abs() <= (1e-4 + 2e-6) * pf,
            "auto {pa} vs 160 elements {pf}"
        );
    }
    eprintln!(
        "n = 23, pm = 0.5: auto {} elements, p = {pa}, mesh_error {mesh_error:.1e}, basis_change {basis_change:.1e}; 160 elements p = {pf}",
        auto["elements_used"]
    );
}
