//! The planner: a study's grid as a lazy, deterministic sequence of jobs.
//!
//! Job `index` runs over the mixed-radix product of the used grid axes, n
//! outermost and amplitude innermost, so consecutive jobs share n (and the
//! structural system built for it). Nothing is materialised: a job is
//! decoded from its index on demand.

use std::fmt;
use std::str::FromStr;

use crate::study::error::StudyError;
use crate::study::spec::{Axis, GridKey, Study};

/// One design point of a study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Job {
    /// Position in the full (unsharded) plan.
    pub index: u64,
    /// Stable hash of the study's physics and this job's parameters.
    pub id: JobId,
    pub n: usize,
    pub pm: f64,
    pub px: f64,
    /// `None` when the analysis does not use the key.
    pub mach: Option<f64>,
    pub p_inf: Option<f64>,
    pub amplitude: Option<f64>,
    /// A₀/h of a study with `grid.imperfection` (`None` without the axis).
    pub imperfection: Option<f64>,
}

impl Job {
    /// Its parameters.
    pub fn point(&self) -> GridPoint {
        GridPoint {
            n: self.n,
            pm: self.pm,
            px: self.px,
            mach: self.mach,
            p_inf: self.p_inf,
            amplitude: self.amplitude,
            imperfection: self.imperfection,
        }
    }
}

/// A job id: 64-bit FNV-1a of a canonical text, shown as 16 hex digits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JobId(pub u64);

impl fmt::Display for JobId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}

impl FromStr for JobId {
    type Err = std::num::ParseIntError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        u64::from_str_radix(s, 16).map(JobId)
    }
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

fn fnv1a(mut state: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        state ^= b as u64;
        state = state.wrapping_mul(FNV_PRIME);
    }
    state
}

/// The same text as [`bits`](crate::study::spec::identity::bits), on the stack.
fn hex_bits(x: f64) -> [u8; 16] {
    let x = if x == 0.0 { 0.0 } else { x };
    let b = x.to_bits();
    let mut out = [0u8; 16];
    for (i, o) in out.iter_mut().enumerate() {
        let nibble = (b >> (60 - 4 * i)) & 0xf;
        *o = b"0123456789abcdef"[nibble as usize];
    }
    out
}

/// The position of `x` on `axis` (bit for bit, −0 as +0), if it is one of
/// its values.
pub fn position_on(axis: &Axis, x: f64) -> Option<u64> {
    let same = |v: f64| hex_bits(v) == hex_bits(x);
    match axis {
        Axis::List(v) => v.iter().position(|&v| same(v)).map(|i| i as u64),
        Axis::Linear {
            from, step, count, ..
        } => {
            let k = ((x - from) / step).round();
            if !k.is_finite() {
                return None;
            }
            // Round-off of `from + i·step` can put x one position off.
            let k = k as i128;
            (k - 1..=k + 1)
                .filter(|&i| i >= 0 && i < *count as i128)
                .map(|i| i as u64)
                .find(|&i| same(axis.get(i)))
        }
    }
}

/// `--shard K/N`: the jobs whose index `i` has `i % N == K − 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based.
    pub k: u64,
    pub n: u64,
}

impl Shard {
    pub const ALL: Shard = Shard { k: 1, n: 1 };
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for Shard {
    type Err = StudyError;
    fn from_str(s: &str) -> Result<Self, StudyError> {
        let bad = |reason: &str| StudyError::Shard {
            value: s.to_string(),
            reason: reason.to_string(),
        };
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| bad("expected K/N, e.g. 2/8"))?;
        let k: u64 = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a positive integer"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a positive integer"))?;
        if n == 0 {
            return Err(bad("N must be >= 1"));
        }
        if k == 0 || k > n {
            return Err(bad("K must lie in 1..=N"));
        }
        Ok(Shard { k, n })
    }
}

/// The parameters of one point of a grid, every key a grid may have (the
/// keys after `px` absent unless the grid has them): what
/// [`Plan::job_id_for`] and [`Plan::index_of`] look up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridPoint {
    pub n: usize,
    pub pm: f64,
    pub px: f64,
    pub mach: Option<f64>,
    pub p_inf: Option<f64>,
    pub amplitude: Option<f64>,
    pub imperfection: Option<f64>,
}

impl GridPoint {
    /// (n, pm, px), no other key.
    pub fn new(n: usize, pm: f64, px: f64) -> Self {
        Self {
            n,
            pm,
            px,
            mach: None,
            p_inf: None,
            amplitude: None,
            imperfection: None,
        }
    }
}

/// The expanded (lazily) grid of a study.
#[derive(Debug, Clone)]
pub struct Plan<'a> {
    study: &'a Study,
    /// The used axes in plan order, with their keys.
    axes: Vec<(GridKey, &'a Axis)>,
    total: u64,
    /// FNV state after hashing the study's physics key.
    physics_hash: u64,
}

