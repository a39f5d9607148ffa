//! `railimpact slurm`: a study as a Slurm job array plus a dependent consolidation job.
//!
//! ```text
//! array job  (--array=<shards>, one task per shard):
//!     <binary> run STUDY --out OUT --cache CACHE --shard $SLURM_ARRAY_TASK_ID/N
//!                  --threads $SLURM_CPUS_PER_TASK --no-plots
//! consolidation job (--dependency=afterany:<array id>: after every task, failed or not):
//!     <binary> consolidate OUT --cache CACHE      (the parts of every task, figures)
//!     <binary> status OUT --shards N --cache CACHE (what failed or is pending; its exit code)
//! ```
//!
//! - Every path is absolute: the binary is this one ([`std::env::current_exe`]), and the
//!   study, results folder and cache are the shared paths given, so the jobs run the same
//!   from any node and any working folder. Logs go to `OUT/slurm/`.
//! - Shards are `run --shard I/N`'s (job index ≡ I − 1 mod N). When the results folder
//!   already holds jobs, only the shards with a job not done (pending or failed) are in the
//!   array, so resubmitting after a dead task reruns just that shard; with every job done
//!   only the consolidation job is submitted.
//! - The consolidation job runs whatever happened to the tasks (`afterany`): a task killed
//!   before its own consolidation leaves its finished jobs in `parts/`, and this job merges
//!   them, so the tables hold every finished job. Its log ends with `status`, and it exits
//!   1 when the study is incomplete, so `sacct` shows the sweep as failed.
//! - Printed (not submitted), the result is a bash script that submits both jobs with
//!   `sbatch --parsable`, passing the array's id to the dependency (`… | bash`).

use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::study::Job;
use crate::{Error, Result};

/// What to submit.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    /// The study file (absolute).
    pub study: PathBuf,
    /// Shards, one array task each (`--tasks`).
    pub tasks: usize,
    pub partition: Option<String>,
    /// Time limit in a Slurm format (`HH:MM:SS`, `D-HH:MM:SS`, minutes, …).
    pub time: Option<String>,
    pub cpus_per_task: usize,
    /// Results folder and cache (absolute, on a file system every node sees).
    pub out_dir: PathBuf,
    pub cache: PathBuf,
    /// The `railimpact` binary the jobs run (absolute).
    pub binary: PathBuf,
    /// No figures or report in the consolidation job.
    pub no_plots: bool,
}

/// One `sbatch` call: its options and the job script it reads on stdin.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Submission {
    pub sbatch_args: Vec<String>,
    pub script: String,
}

/// The jobs of a study on Slurm (module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlurmPlan {
    /// The array job; None when every job is already done.
    pub array: Option<Submission>,
    /// The shards (1-based) in the array.
    pub shards: Vec<usize>,
    /// The consolidation job; its dependency on the array is added at submission.
    pub consolidate: Submission,
    /// Where the logs go (`OUT/slurm`).
    pub log_dir: PathBuf,
}

/// The job ids `sbatch` gave.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Submitted {
    pub array: Option<String>,
    pub consolidate: String,
}

/// `'text'` for bash (a `'` inside becomes `'\''`).
pub fn shell_quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

fn usage(option: &str, why: impl Into<String>) -> Error {
    Error::input("command line", option, why)
}

/// Checks a Slurm time limit: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M` or `D-H:M:S`, digits only.
fn check_time(text: &str) -> Result<()> {
    let (days, rest) = match text.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, text),
    };
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let fields: Vec<&str> = rest.split(':').collect();
    let ok = days.is_none_or(digits) && fields.len() <= 3 && fields.iter().all(|f| digits(f));
    if ok {
        Ok(())
    } else {
        Err(usage(
            "--time",
            format!(
                "`{text}` is not a Slurm time limit (HH:MM:SS, MM:SS, minutes, D-HH, D-HH:MM \
                 or D-HH:MM:SS)"
            ),
        ))
    }
}

