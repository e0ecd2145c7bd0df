//! The imperfect shell: `src/nonlinear/model/imperfection.rs`.
//!
//! Sources and tolerances (each test says which applies):
//! - Potential, in-plane fields locked: the perfect tensors plus the
//!   imperfection terms against the Donnell strain energy of the imperfect
//!   shell, `½∫∫(ε_L + B + ε_N)ᵀP(ε_L + B + ε_N) − ½∫∫ε_LᵀPε_L`,
//!   `B = 2ε_N(w, w₀)` (Amabili 2008, §1.3: w,x w₀,x; w,θ w₀,θ/R²;
//!   (w,x w₀,θ + w₀,x w,θ)/R), evaluated pointwise on an (x, θ) grid, coded
//!   here independently of the kernel's θ bookkeeping. Relaxed: the stiffness
//!   change against the Schur complement `A_qq − A_qp (κ + A_pp)⁻¹ A_pq` of
//!   the imperfection's quadratic form over (q, p), and the cubic against
//!   `U₃(q, P₁ q)`, both by the same pointwise quadrature. θ rule exact for
//!   the degree, the same Gauss x points: both sides integrate the same
//!   polynomial exactly, so 1e-10 relative.
//! - Forces and Jacobian: central differences of the potential and of the
//!   vector field (1e-6 of the largest entry: truncation ε² and round-off).
//! - A0 = 0: the perfect shell's vector field, Jacobian, eigenvalues and Hopf
//!   point, bit for bit (nothing is built).
//! - Symmetry: with a cos-only imperfection the model keeps the reflection
//!   θ → −θ (sin-family coordinates change sign): the stiffness change and
//!   the Jacobian at the static equilibrium have no entry between the two
//!   parities (exactly zero: the θ integrals vanish by the selection rule) and
//!   the equilibrium has no odd component; a sin imperfection breaks it.
//! - Rotation: the energy is invariant under the rotations that map w₀ to
//!   itself (any α for k₀ = 0; α = π/n for cos 2nθ), 1e-12 relative, and
//!   changes under one that does not.
//! - Frequency split of the (cos nθ, sin nθ) pair, derived from the θ
//!   integrals of the first-order term `∫∫ ε_L(φ_i)ᵀ P b_j`, whose θ factor is
//!   `∫ Θ_i Θ_j Θ₀ dθ` (harmonics n, n, k₀): nonzero only for k₀ = 0 and
//!   k₀ = 2n. k₀ = 0: equal for cos and sin (π each): a first-order shift,
//!   no split (O(2) kept). k₀ = 2n: ±π/2, opposite shifts: a split linear in
//!   A₀. k₀ = n: no first-order term; the split comes from second-order
//!   coupling through the 0 and 2n families and ∫∫bᵀPb: quadratic in A₀.
//!   Checked by the ratio split(2a)/split(a) (2 or 4 within 3 % at a ≤ 0.1,
//!   the next order is relative O(a) resp. O(a²)) and a split below 1e-9 of
//!   the frequency for k₀ = 0.

use shellflutter::nonlinear::model::imperfection::{
    ImperfectShell, Imperfection, ImperfectionShape,
};
use shellflutter::nonlinear::model::structure::{ModeFields, structure_fields};
use shellflutter::nonlinear::{
    BasisSpec, NonlinearModalSystem, NonlinearOptions, StructureOptions, Trig,
};
use shellflutter::samples::{seed_flow, seed_shell};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, Shell, StructuralSystem};
use std::f64::consts::PI;

const N: usize = 23;

fn system(shell: &Shell, elements: usize) -> StructuralSystem {
    let mesh = Mesh::uniform(shell.length, elements).unwrap();
    StructuralSystem::new(shell, Ends::both(EndCondition::SimplySupported), &mesh, N).unwrap()
}

/// 2 radial modes of each of cos nθ, sin nθ, cos 2nθ, sin 2nθ, 3 axisymmetric
/// (the small companion basis of the wave tests).
fn options(relaxed: bool) -> NonlinearOptions {
    NonlinearOptions {
        basis: BasisSpec {
            axial_modes: 2,
            companion: true,
            double_companion: true,
            axisymmetric_modes: Some(3),
            ..Default::default()
        },
        structure: StructureOptions {
            inplane_harmonics: [relaxed; 5],
            ..StructureOptions::donnell()
        },
        ..Default::default()
    }
}

fn shape(n: usize, trig: Trig, amplitude: f64) -> ImperfectionShape {
    ImperfectionShape {
        n,
        trig,
        axial: 0,
        amplitude,
    }
}

fn imperfect(
    sys: &StructuralSystem,
    prestress: Prestress,
    opts: &NonlinearOptions,
    shapes: Vec<ImperfectionShape>,
) -> ImperfectShell {
    ImperfectShell::new(sys, prestress, &seed_flow(), opts, &Imperfection { shapes }).unwrap()
}

