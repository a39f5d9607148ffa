//! Arrow record batches → rows: the inverse of [`super::encode`], used to read parts and
//! earlier consolidated tables back. Columns are found by name; any `runs.parquet` column
//! that is not a fixed one is an extra column (its nulls are left out of
//! [`RunRow::extra`]). Missing columns, wrong types and nulls in required columns are
//! errors naming the column.

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type};
use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, StringArray};

use super::encode::store_err;
use super::rows::{ExtraValue, ForceRows, JobStatus, RunRow, SpectrumRow};
use super::schema::{is_fixed_runs_column, ValueType};
use crate::{Error, Result};

/// Column `name` of `b`, or an error naming it.
pub(crate) fn column<'a>(b: &'a RecordBatch, name: &str) -> Result<&'a ArrayRef> {
    b.column_by_name(name)
        .ok_or_else(|| store_err(format!("missing column {name}")))
}

pub(crate) fn f64s<'a>(b: &'a RecordBatch, name: &str) -> Result<&'a Float64Array> {
    column(b, name)?
        .as_primitive_opt::<Float64Type>()
        .ok_or_else(|| store_err(format!("column {name} is not float64")))
}

pub(crate) fn strs<'a>(b: &'a RecordBatch, name: &str) -> Result<&'a StringArray> {
    column(b, name)?
        .as_string_opt::<i32>()
        .ok_or_else(|| store_err(format!("column {name} is not utf8")))
}

pub(crate) fn opt_f64(a: &Float64Array, i: usize) -> Option<f64> {
    a.is_valid(i).then(|| a.value(i))
}

fn opt_str(a: &StringArray, i: usize) -> Option<String> {
    a.is_valid(i).then(|| a.value(i).to_string())
}

fn req<T>(v: Option<T>, name: &str, i: usize) -> Result<T> {
    v.ok_or_else(|| store_err(format!("column {name}: null in row {i}")))
}

/// The rows of a `runs.parquet` batch (any extra columns go to [`RunRow::extra`], null
/// values left out).
pub fn runs_from_batch(b: &RecordBatch) -> Result<Vec<RunRow>> {
    let s = |n: &str| strs(b, n);
    let f = |n: &str| f64s(b, n);
    let (job_id, study, mv, wheel, contact) = (
        s("job_id")?,
        s("study")?,
        s("move")?,
        s("wheel")?,
        s("contact")?,
    );
    let (status, error, version) = (s("status")?, s("error")?, s("model_version")?);
    let (speed, dip, load, elapsed) = (
        f("speed_kmh")?,
        f("dip_angle_mrad")?,
        f("static_load_n")?,
        f("elapsed_s")?,
    );
    let (peak, ratio, min) = (
        f("peak_force_n")?,
        f("peak_force_ratio")?,
        f("min_force_n")?,
    );
    let (loss_s, peak_x) = (f("loss_of_contact_s")?, f("peak_position_m")?);
    let (impact, rolling) = (f("impact_noise_dba")?, f("rolling_noise_dba")?);
    // Tables written before the column existed have no warnings.
    let warnings = b
        .column_by_name("warnings")
        .and_then(|c| c.as_string_opt::<i32>());
    // Tables written before the column existed have no effective dip angle.
    let effective = b
        .column_by_name("effective_dip_angle_mrad")
        .and_then(|c| c.as_primitive_opt::<Float64Type>());
    let loss = column(b, "loss_of_contact")?
        .as_boolean_opt()
        .ok_or_else(|| store_err("column loss_of_contact is not bool"))?;
    let extras: Vec<(&str, &ArrayRef)> = b
        .schema_ref()
        .fields()
        .iter()
        .zip(b.columns())
        .filter(|(fl, _)| !is_fixed_runs_column(fl.name()))
        .map(|(fl, c)| (fl.name().as_str(), c))
        .collect();
    (0..b.num_rows())
        .map(|i| {
            let st = |a: &StringArray, n: &str| req(opt_str(a, i), n, i);
            let status_text = st(status, "status")?;
            Ok(RunRow {
                job_id: st(job_id, "job_id")?,
                study: st(study, "study")?,
                speed_kmh: req(opt_f64(speed, i), "speed_kmh", i)?,
                dip_angle_mrad: req(opt_f64(dip, i), "dip_angle_mrad", i)?,
                r#move: st(mv, "move")?,
                wheel: st(wheel, "wheel")?,
                contact: st(contact, "contact")?,
                static_load_n: req(opt_f64(load, i), "static_load_n", i)?,
                peak_force_n: opt_f64(peak, i),
                peak_force_ratio: opt_f64(ratio, i),
                min_force_n: opt_f64(min, i),
                loss_of_contact: loss.is_valid(i).then(|| loss.value(i)),
                loss_of_contact_s: opt_f64(loss_s, i),
                peak_position_m: opt_f64(peak_x, i),
                impact_noise_dba: opt_f64(impact, i),
                rolling_noise_dba: opt_f64(rolling, i),
                status: JobStatus::parse(&status_text)
                    .ok_or_else(|| store_err(format!("unknown status {status_text:?}")))?,
                error: opt_str(error, i),
                elapsed_s: req(opt_f64(elapsed, i), "elapsed_s", i)?,
                model_version: st(version, "model_version")?,
                warnings: warnings.and_then(|w| opt_str(w, i)).unwrap_or_default(),
                effective_dip_angle_mrad: effective.and_then(|c| opt_f64(c, i)),
                extra: extras
                    .iter()
                    .filter_map(|(n, c)| {
                        extra_value(c, i)
                            .transpose()
                            .map(|v| v.map(|v| (n.to_string(), v)))
                    })
                    .collect::<Result<_>>()?,
            })
        })
        .collect()
}

