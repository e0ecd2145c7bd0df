//! Geometric imperfections: a stress-free initial radial deviation w₀ of the
//! shell, the terms it adds to the modal equations, the static equilibrium of
//! the imperfect shell under its loads and the linearisation about it.
//!
//! ```text
//! w₀(x, θ) = Σ_s a_s h W_s(x) Θ_s(θ)      shapes s: modes of the basis, a_s = A_s/h   (q₀ = Σ_s a_s h e_s)
//! ε = ε_L(q, p) + B(q) + ε_N(q),   B(q) = 2 ε_N(q, w₀) = Σ_j q_j b_j                  (Donnell)
//!     B_x = w,x w₀,x,   B_θ = w,θ w₀,θ / R²,   B_xθ = (w,x w₀,θ + w₀,x w,θ) / R
//! U = ½ ∫∫ εᵀ P_m ε dA + bending      w₀ never in the ε_L slot (it is stress-free),
//!                                     never paired with itself (ε_N(w₀) is no strain)
//! f_k(q) = ∂U/∂p_k|₀ = L_k q + F_k[q, q],   L_kj = ∫∫ ε_L(ψ_k)ᵀ P b_j,   p_k = −f_k/κ_k
//! U_eff = U_perfect(q) + ½ qᵀ K₀ q + C₀(q)
//!   K₀_ij = ∫∫ ε_L(φ_i)ᵀ P b_j + ∫∫ ε_L(φ_j)ᵀ P b_i + ∫∫ b_iᵀ P b_j − Σ_k L_ki L_kj / κ_k
//!   C₀(q) = ∫∫ B(q)ᵀ P ε_N(q) dA − Σ_k (L_k q) F_k[q, q] / κ_k
//! ```
//!
//! (Amabili 2008, §1.3 and §5.2, the strains of an imperfect shell; Amabili &
//! Pellicano 2001–2002 for supersonic flutter.) The quartic terms are the
//! perfect shell's; no term is linear in q, so q = 0 is the equilibrium of the
//! unloaded imperfect shell. Why not `U_perfect(q + q₀)`: that shift keeps the
//! prestress `σ₀ · ε_N(q)` that the displacement q₀ would carry in the perfect
//! shell, `σ₀ = P (ε_L(q₀) + ε_N(q₀))`, at first order in A₀ in the stiffness
//! itself; the stored potentials, symmetrised over sorted multi-indices, no
//! longer know which slot held ε_L, so the terms are integrated here with the
//! slot rules above. The in-plane fields ψ of Donnell's strains carry no
//! rotation, so U is exactly quadratic in p and the condensation above is
//! exact in the basis: every term of `−½ (L_k q + F_k)² / κ_k` is kept.
//!
//! **Loads on the imperfect surface.** The membrane prestress N̄ of the
//! internal pressure and the axial load acts on the imperfection's slopes
//! (`∫∫ N̄x w,x w₀,x + N̄θ w,θ w₀,θ / R² dA`, the w-terms of the kernel's
//! initial-stress form, seed Eq. 9–12), a static force `−G₀`; piston theory
//! depends on the total surface `w₀ + w`, so its force is the perfect
//! shell's at `q + q₀`, exactly (seed Eq. 16):
//!
//! ```text
//! m q̈ + m ω² q + K₀ q + ∇(C + Q_eff + C₀)(q) = −G₀ + Q_piston(q + q₀, q̇)
//! ```
//!
//! The static equilibrium `q_s(p∞)` solves it with q̇ = q̈ = 0 (Newton, the
//! exact Jacobian); the linear onset of the imperfect shell is where the
//! linearisation about `q_s(p∞)` first has a complex pair in Re s > 0. With
//! every amplitude zero nothing here is built and the perfect shell's code
//! runs, bit for bit.
//!
//! **Periodic orbits** ([`ImperfectOscillation`]): the same field in the
//! displacement `x = y − y_s(p∞)` from the static equilibrium, a
//! [`PeriodicSystem`] whose equilibrium is x = 0 at every p∞, so the
//! continuation of `orbits` starts from each Hopf point about y_s and
//! measures amplitudes about it ([`crate::nonlinear::waves::imperfect`]).

use super::modes::{BasisMode, Trig};
use super::rows::SparseRows;
use super::structure::{
    ModeFields, PairStrain, StructureModel, StructureOptions, ThetaIntegrals, cubic_integral,
    derivative_rows, half_h, membrane_p, pair_strain, quad_allowed, sorted, structure_fields,
    triple_allowed, weighted_stress,
};
use super::system::{NonlinearModalSystem, NonlinearModel};
use crate::error::{Error, Result};
use crate::nonlinear::orbits::continuation::balanced;
use crate::nonlinear::orbits::periodic::PeriodicSystem;
use crate::shell::element::{FIELDS, W, WX};
use crate::shell::{Prestress, StructuralSystem, invalid};
use faer::Mat;
use std::collections::HashMap;

/// One shape of an imperfection: the radial part of a mode of the basis,
/// `w₀ = a h W(x) Θ(θ)`, `max |W| = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImperfectionShape {
    /// Circumferential wave number (0: axisymmetric).
    pub n: usize,
    /// Factor `cos nθ` or `sin nθ` (`Cos` for n = 0).
    pub trig: Trig,
    /// Index among the radial modes of its family (0 = lowest).
    pub axial: usize,
    /// Amplitude A/h.
    pub amplitude: f64,
}

