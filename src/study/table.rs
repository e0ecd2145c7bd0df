//! `shellflutter table`: result files as Markdown or CSV tables.
//!
//! - flutter: the flutter boundary: for each (pm, px, mach), p_inf_crit and
//!   the flutter frequency for every n, and the critical n (the lowest
//!   p_inf_crit);
//! - modes: the lowest frequencies for every n, for each (pm, px);
//! - nonlinear: omega_ratio for every (n, pm, px, mach, p_inf, A/h).
//!
//! Markdown rounds to 6 significant digits for reading; CSV keeps every
//! digit for further processing.

use std::cmp::Ordering;
use std::fmt::Write;

use crate::study::results::{ResultLine, Results};
use crate::study::spec::{Analysis, Units, force_unit, pressure_unit};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Markdown,
    Csv,
}

/// Frequencies shown per n in a modes table.
const MODES_SHOWN: usize = 6;

/// All tables for the analyses present in `results`, one set per plan:
/// records of different plans (another shell, mesh, flow or grid) are
/// never merged into one table. Markdown names each plan's shell above its
/// tables; CSV gets a first column `plan` when there are several.
pub fn render(results: &Results, format: Format) -> String {
    let plans = results.plans();
    let mut out = String::new();
    if plans.len() > 1 && format == Format::Markdown {
        let _ = writeln!(
            out,
            "Records of {} plans: each has its own tables, never merged.\n",
            plans.len()
        );
    }
    for (i, plan) in plans.iter().enumerate() {
        let incomplete = results.coverage(plan).incomplete();
        let units = results.units(plan);
        let part = if plans.len() > 1 {
            render_plan(&results.of_plan(plan), format, incomplete.as_deref(), units)
        } else {
            render_plan(results, format, incomplete.as_deref(), units)
        };
        if i > 0 {
            out.push('\n');
        }
        match format {
            Format::Markdown => {
                let _ = writeln!(out, "**{}**\n", md_cell(&results.describe_plan(plan)));
                if let Some(c) = &incomplete {
                    // Only flutter tables name a critical n.
                    let critical = results.of_plan(plan).has(Analysis::Flutter);
                    let _ = writeln!(
                        out,
                        "**{c}**: every table below holds only the jobs present{}.\n",
                        if critical {
                            ", and a critical n is the least over them"
                        } else {
                            ""
                        }
                    );
                }
                out.push_str(&part);
            }
            Format::Csv if plans.len() > 1 => {
                out.push_str(&csv_with_plan(&part, plan.as_deref().unwrap_or("")))
            }
            Format::Csv => out.push_str(&part),
        }
    }
    out
}

/// Puts a first column `plan` in CSV text: `plan` on the header line of
/// each block (the first line, or the one after an empty line), the value
/// on the others; a quoted field may hold a newline.
fn csv_with_plan(text: &str, plan: &str) -> String {
    let mut out = String::with_capacity(text.len() + text.len() / 8);
    let (mut at_start, mut header, mut quoted) = (true, true, false);
    for c in text.chars() {
        if at_start {
            if c == '\n' {
                out.push(c);
                header = true;
                continue;
            }
            out.push_str(if header { "plan," } else { plan });
            if !header {
                out.push(',');
            }
            at_start = false;
            header = false;
        }
        out.push(c);
        match c {
            '"' => quoted = !quoted,
            '\n' if !quoted => at_start = true,
            _ => {}
        }
    }
    out
}

/// The tables of the records of one plan; `incomplete` says how much of
/// the plan is missing; Markdown headers name the plan's `units`.
fn render_plan(
    results: &Results,
    format: Format,
    incomplete: Option<&str>,
    units: Option<Units>,
) -> String {
    let mut out = String::new();
    for analysis in [Analysis::Flutter, Analysis::Modes, Analysis::Nonlinear] {
        if !results.has(analysis) {
            continue;
        }
        if !out.is_empty() {
            out.push('\n');
        }
        let lines: Vec<&ResultLine> = results.of(analysis).collect();
        match analysis {
            Analysis::Flutter => flutter(&lines, format, incomplete, units, &mut out),
            Analysis::Modes => modes(&lines, format, units, &mut out),
            Analysis::Nonlinear => nonlinear(&lines, format, units, &mut out),
        }
    }
    out
}

fn cmp(a: f64, b: f64) -> Ordering {
    a.total_cmp(&b)
}

/// The order of a (n, pm, px, mach) case, the grid's own.
fn case_cmp(a: &ResultLine, b: &ResultLine) -> Ordering {
    a.n.cmp(&b.n)
        .then(cmp(a.pm, b.pm))
        .then(cmp(a.px, b.px))
        .then(opt_cmp(a.mach, b.mach))
}

pub(crate) fn opt_cmp(a: Option<f64>, b: Option<f64>) -> Ordering {
    cmp(
        a.unwrap_or(f64::NEG_INFINITY),
        b.unwrap_or(f64::NEG_INFINITY),
    )
}

/// Splits sorted lines into runs with the same key.
fn groups<'a, K: PartialEq>(
    lines: &[&'a ResultLine],
    key: impl Fn(&ResultLine) -> K,
) -> Vec<(K, Vec<&'a ResultLine>)> {
    let mut out: Vec<(K, Vec<&ResultLine>)> = Vec::new();
    for &l in lines {
        let k = key(l);
        match out.last_mut() {
            Some((last, v)) if *last == k => v.push(l),
            _ => out.push((k, vec![l])),
        }
    }
    out
}

