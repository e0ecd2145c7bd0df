//! What every periodic-orbit solver shares: the systems it works on
//! ([`PeriodicSystem`], `ẏ = f(y, p)` with `y = (q, q̇)`), the orbit it
//! returns ([`PeriodicOrbit`]) and the Floquet multipliers of a monodromy
//! matrix (Seydel, *Practical Bifurcation and Stability Analysis*, §7.4:
//! one multiplier is the trivial μ = 1 of the phase shift; the orbit is
//! stable when every other |μ| < 1).

use super::fourier::FourierSeries;
use crate::error::{Error, Result};
use faer::Mat;
use std::f64::consts::PI;

/// A one-parameter autonomous system `ẏ = f(y, p)` whose periodic orbits
/// the kernel finds and continues: `y` has `2n` entries, `y[lead]` is the
/// measured coordinate (its amplitude is reported in units of
/// `length_scale`) and `y[n + lead]` is zero at the start of each orbit (the
/// phase condition: for a modal system `y = (q, q̇)`, a turning point of q_lead).
pub trait PeriodicSystem {
    /// n: half the state's length.
    fn coordinates(&self) -> usize;
    /// Index of the measured coordinate, < n.
    fn lead(&self) -> usize;
    /// Unit of amplitudes (the shell's thickness h).
    fn length_scale(&self) -> f64;
    /// Largest RK4 step: a period T is integrated in max(⌈T/dt⌉, 50) steps.
    fn time_step(&self) -> f64;
    /// `dy = f(y, p)`.
    fn vector_field(&self, p: f64, y: &[f64], dy: &mut [f64]);
    /// `∂f/∂y` at (y, p), exact (the monodromy matrix is integrated with it).
    fn vector_field_jacobian(&self, p: f64, y: &[f64]) -> Mat<f64>;
    /// Both at once (the variational equations need both at every stage; a
    /// system that solves for hidden coordinates does it once).
    fn vector_field_and_jacobian(&self, p: f64, y: &[f64], dy: &mut [f64]) -> Mat<f64> {
        self.vector_field(p, y, dy);
        self.vector_field_jacobian(p, y)
    }
    /// `f`, `∂f/∂y` and, when asked, `∂f/∂p` at (y, p) in one call (the
    /// harmonic balance's samples while p is free; a system that solves for
    /// hidden coordinates reuses its solve for all three).
    fn linearization(
        &self,
        p: f64,
        y: &[f64],
        dy: &mut [f64],
        dfdp: Option<&mut [f64]>,
    ) -> Mat<f64> {
        let j = self.vector_field_and_jacobian(p, y, dy);
        if let Some(d) = dfdp {
            self.parameter_derivative(p, y, dy, d);
        }
        j
    }
    /// [`Self::linearization`] at sample `slot` of a sampled orbit (the
    /// harmonic balance's τ_j): a system that solves for hidden coordinates
    /// may start that solve from its solution at the same sample of the
    /// previous call (the last Newton iterate's), the same values to its
    /// tolerance.
    fn linearization_at_sample(
        &self,
        p: f64,
        y: &[f64],
        dy: &mut [f64],
        dfdp: Option<&mut [f64]>,
        slot: usize,
    ) -> Mat<f64> {
        let _ = slot;
        self.linearization(p, y, dy, dfdp)
    }
    /// The rows and columns `block` (state indices: coordinates C, then
    /// their velocities n + C, in the same order) of
    /// [`Self::linearization_at_sample`]'s `∂f/∂y` at a state y that is zero
    /// on the block and where the block decouples from the other entries
    /// (`∂f_rest/∂y_block = 0`, as the sin families at a reflection-fixed
    /// state of an O(2)-equivariant system): a system that solves for hidden
    /// coordinates may solve them without the block's coordinates and leave
    /// out their coupling through the block, which vanishes there. By
    /// default the whole linearization, restricted. `model_state`: the
    /// state of the model at y when the caller has it
    /// ([`Self::model_state_at_sample`] of a system with the same hidden
    /// coordinates, solved to its tolerance), else they are solved here.
    fn decoupled_block_at_sample(
        &self,
        p: f64,
        y: &[f64],
        block: &[usize],
        slot: usize,
        model_state: Option<&[f64]>,
    ) -> Mat<f64> {
        let _ = model_state;
        restricted_linearization(self, p, y, block, slot)
    }
    /// The state of the model whose hidden coordinates the system solves,
    /// at y: y with their solution (started from sample `slot`'s), in the
    /// model's order; `None` (the default) for a system without them.
    fn model_state_at_sample(&self, p: f64, y: &[f64], slot: usize) -> Option<Vec<f64>> {
        let _ = (p, y, slot);
        None
    }
    /// `∂f/∂p` at (y, p): the Newton matrices of the harmonic balance use it
    /// (the solution does not depend on it, only Newton's rate). By default
    /// a forward difference from `f = f(y, p)` with δp = 10⁻⁷ max(|p|, 10⁻³)
    /// (one evaluation of f).
    fn parameter_derivative(&self, p: f64, y: &[f64], f: &[f64], dfdp: &mut [f64]) {
        let dp = 1e-7 * p.abs().max(1e-3);
        self.vector_field(p + dp, y, dfdp);
        for (d, z) in dfdp.iter_mut().zip(f) {
            *d = (*d - z) / dp;
        }
    }
}

