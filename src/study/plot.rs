//! `shellflutter plot`: SVG figures of result files (plotters, SVG backend,
//! built-in SVG text only).
//!
//! - flutter: the stability map, p_inf_crit against n, one curve per
//!   (pm, px, mach);
//! - nonlinear: frequency–amplitude curves, omega_ratio against A/h, one
//!   curve per n (and per pm, px, mach, p_inf when those vary);
//! - modes: the lowest frequency against n, one curve per (pm, px).
//!
//! Files whose plans give different figures (a modes plan and a flutter
//! plan) are refused: a figure shows one kind. [`check_figure_out`] keeps
//! `--out` off the inputs, their side files, studies and other results.

use std::path::Path;

use plotters::prelude::*;

use crate::study::error::StudyError;
use crate::study::results::{FoldLine, OrbitLine, ResultLine, Results};
use crate::study::spec::Analysis;
use crate::study::table::{opt_cmp, sig};

/// A labelled polyline.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Per point: drawn hollow (a flutter onset whose record says
    /// `converged = false`: the mesh or the basis check exceeded the tolerance).
    pub hollow: Vec<bool>,
    /// Per point: an unstable orbit (continued branches); a segment touching
    /// one is drawn dashed. Empty: every segment solid.
    pub unstable: Vec<bool>,
    /// Points marked with a cross (the folds of a continued branch).
    pub folds: Vec<(f64, f64)>,
    /// A point ringed and named (the critical n of a stability map).
    pub critical: Option<(f64, f64)>,
    /// The ring's name when not `critical n = …` (a nonlinear critical n
    /// not established says so).
    pub critical_label: Option<String>,
    /// Per point: no segment from it to the next (a row between them has no
    /// answer, and a line through it would claim one). Empty: none.
    pub breaks: Vec<bool>,
    /// Rows without a point, marked at their height (the linear onset of a
    /// boundary row without a stable limit cycle).
    pub marks: Vec<(f64, f64, Mark)>,
}

/// What a mark of [`Curve::marks`] says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// No stable limit cycle up to a physical limit (a filled triangle down).
    NoneExists,
    /// The boundary not reached: a branch ended before a physical limit (a
    /// hollow square).
    NotReached,
}

/// What a figure shows: the curves and their axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub analysis: Analysis,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// The x axis is n: label whole numbers only.
    pub x_is_n: bool,
    pub curves: Vec<Curve>,
    /// One line per plan of the records, naming its shell (under the title).
    pub plans: Vec<String>,
    /// The y range drawn, when not every point's: a stability map's is its
    /// converged onsets', and points above it are drawn at its top with an
    /// arrow.
    pub y_range: Option<(f64, f64)>,
}

/// Chooses and builds the figure for the results. Records of several plans
/// are never merged into one curve: each plan's curves are drawn apart,
/// their labels led by the plan (only the plans whose records give the
/// figure of the first plan are drawn).
pub fn figure(results: &Results) -> Result<Figure, StudyError> {
    figure_of_selection(results, &Selection::default())
}

/// Which records a figure draws (`plot --n`, `--pm`); an empty list keeps
/// every value. The figure's completeness is still that of the files.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selection {
    pub n: Vec<usize>,
    pub pm: Vec<f64>,
}

impl Selection {
    fn keeps(&self, l: &ResultLine) -> bool {
        (self.n.is_empty() || self.n.contains(&l.n))
            && (self.pm.is_empty()
                || self
                    .pm
                    .iter()
                    .any(|p| (p - l.pm).abs() <= 1e-9 * p.abs().max(1.0)))
    }

    /// The records kept; none kept is an error naming the option, its
    /// value and the values the files hold.
    pub fn apply(&self, results: &Results) -> Result<Results, StudyError> {
        if *self == Selection::default() {
            return Ok(results.clone());
        }
        let kept = Results {
            lines: results
                .lines
                .iter()
                .filter(|l| self.keeps(l))
                .cloned()
                .collect(),
            ..results.clone()
        };
        if kept.lines.is_empty() {
            let mut ns: Vec<usize> = results.lines.iter().map(|l| l.n).collect();
            ns.sort_unstable();
            ns.dedup();
            let mut pms: Vec<f64> = results.lines.iter().map(|l| l.pm).collect();
            pms.sort_by(f64::total_cmp);
            pms.dedup();
            let list = |v: Vec<String>| v.join(", ");
            return Err(StudyError::NoResults(format!(
                "{} selects no record: the files hold n = {} and pm = {}",
                self.describe(),
                list(ns.iter().map(|n| n.to_string()).collect()),
                list(pms.iter().map(|&p| sig(p)).collect()),
            )));
        }
        Ok(kept)
    }

    /// `--n 24,25 --pm 0`, as given.
    fn describe(&self) -> String {
        let mut parts = Vec::new();
        if !self.n.is_empty() {
            let v: Vec<String> = self.n.iter().map(|n| n.to_string()).collect();
            parts.push(format!("--n {}", v.join(",")));
        }
        if !self.pm.is_empty() {
            let v: Vec<String> = self.pm.iter().map(|&p| sig(p)).collect();
            parts.push(format!("--pm {}", v.join(",")));
        }
        parts.join(" ")
    }

    /// The figure's title with the selection named.
    fn titled(&self, fig: Figure) -> Figure {
        if *self == Selection::default() {
            return fig;
        }
        Figure {
            title: format!("{} -- selected: {}", fig.title, self.describe()),
            ..fig
        }
    }
}

