//! An imperfection in the study file (`[imperfection]`, `grid.imperfection`)
//! read by `lco = "hopf"`: the Hopf points of the coupled companion basis of
//! the perfect and the imperfect shell (docs/imperfections.md, "In a study").
//!
//! - Validation: each mistake of the section is refused before any job runs,
//!   with its key named; the analyses that would compute the perfect shell's
//!   orbits or frequency points refuse the section.
//! - A₀ = 0: the imperfect shell's first Hopf point is the perfect shell's,
//!   bit for bit, and the perfect shell's record is the same with and without
//!   the section.
//! - A₀ = 0.02, 0.04 h of cos 2nθ: the double Hopf point splits, each point's
//!   offset linear in A₀ (ratio 2 ± 0.2 between the two amplitudes, as the
//!   kernel test `the_double_hopf_point_splits_under_an_imperfection` of
//!   tests/nonlinear_imperfection.rs finds on the same shell, mesh and basis).
//!   On 40 elements the split is within 2e-3 of its 640-element value
//!   (docs/imperfections.md, "In a study"); the basis is not converged.
//! - Shipped studies: their plan hashes (the metas of results/reference) and
//!   job ids (their records) are those of the study file as parsed now, so a
//!   study without the section plans exactly as before it existed.

mod study_support;

use std::collections::BTreeSet;

use shellflutter::study::plan::{Plan, Shard};
use shellflutter::study::provenance::plan_hash;
use shellflutter::study::spec::Study;
use study_support::*;

/// The seed shell on 40 elements, n = 23, pm = 0.5, Mach 3, the kernel
/// test's basis (2 axial modes of each of cos/sin nθ and cos/sin 2nθ, 3
/// axisymmetric), p∞ up to 2 psi; `imperfection` is appended (a section, a
/// grid key), `nonlinear` replaces the `[nonlinear]` keys after `model`.
fn hopf_study(name: &str, grid_extra: &str, nonlinear: &str, imperfection: &str) -> String {
    let shell =
        shellflutter::samples::seed_shell_section(["simply-supported", "simply-supported"], 40);
    format!(
        r#"name = "{name}"
analysis = "nonlinear"

{shell}
[flow]
a_inf = 8400.0

[grid]
n = [23]
pm = [0.5]
mach = [3.0]
{grid_extra}

[flutter]
p_inf_max = 2.0

[nonlinear]
model = "coupled"
axial_modes = 2
axisymmetric_modes = 3
{nonlinear}

{imperfection}
"#
    )
}

const HOPF: &str = r#"lco = "hopf""#;
const SHAPE: &str = "[imperfection]\nshapes = [{ k = 46, trig = \"cos\", m = 1, amplitude = 1.0 }]";

