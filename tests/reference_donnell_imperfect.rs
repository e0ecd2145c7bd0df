//! The imperfect shell's linear vibration: the independent Donnell Galerkin
//! reference (`src/reference/donnell_imperfect.rs`) against closed forms, and
//! the kernel (`src/nonlinear/model/imperfection.rs`) against the reference.
//!
//! Sources and tolerances (each test says which applies):
//! - Perfect shell: the Donnell frequency of `sin ξ cos nθ` with the in-plane
//!   inertia neglected (`donnell_linear_omega`, Soedel §15.3). The in-plane
//!   series holds the exact field (u ∝ cos ξ, v ∝ sin ξ), so the two agree to
//!   round-off: 1e-10 relative.
//! - First order in A₀: the Donnell closed forms of the module docs (Airy
//!   state of the mode, w₀ = A sin ξ cos 2nθ or A sin ξ), exact for the same
//!   reason, to round-off. That round-off is not small: the split is a
//!   difference left after the condensation removes the membrane energy of
//!   w/R (K_qq ≈ 2e5 against a split of 0.33 at A₀/h = 0.05, a cancellation of
//!   ~6e5), so ε · 6e5 · κ(K_aa) ≈ 1e-9 is the floor; measured by changing the
//!   series length (J = 48 against 32: the same exact field, other round-off),
//!   and the tolerance is 1e-7 relative. K is exactly quadratic in A (w₀ does
//!   not enter the in-plane stiffness), so `(4 K(a) − K(2a)) / 2` is its
//!   first-order part and the split `K_cc − K_ss` (odd in A under the rotation
//!   by π/(2n)) is linear.

use shellflutter::reference::donnell_backbone::{DonnellShell, donnell_linear_omega};
use shellflutter::reference::donnell_imperfect::{
    Bending, ImperfectLinear, ImperfectOptions, ImperfectionShape, RadialMode, Wave,
    axisymmetric_first_order_closed_form, first_order_split_closed_form, imperfect_linear,
};

const N: u32 = 23;

/// The kernel tests' basis: 2 axial orders of cos nθ, sin nθ, cos 2nθ,
/// sin 2nθ, 3 axisymmetric.
fn basis() -> Vec<RadialMode> {
    let mut out = Vec::new();
    for p in [N, 2 * N] {
        for t in [Wave::Cos, Wave::Sin] {
            for m in 1..=2 {
                out.push(RadialMode::new(m, p, t));
            }
        }
    }
    for m in 1..=3 {
        out.push(RadialMode::new(m, 0, Wave::Cos));
    }
    out
}

fn model(
    shell: &DonnellShell,
    shape: RadialMode,
    a_over_h: f64,
    bending: Bending,
) -> ImperfectLinear {
    let shapes = [ImperfectionShape {
        mode: shape,
        amplitude: a_over_h * shell.h,
    }];
    imperfect_linear(
        shell,
        &basis(),
        &shapes,
        ImperfectOptions {
            bending,
            ..Default::default()
        },
    )
    .unwrap()
}

fn cos_sin(lin: &ImperfectLinear) -> (usize, usize) {
    (
        lin.index(RadialMode::new(1, N, Wave::Cos)).unwrap(),
        lin.index(RadialMode::new(1, N, Wave::Sin)).unwrap(),
    )
}

#[test]
fn perfect_shell_has_the_donnell_frequency() {
    let shell = DonnellShell::OLSON_FUNG;
    let lin = model(
        &shell,
        RadialMode::new(1, 2 * N, Wave::Cos),
        0.0,
        Bending::Donnell,
    );
    let (c, s) = cos_sin(&lin);
    let exact = donnell_linear_omega(&shell, 1, N);
    for i in [c, s] {
        let w = (lin.k(i, i) / lin.mass[i]).sqrt();
        println!("perfect (1, {N}): ω = {w:.12e}, Donnell closed form {exact:.12e}");
        assert!((w / exact - 1.0).abs() < 1e-10, "{w} vs {exact}");
    }
}

