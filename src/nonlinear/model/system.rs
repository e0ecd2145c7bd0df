//! The modal system of the nonlinear shell ([`NonlinearModalSystem`]): the
//! basis, its piston forces and strain energy, assembled into first-order
//! equations for the state `y = (q, q̇)` (seed §II–III, Eq. 16–24).
//!
//! ```text
//! δ = Φ q,  max |w(φ_j)| = 1                                   (seed Eq. 22)
//! m_j q̈_j + m_j ω_j² q_j + ∂U_NL/∂q_j = Q_j(q, q̇),   Q_j = ∫∫ pa W_j Θ_j dA  (seed Eq. 19–20)
//! pa = −γ p∞ [ s + (γ+1)/4 s² + (γ+1)/12 s³ ],  s = M w,x + w,t/a∞  (seed Eq. 16)
//! ```
//!
//! The right-hand side, its exact Jacobian and the linearisation the periodic
//! orbits need ([`PeriodicSystem`]), the quasi-static state of the non-lead
//! modes, the RK4 step and the linear onset of the same model.

use super::basis::{BasisSpec, coupled_basis};
use super::modes::{AxialRule, BasisMode, Trig};
use super::piston::PistonForces;
use super::structure::{self, StructureModel, StructureOptions, StructureTensors};
use super::uncoupled::UncoupledCoefficients;
use crate::aero::Flow;
use crate::error::{Error, Result};
use crate::nonlinear::orbits::continuation::{
    ContinuationOptions, continue_branch, hopf_point, periodic_orbit,
};
use crate::nonlinear::orbits::periodic::{PeriodicOrbit, PeriodicSystem};
use crate::shell::{Prestress, StructuralSystem, invalid};
use crate::solve::flutter::{AeroelasticSystem, FlutterOptions};
use faer::Mat;
use serde::Serialize;
use std::f64::consts::PI;

/// Which modal model (`[nonlinear] model` of a study).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NonlinearModel {
    /// One mode, seed Eq. (23)–(24).
    Uncoupled,
    /// Every mode of [`BasisSpec`] with all cross terms.
    Coupled,
}

impl NonlinearModel {
    pub fn as_str(self) -> &'static str {
        match self {
            NonlinearModel::Uncoupled => "uncoupled",
            NonlinearModel::Coupled => "coupled",
        }
    }
}

impl std::str::FromStr for NonlinearModel {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "uncoupled" => Ok(NonlinearModel::Uncoupled),
            "coupled" => Ok(NonlinearModel::Coupled),
            _ => Err(invalid(
                "nonlinear.model",
                format!("{s:?}"),
                "expected \"uncoupled\" or \"coupled\"",
            )),
        }
    }
}

/// Options of a nonlinear job.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonlinearOptions {
    /// Coupled basis (ignored by the uncoupled model).
    pub basis: BasisSpec,
    /// Axial index of the lead mode among the radial modes of cos nθ (0 = lowest):
    /// the uncoupled model's mode, the coupled model's excited and measured one.
    pub lead_mode: usize,
    /// RK4 steps per period of the highest in-vacuo frequency of the basis
    /// (≥ 100; `None`: [`default_steps_per_period`] of the structure and start).
    pub steps_per_period: Option<usize>,
    /// Periods of the lead coordinate over which ω is measured (2·periods + 1 crossings).
    pub periods: usize,
    /// Gauss–Legendre points per element for the axial integrals (`None`:
    /// sized to the basis and the mesh, [`AxialRule::points_for`]).
    pub gauss_points: Option<usize>,
    /// Linear onset search, used when a job has no p∞ of its own.
    pub flutter: FlutterOptions,
    /// Geometric nonlinearity of the shell (coupled model only; the kernel's
    /// default is linear; a study with limit cycles defaults to donnell).
    pub structure: StructureOptions,
    /// Initial state of the non-lead coordinates of a frequency run
    /// (`None`: [`default_start`] of the structure).
    pub start: Option<Start>,
    /// Modal viscous damping ζ of every basis mode, `q̈_j += −2 ζ ω_j q̇_j`
    /// (default 0: none): the study's `[shell] damping_ratio`. It suppresses
    /// the spurious flutter of the crowded axisymmetric breathing modes under
    /// piston theory.
    pub damping_ratio: f64,
}

