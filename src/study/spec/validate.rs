//! Validation: the schema as written ([`super::schema`]) turned into typed
//! options, each section checked whatever the others hold, and every mistake
//! reported with its key, its value and the reason. The grid's own checks
//! live with the grid ([`super::grid`]).

use std::fmt;

use crate::shell::{EndCondition, Ends, Mesh, Shell};
use crate::study::error::StudyError;

use super::schema::{
    FlowSection, FlutterSection, ImperfectionSection, NonlinearSection, ShellSection, StudyFile,
};
use super::{
    Analysis, COMPANION_ORBITS, ContinuationSpec, Flow, FlutterOptions, MeshChoice,
    NONLINEAR_BASIS_TOLERANCE, NonlinearModel, NonlinearOptions, PistonModel, Study, Units,
    WaveSet,
};

/// The largest n accepted: far beyond any physical use, small enough for
/// the kernel's polynomial and trigonometric terms.
pub(super) const MAX_N: f64 = 10_000.0;

/// Lists longer than this are unusual; ranges are checked by their ends.
const MAX_ELEMENTS: i64 = 100_000;

/// The value of a check, or `None` with its mistakes added to `errors`.
pub(super) fn keep<T>(errors: &mut Vec<StudyError>, checked: Result<T, StudyError>) -> Option<T> {
    checked.map_err(|e| errors.push(e)).ok()
}

/// `Ok` when no mistake was found, else all of them in one error.
pub(super) fn none_of(file: &str, errors: Vec<StudyError>) -> Result<(), StudyError> {
    StudyError::gather(file, errors).map_or(Ok(()), Err)
}

pub(super) struct Validator<'a> {
    pub(super) file: &'a str,
}

