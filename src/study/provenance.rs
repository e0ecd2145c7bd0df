//! Provenance of result files: the canonical study, its plan hash, and the
//! sidecar `<out>.meta.json` that says which plan, program and build wrote
//! an output.
//!
//! - [`canonical_study`]: every key of the study file with the value the
//!   validated [`Study`] holds (defaults filled in), under its TOML name,
//!   built by destructuring the typed study: a field added to [`Study`] (or
//!   to its sections) does not compile until it is given a line here, and
//!   so joins the plan hash. Sections the analysis does not use (`[flow]` of
//!   a modes study) are left out, as from the job ids.
//! - [`plan_hash`]: 64-bit FNV-1a of the canonical study without its
//!   `name`, as the sorted lines `key=value` of [`flat_keys`]: the physics
//!   and the grid, nothing about the output, threads or shard, so the shards
//!   of one plan share it. Records carry its first 8 hex digits as `plan`.
//! - [`Meta`]: the sidecar, written atomically (temp file, fsync, rename)
//!   before the first record, sealed by its own `check` (FNV-1a of every
//!   field but `study`, which `plan_hash` covers): `sealed_lines` cannot be
//!   turned off by hand. [`read_meta`] reads it without following a link;
//!   a meta that is not one (a torn or emptied file, a stray byte, `null`,
//!   a key twice) is an error naming the fault, never taken for a missing
//!   one. [`plan_changes`] names what differs between two plans
//!   (`shell.elements: 20 -> 24`).

use std::collections::BTreeMap;
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};

use crate::shell::{Ends, Shell};
use crate::study::error::StudyError;
use crate::study::spec::{
    Analysis, Axis, Flow, FlutterOptions, Grid, GridKey, MeshChoice, NonlinearOptions, Study,
};

/// The version of this program, as recorded in the meta.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit the program was built from (`-dirty` if its sources
/// differed), or `unknown`: see `build.rs`.
pub const BUILD_COMMIT: &str = env!("SHELLFLUTTER_BUILD_COMMIT");

/// Format tag of the meta file.
pub const META_FORMAT: &str = "shellflutter-meta-1";

/// A float as JSON, with −0 folded onto +0 (as in the job ids).
fn num(x: f64) -> Value {
    json!(x + 0.0)
}

fn axis(a: &Axis) -> Value {
    match a {
        Axis::List(v) => Value::Array(v.iter().map(|&x| num(x)).collect()),
        Axis::Linear {
            from,
            step,
            count,
            last,
        } => json!({ "from": num(*from), "to": num(*last), "step": num(*step), "count": count }),
    }
}

fn grid(g: &Grid) -> Value {
    // Destructured so that a new axis cannot be forgotten here.
    let Grid {
        n: _,
        pm: _,
        px: _,
        mach: _,
        p_inf: _,
        amplitude: _,
        imperfection: _,
    } = g;
    let mut m = Map::new();
    for key in GridKey::ALL {
        if let Some(a) = g.axis(key) {
            m.insert(key.name().to_string(), axis(a));
        }
    }
    Value::Object(m)
}

