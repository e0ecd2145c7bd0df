//! The runner: evaluates a plan's jobs on a local rayon pool and sends each
//! record to the collector.
//!
//! Work shared between jobs is done once: the jobs of one n form a group
//! (consecutive in the plan, n being outermost) whose structural system
//! (element matrices, assembly, end conditions) is built once and reused by
//! every (pm, px, mach, …) job of that n. Groups and jobs are ranges of plan
//! indices, split by rayon: nothing is materialised, and only the systems
//! of the groups in flight are in memory.

use std::collections::{HashMap, HashSet};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::SyncSender;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::study::MAX_JOBS_WITHOUT_FORCE;
use crate::study::analysis::branch::BranchOptions;
use crate::study::analysis::nonlinear::{NonlinearKind, NonlinearSettings, PreparedNonlinear};
use crate::study::analysis::{
    self, AnalysisError, Conditions, MeshUsed, OnMesh, ShellModel, WaveContext,
};
use crate::study::collector::{
    Collector, Existing, OutputLock, RejectedLine, any_sealed_line, check_ours, move_aside,
    scan_existing,
};
use crate::study::error::StudyError;
use crate::study::interrupt::Interrupt;
use crate::study::line::{JobFields, LineFault};
use crate::study::plan::{Job, JobId, Plan, Shard};
use crate::study::provenance::{
    self, Meta, MetaFile, RunInfo, meta_path, plan_changes, read_meta, write_meta,
};
use crate::study::record::{Outcome, Record};
use crate::study::spec::{Analysis, Flow, Study};

/// The most worker threads a run takes (`--threads`, `threads=`).
pub const MAX_THREADS: usize = 4096;

/// How a study is run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub out: PathBuf,
    /// Worker threads (1..=[`MAX_THREADS`]); `None` = all cores.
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
    /// Test hook: the jobs this run starts after its first `hold_after`
    /// wait (each saying `test hook: a job held` on stderr) until the
    /// process is killed or the run has taken note of a signal
    /// ([`Interrupt::acknowledge`]), and then run as the jobs in flight; so a kill or a signal lands at a known number of
    /// lines on file whatever the machine's load.
    pub hold_after: Option<u64>,
    /// Signals that stop the run early (`None`: it runs to the end).
    pub interrupt: Option<Arc<Interrupt>>,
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
            hold_after: None,
            interrupt: None,
        }
    }
}

/// How the run found the output's meta (`<out>.meta.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetaAction {
    /// A new output (or `--fresh`, or one without records): a new meta.
    New,
    /// The meta names this plan: the run is added to its `runs`.
    Resumed,
    /// An output of an older version, without a meta, whose records are
    /// all jobs of this plan: a meta was written for it.
    Adopted,
    /// An output without a meta whose lines are sealed (written by a
    /// version that writes metas: the meta was deleted, or the file copied
    /// without it), whose records are all verified jobs of this plan: a
    /// meta was written for it, and its lines stay sealed.
    Rebuilt,
}

/// A run stopped by a signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Interrupted {
    pub signal: i32,
    /// 128 + signal (130 for SIGINT, 143 for SIGTERM).
    pub exit_code: u8,
    /// A second signal dropped the jobs in flight.
    pub dropped_in_flight: bool,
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
    /// Records in the file that belong to no job of this shard (another
    /// shard of the plan wrote there).
    pub foreign: u64,
    /// Bytes of a truncated last line cut off before resuming.
    pub truncated_bytes: u64,
    /// Lines that were no records of the plan, moved to `<out>.rejected`
    /// (their jobs ran again).
    pub rejected: Vec<RejectedLine>,
    pub threads: usize,
    pub wall: Duration,
    /// Short plan hash (the records' `plan`).
    pub plan: String,
    pub meta: MetaAction,
    pub interrupted: Option<Interrupted>,
}

impl RunSummary {
    /// Jobs of this shard in the file now.
    pub fn done(&self) -> u64 {
        self.skipped + self.ok + self.errors
    }

    /// Jobs of this shard still to run.
    pub fn left(&self) -> u64 {
        self.planned.saturating_sub(self.done())
    }

    pub fn one_line(&self) -> String {
        let secs = self.wall.as_secs_f64();
        let done = self.ok + self.errors;
        use crate::study::counted;
        format!(
            "{} ok, {}, {} skipped of {} in {:.2} s ({}, {}) -> {}",
            self.ok,
            counted(self.errors as u64, "error", "errors"),
            self.skipped,
            counted(self.planned as u64, "job", "jobs"),
            secs,
            pace(done, secs),
            counted(self.threads as u64, "thread", "threads"),
            self.out.display()
        )
    }
}

