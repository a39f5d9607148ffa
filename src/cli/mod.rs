//! Subcommands → library calls. The command line is a contract (docs/architecture.md).

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use railimpact::cache::{self, Cache};
use railimpact::engine;
use railimpact::store::{write_csv, write_table, Column};
use railimpact::study::{self, LoadedStudy};
use railimpact::track::TrackModel;
use railimpact::Error;
use std::path::{Path, PathBuf};

mod calibrate;
mod geometry;
mod listen;
mod noise;
mod slurm;
mod summary;
mod wheel;

/// Wheel–rail impact loads and impact noise at railway crossings.
#[derive(Debug, Parser)]
#[command(name = "railimpact", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a study: every job of its grid, results as Parquet tables.
    Run(RunArgs),
    /// Parse and validate a study file, read its input files, estimate its resources and
    /// list its jobs; runs nothing.
    Check(CheckArgs),
    /// How far a run has got: jobs done, failed (with the error) and pending against the
    /// study, per shard, and the cache entries still missing; exit 0 when complete, 1
    /// otherwise.
    Status(StatusArgs),
    /// Count, mean and percentiles (p5, p50, p95, max) of peak force, noise and effective
    /// dip per combination of the non-sampled parameters of a results folder.
    Summary(summary::SummaryArgs),
    /// The study as a Slurm job array (one task per shard) and a dependent job that
    /// consolidates the tables and reports the status; printed as a submission script, or
    /// submitted with --submit.
    Slurm(slurm::SlurmArgs),
    /// Merge the parts of a results folder into its tables without running a job.
    Consolidate(slurm::ConsolidateArgs),
    /// Track model outputs.
    Track {
        #[command(subcommand)]
        what: TrackCommand,
    },
    /// Quasi-static wheel trajectory over the study's crossing and its dip angle.
    Trajectory(geometry::TrajectoryArgs),
    /// One static contact (NORM).
    Contact {
        #[command(subcommand)]
        what: ContactCommand,
    },
    /// The flexible wheel's modal model.
    Wheel {
        #[command(subcommand)]
        what: WheelCommand,
    },
    /// The noise model on its own.
    Noise {
        #[command(subcommand)]
        what: NoiseCommand,
    },
    /// The on-disk cache of Green's functions and other stage outputs.
    Cache {
        #[command(subcommand)]
        what: CacheCommand,
    },
    /// Print the JSON Schema of the study file.
    Schema,
    /// The pass-by of one job of a results folder as a WAV file (44.1 kHz, 16 bit), its
    /// calibration printed; the job is run again with the cache.
    Listen(listen::ListenArgs),
    /// Figures (PNG, SVG) and report.html of a results folder, in RESULTS_DIR/plots.
    Plot {
        results_dir: PathBuf,
        /// The cache the run used (its crossings and wheel modes are read, not rebuilt).
        #[command(flatten)]
        dir: CacheDir,
    },
}

#[derive(Debug, Args)]
struct RunArgs {
    study: PathBuf,
    /// Results folder (default: results/<study name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Cache folder (default: $RAILIMPACT_CACHE, else ~/.cache/railimpact).
    #[arg(long)]
    cache: Option<PathBuf>,
    /// Worker threads (default: the CPUs this process may use; RAYON_NUM_THREADS overrides).
    #[arg(long)]
    threads: Option<usize>,
    /// Run only shard I of N (1-based), e.g. `--shard $SLURM_ARRAY_TASK_ID/8`.
    #[arg(long)]
    shard: Option<String>,
    /// Build everything afresh and store nothing in the cache.
    #[arg(long)]
    no_cache: bool,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
    /// Do not draw the figures and report.html at the end.
    #[arg(long)]
    no_plots: bool,
    /// Refuse a run whose estimated memory exceeds this (e.g. 8G, 512M; K, M, G, T are
    /// powers of 1024). Default: MemAvailable of /proc/meminfo.
    #[arg(long, value_name = "SIZE")]
    max_memory: Option<String>,
    /// Treat warnings (fields the chosen models ignore) as errors (exit 2).
    #[arg(long)]
    deny_warnings: bool,
}

