//! Where a branch of periodic orbits ends besides its orbit budget, and
//! why: the stop rules of the nonlinear flutter boundary's branches
//! ([`BranchStop`], [`StopRule`]) and the record's end ([`BranchEnd`]),
//! used by [`super::continuation`] and the travelling waves alike.

/// The limits a branch ends at besides its orbit budget (`orbits`), and the
/// question it answers: the lowest stable limit cycle.
///
/// ```text
/// stable stretch passed   an unstable orbit after stable ones, the branch moving to higher p
///                         (dp∞ > 0 over the last step): a lower stable cycle beyond would need
///                         the branch to turn back below, which the limits below bound
/// p floor                 p∞ / p_c < p_min
/// amplitude cap           A/h > amplitude_max
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BranchStop {
    /// `continuation_p_min`.
    pub p_min: f64,
    /// `continuation_amplitude_max`.
    pub amplitude_max: f64,
}

/// Why a branch ended.
#[derive(Debug, Clone, PartialEq)]
pub enum BranchEnd {
    StableStretchPassed,
    PFloor,
    AmplitudeCap,
    /// `orbits` orbits.
    OrbitBudget,
    /// The corrector failed at the smallest step; the reason.
    CorrectorFailed(String),
}

impl BranchEnd {
    /// The record's `end`.
    pub fn as_str(&self) -> &'static str {
        match self {
            BranchEnd::StableStretchPassed => "stable-stretch-passed",
            BranchEnd::PFloor => "p-floor",
            BranchEnd::AmplitudeCap => "amplitude-cap",
            BranchEnd::OrbitBudget => "orbit-budget",
            BranchEnd::CorrectorFailed(_) => "corrector-failed",
        }
    }

    /// Why the corrector failed (`None` for the other ends).
    pub fn failure(&self) -> Option<&str> {
        match self {
            BranchEnd::CorrectorFailed(why) => Some(why),
            _ => None,
        }
    }
}

/// [`BranchStop`] over a branch's orbits, in order.
#[derive(Debug, Clone)]
pub struct StopRule {
    stop: BranchStop,
    seen_stable: bool,
    last_p: Option<f64>,
}

impl StopRule {
    pub fn new(stop: BranchStop) -> Self {
        Self {
            stop,
            seen_stable: false,
            last_p: None,
        }
    }

    /// After an orbit (p∞/p_c, A/h, stable in the whole basis): where the
    /// branch ends with it, if it does.
    pub fn after(&mut self, p_over_pc: f64, amplitude: f64, stable: bool) -> Option<BranchEnd> {
        let rising = self.last_p.is_some_and(|p| p_over_pc > p);
        self.last_p = Some(p_over_pc);
        if stable {
            self.seen_stable = true;
        } else if self.seen_stable && rising {
            return Some(BranchEnd::StableStretchPassed);
        }
        if p_over_pc < self.stop.p_min {
            return Some(BranchEnd::PFloor);
        }
        if amplitude > self.stop.amplitude_max {
            return Some(BranchEnd::AmplitudeCap);
        }
        None
    }
}
