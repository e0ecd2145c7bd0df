//! The grid of a study: each key (`n`, `pm`, `px`, `mach`, `p_inf`,
//! `amplitude`, `imperfection`) as written — a number, a list, `{from, to, step}` or
//! `{from, to, count}` — expanded into a lazy [`Axis`] (ranges stay ranges),
//! the keys each analysis needs or refuses, and the job count.

use super::Analysis;
use super::as_written;
use super::schema::{GridSection, RawAxis};
use super::validate::{MAX_N, Validator, keep, none_of};
use crate::study::error::StudyError;

/// The grid keys, in plan order (n outermost, imperfection innermost).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridKey {
    N,
    Pm,
    Px,
    Mach,
    PInf,
    Amplitude,
    /// A₀/h: the factor of every `[imperfection]` amplitude.
    Imperfection,
}

impl GridKey {
    pub const ALL: [GridKey; 7] = [
        GridKey::N,
        GridKey::Pm,
        GridKey::Px,
        GridKey::Mach,
        GridKey::PInf,
        GridKey::Amplitude,
        GridKey::Imperfection,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::N => "n",
            Self::Pm => "pm",
            Self::Px => "px",
            Self::Mach => "mach",
            Self::PInf => "p_inf",
            Self::Amplitude => "amplitude",
            Self::Imperfection => "imperfection",
        }
    }
}

/// One validated grid axis. Ranges stay ranges: a plan of 10⁷ jobs does not
/// hold 10⁷ values.
#[derive(Debug, Clone, PartialEq)]
pub enum Axis {
    List(Vec<f64>),
    /// `from + i·step` for `i < count`; the last value is exactly `last`.
    Linear {
        from: f64,
        step: f64,
        count: u64,
        last: f64,
    },
}

impl Axis {
    pub fn len(&self) -> u64 {
        match self {
            Self::List(v) => v.len() as u64,
            Self::Linear { count, .. } => *count,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn get(&self, i: u64) -> f64 {
        match self {
            Self::List(v) => v[i as usize],
            Self::Linear {
                from,
                step,
                count,
                last,
            } => {
                if i + 1 == *count {
                    *last
                } else {
                    from + i as f64 * step
                }
            }
        }
    }

    pub fn first(&self) -> f64 {
        self.get(0)
    }

    pub fn last(&self) -> f64 {
        self.get(self.len() - 1)
    }

    /// Short human description: `[0, 0.5]` or `10..=35 step 1 (26 values)`.
    /// Numbers are shown as written: a step that `{from, to, count}` computed
    /// as 0.09999999999999999 reads 0.1.
    pub fn describe(&self) -> String {
        match self {
            Self::List(v) => {
                let items: Vec<String> = v.iter().map(|&x| shown(x)).collect();
                format!("[{}]", items.join(", "))
            }
            Self::Linear {
                from, step, count, ..
            } => format!(
                "{}..={} step {} ({} {})",
                from,
                self.last(),
                as_written(*step),
                count,
                if *count == 1 { "value" } else { "values" }
            ),
        }
    }

    /// Every value, for checks; only called on axes of at most
    /// `MAX_CHECKED` values (ranges are checked through their end points).
    fn values(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.len()).map(|i| self.get(i))
    }
}

/// The grid of a study; `None` for the keys its analysis does not use.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub n: Axis,
    pub pm: Axis,
    pub px: Axis,
    pub mach: Option<Axis>,
    /// Nonlinear only; `None` also when absent (each job then uses its own
    /// linear flutter onset).
    pub p_inf: Option<Axis>,
    pub amplitude: Option<Axis>,
    /// A₀/h of a study with `[imperfection]` (`None` also when absent: the
    /// amplitudes as written).
    pub imperfection: Option<Axis>,
}

impl Grid {
    pub fn axis(&self, key: GridKey) -> Option<&Axis> {
        match key {
            GridKey::N => Some(&self.n),
            GridKey::Pm => Some(&self.pm),
            GridKey::Px => Some(&self.px),
            GridKey::Mach => self.mach.as_ref(),
            GridKey::PInf => self.p_inf.as_ref(),
            GridKey::Amplitude => self.amplitude.as_ref(),
            GridKey::Imperfection => self.imperfection.as_ref(),
        }
    }

    /// Number of jobs, without expanding anything (u128: cannot overflow
    /// for seven axes of u64 lengths... in practice; saturates if it would).
    pub fn job_count(&self) -> u128 {
        GridKey::ALL
            .iter()
            .filter_map(|&k| self.axis(k))
            .fold(1u128, |acc, a| acc.saturating_mul(a.len() as u128))
    }
}

