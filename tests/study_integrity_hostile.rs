//! Results that hold against a careless or hostile neighbour, through the
//! binary: each test reproduces a way an earlier version lost, faked or hid
//! results when someone else could write beside them (a forged record of a
//! point outside the grid, a meta edited or damaged, shards copied back
//! without their metas, a file cut under a running writer, a closed stderr,
//! links planted at side-file names, a huge forced plan, aliases of an
//! output). Timing is never asserted: the waits are for progress (a line on
//! file), with bounds generous enough for a loaded machine.
//!
//! `SHELLFLUTTER_TEST_BIN` runs them against another build (an older one,
//! to see each failure again).

mod study_support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use shellflutter::study::collector::{lock_path, rejected_path};
use shellflutter::study::provenance::meta_path;
use study_support::{
    HOLD_ENV, HeldRun, line_count, lines_of, small_modes, sorted_lines, stderr, stdout, tmpdir,
    write,
};

fn bin() -> Command {
    Command::new(
        std::env::var("SHELLFLUTTER_TEST_BIN")
            .unwrap_or_else(|_| env!("CARGO_BIN_EXE_shellflutter").to_string()),
    )
}

fn go(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

fn go_ok(args: &[&str]) -> Output {
    let o = go(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    o
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

const GRID_N: &str = "[1, 2, 3, 4]";
const GRID_PM: &str = "[0.0, 0.5]";

/// A modes study of 8 jobs, run once into `ref.jsonl`: (study, reference).
fn study_and_reference(dir: &Path) -> (PathBuf, PathBuf) {
    let study = write(dir, "s.toml", &small_modes("hostile", GRID_N, GRID_PM));
    let reference = dir.join("ref.jsonl");
    go_ok(&["run", p(&study), "--out", p(&reference)]);
    (study, reference)
}

/// `out` holding `lines`, beside a copy of the reference's meta.
fn setup(reference: &Path, out: &Path, lines: &[String]) {
    std::fs::write(out, lines.join("\n") + "\n").unwrap();
    std::fs::copy(meta_path(reference), meta_path(out)).unwrap();
    let _ = std::fs::remove_file(rejected_path(out));
}

/// A record line with `edit` applied to its fields and its seal recomputed
/// (the writer's field order kept: `serde_json` here keeps it only sorted,
/// so the line is rebuilt field by field).
fn forge(line: &str, edit: impl FnOnce(&mut serde_json::Map<String, serde_json::Value>)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(line).unwrap();
    let m = v.as_object_mut().unwrap();
    m.remove("check");
    edit(m);
    let mut text = format!("{{\"id\":{}", m["id"]);
    for (k, x) in m.iter().filter(|(k, _)| *k != "id") {
        text.push_str(&format!(",{}:{x}", serde_json::to_string(k).unwrap()));
    }
    text.push('}');
    String::from_utf8(shellflutter::study::line::seal(text.into_bytes())).unwrap()
}

/// The id this study's plan gives a modes job (n, pm, px = 0).
fn plan_id(n: usize, pm: f64) -> String {
    let text = small_modes("hostile", GRID_N, GRID_PM);
    let study = shellflutter::study::Study::from_toml(&text, "s.toml").unwrap();
    let plan = shellflutter::study::Plan::new(&study, "s.toml").unwrap();
    plan.job_id_for(&shellflutter::study::GridPoint::new(n, pm, 0.0))
        .to_string()
}

#[test]
fn a_forged_record_of_a_point_outside_the_grid_is_no_job() {
    // pm = 0.25 is not on the grid [0, 0.5]; relabelled with this plan's
    // hash and the id its parameters hash to, sealed anew, it replaced a
    // real job: `table --require-complete` said complete and showed a
    // "pm = 0.25" section, `run` skipped it.
    let dir = tmpdir("hostile-outside-grid");
    let (study, reference) = study_and_reference(&dir);
    let good = lines_of(&reference);
    let forged = forge(&good[0], |m| {
        m.insert("pm".into(), 0.25.into());
        m.insert(
            "id".into(),
            plan_id(m["n"].as_u64().unwrap() as usize, 0.25).into(),
        );
    });
    let out = dir.join("out.jsonl");
    let mut lines = good.clone();
    lines[1] = forged.clone();
    setup(&reference, &out, &lines);

    let o = go(&["table", p(&out), "--require-complete"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no point of this plan's grid") && stderr(&o).contains("pm = 0.25"),
        "{}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains("incomplete: 7 of 8 jobs"),
        "{}",
        stderr(&o)
    );
    let o = go(&["table", p(&out), "--format", "csv"]);
    assert!(!stdout(&o).contains(",0.25,"), "{}", stdout(&o));

    // `run` moves it aside and runs the job it stood in for.
    let o = go_ok(&["run", p(&study), "--out", p(&out)]);
    assert!(
        stderr(&o).contains("no point of this plan's grid"),
        "{}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains("1 ok, 0 errors, 7 skipped"),
        "{}",
        stderr(&o)
    );
    assert_eq!(sorted_lines(&out), sorted_lines(&reference));
    assert_eq!(
        std::fs::read_to_string(rejected_path(&out)).unwrap(),
        forged + "\n"
    );

    // A record of the same job under another analysis is named as such, not
    // as "the parameters of job X, not of its id X".
    let other = forge(&good[2], |m| {
        m.insert("analysis".into(), "flutter".into());
    });
    let mut lines = good.clone();
    lines[2] = other;
    setup(&reference, &out, &lines);
    let o = go_ok(&["run", p(&study), "--out", p(&out)]);
    let err = stderr(&o);
    assert!(err.contains("a record of analysis \"flutter\""), "{err}");
    assert!(!err.contains("its parameters are those of job"), "{err}");
}

#[test]
fn sealed_lines_cannot_be_switched_off_by_hand() {
    // `sealed_lines: false` in the meta switched the seal check off: an
    // edited line with its `check` deleted resumed as done ("8 skipped").
    let dir = tmpdir("hostile-sealed-flag");
    let (study, reference) = study_and_reference(&dir);
    let good = lines_of(&reference);
    let out = dir.join("out.jsonl");
    let edited = {
        let mut v: serde_json::Value = serde_json::from_str(&good[0]).unwrap();
        v.as_object_mut().unwrap().remove("check");
        v["freqs_hz"][0] = 1.0.into();
        v.to_string()
    };
    let mut lines = good.clone();
    lines[0] = edited.clone();
    setup(&reference, &out, &lines);
    let meta_text = std::fs::read_to_string(meta_path(&out)).unwrap();
    assert!(meta_text.contains("\"sealed_lines\": true"), "{meta_text}");
    let flipped = meta_text.replace("\"sealed_lines\": true", "\"sealed_lines\": false");
    std::fs::write(meta_path(&out), &flipped).unwrap();
    let o = go(&["run", p(&study), "--out", p(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("was changed after it was written")
            && stderr(&o).contains("sealed_lines = false"),
        "{}",
        stderr(&o)
    );
    assert_eq!(lines_of(&out), lines, "refused untouched");
    let o = go(&["table", p(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));

    // The meta's own check removed as well (as a meta of an older version
    // reads): a file whose lines are sealed is still read as sealed.
    let legacy: String = flipped
        .lines()
        .filter(|l| !l.trim_start().starts_with("\"check\""))
        .collect::<Vec<_>>()
        .join("\n")
        .replace("\"sealed_lines\": false,", "\"sealed_lines\": false");
    std::fs::write(meta_path(&out), &legacy).unwrap();
    let o = go(&["table", p(&out)]);
    assert!(
        stderr(&o).contains("line 1: its \"check\""),
        "{}",
        stderr(&o)
    );
    let o = go_ok(&["run", p(&study), "--out", p(&out)]);
    assert!(
        stderr(&o).contains("1 ok, 0 errors, 7 skipped"),
        "{}",
        stderr(&o)
    );
    assert_eq!(sorted_lines(&out), sorted_lines(&reference));
    assert_eq!(
        std::fs::read_to_string(rejected_path(&out)).unwrap(),
        edited + "\n"
    );
}

#[test]
fn a_corrupt_meta_is_an_error_naming_the_fault_never_a_missing_one() {
    // Each was taken for a missing meta: `table` said "no meta file beside
    // the results", `run` "had no meta (an older shellflutter wrote it)",
    // rewrote it with `sealed_lines: false` and dropped its runs.
    let dir = tmpdir("hostile-corrupt-meta");
    let (study, reference) = study_and_reference(&dir);
    let good_meta = std::fs::read_to_string(meta_path(&reference)).unwrap();
    let out = dir.join("out.jsonl");
    let first_key = good_meta.find("\"format\"").unwrap();
    let damages: Vec<(&str, String, &str)> = vec![
        (
            "a trailing byte",
            format!("{good_meta}x"),
            "trailing characters",
        ),
        (
            "truncated",
            good_meta[..good_meta.len() / 2].to_string(),
            "EOF while parsing",
        ),
        ("empty", String::new(), "the file is empty"),
        ("a BOM", format!("\u{feff}{good_meta}"), "expected value"),
        ("null", "null".to_string(), "invalid type: null"),
        (
            "a duplicate key",
            format!(
                "{}\"format\": \"shellflutter-meta-1\",\n  {}",
                &good_meta[..first_key],
                &good_meta[first_key..]
            ),
            "duplicate field `format`",
        ),
    ];
    for (what, text, fault) in damages {
        setup(&reference, &out, &lines_of(&reference));
        std::fs::write(meta_path(&out), &text).unwrap();
        for args in [
            vec!["run", p(&study), "--out", p(&out)],
            vec!["table", p(&out)],
            vec!["table", p(&out), "--require-complete"],
        ] {
            let o = go(&args);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{what}, {args:?}: {err}");
            assert!(
                err.contains(&format!(
                    "{} is not a readable meta",
                    meta_path(&out).display()
                )) && err.contains(fault),
                "{what}, {args:?}: {err}"
            );
            assert!(
                !err.contains("no meta") && !err.contains("older"),
                "{what}: {err}"
            );
            assert_eq!(
                std::fs::read_to_string(meta_path(&out)).unwrap(),
                text,
                "{what}"
            );
        }
    }
    // A truly absent meta of an older version's file is still read the old
    // way (its unsealed lines adopted).
    let old_lines: Vec<String> = lines_of(&reference)
        .iter()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            let m = v.as_object_mut().unwrap();
            m.remove("check");
            m.remove("plan");
            v.to_string()
        })
        .collect();
    std::fs::write(&out, old_lines.join("\n") + "\n").unwrap();
    std::fs::remove_file(meta_path(&out)).unwrap();
    let o = go_ok(&["run", p(&study), "--out", p(&out)]);
    assert!(
        stderr(&o).contains("an older shellflutter wrote it"),
        "{}",
        stderr(&o)
    );
    assert!(
        stderr(&o).contains("0 ok, 0 errors, 8 skipped"),
        "{}",
        stderr(&o)
    );

    // Sealed lines without a meta: not an older version's file; rebuilt,
    // and its lines stay sealed.
    setup(&reference, &out, &lines_of(&reference));
    std::fs::remove_file(meta_path(&out)).unwrap();
    let o = go_ok(&["run", p(&study), "--out", p(&out)]);
    let err = stderr(&o);
    assert!(!err.contains("older shellflutter"), "{err}");
    assert!(
        err.contains("had no meta beside it, though its lines are sealed"),
        "{err}"
    );
    let meta = std::fs::read_to_string(meta_path(&out)).unwrap();
    assert!(meta.contains("\"sealed_lines\": true"), "{meta}");
}

#[test]
fn without_a_meta_completeness_is_unknown() {
    // `head -5 a.jsonl > c.jsonl; table --require-complete c.jsonl` exited 0
    // with 5 of 8 jobs: shard files copied back without their metas.
    let dir = tmpdir("hostile-no-meta");
    let (_, reference) = study_and_reference(&dir);
    let c = dir.join("c.jsonl");
    std::fs::write(&c, lines_of(&reference)[..5].join("\n") + "\n").unwrap();
    let o = go(&["table", p(&c), "--require-complete"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("completeness unknown (no meta)"),
        "{}",
        stderr(&o)
    );
    let o = go_ok(&["table", p(&c)]);
    assert!(
        stdout(&o).contains("completeness unknown (no meta)"),
        "{}",
        stdout(&o)
    );
    assert!(
        stderr(&o).contains("completeness unknown (no meta)"),
        "{}",
        stderr(&o)
    );
    assert!(
        !stderr(&o).contains("critical n"),
        "a modes table: {}",
        stderr(&o)
    );
    // With its meta it is complete.
    go_ok(&["table", p(&reference), "--require-complete"]);
}

/// The hold hook (`HOLD_ENV`) keeps the run writing when the test acts,
/// however loaded the machine; a build without the hook falls back on this
/// job delay.
const DELAY_ENV: &str = "SHELLFLUTTER_TEST_JOB_DELAY_MS";

#[test]
fn an_output_cut_under_a_running_writer_stops_the_run() {
    // `: > out.jsonl` (logrotate's copytruncate) part-way: the run exited 0,
    // "52 ok", and the file held its last lines after a hole of NUL bytes.
    let dir = tmpdir("hostile-cut");
    let study = write(
        &dir,
        "s.toml",
        &small_modes("cut", "{ from = 1, to = 20, step = 1 }", GRID_PM),
    );
    let out = dir.join("out.jsonl");
    // Five jobs written, the sixth held until SIGTERM: the run writes after
    // the cut whatever the machine's load.
    let mut cmd = bin();
    cmd.args(["run", p(&study), "--out", p(&out), "--threads", "1"])
        .env(DELAY_ENV, "40")
        .env(HOLD_ENV, "5")
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let mut run = HeldRun::of(cmd);
    run.wait_until("5 records on file", |_| line_count(&out) >= 5);
    let before = line_count(&out);
    std::fs::OpenOptions::new()
        .write(true)
        .open(&out)
        .unwrap()
        .set_len(0)
        .unwrap();
    run.signal(libc::SIGTERM);
    let (code, err) = run.end();
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("was cut while this run was writing it"),
        "{err}"
    );
    let lost: u64 = err
        .split(" records it held are no longer in it")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no count in {err}"));
    assert!(
        lost as usize >= before,
        "{lost} lost, {before} were on file: {err}"
    );
    let bytes = std::fs::read(&out).unwrap();
    assert!(!bytes.contains(&0), "no hole of NUL bytes");
}

/// A pipe whose reading end is closed: writes to it fail with EPIPE.
fn closed_pipe() -> Stdio {
    use std::os::fd::FromRawFd;
    let mut fds = [0; 2];
    // SAFETY: pipe(2) into a local array; the read end is closed at once,
    // the write end handed to Stdio, which owns it.
    unsafe {
        assert_eq!(libc::pipe(fds.as_mut_ptr()), 0);
        libc::close(fds[0]);
        Stdio::from(std::os::fd::OwnedFd::from_raw_fd(fds[1]))
    }
}

#[test]
fn a_closed_stderr_never_changes_the_exit_code() {
    // `run … 2>&1 | true` exited 101 (a panic on EPIPE) after writing every
    // record; with stderr closed, SIGTERM gave 101, not 143.
    let dir = tmpdir("hostile-epipe");
    let (study, reference) = study_and_reference(&dir);
    let out = dir.join("out.jsonl");
    let status = bin()
        .args(["run", p(&study), "--out", p(&out)])
        .stderr(closed_pipe())
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(0));
    assert_eq!(sorted_lines(&out), sorted_lines(&reference));
    // The notes of a resume that moves a line aside, and `table`, too.
    let mut lines = lines_of(&reference);
    lines.push(lines[0].clone());
    setup(&reference, &out, &lines);
    let status = bin()
        .args(["run", p(&study), "--out", p(&out)])
        .stderr(closed_pipe())
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(0));
    let status = bin()
        .args(["table", p(&out)])
        .stdout(closed_pipe())
        .stderr(closed_pipe())
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(0), "the reader left: nothing failed");
    // An error still exits 2 with stderr closed.
    let status = bin()
        .args(["run", p(&dir.join("missing.toml"))])
        .stderr(closed_pipe())
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(2));

    let slow = write(
        &dir,
        "slow.toml",
        &small_modes("slow", "{ from = 1, to = 30, step = 1 }", GRID_PM),
    );
    let out = dir.join("slow.jsonl");
    let mut cmd = bin();
    cmd.args(["run", p(&slow), "--out", p(&out), "--threads", "1"])
        .env(DELAY_ENV, "50")
        .env(HOLD_ENV, "1")
        .stdout(Stdio::null())
        .stderr(closed_pipe());
    let mut run = HeldRun::of(cmd);
    run.wait_until("a record on file", |_| line_count(&out) >= 1);
    run.signal(libc::SIGTERM);
    let (code, _) = run.end();
    assert_eq!(code, Some(143));
}

#[test]
fn links_and_odd_files_at_side_file_names_are_refused_and_left_alone() {
    // `ln -s victim.toml s.jsonl.lock`: the study file became the lock's
    // text and the link was deleted; `ln -s victim2.toml s.jsonl.rejected`:
    // rejected lines were appended to the study file.
    let dir = tmpdir("hostile-links");
    let (study, reference) = study_and_reference(&dir);
    let victim = write(&dir, "victim.toml", "# someone's study\n");
    let out = dir.join("s.jsonl");
    let check_refused = |o: &Output, side: &Path, what: &str| {
        assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
        assert!(
            stderr(o).contains(&format!("refusing to use {}: it is {what}", side.display())),
            "{}",
            stderr(o)
        );
        assert_eq!(
            std::fs::read_to_string(&victim).unwrap(),
            "# someone's study\n"
        );
    };

    std::os::unix::fs::symlink(&victim, lock_path(&out)).unwrap();
    let o = go(&["run", p(&study), "--out", p(&out)]);
    check_refused(&o, &lock_path(&out), "a symbolic link");
    assert!(
        std::fs::symlink_metadata(lock_path(&out))
            .unwrap()
            .is_symlink(),
        "left alone"
    );
    std::fs::remove_file(lock_path(&out)).unwrap();

    std::fs::create_dir(lock_path(&out)).unwrap();
    let o = go(&["run", p(&study), "--out", p(&out)]);
    check_refused(&o, &lock_path(&out), "a directory");
    std::fs::remove_dir(lock_path(&out)).unwrap();

    // A damaged line to move aside, and a link where it would go.
    let mut lines = lines_of(&reference);
    lines.push("not a record".to_string());
    setup(&reference, &out, &lines);
    std::os::unix::fs::symlink(&victim, rejected_path(&out)).unwrap();
    let o = go(&["run", p(&study), "--out", p(&out)]);
    check_refused(&o, &rejected_path(&out), "a symbolic link");
    assert_eq!(lines_of(&out), lines, "nothing moved");
    std::fs::remove_file(rejected_path(&out)).unwrap();

    std::fs::remove_file(meta_path(&out)).unwrap();
    std::os::unix::fs::symlink(meta_path(&reference), meta_path(&out)).unwrap();
    for args in [
        vec!["run", p(&study), "--out", p(&out)],
        vec!["table", p(&out)],
    ] {
        let o = go(&args);
        check_refused(&o, &meta_path(&out), "a symbolic link");
    }
    std::fs::remove_file(meta_path(&out)).unwrap();
    std::fs::copy(meta_path(&reference), meta_path(&out)).unwrap();
    let o = go_ok(&["run", p(&study), "--out", p(&out)]);
    assert!(stderr(&o).contains("1 lines of"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(rejected_path(&out)).unwrap(),
        "not a record\n"
    );

    // Aliases of an output (a link to it, a second hard link) would have
    // their own meta and lock beside them: refused, naming why.
    let alias = dir.join("alias.jsonl");
    std::os::unix::fs::symlink(&out, &alias).unwrap();
    let o = go(&["run", p(&study), "--out", p(&alias)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("it is a symbolic link"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("had no meta"), "{}", stderr(&o));
    std::fs::remove_file(&alias).unwrap();
    std::fs::hard_link(&out, &alias).unwrap();
    let o = go(&["run", p(&study), "--out", p(&alias)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("it has 2 names (hard links)"),
        "{}",
        stderr(&o)
    );
    assert!(!meta_path(&alias).exists());
}

#[test]
fn a_huge_forced_plan_starts_at_once_and_honours_a_signal() {
    // With --force every pending job was counted before the first ran: a
    // plan of ~10^18 jobs never started and ignored two SIGINTs.
    // Progress-based: the test waits (up to two minutes) for the first
    // record, then for the exit after one SIGINT; it asserts no speed.
    let dir = tmpdir("hostile-huge");
    let huge = small_modes(
        "huge",
        "[1, 2]",
        "{ from = 0.0, to = 0.5, count = 1000000000 }",
    )
    .replace(
        "px = [0.0]",
        "px = { from = 0.0, to = 1.0, count = 1000000000 }",
    );
    let study = write(&dir, "s.toml", &huge);
    let out = dir.join("out.jsonl");
    let o = go(&["run", p(&study), "--out", p(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("pass --force"), "{}", stderr(&o));
    // Through `env --default-signal=INT` (coreutils), as in study_signals.rs: a
    // test run started in the background of a non-interactive shell inherits
    // SIGINT ignored, and the run would never see it.
    let exe = bin().get_program().to_owned();
    let mut cmd = Command::new("env");
    cmd.arg("--default-signal=INT")
        .arg(exe)
        .args([
            "run",
            p(&study),
            "--out",
            p(&out),
            "--force",
            "--threads",
            "2",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let mut run = HeldRun::of(cmd);
    run.wait_until("the first record", |_| line_count(&out) >= 1);
    run.signal(libc::SIGINT);
    let (code, err) = run.end();
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("interrupted: "), "{err}");

    // Beyond what a plan can index (2^64 - 1), --force or not, and beyond
    // u128: said as such, never "pass --force", never a saturated count.
    let beyond = write(
        &dir,
        "beyond.toml",
        &small_modes(
            "beyond",
            "[1, 2]",
            "{ from = 0.0, to = 0.5, count = 10000000000 }",
        )
        .replace(
            "px = [0.0]",
            "px = { from = 0.0, to = 1.0, count = 10000000000 }",
        ),
    );
    let e13 = "{ from = 0.0, to = 0.5, count = 10000000000000 }";
    let past_u128 = write(
        &dir,
        "past.toml",
        &study_support::small_flutter("past", "[1, 2]", e13, 4, "")
            .replace(
                "mach = [3.0]",
                "mach = { from = 1.5, to = 5.0, count = 10000000000000 }",
            )
            .replace(
                "[grid]",
                &format!("[grid]\npx = {}", e13.replace("0.5", "1.0")),
            ),
    );
    for (file, count) in [
        (&beyond, "200000000000000000000 jobs"),
        (&past_u128, "more than 2^128 jobs"),
    ] {
        for force in [false, true] {
            let mut args = vec!["run", p(file), "--out", p(&out)];
            if force {
                args.push("--force");
            }
            let o = go(&args);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{err}");
            assert!(
                err.contains(&format!("the grid has {count}, more than a plan can index")),
                "{err}"
            );
            assert!(!err.contains("pass --force"), "{err}");
        }
    }
}

#[test]
fn grids_whose_values_coincide_as_floats_are_refused_naming_the_key() {
    // pm = { from = 0.5, to = 0.5000000000000002, count = 4 } passed `plan`;
    // the run wrote two records with one id, and every resume said "their
    // jobs ran again" while running none, "incomplete: 3 of 4" forever.
    let dir = tmpdir("hostile-coincide");
    for pm in [
        "{ from = 0.5, to = 0.5000000000000002, count = 4 }",
        "{ from = 0.5, to = 0.5000000000000002, step = 1e-16 }",
    ] {
        let study = write(&dir, "s.toml", &small_modes("coincide", "[1, 2]", pm));
        let o = go(&["plan", p(&study)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{pm}: {err}");
        assert!(
            err.contains("grid.pm = {") && err.contains("coincide"),
            "{pm}: {err}"
        );
    }
    // Distinct values however close stay accepted.
    let fine = write(
        &dir,
        "fine.toml",
        &small_modes("fine", "[1]", "{ from = 0.5, to = 0.5000001, count = 4 }"),
    );
    go_ok(&["plan", p(&fine)]);
}

#[test]
fn plot_never_overwrites_an_input_results_a_study_or_a_meta() {
    // `plot d.jsonl --out d.jsonl` replaced the records with SVG (exit 0);
    // `--out study.toml` and `--out x.meta.json` too.
    let dir = tmpdir("hostile-plot-out");
    let (study, reference) = study_and_reference(&dir);
    let log = write(&dir, "notes.txt", "my notes\n");
    let other = dir.join("other.jsonl");
    std::fs::copy(&reference, &other).unwrap();
    let alias = dir.join("figure.svg");
    std::fs::hard_link(&reference, &alias).unwrap();
    for target in [
        reference.clone(),
        study.clone(),
        meta_path(&reference),
        other.clone(),
        log.clone(),
        alias.clone(),
    ] {
        let before = std::fs::read(&target).unwrap();
        let o = go(&["plot", p(&reference), "--out", p(&target)]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}: {}",
            target.display(),
            stderr(&o)
        );
        assert!(
            stderr(&o).contains("refusing to write into"),
            "{}",
            stderr(&o)
        );
        assert_eq!(
            std::fs::read(&target).unwrap(),
            before,
            "{}",
            target.display()
        );
    }
    std::fs::remove_file(&alias).unwrap();
    // A figure is written, and written again over itself.
    let svg = dir.join("f.svg");
    go_ok(&["plot", p(&reference), "--out", p(&svg)]);
    go_ok(&["plot", p(&reference), "--out", p(&svg)]);

    // A modes plan and a flutter plan: a figure shows one kind, so the plot
    // is refused, not drawn from one while its title says "(2 plans)".
    let flutter = write(
        &dir,
        "f.toml",
        &study_support::small_flutter("fl", "[20, 21]", "[0.0]", 6, ""),
    );
    let fl = dir.join("fl.jsonl");
    go_ok(&["run", p(&flutter), "--out", p(&fl)]);
    let o = go(&[
        "plot",
        p(&reference),
        p(&fl),
        "--out",
        p(&dir.join("mixed.svg")),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("plot their files apart"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("mixed.svg").exists());
}

#[test]
fn messages_say_what_happened() {
    let dir = tmpdir("hostile-messages");
    let (study, reference) = study_and_reference(&dir);
    let out = dir.join("out.jsonl");

    // A second copy of a record: no job runs again, and it says so.
    let mut lines = lines_of(&reference);
    lines.push(lines[3].clone());
    setup(&reference, &out, &lines);
    let o = go_ok(&["run", p(&study), "--out", p(&out)]);
    let err = stderr(&o);
    assert!(err.contains("so no job runs again"), "{err}");
    assert!(!err.contains("their jobs ran again"), "{err}");

    // A grid key the analysis ignores is still checked.
    let ignored = write(
        &dir,
        "ignored.toml",
        &small_modes("ignored", "[1]", "[0.0]").replace("px = [0.0]", "px = [0.0]\nmach = [-7.0]"),
    );
    let o = go(&["plan", p(&ignored)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("grid.mach = -7"), "{}", stderr(&o));

    // E = 1e308 overflows the matrices: out of the model's range, not buckled.
    let huge_e = write(
        &dir,
        "e.toml",
        &small_modes("e", "[1]", "[0.0]").replace("E = 1.6e7", "E = 1e308"),
    );
    assert!(
        std::fs::read_to_string(&huge_e)
            .unwrap()
            .contains("E = 1e308")
    );
    let e_out = dir.join("e.jsonl");
    go_ok(&["run", p(&huge_e), "--out", p(&e_out)]);
    let text = std::fs::read_to_string(&e_out).unwrap();
    assert!(text.contains("out of the model's range"), "{text}");
    assert!(!text.contains("buckled"), "{text}");

    // A huge value is shown short, not as a 309-digit decimal.
    let big = write(
        &dir,
        "big.toml",
        &study_support::small_flutter("big", "[20]", "[0.0]", 6, "")
            .replace("mach = [3.0]", "mach = [1e308]"),
    );
    let o = go_ok(&["plan", p(&big)]);
    assert!(stdout(&o).contains("1e308"), "{}", stdout(&o));
    assert!(
        !stdout(&o).contains("0000000000000000000000"),
        "{}",
        stdout(&o)
    );

    // `--out newdir/`: a directory by its name, though none exists.
    let o = go(&[
        "run",
        p(&study),
        "--out",
        &format!("{}/", dir.join("newdir").display()),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("ends in / and so names a directory"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("Is a directory"), "{}", stderr(&o));
}

#[test]
fn a_deleted_lock_file_is_named_as_deleted() {
    // The lock error named a file that no longer existed as "the lock".
    let dir = tmpdir("hostile-lock-deleted");
    let study = write(
        &dir,
        "s.toml",
        &small_modes("lock", "{ from = 1, to = 30, step = 1 }", GRID_PM),
    );
    let out = dir.join("out.jsonl");
    let mut cmd = bin();
    cmd.args(["run", p(&study), "--out", p(&out), "--threads", "1"])
        .env(DELAY_ENV, "100")
        .env(HOLD_ENV, "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let mut run = HeldRun::of(cmd);
    run.wait_until("a record on file", |_| line_count(&out) >= 1);
    std::fs::remove_file(lock_path(&out)).unwrap();
    let o = go(&["run", p(&study), "--out", p(&out)]);
    let err = stderr(&o);
    run.signal(libc::SIGKILL);
    let _ = run.end();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("being written by another run"), "{err}");
    assert!(
        err.contains(&format!(
            "{} was deleted: the lock on {} itself holds",
            lock_path(&out).display(),
            out.display()
        )),
        "{err}"
    );
}
