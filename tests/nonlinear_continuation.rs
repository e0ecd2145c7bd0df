//! Periodic orbits by shooting, Floquet multipliers and pseudo-arclength
//! continuation in p∞ from the Hopf point (`src/nonlinear/orbits/continuation.rs`),
//! with the Donnell structure: the seed's shell, SS,
//! 40 elements, n = 23, Mach 3, 2 axial modes of cos nθ and cos 2nθ and 3
//! axisymmetric (Ritz) modes.
//!
//! Sources and tolerances:
//! - Hopf point of the modal system (eigenvalues of its linearisation,
//!   bisection) = the linear flutter onset of `solve::flutter` (same 2-mode
//!   linear part): 1e-4 relative (measured 3.6e-7 at pm = 0.5).
//! - Normal form of a Hopf bifurcation: A ∝ (p − p_c)^½ near p_c; the exponent
//!   from the first two orbits (p/p_c − 1 = 1e-3, 2e-3) within 0.02 of ½
//!   (measured 0.5000).
//! - A stable orbit by shooting at p = 1.1 p_c against the settled RK4 limit
//!   cycle of `limit_cycle` (envelope settled to 1e-6): amplitude (the RK4's
//!   last extremum against the same side of the orbit) and frequency within
//!   1e-3.
//! - Which case: no fold on the branch (p increases along it) and every orbit
//!   stable: supercritical at pm = 0.5 (pm = 0 in the ignored test: also
//!   supercritical, 12 orbits to p/p_c = 1.25, A/h = 0.46).

use shellflutter::aero::Flow;
use shellflutter::nonlinear::orbits::continuation::ContinuationOptions;
use shellflutter::nonlinear::*;
use shellflutter::samples::seed_shell;
use shellflutter::shell::*;
use shellflutter::solve::flutter::FlutterOptions;

fn setup(pm: f64) -> (NonlinearModalSystem, f64) {
    shellflutter::samples::seed_donnell_lco(pm).unwrap()
}

fn branch_checks(
    pm: f64,
    orbits: usize,
) -> (
    NonlinearModalSystem,
    f64,
    Vec<shellflutter::nonlinear::orbits::periodic::PeriodicOrbit>,
) {
    let (m, onset) = setup(pm);
    let (pc, w) = m.hopf_point(2.0, 1e-10).unwrap();
    println!(
        "pm = {pm}: flutter onset {onset:.8}, Hopf {pc:.8} ({:+.2e}), {:.4} Hz",
        pc / onset - 1.0,
        w / (2.0 * std::f64::consts::PI)
    );
    assert!((pc / onset - 1.0).abs() < 1e-4);
    let branch = m
        .continue_branch(
            pc,
            w,
            &ContinuationOptions {
                orbits,
                ..Default::default()
            },
        )
        .unwrap();
    for o in &branch {
        println!(
            "  p/p_c = {:.6}  A/h = {:.5}  {:.4} Hz  floquet_max = {:.6}  stable = {}",
            o.p_inf / pc,
            o.amplitude,
            o.freq_hz(),
            o.floquet_max,
            o.stable
        );
    }
    let (a, b) = (&branch[0], &branch[1]);
    let exponent = (b.amplitude / a.amplitude).ln() / ((b.p_inf - pc) / (a.p_inf - pc)).ln();
    println!("  exponent {exponent:.5}");
    assert!((exponent - 0.5).abs() < 0.02, "{exponent}");
    for w in branch.windows(2) {
        assert!(
            w[1].p_inf > w[0].p_inf,
            "a fold: p decreases along the branch"
        );
        assert!(w[1].amplitude > w[0].amplitude);
    }
    assert!(branch.iter().all(|o| o.stable));
    (m, pc, branch)
}

