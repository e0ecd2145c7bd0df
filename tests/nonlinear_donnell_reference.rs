//! The FE modal model with `structure = "donnell"` against the independent
//! Donnell stress-function Galerkin reference (`src/reference/donnell_backbone.rs`,
//! written separately, sharing no code with the kernel): backbones ω_NL/ω − 1
//! of simply supported shells, p∞ = 0.
//!
//! Bases: FE lead (1, n) cos + `2k − 1` axisymmetric Ritz modes (m = 1 … 2k − 1,
//! the even ones unexcited) against the reference's driven (1, n) + k odd
//! axisymmetric terms; in-plane fields relaxed (Legendre, degree 16) in the FE
//! model, solved exactly by the stress function in the reference.
//!
//! Tolerances and why:
//! - Seed shell (1, 23), 100 elements, quasi-static start (both): **1 %** of
//!   ω_NL/ω − 1, A/h = 0.1 … 2. Measured: 0.2–0.4 %. On 20 elements
//!   the same comparison is off by 2–300 % (the seed's softening is a 99 %
//!   cancellation of the single-mode hardening, which amplifies the 0.4 % mesh
//!   error of the FE mode): the nonlinear structure needs the fine mesh.
//! - Seed, lead-only start (the kernel's default measurement): 1 % where
//!   |ω_NL/ω − 1| > 1e-3 (A/h = 0.1 is −6.5e-5, within 1.1 %: measured 0.97 %,
//!   and A/h = 1 is the turning point of the curve, +1.26e-4 vs +1.67e-4:
//!   printed only).
//! - Thicker shells where Donnell's shallow-shell theory holds, 100 elements,
//!   quasi-static start, with and without the axisymmetric family: **1 %** of
//!   ω_NL/ω − 1, A/h = 0.1, 0.25, 0.5, 1, 1.5, 2:
//!   - h = 0.016 in (h/R = 0.002, 4× the seed), (1, 20), 682 Hz: the linear ω²
//!     of the FE model and of the reference differ by 0.75 % (0.37 % in ω), and
//!     2ω is half the axisymmetric frequencies (2757 Hz), so they respond
//!     quasi-statically, as in the seed; measured 0.35–0.49 % (lead alone),
//!     0.33–0.76 % (with the family);
//!   - h = 0.04 in (h/R = 0.005, 10× the seed), (1, 32), 4356 Hz: ω² differ by
//!     0.27 %; measured 0.10–0.14 % and 0.09–0.39 %.
//!   Donnell's shallow-shell errors fall like 1/n² (Donnell's and Sanders'
//!   frequencies differ by 7.5 % at n = 5, 0.75 % at n = 20, nearly
//!   independently of h/R), so the cases are chosen by n; and away from
//!   2ω ≈ ω_axisymmetric (h/R = 0.0025, (1, 24): 2ω = 0.9 ω_axi, the two
//!   models' 0.5 % frequency gap is amplified and they differ by 55 % at A/h = 2).
//! - Thick shell h = 0.08 in (h/R = 0.01), (1, 5): outside Donnell's range.
//!   The linear theories differ (FE Sanders 341.1 Hz, Donnell shallow shell
//!   354.6 Hz): ω² by 7.47 %, of which in-plane inertia (which the FE model
//!   has and the stress function neglects) is 4.25 % and Sanders' against
//!   Donnell's bending (shallow-shell) strains 3.36 % (closed forms of the
//!   3×3 shear-diaphragm problem, `linear_gap_is_in_plane_inertia_and_sanders_bending`);
//!   the nonlinear shift ω_NL² − ω² also differs (FE 4.3–5.9 % below). The
//!   test bounds the difference by that of ω_L², the denominator of
//!   ω_NL/ω − 1 (7.5 %); measured 1.9–3.4 %. The issue's 1 % is NOT met for
//!   this shell, and is not expected: it is a comparison of two theories.
//! - Linear gap decomposition: the FE ω² against the Sanders closed form (with
//!   in-plane inertia, `reference::ss_stiffness_3x3`): mesh error ≤ 5e-4 on
//!   40–100 elements (measured 1.2e-5, 3.0e-5, 2.0e-4 for n = 5, 20, 32); the Donnell 3×3 condensed (in-plane inertia dropped)
//!   equals Donnell's closed form `donnell_linear_omega` to 1e-10 (the same
//!   theory two ways).

