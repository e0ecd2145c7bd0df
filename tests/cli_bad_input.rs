//! Bad input is rejected before any work: exit code 2, a message naming the
//! key (and the value), and the output left exactly as it was.

mod study_support;

use shellflutter::samples::seed_shell_section;
use study_support::*;

/// A valid flutter study; each bad-input case replaces one piece of its text.
fn flutter() -> String {
    format!(
        "name = \"bad\"\nanalysis = \"flutter\"\n\n{}{}",
        seed_shell_section(["simply-supported", "simply-supported"], 4),
        r#"
[flow]
a_inf = 8400.0

[grid]
n = { from = 10, to = 12, step = 1 }
pm = [0.0, 0.5]
px = [0.0]
mach = [3.0]
"#
    )
}

/// (what the case is, replaced text, replacement, words the message must hold)
const CASES: &[(&str, &str, &str, &[&str])] = &[
    (
        "wrong type",
        "h = 0.004",
        "h = \"thin\"",
        &["shell.h", "string"],
    ),
    (
        "unknown key",
        "rho = 0.000833",
        "rho = 0.000833\ndensity = 1.0",
        &["density"],
    ),
    (
        "unknown section",
        "[flow]",
        "[air]\nx = 1\n\n[flow]",
        &["air"],
    ),
    ("h <= 0", "h = 0.004", "h = 0.0", &["shell.h", "0"]),
    (
        "nu too large",
        "nu = 0.35",
        "nu = 0.6",
        &["shell.nu", "0.6"],
    ),
    ("nu <= 0", "nu = 0.35", "nu = -0.1", &["shell.nu", "-0.1"]),
    (
        "mach <= 1",
        "mach = [3.0]",
        "mach = [3.0, 0.9]",
        &["grid.mach", "0.9"],
    ),
    (
        "empty list",
        "pm = [0.0, 0.5]",
        "pm = []",
        &["grid.pm", "empty"],
    ),
    (
        "empty count",
        "pm = [0.0, 0.5]",
        "pm = { from = 0, to = 1, count = 0 }",
        &["grid.pm", "empty"],
    ),
    (
        "inverted range",
        "n = { from = 10, to = 12, step = 1 }",
        "n = { from = 12, to = 10, step = 1 }",
        &["grid.n", "inverted"],
    ),
    (
        "non-integer n",
        "n = { from = 10, to = 12, step = 1 }",
        "n = [10.5]",
        &["grid.n", "10.5"],
    ),
    (
        "too few elements",
        "elements = 4",
        "elements = 0",
        &["shell.elements", "too few elements"],
    ),
    (
        "elements neither a count nor auto",
        "elements = 4",
        "elements = \"fine\"",
        &["shell.elements", "fine", "auto"],
    ),
    (
        "mesh_tolerance out of range",
        "elements = 4",
        "elements = \"auto\"\nmesh_tolerance = 0.5",
        &["shell.mesh_tolerance", "0.5"],
    ),
    (
        "mesh_tolerance with a fixed mesh",
        "elements = 4",
        "elements = 4\nmesh_tolerance = 1e-4",
        &["shell.mesh_tolerance", "auto"],
    ),
    (
        "damping ratio negative",
        "elements = 4",
        "elements = 4\ndamping_ratio = -0.01",
        &["shell.damping_ratio", "-0.01"],
    ),
    (
        "damping list entry above 1",
        "elements = 4",
        "elements = 4\ndamping_ratio = [0.01, 1.5]",
        &["shell.damping_ratio[1]", "1.5"],
    ),
    (
        "damping empty list",
        "elements = 4",
        "elements = 4\ndamping_ratio = []",
        &["shell.damping_ratio", "empty"],
    ),
    (
        "check basis not larger",
        "a_inf = 8400.0",
        "a_inf = 8400.0\n\n[flutter]\nflutter_modes = 10\ncheck_modes = 8",
        &["flutter.check_modes", "8", "flutter_modes"],
    ),
    (
        "unknown end",
        "ends = [\"simply-supported\", \"simply-supported\"]",
        "ends = [\"simply-supported\", \"hinged\"]",
        &["shell.ends[1]", "hinged"],
    ),
    (
        "one end",
        "ends = [\"simply-supported\", \"simply-supported\"]",
        "ends = [\"clamped\"]",
        &["shell.ends"],
    ),
    (
        "range key typo",
        "n = { from = 10, to = 12, step = 1 }",
        "n = { from = 10, until = 12, step = 1 }",
        &["until"],
    ),
    (
        "a_inf <= 0",
        "a_inf = 8400.0",
        "a_inf = -1.0",
        &["flow.a_inf", "-1"],
    ),
    (
        "piston order",
        "a_inf = 8400.0",
        "a_inf = 8400.0\npiston_order = 2",
        &["flow.piston_order", "2"],
    ),
    ("missing flow", "[flow]\na_inf = 8400.0\n", "", &["flow"]),
    (
        "grid too large",
        "n = { from = 10, to = 12, step = 1 }",
        "n = { from = 0, to = 999, step = 1 }\namplitude = 1\np_inf = { from = 1, to = 2, count = 10000 }",
        &["jobs", "--force"],
    ),
    (
        "nonlinear: lco value",
        "mach = [3.0]",
        "mach = [3.0]\n\n[nonlinear]\nmodel = \"coupled\"\nlco = \"sometimes\"",
        &["nonlinear.lco", "sometimes", "continuation"],
    ),
    (
        "nonlinear: lco type",
        "mach = [3.0]",
        "mach = [3.0]\n\n[nonlinear]\nmodel = \"coupled\"\nlco = 3",
        &["nonlinear.lco", "3"],
    ),
    (
        "nonlinear: continuation orbits too few",
        "mach = [3.0]",
        "mach = [3.0]\n\n[nonlinear]\nmodel = \"coupled\"\nlco = \"continuation\"\ncontinuation_orbits = 2",
        &["nonlinear.continuation_orbits", "2"],
    ),
    (
        "nonlinear: continuation step zero",
        "mach = [3.0]",
        "mach = [3.0]\n\n[nonlinear]\nmodel = \"coupled\"\nlco = \"continuation\"\ncontinuation_step = 0.0",
        &["nonlinear.continuation_step", "0"],
    ),
    (
        "nonlinear: continuation step too large",
        "mach = [3.0]",
        "mach = [3.0]\n\n[nonlinear]\nmodel = \"coupled\"\nlco = \"continuation\"\ncontinuation_step = 1.5",
        &["nonlinear.continuation_step", "1.5"],
    ),
    (
        "nonlinear: continuation keys without continuation",
        "mach = [3.0]",
        "mach = [3.0]\n\n[nonlinear]\nmodel = \"coupled\"\nlco = true\ncontinuation_orbits = 10",
        &["nonlinear.continuation_orbits", "10", "only with"],
    ),
    (
        "nonlinear: continuation with the uncoupled model",
        "mach = [3.0]",
        "mach = [3.0]\n\n[nonlinear]\nlco = \"continuation\"",
        &["nonlinear.lco", "continuation", "coupled"],
    ),
    (
        "nonlinear: continuation with p_inf",
        "mach = [3.0]",
        "mach = [3.0]\np_inf = [1.0, 2.0]\n\n[nonlinear]\nmodel = \"coupled\"\nlco = \"continuation\"",
        &["grid.p_inf", "Hopf"],
    ),
    (
        "nonlinear: continuation with amplitude",
        "mach = [3.0]",
        "mach = [3.0]\namplitude = 0.5\n\n[nonlinear]\nmodel = \"coupled\"\nlco = \"continuation\"",
        &["grid.amplitude", "Hopf"],
    ),
];

