//! Study-engine benches (divan).
//!
//! - fast group: job-id hashing over a 10⁵-job plan, and the resume scan of
//!   a finished 10⁵-line result file (SPEC: under 1 s);
//! - whole study: a 200-job modes study (Olson & Fung's shell, 20 elements,
//!   20 values of n × 10 of pm) on 1 and 2 threads, the serial-vs-parallel
//!   comparison; a study of 8 continued branches on 1 and 2 threads.
//!
//! `cargo bench --bench study`

use std::path::PathBuf;

use shellflutter::samples::seed_shell_section;
use shellflutter::study::collector::scan_existing;
use shellflutter::study::{Outcome, Plan, Record, RunOptions, Shard, Study, run};

fn main() {
    divan::main();
}

fn study(elements: usize, n: &str, pm: &str) -> Study {
    let shell = seed_shell_section(["simply-supported", "simply-supported"], elements);
    let text = format!(
        r#"name = "bench"
analysis = "modes"
{shell}[grid]
n = {n}
pm = {pm}
"#
    );
    Study::from_toml(&text, "bench").unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shellflutter-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn big() -> Study {
    study(
        4,
        "{ from = 0, to = 99, step = 1 }",
        "{ from = 0, to = 1, count = 1000 }",
    )
}

#[divan::bench]
fn job_ids_100k(bencher: divan::Bencher) {
    let s = big();
    let plan = Plan::new(&s, "bench").unwrap();
    bencher.bench_local(|| plan.jobs(Shard::ALL).fold(0u64, |acc, j| acc ^ j.id.0));
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn resume_scan_100k_lines(bencher: divan::Bencher) {
    let s = big();
    let plan = Plan::new(&s, "bench").unwrap();
    let out = scratch("scan.jsonl");
    let short = shellflutter::study::provenance::plan_hash(&s).short();
    let mut file = Vec::new();
    for job in plan.jobs(Shard::ALL) {
        let r = Record {
            job,
            analysis: s.analysis,
            model: None,
            mesh: None,
            structure: None,
            outcome: Outcome::Modes(shellflutter::study::record::Modes {
                freqs_hz: (1..=10).map(|k| 123.456789 * k as f64).collect(),
                unconverged: vec![],
            }),
        };
        file.extend(r.to_json_in_plan(&short));
        file.push(b'\n');
    }
    std::fs::write(&out, &file).unwrap();
    // What resume does with each line: parse it, check its job (unsealed lines).
    bencher.bench_local(|| {
        scan_existing(&out, |body| {
            shellflutter::study::line::JobFields::parse(body, false)?.verify(&plan, &short)
        })
        .unwrap()
        .ids
        .len()
    });
}

#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn modes_study_200_jobs(bencher: divan::Bencher, threads: usize) {
    let s = study(
        20,
        "{ from = 11, to = 30, step = 1 }",
        "{ from = 0, to = 0.9, count = 10 }",
    );
    let out = scratch(&format!("modes-{threads}.jsonl"));
    bencher.bench_local(|| {
        let mut opts = RunOptions::new(&out);
        opts.threads = Some(threads);
        opts.fresh = true;
        let summary = run(&s, "bench", &opts).unwrap();
        assert_eq!(summary.ok, 200);
    });
}

/// Cost growth with the mesh: a 40-job modes study (n = 1..40, pm = 0, ten
/// frequencies each) on one thread, 20 and 160 elements (target: ≤ 2×).
#[divan::bench(args = [20, 160], sample_count = 5, sample_size = 1)]
fn modes_study_40_jobs_one_thread(bencher: divan::Bencher, elements: usize) {
    let s = study(elements, "{ from = 1, to = 40, step = 1 }", "[0.0]");
    let out = scratch(&format!("modes40-{elements}.jsonl"));
    bencher.bench_local(|| {
        let mut opts = RunOptions::new(&out);
        opts.threads = Some(1);
        opts.fresh = true;
        assert_eq!(run(&s, "bench", &opts).unwrap().ok, 40);
    });
}

/// The peer comparison: 21 jobs (n = 10..30), 160 elements, one
/// thread (a Python Ritz package takes 0.5 s in-process for the same
/// frequencies).
#[divan::bench(sample_count = 5, sample_size = 1)]
fn modes_study_21_jobs_160_elements(bencher: divan::Bencher) {
    let s = study(160, "{ from = 10, to = 30, step = 1 }", "[0.0]");
    let out = scratch("modes21.jsonl");
    bencher.bench_local(|| {
        let mut opts = RunOptions::new(&out);
        opts.threads = Some(1);
        opts.fresh = true;
        assert_eq!(run(&s, "bench", &opts).unwrap().ok, 21);
    });
}

/// The issue's speed target: a 200-job flutter study (n = 11..60, pm 0..0.9 in
/// four steps, Mach 3, 20 elements, 10 modes) on 1 and 2 threads.
#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn flutter_study_200_jobs(bencher: divan::Bencher, threads: usize) {
    let shell = seed_shell_section(["simply-supported", "simply-supported"], 20);
    let toml = format!(
        r#"name = "bench-flutter"
analysis = "flutter"
{shell}[flow]
a_inf = 8400.0
[grid]
n = {{ from = 11, to = 60, step = 1 }}
pm = [0.0, 0.3, 0.6, 0.9]
mach = [3.0]
"#
    );
    let s = Study::from_toml(&toml, "bench").unwrap();
    let out = scratch(&format!("flutter-{threads}.jsonl"));
    bencher.bench_local(|| {
        let mut opts = RunOptions::new(&out);
        opts.threads = Some(threads);
        opts.fresh = true;
        let summary = run(&s, "bench", &opts).unwrap();
        assert_eq!(summary.ok + summary.errors, 200);
    });
}

/// The parallel target (a 2-thread study of branches ≥ 1.8× faster
/// than one thread): 8 continued branches (n = 23..26, pm 0 and 0.5, Mach 3,
/// 20 elements), each 4 orbits of the 12-mode Donnell basis of the nonlinear
/// benches (4 axial modes of cos nθ and cos 2nθ, 4 axisymmetric) at the
/// default step, on 1 and 2 threads.
#[divan::bench(args = [1, 2], sample_count = 1, sample_size = 1)]
fn continuation_study_8_branches(bencher: divan::Bencher, threads: usize) {
    let shell = seed_shell_section(["simply-supported", "simply-supported"], 20);
    let toml = format!(
        r#"name = "bench-branches"
analysis = "nonlinear"
{shell}[flow]
a_inf = 8400.0
[grid]
n = [23, 24, 25, 26]
pm = [0.0, 0.5]
mach = [3.0]
[flutter]
p_inf_max = 4.0
[nonlinear]
model = "coupled"
axial_modes = 4
axisymmetric_modes = 4
lco = "continuation"
continuation_orbits = 4
"#
    );
    let s = Study::from_toml(&toml, "bench").unwrap();
    let out = scratch(&format!("branches-{threads}.jsonl"));
    bencher.bench_local(|| {
        let mut opts = RunOptions::new(&out);
        opts.threads = Some(threads);
        opts.fresh = true;
        let summary = run(&s, "bench", &opts).unwrap();
        assert_eq!(summary.ok, 8, "{summary:?}");
    });
}
