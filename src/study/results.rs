//! Reading result files back (for `table` and `plot`): every JSON line of
//! one or more files (the shards of a study), one record per job id.

use std::collections::{BTreeMap, HashSet};
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::study::collector::any_sealed_line;
use crate::study::error::StudyError;
use crate::study::line::{JobFields, LineFault, check_seal};
use crate::study::plan::position_on;
use crate::study::provenance::{Meta, MetaFile, read_meta};
use crate::study::spec::{Analysis, Axis, GridKey};

/// One line as read; fields an analysis does not write are `None`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct ResultLine {
    pub id: String,
    /// Short plan hash; `None` in files written before provenance.
    #[serde(default)]
    pub plan: Option<String>,
    pub analysis: Analysis,
    pub n: usize,
    pub pm: f64,
    pub px: f64,
    #[serde(default)]
    pub mach: Option<f64>,
    pub status: String,
    #[serde(default)]
    pub error: Option<String>,
    #[serde(default)]
    pub freqs_hz: Option<Vec<f64>>,
    #[serde(default)]
    pub p_inf_crit: Option<f64>,
    /// Flutter: relative change of p_inf_crit in the check basis, and whether
    /// mesh and basis are converged (absent in files of older versions).
    #[serde(default)]
    pub basis_change: Option<f64>,
    #[serde(default)]
    pub converged: Option<bool>,
    /// The convergence tests that failed, when `converged` is false.
    #[serde(default)]
    pub unconverged: Option<Vec<String>>,
    #[serde(default)]
    pub elements_used: Option<usize>,
    #[serde(default)]
    pub mesh_error: Option<f64>,
    #[serde(default)]
    pub flutter_freq_hz: Option<f64>,
    #[serde(default)]
    pub note: Option<String>,
    #[serde(default)]
    pub p_inf: Option<f64>,
    #[serde(default)]
    pub amplitude: Option<f64>,
    #[serde(default)]
    pub omega_linear_hz: Option<f64>,
    #[serde(default)]
    pub omega_ratio: Option<f64>,
    /// Frequency points: spread of omega_ratio over the measurement window,
    /// and whether it is within the tolerance (absent in older files).
    #[serde(default)]
    pub omega_spread: Option<f64>,
    #[serde(default)]
    pub single_frequency: Option<bool>,
    #[serde(default)]
    pub model: Option<String>,
    /// Limit-cycle records (`[nonlinear] lco = true`).
    #[serde(default)]
    pub lco_status: Option<String>,
    #[serde(default)]
    pub lco_amplitude: Option<f64>,
    #[serde(default)]
    pub lco_freq_hz: Option<f64>,
    #[serde(default)]
    pub beyond_linear_structure: Option<bool>,
    /// Continued branches (`[nonlinear] lco = "continuation"`): the orbits,
    /// the folds, the Hopf point's frequency and type.
    #[serde(default)]
    pub branch: Option<Vec<OrbitLine>>,
    #[serde(default)]
    pub fold: Option<Vec<FoldLine>>,
    #[serde(default)]
    pub hopf_freq_hz: Option<f64>,
    #[serde(default)]
    pub hopf_type: Option<String>,
    /// Continued branches with companions: each wave's branch and the
    /// lowest stable limit cycle (null: none, the `note` says why).
    #[serde(default)]
    pub branches: Option<Vec<WaveBranchLine>>,
    #[serde(default)]
    pub lowest_stable_lco: Option<StableLine>,
    /// `"continuation"`, `"hopf"` (branches and Hopf jobs).
    #[serde(default)]
    pub lco: Option<serde_json::Value>,
    /// Hopf jobs (`lco = "hopf"`): the perfect shell's Hopf point, and with
    /// `[imperfection]` the job's A₀/h and the imperfect shell's first two.
    #[serde(default)]
    pub hopf_p_inf: Option<f64>,
    #[serde(default)]
    pub imperfection: Option<f64>,
    #[serde(default)]
    pub imperfect_hopf_p_inf: Option<Vec<f64>>,
    #[serde(default)]
    pub imperfect_hopf_freq_hz: Option<Vec<f64>>,
    #[serde(default)]
    pub imperfect_static_amplitude: Option<f64>,
}

impl ResultLine {
    /// A record of `lco = "hopf"`.
    pub fn is_hopf(&self) -> bool {
        self.lco.as_ref().and_then(|v| v.as_str()) == Some("hopf")
    }
}

