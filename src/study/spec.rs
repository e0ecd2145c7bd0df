//! Study files (SPEC §3): the serde schema of the TOML and its validation into
//! typed options. Everything the user can get wrong is rejected here, before
//! any job runs, with the key and the value named.

use std::fmt;
use std::path::Path;

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};

use crate::shell::{EndCondition, Ends, Mesh, Shell};
use crate::study::error::StudyError;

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
            PInf | Amplitude => self == Self::Nonlinear,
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

// ---------------------------------------------------------------------------
// The TOML schema, as written by the user.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    name: String,
    analysis: Analysis,
    shell: ShellSection,
    flow: Option<FlowSection>,
    grid: GridSection,
    flutter: Option<FlutterSection>,
    nonlinear: Option<NonlinearSection>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ShellSection {
    #[serde(rename = "E")]
    e: f64,
    nu: f64,
    h: f64,
    #[serde(rename = "L")]
    length: f64,
    #[serde(rename = "R")]
    radius: f64,
    rho: f64,
    ends: Vec<String>,
    /// A whole number, or "auto" (mesh by tolerance); required, and named
    /// with both choices when missing.
    elements: Option<toml::Value>,
    mesh_tolerance: Option<f64>,
    /// One ζ, or a list per mode.
    damping_ratio: Option<toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FlowSection {
    a_inf: f64,
    gamma: Option<f64>,
    piston_order: Option<i64>,
    piston_model: Option<PistonModel>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GridSection {
    n: RawAxis,
    pm: Option<RawAxis>,
    px: Option<RawAxis>,
    mach: Option<RawAxis>,
    p_inf: Option<RawAxis>,
    amplitude: Option<RawAxis>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FlutterSection {
    flutter_modes: Option<i64>,
    p_inf_max: Option<f64>,
    check_modes: Option<i64>,
    basis_tolerance: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NonlinearSection {
    model: Option<NonlinearModel>,
    /// `true`, `false` or `"continuation"` (checked in [`Validator::nonlinear`]).
    lco: Option<toml::Value>,
    continuation_orbits: Option<i64>,
    continuation_step: Option<f64>,
    continuation_axisymmetric: Option<String>,
    periodic_solver: Option<String>,
    /// A list of `"standing"`, `"travelling"` (checked in [`Validator::nonlinear`]).
    waves: Option<toml::Value>,
    companions: Option<bool>,
    axial_modes: Option<i64>,
    steps_per_period: Option<i64>,
    structure: Option<String>,
    axisymmetric_modes: Option<i64>,
    double_modes: Option<i64>,
    start: Option<String>,
}

/// Every key a study file may hold, as the parser knows it: the fields of
/// the serde schema above (`name`, `shell.E`, `nonlinear.lco`, …), read from
/// the derived deserializers themselves, so that a key added to a section
/// appears here without being listed twice. The key reference
/// (`docs/study-file.md`) is checked against this list both ways.
pub fn accepted_keys() -> Vec<String> {
    let mut keys = Vec::new();
    for &top in field_names::<StudyFile>() {
        let section = match top {
            "shell" => field_names::<ShellSection>(),
            "flow" => field_names::<FlowSection>(),
            "grid" => field_names::<GridSection>(),
            "flutter" => field_names::<FlutterSection>(),
            "nonlinear" => field_names::<NonlinearSection>(),
            _ => {
                keys.push(top.to_string());
                continue;
            }
        };
        keys.extend(section.iter().map(|k| format!("{top}.{k}")));
    }
    keys
}

/// The field names a `#[derive(Deserialize)]` struct passes to
/// `deserialize_struct` (its renamed keys: `E`, not `e`).
fn field_names<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    struct Names(std::cell::Cell<&'static [&'static str]>);

    impl<'de> Deserializer<'de> for &Names {
        type Error = de::value::Error;

        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }

        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _visitor: V,
        ) -> Result<V::Value, Self::Error> {
            self.0.set(fields);
            Err(de::Error::custom("only the field names were wanted"))
        }

        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
            bytes byte_buf option unit unit_struct newtype_struct seq tuple
            tuple_struct map enum identifier ignored_any
        }
    }

    let names = Names(std::cell::Cell::new(&[]));
    let _ = T::deserialize(&names);
    names.0.get()
}

/// A grid key as written: a number, a list, `{from, to, step}` or
/// `{from, to, count}`.
#[derive(Debug, Clone, PartialEq)]
enum RawAxis {
    Values(Vec<f64>),
    Step { from: f64, to: f64, step: f64 },
    Count { from: f64, to: f64, count: i64 },
}

impl<'de> Deserialize<'de> for RawAxis {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct AxisVisitor;

        impl<'de> Visitor<'de> for AxisVisitor {
            type Value = RawAxis;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number, a list of numbers, {from, to, step} or {from, to, count}")
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawAxis, E> {
                Ok(RawAxis::Values(vec![v]))
            }

            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawAxis, E> {
                Ok(RawAxis::Values(vec![v as f64]))
            }

            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawAxis, E> {
                Ok(RawAxis::Values(vec![v as f64]))
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawAxis, A::Error> {
                let mut values = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    values.push(v);
                }
                Ok(RawAxis::Values(values))
            }

            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawAxis, A::Error> {
                const FIELDS: &[&str] = &["from", "to", "step", "count"];
                let (mut from, mut to, mut step, mut count) = (None, None, None, None);
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "from" => from = Some(map.next_value::<f64>()?),
                        "to" => to = Some(map.next_value::<f64>()?),
                        "step" => step = Some(map.next_value::<f64>()?),
                        "count" => count = Some(map.next_value::<i64>()?),
                        other => return Err(de::Error::unknown_field(other, FIELDS)),
                    }
                }
                let from = from.ok_or_else(|| de::Error::missing_field("from"))?;
                let to = to.ok_or_else(|| de::Error::missing_field("to"))?;
                match (step, count) {
                    (Some(step), None) => Ok(RawAxis::Step { from, to, step }),
                    (None, Some(count)) => Ok(RawAxis::Count { from, to, count }),
                    (Some(_), Some(_)) => Err(de::Error::custom(
                        "a range takes either `step` or `count`, not both",
                    )),
                    (None, None) => Err(de::Error::custom(
                        "a range {from, to} needs `step` or `count`",
                    )),
                }
            }
        }

        deserializer.deserialize_any(AxisVisitor)
    }
}

// ---------------------------------------------------------------------------
// Typed, validated options.

/// The grid keys, in plan order (n outermost, amplitude innermost).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridKey {
    N,
    Pm,
    Px,
    Mach,
    PInf,
    Amplitude,
}

impl GridKey {
    pub const ALL: [GridKey; 6] = [
        GridKey::N,
        GridKey::Pm,
        GridKey::Px,
        GridKey::Mach,
        GridKey::PInf,
        GridKey::Amplitude,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::N => "n",
            Self::Pm => "pm",
            Self::Px => "px",
            Self::Mach => "mach",
            Self::PInf => "p_inf",
            Self::Amplitude => "amplitude",
        }
    }
}

