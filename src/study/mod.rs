//! Study engine (SPEC §3): parse and validate a study file, expand its grid
//! into jobs lazily, evaluate them on a rayon pool, stream one JSON line per
//! job, resume interrupted runs, and turn result files into tables and plots.
//!
//! Parallelism lives here, between jobs; each job runs the kernel
//! sequentially (faer with `Par::Seq`).

pub mod allocator;
pub mod analysis;
pub mod boundary;
pub mod collector;
pub mod error;
pub mod interrupt;
pub mod line;
pub mod plan;
pub mod plot;
pub mod provenance;
pub mod record;
pub mod results;
pub mod runner;
pub mod side_file;
pub mod spec;
pub mod table;
pub mod template;

pub use error::StudyError;
pub use plan::{GridPoint, Job, Plan, Shard};
pub use record::{Outcome, Record};
pub use runner::{RunOptions, RunSummary, run};
pub use spec::{Analysis, Study};

/// `1 thread`, `2 threads`: a count and its noun, for messages.
pub fn counted(count: impl Into<u128>, one: &str, many: &str) -> String {
    let count = count.into();
    format!("{count} {}", if count == 1 { one } else { many })
}

/// A plan larger than this needs `--force`: a typo in a range (`step = 1e-6`)
/// should not start a month of work.
pub const MAX_JOBS_WITHOUT_FORCE: u64 = 1_000_000;
