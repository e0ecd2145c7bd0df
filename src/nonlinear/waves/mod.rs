//! Standing and travelling waves of the perfect shell, and the nonlinear
//! flutter boundary (Golubitsky, Stewart & Schaeffer vol. II ch. XVII: at the
//! Hopf point of an O(2)-symmetric system both waves are born).
//!
//! ```text
//! symmetry      O2Action: rotation θ → θ + φ, reflection θ → −θ on the modal coordinates;
//!               FixedSubspace: the system on the reflection-fixed subspace (standing waves)
//! travelling    travelling waves as relative equilibria  q(t) = R(c t) q₀
//! bifurcation   standing waves' multipliers in the whole basis, test functions, located
//!               folds, tori and branch points of either wave
//! branches      both branches from one Hopf point, the lowest stable limit cycle,
//!               its time-simulation witness
//! imperfect     the imperfect shell's branches from each of its Hopf points in the whole
//!               basis (what the imperfection leaves of O(2); no relative equilibria)
//! ```
//!
//! Each file imports only from those above it in this list, and from
//! [`super::orbits`] and [`super::model`].

pub mod bifurcation;
pub mod branches;
pub mod imperfect;
pub mod symmetry;
pub mod travelling;