/// One validated grid axis. Ranges stay ranges: a plan of 10⁷ jobs does not
/// hold 10⁷ values.
#[derive(Debug, Clone, PartialEq)]
pub enum Axis {
    List(Vec<f64>),
    /// `from + i·step` for `i < count`; the last value is exactly `last`.
    Linear {
        from: f64,
        step: f64,
        count: u64,
        last: f64,
    },
}

impl Axis {
    pub fn len(&self) -> u64 {
        match self {
            Self::List(v) => v.len() as u64,
            Self::Linear { count, .. } => *count,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn get(&self, i: u64) -> f64 {
        match self {
            Self::List(v) => v[i as usize],
            Self::Linear {
                from,
                step,
                count,
                last,
            } => {
                if i + 1 == *count {
                    *last
                } else {
                    from + i as f64 * step
                }
            }
        }
    }

    pub fn first(&self) -> f64 {
        self.get(0)
    }

    pub fn last(&self) -> f64 {
        self.get(self.len() - 1)
    }

    /// Short human description: `[0, 0.5]` or `10..=35 step 1 (26 values)`.
    /// Numbers are shown as written: a step that `{from, to, count}` computed
    /// as 0.09999999999999999 reads 0.1.
    pub fn describe(&self) -> String {
        match self {
            Self::List(v) => {
                let items: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
                format!("[{}]", items.join(", "))
            }
            Self::Linear {
                from, step, count, ..
            } => format!(
                "{}..={} step {} ({} {})",
                from,
                self.last(),
                as_written(*step),
                count,
                if *count == 1 { "value" } else { "values" }
            ),
        }
    }

    /// Every value, for checks; only called on axes of at most
    /// `MAX_CHECKED` values (ranges are checked through their end points).
    fn values(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.len()).map(|i| self.get(i))
    }
}

/// The grid of a study; `None` for the keys its analysis does not use.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub n: Axis,
    pub pm: Axis,
    pub px: Axis,
    pub mach: Option<Axis>,
    /// Nonlinear only; `None` also when absent (each job then uses its own
    /// linear flutter onset).
    pub p_inf: Option<Axis>,
    pub amplitude: Option<Axis>,
}

impl Grid {
    pub fn axis(&self, key: GridKey) -> Option<&Axis> {
        match key {
            GridKey::N => Some(&self.n),
            GridKey::Pm => Some(&self.pm),
            GridKey::Px => Some(&self.px),
            GridKey::Mach => self.mach.as_ref(),
            GridKey::PInf => self.p_inf.as_ref(),
            GridKey::Amplitude => self.amplitude.as_ref(),
        }
    }

    /// Number of jobs, without expanding anything (u128: cannot overflow
    /// for six axes of u64 lengths... in practice; saturates if it would).
    pub fn job_count(&self) -> u128 {
        GridKey::ALL
            .iter()
            .filter_map(|&k| self.axis(k))
            .fold(1u128, |acc, a| acc.saturating_mul(a.len() as u128))
    }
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
    /// Start of the frequency runs: lead only or quasi-static (default
    /// `nonlinear::default_start` of the structure: quasi-static with a
    /// nonlinear structure; lead-only for limit cycles, which start from the
    /// lead mode).
    pub start: crate::nonlinear::Start,
    /// `lco = "continuation"`: one continued branch of periodic orbits per
    /// (n, pm, px, mach) job, from the Hopf point of the basis (`lco` is then false).
    pub continuation: Option<ContinuationSpec>,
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
    /// (`nonlinear::condensed`); default `"dynamic"`.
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
}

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
            step: crate::nonlinear::continuation::ContinuationOptions::default().step,
            quasi_static_axisymmetric: false,
            shooting: false,
            companions: true,
            waves: WaveSet::BOTH,
        }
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
            start: crate::nonlinear::Start::LeadOnly,
            continuation: None,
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

/// The largest n accepted: far beyond any physical use, small enough for
/// the kernel's polynomial and trigonometric terms.
const MAX_N: f64 = 10_000.0;

/// Lists longer than this are unusual; ranges are checked by their ends.
const MAX_ELEMENTS: i64 = 100_000;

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

    /// The canonical description of the study's physics that every job id
    /// hashes (the name is not physics: renaming a study keeps its ids).
    /// Floats are written by their bits, so the string, and the ids, are
    /// the same on every machine.
    pub fn physics_key(&self) -> String {
        let s = &self.shell;
        let mut k = format!(
            "shellflutter-study-v1;analysis={};E={};nu={};h={};L={};R={};rho={};ends={},{};elements={}",
            self.analysis,
            bits(s.e),
            bits(s.nu),
            bits(s.h),
            bits(s.length),
            bits(s.radius),
            bits(s.rho),
            self.end_names[0],
            self.end_names[1],
            match self.elements {
                MeshChoice::Elements(e) => e.to_string(),
                MeshChoice::Auto { tolerance } =>
                    format!("auto;mesh_tolerance={}", bits(tolerance)),
            }
        );
        // Written only when set, so that the ids of undamped studies are those
        // of the versions before damping.
        if self.damping.iter().any(|z| *z != 0.0) && self.analysis != Analysis::Modes {
            let z: Vec<String> = self.damping.iter().map(|z| bits(*z)).collect();
            k.push_str(&format!(";damping={}", z.join(",")));
        }
        if self.analysis != Analysis::Modes {
            let f = self.flow.expect("validated: flow present");
            k.push_str(&format!(
                ";a_inf={};gamma={};piston_order={};piston_model={};flutter_modes={};p_inf_max={}",
                bits(f.a_inf),
                bits(f.gamma),
                f.piston_order,
                f.piston_model.as_str(),
                self.flutter.flutter_modes,
                bits(self.flutter.p_inf_max)
            ));
            if self.analysis == Analysis::Flutter {
                k.push_str(&format!(";check_modes={}", self.flutter.check_modes));
            }
        }
        if self.analysis == Analysis::Nonlinear {
            let nl = &self.nonlinear;
            k.push_str(&format!(
                ";model={};lco={};axial_modes={};steps_per_period={}",
                nl.model.as_str(),
                nl.lco,
                nl.axial_modes,
                nl.steps_per_period
            ));
            // Only non-default values: the ids of existing studies stay.
            if nl.structure != crate::nonlinear::StructureModel::Linear {
                k.push_str(&format!(";structure={}", nl.structure.as_str()));
            }
            if let Some(a) = nl.axisymmetric_modes {
                k.push_str(&format!(";axisymmetric_modes={a}"));
            }
            if let Some(a) = nl.double_modes {
                k.push_str(&format!(";double_modes={a}"));
            }
            if nl.start == crate::nonlinear::Start::QuasiStatic {
                k.push_str(";start=quasi-static");
            }
            if let Some(c) = nl.continuation {
                k.push_str(&format!(
                    ";lco=continuation;continuation_orbits={};continuation_step={}",
                    c.orbits,
                    bits(c.step)
                ));
                // Only when set: the ids of existing studies stay.
                if c.quasi_static_axisymmetric {
                    k.push_str(";continuation_axisymmetric=quasi-static");
                }
                // Shooting keeps the ids of the studies it wrote before the
                // harmonic balance existed; the harmonic balance's orbits differ
                // from them by the solvers' tolerances, so their jobs are new.
                if !c.shooting {
                    k.push_str(";periodic_solver=harmonic-balance");
                }
                // Without companions a job is what it was before them.
                if c.companions {
                    k.push_str(&format!(
                        ";companions=true;waves={}",
                        c.waves.names().join(",")
                    ));
                }
            }
        }
        k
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

/// Bit pattern of a float as 16 hex digits, with −0 folded onto +0.
pub(crate) fn bits(x: f64) -> String {
    let x = if x == 0.0 { 0.0 } else { x };
    format!("{:016x}", x.to_bits())
}

/// The value of a check, or `None` with its mistakes added to `errors`.
fn keep<T>(errors: &mut Vec<StudyError>, checked: Result<T, StudyError>) -> Option<T> {
    checked.map_err(|e| errors.push(e)).ok()
}

/// `Ok` when no mistake was found, else all of them in one error.
fn none_of(file: &str, errors: Vec<StudyError>) -> Result<(), StudyError> {
    StudyError::gather(file, errors).map_or(Ok(()), Err)
}

struct Validator<'a> {
    file: &'a str,
}

