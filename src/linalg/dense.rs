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
}
