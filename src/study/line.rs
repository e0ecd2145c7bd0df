//! One result line as it is on file, and what makes it trustworthy.
//!
//! A record is written as one JSON object on one line, sealed by a last
//! field `"check"`: 64-bit FNV-1a of the line as it would read without that
//! field (`…,"check":"<16 hex>"}` → `…}`). A line counts as a record only
//! when
//!
//! - it is exactly one JSON object (two records joined on one line, a torn
//!   one, or any other text fail the parse),
//! - its seal matches (any byte changed inside a sealed line fails it; lines
//!   of versions before the seal have none and are taken on their parse), and
//! - for a given plan ([`JobFields::verify`]): it names this plan and its
//!   analysis, its parameters hash to its id (a record carrying another
//!   job's id is not that job), and they are a point of the plan's grid (a
//!   record of a point outside the grid, however well labelled, is no job).
//!
//! What the seal protects against: accidents (a flipped bit, a torn or
//! joined write, an editor's slip, a line of another file pasted in). What
//! it does not: someone who can write the file can recompute the seal of a
//! line they changed, since FNV-1a has no key. A changed parameter is still
//! found (the id, the grid); a changed result value with a recomputed seal
//! is not, and cannot be by any check without a secret.

use serde::Deserialize;

use crate::study::plan::{JobId, Plan};
use crate::study::spec::Analysis;

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// `,"check":"` + 16 hex digits + `"}`.
const SEAL_LEN: usize = 28;
const SEAL_PREFIX: &[u8] = br#","check":""#;

fn fnv1a(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(FNV_PRIME);
    }
    h
}

/// 64-bit FNV-1a of `bytes` (the seals of lines and metas).
pub fn fnv1a_64(bytes: &[u8]) -> u64 {
    fnv1a(FNV_OFFSET, bytes)
}

/// Whether a line ends in a seal of the right form (whether it holds is
/// [`check_seal`]'s question): lines written by a version that seals.
pub fn carries_seal(body: &[u8]) -> bool {
    body.len() >= SEAL_LEN && {
        let tail = &body[body.len() - SEAL_LEN..];
        tail.starts_with(SEAL_PREFIX)
            && tail.ends_with(b"\"}")
            && tail[SEAL_PREFIX.len()..SEAL_LEN - 2]
                .iter()
                .all(u8::is_ascii_hexdigit)
    }
}

/// The seal of a line without it (the text up to its closing `}`, included).
fn seal_of(unsealed: &[u8]) -> u64 {
    fnv1a(FNV_OFFSET, unsealed)
}

/// Appends the seal to one JSON object's text (no newline).
pub fn seal(mut line: Vec<u8>) -> Vec<u8> {
    debug_assert_eq!(line.last(), Some(&b'}'));
    let check = seal_of(&line);
    line.pop();
    line.extend_from_slice(SEAL_PREFIX);
    line.extend_from_slice(format!("{check:016x}").as_bytes());
    line.extend_from_slice(b"\"}");
    line
}

/// Why a line is not a record.
#[derive(Debug, Clone, PartialEq)]
pub enum LineFault {
    /// Not one JSON object with a record's job fields (the parse error).
    NotARecord(String),
    /// Sealed, but some byte of it changed.
    SealBroken,
    /// A record of another plan (its `plan`).
    OtherPlan(String),
    /// Its parameters hash to another id than the one it carries.
    IdMismatch { id: String, expected: JobId },
    /// A record of another analysis than the plan's (its `analysis`).
    OtherAnalysis { found: Analysis, plan: Analysis },
    /// Its parameters are no point of the plan's grid (`n = 3, pm = 0.25`).
    NotInPlan(String),
    /// A second line of a job already read (the first is kept).
    Duplicate(JobId),
}

impl std::fmt::Display for LineFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LineFault::NotARecord(e) => write!(f, "not a record ({e})"),
            LineFault::SealBroken => {
                write!(
                    f,
                    "its \"check\" does not match its text (changed since written)"
                )
            }
            LineFault::OtherPlan(p) => write!(f, "a record of another plan ({p})"),
            LineFault::IdMismatch { id, expected } => write!(
                f,
                "its parameters are those of job {expected}, not of its id {id}"
            ),
            LineFault::OtherAnalysis { found, plan } => write!(
                f,
                "a record of analysis \"{found}\", and this plan's analysis is \"{plan}\""
            ),
            LineFault::NotInPlan(params) => write!(
                f,
                "its parameters ({params}) are no point of this plan's grid"
            ),
            LineFault::Duplicate(id) => write!(f, "a second record of job {id}"),
        }
    }
}

/// Whether a line's seal holds. `required`: the file's meta says its lines
/// are sealed, so a line without a seal is a changed one; otherwise (files
/// of versions before the seal) a line without one is read on its parse.
pub fn check_seal(body: &[u8], required: bool) -> Result<(), LineFault> {
    let unsealed = if required {
        Err(LineFault::SealBroken)
    } else {
        Ok(())
    };
    let Some(at) = body.len().checked_sub(SEAL_LEN) else {
        return unsealed;
    };
    let (text, tail) = body.split_at(at);
    if !tail.starts_with(SEAL_PREFIX) || !tail.ends_with(b"\"}") {
        return unsealed;
    }
    let hex = &tail[SEAL_PREFIX.len()..SEAL_LEN - 2];
    let written = std::str::from_utf8(hex)
        .ok()
        .and_then(|h| u64::from_str_radix(h, 16).ok());
    let mut unsealed = Vec::with_capacity(text.len() + 1);
    unsealed.extend_from_slice(text);
    unsealed.push(b'}');
    if written == Some(seal_of(&unsealed)) {
        Ok(())
    } else {
        Err(LineFault::SealBroken)
    }
}

