//! Periodic orbits of the imperfect shell ([`ImperfectShell`]): the branches
//! born at each of its Hopf points, in the whole basis, with their Floquet
//! multipliers there, and the lowest stable limit cycle over them.
//!
//! ```text
//! system   ImperfectOscillation: ẋ = f(x + y_s(p), p), x the displacement from the static
//!          equilibrium y_s(p∞) (model::imperfection); amplitudes are those of x
//! start    each Hopf point of ImperfectShell::hopf_points (a split pair gives two); the
//!          critical eigenvector about y_s is the first harmonic, x = 0 (q = q_s) the mean
//!          (continuation::continue_branch_until, the perfect shell's start and steps)
//! lead     the lead mode or its sin companion, whichever the critical eigenvector moves more
//! orbits   harmonic balance in the whole basis; stability: the whole basis' monodromy
//! ```
//!
//! **What the imperfection leaves of O(2).** The perfect shell is equivariant
//! under every rotation R(φ) and the reflection κ: θ → −θ (symmetry.rs). A
//! single shape w₀ = A cos kθ keeps κ and the rotations by multiples of
//! 2π/k; R(π/k) maps w₀ to −w₀, so it maps the model of A to the model of
//! −A (a shape's sign is a rotation); a sin kθ shape keeps the reflection
//! about θ = π/(2k) instead of κ; shapes of several k keep what they share.
//! For k = 2n (the shape that splits the (cos nθ, sin nθ) pair at first
//! order) two reflections survive, κ and κ R(π/n) (θ → π/n − θ), whose fixed
//! subspaces hold the two split Hopf points' eigenvectors: {cos nθ, cos 2nθ,
//! n = 0} and {sin nθ, cos 2nθ, n = 0}. Of the perfect shell's circle of
//! standing waves (one per orientation) these two survive, pinned to the
//! imperfection with their antinodes on its crests or a quarter wave
//! away, now two branches from two Hopf points.
//!
//! **What replaces the relative-equilibrium shortcut.** A travelling wave of
//! the perfect shell is a relative equilibrium, `q(t) = R(c t) q₀`: one
//! algebraic solve for (q₀, c) instead of an orbit (travelling.rs). It rests
//! on the continuous rotations, which an imperfection of k > 0 breaks: a
//! pattern rotating past w₀ sees its stiffness change with the angle, so
//! there is no travelling wave of constant shape; what is left of it is
//! genuinely periodic (or quasi-periodic) in the whole basis. Every branch
//! here is therefore an orbit of the harmonic balance in the whole basis,
//! and no orbit is assumed to lie on a fixed subspace (those of a cos 2nθ
//! shape hold the two branches to round-off: `tests/nonlinear_imperfect_orbits.rs`
//! checks it, it is not used). An axisymmetric shape (k = 0) keeps O(2):
//! there the perfect shell's wave analysis applies unchanged to the
//! imperfect field.

use crate::error::{Error, Result};
use crate::nonlinear::model::imperfection::{ImperfectOscillation, ImperfectShell};
use crate::nonlinear::orbits::continuation::{
    BranchEnd, ContinuationOptions, HopfType, continue_branch_until,
};
use crate::nonlinear::orbits::periodic::{PeriodicOrbit, PeriodicSystem};

/// The branch born at one Hopf point of the imperfect shell.
#[derive(Debug, Clone)]
pub struct ImperfectBranch {
    /// The Hopf point: p∞ and ω (rad/s).
    pub p_c: f64,
    pub omega: f64,
    /// The basis coordinate the amplitudes are measured on.
    pub lead: usize,
    pub hopf_type: HopfType,
    /// Orbits of x (about the static equilibrium), stability in the whole basis.
    pub orbits: Vec<PeriodicOrbit>,
    pub end: BranchEnd,
}

/// The lowest stable limit cycle over the branches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImperfectStable {
    /// Index of the branch (0: born at the first Hopf point).
    pub branch: usize,
    pub p_inf: f64,
    /// A/h about the static equilibrium (0: the Hopf point of a
    /// supercritical branch whose first orbit is stable).
    pub amplitude: f64,
    pub freq_hz: f64,
}

