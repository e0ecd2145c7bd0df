//! Limit cycles above the linear flutter onset, by time simulation until the envelope settles.
//!
//! The modal equations of [`crate::nonlinear::NonlinearModalSystem`] are integrated by
//! RK4 from a small disturbance of the lead mode, `q_lead(0) = d·h`. Every
//! extremum of `q_lead` (located by the cubic Hermite interpolant) is an
//! envelope sample P_k, one per half period. With W half periods per window,
//!
//! ```text
//! c₁ = P_k / P_{k−W} − 1,   c₂ = P_{k−W} / P_{k−2W} − 1,   ρ = c₁ / c₂
//! settled  ⇔  |c₁| + |c₁| ρ / (1 − ρ) < tol   (0 ≤ ρ < 1: geometric tail of the remaining change)
//! ```
//!
//! so the slow exponential growth near onset (ρ ≈ 1) is never mistaken for
//! settling. The cubic aerodynamic damping (χ w,x² w,t and φ w,t³ terms) is
//! what can bound the motion; with a linear structure it may do so only at
//! tens of h, which is reported as it is and flagged (`beyond_linear_structure`
//! when A/h > 1: the structure's own geometric nonlinearity, not modelled,
//! would matter there).

use crate::error::Result;
use crate::nonlinear::model::system::NonlinearModalSystem;
use crate::nonlinear::orbits::periodic::PeriodicSystem;
use crate::nonlinear::orbits::rk4::Rk4;
use crate::nonlinear::orbits::rk4::{hermite_extremum, hermite_root};
use crate::shell::invalid;
use serde::Serialize;
use std::f64::consts::PI;

/// Options of a limit-cycle run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LcoOptions {
    /// Initial lead-mode amplitude d = q_lead(0)/h.
    pub disturbance_over_h: f64,
    /// Settling tolerance on the relative envelope change (see the module docs).
    pub settle_tol: f64,
    /// Window W in periods of the lead mode.
    pub window_periods: usize,
    /// Give up after this many lead periods.
    pub max_periods: usize,
    /// Stop as diverged beyond this A/h.
    pub max_amplitude_over_h: f64,
}

impl Default for LcoOptions {
    fn default() -> Self {
        Self {
            disturbance_over_h: 0.1,
            settle_tol: 1e-4,
            window_periods: 10,
            max_periods: 20_000,
            max_amplitude_over_h: 1e3,
        }
    }
}

/// How a limit-cycle run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LcoStatus {
    /// The envelope converged: a limit cycle.
    Settled,
    /// The envelope fell below 1 % of the disturbance: stable equilibrium.
    Decayed,
    /// A/h passed `max_amplitude_over_h` (or the state overflowed).
    Diverged,
    /// `max_periods` reached without settling.
    NotSettled,
}

/// Outcome of a limit-cycle run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitCycle {
    pub status: LcoStatus,
    pub p_inf: f64,
    /// Envelope of the lead coordinate at the end, A/h.
    pub amplitude: f64,
    /// Largest |q_j|/h of every basis coordinate over the last window.
    pub peak_coordinates: Vec<f64>,
    /// Frequency of the lead coordinate over the last window (Hz).
    pub freq_hz: f64,
    /// Relative envelope change over the last window (c₁).
    pub last_change: f64,
    /// Time integrated (s) and lead periods.
    pub time: f64,
    pub periods: f64,
    /// A/h > 1: beyond the linear-structure assumption.
    pub beyond_linear_structure: bool,
}

impl NonlinearModalSystem {
    /// Integrates the modal equations at p∞ from a small disturbance until the
    /// envelope settles, decays, diverges or `max_periods` pass.
    pub fn limit_cycle(&self, p_inf: f64, opts: &LcoOptions) -> Result<LimitCycle> {
        if !(opts.disturbance_over_h > 0.0 && opts.disturbance_over_h.is_finite()) {
            return Err(invalid(
                "lco.disturbance",
                opts.disturbance_over_h,
                "must be > 0",
            ));
        }
        if opts.window_periods == 0 || opts.max_periods == 0 {
            return Err(invalid(
                "lco.window_periods",
                opts.window_periods,
                "windows and bounds must be ≥ 1",
            ));
        }
        let n = self.basis.len();
        let mut y = vec![0.0; 2 * n];
        y[self.lead] = opts.disturbance_over_h * self.h;
        let period = 2.0 * PI / self.basis[self.lead].omega2.max(0.0).sqrt();
        Ok(settle(self, p_inf, y, period, opts))
    }
}

