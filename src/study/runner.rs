//! The runner: evaluates a plan's jobs on a local rayon pool and sends each
//! record to the collector.
//!
//! Work shared between jobs is done once: the jobs of one n form a group
//! (consecutive in the plan, n being outermost) whose structural system
//! (element matrices, assembly, end conditions) is built once and reused by
//! every (pm, px, mach, …) job of that n. Groups and jobs are ranges of plan
//! indices, split by rayon: nothing is materialised, and only the systems
//! of the groups in flight are in memory.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::nonlinear::NonlinearModalSystem;
use crate::shell::{Mesh, Prestress, StructuralSystem};
use crate::solve::flutter::AeroelasticSystem;
use crate::study::MAX_JOBS_WITHOUT_FORCE;
use crate::study::collector::{Collector, OutputLock, scan_existing};
use crate::study::error::StudyError;
use crate::study::plan::{Job, Plan, Shard};
use crate::study::record::{MODES_KEPT, Outcome, Record};
use crate::study::spec::{Analysis, Study};

/// How a study is run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub out: PathBuf,
    /// Worker threads; `None` = all cores.
    pub threads: Option<usize>,
    pub shard: Shard,
    /// Start over instead of resuming.
    pub fresh: bool,
    /// Allow plans above [`MAX_JOBS_WITHOUT_FORCE`].
    pub force: bool,
    /// Draw a progress bar on stderr (it still hides itself when stderr
    /// is not a terminal).
    pub progress: bool,
    /// Test hook: sleep this long in every job, so that crash-and-resume
    /// tests can kill a run part-way through whatever the kernel's speed.
    pub job_delay: Option<Duration>,
}

impl RunOptions {
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            threads: None,
            shard: Shard::ALL,
            fresh: false,
            force: false,
            progress: false,
            job_delay: None,
        }
    }
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub out: PathBuf,
    /// Jobs in this shard of the plan.
    pub planned: u64,
    pub ok: u64,
    pub errors: u64,
    /// Jobs already in the file.
    pub skipped: u64,
    /// Records in the file that belong to no job of this plan (another
    /// study or shard wrote there).
    pub foreign: u64,
    /// Bytes of a truncated last line cut off before resuming.
    pub truncated_bytes: u64,
    pub threads: usize,
    pub wall: Duration,
}

impl RunSummary {
    pub fn one_line(&self) -> String {
        let secs = self.wall.as_secs_f64();
        let done = self.ok + self.errors;
        let rate = if secs > 0.0 { done as f64 / secs } else { 0.0 };
        format!(
            "{} ok, {} errors, {} skipped of {} jobs in {:.2} s ({:.1} jobs/s, {} threads) -> {}",
            self.ok,
            self.errors,
            self.skipped,
            self.planned,
            secs,
            rate,
            self.threads,
            self.out.display()
        )
    }
}