/// Jobs per second, or seconds per job when a job takes longer than a
/// second (a continuation branch: "0.0 jobs/s" would say nothing).
fn pace(done: u64, secs: f64) -> String {
    if done == 0 || secs <= 0.0 {
        "no jobs run".to_string()
    } else if (done as f64) < secs {
        format!("{:.1} s/job", secs / done as f64)
    } else {
        format!("{:.1} jobs/s", done as f64 / secs)
    }
}

/// Refuses an output that exists but is not a regular file (`/dev/full`, a
/// directory): it can be neither resumed nor cut.
fn check_regular(out: &Path) -> Result<(), StudyError> {
    // `--out newdir/`: a directory by its name, though none exists (the
    // open would say "Is a directory" of a directory that does not exist).
    if out.as_os_str().as_encoded_bytes().ends_with(b"/") && !out.exists() {
        return Err(StudyError::NotResults {
            out: out.to_path_buf(),
            reason: format!(
                "it ends in / and so names a directory (none exists there): give a file, e.g. {}",
                out.join("NAME.jsonl").display()
            ),
        });
    }
    match std::fs::metadata(out) {
        Ok(m) if !m.is_file() => Err(StudyError::io(
            format!("output {}", out.display()),
            std::io::Error::other("not a regular file"),
        )),
        _ => Ok(()),
    }
}

/// Reads what an output holds and settles its meta before any record is
/// written (module doc of [`crate::study::provenance`]):
///
/// - `fresh`, or no lines: a new meta;
/// - a meta of this plan: every line is verified ([`JobFields::verify`]:
///   one whole record, its seal intact, of this plan, its parameters
///   hashing to its id, the first of its job); the others are moved aside
///   to `<out>.rejected` and their jobs rerun;
/// - a meta of another plan over any line: refused ([`StudyError::PlanChanged`]);
/// - no meta: adopted when every record in it is a job of this plan (lines
///   that are no record are moved aside), refused otherwise
///   ([`StudyError::ForeignRecords`]); its lines are read unsealed only
///   when none carries a seal (an older version wrote the output).
///
/// An edited or corrupt meta is refused by [`read_meta`].
fn settle_existing(
    plan: &Plan,
    out: &Path,
    run: RunInfo,
    fresh: bool,
) -> Result<(Existing, Meta, MetaAction), StudyError> {
    let new = Meta::new(plan.study(), run.clone());
    if fresh {
        write_meta(out, &new)?;
        return Ok((Existing::default(), new, MetaAction::New));
    }
    let short = new.plan.clone();
    let (existing, meta, action) = match read_meta(out)? {
        MetaFile::Found(old) if old.plan_hash != new.plan_hash => {
            if has_text(out)? {
                return Err(StudyError::PlanChanged {
                    out: out.to_path_buf(),
                    meta: meta_path(out),
                    old: old.plan.clone(),
                    new: new.plan.clone(),
                    changes: plan_changes(&old.study, &new.study),
                });
            }
            (Existing::default(), new, MetaAction::New)
        }
        MetaFile::Found(mut old) => {
            // A meta without a check of its own (older versions) cannot
            // vouch that the lines are unsealed: a file written sealed is
            // read as sealed.
            let sealed = old.sealed_lines || (old.check.is_none() && any_sealed_line(out)?);
            let existing = scan_existing(out, |body| {
                JobFields::parse(body, sealed)?.verify(plan, &short)
            })?;
            // The unsealed lines were moved aside: every line on file is sealed.
            old.sealed_lines = sealed;
            old.runs.push(run);
            // The labels follow the latest run's study: units named (or
            // changed) in a study keep its plan, and its tables say them.
            if let Some(doc) = old.study.as_object_mut() {
                match new.study.get("units") {
                    Some(u) => {
                        doc.insert("units".to_string(), u.clone());
                    }
                    None => {
                        doc.remove("units");
                    }
                }
            }
            (existing, *old, MetaAction::Resumed)
        }
        MetaFile::Missing => {
            // Only a file of a version before the seal is read without one.
            let sealed = any_sealed_line(out)?;
            let existing = scan_existing(out, |body| {
                JobFields::parse(body, sealed)?.verify(plan, &short)
            })?;
            let foreign = existing
                .rejected
                .iter()
                .filter(|r| {
                    matches!(
                        r.fault,
                        LineFault::OtherPlan(_)
                            | LineFault::IdMismatch { .. }
                            | LineFault::OtherAnalysis { .. }
                            | LineFault::NotInPlan(_)
                    )
                })
                .count() as u64;
            if foreign > 0 {
                return Err(StudyError::ForeignRecords {
                    out: out.to_path_buf(),
                    meta: meta_path(out),
                    records: existing.ids.len() as u64 + foreign,
                    foreign,
                });
            }
            if existing.ids.is_empty() {
                (existing, new, MetaAction::New)
            } else if sealed {
                (existing, new, MetaAction::Rebuilt)
            } else {
                // Its lines carry no seal: the meta must not ask for one.
                let adopted = Meta {
                    sealed_lines: false,
                    ..new
                };
                (existing, adopted, MetaAction::Adopted)
            }
        }
    };
    move_aside(out, &existing.rejected)?;
    write_meta(out, &meta)?;
    Ok((existing, meta, action))
}

