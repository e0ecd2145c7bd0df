//! One typed entry point per analysis: the physics of a job, apart from
//! the scheduling and writing of the study runner.
//!
//! ```text
//! modes            natural frequencies of the prestressed shell     modes::modes
//! flutter          linear flutter onset, checked in a larger basis  flutter::flutter
//! frequency        omega_NL/omega at A/h (seed Eq. 22–24)          frequency::frequency_point
//! lco              a limit cycle by time simulation                  lco::limit_cycle
//! branch           periodic orbits continued from the Hopf point     branch::branch
//! hopf             Hopf points of the basis, perfect and imperfect   hopf::hopf
//! ```
//!
//! Each takes the shell model ([`ShellModel`]: the `[shell]` section), the
//! flow where it needs one, the job's [`Conditions`] (n, pm, px, M, p∞, A/h)
//! and its options, and returns the fields its record holds. Work shared by
//! many jobs is prepared once and passed in: a [`WaveContext`] holds the
//! structural systems of one wave number n on each mesh it was asked for,
//! a [`nonlinear::PreparedNonlinear`] the modal system of one (n, pm, px, M).
//! The `*_of` forms prepare that themselves (one call, one job: what the
//! Python module uses).
//!
//! Errors are [`AnalysisError`]s; their text is what an error record says.

pub mod basis_check;
pub mod branch;
pub mod flutter;
pub mod frequency;
pub mod hopf;
pub mod lco;
pub mod modes;
pub mod nonlinear;

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Mutex, OnceLock};

use thiserror::Error;

use crate::shell::{Ends, Mesh, Shell, StructuralSystem};
use crate::solve::mesh::{MeshRefinement, refine_mesh};
use crate::study::plan::Job;
use crate::study::spec::{MeshChoice, Study};

/// Why an analysis gave no result. The text is the error record's message.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    #[error("{0}")]
    Kernel(#[from] crate::Error),
    /// A mesh that `elements = "auto"` tried could not be built.
    #[error("{elements} elements: {source}")]
    Mesh {
        elements: usize,
        source: Box<AnalysisError>,
    },
    #[error("a flow section is required")]
    NoFlow,
    #[error("the job has no Mach number")]
    NoMach,
    #[error("the job has no amplitude")]
    NoAmplitude,
    #[error("no p_inf and no onset")]
    NoPInf,
    #[error("continuation_axisymmetric = \"quasi-static\": {0}")]
    QuasiStatic(crate::Error),
    #[error("continuation: no Hopf point of the basis: {0}")]
    NoHopfPoint(crate::Error),
    #[error("imperfection: no second Hopf point of the imperfect shell: {0}")]
    ImperfectHopf(crate::Error),
    #[error("continuation from the Hopf point p_inf = {p_inf}: {source}")]
    Continuation { p_inf: f64, source: crate::Error },
    /// A panic in the kernel, caught so that one job never stops a study.
    #[error("internal error (panic): {0}")]
    Panic(String),
}

impl AnalysisError {
    /// The error of a caught panic, with its message.
    pub fn from_panic(payload: &(dyn std::any::Any + Send)) -> Self {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic payload".to_string());
        AnalysisError::Panic(msg)
    }
}

pub type Result<T> = std::result::Result<T, AnalysisError>;

/// The shell an analysis runs on: the study file's `[shell]` section.
#[derive(Debug, Clone, PartialEq)]
pub struct ShellModel {
    pub shell: Shell,
    pub ends: Ends,
    pub elements: MeshChoice,
    /// Modal viscous damping ζ of the in-vacuo modes: mode i (0-based) takes
    /// `damping[min(i, len − 1)]`; empty = none.
    pub damping: Vec<f64>,
}

impl ShellModel {
    /// The shell model of a validated study.
    pub fn of(study: &Study) -> Self {
        Self {
            shell: study.shell,
            ends: study.ends,
            elements: study.elements,
            damping: study.damping.clone(),
        }
    }

    /// ζ of in-vacuo mode `i` (0-based) of a basis.
    pub fn damping_ratio(&self, i: usize) -> f64 {
        match self.damping.len() {
            0 => 0.0,
            len => self.damping[i.min(len - 1)],
        }
    }
}

/// The conditions of one job: the grid's values (SPEC §3). `mach` is needed
/// by flutter and nonlinear analyses, `p_inf` and `amplitude` by some
/// nonlinear ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    /// Circumferential wave number.
    pub n: usize,
    /// Internal pressure.
    pub pm: f64,
    /// Axial compressive force (total, positive in compression).
    pub px: f64,
    pub mach: Option<f64>,
    /// Free-stream static pressure p∞ (`None`: the job's linear onset).
    pub p_inf: Option<f64>,
    /// A/h: the amplitude of a frequency point, the disturbance of a limit cycle.
    pub amplitude: Option<f64>,
}

