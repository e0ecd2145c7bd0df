//! `shellflutter new <analysis>`: a commented template study of the seed
//! shell with every key of that kind of study, its default and a one-line
//! meaning.
//!
//! The meanings are the first sentences of the key reference,
//! `docs/study-file.md` (compiled in), so that a key is described in one
//! place; the values are the defaults of the validator (`spec`), so that the
//! template says what a study without the key does. `tests/docs_reference.rs`
//! checks that the templates hold every key the reference lists for them and
//! that `plan` and `run` accept them as they are.

use std::fmt::Write;

use crate::study::spec::{ContinuationSpec, FlutterOptions, MeshChoice, NonlinearOptions};

/// The key reference, as shipped.
pub const REFERENCE: &str = include_str!("../../docs/study-file.md");

/// The kinds of study a template is written for: the three analyses, the
/// nonlinear one in its four forms (`[nonlinear] lco`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Modes,
    Flutter,
    /// Frequency–amplitude points (`lco = false`).
    Nonlinear,
    /// Limit cycles by time simulation (`lco = true`).
    Lco,
    /// Branches of limit cycles (`lco = "continuation"`).
    Continuation,
    /// The Hopf points of the basis, of a perfect or imperfect shell
    /// (`lco = "hopf"`).
    Hopf,
}

impl Kind {
    pub const ALL: [Kind; 6] = [
        Kind::Modes,
        Kind::Flutter,
        Kind::Nonlinear,
        Kind::Lco,
        Kind::Continuation,
        Kind::Hopf,
    ];

    /// The name in the reference's "used by" column and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Modes => "modes",
            Kind::Flutter => "flutter",
            Kind::Nonlinear => "nonlinear",
            Kind::Lco => "lco",
            Kind::Continuation => "continuation",
            Kind::Hopf => "hopf",
        }
    }

    fn analysis(self) -> &'static str {
        match self {
            Kind::Modes => "modes",
            Kind::Flutter => "flutter",
            _ => "nonlinear",
        }
    }

    fn title(self) -> &'static str {
        match self {
            Kind::Modes => "Natural frequencies of the prestressed shell in vacuo",
            Kind::Flutter => "Linear flutter onset (lowest p_inf with an unstable mode)",
            Kind::Nonlinear => "Frequency-amplitude points of nonlinear modal dynamics",
            Kind::Lco => "Limit cycles by time simulation from a small disturbance",
            Kind::Continuation => {
                "Branches of limit cycles continued from the Hopf point, with their stability"
            }
            Kind::Hopf => "Hopf points of the modal basis of a perfect and an imperfect shell",
        }
    }
}

/// One row of the key reference.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyDoc {
    /// Dotted: `name`, `shell.E`, `nonlinear.lco`.
    pub key: String,
    pub kind: String,
    pub default: String,
    pub range: String,
    /// `all`, or names of [`Kind`]s.
    pub used_by: Vec<String>,
    pub meaning: String,
}

impl KeyDoc {
    pub fn used_by(&self, kind: Kind) -> bool {
        self.used_by.iter().any(|u| u == "all" || u == kind.name())
    }

    /// The first sentence of the meaning: the template's comment.
    pub fn summary(&self) -> &str {
        match self.meaning.find(". ") {
            Some(i) => &self.meaning[..=i],
            None => &self.meaning,
        }
    }
}

/// The rows of the key reference's tables: under `## Top level` the
/// top-level keys, under ``## `[section]` `` that section's, each row
/// `| `key` | type | default | range | used by | meaning |`.
pub fn reference(text: &str) -> Vec<KeyDoc> {
    let mut section: Option<String> = None;
    let mut rows = Vec::new();
    for line in text.lines() {
        if let Some(heading) = line.strip_prefix("## ") {
            let heading = heading.trim().trim_matches('`');
            section = if heading == "Top level" {
                Some(String::new())
            } else {
                heading
                    .strip_prefix('[')
                    .and_then(|h| h.strip_suffix(']'))
                    .map(str::to_string)
            };
            continue;
        }
        let Some(section) = &section else { continue };
        let cells: Vec<&str> = line.trim().split('|').map(str::trim).collect();
        // `| a | b |` splits into ["", a, b, ""].
        if cells.len() != 8 || !cells[1].starts_with('`') {
            continue;
        }
        let key = cells[1].trim_matches('`');
        rows.push(KeyDoc {
            key: if section.is_empty() {
                key.to_string()
            } else {
                format!("{section}.{key}")
            },
            kind: cells[2].to_string(),
            default: cells[3].to_string(),
            range: cells[4].to_string(),
            used_by: cells[5].split(',').map(|u| u.trim().to_string()).collect(),
            meaning: cells[6].to_string(),
        });
    }
    rows
}

