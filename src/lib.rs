//! shellflutter: vibration and supersonic flutter of thin circular cylindrical
//! shells by Sanders hybrid finite elements and piston theory (SPEC.md).
//!
//! Kernel modules (`shell`, `solve`, …) do no I/O and start no threads;
//! parallelism lives between jobs, in `study`.

pub mod aero;
pub mod error;
pub mod linalg;
pub mod nonlinear;
pub mod quadrature;
pub mod samples;
pub mod shell;
pub mod solve;

pub use error::{Error, Result};
pub mod reference;
pub mod study;
