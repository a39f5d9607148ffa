//! `summary.parquet`: the spread of the results over the sampled axes (docs/field_spread.md,
//! "Percentile summary").
//!
//! **Groups.** The rows of `runs.parquet` are grouped by every parameter column that is not
//! sampled: the shorthand columns (`speed_kmh`, `dip_angle_mrad`, `move`, `wheel`,
//! `contact`) and the swept extra columns, less each sampled axis (a column `<c>` with a
//! `<c>_sample` beside it) and its `_sample` column. A study without sampled axes gives
//! one group per job. Groups come in the order of their first row (study order).
//!
//! **Statistics.** Per group and quantity, over the ok runs where the quantity is not null:
//! `count`, `mean` (arithmetic, also for levels in dB(A): the mean level, not the level of
//! the mean energy), the percentiles `p5`, `p50`, `p95` and `max`. The percentile of
//! probability p of the n sorted values x₀ ≤ … ≤ x_{n−1} is linear between order
//! statistics at h = (n − 1)p,
//!
//! $$ Q(p) = x_{\lfloor h\rfloor} + (h - \lfloor h\rfloor)(x_{\lfloor h\rfloor+1} - x_{\lfloor h\rfloor}), $$
//!
//! Hyndman and Fan's definition 7 (Amer. Statistician 50, 1996), numpy's default. Each row
//! also carries the group's `runs` (jobs), `failed` and `loss_of_contact_share` (the share
//! of ok runs whose contact force was zero at some step).
//!
//! Quantities: `peak_force_n`, `peak_force_ratio`, `impact_noise_dba`, `rolling_noise_dba`,
//! `effective_dip_angle_mrad`.

use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{Field, Schema, SchemaRef};

use super::rows::{ExtraValue, JobStatus, RunRow};
use super::schema::{col as spec, ColumnSpec, ValueType};
use crate::{Error, Result};

/// File name of the summary in a results folder.
pub const SUMMARY_FILE: &str = "summary.parquet";

/// Suffix of the draw-index column of a sampled axis in `runs.parquet`.
pub const SAMPLE_SUFFIX: &str = "_sample";

/// The summarised quantities: column of `runs.parquet`, unit.
pub const QUANTITIES: [(&str, &str); 5] = [
    ("peak_force_n", "N"),
    ("peak_force_ratio", "1"),
    ("impact_noise_dba", "dB(A)"),
    ("rolling_noise_dba", "dB(A)"),
    ("effective_dip_angle_mrad", "mrad"),
];

/// The columns after the group columns.
pub const SUMMARY_COLUMNS: &[ColumnSpec] = &[
    spec(
        "quantity",
        ValueType::Utf8,
        false,
        None,
        "summarised column of runs.parquet",
    ),
    spec("unit", ValueType::Utf8, false, None, "its unit"),
    spec("runs", ValueType::Int64, false, None, "jobs in the group"),
    spec(
        "failed",
        ValueType::Int64,
        false,
        None,
        "failed jobs in the group",
    ),
    spec(
        "loss_of_contact_share",
        ValueType::Float64,
        true,
        Some("1"),
        "share of the group's ok runs with loss of contact (null without ok runs)",
    ),
    spec(
        "count",
        ValueType::Int64,
        false,
        None,
        "ok runs where the quantity is not null",
    ),
    spec(
        "mean",
        ValueType::Float64,
        true,
        None,
        "arithmetic mean (null when count = 0)",
    ),
    spec(
        "p5",
        ValueType::Float64,
        true,
        None,
        "5th percentile (numpy's linear definition)",
    ),
    spec("p50", ValueType::Float64, true, None, "median"),
    spec("p95", ValueType::Float64, true, None, "95th percentile"),
    spec("max", ValueType::Float64, true, None, "maximum"),
];

/// The percentile of probability `p` (0–1) of sorted values (module docs); None if empty.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// Statistics of one quantity in one group.
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    pub count: usize,
    pub mean: Option<f64>,
    pub p5: Option<f64>,
    pub p50: Option<f64>,
    pub p95: Option<f64>,
    pub max: Option<f64>,
}

impl Stats {
    /// The statistics of `values` (module docs).
    pub fn of(values: &[f64]) -> Self {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        Self {
            count: n,
            mean: (n > 0).then(|| v.iter().sum::<f64>() / n as f64),
            p5: percentile(&v, 0.05),
            p50: percentile(&v, 0.5),
            p95: percentile(&v, 0.95),
            max: v.last().copied(),
        }
    }
}

/// One group of runs: its key values and the statistics per quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// (column, value) of each group column; None where the runs have it null.
    pub key: Vec<(String, Option<ExtraValue>)>,
    pub runs: usize,
    pub failed: usize,
    pub loss_of_contact_share: Option<f64>,
    /// Per [`QUANTITIES`] entry.
    pub stats: Vec<Stats>,
}

