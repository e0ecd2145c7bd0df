//! Linear vibration of a simply supported cylinder with a stress-free initial
//! radial imperfection w₀, Donnell's strains, a Galerkin model written apart
//! from the kernel's modal tensors: the split of the double (cos nθ, sin nθ)
//! pair and the frequency shifts of the imperfect shell.
//!
//! ```text
//! w = Σ q_i X_i(ξ) T_i(θ),  X = sin mξ, T ∈ {cos pθ, sin pθ},  ξ = πx/L      (w positive outward)
//! w₀ = Σ_s A_s X_s T_s                                                       (stress-free shape)
//! ε_x = u,x + w,x w₀,x       ε_θ = (v,θ + w)/R + w,θ w₀,θ/R²       γ = u,θ/R + v,x + (w,x w₀,θ + w₀,x w,θ)/R
//! U₂ = C/2 ∫∫ [ε_x² + ε_θ² + 2ν ε_x ε_θ + (1 − ν)/2 γ²] dA + D/2 ∫∫ [κ_x² + κ_θ² + 2ν κ_x κ_θ + (1 − ν)/2 (2κ_xθ)²] dA
//! ```
//!
//! (the terms of the strain that are quadratic in the displacement and its
//! pairing with w₀ are left out: U₂ is the exact quadratic part in (u, v, w)
//! of the imperfect shell's energy about the stress-free state; Amabili 2008
//! §1.3). Bending, [`Bending::Donnell`]: κ_x = −w,xx, κ_θ = −w,θθ/R²,
//! 2κ_xθ = −2w,xθ/R; [`Bending::Sanders`] adds the in-plane displacements of
//! Sanders' curvatures (κ_θ gains v,θ/R², 2κ_xθ gains (−u,θ/(2R) + (3/2) v,x)/R),
//! the bending energy of the kernel's finite element, so that the in-plane
//! relaxation below can be done in either theory.
//!
//! In-plane field: for each harmonic p and parity a series
//!
//! ```text
//! U ∈ span{ cos jξ (j = 0..J; j ≥ 1 for p = 0), ξ², (π − ξ)² }
//! V ∈ span{ sin jξ (j = 1..J), ξ (π − ξ)², ξ² (π − ξ) }                (V = 0 at the ends)
//! ```
//!
//! (the end conditions of [`super::donnell_inplane`]: v = 0 pointwise, N_x = 0
//! naturally; u = U cos pθ, v = V sin pθ for the cos parity and the same
//! rotated by π/(2p) for the sin parity; p = 0 has u = U(x) for the cos parity
//! and the torsion v = V(x) for the sin one). The quadratic form of z = (q, a)
//! is condensed exactly in a (the in-plane field is quasi-static):
//!
//! ```text
//! K = K_qq − K_qa K_aa⁻¹ K_aq,   M_ij = ρ h ∫∫ w_i w_j dA,   ω² = eig(K, M)
//! ```
//!
//! (`ImperfectOptions::inplane_inertia` condenses at a given ω² instead,
//! `K_aa − ω² M_aa`: the in-plane part of a mode's eigenvector.)
//! w₀ enters only the strains of w, so K_aa does not depend on it and K is
//! exactly a quadratic polynomial in the amplitudes. The strains are split
//! into θ harmonics by the product-to-sum formulas; the x integrals are
//! Gauss–Legendre (exact to round-off for these trigonometric and polynomial
//! integrands at the node counts used), the θ integrals exact (π, or 2π for
//! p = 0). Nothing of the kernel is used.
//!
//! A closed form for the first order (Donnell, one half-wave, w₀ = A sin ξ cos 2nθ,
//! the mode's in-plane field its static field, the Airy state
//! F = −Φ sin ξ cos nθ, Φ = E h λ²/(R (λ² + k²)²), λ = π/L, k = n/R):
//!
//! ```text
//! K_cc − K_ss = 2 ∫∫ N(w_c)·b_c − 2 ∫∫ N(w_s)·b_s = ∓ 8 E h A L k² λ⁴/(λ² + k²)²
//! ```
//!
//! (the N_x B_x, N_θ B_θ and N_xθ B_xθ terms contribute 1/3, 4/3 and 1/3 of
//! the 2 per mode: the hoop term rests on the mode's residual hoop stress
//! N_θ = −λ² F, which is why the in-plane theory of the mode matters).

