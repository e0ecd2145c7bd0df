//! Periodic orbits of a system `ẏ = f(y, p)`, `y = (q, q̇)`, in one parameter p
//! (p∞ for the shell), whatever the system: the shell's modal system, its
//! restrictions to fixed subspaces, or the small oscillators of the tests.
//!
//! ```text
//! fourier            q(τ) = Q₀ + Σ_k (Q_ck cos kτ + Q_sk sin kτ)       the orbit's stored form
//! periodic           PeriodicSystem, PeriodicOrbit, Floquet multipliers of a monodromy
//! rk4                RK4 steps and the cubic Hermite interpolant of a step
//! harmonic_balance   R(Q, ω, p) = ω² D² Q − G(Q, ω, p) = 0 by Newton, AFT forces; monodromies
//! whole_series       pseudo-arclength steps in the whole series (Q/h, T/T₀, p/p_c)
//! branch_end         where and why a branch ends: stop rules, BranchEnd
//! continuation       Hopf point, shooting, pseudo-arclength branches through folds
//! ```
//!
//! Each file imports only from those above it in this list.

mod branch_end;
pub mod continuation;
pub mod fourier;
pub mod harmonic_balance;
pub mod periodic;
pub mod rk4;
mod whole_series;
