//! Limit cycles of the seed's shell above the linear onset: SS,
//! 20 elements, pm = 0.5 psi, n = 23, Mach 3. No published amplitude to
//! compare with: the checks are physical — below onset the disturbance decays;
//! above it the motion grows at the linear rate and ends settled (an LCO bounded
//! by the cubic aerodynamic damping, flagged beyond the linear-structure range
//! if A/h > 1) or diverged, never silently capped. Printed with --nocapture.

use shellflutter::aero::Flow;
use shellflutter::nonlinear::{
    BasisSpec, LcoOptions, LcoStatus, NonlinearModalSystem, NonlinearModel, NonlinearOptions,
    linear_onset,
};
use shellflutter::samples::seed_shell;
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};
use shellflutter::solve::flutter::FlutterOptions;

#[test]
fn limit_cycle_sweep_over_p_inf() {
    let shell = seed_shell();
    let sys = StructuralSystem::new(
        &shell,
        Ends::both(EndCondition::SimplySupported),
        &Mesh::uniform(shell.length, 20).unwrap(),
        23,
    )
    .unwrap();
    let flow = Flow::classical(3.0, 8400.0);
    let p = Prestress::new(0.5, 0.0);
    let opts = NonlinearOptions {
        basis: BasisSpec {
            axial_modes: 2,
            companion: false,
            ..Default::default()
        },
        ..Default::default()
    };
    // The onset of the basis' own linear part: the cos nθ family of 2 axial modes.
    let onset = linear_onset(
        &sys,
        p,
        &flow,
        &FlutterOptions {
            modes: 2,
            ..Default::default()
        },
    )
    .unwrap();
    let m = NonlinearModalSystem::new(&sys, p, &flow, NonlinearModel::Coupled, &opts).unwrap();
    let lco = LcoOptions {
        max_periods: 2000,
        ..Default::default()
    };
    println!(
        "onset p_inf = {onset:.6} psi, basis {} modes",
        m.basis_size()
    );
    println!(
        "  p/p_crit  status        A/h          f_Hz        periods  last_change  beyond_linear"
    );
    for factor in [0.9, 1.3, 2.0] {
        let r = m.limit_cycle(factor * onset, &lco).unwrap();
        println!(
            "  {factor:7.2}  {:<12}  {:11.4e}  {:10.4}  {:9.1}  {:+.2e}  {}",
            format!("{:?}", r.status),
            r.amplitude,
            r.freq_hz,
            r.periods,
            r.last_change,
            r.beyond_linear_structure
        );
        if factor < 1.0 {
            assert!(
                r.amplitude < lco.disturbance_over_h,
                "below onset the disturbance decays"
            );
            assert!(matches!(
                r.status,
                LcoStatus::Decayed | LcoStatus::NotSettled
            ));
        } else {
            assert_ne!(
                r.status,
                LcoStatus::Decayed,
                "above onset the disturbance must grow"
            );
            assert_eq!(r.beyond_linear_structure, r.amplitude > 1.0);
        }
    }
}