/// A stress-free initial radial deviation, a sum of shapes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Imperfection {
    pub shapes: Vec<ImperfectionShape>,
}

impl Imperfection {
    /// Every amplitude zero: the perfect shell.
    pub fn is_zero(&self) -> bool {
        self.shapes.iter().all(|s| s.amplitude == 0.0)
    }

    /// The same shapes, amplitudes times `factor` (the study's A₀/h axis).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            shapes: self
                .shapes
                .iter()
                .map(|s| ImperfectionShape {
                    amplitude: s.amplitude * factor,
                    ..*s
                })
                .collect(),
        }
    }

    /// Index in `basis` of each shape's mode (an error naming the shape when
    /// the basis does not hold it).
    pub fn mode_indices(&self, basis: &[BasisMode]) -> Result<Vec<usize>> {
        self.shapes
            .iter()
            .map(|s| {
                if !s.amplitude.is_finite() {
                    return Err(invalid(
                        "imperfection.amplitude",
                        s.amplitude,
                        "a finite amplitude A/h",
                    ));
                }
                let trig = if s.n == 0 { Trig::Cos } else { s.trig };
                basis
                    .iter()
                    .position(|m| m.n == s.n && m.trig == trig && m.axial == s.axial)
                    .ok_or_else(|| {
                        invalid(
                            "imperfection.shapes",
                            format!("(k = {}, {:?}, m = {})", s.n, trig, s.axial + 1),
                            "a mode of the basis (its circumferential family, trig and axial order)",
                        )
                    })
            })
            .collect()
    }

    /// `q₀`: the imperfection in the basis's modal coordinates.
    pub fn modal(&self, basis: &[BasisMode], h: f64) -> Result<Vec<f64>> {
        let mut q0 = vec![0.0; basis.len()];
        for (s, j) in self.shapes.iter().zip(self.mode_indices(basis)?) {
            q0[j] += s.amplitude * h;
        }
        Ok(q0)
    }
}

/// The terms w₀ adds to the condensed structural potential (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ImperfectionTerms {
    pub modes: usize,
    /// `K₀`, the change of the linear stiffness (N × N, symmetric).
    pub stiffness: Mat<f64>,
    /// `C₀(q) = Σ c q_i q_j q_k` over sorted `i ≤ j ≤ k`.
    pub cubic_potential: Vec<([u16; 3], f64)>,
    /// `∂C₀/∂q_i` as sparse rows.
    pub quadratic: SparseRows<2>,
}

/// `∫∫ aᵀ P b dA` of two pair strains (x by the pre-weighted rule `wr`).
fn pair_pair_integral(
    a: &PairStrain,
    b: &PairStrain,
    p: &[[f64; 3]; 3],
    wr: &[f64],
    th: &mut ThetaIntegrals,
) -> f64 {
    let mut g = 0.0;
    for t in 0..3 {
        for s in 0..3 {
            if p[t][s] == 0.0 {
                continue;
            }
            for (ta, tb, xa) in &a.terms[t] {
                for (tc, td, xc) in &b.terms[s] {
                    let ti = th.get(&[*ta, *tb, *tc, *td]);
                    if ti != 0.0 {
                        let x: f64 = (0..wr.len()).map(|q| xa[q] * xc[q] * wr[q]).sum();
                        g += p[t][s] * ti * x;
                    }
                }
            }
        }
    }
    g
}

/// `b_j = 2 ε_N(φ_j, w₀)` summed over the frozen fields of the shapes.
fn imperfection_strain(
    phi: &ModeFields,
    frozen: &[ModeFields],
    h: &[(usize, usize, usize, f64)],
) -> PairStrain {
    let mut terms: [Vec<_>; 3] = Default::default();
    for f0 in frozen {
        let pair = pair_strain(phi, f0, h);
        for (t, list) in pair.terms.into_iter().enumerate() {
            terms[t].extend(
                list.into_iter()
                    .map(|(a, b, x)| (a, b, x.into_iter().map(|v| 2.0 * v).collect())),
            );
        }
    }
    PairStrain { terms }
}

