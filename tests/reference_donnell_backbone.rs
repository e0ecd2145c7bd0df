use shellflutter::reference::donnell_backbone::*;

#[test]
#[ignore]
fn scratch() {
    let s = DonnellShell::OLSON_FUNG;
    for basis in [DonnellBasis::driven_only(23), DonnellBasis::with_axisymmetric(23, 1, false), DonnellBasis::with_axisymmetric(23, 3, true)] {
        let eq = modal_equations(&s, &basis).unwrap();
        let om = eq.linear_omegas();
        println!("N={} omegas Hz {:?}", eq.len(), om.iter().map(|w| w/(2.0*std::f64::consts::PI)).collect::<Vec<_>>());
        println!("closed {}", donnell_linear_omega(&s,1,23)/(2.0*std::f64::consts::PI));
        println!("asym {:?} nbar1 {:?}", eq.potential_asymmetry(), eq.nbar1);
        let n = eq.len();
        let q: Vec<f64> = (0..n).map(|i| 0.003*(1.0+0.3*i as f64)).collect();
        println!("V {} U {}", eq.potential(&q), eq.strain_energy(&q));
        println!("C1111/M {} formula {}", eq.cubic_normalised(0,0,0,0), {let a=std::f64::consts::PI/s.l; let b=23.0/s.r; s.e*s.h*(a.powi(4)+3.0*b.powi(4))/(16.0*s.rho*s.h)});
        for ah in [0.1, 0.5, 1.0, 2.0] {
            let p = eq.backbone_point(ah, &BackboneOptions::default()).unwrap();
            println!("A/h {ah} ratio {} lindstedt {} drift {:e} steps {}", p.ratio, lindstedt_ratio(&eq, ah), p.energy_drift, p.steps);
        }
    }
}