/// Checks the options that go into the scripts (usage errors name the option).
fn check_options(o: &SlurmOptions) -> Result<()> {
    if o.tasks == 0 {
        return Err(usage("--tasks", "must be at least 1"));
    }
    if o.cpus_per_task == 0 {
        return Err(usage("--cpus-per-task", "must be at least 1"));
    }
    if let Some(t) = &o.time {
        check_time(t)?;
    }
    if let Some(p) = &o.partition {
        let ok = !p.is_empty()
            && p.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_.,-".contains(c));
        if !ok {
            return Err(usage(
                "--partition",
                format!("`{p}` is not a partition name (letters, digits, `_ . , -`)"),
            ));
        }
    }
    // Slurm expands `%` patterns in --output, and a newline would end the script's line.
    let out = o.out_dir.to_string_lossy();
    if out.contains(['%', '\n']) {
        return Err(usage(
            "--out",
            format!("{out}: a results folder for Slurm may not contain `%` or a newline"),
        ));
    }
    for (option, p) in [("--out", &o.out_dir), ("--cache", &o.cache)] {
        if !p.is_absolute() {
            return Err(usage(option, format!("{} is not absolute", p.display())));
        }
    }
    Ok(())
}

/// The shards (1-based, of `n`) that hold a job not done (`done`: the ids recorded ok).
pub fn shards_to_run(jobs: &[Job], n: usize, done: &BTreeSet<String>) -> Vec<usize> {
    let shards: BTreeSet<usize> = jobs
        .iter()
        .filter(|j| !done.contains(&j.id))
        .map(|j| super::shard_of(j.index, n))
        .collect();
    shards.into_iter().collect()
}

