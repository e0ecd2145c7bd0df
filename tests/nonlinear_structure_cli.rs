//! `[nonlinear] structure`, `axisymmetric_modes`, `double_modes`, `start` through the study
//! engine: bad values exit 2 naming the key and the value before any
//! work; a backbone study at p∞ = 0 writes `structure` in its records and its
//! omega_ratio equals the kernel's (same model: to the ulp of the JSON parse).

mod study_support;

use shellflutter::samples::seed_shell_section;
use study_support::*;

fn backbone(extra: &str) -> String {
    format!(
        "name = \"bb\"\nanalysis = \"nonlinear\"\n\n{}{}{extra}",
        seed_shell_section(["simply-supported", "simply-supported"], 20),
        r#"
[flow]
a_inf = 8400.0

[grid]
n = [23]
pm = [0.0]
mach = [3.0]
p_inf = [0.0]
amplitude = [0.5]

[nonlinear]
model = "coupled"
axial_modes = 1
"#
    )
}

#[test]
fn bad_structure_options_exit_2_with_key_and_value() {
    let dir = tmpdir("structure-bad");
    for (extra, needles) in [
        (
            "structure = \"von-karman\"\n",
            &["nonlinear.structure", "von-karman"][..],
        ),
        (
            "axisymmetric_modes = 0\n",
            &["nonlinear.axisymmetric_modes", "0"][..],
        ),
        ("double_modes = 51\n", &["nonlinear.double_modes", "51"][..]),
        ("start = \"warm\"\n", &["nonlinear.start", "warm"][..]),
    ] {
        let study = write(&dir, "s.toml", &backbone(extra));
        let out = dir.join("out.jsonl");
        let o = run(&[
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{extra}: {}", stderr(&o));
        for w in needles {
            assert!(
                stderr(&o).contains(w),
                "{extra}: {w:?} not in {}",
                stderr(&o)
            );
        }
        assert!(!out.exists(), "{extra}: output written");
    }
    // A nonlinear structure with the uncoupled model.
    let text = backbone("structure = \"donnell\"\n")
        .replace("model = \"coupled\"", "model = \"uncoupled\"");
    let study = write(&dir, "s.toml", &text);
    let o = run(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        dir.join("o.jsonl").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("nonlinear.structure") && stderr(&o).contains("donnell"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn backbone_study_records_the_structure_and_the_kernel_numbers() {
    use shellflutter::aero::Flow;
    use shellflutter::nonlinear::*;
    use shellflutter::shell::*;
    let dir = tmpdir("structure-run");
    let study = write(
        &dir,
        "s.toml",
        &backbone("structure = \"donnell\"\naxisymmetric_modes = 3\n"),
    );
    let out = dir.join("out.jsonl");
    run_ok(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--fresh",
    ]);
    let recs = records(&[&out]);
    assert_eq!(recs.len(), 1);
    let r = recs.values().next().unwrap();
    assert_eq!(r["status"], "ok", "{r}");
    assert_eq!(r["structure"], "donnell");
    assert_eq!(r["p_inf"], 0.0);
    let ratio = r["omega_ratio"].as_f64().unwrap();
    let shell = shellflutter::samples::seed_shell();
    let mesh = Mesh::uniform(shell.length, 20).unwrap();
    let sys = StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, 23)
        .unwrap();
    let opts = NonlinearOptions {
        basis: BasisSpec {
            axial_modes: 1,
            axisymmetric_modes: Some(3),
            ..Default::default()
        },
        structure: StructureOptions::donnell(),
        ..Default::default()
    };
    let m = NonlinearModalSystem::new(
        &sys,
        Prestress::default(),
        &Flow::classical(3.0, 8400.0),
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap();
    let kernel = m.frequency_point(0.0, 0.5).unwrap().omega_ratio;
    // serde_json parses without float_roundtrip: 1 ulp.
    assert!(
        (ratio - kernel).abs() <= 4.0 * f64::EPSILON,
        "study {ratio} vs kernel {kernel}"
    );
    assert!(ratio < 1.0, "the seed's (1, 23) mode softens: {ratio}");
    // The linear default writes no `structure` (records as before).
    let study = write(&dir, "l.toml", &backbone(""));
    let out = dir.join("l.jsonl");
    run_ok(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--fresh",
    ]);
    let recs = records(&[&out]);
    assert!(recs.values().next().unwrap().get("structure").is_none());
}
