//! Disk faults through the real binary: an output directory that
//! is missing (created) or cannot be (a path under a regular file), an
//! output that is not a regular file (`/dev/full`, a directory), a
//! read-only file system, the file-size limit (`ulimit -f`) and a full disk.
//! Each fault gives a clear message and exit 1; the records already on file
//! stay complete (no torn line), and the same command resumes to the
//! records of an uninterrupted run once the fault is gone.
//!
//! The read-only and full-disk cases mount a small tmpfs (tests run as root
//! here; `chmod` does not stop root, a read-only mount does). Where mounting
//! is not permitted they print why and check nothing else. Exact checks:
//! no tolerance.

mod study_support;

use std::path::{Path, PathBuf};
use std::process::Command;

use study_support::*;

/// 8 n × 12 pm = 96 jobs, about 30 kB of records.
fn study(dir: &Path) -> PathBuf {
    write(
        dir,
        "s.toml",
        &small_modes(
            "faults",
            "[2, 3, 4, 5, 6, 7, 8, 9]",
            "{ from = 0, to = 1.1, count = 12 }",
        ),
    )
}

/// The reference records of the study, from an unhindered run.
fn reference(dir: &Path, s: &Path) -> std::collections::BTreeMap<String, serde_json::Value> {
    let r = dir.join("ref.jsonl");
    run_ok(&["run", s.to_str().unwrap(), "--out", r.to_str().unwrap()]);
    let recs = records(&[&r]);
    assert_eq!(recs.len(), 96);
    recs
}

/// A complete file: ends with a newline and every line is a record of the
/// reference (`records` panics on a torn line).
fn assert_intact(out: &Path, expected: &std::collections::BTreeMap<String, serde_json::Value>) {
    let got = records(&[out]);
    assert!(got.iter().all(|(id, v)| expected[id] == *v));
}

/// A tmpfs mounted for one test, unmounted on drop.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, options: &str) -> Option<Tmpfs> {
        std::fs::create_dir_all(dir).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", options, "tmpfs"])
            .arg(dir)
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!(
                "skipped: cannot mount a tmpfs on {} (needs root or CAP_SYS_ADMIN)",
                dir.display()
            );
        }
        ok.then(|| Tmpfs(dir.to_path_buf()))
    }

    fn remount(&self, options: &str) {
        let s = Command::new("mount")
            .args(["-o", &format!("remount,{options}")])
            .arg(&self.0)
            .status()
            .unwrap();
        assert!(s.success(), "remount {options}");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.0).status();
    }
}

#[test]
fn missing_output_directories_are_created_unless_they_cannot_be() {
    let dir = tmpdir("fault-dirs");
    let s = study(&dir);
    let deep = dir.join("a/b/c/out.jsonl");
    run_ok(&["run", s.to_str().unwrap(), "--out", deep.to_str().unwrap()]);
    assert_eq!(records(&[&deep]).len(), 96);

    std::fs::write(dir.join("plain"), "a file").unwrap();
    let under_file = dir.join("plain/sub/out.jsonl");
    let o = run(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        under_file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("creating") && err.contains("Not a directory"),
        "{err}"
    );
    assert_eq!(
        err.matches("Not a directory").count(),
        1,
        "said once: {err}"
    );
}

#[test]
fn an_output_that_is_not_a_regular_file_is_refused() {
    let dir = tmpdir("fault-not-file");
    let s = study(&dir);
    let as_dir = dir.join("out.jsonl");
    std::fs::create_dir_all(&as_dir).unwrap();
    for out in [Path::new("/dev/full"), as_dir.as_path()] {
        let o = run(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
    }
}

#[test]
fn the_file_size_limit_stops_the_run_with_whole_lines_and_it_resumes() {
    let dir = tmpdir("fault-fsize");
    let s = study(&dir);
    let expected = reference(&dir, &s);
    let out = dir.join("out.jsonl");
    // dash and bash count `ulimit -f` in blocks of 512 and 1024 bytes: 8 or
    // 16 kB, room for the meta and part of the 30 kB of records. SIGXFSZ
    // would kill the run: the binary catches it, so the write fails (EFBIG).
    let o = Command::new("sh")
        .arg("-c")
        .arg("ulimit -f 16; exec \"$0\" run \"$1\" --out \"$2\"")
        .arg(env!("CARGO_BIN_EXE_shellflutter"))
        .arg(&s)
        .arg(&out)
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("File too large"), "{err}");
    assert!(err.contains("rerun the same command to resume"), "{err}");
    let kept = line_count(&out);
    assert!(kept > 0 && kept < 96, "{kept}");
    assert_intact(&out, &expected);
    assert!(!dir.join("out.jsonl.lock").exists());

    let o = run_ok(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(
        stderr(&o).contains(&format!("{} ok, 0 errors, {kept} skipped", 96 - kept)),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("truncated"), "no torn line was left");
    assert_eq!(records(&[&out]), expected);
}

#[test]
fn a_full_disk_stops_the_run_with_whole_lines_and_it_resumes() {
    let dir = tmpdir("fault-full");
    let s = study(&dir);
    let expected = reference(&dir, &s);
    // Four pages: the lock file, the meta and two pages of records.
    let Some(fs) = Tmpfs::mount(&dir.join("mnt"), "size=16k") else {
        return;
    };
    let out = fs.0.join("out.jsonl");
    let o = run(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    assert!(err.contains("rerun the same command to resume"), "{err}");
    let kept = line_count(&out);
    assert!(kept > 0 && kept < 96, "{kept}");
    assert_intact(&out, &expected);

    fs.remount("size=1m");
    let o = run_ok(&["run", s.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(
        stderr(&o).contains(&format!("{} ok, 0 errors, {kept} skipped", 96 - kept)),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("truncated"), "no torn line was left");
    assert_eq!(records(&[&out]), expected);
}

#[test]
fn a_read_only_file_system_is_a_clear_error_and_the_output_stays() {
    let dir = tmpdir("fault-ro");
    let s = study(&dir);
    let expected = reference(&dir, &s);
    let Some(fs) = Tmpfs::mount(&dir.join("mnt"), "size=1m") else {
        return;
    };
    let out = fs.0.join("out.jsonl");
    let o = out.to_str().unwrap();
    run_ok(&["run", s.to_str().unwrap(), "--out", o, "--shard", "1/2"]);
    let before = std::fs::read(&out).unwrap();
    fs.remount("ro");
    for target in [o.to_string(), fs.0.join("new.jsonl").display().to_string()] {
        let r = run(&["run", s.to_str().unwrap(), "--out", &target]);
        assert_eq!(r.status.code(), Some(1), "{}", stderr(&r));
        assert!(
            stderr(&r).contains("Read-only file system"),
            "{}",
            stderr(&r)
        );
    }
    assert_eq!(std::fs::read(&out).unwrap(), before);
    fs.remount("rw");
    let r = run_ok(&["run", s.to_str().unwrap(), "--out", o]);
    assert!(
        stderr(&r).contains("48 ok, 0 errors, 48 skipped"),
        "{}",
        stderr(&r)
    );
    assert_eq!(records(&[&out]), expected);
}
