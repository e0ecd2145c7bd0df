//! `[nonlinear] waves` and `companions` of a continuation study through the
//! binary: the record's `branches` (one entry per wave), the top-level
//! branch staying the standing wave's, `lowest_stable_lco`, and the keys'
//! validation.
//!
//! Study: the seed shell, 40 elements, n = 23, pm = 0.5, Donnell, 2 radial
//! modes per family, 3 axisymmetric condensed quasi-statically, 5 orbits of
//! step 0.1 (the basis of `tests/nonlinear_waves_seed.rs`: the standing wave
//! unstable to its companions, the travelling wave supercritical and stable).
//! Checks and tolerances:
//! - both branches start at the linear onset of the basis: the Hopf point of
//!   the cos basis without companions, to 1e-6 (the issue's; measured
//!   round-off: the linear part decouples by family);
//! - the standing wave with companions is the branch without them, orbit by
//!   orbit, to 1e-9 in p∞ and A/h (the sin rows dropped from the operators
//!   change summation orders only), its subspace Floquet maximum that
//!   branch's, to 1e-9;
//! - every travelling-wave orbit has its wave speed, and the boundary is
//!   the travelling wave from p_c (p_over_pc = 1, amplitude 0);
//! - bad values of the keys exit 2 naming the key.

mod study_support;

use shellflutter::samples::seed_shell_section;
use study_support::*;

fn study(extra: &str) -> String {
    format!(
        "name = \"waves\"\nanalysis = \"nonlinear\"\n\n{}{}{extra}\n",
        seed_shell_section(["simply-supported", "simply-supported"], 40),
        r#"
[flow]
a_inf = 8400.0

[grid]
n = [23]
pm = [0.5]
mach = [3.0]

[nonlinear]
model = "coupled"
structure = "donnell"
axial_modes = 2
axisymmetric_modes = 3
continuation_axisymmetric = "quasi-static"
lco = "continuation"
continuation_orbits = 5
continuation_step = 0.1
steps_per_period = 100
"#
    )
}