/// Default RK4 steps N per shortest in-vacuo period of the basis, the step
/// being `dt = 2π / (N ω_max)` with ω_max the basis' highest frequency.
///
/// ```text
/// RK4 on q̈ = −ω² q:  |R(iωdt)|² = 1 − (ωdt)⁶/72 + O((ωdt)⁸)
///   energy error per period of ω:  ΔE/E ≈ (2π)⁶ / (72 N⁵)   (O(dt⁵) per unit time;
///   the phase error is O(dt⁴))
/// ```
///
/// - `linear`: 100 (the seed's step; every result of the linear structure
///   stays bit for bit).
/// - `donnell`, `sanders-koiter`: set by an energy target (flow off,
///   no damping, 1e-8 relative over 100 lead periods, A/h ≤ 2). With the
///   geometric nonlinearity the fastest modes are the membrane-stiff
///   axisymmetric (ring-frequency) modes, 12× the lead's frequency (2757 Hz
///   against 226.5 Hz). Measured on the seed shell (1, 23) + companion + 3
///   axisymmetric modes (`tests/nonlinear_energy_step.rs`): the drift is
///   `c (100/N)⁵` (order 5.00) with c = 4.9e-9, 1.9e-8, 4.8e-8 at A/h = 0.5,
///   1, 2 from the quasi-static start and 2.1e-5, 5.4e-5, 9.5e-5 from the
///   lead-only one, where the ring-frequency modes oscillate freely with a
///   large share of the energy. So the default of each start:
///   - quasi-static (the default start of a nonlinear structure,
///     [`default_start`]): [`STRUCTURE_STEPS_PER_PERIOD`] = 150 (6.3e-9 at
///     A/h = 2);
///   - lead-only: [`LEAD_ONLY_STRUCTURE_STEPS_PER_PERIOD`] = 700 (5.7e-9).
///
///   The cost of a run is linear in N. Shooting ([`crate::nonlinear::orbits::continuation`]) closes
///   each period, so its drift does not accumulate: orbits at 100 and 700
///   steps agree to 4e-7.
pub fn default_steps_per_period(structure: StructureModel, start: Start) -> usize {
    match (structure, start) {
        (StructureModel::Linear, _) => 100,
        (_, Start::QuasiStatic) => STRUCTURE_STEPS_PER_PERIOD,
        (_, Start::LeadOnly) => LEAD_ONLY_STRUCTURE_STEPS_PER_PERIOD,
    }
}

/// Default RK4 steps per shortest period of a limit-cycle job (simulation or
/// continuation): 100 with the linear structure, [`STRUCTURE_STEPS_PER_PERIOD`]
/// with a nonlinear one. Shooting closes every period, so energy drift does
/// not accumulate (orbits at 100 and 700 steps agree to 4e-7), and a
/// simulation runs with the flow on, whose energy is not conserved; its
/// disturbance of 0.1 h excites the ring-frequency modes at (0.1)² of a
/// lead-only start at A/h = 1.
pub fn limit_cycle_steps_per_period(structure: StructureModel) -> usize {
    default_steps_per_period(structure, Start::QuasiStatic)
}

/// Default steps per shortest period with a nonlinear structure from the
/// quasi-static start (see [`default_steps_per_period`]).
pub const STRUCTURE_STEPS_PER_PERIOD: usize = 150;

/// Default steps per shortest period with a nonlinear structure from the
/// lead-only start (see [`default_steps_per_period`]).
pub const LEAD_ONLY_STRUCTURE_STEPS_PER_PERIOD: usize = 700;

/// Default start of a frequency run: lead-only with the linear structure
/// (the seed's measurement, bit for bit), quasi-static with a nonlinear one
/// (the backbone itself, without the free ring-frequency oscillation a
/// lead-only start excites; 1/4.7 of the RK4 steps for the same energy error,
/// see [`default_steps_per_period`]).
pub fn default_start(structure: StructureModel) -> Start {
    match structure {
        StructureModel::Linear => Start::LeadOnly,
        _ => Start::QuasiStatic,
    }
}

