//! Which structure a nonlinear study takes when `[nonlinear] structure` is not
//! given ("make the validated one the default for limit
//! cycles"): `donnell` for limit cycles (`lco = true` or `"continuation"`),
//! `linear` for everything else (frequency–amplitude studies such as seed
//! Fig. 3/4), with the default RK4 step of that structure
//! (`nonlinear::default_steps_per_period`: 150 steps per shortest period with a
//! nonlinear structure and its default quasi-static start, 700 from the
//! lead-only start, 100 with the linear structure).
//!
//! Sources: docs/analyses.md "Geometric nonlinearity of the structure" and the shipped
//! reference outputs. Tolerance: exact for enum values, step counts, plan
//! hashes, ids, strings and flags; numbers of the records within 1e-9
//! relative of `results/reference/` (the same code path, but kernel speed work
//! on the eigen path moves the basis at round-off, ~1e-12, between
//! regenerations of the reference files).

mod study_support;

use shellflutter::nonlinear::StructureModel;
use shellflutter::samples::seed_shell_section;
use shellflutter::study::Study;
use study_support::*;

fn nonlinear_study(nonlinear: &str) -> String {
    format!(
        "name = \"d\"\nanalysis = \"nonlinear\"\n\n{}\n[flow]\na_inf = 8400.0\n\n[grid]\nn = [23]\npm = [0.5]\nmach = [3.0]\n{}\n[nonlinear]\nmodel = \"coupled\"\n{nonlinear}\n",
        seed_shell_section(["simply-supported", "simply-supported"], 20),
        if nonlinear.contains("continuation") {
            ""
        } else {
            "p_inf = [1.5]\namplitude = [0.5]\n"
        },
    )
}

fn parsed(nonlinear: &str) -> (StructureModel, usize) {
    let s = Study::from_toml(&nonlinear_study(nonlinear), "d.toml").unwrap();
    (s.nonlinear.structure, s.nonlinear.steps_per_period)
}

#[test]
fn limit_cycles_default_to_donnell_and_frequency_studies_to_linear() {
    assert_eq!(parsed("lco = true"), (StructureModel::Donnell, 150));
    assert_eq!(
        parsed("lco = \"continuation\""),
        (StructureModel::Donnell, 150)
    );
    assert_eq!(
        parsed("structure = \"donnell\"\nstart = \"lead-only\""),
        (StructureModel::Donnell, 700)
    );
    let start = |nl: &str| {
        Study::from_toml(&nonlinear_study(nl), "d.toml")
            .unwrap()
            .nonlinear
            .start
    };
    assert_eq!(
        start("structure = \"donnell\""),
        shellflutter::nonlinear::Start::QuasiStatic
    );
    assert_eq!(start(""), shellflutter::nonlinear::Start::LeadOnly);
    assert_eq!(parsed(""), (StructureModel::Linear, 100));
    assert_eq!(parsed("lco = false"), (StructureModel::Linear, 100));
    // The default is the explicit donnell: the same plan (physics hash).
    let plan = |nl: &str| {
        let dir = tmpdir(&format!("structure-default-{}", nl.len()));
        let p = write(&dir, "s.toml", &nonlinear_study(nl));
        let out = stdout(&run_ok(&["plan", p.to_str().unwrap()]));
        out.lines()
            .find(|l| l.starts_with("plan:"))
            .unwrap()
            .to_string()
    };
    assert_eq!(
        plan("lco = true"),
        plan("lco = true\nstructure = \"donnell\"")
    );
    assert_ne!(
        plan("lco = true"),
        plan("lco = true\nstructure = \"linear\"")
    );
    // A given step is kept with either structure.
    assert_eq!(
        parsed("lco = true\nsteps_per_period = 250"),
        (StructureModel::Donnell, 250)
    );
}

/// The shipped limit-cycle study of the linear structure says so explicitly
/// and still writes its reference records (every run diverges: the piston
/// terms alone do not bound the motion).
#[test]
fn explicit_linear_structure_with_lco_still_works() {
    assert_eq!(
        parsed("lco = true\nstructure = \"linear\""),
        (StructureModel::Linear, 100)
    );
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let study = root.join("studies/olson-fung-nonlinear-lco.toml");
    let s = Study::from_path(&study).unwrap();
    assert!(s.nonlinear.lco);
    assert_eq!(s.nonlinear.structure, StructureModel::Linear);
    let dir = tmpdir("structure-default-linear-lco");
    let out = dir.join("lco.jsonl");
    run_ok(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let reference = root.join("results/reference/olson-fung-nonlinear-lco.jsonl");
    let (got, want) = (records(&[&out]), records(&[&reference]));
    assert_eq!(got.len(), 6);
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>()
    );
    for (id, r) in &got {
        same_record(r, &want[id], id);
    }
    assert!(
        got.values().all(|r| r["lco_status"] == "diverged"),
        "linear structure: every run diverges"
    );
}
