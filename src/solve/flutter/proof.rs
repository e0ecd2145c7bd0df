//! Stability of the flutter state matrix over an interval of p∞ without an
//! eigen solve: Gershgorin discs in the basis of the uncoupled modes.
//!
//! The state matrix is linear in p∞, `A(p) = A₀ + p A₁`, and its
//! off-diagonal mode blocks are `p A₁` (the stiffness Ω² and the damping D
//! are diagonal). At the interval's middle p̄, mode i alone, its 2×2 block
//! `[[0, s], [−a/s, −b]]` with `a = ω² + p̄ K_ii` and `b = p̄ C_ii + d_i`, has
//! the eigenvalues `λ± = −b/2 ± iβ`, `β = √(a − b²/4)`, and the eigenvectors
//! `(1, λ±/s)`. With V block diagonal of these,
//!
//! ```text
//! W(p) = V⁻¹ A(p) V = diag(λ±_i) + (p − p̄) V⁻¹ A₁ V,     |p − p̄| ≤ h = (pb − pa)/2
//! |W_(i,±),(j,±)(p)| ≤ pb w_ij  (j ≠ i),   ≤ h w_ii  (j = i),
//! w_ij = |K_ij + C_ij λ+_j| s_i / (2 β_i s_j)
//! ```
//!
//! bounds every entry over the interval (the four entries of a mode pair
//! have one modulus: `λ− = λ̄+`). Scaling row r by δ and column r by 1/δ (a
//! similarity) shrinks disc r to radius `δ R_r` and widens every other disc c
//! by `b_cr (1/δ − 1)`. If, for each r, some δ ∈ (0, 1] makes disc r
//! disjoint from all the others, it holds exactly one eigenvalue (Gershgorin),
//! and the 2m discs hold 2m distinct eigenvalues (disc r shrunk lies inside
//! disc r at any other row's scaling): all of them. The test is second order
//! in the coupling, `(p w)²/gap` against the damping b/2, so it holds at small
//! p∞, where the modes are far apart next to their coupling, and fails as p∞
//! grows: there the search solves for the eigenvalues.
//!
//! Tried and dropped: clusters of close modes solved together (QR and
//! inverse iteration of their block) and halved intervals. On the seed shell
//! at n = 23 the lowest modes lie 24–300 rad/s apart while their coupling to
//! all the others is ~20 rad/s from p∞ ≈ 0.05 on; clusters then had to hold
//! most of the basis, and a proof cost more than the solve it saved.

use super::AeroelasticSystem;
use num_complex::Complex64 as C64;

impl AeroelasticSystem {
    /// Whether every eigenvalue of the state matrix has `Re s < 0` for every
    /// p∞ in `[pa, pb]` (see the module's text): a proof that costs about a
    /// tenth of one eigen solve. The rows (i, +) decide, their discs centred
    /// at λ+_i (their mirror images, the rows (i, −), hold the eigenvalues of
    /// Im s < 0); each is scaled the least that isolates it, and must then lie
    /// in Re s < 0.
    ///
    /// Row r's scaling δ isolates it from row c when `δ R_r + b/δ < G`
    /// (`b` the bound of entry (c, r), `G` the distance of the centres less
    /// the radii that do not scale): δ between the roots of `R_r δ² − G δ + b`.
    pub fn proved_stable(&self, pa: f64, pb: f64) -> bool {
        crate::linalg::simd_state::settle();
        let m = self.basis_size();
        let (pm, h) = (0.5 * (pa + pb), 0.5 * (pb - pa));
        let mut lambda = Vec::with_capacity(m);
        for i in 0..m {
            let a = self.omega[i] * self.omega[i] + pm * self.k_aero[(i, i)];
            let b = pm * self.c_aero[(i, i)] + self.damping[i];
            let q = a - 0.25 * b * b;
            if !(q > 0.0 && b > 0.0) {
                return false;
            }
            lambda.push(C64::new(-0.5 * b, q.sqrt()));
        }
        // w[i m + j]: the bound of the entries of rows (i, ±) in the columns
        // (j, ±) over the interval.
        let mut w = vec![0.0; m * m];
        for i in 0..m {
            for j in 0..m {
                let c = C64::new(self.k_aero[(i, j)], 0.0) + lambda[j] * self.c_aero[(i, j)];
                let unit = norm(c) * self.scale[i] / (2.0 * lambda[i].im * self.scale[j]);
                w[i * m + j] = unit * if i == j { h } else { pb };
            }
        }
        // The centre of row (i, ±) moves by up to e_i; R_i sums its row
        // (the partner's entry and both columns of every other mode).
        let e: Vec<f64> = (0..m).map(|i| w[i * m + i]).collect();
        let rows: Vec<f64> = (0..m)
            .map(|i| 2.0 * w[i * m..(i + 1) * m].iter().sum::<f64>() - e[i])
            .collect();
        // The distances of the centres, |λ_i − λ_j| and |λ_i − λ̄_j| (symmetric in i, j).
        let mut near = vec![0.0; m * m];
        let mut far = vec![0.0; m * m];
        for i in 0..m {
            for j in 0..=i {
                let (d, dc) = (
                    norm(lambda[i] - lambda[j]),
                    norm(lambda[i] - lambda[j].conj()),
                );
                near[i * m + j] = d;
                near[j * m + i] = d;
                far[i * m + j] = dc;
                far[j * m + i] = dc;
            }
        }
        let mut constraints: Vec<(f64, f64)> = Vec::with_capacity(2 * m);
        (0..m).all(|i| {
            // Rows (j, ±) other than (i, +), as (b, G).
            constraints.clear();
            for j in 0..m {
                let b = w[j * m + i];
                let rest = e[i] + e[j] + rows[j] - b;
                constraints.push((b, far[i * m + j] - rest));
                if j != i {
                    constraints.push((b, near[i * m + j] - rest));
                }
            }
            let r = rows[i];
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for &(b, g) in &constraints {
                if !(g > 0.0) {
                    return false;
                }
                if r == 0.0 || b == 0.0 {
                    continue;
                }
                let disc = g * g - 4.0 * r * b;
                if !(disc > 0.0) {
                    return false;
                }
                let root = disc.sqrt();
                lo = lo.max(2.0 * b / (g + root));
                hi = hi.min((g + root) / (2.0 * r));
            }
            // Just inside the feasible range, and checked as stated.
            let delta = if r == 0.0 { 1.0 } else { lo + 1e-6 * (hi - lo) };
            let isolated = delta > 0.0
                && delta < hi
                && constraints.iter().all(|&(b, g)| delta * r + b / delta < g);
            isolated && lambda[i].re + e[i] + delta * r < 0.0
        })
    }
}

/// `|z|` without libm's `hypot` (slow): no overflow at these magnitudes.
fn norm(z: C64) -> f64 {
    (z.re * z.re + z.im * z.im).sqrt()
}
