//! Geometric nonlinearity of the shell in the modal basis:
//! the cubic and quartic membrane strain energy of Donnell's or Sanders–Koiter's
//! nonlinear strains, with the in-plane field relaxed by static condensation.
//!
//! ```text
//! ε = ε_L + ε_N,   ε_L = (u,x, (v,θ + w)/R, u,θ/R + v,x)           (the kernel's Sanders membrane strains)
//! ε_N = ½ H[s, s]:  Donnell         s = (w,x, w,θ/R, 0)
//!                   Sanders–Koiter  s = (w,x, (w,θ − v)/R, φ),  φ = ½ (v,x − u,θ/R)
//! ε_N,x = ½ s₁² + ½ s₃²,  ε_N,θ = ½ s₂² + ½ s₃²,  γ_N = s₁ s₂     (Donnell 1934; Sanders 1963;
//!                                                               Amabili 2008, §1.3–1.4)
//! U = ½ ∫∫ εᵀ P_m ε dA + bending  =  U_L + C + Q
//! C = ∫∫ ε_Lᵀ P_m ε_N dA   (cubic),   Q = ½ ∫∫ ε_Nᵀ P_m ε_N dA   (quartic)
//! P_m = D [[1, ν, 0], [ν, 1, 0], [0, 0, (1−ν)/2]],   D = Eh/(1−ν²)   (seed Eq. 2)
//! ```
//!
//! The bending strains stay linear (the kernel's Sanders curvatures), so the
//! quadratic energy `U_L` is the FE stiffness already in the modal ω².
//!
//! **In-plane relaxation.** The displacement is `d = Σ q_j φ_j + Σ p_k ψ_k`: the
//! dynamic (radial) modes φ of the basis, and in-plane fields ψ (u, v; w = 0)
//! of every harmonic that products of two dynamic modes produce (0, n, 2n, … ;
//! cos and sin), whose inertia is neglected, as Donnell's stress function
//! neglects it. ψ are Legendre polynomials in x ([`InplaneBasis::Legendre`]),
//! made K-orthogonal to the dynamic modes and orthonormal in the stiffness
//! (κ_k = 1), and `∂U/∂p_k = 0` gives, to quartic order in q,
//!
//! ```text
//! p_k = −f_k(q)/κ_k,   f_k(q) = ∂C/∂p_k |_{p=0}   (a quadratic form in q)
//! U_eff(q) = ½ Σ m_j ω_j² q_j² + C(q) + Q(q) − ½ Σ_k f_k(q)² / κ_k
//! ```
//!
//! (the terms left out are O(q⁵)). Without ψ a basis of radial modes locks the
//! membrane strains of w² and hardens spuriously. The FE
//! system's own in-plane modes ([`InplaneBasis::FeModes`]) relax them only as
//! the mesh is refined: the hybrid element's displacement functions are
//! exponentials of rate ~k/R, poor at the smooth relaxation fields (seed shell,
//! (1, 23) alone, A/h = 0.1: ω_NL/ω − 1 = +1.22e-2 locked, +1.14e-2 / +1.03e-2 /
//! +7.3e-3 with FE in-plane modes on 20 / 40 / 80 elements, +7.14e-3 Legendre).
//! The axisymmetric radial modes come from a Legendre Ritz space too
//! ([`super::basis::ritz_axisymmetric_modes`], see `BasisSpec::axisymmetric_ritz`).
//!
//! **Integration.** Every field of a mode is `X(x) Θ(θ)` with `Θ` one of
//! `cos kθ, sin kθ, −cos kθ, 1`: θ-integrals of products of 3 or 4 factors are
//! exact (uniform rule of more points than the total degree), x-integrals are
//! Gauss–Legendre on every element ([`super::modes::AxialRule`]). The potential
//! is stored as symmetric polynomial coefficients over sorted multi-indices
//! (`V₃`, `V₄`) and the generalized forces are their exact derivatives, so the
//! force tensors are symmetric as derivatives of one potential by construction.
//!
//! **Cost** (measured, 16 modes of the seed shell, 20 elements): the force
//! rows of the lead-reachable modes hold 451 quadratic + 2289 cubic entries;
//! evaluating the rotations at the 320 × 188 points of an exact (x, θ) rule and
//! projecting back costs ≥ 2.7 ms per call, the rows 2.7 µs: tensors, ~1000×
//! cheaper. The integrators contract them as dense blocks over monomials
//! ([`super::rows::BlockRows`], 8 blocks): 1.2 µs against 2.8–3.5 µs for
//! the sparse rows on a loaded machine (`structure_forces_*` in
//! `cargo bench --bench nonlinear`); one backbone point (A/h = 1, 16 modes)
//! 55–61 ms there against 176–182 ms before (44 ms on a quiet machine then).
//!
//! Mode trig convention (SPEC §2): the cos family has `u = U cos kθ`,
//! `v = V sin kθ`, `w = W cos kθ`; the companion `u = U sin kθ`, `v = −V cos kθ`,
//! `w = W sin kθ`; k = 0 has `v = V` (torsion). With `Θ_c` the factor of u and w
//! and `Θ_s` that of v, `Θ_c' = −k Θ_s` for all three.

use super::modes::{AxialRule, BasisMode, Trig, radial_fraction};
use super::rows::{BlockRows, SparseRows};
use crate::error::Result;
use crate::shell::element::{FIELDS, U, UX, V, VX, W, WX};
use crate::shell::{Prestress, StructuralSystem, invalid};
use std::collections::HashMap;
use std::f64::consts::PI;

/// Which strain–displacement relations the structure uses (`[nonlinear] structure`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StructureModel {
    /// Linear strains: the structure adds nothing to the modal equations.
    Linear,
    /// Donnell's nonlinear strains (w,x², (w,θ/R)², w,x w,θ/R).
    Donnell,
    /// Sanders–Koiter's: rotations `(w,θ − v)/R` and the in-plane rotation φ.
    SandersKoiter,
}

impl StructureModel {
    pub fn as_str(self) -> &'static str {
        match self {
            StructureModel::Linear => "linear",
            StructureModel::Donnell => "donnell",
            StructureModel::SandersKoiter => "sanders-koiter",
        }
    }
}

impl std::str::FromStr for StructureModel {
    type Err = crate::error::Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "linear" => Ok(Self::Linear),
            "donnell" => Ok(Self::Donnell),
            "sanders-koiter" => Ok(Self::SandersKoiter),
            _ => Err(invalid(
                "nonlinear.structure",
                format!("{s:?}"),
                "expected \"linear\", \"donnell\" or \"sanders-koiter\"",
            )),
        }
    }
}

