//! The nonlinear flutter boundary read back from records with companions:
//! what each row answers, and the nonlinear critical n of each (pm, px, mach).
//!
//! ```text
//! row answer    a stable limit cycle (lowest_stable_lco), or none up to a stated physical
//!               limit (every wave's branch ended for a physical reason: its stable stretch
//!               passed, p/p_c below continuation_p_min, A/h above continuation_amplitude_max),
//!               or not reached (a branch ended at its orbit budget, at a corrector failure,
//!               or failed; files of older versions, whose branches carry no `end`)
//! critical n    argmin over the rows with a stable limit cycle of its p∞
//! established   the rows next to it (n ± the grid's step) are present, answered and, where
//!               checked, converged in the basis; the critical row itself converged; it is not
//!               the grid's first or last n (the minimum may lie beyond)
//! ```
//!
//! The table (Markdown and CSV), the plot and Python's `read_results` state
//! the critical n from here, so the three never disagree.

use crate::study::results::{ResultLine, StableLine};

/// Branch ends that answer the question: the branch went as far as a
/// stated physical limit, or past its stable stretch.
pub const PHYSICAL_ENDS: [&str; 3] = ["stable-stretch-passed", "p-floor", "amplitude-cap"];

/// What one boundary record answers.
#[derive(Debug, Clone, PartialEq)]
pub enum RowAnswer<'a> {
    /// The lowest stable limit cycle.
    Stable(&'a StableLine),
    /// No stable limit cycle on any branch, each branch ended for a physical
    /// reason; the largest A/h its orbits reached.
    NoneExists { amplitude_max: f64 },
    /// No stable limit cycle on the orbits computed, and at least one branch
    /// ended before a physical limit: the boundary there is not known.
    NotReached { why: String },
    /// The job failed.
    Failed { why: String },
}

impl RowAnswer<'_> {
    /// A stable cycle, or none up to a physical limit.
    pub fn is_answered(&self) -> bool {
        matches!(self, RowAnswer::Stable(_) | RowAnswer::NoneExists { .. })
    }

    /// The row in a few words (the table's `answer` column).
    pub fn describe(&self) -> String {
        match self {
            RowAnswer::Stable(_) => "stable limit cycle".into(),
            RowAnswer::NoneExists { amplitude_max } => {
                format!("none exists up to A/h {amplitude_max:.3}")
            }
            RowAnswer::NotReached { .. } => "not reached".into(),
            RowAnswer::Failed { .. } => "failed".into(),
        }
    }
}

/// What the record `l` answers (module docs).
pub fn answer(l: &ResultLine) -> RowAnswer<'_> {
    if !l.is_ok() {
        return RowAnswer::Failed {
            why: l.error.clone().unwrap_or_else(|| l.status.clone()),
        };
    }
    if let Some(s) = &l.lowest_stable_lco {
        return RowAnswer::Stable(s);
    }
    let branches = l.branches.as_deref().unwrap_or_default();
    let mut short = Vec::new();
    let mut amplitude_max = 0.0f64;
    for b in branches {
        if let Some(e) = &b.error {
            short.push(format!("{} wave failed: {e}", b.wave));
            continue;
        }
        for o in b.branch.as_deref().unwrap_or_default() {
            amplitude_max = amplitude_max.max(o.amplitude);
        }
        match b.end.as_deref() {
            Some(e) if PHYSICAL_ENDS.contains(&e) => {}
            Some(e) => short.push(format!("{} wave ended: {e}", b.wave)),
            None => short.push(format!("{} wave: no end recorded (an older file)", b.wave)),
        }
    }
    if branches.is_empty() {
        short.push("no branch".into());
    }
    if short.is_empty() {
        RowAnswer::NoneExists { amplitude_max }
    } else {
        RowAnswer::NotReached {
            why: short.join("; "),
        }
    }
}

/// The nonlinear critical n of one (pm, px, mach).
#[derive(Debug, Clone, PartialEq)]
pub struct NonlinearCritical {
    pub pm: f64,
    pub px: f64,
    pub mach: Option<f64>,
    /// The n of the lowest stable limit cycle over the rows, and its record
    /// (`None`: no row has one).
    pub n: Option<usize>,
    pub p_inf: Option<f64>,
    pub p_over_pc: Option<f64>,
    pub wave: Option<String>,
    pub amplitude: Option<f64>,
    pub lco_freq_hz: Option<f64>,
    /// The linear onset p_c of the critical row (its Hopf point).
    pub p_c: Option<f64>,
    /// Whether the minimum is established (module docs); `why` says what is
    /// missing when not.
    pub established: bool,
    pub why: Vec<String>,
}