/// One wave's branch of a record with companions as read (its orbits are
/// the bifurcation diagram's; here what the boundary needs).
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct WaveBranchLine {
    pub wave: String,
    #[serde(default)]
    pub hopf_type: Option<String>,
    #[serde(default)]
    pub error: Option<String>,
    /// Why the branch ended (`stable-stretch-passed`, `p-floor`,
    /// `amplitude-cap`, `orbit-budget`, `corrector-failed`; absent in files
    /// of older versions, whose branches ran to their orbit count or
    /// stopped short with a `note`).
    #[serde(default)]
    pub end: Option<String>,
    #[serde(default)]
    pub note: Option<String>,
    #[serde(default)]
    pub branch: Option<Vec<OrbitLine>>,
    #[serde(default)]
    pub fold: Option<Vec<FoldLine>>,
}

/// The lowest stable limit cycle of a record (`lowest_stable_lco`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct StableLine {
    pub p_inf: f64,
    pub p_over_pc: f64,
    pub wave: String,
    pub amplitude: f64,
    pub lco_freq_hz: f64,
    /// The basis check: relative change of p∞ in the enlarged bases, and
    /// whether it is within the tolerance (absent when not checked).
    #[serde(default)]
    pub basis_change: Option<f64>,
    #[serde(default)]
    pub converged: Option<bool>,
    #[serde(default)]
    pub unconverged: Option<Vec<String>>,
}

/// One orbit of a continued branch as read.
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct OrbitLine {
    pub p_inf: f64,
    pub amplitude: f64,
    pub lco_freq_hz: f64,
    pub stable: bool,
    pub floquet_max: f64,
}

/// A fold of a continued branch as read.
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct FoldLine {
    pub orbit: usize,
    pub p_inf: f64,
    pub amplitude: f64,
}

impl ResultLine {
    pub fn is_ok(&self) -> bool {
        self.status == "ok"
    }
}

/// What a line is read as: a record's fields ([`ResultLine`]), or its text
/// ([`RecordText`]).
pub trait RecordLine: Sized {
    /// The record of one line's text (the parse error, if it is none).
    fn parse(body: &[u8]) -> Result<Self, String>;
    /// Short plan hash (`None` in files written before provenance) and job id.
    fn key(&self) -> (Option<String>, String);
}

impl RecordLine for ResultLine {
    fn parse(body: &[u8]) -> Result<Self, String> {
        serde_json::from_slice(body).map_err(|e| e.to_string())
    }

    fn key(&self) -> (Option<String>, String) {
        (self.plan.clone(), self.id.clone())
    }
}

/// A record kept as the text of its line (every field, in the order
/// written), for readers that parse it themselves (the Python module).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct RecordText {
    pub id: String,
    #[serde(default)]
    pub plan: Option<String>,
    #[serde(skip)]
    pub text: String,
}

impl RecordLine for RecordText {
    fn parse(body: &[u8]) -> Result<Self, String> {
        let mut r: RecordText = serde_json::from_slice(body).map_err(|e| e.to_string())?;
        r.text = String::from_utf8_lossy(body).into_owned();
        Ok(r)
    }

    fn key(&self) -> (Option<String>, String) {
        (self.plan.clone(), self.id.clone())
    }
}

/// The records of several files.
#[derive(Debug, Clone)]
pub struct Results<L = ResultLine> {
    pub lines: Vec<L>,
    /// Lines that are not records (a truncated last line of a killed run,
    /// a line changed since written): file, line number, why.
    pub faults: Vec<(PathBuf, u64, LineFault)>,
    /// Lines whose (plan, id) was already read (the first one is kept).
    pub duplicates: u64,
    pub files: Vec<PathBuf>,
    /// The metas found beside the files, by short plan hash.
    pub metas: BTreeMap<String, Meta>,
    /// What each file holds: its plan's shards (from its meta's runs) and
    /// how many records of each plan it gave.
    pub sources: Vec<Source>,
}

/// One file read: the shards its meta says were run into it, and the
/// records it gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    pub file: PathBuf,
    /// The meta's plan (None without a meta).
    pub plan: Option<String>,
    /// `K/N` of every run into the file.
    pub shards: Vec<String>,
    pub records: u64,
}

