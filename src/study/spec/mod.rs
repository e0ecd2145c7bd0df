//! Study files (SPEC §3): a TOML file turned into a typed, validated
//! [`Study`]. Everything the user can get wrong is rejected here, before any
//! job runs, with the key and the value named.
//!
//! One concern per file, so that a new key touches one obvious place in each:
//!
//! ```text
//! schema.rs      the TOML as written: one serde struct per section (a grid
//!                key's raw axis among them), and accepted_keys() read from
//!                them (the key list of the docs)
//! mod.rs         the typed options a job reads (Study, Flow, FlutterOptions,
//!                NonlinearOptions, …), their defaults, and loading a file
//! validate.rs    schema → typed options: each section checked, every mistake
//!                named with its key, value and reason
//! grid.rs        the grid: a raw axis ({from, to, step}, a list) checked and
//!                expanded into a lazy Axis, the keys each analysis uses, the
//!                job count
//! identity.rs    physics_key(): what a job id hashes (and what it must not)
//! toml_error.rs  TOML syntax and schema errors located in the text: the
//!                dotted key, line and column
//! ```

use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::shell::{Ends, Shell};
use crate::study::error::StudyError;

mod grid;
pub(crate) mod identity;
mod schema;
#[cfg(test)]
mod tests;
mod toml_error;
mod validate;

pub use grid::{Axis, Grid, GridKey};
pub use schema::accepted_keys;

use schema::StudyFile;
use toml_error::{MAX_REPORTED, parse_error, set_aside_unknown_key};
use validate::Validator;

/// What each job of a study computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Analysis {
    Modes,
    Flutter,
    Nonlinear,
}

impl Analysis {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Modes => "modes",
            Self::Flutter => "flutter",
            Self::Nonlinear => "nonlinear",
        }
    }

    /// Whether the jobs of this analysis depend on the grid key.
    pub fn uses(self, key: GridKey) -> bool {
        use GridKey::*;
        match key {
            N | Pm | Px => true,
            Mach => self != Self::Modes,
            PInf | Amplitude | Imperfection => self == Self::Nonlinear,
        }
    }
}

impl fmt::Display for Analysis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

pub use crate::aero::PistonModel;

pub use crate::nonlinear::NonlinearModel;

/// The units a study's numbers are in (`units`), for labels only: tables,
/// plots and `plan` name them (psi, in, lbf). A presentation setting, not
/// physics: it enters neither the job ids nor the plan hash, so naming the
/// units of an existing study keeps its results and its resume.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Units {
    /// Inches, pounds (force), seconds: psi, in, lbf, lbf·s²/in⁴, in/s.
    InLbfS,
    /// Metres, newtons, seconds: Pa, m, N, kg/m³, m/s.
    Si,
}

impl Units {
    /// The names `units` accepts.
    pub const NAMES: [&'static str; 2] = ["in-lbf-s", "SI"];

    pub fn parse(s: &str) -> Option<Units> {
        match s {
            "in-lbf-s" => Some(Units::InLbfS),
            "SI" => Some(Units::Si),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Units::InLbfS => "in-lbf-s",
            Units::Si => "SI",
        }
    }

    /// The units of a canonical study (a meta's `study`), if it names them.
    pub fn of_study(doc: &serde_json::Value) -> Option<Units> {
        doc.get("units")
            .and_then(|u| u.as_str())
            .and_then(Units::parse)
    }

    /// Stress and pressure (E, pm, p∞).
    pub fn pressure(self) -> &'static str {
        match self {
            Units::InLbfS => "psi",
            Units::Si => "Pa",
        }
    }

