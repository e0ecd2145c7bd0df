//! Reference cases shared by tests, benches and examples: geometries, the
//! exact simply supported frequencies they are checked against, and sources.

use crate::reference::ss_closed_form::{
    RefShell, ss_frequencies_hz, ss_lowest_frequencies_hz, ss_stiffness_3x3,
};
use crate::shell::{Prestress, Shell};

/// Olson & Fung's copper shell (seed; SPEC §2 imperial values): h/R = 5e-4.
pub fn seed_shell() -> Shell {
    Shell::OLSON_FUNG
}

/// The seed's shell made 20 times thicker: h/R = 0.01.
pub fn thick_shell() -> Shell {
    Shell {
        h: 0.08,
        ..Shell::OLSON_FUNG
    }
}

fn as_reference(shell: &Shell) -> RefShell {
    RefShell {
        e: shell.e,
        nu: shell.nu,
        h: shell.h,
        length: shell.length,
        radius: shell.radius,
        rho: shell.rho,
    }
}

/// The `count` lowest exact frequencies (Hz) of a shear-diaphragm shell for
/// wave number n ≥ 1: the trigonometric solutions m ≥ 1 of
/// [`crate::reference::ss_closed_form`], plus the m = 0 solution
/// `u = A cos nθ` (uniform in x, v = w = 0), which the same end conditions
/// admit (u is free at a shear diaphragm) and whose frequency is
/// `√(K₃₃[u,u](m = 0)/ρh) / 2π`.
pub fn closed_form_lowest_hz(shell: &Shell, n: usize, p: Prestress, count: usize) -> Vec<f64> {
    let r = as_reference(shell);
    let mut all = ss_lowest_frequencies_hz(&r, n as u32, p.pm, p.px, count);
    let k0 = ss_stiffness_3x3(&r, n as u32, 0, p.pm, p.px)[0][0];
    all.push((k0 / (shell.rho * shell.h)).max(0.0).sqrt() / (2.0 * std::f64::consts::PI));
    all.sort_by(f64::total_cmp);
    all.truncate(count);
    all
}

/// Exact frequencies (Hz) of axial mode m ≥ 1 (three branches, ascending).
pub fn closed_form_mode_hz(shell: &Shell, n: usize, m: usize, p: Prestress) -> [f64; 3] {
    ss_frequencies_hz(&as_reference(shell), n as u32, m as u32, p.pm, p.px)
}

/// The seed's flow: Mach 3, a∞ = 8400 in/s, classical piston theory, γ = 1.4.
pub fn seed_flow() -> crate::aero::Flow {
    crate::aero::Flow::classical(3.0, 8400.0)
}

/// Flutter search of the seed's shell (pm given, px = 0) with `elements`
/// uniform elements and `modes` in-vacuo modes: the aeroelastic system and the
/// search's result (tests, benches and validation tables share it).
pub fn seed_flutter(
    ends: crate::shell::Ends,
    elements: usize,
    modes: usize,
    n: usize,
    pm: f64,
    flow: crate::aero::Flow,
) -> crate::Result<(
    crate::solve::flutter::AeroelasticSystem,
    crate::solve::flutter::FlutterResult,
)> {
    let shell = seed_shell();
    let mesh = crate::shell::Mesh::uniform(shell.length, elements)?;
    let sys = crate::shell::StructuralSystem::new(&shell, ends, &mesh, n)?;
    let aero =
        crate::solve::flutter::AeroelasticSystem::new(&sys, Prestress::new(pm, 0.0), &flow, modes)?;
    let opts = crate::solve::flutter::FlutterOptions {
        modes,
        ..Default::default()
    };
    let result = aero.critical_p_inf(&opts)?;
    Ok((aero, result))
}

/// The `[shell]` section of a study file for the seed's shell (SPEC §2
/// values), with the given end conditions and element count: the one text of
/// it that test and bench fixtures build their studies from.
pub fn seed_shell_section(ends: [&str; 2], elements: usize) -> String {
    let s = seed_shell();
    format!(
        "[shell]\nE = {:.1e}\nnu = {}\nh = {}\nL = {}\nR = {:.1}\nrho = {}\nends = [{:?}, {:?}]\nelements = {elements}\n",
        s.e, s.nu, s.h, s.length, s.radius, s.rho, ends[0], ends[1]
    )
}

/// A fixed-seed generator (64-bit LCG, Knuth's MMIX constants) for the
/// property tests: reproducible random geometries, loads and wave numbers.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The limit-cycle case of the nonlinear-structure tests: the seed
/// shell, simply supported, 40 elements, n = 23, Mach 3, internal pressure
/// `pm`, the Donnell structure on 2 axial modes of cos nθ and cos 2nθ and 3
/// axisymmetric modes; with the linear flutter onset of the basis' 2-mode
/// cos nθ family (its Hopf point). RK4 at 100 steps per shortest period (the
/// step of the shipped continuation study; the default of a nonlinear
/// structure, 150, is set by the energy of long free runs).
pub fn seed_donnell_lco(pm: f64) -> crate::Result<(crate::nonlinear::NonlinearModalSystem, f64)> {
    seed_donnell_lco_with_step(pm, Some(100))
}

