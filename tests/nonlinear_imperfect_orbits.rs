//! Periodic orbits of the imperfect shell: `ImperfectOscillation`
//! (src/nonlinear/model/imperfection.rs) and the branches of
//! src/nonlinear/waves/imperfect.rs.
//!
//! Case: the seed shell on 40 elements, n = 23, pm = 0.5 psi, Mach 3,
//! Donnell with relaxed in-plane fields, 2 radial modes of each of cos nθ,
//! sin nθ, cos 2nθ, sin 2nθ and 3 axisymmetric (not condensed: the
//! imperfection refuses the condensed family), the shape cos 2nθ (the one
//! that splits the pair at first order) unless a test says otherwise.

use shellflutter::nonlinear::model::imperfection::{
    ImperfectOscillation, ImperfectShell, Imperfection, ImperfectionShape,
};
use shellflutter::nonlinear::orbits::continuation::{
    ContinuationOptions, HopfType, continue_branch, hopf_point, periodic_orbit,
};
use shellflutter::nonlinear::orbits::fourier::FourierSeries;
use shellflutter::nonlinear::orbits::periodic::{PeriodicSystem, floquet_multipliers};
use shellflutter::nonlinear::waves::imperfect::{
    ImperfectBranch, imperfect_branches, lowest_stable_imperfect,
};
use shellflutter::nonlinear::waves::symmetry::{FixedSubspace, O2Action};
use shellflutter::nonlinear::{BasisSpec, NonlinearOptions, StructureOptions, Trig};
use shellflutter::samples::{seed_flow, seed_shell};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};
use std::f64::consts::PI;

const N: usize = 23;
const P_MAX: f64 = 2.0;

fn structural(elements: usize) -> StructuralSystem {
    let shell = seed_shell();
    let mesh = Mesh::uniform(shell.length, elements).unwrap();
    StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, N).unwrap()
}

fn options() -> NonlinearOptions {
    NonlinearOptions {
        basis: BasisSpec {
            axial_modes: 2,
            companion: true,
            double_companion: true,
            axisymmetric_modes: Some(3),
            ..Default::default()
        },
        structure: StructureOptions {
            inplane_harmonics: [true; 5],
            ..StructureOptions::donnell()
        },
        ..Default::default()
    }
}

fn shell_with(sys: &StructuralSystem, shapes: Vec<(usize, Trig, f64)>) -> ImperfectShell {
    let shapes = shapes
        .into_iter()
        .map(|(n, trig, amplitude)| ImperfectionShape {
            n,
            trig,
            axial: 0,
            amplitude,
        })
        .collect();
    ImperfectShell::new(
        sys,
        Prestress::new(0.5, 0.0),
        &seed_flow(),
        &options(),
        &Imperfection { shapes },
    )
    .unwrap()
}

