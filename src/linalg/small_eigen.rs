//! Eigenvalues of a small dense real matrix (the flutter search's state
//! matrix, 2m ≤ ~200) without per-call allocation beyond one copy:
//! reduction to upper Hessenberg form by stabilised elementary similarity
//! transformations, then the Francis double-shift QR iteration (EISPACK
//! `elmhes` and `hqr`; Wilkinson & Reinsch 1971, Handbook for Automatic
//! Computation II; Press et al., Numerical Recipes §11.5–11.6).
//!
//! ```text
//! A = L H L⁻¹ (H upper Hessenberg),   H_k − κ_k I = Q_k R_k,  H_{k+1} = R_k Q_k + κ_k I
//! ```
//!
//! with two implicit shifts per step (the eigenvalues of the trailing 2×2
//! block), deflating 1×1 and 2×2 blocks when a subdiagonal entry falls below
//! ε times its neighbours. It returns `None` when an eigenvalue takes more
//! than 60 iterations (then the caller uses faer's solver); the flutter search
//! only needs the eigenvalues, to ~ε ‖A‖.

use num_complex::Complex64 as C64;

/// Eigenvalues of the n×n row-major matrix `a` (destroyed), or `None` if the
/// QR iteration does not converge.
pub fn real_eigenvalues(a: &mut [f64], n: usize) -> Option<Vec<C64>> {
    assert_eq!(a.len(), n * n);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, the one target feature of the callee.
            return unsafe { real_eigenvalues_avx2(a, n) };
        }
    }
    // The baseline build is legacy SSE: it pays for a dirty upper state.
    super::simd_state::settle();
    hessenberg(a, n);
    hqr(a, n)
}

/// [`real_eigenvalues`] compiled for AVX2: the row and column updates run
/// four wide instead of two (40×40: 120 → 90 µs, 60×60: 340 → 240 µs on the
/// benches' AMD EPYC). The same operations in the same order, and no FMA
/// (Rust never contracts a multiply and an add by itself): the same
/// eigenvalues to the bit.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn real_eigenvalues_avx2(a: &mut [f64], n: usize) -> Option<Vec<C64>> {
    hessenberg(a, n);
    hqr(a, n)
}

#[inline]
fn at(a: &[f64], n: usize, i: usize, j: usize) -> f64 {
    a[i * n + j]
}

/// `elmhes`: Gaussian elimination with pivoting, the multipliers left below
/// the subdiagonal (ignored by [`hqr`]).
#[inline(always)]
fn hessenberg(a: &mut [f64], n: usize) {
    for m in 1..n.saturating_sub(1) {
        let mut x = 0.0f64;
        let mut piv = m;
        for j in m..n {
            if at(a, n, j, m - 1).abs() > x.abs() {
                x = at(a, n, j, m - 1);
                piv = j;
            }
        }
        if piv != m {
            for j in m - 1..n {
                a.swap(piv * n + j, m * n + j);
            }
            for j in 0..n {
                a.swap(j * n + piv, j * n + m);
            }
        }
        if x != 0.0 {
            // A ← L⁻¹ A L, L = I + y e_mᵀ: the rows first (R_i −= y_i R_m),
            // then column m (C_m += Σ y_i C_i) row by row as one dot product
            // over contiguous entries; interleaved per i, the column pass
            // ran down strided columns (half of the reduction's time).
            let mut y = vec![0.0; n];
            for i in m + 1..n {
                let yi = at(a, n, i, m - 1);
                if yi != 0.0 {
                    y[i] = yi / x;
                    a[i * n + m - 1] = y[i];
                }
            }
            let (head, tail) = a.split_at_mut((m + 1) * n);
            let pivot_row = &head[m * n + m..(m + 1) * n];
            for (i, row) in tail.chunks_exact_mut(n).enumerate() {
                let yi = y[m + 1 + i];
                if yi != 0.0 {
                    for (r, p) in row[m..].iter_mut().zip(pivot_row) {
                        *r -= yi * p;
                    }
                }
            }
            for row in a.chunks_exact_mut(n) {
                row[m] += crate::linalg::banded::dot(&row[m + 1..], &y[m + 1..]);
            }
        }
    }
}

fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 { a.abs() } else { -a.abs() }
}

/// `hqr`: the eigenvalues of an upper Hessenberg matrix.
#[inline(always)]
fn hqr(a: &mut [f64], n: usize) -> Option<Vec<C64>> {
    let mut wr = vec![0.0; n];
    let mut wi = vec![0.0; n];
    let mut anorm = 0.0f64;
    for i in 0..n {
        for j in i.saturating_sub(1)..n {
            anorm += at(a, n, i, j).abs();
        }
    }
    let mut nn = n as isize - 1;
    let mut t = 0.0f64;
    while nn >= 0 {
        let nu = nn as usize;
        let mut its = 0;
        loop {
            // A negligible subdiagonal entry splits the matrix at l.
            let mut l = nu;
            while l >= 1 {
                let mut s = at(a, n, l - 1, l - 1).abs() + at(a, n, l, l).abs();
                if s == 0.0 {
                    s = anorm;
                }
                if at(a, n, l, l - 1).abs() + s == s {
                    a[l * n + l - 1] = 0.0;
                    break;
                }
                l -= 1;
            }
            let mut x = at(a, n, nu, nu);
            if l == nu {
                wr[nu] = x + t;
                wi[nu] = 0.0;
                nn -= 1;
                break;
            }
            let mut y = at(a, n, nu - 1, nu - 1);
            let mut w = at(a, n, nu, nu - 1) * at(a, n, nu - 1, nu);
            if l == nu - 1 {
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let mut z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    z = p + sign(z, p);
                    wr[nu - 1] = x + z;
                    wr[nu] = if z != 0.0 { x - w / z } else { x + z };
                    wi[nu - 1] = 0.0;
                    wi[nu] = 0.0;
                } else {
                    wr[nu - 1] = x + p;
                    wr[nu] = x + p;
                    wi[nu - 1] = -z;
                    wi[nu] = z;
                }
                nn -= 2;
                break;
            }
            if its == 60 {
                return None;
            }
            if its == 10 || its == 20 {
                // Exceptional shift.
                t += x;
                for i in 0..=nu {
                    a[i * n + i] -= x;
                }
                let s = at(a, n, nu, nu - 1).abs() + at(a, n, nu - 1, nu - 2).abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            // Two consecutive small subdiagonal entries: start the step at m.
            let mut m = nu - 2;
            let (mut p, mut q, mut r);
            loop {
                let z = at(a, n, m, m);
                let rr = x - z;
                let ss = y - z;
                p = (rr * ss - w) / at(a, n, m + 1, m) + at(a, n, m, m + 1);
                q = at(a, n, m + 1, m + 1) - z - rr - ss;
                r = at(a, n, m + 2, m + 1);
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = at(a, n, m, m - 1).abs() * (q.abs() + r.abs());
                let v = p.abs()
                    * (at(a, n, m - 1, m - 1).abs() + z.abs() + at(a, n, m + 1, m + 1).abs());
                if u + v == v {
                    break;
                }
                m -= 1;
            }
            for i in m + 2..=nu {
                a[i * n + i - 2] = 0.0;
                if i != m + 2 {
                    a[i * n + i - 3] = 0.0;
                }
            }
            // The double QR step on rows l..=nn, columns m..=nn.
            let mut k = m;
            while k < nu {
                if k != m {
                    p = at(a, n, k, k - 1);
                    q = at(a, n, k + 1, k - 1);
                    r = if k != nu - 1 {
                        at(a, n, k + 2, k - 1)
                    } else {
                        0.0
                    };
                    x = p.abs() + q.abs() + r.abs();
                    if x != 0.0 {
                        p /= x;
                        q /= x;
                        r /= x;
                    }
                }
                let s = sign((p * p + q * q + r * r).sqrt(), p);
                if s != 0.0 {
                    if k == m {
                        if l != m {
                            a[k * n + k - 1] = -a[k * n + k - 1];
                        }
                    } else {
                        a[k * n + k - 1] = -s * x;
                    }
                    p += s;
                    x = p / s;
                    y = q / s;
                    let z = r / s;
                    q /= p;
                    r /= p;
                    // Rows k, k+1 (and k+2) over columns k..=nu, as slices of
                    // one length: the loops vectorise across j.
                    let (top, rest) = a[k * n..].split_at_mut(n);
                    let (mid, rest) = rest.split_at_mut(n);
                    let (r0, r1) = (&mut top[k..=nu], &mut mid[k..=nu]);
                    if k != nu - 1 {
                        let r2 = &mut rest[k..=nu];
                        for ((a0, a1), a2) in r0.iter_mut().zip(r1.iter_mut()).zip(r2.iter_mut()) {
                            let pp = *a0 + q * *a1 + r * *a2;
                            *a2 -= pp * z;
                            *a1 -= pp * y;
                            *a0 -= pp * x;
                        }
                    } else {
                        for (a0, a1) in r0.iter_mut().zip(r1.iter_mut()) {
                            let pp = *a0 + q * *a1;
                            *a1 -= pp * y;
                            *a0 -= pp * x;
                        }
                    }
                    // Columns k, k+1 (and k+2) over rows l..=min(nu, k+3),
                    // the test of the 2×2 case out of the loop.
                    let mmin = if nu < k + 3 { nu } else { k + 3 };
                    let rows = a[l * n..(mmin + 1) * n].chunks_exact_mut(n);
                    if k != nu - 1 {
                        for row in rows {
                            let c = &mut row[k..k + 3];
                            let pp = x * c[0] + y * c[1] + z * c[2];
                            c[2] -= pp * r;
                            c[1] -= pp * q;
                            c[0] -= pp;
                        }
                    } else {
                        for row in rows {
                            let c = &mut row[k..k + 2];
                            let pp = x * c[0] + y * c[1];
                            c[1] -= pp * q;
                            c[0] -= pp;
                        }
                    }
                }
                k += 1;
            }
        }
    }
    Some(
        wr.into_iter()
            .zip(wi)
            .map(|(re, im)| C64::new(re, im))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples::Rng;
    use faer::Mat;

    fn sorted(mut v: Vec<C64>) -> Vec<C64> {
        v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        v
    }

    #[test]
    fn avx2_build_gives_the_same_eigenvalues_to_the_bit() {
        // The dispatch (AVX2 where the CPU has it) against the baseline build
        // of the same code, on random matrices of the flutter search's sizes.
        let mut rng = Rng(7);
        let mut rnd = || rng.uniform(-0.5, 0.5);
        for n in [3usize, 20, 40, 60, 83] {
            let a: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
            let mut x = a.clone();
            let dispatched = real_eigenvalues(&mut x, n).unwrap();
            let mut y = a.clone();
            hessenberg(&mut y, n);
            let baseline = hqr(&mut y, n).unwrap();
            assert_eq!(x, y, "n = {n}: Hessenberg/Schur iterates differ");
            for (d, b) in dispatched.iter().zip(&baseline) {
                assert!(
                    d.re.to_bits() == b.re.to_bits() && d.im.to_bits() == b.im.to_bits(),
                    "n = {n}: {d} against {b}"
                );
            }
        }
    }

    #[test]
    fn matches_faer_on_random_matrices() {
        // Every eigenvalue within 1e-10 ‖A‖ of faer's (sets compared sorted,
        // then matched nearest-first).
        let mut rng = Rng(99);
        let mut rnd = || rng.uniform(-0.5, 0.5);
        for n in [1usize, 2, 3, 5, 8, 20, 40, 61] {
            let m = Mat::<f64>::from_fn(n, n, |_, _| rnd());
            let mut a: Vec<f64> = (0..n * n).map(|k| m[(k / n, k % n)]).collect();
            let ours = sorted(real_eigenvalues(&mut a, n).unwrap());
            let mut theirs: Vec<C64> = m.eigenvalues().unwrap();
            let norm = m.norm_max() * n as f64;
            for z in &ours {
                let (i, d) = theirs
                    .iter()
                    .enumerate()
                    .map(|(i, t)| (i, (t - z).norm()))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap();
                assert!(
                    d < 1e-10 * norm,
                    "n = {n}: {z} nearest {} at {d:e}",
                    theirs[i]
                );
                theirs.remove(i);
            }
        }
    }
}
