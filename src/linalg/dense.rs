//! Dense symmetric generalized eigen solver on faer: every eigenpair, the
//! lowest to full precision. The oracle of the banded path ([`super::lanczos`])
//! and the solver of the full FE spectrum (`flutter_modes = 0`).

use crate::error::{Error, Result};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatRef, Par, Side};

/// Eigenpairs of `K x = λ M x` (K, M symmetric, M positive definite), the
/// lowest eigenvalues computed to full relative accuracy.
#[derive(Debug, Clone)]
pub struct SymmetricEigen {
    /// λ ascending.
    pub values: Vec<f64>,
    /// Eigenvectors, M-orthonormal (`Xᵀ M X = I`), one column per λ.
    pub vectors: Mat<f64>,
    /// The shift σ = 1e-10 max K_ii/M_ii; |λ| below about 1e-2 σ are round-off
    /// zeros (the round-off of K itself is ~ε max K_ii = 1e-6 σ).
    pub shift: f64,
}

/// Symmetric generalized eigenproblem in shift-and-invert form:
///
/// ```text
/// K + σM = L Lᵀ,   C = L⁻¹ M L⁻ᵀ (symmetrised),   C u = θ u,
/// λ = 1/θ − σ,     x = L⁻ᵀ u / √θ
/// ```
///
/// Finite-element spectra span 10–15 decades (membrane and w,x modes of short
/// elements); reducing with the Cholesky factor of M resolves λ only to
/// ε·λ_max, which for thin shells is 1e-3 of the lowest λ. Inverting resolves θ
/// to ε·θ_max, i.e. the *lowest* λ to full precision. Both matrices are first
/// scaled to unit mass diagonal (dofs of mixed units: w and w,x), and
/// `σ = 1e-10 max K_ii/M_ii` keeps K + σM positive definite for free ends
/// (rigid-body modes). If K + σM is not positive definite, K has an eigenvalue
/// below −σ: [`Error::NotPositiveDefinite`] with that eigenvalue (a buckled
/// shell, for the caller).
pub fn symmetric_generalized_eigen(
    k: MatRef<'_, f64>,
    m: MatRef<'_, f64>,
) -> Result<SymmetricEigen> {
    let n = k.nrows();
    let scale: Vec<f64> = (0..n).map(|i| 1.0 / m[(i, i)].sqrt()).collect();
    if scale.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(Error::MassNotPositiveDefinite { n: 0 });
    }
    let m = Mat::from_fn(n, n, |i, j| m[(i, j)] * scale[i] * scale[j]);
    let k = Mat::from_fn(n, n, |i, j| k[(i, j)] * scale[i] * scale[j]);
    let kmax = (0..n).map(|i| k[(i, i)].abs()).fold(0.0, f64::max);
    let shift = 1e-10 * kmax.max(f64::MIN_POSITIVE);
    let a = Mat::from_fn(n, n, |i, j| k[(i, j)] + shift * m[(i, j)]);
    let Ok(llt) = a.llt(Side::Lower) else {
        return Err(Error::NotPositiveDefinite {
            lowest: lowest_eigenvalue(&k, &m)?,
        });
    };
    let l = llt.L();
    // C = L⁻¹ M L⁻ᵀ: solve L Y = M, then L Cᵀ = Yᵀ.
    let mut y = m.clone();
    solve_lower_triangular_in_place(l, y.as_mut(), Par::Seq);
    let mut c = y.transpose().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| Error::Eigen(format!("{e:?}")))?;
    let theta: Vec<f64> = evd.S().column_vector().iter().copied().collect();
    let mut u = evd.U().to_owned();
    solve_upper_triangular_in_place(l.transpose(), u.as_mut(), Par::Seq);
    // θ ascending ⇒ λ descending: reverse. Scaled coordinates first.
    let v = Mat::from_fn(n, n, |i, j| {
        let col = n - 1 - j;
        u[(i, col)] / theta[col].sqrt()
    });
    let values = rayleigh_quotients(&k, &m, &v);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let vectors = Mat::from_fn(n, n, |i, j| v[(i, order[j])] * scale[i]);
    Ok(SymmetricEigen {
        values: order.iter().map(|&j| values[j]).collect(),
        vectors,
        shift,
    })
}

