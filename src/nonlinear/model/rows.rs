//! Sparse and dense-block rows of symmetric polynomial tensors: the storage
//! the force tensors of piston theory ([`super::tensors`]) and of the
//! geometric nonlinearity ([`super::structure`]) are contracted from.
//!
//! ```text
//! F_i(z) = Σ_e coef[e] · Π_k z[idx[e][k]]          (SparseRows<K>, K factors an entry)
//! F_i(z) = Σ_blocks  C_block[i, :] · m(z)[block]   (BlockRows: the same rows over monomials m)
//! ```
//!
//! The dot products run in a fixed order (four lanes, then the tail), with or
//! without AVX2, so a result does not depend on the processor.

/// Sparse symmetric tensor rows: entry e of row i is `coef[e] · Π z[idx[e][k]]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SparseRows<const K: usize> {
    pub row_start: Vec<usize>,
    pub idx: Vec<[u16; K]>,
    pub coef: Vec<f64>,
}

impl<const K: usize> SparseRows<K> {
    pub fn nnz(&self) -> usize {
        self.coef.len()
    }

    /// `acc + Σ_e c_e Π_k z[idx_e,k]` over the entries of row `i`.
    #[inline]
    pub fn accumulate_row(&self, i: usize, z: &[f64], mut acc: f64) -> f64 {
        for e in self.row_start[i]..self.row_start[i + 1] {
            acc += self.idx[e]
                .iter()
                .fold(self.coef[e], |p, &k| p * z[k as usize]);
        }
        acc
    }

    /// `∂/∂z` of row `i` (`Σ_e c_e Π_k z[idx_e,k]`), added with factor
    /// `scale` into `row` (length of z).
    pub fn add_row_gradient(&self, i: usize, z: &[f64], scale: f64, row: &mut [f64]) {
        for e in self.row_start[i]..self.row_start[i + 1] {
            let idx = self.idx[e];
            let c = self.coef[e] * scale;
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
}

/// `Σ a_k b_k` in eight lanes (two of four), the same operations in the same
/// order whatever the build: `AVX` (only from code compiled for AVX2) runs
/// them as 256-bit vectors, which the compiler does not do by itself here.
#[inline(always)]
pub(super) fn dot<const AVX: bool>(a: &[f64], b: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if AVX {
            // SAFETY: `AVX` is set only by callers compiled for AVX2, which
            // run only where the CPU has it.
            return unsafe { dot_avx2(a, b) };
        }
    }
    let n = a.len().min(b.len());
    let m = n - n % 8;
    let (mut l0, mut l1) = ([0.0; 4], [0.0; 4]);
    for k in (0..m).step_by(8) {
        for l in 0..4 {
            l0[l] += a[k + l] * b[k + l];
            l1[l] += a[k + 4 + l] * b[k + 4 + l];
        }
    }
    dot_finish(l0, l1, &a[m..n], &b[m..n])
}

/// The lanes of [`dot`] summed in a fixed order, and the tail.
#[inline(always)]
fn dot_finish(l0: [f64; 4], l1: [f64; 4], ra: &[f64], rb: &[f64]) -> f64 {
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    ((l0[0] + l1[0]) + (l0[1] + l1[1])) + ((l0[2] + l1[2]) + (l0[3] + l1[3])) + tail
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn dot_avx2(a: &[f64], b: &[f64]) -> f64 {
    use std::arch::x86_64::{
        _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_setzero_pd, _mm256_storeu_pd,
    };
    let n = a.len().min(b.len());
    let m = n - n % 8;
    let (mut s0, mut s1) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    for k in (0..m).step_by(8) {
        // SAFETY: k + 8 <= m <= the length of both slices.
        unsafe {
            let (pa, pb) = (a.as_ptr().add(k), b.as_ptr().add(k));
            s0 = _mm256_add_pd(s0, _mm256_mul_pd(_mm256_loadu_pd(pa), _mm256_loadu_pd(pb)));
            s1 = _mm256_add_pd(
                s1,
                _mm256_mul_pd(_mm256_loadu_pd(pa.add(4)), _mm256_loadu_pd(pb.add(4))),
            );
        }
    }
    let (mut l0, mut l1) = ([0.0; 4], [0.0; 4]);
    // SAFETY: four lanes into arrays of four.
    unsafe {
        _mm256_storeu_pd(l0.as_mut_ptr(), s0);
        _mm256_storeu_pd(l1.as_mut_ptr(), s1);
    }
    dot_finish(l0, l1, &a[m..n], &b[m..n])
}

/// The rows of a quadratic and a cubic [`SparseRows`] (`F_i = Σ c z_a z_b +
/// Σ c z_a z_b z_c`) as dense blocks over monomials:
///
/// ```text
/// m_t = z_a z_b  or  z_a z_b z_c   (each monomial once, products of a shared pair table)
/// F_R += C_{R,t} m_t               (one dense block per set R of rows that share monomials t)
/// ```
///
/// The circumferential selection rules give the rows of one wave number the
/// same monomials, so the blocks are few and dense and their products run
/// four wide; the multiply–adds are the entries, and the monomials are
/// formed once for all rows instead of once per entry.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BlockRows {
    /// Variables N; the factor table is `z` followed by these pair products.
    vars: usize,
    pairs: Vec<[u16; 2]>,
    /// Monomials by runs: `m[dest + k] = factor[f] · z[var + k]`, k < len
    /// (a pair is `z_a · z_b`, a cubic monomial `(z_a z_b) · z_c`).
    runs: Vec<[u32; 4]>,
    /// Length of the monomial vector (each block padded to whole lanes).
    monomials: usize,
    blocks: Vec<RowBlock>,
    coef: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq)]
