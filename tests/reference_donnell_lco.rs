//! The independent limit-cycle reference (`src/reference/donnell_lco.rs`):
//! its own consistency (fast), and the seed shell's standing-wave branch on
//! the kernel's comparison basis (ignored: the numbers of docs/validation.md).

use shellflutter::reference::donnell_backbone::{DonnellBasis, DonnellShell};
use shellflutter::reference::donnell_lco::{LcoModel, LcoOptions, PistonFlow};
use std::time::Instant;

/// 4 axial modes of cos nθ, 2 of cos 2nθ, `k` axisymmetric sin kξ (k = 1..).
fn comparison_basis(n: u32, axial: u32, double: u32, axisymmetric: u32) -> DonnellBasis {
    DonnellBasis {
        n,
        axial_driven: (1..=axial).collect(),
        companion: false,
        axisymmetric: (1..=axisymmetric).collect(),
        second_harmonic: (1..=double).collect(),
    }
}

#[test]
#[ignore]
fn seed_n24_pm0_branch() {
    let t0 = Instant::now();
    let model = LcoModel::new(
        &DonnellShell::OLSON_FUNG,
        &comparison_basis(24, 4, 2, 12),
        PistonFlow::SEED,
        LcoOptions {
            axisymmetric_linear_piston: std::env::var("LCO_NO_AXI_PISTON").is_err(),
            ..LcoOptions::default()
        },
    )
    .unwrap();
    eprintln!("model built in {:.1} s", t0.elapsed().as_secs_f64());
    let br = model.branch(4.0, 0.1, 3.6).unwrap();
    let pc = br.hopf.p_inf;
    eprintln!(
        "p_c = {pc:.6} psi, {:.3} Hz ({:.1} s)",
        br.hopf.omega / (2.0 * std::f64::consts::PI),
        t0.elapsed().as_secs_f64()
    );
    for o in br.orbits.iter().step_by(4) {
        eprintln!(
            "a0 {:.3} A/h {:.4} p/pc {:.5} f {:.3} it {} share {:.1e}",
            o.a0,
            o.amplitude,
            o.p_inf / pc,
            o.omega / (2.0 * std::f64::consts::PI),
            o.iterations,
            o.top_share
        );
    }
    let fold = model.fold(&br).unwrap();
    eprintln!("fold p/pc {:.6} A/h {:.4}", fold.p_inf / pc, fold.amplitude);
    for r in [0.85, 0.90, 0.95] {
        let o = model.orbit_at(&br, fold.a0, r * pc).unwrap();
        let fm = model.floquet_max(&o, 400).unwrap();
        eprintln!("p/pc {r}: A/h {:.4} floquet_max {fm:.6}", o.amplitude);
    }
    eprintln!("total {:.1} s", t0.elapsed().as_secs_f64());
}

/// A small basis of the same families: (1, 2) × cos nθ, 1 × cos 2nθ, k = 1..4 axisymmetric.
fn small_model(harmonics: usize) -> LcoModel {
    LcoModel::new(
        &DonnellShell::OLSON_FUNG,
        &comparison_basis(24, 2, 1, 4),
        PistonFlow::SEED,
        LcoOptions {
            harmonics,
            ..LcoOptions::default()
        },
    )
    .unwrap()
}

/// The closed-form integrals of products of sines and cosines against a
/// midpoint rule of 20000 points (error ~1e-8 for these degrees).
#[test]
fn trigonometric_product_integrals_match_quadrature() {
    use shellflutter::reference::donnell_backbone::Wave;
    use shellflutter::reference::donnell_lco::trig_product_integral;
    let cases: [&[(u32, Wave)]; 4] = [
        &[(1, Wave::Sin), (2, Wave::Cos)],
        &[(3, Wave::Sin), (1, Wave::Sin), (2, Wave::Cos)],
        &[
            (1, Wave::Sin),
            (1, Wave::Cos),
            (4, Wave::Cos),
            (2, Wave::Sin),
        ],
        &[
            (5, Wave::Sin),
            (2, Wave::Sin),
            (3, Wave::Sin),
            (2, Wave::Cos),
        ],
    ];
    for half in [true, false] {
        let span = if half {
            std::f64::consts::PI
        } else {
            2.0 * std::f64::consts::PI
        };
        for f in cases {
            let n = 20000;
            let h = span / n as f64;
            let num: f64 = (0..n)
                .map(|s| {
                    let t = (s as f64 + 0.5) * h;
                    f.iter()
                        .map(|&(k, w)| match w {
                            Wave::Sin => (k as f64 * t).sin(),
                            Wave::Cos => (k as f64 * t).cos(),
                        })
                        .product::<f64>()
                        * h
                })
                .sum();
            let exact = trig_product_integral(f, half);
            assert!(
                (num - exact).abs() < 1e-7,
                "{f:?} half {half}: {exact} vs {num}"
            );
        }
    }
}

