//! Linear flutter onset (SPEC §2): the lowest p∞ > 0 at which an eigenvalue
//! of `M δ̈ + C(p∞) δ̇ + (Ks + KI + KA(p∞)) δ = 0` crosses into Re s > 0, in
//! the basis of the lowest `flutter_modes` in-vacuo modes of the prestressed
//! shell, checked against a basis of `check_modes`
//! ([`crate::solve::flutter::AeroelasticSystem::critical_p_inf`]).

use super::{AnalysisError, Conditions, OnMesh, Result, ShellModel, WaveContext};
use crate::linalg::SymmetricEigen;
use crate::shell::StructuralSystem;
use crate::solve::flutter::{AeroelasticSystem, FlutterResult};
use crate::study::spec::{Flow, FlutterOptions};

/// The onset in the check basis of a flutter job.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlutterCheck {
    pub basis_size: usize,
    pub p_inf_crit: Option<f64>,
    /// `|p_check − p| / p`; `None` unless both bases flutter.
    pub basis_change: Option<f64>,
}

/// The record fields of a flutter job.
#[derive(Debug, Clone, PartialEq)]
pub struct FlutterOnset {
    /// `None` (null) when no flutter in the searched range, with a note.
    pub p_inf_crit: Option<f64>,
    pub flutter_freq_hz: Option<f64>,
    pub note: Option<String>,
    /// In-vacuo modes (1-based) taking part in the unstable eigenvector.
    pub participating_modes: Vec<usize>,
    /// Modes in the search basis.
    pub basis_size: usize,
    /// The same search in the larger check basis (`check_modes`).
    pub check: Option<FlutterCheck>,
    /// False where the mesh error or the basis change exceeds its
    /// tolerance, or the basis could not be checked.
    pub converged: bool,
    /// The tests that failed, for people (empty when converged).
    pub unconverged: Vec<String>,
}

/// The kernel's flow: the study's `[flow]` at the job's Mach number.
pub fn kernel_flow(flow: &Flow, c: &Conditions) -> Result<crate::aero::Flow> {
    let mach = c.mach.ok_or(AnalysisError::NoMach)?;
    Ok(crate::aero::Flow {
        mach,
        a_inf: flow.a_inf,
        gamma: flow.gamma,
        model: flow.piston_model,
    })
}

/// Linear flutter onset of (n, pm, px, M) in the basis of the lowest
/// `flutter_modes` in-vacuo modes, checked against a basis of `check_modes`.
///
/// Under "auto" the mesh converges the onset and its frequency (or, without
/// flutter in range, the lowest in-vacuo frequency); the basis check runs on
/// the mesh chosen.
pub fn flutter(
    ctx: &WaveContext,
    flow: &Flow,
    c: &Conditions,
    f: &FlutterOptions,
) -> Result<OnMesh<FlutterOnset>> {
    let model = ctx.model;
    let flow = kernel_flow(flow, c)?;
    let prestress = c.prestress();
    let opts = |modes| crate::solve::flutter::FlutterOptions {
        modes,
        p_inf_max: f.p_inf_max,
        ..Default::default()
    };
    let system = |sys: &StructuralSystem, eig: &SymmetricEigen, modes: usize| -> Result<_> {
        Ok(AeroelasticSystem::from_eigen(sys, eig, modes, &flow)?
            .with_damping(|i| model.damping_ratio(i)))
    };
    let onset = |a: &AeroelasticSystem, modes: usize| -> Result<FlutterResult> {
        Ok(a.critical_p_inf(&opts(modes))?)
    };
    let wanted = f.flutter_modes.max(f.check_modes);
    let basis = |sys: &StructuralSystem, modes: usize| -> Result<SymmetricEigen> {
        Ok(AeroelasticSystem::in_vacuo_basis(sys, prestress, modes)?)
    };
    let ((r, full), mesh, sys) = ctx.on_mesh(|sys| {
        // Under "auto" only the search basis on the coarser meshes.
        let modes = if model.elements.fixed().is_some() {
            wanted
        } else {
            f.flutter_modes
        };
        let eig = basis(sys, if f.flutter_modes == 0 { 0 } else { modes })?;
        // One projection on every mode solved: the search basis (and the
        // check's, below) are its leading blocks.
        let full = system(sys, &eig, 0)?;
        let r = onset(&full.leading(f.flutter_modes), f.flutter_modes)?;
        let q = match (r.p_inf_crit, r.flutter_freq_hz) {
            (Some(p), Some(fr)) => vec![p, fr],
            _ => vec![eig.values[0].max(0.0).sqrt()],
        };
        Ok(((r, full), q))
    })?;
    let check = if f.check_modes == 0 {
        None
    } else {
        let a = if full.basis_size() >= f.check_modes {
            full.leading(f.check_modes)
        } else {
            system(&sys, &basis(&sys, f.check_modes)?, f.check_modes)?
        };
        Some(onset(&a, f.check_modes)?)
    };
    let basis_change = match (&check, r.p_inf_crit) {
        (Some(c), Some(p)) => c.p_inf_crit.map(|pc| (pc - p).abs() / p),
        _ => None,
    };
    let mut unconverged = mesh.unconverged(model.elements.tolerance());
    let basis_tolerance = f.basis_tolerance;
    match &check {
        // The full FE system has no truncation to check.
        None if f.flutter_modes == 0 => {}
        None => unconverged.push("basis not checked (check_modes = 0)".to_string()),
        Some(c) if c.basis_size <= r.basis_size => unconverged.push(format!(
            "basis not checked: the mesh gives no more than the {} modes of the search basis \
             (check_modes = {})",
            r.basis_size, f.check_modes
        )),
        Some(c) => match (r.p_inf_crit, c.p_inf_crit) {
            (None, None) => {}
            (Some(_), Some(_)) => {
                if let Some(b) = basis_change.filter(|&b| !(b <= basis_tolerance)) {
                    unconverged.push(format!(
                        "basis change {b:.1e} > basis_tolerance {basis_tolerance:e}"
                    ));
                }
            }
            (Some(_), None) => unconverged.push(format!(
                "flutter in the search basis only (none in the {} modes of the check basis)",
                c.basis_size
            )),
            (None, Some(_)) => unconverged.push(format!(
                "flutter in the check basis only (its {} modes; none in the search basis)",
                c.basis_size
            )),
        },
    }
    let converged = unconverged.is_empty();
    Ok(OnMesh {
        result: FlutterOnset {
            p_inf_crit: r.p_inf_crit,
            flutter_freq_hz: r.flutter_freq_hz,
            note: r.note,
            participating_modes: r.participating_modes,
            basis_size: r.basis_size,
            check: check.map(|c| FlutterCheck {
                basis_size: c.basis_size,
                p_inf_crit: c.p_inf_crit,
                basis_change,
            }),
            converged,
            unconverged,
        },
        mesh,
    })
}

/// [`flutter`] for one job: builds its own [`WaveContext`].
pub fn flutter_of(
    model: &ShellModel,
    flow: &Flow,
    c: &Conditions,
    f: &FlutterOptions,
) -> Result<OnMesh<FlutterOnset>> {
    flutter(&WaveContext::new(model, c.n), flow, c, f)
}
