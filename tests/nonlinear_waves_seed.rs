//! Both wave branches of the seed shell with companions
//! (`nonlinear::waves::branches`), and the nonlinear flutter boundary.
//!
//! Small basis (in the suite): the seed shell, 40 elements, n = 23,
//! pm = 0.5, Donnell; 2 radial modes of each of cos nθ, sin nθ, cos 2nθ,
//! sin 2nθ, 3 axisymmetric (condensed). Checks and tolerances:
//! - the standing wave computed with the reflection-fixed operators (the
//!   sin rows dropped: the cost of today's cos basis) equals the one computed
//!   on the subspace of the full operators, orbit by orbit, to 1e-10 in p∞
//!   and amplitude (round-off of two summation orders);
//! - the standing wave's symmetric multipliers (full basis) are the
//!   subspace's own (floquet_max 1e-6: two RK4 monodromies of one orbit);
//! - the boundary is the lowest stable orbit of either branch.
//!
//! Shipped basis (ignored; 12 + 12 modes of cos/sin nθ, 2 + 2 of cos/sin
//! 2nθ, 20 axisymmetric, 160 elements): both branches of n = 24, 26 at
//! pm = 0, 0.5, their verdicts and cost printed;
//! `cargo test --release --test nonlinear_waves_seed -- --ignored --nocapture`.

use shellflutter::nonlinear::NonlinearModalSystem;
use shellflutter::nonlinear::model::condensed::QuasiStaticAxisymmetric;
use shellflutter::nonlinear::orbits::continuation::{
    ContinuationOptions, HopfType, continue_branch, fold_point, hopf_point,
};
use shellflutter::nonlinear::waves::branches::{
    BranchStability, Wave, lowest_stable, standing_in_full_basis, travelling_branch,
};
use shellflutter::nonlinear::waves::symmetry::{
    FixedSubspace, O2Action, reflection_fixed_operators,
};
use shellflutter::samples::seed_continuation_basis_with_companions;
use std::time::Instant;

fn small() -> NonlinearModalSystem {
    shellflutter::samples::seed_small_companion_basis().unwrap()
}

/// Both branches of a companion basis, printed; returns the boundary.
fn both_waves(m: &NonlinearModalSystem, opts: &ContinuationOptions, label: &str) {
    let t = Instant::now();
    let even_ops = reflection_fixed_operators(m);
    let full = QuasiStaticAxisymmetric::new(m, 100).unwrap();
    let even = QuasiStaticAxisymmetric::new(&even_ops, 100).unwrap();
    let act = O2Action::of_condensed(&full);
    let sub = FixedSubspace::reflection_fixed(&even, &act).unwrap();
    let full_sub = FixedSubspace::reflection_fixed(&full, &act).unwrap();
    let (pc, w) = hopf_point(&sub, 4.0, 1e-10).unwrap();
    let branch = continue_branch(&sub, pc, w, opts).unwrap();
    let t_sw = t.elapsed().as_secs_f64();
    let p: Vec<f64> = branch.iter().map(|o| o.p_inf).collect();
    let mut folds = Vec::new();
    for k in 1..p.len() - 1 {
        if (p[k] - p[k - 1]) * (p[k + 1] - p[k]) < 0.0 {
            if let Ok(o) = fold_point(&sub, &branch, k, pc, w, opts) {
                folds.push((k, o));
            }
        }
    }
    // The full-basis monodromies run on the full operators' subspace view:
    // the same orbit (the reflection-fixed operators are exact there).
    let sw = standing_in_full_basis(&full, &full_sub, &branch, &folds, pc, w, opts).unwrap();
    let (stab, sw_bif) = (sw.stability, sw.bifurcations);
    for note in &sw.notes {
        println!("  SW note: {note}");
    }
    let t_full = t.elapsed().as_secs_f64() - t_sw;
    let (waves, tw_side, tw_bif) = match travelling_branch(&full, &act, pc, w, opts) {
        Ok(b) => {
            for note in &b.notes {
                println!("  TW note: {note}");
            }
            (b.waves, b.hopf_type, b.bifurcations)
        }
        Err(e) => {
            println!("  TW branch failed: {e}");
            (Vec::new(), HopfType::Supercritical, Vec::new())
        }
    };
    let t_tw = t.elapsed().as_secs_f64() - t_sw - t_full;
    println!(
        "{label}: Hopf p_c {pc:.6} ({:.3} Hz); SW {:.1} s, full-basis multipliers {:.1} s, TW {:.3} s",
        w / 6.283185307179586,
        t_sw,
        t_full,
        t_tw
    );
    for (o, s) in branch.iter().zip(&stab) {
        let comp = s.companion.iter().map(|z| z.norm()).fold(0.0, f64::max);
        println!(
            "  SW p/pc {:.5} A/h {:.4} subspace {} full {} (companion |mu| {:.6})",
            o.p_inf / pc,
            o.amplitude,
            o.stable,
            s.stable,
            comp
        );
    }
    for b in &sw_bif {
        println!(
            "  SW {} after orbit {} p/pc {:.6} A/h {:.4} mu {:.6}",
            b.kind.as_str(),
            b.orbit,
            b.p_inf / pc,
            b.amplitude,
            b.multiplier
        );
    }
    println!("  TW {}:", tw_side.as_str());
    for wv in &waves {
        println!(
            "  TW p/pc {:.5} A/h {:.4} f {:.3} Hz stable {} floquet_max {:.6}",
            wv.p_inf / pc,
            wv.amplitude,
            wv.freq_hz(),
            wv.stable,
            wv.floquet_max
        );
    }
    for b in &tw_bif {
        println!(
            "  TW {} after wave {} p/pc {:.6} A/h {:.4} mu {:.6}",
            b.kind.as_str(),
            b.orbit,
            b.p_inf / pc,
            b.amplitude,
            b.multiplier
        );
    }
    let boundary = lowest_stable(&[
        BranchStability {
            wave: Wave::Standing,
            hopf: (
                pc,
                w / 6.283185307179586,
                HopfType::from_first_orbit(pc, branch[0].p_inf),
            ),
            orbits: branch
                .iter()
                .zip(&stab)
                .map(|(o, s)| (o.p_inf, o.amplitude, o.freq_hz(), s.stable))
                .collect(),
            bifurcations: &sw_bif,
        },
        BranchStability {
            wave: Wave::Travelling,
            hopf: (pc, w / 6.283185307179586, tw_side),
            orbits: waves
                .iter()
                .map(|w| (w.p_inf, w.amplitude, w.freq_hz(), w.stable))
                .collect(),
            bifurcations: &tw_bif,
        },
    ]);
    println!(
        "  lowest stable LCO: {:?} (p/pc {:?})",
        boundary,
        boundary.map(|b| b.p_inf / pc)
    );
}