/// `(ε_L, s)` of a field at Gauss point g and angle t, Donnell (u = U Θc,
/// v = V Θs, w = W Θc; Θc' = −k Θs, Θs' = k Θc), times `scale`.
fn at(f: &ModeFields, g: usize, t: f64, r: f64, scale: f64) -> ([f64; 3], [f64; 2]) {
    let k = f.harmonic as f64;
    let (c, sn) = match f.trig {
        Trig::Cos if f.harmonic == 0 => (1.0, 1.0),
        Trig::Cos => ((k * t).cos(), (k * t).sin()),
        Trig::Sin => ((k * t).sin(), -(k * t).cos()),
    };
    let raw = &f.raw[g];
    let (ux, vx, ww, wx) = (raw[1] * c, raw[3] * sn, raw[4] * c, raw[5] * c);
    let (u_t, v_t, w_t) = (-k * raw[0] * sn, k * raw[2] * c, -k * raw[4] * sn);
    (
        [scale * ux, scale * (v_t + ww) / r, scale * (u_t / r + vx)],
        [scale * wx, scale * w_t / r],
    )
}

/// The Donnell strain energy of the imperfect shell beyond the quadratic
/// `½∫∫ε_LᵀPε_L`, by brute force on the (x, θ) grid (in-plane fields locked).
fn energy_by_quadrature(
    weights: &[f64],
    dynamic: &[ModeFields],
    q: &[f64],
    w0: &[(usize, f64)],
    shell: &Shell,
) -> f64 {
    let (r, d, nu) = (shell.radius, shell.membrane_stiffness(), shell.nu);
    let kmax = dynamic.iter().map(|f| f.harmonic).max().unwrap();
    let nt = 6 * kmax + 8;
    let form = |a: [f64; 3], b: [f64; 3]| {
        d * (a[0] * b[0]
            + a[1] * b[1]
            + nu * (a[0] * b[1] + a[1] * b[0])
            + 0.5 * (1.0 - nu) * a[2] * b[2])
    };
    let mut e = 0.0;
    for (g, w) in weights.iter().enumerate() {
        for j in 0..nt {
            let t = 2.0 * PI * j as f64 / nt as f64;
            let da = w * r * (2.0 * PI / nt as f64);
            let (mut el, mut s, mut s0) = ([0.0; 3], [0.0; 2], [0.0; 2]);
            for (fi, &qa) in dynamic.iter().zip(q) {
                let (e1, s1) = at(fi, g, t, r, qa);
                (0..3).for_each(|c| el[c] += e1[c]);
                (0..2).for_each(|c| s[c] += s1[c]);
            }
            for &(i, a) in w0 {
                let (_, s1) = at(&dynamic[i], g, t, r, a);
                (0..2).for_each(|c| s0[c] += s1[c]);
            }
            let en = [0.5 * s[0] * s[0], 0.5 * s[1] * s[1], s[0] * s[1]];
            let b = [s[0] * s0[0], s[1] * s0[1], s[0] * s0[1] + s0[0] * s[1]];
            let tot = [
                el[0] + b[0] + en[0],
                el[1] + b[1] + en[1],
                el[2] + b[2] + en[2],
            ];
            e += 0.5 * (form(tot, tot) - form(el, el)) * da;
        }
    }
    e
}

#[test]
fn locked_potential_equals_the_strain_energy_of_the_imperfect_shell() {
    let shell = seed_shell();
    let sys = system(&shell, 20);
    let h = shell.h;
    let opts = options(false);
    // Lead-mode shape, axisymmetric and sin 2nθ: every selection rule in play.
    let shapes = vec![
        shape(N, Trig::Cos, 0.7),
        shape(0, Trig::Cos, -0.4),
        shape(2 * N, Trig::Sin, 0.3),
    ];
    let im = imperfect(&sys, Prestress::default(), &opts, shapes.clone());
    let m = &im.system;
    let (dynamic, inplane) = structure_fields(
        &sys,
        Prestress::default(),
        &m.rule,
        &m.basis,
        &opts.structure,
    )
    .unwrap();
    assert!(inplane.is_empty());
    let w0 = frozen(&im, &shapes, h);
    let n = m.basis_size();
    let q: Vec<f64> = (0..n).map(|i| h * (0.3 + 0.17 * i as f64).sin()).collect();
    let quad = energy_by_quadrature(&m.rule.weight, &dynamic, &q, &w0, &shell);
    let st = m.structure.as_ref().unwrap();
    let tens = st.energy(&q) + im.terms.as_ref().unwrap().energy(&q);
    println!("locked, basis {n}: energy by quadrature {quad:.12e}, by the tensors {tens:.12e}");
    assert!(((quad - tens) / quad).abs() < 1e-10, "{quad} vs {tens}");
    // The perfect part alone differs at O(A0): the test sees the new terms.
    assert!(((quad - st.energy(&q)) / quad).abs() > 1e-3);
}

