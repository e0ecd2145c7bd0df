//! The user guide against the program, both ways.
//!
//! - The key reference (`docs/study-file.md`) against the parser: every key
//!   the parser accepts is documented, every documented key is accepted. The
//!   accepted keys come from the parser's own serde schema
//!   (`spec::accepted_keys`), not from a second list.
//! - The templates of `shellflutter new`: each holds exactly the keys the
//!   reference lists for its kind, is refused as an overwrite, and `plan` and
//!   a one-job `run` accept it as it is.
//! - The record-field reference (`docs/analyses.md`, "Record fields")
//!   against a real record of each kind of study: every field written is
//!   documented for that kind, every field documented as `always` (or
//!   `status = "ok"` on a successful record) is written.
//!
//! Exact comparisons of names: there is no tolerance.

mod study_support;

use std::collections::{BTreeMap, BTreeSet};

use shellflutter::study::spec::{Study, accepted_keys};
use shellflutter::study::template::{self, Kind, reference};
use study_support::*;

fn study_file_doc() -> String {
    std::fs::read_to_string("docs/study-file.md").expect("docs/study-file.md")
}

#[test]
fn every_accepted_key_is_documented_and_every_documented_key_accepted() {
    let accepted: BTreeSet<String> = accepted_keys().into_iter().collect();
    let docs = reference(&study_file_doc());
    let documented: BTreeSet<String> = docs.iter().map(|d| d.key.clone()).collect();
    assert!(accepted.len() > 30, "the parser's keys: {accepted:?}");
    assert_eq!(docs.len(), documented.len(), "a key documented twice");
    let undocumented: Vec<_> = accepted.difference(&documented).collect();
    assert!(
        undocumented.is_empty(),
        "keys the parser accepts that docs/study-file.md does not document (add a row to its section's table): {undocumented:?}"
    );
    let unknown: Vec<_> = documented.difference(&accepted).collect();
    assert!(
        unknown.is_empty(),
        "keys docs/study-file.md documents that the parser refuses: {unknown:?}"
    );
    // The binary compiles the same page in (the templates' comments).
    assert_eq!(template::REFERENCE, study_file_doc());
}

#[test]
fn every_documented_key_is_described_in_full() {
    let kinds: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
    for d in reference(&study_file_doc()) {
        for (what, cell) in [
            ("type", &d.kind),
            ("default", &d.default),
            ("range", &d.range),
            ("meaning", &d.meaning),
        ] {
            assert!(!cell.is_empty(), "{}: empty {what}", d.key);
        }
        assert!(
            d.summary().ends_with('.'),
            "{}: meaning {:?}",
            d.key,
            d.meaning
        );
        for u in &d.used_by {
            assert!(
                u == "all" || kinds.contains(&u.as_str()),
                "{}: used by {u:?}, not one of all, {kinds:?}",
                d.key
            );
        }
    }
}

/// The keys a template sets (`key = v`) or shows commented out
/// (`# key = v`), dotted by their section.
fn template_keys(text: &str) -> BTreeSet<String> {
    let mut section = String::new();
    let mut keys = BTreeSet::new();
    for line in text.lines() {
        if let Some(s) = line.strip_prefix('[') {
            section = s.trim_end_matches(']').to_string();
            continue;
        }
        let line = line.strip_prefix("# ").unwrap_or(line);
        let Some((key, _)) = line.split_once(" = ") else {
            continue;
        };
        if key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') && !key.is_empty() {
            keys.insert(if section.is_empty() {
                key.to_string()
            } else {
                format!("{section}.{key}")
            });
        }
    }
    keys
}

#[test]
fn each_template_holds_the_keys_of_its_kind_and_parses() {
    let docs = reference(&study_file_doc());
    for kind in Kind::ALL {
        let text = template::template(kind, "t");
        let want: BTreeSet<String> = docs
            .iter()
            .filter(|d| d.used_by(kind))
            .map(|d| d.key.clone())
            .collect();
        assert_eq!(
            template_keys(&text),
            want,
            "template {} against the reference's keys used by it (src/study/template.rs, docs/study-file.md)",
            kind.name()
        );
        Study::from_toml(&text, kind.name())
            .unwrap_or_else(|e| panic!("template {}: {e}\n{text}", kind.name()));
    }
}

/// Flattened field names of a record: `branch[].p_inf` for the objects of a
/// list, `coefficients.eta` for an object's.
fn fields(v: &serde_json::Value) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (k, x) in v.as_object().expect("a record is an object") {
        out.insert(k.clone());
        match x {
            serde_json::Value::Object(o) => out.extend(o.keys().map(|i| format!("{k}.{i}"))),
            serde_json::Value::Array(a) => {
                for item in a.iter().filter_map(|i| i.as_object()) {
                    out.extend(item.keys().map(|i| format!("{k}[].{i}")));
                }
            }
            _ => {}
        }
    }
    out
}

