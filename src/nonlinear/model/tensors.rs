//! Piston-theory generalized forces in modal coordinates (seed Eq. 16, 19):
//! linear matrix, quadratic 3-index and cubic 4-index tensors, computed once
//! per job and contracted at every RK4 stage.
//!
//! With the state `z = (q, q̇)` (2N entries) and, for each entry α, the
//! function `g_α = G_α(x) Θ_α(θ)`, `G_j = M W'_j`, `G_{N+j} = W_j / a∞`,
//! the classical piston variable is `s = M w,x + w,t/a∞ = Σ_α z_α g_α` and
//!
//! ```text
//! Q_i = ∫∫ pa W_i Θ_i dA = −p∞ [ L_iα z_α + S_iαβ z_α z_β + T_iαβγ z_α z_β z_γ ]
//! L_iα   = γ ∫∫ W_i Θ_i ℓ_α dA,       ℓ_j = (c_x W'_j + c_w W_j) Θ_j,  ℓ_{N+j} = c_t W_j Θ_j / a∞
//! S_iαβ  = γ (γ+1)/4  ∫∫ W_i Θ_i g_α g_β dA
//! T_iαβγ = γ (γ+1)/12 ∫∫ W_i Θ_i g_α g_β g_γ dA,     dA = R dθ dx
//! ```
//!
//! The q–q, q–q̇ and q̇–q̇ blocks of S are the seed's three quadratic operators
//! (w,x², w,x w,t, w,t²) and the four blocks of T its cubic ones (w,x³, w,x² w,t,
//! w,x w,t², w,t³). `(c_x, c_t, c_w)` are those of the first-order term
//! ([`Flow::linear_coefficients`]: the modified piston model changes only it);
//! the nonlinear terms are always the classical ones.
//!
//! θ: products of up to four of cos/sin of 0, n, 2n are trigonometric
//! polynomials of degree ≤ 8n, integrated exactly by a uniform rule of more
//! than 8n points; odd powers of cos nθ, and any product with an odd number of
//! sin nθ factors, integrate to zero and those entries are not stored. x:
//! Gauss–Legendre on every element ([`super::modes::AxialRule`]).
//!
//! The tensors are stored symmetrised over their lower indices (α ≤ β ≤ γ,
//! multiplicity folded into the coefficient) as sparse rows.

use super::modes::{AxialRule, BasisMode, Trig};
use super::rows::SparseRows;
use crate::aero::Flow;
use std::f64::consts::PI;

/// The modal piston-theory operators of one basis at unit p∞.
#[derive(Debug, Clone, PartialEq)]
pub struct PistonTensors {
    /// Modes N (state 2N).
    pub modes: usize,
    /// `L` (N × 2N, row-major).
    pub linear: Vec<f64>,
    pub quadratic: SparseRows<2>,
    pub cubic: SparseRows<3>,
}

/// Uniform θ rule exact for all products of up to four factors of the basis.
struct ThetaTable {
    /// values[mode][k] = Θ_mode(θ_k)
    values: Vec<Vec<f64>>,
    weight: f64,
}

impl ThetaTable {
    fn new(basis: &[BasisMode]) -> Self {
        let nmax = basis.iter().map(|m| m.n).max().unwrap_or(0);
        let k = 8 * nmax + 4;
        let weight = 2.0 * PI / k as f64;
        let values = basis
            .iter()
            .map(|m| {
                (0..k)
                    .map(|j| {
                        let t = (m.n as f64) * (j as f64) * weight;
                        match m.trig {
                            Trig::Cos => t.cos(),
                            Trig::Sin => t.sin(),
                        }
                    })
                    .collect()
            })
            .collect();
        Self { values, weight }
    }

    /// `∫₀^{2π} Π Θ dθ`, exact; round-off zeros snapped to 0.
    fn integral(&self, modes: &[usize]) -> f64 {
        let k = self.values[0].len();
        let mut acc = 0.0;
        for j in 0..k {
            let mut p = 1.0;
            for &m in modes {
                p *= self.values[m][j];
            }
            acc += p;
        }
        let v = acc * self.weight;
        if v.abs() < 1e-12 { 0.0 } else { v }
    }
}

