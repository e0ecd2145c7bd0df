//! OS locks and interruption through the real binary:
//! - two runs started together on one output: exactly one writes, the other
//!   exits 1 naming the lock; a writer killed with SIGKILL leaves its lock
//!   free at once (the OS drops an flock with its process);
//! - SIGINT and SIGTERM: the jobs in flight finish and are written, the
//!   file is synced, the lock released, `interrupted: N done, M left; rerun
//!   the same command to resume` is printed and the exit code is 130 or 143;
//!   a second signal drops the jobs in flight; a rerun completes the study
//!   to the records of an uninterrupted run.
//!
//! Exact checks (counts, codes, records equal): no tolerance. The children
//! are started through `env --default-signal=INT` (coreutils): a test run
//! in the background of a non-interactive shell inherits SIGINT ignored,
//! and the binary keeps an ignored SIGINT ignored.

mod study_support;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use study_support::*;

const DELAY_ENV: &str = "SHELLFLUTTER_TEST_JOB_DELAY_MS";

fn spawn_slow(study: &Path, out: &Path, delay_ms: u64) -> Child {
    Command::new("env")
        .arg("--default-signal=INT")
        .arg(env!("CARGO_BIN_EXE_shellflutter"))
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "2",
        ])
        .env(DELAY_ENV, delay_ms.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn wait_for(what: &str, timeout: Duration, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) on our own child's pid.
    let r = unsafe { libc::kill(child.id() as i32, sig) };
    assert_eq!(r, 0, "kill");
}

