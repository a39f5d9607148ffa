//! The pass-by tables (`crate::noise::passby`; docs/noise.md, "Pass-by"): their rows, column
//! specs, Arrow schemas, and the encoding and decoding of one job's rows.
//!
//! - `passby.parquet`: per job, one row per impact (`impact_index` 0, 1, … in axle order)
//!   and one row for the whole pass-by (`impact_index` null), one row group per job. Columns
//!   that belong to one kind of row only are null on the other.
//! - `passby_history.parquet`: per job, L_AF(t) of the whole sound, of the rolling noise and
//!   of the impacts alone, sampled every [`HISTORY_STEP_S`] (the model's history has a step
//!   of 1 ms; every tenth value is kept, the F time weighting's own 125 ms smoothing makes the
//!   samples in between redundant for a plot, and the impacts' maxima are in
//!   `passby.parquet` at the full step), one row group per job. A level of a silent part
//!   (no impact yet) is null, not −∞.
//!
//! Jobs without a pass-by (failed, or a lumped track that does not radiate) have no rows.

use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::Int64Type;
use arrow_array::{Array, ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::SchemaRef;

use super::decode::{column, f64s, opt_f64};
use super::encode::store_err;
use super::schema::{col, schema_of, ColumnSpec, ValueType};
use crate::Result;

/// File of the consolidated pass-by events table inside a results folder.
pub const PASSBY_FILE: &str = "passby.parquet";
/// File of the consolidated L_AF(t) table inside a results folder.
pub const PASSBY_HISTORY_FILE: &str = "passby_history.parquet";
/// Step of `passby_history.parquet` (s): every tenth slot of the model's 1 ms history.
pub const HISTORY_STEP_S: f64 = 0.01;

/// One row of `passby.parquet` (module doc; without `job_id`).
#[derive(Debug, Clone, PartialEq)]
pub struct PassByRow {
    /// The impact's index in axle order; `None` for the whole pass-by.
    pub impact_index: Option<i64>,
    /// The moment the axle reaches the impact position (s); `None` for the whole pass-by.
    pub time_s: Option<f64>,
    /// The moment of `laf_max_dba` (s).
    pub max_time_s: f64,
    pub laf_max_dba: f64,
    /// L_AE of the impact alone, or of the whole sound.
    pub sel_dba: f64,
    /// L_AF of the rolling noise at `max_time_s` (impact), or its maximum (pass-by).
    pub rolling_laf_dba: Option<f64>,
    /// ΔL = L_AF,max − L_AF,rolling (impact rows).
    pub prominence_db: Option<f64>,
    /// NT ACOU 112 onset rate OR and level difference LD (impact rows).
    pub onset_rate_db_per_s: Option<f64>,
    pub level_difference_db: Option<f64>,
    /// P (Formula 1), `None` when there is no onset; the pass-by row: P of the most
    /// prominent impulse.
    pub predicted_prominence: Option<f64>,
    /// K_I of the impulse, or of the most prominent one (pass-by row).
    pub impulsiveness_db: f64,
    /// Pass-by row only: L_Aeq over T_p, T_p = ℓ/V, L_AE of the rolling noise alone and of
    /// the impacts alone.
    pub laeq_dba: Option<f64>,
    pub pass_time_s: Option<f64>,
    pub rolling_sel_dba: Option<f64>,
    pub impacts_sel_dba: Option<f64>,
}

/// One job's `passby_history.parquet` rows, column-wise (equal lengths).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PassByHistory {
    pub time_s: Vec<f64>,
    pub laf_dba: Vec<Option<f64>>,
    pub laf_rolling_dba: Vec<Option<f64>>,
    pub laf_impact_dba: Vec<Option<f64>>,
}

impl PassByHistory {
    pub fn len(&self) -> usize {
        self.time_s.len()
    }
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }
}

/// One job's pass-by rows (both empty when the job has no pass-by).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PassByRows {
    pub events: Vec<PassByRow>,
    pub history: PassByHistory,
}

use ValueType::{Float64 as F64, Int64, Utf8};

