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
use shellflutter::nonlinear::orbits::continuation::orbit_with_amplitude_near;
use shellflutter::nonlinear::orbits::continuation::{
    ContinuationOptions, HopfType, continue_branch, hopf_point, periodic_orbit,
};
use shellflutter::nonlinear::orbits::fourier::FourierSeries;
use shellflutter::nonlinear::orbits::harmonic_balance::{
    self as hb, Closure, HarmonicBalanceOptions, HbGuess,
};
use shellflutter::nonlinear::orbits::periodic::{
    PeriodicOrbit, PeriodicSystem, Scales, floquet_multipliers,
};
use shellflutter::nonlinear::waves::bifurcation::BifurcationKind;
use shellflutter::nonlinear::waves::imperfect::{
    ImperfectBranch, OrbitSpace, imperfect_branches, imperfect_branches_in, lowest_stable_imperfect,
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
/// in the whole basis ([`OrbitSpace::Whole`]), and the same on the kept
/// reflections' fixed subspaces (the default): the same orbits to 1e-10 in
/// p∞ and 1e-9 in A/h (two Newton solutions of one orbit at the harmonic
/// balance's 1e-12), largest multipliers to 1e-7 (two monodromies:
/// interpolated on the last Newton pass and on the converged series), the
/// same verdicts and bifurcations (p∞ to 1e-8: the bracketing's 1e-9 in
/// q_lead). Asserted of the whole basis: two branches born at the two Hopf points of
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
/// amplitude, at a located torus (a complex pair through |μ| = 1 within
/// 1e-6, between the last stable and the first unstable orbit).
#[test]
fn both_split_hopf_points_have_their_branch() {
    let sys = structural(40);
    let shell = shell_with(&sys, vec![(2 * N, Trig::Cos, 0.02)]);
    let opts = ContinuationOptions {
        orbits: 10,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let branches =
        imperfect_branches_in(&shell, P_MAX, 2, 1e-10, &opts, OrbitSpace::Whole).unwrap();
    let t_whole = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let reduced = imperfect_branches(&shell, P_MAX, 2, 1e-10, &opts).unwrap();
    println!(
        "two branches of {} orbits in {t_whole:.2} s (whole basis), {:.2} s (on the subspaces)",
        opts.orbits,
        t.elapsed().as_secs_f64()
    );
    // The same orbits and verdicts on the kept reflections' subspaces.
    let (mut dp, mut da, mut dm, mut dq) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (b, r) in branches.iter().zip(&reduced) {
        assert!(b.subspace.is_none() && r.subspace.is_some());
        assert_eq!((b.lead, b.orbits.len()), (r.lead, r.orbits.len()));
        for (x, y) in b.orbits.iter().zip(&r.orbits) {
            dp = dp.max((x.p_inf / y.p_inf - 1.0).abs());
            da = da.max((x.amplitude / y.amplitude - 1.0).abs());
            dm = dm.max((x.floquet_max - y.floquet_max).abs());
            assert_eq!(x.stable, y.stable);
        }
        assert_eq!(b.bifurcations.len(), r.bifurcations.len());
        for (x, y) in b.bifurcations.iter().zip(&r.bifurcations) {
            assert_eq!(x.kind, y.kind);
            dq = dq.max((x.p_inf / y.p_inf - 1.0).abs());
        }
    }
    println!(
        "whole basis against subspaces: p {dp:.1e}, A/h {da:.1e}, |μ|max {dm:.1e}, bifurcation p {dq:.1e}"
    );
    assert!(dp < 1e-10 && da < 1e-9 && dm < 1e-7 && dq < 1e-8);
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
    for (i, b) in branches.iter().enumerate() {
        for f in &b.bifurcations {
            println!(
                "branch {i}: {} between orbits {} and {}: p {:.8}, A/h {:.6}, {:.4} Hz, μ = {:.9} {:+.3e}i (|μ| {:.9})",
                f.kind.as_str(),
                f.orbit,
                f.orbit + 1,
                f.p_inf,
                f.amplitude,
                f.freq_hz,
                f.multiplier.re,
                f.multiplier.im,
                f.multiplier.norm()
            );
        }
        for note in &b.notes {
            println!("branch {i}: {note}");
        }
    }
    // The stable stretch of the first branch ends at a located torus
    // (a complex pair through |μ| = 1, to the bracketing's tolerance).
    let torus = first
        .bifurcations
        .iter()
        .find(|f| f.kind == BifurcationKind::Torus && f.orbit + 1 == lost)
        .expect("a torus where the first branch loses stability");
    assert!((torus.multiplier.norm() - 1.0).abs() < 1e-6);
    assert!(torus.p_inf > first.orbits[lost - 1].p_inf && torus.p_inf < o.p_inf);
    let lowest = lowest_stable_imperfect(&branches).unwrap();
    println!("lowest stable: {lowest:?}");
    assert_eq!(
        (lowest.branch, lowest.p_inf, lowest.amplitude),
        (0, first.p_c, 0.0)
    );
}

/// The shell's field at p∞ as a closure.
fn field(s: &ImperfectShell, p: f64) -> impl Fn(&[f64], &mut [f64]) + '_ {
    move |y: &[f64], dy: &mut [f64]| s.vector_field(p, y, dy)
}

/// `|f(g y) − g f(y)|∞ / |f(y)|∞` at a random state (g on q and q̇ alike).
fn equivariance_defect(
    f: impl Fn(&[f64], &mut [f64]),
    f_image: impl Fn(&[f64], &mut [f64]),
    g: impl Fn(&[f64]) -> Vec<f64>,
    y: &[f64],
) -> f64 {
    let m = y.len();
    let (mut a, mut b) = (vec![0.0; m], vec![0.0; m]);
    f(&g(y), &mut a);
    f_image(y, &mut b);
    let gb = g(&b);
    let mut fy = vec![0.0; m];
    f(y, &mut fy);
    a.iter()
        .zip(&gb)
        .map(|(u, v)| (u - v).abs())
        .fold(0.0, f64::max)
        / max_abs(&fy)
}

/// Equivariance under what the imperfection leaves of O(2) (module docs of
/// waves::imperfect; Golubitsky, Stewart & Schaeffer vol. II ch. XVII): the
/// imperfect shell's field at a random state, with pressure and flow, to
/// 1e-12 of ‖f‖ (the perfect shell's test's tolerance: the θ integrals and
/// the piston quadrature in θ are exact for these trigonometric
/// polynomials). w₀ = A cos 2nθ (with an axisymmetric shape, which keeps
/// all of O(2)): κ (θ → −θ) and R(π/n) (2π/k) kept; R(π/2n) (π/k) maps the
/// field of A to the field of −A, to round-off, and the field of A to
/// another one by O(A) (measured, asserted above 1e-6). w₀ = A sin 2nθ: the
/// reflection θ → π/2n − θ kept, κ broken. The field about the static
/// equilibrium (the periodic system's) keeps κ too (q_s is κ-even). Since
/// the map of a kept symmetry takes solutions to solutions, it takes
/// periodic orbits to periodic orbits: the branches' orbits lie on the fixed
/// subspaces (`both_split_hopf_points_have_their_branch`).
#[test]
fn the_field_keeps_what_the_imperfection_leaves_of_o2() {
    let sys = structural(40);
    let (a, p) = (0.04, 0.6);
    let cos = shell_with(&sys, vec![(2 * N, Trig::Cos, a), (0, Trig::Cos, 0.02)]);
    let minus = shell_with(&sys, vec![(2 * N, Trig::Cos, -a), (0, Trig::Cos, 0.02)]);
    let sin = shell_with(&sys, vec![(2 * N, Trig::Sin, a)]);
    let act = O2Action::of_system(&cos.system);
    let n = cos.system.basis_size();
    let h = cos.system.h;
    let omega = cos.system.basis[cos.system.lead].omega2.sqrt();
    let y = state(n, h, omega, 1.1);
    let k = (2 * N) as f64;
    let kappa = |z: &[f64]| act.reflect(z);
    let act = &act;
    let turn = |phi: f64| move |z: &[f64]| act.rotate(phi, z);
    let mirror = |z: &[f64]| act.rotate(PI / k, &act.reflect(z));
    let kept = [
        (
            "cos 2nθ, κ",
            equivariance_defect(field(&cos, p), field(&cos, p), kappa, &y),
        ),
        (
            "cos 2nθ, R(2π/k)",
            equivariance_defect(field(&cos, p), field(&cos, p), turn(2.0 * PI / k), &y),
        ),
        (
            "cos 2nθ, R(π/k) onto −A",
            equivariance_defect(field(&cos, p), field(&minus, p), turn(PI / k), &y),
        ),
        (
            "sin 2nθ, θ → π/k − θ",
            equivariance_defect(field(&sin, p), field(&sin, p), mirror, &y),
        ),
    ];
    let broken = [
        (
            "cos 2nθ, R(π/k)",
            equivariance_defect(field(&cos, p), field(&cos, p), turn(PI / k), &y),
        ),
        (
            "sin 2nθ, κ",
            equivariance_defect(field(&sin, p), field(&sin, p), kappa, &y),
        ),
    ];
    for (what, d) in &kept {
        println!("kept   {what}: {d:.2e}");
        assert!(*d < 1e-12, "{what}: {d:e}");
    }
    for (what, d) in &broken {
        println!("broken {what}: {d:.2e}");
        assert!(*d > 1e-6, "{what}: {d:e}");
    }
    // About the static equilibrium (q_s κ-even): the periodic system too.
    let osc = ImperfectOscillation::new(&cos);
    let ys = osc.static_state(p).unwrap();
    assert_eq!(kappa(&ys), ys);
    let of = |x: &[f64], dx: &mut [f64]| osc.vector_field(p, x, dx);
    let d = equivariance_defect(of, of, kappa, &y);
    println!("kept   about q_s, κ: {d:.2e}");
    assert!(d < 1e-12);
}

fn nearest(orbits: &[PeriodicOrbit], a: f64) -> &PeriodicOrbit {
    orbits
        .iter()
        .min_by(|x, y| (x.amplitude - a).abs().total_cmp(&(y.amplitude - a).abs()))
        .unwrap()
}

/// The harmonic balance's orbit at fixed p∞ from `near` (its series).
fn orbit_at_p<S: PeriodicSystem>(
    s: &S,
    near: &PeriodicOrbit,
    p_c: f64,
    omega: f64,
    p: f64,
) -> PeriodicOrbit {
    let guess = HbGuess {
        series: near.series.clone().unwrap(),
        period: near.period,
        p_inf: p,
    };
    let o = HarmonicBalanceOptions::default();
    hb::solve(
        s,
        &Scales::of_hopf(s, p_c, omega),
        guess,
        Closure::FixedP(p),
        &o,
    )
    .unwrap()
    .unwrap()
}

/// Continuity at A₀ → 0 (the check): at A₀/h = 1e-3, 1e-2, 5e-2 of
/// a cos 2nθ shape, the two Hopf points, the p∞ and frequency of each
/// branch's orbit of amplitude a = 0.1 h and the amplitude at the perfect
/// orbit's p∞, against the perfect shell's standing wave in the same basis
/// (its reflection-fixed subspace, the perfect code). R(π/2n) maps the model
/// of A to that of −A and the cos-led branch to the sin-led one (the field
/// test), so of each quantity the difference (cos − sin) is odd in A and the
/// mean even: the split is c₁A + c₃A³, the mean's offset c₂A² + c₄A⁴.
/// Asserted: the split's ratios between the amplitudes 10 and 5 within 1 %
/// and 2 % (the A³ term, relative (c₃/c₁)A²), the mean offset's 100 and 25
/// within 3 % and 6 % (the A⁴ term; measured 10.0000, 4.9999, 99.998,
/// 24.999 for the Hopf points), the amplitude at the perfect p∞ from 1e-3 to
/// 1e-2 only (below), and the lowest stable cycle (the first Hopf point,
/// supercritical) tending to the perfect p_c like A (ratios within 5 % of
/// 10 and 20 % of 5: it is mean − |split|/2, the mean's A² included).
#[test]
fn orbits_tend_to_the_perfect_standing_wave_as_the_amplitude_vanishes() {
    let sys = structural(40);
    let zero = shell_with(&sys, vec![(2 * N, Trig::Cos, 0.0)]);
    let perfect = &zero.system;
    let act = O2Action::of_system(perfect);
    let sub = FixedSubspace::reflection_fixed(perfect, &act).unwrap();
    let (pc, w) = hopf_point(&sub, P_MAX, 1e-10).unwrap();
    let opts = ContinuationOptions {
        orbits: 5,
        ..Default::default()
    };
    let a = 0.1;
    let sw = continue_branch(&sub, pc, w, &opts).unwrap();
    let sw_a = orbit_with_amplitude_near(&sub, nearest(&sw, a), a, pc, w, &opts).unwrap();
    println!(
        "perfect: Hopf {pc:.10}, standing wave at A/h = {a}: p {:.10} f {:.8} Hz",
        sw_a.p_inf,
        sw_a.freq_hz()
    );
    // Per amplitude: [Hopf p, orbit p at a, orbit Hz at a, A/h at the perfect p] for (cos, sin).
    let mut rows = Vec::new();
    for amp in [1e-3, 1e-2, 5e-2] {
        let shell = shell_with(&sys, vec![(2 * N, Trig::Cos, amp)]);
        let branches = imperfect_branches(&shell, P_MAX, 2, 1e-10, &opts).unwrap();
        let mut by_trig = [[0.0; 4]; 2];
        for b in &branches {
            let osc = ImperfectOscillation::new(&shell).with_lead(b.lead);
            let near = nearest(&b.orbits, a);
            let o = orbit_with_amplitude_near(&osc, near, a, b.p_c, b.omega, &opts).unwrap();
            let at_p = orbit_at_p(&osc, &o, b.p_c, b.omega, sw_a.p_inf);
            let k = (shell.system.basis[b.lead].trig == Trig::Sin) as usize;
            by_trig[k] = [
                b.p_c / pc - 1.0,
                o.p_inf / sw_a.p_inf - 1.0,
                o.freq_hz() / sw_a.freq_hz() - 1.0,
                at_p.amplitude / a - 1.0,
            ];
        }
        let lowest = lowest_stable_imperfect(&branches).unwrap();
        println!(
            "A0/h = {amp}: relative to the perfect (cos-led, sin-led): Hopf {:+.4e} {:+.4e}; at A/h = {a}: p {:+.4e} {:+.4e}, f {:+.4e} {:+.4e}; A/h at the perfect p {:+.4e} {:+.4e}; lowest stable p {:+.4e} (branch {}, A/h {})",
            by_trig[0][0],
            by_trig[1][0],
            by_trig[0][1],
            by_trig[1][1],
            by_trig[0][2],
            by_trig[1][2],
            by_trig[0][3],
            by_trig[1][3],
            lowest.p_inf / pc - 1.0,
            lowest.branch,
            lowest.amplitude
        );
        rows.push((amp, by_trig, lowest.p_inf / pc - 1.0));
    }
    let names = ["Hopf p", "p at a", "Hz at a", "A/h at p"];
    for (q, name) in names.iter().enumerate() {
        let split: Vec<f64> = rows.iter().map(|r| r.1[0][q] - r.1[1][q]).collect();
        let mean: Vec<f64> = rows.iter().map(|r| 0.5 * (r.1[0][q] + r.1[1][q])).collect();
        let (s1, s2) = (split[1] / split[0], split[2] / split[1]);
        let (m1, m2) = (mean[1] / mean[0], mean[2] / mean[1]);
        println!(
            "{name}: split {:.4e} {:.4e} {:.4e} (ratios {s1:.4}, {s2:.4}); mean {:.4e} {:.4e} {:.4e} (ratios {m1:.3}, {m2:.3})",
            split[0], split[1], split[2], mean[0], mean[1], mean[2]
        );
        assert!((s1 / 10.0 - 1.0).abs() < 1e-2, "{name} split");
        assert!((m1 / 100.0 - 1.0).abs() < 3e-2, "{name} mean");
        // A/h at a fixed p∞ is ill-conditioned there (A ∝ √(p − p_c) and the
        // Hopf shift at 5e-2, 1.1 % of p_c, is most of p − p_c = 1.26 %):
        // from 1e-2 to 5e-2 only the others are in their asymptotic range.
        if q < 3 {
            assert!((s2 / 5.0 - 1.0).abs() < 2e-2, "{name} split");
            assert!((m2 / 25.0 - 1.0).abs() < 6e-2, "{name} mean");
        }
    }
    let low: Vec<f64> = rows.iter().map(|r| r.2).collect();
    println!(
        "lowest stable p/p_c − 1: {low:?}, ratios {:.4} {:.4}",
        low[1] / low[0],
        low[2] / low[1]
    );
    assert!(low.iter().all(|d| *d < 0.0));
    assert!(
        (low[1] / low[0] / 10.0 - 1.0).abs() < 0.05 && (low[2] / low[1] / 5.0 - 1.0).abs() < 0.2
    );
}

/// One imperfect orbit against shooting (continuation.rs: Newton on the RK4
/// period map with its variational equations, an independent solver): the
/// stable orbit of the sin-led branch at A/h ≈ 0.086 and an unstable one of
/// the cos-led branch (A₀/h = 0.02), shot at fixed p∞ from the harmonic
/// balance's y(0) and T with K (the branch's monodromy steps) and 2K RK4
/// steps. Asserted: the period and amplitude converge to the harmonic
/// balance's at RK4's fourth order (the 2K error below 1/8 of the K error,
/// or both below 1e-12 relative), the state y(0) within 1e-7 h, and the
/// largest multiplier within 1e-7 of the harmonic balance's (interpolated
/// Jacobians, the same steps) with the same verdict.
#[test]
fn an_imperfect_orbit_against_shooting() {
    let sys = structural(40);
    let shell = shell_with(&sys, vec![(2 * N, Trig::Cos, 0.02)]);
    let opts = ContinuationOptions {
        orbits: 4,
        ..Default::default()
    };
    let branches = imperfect_branches(&shell, P_MAX, 2, 1e-10, &opts).unwrap();
    for (b, k) in [(&branches[0], 2), (&branches[1], 3)] {
        let osc = ImperfectOscillation::new(&shell).with_lead(b.lead);
        let o = &b.orbits[k];
        let steps = Scales::of_hopf(&osc, b.p_c, b.omega).steps;
        let shoot = |k: usize| periodic_orbit(&osc, o.p_inf, &o.y0, o.period, k, &opts).unwrap();
        let (s1, s2) = (shoot(steps), shoot(2 * steps));
        let rel = |x: f64, y: f64| (x / y - 1.0).abs();
        let (t1, t2) = (rel(s1.period, o.period), rel(s2.period, o.period));
        let (a1, a2) = (
            rel(s1.amplitude, o.amplitude),
            rel(s2.amplitude, o.amplitude),
        );
        let h = osc.length_scale();
        let dy = s2
            .y0
            .iter()
            .zip(&o.y0)
            .take(osc.coordinates())
            .map(|(u, v)| (u - v).abs())
            .fold(0.0, f64::max)
            / h;
        println!(
            "p {:.8}, A/h {:.6}: period {t1:.2e} ({steps} steps), {t2:.2e} (2×); amplitude {a1:.2e}, {a2:.2e}; \
             y(0) {dy:.2e} h; |μ|max HB {:.9}, shooting {:.9} / {:.9}",
            o.p_inf, o.amplitude, o.floquet_max, s1.floquet_max, s2.floquet_max
        );
        assert!(t2 < t1 / 8.0 || t1 < 1e-12);
        assert!(a2 < a1 / 8.0 || a1 < 1e-12);
        assert!(dy < 1e-7);
        assert!((s1.floquet_max - o.floquet_max).abs() < 1e-7);
        assert_eq!(s1.stable, o.stable);
    }
    assert!(branches[0].orbits[2].stable && !branches[1].orbits[3].stable);
}

/// RK4 of the shell's own field (`ImperfectShell::vector_field`, the state
/// y = q_s + x: not the periodic system's) from `y0` at p∞ for `periods`
/// periods of `steps` steps; at each maximum of q_lead (q̇_lead from + to −,
/// the state linearly interpolated in the step): the distance
/// `max_i |y_i − y_ref,i|` (q in h, q̇ in ω h) to the orbit's state there
/// (`y_ref`: its y(0), a maximum of q_lead by the phase condition), and the
/// distance `max_{i ∈ off} |q_i| / h` from the orbit's fixed subspace.
#[allow(clippy::too_many_arguments)]
fn distances_at_maxima(
    shell: &ImperfectShell,
    lead: usize,
    p: f64,
    y0: &[f64],
    y_ref: &[f64],
    off: &[usize],
    period: f64,
    steps: usize,
    periods: usize,
) -> Vec<(f64, f64)> {
    let n = shell.system.basis_size();
    let (h, w) = (shell.system.h, 2.0 * PI / period);
    let dt = period / steps as f64;
    let mut rk = shellflutter::nonlinear::orbits::rk4::Rk4::new(2 * n);
    let mut f = |y: &[f64], dy: &mut [f64]| shell.vector_field(p, y, dy);
    let mut y = y0.to_vec();
    let mut out = Vec::new();
    for _ in 0..periods * steps {
        let prev = y.clone();
        rk.step(&mut f, &mut y, dt);
        let (v0, v1) = (prev[n + lead], y[n + lead]);
        if v0 > 0.0 && v1 <= 0.0 {
            let s = v0 / (v0 - v1);
            let at: Vec<f64> = (0..2 * n).map(|i| prev[i] + s * (y[i] - prev[i])).collect();
            let d = (0..2 * n)
                .map(|i| (at[i] - y_ref[i]).abs() / if i < n { h } else { w * h })
                .fold(0.0, f64::max);
            let o = off.iter().map(|&i| at[i].abs() / h).fold(0.0, f64::max);
            out.push((d, o));
        }
    }
    out
}

/// The monodromy's block on the coordinates `off` (and their velocities):
/// its leading multiplier and the real part of its eigenvector as a state
/// perturbation of 2N entries, max |q_i| = `size`.
fn leading_off_block(m: &faer::Mat<f64>, n: usize, off: &[usize], size: f64) -> (f64, Vec<f64>) {
    let idx: Vec<usize> = off
        .iter()
        .copied()
        .chain(off.iter().map(|i| n + i))
        .collect();
    let blk = faer::Mat::<f64>::from_fn(idx.len(), idx.len(), |r, c| m[(idx[r], idx[c])]);
    let evd = blk.eigen().unwrap();
    let ev = evd.S().column_vector();
    let k = (0..idx.len())
        .max_by(|&a, &b| ev[a].norm().total_cmp(&ev[b].norm()))
        .unwrap();
    let u = evd.U();
    let mut v = vec![0.0; 2 * n];
    for (r, &i) in idx.iter().enumerate() {
        v[i] = u[(r, k)].re;
    }
    let big = off.iter().map(|&i| v[i].abs()).fold(0.0, f64::max);
    v.iter_mut().for_each(|x| *x *= size / big);
    (ev[k].norm(), v)
}

/// The time-simulation witness of the lowest stable cycle (the issue's
/// check, as the perfect shell's `nonlinear_waves_witness`): A₀/h = 0.02 of
/// cos 2nθ, where the lowest stable cycle is the sin-led branch from the
/// first Hopf point. RK4 of the shell's own field (not the periodic system
/// the orbits were found on) for 2000 periods at the branch's monodromy
/// steps, from the orbit's state disturbed by 1e-3 h along the leading
/// Floquet vector of the block off its fixed subspace (the coordinates its
/// reflection reverses: the field keeps the subspace, so the monodromy is
/// block diagonal and that block decides the verdict). Asserted: at the
/// stable orbit (A/h 0.086; leading off-block |μ| 0.99992, a complex pair)
/// the distance from the subspace at the lead's maxima shrinks (last 100
/// maxima below the first) and the state stays within the disturbance of
/// the orbit (measured 0.625 of the first: the pair turns the disturbance
/// by 0.59 rad over the run, between the real and imaginary parts of its
/// vector, so |μ|¹⁹⁹⁹ = 0.855 is not its exact ratio); at the unstable
/// cos-led orbit of the same size (a real multiplier 1.00046 off κ's
/// subspace) it grows as that multiplier says, μ²⁰⁰⁰ = 2.4905, within 1 %
/// (measured 2.4898; the disturbance's own nonlinearity is 1 % of the orbit). RK4's own orbit is 1e-11 h from
/// the harmonic balance's (the shooting test), far below the disturbance.
/// Ignored (2 × 55 s): `cargo test --release --test nonlinear_imperfect_orbits -- --ignored --nocapture`.
#[test]
#[ignore]
fn time_simulation_stays_on_the_stable_orbit_and_leaves_the_unstable_one() {
    let sys = structural(40);
    let shell = shell_with(&sys, vec![(2 * N, Trig::Cos, 0.02)]);
    let opts = ContinuationOptions {
        orbits: 4,
        ..Default::default()
    };
    let branches = imperfect_branches(&shell, P_MAX, 2, 1e-10, &opts).unwrap();
    let act = O2Action::of_system(&shell.system);
    let n = shell.system.basis_size();
    let h = shell.system.h;
    let periods = 2000;
    for (b, k, stable) in [(&branches[0], 2, true), (&branches[1], 2, false)] {
        let osc = ImperfectOscillation::new(&shell).with_lead(b.lead);
        let o = &b.orbits[k];
        assert_eq!(o.stable, stable);
        let cos_led = shell.system.basis[b.lead].trig == Trig::Cos;
        let off: Vec<usize> = (0..n)
            .filter(|&i| {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                branch_reflection(&act, cos_led, &e)[i] < 0.0
            })
            .collect();
        let (mu, v) = leading_off_block(&o.monodromy.as_ref().unwrap().1, n, &off, 1e-3 * h);
        let y_ref = osc.absolute(o.p_inf, &o.y0);
        let y0: Vec<f64> = y_ref.iter().zip(&v).map(|(a, b)| a + b).collect();
        let steps = Scales::of_hopf(&osc, b.p_c, b.omega).steps;
        let t = std::time::Instant::now();
        let d = distances_at_maxima(
            &shell, b.lead, o.p_inf, &y0, &y_ref, &off, o.period, steps, periods,
        );
        let last =
            |f: fn(&(f64, f64)) -> f64| d[d.len() - 100..].iter().map(f).fold(0.0f64, f64::max);
        let (to_orbit, to_sub) = (last(|x| x.0), last(|x| x.1));
        let end = d[d.len() - 1].1 / d[0].1;
        let predicted = mu.powi(d.len() as i32 - 1);
        println!(
            "p {:.6}, A/h {:.4}, |μ|max {:.6}, off-block |μ| {mu:.6}: {} maxima in {:.1} s; to the orbit {:.3e} \
             first, {:.3e} last 100; off the subspace {:.3e} first, {:.3e} last 100, last/first {end:.4} \
             (μ^{} = {predicted:.4})",
            o.p_inf,
            o.amplitude,
            o.floquet_max,
            d.len(),
            t.elapsed().as_secs_f64(),
            d[0].0,
            to_orbit,
            d[0].1,
            to_sub,
            d.len() - 1
        );
        assert!(d.len() + 10 >= periods);
        if stable {
            assert!(to_sub < d[0].1 && to_orbit < 2.0 * d[0].0);
        } else {
            assert!((end / predicted - 1.0).abs() < 0.01);
        }
    }
}

/// The cost target: an imperfect boundary job (both branches in the
/// whole basis, their bifurcations) against the perfect shell's (the
/// standing wave on its subspace with its full-basis multipliers and
/// bifurcations, the travelling wave with its), the same basis (not
/// condensed: the imperfection refuses it) and orbit budget, interleaved
/// three times, the medians compared. Asserted: at most 2×. **Not met
/// today**: this test fails, at 2.6–2.7× (0.380 s against 0.145 s at load
/// ~3; 3.5× before the branches were solved on the kept reflections'
/// subspaces). The imperfect job has two standing-wave branches and their
/// bifurcations where the perfect one has one and a travelling wave of
/// relative equilibria (cheap); the monodromies (752 RK4 steps a period,
/// set by the uncondensed axisymmetric modes) are most of each branch.
/// Ignored (timing): `cargo test --release --test nonlinear_imperfect_orbits cost -- --ignored --nocapture`.
#[test]
#[ignore = "timing target, not met today: fails at 2.6x (docs/imperfections.md)"]
fn imperfect_boundary_costs_at_most_twice_the_perfect_one() {
    use shellflutter::nonlinear::waves::branches::{standing_in_full_basis, travelling_branch};
    let sys = structural(40);
    let zero = shell_with(&sys, vec![(2 * N, Trig::Cos, 0.0)]);
    let shell = shell_with(&sys, vec![(2 * N, Trig::Cos, 0.02)]);
    let opts = ContinuationOptions {
        orbits: 10,
        ..Default::default()
    };
    let perfect = &zero.system;
    let act = O2Action::of_system(perfect);
    let (mut tp, mut ti) = (Vec::new(), Vec::new());
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let sub = FixedSubspace::reflection_fixed(perfect, &act).unwrap();
        let (pc, w) = hopf_point(&sub, P_MAX, 1e-10).unwrap();
        let sw = continue_branch(&sub, pc, w, &opts).unwrap();
        let st = standing_in_full_basis(perfect, &sub, &sw, &[], pc, w, &opts).unwrap();
        let tw = travelling_branch(perfect, &act, pc, w, &opts).unwrap();
        tp.push(t.elapsed().as_secs_f64());
        assert_eq!(st.stability.len(), sw.len());
        assert!(!tw.waves.is_empty());
        let t = std::time::Instant::now();
        let b = imperfect_branches(&shell, P_MAX, 2, 1e-10, &opts).unwrap();
        ti.push(t.elapsed().as_secs_f64());
        assert_eq!(b.len(), 2);
    }
    tp.sort_by(f64::total_cmp);
    ti.sort_by(f64::total_cmp);
    println!(
        "perfect boundary job {:.3} s, imperfect {:.3} s (medians of 3): ratio {:.2}",
        tp[1],
        ti[1],
        ti[1] / tp[1]
    );
    assert!(ti[1] <= 2.0 * tp[1]);
}