/// Runs (or resumes) a study into `opts.out`.
pub fn run(study: &Study, file: &str, opts: &RunOptions) -> Result<RunSummary, StudyError> {
    let start = Instant::now();
    let plan = Plan::new(study, file)?;
    if plan.total() > MAX_JOBS_WITHOUT_FORCE && !opts.force {
        return Err(StudyError::TooManyJobs {
            file: file.to_string(),
            jobs: plan.total() as u128,
            cap: MAX_JOBS_WITHOUT_FORCE,
        });
    }
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("shellflutter-worker-{i}"))
        .build()
        .map_err(|e| StudyError::io("starting the thread pool", std::io::Error::other(e)))?;
    // Parallelism is between jobs; inside one, faer runs sequentially.
    faer::set_global_parallelism(faer::Par::Seq);

    if let Some(dir) = opts.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| StudyError::io(format!("creating {}", dir.display()), e))?;
    }
    let _lock = OutputLock::acquire(&opts.out)?;
    let existing = if opts.fresh {
        Default::default()
    } else {
        scan_existing(&opts.out)?
    };

    let planned = plan.shard_len(opts.shard);
    let bar = progress_bar(opts.progress);
    // Only a visible bar needs the count of pending jobs up front; the
    // summary's count of skipped jobs comes from the run itself.
    if !bar.is_hidden() {
        let done = if existing.ids.is_empty() {
            0
        } else {
            plan.jobs(opts.shard)
                .filter(|j| existing.ids.contains(&j.id))
                .count() as u64
        };
        bar.set_length(planned - done);
    }
    let bar_in_collector = bar.clone();
    let collector = Collector::start(&opts.out, opts.fresh, move |_| bar_in_collector.inc(1))?;
    let ctx = JobContext::new(study, opts.job_delay);
    let abort = AtomicBool::new(false);
    let skipped = AtomicU64::new(0);
    let sender = collector.sender();
    let groups = plan.n_groups();
    pool.install(|| {
        // Outer parallelism over n, inner over the jobs of one n: many n
        // spread over the threads, a single n with many jobs too, and each
        // structural system is built once, by the task that owns its n.
        (0..groups)
            .into_par_iter()
            .for_each_with(sender, |tx, group| {
                let positions = plan.group_positions(group, opts.shard);
                let pending = |p: &u64| {
                    let job = plan.job(plan.shard_index(opts.shard, *p));
                    !existing.ids.contains(&job.id)
                };
                let todo = positions.clone().filter(pending).count() as u64;
                skipped.fetch_add(positions.end - positions.start - todo, Ordering::Relaxed);
                // A finished n (resume) costs no assembly.
                if todo == 0 || abort.load(Ordering::Relaxed) {
                    return;
                }
                let n = plan.job(plan.shard_index(opts.shard, positions.start)).n;
                let group_ctx = ctx.group(n);
                positions
                    .into_par_iter()
                    .filter(pending)
                    .for_each_with(tx.clone(), |tx, p| {
                        if abort.load(Ordering::Relaxed) {
                            return;
                        }
                        let job = plan.job(plan.shard_index(opts.shard, p));
                        let record = evaluate_guarded(&group_ctx, &job);
                        if tx.send(record).is_err() {
                            // The writer stopped (disk full, …): finish() reports why.
                            abort.store(true, Ordering::Relaxed);
                        }
                    });
            });
    });
    let written = collector.finish()?;
    bar.finish_and_clear();
    let skipped = skipped.into_inner();
    let foreign = (existing.ids.len() as u64).saturating_sub(skipped);
    Ok(RunSummary {
        out: opts.out.clone(),
        planned,
        ok: written.ok,
        errors: written.errors,
        skipped,
        foreign,
        truncated_bytes: existing.truncated_bytes,
        threads,
        wall: start.elapsed(),
    })
}

fn progress_bar(wanted: bool) -> ProgressBar {
    use std::io::IsTerminal;
    if !wanted || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40.cyan/blue} {pos}/{len} jobs  {rate}  ETA {eta}  [{elapsed_precise}]",
        )
        .expect("valid template")
        .with_key(
            "rate",
            |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.1} jobs/s", state.per_sec());
            },
        ),
    );
    bar
}

/// What every job of a study shares.
pub struct JobContext<'a> {
    pub study: &'a Study,
    mesh: Result<Mesh, String>,
    job_delay: Option<Duration>,
}

impl<'a> JobContext<'a> {
    pub fn new(study: &'a Study, job_delay: Option<Duration>) -> Self {
        Self {
            study,
            mesh: Mesh::uniform(study.shell.length, study.elements).map_err(|e| e.to_string()),
            job_delay,
        }
    }

    /// Builds what the jobs of wave number n share: the structural system
    /// (a failure, or a panic, becomes every job's error message).
    pub fn group(&self, n: usize) -> GroupContext<'_> {
        let build = || {
            let mesh = self.mesh.as_ref().map_err(Clone::clone)?;
            StructuralSystem::new(&self.study.shell, self.study.ends, mesh, n)
                .map(Arc::new)
                .map_err(|e| e.to_string())
        };
        let system = catch_unwind(AssertUnwindSafe(build))
            .unwrap_or_else(|payload| Err(panic_message(payload.as_ref())));
        GroupContext {
            ctx: self,
            n,
            system,
            nonlinear: Mutex::new(HashMap::new()),
        }
    }
}