use std::collections::BTreeMap;
use std::f64::consts::PI;

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::donnell_backbone::{DonnellError, DonnellShell};
use super::donnell_inplane::gauss_legendre;
pub use super::donnell_trig::Wave;

/// One radial trial function `sin mξ · (cos | sin) pθ` (p = 0: cos).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RadialMode {
    pub m: u32,
    pub p: u32,
    pub trig: Wave,
}

impl RadialMode {
    pub fn new(m: u32, p: u32, trig: Wave) -> Self {
        let trig = if p == 0 { Wave::Cos } else { trig };
        Self { m, p, trig }
    }
}

/// One shape of the imperfection: `w₀ += amplitude · sin mξ · T(pθ)` (a length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImperfectionShape {
    pub mode: RadialMode,
    pub amplitude: f64,
}

/// The curvatures of the bending energy (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bending {
    /// Shallow shell: curvatures of w only; the in-plane field relaxes the
    /// membrane energy alone (Donnell's stress-function state).
    Donnell,
    /// Sanders' curvatures, with u and v (the kernel's finite element).
    Sanders,
}

/// Options of the reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImperfectOptions {
    /// J of the in-plane series.
    pub terms: usize,
    pub bending: Bending,
    /// ω² at which the in-plane field is condensed dynamically,
    /// `K_aa − ω² M_aa` (`M_aa = ρh ∫∫ (u_a u_b + v_a v_b) dA`): the in-plane
    /// part of the eigenvector of a mode of frequency ω, as the kernel's finite
    /// element modes carry it. `None`: quasi-static (no in-plane inertia).
    pub inplane_inertia: Option<f64>,
}

impl Default for ImperfectOptions {
    fn default() -> Self {
        Self {
            terms: 48,
            bending: Bending::Donnell,
            inplane_inertia: None,
        }
    }
}

/// Parity of a θ block: cos (ε_x, ε_θ ∝ cos pθ, γ ∝ sin pθ) or sin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Parity {
    Cos,
    Sin,
}

/// Block (p, parity); fields are stored in the frame of the cos parity (the
/// sin parity of p ≥ 1 rotated by π/(2p)), except p = 0 sin (torsion, γ ∝ 1).
type Block = (u32, Parity);

/// `(ε_x, ε_θ, γ, κ_x, κ_θ, 2κ_xθ, u, v)` at the x nodes.
type Comps = [Vec<f64>; 8];

/// A field: its components per θ block.
type Field = BTreeMap<Block, Comps>;

/// The linear model of the imperfect shell: condensed stiffness and mass.
#[derive(Debug, Clone)]
pub struct ImperfectLinear {
    pub modes: Vec<RadialMode>,
    /// K (N × N, row-major), the in-plane field condensed.
    pub stiffness: Vec<f64>,
    /// M (diagonal: the trial functions are orthogonal).
    pub mass: Vec<f64>,
}

impl ImperfectLinear {
    pub fn k(&self, i: usize, j: usize) -> f64 {
        self.stiffness[i * self.modes.len() + j]
    }

    /// Index of `mode` in the basis.
    pub fn index(&self, mode: RadialMode) -> Option<usize> {
        self.modes.iter().position(|m| *m == mode)
    }