/// [`figure`] of the selected records.
pub fn figure_of_selection(results: &Results, sel: &Selection) -> Result<Figure, StudyError> {
    figure_by(results, sel, figure_in_placeholders)
}

/// The figure `build` makes of the selected records, with the plans under
/// its title, their completeness and the study's pressure unit.
fn figure_by(
    results: &Results,
    sel: &Selection,
    build: fn(&Results) -> Result<Figure, StudyError>,
) -> Result<Figure, StudyError> {
    let whole = results;
    let results = &sel.apply(whole)?;
    let plans = whole.plans();
    let named: Vec<String> = plans
        .iter()
        .map(|p| match whole.coverage(p).incomplete() {
            Some(c) => format!("{} -- {c}", whole.describe_plan(p)),
            None => whole.describe_plan(p),
        })
        .collect();
    let incomplete = !whole.incomplete_plans().is_empty();
    let unknown = plans.iter().any(|p| whole.coverage(p).planned.is_none());
    let mark = |f: Figure| {
        let mut f = sel.titled(f);
        if unknown {
            f.title = format!("{} -- COMPLETENESS UNKNOWN (no meta)", f.title);
        } else if incomplete {
            f.title = format!("{} -- INCOMPLETE (jobs missing)", f.title);
        }
        f
    };
    if plans.len() <= 1 {
        return figure_of_plan(results, build).map(|f| mark(Figure { plans: named, ..f }));
    }
    // The plans with selected records (every plan without a selection).
    let drawn = results.plans();
    let mut figures = drawn
        .iter()
        .map(|p| (p, figure_of_plan(&results.of_plan(p), build)));
    let (first_plan, first) = figures.next().expect("several plans");
    let mut fig = first?;
    let label =
        |p: &Option<String>, l: &str| format!("plan {}: {l}", p.as_deref().unwrap_or("(none)"));
    for c in &mut fig.curves {
        c.label = label(first_plan, &c.label);
    }
    let mut apart = Vec::new();
    for (p, f) in figures {
        match f {
            Ok(f) if f.title == fig.title => {
                fig.curves.extend(f.curves.into_iter().map(|c| Curve {
                    label: label(p, &c.label),
                    ..c
                }))
            }
            Ok(f) => apart.push(format!("{} ({})", results.describe_plan(p), f.title)),
            Err(e) => apart.push(format!("{} ({e})", results.describe_plan(p))),
        }
    }
    // A figure shows one kind: a plan that gives another is refused, not
    // dropped while the title counts it.
    if !apart.is_empty() {
        return Err(StudyError::Plot(format!(
            "{} gives a {}, and {} of the other plans give another figure: {}; a figure shows \
             one kind: plot their files apart",
            results.describe_plan(first_plan),
            fig.title,
            apart.len(),
            apart.join("; ")
        )));
    }
    fig.title = format!("{} ({} plans)", fig.title, plans.len());
    fig.plans = named;
    Ok(mark(fig))
}

/// Stands for the pressure unit in the axis labels of the builders below,
/// replaced by the study's (`psi`) or by `unit of E`.
const PRESSURE_UNIT: &str = "PRESSURE_UNIT";

fn figure_of_plan(
    results: &Results,
    build: fn(&Results) -> Result<Figure, StudyError>,
) -> Result<Figure, StudyError> {
    let units = results.plans().first().and_then(|p| results.units(p));
    let unit = crate::study::spec::pressure_unit(units);
    build(results).map(|f| Figure {
        x_label: f.x_label.replace(PRESSURE_UNIT, unit),
        y_label: f.y_label.replace(PRESSURE_UNIT, unit),
        ..f
    })
}

fn figure_in_placeholders(results: &Results) -> Result<Figure, StudyError> {
    if results.has(Analysis::Flutter) {
        Ok(stability_map(results))
    } else if results.lines.iter().any(|l| l.branches.is_some()) {
        Ok(flutter_boundary(results))
    } else if results.lines.iter().any(|l| l.branch.is_some()) {
        Ok(continued_branches(results))
    } else if results.lines.iter().any(|l| l.lco_status.is_some()) {
        Ok(bifurcation(results))
    } else if results.lines.iter().any(|l| l.is_hopf()) {
        Ok(hopf_sensitivity(results))
    } else if results.has(Analysis::Nonlinear) {
        Ok(frequency_amplitude(results))
    } else if results.has(Analysis::Modes) {
        Ok(lowest_frequency(results))
    } else {
        Err(StudyError::NoResults(
            "no records to plot in the given files".to_string(),
        ))
    }
}

/// Groups the lines into curves by `key`, the label saying only the key
/// values that vary between curves.
fn curves<K: PartialEq + Clone>(
    lines: Vec<&ResultLine>,
    key: impl Fn(&ResultLine) -> K,
    label_parts: impl Fn(&K) -> Vec<(String, String)>,
    point: impl Fn(&ResultLine) -> Option<(f64, f64, bool)>,
) -> Vec<Curve> {
    let mut groups: Vec<(K, Vec<(f64, f64, bool)>)> = Vec::new();
    for l in lines {
        let k = key(l);
        let Some(p) = point(l) else { continue };
        match groups.iter_mut().find(|(g, _)| *g == k) {
            Some((_, pts)) => pts.push(p),
            None => groups.push((k, vec![p])),
        }
    }
    let parts: Vec<Vec<(String, String)>> = groups.iter().map(|(k, _)| label_parts(k)).collect();
    let varies = |i: usize| parts.iter().any(|p| p[i].1 != parts[0][i].1);
    groups
        .into_iter()
        .zip(&parts)
        .map(|((_, mut points), p)| {
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            let shown: Vec<String> = (0..p.len())
                .filter(|&i| varies(i) || i == 0)
                .map(|i| format!("{} = {}", p[i].0, p[i].1))
                .collect();
            Curve {
                label: shown.join(", "),
                hollow: points.iter().map(|q| q.2).collect(),
                points: points.iter().map(|q| (q.0, q.1)).collect(),
                unstable: Vec::new(),
                folds: Vec::new(),
                critical: None,
                ..Default::default()
            }
        })
        .collect()
}

