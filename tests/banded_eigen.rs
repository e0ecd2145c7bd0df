//! Banded shift-and-invert Lanczos against the dense solver (its oracle) on
//! the assembled shell.
//!
//! Random shells (h/R 1e-4 .. 1e-2, L/R 0.5 .. 8), prestress (pm, px), every
//! pair of end conditions, n = 0..60, 20 to 80 elements; fixed seed.
//!
//! - the lowest eigenvalues agree within 1e-10 relative, or within the
//!   round-off floor of the assembled stiffness, 100 ε ‖D K D‖_∞ with
//!   D = diag(M)^(−1/2) (no solver
//!   defines an eigenvalue better: a symmetric perturbation of K of that size
//!   moves every eigenvalue by as much; it matters for the lowest mode of very
//!   thin shells at high n, and of free–free ovalling modes); where neither
//!   holds (very thin shells at high n, whose element mass matrices are
//!   nearly singular: a solver's vectors can have residuals ~1e-6), the two
//!   values must lie within the sum of their relative residuals of each other
//!   (each lies within its residual of an eigenvalue), and such values are
//!   counted and printed;
//! - eigenvectors by subspace: each Lanczos vector lies in the dense
//!   eigenspace of its cluster (the eigenvalues within 1e-6 relative of it,
//!   where the individual vectors are not determined), off it by less than
//!   10 (ρ_dense + ρ_banded) / gap + 1e-10, ρ the relative residuals
//!   ‖Kx − λMx‖/‖Kx‖ of the two vectors and gap the relative distance to the
//!   rest of the spectrum (Davis–Kahan: a vector's angle to its eigenspace is
//!   at most its residual over the gap; the factor 10 covers the norms);
//! - the modal formulations' Φᵀ K Φ = Ω²: off-diagonal entries within 1e-9
//!   of the diagonal's geometric mean plus the round-off floor (elastic
//!   modes; measured 3e-14, crowded spectra 4e-13);
//! - on a well-conditioned fine mesh (the seed shell at 320 elements, n = 10
//!   and 12, as the modes study's "auto" mesh uses) the ten lowest agree
//!   within 1e-11 (measured 3.2e-12; values of the tridiagonal part of H alone
//!   were 4e-11 off, which the Rayleigh quotients remove);
//! - free–free shells keep their rigid-body modes (two at n = 0 and at n = 1);
//! - buckled shells give the same error, with the same lowest eigenvalue to 1e-6.

use faer::Mat;
use shellflutter::Error;
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, Shell, StructuralSystem};

use shellflutter::samples::Rng;

const ENDS: [EndCondition; 3] = [
    EndCondition::Clamped,
    EndCondition::SimplySupported,
    EndCondition::Free,
];

fn free_vectors(sys: &StructuralSystem, shapes: &Mat<f64>, cols: usize) -> Mat<f64> {
    Mat::from_fn(sys.free.len(), cols, |i, j| shapes[(sys.free[i], j)])
}

thread_local! {
    /// The worst relative off-diagonal entry of Φᵀ K Φ seen by [`compare`].
    static K_ORTHOGONALITY: std::cell::Cell<f64> = const { std::cell::Cell::new(0.0) };
}

