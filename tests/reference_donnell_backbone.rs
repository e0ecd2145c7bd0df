//! The Donnell stress-function backbone reference (`src/reference/donnell_backbone.rs`)
//! against closed forms, exact solutions and its own invariants.
//!
//! Sources and tolerances (each test says which applies):
//! - Linear frequency: Donnell's SS frequency with in-plane inertia neglected,
//!   `ρhω² = D(α²+β²)² + Ehα⁴/(R²(α²+β²)²)` (Soedel, *Vibrations of Shells and
//!   Plates*, §15.3; Amabili 2008 ch. 5). The Galerkin K is built by the generic
//!   trig algebra, so equality is exact up to round-off: 1e-12 relative. Axisymmetric
//!   terms: `ρhω² = Dα⁴ + Eh/R²` (ring + bending, N_x = 0), same tolerance.
//! - Single driven mode, derived by hand below: with `w = A sin αx cos βy`,
//!   `F = EhA²/32 [β²/α² cos 2αx − α²/β² cos 2βy]`, `N̄_y = EhA²β²/8` (closure),
//!   the cubic force is `(Eh/16)(α⁴ + 3β⁴) A³ ∫∫φ²`, so
//!   `C̃ = C_1111/M_1 = E(α⁴ + 3β⁴)/(16ρ)`; 1e-12 relative. The `3β⁴` is
//!   `β⁴/2` from L(F, w) plus `β⁴` from the mean hoop tension of the closure
//!   condition (without it: α⁴ + β⁴). The one-mode equation is Duffing's,
//!   `q̈ + ω²q + C̃q³ = 0`, whose exact frequency from q(0) = a is
//!   `ω_NL = πΩ/(2K(k))`, `Ω² = ω² + C̃a²`, `k² = C̃a²/(2Ω²)`; the RK4 +
//!   Hermite-crossing measurement must reproduce it to its O(dt⁴) error
//!   (measured 5e-6 at 100 steps per period, 3e-10 at 800: bounds 1e-5 and 1e-9).
//! - Potential: the Energy projection's tensors are the gradient of
//!   `U_b + U_m` evaluated from the fields (1e-12); the Galerkin projection's
//!   quadratic tensor is not exactly symmetric (boundary work of the mean
//!   in-plane conditions, see `Projection::Galerkin`): its asymmetry is bounded
//!   at the measured values (6.6e-5 for the seed (1, 23) basis, 5.6e-3 for n = 5
//!   with cos 2nθ). NOTE: the two projections' backbones differ by 2–14 % of
//!   ω_NL/ω − 1 at A/h = 1 (the ignored `backbone_tables` prints them).
//! - Energy: conserved by the Energy projection up to RK4's dissipation, which
//!   scales like (ω_max dt)⁵ per unit time: < 1e-8 over 100 lead periods from
//!   the quasi-static start at 150 steps per fastest period; the ratio of the
//!   drifts at 100 and 200 steps is 2⁵ = 32 within [20, 45].
//! - Small amplitude: one-harmonic balance (Lindstedt, non-lead coordinates
//!   slaved) vs RK4 from the quasi-static start at A/h = 0.05, measured over 24
//!   periods (the static start is not the slaved periodic state, so the cos 2nθ
//!   term of the thick shell, ω_s ≈ 2.5ω, beats; the window error falls like
//!   1/periods: 4e-3 at 6 periods, 2.5e-4 at 24): bound 1e-3 of ω_NL/ω − 1.
//! - Known physics (Evensen 1967; Dowell & Ventres 1968; Amabili & Païdoussis
//!   2003): one mode hardens, the axisymmetric terms make the seed shell's
//!   (1, 23) mode soften at small amplitude. Qualitative: signs only.

use shellflutter::reference::donnell_backbone::*;
use std::f64::consts::PI;

const SEED: DonnellShell = DonnellShell::OLSON_FUNG;
const THICK: DonnellShell = DonnellShell {
    h: 0.08,
    ..DonnellShell::OLSON_FUNG
};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Complete elliptic integral of the first kind by the arithmetic–geometric mean.
fn elliptic_k(k2: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k2).sqrt());
    for _ in 0..40 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        a = an;
        b = bn;
    }
    PI / (2.0 * a)
}

