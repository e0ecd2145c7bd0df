//! Banded matrices of the assembled shell and their Cholesky factor.
//!
//! A node couples only to its neighbours: with the nodal dofs `(u, w, w,x, v)`
//! numbered node after node, every element matrix lands in a band of half
//! width 7 (`|i − j| ≤ 7`), and removing fixed dofs keeps it there. Storage is
//! the band only, diagonal by diagonal: `a_ij` at `data[(j − i + b) N + i]`, so
//! that a product is 2b + 1 contiguous multiply–adds over the rows (they
//! vectorise; a row-by-row dot of 15 terms is bound by the add latency).
//!
//! ```text
//! A = L Lᵀ,  l_jj = √(a_jj − Σ_k l_jk²),  l_ij = (a_ij − Σ_k l_ik l_jk) / l_jj,   k ∈ [max(i,j) − b, j)
//! ```
//!
//! costs `N b²` instead of `N³/3`, and a solve `4 N b` instead of `2 N²`.

use faer::Mat;

/// A square matrix of half bandwidth `b`: `a_ij = 0` for `|i − j| > b`.
/// Not necessarily symmetric (the piston-theory `∫∫ N_wᵀ N_w,x dA` is not).
#[derive(Debug, Clone, PartialEq)]
pub struct Banded {
    n: usize,
    b: usize,
    data: Vec<f64>,
}

static ZERO: f64 = 0.0;

impl Banded {
    pub fn zeros(n: usize, b: usize) -> Self {
        Self {
            n,
            b,
            data: vec![0.0; n * (2 * b + 1)],
        }
    }

    pub fn dim(&self) -> usize {
        self.n
    }

    pub fn bandwidth(&self) -> usize {
        self.b
    }

    #[inline]
    fn slot(&self, i: usize, j: usize) -> Option<usize> {
        (i < self.n && j < self.n && i.abs_diff(j) <= self.b).then(|| (j + self.b - i) * self.n + i)
    }

    /// `a_ij` for `i − b ≤ j ≤ i` (in range: no test beyond the slice's).
    #[inline]
    fn lower(&self, i: usize, j: usize) -> f64 {
        self.data[(j + self.b - i) * self.n + i]
    }

    /// Diagonal `k − b` (`a_{i, i+k−b}` at index i; entries outside the matrix are zero).
    #[inline]
    fn diagonal(&self, k: usize) -> &[f64] {
        &self.data[k * self.n..(k + 1) * self.n]
    }