    /// Natural frequencies (rad/s, ascending): `√eig(M^{-½} K M^{-½})`.
    pub fn frequencies(&self) -> Result<Vec<f64>, DonnellError> {
        let n = self.modes.len();
        let s = Mat::<f64>::from_fn(n, n, |i, j| {
            0.5 * (self.k(i, j) + self.k(j, i)) / (self.mass[i] * self.mass[j]).sqrt()
        });
        let evd =
            s.self_adjoint_eigen(faer::Side::Lower)
                .map_err(|e| DonnellError::InvalidBasis {
                    reason: format!("eigen decomposition failed: {e:?}"),
                })?;
        Ok(evd
            .S()
            .column_vector()
            .iter()
            .map(|&l| l.max(0.0).sqrt())
            .collect())
    }
}

/// A θ function `c · T(kθ)` with a signed k.
#[derive(Debug, Clone, Copy)]
struct Theta {
    wave: Wave,
    k: i64,
    c: f64,
}

fn theta(t: Wave, p: u32) -> Theta {
    Theta {
        wave: t,
        k: p as i64,
        c: 1.0,
    }
}

/// d/dθ.
fn d_theta(f: Theta) -> Theta {
    match f.wave {
        Wave::Cos => Theta {
            wave: Wave::Sin,
            k: f.k,
            c: -f.c * f.k as f64,
        },
        Wave::Sin => Theta {
            wave: Wave::Cos,
            k: f.k,
            c: f.c * f.k as f64,
        },
    }
}

/// `a · b` by the product-to-sum formulas, indices normalised (k ≥ 0, no sin 0).
fn product(a: Theta, b: Theta) -> Vec<Theta> {
    use Wave::*;
    let (i, k, c) = (a.k, b.k, a.c * b.c);
    let terms = match (a.wave, b.wave) {
        (Cos, Cos) => [(i - k, Cos, 0.5), (i + k, Cos, 0.5)],
        (Sin, Sin) => [(i - k, Cos, 0.5), (i + k, Cos, -0.5)],
        (Sin, Cos) => [(i + k, Sin, 0.5), (i - k, Sin, 0.5)],
        (Cos, Sin) => [(i + k, Sin, 0.5), (i - k, Sin, -0.5)],
    };
    terms
        .into_iter()
        .filter_map(|(idx, w, f)| {
            let (idx, f) = match (w, idx.signum()) {
                (Sin, 0) => return None,
                (Sin, -1) => (-idx, -f),
                (_, -1) => (-idx, f),
                _ => (idx, f),
            };
            Some(Theta {
                wave: w,
                k: idx,
                c: c * f,
            })
        })
        .collect()
}

/// Where a true-θ term of a component lands: its block and the factor into
/// the block's frame. `even`: ε_x, ε_θ, κ_x, κ_θ (cos pθ in the cos parity);
/// otherwise γ, 2κ_xθ (sin pθ in the cos parity).
fn landing(t: Theta, even: bool) -> (Block, f64) {
    let p = t.k as u32;
    match (even, t.wave) {
        (true, Wave::Cos) => ((p, Parity::Cos), t.c),
        (true, Wave::Sin) => ((p, Parity::Sin), t.c),
        (false, Wave::Sin) => ((p, Parity::Cos), t.c),
        // sin parity: γ ∝ cos pθ = −sin(pθ − π/2) rotated; p = 0 is torsion, kept as is.
        (false, Wave::Cos) if p == 0 => ((0, Parity::Sin), t.c),
        (false, Wave::Cos) => ((p, Parity::Sin), -t.c),
    }
}

struct Quadrature {
    rho_h: f64,
    c: f64,
    d: f64,
    nu: f64,
    r: f64,
    lam: f64,
    xi: Vec<f64>,
    weights: Vec<f64>,
}