fn opt(x: Option<f64>) -> String {
    x.map_or("-".to_string(), sig)
}

fn sorted(results: &Results, a: Analysis) -> Vec<&ResultLine> {
    let mut v: Vec<&ResultLine> = results.of(a).collect();
    v.sort_by(|a, b| {
        a.pm.total_cmp(&b.pm)
            .then(a.px.total_cmp(&b.px))
            .then(a.mach.unwrap_or(0.0).total_cmp(&b.mach.unwrap_or(0.0)))
            .then(a.n.cmp(&b.n))
    });
    v
}

fn stability_map(results: &Results) -> Figure {
    let curves = curves(
        sorted(results, Analysis::Flutter),
        |l| (l.pm, l.mach, l.px),
        |&(pm, mach, px)| {
            vec![
                ("pm".into(), sig(pm)),
                ("mach".into(), opt(mach)),
                ("px".into(), sig(px)),
            ]
        },
        |l| {
            l.is_ok()
                .then_some(l.p_inf_crit)
                .flatten()
                .map(|p| (l.n as f64, p, l.converged == Some(false)))
        },
    );
    let mut curves = curves;
    for c in &mut curves {
        // The table's critical n: the least onset, the lower n on a tie.
        c.critical = c
            .points
            .iter()
            .copied()
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.total_cmp(&b.0)));
    }
    let any_hollow = curves.iter().any(|c| c.hollow.iter().any(|h| *h));
    // The axis follows the converged onsets; unconverged ones far above
    // (spurious or unresolved onsets, beyond 1.5 times the highest
    // converged one) would squash the map and are clipped.
    let top = curves
        .iter()
        .flat_map(|c| c.points.iter().zip(&c.hollow))
        .filter(|(_, h)| !**h)
        .map(|(p, _)| p.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let y_range = top.is_finite().then(|| {
        let near = curves
            .iter()
            .flat_map(|c| c.points.iter())
            .map(|p| p.1)
            .filter(|&y| y <= FAR_ABOVE * top);
        (0.0, padded(near).1)
    });
    Figure {
        analysis: Analysis::Flutter,
        title: if any_hollow {
            "Stability map: flutter onset (hollow: not converged in mesh or basis)".into()
        } else {
            "Stability map: flutter onset".into()
        },
        x_label: "circumferential wave number n".into(),
        y_label: "flutter onset p_inf_crit (PRESSURE_UNIT)".into(),
        x_is_n: true,
        curves,
        plans: Vec::new(),
        y_range,
    }
}

/// Unconverged onsets above this multiple of the highest converged one are
/// clipped on a stability map.
const FAR_ABOVE: f64 = 1.5;

fn frequency_amplitude(results: &Results) -> Figure {
    let mut lines = sorted(results, Analysis::Nonlinear);
    lines.sort_by_key(|l| l.n);
    let curves = curves(
        lines,
        |l| (l.n, l.pm, l.px, l.mach, l.p_inf),
        |&(n, pm, px, mach, p_inf)| {
            vec![
                ("n".into(), n.to_string()),
                ("pm".into(), sig(pm)),
                ("px".into(), sig(px)),
                ("mach".into(), opt(mach)),
                ("p_inf".into(), opt(p_inf)),
            ]
        },
        // omega_ratio − 1: for thin shells the nonlinear shift is ~1e-10, which
        // an axis around 1 cannot show.
        |l| match (l.is_ok(), l.amplitude, l.omega_ratio) {
            (true, Some(a), Some(r)) => Some((a, r - 1.0, l.single_frequency == Some(false))),
            _ => None,
        },
    );
    // A point that is not one frequency is drawn hollow, the segments to it dashed.
    let curves: Vec<Curve> = curves
        .into_iter()
        .map(|c| Curve {
            unstable: c.hollow.clone(),
            ..c
        })
        .collect();
    let any_hollow = curves.iter().any(|c| c.hollow.iter().any(|h| *h));
    Figure {
        analysis: Analysis::Nonlinear,
        title: FREQUENCY_AMPLITUDE.into(),
        x_label: if any_hollow {
            "vibration amplitude A/h (lead mode, per shell thickness; hollow, dashed: omega_spread \
             above tolerance, not one frequency)"
                .into()
        } else {
            "vibration amplitude A/h (lead mode, per shell thickness)".into()
        },
        y_label: "omega_NL / omega - 1 (dimensionless)".into(),
        x_is_n: false,
        curves,
        plans: Vec::new(),
        y_range: None,
    }
}

const FREQUENCY_AMPLITUDE: &str = "Frequency-amplitude curves";