/// 6 significant digits, plain for ordinary magnitudes.
pub fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor() as i32;
    if (-3..6).contains(&mag) {
        let decimals = (5 - mag).max(0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.5e}")
    }
}

/// A column head with its unit where the study names its units: `pm (psi)`.
fn head(name: &str, unit: Option<&str>) -> String {
    match unit {
        Some(u) => format!("{name} ({u})"),
        None => name.to_string(),
    }
}

/// A value with its unit where the study names its units: `0.5 psi`.
fn with_unit(value: String, unit: Option<&str>) -> String {
    match unit {
        Some(u) => format!("{value} {u}"),
        None => value,
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn csv_num(x: Option<f64>) -> String {
    x.map(|v| format!("{v}")).unwrap_or_default()
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn message(l: &ResultLine) -> String {
    if l.is_ok() {
        l.note.clone().unwrap_or_default()
    } else {
        format!("error: {}", l.error.as_deref().unwrap_or("(no message)"))
    }
}

/// The note of a frequency point: the record's, led by the flag of a point
/// whose frequency is not one number over the window.
fn frequency_note(l: &ResultLine) -> String {
    let note = message(l);
    if l.single_frequency != Some(false) {
        return note;
    }
    let flag = format!(
        "not one frequency: omega_spread > {}",
        crate::nonlinear::time::frequency::OMEGA_SPREAD_TOLERANCE
    );
    if note.is_empty() {
        flag
    } else {
        format!("{flag}; {note}")
    }
}

/// The critical n of one (pm, px, mach): the lowest p_inf_crit.
fn critical<'a>(rows: &[&'a ResultLine]) -> Option<&'a ResultLine> {
    rows.iter()
        .copied()
        .filter(|l| l.is_ok() && l.p_inf_crit.is_some())
        .min_by(|a, b| opt_cmp(a.p_inf_crit, b.p_inf_crit).then(a.n.cmp(&b.n)))
}

fn flutter(
    lines: &[&ResultLine],
    format: Format,
    incomplete: Option<&str>,
    units: Option<Units>,
    out: &mut String,
) {
    let (pressure, force) = (pressure_unit(units), force_unit(units));
    let named = (units.map(Units::pressure), units.map(Units::force));
    let over = match incomplete {
        Some(c) if c.starts_with(crate::study::results::COMPLETENESS_UNKNOWN) => {
            " (least over the jobs present: completeness unknown)"
        }
        Some(_) => " (least over the jobs present: the plan is incomplete)",
        None => "",
    };
    let mut lines = lines.to_vec();
    lines.sort_by(|a, b| {
        cmp(a.pm, b.pm)
            .then(cmp(a.px, b.px))
            .then(opt_cmp(a.mach, b.mach))
            .then(a.n.cmp(&b.n))
    });
    let groups = groups(&lines, |l| (l.pm, l.px, l.mach));
    match format {
        Format::Csv => {
            out.push_str("pm,px,mach,n,status,p_inf_crit,flutter_freq_hz,critical,elements_used,mesh_error,basis_change,converged,unconverged,note\n");
            for (_, rows) in &groups {
                let crit = critical(rows).map(|c| c.n);
                for l in rows {
                    let _ = writeln!(
                        out,
                        "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                        l.pm,
                        l.px,
                        csv_num(l.mach),
                        l.n,
                        l.status,
                        csv_num(l.p_inf_crit),
                        csv_num(l.flutter_freq_hz),
                        crit == Some(l.n),
                        l.elements_used.map_or(String::new(), |e| e.to_string()),
                        csv_num(l.mesh_error),
                        csv_num(l.basis_change),
                        l.converged.map_or(String::new(), |c| c.to_string()),
                        csv_field(&unconverged(l)),
                        csv_field(&message(l))
                    );
                }
            }
        }
        Format::Markdown => {
            out.push_str("# Flutter boundary\n");
            let mut summary = Vec::new();
            for ((pm, px, mach), rows) in &groups {
                let mach_s = mach.map_or("-".to_string(), sig);
                let _ = writeln!(
                    out,
                    "\n## pm = {}, px = {}, mach = {}\n",
                    with_unit(sig(*pm), named.0),
                    with_unit(sig(*px), named.1),
                    mach_s
                );
                let _ = writeln!(
                    out,
                    "| n | p_inf_crit ({pressure}) | flutter frequency (Hz) | elements | mesh_error | basis_change | converged | note |\n|---:|---:|---:|---:|---:|---:|:---|:---|",
                );
                let crit = critical(rows);
                for l in rows {
                    let mark = if crit.is_some_and(|c| c.n == l.n) {
                        " **critical**"
                    } else {
                        ""
                    };
                    let flag = flag(l);
                    let _ = writeln!(
                        out,
                        "| {} | {} | {} | {} | {} | {} | {} | {}{} |",
                        l.n,
                        md_opt(l, l.p_inf_crit),
                        md_opt(l, l.flutter_freq_hz),
                        l.elements_used.map_or("-".to_string(), |e| e.to_string()),
                        l.mesh_error.map_or("-".to_string(), |e| format!("{e:.1e}")),
                        l.basis_change
                            .map_or("-".to_string(), |e| format!("{e:.1e}")),
                        flag,
                        md_cell(&message(l)),
                        mark
                    );
                }
                match crit {
                    Some(c) => {
                        let _ = writeln!(
                            out,
                            "\nCritical n = {}{over}: p_inf_crit = {}, flutter_freq_hz = {}{}",
                            c.n,
                            md_opt(c, c.p_inf_crit),
                            md_opt(c, c.flutter_freq_hz),
                            if c.converged == Some(false) {
                                match unconverged(c) {
                                    u if u.is_empty() => " (**not converged**)".to_string(),
                                    u => format!(" (**not converged**: {})", md_cell(&u)),
                                }
                            } else {
                                String::new()
                            }
                        );
                    }
                    None => out.push_str("\nNo flutter in the searched range for any n.\n"),
                }
                summary.push((*pm, *px, mach_s, crit));
            }
            out.push_str("\n## Critical n\n\n");
            if let Some(c) = incomplete {
                let _ = writeln!(out, "{c}: the least over the jobs present.\n");
            }
            let _ = writeln!(
                out,
                "| pm ({pressure}) | px ({force}) | mach | critical n | p_inf_crit ({pressure}) | flutter frequency (Hz) | converged |\n|---:|---:|---:|---:|---:|---:|:---|"
            );
            for (pm, px, mach, crit) in summary {
                match crit {
                    Some(c) => {
                        // An unconverged critical row says so here too: its n
                        // and onset may move with a finer mesh or a larger basis.
                        let _ = writeln!(
                            out,
                            "| {} | {} | {} | {} | {} | {} | {} |",
                            sig(pm),
                            sig(px),
                            mach,
                            c.n,
                            md_opt(c, c.p_inf_crit),
                            md_opt(c, c.flutter_freq_hz),
                            flag(c)
                        );
                    }
                    None => {
                        let _ = writeln!(
                            out,
                            "| {} | {} | {} | none | - | - | - |",
                            sig(pm),
                            sig(px),
                            mach
                        );
                    }
                }
            }
        }
    }
}