/// The record-field tables of docs/analyses.md: field -> (kinds, when).
fn record_reference() -> BTreeMap<String, Vec<(Vec<String>, String)>> {
    let text = std::fs::read_to_string("docs/analyses.md").expect("docs/analyses.md");
    let part = text
        .split("\n## Record fields")
        .nth(1)
        .expect("docs/analyses.md has a `## Record fields` section");
    let part = part.split("\n## ").next().unwrap();
    let all: Vec<String> = Kind::ALL.iter().map(|k| k.name().to_string()).collect();
    let mut kinds = Vec::new();
    let mut map: BTreeMap<String, Vec<(Vec<String>, String)>> = BTreeMap::new();
    for line in part.lines() {
        if let Some(h) = line.strip_prefix("### ") {
            // Backticked words name the kinds; "Every record" is all of them.
            kinds = h
                .split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_string)
                .collect();
            if kinds.is_empty() {
                kinds = all.clone();
            }
            for k in &kinds {
                assert!(all.contains(k), "heading {h:?}: {k} is not a kind of study");
            }
            continue;
        }
        let cells: Vec<&str> = line.trim().split('|').map(str::trim).collect();
        if cells.len() == 6 && cells[1].starts_with('`') {
            map.entry(cells[1].trim_matches('`').to_string())
                .or_default()
                .push((kinds.clone(), cells[3].to_string()));
        }
    }
    map
}

/// Checks one record of `kind` against the reference both ways.
fn check_record(kind: &str, record: &serde_json::Value) {
    let docs = record_reference();
    let written = fields(record);
    let ok = record["status"] == "ok";
    let of_kind = |field: &str| {
        docs.get(field)
            .into_iter()
            .flatten()
            .find(|(kinds, _)| kinds.iter().any(|k| k == kind))
    };
    for f in &written {
        assert!(
            of_kind(f).is_some(),
            "{kind}: the record writes `{f}`, which docs/analyses.md (Record fields) does not document for {kind}"
        );
    }
    for (field, rows) in &docs {
        for (kinds, when) in rows {
            let required = when == "always" || (ok && when == "status = \"ok\"");
            if kinds.iter().any(|k| k == kind) && required {
                assert!(
                    written.contains(field),
                    "{kind}: docs/analyses.md says `{field}` is written ({when}); this record lacks it: {record}"
                );
            }
        }
    }
}

/// `new`, then `plan`, then a one-job `run` of each template; the records
/// are checked against the record-field reference. The limit-cycle and
/// continuation jobs take ~15 s each on the "auto" mesh.
#[test]
fn templates_are_written_once_planned_run_and_their_records_documented() {
    let dir = tmpdir("docs-templates");
    for kind in Kind::ALL {
        let file = dir.join(format!("my-{}.toml", kind.name()));
        let f = file.to_str().unwrap();
        let o = run_ok(&["new", kind.name(), f]);
        assert!(stderr(&o).contains("wrote"), "{}", stderr(&o));
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(
            text.contains(&format!("name = \"my-{}\"", kind.name())),
            "{text}"
        );

        // A second `new` on the same file is refused and leaves it alone.
        std::fs::write(&file, format!("{text}# edited\n")).unwrap();
        let again = run(&["new", kind.name(), f]);
        assert_eq!(again.status.code(), Some(2), "{}", stderr(&again));
        assert!(
            stderr(&again).contains("not overwritten"),
            "{}",
            stderr(&again)
        );
        assert_eq!(
            std::fs::read_to_string(&file).unwrap(),
            format!("{text}# edited\n")
        );

        let plan = stdout(&run_ok(&["plan", f]));
        let jobs: u64 = plan
            .lines()
            .find_map(|l| l.strip_prefix("jobs: "))
            .and_then(|j| j.split_whitespace().next())
            .and_then(|j| j.parse().ok())
            .unwrap_or_else(|| panic!("{plan}"));
        let out = dir.join(format!("my-{}.jsonl", kind.name()));
        let shard = format!("1/{jobs}");
        run_ok(&["run", f, "--out", out.to_str().unwrap(), "--shard", &shard]);
        let recs = records(&[&out]);
        assert_eq!(recs.len(), 1, "{}: {recs:?}", kind.name());
        let record = recs.values().next().unwrap();
        assert_eq!(record["status"], "ok", "{}: {record}", kind.name());
        check_record(kind.name(), record);
    }
    // `-` prints the template.
    let o = run_ok(&["new", "frequency-amplitude", "-"]);
    assert_eq!(stdout(&o), template::template(Kind::Nonlinear, "nonlinear"));
}

#[test]
fn an_error_record_is_documented() {
    let dir = tmpdir("docs-error-record");
    // External pressure of 100 psi buckles the thin shell at n = 3.
    let study = write(&dir, "s.toml", &small_modes("buckled", "[3]", "[-100.0]"));
    let out = dir.join("out.jsonl");
    run_ok(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let recs = records(&[&out]);
    let record = recs.values().next().unwrap();
    assert_eq!(record["status"], "error", "{record}");
    check_record("modes", record);
}
