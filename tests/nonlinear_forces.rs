//! The forms the integrators contract (`src/nonlinear/model/piston.rs`, the dense
//! blocks of `src/nonlinear/model/rows.rs`) against the sparse tensors they
//! replace, on random states of the seed shell's bases (SPEC §2 values).
//!
//! Sources and tolerances:
//! - Piston forces by quadrature on (x, φ) against the sparse tensors and
//!   against `piston_forces_by_quadrature` (the pointwise pressure of seed
//!   Eq. 16 on the full θ grid, written independently of both): the three are
//!   the same discrete sums in another order, so round-off: 1e-12 of the
//!   largest force (measured 1.3e-15 to 4.8e-15 against the tensors, 1.1e-14
//!   to 1.5e-14 against the pointwise pressure).
//! - Piston Jacobian against the tensors' exact gradient (the sparse entries
//!   differentiated term by term): 1e-12 of the largest entry times its
//!   variable (round-off; measured 0.7e-15 to 1.5e-15).
//! - Structure forces by dense blocks against the sparse rows: 1e-13 of the
//!   largest (round-off; measured 3e-16 to 1.7e-15); against central
//!   differences of the potential energy: 1e-7 (the differences' truncation,
//!   h = 1e-4 of q; measured 1.3e-9 to 4.1e-9).
//! - The right-hand side's Jacobian (piston, structure, damping) against
//!   central differences of the right-hand side: 1e-6 of the largest entry
//!   times its variable (measured 1.5e-11).
//! - The form chosen ([`PistonForces`]): quadrature for the 24-mode basis of
//!   seed Fig. 3, the tensors for 7 modes on 40 elements (the cost model of
//!   `src/nonlinear/model/piston.rs`).
//! - Operators restricted to the modes the lead reaches equal the full ones on
//!   states that vanish outside them: 1e-14; the modes outside (sin nθ) get
//!   exactly zero force from such states (the θ selection rule, to the bit).

use shellflutter::aero::{Flow, PistonModel};
use shellflutter::nonlinear::model::tensors::{PistonTensors, piston_forces_by_quadrature};
use shellflutter::nonlinear::{
    BasisSpec, NonlinearModalSystem, NonlinearModel, NonlinearOptions, PistonForces,
    PistonQuadrature, StructureOptions,
};
use shellflutter::samples::{Rng, seed_shell};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};