/// Compares the `count` lowest banded pairs with the dense ones; returns the
/// worst eigenvalue difference.
fn compare(
    sys: &StructuralSystem,
    p: Prestress,
    count: usize,
    what: &str,
    ill: &std::cell::Cell<usize>,
) -> f64 {
    let dense = sys.modes(p);
    let banded = sys.lowest_modes(p, count);
    let (dense, banded) = match (dense, banded) {
        (Ok(d), Ok(b)) => (d, b),
        (Err(Error::Buckled { eigenvalue: a, .. }), Err(Error::Buckled { eigenvalue: b, .. })) => {
            assert!(
                (a - b).abs() <= 1e-6 * a.abs(),
                "{what}: buckling eigenvalue {a} vs {b}"
            );
            return 0.0;
        }
        (d, b) => panic!("{what}: dense {:?} vs banded {:?}", d.err(), b.err()),
    };
    let count = count.min(dense.omega2.len());
    assert_eq!(banded.omega2.len(), count, "{what}");
    // κ = ‖D K D‖_∞, D = diag(M)^(−1/2) (a bound of the mass-scaled ‖K‖₂): the
    // assembled K carries round-off ε κ, so no solver defines an eigenvalue
    // better than that (Weyl); rigid-body zeros are below 1e-2 of the solvers'
    // shift 1e-10 max K_ii/M_ii ≤ 1e-10 κ.
    let (kd, md) = (sys.reduce(&sys.total_stiffness(p)), sys.reduce(&sys.mass));
    let dofs = kd.dim();
    let kappa = (0..dofs)
        .map(|i| {
            (0..dofs)
                .map(|j| kd.get(i, j).abs() / (md.get(i, i) * md.get(j, j)).sqrt())
                .sum::<f64>()
        })
        .fold(0.0, f64::max);
    let round_off = 1e-2 * 1e-10 * kappa;
    let floor = 1e2 * f64::EPSILON * kappa;
    let mut worst = 0.0f64;
    for i in 0..count {
        let (a, b) = (banded.omega2[i], dense.omega2[i]);
        if a.abs() < round_off && b.abs() < round_off {
            continue;
        }
        if (a - b).abs() > 1e-10 * b.abs() + floor {
            // An ill-conditioned pencil: both values must lie within their
            // residuals of each other (each is within its residual of an
            // eigenvalue), and the case is counted.
            let (kk, mm) = (kd.to_dense(), md.to_dense());
            let xd = free_vectors(sys, &dense.shapes, count);
            let xb = free_vectors(sys, &banded.shapes, count);
            let rho = |x: faer::ColRef<'_, f64>, lam: f64| {
                ((&kk * x) - (&mm * x) * lam).norm_l2() / (&kk * x).norm_l2()
            };
            let (rd, rb) = (rho(xd.col(i), b), rho(xb.col(i), a));
            assert!(
                rd.max(rb) > 1e-9 && (a - b).abs() <= (rd + rb) * b.abs(),
                "{what}: ω²_{i} {a:e} vs {b:e} (floor {floor:e}), residuals dense {rd:e} banded {rb:e}"
            );
            ill.set(ill.get() + 1);
            continue;
        }
        worst = worst.max((a - b).abs() / b.abs());
    }
    // Subspaces: M-projection of each banded vector on the dense cluster.
    let m = sys.reduce(&sys.mass).to_dense();
    let k = sys.reduce(&sys.total_stiffness(p)).to_dense();
    let xb = free_vectors(sys, &banded.shapes, count);
    let xd = free_vectors(sys, &dense.shapes, dense.omega2.len());
    let rel_residual = |x: faer::ColRef<'_, f64>, lam: f64| {
        let kx = &k * x;
        (&kx - (&m * x) * lam).norm_l2() / kx.norm_l2().max(1e-300)
    };
    // K-orthogonality, which the modal formulations take as exact (Φᵀ K Φ =
    // Ω²): off-diagonal entries within 1e-9 of the diagonal's geometric mean
    // (the Lanczos residual is 1e-10) plus the round-off floor of K;
    // rigid-body modes (K x = round-off) aside.
    let kr = xb.transpose() * &k * &xb;
    let elastic = |i: usize| banded.omega2[i].abs() >= round_off;
    for i in (0..count).filter(|&i| elastic(i)) {
        for j in (0..i).filter(|&j| elastic(j)) {
            let scale = (kr[(i, i)].abs() * kr[(j, j)].abs()).sqrt();
            let off = kr[(i, j)].abs();
            assert!(
                off <= 1e-9 * scale + floor,
                "{what}: x_{i}ᵀ K x_{j} = {off:e}, against {scale:e} (floor {floor:e})"
            );
            K_ORTHOGONALITY.with(|w| w.set(w.get().max(off / (scale + floor))));
        }
    }
    for i in 0..count {
        let lam = dense.omega2[i];
        if lam.abs() < round_off {
            continue; // rigid-body modes: any basis of their null space
        }
        let tol = 1e-6 * lam.abs();
        let cluster: Vec<usize> = (0..dense.omega2.len())
            .filter(|&j| (dense.omega2[j] - lam).abs() <= tol)
            .collect();
        let gap = dense
            .omega2
            .iter()
            .filter(|v| (*v - lam).abs() > tol)
            .map(|v| (v - lam).abs() / lam.abs())
            .fold(f64::INFINITY, f64::min);
        let x = xb.col(i).to_owned();
        let mut r = x.clone();
        for &j in &cluster {
            let d = xd.col(j);
            let c = d.transpose() * &m * &x;
            r -= d * c;
        }
        let off = (r.transpose() * &m * &r).max(0.0).sqrt();
        let rho = rel_residual(xd.col(i), lam) + rel_residual(xb.col(i), banded.omega2[i]);
        let bound = 10.0 * rho / gap + 1e-10;
        assert!(
            off <= bound,
            "{what}: vector {i} off its dense eigenspace by {off:e} (bound {bound:e}, gap {gap:e})"
        );
    }
    worst
}

