//! The seed's frequency–amplitude curves (seed §IV, Fig. 3–4): Olson & Fung's
//! shell (SPEC §2), simply supported, 20 elements, Mach 3, a∞ = 8400 in/s,
//! pm = 0.5 psi, each n at its own linear onset p∞.
//!
//! Printed with `--nocapture`: omega_ratio against A/h for the uncoupled and
//! the coupled (default 12-mode) model. Checked: omega_ratio → 1 as A → 0
//! (|ratio − 1| grows like A²: ratio of shifts at A/h = 2 and 1 within 10 % of 4
//! while the shift is in its small-amplitude range), step convergence (the
//! ratio at 100 and 200 steps per shortest period agree to 1e-9 absolute, about
//! 1 % of the coupled shift), basis convergence printed (3 → 4 axial modes).

use shellflutter::aero::Flow;
use shellflutter::nonlinear::{
    BasisSpec, NonlinearModalSystem, NonlinearModel, NonlinearOptions, linear_onset,
};
use shellflutter::samples::seed_shell;
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};
use shellflutter::solve::flutter::FlutterOptions;
use std::time::Instant;

fn system(n: usize) -> StructuralSystem {
    let shell = seed_shell();
    StructuralSystem::new(
        &shell,
        Ends::both(EndCondition::SimplySupported),
        &Mesh::uniform(shell.length, 20).unwrap(),
        n,
    )
    .unwrap()
}

const AMPS: [f64; 6] = [0.1, 0.25, 0.5, 1.0, 1.5, 2.0];

#[test]
fn omega_ratio_against_amplitude_seed_shell() {
    let flow = Flow::classical(3.0, 8400.0);
    let p = Prestress::new(0.5, 0.0);
    let opts = NonlinearOptions::default();
    for n in [22usize, 24] {
        let sys = system(n);
        let p_inf = linear_onset(&sys, p, &flow, &FlutterOptions::default()).unwrap();
        for model in [NonlinearModel::Uncoupled, NonlinearModel::Coupled] {
            let t0 = Instant::now();
            let m = NonlinearModalSystem::new(&sys, p, &flow, model, &opts).unwrap();
            let build = t0.elapsed();
            let t1 = Instant::now();
            let pts: Vec<_> = AMPS
                .iter()
                .map(|&a| m.frequency_point(p_inf, a).unwrap())
                .collect();
            let per_point = t1.elapsed() / AMPS.len() as u32;
            println!(
                "n = {n}, pm = 0.5, p_inf = {p_inf:.6} psi, {} model ({} modes, dt = {:.3e} s): build {build:?}, {per_point:?} per point",
                model.as_str(),
                m.basis_size(),
                m.dt
            );
            println!("   A/h   omega_linear_hz   omega_ratio             ratio-1");
            for pt in &pts {
                println!(
                    "  {:4.2}  {:15.9}  {:.15}  {:+.6e}",
                    pt.amplitude,
                    pt.omega_linear_hz,
                    pt.omega_ratio,
                    pt.omega_ratio - 1.0
                );
            }
            let s1 = pts[3].omega_ratio - 1.0;
            let s2 = pts[5].omega_ratio - 1.0;
            if model == NonlinearModel::Coupled {
                assert!(
                    (s2 / s1 / 4.0 - 1.0).abs() < 0.1,
                    "A² scaling: {s1:e}, {s2:e}"
                );
            }
            assert!(pts[0].omega_ratio.is_finite() && (pts[0].omega_ratio - 1.0).abs() < 1e-3);
        }
    }
}

#[test]
fn omega_ratio_converges_in_step_and_basis() {
    let flow = Flow::classical(3.0, 8400.0);
    let p = Prestress::new(0.5, 0.0);
    let n = 23;
    let sys = system(n);
    let p_inf = linear_onset(&sys, p, &flow, &FlutterOptions::default()).unwrap();
    println!("n = {n}, p_inf = {p_inf:.6}, A/h = 1");
    let mut by_step = Vec::new();
    for spp in [100usize, 200, 400] {
        let opts = NonlinearOptions {
            steps_per_period: Some(spp),
            ..Default::default()
        };
        for model in [NonlinearModel::Uncoupled, NonlinearModel::Coupled] {
            let m = NonlinearModalSystem::new(&sys, p, &flow, model, &opts).unwrap();
            let r = m.frequency_point(p_inf, 1.0).unwrap();
            println!(
                "  {spp:4} steps/period {:>9}: ratio − 1 = {:+.10e}  f_L = {:.9} Hz",
                model.as_str(),
                r.omega_ratio - 1.0,
                r.omega_linear_hz
            );
            by_step.push((model, r.omega_ratio));
        }
    }
    let (c100, c200) = (by_step[1].1, by_step[3].1);
    assert!(
        (c100 - c200).abs() < 1e-9,
        "coupled step convergence {c100} vs {c200}"
    );
    for axial in [1usize, 2, 3, 4] {
        let opts = NonlinearOptions {
            basis: BasisSpec {
                axial_modes: axial,
                ..Default::default()
            },
            ..Default::default()
        };
        let m = NonlinearModalSystem::new(&sys, p, &flow, NonlinearModel::Coupled, &opts).unwrap();
        let r = m.frequency_point(p_inf, 1.0).unwrap();
        println!(
            "  basis {:2} modes ({axial} per family): ratio − 1 = {:+.10e}",
            m.basis_size(),
            r.omega_ratio - 1.0
        );
    }
}

/// Heavy: basis sizes up to 8 axial modes per family (32 modes).
#[test]
#[ignore]
fn basis_convergence_large() {
    let flow = Flow::classical(3.0, 8400.0);
    let p = Prestress::new(0.5, 0.0);
    let sys = system(23);
    let p_inf = linear_onset(&sys, p, &flow, &FlutterOptions::default()).unwrap();
    for axial in [3usize, 4, 5, 6, 8] {
        for (name, spec) in [
            (
                "all",
                BasisSpec {
                    axial_modes: axial,
                    ..Default::default()
                },
            ),
            (
                "no 2n",
                BasisSpec {
                    axial_modes: axial,
                    double: false,
                    ..Default::default()
                },
            ),
            (
                "no n=0",
                BasisSpec {
                    axial_modes: axial,
                    axisymmetric: false,
                    ..Default::default()
                },
            ),
        ] {
            let opts = NonlinearOptions {
                basis: spec,
                ..Default::default()
            };
            let m =
                NonlinearModalSystem::new(&sys, p, &flow, NonlinearModel::Coupled, &opts).unwrap();
            let r = m.frequency_point(p_inf, 1.0).unwrap();
            println!(
                "  {axial} per family, {name:>6}: {:2} modes, ratio − 1 = {:+.10e}",
                m.basis_size(),
                r.omega_ratio - 1.0
            );
        }
    }
}
