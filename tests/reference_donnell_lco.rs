//! The independent limit-cycle reference (`src/reference/donnell_lco.rs`):
//! its own consistency (fast), and the seed shell's standing-wave branch on
//! the kernel's comparison basis (ignored: the numbers of docs/validation.md).

use shellflutter::reference::donnell_backbone::{DonnellBasis, DonnellShell};
use shellflutter::reference::donnell_inplane::InplaneSeries;
use shellflutter::reference::donnell_lco::{InitialStress, LcoModel, LcoOptions, PistonFlow};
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

/// The reference's branch on the comparison basis (4 axial modes of cos nθ,
/// 2 of cos 2nθ, 12 axisymmetric), seed shell, n = 24, pm = 0: p_c, the fold
/// and A/h past it at 0.85, 0.90, 0.95 p_c with their Floquet multipliers.
/// `LCO_SANDERS=1` gives the non-axisymmetric modes Sanders' linear theory
/// with in-plane inertia, `LCO_DOUBLE=0` drops the cos 2nθ family,
/// `LCO_AXI=k` takes k axisymmetric modes, `LCO_NO_AXI_PISTON=1` drops the
/// linear piston stiffness of the axisymmetric rows, `LCO_INPLANE=J` takes
/// the displacement model of the in-plane field in J terms instead of the
/// stress function (docs/validation.md,
/// limit cycles against the Donnell reference). The numbers it prints
/// (defaults) reproduce the independent model of the same physics that
/// first measured the gap: p_c 0.57231 psi, fold between 0.80 and 0.81 p_c,
/// A/h 2.74 and 2.99 at 0.85 and 0.90 p_c; asserted to those digits.
#[test]
#[ignore]
fn seed_n24_pm0_branch() {
    let env = |k: &str, d: u32| std::env::var(k).map_or(d, |s| s.parse().unwrap());
    let t0 = Instant::now();
    let model = LcoModel::new(
        &DonnellShell::OLSON_FUNG,
        &comparison_basis(24, 4, env("LCO_DOUBLE", 2), env("LCO_AXI", 12)),
        PistonFlow::SEED,
        LcoOptions {
            axisymmetric_linear_piston: std::env::var("LCO_NO_AXI_PISTON").is_err(),
            sanders_linear: std::env::var("LCO_SANDERS").is_ok(),
            inplane: std::env::var("LCO_INPLANE").ok().map(|s| InplaneSeries {
                terms: s.parse().unwrap(),
            }),
            ..LcoOptions::default()
        },
    )
    .unwrap();
    let a_max = std::env::var("LCO_AMAX").map_or(3.6, |s| s.parse().unwrap());
    let br = model.branch(4.0, 0.1, a_max).unwrap();
    let pc = br.hopf.p_inf;
    println!(
        "p_c = {pc:.6} psi, {:.3} Hz",
        br.hopf.omega / (2.0 * std::f64::consts::PI)
    );
    for o in br.orbits.iter().step_by(2) {
        println!(
            "q_lead(0)/h {:.2}: A/h {:.4}, p/p_c {:.6}, {:.3} Hz, top harmonic share {:.1e}",
            o.a0,
            o.amplitude,
            o.p_inf / pc,
            o.omega / (2.0 * std::f64::consts::PI),
            o.top_share
        );
    }
    let fold = model.fold(&br).unwrap();
    println!(
        "fold: p/p_c {:.6}, A/h {:.4}",
        fold.p_inf / pc,
        fold.amplitude
    );
    let mut past = Vec::new();
    for r in [0.85, 0.90, 0.95] {
        match model.orbit_at(&br, fold.a0, r * pc) {
            Ok(o) => {
                let fm = model.floquet_max(&o, 400).unwrap();
                println!("p/p_c {r}: A/h {:.4}, floquet_max {fm:.6}", o.amplitude);
                past.push((o.amplitude, fm));
            }
            Err(e) => println!("p/p_c {r}: {e}"),
        }
    }
    println!("{:.0} s", t0.elapsed().as_secs_f64());
    if std::env::vars().all(|(k, _)| !k.starts_with("LCO_")) {
        assert!((pc - 0.57231).abs() < 1e-5, "{pc}");
        assert!(fold.p_inf / pc > 0.80 && fold.p_inf / pc < 0.81);
        assert!((past[0].0 - 2.74).abs() < 0.01 && (past[1].0 - 2.99).abs() < 0.01);
        assert!(past.iter().all(|&(_, fm)| fm < 1.0), "stable past the fold");
    }
}