/// The study as a JSON object of sections, every key by its TOML name with
/// its value after defaults (see the module doc).
pub fn canonical_study(study: &Study) -> Value {
    let Study {
        name,
        analysis,
        shell,
        ends,
        end_names: _, // the same conditions as `ends`, as written
        elements,
        damping,
        flow,
        flutter,
        nonlinear,
        grid: g,
        imperfection,
        units,
    } = study;
    let Shell {
        e,
        nu,
        h,
        length,
        radius,
        rho,
    } = *shell;
    let Ends { start, end } = *ends;
    let mut doc = json!({
        "name": name,
        "analysis": analysis.as_str(),
        "shell": {
            "E": num(e), "nu": num(nu), "h": num(h), "L": num(length), "R": num(radius),
            "rho": num(rho), "ends": [start.name(), end.name()],
            "elements": match elements {
                MeshChoice::Elements(e) => json!(e),
                MeshChoice::Auto { .. } => json!("auto"),
            },
        },
        "grid": grid(g),
    });
    // A label, not physics: left out of the plan hash (PRESENTATION_KEYS),
    // and written only when named, so that existing metas stay as they are.
    if let Some(u) = units {
        doc["units"] = json!(u.name());
    }
    if let MeshChoice::Auto { tolerance } = elements {
        doc["shell"]["mesh_tolerance"] = num(*tolerance);
    }
    if *analysis != Analysis::Modes {
        doc["shell"]["damping_ratio"] = match damping.as_slice() {
            [] => num(0.0),
            [z] => num(*z),
            list => Value::Array(list.iter().map(|z| num(*z)).collect()),
        };
    }
    if *analysis != Analysis::Modes {
        if let Some(Flow {
            a_inf,
            gamma,
            piston_order,
            piston_model,
        }) = *flow
        {
            doc["flow"] = json!({
                "a_inf": num(a_inf), "gamma": num(gamma), "piston_order": piston_order,
                "piston_model": piston_model.as_str(),
            });
        }
        let FlutterOptions {
            flutter_modes,
            p_inf_max,
            check_modes,
            basis_tolerance,
        } = *flutter;
        doc["flutter"] = json!({ "flutter_modes": flutter_modes, "p_inf_max": num(p_inf_max) });
        if *analysis == Analysis::Flutter {
            doc["flutter"]["check_modes"] = json!(check_modes);
            doc["flutter"]["basis_tolerance"] = num(basis_tolerance);
        }
    }
    if *analysis == Analysis::Nonlinear {
        let NonlinearOptions {
            model,
            lco,
            axial_modes,
            steps_per_period,
            structure,
            axisymmetric_modes,
            double_modes,
            inplane_degree: _,
            start,
            continuation,
            hopf,
        } = *nonlinear;
        doc["nonlinear"] = json!({
            "model": model.as_str(), "lco": lco, "axial_modes": axial_modes,
            "steps_per_period": steps_per_period, "structure": structure.as_str(),
            "axisymmetric_modes": axisymmetric_modes.unwrap_or(axial_modes),
            "start": match start {
                crate::nonlinear::Start::LeadOnly => "lead-only",
                crate::nonlinear::Start::QuasiStatic => "quasi-static",
            },
        });
        // Only when set: the plan hashes of other studies stay.
        // Only when given: the provenance of existing studies stays.
        if let Some(d) = double_modes {
            doc["nonlinear"]["double_modes"] = json!(d);
        }
        // Always with a nonlinear structure: the degree was 16 in every
        // study before it was sized to the basis.
        if structure != crate::nonlinear::StructureModel::Linear {
            doc["nonlinear"]["inplane_degree"] = json!(nonlinear.inplane_degree());
        }
        // Only when set: the plan hashes of other studies stay.
        if hopf {
            doc["nonlinear"]["lco"] = json!("hopf");
        }
        if let Some(c) = continuation {
            doc["nonlinear"]["lco"] = json!("continuation");
            doc["nonlinear"]["continuation_orbits"] = json!(c.orbits);
            doc["nonlinear"]["continuation_step"] = json!(num(c.step));
            if c.quasi_static_axisymmetric {
                doc["nonlinear"]["continuation_axisymmetric"] = json!("quasi-static");
            }
            // Shooting, the solver before the harmonic balance, keeps the
            // plan hashes of the outputs it wrote.
            if !c.shooting {
                doc["nonlinear"]["periodic_solver"] = json!("harmonic-balance");
            }
            // Without companions the plan is the one before them.
            if c.companions {
                doc["nonlinear"]["companions"] = json!(true);
                doc["nonlinear"]["waves"] = json!(c.waves.names());
            }
        }
    }
    // Only with the section: the plan hashes of perfect shells stay.
    if let Some(imp) = imperfection {
        let shapes: Vec<Value> = imp
            .shapes
            .iter()
            .map(|s| {
                json!({
                    "k": s.n,
                    "trig": match s.trig {
                        crate::nonlinear::Trig::Cos => "cos",
                        crate::nonlinear::Trig::Sin => "sin",
                    },
                    "m": s.axial + 1,
                    "amplitude": num(s.amplitude),
                })
            })
            .collect();
        doc["imperfection"] = json!({ "shapes": shapes });
    }
    doc
}