/// Initial state of a frequency run: `q_lead = A`, all velocities 0, and
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Start {
    /// the other coordinates 0 (seed Eq. 22, SPEC §2: the measurement of the
    /// linear structure);
    #[default]
    LeadOnly,
    /// the other coordinates at their static equilibrium with q_lead = A held
    /// (Newton on `q̈_s(q, 0) = 0`, s ≠ lead): no free oscillation of the fast
    /// membrane-stiff modes, so the crossings see the backbone itself.
    QuasiStatic,
}

impl Default for NonlinearOptions {
    fn default() -> Self {
        Self {
            basis: BasisSpec::default(),
            lead_mode: 0,
            steps_per_period: None,
            periods: 3,
            gauss_points: None,
            flutter: FlutterOptions::default(),
            structure: StructureOptions::default(),
            start: None,
            damping_ratio: 0.0,
        }
    }
}

impl NonlinearOptions {
    /// RK4 steps per shortest period of the basis: the one given, else
    /// [`default_steps_per_period`] of the structure and start.
    pub fn steps(&self) -> usize {
        self.steps_per_period
            .unwrap_or_else(|| default_steps_per_period(self.structure.model, self.start()))
    }

    /// Start of the frequency runs: the one given, else [`default_start`].
    pub fn start(&self) -> Start {
        self.start
            .unwrap_or_else(|| default_start(self.structure.model))
    }

    pub fn validate(&self) -> Result<()> {
        if self.steps() < 100 {
            return Err(invalid(
                "nonlinear.steps_per_period",
                self.steps(),
                "need at least 100",
            ));
        }
        if self.periods == 0 {
            return Err(invalid(
                "nonlinear.periods",
                self.periods,
                "need at least 1",
            ));
        }
        if let Some(g) = self.gauss_points.filter(|g| !(2..=64).contains(g)) {
            return Err(invalid("nonlinear.gauss_points", g, "must lie in 2..=64"));
        }
        if self.basis.axial_modes <= self.lead_mode {
            return Err(invalid(
                "nonlinear.lead_mode",
                self.lead_mode,
                "must be below the number of axial modes per family",
            ));
        }
        if let structure::InplaneBasis::Legendre { degree } = self.structure.inplane {
            if !(1..=structure::InplaneBasis::MAX_DEGREE).contains(&degree) {
                return Err(invalid(
                    "nonlinear.inplane_degree",
                    degree,
                    &format!("must lie in 1..={}", structure::InplaneBasis::MAX_DEGREE),
                ));
            }
        }
        if !(self.damping_ratio.is_finite() && (0.0..1.0).contains(&self.damping_ratio)) {
            return Err(invalid(
                "nonlinear.damping_ratio",
                self.damping_ratio,
                "must lie in [0, 1)",
            ));
        }
        self.flutter.validate()
    }
}

/// Everything of one (shell, n, prestress, flow, model, basis) that does not
/// depend on p∞ or the amplitude: modes, tensors, step. Build once per job
/// group, then call [`NonlinearModalSystem::frequency_point`] per amplitude.
#[derive(Debug, Clone)]
pub struct NonlinearModalSystem {
    pub model: NonlinearModel,
    pub basis: Vec<BasisMode>,
    pub rule: AxialRule,
    /// The piston operators in their cheaper form ([`PistonForces`]:
    /// quadrature on (x, φ) or the sparse [`super::tensors::PistonTensors`]).
    pub piston: PistonForces,
    /// `piston` restricted to the modes the lead mode reaches (the
    /// frequency runs start from the lead mode alone, so the rest stay zero).
    pub lead_piston: PistonForces,
    /// The shell's nonlinear strain energy (`None`: linear structure), and
    /// its restriction to the modes the lead mode reaches.
    pub structure: Option<StructureTensors>,
    pub lead_structure: Option<StructureTensors>,
    pub flow: Flow,
    pub radius: f64,
    pub h: f64,
    /// Index of the lead mode in `basis`.
    pub lead: usize,
    /// RK4 step (s): 1/steps_per_period of the shortest in-vacuo period.
    pub dt: f64,
    pub(crate) omega2: Vec<f64>,
    pub(crate) inv_mass: Vec<f64>,
    /// `2 ζ ω_j` (empty without damping).
    pub(crate) damping: Vec<f64>,
    pub(crate) periods: usize,
    pub(crate) start: Start,
}

