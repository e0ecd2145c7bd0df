//! The Python module `shellflutter` (native part `shellflutter._shellflutter`):
//! the analyses of the study engine, called one job at a time, and
//! `run_study` / `read_results` over study and result files.
//!
//! Every call goes through the study file's own checks: the keyword
//! arguments become the TOML sections a study file would hold
//! (`[shell]`, `[flow]`, `[grid]`, `[flutter]`, `[nonlinear]`), which
//! `Study::from_toml` validates, so that bad input raises `ValueError` with
//! the command line's message (key and value named). The validated study's
//! one job then goes to the same entry point of `study::analysis` that the
//! runner calls: a result equals the record `shellflutter run` writes for
//! that job, to the last digit.
//!
//! Every analysis runs with the GIL released. `modes` and `flutter`
//! (milliseconds to tenths of a second) run on the calling thread, and a
//! Ctrl-C during one raises `KeyboardInterrupt` as it returns. The nonlinear
//! analyses and `run_study` (seconds to hours) run on a worker thread; the
//! caller waits in slices of 50 ms and checks for signals between them, so
//! that Ctrl-C raises `KeyboardInterrupt` at once (an abandoned analysis
//! finishes on its worker and is dropped; `run_study` instead stops the run
//! the way the command line's SIGINT does, and returns once it has written
//! out and released its lock).

use std::path::PathBuf;
use std::sync::mpsc::{RecvTimeoutError, sync_channel};
use std::time::Duration;

use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use shellflutter::study::analysis::branch::ContinuedBranch;
use shellflutter::study::analysis::flutter::FlutterOnset;
use shellflutter::study::analysis::frequency::FrequencyPoint;
use shellflutter::study::analysis::modes::Modes;
use shellflutter::study::analysis::nonlinear::NonlinearSettings;
use shellflutter::study::analysis::{self, AnalysisError, Conditions, OnMesh, ShellModel};
use shellflutter::study::interrupt::Interrupt;
use shellflutter::study::results::{RecordText, read_results_as};
use shellflutter::study::runner::{self, RunOptions};
use shellflutter::study::{Job, Outcome, Plan, Record, Shard, Study, StudyError};

pyo3::create_exception!(
    shellflutter,
    AnalysisFailed,
    PyRuntimeError,
    "An analysis that ran but gave no result (a buckled shell, no Hopf point, a corrector \
     that did not converge): the message an error record would hold."
);

/// How often a waiting call checks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// A study error as Python sees it: a file that cannot be read or written
/// is an `OSError` (with its errno: `FileNotFoundError` for a missing one),
/// other bad input a `ValueError`, the rest (a lock held by another run, an
/// output replaced while written) a `RuntimeError`; the message is the
/// command line's.
fn study_error(e: StudyError) -> PyErr {
    let message = e.to_string();
    match &e {
        StudyError::ReadStudy { source, .. }
        | StudyError::Io { source, .. }
        | StudyError::Write { source, .. } => match source.raw_os_error() {
            Some(errno) => PyOSError::new_err((errno, message)),
            None => PyOSError::new_err(message),
        },
        e if e.is_bad_input() => PyValueError::new_err(message),
        _ => PyRuntimeError::new_err(message),
    }
}

fn analysis_error(e: AnalysisError) -> PyErr {
    match e {
        AnalysisError::Kernel(shellflutter::Error::InvalidInput { .. }) => {
            PyValueError::new_err(e.to_string())
        }
        e => AnalysisFailed::new_err(e.to_string()),
    }
}

/// A Python keyword value as the TOML value a study file would hold.
fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        Ok(toml::Value::Boolean(v.extract()?))
    } else if let Some(i) = as_integer(v)? {
        whole_number(key, &i).map(toml::Value::Integer)
    } else if v.is_instance_of::<PyFloat>() {
        Ok(toml::Value::Float(v.extract()?))
    } else if v.is_instance_of::<PyString>() {
        Ok(toml::Value::String(v.extract()?))
    } else if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        v.try_iter()?
            .map(|item| toml_value(key, &item?))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array)
    } else if let Ok(x) = v.extract::<f64>() {
        // numpy scalars and other numbers.
        Ok(toml::Value::Float(x))
    } else {
        Err(PyValueError::new_err(format!(
            "{key} = {}: expected a number, a string, a bool or a list of them",
            v.repr()?
        )))
    }
}

/// The Python int a value stands for: an int, or anything integral that
/// says so through `__index__` (numpy integers, 0-d integer arrays); `None`
/// for everything else (floats, 0-d float arrays, strings, lists).
fn as_integer<'py>(v: &Bound<'py, PyAny>) -> PyResult<Option<Bound<'py, PyAny>>> {
    if v.is_instance_of::<PyInt>() {
        return Ok(Some(v.clone()));
    }
    if v.is_instance_of::<PyFloat>() || !v.hasattr("__index__")? {
        return Ok(None);
    }
    // A 0-d float array has `__index__` and refuses it (TypeError).
    Ok(v.call_method0("__index__")
        .ok()
        .filter(|i| i.is_instance_of::<PyInt>()))
}

/// A Python int as a study file's whole number (64 bits), or a ValueError
/// naming the key (never an OverflowError).
fn whole_number(key: &str, i: &Bound<'_, PyAny>) -> PyResult<i64> {
    i.extract::<i64>().map_err(|_| {
        let text = i.str().map(|s| s.to_string()).unwrap_or_default();
        let shown = if text.len() > 24 {
            format!(
                "{}... ({} digits)",
                &text[..12],
                text.trim_start_matches('-').len()
            )
        } else {
            text
        };
        PyValueError::new_err(format!(
            "{key} = {shown}: out of range (a whole number from -2^63 to 2^63 - 1)"
        ))
    })
}