/// The shared work of the jobs of one n.
pub struct GroupContext<'a> {
    pub ctx: &'a JobContext<'a>,
    pub n: usize,
    pub system: Result<Arc<StructuralSystem>, String>,
    /// Nonlinear modal systems (modes, tensors, onset) per (pm, px, mach), built
    /// by the first job that needs one and reused by every amplitude and p∞.
    nonlinear: Mutex<HashMap<[u64; 3], Arc<OnceLock<SharedNonlinear>>>>,
}

type SharedNonlinear = Result<Arc<NonlinearShared>, String>;

/// What the nonlinear jobs of one (n, pm, px, mach) share.
pub struct NonlinearShared {
    pub system: NonlinearModalSystem,
    /// Linear flutter onset of the basis, for jobs without their own p∞.
    pub onset: Option<Result<f64, String>>,
}

impl GroupContext<'_> {
    pub fn study(&self) -> &Study {
        self.ctx.study
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let msg = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".to_string());
    format!("internal error (panic): {msg}")
}

/// [`evaluate`], with a panic turned into an error record: one bad job
/// never stops the study.
pub fn evaluate_guarded(g: &GroupContext, job: &Job) -> Record {
    if let Some(d) = g.ctx.job_delay {
        std::thread::sleep(d);
    }
    catch_unwind(AssertUnwindSafe(|| evaluate(g, job)))
        .unwrap_or_else(|payload| record(g, job, Outcome::Error(panic_message(payload.as_ref()))))
}

/// Evaluates one job: the dispatch on the study's analysis.
pub fn evaluate(g: &GroupContext, job: &Job) -> Record {
    let outcome = match g.study().analysis {
        Analysis::Modes => evaluate_modes(g, job),
        Analysis::Flutter => evaluate_flutter(g, job),
        Analysis::Nonlinear => evaluate_nonlinear(g, job),
    };
    record(g, job, outcome)
}

fn record(g: &GroupContext, job: &Job, outcome: Outcome) -> Record {
    let study = g.study();
    Record {
        job: *job,
        analysis: study.analysis,
        model: (study.analysis == Analysis::Nonlinear).then_some(study.nonlinear.model),
        structure: (study.analysis == Analysis::Nonlinear
            && study.nonlinear.structure != crate::nonlinear::StructureModel::Linear)
            .then_some(study.nonlinear.structure),
        outcome,
    }
}

/// Natural frequencies of the prestressed shell for the job's n.
fn evaluate_modes(g: &GroupContext, job: &Job) -> Outcome {
    let freqs = g.system.clone().and_then(|sys| {
        sys.frequencies_hz(Prestress::new(job.pm, job.px))
            .map_err(|e| e.to_string())
    });
    match freqs {
        Ok(mut f) => {
            f.truncate(MODES_KEPT);
            Outcome::Modes { freqs_hz: f }
        }
        Err(e) => Outcome::Error(e),
    }
}

/// The kernel's flow for a job: the study's [flow] at the job's Mach number.
fn kernel_flow(study: &Study, job: &Job) -> Result<crate::aero::Flow, String> {
    let flow = study.flow.ok_or("a flow section is required")?;
    let mach = job.mach.ok_or("the job has no Mach number")?;
    Ok(crate::aero::Flow {
        mach,
        a_inf: flow.a_inf,
        gamma: flow.gamma,
        model: flow.piston_model,
    })
}