/// The engine (through the binary, `studies/`-style file in a temporary
/// directory: 160 elements, the comparison basis, continuation step 0.05)
/// against the reference where the two models are the same physics: the
/// Hopf point with the reference's modes given Sanders' linear theory
/// (tolerance 1e-4; measured 2e-5), and the small-amplitude branch, where the
/// cubic terms decide, p/p_c at the engine's orbit nearest A/h = 0.5 against
/// the reference's orbit at that A/h (tolerance 1e-4; measured ~2e-5). Past
/// A/h ≈ 1 the two part (docs/validation.md): printed, not asserted.
#[test]
#[ignore]
fn engine_against_reference_n24_pm0() {
    let dir = std::env::temp_dir().join(format!("sf-donnell-lco-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let study = dir.join("n24.toml");
    std::fs::write(
        &study,
        r#"name = "donnell-lco-comparison"
analysis = "nonlinear"
[shell]
E = 16.0e6
nu = 0.35
h = 0.004
L = 15.4
R = 8.0
rho = 0.000833
ends = ["simply-supported", "simply-supported"]
elements = 160
damping_ratio = 0.0
[flow]
a_inf = 8400.0
gamma = 1.4
piston_order = 3
piston_model = "classical"
[grid]
n = [24]
pm = [0.0]
px = [0.0]
mach = [3.0]
[flutter]
p_inf_max = 4.0
[nonlinear]
model = "coupled"
structure = "donnell"
axial_modes = 4
double_modes = 2
axisymmetric_modes = 12
continuation_axisymmetric = "quasi-static"
lco = "continuation"
continuation_orbits = 90
continuation_step = 0.05
companions = false
waves = ["standing"]
steps_per_period = 100
"#,
    )
    .unwrap();
    let out = dir.join("n24.jsonl");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_shellflutter"))
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
        ])
        .status()
        .unwrap();
    assert!(status.success());
    let rec: serde_json::Value = serde_json::from_str(
        std::fs::read_to_string(&out)
            .unwrap()
            .lines()
            .next()
            .unwrap(),
    )
    .unwrap();
    let pc_e = rec["hopf_p_inf"].as_f64().unwrap();
    let branch = rec["branch"].as_array().unwrap();
    let model = LcoModel::new(
        &DonnellShell::OLSON_FUNG,
        &comparison_basis(24, 4, 2, 12),
        PistonFlow::SEED,
        LcoOptions {
            sanders_linear: true,
            ..LcoOptions::default()
        },
    )
    .unwrap();
    let hopf = model.hopf(4.0).unwrap();
    println!(
        "p_c: engine {pc_e:.6}, reference (Sanders linear) {:.6}",
        hopf.p_inf
    );
    assert!((hopf.p_inf / pc_e - 1.0).abs() < 1e-4);
    let mut last = model.orbit(0.05, &model.hopf_guess(&hopf, 0.05)).unwrap();
    for o in branch
        .iter()
        .step_by(10)
        .chain(std::iter::once(&branch[branch.len() - 1]))
    {
        let (p, a) = (
            o["p_inf"].as_f64().unwrap(),
            o["amplitude"].as_f64().unwrap(),
        );
        let guess = last.clone();
        let r = model.orbit(a, &guess).unwrap();
        println!(
            "A/h {a:.4}: engine p/p_c {:.6}, reference {:.6} (A/h {:.4}): {:+.2e}",
            p / pc_e,
            r.p_inf / hopf.p_inf,
            r.amplitude,
            p / pc_e - r.p_inf / hopf.p_inf
        );
        last = r;
    }
    let o = branch
        .iter()
        .min_by(|x, y| {
            let d = |v: &serde_json::Value| (v["amplitude"].as_f64().unwrap() - 0.5).abs();
            d(x).total_cmp(&d(y))
        })
        .unwrap();
    let (p, a) = (
        o["p_inf"].as_f64().unwrap(),
        o["amplitude"].as_f64().unwrap(),
    );
    let r = model.orbit(a, &model.hopf_guess(&hopf, a)).unwrap();
    let gap = p / pc_e - r.p_inf / hopf.p_inf;
    println!(
        "A/h {a:.4}: p/p_c engine {:.7}, reference {:.7}",
        p / pc_e,
        r.p_inf / hopf.p_inf
    );
    assert!(gap.abs() < 1e-4, "{gap:e}");
    std::fs::remove_dir_all(&dir).ok();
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

/// The two in-plane models of the reference on the comparison basis without
/// cos 2nθ, Sanders linear theory (n = 24, pm = 0): the stress function (end
/// conditions in the mean) and the displacement model (v = 0, N_x = 0 at the
/// ends pointwise, J = 48) give folds within 2e-3 in p/p_c (measured 0.805724
/// and 0.804773: 9.5e-4) and A/h at 0.90 p_c within 1e-2 (3.001 and 3.0068):
/// the end conditions do not explain the engine's −1.28e-2 (docs/validation.md).
/// About 2 min.
#[test]
#[ignore]
fn inplane_end_conditions_move_the_fold_little() {
    let run = |inplane| {
        let model = LcoModel::new(
            &DonnellShell::OLSON_FUNG,
            &comparison_basis(24, 4, 0, 12),
            PistonFlow::SEED,
            LcoOptions {
                sanders_linear: true,
                inplane,
                ..LcoOptions::default()
            },
        )
        .unwrap();
        let br = model.branch(4.0, 0.1, 3.6).unwrap();
        let pc = br.hopf.p_inf;
        let fold = model.fold(&br).unwrap();
        let at = model.orbit_at(&br, fold.a0, 0.90 * pc).unwrap();
        println!(
            "{inplane:?}: fold p/p_c {:.6} (A/h {:.4}), A/h at 0.90 p_c {:.4}",
            fold.p_inf / pc,
            fold.amplitude,
            at.amplitude
        );
        (fold.p_inf / pc, at.amplitude)
    };
    let (f_sf, a_sf) = run(None);
    let (f_d, a_d) = run(Some(InplaneSeries { terms: 48 }));
    assert!((f_sf - f_d).abs() < 2e-3, "folds {f_sf} vs {f_d}");
    assert!((a_sf - a_d).abs() < 1e-2, "A/h {a_sf} vs {a_d}");
}

/// The engine on the comparison basis (seed shell, wave number n, internal
/// pressure pm, 160 elements, 4 axial modes of cos nθ, 2 of cos 2nθ, 12
/// axisymmetric Ritz modes, Donnell strains, Legendre in-plane fields of
/// `inplane_degree`, 16 by default), with or without
/// `StructureOptions::static_inplane_modes`.
fn engine_comparison_system(
    n: usize,
    pm: f64,
    static_inplane_modes: bool,
    inplane_degree: usize,
) -> (
    shellflutter::nonlinear::NonlinearModalSystem,
    shellflutter::shell::StructuralSystem,
    shellflutter::nonlinear::StructureOptions,
) {
    use shellflutter::nonlinear::{
        BasisSpec, InplaneBasis, NonlinearModalSystem, NonlinearModel, NonlinearOptions,
        StructureOptions,
    };
    use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};
    let shell = shellflutter::samples::seed_shell();
    let mesh = Mesh::uniform(shell.length, 160).unwrap();
    let ends = Ends::both(EndCondition::SimplySupported);
    let sys = StructuralSystem::new(&shell, ends, &mesh, n).unwrap();
    let structure = StructureOptions {
        static_inplane_modes,
        inplane: InplaneBasis::Legendre {
            degree: inplane_degree,
        },
        ..StructureOptions::donnell()
    };
    let opts = NonlinearOptions {
        basis: BasisSpec {
            axial_modes: 4,
            companion: false,
            double_modes: Some(2),
            axisymmetric_modes: Some(12),
            ..Default::default()
        },
        structure,
        steps_per_period: Some(100),
        ..Default::default()
    };
    let m = NonlinearModalSystem::new(
        &sys,
        Prestress::new(pm, 0.0),
        &shellflutter::samples::seed_flow(),
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap();
    (m, sys, structure)
}

/// The dominant sine `sin(mπx/L)` of a mode's w and its sign.
fn dominant_sine(
    m: &shellflutter::nonlinear::NonlinearModalSystem,
    i: usize,
    length: f64,
) -> (u32, f64) {
    let c: Vec<f64> = (1..40u32)
        .map(|k| {
            let kk = k as f64 * std::f64::consts::PI / length;
            m.rule
                .x
                .iter()
                .zip(&m.rule.weight)
                .zip(&m.basis[i].w)
                .map(|((x, g), w)| 2.0 / length * w * (kk * x).sin() * g)
                .sum()
        })
        .collect();
    let j = (0..c.len())
        .max_by(|&a, &b| c[a].abs().total_cmp(&c[b].abs()))
        .unwrap();
    (j as u32 + 1, c[j].signum())
}

/// Why the engine's limit cycles sat 2.5 % below the reference's: its
/// Legendre in-plane fields are K-orthogonalised against FE modes whose
/// in-plane parts carry their inertia, so they hold radial displacement in
/// the shapes of the dynamic modes. With `static_inplane_modes` (each mode
/// given the static in-plane field of its own w first) they hold none, and
/// the lead row's `q_lead q_a²` terms (second differences of the modal
/// accelerations at p = 0, q_lead = 2h, q_a = ±0.3h) equal the reference's
/// (displacement in-plane model, J = 48, Sanders linear) within 1e-4 for
/// a = 1, 2, 3, 5 (measured ≤ 1.8e-6, as the `q_lead q_a` terms);
/// without it they differ by 119 %, 26 %, 9.3 %, 0.28 %. Also the condensed
/// fields' max |w| against their max |u|, |v|: measured 4.2e-2 without and
/// 1.6e-13 with (asserted < 1e-9). About 5 s.
#[test]
fn static_inplane_modes_give_the_reference_lead_row() {
    use shellflutter::nonlinear::model::structure::structure_fields;
    use shellflutter::reference::donnell_backbone::ModeKind;
    use shellflutter::shell::Prestress;
    use shellflutter::shell::element::{U, V, W};
    let h = 0.004;
    let reference = LcoModel::new(
        &DonnellShell::OLSON_FUNG,
        &comparison_basis(24, 4, 2, 12),
        PistonFlow::SEED,
        LcoOptions {
            sanders_linear: true,
            inplane: Some(InplaneSeries { terms: 48 }),
            ..LcoOptions::default()
        },
    )
    .unwrap();
    let nr = reference.equations.len();
    for static_inplane_modes in [false, true] {
        let (eng, sys, structure) = engine_comparison_system(24, 0.0, static_inplane_modes, 16);
        let (_, inplane) = structure_fields(
            &sys,
            Prestress::default(),
            &eng.rule,
            &eng.basis,
            &structure,
        )
        .unwrap();
        let w_share = inplane
            .iter()
            .map(|(f, _)| {
                let (mut w, mut uv) = (0.0f64, 0.0f64);
                for r in &f.raw {
                    w = w.max(r[W].abs());
                    uv = uv.max(r[U].abs()).max(r[V].abs());
                }
                w / uv
            })
            .fold(0.0, f64::max);
        println!(
            "static_inplane_modes {static_inplane_modes}: condensed fields' max |w|/max |u, v| {w_share:.2e}"
        );
        let ne = eng.basis.len();
        let length = sys.shell.length;
        let (m_lead, s_lead) = dominant_sine(&eng, 0, length);
        assert_eq!(m_lead, 1);
        let mut rels = Vec::new();
        for k in [1u32, 2, 3, 5] {
            let ie = (0..ne)
                .find(|&i| eng.basis[i].n == 0 && dominant_sine(&eng, i, length).0 == k)
                .unwrap();
            let s_a = dominant_sine(&eng, ie, length).1;
            let jr = (0..nr)
                .find(|&j| {
                    let md = &reference.equations.modes[j];
                    md.kind == ModeKind::Axisymmetric && md.m == k
                })
                .unwrap();
            // The lead's acceleration in both, at (q_lead, q_a).
            let lead_row = |ql: f64, qa: f64| -> (f64, f64) {
                let mut ye = vec![0.0; 2 * ne];
                ye[0] = s_lead * ql;
                ye[ie] = s_a * qa;
                let mut de = vec![0.0; 2 * ne];
                eng.coupled_rhs(0.0, true, &ye, &mut de);
                let mut yr = vec![0.0; 2 * nr];
                yr[0] = ql;
                yr[jr] = qa;
                (s_lead * de[ne], reference.accelerations(0.0, &yr)[0])
            };
            let (ql, qa) = (2.0 * h, 0.3 * h);
            let (mut even, mut odd) = ([0.0; 2], [0.0; 2]);
            for (sl, sa) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                let (e, r) = lead_row(sl * ql, sa * qa);
                even[0] += sl * e / 4.0;
                even[1] += sl * r / 4.0;
                odd[0] += sl * sa * e / 4.0;
                odd[1] += sl * sa * r / 4.0;
            }
            let (e0, r0) = lead_row(ql, 0.0);
            let (ce, cr) = (even[0] - e0, even[1] - r0);
            let rel = ce / cr - 1.0;
            println!(
                "  a = {k}: q_lead q_a² terms engine {ce:+.6e}, reference {cr:+.6e} ({rel:+.2e}); q_lead q_a engine {:+.6e}, reference {:+.6e}",
                odd[0], odd[1]
            );
            rels.push(rel);
        }
        if static_inplane_modes {
            assert!(w_share < 1e-9, "{w_share:e}");
            for r in &rels {
                assert!(r.abs() < 1e-4, "{rels:?}");
            }
        } else {
            // The shipped treatment: the a = 1, 2 terms far outside that tolerance.
            assert!(rels[0].abs() > 0.5 && rels[1].abs() > 0.1, "{rels:?}");
        }
    }
}