/// `threads`: as the command line's `--threads`, 1..=4096.
fn threads_arg(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    let bad = |shown: String| {
        PyValueError::new_err(format!(
            "threads = {shown}: expected a whole number of worker threads in 1..=4096"
        ))
    };
    if v.is_instance_of::<PyBool>() {
        return Err(bad(v.repr()?.to_string()));
    }
    let Some(i) = as_integer(v)? else {
        return Err(bad(v.repr()?.to_string()));
    };
    match i.extract::<i64>() {
        Ok(t) if (1..=4096).contains(&t) => Ok(Some(t as usize)),
        _ => Err(bad(i.str()?.to_string())),
    }
}

/// A TOML section built from keyword arguments; `None` values are left out
/// (the study file's default).
#[derive(Clone, Default)]
struct Section(toml::Table);

impl Section {
    fn put(&mut self, key: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        if let Some(v) = v.filter(|v| !v.is_none()) {
            self.0.insert(key.to_string(), toml_value(key, v)?);
        }
        Ok(())
    }

    fn set(&mut self, key: &str, v: impl Into<toml::Value>) {
        self.0.insert(key.to_string(), v.into());
    }
}

/// The study of one job, validated by the study file's checks; `call` names
/// the Python call in the messages (where the command line names the file).
fn one_job_study(
    call: &str,
    analysis: &str,
    sections: &[(&str, &Section)],
) -> PyResult<(Study, Job)> {
    let mut doc = toml::Table::new();
    doc.insert("name".into(), "python".into());
    doc.insert("analysis".into(), analysis.into());
    for (name, s) in sections {
        doc.insert(name.to_string(), toml::Value::Table(s.0.clone()));
    }
    // The table itself is validated; only a value of the wrong type goes
    // through the text, whose parse error names the key.
    let study = match Study::from_table(doc.clone(), call) {
        Some(study) => study,
        None => {
            let text = toml::to_string(&doc).map_err(|e| PyValueError::new_err(e.to_string()))?;
            Study::from_toml(&text, call)
        }
    }
    .map_err(|e| study_error(without_location(e)))?;
    let job = Plan::new(&study, call).map_err(study_error)?.job(0);
    Ok((study, job))
}

/// A parse error without its line and column: they would point into the
/// study text built from the keywords, which the caller never sees.
fn without_location(e: StudyError) -> StudyError {
    match e {
        StudyError::Parse {
            file, key, message, ..
        } => StudyError::Parse {
            file,
            key,
            message,
            line: None,
            column: None,
        },
        e => e,
    }
}

/// Runs a short analysis (modes, flutter: milliseconds to tenths of a
/// second) on the calling thread with the GIL released; a Ctrl-C during it
/// raises `KeyboardInterrupt` as it returns. A handoff to a worker would cost
/// tens of microseconds a call, more than 5 % of a small modes job.
fn detached<T: Send>(py: Python<'_>, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    let r = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)));
    py.check_signals()?;
    r.map_err(|panic| {
        AnalysisFailed::new_err(AnalysisError::from_panic(panic.as_ref()).to_string())
    })
}

/// Runs `work` on a worker thread while the caller waits without the GIL,
/// checking for signals every [`SIGNAL_POLL`].
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = sync_channel(1);
    rayon::spawn(move || {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
        let _ = tx.send(r);
    });
    let mut rx = rx;
    loop {
        // The receiver goes to the GIL-free wait and back (a `&Receiver` is
        // not `Send`).
        let (got, back) = py.detach(move || (rx.recv_timeout(SIGNAL_POLL), rx));
        rx = back;
        match got {
            Ok(Ok(v)) => return Ok(v),
            Ok(Err(panic)) => {
                return Err(AnalysisFailed::new_err(
                    AnalysisError::from_panic(panic.as_ref()).to_string(),
                ));
            }
            Err(RecvTimeoutError::Timeout) => py.check_signals()?,
            Err(RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "the analysis thread ended without a result",
                ));
            }
        }
    }
}

/// The record of a successful analysis of the study's one job.
fn record_of<T>(study: &Study, job: &Job, r: OnMesh<T>, wrap: impl FnOnce(T) -> Outcome) -> Record {
    Record {
        mesh: Some(r.mesh),
        ..Record::of(study, job, wrap(r.result))
    }
}

/// A record's fields as a Python dict (its JSON, read by `json.loads`).
fn record_dict<'py>(py: Python<'py>, r: &Record) -> PyResult<Bound<'py, PyAny>> {
    let text = String::from_utf8(r.to_json()).expect("JSON is UTF-8");
    py.import("json")?.call_method1("loads", (text,))
}

fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    v.to_vec().into_pyarray(py)
}

// ---------------------------------------------------------------------------
// Shell and Flow

/// A thin circular cylindrical shell: the study file's `[shell]` section.
///
/// Keywords as in the study file: E, nu, h, L, R, rho (consistent units),
/// ends (two of "clamped", "simply-supported", "free": x = 0, x = L),
/// elements (a whole number of equal elements, or "auto": the engine
/// refines until the reported quantities converge to mesh_tolerance,
/// default 1e-4), damping_ratio (modal viscous ζ: one number, or a list per
/// mode). Raises ValueError with the command line's message.
#[pyclass(frozen, module = "shellflutter", name = "Shell")]
struct PyShell {
    section: Section,
    model: ShellModel,
}