fn run_study(dir: &std::path::Path, name: &str, text: &str) -> serde_json::Value {
    let s = write(dir, &format!("{name}.toml"), text);
    let out = dir.join(format!("{name}.jsonl"));
    run_ok(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--fresh",
    ]);
    let r = records(&[&out]).into_values().next().unwrap();
    assert_eq!(r["status"], "ok", "{r}");
    r
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn both_waves_and_the_boundary_in_the_record() {
    let dir = tmpdir("waves-cli");
    let both = run_study(&dir, "both", &study(""));
    let cos = run_study(
        &dir,
        "cos",
        &study("companions = false\nwaves = [\"standing\"]"),
    );
    assert_ne!(both["id"], cos["id"], "companions are part of the physics");
    assert!(cos.get("branches").is_none() && cos.get("lowest_stable_lco").is_none());
    assert_eq!(
        both["basis_size"], 11,
        "2 + 2 of n, 2 + 2 of 2n, 3 axisymmetric"
    );
    assert_eq!(cos["basis_size"], 7);

    let branches = both["branches"].as_array().unwrap();
    assert_eq!(branches.len(), 2);
    let (sw, tw) = (&branches[0], &branches[1]);
    assert_eq!(
        (sw["wave"].as_str(), tw["wave"].as_str()),
        (Some("standing"), Some("travelling"))
    );
    let pc = f(&cos["hopf_p_inf"]);
    for b in branches {
        assert!(
            (f(&b["hopf_p_inf"]) / pc - 1.0).abs() < 1e-6,
            "{}",
            b["hopf_p_inf"]
        );
        assert!(b["bifurcations"].is_array() && b["fold"].is_array());
    }
    // Top level: the standing wave's.
    assert_eq!(
        both["branch"],
        sw["branch"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| {
                let mut o = o.clone();
                o.as_object_mut().unwrap().remove("floquet_max_subspace");
                o
            })
            .collect::<serde_json::Value>()
    );
    assert_eq!(both["hopf_type"], sw["hopf_type"]);
    assert_eq!(both["fold"], sw["fold"]);

    // The standing wave is the branch without companions; stable there,
    // unstable to the companions.
    let (a, b) = (
        sw["branch"].as_array().unwrap(),
        cos["branch"].as_array().unwrap(),
    );
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        for key in ["p_inf", "amplitude"] {
            assert!(
                (f(&x[key]) / f(&y[key]) - 1.0).abs() < 1e-9,
                "{key}: {x} vs {y}"
            );
        }
        assert!((f(&x["floquet_max_subspace"]) - f(&y["floquet_max"])).abs() < 1e-9);
        assert_eq!(y["stable"], true, "{y}");
        assert_eq!(x["stable"], false, "{x}");
        assert!(f(&x["floquet_max"]) > 1.0);
    }
    // The travelling wave: supercritical, stable, with its speed.
    assert_eq!(tw["hopf_type"], "supercritical");
    for o in tw["branch"].as_array().unwrap() {
        assert!(f(&o["wave_speed"]).abs() > 0.0, "{o}");
        assert_eq!(o["stable"], true, "{o}");
        assert!(f(&o["p_inf"]) > pc);
    }
    let low = &both["lowest_stable_lco"];
    assert_eq!(low["wave"], "travelling", "{low}");
    assert_eq!(f(&low["p_over_pc"]), 1.0);
    assert_eq!(f(&low["amplitude"]), 0.0);
    assert!(both.get("note").is_none());
    let meta = std::fs::read_to_string(dir.join("both.jsonl.meta.json")).unwrap();
    assert!(meta.contains("\"companions\": true"), "{meta}");

    // The standing wave alone with companions: no stable orbit, the note says why.
    let sw_only = run_study(&dir, "sw", &study("waves = [\"standing\"]"));
    assert_eq!(sw_only["branches"].as_array().unwrap().len(), 1);
    assert!(sw_only["lowest_stable_lco"].is_null());
    let note = sw_only["note"].as_str().unwrap();
    assert!(
        note.contains("no standing orbit stable in the whole basis"),
        "{note}"
    );
    // The travelling wave alone: the top level is its branch (the same
    // waves to round-off: the condensed solve starts from the last state it
    // solved, which the standing wave's orbits moved).
    let tw_only = run_study(&dir, "tw", &study("waves = [\"travelling\"]"));
    assert_eq!(tw_only["branches"][0]["wave"], "travelling");
    assert!((f(&tw_only["branch"][0]["p_inf"]) / f(&tw["branch"][0]["p_inf"]) - 1.0).abs() < 1e-10);
}