/// The frequency–amplitude figure in the axes of seed Fig. 3–4 (`plot --axes
/// seed`): ω_NL/ω across, A/h up, one curve per n (and per pm where it varies),
/// each curve in order of amplitude so that a backbone bending back reads as
/// one line. Other records are refused: the seed's axes are those of its
/// frequency–amplitude figures only.
pub fn seed_axes(results: &Results, sel: &Selection) -> Result<Figure, StudyError> {
    let fig = figure_of_selection(results, sel)?;
    if !fig.title.starts_with(FREQUENCY_AMPLITUDE) {
        return Err(StudyError::NoResults(format!(
            "--axes seed draws frequency-amplitude records (seed Fig. 3-4); these give \"{}\"",
            fig.title
        )));
    }
    let curves = fig
        .curves
        .into_iter()
        .map(|c| Curve {
            points: c
                .points
                .iter()
                .map(|&(a, shift)| (1.0 + shift, a))
                .collect(),
            ..c
        })
        .collect();
    let hollow = fig.x_label.contains("hollow");
    Ok(Figure {
        title: format!("{} in the seed's axes (Fig. 3-4)", fig.title),
        x_label: "nondimensional frequency omega_NL / omega".into(),
        y_label: if hollow {
            "A/h (lead mode; hollow, dashed: not one frequency)".into()
        } else {
            "nondimensional amplitude A/h (lead mode)".into()
        },
        curves,
        ..fig
    })
}

/// Limit-cycle amplitude against p∞, one curve per (n, pm, px, mach): rising
/// from zero at the onset for a supercritical bifurcation. Decayed runs are
/// drawn at 0; diverged and unsettled runs have no amplitude and are left out
/// (the table lists them).
fn bifurcation(results: &Results) -> Figure {
    let mut lines = sorted(results, Analysis::Nonlinear);
    lines.sort_by(|a, b| a.n.cmp(&b.n).then(opt_cmp(a.p_inf, b.p_inf)));
    let curves = curves(
        lines,
        |l| (l.n, l.pm, l.px, l.mach),
        |&(n, pm, px, mach)| {
            vec![
                ("n".into(), n.to_string()),
                ("pm".into(), sig(pm)),
                ("px".into(), sig(px)),
                ("mach".into(), opt(mach)),
            ]
        },
        |l| match (l.is_ok(), l.p_inf, l.lco_status.as_deref(), l.lco_amplitude) {
            (true, Some(p), Some("settled"), Some(a)) => Some((p, a, false)),
            (true, Some(p), Some("decayed"), _) => Some((p, 0.0, false)),
            _ => None,
        },
    );
    Figure {
        analysis: Analysis::Nonlinear,
        title: "Limit cycles (settled and decayed runs)".into(),
        x_label: "freestream pressure p_inf (PRESSURE_UNIT)".into(),
        y_label: "limit-cycle amplitude A/h (lead mode)".into(),
        x_is_n: false,
        curves,
        plans: Vec::new(),
        y_range: None,
    }
}

/// Hopf jobs (`lco = "hopf"`): the imperfect shell's first and second Hopf
/// points over the perfect shell's, p_j / p_c, against A₀/h, one curve per
/// (n, pm, px, mach) and j (an imperfection-sensitivity curve). Records
/// without an imperfection have no points (the table lists them).
fn hopf_sensitivity(results: &Results) -> Figure {
    let mut lines = sorted(results, Analysis::Nonlinear);
    lines.sort_by(|a, b| a.n.cmp(&b.n).then(opt_cmp(a.imperfection, b.imperfection)));
    let mut all = Vec::new();
    for j in 0..2 {
        let of_j = curves(
            lines.clone(),
            |l| (l.n, l.pm, l.px, l.mach),
            |&(n, pm, px, mach)| {
                vec![
                    ("n".into(), n.to_string()),
                    ("pm".into(), sig(pm)),
                    ("px".into(), sig(px)),
                    ("mach".into(), opt(mach)),
                ]
            },
            |l| {
                let p = l.imperfect_hopf_p_inf.as_ref()?.get(j).copied()?;
                match (l.is_ok(), l.imperfection.or(Some(1.0)), l.hopf_p_inf) {
                    (true, Some(a), Some(p_c)) => Some((a, p / p_c, false)),
                    _ => None,
                }
            },
        );
        // The labels name what varies between the cases; j is said here.
        all.extend(of_j.into_iter().map(|c| Curve {
            label: if c.label.is_empty() {
                format!("Hopf point {}", j + 1)
            } else {
                format!("Hopf point {}, {}", j + 1, c.label)
            },
            ..c
        }));
    }
    Figure {
        analysis: Analysis::Nonlinear,
        title: "Hopf points of the imperfect shell".into(),
        x_label: "imperfection amplitude A0/h (factor of imperfection.shapes)".into(),
        y_label: "Hopf point p_j / p_c (perfect shell's)".into(),
        x_is_n: false,
        curves: all,
        plans: Vec::new(),
        y_range: None,
    }
}

