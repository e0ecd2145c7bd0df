//! The Hopf points of the modal basis (`[nonlinear] lco = "hopf"`): where the
//! linearised coupled system of the basis with its companions (cos and
//! sin nθ, cos and sin 2nθ, the axisymmetric modes) first has a complex
//! pair in Re s > 0, without continuing orbits from it.
//!
//! ```text
//! perfect     hopf_point of the modal system about q = 0 (the start of a continuation)
//! imperfect   ImperfectShell::hopf_points: the p∞ where j = 1, 2 pairs of the
//!             linearisation about the static equilibrium q_s(p∞) are unstable
//!             (nonlinear::model::imperfection), and q_s at the first of them
//! ```
//!
//! The perfect shell's pair is double (O(2): cos nθ and sin nθ cross together);
//! an imperfection that breaks the rotation splits it into two Hopf points.
//! With every amplitude zero the imperfect shell is the perfect one's code,
//! so its first point is the perfect `hopf_p_inf`, bit for bit.

use super::nonlinear::PreparedNonlinear;
use super::{AnalysisError, OnMesh, Result};
use crate::nonlinear::StructureOptions;
use crate::nonlinear::model::imperfection::{ImperfectShell, Imperfection};
use crate::shell::{Prestress, StructuralSystem};

/// Relative bisection tolerance of every Hopf point (that of a continuation's start).
const HOPF_REL: f64 = 1e-10;

/// The imperfect shell's Hopf points and how an analysis finds them.
#[derive(Debug, Clone, PartialEq)]
pub struct ImperfectHopf {
    /// The first two Hopf points `(p∞, frequency in Hz)`, ascending in p∞:
    /// p∞ at which one, then two complex pairs are unstable.
    pub points: Vec<(f64, f64)>,
    /// max_i |q_s,i| / h of the static equilibrium at the first point: how
    /// far the loads (pressure, axial load, steady piston pressure) move the
    /// shell from its imperfect shape before it flutters.
    pub static_amplitude: f64,
}

/// The record of a Hopf job.
#[derive(Debug, Clone, PartialEq)]
pub struct HopfPoints {
    /// The perfect shell's Hopf point: p∞ (psi) and frequency (Hz).
    pub hopf_p_inf: f64,
    pub hopf_freq_hz: f64,
    pub basis_size: usize,
    /// With `[imperfection]`: the imperfect shell's.
    pub imperfect: Option<ImperfectHopf>,
}

/// What the imperfect shell is built from beside the prepared modal system.
pub struct ImperfectionInput<'a> {
    /// The structural system the modal system was built on.
    pub system: &'a StructuralSystem,
    pub prestress: Prestress,
    /// The structure options of the basis (Donnell's strains).
    pub structure: StructureOptions,
    /// The shapes at the job's amplitudes (A₀/h applied).
    pub imperfection: Imperfection,
}

/// The Hopf points of the prepared system in (0, `p_inf_max`]: the perfect
/// shell's, and with `imperfect` the imperfect shell's first two.
pub fn hopf(
    prepared: &PreparedNonlinear,
    p_inf_max: f64,
    imperfect: Option<ImperfectionInput<'_>>,
) -> Result<OnMesh<HopfPoints>> {
    let system = &prepared.system;
    let (p_c, omega) = system
        .hopf_point(p_inf_max, HOPF_REL)
        .map_err(AnalysisError::NoHopfPoint)?;
    let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
    let imperfect = match imperfect {
        None => None,
        Some(input) => {
            let shell = ImperfectShell::from_system(
                system.clone(),
                input.system,
                input.prestress,
                &input.structure,
                &input.imperfection,
            )?;
            let points = shell
                .hopf_points(p_inf_max, 2, HOPF_REL)
                .map_err(AnalysisError::ImperfectHopf)?;
            let n = system.basis_size();
            let y = shell.static_equilibrium(points[0].0, None)?;
            let static_amplitude = y[..n].iter().fold(0.0f64, |m, q| m.max(q.abs())) / system.h;
            Some(ImperfectHopf {
                points: points.iter().map(|&(p, w)| (p, hz(w))).collect(),
                static_amplitude,
            })
        }
    };
    Ok(OnMesh {
        result: HopfPoints {
            hopf_p_inf: p_c,
            hopf_freq_hz: hz(omega),
            basis_size: system.basis_size(),
            imperfect,
        },
        mesh: prepared.mesh,
    })
}