/// The converged column: `yes`, or `**no**` and the tests that failed.
fn flag(l: &ResultLine) -> String {
    match l.converged {
        Some(true) => "yes".to_string(),
        Some(false) => match unconverged(l) {
            u if u.is_empty() => "**no**".to_string(),
            u => format!("**no**: {}", md_cell(&u)),
        },
        None => "-".to_string(),
    }
}

fn unconverged(l: &ResultLine) -> String {
    l.unconverged.as_deref().unwrap_or_default().join("; ")
}

fn md_opt(l: &ResultLine, x: Option<f64>) -> String {
    match (l.is_ok(), x) {
        (_, Some(v)) => sig(v),
        (true, None) => "none".to_string(),
        (false, None) => "-".to_string(),
    }
}

fn modes(lines: &[&ResultLine], format: Format, units: Option<Units>, out: &mut String) {
    let mut lines = lines.to_vec();
    lines.sort_by(|a, b| cmp(a.pm, b.pm).then(cmp(a.px, b.px)).then(a.n.cmp(&b.n)));
    let width = |rows: &[&ResultLine]| {
        rows.iter()
            .filter_map(|l| l.freqs_hz.as_ref().map(Vec::len))
            .max()
            .unwrap_or(0)
    };
    match format {
        Format::Csv => {
            let k = width(&lines);
            out.push_str("pm,px,n,status");
            for i in 1..=k {
                let _ = write!(out, ",f{i}_hz");
            }
            out.push_str(",elements_used,mesh_error,converged,unconverged,note\n");
            for l in &lines {
                let _ = write!(out, "{},{},{},{}", l.pm, l.px, l.n, l.status);
                let f = l.freqs_hz.as_deref().unwrap_or(&[]);
                for i in 0..k {
                    let _ = write!(out, ",{}", csv_num(f.get(i).copied()));
                }
                let _ = writeln!(
                    out,
                    ",{},{},{},{},{}",
                    l.elements_used.map_or(String::new(), |e| e.to_string()),
                    csv_num(l.mesh_error),
                    l.converged.map_or(String::new(), |c| c.to_string()),
                    csv_field(&unconverged(l)),
                    csv_field(&message(l))
                );
            }
        }
        Format::Markdown => {
            out.push_str("# Natural frequencies (Hz)\n");
            for ((pm, px), rows) in groups(&lines, |l| (l.pm, l.px)) {
                let k = width(&rows).min(MODES_SHOWN);
                let _ = writeln!(
                    out,
                    "\n## pm = {}, px = {}\n",
                    with_unit(sig(pm), units.map(Units::pressure)),
                    with_unit(sig(px), units.map(Units::force))
                );
                out.push_str("| n |");
                for i in 1..=k {
                    let _ = write!(out, " f{i} (Hz) |");
                }
                out.push_str(" elements | mesh_error | converged | note |\n|---:|");
                out.push_str(&"---:|".repeat(k));
                out.push_str("---:|---:|:---|:---|\n");
                for l in &rows {
                    let _ = write!(out, "| {} |", l.n);
                    let f = l.freqs_hz.as_deref().unwrap_or(&[]);
                    for i in 0..k {
                        let _ = write!(out, " {} |", f.get(i).map_or("-".to_string(), |v| sig(*v)));
                    }
                    let _ = writeln!(
                        out,
                        " {} | {} | {} | {} |",
                        l.elements_used.map_or("-".to_string(), |e| e.to_string()),
                        l.mesh_error.map_or("-".to_string(), |e| format!("{e:.1e}")),
                        flag(l),
                        md_cell(&message(l))
                    );
                }
                // The lowest frequency over n, the shell's fundamental.
                if let Some(low) = rows
                    .iter()
                    .filter_map(|l| {
                        l.freqs_hz
                            .as_ref()
                            .and_then(|f| f.first())
                            .map(|f| (l.n, *f))
                    })
                    .min_by(|a, b| cmp(a.1, b.1))
                {
                    let _ = writeln!(
                        out,
                        "\nLowest frequency: {} Hz at n = {}",
                        sig(low.1),
                        low.0
                    );
                }
            }
        }
    }
}

