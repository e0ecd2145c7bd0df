//! Standing-wave limit cycles of a simply supported cylindrical shell in
//! supersonic flow: Donnell's shallow-shell theory with the Airy stress
//! function, trigonometric modes and third-order piston theory, its orbits by
//! trigonometric collocation: the independent reference of the kernel's limit
//! cycles (shares no code with the kernel).
//!
//! **Structure**: the modal equations of [`super::donnell_backbone`] (Donnell
//! strains, the in-plane field exact through the stress function, every
//! coefficient in closed form, conservative by the energy projection), on the
//! standing-wave basis of the cos nθ subspace:
//!
//! ```text
//! w = Σ_m q_m sin mξ cos nθ  +  Σ_m q_2m sin mξ cos 2nθ  +  Σ_k q_0k sin kξ,   ξ = πx/L
//! M_i q̈_i + K_ij q_j + Q_ijk q_j q_k + C_ijkl q_j q_k q_l = F_i
//! ```
//!
//! **Initial stress** of internal pressure pm and axial compressive force px
//! (the seed's membrane prestress, Eq. 10: `N̄θ = pm R`, `N̄x = −px/(2πR)`;
//! pm alone causes no axial stress), in Donnell's shallow-shell theory the
//! potential of the prestress on the slopes of w, a linear geometric
//! stiffness added to K in closed form (the trigonometric modes are
//! orthogonal in both slopes, so it is diagonal):
//!
//! ```text
//! U_G = ½ ∫∫ [ N̄x w,x² + N̄θ (w,θ/R)² ] dA
//! K_G,ij = ∫∫ [ N̄x φ_i,x φ_j,x + N̄θ φ_i,θ φ_j,θ / R² ] dA = δ_ij [ N̄x (mπ/L)² + N̄θ (p/R)² ] ∫∫ φ_i² dA
//! ```
//!
//! (the transverse equation's `−N̄x w,xx − N̄θ w,yy` projected on φ_i;
//! axisymmetric modes, p = 0, keep only the N̄x term). It changes no
//! nonlinear coefficient: ε_N is quadratic in w, so N̄ · ε_N is quadratic.
//! With [`LcoOptions::sanders_linear`] the non-axisymmetric diagonal is
//! replaced by Sanders' prestressed one of [`super::ss_closed_form`] instead.
//!
//! **Piston theory** (seed Eq. 16, w positive outward, flow in +x, load on the
//! outer wall) projected on each mode, in closed form:
//!
//! ```text
//! pa = −γ p∞ [ s + (γ+1)/4 s² + (γ+1)/12 s³ ],   s = M w,x + w,t / a∞ = Σ_a ψ_a y_a
//! y = (q, q̇),   ψ_j = M φ_j,x,   ψ_{N+j} = φ_j / a∞
//! F_i = −γ p∞ [ L_ia y_a + c₂ P_iab y_a y_b + c₃ T_iabc y_a y_b y_c ],   c₂ = (γ+1)/4, c₃ = (γ+1)/12
//! L_ia = ∫∫ φ_i ψ_a dA,   P_iab = ∫∫ φ_i ψ_a ψ_b dA,   T_iabc = ∫∫ φ_i ψ_a ψ_b ψ_c dA
//! ```
//!
//! Every ψ is one product `X(jξ) Θ(pθ)`, so each integral is the product of a
//! closed-form x integral and a θ integral of at most four sines and cosines
//! (product-to-sum, [`trig_product_integral`]).
//!
//! **Axisymmetric family condensed quasi-statically** (no inertia, no velocity:
//! its frequency is the ring frequency, far above the flutter frequency): at
//! every state of the other (dynamic, D) coordinates the axisymmetric ones (A)
//! solve their own rows with q̇_A = 0, by Newton,
//!
//! ```text
//! g_A(q_D, q_A, q̇_D) = f_A(q) − F_A(q, q̇_D, q̇_A = 0) = 0
//! q̈_D = −M_D⁻¹ g_D,   ∂q̈_D/∂y_D = −M_D⁻¹ [ G_D,y − G_D,A G_A,A⁻¹ G_A,y ]   (implicit functions)
//! ```
//!
//! (G = ∂g/∂·). [`LcoOptions::axisymmetric_linear_piston`] keeps or drops the
//! linear piston stiffness `−γp∞ L_ab` among the axisymmetric rows (the only
//! linear aerodynamic term there: the θ integral of cos nθ against 1 vanishes).
//!
//! **Periodic orbits** by trigonometric collocation on `N_s = 2H + 1` equispaced
//! samples of the period, τ = ωt ∈ [0, 2π): with D_τ the periodic spectral
//! differentiation matrix (odd N_s: `D_jk = ½ (−1)^{j−k} / sin((j−k)π/N_s)`,
//! Trefethen, *Spectral Methods in MATLAB*, ch. 3),
//!
//! ```text
//! ω² D_τ² q_i − q̈_i(q, ω D_τ q, p∞) = 0  at every sample, every dynamic i
//! (D_τ q_lead)_0 = 0   (phase),   q_lead(0) = a   (amplitude prescribed; ω, p∞ unknown)
//! ```
//!
//! solved by Newton with the exact Jacobian. The branch is followed in a from
//! the Hopf point (the lowest p∞ at which an eigenvalue of the linear system
//! of the dynamic coordinates crosses the imaginary axis), the fold is the
//! minimum of p∞(a), refined by golden section on the collocation solves, and
//! the amplitude of the orbit at a given p∞ on the branch past the fold by
//! the secant on a. The amplitude measure is the kernel's:
//! `A/h = max_t |q_lead(t)| / h`, the lead mode sin ξ cos nθ (max |w| = 1).
//! Stability: the Floquet multipliers of the reduced (condensed) equations,
//! the monodromy integrated by RK4 along the orbit's trigonometric interpolant.
//!
//! Sources: Amabili & Pellicano, AIAA J. 39 (2001) 564–573 and J. Fluids
//! Struct. 16 (2002) 811–832 (Donnell stress-function shell in supersonic
//! flow, the same families); Evensen & Olson, NASA TN D-4265 (1967); Olson &
//! Fung, AIAA J. 4 (1966) 858–864 (the shell); the seed (Eq. 16).

use super::donnell_backbone::{
    DonnellBasis, DonnellError, DonnellShell, Equations, ModeKind, ModeShape, Wave,
    modal_equations, rk4_step,
};
use faer::Mat;
use faer::linalg::solvers::Solve;
use std::f64::consts::PI;