/// [`seed_donnell_lco`] with another RK4 step (`None`: the structure's default).
pub fn seed_donnell_lco_with_step(
    pm: f64,
    steps_per_period: Option<usize>,
) -> crate::Result<(crate::nonlinear::NonlinearModalSystem, f64)> {
    use crate::nonlinear::{
        BasisSpec, NonlinearModalSystem, NonlinearModel, NonlinearOptions, StructureOptions,
    };
    use crate::shell::{EndCondition, Ends, Mesh, StructuralSystem};
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, 40)?;
    let sys = StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, 23)?;
    let flow = seed_flow();
    let p = Prestress::new(pm, 0.0);
    let opts = NonlinearOptions {
        basis: BasisSpec {
            axial_modes: 2,
            companion: false,
            axisymmetric_modes: Some(3),
            ..Default::default()
        },
        structure: StructureOptions::donnell(),
        steps_per_period,
        ..Default::default()
    };
    let m = NonlinearModalSystem::new(&sys, p, &flow, NonlinearModel::Coupled, &opts)?;
    let onset = crate::nonlinear::linear_onset(
        &sys,
        p,
        &flow,
        &crate::solve::flutter::FlutterOptions {
            modes: 2,
            ..Default::default()
        },
    )?;
    Ok((m, onset))
}

/// The continuation basis of the nonlinear benches and robustness tests: the
/// seed shell, simply supported, `elements` uniform elements, wave number
/// `n`, internal pressure `pm`, Mach 3 ([`seed_flow`]), the Donnell structure
/// on `axial` radial modes of cos nθ and of cos 2nθ (no companion) and `axi`
/// axisymmetric modes (of the Ritz space that a nonlinear structure takes,
/// `BasisSpec::axisymmetric_ritz`), modal damping ζ = `zeta`, RK4 at
/// `steps_per_period` (`None`: the default step).
pub fn seed_donnell_basis(
    n: usize,
    pm: f64,
    elements: usize,
    axial: usize,
    axi: usize,
    zeta: f64,
    steps_per_period: Option<usize>,
) -> crate::Result<crate::nonlinear::NonlinearModalSystem> {
    let basis = crate::nonlinear::BasisSpec {
        axial_modes: axial,
        companion: false,
        axisymmetric_modes: Some(axi),
        ..Default::default()
    };
    seed_donnell_system(n, pm, elements, basis, zeta, steps_per_period)
}

/// The basis of `studies/olson-fung-lco-continuation.toml` at (n, pm): 160
/// elements, 12 radial modes of cos nθ, 2 of cos 2nθ, `axi` axisymmetric
/// (Ritz) modes, no damping, 100 RK4 steps per shortest period.
pub fn seed_continuation_basis(
    n: usize,
    pm: f64,
    axi: usize,
) -> crate::Result<crate::nonlinear::NonlinearModalSystem> {
    let basis = crate::nonlinear::BasisSpec {
        axial_modes: 12,
        companion: false,
        double_modes: Some(2),
        axisymmetric_modes: Some(axi),
        ..Default::default()
    };
    seed_donnell_system(n, pm, 160, basis, 0.0, Some(100))
}

/// [`seed_continuation_basis`] with the companions: 12 radial modes of each
/// of cos nθ and sin nθ, 2 of cos 2nθ and sin 2nθ, `axi` axisymmetric.
pub fn seed_continuation_basis_with_companions(
    n: usize,
    pm: f64,
    axi: usize,
) -> crate::Result<crate::nonlinear::NonlinearModalSystem> {
    let basis = crate::nonlinear::BasisSpec {
        axial_modes: 12,
        companion: true,
        double_companion: true,
        double_modes: Some(2),
        axisymmetric_modes: Some(axi),
        ..Default::default()
    };
    seed_donnell_system(n, pm, 160, basis, 0.0, Some(100))
}

/// The small companion basis of the wave tests and benches: the seed shell
/// on 40 elements, n = 23, pm = 0.5, 2 radial modes of each of cos nθ,
/// sin nθ, cos 2nθ and sin 2nθ, 3 axisymmetric, no damping, 100 RK4 steps
/// per shortest period.
pub fn seed_small_companion_basis() -> crate::Result<crate::nonlinear::NonlinearModalSystem> {
    let basis = crate::nonlinear::BasisSpec {
        axial_modes: 2,
        companion: true,
        double_companion: true,
        axisymmetric_modes: Some(3),
        ..Default::default()
    };
    seed_donnell_system(23, 0.5, 40, basis, 0.0, Some(100))
}

/// The seed shell's Donnell modal system on any basis: simply supported,
/// `elements` uniform elements, wave number `n`, internal pressure `pm`,
/// Mach 3, modal damping ζ = `zeta`, RK4 at `steps_per_period`.
pub fn seed_donnell_system(
    n: usize,
    pm: f64,
    elements: usize,
    basis: crate::nonlinear::BasisSpec,
    zeta: f64,
    steps_per_period: Option<usize>,
) -> crate::Result<crate::nonlinear::NonlinearModalSystem> {
    use crate::nonlinear::{
        NonlinearModalSystem, NonlinearModel, NonlinearOptions, StructureOptions,
    };
    use crate::shell::{EndCondition, Ends, Mesh, StructuralSystem};
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, elements)?;
    let sys = StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, n)?;
    let opts = NonlinearOptions {
        basis,
        structure: StructureOptions::donnell(),
        damping_ratio: zeta,
        steps_per_period,
        ..Default::default()
    };
    NonlinearModalSystem::new(
        &sys,
        Prestress::new(pm, 0.0),
        &seed_flow(),
        NonlinearModel::Coupled,
        &opts,
    )
}
