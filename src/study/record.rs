//! One JSON line per job (SPEC §3). Field names and units are the stable
//! interface users' scripts read; `serde_json` writes every f64 with the
//! shortest text that reads back to the same bits.

use serde::ser::{Serialize, SerializeMap, Serializer};

use crate::nonlinear::LimitCycle;
use crate::study::plan::Job;
use crate::study::spec::{Analysis, NonlinearModel, Study};

pub use crate::study::analysis::MeshUsed;
pub use crate::study::analysis::branch::{ContinuedBranch, OrbitPoint, Waves};
pub use crate::study::analysis::flutter::{FlutterCheck, FlutterOnset};
pub use crate::study::analysis::frequency::FrequencyPoint;
pub use crate::study::analysis::hopf::HopfPoints;
pub use crate::study::analysis::modes::{MODES_KEPT, Modes};

/// The result of one job: an analysis' result, or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Error(String),
    Modes(Modes),
    Flutter(FlutterOnset),
    /// A frequency–amplitude point.
    Nonlinear(FrequencyPoint),
    /// A limit-cycle run (`[nonlinear] lco = true`).
    LimitCycle(LimitCycle),
    /// A branch of periodic orbits continued from the Hopf point
    /// (`[nonlinear] lco = "continuation"`).
    Branch(ContinuedBranch),
    /// The Hopf points of the basis (`[nonlinear] lco = "hopf"`).
    Hopf(HopfPoints),
}

/// One job's line.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub job: Job,
    pub analysis: Analysis,
    /// Nonlinear studies only.
    pub model: Option<NonlinearModel>,
    /// Successful jobs: the mesh they ran on.
    pub mesh: Option<MeshUsed>,
    /// Nonlinear studies with a nonlinear structure only (`"donnell"`, …).
    pub structure: Option<crate::nonlinear::StructureModel>,
    pub outcome: Outcome,
}

impl Record {
    /// The record of a job of `study` (no mesh: a successful job sets it).
    pub fn of(study: &Study, job: &Job, outcome: Outcome) -> Record {
        let nonlinear = study.analysis == Analysis::Nonlinear;
        Record {
            job: *job,
            analysis: study.analysis,
            model: nonlinear.then_some(study.nonlinear.model),
            mesh: None,
            structure: (nonlinear
                && study.nonlinear.structure != crate::nonlinear::StructureModel::Linear)
                .then_some(study.nonlinear.structure),
            outcome,
        }
    }

    pub fn is_ok(&self) -> bool {
        !matches!(self.outcome, Outcome::Error(_))
    }

    /// The line, without its newline.
    pub fn to_json(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("a record always serializes")
    }

