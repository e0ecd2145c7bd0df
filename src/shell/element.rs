//! The hybrid cylindrical finite element (Lakis & Paidoussis 1971; seed Eq. 5–12).
//!
//! Displacement functions are the eight static solutions of Sanders' equations
//! (see [`super::roots`]). With `{δ} = (u, w, w,x, v)` at x = 0 and x = l,
//! `{δ} = [A] {c}`, so `(u, v, w)(x) = [R(x)] [A⁻¹] {δ}` and
//! `[N] = [T][R][A⁻¹]` (seed Eq. 5 and Appendix). All element matrices are
//! integrals of products of two displacement fields and are computed exactly:
//! the fields are exponential–polynomial terms and their products integrate in
//! closed form ([`super::expo`]); the θ-integrals give π (n ≥ 1) or 2π (n = 0).

use super::expo::{anchor, product_integrals};
use super::roots::{StaticSolutions, static_solutions};
use super::{Prestress, Shell};
use crate::error::{Error, Result};
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// Field components of a displacement function used by the element integrals.
pub const U: usize = 0;
pub const UX: usize = 1;
pub const V: usize = 2;
pub const VX: usize = 3;
pub const W: usize = 4;
pub const WX: usize = 5;
pub const WXX: usize = 6;
pub const FIELDS: usize = 7;

/// Element degrees of freedom: node 0 then node 1, each `(u, w, w,x, v)` (seed Eq. 6).
pub const DOFS: usize = 8;

pub type Mat8 = [[f64; DOFS]; DOFS];
/// Quadratic form on the seven fields `(u, u,x, v, v,x, w, w,x, w,xx)`.
pub type FieldForm = [[f64; FIELDS]; FIELDS];

/// One term `xᵖ e^{μ(x−a)} (f_0 … f_6)` of the seven fields of a displacement function.
#[derive(Debug, Clone, Copy)]
struct FieldTerm {
    p: u32,
    mu: C64,
    a: f64,
    f: [C64; FIELDS],
}

/// Exact integrals of products of the fields of the basis functions, see
/// [`ElementFunctions::gram`].
#[derive(Debug, Clone)]
pub struct Gram {
    g: Vec<[[C64; FIELDS]; FIELDS]>,
}

/// Displacement functions of one element: the eight static solutions in
/// physical x, and `[A⁻¹]` mapping nodal values to their amplitudes.
#[derive(Debug, Clone)]
pub struct ElementFunctions {
    pub n: usize,
    pub length: f64,
    /// Field terms of each of the eight basis solutions.
    basis: Vec<Vec<FieldTerm>>,
    /// `[A⁻¹]`: amplitudes (rows) per nodal degree of freedom (columns).
    a_inv: [[C64; DOFS]; DOFS],
    /// 1-norm condition number of the equilibrated `[A]`.
    pub condition: f64,
}

/// Largest condition number of `[A]` accepted; beyond it the nodal interpolation
/// has lost more than ~4 of the 16 digits and the element is refused.
const MAX_CONDITION: f64 = 1e12;

impl ElementFunctions {
    /// Builds the displacement functions of an element of length `l` for wave number n.
    pub fn new(shell: &Shell, n: usize, length: f64) -> Result<Self> {
        let r = shell.radius;
        let h_over_r = shell.h / r;
        let l_over_r = length / r;
        let sol = static_solutions(n, shell.nu, h_over_r, l_over_r)?;
        let mut basis = basis_terms(&sol, r, length);
        // Nodal values of each basis function: rows (u, w, w,x, v) at 0 then at l.
        let mut a = [[C64::new(0.0, 0.0); DOFS]; DOFS];
        for (j, terms) in basis.iter_mut().enumerate() {
            let mut col = [C64::new(0.0, 0.0); DOFS];
            for (node, x) in [(0usize, 0.0), (1usize, length)] {
                let f = eval_fields(terms, x);
                col[4 * node] = f[U];
                col[4 * node + 1] = f[W];
                // w,x scaled by l so that all rows of [A] share units.
                col[4 * node + 2] = f[WX] * length;
                col[4 * node + 3] = f[V];
            }
            let scale = col.iter().map(|z| z.norm()).fold(0.0, f64::max);
            if !(scale.is_finite() && scale > 0.0) {
                return Err(Error::LostAccuracy {
                    n,
                    h_over_r,
                    l_over_r,
                    what: "nodal value of a displacement function",
                    value: scale,
                });
            }
            for t in terms.iter_mut() {
                for v in t.f.iter_mut() {
                    *v /= scale;
                }
            }
            for (i, v) in col.iter().enumerate() {
                a[i][j] = *v / scale;
            }
        }
        let (mut a_inv, condition) = invert_with_condition(a);
        if !(condition.is_finite() && condition < MAX_CONDITION) {
            return Err(Error::IllConditioned {
                n,
                h_over_r,
                l_over_r,
                cond: condition,
            });
        }
        // Undo the w,x row scaling: columns 2 and 6 of A⁻¹ act on w,x·l.
        for row in a_inv.iter_mut() {
            row[2] *= length;
            row[6] *= length;
        }
        Ok(Self {
            n,
            length,
            basis,
            a_inv,
            condition,
        })
    }