/// Options of the structural nonlinearity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StructureOptions {
    pub model: StructureModel,
    /// Harmonics (as multiples j·n, j = 0..=4) whose in-plane modes are
    /// condensed; all `true` (the default) relaxes every harmonic the quadratic
    /// strains of the basis reach. All `false`: the locked model (for comparison).
    pub inplane_harmonics: [bool; 5],
    /// The in-plane relaxation space of each harmonic.
    pub inplane: InplaneBasis,
    /// Also condense an axisymmetric radial field `w₀ = b(ξ) P_j` (Legendre,
    /// same degree) with the in-plane ones: the quasi-static axisymmetric
    /// response, whose breathing frequencies lie far above twice those of n.
    pub condense_axisymmetric_w: bool,
    /// Before the Legendre condensation, give each dynamic mode the static
    /// in-plane field of its own w in the in-plane space of its family,
    /// `φ' = φ − Σ_k ψ_k (K_ψψ⁺ K_ψφ)_k` (`complete_inplane_statically`):
    /// then `K(φ', ψ) = 0`, the K-orthogonalisation of `legendre_inplane`
    /// leaves ψ as it is, and the condensed fields stay purely in-plane
    /// (w = 0), as in Donnell's stress-function and displacement models.
    /// The completion minimises the FE element's stiffness form, which has
    /// Sanders' curvatures (u and v in the changes of curvature), not
    /// Donnell's: the first-order split of the double pair under w₀ = A sin ξ cos 2nθ is
    /// then 0.2170 where Donnell's membrane relaxation gives 0.3271 (seed
    /// shell, n = 23, A0/h = 0.05; the independent reference
    /// `reference::donnell_imperfect` gives both, docs/imperfections.md).
    ///
    /// On by default, because it is the consistent reduction under flow: with
    /// it q_j is exactly the amplitude of w_j, every radial displacement
    /// carries its radial inertia and the piston pressure, and the condensed
    /// fields (no w) take no work from the pressure, so condensing them
    /// statically is exact under the quasi-static in-plane approximation. The
    /// limit cycles then agree with the independent Donnell reference (fold
    /// p/p_c within 3e-4 and A/h within 3e-3 at n = 24 and 21). `false` is
    /// kept to reproduce the former treatment for comparison.
    ///
    /// Without it (`false`, the model of the results shipped before it
    /// became the default) the FE modes keep their in-plane parts, which carry their
    /// in-plane inertia, so `K(φ, ψ) ≈ ω² M(φ, ψ) ≠ 0` and
    /// `ψ' = ψ − Σ φ K(φ, ψ)/(ω² m)` holds radial displacement in the shapes of the
    /// dynamic modes themselves: w that the piston forces (computed from
    /// `Σ q_j w_j`) neither see nor load. The free structure hardly notices
    /// (the thin-shell backbones of tests/nonlinear_donnell_reference.rs move
    /// ≤ 2e-3 of ω_NL/ω − 1 away from its zero crossing), the flutter
    /// limit cycles do: seed shell, n = 24, pm = 0, 4/2/12 modes, the fold
    /// moves from 0.788227 to 0.807802 p_c, onto the independent Donnell
    /// reference's 0.807535 (tests/reference_donnell_lco.rs). The completion
    /// changes the modal stiffness `K(φ, φ)` by ≤ 3e-7 there; the basis keeps
    /// the FE ω² and masses.
    pub static_inplane_modes: bool,
}

/// The in-plane fields `(u, v)` (w = 0) condensed for each harmonic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InplaneBasis {
    /// `U, V = b(ξ) P_j(2ξ − 1)`, j = 0..=degree, ξ = x/L: shifted Legendre
    /// polynomials, `b` vanishing at ends that fix the component (the default:
    /// smooth fields, spectral convergence in the degree).
    Legendre { degree: usize },
    /// [`Self::Legendre`] at the degree sized to the basis,
    /// [`Self::degree_for`] of its modes of cos nθ and its axisymmetric
    /// modes (the default; a study's degree for the same counts).
    LegendreForBasis,
    /// The in-plane (radial energy fraction < ½) modes of the hybrid FE system
    /// of each harmonic, lowest first (`None`: all). Their displacement functions
    /// are exponentials of rate ~k/R, which represent the smooth relaxation
    /// fields poorly: this converges only as the mesh is refined (kept for the
    /// comparison with the Ritz modes).
    FeModes { count: Option<usize> },
}

impl InplaneBasis {
    /// The Legendre degree sized to a basis of `axial` modes of n and
    /// `axisymmetric` modes of n = 0: `axial + axisymmetric`
    /// (the highest axial order of the products that load the in-plane
    /// fields, a mode of n with an axisymmetric one), within
    /// [`Self::MIN_DEGREE`]..=[`Self::MAX_DEGREE`].
    ///
    /// ```text
    /// seed shell, 12/2/20 modes, fold p/p_c at degree 16 / 24 / 32 / 40 (tests/nonlinear_inplane_degree.rs)
    ///   n = 24, pm = 0    0.835933 / 0.768530 / 0.766230 / 0.766121
    ///   n = 26, pm = 0.5  0.874200 / 0.870887 / 0.870699 / 0.870699
    /// ```
    ///
    /// Degree 16, the fixed degree before this rule, cannot hold the
    /// products of the lead (sin ξ) with the axisymmetric modes up to
    /// sin 20ξ; 32 (this rule's for 12/2/20) is within 1.1e-4 of 40.
    pub fn degree_for(axial: usize, axisymmetric: usize) -> usize {
        (axial + axisymmetric).clamp(Self::MIN_DEGREE, Self::MAX_DEGREE)
    }

    /// [`Self::LegendreForBasis`] resolved for `basis`; any other as it is.
    pub fn for_basis(self, basis: &[BasisMode]) -> Self {
        if self != Self::LegendreForBasis {
            return self;
        }
        // The modes of cos nθ (n the least nonzero wave number of the basis:
        // not those of 2n), as a study counts its `axial_modes`.
        let n = basis.iter().map(|m| m.n).filter(|&k| k > 0).min();
        let count = |k: usize| {
            basis
                .iter()
                .filter(|m| m.n == k && m.trig == Trig::Cos)
                .count()
        };
        Self::Legendre {
            degree: Self::degree_for(n.map_or(0, count), count(0)),
        }
    }

    /// The least degree [`Self::degree_for`] gives (the fixed degree of the
    /// studies before it).
    pub const MIN_DEGREE: usize = 16;
    /// The largest degree a study may ask (`nonlinear.inplane_degree`).
    pub const MAX_DEGREE: usize = 60;
}

impl Default for StructureOptions {
    fn default() -> Self {
        Self {
            model: StructureModel::Linear,
            inplane_harmonics: [true; 5],
            inplane: InplaneBasis::LegendreForBasis,
            condense_axisymmetric_w: false,
            static_inplane_modes: true,
        }
    }
}

impl StructureOptions {
    pub fn donnell() -> Self {
        Self {
            model: StructureModel::Donnell,
            ..Default::default()
        }
    }
}

/// Circumferential factor of a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ThetaFn {
    Cos(usize),
    Sin(usize),
    NegCos(usize),
    One,
}