fn multiplicity(idx: &[usize]) -> f64 {
    // Number of distinct orderings of a sorted multi-index.
    let fact = |k: usize| (1..=k).product::<usize>() as f64;
    let mut m = fact(idx.len());
    let mut run = 1;
    for w in 1..=idx.len() {
        if w < idx.len() && idx[w] == idx[w - 1] {
            run += 1;
        } else {
            m /= fact(run);
            run = 1;
        }
    }
    m
}

/// `L` of the module docs (N × 2N, row-major): the linear piston operator,
/// shared by the tensors and [`super::piston::PistonQuadrature`].
pub(super) fn linear_operator(
    basis: &[BasisMode],
    rule: &AxialRule,
    flow: &Flow,
    radius: f64,
) -> Vec<f64> {
    let n = basis.len();
    let (cx, ct, cw) = flow.linear_coefficients(radius);
    let (g, a) = (flow.gamma, flow.a_inf);
    let th = ThetaTable::new(basis);
    let points = rule.x.len();
    let lfun: Vec<Vec<f64>> = (0..2 * n)
        .map(|al| {
            let b = &basis[al % n];
            (0..points)
                .map(|p| {
                    if al < n {
                        cx * b.wx[p] + cw * b.w[p]
                    } else {
                        ct * b.w[p] / a
                    }
                })
                .collect()
        })
        .collect();
    let mut linear = vec![0.0; n * 2 * n];
    for (i, b) in basis.iter().enumerate() {
        let wi: Vec<f64> = (0..points)
            .map(|p| b.w[p] * rule.weight[p] * radius)
            .collect();
        for al in 0..2 * n {
            let t = th.integral(&[i, al % n]);
            if t != 0.0 {
                let x: f64 = (0..points).map(|p| wi[p] * lfun[al][p]).sum();
                linear[i * 2 * n + al] = g * t * x;
            }
        }
    }
    linear
}

impl PistonTensors {
    /// Builds L, S and T for `basis` on `rule` (see the module docs).
    pub fn new(basis: &[BasisMode], rule: &AxialRule, flow: &Flow, radius: f64) -> Self {
        let n = basis.len();
        let (g, m, a) = (flow.gamma, flow.mach, flow.a_inf);
        let th = ThetaTable::new(basis);
        let points = rule.x.len();
        // G_α(x_g) for the nonlinear variable s, and ℓ_α for the linear term.
        let gfun: Vec<Vec<f64>> = (0..2 * n)
            .map(|al| {
                let b = &basis[al % n];
                (0..points)
                    .map(|p| if al < n { m * b.wx[p] } else { b.w[p] / a })
                    .collect()
            })
            .collect();
        // W_i(x_g) · weight_g · R
        let wi: Vec<Vec<f64>> = basis
            .iter()
            .map(|b| {
                (0..points)
                    .map(|p| b.w[p] * rule.weight[p] * radius)
                    .collect()
            })
            .collect();
        let linear = linear_operator(basis, rule, flow, radius);
        let c2 = g * (g + 1.0) / 4.0;
        let c3 = g * (g + 1.0) / 12.0;
        let mut quadratic = SparseRows::<2>::default();
        let mut cubic = SparseRows::<3>::default();
        let mut prod = vec![0.0; points];
        for i in 0..n {
            quadratic.row_start.push(quadratic.coef.len());
            cubic.row_start.push(cubic.coef.len());
            for al in 0..2 * n {
                for be in al..2 * n {
                    for p in 0..points {
                        prod[p] = wi[i][p] * gfun[al][p] * gfun[be][p];
                    }
                    let t = th.integral(&[i, al % n, be % n]);
                    if t != 0.0 {
                        let x: f64 = prod.iter().sum();
                        quadratic.idx.push([al as u16, be as u16]);
                        quadratic.coef.push(c2 * t * multiplicity(&[al, be]) * x);
                    }
                    for ga in be..2 * n {
                        let t = th.integral(&[i, al % n, be % n, ga % n]);
                        if t != 0.0 {
                            let x: f64 = (0..points).map(|p| prod[p] * gfun[ga][p]).sum();
                            cubic.idx.push([al as u16, be as u16, ga as u16]);
                            cubic.coef.push(c3 * t * multiplicity(&[al, be, ga]) * x);
                        }
                    }
                }
            }
        }
        quadratic.row_start.push(quadratic.coef.len());
        cubic.row_start.push(cubic.coef.len());
        Self {
            modes: n,
            linear,
            quadratic,
            cubic,
        }
    }