/// `(basis index, amplitude · h)` of each shape.
fn frozen(im: &ImperfectShell, shapes: &[ImperfectionShape], h: f64) -> Vec<(usize, f64)> {
    let idx = im.imperfection.mode_indices(&im.system.basis).unwrap();
    idx.iter()
        .zip(shapes)
        .map(|(&j, s)| (j, s.amplitude * h))
        .collect()
}

/// Relaxed: the stiffness change against the Schur complement of the
/// imperfection's quadratic form over (q, p), and the cubic against
/// `U₃(q, P₁ q)`, both by pointwise quadrature here (module docs of
/// imperfection.rs state the condensation; this codes it apart).
#[test]
fn relaxed_terms_equal_the_condensed_strain_energy() {
    use faer::linalg::solvers::Solve;
    let shell = seed_shell();
    let sys = system(&shell, 10);
    let h = shell.h;
    let mut opts = options(true);
    opts.gauss_points = Some(8);
    opts.structure.inplane = shellflutter::nonlinear::InplaneBasis::Legendre { degree: 4 };
    let shapes = vec![
        shape(N, Trig::Cos, 0.7),
        shape(0, Trig::Cos, -0.4),
        shape(2 * N, Trig::Sin, 0.3),
    ];
    let im = imperfect(&sys, Prestress::default(), &opts, shapes.clone());
    let m = &im.system;
    let (dynamic, inplane) = structure_fields(
        &sys,
        Prestress::default(),
        &m.rule,
        &m.basis,
        &opts.structure,
    )
    .unwrap();
    let w0 = frozen(&im, &shapes, h);
    let (n, mm) = (dynamic.len(), inplane.len());
    let all: Vec<&ModeFields> = dynamic
        .iter()
        .chain(inplane.iter().map(|(f, _)| f))
        .collect();
    let t = all.len();
    let (r, d, nu) = (shell.radius, shell.membrane_stiffness(), shell.nu);
    let pm = [
        [d, nu * d, 0.0],
        [nu * d, d, 0.0],
        [0.0, 0.0, 0.5 * (1.0 - nu) * d],
    ];
    let apply = |x: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| (0..3).map(|j| pm[i][j] * x[j]).sum())
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let nt = 340; // > every θ degree of the integrands (4n + 4n + 2·2n)
    let grid = |g: usize, j: usize| 2.0 * PI * j as f64 / nt as f64 + 0.0 * g as f64;
    // The imperfection's quadratic form A over all fields.
    let mut a = vec![vec![0.0; t]; t];
    for (g, w) in m.rule.weight.iter().enumerate() {
        for j in 0..nt {
            let th = grid(g, j);
            let da = w * r * (2.0 * PI / nt as f64);
            let mut s0 = [0.0; 2];
            for &(i, amp) in &w0 {
                let (_, s1) = at(&dynamic[i], g, th, r, amp);
                s0 = [s0[0] + s1[0], s0[1] + s1[1]];
            }
            let mut pe = Vec::with_capacity(t);
            let mut be = Vec::with_capacity(t);
            let mut pb = Vec::with_capacity(t);
            for f in &all {
                let (e1, s1) = at(f, g, th, r, 1.0);
                let b = [s1[0] * s0[0], s1[1] * s0[1], s1[0] * s0[1] + s0[0] * s1[1]];
                pe.push(apply(e1));
                pb.push(apply(b));
                be.push(b);
            }
            for x in 0..t {
                for y in 0..=x {
                    a[x][y] += da * (dot(pe[x], be[y]) + dot(pe[y], be[x]) + dot(pb[x], be[y]));
                }
            }
        }
    }
    let a = |x: usize, y: usize| if y <= x { a[x][y] } else { a[y][x] };
    let kpp = faer::Mat::<f64>::from_fn(mm, mm, |x, y| {
        a(n + x, n + y) + if x == y { inplane[x].1 } else { 0.0 }
    });
    let apq = faer::Mat::<f64>::from_fn(mm, n, |x, y| a(n + x, y));
    let p1 = kpp.partial_piv_lu().solve(&apq);
    let terms = im.terms.as_ref().unwrap();
    let mut worst = 0.0f64;
    let mut big = 0.0f64;
    for x in 0..n {
        for y in 0..n {
            let k = a(x, y) - (0..mm).map(|z| a(x, n + z) * p1[(z, y)]).sum::<f64>();
            worst = worst.max((k - terms.stiffness[(x, y)]).abs());
            big = big.max(k.abs());
        }
    }
    println!(
        "{n} modes, {mm} in-plane fields: K0 by quadrature vs the tensors {:.2e} of {big:.3e}",
        worst / big
    );
    assert!(worst < 1e-10 * big);
    // The cubic: U₃ of z = Σ q_j (φ_j + Σ_k P₁_kj ψ_k) by quadrature.
    let q: Vec<f64> = (0..n).map(|i| h * (0.3 + 0.17 * i as f64).sin()).collect();
    let pq: Vec<f64> = (0..mm)
        .map(|z| -(0..n).map(|y| p1[(z, y)] * q[y]).sum::<f64>())
        .collect();
    let mut e3 = 0.0;
    for (g, w) in m.rule.weight.iter().enumerate() {
        for j in 0..nt {
            let th = grid(g, j);
            let da = w * r * (2.0 * PI / nt as f64);
            let (mut el, mut s, mut s0) = ([0.0; 3], [0.0; 2], [0.0; 2]);
            for &(i, amp) in &w0 {
                let (_, s1) = at(&dynamic[i], g, th, r, amp);
                s0 = [s0[0] + s1[0], s0[1] + s1[1]];
            }
            for (f, c) in all.iter().zip(q.iter().chain(&pq)) {
                let (e1, s1) = at(f, g, th, r, *c);
                (0..3).for_each(|c| el[c] += e1[c]);
                (0..2).for_each(|c| s[c] += s1[c]);
            }
            let en = [0.5 * s[0] * s[0], 0.5 * s[1] * s[1], s[0] * s[1]];
            let b = [s[0] * s0[0], s[1] * s0[1], s[0] * s0[1] + s0[0] * s[1]];
            e3 += da * (dot(apply(el), en) + dot(apply(b), en));
        }
    }
    let st = m.structure.as_ref().unwrap();
    let c: f64 = st
        .cubic_potential
        .iter()
        .chain(&terms.cubic_potential)
        .map(|(i, v)| v * i.iter().map(|&k| q[k as usize]).product::<f64>())
        .sum();
    let c0: f64 = terms
        .cubic_potential
        .iter()
        .map(|(i, v)| v * i.iter().map(|&k| q[k as usize]).product::<f64>())
        .sum();
    println!("cubic by quadrature {e3:.12e}, by the tensors {c:.12e} (imperfection part {c0:.3e})");
    assert!(((e3 - c) / e3).abs() < 1e-10, "{e3} vs {c}");
    assert!((c0 / e3).abs() > 1e-3);
}

