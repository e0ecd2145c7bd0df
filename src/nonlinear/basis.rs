//! Modal basis of the nonlinear equations (seed Eq. 22; SPEC §2): real modes of
//! the in-vacuo prestressed shell, each normalised so that `max |w| = 1` over
//! the shell, sampled at Gauss–Legendre points of every element.
//!
//! ```text
//! w(x, θ, t) = Σ_j q_j(t) W_j(x) Θ_j(θ),   Θ_j ∈ {cos n_j θ, sin n_j θ},   max_x |W_j| = 1
//! m_j = ∫∫ ρh (u_j² + v_j² + w_j²) dA = φ_jᵀ M φ_j,   ω_j² = φ_jᵀ (Ks + KI) φ_j / m_j
//! ```
//!
//! Families: the axial modes of n (`cos nθ`), their companions (`sin nθ`: the
//! same x-functions and frequencies, u and v trig factors swapped), the
//! axisymmetric modes n = 0 and the `cos 2nθ` modes, which the quadratic terms
//! of piston theory couple to n (cos² nθ = ½ + ½ cos 2nθ). Modes of different
//! families are orthogonal through θ, modes of one family through M.

use crate::error::{Error, Result};
use crate::quadrature::gauss_legendre_unit;
use crate::shell::{Prestress, StructuralSystem};
use std::f64::consts::PI;

/// Circumferential factor of a mode's w.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Trig {
    Cos,
    Sin,
}

/// Which modes the coupled model keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BasisSpec {
    /// Lowest radial (w-dominated) axial modes kept per family.
    pub axial_modes: usize,
    /// The companion `sin nθ` family of n.
    pub companion: bool,
    /// The axisymmetric n = 0 family.
    pub axisymmetric: bool,
    /// The `cos 2nθ` family.
    pub double: bool,
    /// The `sin 2nθ` family beside `cos 2nθ` (with `double`), the same
    /// x-functions and frequencies: the companion of n drives it
    /// ((cos nθ)(sin nθ) = ½ sin 2nθ), so a basis that rotates (travelling
    /// waves, [`super::symmetry::O2Action`]) needs it. Off by default: a
    /// motion of cos nθ alone leaves it at zero.
    pub double_companion: bool,
    /// Radial modes of the axisymmetric family when it differs from
    /// `axial_modes` (`None`: the same number). Its breathing modes crowd at
    /// the ring frequency and the quadratic strains of n feed its odd axial
    /// orders, so it often wants more terms than the others.
    pub axisymmetric_modes: Option<usize>,
    /// Radial modes of the `cos 2nθ` family when it differs from
    /// `axial_modes` (`None`: the same number). The linear flutter onset of n
    /// needs many axial modes of n (the seed shell: 12 for 1e-3), while the
    /// quadratic terms reach cos 2nθ through its low axial orders; its own
    /// higher modes, membrane-stiff and coupled by piston theory, flutter by
    /// themselves (n = 26, pm = 0.5, 6–10 of them: 1.05–1.17 psi, below the
    /// onset of n) and cost O(N⁴) in the cubic tensors.
    pub double_modes: Option<usize>,
    /// Take the axisymmetric modes from a smooth Ritz space (Legendre u₀, w₀,
    /// in-plane inertia neglected: [`super::structure::ritz_axisymmetric_modes`])
    /// instead of the hybrid FE system. The FE breathing modes of n = 0 crowd
    /// within 3 % of the ring frequency and, on elements longer than the
    /// bending wavelength ~2.4√(Rh), carry element-scale wiggles (the lowest
    /// by frequency after m = 1 have 20–30 sign changes), so their coupling to
    /// the quadratic strains of n converges only as the mesh is refined (the
    /// seed shell's ω_NL/ω − 1 at A/h = 0.1: +3.8e-3 on 20 elements, +1.2e-3 on
    /// 40, +7e-5 on 80). The geometric nonlinearity needs the smooth m = 1, 3, 5, ….
    pub axisymmetric_ritz: bool,
}

