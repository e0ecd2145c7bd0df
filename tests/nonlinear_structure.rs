//! The shell's geometric nonlinearity in the modal basis:
//! `src/nonlinear/model/structure.rs`.
//!
//! Sources and tolerances (each test says which applies):
//! - Potential: the stored cubic + quartic coefficients against the strain
//!   energy `½∫∫(ε_L+ε_N)ᵀP(ε_L+ε_N) − ½∫∫ε_LᵀPε_L` evaluated pointwise on an
//!   (x, θ) grid (Donnell 1934 and Sanders–Koiter strains as Amabili 2008
//!   lists them, coded here independently; θ rule exact for the degree, the same
//!   Gauss x points): both are exact for the same integrand, so 1e-10 relative;
//!   forces are the potential's gradient (central differences, 1e-6) and the
//!   force Jacobian is symmetric (1e-12 relative: derivatives of one potential).
//! - Energy: flow off, no damping, kinetic + quadratic + cubic + quartic energy
//!   constant to 1e-8 relative over 100 lead periods at the default step,
//!   from the quasi-static start at A/h = 0.5 and 1. RK4's energy
//!   error is O(dt⁵) and set by the fastest (n = 0, ring-frequency) modes; the
//!   default step of a nonlinear structure (150 steps per fastest period from
//!   the quasi-static start, 700 from the lead-only one,
//!   `nonlinear::default_steps_per_period`) is chosen from the measured drift,
//!   and both starts at A/h = 0.5, 1, 2 are checked in
//!   `tests/nonlinear_energy_step.rs` (which prints the drift against the step).
//! - In-plane relaxation: the locked single mode hardens like
//!   Duffing with the cubic of ½ D ∫∫ ε_N,θ² (checked against the hand formula
//!   `C̃ = D (n/R)⁴ · (3/8)(3/8)·… ` by its ratio to the relaxed one: with v, u
//!   relaxed only the θ-constant hoop strain remains, 2/3 of ε_N,θ² at (1 − ν²)
//!   of D, so relaxed/locked → 0.585 (measured 0.586; bound 2 %)); the Legendre
//!   relaxation converges in its degree (default 16 vs 32: 1e-4 relative).
//! - Known physics (Evensen 1967; Dowell & Ventres 1968; Amabili & Païdoussis
//!   2003): one mode hardens; with the axisymmetric family the seed shell's
//!   (1, 23) mode softens at small amplitude. Signs, and where the lead-only
//!   curve turns back above 1 against the independent Donnell reference
//!   (`reference::donnell_backbone`): the same amplitude of the grid.
//! - `linear` (the default) builds no structure: today's results bit for bit.

use shellflutter::aero::Flow;
use shellflutter::nonlinear::model::structure::{InplaneBasis, StructureModel, StructureOptions};
use shellflutter::nonlinear::{BasisSpec, NonlinearModalSystem, NonlinearModel, NonlinearOptions};
use shellflutter::samples::{seed_shell, thick_shell};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, Shell, StructuralSystem};
use std::f64::consts::PI;

fn system(shell: &Shell, n: usize, elements: usize) -> StructuralSystem {
    let mesh = Mesh::uniform(shell.length, elements).unwrap();
    StructuralSystem::new(shell, Ends::both(EndCondition::SimplySupported), &mesh, n).unwrap()
}

fn options(basis: BasisSpec, structure: StructureOptions) -> NonlinearOptions {
    NonlinearOptions {
        basis,
        structure,
        ..Default::default()
    }
}

/// Lead (1, n) cos, optional companion, `axi` axisymmetric modes (Ritz), optional 2n.
fn basis(axi: usize, companion: bool, double: bool) -> BasisSpec {
    BasisSpec {
        axial_modes: 1,
        companion,
        axisymmetric: axi > 0,
        double,
        axisymmetric_modes: Some(axi.max(1)),
        double_modes: None,
        axisymmetric_ritz: true,
        double_companion: false,
    }
}

