//! Mesh, assembly of the global matrices and end conditions (SPEC §2).

use super::element::{DOFS, ElementFunctions, ElementMatrices, Mat8};
use super::{Prestress, Shell, invalid};
use crate::error::{Error, Result};
use crate::linalg::{Banded, SymmetricEigen, lowest_eigenpairs, symmetric_generalized_eigen};
use faer::Mat;
use std::str::FromStr;

/// Boundary condition at one end of the shell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EndCondition {
    /// u = v = w = w,x = 0.
    Clamped,
    /// Shear diaphragm: v = w = 0.
    SimplySupported,
    /// Nothing fixed.
    Free,
}

impl EndCondition {
    /// Local nodal dofs `(u, w, w,x, v)` = (0, 1, 2, 3) fixed by this condition.
    pub fn fixed_dofs(self) -> &'static [usize] {
        match self {
            EndCondition::Clamped => &[0, 1, 2, 3],
            EndCondition::SimplySupported => &[1, 3],
            EndCondition::Free => &[],
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            EndCondition::Clamped => "clamped",
            EndCondition::SimplySupported => "simply-supported",
            EndCondition::Free => "free",
        }
    }
}

impl FromStr for EndCondition {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "clamped" => Ok(EndCondition::Clamped),
            "simply-supported" => Ok(EndCondition::SimplySupported),
            "free" => Ok(EndCondition::Free),
            _ => Err(invalid(
                "shell.ends",
                format!("{s:?}"),
                "expected \"clamped\", \"simply-supported\" or \"free\"",
            )),
        }
    }
}

impl std::fmt::Display for EndCondition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// End conditions at x = 0 (`start`) and x = L (`end`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Ends {
    pub start: EndCondition,
    pub end: EndCondition,
}

impl Ends {
    pub fn new(start: EndCondition, end: EndCondition) -> Self {
        Self { start, end }
    }
    pub fn both(c: EndCondition) -> Self {
        Self { start: c, end: c }
    }
}

/// Element lengths along the axis, from x = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    lengths: Vec<f64>,
}

impl Mesh {
    /// `elements` equal elements over `length`.
    pub fn uniform(length: f64, elements: usize) -> Result<Self> {
        if elements == 0 {
            return Err(invalid(
                "shell.elements",
                elements,
                "need at least 1 element",
            ));
        }
        if !(length.is_finite() && length > 0.0) {
            return Err(invalid("shell.L", length, "must be finite and > 0"));
        }
        Ok(Self {
            lengths: vec![length / elements as f64; elements],
        })
    }

    /// Arbitrary positive element lengths.
    pub fn from_lengths(lengths: Vec<f64>) -> Result<Self> {
        if lengths.is_empty() {
            return Err(invalid("shell.elements", 0, "need at least 1 element"));
        }
        if let Some(bad) = lengths.iter().find(|l| !(l.is_finite() && **l > 0.0)) {
            return Err(invalid("mesh.lengths", bad, "element lengths must be > 0"));
        }
        Ok(Self { lengths })
    }

    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }

    pub fn elements(&self) -> usize {
        self.lengths.len()
    }

    /// x of each nodal circle.
    pub fn nodes(&self) -> Vec<f64> {
        let mut x = vec![0.0];
        for l in &self.lengths {
            x.push(x.last().copied().unwrap_or(0.0) + l);
        }
        x
    }
}

/// Half bandwidth of the assembled matrices: an element couples the 8 dofs
/// of its two nodes, numbered node after node.
pub const BANDWIDTH: usize = 2 * 4 - 1;

/// Natural frequencies and mode shapes of the prestressed shell in vacuo.
#[derive(Debug, Clone)]
pub struct Modes {
    /// Ascending, Hz.
    pub freqs_hz: Vec<f64>,
    /// Eigenvalues ω² (rad²/s²), ascending.
    pub omega2: Vec<f64>,
    /// Mode shapes over *all* global dofs (fixed ones zero), one column per mode,
    /// mass-normalised: `Φᵀ M Φ = I`.
    pub shapes: Mat<f64>,
}

/// The assembled structural system of one shell for one wave number n: global
/// mass, stiffness, initial-stress and linear aerodynamic matrices, and the
/// end conditions. Built once per (shell, ends, mesh, n) and reused for every
/// pm, px, Mach and p∞.
#[derive(Debug, Clone)]
pub struct StructuralSystem {
    pub shell: Shell,
    pub ends: Ends,
    pub mesh: Mesh,
    pub n: usize,
    /// Global matrices over all 4·(elements+1) dofs, banded (half width
    /// [`BANDWIDTH`]). The initial-stress matrices are per unit pm and px:
    /// `KI = pm K_pm + px K_px` (prestress is linear), so one system serves
    /// every pm, px, Mach and amplitude of a study.
    pub mass: Banded,
    pub stiffness: Banded,
    pub initial_stress_pm: Banded,
    pub initial_stress_px: Banded,
    /// `∫∫ N_wᵀ N_w,x dA` and `∫∫ N_wᵀ N_w dA`, assembled (piston theory).
    pub w_wx: Banded,
    pub w_w: Banded,
    /// Global dofs left free by the end conditions, ascending.
    pub free: Vec<usize>,
    /// Ms, Ks, K_pm, K_px restricted to the free dofs, once per system: a
    /// job's matrices are then one combination, with no restriction.
    reduced: [Banded; 4],
    /// Displacement functions of each element (shared by equal-length elements).
    element_functions: Vec<ElementFunctions>,
    element_kind: Vec<usize>,
    /// Largest condition number of the elements' `[A]`.
    pub max_condition: f64,
}

