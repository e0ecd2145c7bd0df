//! A job that fails records `status = "error"` with the kernel's message,
//! the other jobs still run, and the run exits 0 (SPEC §3).

mod study_support;

use study_support::*;

#[test]
fn failing_jobs_are_recorded_and_the_study_goes_on() {
    let dir = tmpdir("job-failures");
    // External pressure of 100 psi buckles the thin shell at n = 3; the
    // unpressurised jobs are fine.
    let study = write(
        &dir,
        "s.toml",
        &small_modes("failures", "[3, 4]", "[0.0, -100.0]"),
    );
    let out = dir.join("out.jsonl");
    let o = run_ok(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    let recs = records(&[&out]);
    assert_eq!(recs.len(), 4);
    let failed: Vec<_> = recs.values().filter(|v| v["status"] == "error").collect();
    assert!(!failed.is_empty(), "{recs:?}");
    assert!(
        err.contains(&shellflutter::study::counted(
            failed.len() as u64,
            "error",
            "errors"
        )),
        "{err}"
    );
    for v in &failed {
        assert_eq!(v["pm"], -100.0);
        let msg = v["error"].as_str().unwrap();
        assert!(msg.contains("buckled"), "{msg}");
        assert!(v.get("freqs_hz").is_none());
    }
    for v in recs.values().filter(|v| v["pm"] == 0.0) {
        assert_eq!(v["status"], "ok");
    }
    let md = stdout(&run_ok(&["table", out.to_str().unwrap()]));
    assert!(
        md.contains("error: the prestressed shell is unstable"),
        "{md}"
    );
}

#[test]
fn flutter_jobs_report_through_the_record() {
    // Until the flutter kernel is wired, every job says so in its record;
    // once it is, every job is ok (or has a message). Either way: exit 0,
    // one line per job with the SPEC fields.
    let dir = tmpdir("flutter-records");
    let out = dir.join("f.jsonl");
    run_ok(&[
        "run",
        "studies/olson-fung-flutter.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    let recs = records(&[&out]);
    assert_eq!(recs.len(), 52);
    for v in recs.values() {
        assert_eq!(v["analysis"], "flutter");
        assert_eq!(v["mach"], 3.0);
        match v["status"].as_str().unwrap() {
            "ok" => assert!(v.get("p_inf_crit").is_some() && v.get("flutter_freq_hz").is_some()),
            "error" => assert!(!v["error"].as_str().unwrap().is_empty()),
            s => panic!("status {s}"),
        }
    }
}