#[derive(Debug, Args)]
struct StatusArgs {
    /// The results folder of `railimpact run` (its study.resolved.toml names the study).
    results_dir: PathBuf,
    /// Also count per shard of a run split into this many (`run --shard I/N`).
    #[arg(long, value_name = "N")]
    shards: Option<usize>,
    /// List every pending job (default: the first 20).
    #[arg(long)]
    all: bool,
    #[command(flatten)]
    cache: CacheDir,
}

#[derive(Debug, Args)]
struct CheckArgs {
    study: PathBuf,
    /// Treat warnings (fields the chosen models ignore) as errors (exit 2).
    #[arg(long)]
    deny_warnings: bool,
    /// List every job (default: the first 1000).
    #[arg(long)]
    all: bool,
    /// Threads the memory estimate assumes (default: as `run`).
    #[arg(long)]
    threads: Option<usize>,
    /// Memory limit the estimate is compared with (as `run --max-memory`).
    #[arg(long, value_name = "SIZE")]
    max_memory: Option<String>,
}

/// Jobs `check` lists without `--all`.
const CHECK_LISTING: usize = 1000;

#[derive(Debug, Subcommand)]
enum TrackCommand {
    /// Point (or cross) receptance of the study's track on a frequency grid.
    Receptance(ReceptanceArgs),
    /// Fit `[track]` fields to measured point and transfer responses (least squares on the
    /// log magnitude, one-third octave weighted); standard errors, fitted table, figure.
    Calibrate(calibrate::CalibrateArgs),
}

#[derive(Debug, Args)]
struct ReceptanceArgs {
    study: PathBuf,
    /// Excitation position, metres from the TCP (the nearest rail node is used).
    #[arg(long, allow_hyphen_values = true)]
    x: f64,
    /// Response position (default: the excitation position).
    #[arg(long = "response-x", allow_hyphen_values = true)]
    response_x: Option<f64>,
    #[arg(long, default_value_t = 10.0)]
    fmin: f64,
    #[arg(long, default_value_t = 5000.0)]
    fmax: f64,
    /// Number of frequencies.
    #[arg(long, default_value_t = 400)]
    n: usize,
    /// Linearly spaced frequencies instead of log-spaced.
    #[arg(long)]
    linear: bool,
    /// `.parquet` or `.csv`; CSV on stdout without it.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum WheelCommand {
    /// Modes of the study's wheel (n, frequency, modal mass at the contact, type) and the
    /// point mobility of the rigid and the flexible wheel.
    Modes(wheel::ModesArgs),
}

#[derive(Debug, Subcommand)]
enum ContactCommand {
    /// Solve NORM for one wheel on one rail profile at a prescribed force or approach.
    Solve(geometry::SolveArgs),
}

#[derive(Debug, Subcommand)]
enum NoiseCommand {
    /// Rolling noise at 7.5 m for the study's speeds (one-third octaves and dB(A)).
    Rolling(noise::RollingArgs),
}