    /// Gram tensor of the fields: `G[i][j][a][b] = ∫₀ˡ F_{i,a}(x) F_{j,b}(x) dx`
    /// for basis functions i, j and fields a, b, exact (one closed-form integral
    /// per pair of terms, shared by every quadratic form).
    ///
    /// Pairs of purely polynomial functions (zero and small roots: up to ~20
    /// terms each) use Gauss–Legendre quadrature with enough points to be exact
    /// for their degree, which is the same integral at a fraction of the cost.
    pub fn gram(&self) -> Gram {
        let zero = [[C64::new(0.0, 0.0); FIELDS]; FIELDS];
        let mut g = vec![zero; DOFS * DOFS];
        let zero_mu = C64::new(0.0, 0.0);
        let polynomial: Vec<bool> = self
            .basis
            .iter()
            .map(|terms| terms.iter().all(|t| t.mu == zero_mu))
            .collect();
        let degree = self
            .basis
            .iter()
            .zip(&polynomial)
            .filter(|(_, p)| **p)
            .flat_map(|(terms, _)| terms.iter().map(|t| t.p as usize))
            .max()
            .unwrap_or(0);
        // k points integrate degree 2k − 1 exactly; products have degree ≤ 2·degree.
        let rule: Vec<(f64, f64)> = crate::quadrature::gauss_legendre_unit(degree + 1)
            .into_iter()
            .map(|(x, w)| (x * self.length, w * self.length))
            .collect();
        let values: Vec<Vec<[C64; FIELDS]>> = self
            .basis
            .iter()
            .zip(&polynomial)
            .map(|(terms, &p)| {
                if p {
                    rule.iter().map(|&(x, _)| eval_fields(terms, x)).collect()
                } else {
                    Vec::new()
                }
            })
            .collect();
        for (i, ti) in self.basis.iter().enumerate() {
            for (j, tj) in self.basis.iter().enumerate().skip(i) {
                let gij = &mut g[i * DOFS + j];
                if polynomial[i] && polynomial[j] {
                    for (k, &(_, w)) in rule.iter().enumerate() {
                        let (fi, fj) = (&values[i][k], &values[j][k]);
                        for (fa, row) in fi.iter().zip(gij.iter_mut()) {
                            let fa_w = fa * w;
                            for (fb, cell) in fj.iter().zip(row.iter_mut()) {
                                *cell += fa_w * fb;
                            }
                        }
                    }
                    continue;
                }
                // Every term of one basis function shares its rate and anchor
                // (one exponential, or a polynomial): one table of powers per pair.
                let p_max = ti.iter().map(|t| t.p).max().unwrap_or(0)
                    + tj.iter().map(|t| t.p).max().unwrap_or(0);
                let (a0, b0) = (&ti[0], &tj[0]);
                debug_assert!(ti.iter().all(|t| t.mu == a0.mu && t.a == a0.a));
                debug_assert!(tj.iter().all(|t| t.mu == b0.mu && t.a == b0.a));
                let integrals = product_integrals(p_max, a0.mu, a0.a, b0.mu, b0.a, self.length);
                for a in ti {
                    for b in tj {
                        let integral = integrals[(a.p + b.p) as usize];
                        for (fa, row) in a.f.iter().zip(gij.iter_mut()) {
                            if fa.norm_sqr() == 0.0 {
                                continue;
                            }
                            let fa_int = fa * integral;
                            for (fb, cell) in b.f.iter().zip(row.iter_mut()) {
                                *cell += fa_int * fb;
                            }
                        }
                    }
                }
            }
        }
        // G[j][i][b][a] = G[i][j][a][b].
        for i in 0..DOFS {
            for j in 0..i {
                let upper = g[j * DOFS + i];
                let lower = &mut g[i * DOFS + j];
                for a in 0..FIELDS {
                    for b in 0..FIELDS {
                        lower[a][b] = upper[b][a];
                    }
                }
            }
        }
        Gram { g }
    }