/// A state of about 0.1 h, velocities at the lead's ω.
fn state(n: usize, h: f64, omega: f64, seed: f64) -> Vec<f64> {
    (0..2 * n)
        .map(|i| {
            let v = 0.1 * h * (seed + 0.37 * i as f64).sin();
            if i < n { v } else { omega * v }
        })
        .collect()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// The displacement field about the static equilibrium: zero at x = 0, its
/// Jacobian against central differences in x and its `∂f̃/∂p` (which moves
/// y_s with p) against central differences in p (truncation and the static
/// solves' 1e-13 h: 1e-6 of the largest entry). Shapes of the lead's
/// family, 2n and 0, so that q_s has a lead component.
#[test]
fn oscillation_about_the_static_equilibrium_has_exact_derivatives() {
    let sys = structural(40);
    let shell = shell_with(
        &sys,
        vec![
            (2 * N, Trig::Cos, 0.04),
            (N, Trig::Cos, 0.03),
            (0, Trig::Cos, 0.02),
        ],
    );
    let osc = ImperfectOscillation::new(&shell);
    let (n, h) = (osc.coordinates(), osc.length_scale());
    let p = 0.6;
    let ys = osc.static_state(p).unwrap();
    let omega = shell.system.basis[shell.system.lead].omega2.sqrt();
    println!(
        "q_s/h at p = {p}: lead {:.4e}, max {:.4e}",
        ys[shell.system.lead] / h,
        max_abs(&ys[..n]) / h
    );
    assert!(ys[shell.system.lead].abs() > 1e-3 * h);
    let mut f0 = vec![0.0; 2 * n];
    osc.vector_field(p, &vec![0.0; 2 * n], &mut f0);
    let rest = (0..n)
        .map(|i| (f0[n + i] / shell.system.basis[i].omega2).abs())
        .fold(0.0, f64::max)
        / h;
    println!("x = 0: max |q̈_i| / ω_i² = {rest:.2e} h");
    assert!(rest < 1e-12);
    // The shell's field at y_s + x.
    let x = state(n, h, omega, 0.3);
    let (mut a, mut b) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
    osc.vector_field(p, &x, &mut a);
    let y: Vec<f64> = x.iter().zip(&ys).map(|(u, v)| u + v).collect();
    shell.vector_field(p, &y, &mut b);
    assert_eq!(a, b);
    let jac = osc.vector_field_jacobian(p, &x);
    let (mut worst, mut big) = (0.0f64, 0.0f64);
    for c in 0..2 * n {
        let eps = 1e-6 * if c < n { h } else { omega * h };
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[c] += eps;
        xm[c] -= eps;
        osc.vector_field(p, &xp, &mut a);
        osc.vector_field(p, &xm, &mut b);
        for r in 0..2 * n {
            worst = worst.max(((a[r] - b[r]) / (2.0 * eps) - jac[(r, c)]).abs());
            big = big.max(jac[(r, c)].abs());
        }
    }
    println!(
        "Jacobian against central differences: {:.2e} of its largest entry",
        worst / big
    );
    assert!(worst < 1e-6 * big);
    let mut f = vec![0.0; 2 * n];
    let mut dfdp = vec![0.0; 2 * n];
    osc.vector_field(p, &x, &mut f);
    osc.parameter_derivative(p, &x, &f, &mut dfdp);
    let mut from_linearization = vec![0.0; 2 * n];
    let mut g = vec![0.0; 2 * n];
    let jl = osc.linearization(p, &x, &mut g, Some(&mut from_linearization));
    assert_eq!(jl, jac);
    assert_eq!(g, f);
    let dp = 1e-5 * p;
    osc.vector_field(p + dp, &x, &mut a);
    osc.vector_field(p - dp, &x, &mut b);
    let fd: Vec<f64> = (0..2 * n).map(|r| (a[r] - b[r]) / (2.0 * dp)).collect();
    let err = (0..2 * n)
        .map(|r| (fd[r] - dfdp[r]).abs())
        .fold(0.0, f64::max);
    // Without the equilibrium's slope: what a fixed-y_s derivative would give.
    let mut frozen = vec![0.0; n];
    shell.acceleration_parameter_derivative(&y, &mut frozen);
    let slope = (0..n)
        .map(|r| (frozen[r] - dfdp[n + r]).abs())
        .fold(0.0, f64::max);
    println!(
        "∂f̃/∂p against central differences: {:.2e} of {:.3e} (the slope of y_s contributes {:.2e})",
        err / max_abs(&dfdp),
        max_abs(&dfdp),
        slope / max_abs(&dfdp)
    );
    assert!(err < 1e-6 * max_abs(&dfdp));
    assert!(slope > 1e-4 * max_abs(&dfdp));
    for r in 0..2 * n {
        assert!((from_linearization[r] - dfdp[r]).abs() <= 1e-12 * max_abs(&dfdp));
    }
}

/// With every amplitude zero nothing is built: the oscillation is the
/// perfect modal system, and its standing-wave branch (the perfect shell's
/// code: the reflection-fixed subspace, Hopf point, continuation) is the
/// perfect system's, orbit for orbit, bit for bit.
#[test]
fn zero_amplitude_orbits_are_the_perfect_shells_bit_for_bit() {
    let sys = structural(40);
    let shell = shell_with(&sys, vec![(2 * N, Trig::Cos, 0.0)]);
    assert!(shell.terms.is_none());
    let osc = ImperfectOscillation::new(&shell);
    let perfect = &shell.system;
    let act = O2Action::of_system(perfect);
    let sub_osc = FixedSubspace::reflection_fixed(&osc, &act).unwrap();
    let sub_perfect = FixedSubspace::reflection_fixed(perfect, &act).unwrap();
    let (pc, w) = hopf_point(&sub_perfect, P_MAX, 1e-10).unwrap();
    assert_eq!(hopf_point(&sub_osc, P_MAX, 1e-10).unwrap(), (pc, w));
    let opts = ContinuationOptions {
        orbits: 5,
        ..Default::default()
    };
    let a = continue_branch(&sub_osc, pc, w, &opts).unwrap();
    let b = continue_branch(&sub_perfect, pc, w, &opts).unwrap();
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x, y);
    }
    println!(
        "A0 = 0: Hopf {pc:.10} psi, {} orbits equal, last p {:.8} A/h {:.6}",
        a.len(),
        a[a.len() - 1].p_inf,
        a[a.len() - 1].amplitude
    );
    assert!(imperfect_branches(&shell, P_MAX, 2, 1e-10, &opts).is_err());
}