/// `λ_j = x_jᵀ K x_j / x_jᵀ M x_j` of each column.
///
/// θ is resolved to ε·θ_max; with rigid-body modes (θ = 1/σ, λ = 0) beside
/// elastic ones (λ ≫ σ) that is only ε λ/σ ~ 1e-9 relative for λ. The vectors
/// are better than that (their error is ε θ_max over the gap, mostly along
/// the rigid modes, which K does not see), so the Rayleigh quotient, whose
/// error is the square of the vector's, restores λ to full precision.
pub(crate) fn rayleigh_quotients(k: &Mat<f64>, m: &Mat<f64>, x: &Mat<f64>) -> Vec<f64> {
    let kx = k * x;
    let mx = m * x;
    (0..x.ncols())
        .map(|j| {
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..x.nrows() {
                num += x[(i, j)] * kx[(i, j)];
                den += x[(i, j)] * mx[(i, j)];
            }
            num / den
        })
        .collect()
}

/// Lowest λ of `K x = λ M x` by the Cholesky factor of M: accurate to ε·λ_max,
/// enough to report how far below zero an indefinite K goes.
pub(crate) fn lowest_eigenvalue(k: &Mat<f64>, m: &Mat<f64>) -> Result<f64> {
    let llt = m
        .llt(Side::Lower)
        .map_err(|_| Error::MassNotPositiveDefinite { n: 0 })?;
    let l = llt.L();
    let mut y = k.clone();
    solve_lower_triangular_in_place(l, y.as_mut(), Par::Seq);
    let mut c = y.transpose().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let n = c.nrows();
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let values = c
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|e| Error::Eigen(format!("{e:?}")))?;
    Ok(values[0])
}

/// Eigen decomposition of a symmetric positive semi-definite `K` in its
/// Jacobi-scaled form, for its pseudo-inverse:
///
/// ```text
/// D = diag(√|K_ii|),   D⁻¹ (K + Kᵀ)/2 D⁻¹ = X Λ Xᵀ,   K⁺ = Σ_{λ_c > 1e-12 λ_max} D⁻¹ x_c x_cᵀ D⁻¹ / λ_c
/// ```
///
/// The scaling makes the cut relative to each field's own stiffness (fields
/// of mixed units: u, v and w of in-plane and radial shapes); the dropped
/// directions are K's null space (the axial translation of free u ends).
pub struct ScaledSymmetricEigen {
    d: Vec<f64>,
    lam: Vec<f64>,
    x: Mat<f64>,
    lmax: f64,
}

