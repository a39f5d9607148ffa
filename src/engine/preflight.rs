//! Before any work: every job expanded and validated, every input file it reads read and
//! checked once, the fields no job's models read listed, the resources estimated and held
//! to the limits. `railimpact check` prints the outcome; `run` refuses (exit 2, nothing
//! written) what fails here.
//!
//! ```text
//! plan_study(loaded, options)
//!   study::for_each_job ─► each job (validated):
//!     shard filter ─► Estimate::add (estimate.rs) ─► IgnoredFields::observe ─► check_inputs
//!   ─► warnings (ignored fields), the estimate, bounds (steps, degrees of freedom, FFT)
//! ```
//!
//! **Input files.** Each file a job's models read is opened with the reader the job itself
//! would use — the 1-D crossing table (`Crossing1d::from_csv`), the measured crossing's
//! slices (`MeasuredCrossing::new`, which also places them), the wheel and rail profiles
//! (`profile_by_name_or_file`), the flexible wheel's outline (`wheel::section_from_study`),
//! the FE track's section table (`SectionShape::from_config`), the roughness table
//! (`NoiseConfig::roughness_spectrum`) — and each distinct file (with the parameters that
//! change its reading) only once, so that a missing column, a NaN, unsorted x, a single
//! row or binary content is reported with file, line and column before the first job, not
//! by every job. A file that no job reads (a field the models ignore) is not opened: it
//! gets a warning instead ([`crate::study::IgnoredFields`]).

use std::collections::{HashMap, HashSet};

use super::estimate::{Estimate, Limits};
use crate::geometry::crossing::Crossing1d;
use crate::geometry::crossing::MeasuredCrossing;
use crate::pipeline::crossing;
use crate::study::{self, resolve_path, CrossingKind, Job, LoadedStudy, StudyFile, TrackKind};
use crate::study::{ContactModel, WheelModel};
use crate::track::SectionShape;
use crate::{Error, Result};

/// How to plan.
#[derive(Debug, Clone)]
pub struct PlanOptions {
    /// Worker threads of the run (for the memory estimate).
    pub threads: usize,
    pub limits: Limits,
    /// `Some((i, n))`: only shard i of n is run (and estimated).
    pub shard: Option<(usize, usize)>,
    /// Keep the jobs ([`Plan::jobs`]; a run needs them, `check` keeps only a listing).
    pub keep_jobs: bool,
    /// Keep at most this many jobs for a listing when not keeping them all.
    pub listing: usize,
}

/// A study checked and sized, ready to run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Every job of the study, in study order (all of them when `keep_jobs`, else the
    /// first `listing`).
    pub jobs: Vec<Job>,
    /// Number of jobs in the study.
    pub total: usize,
    /// The jobs of the shard (all without one), estimated.
    pub estimate: Estimate,
    /// One `(field, reason)` per field that no job's models read.
    pub warnings: Vec<(String, String)>,
}

impl Plan {
    /// The warnings as lines: `warning: <study file>: <field>: <reason>`.
    pub fn warning_lines(&self, origin: &str) -> Vec<String> {
        self.warnings
            .iter()
            .map(|(f, r)| format!("warning: {origin}: {f}: {r}"))
            .collect()
    }

    /// The first warning as an input error (`--deny-warnings`).
    pub fn deny_warnings(&self, origin: &str) -> Result<()> {
        match self.warnings.first() {
            None => Ok(()),
            Some((field, reason)) => Err(Error::input(
                origin,
                field,
                format!(
                    "{reason} (--deny-warnings: {} warning{} in all)",
                    self.warnings.len(),
                    if self.warnings.len() == 1 { "" } else { "s" }
                ),
            )),
        }
    }
}