/// The bifurcation diagram of continued branches (`lco = "continuation"`):
/// amplitude against p∞, one curve per (n, pm, px, mach) in continuation
/// order (a fold turns the curve back), stable orbits solid, unstable dashed
/// and hollow, folds crossed. Failed branches have no points (the table
/// lists their errors).
fn continued_branches(results: &Results) -> Figure {
    let mut lines = sorted(results, Analysis::Nonlinear);
    lines.sort_by_key(|l| l.n);
    let lines: Vec<&ResultLine> = lines
        .into_iter()
        .filter(|l| l.is_ok() && l.branch.is_some())
        .collect();
    let parts = |l: &ResultLine| {
        vec![
            ("n", l.n.to_string()),
            ("pm", sig(l.pm)),
            ("px", sig(l.px)),
            ("mach", opt(l.mach)),
        ]
    };
    let all: Vec<_> = lines.iter().map(|l| parts(l)).collect();
    let varies = |i: usize| all.iter().any(|p| p[i].1 != all[0][i].1);
    let curve = |label: Vec<String>, b: &[OrbitLine], folds: &[FoldLine]| Curve {
        label: label.join(", "),
        points: b.iter().map(|o| (o.p_inf, o.amplitude)).collect(),
        hollow: b.iter().map(|o| !o.stable).collect(),
        unstable: b.iter().map(|o| !o.stable).collect(),
        folds: folds.iter().map(|f| (f.p_inf, f.amplitude)).collect(),
        ..Default::default()
    };
    let mut curves = Vec::new();
    for (l, p) in lines.iter().zip(&all) {
        let label: Vec<String> = (0..p.len())
            .filter(|&i| varies(i) || i == 0)
            .map(|i| format!("{} = {}", p[i].0, p[i].1))
            .collect();
        let with = |mut label: Vec<String>, more: &[Option<&str>]| {
            label.extend(more.iter().flatten().map(|s| s.to_string()));
            label
        };
        match l.branches.as_deref() {
            // Records with companions: each wave's branch (stability in the
            // whole basis), standing and travelling.
            Some(waves) if waves.iter().any(|w| w.branch.is_some()) => {
                for w in waves {
                    let Some(b) = w.branch.as_deref() else {
                        continue;
                    };
                    let label = with(label.clone(), &[Some(&w.wave), w.hopf_type.as_deref()]);
                    curves.push(curve(label, b, w.fold.as_deref().unwrap_or_default()));
                }
            }
            _ => {
                let b = l.branch.as_deref().unwrap_or_default();
                let label = with(label, &[l.hopf_type.as_deref()]);
                curves.push(curve(label, b, l.fold.as_deref().unwrap_or_default()));
            }
        }
    }
    Figure {
        analysis: Analysis::Nonlinear,
        title: "Bifurcation diagram: stable orbits solid, unstable dashed, folds x".into(),
        x_label: "freestream static pressure p_inf (PRESSURE_UNIT)".into(),
        y_label: "limit-cycle amplitude A/h (max |q_lead| / h, dimensionless)".into(),
        x_is_n: false,
        curves,
        plans: Vec::new(),
        y_range: None,
    }
}

/// The bifurcation diagram of any continued branches (`plot --axes
/// branches`): each record's branch; with companions, each wave's
/// (standing and travelling, stability in the whole basis). `--n` and
/// `--pm` select the records of a readable figure.
pub fn branch_diagram(results: &Results, sel: &Selection) -> Result<Figure, StudyError> {
    if !results.lines.iter().any(|l| l.branch.is_some()) {
        return Err(StudyError::NoResults(
            "--axes branches draws continued branches (lco = \"continuation\"); these records \
             have none"
                .into(),
        ));
    }
    figure_by(results, sel, |r| Ok(continued_branches(r)))
}

/// The nonlinear flutter boundary of records with companions (the default
/// figure of such records): against n, per (pm, px, mach), the linear
/// onset p_c (the Hopf point of the basis) and the lowest p∞ of a limit
/// cycle stable in the whole basis, the nonlinear critical n ringed
/// ([`crate::study::boundary`]). A row without a stable cycle has no point
/// on that line, which is broken there: a filled triangle at its p_c when
/// none exists up to a physical limit, a hollow square when not reached.
/// Hollow points: not converged in the basis.
fn flutter_boundary(results: &Results) -> Figure {
    use crate::study::boundary::{RowAnswer, answer, nonlinear_critical};
    let lines: Vec<&ResultLine> = sorted(results, Analysis::Nonlinear)
        .into_iter()
        .filter(|l| l.is_ok() && l.branches.is_some())
        .collect();
    let key = |l: &ResultLine| (l.pm, l.px, l.mach);
    let parts = |&(pm, px, mach): &(f64, f64, Option<f64>)| {
        vec![
            ("pm".into(), sig(pm)),
            ("px".into(), sig(px)),
            ("mach".into(), opt(mach)),
        ]
    };
    let onset = curves(lines.clone(), key, parts, |l| {
        l.p_inf.map(|p| (l.n as f64, p, false))
    });
    let criticals = nonlinear_critical(&lines);
    let named = |c: Curve, what: &str| Curve {
        label: format!("{what}, {}", c.label),
        ..c
    };
    let mut all: Vec<Curve> = Vec::new();
    let mut lowest: Vec<Curve> = Vec::new();
    // The rows of each onset curve: `curves` groups by key in order of
    // first appearance, as here.
    let mut groups: Vec<Vec<&ResultLine>> = Vec::new();
    for l in lines.iter().copied().filter(|l| l.p_inf.is_some()) {
        match groups.iter_mut().find(|g| key(g[0]) == key(l)) {
            Some(g) => g.push(l),
            None => groups.push(vec![l]),
        }
    }
    for (c, rows) in onset.into_iter().zip(groups) {
        let step = rows
            .windows(2)
            .map(|w| w[1].n - w[0].n)
            .filter(|&d| d > 0)
            .min();
        let mut low = Curve {
            label: c.label.clone(),
            ..Default::default()
        };
        let mut gap = false;
        for l in &rows {
            // No line across a row without an answer, or a missing one.
            let missing = low
                .points
                .last()
                .is_some_and(|p| step.is_some_and(|s| l.n as f64 - p.0 > s as f64));
            match answer(l) {
                RowAnswer::Stable(s) => {
                    if let Some(b) = low.breaks.last_mut() {
                        *b = gap || missing;
                    }
                    gap = false;
                    low.points.push((l.n as f64, s.p_inf));
                    low.hollow.push(s.converged == Some(false));
                    low.breaks.push(false);
                }
                a => {
                    gap = true;
                    let mark = match a {
                        RowAnswer::NoneExists { .. } => Mark::NoneExists,
                        _ => Mark::NotReached,
                    };
                    low.marks.push((l.n as f64, l.p_inf.unwrap_or(0.0), mark));
                }
            }
        }
        // Dashed: the boundary lies below the onset where a subcritical
        // wave's stable large orbits reach below p_c.
        low.unstable = vec![true; low.points.len()];
        let (pm, px, mach) = key(rows[0]);
        if let Some(k) = criticals
            .iter()
            .find(|k| (k.pm, k.px, k.mach) == (pm, px, mach))
        {
            if let (Some(n), Some(p)) = (k.n, k.p_inf) {
                low.critical = Some((n as f64, p));
                low.critical_label = Some(if k.established {
                    format!("nonlinear critical n = {n}")
                } else {
                    format!("n = {n}: not established")
                });
            }
        }
        all.push(named(c, "linear onset p_c"));
        lowest.push(named(low, "lowest stable limit cycle"));
    }
    all.extend(lowest);
    Figure {
        analysis: Analysis::Nonlinear,
        title: "Nonlinear flutter boundary: linear onset (solid) and lowest stable limit cycle (dashed)"
            .into(),
        x_label: "circumferential wave number n".into(),
        y_label: "freestream static pressure p_inf (PRESSURE_UNIT)".into(),
        x_is_n: true,
        curves: all,
        plans: Vec::new(),
        y_range: None,
    }
}

