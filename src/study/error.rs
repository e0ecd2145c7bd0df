//! Errors of the study engine. [`StudyError::is_bad_input`] tells the binary
//! which ones are the user's input (exit code 2) and which are not (exit 1).

use std::path::PathBuf;

use thiserror::Error;

#[derive(Debug, Error)]
pub enum StudyError {
    /// The study file is not valid TOML or does not match the schema
    /// (unknown key, wrong type).
    #[error("{file}: {}{message}{}", key_prefix(key), location_suffix(*line, *column))]
    Parse {
        file: String,
        key: Option<String>,
        message: String,
        line: Option<usize>,
        column: Option<usize>,
    },

    /// A value is out of its physical or logical range.
    #[error("{file}: {key} = {value}: {reason}")]
    Invalid {
        file: String,
        key: String,
        value: String,
        reason: String,
    },

    /// Several mistakes in one study file, each a `Parse` or an `Invalid`
    /// naming its key and value, in the order of the file's sections.
    #[error("{file}: {} mistakes:\n{}", errors.len(), indent_errors(errors))]
    Several {
        file: String,
        errors: Vec<StudyError>,
    },

    #[error(
        "{file}: the grid has {jobs} jobs, more than the cap of {cap}: \
         check the ranges, or pass --force to run it anyway"
    )]
    TooManyJobs { file: String, jobs: u128, cap: u64 },

    /// A grid of more jobs than a plan can index (2^64 − 1), `--force` or
    /// not; `jobs` is `None` past 2^128.
    #[error(
        "{file}: the grid has {}, more than a plan can index (2^64 - 1 jobs, --force or not): \
         check the ranges",
        match jobs { Some(j) => format!("{j} jobs"), None => "more than 2^128 jobs".to_string() }
    )]
    PlanTooLarge { file: String, jobs: Option<u128> },

    #[error("cannot read study file {path}: {source}")]
    ReadStudy {
        path: PathBuf,
        source: std::io::Error,
    },

    #[error("invalid --shard {value:?}: {reason}")]
    Shard { value: String, reason: String },

    #[error(
        "{out} is being written by another run: its OS lock is held ({lock}: {holder}); \
         wait for that run to end, or write elsewhere with --out"
    )]
    Locked {
        out: PathBuf,
        lock: PathBuf,
        /// What the lock file says about its holder (pid, host), for people.
        holder: String,
    },

    /// `run` on an output whose meta names another plan.
    #[error(
        "{out} holds records of another plan ({meta}: plan {old}; this study: plan {new}); \
         what changed:\n{}\nrefusing to mix them: rerun with --fresh to start over, \
         or choose another --out",
        indent(changes)
    )]
    PlanChanged {
        out: PathBuf,
        meta: PathBuf,
        old: String,
        new: String,
        changes: Vec<String>,
    },

    /// `run` on an output without a meta (an older version wrote it) that
    /// holds records of no job of this plan.
    #[error(
        "{out} has no {meta} (written by an older shellflutter?) and {foreign} of its {records} \
         records are not jobs of this study's plan (another study, or the study changed); \
         refusing to mix them: rerun with --fresh to start over, or choose another --out"
    )]
    ForeignRecords {
        out: PathBuf,
        meta: PathBuf,
        records: u64,
        foreign: u64,
    },

    /// A write of the result file failed (disk full, file-size limit, I/O
    /// error); the file was cut after its last complete line.
    #[error(
        "writing {out}: {source}; the records on file are whole ({lines} written by this run; \
         a line torn by the failed write was cut): free space or raise the limit, then rerun \
         the same command to resume"
    )]
    Write {
        out: PathBuf,
        lines: u64,
        source: std::io::Error,
    },

    /// `--out` names a file that exists and is not a result file (a study
    /// file, a meta, a lock, any other text): it is left untouched.
    #[error("refusing to write into {out}: {reason}; choose another --out")]
    NotResults { out: PathBuf, reason: String },

    /// A meta whose study does not hash to its plan hash: edited by hand.
    #[error(
        "{meta} was changed after it was written: {}; its records were computed for the plan \
         it was written with, which it no longer describes: restore it, or rerun with --fresh",
        indent_inline(fields)
    )]
    MetaEdited { meta: PathBuf, fields: Vec<String> },

    /// A meta beside an output that is not a meta (torn, emptied, a stray
    /// byte, `null`, a key twice): never taken for a missing one.
    #[error(
        "{meta} is not a readable meta ({fault}): it was damaged since written; restore it \
         from a copy, delete it to have the output read as one without a meta (its records are \
         then verified against the study), or rerun with --fresh to start over"
    )]
    MetaCorrupt { meta: PathBuf, fault: String },

    /// A side file of an output (`.lock`, `.rejected`, `.meta.json`) that is
    /// a link or not a regular file: never followed, never written.
    #[error(
        "refusing to use {path}: {reason}; side files are never followed or replaced: remove \
         it, or choose another --out"
    )]
    SideFile { path: PathBuf, reason: String },

    /// The output was cut while this run wrote it (logrotate's
    /// copytruncate, `: > out`): `lost` records it held are gone.
    #[error(
        "{out} was cut while this run was writing it (from {was} to {now} bytes: logrotate's \
         copytruncate, `: > {out}`?): {lost} records it held are no longer in it; stopped \
         without writing past its new end, so that the loss is not silent: restore the file \
         from its copy if there is one, then rerun the same command to resume"
    )]
    OutputTruncated {
        out: PathBuf,
        was: u64,
        now: u64,
        lost: u64,
    },

    /// The output was deleted or replaced while this run wrote it.
    #[error(
        "{out} was deleted or replaced while this run was writing it: {lines} records this run \
         wrote are in no file; stopped so that they are not lost silently"
    )]
    OutputReplaced { out: PathBuf, lines: u64 },

    /// `new` asked to write a file that exists: it is left as it was.
    #[error(
        "{path} exists: not overwritten (give another file name, or `-` to print the template)"
    )]
    Exists { path: PathBuf },

    /// `table` / `plot --require-complete` on an incomplete plan.
    #[error("{0}")]
    Incomplete(String),

    #[error("{context}: {source}")]
    Io {
        context: String,
        source: std::io::Error,
    },

    #[error("plot: {0}")]
    Plot(String),

    #[error("{0}")]
    NoResults(String),
}

