//! The time-simulation witness of the wave verdicts: RK4 on a basis with
//! companions from a small random disturbance, at a p∞ where the
//! continuation calls one wave stable, settles on that wave.
//!
//! Basis: the seed shell, 40 elements, n = 23, pm = 0.5, Donnell, 2 radial
//! modes of each of cos nθ, sin nθ, cos 2nθ, sin 2nθ, 3 axisymmetric
//! (condensed quasi-statically), 100 RK4 steps per shortest period. There
//! the travelling wave is born supercritical and stable, and the standing
//! wave is unstable to the companions (`tests/nonlinear_waves_seed.rs`),
//! so the lowest stable limit cycle is the travelling wave's from p_c on.
//!
//! Checks (issue's witness; tolerances):
//! - the run settles (amplitude, companion ratio and lag steady to 1e-5,
//!   geometric tail of the change over windows of 10 cycles included);
//! - on a travelling wave: companion amplitude equal to the lead's and a
//!   quarter period apart, to 1e-3 (|B/A − 1|, |cos φ|);
//! - its amplitude within 1e-3 (relative) of the relative equilibrium's at
//!   that p∞ (RK4's O(dt⁴) drift of the orbit at 100 steps per period is
//!   far below it).
//!
//! Measured (load ~6 on 2 cores): p/p_c = 1.05 settled after 16060 cycles
//! (637 s) at A/h 0.177648 against the relative equilibrium's 0.177659
//! (6e-5), B/A 1.000129, lag −0.249993 period (travelling towards −θ),
//! r_min/r_max 0.99986; p/p_c = 1.10 after 8510 cycles (187 s) at A/h
//! 0.252328 against 0.252331, B/A 1.000022, lag −0.250002.
//!
//! Ignored (minutes): the disturbance grows, passes the standing-wave saddle
//! (companion multiplier 1.0005–1.001 per cycle) and creeps onto the
//! travelling wave (slowest |μ| 0.9993–0.998 per cycle), so thousands of
//! cycles of the condensed field are integrated:
//! `cargo test --release --test nonlinear_waves_witness -- --ignored --nocapture`.

use shellflutter::nonlinear::NonlinearModalSystem;
use shellflutter::nonlinear::model::condensed::QuasiStaticAxisymmetric;
use shellflutter::nonlinear::orbits::continuation::{ContinuationOptions, hopf_point};
use shellflutter::nonlinear::orbits::harmonic_balance::Closure;
use shellflutter::nonlinear::orbits::periodic::PeriodicSystem;
use shellflutter::nonlinear::waves::branches::{Wave, WitnessEnd, simulation_witness};
use shellflutter::nonlinear::waves::symmetry::{FixedSubspace, O2Action};
use shellflutter::nonlinear::waves::travelling::{WaveGuess, WaveProblem, WaveScales};
use shellflutter::samples::Rng;
use std::time::Instant;

fn small() -> NonlinearModalSystem {
    shellflutter::samples::seed_small_companion_basis().unwrap()
}

#[test]
#[ignore]
fn random_disturbance_settles_on_the_stable_travelling_wave() {
    let m = small();
    let full = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
    let act = O2Action::of_condensed(&full);
    let sub = FixedSubspace::reflection_fixed(&full, &act).unwrap();
    let (pc, omega) = hopf_point(&sub, 4.0, 1e-12).unwrap();
    let problem = WaveProblem::new(&full, &act).unwrap();
    let companion = act.partner(full.lead()).unwrap();
    let opts = ContinuationOptions::default();
    let (branch, _) = problem
        .continue_branch(pc, omega, &ContinuationOptions { orbits: 4, ..opts })
        .unwrap();
    let sc = WaveScales {
        p_c: pc,
        omega0: omega,
        c0: omega / act.wave(full.lead()) as f64,
    };
    for ratio in [1.05, 1.1] {
        let p = ratio * pc;
        let near = branch
            .iter()
            .min_by(|a, b| (a.p_inf - p).abs().total_cmp(&(b.p_inf - p).abs()))
            .unwrap();
        let tw = problem
            .solve(&sc, &WaveGuess::of(near), Closure::FixedP(p), 1e-12, 30)
            .unwrap()
            .unwrap();
        assert!(
            tw.stable,
            "the travelling wave at p/p_c = {ratio} is stable"
        );
        let n = full.coordinates();
        let h = full.length_scale();
        let mut rng = Rng(20 + (ratio * 1e3) as u64);
        let y0: Vec<f64> = (0..2 * n)
            .map(|i| {
                if i < n {
                    0.01 * h * rng.uniform(-1.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect();
        let t = Instant::now();
        let w = simulation_witness(&full, p, companion, y0, 1e-5, 100_000);
        let last = w.last.unwrap();
        println!(
            "p/p_c {ratio}: {:?} after {} cycles ({:.1} s): A/h {:.6} (TW {:.6}), B/A {:.6}, lag {:.6}, r_min/r_max {:.6}",
            w.end,
            w.cycles,
            t.elapsed().as_secs_f64(),
            last.amplitude,
            tw.amplitude,
            last.companion_ratio,
            last.lag,
            last.radius_ratio
        );
        assert_eq!(w.end, WitnessEnd::Settled);
        assert_eq!(last.wave(1e-3), Some(Wave::Travelling));
        assert!((last.amplitude / tw.amplitude - 1.0).abs() < 1e-3);
    }
}
