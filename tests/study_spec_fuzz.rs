//! Robust parsing at scale: 10 000 random mutations of the
//! shipped studies (`studies/*.toml`): keys deleted, duplicated, renamed,
//! added or retyped; values swapped for NaN, ±inf, huge, negative, zero,
//! empty lists, strings; ranges given in wrong forms (`from` alone, both
//! `step` and `count`, inverted, zero or negative step and count, huge
//! counts). Each variant is validated (`Study::from_toml`) and, when valid,
//! planned (first and last job decoded, canonical study and plan hash).
//! Required: never a panic; every error names a key (the dotted key of a
//! parse or validation error, or the grid for a plan that is too large);
//! its time is printed, not asserted (about 0.3 s idle). The PRNG (SplitMix64) is written here and
//! seeded: the same variants every run (`SHELLFLUTTER_FUZZ_SEED` picks
//! others), and a failure prints its text.

use std::panic::{AssertUnwindSafe, catch_unwind};
mod study_support;

use std::time::Instant;

use shellflutter::study::provenance::{canonical_study, plan_hash};
use shellflutter::study::{Plan, Study, StudyError};
use toml::{Table, Value};

use study_support::SplitMix as Rng;

/// Every key path of the document: `["grid", "n", "from"]`, …
fn paths(t: &Table, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    for (k, v) in t {
        prefix.push(k.clone());
        out.push(prefix.clone());
        if let Value::Table(inner) = v {
            paths(inner, prefix, out);
        }
        prefix.pop();
    }
}

fn parent_mut<'a>(t: &'a mut Table, path: &[String]) -> Option<&'a mut Table> {
    let mut cur = t;
    for k in &path[..path.len() - 1] {
        cur = cur.get_mut(k)?.as_table_mut()?;
    }
    Some(cur)
}

/// A value a user might write by mistake, or a legitimate one of another type.
fn odd_value(rng: &mut Rng, old: Option<&Value>) -> Value {
    let num = old.and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)));
    let range = |rng: &mut Rng| -> Value {
        let mut t = Table::new();
        let forms: &[&[(&str, Value)]] = &[
            &[("from", Value::Float(1.0))],
            &[("from", Value::Float(1.0)), ("to", Value::Float(5.0))],
            &[
                ("from", Value::Float(1.0)),
                ("to", Value::Float(5.0)),
                ("step", Value::Float(1.0)),
                ("count", Value::Integer(5)),
            ],
            &[
                ("from", Value::Float(5.0)),
                ("to", Value::Float(1.0)),
                ("step", Value::Float(1.0)),
            ],
            &[
                ("from", Value::Float(1.0)),
                ("to", Value::Float(5.0)),
                ("step", Value::Float(0.0)),
            ],
            &[
                ("from", Value::Float(1.0)),
                ("to", Value::Float(5.0)),
                ("step", Value::Float(-1.0)),
            ],
            &[
                ("from", Value::Float(1.0)),
                ("to", Value::Float(5.0)),
                ("step", Value::Float(1e-300)),
            ],
            &[
                ("from", Value::Float(1.0)),
                ("to", Value::Float(5.0)),
                ("count", Value::Integer(0)),
            ],
            &[
                ("from", Value::Float(1.0)),
                ("to", Value::Float(5.0)),
                ("count", Value::Integer(-3)),
            ],
            &[
                ("from", Value::Float(1.0)),
                ("to", Value::Float(5.0)),
                ("count", Value::Integer(i64::MAX)),
            ],
            &[
                ("from", Value::Float(1.0)),
                ("to", Value::Float(1.0)),
                ("count", Value::Integer(4)),
            ],
            &[
                ("from", Value::Float(f64::NAN)),
                ("to", Value::Float(5.0)),
                ("step", Value::Float(1.0)),
            ],
            &[
                ("from", Value::Float(0.0)),
                ("to", Value::Float(f64::INFINITY)),
                ("count", Value::Integer(3)),
            ],
            &[
                ("from", Value::String("1".into())),
                ("to", Value::Float(5.0)),
                ("step", Value::Float(1.0)),
            ],
            &[
                ("from", Value::Float(1.0)),
                ("to", Value::Float(5.0)),
                ("count", Value::Float(2.5)),
            ],
            &[("to", Value::Float(5.0)), ("step", Value::Float(1.0))],
            &[
                ("from", Value::Float(1.0)),
                ("to", Value::Float(5.0)),
                ("stride", Value::Float(1.0)),
            ],
        ];
        for (k, v) in *rng.pick(forms) {
            t.insert(k.to_string(), v.clone());
        }
        Value::Table(t)
    };
    match rng.below(18) {
        0 => Value::Float(f64::NAN),
        1 => Value::Float(f64::INFINITY),
        2 => Value::Float(f64::NEG_INFINITY),
        3 => Value::Float(1e308),
        4 => Value::Integer(i64::MAX),
        5 => Value::Integer(i64::MIN),
        6 => Value::Float(-num.unwrap_or(1.0)),
        7 => Value::Float(0.0),
        8 => Value::Array(vec![]),
        9 => Value::String("x".into()),
        10 => Value::Boolean(true),
        11 => Value::Table(Table::new()),
        12 | 13 => range(rng),
        14 => Value::Array(vec![Value::Float(1.0), Value::String("a".into())]),
        15 => Value::Array(vec![Value::Float(2.0), Value::Float(2.0)]),
        16 => Value::Float(num.unwrap_or(1.0) * 1e12),
        _ => Value::Float(num.unwrap_or(1.0) + 0.5),
    }
}