    /// `a_ij` (zero outside the band).
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.slot(i, j).map_or(0.0, |s| self.data[s])
    }

    /// `a_ij += v`. Panics outside the band: an assembly error, not a value.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let s = self.slot(i, j).unwrap_or_else(|| {
            panic!(
                "({i}, {j}) outside the band {} of a {}-matrix",
                self.b, self.n
            )
        });
        self.data[s] += v;
    }

    /// `Σ_e` of the element matrices `blocks[e]` at rows and columns
    /// `stride·e …` (they must fit: `N − 1 ≤ b`), added diagonal by diagonal
    /// in the storage order, each entry's terms in element order.
    pub fn assemble<const N: usize>(
        n: usize,
        b: usize,
        stride: usize,
        blocks: &[&[[f64; N]; N]],
    ) -> Banded {
        assert!(
            N <= b + 1 && stride * blocks.len().saturating_sub(1) + N <= n,
            "{} {N}-blocks at stride {stride} outside the band {b} of a {n}-matrix",
            blocks.len()
        );
        let mut out = Banded::zeros(n, b);
        let uniform = blocks.iter().all(|x| std::ptr::eq(*x, blocks[0]));
        for k in b + 1 - N..b + N {
            let row = &mut out.data[k * n..(k + 1) * n];
            // Block entries (i, i + k − b) for the rows i where the column exists.
            let (lo, hi) = (b.saturating_sub(k), (N + b - k).min(N));
            let entry = |block: &[[f64; N]; N], i: usize| {
                if (lo..hi).contains(&i) {
                    block[i][i + k - b]
                } else {
                    0.0
                }
            };
            if uniform && blocks.len() > 2 && N == 2 * stride {
                // Equal elements, each sharing its last `stride` rows with the
                // next one's first: interior rows repeat with period `stride`,
                // the same two terms in the same order.
                for i in 0..stride {
                    let v = 0.0 + entry(blocks[0], i + stride) + entry(blocks[0], i);
                    for r in (stride + i..stride * blocks.len()).step_by(stride) {
                        row[r] = v;
                    }
                }
                for i in 0..stride {
                    row[i] += entry(blocks[0], i);
                    row[stride * blocks.len() + i] += entry(blocks[0], stride + i);
                }
            } else {
                for (e, block) in blocks.iter().enumerate() {
                    let at = &mut row[stride * e..stride * e + N];
                    for i in lo..hi {
                        at[i] += block[i][i + k - b];
                    }
                }
            }
        }
        out
    }

    /// `y = A x`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        super::simd_state::settle();
        let (n, b) = (self.n, self.b);
        assert!(x.len() == n && y.len() == n);
        y.fill(0.0);
        for k in 0..2 * b + 1 {
            // a_{i, i+k−b} x_{i+k−b} for the rows i where the column exists.
            let (lo, hi) = (b.saturating_sub(k), (n + b).saturating_sub(k).min(n));
            if lo >= hi {
                continue;
            }
            let d = &self.diagonal(k)[lo..hi];
            let xs = &x[lo + k - b..hi + k - b];
            for ((yi, a), v) in y[lo..hi].iter_mut().zip(d).zip(xs) {
                *yi += a * v;
            }
        }
    }

    /// `A x`, allocated.
    pub fn times(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.n];
        self.mul_vec(x, &mut y);
        y
    }

    /// `xᵀ A y`.
    pub fn bilinear(&self, x: &[f64], y: &[f64]) -> f64 {
        let ay = self.times(y);
        x.iter().zip(&ay).map(|(a, b)| a * b).sum()
    }

    /// `Σ_k c_k A_k` of matrices of one shape.
    pub fn combination(terms: &[(f64, &Banded)]) -> Banded {
        let first = terms[0].1;
        let mut out = Banded::zeros(first.n, first.b);
        for (c, a) in terms {
            assert!(
                a.n == first.n && a.b == first.b,
                "combination of banded matrices of different shapes"
            );
            for (o, v) in out.data.iter_mut().zip(&a.data) {
                *o += c * v;
            }
        }
        out
    }

    /// The rows and columns `keep` (ascending): the band of a restriction is no
    /// wider than the original's.
    pub fn restrict(&self, keep: &[usize]) -> Banded {
        let (len, b) = (keep.len(), self.b);
        let mut out = Banded::zeros(len, b);
        // Diagonal by diagonal (the storage order): out_{i, i+k−b} is
        // a_{gi, gj}, on the source's diagonal gj − gi + b, which is k itself
        // wherever no dof between i and j was dropped.
        for k in 0..2 * b + 1 {
            let (lo, hi) = (b.saturating_sub(k), (len + b).saturating_sub(k).min(len));
            let row = &mut out.data[k * len..(k + 1) * len];
            for i in lo..hi {
                let (gi, gj) = (keep[i], keep[i + k - b]);
                if gi.abs_diff(gj) <= b {
                    row[i] = self.data[(gj + b - gi) * self.n + gi];
                }
            }
        }
        out
    }

    /// `D A D`, D = diag(d).
    pub fn scaled(&self, d: &[f64]) -> Banded {
        let mut out = self.clone();
        let (n, b) = (self.n, self.b);
        for k in 0..2 * b + 1 {
            let (lo, hi) = (b.saturating_sub(k), (n + b).saturating_sub(k).min(n));
            for i in lo..hi {
                out.data[k * n + i] *= d[i] * d[i + k - b];
            }
        }
        out
    }

    /// `A ← (A + Aᵀ)/2`.
    pub fn symmetrize(&mut self) {
        let (n, b) = (self.n, self.b);
        for d in 1..=b.min(n.saturating_sub(1)) {
            // a_{i, i+d} on diagonal b + d, a_{i+d, i} on diagonal b − d (at row i + d).
            let (up, low) = ((b + d) * n, (b - d) * n + d);
            for i in 0..n - d {
                let v = 0.5 * (self.data[up + i] + self.data[low + i]);
                self.data[up + i] = v;
                self.data[low + i] = v;
            }
        }
    }

    /// Largest `|a_ij − a_ji|` relative to the largest entry.
    pub fn asymmetry(&self) -> f64 {
        let max = self.data.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut worst = 0.0f64;
        for i in 0..self.n {
            for j in i + 1..(i + self.b + 1).min(self.n) {
                worst = worst.max((self.get(i, j) - self.get(j, i)).abs());
            }
        }
        if max > 0.0 { worst / max } else { 0.0 }
    }

    /// `Φᵀ A Φ` (a Galerkin projection on the columns of Φ).
    pub fn project(&self, phi: faer::MatRef<'_, f64>) -> Mat<f64> {
        let mut x = vec![0.0; self.n];
        let mut ax = vec![0.0; self.n];
        let mut a_phi = Mat::<f64>::zeros(self.n, phi.ncols());
        for c in 0..phi.ncols() {
            for (xi, v) in x.iter_mut().zip(phi.col(c).iter()) {
                *xi = *v;
            }
            self.mul_vec(&x, &mut ax);
            for (o, v) in a_phi.col_mut(c).iter_mut().zip(&ax) {
                *o = *v;
            }
        }
        phi.transpose() * &a_phi
    }

    pub fn to_dense(&self) -> Mat<f64> {
        Mat::from_fn(self.n, self.n, |i, j| self.get(i, j))
    }
}