/// Whether a file holds anything but white space (a missing file does not).
fn has_text(out: &Path) -> Result<bool, StudyError> {
    use std::io::Read;
    let mut file = match std::fs::File::open(out) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(false),
        Err(e) => return Err(StudyError::io(format!("opening {}", out.display()), e)),
    };
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let k = file
            .read(&mut buf)
            .map_err(|e| StudyError::io(format!("reading {}", out.display()), e))?;
        if k == 0 {
            return Ok(false);
        }
        if !buf[..k].trim_ascii().is_empty() {
            return Ok(true);
        }
    }
}

/// What the worker thread owns.
struct Work {
    study: Study,
    file: String,
    shard: Shard,
    ids: HashSet<JobId>,
    job_delay: Option<Duration>,
    hold_after: Option<u64>,
    interrupt: Option<Arc<Interrupt>>,
}

/// Runs (or resumes) a study into `opts.out`.
pub fn run(study: &Study, file: &str, opts: &RunOptions) -> Result<RunSummary, StudyError> {
    let start = Instant::now();
    super::allocator::keep_freed_memory();
    let plan = Plan::new(study, file)?;
    if plan.total() > MAX_JOBS_WITHOUT_FORCE && !opts.force {
        return Err(StudyError::TooManyJobs {
            file: file.to_string(),
            jobs: plan.total() as u128,
            cap: MAX_JOBS_WITHOUT_FORCE,
        });
    }
    if let Some(t) = opts.threads
        && !(1..=MAX_THREADS).contains(&t)
    {
        return Err(StudyError::Invalid {
            file: file.to_string(),
            key: "threads".to_string(),
            value: t.to_string(),
            reason: format!("expected a whole number of worker threads in 1..={MAX_THREADS}"),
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

    check_regular(&opts.out)?;
    if let Some(dir) = opts.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| StudyError::io(format!("creating {}", dir.display()), e))?;
    }
    check_ours(&opts.out)?;
    let lock = OutputLock::acquire(&opts.out)?;
    let (existing, meta, meta_action) = settle_existing(
        &plan,
        &opts.out,
        provenance::this_run(file, opts.shard),
        opts.fresh,
    )?;
    let rejected = existing.rejected.clone();

    let planned = plan.shard_len(opts.shard);
    // The records on file that are jobs of this shard, from their plan
    // indices: nothing of the plan is enumerated before the first job.
    let skipped = existing
        .indices
        .iter()
        .filter(|&&i| i % opts.shard.n == opts.shard.k - 1)
        .count() as u64;
    let bar = progress_bar(opts.progress);
    bar.set_length(planned.saturating_sub(skipped));
    let bar_in_collector = bar.clone();
    let lines_on_file = existing.lines - existing.rejected.len() as u64;
    let collector = Collector::start(
        &opts.out,
        opts.fresh,
        lines_on_file,
        Some(meta.plan.clone()),
        move |_| bar_in_collector.inc(1),
    )?;
    let existing_records = existing.ids.len() as u64;
    let work = Arc::new(Work {
        study: study.clone(),
        file: file.to_string(),
        shard: opts.shard,
        ids: existing.ids,
        job_delay: opts.job_delay,
        hold_after: opts.hold_after,
        interrupt: opts.interrupt.clone(),
    });
    // The jobs run on a thread of their own, so that a second signal can
    // stop waiting for the ones in flight: that thread is then left to
    // end with the process.
    let (done_tx, done_rx) = std::sync::mpsc::channel::<()>();
    let sender = collector.sender();
    let in_worker = work.clone();
    let worker = std::thread::Builder::new()
        .name("shellflutter-run".into())
        .spawn(move || {
            run_jobs(&in_worker, &pool, sender);
            let _ = done_tx.send(());
        })
        .map_err(|e| StudyError::io("starting the run thread", e))?;
    let mut dropped_in_flight = false;
    let mut announced = false;
    loop {
        match done_rx.recv_timeout(Duration::from_millis(20)) {
            Ok(()) | Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                let Some(i) = opts.interrupt.as_ref() else {
                    continue;
                };
                if i.drop_in_flight() {
                    dropped_in_flight = true;
                    break;
                }
                if i.requested() && !announced {
                    announced = true;
                    if opts.progress {
                        // Jobs can take minutes: say at once that the signal was heard.
                        let name = match i.signal() {
                            Some(2) => "SIGINT",
                            Some(15) => "SIGTERM",
                            _ => "a signal",
                        };
                        // A closed stderr (EPIPE) must not stop the run.
                        bar.suspend(|| {
                            use std::io::Write;
                            let _ = writeln!(
                                std::io::stderr(),
                                "{name}: taking no more jobs, finishing those in flight \
                                 (signal again to drop them)"
                            );
                        });
                    }
                    i.acknowledge();
                }
            }
        }
    }
    if dropped_in_flight {
        collector.stop();
    } else if worker.join().is_err() {
        return Err(StudyError::io(
            "running the jobs",
            std::io::Error::other("the run thread panicked"),
        ));
    }
    let written = collector.finish()?;
    bar.finish_and_clear();
    if !lock.holds(&opts.out) {
        return Err(StudyError::OutputReplaced {
            out: opts.out.clone(),
            lines: written.ok + written.errors,
        });
    }
    drop(lock);
    let foreign = existing_records.saturating_sub(skipped);
    let interrupted = opts.interrupt.as_ref().and_then(|i| {
        Some(Interrupted {
            signal: i.signal()?,
            exit_code: i.exit_code()?,
            dropped_in_flight,
        })
    });
    Ok(RunSummary {
        out: opts.out.clone(),
        planned,
        ok: written.ok,
        errors: written.errors,
        skipped,
        foreign,
        truncated_bytes: existing.truncated_bytes,
        rejected,
        threads,
        wall: start.elapsed(),
        plan: meta.plan,
        meta: meta_action,
        interrupted,
    })
}

