//! Invariants of the element and global matrices (property tests over random
//! geometries, wave numbers and element lengths; a fixed-seed generator keeps
//! them reproducible).
//!
//! - [m], [k] symmetric to 1e-9 relative (they are exact integrals of symmetric forms);
//! - [m] positive definite (Cholesky succeeds), [k] positive semidefinite
//!   (lowest eigenvalue ≥ −1e-9 of the largest);
//! - free–free shells: n = 0 has two rigid-body modes (axial translation,
//!   torsional rotation), n = 1 two (lateral translation, rotation), n ≥ 2 none:
//!   zero frequencies to 1e-6 of the first elastic one;
//! - eigen residuals ‖Kx − ω²Mx‖/(‖K‖‖x‖) below 1e-10.

use faer::{Mat, Side};
use shellflutter::shell::element::{ElementMatrices, asymmetry};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, Shell, StructuralSystem};

use shellflutter::samples::Rng;

fn random_shell(rng: &mut Rng) -> Shell {
    let radius = rng.uniform(1.0, 10.0);
    Shell {
        e: rng.uniform(1e6, 3e7),
        nu: rng.uniform(0.1, 0.45),
        h: radius * 10f64.powf(rng.uniform(-3.5, -1.5)),
        length: radius * rng.uniform(0.5, 8.0),
        radius,
        rho: rng.uniform(1e-4, 1e-3),
    }
}

fn to_mat(a: &[[f64; 8]; 8]) -> Mat<f64> {
    Mat::from_fn(8, 8, |i, j| a[i][j])
}

#[test]
fn element_matrices_symmetric_and_definite() {
    let mut rng = Rng(42);
    for _ in 0..60 {
        let shell = random_shell(&mut rng);
        let n = rng.uniform(0.0, 40.0) as usize;
        let l = shell.length * rng.uniform(0.02, 0.3);
        let (em, _) = ElementMatrices::new(&shell, n, l).unwrap();
        assert!(asymmetry(&em.mass) < 1e-9 && asymmetry(&em.stiffness) < 1e-9);
        assert!(asymmetry(&em.initial_stress_pm) < 1e-9 && asymmetry(&em.initial_stress_px) < 1e-9);
        assert!(
            to_mat(&em.mass).llt(Side::Lower).is_ok(),
            "[m] not PD: n={n} {shell:?}"
        );
        let k = to_mat(&em.stiffness);
        let ev = k.self_adjoint_eigenvalues(Side::Lower).unwrap();
        let top = ev.last().unwrap().abs();
        assert!(
            ev[0] >= -1e-9 * top,
            "[k] indefinite: {} (top {top})",
            ev[0]
        );
    }
}

#[test]
fn free_free_rigid_body_modes() {
    let mut rng = Rng(7);
    for _ in 0..8 {
        let shell = random_shell(&mut rng);
        // Random, non-uniform element lengths.
        let lengths: Vec<f64> = (0..12).map(|_| rng.uniform(0.5, 1.5)).collect();
        let total: f64 = lengths.iter().sum();
        let mesh =
            Mesh::from_lengths(lengths.iter().map(|l| l * shell.length / total).collect()).unwrap();
        for (n, rigid) in [(0usize, 2usize), (1, 2), (2, 0), (5, 0)] {
            let sys =
                StructuralSystem::new(&shell, Ends::both(EndCondition::Free), &mesh, n).unwrap();
            let f = sys.frequencies_hz(Prestress::default()).unwrap();
            let elastic = f[rigid];
            for (i, fi) in f.iter().take(rigid).enumerate() {
                assert!(
                    *fi < 1e-6 * elastic,
                    "n={n}: mode {i} at {fi} Hz, first elastic {elastic}"
                );
            }
            assert!(elastic > 0.0);
        }
    }
}

#[test]
fn eigen_residuals_are_round_off() {
    let shell = Shell::OLSON_FUNG;
    let mesh = Mesh::uniform(shell.length, 20).unwrap();
    for ends in [
        Ends::both(EndCondition::Clamped),
        Ends::new(EndCondition::Clamped, EndCondition::Free),
        Ends::both(EndCondition::SimplySupported),
    ] {
        let sys = StructuralSystem::new(&shell, ends, &mesh, 23).unwrap();
        let p = Prestress::new(0.5, 10.0);
        // Dense (all modes) and banded Lanczos (the 10 lowest) alike.
        for modes in [sys.modes(p).unwrap(), sys.lowest_modes(p, 10).unwrap()] {
            // Residual on the free dofs (the fixed rows carry the support reactions).
            let k = sys.reduce(&sys.total_stiffness(p)).to_dense();
            let m = sys.reduce(&sys.mass).to_dense();
            for j in 0..10 {
                let x =
                    Mat::<f64>::from_fn(sys.free.len(), 1, |i, _| modes.shapes[(sys.free[i], j)]);
                let r = &k * &x - (&m * &x) * modes.omega2[j];
                let res = r.norm_l2() / (k.norm_l2() * x.norm_l2());
                assert!(res < 1e-10, "{ends:?} mode {j}: residual {res:e}");
            }
        }
    }
}

#[test]
fn thin_shells_and_high_n_give_finite_results_or_clear_errors() {
    // h/R down to 1e-4, n up to 60, L/R from 0.2 to 20:
    // every case either yields finite ascending frequencies or a typed error.
    for &h_over_r in &[1e-4, 1e-3, 1e-2] {
        for &l_over_r in &[0.2, 2.0, 20.0] {
            for n in [0usize, 1, 2, 10, 30, 60] {
                let shell = Shell {
                    h: h_over_r,
                    length: l_over_r,
                    radius: 1.0,
                    ..Shell::OLSON_FUNG
                };
                let mesh = Mesh::uniform(shell.length, 20).unwrap();
                match StructuralSystem::new(&shell, Ends::both(EndCondition::Clamped), &mesh, n)
                    .and_then(|s| s.frequencies_hz(Prestress::default()))
                {
                    Ok(f) => {
                        assert!(
                            f.iter().all(|x| x.is_finite() && *x > 0.0),
                            "h/R={h_over_r} L/R={l_over_r} n={n}"
                        );
                        assert!(f.windows(2).all(|w| w[0] <= w[1]));
                    }
                    Err(e) => {
                        let msg = e.to_string();
                        assert!(
                            msg.contains(&format!("n = {n}")),
                            "error must name n: {msg}"
                        );
                    }
                }
            }
        }
    }
}
