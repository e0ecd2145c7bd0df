//! Piston-theory generalized forces by quadrature on (x, φ): the form of
//! [`super::tensors`] that the integrators contract at every stage.
//!
//! ```text
//! Q_i = −p∞ [ L_iα z_α + γ ∫∫ W_i Θ_i ((γ+1)/4 s² + (γ+1)/12 s³) dA ]      (seed Eq. 16, 19)
//! s(x, θ) = Σ_c S_c(x) Θ_c(θ),   S_c = Σ_{α ∈ c} z_α g_α,   g_j = M W'_j,  g_{N+j} = W_j / a∞
//! θ = φ / g  (g the gcd of the basis' wave numbers; Θ_c = cos d_c φ, sin d_c φ or 1, d_c ≤ d)
//! ∫₀^{2π} F dθ = (2π/K) Σ_k F(φ_k),  φ_k = 2πk/K,  K = 4d + 1   (exact: Θ_i s³ has degree ≤ 4d in φ)
//! ```
//!
//! The classes c are the distinct circumferential factors of the basis (cos nθ,
//! sin nθ, 1, cos 2nθ: four for the shipped bases). The rule's points come in
//! pairs ±φ_k (and φ_0 = 0), where `s(±φ_k) = E ± O` with E the sum over the
//! even classes and O over the odd (sin) ones, and the projections take
//! `f(φ_k) ± f(−φ_k)`: a state without sin nθ components (O = 0 to the bit)
//! gives the sin nθ rows exactly zero, as the tensors' selection rule does,
//! and without odd classes each pair costs one point (the rule folds onto
//! `k = 0..=2d`). The x-rule is the tensors' own
//! ([`super::modes::AxialRule`]), so the two forms are the same discrete
//! sums in another order: they agree to round-off
//! (`tests/nonlinear_forces.rs`). The linear term is the dense `L` of the
//! tensors.
//!
//! Cost per call: `(|vars| + |rows|) · P` multiply–adds for the harmonic
//! amplitudes S_c and the projections, and `3 C K' P` for the pointwise
//! pressure (P axial points, C classes, K' φ points). The seed's 24-mode basis
//! at n = 23 (P = 320, lead-reachable cos family: 18 modes, 36 variables,
//! C = 3, K' = 5): ~3e4 against 6.2e4 cubic and 4.5e3 quadratic tensor entries
//! of three indices each.

use super::modes::{AxialRule, BasisMode, Trig};
use super::rows::dot;
use super::tensors::{PistonTensors, linear_operator};
use crate::aero::Flow;
use faer::Mat;
use std::f64::consts::PI;

/// Axial points per block of the contraction (its scratch stays in L1).
const CHUNK: usize = 64;

/// The piston operators of one basis in quadrature form (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct PistonQuadrature {
    /// Modes N (state 2N).
    modes: usize,
    /// `L` (N × 2N, row-major), zero outside the active rows and variables.
    pub linear: Vec<f64>,
    /// Modes whose force is computed (the others read 0).
    rows: Vec<usize>,
    /// State entries (of 2N) that enter s; the others are taken as zero.
    vars: Vec<usize>,
    /// `L` on `rows × vars` (row-major, compact).
    lin: Vec<f64>,
    /// Class of each mode (index into `theta`).
    class_of: Vec<usize>,
    /// Entries of `rows` and of `vars` of each class.
    class_rows: Vec<Vec<usize>>,
    class_vars: Vec<Vec<usize>>,
    /// `theta[c][k] = Θ_c(φ_k)` at φ_k, k = 0..=2d (the point −φ_k is
    /// implied), the weights `w_k`, and which classes are odd (sin nθ).
    theta: Vec<Vec<f64>>,
    phi_weight: Vec<f64>,
    odd: Vec<bool>,
    /// `g_α(x_p)` of each entry of `vars`, `padded` values each (zero past P).
    g: Vec<f64>,
    /// `W_i(x_p) · weight_p · R` of each entry of `rows`, `padded` values each.
    a: Vec<f64>,
    /// Axial points P, rounded up to whole chunks.
    padded: usize,
    /// `γ(γ+1)/4`, `γ(γ+1)/12`.
    c2: f64,
    c3: f64,
    /// The basis' circumferential factors, for [`Self::reachable_from`].
    factors: Vec<(usize, Trig)>,
    /// Per basis mode: `W_i w R`, `g_j` and `g_{N+j}` (`padded` values each).
    source: Vec<[Vec<f64>; 3]>,
    gcd: usize,
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