fn nonlinear(lines: &[&ResultLine], format: Format, units: Option<Units>, out: &mut String) {
    let (p, f) = (units.map(Units::pressure), units.map(Units::force));
    if lines.iter().any(|l| l.branch.is_some()) {
        branches(lines, format, p, out);
        if lines.iter().any(|l| l.branches.is_some()) {
            out.push('\n');
            boundary(lines, format, (p, f), out);
        }
        return;
    }
    if lines.iter().any(|l| l.lco_status.is_some()) {
        return limit_cycles(lines, format, (p, f), out);
    }
    if lines.iter().any(|l| l.is_hopf()) {
        return hopf_points(lines, format, (p, f), out);
    }
    let mut lines = lines.to_vec();
    lines.sort_by(|a, b| {
        case_cmp(a, b)
            .then(opt_cmp(a.p_inf, b.p_inf))
            .then(opt_cmp(a.amplitude, b.amplitude))
    });
    match format {
        Format::Csv => {
            out.push_str(
                "n,pm,px,mach,p_inf,amplitude,model,status,omega_linear_hz,omega_ratio,omega_spread,single_frequency,note\n",
            );
            for l in &lines {
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    l.n,
                    l.pm,
                    l.px,
                    csv_num(l.mach),
                    csv_num(l.p_inf),
                    csv_num(l.amplitude),
                    l.model.as_deref().unwrap_or(""),
                    l.status,
                    csv_num(l.omega_linear_hz),
                    csv_num(l.omega_ratio),
                    csv_num(l.omega_spread),
                    l.single_frequency.map_or(String::new(), |b| b.to_string()),
                    csv_field(&frequency_note(l))
                );
            }
        }
        Format::Markdown => {
            out.push_str("# Frequency–amplitude (omega_NL / omega)\n\n");
            let _ = writeln!(
                out,
                "| n | {} | {} | mach | {} | A/h | omega_linear_hz | omega_ratio − 1 | omega_spread | note |",
                head("pm", p),
                head("px", f),
                head("p_inf", p)
            );
            out.push_str("|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---|\n");
            let o = |x: Option<f64>| x.map_or("-".to_string(), sig);
            // The shift from 1 is what matters (often 1e-10): print it, not the ratio.
            let shift = |x: Option<f64>| x.map_or("-".to_string(), |r| format!("{:.6e}", r - 1.0));
            for l in &lines {
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    l.n,
                    sig(l.pm),
                    sig(l.px),
                    o(l.mach),
                    o(l.p_inf),
                    o(l.amplitude),
                    o(l.omega_linear_hz),
                    shift(l.omega_ratio),
                    l.omega_spread
                        .map_or("-".to_string(), |s| format!("{s:.2e}")),
                    md_cell(&frequency_note(l))
                );
            }
        }
    }
}