impl NonlinearModalSystem {
    /// Modes of the basis, their tensors and the step.
    pub fn new(
        sys: &StructuralSystem,
        prestress: Prestress,
        flow: &Flow,
        model: NonlinearModel,
        opts: &NonlinearOptions,
    ) -> Result<Self> {
        opts.validate()?;
        flow.validate()?;
        if opts.structure.model != StructureModel::Linear && model != NonlinearModel::Coupled {
            return Err(invalid(
                "nonlinear.structure",
                opts.structure.model.as_str(),
                "a nonlinear structure needs model = \"coupled\"",
            ));
        }
        let rule = AxialRule::new(
            sys,
            opts.gauss_points.unwrap_or_else(|| {
                let b = &opts.basis;
                AxialRule::points_for(
                    sys,
                    b.axial_modes.max(b.double_modes.unwrap_or(0)),
                    b.axisymmetric_modes.unwrap_or(b.axial_modes),
                )
            }),
        );
        let (basis, lead) = match model {
            NonlinearModel::Uncoupled => {
                let mut m = super::modes::radial_modes(
                    sys,
                    prestress,
                    &rule,
                    opts.lead_mode + 1,
                    Trig::Cos,
                )?;
                (
                    vec![m.pop().expect("radial_modes returns the count asked")],
                    0,
                )
            }
            NonlinearModel::Coupled => {
                let mut spec = opts.basis;
                // The geometric nonlinearity feeds the low axial orders of n = 0.
                spec.axisymmetric_ritz |= opts.structure.model != StructureModel::Linear;
                (coupled_basis(sys, prestress, &rule, &spec)?, opts.lead_mode)
            }
        };
        let structure = match opts.structure.model {
            StructureModel::Linear => None,
            _ => Some(structure::structure_tensors(
                sys,
                prestress,
                &rule,
                &basis,
                &opts.structure,
            )?),
        };
        let system = Self::from_basis(
            model,
            basis,
            lead,
            rule,
            flow,
            sys.shell.radius,
            sys.shell.h,
            opts,
        );
        Ok(match structure {
            Some(s) => system.with_structure(s),
            None => system,
        })
    }

    /// Adds the structure's nonlinear potential (built for this basis, in its
    /// order) and restricts the lead-mode operators to what the lead now reaches.
    pub fn with_structure(mut self, structure: StructureTensors) -> Self {
        let n = self.basis.len();
        let mut active = vec![false; n];
        active[self.lead] = true;
        loop {
            active = self.piston.reachable_from(active);
            let more: Vec<usize> = (0..n)
                .filter(|&i| !active[i] && structure.activates(i, &active))
                .collect();
            if more.is_empty() {
                break;
            }
            more.iter().for_each(|&i| active[i] = true);
        }
        self.lead_piston = self.piston.restricted(&active);
        self.lead_structure = Some(structure.restricted(&active));
        self.structure = Some(structure);
        self
    }

    /// `2 ζ ω_i` of mode i, if damped.
    pub(crate) fn damping_coefficient(&self, i: usize) -> Option<f64> {
        self.damping.get(i).copied()
    }

    /// Total energy `Σ ½ m_j (q̇_j² + ω_j² q_j²) + U_NL(q)` of a state
    /// `y = (q, q̇)` (conserved with the flow off and no damping).
    pub fn energy(&self, y: &[f64]) -> f64 {
        let n = self.basis.len();
        let quadratic: f64 = (0..n)
            .map(|i| {
                0.5 * self.basis[i].mass * (y[n + i] * y[n + i] + self.omega2[i] * y[i] * y[i])
            })
            .sum();
        quadratic + self.structure.as_ref().map_or(0.0, |s| s.energy(&y[..n]))
    }