fn out_is_untouched(case: &str, args: &[&str], needles: &[&str], dir: &std::path::Path) {
    let out = dir.join("out.jsonl");
    std::fs::write(&out, b"{\"id\":\"keep\"}\n").unwrap();
    let mut full = args.to_vec();
    full.extend(["--out", out.to_str().unwrap()]);
    let o = run(&full);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{case}: exit code; stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "{case}: message {err:?} lacks {n:?}");
    }
    assert_eq!(
        std::fs::read(&out).unwrap(),
        b"{\"id\":\"keep\"}\n",
        "{case}: output touched"
    );
    assert!(!dir.join("out.jsonl.lock").exists(), "{case}: lock left");
    let entries = std::fs::read_dir(dir).unwrap().count();
    assert_eq!(entries, 2, "{case}: files created"); // study + out
}

#[test]
fn each_bad_study_exits_2_names_the_key_and_writes_nothing() {
    let dir = tmpdir("bad-input");
    for (case, from, to, needles) in CASES {
        assert!(flutter().contains(from), "{case}: fixture lacks {from:?}");
        // A nonlinear grid for the size case (it has p_inf and amplitude).
        // … and for the `nonlinear:` cases, which check the [nonlinear] keys.
        let text = if *case == "grid too large" || case.starts_with("nonlinear:") {
            flutter()
                .replacen(from, to, 1)
                .replace("\"flutter\"", "\"nonlinear\"")
        } else {
            flutter().replacen(from, to, 1)
        };
        let study = write(&dir, "study.toml", &text);
        out_is_untouched(case, &["run", study.to_str().unwrap()], needles, &dir);
    }
}

#[test]
fn bad_arguments_exit_2() {
    let dir = tmpdir("bad-args");
    let study = write(&dir, "study.toml", &flutter());
    let s = study.to_str().unwrap();
    for (case, extra, needle) in [
        ("shard K > N", vec!["--shard", "4/3"], "--shard"),
        ("shard syntax", vec!["--shard", "2"], "--shard"),
        ("zero threads", vec!["--threads", "0"], "--threads"),
        ("unknown flag", vec!["--colour"], "--colour"),
    ] {
        let mut args = vec!["run", s];
        args.extend(extra);
        out_is_untouched(case, &args, &[needle], &dir);
    }
    let missing = dir.join("nope.toml");
    out_is_untouched(
        "missing study",
        &["run", missing.to_str().unwrap()],
        &["nope.toml"],
        &dir,
    );
    let o = run(&["table", "--format", "xml", s]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn force_lifts_the_cap_and_plan_reports_it() {
    let dir = tmpdir("force");
    let text = flutter()
        .replace("\"flutter\"", "\"nonlinear\"")
        .replace(
            "n = { from = 10, to = 12, step = 1 }",
            "n = { from = 0, to = 999, step = 1 }\namplitude = 1\np_inf = { from = 1, to = 2, count = 10000 }",
        );
    let study = write(&dir, "study.toml", &text);
    let o = run_ok(&["plan", study.to_str().unwrap()]);
    let out = stdout(&o);
    assert!(out.contains("jobs: 20000000"), "{out}");
    assert!(out.contains("--force"), "{out}");
}