impl ThetaFn {
    fn eval(self, t: f64) -> f64 {
        match self {
            ThetaFn::Cos(k) => (k as f64 * t).cos(),
            ThetaFn::Sin(k) => (k as f64 * t).sin(),
            ThetaFn::NegCos(k) => -(k as f64 * t).cos(),
            ThetaFn::One => 1.0,
        }
    }
    fn harmonic(self) -> usize {
        match self {
            ThetaFn::Cos(k) | ThetaFn::Sin(k) | ThetaFn::NegCos(k) => k,
            ThetaFn::One => 0,
        }
    }
}

/// `(Θ_c, Θ_s)` of a mode of harmonic k and family trig (module docs).
pub fn theta_pair(k: usize, trig: Trig) -> (ThetaFn, ThetaFn) {
    if k == 0 {
        return (ThetaFn::One, ThetaFn::One);
    }
    match trig {
        Trig::Cos => (ThetaFn::Cos(k), ThetaFn::Sin(k)),
        Trig::Sin => (ThetaFn::Sin(k), ThetaFn::NegCos(k)),
    }
}

/// The fields of one mode at the axial quadrature points.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeFields {
    pub harmonic: usize,
    pub trig: Trig,
    /// `(Θ_c, Θ_s)`.
    pub theta: (ThetaFn, ThetaFn),
    /// `(u, u,x, v, v,x, w, w,x, w,xx)` amplitudes at each point.
    pub raw: Vec<[f64; FIELDS]>,
    /// Linear membrane strains `(E_x, E_θ, G)`: factors Θ_c, Θ_c, Θ_s.
    pub strain: [Vec<f64>; 3],
    /// Rotations `s` (module docs): factors Θ_c, Θ_s, Θ_s.
    pub slope: [Vec<f64>; 3],
}

impl ModeFields {
    /// Fields of the global dof vector `dofs` of `sys` (harmonic `sys.n`).
    pub fn new(
        sys: &StructuralSystem,
        rule: &AxialRule,
        dofs: &[f64],
        trig: Trig,
        model: StructureModel,
    ) -> Self {
        let mut raw = Vec::with_capacity(rule.x.len());
        for &x in &rule.x {
            let (e, shape) = sys.field_shape_at(x);
            let mut f = [0.0; FIELDS];
            for (row, o) in f.iter_mut().enumerate() {
                *o = (0..8).map(|c| shape[row][c] * dofs[4 * e + c]).sum();
            }
            raw.push(f);
        }
        Self::from_raw(sys.n, trig, raw, sys.shell.radius, model)
    }

    /// Strains and rotations of the raw fields of harmonic `harmonic`.
    pub fn from_raw(
        harmonic: usize,
        trig: Trig,
        raw: Vec<[f64; FIELDS]>,
        r: f64,
        model: StructureModel,
    ) -> Self {
        let k = harmonic as f64;
        let col = |g: &dyn Fn(&[f64; FIELDS]) -> f64| raw.iter().map(g).collect::<Vec<f64>>();
        let strain = [
            col(&|f| f[UX]),
            col(&|f| (k * f[V] + f[W]) / r),
            col(&|f| -k * f[U] / r + f[VX]),
        ];
        let slope = match model {
            StructureModel::SandersKoiter => [
                col(&|f| f[WX]),
                col(&|f| (-k * f[W] - f[V]) / r),
                col(&|f| 0.5 * (f[VX] + k * f[U] / r)),
            ],
            _ => [
                col(&|f| f[WX]),
                col(&|f| -k * f[W] / r),
                vec![0.0; raw.len()],
            ],
        };
        Self {
            harmonic,
            trig,
            theta: theta_pair(harmonic, trig),
            raw,
            strain,
            slope,
        }
    }

    /// `Σ c_i f_i` of fields of one harmonic and trig family.
    pub fn combination(parts: &[(&ModeFields, f64)], r: f64, model: StructureModel) -> Self {
        let first = parts[0].0;
        let mut raw = vec![[0.0; FIELDS]; first.raw.len()];
        for (f, c) in parts {
            for (o, v) in raw.iter_mut().zip(&f.raw) {
                for (a, b) in o.iter_mut().zip(v) {
                    *a += c * b;
                }
            }
        }
        Self::from_raw(first.harmonic, first.trig, raw, r, model)
    }

    /// Linear (Sanders) strain energy form `∫∫ fᵀ (BᵀPB + kI) g dA` of two
    /// fields of one family, θ exact (π, or 2π for k = 0), x by the rule.
    pub fn stiffness_with(
        &self,
        other: &ModeFields,
        form: &crate::shell::element::FieldForm,
        rule: &AxialRule,
        r: f64,
    ) -> f64 {
        let theta = if self.harmonic == 0 { 2.0 * PI } else { PI };
        let mut acc = 0.0;
        for (g, w) in rule.weight.iter().enumerate() {
            let (a, b) = (&self.raw[g], &other.raw[g]);
            let mut s = 0.0;
            for i in 0..FIELDS {
                if a[i] == 0.0 {
                    continue;
                }
                for j in 0..FIELDS {
                    s += a[i] * form[i][j] * b[j];
                }
            }
            acc += s * w;
        }
        acc * theta * r
    }

    /// θ factor of strain component t (Θ_c, Θ_c, Θ_s).
    fn strain_theta(&self, t: usize) -> ThetaFn {
        if t < 2 { self.theta.0 } else { self.theta.1 }
    }
    /// θ factor of rotation u (Θ_c, Θ_s, Θ_s).
    pub(super) fn slope_theta(&self, u: usize) -> ThetaFn {
        if u == 0 { self.theta.0 } else { self.theta.1 }
    }
}

/// Exact `∫₀^{2π} Π Θ dθ` of up to four factors, cached.
#[derive(Debug, Default)]
pub(super) struct ThetaIntegrals {
    cache: HashMap<Vec<ThetaFn>, f64>,
}

impl ThetaIntegrals {
    pub(super) fn get(&mut self, fns: &[ThetaFn]) -> f64 {
        let mut key = fns.to_vec();
        key.sort();
        if let Some(&v) = self.cache.get(&key) {
            return v;
        }
        // A product of harmonics k_i is a trigonometric polynomial of degree
        // ≤ Σ k_i: a uniform rule of Σ k_i + 1 points integrates it exactly.
        let m = key.iter().map(|f| f.harmonic()).sum::<usize>() + 1;
        let h = 2.0 * PI / m as f64;
        let mut acc = 0.0;
        for j in 0..m {
            let t = j as f64 * h;
            acc += key.iter().map(|f| f.eval(t)).product::<f64>();
        }
        let v = acc * h;
        let v = if v.abs() < 1e-11 { 0.0 } else { v };
        self.cache.insert(key, v);
        v
    }
}