impl ImperfectionTerms {
    /// The terms of the frozen radial fields `frozen` (one per shape, already
    /// scaled by its amplitude) for the dynamic fields `dynamic` and the
    /// in-plane fields `inplane` (stiffness κ, orthogonal to the dynamic ones
    /// in the linear stiffness), Donnell's strains.
    ///
    /// The in-plane fields carry some w (their K-orthogonalisation against
    /// the dynamic modes), so the imperfection couples them too: the
    /// quadratic form of `z = (q, p)` gains `A_ab = ∫∫ ε_L(a)ᵀP β_b +
    /// ε_L(b)ᵀP β_a + β_aᵀP β_b`, `β = 2 ε_N(·, w₀)`, and p is condensed
    /// exactly at that order:
    ///
    /// ```text
    /// p = P₁ q + O(q²),   P₁ = −(κ + A_pp)⁻¹ A_pq,   K₀ = A_qq + A_qp P₁      (Schur complement)
    /// C₀(q) = U₃(q, P₁ q) − C(q)     U₃: ε_L(z)ᵀP ε_N(z) + 2ε_N(z, w₀)ᵀP ε_N(z), all of z
    /// ```
    ///
    /// (the cubic of the condensed energy is the cubic of U at the first-order
    /// p, because ∂U₂/∂p = 0 there; the quartic keeps the perfect shell's
    /// `½|ε_N|² − ½ F²/κ`, its O(A₀) corrections are left out).
    pub fn new(
        dynamic: &[ModeFields],
        inplane: &[(ModeFields, f64)],
        frozen: &[ModeFields],
        membrane: f64,
        nu: f64,
        rule: &super::modes::AxialRule,
        radius: f64,
    ) -> Result<Self> {
        let n = dynamic.len();
        let m = inplane.len();
        let p = membrane_p(membrane, nu);
        let h = half_h(StructureModel::Donnell);
        let wr: Vec<f64> = rule.weight.iter().map(|w| w * radius).collect();
        let mut th = ThetaIntegrals::default();
        let all: Vec<&ModeFields> = dynamic
            .iter()
            .chain(inplane.iter().map(|(f, _)| f))
            .collect();
        let stress: Vec<_> = all.iter().map(|a| weighted_stress(a, &p, &wr)).collect();
        let beta: Vec<PairStrain> = all
            .iter()
            .map(|f| imperfection_strain(f, frozen, &h))
            .collect();
        let k0: Vec<usize> = frozen.iter().map(|f| f.harmonic).collect();
        let k_all: Vec<usize> = all.iter().map(|f| f.harmonic).collect();
        let couples3 = |ka: usize, kb: usize| k0.iter().any(|&k| triple_allowed(ka, kb, k));
        let couples4 = |ka: usize, kb: usize| {
            k0.iter()
                .any(|&a| k0.iter().any(|&c| quad_allowed([ka, a, kb, c])))
        };
        // The imperfection's quadratic form A over z = (q, p).
        let total = n + m;
        let mut a = Mat::<f64>::zeros(total, total);
        let mut g = Mat::<f64>::zeros(total, total);
        for i in 0..total {
            for j in 0..total {
                if couples3(k_all[i], k_all[j]) {
                    g[(i, j)] = cubic_integral(&stress[i], &beta[j], &mut th);
                }
            }
        }
        for i in 0..total {
            for j in 0..=i {
                let bb = if couples4(k_all[i], k_all[j]) {
                    pair_pair_integral(&beta[i], &beta[j], &p, &wr, &mut th)
                } else {
                    0.0
                };
                let v = g[(i, j)] + g[(j, i)] + bb;
                a[(i, j)] = v;
                a[(j, i)] = v;
            }
        }
        // Exact condensation of p in the quadratic form.
        let mut stiffness = Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
        let mut p1 = Mat::<f64>::zeros(m, n);
        if m > 0 {
            use faer::linalg::solvers::Solve;
            let kpp = Mat::<f64>::from_fn(m, m, |r, c| {
                a[(n + r, n + c)] + if r == c { inplane[r].1 } else { 0.0 }
            });
            let apq = Mat::<f64>::from_fn(m, n, |r, c| a[(n + r, c)]);
            let x = kpp.partial_piv_lu().solve(&apq);
            for r in 0..m {
                for c in 0..n {
                    p1[(r, c)] = -x[(r, c)];
                }
            }
            for i in 0..n {
                for j in 0..n {
                    let v: f64 = (0..m).map(|r| a[(i, n + r)] * p1[(r, j)]).sum();
                    stiffness[(i, j)] += v;
                }
            }
            // Symmetric up to round-off of the solve: keep it exactly so.
            for i in 0..n {
                for j in 0..i {
                    let v = 0.5 * (stiffness[(i, j)] + stiffness[(j, i)]);
                    stiffness[(i, j)] = v;
                    stiffness[(j, i)] = v;
                }
            }
        }
        // The relaxed fields φ̃_j = φ_j + Σ_k P₁_kj ψ_k, one part per family
        // of ψ (part 0: φ_j itself).
        let mut families: Vec<(usize, Trig)> = Vec::new();
        for (f, _) in inplane {
            if !families.contains(&(f.harmonic, f.trig)) {
                families.push((f.harmonic, f.trig));
            }
        }
        let parts: Vec<Vec<ModeFields>> = (0..n)
            .map(|j| {
                let mut out = vec![dynamic[j].clone()];
                for fam in &families {
                    let combo: Vec<(&ModeFields, f64)> = inplane
                        .iter()
                        .enumerate()
                        .filter(|(r, (f, _))| (f.harmonic, f.trig) == *fam && p1[(*r, j)] != 0.0)
                        .map(|(r, (f, _))| (f, p1[(r, j)]))
                        .collect();
                    if !combo.is_empty() {
                        out.push(ModeFields::combination(
                            &combo,
                            radius,
                            StructureModel::Donnell,
                        ));
                    }
                }
                out
            })
            .collect();
        let part_stress: Vec<Vec<_>> = parts
            .iter()
            .map(|ps| ps.iter().map(|f| weighted_stress(f, &p, &wr)).collect())
            .collect();
        let part_beta: Vec<PairStrain> = parts
            .iter()
            .map(|ps| {
                let mut terms: [Vec<_>; 3] = Default::default();
                for f in ps {
                    let b = imperfection_strain(f, frozen, &h);
                    for (t, list) in b.terms.into_iter().enumerate() {
                        terms[t].extend(list);
                    }
                }
                PairStrain { terms }
            })
            .collect();
        let part_k: Vec<Vec<usize>> = parts
            .iter()
            .map(|ps| ps.iter().map(|f| f.harmonic).collect())
            .collect();
        let pairs: Vec<(usize, usize)> = (0..n).flat_map(|b| (b..n).map(move |c| (b, c))).collect();
        let mut v3: HashMap<[u16; 3], f64> = HashMap::new();
        for &(b, c) in &pairs {
            // ε_N(φ̃_b, φ̃_c) without the perfect (0, 0) part, and with it.
            let mut new_terms: [Vec<_>; 3] = Default::default();
            let mut perfect: [Vec<_>; 3] = Default::default();
            for (ib, fb) in parts[b].iter().enumerate() {
                for (ic, fc) in parts[c].iter().enumerate() {
                    let ps = pair_strain(fb, fc, &h);
                    let dest = if ib == 0 && ic == 0 {
                        &mut perfect
                    } else {
                        &mut new_terms
                    };
                    for (t, list) in ps.terms.into_iter().enumerate() {
                        dest[t].extend(list);
                    }
                }
            }
            let new_pair = PairStrain { terms: new_terms };
            let mut full_terms = new_pair.terms.clone();
            for (t, list) in perfect.into_iter().enumerate() {
                full_terms[t].extend(list);
            }
            let full_pair = PairStrain { terms: full_terms };
            let kb = &part_k[b];
            let kc = &part_k[c];
            let reach = |ka: usize| {
                kb.iter()
                    .any(|&x| kc.iter().any(|&y| triple_allowed(ka, x, y)))
            };
            let reach4 = |ka: usize| {
                kb.iter().any(|&x| {
                    kc.iter()
                        .any(|&y| k0.iter().any(|&z| quad_allowed([ka, z, x, y])))
                })
            };
            let mult = if b == c { 1.0 } else { 2.0 };
            for j in 0..n {
                let mut v = 0.0;
                for (ip, st) in part_stress[j].iter().enumerate() {
                    if !reach(part_k[j][ip]) {
                        continue;
                    }
                    let pair = if ip == 0 { &new_pair } else { &full_pair };
                    v += cubic_integral(st, pair, &mut th);
                }
                if part_k[j].iter().any(|&k| reach4(k)) {
                    v += pair_pair_integral(&part_beta[j], &full_pair, &p, &wr, &mut th);
                }
                if v != 0.0 {
                    *v3.entry(sorted([j, b, c])).or_insert(0.0) += mult * v;
                }
            }
        }
        let mut cubic_potential: Vec<([u16; 3], f64)> = v3.into_iter().collect();
        cubic_potential.sort_by(|x, y| x.0.cmp(&y.0));
        let quadratic = derivative_rows(n, &cubic_potential);
        Ok(Self {
            modes: n,
            stiffness,
            cubic_potential,
            quadratic,
        })
    }