impl StructuralSystem {
    /// Builds and assembles all element matrices. Elements of equal length share
    /// one computation (a uniform mesh computes a single element).
    pub fn new(shell: &Shell, ends: Ends, mesh: &Mesh, n: usize) -> Result<Self> {
        shell.validate()?;
        let mut kinds: Vec<(f64, ElementMatrices, ElementFunctions)> = Vec::new();
        let mut element_kind = Vec::with_capacity(mesh.elements());
        for &l in mesh.lengths() {
            let found = kinds
                .iter()
                .position(|(kl, _, _)| (kl - l).abs() <= 1e-12 * l);
            let idx = match found {
                Some(i) => i,
                None => {
                    let (m, f) = ElementMatrices::new(shell, n, l)?;
                    kinds.push((l, m, f));
                    kinds.len() - 1
                }
            };
            element_kind.push(idx);
        }
        let dofs = 4 * (mesh.elements() + 1);
        let assemble = |pick: &dyn Fn(&ElementMatrices) -> &Mat8| {
            let blocks: Vec<&Mat8> = element_kind.iter().map(|&k| pick(&kinds[k].1)).collect();
            Banded::assemble(dofs, BANDWIDTH, 4, &blocks)
        };
        // The exact integrals of symmetric forms are symmetric; their computed
        // asymmetry is round-off (up to ~1e-6 of an entry for very thin shells
        // at high n, where the exponential terms cancel), which would make the
        // eigenpairs depend on which triangle a solver reads.
        let symmetric = |pick: &dyn Fn(&ElementMatrices) -> &Mat8| {
            let mut a = assemble(pick);
            a.symmetrize();
            a
        };
        let mass = symmetric(&|m| &m.mass);
        let stiffness = symmetric(&|m| &m.stiffness);
        let initial_stress_pm = symmetric(&|m| &m.initial_stress_pm);
        let initial_stress_px = symmetric(&|m| &m.initial_stress_px);
        let w_wx = assemble(&|m| &m.w_wx);
        let w_w = symmetric(&|m| &m.w_w);
        let last = 4 * mesh.elements();
        let mut fixed: Vec<usize> = ends.start.fixed_dofs().to_vec();
        fixed.extend(ends.end.fixed_dofs().iter().map(|d| last + d));
        let free: Vec<usize> = (0..dofs).filter(|d| !fixed.contains(d)).collect();
        let reduced =
            [&mass, &stiffness, &initial_stress_pm, &initial_stress_px].map(|a| a.restrict(&free));
        let max_condition = kinds.iter().map(|k| k.1.condition).fold(0.0, f64::max);
        Ok(Self {
            shell: *shell,
            ends,
            mesh: mesh.clone(),
            n,
            mass,
            stiffness,
            initial_stress_pm,
            initial_stress_px,
            w_wx,
            w_w,
            free,
            reduced,
            element_functions: kinds.into_iter().map(|k| k.2).collect(),
            element_kind,
            max_condition,
        })
    }

    /// Number of global dofs (before end conditions).
    pub fn dofs(&self) -> usize {
        self.mass.dim()
    }

    /// `Ks + KI(pm, px) = Ks + pm K_pm + px K_px` over all dofs.
    pub fn total_stiffness(&self, p: Prestress) -> Banded {
        Banded::combination(&[
            (1.0, &self.stiffness),
            (p.pm, &self.initial_stress_pm),
            (p.px, &self.initial_stress_px),
        ])
    }

    /// `Ks + KI(pm, px)` on the free dofs (the same entries as
    /// `reduce(total_stiffness(p))`, from the cached restrictions).
    fn reduced_stiffness(&self, p: Prestress) -> Banded {
        let [_, k, k_pm, k_px] = &self.reduced;
        Banded::combination(&[(1.0, k), (p.pm, k_pm), (p.px, k_px)])
    }

    /// Restricts a global matrix to the free dofs.
    pub fn reduce(&self, a: &Banded) -> Banded {
        a.restrict(&self.free)
    }

    /// The in-vacuo eigenproblem of the prestressed shell on the free dofs,
    /// `(Ks + KI) φ = ω² Ms φ`, *every* eigenpair by the dense solver (the
    /// oracle of [`Self::in_vacuo_eigen_lowest`], and the full FE system of
    /// `flutter_modes = 0`); eigenvectors over the free dofs.
    ///
    /// Fails with [`Error::Buckled`] if the prestress makes the stiffness indefinite.
    pub fn in_vacuo_eigen(&self, p: Prestress) -> Result<SymmetricEigen> {
        let k = self.reduced_stiffness(p).to_dense();
        let m = self.reduced[0].to_dense();
        self.checked_eigen(p, symmetric_generalized_eigen(k.as_ref(), m.as_ref()))
    }