#[test]
fn linear_frequencies_equal_donnell_closed_form() {
    for shell in [SEED, THICK] {
        for n in [1u32, 5, 10, 23, 40] {
            for m in [1u32, 2, 3] {
                let basis = DonnellBasis {
                    axial_driven: vec![m],
                    ..DonnellBasis::driven_only(n)
                };
                let eq = modal_equations(&shell, &basis).unwrap();
                let w = eq.linear_omegas()[0];
                let exact = donnell_linear_omega(&shell, m, n);
                assert!(
                    rel(w, exact) < 1e-12,
                    "h {} n {n} m {m}: {w} vs {exact}",
                    shell.h
                );
            }
        }
        let eq = modal_equations(&shell, &DonnellBasis::with_axisymmetric(23, 4, true)).unwrap();
        let om = eq.linear_omegas();
        for (i, md) in eq.modes.iter().enumerate() {
            if md.kind == ModeKind::Axisymmetric {
                let a = md.m as f64 * PI / shell.l;
                let exact = ((shell.bending_stiffness() * a.powi(4)
                    + shell.e * shell.h / (shell.r * shell.r))
                    / (shell.rho * shell.h))
                    .sqrt();
                assert!(
                    rel(om[i], exact) < 1e-12,
                    "axisymmetric k {}: {} vs {exact}",
                    md.m,
                    om[i]
                );
            }
        }
        // The linear part of the closure force vanishes (N_y = E h w/R for the axisymmetric terms).
        for v in &eq.nbar1 {
            assert!(v.abs() < 1e-12 * shell.e * shell.h / shell.r, "nbar1 {v}");
        }
    }
    // Seed shell (1, 23): Donnell 226.293 Hz (Sanders' exact 3×3, src/reference/ss_closed_form.rs: 225.652 Hz).
    let f = donnell_linear_omega(&SEED, 1, 23) / (2.0 * PI);
    assert!((f - 226.2928037).abs() < 1e-6, "{f}");
}

#[test]
fn single_mode_cubic_coefficient_and_duffing_period() {
    for shell in [SEED, THICK] {
        for (m, n) in [(1u32, 23u32), (1, 5), (2, 10)] {
            for proj in [Projection::Energy, Projection::Galerkin] {
                let basis = DonnellBasis {
                    axial_driven: vec![m],
                    ..DonnellBasis::driven_only(n)
                };
                let eq = modal_equations_with(&shell, &basis, proj).unwrap();
                let (a, b) = (m as f64 * PI / shell.l, n as f64 / shell.r);
                let exact = shell.e * (a.powi(4) + 3.0 * b.powi(4)) / (16.0 * shell.rho);
                let c = eq.cubic_normalised(0, 0, 0, 0);
                assert!(
                    rel(c, exact) < 1e-12,
                    "{proj:?} m {m} n {n}: C̃ {c} vs {exact}"
                );
                assert_eq!(eq.quadratic_normalised(0, 0, 0), 0.0);
            }
        }
    }
    // Duffing's exact frequency vs the RK4 crossing measurement, seed (1, 23), A/h = 1.
    let eq = modal_equations(&SEED, &DonnellBasis::driven_only(23)).unwrap();
    let w = eq.linear_omegas()[0];
    let c = eq.cubic_normalised(0, 0, 0, 0);
    for (a_over_h, spp, tol) in [(1.0, 100usize, 1e-5), (1.0, 800, 1e-9), (0.3, 100, 1e-5)] {
        let a = a_over_h * SEED.h;
        let om2 = w * w + c * a * a;
        let exact = PI * om2.sqrt() / (2.0 * elliptic_k(c * a * a / (2.0 * om2))) / w;
        let p = eq
            .backbone_point(
                a_over_h,
                &BackboneOptions {
                    steps_per_period: spp,
                    ..Default::default()
                },
            )
            .unwrap();
        assert!(p.ratio > 1.0, "one driven mode must harden");
        assert!(
            rel(p.ratio, exact) < tol,
            "A/h {a_over_h} spp {spp}: RK4 {} exact {exact}",
            p.ratio
        );
        let hb = lindstedt_ratio(&eq, a_over_h);
        if a_over_h < 0.5 {
            // O(A²) Lindstedt vs the exact: next order relative O(C̃a²/ω²).
            assert!(
                rel(hb - 1.0, exact - 1.0) < 5.0 * c * a * a / (w * w),
                "Lindstedt {hb} exact {exact}"
            );
        }
    }
}