#[test]
fn bad_wave_keys_exit_2_naming_the_key() {
    let dir = tmpdir("waves-cli-bad");
    for (extra, key, what) in [
        ("waves = []", "nonlinear.waves", "non-empty list"),
        ("waves = [\"rotating\"]", "nonlinear.waves", "\"rotating\""),
        (
            "waves = [\"standing\", \"standing\"]",
            "nonlinear.waves",
            "distinct",
        ),
        ("waves = \"standing\"", "nonlinear.waves", "list"),
        (
            "companions = false\nwaves = [\"travelling\"]",
            "nonlinear.waves",
            "need the companions",
        ),
        (
            "companions = false\nwaves = [\"standing\", \"travelling\"]",
            "nonlinear.waves",
            "companions = true",
        ),
        (
            "periodic_solver = \"shooting\"",
            "nonlinear.periodic_solver",
            "companions = false",
        ),
        ("companions = \"yes\"", "companions", "bool"),
        (
            "basis_tolerance = 0.0",
            "nonlinear.basis_tolerance",
            "positive",
        ),
        (
            "basis_tolerance = -0.01",
            "nonlinear.basis_tolerance",
            "-0.01",
        ),
        (
            "basis_check = false\nbasis_tolerance = 0.05",
            "nonlinear.basis_tolerance",
            "basis_check = true",
        ),
        (
            "companions = false\nwaves = [\"standing\"]\nbasis_check = true",
            "nonlinear.basis_check",
            "only with companions = true",
        ),
        ("basis_check = 1", "basis_check", "bool"),
    ] {
        let p = write(&dir, "bad.toml", &study(extra));
        let o = run(&["plan", p.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra}: {err}");
        assert!(err.contains(key) && err.contains(what), "{extra}: {err}");
    }
    // The keys belong to a continuation.
    for (extra, key) in [
        ("waves = [\"standing\"]", "nonlinear.waves"),
        ("companions = true", "nonlinear.companions"),
        ("basis_check = true", "nonlinear.basis_check"),
        ("basis_tolerance = 0.01", "nonlinear.basis_tolerance"),
    ] {
        let text = study(extra)
            .replace("lco = \"continuation\"", "lco = true")
            .replace("continuation_orbits = 5\ncontinuation_step = 0.1\n", "")
            .replace("continuation_axisymmetric = \"quasi-static\"\n", "");
        let p = write(&dir, "bad.toml", &text);
        let o = run(&["plan", p.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra}: {err}");
        assert!(
            err.contains(key) && err.contains("only with lco"),
            "{extra}: {err}"
        );
    }
}

/// The boundary across n (hand-made records of two pm, one without a stable
/// orbit): `table` prints one row per record in (pm, n) order, Markdown and
/// CSV, the note where there is none; `plot` draws the onset and the lowest
/// stable limit cycle against n (two curves per pm, the null left out);
/// `--axes branches` still gives the bifurcation diagram.
#[test]
fn boundary_table_and_plot_across_n() {
    use shellflutter::study::plot::{branch_diagram, figure};
    use shellflutter::study::table::{Format, render};
    let dir = tmpdir("waves-boundary");
    let orbit = |p: f64, a: f64, stable: bool| serde_json::json!({"p_inf": p, "amplitude": a, "lco_freq_hz": 600.0, "stable": stable, "floquet_max": if stable {0.9} else {1.1}});
    let line = |id: &str, n: usize, pm: f64, pc: f64, low: serde_json::Value| {
        let mut l = serde_json::json!({
            "id": id, "analysis": "nonlinear", "n": n, "pm": pm, "px": 0.0, "mach": 3.0,
            "p_inf": pc, "amplitude": null, "status": "ok", "lco": "continuation", "hopf_p_inf": pc,
            "hopf_freq_hz": 600.0, "hopf_type": "subcritical",
            "branch": [orbit(0.99 * pc, 0.1, false), orbit(0.9 * pc, 0.5, true)],
            "fold": [],
            "branches": [
                {"wave": "standing", "hopf_p_inf": pc, "hopf_type": "subcritical"},
                {"wave": "travelling", "hopf_p_inf": pc, "hopf_type": "supercritical"},
            ],
            "lowest_stable_lco": low,
        });
        if l["lowest_stable_lco"].is_null() {
            l["note"] = "no standing orbit stable in the whole basis".into();
        }
        l
    };
    let low = |p: f64, pc: f64| serde_json::json!({"p_inf": p, "p_over_pc": p / pc, "wave": "travelling", "amplitude": 0.0, "lco_freq_hz": 600.0});
    let text = [
        line("00000000000000a1", 21, 0.0, 0.6, low(0.6, 0.6)),
        line("00000000000000a2", 20, 0.0, 0.7, low(0.63, 0.7)),
        line("00000000000000a3", 20, 0.5, 1.2, serde_json::Value::Null),
        line("00000000000000a4", 21, 0.5, 1.1, low(1.0, 1.1)),
    ]
    .iter()
    .map(|l| format!("{l}\n"))
    .collect::<String>();
    let path = write(&dir, "b.jsonl", &text);
    let res = shellflutter::study::results::read_results(&[path]).unwrap();
    let md = render(&res, Format::Markdown);
    let rows: Vec<&str> = md
        .lines()
        .skip_while(|l| !l.starts_with("# Nonlinear flutter boundary"))
        .filter(|l| l.starts_with("| 2"))
        .collect();
    assert_eq!(rows.len(), 4, "{md}");
    assert!(
        rows[0].starts_with("| 20 | 0 |") && rows[0].contains("| 0.9000 | travelling |"),
        "{md}"
    );
    assert!(rows[1].starts_with("| 21 | 0 |"), "{md}");
    assert!(
        rows[2].starts_with("| 20 | 0.5 |")
            && rows[2].contains("not reached")
            && rows[2].contains("no standing orbit"),
        "{md}"
    );
    let csv = render(&res, Format::Csv);
    let block: Vec<&str> = csv
        .lines()
        .skip_while(|l| !l.contains("lowest_stable_p_inf"))
        .collect();
    assert_eq!(block.len(), 5, "{csv}");
    assert!(
        block[1].starts_with("20,0,0,3,0.7,subcritical,supercritical,0.63,0.9,travelling,0,600,"),
        "{csv}"
    );
    assert!(
        block[3].starts_with("20,0.5,0,3,1.2,subcritical,supercritical,,,,,,"),
        "{csv}"
    );

    let fig = figure(&res).unwrap();
    assert!(
        fig.title.starts_with("Nonlinear flutter boundary"),
        "{}",
        fig.title
    );
    assert!(fig.x_is_n);
    assert_eq!(fig.curves.len(), 4);
    let pts = |what: &str, pm: &str| {
        fig.curves
            .iter()
            .find(|c| c.label.starts_with(what) && c.label.contains(&format!("pm = {pm}")))
            .unwrap()
            .points
            .clone()
    };
    assert_eq!(pts("linear onset", "0"), vec![(20.0, 0.7), (21.0, 0.6)]);
    assert_eq!(pts("lowest stable", "0"), vec![(20.0, 0.63), (21.0, 0.6)]);
    assert_eq!(pts("lowest stable", "0.5"), vec![(21.0, 1.0)]);
    let svg = dir.join("b.svg");
    shellflutter::study::plot::write_svg(&fig, &svg).unwrap();
    svg_elements(&std::fs::read_to_string(&svg).unwrap());
    let diagram = branch_diagram(&res, &Default::default()).unwrap();
    assert!(diagram.title.starts_with("Bifurcation diagram"));
}

/// The nonlinear critical n (hand-made records, pm = 0, n = 20..24): the
/// lowest stable p∞ is n = 22's, established while its neighbours are
/// answered (n = 21 with none up to the amplitude cap), not established
/// once n = 23 is not reached (its branch used up its orbit budget); the
/// plot never draws the boundary across a row without a stable cycle, and
/// marks it at p_c.
#[test]
fn nonlinear_critical_n_in_table_plot_and_its_conditions() {
    use shellflutter::study::plot::{Mark, figure};
    use shellflutter::study::table::{Format, render};
    let dir = tmpdir("waves-critical");
    let orbit = |p: f64, a: f64, stable: bool| serde_json::json!({"p_inf": p, "amplitude": a, "lco_freq_hz": 600.0, "stable": stable, "floquet_max": if stable {0.9} else {1.1}});
    let line = |n: usize, pc: f64, low: Option<f64>, end23: &str| {
        let end = if n == 23 {
            end23
        } else if low.is_some() {
            "stable-stretch-passed"
        } else {
            "amplitude-cap"
        };
        let wave = |w: &str| {
            serde_json::json!({"wave": w, "hopf_p_inf": pc, "hopf_type": "subcritical",
            "branch": [orbit(0.99 * pc, 0.1, false), orbit(0.8 * pc, 2.9, false)], "end": end})
        };
        let mut l = serde_json::json!({
            "id": format!("{:016x}", n), "analysis": "nonlinear", "n": n, "pm": 0.0, "px": 0.0,
            "mach": 3.0, "p_inf": pc, "amplitude": null, "status": "ok", "lco": "continuation",
            "hopf_p_inf": pc, "hopf_freq_hz": 600.0, "hopf_type": "subcritical",
            "branch": [orbit(0.99 * pc, 0.1, false)], "fold": [],
            "branches": [wave("standing"), wave("travelling")],
            "lowest_stable_lco": low.map(|p| serde_json::json!({"p_inf": p, "p_over_pc": p / pc,
                "wave": "standing", "amplitude": 2.0, "lco_freq_hz": 600.0})),
        });
        if low.is_none() {
            l["note"] = "no standing orbit stable in the whole basis".into();
        }
        l
    };
    let rows = |end23: &str| {
        [
            line(20, 0.76, Some(0.60), end23),
            line(21, 0.69, None, end23),
            line(22, 0.64, Some(0.45), end23),
            line(23, 0.61, None, end23),
            line(24, 0.60, Some(0.49), end23),
        ]
        .iter()
        .map(|l| format!("{l}\n"))
        .collect::<String>()
    };
    let md_of = |text: &str, name: &str| {
        let path = write(&dir, name, text);
        let res = shellflutter::study::results::read_results(&[path]).unwrap();
        (
            render(&res, Format::Markdown),
            render(&res, Format::Csv),
            res,
        )
    };
    let critical_row = |md: &str| {
        md.lines()
            .skip_while(|l| !l.starts_with("## Nonlinear critical n"))
            .find(|l| l.starts_with("| 0 |"))
            .unwrap()
            .to_string()
    };
    let (md, csv, res) = md_of(&rows("amplitude-cap"), "answered.jsonl");
    let c = critical_row(&md);
    assert!(
        c.starts_with("| 0 | 0 | 3 | 22 | 0.45 |") && c.ends_with("| yes |"),
        "{md}"
    );
    assert!(md.contains("none exists up to A/h 2.900"), "{md}");
    assert!(md.contains("| 0.45 | 0.7031 | standing |"), "{md}");
    // CSV: the critical row flagged, and established.
    let row22 = csv
        .lines()
        .skip_while(|l| !l.contains("lowest_stable_p_inf"))
        .find(|l| l.starts_with("22,"))
        .unwrap();
    assert!(row22.contains(",true,true,"), "{csv}");
    // The plot: no segment across n = 21 or 23, both marked at p_c.
    let fig = figure(&res).unwrap();
    let low = fig
        .curves
        .iter()
        .find(|c| c.label.starts_with("lowest stable"))
        .unwrap();
    assert_eq!(low.points, vec![(20.0, 0.60), (22.0, 0.45), (24.0, 0.49)]);
    assert_eq!(low.breaks, vec![true, true, false]);
    assert_eq!(
        low.marks,
        vec![
            (21.0, 0.69, Mark::NoneExists),
            (23.0, 0.61, Mark::NoneExists)
        ]
    );
    assert_eq!(low.critical, Some((22.0, 0.45)));
    let svg = dir.join("c.svg");
    shellflutter::study::plot::write_svg(&fig, &svg).unwrap();
    svg_elements(&std::fs::read_to_string(&svg).unwrap());

    // n = 23 not reached: the minimum is no longer established, and says why.
    let (md, _, res) = md_of(&rows("orbit-budget"), "short.jsonl");
    let c = critical_row(&md);
    assert!(
        c.contains("| 22 |") && c.contains("**no**: n = 23 is not reached"),
        "{md}"
    );
    let fig = figure(&res).unwrap();
    let low = fig
        .curves
        .iter()
        .find(|c| c.label.starts_with("lowest stable"))
        .unwrap();
    assert_eq!(low.marks[1], (23.0, 0.61, Mark::NotReached));
    assert_eq!(
        low.critical_label.as_deref(),
        Some("n = 22: not established")
    );
}