impl PistonQuadrature {
    /// Builds the operators of `basis` on `rule`, every mode active.
    pub fn new(basis: &[BasisMode], rule: &AxialRule, flow: &Flow, radius: f64) -> Self {
        let n = basis.len();
        let (g, m, a_inf) = (flow.gamma, flow.mach, flow.a_inf);
        let padded = rule.x.len().div_ceil(CHUNK) * CHUNK;
        let pad = |v: Vec<f64>| {
            let mut v = v;
            v.resize(padded, 0.0);
            v
        };
        let source: Vec<[Vec<f64>; 3]> = basis
            .iter()
            .map(|b| {
                [
                    pad(b
                        .w
                        .iter()
                        .zip(&rule.weight)
                        .map(|(w, q)| w * q * radius)
                        .collect()),
                    pad(b.wx.iter().map(|v| m * v).collect()),
                    pad(b.w.iter().map(|v| v / a_inf).collect()),
                ]
            })
            .collect();
        let factors: Vec<(usize, Trig)> = basis.iter().map(|b| (b.n, b.trig)).collect();
        let gcd = factors.iter().fold(0, |acc, &(k, _)| gcd(acc, k)).max(1);
        let mut out = Self {
            modes: n,
            linear: linear_operator(basis, rule, flow, radius),
            rows: Vec::new(),
            vars: Vec::new(),
            lin: Vec::new(),
            class_of: Vec::new(),
            class_rows: Vec::new(),
            class_vars: Vec::new(),
            theta: Vec::new(),
            phi_weight: Vec::new(),
            odd: Vec::new(),
            g: Vec::new(),
            a: Vec::new(),
            padded,
            c2: g * (g + 1.0) / 4.0,
            c3: g * (g + 1.0) / 12.0,
            factors,
            source,
            gcd,
        };
        out.select(&vec![true; n], &vec![true; 2 * n]);
        out
    }

    /// Modes N.
    pub fn modes(&self) -> usize {
        self.modes
    }

    /// Rebuilds the active rows and variables, the classes and the φ rule.
    fn select(&mut self, rows: &[bool], vars: &[bool]) {
        let n = self.modes;
        let p = self.padded;
        self.rows = (0..n).filter(|&i| rows[i]).collect();
        self.vars = (0..2 * n).filter(|&v| vars[v]).collect();
        let used: Vec<usize> = (0..n)
            .filter(|&i| rows[i] || vars[i] || vars[n + i])
            .collect();
        // Classes: the distinct factors among the modes in use.
        let mut classes: Vec<(usize, Trig)> = Vec::new();
        self.class_of = vec![usize::MAX; n];
        for &i in &used {
            let f = self.factor(i);
            let c = classes.iter().position(|&x| x == f).unwrap_or_else(|| {
                classes.push(f);
                classes.len() - 1
            });
            self.class_of[i] = c;
        }
        let d = classes
            .iter()
            .map(|&(k, _)| k / self.gcd)
            .max()
            .unwrap_or(0);
        // φ_j and −φ_j (j = 1..=2d) as pairs: the even and odd classes
        // separate exactly (module docs).
        let h = 2.0 * PI / (4 * d + 1) as f64;
        let (phis, weights): (Vec<f64>, Vec<f64>) = (0..=2 * d).map(|j| (j as f64 * h, h)).unzip();
        self.odd = classes.iter().map(|&(_, t)| t == Trig::Sin).collect();
        self.theta = classes
            .iter()
            .map(|&(kk, t)| {
                let dd = (kk / self.gcd) as f64;
                phis.iter()
                    .map(|&phi| match t {
                        Trig::Cos => (dd * phi).cos(),
                        Trig::Sin => (dd * phi).sin(),
                    })
                    .collect()
            })
            .collect();
        self.phi_weight = weights;
        self.g = self
            .vars
            .iter()
            .flat_map(|&v| self.source[v % n][1 + v / n].iter().copied())
            .collect();
        self.a = self
            .rows
            .iter()
            .flat_map(|&i| self.source[i][0].iter().copied())
            .collect();
        debug_assert_eq!(self.g.len(), self.vars.len() * p);
        for i in 0..n {
            for v in 0..2 * n {
                if !(rows[i] && vars[v]) {
                    self.linear[i * 2 * n + v] = 0.0;
                }
            }
        }
        self.lin = self
            .rows
            .iter()
            .flat_map(|&i| self.vars.iter().map(move |&v| (i, v)))
            .map(|(i, v)| self.linear[i * 2 * n + v])
            .collect();
        let nc = self.theta.len();
        self.class_rows = (0..nc)
            .map(|c| {
                (0..self.rows.len())
                    .filter(|&r| self.class_of[self.rows[r]] == c)
                    .collect()
            })
            .collect();
        self.class_vars = (0..nc)
            .map(|c| {
                (0..self.vars.len())
                    .filter(|&e| self.class_of[self.vars[e] % n] == c)
                    .collect()
            })
            .collect();
    }