    /// From an explicit basis (tests, custom bases).
    #[allow(clippy::too_many_arguments)]
    pub fn from_basis(
        model: NonlinearModel,
        basis: Vec<BasisMode>,
        lead: usize,
        rule: AxialRule,
        flow: &Flow,
        radius: f64,
        h: f64,
        opts: &NonlinearOptions,
    ) -> Self {
        let piston = PistonForces::new(&basis, &rule, flow, radius);
        let lead_piston = piston.restricted(&piston.reachable(lead));
        let omega_max = basis
            .iter()
            .map(|m| m.omega2.max(0.0).sqrt())
            .fold(0.0, f64::max);
        let dt = 2.0 * PI / (omega_max * opts.steps() as f64);
        Self {
            model,
            omega2: basis.iter().map(|m| m.omega2).collect(),
            inv_mass: basis.iter().map(|m| 1.0 / m.mass).collect(),
            damping: if opts.damping_ratio > 0.0 {
                basis
                    .iter()
                    .map(|m| 2.0 * opts.damping_ratio * m.omega2.max(0.0).sqrt())
                    .collect()
            } else {
                Vec::new()
            },
            basis,
            rule,
            piston,
            lead_piston,
            structure: None,
            lead_structure: None,
            flow: *flow,
            radius,
            h,
            lead,
            dt,
            periods: opts.periods,
            start: opts.start(),
        }
    }

    pub fn basis_size(&self) -> usize {
        self.basis.len()
    }

    /// The nine coefficients of the lead mode at p∞ (seed Eq. 24).
    pub fn uncoupled_coefficients(&self, p_inf: f64) -> UncoupledCoefficients {
        UncoupledCoefficients::new(
            &self.basis[self.lead],
            &self.rule.weight,
            &self.flow,
            self.radius,
            self.h,
            p_inf,
        )
    }

    /// `ẏ` of the coupled modal equations, `y = (q, q̇)`:
    /// `q̈_i = −ω_i² q_i + Q_i(q, q̇) / m_i`.
    #[inline]
    pub fn coupled_rhs(&self, p_inf: f64, nonlinear: bool, y: &[f64], dy: &mut [f64]) {
        Self::rhs_with(
            &self.piston,
            self.structure.as_ref(),
            &self.omega2,
            &self.inv_mass,
            &self.damping,
            p_inf,
            nonlinear,
            y,
            dy,
        );
    }

    /// [`Self::coupled_rhs`] with the lead-mode operators (frequency points).
    #[inline]
    pub(crate) fn lead_rhs(&self, p_inf: f64, nonlinear: bool, y: &[f64], dy: &mut [f64]) {
        Self::rhs_with(
            &self.lead_piston,
            self.lead_structure.as_ref(),
            &self.omega2,
            &self.inv_mass,
            &self.damping,
            p_inf,
            nonlinear,
            y,
            dy,
        );
    }

    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn rhs_with(
        piston: &PistonForces,
        structure: Option<&StructureTensors>,
        omega2: &[f64],
        inv_mass: &[f64],
        damping: &[f64],
        p_inf: f64,
        nonlinear: bool,
        y: &[f64],
        dy: &mut [f64],
    ) {
        let n = omega2.len();
        dy[..n].copy_from_slice(&y[n..2 * n]);
        let (_, acc) = dy.split_at_mut(n);
        if p_inf != 0.0 {
            piston.contract(y, nonlinear, acc);
        }
        Self::accelerations_from_piston(
            structure, omega2, inv_mass, damping, p_inf, nonlinear, y, acc,
        );
    }

