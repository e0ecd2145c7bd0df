//! The engine (`static_inplane_modes`) against the Donnell reference
//! (displacement in-plane model, Sanders linear theory, initial stress) on the
//! comparison basis at wave number N and internal pressure PM: the modes'
//! frequencies and masses, the lead-only and a generic state's structural
//! rows, the piston rows, the fold and p/p_c at equal A/h along the branch.
//! The contributions of docs/validation.md (limit cycles against the Donnell
//! reference, with internal pressure) are its variants:
//!
//! ```sh
//! cargo run --release --example lco_pressure_probe               # n = 26, pm = 0.5, in-plane degree 16
//! DEG=32 cargo run --release --example lco_pressure_probe        # the engine's in-plane Legendre degree
//! FIELDS_PM=0 DEG=32 cargo run --release --example lco_pressure_probe  # in-plane fields without the initial stress
//! RITZ=40 cargo run --release --example lco_pressure_probe       # axisymmetric Ritz degree
//! DOUBLE=0 cargo run --release --example lco_pressure_probe      # both without cos 2nθ
//! J=96 DEG=32 cargo run --release --example lco_pressure_probe   # the reference's in-plane series
//! AXI=10 PM=0 PAST=1 TENSORS=1 ...                               # axisymmetric count, pm, the branch past the fold, Q(2n; lead, lead)
//! ENGINE_ONLY=1 AXIAL=12 AXI=20 STEP=0.1 ORBITS=26 DEG=32 ...     # the engine alone on another basis
//! ```
//!
//! Knobs: N, PM, DOUBLE, AXI, AXIAL, DEG, J, RITZ, FIELDS_PM, ORBITS, STEP,
//! AMAX (the reference's largest A/h), PP (the piston rows' p∞), NOBRANCH.

use shellflutter::nonlinear::model::condensed::QuasiStaticAxisymmetric;
use shellflutter::nonlinear::orbits::continuation::{
    ContinuationOptions, continue_branch, fold_point, hopf_point,
};
use shellflutter::nonlinear::{
    BasisSpec, NonlinearModalSystem, NonlinearModel, NonlinearOptions, StructureOptions,
};
use shellflutter::reference::donnell_backbone::{DonnellBasis, DonnellShell};
use shellflutter::reference::donnell_inplane::InplaneSeries;
use shellflutter::reference::donnell_lco::{InitialStress, LcoModel, LcoOptions, PistonFlow};
use shellflutter::shell::{EndCondition, Ends, Mesh, Prestress, StructuralSystem};
use std::f64::consts::PI;

fn env<T: std::str::FromStr>(k: &str, d: T) -> T
where
    T::Err: std::fmt::Debug,
{
    std::env::var(k).map_or(d, |s| s.parse().unwrap())
}