/// The same run for any [`PeriodicSystem`] from the state `y` (its lead
/// coordinate at `opts.disturbance_over_h`·h sets the decay threshold), in
/// its own time step; `period` (s) converts `max_periods` into steps.
pub fn settle<S: PeriodicSystem + ?Sized>(
    s: &S,
    p_inf: f64,
    mut y: Vec<f64>,
    period: f64,
    opts: &LcoOptions,
) -> LimitCycle {
    let n = s.coordinates();
    let (lead, h, dt) = (s.lead(), s.length_scale(), s.time_step());
    let mut rk = Rk4::new(2 * n);
    let mut f = |y: &[f64], dy: &mut [f64]| s.vector_field(p_inf, y, dy);
    let max_steps = (opts.max_periods as f64 * period / dt).ceil() as usize;
    let w = 2 * opts.window_periods;
    let mut peaks: Vec<f64> = Vec::new();
    let mut crossings: Vec<f64> = Vec::new();
    let mut peak_coords = vec![0.0f64; n];
    let mut window_coords = vec![0.0f64; n];
    let mut status = LcoStatus::NotSettled;
    let mut last_change = f64::NAN;
    let mut step = 0usize;
    while step < max_steps {
        let (x0, v0) = (y[lead], y[n + lead]);
        rk.step(&mut f, &mut y, dt);
        step += 1;
        let (x1, v1) = (y[lead], y[n + lead]);
        for (p, q) in window_coords.iter_mut().zip(&y[..n]) {
            *p = p.max(q.abs());
        }
        if !y.iter().all(|v| v.is_finite()) || x1.abs() > opts.max_amplitude_over_h * h {
            status = LcoStatus::Diverged;
            peaks.push(x1.abs());
            break;
        }
        if (x0 > 0.0) != (x1 > 0.0) {
            let s = hermite_root(x0, v0, x1, v1, dt);
            crossings.push((step as f64 - 1.0 + s) * dt);
        }
        if (v0 > 0.0) != (v1 > 0.0) {
            peaks.push(hermite_extremum(x0, v0, x1, v1, dt).abs());
            let k = peaks.len();
            if k % w == 0 {
                peak_coords.copy_from_slice(&window_coords);
                window_coords.iter_mut().for_each(|p| *p = 0.0);
            }
            if peaks[k - 1] < 0.01 * opts.disturbance_over_h * h {
                status = LcoStatus::Decayed;
                break;
            }
            if k > 2 * w && k % w == 0 {
                let c1 = peaks[k - 1] / peaks[k - 1 - w] - 1.0;
                let c2 = peaks[k - 1 - w] / peaks[k - 1 - 2 * w] - 1.0;
                last_change = c1;
                let rho = c1 / c2;
                let tail = if (0.0..1.0).contains(&rho) {
                    c1.abs() * rho / (1.0 - rho)
                } else {
                    f64::INFINITY
                };
                if c1.abs() < opts.settle_tol
                    && (c1.abs() + tail < opts.settle_tol || c2.abs() < opts.settle_tol)
                {
                    status = LcoStatus::Settled;
                    break;
                }
            }
        }
    }
    let amplitude = peaks.last().copied().unwrap_or(opts.disturbance_over_h * h) / h;
    let tail: Vec<f64> = crossings.iter().rev().take(w + 1).copied().collect();
    let freq_hz = if tail.len() >= 3 {
        (tail.len() - 1) as f64 / (2.0 * (tail[0] - tail[tail.len() - 1]))
    } else {
        f64::NAN
    };
    if peak_coords.iter().all(|&p| p == 0.0) {
        peak_coords = window_coords;
    }
    let time = step as f64 * dt;
    LimitCycle {
        status,
        p_inf,
        amplitude,
        peak_coordinates: peak_coords.iter().map(|p| p / h).collect(),
        freq_hz,
        last_change,
        time,
        periods: time / period,
        beyond_linear_structure: amplitude > 1.0,
    }
}