/// The fields of a record that name its job.
#[derive(Debug, Clone, Deserialize)]
pub struct JobFields {
    pub id: String,
    #[serde(default)]
    pub plan: Option<String>,
    pub analysis: Analysis,
    pub n: usize,
    pub pm: f64,
    pub px: f64,
    #[serde(default)]
    pub mach: Option<f64>,
    #[serde(default)]
    pub p_inf: Option<f64>,
    #[serde(default)]
    pub amplitude: Option<f64>,
    /// Limit-cycle records: the job's amplitude (their `amplitude` is the
    /// cycle's).
    #[serde(default)]
    pub disturbance: Option<f64>,
    /// A₀/h of a study with `grid.imperfection`.
    #[serde(default)]
    pub imperfection: Option<f64>,
}

impl JobFields {
    /// Reads a line: one JSON object with a record's job fields, its seal
    /// intact (`sealed`: the file's lines carry seals; see [`check_seal`]).
    pub fn parse(body: &[u8], sealed: bool) -> Result<JobFields, LineFault> {
        let fields = serde_json::from_slice::<JobFields>(body)
            .map_err(|e| LineFault::NotARecord(e.to_string()))?;
        check_seal(body, sealed)?;
        Ok(fields)
    }

    /// The job id, if it is a well-formed one.
    pub fn job_id(&self) -> Option<JobId> {
        (self.id.len() == 16)
            .then(|| self.id.parse::<JobId>().ok())
            .flatten()
    }

    /// That the record is a job of `plan` (short hash `plan_short`): same
    /// plan, same analysis, parameters that hash to its id and that are a
    /// point of the plan's grid. Gives the job's id and plan index.
    pub fn verify(&self, plan: &Plan, plan_short: &str) -> Result<(JobId, u64), LineFault> {
        if let Some(p) = &self.plan
            && p != plan_short
        {
            return Err(LineFault::OtherPlan(p.clone()));
        }
        let analysis = plan.study().analysis;
        if self.analysis != analysis {
            return Err(LineFault::OtherAnalysis {
                found: self.analysis,
                plan: analysis,
            });
        }
        let point = crate::study::GridPoint {
            mach: self.mach,
            p_inf: self.p_inf,
            amplitude: self.disturbance.or(self.amplitude),
            imperfection: self.imperfection,
            ..crate::study::GridPoint::new(self.n, self.pm, self.px)
        };
        let expected = plan.job_id_for(&point);
        let id = match self.job_id() {
            Some(id) if id == expected => id,
            _ => {
                return Err(LineFault::IdMismatch {
                    id: self.id.clone(),
                    expected,
                });
            }
        };
        match plan.index_of(&point) {
            Some(index) => Ok((id, index)),
            None => Err(LineFault::NotInPlan(self.describe(plan))),
        }
    }

    /// `n = 3, pm = 0.25, px = 0`, and the other keys of the plan's grid.
    fn describe(&self, plan: &Plan) -> String {
        use crate::study::spec::GridKey;
        let amplitude = self.disturbance.or(self.amplitude);
        let show = |x: Option<f64>| x.map_or("(absent)".to_string(), |x| format!("{x}"));
        plan.axes()
            .iter()
            .map(|(key, _)| {
                let value = match key {
                    GridKey::N => self.n.to_string(),
                    GridKey::Pm => show(Some(self.pm)),
                    GridKey::Px => show(Some(self.px)),
                    GridKey::Mach => show(self.mach),
                    GridKey::PInf => show(self.p_inf),
                    GridKey::Amplitude => show(amplitude),
                    GridKey::Imperfection => show(self.imperfection),
                };
                format!("{} = {value}", key.name())
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seal_holds_and_any_changed_byte_breaks_it() {
        let line = seal(br#"{"id":"00000000000000ab","analysis":"modes","n":3,"pm":0.0,"px":0.0,"mach":null,"status":"ok","freqs_hz":[1725.1815291385615]}"#.to_vec());
        assert!(line.ends_with(b"\"}"));
        assert_eq!(check_seal(&line, true), Ok(()));
        let f = JobFields::parse(&line, true).unwrap();
        assert_eq!((f.n, f.analysis), (3, Analysis::Modes));
        for i in 0..line.len() {
            let mut bad = line.clone();
            bad[i] ^= 0x01;
            assert!(
                JobFields::parse(&bad, true).is_err(),
                "byte {i} ({:?}) changed and still read",
                line[i] as char
            );
        }
        // Two sealed lines joined: one JSON parse fails on the second object.
        let mut joined = line.clone();
        joined.extend_from_slice(&line);
        assert!(matches!(
            JobFields::parse(&joined, true),
            Err(LineFault::NotARecord(_)) | Err(LineFault::SealBroken)
        ));
        // An unsealed line is read on its parse in a file of an older
        // version, and is a changed line in a file whose lines are sealed.
        let old = br#"{"id":"00000000000000ab","analysis":"modes","n":3,"pm":0.0,"px":0.0}"#;
        assert!(JobFields::parse(old, false).is_ok());
        assert_eq!(
            JobFields::parse(old, true).unwrap_err(),
            LineFault::SealBroken
        );
        assert!(JobFields::parse(&line, false).is_ok());
        let mut bad = line.clone();
        bad[5] ^= 1;
        assert!(
            JobFields::parse(&bad, false).is_err(),
            "a present seal is checked"
        );
    }
}