    /// `(n, trig)` of mode i, with n = 0 always `Cos` (the constant).
    fn factor(&self, i: usize) -> (usize, Trig) {
        let (k, t) = self.factors[i];
        if k == 0 { (0, Trig::Cos) } else { (k, t) }
    }

    /// `∫₀^{2π} Π Θ dθ` of the factors of `modes` (exact; round-off zeros
    /// snapped to 0, as the tensors snap theirs).
    fn theta_integral(&self, modes: &[usize]) -> f64 {
        let d: usize = modes.iter().map(|&i| self.factor(i).0 / self.gcd).sum();
        let k = d + 1;
        let h = 2.0 * PI / k as f64;
        let v: f64 = (0..k)
            .map(|j| {
                modes
                    .iter()
                    .map(|&i| {
                        let (kk, t) = self.factor(i);
                        let x = (kk / self.gcd) as f64 * j as f64 * h;
                        match t {
                            Trig::Cos => x.cos(),
                            Trig::Sin => x.sin(),
                        }
                    })
                    .product::<f64>()
            })
            .sum::<f64>()
            * h;
        if v.abs() < 1e-12 { 0.0 } else { v }
    }

    /// The smallest superset of `active` closed under the operators: a mode
    /// joins when its linear row has an active entry, or the θ-integral of
    /// its factor with two or three active factors is nonzero (the rule by
    /// which the tensors store their entries). The others stay exactly zero.
    pub fn reachable_from(&self, mut active: Vec<bool>) -> Vec<bool> {
        let n = self.modes;
        loop {
            let on: Vec<usize> = (0..n).filter(|&i| active[i]).collect();
            let mut changed = false;
            for i in 0..n {
                if active[i] {
                    continue;
                }
                let lin = (0..2 * n).any(|v| self.linear[i * 2 * n + v] != 0.0 && active[v % n]);
                let quad = || {
                    on.iter().enumerate().any(|(x, &a)| {
                        on[x..]
                            .iter()
                            .any(|&b| self.theta_integral(&[i, a, b]) != 0.0)
                    })
                };
                let cub = || {
                    on.iter().enumerate().any(|(x, &a)| {
                        on[x..].iter().enumerate().any(|(y, &b)| {
                            on[x + y..]
                                .iter()
                                .any(|&c| self.theta_integral(&[i, a, b, c]) != 0.0)
                        })
                    })
                };
                if lin || quad() || cub() {
                    active[i] = true;
                    changed = true;
                }
            }
            if !changed {
                return active;
            }
        }
    }

    /// [`Self::reachable_from`] the one mode `start`.
    pub fn reachable(&self, start: usize) -> Vec<bool> {
        let mut active = vec![false; self.modes];
        active[start] = true;
        self.reachable_from(active)
    }