impl ScaledSymmetricEigen {
    pub fn new(k: MatRef<'_, f64>) -> Result<Self> {
        let m = k.nrows();
        let d: Vec<f64> = (0..m)
            .map(|a| k[(a, a)].abs().sqrt().max(f64::MIN_POSITIVE))
            .collect();
        let scaled =
            Mat::<f64>::from_fn(m, m, |a, b| 0.5 * (k[(a, b)] + k[(b, a)]) / (d[a] * d[b]));
        let evd = scaled
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| Error::Eigen(format!("{e:?}")))?;
        let lam: Vec<f64> = evd.S().column_vector().iter().copied().collect();
        let x = evd.U().to_owned();
        let lmax = lam.iter().copied().fold(0.0, f64::max);
        Ok(Self { d, lam, x, lmax })
    }

    /// `(c, λ_c)` of the kept eigenpairs, λ_c > 1e-12 λ_max, in ascending order.
    pub fn kept(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        let lmax = self.lmax;
        self.lam
            .iter()
            .copied()
            .enumerate()
            .filter(move |&(_, l)| l > 1e-12 * lmax)
    }

    /// Component `a` of the scaled eigenvector `c` (`x_c` above).
    pub fn x(&self, a: usize, c: usize) -> f64 {
        self.x[(a, c)]
    }

    /// The scale `D_aa`.
    pub fn d(&self, a: usize) -> f64 {
        self.d[a]
    }

    /// `out −= K⁺ b`.
    pub fn subtract_pseudo_solve(&self, b: &[f64], out: &mut [f64]) {
        let m = self.d.len();
        for (c, l) in self.kept() {
            let proj: f64 = (0..m).map(|j| self.x[(j, c)] / self.d[j] * b[j]).sum();
            for (j, o) in out.iter_mut().enumerate().take(m) {
                *o -= self.x[(j, c)] / self.d[j] * proj / l;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generalized_eigen_residuals_are_round_off() {
        // Random SPD pair; ‖Kx − λMx‖ / (‖K‖‖x‖) below 1e-12.
        let n = 30;
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let a = Mat::<f64>::from_fn(n, n, |_, _| rnd());
        let b = Mat::<f64>::from_fn(n, n, |_, _| rnd());
        let k = &a * a.transpose();
        let m = &b * b.transpose() + Mat::<f64>::identity(n, n);
        let eig = symmetric_generalized_eigen(k.as_ref(), m.as_ref()).unwrap();
        let (vals, x) = (eig.values, eig.vectors);
        for (j, &lam) in vals.iter().enumerate() {
            let xj = x.col(j);
            let r = &k * xj - (&m * xj) * lam;
            let res = r.norm_l2() / (k.norm_l2() * xj.norm_l2());
            assert!(res < 1e-12, "mode {j}: residual {res:e}");
        }
        let g = x.transpose() * &m * &x;
        assert!((g - Mat::<f64>::identity(n, n)).norm_max() < 1e-10);
    }

    #[test]
    fn scaled_pseudo_inverse_solves_in_the_range_and_drops_the_null_space() {
        // K = S A Aᵀ S with A of rank n − 1 (a null vector) and S of mixed
        // scales (1e-3 … 1e3): for b = K y, K (K⁺ b) = b to round-off, and K⁺ b
        // has no part along the null vector S⁻¹ z of K.
        let n = 12;
        let mut seed = 11u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let a = Mat::<f64>::from_fn(n, n - 1, |_, _| rnd());
        let s: Vec<f64> = (0..n)
            .map(|i| 10f64.powf(-3.0 + 6.0 * i as f64 / (n - 1) as f64))
            .collect();
        let aat = &a * a.transpose();
        let k = Mat::<f64>::from_fn(n, n, |i, j| s[i] * aat[(i, j)] * s[j]);
        let y: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let b: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| k[(i, j)] * y[j]).sum())
            .collect();
        let e = ScaledSymmetricEigen::new(k.as_ref()).unwrap();
        assert_eq!(e.kept().count(), n - 1);
        let mut z = vec![0.0; n];
        e.subtract_pseudo_solve(&b, &mut z);
        let kz: Vec<f64> = (0..n)
            .map(|i| -(0..n).map(|j| k[(i, j)] * z[j]).sum::<f64>())
            .collect();
        let bmax = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = kz
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(err < 1e-9 * bmax, "K K⁺ b − b: {err:e} of {bmax:e}");
        // The null vector of K: S⁻¹ times the null vector of A Aᵀ.
        let null = aat.self_adjoint_eigen(Side::Lower).unwrap();
        let v: Vec<f64> = (0..n).map(|i| null.U()[(i, 0)] / s[i]).collect();
        let kv = (0..n).fold(0.0f64, |m, i| {
            m.max((0..n).map(|j| k[(i, j)] * v[j]).sum::<f64>().abs())
        });
        assert!(kv < 1e-12 * k.norm_max() * v.iter().fold(0.0f64, |m, x| m.max(x.abs())));
        // K⁺ b lies in D⁻¹ span(kept x_c): in the scaled coordinates D z it is
        // orthogonal to the dropped direction D v.
        let dz: Vec<f64> = (0..n).map(|i| e.d(i) * z[i]).collect();
        let dv: Vec<f64> = (0..n).map(|i| e.d(i) * v[i]).collect();
        let norm = |u: &[f64]| u.iter().map(|x| x * x).sum::<f64>().sqrt();
        let along = dz.iter().zip(&dv).map(|(p, q)| p * q).sum::<f64>() / (norm(&dz) * norm(&dv));
        assert!(
            along.abs() < 1e-9,
            "K⁺ b along the null direction: {along:e}"
        );
    }
}
