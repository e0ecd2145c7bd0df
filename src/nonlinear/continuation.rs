//! Periodic orbits of the modal equations by shooting, their Floquet
//! multipliers, and pseudo-arclength continuation in p∞ from the Hopf point
//! (issue 9 item 4; Seydel, *Practical Bifurcation and Stability Analysis*,
//! 3rd ed., §7.3–7.5; Nayfeh & Balachandran, *Applied Nonlinear Dynamics*, §6).
//!
//! ```text
//! ẏ = f(y, p),  y = (q, q̇),   φ_T(y₀, p): the RK4 flow over T in K fixed steps (dt = T/K)
//! R(y₀, T, p) = [ φ_T(y₀) − y₀ ;  y₀[q̇_lead] ] = 0          (periodicity + phase: q̇_lead(0) = 0)
//! ∂R/∂(y₀, T) = [ M − I , f(φ_T) ; e_{q̇ lead}ᵀ , 0 ],   M = ∂φ_T/∂y₀ (variational equations
//!               Ẏ = J(y) Y in the same RK4, J exact from the tensors' entries)
//! continuation: X = (y₀/h, T/T₀, p/p_c), [R(X) ; τᵀ(X − X_k) − Δs] = 0, τ the unit secant
//!               of (q_lead/h, T/T₀, p/p_c) (the other components of τ are 0)
//! ```
//!
//! Floquet multipliers: the eigenvalues μ of the monodromy matrix M; one is
//! the trivial μ = 1 (the phase shift), the orbit is stable when every other
//! |μ| < 1 (`floquet_max`). A fold is where the branch's dp/ds changes sign.

use super::NonlinearModalSystem;
use super::rk4::Rk4;
use crate::error::{Error, Result};
use faer::Mat;
use faer::linalg::solvers::Solve;
use std::f64::consts::PI;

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
}

impl PeriodicOrbit {
    pub fn freq_hz(&self) -> f64 {
        1.0 / self.period
    }
}

/// Options of the shooting and the continuation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuationOptions {
    /// Newton tolerance on the scaled residual |R| / h.
    pub tol: f64,
    pub max_iterations: usize,
    /// Orbits on the branch.
    pub orbits: usize,
    /// Arclength step in the scaled variables (y/h, T/T₀, p/p_c).
    pub step: f64,
    /// A/h of the first orbit (from the Hopf eigenvector).
    pub first_amplitude: f64,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        Self {
            tol: 1e-9,
            max_iterations: 12,
            orbits: 20,
            step: 0.05,
            first_amplitude: 0.05,
        }
    }
}

/// `∂/∂z` of `Σ_e c_e Π_k z[idx_e,k]` for one row (entries `e`), added
/// with factor `scale` into `row` (length of z).
fn add_row_gradient<const K: usize>(
    rows: &super::tensors::SparseRows<K>,
    i: usize,
    z: &[f64],
    scale: f64,
    row: &mut [f64],
) {
    for e in rows.row_start[i]..rows.row_start[i + 1] {
        let idx = rows.idx[e];
        let c = rows.coef[e] * scale;
        for k in 0..K {
            let mut prod = c;
            for (j, &m) in idx.iter().enumerate() {
                if j != k {
                    prod *= z[m as usize];
                }
            }
            row[idx[k] as usize] += prod;
        }
    }
}

impl NonlinearModalSystem {
    /// Exact Jacobian `∂ẏ/∂y` of [`NonlinearModalSystem::coupled_rhs`]
    /// (nonlinear terms on) from the tensors' entries.
    pub fn rhs_jacobian(&self, p_inf: f64, y: &[f64]) -> Mat<f64> {
        let n = self.basis.len();
        let n2 = 2 * n;
        let mut j = Mat::<f64>::zeros(n2, n2);
        let mut row = vec![0.0; n2];
        for i in 0..n {
            j[(i, n + i)] = 1.0;
            row.iter_mut().for_each(|v| *v = 0.0);
            let inv_m = 1.0 / self.basis[i].mass;
            row[i] -= self.basis[i].omega2;
            if let Some(c) = self.damping_coefficient(i) {
                row[n + i] -= c;
            }
            if p_inf != 0.0 {
                let t = &self.tensors;
                let s = -p_inf * inv_m;
                for (a, l) in t.linear[i * n2..(i + 1) * n2].iter().enumerate() {
                    row[a] += s * l;
                }
                add_row_gradient(&t.quadratic, i, y, s, &mut row);
                add_row_gradient(&t.cubic, i, y, s, &mut row);
            }
            if let Some(st) = &self.structure {
                add_row_gradient(&st.quadratic, i, &y[..n], -inv_m, &mut row[..n]);
                add_row_gradient(&st.cubic, i, &y[..n], -inv_m, &mut row[..n]);
            }
            for (a, v) in row.iter().enumerate() {
                j[(n + i, a)] = *v;
            }
        }
        j
    }