impl Quadrature {
    /// The x-rule of a basis whose highest axial order is `top`, with the
    /// in-plane series of `terms` terms (Gauss-Legendre, 2 terms + 4 top + 60 points).
    fn new(shell: &DonnellShell, top: usize, terms: usize) -> Self {
        let nq = 2 * terms + 4 * top + 60;
        let (xq, wq) = gauss_legendre(nq, 0.0, shell.l);
        let lam = PI / shell.l;
        Self {
            rho_h: shell.rho * shell.h,
            c: shell.e * shell.h / (1.0 - shell.nu * shell.nu),
            d: shell.bending_stiffness(),
            nu: shell.nu,
            r: shell.r,
            lam,
            xi: xq.iter().map(|x| lam * x).collect(),
            weights: wq,
        }
    }

    fn zeros(&self) -> Comps {
        std::array::from_fn(|_| vec![0.0; self.xi.len()])
    }

    fn add(&self, f: &mut Field, t: Theta, comp: usize, values: &[f64]) {
        let even = matches!(comp, 0 | 1 | 3 | 4);
        let (block, factor) = landing(t, even);
        let e = f.entry(block).or_insert_with(|| self.zeros());
        for (a, v) in e[comp].iter_mut().zip(values) {
            *a += factor * v;
        }
    }

    /// θ weights of a block: `∫ (cos-parity even factor)² dθ`, `∫ (odd factor)² dθ`.
    fn weights(block: Block) -> (f64, f64) {
        match block {
            (0, Parity::Cos) => (2.0 * PI, 0.0),
            (0, Parity::Sin) => (0.0, 2.0 * PI),
            _ => (PI, PI),
        }
    }

    /// `∫∫ (membrane + bending) of a and b` over one block.
    fn block_product(&self, block: Block, a: &Comps, b: &Comps) -> f64 {
        let (we, wo) = Self::weights(block);
        let nu = self.nu;
        let mut mem = 0.0;
        let mut ben = 0.0;
        for (q, &w) in self.weights.iter().enumerate() {
            mem += w
                * (we
                    * (a[0][q] * b[0][q]
                        + a[1][q] * b[1][q]
                        + nu * (a[0][q] * b[1][q] + a[1][q] * b[0][q]))
                    + wo * 0.5 * (1.0 - nu) * a[2][q] * b[2][q]);
            ben += w
                * (we
                    * (a[3][q] * b[3][q]
                        + a[4][q] * b[4][q]
                        + nu * (a[3][q] * b[4][q] + a[4][q] * b[3][q]))
                    + wo * 0.5 * (1.0 - nu) * a[5][q] * b[5][q]);
        }
        self.r * (self.c * mem + self.d * ben)
    }

    /// `ρh ∫∫ (u_a u_b + v_a v_b)` over one block (in-plane functions only).
    fn block_mass(&self, block: Block, a: &Comps, b: &Comps) -> f64 {
        let (we, wo) = Self::weights(block);
        let m: f64 = self
            .weights
            .iter()
            .enumerate()
            .map(|(q, w)| w * (we * a[6][q] * b[6][q] + wo * a[7][q] * b[7][q]))
            .sum();
        self.rho_h * self.r * m
    }

    fn product(&self, a: &Field, b: &Field) -> f64 {
        a.iter()
            .filter_map(|(k, fa)| b.get(k).map(|fb| self.block_product(*k, fa, fb)))
            .sum()
    }

    /// `sin mξ`, its first and second x derivatives.
    fn radial(&self, m: u32) -> [Vec<f64>; 3] {
        let (mf, lam) = (m as f64, self.lam);
        [
            self.xi.iter().map(|t| (mf * t).sin()).collect(),
            self.xi.iter().map(|t| mf * lam * (mf * t).cos()).collect(),
            self.xi
                .iter()
                .map(|t| -(mf * lam).powi(2) * (mf * t).sin())
                .collect(),
        ]
    }

