//! The lowest eigenpairs of a banded symmetric pencil by shift-and-invert
//! block Lanczos with full reorthogonalisation.
//!
//! ```text
//! K x = λ M x,   A = K + σM = L Lᵀ (banded),   T = A⁻¹ M,   T x = θ x,   θ = 1/(λ + σ)
//! Q = [q₁ … q_J],  Qᵀ M Q = I,   H = Qᵀ M T Q,   H s = θ s,   x = Q s
//! ‖T x − θ x‖_M = ‖H_{J+1:, 1:J} s‖         (the Krylov residual, no extra solve)
//! ```
//!
//! T is self-adjoint in the M inner product, so the Krylov space of a block of
//! p start vectors, M-orthonormalised twice (classical Gram–Schmidt, twice is
//! enough), gives a symmetric H whose Ritz pairs converge to the largest θ,
//! i.e. the lowest λ, first. Shift and scaling are those of the dense solver
//! ([`super::dense`]): unit mass diagonal and `σ = 1e-10 max K_ii`, so the
//! lowest λ are resolved to full precision (θ to ε·θ_max) and free ends'
//! rigid-body modes (λ = 0, θ = 1/σ) come out first. A block of p = 3 finds
//! eigenvalues of multiplicity up to 3 (the two rigid modes of a free–free
//! shell at n = 0 or 1). Cost per column: one banded solve (`4Nb`) and the
//! reorthogonalisation (`4NJ`); a dense solve would be `N³`.

use super::banded::{BandCholesky, BandLdlt, Banded, dot, negative_eigenvalues};
use super::dense::{SymmetricEigen, lowest_eigenvalue, symmetric_generalized_eigen};
use crate::error::{Error, Result};
use faer::{ColMut, ColRef, Mat};

/// Start block size: the largest multiplicity found reliably.
const BLOCK: usize = 1;

/// Systems this small (or asked for this large a share of their spectrum) go
/// to the dense solver, which is then as cheap.
const DENSE_BELOW: usize = 48;

/// The `count` lowest eigenpairs of `K x = λ M x` (K, M symmetric banded, M
/// positive definite): λ ascending, vectors M-orthonormal, the same contract
/// and errors as [`symmetric_generalized_eigen`] (which returns all of them).
///
/// Fails with [`Error::NotPositiveDefinite`] (K has an eigenvalue below −σ,
/// with the lowest eigenvalue) like the dense solver.
pub fn lowest_eigenpairs(k: &Banded, m: &Banded, count: usize) -> Result<SymmetricEigen> {
    let n = k.dim();
    let count = count.min(n);
    if n < DENSE_BELOW || 3 * count >= n {
        let mut eig = symmetric_generalized_eigen(k.to_dense().as_ref(), m.to_dense().as_ref())?;
        eig.values.truncate(count);
        eig.vectors = eig.vectors.subcols(0, count).to_owned();
        return Ok(eig);
    }
    let scale: Vec<f64> = (0..n).map(|i| 1.0 / m.get(i, i).sqrt()).collect();
    if scale.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(Error::MassNotPositiveDefinite { n: 0 });
    }
    let ms = m.scaled(&scale);
    let ks = k.scaled(&scale);
    let kmax = (0..n).map(|i| ks.get(i, i).abs()).fold(0.0, f64::max);
    let shift = 1e-10 * kmax.max(f64::MIN_POSITIVE);
    let a = Banded::combination(&[(1.0, &ks), (shift, &ms)]);
    let Ok(chol) = BandCholesky::factor(&a) else {
        return Err(Error::NotPositiveDefinite {
            lowest: lowest_eigenvalue(&ks.to_dense(), &ms.to_dense())?,
        });
    };
    let (mut values, mut vectors) = lowest_by_slices(&ks, &ms, &chol, shift, count)?;
    // Rigid-body modes (λ ≈ 0, θ = 1/σ) beside elastic ones (λ ≫ σ) leave the
    // elastic θ resolved to only ε λ/σ of θ_max and their vectors contaminated
    // at that level. Then solve again about half the lowest elastic λ: K + σM
    // stays positive definite (nothing lies below −σ₀), the rigid and elastic
    // θ are now of one size, and everything is resolved to full precision.
    let rigid = |v: &f64| v.abs() <= 1e-2 * shift;
    if let Some(&elastic) = values.iter().find(|v| !rigid(v))
        && values.iter().any(rigid)
        && elastic > 1e3 * shift
    {
        let better = 0.5 * elastic;
        let a = Banded::combination(&[(1.0, &ks), (better, &ms)]);
        let chol = BandCholesky::factor(&a).map_err(|pivot| {
            Error::Eigen(format!(
                "K + σM lost definiteness at pivot {pivot} for σ = {better:e}"
            ))
        })?;
        (values, vectors) = lowest_by_slices(&ks, &ms, &chol, better, count)?;
    }
    for c in 0..vectors.ncols() {
        for (i, sc) in scale.iter().enumerate() {
            vectors[(i, c)] *= sc;
        }
    }
    Ok(SymmetricEigen {
        values,
        vectors,
        shift,
    })
}