    /// `∫₀ˡ Fᵢ(x)ᵀ Q Fⱼ(x) dx` in nodal coordinates: `Re([A⁻¹]ᵀ G_Q [A⁻¹])`,
    /// `G_Q,ij = Σ_ab Q_ab G[i][j][a][b]`.
    ///
    /// Returns the real matrix and the largest imaginary part relative to the
    /// largest entry (round-off only: the conjugate roots pair up).
    pub fn bilinear(&self, gram: &Gram, q: &FieldForm) -> (Mat8, f64) {
        let mut g = [[C64::new(0.0, 0.0); DOFS]; DOFS];
        for (i, row) in g.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                let gij = &gram.g[i * DOFS + j];
                let mut acc = C64::new(0.0, 0.0);
                for a in 0..FIELDS {
                    for b in 0..FIELDS {
                        if q[a][b] != 0.0 {
                            acc += gij[a][b] * q[a][b];
                        }
                    }
                }
                *cell = acc;
            }
        }
        self.to_nodal(&g)
    }

    fn to_nodal(&self, g: &[[C64; DOFS]; DOFS]) -> (Mat8, f64) {
        let c = &self.a_inv;
        let mut tmp = [[C64::new(0.0, 0.0); DOFS]; DOFS];
        for i in 0..DOFS {
            for s in 0..DOFS {
                tmp[i][s] = (0..DOFS).map(|j| g[i][j] * c[j][s]).sum();
            }
        }
        let mut out = [[0.0; DOFS]; DOFS];
        let (mut max_re, mut max_im) = (0.0f64, 0.0f64);
        for r in 0..DOFS {
            for s in 0..DOFS {
                let z: C64 = (0..DOFS).map(|i| c[i][r] * tmp[i][s]).sum();
                out[r][s] = z.re;
                max_re = max_re.max(z.re.abs());
                max_im = max_im.max(z.im.abs());
            }
        }
        (
            out,
            if max_re > 0.0 {
                max_im / max_re
            } else {
                max_im
            },
        )
    }

    /// All seven fields at x (0 ≤ x ≤ l): rows `u, u,x, v, v,x, w, w,x, w,xx`
    /// (the [`FIELDS`] order), columns the 8 nodal dofs (nonlinear strains need
    /// the in-plane derivatives that [`Self::shape`] leaves out).
    pub fn field_shape(&self, x: f64) -> [[f64; DOFS]; FIELDS] {
        let mut out = [[0.0; DOFS]; FIELDS];
        for (j, terms) in self.basis.iter().enumerate() {
            let f = eval_fields(terms, x);
            for (row, o) in out.iter_mut().enumerate() {
                for (s, cell) in o.iter_mut().enumerate() {
                    *cell += (f[row] * self.a_inv[j][s]).re;
                }
            }
        }
        out
    }

    /// Shape functions at x (0 ≤ x ≤ l): rows `u, v, w, w,x`, columns the 8 nodal dofs,
    /// i.e. `(u, v, w, w,x)(x) = N(x) {δ}` without the trigonometric factors.
    pub fn shape(&self, x: f64) -> [[f64; DOFS]; 4] {
        let mut out = [[0.0; DOFS]; 4];
        for (j, terms) in self.basis.iter().enumerate() {
            let f = eval_fields(terms, x);
            for (row, field) in [U, V, W, WX].iter().enumerate() {
                for (s, o) in out[row].iter_mut().enumerate() {
                    *o += (f[*field] * self.a_inv[j][s]).re;
                }
            }
        }
        out
    }
}