#[test]
fn hopf_branch_is_supercritical_and_matches_the_settled_limit_cycle() {
    let (m, pc, branch) = branch_checks(0.5, 10);
    // Shooting at 1.1 p_c from the nearest orbit of the branch.
    let p = 1.1 * pc;
    let near = branch
        .iter()
        .min_by(|a, b| (a.p_inf - p).abs().total_cmp(&(b.p_inf - p).abs()))
        .unwrap();
    let steps = ((near.period / m.dt).ceil() as usize).max(50);
    let orbit = m
        .periodic_orbit(
            p,
            &near.y0,
            near.period,
            steps,
            &ContinuationOptions::default(),
        )
        .unwrap();
    // From near the cycle, settled to 1e-6: with the default 1e-4 the run stops
    // 2.6e-3 short of it (the approach is slow, μ = 0.9964 per period, and the
    // settling test also accepts a previous window's change below the tolerance).
    let lco = m
        .limit_cycle(
            p,
            &LcoOptions {
                max_periods: 8000,
                disturbance_over_h: 0.25,
                settle_tol: 1e-6,
                ..Default::default()
            },
        )
        .unwrap();
    assert_eq!(lco.status, LcoStatus::Settled);
    println!(
        "p = 1.1 p_c: shooting q_lead/h in [{:.6}, {:.6}], {:.5} Hz, floquet_max {:.6}; RK4 settled last peak A/h = {:.6}, {:.5} Hz",
        orbit.q_min,
        orbit.q_max,
        orbit.freq_hz(),
        orbit.floquet_max,
        lco.amplitude,
        lco.freq_hz
    );
    assert!(orbit.stable);
    // The RK4 envelope's last extremum is one side of the orbit (they differ by
    // the quadratic terms' mean offset): it matches one of them.
    let side = [orbit.q_max, -orbit.q_min]
        .into_iter()
        .map(|a| (a / lco.amplitude - 1.0).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(side < 1e-3, "{side}");
    assert!((orbit.freq_hz() / lco.freq_hz - 1.0).abs() < 1e-3);
}

#[test]
#[ignore]
fn unpressurised_branch() {
    branch_checks(0.0, 12);
}

/// The exact Jacobian of the right-hand side (piston tensors at p∞ ≠ 0 and
/// the structure's rows) against central differences: 1e-6 of its largest entry.
#[test]
fn rhs_jacobian_equals_finite_differences() {
    let (m, pc) = setup(0.5);
    let n2 = 2 * m.basis_size();
    let h = 0.004;
    let y: Vec<f64> = (0..n2)
        .map(|i| {
            if i < n2 / 2 {
                0.3 * h * (1.0 + i as f64).sin()
            } else {
                200.0 * h * (0.5 + i as f64).cos()
            }
        })
        .collect();
    let p = 1.3 * pc;
    let j = m.rhs_jacobian(p, &y);
    let mut worst = 0.0f64;
    let mut big = 0.0f64;
    for c in 0..n2 {
        let eps = 1e-6 * y[c].abs().max(h);
        let (mut yp, mut ym) = (y.clone(), y.clone());
        yp[c] += eps;
        ym[c] -= eps;
        let (mut fp, mut fm) = (vec![0.0; n2], vec![0.0; n2]);
        m.coupled_rhs(p, true, &yp, &mut fp);
        m.coupled_rhs(p, true, &ym, &mut fm);
        for r in 0..n2 {
            let fd = (fp[r] - fm[r]) / (2.0 * eps);
            worst = worst.max((fd - j[(r, c)]).abs());
            big = big.max(j[(r, c)].abs());
        }
    }
    println!("Jacobian: largest |exact − fd| = {worst:.3e} of {big:.3e}");
    assert!(worst < 1e-6 * big);
}

/// The axisymmetric family under flow: with 8
/// axisymmetric modes their breathing frequencies crowd at the ring frequency
/// (2757 Hz) and piston theory couples them into a flutter of their own far
/// below the onset of n (measured: Hopf at p∞ = 0.0545 psi vs 1.301 for n = 23;
/// the quick Donnell Galerkin of the issue: 0.04 psi). Modal damping ζ = 0.002
/// (`NonlinearOptions::damping_ratio`) moves it to 1.50 psi. Measured values
/// checked to 5 %.
#[test]
fn many_axisymmetric_modes_flutter_on_their_own() {
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, 20).unwrap();
    let sys = StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, 23)
        .unwrap();
    let flow = Flow::classical(3.0, 8400.0);
    let p = Prestress::new(0.5, 0.0);
    let hopf = |zeta: f64| {
        let opts = NonlinearOptions {
            basis: BasisSpec {
                axial_modes: 8,
                companion: false,
                axisymmetric_modes: Some(8),
                ..Default::default()
            },
            structure: StructureOptions::donnell(),
            damping_ratio: zeta,
            ..Default::default()
        };
        let m = NonlinearModalSystem::new(&sys, p, &flow, NonlinearModel::Coupled, &opts).unwrap();
        m.hopf_point(4.0, 1e-6).unwrap()
    };
    let onset = linear_onset(
        &sys,
        p,
        &flow,
        &FlutterOptions {
            modes: 8,
            ..Default::default()
        },
    )
    .unwrap();
    let (p0, w0) = hopf(0.0);
    let (p1, w1) = hopf(0.002);
    let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
    println!(
        "n = 23 onset {onset:.4}; axisymmetric Hopf {p0:.4} ({:.1} Hz), with ζ = 0.002: {p1:.4} ({:.1} Hz)",
        hz(w0),
        hz(w1)
    );
    assert!((p0 / 0.0545 - 1.0).abs() < 0.05 && (hz(w0) / 2757.8 - 1.0).abs() < 0.01);
    assert!(p0 < 0.1 * onset);
    assert!((p1 / 1.499 - 1.0).abs() < 0.05);
}