    /// Eigenvalues of the linearised modal system at p∞ (state-space matrix at y = 0).
    fn linear_matrix(&self, p_inf: f64) -> Mat<f64> {
        let n2 = 2 * self.basis.len();
        let zero = vec![0.0; n2];
        jacobian(
            &|y: &[f64], dy: &mut [f64]| self.coupled_rhs(p_inf, true, y, dy),
            &zero,
            1e-9 * self.h,
        )
    }

    /// The Hopf point of the modal system: the lowest p∞ in (0, p_max] where
    /// a complex pair crosses to Re s > 0 (bisection to `rel` relative), and ω there.
    pub fn hopf_point(&self, p_max: f64, rel: f64) -> Result<(f64, f64)> {
        let growth = |p: f64| -> Result<(f64, f64)> {
            let ev = self
                .linear_matrix(p)
                .eigenvalues()
                .map_err(|e| Error::Eigen(format!("{e:?}")))?;
            let best = ev
                .iter()
                .filter(|z| z.im.abs() > 0.0)
                .max_by(|a, b| a.re.total_cmp(&b.re))
                .copied()
                .ok_or_else(|| Error::Other("no oscillatory eigenvalue".into()))?;
            Ok((best.re, best.im.abs()))
        };
        let samples = 200;
        let mut lo = 0.0;
        let mut hi = None;
        for k in 1..=samples {
            let p = p_max * k as f64 / samples as f64;
            if growth(p)?.0 > 0.0 {
                hi = Some(p);
                break;
            }
            lo = p;
        }
        let mut hi = hi.ok_or(Error::FlutterNotBracketed { p_inf_max: p_max })?;
        while hi - lo > rel * hi {
            let mid = 0.5 * (lo + hi);
            if growth(mid)?.0 > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let p = 0.5 * (lo + hi);
        Ok((p, growth(p)?.1))
    }

    /// RK4 over one period T in `steps` steps from y0, with the monodromy
    /// matrix when `variational`; returns (y(T), M, max |q_lead|).
    fn period_map(
        &self,
        p_inf: f64,
        y0: &[f64],
        period: f64,
        steps: usize,
        variational: bool,
    ) -> (Vec<f64>, Option<Mat<f64>>, (f64, f64)) {
        let n2 = y0.len();
        let lead = self.lead;
        let dt = period / steps as f64;
        let f = |y: &[f64], dy: &mut [f64]| self.coupled_rhs(p_inf, true, y, dy);
        let mut peak = (y0[lead], y0[lead]);
        if !variational {
            let mut y = y0.to_vec();
            let mut rk = Rk4::new(n2);
            let mut g = f;
            for _ in 0..steps {
                rk.step(&mut g, &mut y, dt);
                peak = (peak.0.max(y[lead]), peak.1.min(y[lead]));
            }
            return (y, None, peak);
        }
        // Augmented state (y, Y), Y = ∂y/∂y0 column-major, Ẏ = J(y) Y.
        let mut aug = vec![0.0; n2 * (n2 + 1)];
        aug[..n2].copy_from_slice(y0);
        for i in 0..n2 {
            aug[n2 + i * n2 + i] = 1.0;
        }
        let mut g = |z: &[f64], dz: &mut [f64]| {
            let (y, yy) = z.split_at(n2);
            f(y, &mut dz[..n2]);
            let j = self.rhs_jacobian(p_inf, y);
            let (_, dyy) = dz.split_at_mut(n2);
            for c in 0..n2 {
                for r in 0..n2 {
                    let mut s = 0.0;
                    for k in 0..n2 {
                        s += j[(r, k)] * yy[c * n2 + k];
                    }
                    dyy[c * n2 + r] = s;
                }
            }
        };
        let mut rk = Rk4::new(aug.len());
        for _ in 0..steps {
            rk.step(&mut g, &mut aug, dt);
            peak = (peak.0.max(aug[lead]), peak.1.min(aug[lead]));
        }
        let m = Mat::from_fn(n2, n2, |r, c| aug[n2 + c * n2 + r]);
        (aug[..n2].to_vec(), Some(m), peak)
    }

    /// Newton on the period map at fixed p∞ (shooting) from (y0, T).
    pub fn periodic_orbit(
        &self,
        p_inf: f64,
        y0: &[f64],
        period: f64,
        steps: usize,
        opts: &ContinuationOptions,
    ) -> Result<PeriodicOrbit> {
        let n2 = y0.len();
        let vel = self.basis.len() + self.lead;
        let mut y = y0.to_vec();
        let mut t = period;
        for it in 0..opts.max_iterations {
            let (yt, m, _) = self.period_map(p_inf, &y, t, steps, true);
            let m = m.expect("variational");
            let mut ft = vec![0.0; n2];
            self.coupled_rhs(p_inf, true, &yt, &mut ft);
            let res: Vec<f64> = (0..n2).map(|i| yt[i] - y[i]).collect();
            let norm = res.iter().fold(y[vel].abs(), |a, v| a.max(v.abs())) / self.h;
            let jac = Mat::from_fn(n2 + 1, n2 + 1, |r, c| match (r < n2, c < n2) {
                (true, true) => m[(r, c)] - if r == c { 1.0 } else { 0.0 },
                (true, false) => ft[r],
                (false, true) => (c == vel) as u8 as f64,
                (false, false) => 0.0,
            });
            if norm < opts.tol {
                return self.finish(p_inf, y, t, steps, &m, it);
            }
            let rhs = Mat::from_fn(n2 + 1, 1, |r, _| if r < n2 { -res[r] } else { -y[vel] });
            let dx = jac.partial_piv_lu().solve(&rhs);
            for i in 0..n2 {
                y[i] += dx[(i, 0)];
            }
            t += dx[(n2, 0)];
        }
        Err(Error::Other(format!(
            "shooting did not converge at p_inf = {p_inf} in {} iterations",
            opts.max_iterations
        )))
    }

    fn finish(
        &self,
        p_inf: f64,
        y: Vec<f64>,
        t: f64,
        steps: usize,
        m: &Mat<f64>,
        it: usize,
    ) -> Result<PeriodicOrbit> {
        let (_, _, peak) = self.period_map(p_inf, &y, t, steps, false);
        let finite = y.iter().all(|v| v.is_finite()) && t.is_finite() && t > 0.0;
        if !finite || !(peak.0.is_finite() && peak.1.is_finite()) {
            return Err(Error::Other(format!(
                "continuation: the orbit at p_inf = {p_inf} is not finite (period {t})"
            )));
        }
        let mu = m
            .eigenvalues()
            .map_err(|e| Error::Eigen(format!("Floquet multipliers at p_inf = {p_inf}: {e:?}")))?;
        let trivial = mu
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - 1.0).norm().total_cmp(&(b.1 - 1.0).norm()))
            .map(|(i, _)| i);
        let floquet_max = mu
            .iter()
            .enumerate()
            .filter(|(i, _)| Some(*i) != trivial)
            .map(|(_, z)| z.norm())
            .fold(0.0, f64::max);
        Ok(PeriodicOrbit {
            p_inf,
            y0: y,
            period: t,
            amplitude: peak.0.abs().max(peak.1.abs()) / self.h,
            q_max: peak.0 / self.h,
            q_min: peak.1 / self.h,
            floquet_max,
            stable: floquet_max < 1.0 + 1e-6,
            iterations: it,
        })
    }

    /// The branch of periodic orbits born at the Hopf point `(p_c, ω)`, by
    /// pseudo-arclength continuation (module docs).
    pub fn continue_branch(
        &self,
        p_c: f64,
        omega: f64,
        opts: &ContinuationOptions,
    ) -> Result<Vec<PeriodicOrbit>> {
        let n = self.basis.len();
        let n2 = 2 * n;
        let vel = n + self.lead;
        let t0 = 2.0 * PI / omega;
        let steps = ((t0 / self.dt).ceil() as usize).max(50);
        // Hopf eigenvector: A v = iω v, phase so that q̇_lead = 0 and q_lead > 0.
        let a = self.linear_matrix(p_c);
        let evd = a.eigen().map_err(|e| Error::Eigen(format!("{e:?}")))?;
        let s = evd.S().column_vector();
        let (mut best, mut dist) = (0, f64::INFINITY);
        for k in 0..n2 {
            let z = s[k];
            let d = (z.re).abs() + (z.im - omega).abs();
            if d < dist {
                dist = d;
                best = k;
            }
        }
        let u = evd.U();
        let v: Vec<num_complex::Complex64> = (0..n2).map(|i| u[(i, best)]).collect();
        let phase = num_complex::Complex64::new(0.0, 1.0) * v[vel].conj();
        let phase = if phase.norm() > 0.0 {
            phase / phase.norm()
        } else {
            phase + 1.0
        };
        let mut y0: Vec<f64> = v.iter().map(|z| (z * phase).re).collect();
        if y0[self.lead] < 0.0 {
            y0.iter_mut().for_each(|x| *x = -*x);
        }
        let scale = opts.first_amplitude * self.h / y0[self.lead].abs();
        y0.iter_mut().for_each(|x| *x *= scale);
        y0[vel] = 0.0;
        // First orbit: shooting at fixed p slightly above p_c, then a second one.
        let mut branch = Vec::new();
        let first = self.periodic_orbit(p_c * (1.0 + 1e-3), &y0, t0, steps, opts)?;
        branch.push(first);
        let second = {
            let f = &branch[0];
            let y: Vec<f64> = f.y0.iter().map(|x| x * 1.3).collect();
            self.periodic_orbit(p_c * (1.0 + 2e-3), &y, f.period, steps, opts)?
        };
        branch.push(second);
        // Scaled unknowns X = (y/h, T/T0, p/p_c).
        let pack = |o: &PeriodicOrbit| -> Vec<f64> {
            let mut x: Vec<f64> = o.y0.iter().map(|v| v / self.h).collect();
            x.push(o.period / t0);
            x.push(o.p_inf / p_c);
            x
        };
        while branch.len() < opts.orbits {
            let k = branch.len();
            let (xa, xb) = (pack(&branch[k - 2]), pack(&branch[k - 1]));
            // The arclength is measured in (q_lead/h, T/T₀, p/p_c) only: the
            // other coordinates include membrane-stiff modes whose multipliers
            // can lie near 1 (ring frequency ≈ 5 ω here), so their components of
            // the secant are ill-determined and would absorb the step.
            let lead = self.lead;
            let mut tau: Vec<f64> = xb
                .iter()
                .zip(&xa)
                .enumerate()
                .map(|(i, (b, a))| if i == lead || i >= n2 { b - a } else { 0.0 })
                .collect();
            let norm = tau.iter().map(|v| v * v).sum::<f64>().sqrt();
            tau.iter_mut().for_each(|v| *v /= norm);
            let ds = if k == 2 {
                norm.max(opts.step.min(norm * 4.0))
            } else {
                opts.step
            };
            let mut x: Vec<f64> = xb.iter().zip(&tau).map(|(b, t)| b + ds * t).collect();
            let mut done = None;
            for it in 0..opts.max_iterations {
                let y: Vec<f64> = x[..n2].iter().map(|v| v * self.h).collect();
                let (t, p) = (x[n2] * t0, x[n2 + 1] * p_c);
                let (yt, m, _) = self.period_map(p, &y, t, steps, true);
                let m = m.expect("variational");
                let mut ft = vec![0.0; n2];
                self.coupled_rhs(p, true, &yt, &mut ft);
                // ∂φ/∂p by a forward difference (one more period).
                let dp = 1e-6 * p_c;
                let (yp, _, _) = self.period_map(p + dp, &y, t, steps, false);
                let res: Vec<f64> = (0..n2).map(|i| (yt[i] - y[i]) / self.h).collect();
                let arc: f64 = x
                    .iter()
                    .zip(&xb)
                    .zip(&tau)
                    .map(|((xi, bi), ti)| ti * (xi - bi))
                    .sum::<f64>()
                    - ds;
                let norm = res
                    .iter()
                    .fold(y[vel].abs() / self.h, |a, v| a.max(v.abs()))
                    .max(arc.abs());
                if norm < opts.tol {
                    done = Some(self.finish(p, y, t, steps, &m, it)?);
                    break;
                }
                let dim = n2 + 2;
                let jac = Mat::from_fn(dim, dim, |r, c| {
                    if r < n2 {
                        if c < n2 {
                            m[(r, c)] - if r == c { 1.0 } else { 0.0 }
                        } else if c == n2 {
                            ft[r] * t0 / self.h
                        } else {
                            (yp[r] - yt[r]) / dp * p_c / self.h
                        }
                    } else if r == n2 {
                        (c == vel) as u8 as f64
                    } else {
                        tau[c]
                    }
                });
                let rhs = Mat::from_fn(dim, 1, |r, _| {
                    if r < n2 {
                        -res[r]
                    } else if r == n2 {
                        -y[vel] / self.h
                    } else {
                        -arc
                    }
                });
                let dx = jac.partial_piv_lu().solve(&rhs);
                for i in 0..dim {
                    x[i] += dx[(i, 0)];
                }
            }
            match done {
                Some(o) => branch.push(o),
                None => {
                    return Err(Error::Other(format!(
                        "continuation: corrector did not converge after orbit {} (p_inf = {:.6})",
                        k,
                        branch[k - 1].p_inf
                    )));
                }
            }
        }
        Ok(branch)
    }
}

/// Central-difference Jacobian of `f` at y.
fn jacobian(f: &dyn Fn(&[f64], &mut [f64]), y: &[f64], eps: f64) -> Mat<f64> {
    let n = y.len();
    let mut j = Mat::<f64>::zeros(n, n);
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    let mut yy = y.to_vec();
    for c in 0..n {
        yy[c] = y[c] + eps;
        f(&yy, &mut fp);
        yy[c] = y[c] - eps;
        f(&yy, &mut fm);
        yy[c] = y[c];
        for r in 0..n {
            j[(r, c)] = (fp[r] - fm[r]) / (2.0 * eps);
        }
    }
    j
}
