//! The seed's Fig. 3 and Fig. 4 (seed §IV: ω_NL/ω against A/h at each n's
//! linear flutter onset, pm = 0.5 psi for several n; pm = 0 against 0.5 at
//! n = 23) with the shell's geometric nonlinearity, and the honesty of the
//! lead-only measurement (`omega_spread`, `single_frequency`).
//!
//! Sources: the seed's text ("the flutter frequency first decreases very
//! slightly and then increases with amplitude at the higher amplitudes") for
//! the trend; the shipped reference outputs in `results/reference/` for the
//! records; `nonlinear::time::frequency::OMEGA_SPREAD_TOLERANCE` (1e-2, chosen in
//! its doc from the backbone points against the n = 28 scatter) for the flag.
//! Tolerances, each stated where it is used: the trend by inequalities with a
//! margin of at least 30 % of the measured values; the recomputed records
//! within 1e-9 relative of the reference (round-off of the eigen path between
//! regenerations), `omega_spread` within 1e-9 absolute (a difference of ratios
//! near 1, so its relative error is that of the ratios); the spreads against
//! the tolerance with the measured margins (backbone 3.7x below it, the
//! beating release 2.7x above it).
//!
//! Cost: the trend is read from the reference files (no computation); the
//! recomputed points are three lead-only points of the 14-mode geometric
//! basis, two of the seed-model basis and eight of the 8-mode backbone basis
//! (a few seconds). The whole studies: `bash .ci/regenerate-results`.

mod study_support;

use shellflutter::aero::Flow;
use shellflutter::nonlinear::time::frequency::{OMEGA_SPREAD_TOLERANCE, single_frequency};
use shellflutter::nonlinear::{
    NonlinearModalSystem, NonlinearModel, NonlinearOptions, Start, StructureModel, linear_onset,
};
use shellflutter::samples::seed_shell;
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};
use shellflutter::solve::flutter::FlutterOptions;
use std::path::{Path, PathBuf};
use study_support::*;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn reference(study: &str) -> PathBuf {
    root().join(format!("results/reference/{study}.jsonl"))
}

/// (A/h, omega_ratio, omega_spread, single_frequency) of one (n, pm) of a
/// reference output, in order of amplitude.
fn curve(study: &str, n: u64, pm: f64) -> Vec<(f64, f64, f64, bool)> {
    let mut pts: Vec<(f64, f64, f64, bool)> = records(&[&reference(study)])
        .values()
        .filter(|r| r["n"].as_u64() == Some(n) && r["pm"].as_f64() == Some(pm))
        .map(|r| {
            assert_eq!(r["status"], "ok", "{study}: {r}");
            (
                r["amplitude"].as_f64().unwrap(),
                r["omega_ratio"].as_f64().unwrap(),
                r["omega_spread"].as_f64().unwrap(),
                r["single_frequency"].as_bool().unwrap(),
            )
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(!pts.is_empty(), "{study}: no points of n = {n}, pm = {pm}");
    pts
}

/// The seed shell simply supported on 100 elements (the geometric studies' mesh).
fn seed_system(n: usize) -> StructuralSystem {
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, 100).unwrap();
    StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, n).unwrap()
}

