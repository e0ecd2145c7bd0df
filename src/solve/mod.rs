//! Modal bases and the flutter search.

pub mod flutter;

/// The eigen solvers moved to [`crate::linalg`] (below `shell/`, which needs them).
pub mod eigen {
    pub use crate::linalg::dense::*;
}