impl Default for BasisSpec {
    /// 3 axial modes of each of cos nθ, sin nθ, n = 0 and cos 2nθ: 12 modes.
    fn default() -> Self {
        Self {
            axial_modes: 3,
            companion: true,
            axisymmetric: true,
            double: true,
            double_companion: false,
            axisymmetric_modes: None,
            double_modes: None,
            axisymmetric_ritz: false,
        }
    }
}

impl BasisSpec {
    /// One mode of n alone: the uncoupled model's basis.
    pub fn single() -> Self {
        Self {
            axial_modes: 1,
            companion: false,
            axisymmetric: false,
            double: false,
            double_companion: false,
            axisymmetric_modes: None,
            double_modes: None,
            axisymmetric_ritz: false,
        }
    }
}

/// One mode of the basis.
#[derive(Debug, Clone, PartialEq)]
pub struct BasisMode {
    /// Circumferential wave number and factor of w.
    pub n: usize,
    pub trig: Trig,
    /// Index among the radial modes of its family (0 = lowest).
    pub axial: usize,
    /// In-vacuo prestressed ω² (rad²/s²).
    pub omega2: f64,
    /// Modal mass `φᵀ M φ` after the `max |w| = 1` normalisation.
    pub mass: f64,
    /// Normalised shape over all global dofs of its n's system.
    pub dofs: Vec<f64>,
    /// `W(x_g)` and `W'(x_g)` at the axial quadrature points.
    pub w: Vec<f64>,
    pub wx: Vec<f64>,
    /// The seven fields `(u, u,x, v, v,x, w, w,x, w,xx)` at the points when the
    /// mode comes from a Ritz space instead of the FE system (`dofs` then empty).
    pub ritz_fields: Option<Vec<[f64; crate::shell::element::FIELDS]>>,
}

impl BasisMode {
    /// ∫₀^{2π} Θ² dθ.
    pub fn theta_norm(&self) -> f64 {
        if self.n == 0 { 2.0 * PI } else { PI }
    }
}

/// Gauss–Legendre points of every element: x and `dx` weights.
#[derive(Debug, Clone, PartialEq)]
pub struct AxialRule {
    pub x: Vec<f64>,
    pub weight: Vec<f64>,
}

impl AxialRule {
    pub fn new(sys: &StructuralSystem, points_per_element: usize) -> Self {
        let unit = gauss_legendre_unit(points_per_element);
        let nodes = sys.mesh.nodes();
        let mut x = Vec::new();
        let mut weight = Vec::new();
        for e in nodes.windows(2) {
            let l = e[1] - e[0];
            for &(s, w) in &unit {
                x.push(e[0] + s * l);
                weight.push(w * l);
            }
        }
        Self { x, weight }
    }
}

/// Fraction of a mass-normalised mode's kinetic energy carried by w:
/// `ρh φᵀ W_w φ` (1 for a purely radial mode).
pub(crate) fn radial_fraction(sys: &StructuralSystem, phi: &[f64]) -> f64 {
    sys.shell.rho * sys.shell.h * sys.w_w.bilinear(phi, phi)
}