/// Free stream of piston theory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PistonFlow {
    pub mach: f64,
    /// Speed of sound a∞.
    pub a_inf: f64,
    /// Ratio of specific heats γ.
    pub gamma: f64,
    /// 1 (linear piston theory) or 3.
    pub order: u32,
}

impl PistonFlow {
    /// The seed's flow: M = 3, a∞ = 8400 in/s, γ = 1.4, third order.
    pub const SEED: PistonFlow = PistonFlow {
        mach: 3.0,
        a_inf: 8400.0,
        gamma: 1.4,
        order: 3,
    };
}

/// Modelling switches of the reference (defaults: the full model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LcoOptions {
    /// Keep the linear piston stiffness `−γp∞ L_ab` among the axisymmetric rows.
    pub axisymmetric_linear_piston: bool,
    /// Harmonics H of the collocation (N_s = 2H + 1 samples).
    pub harmonics: usize,
    /// Give every non-axisymmetric mode the linear theory of Sanders' shell
    /// with in-plane inertia ([`super::ss_closed_form`]: the lowest eigenpair
    /// of the shear-diaphragm 3×3 problem, u = A cos mξ cos pθ, v = B sin mξ sin pθ,
    /// w = sin mξ cos pθ) instead of Donnell's shallow shell with the in-plane
    /// inertia neglected: `M_i ← M_i (1 + A² + B²)`, `K_ii ← M_i ω²_Sanders`.
    /// The nonlinear terms stay Donnell's. (The FE modes of a hybrid Sanders
    /// element are these exact shear-diaphragm modes.) The 3×3 problem carries
    /// `initial_stress` in Sanders' form (seed Eq. 9–11), which also loads the
    /// rotation `(v − w,θ)/R` and the in-plane rotation of the mode.
    pub sanders_linear: bool,
    /// The in-plane field: `None`, the Airy stress function of
    /// [`super::donnell_backbone`] (the end conditions in the mean); `Some`,
    /// the displacement model of [`super::donnell_inplane`] in that series
    /// (v = 0 and N_x = 0 at the ends pointwise: the shear diaphragm).
    pub inplane: Option<super::donnell_inplane::InplaneSeries>,
    /// The membrane prestress of the unperturbed shell (module documentation).
    pub initial_stress: InitialStress,
}

/// Internal pressure pm and total axial compressive force px (positive in
/// compression) of the unperturbed shell, the seed's convention (Eq. 10).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InitialStress {
    pub pm: f64,
    pub px: f64,
}

impl InitialStress {
    /// `(N̄x, N̄θ) = (−px/(2πR), pm R)` (seed Eq. 10).
    pub fn resultants(&self, r: f64) -> (f64, f64) {
        (-self.px / (2.0 * PI * r), self.pm * r)
    }
}

/// The diagonal of the geometric stiffness of the prestress on the
/// trigonometric modes `sin mξ Θ(pθ)` (module documentation):
///
/// ```text
/// K_G,ii = [ N̄x (mπ/L)² + N̄θ (p/R)² ] ∫∫ φ_i² dA
/// ```
pub fn initial_stress_stiffness(
    shell: &DonnellShell,
    modes: &[ModeShape],
    stress: InitialStress,
) -> Vec<f64> {
    let (nx, nt) = stress.resultants(shell.r);
    modes
        .iter()
        .map(|md| {
            let phi = Monomial {
                c: 1.0,
                x: (md.m, Wave::Sin),
                t: (md.p, md.theta),
            };
            let (a, b) = (md.m as f64 * PI / shell.l, md.p as f64 / shell.r);
            (nx * a * a + nt * b * b) * monomial_integral(&[phi, phi], shell.l, shell.r)
        })
        .collect()
}

impl Default for LcoOptions {
    fn default() -> Self {
        Self {
            axisymmetric_linear_piston: true,
            harmonics: 15,
            sanders_linear: false,
            inplane: None,
            initial_stress: InitialStress::default(),
        }
    }
}

/// `∫ Π_f X_f` over one variable for trigonometric factors `(index, Sin|Cos)`:
/// over ξ ∈ [0, π] (`half_range`) or θ ∈ [0, 2π], by product-to-sum.
///
/// ```text
/// ∫₀^π cos jξ dξ = π δ_j0,   ∫₀^π sin jξ dξ = (1 − (−1)^j)/j,   ∫₀^{2π} cos pθ dθ = 2π δ_p0,   ∫ sin = 0
/// ```
pub fn trig_product_integral(factors: &[(u32, Wave)], half_range: bool) -> f64 {
    // Σ c · X(idx), signed indices.
    let mut terms: Vec<(i64, Wave, f64)> = vec![(0, Wave::Cos, 1.0)];
    for &(k, w) in factors {
        let mut next = Vec::with_capacity(2 * terms.len());
        for &(i, a, c) in &terms {
            let k = k as i64;
            let pair = match (a, w) {
                (Wave::Cos, Wave::Cos) => [(i - k, Wave::Cos, 0.5), (i + k, Wave::Cos, 0.5)],
                (Wave::Sin, Wave::Sin) => [(i - k, Wave::Cos, 0.5), (i + k, Wave::Cos, -0.5)],
                (Wave::Sin, Wave::Cos) => [(i + k, Wave::Sin, 0.5), (i - k, Wave::Sin, 0.5)],
                (Wave::Cos, Wave::Sin) => [(i + k, Wave::Sin, 0.5), (i - k, Wave::Sin, -0.5)],
            };
            for (j, b, f) in pair {
                next.push((j, b, c * f));
            }
        }
        terms = next;
    }
    terms
        .into_iter()
        .map(|(j, w, c)| {
            let (j, c) = match w {
                // sin(−a) = −sin a; cos is even.
                Wave::Sin if j < 0 => (-j, -c),
                _ => (j.abs(), c),
            };
            c * match (w, half_range) {
                (Wave::Cos, true) if j == 0 => PI,
                (Wave::Cos, false) if j == 0 => 2.0 * PI,
                (Wave::Sin, true) if j % 2 == 1 => 2.0 / j as f64,
                _ => 0.0,
            }
        })
        .sum()
}

/// One factor `c · X(jξ) Θ(pθ)` of the piston integrands.
#[derive(Debug, Clone, Copy)]
struct Monomial {
    c: f64,
    x: (u32, Wave),
    t: (u32, Wave),
}