#[test]
fn forces_are_the_gradient_and_the_jacobian_is_exact() {
    let shell = seed_shell();
    let sys = system(&shell, 20);
    let h = shell.h;
    let prestress = Prestress::new(0.5, 200.0);
    let im = imperfect(
        &sys,
        prestress,
        &options(true),
        vec![shape(N, Trig::Cos, 0.5), shape(0, Trig::Cos, 0.2)],
    );
    let t = im.terms.as_ref().unwrap();
    let n = im.system.basis_size();
    // K₀ symmetric by construction; forces the gradient of the potential.
    let q: Vec<f64> = (0..n).map(|i| h * (0.5 + 0.31 * i as f64).cos()).collect();
    let mut f = vec![0.0; n];
    t.add_forces(&q, &mut f);
    let fmax = f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for i in 0..n {
        let eps = 1e-5 * h;
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[i] += eps;
        qm[i] -= eps;
        let fd = (t.energy(&qp) - t.energy(&qm)) / (2.0 * eps);
        assert!(
            (fd - f[i]).abs() < 1e-6 * fmax,
            "force {i}: {} vs fd {fd}",
            f[i]
        );
    }
    // The vector field's Jacobian (structure, imperfection, piston at q + q₀).
    let p_inf = 0.5;
    let mut y = vec![0.0; 2 * n];
    for i in 0..n {
        y[i] = q[i];
        y[n + i] = 300.0 * q[i];
    }
    let jac = im.jacobian(p_inf, &y);
    let mut worst = 0.0f64;
    let mut big = 0.0f64;
    for c in 0..2 * n {
        let eps = 1e-6 * if c < n { h } else { 300.0 * h };
        let (mut yp, mut ym) = (y.clone(), y.clone());
        yp[c] += eps;
        ym[c] -= eps;
        let (mut a, mut b) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
        im.vector_field(p_inf, &yp, &mut a);
        im.vector_field(p_inf, &ym, &mut b);
        for r in n..2 * n {
            let fd = (a[r] - b[r]) / (2.0 * eps);
            worst = worst.max((fd - jac[(r, c)]).abs());
            big = big.max(jac[(r, c)].abs());
        }
    }
    println!(
        "Jacobian vs central differences: {:.2e} of {big:.3e}",
        worst / big
    );
    assert!(worst < 1e-6 * big);
    // The static equilibrium under pressure, axial load and p∞ solves q̈ = 0.
    let ys = im.static_equilibrium(p_inf, None).unwrap();
    let mut acc = vec![0.0; n];
    im.accelerations(p_inf, &ys, &mut acc);
    let qmax = ys[..n].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let lead: Vec<String> = (0..n).map(|i| format!("{:.3e}", ys[i] / h)).collect();
    println!(
        "static equilibrium q_s/h at p∞ = {p_inf}: [{}]",
        lead.join(", ")
    );
    assert!(qmax > 0.0);
    for i in 0..n {
        assert!((acc[i] / im.system.basis[i].omega2).abs() < 1e-12 * h);
    }
}