/// The reduced field's Jacobian (implicit functions through the condensed
/// coordinates) and ∂/∂p∞ against central differences of the field: 1e-6 of
/// the largest entry (differences of step 1e-5 h, 1e-6 p∞; round-off ~1e-9).
#[test]
fn reduced_field_jacobian_matches_differences() {
    let m = small_model(8);
    let nd = m.dynamic.len();
    let h = m.h();
    let w = m.equations.linear_omegas()[0];
    let yd: Vec<f64> = (0..2 * nd)
        .map(|k| {
            let s = if k < nd { h } else { h * w };
            s * [1.7, -0.3, 0.4, 0.2, -0.5, 0.1][k]
        })
        .collect();
    let p = 0.5;
    let f = m.field(p, &yd, &[]).unwrap();
    let big = (0..nd)
        .flat_map(|r| (0..2 * nd).map(move |c| (r, c)))
        .fold(0.0f64, |a, (r, c)| {
            a.max(f.jac[(r, c)].abs() * if c < nd { h } else { h * w })
        });
    for c in 0..2 * nd {
        let eps = if c < nd { 1e-5 * h } else { 1e-5 * h * w };
        let mut yp = yd.clone();
        yp[c] += eps;
        let mut ym = yd.clone();
        ym[c] -= eps;
        let (fp, fm) = (
            m.field(p, &yp, &f.qa).unwrap(),
            m.field(p, &ym, &f.qa).unwrap(),
        );
        for r in 0..nd {
            let fd = (fp.acc[r] - fm.acc[r]) / (2.0 * eps);
            let scale = if c < nd { h } else { h * w };
            assert!(
                ((fd - f.jac[(r, c)]) * scale).abs() < 1e-6 * big,
                "d acc_{r} / d y_{c}: {} vs {fd}",
                f.jac[(r, c)]
            );
        }
    }
    let (fp, fm) = (
        m.field(p + 1e-6, &yd, &f.qa).unwrap(),
        m.field(p - 1e-6, &yd, &f.qa).unwrap(),
    );
    let accmax = f.acc.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for r in 0..nd {
        let fd = (fp.acc[r] - fm.acc[r]) / 2e-6;
        assert!(
            (fd - f.dp[r]).abs() < 1e-6 * accmax,
            "d acc_{r}/dp: {} vs {fd}",
            f.dp[r]
        );
    }
}

/// Orbits of the collocation: near the Hopf point p∞ − p_c and ω − ω_c grow
/// as a² (a = 0.01 and 0.02: ratio 4 within 1 %); an orbit of A/h = 1.5 is a
/// periodic solution of the reduced equations: one period of RK4 (4000 steps,
/// error ~1e-10) from its first sample returns to it within 1e-7 of its
/// amplitude; H = 8 and H = 12 give the same p∞ within 1e-9.
#[test]
fn collocation_orbits_are_periodic_solutions() {
    let m = small_model(8);
    let hopf = m.hopf(4.0).unwrap();
    let o1 = m.orbit(0.01, &m.hopf_guess(&hopf, 0.01)).unwrap();
    let o2 = m.orbit(0.02, &o1).unwrap();
    let (d1, d2) = (o1.p_inf - hopf.p_inf, o2.p_inf - hopf.p_inf);
    assert!(
        (d2 / d1 - 4.0).abs() < 0.01,
        "p∞ − p_c at a = 0.01, 0.02: {d1:e}, {d2:e}"
    );
    let (w1, w2) = (o1.omega - hopf.omega, o2.omega - hopf.omega);
    assert!(
        (w2 / w1 - 4.0).abs() < 0.01,
        "ω − ω_c at a = 0.01, 0.02: {w1:e}, {w2:e}"
    );
    let br = m.branch(4.0, 0.25, 1.5).unwrap();
    let o = br.orbits.last().unwrap();
    let nd = m.dynamic.len();
    let back = m.period_return(o, 4000).unwrap();
    let err = (0..nd).fold(0.0f64, |a, i| a.max((back[i] - o.q[i]).abs()));
    assert!(err < 1e-7 * o.amplitude * m.h(), "returns within {err:e}");
    let fine = small_model(12).orbit(o.a0, o).unwrap();
    assert!(
        (fine.p_inf / o.p_inf - 1.0).abs() < 1e-9,
        "{} vs {}",
        fine.p_inf,
        o.p_inf
    );
}