/// A key's line in a template: set to a value, or shown commented out
/// with an example when its default is "absent"; a costly key is set to
/// what converges on the seed shell, with what it costs and what less risks.
enum Value {
    Set(String),
    Unset { example: String, default: String },
    Costly { value: String, cost: &'static str },
}

/// A float as TOML writes it (`20.0`, not the integer `20`).
fn float(x: f64) -> String {
    let s = format!("{x}");
    if s.contains(['.', 'e', 'E']) || !x.is_finite() {
        s
    } else {
        format!("{s}.0")
    }
}

fn quoted(s: &str) -> String {
    format!("{s:?}")
}

/// The keys of a template, by section, in the reference's order within each.
fn values(kind: Kind, name: &str) -> Vec<(&'static str, &'static str, Value)> {
    use Value::{Costly, Set, Unset};
    let s = crate::samples::seed_shell();
    let set = |v: String| Set(v);
    let costly = |value: String, cost: &'static str| Costly { value, cost };
    let flutter = FlutterOptions::default();
    let nonlinear = NonlinearOptions::default();
    let continuation = ContinuationSpec::default();
    let limit_cycles = matches!(kind, Kind::Lco | Kind::Continuation | Kind::Hopf);
    let structure = if limit_cycles {
        crate::nonlinear::StructureModel::Donnell
    } else {
        crate::nonlinear::StructureModel::Linear
    };
    let steps = if limit_cycles {
        crate::nonlinear::limit_cycle_steps_per_period(structure)
    } else {
        crate::nonlinear::default_steps_per_period(
            structure,
            crate::nonlinear::default_start(structure),
        )
    };
    let mut v = vec![
        ("", "name", set(quoted(name))),
        ("", "analysis", set(quoted(kind.analysis()))),
        (
            "",
            "units",
            set(quoted(crate::study::spec::Units::InLbfS.name())),
        ),
        ("shell", "E", set(format!("{:.1e}", s.e))),
        ("shell", "nu", set(float(s.nu))),
        ("shell", "h", set(float(s.h))),
        ("shell", "L", set(float(s.length))),
        ("shell", "R", set(float(s.radius))),
        ("shell", "rho", set(float(s.rho))),
        (
            "shell",
            "ends",
            set(r#"["simply-supported", "simply-supported"]"#.to_string()),
        ),
    ];
    // The fixed meshes of the Hopf and continuation templates, the tolerance
    // shown as what elements = "auto" would use.
    let fixed_mesh = match kind {
        Kind::Hopf => Some(costly(
            "40".to_string(),
            "the modes and their modal tensors are built on this mesh once per \
             (n, pm, px, mach), the imperfection's terms once per job (about a second \
             here); the split of the Hopf points at 0.02 h moves by 2e-3 of itself \
             from 40 to 640 elements (docs/imperfections.md), at 99 s of CPU a job.",
        )),
        Kind::Continuation => Some(costly(
            "160".to_string(),
            "the mesh of the shipped continuation studies: the modes and the \
             modal tensors are built on it once per job (seconds); a coarser \
             mesh moves the modes the basis is made of.",
        )),
        _ => None,
    };
    if let Some(elements) = fixed_mesh {
        v.push(("shell", "elements", elements));
        v.push((
            "shell",
            "mesh_tolerance",
            Unset {
                example: format!("{:e}", MeshChoice::DEFAULT_TOLERANCE),
                default: format!(
                    "{:e}, used with elements = \"auto\"",
                    MeshChoice::DEFAULT_TOLERANCE
                ),
            },
        ));
    } else {
        v.extend([
            (
                "shell",
                "elements",
                costly(
                    quoted("auto"),
                    "each job doubles its mesh from 20 elements until its results \
                     change by less than mesh_tolerance (elements_used and mesh_error \
                     in the record); a fixed count is cheaper and unchecked.",
                ),
            ),
            (
                "shell",
                "mesh_tolerance",
                set(format!("{:e}", MeshChoice::DEFAULT_TOLERANCE)),
            ),
        ]);
    }
    if kind != Kind::Modes {
        v.extend([
            ("shell", "damping_ratio", set(float(0.0))),
            ("flow", "a_inf", set(float(8400.0))),
            ("flow", "gamma", set(float(1.4))),
            ("flow", "piston_order", set("3".to_string())),
            ("flow", "piston_model", set(quoted("classical"))),
        ]);
    }
    // Small grids of the seed shell: a first run takes seconds to minutes.
    let (n, pm) = match kind {
        Kind::Modes => ("{ from = 15, to = 30, step = 1 }", "[0.0, 0.5]"),
        Kind::Flutter => ("{ from = 20, to = 28, step = 1 }", "[0.0, 0.5]"),
        Kind::Nonlinear | Kind::Lco | Kind::Hopf => ("[23]", "[0.5]"),
        Kind::Continuation => ("[24]", "[0.0]"),
    };
    v.extend([
        ("grid", "n", set(n.to_string())),
        ("grid", "pm", set(pm.to_string())),
        ("grid", "px", set("[0.0]".to_string())),
    ]);
    if kind != Kind::Modes {
        v.push(("grid", "mach", set("[3.0]".to_string())));
    }
    match kind {
        Kind::Nonlinear => v.extend([
            (
                "grid",
                "p_inf",
                Unset {
                    example: "[1.0]".to_string(),
                    default: "each job at its own linear flutter onset".to_string(),
                },
            ),
            (
                "grid",
                "amplitude",
                set("{ from = 0.1, to = 2.0, count = 20 }".to_string()),
            ),
        ]),
        Kind::Lco => v.extend([
            // Above the onset of n = 23, pm = 0.5 psi (about 1.2 psi).
            ("grid", "p_inf", set("[1.3]".to_string())),
            (
                "grid",
                "amplitude",
                Unset {
                    example: "[0.1]".to_string(),
                    default: "0.1".to_string(),
                },
            ),
        ]),
        Kind::Hopf => v.push(("grid", "imperfection", set("[0.0, 0.02, 0.04]".to_string()))),
        _ => {}
    }
    match kind {
        Kind::Modes => {}
        // The basis of studies/olson-fung-flutter.toml, not the library's
        // default (10 modes, which enters the plan hash of studies that
        // leave the key out): with 10, 11 of this grid's 18 rows fail the
        // basis check, the critical one among them.
        Kind::Flutter => v.extend([
            (
                "flutter",
                "flutter_modes",
                costly(
                    SHIPPED_FLUTTER_MODES.to_string(),
                    "every row of this grid converges with 20 (basis_change below \
                     basis_tolerance against check_modes), as in \
                     studies/olson-fung-flutter.toml; each p_inf step of the search \
                     solves an eigenproblem of twice this size. The default, 10, \
                     leaves 11 of these 18 rows unconverged, the critical n among them.",
                ),
            ),
            ("flutter", "p_inf_max", set(float(flutter.p_inf_max))),
            (
                "flutter",
                "check_modes",
                costly(
                    SHIPPED_CHECK_MODES.to_string(),
                    "every onset is found again in this larger basis (its relative \
                     change is the record's basis_change), a second search in a larger \
                     system; 0 turns the check off (no converged verdict), fewer modes \
                     make it weaker.",
                ),
            ),
            (
                "flutter",
                "basis_tolerance",
                set(format!("{:e}", flutter.basis_tolerance)),
            ),
        ]),
        Kind::Nonlinear => v.extend([
            (
                "flutter",
                "flutter_modes",
                set(flutter.flutter_modes.to_string()),
            ),
            ("flutter", "p_inf_max", set(float(flutter.p_inf_max))),
        ]),
        Kind::Lco | Kind::Continuation => {
            v.push(("flutter", "p_inf_max", set(float(flutter.p_inf_max))));
        }
        // Above both Hopf points of n = 23, pm = 0.5 psi (0.64 psi), and
        // 100× fewer eigenvalue samples to bracket them than the default.
        Kind::Hopf => v.push(("flutter", "p_inf_max", set(float(2.0)))),
    }
    if kind == Kind::Modes || kind == Kind::Flutter {
        return v;
    }
    let model = if limit_cycles {
        "coupled"
    } else {
        nonlinear.model.as_str()
    };
    let lco = match kind {
        Kind::Lco => "true".to_string(),
        Kind::Continuation => quoted("continuation"),
        Kind::Hopf => quoted("hopf"),
        _ => "false".to_string(),
    };
    let family = || Unset {
        example: nonlinear.axial_modes.to_string(),
        default: "axial_modes".to_string(),
    };
    // Continuation: the basis of studies/olson-fung-lco-continuation.toml
    // and olson-fung-flutter-boundary.toml (its convergence is stated there).
    let (axial, axisymmetric, double) = if kind == Kind::Continuation {
        (
            costly(
                "12".to_string(),
                "the shipped basis: the Hopf points are the flutter study's converged \
                 onsets within 1e-3 (tests/nonlinear_continuation_basis.rs); the modal \
                 tensors grow as the fourth power of the modes, and fewer modes move the \
                 onset and the branch.",
            ),
            costly(
                "20".to_string(),
                "condensed (continuation_axisymmetric), they add no dynamic states; the \
                 fold of n = 26, pm = 0.5 lies at p/p_c 0.939, 0.8823, 0.8716, 0.8703 with \
                 10, 16, 20, 24 of them (in-plane degree 16): fewer move it.",
            ),
            costly(
                "2".to_string(),
                "4 instead of 2 move the fold by 7.8e-4; with 6-10 of them the cos 2n theta \
                 modes flutter on their own below the onset of n (n = 26, pm = 0.5).",
            ),
        )
    } else {
        (set(nonlinear.axial_modes.to_string()), family(), family())
    };
    v.extend([
        ("nonlinear", "model", set(quoted(model))),
        ("nonlinear", "lco", set(lco)),
        ("nonlinear", "axial_modes", axial),
        ("nonlinear", "steps_per_period", set(steps.to_string())),
        ("nonlinear", "structure", set(quoted(structure.as_str()))),
        ("nonlinear", "axisymmetric_modes", axisymmetric),
        ("nonlinear", "double_modes", double),
    ]);
    if structure != crate::nonlinear::StructureModel::Linear {
        let (axial_n, axisymmetric_n) = if kind == Kind::Continuation {
            (12, 20)
        } else {
            (nonlinear.axial_modes, nonlinear.axial_modes)
        };
        v.push((
            "nonlinear",
            "inplane_degree",
            Unset {
                example: crate::nonlinear::InplaneBasis::degree_for(axial_n, axisymmetric_n)
                    .to_string(),
                default: "axial_modes + axisymmetric_modes, within 16..=60 (the Legendre \
                          degree of the in-plane fields Donnell's strains condense)"
                    .to_string(),
            },
        ));
    }
    match kind {
        Kind::Nonlinear => v.push((
            "nonlinear",
            "start",
            set(quoted(match crate::nonlinear::default_start(structure) {
                crate::nonlinear::Start::LeadOnly => "lead-only",
                crate::nonlinear::Start::QuasiStatic => "quasi-static",
            })),
        )),
        Kind::Continuation => v.extend([
            (
                "nonlinear",
                "continuation_orbits",
                set(if continuation.companions {
                    crate::study::spec::COMPANION_ORBITS.to_string()
                } else {
                    continuation.orbits.to_string()
                }),
            ),
            (
                "nonlinear",
                "continuation_step",
                set(float(continuation.step)),
            ),
            (
                "nonlinear",
                "continuation_axisymmetric",
                costly(
                    quoted("quasi-static"),
                    "as dynamic coordinates (the default, \"dynamic\") the crowded \
                     breathing modes flutter on their own from about 10 of them and the \
                     amplitudes do not converge in their number; 3 dynamic ones gave \
                     supercritical branches, a truncation artefact (docs/analyses.md). \
                     Condensed, q_A is solved at every state: no states of its own.",
                ),
            ),
            (
                "nonlinear",
                "periodic_solver",
                set(quoted("harmonic-balance")),
            ),
            (
                "nonlinear",
                "companions",
                costly(
                    continuation.companions.to_string(),
                    "the companions double the modes of cos n theta and cos 2n theta, and \
                     both waves are continued: about 40 s of CPU a job in \
                     studies/olson-fung-flutter-boundary.toml; false is cheaper and its \
                     stability verdicts hold only inside the cos families.",
                ),
            ),
            (
                "nonlinear",
                "waves",
                set(format!("{:?}", continuation.waves.names())),
            ),
            (
                "nonlinear",
                "continuation_p_min",
                set(float(continuation.p_min)),
            ),
            (
                "nonlinear",
                "continuation_amplitude_max",
                set(float(continuation.amplitude_max)),
            ),
            (
                "nonlinear",
                "basis_check",
                set(continuation.basis_check.is_some().to_string()),
            ),
            (
                "nonlinear",
                "basis_tolerance",
                set(float(
                    continuation
                        .basis_check
                        .unwrap_or(crate::study::spec::NONLINEAR_BASIS_TOLERANCE),
                )),
            ),
        ]),
        Kind::Hopf => v.push((
            "imperfection",
            "shapes",
            set(format!(
                "[{{ k = {}, trig = \"cos\", m = 1, amplitude = 1.0 }}]",
                2 * 23
            )),
        )),
        _ => {}
    }
    v
}

/// The template study of `kind`, named `name` (its results go to
/// `results/NAME.jsonl`).
pub fn template(kind: Kind, name: &str) -> String {
    let docs = reference(REFERENCE);
    let summary = |section: &str, key: &str| {
        let dotted = if section.is_empty() {
            key.to_string()
        } else {
            format!("{section}.{key}")
        };
        docs.iter()
            .find(|d| d.key == dotted)
            .map_or_else(String::new, |d| d.summary().to_string())
    };
    let mut o = String::new();
    let _ = writeln!(
        o,
        "# {}: Olson & Fung's copper shell (lbf-in-s units).",
        kind.title()
    );
    let _ = writeln!(
        o,
        "# Written by `shellflutter new {}`: every key with what it means, at its default",
        kind.name()
    );
    let _ = writeln!(
        o,
        "# or, where a costly key's default does not converge on this shell, at the value"
    );
    let _ = writeln!(
        o,
        "# that does (with its cost). All keys: docs/study-file.md. Check it with"
    );
    let _ = writeln!(
        o,
        "# `shellflutter plan FILE`, run it with `shellflutter run FILE`."
    );
    let mut current = "";
    for (section, key, value) in values(kind, name) {
        if section != current {
            current = section;
            let _ = writeln!(o, "\n[{section}]");
        }
        let meaning = summary(section, key);
        match value {
            Value::Set(v) => {
                let _ = writeln!(o, "\n# {meaning}\n{key} = {v}");
            }
            Value::Unset { example, default } => {
                let _ = writeln!(o, "\n# {meaning} Default: {default}.\n# {key} = {example}");
            }
            Value::Costly { value, cost } => {
                let _ = writeln!(o, "\n# {meaning}");
                for line in wrap(&format!("Cost: {cost}"), 76) {
                    let _ = writeln!(o, "# {line}");
                }
                let _ = writeln!(o, "{key} = {value}");
            }
        }
    }
    o
}

/// The flutter basis of studies/olson-fung-flutter.toml.
pub const SHIPPED_FLUTTER_MODES: usize = 20;
/// Its check basis (the default 1.5 × 20).
pub const SHIPPED_CHECK_MODES: usize = 30;

/// Words of `text` in lines of at most `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_has_rows_for_every_section() {
        let docs = reference(REFERENCE);
        for key in [
            "name",
            "shell.E",
            "flow.a_inf",
            "grid.n",
            "flutter.p_inf_max",
            "nonlinear.lco",
        ] {
            assert!(docs.iter().any(|d| d.key == key), "{key} missing");
        }
    }