/// Linear flutter onset of the job's (n, pm, px, M) in the basis of the lowest
/// `flutter_modes` in-vacuo modes.
fn evaluate_flutter(g: &GroupContext, job: &Job) -> Outcome {
    let study = g.study();
    let run = || -> Result<Outcome, String> {
        let sys = g.system.clone()?;
        let flow = kernel_flow(study, job)?;
        let modes = study.flutter.flutter_modes;
        let aero = AeroelasticSystem::new(&sys, Prestress::new(job.pm, job.px), &flow, modes)
            .map_err(|e| e.to_string())?;
        let opts = crate::solve::flutter::FlutterOptions {
            modes,
            p_inf_max: study.flutter.p_inf_max,
            ..Default::default()
        };
        let r = aero.critical_p_inf(&opts).map_err(|e| e.to_string())?;
        Ok(Outcome::Flutter {
            p_inf_crit: r.p_inf_crit,
            flutter_freq_hz: r.flutter_freq_hz,
            note: r.note,
            participating_modes: r.participating_modes,
            basis_size: r.basis_size,
        })
    };
    run().unwrap_or_else(Outcome::Error)
}

/// The kernel's options for the study's `[nonlinear]` and `[flutter]` sections.
fn kernel_nonlinear_options(study: &Study) -> crate::nonlinear::NonlinearOptions {
    let d = crate::nonlinear::NonlinearOptions::default();
    let nl = &study.nonlinear;
    let basis = crate::nonlinear::BasisSpec {
        axial_modes: nl.axial_modes,
        axisymmetric_modes: nl.axisymmetric_modes,
        ..d.basis
    };
    // A limit cycle's onset must come from the same basis as its dynamics
    // (a smaller basis can flutter below the 10-mode onset).
    let modes = if nl.lco {
        basis.axial_modes
    } else {
        study.flutter.flutter_modes
    };
    crate::nonlinear::NonlinearOptions {
        basis,
        steps_per_period: nl.steps_per_period,
        structure: crate::nonlinear::StructureOptions {
            model: nl.structure,
            ..Default::default()
        },
        start: nl.start,
        flutter: crate::solve::flutter::FlutterOptions {
            modes,
            p_inf_max: study.flutter.p_inf_max,
            ..Default::default()
        },
        ..d
    }
}

impl GroupContext<'_> {
    /// The nonlinear modal system of the job's (pm, px, mach), built once.
    fn nonlinear_shared(&self, job: &Job) -> SharedNonlinear {
        let key = [
            job.pm.to_bits(),
            job.px.to_bits(),
            job.mach.unwrap_or(0.0).to_bits(),
        ];
        let cell = {
            let mut map = self.nonlinear.lock().unwrap_or_else(|e| e.into_inner());
            map.entry(key).or_default().clone()
        };
        cell.get_or_init(|| {
            let study = self.study();
            let sys = self.system.clone()?;
            let flow = kernel_flow(study, job)?;
            let prestress = Prestress::new(job.pm, job.px);
            let opts = kernel_nonlinear_options(study);
            let system =
                NonlinearModalSystem::new(&sys, prestress, &flow, study.nonlinear.model, &opts)
                    .map_err(|e| e.to_string())?;
            let onset = study.grid.p_inf.is_none().then(|| {
                crate::nonlinear::linear_onset(&sys, prestress, &flow, &opts.flutter)
                    .map_err(|e| e.to_string())
            });
            Ok(Arc::new(NonlinearShared { system, onset }))
        })
        .clone()
    }
}

/// A frequency–amplitude point (omega_NL/omega at A/h), or with `lco = true`
/// a limit-cycle run, at the job's p∞ or at its own linear onset.
fn evaluate_nonlinear(g: &GroupContext, job: &Job) -> Outcome {
    let run = || -> Result<Outcome, String> {
        let shared = g.nonlinear_shared(job)?;
        let p_inf = match (job.p_inf, &shared.onset) {
            (Some(p), _) => p,
            (None, Some(onset)) => onset.clone()?,
            (None, None) => return Err("no p_inf and no onset".to_string()),
        };
        if g.study().nonlinear.lco {
            let opts = crate::nonlinear::LcoOptions {
                disturbance_over_h: job
                    .amplitude
                    .unwrap_or(crate::nonlinear::LcoOptions::default().disturbance_over_h),
                ..Default::default()
            };
            let cycle = shared
                .system
                .limit_cycle(p_inf, &opts)
                .map_err(|e| e.to_string())?;
            return Ok(Outcome::LimitCycle(cycle));
        }
        let amplitude = job.amplitude.ok_or("the job has no amplitude")?;
        let point = shared
            .system
            .frequency_point(p_inf, amplitude)
            .map_err(|e| e.to_string())?;
        Ok(Outcome::Nonlinear {
            p_inf: point.p_inf,
            omega_linear_hz: point.omega_linear_hz,
            omega_ratio: point.omega_ratio,
            omega_nl_hz: point.omega_nl_hz,
            basis_size: point.basis_size,
            coefficients: point.coefficients,
        })
    };
    run().unwrap_or_else(Outcome::Error)
}