/// One random edit of the document, or of its text for a duplicated key.
fn mutate(rng: &mut Rng, doc: &mut Table, dup_lines: &mut Vec<usize>) {
    let mut all = Vec::new();
    paths(doc, &mut Vec::new(), &mut all);
    if all.is_empty() {
        return;
    }
    let path = rng.pick(&all).clone();
    let last = path.last().unwrap().clone();
    let Some(parent) = parent_mut(doc, &path) else {
        return;
    };
    match rng.below(7) {
        0 => {
            parent.remove(&last);
        }
        6 => {
            // A plausible edit (scaled number), so that many variants stay valid.
            let factor = [0.5, 0.9, 1.1, 2.0][rng.below(4)];
            let v = match parent.get(&last) {
                Some(Value::Float(x)) => Value::Float(x * factor),
                Some(Value::Integer(k)) => Value::Integer(((*k as f64) * factor).round() as i64),
                _ => return,
            };
            parent.insert(last, v);
        }
        1 => {
            let old = parent.get(&last).cloned();
            parent.insert(last, odd_value(rng, old.as_ref()));
        }
        2 => {
            let v = parent.remove(&last).unwrap();
            parent.insert(format!("{last}x"), v);
        }
        3 => {
            let v = odd_value(rng, None);
            parent.insert("colour".into(), v);
        }
        4 => dup_lines.push(rng.below(40)),
        _ => {
            // A list of odd values in place of a grid key or a scalar.
            let old = parent.get(&last).cloned();
            let v = (0..rng.below(3))
                .map(|_| odd_value(rng, old.as_ref()))
                .collect();
            parent.insert(last, Value::Array(v));
        }
    }
}

/// Repeats the `key = value` line number `k` (mod the count) of the text.
fn duplicate_line(text: &str, k: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let keyed: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].contains(" = ") && !lines[i].starts_with('['))
        .collect();
    if keyed.is_empty() {
        return text.to_string();
    }
    let at = keyed[k % keyed.len()];
    let mut out: Vec<&str> = lines.clone();
    out.insert(at + 1, lines[at]);
    out.join("\n") + "\n"
}

/// Whether an error names the key at fault.
fn names_a_key(e: &StudyError) -> bool {
    match e {
        StudyError::Parse { key, .. } => key.as_deref().is_some_and(|k| !k.is_empty()),
        StudyError::Invalid { key, .. } => !key.is_empty(),
        StudyError::TooManyJobs { .. } => e.to_string().contains("grid"),
        // Several mistakes: each names its key.
        StudyError::Several { errors, .. } => errors.len() > 1 && errors.iter().all(names_a_key),
        _ => false,
    }
}

#[test]
fn ten_thousand_mutated_studies_validate_without_panic_and_errors_name_a_key() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/studies");
    let mut bases: Vec<(String, Table)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p.display().to_string(), text.parse::<Table>().unwrap())
        })
        .collect();
    bases.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(bases.len() >= 5, "{bases:?}");
    // The shipped studies themselves are valid.
    for (name, t) in &bases {
        Study::from_toml(&toml::to_string(t).unwrap(), name).unwrap();
    }

    let t0 = Instant::now();
    // Another seed: SHELLFLUTTER_FUZZ_SEED=N.
    let seed = std::env::var("SHELLFLUTTER_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed_0010);
    let mut rng = Rng(seed);
    let (mut valid, mut invalid) = (0u32, 0u32);
    for i in 0..10_000 {
        let (name, base) = &bases[i % bases.len()];
        let mut doc = base.clone();
        let mut dups = Vec::new();
        for _ in 0..1 + rng.below(3) {
            mutate(&mut rng, &mut doc, &mut dups);
        }
        let mut text = toml::to_string(&doc).unwrap();
        for k in dups {
            text = duplicate_line(&text, k);
        }
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let study = Study::from_toml(&text, "fuzz.toml")?;
            let plan = Plan::new(&study, "fuzz.toml")?;
            if plan.total() > 0 {
                let first = plan.job(0);
                let last = plan.job(plan.total() - 1);
                assert!(first.index == 0 && last.index == plan.total() - 1);
            }
            let _ = plan_hash(&study);
            assert!(canonical_study(&study)["shell"]["h"].as_f64().unwrap() > 0.0);
            Ok::<(), StudyError>(())
        }));
        match outcome {
            Err(_) => panic!("variant {i} of {name} panicked:\n{text}"),
            Ok(Ok(())) => valid += 1,
            Ok(Err(e)) => {
                assert!(
                    names_a_key(&e),
                    "variant {i} of {name}: error names no key: {e}\n{text}"
                );
                invalid += 1;
            }
        }
    }
    let dt = t0.elapsed();
    eprintln!("{valid} valid, {invalid} refused in {dt:?}");
    assert!(
        valid > 100 && invalid > 5000,
        "{valid} valid, {invalid} refused"
    );
}