/// A value as short TOML-like text: `24`, `"clamped"`, `[0.0, 0.5]`,
/// `{ from = 10.0, to = 35.0, step = 1.0, count = 26 }`.
pub fn render(v: &Value) -> String {
    match v {
        Value::Array(items) => {
            let parts: Vec<String> = items.iter().map(render).collect();
            format!("[{}]", parts.join(", "))
        }
        Value::Object(m) => {
            // Sorted whatever the map type: the text feeds the plan hash.
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            let parts: Vec<String> = keys
                .into_iter()
                .map(|k| format!("{k} = {}", render(&m[k])))
                .collect();
            format!("{{ {} }}", parts.join(", "))
        }
        other => other.to_string(),
    }
}

/// The dotted keys of a canonical study (`analysis`, `shell.elements`,
/// `grid.n`, …) and their values as [`render`] text, sorted.
pub fn flat_keys(doc: &Value) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    if let Value::Object(top) = doc {
        for (section, v) in top {
            match v {
                Value::Object(keys) => {
                    for (k, v) in keys {
                        out.insert(format!("{section}.{k}"), render(v));
                    }
                }
                other => {
                    out.insert(section.clone(), render(other));
                }
            }
        }
    }
    out
}

/// A plan hash: 64-bit FNV-1a, shown as 16 hex digits; records carry the
/// first 8 ([`PlanHash::short`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PlanHash(pub u64);

impl PlanHash {
    pub fn short(&self) -> String {
        format!("{:08x}", self.0 >> 32)
    }
}

impl fmt::Display for PlanHash {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}

/// The keys of a canonical study that change how results are shown, not
/// what they are: the plan hash leaves them out, a resume may change them.
pub const PRESENTATION_KEYS: [&str; 2] = ["name", "units"];

/// The lines `key=value` the plan hash covers: [`flat_keys`] of a
/// canonical study, [`PRESENTATION_KEYS`] left out, sorted.
pub fn plan_lines(doc: &Value) -> Vec<String> {
    flat_keys(doc)
        .into_iter()
        .filter(|(k, _)| !PRESENTATION_KEYS.contains(&k.as_str()))
        .map(|(k, v)| format!("{k}={v}"))
        .collect()
}

/// FNV-1a of `shellflutter-plan-1\n` and the lines, each with `\n`.
fn hash_plan_lines(lines: &[String]) -> PlanHash {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut feed = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    feed(b"shellflutter-plan-1\n");
    for line in lines {
        feed(line.as_bytes());
        feed(b"\n");
    }
    PlanHash(h)
}

/// The plan hash of a canonical study: FNV-1a of `shellflutter-plan-1\n`
/// and the lines `key=value\n` of [`plan_lines`].
pub fn plan_hash_of(doc: &Value) -> PlanHash {
    hash_plan_lines(&plan_lines(doc))
}

/// The plan hash of a study.
pub fn plan_hash(study: &Study) -> PlanHash {
    plan_hash_of(&canonical_study(study))
}

/// What differs between two canonical studies, one `key: old -> new` per
/// key (`(absent)` for a key only one has); [`PRESENTATION_KEYS`] are not
/// compared.
pub fn plan_changes(old: &Value, new: &Value) -> Vec<String> {
    let (a, b) = (flat_keys(old), flat_keys(new));
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    let absent = "(absent)".to_string();
    keys.into_iter()
        .filter(|k| !PRESENTATION_KEYS.contains(&k.as_str()))
        .filter_map(|k| {
            let (x, y) = (a.get(k).unwrap_or(&absent), b.get(k).unwrap_or(&absent));
            (x != y).then(|| format!("{k}: {x} -> {y}"))
        })
        .collect()
}