    /// `½ qᵀ K₀ q + C₀(q)`.
    pub fn energy(&self, q: &[f64]) -> f64 {
        let n = self.modes;
        let mut e = 0.0;
        for i in 0..n {
            for j in 0..n {
                e += 0.5 * q[i] * self.stiffness[(i, j)] * q[j];
            }
        }
        e + self
            .cubic_potential
            .iter()
            .map(|(i, v)| v * i.iter().map(|&k| q[k as usize]).product::<f64>())
            .sum::<f64>()
    }

    /// `out_i += (K₀ q + ∇C₀(q))_i`.
    pub fn add_forces(&self, q: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.modes) {
            let lin: f64 = (0..self.modes).map(|j| self.stiffness[(i, j)] * q[j]).sum();
            *o += self.quadratic.accumulate_row(i, q, lin);
        }
    }

    /// `out_ij += scale · ∂²(½ qᵀK₀q + C₀)/∂q_i∂q_j` (N × N at least).
    pub fn add_hessian(&self, q: &[f64], scale: f64, out: &mut Mat<f64>) {
        let n = self.modes;
        let mut row = vec![0.0; n];
        for i in 0..n {
            row.iter_mut()
                .enumerate()
                .for_each(|(j, v)| *v = scale * self.stiffness[(i, j)]);
            self.quadratic.add_row_gradient(i, q, scale, &mut row);
            for (j, v) in row.iter().enumerate() {
                out[(i, j)] += v;
            }
        }
    }
}

/// The w-only fields of `f` (u = v = 0): the radial part of a mode.
fn radial_part(f: &ModeFields, scale: f64, radius: f64) -> ModeFields {
    let raw: Vec<[f64; FIELDS]> = f
        .raw
        .iter()
        .map(|r| {
            let mut o = [0.0; FIELDS];
            for c in [W, WX, W + 2] {
                o[c] = scale * r[c];
            }
            o
        })
        .collect();
    ModeFields::from_raw(f.harmonic, f.trig, raw, radius, StructureModel::Donnell)
}

/// The modal system of an imperfect shell (module docs).
#[derive(Debug, Clone)]
pub struct ImperfectShell {
    /// The perfect shell's modal system (basis, piston and structure tensors).
    pub system: NonlinearModalSystem,
    pub imperfection: Imperfection,
    /// `q₀`: w₀ in the basis's coordinates.
    pub q0: Vec<f64>,
    /// `None` when every amplitude is zero: nothing is added.
    pub terms: Option<ImperfectionTerms>,
    /// `G₀`: the prestress's force on the imperfection's slopes.
    pub preload: Vec<f64>,
}