fn lowest_frequency(results: &Results) -> Figure {
    let curves = curves(
        sorted(results, Analysis::Modes),
        |l| (l.pm, l.px),
        |&(pm, px)| vec![("pm".into(), sig(pm)), ("px".into(), sig(px))],
        |l| {
            l.freqs_hz
                .as_ref()
                .and_then(|f| f.first())
                .map(|f| (l.n as f64, *f, false))
        },
    );
    Figure {
        analysis: Analysis::Modes,
        title: "Lowest natural frequency".into(),
        x_label: "circumferential wave number n".into(),
        y_label: "lowest natural frequency (Hz)".into(),
        x_is_n: true,
        curves,
        plans: Vec::new(),
        y_range: None,
    }
}

fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        0.1 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

/// Okabe & Ito's colour-blind-safe palette without its yellow (faint on
/// white), then the same hues darker: distinct for 14 curves.
fn curve_colour(i: usize) -> RGBAColor {
    const HUES: [(u8, u8, u8); 7] = [
        (0, 114, 178),   // blue
        (213, 94, 0),    // vermillion
        (0, 158, 115),   // bluish green
        (204, 121, 167), // reddish purple
        (230, 159, 0),   // orange
        (86, 180, 233),  // sky blue
        (0, 0, 0),       // black
    ];
    let (r, g, b) = HUES[i % HUES.len()];
    let dark = |c: u8| if (i / HUES.len()) % 2 == 1 { c / 2 } else { c };
    RGBColor(dark(r), dark(g), dark(b)).to_rgba()
}

/// Words of `text` in lines of at most `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Draws the figure into an SVG file.
/// Refuses a figure's `--out` that would overwrite something else: one of
/// the inputs or their side files (by name or the same file under another
/// name), a name of a side file or a study (the suffixes `run --out`
/// refuses), a link, a directory, or an existing file that is not an SVG
/// figure (results, a meta, a study under another name, a log).
pub fn check_figure_out(out: &Path, inputs: &[impl AsRef<Path>]) -> Result<(), StudyError> {
    use crate::study::collector::{lock_path, rejected_path};
    use crate::study::provenance::meta_path;
    use std::os::unix::fs::MetadataExt;
    let refuse = |reason: String| StudyError::NotResults {
        out: out.to_path_buf(),
        reason,
    };
    crate::study::collector::refuse_suffixes(
        out,
        &[
            (".meta.json", "the meta file of an output"),
            (".lock", "the lock file of an output"),
            (".rejected", "the rejected lines of an output"),
            (".toml", "a study file's name"),
            (".jsonl", "a result file's name"),
        ],
    )?;
    let Ok(meta) = std::fs::symlink_metadata(out) else {
        return Ok(());
    };
    if meta.file_type().is_symlink() {
        return Err(refuse(
            "it is a symbolic link: give the file itself".to_string(),
        ));
    }
    if meta.is_dir() {
        return Err(refuse(
            "it is a directory: give a file, e.g. FIGURE.svg".to_string(),
        ));
    }
    for input in inputs {
        let input = input.as_ref();
        for side in [
            input.to_path_buf(),
            meta_path(input),
            lock_path(input),
            rejected_path(input),
        ] {
            if std::fs::metadata(&side)
                .is_ok_and(|m| m.dev() == meta.dev() && m.ino() == meta.ino())
            {
                return Err(refuse(format!(
                    "it is {}, an input of this plot or one of its side files",
                    side.display()
                )));
            }
        }
    }
    let mut head = [0u8; 256];
    let read = std::fs::File::open(out)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .unwrap_or(0);
    let head = head[..read].trim_ascii_start();
    if !head.is_empty() && !head.starts_with(b"<svg") && !head.starts_with(b"<?xml") {
        return Err(refuse(
            "it exists and is not an SVG figure (a figure is written only over a figure)"
                .to_string(),
        ));
    }
    Ok(())
}