#[pymethods]
impl PyShell {
    #[new]
    #[pyo3(signature = (E, nu, h, L, R, rho, ends = None, elements = None, mesh_tolerance = None, damping_ratio = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        E: &Bound<'_, PyAny>,
        nu: &Bound<'_, PyAny>,
        h: &Bound<'_, PyAny>,
        L: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
        rho: &Bound<'_, PyAny>,
        ends: Option<&Bound<'_, PyAny>>,
        elements: Option<&Bound<'_, PyAny>>,
        mesh_tolerance: Option<&Bound<'_, PyAny>>,
        damping_ratio: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut s = Section::default();
        for (key, v) in [
            ("E", E),
            ("nu", nu),
            ("h", h),
            ("L", L),
            ("R", R),
            ("rho", rho),
        ] {
            s.put(key, Some(v))?;
        }
        match ends {
            Some(e) if !e.is_none() => s.put("ends", Some(e))?,
            _ => s.set(
                "ends",
                toml::Value::Array(vec!["simply-supported".into(), "simply-supported".into()]),
            ),
        }
        match elements {
            Some(e) if !e.is_none() => s.put("elements", Some(e))?,
            _ => s.set("elements", "auto"),
        }
        s.put("mesh_tolerance", mesh_tolerance)?;
        s.put("damping_ratio", damping_ratio)?;
        let mut grid = Section::default();
        grid.set("n", toml::Value::Array(vec![0.into()]));
        let (study, _) = one_job_study(
            "shellflutter.Shell",
            "modes",
            &[("shell", &s), ("grid", &grid)],
        )?;
        Ok(Self {
            section: s,
            model: ShellModel::of(&study),
        })
    }

    /// The `[shell]` section as a dict of the keys given (and the defaults of
    /// ends and elements).
    #[getter]
    fn section<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        toml_dict(py, &self.section.0)
    }

    #[getter]
    fn elements(&self) -> String {
        self.model.elements.to_string()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let order = [
            "E",
            "nu",
            "h",
            "L",
            "R",
            "rho",
            "ends",
            "elements",
            "mesh_tolerance",
            "damping_ratio",
        ];
        section_repr(py, "Shell", &order, &self.section)
    }
}

/// `Name(key=value, ...)` of a section's keys, values in Python's repr (a
/// list of ends as a tuple, as given).
fn section_repr(py: Python<'_>, name: &str, order: &[&str], section: &Section) -> PyResult<String> {
    let dict = toml_dict(py, &section.0)?;
    let dict = dict.cast::<PyDict>()?;
    let mut keys = Vec::new();
    for k in order {
        let Some(v) = dict.get_item(k)? else { continue };
        let v = match v.cast::<PyList>() {
            Ok(list) => list.to_tuple().into_any(),
            Err(_) => v,
        };
        keys.push(format!("{k}={}", v.repr()?));
    }
    Ok(format!("{name}({})", keys.join(", ")))
}

fn toml_dict<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_string(t).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (json,))
}

/// Supersonic flow and piston theory: the study file's `[flow]` section.
///
/// a_inf (free-stream speed of sound), gamma (default 1.4), piston_order
/// (1 or 3, default 3), piston_model ("classical", default, or "modified").
/// The Mach number is a condition of each analysis call.
#[pyclass(frozen, module = "shellflutter", name = "Flow")]
struct PyFlow {
    section: Section,
}

#[pymethods]
impl PyFlow {
    #[new]
    #[pyo3(signature = (a_inf, gamma = None, piston_order = None, piston_model = None))]
    fn new(
        a_inf: &Bound<'_, PyAny>,
        gamma: Option<&Bound<'_, PyAny>>,
        piston_order: Option<&Bound<'_, PyAny>>,
        piston_model: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut s = Section::default();
        s.put("a_inf", Some(a_inf))?;
        s.put("gamma", gamma)?;
        s.put("piston_order", piston_order)?;
        s.put("piston_model", piston_model)?;
        // Checked on the seed shell: the flow's own keys.
        let shell: toml::Table = toml::from_str(&shellflutter::samples::seed_shell_section(
            ["simply-supported", "simply-supported"],
            4,
        ))
        .expect("the seed shell section parses");
        let shell = Section(shell["shell"].as_table().cloned().unwrap_or_default());
        let mut grid = Section::default();
        grid.set("n", toml::Value::Array(vec![0.into()]));
        grid.set("mach", toml::Value::Array(vec![3.0.into()]));
        one_job_study(
            "shellflutter.Flow",
            "flutter",
            &[("shell", &shell), ("flow", &s), ("grid", &grid)],
        )?;
        Ok(Self { section: s })
    }

    /// The `[flow]` section as a dict of the keys given.
    #[getter]
    fn section<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        toml_dict(py, &self.section.0)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let order = ["a_inf", "gamma", "piston_order", "piston_model"];
        section_repr(py, "Flow", &order, &self.section)
    }
}