/// A run's value of a parameter column (shorthand or extra).
fn value_of(r: &RunRow, column: &str) -> Option<ExtraValue> {
    match column {
        "speed_kmh" => Some(ExtraValue::Float64(r.speed_kmh)),
        "dip_angle_mrad" => Some(ExtraValue::Float64(r.dip_angle_mrad)),
        "move" => Some(ExtraValue::Utf8(r.r#move.clone())),
        "wheel" => Some(ExtraValue::Utf8(r.wheel.clone())),
        "contact" => Some(ExtraValue::Utf8(r.contact.clone())),
        _ => r
            .extra
            .iter()
            .find(|(n, _)| n == column)
            .map(|(_, v)| v.clone()),
    }
}

fn quantity(r: &RunRow, name: &str) -> Option<f64> {
    match name {
        "peak_force_n" => r.peak_force_n,
        "peak_force_ratio" => r.peak_force_ratio,
        "impact_noise_dba" => r.impact_noise_dba,
        "rolling_noise_dba" => r.rolling_noise_dba,
        "effective_dip_angle_mrad" => r.effective_dip_angle_mrad,
        _ => None,
    }
}

/// Equality of key values, floats by their bits (so a NaN key groups with itself).
fn same(a: &Option<ExtraValue>, b: &Option<ExtraValue>) -> bool {
    match (a, b) {
        (Some(ExtraValue::Float64(x)), Some(ExtraValue::Float64(y))) => x.to_bits() == y.to_bits(),
        _ => a == b,
    }
}

/// The group columns of `rows` (module docs), in table order.
pub fn group_columns<'a>(rows: impl IntoIterator<Item = &'a RunRow>) -> Vec<String> {
    let mut extras: Vec<String> = Vec::new();
    for r in rows {
        for (n, _) in &r.extra {
            if !extras.contains(n) {
                extras.push(n.clone());
            }
        }
    }
    let sampled: Vec<String> = extras
        .iter()
        .filter_map(|n| n.strip_suffix(SAMPLE_SUFFIX).map(str::to_owned))
        .collect();
    ["speed_kmh", "dip_angle_mrad", "move", "wheel", "contact"]
        .iter()
        .map(|s| s.to_string())
        .chain(extras.iter().cloned())
        .filter(|c| !c.ends_with(SAMPLE_SUFFIX) && !sampled.contains(c))
        .collect()
}

/// Groups `rows` by their non-sampled parameters (module docs).
pub fn summarise(rows: &[RunRow]) -> (Vec<String>, Vec<Group>) {
    let columns = group_columns(rows);
    let mut keys: Vec<Vec<(String, Option<ExtraValue>)>> = Vec::new();
    let mut members: Vec<Vec<&RunRow>> = Vec::new();
    for r in rows {
        let key: Vec<(String, Option<ExtraValue>)> = columns
            .iter()
            .map(|c| (c.clone(), value_of(r, c)))
            .collect();
        let found = keys
            .iter()
            .position(|k| k.iter().zip(&key).all(|((_, a), (_, b))| same(a, b)));
        match found {
            Some(i) => members[i].push(r),
            None => {
                keys.push(key);
                members.push(vec![r]);
            }
        }
    }
    let groups = keys
        .into_iter()
        .zip(members)
        .map(|(key, runs)| {
            let ok: Vec<&&RunRow> = runs.iter().filter(|r| r.status == JobStatus::Ok).collect();
            let losses: Vec<bool> = ok.iter().filter_map(|r| r.loss_of_contact).collect();
            Group {
                key,
                runs: runs.len(),
                failed: runs.len() - ok.len(),
                loss_of_contact_share: (!losses.is_empty())
                    .then(|| losses.iter().filter(|&&l| l).count() as f64 / losses.len() as f64),
                stats: QUANTITIES
                    .iter()
                    .map(|(q, _)| {
                        let v: Vec<f64> = ok.iter().filter_map(|r| quantity(r, q)).collect();
                        Stats::of(&v)
                    })
                    .collect(),
            }
        })
        .collect();
    (columns, groups)
}

/// The type of a group column: its first non-null value's, Float64 for integers and
/// floats mixed, Utf8 when none is set.
fn column_type(groups: &[Group], k: usize) -> ValueType {
    let mut t: Option<ValueType> = None;
    for g in groups {
        if let Some(v) = &g.key[k].1 {
            let vt = v.value_type();
            t = Some(match t {
                None => vt,
                Some(ValueType::Int64) if vt == ValueType::Float64 => ValueType::Float64,
                Some(prev) => prev,
            });
        }
    }
    t.unwrap_or(ValueType::Utf8)
}

fn key_array(groups: &[Group], k: usize, t: ValueType, reps: usize) -> ArrayRef {
    let values = groups
        .iter()
        .flat_map(|g| std::iter::repeat_n(&g.key[k].1, reps));
    match t {
        ValueType::Float64 => Arc::new(
            values
                .map(|v| match v {
                    Some(ExtraValue::Float64(x)) => Some(*x),
                    Some(ExtraValue::Int64(i)) => Some(*i as f64),
                    _ => None,
                })
                .collect::<Float64Array>(),
        ),
        ValueType::Int64 => Arc::new(
            values
                .map(|v| match v {
                    Some(ExtraValue::Int64(i)) => Some(*i),
                    _ => None,
                })
                .collect::<Int64Array>(),
        ),
        ValueType::Bool => Arc::new(
            values
                .map(|v| match v {
                    Some(ExtraValue::Bool(b)) => Some(*b),
                    _ => None,
                })
                .collect::<BooleanArray>(),
        ),
        ValueType::Utf8 => Arc::new(
            values
                .map(|v| match v {
                    Some(ExtraValue::Utf8(s)) => Some(s.clone()),
                    Some(other) => Some(format!("{other:?}")),
                    None => None,
                })
                .collect::<StringArray>(),
        ),
    }
}

/// The summary as one record batch: the group columns, then [`SUMMARY_COLUMNS`]; one row
/// per group and quantity.
pub fn summary_batch(columns: &[String], groups: &[Group]) -> Result<RecordBatch> {
    let reps = QUANTITIES.len();
    let mut fields: Vec<Field> = Vec::new();
    let mut arrays: Vec<ArrayRef> = Vec::new();
    for (k, name) in columns.iter().enumerate() {
        let t = column_type(groups, k);
        fields.push(Field::new(name, t.arrow(), true));
        arrays.push(key_array(groups, k, t, reps));
    }
    for s in SUMMARY_COLUMNS {
        let mut meta = std::collections::HashMap::new();
        if let Some(u) = s.unit {
            meta.insert("unit".to_string(), u.to_string());
        }
        meta.insert("description".to_string(), s.description.to_string());
        fields.push(Field::new(s.name, s.kind.arrow(), s.nullable).with_metadata(meta));
    }
    let each = |f: &dyn Fn(&Group, usize) -> Option<f64>| -> ArrayRef {
        Arc::new(
            groups
                .iter()
                .flat_map(|g| (0..reps).map(move |q| (g, q)))
                .map(|(g, q)| f(g, q))
                .collect::<Float64Array>(),
        )
    };
    let ints = |f: &dyn Fn(&Group, usize) -> i64| -> ArrayRef {
        Arc::new(Int64Array::from_iter_values(
            groups.iter().flat_map(|g| (0..reps).map(move |q| f(g, q))),
        ))
    };
    let texts = |f: &dyn Fn(usize) -> &'static str| -> ArrayRef {
        Arc::new(StringArray::from_iter_values(
            groups.iter().flat_map(|_| (0..reps).map(f)),
        ))
    };
    arrays.push(texts(&|q| QUANTITIES[q].0));
    arrays.push(texts(&|q| QUANTITIES[q].1));
    arrays.push(ints(&|g, _| g.runs as i64));
    arrays.push(ints(&|g, _| g.failed as i64));
    arrays.push(each(&|g, _| g.loss_of_contact_share));
    arrays.push(ints(&|g, q| g.stats[q].count as i64));
    arrays.push(each(&|g, q| g.stats[q].mean));
    arrays.push(each(&|g, q| g.stats[q].p5));
    arrays.push(each(&|g, q| g.stats[q].p50));
    arrays.push(each(&|g, q| g.stats[q].p95));
    arrays.push(each(&|g, q| g.stats[q].max));
    let schema: SchemaRef = Arc::new(Schema::new(fields));
    RecordBatch::try_new(schema, arrays).map_err(|e| Error::Store(format!("summary: {e}")))
}