/// How much of a plan the records cover.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// Jobs in the whole plan (from its meta; None without one).
    pub planned: Option<u64>,
    /// Distinct jobs present.
    pub present: u64,
    /// Shards of the plan no file holds (`2/3`), when the files are shards.
    pub missing_shards: Vec<String>,
}

/// What a plan's coverage says when its size is not known: records without
/// a meta beside them (shards copied back without theirs, a file cut with
/// `head`, records of a version before metas).
pub const COMPLETENESS_UNKNOWN: &str = "completeness unknown (no meta)";

impl Coverage {
    /// Complete only when the plan's size is known (from its meta) and every
    /// job is present.
    pub fn is_complete(&self) -> bool {
        self.planned.is_some_and(|p| self.present >= p)
    }

    /// `incomplete: 12 of 52 jobs (shard 2/3 missing)`, or
    /// [`COMPLETENESS_UNKNOWN`] without a meta; None when complete.
    pub fn incomplete(&self) -> Option<String> {
        let Some(planned) = self.planned else {
            return Some(format!(
                "{COMPLETENESS_UNKNOWN}: {} jobs present",
                self.present
            ));
        };
        if self.present >= planned {
            return None;
        }
        let mut s = format!("incomplete: {} of {planned} jobs", self.present);
        match self.missing_shards.as_slice() {
            [] => s.push_str(" (an interrupted run? rerun it to resume)"),
            [one] => s.push_str(&format!(" (shard {one} missing)")),
            many => s.push_str(&format!(" (shards {} missing)", many.join(", "))),
        }
        Some(s)
    }
}

/// Jobs in the plan of a canonical study: the product of its grid axes'
/// lengths (a list's length, a range's `count`).
fn planned_jobs(study: &serde_json::Value) -> Option<u64> {
    let grid = study.get("grid")?.as_object()?;
    grid.values().try_fold(1u64, |acc, axis| {
        let len = match axis {
            serde_json::Value::Array(v) => v.len() as u64,
            serde_json::Value::Object(m) => m.get("count")?.as_u64()?,
            _ => return None,
        };
        acc.checked_mul(len)
    })
}

impl<L> Default for Results<L> {
    fn default() -> Self {
        Self {
            lines: Vec::new(),
            faults: Vec::new(),
            duplicates: 0,
            files: Vec::new(),
            metas: BTreeMap::new(),
            sources: Vec::new(),
        }
    }
}

impl Results {
    pub fn of(&self, analysis: Analysis) -> impl Iterator<Item = &ResultLine> {
        self.lines.iter().filter(move |l| l.analysis == analysis)
    }

    pub fn has(&self, analysis: Analysis) -> bool {
        self.of(analysis).next().is_some()
    }

    /// The plans of the records, in the order they first appear (`None`:
    /// records written before provenance, without `plan`).
    pub fn plans(&self) -> Vec<Option<String>> {
        let mut plans: Vec<Option<String>> = Vec::new();
        for l in &self.lines {
            if !plans.contains(&l.plan) {
                plans.push(l.plan.clone());
            }
        }
        plans
    }

    /// The records of one plan.
    pub fn of_plan(&self, plan: &Option<String>) -> Results {
        Results {
            lines: self
                .lines
                .iter()
                .filter(|l| l.plan == *plan)
                .cloned()
                .collect(),
            faults: Vec::new(),
            duplicates: 0,
            files: self.files.clone(),
            metas: self.metas.clone(),
            sources: self.sources.clone(),
        }
    }

    /// How much of `plan` the records cover, from its meta (plan size, and
    /// the shards each file holds).
    pub fn coverage(&self, plan: &Option<String>) -> Coverage {
        let present = self.lines.iter().filter(|l| l.plan == *plan).count() as u64;
        let planned = plan
            .as_ref()
            .and_then(|p| self.metas.get(p))
            .and_then(|m| planned_jobs(&m.study));
        let shards: Vec<(u64, u64)> = self
            .sources
            .iter()
            .filter(|s| s.plan == *plan)
            .flat_map(|s| s.shards.iter())
            .filter_map(|s| {
                let (k, n) = s.split_once('/')?;
                Some((k.parse().ok()?, n.parse().ok()?))
            })
            .collect();
        let mut missing_shards = Vec::new();
        // Only when every file is a shard of one split, and no whole run.
        if let Some(&(_, n)) = shards.first()
            && n > 1
            && shards.iter().all(|&(_, m)| m == n)
        {
            for k in 1..=n {
                if !shards.iter().any(|&(j, _)| j == k) {
                    missing_shards.push(format!("{k}/{n}"));
                }
            }
        }
        Coverage {
            planned,
            present,
            missing_shards,
        }
    }