#[test]
fn zero_amplitude_is_the_perfect_shell_bit_for_bit() {
    let shell = seed_shell();
    let sys = system(&shell, 40);
    let prestress = Prestress::new(0.5, 0.0);
    let opts = options(true);
    let im = imperfect(&sys, prestress, &opts, vec![shape(N, Trig::Cos, 0.0)]);
    assert!(im.terms.is_none());
    let m: &NonlinearModalSystem = &im.system;
    let n = m.basis_size();
    let y: Vec<f64> = (0..2 * n).map(|i| 1e-4 * (0.7 * i as f64).sin()).collect();
    for p in [0.0, 3.0e4] {
        let (mut a, mut b) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
        im.vector_field(p, &y, &mut a);
        m.coupled_rhs(p, true, &y, &mut b);
        assert_eq!(a, b);
        assert_eq!(im.jacobian(p, &y), m.rhs_jacobian(p, &y));
        assert_eq!(im.static_equilibrium(p, None).unwrap(), vec![0.0; 2 * n]);
    }
    let p_max = 2.0;
    let perfect = m.hopf_point(p_max, 1e-6).unwrap();
    let hopf = im.hopf_points(p_max, 1, 1e-6).unwrap();
    println!("perfect Hopf {perfect:?}, imperfect at A0 = 0 {hopf:?}");
    assert_eq!(hopf[0], perfect);
}

#[test]
fn unloaded_imperfect_shell_rests_at_zero() {
    let shell = seed_shell();
    let sys = system(&shell, 20);
    let im = imperfect(
        &sys,
        Prestress::default(),
        &options(true),
        vec![shape(N, Trig::Cos, 1.0), shape(0, Trig::Cos, 0.5)],
    );
    let n = im.system.basis_size();
    let mut acc = vec![1.0; n];
    im.accelerations(0.0, &vec![0.0; 2 * n], &mut acc);
    assert!(acc.iter().all(|&a| a == 0.0), "{acc:?}");
    assert!(im.preload.iter().all(|&g| g == 0.0));
}

/// +1 for the cos family and n = 0, −1 for the sin family (θ → −θ).
fn parity(b: &shellflutter::nonlinear::BasisMode) -> f64 {
    if b.trig == Trig::Sin && b.n > 0 {
        -1.0
    } else {
        1.0
    }
}

#[test]
fn cos_imperfection_keeps_the_reflection_and_sin_breaks_it() {
    let shell = seed_shell();
    let sys = system(&shell, 20);
    let prestress = Prestress::new(0.5, 100.0);
    let p_inf = 0.5;
    for (trig, keeps) in [(Trig::Cos, true), (Trig::Sin, false)] {
        let im = imperfect(
            &sys,
            prestress,
            &options(true),
            vec![
                shape(N, trig, 0.5),
                shape(2 * N, trig, 0.3),
                shape(0, Trig::Cos, 0.2),
            ],
        );
        let m = &im.system;
        let n = m.basis_size();
        let sig: Vec<f64> = m.basis.iter().map(parity).collect();
        let t = im.terms.as_ref().unwrap();
        let kmax = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| t.stiffness[(i, j)].abs())
            .fold(0.0, f64::max);
        let mut odd_k = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                if sig[i] * sig[j] < 0.0 {
                    odd_k = odd_k.max(t.stiffness[(i, j)].abs());
                }
            }
        }
        let odd_c = t
            .cubic_potential
            .iter()
            .filter(|(idx, _)| idx.iter().map(|&k| sig[k as usize]).product::<f64>() < 0.0)
            .map(|(_, v)| v.abs())
            .fold(0.0, f64::max);
        let ys = im.static_equilibrium(p_inf, None).unwrap();
        let odd_q = (0..n)
            .filter(|&i| sig[i] < 0.0)
            .map(|i| ys[i].abs())
            .fold(0.0, f64::max);
        let jac = im.jacobian(p_inf, &ys);
        let mut odd_j = 0.0f64;
        for r in n..2 * n {
            for c in 0..2 * n {
                if sig[r - n] * sig[c % n] < 0.0 {
                    odd_j = odd_j.max(jac[(r, c)].abs());
                }
            }
        }
        println!(
            "{trig:?} imperfection: odd K₀ {odd_k:.3e} (of {kmax:.3e}), odd C₀ {odd_c:.3e}, \
             odd q_s {odd_q:.3e}, odd Jacobian {odd_j:.3e}"
        );
        if keeps {
            assert_eq!(odd_k, 0.0);
            assert_eq!(odd_c, 0.0);
            assert_eq!(odd_q, 0.0);
            assert_eq!(odd_j, 0.0);
        } else {
            assert!(odd_k > 1e-3 * kmax);
            assert!(odd_q > 0.0);
        }
    }
}