/// The `count` lowest pairs of the scaled pencil from the factor `chol` of
/// `K + σM`, σ = `shift` (≥ −λ₁), with a restart inside the spectrum when the
/// wanted eigenvalues crowd.
///
/// Low wave numbers' lowest modes crowd below the ring frequency (n = 1 of
/// the seed shell: the 3rd to 10th within 11 %, the 10th and 11th within
/// 0.1 %), and about σ ≈ 0 the Krylov space resolves such a cluster only
/// after ~10 columns a pair. So a run stops at `3 r + 10` columns (r pairs
/// still wanted); its converged lowest pairs are then locked (kept, and every
/// new direction made M-orthogonal to them) and the next run shifts to σ₁
/// between the last locked λ_k and the estimate of λ_{k+1} (an upper bound:
/// Ritz values interlace), where the rest are the largest θ = 1/(λ − σ₁)
/// of the locked space's complement, spread apart:
///
/// ```text
/// K − σ₁M = L D Lᵀ  (banded, indefinite: exactly k negative pivots, checked),   θ = 1/(λ − σ₁)
/// ```
///
/// and so on up the cluster. The next run starts from the sum of the capped
/// run's unconverged Ritz vectors (in the locked space's complement), not a
/// random direction: they already hold most of the wanted eigenvectors (n = 1
/// of the seed shell, ten pairs: 117 columns in four runs from random starts,
/// 94 in three). If no σ₁ gives k negative pivots, or the pivots are too
/// small, a run about the first shift goes on without a cap.
fn lowest_by_slices(
    ks: &Banded,
    ms: &Banded,
    chol: &BandCholesky,
    shift: f64,
    count: usize,
) -> Result<(Vec<f64>, Mat<f64>)> {
    let solve = |x: &mut [f64]| chol.solve_in_place(x);
    let cap = |remaining: usize| 3 * remaining + 10;
    let mut run = shift_invert(ks, ms, &solve, shift, shift, count, None, None, cap(count))?;
    'restart: loop {
        let (values, vectors, next, start) = match run {
            Run::Done(values, vectors) => return Ok((values, vectors)),
            Run::Stalled {
                locked: (values, vectors),
                next,
                start,
            } => (values, vectors, next, start),
        };
        let k = values.len();
        let last = values[k - 1];
        let mut sigma = last + 0.9 * (next - last);
        for _ in 0..6 {
            let a = Banded::combination(&[(1.0, ks), (-sigma, ms)]);
            match BandLdlt::factor(&a) {
                Some(f) if f.negative == k => {
                    let solve = |x: &mut [f64]| f.solve_in_place(x);
                    let locked = Some(vectors.as_ref());
                    run = shift_invert(
                        ks,
                        ms,
                        &solve,
                        -sigma,
                        shift,
                        count,
                        locked,
                        Some(&start),
                        cap(count - k),
                    )?;
                    continue 'restart;
                }
                // σ₁ passed λ_{k+1} (or sits on a leading block's eigenvalue):
                // closer to λ_k.
                _ => sigma = last + 0.5 * (sigma - last),
            }
        }
        break;
    }
    match shift_invert(ks, ms, &solve, shift, shift, count, None, None, usize::MAX)? {
        Run::Done(values, vectors) => Ok((values, vectors)),
        Run::Stalled { .. } => unreachable!("no cap"),
    }
}

/// A Lanczos run: the `count` pairs, or (capped) the converged lowest ones,
/// their vectors, and the estimate of the next λ.
enum Run {
    Done(Vec<f64>, Mat<f64>),
    Stalled {
        locked: (Vec<f64>, Mat<f64>),
        next: f64,
        /// The sum of the unconverged Ritz vectors: the next run's start.
        start: Vec<f64>,
    },
}