/// The eight basis solutions as field terms in physical x.
///
/// - a root with `|μ| l ≥ 1` (μ = λ/R): the exponential `(α, β, 1) e^{μ(x−a)}`,
///   anchored where it is largest;
/// - the roots with `|μ| l < 1`: their exponentials are nearly linearly
///   dependent on the element (they agree to O((μl)³)), so [A] would lose up to
///   ten digits. They are replaced by the Newton divided differences
///   `φ_k = (v e^{μx})[μ₁ … μ_k]`, `v(μ) = (α, β, 1)`, which span the same
///   solutions and tend to `1, x, x²/2, x³/6` as μ → 0. By Leibniz' rule
///   `φ_k = Σ_j v[μ₁…μ_j] e^{μx}[μ_j…μ_k]`, and
///   `e^{μx}[z₀…z_r] = Σ_{p≥r} xᵖ/p! h_{p−r}(z₀…z_r)` (complete homogeneous
///   symmetric polynomials), summed until the terms fall below 1e-18;
/// - the polynomial solutions of n = 0, 1: `Σ cᵢ (x/R)ⁱ`.
fn basis_terms(sol: &StaticSolutions, r: f64, length: f64) -> Vec<Vec<FieldTerm>> {
    let mut basis = Vec::with_capacity(8);
    let mut small: Vec<(C64, [C64; 3])> = Vec::new();
    for root in &sol.exp_roots {
        let mu = root.lambda / r;
        let c = [root.alpha, root.beta, C64::new(1.0, 0.0)];
        if mu.norm() * length < 1.0 {
            small.push((mu, c));
        } else {
            basis.push(field_terms(0, mu, anchor(mu, length), c));
        }
    }
    basis.extend(divided_difference_basis(&small, length));
    for poly in &sol.polynomials {
        let coeffs: Vec<[C64; 3]> = poly
            .coeffs
            .iter()
            .enumerate()
            .map(|(i, c)| c.map(|v| C64::new(v * r.powi(-(i as i32)), 0.0)))
            .collect();
        basis.push(polynomial_terms(&coeffs));
    }
    basis
}

/// Field terms of the polynomial `Σ_p c_p xᵖ`, c_p = (u, v, w) coefficients.
fn polynomial_terms(coeffs: &[[C64; 3]]) -> Vec<FieldTerm> {
    let mut terms = Vec::new();
    for (p, c) in coeffs.iter().enumerate() {
        if c.iter().any(|v| v.norm() > 0.0) {
            terms.extend(field_terms(p as u32, C64::new(0.0, 0.0), 0.0, *c));
        }
    }
    merge_terms(terms)
}

/// Newton divided-difference basis of the exponential solutions of small roots
/// (see [`basis_terms`]); `roots` = (μ, v(μ)).
fn divided_difference_basis(roots: &[(C64, [C64; 3])], length: f64) -> Vec<Vec<FieldTerm>> {
    let m = roots.len();
    if m == 0 {
        return Vec::new();
    }
    let zero = C64::new(0.0, 0.0);
    // dv[j] = v[μ₀ … μ_j] by the divided-difference table.
    let mut table: Vec<[C64; 3]> = roots.iter().map(|r| r.1).collect();
    let mut dv = vec![table[0]];
    for level in 1..m {
        for i in 0..m - level {
            let den = roots[i + level].0 - roots[i].0;
            for c in 0..3 {
                table[i][c] = (table[i + 1][c] - table[i][c]) / den;
            }
        }
        dv.push(table[0]);
    }
    let mu_max = roots.iter().map(|r| r.0.norm()).fold(0.0, f64::max);
    let z = mu_max * length;
    // Highest power: terms (z^p / p!) · C(p, r) below 1e-18 of the leading one.
    let mut p_max = m + 2;
    let mut t = 1.0;
    for p in 1..80 {
        t *= z / p as f64 * (1.0 + m as f64 / p as f64);
        if p > m + 2 && t < 1e-18 {
            p_max = p;
            break;
        }
        p_max = p;
    }
    let mut out = Vec::with_capacity(m);
    for k in 0..m {
        let mut coeffs = vec![[zero; 3]; p_max + 1];
        for j in 0..=k {
            // h_d(μ_j … μ_k) for d = 0..=p_max
            let mut h = vec![zero; p_max + 1];
            h[0] = C64::new(1.0, 0.0);
            for d in 1..=p_max {
                h[d] = h[d - 1] * roots[j].0;
            }
            for q in j + 1..=k {
                for d in 1..=p_max {
                    let prev = h[d - 1];
                    h[d] += roots[q].0 * prev;
                }
            }
            let rank = k - j;
            let mut fact = 1.0;
            for (p, cp) in coeffs.iter_mut().enumerate() {
                if p > 0 {
                    fact *= p as f64;
                }
                if p < rank {
                    continue;
                }
                let e = h[p - rank] / fact;
                for c in 0..3 {
                    cp[c] += dv[j][c] * e;
                }
            }
        }
        out.push(polynomial_terms(&coeffs));
    }
    out
}