#[test]
fn first_order_terms_match_the_donnell_closed_forms() {
    let shell = DonnellShell::OLSON_FUNG;
    let a = 0.05;
    // cos 2nθ: the split.
    let k = |amp: f64, bending| {
        let lin = model(&shell, RadialMode::new(1, 2 * N, Wave::Cos), amp, bending);
        let (c, s) = cos_sin(&lin);
        (lin.k(c, c), lin.k(s, s))
    };
    let closed = first_order_split_closed_form(&shell, N, a * shell.h);
    let (kc, ks) = k(a, Bending::Donnell);
    let (kc2, ks2) = k(2.0 * a, Bending::Donnell);
    let split = kc - ks;
    println!(
        "A0/h = {a}: K_cc − K_ss = {split:.10e} (at 2a: {:.10e}), closed form ±{closed:.10e}",
        kc2 - ks2
    );
    let short = {
        let shapes = [ImperfectionShape {
            mode: RadialMode::new(1, 2 * N, Wave::Cos),
            amplitude: a * shell.h,
        }];
        let opts = ImperfectOptions {
            terms: 32,
            ..Default::default()
        };
        let lin = imperfect_linear(&shell, &basis(), &shapes, opts).unwrap();
        let (c, s) = cos_sin(&lin);
        lin.k(c, c) - lin.k(s, s)
    };
    println!(
        "round-off: J = 32 gives {short:.10e} ({:.2e} relative to J = 48); closed form {:.2e}",
        short / split - 1.0,
        split.abs() / closed - 1.0
    );
    assert!((split.abs() / closed - 1.0).abs() < 1e-7);
    assert!(
        ((kc2 - ks2) / split - 2.0).abs() < 1e-7,
        "the split is linear in A"
    );
    // Sanders' curvatures in the in-plane relaxation (printed: the kernel's
    // modes are relaxed that way; no closed form).
    let (kc, ks) = k(a, Bending::Sanders);
    println!(
        "A0/h = {a}, Sanders curvatures in the relaxation: K_cc − K_ss = {:.10e} ({:.5} of the Donnell)",
        kc - ks,
        (kc - ks) / split
    );
    let (dynamic, w) = split_with_inplane_inertia(&shell, a);
    println!(
        "A0/h = {a}, Sanders curvatures and the mode's in-plane inertia (ω = {w:.6e}): \
         K_cc − K_ss = {dynamic:.10e} ({:.5} of the Donnell)",
        dynamic / split
    );
    // Axisymmetric: the first-order shift.
    let k0 = |amp: f64| {
        let lin = model(
            &shell,
            RadialMode::new(1, 0, Wave::Cos),
            amp,
            Bending::Donnell,
        );
        let (c, _) = cos_sin(&lin);
        lin.k(c, c)
    };
    let (z, k1, k2) = (k0(0.0), k0(a), k0(2.0 * a));
    let first = (4.0 * (k1 - z) - (k2 - z)) / 2.0;
    let closed = axisymmetric_first_order_closed_form(&shell, N, a * shell.h);
    println!("axisymmetric, A0/h = {a}: first-order K_cc {first:.10e}, closed form ±{closed:.10e}");
    assert!((first.abs() / closed - 1.0).abs() < 1e-7);
}