/// The coordinate an orbit born at `(p_c, ω)` of `osc` is measured on: of
/// the shell's lead mode and its sin companion (same n and axial shape),
/// the one with the larger component in the critical eigenvector about the
/// static equilibrium (for a cos-only shape the eigenvector is even or odd
/// under κ, so one of the two is zero).
pub fn branch_lead(osc: &ImperfectOscillation<'_>, p_c: f64, omega: f64) -> Result<usize> {
    let shell = osc.shell();
    let basis = &shell.system.basis;
    let lead = shell.system.lead;
    let l = &basis[lead];
    let companion = basis
        .iter()
        .position(|m| m.n == l.n && m.axial == l.axial && m.trig != l.trig && m.n > 0);
    let Some(companion) = companion else {
        return Ok(lead);
    };
    let n2 = 2 * osc.coordinates();
    let a = osc.vector_field_jacobian(p_c, &vec![0.0; n2]);
    let evd = a.eigen().map_err(|e| Error::Eigen(format!("{e:?}")))?;
    let ev = evd.S().column_vector();
    let best = (0..n2)
        .min_by(|&i, &j| {
            let d = |k: usize| ev[k].re.abs() + (ev[k].im - omega).abs();
            d(i).total_cmp(&d(j))
        })
        .ok_or_else(|| Error::Other("imperfection: empty basis".into()))?;
    let u = evd.U();
    Ok(if u[(companion, best)].norm() > u[(lead, best)].norm() {
        companion
    } else {
        lead
    })
}

/// The branches born at the first `count` Hopf points of `shell` in
/// (0, `p_max`] (bisected to `rel`), each continued by `opts` (with
/// `opts.stop`, ending where [`crate::nonlinear::orbits::continuation::BranchStop`]
/// says, each orbit's stability the whole basis'). An error for the
/// perfect shell (every amplitude zero): its pair is double, the waves of
/// [`super::branches`] are its orbits.
pub fn imperfect_branches(
    shell: &ImperfectShell,
    p_max: f64,
    count: usize,
    rel: f64,
    opts: &ContinuationOptions,
) -> Result<Vec<ImperfectBranch>> {
    if shell.terms.is_none() {
        return Err(Error::Other(
            "imperfection: every amplitude is zero; the perfect shell's double Hopf point has \
             the standing and travelling waves of its O(2) symmetry"
                .into(),
        ));
    }
    let hopf = shell.hopf_points(p_max, count, rel)?;
    hopf.into_iter()
        .map(|(p_c, omega)| {
            let lead = branch_lead(&ImperfectOscillation::new(shell), p_c, omega)?;
            let osc = ImperfectOscillation::new(shell).with_lead(lead);
            let (orbits, end) = continue_branch_until(&osc, p_c, omega, opts, |o| Ok(o.stable))?;
            let hopf_type = HopfType::from_first_orbit(p_c, orbits[0].p_inf);
            Ok(ImperfectBranch {
                p_c,
                omega,
                lead,
                hopf_type,
                orbits,
                end,
            })
        })
        .collect()
}

/// The lowest p∞ of an orbit stable in the whole basis over `branches`, or
/// the Hopf point of a supercritical branch whose first orbit is stable
/// (its stable orbits shrink onto it); `None` when no orbit is stable. The
/// perfect shell's rule ([`super::branches::lowest_stable`]) without its
/// located bifurcations, which are not searched for here.
pub fn lowest_stable_imperfect(branches: &[ImperfectBranch]) -> Option<ImperfectStable> {
    let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
    let mut best: Option<ImperfectStable> = None;
    for (k, b) in branches.iter().enumerate() {
        let mut offer = |p: ImperfectStable| {
            if best.is_none_or(|x| p.p_inf < x.p_inf) {
                best = Some(p);
            }
        };
        if b.hopf_type == HopfType::Supercritical && b.orbits.first().is_some_and(|o| o.stable) {
            offer(ImperfectStable {
                branch: k,
                p_inf: b.p_c,
                amplitude: 0.0,
                freq_hz: hz(b.omega),
            });
        }
        for o in b.orbits.iter().filter(|o| o.stable) {
            offer(ImperfectStable {
                branch: k,
                p_inf: o.p_inf,
                amplitude: o.amplitude,
                freq_hz: o.freq_hz(),
            });
        }
    }
    best
}