    pub fn length(self) -> &'static str {
        match self {
            Units::InLbfS => "in",
            Units::Si => "m",
        }
    }

    /// The axial load px.
    pub fn force(self) -> &'static str {
        match self {
            Units::InLbfS => "lbf",
            Units::Si => "N",
        }
    }

    pub fn density(self) -> &'static str {
        match self {
            Units::InLbfS => "lbf·s²/in⁴",
            Units::Si => "kg/m³",
        }
    }

    pub fn speed(self) -> &'static str {
        match self {
            Units::InLbfS => "in/s",
            Units::Si => "m/s",
        }
    }
}

/// The label of a pressure for a study in `units` (`psi`), or what it is
/// without them (`unit of E`).
pub fn pressure_unit(units: Option<Units>) -> &'static str {
    units.map_or("unit of E", Units::pressure)
}

/// The label of the axial load px for a study in `units` (`lbf`), or
/// what it is without them.
pub fn force_unit(units: Option<Units>) -> &'static str {
    units.map_or("force unit", Units::force)
}

/// Supersonic flow and piston theory (SPEC §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flow {
    pub a_inf: f64,
    pub gamma: f64,
    /// 1 or 3.
    pub piston_order: u8,
    pub piston_model: PistonModel,
}

/// Options of the flutter search (SPEC §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlutterOptions {
    /// Number of in-vacuo modes of the search basis; 0 = full FE system.
    pub flutter_modes: usize,
    /// Upper bound of the p∞ search range.
    pub p_inf_max: f64,
    /// Modes of the larger basis that checks every onset (`basis_change`);
    /// 0 = no check. Default ⌈1.5 flutter_modes⌉ (0 for the full system).
    pub check_modes: usize,
    /// Largest `basis_change` of a converged onset (default 1e-3).
    pub basis_tolerance: f64,
}

impl FlutterOptions {
    /// The default check basis for a search basis of `modes`.
    pub fn default_check_modes(modes: usize) -> usize {
        if modes == 0 {
            0
        } else {
            (3 * modes).div_ceil(2)
        }
    }
}

impl Default for FlutterOptions {
    fn default() -> Self {
        Self {
            flutter_modes: 10,
            p_inf_max: 20.0,
            check_modes: 15,
            basis_tolerance: 1e-3,
        }
    }
}

/// Options of nonlinear jobs (`[nonlinear]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonlinearOptions {
    pub model: NonlinearModel,
    /// Limit-cycle jobs (coupled model from a small disturbance) instead of
    /// frequency–amplitude points; `grid.amplitude` is then the disturbance A/h.
    pub lco: bool,
    /// Axial modes per family of the coupled basis (cos nθ, sin nθ, n = 0, 2n).
    pub axial_modes: usize,
    /// RK4 steps per shortest period of the basis (≥ 100; default
    /// `nonlinear::default_steps_per_period` of the structure and start for
    /// frequency points, `nonlinear::limit_cycle_steps_per_period` for limit
    /// cycles).
    pub steps_per_period: usize,
    /// The shell's geometric nonlinearity (default donnell for limit
    /// cycles, linear otherwise).
    pub structure: crate::nonlinear::StructureModel,
    /// Axisymmetric modes of the coupled basis when not `axial_modes`.
    pub axisymmetric_modes: Option<usize>,
    /// Modes of the cos 2nθ family of the coupled basis when not `axial_modes`.
    pub double_modes: Option<usize>,
    /// Legendre degree of the in-plane fields a nonlinear structure condenses
    /// (`inplane_degree`; `None`: sized to the basis,
    /// [`crate::nonlinear::InplaneBasis::degree_for`]).
    pub inplane_degree: Option<usize>,
    /// Start of the frequency runs: lead only or quasi-static (default
    /// `nonlinear::default_start` of the structure: quasi-static with a
    /// nonlinear structure; lead-only for limit cycles, which start from the
    /// lead mode).
    pub start: crate::nonlinear::Start,
    /// `lco = "continuation"`: one continued branch of periodic orbits per
    /// (n, pm, px, mach) job, from the Hopf point of the basis (`lco` is then false).
    pub continuation: Option<ContinuationSpec>,
    /// `lco = "hopf"`: the Hopf points of the coupled basis with its
    /// companions (sin nθ, sin 2nθ) and no orbits: the perfect shell's, and
    /// with `[imperfection]` the imperfect shell's first two (`lco` is then
    /// false, `continuation` `None`).
    pub hopf: bool,
}

