//! The commands a newcomer copies first: every `sh` block of README.md,
//! docs/getting-started.md, docs/running-studies.md and docs/many-machines.md
//! is run, line by line in the order written, each page in a fresh directory
//! (with `studies/` of the repository), by the binary this test suite built.
//! A line is `shellflutter ARGS`, `target/release/shellflutter ARGS` or
//! `cargo run --release -- ARGS` (a `*` in an argument matches files as the
//! shell would), and must exit 0. The only other lines allowed are the build,
//! install and test commands, which the suite cannot run from inside itself
//! (they are the suite's own build), and a Slurm submission, after which the
//! rest of its block waits for the cluster and is not run. The numbers of
//! README's stability-map caption are checked against the table its commands
//! print: exact, as printed.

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

/// Commands that need a cluster: the rest of their block waits for it.
const CLUSTER: [&str; 1] = ["STUDY=studies/olson-fung-flutter.toml sbatch "];

/// The command lines of a page's ```sh blocks, comments removed, one list
/// per block.
fn sh_blocks(page: &str) -> Vec<Vec<String>> {
    let mut blocks = Vec::new();
    let mut inside = false;
    for line in page.lines() {
        let fence = line.trim_start();
        if fence.starts_with("```") {
            inside = !inside && fence.trim_start_matches('`') == "sh";
            if inside {
                blocks.push(Vec::new());
            }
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
            blocks.last_mut().unwrap().push(command.to_string());
        }
    }
    blocks
}

/// An argument with one `*` in its file name, expanded in `dir` as a shell
/// would (sorted; unchanged when nothing matches, as in sh).
fn glob(dir: &Path, arg: &str) -> Vec<String> {
    let Some((head, tail)) = arg.split_once('*') else {
        return vec![arg.to_string()];
    };
    let (folder, prefix) = match head.rfind('/') {
        Some(i) => (&head[..=i], &head[i + 1..]),
        None => ("", head),
    };
    let mut found: Vec<String> = std::fs::read_dir(dir.join(folder))
        .map(|entries| {
            entries
                .filter_map(|e| e.ok()?.file_name().into_string().ok())
                .filter(|name| {
                    name.len() >= prefix.len() + tail.len()
                        && name.starts_with(prefix)
                        && name.ends_with(tail)
                })
                .map(|name| format!("{folder}{name}"))
                .collect()
        })
        .unwrap_or_default();
    found.sort();
    if found.is_empty() {
        vec![arg.to_string()]
    } else {
        found
    }
}

/// Runs every command of a page in `dir`; returns the stdout of each, by line.
fn run_page(page: &str, dir: &Path) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(page))
        .unwrap_or_else(|e| panic!("{page}: {e}"));
    std::os::unix::fs::symlink(
        concat!(env!("CARGO_MANIFEST_DIR"), "/studies"),
        dir.join("studies"),
    )
    .unwrap();
    let blocks = sh_blocks(&text);
    let count: usize = blocks.iter().map(Vec::len).sum();
    assert!(count >= 3, "{page}: its commands: {blocks:?}");
    let mut outputs = Vec::new();
    for block in blocks {
        for line in block {
            if CLUSTER.iter().any(|c| line.starts_with(c)) {
                break;
            }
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
            let args: Vec<String> = args.iter().flat_map(|a| glob(dir, a)).collect();
            let o = bin().args(&args).current_dir(dir).output().unwrap();
            assert!(
                o.status.success(),
                "{page}: `{line}` exited {:?}:\n{}",
                o.status.code(),
                stderr(&o)
            );
            outputs.push((line, stdout(&o)));
        }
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
    for row in [
        "| 0 | 0 | 3 | 24 | 0.596752 | 252.578 |",
        "| 0.5 | 0 | 3 | 26 | 1.22267 | 642.361 |",
    ] {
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

#[test]
fn every_command_of_running_studies_and_many_machines_works() {
    let dir = tmpdir("docs-commands-running-studies");
    run_page("docs/running-studies.md", &dir);
    assert!(dir.join("results/modes.svg").exists());

    let dir = tmpdir("docs-commands-many-machines");
    let outputs = run_page("docs/many-machines.md", &dir);
    // The two shards, merged by `table`, are the whole study.
    let (_, table) = outputs
        .iter()
        .find(|(line, _)| line.starts_with("shellflutter table"))
        .expect("many-machines.md shows the table of the shards");
    assert!(!table.contains("incomplete"), "{table}");
    assert!(
        table.contains("| 0 | 0 | 3 | 24 | 0.596752 | 252.578 |"),
        "{table}"
    );
}