    /// The line as a result file holds it: `plan` (the short plan hash)
    /// right after `id`, which stays first so that resume reads a line's
    /// id at a fixed place.
    pub fn to_json_in_plan(&self, plan: &str) -> Vec<u8> {
        let line = self.to_json();
        // `{"id":"` + 16 hex digits + `"`.
        const ID_END: usize = 24;
        debug_assert!(line.starts_with(br#"{"id":""#) && line[ID_END - 1] == b'"');
        let plan = serde_json::to_string(plan).expect("a string serializes");
        let mut out = Vec::with_capacity(line.len() + plan.len() + 8);
        out.extend_from_slice(&line[..ID_END]);
        out.extend_from_slice(b",\"plan\":");
        out.extend_from_slice(plan.as_bytes());
        out.extend_from_slice(&line[ID_END..]);
        out
    }
}

impl Serialize for Record {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let j = &self.job;
        let mut m = serializer.serialize_map(None)?;
        m.serialize_entry("id", &j.id.to_string())?;
        m.serialize_entry("analysis", self.analysis.as_str())?;
        m.serialize_entry("n", &j.n)?;
        m.serialize_entry("pm", &j.pm)?;
        m.serialize_entry("px", &j.px)?;
        m.serialize_entry("mach", &j.mach)?;
        if self.analysis == Analysis::Nonlinear {
            let p_inf = match &self.outcome {
                Outcome::Nonlinear(point) => Some(point.p_inf),
                Outcome::LimitCycle(c) => Some(c.p_inf),
                // The branch starts at the Hopf point; its orbits carry their own.
                Outcome::Branch(b) => Some(b.hopf_p_inf),
                Outcome::Hopf(h) => Some(h.hopf_p_inf),
                _ => j.p_inf,
            };
            m.serialize_entry("p_inf", &p_inf)?;
            match &self.outcome {
                // A limit cycle's amplitude is its result; the job's is the disturbance.
                Outcome::LimitCycle(c) => {
                    let settled = c.status == crate::nonlinear::LcoStatus::Settled;
                    m.serialize_entry("amplitude", &settled.then_some(c.amplitude))?;
                    m.serialize_entry("disturbance", &j.amplitude)?;
                }
                Outcome::Branch(_) | Outcome::Hopf(_) => {
                    m.serialize_entry("amplitude", &None::<f64>)?
                }
                _ => m.serialize_entry("amplitude", &j.amplitude)?,
            }
            // Only on the axis: the records of perfect shells stay.
            if let Some(a) = j.imperfection {
                m.serialize_entry("imperfection", &a)?;
            }
            if let Some(model) = self.model {
                m.serialize_entry("model", model.as_str())?;
            }
            if let Some(s) = self.structure {
                m.serialize_entry("structure", s.as_str())?;
            }
        }
        match &self.outcome {
            Outcome::Error(message) => {
                m.serialize_entry("status", "error")?;
                m.serialize_entry("error", message)?;
            }
            Outcome::Modes(Modes {
                freqs_hz,
                unconverged,
            }) => {
                m.serialize_entry("status", "ok")?;
                m.serialize_entry("freqs_hz", freqs_hz)?;
                m.serialize_entry("converged", &unconverged.is_empty())?;
                if !unconverged.is_empty() {
                    m.serialize_entry("unconverged", unconverged)?;
                }
            }
            Outcome::Flutter(FlutterOnset {
                p_inf_crit,
                flutter_freq_hz,
                note,
                participating_modes,
                basis_size,
                check,
                converged,
                unconverged,
            }) => {
                m.serialize_entry("status", "ok")?;
                m.serialize_entry("p_inf_crit", p_inf_crit)?;
                m.serialize_entry("flutter_freq_hz", flutter_freq_hz)?;
                m.serialize_entry("participating_modes", participating_modes)?;
                m.serialize_entry("basis_size", basis_size)?;
                if let Some(c) = check {
                    m.serialize_entry("check_basis_size", &c.basis_size)?;
                    m.serialize_entry("check_p_inf_crit", &c.p_inf_crit)?;
                    m.serialize_entry("basis_change", &c.basis_change)?;
                }
                m.serialize_entry("converged", converged)?;
                if !unconverged.is_empty() {
                    m.serialize_entry("unconverged", unconverged)?;
                }
                if let Some(note) = note {
                    m.serialize_entry("note", note)?;
                }
            }
            Outcome::Nonlinear(FrequencyPoint {
                omega_linear_hz,
                omega_ratio,
                omega_nl_hz,
                omega_spread,
                basis_size,
                coefficients,
                ..
            }) => {
                m.serialize_entry("status", "ok")?;
                m.serialize_entry("omega_linear_hz", omega_linear_hz)?;
                m.serialize_entry("omega_ratio", omega_ratio)?;
                m.serialize_entry("omega_nl_hz", omega_nl_hz)?;
                m.serialize_entry("omega_spread", omega_spread)?;
                m.serialize_entry(
                    "single_frequency",
                    &omega_spread.map(crate::nonlinear::time::frequency::single_frequency),
                )?;
                m.serialize_entry("basis_size", basis_size)?;
                if let Some(c) = coefficients {
                    m.serialize_entry("coefficients", c)?;
                }
            }
            Outcome::LimitCycle(c) => {
                m.serialize_entry("status", "ok")?;
                m.serialize_entry("omega_linear_hz", &None::<f64>)?;
                m.serialize_entry("omega_ratio", &None::<f64>)?;
                m.serialize_entry("lco_status", &c.status)?;
                m.serialize_entry("lco_amplitude", &c.amplitude)?;
                m.serialize_entry("lco_freq_hz", &c.freq_hz)?;
                m.serialize_entry("lco_periods", &c.periods)?;
                m.serialize_entry("lco_last_change", &c.last_change)?;
                m.serialize_entry("beyond_linear_structure", &c.beyond_linear_structure)?;
                m.serialize_entry("peak_coordinates", &c.peak_coordinates)?;
            }
            Outcome::Hopf(h) => {
                m.serialize_entry("status", "ok")?;
                m.serialize_entry("omega_linear_hz", &None::<f64>)?;
                m.serialize_entry("omega_ratio", &None::<f64>)?;
                m.serialize_entry("lco", "hopf")?;
                m.serialize_entry("hopf_p_inf", &h.hopf_p_inf)?;
                m.serialize_entry("hopf_freq_hz", &h.hopf_freq_hz)?;
                m.serialize_entry("basis_size", &h.basis_size)?;
                if let Some(i) = &h.imperfect {
                    let p: Vec<f64> = i.points.iter().map(|x| x.0).collect();
                    let f: Vec<f64> = i.points.iter().map(|x| x.1).collect();
                    m.serialize_entry("imperfect_hopf_p_inf", &p)?;
                    m.serialize_entry("imperfect_hopf_freq_hz", &f)?;
                    m.serialize_entry("imperfect_static_amplitude", &i.static_amplitude)?;
                }
            }
            Outcome::Branch(b) => {
                m.serialize_entry("status", "ok")?;
                m.serialize_entry("omega_linear_hz", &None::<f64>)?;
                m.serialize_entry("omega_ratio", &None::<f64>)?;
                m.serialize_entry("lco", "continuation")?;
                m.serialize_entry("hopf_p_inf", &b.hopf_p_inf)?;
                m.serialize_entry("hopf_freq_hz", &b.hopf_freq_hz)?;
                m.serialize_entry("hopf_type", b.hopf_type())?;
                m.serialize_entry("basis_size", &b.basis_size)?;
                let orbits: Vec<serde_json::Value> = b.orbits.iter().map(orbit_json).collect();
                m.serialize_entry("branch", &orbits)?;
                m.serialize_entry("fold", &folds_json(&b.folds, &b.fold_points, &b.orbits))?;
                if let Some(w) = &b.waves {
                    m.serialize_entry("branches", &waves_json(b, w))?;
                    match &w.lowest_stable {
                        Ok(s) => {
                            let mut v = serde_json::json!({
                                "p_inf": s.p_inf, "p_over_pc": s.p_inf / b.hopf_p_inf,
                                "wave": s.wave.as_str(), "amplitude": s.amplitude,
                                "lco_freq_hz": s.freq_hz,
                            });
                            if let (Some(c), Some(o)) = (&w.check, v.as_object_mut()) {
                                o.insert("check_basis".into(), serde_json::json!(c.basis));
                                o.insert(
                                    "check_inplane_degree".into(),
                                    serde_json::json!(c.inplane_degree),
                                );
                                o.insert(
                                    "check_p_inf".into(),
                                    serde_json::json!(c.lowest.map(|l| l.p_inf)),
                                );
                                o.insert(
                                    "check_amplitude".into(),
                                    serde_json::json!(c.lowest.map(|l| l.amplitude)),
                                );
                                o.insert(
                                    "check_lco_freq_hz".into(),
                                    serde_json::json!(c.lowest.map(|l| l.freq_hz)),
                                );
                                o.insert("basis_change".into(), serde_json::json!(c.basis_change));
                                o.insert(
                                    "amplitude_change".into(),
                                    serde_json::json!(c.amplitude_change),
                                );
                                o.insert(
                                    "frequency_change".into(),
                                    serde_json::json!(c.frequency_change),
                                );
                                o.insert("converged".into(), serde_json::json!(c.converged()));
                                if !c.notes.is_empty() {
                                    o.insert(
                                        "check_note".into(),
                                        serde_json::json!(c.notes.join("; ")),
                                    );
                                }
                                if !c.converged() {
                                    o.insert(
                                        "unconverged".into(),
                                        serde_json::json!(c.unconverged),
                                    );
                                }
                            }
                            m.serialize_entry("lowest_stable_lco", &v)?
                        }
                        Err(note) => {
                            m.serialize_entry("lowest_stable_lco", &None::<f64>)?;
                            m.serialize_entry("note", note)?;
                        }
                    }
                }
            }
        }
        if let (Some(mesh), true) = (&self.mesh, self.is_ok()) {
            m.serialize_entry("elements_used", &mesh.elements)?;
            m.serialize_entry("mesh_error", &mesh.error)?;
        }
        m.end()
    }
}

fn orbit_json(o: &OrbitPoint) -> serde_json::Value {
    serde_json::json!({
        "p_inf": o.p_inf, "amplitude": o.amplitude, "q_max": o.q_max,
        "q_min": o.q_min, "lco_freq_hz": o.lco_freq_hz,
        "stable": o.stable, "floquet_max": o.floquet_max,
        "harmonics": o.harmonics,
    })
}

/// A branch's folds: each sampled one, the refined orbit in its place when
/// the refinement settled.
fn folds_json(
    folds: &[usize],
    fold_points: &[Result<OrbitPoint, String>],
    orbits: &[OrbitPoint],
) -> Vec<serde_json::Value> {
    folds
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let refined = fold_points.get(i);
            let o = match refined {
                Some(Ok(o)) => o,
                _ => &orbits[k],
            };
            let mut fold = serde_json::json!({
                "orbit": k, "p_inf": o.p_inf, "amplitude": o.amplitude,
                "refined": matches!(refined, Some(Ok(_))),
            });
            if let Some(Err(e)) = refined {
                fold["refine_error"] = e.as_str().into();
            }
            fold
        })
        .collect()
}