/// Columns of `passby.parquet`.
pub const PASSBY_COLUMNS: &[ColumnSpec] = &[
    col("job_id", Utf8, false, None, "job identity (runs.job_id)"),
    col(
        "impact_index",
        Int64,
        true,
        None,
        "impact (axle) 0, 1, … in train order; null: the row of the whole pass-by",
    ),
    col(
        "time_s",
        F64,
        true,
        Some("s"),
        "moment the axle reaches the impact position, from the train front's (null: pass-by row)",
    ),
    col(
        "max_time_s",
        F64,
        false,
        Some("s"),
        "moment of laf_max_dba, same time origin",
    ),
    col(
        "laf_max_dba",
        F64,
        false,
        Some("dB(A)"),
        "maximum A-weighted level, time weighting F, of the whole sound around the impact \
         (between the midpoints to the neighbouring impacts) or over the pass-by",
    ),
    col(
        "sel_dba",
        F64,
        false,
        Some("dB(A)"),
        "sound exposure level L_AE of the impact alone, or of the whole pass-by",
    ),
    col(
        "rolling_laf_dba",
        F64,
        true,
        Some("dB(A)"),
        "L_AF of the rolling noise alone at max_time_s, or its maximum (pass-by row); null \
         without rolling noise",
    ),
    col(
        "prominence_db",
        F64,
        true,
        Some("dB"),
        "laf_max_dba − rolling_laf_dba at the impact's maximum (null: pass-by row)",
    ),
    col(
        "onset_rate_db_per_s",
        F64,
        true,
        Some("dB/s"),
        "NT ACOU 112 onset rate OR of L_AF (0: no onset; null: pass-by row)",
    ),
    col(
        "level_difference_db",
        F64,
        true,
        Some("dB"),
        "NT ACOU 112 level difference LD of the onset (0: no onset; null: pass-by row)",
    ),
    col(
        "predicted_prominence",
        F64,
        true,
        Some("1"),
        "NT ACOU 112 P = 3 lg OR + 2 lg LD (null: no onset faster than 10 dB/s); pass-by \
         row: P of the most prominent impulse",
    ),
    col(
        "impulsiveness_db",
        F64,
        false,
        Some("dB"),
        "NT ACOU 112 adjustment K_I = 1.8 (P − 5) for P > 5, else 0; pass-by row: of the most \
         prominent impulse",
    ),
    col(
        "laeq_dba",
        F64,
        true,
        Some("dB(A)"),
        "pass-by row: L_Aeq over the pass-by time pass_time_s",
    ),
    col(
        "pass_time_s",
        F64,
        true,
        Some("s"),
        "pass-by row: T_p = train length / speed",
    ),
    col(
        "rolling_sel_dba",
        F64,
        true,
        Some("dB(A)"),
        "pass-by row: L_AE of the rolling noise alone",
    ),
    col(
        "impacts_sel_dba",
        F64,
        true,
        Some("dB(A)"),
        "pass-by row: L_AE of all impacts together, without rolling noise",
    ),
];

/// Columns of `passby_history.parquet`.
pub const PASSBY_HISTORY_COLUMNS: &[ColumnSpec] = &[
    col("job_id", Utf8, false, None, "job identity (runs.job_id)"),
    col(
        "time_s",
        F64,
        false,
        Some("s"),
        "end of the 1 ms slot of the value, from the moment the train's front reaches the \
         impact position; every 10 ms",
    ),
    col(
        "laf_dba",
        F64,
        true,
        Some("dB(A)"),
        "L_AF(t) of the whole sound (impacts and rolling noise); null where silent",
    ),
    col(
        "laf_rolling_dba",
        F64,
        true,
        Some("dB(A)"),
        "L_AF(t) of the rolling noise alone; null where silent",
    ),
    col(
        "laf_impact_dba",
        F64,
        true,
        Some("dB(A)"),
        "L_AF(t) of the impacts alone; null before the first impact",
    ),
];

/// Schema of `passby.parquet`.
pub fn passby_schema() -> SchemaRef {
    schema_of(PASSBY_COLUMNS)
}

/// Schema of `passby_history.parquet`.
pub fn passby_history_schema() -> SchemaRef {
    schema_of(PASSBY_HISTORY_COLUMNS)
}

fn arc<A: Array + 'static>(a: A) -> ArrayRef {
    Arc::new(a)
}

fn ids(job_id: &str, n: usize) -> ArrayRef {
    arc(StringArray::from_iter_values(std::iter::repeat_n(
        job_id, n,
    )))
}

/// One job's events as a `passby.parquet` batch.
pub fn passby_batch(job_id: &str, rows: &[PassByRow]) -> Result<RecordBatch> {
    let f = |get: fn(&PassByRow) -> f64| arc(Float64Array::from_iter_values(rows.iter().map(get)));
    let o =
        |get: fn(&PassByRow) -> Option<f64>| arc(rows.iter().map(get).collect::<Float64Array>());
    let columns = vec![
        ids(job_id, rows.len()),
        arc(rows.iter().map(|r| r.impact_index).collect::<Int64Array>()),
        o(|r| r.time_s),
        f(|r| r.max_time_s),
        f(|r| r.laf_max_dba),
        f(|r| r.sel_dba),
        o(|r| r.rolling_laf_dba),
        o(|r| r.prominence_db),
        o(|r| r.onset_rate_db_per_s),
        o(|r| r.level_difference_db),
        o(|r| r.predicted_prominence),
        f(|r| r.impulsiveness_db),
        o(|r| r.laeq_dba),
        o(|r| r.pass_time_s),
        o(|r| r.rolling_sel_dba),
        o(|r| r.impacts_sel_dba),
    ];
    RecordBatch::try_new(passby_schema(), columns).map_err(store_err)
}