impl std::ops::Index<(usize, usize)> for Banded {
    type Output = f64;
    /// `a_ij`; a reference to zero outside the band.
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        match self.slot(i, j) {
            Some(s) => &self.data[s],
            None => {
                assert!(
                    i < self.n && j < self.n,
                    "({i}, {j}) outside a {}-matrix",
                    self.n
                );
                &ZERO
            }
        }
    }
}

/// Number of negative eigenvalues of a symmetric banded matrix (its
/// inertia, Sylvester): the negative pivots of `A = L D Lᵀ` without pivoting,
/// as FE eigen solvers' Sturm sequence checks count them. `None` if a pivot
/// vanishes (A is singular to round-off: shift it a little and ask again).
///
/// ```text
/// d_j = a_jj − Σ_k l_jk² d_k,   l_ij = (a_ij − Σ_k l_ik l_jk d_k) / d_j,   k ∈ [max(i,j) − b, j)
/// ```
pub fn negative_eigenvalues(a: &Banded) -> Option<usize> {
    BandLdlt::factor(a).map(|f| f.negative)
}

/// `A = L D Lᵀ` of a symmetric banded matrix without pivoting (L unit lower
/// triangular, same band): the factor of an indefinite shifted pencil
/// `K − σM` for shift-and-invert inside the spectrum, and its inertia.
#[derive(Debug, Clone)]
pub struct BandLdlt {
    n: usize,
    b: usize,
    /// `l_ij`, `i − b ≤ j < i`, at `l[i (b+1) + (j + b − i)]` (unit diagonal stored).
    l: Vec<f64>,
    /// `l_ij` for `j ≤ i ≤ j + b` at `lt[j (b+1) + (i − j)]` (Lᵀ by rows).
    lt: Vec<f64>,
    /// `1 / d_j`.
    inv_d: Vec<f64>,
    /// Number of negative pivots: the eigenvalues of A below zero.
    pub negative: usize,
}