/// `∫₀ᴸ ∫₀^{2π} Π monomials R dθ dx`, exact.
fn monomial_integral(ms: &[Monomial], l: f64, r: f64) -> f64 {
    let c: f64 = ms.iter().map(|m| m.c).product();
    let xs: Vec<_> = ms.iter().map(|m| m.x).collect();
    let ts: Vec<_> = ms.iter().map(|m| m.t).collect();
    let it = trig_product_integral(&ts, false);
    if it == 0.0 {
        return 0.0;
    }
    c * it * r * trig_product_integral(&xs, true) * l / PI
}

/// The reference model: structure, piston tensors, the split into dynamic
/// and condensed coordinates.
#[derive(Debug, Clone)]
pub struct LcoModel {
    pub equations: Equations,
    pub flow: PistonFlow,
    pub options: LcoOptions,
    /// Basis indices of the dynamic coordinates (lead first) and of the condensed ones.
    pub dynamic: Vec<usize>,
    pub condensed: Vec<usize>,
    /// Piston tensors at γp∞ = 1 over y = (q, q̇): (i, a, L), (i, a, b, P), (i, a, b, c, T),
    /// every permutation of (a, b, c) stored (the contractions then differentiate simply).
    lin: Vec<(usize, usize, f64)>,
    quad: Vec<(usize, usize, usize, f64)>,
    cubic: Vec<(usize, usize, usize, usize, f64)>,
    /// Structure: nonzero (i, j, k, Q) and (i, j, k, l, C) of the dense tensors.
    s_quad: Vec<(usize, usize, usize, f64)>,
    s_cubic: Vec<(usize, usize, usize, usize, f64)>,
}

/// The reduced field at one state of the dynamic coordinates.
#[derive(Debug, Clone)]
pub struct Field {
    /// q̈_D (nd).
    pub acc: Vec<f64>,
    /// ∂q̈_D/∂(q_D, q̇_D), nd × 2nd.
    pub jac: Mat<f64>,
    /// ∂q̈_D/∂p∞.
    pub dp: Vec<f64>,
    /// The condensed coordinates q_A.
    pub qa: Vec<f64>,
}

impl LcoModel {
    /// Builds the model on `basis` (n ≥ 1; its axisymmetric terms are condensed,
    /// the companion is refused: the standing wave lives in the cos subspace).
    pub fn new(
        shell: &DonnellShell,
        basis: &DonnellBasis,
        flow: PistonFlow,
        options: LcoOptions,
    ) -> Result<Self, DonnellError> {
        if basis.companion {
            return Err(DonnellError::InvalidBasis {
                reason: "the standing-wave reference takes the cos subspace: companion = false"
                    .into(),
            });
        }
        if !(flow.order == 1 || flow.order == 3) {
            return Err(DonnellError::InvalidOption {
                field: "order",
                value: flow.order as f64,
                reason: "piston theory of order 1 or 3",
            });
        }
        if options.harmonics < 2 {
            return Err(DonnellError::InvalidOption {
                field: "harmonics",
                value: options.harmonics as f64,
                reason: "must be ≥ 2",
            });
        }
        let mut equations = modal_equations(shell, basis)?;
        if let Some(series) = options.inplane {
            equations = super::donnell_inplane::displacement_equations(&equations, series)?;
        }
        let nm = equations.len();
        let kg = initial_stress_stiffness(shell, &equations.modes, options.initial_stress);
        for (i, k) in kg.iter().enumerate() {
            equations.stiffness[i * nm + i] += k;
        }
        if options.sanders_linear {
            let InitialStress { pm, px } = options.initial_stress;
            let rs = super::ss_closed_form::RefShell {
                e: shell.e,
                nu: shell.nu,
                h: shell.h,
                length: shell.l,
                radius: shell.r,
                rho: shell.rho,
            };
            for i in 0..nm {
                let md = equations.modes[i];
                if md.kind == ModeKind::Axisymmetric {
                    continue;
                }
                let k3 = super::ss_closed_form::ss_stiffness_3x3(&rs, md.p, md.m, pm, px);
                let evd = Mat::<f64>::from_fn(3, 3, |r, c| k3[r][c])
                    .self_adjoint_eigen(faer::Side::Lower)
                    .expect("3x3 symmetric eigen decomposition");
                // The w-dominated pair: the largest |C| among the eigenvectors of the lowest ω².
                let (lam, v) = (evd.S().column_vector()[0], evd.U().col(0));
                let (a, b) = (v[0] / v[2], v[1] / v[2]);
                equations.mass[i] *= 1.0 + a * a + b * b;
                equations.stiffness[i * nm + i] = equations.mass[i] * lam / (shell.rho * shell.h);
            }
        }
        let (l, r) = (shell.l, shell.r);
        let kappa = PI / l;
        let dynamic: Vec<usize> = (0..nm)
            .filter(|&i| equations.modes[i].kind != ModeKind::Axisymmetric)
            .collect();
        let condensed: Vec<usize> = (0..nm)
            .filter(|&i| equations.modes[i].kind == ModeKind::Axisymmetric)
            .collect();
        let phi: Vec<Monomial> = equations
            .modes
            .iter()
            .map(|m| Monomial {
                c: 1.0,
                x: (m.m, Wave::Sin),
                t: (m.p, m.theta),
            })
            .collect();
        // ψ_a: M φ_a,x for a < N, φ_a / a∞ for a ≥ N.
        let psi: Vec<Monomial> = (0..2 * nm)
            .map(|a| {
                if a < nm {
                    let m = &equations.modes[a];
                    Monomial {
                        c: flow.mach * m.m as f64 * kappa,
                        x: (m.m, Wave::Cos),
                        t: (m.p, m.theta),
                    }
                } else {
                    Monomial {
                        c: 1.0 / flow.a_inf,
                        ..phi[a - nm]
                    }
                }
            })
            .collect();
        let is_axi = |i: usize| equations.modes[i].kind == ModeKind::Axisymmetric;
        let mut lin = Vec::new();
        for i in 0..nm {
            for a in 0..2 * nm {
                if !options.axisymmetric_linear_piston && is_axi(i) && a < nm && is_axi(a) {
                    continue;
                }
                let v = monomial_integral(&[phi[i], psi[a]], l, r);
                if v != 0.0 {
                    lin.push((i, a, v));
                }
            }
        }
        let mut quad = Vec::new();
        let mut cubic = Vec::new();
        if flow.order == 3 {
            for i in 0..nm {
                for a in 0..2 * nm {
                    for b in 0..2 * nm {
                        let v = monomial_integral(&[phi[i], psi[a], psi[b]], l, r);
                        if v != 0.0 {
                            quad.push((i, a, b, v));
                        }
                        for c in 0..2 * nm {
                            let v = monomial_integral(&[phi[i], psi[a], psi[b], psi[c]], l, r);
                            if v != 0.0 {
                                cubic.push((i, a, b, c, v));
                            }
                        }
                    }
                }
            }
        }
        let mut s_quad = Vec::new();
        let mut s_cubic = Vec::new();
        for i in 0..nm {
            for j in 0..nm {
                for k in 0..nm {
                    let v = equations.quadratic[(i * nm + j) * nm + k];
                    if v != 0.0 {
                        s_quad.push((i, j, k, v));
                    }
                    for l_ in 0..nm {
                        let v = equations.cubic[((i * nm + j) * nm + k) * nm + l_];
                        if v != 0.0 {
                            s_cubic.push((i, j, k, l_, v));
                        }
                    }
                }
            }
        }
        Ok(Self {
            equations,
            flow,
            options,
            dynamic,
            condensed,
            lin,
            quad,
            cubic,
            s_quad,
            s_cubic,
        })
    }