    /// The linear strains of a radial trial function (membrane ε_θ = w/R and
    /// the curvatures of w), in its block's frame.
    fn radial_field(&self, mode: RadialMode) -> Field {
        let [x, dx, ddx] = self.radial(mode.m);
        let (p, r) = (mode.p as f64, self.r);
        let block = (
            mode.p,
            if mode.trig == Wave::Sin && mode.p > 0 {
                Parity::Sin
            } else {
                Parity::Cos
            },
        );
        let mut c = self.zeros();
        c[1] = x.iter().map(|v| v / r).collect();
        c[3] = ddx.iter().map(|v| -v).collect();
        c[4] = x.iter().map(|v| p * p * v / (r * r)).collect();
        c[5] = dx.iter().map(|v| 2.0 * p * v / r).collect();
        Field::from([(block, c)])
    }

    /// `b = 2 ε_N(w_i, w₀)` of a trial function and the imperfection (membrane only).
    fn imperfection_field(&self, mode: RadialMode, shapes: &[ImperfectionShape]) -> Field {
        let mut f = Field::new();
        let [x, dx, _] = self.radial(mode.m);
        let t = theta(mode.trig, mode.p);
        let dt = d_theta(t);
        let r = self.r;
        for s in shapes {
            if s.amplitude == 0.0 {
                continue;
            }
            let a = s.amplitude;
            let [x0, dx0, _] = self.radial(s.mode.m);
            let t0 = theta(s.mode.trig, s.mode.p);
            let dt0 = d_theta(t0);
            let prod = |u: &[f64], v: &[f64], c: f64| -> Vec<f64> {
                u.iter().zip(v).map(|(a, b)| c * a * b).collect()
            };
            // B_x = w,x w₀,x.
            let bx = prod(&dx, &dx0, a);
            for term in product(t, t0) {
                self.add(&mut f, term, 0, &bx);
            }
            // B_θ = w,θ w₀,θ / R².
            let bt = prod(&x, &x0, a / (r * r));
            for term in product(dt, dt0) {
                self.add(&mut f, term, 1, &bt);
            }
            // B_xθ = (w,x w₀,θ + w₀,x w,θ) / R.
            let g1 = prod(&dx, &x0, a / r);
            for term in product(t, dt0) {
                self.add(&mut f, term, 2, &g1);
            }
            let g2 = prod(&dx0, &x, a / r);
            for term in product(t0, dt) {
                self.add(&mut f, term, 2, &g2);
            }
        }
        f
    }

    /// The in-plane series of a block (module documentation), its strains
    /// and, with Sanders' bending, the curvatures of u and v.
    fn series(&self, block: Block, terms: usize, bending: Bending) -> Vec<Comps> {
        let (p, parity) = block;
        let (pr, lam, r) = (p as f64 / self.r, self.lam, self.r);
        let sanders = bending == Bending::Sanders;
        let mut out = Vec::new();
        let u_fn = |f: &dyn Fn(f64) -> f64, df: &dyn Fn(f64) -> f64| -> Comps {
            let mut c = self.zeros();
            c[0] = self.xi.iter().map(|&t| lam * df(t)).collect();
            c[2] = self.xi.iter().map(|&t| -pr * f(t)).collect();
            c[6] = self.xi.iter().map(|&t| f(t)).collect();
            if sanders {
                c[5] = self.xi.iter().map(|&t| pr * f(t) / (2.0 * r)).collect();
            }
            c
        };
        let v_fn = |f: &dyn Fn(f64) -> f64, df: &dyn Fn(f64) -> f64| -> Comps {
            let mut c = self.zeros();
            c[1] = self.xi.iter().map(|&t| pr * f(t)).collect();
            c[2] = self.xi.iter().map(|&t| lam * df(t)).collect();
            c[7] = self.xi.iter().map(|&t| f(t)).collect();
            if sanders {
                c[4] = self.xi.iter().map(|&t| pr * f(t) / r).collect();
                c[5] = self.xi.iter().map(|&t| 1.5 * lam * df(t) / r).collect();
            }
            c
        };
        let with_u = !(p == 0 && parity == Parity::Sin);
        let with_v = !(p == 0 && parity == Parity::Cos);
        if with_u {
            for j in (if p == 0 { 1 } else { 0 })..=terms {
                let jf = j as f64;
                out.push(u_fn(&|t| (jf * t).cos(), &|t| -jf * (jf * t).sin()));
            }
            out.push(u_fn(&|t| t * t, &|t| 2.0 * t));
            out.push(u_fn(&|t| (PI - t) * (PI - t), &|t| -2.0 * (PI - t)));
        }
        if with_v {
            for j in 1..=terms {
                let jf = j as f64;
                out.push(v_fn(&|t| (jf * t).sin(), &|t| jf * (jf * t).cos()));
            }
            out.push(v_fn(&|t| t * (PI - t) * (PI - t), &|t| {
                (PI - t) * (PI - t) - 2.0 * t * (PI - t)
            }));
            out.push(v_fn(&|t| t * t * (PI - t), &|t| 2.0 * t * (PI - t) - t * t));
        }
        out
    }
}

