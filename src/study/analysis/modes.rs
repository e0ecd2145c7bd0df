//! Natural frequencies of the prestressed shell (SPEC §2): the lowest
//! eigenvalues of `(Ks + KI(pm, px)) δ = ω² M δ` for wave number n.

use super::{Conditions, OnMesh, Result, ShellModel, WaveContext};

/// How many of the lowest frequencies a modes result keeps (SPEC: at least 6).
pub const MODES_KEPT: usize = 10;

/// The record fields of a modes job.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Ascending, the [`MODES_KEPT`] lowest (Hz).
    pub freqs_hz: Vec<f64>,
    /// Why the mesh is not converged (`converged` is false); empty when it is.
    pub unconverged: Vec<String>,
}

impl Modes {
    pub fn converged(&self) -> bool {
        self.unconverged.is_empty()
    }
}

/// The [`MODES_KEPT`] lowest natural frequencies of n at (pm, px), which are
/// also what "auto" converges.
pub fn modes(ctx: &WaveContext, c: &Conditions) -> Result<OnMesh<Modes>> {
    let p = c.prestress();
    let (freqs_hz, mesh, _) = ctx.on_mesh(|sys| {
        let f = sys.lowest_frequencies_hz(p, MODES_KEPT)?;
        Ok((f.clone(), f))
    })?;
    let unconverged = mesh.unconverged(ctx.model.elements.tolerance());
    Ok(OnMesh {
        result: Modes {
            freqs_hz,
            unconverged,
        },
        mesh,
    })
}

/// [`modes`] for one job: builds its own [`WaveContext`].
pub fn modes_of(model: &ShellModel, c: &Conditions) -> Result<OnMesh<Modes>> {
    modes(&WaveContext::new(model, c.n), c)
}