/// Hopf jobs (`lco = "hopf"`): the perfect shell's Hopf point and, with an
/// imperfection, the imperfect shell's two and their split relative to it,
/// one row per (n, pm, px, mach, A₀/h).
fn hopf_points(
    lines: &[&ResultLine],
    format: Format,
    (p, f): (Option<&str>, Option<&str>),
    out: &mut String,
) {
    let mut lines = lines.to_vec();
    lines.sort_by(|a, b| case_cmp(a, b).then(opt_cmp(a.imperfection, b.imperfection)));
    let point = |l: &ResultLine, i: usize| {
        l.imperfect_hopf_p_inf
            .as_ref()
            .and_then(|v| v.get(i).copied())
    };
    let freq = |l: &ResultLine, i: usize| {
        l.imperfect_hopf_freq_hz
            .as_ref()
            .and_then(|v| v.get(i).copied())
    };
    let split = |l: &ResultLine| match (point(l, 0), point(l, 1), l.hopf_p_inf) {
        (Some(a), Some(b), Some(c)) => Some((b - a) / c),
        _ => None,
    };
    match format {
        Format::Csv => {
            out.push_str("n,pm,px,mach,imperfection,hopf_p_inf,hopf_freq_hz,imperfect_hopf_p_inf_1,imperfect_hopf_p_inf_2,imperfect_hopf_freq_hz_1,imperfect_hopf_freq_hz_2,split_over_pc,imperfect_static_amplitude,status,note\n");
            for l in &lines {
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    l.n,
                    l.pm,
                    l.px,
                    csv_num(l.mach),
                    csv_num(l.imperfection),
                    csv_num(l.hopf_p_inf),
                    csv_num(l.hopf_freq_hz),
                    csv_num(point(l, 0)),
                    csv_num(point(l, 1)),
                    csv_num(freq(l, 0)),
                    csv_num(freq(l, 1)),
                    csv_num(split(l)),
                    csv_num(l.imperfect_static_amplitude),
                    l.status,
                    csv_field(&message(l))
                );
            }
        }
        Format::Markdown => {
            out.push_str("# Hopf points of the basis (perfect and imperfect shell)\n\n");
            out.push_str(
                "p_c: the perfect shell's Hopf point; p_1, p_2: the imperfect shell's first two \
                 (one, then two pairs unstable), about its static equilibrium; split = (p_2 − p_1)/p_c; \
                 static A/h = max |q_s|/h at p_1.\n\n",
            );
            let _ = writeln!(
                out,
                "| n | {} | {} | mach | A0/h | {} | f_c (Hz) | {} | {} | f_1 (Hz) | f_2 (Hz) | split | static A/h | note |",
                head("pm", p),
                head("px", f),
                head("p_c", p),
                head("p_1", p),
                head("p_2", p)
            );
            out.push_str(
                "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---|\n",
            );
            let o = |x: Option<f64>| x.map_or("-".to_string(), sig);
            for l in &lines {
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    l.n,
                    sig(l.pm),
                    sig(l.px),
                    o(l.mach),
                    o(l.imperfection),
                    o(l.hopf_p_inf),
                    o(l.hopf_freq_hz),
                    o(point(l, 0)),
                    o(point(l, 1)),
                    o(freq(l, 0)),
                    o(freq(l, 1)),
                    split(l).map_or("-".to_string(), |s| format!("{s:.3e}")),
                    o(l.imperfect_static_amplitude),
                    md_cell(&message(l))
                );
            }
        }
    }
}

/// Limit-cycle records: status, amplitude and frequency for every p∞, so a sweep
/// shows where the motion settles (supercritical) or diverges.
fn limit_cycles(
    lines: &[&ResultLine],
    format: Format,
    (p, f): (Option<&str>, Option<&str>),
    out: &mut String,
) {
    let mut lines = lines.to_vec();
    lines.sort_by(|a, b| case_cmp(a, b).then(opt_cmp(a.p_inf, b.p_inf)));
    let status = |l: &ResultLine| l.lco_status.clone().unwrap_or_else(|| l.status.clone());
    let beyond = |l: &ResultLine| {
        l.beyond_linear_structure
            .map_or(String::new(), |b| b.to_string())
    };
    match format {
        Format::Csv => {
            out.push_str("n,pm,px,mach,p_inf,lco_status,lco_amplitude,lco_freq_hz,beyond_linear_structure,note\n");
            for l in &lines {
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{},{}",
                    l.n,
                    l.pm,
                    l.px,
                    csv_num(l.mach),
                    csv_num(l.p_inf),
                    status(l),
                    csv_num(l.lco_amplitude),
                    csv_num(l.lco_freq_hz),
                    beyond(l),
                    csv_field(&message(l))
                );
            }
        }
        Format::Markdown => {
            out.push_str("# Limit cycles\n\n");
            let _ = writeln!(
                out,
                "| n | {} | {} | mach | {} | status | A/h | frequency (Hz) | beyond linear structure | note |",
                head("pm", p),
                head("px", f),
                head("p_inf", p)
            );
            out.push_str("|---:|---:|---:|---:|---:|:---|---:|---:|:---|:---|\n");
            let o = |x: Option<f64>| x.map_or("-".to_string(), sig);
            for l in &lines {
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    l.n,
                    sig(l.pm),
                    sig(l.px),
                    o(l.mach),
                    o(l.p_inf),
                    status(l),
                    o(l.lco_amplitude),
                    o(l.lco_freq_hz),
                    beyond(l),
                    md_cell(&message(l))
                );
            }
        }
    }
}