fn err(text: &str) -> String {
    match Study::from_toml(text, "t.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_valid_section_parses_with_signed_amplitudes() {
    let text = hopf_study(
        "ok",
        "imperfection = [0.0, 0.5]",
        HOPF,
        "[imperfection]\nshapes = [{ k = 0, m = 2, amplitude = -0.3 }, \
         { k = 23, trig = \"sin\", m = 2, amplitude = -0.1 }, { k = 46, m = 1, amplitude = 1.0 }]",
    );
    let s = Study::from_toml(&text, "t.toml").unwrap();
    let imp = s.imperfection.as_ref().unwrap();
    let got: Vec<(usize, usize, f64)> = imp
        .shapes
        .iter()
        .map(|x| (x.n, x.axial, x.amplitude))
        .collect();
    // m is 1-based in the file, the kernel's axial index 0-based.
    assert_eq!(got, vec![(0, 1, -0.3), (23, 1, -0.1), (46, 0, 1.0)]);
    assert_eq!(s.job_count(), 2);
    assert!(s.nonlinear.hopf);
}

#[test]
fn each_mistake_of_the_section_is_refused_with_its_key() {
    let shape = |body: &str| format!("[imperfection]\nshapes = [{body}]");
    let cases: Vec<(String, &str)> = vec![
        (
            hopf_study("t", "", HOPF, &shape("{ k = 5, m = 1, amplitude = 0.1 }")),
            "imperfection.shapes[0].k = 5: not a family of the basis at n = 23",
        ),
        (
            hopf_study("t", "", HOPF, &shape("{ k = 23, m = 3, amplitude = 0.1 }")),
            "imperfection.shapes[0].m = 3",
        ),
        (
            hopf_study("t", "", HOPF, &shape("{ k = 23, m = 0, amplitude = 0.1 }")),
            "imperfection.shapes[0].m = 0",
        ),
        (
            hopf_study(
                "t",
                "",
                HOPF,
                &shape("{ k = 23, trig = \"tan\", m = 1, amplitude = 0.1 }"),
            ),
            "imperfection.shapes[0].trig = \"tan\"",
        ),
        (
            hopf_study(
                "t",
                "",
                HOPF,
                &shape("{ k = 0, trig = \"sin\", m = 1, amplitude = 0.1 }"),
            ),
            "imperfection.shapes[0].trig = \"sin\": the axisymmetric family",
        ),
        (
            hopf_study("t", "", HOPF, &shape("{ k = 46, m = 1, amplitude = nan }")),
            "imperfection.shapes[0].amplitude = NaN",
        ),
        (
            hopf_study(
                "t",
                "",
                HOPF,
                &shape("{ k = 46, m = 1, amplitude = 0.1 }, { k = 46, m = 1, amplitude = 0.2 }"),
            ),
            "imperfection.shapes[1] = k = 46",
        ),
        (
            hopf_study("t", "", HOPF, "[imperfection]\nshapes = []"),
            "imperfection.shapes = []",
        ),
        (
            hopf_study("t", "imperfection = [0.1]", HOPF, ""),
            "grid.imperfection = [0.1]: scales the amplitudes of an [imperfection] section",
        ),
        (
            hopf_study("t", "imperfection = [-0.1]", HOPF, SHAPE),
            "grid.imperfection = -0.1: must be ≥ 0",
        ),
        (
            hopf_study(
                "t",
                "",
                "lco = \"hopf\"\nstructure = \"sanders-koiter\"",
                SHAPE,
            ),
            "nonlinear.structure = \"sanders-koiter\": an [imperfection] needs Donnell's strains",
        ),
        (
            hopf_study("t", "", "lco = \"continuation\"", SHAPE),
            "imperfection = (present, with lco = \"continuation\")",
        ),
        (
            hopf_study("t", "p_inf = [1.0]", "lco = true", SHAPE),
            "imperfection = (present, with lco = true)",
        ),
        (
            hopf_study("t", "amplitude = [0.5]", "lco = false", SHAPE),
            "imperfection = (present, with lco = false)",
        ),
        (
            hopf_study("t", "p_inf = [1.0]", HOPF, SHAPE),
            "grid.p_inf = [1]: lco = \"hopf\" finds each job's Hopf points",
        ),
        (
            hopf_study("t", "amplitude = [0.5]", "lco = \"continuation\"", ""),
            "grid.amplitude = [0.5]: lco = \"continuation\" continues each branch from its Hopf point",
        ),
    ];
    for (text, want) in &cases {
        let e = err(text);
        assert!(e.contains(want), "expected {want:?} in:\n{e}");
    }
    // Another analysis: named with the section's key.
    let flutter = small_flutter("f", "[23]", "[0.5]", 10, SHAPE);
    let e = err(&flutter);
    assert!(
        e.contains("imperfection = (present, with analysis = \"flutter\")"),
        "{e}"
    );
    // The continuation's refusal says why: it would compute the perfect shell's orbits.
    let e = err(&hopf_study("t", "", "lco = \"continuation\"", SHAPE));
    assert!(e.contains("would compute the perfect shell's"), "{e}");
}

#[test]
fn the_uncoupled_model_has_no_hopf_points_of_its_own() {
    let shell =
        shellflutter::samples::seed_shell_section(["simply-supported", "simply-supported"], 40);
    let text = format!(
        "name = \"t\"\nanalysis = \"nonlinear\"\n{shell}\n[flow]\na_inf = 8400.0\n\n[grid]\nn = [23]\nmach = [3.0]\n\n[nonlinear]\nlco = \"hopf\"\n"
    );
    let e = err(&text);
    assert!(
        e.contains("nonlinear.lco = \"hopf\": the Hopf points are those of the coupled basis"),
        "{e}"
    );
}

fn run_study(dir: &std::path::Path, file: &str, text: &str) -> Vec<serde_json::Value> {
    let study = write(dir, file, text);
    let out = dir.join(format!("{file}.jsonl"));
    run_ok(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut recs: Vec<serde_json::Value> = records(&[&out]).into_values().collect();
    recs.sort_by(|a, b| {
        let key = |r: &serde_json::Value| r["imperfection"].as_f64().unwrap_or(-1.0);
        key(a).total_cmp(&key(b))
    });
    for r in &recs {
        assert_eq!(r["status"], "ok", "{r}");
    }
    recs
}

fn bits(v: &serde_json::Value) -> u64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("not a number: {v}"))
        .to_bits()
}