/// `½ H_t[s_a, s_b]` of two modes: for each membrane component t, up to four
/// terms `X(x) Θ_1(θ) Θ_2(θ)`.
pub(super) struct PairStrain {
    pub(super) terms: [Vec<(ThetaFn, ThetaFn, Vec<f64>)>; 3],
}

/// Nonzero entries `(t, u, v, h)` of `½ H_t,uv` (module docs; symmetric in u, v).
pub(super) fn half_h(model: StructureModel) -> Vec<(usize, usize, usize, f64)> {
    let mut h = vec![
        (0, 0, 0, 0.5),
        (1, 1, 1, 0.5),
        (2, 0, 1, 0.5),
        (2, 1, 0, 0.5),
    ];
    if model == StructureModel::SandersKoiter {
        h.push((0, 2, 2, 0.5));
        h.push((1, 2, 2, 0.5));
    }
    h
}

pub(super) fn pair_strain(
    a: &ModeFields,
    b: &ModeFields,
    h: &[(usize, usize, usize, f64)],
) -> PairStrain {
    let mut terms: [Vec<(ThetaFn, ThetaFn, Vec<f64>)>; 3] = Default::default();
    for &(t, u, v, c) in h {
        let (xa, xb) = (&a.slope[u], &b.slope[v]);
        if xa.iter().all(|&z| z == 0.0) || xb.iter().all(|&z| z == 0.0) {
            continue;
        }
        let (ta, tb) = (a.slope_theta(u), b.slope_theta(v));
        let vals: Vec<f64> = xa.iter().zip(xb).map(|(p, q)| c * p * q).collect();
        match terms[t].iter_mut().find(|e| e.0 == ta && e.1 == tb) {
            Some(e) => e.2.iter_mut().zip(&vals).for_each(|(x, y)| *x += y),
            None => terms[t].push((ta, tb, vals)),
        }
    }
    PairStrain { terms }
}

/// The condensed nonlinear structural potential of one basis and its forces.
#[derive(Debug, Clone, PartialEq)]
pub struct StructureTensors {
    pub model: StructureModel,
    pub modes: usize,
    /// `C(q) = Σ c q_i q_j q_k` over sorted `i ≤ j ≤ k`.
    pub cubic_potential: Vec<([u16; 3], f64)>,
    /// `Q_eff(q) = Σ d q_i q_j q_k q_l` over sorted `i ≤ j ≤ k ≤ l`.
    pub quartic_potential: Vec<([u16; 4], f64)>,
    /// `∂C/∂q_i` and `∂Q_eff/∂q_i` as sparse rows (entries over sorted indices).
    pub quadratic: SparseRows<2>,
    pub cubic: SparseRows<3>,
    /// The same rows as dense blocks (the form the integrators contract).
    pub blocks: BlockRows,
    /// The Hessian `∂²(C + Q_eff)/∂q_i∂q_j` as dense blocks over the
    /// variables `(q, 1)`: row `i·N + j`, linear terms as monomials `q_a · 1`
    /// (`None` past 255 modes, where the rows' u16 indices end: the sparse
    /// gradients of the rows serve).
    pub hessian: Option<BlockRows>,
    /// In-plane modes condensed.
    pub condensed: usize,
}

/// Membrane elasticity `P_m` (seed Eq. 2).
pub(super) fn membrane_p(d: f64, nu: f64) -> [[f64; 3]; 3] {
    [
        [d, nu * d, 0.0],
        [nu * d, d, 0.0],
        [0.0, 0.0, 0.5 * (1.0 - nu) * d],
    ]
}

/// `Σ_r e_a^r P_rt` (×R×weight) for t = 0..3, with its θ factor.
pub(super) fn weighted_stress(
    a: &ModeFields,
    p: &[[f64; 3]; 3],
    wr: &[f64],
) -> [(ThetaFn, Vec<f64>); 3] {
    std::array::from_fn(|t| {
        let vals = (0..wr.len())
            .map(|g| (0..3).map(|r| a.strain[r][g] * p[r][t]).sum::<f64>() * wr[g])
            .collect();
        (a.strain_theta(t), vals)
    })
}

/// `∫∫ ε_L(a)ᵀ P ½H[s_b, s_c] dA` with the stress of a pre-weighted.
pub(super) fn cubic_integral(
    stress: &[(ThetaFn, Vec<f64>); 3],
    pair: &PairStrain,
    th: &mut ThetaIntegrals,
) -> f64 {
    let mut acc = 0.0;
    for t in 0..3 {
        let (ts, ref ys) = stress[t];
        for (t1, t2, xs) in &pair.terms[t] {
            let ti = th.get(&[ts, *t1, *t2]);
            if ti != 0.0 {
                acc += ti * ys.iter().zip(xs).map(|(y, x)| y * x).sum::<f64>();
            }
        }
    }
    acc
}

/// Could harmonics `ka` and `kb ± kc` match (θ selection rule of a triple)?
pub(super) fn triple_allowed(ka: usize, kb: usize, kc: usize) -> bool {
    ka == kb + kc || ka == kb.abs_diff(kc)
}

pub(super) fn quad_allowed(k: [usize; 4]) -> bool {
    let [a, b, c, d] = k.map(|v| v as i64);
    [1i64, -1].iter().any(|&sb| {
        [1i64, -1].iter().any(|&sc| {
            [1i64, -1]
                .iter()
                .any(|&sd| a + sb * b + sc * c + sd * d == 0)
        })
    })
}

pub(super) fn sorted<const K: usize>(mut idx: [usize; K]) -> [u16; K] {
    idx.sort();
    idx.map(|v| v as u16)
}