/// One job's history as a `passby_history.parquet` batch.
pub fn passby_history_batch(job_id: &str, h: &PassByHistory) -> Result<RecordBatch> {
    let n = h.len();
    if [
        h.laf_dba.len(),
        h.laf_rolling_dba.len(),
        h.laf_impact_dba.len(),
    ]
    .iter()
    .any(|&l| l != n)
    {
        return Err(store_err(format!(
            "job {job_id}: pass-by history columns have different lengths"
        )));
    }
    let o = |x: &[Option<f64>]| arc(Float64Array::from(x.to_vec()));
    let columns = vec![
        ids(job_id, n),
        arc(Float64Array::from(h.time_s.clone())),
        o(&h.laf_dba),
        o(&h.laf_rolling_dba),
        o(&h.laf_impact_dba),
    ];
    RecordBatch::try_new(passby_history_schema(), columns).map_err(store_err)
}

fn req(v: Option<f64>, name: &str, i: usize) -> Result<f64> {
    v.ok_or_else(|| store_err(format!("column {name}: null in row {i}")))
}

/// A `passby.parquet` batch back as rows (with each row's job id).
pub fn passby_from_batch(b: &RecordBatch) -> Result<Vec<(String, PassByRow)>> {
    let job = super::decode::strs(b, "job_id")?;
    let index = column(b, "impact_index")?
        .as_primitive_opt::<Int64Type>()
        .ok_or_else(|| store_err("column impact_index is not int64"))?;
    let names = [
        "time_s",
        "max_time_s",
        "laf_max_dba",
        "sel_dba",
        "rolling_laf_dba",
        "prominence_db",
        "onset_rate_db_per_s",
        "level_difference_db",
        "predicted_prominence",
        "impulsiveness_db",
        "laeq_dba",
        "pass_time_s",
        "rolling_sel_dba",
        "impacts_sel_dba",
    ];
    let cols = names
        .iter()
        .map(|n| f64s(b, n))
        .collect::<Result<Vec<_>>>()?;
    (0..b.num_rows())
        .map(|i| {
            let v = |k: usize| opt_f64(cols[k], i);
            let r = |k: usize| req(v(k), names[k], i);
            Ok((
                job.value(i).to_string(),
                PassByRow {
                    impact_index: index.is_valid(i).then(|| index.value(i)),
                    time_s: v(0),
                    max_time_s: r(1)?,
                    laf_max_dba: r(2)?,
                    sel_dba: r(3)?,
                    rolling_laf_dba: v(4),
                    prominence_db: v(5),
                    onset_rate_db_per_s: v(6),
                    level_difference_db: v(7),
                    predicted_prominence: v(8),
                    impulsiveness_db: r(9)?,
                    laeq_dba: v(10),
                    pass_time_s: v(11),
                    rolling_sel_dba: v(12),
                    impacts_sel_dba: v(13),
                },
            ))
        })
        .collect()
}

/// A `passby_history.parquet` batch of one job back as columns.
pub fn passby_history_from_batch(b: &RecordBatch) -> Result<PassByHistory> {
    let t = f64s(b, "time_s")?;
    let o = |name: &str| -> Result<Vec<Option<f64>>> {
        let a = f64s(b, name)?;
        Ok((0..a.len()).map(|i| opt_f64(a, i)).collect())
    };
    Ok(PassByHistory {
        time_s: (0..t.len())
            .map(|i| req(opt_f64(t, i), "time_s", i))
            .collect::<Result<_>>()?,
        laf_dba: o("laf_dba")?,
        laf_rolling_dba: o("laf_rolling_dba")?,
        laf_impact_dba: o("laf_impact_dba")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(i: Option<i64>) -> PassByRow {
        PassByRow {
            impact_index: i,
            time_s: i.map(|i| 0.1 * i as f64),
            max_time_s: 0.25,
            laf_max_dba: 88.5,
            sel_dba: 80.25,
            rolling_laf_dba: Some(75.0),
            prominence_db: i.map(|_| 13.5),
            onset_rate_db_per_s: i.map(|_| 900.0),
            level_difference_db: i.map(|_| 12.0),
            predicted_prominence: None,
            impulsiveness_db: 0.0,
            laeq_dba: i.is_none().then_some(82.0),
            pass_time_s: i.is_none().then_some(2.7),
            rolling_sel_dba: i.is_none().then_some(79.0),
            impacts_sel_dba: i.is_none().then_some(81.0),
        }
    }

    #[test]
    fn rows_round_trip_and_unequal_history_columns_are_refused() {
        let rows = vec![event(Some(0)), event(Some(1)), event(None)];
        let back = passby_from_batch(&passby_batch("j", &rows).unwrap()).unwrap();
        assert_eq!(
            back.iter().map(|(_, r)| r.clone()).collect::<Vec<_>>(),
            rows
        );
        assert!(back.iter().all(|(id, _)| id == "j"));
        let h = PassByHistory {
            time_s: vec![0.01, 0.02],
            laf_dba: vec![Some(70.0), Some(71.0)],
            laf_rolling_dba: vec![Some(70.0), Some(70.5)],
            laf_impact_dba: vec![None, Some(60.0)],
        };
        let b = passby_history_batch("j", &h).unwrap();
        assert_eq!(passby_history_from_batch(&b).unwrap(), h);
        let mut bad = h;
        bad.laf_impact_dba.pop();
        assert!(passby_history_batch("j", &bad).is_err());
    }
}