    fn nm(&self) -> usize {
        self.equations.len()
    }

    /// Shell thickness h.
    pub fn h(&self) -> f64 {
        self.equations.shell.h
    }

    /// `g(y) = f(q) − F(y, p∞)` on every row and `∂g/∂y` (N × 2N), y = (q, q̇) of the
    /// whole basis; also `∂g/∂p∞` (= −F/p∞: the load is linear in p∞).
    fn residual(&self, p: f64, y: &[f64]) -> (Vec<f64>, Mat<f64>, Vec<f64>) {
        let nm = self.nm();
        let eq = &self.equations;
        let mut g = vec![0.0; nm];
        let mut jac = Mat::<f64>::zeros(nm, 2 * nm);
        eq.force(&y[..nm], false, &mut g);
        for i in 0..nm {
            for j in 0..nm {
                jac[(i, j)] = eq.stiffness[i * nm + j];
            }
        }
        for &(i, j, k, v) in &self.s_quad {
            g[i] += v * y[j] * y[k];
            jac[(i, j)] += 2.0 * v * y[k];
        }
        for &(i, j, k, l, v) in &self.s_cubic {
            g[i] += v * y[j] * y[k] * y[l];
            jac[(i, j)] += 3.0 * v * y[k] * y[l];
        }
        // Piston load at γp∞ = 1: F₁ = −(L y + c₂ P y y + c₃ T y y y).
        let gam = self.flow.gamma;
        let (c2, c3) = ((gam + 1.0) / 4.0, (gam + 1.0) / 12.0);
        let mut f1 = vec![0.0; nm];
        let mut jf = Mat::<f64>::zeros(nm, 2 * nm);
        for &(i, a, v) in &self.lin {
            f1[i] -= v * y[a];
            jf[(i, a)] -= v;
        }
        for &(i, a, b, v) in &self.quad {
            f1[i] -= c2 * v * y[a] * y[b];
            jf[(i, a)] -= 2.0 * c2 * v * y[b];
        }
        for &(i, a, b, c, v) in &self.cubic {
            f1[i] -= c3 * v * y[a] * y[b] * y[c];
            jf[(i, a)] -= 3.0 * c3 * v * y[b] * y[c];
        }
        let gp = gam * p;
        let mut dg_dp = vec![0.0; nm];
        for i in 0..nm {
            g[i] -= gp * f1[i];
            dg_dp[i] = -gam * f1[i];
            for a in 0..2 * nm {
                jac[(i, a)] -= gp * jf[(i, a)];
            }
        }
        (g, jac, dg_dp)
    }

    /// `q̈ = −M⁻¹ g(y)` of every coordinate of the basis at the full state
    /// `y = (q, q̇)` (no condensation: the rows as they are).
    pub fn accelerations(&self, p: f64, y: &[f64]) -> Vec<f64> {
        let (g, _, _) = self.residual(p, y);
        g.iter()
            .zip(&self.equations.mass)
            .map(|(g, m)| -g / m)
            .collect()
    }

    /// The reduced field at p∞ and the dynamic state `yd = (q_D, q̇_D)`, the
    /// condensed coordinates solved by Newton from `qa0`.
    pub fn field(&self, p: f64, yd: &[f64], qa0: &[f64]) -> Result<Field, DonnellError> {
        let nm = self.nm();
        let (nd, na) = (self.dynamic.len(), self.condensed.len());
        let mut y = vec![0.0; 2 * nm];
        for (k, &i) in self.dynamic.iter().enumerate() {
            y[i] = yd[k];
            y[nm + i] = yd[nd + k];
        }
        for (k, &i) in self.condensed.iter().enumerate() {
            y[i] = qa0.get(k).copied().unwrap_or(0.0);
        }
        let scale = self
            .condensed
            .iter()
            .map(|&i| self.equations.stiffness[i * nm + i] * self.h())
            .fold(0.0f64, f64::max);
        let mut it = 0;
        let mut previous = f64::INFINITY;
        let (g, jac, dgp) = loop {
            let (g, jac, dgp) = self.residual(p, &y);
            let res = self
                .condensed
                .iter()
                .fold(0.0f64, |m, &i| m.max(g[i].abs()));
            // Converged, or stalled at round-off (Newton no longer halves it).
            if na == 0 || res <= 1e-14 * scale || (res <= 1e-11 * scale && res > 0.5 * previous) {
                break (g, jac, dgp);
            }
            previous = res;
            it += 1;
            if it > 40 || !res.is_finite() {
                return Err(DonnellError::QuasiStaticFailed {
                    a_over_h: yd[0] / self.h(),
                    residual: res / scale,
                });
            }
            let gaa =
                Mat::<f64>::from_fn(na, na, |r, c| jac[(self.condensed[r], self.condensed[c])]);
            let rhs = Mat::<f64>::from_fn(na, 1, |r, _| -g[self.condensed[r]]);
            let dx = gaa.partial_piv_lu().solve(&rhs);
            for (k, &i) in self.condensed.iter().enumerate() {
                y[i] += dx[(k, 0)];
            }
        };
        // Implicit functions: dq_A/dy_D = −G_AA⁻¹ G_A,yD, dq_A/dp = −G_AA⁻¹ g_A,p.
        let cols_d: Vec<usize> = self
            .dynamic
            .iter()
            .copied()
            .chain(self.dynamic.iter().map(|&i| nm + i))
            .collect();
        let mut acc = vec![0.0; nd];
        let mut jd = Mat::<f64>::zeros(nd, 2 * nd);
        let mut dp = vec![0.0; nd];
        let sens = if na > 0 {
            let gaa =
                Mat::<f64>::from_fn(na, na, |r, c| jac[(self.condensed[r], self.condensed[c])]);
            let rhs = Mat::<f64>::from_fn(na, 2 * nd + 1, |r, c| {
                let i = self.condensed[r];
                if c < 2 * nd {
                    -jac[(i, cols_d[c])]
                } else {
                    -dgp[i]
                }
            });
            Some(gaa.partial_piv_lu().solve(&rhs))
        } else {
            None
        };
        for (r, &i) in self.dynamic.iter().enumerate() {
            let minv = -1.0 / self.equations.mass[i];
            acc[r] = minv * g[i];
            for c in 0..=2 * nd {
                let mut v = if c < 2 * nd {
                    jac[(i, cols_d[c])]
                } else {
                    dgp[i]
                };
                if let Some(s) = &sens {
                    for (k, &a) in self.condensed.iter().enumerate() {
                        v += jac[(i, a)] * s[(k, c)];
                    }
                }
                if c < 2 * nd {
                    jd[(r, c)] = minv * v;
                } else {
                    dp[r] = minv * v;
                }
            }
        }
        let qa = self.condensed.iter().map(|&i| y[i]).collect();
        Ok(Field {
            acc,
            jac: jd,
            dp,
            qa,
        })
    }