/// Writes `<dir>/summary.parquet` of `rows`, the rows of `runs.parquet` (atomically; the
/// consolidation calls it with the rows it has just written, under the folder's lock).
/// Returns the number of groups.
pub fn write_summary(dir: &Path, rows: &[RunRow]) -> Result<usize> {
    let (columns, groups) = summarise(rows);
    let batch = summary_batch(&columns, &groups)?;
    super::parquet_io::write_file(&dir.join(SUMMARY_FILE), batch.schema(), &[batch])?;
    Ok(groups.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_linear_between_order_statistics() {
        let v = [1.0, 2.0, 4.0, 8.0, 16.0];
        assert_eq!(percentile(&v, 0.0), Some(1.0));
        assert_eq!(percentile(&v, 1.0), Some(16.0));
        assert_eq!(percentile(&v, 0.5), Some(4.0));
        // h = 4·0.95 = 3.8: 8 + 0.8·8.
        assert!((percentile(&v, 0.95).unwrap() - 14.4).abs() < 1e-12);
        // h = 0.2: 1 + 0.2·1.
        assert!((percentile(&v, 0.05).unwrap() - 1.2).abs() < 1e-12);
        assert_eq!(percentile(&[3.0], 0.3), Some(3.0));
        assert_eq!(percentile(&[], 0.3), None);
    }
}
