//! The result-table contracts of docs/architecture.md ("Result tables") as data: one
//! [`ColumnSpec`] per column of `runs.parquet`, `force.parquet` and `spectra.parquet`
//! (name, type, nullability, SI unit, meaning), and the Arrow schemas built from them.
//!
//! This list is the single source of truth: the Arrow schemas below, the machine-readable
//! `schemas/results.schema.json` (a test compares it with [`results_schema_json`]) and the
//! field metadata written into every Parquet file (`unit`, `description`, readable with
//! `pyarrow.parquet.read_schema(path).field(name).metadata`) all come from it.
//! Column names are contracts: extend, never rename.
//!
//! `runs.parquet` gets one more column per swept field that is not one of the shorthand
//! keys, named by its dotted path with dots as underscores
//! (`track.pad_stiffness_kn_per_mm` → `track_pad_stiffness_kn_per_mm`), typed by the TOML
//! value type ([`ValueType`]), nullable, after the fixed columns.

use std::collections::BTreeMap;
use std::sync::Arc;

use arrow_schema::{DataType, Field, Schema, SchemaRef};

/// The value types a result column can have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ValueType {
    /// Arrow `Utf8` (Parquet `BYTE_ARRAY` / `STRING`).
    Utf8,
    /// Arrow `Float64` (Parquet `DOUBLE`).
    Float64,
    /// Arrow `Boolean` (Parquet `BOOLEAN`).
    Bool,
    /// Arrow `Int64` (Parquet `INT64`); only swept integer fields use it.
    Int64,
}

impl ValueType {
    /// The type's name in docs/architecture.md and `schemas/results.schema.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            ValueType::Utf8 => "utf8",
            ValueType::Float64 => "float64",
            ValueType::Bool => "bool",
            ValueType::Int64 => "int64",
        }
    }
    /// The Arrow data type.
    pub fn arrow(self) -> DataType {
        match self {
            ValueType::Utf8 => DataType::Utf8,
            ValueType::Float64 => DataType::Float64,
            ValueType::Bool => DataType::Boolean,
            ValueType::Int64 => DataType::Int64,
        }
    }
    /// The inverse of [`ValueType::arrow`]; `None` for any other Arrow type.
    pub fn from_arrow(data_type: &DataType) -> Option<Self> {
        match data_type {
            DataType::Utf8 => Some(ValueType::Utf8),
            DataType::Float64 => Some(ValueType::Float64),
            DataType::Boolean => Some(ValueType::Bool),
            DataType::Int64 => Some(ValueType::Int64),
            _ => None,
        }
    }
}

/// One column of a result table.
#[derive(Debug, Clone, Copy)]
pub struct ColumnSpec {
    pub name: &'static str,
    pub kind: ValueType,
    pub nullable: bool,
    /// SI (or named) unit; `None` for text and flags, `"1"` for ratios.
    pub unit: Option<&'static str>,
    pub description: &'static str,
}

/// A [`ColumnSpec`] (also for the tables of other modules, e.g. `summary.rs`).
pub(crate) const fn col(
    name: &'static str,
    kind: ValueType,
    nullable: bool,
    unit: Option<&'static str>,
    description: &'static str,
) -> ColumnSpec {
    ColumnSpec {
        name,
        kind,
        nullable,
        unit,
        description,
    }
}

use ValueType::{Bool, Float64 as F64, Utf8};