/// Lanczos on `T = (K + σM)⁻¹ M` (`solve` applies `(K + σM)⁻¹`) in the
/// M-complement of `locked` (M-orthonormal eigenvectors of the lowest
/// eigenvalues, below −σ; none in a first run) until the wanted Ritz pairs
/// converge, then their Ritz pairs ([`ritz_pairs`]) after the locked ones.
/// With more than `cap` columns unconverged, it returns the converged lowest
/// pairs instead (if any).
#[allow(clippy::too_many_arguments)]
fn shift_invert(
    ks: &Banded,
    ms: &Banded,
    solve: &dyn Fn(&mut [f64]),
    shift: f64,
    floor: f64,
    count: usize,
    locked: Option<faer::MatRef<'_, f64>>,
    start: Option<&[f64]>,
    cap: usize,
) -> Result<Run> {
    let n = ks.dim();
    let fixed = locked.map_or(0, |x| x.ncols());
    // Room for the 2–3 columns per pair that convergence takes (it grows if not).
    let mut krylov = Krylov::new(ms, n, fixed + 3 * count + 8);
    if let Some(x) = locked {
        krylov.lock(x);
    }
    let mut seed = 0x9e37_79b9_7f4a_7c15u64 ^ n as u64;
    let started = start.is_some_and(|v| krylov.push_start(v));
    for _ in usize::from(started)..BLOCK {
        krylov.push_random(&mut seed);
    }
    let mut processed = fixed;
    // The largest Ritz values of the last convergence check.
    let mut theta: Vec<f64> = Vec::new();
    // Pairs sought beside the locked ones: `count − fixed`, or more when the
    // Sturm check finds eigenvalues below the last one that the Krylov space
    // has not reached yet.
    let mut wanted = count - fixed;
    // Convergence takes 2–3 columns per wanted pair: the first check at two.
    let mut next_check = fixed + 2 * wanted + BLOCK;
    let mut last_check: Option<(usize, f64)> = None;
    loop {
        // T q_j, orthogonalised against the basis: column j of H, and the next q.
        let mut w = krylov.m_column(processed);
        solve(&mut w);
        let Orthogonalised {
            mut coeffs,
            mw,
            norm: beta,
        } = krylov.orthogonalise(&mut w);
        let before = coeffs.iter().map(|c| c * c).sum::<f64>().sqrt();
        if krylov.len < n {
            if beta > 1e-10 * before {
                coeffs.push(beta);
                krylov.push_normalised(&w, &mw, beta);
            } else {
                // T q_j lies in the basis already (an invariant subspace): go
                // on from a fresh direction; its H entry is round-off zero.
                coeffs.push(0.0);
                krylov.push_random(&mut seed);
            }
        }
        krylov.h.push(coeffs);
        processed += 1;
        let complete = processed == krylov.len;
        // Ritz checks (a dense eigen of H each) every few columns, not every one.
        if complete || (processed >= next_check && processed % BLOCK == 0) {
            let estimate = krylov.ritz_estimate(processed, wanted)?;
            theta.clone_from(&estimate.theta);
            next_check = processed + check_step(processed - fixed, estimate.worst, last_check);
            last_check = Some((processed - fixed, estimate.worst));
            if complete {
                break;
            }
            if !estimate.converged && processed - fixed >= cap && estimate.prefix > 0 {
                // Capped: hand the converged lowest pairs on, with the
                // estimate of the next eigenvalue.
                let k = estimate.prefix;
                let (values, vectors) =
                    ritz_pairs(ks, &krylov, processed, &estimate.theta[..k], locked)?;
                let next = 1.0 / estimate.theta[k] - shift;
                let rest = krylov.ritz(processed, &estimate.theta[k..])?;
                let coords: Vec<f64> = (0..processed - fixed)
                    .map(|r| rest.vectors.iter().map(|v| v[r]).sum())
                    .collect();
                let start = (krylov.q.subcols(fixed, processed - fixed)
                    * faer::ColRef::from_slice(&coords))
                .iter()
                .copied()
                .collect();
                return Ok(Run::Stalled {
                    locked: (values, vectors),
                    next,
                    start,
                });
            }
            if estimate.converged {
                // Sturm check: as many eigenvalues below (just above) the
                // highest pair as pairs found, else Lanczos missed some
                // (a cluster, or a multiple eigenvalue, that a single start
                // vector reaches late): seek them too, from a fresh direction.
                let highest = 1.0 / estimate.theta[wanted - 1] - shift;
                let mut mu = highest + 1e-6 * highest.abs().max(floor);
                let below = loop {
                    let a = Banded::combination(&[(1.0, ks), (-mu, ms)]);
                    match negative_eigenvalues(&a) {
                        Some(below) => break below,
                        None => mu += 1e-6 * highest.abs().max(floor),
                    }
                };
                if below <= wanted + fixed {
                    break;
                }
                wanted = (below - fixed).min(n - fixed);
                next_check = next_check.max(fixed + 2 * wanted + BLOCK);
                last_check = None;
                if krylov.len < n {
                    krylov.push_random(&mut seed);
                }
            }
        }
    }
    let (values, vectors) = ritz_pairs(
        ks,
        &krylov,
        processed,
        &theta[..wanted.min(theta.len())],
        locked,
    )?;
    Ok(Run::Done(
        values.into_iter().take(count).collect(),
        vectors.subcols(0, count).to_owned(),
    ))
}