    /// The `count` lowest eigenpairs of [`Self::in_vacuo_eigen`] by banded
    /// shift-and-invert Lanczos: the same values to ~1e-12, the same errors.
    pub fn in_vacuo_eigen_lowest(&self, p: Prestress, count: usize) -> Result<SymmetricEigen> {
        let k = self.reduced_stiffness(p);
        self.checked_eigen(p, lowest_eigenpairs(&k, &self.reduced[0], count))
    }

    /// Names the shell's errors of an eigen solve, and refuses a buckled shell.
    fn checked_eigen(&self, p: Prestress, eig: Result<SymmetricEigen>) -> Result<SymmetricEigen> {
        // An eigenvalue that is not finite is an overflow of the matrices
        // (E = 1e308), not a buckled shell.
        let buckled = |eigenvalue: f64| {
            if eigenvalue.is_finite() {
                Error::Buckled {
                    n: self.n,
                    pm: p.pm,
                    px: p.px,
                    eigenvalue,
                }
            } else {
                Error::OutOfModelRange { n: self.n }
            }
        };
        let eig = eig.map_err(|e| match e {
            Error::MassNotPositiveDefinite { .. } => Error::MassNotPositiveDefinite { n: self.n },
            Error::NotPositiveDefinite { lowest } => buckled(lowest),
            other => other,
        })?;
        // Rigid-body modes (free ends, axial translation under shear diaphragms)
        // come out as round-off of K, ~ε·max K_ii = 1e-6 σ; physical negative
        // eigenvalues are many decades larger.
        if eig.values.iter().any(|w| !w.is_finite()) || !eig.shift.is_finite() {
            return Err(Error::OutOfModelRange { n: self.n });
        }
        match eig.values.first() {
            Some(&lowest) if lowest < -1e-2 * eig.shift => Err(buckled(lowest)),
            _ => Ok(eig),
        }
    }

    /// Natural frequencies (Hz, ascending) and mass-normalised mode shapes of the
    /// prestressed shell: `(Ks + KI) φ = ω² Ms φ`, every mode (dense).
    pub fn modes(&self, p: Prestress) -> Result<Modes> {
        self.modes_of(self.in_vacuo_eigen(p)?)
    }

    /// The `count` lowest modes of [`Self::modes`] (banded Lanczos).
    pub fn lowest_modes(&self, p: Prestress, count: usize) -> Result<Modes> {
        self.modes_of(self.in_vacuo_eigen_lowest(p, count)?)
    }

    fn modes_of(&self, eig: SymmetricEigen) -> Result<Modes> {
        let (omega2, vecs) = (eig.values, eig.vectors);
        let freqs_hz = omega2
            .iter()
            .map(|&w2| w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect();
        let mut shapes = Mat::<f64>::zeros(self.dofs(), vecs.ncols());
        for c in 0..vecs.ncols() {
            for (i, &d) in self.free.iter().enumerate() {
                shapes[(d, c)] = vecs[(i, c)];
            }
        }
        Ok(Modes {
            freqs_hz,
            omega2,
            shapes,
        })
    }

    /// Natural frequencies only (Hz, ascending), every mode (dense).
    pub fn frequencies_hz(&self, p: Prestress) -> Result<Vec<f64>> {
        Ok(self.modes(p)?.freqs_hz)
    }

    /// The `count` lowest natural frequencies (Hz, ascending; banded Lanczos).
    pub fn lowest_frequencies_hz(&self, p: Prestress, count: usize) -> Result<Vec<f64>> {
        Ok(self.lowest_modes(p, count)?.freqs_hz)
    }

    /// Shape functions of the seven fields `(u, u,x, v, v,x, w, w,x, w,xx)` at
    /// axial position x: the element containing x and its 7×8 matrix, which
    /// multiplies the element's dofs `4e .. 4e + 8` of a global dof vector.
    pub fn field_shape_at(&self, x: f64) -> (usize, [[f64; DOFS]; super::element::FIELDS]) {
        let nodes = self.mesh.nodes();
        let e = nodes
            .windows(2)
            .position(|w| x <= w[1])
            .unwrap_or(self.mesh.elements() - 1);
        let local = x - nodes[e];
        (
            e,
            self.element_functions[self.element_kind[e]].field_shape(local),
        )
    }

    /// Displacements `(u, v, w, w,x)` at axial position x (amplitudes of the
    /// trigonometric factors) for a global dof vector, from the element
    /// displacement functions (not interpolated between nodes).
    pub fn displacement_at(&self, dofs: &[f64], x: f64) -> [f64; 4] {
        let nodes = self.mesh.nodes();
        let e = nodes
            .windows(2)
            .position(|w| x <= w[1])
            .unwrap_or(self.mesh.elements() - 1);
        let local = x - nodes[e];
        let n = self.element_functions[self.element_kind[e]].shape(local);
        let mut out = [0.0; 4];
        for (row, o) in out.iter_mut().enumerate() {
            *o = (0..DOFS).map(|k| n[row][k] * dofs[4 * e + k]).sum();
        }
        out
    }
}