impl StructureTensors {
    /// Builds the condensed potential for the dynamic `basis` (fields `dynamic`,
    /// in the same order) and the in-plane modes `inplane` with stiffness κ.
    pub fn new(
        model: StructureModel,
        dynamic: &[ModeFields],
        inplane: &[(ModeFields, f64)],
        membrane: f64,
        nu: f64,
        rule: &AxialRule,
        radius: f64,
    ) -> Self {
        let n = dynamic.len();
        let p = membrane_p(membrane, nu);
        let h = half_h(model);
        let wr: Vec<f64> = rule.weight.iter().map(|w| w * radius).collect();
        let mut th = ThetaIntegrals::default();
        let mut v3: HashMap<[u16; 3], f64> = HashMap::new();
        let mut v4: HashMap<[u16; 4], f64> = HashMap::new();
        // Pair strains of the dynamic modes, b ≤ c.
        let pairs: Vec<(usize, usize)> = (0..n).flat_map(|b| (b..n).map(move |c| (b, c))).collect();
        let pair_fields: Vec<PairStrain> = pairs
            .iter()
            .map(|&(b, c)| pair_strain(&dynamic[b], &dynamic[c], &h))
            .collect();
        let stress: Vec<[(ThetaFn, Vec<f64>); 3]> = dynamic
            .iter()
            .map(|a| weighted_stress(a, &p, &wr))
            .collect();
        let k_of = |m: &ModeFields| m.harmonic;
        // Cubic: C(q) = Σ_{a,b,c} K_abc q_a q_b q_c, K_abc = K_acb.
        for a in 0..n {
            for (pi, &(b, c)) in pairs.iter().enumerate() {
                if !triple_allowed(k_of(&dynamic[a]), k_of(&dynamic[b]), k_of(&dynamic[c])) {
                    continue;
                }
                let v = cubic_integral(&stress[a], &pair_fields[pi], &mut th);
                if v != 0.0 {
                    let mult = if b == c { 1.0 } else { 2.0 };
                    *v4_or(&mut v3, sorted([a, b, c])) += mult * v;
                }
            }
        }
        // Quartic: Q = ½ Σ_{ab,cd} q⁴ ∫ n_abᵀ P n_cd dA.
        for (p1, &(a, b)) in pairs.iter().enumerate() {
            for (p2, &(c, d)) in pairs.iter().enumerate().skip(p1) {
                let ks = [a, b, c, d].map(|i| k_of(&dynamic[i]));
                if !quad_allowed(ks) {
                    continue;
                }
                let (f1, f2) = (&pair_fields[p1], &pair_fields[p2]);
                let mut g = 0.0;
                for t in 0..3 {
                    for s in 0..3 {
                        if p[t][s] == 0.0 {
                            continue;
                        }
                        for (ta, tb, xa) in &f1.terms[t] {
                            for (tc, td, xc) in &f2.terms[s] {
                                let ti = th.get(&[*ta, *tb, *tc, *td]);
                                if ti != 0.0 {
                                    let x: f64 = (0..wr.len()).map(|q| xa[q] * xc[q] * wr[q]).sum();
                                    g += p[t][s] * ti * x;
                                }
                            }
                        }
                    }
                }
                if g != 0.0 {
                    let w1 = if a == b { 1.0 } else { 2.0 };
                    let w2 = if c == d { 1.0 } else { 2.0 };
                    let twice = if p1 == p2 { 1.0 } else { 2.0 };
                    *v4_or(&mut v4, sorted([a, b, c, d])) += 0.5 * twice * w1 * w2 * g;
                }
            }
        }
        // Condensation: f_k(q) = Σ_{b,c} F_k,bc q_b q_c,
        // F_k,bc = K_kbc + K_bkc + K_ckb (module docs).
        let mut condensed = 0;
        for (psi, kappa) in inplane {
            let kk = psi.harmonic;
            let mut f: Vec<(usize, f64)> = Vec::new();
            let s_psi = weighted_stress(psi, &p, &wr);
            // K_kbc: the in-plane mode's own strain against the pair strain.
            for (pi, &(b, c)) in pairs.iter().enumerate() {
                if !triple_allowed(kk, k_of(&dynamic[b]), k_of(&dynamic[c])) {
                    continue;
                }
                let v = cubic_integral(&s_psi, &pair_fields[pi], &mut th);
                if v != 0.0 {
                    f.push((pi, v));
                }
            }
            // K_bkc + K_ckb: its rotations in the nonlinear strain.
            let has_slope = psi.slope.iter().any(|s| s.iter().any(|&z| z != 0.0));
            if has_slope {
                let mixed: Vec<Option<PairStrain>> = (0..n)
                    .map(|c| {
                        (0..n)
                            .any(|b| triple_allowed(k_of(&dynamic[b]), kk, k_of(&dynamic[c])))
                            .then(|| pair_strain(psi, &dynamic[c], &h))
                    })
                    .collect();
                for (pi, &(b, c)) in pairs.iter().enumerate() {
                    let mut v = 0.0;
                    for (x, y) in [(b, c), (c, b)] {
                        if let Some(m) = &mixed[y] {
                            if triple_allowed(k_of(&dynamic[x]), kk, k_of(&dynamic[y])) {
                                v += cubic_integral(&stress[x], m, &mut th);
                            }
                        }
                    }
                    if v != 0.0 {
                        match f.iter_mut().find(|e| e.0 == pi) {
                            Some(e) => e.1 += v,
                            None => f.push((pi, v)),
                        }
                    }
                }
            }
            if f.is_empty() {
                continue;
            }
            condensed += 1;
            // −½ f_k² / κ_k, f_k = Σ_{pairs} w_p F_p q^p.
            for (i1, &(pa, fa)) in f.iter().enumerate() {
                for &(pb, fb) in &f[i1..] {
                    let ((a, b), (c, d)) = (pairs[pa], pairs[pb]);
                    let w1 = if a == b { 1.0 } else { 2.0 };
                    let w2 = if c == d { 1.0 } else { 2.0 };
                    let twice = if pa == pb { 1.0 } else { 2.0 };
                    *v4_or(&mut v4, sorted([a, b, c, d])) -=
                        0.5 * twice * w1 * w2 * fa * fb / kappa;
                }
            }
        }
        let mut cubic_potential: Vec<([u16; 3], f64)> = v3.into_iter().collect();
        cubic_potential.sort_by(|x, y| x.0.cmp(&y.0));
        let mut quartic_potential: Vec<([u16; 4], f64)> = v4.into_iter().collect();
        quartic_potential.sort_by(|x, y| x.0.cmp(&y.0));
        let quadratic = derivative_rows(n, &cubic_potential);
        let cubic = derivative_rows(n, &quartic_potential);
        Self {
            model,
            modes: n,
            cubic_potential,
            quartic_potential,
            blocks: BlockRows::new(&quadratic, &cubic, n),
            hessian: hessian_blocks(n, &quadratic, &cubic),
            quadratic,
            cubic,
            condensed,
        }
    }

    /// `∂(C + Q_eff)/∂q_i` into `out` (N entries), by the dense blocks.
    #[inline]
    pub fn forces(&self, q: &[f64], out: &mut [f64]) {
        out[..self.modes].iter_mut().for_each(|o| *o = 0.0);
        self.blocks.accumulate(q, out);
    }

    /// `out_i −= scale_i ∂(C + Q_eff)/∂q_i` (the right-hand side's structural term).
    #[inline]
    pub fn subtract_scaled(&self, q: &[f64], scale: &[f64], out: &mut [f64]) {
        let mut f = [0.0; 64];
        let mut heap = Vec::new();
        let f = if self.modes <= 64 {
            &mut f[..self.modes]
        } else {
            heap.resize(self.modes, 0.0);
            &mut heap[..]
        };
        self.forces(q, f);
        for (i, o) in out.iter_mut().enumerate().take(self.modes) {
            *o -= scale[i] * f[i];
        }
    }