#[test]
fn tensors_are_the_gradient_of_the_strain_energy() {
    let mut basis = DonnellBasis::with_axisymmetric(5, 3, true);
    basis.second_harmonic = vec![1];
    for shell in [SEED, THICK] {
        let eq = modal_equations_with(&shell, &basis, Projection::Energy).unwrap();
        let (aq, ac) = eq.potential_asymmetry();
        assert!(
            aq < 1e-13 && ac < 1e-13,
            "Energy projection asymmetry {aq:e} {ac:e}"
        );
        let n = eq.len();
        let q: Vec<f64> = (0..n).map(|i| shell.h * (0.7 - 0.23 * i as f64)).collect();
        let (v, u) = (eq.potential(&q), eq.strain_energy(&q));
        assert!(rel(v, u) < 1e-12, "V {v} vs U_b + U_m {u}");
        // Force = gradient of the field energy (central differences, error O(δ²)).
        let mut f = vec![0.0; n];
        eq.force(&q, true, &mut f);
        let fmax = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..n {
            let d = 1e-4 * shell.h;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += d;
            qm[i] -= d;
            let g = (eq.strain_energy(&qp) - eq.strain_energy(&qm)) / (2.0 * d);
            assert!(
                (g - f[i]).abs() < 1e-7 * fmax,
                "i {i}: dU/dq {g} vs f {}",
                f[i]
            );
        }
        // Galerkin: same K and C, Q nearly symmetric (boundary work of the mean end conditions).
        let gal = modal_equations_with(&shell, &basis, Projection::Galerkin).unwrap();
        let (gq, gc) = gal.potential_asymmetry();
        assert!(gc < 1e-13, "Galerkin cubic asymmetry {gc:e}");
        // Measured 5.58e-3 (n = 5 with cos 2nθ, both shells): a property of the
        // Galerkin projection, not an error of the algebra (the Energy tensors above are exact).
        assert!(
            gq > 1e-4 && gq < 1e-2,
            "Galerkin quadratic asymmetry {gq:e}"
        );
        assert_eq!(gal.stiffness, eq.stiffness);
        let cmax = eq.cubic.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let dc = eq
            .cubic
            .iter()
            .zip(&gal.cubic)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            dc < 1e-12 * cmax,
            "Galerkin and Energy cubic tensors differ by {dc:e} of {cmax:e}"
        );
    }
    // Seed (1, 23) with 3 axisymmetric terms and companion: measured 6.59e-5.
    let gal = modal_equations_with(
        &SEED,
        &DonnellBasis::with_axisymmetric(23, 3, true),
        Projection::Galerkin,
    )
    .unwrap();
    let (gq, _) = gal.potential_asymmetry();
    assert!(gq < 1e-4, "Galerkin quadratic asymmetry {gq:e}");
}

#[test]
fn companion_stays_at_rest_from_a_standing_wave() {
    // The companion's forces vanish identically while it is zero (odd powers of sin nθ):
    // the standing wave is an invariant subspace and the backbone is the same.
    let opts = BackboneOptions::default();
    let with = modal_equations(&SEED, &DonnellBasis::with_axisymmetric(23, 3, true)).unwrap();
    let without = modal_equations(&SEED, &DonnellBasis::with_axisymmetric(23, 3, false)).unwrap();
    for a in [0.5, 2.0] {
        let p = with.backbone_point(a, &opts).unwrap();
        let q = without.backbone_point(a, &opts).unwrap();
        assert!(
            rel(p.ratio, q.ratio) < 1e-14,
            "A/h {a}: {} vs {}",
            p.ratio,
            q.ratio
        );
    }
}

#[test]
fn axisymmetric_terms_make_the_seed_shell_soften() {
    let single = modal_equations(&SEED, &DonnellBasis::driven_only(23)).unwrap();
    let full = modal_equations(&SEED, &DonnellBasis::with_axisymmetric(23, 3, true)).unwrap();
    let qs = BackboneOptions {
        start: Start::QuasiStatic,
        ..Default::default()
    };
    for a in [0.1, 0.5] {
        let one = single
            .backbone_point(a, &BackboneOptions::default())
            .unwrap()
            .ratio;
        assert!(one > 1.0, "single mode at A/h {a}: {one}");
        for opts in [BackboneOptions::default(), qs] {
            let r = full.backbone_point(a, &opts).unwrap().ratio;
            assert!(r < 1.0, "{:?} at A/h {a}: {r} should soften", opts.start);
        }
    }
    // Thick shell h/R = 0.01, (1, 5) at its lowest frequency: softens too.
    let thick = modal_equations(&THICK, &DonnellBasis::with_axisymmetric(5, 3, true)).unwrap();
    assert!(thick.backbone_point(0.5, &qs).unwrap().ratio < 1.0);
}

