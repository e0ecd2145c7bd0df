//! The modes a nonlinear basis is made of (seed Eq. 22; SPEC §2): real modes of
//! the in-vacuo prestressed shell, each normalised so that `max |w| = 1` over
//! the shell, sampled at Gauss–Legendre points of every element.
//!
//! ```text
//! w(x, θ, t) = Σ_j q_j(t) W_j(x) Θ_j(θ),   Θ_j ∈ {cos n_j θ, sin n_j θ},   max_x |W_j| = 1
//! m_j = ∫∫ ρh (u_j² + v_j² + w_j²) dA = φ_jᵀ M φ_j,   ω_j² = φ_jᵀ (Ks + KI) φ_j / m_j
//! ```
//!
//! [`BasisMode`] is one such mode, [`AxialRule`] the axial quadrature they are
//! sampled on, [`radial_modes`] the FE modes of one circumferential family;
//! [`super::basis`] puts the families together.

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
    /// Gauss–Legendre points per element for the modal integrals of a basis
    /// of `axial` modes of n (the most of its cos nθ and cos 2nθ families)
    /// and `axisymmetric` modes of n = 0 on `sys`'s mesh: the fewest that
    /// integrate the fastest product the quartic tensors hold to ~1e-14.
    ///
    /// ```text
    /// M = 2 (axial + axisymmetric)     half-waves of a product of four modes (two pairs)
    /// β = (3(1 − ν²))^¼ / √(R h)       decay rate of the thin-shell bending boundary layer
    /// θ = max((π/2) M, β L) h_max / L  the phase (or decay) of the fastest product across the
    ///                                  widest element, halved (a product of two layers: 2β)
    /// g = ⌈4.5 + 1.9 θ⌉ in 6..=16      the points whose error on cos(θ s), s ∈ [−1, 1], is
    ///                                  < 1e-14 (θ ≤ 0.63: 6 points, 3e-15; 1.0: 7; 1.5: 8;
    ///                                  2: 9; 3: 11)
    /// ```
    ///
    /// Seed shell, 160 elements, 12/2/20 modes (6 points): the continuation
    /// study's fold at n = 24, pm = 0 is that of 16 points (the rule before
    /// this one) in p/p_c to 1e-12 and in A/h to 7e-10, and the job takes
    /// 19 s instead of 47 s; 4 points move them by 9e-9 and 3e-8.
    pub fn points_for(sys: &StructuralSystem, axial: usize, axisymmetric: usize) -> usize {
        let shell = &sys.shell;
        let half_waves = 2 * (axial + axisymmetric);
        let nodes = sys.mesh.nodes();
        let widest = nodes.windows(2).map(|e| e[1] - e[0]).fold(0.0, f64::max);
        let length = nodes[nodes.len() - 1] - nodes[0];
        let beta = (3.0 * (1.0 - shell.nu * shell.nu)).powf(0.25) / (shell.radius * shell.h).sqrt();
        let theta =
            (0.5 * std::f64::consts::PI * half_waves as f64).max(beta * length) * widest / length;
        ((4.5 + 1.9 * theta).ceil() as usize).clamp(6, 16)
    }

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