impl Conditions {
    /// Wave number n at no prestress and no flow.
    pub fn n(n: usize) -> Self {
        Self {
            n,
            pm: 0.0,
            px: 0.0,
            mach: None,
            p_inf: None,
            amplitude: None,
        }
    }

    pub fn prestress(&self) -> crate::shell::Prestress {
        crate::shell::Prestress::new(self.pm, self.px)
    }
}

impl From<&Job> for Conditions {
    fn from(j: &Job) -> Self {
        Self {
            n: j.n,
            pm: j.pm,
            px: j.px,
            mach: j.mach,
            p_inf: j.p_inf,
            amplitude: j.amplitude,
        }
    }
}

/// The mesh a result was computed on: `elements_used`, and under "auto"
/// `mesh_error` (estimated relative error of the reported quantities).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshUsed {
    pub elements: usize,
    pub error: Option<f64>,
    /// False when "auto" reached its finest mesh before the tolerance.
    pub converged: bool,
}

impl MeshUsed {
    /// Why the mesh is not converged: "auto" reached its finest mesh with
    /// the error above the tolerance (empty when converged).
    pub fn unconverged(&self, tolerance: f64) -> Vec<String> {
        match self.error {
            Some(e) if !self.converged || !(e <= tolerance) => vec![format!(
                "mesh error {e:.1e} > mesh_tolerance {tolerance:e} at the finest mesh ({} elements)",
                self.elements
            )],
            _ => Vec::new(),
        }
    }
}

/// A result and the mesh it was computed on.
#[derive(Debug, Clone, PartialEq)]
pub struct OnMesh<T> {
    pub result: T,
    pub mesh: MeshUsed,
}

type SharedSystem = Result<Arc<StructuralSystem>>;

/// What the analyses of one wave number n share: the structural system
/// (element matrices, assembly, end conditions) of each mesh they use, built
/// once on first use (a failure, or a panic, becomes the error of every
/// analysis that needs it).
pub struct WaveContext<'a> {
    pub model: &'a ShellModel,
    pub n: usize,
    systems: Mutex<HashMap<usize, Arc<OnceLock<SharedSystem>>>>,
}

impl<'a> WaveContext<'a> {
    /// The context of wave number n; a fixed mesh's system is built now.
    pub fn new(model: &'a ShellModel, n: usize) -> Self {
        let ctx = Self {
            model,
            n,
            systems: Mutex::new(HashMap::new()),
        };
        if let Some(e) = model.elements.fixed() {
            // Built now: a failure becomes every job's error.
            let _ = ctx.system_at(e);
        }
        ctx
    }

    /// The structural system of n on `elements` equal elements.
    pub fn system_at(&self, elements: usize) -> SharedSystem {
        let cell = {
            let mut map = self.systems.lock().unwrap_or_else(|e| e.into_inner());
            map.entry(elements).or_default().clone()
        };
        cell.get_or_init(|| {
            let m = self.model;
            let build = || -> SharedSystem {
                let mesh = Mesh::uniform(m.shell.length, elements)?;
                Ok(Arc::new(StructuralSystem::new(
                    &m.shell, m.ends, &mesh, self.n,
                )?))
            };
            let built = catch_unwind(AssertUnwindSafe(build))
                .unwrap_or_else(|payload| Err(AnalysisError::from_panic(payload.as_ref())));
            match (built, m.elements.fixed()) {
                (Err(e), None) => Err(AnalysisError::Mesh {
                    elements,
                    source: Box::new(e),
                }),
                (other, _) => other,
            }
        })
        .clone()
    }

    /// Runs `eval` on the model's mesh: the fixed one, or under "auto" the
    /// meshes doubled from 20 until the quantities it returns beside its value
    /// have converged (see [`crate::solve::mesh`]). Returns the value of the
    /// mesh used, what to record of that mesh, and its system.
    pub fn on_mesh<T>(
        &self,
        mut eval: impl FnMut(&StructuralSystem) -> Result<(T, Vec<f64>)>,
    ) -> Result<(T, MeshUsed, Arc<StructuralSystem>)> {
        match self.model.elements {
            MeshChoice::Elements(e) => {
                let sys = self.system_at(e)?;
                let (value, _) = eval(&sys)?;
                let used = MeshUsed {
                    elements: e,
                    error: None,
                    converged: true,
                };
                Ok((value, used, sys))
            }
            MeshChoice::Auto { tolerance } => {
                let r = refine_mesh(&MeshRefinement::new(tolerance), |e| {
                    let sys = self.system_at(e)?;
                    eval(&sys)
                })?;
                let sys = self.system_at(r.elements)?;
                let used = MeshUsed {
                    elements: r.elements,
                    error: Some(r.error).filter(|e| e.is_finite()),
                    converged: r.converged,
                };
                Ok((r.value, used, sys))
            }
        }
    }
}