impl Validator<'_> {
    pub(super) fn grid(
        &self,
        g: &GridSection,
        analysis: Analysis,
        lco: bool,
    ) -> Result<Grid, StudyError> {
        let zero = || RawAxis::Values(vec![0.0]);
        let mut errors = Vec::new();
        let n = self.axis("grid.n", &g.n).and_then(|n| {
            self.check_values(&n, "grid.n", |x| {
                (x.fract() == 0.0 && (0.0..=MAX_N).contains(&x))
                    .then_some(())
                    .ok_or_else(|| format!("must be an integer in 0..={MAX_N}"))
            })
            .map(|()| n)
        });
        let n = keep(&mut errors, n);
        let pm = keep(
            &mut errors,
            self.axis("grid.pm", g.pm.as_ref().unwrap_or(&zero())),
        );
        let px = keep(
            &mut errors,
            self.axis("grid.px", g.px.as_ref().unwrap_or(&zero())),
        );

        let used = |key: GridKey,
                    raw: &Option<RawAxis>,
                    required: bool|
         -> Result<Option<Axis>, StudyError> {
            let name = format!("grid.{}", key.name());
            match raw {
                None if required => Err(self.invalid(
                    &name,
                    "(missing)",
                    format!("analysis '{analysis}' needs this grid key"),
                )),
                None => Ok(None),
                Some(raw) if !analysis.uses(key) => {
                    // Unused keys may be given with one value (SPEC §3).
                    let a = self.axis(&name, raw)?;
                    if a.len() > 1 {
                        return Err(self.invalid(
                            &name,
                            a.describe(),
                            format!(
                                "analysis '{analysis}' does not use {}: give at most one value",
                                key.name()
                            ),
                        ));
                    }
                    Ok(None)
                }
                Some(raw) => Ok(Some(self.axis(&name, raw)?)),
            }
        };
        let mach = keep(
            &mut errors,
            used(GridKey::Mach, &g.mach, analysis.uses(GridKey::Mach)),
        );
        let p_inf = keep(&mut errors, used(GridKey::PInf, &g.p_inf, false));
        // Limit-cycle jobs start from a default disturbance: amplitude optional.
        let amplitude = keep(
            &mut errors,
            used(
                GridKey::Amplitude,
                &g.amplitude,
                analysis.uses(GridKey::Amplitude) && !lco,
            ),
        );

        // Keys the analysis ignores are checked as if it used them (SPEC §3:
        // checked, then ignored).
        let given = |used: &Option<Option<Axis>>, raw: &Option<RawAxis>, name: &str| match used {
            Some(Some(a)) => Some(a.clone()),
            Some(None) => raw.as_ref().and_then(|r| self.axis(name, r).ok()),
            None => None,
        };
        if let Some(m) = &given(&mach, &g.mach, "grid.mach") {
            let check = self.check_values(m, "grid.mach", |x| {
                (x > 1.0)
                    .then_some(())
                    .ok_or_else(|| "must be > 1 (piston theory is a supersonic theory)".to_string())
            });
            keep(&mut errors, check);
        }
        if let Some(p) = &given(&p_inf, &g.p_inf, "grid.p_inf") {
            // p∞ = 0: free vibration (backbones of the nonlinear structure).
            let check = self.check_values(p, "grid.p_inf", |x| {
                (x > 0.0 || (x == 0.0 && !lco))
                    .then_some(())
                    .ok_or_else(|| "must be > 0 (≥ 0 for frequency–amplitude jobs)".to_string())
            });
            keep(&mut errors, check);
        }
        if let Some(a) = &given(&amplitude, &g.amplitude, "grid.amplitude") {
            let check = self.check_values(a, "grid.amplitude", |x| {
                (x > 0.0)
                    .then_some(())
                    .ok_or_else(|| "must be > 0 (A/h)".to_string())
            });
            keep(&mut errors, check);
        }
        // A₀/h scales the shapes; a shape's sign is its own (the section).
        let imperfection = keep(
            &mut errors,
            used(GridKey::Imperfection, &g.imperfection, false),
        );
        if let Some(a) = &given(&imperfection, &g.imperfection, "grid.imperfection") {
            let check = self.check_values(a, "grid.imperfection", |x| {
                (x >= 0.0).then_some(()).ok_or_else(|| {
                    "must be ≥ 0 (A0/h scales the amplitudes of imperfection.shapes; \
                     an inward axisymmetric shape is a negative amplitude there)"
                        .to_string()
                })
            });
            keep(&mut errors, check);
        }
        none_of(self.file, errors)?;
        Ok(Grid {
            n: n.expect("checked"),
            pm: pm.expect("checked"),
            px: px.expect("checked"),
            mach: mach.expect("checked"),
            p_inf: p_inf.expect("checked"),
            amplitude: amplitude.expect("checked"),
            imperfection: imperfection.expect("checked"),
        })
    }

    /// Turns a raw axis into a lazy one: non-empty, finite, not inverted,
    /// no repeated value (a repeated value would repeat a job id).
    pub(super) fn axis(&self, key: &str, raw: &RawAxis) -> Result<Axis, StudyError> {
        match *raw {
            RawAxis::Values(ref v) => {
                if v.is_empty() {
                    return Err(self.invalid(key, "[]", "empty list: give at least one value"));
                }
                if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                    return Err(self.invalid(key, x, "values must be finite"));
                }
                let mut sorted = v.clone();
                sorted.sort_by(f64::total_cmp);
                if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
                    return Err(self.invalid(key, w[0], "value repeated in the list"));
                }
                Ok(Axis::List(v.clone()))
            }
            RawAxis::Step { from, to, step } => {
                let shown = format!("{{ from = {from}, to = {to}, step = {step} }}");
                if !(from.is_finite() && to.is_finite() && step.is_finite()) {
                    return Err(self.invalid(key, shown, "from, to and step must be finite"));
                }
                if step <= 0.0 {
                    return Err(self.invalid(key, shown, "step must be > 0"));
                }
                if to < from {
                    return Err(self.invalid(key, shown, "inverted range: to < from"));
                }
                // A relative tolerance keeps `to` in when (to − from)/step is an
                // integer up to rounding (0.1 steps).
                let k = ((to - from) / step * (1.0 + 1e-12) + 1e-9).floor();
                if k >= u64::MAX as f64 / 2.0 {
                    return Err(self.invalid(key, shown, "range has too many values"));
                }
                let count = k as u64 + 1;
                let last_step = from + k * step;
                let last = if (last_step - to).abs() <= 1e-9 * step.abs().max(to.abs()) {
                    to
                } else {
                    last_step
                };
                if let Some(reason) = coinciding(from, step, count, last) {
                    return Err(self.invalid(key, shown, reason));
                }
                Ok(Axis::Linear {
                    from,
                    step,
                    count,
                    last,
                })
            }
            RawAxis::Count { from, to, count } => {
                let shown = format!("{{ from = {from}, to = {to}, count = {count} }}");
                if !(from.is_finite() && to.is_finite()) {
                    return Err(self.invalid(key, shown, "from and to must be finite"));
                }
                if count < 1 {
                    return Err(self.invalid(key, shown, "empty range: count must be >= 1"));
                }
                if to < from {
                    return Err(self.invalid(key, shown, "inverted range: to < from"));
                }
                if count == 1 && to != from {
                    return Err(self.invalid(key, shown, "count = 1 needs from = to"));
                }
                if count > 1 && to == from {
                    return Err(self.invalid(
                        key,
                        shown,
                        "from = to with count > 1 repeats one value",
                    ));
                }
                let step = if count > 1 {
                    (to - from) / (count - 1) as f64
                } else {
                    0.0
                };
                if let Some(reason) = coinciding(from, step, count as u64, to) {
                    return Err(self.invalid(key, shown, reason));
                }
                Ok(Axis::Linear {
                    from,
                    step,
                    count: count as u64,
                    last: to,
                })
            }
        }
    }

    /// Checks every value of a list, and the end points and step of a range
    /// (a range's values lie between its ends; for n the step must be whole).
    pub(super) fn check_values(
        &self,
        axis: &Axis,
        key: &str,
        check: impl Fn(f64) -> Result<(), String>,
    ) -> Result<(), StudyError> {
        let probe: Vec<f64> = match axis {
            Axis::List(_) => axis.values().collect(),
            Axis::Linear { from, step, .. } => {
                if key == "grid.n" && step.fract() != 0.0 {
                    return Err(self.invalid(
                        key,
                        axis.describe(),
                        "n must be an integer: the step must be whole",
                    ));
                }
                vec![*from, axis.last()]
            }
        };
        for x in probe {
            check(x).map_err(|reason| self.invalid(key, shown(x), reason))?;
        }
        Ok(())
    }
}

/// Why a range's values would coincide as floats (two jobs with one id),
/// or `None`: its step must exceed twice the spacing of floats at its
/// largest magnitude (so that `from + i·step` rounds to distinct values),
/// and its count must stay within the integers a float holds exactly.
fn coinciding(from: f64, step: f64, count: u64, last: f64) -> Option<String> {
    if count <= 1 {
        return None;
    }
    if count > 1 << 53 {
        return Some(format!(
            "{count} values: more than a float's 2^53 exact positions (values would coincide)"
        ));
    }
    let m = from.abs().max(last.abs());
    let spacing = m.next_up() - m;
    (step <= 2.0 * spacing).then(|| {
        format!(
            "its values coincide after rounding to floats: the step {} is not above twice the \
             spacing of floats near {} ({}), so two jobs would have one id; widen the range \
             or give fewer values",
            shown(step),
            shown(m),
            shown(spacing)
        )
    })
}

/// A value as short text: `{x}`, or `{x:e}` when that would be long
/// (1e308 is not a 309-digit decimal).
pub fn shown(x: f64) -> String {
    let plain = format!("{x}");
    if plain.len() > 16 {
        format!("{x:e}")
    } else {
        plain
    }
}
