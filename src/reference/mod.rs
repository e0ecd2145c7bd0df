//! Independent closed-form and semi-analytical reference solutions for
//! simply supported (shear-diaphragm) shells.
//!
//! These modules are the independent check of the hybrid finite element: they
//! share only the physics conventions of SPEC §2 (Sanders strains, initial
//! stress of seed Eq. 9–11, piston theory of seed Eq. 16) and none of its code.
//! They use trigonometric axial functions, which satisfy the shear-diaphragm
//! conditions `v = w = 0`, `N_x = M_x = 0` at `x = 0, L` exactly.
//!
//! - [`ss_closed_form`]: exact natural frequencies (3×3 eigenproblem per m).
//! - [`galerkin_flutter`]: Galerkin flutter onset with first-order piston theory.
//! - [`oscillators`]: the Duffing period (elliptic integral) and Mathieu stability
//!   boundaries (characteristic values), for the periodic-orbit solvers.
//! - [`o2_hopf`]: an O(2)-symmetric oscillator pair with its Hopf normal form
//!   (standing and travelling waves, their stability) in closed form.
//! - [`donnell_backbone`]: nonlinear free-vibration backbone, Donnell shallow-shell
//!   theory with the Airy stress function (trigonometric Galerkin, exact integrals).
//! - [`donnell_lco`]: standing-wave limit cycles in supersonic flow on the same
//!   Donnell equations, third-order piston theory in closed form, the axisymmetric
//!   family condensed, orbits by trigonometric collocation.
//! - [`donnell_inplane`]: the in-plane field of a displacement model (v = 0 and
//!   N_x = 0 at the ends pointwise) for those equations, in place of the stress
//!   function, condensed exactly in trigonometric series.
//! - [`donnell_imperfect`]: linear vibration of the shell with a stress-free
//!   radial imperfection w₀ in Donnell's strains, the in-plane field condensed
//!   exactly in trigonometric series (Donnell or Sanders curvatures): the split
//!   of the double pair and the frequency shifts.

pub mod donnell_backbone;
pub mod donnell_imperfect;
pub mod donnell_inplane;
pub mod donnell_lco;
mod donnell_trig;
pub mod galerkin_flutter;
pub mod o2_hopf;
pub mod oscillators;
pub mod ss_closed_form;

pub use galerkin_flutter::{
    GalerkinFlow, galerkin_flutter, galerkin_flutter_modal, galerkin_max_growth_rate,
};
pub use ss_closed_form::{RefShell, ss_frequencies_hz, ss_lowest_frequencies_hz, ss_stiffness_3x3};
