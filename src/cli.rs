//! The command line (SPEC §3). Arguments and the study file become typed
//! options here, before any job runs.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};

use shellflutter::study::interrupt::{Interrupt, catch_file_size_signal};
use shellflutter::study::line::LineFault;
use shellflutter::study::plan::{Plan, Shard};
use shellflutter::study::runner::{self, MetaAction, RunOptions, RunSummary};
use shellflutter::study::spec::{MeshChoice, Study, as_written};
use shellflutter::study::{MAX_JOBS_WITHOUT_FORCE, counted, plot, results, table, template};

/// `eprintln!` that never panics: a closed stderr (`run … 2>&1 | true`)
/// drops the message, and the exit code stays the work's.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// `print!` of a command's output: a reader that left (EPIPE: `table … |
/// head`) ends the command quietly with success; another failure is an
/// error.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let mut o = std::io::stdout().lock();
        if let Err(e) = write!(o, $($t)*).and_then(|()| o.flush()) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                return Ok(ExitCode::SUCCESS);
            }
            return Err(anyhow::Error::new(e).context("writing to stdout"));
        }
    }};
}

/// Vibration and supersonic flutter of thin cylindrical shells: parametric
/// studies that run in parallel, resume after interruption, and turn into
/// tables and plots.
///
/// A study is a TOML file (`shellflutter new flutter` writes one to start
/// from; every key: docs/study-file.md). `run` writes one JSON line per job to
/// results/NAME.jsonl; `table` and `plot` read those files: flutter
/// boundaries and stability maps, frequencies, frequency-amplitude curves,
/// and for continued limit cycles the bifurcation table and diagram (orbits,
/// their stability, folds).
#[derive(Debug, Parser)]
#[command(
    name = "shellflutter",
    version,
    about,
    long_about,
    max_term_width = 100
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write a commented template study of the seed shell: every key of the
    /// analysis with its default and meaning.
    New {
        /// The kind of study: modes, flutter, nonlinear (frequency-amplitude
        /// points), lco (limit cycles by time simulation), continuation
        /// (branches of limit cycles) or hopf (the Hopf points of the basis,
        /// of a perfect or an imperfect shell).
        #[arg(value_enum)]
        analysis: NewKind,
        /// The file to write [default: ANALYSIS.toml]; `-` prints it. An
        /// existing file is never overwritten.
        file: Option<PathBuf>,
    },
    /// Run a study (resuming what an earlier run of the same output wrote).
    Run {
        /// The study file (TOML): what to compute, on which shell, over which
        /// grid (docs/study-file.md).
        study: PathBuf,
        /// Output, one JSON line per job [default: results/NAME.jsonl, or
        /// results/NAME.shard-K-of-N.jsonl with --shard].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads [default: all cores].
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
        threads: Option<u32>,
        /// Run only the jobs whose plan index i has i % N == K - 1 (1 <= K <= N).
        #[arg(long, value_name = "K/N")]
        shard: Option<Shard>,
        /// Start over: empty the output instead of resuming.
        #[arg(long)]
        fresh: bool,
        /// Run a plan larger than the cap of 1e6 jobs.
        #[arg(long)]
        force: bool,
    },
    /// Check a study and show its settings, grid, job count and an estimate of
    /// the work (runs nothing).
    Plan {
        /// The study file (TOML).
        study: PathBuf,
        /// Count the jobs of one shard.
        #[arg(long, value_name = "K/N")]
        shard: Option<Shard>,
    },
    /// Tables from result files: flutter boundary, frequencies per n,
    /// frequency-amplitude, or the bifurcation table of continued limit
    /// cycles (orbits, stability, folds). Several files (shards) are merged.
    Table {
        /// Result files written by `run` (JSON lines, e.g.
        /// results/NAME.jsonl, or all the shard files of a study).
        #[arg(required = true)]
        results: Vec<PathBuf>,
        /// `md`: Markdown tables, numbers rounded for reading; `csv`: the
        /// same tables with every digit.
        #[arg(long, value_enum, default_value_t = TableFormat::Md)]
        format: TableFormat,
        /// Fail (exit 1) when a plan's records do not cover all its jobs.
        #[arg(long)]
        require_complete: bool,
    },
    /// An SVG figure from result files: stability map (flutter),
    /// frequency-amplitude curves (nonlinear), bifurcation diagram (continued
    /// limit cycles: A/h against p_inf, stable orbits solid, folds marked) or
    /// lowest frequency (modes).
    Plot {
        /// Result files written by `run` (JSON lines; shards are merged).
        #[arg(required = true)]
        results: Vec<PathBuf>,
        /// The SVG file to write.
        #[arg(long)]
        out: PathBuf,
        /// Fail (exit 1) when a plan's records do not cover all its jobs.
        #[arg(long)]
        require_complete: bool,
        /// `seed`: frequency-amplitude records in the axes of seed Fig. 3-4
        /// (omega_NL/omega across, A/h up) instead of omega_NL/omega - 1 against A/h.
        /// `branches`: the bifurcation diagram of continued branches (records
        /// with companions draw the nonlinear flutter boundary against n by default).
        #[arg(long, value_enum, default_value_t = PlotAxes::Default)]
        axes: PlotAxes,
        /// Draw only the records of these circumferential wave numbers
        /// (e.g. `--n 24,25`): a readable bifurcation diagram of a study with
        /// many curves.
        #[arg(long, value_delimiter = ',', value_name = "N")]
        n: Vec<usize>,
        /// Draw only the records of these internal pressures (e.g. `--pm 0.5`).
        #[arg(
            long,
            value_delimiter = ',',
            value_name = "PM",
            allow_negative_numbers = true
        )]
        pm: Vec<f64>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum NewKind {
    Modes,
    Flutter,
    #[value(alias = "frequency-amplitude")]
    Nonlinear,
    Lco,
    Continuation,
    Hopf,
}