/// Columns to the next convergence check (each is a QL of the j×j
/// tridiagonal, O(j²)), after a check at `j` columns whose worst residual is
/// `worst` times its tolerance: where the last two checks show the residual
/// falling, as many as a geometric fall through them takes to the
/// tolerance, at most j/4; else j/8. At least 2.
fn check_step(j: usize, worst: f64, last: Option<(usize, f64)>) -> usize {
    let cap = (j / 4).max(2);
    match last {
        Some((j0, w0)) if worst > 1.0 && worst < w0 && j > j0 => {
            let per_column = (worst / w0).ln() / (j - j0) as f64;
            let need = (worst.ln() / -per_column).ceil();
            (need as usize).clamp(2, cap)
        }
        _ => (j / 8).max(2),
    }
}

/// The eigenpairs of the Ritz values `theta` (the largest of the last
/// convergence check, converged) of the Krylov block, after the locked
/// ones, ascending: each eigenvalue the Rayleigh quotient `xᵀ K x` of its
/// M-normalised vector.
///
/// No Rayleigh–Ritz of the pencil on these vectors (a projection of K, its
/// dense eigen and a rotation: 7 % of a 30-pair solve): the Ritz vectors are
/// K-orthogonal to their residual already (3e-14 measured), and a Rayleigh
/// quotient is, like the Rayleigh–Ritz, exact to the square of the vector's
/// error. `1/θ − σ` is not: θ is a value of the tridiagonal part of H only,
/// without the reorthogonalisation's terms, and at 320 elements the lowest
/// frequency of n = 10 came out 3.6e-11 from the dense solver's (its
/// Rayleigh quotient 2.2e-12).
fn ritz_pairs(
    ks: &Banded,
    krylov: &Krylov<'_>,
    processed: usize,
    theta: &[f64],
    locked: Option<faer::MatRef<'_, f64>>,
) -> Result<(Vec<f64>, Mat<f64>)> {
    let fixed = krylov.first;
    let ritz = krylov.ritz(processed, theta)?;
    let j = processed - fixed;
    let coords = Mat::from_fn(j, ritz.vectors.len(), |r, c| ritz.vectors[c][r]);
    let block = krylov.q.subcols(fixed, j) * &coords;
    let vectors = match locked {
        Some(x) => {
            let mut all = Mat::<f64>::zeros(x.nrows(), fixed + block.ncols());
            all.subcols_mut(0, fixed).copy_from(x);
            all.subcols_mut(fixed, block.ncols()).copy_from(&block);
            all
        }
        None => block,
    };
    let mut v = vec![0.0; vectors.nrows()];
    let values: Vec<f64> = (0..vectors.ncols())
        .map(|c| {
            for (vi, xi) in v.iter_mut().zip(vectors.col(c).iter()) {
                *vi = *xi;
            }
            ks.bilinear(&v, &v)
        })
        .collect();
    // Ascending already, as a rule (the locked lowest, then θ descending).
    if values.windows(2).all(|w| w[0] <= w[1]) {
        return Ok((values, vectors));
    }
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let sorted = Mat::from_fn(vectors.nrows(), order.len(), |r, c| vectors[(r, order[c])]);
    Ok((order.iter().map(|&i| values[i]).collect(), sorted))
}

/// The M-orthonormal Krylov basis and the columns of H computed so far.
struct Krylov<'a> {
    m: &'a Banded,
    n: usize,
    /// `q_1 … q_len` in the first columns (capacity grows by doubling), so
    /// that the reorthogonalisation is two matrix–vector products of faer.
    q: Mat<f64>,
    /// `M q_1 … M q_len`: the coefficients `q_iᵀ M w` are then `(M q_i)ᵀ w`,
    /// one product with M per column (that of the new q) instead of one per pass.
    mq: Mat<f64>,
    len: usize,
    /// Leading columns that are locked eigenvectors, not Krylov vectors.
    first: usize,
    /// `h[j − first][i] = q_iᵀ M T q_j` for every q_i that existed when column
    /// j was made.
    h: Vec<Vec<f64>>,
}

struct Ritz {
    /// Coordinates in Q of the Ritz vectors of the `count` largest θ, descending.
    vectors: Vec<Vec<f64>>,
}

/// The largest Ritz values and whether they have converged (no vectors).
struct RitzEstimate {
    /// The `count + 1` largest θ (fewer if the space is smaller), descending.
    theta: Vec<f64>,
    converged: bool,
    /// How many of the largest θ have converged to 1e-12 θ, in order (the
    /// pairs a capped run locks).
    prefix: usize,
    /// The largest residual of the `count` largest, over its tolerance
    /// (≤ 1 when converged).
    worst: f64,
}