/// `(ω_cos − ω_sin)`-like split and mean shift of the lowest (n, m = 1) pair
/// against the perfect ω, relative.
fn pair_split(sys: &StructuralSystem, k0: usize, trig: Trig, a: f64) -> (f64, f64) {
    let im = imperfect(
        sys,
        Prestress::default(),
        &options(true),
        vec![shape(k0, trig, a)],
    );
    let m = &im.system;
    let omega = m.basis[0].omega2.sqrt();
    let w = im.vacuum_frequencies().unwrap();
    let mut near: Vec<f64> = w.clone();
    near.sort_by(|x, y| (x - omega).abs().total_cmp(&(y - omega).abs()));
    let (w1, w2) = (near[0].min(near[1]), near[0].max(near[1]));
    ((w2 - w1) / omega, (0.5 * (w1 + w2) - omega) / omega)
}

#[test]
fn frequency_split_scales_as_the_selection_rules_say() {
    let shell = seed_shell();
    let sys = system(&shell, 20);
    // k₀ = 2n: first order.
    let (s1, _) = pair_split(&sys, 2 * N, Trig::Cos, 0.05);
    let (s2, _) = pair_split(&sys, 2 * N, Trig::Cos, 0.1);
    println!(
        "k0 = 2n: split {s1:.4e} at 0.05, {s2:.4e} at 0.1, ratio {:.4}",
        s2 / s1
    );
    assert!((s2 / s1 - 2.0).abs() < 0.06);
    // k₀ = n: second order.
    let (s1, _) = pair_split(&sys, N, Trig::Cos, 0.05);
    let (s2, _) = pair_split(&sys, N, Trig::Cos, 0.1);
    println!(
        "k0 = n: split {s1:.4e} at 0.05, {s2:.4e} at 0.1, ratio {:.4}",
        s2 / s1
    );
    assert!((s2 / s1 - 4.0).abs() < 0.12);
    // k₀ = 0: no split, first-order shift.
    let (s1, m1) = pair_split(&sys, 0, Trig::Cos, 0.05);
    let (s2, m2) = pair_split(&sys, 0, Trig::Cos, 0.1);
    println!(
        "k0 = 0: split {s1:.2e}, {s2:.2e}; shift {m1:.4e} at 0.05, {m2:.4e} at 0.1, ratio {:.4}",
        m2 / m1
    );
    assert!(s1 < 1e-9 && s2 < 1e-9);
    assert!((m2 / m1 - 2.0).abs() < 0.06);
}

/// The perfect shell's double pair (cos nθ and sin nθ flutter at the same
/// p∞) splits into two Hopf points; with a cos 2nθ imperfection the split is
/// first order in A₀ (the selection rule of the frequency test), and both
/// points tend to the perfect one as A₀ → 0 (ratio of the offsets at 0.02 and
/// 0.04 within 10 % of 2).
/// With the in-plane fields relaxed (these options) the split on this
/// 40-element mesh is within 2e-3 of its 640-element value (the study of
/// docs/imperfections.md, "In a study"), unlike the locked first-order split
/// of `first_order_split_against_the_mesh`; the properties asserted (two
/// points, linear in A₀, continuous at A₀ = 0) hold on any mesh.
#[test]
fn the_double_hopf_point_splits_under_an_imperfection() {
    let shell = seed_shell();
    let sys = system(&shell, 40);
    let prestress = Prestress::new(0.5, 0.0);
    let opts = options(true);
    let (p_max, rel) = (2.0, 1e-9);
    let perfect = imperfect(&sys, prestress, &opts, vec![shape(2 * N, Trig::Cos, 0.0)])
        .hopf_points(p_max, 2, rel)
        .unwrap();
    println!("perfect: {perfect:?}");
    assert!((perfect[1].0 - perfect[0].0).abs() < 1e-6 * perfect[0].0);
    let mut offsets = Vec::new();
    for a in [0.02, 0.04] {
        let im = imperfect(&sys, prestress, &opts, vec![shape(2 * N, Trig::Cos, a)]);
        let hopf = im.hopf_points(p_max, 2, rel).unwrap();
        let d = [
            hopf[0].0 / perfect[0].0 - 1.0,
            hopf[1].0 / perfect[0].0 - 1.0,
        ];
        println!("A0/h = {a}: Hopf points {hopf:?}, relative offsets {d:?}");
        assert!(d[1] - d[0] > 1e-4, "no split at {a}");
        offsets.push(d);
    }
    for k in 0..2 {
        let ratio = offsets[1][k] / offsets[0][k];
        println!("offset ratio of Hopf point {k}: {ratio:.4}");
        assert!((ratio - 2.0).abs() < 0.2);
    }
}

/// `q` rotated by α (the field w(θ − α)): each (cos kθ, sin kθ) pair of the
/// same x-shape turns by kα, n = 0 stays.
fn rotated(basis: &[shellflutter::nonlinear::BasisMode], q: &[f64], alpha: f64) -> Vec<f64> {
    let mut out = q.to_vec();
    for (i, b) in basis.iter().enumerate() {
        if b.n == 0 || b.trig != Trig::Cos {
            continue;
        }
        let j = basis
            .iter()
            .position(|c| c.n == b.n && c.axial == b.axial && c.trig == Trig::Sin)
            .expect("companion in the basis");
        let (c, s) = ((b.n as f64 * alpha).cos(), (b.n as f64 * alpha).sin());
        out[i] = c * q[i] - s * q[j];
        out[j] = s * q[i] + c * q[j];
    }
    out
}