/// The `[grid]` of one job.
fn grid(
    n: &Bound<'_, PyAny>,
    pm: Option<&Bound<'_, PyAny>>,
    px: Option<&Bound<'_, PyAny>>,
    rest: &[(&str, Option<&Bound<'_, PyAny>>)],
) -> PyResult<Section> {
    let mut g = Section::default();
    let one = |v: &Bound<'_, PyAny>, key: &str| -> PyResult<toml::Value> {
        Ok(toml::Value::Array(vec![toml_value(key, v)?]))
    };
    g.set("n", one(n, "n")?);
    for (key, v) in [("pm", pm), ("px", px)].iter().chain(rest) {
        if let Some(v) = v.filter(|v| !v.is_none()) {
            g.set(key, one(v, key)?);
        }
    }
    Ok(g)
}

// ---------------------------------------------------------------------------
// Results

/// A result class: the record of one job (`record`, the job's conditions,
/// the mesh) and the analysis' own fields, given as `{ methods }`.
macro_rules! record_class {
    ($(#[doc = $doc:literal])* $name:ident, $py:literal, $variant:ident, $ty:ty, { $($methods:tt)* }) => {
        $(#[doc = $doc])*
        #[pyclass(frozen, module = "shellflutter", name = $py)]
        struct $name {
            record: Record,
        }

        impl $name {
            fn inner(&self) -> &$ty {
                match &self.record.outcome {
                    Outcome::$variant(x) => x,
                    _ => unreachable!("built from this analysis' outcome"),
                }
            }
        }

        #[pymethods]
        impl $name {
            /// The job's record as `shellflutter run` writes it (without `plan`
            /// and the line's seal): every field, by the record's names.
            #[getter]
            fn record<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                record_dict(py, &self.record)
            }
            #[getter]
            fn n(&self) -> usize {
                self.record.job.n
            }
            #[getter]
            fn pm(&self) -> f64 {
                self.record.job.pm
            }
            #[getter]
            fn px(&self) -> f64 {
                self.record.job.px
            }
            #[getter]
            fn mach(&self) -> Option<f64> {
                self.record.job.mach
            }
            /// Elements of the mesh the result was computed on.
            #[getter]
            fn elements_used(&self) -> Option<usize> {
                self.record.mesh.map(|m| m.elements)
            }
            /// Estimated relative error of the reported quantities under
            /// elements = "auto" (None on a fixed mesh).
            #[getter]
            fn mesh_error(&self) -> Option<f64> {
                self.record.mesh.and_then(|m| m.error)
            }
            fn __repr__(&self) -> String {
                let text = String::from_utf8(self.record.to_json()).unwrap_or_default();
                format!("{}({})", $py, text)
            }

            $($methods)*
        }
    };
}

record_class!(
    /// Natural frequencies of the prestressed shell at one wave number n (`sf.modes`).
    PyModes, "Modes", Modes, Modes, {
    /// The lowest natural frequencies (Hz), ascending.
    #[getter]
    fn freqs_hz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.inner().freqs_hz)
    }
    #[getter]
    fn converged(&self) -> bool {
        self.inner().converged()
    }
    #[getter]
    fn unconverged(&self) -> Vec<String> {
        self.inner().unconverged.clone()
    }
});

record_class!(
    /// Linear flutter onset of one (n, pm, px, mach) (`sf.flutter`).
    PyFlutter, "Flutter", Flutter, FlutterOnset, {
    /// Lowest p∞ of flutter; None when nothing flutters up to p_inf_max.
    #[getter]
    fn p_inf_crit(&self) -> Option<f64> {
        self.inner().p_inf_crit
    }
    #[getter]
    fn flutter_freq_hz(&self) -> Option<f64> {
        self.inner().flutter_freq_hz
    }
    #[getter]
    fn note(&self) -> Option<String> {
        self.inner().note.clone()
    }
    /// In-vacuo modes (1-based) taking part in the unstable eigenvector.
    #[getter]
    fn participating_modes(&self) -> Vec<usize> {
        self.inner().participating_modes.clone()
    }
    #[getter]
    fn basis_size(&self) -> usize {
        self.inner().basis_size
    }
    #[getter]
    fn check_basis_size(&self) -> Option<usize> {
        self.inner().check.map(|c| c.basis_size)
    }
    #[getter]
    fn check_p_inf_crit(&self) -> Option<f64> {
        self.inner().check.and_then(|c| c.p_inf_crit)
    }
    /// Relative change of p_inf_crit in the larger check basis.
    #[getter]
    fn basis_change(&self) -> Option<f64> {
        self.inner().check.and_then(|c| c.basis_change)
    }
    #[getter]
    fn converged(&self) -> bool {
        self.inner().converged
    }
    #[getter]
    fn unconverged(&self) -> Vec<String> {
        self.inner().unconverged.clone()
    }
});

record_class!(
    /// A frequency–amplitude point of the nonlinear model (`sf.frequency_point`).
    PyFrequencyPoint, "FrequencyPoint", Nonlinear, FrequencyPoint, {
    /// The p∞ used: the one given, or the linear onset of the basis.
    #[getter]
    fn p_inf(&self) -> f64 {
        self.inner().p_inf
    }
    /// A/h.
    #[getter]
    fn amplitude(&self) -> Option<f64> {
        self.record.job.amplitude
    }
    #[getter]
    fn omega_linear_hz(&self) -> f64 {
        self.inner().omega_linear_hz
    }
    /// omega_NL / omega_linear.
    #[getter]
    fn omega_ratio(&self) -> f64 {
        self.inner().omega_ratio
    }
    #[getter]
    fn omega_nl_hz(&self) -> f64 {
        self.inner().omega_nl_hz
    }
    #[getter]
    fn omega_spread(&self) -> Option<f64> {
        self.inner().omega_spread
    }
    #[getter]
    fn basis_size(&self) -> usize {
        self.inner().basis_size
    }
    #[getter]
    fn model(&self) -> Option<&'static str> {
        self.record.model.map(|m| m.as_str())
    }
});

record_class!(
    /// A limit cycle by time simulation (`sf.limit_cycle`).
    PyLimitCycle, "LimitCycle", LimitCycle, shellflutter::nonlinear::LimitCycle, {
    #[getter]
    fn p_inf(&self) -> f64 {
        self.inner().p_inf
    }
    /// "settled", "diverged" or "decayed" (the record's lco_status).
    #[getter]
    fn lco_status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(record_dict(py, &self.record)?.get_item("lco_status")?)
    }
    /// Amplitude of the lead coordinate at the end (A/h).
    #[getter]
    fn lco_amplitude(&self) -> f64 {
        self.inner().amplitude
    }
    #[getter]
    fn lco_freq_hz(&self) -> f64 {
        self.inner().freq_hz
    }
    #[getter]
    fn lco_periods(&self) -> f64 {
        self.inner().periods
    }
    #[getter]
    fn lco_last_change(&self) -> f64 {
        self.inner().last_change
    }
    #[getter]
    fn beyond_linear_structure(&self) -> bool {
        self.inner().beyond_linear_structure
    }
    /// Peak |q_j| / h of every basis coordinate over the last period.
    #[getter]
    fn peak_coordinates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.inner().peak_coordinates)
    }
    /// The disturbance A/h the run started from.
    #[getter]
    fn disturbance(&self) -> Option<f64> {
        self.record.job.amplitude
    }
});

