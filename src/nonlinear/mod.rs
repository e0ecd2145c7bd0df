//! Nonlinear dynamics of the shell in a modal basis (seed §II–III, Eq. 16–24;
//! SPEC §2 "Nonlinear modal equations"): frequency–amplitude curves, limit
//! cycles by time simulation, and branches of periodic orbits continued from
//! the Hopf point with their stability, as standing and travelling waves.
//!
//! ```text
//! δ = Φ q,  max |w(φ_j)| = 1                                   (seed Eq. 22)
//! m_j q̈_j + m_j ω_j² q_j + ∂U_NL/∂q_j = Q_j(q, q̇),   Q_j = ∫∫ pa W_j Θ_j dA  (seed Eq. 19–20)
//! pa = −γ p∞ [ s + (γ+1)/4 s² + (γ+1)/12 s³ ],  s = M w,x + w,t/a∞  (seed Eq. 16)
//! ```
//!
//! Four rooms, each importing only from the ones above it in this list:
//!
//! - [`orbits`]: periodic orbits of any [`orbits::periodic::PeriodicSystem`]
//!   `ẏ = f(y, p)`: Fourier series, RK4, harmonic balance, shooting, Floquet
//!   multipliers, pseudo-arclength continuation in p∞ from the Hopf point.
//!   Nothing in it knows the shell.
//! - [`model`]: the shell's modal model: the basis (FE and Ritz modes), the
//!   force tensors of piston theory and of Donnell / Sanders–Koiter strains,
//!   the seed's uncoupled equation, the modal system
//!   ([`NonlinearModalSystem`], a `PeriodicSystem`) and its axisymmetric family
//!   condensed quasi-statically.
//! - [`waves`]: the O(2) symmetry of the perfect shell: fixed subspaces,
//!   travelling waves as relative equilibria, both wave branches, their
//!   bifurcations, the lowest stable limit cycle and its time-simulation witness.
//! - [`time`]: time-domain analyses: frequency–amplitude points by zero
//!   crossings, limit cycles by time simulation until the envelope settles.
//!
//! The names re-exported here are the public API the study layer and the
//! Python module build jobs from.

pub mod model;
pub mod orbits;
pub mod time;
pub mod waves;

pub use model::basis::BasisSpec;
pub use model::modes::{AxialRule, BasisMode, Trig};
pub use model::piston::{PistonForces, PistonQuadrature};
pub use model::structure::{InplaneBasis, StructureModel, StructureOptions, StructureTensors};
pub use model::system::{
    LEAD_ONLY_STRUCTURE_STEPS_PER_PERIOD, NonlinearModalSystem, NonlinearModel, NonlinearOptions,
    STRUCTURE_STEPS_PER_PERIOD, Start, default_start, default_steps_per_period,
    limit_cycle_steps_per_period, linear_onset, linear_onset_damped,
};
pub use model::tensors::PistonTensors;
pub use model::uncoupled::UncoupledCoefficients;
pub use time::lco::{LcoOptions, LcoStatus, LimitCycle};
pub use time::point::{NonlinearPoint, nonlinear_point};