fn finish(child: Child) -> (Option<i32>, String) {
    let o = child.wait_with_output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The numbers of `interrupted: N done, M left; ...`.
fn interrupted_line(err: &str) -> (usize, usize) {
    let line = err
        .lines()
        .find(|l| l.starts_with("interrupted: "))
        .unwrap_or_else(|| panic!("no interrupted line in {err:?}"));
    assert!(
        line.ends_with(" left; rerun the same command to resume"),
        "{line}"
    );
    let words: Vec<&str> = line.split_whitespace().collect();
    (words[1].parse().unwrap(), words[3].parse().unwrap())
}

fn study(dir: &Path, name: &str) -> std::path::PathBuf {
    write(
        dir,
        "s.toml",
        &small_modes(name, "[2, 3, 4, 5, 6, 7]", "[0.0, 0.25, 0.5, 0.75]"),
    )
}

#[test]
fn two_writers_started_together_one_is_refused_naming_the_lock() {
    let dir = tmpdir("lock-two");
    let s = study(&dir, "two");
    let out = dir.join("out.jsonl");
    // 24 jobs of 150 ms on 2 threads: the first writer holds the lock for
    // ~2 s, far longer than the second takes to start even on a loaded machine.
    let a = spawn_slow(&s, &out, 150);
    let b = spawn_slow(&s, &out, 150);
    let (ca, ea) = finish(a);
    let (cb, eb) = finish(b);
    let mut codes = [ca, cb];
    codes.sort();
    assert_eq!(codes, [Some(0), Some(1)], "{ea}\n{eb}");
    let refused = if ca == Some(1) { &ea } else { &eb };
    assert!(
        refused.contains("being written by another run")
            && refused.contains("out.jsonl.lock")
            && refused.contains("pid "),
        "{refused}"
    );
    assert_eq!(records(&[&out]).len(), 24);
    assert!(!dir.join("out.jsonl.lock").exists());
}

#[test]
fn a_killed_writers_lock_is_free_at_once() {
    let dir = tmpdir("lock-killed");
    let s = study(&dir, "killed");
    let out = dir.join("out.jsonl");
    let mut a = spawn_slow(&s, &out, 50);
    wait_for("a first record", Duration::from_secs(20), || {
        line_count(&out) >= 1
    });
    a.kill().unwrap(); // SIGKILL
    a.wait().unwrap();
    let lock = dir.join("out.jsonl.lock");
    assert!(lock.exists(), "a killed run cannot remove its lock file");
    let text = std::fs::read_to_string(&lock).unwrap();
    assert!(
        text.starts_with(&format!("pid {} on host ", a.id())),
        "{text}"
    );
    // No waiting, no stale-lock rule: the next run takes it right away.
    let t0 = Instant::now();
    let o = run_ok(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(t0.elapsed() < Duration::from_secs(5));
    assert!(stderr(&o).contains("skipped"), "{}", stderr(&o));
    assert_eq!(records(&[&out]).len(), 24);
    assert!(!lock.exists());
}

fn interrupt_once(sig: i32, code: i32, tag: &str) {
    let dir = tmpdir(tag);
    let s = study(&dir, tag);
    let reference = dir.join("ref.jsonl");
    run_ok(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        reference.to_str().unwrap(),
    ]);
    let expected = records(&[&reference]);

    let out = dir.join("out.jsonl");
    // 300 ms per job on 2 threads: two jobs are in flight when the signal comes.
    let child = spawn_slow(&s, &out, 300);
    wait_for("two records", Duration::from_secs(30), || {
        line_count(&out) >= 2
    });
    let at_signal = line_count(&out);
    let t0 = Instant::now();
    signal(&child, sig);
    let (status, err) = finish(child);
    assert_eq!(status, Some(code), "{err}");
    // The jobs in flight were finished (and written), no new one taken: at
    // most the two in flight, and one that may have ended between reading
    // the count and the signal.
    let after = line_count(&out);
    assert!(
        after > at_signal && after <= at_signal + 3,
        "{at_signal} -> {after}: {err}"
    );
    assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
    let (done, left) = interrupted_line(&err);
    assert_eq!((done, done + left), (after, 24), "{err}");
    assert!(!err.contains("dropped"), "{err}");
    let name = if sig == libc::SIGINT {
        "SIGINT"
    } else {
        "SIGTERM"
    };
    assert!(
        err.contains(&format!(
            "{name}: taking no more jobs, finishing those in flight"
        )),
        "{err}"
    );
    assert!(!dir.join("out.jsonl.lock").exists(), "lock released");
    let got = records(&[&out]);
    assert!(got.iter().all(|(id, v)| expected[id] == *v));

    let o = run_ok(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(
        stderr(&o).contains(&format!("{} ok, 0 errors, {} skipped", 24 - after, after)),
        "{}",
        stderr(&o)
    );
    assert_eq!(records(&[&out]), expected);
}

#[test]
fn sigint_finishes_the_jobs_in_flight_and_exits_130() {
    interrupt_once(libc::SIGINT, 130, "sigint");
}

#[test]
fn sigterm_finishes_the_jobs_in_flight_and_exits_143() {
    interrupt_once(libc::SIGTERM, 143, "sigterm");
}

#[test]
fn a_second_signal_drops_the_jobs_in_flight() {
    let dir = tmpdir("sigint-twice");
    let s = study(&dir, "twice");
    let out = dir.join("out.jsonl");
    // Jobs of 20 s: only dropping them ends the run in time.
    let child = spawn_slow(&s, &out, 20_000);
    let meta = dir.join("out.jsonl.meta.json");
    wait_for("the run to start", Duration::from_secs(20), || {
        meta.exists()
    });
    std::thread::sleep(Duration::from_millis(200));
    let t0 = Instant::now();
    signal(&child, libc::SIGINT);
    std::thread::sleep(Duration::from_millis(100));
    signal(&child, libc::SIGTERM);
    let (status, err) = finish(child);
    assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
    // The first signal sets the code.
    assert_eq!(status, Some(130), "{err}");
    assert!(err.contains("jobs in flight were dropped"), "{err}");
    assert_eq!(interrupted_line(&err), (0, 24), "{err}");
    assert!(!dir.join("out.jsonl.lock").exists(), "lock released");
    assert_eq!(line_count(&out), 0);
    // And the same command resumes (here: runs everything).
    run_ok(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(records(&[&out]).len(), 24);
}

#[test]
fn an_ignored_sigint_stays_ignored() {
    use std::os::unix::process::CommandExt;
    let dir = tmpdir("sigint-ignored");
    let s = study(&dir, "ignored");
    let out = dir.join("out.jsonl");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_shellflutter"));
    cmd.args(["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .env(DELAY_ENV, "20")
        .stderr(Stdio::piped());
    // SAFETY: signal(2) between fork and exec, as a shell does for a
    // background job.
    unsafe {
        cmd.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_IGN);
            Ok(())
        });
    }
    let child = cmd.spawn().unwrap();
    wait_for("a first record", Duration::from_secs(20), || {
        line_count(&out) >= 1
    });
    signal(&child, libc::SIGINT);
    let (status, err) = finish(child);
    assert_eq!(status, Some(0), "{err}");
    assert!(!err.contains("interrupted"), "{err}");
    assert_eq!(records(&[&out]).len(), 24);
}