    /// q̈ of [`Self::rhs_with`] from `acc` holding the piston contraction
    /// `c(y)` (`Q_piston = −p∞ c`; not read when p∞ = 0), in place.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn accelerations_from_piston(
        structure: Option<&StructureTensors>,
        omega2: &[f64],
        inv_mass: &[f64],
        damping: &[f64],
        p_inf: f64,
        nonlinear: bool,
        y: &[f64],
        acc: &mut [f64],
    ) {
        let n = omega2.len();
        if p_inf == 0.0 {
            // Free vibration: no aerodynamic force (skips the piston tensors).
            for i in 0..n {
                acc[i] = -omega2[i] * y[i];
            }
        } else {
            for i in 0..n {
                acc[i] = -omega2[i] * y[i] - p_inf * inv_mass[i] * acc[i];
            }
        }
        if nonlinear {
            if let Some(s) = structure {
                s.subtract_scaled(&y[..n], inv_mass, acc);
            }
        }
        for (i, c) in damping.iter().enumerate() {
            acc[i] -= c * y[n + i];
        }
    }

    /// Exact Jacobian `∂ẏ/∂y` of [`NonlinearModalSystem::coupled_rhs`]
    /// (nonlinear terms on): `[[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]`.
    pub fn rhs_jacobian(&self, p_inf: f64, y: &[f64]) -> faer::Mat<f64> {
        let n = self.basis.len();
        let rows: Vec<usize> = (0..n).collect();
        let acc = self.acceleration_jacobian(&self.piston, p_inf, y, &rows);
        faer::Mat::from_fn(2 * n, 2 * n, |r, c| {
            if r < n {
                (c == n + r) as u8 as f64
            } else {
                acc[(r - n, c)]
            }
        })
    }

    /// `∂q̈_i/∂y` (row i of N × 2N) of the modes `rows` (the other rows 0),
    /// with the piston operators `piston` (the system's own, or a reduction
    /// exact on the states at hand).
    pub(crate) fn acceleration_jacobian(
        &self,
        piston: &PistonForces,
        p_inf: f64,
        y: &[f64],
        rows: &[usize],
    ) -> faer::Mat<f64> {
        self.acceleration_jacobian_with(piston, self.structure.as_ref(), p_inf, y, rows)
    }

    /// [`Self::acceleration_jacobian`] with the structural tensors
    /// `structure` (the system's own, or a reduction exact on the states at
    /// hand).
    pub(crate) fn acceleration_jacobian_with(
        &self,
        piston: &PistonForces,
        structure: Option<&StructureTensors>,
        p_inf: f64,
        y: &[f64],
        rows: &[usize],
    ) -> faer::Mat<f64> {
        let n = self.basis.len();
        let mut j = if p_inf != 0.0 {
            let mut j = piston.jacobian(y, rows);
            for &i in rows {
                let s = -p_inf * self.inv_mass[i];
                for c in 0..2 * n {
                    j[(i, c)] *= s;
                }
            }
            j
        } else {
            faer::Mat::zeros(n, 2 * n)
        };
        for &i in rows {
            j[(i, i)] -= self.omega2[i];
            if let Some(c) = self.damping_coefficient(i) {
                j[(i, n + i)] -= c;
            }
        }
        if let Some(st) = structure {
            st.add_jacobian(&y[..n], rows, &self.inv_mass, &mut j);
        }
        j
    }

    /// `q̈_s(q, 0) = 0` (Newton, Jacobian by central differences, the lead-mode
    /// operators); see [`Start::QuasiStatic`].
    pub fn quasi_static_state(
        &self,
        p_inf: f64,
        a_over_h: f64,
        nonlinear: bool,
    ) -> Result<Vec<f64>> {
        use faer::linalg::solvers::Solve;
        let n = self.basis.len();
        let mut y = vec![0.0; 2 * n];
        let a = a_over_h * self.h;
        y[self.lead] = a;
        let others: Vec<usize> = (0..n).filter(|&i| i != self.lead).collect();
        let acc = |y: &[f64]| {
            let mut dy = vec![0.0; 2 * n];
            self.lead_rhs(p_inf, nonlinear, y, &mut dy);
            dy[n..].to_vec()
        };
        let scale = self.omega2[self.lead] * a.abs();
        let mut res = f64::INFINITY;
        for _ in 0..30 {
            let f = acc(&y);
            res = others
                .iter()
                .map(|&i| (f[i] / self.omega2[i].max(self.omega2[self.lead])).abs())
                .fold(0.0, f64::max)
                * self.omega2[self.lead]
                / scale;
            if res < 1e-13 || others.is_empty() {
                return Ok(y);
            }
            let m = others.len();
            let eps = 1e-7 * a.abs().max(f64::MIN_POSITIVE);
            let mut jac = faer::Mat::<f64>::zeros(m, m);
            for (c, &j) in others.iter().enumerate() {
                let (mut yp, mut ym) = (y.clone(), y.clone());
                yp[j] += eps;
                ym[j] -= eps;
                let (fp, fm) = (acc(&yp), acc(&ym));
                for (r, &i) in others.iter().enumerate() {
                    jac[(r, c)] = (fp[i] - fm[i]) / (2.0 * eps);
                }
            }
            let rhs = faer::Mat::<f64>::from_fn(m, 1, |r, _| -f[others[r]]);
            let dx = jac.partial_piv_lu().solve(&rhs);
            for (r, &i) in others.iter().enumerate() {
                y[i] += dx[(r, 0)];
            }
        }
        Err(Error::Other(format!(
            "nonlinear: quasi-static start did not converge at A/h = {a_over_h} (residual {res:e})"
        )))
    }
}