/// Fixed columns of `runs.parquet` (one row per job). Physics results are nullable: they
/// are null for failed jobs; the job's parameters are always there.
pub const RUNS_COLUMNS: &[ColumnSpec] = &[
    col(
        "job_id",
        Utf8,
        false,
        None,
        "job identity (hash of the resolved job parameters and the model version)",
    ),
    col("study", Utf8, false, None, "study name"),
    col("speed_kmh", F64, false, Some("km/h"), "train speed"),
    col(
        "dip_angle_mrad",
        F64,
        false,
        Some("mrad"),
        "requested dip angle of the wheel trajectory",
    ),
    col("move", Utf8, false, None, "facing / trailing"),
    col("wheel", Utf8, false, None, "rigid / flexible"),
    col("contact", Utf8, false, None, "hertz / norm"),
    col(
        "static_load_n",
        F64,
        false,
        Some("N"),
        "static wheel load F0",
    ),
    col(
        "peak_force_n",
        F64,
        true,
        Some("N"),
        "maximum total vertical contact force",
    ),
    col(
        "peak_force_ratio",
        F64,
        true,
        Some("1"),
        "peak_force_n / static_load_n",
    ),
    col(
        "min_force_n",
        F64,
        true,
        Some("N"),
        "minimum total contact force in the section",
    ),
    col(
        "loss_of_contact",
        Bool,
        true,
        None,
        "total contact force was zero at some step",
    ),
    col(
        "loss_of_contact_s",
        F64,
        true,
        Some("s"),
        "total time without contact",
    ),
    col(
        "peak_position_m",
        F64,
        true,
        Some("m"),
        "x of the peak force, from the theoretical crossing point",
    ),
    col(
        "impact_noise_dba",
        F64,
        true,
        Some("dB(A)"),
        "overall A-weighted impact noise, fast time constant (0.125 s)",
    ),
    col(
        "rolling_noise_dba",
        F64,
        true,
        Some("dB(A)"),
        "overall A-weighted rolling noise at the same speed",
    ),
    col("status", Utf8, false, None, "ok / failed"),
    col("error", Utf8, true, None, "reason when failed"),
    col("elapsed_s", F64, false, Some("s"), "wall time of the job"),
    col(
        "model_version",
        Utf8,
        false,
        None,
        "crate version (+ git hash when known)",
    ),
    col(
        "warnings",
        Utf8,
        false,
        None,
        "plausibility warnings (results outside the model's physics), joined by \"; \"; empty when none",
    ),
    col(
        "effective_dip_angle_mrad",
        F64,
        true,
        Some("mrad"),
        "dip angle of this wheel's quasi-static trajectory over the 3-D crossing (null for profile-1d)",
    ),
];

/// Columns of `force.parquet` (one row per stored time step of each ok job).
pub const FORCE_COLUMNS: &[ColumnSpec] = &[
    col("job_id", Utf8, false, None, "job identity (runs.job_id)"),
    col(
        "t_s",
        F64,
        false,
        Some("s"),
        "time from the start of the section",
    ),
    col(
        "x_m",
        F64,
        false,
        Some("m"),
        "wheel position along the track, from the theoretical crossing point",
    ),
    col(
        "force_n",
        F64,
        false,
        Some("N"),
        "total vertical contact force",
    ),
    col(
        "force_wing_n",
        F64,
        true,
        Some("N"),
        "contact force on the wing rail (null where patches are not resolved)",
    ),
    col(
        "force_nose_n",
        F64,
        true,
        Some("N"),
        "contact force on the crossing nose (null where patches are not resolved)",
    ),
    col(
        "wheel_z_m",
        F64,
        false,
        Some("m"),
        "vertical wheel displacement, positive upwards",
    ),
    col(
        "rail_z_m",
        F64,
        false,
        Some("m"),
        "vertical rail displacement at the contact, positive upwards",
    ),
];

/// Columns of `spectra.parquet` (one row per job, quantity and band).
pub const SPECTRA_COLUMNS: &[ColumnSpec] = &[
    col("job_id", Utf8, false, None, "job identity (runs.job_id)"),
    col(
        "quantity",
        Utf8,
        false,
        None,
        "contact_force | equivalent_roughness | impact_pressure | rolling_pressure | ...; \
         A-weighted quantities end in _a",
    ),
    col(
        "band_hz",
        F64,
        false,
        Some("Hz"),
        "nominal one-third octave band centre frequency",
    ),
    col(
        "level_db",
        F64,
        false,
        Some("dB"),
        "band level, re the reference",
    ),
    col(
        "reference",
        Utf8,
        false,
        None,
        "reference value of level_db, e.g. \"1 N\", \"1 um\", \"20 uPa\"",
    ),
];

/// A swept field that is not a shorthand key: column name (dotted path, dots as
/// underscores: `crate::study::swept_column_name`) and value type.
pub type ExtraColumn = (String, ValueType);

pub(crate) fn field(spec: &ColumnSpec) -> Field {
    let mut meta = BTreeMap::new();
    if let Some(unit) = spec.unit {
        meta.insert("unit".to_string(), unit.to_string());
    }
    meta.insert("description".to_string(), spec.description.to_string());
    Field::new(spec.name, spec.kind.arrow(), spec.nullable).with_metadata(meta)
}

pub(crate) fn schema_of(specs: &[ColumnSpec]) -> SchemaRef {
    Arc::new(Schema::new(specs.iter().map(field).collect::<Vec<_>>()))
}