/// The canvas: its width, and the chart's height (frame, ticks and axis
/// labels) between the header and what is written under it.
const WIDTH: u32 = 960;
const CHART_HEIGHT: u32 = 600;
/// The legend: font size, line height, the width of an entry's sample
/// (a line and a dot) before its label.
const LEGEND_FONT: i32 = 13;
const LEGEND_LINE: i32 = 16;
const LEGEND_SAMPLE: i32 = 32;

/// One legend entry: its place under the chart (px from the legend's top
/// left), its label's lines, and whether its curve is drawn dashed.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    pub x: i32,
    pub y: i32,
    pub lines: Vec<String>,
    pub dashed: bool,
}

/// The legend laid out under the chart: entries in as many columns of
/// equal width as fit the canvas, labels wrapped to a column.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendLayout {
    pub entries: Vec<LegendEntry>,
    pub height: u32,
}

/// Characters of a `size` px sans-serif line in `px` pixels (a character is
/// about 0.6 of the size wide).
fn chars_in(px: i32, size: i32) -> usize {
    (px * 10 / (size * 6)).max(8) as usize
}

pub fn legend_layout(curves: &[Curve]) -> LegendLayout {
    let usable = WIDTH as i32 - 32;
    let longest = curves
        .iter()
        .map(|c| c.label.chars().count())
        .max()
        .unwrap_or(0);
    let text_px = (longest as i32 * LEGEND_FONT * 6 + 9) / 10;
    let column = (LEGEND_SAMPLE + text_px + 24).min(usable);
    let columns = (usable / column).max(1) as usize;
    let width = chars_in(column - LEGEND_SAMPLE - 24, LEGEND_FONT);
    let mut entries = Vec::new();
    let mut y = 4;
    for row in curves.chunks(columns) {
        let mut tallest = 1;
        for (k, c) in row.iter().enumerate() {
            let lines = wrap(&c.label, width);
            tallest = tallest.max(lines.len());
            entries.push(LegendEntry {
                x: 16 + k as i32 * column,
                y,
                lines,
                dashed: !c.unstable.is_empty() && c.unstable.iter().all(|u| *u),
            });
        }
        y += LEGEND_LINE * tallest as i32 + 4;
    }
    LegendLayout {
        entries,
        height: if curves.is_empty() { 0 } else { y as u32 + 4 },
    }
}

/// The notes under a figure, wrapped to the canvas: what its marks mean.
fn footnotes(fig: &Figure, y_top: f64) -> Vec<String> {
    let mut notes = Vec::new();
    if fig.curves.iter().any(|c| !c.marks.is_empty()) {
        notes.push(
            "at p_c, no stable limit cycle: triangle = none up to the branches' physical limits, \
             square = not reached (a branch ended short); hollow dot = not converged in the basis",
        );
    }
    if fig
        .curves
        .iter()
        .any(|c| c.points.iter().any(|p| p.1 > y_top))
    {
        notes.push("triangles: onsets above the axis (unconverged), drawn at its top");
    }
    notes
        .iter()
        .flat_map(|n| wrap(n, chars_in(WIDTH as i32 - 32, 12)))
        .collect()
}