#[test]
fn the_double_hopf_point_splits_linearly_and_zero_amplitude_is_the_perfect_shell() {
    let dir = tmpdir("imperfection-hopf");
    let perfect = run_study(&dir, "perfect.toml", &hopf_study("perfect", "", HOPF, ""));
    assert_eq!(perfect.len(), 1);
    let p = &perfect[0];
    assert_eq!(p["lco"], "hopf");
    assert!(p.get("imperfect_hopf_p_inf").is_none(), "{p}");
    assert!(p.get("imperfection").is_none(), "{p}");
    let imperfect = run_study(
        &dir,
        "imperfect.toml",
        &hopf_study("imperfect", "imperfection = [0.0, 0.02, 0.04]", HOPF, SHAPE),
    );
    assert_eq!(imperfect.len(), 3);
    let p_c = p["hopf_p_inf"].as_f64().unwrap();
    for r in &imperfect {
        println!(
            "A0/h = {}: perfect Hopf {} psi {} Hz; imperfect {} psi, {} Hz; static max |q|/h {}",
            r["imperfection"],
            r["hopf_p_inf"],
            r["hopf_freq_hz"],
            r["imperfect_hopf_p_inf"],
            r["imperfect_hopf_freq_hz"],
            r["imperfect_static_amplitude"]
        );
        // The perfect shell's fields are the same job's, bit for bit.
        for f in ["hopf_p_inf", "hopf_freq_hz", "p_inf"] {
            assert_eq!(bits(&r[f]), bits(&p[f]), "{f}: {r}");
        }
        assert_eq!(r["basis_size"], p["basis_size"]);
    }
    // A₀ = 0: the imperfect shell is the perfect one.
    let zero = &imperfect[0];
    assert_eq!(zero["imperfection"].as_f64(), Some(0.0));
    assert_eq!(
        bits(&zero["imperfect_hopf_p_inf"][0]),
        bits(&p["hopf_p_inf"])
    );
    assert_eq!(
        bits(&zero["imperfect_hopf_freq_hz"][0]),
        bits(&p["hopf_freq_hz"])
    );
    assert_eq!(zero["imperfect_static_amplitude"].as_f64(), Some(0.0));
    // The double pair: the second point at the first to the bisection's 1e-10.
    let second = zero["imperfect_hopf_p_inf"][1].as_f64().unwrap();
    assert!((second - p_c).abs() < 1e-9 * p_c, "{second} vs {p_c}");
    // A₀ = 0.02, 0.04: split, each offset linear in A₀.
    let offsets: Vec<[f64; 2]> = imperfect[1..]
        .iter()
        .map(|r| {
            let h = &r["imperfect_hopf_p_inf"];
            [
                h[0].as_f64().unwrap() / p_c - 1.0,
                h[1].as_f64().unwrap() / p_c - 1.0,
            ]
        })
        .collect();
    for (r, d) in imperfect[1..].iter().zip(&offsets) {
        assert!(d[1] - d[0] > 1e-4, "no split: {r}");
        assert!(
            r["imperfect_static_amplitude"].as_f64().unwrap() > 0.0,
            "{r}"
        );
    }
    for k in 0..2 {
        let ratio = offsets[1][k] / offsets[0][k];
        println!("offset ratio of Hopf point {k} between A0/h = 0.04 and 0.02: {ratio:.4}");
        assert!((ratio - 2.0).abs() < 0.2, "{ratio}");
    }
}

