use shellflutter::reference::donnell_backbone::*;

#[test]
#[ignore]
fn scratch() {
    let s = DonnellShell::OLSON_FUNG;
    for basis in [DonnellBasis::driven_only(23), DonnellBasis::with_axisymmetric(23, 1, false), DonnellBasis::with_axisymmetric(23, 3, true)] {
      for proj in [Projection::Galerkin, Projection::Energy] {
        let eq = modal_equations_with(&s, &basis, proj).unwrap();
        println!("N={} {:?} asym {:?}", eq.len(), proj, eq.potential_asymmetry());
        let n = eq.len();
        let q: Vec<f64> = (0..n).map(|i| 0.003*(1.0+0.3*i as f64)).collect();
        println!("V {} U {}", eq.potential(&q), eq.strain_energy(&q));
        println!("C1111/M {} Q11s {:?}", eq.cubic_normalised(0,0,0,0), (0..n).map(|s| (eq.quadratic_normalised(0,0,s), eq.quadratic_normalised(s,0,0))).collect::<Vec<_>>());
        for ah in [0.1, 0.5, 1.0, 2.0] {
            let p = eq.backbone_point(ah, &BackboneOptions::default()).unwrap();
            let p2 = eq.backbone_point(ah, &BackboneOptions{start: Start::QuasiStatic, ..Default::default()}).unwrap();
            println!("A/h {ah} ratio {} qs {} lindstedt {} drift {:e} steps {}", p.ratio, p2.ratio, lindstedt_ratio(&eq, ah), p.energy_drift, p.steps);
        }
      }
    }
}