/// One model's standing-wave branch on the comparison basis: its linear
/// onset p_c (psi), the fold (p/p_c, A/h), and at each given p/p_c on the
/// branch past the fold the orbit's A/h, its largest non-trivial Floquet
/// multiplier |μ| and whether it is stable.
#[derive(Debug, Clone)]
struct BranchNumbers {
    p_c: f64,
    fold: f64,
    fold_amplitude: f64,
    past: Vec<f64>,
    floquet: Vec<f64>,
    stable: Vec<bool>,
}

/// The engine's branch (`engine_comparison_system`, quasi-static axisymmetric
/// family, continuation step 0.05, `orbits` orbits): fold by `fold_point`,
/// A/h and |μ| at each ratio by cubic Lagrange interpolation in p/p_c
/// through the 4 orbits around it, stable if the two orbits that bracket it are.
fn engine_branch(
    n: usize,
    pm: f64,
    static_inplane_modes: bool,
    inplane_degree: usize,
    orbits: usize,
    ratios: &[f64],
) -> BranchNumbers {
    use shellflutter::nonlinear::model::condensed::QuasiStaticAxisymmetric;
    use shellflutter::nonlinear::orbits::continuation::{
        ContinuationOptions, continue_branch, fold_point, hopf_point,
    };
    let (m, _, _) = engine_comparison_system(n, pm, static_inplane_modes, inplane_degree);
    let c = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
    let (pc, w) = hopf_point(&c, 4.0, 1e-10).unwrap();
    let copts = ContinuationOptions {
        orbits,
        step: 0.05,
        ..Default::default()
    };
    let b = continue_branch(&c, pc, w, &copts).unwrap();
    let k = (1..b.len() - 1)
        .find(|&k| b[k].p_inf < b[k - 1].p_inf && b[k].p_inf <= b[k + 1].p_inf)
        .expect("a fold on the engine's branch");
    let f = fold_point(&c, &b, k, pc, w, &copts).unwrap();
    let p: Vec<f64> = b.iter().map(|o| o.p_inf / pc).collect();
    let mut out = BranchNumbers {
        p_c: pc,
        fold: f.p_inf / pc,
        fold_amplitude: f.amplitude,
        past: Vec::new(),
        floquet: Vec::new(),
        stable: Vec::new(),
    };
    for &r in ratios {
        let j = (k..b.len() - 1)
            .find(|&j| (p[j] - r) * (p[j + 1] - r) <= 0.0)
            .expect("the branch passes r");
        let lo = j.saturating_sub(1).max(k).min(b.len() - 4);
        let at = |value: &dyn Fn(usize) -> f64| -> f64 {
            (0..4)
                .map(|i| {
                    value(lo + i)
                        * (0..4)
                            .filter(|&q| q != i)
                            .map(|q| (r - p[lo + q]) / (p[lo + i] - p[lo + q]))
                            .product::<f64>()
                })
                .sum()
        };
        out.past.push(at(&|i| b[i].amplitude));
        out.floquet.push(at(&|i| b[i].floquet_max));
        out.stable.push(b[j].stable && b[j + 1].stable);
    }
    println!(
        "n {n}, pm {pm}, engine, static_inplane_modes {static_inplane_modes}, in-plane degree {inplane_degree}: p_c {:.6}, fold p/p_c {:.6} (A/h {:.4}), A/h past it {:.4?}, |μ| {:.6?}, stable {:?}",
        out.p_c, out.fold, out.fold_amplitude, out.past, out.floquet, out.stable
    );
    out
}