/// Every shipped study: the plan hash of its file as parsed now is the one
/// its reference output's meta recorded, and every record's id is a job id
/// of its plan now. A study without `[imperfection]` plans as before.
#[test]
fn shipped_studies_keep_their_plan_hashes_and_job_ids() {
    let mut checked = 0;
    for entry in std::fs::read_dir("studies").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let study = Study::from_path(&path).unwrap();
        assert!(study.imperfection.is_none());
        let stem = path.file_stem().unwrap().to_str().unwrap();
        let out = format!("results/reference/{stem}.jsonl");
        let Ok(meta) = std::fs::read_to_string(format!("{out}.meta.json")) else {
            continue;
        };
        let meta: serde_json::Value = serde_json::from_str(&meta).unwrap();
        assert_eq!(
            meta["plan_hash"].as_str().unwrap(),
            plan_hash(&study).to_string(),
            "{stem}"
        );
        let plan = Plan::new(&study, stem).unwrap();
        let ids: BTreeSet<String> = plan.jobs(Shard::ALL).map(|j| j.id.to_string()).collect();
        let recs = records(&[std::path::Path::new(&out)]);
        assert!(!recs.is_empty(), "{stem}");
        for id in recs.keys() {
            assert!(
                ids.contains(id),
                "{stem}: record {id} is no job of the plan now"
            );
        }
        println!(
            "{stem}: plan {} and {} record ids unchanged",
            plan_hash(&study),
            recs.len()
        );
        checked += 1;
    }
    assert!(
        checked >= 8,
        "{checked} shipped studies with a reference output"
    );
}

/// The section and the axis are physics: they enter the plan hash and the job
/// ids (a zero amplitude is another job than no section: its record has more
/// fields), and each shape's amplitude does.
#[test]
fn the_section_and_the_axis_enter_the_plan_hash_and_the_ids() {
    let study = |grid: &str, imperfection: &str| {
        Study::from_toml(&hopf_study("t", grid, HOPF, imperfection), "t.toml").unwrap()
    };
    let ids = |s: &Study| -> Vec<String> {
        Plan::new(s, "t")
            .unwrap()
            .jobs(Shard::ALL)
            .map(|j| j.id.to_string())
            .collect()
    };
    let perfect = study("", "");
    let written = study("", SHAPE);
    let axis = study("imperfection = [0.0, 1.0]", SHAPE);
    let other = study(
        "imperfection = [0.0, 1.0]",
        "[imperfection]\nshapes = [{ k = 46, m = 1, amplitude = 0.5 }]",
    );
    let hashes: BTreeSet<String> = [&perfect, &written, &axis, &other]
        .iter()
        .map(|s| plan_hash(s).to_string())
        .collect();
    assert_eq!(hashes.len(), 4, "{hashes:?}");
    let all: BTreeSet<String> = [&perfect, &written, &axis, &other]
        .iter()
        .flat_map(|s| ids(s))
        .collect();
    assert_eq!(all.len(), 1 + 1 + 2 + 2);
}