/// `R(π/n) κ` for the sin-led branch's subspace, `κ` for the cos-led one.
fn branch_reflection(act: &O2Action, cos_led: bool, z: &[f64]) -> Vec<f64> {
    if cos_led {
        act.reflect(z)
    } else {
        act.rotate(PI / N as f64, &act.reflect(z))
    }
}

/// The largest change of a series' coefficients under `g`, per harmonic
/// block, relative to the largest coefficient.
fn series_defect(series: &FourierSeries, g: impl Fn(&[f64]) -> Vec<f64>) -> f64 {
    let n = series.coordinates;
    let big = max_abs(&series.coef);
    (0..2 * series.harmonics + 1)
        .map(|b| {
            let block = &series.coef[b * n..(b + 1) * n];
            let image = g(block);
            block
                .iter()
                .zip(&image)
                .map(|(u, v)| (u - v).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
        / big
}

/// `x(τ + π)`: harmonic k times (−1)^k.
fn half_period_shift(series: &FourierSeries) -> FourierSeries {
    let n = series.coordinates;
    let mut out = series.clone();
    for b in 1..2 * series.harmonics + 1 {
        if b.div_ceil(2) % 2 == 1 {
            out.coef[b * n..(b + 1) * n]
                .iter_mut()
                .for_each(|v| *v = -*v);
        }
    }
    out
}

fn print_branch(shell: &ImperfectShell, b: &ImperfectBranch) {
    let m = &shell.system.basis[b.lead];
    println!(
        "Hopf {:.8} psi ({:.3} Hz), lead {} ({:?} {}θ), {}, end {}",
        b.p_c,
        b.omega / (2.0 * PI),
        b.lead,
        m.trig,
        m.n,
        b.hopf_type.as_str(),
        b.end.as_str()
    );
    for o in &b.orbits {
        println!(
            "  p {:.8} A/h {:.6} f {:.4} Hz |μ|max {:.7} {} H {}",
            o.p_inf,
            o.amplitude,
            o.freq_hz(),
            o.floquet_max,
            if o.stable { "stable" } else { "unstable" },
            o.harmonics
        );
    }
}

/// The branches of both split Hopf points of a cos 2nθ shape (A₀/h = 0.02),
/// in the whole basis. Asserted: two branches born at the two Hopf points of
/// `hopf_points`, one measured on the sin mode and one on the cos mode; each
/// orbit lies in the fixed subspace of the reflection that its Hopf
/// eigenvector has (κ for the cos one, θ → π/n − θ for the sin one: the two
/// standing waves pinned to the imperfection), to 1e-9 of its largest
/// coefficient (the harmonic balance's tolerance; it is not imposed), and is
/// mapped by R(π/n) to itself half a period on (the Z₂ every Hopf orbit of
/// the n-families has). The first branch is supercritical with a stable
/// first orbit, so the lowest stable cycle is its Hopf point; the orbits of
/// the second are unstable from the start (the first pair is already
/// unstable there), and the first branch loses stability at a finite
/// amplitude (the multipliers that cross are printed).
#[test]
fn both_split_hopf_points_have_their_branch() {
    let sys = structural(40);
    let shell = shell_with(&sys, vec![(2 * N, Trig::Cos, 0.02)]);
    let opts = ContinuationOptions {
        orbits: 10,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let branches = imperfect_branches(&shell, P_MAX, 2, 1e-10, &opts).unwrap();
    println!(
        "two branches of {} orbits in {:.2} s",
        opts.orbits,
        t.elapsed().as_secs_f64()
    );
    let hopf = shell.hopf_points(P_MAX, 2, 1e-10).unwrap();
    assert_eq!(branches.len(), 2);
    let act = O2Action::of_system(&shell.system);
    let mut trigs = Vec::new();
    for (b, h) in branches.iter().zip(&hopf) {
        print_branch(&shell, b);
        assert_eq!((b.p_c, b.omega), *h);
        assert_eq!(b.orbits.len(), opts.orbits);
        let trig = shell.system.basis[b.lead].trig;
        trigs.push(trig);
        let cos_led = trig == Trig::Cos;
        let (mut fixed, mut z2) = (0.0f64, 0.0f64);
        for o in &b.orbits {
            let se = o.series.as_ref().unwrap();
            fixed = fixed.max(series_defect(se, |z| branch_reflection(&act, cos_led, z)));
            let shifted = half_period_shift(se);
            let rotated = FourierSeries {
                coef: (0..2 * se.harmonics + 1)
                    .flat_map(|k| {
                        act.rotate(
                            PI / N as f64,
                            &se.coef[k * se.coordinates..(k + 1) * se.coordinates],
                        )
                    })
                    .collect(),
                ..se.clone()
            };
            let d = rotated
                .coef
                .iter()
                .zip(&shifted.coef)
                .map(|(u, v)| (u - v).abs())
                .fold(0.0, f64::max);
            z2 = z2.max(d / max_abs(&se.coef));
        }
        println!(
            "  fixed by {}: defect {fixed:.2e}; R(π/n) x(τ) = x(τ + π): defect {z2:.2e}",
            if cos_led { "κ" } else { "θ → π/n − θ" }
        );
        assert!(fixed < 1e-9 && z2 < 1e-9);
    }
    assert!(trigs.contains(&Trig::Cos) && trigs.contains(&Trig::Sin));
    let (first, second) = (&branches[0], &branches[1]);
    assert_eq!(first.hopf_type, HopfType::Supercritical);
    assert!(first.orbits[0].stable);
    assert!(second.orbits.iter().all(|o| !o.stable));
    let lost = first.orbits.iter().position(|o| !o.stable).unwrap();
    let o = &first.orbits[lost];
    let (steps, m) = o.monodromy.as_ref().unwrap();
    let mut mu = floquet_multipliers(m, o.period).unwrap();
    mu.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    println!(
        "first unstable orbit of branch 0: p {:.6}, A/h {:.4} ({steps} steps), |μ| largest: {:?}",
        o.p_inf,
        o.amplitude,
        mu.iter().take(4).map(|z| (z.re, z.im)).collect::<Vec<_>>()
    );
    let lowest = lowest_stable_imperfect(&branches).unwrap();
    println!("lowest stable: {lowest:?}");
    assert_eq!(
        (lowest.branch, lowest.p_inf, lowest.amplitude),
        (0, first.p_c, 0.0)
    );
}