/// Continued branches (`lco = "continuation"`): the bifurcation table, one
/// row per orbit in continuation order under a heading per branch (its Hopf
/// point and type); a fold is marked on its orbit; a failed branch is one row
/// with its error.
fn branches(lines: &[&ResultLine], format: Format, p: Option<&str>, out: &mut String) {
    let mut lines = lines.to_vec();
    lines.sort_by(|a, b| case_cmp(a, b));
    let is_fold = |l: &ResultLine, k: usize| {
        l.fold
            .as_ref()
            .is_some_and(|f| f.iter().any(|f| f.orbit == k))
    };
    match format {
        Format::Csv => {
            out.push_str("n,pm,px,mach,hopf_p_inf,hopf_freq_hz,hopf_type,orbit,p_inf,amplitude,lco_freq_hz,floquet_max,stable,fold,note\n");
            for l in &lines {
                let head = format!(
                    "{},{},{},{},{},{},{}",
                    l.n,
                    l.pm,
                    l.px,
                    csv_num(l.mach),
                    csv_num(l.p_inf),
                    csv_num(l.hopf_freq_hz),
                    l.hopf_type.as_deref().unwrap_or("")
                );
                match (&l.branch, l.is_ok()) {
                    (Some(b), true) => {
                        for (k, o) in b.iter().enumerate() {
                            let _ = writeln!(
                                out,
                                "{head},{k},{},{},{},{},{},{},",
                                o.p_inf,
                                o.amplitude,
                                o.lco_freq_hz,
                                o.floquet_max,
                                o.stable,
                                is_fold(l, k)
                            );
                        }
                    }
                    _ => {
                        let _ = writeln!(out, "{head},,,,,,,,{}", csv_field(&message(l)));
                    }
                }
            }
        }
        Format::Markdown => {
            out.push_str("# Bifurcation diagram (continued periodic orbits)\n\n");
            out.push_str("Orbits in continuation order from the Hopf point; A/h = max |q_lead| / h; \
                          floquet_max = largest |μ| other than the trivial multiplier (stable when < 1).\n");
            let o = |x: Option<f64>| x.map_or("-".to_string(), sig);
            for l in &lines {
                let _ = writeln!(
                    out,
                    "\n## n = {}, pm = {}, px = {}, mach = {}: Hopf p_inf = {}, {} Hz, {}\n",
                    l.n,
                    sig(l.pm),
                    sig(l.px),
                    o(l.mach),
                    with_unit(o(l.p_inf), p),
                    o(l.hopf_freq_hz),
                    l.hopf_type.as_deref().unwrap_or("-")
                );
                match (&l.branch, l.is_ok()) {
                    (Some(b), true) => {
                        let _ = writeln!(
                            out,
                            "| orbit | {} | A/h | lco_freq_hz | floquet_max | stable | fold |",
                            head("p_inf", p)
                        );
                        out.push_str("|---:|---:|---:|---:|---:|:---|:---|\n");
                        for (k, orbit) in b.iter().enumerate() {
                            let _ = writeln!(
                                out,
                                "| {k} | {} | {} | {} | {:.6} | {} | {} |",
                                sig(orbit.p_inf),
                                sig(orbit.amplitude),
                                sig(orbit.lco_freq_hz),
                                orbit.floquet_max,
                                if orbit.stable { "yes" } else { "no" },
                                if is_fold(l, k) { "**fold**" } else { "" }
                            );
                        }
                    }
                    _ => {
                        let _ = writeln!(out, "error: {}", md_cell(&message(l)));
                    }
                }
            }
        }
    }
}

