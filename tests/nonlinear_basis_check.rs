//! The basis check of the nonlinear flutter boundary (`[nonlinear]
//! basis_check`, `src/study/analysis/basis_check.rs`) on the seed shell.
//!
//! Ignored (the shipped basis, a few minutes of CPU): the boundary study's
//! job n = 27, pm = 0.5 (12 / 2 / 20 modes, in-plane degree 32; its check in
//! 16 / 3 / 30, degree 46) against the source, the whole standing branch of
//! the larger basis continued from its Hopf point as a study of its own (the
//! same job with 16 / 3 / 30 modes, `inplane_degree = 46`, `waves =
//! ["standing"]`, `basis_check = false`), computed here too. The check
//! recomputes only a stretch of the job's orbits padded into the larger
//! basis; the source continues the larger basis' own branch. Checked:
//! - the check's lowest stable cycle is the source's: p∞ within 1e-5 and
//!   A/h within 1e-3 relative (both refine the fold next to the stable
//!   stretch; the tolerance is the fold refinement's, a few 1e-6 in p∞ and,
//!   where p∞ is flat in A/h, ~1e-4 in A/h);
//! - `check_basis` and `check_inplane_degree` are the larger basis';
//! - `basis_change` is |p′ − p|/p of the two, and the verdict follows
//!   `basis_tolerance` (1e-2).
//!
//! `cargo test --release --test nonlinear_basis_check -- --ignored --nocapture`

mod study_support;

use study_support::*;

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The boundary study at one (n, pm), its lines `edits` replaced (from, to).
fn boundary_job(dir: &std::path::Path, name: &str, edits: &[(&str, &str)]) -> serde_json::Value {
    let mut text = std::fs::read_to_string("studies/olson-fung-flutter-boundary.toml").unwrap();
    for (from, to) in [
        ("n = { from = 20, to = 30, step = 1 }", "n = [27]"),
        ("pm = [0.0, 0.5]", "pm = [0.5]"),
    ]
    .iter()
    .chain(edits)
    {
        assert!(
            text.contains(from),
            "the shipped study has no line {from:?}"
        );
        text = text.replace(from, to);
    }
    let s = write(dir, &format!("{name}.toml"), &text);
    let out = dir.join(format!("{name}.jsonl"));
    run_ok(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--fresh",
    ]);
    records(&[&out]).into_values().next().unwrap()
}

#[test]
#[ignore = "the shipped basis and its larger one: a few minutes of CPU"]
fn seed_n27_check_is_the_larger_basis_own_branch() {
    let dir = tmpdir("basis-check-seed");
    let job = boundary_job(&dir, "job", &[]);
    let l = &job["lowest_stable_lco"];
    println!("job: {}", serde_json::to_string_pretty(l).unwrap());
    let source = boundary_job(
        &dir,
        "larger",
        &[
            (
                "axial_modes = 12\ndouble_modes = 2\naxisymmetric_modes = 20\n",
                "axial_modes = 16\ndouble_modes = 3\naxisymmetric_modes = 30\ninplane_degree = 46\n",
            ),
            (
                "waves = [\"standing\", \"travelling\"]",
                "waves = [\"standing\"]\nbasis_check = false",
            ),
        ],
    );
    let s = &source["lowest_stable_lco"];
    println!(
        "larger basis' own branch: {}",
        serde_json::to_string_pretty(s).unwrap()
    );
    assert_eq!(l["wave"], "standing", "{l}");
    assert_eq!(s["wave"], "standing", "{s}");
    assert_eq!(l["check_basis"], serde_json::json!([16, 3, 30]), "{l}");
    assert_eq!(l["check_inplane_degree"], 46, "{l}");
    let (p, a) = (f(&l["check_p_inf"]), f(&l["check_amplitude"]));
    let (ps, as_) = (f(&s["p_inf"]), f(&s["amplitude"]));
    println!(
        "check p {p:.9} psi (A/h {a:.6}), the larger basis' branch {ps:.9} (A/h {as_:.6}): {:+.1e} ({:+.1e})",
        p / ps - 1.0,
        a / as_ - 1.0
    );
    assert!((p / ps - 1.0).abs() < 1e-5, "check {p}, branch {ps}");
    assert!((a / as_ - 1.0).abs() < 1e-3, "check {a}, branch {as_}");
    let p0 = f(&l["p_inf"]);
    let c = f(&l["basis_change"]);
    assert!((c - (p / p0 - 1.0).abs()).abs() < 1e-12, "basis_change {c}");
    let ac = f(&l["amplitude_change"]);
    assert!(
        (ac - (a / f(&l["amplitude"]) - 1.0).abs()).abs() < 1e-12,
        "{l}"
    );
    assert_eq!(l["converged"], c <= 1e-2, "{l}");
}