#[derive(Debug, Args)]
struct CacheDir {
    /// Cache folder (default: $RAILIMPACT_CACHE, else ~/.cache/railimpact).
    #[arg(long)]
    cache: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum CacheCommand {
    /// Entries and bytes per kind.
    Stats(CacheDir),
    /// Check every entry (checksums, versions, keys); exit 1 if any is corrupt.
    Verify(CacheDir),
    /// Remove entries (all, or of one kind) and stale temporary folders.
    Clear {
        #[command(flatten)]
        dir: CacheDir,
        #[arg(long)]
        kind: Option<String>,
    },
}

fn cache_root(dir: &CacheDir) -> PathBuf {
    dir.cache.clone().unwrap_or_else(Cache::default_root)
}

/// The cache folder that `cache stats|verify|clear` reads (`what`: "verify", …): a file
/// there, or a `--cache` folder that does not exist, is a usage error naming `--cache`;
/// `None` when the default cache has not been made yet (a fresh machine: nothing to
/// count, verify or clear). Nothing is created or removed.
fn existing_cache(dir: &CacheDir, what: &str) -> Result<Option<PathBuf>, Error> {
    let root = cache_root(dir);
    if root.is_dir() {
        return Ok(Some(root));
    }
    if !root.exists() && dir.cache.is_none() {
        println!("no cache yet at {}: nothing to {what}", root.display());
        return Ok(None);
    }
    let why = if root.exists() {
        format!("{} is a file, not a cache folder", root.display())
    } else {
        format!("no cache at {}: nothing to {what}", root.display())
    };
    Err(usage("--cache", why))
}

/// A usage error naming the option.
fn usage(option: &str, why: impl Into<String>) -> Error {
    Error::input("command line", option, why)
}

/// Opens the cache at `root`; a file there, or a folder that cannot be made, is a usage
/// error naming `--cache`.
fn open_cache(root: PathBuf) -> Result<Cache, Error> {
    if root.exists() && !root.is_dir() {
        return Err(usage(
            "--cache",
            format!("{} is a file, not a folder", root.display()),
        ));
    }
    use std::io::ErrorKind as K;
    Cache::open(&root).map_err(|e| match e {
        Error::Io { source, .. }
            if matches!(
                source.kind(),
                K::NotFound
                    | K::PermissionDenied
                    | K::AlreadyExists
                    | K::NotADirectory
                    | K::ReadOnlyFilesystem
            ) =>
        {
            usage(
                "--cache",
                format!(
                    "cannot create the cache folder {}: {source}",
                    root.display()
                ),
            )
        }
        e => e,
    })
}

/// The thread count of `--threads` (or the default), capped to the CPUs with a note.
fn threads_of(requested: Option<usize>) -> Result<usize, Error> {
    if requested == Some(0) {
        return Err(usage("--threads", "must be at least 1"));
    }
    let (threads, note) = engine::cap_threads(
        requested.unwrap_or_else(engine::available_threads),
        engine::cpus_available(),
    );
    if let Some(note) = note {
        eprintln!("note: --threads: {note}");
    }
    Ok(threads)
}

/// `--max-memory`, else the machine's available memory.
fn limits_of(max_memory: Option<&str>) -> Result<engine::Limits, Error> {
    Ok(match max_memory {
        Some(text) => engine::Limits {
            memory: Some(engine::MemoryLimit {
                bytes: engine::estimate::parse_memory(text)
                    .map_err(|why| usage("--max-memory", why))?,
                source: "--max-memory".into(),
            }),
        },
        None => engine::Limits::default(),
    })
}

/// Prints the plan's warnings on stderr; with `deny`, the first one is an error.
fn warn(plan: &engine::Plan, loaded: &LoadedStudy, deny: bool) -> Result<(), Error> {
    let origin = loaded.origin();
    for line in plan.warning_lines(&origin) {
        eprintln!("{line}");
    }
    if deny {
        plan.deny_warnings(&origin)?;
    }
    Ok(())
}

fn check(a: CheckArgs) -> anyhow::Result<i32> {
    let loaded = study::load_study(&a.study)?;
    let threads = threads_of(a.threads)?;
    let limits = limits_of(a.max_memory.as_deref())?;
    let opts = engine::PlanOptions {
        threads,
        limits: limits.clone(),
        shard: None,
        keep_jobs: false,
        listing: if a.all { usize::MAX } else { CHECK_LISTING },
    };
    let plan = engine::plan_study(&loaded, &opts)?;
    warn(&plan, &loaded, a.deny_warnings)?;
    print!(
        "{}",
        study::check_report_of(&loaded, &plan.jobs, plan.total)
    );
    print!("{}", plan.estimate.report(limits.memory.as_ref()));
    if let Some(why) = limits.refuse_memory(&plan.estimate) {
        eprintln!(
            "warning: {}: `run` on this machine would refuse it: {why}",
            loaded.origin()
        );
    }
    Ok(0)
}

fn load(path: &Path) -> anyhow::Result<(LoadedStudy, Vec<study::Job>)> {
    let loaded = study::load_study(path)?;
    let jobs = study::expand(&loaded)?;
    Ok((loaded, jobs))
}

/// Runs one parsed command line; returns the exit code.
pub fn dispatch(cli: Cli) -> anyhow::Result<i32> {
    match cli.command {
        Command::Run(a) => run(a),
        Command::Check(a) => check(a),
        Command::Status(a) => status(a),
        Command::Listen(a) => listen::listen(a),
        Command::Summary(a) => summary::summary(a),
        Command::Slurm(a) => slurm::slurm(a),
        Command::Consolidate(a) => slurm::consolidate(a),
        Command::Plot { results_dir, dir } => {
            let opts = railimpact::plot::PlotOptions {
                cache_root: Some(cache_root(&dir)),
            };
            let report = railimpact::plot::plot_results_with(&results_dir, &opts)?;
            println!("{}", report.summary());
            Ok(0)
        }
        Command::Schema => {
            println!("{}", study::schema::study_schema_json());
            Ok(0)
        }
        Command::Track {
            what: TrackCommand::Receptance(a),
        } => receptance(a),
        Command::Track {
            what: TrackCommand::Calibrate(a),
        } => calibrate::calibrate(a),
        Command::Wheel {
            what: WheelCommand::Modes(a),
        } => wheel::modes(a),
        Command::Trajectory(a) => geometry::trajectory(a),
        Command::Contact {
            what: ContactCommand::Solve(a),
        } => geometry::solve(a),
        Command::Noise {
            what: NoiseCommand::Rolling(a),
        } => noise::rolling(a),
        Command::Cache { what } => cache_command(what),
    }
}

fn parse_shard(s: &str) -> Result<(usize, usize), Error> {
    let bad = || {
        Error::input(
            "command line",
            "--shard",
            format!("`{s}` is not I/N with 1 ≤ I ≤ N"),
        )
    };
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

fn run(a: RunArgs) -> anyhow::Result<i32> {
    let loaded = study::load_study(&a.study)?;
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    let threads = threads_of(a.threads)?;
    let limits = limits_of(a.max_memory.as_deref())?;
    let out_dir = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&loaded.file.study.name));
    if out_dir.exists() && !out_dir.is_dir() {
        let why = format!("{} is a file, not a folder", out_dir.display());
        return Err(usage("--out", why).into());
    }
    // Everything is checked before anything is written (the cache folder included).
    let plan_opts = engine::PlanOptions {
        threads,
        limits: limits.clone(),
        shard,
        keep_jobs: true,
        listing: 0,
    };
    let plan = engine::plan_study(&loaded, &plan_opts)?;
    warn(&plan, &loaded, a.deny_warnings)?;
    if let Some(why) = limits.refuse_memory(&plan.estimate) {
        return Err(Error::input(loaded.origin(), "", why).into());
    }
    let cache = if a.no_cache {
        Cache::disabled()
    } else {
        open_cache(a.cache.clone().unwrap_or_else(Cache::default_root))?
    };
    let opts = engine::RunOptions {
        out_dir: out_dir.clone(),
        cache: std::sync::Arc::new(cache),
        threads,
        shard,
        quiet: a.quiet,
    };
    let report = engine::run_plan(&loaded, &plan.jobs, &opts)?;
    if !a.quiet {
        eprintln!(
            "{} jobs: {} ok, {} failed, {} already done; {:.1} s; cache {} hits, {} misses; results in {}",
            report.total,
            report.ok,
            report.failed,
            report.skipped,
            report.elapsed_s,
            report.cache.hits,
            report.cache.misses,
            out_dir.display()
        );
    }
    if !a.no_plots {
        // A finished run is not failed by its figures: warn and go on.
        let plot_opts = railimpact::plot::PlotOptions {
            cache_root: Some(a.cache.clone().unwrap_or_else(Cache::default_root)),
        };
        match engine::plot_after_run(&report, &out_dir, &plot_opts) {
            Ok(Some(p)) if !a.quiet => eprintln!("{}", p.summary()),
            Ok(_) => {}
            Err(e) => eprintln!("warning: plots not drawn: {e}"),
        }
    }
    Ok(if report.all_ok() { 0 } else { 1 })
}