/// `[nonlinear] lco = "continuation"` and its keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuationSpec {
    /// Orbits on the branch (`continuation_orbits`, default 40).
    pub orbits: usize,
    /// Pseudo-arclength step in the scaled (q_lead/h, T/T₀, p/p_c)
    /// (`continuation_step`, default the kernel's 0.05).
    pub step: f64,
    /// `continuation_axisymmetric = "quasi-static"`: the axisymmetric modes
    /// follow the others without inertia or velocity
    /// (`nonlinear::model::condensed`); default `"dynamic"`.
    pub quasi_static_axisymmetric: bool,
    /// `periodic_solver = "harmonic-balance"` (default) or `"shooting"`.
    pub shooting: bool,
    /// `companions` (default true): the sin nθ and sin 2nθ families beside
    /// the cos ones, the shell's O(2) symmetry, the standing wave's
    /// multipliers in the full basis and the nonlinear flutter boundary;
    /// false: the standing wave of the cos families alone (the records
    /// before companions, exactly).
    pub companions: bool,
    /// `waves` (default both; `["standing"]` without companions).
    pub waves: WaveSet,
    /// With companions, where each wave's branch ends besides its orbit
    /// budget (`nonlinear::orbits::continuation::BranchStop`): p∞/p_c below
    /// `continuation_p_min` (default 0.5), A/h above
    /// `continuation_amplitude_max` (default 3), or its stable stretch
    /// passed; `continuation_orbits` is then an upper bound (default 200).
    pub p_min: f64,
    pub amplitude_max: f64,
    /// With companions, the basis check of the lowest stable limit cycle
    /// (`basis_check`, default true): its tolerance on the relative change
    /// of p∞ (`basis_tolerance`, default 1e-2); `None`: not checked.
    pub basis_check: Option<f64>,
}

/// `[nonlinear] basis_tolerance` when not given.
pub const NONLINEAR_BASIS_TOLERANCE: f64 = 1e-2;

/// `continuation_orbits` with companions when not given: an upper bound,
/// the branch ending at the limits of [`ContinuationSpec::p_min`].
pub const COMPANION_ORBITS: usize = 200;

/// The wave branches of a continuation (`[nonlinear] waves`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WaveSet {
    pub standing: bool,
    pub travelling: bool,
}

impl WaveSet {
    pub const BOTH: Self = Self {
        standing: true,
        travelling: true,
    };
    pub const STANDING: Self = Self {
        standing: true,
        travelling: false,
    };

    /// The waves in record order (standing first).
    pub fn names(&self) -> Vec<&'static str> {
        [(self.standing, "standing"), (self.travelling, "travelling")]
            .into_iter()
            .filter_map(|(on, name)| on.then_some(name))
            .collect()
    }
}

impl Default for ContinuationSpec {
    fn default() -> Self {
        Self {
            orbits: 40,
            step: crate::nonlinear::orbits::continuation::ContinuationOptions::default().step,
            quasi_static_axisymmetric: false,
            shooting: false,
            companions: true,
            waves: WaveSet::BOTH,
            p_min: 0.5,
            amplitude_max: 3.0,
            basis_check: Some(NONLINEAR_BASIS_TOLERANCE),
        }
    }
}

impl NonlinearOptions {
    /// The Legendre degree of the in-plane fields: `inplane_degree`, or the
    /// degree sized to the basis ([`crate::nonlinear::InplaneBasis::degree_for`]).
    pub fn inplane_degree(&self) -> usize {
        self.inplane_degree.unwrap_or_else(|| {
            crate::nonlinear::InplaneBasis::degree_for(
                self.axial_modes,
                self.axisymmetric_modes.unwrap_or(self.axial_modes),
            )
        })
    }
}