impl<'a> Plan<'a> {
    /// Fails only if the job count does not fit in 64 bits, the most a plan
    /// can index, `--force` or not (the cap of
    /// [`crate::study::MAX_JOBS_WITHOUT_FORCE`] is the caller's business).
    pub fn new(study: &'a Study, file: &str) -> Result<Plan<'a>, StudyError> {
        let axes: Vec<(GridKey, &Axis)> = GridKey::ALL
            .iter()
            .filter_map(|&k| study.grid.axis(k).map(|a| (k, a)))
            .collect();
        // The product of the axes' lengths, exact: `None` past u128.
        let jobs = axes
            .iter()
            .try_fold(1u128, |acc, (_, a)| acc.checked_mul(a.len() as u128));
        let total =
            jobs.and_then(|j| u64::try_from(j).ok())
                .ok_or_else(|| StudyError::PlanTooLarge {
                    file: file.to_string(),
                    jobs,
                })?;
        let physics_hash = fnv1a(FNV_OFFSET, study.physics_key().as_bytes());
        Ok(Plan {
            study,
            axes,
            total,
            physics_hash,
        })
    }

    pub fn study(&self) -> &'a Study {
        self.study
    }

    /// Jobs in the whole plan.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Jobs in one shard.
    pub fn shard_len(&self, shard: Shard) -> u64 {
        let first = shard.k - 1;
        if self.total > first {
            (self.total - first).div_ceil(shard.n)
        } else {
            0
        }
    }

    /// The axes in plan order.
    pub fn axes(&self) -> &[(GridKey, &'a Axis)] {
        &self.axes
    }

    /// Decodes job `index` (< total).
    pub fn job(&self, index: u64) -> Job {
        debug_assert!(index < self.total);
        let mut job = Job {
            index,
            id: JobId(0),
            n: 0,
            pm: 0.0,
            px: 0.0,
            mach: None,
            p_inf: None,
            amplitude: None,
            imperfection: None,
        };
        let mut rest = index;
        for &(key, axis) in self.axes.iter().rev() {
            let len = axis.len();
            let v = axis.get(rest % len);
            rest /= len;
            match key {
                GridKey::N => job.n = v as usize,
                GridKey::Pm => job.pm = v,
                GridKey::Px => job.px = v,
                GridKey::Mach => job.mach = Some(v),
                GridKey::PInf => job.p_inf = Some(v),
                GridKey::Amplitude => job.amplitude = Some(v),
                GridKey::Imperfection => job.imperfection = Some(v),
            }
        }
        job.id = self.job_id(&job);
        job
    }

    /// The id of a job: FNV-1a of the physics key followed by the text
    /// `;job;n=N;pm=B;px=B;mach=B;p_inf=B;amplitude=B`, each B the 16 hex
    /// digits of the float's bits, or `-` for a key the analysis does not
    /// use, then `;imperfection=B` when the grid has that axis. Hashed piece by piece: no allocation per job.
    pub fn job_id(&self, job: &Job) -> JobId {
        let mut h = fnv1a(self.physics_hash, b";job;n=");
        h = fnv1a(h, job.n.to_string().as_bytes());
        for (key, value) in [
            (&b";pm="[..], Some(job.pm)),
            (b";px=", Some(job.px)),
            (b";mach=", job.mach),
            (b";p_inf=", job.p_inf),
            (b";amplitude=", job.amplitude),
        ] {
            h = fnv1a(h, key);
            h = match value {
                Some(x) => fnv1a(h, &hex_bits(x)),
                None => fnv1a(h, b"-"),
            };
        }
        // Only on the axis: the ids of perfect shells stay.
        if let Some(x) = job.imperfection {
            h = fnv1a(h, b";imperfection=");
            h = fnv1a(h, &hex_bits(x));
        }
        JobId(h)
    }

    /// The id a job of this plan at `point` has; the keys the plan's grid
    /// does not have are left out, as [`Plan::job`] leaves them.
    pub fn job_id_for(&self, point: &GridPoint) -> JobId {
        let grid = &self.study.grid;
        self.job_id(&Job {
            index: 0,
            id: JobId(0),
            n: point.n,
            pm: point.pm,
            px: point.px,
            mach: point.mach.filter(|_| grid.mach.is_some()),
            p_inf: point.p_inf.filter(|_| grid.p_inf.is_some()),
            amplitude: point.amplitude.filter(|_| grid.amplitude.is_some()),
            imperfection: point.imperfection.filter(|_| grid.imperfection.is_some()),
        })
    }

    /// The plan index of the job at `point`, or `None` when it is no job of
    /// this plan: a value not on its axis (compared bit for bit, −0 as +0,
    /// as in the ids), or a key the grid has missing from it. Keys the grid
    /// does not have are ignored, as by [`Plan::job_id_for`]. Decides
    /// membership without expanding the plan: a range's position is found
    /// by division and checked by [`Axis::get`].
    pub fn index_of(&self, point: &GridPoint) -> Option<u64> {
        let n = point.n;
        let mut index = 0u64;
        for &(key, axis) in &self.axes {
            let value = match key {
                GridKey::N => Some(n as f64),
                GridKey::Pm => Some(point.pm),
                GridKey::Px => Some(point.px),
                GridKey::Mach => point.mach,
                GridKey::PInf => point.p_inf,
                GridKey::Amplitude => point.amplitude,
                GridKey::Imperfection => point.imperfection,
            }?;
            if key == GridKey::N && (n as f64) as usize != n {
                return None;
            }
            index = index * axis.len() + position_on(axis, value)?;
        }
        Some(index)
    }

    /// The jobs of one shard, in plan order, decoded one at a time.
    pub fn jobs(&self, shard: Shard) -> impl Iterator<Item = Job> + '_ {
        let start = (shard.k - 1).min(self.total);
        (start..self.total)
            .step_by(shard.n as usize)
            .map(move |i| self.job(i))
    }