    /// The coverage line of every incomplete plan.
    pub fn incomplete_plans(&self) -> Vec<String> {
        self.plans()
            .iter()
            .filter_map(|p| {
                self.coverage(p).incomplete().map(|c| match p {
                    Some(p) => format!("plan {p}: {c}"),
                    None => c,
                })
            })
            .collect()
    }

    /// One line naming a plan and its shell, from its meta.
    /// The units a plan's study names (`units`, from its meta), if any.
    pub fn units(&self, plan: &Option<String>) -> Option<crate::study::spec::Units> {
        let meta = self.metas.get(plan.as_deref()?)?;
        crate::study::spec::Units::of_study(&meta.study)
    }

    pub fn describe_plan(&self, plan: &Option<String>) -> String {
        match plan {
            None => "records without a plan (written before shellflutter recorded provenance): \
                     their shell is not known"
                .to_string(),
            Some(p) => match self.metas.get(p) {
                Some(m) => {
                    let name = m.study["name"].as_str().unwrap_or("?");
                    let analysis = m.study["analysis"].as_str().unwrap_or("?");
                    format!("plan {p} ({name}, {analysis}): {}", m.shell_summary())
                }
                None => {
                    format!("plan {p}: no meta file beside the results, the shell is not known")
                }
            },
        }
    }
}

/// Reads the records of result files. A line counts when it is one whole
/// record whose seal holds (in files whose meta says their lines are
/// sealed); records are keyed by (plan, id), so one job in two plans is a
/// row of each. An edited meta is an error ([`crate::study::provenance::Meta::verify`]).
pub fn read_results(paths: &[impl AsRef<Path>]) -> Result<Results, StudyError> {
    read_results_as(paths)
}

/// [`read_results`] with each record read as `L`.
pub fn read_results_as<L: RecordLine>(
    paths: &[impl AsRef<Path>],
) -> Result<Results<L>, StudyError> {
    let mut results = Results::default();
    let mut seen: HashSet<(Option<String>, String)> = HashSet::new();
    // Per line read: its plan's rank, its plan index (when known), its place.
    let mut order: Vec<(usize, Option<u128>, usize)> = Vec::new();
    let mut plans_seen: Vec<Option<String>> = Vec::new();
    for path in paths {
        let path = path.as_ref();
        let meta = match read_meta(path)? {
            MetaFile::Found(m) => Some(*m),
            // A missing meta costs the table its header and its coverage; a
            // corrupt one is an error (read_meta).
            MetaFile::Missing => None,
        };
        // A file written sealed is read as sealed: a meta without a check of
        // its own (older versions), or none, cannot say otherwise.
        let sealed = match &meta {
            Some(m) if m.check.is_some() => m.sealed_lines,
            Some(m) => m.sealed_lines || any_sealed_line(path)?,
            None => any_sealed_line(path)?,
        };
        // The records of the meta's plan must be points of its grid.
        let grid = meta.as_ref().and_then(|m| {
            Some((
                m.plan.clone(),
                m.study["analysis"].as_str()?.to_string(),
                grid_axes(&m.study)?,
            ))
        });
        let file = File::open(path)
            .map_err(|e| StudyError::io(format!("opening {}", path.display()), e))?;
        let reader = BufReader::with_capacity(1 << 20, file);
        let mut records = 0;
        let rank = plan_rank(&mut plans_seen, meta.as_ref().map(|m| m.plan.as_str()));
        for (number, line) in reader.split(b'\n').enumerate() {
            let line =
                line.map_err(|e| StudyError::io(format!("reading {}", path.display()), e))?;
            let body = line.trim_ascii();
            if body.is_empty() {
                continue;
            }
            // One parse: the record itself, then its seal.
            let read = L::parse(body)
                .map_err(LineFault::NotARecord)
                .and_then(|r| check_seal(body, sealed).map(|()| r))
                .and_then(|r| match &grid {
                    Some((plan, analysis, axes)) if r.key().0.as_deref() == Some(plan) => {
                        in_grid(body, analysis, axes).map(|index| (r, Some(index)))
                    }
                    _ => Ok((r, None)),
                });
            match read {
                Ok((r, index)) => {
                    if seen.insert(r.key()) {
                        let rank = match index {
                            Some(_) => rank,
                            None => plan_rank(&mut plans_seen, r.key().0.as_deref()),
                        };
                        order.push((rank, index, order.len()));
                        results.lines.push(r);
                        records += 1;
                    } else {
                        results.duplicates += 1;
                    }
                }
                Err(fault) => results
                    .faults
                    .push((path.to_path_buf(), number as u64 + 1, fault)),
            }
        }
        results.sources.push(Source {
            file: path.to_path_buf(),
            plan: meta.as_ref().map(|m| m.plan.clone()),
            shards: meta
                .as_ref()
                .map(|m| m.runs.iter().map(|r| r.shard.clone()).collect())
                .unwrap_or_default(),
            records,
        });
        if let Some(m) = meta {
            results.metas.insert(m.plan.clone(), m);
        }
        results.files.push(path.to_path_buf());
    }
    // Plan order, not the order the jobs finished in: by plan (in the order
    // the files name them), then by plan index where the meta gives the
    // grid; records it cannot place keep their file order, after the others
    // of their plan.
    let mut keyed: Vec<_> = order.into_iter().zip(results.lines).collect();
    keyed.sort_by_key(|((rank, index, read), _)| (*rank, index.is_none(), *index, *read));
    results.lines = keyed.into_iter().map(|(_, l)| l).collect();
    Ok(results)
}

