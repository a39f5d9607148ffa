//! `railimpact slurm STUDY.toml --tasks N …`: the study as a Slurm job array and its
//! dependent consolidation job, printed as a bash script that submits both, or submitted
//! (`--submit`); `railimpact consolidate RESULTS_DIR`: the tables from whatever parts are
//! there, without running a job (the consolidation job's first step). See
//! `src/engine/slurm.rs` and `docs/cluster.md`.

use clap::Args;
use railimpact::cache::Cache;
use railimpact::engine::{self, slurm};
use railimpact::store;
use railimpact::study;
use railimpact::Error;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::{cache_root, usage, warn, CacheDir};

#[derive(Debug, Args)]
pub struct SlurmArgs {
    study: PathBuf,
    /// Array tasks: the study is split into this many shards (`run --shard I/N`).
    #[arg(long, value_name = "N")]
    tasks: usize,
    /// Slurm partition of both jobs.
    #[arg(long, value_name = "P")]
    partition: Option<String>,
    /// Time limit of each job (HH:MM:SS, D-HH:MM:SS, minutes, …).
    #[arg(long, value_name = "HH:MM:SS")]
    time: Option<String>,
    /// CPUs of each array task; the task runs with `--threads $SLURM_CPUS_PER_TASK`.
    #[arg(long, value_name = "C", default_value_t = 2)]
    cpus_per_task: usize,
    /// Results folder on a file system every node sees (default: results/<study name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Cache folder every node sees (default: $RAILIMPACT_CACHE, else ~/.cache/railimpact).
    #[arg(long)]
    cache: Option<PathBuf>,
    /// Submit with `sbatch` instead of printing the submission script.
    #[arg(long)]
    submit: bool,
    /// No figures or report.html in the consolidation job.
    #[arg(long)]
    no_plots: bool,
}

#[derive(Debug, Args)]
pub struct ConsolidateArgs {
    /// The results folder of `railimpact run` (its study.source.toml names the study).
    results_dir: PathBuf,
    /// The cache the run used (its figures read the crossings and wheel modes from it).
    #[command(flatten)]
    cache: CacheDir,
    /// Do not draw the figures and report.html.
    #[arg(long)]
    no_plots: bool,
}

/// An absolute form of `p` (symlinks resolved when it exists); `option` names it in errors.
fn absolute(p: &Path, option: &str) -> Result<PathBuf, Error> {
    if let Ok(c) = p.canonicalize() {
        return Ok(c);
    }
    std::path::absolute(p).map_err(|e| usage(option, format!("{}: {e}", p.display())))
}

pub fn slurm(a: SlurmArgs) -> anyhow::Result<i32> {
    let loaded = study::load_study(&a.study)?;
    // The whole study is checked here, on the login node, before anything is submitted.
    let plan_opts = engine::PlanOptions {
        threads: a.cpus_per_task.max(1),
        limits: engine::Limits { memory: None },
        shard: None,
        keep_jobs: true,
        listing: 0,
    };
    let plan = engine::plan_study(&loaded, &plan_opts)?;
    warn(&plan, &loaded, false)?;
    let name = loaded.file.study.name.clone();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&name));
    if out.exists() && !out.is_dir() {
        let why = format!("{} is a file, not a folder", out.display());
        return Err(usage("--out", why).into());
    }
    let cache = a.cache.clone().unwrap_or_else(Cache::default_root);
    if cache.exists() && !cache.is_dir() {
        let why = format!("{} is a file, not a folder", cache.display());
        return Err(usage("--cache", why).into());
    }
    let binary = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|e| Error::io("the railimpact binary", e))?;
    let opts = slurm::SlurmOptions {
        study: absolute(&a.study, "STUDY")?,
        tasks: a.tasks,
        partition: a.partition.clone(),
        time: a.time.clone(),
        cpus_per_task: a.cpus_per_task,
        out_dir: absolute(&out, "--out")?,
        cache: absolute(&cache, "--cache")?,
        binary,
        no_plots: a.no_plots,
    };
    let done: BTreeSet<String> = if out.is_dir() {
        store::completed_jobs(&out)?
            .into_iter()
            .filter(|(_, s)| *s == store::JobStatus::Ok)
            .map(|(id, _)| id)
            .collect()
    } else {
        BTreeSet::new()
    };
    let jobs = &plan.jobs;
    let sl = slurm::plan(&name, jobs, &done, &opts)?;
    if a.tasks > jobs.len() {
        eprintln!(
            "note: --tasks {} for {} jobs: {} tasks have no job",
            a.tasks,
            jobs.len(),
            a.tasks - jobs.len()
        );
    }
    let left = jobs.iter().filter(|j| !done.contains(&j.id)).count();
    let summary = format!(
        "study `{name}`: {} jobs ({left} not done) in {} shards; {}\nresults {}\ncache {}\nlogs {}",
        jobs.len(),
        a.tasks,
        if sl.shards.is_empty() {
            "every job is done: only the consolidation job".to_owned()
        } else {
            format!("array tasks {}", slurm::array_spec(&sl.shards))
        },
        opts.out_dir.display(),
        opts.cache.display(),
        sl.log_dir.display()
    );
    if !a.submit {
        print!("{}", slurm::submit_script(&sl, &summary));
        return Ok(0);
    }
    eprintln!("{summary}");
    let ids = slurm::submit(&sl, Path::new("sbatch"))?;
    match &ids.array {
        Some(id) => println!(
            "submitted array job {id} (tasks {}) and consolidation job {} (afterany:{id})",
            slurm::array_spec(&sl.shards),
            ids.consolidate
        ),
        None => println!("submitted consolidation job {}", ids.consolidate),
    }
    println!(
        "follow it with: {} status {} --shards {}",
        opts.binary.display(),
        opts.out_dir.display(),
        a.tasks
    );
    Ok(0)
}

pub fn consolidate(a: ConsolidateArgs) -> anyhow::Result<i32> {
    match engine::consolidate_results(&a.results_dir)? {
        Some(r) => println!(
            "{}: {} jobs ({} ok, {} failed), {} from parts, {} from the tables{}",
            a.results_dir.display(),
            r.jobs,
            r.ok,
            r.failed,
            r.from_parts,
            r.from_existing,
            if r.incomplete_parts.is_empty() {
                String::new()
            } else {
                format!("; incomplete parts kept: {}", r.incomplete_parts.join(", "))
            }
        ),
        None => println!(
            "{}: tables already hold every part",
            a.results_dir.display()
        ),
    }
    if !a.no_plots {
        let opts = railimpact::plot::PlotOptions {
            cache_root: Some(cache_root(&a.cache)),
        };
        // The tables are complete: figures that cannot be drawn are a warning.
        match railimpact::plot::plot_results_with(&a.results_dir, &opts) {
            Ok(p) => eprintln!("{}", p.summary()),
            Err(e) => eprintln!("warning: plots not drawn: {e}"),
        }
    }
    Ok(0)
}
