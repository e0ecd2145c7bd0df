//! A fuzz of resume: a result file whose lines are corrupted, joined,
//! duplicated, deleted and truncated at random, or forged by someone who can
//! recompute a seal (a parameter changed and the seal recomputed; a record
//! of a point outside the grid with this plan's hash, its id and its seal),
//! 1000 times (1 to 3 damages each, fixed seed); every resume must end equal
//! to an uninterrupted run, line for line (records are deterministic, so
//! equality is exact), the forged lines moved aside.
//!
//! In a test binary of its own: the runs take OS locks in this process, and
//! a test of another binary's kind that forks children (`Command`) while a
//! lock's file is open would keep that lock alive in the child until it
//! execs, refusing the next round's run.

mod study_support;

use std::path::{Path, PathBuf};

use study_support::*;

/// A record line with `edit` applied to its fields and its seal recomputed,
/// the writer's field order kept (`id` first, `check` last).
fn forge(
    line: &[u8],
    edit: impl FnOnce(&mut serde_json::Map<String, serde_json::Value>),
) -> Vec<u8> {
    let mut v: serde_json::Value = serde_json::from_slice(line).unwrap();
    let m = v.as_object_mut().unwrap();
    m.remove("check");
    edit(m);
    let mut text = format!("{{\"id\":{}", m["id"]);
    for (k, x) in m.iter().filter(|(k, _)| *k != "id") {
        text.push_str(&format!(",{}:{x}", serde_json::to_string(k).unwrap()));
    }
    text.push('}');
    let mut sealed = shellflutter::study::line::seal(text.into_bytes());
    sealed.push(b'\n');
    sealed
}

/// Whether a line is a record whose fields can be forged (an earlier damage
/// may have broken it; it is then deleted instead).
fn forgeable(line: &[u8]) -> bool {
    serde_json::from_slice::<serde_json::Value>(line)
        .is_ok_and(|v| v["n"].is_u64() && v["id"].is_string() && v.is_object())
}

#[test]
fn a_thousand_damaged_files_each_resume_to_the_uninterrupted_run() {
    use shellflutter::study::{RunOptions, Study};
    let dir = tmpdir("integrity-fuzz");
    let text = small_modes("fuzz", "{ from = 1, to = 6, step = 1 }", "[0.0, 0.5]");
    let study = Study::from_toml(&text, "fuzz.toml").unwrap();
    let reference = dir.join("ref.jsonl");
    let opts = |out: &Path| RunOptions {
        threads: Some(1),
        ..RunOptions::new(out)
    };
    shellflutter::study::run(&study, "fuzz.toml", &opts(&reference)).unwrap();
    let good = std::fs::read(&reference).unwrap();
    let expected = sorted_lines(&reference);
    assert_eq!(expected.len(), 12);
    let meta = std::fs::read(shellflutter::study::provenance::meta_path(&reference)).unwrap();
    let out: PathBuf = dir.join("out.jsonl");
    let mut draw = SplitMix(0x5eed_f00d);
    let plan = shellflutter::study::Plan::new(&study, "fuzz.toml").unwrap();
    let mut kinds = [0usize; 7];
    for round in 0..1000 {
        let mut bytes = good.clone();
        for _ in 0..1 + draw.below(3) {
            let starts: Vec<usize> = std::iter::once(0)
                .chain(
                    bytes
                        .iter()
                        .enumerate()
                        .filter(|(_, b)| **b == b'\n')
                        .map(|(i, _)| i + 1),
                )
                .filter(|&i| i < bytes.len())
                .collect();
            if starts.is_empty() {
                break;
            }
            let line = draw.below(starts.len());
            let from = starts[line];
            let to = starts.get(line + 1).copied().unwrap_or(bytes.len());
            let kind = draw.below(7);
            kinds[kind] += 1;
            match kind {
                // A byte changed (to any other byte, a newline too).
                0 => {
                    let at = from + draw.below(to - from);
                    bytes[at] ^= 1 + draw.below(255) as u8;
                }
                // Two lines joined (a lost newline).
                1 => {
                    if to - 1 < bytes.len() && bytes[to - 1] == b'\n' {
                        bytes.remove(to - 1);
                    }
                }
                // A line duplicated elsewhere.
                2 => {
                    let copy = bytes[from..to].to_vec();
                    let at = starts[draw.below(starts.len())];
                    bytes.splice(at..at, copy);
                }
                // A line deleted.
                3 => {
                    bytes.drain(from..to);
                }
                // A parameter changed, the seal recomputed (the id kept).
                4 | 5 if !forgeable(&bytes[from..to]) => {
                    bytes.drain(from..to);
                }
                4 => {
                    let which = draw.below(3);
                    let forged = forge(&bytes[from..to], |m| {
                        let (key, value) = match which {
                            0 => ("n", (m["n"].as_u64().unwrap() + 6).into()),
                            1 => ("pm", 0.25.into()),
                            _ => ("px", 1.0.into()),
                        };
                        m.insert(key.into(), value);
                    });
                    bytes.splice(from..to, forged);
                }
                // A record of a point outside the grid (pm = 0.25, or n = 7),
                // with this plan's hash, the id of its parameters and a seal.
                5 => {
                    let off_n = draw.below(2) == 0;
                    let forged = forge(&bytes[from..to], |m| {
                        let n = m["n"].as_u64().unwrap() as usize;
                        let (n, pm) = if off_n { (7, 0.0) } else { (n, 0.25) };
                        m.insert("n".into(), n.into());
                        m.insert("pm".into(), pm.into());
                        let id = plan.job_id_for(&shellflutter::study::GridPoint::new(n, pm, 0.0));
                        m.insert("id".into(), id.to_string().into());
                    });
                    bytes.splice(from..to, forged);
                }
                // Truncated anywhere.
                _ => {
                    let at = draw.below(bytes.len());
                    bytes.truncate(at);
                }
            }
        }
        std::fs::write(&out, &bytes).unwrap();
        std::fs::write(shellflutter::study::provenance::meta_path(&out), &meta).unwrap();
        let _ = std::fs::remove_file(shellflutter::study::collector::rejected_path(&out));
        shellflutter::study::run(&study, "fuzz.toml", &opts(&out))
            .unwrap_or_else(|e| panic!("round {round}: {e}"));
        assert_eq!(sorted_lines(&out), expected, "round {round}");
    }
    assert!(
        kinds.iter().all(|&k| k > 100),
        "every kind drawn often: {kinds:?}"
    );
}