    #[test]
    fn costly_keys_are_set_to_the_shipped_basis_with_their_cost() {
        let flutter = template(Kind::Flutter, "f");
        assert!(flutter.contains("\nflutter_modes = 20\n"), "{flutter}");
        assert!(flutter.contains("\ncheck_modes = 30\n"), "{flutter}");
        let c = template(Kind::Continuation, "c");
        for line in [
            "\nelements = 160\n",
            "\naxial_modes = 12\n",
            "\naxisymmetric_modes = 20\n",
            "\ndouble_modes = 2\n",
            "\ncontinuation_axisymmetric = \"quasi-static\"\n",
        ] {
            assert!(c.contains(line), "{line:?} in {c}");
        }
        // Each costly key says what it costs, just above it.
        for t in [&flutter, &c] {
            let lines: Vec<&str> = t.lines().collect();
            let costs = lines.iter().filter(|l| l.starts_with("# Cost: ")).count();
            assert!(costs >= 3, "{t}");
        }
    }

    #[test]
    fn wrap_keeps_every_word_within_the_width() {
        let text = "one two three four five six seven eight nine ten";
        let lines = wrap(text, 10);
        assert!(lines.iter().all(|l| l.chars().count() <= 10), "{lines:?}");
        assert_eq!(lines.join(" "), text);
    }

    #[test]
    fn floats_stay_floats() {
        assert_eq!(float(20.0), "20.0");
        assert_eq!(float(0.05), "0.05");
        assert_eq!(float(0.000833), "0.000833");
    }
}