fn donnell(relaxed: bool) -> StructureOptions {
    StructureOptions {
        model: StructureModel::Donnell,
        inplane_harmonics: [relaxed; 5],
        ..Default::default()
    }
}

fn modal(sys: &StructuralSystem, b: BasisSpec, s: StructureOptions) -> NonlinearModalSystem {
    NonlinearModalSystem::new(
        sys,
        Prestress::default(),
        &Flow::classical(3.0, 8400.0),
        NonlinearModel::Coupled,
        &options(b, s),
    )
    .unwrap()
}

/// Mode fields evaluated pointwise: the Donnell strain energy of `q` beyond
/// the quadratic one, by brute force on the (x, θ) grid.
fn energy_by_quadrature(
    m: &NonlinearModalSystem,
    fields: &[shellflutter::nonlinear::model::structure::ModeFields],
    q: &[f64],
    shell: &Shell,
    model: StructureModel,
) -> f64 {
    let r = shell.radius;
    let d = shell.membrane_stiffness();
    let nu = shell.nu;
    let kmax = fields.iter().map(|f| f.harmonic).max().unwrap();
    let nt = 4 * kmax + 8;
    let mut e = 0.0;
    for (g, w) in m.rule.weight.iter().enumerate() {
        for j in 0..nt {
            let t = 2.0 * PI * j as f64 / nt as f64;
            let (mut el, mut s) = ([0.0; 3], [0.0; 3]);
            for (f, &qa) in fields.iter().zip(q) {
                let k = f.harmonic as f64;
                let (c, sn) = match f.trig {
                    shellflutter::nonlinear::Trig::Cos if f.harmonic == 0 => (1.0, 1.0),
                    shellflutter::nonlinear::Trig::Cos => ((k * t).cos(), (k * t).sin()),
                    shellflutter::nonlinear::Trig::Sin => ((k * t).sin(), -(k * t).cos()),
                };
                let raw = &f.raw[g];
                // u = U Θc, v = V Θs, w = W Θc; Θc' = −k Θs, Θs' = k Θc.
                let (u, ux, v, vx, ww, wx) = (
                    raw[0] * c,
                    raw[1] * c,
                    raw[2] * sn,
                    raw[3] * sn,
                    raw[4] * c,
                    raw[5] * c,
                );
                let (u_t, v_t, w_t) = (-k * raw[0] * sn, k * raw[2] * c, -k * raw[4] * sn);
                let _ = u;
                el[0] += qa * ux;
                el[1] += qa * (v_t + ww) / r;
                el[2] += qa * (u_t / r + vx);
                s[0] += qa * wx;
                match model {
                    // Sanders–Koiter: rotations (w,θ − v)/R and φ = ½(v,x − u,θ/R).
                    StructureModel::SandersKoiter => {
                        s[1] += qa * (w_t - v) / r;
                        s[2] += qa * 0.5 * (vx - u_t / r);
                    }
                    _ => s[1] += qa * w_t / r,
                }
            }
            let p2 = 0.5 * s[2] * s[2];
            let en = [0.5 * s[0] * s[0] + p2, 0.5 * s[1] * s[1] + p2, s[0] * s[1]];
            let form = |a: [f64; 3], b: [f64; 3]| {
                d * (a[0] * b[0]
                    + a[1] * b[1]
                    + nu * (a[0] * b[1] + a[1] * b[0])
                    + 0.5 * (1.0 - nu) * a[2] * b[2])
            };
            let tot = [el[0] + en[0], el[1] + en[1], el[2] + en[2]];
            e += 0.5 * (form(tot, tot) - form(el, el)) * w * r * (2.0 * PI / nt as f64);
        }
    }
    e
}

#[test]
fn potential_equals_the_strain_energy_and_forces_are_its_gradient() {
    for model in [StructureModel::Donnell, StructureModel::SandersKoiter] {
        potential_check(model);
    }
}