/// One run that wrote into an output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    pub started: String,
    pub version: String,
    pub commit: String,
    pub study_file: String,
    /// `K/N`.
    pub shard: String,
}

/// `<out>.meta.json`. `version`, `commit` and `started` are those of the
/// run that wrote the first record; `runs` lists every run, resumes too.
/// [`read_meta`] refuses a meta whose study was edited ([`Meta::verify`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    pub format: String,
    /// Short plan hash, as in the records.
    pub plan: String,
    pub plan_hash: String,
    pub study: Value,
    pub version: String,
    pub commit: String,
    pub started: String,
    pub runs: Vec<RunInfo>,
    /// The lines the plan hash covers ([`plan_lines`]), as written: an edit
    /// of `study` is found, and named, by comparing the two (absent in
    /// metas of older versions, which are checked by their hash alone).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plan_lines: Vec<String>,
    /// Every record line carries its seal (`crate::study::line`); false in
    /// outputs of older versions, whose lines have none.
    #[serde(default)]
    pub sealed_lines: bool,
    /// The meta's own seal ([`Meta::seal`]); absent in metas of older
    /// versions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub check: Option<String>,
}

impl Meta {
    /// The meta of a new output.
    pub fn new(study: &Study, run: RunInfo) -> Meta {
        let doc = canonical_study(study);
        let lines = plan_lines(&doc);
        let hash = hash_plan_lines(&lines);
        Meta {
            format: META_FORMAT.to_string(),
            plan: hash.short(),
            plan_hash: hash.to_string(),
            study: doc,
            version: run.version.clone(),
            commit: run.commit.clone(),
            started: run.started.clone(),
            runs: vec![run],
            plan_lines: lines,
            sealed_lines: true,
            check: None,
        }
        .sealed()
    }

    /// FNV-1a of every field but `study` and `check`, each as a line
    /// `name=value` (strings as written, so the check survives any reader):
    /// `study` is covered by `plan_hash` ([`Meta::verify`]).
    pub fn seal(&self) -> String {
        let Meta {
            format,
            plan,
            plan_hash,
            study: _,
            version,
            commit,
            started,
            runs,
            plan_lines,
            sealed_lines,
            check: _,
        } = self;
        let mut text = format!(
            "shellflutter-meta-check-1\nformat={format}\nplan={plan}\nplan_hash={plan_hash}\n\
             version={version}\ncommit={commit}\nstarted={started}\nsealed_lines={sealed_lines}\n"
        );
        for RunInfo {
            started,
            version,
            commit,
            study_file,
            shard,
        } in runs
        {
            text.push_str(&format!(
                "run={started}\t{version}\t{commit}\t{study_file:?}\t{shard}\n"
            ));
        }
        for l in plan_lines {
            text.push_str(&format!("plan_line={l}\n"));
        }
        let h = crate::study::line::fnv1a_64(text.as_bytes());
        format!("{h:016x}")
    }

    /// The meta with its `check` set.
    pub fn sealed(mut self) -> Meta {
        self.check = Some(self.seal());
        self
    }