/// Eigenvalues of the symmetric tridiagonal matrix with diagonal `d` and
/// off-diagonal `e` (`e[i]` couples i and i + 1; `e[n−1]` unused), in place
/// in `d` (unordered), and the matching components of `z`, a row of the
/// eigenvector matrix (start it as a row of the identity): the implicit QL
/// method with Wilkinson shifts (EISPACK tql2; Numerical Recipes §11.3,
/// `tqli`), its rotations applied to that one row only.
fn tridiagonal_ql(d: &mut [f64], e: &mut [f64], z: &mut [f64]) -> std::result::Result<(), ()> {
    let n = d.len();
    for l in 0..n {
        let mut iterations = 0;
        loop {
            let mut m = l;
            while m + 1 < n {
                let dd = d[m].abs() + d[m + 1].abs();
                if e[m].abs() <= f64::EPSILON * dd {
                    break;
                }
                m += 1;
            }
            if m == l {
                break;
            }
            iterations += 1;
            if iterations > 60 {
                return Err(());
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            // √(g² + 1) and √(f² + g²) without `hypot` (slow in libm): g is
            // below 1/ε by the deflation test, so nothing overflows.
            let mut r = (g * g + 1.0).sqrt();
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0, 1.0, 0.0);
            let mut deflated = false;
            for i in (l..m).rev() {
                let f = s * e[i];
                let b = c * e[i];
                r = (f * f + g * g).sqrt();
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    deflated = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                let zf = z[i + 1];
                z[i + 1] = s * z[i] + c * zf;
                z[i] = c * z[i] - s * zf;
            }
            if deflated {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    Ok(())
}

/// A vector made M-orthogonal to the basis: its coefficients `Qᵀ M w` (summed
/// over the passes), `M w` and `‖w‖_M`.
struct Orthogonalised {
    coeffs: Vec<f64>,
    mw: Vec<f64>,
    norm: f64,
}

impl<'a> Krylov<'a> {
    fn new(m: &'a Banded, n: usize, columns: usize) -> Self {
        Self {
            m,
            n,
            q: Mat::zeros(n, columns.min(n)),
            mq: Mat::zeros(n, columns.min(n)),
            len: 0,
            first: 0,
            h: Vec::new(),
        }
    }

    /// Puts the locked vectors (M-orthonormal) in front of the basis.
    fn lock(&mut self, x: faer::MatRef<'_, f64>) {
        assert_eq!(self.len, 0, "lock before the first Krylov vector");
        let mut w = vec![0.0; self.n];
        for c in 0..x.ncols() {
            for (wi, v) in w.iter_mut().zip(x.col(c).iter()) {
                *wi = *v;
            }
            let mw = self.m.times(&w);
            self.push_normalised(&w, &mw, 1.0);
        }
        self.first = x.ncols();
    }

    /// `M q_j`.
    fn m_column(&self, j: usize) -> Vec<f64> {
        self.mq.col(j).iter().copied().collect()
    }

    /// `w ← w − Q Qᵀ M w` after the local step against the newest two q,
    /// repeated once if the pass cancelled more than half of w ("twice is
    /// enough", Parlett & Kahan). The coefficients are `(M Q)ᵀ w`, and `M w`
    /// is computed from the final w, never updated (once w has shrunk by
    /// cancellation an updated `M w` would carry the round-off of the
    /// original). The norm before a pass is Pythagoras' `‖w‖² + ‖d‖²` (Q is
    /// M-orthonormal to working precision), so a pass needs no product with M.
    fn orthogonalise(&self, w: &mut [f64]) -> Orthogonalised {
        let mut coeffs = vec![0.0; self.len];
        // The three-term recurrence first: the newest two directions carry
        // nearly all of T q_j's projection, so that the full pass after them
        // rarely cancels enough to need a second one.
        for j in self.len.saturating_sub(2)..self.len {
            let (q, mq) = (self.q.col(j), self.mq.col(j));
            let d: f64 = mq.iter().zip(w.iter()).map(|(a, b)| a * b).sum();
            for (wi, qi) in w.iter_mut().zip(q.iter()) {
                *wi -= d * qi;
            }
            coeffs[j] += d;
        }
        let mut mw = vec![0.0; self.n];
        let mut norm = 0.0;
        let (basis, mbasis) = (self.q.subcols(0, self.len), self.mq.subcols(0, self.len));
        for pass in 0..2 {
            let mut removed = 0.0;
            if self.len > 0 {
                let d = mbasis.transpose() * ColRef::from_slice(w);
                {
                    let mut wc = ColMut::from_slice_mut(w);
                    wc -= basis * &d;
                }
                for (c, di) in coeffs.iter_mut().zip(d.iter()) {
                    *c += di;
                    removed += di * di;
                }
            }
            self.m.mul_vec(w, &mut mw);
            norm = dot(w, &mw).max(0.0).sqrt();
            if pass == 1 || norm * norm > 0.25 * (norm * norm + removed) {
                break;
            }
        }
        Orthogonalised { coeffs, mw, norm }
    }

    fn push_normalised(&mut self, w: &[f64], mw: &[f64], norm: f64) {
        if self.len == self.q.ncols() {
            let cap = (2 * self.len).min(self.n).max(self.len + 1);
            for mat in [&mut self.q, &mut self.mq] {
                let old = std::mem::replace(mat, Mat::zeros(self.n, cap));
                mat.subcols_mut(0, self.len)
                    .copy_from(old.subcols(0, self.len));
            }
        }
        let inv = 1.0 / norm;
        for (i, (v, mv)) in w.iter().zip(mw).enumerate() {
            self.q[(i, self.len)] = v * inv;
            self.mq[(i, self.len)] = mv * inv;
        }
        self.len += 1;
    }

    /// `v` made M-orthogonal to the basis, unless it lies in it (false).
    fn push_start(&mut self, v: &[f64]) -> bool {
        let mut w = v.to_vec();
        let start = self.m.bilinear(&w, &w).max(0.0).sqrt();
        let o = self.orthogonalise(&mut w);
        let fresh = o.norm > 1e-8 * start;
        if fresh {
            self.push_normalised(&w, &o.mw, o.norm);
        }
        fresh
    }

    /// A pseudo-random direction (fixed seed: runs are reproducible), made
    /// M-orthogonal to the basis.
    fn push_random(&mut self, seed: &mut u64) {
        for _ in 0..8 {
            let mut w: Vec<f64> = (0..self.n)
                .map(|_| {
                    *seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                })
                .collect();
            let start = self.m.bilinear(&w, &w).max(0.0).sqrt();
            let o = self.orthogonalise(&mut w);
            if o.norm > 1e-8 * start {
                self.push_normalised(&w, &o.mw, o.norm);
                return;
            }
        }
    }

    /// The convergence test, cheaply: the `count` largest θ of the tridiagonal
    /// part of H (the rest is reorthogonalisation round-off) and their Krylov
    /// residuals `β_j |s_j|` from the last components of its eigenvectors
    /// (implicit QL tracking only that row: O(j²), not a dense eigen of H),
    /// converged when each residual is ≤ 1e-10 θ.
    fn ritz_estimate(&self, j: usize, count: usize) -> Result<RitzEstimate> {
        super::simd_state::settle();
        let f = self.first;
        let at = |c: usize, r: usize| self.h[c - f].get(r).copied().unwrap_or(0.0);
        let size = j - f;
        let (mut d, mut e) = self.tridiagonal(j);
        let mut last = vec![0.0; size];
        last[size - 1] = 1.0;
        tridiagonal_ql(&mut d, &mut e, &mut last)
            .map_err(|_| Error::Eigen("Lanczos Ritz values: QL did not converge".into()))?;
        let beta = at(j - 1, j);
        let mut order: Vec<usize> = (0..size).collect();
        order.sort_by(|&a, &b| d[b].total_cmp(&d[a]));
        let ok = |i: usize| (beta * last[i]).abs() <= 1e-10 * d[i].abs();
        let theta: Vec<f64> = order.iter().take(count + 1).map(|&i| d[i]).collect();
        let converged = theta.len() >= count && order.iter().take(count).all(|&i| ok(i));
        // Locked vectors are not improved later: they must be better than the
        // convergence test, 1e-12 θ (the vectors of a cluster are good to
        // their residual over the gap).
        let lockable = |i: usize| (beta * last[i]).abs() <= 1e-12 * d[i].abs();
        let prefix = order
            .iter()
            .take(count.min(size.saturating_sub(1)))
            .take_while(|&&i| lockable(i))
            .count();
        let worst = order
            .iter()
            .take(count)
            .map(|&i| (beta * last[i]).abs() / (1e-10 * d[i].abs()))
            .fold(0.0, f64::max);
        Ok(RitzEstimate {
            theta,
            converged,
            prefix,
            worst,
        })
    }

    /// Rayleigh–Ritz on the first `j` basis vectors: the coordinates of the
    /// Ritz vectors of the Ritz values `theta`, eigenvectors of the
    /// tridiagonal part of H (the rest is reorthogonalisation round-off, an
    /// ε-rotation of the vectors), by inverse iteration: O(j) a vector, where
    /// a dense eigen of H was O(j³) (0.26 ms of a 1.7 ms 20-mode solve).
    fn ritz(&self, j: usize, theta: &[f64]) -> Result<Ritz> {
        let (d, e) = self.tridiagonal(j);
        let vectors = tridiagonal_vectors(&d, &e, theta)
            .ok_or_else(|| Error::Eigen("Lanczos Ritz vectors: inverse iteration failed".into()))?;
        Ok(Ritz { vectors })
    }

    /// The tridiagonal part of H over the first `j` columns (diagonal, and
    /// the symmetrised off-diagonal, `e[i]` coupling i and i + 1, the last
    /// unused); the rest of H is reorthogonalisation round-off.
    fn tridiagonal(&self, j: usize) -> (Vec<f64>, Vec<f64>) {
        let f = self.first;
        let at = |c: usize, r: usize| self.h[c - f].get(r).copied().unwrap_or(0.0);
        let d = (f..j).map(|c| at(c, c)).collect();
        let e = (f..j)
            .map(|c| {
                if c + 1 < j {
                    0.5 * (at(c, c + 1) + at(c + 1, c))
                } else {
                    0.0
                }
            })
            .collect();
        (d, e)
    }
}

/// Orthonormal eigenvectors of the symmetric tridiagonal matrix (diagonal
/// `d`, off-diagonal `e`) for its eigenvalues `theta`, by inverse iteration
/// (EISPACK `tinvit`; Wilkinson & Reinsch II/18): three solves with `T − θI`
/// (Gaussian elimination with partial pivoting, a zero pivot replaced by
/// ε‖T‖), each vector made orthogonal, twice, to the previous ones whose θ
/// lies within 1e-3 ‖T‖ (`tinvit`'s groups), so that equal or close
/// eigenvalues (rigid modes, clusters) get independent vectors, and after
/// the last solve to all the previous ones (apart, they are orthogonal to
/// ε‖T‖/gap only). `None` if a vector vanishes.
fn tridiagonal_vectors(d: &[f64], e: &[f64], theta: &[f64]) -> Option<Vec<Vec<f64>>> {
    let n = d.len();
    let norm_t = (0..n)
        .map(|i| d[i].abs() + e[i].abs() + if i > 0 { e[i - 1].abs() } else { 0.0 })
        .fold(0.0, f64::max);
    let tiny = f64::EPSILON * norm_t.max(f64::MIN_POSITIVE);
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(theta.len());
    let group = 1e-3 * norm_t;
    // Elimination of T − θI: row i keeps (u0, u1, u2) on columns i, i+1, i+2.
    let mut u = vec![[0.0f64; 3]; n];
    let mut mult = vec![0.0f64; n];
    let mut swap = vec![false; n];
    for (k, &t) in theta.iter().enumerate() {
        let mut row = [d[0] - t, if n > 1 { e[0] } else { 0.0 }, 0.0];
        for i in 0..n {
            if i + 1 == n {
                u[i] = row;
                break;
            }
            let below = [e[i], d[i + 1] - t, if i + 2 < n { e[i + 1] } else { 0.0 }];
            if below[0].abs() > row[0].abs() {
                // Pivot: row i + 1 goes on top.
                let m = row[0] / below[0];
                u[i] = below;
                mult[i] = m;
                swap[i] = true;
                row = [row[1] - m * below[1], row[2] - m * below[2], 0.0];
            } else {
                let m = if row[0] == 0.0 {
                    0.0
                } else {
                    below[0] / row[0]
                };
                u[i] = row;
                mult[i] = m;
                swap[i] = false;
                row = [below[1] - m * row[1], below[2] - m * row[2], 0.0];
            }
        }
        for r in u.iter_mut() {
            if r[0].abs() < tiny {
                r[0] = tiny;
            }
        }
        let mut x: Vec<f64> = (0..n)
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        for iteration in 0..3 {
            // Forward: the row operations of the elimination.
            for i in 0..n.saturating_sub(1) {
                if swap[i] {
                    x.swap(i, i + 1);
                }
                x[i + 1] -= mult[i] * x[i];
            }
            // Back substitution with U (three diagonals).
            for i in (0..n).rev() {
                let mut s = x[i];
                if i + 1 < n {
                    s -= u[i][1] * x[i + 1];
                }
                if i + 2 < n {
                    s -= u[i][2] * x[i + 2];
                }
                x[i] = s / u[i][0];
            }
            // Against the close ones at every step, against all at the end:
            // the modes must be M-orthonormal to ε.
            let against = |c: &usize| iteration == 2 || (theta[*c] - t).abs() <= group;
            for _ in 0..2 {
                for v in (0..k).filter(against).map(|c| &out[c]) {
                    let c = dot(v, &x);
                    for (xi, vi) in x.iter_mut().zip(v) {
                        *xi -= c * vi;
                    }
                }
            }
            let norm = dot(&x, &x).sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                return None;
            }
            x.iter_mut().for_each(|xi| *xi /= norm);
        }
        out.push(x);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1-D chain of 4-dof nodes coupled to neighbours (the shell's band
    /// structure): K from random SPD element blocks, M diagonally dominant.
    fn chain(nodes: usize, seed: u64, rigid: bool) -> (Banded, Banded) {
        let mut s = seed;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let n = 4 * nodes;
        let (mut k, mut m) = (Banded::zeros(n, 7), Banded::zeros(n, 7));
        for e in 0..nodes - 1 {
            let b: Vec<f64> = (0..64).map(|_| rnd()).collect();
            let c: Vec<f64> = (0..64).map(|_| rnd()).collect();
            for i in 0..8 {
                for j in 0..8 {
                    // K_e = Bᵀ B (rank 6 when rigid: two null vectors per element
                    // block are removed by the chain's coupling except globally).
                    let kij: f64 = (0..if rigid { 6 } else { 8 })
                        .map(|r| b[r * 8 + i] * b[r * 8 + j])
                        .sum();
                    let mij: f64 = (0..8).map(|r| c[r * 8 + i] * c[r * 8 + j]).sum::<f64>()
                        + if i == j { 8.0 } else { 0.0 };
                    k.add(4 * e + i, 4 * e + j, kij);
                    m.add(4 * e + i, 4 * e + j, mij);
                }
            }
        }
        (k, m)
    }

    #[test]
    fn tridiagonal_ql_gives_eigenvalues_and_last_components() {
        // Against faer's dense symmetric eigen of the same tridiagonal matrix:
        // eigenvalues to 1e-13 of the largest, |last components| to 1e-12.
        let n = 25;
        let d0: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 2.0).collect();
        let e0: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * (i as f64).cos()).collect();
        let t = Mat::from_fn(n, n, |r, c| {
            if r == c {
                d0[r]
            } else if r + 1 == c {
                e0[r]
            } else if c + 1 == r {
                e0[c]
            } else {
                0.0
            }
        });
        let evd = t.self_adjoint_eigen(faer::Side::Lower).unwrap();
        let (mut d, mut e, mut z) = (d0.clone(), e0.clone(), vec![0.0; n]);
        e[n - 1] = 0.0;
        z[n - 1] = 1.0;
        tridiagonal_ql(&mut d, &mut e, &mut z).unwrap();
        let mut pairs: Vec<(f64, f64)> = d.iter().copied().zip(z.iter().map(|v| v.abs())).collect();
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (k, (value, last)) in pairs.iter().enumerate() {
            let exact = evd.S().column_vector()[k];
            assert!(
                (value - exact).abs() < 1e-13 * 3.0,
                "λ_{k}: {value} vs {exact}"
            );
            let exact_last = evd.U()[(n - 1, k)].abs();
            assert!(
                (last - exact_last).abs() < 1e-12,
                "z_{k}: {last} vs {exact_last}"
            );
        }
    }

    #[test]
    fn lowest_pairs_match_the_dense_solver() {
        // 200 dofs, 12 pairs: eigenvalues within 1e-10 relative of the dense
        // shift-and-invert solver, M-orthonormal to 1e-10, residuals below 1e-10.
        let (k, m) = chain(50, 11, false);
        let dense =
            symmetric_generalized_eigen(k.to_dense().as_ref(), m.to_dense().as_ref()).unwrap();
        let banded = lowest_eigenpairs(&k, &m, 12).unwrap();
        for (i, (a, b)) in banded.values.iter().zip(&dense.values).enumerate() {
            assert!((a - b).abs() <= 1e-10 * b.abs(), "λ_{i}: {a} vs {b}");
        }
        let (kd, md) = (k.to_dense(), m.to_dense());
        let x = &banded.vectors;
        let g = x.transpose() * &md * x;
        assert!((g - Mat::<f64>::identity(12, 12)).norm_max() < 1e-10);
        for (j, &lam) in banded.values.iter().enumerate() {
            let r = &kd * x.col(j) - (&md * x.col(j)) * lam;
            let res = r.norm_l2() / (kd.norm_l2() * x.col(j).norm_l2());
            // The Ritz residual tolerance is 1e-10 θ (the values, Ritz
            // values of a symmetric operator, are exact to its square).
            assert!(res < 1e-10, "mode {j}: residual {res:e}");
        }
    }
}