/// The reference's branch on the comparison basis (displacement in-plane
/// model, J = 48, Sanders linear theory, internal pressure pm), followed to
/// A/h = `a_max`; A/h at each ratio past the fold by `orbit_at`, |μ| by
/// its Floquet multipliers (stable below 1).
fn reference_branch(n: u32, pm: f64, a_max: f64, ratios: &[f64]) -> BranchNumbers {
    let model = LcoModel::new(
        &DonnellShell::OLSON_FUNG,
        &comparison_basis(n, 4, 2, 12),
        PistonFlow::SEED,
        LcoOptions {
            sanders_linear: true,
            inplane: Some(InplaneSeries { terms: 48 }),
            initial_stress: InitialStress { pm, px: 0.0 },
            ..LcoOptions::default()
        },
    )
    .unwrap();
    let br = model.branch(4.0, 0.1, a_max).unwrap();
    let pc = br.hopf.p_inf;
    let fold = model.fold(&br).unwrap();
    let mut out = BranchNumbers {
        p_c: pc,
        fold: fold.p_inf / pc,
        fold_amplitude: fold.amplitude,
        past: Vec::new(),
        floquet: Vec::new(),
        stable: Vec::new(),
    };
    for &r in ratios {
        let o = model.orbit_at(&br, fold.a0, r * pc).unwrap();
        let fm = model.floquet_max(&o, 400).unwrap();
        out.past.push(o.amplitude);
        out.floquet.push(fm);
        out.stable.push(fm < 1.0);
    }
    println!(
        "n {n}, pm {pm}, reference: p_c {:.6}, fold p/p_c {:.6} (A/h {:.4}), A/h past it {:.4?}, |μ| {:.6?}",
        out.p_c, out.fold, out.fold_amplitude, out.past, out.floquet
    );
    out
}