    /// That the meta still describes the plan it was written with: its
    /// study hashes to its `plan_hash` (and `plan` is its head). A failure
    /// names the keys of `study` that differ from the lines the hash was
    /// computed over, where the meta has them.
    pub fn verify(&self, path: &Path) -> Result<(), StudyError> {
        if let Some(check) = &self.check
            && *check != self.seal()
        {
            return Err(StudyError::MetaEdited {
                meta: path.to_path_buf(),
                fields: vec![format!(
                    "its check {check:?} does not match its fields (sealed_lines = {}, plan {}, \
                     {} runs)",
                    self.sealed_lines,
                    self.plan,
                    self.runs.len()
                )],
            });
        }
        let now = plan_lines(&self.study);
        let hash = hash_plan_lines(&now).to_string();
        if hash == self.plan_hash && self.plan_hash.starts_with(&self.plan) && self.plan.len() == 8
        {
            return Ok(());
        }
        let mut fields = Vec::new();
        if self.plan.len() != 8 || !self.plan_hash.starts_with(&self.plan) {
            fields.push(format!(
                "plan {:?} is not the head of plan_hash {:?}",
                self.plan, self.plan_hash
            ));
        }
        if hash != self.plan_hash {
            let written_hash = hash_plan_lines(&self.plan_lines).to_string();
            if !self.plan_lines.is_empty() && written_hash == self.plan_hash {
                let split = |l: &String| {
                    let (k, v) = l.split_once('=').unwrap_or((l.as_str(), ""));
                    (k.to_string(), v.to_string())
                };
                let was: BTreeMap<String, String> = self.plan_lines.iter().map(split).collect();
                let is: BTreeMap<String, String> = now.iter().map(split).collect();
                let absent = "(absent)".to_string();
                let keys: std::collections::BTreeSet<&String> =
                    was.keys().chain(is.keys()).collect();
                for k in keys {
                    let (a, b) = (was.get(k).unwrap_or(&absent), is.get(k).unwrap_or(&absent));
                    if a != b {
                        fields.push(format!("study.{k} = {b}, written as {a}"));
                    }
                }
            } else {
                fields.push(format!(
                    "its study hashes to plan {hash}, not to its plan_hash {}",
                    self.plan_hash
                ));
            }
        }
        Err(StudyError::MetaEdited {
            meta: path.to_path_buf(),
            fields,
        })
    }

    /// One line about the plan's shell and mesh, for the headers of tables.
    pub fn shell_summary(&self) -> String {
        describe_shell(&self.study)
    }
}

/// `E = 1.6e7, nu = 0.35, h = 0.004, L = 15.4, R = 8, rho = 0.000833,
/// ends simply-supported / simply-supported, 80 elements` from a canonical
/// study (keys it lacks are left out).
pub fn describe_shell(doc: &Value) -> String {
    let s = &doc["shell"];
    let units = crate::study::spec::Units::of_study(doc);
    let unit = |k: &str| -> &'static str {
        match (units, k) {
            (Some(u), "E") => u.pressure(),
            (Some(u), "h" | "L" | "R") => u.length(),
            (Some(u), "rho") => u.density(),
            _ => "",
        }
    };
    let mut parts: Vec<String> = ["E", "nu", "h", "L", "R", "rho"]
        .iter()
        .filter(|k| !s[**k].is_null())
        .map(|k| {
            let value = s[*k].as_f64().map_or_else(|| render(&s[*k]), short_number);
            match unit(k) {
                "" => format!("{k} = {value}"),
                u => format!("{k} = {value} {u}"),
            }
        })
        .collect();
    if let Some([a, b]) = s["ends"].as_array().map(Vec::as_slice) {
        parts.push(format!(
            "ends {} / {}",
            a.as_str().unwrap_or("?"),
            b.as_str().unwrap_or("?")
        ));
    }
    if !s["elements"].is_null() {
        parts.push(format!("elements = {}", render(&s["elements"])));
    }
    // Whatever else the shell section holds (keys added later).
    if let Some(m) = s.as_object() {
        for (k, v) in m {
            if !["E", "nu", "h", "L", "R", "rho", "ends", "elements"].contains(&k.as_str()) {
                parts.push(format!("{k} = {}", render(v)));
            }
        }
    }
    parts.join(", ")
}

/// A number as a person writes it: `1.6e7`, not `16000000.0`; `8`, not
/// `8.0`; `0.000833` (a label only: the plan hash renders numbers its own way).
pub fn short_number(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e5).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// This run, now.
pub fn this_run(study_file: &str, shard: crate::study::plan::Shard) -> RunInfo {
    RunInfo {
        started: utc_now(),
        version: VERSION.to_string(),
        commit: BUILD_COMMIT.to_string(),
        study_file: study_file.to_string(),
        shard: shard.to_string(),
    }
}