impl ImperfectShell {
    /// The imperfect shell of `sys` under `prestress` and `flow` in the
    /// coupled basis of `opts` (Donnell's strains).
    pub fn new(
        sys: &StructuralSystem,
        prestress: Prestress,
        flow: &crate::aero::Flow,
        opts: &super::system::NonlinearOptions,
        imperfection: &Imperfection,
    ) -> Result<Self> {
        let system =
            NonlinearModalSystem::new(sys, prestress, flow, NonlinearModel::Coupled, opts)?;
        Self::from_system(system, sys, prestress, &opts.structure, imperfection)
    }

    /// The imperfection on an already built perfect system (its basis and
    /// structure built with `structure` from `sys`, `prestress`).
    pub fn from_system(
        system: NonlinearModalSystem,
        sys: &StructuralSystem,
        prestress: Prestress,
        structure: &StructureOptions,
        imperfection: &Imperfection,
    ) -> Result<Self> {
        let n = system.basis_size();
        let indices = imperfection.mode_indices(&system.basis)?;
        if imperfection.is_zero() {
            return Ok(Self {
                system,
                imperfection: imperfection.clone(),
                q0: vec![0.0; n],
                terms: None,
                preload: vec![0.0; n],
            });
        }
        if structure.model != StructureModel::Donnell || structure.condense_axisymmetric_w {
            return Err(invalid(
                "nonlinear.structure",
                structure.model.as_str(),
                "an imperfection needs structure = \"donnell\" (without condensed axisymmetric w)",
            ));
        }
        if system.model != NonlinearModel::Coupled {
            return Err(invalid(
                "nonlinear.model",
                system.model.as_str(),
                "an imperfection needs model = \"coupled\"",
            ));
        }
        let r = sys.shell.radius;
        let (dynamic, inplane) =
            structure_fields(sys, prestress, &system.rule, &system.basis, structure)?;
        let q0 = imperfection.modal(&system.basis, system.h)?;
        let frozen: Vec<ModeFields> = imperfection
            .shapes
            .iter()
            .zip(&indices)
            .filter(|(s, _)| s.amplitude != 0.0)
            .map(|(s, &j)| radial_part(&dynamic[j], s.amplitude * system.h, r))
            .collect();
        let terms = ImperfectionTerms::new(
            &dynamic,
            &inplane,
            &frozen,
            sys.shell.membrane_stiffness(),
            sys.shell.nu,
            &system.rule,
            r,
        )?;
        // G₀_j = ∫∫ N̄ · (slopes of w_j)(slopes of w₀): the w-terms of the
        // initial-stress form between mode j and each shape of its family.
        let mut preload = vec![0.0; n];
        if prestress != Prestress::default() {
            for f0 in &frozen {
                let form = crate::shell::element::initial_stress_form(f0.harmonic, r, prestress);
                for (j, phi) in dynamic.iter().enumerate() {
                    if phi.harmonic == f0.harmonic && phi.trig == f0.trig {
                        let w = radial_part(phi, 1.0, r);
                        preload[j] += w.stiffness_with(f0, &form, &system.rule, r);
                    }
                }
            }
        }
        Ok(Self {
            system,
            imperfection: imperfection.clone(),
            q0,
            terms: Some(terms),
            preload,
        })
    }

    /// `q̈` of `y = (q, q̇)` (module docs' equation), into `acc` (N entries).
    pub fn accelerations(&self, p_inf: f64, y: &[f64], acc: &mut [f64]) {
        let s = &self.system;
        let n = s.basis_size();
        let z = self.total(y);
        if p_inf != 0.0 {
            s.piston.contract(&z, true, acc);
            for i in 0..n {
                acc[i] = -s.omega2[i] * y[i] - p_inf * s.inv_mass[i] * acc[i];
            }
        } else {
            for i in 0..n {
                acc[i] = -s.omega2[i] * y[i];
            }
        }
        if let Some(st) = &s.structure {
            st.subtract_scaled(&y[..n], &s.inv_mass, acc);
        }
        if let Some(t) = &self.terms {
            let mut f = self.preload.clone();
            t.add_forces(&y[..n], &mut f);
            for i in 0..n {
                acc[i] -= s.inv_mass[i] * f[i];
            }
        }
        for i in 0..n {
            if let Some(c) = s.damping_coefficient(i) {
                acc[i] -= c * y[n + i];
            }
        }
    }

    /// `ẏ = (q̇, q̈)`.
    pub fn vector_field(&self, p_inf: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.system.basis_size();
        dy[..n].copy_from_slice(&y[n..2 * n]);
        self.accelerations(p_inf, y, &mut dy[n..2 * n]);
    }

    /// `(q + q₀, q̇)`: the state piston theory sees.
    fn total(&self, y: &[f64]) -> Vec<f64> {
        let mut z = y.to_vec();
        for (a, b) in z.iter_mut().zip(&self.q0) {
            *a += b;
        }
        z
    }