/// The engine's standing-wave branch with `static_inplane_modes` against the
/// reference's (displacement in-plane model, J = 48, Sanders linear; the
/// same v = 0, N_x = 0 ends as the engine) on the comparison basis, n = 24
/// and 21: the fold within 1e-3 in p/p_c and A/h at 0.85, 0.90, 0.95 p_c
/// within 1e-2, both branches stable there. Measured, engine against reference: n = 24 fold 0.807802 and
/// 0.807535, A/h 2.7420/2.9920/3.1715 and 2.7448/2.9943/3.1737; n = 21 fold
/// 0.724644 and 0.724304, A/h 4.3634/4.5631/4.7184 and 4.3670/4.5666/4.7217.
/// Without the option the engine's folds are 0.788227 and 0.690769
/// (printed). Each model's p/p_c is against its own linear onset. About 2 min.
#[test]
#[ignore]
fn static_inplane_modes_close_the_fold_gap() {
    let ratios = [0.85, 0.90, 0.95];
    // (n, engine orbits, reference's largest A/h): enough to pass 0.95 p_c.
    for (n, orbits, a_max) in [(24, 90, 3.6), (21, 140, 5.0)] {
        let shipped = engine_branch(n, 0.0, false, 16, orbits, &ratios);
        let e = engine_branch(n, 0.0, true, 16, orbits, &ratios);
        let r = reference_branch(n as u32, 0.0, a_max, &ratios);
        println!(
            "n {n}, fold: engine − reference {:+.2e} (shipped treatment {:+.2e})",
            e.fold - r.fold,
            shipped.fold - r.fold
        );
        assert!((e.fold - r.fold).abs() < 1e-3, "n {n}");
        for x in [&shipped, &e, &r] {
            assert!(x.stable.iter().all(|&s| s), "n {n}: unstable {x:?}");
        }
        for (a, b) in e.past.iter().zip(&r.past) {
            assert!((a - b).abs() < 1e-2, "n {n}: {:?} vs {:?}", e.past, r.past);
        }
    }
}