record_class!(
    /// A continued branch of periodic orbits from its Hopf point (`sf.lco_branch`).
    PyBranch, "Branch", Branch, ContinuedBranch, {
    #[getter]
    fn hopf_p_inf(&self) -> f64 {
        self.inner().hopf_p_inf
    }
    #[getter]
    fn hopf_freq_hz(&self) -> f64 {
        self.inner().hopf_freq_hz
    }
    /// "supercritical" or "subcritical".
    #[getter]
    fn hopf_type(&self) -> &'static str {
        self.inner().hopf_type()
    }
    #[getter]
    fn basis_size(&self) -> usize {
        self.inner().basis_size
    }
    /// The orbits in continuation order, one array per field: p_inf,
    /// amplitude, q_max, q_min, lco_freq_hz, floquet_max (floats), stable
    /// (bool), harmonics (int; 0 for shooting).
    #[getter]
    fn orbits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = &self.inner().orbits;
        let d = PyDict::new(py);
        let col = |f: fn(&shellflutter::study::record::OrbitPoint) -> f64| -> Vec<f64> {
            o.iter().map(f).collect()
        };
        d.set_item("p_inf", col(|o| o.p_inf).into_pyarray(py))?;
        d.set_item("amplitude", col(|o| o.amplitude).into_pyarray(py))?;
        d.set_item("q_max", col(|o| o.q_max).into_pyarray(py))?;
        d.set_item("q_min", col(|o| o.q_min).into_pyarray(py))?;
        d.set_item("lco_freq_hz", col(|o| o.lco_freq_hz).into_pyarray(py))?;
        d.set_item("floquet_max", col(|o| o.floquet_max).into_pyarray(py))?;
        let stable: Vec<bool> = o.iter().map(|o| o.stable).collect();
        d.set_item("stable", stable.into_pyarray(py))?;
        let harmonics: Vec<i64> = o.iter().map(|o| o.harmonics.unwrap_or(0) as i64).collect();
        d.set_item("harmonics", harmonics.into_pyarray(py))?;
        Ok(d)
    }
    /// The folds (the record's `fold`): orbit, p_inf, amplitude, refined.
    #[getter]
    fn fold<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(record_dict(py, &self.record)?.get_item("fold")?)
    }
});

// ---------------------------------------------------------------------------
// The analyses