/// Evaluates the pending jobs of a shard on the pool and sends their
/// records; stops taking jobs when the collector stops or a signal comes.
fn run_jobs(work: &Work, pool: &rayon::ThreadPool, sender: SyncSender<Record>) {
    let study = &work.study;
    let plan = match Plan::new(study, &work.file) {
        Ok(p) => p,
        Err(_) => return, // planned once already by the caller
    };
    let shard = work.shard;
    let mut ctx = JobContext::new(study, work.job_delay);
    ctx.hold_after = work.hold_after;
    ctx.release = work.interrupt.clone();
    let abort = AtomicBool::new(false);
    let stop =
        || abort.load(Ordering::Relaxed) || work.interrupt.as_ref().is_some_and(|i| i.requested());
    let groups = plan.n_groups();
    let no_records = work.ids.is_empty();
    // Lazy: no job is decoded before it is taken, none counted up front,
    // and a stop (a signal, the writer's failure) ends the walk over the
    // positions, however many are left (try_for_each stops at the first
    // Err).
    pool.install(|| {
        // Outer parallelism over n, inner over the jobs of one n: many n
        // spread over the threads, a single n with many jobs too, and each
        // structural system is built once, by the first job of its n that
        // runs (a finished n, on resume, costs no assembly).
        let _ = (0..groups)
            .into_par_iter()
            .try_for_each_with(sender, |tx, group| {
                if stop() {
                    return Err(());
                }
                let positions = plan.group_positions(group, shard);
                if positions.is_empty() {
                    return Ok(());
                }
                let n = plan.job(plan.shard_index(shard, positions.start)).n;
                let group_ctx = OnceLock::new();
                positions
                    .into_par_iter()
                    .try_for_each_with(tx.clone(), |tx, p| {
                        if stop() {
                            return Err(());
                        }
                        let job = plan.job(plan.shard_index(shard, p));
                        if !no_records && work.ids.contains(&job.id) {
                            return Ok(());
                        }
                        let g = group_ctx.get_or_init(|| ctx.group(n));
                        let record = evaluate_guarded(g, &job);
                        if tx.send(record).is_err() {
                            // The writer stopped (disk full, …): finish() reports why.
                            abort.store(true, Ordering::Relaxed);
                            return Err(());
                        }
                        Ok(())
                    })
            });
    });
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
                let per_sec = state.per_sec();
                let _ = if per_sec > 0.0 && per_sec < 1.0 {
                    write!(w, "{:.1} s/job", 1.0 / per_sec)
                } else {
                    write!(w, "{per_sec:.1} jobs/s")
                };
            },
        ),
    );
    bar
}

