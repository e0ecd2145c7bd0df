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