fn receptance(a: ReceptanceArgs) -> anyhow::Result<i32> {
    let bad = |field: &str, why: &str| Error::input("command line", field, why);
    if !(a.fmin > 0.0 && a.fmax > a.fmin) {
        return Err(bad("--fmin/--fmax", "need 0 < fmin < fmax").into());
    }
    if a.n < 2 {
        return Err(bad("--n", "need at least 2 frequencies").into());
    }
    for (field, x) in [("--x", Some(a.x)), ("--response-x", a.response_x)] {
        if x.is_some_and(|x| !x.is_finite()) {
            return Err(bad(field, "must be a finite position (m from the TCP)").into());
        }
    }
    let (loaded, _) = load(&a.study)?;
    let cfg = &loaded.file.track;
    let track = TrackModel::from_config(cfg, &loaded.dir, &loaded.path.display().to_string())?;
    let xr = a.response_x.unwrap_or(a.x);
    if let TrackModel::Fe(t) = &track {
        let (lo, hi) = (t.nodes_x[1], t.nodes_x[t.nodes_x.len() - 2]);
        for (field, x) in [("--x", a.x), ("--response-x", xr)] {
            if !(lo..=hi).contains(&x) {
                return Err(bad(
                    field,
                    &format!("{x} m is outside the rail ({lo:.3} … {hi:.3} m)"),
                )
                .into());
            }
        }
        for (what, x) in [("excitation", a.x), ("response", xr)] {
            let node = t.nodes_x[t.nearest_node(x)];
            if (node - x).abs() > 1e-9 {
                eprintln!("note: {what} at the nearest rail node, x = {node:.4} m");
            }
        }
    }
    let freqs: Vec<f64> = (0..a.n)
        .map(|i| {
            let s = i as f64 / (a.n - 1) as f64;
            if a.linear {
                a.fmin + s * (a.fmax - a.fmin)
            } else {
                a.fmin * (a.fmax / a.fmin).powf(s)
            }
        })
        .collect();
    let alpha = track.receptance_sweep(&freqs, a.x, xr)?;
    let cols = [
        ("freq_hz", Column::F64(freqs)),
        (
            "re_m_per_n",
            Column::F64(alpha.iter().map(|v| v.re).collect()),
        ),
        (
            "im_m_per_n",
            Column::F64(alpha.iter().map(|v| v.im).collect()),
        ),
        (
            "magnitude_db",
            Column::F64(alpha.iter().map(|v| 20.0 * v.norm().log10()).collect()),
        ),
    ];
    match &a.out {
        Some(p) => write_table(p, &cols)?,
        None => write_csv(std::io::stdout().lock(), &cols)?,
    }
    Ok(0)
}