fn system(
    n: usize,
    elements: usize,
    basis: BasisSpec,
    structure: StructureOptions,
    flow: Flow,
) -> NonlinearModalSystem {
    let shell = seed_shell();
    let sys = StructuralSystem::new(
        &shell,
        Ends::both(EndCondition::SimplySupported),
        &Mesh::uniform(shell.length, elements).unwrap(),
        n,
    )
    .unwrap();
    let opts = NonlinearOptions {
        basis,
        structure,
        damping_ratio: 0.01,
        ..Default::default()
    };
    NonlinearModalSystem::new(
        &sys,
        Prestress::new(0.5, 0.0),
        &flow,
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap()
}

fn flow() -> Flow {
    Flow::classical(3.0, 8400.0)
}

/// q ~ a few h, q̇ ~ ω q: both halves of s of similar size.
fn random_state(n: usize, rng: &mut Rng) -> Vec<f64> {
    (0..2 * n)
        .map(|k| {
            if k < n {
                rng.uniform(-0.01, 0.01)
            } else {
                rng.uniform(-50.0, 50.0)
            }
        })
        .collect()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn piston_quadrature_matches_the_tensors_and_the_pointwise_pressure() {
    let mut rng = Rng(17);
    for (n, axial, model) in [
        (23, 6, PistonModel::Classical),
        (6, 2, PistonModel::Modified),
    ] {
        let f = Flow { model, ..flow() };
        let spec = BasisSpec {
            axial_modes: axial,
            ..Default::default()
        };
        let m = system(n, 12, spec, StructureOptions::default(), f);
        let nb = m.basis_size();
        let tensors = PistonTensors::new(&m.basis, &m.rule, &f, m.radius);
        let mut worst = (0.0f64, 0.0f64);
        for _ in 0..4 {
            let z = random_state(nb, &mut rng);
            for nonlinear in [false, true] {
                let a = m.piston.quadrature().forces(&z, 1.3, nonlinear);
                let b = tensors.forces(&z, 1.3, nonlinear);
                let c = piston_forces_by_quadrature(
                    &m.basis, &m.rule, &f, m.radius, &z, 1.3, nonlinear,
                );
                let scale = max_abs(&b);
                let (eb, ec) = (max_diff(&a, &b) / scale, max_diff(&a, &c) / scale);
                assert!(
                    eb < 1e-12 && ec < 1e-12,
                    "n = {n} {model:?} nonlinear {nonlinear}: {eb:e} {ec:e}"
                );
                worst = (worst.0.max(eb), worst.1.max(ec));
            }
        }
        println!(
            "n = {n}, {nb} modes, {model:?}: quadrature vs tensors {:.1e}, vs pointwise {:.1e}",
            worst.0, worst.1
        );
    }
}

#[test]
fn piston_jacobian_matches_the_tensors_gradient() {
    let mut rng = Rng(29);
    let spec = BasisSpec {
        axial_modes: 4,
        ..Default::default()
    };
    let m = system(23, 12, spec, StructureOptions::default(), flow());
    let nb = m.basis_size();
    let t = PistonTensors::new(&m.basis, &m.rule, &m.flow, m.radius);
    let rows: Vec<usize> = (0..nb).collect();
    for _ in 0..3 {
        let z = random_state(nb, &mut rng);
        let j = m.piston.quadrature().jacobian(&z, &rows);
        let (mut err, mut scale) = (0.0f64, 0.0f64);
        for i in 0..nb {
            let mut row = t.linear[i * 2 * nb..(i + 1) * 2 * nb].to_vec();
            t.quadratic.add_row_gradient(i, &z, 1.0, &mut row);
            t.cubic.add_row_gradient(i, &z, 1.0, &mut row);
            for a in 0..2 * nb {
                scale = scale.max((row[a] * z[a]).abs());
                err = err.max(((j[(i, a)] - row[a]) * z[a]).abs());
            }
        }
        assert!(err < 1e-12 * scale, "{err:e} of {scale:e}");
        println!("piston Jacobian vs tensors' gradient: {:.1e}", err / scale);
    }
}

#[test]
fn restricted_piston_operators_are_exact_on_their_states() {
    let mut rng = Rng(31);
    let m = system(
        23,
        12,
        BasisSpec::default(),
        StructureOptions::default(),
        flow(),
    );
    let nb = m.basis_size();
    let active = m.piston.reachable(m.lead);
    // The lead (cos nθ) reaches cos nθ, n = 0 and cos 2nθ, not the sin nθ companions.
    let companions = (0..nb).filter(|&i| m.basis[i].trig == shellflutter::nonlinear::Trig::Sin);
    assert!(companions.clone().all(|i| !active[i]));
    assert_eq!(
        active.iter().filter(|&&a| a).count(),
        nb - companions.count()
    );
    let full = m.piston.quadrature();
    let restricted: PistonQuadrature = full.restricted(&active);
    for _ in 0..3 {
        let mut z = random_state(nb, &mut rng);
        for (k, v) in z.iter_mut().enumerate() {
            if !active[k % nb] {
                *v = 0.0;
            }
        }
        let (a, b) = (full.forces(&z, 1.3, true), restricted.forces(&z, 1.3, true));
        assert!(
            max_diff(&a, &b) < 1e-14 * max_abs(&a),
            "{:e}",
            max_diff(&a, &b)
        );
    }
}

fn donnell_system() -> NonlinearModalSystem {
    let spec = BasisSpec {
        axial_modes: 3,
        axisymmetric_modes: Some(7),
        ..Default::default()
    };
    system(23, 20, spec, StructureOptions::donnell(), flow())
}

#[test]
fn structure_blocks_match_the_sparse_rows_and_the_potential() {
    let m = donnell_system();
    let s = m.structure.as_ref().unwrap();
    let nb = m.basis_size();
    let mut rng = Rng(41);
    for _ in 0..4 {
        let q: Vec<f64> = (0..nb).map(|_| rng.uniform(-0.008, 0.008)).collect();
        let mut fast = vec![0.0; nb];
        s.forces(&q, &mut fast);
        let rows: Vec<f64> = (0..nb)
            .map(|i| {
                let acc = s.quadratic.accumulate_row(i, &q, 0.0);
                s.cubic.accumulate_row(i, &q, acc)
            })
            .collect();
        let scale = max_abs(&rows);
        let e_rows = max_diff(&fast, &rows) / scale;
        assert!(e_rows < 1e-13, "{e_rows:e}");
        // ∂(C + Q_eff)/∂q_i by central differences of the potential.
        let fd: Vec<f64> = (0..nb)
            .map(|i| {
                let h = 1e-4 * q[i].abs().max(1e-3 * 0.008);
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                (s.energy(&qp) - s.energy(&qm)) / (2.0 * h)
            })
            .collect();
        let e_fd = max_diff(&fast, &fd) / scale;
        assert!(e_fd < 1e-7, "{e_fd:e}");
        println!("structure blocks vs rows {e_rows:.1e}, vs potential differences {e_fd:.1e}");
    }
    let (entries, blocks) = s.blocks.size();
    println!("{} modes: {entries} dense entries in {blocks} blocks", nb);
}

#[test]
fn rhs_jacobian_matches_differences_of_the_rhs() {
    let m = donnell_system();
    let nb = m.basis_size();
    let mut rng = Rng(43);
    let y: Vec<f64> = (0..2 * nb)
        .map(|k| {
            if k < nb {
                rng.uniform(-0.008, 0.008)
            } else {
                rng.uniform(-40.0, 40.0)
            }
        })
        .collect();
    let p = 1.3;
    let j = m.rhs_jacobian(p, &y);
    let (mut err, mut scale) = (0.0f64, 0.0f64);
    for a in 0..2 * nb {
        let h = 1e-5 * y[a].abs();
        let (mut yp, mut ym) = (y.clone(), y.clone());
        yp[a] += h;
        ym[a] -= h;
        let (mut fp, mut fm) = (vec![0.0; 2 * nb], vec![0.0; 2 * nb]);
        m.coupled_rhs(p, true, &yp, &mut fp);
        m.coupled_rhs(p, true, &ym, &mut fm);
        for i in 0..2 * nb {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            scale = scale.max((fd * y[a]).abs());
            err = err.max(((j[(i, a)] - fd) * y[a]).abs());
        }
    }
    assert!(err < 1e-6 * scale, "{err:e} of {scale:e}");
    println!("rhs Jacobian vs central differences: {:.1e}", err / scale);
}

#[test]
fn the_cheaper_form_contracts() {
    let spec = BasisSpec {
        axial_modes: 6,
        ..Default::default()
    };
    let big = system(23, 20, spec, StructureOptions::default(), flow());
    assert_eq!(big.lead_piston.form(), "quadrature");
    let small = BasisSpec {
        axial_modes: 2,
        companion: false,
        axisymmetric_modes: Some(3),
        ..Default::default()
    };
    let m = system(23, 40, small, StructureOptions::default(), flow());
    assert_eq!(m.piston.form(), "tensors");
    let (q, c) = m.piston.quadrature().tensor_entries();
    let t = shellflutter::nonlinear::PistonTensors::new(&m.basis, &m.rule, &m.flow, m.radius);
    assert_eq!(
        (q, c),
        (t.quadratic.nnz(), t.cubic.nnz()),
        "the count is the tensors' own"
    );
    let forms: PistonForces = m.piston.clone();
    let z = random_state(m.basis_size(), &mut Rng(5));
    let (a, b) = (
        forms.forces(&z, 1.3, true),
        forms.quadrature().forces(&z, 1.3, true),
    );
    assert!(max_diff(&a, &b) < 1e-12 * max_abs(&a));
}