/// Equivariance under what the imperfection leaves of O(2) (the rotation
/// w(θ) → w(θ − α) moves w₀ unless α is a multiple of 2π/k₀): the strain
/// energy (perfect tensors + imperfection terms) of a random q is unchanged,
/// to 1e-12 relative (round-off of sums of ~1e3 terms), for an axisymmetric
/// imperfection under any α and for cos 2nθ under α = π/n (which maps w₀ to
/// itself); changed at O(A₀) (> 1e-4 relative) for cos 2nθ under α = π/(2n).
#[test]
fn rotations_that_keep_the_imperfection_keep_the_energy() {
    let shell = seed_shell();
    let sys = system(&shell, 20);
    let h = shell.h;
    let cases = [
        (0, 0.37, true),
        (0, 1.234, true),
        (2 * N, PI / N as f64, true),
        (2 * N, PI / (2 * N) as f64, false),
    ];
    for (k0, alpha, keeps) in cases {
        let im = imperfect(
            &sys,
            Prestress::default(),
            &options(true),
            vec![shape(k0, Trig::Cos, 0.5)],
        );
        let m = &im.system;
        let n = m.basis_size();
        let q: Vec<f64> = (0..n).map(|i| h * (0.4 + 0.29 * i as f64).sin()).collect();
        let e = |q: &[f64]| {
            m.structure.as_ref().unwrap().energy(q) + im.terms.as_ref().unwrap().energy(q)
        };
        let (e0, e1) = (e(&q), e(&rotated(&m.basis, &q, alpha)));
        let rel = ((e1 - e0) / e0).abs();
        println!("k0 = {k0}, α = {alpha:.4}: energy {e0:.12e} → {e1:.12e} (relative {rel:.2e})");
        if keeps {
            assert!(rel < 1e-12);
        } else {
            assert!(rel > 1e-4);
        }
    }
}

/// The first-order split of a cos 2nθ imperfection, `K₀_cc − K₀_ss` of the
/// (1, n) pair, against the FE mesh, and the Donnell closed form
///
/// ```text
/// w = sin λx cos nθ, w₀ = A sin λx cos 2nθ, Donnell stress function F = Φ sin λx cos nθ,
/// Φ = E h λ² / (R (λ² + k²)²), k = n/R, λ = π/L:
/// K₀_cc − K₀_ss = 2 ∫∫ N(w)ᵀ (B_c − B_s) dA → |·| = 8 E h A L k² λ⁴ / (λ² + k²)²
/// ```
///
/// The split rests on the mode's own membrane strain, a residual ~1e-4 of
/// its bending strains that the hybrid FE modes resolve only on fine meshes
/// (seed shell, A₀/h = 0.05, in-plane locked: 24.1 at 20 elements, 10.1 at
/// 40, 1.02 at 80, 0.029 at 160, 0.1013 at 320, 0.1056 at 640, 0.1058 at
/// 1280). Asserted: converged, 640 against 1280 elements within 1 %. Not
/// asserted here: the converged 0.106 is a third of the Donnell closed form
/// 0.327 because the locked modes keep the in-plane part of their Sanders
/// eigenvector (Sanders curvatures and in-plane inertia), on which the hoop
/// term N_θ B_θ (4/3 of the closed form's 2) rests at order one; the
/// independent reference with that in-plane part gives 0.1057785
/// (tests/reference_donnell_imperfect.rs, `locked_split_is_the_sanders_eigenvector_split`).
/// Run with `cargo test --release --test nonlinear_imperfection -- --ignored --nocapture`.
#[test]
#[ignore]
fn first_order_split_against_the_mesh() {
    let shell = seed_shell();
    let a = 0.05;
    let (e, h, l, r) = (shell.e, shell.h, shell.length, shell.radius);
    let (lam, k) = (PI / l, N as f64 / r);
    let closed = 8.0 * e * h * (a * h) * l * k * k * lam.powi(4) / (lam * lam + k * k).powi(2);
    let mut splits = Vec::new();
    for elements in [20, 40, 80, 160, 320, 640, 1280] {
        let sys = system(&shell, elements);
        let im = imperfect(
            &sys,
            Prestress::default(),
            &options(false),
            vec![shape(2 * N, Trig::Cos, a)],
        );
        let b = &im.system.basis;
        let s = b
            .iter()
            .position(|m| m.n == N && m.trig == Trig::Sin && m.axial == 0)
            .unwrap();
        let t = im.terms.as_ref().unwrap();
        let split = t.stiffness[(0, 0)] - t.stiffness[(s, s)];
        println!(
            "{elements} elements: K0_cc − K0_ss = {split:.4e} (Donnell closed form ±{closed:.4e})"
        );
        splits.push(split);
    }
    let (fine, finer) = (splits[5], splits[6]);
    assert!(
        (finer - fine).abs() < 0.01 * finer.abs(),
        "{fine} vs {finer}"
    );
}