impl Default for NonlinearOptions {
    fn default() -> Self {
        let k = crate::nonlinear::NonlinearOptions::default();
        Self {
            model: NonlinearModel::Uncoupled,
            lco: false,
            axial_modes: k.basis.axial_modes,
            steps_per_period: k.steps(),
            structure: crate::nonlinear::StructureModel::Linear,
            axisymmetric_modes: None,
            double_modes: None,
            inplane_degree: None,
            start: crate::nonlinear::Start::LeadOnly,
            continuation: None,
            hopf: false,
        }
    }
}

/// A validated study: everything a job needs, in typed form.
#[derive(Debug, Clone)]
pub struct Study {
    pub name: String,
    pub analysis: Analysis,
    pub shell: Shell,
    pub ends: Ends,
    /// The end conditions as written (canonical names), for the job ids.
    pub end_names: [String; 2],
    pub elements: MeshChoice,
    /// Modal viscous damping ζ of the in-vacuo modes (flutter and nonlinear
    /// analyses): mode i (0-based) takes `damping[min(i, len − 1)]`; empty = none.
    pub damping: Vec<f64>,
    /// Present (and required) for flutter and nonlinear studies.
    pub flow: Option<Flow>,
    pub flutter: FlutterOptions,
    pub nonlinear: NonlinearOptions,
    pub grid: Grid,
    /// `[imperfection]`: the shapes at the amplitudes written (axial index
    /// 0-based), scaled by each job's `grid.imperfection` (1 without the
    /// axis); `None`: the perfect shell.
    pub imperfection: Option<crate::nonlinear::model::imperfection::Imperfection>,
    /// How results are labelled ([`Units`]); `None`: any consistent set.
    pub units: Option<Units>,
}

/// The mesh of a study: a fixed number of equal elements, or the engine's
/// choice per job (`elements = "auto"`): refined until the job's reported
/// quantities have converged to `tolerance` (relative).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MeshChoice {
    Elements(usize),
    Auto { tolerance: f64 },
}

impl MeshChoice {
    /// The default `mesh_tolerance`.
    pub const DEFAULT_TOLERANCE: f64 = 1e-4;

    /// The fixed element count, if any.
    pub fn fixed(&self) -> Option<usize> {
        match self {
            MeshChoice::Elements(e) => Some(*e),
            MeshChoice::Auto { .. } => None,
        }
    }

    /// The relative tolerance that `converged` judges by: `mesh_tolerance`
    /// (its default for fixed meshes).
    pub fn tolerance(&self) -> f64 {
        match self {
            MeshChoice::Elements(_) => Self::DEFAULT_TOLERANCE,
            MeshChoice::Auto { tolerance } => *tolerance,
        }
    }

    /// Elements of a typical job (for plans and cost estimates): a fixed
    /// count, or 160 under "auto".
    pub fn typical(&self) -> usize {
        self.fixed().unwrap_or(160)
    }
}

impl fmt::Display for MeshChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshChoice::Elements(e) => write!(f, "{e}"),
            MeshChoice::Auto { tolerance } => write!(f, "auto (mesh_tolerance {tolerance:e})"),
        }
    }
}

impl Study {
    /// ζ of in-vacuo mode `i` (0-based) of a basis.
    pub fn damping_ratio(&self, i: usize) -> f64 {
        match self.damping.len() {
            0 => 0.0,
            len => self.damping[i.min(len - 1)],
        }
    }
}

/// The largest study file read (1 MiB): a study is a few hundred bytes.
pub const MAX_STUDY_BYTES: u64 = 1 << 20;