    /// `J_ij −= scale_i ∂²(C + Q_eff)/∂q_i∂q_j` for the rows `rows` (the
    /// Jacobian of [`Self::subtract_scaled`]; columns j < N of `j`).
    pub fn add_jacobian(&self, q: &[f64], rows: &[usize], scale: &[f64], j: &mut faer::Mat<f64>) {
        let n = self.modes;
        if let Some(hessian) = &self.hessian {
            let mut z = Vec::with_capacity(n + 1);
            z.extend_from_slice(&q[..n]);
            z.push(1.0);
            let mut h = vec![0.0; n * n];
            hessian.accumulate(&z, &mut h);
            for &i in rows {
                let s = -scale[i];
                for (c, v) in h[i * n..(i + 1) * n].iter().enumerate() {
                    j[(i, c)] += s * v;
                }
            }
            return;
        }
        let mut row = vec![0.0; n];
        for &i in rows {
            row.iter_mut().for_each(|v| *v = 0.0);
            self.quadratic.add_row_gradient(i, q, -scale[i], &mut row);
            self.cubic.add_row_gradient(i, q, -scale[i], &mut row);
            for (c, v) in row.iter().enumerate() {
                j[(i, c)] += v;
            }
        }
    }

    /// `C(q) + Q_eff(q)`: the strain energy beyond the quadratic one.
    pub fn energy(&self, q: &[f64]) -> f64 {
        let c: f64 = self
            .cubic_potential
            .iter()
            .map(|(i, v)| v * i.iter().map(|&k| q[k as usize]).product::<f64>())
            .sum();
        let d: f64 = self
            .quartic_potential
            .iter()
            .map(|(i, v)| v * i.iter().map(|&k| q[k as usize]).product::<f64>())
            .sum();
        c + d
    }

    /// Rows that the structure activates from `active`: row i has an entry
    /// whose indices are all active.
    pub fn activates(&self, i: usize, active: &[bool]) -> bool {
        let s = &self.quadratic;
        let c = &self.cubic;
        (s.row_start[i]..s.row_start[i + 1]).any(|e| s.idx[e].iter().all(|&k| active[k as usize]))
            || (c.row_start[i]..c.row_start[i + 1])
                .any(|e| c.idx[e].iter().all(|&k| active[k as usize]))
    }

    /// The same forces without the entries outside `active` (exact on states
    /// that vanish outside it).
    pub fn restricted(&self, active: &[bool]) -> Self {
        let on = |idx: &[u16]| idx.iter().all(|&k| active[k as usize]);
        let cubic_potential: Vec<_> = self
            .cubic_potential
            .iter()
            .filter(|e| on(&e.0))
            .cloned()
            .collect();
        let quartic_potential: Vec<_> = self
            .quartic_potential
            .iter()
            .filter(|e| on(&e.0))
            .cloned()
            .collect();
        let quadratic = derivative_rows(self.modes, &cubic_potential);
        let cubic = derivative_rows(self.modes, &quartic_potential);
        Self {
            model: self.model,
            modes: self.modes,
            blocks: BlockRows::new(&quadratic, &cubic, self.modes),
            hessian: hessian_blocks(self.modes, &quadratic, &cubic),
            quadratic,
            cubic,
            cubic_potential,
            quartic_potential,
            condensed: self.condensed,
        }
    }
}

fn v4_or<const K: usize>(map: &mut HashMap<[u16; K], f64>, key: [u16; K]) -> &mut f64 {
    map.entry(key).or_insert(0.0)
}

/// Rows of `∂V/∂q_i` for `V = Σ c Π q` over sorted multi-indices of degree K+1.
/// The rows of the Hessian of a potential whose gradient rows are
/// `quadratic` and `cubic` (module [`StructureTensors::hessian`]):
/// `∂/∂q_k` of each entry `c Π q_idx`, the linear ones over `(q, 1)`.
fn hessian_blocks(n: usize, quadratic: &SparseRows<2>, cubic: &SparseRows<3>) -> Option<BlockRows> {
    if n * n > u16::MAX as usize || n >= u16::MAX as usize {
        return None;
    }
    let one = n as u16;
    let mut rows: Vec<Vec<([u16; 2], f64)>> = vec![Vec::new(); n * n];
    for i in 0..n {
        for e in quadratic.row_start[i]..quadratic.row_start[i + 1] {
            let [a, b] = quadratic.idx[e];
            let c = quadratic.coef[e];
            rows[i * n + a as usize].push(([b, one], c));
            rows[i * n + b as usize].push(([a, one], c));
        }
        for e in cubic.row_start[i]..cubic.row_start[i + 1] {
            let [a, b, d] = cubic.idx[e];
            let c = cubic.coef[e];
            rows[i * n + a as usize].push(([b, d], c));
            rows[i * n + b as usize].push(([a, d], c));
            rows[i * n + d as usize].push(([a, b], c));
        }
    }
    let mut linear = SparseRows::<2>::default();
    for row in rows {
        linear.row_start.push(linear.coef.len());
        for (idx, c) in row {
            linear.idx.push(idx);
            linear.coef.push(c);
        }
    }
    linear.row_start.push(linear.coef.len());
    let none = SparseRows::<3> {
        row_start: vec![0; n * n + 1],
        ..Default::default()
    };
    Some(BlockRows::new(&linear, &none, n + 1))
}

pub(super) fn derivative_rows<const K1: usize, const K: usize>(
    n: usize,
    potential: &[([u16; K1], f64)],
) -> SparseRows<K> {
    let mut rows: Vec<Vec<([u16; K], f64)>> = vec![Vec::new(); n];
    for (idx, c) in potential {
        let mut seen: Vec<u16> = Vec::new();
        for (pos, &m) in idx.iter().enumerate() {
            if seen.contains(&m) {
                continue;
            }
            seen.push(m);
            let count = idx.iter().filter(|&&k| k == m).count() as f64;
            let mut rest = [0u16; K];
            let mut r = 0;
            for (j, &k) in idx.iter().enumerate() {
                if j != pos {
                    rest[r] = k;
                    r += 1;
                }
            }
            rows[m as usize].push((rest, c * count));
        }
    }
    let mut out = SparseRows::<K>::default();
    for row in rows {
        out.row_start.push(out.coef.len());
        for (idx, c) in row {
            out.idx.push(idx);
            out.coef.push(c);
        }
    }
    out.row_start.push(out.coef.len());
    out
}

/// Harmonics of the products of two modes of `basis`.
pub fn product_harmonics(basis: &[BasisMode]) -> Vec<usize> {
    let mut ks: Vec<usize> = Vec::new();
    for a in basis {
        for b in basis {
            for k in [a.n + b.n, a.n.abs_diff(b.n)] {
                if !ks.contains(&k) {
                    ks.push(k);
                }
            }
        }
    }
    ks.sort();
    ks
}