impl Validator<'_> {
    fn invalid(
        &self,
        key: &str,
        value: impl fmt::Display,
        reason: impl Into<String>,
    ) -> StudyError {
        StudyError::Invalid {
            file: self.file.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    fn study(&self, raw: StudyFile) -> Result<Study, StudyError> {
        // Each section is checked whatever the others hold; the checks that
        // join sections run once every section is sound.
        let mut errors = Vec::new();
        let name_ok = !raw.name.is_empty()
            && !raw.name.starts_with('.')
            && raw
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
        if !name_ok {
            errors.push(self.invalid(
                "name",
                format!("{:?}", raw.name),
                "must be a file name: letters, digits, '-', '_', '.' (it names results/NAME.jsonl)",
            ));
        }
        let analysis = raw.analysis;
        let shell = keep(&mut errors, self.shell(&raw.shell));

        let flow = match (&raw.flow, analysis) {
            (Some(f), _) => keep(&mut errors, self.flow(f)).map(Some),
            (None, Analysis::Modes) => Some(None),
            (None, a) => {
                errors.push(self.invalid(
                    "flow",
                    "(missing)",
                    format!("analysis '{a}' needs a [flow] section with a_inf"),
                ));
                None
            }
        };
        let flutter = match &raw.flutter {
            Some(f) => keep(&mut errors, self.flutter(f)),
            None => Some(FlutterOptions::default()),
        };
        let nonlinear = match &raw.nonlinear {
            Some(section) => keep(&mut errors, self.nonlinear(section)),
            None => Some(NonlinearOptions::default()),
        };
        // The grid's limit-cycle rules read `lco`, which the section says even
        // when another of its keys is wrong.
        let lco = nonlinear.as_ref().map_or_else(
            || {
                raw.nonlinear
                    .as_ref()
                    .and_then(|n| n.lco.as_ref())
                    .is_some_and(|v| {
                        v.as_bool() == Some(true) || v.as_str() == Some("continuation")
                    })
            },
            |nl| nl.lco || nl.continuation.is_some(),
        );
        let grid = keep(&mut errors, self.grid(&raw.grid, analysis, lco));
        let (
            Some((shell, ends, end_names, elements, damping)),
            Some(flow),
            Some(flutter),
            Some(nonlinear),
            Some(grid),
            true,
        ) = (shell, flow, flutter, nonlinear, grid, errors.is_empty())
        else {
            return Err(StudyError::gather(self.file, errors).expect("a section failed"));
        };
        if nonlinear.continuation.is_some() && analysis == Analysis::Nonlinear {
            // A branch starts at its own Hopf point and sets its own amplitudes.
            for (key, axis) in [
                ("grid.p_inf", &grid.p_inf),
                ("grid.amplitude", &grid.amplitude),
            ] {
                if let Some(a) = axis {
                    errors.push(self.invalid(
                        key,
                        a.describe(),
                        "lco = \"continuation\" continues each branch from its Hopf point: remove this key",
                    ));
                }
            }
        }
        if let (Some(f), Some(m)) = (&flow, &grid.mach) {
            if f.piston_model == PistonModel::Modified {
                // Krumhaar's (M²−2) factor turns the aerodynamic damping negative below √2.
                let check = self.check_values(m, "grid.mach", |x| {
                    (x > std::f64::consts::SQRT_2)
                        .then_some(())
                        .ok_or_else(|| "modified piston theory needs M > √2".to_string())
                });
                keep(&mut errors, check);
            }
        }
        if analysis == Analysis::Nonlinear && damping.len() > 1 {
            errors.push(self.invalid(
                "shell.damping_ratio",
                format!("{damping:?}"),
                "a nonlinear study takes one ζ for every mode of its basis (a list is for flutter)",
            ));
        }
        none_of(self.file, errors)?;
        let study = Study {
            name: raw.name,
            analysis,
            shell,
            ends,
            end_names,
            elements,
            damping,
            flow,
            flutter,
            nonlinear,
            grid,
        };
        self.check_bases(&study)?;
        Ok(study)
    }

    /// Bases no larger than the finest mesh can give: the flutter bases by
    /// its degrees of freedom, the radial modes of each nonlinear family by
    /// its nodal circles (one radial mode per circle at most).
    fn check_bases(&self, study: &Study) -> Result<(), StudyError> {
        let dof = study.finest_dof();
        let circles = study.finest_elements() + 1;
        let mesh = match study.elements {
            MeshChoice::Elements(e) => format!("the mesh of {e} elements"),
            MeshChoice::Auto { .. } => format!(
                "the finest mesh \"auto\" tries ({} elements)",
                study.finest_elements()
            ),
        };
        let mut caps: Vec<(&str, usize, usize, &str)> = Vec::new();
        if study.analysis == Analysis::Flutter {
            caps.push((
                "flutter.flutter_modes",
                study.flutter.flutter_modes,
                dof,
                "degrees of freedom",
            ));
            caps.push((
                "flutter.check_modes",
                study.flutter.check_modes,
                dof,
                "degrees of freedom",
            ));
        }
        if study.analysis == Analysis::Nonlinear {
            let nl = &study.nonlinear;
            caps.push((
                "nonlinear.axial_modes",
                nl.axial_modes,
                circles,
                "nodal circles",
            ));
            if let Some(a) = nl.axisymmetric_modes {
                caps.push(("nonlinear.axisymmetric_modes", a, circles, "nodal circles"));
            }
            if let Some(a) = nl.double_modes {
                caps.push(("nonlinear.double_modes", a, circles, "nodal circles"));
            }
        }
        let errors = caps
            .into_iter()
            .filter(|&(_, value, cap, _)| value > cap)
            .map(|(key, value, cap, what)| {
                self.invalid(
                    key,
                    value,
                    format!("more modes than {mesh} can give: at most {cap} ({what} after the end conditions)"),
                )
            })
            .collect();
        none_of(self.file, errors)
    }

    #[allow(clippy::type_complexity)]
    fn shell(
        &self,
        s: &ShellSection,
    ) -> Result<(Shell, Ends, [String; 2], MeshChoice, Vec<f64>), StudyError> {
        let shell = Shell {
            e: s.e,
            nu: s.nu,
            h: s.h,
            length: s.length,
            radius: s.radius,
            rho: s.rho,
        };
        // Own checks first, so that the messages do not depend on the kernel's.
        let mut errors = Vec::new();
        for (key, value) in [
            ("shell.E", s.e),
            ("shell.h", s.h),
            ("shell.L", s.length),
            ("shell.R", s.radius),
            ("shell.rho", s.rho),
        ] {
            if !(value.is_finite() && value > 0.0) {
                errors.push(self.invalid(key, value, "must be finite and > 0"));
            }
        }
        if !(s.nu > 0.0 && s.nu < 0.5) {
            errors.push(self.invalid("shell.nu", s.nu, "must lie in (0, 0.5)"));
        }
        if errors.is_empty() {
            keep(
                &mut errors,
                shell.validate().map_err(|e| self.kernel_error("shell", e)),
            );
        }

        let mut conditions = [EndCondition::Clamped; 2];
        if s.ends.len() != 2 {
            errors.push(self.invalid(
                "shell.ends",
                format!("{:?}", s.ends),
                "needs exactly two end conditions: [start (x = 0), end (x = L)]",
            ));
        } else {
            for (i, name) in s.ends.iter().enumerate() {
                match name.parse::<EndCondition>() {
                    Ok(c) => conditions[i] = c,
                    Err(_) => errors.push(self.invalid(
                        &format!("shell.ends[{i}]"),
                        format!("{name:?}"),
                        "unknown end condition: expected \"clamped\", \"simply-supported\" or \"free\"",
                    )),
                }
            }
        }
        let ends = Ends {
            start: conditions[0],
            end: conditions[1],
        };

        let elements = keep(&mut errors, self.mesh_choice(s));
        if let (Some(MeshChoice::Elements(e)), true) = (elements, s.length > 0.0) {
            keep(
                &mut errors,
                Mesh::uniform(s.length, e)
                    .map(drop)
                    .map_err(|e| self.kernel_error("shell.elements", e)),
            );
        }
        let damping = keep(&mut errors, self.damping(s.damping_ratio.as_ref()));
        none_of(self.file, errors)?;
        Ok((
            shell,
            ends,
            [s.ends[0].clone(), s.ends[1].clone()],
            elements.expect("checked"),
            damping.expect("checked"),
        ))
    }

    fn mesh_choice(&self, s: &ShellSection) -> Result<MeshChoice, StudyError> {
        let Some(elements) = &s.elements else {
            return Err(self.invalid(
                "shell.elements",
                "(missing)",
                "give the number of elements (a whole number >= 1, e.g. 20) or \"auto\" (the engine refines each job's mesh to mesh_tolerance)",
            ));
        };
        let choice = match elements {
            toml::Value::Integer(e) if *e < 1 => {
                return Err(self.invalid(
                    "shell.elements",
                    e,
                    "too few elements: need at least 1 (or \"auto\")",
                ));
            }
            toml::Value::Integer(e) if *e > MAX_ELEMENTS => {
                return Err(self.invalid(
                    "shell.elements",
                    e,
                    format!("too many elements: at most {MAX_ELEMENTS}"),
                ));
            }
            toml::Value::Integer(e) => MeshChoice::Elements(*e as usize),
            toml::Value::String(a) if a == "auto" => MeshChoice::Auto {
                tolerance: s.mesh_tolerance.unwrap_or(MeshChoice::DEFAULT_TOLERANCE),
            },
            other => {
                return Err(self.invalid(
                    "shell.elements",
                    other,
                    "expected a whole number of elements (>= 1) or \"auto\"",
                ));
            }
        };
        if let Some(t) = s.mesh_tolerance {
            if choice.fixed().is_some() {
                return Err(self.invalid(
                    "shell.mesh_tolerance",
                    t,
                    "applies to elements = \"auto\" only (a fixed mesh has no tolerance)",
                ));
            }
            if !(t.is_finite() && t >= 1e-8 && t <= 1e-2) {
                return Err(self.invalid(
                    "shell.mesh_tolerance",
                    t,
                    "must lie in [1e-8, 1e-2] (relative error of the reported quantities)",
                ));
            }
        }
        Ok(choice)
    }

    fn damping(&self, raw: Option<&toml::Value>) -> Result<Vec<f64>, StudyError> {
        let key = "shell.damping_ratio";
        let number = |v: &toml::Value, key: &str| -> Result<f64, StudyError> {
            let z = match v {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                other => {
                    return Err(self.invalid(
                        key,
                        other,
                        "expected a number (ζ, e.g. 0.005 for 0.5 %)",
                    ));
                }
            };
            if !(z.is_finite() && (0.0..1.0).contains(&z)) {
                return Err(self.invalid(key, z, "modal damping ratio must lie in [0, 1)"));
            }
            Ok(z)
        };
        match raw {
            None => Ok(Vec::new()),
            Some(toml::Value::Array(list)) if list.is_empty() => {
                Err(self.invalid(key, "[]", "empty list: give one ζ, or one per mode"))
            }
            Some(toml::Value::Array(list)) => list
                .iter()
                .enumerate()
                .map(|(i, v)| number(v, &format!("{key}[{i}]")))
                .collect(),
            Some(v) => Ok(vec![number(v, key)?]),
        }
    }

    fn kernel_error(&self, key: &str, e: crate::error::Error) -> StudyError {
        match e {
            crate::error::Error::InvalidInput { key, value, reason } => {
                self.invalid(&key, value, reason)
            }
            other => self.invalid(key, "(see message)", other.to_string()),
        }
    }

    fn flow(&self, f: &FlowSection) -> Result<Flow, StudyError> {
        let mut errors = Vec::new();
        if !(f.a_inf.is_finite() && f.a_inf > 0.0) {
            errors.push(self.invalid("flow.a_inf", f.a_inf, "must be finite and > 0"));
        }
        let gamma = f.gamma.unwrap_or(1.4);
        if !(gamma.is_finite() && gamma > 1.0) {
            errors.push(self.invalid("flow.gamma", gamma, "must be finite and > 1"));
        }
        let piston_order = match f.piston_order.unwrap_or(3) {
            1 => 1,
            3 => 3,
            other => {
                errors.push(self.invalid("flow.piston_order", other, "must be 1 or 3"));
                3
            }
        };
        none_of(self.file, errors)?;
        Ok(Flow {
            a_inf: f.a_inf,
            gamma,
            piston_order,
            piston_model: f.piston_model.unwrap_or(PistonModel::Classical),
        })
    }

    fn flutter(&self, f: &FlutterSection) -> Result<FlutterOptions, StudyError> {
        let d = FlutterOptions::default();
        let mut errors = Vec::new();
        let flutter_modes = f.flutter_modes.unwrap_or(d.flutter_modes as i64);
        if flutter_modes < 0 {
            errors.push(self.invalid(
                "flutter.flutter_modes",
                flutter_modes,
                "must be >= 0 (0 means the full FE system)",
            ));
        }
        let p_inf_max = f.p_inf_max.unwrap_or(d.p_inf_max);
        if !(p_inf_max.is_finite() && p_inf_max > 0.0) {
            errors.push(self.invalid("flutter.p_inf_max", p_inf_max, "must be finite and > 0"));
        }
        let check_default =
            FlutterOptions::default_check_modes(flutter_modes.max(0) as usize) as i64;
        let check_modes = f.check_modes.unwrap_or(check_default);
        if check_modes < 0 {
            errors.push(self.invalid("flutter.check_modes", check_modes, "must be >= 0"));
        } else if flutter_modes >= 0
            && check_modes != 0
            && (flutter_modes == 0 || check_modes <= flutter_modes)
        {
            errors.push(self.invalid(
                "flutter.check_modes",
                check_modes,
                format!(
                    "must exceed flutter_modes = {flutter_modes} (a larger basis), or be 0 (no check){}",
                    if flutter_modes == 0 { "; the full FE system has no larger basis" } else { "" }
                ),
            ));
        }
        let basis_tolerance = f.basis_tolerance.unwrap_or(d.basis_tolerance);
        if !(basis_tolerance.is_finite() && (1e-8..=0.5).contains(&basis_tolerance)) {
            errors.push(self.invalid(
                "flutter.basis_tolerance",
                basis_tolerance,
                "must lie in [1e-8, 0.5] (a relative change of p_inf_crit)",
            ));
        }
        none_of(self.file, errors)?;
        Ok(FlutterOptions {
            flutter_modes: flutter_modes as usize,
            p_inf_max,
            check_modes: check_modes as usize,
            basis_tolerance,
        })
    }

    /// `[nonlinear] waves`: a non-empty list of distinct `"standing"`, `"travelling"`.
    fn waves(&self, v: &toml::Value) -> Result<WaveSet, StudyError> {
        let expected = "expected a non-empty list of distinct \"standing\", \"travelling\"";
        let bad = || self.invalid("nonlinear.waves", v, expected);
        let items = v.as_array().filter(|a| !a.is_empty()).ok_or_else(bad)?;
        let mut set = WaveSet {
            standing: false,
            travelling: false,
        };
        for item in items {
            let slot = match item.as_str() {
                Some("standing") => &mut set.standing,
                Some("travelling") => &mut set.travelling,
                _ => return Err(bad()),
            };
            if *slot {
                return Err(bad());
            }
            *slot = true;
        }
        Ok(set)
    }

    fn nonlinear(&self, n: &NonlinearSection) -> Result<NonlinearOptions, StudyError> {
        let d = NonlinearOptions::default();
        let mut errors = Vec::new();
        let axial_modes = n.axial_modes.unwrap_or(d.axial_modes as i64);
        if !(1..=50).contains(&axial_modes) {
            errors.push(self.invalid("nonlinear.axial_modes", axial_modes, "must lie in 1..=50"));
        }
        let model = n.model.unwrap_or(d.model);
        let (lco, continued) = match &n.lco {
            None | Some(toml::Value::Boolean(false)) => (false, false),
            Some(toml::Value::Boolean(true)) => (true, false),
            Some(toml::Value::String(s)) if s == "continuation" => (false, true),
            Some(v) => {
                errors.push(self.invalid(
                    "nonlinear.lco",
                    v,
                    "expected true (time simulation), false or \"continuation\" (periodic orbits)",
                ));
                (false, false)
            }
        };
        if (lco || continued) && model != NonlinearModel::Coupled {
            errors.push(self.invalid(
                "nonlinear.lco",
                if continued {
                    "\"continuation\""
                } else {
                    "true"
                },
                "limit cycles use the coupled model: set model = \"coupled\"",
            ));
        }
        let continuation = if continued {
            let c = ContinuationSpec::default();
            let orbits = n.continuation_orbits.unwrap_or(c.orbits as i64);
            if !(3..=1000).contains(&orbits) {
                errors.push(self.invalid(
                    "nonlinear.continuation_orbits",
                    orbits,
                    "must lie in 3..=1000",
                ));
            }
            let step = n.continuation_step.unwrap_or(c.step);
            if !(step.is_finite() && step > 0.0 && step <= 1.0) {
                errors.push(self.invalid(
                    "nonlinear.continuation_step",
                    step,
                    "must lie in (0, 1] (arclength in q_lead/h, T/T0, p/p_c)",
                ));
            }
            let quasi_static_axisymmetric = match n.continuation_axisymmetric.as_deref() {
                None | Some("dynamic") => false,
                Some("quasi-static") => true,
                Some(v) => {
                    errors.push(self.invalid(
                        "nonlinear.continuation_axisymmetric",
                        format!("{v:?}"),
                        "expected \"dynamic\" or \"quasi-static\"",
                    ));
                    false
                }
            };
            let shooting = match n.periodic_solver.as_deref() {
                None | Some("harmonic-balance") => false,
                Some("shooting") => true,
                Some(v) => {
                    errors.push(self.invalid(
                        "nonlinear.periodic_solver",
                        format!("{v:?}"),
                        "expected \"harmonic-balance\" or \"shooting\"",
                    ));
                    false
                }
            };
            let companions = n.companions.unwrap_or(c.companions);
            let waves = match &n.waves {
                None if companions => WaveSet::BOTH,
                None => WaveSet::STANDING,
                Some(v) => self.waves(v)?,
            };
            if waves.travelling && !companions {
                return Err(self.invalid(
                    "nonlinear.waves",
                    n.waves
                        .as_ref()
                        .map_or("[\"travelling\"]".into(), |v| v.to_string()),
                    "travelling waves need the companions sin nθ (companions = true)",
                ));
            }
            if companions && shooting {
                return Err(self.invalid(
                    "nonlinear.periodic_solver",
                    "\"shooting\"",
                    "the companions' multipliers of a standing wave are taken on its Fourier \
                     series: use \"harmonic-balance\", or companions = false",
                ));
            }
            Some(ContinuationSpec {
                orbits: orbits.max(0) as usize,
                step,
                quasi_static_axisymmetric,
                shooting,
                companions,
                waves,
            })
        } else {
            for (key, given) in [
                (
                    "nonlinear.continuation_orbits",
                    n.continuation_orbits.map(|v| v.to_string()),
                ),
                (
                    "nonlinear.continuation_step",
                    n.continuation_step.map(|v| v.to_string()),
                ),
                (
                    "nonlinear.continuation_axisymmetric",
                    n.continuation_axisymmetric
                        .as_ref()
                        .map(|v| format!("{v:?}")),
                ),
                (
                    "nonlinear.periodic_solver",
                    n.periodic_solver.as_ref().map(|v| format!("{v:?}")),
                ),
                ("nonlinear.waves", n.waves.as_ref().map(|v| v.to_string())),
                ("nonlinear.companions", n.companions.map(|v| v.to_string())),
            ] {
                if let Some(v) = given {
                    errors.push(self.invalid(key, v, "only with lco = \"continuation\""));
                }
            }
            None
        };
        // Limit cycles are bounded by the structure's geometric nonlinearity
        // Donnell unless said otherwise; linear for everything else.
        let structure = match &n.structure {
            None if lco || continued => crate::nonlinear::StructureModel::Donnell,
            None => crate::nonlinear::StructureModel::Linear,
            Some(v) => v.parse().unwrap_or_else(|_| {
                errors.push(self.invalid(
                    "nonlinear.structure",
                    format!("{v:?}"),
                    "expected \"linear\", \"donnell\" or \"sanders-koiter\"",
                ));
                crate::nonlinear::StructureModel::Linear
            }),
        };
        if structure != crate::nonlinear::StructureModel::Linear && model != NonlinearModel::Coupled
        {
            errors.push(self.invalid(
                "nonlinear.structure",
                format!("{:?}", structure.as_str()),
                "a nonlinear structure uses the coupled model: set model = \"coupled\"",
            ));
        }
        let mut family = |key: &str, given: Option<i64>| match given {
            None => None,
            Some(a) if (1..=50).contains(&a) => Some(a as usize),
            Some(a) => {
                errors.push(self.invalid(key, a, "must lie in 1..=50"));
                None
            }
        };
        let axisymmetric_modes = family("nonlinear.axisymmetric_modes", n.axisymmetric_modes);
        let double_modes = family("nonlinear.double_modes", n.double_modes);
        // Frequency–amplitude points start quasi-statically with a nonlinear
        // structure; limit cycles start from the lead mode (a disturbance, or
        // the Hopf eigenvector) whatever `start` says.
        let frequency_runs = !lco && !continued;
        let start = match n.start.as_deref() {
            None if frequency_runs => crate::nonlinear::default_start(structure),
            None => crate::nonlinear::Start::LeadOnly,
            Some("lead-only") => crate::nonlinear::Start::LeadOnly,
            Some("quasi-static") => crate::nonlinear::Start::QuasiStatic,
            Some(v) => {
                errors.push(self.invalid(
                    "nonlinear.start",
                    format!("{v:?}"),
                    "expected \"lead-only\" or \"quasi-static\"",
                ));
                crate::nonlinear::Start::LeadOnly
            }
        };
        let steps = n.steps_per_period.unwrap_or(if frequency_runs {
            crate::nonlinear::default_steps_per_period(structure, start) as i64
        } else {
            crate::nonlinear::limit_cycle_steps_per_period(structure) as i64
        });
        if !(100..=100_000).contains(&steps) {
            errors.push(self.invalid(
                "nonlinear.steps_per_period",
                steps,
                "must lie in 100..=100000 (RK4 needs at least 100 steps per shortest period)",
            ));
        }
        none_of(self.file, errors)?;
        Ok(NonlinearOptions {
            model,
            lco,
            axial_modes: axial_modes as usize,
            steps_per_period: steps as usize,
            structure,
            axisymmetric_modes,
            double_modes,
            start,
            continuation,
        })
    }

    fn grid(&self, g: &GridSection, analysis: Analysis, lco: bool) -> Result<Grid, StudyError> {
        let zero = || RawAxis::Values(vec![0.0]);
        let mut errors = Vec::new();
        let n = self.axis("grid.n", &g.n).and_then(|n| {
            self.check_values(&n, "grid.n", |x| {
                (x.fract() == 0.0 && (0.0..=MAX_N).contains(&x))
                    .then_some(())
                    .ok_or_else(|| format!("must be an integer in 0..={MAX_N}"))
            })
            .map(|()| n)
        });
        let n = keep(&mut errors, n);
        let pm = keep(
            &mut errors,
            self.axis("grid.pm", g.pm.as_ref().unwrap_or(&zero())),
        );
        let px = keep(
            &mut errors,
            self.axis("grid.px", g.px.as_ref().unwrap_or(&zero())),
        );

        let used = |key: GridKey,
                    raw: &Option<RawAxis>,
                    required: bool|
         -> Result<Option<Axis>, StudyError> {
            let name = format!("grid.{}", key.name());
            match raw {
                None if required => Err(self.invalid(
                    &name,
                    "(missing)",
                    format!("analysis '{analysis}' needs this grid key"),
                )),
                None => Ok(None),
                Some(raw) if !analysis.uses(key) => {
                    // Unused keys may be given with one value (SPEC §3).
                    let a = self.axis(&name, raw)?;
                    if a.len() > 1 {
                        return Err(self.invalid(
                            &name,
                            a.describe(),
                            format!(
                                "analysis '{analysis}' does not use {}: give at most one value",
                                key.name()
                            ),
                        ));
                    }
                    Ok(None)
                }
                Some(raw) => Ok(Some(self.axis(&name, raw)?)),
            }
        };
        let mach = keep(
            &mut errors,
            used(GridKey::Mach, &g.mach, analysis.uses(GridKey::Mach)),
        );
        let p_inf = keep(&mut errors, used(GridKey::PInf, &g.p_inf, false));
        // Limit-cycle jobs start from a default disturbance: amplitude optional.
        let amplitude = keep(
            &mut errors,
            used(
                GridKey::Amplitude,
                &g.amplitude,
                analysis.uses(GridKey::Amplitude) && !lco,
            ),
        );

        if let Some(Some(m)) = &mach {
            let check = self.check_values(m, "grid.mach", |x| {
                (x > 1.0)
                    .then_some(())
                    .ok_or_else(|| "must be > 1 (piston theory is a supersonic theory)".to_string())
            });
            keep(&mut errors, check);
        }
        if let Some(Some(p)) = &p_inf {
            // p∞ = 0: free vibration (backbones of the nonlinear structure).
            let check = self.check_values(p, "grid.p_inf", |x| {
                (x > 0.0 || (x == 0.0 && !lco))
                    .then_some(())
                    .ok_or_else(|| "must be > 0 (≥ 0 for frequency–amplitude jobs)".to_string())
            });
            keep(&mut errors, check);
        }
        if let Some(Some(a)) = &amplitude {
            let check = self.check_values(a, "grid.amplitude", |x| {
                (x > 0.0)
                    .then_some(())
                    .ok_or_else(|| "must be > 0 (A/h)".to_string())
            });
            keep(&mut errors, check);
        }
        none_of(self.file, errors)?;
        Ok(Grid {
            n: n.expect("checked"),
            pm: pm.expect("checked"),
            px: px.expect("checked"),
            mach: mach.expect("checked"),
            p_inf: p_inf.expect("checked"),
            amplitude: amplitude.expect("checked"),
        })
    }

    /// Turns a raw axis into a lazy one: non-empty, finite, not inverted,
    /// no repeated value (a repeated value would repeat a job id).
    fn axis(&self, key: &str, raw: &RawAxis) -> Result<Axis, StudyError> {
        match *raw {
            RawAxis::Values(ref v) => {
                if v.is_empty() {
                    return Err(self.invalid(key, "[]", "empty list: give at least one value"));
                }
                if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                    return Err(self.invalid(key, x, "values must be finite"));
                }
                let mut sorted = v.clone();
                sorted.sort_by(f64::total_cmp);
                if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
                    return Err(self.invalid(key, w[0], "value repeated in the list"));
                }
                Ok(Axis::List(v.clone()))
            }
            RawAxis::Step { from, to, step } => {
                let shown = format!("{{ from = {from}, to = {to}, step = {step} }}");
                if !(from.is_finite() && to.is_finite() && step.is_finite()) {
                    return Err(self.invalid(key, shown, "from, to and step must be finite"));
                }
                if step <= 0.0 {
                    return Err(self.invalid(key, shown, "step must be > 0"));
                }
                if to < from {
                    return Err(self.invalid(key, shown, "inverted range: to < from"));
                }
                // A relative tolerance keeps `to` in when (to − from)/step is an
                // integer up to rounding (0.1 steps).
                let k = ((to - from) / step * (1.0 + 1e-12) + 1e-9).floor();
                if k >= u64::MAX as f64 / 2.0 {
                    return Err(self.invalid(key, shown, "range has too many values"));
                }
                let count = k as u64 + 1;
                let last_step = from + k * step;
                let last = if (last_step - to).abs() <= 1e-9 * step.abs().max(to.abs()) {
                    to
                } else {
                    last_step
                };
                Ok(Axis::Linear {
                    from,
                    step,
                    count,
                    last,
                })
            }
            RawAxis::Count { from, to, count } => {
                let shown = format!("{{ from = {from}, to = {to}, count = {count} }}");
                if !(from.is_finite() && to.is_finite()) {
                    return Err(self.invalid(key, shown, "from and to must be finite"));
                }
                if count < 1 {
                    return Err(self.invalid(key, shown, "empty range: count must be >= 1"));
                }
                if to < from {
                    return Err(self.invalid(key, shown, "inverted range: to < from"));
                }
                if count == 1 && to != from {
                    return Err(self.invalid(key, shown, "count = 1 needs from = to"));
                }
                if count > 1 && to == from {
                    return Err(self.invalid(
                        key,
                        shown,
                        "from = to with count > 1 repeats one value",
                    ));
                }
                let step = if count > 1 {
                    (to - from) / (count - 1) as f64
                } else {
                    0.0
                };
                Ok(Axis::Linear {
                    from,
                    step,
                    count: count as u64,
                    last: to,
                })
            }
        }
    }

    /// Checks every value of a list, and the end points and step of a range
    /// (a range's values lie between its ends; for n the step must be whole).
    fn check_values(
        &self,
        axis: &Axis,
        key: &str,
        check: impl Fn(f64) -> Result<(), String>,
    ) -> Result<(), StudyError> {
        let probe: Vec<f64> = match axis {
            Axis::List(_) => axis.values().collect(),
            Axis::Linear { from, step, .. } => {
                if key == "grid.n" && step.fract() != 0.0 {
                    return Err(self.invalid(
                        key,
                        axis.describe(),
                        "n must be an integer: the step must be whole",
                    ));
                }
                vec![*from, axis.last()]
            }
        };
        for x in probe {
            check(x).map_err(|reason| self.invalid(key, x, reason))?;
        }
        Ok(())
    }
}