/// The nonlinear critical n of each (pm, px, mach) of the boundary records
/// among `lines` (records with companions), in the order of first
/// appearance of the group.
pub fn nonlinear_critical(lines: &[&ResultLine]) -> Vec<NonlinearCritical> {
    let rows: Vec<&ResultLine> = lines
        .iter()
        .copied()
        .filter(|l| l.branches.is_some() || (!l.is_ok() && l.analysis_is_nonlinear()))
        .collect();
    let mut keys: Vec<(f64, f64, Option<f64>)> = Vec::new();
    for l in &rows {
        let k = (l.pm, l.px, l.mach);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.into_iter()
        .map(|(pm, px, mach)| {
            let mut group: Vec<&ResultLine> = rows
                .iter()
                .copied()
                .filter(|l| (l.pm, l.px, l.mach) == (pm, px, mach))
                .collect();
            group.sort_by_key(|l| l.n);
            critical_of_group(pm, px, mach, &group)
        })
        .collect()
}

fn critical_of_group(
    pm: f64,
    px: f64,
    mach: Option<f64>,
    group: &[&ResultLine],
) -> NonlinearCritical {
    let best = group
        .iter()
        .filter_map(|l| l.lowest_stable_lco.as_ref().map(|s| (*l, s)))
        .min_by(|a, b| a.1.p_inf.total_cmp(&b.1.p_inf).then(a.0.n.cmp(&b.0.n)));
    let mut out = NonlinearCritical {
        pm,
        px,
        mach,
        n: None,
        p_inf: None,
        p_over_pc: None,
        wave: None,
        amplitude: None,
        lco_freq_hz: None,
        p_c: None,
        established: false,
        why: Vec::new(),
    };
    let Some((row, s)) = best else {
        out.why
            .push("no row has a stable limit cycle in the whole basis".into());
        return out;
    };
    out.n = Some(row.n);
    out.p_inf = Some(s.p_inf);
    out.p_over_pc = Some(s.p_over_pc);
    out.wave = Some(s.wave.clone());
    out.amplitude = Some(s.amplitude);
    out.lco_freq_hz = Some(s.lco_freq_hz);
    out.p_c = row.p_inf;
    let ns: Vec<usize> = group.iter().map(|l| l.n).collect();
    let step = ns.windows(2).map(|w| w[1] - w[0]).filter(|&d| d > 0).min();
    let (first, last) = (ns[0], ns[ns.len() - 1]);
    if row.n == first || row.n == last {
        out.why.push(format!(
            "n = {} is the grid's {} n: the minimum may lie beyond it",
            row.n,
            if row.n == first { "first" } else { "last" }
        ));
    }
    if s.converged == Some(false) {
        out.why.push(format!(
            "n = {} is not converged in the basis{}",
            row.n,
            s.basis_change
                .map_or(String::new(), |c| format!(" (basis_change {c:.1e})"))
        ));
    }
    if let Some(step) = step {
        let neighbours = [row.n.checked_sub(step), Some(row.n + step)];
        for m in neighbours.into_iter().flatten() {
            if m < first || m > last {
                continue;
            }
            match group.iter().find(|l| l.n == m) {
                None => out.why.push(format!("n = {m} is missing")),
                Some(l) => {
                    let a = answer(l);
                    if !a.is_answered() {
                        out.why.push(format!("n = {m} is {}", a.describe()));
                    } else if let RowAnswer::Stable(t) = a {
                        if t.converged == Some(false) {
                            out.why
                                .push(format!("n = {m} is not converged in the basis"));
                        }
                    }
                }
            }
        }
    }
    // A row further away without an answer could hold a lower cycle too.
    let far: Vec<String> = group
        .iter()
        .filter(|l| l.n.abs_diff(row.n) > step.unwrap_or(1) && !answer(l).is_answered())
        .map(|l| l.n.to_string())
        .collect();
    if !far.is_empty() {
        out.why.push(format!(
            "n = {} not answered (a lower cycle may lie there)",
            far.join(", ")
        ));
    }
    out.established = out.why.is_empty();
    out
}

impl NonlinearCritical {
    /// "22" when established, "22 (not established: …)" when not, "none".
    pub fn describe(&self) -> String {
        match (self.n, self.established) {
            (None, _) => format!("none ({})", self.why.join("; ")),
            (Some(n), true) => n.to_string(),
            (Some(n), false) => format!("{n} (not established: {})", self.why.join("; ")),
        }
    }
}

impl ResultLine {
    fn analysis_is_nonlinear(&self) -> bool {
        self.analysis == crate::study::spec::Analysis::Nonlinear
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A boundary record: `stable` its lowest stable p∞, `end` both waves' end.
    fn row(n: usize, stable: Option<f64>, end: Option<&str>) -> ResultLine {
        let lowest = stable.map(|p| {
            serde_json::json!({"p_inf": p, "p_over_pc": p / 0.6, "wave": "standing",
                "amplitude": 1.5, "lco_freq_hz": 250.0})
        });
        let wave = |w: &str| {
            let mut b = serde_json::json!({"wave": w, "hopf_type": "subcritical",
                "branch": [{"p_inf": 0.5, "amplitude": 2.5, "lco_freq_hz": 250.0,
                            "stable": false, "floquet_max": 1.1}]});
            if let Some(e) = end {
                b["end"] = e.into();
            }
            b
        };
        serde_json::from_value(serde_json::json!({
            "id": format!("{n:016x}"), "analysis": "nonlinear", "n": n, "pm": 0.0,
            "px": 0.0, "mach": 3.0, "status": "ok", "p_inf": 0.6,
            "branches": [wave("standing"), wave("travelling")],
            "lowest_stable_lco": lowest,
        }))
        .unwrap()
    }

    #[test]
    fn a_row_without_a_stable_cycle_is_answered_only_at_a_physical_end() {
        let none = row(23, None, Some("amplitude-cap"));
        assert_eq!(answer(&none), RowAnswer::NoneExists { amplitude_max: 2.5 });
        assert!(matches!(
            answer(&row(23, None, Some("orbit-budget"))),
            RowAnswer::NotReached { .. }
        ));
        // Older files carry no end: not reached.
        assert!(matches!(
            answer(&row(23, None, None)),
            RowAnswer::NotReached { .. }
        ));
    }

    #[test]
    fn the_critical_n_is_established_only_with_answered_neighbours_inside_the_grid() {
        let rows = [
            row(20, Some(0.50), Some("stable-stretch-passed")),
            row(21, Some(0.44), Some("stable-stretch-passed")),
            row(22, Some(0.45), Some("stable-stretch-passed")),
            row(23, None, Some("amplitude-cap")),
        ];
        let refs: Vec<&ResultLine> = rows.iter().collect();
        let c = &nonlinear_critical(&refs)[0];
        assert_eq!((c.n, c.established), (Some(21), true), "{:?}", c.why);
        assert_eq!(c.p_inf, Some(0.44));
        // The neighbour n = 22 not reached: not established, and said why.
        let rows = [
            row(20, Some(0.50), Some("stable-stretch-passed")),
            row(21, Some(0.44), Some("stable-stretch-passed")),
            row(22, None, Some("corrector-failed")),
            row(23, None, Some("amplitude-cap")),
        ];
        let refs: Vec<&ResultLine> = rows.iter().collect();
        let c = &nonlinear_critical(&refs)[0];
        assert_eq!((c.n, c.established), (Some(21), false));
        assert_eq!(c.why, vec!["n = 22 is not reached".to_string()]);
        // The minimum on the grid's edge; a missing neighbour.
        let rows = [
            row(20, Some(0.40), Some("stable-stretch-passed")),
            row(21, Some(0.44), Some("stable-stretch-passed")),
            row(23, Some(0.46), Some("stable-stretch-passed")),
        ];
        let refs: Vec<&ResultLine> = rows.iter().collect();
        let c = &nonlinear_critical(&refs)[0];
        assert_eq!((c.n, c.established), (Some(20), false));
        assert!(c.why[0].contains("first n"), "{:?}", c.why);
        let rows = [
            row(20, Some(0.50), Some("stable-stretch-passed")),
            row(21, Some(0.44), Some("stable-stretch-passed")),
            row(23, Some(0.46), Some("stable-stretch-passed")),
            row(24, Some(0.47), Some("stable-stretch-passed")),
        ];
        let refs: Vec<&ResultLine> = rows.iter().collect();
        let c = &nonlinear_critical(&refs)[0];
        assert_eq!((c.n, c.established), (Some(21), false));
        assert_eq!(c.why, vec!["n = 22 is missing".to_string()]);
    }
}