#[test]
fn banded_lanczos_matches_dense_on_random_prestressed_shells() {
    let mut rng = Rng(2026);
    let mut worst = 0.0f64;
    let mut cases = 0;
    let ill = std::cell::Cell::new(0);
    for start in ENDS {
        for end in ENDS {
            for _ in 0..4 {
                let radius = rng.uniform(1.0, 10.0);
                let shell = Shell {
                    e: rng.uniform(1e6, 3e7),
                    nu: rng.uniform(0.1, 0.45),
                    h: radius * 10f64.powf(rng.uniform(-4.0, -2.0)),
                    length: radius * rng.uniform(0.5, 8.0),
                    radius,
                    rho: rng.uniform(1e-4, 1e-3),
                };
                let n = rng.uniform(0.0, 61.0) as usize;
                let elements = [20, 40, 80][rng.uniform(0.0, 3.0) as usize];
                let mesh = Mesh::uniform(shell.length, elements).unwrap();
                let Ok(sys) = StructuralSystem::new(&shell, Ends::new(start, end), &mesh, n) else {
                    continue; // an element refused by the kernel (tested in invariants.rs)
                };
                // Internal pressure up to N_θ = 1e-3 D, axial compression up to 1e-4 D.
                let d = shell.membrane_stiffness();
                let p = Prestress::new(
                    rng.uniform(0.0, 1e-3) * d / radius,
                    rng.uniform(0.0, 1e-4) * d * 2.0 * std::f64::consts::PI * radius,
                );
                let count = [6, 10, 20][rng.uniform(0.0, 3.0) as usize];
                let what = format!(
                    "{start}-{end} n={n} h/R={:.1e} L/R={:.2} el={elements} {p:?}",
                    shell.h / radius,
                    shell.length / radius
                );
                worst = worst.max(compare(&sys, p, count, &what, &ill));
                cases += 1;
            }
        }
    }
    assert!(cases >= 30, "only {cases} cases ran");
    assert!(
        ill.get() <= cases,
        "{} ill-conditioned eigenvalues",
        ill.get()
    );
    eprintln!(
        "{cases} cases, worst relative eigenvalue difference {worst:.1e}; {} eigenvalues of ill-conditioned pencils agreed within their residuals; worst relative off-diagonal of Φᵀ K Φ {:.1e}",
        ill.get(),
        K_ORTHOGONALITY.with(|w| w.get())
    );
}