/// The position of `plan` among the plans met so far (added if new).
fn plan_rank(seen: &mut Vec<Option<String>>, plan: Option<&str>) -> usize {
    let plan = plan.map(str::to_string);
    match seen.iter().position(|p| *p == plan) {
        Some(i) => i,
        None => {
            seen.push(plan);
            seen.len() - 1
        }
    }
}

/// The grid axes of a canonical study (`grid` of a meta), in plan order: a
/// list, or a range `{ from, to, step, count }` whose values are those
/// [`Axis::get`] gives. `None` if it is not of that form.
fn grid_axes(study: &serde_json::Value) -> Option<Vec<(GridKey, Axis)>> {
    let grid = study.get("grid")?.as_object()?;
    let mut axes = Vec::new();
    for key in GridKey::ALL {
        let Some(axis) = grid.get(key.name()) else {
            continue;
        };
        let axis = match axis {
            serde_json::Value::Array(v) => {
                Axis::List(v.iter().map(|x| x.as_f64()).collect::<Option<_>>()?)
            }
            serde_json::Value::Object(m) => Axis::Linear {
                from: m.get("from")?.as_f64()?,
                step: m.get("step")?.as_f64()?,
                count: m.get("count")?.as_u64()?,
                last: m.get("to")?.as_f64()?,
            },
            _ => return None,
        };
        axes.push((key, axis));
    }
    Some(axes)
}

/// That a record's analysis is its plan's and its parameters a point of the
/// plan's grid (as `run` checks them on resume); its plan index (as
/// [`crate::study::plan::Plan::index_of`] computes it) if so.
fn in_grid(body: &[u8], analysis: &str, axes: &[(GridKey, Axis)]) -> Result<u128, LineFault> {
    let f = JobFields::parse(body, false)?;
    if f.analysis.as_str() != analysis {
        return Err(LineFault::NotInPlan(format!(
            "analysis = {}, the plan's is {analysis}",
            f.analysis
        )));
    }
    let amplitude = f.disturbance.or(f.amplitude);
    let mut params = Vec::new();
    let mut member = true;
    let mut index: u128 = 0;
    for (key, axis) in axes {
        let value = match key {
            GridKey::N => Some(f.n as f64),
            GridKey::Pm => Some(f.pm),
            GridKey::Px => Some(f.px),
            GridKey::Mach => f.mach,
            GridKey::PInf => f.p_inf,
            GridKey::Amplitude => amplitude,
            GridKey::Imperfection => f.imperfection,
        };
        params.push(format!(
            "{} = {}",
            key.name(),
            value.map_or("(absent)".to_string(), |v| format!("{v}"))
        ));
        match value.and_then(|v| position_on(axis, v)) {
            Some(p) => {
                index = index
                    .saturating_mul(axis.len() as u128)
                    .saturating_add(p as u128)
            }
            None => member = false,
        }
    }
    if member {
        Ok(index)
    } else {
        Err(LineFault::NotInPlan(params.join(", ")))
    }
}