/// The structural tensors of `basis` (the modes of `sys` and of its 0, 2n, …
/// siblings, as built by [`super::basis::coupled_basis`]).
pub fn structure_tensors(
    sys: &StructuralSystem,
    prestress: Prestress,
    rule: &AxialRule,
    basis: &[BasisMode],
    opts: &StructureOptions,
) -> Result<StructureTensors> {
    let (dynamic, inplane) = structure_fields(sys, prestress, rule, basis, opts)?;
    Ok(StructureTensors::new(
        opts.model,
        &dynamic,
        &inplane,
        sys.shell.membrane_stiffness(),
        sys.shell.nu,
        rule,
        sys.shell.radius,
    ))
}

/// The fields [`structure_tensors`] integrates: those of the dynamic modes
/// of `basis` (in its order) and the condensed in-plane modes with their
/// stiffness κ.
pub fn structure_fields(
    sys: &StructuralSystem,
    prestress: Prestress,
    rule: &AxialRule,
    basis: &[BasisMode],
    opts: &StructureOptions,
) -> Result<(Vec<ModeFields>, Vec<(ModeFields, f64)>)> {
    let mut systems: HashMap<usize, StructuralSystem> = HashMap::new();
    let mut system = |k: usize| -> Result<StructuralSystem> {
        if k == sys.n {
            return Ok(sys.clone());
        }
        if let Some(s) = systems.get(&k) {
            return Ok(s.clone());
        }
        let s = StructuralSystem::new(&sys.shell, sys.ends, &sys.mesh, k)?;
        systems.insert(k, s.clone());
        Ok(s)
    };
    let mut dynamic = Vec::with_capacity(basis.len());
    for m in basis {
        dynamic.push(match &m.ritz_fields {
            Some(raw) => {
                ModeFields::from_raw(m.n, m.trig, raw.clone(), sys.shell.radius, opts.model)
            }
            None => ModeFields::new(&system(m.n)?, rule, &m.dofs, m.trig, opts.model),
        });
    }
    let mut inplane = Vec::new();
    let n = sys.n.max(1);
    let inplane_basis = opts.inplane.for_basis(basis);
    for k in product_harmonics(basis) {
        let wanted = k % n == 0 && k / n < 5 && opts.inplane_harmonics[k / n];
        if !wanted {
            continue;
        }
        let trigs: &[Trig] = if k == 0 {
            &[Trig::Cos]
        } else {
            &[Trig::Cos, Trig::Sin]
        };
        match inplane_basis {
            InplaneBasis::LegendreForBasis => unreachable!("resolved by for_basis"),
            InplaneBasis::FeModes { count } => {
                let s = system(k)?;
                let modes = s.modes(prestress)?;
                let omega2_max = modes.omega2.last().copied().unwrap_or(0.0);
                let mut taken = 0;
                for c in 0..modes.shapes.ncols() {
                    if count.is_some_and(|m| taken >= m) {
                        break;
                    }
                    let phi: Vec<f64> = (0..s.dofs()).map(|i| modes.shapes[(i, c)]).collect();
                    // Rigid axial translation (shear diaphragms): round-off stiffness, no strain.
                    if modes.omega2[c] <= 1e-9 * omega2_max || radial_fraction(&s, &phi) >= 0.5 {
                        continue;
                    }
                    taken += 1;
                    for &t in trigs {
                        inplane.push((
                            ModeFields::new(&s, rule, &phi, t, opts.model),
                            modes.omega2[c],
                        ));
                    }
                }
            }
            InplaneBasis::Legendre { degree } => {
                for &t in trigs {
                    if opts.static_inplane_modes {
                        complete_inplane_statically(
                            sys,
                            prestress,
                            rule,
                            (k, t, degree),
                            basis,
                            &mut dynamic,
                            opts.model,
                        )?;
                    }
                    let own: Vec<(&ModeFields, f64)> = basis
                        .iter()
                        .zip(&dynamic)
                        .filter(|(m, _)| m.n == k && m.trig == t)
                        .map(|(m, f)| (f, m.omega2 * m.mass))
                        .collect();
                    let with_w = k == 0 && opts.condense_axisymmetric_w;
                    inplane.extend(legendre_inplane(
                        sys,
                        prestress,
                        rule,
                        (k, t, degree),
                        with_w,
                        &own,
                        opts.model,
                    )?);
                }
            }
        }
    }
    Ok((dynamic, inplane))
}

/// Gives the dynamic modes of family (k, t) (in `dynamic`, as `basis` lists
/// them) the static in-plane field of their own w in the Legendre in-plane
/// space ψ of the family (`StructureOptions::static_inplane_modes`):
///
/// ```text
/// φ' = φ + Σ_k a_k ψ_k,   a = −K_ψψ⁺ K_ψφ   ⇒   K(φ', ψ_k) = 0 for every k
/// ```
///
/// (K_ψψ⁺ by its eigen decomposition: the axial translation of free u ends
/// carries no strain). The w of each mode, and so its piston forces and
/// radial mass, are unchanged; its in-plane part becomes the one that
/// minimises the strain energy of its w.
fn complete_inplane_statically(
    sys: &StructuralSystem,
    prestress: Prestress,
    rule: &AxialRule,
    (k, t, degree): (usize, Trig, usize),
    basis: &[BasisMode],
    dynamic: &mut [ModeFields],
    model: StructureModel,
) -> Result<()> {
    let shell = &sys.shell;
    let r = shell.radius;
    let psi: Vec<ModeFields> = legendre_fields(sys, rule, degree, &[U, V])
        .into_iter()
        .map(|raw| ModeFields::from_raw(k, t, raw, r, model))
        .collect();
    let mut form = crate::shell::element::stiffness_form(shell, k);
    let ki = crate::shell::element::initial_stress_form(k, r, prestress);
    for (row, add) in form.iter_mut().zip(ki) {
        for (a, b) in row.iter_mut().zip(add) {
            *a += b;
        }
    }
    let m = psi.len();
    let kpp =
        faer::Mat::<f64>::from_fn(m, m, |a, b| psi[a].stiffness_with(&psi[b], &form, rule, r));
    let kpp_eigen = crate::linalg::ScaledSymmetricEigen::new(kpp.as_ref())?;
    let idx: Vec<usize> = (0..basis.len())
        .filter(|&i| basis[i].n == k && basis[i].trig == t)
        .collect();
    let old: Vec<ModeFields> = idx.iter().map(|&i| dynamic[i].clone()).collect();
    for (slot, &i) in idx.iter().enumerate() {
        let phi = &old[slot];
        let b: Vec<f64> = psi
            .iter()
            .map(|p| p.stiffness_with(phi, &form, rule, r))
            .collect();
        let mut a = vec![0.0; m];
        kpp_eigen.subtract_pseudo_solve(&b, &mut a);
        let mut parts = vec![(phi, 1.0)];
        parts.extend(psi.iter().zip(&a).map(|(p, c)| (p, *c)));
        dynamic[i] = ModeFields::combination(&parts, r, model);
    }
    Ok(())
}

