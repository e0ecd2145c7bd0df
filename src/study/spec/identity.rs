//! What a job id hashes: the study's physics in a canonical string, floats
//! by their bits. A key that changes results enters it (only when set to a
//! non-default value, so that the ids of existing studies stay); a key that
//! changes only how results are shown must not.

use super::{Analysis, MeshChoice, Study};

impl Study {
    /// The canonical description of the study's physics that every job id
    /// hashes (the name is not physics: renaming a study keeps its ids).
    /// Floats are written by their bits, so the string, and the ids, are
    /// the same on every machine.
    pub fn physics_key(&self) -> String {
        let s = &self.shell;
        let mut k = format!(
            "shellflutter-study-v1;analysis={};E={};nu={};h={};L={};R={};rho={};ends={},{};elements={}",
            self.analysis,
            bits(s.e),
            bits(s.nu),
            bits(s.h),
            bits(s.length),
            bits(s.radius),
            bits(s.rho),
            self.end_names[0],
            self.end_names[1],
            match self.elements {
                MeshChoice::Elements(e) => e.to_string(),
                MeshChoice::Auto { tolerance } =>
                    format!("auto;mesh_tolerance={}", bits(tolerance)),
            }
        );
        // Written only when set, so that the ids of undamped studies are those
        // of the versions before damping.
        if self.damping.iter().any(|z| *z != 0.0) && self.analysis != Analysis::Modes {
            let z: Vec<String> = self.damping.iter().map(|z| bits(*z)).collect();
            k.push_str(&format!(";damping={}", z.join(",")));
        }
        if self.analysis != Analysis::Modes {
            let f = self.flow.expect("validated: flow present");
            k.push_str(&format!(
                ";a_inf={};gamma={};piston_order={};piston_model={};flutter_modes={};p_inf_max={}",
                bits(f.a_inf),
                bits(f.gamma),
                f.piston_order,
                f.piston_model.as_str(),
                self.flutter.flutter_modes,
                bits(self.flutter.p_inf_max)
            ));
            if self.analysis == Analysis::Flutter {
                k.push_str(&format!(";check_modes={}", self.flutter.check_modes));
            }
        }
        if self.analysis == Analysis::Nonlinear {
            let nl = &self.nonlinear;
            k.push_str(&format!(
                ";model={};lco={};axial_modes={};steps_per_period={}",
                nl.model.as_str(),
                nl.lco,
                nl.axial_modes,
                nl.steps_per_period
            ));
            // Only non-default values: the ids of existing studies stay.
            if nl.structure != crate::nonlinear::StructureModel::Linear {
                // The degree was 16 in every study before it was sized to
                // the basis: a job of another degree is another job.
                k.push_str(&format!(
                    ";structure={};inplane_degree={}",
                    nl.structure.as_str(),
                    nl.inplane_degree()
                ));
            }
            if let Some(a) = nl.axisymmetric_modes {
                k.push_str(&format!(";axisymmetric_modes={a}"));
            }
            if let Some(a) = nl.double_modes {
                k.push_str(&format!(";double_modes={a}"));
            }
            if nl.start == crate::nonlinear::Start::QuasiStatic {
                k.push_str(";start=quasi-static");
            }
            // Only when set: the ids of existing studies stay.
            if nl.hopf {
                k.push_str(";lco=hopf");
            }
            if let Some(c) = nl.continuation {
                k.push_str(&format!(
                    ";lco=continuation;continuation_orbits={};continuation_step={}",
                    c.orbits,
                    bits(c.step)
                ));
                // Only when set: the ids of existing studies stay.
                if c.quasi_static_axisymmetric {
                    k.push_str(";continuation_axisymmetric=quasi-static");
                }
                // Shooting keeps the ids of the studies it wrote before the
                // harmonic balance existed; the harmonic balance's orbits differ
                // from them by the solvers' tolerances, so their jobs are new.
                if !c.shooting {
                    k.push_str(";periodic_solver=harmonic-balance");
                }
                // Without companions a job is what it was before them.
                if c.companions {
                    k.push_str(&format!(
                        ";companions=true;waves={};continuation_p_min={};continuation_amplitude_max={}",
                        c.waves.names().join(","),
                        bits(c.p_min),
                        bits(c.amplitude_max)
                    ));
                    // The check adds fields to the record (and its tolerance
                    // decides `converged`): a checked job is another job.
                    match c.basis_check {
                        Some(tol) => k.push_str(&format!(";basis_check={}", bits(tol))),
                        None => k.push_str(";basis_check=off"),
                    }
                }
            }
        }
        // Only with the section: the ids of perfect shells stay.
        if let Some(imp) = &self.imperfection {
            k.push_str(";imperfection=");
            let shapes: Vec<String> = imp
                .shapes
                .iter()
                .map(|s| {
                    format!(
                        "{}:{}:{}:{}",
                        s.n,
                        match s.trig {
                            crate::nonlinear::Trig::Cos => "cos",
                            crate::nonlinear::Trig::Sin => "sin",
                        },
                        s.axial + 1,
                        bits(s.amplitude)
                    )
                })
                .collect();
            k.push_str(&shapes.join(","));
        }
        k
    }
}

/// Bit pattern of a float as 16 hex digits, with −0 folded onto +0.
pub(crate) fn bits(x: f64) -> String {
    let x = if x == 0.0 { 0.0 } else { x };
    format!("{:016x}", x.to_bits())
}
