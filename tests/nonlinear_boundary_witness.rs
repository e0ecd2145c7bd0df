//! Time-simulation witnesses of the nonlinear flutter boundary in the whole
//! shipped basis (the boundary study's: seed shell, 160 elements, Mach 3,
//! Donnell, 12 + 12 modes of cos/sin nθ, 2 + 2 of cos/sin 2nθ, 20
//! axisymmetric condensed quasi-statically, in-plane degree and quadrature
//! sized to the basis, 100 RK4 steps per shortest period).
//!
//! For one (n, pm): the standing wave continued on the reflection-fixed
//! subspace as the boundary job does (its multipliers in the whole basis),
//! its lowest stable cycle (the stable orbit of lowest p∞ and the fold
//! below it, refined), then two runs of RK4 on the whole condensed basis,
//! each started with a companion (sin nθ) disturbance of 10⁻³ of the lead:
//! - at p_f (1 + 10⁻³) from the orbit of the stable sheet there (amplitude
//!   bisected between the fold and the stable orbit): the motion settles
//!   on that orbit — its amplitude within 1e-3 relative of the harmonic
//!   balance's, the companion ratio below 1e-3 (the disturbance died out:
//!   stable to the companions, a standing wave);
//! - at p_f (1 − 10⁻²) from the fold's orbit: no cycle of that branch
//!   exists there, and the motion leaves it — it decays to rest (below 1 %
//!   of its start) or settles on another cycle, which the test prints.
//!
//! Measured (n = 26, pm = 0.5; load 4–8 on 2 cores, 25 min of CPU): fold
//! 1.065496 psi (p/p_c 0.8707, A/h 0.9770); on the stable sheet at p_f (1 +
//! 9.99e-4), A/h 1.01365, floquet_max 0.996156 in the whole basis: settled
//! after 270 cycles at A/h 1.01365 (−2.5e-7 from the harmonic balance),
//! companion ratio 2.4e-5; from the fold's orbit at p_f (1 − 1e-2): decayed
//! to rest after 854 cycles.
//!
//! n = 24, pm = 0 has no stable standing orbit (its branch ends at the p
//! floor): the case is n = 23 there.
//!
//! Ignored (15–40 min a case at ~1 s of CPU a cycle): `cargo test --release
//! --test nonlinear_boundary_witness -- --ignored --nocapture n26_pm05`
//! (docs/nonlinear-waves.md).

use shellflutter::nonlinear::model::condensed::QuasiStaticAxisymmetric;
use shellflutter::nonlinear::orbits::continuation::{
    self, BranchStop, ContinuationOptions, continue_branch_until, hopf_point,
};
use shellflutter::nonlinear::orbits::periodic::{PeriodicOrbit, PeriodicSystem};
use shellflutter::nonlinear::waves::bifurcation::standing_wave_stability;
use shellflutter::nonlinear::waves::branches::{WitnessEnd, monodromy_steps, simulation_witness};
use shellflutter::nonlinear::waves::symmetry::{
    FixedSubspace, O2Action, reflection_fixed_operators,
};
use shellflutter::samples::seed_continuation_basis_with_companions;
use std::time::Instant;