struct RowBlock {
    rows: Vec<u16>,
    /// Monomials `start..start + len` (len a multiple of 8, zero-padded);
    /// coefficients row-major from `off`.
    start: usize,
    len: usize,
    off: usize,
}

impl BlockRows {
    /// The blocks of `quadratic` and `cubic` (rows of the same count) over
    /// `vars` variables.
    pub fn new(quadratic: &SparseRows<2>, cubic: &SparseRows<3>, vars: usize) -> Self {
        use std::collections::BTreeMap;
        // monomial (as up to three indices, 3rd = u16::MAX for a pair) -> row -> coefficient
        let mut by_mono: BTreeMap<[u16; 3], BTreeMap<u16, f64>> = BTreeMap::new();
        let rows = quadratic.row_start.len().saturating_sub(1);
        for i in 0..rows {
            for e in quadratic.row_start[i]..quadratic.row_start[i + 1] {
                let [a, b] = quadratic.idx[e];
                *by_mono
                    .entry([a, b, u16::MAX])
                    .or_default()
                    .entry(i as u16)
                    .or_default() += quadratic.coef[e];
            }
            for e in cubic.row_start[i]..cubic.row_start[i + 1] {
                *by_mono
                    .entry(cubic.idx[e])
                    .or_default()
                    .entry(i as u16)
                    .or_default() += cubic.coef[e];
            }
        }
        // Group by (rows, degree); within a group the monomials stay sorted.
        let mut groups: BTreeMap<(Vec<u16>, bool), Vec<[u16; 3]>> = BTreeMap::new();
        for (m, r) in &by_mono {
            let key = (r.keys().copied().collect(), m[2] != u16::MAX);
            groups.entry(key).or_default().push(*m);
        }
        let mut pairs: Vec<[u16; 2]> = by_mono
            .keys()
            .filter(|m| m[2] != u16::MAX)
            .map(|m| [m[0], m[1]])
            .collect();
        pairs.dedup();
        let mut out = Self {
            vars,
            ..Default::default()
        };
        for ((rows, cubic), monos) in &groups {
            let start = out.monomials;
            // Runs: the same factor and consecutive last variables.
            for (k, m) in monos.iter().enumerate() {
                let (factor, last) = if *cubic {
                    let p = pairs.binary_search(&[m[0], m[1]]).expect("listed");
                    (vars + p, m[2])
                } else {
                    (m[0] as usize, m[1])
                };
                let dest = start + k;
                match out.runs.last_mut() {
                    Some(r)
                        if r[0] as usize == factor
                            && (r[1] + r[2]) as usize == last as usize
                            && (r[3] + r[2]) as usize == dest =>
                    {
                        r[2] += 1
                    }
                    _ => out.runs.push([factor as u32, last as u32, 1, dest as u32]),
                }
            }
            let len = monos.len().div_ceil(8) * 8;
            out.monomials += len;
            let off = out.coef.len();
            for r in rows {
                out.coef.extend(monos.iter().map(|m| by_mono[m][r]));
                out.coef.extend(std::iter::repeat_n(0.0, len - monos.len()));
            }
            out.blocks.push(RowBlock {
                rows: rows.clone(),
                start,
                len,
                off,
            });
        }
        out.pairs = pairs;
        out
    }

    /// `out_i += F_i(z)` (out holds every row).
    pub fn accumulate(&self, z: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, the one target feature of the callee.
                unsafe { self.accumulate_avx2(z, out) };
                return;
            }
        }
        crate::linalg::simd_state::settle();
        self.accumulate_kernel::<false>(z, out);
    }

    /// [`Self::accumulate_kernel`] compiled for AVX2: the same operations in
    /// the same order and no FMA (the same numbers to the bit), four wide.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn accumulate_avx2(&self, z: &[f64], out: &mut [f64]) {
        self.accumulate_kernel::<true>(z, out)
    }

    #[inline(always)]
    fn accumulate_kernel<const AVX: bool>(&self, z: &[f64], out: &mut [f64]) {
        let nf = self.vars + self.pairs.len();
        let mut buf = vec![0.0; nf + self.monomials];
        let (factor, m) = buf.split_at_mut(nf);
        let z = &z[..self.vars];
        factor[..self.vars].copy_from_slice(z);
        for (o, &[a, b]) in factor[self.vars..].iter_mut().zip(&self.pairs) {
            *o = z[a as usize] * z[b as usize];
        }
        for &[f, v, len, dest] in &self.runs {
            let c = factor[f as usize];
            let (v, len, dest) = (v as usize, len as usize, dest as usize);
            for (o, x) in m[dest..dest + len].iter_mut().zip(&z[v..v + len]) {
                *o = c * x;
            }
        }
        for b in &self.blocks {
            let mm = &m[b.start..b.start + b.len];
            for (x, &i) in b.rows.iter().enumerate() {
                out[i as usize] += dot::<AVX>(&self.coef[b.off + x * b.len..][..b.len], mm);
            }
        }
    }

    /// Dense multiply–adds per call (the entries and their padding) and blocks.
    pub fn size(&self) -> (usize, usize) {
        (self.coef.len(), self.blocks.len())
    }
}