/// The first-order stiffness change of an axisymmetric imperfection against
/// the Donnell closed form, on a converged mesh (640 elements).
///
/// ```text
/// w = sin λx cos nθ, w₀ = A sin λx (B_θ = 0), mode stress from Donnell's stress function
/// F = Φ sin λx cos nθ, Φ = E h λ² / (R (λ² + k²)²):
/// K₀_cc = 2 ∫∫ (N_x B_x + N_xθ B_xθ) dA → |·| = (8/3) E h A L k² λ⁴ / (λ² + k²)²
/// ```
///
/// Locked in-plane fields, so K₀ = A_qq is exactly `c₁ a + c₂ a²` and
/// `c₁ = (4 K₀(a) − K₀(2a)) / (2a)` is exact. Tolerance 1 %: Sanders FE
/// modes (with in-plane inertia) against Donnell's shallow-shell stress
/// function, relative O(1/n²) ≈ 2e-3 (measured 0.3 %). The hoop term N_θ B_θ,
/// which this case does not have, is where `first_order_split_against_the_mesh`
/// disagrees with the closed form (the theory of the modes' in-plane part).
#[test]
#[ignore]
fn axisymmetric_first_order_term_matches_the_donnell_closed_form() {
    let shell = seed_shell();
    let sys = system(&shell, 640);
    let (e, h, l, r) = (shell.e, shell.h, shell.length, shell.radius);
    let (lam, k) = (PI / l, N as f64 / r);
    let a = 0.05;
    let closed =
        8.0 / 3.0 * e * h * (a * h) * l * k * k * lam.powi(4) / (lam * lam + k * k).powi(2);
    let k0 = |amp: f64| {
        let im = imperfect(
            &sys,
            Prestress::default(),
            &options(false),
            vec![shape(0, Trig::Cos, amp)],
        );
        im.terms.as_ref().unwrap().stiffness[(0, 0)]
    };
    let (k1, k2) = (k0(a), k0(2.0 * a));
    let first = (4.0 * k1 - k2) / 2.0;
    println!(
        "K0_cc {k1:.6e} at A0/h = {a}, {k2:.6e} at {}: first-order part {first:.6e}, \
         Donnell closed form ±{closed:.6e} (ratio {:.5})",
        2.0 * a,
        first.abs() / closed
    );
    assert!((first.abs() / closed - 1.0).abs() < 1e-2);
}

/// The first-order split of `first_order_split_against_the_mesh` with the
/// in-plane fields relaxed (the default: every harmonic's Legendre fields
/// condensed, K₀ the Schur complement), in both treatments of the dynamic
/// modes' in-plane parts: `static_inplane_modes` true (the default: each
/// mode's w completed by its static in-plane field, the fields carry no w)
/// and false (the FE modes' own in-plane parts). The relaxation replaces the
/// FE modes' membrane strain, the residual the locked split needs 640
/// elements for. Asserted: the default treatment converged, 160 against 640
/// elements within 1 %. Printed beside the Donnell closed form of the locked
/// test (its stress function relaxes the membrane energy alone; the static
/// completion relaxes the finite element's Sanders stiffness, whence 0.217,
/// the independent reference's 0.2169542 with Sanders curvatures:
/// tests/reference_donnell_imperfect.rs).
#[test]
#[ignore]
fn relaxed_first_order_split_against_the_mesh() {
    let shell = seed_shell();
    let a = 0.05;
    let (e, h, l, r) = (shell.e, shell.h, shell.length, shell.radius);
    let (lam, k) = (PI / l, N as f64 / r);
    let closed = 8.0 * e * h * (a * h) * l * k * k * lam.powi(4) / (lam * lam + k * k).powi(2);
    let mut default = Vec::new();
    for elements in [20, 40, 160, 640] {
        let sys = system(&shell, elements);
        for static_modes in [true, false] {
            let mut opts = options(true);
            opts.structure.static_inplane_modes = static_modes;
            let im = imperfect(
                &sys,
                Prestress::default(),
                &opts,
                vec![shape(2 * N, Trig::Cos, a)],
            );
            let b = &im.system.basis;
            let s = b
                .iter()
                .position(|m| m.n == N && m.trig == Trig::Sin && m.axial == 0)
                .unwrap();
            let t = im.terms.as_ref().unwrap();
            let split = t.stiffness[(0, 0)] - t.stiffness[(s, s)];
            println!(
                "{elements} elements, static_inplane_modes = {static_modes}: relaxed K0_cc − K0_ss = \
                 {split:.4e} (Donnell closed form ±{closed:.4e})"
            );
            if static_modes {
                default.push(split);
            }
        }
    }
    let (coarse, fine) = (default[2], default[3]);
    assert!(
        (fine - coarse).abs() < 0.01 * fine.abs(),
        "{coarse} vs {fine}"
    );
}