/// The reference on the comparison basis at n = 26 with internal pressure
/// (Donnell linear theory unless `sanders_linear`).
fn pressurised_reference(pm: f64, sanders_linear: bool) -> LcoModel {
    LcoModel::new(
        &DonnellShell::OLSON_FUNG,
        &comparison_basis(26, 4, 2, 12),
        PistonFlow::SEED,
        LcoOptions {
            sanders_linear,
            initial_stress: InitialStress { pm, px: 0.0 },
            ..LcoOptions::default()
        },
    )
    .unwrap()
}

/// The geometric stiffness of the prestress in the reference (pm = 0.5 psi,
/// px = 20 lbf, n = 26, the 4 + 2 + 12 comparison basis) against the
/// integrals of the slopes, `∫∫ [N̄x φ_i,x φ_j,x + N̄θ φ_i,θ φ_j,θ / R²] dA`
/// by products of sines and cosines, every (i, j): the change of K equals
/// them within 1e-12 of the largest (closed form, round-off only; the
/// off-diagonal ones vanish). Then the lead mode sin ξ cos 26θ with Donnell
/// linear theory against Sanders' closed form with prestress
/// (ss_closed_form, seed Eq. 9–11): Donnell's frequency lies 2.2e-3 above
/// Sanders' at pm = 0 (the shallow shell and the in-plane inertia it drops,
/// O(1/n²)), asserted < 3e-3 at pm = 0.5; the prestress must not widen the
/// gap (< 1e-4; measured 2.225e-3 and 2.226e-3). The ω² it adds differs by
/// 4.5e-3 (Donnell above): Sanders loads the rotation (v − w,θ)/R, whose v
/// (B = −0.0385 of w) lowers it by 2B/n = 3.0e-3, and its in-plane inertia
/// (1 + A² + B²) by 1.5e-3; asserted < 6e-3.
#[test]
fn initial_stress_against_slopes_and_sanders_n26() {
    use shellflutter::reference::donnell_backbone::Wave;
    use shellflutter::reference::donnell_lco::trig_product_integral;
    use shellflutter::reference::{RefShell, ss_frequencies_hz};
    use std::f64::consts::PI;
    let stress = InitialStress { pm: 0.5, px: 20.0 };
    let build = |initial_stress| {
        LcoModel::new(
            &DonnellShell::OLSON_FUNG,
            &comparison_basis(26, 4, 2, 12),
            PistonFlow::SEED,
            LcoOptions {
                initial_stress,
                ..LcoOptions::default()
            },
        )
        .unwrap()
    };
    let (plain, loaded) = (build(InitialStress::default()), build(stress));
    let s = DonnellShell::OLSON_FUNG;
    let (nx, nt) = (-stress.px / (2.0 * PI * s.r), stress.pm * s.r);
    let modes = &plain.equations.modes;
    let nm = modes.len();
    let kappa = PI / s.l;
    // ∫∫ f g dA = (L/π) R ∫₀^π dξ ∫₀^{2π} dθ.
    let area = |x: [(u32, Wave); 2], t: [(u32, Wave); 2]| {
        s.l / PI * s.r * trig_product_integral(&x, true) * trig_product_integral(&t, false)
    };
    let dtheta = |w: Wave| match w {
        Wave::Cos => Wave::Sin,
        Wave::Sin => Wave::Cos,
    };
    let mut expected = vec![0.0; nm * nm];
    for i in 0..nm {
        for j in 0..nm {
            let (a, b) = (modes[i], modes[j]);
            let slope_x = area(
                [(a.m, Wave::Cos), (b.m, Wave::Cos)],
                [(a.p, a.theta), (b.p, b.theta)],
            ) * (a.m as f64 * kappa)
                * (b.m as f64 * kappa);
            // φ,θ of cos pθ is −p sin pθ, of sin pθ p cos pθ: the signs of a pair
            // from the same family multiply to +1, and different families vanish.
            let sign = if a.theta == b.theta { 1.0 } else { -1.0 };
            let slope_t =
                sign * area(
                    [(a.m, Wave::Sin), (b.m, Wave::Sin)],
                    [(a.p, dtheta(a.theta)), (b.p, dtheta(b.theta))],
                ) * (a.p as f64)
                    * (b.p as f64)
                    / (s.r * s.r);
            expected[i * nm + j] = nx * slope_x + nt * slope_t;
        }
    }
    let big = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..nm * nm {
        let added = loaded.equations.stiffness[k] - plain.equations.stiffness[k];
        assert!(
            (added - expected[k]).abs() < 1e-12 * big,
            "K_G({}, {}): {added} vs {}",
            k / nm,
            k % nm,
            expected[k]
        );
    }
    let hz = |m: &LcoModel| m.equations.linear_omegas()[0] / (2.0 * PI);
    let gap = |pm: f64| {
        let d = hz(&pressurised_reference(pm, false));
        let sd = ss_frequencies_hz(&RefShell::OLSON_FUNG, 26, 1, pm, 0.0)[0];
        println!(
            "pm {pm}: sin ξ cos 26θ Donnell {d:.4} Hz, Sanders {sd:.4} Hz: {:+.3e}",
            d / sd - 1.0
        );
        (d, sd)
    };
    let ((d0, s0), (d1, s1)) = (gap(0.0), gap(0.5));
    let (g0, g1) = (d0 / s0 - 1.0, d1 / s1 - 1.0);
    let inc = (d1 * d1 - d0 * d0) / (s1 * s1 - s0 * s0) - 1.0;
    println!("prestress share of ω²: Donnell / Sanders − 1 = {inc:+.3e}");
    assert!(g1.abs() < 3e-3, "{g1:e}");
    assert!((g1 - g0).abs() < 1e-4, "{g0:e} → {g1:e}");
    assert!(inc.abs() < 6e-3, "{inc:e}");
}

