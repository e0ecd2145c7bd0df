//! Modal bases and the flutter search.

pub mod flutter;
pub mod mesh;

/// The eigen solvers moved to [`crate::linalg`] (below `shell/`, which needs them).
pub mod eigen {
    pub use crate::linalg::dense::*;
}