#[test]
fn lindstedt_matches_rk4_at_small_amplitude() {
    for (shell, n) in [(SEED, 23u32), (THICK, 5)] {
        let mut basis = DonnellBasis::with_axisymmetric(n, 3, true);
        basis.second_harmonic = vec![1];
        let eq = modal_equations(&shell, &basis).unwrap();
        let a = 0.05;
        let p = eq
            .backbone_point(
                a,
                &BackboneOptions {
                    start: Start::QuasiStatic,
                    periods: 24,
                    ..Default::default()
                },
            )
            .unwrap();
        let hb = lindstedt_ratio(&eq, a);
        let e = rel(p.ratio - 1.0, hb - 1.0);
        assert!(
            e < 1e-3,
            "h {}: RK4 {} vs Lindstedt {hb}: {e:e}",
            shell.h,
            p.ratio
        );
    }
}

#[test]
fn energy_is_conserved_and_rk4_converges() {
    let eq = modal_equations(&SEED, &DonnellBasis::with_axisymmetric(23, 3, true)).unwrap();
    let n = eq.len();
    let period = 2.0 * PI / eq.linear_omegas()[0];
    let run = |start: Start, spp: usize| {
        let dt = eq.step_size(spp);
        let mut y0 = vec![0.0; 2 * n];
        match start {
            Start::LeadOnly => y0[0] = SEED.h,
            Start::QuasiStatic => y0[..n].copy_from_slice(&eq.quasi_static_start(SEED.h).unwrap()),
        }
        eq.energy_drift(&y0, dt, (100.0 * period / dt).ceil() as usize)
    };
    let d = run(Start::QuasiStatic, 150);
    assert!(
        d < 1e-8,
        "quasi-static start, 150 steps per fastest period: drift {d:e} over 100 periods"
    );
    // From the kernel's start the breathing terms ring at ω_s and RK4 damps them like (ω_s dt)⁵.
    let (d1, d2) = (run(Start::LeadOnly, 100), run(Start::LeadOnly, 200));
    assert!(
        (20.0..45.0).contains(&(d1 / d2)),
        "drift ratio {} ({d1:e}, {d2:e})",
        d1 / d2
    );
    // Step convergence of the measured ratio: O(dt⁴), so halving dt divides the change by ~16.
    let r: Vec<f64> = [100usize, 200, 400]
        .iter()
        .map(|&spp| {
            eq.backbone_point(
                1.0,
                &BackboneOptions {
                    steps_per_period: spp,
                    ..Default::default()
                },
            )
            .unwrap()
            .ratio
        })
        .collect();
    let (c1, c2) = ((r[0] - r[1]).abs(), (r[1] - r[2]).abs());
    assert!(
        c1 < 1e-7 && (8.0..40.0).contains(&(c1 / c2)),
        "ratios {r:?}: changes {c1:e} {c2:e}"
    );
}

#[test]
fn bad_input_is_rejected_with_the_value() {
    let bad_h = DonnellShell { h: 0.0, ..SEED };
    assert_eq!(
        modal_equations(&bad_h, &DonnellBasis::driven_only(23)).unwrap_err(),
        DonnellError::InvalidShell {
            field: "h",
            value: 0.0
        }
    );
    let bad_nu = DonnellShell { nu: 0.5, ..SEED };
    assert!(matches!(
        modal_equations(&bad_nu, &DonnellBasis::driven_only(23)),
        Err(DonnellError::InvalidShell { field: "nu", .. })
    ));
    for basis in [
        DonnellBasis::driven_only(0),
        DonnellBasis {
            axial_driven: vec![],
            ..DonnellBasis::driven_only(23)
        },
        DonnellBasis {
            axial_driven: vec![1, 1],
            ..DonnellBasis::driven_only(23)
        },
        DonnellBasis {
            axisymmetric: vec![0],
            ..DonnellBasis::driven_only(23)
        },
    ] {
        assert!(
            matches!(
                modal_equations(&SEED, &basis),
                Err(DonnellError::InvalidBasis { .. })
            ),
            "{basis:?}"
        );
    }
    let eq = modal_equations(&SEED, &DonnellBasis::driven_only(23)).unwrap();
    assert!(matches!(
        eq.backbone_point(0.0, &BackboneOptions::default()),
        Err(DonnellError::InvalidOption {
            field: "a_over_h",
            ..
        })
    ));
    assert!(matches!(
        eq.backbone_point(
            1.0,
            &BackboneOptions {
                periods: 0,
                ..Default::default()
            }
        ),
        Err(DonnellError::InvalidOption {
            field: "periods",
            ..
        })
    ));
}