/// Fields of `c xᵖ e^{μ(x−a)}`, c = (c_u, c_v, c_w): up to three terms, of powers p, p−1, p−2.
fn field_terms(p: u32, mu: C64, a: f64, c: [C64; 3]) -> Vec<FieldTerm> {
    let zero = C64::new(0.0, 0.0);
    let [cu, cv, cw] = c;
    let mut out = vec![FieldTerm {
        p,
        mu,
        a,
        f: [cu, mu * cu, cv, mu * cv, cw, mu * cw, mu * mu * cw],
    }];
    if p >= 1 {
        let pf = p as f64;
        out.push(FieldTerm {
            p: p - 1,
            mu,
            a,
            f: [
                zero,
                cu * pf,
                zero,
                cv * pf,
                zero,
                cw * pf,
                mu * cw * (2.0 * pf),
            ],
        });
    }
    if p >= 2 {
        let pf = (p * (p - 1)) as f64;
        out.push(FieldTerm {
            p: p - 2,
            mu,
            a,
            f: [zero, zero, zero, zero, zero, zero, cw * pf],
        });
    }
    out
}

/// Combines terms with the same power (polynomial solutions produce many).
fn merge_terms(terms: Vec<FieldTerm>) -> Vec<FieldTerm> {
    let mut merged: Vec<FieldTerm> = Vec::new();
    for t in terms {
        match merged
            .iter_mut()
            .find(|m| m.p == t.p && m.mu == t.mu && m.a == t.a)
        {
            Some(m) => {
                for (x, y) in m.f.iter_mut().zip(t.f) {
                    *x += y;
                }
            }
            None => merged.push(t),
        }
    }
    merged
}

fn eval_fields(terms: &[FieldTerm], x: f64) -> [C64; FIELDS] {
    let mut out = [C64::new(0.0, 0.0); FIELDS];
    let zero = C64::new(0.0, 0.0);
    for t in terms {
        let power = x.powi(t.p as i32);
        // A polynomial term's exponential is e⁰ = 1 exactly: skip the call.
        let e = if t.mu == zero {
            C64::new(power, 0.0)
        } else {
            (t.mu * (x - t.a)).exp() * power
        };
        for (o, f) in out.iter_mut().zip(t.f) {
            *o += f * e;
        }
    }
    out
}

