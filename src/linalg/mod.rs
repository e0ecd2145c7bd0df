//! Linear algebra below the shell: symmetric generalized eigenproblems
//! `K x = λ M x` of the assembled structure, dense (the test oracle, and the
//! full FE spectrum) and banded (only the eigenpairs a job needs).
//!
//! Sequential, no I/O: parallelism lives between jobs.

pub mod banded;
pub mod dense;
pub mod lanczos;
pub mod simd_state;
pub mod small_eigen;

pub use banded::{BandCholesky, BandLdlt, Banded};
pub use dense::{ScaledSymmetricEigen, SymmetricEigen, symmetric_generalized_eigen};
pub use lanczos::lowest_eigenpairs;