/// Natural frequencies of the prestressed shell for wave number n (the 10
/// lowest, Hz).
#[pyfunction]
#[pyo3(signature = (shell, n, pm = None, px = None))]
fn modes(
    py: Python<'_>,
    shell: &PyShell,
    n: &Bound<'_, PyAny>,
    pm: Option<&Bound<'_, PyAny>>,
    px: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyModes> {
    let g = grid(n, pm, px, &[])?;
    let (study, job) = one_job_study(
        "shellflutter.modes",
        "modes",
        &[("shell", &shell.section), ("grid", &g)],
    )?;
    let model = ShellModel::of(&study);
    let c = Conditions::from(&job);
    let r = detached(py, move || analysis::modes::modes_of(&model, &c))?.map_err(analysis_error)?;
    Ok(PyModes {
        record: record_of(&study, &job, r, Outcome::Modes),
    })
}

/// The `[flutter]` section of the keywords given.
fn flutter_section(
    flutter_modes: Option<&Bound<'_, PyAny>>,
    p_inf_max: Option<&Bound<'_, PyAny>>,
    check_modes: Option<&Bound<'_, PyAny>>,
    basis_tolerance: Option<&Bound<'_, PyAny>>,
) -> PyResult<Section> {
    let mut f = Section::default();
    f.put("flutter_modes", flutter_modes)?;
    f.put("p_inf_max", p_inf_max)?;
    f.put("check_modes", check_modes)?;
    f.put("basis_tolerance", basis_tolerance)?;
    Ok(f)
}

/// Linear flutter onset at (n, pm, px, mach): the lowest p∞ in
/// (0, p_inf_max] at which the aeroelastic system turns unstable, in the
/// basis of the lowest flutter_modes in-vacuo modes, checked in a basis of
/// check_modes.
#[pyfunction]
#[pyo3(signature = (shell, flow, n, mach, pm = None, px = None, flutter_modes = None, p_inf_max = None, check_modes = None, basis_tolerance = None))]
#[allow(clippy::too_many_arguments)]
fn flutter(
    py: Python<'_>,
    shell: &PyShell,
    flow: &PyFlow,
    n: &Bound<'_, PyAny>,
    mach: &Bound<'_, PyAny>,
    pm: Option<&Bound<'_, PyAny>>,
    px: Option<&Bound<'_, PyAny>>,
    flutter_modes: Option<&Bound<'_, PyAny>>,
    p_inf_max: Option<&Bound<'_, PyAny>>,
    check_modes: Option<&Bound<'_, PyAny>>,
    basis_tolerance: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyFlutter> {
    let g = grid(n, pm, px, &[("mach", Some(mach))])?;
    let f = flutter_section(flutter_modes, p_inf_max, check_modes, basis_tolerance)?;
    let (study, job) = one_job_study(
        "shellflutter.flutter",
        "flutter",
        &[
            ("shell", &shell.section),
            ("flow", &flow.section),
            ("grid", &g),
            ("flutter", &f),
        ],
    )?;
    let model = ShellModel::of(&study);
    let (flow, opts) = (study.flow.expect("validated"), study.flutter);
    let c = Conditions::from(&job);
    let r = detached(py, move || {
        analysis::flutter::flutter_of(&model, &flow, &c, &opts)
    })?
    .map_err(analysis_error)?;
    Ok(PyFlutter {
        record: record_of(&study, &job, r, Outcome::Flutter),
    })
}

/// The keywords of a nonlinear analysis, as `[nonlinear]` and `[flutter]`.
struct NonlinearKeys<'a, 'py> {
    nonlinear: Vec<(&'static str, Option<&'a Bound<'py, PyAny>>)>,
    flutter_modes: Option<&'a Bound<'py, PyAny>>,
    p_inf_max: Option<&'a Bound<'py, PyAny>>,
}

/// Validates and runs one nonlinear job.
#[allow(clippy::too_many_arguments)]
fn nonlinear_job<T: Send + 'static>(
    py: Python<'_>,
    call: &str,
    lco: Option<toml::Value>,
    shell: &PyShell,
    flow: &PyFlow,
    g: Section,
    keys: NonlinearKeys<'_, '_>,
    run: fn(
        &ShellModel,
        &shellflutter::study::spec::Flow,
        &Conditions,
        &NonlinearSettings,
    ) -> analysis::Result<OnMesh<T>>,
) -> PyResult<(Study, Job, OnMesh<T>)> {
    let mut nl = Section::default();
    for (key, v) in &keys.nonlinear {
        nl.put(key, *v)?;
    }
    if let Some(l) = lco {
        nl.set("lco", l);
    }
    let f = flutter_section(keys.flutter_modes, keys.p_inf_max, None, None)?;
    let (study, job) = one_job_study(
        call,
        "nonlinear",
        &[
            ("shell", &shell.section),
            ("flow", &flow.section),
            ("grid", &g),
            ("flutter", &f),
            ("nonlinear", &nl),
        ],
    )?;
    let model = ShellModel::of(&study);
    let flow = study.flow.expect("validated");
    let settings = NonlinearSettings {
        nonlinear: study.nonlinear,
        flutter: study.flutter,
    };
    let c = Conditions::from(&job);
    let r =
        interruptible(py, move || run(&model, &flow, &c, &settings))?.map_err(analysis_error)?;
    Ok((study, job, r))
}

/// A frequency–amplitude point: omega_NL/omega of the lead mode at
/// A/h = amplitude, at p_inf (default: the linear onset of the basis).
#[pyfunction]
#[pyo3(signature = (shell, flow, n, mach, amplitude, pm = None, px = None, p_inf = None, model = None, axial_modes = None, structure = None, axisymmetric_modes = None, double_modes = None, inplane_degree = None, start = None, steps_per_period = None, flutter_modes = None, p_inf_max = None))]
#[allow(clippy::too_many_arguments)]
fn frequency_point<'py>(
    py: Python<'py>,
    shell: &PyShell,
    flow: &PyFlow,
    n: &Bound<'py, PyAny>,
    mach: &Bound<'py, PyAny>,
    amplitude: &Bound<'py, PyAny>,
    pm: Option<&Bound<'py, PyAny>>,
    px: Option<&Bound<'py, PyAny>>,
    p_inf: Option<&Bound<'py, PyAny>>,
    model: Option<&Bound<'py, PyAny>>,
    axial_modes: Option<&Bound<'py, PyAny>>,
    structure: Option<&Bound<'py, PyAny>>,
    axisymmetric_modes: Option<&Bound<'py, PyAny>>,
    double_modes: Option<&Bound<'py, PyAny>>,
    inplane_degree: Option<&Bound<'py, PyAny>>,
    start: Option<&Bound<'py, PyAny>>,
    steps_per_period: Option<&Bound<'py, PyAny>>,
    flutter_modes: Option<&Bound<'py, PyAny>>,
    p_inf_max: Option<&Bound<'py, PyAny>>,
) -> PyResult<PyFrequencyPoint> {
    let g = grid(
        n,
        pm,
        px,
        &[
            ("mach", Some(mach)),
            ("p_inf", p_inf),
            ("amplitude", Some(amplitude)),
        ],
    )?;
    let keys = NonlinearKeys {
        nonlinear: vec![
            ("model", model),
            ("axial_modes", axial_modes),
            ("structure", structure),
            ("axisymmetric_modes", axisymmetric_modes),
            ("double_modes", double_modes),
            ("inplane_degree", inplane_degree),
            ("start", start),
            ("steps_per_period", steps_per_period),
        ],
        flutter_modes,
        p_inf_max,
    };
    let (study, job, r) = nonlinear_job(
        py,
        "shellflutter.frequency_point",
        None,
        shell,
        flow,
        g,
        keys,
        analysis::frequency::frequency_point_of,
    )?;
    Ok(PyFrequencyPoint {
        record: record_of(&study, &job, r, Outcome::Nonlinear),
    })
}

/// A limit cycle by time simulation (`lco = true`): the coupled model from a
/// disturbance of A/h = amplitude (default 0.1), integrated
/// until its envelope settles or diverges, at p_inf (default: the onset of
/// the basis).
#[pyfunction]
#[pyo3(signature = (shell, flow, n, mach, pm = None, px = None, p_inf = None, amplitude = None, model = "coupled", axial_modes = None, structure = None, axisymmetric_modes = None, double_modes = None, inplane_degree = None, steps_per_period = None, p_inf_max = None))]
#[allow(clippy::too_many_arguments)]
fn limit_cycle<'py>(
    py: Python<'py>,
    shell: &PyShell,
    flow: &PyFlow,
    n: &Bound<'py, PyAny>,
    mach: &Bound<'py, PyAny>,
    pm: Option<&Bound<'py, PyAny>>,
    px: Option<&Bound<'py, PyAny>>,
    p_inf: Option<&Bound<'py, PyAny>>,
    amplitude: Option<&Bound<'py, PyAny>>,
    model: &str,
    axial_modes: Option<&Bound<'py, PyAny>>,
    structure: Option<&Bound<'py, PyAny>>,
    axisymmetric_modes: Option<&Bound<'py, PyAny>>,
    double_modes: Option<&Bound<'py, PyAny>>,
    inplane_degree: Option<&Bound<'py, PyAny>>,
    steps_per_period: Option<&Bound<'py, PyAny>>,
    p_inf_max: Option<&Bound<'py, PyAny>>,
) -> PyResult<PyLimitCycle> {
    let g = grid(
        n,
        pm,
        px,
        &[
            ("mach", Some(mach)),
            ("p_inf", p_inf),
            ("amplitude", amplitude),
        ],
    )?;
    let model = PyString::new(py, model).into_any();
    let keys = NonlinearKeys {
        nonlinear: vec![
            ("model", Some(&model)),
            ("axial_modes", axial_modes),
            ("structure", structure),
            ("axisymmetric_modes", axisymmetric_modes),
            ("double_modes", double_modes),
            ("inplane_degree", inplane_degree),
            ("steps_per_period", steps_per_period),
        ],
        flutter_modes: None,
        p_inf_max,
    };
    let (study, job, r) = nonlinear_job(
        py,
        "shellflutter.limit_cycle",
        Some(true.into()),
        shell,
        flow,
        g,
        keys,
        analysis::lco::limit_cycle_of,
    )?;
    Ok(PyLimitCycle {
        record: record_of(&study, &job, r, Outcome::LimitCycle),
    })
}