    /// Exact `∂ẏ/∂y` (2N × 2N).
    pub fn jacobian(&self, p_inf: f64, y: &[f64]) -> Mat<f64> {
        let s = &self.system;
        let n = s.basis_size();
        let rows: Vec<usize> = (0..n).collect();
        let mut j = if p_inf != 0.0 {
            let mut j = s.piston.jacobian(&self.total(y), &rows);
            for i in 0..n {
                let c = -p_inf * s.inv_mass[i];
                for col in 0..2 * n {
                    j[(i, col)] *= c;
                }
            }
            j
        } else {
            Mat::zeros(n, 2 * n)
        };
        for i in 0..n {
            j[(i, i)] -= s.omega2[i];
            if let Some(c) = s.damping_coefficient(i) {
                j[(i, n + i)] -= c;
            }
        }
        if let Some(st) = &s.structure {
            st.add_jacobian(&y[..n], &rows, &s.inv_mass, &mut j);
        }
        if let Some(t) = &self.terms {
            let mut h = Mat::<f64>::zeros(n, n);
            t.add_hessian(&y[..n], 1.0, &mut h);
            for i in 0..n {
                for c in 0..n {
                    j[(i, c)] -= s.inv_mass[i] * h[(i, c)];
                }
            }
        }
        Mat::from_fn(2 * n, 2 * n, |r, c| {
            if r < n {
                (c == n + r) as u8 as f64
            } else {
                j[(r - n, c)]
            }
        })
    }

    /// The static equilibrium `y_s = (q_s, 0)` at p∞ (Newton from `start`,
    /// or from q = 0; the exact Jacobian), to `max_i |q̈_i| / ω_i² < 1e-13 h`.
    pub fn static_equilibrium(&self, p_inf: f64, start: Option<&[f64]>) -> Result<Vec<f64>> {
        use faer::linalg::solvers::Solve;
        let s = &self.system;
        let n = s.basis_size();
        let mut y = match start {
            Some(y0) => y0.to_vec(),
            None => vec![0.0; 2 * n],
        };
        y[n..].iter_mut().for_each(|v| *v = 0.0);
        let mut acc = vec![0.0; n];
        let mut res = f64::INFINITY;
        for _ in 0..40 {
            self.accelerations(p_inf, &y, &mut acc);
            res = (0..n)
                .map(|i| (acc[i] / s.omega2[i].abs().max(f64::MIN_POSITIVE)).abs())
                .fold(0.0, f64::max)
                / s.h;
            if res < 1e-13 {
                return Ok(y);
            }
            let jac = self.jacobian(p_inf, &y);
            let k = Mat::<f64>::from_fn(n, n, |r, c| jac[(n + r, c)]);
            let rhs = Mat::<f64>::from_fn(n, 1, |r, _| -acc[r]);
            let dq = k.partial_piv_lu().solve(&rhs);
            for i in 0..n {
                y[i] += dq[(i, 0)];
            }
        }
        Err(Error::Other(format!(
            "imperfection: static equilibrium did not converge at p∞ = {p_inf} (residual {res:e} h)"
        )))
    }

    /// Eigenvalues of the linearisation about the static equilibrium at p∞.
    pub fn linear_eigenvalues(&self, p_inf: f64) -> Result<Vec<faer::c64>> {
        let n = self.system.basis_size();
        let y = self.static_equilibrium(p_inf, None)?;
        balanced(self.jacobian(p_inf, &y), n)
            .eigenvalues()
            .map_err(|e| Error::Eigen(format!("{e:?}")))
    }

    /// Natural frequencies (rad/s, ascending) of the imperfect shell about
    /// its static equilibrium with the flow off: `√eig(M⁻¹ ∂²U/∂q²)`, by the
    /// symmetric form `M^{-½} K M^{-½}` (no damping).
    pub fn vacuum_frequencies(&self) -> Result<Vec<f64>> {
        let s = &self.system;
        let n = s.basis_size();
        let y = self.static_equilibrium(0.0, None)?;
        let mut k = Mat::<f64>::zeros(n, 2 * n);
        for i in 0..n {
            k[(i, i)] = s.omega2[i] / s.inv_mass[i];
        }
        if let Some(st) = &s.structure {
            let ones = vec![-1.0; n];
            st.add_jacobian(&y[..n], &(0..n).collect::<Vec<_>>(), &ones, &mut k);
        }
        if let Some(t) = &self.terms {
            t.add_hessian(&y[..n], 1.0, &mut k);
        }
        let scaled = Mat::<f64>::from_fn(n, n, |r, c| {
            0.5 * (k[(r, c)] + k[(c, r)]) * (s.inv_mass[r] * s.inv_mass[c]).sqrt()
        });
        let evd = scaled
            .self_adjoint_eigen(faer::Side::Lower)
            .map_err(|e| Error::Eigen(format!("{e:?}")))?;
        Ok(evd
            .S()
            .column_vector()
            .iter()
            .map(|&l| l.max(0.0).sqrt())
            .collect())
    }