use shellflutter::aero::Flow;
use shellflutter::nonlinear::model::structure::StructureOptions;
use shellflutter::nonlinear::{
    BasisSpec, NonlinearModalSystem, NonlinearModel, NonlinearOptions, Start,
};
use shellflutter::reference::donnell_backbone as dref;
use shellflutter::reference::{RefShell, ss_stiffness_3x3};
use shellflutter::samples::{seed_shell, thick_shell};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, Shell, StructuralSystem};

fn fe_model(
    shell: &Shell,
    n: usize,
    elements: usize,
    axi: usize,
    start: Start,
) -> NonlinearModalSystem {
    let mesh = Mesh::uniform(shell.length, elements).unwrap();
    let sys =
        StructuralSystem::new(shell, Ends::both(EndCondition::SimplySupported), &mesh, n).unwrap();
    let opts = NonlinearOptions {
        basis: BasisSpec {
            axial_modes: 1,
            companion: false,
            axisymmetric: axi > 0,
            double: false,
            axisymmetric_modes: Some(axi.max(1)),
            double_modes: None,
            axisymmetric_ritz: true,
            double_companion: false,
        },
        structure: StructureOptions::donnell(),
        start: Some(start),
        ..Default::default()
    };
    NonlinearModalSystem::new(
        &sys,
        Prestress::default(),
        &Flow::classical(3.0, 8400.0),
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap()
}

fn reference(shell: &dref::DonnellShell, n: u32, k: usize) -> dref::Equations {
    let basis = if k == 0 {
        dref::DonnellBasis::driven_only(n)
    } else {
        dref::DonnellBasis::with_axisymmetric(n, k, false)
    };
    dref::modal_equations(shell, &basis).unwrap()
}

/// (A/h, FE, reference) of ω_NL/ω − 1.
fn compare(fe: &NonlinearModalSystem, eq: &dref::Equations, start: Start) -> Vec<(f64, f64, f64)> {
    compare_at(fe, eq, start, &[0.1, 0.5, 1.0, 2.0])
}

fn compare_at(
    fe: &NonlinearModalSystem,
    eq: &dref::Equations,
    start: Start,
    amplitudes: &[f64],
) -> Vec<(f64, f64, f64)> {
    let rs = match start {
        Start::LeadOnly => dref::Start::LeadOnly,
        Start::QuasiStatic => dref::Start::QuasiStatic,
    };
    let (w_fe, w_ref) = (fe.basis[0].omega2, eq.linear_omegas()[0].powi(2));
    amplitudes
        .iter()
        .map(|&a| {
            let f = fe.frequency_point(0.0, a).unwrap().omega_ratio - 1.0;
            let r = eq
                .backbone_point(
                    a,
                    &dref::BackboneOptions {
                        start: rs,
                        ..Default::default()
                    },
                )
                .unwrap()
                .ratio
                - 1.0;
            // The nonlinear shift ω_NL² − ω² of each model, FE against reference.
            let shift = w_fe * ((1.0 + f).powi(2) - 1.0) / (w_ref * ((1.0 + r).powi(2) - 1.0));
            println!(
                "    A/h {a:4}: FE {f:+.5e}  reference {r:+.5e}  ({:+.2} %; ω_NL² − ω² FE/ref − 1 {:+.2} %)",
                100.0 * (f - r) / r.abs(),
                100.0 * (shift - 1.0)
            );
            (a, f, r)
        })
        .collect()
}

#[test]
fn seed_shell_backbones_within_one_percent_of_the_reference() {
    let shell = seed_shell();
    for (k, axi) in [(0usize, 0usize), (3, 5)] {
        for start in [Start::QuasiStatic, Start::LeadOnly] {
            println!("seed (1, 23), {k} axisymmetric terms, {start:?}:");
            let rows = compare(
                &fe_model(&shell, 23, 100, axi, start),
                &reference(&dref::DonnellShell::OLSON_FUNG, 23, k),
                start,
            );
            for (a, f, r) in rows {
                if start == Start::LeadOnly && a == 1.0 && k > 0 {
                    continue; // the turning point: both ~1e-4 (module docs)
                }
                let tol = if start == Start::LeadOnly && a == 0.1 && k > 0 {
                    0.011
                } else {
                    0.01
                };
                assert!(
                    (f - r).abs() <= tol * r.abs(),
                    "A/h {a}: FE {f} vs reference {r}"
                );
            }
        }
    }
}

#[test]
fn thick_shell_backbones_within_the_linear_theory_difference() {
    let shell = thick_shell();
    let rshell = dref::DonnellShell {
        h: 0.08,
        ..dref::DonnellShell::OLSON_FUNG
    };
    for (k, axi) in [(0usize, 0usize), (3, 5)] {
        let fe = fe_model(&shell, 5, 40, axi, Start::QuasiStatic);
        let eq = reference(&rshell, 5, k);
        let (w_fe, w_ref) = (fe.basis[0].omega2, eq.linear_omegas()[0].powi(2));
        let bound = ((w_fe - w_ref) / w_ref).abs();
        println!(
            "thick (1, 5), {k} axisymmetric terms: ω_L² differ by {:.2} %",
            100.0 * bound
        );
        for (a, f, r) in compare(&fe, &eq, Start::QuasiStatic) {
            assert!(
                (f - r).abs() <= bound * r.abs(),
                "A/h {a}: FE {f} vs reference {r}"
            );
            assert!(f.signum() == r.signum());
        }
    }
}

/// The issue's thicker shell, chosen where Donnell's theory holds (module
/// docs): h/R = 0.002, (1, 20) and h/R = 0.005, (1, 32), within 1 %.
#[test]
fn thicker_shells_in_donnells_range_within_one_percent() {
    for (h, n) in [(0.016, 20u32), (0.04, 32)] {
        let shell = Shell { h, ..seed_shell() };
        let rshell = dref::DonnellShell {
            h,
            ..dref::DonnellShell::OLSON_FUNG
        };
        for (k, axi) in [(0usize, 0usize), (3, 5)] {
            let fe = fe_model(&shell, n as usize, 100, axi, Start::QuasiStatic);
            let eq = reference(&rshell, n, k);
            let (w_fe, w_ref) = (fe.basis[0].omega2, eq.linear_omegas()[0].powi(2));
            println!(
                "h/R = {}, (1, {n}) at {:.1} Hz, {k} axisymmetric terms: ω_L² FE/ref − 1 = {:+.3} %",
                h / shell.radius,
                w_fe.sqrt() / (2.0 * std::f64::consts::PI),
                100.0 * (w_fe / w_ref - 1.0)
            );
            assert!((w_fe / w_ref - 1.0).abs() < 0.008);
            let rows = compare_at(
                &fe,
                &eq,
                Start::QuasiStatic,
                &[0.1, 0.25, 0.5, 1.0, 1.5, 2.0],
            );
            for (a, f, r) in rows {
                assert!(
                    (f - r).abs() <= 0.01 * r.abs(),
                    "h = {h}, n = {n}, A/h {a}: FE {f} vs reference {r}"
                );
            }
        }
    }
}

/// Shear-diaphragm 3×3 of Donnell's linear theory on the fields of
/// `ss_stiffness_3x3` (u = A cos kx cos nθ, v = B sin kx sin nθ, w = C sin kx cos nθ):
/// the same membrane strains as Sanders', Donnell's bending strains
///
/// ```text
/// κx = (0, 0, k²)·q,  κθ = (0, 0, n²/R²)·q,  2κxθ = (0, 0, 2nk/R)·q
/// K3 = D [e1e1ᵀ + e2e2ᵀ + ν(e1e2ᵀ + e2e1ᵀ) + (1−ν)/2 e3e3ᵀ] + K [κ terms alike]
/// ```
///
/// (Donnell 1933; Leissa, *Vibration of Shells*, NASA SP-288, ch. 2).
fn donnell_3x3(s: &RefShell, n: u32) -> [[f64; 3]; 3] {
    let (r, nu, nf) = (s.radius, s.nu, n as f64);
    let k = std::f64::consts::PI / s.length;
    let (d, kb) = (s.membrane_stiffness(), s.bending_stiffness());
    let e = [
        [-k, 0.0, 0.0],
        [0.0, nf / r, 1.0 / r],
        [-nf / r, k, 0.0],
        [0.0, 0.0, k * k],
        [0.0, 0.0, nf * nf / (r * r)],
        [0.0, 0.0, 2.0 * nf * k / r],
    ];
    let form = |a: usize, b: usize, c: usize, i: usize, j: usize| {
        e[a][i] * e[a][j]
            + e[b][i] * e[b][j]
            + nu * (e[a][i] * e[b][j] + e[b][i] * e[a][j])
            + 0.5 * (1.0 - nu) * e[c][i] * e[c][j]
    };
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = d * form(0, 1, 2, i, j) + kb * form(3, 4, 5, i, j);
        }
    }
    out
}