/// A branch of periodic orbits (`lco = "continuation"`): the Hopf point of
/// the basis in (0, p_inf_max], then continuation_orbits orbits continued in
/// p∞, with their stability and the folds refined; with `companions` (the
/// study default, true) both `waves` and the lowest stable limit cycle, in
/// the record (`branches`, `lowest_stable_lco`).
#[pyfunction]
#[pyo3(signature = (shell, flow, n, mach, pm = None, px = None, model = "coupled", axial_modes = None, structure = None, axisymmetric_modes = None, double_modes = None, inplane_degree = None, steps_per_period = None, continuation_orbits = None, continuation_step = None, continuation_axisymmetric = None, periodic_solver = None, companions = None, waves = None, p_inf_max = None))]
#[allow(clippy::too_many_arguments)]
fn lco_branch<'py>(
    py: Python<'py>,
    shell: &PyShell,
    flow: &PyFlow,
    n: &Bound<'py, PyAny>,
    mach: &Bound<'py, PyAny>,
    pm: Option<&Bound<'py, PyAny>>,
    px: Option<&Bound<'py, PyAny>>,
    model: &str,
    axial_modes: Option<&Bound<'py, PyAny>>,
    structure: Option<&Bound<'py, PyAny>>,
    axisymmetric_modes: Option<&Bound<'py, PyAny>>,
    double_modes: Option<&Bound<'py, PyAny>>,
    inplane_degree: Option<&Bound<'py, PyAny>>,
    steps_per_period: Option<&Bound<'py, PyAny>>,
    continuation_orbits: Option<&Bound<'py, PyAny>>,
    continuation_step: Option<&Bound<'py, PyAny>>,
    continuation_axisymmetric: Option<&Bound<'py, PyAny>>,
    periodic_solver: Option<&Bound<'py, PyAny>>,
    companions: Option<&Bound<'py, PyAny>>,
    waves: Option<&Bound<'py, PyAny>>,
    p_inf_max: Option<&Bound<'py, PyAny>>,
) -> PyResult<PyBranch> {
    let g = grid(n, pm, px, &[("mach", Some(mach))])?;
    let model = PyString::new(py, model).into_any();
    let keys = NonlinearKeys {
        nonlinear: vec![
            ("model", Some(&model)),
            ("axial_modes", axial_modes),
            ("structure", structure),
            ("axisymmetric_modes", axisymmetric_modes),
            ("double_modes", double_modes),
            ("inplane_degree", inplane_degree),
            ("steps_per_period", steps_per_period),
            ("continuation_orbits", continuation_orbits),
            ("continuation_step", continuation_step),
            ("continuation_axisymmetric", continuation_axisymmetric),
            ("periodic_solver", periodic_solver),
            ("companions", companions),
            ("waves", waves),
        ],
        flutter_modes: None,
        p_inf_max,
    };
    let (study, job, r) = nonlinear_job(
        py,
        "shellflutter.lco_branch",
        Some("continuation".into()),
        shell,
        flow,
        g,
        keys,
        analysis::basis_check::branch_of,
    )?;
    Ok(PyBranch {
        record: record_of(&study, &job, r, Outcome::Branch),
    })
}

// ---------------------------------------------------------------------------
// Study files

/// What a run did (shellflutter run's summary line, in fields).
#[pyclass(frozen, module = "shellflutter", name = "RunSummary", get_all)]
struct PyRunSummary {
    out: PathBuf,
    planned: u64,
    ok: u64,
    errors: u64,
    skipped: u64,
    threads: usize,
    wall_seconds: f64,
    plan: String,
    line: String,
}