    /// The Hopf points of the imperfect shell in (0, p_max]: `p_j` is the
    /// lowest p∞ at which j complex pairs of the linearisation about the
    /// static equilibrium lie in Re s > 0, j = 1..=count (200 samples, then
    /// bisection to `rel` relative), with ω = Im s of the pair that crossed.
    /// Where the perfect shell has a double pair, the two coincide; an
    /// imperfection that splits the pair separates them.
    pub fn hopf_points(&self, p_max: f64, count: usize, rel: f64) -> Result<Vec<(f64, f64)>> {
        let unstable = |p: f64| -> Result<(usize, Vec<faer::c64>)> {
            let ev = self.linear_eigenvalues(p)?;
            // Complex eigenvalues in Re s > 0, counted in pairs, either member
            // (round-off may tip one of a conjugate pair only): j = 1 is then
            // the criterion of `hopf_point`, max Re of the complex ones > 0.
            let k = ev.iter().filter(|z| z.im != 0.0 && z.re > 0.0).count();
            Ok((k.div_ceil(2), ev))
        };
        let samples = 200;
        let mut out = Vec::new();
        // Stable at p∞ = 0 (a conservative system: there the real parts are
        // round-off), as [`crate::nonlinear::orbits::continuation::hopf_point`] assumes.
        let mut lo = 0.0;
        let mut k_lo = 0;
        let mut step = 1;
        for j in 1..=count {
            if k_lo >= j {
                return Err(Error::Other(format!(
                    "imperfection: {k_lo} pairs unstable at p∞ = {lo} (below a Hopf point)"
                )));
            }
            let mut hi = None;
            while step <= samples {
                let p = p_max * step as f64 / samples as f64;
                let (k, _) = unstable(p)?;
                if k >= j {
                    hi = Some(p);
                    break;
                }
                lo = p;
                step += 1;
            }
            let mut hi = hi.ok_or(Error::FlutterNotBracketed { p_inf_max: p_max })?;
            let mut a = lo;
            while hi - a > rel * hi {
                let mid = 0.5 * (a + hi);
                if unstable(mid)?.0 >= j {
                    hi = mid;
                } else {
                    a = mid;
                }
            }
            let p = 0.5 * (a + hi);
            // ω: the j-th complex pair by Re at the crossing (for j = 1 the
            // eigenvalue `hopf_point` takes: the complex one of largest Re).
            let ev = self.linear_eigenvalues(p)?;
            let mut complex: Vec<faer::c64> = ev.into_iter().filter(|z| z.im != 0.0).collect();
            let omega = if j == 1 {
                complex
                    .iter()
                    .max_by(|a, b| a.re.total_cmp(&b.re))
                    .map(|z| z.im.abs())
            } else {
                complex.retain(|z| z.im > 0.0);
                complex.sort_by(|a, b| b.re.total_cmp(&a.re));
                complex.get(j - 1).map(|z| z.im)
            }
            .ok_or_else(|| Error::Other("no oscillatory eigenvalue".into()))?;
            out.push((p, omega));
            lo = a;
            k_lo = unstable(a)?.0;
        }
        Ok(out)
    }
}

/// The static equilibrium at one p∞ and its slope: `y_s = (q_s, 0)` and
/// `dy_s/dp∞ = (−K_s⁻¹ ∂q̈/∂p∞, 0)`, `K_s = ∂q̈/∂q` at y_s (implicit
/// function theorem on q̈(q_s(p), p) = 0).
#[derive(Debug, Clone)]
struct StaticState {
    y: Vec<f64>,
    dydp: Vec<f64>,
}

/// The imperfect shell's motion about its static equilibrium, as a
/// [`PeriodicSystem`]: the state is the displacement `x = y − y_s(p∞)` from
/// the static equilibrium at the same p∞,
///
/// ```text
/// ẋ = f̃(x, p) = f(x + y_s(p), p)          f: ImperfectShell::vector_field
/// ∂f̃/∂x = J(x + y_s(p), p)               (the exact Jacobian: the same monodromy)
/// ∂f̃/∂p = ∂f/∂p + J (dy_s/dp),   dy_s/dp = (−K_s⁻¹ ∂q̈/∂p, 0)
/// ```
///
/// so x = 0 is the equilibrium at every p∞ and the periodic-orbit kernel
/// (Hopf point about x = 0, the start from its eigenvector, the amplitude
/// closure `q_lead(0)/h`, the trivial-equilibrium guards, the normal-form
/// scaling of a guess) applies unchanged. **Amplitude**: an orbit's
/// `amplitude`, `q_max`, `q_min` are those of x, the oscillation about the
/// static equilibrium at the orbit's p∞; its series' mean Q₀ is the mean's
/// nonlinear drift beyond q_s (the mean deflection is q_s + Q₀). Chosen
/// because the Hopf orbit is born at zero amplitude about q_s (so the
/// amplitude tends to the perfect shell's as A₀ → 0), and because q_s has a
/// lead component when the imperfection has the lead's shape: measured from
/// q = 0 the static deflection would be reported as oscillation.
///
/// y_s(p) is solved by [`ImperfectShell::static_equilibrium`] from q = 0
/// (a function of p alone, whatever the history of calls) and kept for the
/// last four p∞ (the harmonic balance evaluates its samples at one p). With
/// every amplitude zero y_s = 0 is not solved: the field is the perfect
/// shell's, bit for bit. Where the equilibrium does not converge the field
/// is NaN, which the solvers treat as leaving the physical range.
pub struct ImperfectOscillation<'a> {
    shell: &'a ImperfectShell,
    lead: usize,
    cache: std::sync::Mutex<Vec<(u64, std::sync::Arc<StaticState>)>>,
}

impl<'a> ImperfectOscillation<'a> {
    /// About the static equilibrium of `shell`, measured on its lead mode.
    pub fn new(shell: &'a ImperfectShell) -> Self {
        Self {
            shell,
            lead: shell.system.lead,
            cache: std::sync::Mutex::new(Vec::new()),
        }
    }

    /// The same, measured on coordinate `lead` (a split pair's orbits move
    /// either the cos or the sin mode).
    pub fn with_lead(mut self, lead: usize) -> Self {
        assert!(lead < self.shell.system.basis_size(), "lead {lead}");
        self.lead = lead;
        self
    }

    pub fn shell(&self) -> &ImperfectShell {
        self.shell
    }