/// Schema of `runs.parquet`: the fixed columns, then `extra` in the given order
/// (nullable, with a `description` naming them as swept fields).
pub fn runs_schema(extra: &[ExtraColumn]) -> SchemaRef {
    let mut fields: Vec<Field> = RUNS_COLUMNS.iter().map(field).collect();
    for (name, kind) in extra {
        let meta = BTreeMap::from([("description".to_string(), "swept study field".to_string())]);
        fields.push(Field::new(name, kind.arrow(), true).with_metadata(meta));
    }
    Arc::new(Schema::new(fields))
}

/// Schema of `force.parquet`.
pub fn force_schema() -> SchemaRef {
    schema_of(FORCE_COLUMNS)
}

/// Schema of `spectra.parquet`.
pub fn spectra_schema() -> SchemaRef {
    schema_of(SPECTRA_COLUMNS)
}

/// True when `name` is one of the fixed columns of `runs.parquet`.
pub fn is_fixed_runs_column(name: &str) -> bool {
    RUNS_COLUMNS.iter().any(|c| c.name == name)
}

pub(crate) fn columns_json(specs: &[ColumnSpec]) -> serde_json::Value {
    serde_json::Value::Array(
        specs
            .iter()
            .map(|c| {
                serde_json::json!({
                    "name": c.name,
                    "type": c.kind.as_str(),
                    "nullable": c.nullable,
                    "unit": c.unit,
                    "description": c.description,
                })
            })
            .collect(),
    )
}

/// The machine-readable description of the three tables, as stored in
/// `schemas/results.schema.json`: `tables.<file>.columns[]` with `name`, `type`
/// (`utf8` | `float64` | `bool` | `int64`), `nullable`, `unit` (null when none) and
/// `description`, in column order.
pub fn results_schema_json() -> serde_json::Value {
    serde_json::json!({
        "title": "railimpact result tables",
        "description": "Columns of the Parquet tables in results/<study>/. Names are \
            contracts: extended, never renamed. See schemas/results.md.",
        "format_version": 1,
        "tables": {
            "runs.parquet": {
                "description": "one row per job",
                "columns": columns_json(RUNS_COLUMNS),
                "extra_columns": {
                    "description": "one more column per swept field that is not a shorthand \
                        key, named by its dotted path with dots as underscores, after the fixed \
                        columns",
                    "types": ["float64", "utf8", "bool", "int64"],
                    "nullable": true,
                },
            },
            "force.parquet": {
                "description": "one row per stored time step of each ok job; one row group per job",
                "columns": columns_json(FORCE_COLUMNS),
            },
            "spectra.parquet": {
                "description":
                    "one row per job, quantity and one-third octave band; one row group per job",
                "columns": columns_json(SPECTRA_COLUMNS),
            },
            "passby.parquet": {
                "description": "per job with a pass-by: one row per impact and one for the \
                    whole pass-by (impact_index null); one row group per job",
                "columns": columns_json(super::passby::PASSBY_COLUMNS),
            },
            "passby_history.parquet": {
                "description": "per job with a pass-by: L_AF(t) every 10 ms; one row group \
                    per job",
                "columns": columns_json(super::passby::PASSBY_HISTORY_COLUMNS),
            },
            "summary.parquet": {
                "description": "one row per group of runs (the non-sampled parameters) and \
                    summarised quantity: the group columns first (speed_kmh, dip_angle_mrad, \
                    move, wheel, contact and the non-sampled swept columns of runs.parquet, \
                    typed as there), then these",
                "columns": columns_json(super::summary::SUMMARY_COLUMNS),
            },
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_follow_the_specs() {
        let s = runs_schema(&[("track_bays".into(), ValueType::Int64)]);
        assert_eq!(s.fields().len(), RUNS_COLUMNS.len() + 1);
        assert_eq!(s.field(0).name(), "job_id");
        assert_eq!(
            s.field_with_name("track_bays").unwrap().data_type(),
            &DataType::Int64
        );
        assert!(s.field_with_name("peak_force_n").unwrap().is_nullable());
        assert!(!s.field_with_name("speed_kmh").unwrap().is_nullable());
        assert_eq!(
            s.field_with_name("static_load_n")
                .unwrap()
                .metadata()
                .get("unit")
                .unwrap(),
            "N"
        );
        assert_eq!(force_schema().fields().len(), 8);
        assert_eq!(spectra_schema().fields().len(), 5);
    }
}