#[pymethods]
impl PyRunSummary {
    fn __repr__(&self) -> String {
        format!("RunSummary({})", self.line)
    }
}

/// Runs (or resumes) a study file exactly as `shellflutter run STUDY [--out
/// OUT] [--threads N] [--fresh]`: resume, lock, meta, progress bar. Ctrl-C
/// stops taking jobs, lets those in flight finish, writes out, releases the
/// lock and raises KeyboardInterrupt; a second Ctrl-C drops the jobs in
/// flight. Run it again to resume.
#[pyfunction]
#[pyo3(signature = (path, out = None, threads = None, fresh = false))]
fn run_study(
    py: Python<'_>,
    path: PathBuf,
    out: Option<PathBuf>,
    threads: Option<&Bound<'_, PyAny>>,
    fresh: bool,
) -> PyResult<PyRunSummary> {
    let threads = threads_arg(threads)?;
    let file = path.display().to_string();
    let study = Study::from_path(&path).map_err(study_error)?;
    let out = out.unwrap_or_else(|| runner::default_out(&study, Shard::ALL));
    let interrupt = Interrupt::new();
    let opts = RunOptions {
        threads,
        fresh,
        progress: true,
        interrupt: Some(interrupt.clone()),
        ..RunOptions::new(out)
    };
    let (tx, rx) = sync_channel(1);
    std::thread::Builder::new()
        .name("shellflutter-run-study".into())
        .spawn(move || {
            let _ = tx.send(runner::run(&study, &file, &opts));
        })
        .map_err(|e| PyRuntimeError::new_err(format!("starting the run: {e}")))?;
    let mut stopped: Option<PyErr> = None;
    let mut rx = rx;
    let result = loop {
        let (got, back) = py.detach(move || (rx.recv_timeout(SIGNAL_POLL), rx));
        rx = back;
        match got {
            Ok(r) => break r,
            Err(RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                        // What the command line's SIGINT does.
                        interrupt.notify(2);
                        stopped = Some(e);
                    } else {
                        interrupt.notify(2);
                        interrupt.notify(2);
                        stopped = Some(e);
                    }
                }
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "the run thread ended without a summary",
                ));
            }
        }
    };
    let summary = result.map_err(study_error)?;
    if let Some(e) = stopped {
        return Err(e);
    }
    Ok(PyRunSummary {
        out: summary.out.clone(),
        planned: summary.planned,
        ok: summary.ok,
        errors: summary.errors,
        skipped: summary.skipped,
        threads: summary.threads,
        wall_seconds: summary.wall.as_secs_f64(),
        plan: summary.plan.clone(),
        line: summary.one_line(),
    })
}

/// The records of result files as JSON texts (one per job, the first of a
/// duplicated one), and a description of each line that is no record.
#[pyfunction]
fn _read_records(py: Python<'_>, paths: Vec<PathBuf>) -> PyResult<(Vec<String>, Vec<String>)> {
    let results = py
        .detach(|| read_results_as::<RecordText>(&paths))
        .map_err(study_error)?;
    let faults = results
        .faults
        .iter()
        .map(|(file, line, fault)| format!("{}:{line}: {fault}", file.display()))
        .collect();
    Ok((results.lines.into_iter().map(|r| r.text).collect(), faults))
}

/// The nonlinear critical n of each (pm, px, mach) of the boundary records
/// in `paths` (`shellflutter::study::boundary`, as the table and the plot
/// state it), one JSON object each.
#[pyfunction]
fn _nonlinear_critical(py: Python<'_>, paths: Vec<PathBuf>) -> PyResult<Vec<String>> {
    let results = py
        .detach(|| shellflutter::study::results::read_results(&paths))
        .map_err(study_error)?;
    let lines: Vec<_> = results.lines.iter().collect();
    Ok(shellflutter::study::boundary::nonlinear_critical(&lines)
        .into_iter()
        .map(|c| {
            serde_json::json!({
                "pm": c.pm, "px": c.px, "mach": c.mach, "n": c.n, "p_inf": c.p_inf,
                "p_over_pc": c.p_over_pc, "p_c": c.p_c, "wave": c.wave,
                "amplitude": c.amplitude, "lco_freq_hz": c.lco_freq_hz,
                "established": c.established, "why": c.why,
            })
            .to_string()
        })
        .collect())
}

#[pymodule]
fn _shellflutter(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Parallelism is between calls; inside one, faer runs sequentially (as
    // in the study runner: faster for these sizes).
    faer::set_global_parallelism(faer::Par::Seq);
    // Freed matrices stay in the process between calls, as in `shellflutter
    // run` (see `study::allocator`): an analysis in a loop does not
    // page-fault its band matrices in again on every call.
    shellflutter::study::allocator::keep_freed_memory();
    m.add_class::<PyShell>()?;
    m.add_class::<PyFlow>()?;
    m.add_class::<PyModes>()?;
    m.add_class::<PyFlutter>()?;
    m.add_class::<PyFrequencyPoint>()?;
    m.add_class::<PyLimitCycle>()?;
    m.add_class::<PyBranch>()?;
    m.add_class::<PyRunSummary>()?;
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(flutter, m)?)?;
    m.add_function(wrap_pyfunction!(frequency_point, m)?)?;
    m.add_function(wrap_pyfunction!(limit_cycle, m)?)?;
    m.add_function(wrap_pyfunction!(lco_branch, m)?)?;
    m.add_function(wrap_pyfunction!(run_study, m)?)?;
    m.add_function(wrap_pyfunction!(_read_records, m)?)?;
    m.add_function(wrap_pyfunction!(_nonlinear_critical, m)?)?;
    m.add("AnalysisFailed", m.py().get_type::<AnalysisFailed>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