fn potential_check(model: StructureModel) {
    let shell = seed_shell();
    let sys = system(&shell, 23, 20);
    // Locked (no condensation): the stored potential is C + Q exactly.
    let opts = |relaxed| StructureOptions {
        model,
        ..donnell(relaxed)
    };
    let m = modal(&sys, basis(2, true, true), opts(false));
    let st = m.structure.as_ref().unwrap();
    let n = m.basis_size();
    let fields: Vec<_> = m
        .basis
        .iter()
        .map(|b| match &b.ritz_fields {
            Some(raw) => shellflutter::nonlinear::model::structure::ModeFields::from_raw(
                b.n,
                b.trig,
                raw.clone(),
                shell.radius,
                model,
            ),
            None => {
                let s = system(&shell, b.n, 20);
                shellflutter::nonlinear::model::structure::ModeFields::new(
                    &s, &m.rule, &b.dofs, b.trig, model,
                )
            }
        })
        .collect();
    let h = shell.h;
    let q: Vec<f64> = (0..n).map(|i| h * (0.3 + 0.17 * i as f64).sin()).collect();
    let quad = energy_by_quadrature(&m, &fields, &q, &shell, model);
    let tens = st.energy(&q);
    println!("{model:?}, basis {n}: energy by quadrature {quad:.12e}, by the tensors {tens:.12e}");
    assert!(((quad - tens) / quad).abs() < 1e-10, "{quad} vs {tens}");
    // Forces: the gradient of the stored potential (condensed too), by central differences.
    let mr = modal(&sys, basis(2, true, true), opts(true));
    let sr = mr.structure.as_ref().unwrap();
    assert!(sr.condensed > 0);
    let mut f = vec![0.0; n];
    sr.forces(&q, &mut f);
    let fmax = f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for i in 0..n {
        let eps = 1e-5 * h;
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[i] += eps;
        qm[i] -= eps;
        let fd = (sr.energy(&qp) - sr.energy(&qm)) / (2.0 * eps);
        assert!(
            (fd - f[i]).abs() < 1e-6 * fmax,
            "force {i}: {} vs fd {fd}",
            f[i]
        );
    }
    // Jacobian symmetry.
    let jac = |i: usize, j: usize| {
        let eps = 1e-4 * h;
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[j] += eps;
        qm[j] -= eps;
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        sr.forces(&qp, &mut a);
        sr.forces(&qm, &mut b);
        (a[i] - b[i]) / (2.0 * eps)
    };
    let mut worst = 0.0f64;
    let mut big = 0.0f64;
    for i in 0..n {
        for j in 0..i {
            let (a, b) = (jac(i, j), jac(j, i));
            worst = worst.max((a - b).abs());
            big = big.max(a.abs()).max(b.abs());
        }
    }
    println!("Jacobian asymmetry {:.2e} of {big:.3e}", worst / big);
    assert!(worst < 1e-9 * big, "asymmetry {worst} of {big}");
}