impl BandLdlt {
    /// Factors A; `None` if a pivot is below `1e-14 max |a_jj|` (A singular
    /// to round-off, or the shift too close to an eigenvalue of a leading
    /// block: shift it a little and factor again).
    pub fn factor(a: &Banded) -> Option<Self> {
        super::simd_state::settle();
        let (n, b) = (a.n, a.b);
        let w = b + 1;
        // Row i of L, and of L D (`l_ik d_k`), at `[i w + (k + b − i)]`.
        let mut l = vec![0.0; n * w];
        let mut ld = vec![0.0; n * w];
        let mut negative = 0;
        let scale = (0..n).map(|i| a.lower(i, i).abs()).fold(0.0, f64::max);
        for i in 0..n {
            let lo = i.saturating_sub(b);
            for j in lo..=i {
                // Σ_{k ∈ [lo, j)} l_ik l_jk d_k: two contiguous row pieces.
                let li = &l[i * w + (lo + b - i)..i * w + (j + b - i)];
                let ldj = &ld[j * w + (lo + b - j)..j * w + b];
                let s = a.lower(i, j) - dot(li, ldj);
                if i == j {
                    if !(s.is_finite() && s.abs() > 1e-14 * scale) {
                        return None;
                    }
                    negative += usize::from(s < 0.0);
                    l[i * w + b] = 1.0;
                    ld[i * w + b] = s;
                } else {
                    l[i * w + (j + b - i)] = s / ld[j * w + b];
                    ld[i * w + (j + b - i)] = s;
                }
            }
        }
        let inv_d = (0..n).map(|i| 1.0 / ld[i * w + b]).collect();
        let mut lt = vec![0.0; n * w];
        for i in 0..n {
            for j in i.saturating_sub(b)..=i {
                lt[j * w + (i - j)] = l[i * w + (j + b - i)];
            }
        }
        Some(Self {
            n,
            b,
            l,
            lt,
            inv_d,
            negative,
        })
    }

    /// `x ← A⁻¹ x`: `L y = x`, `z = D⁻¹ y`, `Lᵀ x = z` (the row order of
    /// [`BandCholesky::solve_in_place`]).
    pub fn solve_in_place(&self, x: &mut [f64]) {
        assert_eq!(x.len(), self.n);
        super::simd_state::settle();
        forward_sweep(&self.l, self.b, x, None);
        for (xi, d) in x.iter_mut().zip(&self.inv_d) {
            *xi *= d;
        }
        back_sweep(&self.lt, self.b, x, None);
    }
}

/// Cholesky factor `A = L Lᵀ` of a symmetric positive definite banded matrix
/// (only its lower band is read).
#[derive(Debug, Clone)]
pub struct BandCholesky {
    n: usize,
    b: usize,
    /// `l_ij` for `i − b ≤ j ≤ i` at `l[i (b+1) + (j + b − i)]`.
    l: Vec<f64>,
    /// `l_ij` for `j ≤ i ≤ j + b` at `lt[j (b+1) + (i − j)]` (Lᵀ by rows).
    lt: Vec<f64>,
    /// `1 / l_jj`.
    inv_diag: Vec<f64>,
}

impl BandCholesky {
    /// Factors A; `Err(j)` names the first pivot that is not positive (A is not
    /// positive definite), without a NaN anywhere.
    pub fn factor(a: &Banded) -> std::result::Result<Self, usize> {
        super::simd_state::settle();
        let (n, b) = (a.n, a.b);
        let w = b + 1;
        let mut l = vec![0.0; n * w];
        for i in 0..n {
            let lo = i.saturating_sub(b);
            for j in lo..=i {
                // l_ij = (a_ij − Σ_{k ∈ [lo, j)} l_ik l_jk) / l_jj: two
                // contiguous row pieces (j − b ≤ lo, as j ≤ i).
                let li = &l[i * w + (lo + b - i)..i * w + (j + b - i)];
                let lj = &l[j * w + (lo + b - j)..j * w + b];
                let s = a.lower(i, j) - dot(li, lj);
                if i == j {
                    if !(s > 0.0 && s.is_finite()) {
                        return Err(i);
                    }
                    l[i * w + b] = s.sqrt();
                } else {
                    l[i * w + (j + b - i)] = s / l[j * w + b];
                }
            }
        }
        let inv_diag = (0..n).map(|i| 1.0 / l[i * w + b]).collect();
        let mut lt = vec![0.0; n * w];
        for i in 0..n {
            for j in i.saturating_sub(b)..=i {
                lt[j * w + (i - j)] = l[i * w + (j + b - i)];
            }
        }
        Ok(Self {
            n,
            b,
            l,
            lt,
            inv_diag,
        })
    }