/// The linear flutter onset at n = 26, pm = 0.5 psi: the engine (comparison
/// basis, static in-plane modes, its FE modes prestressed by seed Eq. 9–11)
/// against the reference with Sanders' prestressed linear theory, within 1e-4
/// (the same physics; measured 2e-5 at n = 24, pm = 0; here 0.980477 and
/// 0.980443 psi, −3.5e-5, 651.32 Hz both); the reference with Donnell's
/// linear theory is printed with its gap, asserted below 1e-2 (its modal ω²
/// lie ~4e-3 above Sanders', see the test above; measured 0.981747 psi,
/// +1.30e-3). About 5 s.
#[test]
fn initial_stress_hopf_against_engine_n26() {
    use shellflutter::nonlinear::model::condensed::QuasiStaticAxisymmetric;
    use shellflutter::nonlinear::orbits::continuation::hopf_point;
    let (m, _, _) = engine_comparison_system(26, 0.5, true, 16);
    let c = QuasiStaticAxisymmetric::new(&m, 100).unwrap();
    let (pc_e, w_e) = hopf_point(&c, 4.0, 1e-10).unwrap();
    let sanders = pressurised_reference(0.5, true).hopf(4.0).unwrap();
    let donnell = pressurised_reference(0.5, false).hopf(4.0).unwrap();
    let two_pi = 2.0 * std::f64::consts::PI;
    println!(
        "p_c: engine {pc_e:.6} psi ({:.3} Hz), reference Sanders linear {:.6} ({:.3} Hz, {:+.2e}), Donnell linear {:.6} ({:.3} Hz, {:+.2e})",
        w_e / two_pi,
        sanders.p_inf,
        sanders.omega / two_pi,
        sanders.p_inf / pc_e - 1.0,
        donnell.p_inf,
        donnell.omega / two_pi,
        donnell.p_inf / pc_e - 1.0
    );
    assert!((sanders.p_inf / pc_e - 1.0).abs() < 1e-4);
    assert!((donnell.p_inf / pc_e - 1.0).abs() < 1e-2);
}