/// The nonlinear flutter boundary of records with companions: per (pm, px,
/// mach) across n, the linear onset p_c (the Hopf point of the basis), the
/// Hopf type of each wave and why its branch ended, and the lowest p∞ of a
/// limit cycle stable in the whole basis (its wave, A/h, frequency, basis
/// check), or what the row answers instead (none up to a physical limit, or
/// not reached); then the nonlinear critical n of each (pm, px, mach)
/// ([`crate::study::boundary`]).
fn boundary(
    lines: &[&ResultLine],
    format: Format,
    (p, f): (Option<&str>, Option<&str>),
    out: &mut String,
) {
    let mut lines: Vec<&ResultLine> = lines
        .iter()
        .copied()
        .filter(|l| l.branches.is_some() || !l.is_ok())
        .collect();
    lines.sort_by(|a, b| {
        cmp(a.pm, b.pm)
            .then(cmp(a.px, b.px))
            .then(opt_cmp(a.mach, b.mach))
            .then(a.n.cmp(&b.n))
    });
    let criticals = crate::study::boundary::nonlinear_critical(&lines);
    let critical_of = |l: &ResultLine| {
        criticals
            .iter()
            .find(|c| (c.pm, c.px, c.mach) == (l.pm, l.px, l.mach))
    };
    let wave_of = |l: &ResultLine, wave: &str| {
        l.branches
            .as_deref()
            .unwrap_or_default()
            .iter()
            .find(|b| b.wave == wave)
            .cloned()
    };
    let hopf = |l: &ResultLine, wave: &str| -> String {
        wave_of(l, wave).map_or(String::new(), |b| match (&b.hopf_type, &b.error) {
            (_, Some(_)) => "failed".into(),
            (Some(t), None) => t.clone(),
            (None, None) => String::new(),
        })
    };
    // Why a wave's branch ended, in words (older files: whether it stopped short).
    let end = |l: &ResultLine, wave: &str| -> String {
        let Some(b) = wave_of(l, wave) else {
            return String::new();
        };
        if b.error.is_some() {
            return String::new();
        }
        let orbits = b.branch.as_ref().map_or(0, |o| o.len());
        let words = match b.end.as_deref() {
            Some("stable-stretch-passed") => "past its stable stretch".to_string(),
            Some("p-floor") => "p/p_c below the floor".to_string(),
            Some("amplitude-cap") => "A/h above the cap".to_string(),
            Some("orbit-budget") => "orbit budget used up".to_string(),
            Some("corrector-failed") => "corrector failed".to_string(),
            Some(other) => other.to_string(),
            None if b
                .note
                .as_deref()
                .is_some_and(|n| n.contains("continuation:")) =>
            {
                "stopped short".to_string()
            }
            None => "orbit count reached".to_string(),
        };
        format!("{orbits} orbits, {words}")
    };
    // Why a record has no stable limit cycle: its note, the failed waves' errors.
    let why = |l: &ResultLine| -> String {
        if !l.is_ok() {
            return message(l);
        }
        let mut parts: Vec<String> = Vec::new();
        if l.lowest_stable_lco.is_none() {
            parts.extend(l.note.clone());
        }
        for b in l.branches.as_deref().unwrap_or_default() {
            if let (Some(e), true) = (&b.error, l.lowest_stable_lco.is_some()) {
                parts.push(format!("{} wave failed: {e}", b.wave));
            }
            // A branch that stopped short says where in its note.
            if let (Some(n), Some(e)) = (&b.note, &b.end) {
                if e == "corrector-failed" {
                    parts.push(format!("{}: {n}", b.wave));
                }
            }
        }
        parts.join("; ")
    };
    let is_critical = |l: &ResultLine| critical_of(l).is_some_and(|c| c.n == Some(l.n));
    match format {
        Format::Csv => {
            out.push_str("n,pm,px,mach,hopf_p_inf,standing_hopf_type,travelling_hopf_type,lowest_stable_p_inf,p_over_pc,wave,amplitude,lco_freq_hz,basis_change,converged,standing_end,travelling_end,answer,critical,critical_established,note\n");
            for l in &lines {
                let s = l.lowest_stable_lco.as_ref();
                let crit = is_critical(l);
                let wave_end = |w: &str| wave_of(l, w).and_then(|b| b.end).unwrap_or_default();
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    l.n,
                    l.pm,
                    l.px,
                    csv_num(l.mach),
                    csv_num(l.p_inf.filter(|_| l.is_ok())),
                    hopf(l, "standing"),
                    hopf(l, "travelling"),
                    csv_num(s.map(|s| s.p_inf)),
                    csv_num(s.map(|s| s.p_over_pc)),
                    s.map_or("", |s| s.wave.as_str()),
                    csv_num(s.map(|s| s.amplitude)),
                    csv_num(s.map(|s| s.lco_freq_hz)),
                    csv_num(s.and_then(|s| s.basis_change)),
                    s.and_then(|s| s.converged)
                        .map_or(String::new(), |c| c.to_string()),
                    wave_end("standing"),
                    wave_end("travelling"),
                    csv_field(&crate::study::boundary::answer(l).describe()),
                    crit,
                    if crit {
                        critical_of(l).map_or(String::new(), |c| c.established.to_string())
                    } else {
                        String::new()
                    },
                    csv_field(&why(l))
                );
            }
        }
        Format::Markdown => {
            out.push_str("# Nonlinear flutter boundary (bases with companions)\n\n");
            out.push_str(
                "p_c = linear onset of the basis (its Hopf point); lowest stable p_inf = the lowest \
                 p_inf at which a limit cycle stable in the whole basis (companion perturbations \
                 included) exists: a disturbed shell can flutter from there on. A/h = 0 at p_c: a \
                 supercritical wave whose small orbits are stable. Each wave: its Hopf type, its \
                 orbits and why its branch ended. A row without a stable cycle either answers \
                 `none exists up to A/h …` (every branch ended at a physical limit or past its \
                 stable stretch) or is `not reached` (a branch ended at its orbit budget or a \
                 failed corrector). basis: the lowest stable cycle's relative change of p∞ in \
                 the enlarged bases, **no** where above the tolerance.\n\n",
            );
            let _ = writeln!(
                out,
                "| n | {} | {} | mach | {} | standing | travelling | {} | p/p_c | wave | A/h | lco_freq_hz | basis | note |",
                head("pm", p),
                head("px", f),
                head("p_c", p),
                head("lowest stable p_inf", p)
            );
            out.push_str(
                "|---:|---:|---:|---:|---:|:---|:---|---:|---:|:---|---:|---:|:---|:---|\n",
            );
            let o = |x: Option<f64>| x.map_or("-".to_string(), sig);
            let wave_cell = |l: &ResultLine, w: &str| {
                let (t, e) = (hopf(l, w), end(l, w));
                match (t.is_empty(), e.is_empty()) {
                    (_, true) => t,
                    (true, false) => e,
                    (false, false) => format!("{t}; {e}"),
                }
            };
            for l in &lines {
                let s = l.lowest_stable_lco.as_ref();
                let basis = match s.map(|s| (s.basis_change, s.converged)) {
                    Some((Some(c), Some(true))) => format!("{c:.1e}"),
                    Some((Some(c), Some(false))) => format!("**no** ({c:.1e})"),
                    Some((None, Some(false))) => "**no**".into(),
                    _ => "-".into(),
                };
                let mark = if is_critical(l) { " **critical**" } else { "" };
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {}{} |",
                    l.n,
                    sig(l.pm),
                    sig(l.px),
                    o(l.mach),
                    o(l.p_inf.filter(|_| l.is_ok())),
                    md_cell(&wave_cell(l, "standing")),
                    md_cell(&wave_cell(l, "travelling")),
                    o(s.map(|s| s.p_inf)),
                    s.map_or("-".into(), |s| format!("{:.4}", s.p_over_pc)),
                    s.map_or_else(
                        || crate::study::boundary::answer(l).describe(),
                        |s| s.wave.clone()
                    ),
                    o(s.map(|s| s.amplitude)),
                    o(s.map(|s| s.lco_freq_hz)),
                    basis,
                    md_cell(&why(l)),
                    mark
                );
            }
            out.push_str("\n## Nonlinear critical n\n\n");
            out.push_str(
                "The n of the lowest stable limit cycle per (pm, px, mach); established when \
                 its neighbours are answered (and converged, where checked) and it is not on \
                 the grid's edge.\n\n",
            );
            let _ = writeln!(
                out,
                "| {} | {} | mach | critical n | {} | p/p_c | {} | wave | A/h | lco_freq_hz | established |",
                head("pm", p),
                head("px", f),
                head("lowest stable p_inf", p),
                head("p_c", p)
            );
            out.push_str("|---:|---:|---:|---:|---:|---:|---:|:---|---:|---:|:---|\n");
            for c in &criticals {
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    sig(c.pm),
                    sig(c.px),
                    o(c.mach),
                    c.n.map_or("none".to_string(), |n| n.to_string()),
                    o(c.p_inf),
                    c.p_over_pc.map_or("-".into(), |x| format!("{x:.4}")),
                    o(c.p_c),
                    c.wave.as_deref().unwrap_or("-"),
                    o(c.amplitude),
                    o(c.lco_freq_hz),
                    if c.established {
                        "yes".to_string()
                    } else {
                        format!("**no**: {}", md_cell(&c.why.join("; ")))
                    }
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize, pm: f64, crit: Option<f64>) -> ResultLine {
        serde_json::from_value(serde_json::json!({
            "id": format!("{n}-{pm}"), "analysis": "flutter", "n": n, "pm": pm, "px": 0.0,
            "mach": 3.0, "status": "ok", "p_inf_crit": crit,
            "flutter_freq_hz": crit.map(|c| c * 100.0),
        }))
        .unwrap()
    }

    #[test]
    fn flutter_table_marks_the_critical_n() {
        let results = Results {
            lines: vec![
                line(12, 0.0, Some(2.5)),
                line(10, 0.0, Some(3.0)),
                line(11, 0.0, Some(1.25)),
                line(10, 0.5, None),
            ],
            ..Default::default()
        };
        let md = render(&results, Format::Markdown);
        assert!(
            md.contains(
                "Critical n = 11 (least over the jobs present: completeness unknown): \
                 p_inf_crit = 1.25, flutter_freq_hz = 125"
            ),
            "{md}"
        );
        assert!(md.contains("| 0.5 | 0 | 3 | none | - | - |"), "{md}");
        let csv = render(&results, Format::Csv);
        let rows: Vec<&str> = csv.lines().collect();
        assert_eq!(
            rows[0],
            "pm,px,mach,n,status,p_inf_crit,flutter_freq_hz,critical,elements_used,mesh_error,basis_change,converged,unconverged,note"
        );
        assert_eq!(rows[1], "0,0,3,10,ok,3,300,false,,,,,,");
        assert_eq!(rows[2], "0,0,3,11,ok,1.25,125,true,,,,,,");
        assert_eq!(rows[4], "0.5,0,3,10,ok,,,false,,,,,,");
    }

    #[test]
    fn plans_are_never_merged() {
        let mut lines = vec![line(10, 0.0, Some(3.0)), line(11, 0.0, Some(1.25))];
        let mut other = vec![line(10, 0.0, Some(0.5)), line(11, 0.0, Some(2.0))];
        for l in &mut lines {
            l.plan = Some("aaaaaaaa".into());
        }
        for l in &mut other {
            l.plan = Some("bbbbbbbb".into());
            l.id.push('b');
            l.note = Some("a, \"quoted\"\nnote".into());
        }
        lines.extend(other);
        let results = Results {
            lines,
            ..Default::default()
        };
        let md = render(&results, Format::Markdown);
        assert!(md.starts_with("Records of 2 plans"), "{md}");
        assert!(md.contains("**plan aaaaaaaa: no meta file"), "{md}");
        // Without metas their completeness is not known, and said.
        assert!(
            md.contains("completeness unknown (no meta): 2 jobs present"),
            "{md}"
        );
        let over = "(least over the jobs present: completeness unknown)";
        assert!(
            md.contains(&format!("Critical n = 11 {over}: p_inf_crit = 1.25")),
            "{md}"
        );
        assert!(
            md.contains(&format!("Critical n = 10 {over}: p_inf_crit = 0.5")),
            "{md}"
        );
        let csv = render(&results, Format::Csv);
        let rows: Vec<&str> = csv.lines().collect();
        assert_eq!(
            rows[0],
            "plan,pm,px,mach,n,status,p_inf_crit,flutter_freq_hz,critical,elements_used,mesh_error,basis_change,converged,unconverged,note"
        );
        assert_eq!(rows[2], "aaaaaaaa,0,0,3,11,ok,1.25,125,true,,,,,,");
        assert_eq!(
            rows[4],
            "plan,pm,px,mach,n,status,p_inf_crit,flutter_freq_hz,critical,elements_used,mesh_error,basis_change,converged,unconverged,note"
        );
        assert_eq!(
            rows[5],
            "bbbbbbbb,0,0,3,10,ok,0.5,50,true,,,,,,\"a, \"\"quoted\"\""
        );
        assert_eq!(rows[6], "note\"");
        assert!(rows[7].starts_with("bbbbbbbb,0,0,3,11,"), "{csv}");
    }

    #[test]
    fn sig_rounds_to_six_digits() {
        assert_eq!(sig(1234.56789), "1234.57");
        assert_eq!(sig(0.5), "0.5");
        assert_eq!(sig(3.0), "3");
        assert_eq!(sig(1.0e7), "1.00000e7");
        assert_eq!(sig(0.0), "0");
    }
}