/// The condensed linear stiffness and the mass of the imperfect shell for the
/// radial trial functions `modes` and the imperfection `shapes` (module
/// documentation).
pub fn imperfect_linear(
    shell: &DonnellShell,
    modes: &[RadialMode],
    shapes: &[ImperfectionShape],
    opts: ImperfectOptions,
) -> Result<ImperfectLinear, DonnellError> {
    if modes.is_empty() || modes.iter().any(|m| m.m == 0) {
        return Err(DonnellError::InvalidBasis {
            reason: "at least one trial function, each with m ≥ 1".into(),
        });
    }
    if opts.terms < 4 {
        return Err(DonnellError::InvalidOption {
            field: "terms",
            value: opts.terms as f64,
            reason: "at least 4 in-plane terms",
        });
    }
    let top = modes
        .iter()
        .chain(shapes.iter().map(|s| &s.mode))
        .map(|m| m.m as usize)
        .max()
        .unwrap_or(1);
    let quad = Quadrature::new(shell, top, opts.terms);
    let n = modes.len();
    // f_i = linear strains of w_i + its imperfection strain.
    let fields: Vec<Field> = modes
        .iter()
        .map(|&m| {
            let mut f = quad.radial_field(m);
            for (block, comps) in quad.imperfection_field(m, shapes) {
                let e = f.entry(block).or_insert_with(|| quad.zeros());
                for (a, b) in e.iter_mut().zip(&comps) {
                    for (x, y) in a.iter_mut().zip(b) {
                        *x += y;
                    }
                }
            }
            f
        })
        .collect();
    let mut k = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let v = quad.product(&fields[i], &fields[j]);
            k[i * n + j] = v;
            k[j * n + i] = v;
        }
    }
    // Condense the in-plane field block by block.
    let mut blocks: Vec<Block> = fields.iter().flat_map(|f| f.keys().copied()).collect();
    blocks.sort();
    blocks.dedup();
    for block in blocks {
        let basis = quad.series(block, opts.terms, opts.bending);
        let nb = basis.len();
        let w2 = opts.inplane_inertia.unwrap_or(0.0);
        let kaa = Mat::<f64>::from_fn(nb, nb, |a, b| {
            quad.block_product(block, &basis[a], &basis[b])
                - w2 * quad.block_mass(block, &basis[a], &basis[b])
        });
        let rhs = Mat::<f64>::from_fn(nb, n, |a, i| {
            fields[i]
                .get(&block)
                .map_or(0.0, |f| quad.block_product(block, &basis[a], f))
        });
        let y = kaa.partial_piv_lu().solve(&rhs);
        for i in 0..n {
            for j in 0..n {
                let v: f64 = (0..nb).map(|a| rhs[(a, i)] * y[(a, j)]).sum();
                k[i * n + j] -= v;
            }
        }
    }
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (k[i * n + j] + k[j * n + i]);
            k[i * n + j] = v;
            k[j * n + i] = v;
        }
    }
    let mass = modes
        .iter()
        .map(|m| {
            let theta = if m.p == 0 { 2.0 * PI } else { PI };
            shell.rho * shell.h * 0.5 * shell.l * theta * shell.r
        })
        .collect();
    Ok(ImperfectLinear {
        modes: modes.to_vec(),
        stiffness: k,
        mass,
    })
}