/// `<out>.meta.json`.
pub fn meta_path(out: &Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".meta.json");
    PathBuf::from(s)
}

/// What is beside an output.
#[derive(Debug, Clone, PartialEq)]
pub enum MetaFile {
    /// No file of that name: an output of a version before metas, or none.
    Missing,
    Found(Box<Meta>),
}

/// Reads `<out>.meta.json`. Missing is [`MetaFile::Missing`]; a link or
/// anything but a regular file is [`StudyError::SideFile`]; a file that is
/// not a meta is [`StudyError::MetaCorrupt`] naming the parse fault; a meta
/// whose study or fields were edited is [`StudyError::MetaEdited`].
pub fn read_meta(out: &Path) -> Result<MetaFile, StudyError> {
    let path = meta_path(out);
    let mut file = match crate::study::side_file::open_side_file(&path, false) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(MetaFile::Missing),
        Err(e) => return Err(crate::study::side_file::side_file_error(&path, e)),
    };
    let mut text = Vec::new();
    std::io::Read::read_to_end(&mut file, &mut text)
        .map_err(|e| StudyError::io(format!("reading {}", path.display()), e))?;
    let meta = serde_json::from_slice::<Meta>(&text).map_err(|e| StudyError::MetaCorrupt {
        meta: path.clone(),
        fault: if text.is_empty() {
            "the file is empty".to_string()
        } else {
            e.to_string()
        },
    })?;
    meta.verify(&path)?;
    Ok(MetaFile::Found(Box::new(meta)))
}

/// Writes the meta atomically: a temp file beside it, fsync, rename, and
/// an fsync of the directory, so that a crash leaves the old meta or the
/// new one, never half of one.
pub fn write_meta(out: &Path, meta: &Meta) -> Result<(), StudyError> {
    let path = meta_path(out);
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp-{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    let io = |what: &str, e| StudyError::io(format!("{what} {}", tmp.display()), e);
    let meta = meta.clone().sealed();
    let mut text = serde_json::to_vec_pretty(&meta).expect("a meta always serializes");
    text.push(b'\n');
    // A name left by a killed run (or planted: a link) is removed, not
    // followed; the temp file is created new.
    let _ = std::fs::remove_file(&tmp);
    let written = crate::study::side_file::create_side_file(&tmp)
        .map_err(|e| io("creating", e))
        .and_then(|mut f| {
            f.write_all(&text).map_err(|e| io("writing", e))?;
            f.sync_all().map_err(|e| io("syncing", e))
        });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, &path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        StudyError::io(
            format!("renaming {} to {}", tmp.display(), path.display()),
            e,
        )
    })?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        // Makes the rename durable; not every file system can sync a directory.
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// The current UTC time as RFC 3339 (`2026-12-15T01:54:05Z`).
pub fn utc_now() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc_rfc3339(secs)
}