/// The `count` lowest radial modes (radial energy fraction > ½, which drops
/// the rigid axial translation and the torsion of n = 0 and the u-, v-dominated
/// branches) of one system, normalised to `max |W| = 1` with `W > 0` at the max.
pub fn radial_modes(
    sys: &StructuralSystem,
    prestress: Prestress,
    rule: &AxialRule,
    count: usize,
    trig: Trig,
) -> Result<Vec<BasisMode>> {
    // The lowest modes by Lanczos, more of them until `count` are radial
    // (the u- and v-dominated branches interleave at low n).
    let free = sys.free.len();
    let mut wanted = (3 * count + 6).min(free);
    let modes = loop {
        let modes = sys.lowest_modes(prestress, wanted)?;
        let radial = (0..modes.shapes.ncols())
            .filter(|&c| {
                let phi: Vec<f64> = (0..sys.dofs()).map(|i| modes.shapes[(i, c)]).collect();
                radial_fraction(sys, &phi) >= 0.5
            })
            .count();
        if radial >= count || wanted == free {
            break modes;
        }
        wanted = (2 * wanted).min(free);
    };
    let dofs = sys.dofs();
    let mut out = Vec::with_capacity(count);
    for c in 0..modes.shapes.ncols() {
        if out.len() == count {
            break;
        }
        let phi: Vec<f64> = (0..dofs).map(|i| modes.shapes[(i, c)]).collect();
        if radial_fraction(sys, &phi) < 0.5 {
            continue;
        }
        // max |W| over the quadrature points and the nodes (W is smooth on an element).
        let mut w = Vec::with_capacity(rule.x.len());
        let mut wx = Vec::with_capacity(rule.x.len());
        let mut peak = 0.0f64;
        let mut peak_sign = 1.0;
        for &x in &rule.x {
            let d = sys.displacement_at(&phi, x);
            w.push(d[2]);
            wx.push(d[3]);
            if d[2].abs() > peak {
                peak = d[2].abs();
                peak_sign = d[2].signum();
            }
        }
        for &x in &sys.mesh.nodes() {
            let d = sys.displacement_at(&phi, x);
            if d[2].abs() > peak {
                peak = d[2].abs();
                peak_sign = d[2].signum();
            }
        }
        if !(peak > 0.0) {
            continue;
        }
        let scale = peak_sign / peak;
        out.push(BasisMode {
            n: sys.n,
            trig,
            axial: out.len(),
            omega2: modes.omega2[c],
            mass: scale * scale,
            dofs: phi.iter().map(|v| v * scale).collect(),
            w: w.iter().map(|v| v * scale).collect(),
            wx: wx.iter().map(|v| v * scale).collect(),
            ritz_fields: None,
        });
    }
    if out.len() < count {
        return Err(Error::Other(format!(
            "nonlinear basis: only {} radial modes of n = {} in the FE system ({} wanted)",
            out.len(),
            sys.n,
            count
        )));
    }
    Ok(out)
}

/// The coupled basis of [`BasisSpec`] around `sys.n` (the lead mode, the
/// lowest of cos nθ, comes first), in the order cos nθ, sin nθ, n = 0,
/// cos 2nθ, sin 2nθ. Builds the n = 0 and 2n systems on the same shell,
/// ends and mesh.
pub fn coupled_basis(
    sys: &StructuralSystem,
    prestress: Prestress,
    rule: &AxialRule,
    spec: &BasisSpec,
) -> Result<Vec<BasisMode>> {
    if spec.axial_modes == 0 {
        return Err(crate::shell::invalid(
            "nonlinear.axial_modes",
            0,
            "need at least 1 mode per family",
        ));
    }
    let k = spec.axial_modes;
    let own = radial_modes(sys, prestress, rule, k, Trig::Cos)?;
    let mut basis = own.clone();
    let n = sys.n;
    if n == 0 {
        return Ok(basis);
    }
    if spec.companion {
        basis.extend(own.into_iter().map(|m| BasisMode {
            trig: Trig::Sin,
            ..m
        }));
    }
    let k0 = spec.axisymmetric_modes.unwrap_or(k);
    for (wanted, wave, count) in [
        (spec.axisymmetric, 0, k0),
        (spec.double, 2 * n, spec.double_modes.unwrap_or(k)),
    ] {
        if wanted && count > 0 {
            let other = StructuralSystem::new(&sys.shell, sys.ends, &sys.mesh, wave)?;
            if wave == 0 && spec.axisymmetric_ritz {
                basis.extend(super::structure::ritz_axisymmetric_modes(
                    &other,
                    prestress,
                    rule,
                    // A degree-d space holds d + 1 modes: larger counts raise it.
                    super::structure::RITZ_DEGREE.max(count.saturating_sub(1)),
                    count,
                )?);
            } else {
                let modes = radial_modes(&other, prestress, rule, count, Trig::Cos)?;
                let companions: Vec<BasisMode> = if wave != 0 && spec.double_companion {
                    modes
                        .iter()
                        .map(|m| BasisMode {
                            trig: Trig::Sin,
                            ..m.clone()
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                basis.extend(modes);
                basis.extend(companions);
            }
        }
    }
    Ok(basis)
}