    /// The same operators on the rows and variables of the modes in
    /// `active` only: exact on states that vanish outside it.
    pub fn restricted(&self, active: &[bool]) -> Self {
        let n = self.modes;
        let rows: Vec<bool> = (0..n)
            .map(|i| active[i] && self.rows.contains(&i))
            .collect();
        let vars: Vec<bool> = (0..2 * n)
            .map(|v| active[v % n] && self.vars.contains(&v))
            .collect();
        let mut out = self.clone();
        out.select(&rows, &vars);
        out
    }

    /// The same operators without the state variables `v` (of 2N) with
    /// `keep[v] == false`: exact on states that vanish there (the condensed
    /// axisymmetric family has no velocity of its own).
    pub fn without_variables(&self, keep: &[bool]) -> Self {
        let n = self.modes;
        let rows: Vec<bool> = (0..n).map(|i| self.rows.contains(&i)).collect();
        let vars: Vec<bool> = (0..2 * n)
            .map(|v| keep[v] && self.vars.contains(&v))
            .collect();
        let mut out = self.clone();
        out.select(&rows, &vars);
        out
    }

    /// Entries `(quadratic, cubic)` the sparse tensors would store for the
    /// active rows and variables (their θ selection rule, counted by class).
    pub fn tensor_entries(&self) -> (usize, usize) {
        let n = self.modes;
        let nc = self.theta.len();
        let cls = |v: usize| self.class_of[v % n];
        let mut cache = std::collections::HashMap::new();
        let mut nonzero = |key: Vec<usize>| {
            *cache.entry(key.clone()).or_insert_with(|| {
                let modes: Vec<usize> = key
                    .iter()
                    .map(|&c| {
                        (0..n)
                            .find(|&i| self.class_of[i] == c)
                            .expect("class in use")
                    })
                    .collect();
                self.theta_integral(&modes) != 0.0
            })
        };
        let mut entries = (0, 0);
        let nv = self.vars.len();
        for (c, rows) in self.class_rows.iter().enumerate().take(nc) {
            let (mut q, mut t) = (0, 0);
            for a in 0..nv {
                for b in a..nv {
                    let (ca, cb) = (cls(self.vars[a]), cls(self.vars[b]));
                    q += nonzero(vec![c, ca, cb]) as usize;
                    for g in b..nv {
                        t += nonzero(vec![c, ca, cb, cls(self.vars[g])]) as usize;
                    }
                }
            }
            entries.0 += q * rows.len();
            entries.1 += t * rows.len();
        }
        entries
    }

    /// Multiply–add units of one [`Self::contract`] (nonlinear terms on).
    fn cost(&self) -> usize {
        let (nc, k) = (self.theta.len(), self.phi_weight.len());
        self.padded * (self.vars.len() + self.rows.len() + 3 * nc * k + 3 * k)
    }