/// [`PeriodicSystem::linearization_at_sample`]'s `∂f/∂y` on the rows and
/// columns `block` (the default of [`PeriodicSystem::decoupled_block_at_sample`]).
pub fn restricted_linearization<S: PeriodicSystem + ?Sized>(
    s: &S,
    p: f64,
    y: &[f64],
    block: &[usize],
    slot: usize,
) -> Mat<f64> {
    let mut dy = vec![0.0; y.len()];
    let j = s.linearization_at_sample(p, y, &mut dy, None, slot);
    Mat::from_fn(block.len(), block.len(), |r, c| j[(block[r], block[c])])
}

/// One periodic orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicOrbit {
    pub p_inf: f64,
    /// Initial state (q̇_lead = 0: a turning point of the lead coordinate).
    pub y0: Vec<f64>,
    /// Period (s).
    pub period: f64,
    /// max |q_lead| / h over the orbit.
    pub amplitude: f64,
    /// max q_lead / h and min q_lead / h (the quadratic terms make them differ).
    pub q_max: f64,
    pub q_min: f64,
    /// Largest |μ| other than the trivial multiplier.
    pub floquet_max: f64,
    pub stable: bool,
    /// Newton iterations of the corrector.
    pub iterations: usize,
    /// Harmonics of the harmonic balance's series (0: found by shooting).
    pub harmonics: usize,
    /// The harmonic balance's Fourier series of q (None: shooting).
    pub series: Option<FourierSeries>,
    /// The monodromy behind `floquet_max` and its RK4 steps, where the
    /// solver keeps it (the harmonic balance's, on its samples; None:
    /// shooting): the standing wave's symmetric block in the full basis.
    pub monodromy: Option<(usize, Mat<f64>)>,
}

impl PeriodicOrbit {
    pub fn freq_hz(&self) -> f64 {
        1.0 / self.period
    }
}

/// Eigenvalues of the monodromy matrix `m` of an orbit of period `t`: faer's
/// general solver, else (it has failed to converge on monodromies whose
/// velocity rows are ω² larger than their displacement rows) the small
/// Hessenberg–QR of [`crate::linalg::small_eigen`] on the similar matrix
/// `D⁻¹ M D`, `D = diag(1, …, 1, 1/ω₀, …, 1/ω₀)`, ω₀ = 2π/T (same eigenvalues,
/// entries of one order).
pub fn floquet_multipliers(m: &Mat<f64>, t: f64) -> Option<Vec<num_complex::Complex64>> {
    if let Ok(mu) = m.eigenvalues() {
        return Some(mu);
    }
    let n2 = m.nrows();
    let w0 = 2.0 * PI / t;
    let d = |i: usize| if i < n2 / 2 { 1.0 } else { 1.0 / w0 };
    let mut dense: Vec<f64> = (0..n2 * n2)
        .map(|k| {
            let (r, c) = (k / n2, k % n2);
            m[(r, c)] * d(c) / d(r)
        })
        .collect();
    crate::linalg::small_eigen::real_eigenvalues(&mut dense, n2)
}

/// The largest |μ| of the monodromy `m` (period `t`, at `p_inf`) other
/// than the trivial multiplier (the one nearest 1).
pub fn floquet_max(m: &Mat<f64>, t: f64, p_inf: f64) -> Result<f64> {
    let mu = floquet_multipliers(m, t).ok_or_else(|| {
        Error::Eigen(format!(
            "Floquet multipliers at p_inf = {p_inf}: no convergence"
        ))
    })?;
    let trivial = mu
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - 1.0).norm().total_cmp(&(b.1 - 1.0).norm()))
        .map(|(i, _)| i);
    let max = mu
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != trivial)
        .map(|(_, z)| z.norm())
        .fold(0.0, f64::max);
    Ok(max)
}

/// The scales of a branch's unknowns (state or coefficients / h, T/T₀,
/// p/p_c) and the RK4 steps of its monodromy over one period.
#[derive(Debug, Clone, Copy)]
pub struct Scales {
    pub p_c: f64,
    pub t0: f64,
    pub steps: usize,
}