fn witness(n: usize, pm: f64) {
    let t = Instant::now();
    let m = seed_continuation_basis_with_companions(n, pm, 20).unwrap();
    let even_ops = reflection_fixed_operators(&m);
    let full = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
    let even = QuasiStaticAxisymmetric::new(&even_ops, 100).unwrap();
    assert_eq!(even.coordinates(), full.coordinates());
    let action = O2Action::of_condensed(&full);
    let sub = FixedSubspace::reflection_fixed(&even, &action).unwrap();
    let (pc, w) = hopf_point(&sub, 4.0, 1e-10).unwrap();
    let copts = ContinuationOptions {
        orbits: 200,
        step: 0.1,
        stop: Some(BranchStop {
            p_min: 0.5,
            amplitude_max: 3.0,
        }),
        ..Default::default()
    };
    let steps = monodromy_steps(&sub, w);
    let (branch, end) = continue_branch_until(&sub, pc, w, &copts, |o| {
        Ok(standing_wave_stability(&full, &sub, o, steps)?.stable)
    })
    .unwrap();
    let stable: Vec<bool> = branch
        .iter()
        .map(|o| {
            standing_wave_stability(&full, &sub, o, steps)
                .unwrap()
                .stable
        })
        .collect();
    let k = (0..branch.len())
        .filter(|&k| stable[k])
        .min_by(|&a, &b| branch[a].p_inf.total_cmp(&branch[b].p_inf))
        .expect("a stable standing orbit on the branch");
    // The fold below the stable stretch: where p∞ turns between the last
    // unstable orbit before k and k.
    let j = (1..=k)
        .rev()
        .find(|&j| !stable[j - 1])
        .expect("an unstable orbit before the stretch");
    let fk = (j.saturating_sub(1)..=k.min(branch.len() - 2))
        .filter(|&i| i >= 1)
        .find(|&i| {
            (branch[i].p_inf - branch[i - 1].p_inf) * (branch[i + 1].p_inf - branch[i].p_inf) < 0.0
        })
        .expect("a fold at the stable stretch's start");
    let fold = continuation::fold_point(&sub, &branch, fk, pc, w, &copts).unwrap();
    println!(
        "n = {n}, pm = {pm}: p_c {pc:.6} psi; {} orbits ({end:?}); lowest stable orbit {k} at {:.6} psi (A/h {:.4}); fold {:.6} psi (p/p_c {:.4}, A/h {:.4}); {:.0} s",
        branch.len(),
        branch[k].p_inf,
        branch[k].amplitude,
        fold.p_inf,
        fold.p_inf / pc,
        fold.amplitude,
        t.elapsed().as_secs_f64()
    );
    // The stable sheet's orbit at p_f (1 + 1e-3): bisection in q_lead(0)
    // between the fold's and orbit k's.
    let h = sub.length_scale();
    let target = fold.p_inf * (1.0 + 1e-3);
    let lead0 = |o: &PeriodicOrbit| o.y0[sub.lead()] / h;
    let (mut lo, mut hi) = (lead0(&fold), lead0(&branch[k]));
    assert!(
        branch[k].p_inf > target,
        "orbit {k} lies below p_f (1 + 1e-3)"
    );
    let mut near = branch[k].clone();
    let mut orbit = near.clone();
    for _ in 0..40 {
        let a = 0.5 * (lo + hi);
        orbit = continuation::orbit_with_amplitude_near(&sub, &near, a, pc, w, &copts).unwrap();
        if orbit.p_inf > target {
            hi = a;
        } else {
            lo = a;
        }
        near = orbit.clone();
        if (orbit.p_inf / target - 1.0).abs() < 1e-6 {
            break;
        }
    }
    let st = standing_wave_stability(&full, &sub, &orbit, steps).unwrap();
    println!(
        "  on the stable sheet: p∞ {:.6} (p_f (1 + {:.2e})), A/h {:.5}, floquet_max {:.6} in the whole basis",
        orbit.p_inf,
        orbit.p_inf / fold.p_inf - 1.0,
        orbit.amplitude,
        st.floquet_max
    );
    assert!(st.stable);
    let companion = action.partner(full.lead()).unwrap();
    let start = |o: &PeriodicOrbit| {
        let fixed = FixedSubspace::reflection_fixed(&full, &action).unwrap();
        let mut y = fixed.embed(&o.y0);
        y[companion] += 1e-3 * y[full.lead()];
        y
    };
    let t = Instant::now();
    let stays = simulation_witness(&full, orbit.p_inf, companion, start(&orbit), 1e-5, 4000);
    let last = stays.last.expect("cycles");
    println!(
        "  started on it: {:?} after {} cycles ({:.0} s): A/h {:.5} ({:+.2e}), companion ratio {:.2e}, lag {:.4}",
        stays.end,
        stays.cycles,
        t.elapsed().as_secs_f64(),
        last.amplitude,
        last.amplitude / orbit.amplitude - 1.0,
        last.companion_ratio,
        last.lag
    );
    assert_eq!(stays.end, WitnessEnd::Settled);
    assert!((last.amplitude / orbit.amplitude - 1.0).abs() < 1e-3);
    assert!(last.companion_ratio < 1e-3);
    let t = Instant::now();
    let below = fold.p_inf * (1.0 - 1e-2);
    let leaves = simulation_witness(&full, below, companion, start(&fold), 1e-5, 4000);
    let last = leaves.last.expect("cycles");
    println!(
        "  from the fold's orbit at p_f (1 − 1e-2): {:?} after {} cycles ({:.0} s): A/h {:.5}, companion ratio {:.2e}, lag {:.4}",
        leaves.end,
        leaves.cycles,
        t.elapsed().as_secs_f64(),
        last.amplitude,
        last.companion_ratio,
        last.lag
    );
    match leaves.end {
        WitnessEnd::Decayed => {}
        WitnessEnd::Settled => assert!(
            (last.amplitude / fold.amplitude - 1.0).abs() > 1e-2,
            "settled on the fold's own orbit below the fold"
        ),
        e => panic!("neither decayed nor settled: {e:?}"),
    }
}

#[test]
#[ignore = "the whole shipped basis: minutes"]
fn n22_pm0() {
    witness(22, 0.0);
}

#[test]
#[ignore = "the whole shipped basis: minutes"]
fn n23_pm0() {
    witness(23, 0.0);
}

#[test]
#[ignore = "the whole shipped basis: minutes"]
fn n26_pm0() {
    witness(26, 0.0);
}

#[test]
#[ignore = "the whole shipped basis: minutes"]
fn n22_pm05() {
    witness(22, 0.5);
}

#[test]
#[ignore = "the whole shipped basis: minutes"]
fn n24_pm05() {
    witness(24, 0.5);
}

#[test]
#[ignore = "the whole shipped basis: minutes"]
fn n26_pm05() {
    witness(26, 0.5);
}