    /// `Σ L_iα z_α + [γ ∫∫ W_i Θ_i ((γ+1)/4 s² + (γ+1)/12 s³) dA]` (the
    /// bracket only when `nonlinear`) into `out` (N entries): `Q = −p∞ · out`.
    pub fn contract(&self, z: &[f64], nonlinear: bool, out: &mut [f64]) {
        let nv = self.vars.len();
        let zc: Vec<f64> = self.vars.iter().map(|&v| z[v]).collect();
        out[..self.modes].iter_mut().for_each(|o| *o = 0.0);
        for (r, &i) in self.rows.iter().enumerate() {
            out[i] = dot::<false>(&self.lin[r * nv..(r + 1) * nv], &zc);
        }
        if nonlinear {
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2, the one target feature of the callee.
                    unsafe { self.add_nonlinear_avx2(&zc, out) };
                    return;
                }
            }
            crate::linalg::simd_state::settle();
            self.add_nonlinear::<false>(&zc, out);
        }
    }

    /// [`Self::add_nonlinear`] compiled for AVX2: the same operations in the
    /// same order and no FMA (the same numbers to the bit), four wide.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn add_nonlinear_avx2(&self, zc: &[f64], out: &mut [f64]) {
        self.add_nonlinear::<true>(zc, out)
    }

    /// The nonlinear bracket of [`Self::contract`] added into `out`, from
    /// the values `zc` of `vars`.
    #[inline(always)]
    fn add_nonlinear<const AVX: bool>(&self, zc: &[f64], out: &mut [f64]) {
        let nc = self.theta.len();
        let mut s = vec![0.0; nc * CHUNK];
        let mut f = vec![0.0; nc * CHUNK];
        for start in (0..self.padded).step_by(CHUNK) {
            self.amplitudes(zc, start, &mut s);
            f.iter_mut().for_each(|v| *v = 0.0);
            for (k, &wk) in self.phi_weight.iter().enumerate() {
                let (mut fp, mut fm) = ([0.0; CHUNK], [0.0; CHUNK]);
                let paired = self.split(&s, k, &mut fp, &mut fm);
                for v in fp.iter_mut() {
                    *v = wk * *v * *v * (self.c2 + self.c3 * *v);
                }
                if paired {
                    for v in fm.iter_mut() {
                        *v = wk * *v * *v * (self.c2 + self.c3 * *v);
                    }
                }
                self.project(k, paired, &fp, &fm, &mut f);
            }
            for (c, rows) in self.class_rows.iter().enumerate() {
                let fc = &f[c * CHUNK..(c + 1) * CHUNK];
                for &r in rows {
                    let a = &self.a[r * self.padded + start..][..CHUNK];
                    out[self.rows[r]] += dot::<AVX>(a, fc);
                }
            }
        }
    }

    /// `s(φ_k)` into `sp` and, when the point pairs with `−φ_k` and odd
    /// classes are in use, `s(−φ_k)` into `sm` (returns whether it did):
    /// `s(±φ_k) = E ± O`, E and O the sums over the even and odd classes.
    #[inline(always)]
    fn split(&self, s: &[f64], k: usize, sp: &mut [f64; CHUNK], sm: &mut [f64; CHUNK]) -> bool {
        let paired = k > 0 && self.odd.iter().any(|&o| o);
        for (c, th) in self.theta.iter().enumerate() {
            let t = th[k];
            let dst = if self.odd[c] { &mut *sm } else { &mut *sp };
            if self.odd[c] && !paired {
                continue; // sin(0) = 0
            }
            for (o, v) in dst.iter_mut().zip(&s[c * CHUNK..(c + 1) * CHUNK]) {
                *o += t * v;
            }
        }
        if paired {
            for (e, o) in sp.iter_mut().zip(sm.iter_mut()) {
                let (a, b) = (*e, *o);
                *e = a + b;
                *o = a - b;
            }
        }
        paired
    }

    /// `F_c += Θ_c(φ_k) f(φ_k) + Θ_c(−φ_k) f(−φ_k)` (the one point φ_0 = 0
    /// alone) of the pointwise values `fp`, `fm` of [`Self::split`].
    #[inline(always)]
    fn project(&self, k: usize, paired: bool, fp: &[f64; CHUNK], fm: &[f64; CHUNK], f: &mut [f64]) {
        for (c, th) in self.theta.iter().enumerate() {
            let blk = &mut f[c * CHUNK..(c + 1) * CHUNK];
            Self::add_pair(blk, th[k], k, paired, self.odd[c], fp, fm);
        }
    }

    /// `blk += t (fp ± fm)` (− for an odd factor), `t (fp + fp)` when the
    /// point has no odd classes to pair with, `t fp` at φ_0 (where an odd
    /// factor vanishes).
    #[inline(always)]
    fn add_pair(
        blk: &mut [f64],
        t: f64,
        k: usize,
        paired: bool,
        odd: bool,
        fp: &[f64; CHUNK],
        fm: &[f64; CHUNK],
    ) {
        if k == 0 {
            if !odd {
                for (o, v) in blk.iter_mut().zip(fp) {
                    *o += t * v;
                }
            }
        } else if !paired {
            for (o, v) in blk.iter_mut().zip(fp) {
                *o += t * (v + v);
            }
        } else if odd {
            for ((o, v), w) in blk.iter_mut().zip(fp).zip(fm) {
                *o += t * (v - w);
            }
        } else {
            for ((o, v), w) in blk.iter_mut().zip(fp).zip(fm) {
                *o += t * (v + w);
            }
        }
    }

    /// `S_c(x_p)` of the chunk of points from `start` into `s` (classes × CHUNK),
    /// eight points at a time held in registers over the class' variables.
    #[inline(always)]
    fn amplitudes(&self, zc: &[f64], start: usize, s: &mut [f64]) {
        for (c, vars) in self.class_vars.iter().enumerate() {
            for b in (0..CHUNK).step_by(8) {
                let mut acc = [0.0; 8];
                for &e in vars {
                    let zz = zc[e];
                    let g = &self.g[e * self.padded + start + b..][..8];
                    for l in 0..8 {
                        acc[l] += zz * g[l];
                    }
                }
                s[c * CHUNK + b..c * CHUNK + b + 8].copy_from_slice(&acc);
            }
        }
    }

    /// `∂/∂z` of [`Self::contract`] (nonlinear terms on) for the modes
    /// `rows` (N × 2N; the rows not asked for and the inactive ones are 0):
    ///
    /// ```text
    /// J_iα = L_iα + Σ_p A_i(x_p) g_α(x_p) D_{c(i) c(α)}(x_p),   D_cc' = Σ_k w_k Θ_c Θ_c' f'(s),  f' = 2 c2 s + 3 c3 s²
    /// ```
    ///
    /// one matrix product `Aᵀ (G ∘ D)` per pair of classes.
    pub fn jacobian(&self, z: &[f64], rows: &[usize]) -> Mat<f64> {
        let n = self.modes;
        let (nc, pp) = (self.theta.len(), self.padded);
        let mut j = Mat::<f64>::zeros(n, 2 * n);
        let zc: Vec<f64> = self.vars.iter().map(|&v| z[v]).collect();
        for (r, &i) in self.rows.iter().enumerate() {
            if rows.contains(&i) {
                for (e, &v) in self.vars.iter().enumerate() {
                    j[(i, v)] = self.lin[r * self.vars.len() + e];
                }
            }
        }
        let mut d = vec![0.0; nc * nc * pp];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, the one target feature of the callee.
                unsafe { self.slope_products_avx2(&zc, &mut d) };
            } else {
                crate::linalg::simd_state::settle();
                self.slope_products(&zc, &mut d);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.slope_products(&zc, &mut d);
        // G ∘ D of one class pair, column-major (P × the class' variables),
        // written by one streamed loop per column into a buffer kept for
        // the call (a `Mat::from_fn` per pair cost more than the products).
        let widest = self.class_vars.iter().map(Vec::len).max().unwrap_or(0);
        let mut gd = vec![0.0; pp * widest];
        let mut a_copy = Vec::new();
        for (ci, crows) in self.class_rows.iter().enumerate() {
            let crows: Vec<usize> = crows
                .iter()
                .copied()
                .filter(|&r| rows.contains(&self.rows[r]))
                .collect();
            if crows.is_empty() {
                continue;
            }
            // A of the class' rows (P × rows): `a` itself where they are
            // consecutive (each row's P values are contiguous), else gathered.
            let first = crows[0];
            let a = if crows.iter().enumerate().all(|(k, &r)| r == first + k) {
                faer::MatRef::from_column_major_slice(
                    &self.a[first * pp..(first + crows.len()) * pp],
                    pp,
                    crows.len(),
                )
            } else {
                a_copy.clear();
                a_copy.extend(
                    crows
                        .iter()
                        .flat_map(|&r| self.a[r * pp..(r + 1) * pp].iter().copied()),
                );
                faer::MatRef::from_column_major_slice(&a_copy, pp, crows.len())
            };
            for (ce, cvars) in self.class_vars.iter().enumerate() {
                if cvars.is_empty() {
                    continue;
                }
                let (lo, hi) = (ci.min(ce), ci.max(ce));
                let dd = &d[(lo * nc + hi) * pp..(lo * nc + hi + 1) * pp];
                for (k, &e) in cvars.iter().enumerate() {
                    let g = &self.g[e * pp..(e + 1) * pp];
                    for ((o, g), d) in gd[k * pp..(k + 1) * pp].iter_mut().zip(g).zip(dd) {
                        *o = g * d;
                    }
                }
                let h =
                    faer::MatRef::from_column_major_slice(&gd[..pp * cvars.len()], pp, cvars.len());
                let mut blk = Mat::<f64>::zeros(crows.len(), cvars.len());
                faer::linalg::matmul::matmul(
                    blk.as_mut(),
                    faer::Accum::Replace,
                    a.transpose(),
                    h,
                    1.0,
                    faer::Par::Seq,
                );
                for (x, &r) in crows.iter().enumerate() {
                    for (y, &e) in cvars.iter().enumerate() {
                        j[(self.rows[r], self.vars[e])] += blk[(x, y)];
                    }
                }
            }
        }
        crate::linalg::simd_state::settle();
        j
    }

    /// [`Self::slope_products`] compiled for AVX2 (as [`Self::add_nonlinear_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn slope_products_avx2(&self, zc: &[f64], d: &mut [f64]) {
        self.slope_products(zc, d)
    }

    /// `D_cc'(x_p)` (c ≤ c', block `c·C + c'` of `padded` values) of
    /// [`Self::jacobian`].
    #[inline(always)]
    fn slope_products(&self, zc: &[f64], d: &mut [f64]) {
        let (nc, pp) = (self.theta.len(), self.padded);
        let mut s = vec![0.0; nc * CHUNK];
        for start in (0..pp).step_by(CHUNK) {
            self.amplitudes(zc, start, &mut s);
            for (k, &wk) in self.phi_weight.iter().enumerate() {
                let (mut gp, mut gm) = ([0.0; CHUNK], [0.0; CHUNK]);
                let paired = self.split(&s, k, &mut gp, &mut gm);
                for v in gp.iter_mut() {
                    *v = wk * *v * (2.0 * self.c2 + 3.0 * self.c3 * *v);
                }
                if paired {
                    for v in gm.iter_mut() {
                        *v = wk * *v * (2.0 * self.c2 + 3.0 * self.c3 * *v);
                    }
                }
                for c in 0..nc {
                    for c2 in c..nc {
                        let t = self.theta[c][k] * self.theta[c2][k];
                        let blk = &mut d[(c * nc + c2) * pp + start..][..CHUNK];
                        Self::add_pair(blk, t, k, paired, self.odd[c] != self.odd[c2], &gp, &gm);
                    }
                }
            }
        }
    }

    /// Generalized forces `Q_i = ∫∫ pa W_i Θ_i dA` at p∞ for the state z.
    pub fn forces(&self, z: &[f64], p_inf: f64, nonlinear: bool) -> Vec<f64> {
        let mut out = vec![0.0; self.modes];
        self.contract(z, nonlinear, &mut out);
        out.iter().map(|v| -p_inf * v).collect()
    }
}