/// The most mistakes one study file reports (the rest follow once these are fixed).
const MAX_REPORTED: usize = 20;

/// The text with the unknown key of `e` blanked out (its line, or a whole
/// unknown `[section]`), so that parsing again finds the next mistake; `None`
/// when `e` is another kind of error, or its key is not the start of a line
/// (an unknown key inside an inline table: blanking the line would hide the
/// key that holds it). Blanked lines keep their length and newline, so
/// later messages keep their line and column.
fn set_aside_unknown_key(e: &toml::de::Error, text: &str) -> Option<String> {
    let name = e
        .message()
        .strip_prefix("unknown field `")?
        .split('`')
        .next()?
        .to_string();
    let start = e.span()?.start.min(text.len());
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line = text[line_start..line_end].trim_start();
    let is_header =
        line.starts_with('[') && line.trim_start_matches('[').trim_start().starts_with(&name);
    let is_key = line
        .strip_prefix(&name)
        .is_some_and(|rest| rest.trim_start().starts_with(['=', '.']));
    let end = if is_header {
        // The section and its keys, up to the next header.
        let mut end = line_end;
        while end < text.len() {
            let next = text[end + 1..]
                .find('\n')
                .map_or(text.len(), |i| end + 1 + i);
            if text[end + 1..next].trim_start().starts_with('[') {
                break;
            }
            end = next;
        }
        end
    } else if is_key {
        line_end
    } else {
        return None;
    };
    let blank: String = text[line_start..end]
        .chars()
        .map(|c| if c == '\n' { '\n' } else { ' ' })
        .collect();
    Some(format!("{}{blank}{}", &text[..line_start], &text[end..]))
}