/// The comparison of `static_inplane_modes_close_the_fold_gap` with internal
/// pressure: n = 26, pm = 0.5 psi, the engine's structure (FE modes, Ritz
/// axisymmetric modes and in-plane fields) built with the prestress, the
/// reference given its Donnell geometric stiffness and Sanders' prestressed
/// linear theory. The linear onsets within 1e-4, the fold within 1e-3 in
/// p/p_c, and at 0.85, 0.90, 0.95 p_c on the upper branch past it A/h within
/// 1e-2 and |μ| within 1e-3, the engine's in-plane fields of Legendre
/// degree 32. Measured, engine against reference: p_c 0.980477 and 0.980443
/// psi (+3.5e-5), fold 0.821367 (A/h 0.6883) and 0.821289 (0.6890), +7.8e-5;
/// A/h 1.0646/1.3455/1.5854 and 1.0657/1.3462/1.5859 (≤ 1.1e-3); |μ|
/// 1.022748/1.020040/1.013114 and 1.022744/1.020032/1.013104 (≤ 1e-5).
///
/// On this basis (no damping) the upper branch is not stable anywhere: a
/// multiplier stays outside the unit circle from the fold to A/h 2.6 in
/// both models (|μ| 1.001–1.023, asserted > 1 at the three pressures), so
/// the comparison is of the unstable orbits there.
///
/// At the default degree 16 the engine's fold lies +2.3e-2 above the
/// reference's (printed, not asserted): this Hopf point is strongly
/// subcritical ((p/p_c − 1)/(A/h)² = −2.3 at small A against −0.069 at
/// pm = 0), its fold at A/h ≈ 0.69 hangs on the top axisymmetric modes
/// (10 → 12 of them move the reference's fold from 0.964 to 0.821), and
/// the in-plane fields of their products with the lead (up to sin 13ξ) need
/// more than degree 16. Degree 16 / 24 / 32 / 40: fold 0.844381 / 0.821420
/// / 0.821367 / 0.821367. About 1.5 min at load 11 on 2 cores.
#[test]
#[ignore]
fn static_inplane_modes_close_the_fold_gap_pressurised() {
    let ratios = [0.85, 0.90, 0.95];
    let t0 = Instant::now();
    let shipped = engine_branch(26, 0.5, true, 16, 90, &[]);
    let e = engine_branch(26, 0.5, true, 32, 90, &ratios);
    let r = reference_branch(26, 0.5, 2.6, &ratios);
    let gap = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x - y).collect::<Vec<_>>();
    println!(
        "n 26, pm 0.5, engine − reference: p_c {:+.2e} (relative); in-plane degree 32: fold {:+.2e}, A/h {:+.4?}, |μ| {:+.6?}; degree 16: fold {:+.2e}; {:.0} s",
        e.p_c / r.p_c - 1.0,
        e.fold - r.fold,
        gap(&e.past, &r.past),
        gap(&e.floquet, &r.floquet),
        shipped.fold - r.fold,
        t0.elapsed().as_secs_f64()
    );
    assert!((e.p_c / r.p_c - 1.0).abs() < 1e-4);
    assert!((e.fold - r.fold).abs() < 1e-3, "{} vs {}", e.fold, r.fold);
    for g in gap(&e.past, &r.past) {
        assert!(g.abs() < 1e-2, "{:?} vs {:?}", e.past, r.past);
    }
    for g in gap(&e.floquet, &r.floquet) {
        assert!(g.abs() < 1e-3, "{:?} vs {:?}", e.floquet, r.floquet);
    }
    for x in [&e, &r] {
        assert!(x.floquet.iter().all(|&m| m > 1.0) && x.stable.iter().all(|&s| !s));
    }
}