    pub fn dim(&self) -> usize {
        self.n
    }

    /// `x ← A⁻¹ x`: forward `L y = x`, back `Lᵀ x = y`.
    ///
    /// Both sweeps are a chain of dependent rows, so their cost is latency.
    /// Each row sums the terms of its older unknowns first (off the chain)
    /// and the newest one last, then multiplies by `1/l_jj`: the chain is one
    /// multiply, one subtraction and one multiply a row. The back sweep reads
    /// Lᵀ by rows (a copy), so that it, too, is dot products and not updates.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        assert_eq!(x.len(), self.n);
        super::simd_state::settle();
        forward_sweep(&self.l, self.b, x, Some(&self.inv_diag));
        back_sweep(&self.lt, self.b, x, Some(&self.inv_diag));
    }
}

/// `x ← L⁻¹ x` for the band rows `l` (`l_ij` at `[i (b+1) + (j + b − i)]`),
/// times `scale_i` per row if given (`1/l_ii`; a unit diagonal if not): the
/// newest unknown's term last, so that the chain from row to row is one
/// multiply and one subtraction (and the scale).
fn forward_sweep(l: &[f64], b: usize, x: &mut [f64], scale: Option<&[f64]>) {
    for (i, row) in l.chunks_exact(b + 1).enumerate() {
        let mut s = x[i];
        if i > 0 {
            let lo = i.saturating_sub(b);
            s -= dot(&row[lo + b - i..b - 1], &x[lo..i - 1]);
            s -= row[b - 1] * x[i - 1];
        }
        x[i] = scale.map_or(s, |d| s * d[i]);
    }
}

/// `x ← L⁻ᵀ x` from the rows of Lᵀ `lt` (`l_ij` at `[j (b+1) + (i − j)]`),
/// as [`forward_sweep`] from the last row up.
fn back_sweep(lt: &[f64], b: usize, x: &mut [f64], scale: Option<&[f64]>) {
    let n = x.len();
    for (i, row) in lt.chunks_exact(b + 1).enumerate().rev() {
        let hi = (i + b).min(n - 1);
        let mut s = x[i];
        if hi > i {
            s -= dot(&row[2..=hi - i], &x[i + 2..=hi]);
            s -= row[1] * x[i + 1];
        }
        x[i] = scale.map_or(s, |d| s * d[i]);
    }
}