    /// `Σ L_iα z_α + [S_iαβ z_α z_β + T_iαβγ z_α z_β z_γ]` (the bracket only
    /// when `nonlinear`) into `out` (N entries): `Q = −p∞ · out`.
    #[inline]
    pub fn contract(&self, z: &[f64], nonlinear: bool, out: &mut [f64]) {
        let n2 = 2 * self.modes;
        for (i, o) in out.iter_mut().enumerate().take(self.modes) {
            let row = &self.linear[i * n2..(i + 1) * n2];
            let acc: f64 = row.iter().zip(z).map(|(l, v)| l * v).sum();
            *o = if nonlinear {
                let acc = self.quadratic.accumulate_row(i, z, acc);
                self.cubic.accumulate_row(i, z, acc)
            } else {
                acc
            };
        }
    }

    /// Modes that an excitation of `start` reaches: the smallest set containing
    /// it and every mode whose row has an entry with all indices in the set.
    /// The others stay exactly zero (e.g. the sin nθ companions when only cos
    /// modes move: no product of cosines has a sin nθ component).
    pub fn reachable(&self, start: usize) -> Vec<bool> {
        let mut active = vec![false; self.modes];
        active[start] = true;
        self.reachable_from(active)
    }

    /// The smallest superset of `active` closed under the rows' entries (see
    /// [`Self::reachable`]).
    pub fn reachable_from(&self, mut active: Vec<bool>) -> Vec<bool> {
        let n = self.modes;
        loop {
            let mut changed = false;
            for i in 0..n {
                if active[i] {
                    continue;
                }
                let on = |k: u16| active[k as usize % n];
                let lin = (0..2 * n).any(|a| self.linear[i * 2 * n + a] != 0.0 && active[a % n]);
                let q = &self.quadratic;
                let quad =
                    (q.row_start[i]..q.row_start[i + 1]).any(|e| q.idx[e].iter().all(|&k| on(k)));
                let c = &self.cubic;
                let cub =
                    (c.row_start[i]..c.row_start[i + 1]).any(|e| c.idx[e].iter().all(|&k| on(k)));
                if lin || quad || cub {
                    active[i] = true;
                    changed = true;
                }
            }
            if !changed {
                return active;
            }
        }
    }

    /// The same operators without the entries of rows or variables outside
    /// `active`: exact on states that vanish outside it (cheaper to contract).
    pub fn restricted(&self, active: &[bool]) -> Self {
        let n = self.modes;
        let on = |k: u16| active[k as usize % n];
        fn keep<const K: usize>(
            rows: &SparseRows<K>,
            active: &[bool],
            on: &dyn Fn(u16) -> bool,
        ) -> SparseRows<K> {
            let mut out = SparseRows::<K>::default();
            for (i, &a) in active.iter().enumerate() {
                out.row_start.push(out.coef.len());
                if !a {
                    continue;
                }
                for e in rows.row_start[i]..rows.row_start[i + 1] {
                    if rows.idx[e].iter().all(|&k| on(k)) {
                        out.idx.push(rows.idx[e]);
                        out.coef.push(rows.coef[e]);
                    }
                }
            }
            out.row_start.push(out.coef.len());
            out
        }
        let linear = (0..n * 2 * n)
            .map(|e| {
                if active[e / (2 * n)] && active[(e % (2 * n)) % n] {
                    self.linear[e]
                } else {
                    0.0
                }
            })
            .collect();
        Self {
            modes: n,
            linear,
            quadratic: keep(&self.quadratic, active, &on),
            cubic: keep(&self.cubic, active, &on),
        }
    }