    /// Linear state matrix of the dynamic coordinates at p∞ (2nd × 2nd), in
    /// the time unit 1/ω₀ (ω₀ the lead mode's linear frequency): eigenvalues s/ω₀.
    fn linear_state_matrix(&self, p: f64) -> Mat<f64> {
        let (j0, j1) = self.linear_jacobians();
        self.state_matrix_of(&j0, &j1, p)
    }

    /// ∂q̈_D/∂y_D at rest for p∞ = 0 and its change per unit p∞ (at rest the
    /// condensed rows decouple from the dynamic ones, so the linear field is
    /// affine in p∞).
    fn linear_jacobians(&self) -> (Mat<f64>, Mat<f64>) {
        let nd = self.dynamic.len();
        let rest = vec![0.0; 2 * nd];
        let j0 = self
            .field(0.0, &rest, &[])
            .expect("linear solve at rest")
            .jac;
        let j1 = self
            .field(1.0, &rest, &[])
            .expect("linear solve at rest")
            .jac;
        let d = Mat::from_fn(nd, 2 * nd, |r, c| j1[(r, c)] - j0[(r, c)]);
        (j0, d)
    }

    fn state_matrix_of(&self, j0: &Mat<f64>, j1: &Mat<f64>, p: f64) -> Mat<f64> {
        let nd = self.dynamic.len();
        let w0 = self.equations.linear_omegas()[self.dynamic[0]];
        Mat::from_fn(2 * nd, 2 * nd, |r, c| {
            if r < nd {
                if c == nd + r { 1.0 } else { 0.0 }
            } else {
                let v = j0[(r - nd, c)] + p * j1[(r - nd, c)];
                if c < nd { v / (w0 * w0) } else { v / w0 }
            }
        })
    }

    fn max_growth(&self, lin: &(Mat<f64>, Mat<f64>), p: f64) -> (f64, faer::c64) {
        let ev = self
            .state_matrix_of(&lin.0, &lin.1, p)
            .eigenvalues()
            .expect("eigenvalues of the linear state matrix");
        ev.into_iter().map(|s| (s.re, s)).fold(
            (f64::NEG_INFINITY, faer::c64::new(0.0, 0.0)),
            |a, b| {
                if b.0 > a.0 { b } else { a }
            },
        )
    }