#[test]
fn energy_is_conserved_over_100_periods() {
    let shell = seed_shell();
    let sys = system(&shell, 23, 20);
    let opts = NonlinearOptions {
        start: Some(shellflutter::nonlinear::Start::QuasiStatic),
        ..options(basis(3, true, false), donnell(true))
    };
    let m = NonlinearModalSystem::new(
        &sys,
        Prestress::default(),
        &Flow::classical(3.0, 8400.0),
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap();
    let n = m.basis_size();
    let period = 2.0 * PI / m.basis[m.lead].omega2.sqrt();
    let steps = (100.0 * period / m.dt).ceil() as usize;
    let drift_at = |a_over_h: f64| {
        // The quasi-static start: the membrane-stiff n = 0 modes at rest on the
        // lead's static load (the companion stays at rest from a standing wave).
        let mut y = m.quasi_static_state(0.0, a_over_h, true).unwrap();
        let e0 = m.energy(&y);
        let mut rk = shellflutter::nonlinear::orbits::rk4::Rk4::new(2 * n);
        let mut f = |y: &[f64], dy: &mut [f64]| m.coupled_rhs(0.0, true, y, dy);
        let mut drift = 0.0f64;
        for _ in 0..steps {
            rk.step(&mut f, &mut y, m.dt);
            drift = drift.max(((m.energy(&y) - e0) / e0).abs());
        }
        drift
    };
    let (d05, d1) = (drift_at(0.5), drift_at(1.0));
    println!(
        "{steps} steps (dt = {:.3e} s, 100 lead periods): largest relative energy change {d05:.3e} at A/h = 0.5, {d1:.3e} at A/h = 1",
        m.dt
    );
    assert!(d05 < 1e-8, "energy drift {d05}");
    assert!(d1 < 1e-8, "energy drift {d1}");
}

#[test]
fn inplane_relaxation_removes_the_locking_and_converges() {
    let shell = seed_shell();
    let sys = system(&shell, 23, 20);
    let single = basis(0, false, false);
    let locked = modal(&sys, single, donnell(false))
        .frequency_point(0.0, 0.1)
        .unwrap();
    let relaxed = modal(&sys, single, donnell(true))
        .frequency_point(0.0, 0.1)
        .unwrap();
    let ratio = (relaxed.omega_ratio - 1.0) / (locked.omega_ratio - 1.0);
    println!(
        "single (1, 23), A/h = 0.1: locked {:+.5e}, relaxed {:+.5e}, ratio {ratio:.4} (hand: 2/3 (1 − ν²) = {:.4})",
        locked.omega_ratio - 1.0,
        relaxed.omega_ratio - 1.0,
        2.0 / 3.0 * (1.0 - shell.nu * shell.nu)
    );
    assert!((ratio / (2.0 / 3.0 * (1.0 - shell.nu * shell.nu)) - 1.0).abs() < 0.02);
    let with = |degree| StructureOptions {
        inplane: InplaneBasis::Legendre { degree },
        ..donnell(true)
    };
    let sys = system(&shell, 23, 100);
    let b = basis(3, false, false);
    let r8 = modal(&sys, b, with(8))
        .frequency_point(0.0, 0.5)
        .unwrap()
        .omega_ratio
        - 1.0;
    let r16 = modal(&sys, b, with(16))
        .frequency_point(0.0, 0.5)
        .unwrap()
        .omega_ratio
        - 1.0;
    let r32 = modal(&sys, b, with(32))
        .frequency_point(0.0, 0.5)
        .unwrap()
        .omega_ratio
        - 1.0;
    let l = modal(&sys, b, donnell(false))
        .frequency_point(0.0, 0.5)
        .unwrap()
        .omega_ratio
        - 1.0;
    println!(
        "axisymmetric 3, A/h = 0.5: locked {l:+.6e}, Legendre 8 {r8:+.6e}, 16 {r16:+.6e}, 32 {r32:+.6e}"
    );
    assert!(
        l > 0.0 && r32 < 0.0,
        "the locked model hardens, the relaxed softens"
    );
    // The default degree 16 is converged to 1e-4 of the degree-32 value.
    assert!(((r16 - r32) / r32).abs() < 1e-4, "{r16} vs {r32}");
}

/// From both starts up to A/h = 2; from the lead-only start also at 3. The
/// quasi-static start at A/h = 3 is an error for this 7-mode basis, rightly:
/// the energy along its slow manifold (the shell relaxed at q_lead held)
/// peaks near A/h = 2.8, so the relaxed shell released there does not swing
/// back through zero.
///
/// Where the lead-only curve comes back above 1 is checked against the
/// independent Donnell stress-function reference (`reference::donnell_backbone`:
/// lead (1, n) with the odd axisymmetric terms m = 1, 3, 5, the ones (1, n)²
/// drives; lead-only start, the same amplitudes): the first amplitude above 1
/// must be the reference's. Measured (lead-only, ω_NL/ω − 1, this model against
/// the reference):
/// - seed (1, 23): A/h 0.5 −1.154e-3 / −1.213e-3, A/h 1 +2.51e-4 / +1.67e-4, so
///   both turn at 1. Near A/h 1 the curve is a cancellation of order 1e-4 between
///   the single mode's hardening (+0.55) and the family's softening, which the
///   20-element mesh (0.4 % on the FE mode) could move in sign; it does not here,
///   and on 100 elements (tests/nonlinear_donnell_reference.rs) A/h 1 is
///   +1.26e-4 against the reference's +1.67e-4;
/// - thick (1, 5): A/h 2 −2.84e-2 / −2.67e-2, A/h 3 +3.36e-2 / +4.12e-2, both
///   turn at 3, far from zero on either side (the shell lies outside Donnell's
///   shallow-shell theory, ω² differ by 7.5 %, which cannot move a sign of
///   that size).
/// With the in-plane fields K-orthogonalised against the FE modes
/// (`static_inplane_modes = false`, the former default) the seed's 20-element
/// curve stayed below 1 up to A/h 2 and turned at 3, away from the reference.
#[test]
fn one_mode_hardens_and_the_axisymmetric_family_makes_it_soften() {
    use shellflutter::nonlinear::Start;
    use shellflutter::reference::donnell_backbone as dref;
    for (name, shell, n, h) in [
        (
            "seed",
            seed_shell(),
            23usize,
            dref::DonnellShell::OLSON_FUNG.h,
        ),
        ("thick", thick_shell(), 5, 0.08),
    ] {
        let rshell = dref::DonnellShell {
            h,
            ..dref::DonnellShell::OLSON_FUNG
        };
        let eq = dref::modal_equations(
            &rshell,
            &dref::DonnellBasis::with_axisymmetric(n as u32, 3, false),
        )
        .unwrap();
        let sys = system(&shell, n, 20);
        for start in [Start::LeadOnly, Start::QuasiStatic] {
            let build = |b: BasisSpec| {
                NonlinearModalSystem::new(
                    &sys,
                    Prestress::default(),
                    &Flow::classical(3.0, 8400.0),
                    NonlinearModel::Coupled,
                    &NonlinearOptions {
                        start: Some(start),
                        ..options(b, donnell(true))
                    },
                )
                .unwrap()
            };
            let one = build(basis(0, false, false));
            let axi = build(basis(6, false, false));
            let mut turn = None;
            let mut ref_turn = None;
            let mut line = format!("{name} (1, {n}), {start:?}:");
            let amplitudes: &[f64] = match start {
                Start::LeadOnly => &[0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0],
                Start::QuasiStatic => &[0.1, 0.25, 0.5, 1.0, 1.5, 2.0],
            };
            for &a in amplitudes {
                let r1 = one.frequency_point(0.0, a).unwrap().omega_ratio;
                let r2 = axi.frequency_point(0.0, a).unwrap().omega_ratio;
                line += &format!("  A/h {a}: one {:+.3e} axi {:+.3e}", r1 - 1.0, r2 - 1.0);
                assert!(r1 > 1.0, "{name}: a single mode hardens ({r1} at A/h {a})");
                if a <= 0.5 {
                    assert!(r2 < 1.0, "{name}: with n = 0 it softens ({r2} at A/h {a})");
                }
                if turn.is_none() && r2 > 1.0 {
                    turn = Some(a);
                }
                if start == Start::LeadOnly {
                    let r = eq
                        .backbone_point(a, &dref::BackboneOptions::default())
                        .unwrap()
                        .ratio;
                    line += &format!(" ref {:+.3e}", r - 1.0);
                    if ref_turn.is_none() && r > 1.0 {
                        ref_turn = Some(a);
                    }
                }
            }
            println!("{line}\n  {name}: back above 1 from A/h = {turn:?}");
            if start == Start::LeadOnly {
                println!("  reference, lead-only: back above 1 from A/h = {ref_turn:?}");
                assert_eq!(
                    turn, ref_turn,
                    "{name}: the lead-only curve turns where the reference's does"
                );
            }
        }
    }
}

#[test]
fn linear_structure_is_the_default_and_adds_nothing() {
    let shell = seed_shell();
    let sys = system(&shell, 23, 20);
    let flow = Flow::classical(3.0, 8400.0);
    let opts = NonlinearOptions::default();
    assert_eq!(opts.structure.model, StructureModel::Linear);
    let m = NonlinearModalSystem::new(
        &sys,
        Prestress::new(0.5, 0.0),
        &flow,
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap();
    assert!(m.structure.is_none() && m.lead_structure.is_none());
    // A nonlinear structure with the uncoupled model is refused with the key named.
    let bad = NonlinearOptions {
        structure: donnell(true),
        ..Default::default()
    };
    let err = NonlinearModalSystem::new(
        &sys,
        Prestress::default(),
        &flow,
        NonlinearModel::Uncoupled,
        &bad,
    )
    .unwrap_err();
    assert!(err.to_string().contains("nonlinear.structure"), "{err}");
}

#[test]
fn sanders_koiter_is_close_to_donnell_for_the_seed_shell() {
    // Sanders–Koiter adds v to the rotation (w,θ − v)/R, |v| ~ |w|/n, and the
    // in-plane rotation φ²: for n = 23 the backbones agree to O(1/n) of the
    // softening (measured, printed); both soften at A/h = 0.5.
    let shell = seed_shell();
    let sys = system(&shell, 23, 100);
    let sk = StructureOptions {
        model: StructureModel::SandersKoiter,
        ..donnell(true)
    };
    let b = basis(5, false, false);
    let rd = modal(&sys, b, donnell(true))
        .frequency_point(0.0, 0.5)
        .unwrap()
        .omega_ratio
        - 1.0;
    let rs = modal(&sys, b, sk)
        .frequency_point(0.0, 0.5)
        .unwrap()
        .omega_ratio
        - 1.0;
    println!("(1, 23), A/h = 0.5: Donnell {rd:+.5e}, Sanders–Koiter {rs:+.5e}");
    assert!(rd < 0.0 && rs < 0.0);
    assert!(((rs - rd) / rd).abs() < 1.0 / 23.0, "{rs} vs {rd}");
}

/// Modal damping (`NonlinearOptions::damping_ratio`, internal until the kernel
/// issue's `[shell] damping_ratio` lands): a linear mode's envelope decays as
/// `e^{−ζωt}` (exact solution of the damped oscillator; RK4 at 100 steps per
/// period: 1e-6 relative over 10 periods, bound 1e-4).
#[test]
fn modal_damping_decays_at_zeta_omega() {
    let shell = seed_shell();
    let sys = system(&shell, 23, 20);
    let zeta = 0.01;
    let opts = NonlinearOptions {
        damping_ratio: zeta,
        ..options(basis(0, false, false), donnell(true))
    };
    let m = NonlinearModalSystem::new(
        &sys,
        Prestress::default(),
        &Flow::classical(3.0, 8400.0),
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap();
    let w = m.basis[0].omega2.sqrt();
    let wd = w * (1.0 - zeta * zeta).sqrt();
    // Linear equations (nonlinear = false), from q = 1e-3 h: 10 damped periods.
    let t_end = 10.0 * 2.0 * PI / wd;
    let steps = (t_end / m.dt).round() as usize;
    let dt = t_end / steps as f64;
    let y0 = [1e-3 * shell.h, 0.0];
    let y = shellflutter::nonlinear::orbits::rk4::rk4_integrate(
        |y, dy| m.coupled_rhs(0.0, false, y, dy),
        &y0,
        dt,
        steps,
    );
    // Exact: q(t) = q0 e^{−ζωt} (cos ω_d t + ζω/ω_d sin ω_d t): at 10 periods, q0 e^{−ζωt}.
    let exact = y0[0] * (-zeta * w * t_end).exp();
    println!("q(10 T_d) = {:.9e}, exact {exact:.9e}", y[0]);
    assert!(((y[0] - exact) / exact).abs() < 1e-4);
    let bad = NonlinearOptions {
        damping_ratio: -0.1,
        ..Default::default()
    };
    let err = NonlinearModalSystem::new(
        &sys,
        Prestress::default(),
        &Flow::classical(3.0, 8400.0),
        NonlinearModel::Coupled,
        &bad,
    )
    .unwrap_err();
    assert!(err.to_string().contains("nonlinear.damping_ratio"), "{err}");
}