/// Expands, validates, reads the inputs of and estimates `loaded` (module docs). Err: bad
/// input, or a job above the bounds on steps, degrees of freedom or FFT length. The
/// memory limit is not applied here (`check` may run on another machine than `run`): see
/// [`Limits::refuse_memory`].
pub fn plan_study(loaded: &LoadedStudy, opts: &PlanOptions) -> Result<Plan> {
    let origin = loaded.origin();
    let mut estimate = Estimate::new(opts.threads);
    let mut ignored = study::IgnoredFields::new(loaded);
    let mut read = Seen::default();
    let mut jobs = Vec::new();
    if let Some((i, n)) = opts.shard {
        if n == 0 || i == 0 || i > n {
            return Err(Error::input(
                "command line",
                "--shard",
                format!("{i}/{n}: expected I/N with 1 ≤ I ≤ N"),
            ));
        }
    }
    let total = study::for_each_job(loaded, |job| {
        ignored.observe(&job.file);
        check_inputs(&job.file, loaded, &mut read)?;
        let in_shard = opts.shard.is_none_or(|(i, n)| job.index % n == i - 1);
        if in_shard {
            estimate.add(job.index, &job.file, &job.swept);
        }
        if opts.keep_jobs || jobs.len() < opts.listing {
            jobs.push(job);
        }
        Ok(())
    })?;
    if let Some(why) = opts.limits.refuse_bounds(&estimate) {
        return Err(Error::input(origin, "", why));
    }
    Ok(Plan {
        jobs,
        total,
        estimate,
        warnings: ignored.warnings(),
    })
}

/// The input files read so far: per reader, the keys (file and the parameters that change
/// its reading) it was given. Looked up without allocating, since every job asks.
#[derive(Debug, Default)]
struct Seen(HashMap<&'static str, HashSet<String>>);

impl Seen {
    /// True the first time `reader` is given `key`.
    fn first(&mut self, reader: &'static str, key: &str) -> bool {
        let keys = self.0.entry(reader).or_default();
        !keys.contains(key) && keys.insert(key.to_owned())
    }
}

/// Reads every input file `f`'s models read that `read` has not seen (module docs).
fn check_inputs(f: &StudyFile, loaded: &LoadedStudy, read: &mut Seen) -> Result<()> {
    let (dir, origin) = (&loaded.dir, loaded.origin());
    let origin = origin.as_str();
    let c = &f.crossing;
    if f.track.kind == TrackKind::Fe {
        if let Some(p) = &f.track.section_table {
            if read.first("section_table", p) {
                SectionShape::from_config(&f.track, dir, origin)?;
            }
        }
    }
    match c.kind {
        CrossingKind::Profile1d => {
            if let Some(t) = &c.table {
                if read.first("crossing.table", t) {
                    Crossing1d::from_csv(&resolve_path(dir, t), origin)?;
                }
            }
        }
        CrossingKind::Measured => {
            let key = format!(
                "{:?}\n{}\n{}\n{}\n{}",
                c.file, c.tcp_position_m, c.mirror_y, c.y_offset_mm, c.z_offset_mm
            );
            if read.first("crossing.file", &key) {
                let params = crossing::measured_params(f, dir, origin)?;
                MeasuredCrossing::new(params).map_err(|e| named(e, origin, "crossing.file"))?;
            }
        }
        CrossingKind::Generic => {
            if read.first("crossing.rail_profile", &c.rail_profile) {
                crossing::generic_params(f, dir, origin)?;
            }
        }
    }
    if (c.kind.is_3d() || f.contact.model == ContactModel::Norm)
        && read.first("vehicle.wheel_profile", &f.vehicle.wheel_profile)
    {
        crossing::wheel_profile(f, dir, origin)?;
    }
    if f.vehicle.wheel == WheelModel::Flexible {
        if let Some(o) = &f.vehicle.wheel_outline {
            if read.first("vehicle.wheel_outline", o) {
                crate::wheel::section_from_study(&f.vehicle, dir, origin)?;
            }
        }
    }
    if read.first("noise.roughness", &f.noise.roughness) {
        f.noise
            .roughness_spectrum(dir, origin)
            .map_err(|e| named(e, origin, "noise.roughness"))?;
    }
    f.noise.setup(origin)?;
    Ok(())
}

/// An input error from a file's reader, with the study field that names the file when the
/// reader gave none.
fn named(e: Error, origin: &str, field: &str) -> Error {
    match e {
        Error::Input {
            file,
            field: f,
            reason,
        } if f.is_empty() => Error::Input {
            file: if file.is_empty() {
                origin.to_owned()
            } else {
                file
            },
            field: field.to_owned(),
            reason,
        },
        e => e,
    }
}