impl Scales {
    /// The scales of the branch born at the Hopf point `(p_c, ω)` of `s`:
    /// T₀ = 2π/ω, and a period of T₀ in steps of the system's time step, at
    /// least 50.
    pub fn of_hopf<S: PeriodicSystem + ?Sized>(s: &S, p_c: f64, omega: f64) -> Self {
        let t0 = 2.0 * PI / omega;
        let steps = ((t0 / s.time_step()).ceil() as usize).max(50);
        Self { p_c, t0, steps }
    }
}

/// `a` on the quotient by its eigenvector `v` (`a v = λ v` to round-off):
/// with the Householder reflector P taking v to a multiple of e₁, P a P is
/// block upper triangular, λ its (0, 0) entry and the other eigenvalues
/// those of its trailing block. Returns (λ, the trailing block, |a v − λ v|
/// / (‖a‖ |v|)); `None` for a zero or non-finite v. Identifies a known
/// neutral direction (a time shift, a rotation) where picking the
/// eigenvalue nearest its value would mistake a critical one for it.
pub fn deflated(a: &Mat<f64>, v: &[f64]) -> Option<(f64, Mat<f64>, f64)> {
    let m = a.nrows();
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(norm.is_finite() && norm > 0.0) || v.len() != m || m < 2 {
        return None;
    }
    // w = u + sign(u₀) e₁ for u = v/|v|: P = I − 2 w wᵀ / wᵀw maps u to ∓e₁.
    let mut w: Vec<f64> = v.iter().map(|x| x / norm).collect();
    w[0] += if w[0] >= 0.0 { 1.0 } else { -1.0 };
    let ww: f64 = w.iter().map(|x| x * x).sum();
    // P a P = (a − 2 w (wᵀa)/ww) − 2 ((a − …) w) wᵀ/ww.
    let wa: Vec<f64> = (0..m)
        .map(|c| (0..m).map(|r| w[r] * a[(r, c)]).sum::<f64>())
        .collect();
    let left = Mat::from_fn(m, m, |r, c| a[(r, c)] - 2.0 * w[r] * wa[c] / ww);
    let lw: Vec<f64> = (0..m)
        .map(|r| (0..m).map(|c| left[(r, c)] * w[c]).sum::<f64>())
        .collect();
    let b = Mat::from_fn(m, m, |r, c| left[(r, c)] - 2.0 * lw[r] * w[c] / ww);
    let lambda = b[(0, 0)];
    let av_minus: f64 = (0..m)
        .map(|r| ((0..m).map(|c| a[(r, c)] * v[c]).sum::<f64>() - lambda * v[r]).powi(2))
        .sum::<f64>()
        .sqrt();
    let residual = av_minus / (a.norm_l2().max(f64::MIN_POSITIVE) * norm);
    Some((
        lambda,
        Mat::from_fn(m - 1, m - 1, |r, c| b[(r + 1, c + 1)]),
        residual,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A = S D S⁻¹ with D = diag(1, 2, 3, −0.5) and S unit lower triangular:
    /// deflated by S e₀ (the eigenvector of 1), the trailing block's
    /// eigenvalues are 2, 3, −0.5 and λ = 1, to round-off.
    #[test]
    fn deflation_by_a_known_eigenvector_leaves_the_others() {
        let d = [1.0, 2.0, 3.0, -0.5];
        let s = Mat::from_fn(4, 4, |r, c| match r.cmp(&c) {
            std::cmp::Ordering::Equal => 1.0,
            std::cmp::Ordering::Greater => 0.3 * (r + 2 * c + 1) as f64,
            std::cmp::Ordering::Less => 0.0,
        });
        let sd = Mat::from_fn(4, 4, |r, c| s[(r, c)] * d[c]);
        use faer::linalg::solvers::Solve;
        let s_inv = s.partial_piv_lu().solve(Mat::<f64>::identity(4, 4));
        let a = &sd * &s_inv;
        let v: Vec<f64> = (0..4).map(|r| s[(r, 0)]).collect();
        let (lambda, rest, residual) = deflated(&a, &v).unwrap();
        assert!((lambda - 1.0).abs() < 1e-13, "lambda {lambda}");
        assert!(residual < 1e-14, "residual {residual}");
        let mut ev: Vec<f64> = rest.eigenvalues().unwrap().iter().map(|z| z.re).collect();
        ev.sort_by(f64::total_cmp);
        for (got, want) in ev.iter().zip([-0.5, 2.0, 3.0]) {
            assert!((got - want).abs() < 1e-12, "{ev:?}");
        }
        assert!(deflated(&a, &[0.0; 4]).is_none());
    }
}