    /// The Hopf point: the lowest p∞ in (0, p_max] where the largest real part
    /// of the linear eigenvalues of the dynamic coordinates crosses zero (scan
    /// of 200 steps, bisection to 1e-12 relative), its angular frequency and
    /// the critical eigenvector (q part, lead component 1).
    pub fn hopf(&self, p_max: f64) -> Option<Hopf> {
        let tol = 1e-9;
        let lin = self.linear_jacobians();
        let unstable = |p: f64| {
            let (re, s) = self.max_growth(&lin, p);
            re > tol * s.norm()
        };
        let steps = 200;
        let mut lo = 0.0;
        let mut hi = None;
        for k in 1..=steps {
            let p = p_max * k as f64 / steps as f64;
            if unstable(p) {
                hi = Some(p);
                break;
            }
            lo = p;
        }
        let mut hi = hi?;
        while hi - lo > 1e-12 * hi {
            let mid = 0.5 * (lo + hi);
            if unstable(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let p = 0.5 * (lo + hi);
        let a = self.linear_state_matrix(p);
        let evd = a
            .eigen()
            .expect("eigen decomposition of the linear state matrix");
        let vals: Vec<faer::c64> = evd.S().column_vector().iter().copied().collect();
        let k = (0..vals.len())
            .filter(|&k| vals[k].im > 0.0)
            .max_by(|&x, &y| vals[x].re.total_cmp(&vals[y].re))?;
        let nd = self.dynamic.len();
        let v0 = evd.U()[(0, k)];
        let vec: Vec<faer::c64> = (0..nd).map(|r| evd.U()[(r, k)] / v0).collect();
        let w0 = self.equations.linear_omegas()[self.dynamic[0]];
        Some(Hopf {
            p_inf: p,
            omega: vals[k].im * w0,
            eigenvector: vec,
        })
    }
}

/// The Hopf point of the dynamic coordinates.
#[derive(Debug, Clone)]
pub struct Hopf {
    pub p_inf: f64,
    /// Angular frequency (rad/s).
    pub omega: f64,
    /// Critical eigenvector of the dynamic q, lead component 1.
    pub eigenvector: Vec<faer::c64>,
}

/// A periodic orbit by collocation.
#[derive(Debug, Clone)]
pub struct Orbit {
    pub p_inf: f64,
    /// Angular frequency (rad/s).
    pub omega: f64,
    /// q_D at the samples, `q[s * nd + i]`.
    pub q: Vec<f64>,
    /// q_A at the samples.
    pub qa: Vec<Vec<f64>>,
    /// q_lead(0) / h (prescribed).
    pub a0: f64,
    /// max |q_lead| / h over the orbit (trigonometric interpolant).
    pub amplitude: f64,
    /// Newton iterations.
    pub iterations: usize,
    /// Share of the top harmonic in the lead coordinate (convergence in H).
    pub top_share: f64,
}

/// Periodic spectral differentiation matrix on `ns` (odd) equispaced points of [0, 2π).
fn diff_matrix(ns: usize) -> Vec<f64> {
    let h = 2.0 * PI / ns as f64;
    let mut d = vec![0.0; ns * ns];
    for j in 0..ns {
        for k in 0..ns {
            if j != k {
                let m = j as i64 - k as i64;
                let sign = if m.rem_euclid(2) == 0 { 1.0 } else { -1.0 };
                d[j * ns + k] = 0.5 * sign / (m as f64 * h / 2.0).sin();
            }
        }
    }
    d
}

/// Real Fourier coefficients (a_0, a_k, b_k) of samples on [0, 2π).
fn fourier(samples: &[f64]) -> (f64, Vec<f64>, Vec<f64>) {
    let ns = samples.len();
    let hmax = (ns - 1) / 2;
    let a0 = samples.iter().sum::<f64>() / ns as f64;
    let mut a = vec![0.0; hmax];
    let mut b = vec![0.0; hmax];
    for k in 1..=hmax {
        for (s, v) in samples.iter().enumerate() {
            let t = 2.0 * PI * (k * s) as f64 / ns as f64;
            a[k - 1] += 2.0 * v * t.cos() / ns as f64;
            b[k - 1] += 2.0 * v * t.sin() / ns as f64;
        }
    }
    (a0, a, b)
}

fn fourier_eval(c: &(f64, Vec<f64>, Vec<f64>), t: f64) -> f64 {
    let mut v = c.0;
    for k in 0..c.1.len() {
        let kt = (k + 1) as f64 * t;
        v += c.1[k] * kt.cos() + c.2[k] * kt.sin();
    }
    v
}

/// max |x(τ)| of a trigonometric polynomial: a fine scan, then a parabola.
fn max_abs(c: &(f64, Vec<f64>, Vec<f64>)) -> f64 {
    let n = 4096;
    let f = |t: f64| fourier_eval(c, t).abs();
    let (mut best, mut tb) = (0.0, 0.0);
    for s in 0..n {
        let t = 2.0 * PI * s as f64 / n as f64;
        let v = f(t);
        if v > best {
            best = v;
            tb = t;
        }
    }
    let dt = 2.0 * PI / n as f64;
    let (fm, f0, fp) = (f(tb - dt), best, f(tb + dt));
    let den = fm - 2.0 * f0 + fp;
    if den < 0.0 {
        let s = 0.5 * (fm - fp) / den;
        f0 - 0.25 * (fm - fp) * s
    } else {
        best
    }
}

impl LcoModel {
    fn samples(&self) -> usize {
        2 * self.options.harmonics + 1
    }

    /// The collocation orbit with q_lead(0) = a0·h, Newton from `guess`
    /// (an orbit of this model, any sample count: it is re-interpolated).
    pub fn orbit(&self, a0: f64, guess: &Orbit) -> Result<Orbit, DonnellError> {
        let nd = self.dynamic.len();
        let ns = self.samples();
        let h = self.h();
        let d = diff_matrix(ns);
        let d2: Vec<f64> = (0..ns * ns)
            .map(|st| {
                let (s, t) = (st / ns, st % ns);
                (0..ns).map(|u| d[s * ns + u] * d[u * ns + t]).sum()
            })
            .collect();
        let mut q = resample(&guess.q, nd, ns);
        let mut qa: Vec<Vec<f64>> = if guess.qa.len() == ns {
            guess.qa.clone()
        } else {
            vec![Vec::new(); ns]
        };
        q[0] = a0 * h;
        let (mut om, mut p) = (guess.omega, guess.p_inf);
        let (om0, p0) = (guess.omega, guess.p_inf);
        let nu = nd * ns + 2;
        for it in 0..40 {
            // Samples of q, q̇ = ω D q.
            let mut res = vec![0.0; nu];
            let mut jac = Mat::<f64>::zeros(nu, nu);
            let dq: Vec<f64> = (0..ns * nd)
                .map(|idx| {
                    let (s, i) = (idx / nd, idx % nd);
                    (0..ns).map(|t| d[s * ns + t] * q[t * nd + i]).sum()
                })
                .collect();
            let d2q: Vec<f64> = (0..ns * nd)
                .map(|idx| {
                    let (s, i) = (idx / nd, idx % nd);
                    (0..ns).map(|t| d[s * ns + t] * dq[t * nd + i]).sum()
                })
                .collect();
            let rs = 1.0 / (om0 * om0 * h);
            for s in 0..ns {
                let mut yd = vec![0.0; 2 * nd];
                for i in 0..nd {
                    yd[i] = q[s * nd + i];
                    yd[nd + i] = om * dq[s * nd + i];
                }
                let f = self.field(p, &yd, &qa[s])?;
                qa[s] = f.qa.clone();
                for i in 0..nd {
                    let row = s * nd + i;
                    res[row] = rs * (om * om * d2q[row] - f.acc[i]);
                    for t in 0..ns {
                        for j in 0..nd {
                            let mut v = if i == j {
                                om * om * d2[s * ns + t]
                            } else {
                                0.0
                            };
                            if t == s {
                                v -= f.jac[(i, j)];
                            }
                            v -= f.jac[(i, nd + j)] * om * d[s * ns + t];
                            jac[(row, t * nd + j)] = rs * v * h;
                        }
                    }
                    let dv: f64 = (0..nd).map(|j| f.jac[(i, nd + j)] * dq[s * nd + j]).sum();
                    jac[(row, nd * ns)] = rs * (2.0 * om * d2q[row] - dv) * om0;
                    jac[(row, nd * ns + 1)] = -rs * f.dp[i] * p0;
                }
            }
            // Phase: (D q_lead)_0 = 0; amplitude: q_lead(0) = a0 h.
            res[nd * ns] = dq[0] / h;
            for t in 0..ns {
                jac[(nd * ns, t * nd)] = d[t];
            }
            res[nd * ns + 1] = q[0] / h - a0;
            jac[(nd * ns + 1, 0)] = 1.0;
            let norm = res.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if !norm.is_finite() {
                break;
            }
            if norm < 1e-11 {
                let lead: Vec<f64> = (0..ns).map(|s| q[s * nd]).collect();
                let c = fourier(&lead);
                let hm = c.1.len();
                let top = (c.1[hm - 1].hypot(c.2[hm - 1])).max(c.1[hm - 2].hypot(c.2[hm - 2]));
                let all: f64 = c.1.iter().zip(&c.2).map(|(a, b)| a.hypot(*b)).sum();
                return Ok(Orbit {
                    p_inf: p,
                    omega: om,
                    amplitude: max_abs(&c) / h,
                    q,
                    qa,
                    a0,
                    iterations: it,
                    top_share: top / all,
                });
            }
            let rhs = Mat::<f64>::from_fn(nu, 1, |r, _| -res[r]);
            let dx = jac.partial_piv_lu().solve(&rhs);
            for k in 0..nd * ns {
                q[k] += dx[(k, 0)] * h;
            }
            om += dx[(nd * ns, 0)] * om0;
            p += dx[(nd * ns + 1, 0)] * p0;
        }
        Err(DonnellError::InvalidOption {
            field: "a_over_h",
            value: a0,
            reason: "the collocation Newton did not converge",
        })
    }

    /// The first orbit guess at the Hopf point: `q = a h Re(v e^{iτ})`.
    pub fn hopf_guess(&self, hopf: &Hopf, a0: f64) -> Orbit {
        let nd = self.dynamic.len();
        let ns = self.samples();
        let mut q = vec![0.0; ns * nd];
        for s in 0..ns {
            let t = 2.0 * PI * s as f64 / ns as f64;
            for i in 0..nd {
                let v = hopf.eigenvector[i];
                q[s * nd + i] = a0 * self.h() * (v.re * t.cos() - v.im * t.sin());
            }
        }
        Orbit {
            p_inf: hopf.p_inf,
            omega: hopf.omega,
            q,
            qa: Vec::new(),
            a0,
            amplitude: a0,
            iterations: 0,
            top_share: 0.0,
        }
    }
}

/// Re-interpolate samples `q[s * nd + i]` onto `ns` points (trigonometric).
fn resample(q: &[f64], nd: usize, ns: usize) -> Vec<f64> {
    let n0 = q.len() / nd;
    if n0 == ns {
        return q.to_vec();
    }
    let mut out = vec![0.0; ns * nd];
    for i in 0..nd {
        let c = fourier(&(0..n0).map(|s| q[s * nd + i]).collect::<Vec<_>>());
        for s in 0..ns {
            out[s * nd + i] = fourier_eval(&c, 2.0 * PI * s as f64 / ns as f64);
        }
    }
    out
}

/// The standing-wave branch and what is read from it.
#[derive(Debug, Clone)]
pub struct Branch {
    pub hopf: Hopf,
    /// Orbits in increasing q_lead(0).
    pub orbits: Vec<Orbit>,
}

impl LcoModel {
    /// The branch from the Hopf point, q_lead(0)/h = `a_step`, 2·`a_step`, … up to
    /// `a_max` (each orbit from the secant predictor of the last two).
    pub fn branch(&self, p_max: f64, a_step: f64, a_max: f64) -> Result<Branch, DonnellError> {
        let hopf = self.hopf(p_max).ok_or(DonnellError::InvalidOption {
            field: "p_max",
            value: p_max,
            reason: "no Hopf point of the dynamic coordinates up to p_max",
        })?;
        let mut orbits: Vec<Orbit> = Vec::new();
        let mut k = 1;
        while a_step * k as f64 <= a_max + 1e-12 {
            let a = a_step * k as f64;
            let guess = match orbits.len() {
                0 => self.hopf_guess(&hopf, a),
                1 => orbits[0].clone(),
                n => extrapolate(&orbits[n - 2], &orbits[n - 1], a),
            };
            orbits.push(self.orbit(a, &guess)?);
            k += 1;
        }
        Ok(Branch { hopf, orbits })
    }

    /// The fold: the least p∞ along the branch, refined by golden section on
    /// q_lead(0) between the neighbours of the sampled minimum.
    pub fn fold(&self, branch: &Branch) -> Result<Orbit, DonnellError> {
        let o = &branch.orbits;
        let k = (0..o.len())
            .min_by(|&a, &b| o[a].p_inf.total_cmp(&o[b].p_inf))
            .expect("a branch has orbits");
        if k == 0 || k + 1 == o.len() {
            return Err(DonnellError::InvalidOption {
                field: "a_max",
                value: o[o.len() - 1].a0,
                reason: "the least p∞ of the branch is at its end: no fold inside",
            });
        }
        let (mut lo, mut hi) = (o[k - 1].a0, o[k + 1].a0);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let solve = |a: f64| self.orbit(a, &extrapolate(&o[k - 1], &o[k + 1], a));
        let mut x1 = hi - g * (hi - lo);
        let mut x2 = lo + g * (hi - lo);
        let mut f1 = solve(x1)?;
        let mut f2 = solve(x2)?;
        while hi - lo > 1e-7 {
            if f1.p_inf < f2.p_inf {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - g * (hi - lo);
                f1 = solve(x1)?;
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + g * (hi - lo);
                f2 = solve(x2)?;
            }
        }
        Ok(if f1.p_inf < f2.p_inf { f1 } else { f2 })
    }

    /// The orbit at p∞ on the branch past the fold (the first sampled crossing
    /// of p∞ after the fold, then the secant in q_lead(0) to 1e-12 in p∞).
    pub fn orbit_at(&self, branch: &Branch, fold_a0: f64, p: f64) -> Result<Orbit, DonnellError> {
        let o = &branch.orbits;
        let k = (1..o.len())
            .find(|&k| o[k - 1].a0 >= fold_a0 && (o[k - 1].p_inf - p) * (o[k].p_inf - p) <= 0.0)
            .ok_or(DonnellError::InvalidOption {
                field: "p_inf",
                value: p,
                reason: "the branch past the fold does not reach this p∞",
            })?;
        let (mut a, mut b) = (o[k - 1].clone(), o[k].clone());
        for _ in 0..40 {
            let t = (p - a.p_inf) / (b.p_inf - a.p_inf);
            let x = a.a0 + t * (b.a0 - a.a0);
            let c = self.orbit(x, &extrapolate(&a, &b, x))?;
            if (c.p_inf - p).abs() < 1e-12 * p {
                return Ok(c);
            }
            if (a.p_inf - p) * (c.p_inf - p) <= 0.0 {
                b = c;
            } else {
                a = c;
            }
        }
        Err(DonnellError::InvalidOption {
            field: "p_inf",
            value: p,
            reason: "the secant on the branch did not converge",
        })
    }
}

/// Linear extrapolation of two orbits in q_lead(0) to `a` (the predictor).
fn extrapolate(o1: &Orbit, o2: &Orbit, a: f64) -> Orbit {
    let t = (a - o2.a0) / (o2.a0 - o1.a0);
    let q =
        o1.q.iter()
            .zip(&o2.q)
            .map(|(x, y)| y + t * (y - x))
            .collect();
    Orbit {
        p_inf: o2.p_inf + t * (o2.p_inf - o1.p_inf),
        omega: o2.omega + t * (o2.omega - o1.omega),
        q,
        qa: o2.qa.clone(),
        a0: a,
        amplitude: a,
        iterations: 0,
        top_share: 0.0,
    }
}

impl LcoModel {
    /// Largest |μ| of the Floquet multipliers of the reduced equations other
    /// than the trivial one (the one nearest 1): the monodromy by RK4 of
    /// `Φ̇ = A(t) Φ` along the orbit's interpolant, `steps` steps a period.
    pub fn floquet_max(&self, orbit: &Orbit, steps: usize) -> Result<f64, DonnellError> {
        let nd = self.dynamic.len();
        let ns = orbit.q.len() / nd;
        let coeffs: Vec<_> = (0..nd)
            .map(|i| fourier(&(0..ns).map(|s| orbit.q[s * nd + i]).collect::<Vec<_>>()))
            .collect();
        let state = |tau: f64| -> Vec<f64> {
            let mut y = vec![0.0; 2 * nd];
            for i in 0..nd {
                let c = &coeffs[i];
                y[i] = fourier_eval(c, tau);
                let mut v = 0.0;
                for k in 0..c.1.len() {
                    let kt = (k + 1) as f64 * tau;
                    v += (k + 1) as f64 * (-c.1[k] * kt.sin() + c.2[k] * kt.cos());
                }
                y[nd + i] = orbit.omega * v;
            }
            y
        };
        let n2 = 2 * nd;
        let mut qa = orbit.qa.first().cloned().unwrap_or_default();
        let mut a_at = |tau: f64| -> Result<Vec<f64>, DonnellError> {
            let f = self.field(orbit.p_inf, &state(tau), &qa)?;
            qa = f.qa.clone();
            let mut a = vec![0.0; n2 * n2];
            for r in 0..nd {
                a[r * n2 + nd + r] = 1.0;
                for c in 0..n2 {
                    a[(nd + r) * n2 + c] = f.jac[(r, c)];
                }
            }
            Ok(a)
        };
        let period = 2.0 * PI / orbit.omega;
        let dt = period / steps as f64;
        let dtau = 2.0 * PI / steps as f64;
        let mut phi = vec![0.0; n2 * n2];
        for i in 0..n2 {
            phi[i * n2 + i] = 1.0;
        }
        let mul = |a: &[f64], x: &[f64]| -> Vec<f64> {
            let mut out = vec![0.0; n2 * n2];
            for r in 0..n2 {
                for k in 0..n2 {
                    let v = a[r * n2 + k];
                    if v != 0.0 {
                        for c in 0..n2 {
                            out[r * n2 + c] += v * x[k * n2 + c];
                        }
                    }
                }
            }
            out
        };
        let mut a0 = a_at(0.0)?;
        for s in 0..steps {
            let tau = s as f64 * dtau;
            let am = a_at(tau + 0.5 * dtau)?;
            let a1 = a_at(tau + dtau)?;
            let k1 = mul(&a0, &phi);
            let t: Vec<f64> = phi.iter().zip(&k1).map(|(p, k)| p + 0.5 * dt * k).collect();
            let k2 = mul(&am, &t);
            let t: Vec<f64> = phi.iter().zip(&k2).map(|(p, k)| p + 0.5 * dt * k).collect();
            let k3 = mul(&am, &t);
            let t: Vec<f64> = phi.iter().zip(&k3).map(|(p, k)| p + dt * k).collect();
            let k4 = mul(&a1, &t);
            for i in 0..n2 * n2 {
                phi[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            a0 = a1;
        }
        let m = Mat::<f64>::from_fn(n2, n2, |r, c| phi[r * n2 + c]);
        let mu: Vec<faer::c64> = m.eigenvalues().map_err(|_| DonnellError::InvalidOption {
            field: "monodromy",
            value: f64::NAN,
            reason: "eigenvalues did not converge",
        })?;
        let trivial = (0..mu.len())
            .min_by(|&a, &b| (mu[a] - 1.0).norm().total_cmp(&(mu[b] - 1.0).norm()))
            .expect("a monodromy has eigenvalues");
        Ok((0..mu.len())
            .filter(|&k| k != trivial)
            .map(|k| mu[k].norm())
            .fold(0.0, f64::max))
    }

    /// `y_D` after one period of RK4 on the reduced equations from the orbit's
    /// first sample (the consistency check of an orbit: it returns to itself).
    pub fn period_return(&self, orbit: &Orbit, steps: usize) -> Result<Vec<f64>, DonnellError> {
        let nd = self.dynamic.len();
        let ns = orbit.q.len() / nd;
        let d = diff_matrix(ns);
        let mut y: Vec<f64> = (0..2 * nd)
            .map(|k| {
                if k < nd {
                    orbit.q[k]
                } else {
                    orbit.omega
                        * (0..ns)
                            .map(|t| d[t] * orbit.q[t * nd + k - nd])
                            .sum::<f64>()
                }
            })
            .collect();
        let dt = 2.0 * PI / orbit.omega / steps as f64;
        let mut qa = orbit.qa.first().cloned().unwrap_or_default();
        let mut err = None;
        for _ in 0..steps {
            let mut f = |y: &[f64], dy: &mut [f64]| match self.field(orbit.p_inf, y, &qa) {
                Ok(f) => {
                    qa = f.qa;
                    dy[..nd].copy_from_slice(&y[nd..]);
                    dy[nd..].copy_from_slice(&f.acc);
                }
                Err(e) => {
                    err = Some(e);
                    dy.iter_mut().for_each(|v| *v = f64::NAN);
                }
            };
            rk4_step(&mut f, &mut y, dt);
        }
        match err {
            Some(e) => Err(e),
            None => Ok(y),
        }
    }
}