    /// The same operators without the entries that hold a state variable
    /// `a` (of `2N`) with `keep[a] == false`: exact on states that vanish
    /// there (the condensed axisymmetric family has no velocity of its own).
    pub fn without_variables(&self, keep: &[bool]) -> Self {
        fn prune<const K: usize>(rows: &SparseRows<K>, keep: &[bool]) -> SparseRows<K> {
            let mut out = SparseRows::<K>::default();
            for i in 0..rows.row_start.len() - 1 {
                out.row_start.push(out.coef.len());
                for e in rows.row_start[i]..rows.row_start[i + 1] {
                    if rows.idx[e].iter().all(|&k| keep[k as usize]) {
                        out.idx.push(rows.idx[e]);
                        out.coef.push(rows.coef[e]);
                    }
                }
            }
            out.row_start.push(out.coef.len());
            out
        }
        let n2 = 2 * self.modes;
        Self {
            modes: self.modes,
            linear: (0..self.modes * n2)
                .map(|e| if keep[e % n2] { self.linear[e] } else { 0.0 })
                .collect(),
            quadratic: prune(&self.quadratic, keep),
            cubic: prune(&self.cubic, keep),
        }
    }

    /// Row `i` of [`Self::contract`] (nonlinear terms on).
    #[inline]
    pub fn contract_row(&self, i: usize, z: &[f64]) -> f64 {
        let n2 = 2 * self.modes;
        let row = &self.linear[i * n2..(i + 1) * n2];
        let acc: f64 = row.iter().zip(z).map(|(l, v)| l * v).sum();
        let acc = self.quadratic.accumulate_row(i, z, acc);
        self.cubic.accumulate_row(i, z, acc)
    }

    /// Generalized forces `Q_i = ∫∫ pa W_i Θ_i dA` at p∞ for the state z.
    pub fn forces(&self, z: &[f64], p_inf: f64, nonlinear: bool) -> Vec<f64> {
        let mut out = vec![0.0; self.modes];
        self.contract(z, nonlinear, &mut out);
        out.iter().map(|v| -p_inf * v).collect()
    }
}

/// The same `Q_i` by direct quadrature of the piston pressure (for tests):
/// `pa(x_g, θ_k)` from seed Eq. 16 on the axial rule × a uniform θ grid of
/// `8 n_max + 4` points, projected on each mode.
pub fn piston_forces_by_quadrature(
    basis: &[BasisMode],
    rule: &AxialRule,
    flow: &Flow,
    radius: f64,
    z: &[f64],
    p_inf: f64,
    nonlinear: bool,
) -> Vec<f64> {
    let n = basis.len();
    let (cx, ct, cw) = flow.linear_coefficients(radius);
    let (g, m, a) = (flow.gamma, flow.mach, flow.a_inf);
    let th = ThetaTable::new(basis);
    let k = th.values[0].len();
    let mut q = vec![0.0; n];
    for p in 0..rule.x.len() {
        for j in 0..k {
            let (mut w, mut wx, mut wt) = (0.0, 0.0, 0.0);
            for (b, mode) in basis.iter().enumerate() {
                let t = th.values[b][j];
                w += z[b] * mode.w[p] * t;
                wx += z[b] * mode.wx[p] * t;
                wt += z[n + b] * mode.w[p] * t;
            }
            let s = m * wx + wt / a;
            let lin = cx * wx + ct * wt / a + cw * w;
            let nl = if nonlinear {
                (g + 1.0) / 4.0 * s * s + (g + 1.0) / 12.0 * s * s * s
            } else {
                0.0
            };
            let pa = -g * p_inf * (lin + nl);
            for (b, mode) in basis.iter().enumerate() {
                q[b] += pa * mode.w[p] * th.values[b][j] * rule.weight[p] * radius * th.weight;
            }
        }
    }
    q
}