mod kernel {
    use shellflutter::nonlinear::model::imperfection::{
        ImperfectShell, Imperfection, ImperfectionShape,
    };
    use shellflutter::nonlinear::{
        BasisSpec, InplaneBasis, NonlinearOptions, StructureOptions, Trig,
    };
    use shellflutter::samples::{seed_flow, seed_shell};
    use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};

    pub const N: usize = super::N as usize;

    /// The kernel's default model (in-plane fields relaxed, modes completed
    /// statically) in the basis of `super::basis`, the seed shell on `elements`.
    pub fn shell(elements: usize, degree: usize, k0: usize, a_over_h: f64) -> ImperfectShell {
        shell_with(elements, degree, true, k0, a_over_h)
    }

    /// The same, in-plane fields relaxed or (`relaxed = false`) locked.
    pub fn shell_with(
        elements: usize,
        degree: usize,
        relaxed: bool,
        k0: usize,
        a_over_h: f64,
    ) -> ImperfectShell {
        let shell = seed_shell();
        let mesh = Mesh::uniform(shell.length, elements).unwrap();
        let sys =
            StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, N)
                .unwrap();
        let opts = NonlinearOptions {
            basis: BasisSpec {
                axial_modes: 2,
                companion: true,
                double_companion: true,
                axisymmetric_modes: Some(3),
                ..Default::default()
            },
            structure: StructureOptions {
                inplane_harmonics: [relaxed; 5],
                inplane: InplaneBasis::Legendre { degree },
                ..StructureOptions::donnell()
            },
            ..Default::default()
        };
        let shapes = vec![ImperfectionShape {
            n: k0,
            trig: Trig::Cos,
            axial: 0,
            amplitude: a_over_h,
        }];
        ImperfectShell::new(
            &sys,
            Prestress::default(),
            &seed_flow(),
            &opts,
            &Imperfection { shapes },
        )
        .unwrap()
    }

    /// `(index of (1, n) cos, of (1, n) sin)` in the kernel's basis.
    pub fn pair(im: &ImperfectShell) -> (usize, usize) {
        let b = &im.system.basis;
        let at = |t: Trig| {
            b.iter()
                .position(|m| m.n == N && m.trig == t && m.axial == 0)
                .unwrap()
        };
        (at(Trig::Cos), at(Trig::Sin))
    }
}

