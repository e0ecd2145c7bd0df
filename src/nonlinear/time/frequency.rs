//! Frequency of an oscillation from the zero crossings of one coordinate of an
//! RK4 time history, each located inside its step by the cubic Hermite
//! interpolant built from the state and its derivative at both ends:
//!
//! ```text
//! p(s) = h00(s) x0 + h10(s) Δt v0 + h01(s) x1 + h11(s) Δt v1,   s ∈ [0, 1]
//! ω = π (K − 1) / (t_K − t_1)            (K crossings, K − 1 half periods)
//! ```
//!
//! The interpolant's error is O(Δt⁴), the order of RK4 itself, so a crossing
//! time is as accurate as the integration (a linear interpolant would leave
//! O(Δt²) and hide omega_ratio − 1 ~ 1e-6 below its noise).

use crate::nonlinear::orbits::rk4::{Rk4, hermite_root};

/// Zero crossings of `y[pos]` and the frequency they give.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossings {
    /// Crossing times (s), in order.
    pub times: Vec<f64>,
    /// Angular frequency `π (K − 1) / (t_K − t_1)` (rad/s).
    pub omega: f64,
    /// RK4 steps taken.
    pub steps: usize,
}

impl Crossings {
    /// The full periods of the window, `T_k = t_{k+2} − t_k` (each one swing
    /// either way, so the asymmetry of quadratic forces between the two halves
    /// cancels).
    pub fn periods(&self) -> impl Iterator<Item = f64> + '_ {
        self.times.windows(3).map(|w| w[2] - w[0])
    }
}

/// Largest [`ratio_spread`] of a frequency point that is still one frequency.
///
/// Chosen from measurements (seed shell, Donnell, 100 elements, the backbone
/// basis: lead (1, n) with its companion, 5 axisymmetric and the cos 2nθ
/// modes; A/h = 0.25, 0.5, …, 3): the quasi-static backbone points at p∞ = 0
/// spread by at most 5.4e-4 at pm = 0 (n = 20, 23, 26, 28) and 2.7e-3 at
/// pm = 0.5 (n = 20, 24, 28; the largest n = 28 at A/h = 2); the lead-only
/// points of n = 28, pm = 0.5 at its flutter onset, which scatter (ω_NL/ω =
/// 1.0002, 0.952, 0.951 at A/h = 2.5, 2.75, 3), spread by 2.7e-2 to 1.5e-1.
/// 1e-2 lies 3.7× above the first and 2.7× below the second (8× with the
/// in-plane fields of the former `StructureOptions::static_inplane_modes =
/// false`, where the release spread by 8.1e-2 to 1.05e-1): a point whose
/// frequency moves by more than 1 % from one period to the next is flagged,
/// not drawn as a frequency (the curves' features, a dip of 0.5–0.7 %, are of
/// that size).
pub const OMEGA_SPREAD_TOLERANCE: f64 = 1e-2;

/// Whether a point of [`ratio_spread`] `spread` is one frequency
/// (spread ≤ [`OMEGA_SPREAD_TOLERANCE`]).
pub fn single_frequency(spread: f64) -> bool {
    spread <= OMEGA_SPREAD_TOLERANCE
}

/// Spread over the measurement window of the frequency ratio period by period:
///
/// ```text
/// r_k = T_k(reference) / T_k(measured) = ω_k(measured) / ω_k(reference),  k = 1..K−2
/// spread = max_k r_k − min_k r_k
/// ```
///
/// With the reference run (the nonlinear terms off) of one frequency, this is
/// the relative spread of the measured periods, `(T_max − T_min) / T` to first
/// order. It is 0 (to the RK4 error) when the measured coordinate oscillates
/// at one frequency; where other modes beat with it the periods differ, and
/// the ratio of the two averages over the window is then not the frequency of
/// one oscillation. A beat that the reference run has as well (linear modes
/// coupled by the flow) cancels in `r_k`, as it does in the averages.
/// `None` when the two runs do not hold the same number of crossings, or
/// their window holds a single period.
pub fn ratio_spread(reference: &Crossings, measured: &Crossings) -> Option<f64> {
    if reference.times.len() != measured.times.len() || measured.times.len() < 4 {
        return None;
    }
    let (lo, hi) = reference
        .periods()
        .zip(measured.periods())
        .map(|(t_ref, t)| t_ref / t)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
            (lo.min(r), hi.max(r))
        });
    Some(hi - lo)
}

/// Integrates `ẏ = f(y)` from `y0` with fixed step `dt` until `count` zero
/// crossings of `y[pos]` are found (its derivative is `y[vel]`), or `max_steps`.
/// Returns `None` if fewer than two crossings occurred.
pub fn zero_crossing_frequency(
    mut f: impl FnMut(&[f64], &mut [f64]),
    y0: &[f64],
    pos: usize,
    vel: usize,
    dt: f64,
    count: usize,
    max_steps: usize,
) -> Option<Crossings> {
    let mut y = y0.to_vec();
    let mut rk = Rk4::new(y.len());
    let mut times = Vec::with_capacity(count);
    let mut steps = 0;
    while times.len() < count && steps < max_steps {
        let (x0, v0) = (y[pos], y[vel]);
        rk.step(&mut f, &mut y, dt);
        let (x1, v1) = (y[pos], y[vel]);
        if !x1.is_finite() {
            return None;
        }
        // A crossing: strict sign change, or landing exactly on zero from a nonzero value.
        if (x0 > 0.0 && x1 <= 0.0) || (x0 < 0.0 && x1 >= 0.0) {
            let s = hermite_root(x0, v0, x1, v1, dt);
            times.push((steps as f64 + s) * dt);
        }
        steps += 1;
    }
    if times.len() < 2 {
        return None;
    }
    let k = times.len();
    let omega = std::f64::consts::PI * (k - 1) as f64 / (times[k - 1] - times[0]);
    Some(Crossings {
        times,
        omega,
        steps,
    })
}