/// The Donnell closed form of the first-order split `|K_cc − K_ss|` of the
/// (1, n) pair under `w₀ = A sin ξ cos 2nθ` (module documentation).
pub fn first_order_split_closed_form(shell: &DonnellShell, n: u32, a: f64) -> f64 {
    let (lam, k) = (PI / shell.l, n as f64 / shell.r);
    8.0 * shell.e * shell.h * a * shell.l * k * k * lam.powi(4) / (lam * lam + k * k).powi(2)
}

/// The Donnell closed form of the first-order shift `|K_cc(A) − K_cc(0)|` of
/// `sin ξ cos nθ` under the axisymmetric `w₀ = A sin ξ` (N_x B_x and N_xθ B_xθ).
pub fn axisymmetric_first_order_closed_form(shell: &DonnellShell, n: u32, a: f64) -> f64 {
    first_order_split_closed_form(shell, n, a) / 3.0
}

/// The first-order stiffness change of `mode` under `shape`, `2 ∫∫ N(φ*)·b`
/// (φ* the mode with its in-plane field condensed as `opts` says, b its
/// imperfection strain), split into its N_x B_x, N_θ B_θ and N_xθ B_xθ terms:
///
/// ```text
/// N_x = C (ε_x + ν ε_θ),   N_θ = C (ε_θ + ν ε_x),   N_xθ = C (1 − ν)/2 γ
/// ```
pub fn first_order_terms(
    shell: &DonnellShell,
    mode: RadialMode,
    shape: ImperfectionShape,
    opts: ImperfectOptions,
) -> Result<[f64; 3], DonnellError> {
    let top = mode.m.max(shape.mode.m) as usize;
    let quad = Quadrature::new(shell, top, opts.terms);
    let field = quad.radial_field(mode);
    let (&block, comps) = field.iter().next().expect("one block");
    let basis = quad.series(block, opts.terms, opts.bending);
    let nb = basis.len();
    let w2 = opts.inplane_inertia.unwrap_or(0.0);
    let kaa = Mat::<f64>::from_fn(nb, nb, |a, b| {
        quad.block_product(block, &basis[a], &basis[b])
            - w2 * quad.block_mass(block, &basis[a], &basis[b])
    });
    let rhs = Mat::<f64>::from_fn(nb, 1, |a, _| quad.block_product(block, &basis[a], comps));
    let y = kaa.partial_piv_lu().solve(&rhs);
    let mut relaxed = comps.clone();
    for (a, f) in basis.iter().enumerate() {
        for c in 0..3 {
            for (x, v) in relaxed[c].iter_mut().zip(&f[c]) {
                *x -= y[(a, 0)] * v;
            }
        }
    }
    let b = quad.imperfection_field(mode, &[shape]);
    let Some(bb) = b.get(&block) else {
        return Ok([0.0; 3]);
    };
    let (we, wo) = Quadrature::weights(block);
    let (nu, cr) = (quad.nu, quad.c * quad.r);
    let mut t = [0.0; 3];
    for (q, &w) in quad.weights.iter().enumerate() {
        let (ex, et, g) = (relaxed[0][q], relaxed[1][q], relaxed[2][q]);
        t[0] += w * we * (ex + nu * et) * bb[0][q];
        t[1] += w * we * (et + nu * ex) * bb[1][q];
        t[2] += w * wo * 0.5 * (1.0 - nu) * g * bb[2][q];
    }
    Ok(t.map(|v| 2.0 * cr * v))
}
