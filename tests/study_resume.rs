//! Crash and resume through the real binary: a run killed with SIGKILL at
//! several points (a modes study at 4, a flutter study at 20 random ones),
//! each time resumed, ends with every job exactly once and the same values
//! as an uninterrupted run; a torn last line is cut; a lock keeps a second
//! run off a file being written, and a dead run's lock (an OS lock, gone
//! with its process) does not stop the next run. Exact comparisons: the
//! records are deterministic, so no tolerance.
//!
//! Kills land by progress, not by time: each run is told to hold every job
//! after the ones it may finish (`SHELLFLUTTER_TEST_HOLD_AFTER_JOBS`), so the
//! line count at the kill is known whatever the machine's load. The only
//! clock here is a hang guard of minutes. The speed of a resume is the
//! bench `resume_scan_100k_lines` (`cargo bench --bench study`), not a test.

mod study_support;

use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use study_support::*;

const HOLD_ENV: &str = "SHELLFLUTTER_TEST_HOLD_AFTER_JOBS";

/// A hang guard, not a speed bound: generous enough for a loaded machine.
const HANG: Duration = Duration::from_secs(300);

/// A run that finishes `jobs` jobs, then holds the others until killed.
fn spawn_held(study: &Path, out: &Path, jobs: usize) -> Child {
    bin()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "2",
        ])
        .env(HOLD_ENV, jobs.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Runs until `out` holds `lines` lines (the run finishes the jobs that
/// take it there and holds the rest), then kills it with SIGKILL and reaps
/// it. After a torn round, also until the run has cut the torn line.
fn kill_at(study: &Path, out: &Path, lines: usize) {
    let torn_tail =
        |out: &Path| std::fs::read(out).is_ok_and(|t| !t.is_empty() && !t.ends_with(b"\n"));
    let before = line_count(out);
    let mut child = spawn_held(study, out, lines.saturating_sub(before));
    let t0 = Instant::now();
    while (line_count(out) < lines || torn_tail(out)) && child.try_wait().unwrap().is_none() {
        assert!(t0.elapsed() < HANG, "run did not progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill(); // SIGKILL on Unix
    child.wait().unwrap();
}

#[test]
fn killed_runs_resume_to_the_uninterrupted_result() {
    let dir = tmpdir("resume");
    let study = write(
        &dir,
        "s.toml",
        &small_modes(
            "resume",
            "{ from = 1, to = 8, step = 1 }",
            "{ from = 0, to = 0.5, count = 6 }",
        ),
    );
    let s = study.to_str().unwrap();
    let reference = dir.join("ref.jsonl");
    run_ok(&["run", s, "--out", reference.to_str().unwrap()]);
    let expected = records(&[&reference]);
    assert_eq!(expected.len(), 48);

    let out = dir.join("out.jsonl");
    let mut seen = Vec::new();
    for (round, lines) in [0usize, 8, 20, 35].into_iter().enumerate() {
        kill_at(&study, &out, lines);
        // A dead run's lock file stays behind and locks nothing.
        let so_far = line_count(&out);
        assert_eq!(so_far, lines, "round {round}: the kill landed by progress");
        seen.push(so_far);
        if round == 2 {
            // A write torn by the kill: half a record, no newline.
            let mut f = std::fs::OpenOptions::new().append(true).open(&out).unwrap();
            std::io::Write::write_all(&mut f, br#"{"id":"0123456789abcdef","analysis":"mo"#)
                .unwrap();
        } else {
            // Every complete line is a record, none twice.
            let got = records(&[&out]);
            assert!(
                got.iter().all(|(id, v)| expected[id] == *v),
                "round {round}"
            );
        }
    }
    assert!(
        seen.windows(2).all(|w| w[0] <= w[1]),
        "progress across kills: {seen:?}"
    );
    assert!(
        *seen.last().unwrap() < 48,
        "the last kill came too late to test anything: {seen:?}"
    );

    let o = run_ok(&["run", s, "--out", out.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(records(&[&out]), expected);
    assert!(err.contains("skipped"), "{err}");

    // Finished: a resume does nothing.
    let before = std::fs::read(&out).unwrap();
    let o = run_ok(&["run", s, "--out", out.to_str().unwrap()]);
    assert!(
        stderr(&o).contains("0 ok, 0 errors, 48 skipped"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&out).unwrap(), before);
    assert!(!dir.join("out.jsonl.lock").exists());

    // --fresh starts over, to the same records.
    let o = run_ok(&["run", s, "--out", out.to_str().unwrap(), "--fresh"]);
    assert!(
        stderr(&o).contains("48 ok, 0 errors, 0 skipped"),
        "{}",
        stderr(&o)
    );
    assert_eq!(records(&[&out]), expected);
}

#[test]
fn a_flutter_run_killed_at_20_random_points_resumes_to_the_uninterrupted_result() {
    let dir = tmpdir("resume-flutter");
    let study = write(
        &dir,
        "s.toml",
        &small_flutter(
            "kill20",
            "{ from = 10, to = 29, step = 1 }",
            "[0.0, 0.5]",
            4,
            "",
        ),
    );
    let s = study.to_str().unwrap();
    let reference = dir.join("ref.jsonl");
    run_ok(&["run", s, "--out", reference.to_str().unwrap()]);
    let expected = records(&[&reference]);
    assert_eq!(expected.len(), 40);
    assert!(expected.values().all(|r| r["analysis"] == "flutter"));

    // 20 distinct kill points (lines on file) in 0..40, in random order of
    // drawing but visited in increasing order; SplitMix64, fixed seed.
    let mut state = 0x0010_c0de_u64;
    let mut next = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let mut points: Vec<usize> = (0..40).collect();
    for i in (1..points.len()).rev() {
        points.swap(i, (next() % (i as u64 + 1)) as usize);
    }
    let mut points: Vec<usize> = points[..20].to_vec();
    points.sort();

    let out = dir.join("out.jsonl");
    let mut torn_rounds = 0;
    for (round, &lines) in points.iter().enumerate() {
        kill_at(&study, &out, lines);
        let on_file = line_count(&out);
        assert_eq!(on_file, lines, "round {round}: the kill landed by progress");
        if next() % 4 == 0 {
            // As if the kill tore a write: half a record, no newline.
            let mut f = std::fs::OpenOptions::new().append(true).open(&out).unwrap();
            std::io::Write::write_all(&mut f, br#"{"id":"0123456789abcdef","plan":"0"#).unwrap();
            torn_rounds += 1;
        } else {
            let got = records(&[&out]);
            assert_eq!(got.len(), on_file, "round {round}: a job twice");
            assert!(
                got.iter().all(|(id, v)| expected[id] == *v),
                "round {round}"
            );
        }
    }
    assert!(torn_rounds > 0 && torn_rounds < 20, "{torn_rounds}");
    let o = run_ok(&["run", s, "--out", out.to_str().unwrap()]);
    assert!(stderr(&o).contains("skipped"), "{}", stderr(&o));
    assert_eq!(records(&[&out]), expected);
    assert!(!dir.join("out.jsonl.lock").exists());
}

#[test]
fn torn_last_line_is_cut_before_appending() {
    let dir = tmpdir("torn");
    let study = write(&dir, "s.toml", &small_modes("torn", "[2, 3, 4]", "[0.0]"));
    let s = study.to_str().unwrap();
    let out = dir.join("out.jsonl");
    run_ok(&["run", s, "--out", out.to_str().unwrap()]);
    let full = records(&[&out]);
    // Keep the first line and half of the second.
    let text = std::fs::read_to_string(&out).unwrap();
    let first_end = text.find('\n').unwrap() + 1;
    std::fs::write(&out, &text[..first_end + 20]).unwrap();
    let o = run_ok(&["run", s, "--out", out.to_str().unwrap()]);
    assert!(stderr(&o).contains("truncated"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2 ok, 0 errors, 1 skipped"),
        "{}",
        stderr(&o)
    );
    assert_eq!(records(&[&out]), full);
}

#[test]
fn a_running_study_locks_its_output() {
    let dir = tmpdir("lock");
    let study = write(
        &dir,
        "s.toml",
        &small_modes("lock", "[2, 3, 4, 5]", "[0.0, 0.5]"),
    );
    let s = study.to_str().unwrap();
    let out = dir.join("out.jsonl");
    // Holding every job: the first run keeps its lock until it is killed.
    let mut first = spawn_held(&study, &out, 0);
    let t0 = Instant::now();
    while !dir.join("out.jsonl.lock").exists() {
        assert!(t0.elapsed() < HANG);
        std::thread::sleep(Duration::from_millis(2));
    }
    let o = run(&["run", s, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("being written by another run"),
        "{}",
        stderr(&o)
    );
    let _ = first.kill();
    first.wait().unwrap();
    assert!(
        dir.join("out.jsonl.lock").exists(),
        "a killed run leaves its lock file (not its lock)"
    );
    run_ok(&["run", s, "--out", out.to_str().unwrap()]);
    assert_eq!(records(&[&out]).len(), 8);
}

#[test]
fn resuming_a_finished_100k_line_file_runs_nothing_and_changes_nothing() {
    use shellflutter::study::{Outcome, Plan, Record, Shard, Study};
    let dir = tmpdir("resume-100k");
    let text = small_modes(
        "big",
        "{ from = 0, to = 99, step = 1 }",
        "{ from = 0, to = 1, count = 1000 }",
    );
    let study_path = write(&dir, "s.toml", &text);
    let study = Study::from_toml(&text, "s.toml").unwrap();
    let plan = Plan::new(&study, "s.toml").unwrap();
    assert_eq!(plan.total(), 100_000);
    // A finished result file, written directly (running 10⁵ jobs would take
    // the suite's whole budget).
    let mut file = Vec::with_capacity(30 << 20);
    for job in plan.jobs(Shard::ALL) {
        let r = Record {
            job,
            analysis: study.analysis,
            model: None,
            mesh: None,
            structure: None,
            outcome: Outcome::Modes(shellflutter::study::record::Modes {
                freqs_hz: (1..=10).map(|k| 100.0 * k as f64 + job.pm).collect(),
                unconverged: vec![],
            }),
        };
        file.extend(r.to_json());
        file.push(b'\n');
    }
    let out = dir.join("big.jsonl");
    std::fs::write(&out, &file).unwrap();
    let o = run_ok(&[
        "run",
        study_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        stderr(&o).contains("0 ok, 0 errors, 100000 skipped"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::metadata(&out).unwrap().len(), file.len() as u64);
}