/// Turns a TOML/serde error into one that names the key, found from the
/// error's span in the text.
/// A required key that is missing is named in full (`shell.E`, `analysis`,
/// `grid.n.to`): serde's span is the table that lacks it.
fn parse_error(e: toml::de::Error, text: &str, file: &str) -> StudyError {
    let message = e.message().trim().to_string();
    let missing = message
        .strip_prefix("missing field `")
        .and_then(|m| m.strip_suffix('`'))
        .map(str::to_string);
    let (key, line, column) = match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            let key = match &missing {
                Some(field) => Some(match table_at(text, span.start) {
                    Some(table) => format!("{table}.{field}"),
                    None => field.clone(),
                }),
                None => key_at(text, span.start),
            };
            (key, Some(line), Some(column))
        }
        None => (missing.clone(), None, None),
    };
    StudyError::Parse {
        file: file.to_string(),
        key,
        message: match missing {
            Some(_) => "required, and missing (every key: docs/study-file.md)".to_string(),
            None => message,
        },
        line,
        column,
    }
}

/// The dotted name of the table that starts at a byte offset: a `[section]`
/// header, or an inline table `key = { ... }`; `None` for the document root.
fn table_at(text: &str, offset: usize) -> Option<String> {
    let rest = &text[offset.min(text.len())..];
    if rest.starts_with('[') || rest.starts_with('{') {
        key_at(text, offset)
    } else {
        None
    }
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// Best-effort dotted key (`shell.h`, `grid.n.to`) at a byte offset: the
/// last `[table]` header before it, the key of its line, and for an inline
/// table the inner key before the offset.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = &text[line_start..line_end];
    let col = offset - line_start;

    let section = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());

    let trimmed = line.trim_start();
    if trimmed.starts_with('[') {
        return Some(
            trimmed
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string(),
        );
    }
    let mut parts: Vec<String> = section.into_iter().collect();
    let eq = line.find('=');
    match eq {
        Some(eq) if col > eq => {
            parts.push(clean_key(&line[..eq]));
            let before = &line[..col];
            if let Some(brace) = before.rfind('{')
                && let Some(inner_eq) = before.rfind('=')
                && inner_eq > brace
            {
                let seg = &before[..inner_eq];
                let start = seg.rfind([',', '{']).map_or(0, |i| i + 1);
                parts.push(clean_key(&seg[start..]));
            }
        }
        _ => {
            // The span is on the key itself (unknown field) or on a line
            // without `=`: take the identifier at the offset, if any.
            let rest = &line[col..];
            let ident: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '-')
                .collect();
            if !ident.is_empty() {
                parts.push(ident);
            } else if let Some(eq) = eq {
                parts.push(clean_key(&line[..eq]));
            }
        }
    }
    (!parts.is_empty()).then(|| parts.join("."))
}