/// What every job of a study shares.
pub struct JobContext<'a> {
    pub study: &'a Study,
    model: ShellModel,
    job_delay: Option<Duration>,
    /// [`RunOptions::hold_after`], the jobs started so far, and the
    /// signals that release the held ones.
    hold_after: Option<u64>,
    started: AtomicU64,
    release: Option<Arc<Interrupt>>,
}

impl<'a> JobContext<'a> {
    pub fn new(study: &'a Study, job_delay: Option<Duration>) -> Self {
        Self {
            study,
            model: ShellModel::of(study),
            job_delay,
            hold_after: None,
            started: AtomicU64::new(0),
            release: None,
        }
    }

    /// What the jobs of wave number n share: the structural system of each
    /// mesh they use (the study's fixed mesh, built here, or those that
    /// `elements = "auto"` refines through, built on first use).
    pub fn group(&self, n: usize) -> GroupContext<'_> {
        GroupContext {
            ctx: self,
            wave: WaveContext::new(&self.model, n),
            nonlinear: Mutex::new(HashMap::new()),
        }
    }
}

type SharedNonlinear = analysis::Result<Arc<PreparedNonlinear>>;

/// The shared work of the jobs of one n.
pub struct GroupContext<'a> {
    pub ctx: &'a JobContext<'a>,
    pub wave: WaveContext<'a>,
    /// Nonlinear modal systems (modes, tensors, onset) per (pm, px, mach), built
    /// by the first job that needs one and reused by every amplitude and p∞.
    nonlinear: Mutex<HashMap<[u64; 3], Arc<OnceLock<SharedNonlinear>>>>,
}

impl GroupContext<'_> {
    pub fn study(&self) -> &Study {
        self.ctx.study
    }

    /// The nonlinear modal system of the job's (pm, px, mach), built once.
    fn nonlinear(
        &self,
        flow: &Flow,
        c: &Conditions,
        settings: &NonlinearSettings,
    ) -> SharedNonlinear {
        let key = [
            c.pm.to_bits(),
            c.px.to_bits(),
            c.mach.unwrap_or(0.0).to_bits(),
        ];
        let cell = {
            let mut map = self.nonlinear.lock().unwrap_or_else(|e| e.into_inner());
            map.entry(key).or_default().clone()
        };
        cell.get_or_init(|| {
            analysis::nonlinear::prepare(&self.wave, flow, c, settings).map(Arc::new)
        })
        .clone()
    }
}