/// `1-3,5,7-8`: Slurm's `--array` list of sorted indices.
pub fn array_spec(indices: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(if j == i {
            indices[i].to_string()
        } else {
            format!("{}-{}", indices[i], indices[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

/// The array and consolidation jobs of a study whose jobs are `jobs` (study order),
/// `study_name` its name; `done`: the job ids the results folder records as ok (module
/// docs). Err: a usage error naming the bad option.
pub fn plan(
    study_name: &str,
    jobs: &[Job],
    done: &BTreeSet<String>,
    o: &SlurmOptions,
) -> Result<SlurmPlan> {
    check_options(o)?;
    let q = |p: &Path| shell_quote(&p.to_string_lossy());
    let (bin, out, cache) = (q(&o.binary), q(&o.out_dir), q(&o.cache));
    let log_dir = o.out_dir.join("slurm");
    let log = |name: &str| format!("--output={}", log_dir.join(name).display());
    let mut common = vec![format!("--cpus-per-task={}", o.cpus_per_task)];
    if let Some(p) = &o.partition {
        common.push(format!("--partition={p}"));
    }
    if let Some(t) = &o.time {
        common.push(format!("--time={t}"));
    }
    let shards = shards_to_run(jobs, o.tasks, done);
    let array = (!shards.is_empty()).then(|| {
        let mut args = vec![
            format!("--job-name=railimpact-{study_name}"),
            format!("--array={}", array_spec(&shards)),
            log(&format!("{study_name}-%A_%a.log")),
        ];
        args.extend(common.iter().cloned());
        let script = format!(
            "#!/usr/bin/env bash\n\
             # Shard $SLURM_ARRAY_TASK_ID of {n} of study `{study_name}` (railimpact slurm).\n\
             set -euo pipefail\n\
             exec {bin} run {study} --out {out} --cache {cache} \\\n    \
             --shard \"${{SLURM_ARRAY_TASK_ID}}/{n}\" --threads \"${{SLURM_CPUS_PER_TASK:-{c}}}\" \
             --no-plots\n",
            n = o.tasks,
            study = q(&o.study),
            c = o.cpus_per_task,
        );
        Submission {
            sbatch_args: args,
            script,
        }
    });
    let mut args = vec![
        format!("--job-name=railimpact-{study_name}-consolidate"),
        log(&format!("{study_name}-consolidate-%j.log")),
    ];
    args.extend(common);
    let script = format!(
        "#!/usr/bin/env bash\n\
         # Consolidates study `{study_name}` after its array job, whatever became of its tasks\n\
         # (railimpact slurm); exits 1 when the study is incomplete (status says why).\n\
         set -uo pipefail\n\
         rc=0\n\
         {bin} consolidate {out} --cache {cache}{plots} || rc=$?\n\
         {bin} status {out} --shards {n} --cache {cache} || {{ s=$?; [ \"$rc\" -ne 0 ] || rc=$s; }}\n\
         exit \"$rc\"\n",
        plots = if o.no_plots { " --no-plots" } else { "" },
        n = o.tasks,
    );
    Ok(SlurmPlan {
        array,
        shards,
        consolidate: Submission {
            sbatch_args: args,
            script,
        },
        log_dir,
    })
}

/// The bash script that submits `plan` (module docs).
pub fn submit_script(plan: &SlurmPlan, summary: &str) -> String {
    let sbatch = |args: &[String], extra: &str| {
        let args: Vec<String> = args.iter().map(|a| shell_quote(a)).collect();
        format!("sbatch --parsable{extra} {}", args.join(" "))
    };
    let mut s = String::from("#!/usr/bin/env bash\n");
    for line in summary.lines() {
        s.push_str(&format!("# {line}\n"));
    }
    s.push_str("# Submit with: railimpact slurm … | bash   (or --submit)\nset -euo pipefail\n");
    s.push_str(&format!(
        "mkdir -p {}\n",
        shell_quote(&plan.log_dir.to_string_lossy())
    ));
    let dependency = match &plan.array {
        Some(a) => {
            s.push_str(&format!(
                "array_id=$({} <<'RAILIMPACT_ARRAY'\n{}RAILIMPACT_ARRAY\n)\narray_id=\"${{array_id%%;*}}\"\n\
                 echo \"submitted array job $array_id\"\n",
                sbatch(&a.sbatch_args, ""),
                a.script
            ));
            " --dependency=afterany:\"$array_id\""
        }
        None => "",
    };
    s.push_str(&format!(
        "consolidate_id=$({} <<'RAILIMPACT_CONSOLIDATE'\n{}RAILIMPACT_CONSOLIDATE\n)\n\
         echo \"submitted consolidation job ${{consolidate_id%%;*}}\"\n",
        sbatch(&plan.consolidate.sbatch_args, dependency),
        plan.consolidate.script
    ));
    s
}

/// Runs `sbatch --parsable ARGS` with `script` on stdin; returns the job id.
fn sbatch(sbatch: &Path, args: &[String], script: &str) -> Result<String> {
    let what = || format!("{} {}", sbatch.display(), args.join(" "));
    let mut child = Command::new(sbatch)
        .arg("--parsable")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| {
            Error::io(
                sbatch,
                std::io::Error::new(
                    e.kind(),
                    format!(
                        "{e} (is this a Slurm login node? without --submit the script is printed)"
                    ),
                ),
            )
        })?;
    // An sbatch that exits without reading its script breaks the pipe: its own message
    // (below) says more than the broken pipe.
    let written = child
        .stdin
        .take()
        .map_or(Ok(()), |mut stdin| stdin.write_all(script.as_bytes()));
    let output = child.wait_with_output().map_err(|e| Error::io(sbatch, e))?;
    if let (Err(e), true) = (written, output.status.success()) {
        return Err(Error::io(sbatch, e));
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let id = stdout.trim().split(';').next().unwrap_or("").to_owned();
    if !output.status.success() || id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        return Err(Error::io(
            sbatch,
            std::io::Error::other(format!(
                "`{}` failed ({}): {}{}",
                what(),
                output.status,
                stdout.trim(),
                String::from_utf8_lossy(&output.stderr).trim()
            )),
        ));
    }
    Ok(id)
}

/// Submits `plan` with the `sbatch` at `sbatch` (module docs): the array, then the
/// consolidation job depending on it. Creates the log folder first.
pub fn submit(plan: &SlurmPlan, sbatch_bin: &Path) -> Result<Submitted> {
    std::fs::create_dir_all(&plan.log_dir).map_err(|e| Error::io(&plan.log_dir, e))?;
    let array = plan
        .array
        .as_ref()
        .map(|a| sbatch(sbatch_bin, &a.sbatch_args, &a.script))
        .transpose()?;
    let mut args = plan.consolidate.sbatch_args.clone();
    if let Some(id) = &array {
        args.insert(0, format!("--dependency=afterany:{id}"));
    }
    let consolidate = sbatch(sbatch_bin, &args, &plan.consolidate.script)?;
    Ok(Submitted { array, consolidate })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_specs_are_compact() {
        assert_eq!(array_spec(&[1, 2, 3]), "1-3");
        assert_eq!(array_spec(&[2]), "2");
        assert_eq!(array_spec(&[1, 2, 4, 6, 7, 8]), "1-2,4,6-8");
        assert_eq!(array_spec(&[]), "");
    }

    #[test]
    fn time_limits_in_slurm_formats() {
        for ok in ["30", "30:00", "01:30:00", "2-0", "2-12:00", "2-12:00:00"] {
            assert!(check_time(ok).is_ok(), "{ok}");
        }
        for bad in ["", "1h", "1:2:3:4", "-1", "1-", "a-1", "1:x", "12 :00"] {
            let e = check_time(bad).unwrap_err();
            assert!(
                e.is_input() && e.to_string().contains("--time"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn quoting_survives_quotes() {
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
    }
}
