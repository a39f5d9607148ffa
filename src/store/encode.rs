//! Rows → Arrow record batches with the schemas of [`super::schema`]: `runs.parquet`
//! batches of [`RunRow`]s (extra columns in a given order and type), and one job's
//! `force.parquet` / `spectra.parquet` batch (its `job_id` repeated on every row).

use std::sync::Arc;

use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray,
};
use arrow_schema::SchemaRef;

use super::rows::{ExtraValue, ForceRows, RunRow, SpectrumRow};
use super::schema::{force_schema, runs_schema, spectra_schema, ExtraColumn, ValueType};
use crate::{Error, Result};

pub(crate) fn store_err(what: impl std::fmt::Display) -> Error {
    Error::Store(what.to_string())
}

fn arc<A: Array + 'static>(a: A) -> ArrayRef {
    Arc::new(a)
}

fn batch(schema: SchemaRef, columns: Vec<ArrayRef>) -> Result<RecordBatch> {
    RecordBatch::try_new(schema, columns).map_err(store_err)
}

/// `rows` as a `runs.parquet` batch whose extra columns are `extra` (in that order). An
/// `Int64` value in a `Float64` column is converted; any other type mismatch is an error.
pub fn runs_batch(rows: &[RunRow], extra: &[ExtraColumn]) -> Result<RecordBatch> {
    let f = |get: fn(&RunRow) -> f64| arc(Float64Array::from_iter_values(rows.iter().map(get)));
    let fo = |get: fn(&RunRow) -> Option<f64>| arc(rows.iter().map(get).collect::<Float64Array>());
    let s = |get: fn(&RunRow) -> &str| arc(StringArray::from_iter_values(rows.iter().map(get)));
    let mut columns = vec![
        s(|r| &r.job_id),
        s(|r| &r.study),
        f(|r| r.speed_kmh),
        f(|r| r.dip_angle_mrad),
        s(|r| &r.r#move),
        s(|r| &r.wheel),
        s(|r| &r.contact),
        f(|r| r.static_load_n),
        fo(|r| r.peak_force_n),
        fo(|r| r.peak_force_ratio),
        fo(|r| r.min_force_n),
        arc(rows
            .iter()
            .map(|r| r.loss_of_contact)
            .collect::<BooleanArray>()),
        fo(|r| r.loss_of_contact_s),
        fo(|r| r.peak_position_m),
        fo(|r| r.impact_noise_dba),
        fo(|r| r.rolling_noise_dba),
        s(|r| r.status.as_str()),
        arc(rows
            .iter()
            .map(|r| r.error.as_deref())
            .collect::<StringArray>()),
        f(|r| r.elapsed_s),
        s(|r| &r.model_version),
        s(|r| &r.warnings),
        fo(|r| r.effective_dip_angle_mrad),
    ];
    for (name, kind) in extra {
        columns.push(extra_array(rows, name, *kind)?);
    }
    batch(runs_schema(extra), columns)
}

fn extra_array(rows: &[RunRow], name: &str, kind: ValueType) -> Result<ArrayRef> {
    let mismatch = |row: &RunRow, v: &ExtraValue| {
        store_err(format!(
            "job {}: column {name} is {} but the value is {}",
            row.job_id,
            kind.as_str(),
            v.value_type().as_str()
        ))
    };
    let values = rows
        .iter()
        .map(|r| (r, r.extra.iter().find(|(n, _)| n == name).map(|(_, v)| v)));
    Ok(match kind {
        ValueType::Float64 => arc(values
            .map(|(r, v)| match v {
                None => Ok(None),
                Some(ExtraValue::Float64(x)) => Ok(Some(*x)),
                Some(ExtraValue::Int64(i)) => Ok(Some(*i as f64)),
                Some(v) => Err(mismatch(r, v)),
            })
            .collect::<Result<Float64Array>>()?),
        ValueType::Int64 => arc(values
            .map(|(r, v)| match v {
                None => Ok(None),
                Some(ExtraValue::Int64(i)) => Ok(Some(*i)),
                Some(v) => Err(mismatch(r, v)),
            })
            .collect::<Result<Int64Array>>()?),
        ValueType::Bool => arc(values
            .map(|(r, v)| match v {
                None => Ok(None),
                Some(ExtraValue::Bool(b)) => Ok(Some(*b)),
                Some(v) => Err(mismatch(r, v)),
            })
            .collect::<Result<BooleanArray>>()?),
        ValueType::Utf8 => arc(values
            .map(|(r, v)| match v {
                None => Ok(None),
                Some(ExtraValue::Utf8(s)) => Ok(Some(s.as_str())),
                Some(v) => Err(mismatch(r, v)),
            })
            .collect::<Result<StringArray>>()?),
    })
}

/// One job's force history as a `force.parquet` batch.
pub fn force_batch(job_id: &str, f: &ForceRows) -> Result<RecordBatch> {
    let n = f.len();
    let lens = [
        f.x_m.len(),
        f.force_n.len(),
        f.force_wing_n.len(),
        f.force_nose_n.len(),
    ];
    if lens
        .iter()
        .chain([f.wheel_z_m.len(), f.rail_z_m.len()].iter())
        .any(|&l| l != n)
    {
        return Err(store_err(format!(
            "job {job_id}: force columns have different lengths"
        )));
    }
    let v = |x: &[f64]| arc(Float64Array::from(x.to_vec()));
    let o = |x: &[Option<f64>]| arc(Float64Array::from(x.to_vec()));
    let columns = vec![
        arc(StringArray::from_iter_values(std::iter::repeat_n(
            job_id, n,
        ))),
        v(&f.t_s),
        v(&f.x_m),
        v(&f.force_n),
        o(&f.force_wing_n),
        o(&f.force_nose_n),
        v(&f.wheel_z_m),
        v(&f.rail_z_m),
    ];
    batch(force_schema(), columns)
}

/// One job's spectra as a `spectra.parquet` batch.
pub fn spectra_batch(job_id: &str, rows: &[SpectrumRow]) -> Result<RecordBatch> {
    let columns = vec![
        arc(StringArray::from_iter_values(std::iter::repeat_n(
            job_id,
            rows.len(),
        ))),
        arc(StringArray::from_iter_values(
            rows.iter().map(|r| r.quantity.as_str()),
        )),
        arc(Float64Array::from_iter_values(
            rows.iter().map(|r| r.band_hz),
        )),
        arc(Float64Array::from_iter_values(
            rows.iter().map(|r| r.level_db),
        )),
        arc(StringArray::from_iter_values(
            rows.iter().map(|r| r.reference.as_str()),
        )),
    ];
    batch(spectra_schema(), columns)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_columns_must_have_equal_lengths() {
        let f = ForceRows {
            t_s: vec![0.0, 1.0],
            ..Default::default()
        };
        assert!(force_batch("a", &f).is_err());
    }
}