fn extra_value(c: &ArrayRef, i: usize) -> Result<Option<ExtraValue>> {
    if c.is_null(i) {
        return Ok(None);
    }
    let kind = ValueType::from_arrow(c.data_type()).ok_or_else(|| {
        store_err(format!(
            "extra column of unsupported type {}",
            c.data_type()
        ))
    })?;
    Ok(Some(match kind {
        ValueType::Float64 => ExtraValue::Float64(c.as_primitive::<Float64Type>().value(i)),
        ValueType::Int64 => ExtraValue::Int64(c.as_primitive::<Int64Type>().value(i)),
        ValueType::Bool => ExtraValue::Bool(c.as_boolean().value(i)),
        ValueType::Utf8 => ExtraValue::Utf8(c.as_string::<i32>().value(i).to_string()),
    }))
}

/// A `force.parquet` batch back as [`ForceRows`] (all rows, whatever their job).
pub fn force_from_batch(b: &RecordBatch) -> Result<ForceRows> {
    let v = |n: &str| Ok::<_, Error>(f64s(b, n)?.values().to_vec());
    let o = |n: &str| Ok::<_, Error>(f64s(b, n)?.iter().collect());
    Ok(ForceRows {
        t_s: v("t_s")?,
        x_m: v("x_m")?,
        force_n: v("force_n")?,
        force_wing_n: o("force_wing_n")?,
        force_nose_n: o("force_nose_n")?,
        wheel_z_m: v("wheel_z_m")?,
        rail_z_m: v("rail_z_m")?,
    })
}

/// A `spectra.parquet` batch back as rows.
pub fn spectra_from_batch(b: &RecordBatch) -> Result<Vec<SpectrumRow>> {
    let (q, band, level, r) = (
        strs(b, "quantity")?,
        f64s(b, "band_hz")?,
        f64s(b, "level_db")?,
        strs(b, "reference")?,
    );
    Ok((0..b.num_rows())
        .map(|i| SpectrumRow {
            quantity: q.value(i).to_string(),
            band_hz: band.value(i),
            level_db: level.value(i),
            reference: r.value(i).to_string(),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::encode::runs_batch;

    fn row(id: &str, extra: Vec<(String, ExtraValue)>) -> RunRow {
        RunRow {
            job_id: id.into(),
            study: "s".into(),
            speed_kmh: 100.0,
            dip_angle_mrad: 12.0,
            r#move: "facing".into(),
            wheel: "rigid".into(),
            contact: "hertz".into(),
            static_load_n: 1e5,
            peak_force_n: None,
            peak_force_ratio: None,
            min_force_n: None,
            loss_of_contact: None,
            loss_of_contact_s: None,
            peak_position_m: None,
            impact_noise_dba: None,
            rolling_noise_dba: None,
            status: JobStatus::Failed,
            error: Some("boom".into()),
            elapsed_s: 0.5,
            model_version: "0".into(),
            warnings: String::new(),
            effective_dip_angle_mrad: None,
            extra,
        }
    }

    #[test]
    fn runs_batch_round_trips_and_casts_integers_to_float_columns() {
        let a = row(
            "a",
            vec![
                ("track_k".into(), ExtraValue::Int64(40)),
                ("flag".into(), ExtraValue::Bool(true)),
            ],
        );
        let b = row("b", vec![]);
        let extra = vec![
            ("track_k".to_string(), ValueType::Float64),
            ("flag".to_string(), ValueType::Bool),
        ];
        let back = runs_from_batch(&runs_batch(&[a.clone(), b.clone()], &extra).unwrap()).unwrap();
        assert_eq!(
            back[0].extra,
            vec![
                ("track_k".into(), ExtraValue::Float64(40.0)),
                ("flag".into(), ExtraValue::Bool(true))
            ]
        );
        assert_eq!(back[1], b);
        let bad = vec![("flag".to_string(), ValueType::Int64)];
        assert!(runs_batch(&[a], &bad).is_err());
    }
}
