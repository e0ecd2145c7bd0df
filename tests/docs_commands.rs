//! The commands a newcomer copies first: every `sh` block of README.md and
//! docs/getting-started.md is run, line by line in the order written, each
//! page in a fresh directory (with `studies/` of the repository), by the
//! binary this test suite built. A line is `shellflutter ARGS`,
//! `target/release/shellflutter ARGS` or `cargo run --release -- ARGS`, and
//! must exit 0; the only other lines allowed are the build, install and test
//! commands, which the suite cannot run from inside itself (they are the
//! suite's own build). The numbers of README's stability-map caption are
//! checked against the table its commands print: exact, as printed.

mod study_support;

use std::path::Path;

use study_support::*;

/// Commands a page may show that this test does not run: the build, the
/// install and the test suite itself.
const NOT_RUN_HERE: [&str; 5] = [
    "cargo build --release",
    "cargo test --release",
    "cargo install --locked --path .",
    "pip install ./python",
    "cargo bench",
];

/// The command lines of a page's ```sh blocks, comments removed.
fn sh_lines(page: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut inside = false;
    for line in page.lines() {
        let fence = line.trim_start();
        if fence.starts_with("```") {
            inside = !inside && fence.trim_start_matches('`') == "sh";
            continue;
        }
        if !inside {
            continue;
        }
        let command = match line.find(" #") {
            Some(i) => &line[..i],
            None => line,
        };
        let command = command.trim();
        if !command.is_empty() && !command.starts_with('#') {
            lines.push(command.to_string());
        }
    }
    lines
}

/// Runs every command of a page in `dir`; returns the stdout of each, by line.
fn run_page(page: &str, dir: &Path) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(page))
        .unwrap_or_else(|e| panic!("{page}: {e}"));
    std::os::unix::fs::symlink(concat!(env!("CARGO_MANIFEST_DIR"), "/studies"), dir.join("studies"))
        .unwrap();
    let lines = sh_lines(&text);
    assert!(lines.len() >= 3, "{page}: its commands: {lines:?}");
    let mut outputs = Vec::new();
    for line in lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        let args: &[&str] = match words.as_slice() {
            ["shellflutter", args @ ..] | ["target/release/shellflutter", args @ ..] => args,
            ["cargo", "run", "--release", "--", args @ ..] => args,
            _ => {
                assert!(
                    NOT_RUN_HERE.iter().any(|c| line.starts_with(c)),
                    "{page}: `{line}` is neither a shellflutter command nor one of {NOT_RUN_HERE:?}"
                );
                continue;
            }
        };
        let o = bin().args(args).current_dir(dir).output().unwrap();
        assert!(
            o.status.success(),
            "{page}: `{line}` exited {:?}:\n{}",
            o.status.code(),
            stderr(&o)
        );
        outputs.push((line, stdout(&o)));
    }
    outputs
}

#[test]
fn every_command_of_the_readme_works_and_its_caption_is_what_the_table_says() {
    let dir = tmpdir("docs-commands-readme");
    let outputs = run_page("README.md", &dir);
    let table = outputs
        .iter()
        .find(|(line, _)| line.starts_with("shellflutter table results/olson-fung-flutter.jsonl"))
        .map(|(_, out)| out)
        .expect("README shows the flutter study's table");
    // The caption: critical n = 24 at 0.597 psi (253 Hz) without pressure,
    // n = 26 at 1.223 psi (642 Hz) with pm = 0.5 psi.
    for row in ["| 0 | 0 | 3 | 24 | 0.596752 | 252.578 |", "| 0.5 | 0 | 3 | 26 | 1.22267 | 642.361 |"] {
        assert!(table.contains(row), "{row:?} missing from\n{table}");
    }
    assert!(dir.join("map.svg").exists());
    assert!(dir.join("my-shell.toml").exists() && dir.join("results/my-shell.jsonl").exists());
}

#[test]
fn every_command_of_getting_started_works() {
    let dir = tmpdir("docs-commands-getting-started");
    run_page("docs/getting-started.md", &dir);
    for file in [
        "my-shell.toml",
        "results/my-shell.jsonl",
        "my-shell.svg",
        "modes.toml",
        "nonlinear.toml",
        "lco.toml",
        "continuation.toml",
    ] {
        assert!(dir.join(file).exists(), "{file} not written");
    }
}