/// `(ΔK_cc, ΔK_ss, ω_c/ω₀ − 1, ω_s/ω₀ − 1)` of the reference's (1, n) pair.
fn reference_pair(shell: &DonnellShell, shape: RadialMode, a: f64, bending: Bending) -> [f64; 4] {
    let (lin0, lin) = (
        model(shell, shape, 0.0, bending),
        model(shell, shape, a, bending),
    );
    let (c, s) = cos_sin(&lin);
    // The pair is decoupled from the rest of the basis (θ selection rule and
    // the midspan symmetry of w₀ = A sin ξ T): its frequencies are √(K_ii/M_ii).
    let off: f64 = (0..lin.modes.len())
        .filter(|&j| j != c && j != s)
        .map(|j| lin.k(c, j).abs().max(lin.k(s, j).abs()))
        .fold(lin.k(c, s).abs(), f64::max);
    assert!(off < 1e-12 * lin.k(c, c), "pair coupled: {off}");
    let w0 = (lin0.k(c, c) / lin0.mass[c]).sqrt();
    let w = |i: usize| (lin.k(i, i) / lin.mass[i]).sqrt() / w0 - 1.0;
    // The eigenfrequencies of the whole basis hold them.
    let freqs = lin.frequencies().unwrap();
    for i in [c, s] {
        let wi = (lin.k(i, i) / lin.mass[i]).sqrt();
        let near = freqs
            .iter()
            .map(|f| (f / wi - 1.0).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(near < 1e-12, "reference pair not an eigenfrequency: {near}");
    }
    [
        lin.k(c, c) - lin0.k(c, c),
        lin.k(s, s) - lin0.k(s, s),
        w(c),
        w(s),
    ]
}

/// The kernel's default imperfect shell (in-plane fields relaxed, the modes'
/// in-plane parts completed statically in the finite element's Sanders
/// stiffness) against the reference with Sanders' curvatures in the
/// relaxation, the same physics, and beside the Donnell-consistent
/// reference (the closed form's), for a cos 2nθ shape (split and shifts) and
/// an axisymmetric one (shift), A₀/h = 0.05, 0.1, 0.5, 1, seed shell, n = 23,
/// 640 elements (the second-order part needs them: `second_order_against_the_inplane_degree`).
///
/// Measures: the stiffness changes ΔK of the pair (the kernel's K₀, the
/// reference's K(A) − K(0), the same modal normalisation max |w| = 1) relative
/// to the reference's; and the frequencies relative to each model's own
/// perfect ω₀ (the kernel keeps the finite element's ω² and modal mass, with
/// in-plane inertia; the reference has none), split `(ω_c − ω_s)/ω₀` and
/// shifts `ω/ω₀ − 1`. Tolerance 1e-3 of the split and of each shift (the
/// target for an independent reference); the kernel's normalisation
/// `m ω²` differs from the reference's by the in-plane inertia and the
/// Sanders–Donnell difference of the perfect mode, O(1/n²) ≈ 2e-3, which
/// enters the frequencies (not ΔK) in proportion to the shift itself.
#[test]
#[ignore]
fn kernel_pair_against_the_reference() {
    let shell = DonnellShell::OLSON_FUNG;
    let elements = 640;
    println!(
        "| shape | A0/h | ΔK_cc kernel | ΔK_cc ref (Sanders) | ΔK_cc ref (Donnell) | ΔK_ss kernel | \
         ΔK_ss ref (Sanders) | ΔK_ss ref (Donnell) | split kernel | split ref (S) | split ref (D) | \
         shift_c kernel | shift_c ref (S) | shift_s kernel | shift_s ref (S) |"
    );
    let mut worst_k = 0.0f64;
    let mut worst_w = 0.0f64;
    for (k0, shape) in [
        (2 * kernel::N, RadialMode::new(1, 2 * N, Wave::Cos)),
        (0, RadialMode::new(1, 0, Wave::Cos)),
    ] {
        for a in [0.05, 0.1, 0.5, 1.0] {
            let im = kernel::shell(elements, 16, k0, a);
            let (c, s) = kernel::pair(&im);
            let t = im.terms.as_ref().unwrap();
            let b = &im.system.basis;
            let kw =
                |i: usize| (1.0 + t.stiffness[(i, i)] / (b[i].omega2 * b[i].mass)).sqrt() - 1.0;
            let eng = [t.stiffness[(c, c)], t.stiffness[(s, s)], kw(c), kw(s)];
            // The kernel's vacuum frequencies hold the diagonal estimate (the pair decoupled).
            let freqs = im.vacuum_frequencies().unwrap();
            for i in [c, s] {
                let w = b[i].omega2.sqrt() * (1.0 + eng[if i == c { 2 } else { 3 }]);
                let near = freqs
                    .iter()
                    .map(|f| (f / w - 1.0).abs())
                    .fold(f64::INFINITY, f64::min);
                assert!(near < 1e-9, "kernel pair coupled: {near}");
            }
            let rs = reference_pair(&shell, shape, a, Bending::Sanders);
            let rd = reference_pair(&shell, shape, a, Bending::Donnell);
            println!(
                "| k0 = {k0} | {a} | {:.6e} | {:.6e} | {:.6e} | {:.6e} | {:.6e} | {:.6e} | {:.6e} | \
                 {:.6e} | {:.6e} | {:.6e} | {:.6e} | {:.6e} | {:.6e} |",
                eng[0],
                rs[0],
                rd[0],
                eng[1],
                rs[1],
                rd[1],
                eng[2] - eng[3],
                rs[2] - rs[3],
                rd[2] - rd[3],
                eng[2],
                rs[2],
                eng[3],
                rs[3]
            );
            let dk = |i: usize| ((eng[i] - rs[i]) / rs[i]).abs();
            let split_rel = if k0 > 0 {
                ((eng[0] - eng[1]) - (rs[0] - rs[1])).abs() / (rs[0] - rs[1]).abs()
            } else {
                0.0
            };
            worst_k = worst_k.max(dk(0)).max(dk(1)).max(split_rel);
            let dw = |i: usize| ((eng[i] - rs[i]) / rs[i]).abs();
            let wsplit = if k0 > 0 {
                ((eng[2] - eng[3]) - (rs[2] - rs[3])).abs() / (rs[2] - rs[3]).abs()
            } else {
                0.0
            };
            worst_w = worst_w.max(dw(2)).max(dw(3)).max(wsplit);
            println!(
                "    relative to the Sanders reference: ΔK_cc {:.2e}, ΔK_ss {:.2e}, ΔK split {split_rel:.2e}; \
                 shift_c {:.2e}, shift_s {:.2e}, frequency split {wsplit:.2e}",
                dk(0),
                dk(1),
                dw(2),
                dw(3)
            );
        }
    }
    println!("worst: stiffness {worst_k:.2e}, frequency {worst_w:.2e}");
    assert!(worst_k < 1e-3, "stiffness changes: {worst_k:.3e}");
    assert!(worst_w < 1e-3, "frequency split and shifts: {worst_w:.3e}");
}

/// The even (second-order) part of the cos 2nθ shape's stiffness changes,
/// `(ΔK_cc + ΔK_ss)/2` at A₀/h = 1, against the kernel's mesh (40, 160, 640
/// elements) and in-plane degree (Legendre 16, the default, 24, 32 at 160)
/// and the reference's series length J (24, 48, 96), Sanders curvatures in
/// both. The reference converges algebraically in J (the end values of the
/// sources' higher derivatives are not carried by the polynomials), so
/// asserted: J = 48 against 96 within 1e-4 relative, a tenth of the
/// comparison's 1e-3; the kernel at 640 elements within 1e-3 of the
/// reference (J = 96), even and odd parts.
#[test]
#[ignore]
fn second_order_against_the_inplane_degree() {
    let shell = DonnellShell::OLSON_FUNG;
    let a = 1.0;
    let shape = RadialMode::new(1, 2 * N, Wave::Cos);
    let mut refs = Vec::new();
    for terms in [24, 48, 96] {
        let shapes = [ImperfectionShape {
            mode: shape,
            amplitude: a * shell.h,
        }];
        let opts = ImperfectOptions {
            terms,
            bending: Bending::Sanders,
            inplane_inertia: None,
        };
        let lin = imperfect_linear(&shell, &basis(), &shapes, opts).unwrap();
        let lin0 = imperfect_linear(&shell, &basis(), &[], opts).unwrap();
        let (c, s) = cos_sin(&lin);
        let even = 0.5 * (lin.k(c, c) - lin0.k(c, c) + lin.k(s, s) - lin0.k(s, s));
        let odd = 0.5 * (lin.k(c, c) - lin0.k(c, c) - lin.k(s, s) + lin0.k(s, s));
        println!("reference J = {terms}: even part {even:.8e}, odd part {odd:.8e}");
        refs.push((even, odd));
    }
    let mut fine = None;
    for (elements, degree) in [(40, 16), (160, 16), (160, 24), (160, 32), (640, 16)] {
        let im = kernel::shell(elements, degree, 2 * kernel::N, a);
        let (c, s) = kernel::pair(&im);
        let t = im.terms.as_ref().unwrap();
        let even = 0.5 * (t.stiffness[(c, c)] + t.stiffness[(s, s)]);
        let odd = 0.5 * (t.stiffness[(c, c)] - t.stiffness[(s, s)]);
        println!(
            "kernel, {elements} elements, Legendre degree {degree}: even part {even:.8e} ({:+.3e} of the reference's), odd part {odd:.8e}",
            even / refs[2].0 - 1.0
        );
        if elements == 640 {
            fine = Some((even, odd));
        }
    }
    let (even, odd) = fine.unwrap();
    assert!((refs[1].0 / refs[2].0 - 1.0).abs() < 1e-4);
    assert!((even / refs[2].0 - 1.0).abs() < 1e-3, "even part {even}");
    assert!((odd / refs[2].1 - 1.0).abs() < 1e-3, "odd part {odd}");
}

/// The first-order split with the (1, n) mode's in-plane part that of its
/// Sanders eigenvector: condensed at its own ω² (`inplane_inertia`, iterated
/// to a fixed point ω² = K_cc(ω²)/M_cc, 1e-14 relative), A₀/h = 0.05.
fn split_with_inplane_inertia(shell: &DonnellShell, a_over_h: f64) -> (f64, f64) {
    let shape = [ImperfectionShape {
        mode: RadialMode::new(1, 2 * N, Wave::Cos),
        amplitude: a_over_h * shell.h,
    }];
    let mut w2 = 0.0;
    for _ in 0..50 {
        let opts = ImperfectOptions {
            bending: Bending::Sanders,
            inplane_inertia: Some(w2),
            ..Default::default()
        };
        let lin = imperfect_linear(shell, &basis(), &[], opts).unwrap();
        let (c, _) = cos_sin(&lin);
        let next = lin.k(c, c) / lin.mass[c];
        let done = (next / w2 - 1.0).abs() < 1e-14;
        w2 = next;
        if done {
            break;
        }
    }
    let opts = ImperfectOptions {
        bending: Bending::Sanders,
        inplane_inertia: Some(w2),
        ..Default::default()
    };
    let lin = imperfect_linear(shell, &basis(), &shape, opts).unwrap();
    let (c, s) = cos_sin(&lin);
    (lin.k(c, c) - lin.k(s, s), w2.sqrt())
}

/// The kernel's locked model (in-plane fields not relaxed: K₀ = A_qq, the FE
/// modes' own in-plane parts, which carry their in-plane inertia) against the
/// reference whose mode has the in-plane part of its Sanders eigenvector
/// (`split_with_inplane_inertia`): first-order split at A₀/h = 0.05, kernel
/// on 1280 elements. Tolerance 1e-2: the locked split converges slowly in the
/// mesh (tests/nonlinear_imperfection.rs: 0.10560 at 640, 0.10579 at 1280
/// elements, 1.8e-3 apart), and the reference's ω is Sanders' without the
/// finite element's discretisation.
#[test]
#[ignore]
fn locked_split_is_the_sanders_eigenvector_split() {
    let shell = DonnellShell::OLSON_FUNG;
    let a = 0.05;
    let (reference, w) = split_with_inplane_inertia(&shell, a);
    let im = kernel::shell_with(1280, 16, false, 2 * kernel::N, a);
    let (c, s) = kernel::pair(&im);
    let t = im.terms.as_ref().unwrap();
    let split = t.stiffness[(c, c)] - t.stiffness[(s, s)];
    let omega = im.system.basis[c].omega2.sqrt();
    println!(
        "locked, 1280 elements: K0_cc − K0_ss = {split:.6e} (ω {omega:.6e} rad/s); reference, \
         Sanders eigenvector's in-plane part: {reference:.6e} (ω {w:.6e}), ratio {:.5}",
        split / reference
    );
    assert!((split / reference - 1.0).abs() < 1e-2);
}

/// Every mode of the basis, cos 2nθ shape at A₀/h = 0.5, kernel default on
/// 640 elements against the reference with Sanders curvatures: the diagonal
/// stiffness change ΔK_ii (independent of the modes' signs), the kernel's
/// mode (n, trig, axial order a) mapped to sin (a + 1)ξ. Printed; asserted:
/// 1e-3 of each ΔK_ii that exceeds 1e-9 of the mode's stiffness (the others are
/// zero by the θ selection rule and the midspan symmetry in both).
#[test]
#[ignore]
fn every_mode_of_the_basis_against_the_reference() {
    use shellflutter::nonlinear::Trig;
    let shell = DonnellShell::OLSON_FUNG;
    let a = 0.5;
    let shape = RadialMode::new(1, 2 * N, Wave::Cos);
    let (lin0, lin) = (
        model(&shell, shape, 0.0, Bending::Sanders),
        model(&shell, shape, a, Bending::Sanders),
    );
    let im = kernel::shell(640, 16, 2 * kernel::N, a);
    let t = im.terms.as_ref().unwrap();
    let mut worst = 0.0f64;
    for (i, b) in im.system.basis.iter().enumerate() {
        let wave = if b.trig == Trig::Sin {
            Wave::Sin
        } else {
            Wave::Cos
        };
        let r = lin
            .index(RadialMode::new(b.axial as u32 + 1, b.n as u32, wave))
            .unwrap();
        let dk_ref = lin.k(r, r) - lin0.k(r, r);
        let dk = t.stiffness[(i, i)];
        let rel = if dk_ref.abs() > 1e-9 * lin0.k(r, r) {
            (dk / dk_ref - 1.0).abs()
        } else {
            0.0
        };
        println!(
            "(n {}, {:?}, m {}): ΔK kernel {dk:.6e}, reference {dk_ref:.6e} (relative {rel:.2e}; \
             K of the mode {:.4e})",
            b.n,
            b.trig,
            b.axial + 1,
            lin0.k(r, r)
        );
        worst = worst.max(rel);
    }
    println!("worst {worst:.2e}");
    assert!(worst < 1e-3);
}

/// The first-order split term by term (N_x B_x, N_θ B_θ, N_xθ B_xθ), A₀/h =
/// 0.05. Source: the Donnell closed form of the module docs, whose terms are
/// 1/3, 4/3 and 1/3 of its 2 per mode, opposite for cos and sin; the same
/// round-off floor as the whole split (1e-7 relative). With Sanders
/// curvatures, and with the in-plane inertia of the eigenvector, printed:
/// where the difference sits. The sum of the terms is the split of
/// `imperfect_linear` (1e-7 relative: the same condensation done once).
#[test]
fn first_order_split_term_by_term() {
    use shellflutter::reference::donnell_imperfect::first_order_terms;
    let shell = DonnellShell::OLSON_FUNG;
    let a = 0.05;
    let shape = ImperfectionShape {
        mode: RadialMode::new(1, 2 * N, Wave::Cos),
        amplitude: a * shell.h,
    };
    let closed = first_order_split_closed_form(&shell, N, a * shell.h);
    let (_, w) = split_with_inplane_inertia(&shell, a);
    for (name, bending, inertia) in [
        ("Donnell", Bending::Donnell, None),
        ("Sanders static", Bending::Sanders, None),
        ("Sanders eigenvector", Bending::Sanders, Some(w * w)),
    ] {
        let opts = ImperfectOptions {
            bending,
            inplane_inertia: inertia,
            ..Default::default()
        };
        let tc = first_order_terms(&shell, RadialMode::new(1, N, Wave::Cos), shape, opts).unwrap();
        let ts = first_order_terms(&shell, RadialMode::new(1, N, Wave::Sin), shape, opts).unwrap();
        let split: [f64; 3] = std::array::from_fn(|i| tc[i] - ts[i]);
        let total: f64 = split.iter().sum();
        println!(
            "{name}: split terms N_x B_x {:.6e}, N_θ B_θ {:.6e}, N_xθ B_xθ {:.6e} (sum {total:.7e}); \
             in units of the closed form / 2: {:.4}, {:.4}, {:.4}",
            split[0],
            split[1],
            split[2],
            2.0 * split[0].abs() / closed,
            2.0 * split[1] * split[0].signum() / closed,
            2.0 * split[2] * split[0].signum() / closed
        );
        let lin = imperfect_linear(&shell, &basis(), &[shape], opts).unwrap();
        let (c, s) = cos_sin(&lin);
        let whole = lin.k(c, c) - lin.k(s, s);
        assert!((total / whole - 1.0).abs() < 1e-7, "{total} vs {whole}");
        if bending == Bending::Donnell {
            for (t, share) in split.iter().zip([1.0 / 3.0, 4.0 / 3.0, 1.0 / 3.0]) {
                assert!((2.0 * t.abs() / closed - share).abs() < 1e-7 * 2.0);
            }
        }
    }
}

/// The reference's pair is decoupled from the rest of the basis (θ selection
/// rule, midspan symmetry: off-diagonal entries below 1e-12 of K_cc) and its
/// √(K_ii/M_ii) are eigenfrequencies of the whole basis (1e-12 relative,
/// round-off of the eigen solver), A₀/h = 0.05 and 1, both bendings; the
/// cos mode above the sin one (the closed form's sign: with w outward the
/// Airy state of sin ξ cos nθ is F = −Φ sin ξ cos nθ, and its terms against a
/// positive cos 2nθ shape stiffen the cos mode).
#[test]
fn the_pair_frequencies_are_eigenfrequencies_of_the_basis() {
    let shell = DonnellShell::OLSON_FUNG;
    for bending in [Bending::Donnell, Bending::Sanders] {
        for a in [0.05, 1.0] {
            let [_, _, c, s] =
                reference_pair(&shell, RadialMode::new(1, 2 * N, Wave::Cos), a, bending);
            println!("{bending:?}, A0/h = {a}: ω_c/ω₀ − 1 = {c:.6e}, ω_s/ω₀ − 1 = {s:.6e}");
            assert!(c > s);
        }
    }
}
