//! Helpers shared by the study-engine tests: they drive the real binary.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_shellflutter"))
}

/// A fresh, empty directory for one test.
pub fn tmpdir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("study-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small modes study: Olson & Fung's shell on a coarse mesh, so that a
/// whole run takes well under a second.
pub fn small_modes(name: &str, n: &str, pm: &str) -> String {
    let shell =
        shellflutter::samples::seed_shell_section(["simply-supported", "simply-supported"], 4);
    format!(
        r#"name = "{name}"
analysis = "modes"

{shell}
[grid]
n = {n}
pm = {pm}
px = [0.0]
"#
    )
}

/// A flutter study of the seed shell on a coarse fixed mesh (a few ms a
/// job); `extra` is appended (a `[flutter]` section, say).
pub fn small_flutter(name: &str, n: &str, pm: &str, elements: usize, extra: &str) -> String {
    let shell = shellflutter::samples::seed_shell_section(
        ["simply-supported", "simply-supported"],
        elements,
    );
    format!(
        r#"name = "{name}"
analysis = "flutter"

{shell}
[flow]
a_inf = 8400.0

[grid]
n = {n}
pm = {pm}
mach = [3.0]
{extra}"#
    )
}

/// SplitMix64 (Steele, Lea & Flood 2014): the fuzz tests' fixed-seed draws.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (0 when n is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

pub fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs and asserts exit code 0.
pub fn run_ok(args: &[&str]) -> Output {
    let o = run(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    o
}

/// The records of JSONL files by id (a missing file has none); panics on a
/// duplicate id or a malformed line.
pub fn records(paths: &[&Path]) -> BTreeMap<String, serde_json::Value> {
    let mut map = BTreeMap::new();
    for p in paths {
        let text = match std::fs::read_to_string(p) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => panic!("{}: {e}", p.display()),
        };
        assert!(
            text.is_empty() || text.ends_with('\n'),
            "{} ends mid-line",
            p.display()
        );
        for line in text.lines() {
            let v: serde_json::Value = serde_json::from_str(line)
                .unwrap_or_else(|e| panic!("{}: bad line {line:?}: {e}", p.display()));
            let id = v["id"].as_str().unwrap().to_string();
            assert!(
                map.insert(id.clone(), v).is_none(),
                "duplicate id {id} in {}",
                p.display()
            );
        }
    }
    map
}

/// The lines of a text file (a result file, a table).
pub fn lines_of(p: &Path) -> Vec<String> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

/// The lines of a file sorted: a result file's records whatever their order.
pub fn sorted_lines(p: &Path) -> Vec<String> {
    let mut v = lines_of(p);
    v.sort();
    v
}

pub fn line_count(p: &Path) -> usize {
    std::fs::read(p)
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
        .unwrap_or(0)
}

/// Checks that `text` is well-formed XML with an `<svg>` root (tags
/// balanced, one root), and returns the element names in order.
pub fn svg_elements(text: &str) -> Vec<String> {
    let mut stack: Vec<String> = Vec::new();
    let mut names = Vec::new();
    let mut roots = 0;
    let mut rest = text;
    while let Some(open) = rest.find('<') {
        let after = &rest[open + 1..];
        if let Some(body) = after.strip_prefix("!--") {
            let end = body.find("-->").expect("unterminated comment");
            rest = &body[end + 3..];
            continue;
        }
        let close = after.find('>').expect("unterminated tag");
        let tag = &after[..close];
        rest = &after[close + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let top = stack.pop().expect("closing tag without opening");
            assert_eq!(top, name.trim(), "mismatched tags");
            continue;
        }
        let name: String = tag
            .chars()
            .take_while(|c| !c.is_whitespace() && *c != '/')
            .collect();
        assert!(!name.is_empty(), "empty tag");
        if stack.is_empty() {
            roots += 1;
            assert_eq!(name, "svg", "root element");
        }
        names.push(name.clone());
        if !tag.ends_with('/') {
            stack.push(name);
        }
    }
    assert!(stack.is_empty(), "unclosed tags: {stack:?}");
    assert_eq!(roots, 1, "one root element");
    assert!(rest.trim().is_empty(), "text after the root");
    names
}

/// JSON records equal: the same keys, strings and flags, numbers within 1e-9
/// relative (kernel speed work moves the basis at round-off, ~1e-12, between
/// regenerations of the reference files). A line's seal (`check`, the hash of
/// its text) is left out: it is the line's, not the record's, and a reference
/// written before lines were sealed has none.
pub fn same_record(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(y.abs()),
                "{at}: {x} against {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            x.iter()
                .zip(y)
                .enumerate()
                .for_each(|(i, (x, y))| same_record(x, y, &format!("{at}[{i}]")));
        }
        (Value::Object(x), Value::Object(y)) => {
            let keys = |m: &serde_json::Map<String, Value>| -> Vec<String> {
                m.keys().filter(|k| *k != "check").cloned().collect()
            };
            assert_eq!(keys(x), keys(y), "{at}");
            keys(x)
                .iter()
                .for_each(|k| same_record(&x[k], &y[k], &format!("{at}.{k}")));
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

/// The hold hook (`RunOptions::hold_after`): a run finishes this many jobs,
/// then holds every job it starts until it is killed or signalled.
pub const HOLD_ENV: &str = "SHELLFLUTTER_TEST_HOLD_AFTER_JOBS";

/// A hang guard, not a speed bound: generous enough for a loaded machine.
pub const HANG: std::time::Duration = std::time::Duration::from_secs(300);

/// A run of the binary started with the hold hook, through `env
/// --default-signal=INT` (a test run in the background of a shell inherits
/// SIGINT ignored), its stderr read as it comes.
pub struct HeldRun {
    pub child: std::process::Child,
    err: std::sync::Arc<std::sync::Mutex<String>>,
    reader: Option<std::thread::JoinHandle<()>>,
}

/// A failed test must not leave its held run behind.
impl Drop for HeldRun {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

impl HeldRun {
    /// `shellflutter ARGS` finishing `after` jobs, then holding the rest;
    /// `envs` are further variables (a job delay, say).
    pub fn start(args: &[&str], after: usize, envs: &[(&str, &str)]) -> HeldRun {
        let mut cmd = Command::new("env");
        cmd.arg("--default-signal=INT")
            .arg(env!("CARGO_BIN_EXE_shellflutter"))
            .args(args)
            .env(HOLD_ENV, after.to_string())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped());
        for (k, v) in envs {
            cmd.env(k, v);
        }
        HeldRun::of(cmd)
    }

    /// A run started by `cmd`; its stderr is read as it comes when piped
    /// (otherwise [`HeldRun::stderr`] stays empty).
    pub fn of(mut cmd: Command) -> HeldRun {
        let mut child = cmd.spawn().unwrap();
        let err = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
        let into = err.clone();
        let reader = child.stderr.take().map(|pipe| {
            std::thread::spawn(move || {
                use std::io::BufRead;
                for line in std::io::BufReader::new(pipe).lines() {
                    let Ok(line) = line else { break };
                    let mut e = into.lock().unwrap();
                    e.push_str(&line);
                    e.push('\n');
                }
            })
        });
        HeldRun { child, err, reader }
    }

    /// The stderr so far.
    pub fn stderr(&self) -> String {
        self.err.lock().unwrap().clone()
    }

    /// The jobs held so far (each says so on stderr).
    pub fn held(&self) -> usize {
        self.stderr()
            .lines()
            .filter(|l| *l == "test hook: a job held")
            .count()
    }

    /// Waits until `cond` holds; a run that ends first, or no progress
    /// within [`HANG`], is a failure.
    pub fn wait_until(&mut self, what: &str, mut cond: impl FnMut(&HeldRun) -> bool) {
        let t0 = std::time::Instant::now();
        while !cond(self) {
            if let Some(status) = self.child.try_wait().unwrap() {
                panic!("the run ended ({status}) before {what}: {}", self.stderr());
            }
            if t0.elapsed() > HANG {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!("no progress in {HANG:?}: {what}");
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
    }

    /// Waits until `out` holds `lines` lines and `held` jobs are held: the
    /// jobs in flight are then known exactly.
    pub fn wait_held(&mut self, out: &Path, lines: usize, held: usize) {
        self.wait_until(&format!("{lines} lines and {held} jobs held"), |r| {
            line_count(out) >= lines && r.held() >= held
        });
        assert_eq!(line_count(out), lines, "{}", self.stderr());
        assert_eq!(self.held(), held, "{}", self.stderr());
    }

    /// Sends `sig` (kill(2)) to the run.
    pub fn signal(&self, sig: i32) {
        // SAFETY: kill(2) on our own child's pid (`env` execs the binary).
        let r = unsafe { libc::kill(self.child.id() as i32, sig) };
        assert_eq!(r, 0, "kill");
    }

    /// The exit code and the whole stderr, if the run has ended.
    pub fn try_end(&mut self) -> Option<(Option<i32>, String)> {
        let status = self.child.try_wait().unwrap()?;
        if let Some(r) = self.reader.take() {
            r.join().unwrap();
        }
        Some((status.code(), self.stderr()))
    }

    /// Waits for the run to end, however long it takes, but a run still
    /// going after [`HANG`] is killed and a failure.
    pub fn end(mut self) -> (Option<i32>, String) {
        let t0 = std::time::Instant::now();
        loop {
            if let Some(end) = self.try_end() {
                return end;
            }
            if t0.elapsed() > HANG {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!("the run did not end in {HANG:?}: {}", self.stderr());
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }
}