pub fn write_svg(fig: &Figure, path: &Path) -> Result<(), StudyError> {
    let err = |e: &dyn std::fmt::Display| StudyError::Plot(format!("{}: {e}", path.display()));
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| StudyError::io(format!("creating {}", dir.display()), e))?;
    }
    let points = || fig.curves.iter().flat_map(|c| c.points.iter());
    let (x0, x1) = padded(points().map(|p| p.0));
    let (y0, y1) = fig.y_range.unwrap_or_else(|| padded(points().map(|p| p.1)));
    // Points outside the y range are drawn on its edge (and marked).
    let clip = |p: (f64, f64)| (p.0, p.1.clamp(y0, y1));

    // The title, and under it the plans naming their shells, wrapped to the
    // canvas (22 px and 12 px sans-serif: about 0.6 of the size a character).
    let title = wrap(&fig.title, chars_in(WIDTH as i32, 22) - 2);
    let plan_lines: Vec<String> = fig
        .plans
        .iter()
        .flat_map(|p| wrap(p, chars_in(WIDTH as i32 - 32, 12)))
        .collect();
    let header = 14 + 26 * title.len() as u32 + 16 * plan_lines.len() as u32;
    // Under the chart, outside its frame: the legend (it never covers a
    // point), then the footnotes, both wrapped to the canvas.
    let legend = legend_layout(&fig.curves);
    let notes = footnotes(fig, y1);
    let below = legend.height + 14 * notes.len() as u32 + 8;
    let height = header + CHART_HEIGHT + below;
    let root = SVGBackend::new(path, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (top, rest) = root.split_vertically(header);
    let (body, _) = rest.split_vertically(CHART_HEIGHT);
    let centred = TextStyle::from(("sans-serif", 22).into_font()).pos(
        plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ),
    );
    for (i, line) in title.iter().enumerate() {
        top.draw(&Text::new(
            line.as_str(),
            (WIDTH as i32 / 2, 10 + 26 * i as i32),
            centred.clone(),
        ))
        .map_err(|e| err(&e))?;
    }
    for (i, line) in plan_lines.iter().enumerate() {
        let y = 12 + 26 * title.len() as i32 + 16 * i as i32;
        top.draw(&Text::new(line.as_str(), (16, y), ("sans-serif", 12)))
            .map_err(|e| err(&e))?;
    }
    let mut chart = ChartBuilder::on(&body)
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    let whole = |x: &f64| {
        if (x - x.round()).abs() < 1e-9 {
            format!("{x:.0}")
        } else {
            String::new()
        }
    };
    let plain = |x: &f64| sig(*x);
    let x_format: &dyn Fn(&f64) -> String = if fig.x_is_n { &whole } else { &plain };
    chart
        .configure_mesh()
        .x_label_formatter(x_format)
        .y_label_formatter(&plain)
        .x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .draw()
        .map_err(|e| err(&e))?;
    if fig.curves.is_empty() {
        // Still a valid figure: say why it is empty.
        root.draw(&Text::new(
            "no points: no job of these files has a value to plot",
            (300, 320),
            ("sans-serif", 18),
        ))
        .map_err(|e| err(&e))?;
    }
    for (i, curve) in fig.curves.iter().enumerate() {
        let color = curve_colour(i);
        let unstable = |k: usize| curve.unstable.get(k).copied().unwrap_or(false);
        // Runs of segments of one kind: solid, or dashed where an end is unstable.
        let n = curve.points.len();
        let dashed = |k: usize| unstable(k) || unstable(k + 1);
        let broken = |k: usize| curve.breaks.get(k).copied().unwrap_or(false);
        let mut runs: Vec<(usize, usize, bool)> = Vec::new();
        let mut start = 0;
        while start + 1 < n {
            if broken(start) {
                start += 1;
                continue;
            }
            let d = dashed(start);
            let mut end = start + 1;
            while end + 1 < n && dashed(end) == d && !broken(end) {
                end += 1;
            }
            runs.push((start, end, d));
            start = end;
        }
        if runs.is_empty() {
            runs.push((0, n.saturating_sub(1), false)); // one point, or none
        }
        for &(a, b, d) in &runs {
            let run = curve
                .points
                .get(a..=b)
                .unwrap_or_default()
                .iter()
                .map(|&p| clip(p));
            if d {
                chart.draw_series(DashedLineSeries::new(run, 8, 6, color.stroke_width(2)))
            } else {
                chart.draw_series(LineSeries::new(run, color.stroke_width(2)))
            }
            .map_err(|e| err(&e))?;
        }
        chart
            .draw_series(
                curve
                    .folds
                    .iter()
                    .map(|&p| Cross::new(p, 7, BLACK.stroke_width(2))),
            )
            .map_err(|e| err(&e))?;
        chart
            .draw_series(curve.points.iter().zip(&curve.hollow).map(|(&p, &hollow)| {
                if hollow {
                    Circle::new(clip(p), 4, color.stroke_width(2))
                } else {
                    Circle::new(clip(p), 3, color.filled())
                }
            }))
            .map_err(|e| err(&e))?;
        // An arrow above each point beyond the top of the axis.
        chart
            .draw_series(
                curve
                    .points
                    .iter()
                    .filter(|p| p.1 > y1)
                    .map(|&p| TriangleMarker::new(clip(p), 7, color.filled())),
            )
            .map_err(|e| err(&e))?;
        chart
            .draw_series(
                curve
                    .marks
                    .iter()
                    .filter(|m| m.2 == Mark::NoneExists)
                    .map(|m| TriangleMarker::new(clip((m.0, m.1)), 7, color.filled())),
            )
            .map_err(|e| err(&e))?;
        chart
            .draw_series(
                curve
                    .marks
                    .iter()
                    .filter(|m| m.2 == Mark::NotReached)
                    .map(|m| {
                        let (x, y) = clip((m.0, m.1));
                        EmptyElement::at((x, y))
                            + Rectangle::new([(-5, -5), (5, 5)], color.stroke_width(2))
                    }),
            )
            .map_err(|e| err(&e))?;
        if let Some(c) = curve.critical.filter(|c| c.1 <= y1) {
            chart
                .draw_series(std::iter::once(Circle::new(c, 8, BLACK.stroke_width(2))))
                .map_err(|e| err(&e))?;
            let name = curve
                .critical_label
                .clone()
                .unwrap_or_else(|| format!("critical n = {}", c.0.round()));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(c) + Text::new(name, (10, 8), ("sans-serif", 13)),
                ))
                .map_err(|e| err(&e))?;
        }
    }
    let legend_top = (header + CHART_HEIGHT) as i32;
    for (i, entry) in legend.entries.iter().enumerate() {
        let color = curve_colour(i);
        let (x, y) = (entry.x, legend_top + entry.y);
        let sample =
            |a: i32, b: i32| PathElement::new(vec![(a, y + 8), (b, y + 8)], color.stroke_width(2));
        if entry.dashed {
            root.draw(&sample(x, x + 9)).map_err(|e| err(&e))?;
            root.draw(&sample(x + 15, x + 24)).map_err(|e| err(&e))?;
        } else {
            root.draw(&sample(x, x + 24)).map_err(|e| err(&e))?;
        }
        root.draw(&Circle::new((x + 12, y + 8), 3, color.filled()))
            .map_err(|e| err(&e))?;
        for (k, line) in entry.lines.iter().enumerate() {
            root.draw(&Text::new(
                line.as_str(),
                (x + LEGEND_SAMPLE, y + 2 + LEGEND_LINE * k as i32),
                ("sans-serif", LEGEND_FONT),
            ))
            .map_err(|e| err(&e))?;
        }
    }
    for (i, line) in notes.iter().enumerate() {
        root.draw(&Text::new(
            line.as_str(),
            (16, legend_top + legend.height as i32 + 14 * i as i32),
            ("sans-serif", 12),
        ))
        .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
