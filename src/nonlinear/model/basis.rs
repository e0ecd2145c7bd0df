//! The coupled modal basis of the nonlinear equations ([`BasisSpec`],
//! [`coupled_basis`]): the families a driven mode cos nθ couples to.
//!
//! Families: the axial modes of n (`cos nθ`), their companions (`sin nθ`: the
//! same x-functions and frequencies, u and v trig factors swapped), the
//! axisymmetric modes n = 0 and the `cos 2nθ` modes, which the quadratic terms
//! of piston theory couple to n (cos² nθ = ½ + ½ cos 2nθ). Modes of different
//! families are orthogonal through θ, modes of one family through M. The
//! axisymmetric family comes from the FE system or from a smooth Ritz space
//! ([`ritz_axisymmetric_modes`]).

use super::modes::{AxialRule, BasisMode, Trig, radial_modes};
use super::structure::{ModeFields, StructureModel, legendre_fields};
use crate::error::Result;
use crate::shell::element::{FIELDS, U, W, WX};
use crate::shell::{Prestress, StructuralSystem, invalid};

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
    /// waves, [`crate::nonlinear::waves::symmetry::O2Action`]) needs it. Off by default: a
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
    /// in-plane inertia neglected: [`ritz_axisymmetric_modes`])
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
                basis.extend(ritz_axisymmetric_modes(
                    &other,
                    prestress,
                    rule,
                    // A degree-d space holds d + 1 modes: larger counts raise it.
                    RITZ_DEGREE.max(count.saturating_sub(1)),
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

/// Polynomial degree of the axisymmetric Ritz space ([`ritz_axisymmetric_modes`]);
/// a basis of more than `RITZ_DEGREE + 1` axisymmetric modes takes the degree
/// `count − 1` instead.
pub const RITZ_DEGREE: usize = 24;

/// Axisymmetric (n = 0) radial modes from a smooth Ritz space with the
/// in-plane inertia neglected (as in Donnell's stress-function models):
///
/// ```text
/// u₀ = Σ a_j U_j(x),  w₀ = Σ b_j W_j(x)    (Legendre fields, end conditions of sys)
/// K = ∫∫ Fᵀ (BᵀPB + kI) F dA (the kernel's Sanders forms),  M = ρh ∫∫ w₀² dA
/// K_eff = K_ww − K_wu K_uu⁺ K_uw,   K_eff b = ω² M_ww b,   a = −K_uu⁺ K_uw b
/// ```
///
/// The `count` lowest, normalised to max |w| = 1 (`W > 0` at the max).
pub fn ritz_axisymmetric_modes(
    sys: &StructuralSystem,
    prestress: Prestress,
    rule: &AxialRule,
    degree: usize,
    count: usize,
) -> Result<Vec<BasisMode>> {
    use faer::Mat;
    let shell = &sys.shell;
    let r = shell.radius;
    let us: Vec<ModeFields> = legendre_fields(sys, rule, degree, &[U])
        .into_iter()
        .map(|raw| ModeFields::from_raw(0, Trig::Cos, raw, r, StructureModel::Donnell))
        .collect();
    let ws: Vec<ModeFields> = legendre_fields(sys, rule, degree, &[W])
        .into_iter()
        .map(|raw| ModeFields::from_raw(0, Trig::Cos, raw, r, StructureModel::Donnell))
        .collect();
    let mut form = crate::shell::element::stiffness_form(shell, 0);
    let ki = crate::shell::element::initial_stress_form(0, r, prestress);
    for (row, add) in form.iter_mut().zip(ki) {
        for (a, b) in row.iter_mut().zip(add) {
            *a += b;
        }
    }
    let mut mform = [[0.0; FIELDS]; FIELDS];
    mform[W][W] = shell.rho * shell.h;
    let (nu_, nw) = (us.len(), ws.len());
    let kuu = Mat::<f64>::from_fn(nu_, nu_, |a, b| {
        us[a].stiffness_with(&us[b], &form, rule, r)
    });
    let kuw = Mat::<f64>::from_fn(nu_, nw, |a, b| us[a].stiffness_with(&ws[b], &form, rule, r));
    let kww = Mat::<f64>::from_fn(nw, nw, |a, b| ws[a].stiffness_with(&ws[b], &form, rule, r));
    let mww = Mat::<f64>::from_fn(nw, nw, |a, b| ws[a].stiffness_with(&ws[b], &mform, rule, r));
    // K_uu⁺ by its eigen decomposition (the axial translation of free u ends is singular).
    let kuu_eigen = crate::linalg::ScaledSymmetricEigen::new(kuu.as_ref())?;
    // slave = −K_uu⁺ K_uw (nu × nw)
    let mut slave = Mat::<f64>::zeros(nu_, nw);
    for b in 0..nw {
        let column: Vec<f64> = (0..nu_).map(|a| kuw[(a, b)]).collect();
        let mut s = vec![0.0; nu_];
        kuu_eigen.subtract_pseudo_solve(&column, &mut s);
        for (a, v) in s.into_iter().enumerate() {
            slave[(a, b)] = v;
        }
    }
    let keff = Mat::<f64>::from_fn(nw, nw, |a, b| {
        kww[(a, b)] + (0..nu_).map(|c| kuw[(c, a)] * slave[(c, b)]).sum::<f64>()
    });
    let keff = Mat::<f64>::from_fn(nw, nw, |a, b| 0.5 * (keff[(a, b)] + keff[(b, a)]));
    let eig = crate::linalg::symmetric_generalized_eigen(keff.as_ref(), mww.as_ref())?;
    let mut out = Vec::with_capacity(count);
    for c in 0..count.min(nw) {
        let bw: Vec<f64> = (0..nw).map(|a| eig.vectors[(a, c)]).collect();
        let au: Vec<f64> = (0..nu_)
            .map(|a| (0..nw).map(|b| slave[(a, b)] * bw[b]).sum())
            .collect();
        let mut parts: Vec<(&ModeFields, f64)> = ws.iter().zip(&bw).map(|(f, c)| (f, *c)).collect();
        parts.extend(us.iter().zip(&au).map(|(f, c)| (f, *c)));
        let fields = ModeFields::combination(&parts, r, StructureModel::Donnell);
        let (mut peak, mut sign) = (0.0f64, 1.0);
        for f in &fields.raw {
            if f[W].abs() > peak {
                peak = f[W].abs();
                sign = f[W].signum();
            }
        }
        let scale = sign / peak;
        let raw: Vec<[f64; FIELDS]> = fields.raw.iter().map(|f| f.map(|v| v * scale)).collect();
        out.push(BasisMode {
            n: 0,
            trig: Trig::Cos,
            axial: c,
            omega2: eig.values[c],
            mass: scale * scale,
            dofs: Vec::new(),
            w: raw.iter().map(|f| f[W]).collect(),
            wx: raw.iter().map(|f| f[WX]).collect(),
            ritz_fields: Some(raw),
        });
    }
    if out.len() < count {
        return Err(invalid(
            "nonlinear.axisymmetric_modes",
            count,
            "more than the axisymmetric Ritz space holds",
        ));
    }
    Ok(out)
}