fn main() {
    let n: usize = env("N", 26);
    let pm: f64 = env("PM", 0.5);
    let double: usize = env("DOUBLE", 2);
    let axi: usize = env("AXI", 12);
    let h = 0.004;
    let l = 15.4;
    let shell = shellflutter::samples::seed_shell();
    let mesh = Mesh::uniform(shell.length, 160).unwrap();
    let sys =
        StructuralSystem::new(&shell, Ends::both(EndCondition::SimplySupported), &mesh, n).unwrap();
    let opts = NonlinearOptions {
        basis: BasisSpec {
            axial_modes: env("AXIAL", 4),
            companion: false,
            double_modes: Some(double),
            axisymmetric_modes: Some(axi),
            ..Default::default()
        },
        structure: StructureOptions {
            inplane: shellflutter::nonlinear::InplaneBasis::Legendre {
                degree: env("DEG", 16),
            },
            ..StructureOptions::donnell()
        },
        steps_per_period: Some(100),
        ..Default::default()
    };
    let eng = NonlinearModalSystem::new(
        &sys,
        Prestress::new(pm, 0.0),
        &shellflutter::samples::seed_flow(),
        NonlinearModel::Coupled,
        &opts,
    )
    .unwrap();
    // RITZ: the axisymmetric Ritz modes from a Legendre space of this degree instead.
    let eng = match std::env::var("RITZ") {
        Err(_) => eng,
        Ok(v) => {
            use shellflutter::nonlinear::model::basis::ritz_axisymmetric_modes;
            use shellflutter::nonlinear::model::structure::structure_tensors;
            let degree: usize = v.parse().unwrap();
            let sys0 = StructuralSystem::new(&shell, sys.ends, &sys.mesh, 0).unwrap();
            let ritz =
                ritz_axisymmetric_modes(&sys0, Prestress::new(pm, 0.0), &eng.rule, degree, axi)
                    .unwrap();
            let mut basis = eng.basis.clone();
            let first = basis.iter().position(|b| b.n == 0).unwrap();
            for (k, m) in ritz.into_iter().enumerate() {
                basis[first + k] = m;
            }
            let t = structure_tensors(
                &sys,
                Prestress::new(pm, 0.0),
                &eng.rule,
                &basis,
                &opts.structure,
            )
            .unwrap();
            println!("engine axisymmetric Ritz degree {degree}");
            NonlinearModalSystem::from_basis(
                NonlinearModel::Coupled,
                basis,
                eng.lead,
                eng.rule.clone(),
                &shellflutter::samples::seed_flow(),
                shell.radius,
                shell.h,
                &opts,
            )
            .with_structure(t)
        }
    };
    // FIELDS_PM: the structure's in-plane fields (static completion, Legendre
    // condensation) built with this pm instead, the prestressed FE basis kept.
    let eng = match std::env::var("FIELDS_PM") {
        Err(_) => eng,
        Ok(v) => {
            use shellflutter::nonlinear::StructureTensors;
            use shellflutter::nonlinear::model::structure::structure_fields;
            let fpm: f64 = v.parse().unwrap();
            let (dy, ip) = structure_fields(
                &sys,
                Prestress::new(fpm, 0.0),
                &eng.rule,
                &eng.basis,
                &opts.structure,
            )
            .unwrap();
            let t = StructureTensors::new(
                opts.structure.model,
                &dy,
                &ip,
                shell.membrane_stiffness(),
                shell.nu,
                &eng.rule,
                shell.radius,
            );
            println!("engine structure fields built with pm = {fpm}");
            NonlinearModalSystem::from_basis(
                NonlinearModel::Coupled,
                eng.basis.clone(),
                eng.lead,
                eng.rule.clone(),
                &shellflutter::samples::seed_flow(),
                shell.radius,
                shell.h,
                &opts,
            )
            .with_structure(t)
        }
    };
    if std::env::var("ENGINE_ONLY").is_ok() {
        let c = QuasiStaticAxisymmetric::new(&eng, 100).unwrap();
        let (pc, w) = hopf_point(&c, 4.0, 1e-10).unwrap();
        let copts = ContinuationOptions {
            orbits: env("ORBITS", 60),
            step: env("STEP", 0.05),
            ..Default::default()
        };
        let t0 = std::time::Instant::now();
        let b = continue_branch(&c, pc, w, &copts).unwrap();
        for o in &b {
            println!(
                "engine: p/p_c {:.6} A/h {:.4} stable {}",
                o.p_inf / pc,
                o.amplitude,
                o.stable
            );
        }
        if let Some(k) =
            (1..b.len() - 1).find(|&k| b[k].p_inf < b[k - 1].p_inf && b[k].p_inf <= b[k + 1].p_inf)
        {
            let f = fold_point(&c, &b, k, pc, w, &copts).unwrap();
            println!(
                "engine only: p_c {pc:.6} psi, fold p/p_c {:.6} (A/h {:.4}), {:.0} s",
                f.p_inf / pc,
                f.amplitude,
                t0.elapsed().as_secs_f64()
            );
        }
        return;
    }
    let basis = DonnellBasis {
        n: n as u32,
        axial_driven: (1..=4).collect(),
        companion: false,
        axisymmetric: (1..=axi as u32).collect(),
        second_harmonic: (1..=double as u32).collect(),
    };
    let r = LcoModel::new(
        &DonnellShell::OLSON_FUNG,
        &basis,
        PistonFlow::SEED,
        LcoOptions {
            sanders_linear: true,
            inplane: Some(InplaneSeries {
                terms: env("J", 48),
            }),
            initial_stress: InitialStress { pm, px: 0.0 },
            ..Default::default()
        },
    )
    .unwrap();
    let nm = r.equations.len();
    let ne = eng.basis.len();
    let mut map = vec![(usize::MAX, 0.0); ne];
    for (i, b) in eng.basis.iter().enumerate() {
        let mut c = vec![0.0; 40];
        for (k, x) in eng.rule.x.iter().enumerate() {
            for m in 1..40 {
                c[m] += 2.0 / l * b.w[k] * (m as f64 * PI * x / l).sin() * eng.rule.weight[k];
            }
        }
        let mbest = (1..40)
            .max_by(|&a, &bb| c[a].abs().total_cmp(&c[bb].abs()))
            .unwrap();
        let j = (0..nm)
            .find(|&j| {
                let md = &r.equations.modes[j];
                md.m as usize == mbest && md.p as usize == b.n
            })
            .unwrap();
        map[i] = (j, c[mbest].signum());
        let wr = (r.equations.stiffness[j * nm + j] / r.equations.mass[j]).sqrt();
        println!(
            "engine {i:2}: n {:2} m {mbest:2} -> ref {j:2} sign {:+}  {:9.3} Hz vs {:9.3} ({:+.2e})  mass {:+.2e}",
            b.n,
            c[mbest].signum(),
            b.omega2.sqrt() / 2.0 / PI,
            wr / 2.0 / PI,
            b.omega2.sqrt() / wr - 1.0,
            b.mass / r.equations.mass[j] - 1.0
        );
    }
    // Structural rows at q_lead = ±h: even part (Q(i; l, l) h²) and odd part minus linear (C h³).
    let rows = |ql: f64| -> (Vec<f64>, Vec<f64>) {
        let mut ye = vec![0.0; 2 * ne];
        ye[0] = map[0].1 * ql;
        let mut de = vec![0.0; 2 * ne];
        eng.coupled_rhs(0.0, true, &ye, &mut de);
        let mut yr = vec![0.0; 2 * nm];
        yr[0] = ql;
        let ar = r.accelerations(0.0, &yr);
        (
            (0..ne).map(|i| map[i].1 * de[ne + i]).collect(),
            (0..ne).map(|i| ar[map[i].0]).collect(),
        )
    };
    let (ep, rp) = rows(h);
    let (em, rm) = rows(-h);
    for i in 0..ne {
        let (qe, qr) = ((ep[i] + em[i]) / 2.0, (rp[i] + rm[i]) / 2.0);
        let wi2 = eng.basis[i].omega2;
        let j = map[i].0;
        let wr2 = r.equations.stiffness[j * nm + j] / r.equations.mass[j];
        let lin_e = if i == 0 { -wi2 * h } else { 0.0 };
        let lin_r = if i == 0 { -wr2 * h } else { 0.0 };
        let (ce, cr) = ((ep[i] - em[i]) / 2.0 - lin_e, (rp[i] - rm[i]) / 2.0 - lin_r);
        if qe.abs() + qr.abs() + ce.abs() + cr.abs() == 0.0 {
            continue;
        }
        println!(
            "row {i:2}: lead² engine {qe:+.5e} ref {qr:+.5e} ({:+.2e});  lead³ engine {ce:+.5e} ref {cr:+.5e} ({:+.2e})",
            qe / qr - 1.0,
            ce / cr - 1.0
        );
    }
    // A generic state: every coordinate nonzero (reference coordinates, mapped).
    {
        let mut yr = vec![0.0; 2 * nm];
        for j in 0..nm {
            yr[j] = h * [
                0.9, -0.4, 0.3, -0.2, 0.25, -0.1, 0.15, 0.05, -0.07, 0.03, 0.02, -0.02, 0.01, 0.01,
                -0.005, 0.004, 0.2, -0.1,
            ][j % 18];
        }
        let mut ye = vec![0.0; 2 * ne];
        for i in 0..ne {
            ye[i] = map[i].1 * yr[map[i].0];
        }
        let mut de = vec![0.0; 2 * ne];
        eng.coupled_rhs(0.0, true, &ye, &mut de);
        let ar = r.accelerations(0.0, &yr);
        for i in 0..ne {
            let j = map[i].0;
            let wr2 = r.equations.stiffness[j * nm + j] / r.equations.mass[j];
            let e = map[i].1 * (de[ne + i] + eng.basis[i].omega2 * ye[i]);
            let rr = ar[j] + wr2 * yr[j];
            println!(
                "generic state, row {i:2}: nonlinear structural accel engine {e:+.6e} ref {rr:+.6e} ({:+.2e})",
                e / rr - 1.0
            );
        }
        // Piston part at p = PP with velocities: (acc(p) − acc(0)), linear and full.
        let w0 = eng.basis[0].omega2.sqrt();
        for j in 0..nm {
            yr[nm + j] = 0.6 * w0 * yr[(j + 1) % nm];
        }
        for i in 0..ne {
            ye[ne + i] = map[i].1 * yr[nm + map[i].0];
        }
        let pp: f64 = env("PP", 0.98);
        for (label, scale) in [("linear part (y·1e-4)", 1e-4), ("full", 1.0)] {
            let ys: Vec<f64> = ye.iter().map(|v| v * scale).collect();
            let yrs: Vec<f64> = yr.iter().map(|v| v * scale).collect();
            let (mut d1, mut d0) = (vec![0.0; 2 * ne], vec![0.0; 2 * ne]);
            eng.coupled_rhs(pp, true, &ys, &mut d1);
            eng.coupled_rhs(0.0, true, &ys, &mut d0);
            let (a1, a0) = (r.accelerations(pp, &yrs), r.accelerations(0.0, &yrs));
            for i in 0..ne {
                let j = map[i].0;
                let e = map[i].1 * (d1[ne + i] - d0[ne + i]) / scale;
                let rr = (a1[j] - a0[j]) / scale;
                println!(
                    "piston {label}, row {i:2}: engine {e:+.6e} ref {rr:+.6e} ({:+.2e})",
                    e / rr - 1.0
                );
            }
        }
    }
    if std::env::var("TENSORS").is_ok() {
        use shellflutter::nonlinear::StructureTensors;
        use shellflutter::nonlinear::model::structure::structure_fields;
        for (label, ps, st) in [
            ("fields with pm, static", Prestress::new(pm, 0.0), true),
            ("fields with pm 0, static", Prestress::default(), true),
            ("fields with pm, former", Prestress::new(pm, 0.0), false),
            ("fields with pm 0, former", Prestress::default(), false),
        ] {
            let so = StructureOptions {
                static_inplane_modes: st,
                ..StructureOptions::donnell()
            };
            let (dy, ip) = structure_fields(&sys, ps, &eng.rule, &eng.basis, &so).unwrap();
            let t = StructureTensors::new(
                so.model,
                &dy,
                &ip,
                shell.membrane_stiffness(),
                shell.nu,
                &eng.rule,
                shell.radius,
            );
            let f = |ql: f64| {
                let mut q = vec![0.0; ne];
                q[0] = map[0].1 * ql;
                let mut out = vec![0.0; ne];
                t.forces(&q, &mut out);
                out
            };
            let (fp, fm) = (f(h), f(-h));
            let q16: Vec<String> = (16..ne)
                .map(|i| {
                    format!(
                        "{:+.5e}",
                        -map[i].1 * (fp[i] + fm[i]) / 2.0 / eng.basis[i].mass
                    )
                })
                .collect();
            println!("{label}: lead² in the cos 2nθ rows (accelerations) {q16:?}");
        }
    }
    if std::env::var("NOBRANCH").is_ok() {
        return;
    }
    let c = QuasiStaticAxisymmetric::new(&eng, 100).unwrap();
    let (pc, w) = hopf_point(&c, 4.0, 1e-10).unwrap();
    let copts = ContinuationOptions {
        orbits: env("ORBITS", 60),
        step: env("STEP", 0.05),
        ..Default::default()
    };

    let b = continue_branch(&c, pc, w, &copts).unwrap();
    let k = (1..b.len() - 1)
        .find(|&k| b[k].p_inf < b[k - 1].p_inf && b[k].p_inf <= b[k + 1].p_inf)
        .expect("fold");
    let f = fold_point(&c, &b, k, pc, w, &copts).unwrap();
    let br = r.branch(4.0, 0.05, env("AMAX", 2.0)).unwrap();
    let pr = br.hopf.p_inf;
    let fr = r.fold(&br).unwrap();
    println!(
        "p_c engine {pc:.6} ({:.3} Hz), reference {pr:.6} ({:.3} Hz)",
        w / 2.0 / PI,
        br.hopf.omega / 2.0 / PI
    );
    println!(
        "fold engine {:.6} (A/h {:.4}), reference {:.6} (A/h {:.4}): {:+.3e}",
        f.p_inf / pc,
        f.amplitude,
        fr.p_inf / pr,
        fr.amplitude,
        f.p_inf / pc - fr.p_inf / pr
    );
    if std::env::var("PAST").is_ok() {
        for o in b.iter().skip(k) {
            println!(
                "engine past the fold: p/p_c {:.5} A/h {:.4} floquet_max {:.6} stable {}",
                o.p_inf / pc,
                o.amplitude,
                o.floquet_max,
                o.stable
            );
        }
        for o in br.orbits.iter().filter(|o| o.a0 > fr.a0).step_by(2) {
            println!(
                "reference past the fold: p/p_c {:.5} A/h {:.4} floquet_max {:.6}",
                o.p_inf / pr,
                o.amplitude,
                r.floquet_max(o, 400).unwrap()
            );
        }
    }
    // The reference's p/p_c at the engine's A/h (cubic Lagrange in A over its orbits before its fold).
    let ro: Vec<(f64, f64, f64)> = br
        .orbits
        .iter()
        .map(|o| (o.amplitude, o.p_inf / pr, o.omega))
        .collect();
    let kr = (1..ro.len() - 1)
        .find(|&k| ro[k].1 < ro[k - 1].1 && ro[k].1 <= ro[k + 1].1)
        .unwrap_or(ro.len() - 1);
    for o in b.iter().take(k + 1).step_by(2) {
        let a = o.amplitude;
        let Some(j) = (0..kr).find(|&j| (ro[j].0 - a) * (ro[j + 1].0 - a) <= 0.0) else {
            continue;
        };
        let lo = j.saturating_sub(1).min(kr.saturating_sub(3));
        let lag = |sel: &dyn Fn(&(f64, f64, f64)) -> f64| -> f64 {
            (0..4)
                .map(|i| {
                    sel(&ro[lo + i])
                        * (0..4)
                            .filter(|&q| q != i)
                            .map(|q| (a - ro[lo + q].0) / (ro[lo + i].0 - ro[lo + q].0))
                            .product::<f64>()
                })
                .sum()
        };
        let (p_r, w_r) = (lag(&|t| t.1), lag(&|t| t.2));
        println!(
            "A/h {a:.4}: p/p_c engine {:.6} reference {p_r:.6} ({:+.3e}); (p/p_c − 1)/A² {:+.5} vs {:+.5}; ω/ω_c {:.6} vs {:.6}",
            o.p_inf / pc,
            o.p_inf / pc - p_r,
            (o.p_inf / pc - 1.0) / (a * a),
            (p_r - 1.0) / (a * a),
            2.0 * PI / o.period / w,
            w_r / br.hopf.omega
        );
    }
}