impl NewKind {
    fn kind(self) -> template::Kind {
        match self {
            NewKind::Modes => template::Kind::Modes,
            NewKind::Flutter => template::Kind::Flutter,
            NewKind::Nonlinear => template::Kind::Nonlinear,
            NewKind::Lco => template::Kind::Lco,
            NewKind::Continuation => template::Kind::Continuation,
            NewKind::Hopf => template::Kind::Hopf,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlotAxes {
    Default,
    Seed,
    Branches,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum TableFormat {
    Md,
    Csv,
}

/// Test hook (not a user option): milliseconds every job sleeps, so that
/// the crash-and-resume tests can kill a run part-way through.
const JOB_DELAY_ENV: &str = "SHELLFLUTTER_TEST_JOB_DELAY_MS";

/// Test hook (not a user option): the jobs a run starts after this many
/// wait until it is killed or signalled (`RunOptions::hold_after`), so that
/// a kill or a signal lands at a known line count.
const HOLD_AFTER_ENV: &str = "SHELLFLUTTER_TEST_HOLD_AFTER_JOBS";

pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::New { analysis, file } => write_template(analysis.kind(), file),
        Command::Run {
            study,
            out,
            threads,
            shard,
            fresh,
            force,
        } => run_study(&study, out, threads, shard, fresh, force),
        Command::Plan { study, shard } => show_plan(&study, shard),
        Command::Table {
            results,
            format,
            require_complete,
        } => print_table(&results, format, require_complete),
        Command::Plot {
            results,
            out,
            require_complete,
            axes,
            n,
            pm,
        } => write_plot(
            &results,
            &out,
            require_complete,
            axes,
            &plot::Selection { n, pm },
        ),
    }
}

/// `new`: the template of `kind`, printed (`-`) or written to a new file.
fn write_template(kind: template::Kind, file: Option<PathBuf>) -> Result<ExitCode> {
    let file = file.unwrap_or_else(|| PathBuf::from(format!("{}.toml", kind.name())));
    if file.as_os_str() == "-" {
        out!("{}", template::template(kind, kind.name()));
        return Ok(ExitCode::SUCCESS);
    }
    let text = template::template(kind, template_name(&file, kind));
    let written = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&file)
        .and_then(|mut f| std::io::Write::write_all(&mut f, text.as_bytes()));
    match written {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            return Err(shellflutter::study::StudyError::Exists { path: file }.into());
        }
        Err(e) => {
            return Err(anyhow::Error::new(e).context(format!("writing {}", file.display())));
        }
    }
    say!(
        "wrote {f} ({} study of the seed shell): edit it, then `shellflutter plan {f}` and `shellflutter run {f}`",
        kind.name(),
        f = file.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The study's name is the file's (results/NAME.jsonl), when it is one;
/// else the kind's.
fn template_name(file: &Path, kind: template::Kind) -> &str {
    let stem = file.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    let is_name = !stem.is_empty()
        && !stem.starts_with('.')
        && stem
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
    if is_name { stem } else { kind.name() }
}

/// `run`: the study validated, its jobs run (resuming), what was repaired
/// and what was done reported.
fn run_study(
    path: &Path,
    out: Option<PathBuf>,
    threads: Option<u32>,
    shard: Option<Shard>,
    fresh: bool,
    force: bool,
) -> Result<ExitCode> {
    let file = path.display().to_string();
    let study = Study::from_path(path)?;
    let shard = shard.unwrap_or(Shard::ALL);
    let out = out.unwrap_or_else(|| runner::default_out(&study, shard));
    let job_delay = std::env::var(JOB_DELAY_ENV)
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .map(Duration::from_millis);
    let hold_after = std::env::var(HOLD_AFTER_ENV)
        .ok()
        .and_then(|v| v.parse::<u64>().ok());
    // Ctrl-C and Slurm's SIGTERM stop the run cleanly (study::interrupt);
    // a write past `ulimit -f` fails with EFBIG instead of killing it.
    let interrupt = Interrupt::on_signals().context("installing signal handlers")?;
    catch_file_size_signal().context("installing signal handlers")?;
    let opts = RunOptions {
        out,
        threads: threads.map(|t| t as usize),
        shard,
        fresh,
        force,
        progress: true,
        job_delay,
        hold_after,
        interrupt: Some(interrupt),
    };
    let summary = runner::run(&study, &file, &opts)?;
    report_repairs(&summary);
    say!("{}: {}", study.name, summary.one_line());
    Ok(report_interruption(&summary))
}

/// What a resumed run found in its output and set right: a truncated last
/// line, lines of another plan set aside, a meta written for an older file,
/// records of other shards.
fn report_repairs(summary: &RunSummary) {
    if summary.truncated_bytes > 0 {
        say!(
            "note: cut a truncated last line ({} bytes) from {} before resuming",
            summary.truncated_bytes,
            summary.out.display()
        );
    }
    if !summary.rejected.is_empty() {
        let aside = shellflutter::study::collector::rejected_path(&summary.out);
        let second = summary
            .rejected
            .iter()
            .filter(|r| matches!(r.fault, LineFault::Duplicate(_)))
            .count();
        say!(
            "warning: {} lines of {} are not records of this plan: moved to {} (nothing deleted); {}",
            summary.rejected.len(),
            summary.out.display(),
            aside.display(),
            if second == summary.rejected.len() {
                "each is a second record of a job on file, so no job runs again"
            } else {
                "the jobs of this plan without a record on file run (again)"
            }
        );
        const NAMED: usize = 5;
        for r in summary.rejected.iter().take(NAMED) {
            say!("  line {}: {}", r.line, r.fault);
        }
        if summary.rejected.len() > NAMED {
            say!("  ... and {} more", summary.rejected.len() - NAMED);
        }
    }
    if summary.meta == MetaAction::Rebuilt {
        say!(
            "note: {} had no meta beside it, though its lines are sealed (a version that writes metas wrote them: was the meta deleted, or the file copied without it?); every record was verified as a job of this plan, and its lines stay sealed: wrote {}",
            summary.out.display(),
            shellflutter::study::provenance::meta_path(&summary.out).display()
        );
    }
    if summary.meta == MetaAction::Adopted {
        say!(
            "note: {} had no meta (an older shellflutter wrote it); its records are all jobs of this plan: wrote {}",
            summary.out.display(),
            shellflutter::study::provenance::meta_path(&summary.out).display()
        );
    }
    if summary.foreign > 0 {
        say!(
            "note: {} records in {} are jobs of other shards of this plan",
            summary.foreign,
            summary.out.display()
        );
    }
}

/// The exit code of a run: success, or the signal's code with how to resume.
fn report_interruption(summary: &RunSummary) -> ExitCode {
    let Some(i) = summary.interrupted else {
        return ExitCode::SUCCESS;
    };
    if i.dropped_in_flight {
        say!("interrupted again: the jobs in flight were dropped (they rerun on resume)");
    }
    say!(
        "interrupted: {} done, {} left; rerun the same command to resume",
        summary.done(),
        summary.left()
    );
    ExitCode::from(i.exit_code)
}

/// `plan`: the study validated and described, nothing run.
fn show_plan(path: &Path, shard: Option<Shard>) -> Result<ExitCode> {
    let file = path.display().to_string();
    let study = Study::from_path(path)?;
    out!(
        "{}",
        describe_plan(&study, &file, shard.unwrap_or(Shard::ALL))?
    );
    Ok(ExitCode::SUCCESS)
}

/// `table`: the result files merged and rendered on stdout.
fn print_table(paths: &[PathBuf], format: TableFormat, require_complete: bool) -> Result<ExitCode> {
    let res = results::read_results(paths)?;
    if res.lines.is_empty() {
        anyhow::bail!("no records in {}", list(paths));
    }
    warn_unreadable(&res);
    check_complete(&res, require_complete)?;
    let format = match format {
        TableFormat::Md => table::Format::Markdown,
        TableFormat::Csv => table::Format::Csv,
    };
    out!("{}", table::render(&res, format));
    Ok(ExitCode::SUCCESS)
}

/// `plot`: the result files merged into one SVG figure.
fn write_plot(
    paths: &[PathBuf],
    out: &Path,
    require_complete: bool,
    axes: PlotAxes,
    selection: &plot::Selection,
) -> Result<ExitCode> {
    // The refusals of `run --out`, and never over an input.
    plot::check_figure_out(out, paths)?;
    let res = results::read_results(paths)?;
    warn_unreadable(&res);
    check_complete(&res, require_complete)?;
    let fig = match axes {
        PlotAxes::Default => plot::figure_of_selection(&res, selection),
        PlotAxes::Seed => plot::seed_axes(&res, selection),
        PlotAxes::Branches => plot::branch_diagram(&res, selection),
    }
    .with_context(|| list(paths))?;
    plot::write_svg(&fig, out)?;
    say!(
        "wrote {} ({}: {})",
        out.display(),
        counted(fig.curves.len() as u64, "curve", "curves"),
        fig.title
    );
    Ok(ExitCode::SUCCESS)
}

fn list(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

fn warn_unreadable(res: &results::Results) {
    let plans = res.plans();
    if plans.len() > 1 {
        say!(
            "note: records of {} plans in these files, shown apart (never merged):",
            plans.len()
        );
        for p in &plans {
            say!("  {}", res.describe_plan(p));
        }
    }
    if !res.faults.is_empty() {
        say!(
            "warning: skipped {} lines that are not records (`run` on the same output moves them aside and reruns their jobs):",
            res.faults.len()
        );
        const NAMED: usize = 5;
        for (file, line, fault) in res.faults.iter().take(NAMED) {
            say!("  {} line {line}: {fault}", file.display());
        }
        if res.faults.len() > NAMED {
            say!("  ... and {} more", res.faults.len() - NAMED);
        }
    }
    if res.duplicates > 0 {
        say!(
            "note: {} duplicate records of a job of the same plan ignored (first kept)",
            res.duplicates
        );
    }
}

/// Says which plans are incomplete; with `require`, that is an error.
fn check_complete(res: &results::Results, require: bool) -> Result<()> {
    let incomplete = res.incomplete_plans();
    if incomplete.is_empty() {
        return Ok(());
    }
    if require {
        return Err(shellflutter::study::StudyError::Incomplete(format!(
            "--require-complete: {}",
            incomplete.join("; ")
        ))
        .into());
    }
    for c in &incomplete {
        // Only flutter tables name a critical n.
        if res.has(shellflutter::study::spec::Analysis::Flutter) {
            say!("warning: {c}: its critical n is the least over the jobs present");
        } else {
            say!("warning: {c}");
        }
    }
    Ok(())
}

fn describe_plan(study: &Study, file: &str, shard: Shard) -> Result<String> {
    use std::fmt::Write;
    let plan = Plan::new(study, file)?;
    let s = &study.shell;
    let mut o = String::new();
    writeln!(
        o,
        "study: {} ({}), from {}",
        study.name, study.analysis, file
    )?;
    if let Some(u) = study.units {
        writeln!(
            o,
            "units: {} (E and pressures in {}, lengths in {}, px in {}, rho in {}, a_inf in {}; frequencies in Hz)",
            u.name(),
            u.pressure(),
            u.length(),
            u.force(),
            u.density(),
            u.speed()
        )?;
    }
    writeln!(
        o,
        "shell: E = {}, nu = {}, h = {}, L = {}, R = {}, rho = {}; ends {} / {}; {}",
        as_written(s.e),
        as_written(s.nu),
        as_written(s.h),
        as_written(s.length),
        as_written(s.radius),
        as_written(s.rho),
        study.end_names[0],
        study.end_names[1],
        match study.elements {
            MeshChoice::Elements(e) => format!("{e} elements ({} DOF)", study.dof()),
            MeshChoice::Auto { tolerance } => format!(
                "elements = auto: doubled from 20 per job until converged to {tolerance:e} (costed at 160 elements, {} DOF)",
                study.dof()
            ),
        }
    )?;
    if let Some(f) = study.flow {
        writeln!(
            o,
            "flow: a_inf = {}, gamma = {}, piston theory order {} ({})",
            as_written(f.a_inf),
            as_written(f.gamma),
            f.piston_order,
            f.piston_model.as_str()
        )?;
    }
    for line in settings(study) {
        writeln!(o, "{line}")?;
    }
    writeln!(o, "grid (plan order, n outermost):")?;
    for (key, axis) in plan.axes() {
        writeln!(o, "  {:<10} {}", key.name(), axis.describe())?;
    }
    writeln!(
        o,
        "plan: {} (the records' `plan`; shards of this study share it)",
        shellflutter::study::provenance::plan_hash(study).short()
    )?;
    let jobs = plan.shard_len(shard);
    if shard == Shard::ALL {
        writeln!(o, "jobs: {}", plan.total())?;
    } else {
        writeln!(
            o,
            "jobs: {} (shard {shard} of {} in all)",
            jobs,
            plan.total()
        )?;
    }
    if plan.total() > MAX_JOBS_WITHOUT_FORCE {
        writeln!(
            o,
            "note: more than {MAX_JOBS_WITHOUT_FORCE} jobs: `run` needs --force"
        )?;
    }
    let est = runner::estimate(&plan, shard);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    // A job runs on one core: fewer jobs than cores leave cores idle.
    let busy = cores.min(est.solves.max(1) as usize);
    writeln!(
        o,
        "work: {} (one per n), {} on {} DOF; roughly {} CPU, {} on {}",
        counted(
            est.systems as u64,
            "structural system",
            "structural systems"
        ),
        counted(est.solves as u64, "job", "jobs"),
        est.dof,
        human_seconds(est.cpu_seconds),
        human_seconds(est.cpu_seconds / busy as f64),
        counted(cores as u64, "core", "cores")
    )?;
    Ok(o)
}

/// The `[flutter]` and `[nonlinear]` settings a study's jobs use, after
/// defaults, and its damping: what `plan` shows besides the shell and flow.
fn settings(study: &Study) -> Vec<String> {
    use shellflutter::study::spec::Analysis;
    let mut lines = Vec::new();
    if !study.damping.is_empty() && study.analysis != Analysis::Modes {
        let z: Vec<String> = study.damping.iter().map(|z| as_written(*z)).collect();
        lines.push(format!("damping: damping_ratio = [{}]", z.join(", ")));
    }
    let f = &study.flutter;
    let nl = &study.nonlinear;
    let limit_cycles = nl.lco || nl.continuation.is_some() || nl.hopf;
    match study.analysis {
        Analysis::Modes => {}
        Analysis::Flutter => lines.push(format!(
            "flutter: flutter_modes = {}, check_modes = {}, basis_tolerance = {}, p_inf_max = {}",
            f.flutter_modes,
            f.check_modes,
            as_written(f.basis_tolerance),
            as_written(f.p_inf_max)
        )),
        Analysis::Nonlinear if study.grid.p_inf.is_none() && !limit_cycles => lines.push(format!(
            "flutter: each job at its linear onset, searched with flutter_modes = {} up to p_inf_max = {}",
            f.flutter_modes,
            as_written(f.p_inf_max)
        )),
        Analysis::Nonlinear => lines.push(format!(
            "flutter: onsets searched up to p_inf_max = {}",
            as_written(f.p_inf_max)
        )),
    }
    if study.analysis == Analysis::Nonlinear {
        let what = match (&nl.continuation, nl.lco) {
            (Some(_), _) => "lco = \"continuation\" (branches of limit cycles)",
            (None, true) => "lco = true (limit cycles by time simulation)",
            (None, false) if nl.hopf => "lco = \"hopf\" (the Hopf points of the basis)",
            (None, false) => "lco = false (frequency-amplitude points)",
        };
        let start = match nl.start {
            shellflutter::nonlinear::Start::LeadOnly => "lead-only",
            shellflutter::nonlinear::Start::QuasiStatic => "quasi-static",
        };
        let mut line = format!(
            "nonlinear: {what}; model = {}, structure = {}, axial_modes = {}, axisymmetric_modes = {}, double_modes = {}, steps_per_period = {}",
            nl.model.as_str(),
            nl.structure.as_str(),
            nl.axial_modes,
            nl.axisymmetric_modes.unwrap_or(nl.axial_modes),
            nl.double_modes.unwrap_or(nl.axial_modes),
            nl.steps_per_period,
        );
        if !limit_cycles {
            line.push_str(&format!(", start = {start}"));
        }
        if let Some(c) = &nl.continuation {
            line.push_str(&format!(
                ", continuation_orbits = {}, continuation_step = {}, continuation_axisymmetric = {}, periodic_solver = {}",
                c.orbits,
                as_written(c.step),
                if c.quasi_static_axisymmetric { "quasi-static" } else { "dynamic" },
                if c.shooting { "shooting" } else { "harmonic-balance" }
            ));
        }
        lines.push(line);
    }
    if let Some(imp) = &study.imperfection {
        let shapes: Vec<String> = imp
            .shapes
            .iter()
            .map(|s| {
                format!(
                    "k = {}, {}, m = {}, amplitude = {}",
                    s.n,
                    match s.trig {
                        shellflutter::nonlinear::Trig::Cos => "cos",
                        shellflutter::nonlinear::Trig::Sin => "sin",
                    },
                    s.axial + 1,
                    as_written(s.amplitude)
                )
            })
            .collect();
        lines.push(format!(
            "imperfection: {} (A/h, times grid.imperfection)",
            shapes.join("; ")
        ));
    }
    lines
}

fn human_seconds(s: f64) -> String {
    if s < 1.0 {
        "< 1 s".to_string()
    } else if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} days", s / 86_400.0)
    }
}
