//! `railimpact check`: a readable listing of a study's jobs.
//!
//! ```text
//! study `paper` (studies/paper.toml): 4 jobs
//! swept: speed_kmh (2) × move (2)
//!     #  job id            speed_kmh  move
//!     0  1f0c…             80.0       facing
//! ```

use super::axes::grid_axes;
use super::grid::{swept_column_name, Job};
use super::parse::LoadedStudy;

/// The study's name, its number of jobs and one line per job: index, id, swept values.
pub fn check_report(loaded: &LoadedStudy, jobs: &[Job]) -> String {
    check_report_of(loaded, jobs, jobs.len())
}

/// [`check_report`] for a study of `total` jobs of which `jobs` are the first: the listing
/// ends with a line saying how many were left out.
pub fn check_report_of(loaded: &LoadedStudy, jobs: &[Job], total: usize) -> String {
    let mut out = format!(
        "study `{}` ({}): {} job{}\n",
        loaded.file.study.name,
        loaded.path.display(),
        total,
        if total == 1 { "" } else { "s" }
    );
    let axes = grid_axes(&loaded.raw, &loaded.origin(), &loaded.dir).unwrap_or_default();
    let columns: Vec<String> = axes.iter().map(|a| swept_column_name(&a.path)).collect();
    if !columns.is_empty() {
        let sizes: Vec<String> = axes
            .iter()
            .zip(&columns)
            .map(|(a, name)| match a.sampled {
                true => format!("{name} ({} draws)", a.values.len()),
                false => format!("{name} ({})", a.values.len()),
            })
            .collect();
        out.push_str(&format!("swept: {}\n", sizes.join(" × ")));
    }
    let cells: Vec<Vec<String>> = jobs
        .iter()
        .map(|j| {
            let mut row = vec![j.index.to_string(), j.id.clone()];
            row.extend(j.swept.iter().map(|(_, v)| show(v)));
            row
        })
        .collect();
    let mut header = vec!["#".to_owned(), "job id".to_owned()];
    header.extend(columns);
    let widths: Vec<usize> = (0..header.len())
        .map(|c| {
            cells
                .iter()
                .map(|r| r[c].len())
                .chain([header[c].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    for row in std::iter::once(&header).chain(&cells) {
        let line: Vec<String> = row
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(c, (cell, w))| {
                if c == 0 {
                    format!("{cell:>w$}")
                } else {
                    format!("{cell:<w$}")
                }
            })
            .collect();
        out.push_str(&format!("  {}\n", line.join("  ").trim_end()));
    }
    if total > jobs.len() {
        out.push_str(&format!(
            "  … {} more jobs (`railimpact check --all` lists every job)\n",
            total - jobs.len()
        ));
    }
    out
}

/// A swept value for the listing: strings without quotes.
fn show(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}