/// The piston operators in the form that costs least for the basis at hand:
/// [`PistonQuadrature`] for most, the sparse [`PistonTensors`] for small
/// bases on fine meshes (the quadrature's cost grows with the axial points,
/// the tensors' with the fourth power of the modes).
///
/// ```text
/// tensors:     8 · (quadratic + cubic entries)        (gathered scalar products, measured ~10× a streamed unit)
/// quadrature:  P (|vars| + |rows| + 3 C K' + 3 K')   (streamed multiply–adds)
/// ```
///
/// Measured (one core): the 24-mode basis of seed Fig. 3 at n = 23 (lead
/// operators, 6.2e4 cubic entries): tensors 84 µs, quadrature 5 µs; 7 modes
/// of cos nθ, cos 2nθ and n = 0 on 40 elements (2e3 entries, P = 640):
/// the tensors are the cheaper.
#[derive(Debug, Clone, PartialEq)]
pub struct PistonForces {
    quadrature: PistonQuadrature,
    /// The tensors, when they are the cheaper form.
    tensors: Option<PistonTensors>,
}

/// Cost of one gathered tensor entry in streamed multiply–add units.
const TENSOR_ENTRY_COST: usize = 8;

impl PistonForces {
    /// The operators of `basis` on `rule`, every mode active.
    pub fn new(basis: &[BasisMode], rule: &AxialRule, flow: &Flow, radius: f64) -> Self {
        let quadrature = PistonQuadrature::new(basis, rule, flow, radius);
        let tensors = Self::tensors_cheaper(&quadrature)
            .then(|| PistonTensors::new(basis, rule, flow, radius));
        Self {
            quadrature,
            tensors,
        }
    }