    /// Distinct values of n in the plan (the structural systems to build).
    pub fn distinct_n(&self) -> u64 {
        self.study.grid.n.len()
    }

    /// Number of n-groups: runs of consecutive jobs with the same n.
    pub fn n_groups(&self) -> u64 {
        if self.total == 0 {
            0
        } else {
            self.study.grid.n.len()
        }
    }

    /// Plan index of position `p` within a shard.
    pub fn shard_index(&self, shard: Shard, p: u64) -> u64 {
        shard.k - 1 + p * shard.n
    }

    /// Positions within `shard` of the jobs of n-group `g` (see
    /// [`Plan::shard_index`]); empty if the shard has none of them.
    pub fn group_positions(&self, g: u64, shard: Shard) -> std::ops::Range<u64> {
        let per_group = self.total / self.study.grid.n.len();
        // The first position whose plan index is >= `index`.
        let first = |index: u64| index.saturating_sub(shard.k - 1).div_ceil(shard.n);
        let lo = first(g * per_group);
        let hi = first((g + 1) * per_group).max(lo);
        let len = self.shard_len(shard);
        lo.min(len)..hi.min(len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::spec::identity::bits;
    use std::collections::HashSet;

    fn study(grid: &str) -> Study {
        let text = format!(
            r#"
name = "t"
analysis = "nonlinear"
[shell]
E = 16.0e6
nu = 0.35
h = 0.004
L = 15.4
R = 8.0
rho = 0.000833
ends = ["clamped", "free"]
elements = 3
[flow]
a_inf = 8400.0
[grid]
{grid}
"#
        );
        Study::from_toml(&text, "t").unwrap()
    }

    #[test]
    fn order_is_n_outermost_amplitude_innermost() {
        let s = study(
            "n = [3, 4]\npm = [0, 1]\nmach = 3\namplitude = { from = 0.5, to = 1.0, count = 2 }",
        );
        let p = Plan::new(&s, "t").unwrap();
        assert_eq!(p.total(), 8);
        let jobs: Vec<Job> = p.jobs(Shard::ALL).collect();
        assert_eq!(jobs[0].n, 3);
        assert_eq!((jobs[0].pm, jobs[0].amplitude), (0.0, Some(0.5)));
        assert_eq!((jobs[1].pm, jobs[1].amplitude), (0.0, Some(1.0)));
        assert_eq!((jobs[2].pm, jobs[2].amplitude), (1.0, Some(0.5)));
        assert_eq!(jobs[4].n, 4);
        assert_eq!(jobs[7].mach, Some(3.0));
        assert!(jobs.iter().all(|j| j.p_inf.is_none()));
        let ids: HashSet<JobId> = jobs.iter().map(|j| j.id).collect();
        assert_eq!(ids.len(), 8);
    }

    #[test]
    fn shards_partition_the_plan() {
        let s = study("n = { from = 1, to = 7, step = 1 }\nmach = [2, 3]\namplitude = 1");
        let p = Plan::new(&s, "t").unwrap();
        let all: Vec<u64> = p.jobs(Shard::ALL).map(|j| j.index).collect();
        let mut merged = Vec::new();
        for k in 1..=3 {
            let shard = Shard { k, n: 3 };
            let part: Vec<u64> = p.jobs(shard).map(|j| j.index).collect();
            assert_eq!(part.len() as u64, p.shard_len(shard));
            assert!(part.iter().all(|i| i % 3 == k - 1));
            merged.extend(part);
        }
        merged.sort();
        assert_eq!(merged, all);
        let big = Shard { k: 20, n: 20 };
        assert_eq!(p.shard_len(big), 0);
        assert_eq!(p.jobs(big).count(), 0);
    }

    #[test]
    fn groups_cover_each_shard_by_n() {
        let s = study("n = [4, 5, 6, 7]\npm = [0, 1, 2]\nmach = 3\namplitude = 1");
        let p = Plan::new(&s, "t").unwrap();
        for shard in [
            Shard::ALL,
            Shard { k: 1, n: 5 },
            Shard { k: 5, n: 5 },
            Shard { k: 2, n: 13 },
        ] {
            let mut all = Vec::new();
            for g in 0..p.n_groups() {
                for pos in p.group_positions(g, shard) {
                    let job = p.job(p.shard_index(shard, pos));
                    assert_eq!(job.n, 4 + g as usize);
                    all.push(job.index);
                }
            }
            let expected: Vec<u64> = p.jobs(shard).map(|j| j.index).collect();
            assert_eq!(all, expected, "{shard}");
        }
    }

    #[test]
    fn ids_are_stable() {
        // Pinned: a change here silently breaks resuming every existing study.
        let s = study("n = [5]\nmach = 3\namplitude = 1");
        let p = Plan::new(&s, "t").unwrap();
        let id = p.job(0).id;
        assert_eq!(id, p.job(0).id);
        assert_eq!(id.to_string().len(), 16);
        assert_eq!(id.to_string().parse::<JobId>().unwrap(), id);
        assert_eq!(fnv1a(FNV_OFFSET, b"a"), 0xaf63dc4c8601ec8c);
        for x in [0.0, -0.0, 1.5, -3.25e-7, f64::MAX] {
            assert_eq!(hex_bits(x).to_vec(), bits(x).into_bytes());
        }
        // The id is FNV-1a of the documented text.
        let job = p.job(0);
        let text = format!(
            "{};job;n=5;pm={};px={};mach={};p_inf=-;amplitude={}",
            s.physics_key(),
            bits(0.0),
            bits(0.0),
            bits(3.0),
            bits(1.0)
        );
        assert_eq!(job.id, JobId(fnv1a(FNV_OFFSET, text.as_bytes())));
    }

    #[test]
    fn huge_plans_stay_lazy() {
        let s = study(
            "n = { from = 0, to = 9999, step = 1 }\npm = { from = 0, to = 1, count = 1000 }\nmach = { from = 1.5, to = 5, count = 1000 }\namplitude = { from = 0.1, to = 2, count = 1000 }",
        );
        let p = Plan::new(&s, "t").unwrap();
        assert_eq!(p.total(), 10_000_000_000_000);
        let last = p.job(p.total() - 1);
        assert_eq!(
            (last.n, last.pm, last.mach, last.amplitude),
            (9999, 1.0, Some(5.0), Some(2.0))
        );
        let shard = Shard { k: 7, n: 1000 };
        assert_eq!(p.jobs(shard).next().unwrap().index, 6);
    }

    #[test]
    fn membership_finds_every_job_and_nothing_else() {
        let s = study(
            "n = [3, 4]\npm = { from = 0, to = 1, count = 7 }\nmach = [2.5, 3]\namplitude = { from = 0.1, to = 2, step = 0.1 }",
        );
        let p = Plan::new(&s, "t").unwrap();
        for job in p.jobs(Shard::ALL) {
            let found = p.index_of(&job.point());
            assert_eq!(found, Some(job.index), "{job:?}");
        }
        let j = p.job(5);
        let at = |n, pm, mach, amplitude| {
            p.index_of(&GridPoint {
                mach,
                amplitude,
                ..GridPoint::new(n, pm, j.px)
            })
        };
        assert_eq!(
            at(j.n, -0.0, j.mach, j.amplitude).map(|i| p.job(i).pm),
            Some(0.0)
        );
        assert_eq!(at(5, j.pm, j.mach, j.amplitude), None, "n off the grid");
        assert_eq!(
            at(j.n, 0.25, j.mach, j.amplitude),
            None,
            "pm between values"
        );
        assert_eq!(
            at(j.n, j.pm + 1e-15, j.mach, j.amplitude),
            None,
            "pm off by round-off"
        );
        assert_eq!(
            at(j.n, 8.0 / 6.0, j.mach, j.amplitude),
            None,
            "pm past the range"
        );
        assert_eq!(at(j.n, j.pm, None, j.amplitude), None, "mach missing");
        assert_eq!(at(j.n, j.pm, Some(f64::NAN), j.amplitude), None);
        // A key the grid does not have is ignored.
        assert_eq!(
            p.index_of(&GridPoint {
                p_inf: Some(7.0),
                ..j.point()
            }),
            Some(5)
        );
    }

    #[test]
    fn shard_parse() {
        assert_eq!("2/8".parse::<Shard>().unwrap(), Shard { k: 2, n: 8 });
        for bad in ["0/3", "4/3", "1/0", "x/2", "3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