#[test]
fn free_free_rigid_modes_are_found() {
    // Two zero frequencies at n = 0 and n = 1 (below 1e-6 of the first
    // elastic one), as the dense solver finds (invariants.rs).
    let shell = Shell::OLSON_FUNG;
    let mesh = Mesh::uniform(shell.length, 40).unwrap();
    for n in [0usize, 1, 2] {
        let sys = StructuralSystem::new(&shell, Ends::both(EndCondition::Free), &mesh, n).unwrap();
        let f = sys.lowest_frequencies_hz(Prestress::default(), 6).unwrap();
        let zeros = f.iter().filter(|v| **v < 1e-6 * f[5]).count();
        assert_eq!(zeros, if n < 2 { 2 } else { 0 }, "n = {n}: {f:?}");
        let ill = std::cell::Cell::new(0);
        compare(
            &sys,
            Prestress::default(),
            6,
            &format!("free-free n={n}"),
            &ill,
        );
        assert_eq!(ill.get(), 0, "free-free n = {n}");
    }
}

#[test]
fn buckled_shells_give_the_same_error() {
    // Axial compression beyond the classical buckling load of the seed shell
    // (px = 3000 lbf: N_x = 60 lbf/in, far beyond N_x,cr = E h²/(R √(3(1−ν²))) ≈ 2.1 lbf/in): both paths refuse it with
    // the same lowest eigenvalue.
    let shell = Shell::OLSON_FUNG;
    let mesh = Mesh::uniform(shell.length, 40).unwrap();
    for n in [5usize, 12, 20] {
        let sys =
            StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, n)
                .unwrap();
        let p = Prestress::new(0.0, 3000.0);
        match (sys.modes(p), sys.lowest_modes(p, 10)) {
            (
                Err(Error::Buckled { eigenvalue: a, .. }),
                Err(Error::Buckled { eigenvalue: b, .. }),
            ) => {
                assert!((a - b).abs() <= 1e-6 * a.abs(), "n = {n}: {a} vs {b}")
            }
            (d, b) => panic!("n = {n}: dense {:?} vs banded {:?}", d.err(), b.err()),
        }
    }
}

/// The lowest modes of low wave numbers crowd below the ring frequency (the
/// seed shell at n = 1: the 3rd to 10th within 11 %): Lanczos then locks
/// what has converged and restarts inside the spectrum (an indefinite
/// `K − σM = L D Lᵀ`), several times up the cluster. The same checks as the
/// random shells, on 160 elements.
#[test]
fn crowded_low_wave_numbers_restart_inside_the_spectrum() {
    let shell = shellflutter::samples::seed_shell();
    let mesh = Mesh::uniform(shell.length, 160).unwrap();
    let ill = std::cell::Cell::new(0);
    let mut worst = 0.0f64;
    for (ends, n, count) in [
        (Ends::both(EndCondition::SimplySupported), 1, 10),
        (Ends::both(EndCondition::SimplySupported), 2, 20),
        (Ends::both(EndCondition::SimplySupported), 5, 10),
        (Ends::new(EndCondition::Clamped, EndCondition::Free), 1, 10),
        (Ends::both(EndCondition::Clamped), 3, 20),
    ] {
        let sys = StructuralSystem::new(&shell, ends, &mesh, n).unwrap();
        let p = Prestress::new(0.5, 0.0);
        let what = format!("seed shell {ends:?} n={n} count={count}");
        worst = worst.max(compare(&sys, p, count, &what, &ill));
    }
    assert_eq!(
        ill.get(),
        0,
        "ill-conditioned eigenvalues on the seed shell"
    );
    eprintln!(
        "crowded spectra: worst relative eigenvalue difference {worst:.1e}, off-diagonal of Φᵀ K Φ {:.1e}",
        K_ORTHOGONALITY.with(|w| w.get())
    );
}

#[test]
fn fine_meshes_keep_full_precision() {
    let shell = shellflutter::samples::seed_shell();
    let mesh = Mesh::uniform(shell.length, 320).unwrap();
    for n in [10, 12] {
        let sys =
            StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, n)
                .unwrap();
        let p = Prestress::default();
        let (dense, banded) = (sys.modes(p).unwrap(), sys.lowest_modes(p, 10).unwrap());
        for (i, (a, b)) in banded.freqs_hz.iter().zip(&dense.freqs_hz).enumerate() {
            let d = (a - b).abs() / b;
            assert!(
                d < 1e-11,
                "n = {n}, mode {i}: {a} against dense {b} ({d:.1e})"
            );
        }
    }
}
