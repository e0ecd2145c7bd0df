//! Modal piston-theory tensors and the uncoupled model (seed Eq. 16, 19, 23–24)
//! on the seed's shell (SPEC §2 imperial values, Mach 3, a∞ = 8400 in/s).
//!
//! - Tensors against direct quadrature of seed Eq. 16 (pointwise pressure on
//!   the same axial rule × a uniform θ grid) for random states: 1e-11 relative
//!   (round-off of sums of ~1e4 terms of mixed sign).
//! - The linear tensor's q-block against `Φᵀ γ M W_wx Φ` from the exact element
//!   integrals (Gauss–Legendre with 8 points per element against exact
//!   integration): 1e-8 relative.
//! - Vanishing coefficients (n ≥ 1: odd powers of cos nθ; SS/clamped ends:
//!   exact derivatives W^k W'): below 1e-10 of the largest term of their order.
//! - Coupled one-mode model == uncoupled model: omega_ratio to 1e-13.

use shellflutter::aero::Flow;
use shellflutter::nonlinear::model::basis::{BasisSpec, coupled_basis};
use shellflutter::nonlinear::model::modes::{AxialRule, radial_modes};
use shellflutter::nonlinear::model::tensors::{PistonTensors, piston_forces_by_quadrature};
use shellflutter::nonlinear::{NonlinearModalSystem, NonlinearModel, NonlinearOptions, Trig};
use shellflutter::samples::seed_shell;
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};

fn system(ends: Ends, elements: usize, n: usize) -> StructuralSystem {
    let shell = seed_shell();
    StructuralSystem::new(
        &shell,
        ends,
        &Mesh::uniform(shell.length, elements).unwrap(),
        n,
    )
    .unwrap()
}

fn flow() -> Flow {
    Flow::classical(3.0, 8400.0)
}