/// `branches`: one entry per wave, `{wave, hopf_p_inf, hopf_freq_hz,
/// hopf_type, branch, fold, bifurcations}`, or `{wave, hopf_p_inf,
/// hopf_freq_hz, error}` for a branch that failed.
fn waves_json(b: &ContinuedBranch, w: &Waves) -> Vec<serde_json::Value> {
    w.branches
        .iter()
        .map(|wb| {
            let mut v = serde_json::json!({
                "wave": wb.wave.as_str(), "hopf_p_inf": b.hopf_p_inf,
                "hopf_freq_hz": b.hopf_freq_hz,
            });
            match &wb.result {
                Err(e) => v["error"] = e.as_str().into(),
                Ok(r) => {
                    let points: Vec<OrbitPoint> = r.orbits.iter().map(|o| o.point).collect();
                    v["hopf_type"] = r.hopf_type.as_str().into();
                    v["branch"] = r
                        .orbits
                        .iter()
                        .map(|o| {
                            let mut j = orbit_json(&o.point);
                            if let Some(c) = o.wave_speed {
                                j["wave_speed"] = c.into();
                            }
                            if let Some(f) = o.subspace_floquet_max {
                                j["floquet_max_subspace"] = f.into();
                            }
                            j
                        })
                        .collect();
                    v["fold"] = folds_json(&r.folds, &r.fold_points, &points).into();
                    v["bifurcations"] = r
                        .bifurcations
                        .iter()
                        .map(|f| {
                            serde_json::json!({
                                "kind": f.kind.as_str(), "orbit": f.orbit, "p_inf": f.p_inf,
                                "amplitude": f.amplitude, "lco_freq_hz": f.freq_hz,
                                "multiplier": [f.multiplier.re, f.multiplier.im],
                            })
                        })
                        .collect();
                    if !r.notes.is_empty() {
                        v["note"] = r.notes.join("; ").into();
                    }
                    if let Some(e) = r.end {
                        v["end"] = e.into();
                    }
                }
            }
            v
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::plan::JobId;

    fn job() -> Job {
        Job {
            index: 0,
            id: JobId(0xab),
            n: 12,
            pm: 0.5,
            px: 0.0,
            mach: Some(3.0),
            p_inf: None,
            amplitude: None,
            imperfection: None,
        }
    }

    #[test]
    fn flutter_without_onset_writes_nulls() {
        let r = Record {
            job: job(),
            analysis: Analysis::Flutter,
            model: None,
            mesh: None,
            structure: None,
            outcome: Outcome::Flutter(FlutterOnset {
                p_inf_crit: None,
                flutter_freq_hz: None,
                note: Some("no flutter for p_inf <= 20".into()),
                participating_modes: vec![],
                basis_size: 10,
                check: None,
                converged: true,
                unconverged: vec![],
            }),
        };
        let line = String::from_utf8(r.to_json()).unwrap();
        assert_eq!(
            line,
            r#"{"id":"00000000000000ab","analysis":"flutter","n":12,"pm":0.5,"px":0.0,"mach":3.0,"status":"ok","p_inf_crit":null,"flutter_freq_hz":null,"participating_modes":[],"basis_size":10,"converged":true,"note":"no flutter for p_inf <= 20"}"#
        );
    }

    #[test]
    fn plan_follows_the_id() {
        let r = Record {
            job: job(),
            analysis: Analysis::Modes,
            model: None,
            mesh: None,
            structure: None,
            outcome: Outcome::Modes(Modes {
                freqs_hz: vec![1.5],
                unconverged: vec![],
            }),
        };
        let line = String::from_utf8(r.to_json_in_plan("1a2b3c4d")).unwrap();
        assert_eq!(
            line,
            r#"{"id":"00000000000000ab","plan":"1a2b3c4d","analysis":"modes","n":12,"pm":0.5,"px":0.0,"mach":3.0,"status":"ok","freqs_hz":[1.5],"converged":true}"#
        );
    }

    #[test]
    fn floats_round_trip() {
        let f = vec![0.1 + 0.2, 1.0 / 3.0, 123456.78901234567, 2.0f64.sqrt()];
        let r = Record {
            job: job(),
            analysis: Analysis::Modes,
            model: None,
            mesh: None,
            structure: None,
            outcome: Outcome::Modes(Modes {
                freqs_hz: f.clone(),
                unconverged: vec![],
            }),
        };
        let v: serde_json::Value = serde_json::from_slice(&r.to_json()).unwrap();
        let back: Vec<f64> = serde_json::from_value(v["freqs_hz"].clone()).unwrap();
        assert_eq!(back, f);
        assert_eq!(v["status"], "ok");
    }

    #[test]
    fn a_branch_writes_its_orbits_and_folds() {
        let o = |p_inf: f64, amplitude: f64, stable: bool| OrbitPoint {
            p_inf,
            amplitude,
            q_max: amplitude,
            q_min: -amplitude,
            lco_freq_hz: 600.0,
            floquet_max: if stable { 0.5 } else { 2.0 },
            stable,
            harmonics: Some(6),
        };
        // p rises, turns back (fold at orbit 1), turns again (fold at 3).
        let orbits = vec![
            o(1.0, 0.1, false),
            o(1.5, 0.2, false),
            o(1.25, 0.3, true),
            o(1.0, 0.4, true),
            o(2.0, 0.5, true),
        ];
        assert_eq!(ContinuedBranch::find_folds(&orbits), vec![1, 3]);
        assert_eq!(
            ContinuedBranch::find_folds(&orbits[..2]),
            Vec::<usize>::new()
        );
        let b = ContinuedBranch {
            hopf_p_inf: 0.75,
            hopf_freq_hz: 600.0,
            basis_size: 7,
            folds: ContinuedBranch::find_folds(&orbits[..3]),
            // The refined fold is written in place of the sampled orbit 1.
            fold_points: vec![Ok(o(1.52, 0.21, false))],
            orbits: orbits[..3].to_vec(),
            waves: None,
        };
        // The type is the first orbit's side of the Hopf point (p = 1 > 0.75).
        assert_eq!(b.hopf_type(), "supercritical");
        let before = ContinuedBranch {
            hopf_p_inf: 1.05,
            ..b.clone()
        };
        assert_eq!(before.hopf_type(), "subcritical");
        let r = Record {
            job: job(),
            analysis: Analysis::Nonlinear,
            model: Some(NonlinearModel::Coupled),
            mesh: None,
            structure: None,
            outcome: Outcome::Branch(b),
        };
        let line = String::from_utf8(r.to_json()).unwrap();
        assert_eq!(
            line,
            r#"{"id":"00000000000000ab","analysis":"nonlinear","n":12,"pm":0.5,"px":0.0,"mach":3.0,"p_inf":0.75,"amplitude":null,"model":"coupled","status":"ok","omega_linear_hz":null,"omega_ratio":null,"lco":"continuation","hopf_p_inf":0.75,"hopf_freq_hz":600.0,"hopf_type":"supercritical","basis_size":7,"branch":[{"amplitude":0.1,"floquet_max":2.0,"harmonics":6,"lco_freq_hz":600.0,"p_inf":1.0,"q_max":0.1,"q_min":-0.1,"stable":false},{"amplitude":0.2,"floquet_max":2.0,"harmonics":6,"lco_freq_hz":600.0,"p_inf":1.5,"q_max":0.2,"q_min":-0.2,"stable":false},{"amplitude":0.3,"floquet_max":0.5,"harmonics":6,"lco_freq_hz":600.0,"p_inf":1.25,"q_max":0.3,"q_min":-0.3,"stable":true}],"fold":[{"amplitude":0.21,"orbit":1,"p_inf":1.52,"refined":true}]}"#
        );
    }
}