impl Validator<'_> {
    pub(super) fn invalid(
        &self,
        key: &str,
        value: impl fmt::Display,
        reason: impl Into<String>,
    ) -> StudyError {
        StudyError::Invalid {
            file: self.file.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    pub(super) fn study(&self, raw: StudyFile) -> Result<Study, StudyError> {
        // Each section is checked whatever the others hold; the checks that
        // join sections run once every section is sound.
        let mut errors = Vec::new();
        let name_ok = !raw.name.is_empty()
            && !raw.name.starts_with('.')
            && raw
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
        if !name_ok {
            errors.push(self.invalid(
                "name",
                format!("{:?}", raw.name),
                "must be a file name: letters, digits, '-', '_', '.' (it names results/NAME.jsonl)",
            ));
        }
        let analysis = raw.analysis;
        let units = match raw.units.as_deref() {
            None => None,
            Some(u) => match Units::parse(u) {
                Some(u) => Some(u),
                None => {
                    errors.push(self.invalid(
                        "units",
                        format!("{u:?}"),
                        "expected \"in-lbf-s\" (psi, in, lbf) or \"SI\" (Pa, m, N); \
                         leave it out for any consistent set",
                    ));
                    None
                }
            },
        };
        let shell = keep(&mut errors, self.shell(&raw.shell));

        let flow = match (&raw.flow, analysis) {
            (Some(f), _) => keep(&mut errors, self.flow(f)).map(Some),
            (None, Analysis::Modes) => Some(None),
            (None, a) => {
                errors.push(self.invalid(
                    "flow",
                    "(missing)",
                    format!("analysis '{a}' needs a [flow] section with a_inf"),
                ));
                None
            }
        };
        let flutter = match &raw.flutter {
            Some(f) => keep(&mut errors, self.flutter(f)),
            None => Some(FlutterOptions::default()),
        };
        let nonlinear = match &raw.nonlinear {
            Some(section) => keep(&mut errors, self.nonlinear(section)),
            None => Some(NonlinearOptions::default()),
        };
        // The grid's limit-cycle rules read `lco`, which the section says even
        // when another of its keys is wrong.
        let lco = nonlinear.as_ref().map_or_else(
            || {
                raw.nonlinear
                    .as_ref()
                    .and_then(|n| n.lco.as_ref())
                    .is_some_and(|v| {
                        v.as_bool() == Some(true)
                            || v.as_str() == Some("continuation")
                            || v.as_str() == Some("hopf")
                    })
            },
            |nl| nl.lco || nl.continuation.is_some() || nl.hopf,
        );
        let grid = keep(&mut errors, self.grid(&raw.grid, analysis, lco));
        let (
            Some((shell, ends, end_names, elements, damping)),
            Some(flow),
            Some(flutter),
            Some(nonlinear),
            Some(grid),
            true,
        ) = (shell, flow, flutter, nonlinear, grid, errors.is_empty())
        else {
            return Err(StudyError::gather(self.file, errors).expect("a section failed"));
        };
        // A branch starts at its own Hopf point and sets its own amplitudes; a
        // Hopf job's Hopf points are its result: neither has a p∞ or an
        // amplitude of its own.
        let own_start = match (analysis, nonlinear.continuation.is_some(), nonlinear.hopf) {
            (Analysis::Nonlinear, true, _) => Some(
                "lco = \"continuation\" continues each branch from its Hopf point: remove this key",
            ),
            (Analysis::Nonlinear, _, true) => {
                Some("lco = \"hopf\" finds each job's Hopf points: remove this key")
            }
            _ => None,
        };
        if let Some(reason) = own_start {
            for (key, axis) in [
                ("grid.p_inf", &grid.p_inf),
                ("grid.amplitude", &grid.amplitude),
            ] {
                if let Some(a) = axis {
                    errors.push(self.invalid(key, a.describe(), reason));
                }
            }
        }
        let imperfection = match &raw.imperfection {
            Some(section) => keep(
                &mut errors,
                self.imperfection(section, analysis, &nonlinear, &grid),
            ),
            None => {
                if let Some(a) = &grid.imperfection {
                    errors.push(self.invalid(
                        "grid.imperfection",
                        a.describe(),
                        "scales the amplitudes of an [imperfection] section, and the study has \
                         none: add one, or remove this key",
                    ));
                }
                None
            }
        };
        if let (Some(f), Some(m)) = (&flow, &grid.mach) {
            if f.piston_model == PistonModel::Modified {
                // Krumhaar's (M²−2) factor turns the aerodynamic damping negative below √2.
                let check = self.check_values(m, "grid.mach", |x| {
                    (x > std::f64::consts::SQRT_2)
                        .then_some(())
                        .ok_or_else(|| "modified piston theory needs M > √2".to_string())
                });
                keep(&mut errors, check);
            }
        }
        if analysis == Analysis::Nonlinear && damping.len() > 1 {
            errors.push(self.invalid(
                "shell.damping_ratio",
                format!("{damping:?}"),
                "a nonlinear study takes one ζ for every mode of its basis (a list is for flutter)",
            ));
        }
        none_of(self.file, errors)?;
        let study = Study {
            name: raw.name,
            analysis,
            shell,
            ends,
            end_names,
            elements,
            damping,
            flow,
            flutter,
            nonlinear,
            grid,
            imperfection,
            units,
        };
        self.check_bases(&study)?;
        Ok(study)
    }

    /// Bases no larger than the finest mesh can give: the flutter bases by
    /// its degrees of freedom, the radial modes of each nonlinear family by
    /// its nodal circles (one radial mode per circle at most).
    fn check_bases(&self, study: &Study) -> Result<(), StudyError> {
        let dof = study.finest_dof();
        let circles = study.finest_elements() + 1;
        let mesh = match study.elements {
            MeshChoice::Elements(e) => format!("the mesh of {e} elements"),
            MeshChoice::Auto { .. } => format!(
                "the finest mesh \"auto\" tries ({} elements)",
                study.finest_elements()
            ),
        };
        let mut caps: Vec<(&str, usize, usize, &str)> = Vec::new();
        if study.analysis == Analysis::Flutter {
            caps.push((
                "flutter.flutter_modes",
                study.flutter.flutter_modes,
                dof,
                "degrees of freedom",
            ));
            caps.push((
                "flutter.check_modes",
                study.flutter.check_modes,
                dof,
                "degrees of freedom",
            ));
        }
        if study.analysis == Analysis::Nonlinear {
            let nl = &study.nonlinear;
            caps.push((
                "nonlinear.axial_modes",
                nl.axial_modes,
                circles,
                "nodal circles",
            ));
            if let Some(a) = nl.axisymmetric_modes {
                caps.push(("nonlinear.axisymmetric_modes", a, circles, "nodal circles"));
            }
            if let Some(a) = nl.double_modes {
                caps.push(("nonlinear.double_modes", a, circles, "nodal circles"));
            }
        }
        let errors = caps
            .into_iter()
            .filter(|&(_, value, cap, _)| value > cap)
            .map(|(key, value, cap, what)| {
                self.invalid(
                    key,
                    value,
                    format!("more modes than {mesh} can give: at most {cap} ({what} after the end conditions)"),
                )
            })
            .collect();
        none_of(self.file, errors)
    }

    #[allow(clippy::type_complexity)]
    fn shell(
        &self,
        s: &ShellSection,
    ) -> Result<(Shell, Ends, [String; 2], MeshChoice, Vec<f64>), StudyError> {
        let shell = Shell {
            e: s.e,
            nu: s.nu,
            h: s.h,
            length: s.length,
            radius: s.radius,
            rho: s.rho,
        };
        // Own checks first, so that the messages do not depend on the kernel's.
        let mut errors = Vec::new();
        for (key, value) in [
            ("shell.E", s.e),
            ("shell.h", s.h),
            ("shell.L", s.length),
            ("shell.R", s.radius),
            ("shell.rho", s.rho),
        ] {
            if !(value.is_finite() && value > 0.0) {
                errors.push(self.invalid(key, value, "must be finite and > 0"));
            }
        }
        if !(s.nu > 0.0 && s.nu < 0.5) {
            errors.push(self.invalid("shell.nu", s.nu, "must lie in (0, 0.5)"));
        }
        if errors.is_empty() {
            keep(
                &mut errors,
                shell.validate().map_err(|e| self.kernel_error("shell", e)),
            );
        }

        let mut conditions = [EndCondition::Clamped; 2];
        if s.ends.len() != 2 {
            errors.push(self.invalid(
                "shell.ends",
                format!("{:?}", s.ends),
                "needs exactly two end conditions: [start (x = 0), end (x = L)]",
            ));
        } else {
            for (i, name) in s.ends.iter().enumerate() {
                match name.parse::<EndCondition>() {
                    Ok(c) => conditions[i] = c,
                    Err(_) => errors.push(self.invalid(
                        &format!("shell.ends[{i}]"),
                        format!("{name:?}"),
                        "unknown end condition: expected \"clamped\", \"simply-supported\" or \"free\"",
                    )),
                }
            }
        }
        let ends = Ends {
            start: conditions[0],
            end: conditions[1],
        };

        let elements = keep(&mut errors, self.mesh_choice(s));
        if let (Some(MeshChoice::Elements(e)), true) = (elements, s.length > 0.0) {
            keep(
                &mut errors,
                Mesh::uniform(s.length, e)
                    .map(drop)
                    .map_err(|e| self.kernel_error("shell.elements", e)),
            );
        }
        let damping = keep(&mut errors, self.damping(s.damping_ratio.as_ref()));
        none_of(self.file, errors)?;
        Ok((
            shell,
            ends,
            [s.ends[0].clone(), s.ends[1].clone()],
            elements.expect("checked"),
            damping.expect("checked"),
        ))
    }

    fn mesh_choice(&self, s: &ShellSection) -> Result<MeshChoice, StudyError> {
        let Some(elements) = &s.elements else {
            return Err(self.invalid(
                "shell.elements",
                "(missing)",
                "give the number of elements (a whole number >= 1, e.g. 20) or \"auto\" (the engine refines each job's mesh to mesh_tolerance)",
            ));
        };
        let choice = match elements {
            toml::Value::Integer(e) if *e < 1 => {
                return Err(self.invalid(
                    "shell.elements",
                    e,
                    "too few elements: need at least 1 (or \"auto\")",
                ));
            }
            toml::Value::Integer(e) if *e > MAX_ELEMENTS => {
                return Err(self.invalid(
                    "shell.elements",
                    e,
                    format!("too many elements: at most {MAX_ELEMENTS}"),
                ));
            }
            toml::Value::Integer(e) => MeshChoice::Elements(*e as usize),
            toml::Value::String(a) if a == "auto" => MeshChoice::Auto {
                tolerance: s.mesh_tolerance.unwrap_or(MeshChoice::DEFAULT_TOLERANCE),
            },
            other => {
                return Err(self.invalid(
                    "shell.elements",
                    other,
                    "expected a whole number of elements (>= 1) or \"auto\"",
                ));
            }
        };
        if let Some(t) = s.mesh_tolerance {
            if choice.fixed().is_some() {
                return Err(self.invalid(
                    "shell.mesh_tolerance",
                    t,
                    "applies to elements = \"auto\" only (a fixed mesh has no tolerance)",
                ));
            }
            if !(t.is_finite() && t >= 1e-8 && t <= 1e-2) {
                return Err(self.invalid(
                    "shell.mesh_tolerance",
                    t,
                    "must lie in [1e-8, 1e-2] (relative error of the reported quantities)",
                ));
            }
        }
        Ok(choice)
    }

    fn damping(&self, raw: Option<&toml::Value>) -> Result<Vec<f64>, StudyError> {
        let key = "shell.damping_ratio";
        let number = |v: &toml::Value, key: &str| -> Result<f64, StudyError> {
            let z = match v {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                other => {
                    return Err(self.invalid(
                        key,
                        other,
                        "expected a number (ζ, e.g. 0.005 for 0.5 %)",
                    ));
                }
            };
            if !(z.is_finite() && (0.0..1.0).contains(&z)) {
                return Err(self.invalid(key, z, "modal damping ratio must lie in [0, 1)"));
            }
            Ok(z)
        };
        match raw {
            None => Ok(Vec::new()),
            Some(toml::Value::Array(list)) if list.is_empty() => {
                Err(self.invalid(key, "[]", "empty list: give one ζ, or one per mode"))
            }
            Some(toml::Value::Array(list)) => list
                .iter()
                .enumerate()
                .map(|(i, v)| number(v, &format!("{key}[{i}]")))
                .collect(),
            Some(v) => Ok(vec![number(v, key)?]),
        }
    }

    fn kernel_error(&self, key: &str, e: crate::error::Error) -> StudyError {
        match e {
            crate::error::Error::InvalidInput { key, value, reason } => {
                self.invalid(&key, value, reason)
            }
            other => self.invalid(key, "(see message)", other.to_string()),
        }
    }

    fn flow(&self, f: &FlowSection) -> Result<Flow, StudyError> {
        let mut errors = Vec::new();
        if !(f.a_inf.is_finite() && f.a_inf > 0.0) {
            errors.push(self.invalid("flow.a_inf", f.a_inf, "must be finite and > 0"));
        }
        let gamma = f.gamma.unwrap_or(1.4);
        if !(gamma.is_finite() && gamma > 1.0) {
            errors.push(self.invalid("flow.gamma", gamma, "must be finite and > 1"));
        }
        let piston_order = match f.piston_order.unwrap_or(3) {
            1 => 1,
            3 => 3,
            other => {
                errors.push(self.invalid("flow.piston_order", other, "must be 1 or 3"));
                3
            }
        };
        none_of(self.file, errors)?;
        Ok(Flow {
            a_inf: f.a_inf,
            gamma,
            piston_order,
            piston_model: f.piston_model.unwrap_or(PistonModel::Classical),
        })
    }

    fn flutter(&self, f: &FlutterSection) -> Result<FlutterOptions, StudyError> {
        let d = FlutterOptions::default();
        let mut errors = Vec::new();
        let flutter_modes = f.flutter_modes.unwrap_or(d.flutter_modes as i64);
        if flutter_modes < 0 {
            errors.push(self.invalid(
                "flutter.flutter_modes",
                flutter_modes,
                "must be >= 0 (0 means the full FE system)",
            ));
        }
        let p_inf_max = f.p_inf_max.unwrap_or(d.p_inf_max);
        if !(p_inf_max.is_finite() && p_inf_max > 0.0) {
            errors.push(self.invalid("flutter.p_inf_max", p_inf_max, "must be finite and > 0"));
        }
        let check_default =
            FlutterOptions::default_check_modes(flutter_modes.max(0) as usize) as i64;
        let check_modes = f.check_modes.unwrap_or(check_default);
        if check_modes < 0 {
            errors.push(self.invalid("flutter.check_modes", check_modes, "must be >= 0"));
        } else if flutter_modes >= 0
            && check_modes != 0
            && (flutter_modes == 0 || check_modes <= flutter_modes)
        {
            errors.push(self.invalid(
                "flutter.check_modes",
                check_modes,
                format!(
                    "must exceed flutter_modes = {flutter_modes} (a larger basis), or be 0 (no check){}",
                    if flutter_modes == 0 { "; the full FE system has no larger basis" } else { "" }
                ),
            ));
        }
        let basis_tolerance = f.basis_tolerance.unwrap_or(d.basis_tolerance);
        if !(basis_tolerance.is_finite() && (1e-8..=0.5).contains(&basis_tolerance)) {
            errors.push(self.invalid(
                "flutter.basis_tolerance",
                basis_tolerance,
                "must lie in [1e-8, 0.5] (a relative change of p_inf_crit)",
            ));
        }
        none_of(self.file, errors)?;
        Ok(FlutterOptions {
            flutter_modes: flutter_modes as usize,
            p_inf_max,
            check_modes: check_modes as usize,
            basis_tolerance,
        })
    }

    /// `[nonlinear] waves`: a non-empty list of distinct `"standing"`, `"travelling"`.
    fn waves(&self, v: &toml::Value) -> Result<WaveSet, StudyError> {
        let expected = "expected a non-empty list of distinct \"standing\", \"travelling\"";
        let bad = || self.invalid("nonlinear.waves", v, expected);
        let items = v.as_array().filter(|a| !a.is_empty()).ok_or_else(bad)?;
        let mut set = WaveSet {
            standing: false,
            travelling: false,
        };
        for item in items {
            let slot = match item.as_str() {
                Some("standing") => &mut set.standing,
                Some("travelling") => &mut set.travelling,
                _ => return Err(bad()),
            };
            if *slot {
                return Err(bad());
            }
            *slot = true;
        }
        Ok(set)
    }

    fn nonlinear(&self, n: &NonlinearSection) -> Result<NonlinearOptions, StudyError> {
        let d = NonlinearOptions::default();
        let mut errors = Vec::new();
        let axial_modes = n.axial_modes.unwrap_or(d.axial_modes as i64);
        if !(1..=50).contains(&axial_modes) {
            errors.push(self.invalid("nonlinear.axial_modes", axial_modes, "must lie in 1..=50"));
        }
        let model = n.model.unwrap_or(d.model);
        let (lco, continued, hopf) = match &n.lco {
            None | Some(toml::Value::Boolean(false)) => (false, false, false),
            Some(toml::Value::Boolean(true)) => (true, false, false),
            Some(toml::Value::String(s)) if s == "continuation" => (false, true, false),
            Some(toml::Value::String(s)) if s == "hopf" => (false, false, true),
            Some(v) => {
                errors.push(self.invalid(
                    "nonlinear.lco",
                    v,
                    "expected true (time simulation), false, \"continuation\" (periodic orbits) \
                     or \"hopf\" (the Hopf points of the basis)",
                ));
                (false, false, false)
            }
        };
        if (lco || continued || hopf) && model != NonlinearModel::Coupled {
            errors.push(self.invalid(
                "nonlinear.lco",
                if continued {
                    "\"continuation\""
                } else if hopf {
                    "\"hopf\""
                } else {
                    "true"
                },
                if hopf {
                    "the Hopf points are those of the coupled basis: set model = \"coupled\""
                } else {
                    "limit cycles use the coupled model: set model = \"coupled\""
                },
            ));
        }
        let continuation = if continued {
            let c = ContinuationSpec::default();
            let companions_given = n.companions.unwrap_or(c.companions);
            let default_orbits = if companions_given {
                COMPANION_ORBITS
            } else {
                c.orbits
            };
            let orbits = n.continuation_orbits.unwrap_or(default_orbits as i64);
            if !(3..=1000).contains(&orbits) {
                errors.push(self.invalid(
                    "nonlinear.continuation_orbits",
                    orbits,
                    "must lie in 3..=1000",
                ));
            }
            let step = n.continuation_step.unwrap_or(c.step);
            if !(step.is_finite() && step > 0.0 && step <= 1.0) {
                errors.push(self.invalid(
                    "nonlinear.continuation_step",
                    step,
                    "must lie in (0, 1] (arclength in q_lead/h, T/T0, p/p_c)",
                ));
            }
            let quasi_static_axisymmetric = match n.continuation_axisymmetric.as_deref() {
                None | Some("dynamic") => false,
                Some("quasi-static") => true,
                Some(v) => {
                    errors.push(self.invalid(
                        "nonlinear.continuation_axisymmetric",
                        format!("{v:?}"),
                        "expected \"dynamic\" or \"quasi-static\"",
                    ));
                    false
                }
            };
            let shooting = match n.periodic_solver.as_deref() {
                None | Some("harmonic-balance") => false,
                Some("shooting") => true,
                Some(v) => {
                    errors.push(self.invalid(
                        "nonlinear.periodic_solver",
                        format!("{v:?}"),
                        "expected \"harmonic-balance\" or \"shooting\"",
                    ));
                    false
                }
            };
            let companions = n.companions.unwrap_or(c.companions);
            let waves = match &n.waves {
                None if companions => WaveSet::BOTH,
                None => WaveSet::STANDING,
                Some(v) => self.waves(v)?,
            };
            if waves.travelling && !companions {
                return Err(self.invalid(
                    "nonlinear.waves",
                    n.waves
                        .as_ref()
                        .map_or("[\"travelling\"]".into(), |v| v.to_string()),
                    "travelling waves need the companions sin nθ (companions = true)",
                ));
            }
            let p_min = n.continuation_p_min.unwrap_or(c.p_min);
            if !(p_min.is_finite() && (0.0..1.0).contains(&p_min)) {
                errors.push(self.invalid(
                    "nonlinear.continuation_p_min",
                    p_min,
                    "must lie in [0, 1) (p_inf / p_c below which a branch ends)",
                ));
            }
            let amplitude_max = n.continuation_amplitude_max.unwrap_or(c.amplitude_max);
            if !(amplitude_max.is_finite() && amplitude_max > 0.0) {
                errors.push(self.invalid(
                    "nonlinear.continuation_amplitude_max",
                    amplitude_max,
                    "must be a positive A/h (above it a branch ends)",
                ));
            }
            for (key, given) in [
                ("nonlinear.continuation_p_min", n.continuation_p_min),
                (
                    "nonlinear.continuation_amplitude_max",
                    n.continuation_amplitude_max,
                ),
            ] {
                if let (Some(v), false) = (given, companions) {
                    errors.push(self.invalid(
                        key,
                        v,
                        "ends the branches of the nonlinear flutter boundary: only with \
                         companions = true",
                    ));
                }
            }
            let basis_check = n.basis_check.unwrap_or(companions);
            let basis_tolerance = n.basis_tolerance.unwrap_or(NONLINEAR_BASIS_TOLERANCE);
            if !(basis_tolerance.is_finite() && basis_tolerance > 0.0) {
                errors.push(self.invalid(
                    "nonlinear.basis_tolerance",
                    basis_tolerance,
                    "must be a positive relative change of p_inf (the largest of a converged \
                     lowest stable limit cycle)",
                ));
            }
            if let (Some(true), false) = (n.basis_check, companions) {
                errors.push(self.invalid(
                    "nonlinear.basis_check",
                    true,
                    "checks the lowest stable limit cycle of the nonlinear flutter boundary: only \
                     with companions = true",
                ));
            }
            if let (Some(v), false) = (n.basis_tolerance, basis_check && companions) {
                errors.push(self.invalid(
                    "nonlinear.basis_tolerance",
                    v,
                    "is the basis check's: only with companions = true and basis_check = true",
                ));
            }
            if companions && shooting {
                return Err(self.invalid(
                    "nonlinear.periodic_solver",
                    "\"shooting\"",
                    "the companions' multipliers of a standing wave are taken on its Fourier \
                     series: use \"harmonic-balance\", or companions = false",
                ));
            }
            Some(ContinuationSpec {
                orbits: orbits.max(0) as usize,
                step,
                quasi_static_axisymmetric,
                shooting,
                companions,
                waves,
                p_min,
                amplitude_max,
                basis_check: (basis_check && companions).then_some(basis_tolerance),
            })
        } else {
            for (key, given) in [
                (
                    "nonlinear.continuation_orbits",
                    n.continuation_orbits.map(|v| v.to_string()),
                ),
                (
                    "nonlinear.continuation_step",
                    n.continuation_step.map(|v| v.to_string()),
                ),
                (
                    "nonlinear.continuation_p_min",
                    n.continuation_p_min.map(|v| v.to_string()),
                ),
                (
                    "nonlinear.continuation_amplitude_max",
                    n.continuation_amplitude_max.map(|v| v.to_string()),
                ),
                (
                    "nonlinear.basis_check",
                    n.basis_check.map(|v| v.to_string()),
                ),
                (
                    "nonlinear.basis_tolerance",
                    n.basis_tolerance.map(|v| v.to_string()),
                ),
                (
                    "nonlinear.continuation_axisymmetric",
                    n.continuation_axisymmetric
                        .as_ref()
                        .map(|v| format!("{v:?}")),
                ),
                (
                    "nonlinear.periodic_solver",
                    n.periodic_solver.as_ref().map(|v| format!("{v:?}")),
                ),
                ("nonlinear.waves", n.waves.as_ref().map(|v| v.to_string())),
                ("nonlinear.companions", n.companions.map(|v| v.to_string())),
            ] {
                if let Some(v) = given {
                    errors.push(self.invalid(key, v, "only with lco = \"continuation\""));
                }
            }
            None
        };
        // Limit cycles are bounded by the structure's geometric nonlinearity
        // Donnell unless said otherwise; linear for everything else.
        let structure = match &n.structure {
            None if lco || continued || hopf => crate::nonlinear::StructureModel::Donnell,
            None => crate::nonlinear::StructureModel::Linear,
            Some(v) => v.parse().unwrap_or_else(|_| {
                errors.push(self.invalid(
                    "nonlinear.structure",
                    format!("{v:?}"),
                    "expected \"linear\", \"donnell\" or \"sanders-koiter\"",
                ));
                crate::nonlinear::StructureModel::Linear
            }),
        };
        if structure != crate::nonlinear::StructureModel::Linear && model != NonlinearModel::Coupled
        {
            errors.push(self.invalid(
                "nonlinear.structure",
                format!("{:?}", structure.as_str()),
                "a nonlinear structure uses the coupled model: set model = \"coupled\"",
            ));
        }
        let mut family = |key: &str, given: Option<i64>| match given {
            None => None,
            Some(a) if (1..=50).contains(&a) => Some(a as usize),
            Some(a) => {
                errors.push(self.invalid(key, a, "must lie in 1..=50"));
                None
            }
        };
        let axisymmetric_modes = family("nonlinear.axisymmetric_modes", n.axisymmetric_modes);
        let double_modes = family("nonlinear.double_modes", n.double_modes);
        let max_degree = crate::nonlinear::InplaneBasis::MAX_DEGREE as i64;
        let inplane_degree = match n.inplane_degree {
            None => None,
            Some(_) if structure == crate::nonlinear::StructureModel::Linear => {
                errors.push(self.invalid(
                    "nonlinear.inplane_degree",
                    n.inplane_degree.unwrap_or_default(),
                    "is the in-plane fields' of a nonlinear structure: only with structure = \"donnell\" or \"sanders-koiter\"",
                ));
                None
            }
            Some(d) if (1..=max_degree).contains(&d) => Some(d as usize),
            Some(d) => {
                errors.push(self.invalid(
                    "nonlinear.inplane_degree",
                    d,
                    format!("must lie in 1..={max_degree}"),
                ));
                None
            }
        };
        // Frequency–amplitude points start quasi-statically with a nonlinear
        // structure; limit cycles start from the lead mode (a disturbance, or
        // the Hopf eigenvector) whatever `start` says.
        let frequency_runs = !lco && !continued && !hopf;
        let start = match n.start.as_deref() {
            None if frequency_runs => crate::nonlinear::default_start(structure),
            None => crate::nonlinear::Start::LeadOnly,
            Some("lead-only") => crate::nonlinear::Start::LeadOnly,
            Some("quasi-static") => crate::nonlinear::Start::QuasiStatic,
            Some(v) => {
                errors.push(self.invalid(
                    "nonlinear.start",
                    format!("{v:?}"),
                    "expected \"lead-only\" or \"quasi-static\"",
                ));
                crate::nonlinear::Start::LeadOnly
            }
        };
        let steps = n.steps_per_period.unwrap_or(if frequency_runs {
            crate::nonlinear::default_steps_per_period(structure, start) as i64
        } else {
            crate::nonlinear::limit_cycle_steps_per_period(structure) as i64
        });
        if !(100..=100_000).contains(&steps) {
            errors.push(self.invalid(
                "nonlinear.steps_per_period",
                steps,
                "must lie in 100..=100000 (RK4 needs at least 100 steps per shortest period)",
            ));
        }
        none_of(self.file, errors)?;
        Ok(NonlinearOptions {
            model,
            lco,
            axial_modes: axial_modes as usize,
            steps_per_period: steps as usize,
            structure,
            axisymmetric_modes,
            double_modes,
            inplane_degree,
            start,
            continuation,
            hopf,
        })
    }

    /// `[imperfection]`, against the sections it depends on: read only by
    /// `lco = "hopf"` (the orbits of an imperfect shell are not computed:
    /// another analysis would give the perfect shell's), Donnell's strains,
    /// and every shape a mode of the basis at every n of the grid.
    fn imperfection(
        &self,
        raw: &ImperfectionSection,
        analysis: Analysis,
        nl: &NonlinearOptions,
        grid: &super::Grid,
    ) -> Result<crate::nonlinear::model::imperfection::Imperfection, StudyError> {
        use crate::nonlinear::Trig;
        use crate::nonlinear::model::imperfection::{Imperfection, ImperfectionShape};
        let mut errors = Vec::new();
        let reader = "is read by analysis = \"nonlinear\" with lco = \"hopf\" only (the Hopf \
                      points of the imperfect shell)";
        if analysis != Analysis::Nonlinear || !nl.hopf {
            let what = if analysis != Analysis::Nonlinear {
                format!("analysis = \"{analysis}\"")
            } else if nl.continuation.is_some() {
                "lco = \"continuation\"".to_string()
            } else if nl.lco {
                "lco = true".to_string()
            } else {
                "lco = false".to_string()
            };
            let why = if analysis == Analysis::Nonlinear {
                "; the limit cycles, branches and frequency points of an imperfect shell are \
                 not implemented, and this analysis would compute the perfect shell's"
            } else {
                ""
            };
            return Err(self.invalid(
                "imperfection",
                format!("(present, with {what})"),
                format!("{reader}{why}"),
            ));
        }
        if nl.structure != crate::nonlinear::StructureModel::Donnell {
            errors.push(self.invalid(
                "nonlinear.structure",
                format!("{:?}", nl.structure.as_str()),
                "an [imperfection] needs Donnell's strains: structure = \"donnell\"",
            ));
        }
        if raw.shapes.is_empty() {
            errors.push(self.invalid(
                "imperfection.shapes",
                "[]",
                "give at least one shape { k, trig, m, amplitude }",
            ));
        }
        // The wave numbers of the grid (a range of n is at most MAX_N + 1 values).
        let ns: Vec<usize> = (0..grid.n.len()).map(|i| grid.n.get(i) as usize).collect();
        // Each accepted shape with its index in the list as written.
        let mut shapes: Vec<(usize, ImperfectionShape)> = Vec::new();
        for (i, s) in raw.shapes.iter().enumerate() {
            let key = |field: &str| format!("imperfection.shapes[{i}].{field}");
            let trig = match s.trig.as_deref() {
                None | Some("cos") => Trig::Cos,
                Some("sin") => Trig::Sin,
                Some(v) => {
                    errors.push(self.invalid(
                        &key("trig"),
                        format!("{v:?}"),
                        "expected \"cos\" or \"sin\"",
                    ));
                    continue;
                }
            };
            if !(0..=(2 * MAX_N as i64)).contains(&s.k) {
                errors.push(self.invalid(&key("k"), s.k, "must be 0, n or 2n of the grid"));
                continue;
            }
            let k = s.k as usize;
            if k == 0 && trig == Trig::Sin {
                errors.push(self.invalid(
                    &key("trig"),
                    "\"sin\"",
                    "the axisymmetric family (k = 0) has no sin: trig = \"cos\"",
                ));
            }
            // The family of k at each n, and its radial modes.
            let mut modes = usize::MAX;
            let mut bad_k = None;
            for &n in &ns {
                let family = if k == 0 {
                    Some(nl.axisymmetric_modes.unwrap_or(nl.axial_modes))
                } else if k == n {
                    Some(nl.axial_modes)
                } else if k == 2 * n {
                    Some(nl.double_modes.unwrap_or(nl.axial_modes))
                } else {
                    None
                };
                match family {
                    Some(m) => modes = modes.min(m),
                    None => {
                        bad_k = Some(n);
                        break;
                    }
                }
            }
            if let Some(n) = bad_k {
                errors.push(self.invalid(
                    &key("k"),
                    k,
                    format!(
                        "not a family of the basis at n = {n} of the grid: 0 (axisymmetric), \
                         n = {n} or 2n = {}",
                        2 * n
                    ),
                ));
                continue;
            }
            if !(1..=modes as i64).contains(&s.m) {
                errors.push(self.invalid(
                    &key("m"),
                    s.m,
                    format!(
                        "the axial mode (1-based) must lie in 1..={modes}, the radial modes of \
                         the family k = {k} in the basis (nonlinear.axial_modes, \
                         double_modes, axisymmetric_modes)"
                    ),
                ));
                continue;
            }
            if !s.amplitude.is_finite() {
                errors.push(self.invalid(
                    &key("amplitude"),
                    s.amplitude,
                    "must be a finite A/h (signed: negative is inward for k = 0)",
                ));
                continue;
            }
            let shape = ImperfectionShape {
                n: k,
                trig,
                axial: s.m as usize - 1,
                amplitude: s.amplitude,
            };
            if let Some(&(j, _)) = shapes
                .iter()
                .find(|(_, o)| (o.n, o.trig, o.axial) == (k, trig, shape.axial))
            {
                errors.push(self.invalid(
                    &format!("imperfection.shapes[{i}]"),
                    format!(
                        "k = {k}, trig = {:?}, m = {}",
                        s.trig.as_deref().unwrap_or("cos"),
                        s.m
                    ),
                    format!("the mode of imperfection.shapes[{j}] again: give it one amplitude"),
                ));
                continue;
            }
            shapes.push((i, shape));
        }
        none_of(self.file, errors)?;
        Ok(Imperfection {
            shapes: shapes.into_iter().map(|(_, s)| s).collect(),
        })
    }
}