/// `railimpact status`: prints the report of [`engine::status`]; exit 0 when complete.
fn status(a: StatusArgs) -> anyhow::Result<i32> {
    let root = cache_root(&a.cache);
    let cache = if root.is_dir() {
        Cache::open(&root)?
    } else {
        Cache::disabled()
    };
    let r = engine::status(&a.results_dir, a.shards, &cache)?;
    let c = &r.all;
    println!(
        "study `{}`: {} jobs, {} done, {} failed, {} pending",
        r.study, c.total, c.done, c.failed, c.pending
    );
    for (i, s) in r.shards.iter().enumerate() {
        println!(
            "  shard {}/{}: {} jobs, {} done, {} failed, {} pending",
            i + 1,
            r.shards.len(),
            s.total,
            s.done,
            s.failed,
            s.pending
        );
    }
    for (id, e) in &r.failed {
        println!("failed  {id}: {e}");
    }
    let shown = if a.all {
        r.pending.len()
    } else {
        r.pending.len().min(20)
    };
    for id in &r.pending[..shown] {
        println!("pending {id}");
    }
    if shown < r.pending.len() {
        println!(
            "… {} more pending (--all lists them)",
            r.pending.len() - shown
        );
    }
    if !r.pending.is_empty() {
        if cache.root().is_none() {
            println!(
                "cache {}: not there yet; every entry will be built",
                root.display()
            );
        }
        for m in &r.missing_cache {
            println!("missing cache entry {m}");
        }
    }
    println!(
        "{}",
        if r.complete() {
            "complete"
        } else {
            "incomplete"
        }
    );
    Ok(if r.complete() { 0 } else { 1 })
}

