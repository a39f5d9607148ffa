//! `railimpact consolidate RESULTS_DIR`: merges whatever parts a results folder holds into
//! its tables without running any job — the dependent job of a Slurm array
//! (`slurm.rs`), which runs after every array task, including one that died before its
//! own consolidation, so the tables hold every finished job.
//!
//! The study is the folder's own (`study.source.toml`, as for `status`), so the job order
//! and extra columns are the run's; the consolidation is [`crate::store::consolidate`]
//! under the folder's lock (which writes `summary.parquet` too), skipped when nothing would
//! change.

use std::path::Path;

use crate::store::{self, ConsolidateReport};
use crate::Result;

/// Consolidates the results folder `dir` (module docs). None when the tables were already
/// complete (nothing written).
pub fn consolidate_results(dir: &Path) -> Result<Option<ConsolidateReport>> {
    let loaded = super::status::results_study(dir)?;
    let jobs = crate::study::expand(&loaded)?;
    let order: Vec<String> = jobs.iter().map(|j| j.id.clone()).collect();
    // Checked without the lock first, so complete tables need no lock file (nor disk room).
    if !store::consolidation_needed(dir, &order)? {
        return Ok(None);
    }
    let _lock = store::lock_results(dir)?;
    if !store::consolidation_needed(dir, &order)? {
        return Ok(None);
    }
    store::consolidate_locked(dir, &order, &super::job::extra_declarations(&jobs)).map(Some)
}