    /// `y_s(p∞) = (q_s, 0)` (an error where Newton does not converge).
    pub fn static_state(&self, p_inf: f64) -> Result<Vec<f64>> {
        let st = self.state(p_inf);
        if st.y.iter().all(|v| v.is_finite()) {
            Ok(st.y.clone())
        } else {
            self.shell.static_equilibrium(p_inf, None)
        }
    }

    /// The shell's state `y = x + y_s(p∞)` of a displacement x.
    pub fn absolute(&self, p_inf: f64, x: &[f64]) -> Vec<f64> {
        match &self.shell.terms {
            None => x.to_vec(),
            Some(_) => {
                let st = self.state(p_inf);
                x.iter().zip(&st.y).map(|(a, b)| a + b).collect()
            }
        }
    }

    fn state(&self, p_inf: f64) -> std::sync::Arc<StaticState> {
        let key = p_inf.to_bits();
        {
            let cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            if let Some((_, st)) = cache.iter().find(|(k, _)| *k == key) {
                return st.clone();
            }
        }
        let st = std::sync::Arc::new(self.solve(p_inf));
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        if cache.len() >= 4 {
            cache.remove(0);
        }
        cache.push((key, st.clone()));
        st
    }

    fn solve(&self, p_inf: f64) -> StaticState {
        use faer::linalg::solvers::Solve;
        let sh = self.shell;
        let n = sh.system.basis_size();
        let Ok(y) = sh.static_equilibrium(p_inf, None) else {
            return StaticState {
                y: vec![f64::NAN; 2 * n],
                dydp: vec![f64::NAN; 2 * n],
            };
        };
        let jac = sh.jacobian(p_inf, &y);
        let k = Mat::<f64>::from_fn(n, n, |r, c| jac[(n + r, c)]);
        let mut ap = vec![0.0; n];
        sh.acceleration_parameter_derivative(&y, &mut ap);
        let rhs = Mat::<f64>::from_fn(n, 1, |r, _| -ap[r]);
        let dq = k.partial_piv_lu().solve(&rhs);
        let mut dydp = vec![0.0; 2 * n];
        for i in 0..n {
            dydp[i] = dq[(i, 0)];
        }
        StaticState { y, dydp }
    }

    /// `∂f̃/∂p` from the shell's state y, its Jacobian there and y_s's slope.
    fn dfdp(&self, y: &[f64], j: &Mat<f64>, st: Option<&StaticState>, out: &mut [f64]) {
        let n = self.shell.system.basis_size();
        out[..n].iter_mut().for_each(|v| *v = 0.0);
        self.shell
            .acceleration_parameter_derivative(y, &mut out[n..]);
        if let Some(st) = st {
            for (r, o) in out.iter_mut().enumerate() {
                *o += (0..n).map(|c| j[(r, c)] * st.dydp[c]).sum::<f64>();
            }
        }
    }
}

impl ImperfectShell {
    /// `∂q̈/∂p∞` at y: the piston force is p∞ times a function of the
    /// surface `q + q₀` and q̇ (seed Eq. 16); nothing else depends on p∞.
    pub fn acceleration_parameter_derivative(&self, y: &[f64], out: &mut [f64]) {
        let s = &self.system;
        s.piston.contract(&self.total(y), true, out);
        for (a, m) in out.iter_mut().zip(&s.inv_mass) {
            *a *= -m;
        }
    }
}

impl PeriodicSystem for ImperfectOscillation<'_> {
    fn coordinates(&self) -> usize {
        self.shell.system.basis_size()
    }
    fn lead(&self) -> usize {
        self.lead
    }
    fn length_scale(&self) -> f64 {
        self.shell.system.h
    }
    fn time_step(&self) -> f64 {
        self.shell.system.dt
    }
    fn vector_field(&self, p: f64, x: &[f64], dx: &mut [f64]) {
        let y = self.absolute(p, x);
        self.shell.vector_field(p, &y, dx);
    }
    fn vector_field_jacobian(&self, p: f64, x: &[f64]) -> Mat<f64> {
        self.shell.jacobian(p, &self.absolute(p, x))
    }
    fn vector_field_and_jacobian(&self, p: f64, x: &[f64], dx: &mut [f64]) -> Mat<f64> {
        let y = self.absolute(p, x);
        self.shell.vector_field(p, &y, dx);
        self.shell.jacobian(p, &y)
    }
    fn linearization(
        &self,
        p: f64,
        x: &[f64],
        dx: &mut [f64],
        dfdp: Option<&mut [f64]>,
    ) -> Mat<f64> {
        let y = self.absolute(p, x);
        self.shell.vector_field(p, &y, dx);
        let j = self.shell.jacobian(p, &y);
        if let Some(d) = dfdp {
            let st = self.shell.terms.as_ref().map(|_| self.state(p));
            self.dfdp(&y, &j, st.as_deref(), d);
        }
        j
    }
    /// Exact (module docs of [`ImperfectOscillation`]).
    fn parameter_derivative(&self, p: f64, x: &[f64], _f: &[f64], dfdp: &mut [f64]) {
        let y = self.absolute(p, x);
        match &self.shell.terms {
            None => self.dfdp(&y, &Mat::zeros(0, 0), None, dfdp),
            Some(_) => {
                let j = self.shell.jacobian(p, &y);
                let st = self.state(p);
                self.dfdp(&y, &j, Some(&st), dfdp);
            }
        }
    }
}