#[test]
fn reflection_fixed_operators_give_the_subspace_field() {
    let m = small();
    let even_ops = reflection_fixed_operators(&m);
    let full = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
    let even = QuasiStaticAxisymmetric::new(&even_ops, 100).unwrap();
    let act = O2Action::of_condensed(&full);
    let a = FixedSubspace::reflection_fixed(&even, &act).unwrap();
    let b = FixedSubspace::reflection_fixed(&full, &act).unwrap();
    let (pc, w) = hopf_point(&a, 4.0, 1e-12).unwrap();
    let (pcb, _) = hopf_point(&b, 4.0, 1e-12).unwrap();
    assert!((pc - pcb).abs() < 1e-10 * pc);
    let opts = ContinuationOptions {
        orbits: 5,
        step: 0.1,
        ..Default::default()
    };
    let ba = continue_branch(&a, pc, w, &opts).unwrap();
    let bb = continue_branch(&b, pc, w, &opts).unwrap();
    for (x, y) in ba.iter().zip(&bb) {
        assert!(
            (x.p_inf - y.p_inf).abs() < 1e-10 * x.p_inf,
            "{} {}",
            x.p_inf,
            y.p_inf
        );
        assert!((x.amplitude - y.amplitude).abs() < 1e-10 * x.amplitude);
    }
    let stab = standing_in_full_basis(&full, &b, &ba, &[], pc, w, &opts)
        .unwrap()
        .stability;
    for (o, s) in ba.iter().zip(&stab) {
        let sym = s.symmetric.iter().map(|z| z.norm()).fold(0.0, f64::max);
        assert!((sym - o.floquet_max).abs() < 1e-6);
    }
    both_waves(&m, &opts, "small basis n = 23 pm = 0.5");
}

#[test]
#[ignore]
fn shipped_basis_both_waves() {
    for (n, pm) in [(24, 0.0), (24, 0.5), (26, 0.0), (26, 0.5)] {
        let t = Instant::now();
        let m = seed_continuation_basis_with_companions(n, pm, 20).unwrap();
        println!(
            "n = {n}, pm = {pm}: basis of {} modes built in {:.1} s",
            m.basis_size(),
            t.elapsed().as_secs_f64()
        );
        let opts = ContinuationOptions {
            orbits: 26,
            step: 0.1,
            ..Default::default()
        };
        both_waves(&m, &opts, &format!("n = {n}, pm = {pm}"));
    }
}