/// Legendre in-plane fields of harmonic k (see [`InplaneBasis::Legendre`]),
/// made K-orthogonal to the dynamic modes `own` of the same family (each with
/// its modal stiffness `ω² m`) and orthonormalised in the stiffness:
///
/// ```text
/// ψ' = ψ − Σ_j φ_j K(φ_j, ψ) / (ω_j² m_j),   K_pp = [K(ψ'_a, ψ'_b)] = X Λ Xᵀ,   ψ̃ = ψ' X Λ^{-1/2}
/// ```
///
/// so the condensation of the module docs applies with κ = 1 and leaves the
/// linear modal frequencies unchanged. Directions of round-off stiffness (the
/// axial translation of free u ends) carry no strain and are dropped.
fn legendre_inplane(
    sys: &StructuralSystem,
    prestress: Prestress,
    rule: &AxialRule,
    (k, trig, degree): (usize, Trig, usize),
    with_w: bool,
    own: &[(&ModeFields, f64)],
    model: StructureModel,
) -> Result<Vec<(ModeFields, f64)>> {
    let shell = &sys.shell;
    let r = shell.radius;
    let mut raw_fields = legendre_fields(sys, rule, degree, &[U, V]);
    if with_w {
        raw_fields.extend(legendre_fields(sys, rule, degree, &[W]));
    }
    let mut form = crate::shell::element::stiffness_form(shell, k);
    let ki = crate::shell::element::initial_stress_form(k, r, prestress);
    for (row, add) in form.iter_mut().zip(ki) {
        for (a, b) in row.iter_mut().zip(add) {
            *a += b;
        }
    }
    let psi: Vec<ModeFields> = raw_fields
        .into_iter()
        .map(|raw| {
            let plain = ModeFields::from_raw(k, trig, raw, r, model);
            let mut parts = vec![(&plain, 1.0)];
            let coupling: Vec<f64> = own
                .iter()
                .map(|(phi, kk)| -phi.stiffness_with(&plain, &form, rule, r) / kk)
                .collect();
            for ((phi, _), c) in own.iter().zip(&coupling) {
                parts.push((phi, *c));
            }
            ModeFields::combination(&parts, r, model)
        })
        .collect();
    let m = psi.len();
    let kpp =
        faer::Mat::<f64>::from_fn(m, m, |a, b| psi[a].stiffness_with(&psi[b], &form, rule, r));
    let kpp_eigen = crate::linalg::ScaledSymmetricEigen::new(kpp.as_ref())?;
    let mut out = Vec::new();
    for (c, l) in kpp_eigen.kept() {
        let parts: Vec<(&ModeFields, f64)> = (0..m)
            .map(|a| (&psi[a], kpp_eigen.x(a, c) / (kpp_eigen.d(a) * l.sqrt())))
            .collect();
        out.push((ModeFields::combination(&parts, r, model), 1.0));
    }
    Ok(out)
}

/// Legendre `P_j(t)` and `P_j'(t)` by the three-term recurrences.
fn legendre(j: usize, t: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, t);
    let (mut d0, mut d1) = (0.0, 1.0);
    if j == 0 {
        return (1.0, 0.0);
    }
    for i in 1..j {
        let fi = i as f64;
        let p2 = ((2.0 * fi + 1.0) * t * p1 - fi * p0) / (fi + 1.0);
        let d2 = d0 + (2.0 * fi + 1.0) * p1;
        p0 = p1;
        p1 = p2;
        d0 = d1;
        d1 = d2;
    }
    (p1, d1)
}

/// `P_j, P_j', P_j''` at t (the last from Legendre's equation, or 0 at |t| = 1 for j < 2).
fn legendre2(j: usize, t: f64) -> (f64, f64, f64) {
    let (p, dp) = legendre(j, t);
    let jf = j as f64;
    let denom = 1.0 - t * t;
    let ddp = if denom.abs() > 1e-12 {
        (2.0 * t * dp - jf * (jf + 1.0) * p) / denom
    } else {
        // P_j''(±1) = (±1)^j (j−1) j (j+1) (j+2) / 8
        let s = if t > 0.0 || j % 2 == 0 { 1.0 } else { -1.0 };
        s * (jf - 1.0) * jf * (jf + 1.0) * (jf + 2.0) / 8.0
    };
    (p, dp, ddp)
}

/// `b = ξ^a (1−ξ)^c` and its first two derivatives in ξ.
fn power_factor(xi: f64, a: i32, c: i32) -> (f64, f64, f64) {
    let (af, cf) = (a as f64, c as f64);
    let y = 1.0 - xi;
    let pa = |k: i32| if k < 0 { 0.0 } else { xi.powi(k) };
    let pc = |k: i32| if k < 0 { 0.0 } else { y.powi(k) };
    let b = pa(a) * pc(c);
    let db = af * pa(a - 1) * pc(c) - cf * pa(a) * pc(c - 1);
    let ddb = af * (af - 1.0) * pa(a - 2) * pc(c) - 2.0 * af * cf * pa(a - 1) * pc(c - 1)
        + cf * (cf - 1.0) * pa(a) * pc(c - 2);
    (b, db, ddb)
}

/// Legendre fields `b(ξ) P_j(2ξ − 1)`, j = 0..=degree, of the components
/// `comps` (U, V or W: one field each), `b` vanishing where the ends fix the
/// component (w: to first order where w,x is fixed too), as raw 7-field rows.
pub(super) fn legendre_fields(
    sys: &StructuralSystem,
    rule: &AxialRule,
    degree: usize,
    comps: &[usize],
) -> Vec<Vec<[f64; FIELDS]>> {
    let len = sys.shell.length;
    let fixed = |dof: usize| {
        (
            sys.ends.start.fixed_dofs().contains(&dof),
            sys.ends.end.fixed_dofs().contains(&dof),
        )
    };
    let mut out = Vec::new();
    for &comp in comps {
        let (a, c) = match comp {
            U | V => {
                let (f0, f1) = fixed(if comp == U { 0 } else { 3 });
                (f0 as i32, f1 as i32)
            }
            _ => {
                let (f0, f1) = fixed(1);
                let (g0, g1) = fixed(2);
                (f0 as i32 + g0 as i32, f1 as i32 + g1 as i32)
            }
        };
        for j in 0..=degree {
            let mut raw = Vec::with_capacity(rule.x.len());
            for &x in &rule.x {
                let xi = x / len;
                let (p, dp, ddp) = legendre2(j, 2.0 * xi - 1.0);
                let (b, db, ddb) = power_factor(xi, a, c);
                let (p1, p2) = (dp * 2.0, ddp * 4.0);
                let mut f = [0.0; FIELDS];
                f[comp] = b * p;
                f[comp + 1] = (db * p + b * p1) / len;
                if comp == W {
                    f[W + 2] = (ddb * p + 2.0 * db * p1 + b * p2) / (len * len);
                }
                raw.push(f);
            }
            out.push(raw);
        }
    }
    out
}