/// Lowest eigenvalue of a 3×3 (in-plane inertia kept) and the Schur
/// complement on w (in-plane inertia dropped: u, v condensed statically).
fn with_and_without_inplane_inertia(k: [[f64; 3]; 3]) -> (f64, f64) {
    let m = faer::Mat::from_fn(3, 3, |r, c| k[r][c]);
    let low = m
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .unwrap()
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let (a, b, c, x, y) = (k[0][0], k[0][1], k[1][1], k[0][2], k[1][2]);
    let condensed = k[2][2] - (c * x * x - 2.0 * b * x * y + a * y * y) / (a * c - b * b);
    (low, condensed)
}

/// What the FE model's linear ω² and the reference's differ by (module docs):
/// FE ≈ Sanders with in-plane inertia (mesh error), the reference = Donnell
/// condensed; in between, in-plane inertia and the bending strains.
#[test]
fn linear_gap_is_in_plane_inertia_and_sanders_bending() {
    for (h, n, elements) in [(0.08, 5u32, 40usize), (0.016, 20, 100), (0.04, 32, 100)] {
        let shell = Shell { h, ..seed_shell() };
        let rs = RefShell {
            h,
            ..RefShell::OLSON_FUNG
        };
        let ds = dref::DonnellShell {
            h,
            ..dref::DonnellShell::OLSON_FUNG
        };
        let rhoh = rs.mass_per_area();
        let fe = fe_model(&shell, n as usize, elements, 0, Start::QuasiStatic).basis[0].omega2;
        let (s_in, s_co) = with_and_without_inplane_inertia(ss_stiffness_3x3(&rs, n, 1, 0.0, 0.0));
        let (d_in, d_co) = with_and_without_inplane_inertia(donnell_3x3(&rs, n));
        let donnell = dref::donnell_linear_omega(&ds, 1, n).powi(2);
        let pct = |a: f64, b: f64| 100.0 * (a / b - 1.0);
        println!(
            "h/R = {}, (1, {n}), {elements} el: ω² FE/Donnell − 1 = {:+.3} %: FE/Sanders(inertia) {:+.4} % (mesh), \
             in-plane inertia (Sanders) {:+.3} % (Donnell {:+.3} %), Sanders/Donnell bending (condensed) {:+.3} %",
            h / shell.radius,
            pct(fe, donnell),
            pct(fe, s_in / rhoh),
            pct(s_in, s_co),
            pct(d_in, d_co),
            pct(s_co, d_co)
        );
        assert!((d_co / rhoh / donnell - 1.0).abs() < 1e-10);
        assert!((fe / (s_in / rhoh) - 1.0).abs() < 5e-4);
    }
}