impl Study {
    /// Reads and validates a study file.
    /// Files larger than [`MAX_STUDY_BYTES`] (`/dev/zero`, a result file
    /// given by mistake) are refused before they are read whole.
    pub fn from_path(path: &Path) -> Result<Study, StudyError> {
        use std::io::Read;
        let fail = |source| StudyError::ReadStudy {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(fail)?;
        let mut bytes = Vec::new();
        file.take(MAX_STUDY_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(fail)?;
        if bytes.len() as u64 > MAX_STUDY_BYTES {
            return Err(fail(std::io::Error::other(format!(
                "larger than {MAX_STUDY_BYTES} bytes: not a study file (a study is a few hundred bytes of TOML)"
            ))));
        }
        let text = String::from_utf8(bytes)
            .map_err(|e| fail(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
        Study::from_toml(&text, &path.display().to_string())
    }

    /// Parses and validates the TOML text of a study; `file` names it in
    /// the messages.
    /// Every mistake is reported, not only the first: the lines of unknown
    /// keys are set aside and the file parsed again, and the sections are
    /// checked one by one (a mistake in one does not hide those of another).
    pub fn from_toml(text: &str, file: &str) -> Result<Study, StudyError> {
        let mut errors = Vec::new();
        let mut text = text.to_string();
        let raw = loop {
            match toml::from_str::<StudyFile>(&text) {
                Ok(raw) => break Some(raw),
                Err(e) => {
                    let aside = set_aside_unknown_key(&e, &text);
                    errors.push(parse_error(e, &text, file));
                    match aside {
                        Some(rest) if errors.len() < MAX_REPORTED => text = rest,
                        _ => break None,
                    }
                }
            }
        };
        let study = raw.and_then(|raw| {
            let v = Validator { file };
            v.study(raw).map_err(|e| errors.push(e)).ok()
        });
        match (StudyError::gather(file, errors), study) {
            (Some(e), _) => Err(e),
            (None, Some(study)) => Ok(study),
            (None, None) => unreachable!("a study that failed has an error"),
        }
    }

    /// [`Study::from_toml`] of a study given as a TOML table (the Python
    /// module's keywords), without writing and parsing its text: the same
    /// validation and messages. `None` when the table does not match the
    /// schema (an unknown key, a value of the wrong type): the caller then
    /// parses its text, whose error names the key.
    pub fn from_table(table: toml::Table, file: &str) -> Option<Result<Study, StudyError>> {
        let raw: StudyFile = toml::Value::Table(table).try_into().ok()?;
        Some(Validator { file }.study(raw))
    }

    pub fn job_count(&self) -> u128 {
        self.grid.job_count()
    }

    /// Elements of the finest mesh a job can use: the fixed mesh, or the
    /// last that "auto" tries.
    pub fn finest_elements(&self) -> usize {
        match self.elements {
            MeshChoice::Elements(e) => e,
            MeshChoice::Auto { tolerance } => {
                crate::solve::mesh::MeshRefinement::new(tolerance).max
            }
        }
    }

    /// Degrees of freedom of the finest mesh after the end conditions: the
    /// most modes a basis can have.
    pub fn finest_dof(&self) -> usize {
        let fixed = self.ends.start.fixed_dofs().len() + self.ends.end.fixed_dofs().len();
        (4 * (self.finest_elements() + 1)).saturating_sub(fixed)
    }

    /// Degrees of freedom of the assembled (unconstrained) FE system:
    /// 4 per nodal circle.
    pub fn dof(&self) -> usize {
        4 * (self.elements.typical() + 1)
    }
}

/// A computed number as a person would write it: the shortest text of its
/// value rounded to 12 significant digits (the round-off of a division by a
/// count, 0.09999999999999999, is shown as 0.1), in exponent form from 1e6
/// on (`1.6e7`, not `16000000`). For display only.
pub fn as_written(x: f64) -> String {
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    if rounded.abs() >= 1e6 && rounded.is_finite() {
        format!("{rounded:e}")
    } else {
        format!("{rounded}")
    }
}
