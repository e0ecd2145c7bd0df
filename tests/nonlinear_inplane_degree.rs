//! The folds of `studies/olson-fung-lco-continuation.toml` (160 elements, 12
//! axial modes of cos nθ, 2 of cos 2nθ, 20 axisymmetric Ritz modes condensed
//! quasi-statically, continuation step 0.1, 26 orbits) against the degree of
//! the Legendre in-plane fields the Donnell structure condenses
//! (`InplaneBasis::Legendre`, 16 by default and in every study).
//!
//! The in-plane fields of the products of the lead (sin ξ) with the
//! axisymmetric modes (up to sin 20ξ) hold up to cos 21ξ, which degree 16
//! cannot represent: on the Donnell reference's comparison basis (12
//! axisymmetric modes) the fold at n = 26, pm = 0.5 moves by −2.3e-2 from
//! degree 16 to 32 (tests/reference_donnell_lco.rs, docs/validation.md).
//! The ignored test prints the folds at degrees 16, 24, 32, 40 for n = 24,
//! pm = 0 and n = 26, pm = 0.5 and asserts that 32 and 40 agree within 1e-3
//! in p/p_c (the fold tolerance; measured 1.1e-4 and < 1e-6), the
//! default degree's offset printed: measured 0.835933 / 0.768530 / 0.766230 /
//! 0.766121 (n = 24, pm = 0) and 0.874200 / 0.870887 / 0.870699 / 0.870699
//! (n = 26, pm = 0.5).
//!
//! The second ignored test holds the axial quadrature of the modal integrals
//! (`AxialRule::points_for`: 6 Gauss points per element on this mesh and
//! basis) to the 16 of the rule before it, at the in-plane degree of the
//! study (32): the fold within 1e-10 in p/p_c and 1e-8 in A/h (the issue's
//! tolerance on regenerated records, 1e-8). Measured (n = 24, pm = 0):
//! 16 points 0.766229686289 (A/h 1.586142877271), 8: 0.766229686288
//! (1.586142875824), 6: 0.766229686289 (1.586142876191), 5: 0.766229686278,
//! 4: 0.766229679678 (1.586142831284); n = 26, pm = 0.5: 16 points
//! 0.870699015153 (0.977034675758), 6: 0.870699015154 (0.977034675089).

use shellflutter::nonlinear::model::condensed::QuasiStaticAxisymmetric;
use shellflutter::nonlinear::orbits::continuation::{
    ContinuationOptions, continue_branch, fold_point, hopf_point,
};
use shellflutter::nonlinear::{
    BasisSpec, InplaneBasis, NonlinearModalSystem, NonlinearModel, NonlinearOptions,
    StructureOptions,
};
use shellflutter::samples::{seed_flow, seed_shell};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};

/// The study's fold p/p_c (refined by `fold_point`) and its A/h at in-plane
/// degree `degree` and `gauss` axial points per element (`None`: the rule).
fn study_fold(n: usize, pm: f64, degree: usize, gauss: Option<usize>) -> (f64, f64) {
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, 160).unwrap();
    let sys =
        StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, n).unwrap();
    let opts = NonlinearOptions {
        basis: BasisSpec {
            axial_modes: 12,
            companion: false,
            double_modes: Some(2),
            axisymmetric_modes: Some(20),
            ..Default::default()
        },
        structure: StructureOptions {
            inplane: InplaneBasis::Legendre { degree },
            ..StructureOptions::donnell()
        },
        steps_per_period: Some(100),
        gauss_points: gauss,
        ..Default::default()
    };
    let m = NonlinearModalSystem::new(
        &sys,
        Prestress::new(pm, 0.0),
        &seed_flow(),
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap();
    let c = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
    let (pc, w) = hopf_point(&c, 4.0, 1e-10).unwrap();
    let copts = ContinuationOptions {
        orbits: 26,
        step: 0.1,
        ..Default::default()
    };
    let b = continue_branch(&c, pc, w, &copts).unwrap();
    let k = (1..b.len() - 1)
        .find(|&k| b[k].p_inf < b[k - 1].p_inf && b[k].p_inf <= b[k + 1].p_inf)
        .expect("a fold on the branch");
    let f = fold_point(&c, &b, k, pc, w, &copts).unwrap();
    (f.p_inf / pc, f.amplitude)
}

/// About 8 min on the 2-core machine at load 12.
#[test]
#[ignore]
fn study_folds_against_the_inplane_degree() {
    for (n, pm) in [(24, 0.0), (26, 0.5)] {
        let folds: Vec<(f64, f64)> = [16, 24, 32, 40]
            .iter()
            .map(|&d| study_fold(n, pm, d, None))
            .collect();
        println!(
            "n {n}, pm {pm}: fold p/p_c (A/h) at in-plane degree 16 / 24 / 32 / 40: {}; degree 16 − 40: {:+.2e}",
            folds
                .iter()
                .map(|(p, a)| format!("{p:.6} ({a:.4})"))
                .collect::<Vec<_>>()
                .join(" / "),
            folds[0].0 - folds[3].0
        );
        assert!(
            (folds[2].0 - folds[3].0).abs() < 1e-3,
            "n {n}, pm {pm}: {folds:?}"
        );
    }
}

/// About 2 min on the 2-core machine.
#[test]
#[ignore]
fn study_folds_against_the_axial_quadrature() {
    for (n, pm) in [(24, 0.0), (26, 0.5)] {
        let (p16, a16) = study_fold(n, pm, 32, Some(16));
        let (p, a) = study_fold(n, pm, 32, None);
        println!(
            "n {n}, pm {pm}: fold p/p_c (A/h) with 16 Gauss points an element {p16:.12} ({a16:.12}), with the rule's {p:.12} ({a:.12}): {:+.1e} ({:+.1e})",
            p / p16 - 1.0,
            a / a16 - 1.0
        );
        assert!((p / p16 - 1.0).abs() < 1e-10, "n {n}, pm {pm}");
        assert!((a / a16 - 1.0).abs() < 1e-8, "n {n}, pm {pm}");
    }
}