/// Seconds since the epoch as RFC 3339 UTC (days to civil date: Howard
/// Hinnant's `civil_from_days`).
pub fn utc_rfc3339(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study(text: &str) -> Study {
        Study::from_toml(text, "t").unwrap()
    }

    const FLUTTER: &str = r#"
name = "t"
analysis = "flutter"
[shell]
E = 16.0e6
nu = 0.35
h = 0.004
L = 15.4
R = 8.0
rho = 0.000833
ends = ["simply-supported", "clamped"]
elements = 20
[flow]
a_inf = 8400.0
[grid]
n = { from = 15, to = 30, step = 1 }
pm = [0.0, 0.5]
mach = 3
"#;

    #[test]
    fn canonical_study_fills_defaults_and_names_every_key() {
        let doc = canonical_study(&study(FLUTTER));
        let keys = flat_keys(&doc);
        assert_eq!(keys["shell.elements"], "20");
        assert_eq!(keys["shell.ends"], r#"["simply-supported", "clamped"]"#);
        assert_eq!(keys["flow.gamma"], "1.4");
        assert_eq!(keys["flow.piston_order"], "3");
        assert_eq!(keys["flow.piston_model"], r#""classical""#);
        assert_eq!(keys["flutter.flutter_modes"], "10");
        assert_eq!(keys["grid.px"], "[0.0]");
        assert_eq!(
            keys["grid.n"],
            "{ count = 16, from = 15.0, step = 1.0, to = 30.0 }"
        );
        assert!(!keys.contains_key("nonlinear.model"), "unused section");
    }

    #[test]
    fn plan_hash_ignores_the_name_and_sees_the_physics_and_grid() {
        let base = plan_hash(&study(FLUTTER));
        let renamed = plan_hash(&study(&FLUTTER.replace("name = \"t\"", "name = \"u\"")));
        assert_eq!(base, renamed);
        // Defaults written out are the same plan.
        let explicit = FLUTTER.replace("a_inf = 8400.0", "a_inf = 8400.0\ngamma = 1.4");
        assert_eq!(base, plan_hash(&study(&explicit)));
        for (from, to) in [
            ("elements = 20", "elements = 24"),
            ("h = 0.004", "h = 0.0041"),
            ("\"clamped\"", "\"free\""),
            ("mach = 3", "mach = 3.5"),
            ("pm = [0.0, 0.5]", "pm = [0.0, 0.6]"),
        ] {
            let other = plan_hash(&study(&FLUTTER.replace(from, to)));
            assert_ne!(base, other, "{to}");
        }
        assert_eq!(base.to_string().len(), 16);
        assert_eq!(base.short(), base.to_string()[..8]);
    }

    #[test]
    fn plan_changes_name_the_keys() {
        let a = canonical_study(&study(FLUTTER));
        let b = canonical_study(&study(
            &FLUTTER
                .replace("elements = 20", "elements = 24")
                .replace("name = \"t\"", "name = \"u\""),
        ));
        assert_eq!(plan_changes(&a, &b), vec!["shell.elements: 20 -> 24"]);
        let modes = canonical_study(&study(
            &FLUTTER
                .replace("\"flutter\"", "\"modes\"")
                .replace("mach = 3", ""),
        ));
        let changes = plan_changes(&a, &modes);
        assert!(
            changes.contains(&r#"analysis: "flutter" -> "modes""#.to_string()),
            "{changes:?}"
        );
        assert!(
            changes.contains(&"flow.a_inf: 8400.0 -> (absent)".to_string()),
            "{changes:?}"
        );
    }

    #[test]
    fn rfc3339_dates() {
        assert_eq!(utc_rfc3339(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_rfc3339(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc_rfc3339(1_781_488_445), "2026-06-15T01:54:05Z");
    }

    #[test]
    fn meta_round_trips_and_is_written_atomically() {
        let dir = std::env::temp_dir().join(format!("shellflutter-meta-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("o.jsonl");
        let s = study(FLUTTER);
        let meta = Meta::new(&s, this_run("t.toml", crate::study::plan::Shard::ALL));
        write_meta(&out, &meta).unwrap();
        assert_eq!(
            read_meta(&out).unwrap(),
            MetaFile::Found(Box::new(meta.clone()))
        );
        assert_eq!(meta.plan, plan_hash(&s).short());
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n.to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
        for (bad, fault) in [
            ("{not json", "key must be a string"),
            ("", "the file is empty"),
            ("null", "invalid type: null"),
        ] {
            std::fs::write(meta_path(&out), bad).unwrap();
            match read_meta(&out) {
                Err(StudyError::MetaCorrupt { fault: f, .. }) => assert!(f.contains(fault), "{f}"),
                other => panic!("{bad:?}: {other:?}"),
            }
        }
        assert!(
            meta.shell_summary().contains("elements = 20"),
            "{}",
            meta.shell_summary()
        );
    }
}
