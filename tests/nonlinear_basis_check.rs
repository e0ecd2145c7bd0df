//! The basis check of the nonlinear flutter boundary (`[nonlinear]
//! basis_check`, `src/study/analysis/basis_check.rs`) on the seed shell.
//!
//! Ignored (the shipped basis, ~2 minutes of CPU a job): the boundary
//! study's job n = 24, pm = 0 (12 / 2 / 20 modes, its check in 16 / 3 / 30).
//! Source: the whole standing branch of the larger basis continued from its
//! Hopf point as a study of its own (the boundary study with n = [24],
//! pm = [0.0], 16 / 3 / 30 modes, `waves = ["standing"]`, `basis_check =
//! false`; 31 orbits). Its fold is at p∞ 0.5043852870 psi, A/h 1.6393466; one
//! orbit past it (A/h 1.6441580, p∞ 0.5044035452) is stable, and a torus at
//! A/h 1.6516896 (p∞ 0.5045052364) ends that stretch. Near the fold p∞ is
//! quadratic in A/h: the parabola through the fold and that orbit meets the
//! torus to 4e-7 relative, at four times the distance the check's orbit
//! lies from the fold. Checked:
//! - the job's lowest stable p∞, 0.4987298 psi (the shipped reference's row),
//!   within 1e-5;
//! - the check's lowest stable cycle lies on the larger basis' branch: its
//!   A/h between the fold's and the torus', its p∞ the parabola's at that
//!   A/h within 1e-6 relative;
//! - basis_change is |p' - p| / p of the two, and 1.1e-2 is above the default
//!   basis_tolerance 1e-2: the row is **not** converged, and says so.
//!
//! `cargo test --release --test nonlinear_basis_check -- --ignored --nocapture`

mod study_support;

use study_support::*;

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
#[ignore = "the shipped basis: about 2 minutes of CPU"]
fn seed_n24_boundary_moves_a_percent_in_the_larger_basis_and_is_flagged() {
    let dir = tmpdir("basis-check-seed");
    let text = std::fs::read_to_string("studies/olson-fung-flutter-boundary.toml")
        .unwrap()
        .replace("n = { from = 20, to = 30, step = 1 }", "n = [24]")
        .replace("pm = [0.0, 0.5]", "pm = [0.0]");
    assert!(text.contains("n = [24]") && text.contains("pm = [0.0]"));
    let s = write(&dir, "b24.toml", &text);
    let out = dir.join("b24.jsonl");
    run_ok(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--fresh",
    ]);
    let r = records(&[&out]).into_values().next().unwrap();
    let l = &r["lowest_stable_lco"];
    println!("{}", serde_json::to_string_pretty(l).unwrap());
    assert_eq!(l["wave"], "standing", "{l}");
    let p0 = f(&l["p_inf"]);
    assert!((p0 / 0.4987298 - 1.0).abs() < 1e-5, "{l}");
    assert_eq!(l["check_basis"], serde_json::json!([16, 3, 30]), "{l}");
    // The larger basis' branch near its fold (the source above).
    let (p_fold, a_fold): (f64, f64) = (0.5043852870, 1.6393466);
    let (p_orbit, a_orbit): (f64, f64) = (0.5044035452, 1.6441580);
    let a_torus = 1.6516896;
    let curvature = (p_orbit - p_fold) / (a_orbit - a_fold).powi(2);
    let a = f(&l["check_amplitude"]);
    assert!(
        a > a_fold && a < a_torus,
        "A/h {a} in the larger basis, outside its stable stretch {a_fold}..{a_torus}"
    );
    let p = f(&l["check_p_inf"]);
    let on_branch = p_fold + curvature * (a - a_fold).powi(2);
    assert!(
        (p / on_branch - 1.0).abs() < 1e-6,
        "check_p_inf {p}, the branch's at A/h {a}: {on_branch}"
    );
    let c = f(&l["basis_change"]);
    assert!((c - (p / p0 - 1.0).abs()).abs() < 1e-12, "basis_change {c}");
    assert!(c > 1e-2 && c < 1.2e-2, "basis_change {c}");
    let ac = f(&l["amplitude_change"]);
    assert!(
        (ac - (a / f(&l["amplitude"]) - 1.0).abs()).abs() < 1e-12,
        "{l}"
    );
    assert_eq!(l["converged"], false, "{l}");
    let why = l["unconverged"].to_string();
    assert!(why.contains("above basis_tolerance 1.0e-2"), "{l}");
}
