//! `railimpact summary RESULTS_DIR [--quantity Q] [--csv]`: the spread of a study's results
//! over its sampled axes (docs/field_spread.md, "Percentile summary"), computed from
//! `runs.parquet` as `summary.parquet` is ([`railimpact::store::summary`]), printed as an
//! aligned table (or CSV): one line per group of the non-sampled parameters and quantity,
//! with count, mean, p5, p50, p95, max and the share of runs with loss of contact.

use clap::Args;
use railimpact::store::summary::{summarise, QUANTITIES};
use railimpact::store::{ExtraValue, RUNS_FILE};
use railimpact::Error;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct SummaryArgs {
    /// The results folder of `railimpact run`.
    results_dir: PathBuf,
    /// Only this quantity (peak_force_n, peak_force_ratio, impact_noise_dba,
    /// rolling_noise_dba, effective_dip_angle_mrad).
    #[arg(long)]
    quantity: Option<String>,
    /// Comma-separated values instead of the aligned table.
    #[arg(long)]
    csv: bool,
}

fn show(v: &Option<ExtraValue>) -> String {
    match v {
        None => String::new(),
        Some(ExtraValue::Float64(x)) => format!("{x}"),
        Some(ExtraValue::Int64(i)) => i.to_string(),
        Some(ExtraValue::Bool(b)) => b.to_string(),
        Some(ExtraValue::Utf8(s)) => s.clone(),
    }
}

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| {
        if x.abs() >= 1e4 {
            format!("{x:.0}")
        } else {
            format!("{x:.3}")
        }
    })
}

pub fn summary(a: SummaryArgs) -> anyhow::Result<i32> {
    let path = a.results_dir.join(RUNS_FILE);
    if !path.is_file() {
        return Err(Error::input(
            a.results_dir.display().to_string(),
            RUNS_FILE,
            "missing: not a results folder of `railimpact run`, or the run has not consolidated yet",
        )
        .into());
    }
    if let Some(q) = &a.quantity {
        if !QUANTITIES.iter().any(|(n, _)| n == q) {
            let names: Vec<&str> = QUANTITIES.iter().map(|(n, _)| *n).collect();
            return Err(Error::input(
                "command line",
                "--quantity",
                format!("unknown quantity `{q}`; one of {}", names.join(", ")),
            )
            .into());
        }
    }
    let rows = railimpact::store::parts::read_consolidated_runs(&a.results_dir)?;
    let (columns, groups) = summarise(&rows);
    let mut header: Vec<String> = columns.clone();
    header.extend(
        [
            "quantity",
            "count",
            "mean",
            "p5",
            "p50",
            "p95",
            "max",
            "loss_share",
        ]
        .map(String::from),
    );
    let mut table: Vec<Vec<String>> = vec![header];
    for g in &groups {
        for (q, (name, _)) in QUANTITIES.iter().enumerate() {
            if a.quantity.as_deref().is_some_and(|w| w != *name) {
                continue;
            }
            let s = &g.stats[q];
            let mut line: Vec<String> = g.key.iter().map(|(_, v)| show(v)).collect();
            line.push((*name).to_owned());
            line.push(s.count.to_string());
            line.extend([s.mean, s.p5, s.p50, s.p95, s.max].map(num));
            line.push(num(g.loss_of_contact_share));
            table.push(line);
        }
    }
    if a.csv {
        for line in &table {
            println!("{}", line.join(","));
        }
    } else {
        let widths: Vec<usize> = (0..table[0].len())
            .map(|k| {
                table
                    .iter()
                    .map(|l| l[k].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for line in &table {
            let cells: Vec<String> = line
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect();
            println!("{}", cells.join("  ").trim_end());
        }
    }
    let runs: usize = groups.iter().map(|g| g.runs).sum();
    eprintln!("{} groups of {} runs", groups.len(), runs);
    Ok(0)
}