fn cache_command(what: CacheCommand) -> anyhow::Result<i32> {
    match what {
        CacheCommand::Stats(d) => {
            let Some(root) = existing_cache(&d, "count")? else {
                return Ok(0);
            };
            let kinds = cache::summary(&root)?;
            println!("cache {}", root.display());
            let (mut n, mut b) = (0, 0);
            for k in &kinds {
                println!(
                    "  {:<10} {:>5} entries {:>10.1} MB{}",
                    k.kind,
                    k.entries,
                    k.bytes as f64 / 1e6,
                    if k.leftovers > 0 {
                        format!(
                            "  ({} leftovers, {:.1} MB)",
                            k.leftovers,
                            k.leftover_bytes as f64 / 1e6
                        )
                    } else {
                        String::new()
                    }
                );
                n += k.entries;
                b += k.bytes;
            }
            println!("  total      {n:>5} entries {:>10.1} MB", b as f64 / 1e6);
            Ok(0)
        }
        CacheCommand::Verify(d) => {
            let Some(root) = existing_cache(&d, "verify")? else {
                return Ok(0);
            };
            let reports =
                cache::verify(&root).with_context(|| format!("verifying {}", root.display()))?;
            let mut corrupt = 0;
            for r in &reports {
                match &r.status {
                    cache::VerifyStatus::Ok => println!("ok       {}/{}", r.kind, r.key),
                    cache::VerifyStatus::Corrupt(why) => {
                        corrupt += 1;
                        println!("CORRUPT  {}/{}: {why} (rebuilt on next use)", r.kind, r.key)
                    }
                    cache::VerifyStatus::Leftover(what) => {
                        println!("leftover {}: {what}", r.path.display())
                    }
                }
            }
            println!(
                "{} entries checked, {corrupt} corrupt",
                reports
                    .iter()
                    .filter(|r| !matches!(r.status, cache::VerifyStatus::Leftover(_)))
                    .count()
            );
            Ok(if corrupt > 0 { 1 } else { 0 })
        }
        CacheCommand::Clear { dir, kind } => {
            let Some(root) = existing_cache(&dir, "clear")? else {
                return Ok(0);
            };
            let r = cache::clear(&root, kind.as_deref())?;
            println!(
                "removed {} entries and {} leftovers ({:.1} MB){}",
                r.entries,
                r.leftovers,
                r.bytes as f64 / 1e6,
                if r.kept_temp > 0 {
                    format!("; kept {} recent temporary folders", r.kept_temp)
                } else {
                    String::new()
                }
            );
            Ok(0)
        }
    }
}