fn clean_key(s: &str) -> String {
    s.trim().trim_matches('"').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) const MODES: &str = r#"
name = "t"
analysis = "modes"

[shell]
E = 16.0e6
nu = 0.35
h = 0.004
L = 15.4
R = 8.0
rho = 0.000833
ends = ["simply-supported", "simply-supported"]
elements = 4

[grid]
n = { from = 2, to = 5, step = 1 }
pm = [0.0, 0.5]
px = [0]
"#;

    fn err(text: &str) -> String {
        Study::from_toml(text, "t.toml").unwrap_err().to_string()
    }

    #[test]
    fn parses_modes_study() {
        let s = Study::from_toml(MODES, "t.toml").unwrap();
        assert_eq!(s.analysis, Analysis::Modes);
        assert_eq!(s.grid.n.len(), 4);
        assert_eq!(s.grid.n.last(), 5.0);
        assert_eq!(s.job_count(), 8);
        assert!(s.grid.mach.is_none());
        assert_eq!(s.elements, MeshChoice::Elements(4));
    }

    #[test]
    fn ranges_expand_exactly() {
        let v = Validator { file: "t" };
        let a = v
            .axis(
                "k",
                &RawAxis::Step {
                    from: 0.0,
                    to: 1.0,
                    step: 0.1,
                },
            )
            .unwrap();
        assert_eq!(a.len(), 11);
        assert_eq!(a.last(), 1.0);
        let a = v
            .axis(
                "k",
                &RawAxis::Count {
                    from: 0.1,
                    to: 2.0,
                    count: 20,
                },
            )
            .unwrap();
        assert_eq!(a.len(), 20);
        assert_eq!(a.first(), 0.1);
        assert_eq!(a.last(), 2.0);
        let a = v
            .axis(
                "k",
                &RawAxis::Step {
                    from: 1.0,
                    to: 40.0,
                    step: 1.0,
                },
            )
            .unwrap();
        assert_eq!(a.len(), 40);
    }

    #[test]
    fn bad_inputs_name_the_key() {
        let cases: &[(&str, &str, &str)] = &[
            ("h = 0.004", "h = -0.004", "shell.h"),
            ("h = 0.004", "h = \"thin\"", "shell.h"),
            ("nu = 0.35", "nu = 0.5", "shell.nu"),
            ("nu = 0.35", "nu = 0.0", "shell.nu"),
            ("elements = 4", "elements = 0", "too few elements"),
            ("elements = 4", "elements = 2.5", "shell.elements"),
            ("rho = 0.000833", "rho = 0.000833\ncolour = 3", "colour"),
            ("[grid]", "[grid]\nfoo = [1]", "foo"),
            (
                "\"simply-supported\", \"simply",
                "\"pinned\", \"simply",
                "pinned",
            ),
            (
                "\"simply-supported\", \"simply",
                "\"pinned\", \"simply",
                "shell.ends[0]",
            ),
            (
                "n = { from = 2, to = 5, step = 1 }",
                "n = { from = 5, to = 2, step = 1 }",
                "inverted",
            ),
            ("n = { from = 2, to = 5, step = 1 }", "n = []", "grid.n"),
            (
                "n = { from = 2, to = 5, step = 1 }",
                "n = { from = 2, to = 5, count = 0 }",
                "grid.n",
            ),
            (
                "n = { from = 2, to = 5, step = 1 }",
                "n = { from = 2, to = 5, step = 0 }",
                "step must be > 0",
            ),
            ("n = { from = 2, to = 5, step = 1 }", "n = [1.5]", "grid.n"),
            (
                "n = { from = 2, to = 5, step = 1 }",
                "n = { from = 2, to = \"x\", step = 1 }",
                "grid.n.to",
            ),
            (
                "n = { from = 2, to = 5, step = 1 }",
                "n = { from = 2, upto = 5, step = 1 }",
                "upto",
            ),
            ("pm = [0.0, 0.5]", "pm = [0.0, 0.0]", "grid.pm"),
            ("px = [0]", "px = [0]\nmach = [2.0, 3.0]", "grid.mach"),
            (
                "analysis = \"modes\"",
                "analysis = \"buckling\"",
                "analysis",
            ),
        ];
        for (from, to, needle) in cases {
            assert!(MODES.contains(from), "{from}");
            let text = MODES.replacen(from, to, 1);
            let msg = err(&text);
            assert!(
                msg.contains(needle),
                "case {to:?}: message {msg:?} lacks {needle:?}"
            );
        }
    }

    #[test]
    fn flutter_needs_flow_and_supersonic_mach() {
        let base = MODES.replace("\"modes\"", "\"flutter\"");
        let msg = err(&format!("{base}mach = [3.0]\n"));
        assert!(msg.contains("flow"), "{msg}");
        let with_flow = base.replace("[grid]", "[flow]\na_inf = 8400.0\n\n[grid]");
        let msg = err(&format!("{with_flow}mach = [0.8]\n"));
        assert!(msg.contains("grid.mach") && msg.contains("0.8"), "{msg}");
        let msg = err(&with_flow);
        assert!(msg.contains("grid.mach"), "{msg}");
        let s = Study::from_toml(&format!("{with_flow}mach = 3\n"), "t").unwrap();
        assert_eq!(s.job_count(), 8);
        assert_eq!(s.flutter, FlutterOptions::default());
    }

    #[test]
    fn key_at_finds_dotted_keys() {
        let t = "a = 1\n[shell]\nh = \"x\"\n[grid]\nn = { from = 1, to = \"y\" }\n";
        assert_eq!(
            key_at(t, t.find("\"x\"").unwrap()).as_deref(),
            Some("shell.h")
        );
        assert_eq!(
            key_at(t, t.find("\"y\"").unwrap()).as_deref(),
            Some("grid.n.to")
        );
        assert_eq!(key_at(t, 4).as_deref(), Some("a"));
    }

    #[test]
    fn physics_key_ignores_name_and_unused_sections() {
        let a = Study::from_toml(MODES, "t").unwrap();
        let b = Study::from_toml(
            &MODES
                .replace("name = \"t\"", "name = \"other\"")
                .replace("[grid]", "[nonlinear]\nmodel = \"coupled\"\n\n[grid]"),
            "t",
        )
        .unwrap();
        assert_eq!(a.physics_key(), b.physics_key());
        let c = Study::from_toml(&MODES.replace("elements = 4", "elements = 5"), "t").unwrap();
        assert_ne!(a.physics_key(), c.physics_key());
    }
}