/// Linear flutter onset p∞ (SPEC §2) of the shell at (n, prestress, flow).
pub fn linear_onset(
    sys: &StructuralSystem,
    prestress: Prestress,
    flow: &Flow,
    opts: &FlutterOptions,
) -> Result<f64> {
    linear_onset_damped(sys, prestress, flow, opts, 0.0)
}

/// [`linear_onset`] with modal viscous damping ζ on every mode of the basis
/// (the damping the nonlinear dynamics carry, so that onset and dynamics agree).
pub fn linear_onset_damped(
    sys: &StructuralSystem,
    prestress: Prestress,
    flow: &Flow,
    opts: &FlutterOptions,
    damping_ratio: f64,
) -> Result<f64> {
    let aero =
        AeroelasticSystem::new(sys, prestress, flow, opts.modes)?.with_damping(|_| damping_ratio);
    aero.critical_p_inf(opts)?
        .p_inf_crit
        .ok_or(Error::FlutterNotBracketed {
            p_inf_max: opts.p_inf_max,
        })
}

impl PeriodicSystem for NonlinearModalSystem {
    fn coordinates(&self) -> usize {
        self.basis.len()
    }
    fn lead(&self) -> usize {
        self.lead
    }
    fn length_scale(&self) -> f64 {
        self.h
    }
    fn time_step(&self) -> f64 {
        self.dt
    }
    #[inline]
    fn vector_field(&self, p: f64, y: &[f64], dy: &mut [f64]) {
        self.coupled_rhs(p, true, y, dy)
    }
    fn vector_field_jacobian(&self, p: f64, y: &[f64]) -> Mat<f64> {
        NonlinearModalSystem::rhs_jacobian(self, p, y)
    }
    /// The piston force is p∞ times a function of y (seed Eq. 16), the
    /// rest does not depend on p∞: `∂q̈/∂p = −c(y) / m`, exact.
    fn parameter_derivative(&self, _p: f64, y: &[f64], _f: &[f64], dfdp: &mut [f64]) {
        let n = self.basis.len();
        dfdp[..n].iter_mut().for_each(|v| *v = 0.0);
        let acc = &mut dfdp[n..];
        self.piston.contract(y, true, acc);
        for (a, m) in acc.iter_mut().zip(&self.inv_mass) {
            *a *= -m;
        }
    }
}

impl NonlinearModalSystem {
    /// The Hopf point of the modal system ([`hopf_point`]).
    pub fn hopf_point(&self, p_max: f64, rel: f64) -> Result<(f64, f64)> {
        hopf_point(self, p_max, rel)
    }

    /// Newton on the period map at fixed p∞ ([`periodic_orbit`]).
    pub fn periodic_orbit(
        &self,
        p_inf: f64,
        y0: &[f64],
        period: f64,
        steps: usize,
        opts: &ContinuationOptions,
    ) -> Result<PeriodicOrbit> {
        periodic_orbit(self, p_inf, y0, period, steps, opts)
    }

    /// The branch born at the Hopf point `(p_c, ω)` ([`continue_branch`]).
    pub fn continue_branch(
        &self,
        p_c: f64,
        omega: f64,
        opts: &ContinuationOptions,
    ) -> Result<Vec<PeriodicOrbit>> {
        continue_branch(self, p_c, omega, opts)
    }
}
