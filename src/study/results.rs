//! Reading result files back (for `table` and `plot`): every JSON line of
//! one or more files (the shards of a study), one record per job id.

use std::collections::{BTreeMap, HashSet};
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::study::error::StudyError;
use crate::study::provenance::{Meta, MetaFile, read_meta};
use crate::study::spec::Analysis;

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

/// The records of several files.
#[derive(Debug, Default, Clone)]
pub struct Results {
    pub lines: Vec<ResultLine>,
    /// Lines that are not records (a truncated last line of a killed run).
    pub unreadable: u64,
    /// Lines whose id was already read (the first one is kept).
    pub duplicates: u64,
    pub files: Vec<PathBuf>,
    /// The metas found beside the files, by short plan hash.
    pub metas: BTreeMap<String, Meta>,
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
            unreadable: 0,
            duplicates: 0,
            files: self.files.clone(),
            metas: self.metas.clone(),
        }
    }

    /// One line naming a plan and its shell, from its meta.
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

pub fn read_results(paths: &[impl AsRef<Path>]) -> Result<Results, StudyError> {
    let mut results = Results::default();
    let mut seen = HashSet::new();
    for path in paths {
        let path = path.as_ref();
        let file = File::open(path)
            .map_err(|e| StudyError::io(format!("opening {}", path.display()), e))?;
        let reader = BufReader::with_capacity(1 << 20, file);
        for line in reader.split(b'\n') {
            let line =
                line.map_err(|e| StudyError::io(format!("reading {}", path.display()), e))?;
            let body = line.trim_ascii();
            if body.is_empty() {
                continue;
            }
            match serde_json::from_slice::<ResultLine>(body) {
                Ok(r) => {
                    if seen.insert(r.id.clone()) {
                        results.lines.push(r);
                    } else {
                        results.duplicates += 1;
                    }
                }
                Err(_) => results.unreadable += 1,
            }
        }
        // A meta that is missing or unreadable only costs the table its header.
        if let Ok(MetaFile::Found(m)) = read_meta(path) {
            results.metas.insert(m.plan.clone(), *m);
        }
        results.files.push(path.to_path_buf());
    }
    Ok(results)
}