    fn tensors_cheaper(q: &PistonQuadrature) -> bool {
        let (a, b) = q.tensor_entries();
        TENSOR_ENTRY_COST * (a + b) < q.cost()
    }

    /// Which form contracts: `"quadrature"` or `"tensors"`.
    pub fn form(&self) -> &'static str {
        if self.tensors.is_some() {
            "tensors"
        } else {
            "quadrature"
        }
    }

    /// The quadrature form (always built: it answers the selection rules).
    pub fn quadrature(&self) -> &PistonQuadrature {
        &self.quadrature
    }

    /// `L` (N × 2N, row-major).
    pub fn linear(&self) -> &[f64] {
        &self.quadrature.linear
    }

    /// [`PistonQuadrature::reachable_from`].
    pub fn reachable_from(&self, active: Vec<bool>) -> Vec<bool> {
        self.quadrature.reachable_from(active)
    }

    /// [`PistonQuadrature::reachable`].
    pub fn reachable(&self, start: usize) -> Vec<bool> {
        self.quadrature.reachable(start)
    }

    /// Both forms restricted to the modes in `active` ([`PistonQuadrature::restricted`]).
    pub fn restricted(&self, active: &[bool]) -> Self {
        Self::reduced(
            self.quadrature.restricted(active),
            self.tensors.as_ref().map(|t| t.restricted(active)),
        )
    }

    /// Both forms without the variables `keep[v] == false`
    /// ([`PistonQuadrature::without_variables`]).
    pub fn without_variables(&self, keep: &[bool]) -> Self {
        Self::reduced(
            self.quadrature.without_variables(keep),
            self.tensors.as_ref().map(|t| t.without_variables(keep)),
        )
    }

    fn reduced(quadrature: PistonQuadrature, tensors: Option<PistonTensors>) -> Self {
        let tensors = tensors.filter(|_| Self::tensors_cheaper(&quadrature));
        Self {
            quadrature,
            tensors,
        }
    }

    /// [`PistonQuadrature::contract`], by the cheaper form.
    #[inline]
    pub fn contract(&self, z: &[f64], nonlinear: bool, out: &mut [f64]) {
        match &self.tensors {
            Some(t) => t.contract(z, nonlinear, out),
            None => self.quadrature.contract(z, nonlinear, out),
        }
    }

    /// [`PistonQuadrature::jacobian`], by the cheaper form.
    pub fn jacobian(&self, z: &[f64], rows: &[usize]) -> Mat<f64> {
        let Some(t) = &self.tensors else {
            return self.quadrature.jacobian(z, rows);
        };
        let n = t.modes;
        let mut j = Mat::<f64>::zeros(n, 2 * n);
        let mut row = vec![0.0; 2 * n];
        for &i in rows {
            row.copy_from_slice(&t.linear[i * 2 * n..(i + 1) * 2 * n]);
            t.quadratic.add_row_gradient(i, z, 1.0, &mut row);
            t.cubic.add_row_gradient(i, z, 1.0, &mut row);
            for (c, v) in row.iter().enumerate() {
                j[(i, c)] = *v;
            }
        }
        j
    }

    /// Generalized forces `Q_i = ∫∫ pa W_i Θ_i dA` at p∞ for the state z.
    pub fn forces(&self, z: &[f64], p_inf: f64, nonlinear: bool) -> Vec<f64> {
        let mut out = vec![0.0; self.quadrature.modes()];
        self.contract(z, nonlinear, &mut out);
        out.iter().map(|v| -p_inf * v).collect()
    }
}
