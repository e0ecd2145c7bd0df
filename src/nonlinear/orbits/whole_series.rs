//! Pseudo-arclength steps measured in the whole scaled unknowns of the
//! harmonic balance, `(Q/h, T/T₀, p/p_c)`: where a branch turns in
//! coordinates the observed triple of [`super::continuation`] does not see,
//! its steps from there on ([`super::continuation::continue_branch_until`]).
//! The tangent at an orbit is the null vector of the harmonic balance's
//! Jacobian bordered by the last secant of the whole series
//! ([`hb::tangent_on`]), normalised; it predicts and is the hyperplane's
//! normal ([`hb::solve_on`]).

use super::harmonic_balance::{self as hb, HarmonicBalanceOptions, HbGuess};
use super::periodic::{PeriodicOrbit, PeriodicSystem, Scales};
use crate::error::{Error, Result};

/// An orbit of the harmonic balance in the whole scaled unknowns
/// `(Q/h, T/T₀, p/p_c)`, its series padded to `harmonics` (`None` for a
/// shooting orbit).
fn whole_state(o: &PeriodicOrbit, sc: &Scales, h: f64, harmonics: usize) -> Option<Vec<f64>> {
    let series = o.series.as_ref()?.resized(harmonics);
    let mut x: Vec<f64> = series.coef.iter().map(|v| v / h).collect();
    x.push(o.period / sc.t0);
    x.push(o.p_inf / sc.p_c);
    Some(x)
}

/// The branch's unit tangent at `b` in the whole scaled unknowns, along
/// the secant from `a` ([`hb::tangent_on`] bordered by that secant, then
/// normalised): the predictor and hyperplane of [`whole_step`]. `None`
/// for shooting orbits or where the bordered system is singular.
pub(super) fn whole_tangent<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    a: &PeriodicOrbit,
    b: &PeriodicOrbit,
    o: &HarmonicBalanceOptions,
) -> Option<hb::Hyperplane> {
    let h = s.length_scale();
    let harmonics = b
        .series
        .as_ref()?
        .harmonics
        .max(a.series.as_ref()?.harmonics);
    let (xa, xb) = (
        whole_state(a, sc, h, harmonics)?,
        whole_state(b, sc, h, harmonics)?,
    );
    let chord: Vec<f64> = xb.iter().zip(&xa).map(|(b, a)| b - a).collect();
    let norm = chord.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return None;
    }
    let d = chord.len() - 2;
    let secant = hb::Hyperplane {
        series: chord[..d].iter().map(|v| v / norm).collect(),
        period: chord[d] / norm,
        p_inf: chord[d + 1] / norm,
        rhs: 0.0,
    };
    let g = HbGuess {
        series: b.series.as_ref()?.resized(harmonics),
        period: b.period,
        p_inf: b.p_inf,
    };
    let (dq, dt, dp) = hb::tangent_on(s, sc, &g, &secant, o)?;
    let norm = (dq.coef.iter().map(|v| v * v).sum::<f64>() + dt * dt + dp * dp).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return None;
    }
    Some(hb::Hyperplane {
        series: dq.coef.iter().map(|v| v / norm).collect(),
        period: dt / norm,
        p_inf: dp / norm,
        rhs: 0.0,
    })
}

/// One pseudo-arclength step of length `ds` in the whole scaled unknowns
/// from `b` along its unit tangent `t` ([`whole_tangent`]; the hyperplane
/// normal to it at distance `ds`); `None` where the corrector does not
/// converge or lands farther than 2 ds away.
pub(super) fn whole_step<S: PeriodicSystem + ?Sized>(
    s: &S,
    sc: &Scales,
    b: &PeriodicOrbit,
    t: &hb::Hyperplane,
    ds: f64,
    o: &HarmonicBalanceOptions,
) -> Result<Option<PeriodicOrbit>> {
    let h = s.length_scale();
    let harmonics = (t.series.len() / s.coordinates() - 1) / 2;
    let Some(b_series) = &b.series else {
        return Ok(None);
    };
    let mut series = b_series.resized(harmonics);
    for (v, d) in series.coef.iter_mut().zip(&t.series) {
        *v += ds * d * h;
    }
    let guess = HbGuess {
        series,
        period: b.period + ds * t.period * sc.t0,
        p_inf: b.p_inf + ds * t.p_inf * sc.p_c,
    };
    let plane = hb::Hyperplane {
        rhs: t.dot(sc, h, b_series, b.period, b.p_inf) + ds,
        ..t.clone()
    };
    let orbit = match hb::solve_on(s, sc, guess, &plane, o) {
        Ok(orbit) => orbit,
        Err(Error::HarmonicBalanceNotConverged { .. }) => None,
        Err(e) => return Err(e),
    };
    Ok(orbit.filter(|o| {
        let hm = o.harmonics.max(harmonics);
        match (whole_state(o, sc, h, hm), whole_state(b, sc, h, hm)) {
            (Some(x), Some(y)) => {
                let d = x
                    .iter()
                    .zip(&y)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>();
                d.sqrt() <= 2.0 * ds
            }
            _ => false,
        }
    }))
}