/// Estimated cost of a plan, for `shellflutter plan`: a rough model, good
/// to a factor of a few.
#[derive(Debug, Clone, Copy)]
pub struct WorkEstimate {
    pub systems: u64,
    pub solves: u64,
    pub dof: usize,
    pub cpu_seconds: f64,
}

pub fn estimate(plan: &Plan, shard: Shard) -> WorkEstimate {
    let study = plan.study();
    let dof = study.dof();
    let jobs = plan.shard_len(shard);
    let systems = plan.distinct_n().min(jobs);
    // Measured on one core of this kind of machine (Olson & Fung's shell):
    // a modes job (eigen solve of the reduced system) ~0.4 ms at 84 DOF,
    // scaling as dof³; building one structural system ~0.5 ms per element.
    // Flutter and nonlinear jobs: a modal basis plus the search or the RK4
    // integration, guessed until their kernels are measured.
    let d = dof as f64 / 84.0;
    let solve = 4e-4 * d * d * d;
    let per_job = match study.analysis {
        Analysis::Modes => solve,
        Analysis::Flutter => 3.0 * solve + 5e-3,
        Analysis::Nonlinear => 3.0 * solve + 5e-2,
    };
    let assembly = 5e-4 * study.elements as f64;
    WorkEstimate {
        systems,
        solves: jobs,
        dof,
        cpu_seconds: jobs as f64 * per_job + systems as f64 * assembly,
    }
}

/// Where `run` writes by default: `results/<name>.jsonl`, with the shard in
/// the name when sharded (so that the shards of one study never share a
/// file or a lock).
pub fn default_out(study: &Study, shard: Shard) -> PathBuf {
    let name = if shard == Shard::ALL {
        format!("{}.jsonl", study.name)
    } else {
        format!("{}.shard-{}-of-{}.jsonl", study.name, shard.k, shard.n)
    };
    Path::new("results").join(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panics_become_messages() {
        let caught = catch_unwind(|| panic!("index {} out of range", 7)).unwrap_err();
        assert_eq!(
            panic_message(caught.as_ref()),
            "internal error (panic): index 7 out of range"
        );
        let caught = catch_unwind(|| std::panic::panic_any(42u8)).unwrap_err();
        assert!(panic_message(caught.as_ref()).contains("unknown panic payload"));
    }

    #[test]
    fn default_outputs_name_the_shard() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/studies/olson-fung-modes.toml"
        ))
        .unwrap();
        let s = Study::from_toml(&text, "modes").unwrap();
        assert_eq!(
            default_out(&s, Shard::ALL),
            Path::new("results/olson-fung-modes.jsonl")
        );
        assert_eq!(
            default_out(&s, Shard { k: 2, n: 8 }),
            Path::new("results/olson-fung-modes.shard-2-of-8.jsonl")
        );
        let plan = Plan::new(&s, "modes").unwrap();
        let e = estimate(&plan, Shard::ALL);
        // 80 elements: 4 dofs on each of 81 nodal circles.
        assert_eq!((e.systems, e.solves, e.dof), (40, 80, 324));
        assert!(e.cpu_seconds > 0.01 && e.cpu_seconds < 10.0, "{e:?}");
    }
}