impl StudyError {
    /// True for errors in the study file or the arguments (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Self::Parse { .. }
                | Self::Invalid { .. }
                | Self::Several { .. }
                | Self::Exists { .. }
                | Self::TooManyJobs { .. }
                | Self::PlanTooLarge { .. }
                | Self::ReadStudy { .. }
                | Self::Shard { .. }
                | Self::PlanChanged { .. }
                | Self::ForeignRecords { .. }
                | Self::NotResults { .. }
                | Self::MetaEdited { .. }
                | Self::MetaCorrupt { .. }
                | Self::SideFile { .. }
        )
    }

    /// One error for the mistakes found in `file`: `None` when there are
    /// none, the mistake itself when there is one, else [`StudyError::Several`]
    /// (nested lists flattened).
    pub fn gather(file: &str, errors: Vec<StudyError>) -> Option<StudyError> {
        let mut flat: Vec<StudyError> = Vec::with_capacity(errors.len());
        for e in errors {
            match e {
                Self::Several { errors, .. } => flat.extend(errors),
                e => flat.push(e),
            }
        }
        match flat.len() {
            0 => None,
            1 => flat.pop(),
            _ => Some(Self::Several {
                file: file.to_string(),
                errors: flat,
            }),
        }
    }

    /// The mistakes one error stands for: the list of a
    /// [`StudyError::Several`], else the error alone.
    pub fn mistakes(&self) -> Vec<&StudyError> {
        match self {
            Self::Several { errors, .. } => errors.iter().collect(),
            e => vec![e],
        }
    }

    pub(crate) fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io {
            context: context.into(),
            source,
        }
    }
}

fn indent(lines: &[String]) -> String {
    lines
        .iter()
        .map(|l| format!("  {l}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Each mistake on its own line, without the file name it would repeat.
fn indent_errors(errors: &[StudyError]) -> String {
    errors
        .iter()
        .map(|e| {
            let text = e.to_string();
            let own = match e {
                StudyError::Parse { file, .. } | StudyError::Invalid { file, .. } => {
                    text.strip_prefix(&format!("{file}: ")).map(str::to_string)
                }
                _ => None,
            };
            format!("  {}", own.unwrap_or(text))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn indent_inline(fields: &[String]) -> String {
    fields.join("; ")
}

fn key_prefix(key: &Option<String>) -> String {
    key.as_ref().map(|k| format!("{k}: ")).unwrap_or_default()
}

fn location_suffix(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(" (line {l}, column {c})"),
        (Some(l), None) => format!(" (line {l})"),
        _ => String::new(),
    }
}