/// `aᵀ b` in four interleaved partial sums (a short latency chain for the
/// band's seven terms, and it vectorises for long vectors; the order is
/// fixed, so results are reproducible).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    for (k, (x, y)) in ra.iter().zip(rb).enumerate() {
        acc[k] += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_spd(n: usize, b: usize, seed: u64) -> Banded {
        let mut s = seed;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut a = Banded::zeros(n, b);
        for i in 0..n {
            for j in i.saturating_sub(b)..i {
                let v = rnd();
                a.add(i, j, v);
                a.add(j, i, v);
            }
            a.add(i, i, 2.0 * b as f64 + 1.0);
        }
        a
    }

    #[test]
    fn cholesky_solves_to_round_off() {
        // Diagonally dominant SPD band: ‖A x − f‖ / ‖f‖ below 1e-14.
        let a = random_spd(50, 7, 3);
        let f: Vec<f64> = (0..50).map(|i| (i as f64).sin()).collect();
        let mut x = f.clone();
        BandCholesky::factor(&a).unwrap().solve_in_place(&mut x);
        let r = a.times(&x);
        let err = r
            .iter()
            .zip(&f)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let norm = f.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(err < 1e-14 * norm, "residual {err:e}");
        // Same product as the dense matrix.
        let dense = a.to_dense();
        for i in 0..50 {
            let d: f64 = (0..50).map(|j| dense[(i, j)] * x[j]).sum();
            assert!((d - r[i]).abs() < 1e-13);
        }
    }

    #[test]
    fn indefinite_matrix_names_its_pivot() {
        let mut a = random_spd(20, 3, 5);
        a.add(11, 11, -100.0);
        assert_eq!(BandCholesky::factor(&a).unwrap_err(), 11);
    }

    #[test]
    fn inertia_counts_the_eigenvalues_below_a_shift() {
        // Sylvester's law against the dense eigenvalues of A − μI.
        let a = random_spd(40, 5, 13);
        let ev = a
            .to_dense()
            .self_adjoint_eigenvalues(faer::Side::Lower)
            .unwrap();
        for mu in [
            ev[0] - 1.0,
            0.5 * (ev[3] + ev[4]),
            0.5 * (ev[20] + ev[21]),
            ev[39] + 1.0,
        ] {
            let mut shifted = a.clone();
            for i in 0..40 {
                shifted.add(i, i, -mu);
            }
            let below = ev.iter().filter(|v| **v < mu).count();
            assert_eq!(negative_eigenvalues(&shifted), Some(below), "μ = {mu}");
        }
    }

    #[test]
    fn ldlt_solves_an_indefinite_band_to_round_off() {
        // A − μI with μ inside the spectrum: ‖A x − f‖ / ‖f‖ below 1e-12, and
        // the pivots' signs give the eigenvalues below μ (Sylvester).
        let a = random_spd(60, 7, 21);
        let ev = a
            .to_dense()
            .self_adjoint_eigenvalues(faer::Side::Lower)
            .unwrap();
        let mu = 0.5 * (ev[17] + ev[18]);
        let mut shifted = a.clone();
        for i in 0..60 {
            shifted.add(i, i, -mu);
        }
        let f = BandLdlt::factor(&shifted).unwrap();
        assert_eq!(f.negative, 18);
        let rhs: Vec<f64> = (0..60).map(|i| (0.3 * i as f64).cos()).collect();
        let mut x = rhs.clone();
        f.solve_in_place(&mut x);
        let r = shifted.times(&x);
        let err: f64 = r
            .iter()
            .zip(&rhs)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let norm: f64 = rhs.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(err < 1e-12 * norm, "residual {err:e}");
    }

    /// The diagonal-wise assembly, with and without the periodic fill of
    /// equal elements, against element matrices added entry by entry in
    /// element order: the same bits (each entry sums at most two terms).
    #[test]
    fn assembly_adds_every_element_matrix() {
        let mut rng = crate::samples::Rng(5);
        let mut next = || rng.uniform(-0.5, 0.5);
        let blocks: Vec<[[f64; 8]; 8]> = (0..3)
            .map(|_| std::array::from_fn(|_| std::array::from_fn(|_| next())))
            .collect();
        for kinds in [vec![0; 9], vec![0, 1, 2, 1, 0, 0, 2], vec![1], vec![2, 2]] {
            let picked: Vec<&[[f64; 8]; 8]> = kinds.iter().map(|&k| &blocks[k]).collect();
            let n = 4 * (kinds.len() + 1);
            let fast = Banded::assemble(n, 7, 4, &picked);
            let mut slow = Banded::zeros(n, 7);
            for (e, block) in picked.iter().enumerate() {
                for (i, row) in block.iter().enumerate() {
                    for (j, v) in row.iter().enumerate() {
                        slow.add(4 * e + i, 4 * e + j, *v);
                    }
                }
            }
            let bits = |a: &Banded| a.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&slow), "element kinds {kinds:?}");
        }
    }

    #[test]
    fn restriction_keeps_the_entries() {
        let a = random_spd(30, 7, 9);
        let keep: Vec<usize> = (0..30).filter(|i| i % 4 != 1).collect();
        let r = a.restrict(&keep);
        for (i, &gi) in keep.iter().enumerate() {
            for (j, &gj) in keep.iter().enumerate() {
                assert_eq!(r[(i, j)], a[(gi, gj)]);
            }
        }
    }
}
