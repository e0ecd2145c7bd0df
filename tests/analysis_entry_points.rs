//! The analysis entry points (`study::analysis`) give what the study runner
//! records for the same job, bit for bit: each tiny study here runs through
//! `study::run`, and every record's fields are compared with the one-job
//! `*_of` call at its conditions. The runner and the Python module call the
//! same functions, so the tolerance is zero (f64 compared by bits); any
//! difference would be a second path through the physics.

use std::path::PathBuf;

use serde_json::Value;
use shellflutter::study::analysis::nonlinear::NonlinearSettings;
use shellflutter::study::analysis::{Conditions, ShellModel, flutter, frequency, lco, modes};
use shellflutter::study::{RunOptions, Study, run};

fn run_study(name: &str, text: &str) -> (Study, Vec<Value>) {
    let study = Study::from_toml(text, name).unwrap();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("analysis-entry-points");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join(format!("{name}.jsonl"));
    let opts = RunOptions {
        fresh: true,
        threads: Some(2),
        ..RunOptions::new(&out)
    };
    let summary = run(&study, name, &opts).unwrap();
    assert_eq!(summary.errors, 0, "{}", summary.one_line());
    let records = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (study, records)
}

fn conditions(r: &Value) -> Conditions {
    Conditions {
        n: r["n"].as_u64().unwrap() as usize,
        pm: r["pm"].as_f64().unwrap(),
        px: r["px"].as_f64().unwrap(),
        mach: r["mach"].as_f64(),
        p_inf: None,
        amplitude: r.get("disturbance").unwrap_or(&r["amplitude"]).as_f64(),
    }
}

/// The record's number, as bits (null: `None`).
fn bits(r: &Value, key: &str) -> Option<u64> {
    r[key].as_f64().map(f64::to_bits)
}

fn shell(elements: &str) -> String {
    format!(
        "[shell]\nE = 16.0e6\nnu = 0.35\nh = 0.004\nL = 15.4\nR = 8.0\nrho = 0.000833\n\
         ends = [\"simply-supported\", \"clamped\"]\nelements = {elements}\n"
    )
}

#[test]
fn modes_equal_the_records() {
    let text = format!(
        "name = \"m\"\nanalysis = \"modes\"\n{}\n[grid]\nn = [0, 5, 23]\npm = [0.0, 0.5]\npx = [0.0]\n",
        shell("\"auto\"\nmesh_tolerance = 1e-3")
    );
    let (study, records) = run_study("modes", &text);
    let model = ShellModel::of(&study);
    assert_eq!(records.len(), 6);
    for r in &records {
        let got = modes::modes_of(&model, &conditions(r)).unwrap();
        let want: Vec<f64> = serde_json::from_value(r["freqs_hz"].clone()).unwrap();
        assert_eq!(got.result.freqs_hz, want, "{r}");
        assert_eq!(
            got.mesh.elements as u64,
            r["elements_used"].as_u64().unwrap()
        );
        assert_eq!(got.mesh.error.map(f64::to_bits), bits(r, "mesh_error"));
        assert_eq!(Value::Bool(got.result.converged()), r["converged"]);
    }
}

#[test]
fn flutter_onsets_equal_the_records() {
    let text = format!(
        "name = \"f\"\nanalysis = \"flutter\"\n{}\n[flow]\na_inf = 8400.0\n\
         [grid]\nn = [15, 23]\npm = [0.0, 0.5]\npx = [0.0]\nmach = [3.0]\n\
         [flutter]\nflutter_modes = 8\n",
        shell("20\ndamping_ratio = 0.002")
    );
    let (study, records) = run_study("flutter", &text);
    let model = ShellModel::of(&study);
    let flow = study.flow.unwrap();
    for r in &records {
        let got = flutter::flutter_of(&model, &flow, &conditions(r), &study.flutter).unwrap();
        let f = &got.result;
        assert!(f.p_inf_crit.is_some(), "{r}");
        assert_eq!(f.p_inf_crit.map(f64::to_bits), bits(r, "p_inf_crit"), "{r}");
        assert_eq!(
            f.flutter_freq_hz.map(f64::to_bits),
            bits(r, "flutter_freq_hz")
        );
        let check = f.check.unwrap();
        assert_eq!(
            check.basis_change.map(f64::to_bits),
            bits(r, "basis_change")
        );
        assert_eq!(
            check.p_inf_crit.map(f64::to_bits),
            bits(r, "check_p_inf_crit")
        );
        assert_eq!(Value::Bool(f.converged), r["converged"]);
        let modes: Vec<usize> = serde_json::from_value(r["participating_modes"].clone()).unwrap();
        assert_eq!(f.participating_modes, modes);
    }
}

#[test]
fn frequency_points_and_limit_cycles_equal_the_records() {
    // Uncoupled points at the job's own onset (no p_inf in the grid).
    let text = format!(
        "name = \"p\"\nanalysis = \"nonlinear\"\n{}\n[flow]\na_inf = 8400.0\n\
         [grid]\nn = [23]\npm = [0.5]\npx = [0.0]\nmach = [3.0]\namplitude = [0.5, 1.5]\n",
        shell("20")
    );
    let (study, records) = run_study("points", &text);
    let model = ShellModel::of(&study);
    let settings = NonlinearSettings {
        nonlinear: study.nonlinear,
        flutter: study.flutter,
    };
    let flow = study.flow.unwrap();
    assert_eq!(records.len(), 2);
    for r in &records {
        let got = frequency::frequency_point_of(&model, &flow, &conditions(r), &settings).unwrap();
        let p = &got.result;
        assert_eq!(Some(p.p_inf.to_bits()), bits(r, "p_inf"), "{r}");
        assert_eq!(Some(p.omega_ratio.to_bits()), bits(r, "omega_ratio"), "{r}");
        assert_eq!(
            Some(p.omega_linear_hz.to_bits()),
            bits(r, "omega_linear_hz")
        );
        assert_eq!(Some(p.omega_nl_hz.to_bits()), bits(r, "omega_nl_hz"));
        assert_eq!(
            serde_json::to_value(p.coefficients.unwrap()).unwrap(),
            r["coefficients"]
        );
    }

    // A limit cycle of a 2-mode coupled basis above its onset.
    let text = format!(
        "name = \"l\"\nanalysis = \"nonlinear\"\n{}\n[flow]\na_inf = 8400.0\n\
         [grid]\nn = [23]\npm = [0.5]\npx = [0.0]\nmach = [3.0]\np_inf = [0.2]\n\
         amplitude = [0.05]\n[nonlinear]\nmodel = \"coupled\"\nlco = true\n\
         axial_modes = 2\nstructure = \"linear\"\n",
        shell("20")
    );
    let (study, records) = run_study("lco", &text);
    let model = ShellModel::of(&study);
    let settings = NonlinearSettings {
        nonlinear: study.nonlinear,
        flutter: study.flutter,
    };
    let flow = study.flow.unwrap();
    let r = &records[0];
    let c = Conditions {
        p_inf: r["p_inf"].as_f64(),
        ..conditions(r)
    };
    let got = lco::limit_cycle_of(&model, &flow, &c, &settings).unwrap();
    assert_eq!(
        Some(got.result.amplitude.to_bits()),
        bits(r, "lco_amplitude"),
        "{r}"
    );
    assert_eq!(
        Some(got.result.freq_hz.to_bits()),
        bits(r, "lco_freq_hz"),
        "{r}"
    );
    assert_eq!(Some(got.result.periods.to_bits()), bits(r, "lco_periods"));
}