/// Deterministic pseudo-random numbers in [−1, 1] (xorshift).
fn randoms(count: usize, mut seed: u64) -> Vec<f64> {
    (0..count)
        .map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

#[test]
fn tensors_match_direct_quadrature_of_the_piston_pressure() {
    let sys = system(Ends::both(EndCondition::SimplySupported), 12, 6);
    let p = Prestress::new(0.5, 0.0);
    let rule = AxialRule::new(&sys, 6);
    let spec = BasisSpec {
        axial_modes: 2,
        ..Default::default()
    };
    let basis = coupled_basis(&sys, p, &rule, &spec).unwrap();
    let n = basis.len();
    assert_eq!(n, 8);
    for flow in [
        flow(),
        Flow {
            model: shellflutter::aero::PistonModel::Modified,
            ..flow()
        },
    ] {
        let t = PistonTensors::new(&basis, &rule, &flow, sys.shell.radius);
        for seed in 1..=4u64 {
            let r = randoms(2 * n, seed * 7919);
            // q ~ a few h, q̇ ~ ω q: both halves of s of similar size.
            let z: Vec<f64> = (0..2 * n)
                .map(|k| if k < n { 0.01 * r[k] } else { 50.0 * r[k] })
                .collect();
            for nonlinear in [false, true] {
                let a = t.forces(&z, 1.3, nonlinear);
                let b = piston_forces_by_quadrature(
                    &basis,
                    &rule,
                    &flow,
                    sys.shell.radius,
                    &z,
                    1.3,
                    nonlinear,
                );
                let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let err = a
                    .iter()
                    .zip(&b)
                    .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                assert!(
                    err < 1e-11 * scale,
                    "seed {seed} nonlinear {nonlinear}: {err:e} of {scale:e}"
                );
            }
        }
        println!(
            "{:?}: {} quadratic and {} cubic entries stored",
            flow.model,
            t.quadratic.nnz(),
            t.cubic.nnz()
        );
    }
}

#[test]
fn linear_tensor_matches_assembled_aerodynamic_matrices() {
    let sys = system(Ends::both(EndCondition::SimplySupported), 20, 23);
    let p = Prestress::new(0.5, 0.0);
    let rule = AxialRule::new(&sys, 8);
    let basis = radial_modes(&sys, p, &rule, 3, Trig::Cos).unwrap();
    let f = flow();
    let t = PistonTensors::new(&basis, &rule, &f, sys.shell.radius);
    let nb = basis.len();
    for i in 0..nb {
        for j in 0..nb {
            let (pi, pj) = (&basis[i].dofs, &basis[j].dofs);
            let mut kx = 0.0;
            let mut cw = 0.0;
            for a in 0..pi.len() {
                for b in 0..pj.len() {
                    kx += pi[a] * sys.w_wx[(a, b)] * pj[b];
                    cw += pi[a] * sys.w_w[(a, b)] * pj[b];
                }
            }
            let (k_exact, c_exact) = (f.gamma * f.mach * kx, f.gamma * cw / f.a_inf);
            let (k_t, c_t) = (t.linear[i * 2 * nb + j], t.linear[i * 2 * nb + nb + j]);
            let ks = (0..nb * nb)
                .map(|e| t.linear[(e / nb) * 2 * nb + e % nb].abs())
                .fold(0.0, f64::max);
            let cs = (0..nb * nb)
                .map(|e| t.linear[(e / nb) * 2 * nb + nb + e % nb].abs())
                .fold(0.0, f64::max);
            assert!(
                (k_t - k_exact).abs() < 1e-8 * ks,
                "K[{i}{j}] {k_t} vs {k_exact}"
            );
            assert!(
                (c_t - c_exact).abs() < 1e-8 * cs,
                "C[{i}{j}] {c_t} vs {c_exact}"
            );
        }
        // The normalisation: max |W| = 1 and m = φᵀ M φ.
        let peak = basis[i].w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((peak - 1.0).abs() < 1e-3, "max |W| = {peak}");
    }
}

#[test]
fn vanishing_coefficients_and_why() {
    let p = Prestress::new(0.5, 0.0);
    let f = flow();
    let opts = NonlinearOptions::default();
    println!(
        "{:>4} {:>3} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "ends", "n", "eta", "omega2", "lambda", "zeta", "xi", "sigma", "chi", "psi", "phi"
    );
    for (name, ends) in [
        ("SS", Ends::both(EndCondition::SimplySupported)),
        ("CC", Ends::both(EndCondition::Clamped)),
        ("CF", Ends::new(EndCondition::Clamped, EndCondition::Free)),
    ] {
        for n in [0usize, 23] {
            let sys = system(ends, 20, n);
            let m =
                NonlinearModalSystem::new(&sys, p, &f, NonlinearModel::Uncoupled, &opts).unwrap();
            let c = m.uncoupled_coefficients(1.0);
            println!(
                "{name:>4} {n:>3} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e}",
                c.eta, c.omega2, c.lambda, c.zeta, c.xi, c.sigma, c.chi, c.psi, c.phi
            );
            let quad = c.lambda.abs().max(c.zeta.abs()).max(c.xi.abs());
            let q_scale = if n == 0 { quad } else { c.chi.abs() }; // any nonzero term of the mode
            let cub = c
                .sigma
                .abs()
                .max(c.chi.abs())
                .max(c.psi.abs())
                .max(c.phi.abs());
            let omega2_s = m.basis[0].omega2;
            if n >= 1 {
                // ∫ cos³ nθ dθ = 0.
                assert!(
                    quad == 0.0,
                    "{name} n={n}: quadratic {quad:e} (scale {q_scale:e})"
                );
            } else {
                assert!(c.lambda != 0.0 && c.zeta != 0.0);
            }
            let b = &m.basis[0];
            let int = |f: &dyn Fn(f64, f64) -> f64| {
                (0..b.w.len())
                    .map(|k| m.rule.weight[k] * f(b.w[k], b.wx[k]))
                    .sum::<f64>()
            };
            let rel = |f: &dyn Fn(f64, f64) -> f64| int(f).abs() / int(&|w, x| f(w, x).abs());
            if name != "CF" {
                // W(0) = W(L) = 0: W W', W² W', W³ W' are exact derivatives.
                assert!(
                    (c.omega2 - omega2_s).abs() < 1e-10 * omega2_s,
                    "{name} n={n}: aero stiffness diagonal"
                );
                assert!(
                    rel(&|w, x| w * x) < 1e-10
                        && rel(&|w, x| w * w * x) < 1e-10
                        && rel(&|w, x| w * w * w * x) < 1e-10
                );
                assert!(c.psi.abs() < 1e-10 * cub, "{name} n={n}: psi {:e}", c.psi);
                // Symmetric ends: W(L − x) = ±W(x), so W'³ W is odd about L/2.
                assert!(
                    rel(&|w, x| x * x * x * w) < 1e-10,
                    "{name} n={n}: sigma by parity"
                );
                assert!(
                    c.sigma.abs() < 1e-9 * cub,
                    "{name} n={n}: sigma {:e}",
                    c.sigma
                );
            } else {
                assert!(rel(&|w, x| w * w * w * x) > 1e-3, "a free end keeps psi");
                assert!(rel(&|w, x| x * x * x * w) > 1e-3, "a free end keeps sigma");
                assert!((c.omega2 - omega2_s).abs() > 1e-10 * omega2_s);
            }
            assert!(
                c.eta < 0.0 && c.chi < 0.0 && c.phi < 0.0,
                "aerodynamic damping terms are dissipative"
            );
        }
    }
}

#[test]
fn coupled_one_mode_reproduces_uncoupled() {
    let sys = system(Ends::both(EndCondition::SimplySupported), 20, 23);
    let p = Prestress::new(0.5, 0.0);
    let f = flow();
    let opts = NonlinearOptions::default();
    let unc = NonlinearModalSystem::new(&sys, p, &f, NonlinearModel::Uncoupled, &opts).unwrap();
    let coupled = NonlinearModalSystem::from_basis(
        NonlinearModel::Coupled,
        unc.basis.clone(),
        0,
        unc.rule.clone(),
        &f,
        sys.shell.radius,
        sys.shell.h,
        &opts,
    );
    for &a in &[0.1, 1.0, 2.0, 10.0] {
        let u = unc.frequency_point(0.8, a).unwrap();
        let c = coupled.frequency_point(0.8, a).unwrap();
        println!(
            "A/h = {a:5}: uncoupled {:.15} coupled {:.15} diff {:.1e}",
            u.omega_ratio,
            c.omega_ratio,
            u.omega_ratio - c.omega_ratio
        );
        assert!((u.omega_ratio - c.omega_ratio).abs() < 1e-13);
        assert!((u.omega_linear_hz - c.omega_linear_hz).abs() < 1e-12 * u.omega_linear_hz);
    }
}

#[test]
#[ignore]
fn axial_quadrature_convergence() {
    let p = Prestress::new(0.5, 0.0);
    for (name, ends) in [
        ("SS", Ends::both(EndCondition::SimplySupported)),
        ("CC", Ends::both(EndCondition::Clamped)),
    ] {
        for n in [0usize, 23] {
            let sys = system(ends, 20, n);
            for g in [4usize, 8, 16, 32] {
                let opts = NonlinearOptions {
                    gauss_points: Some(g),
                    ..Default::default()
                };
                let m =
                    NonlinearModalSystem::new(&sys, p, &flow(), NonlinearModel::Uncoupled, &opts)
                        .unwrap();
                let b = &m.basis[0];
                let int = |f: &dyn Fn(f64, f64) -> f64| {
                    (0..b.w.len())
                        .map(|k| m.rule.weight[k] * f(b.w[k], b.wx[k]))
                        .sum::<f64>()
                };
                println!(
                    "{name} n={n} g={g:2}: ∫W'W² = {:.3e} (∫|W'|W² = {:.3e}), ∫W'²W² = {:.12e}, ∫W'³W = {:.3e} (∫|W'³W| = {:.3e})",
                    int(&|w, x| x * w * w),
                    int(&|w, x| x.abs() * w * w),
                    int(&|w, x| x * x * w * w),
                    int(&|w, x| x * x * x * w),
                    int(&|w, x| (x * x * x * w).abs())
                );
            }
        }
    }
}