/// [`evaluate`], with a panic turned into an error record: one bad job
/// never stops the study.
pub fn evaluate_guarded(g: &GroupContext, job: &Job) -> Record {
    if let Some(held) = g.ctx.hold_after
        && g.ctx.started.fetch_add(1, Ordering::Relaxed) >= held
    {
        // A closed stderr (EPIPE) must not stop the run.
        let _ = std::io::Write::write_all(&mut std::io::stderr(), b"test hook: a job held\n");
        while !g.ctx.release.as_ref().is_some_and(|i| i.acknowledged()) {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    if let Some(d) = g.ctx.job_delay {
        std::thread::sleep(d);
    }
    catch_unwind(AssertUnwindSafe(|| evaluate(g, job))).unwrap_or_else(|payload| {
        let e = AnalysisError::from_panic(payload.as_ref());
        record(g, job, Outcome::Error(e.to_string()))
    })
}

/// Evaluates one job: the study's analysis at the job's conditions.
pub fn evaluate(g: &GroupContext, job: &Job) -> Record {
    match outcome(g, job) {
        Ok((outcome, mesh)) => Record {
            mesh: Some(mesh),
            ..record(g, job, outcome)
        },
        Err(e) => record(g, job, Outcome::Error(e.to_string())),
    }
}

/// The job mapped to its analysis' entry point.
fn outcome(g: &GroupContext, job: &Job) -> analysis::Result<(Outcome, MeshUsed)> {
    fn done<T>(r: OnMesh<T>, wrap: impl FnOnce(T) -> Outcome) -> (Outcome, MeshUsed) {
        (wrap(r.result), r.mesh)
    }
    let study = g.study();
    let c = Conditions::from(job);
    let flow = || study.flow.ok_or(AnalysisError::NoFlow);
    Ok(match study.analysis {
        Analysis::Modes => done(analysis::modes::modes(&g.wave, &c)?, Outcome::Modes),
        Analysis::Flutter => done(
            analysis::flutter::flutter(&g.wave, &flow()?, &c, &study.flutter)?,
            Outcome::Flutter,
        ),
        Analysis::Nonlinear => {
            let settings = NonlinearSettings {
                nonlinear: study.nonlinear,
                flutter: study.flutter,
            };
            let prepared = g.nonlinear(&flow()?, &c, &settings)?;
            match settings.kind() {
                NonlinearKind::Branch => {
                    let opts = BranchOptions::of(&settings).expect("a branch has a continuation");
                    let branch = analysis::branch::branch(&prepared, &opts)?;
                    let branch =
                        analysis::basis_check::checked(branch, &prepared, &opts, &settings, |s| {
                            analysis::nonlinear::prepare(&g.wave, &flow()?, &c, s)
                        });
                    done(branch, Outcome::Branch)
                }
                NonlinearKind::Hopf => {
                    let imperfect = match &study.imperfection {
                        None => None,
                        Some(imp) => {
                            let system = g.wave.system_at(prepared.mesh.elements)?;
                            let structure = settings
                                .kernel_options(g.wave.model.damping_ratio(0))
                                .structure;
                            Some((
                                system,
                                structure,
                                imp.scaled(job.imperfection.unwrap_or(1.0)),
                            ))
                        }
                    };
                    let input = imperfect.as_ref().map(|(system, structure, imperfection)| {
                        analysis::hopf::ImperfectionInput {
                            system,
                            prestress: c.prestress(),
                            structure: *structure,
                            imperfection: imperfection.clone(),
                        }
                    });
                    done(
                        analysis::hopf::hopf(&prepared, study.flutter.p_inf_max, input)?,
                        Outcome::Hopf,
                    )
                }
                NonlinearKind::LimitCycle => done(
                    analysis::lco::limit_cycle(&prepared, &c)?,
                    Outcome::LimitCycle,
                ),
                NonlinearKind::FrequencyPoint => done(
                    analysis::frequency::frequency_point(&prepared, &c)?,
                    Outcome::Nonlinear,
                ),
            }
        }
    })
}

fn record(g: &GroupContext, job: &Job, outcome: Outcome) -> Record {
    Record::of(g.study(), job, outcome)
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
    // Measured on one core of this kind of machine (Olson & Fung's shell,
    // banded Lanczos): a modes job (ten frequencies) ~3 ms at 644 DOF (160
    // elements), about linear in the dofs; building one structural system
    // ~0.2 ms plus ~5 µs per element. Flutter: the basis plus ~40 eigen
    // solves of the 2m state matrix, twice with the basis check (~25 ms at
    // 20 modes). Nonlinear: a basis, its tensors and the RK4 integration.
    // "auto" tries about three meshes per job.
    let d = dof as f64 / 644.0;
    let solve = 3e-3 * d;
    let meshes = if study.elements.fixed().is_some() {
        1.0
    } else {
        3.0
    };
    let per_job = meshes
        * match study.analysis {
            Analysis::Modes => solve,
            Analysis::Flutter => solve + 2.5e-2 * flutter_basis_cost(&study.flutter),
            Analysis::Nonlinear => match study.nonlinear.continuation {
                // A branch, per orbit (shooting with the variational equations,
                // seed shell, pm = 0.5, 100 RK4 steps per shortest period):
                // 0.17 s with 7 modes, 0.85 s with 12, ~5 s with 17, 14.9 s
                // with 24, about m^3.5, and linear in the step count. Unpressurised
                // shells cost 3-4x more (lower flutter frequency, more steps
                // per period of the orbit); the estimate does not know that.
                // Harmonic balance: ~4H + 1 force and Jacobian evaluations per
                // Newton iteration, no time steps: 0.2 s of CPU an orbit on
                // average over the shipped continuation basis' branches (34
                // modes; H grows from 7 at the Hopf point to 15 at A/h ~ 2;
                // 6 Gauss points an element, `AxialRule::points_for`), plus
                // about twenty orbits' worth for the fold's refinement and
                // halved steps; the modal tensors of such a basis, ~4 s at 34
                // modes, 160 elements and in-plane degree 32, about m^4 and
                // linear in the elements. The shipped study: 12 s of CPU a
                // job, measured (25 s with the 16 Gauss points and degree 16
                // of earlier versions).
                Some(c) => {
                    let nl = &study.nonlinear;
                    let modes = nl.axial_modes
                        + nl.double_modes.unwrap_or(nl.axial_modes)
                        + nl.axisymmetric_modes.unwrap_or(nl.axial_modes);
                    let m = modes as f64 / 7.0;
                    let shooting_orbit = 0.17 * m.powf(3.5) * (nl.steps_per_period as f64 / 100.0);
                    let tensors = 4.0
                        * (modes as f64 / 34.0).powi(4)
                        * (study.elements.typical() as f64 / 160.0);
                    if c.shooting {
                        3.0 * solve + c.orbits as f64 * shooting_orbit
                    } else if c.companions && c.waves.standing {
                        // With companions the standing wave's orbits take
                        // their multipliers in the whole basis (the sin
                        // families' block), and the travelling wave its own
                        // branch. Measured on the boundary study's basis
                        // (12 + 12, 2 + 2, 20 condensed: 28 dynamic
                        // coordinates d; 26 orbits of each wave, the
                        // bisections and the fold), one thread at load
                        // 11-14: 33-43 s of CPU for n = 24, pm = 0 and 47 s
                        // a job over n = 20, 30 x pm = 0, 0.5, of which the
                        // modal tensors ~5 s (twice those of the subspace's
                        // modes); ~1 s for each orbit of the standing wave
                        // and its share of the rest. One orbit with its
                        // whole-basis stability grows as d^2.5 (`cargo bench
                        // --bench nonlinear -- boundary_orbit`: 67, 254, 649,
                        // 2217 ms at d = 14, 28, 38, 56; ~d^3 above 28).
                        // The basis check (on by default) recomputes a
                        // stretch of the standing wave in a larger basis,
                        // about half a job more (n = 24, pm = 0: 114 s of
                        // CPU with it, 65-80 s without, load 10-12).
                        // A branch ends at its stop rules (past its stable
                        // stretch, an amplitude cap, a failed corrector)
                        // long before the default budget of 200 orbits: 41 a
                        // wave on average over the shipped boundary (standing
                        // 31, travelling 52; 2638 s of CPU for its 22 jobs
                        // with the check, 2 threads, with the 16 Gauss
                        // points and in-plane degree 16 of earlier versions;
                        // 1245-1442 s with those sized to the basis, 6 points and
                        // degree 32, the check's 46).
                        let orbits = (c.orbits as f64).min(45.0);
                        let d = 2 * (nl.axial_modes + nl.double_modes.unwrap_or(nl.axial_modes));
                        let check = if c.basis_check.is_some() { 1.5 } else { 1.0 };
                        3.0 * solve
                            + check
                                * (2.0 * tensors
                                    + (orbits + 10.0)
                                        * (d as f64 / 28.0).powf(2.5)
                                        * (nl.steps_per_period as f64 / 100.0))
                    } else {
                        let orbit = 0.2 * (modes as f64 / 34.0).powf(3.5);
                        3.0 * solve + tensors + (c.orbits as f64 + 20.0) * orbit
                    }
                }
                // Limit-cycle runs (`lco = true`) integrate until the envelope
                // settles or diverges, hundreds of periods: 1.2-1.5 s a job
                // on one core (seed shell, 12 modes, linear structure, 100
                // steps per shortest period), linear in the step count.
                // Hopf jobs: the modal tensors, then ~250 eigen solves of the
                // 2m state matrix for the perfect point (200 samples and the
                // bisection) and as many per imperfect point, each after the
                // static equilibrium's Newton: 0.7 s of CPU a job measured at
                // 11 modes and 40 elements (load 8), the solves about m^3.
                None if study.nonlinear.hopf => {
                    let modes = nonlinear_basis_size(&study.nonlinear)
                        + study
                            .nonlinear
                            .double_modes
                            .unwrap_or(study.nonlinear.axial_modes);
                    let imperfect = if study.imperfection.is_some() {
                        3.0
                    } else {
                        1.0
                    };
                    3.0 * solve + 0.25 * imperfect * (modes as f64 / 11.0).powi(3)
                }
                None if study.nonlinear.lco => {
                    3.0 * solve + 1.3 * (study.nonlinear.steps_per_period as f64 / 100.0)
                }
                // A frequency-amplitude point: two RK4 runs of a few lead
                // periods (the forces by quadrature or dense blocks). With the
                // linear structure 50-80 ms a job on one core (seed Fig. 3 and
                // 4, 24 modes). With a geometrically nonlinear structure the
                // stiffening shortens the step and the quartic potential grows
                // as m^4: 0.72-1.07 s a job at 14 modes under flow (the
                // geometric Fig. 3 and 4), 68 ms at 8 modes (the backbone),
                // about m^4.5.
                None => {
                    let nl = &study.nonlinear;
                    3.0 * solve
                        + if nl.structure == crate::nonlinear::StructureModel::Linear {
                            5e-2
                        } else {
                            let modes = nonlinear_basis_size(nl);
                            0.85 * (modes as f64 / 14.0).powf(4.5)
                        }
                }
            },
        };
    let assembly = meshes * (2e-4 + 5e-6 * study.elements.typical() as f64);
    WorkEstimate {
        systems,
        solves: jobs,
        dof,
        cpu_seconds: jobs as f64 * per_job + systems as f64 * assembly,
    }
}

/// Modes of a frequency-amplitude point's basis: cos nθ and its companion
/// sin nθ, cos 2nθ and the axisymmetric family, each family's own count.
fn nonlinear_basis_size(nl: &crate::study::spec::NonlinearOptions) -> usize {
    2 * nl.axial_modes
        + nl.double_modes.unwrap_or(nl.axial_modes)
        + nl.axisymmetric_modes.unwrap_or(nl.axial_modes)
}

/// The eigen solves of a flutter job relative to those of the 20-mode
/// search and 30-mode check bases the estimate was measured with: each
/// solve of a 2m state matrix costs ~m³ (the full FE system counts as the
/// 160-element mesh's 640 DOFs).
fn flutter_basis_cost(f: &crate::study::spec::FlutterOptions) -> f64 {
    let m = if f.flutter_modes == 0 {
        640
    } else {
        f.flutter_modes
    } as f64;
    let c = f.check_modes as f64;
    (m.powi(3) + c.powi(3)) / (20f64.powi(3) + 30f64.powi(3))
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
        let message = |caught: Box<dyn std::any::Any + Send>| {
            AnalysisError::from_panic(caught.as_ref()).to_string()
        };
        let caught = catch_unwind(|| panic!("index {} out of range", 7)).unwrap_err();
        assert_eq!(
            message(caught),
            "internal error (panic): index 7 out of range"
        );
        let caught = catch_unwind(|| std::panic::panic_any(42u8)).unwrap_err();
        assert!(message(caught).contains("unknown panic payload"));
    }

    /// The estimates of the shipped nonlinear studies against their CPU
    /// time measured on one core of this kind of machine (`/usr/bin/time`
    /// on `shellflutter run`, whole process, 2 threads at load 2-5, the
    /// regeneration of results/reference with the in-plane degree and the
    /// axial quadrature sized to the basis): within the factor 2 that `plan`
    /// promises.
    #[test]
    fn nonlinear_estimates_are_within_twice_the_measured_time() {
        let measured = [
            ("olson-fung-nonlinear-fig3", 5.34),
            ("olson-fung-nonlinear-fig4", 3.19),
            ("olson-fung-nonlinear-lco", 8.22),
            ("olson-fung-donnell-backbone", 1.93),
            ("olson-fung-fig3-geometric", 66.8),
            ("olson-fung-fig4-geometric", 48.0),
            ("olson-fung-lco-continuation", 48.8),
            // The whole study with its stop rules and basis check, 2
            // threads at load ~2 (docs/nonlinear-waves.md).
            ("olson-fung-flutter-boundary", 1245.0),
        ];
        for (name, cpu) in measured {
            let path = format!("{}/studies/{name}.toml", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(&path).unwrap();
            let s = Study::from_toml(&text, name).unwrap();
            let plan = Plan::new(&s, name).unwrap();
            let e = estimate(&plan, Shard::ALL).cpu_seconds;
            assert!(
                e > cpu / 2.0 && e < cpu * 2.0,
                "{name}: estimate {e:.1} s, measured {cpu} s"
            );
        }
    }

    #[test]
    fn the_pace_of_slow_jobs_is_seconds_per_job() {
        assert_eq!(pace(52, 5.6), "9.3 jobs/s");
        assert_eq!(pace(4, 198.8), "49.7 s/job");
        assert_eq!(pace(0, 0.3), "no jobs run");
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
        // "auto": a typical 160 elements, 4 dofs on each of 161 nodal circles.
        assert_eq!((e.systems, e.solves, e.dof), (40, 80, 644));
        assert!(e.cpu_seconds > 0.01 && e.cpu_seconds < 10.0, "{e:?}");
    }
}