/// Gauss–Jordan inversion with partial pivoting and the 1-norm condition number.
fn invert_with_condition(mut a: [[C64; DOFS]; DOFS]) -> ([[C64; DOFS]; DOFS], f64) {
    let norm1 = |m: &[[C64; DOFS]; DOFS]| {
        (0..DOFS)
            .map(|j| (0..DOFS).map(|i| m[i][j].norm()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let a_norm = norm1(&a);
    let mut inv = [[C64::new(0.0, 0.0); DOFS]; DOFS];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = C64::new(1.0, 0.0);
    }
    for col in 0..DOFS {
        let piv = (col..DOFS)
            .max_by(|&i, &j| a[i][col].norm().total_cmp(&a[j][col].norm()))
            .unwrap_or(col);
        if a[piv][col].norm() == 0.0 {
            return (inv, f64::INFINITY);
        }
        a.swap(col, piv);
        inv.swap(col, piv);
        let d = a[col][col];
        for j in 0..DOFS {
            a[col][j] /= d;
            inv[col][j] /= d;
        }
        for i in 0..DOFS {
            if i != col {
                let f = a[i][col];
                if f.norm_sqr() != 0.0 {
                    for j in 0..DOFS {
                        let (ac, ic) = (a[col][j], inv[col][j]);
                        a[i][j] -= f * ac;
                        inv[i][j] -= f * ic;
                    }
                }
            }
        }
    }
    let cond = a_norm * norm1(&inv);
    (inv, cond)
}

/// The element matrices of seed Eq. 8 and 12 plus the linear piston-theory ones,
/// all for one element of length l and wave number n.
#[derive(Debug, Clone)]
pub struct ElementMatrices {
    /// `[m] = ρh ∫∫ NᵀN dA` (seed Eq. 8).
    pub mass: Mat8,
    /// `[k] = ∫∫ BᵀPB dA` (seed Eq. 8).
    pub stiffness: Mat8,
    /// Initial-stress stiffness per unit internal pressure pm (seed Eq. 12).
    pub initial_stress_pm: Mat8,
    /// Initial-stress stiffness per unit axial compressive force px (seed Eq. 12).
    pub initial_stress_px: Mat8,
    /// `∫∫ N_wᵀ ∂N_w/∂x dA` (cos² nθ weight): linear piston-theory stiffness per `γ p∞ M`.
    pub w_wx: Mat8,
    /// `∫∫ N_wᵀ N_w dA`: linear piston-theory damping per `γ p∞ / a∞`.
    pub w_w: Mat8,
    /// Condition number of `[A]`.
    pub condition: f64,
}

impl ElementMatrices {
    /// Builds every element matrix of one element; checks the round-off of the
    /// complex arithmetic (the results must be real) and the symmetry.
    pub fn new(shell: &Shell, n: usize, length: f64) -> Result<(Self, ElementFunctions)> {
        crate::linalg::simd_state::settle();
        let funcs = ElementFunctions::new(shell, n, length)?;
        let r = shell.radius;
        // θ-integral of cos² nθ and sin² nθ: π, or 2π for n = 0 (the torsional
        // v family is then θ-independent), times R from dA = R dθ dx.
        let theta = if n == 0 { 2.0 * PI } else { PI };
        let area = theta * r;
        let gram = funcs.gram();
        let mut checks = Vec::new();
        let mut run = |q: &FieldForm, what: &'static str| {
            let (m, im) = funcs.bilinear(&gram, q);
            checks.push((what, im));
            m.map(|row| row.map(|v| v * area))
        };
        let mass = run(&mass_form(shell), "imaginary part of [m]");
        let stiffness = run(&stiffness_form(shell, n), "imaginary part of [k]");
        let initial_stress_pm = run(
            &initial_stress_form(n, r, Prestress::new(1.0, 0.0)),
            "imaginary part of [kI]",
        );
        let initial_stress_px = run(
            &initial_stress_form(n, r, Prestress::new(0.0, 1.0)),
            "imaginary part of [kI]",
        );
        let mut q = [[0.0; FIELDS]; FIELDS];
        q[W][WX] = 1.0;
        let w_wx = run(&q, "imaginary part of aerodynamic stiffness");
        let mut q = [[0.0; FIELDS]; FIELDS];
        q[W][W] = 1.0;
        let w_w = run(&q, "imaginary part of aerodynamic damping");
        let context = |what, value| Error::LostAccuracy {
            n,
            h_over_r: shell.h / r,
            l_over_r: length / r,
            what,
            value,
        };
        for (what, im) in checks {
            if !(im < 1e-7) {
                return Err(context(what, im));
            }
        }
        let asym = asymmetry(&mass).max(asymmetry(&stiffness));
        if !(asym < 1e-7) {
            return Err(context("asymmetry of [m] or [k]", asym));
        }
        let condition = funcs.condition;
        Ok((
            Self {
                mass,
                stiffness,
                initial_stress_pm,
                initial_stress_px,
                w_wx,
                w_w,
                condition,
            },
            funcs,
        ))
    }
}

/// Largest `|a_ij − a_ji|` relative to the largest entry.
pub fn asymmetry(m: &Mat8) -> f64 {
    let max = m.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for i in 0..DOFS {
        for j in 0..i {
            worst = worst.max((m[i][j] - m[j][i]).abs());
        }
    }
    if max > 0.0 { worst / max } else { 0.0 }
}

/// Kinetic-energy form `ρh (u² + v² + w²)` (seed Eq. 8, `[m] = ρh ∫∫ NᵀN dA`).
pub fn mass_form(shell: &Shell) -> FieldForm {
    let mut q = [[0.0; FIELDS]; FIELDS];
    let rho_h = shell.rho * shell.h;
    for f in [U, V, W] {
        q[f][f] = rho_h;
    }
    q
}

/// Sanders strains of `(u cos nθ, v sin nθ, w cos nθ)` as rows over the seven fields:
///
/// ```text
/// εx = u,x                     κx = −w,xx
/// εθ = (n v + w)/R             κθ = (n v + n² w)/R²
/// γ  = −n u/R + v,x            2κxθ = (n u/(2R) + (3/2) v,x + 2n w,x)/R
/// ```
pub fn strain_rows(n: usize, r: f64) -> [[f64; FIELDS]; 6] {
    let n = n as f64;
    let mut b = [[0.0; FIELDS]; 6];
    b[0][UX] = 1.0;
    b[1][V] = n / r;
    b[1][W] = 1.0 / r;
    b[2][U] = -n / r;
    b[2][VX] = 1.0;
    b[3][WXX] = -1.0;
    b[4][V] = n / (r * r);
    b[4][W] = n * n / (r * r);
    b[5][U] = n / (2.0 * r * r);
    b[5][VX] = 1.5 / r;
    b[5][WX] = 2.0 * n / r;
    b
}

/// Strain-energy form `BᵀPB` (seed Eq. 2, 3, 8) with `D = Eh/(1−ν²)`, `K = Eh³/(12(1−ν²))`.
pub fn stiffness_form(shell: &Shell, n: usize) -> FieldForm {
    let b = strain_rows(n, shell.radius);
    let nu = shell.nu;
    let p = super::elasticity_matrix(nu, shell.membrane_stiffness(), shell.bending_stiffness());
    congruence(&b, &p)
}

/// Initial-stress form (seed Eq. 9–12):
///
/// ```text
/// 2 Uᵢ density = N̄x φθθ² + N̄θ φxx² + (N̄x + N̄θ) φn²
/// φθθ = −w,x,   φxx = (v + n w)/R,   φn = ½ (n u/R + v,x)
/// N̄x = −px/(2πR),   N̄θ = pm R
/// ```
pub fn initial_stress_form(n: usize, r: f64, prestress: Prestress) -> FieldForm {
    let n = n as f64;
    let mut phi = [[0.0; FIELDS]; 3];
    phi[0][WX] = -1.0;
    phi[1][V] = 1.0 / r;
    phi[1][W] = n / r;
    phi[2][U] = 0.5 * n / r;
    phi[2][VX] = 0.5;
    let (nx, nt) = (prestress.n_x(r), prestress.n_theta(r));
    let d = [[nx, 0.0, 0.0], [0.0, nt, 0.0], [0.0, 0.0, nx + nt]];
    congruence(&phi, &d)
}

/// `Bᵀ P B` for a k×7 map B and a k×k P.
fn congruence<const K: usize>(b: &[[f64; FIELDS]; K], p: &[[f64; K]; K]) -> FieldForm {
    let mut q = [[0.0; FIELDS]; FIELDS];
    for i in 0..K {
        for j in 0..K {
            if p[i][j] == 0.0 {
                continue;
            }
            for r in 0..FIELDS {
                for c in 0..FIELDS {
                    q[r][c] += b[i][r] * p[i][j] * b[j][c];
                }
            }
        }
    }
    q
}
