//! Rows of the result tables as Rust values ([`super::encode`] turns them into Arrow
//! record batches, [`super::decode`] back).
//!
//! - [`RunRow`]: one row of `runs.parquet` (one per job), with the swept extra columns in
//!   [`RunRow::extra`].
//! - [`ForceRows`]: the time history of one job, column-wise (`force.parquet`).
//! - [`SpectrumRow`]: one band of one spectrum (`spectra.parquet`).
//!
//! All values are SI at the edges as the column names say (N, m, s, km/h, mrad, dB).

use super::schema::{ExtraColumn, ValueType};
/// Outcome of a job as stored in `runs.status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JobStatus {
    Ok,
    Failed,
}

impl JobStatus {
    /// `"ok"` or `"failed"`.
    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Ok => "ok",
            JobStatus::Failed => "failed",
        }
    }
    /// Parses `"ok"` / `"failed"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "ok" => Some(JobStatus::Ok),
            "failed" => Some(JobStatus::Failed),
            _ => None,
        }
    }
}

/// The value of a swept extra column, typed by the TOML value.
#[derive(Debug, Clone, PartialEq)]
pub enum ExtraValue {
    Float64(f64),
    Utf8(String),
    Bool(bool),
    Int64(i64),
}

impl ExtraValue {
    /// The column type this value asks for.
    pub fn value_type(&self) -> ValueType {
        match self {
            ExtraValue::Float64(_) => ValueType::Float64,
            ExtraValue::Utf8(_) => ValueType::Utf8,
            ExtraValue::Bool(_) => ValueType::Bool,
            ExtraValue::Int64(_) => ValueType::Int64,
        }
    }
}

/// One row of `runs.parquet`. Physics results are `None` for failed jobs.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    pub job_id: String,
    pub study: String,
    pub speed_kmh: f64,
    pub dip_angle_mrad: f64,
    pub r#move: String,
    pub wheel: String,
    pub contact: String,
    pub static_load_n: f64,
    pub peak_force_n: Option<f64>,
    pub peak_force_ratio: Option<f64>,
    pub min_force_n: Option<f64>,
    pub loss_of_contact: Option<bool>,
    pub loss_of_contact_s: Option<f64>,
    pub peak_position_m: Option<f64>,
    pub impact_noise_dba: Option<f64>,
    pub rolling_noise_dba: Option<f64>,
    pub status: JobStatus,
    pub error: Option<String>,
    pub elapsed_s: f64,
    pub model_version: String,
    /// Plausibility warnings of an ok job (results outside the model's physics), joined
    /// by `"; "`; empty when none.
    pub warnings: String,
    /// Dip angle of the job's wheel's quasi-static trajectory over the 3-D crossing (mrad;
    /// None for profile-1d and when the trajectory has no usable transition).
    pub effective_dip_angle_mrad: Option<f64>,
    /// Swept fields that are not shorthand keys: (column name, value). A column missing
    /// here is null in the table.
    pub extra: Vec<(String, ExtraValue)>,
}

impl RunRow {
    /// The extra columns of this row, in its order.
    pub fn extra_columns(&self) -> Vec<ExtraColumn> {
        self.extra
            .iter()
            .map(|(n, v)| (n.clone(), v.value_type()))
            .collect()
    }
}

/// The stored time steps of one job (`force.parquet` without `job_id`), column-wise; all
/// vectors have the same length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ForceRows {
    pub t_s: Vec<f64>,
    pub x_m: Vec<f64>,
    pub force_n: Vec<f64>,
    pub force_wing_n: Vec<Option<f64>>,
    pub force_nose_n: Vec<Option<f64>>,
    pub wheel_z_m: Vec<f64>,
    pub rail_z_m: Vec<f64>,
}

impl ForceRows {
    /// Number of time steps.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }
    /// True when no step is stored (failed jobs).
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }
}

/// One band of one spectrum of a job (`spectra.parquet` without `job_id`).
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumRow {
    pub quantity: String,
    pub band_hz: f64,
    pub level_db: f64,
    pub reference: String,
}