/// The backbone basis of `studies/olson-fung-donnell-backbone.toml` (100
/// elements; lead (1, n) with its companion, 5 Ritz axisymmetric modes, the
/// cos 2n mode: 8 modes) at n = 28, where the lead-only release beats.
fn backbone_system(n: usize, pm: f64, start: Start) -> NonlinearModalSystem {
    let sys = seed_system(n);
    let mut opts = NonlinearOptions::default();
    opts.basis.axial_modes = 1;
    opts.basis.axisymmetric_modes = Some(5);
    opts.structure.model = StructureModel::Donnell;
    opts.start = Some(start);
    let flow = Flow::classical(3.0, 8400.0);
    NonlinearModalSystem::new(
        &sys,
        Prestress::new(pm, 0.0),
        &flow,
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap()
}

/// Measured (this basis, n = 28): quasi-static backbone points at p∞ = 0
/// spread by 1.1e-4, 2.7e-4, 5.4e-4 at A/h = 1, 2, 3 (pm = 0) and by 2.9e-4,
/// 2.7e-3, 4.1e-4 (pm = 0.5): below a third of the tolerance, asserted. The
/// lead-only points of pm = 0.5 at their flutter onset (p∞ = 1.28720) spread by
/// 2.73e-2, 1.17e-1, 1.52e-1 at A/h = 2.5, 2.75, 3, where omega_ratio − 1
/// scatters (+1.9e-4, −4.75e-2, −4.87e-2, against −8.2e-2, −9.5e-2, −1.10e-1
/// from the quasi-static start at the same p∞): each is flagged (above the
/// tolerance, asserted; 2.7×, 12×, 15× it).
///
/// The premise changed with the in-plane fields. With them K-orthogonalised
/// against the FE modes (`static_inplane_modes = false`, the former default,
/// whose condensed fields held radial displacement of the driven modes) the
/// release beat by 8.1e-2 and 8.4e-2 at A/h 2.5 and 3, and this test asked
/// for 5× the tolerance. With the static completion (the default, which puts
/// the limit cycles on the independent Donnell reference's,
/// tests/reference_donnell_lco.rs) it beats by 2.73e-2 at A/h 2.5: still
/// flagged, by 2.7×. The size of a release's beat has no independent
/// reference here, so only the flag is asserted, at every amplitude of the
/// scatter.
#[test]
fn omega_spread_small_on_the_backbone_and_large_where_the_release_beats() {
    for pm in [0.0, 0.5] {
        let quasi_static = backbone_system(28, pm, Start::QuasiStatic);
        for a in [1.0, 2.0, 3.0] {
            let pt = quasi_static.frequency_point(0.0, a).unwrap();
            let spread = pt.omega_spread.unwrap();
            println!(
                "backbone n = 28, pm = {pm}, A/h = {a}: omega_ratio − 1 = {:+.4e}, omega_spread = {spread:.3e}",
                pt.omega_ratio - 1.0
            );
            assert!(
                spread < OMEGA_SPREAD_TOLERANCE / 3.0,
                "pm = {pm}, A/h = {a}: {spread:e}"
            );
        }
    }
    let sys = seed_system(28);
    let p_inf = linear_onset(
        &sys,
        Prestress::new(0.5, 0.0),
        &Flow::classical(3.0, 8400.0),
        &FlutterOptions::default(),
    )
    .unwrap();
    let lead_only = backbone_system(28, 0.5, Start::LeadOnly);
    let settled = backbone_system(28, 0.5, Start::QuasiStatic);
    for a in [2.5, 2.75, 3.0] {
        let pt = lead_only.frequency_point(p_inf, a).unwrap();
        let spread = pt.omega_spread.unwrap();
        let qs = settled.frequency_point(p_inf, a).unwrap();
        println!(
            "lead-only n = 28, pm = 0.5, p_inf = {p_inf:.5}, A/h = {a}: omega_ratio − 1 = {:+.4e}, omega_spread = {spread:.3e}; quasi-static start: {:+.4e}, {:.3e}",
            pt.omega_ratio - 1.0,
            qs.omega_ratio - 1.0,
            qs.omega_spread.unwrap()
        );
        assert!(
            spread > OMEGA_SPREAD_TOLERANCE && !single_frequency(spread),
            "A/h = {a}: {spread:e}"
        );
    }
}

/// The shipped backbones (quasi-static start, p∞ = 0, n = 20, 23, 26): every
/// point one frequency (measured: at most 2.9e-4, n = 26 at A/h = 3).
#[test]
fn shipped_backbone_points_are_one_frequency() {
    for r in records(&[&reference("olson-fung-donnell-backbone")]).values() {
        let spread = r["omega_spread"].as_f64().unwrap();
        assert!(spread < OMEGA_SPREAD_TOLERANCE / 10.0, "{r}");
        assert_eq!(r["single_frequency"], true, "{r}");
    }
}

/// A shipped study's own text with its grid lines replaced (floats by `{:?}`,
/// which reads back to the same bits) and, if given, another `start` and a
/// `p_inf` of the grid (free vibration: `p_inf = [0.0]`).
fn subset_study(
    study: &str,
    n: &[u64],
    pm: f64,
    amplitudes: &[f64],
    start: Option<&str>,
    p_inf: Option<f64>,
) -> String {
    let text = std::fs::read_to_string(root().join(format!("studies/{study}.toml"))).unwrap();
    let list = |v: Vec<String>| format!("[{}]", v.join(", "));
    let n = list(n.iter().map(|n| n.to_string()).collect());
    let amplitudes = list(amplitudes.iter().map(|a| format!("{a:?}")).collect());
    text.lines()
        .map(|l| match (l.split(" = ").next(), start) {
            (Some("n"), _) => format!("n = {n}"),
            (Some("pm"), _) => format!("pm = [{pm:?}]"),
            (Some("amplitude"), _) => match p_inf {
                Some(p) => format!("amplitude = {amplitudes}\np_inf = [{p:?}]"),
                None => format!("amplitude = {amplitudes}"),
            },
            (Some("start"), Some(s)) => format!("start = \"{s}\""),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Runs a study text through the binary in a fresh directory; its records by id.
fn run_study(dir: &str, text: &str) -> std::collections::BTreeMap<String, serde_json::Value> {
    let dir = tmpdir(dir);
    let file = write(&dir, "study.toml", text);
    let out = dir.join("study.jsonl");
    run_ok(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    records(&[&out])
}

/// Reruns the jobs of a shipped study at one (n, pm) and the given A/h
/// through the binary (a study of the same physics and a smaller grid, so the
/// jobs keep their ids) and checks each record against the reference: every
/// field within 1e-9 relative (`same_record`), `omega_spread` within 1e-9
/// absolute, `plan` aside (the grid differs).
fn rerun_against_reference(
    study: &str,
    n: u64,
    pm: f64,
    amplitudes: &[f64],
) -> Vec<serde_json::Value> {
    let text = subset_study(study, &[n], pm, amplitudes, None, None);
    let got = run_study(&format!("seed-figures-{study}-{n}"), &text);
    let want = records(&[&reference(study)]);
    assert_eq!(got.len(), amplitudes.len(), "{study}: every job rerun");
    got.iter()
        .map(|(id, r)| {
            let w = want
                .get(id)
                .unwrap_or_else(|| panic!("{study}: job {id} not in the reference"));
            let spread = |v: &serde_json::Value| v["omega_spread"].as_f64().unwrap();
            assert!(
                (spread(r) - spread(w)).abs() <= 1e-9,
                "{study} {id}: omega_spread {} against {}",
                spread(r),
                spread(w)
            );
            let (mut r, mut w) = (r.clone(), w.clone());
            for v in [&mut r, &mut w] {
                let m = v.as_object_mut().unwrap();
                m.remove("plan");
                m.remove("omega_spread");
            }
            same_record(&r, &w, id);
            r
        })
        .collect()
}

/// The amplitude of a reference job nearest `a`, its exact bits read from the
/// text (serde_json's default float parser may miss the last bit), so that
/// the rerun job has the same id.
fn grid_amplitude(study: &str, n: u64, pm: f64, a: f64) -> f64 {
    let text = std::fs::read_to_string(reference(study)).unwrap();
    let field = |line: &str, key: &str| -> f64 {
        let at = line.find(&format!("\"{key}\":")).unwrap() + key.len() + 3;
        let end = line[at..].find([',', '}']).unwrap();
        line[at..at + end].parse().unwrap()
    };
    text.lines()
        .filter(|l| field(l, "n") == n as f64 && field(l, "pm") == pm)
        .map(|l| field(l, "amplitude"))
        .min_by(|x, y| (x - a).abs().total_cmp(&(y - a).abs()))
        .unwrap()
}

/// Seed Fig. 3 with Donnell's strains, lead-only release at each n's onset
/// (`studies/olson-fung-fig3-geometric.toml`, reference output). Measured:
/// n = 20 falls to ω_NL/ω − 1 = −5.62e-3 at A/h = 1.7, rises through 0 near
/// A/h = 2.53 and stays one frequency to A/h = 2.7 (+1.11e-3); from 2.8 on
/// the release beats (omega_spread 1.2e-2 to 2.7e-2). n = 24 falls to
/// −7.33e-3 at A/h = 1.7; from 1.8 on it beats (1.4e-2 to 1.1e-1) and scatters
/// (−1.31e-2 to +3.4e-2), so its rise to +3.4e-2 at A/h = 3 is not one
/// frequency. Bounds: at least 30 % inside the measured values, but for
/// n = 20 at A/h 2.7: the bound 1e-3 is 10 % inside +1.11e-3 (+1.57e-3 with the
/// former in-plane fields, `static_inplane_modes = false`), kept: it only
/// says the curve is through 1.
#[test]
fn geometric_fig3_falls_then_rises_and_flags_the_beating() {
    let study = "olson-fung-fig3-geometric";
    for n in [20, 22, 23, 24, 26] {
        let c = curve(study, n, 0.5);
        assert_eq!(c.len(), 30, "n = {n}: the grid 0.1..3.0");
        // Small amplitudes: ω_NL/ω → 1 (measured 3.8e-5 to 1.2e-4 at A/h = 0.1, n = 20..26).
        assert!((c[0].1 - 1.0).abs() < 2e-4, "n = {n}: {:?}", c[0]);
        // A/h ≤ 1.1: one frequency for every n (measured spread ≤ 9.1e-3, n = 26;
        // n = 26 beats from A/h = 1.2, n = 22 and 23 from 2.0 and 1.8).
        assert!(
            c.iter().filter(|p| p.0 <= 1.1 + 1e-9).all(|p| p.3),
            "n = {n}"
        );
    }
    let single = |n| -> Vec<(f64, f64, f64, bool)> {
        curve(study, n, 0.5)
            .into_iter()
            .take_while(|p| p.3)
            .collect()
    };
    let min = |c: &[(f64, f64, f64, bool)]| *c.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    // n = 20: a minimum below 1, then a rise through 1, all one frequency.
    let c20 = single(20);
    let (a_min, r_min, _, _) = min(&c20);
    assert!(
        r_min < 1.0 - 4e-3 && (1.3..=2.2).contains(&a_min),
        "n = 20: minimum {r_min} at {a_min}"
    );
    let after: Vec<_> = c20.iter().filter(|p| p.0 >= a_min).collect();
    assert!(
        after.windows(2).all(|w| w[1].1 > w[0].1),
        "n = 20 rises monotonically after its minimum"
    );
    let last = c20.last().unwrap();
    assert!(
        last.1 > 1.0 + 1e-3 && last.0 >= 2.6,
        "n = 20 rises through 1: {last:?}"
    );
    let c = curve(study, 20, 0.5);
    assert!(
        c.iter().filter(|p| p.0 >= 2.75).all(|p| !p.3),
        "n = 20 beats from A/h = 2.8"
    );
    // n = 24: a minimum below 1; the rise lies where the release beats.
    let c24 = single(24);
    let (a_min, r_min, _, _) = min(&c24);
    assert!(
        r_min < 1.0 - 5e-3 && (1.3..=2.0).contains(&a_min),
        "n = 24: minimum {r_min} at {a_min}"
    );
    let c = curve(study, 24, 0.5);
    let top = c.last().unwrap();
    assert!(
        top.1 > 1.0 + 3e-3 && !top.3 && top.2 > 5.0 * OMEGA_SPREAD_TOLERANCE,
        "n = 24 at A/h = 3: {top:?}"
    );
    assert!(
        c.iter().filter(|p| p.0 >= 1.75).all(|p| !p.3),
        "n = 24 beats from A/h = 1.8"
    );
}

/// Seed Fig. 4 with Donnell's strains (n = 23): "when the shell is not
/// subjected to internal pressure, the nondimensional frequency is greater
/// than those of the pressurized shell" (seed §IV.2). Measured: pm = 0 falls
/// to −2.05e-3 at A/h = 0.8 and rises through 1 at 1.1 (+2.0e-2 at 1.6, one
/// frequency); pm = 0.5 falls to −5.98e-3 at 1.4 and on to −6.92e-3 at 1.7,
/// its last one-frequency point. Both beat from A/h = 1.7–1.8.
#[test]
fn geometric_fig4_unpressurised_above_pressurised() {
    let study = "olson-fung-fig4-geometric";
    let (c0, c5) = (curve(study, 23, 0.0), curve(study, 23, 0.5));
    for (p0, p5) in c0.iter().zip(&c5) {
        assert_eq!(p0.0, p5.0);
        if (0.5..=1.6).contains(&p0.0) {
            assert!(p0.3 && p5.3, "one frequency at A/h = {}", p0.0);
            assert!(
                p0.1 > p5.1,
                "A/h = {}: pm = 0 {} against pm = 0.5 {}",
                p0.0,
                p0.1,
                p5.1
            );
        }
    }
    let min0 = c0.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    assert!(min0 < 1.0 - 1.4e-3, "pm = 0 first falls: {min0}");
    let at = |c: &[(f64, f64, f64, bool)], a: f64| {
        c.iter().find(|p| (p.0 - a).abs() < 1e-9).copied().unwrap()
    };
    assert!(
        at(&c0, 1.6).1 > 1.0 + 1.4e-2 && at(&c0, 1.6).3,
        "pm = 0 then rises: {:?}",
        at(&c0, 1.6)
    );
}

/// Three points of the geometric Fig. 3 rerun: the reference is what the code
/// writes (n = 20 at its minimum and past 1; n = 24 where it beats).
#[test]
fn geometric_reference_records_are_what_the_code_writes() {
    let study = "olson-fung-fig3-geometric";
    let at = |n, a| grid_amplitude(study, n, 0.5, a);
    let n20 = rerun_against_reference(study, 20, 0.5, &[at(20, 1.7), at(20, 2.6)]);
    assert!(n20.iter().all(|r| r["single_frequency"] == true));
    let n24 = rerun_against_reference(study, 24, 0.5, &[at(24, 2.5)]);
    assert_eq!(n24[0]["single_frequency"], false);
}

/// The seed-model studies (linear structure, third-order piston theory) are
/// unchanged: two points of Fig. 3 rerun against the reference, and every
/// point of both references one frequency (measured spread ≤ 6e-9: the linear
/// beat of the piston-coupled axial modes, 3.4e-4 in each run's periods,
/// cancels in the ratio).
#[test]
fn seed_model_outputs_unchanged() {
    let study = "olson-fung-nonlinear-fig3";
    let at = |a| grid_amplitude(study, 23, 0.5, a);
    rerun_against_reference(study, 23, 0.5, &[at(1.0), at(2.0)]);
    for s in ["olson-fung-nonlinear-fig3", "olson-fung-nonlinear-fig4"] {
        for r in records(&[&reference(s)]).values() {
            assert!(r["omega_spread"].as_f64().unwrap() < 1e-8, "{s}: {r}");
            assert_eq!(r["single_frequency"], true, "{s}: {r}");
        }
    }
}

/// The table of `docs/seed-figures.md`: the seed's cases (Fig. 3: pm = 0.5,
/// n = 20..26; Fig. 4: n = 23, pm = 0 and 0.5) in three models, ω_NL/ω − 1 at
/// A/h = 0.5..3: the seed's model (linear structure, third-order piston
/// theory: `olson-fung-nonlinear-fig3/4`, to A/h = 2), Donnell from the
/// lead-only release (`olson-fung-fig3/4-geometric`), and the Donnell
/// backbone: the same study, basis and p∞ (each job's onset) from the
/// quasi-static start, and the same at p∞ = 0 (free vibration), both run
/// here. Prints the table (under a minute on one core):
///
/// ```text
/// cargo test --release --test seed_figures -- --ignored --nocapture side_by_side
/// ```
#[test]
#[ignore]
fn side_by_side_table() {
    let amps = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0];
    let cases: [(&str, &str, &[u64], f64); 2] = [
        (
            "olson-fung-fig3-geometric",
            "olson-fung-nonlinear-fig3",
            &[20, 22, 23, 24, 26],
            0.5,
        ),
        (
            "olson-fung-fig4-geometric",
            "olson-fung-nonlinear-fig4",
            &[23],
            0.0,
        ),
    ];
    println!(
        "| n | pm | A/h | seed model | Donnell, lead-only release (omega_spread) | Donnell backbone, quasi-static start (omega_spread) | the same at p∞ = 0 |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|");
    for (geometric, seed, ns, pm) in cases {
        let exact: Vec<f64> = amps
            .iter()
            .map(|&a| grid_amplitude(geometric, ns[0], pm, a))
            .collect();
        let run_variant = |name: &str, p_inf: Option<f64>| {
            let text = subset_study(geometric, ns, pm, &exact, Some("quasi-static"), p_inf);
            run_study(&format!("seed-figures-{name}-{geometric}"), &text)
        };
        let (backbone, free) = (
            run_variant("backbone", None),
            run_variant("free", Some(0.0)),
        );
        let find =
            |recs: &std::collections::BTreeMap<String, serde_json::Value>, n: u64, a: f64| {
                recs.values()
                    .find(|r| {
                        r["n"].as_u64() == Some(n)
                            && r["pm"].as_f64() == Some(pm)
                            && (r["amplitude"].as_f64().unwrap() - a).abs() < 1e-9
                    })
                    .cloned()
            };
        let (lead, model) = (
            records(&[&reference(geometric)]),
            records(&[&reference(seed)]),
        );
        let shift = |r: &Option<serde_json::Value>, spread: bool| match r {
            Some(r) if r["status"] == "ok" => {
                let s = format!("{:+.3e}", r["omega_ratio"].as_f64().unwrap() - 1.0);
                match (spread, r["single_frequency"].as_bool()) {
                    (false, _) => s,
                    (true, Some(one)) => format!(
                        "{s} ({:.1e}{})",
                        r["omega_spread"].as_f64().unwrap(),
                        if one { "" } else { ", not one frequency" }
                    ),
                    (true, None) => s,
                }
            }
            Some(r) => format!("error: {}", r["error"]),
            None => "-".to_string(),
        };
        for &n in ns {
            for &a in &amps {
                let l = find(&lead, n, a);
                assert_eq!(
                    l.as_ref().map(|l| l["p_inf"].clone()),
                    find(&backbone, n, a).map(|b| b["p_inf"].clone()),
                    "the same p_inf"
                );
                println!(
                    "| {n} | {pm} | {a} | {} | {} | {} | {} |",
                    shift(&find(&model, n, a), false),
                    shift(&l, true),
                    shift(&find(&backbone, n, a), true),
                    shift(&find(&free, n, a), true)
                );
            }
        }
    }
}

/// `table` marks the points that are not one frequency and `plot --axes seed`
/// draws the seed's axes (ω_NL/ω across, A/h up); other records are refused
/// with the flag named.
#[test]
fn table_flags_and_seed_axes_plot() {
    let fig3 = reference("olson-fung-fig3-geometric");
    let md = stdout(&run_ok(&["table", fig3.to_str().unwrap()]));
    let flagged = md
        .lines()
        .filter(|l| l.contains("not one frequency: omega_spread > 0.01"))
        .count();
    let not_one = records(&[&fig3])
        .values()
        .filter(|r| r["single_frequency"] == false)
        .count();
    assert!(not_one > 0);
    assert_eq!(flagged, not_one, "{md}");
    let csv = stdout(&run_ok(&[
        "table",
        fig3.to_str().unwrap(),
        "--format",
        "csv",
    ]));
    assert!(
        csv.lines()
            .nth(0)
            .unwrap()
            .contains(",omega_ratio,omega_spread,single_frequency,note"),
        "{csv}"
    );
    assert_eq!(
        csv.lines().filter(|l| l.contains(",false,")).count(),
        not_one
    );

    let dir = tmpdir("seed-figures-plot");
    let svg = dir.join("seed.svg");
    let o = run_ok(&[
        "plot",
        fig3.to_str().unwrap(),
        "--axes",
        "seed",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert!(
        stderr(&o).contains("5 curves: Frequency-amplitude curves in the seed's axes"),
        "{}",
        stderr(&o)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    svg_elements(&text);
    assert!(text.contains("nondimensional frequency omega_NL / omega"));
    assert!(text.contains("hollow, dashed: not one frequency"));
    let flutter = reference("olson-fung-flutter");
    let o = run(&[
        "plot",
        flutter.to_str().unwrap(),
        "--axes",
        "seed",
        "--out",
        dir.join("no.svg").to_str().unwrap(),
    ]);
    assert_ne!(o.status.code(), Some(0));
    assert!(
        stderr(&o).contains("--axes seed draws frequency-amplitude records"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("no.svg").exists());
}

/// The spreads from which `OMEGA_SPREAD_TOLERANCE` was chosen (its doc and
/// `docs/seed-figures.md`): the largest omega_spread of the quasi-static
/// backbone points at p∞ = 0 and of the lead-only points at each n's onset
/// (pm = 0.5), backbone basis, A/h = 0.25, 0.5, …, 3 (about 30 s):
///
/// ```text
/// cargo test --release --test seed_figures -- --ignored --nocapture spread_tolerance_table
/// ```
#[test]
#[ignore]
fn spread_tolerance_table() {
    let amps: Vec<f64> = (1..=12).map(|k| 0.25 * k as f64).collect();
    let flow = Flow::classical(3.0, 8400.0);
    println!("| start | p∞ | pm | n | largest omega_spread (at A/h) | omega_ratio − 1 there |");
    println!("|---|---|---:|---:|---:|---:|");
    let cases: Vec<(Start, f64, usize)> = [20, 23, 26, 28]
        .iter()
        .map(|&n| (Start::QuasiStatic, 0.0, n))
        .chain([20, 24, 28].iter().map(|&n| (Start::QuasiStatic, 0.5, n)))
        .chain([20, 24, 28].iter().map(|&n| (Start::LeadOnly, 0.5, n)))
        .collect();
    for (start, pm, n) in cases {
        let system = backbone_system(n, pm, start);
        let p_inf = match start {
            Start::QuasiStatic => 0.0,
            Start::LeadOnly => {
                let sys = seed_system(n);
                linear_onset(
                    &sys,
                    Prestress::new(pm, 0.0),
                    &flow,
                    &FlutterOptions::default(),
                )
                .unwrap()
            }
        };
        let (spread, a, shift) = amps
            .iter()
            .map(|&a| {
                let pt = system.frequency_point(p_inf, a).unwrap();
                (pt.omega_spread.unwrap(), a, pt.omega_ratio - 1.0)
            })
            .max_by(|x, y| x.0.total_cmp(&y.0))
            .unwrap();
        let name = if start == Start::QuasiStatic {
            "quasi-static"
        } else {
            "lead-only"
        };
        let p = if p_inf == 0.0 {
            "0".to_string()
        } else {
            format!("onset {p_inf:.4}")
        };
        println!("| {name} | {p} | {pm} | {n} | {spread:.2e} ({a}) | {shift:+.3e} |");
    }
}

/// The basis check of the geometric studies: their 14 modes (3 axial modes of
/// cos n, sin n, cos 2n; 5 of n = 0) against 6 axial modes of each family
/// (23 modes, the seed-model basis' count), lead-only release at each n's
/// onset, pm = 0.5 (a few minutes on one core):
///
/// ```text
/// cargo test --release --test seed_figures -- --ignored --nocapture basis_check_table
/// ```
#[test]
#[ignore]
fn basis_check_table() {
    let flow = Flow::classical(3.0, 8400.0);
    println!("| n | A/h | 14 modes: ω_NL/ω − 1 (omega_spread) | 23 modes | relative change |");
    println!("|---:|---:|---:|---:|---:|");
    for n in [20usize, 24] {
        let sys = seed_system(n);
        let p = Prestress::new(0.5, 0.0);
        let p_inf = linear_onset(&sys, p, &flow, &FlutterOptions::default()).unwrap();
        let system = |axial: usize| {
            let mut opts = NonlinearOptions::default();
            opts.basis.axial_modes = axial;
            opts.basis.axisymmetric_modes = Some(5);
            opts.structure.model = StructureModel::Donnell;
            opts.start = Some(Start::LeadOnly);
            NonlinearModalSystem::new(&sys, p, &flow, NonlinearModel::Coupled, &opts).unwrap()
        };
        let (small, large) = (system(3), system(6));
        for a in [0.5, 1.0, 1.5, 2.0, 2.5] {
            let (s, l) = (
                small.frequency_point(p_inf, a).unwrap(),
                large.frequency_point(p_inf, a).unwrap(),
            );
            let (ds, dl) = (s.omega_ratio - 1.0, l.omega_ratio - 1.0);
            println!(
                "| {n} | {a} | {ds:+.4e} ({:.1e}) | {dl:+.4e} ({:.1e}) | {:.1} % |",
                s.omega_spread.unwrap(),
                l.omega_spread.unwrap(),
                100.0 * (ds - dl).abs() / dl.abs()
            );
        }
    }
}
