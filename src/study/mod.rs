//! The study file: what to run. Parse (serde/toml), validate, resolve defaults, expand the
//! grid into jobs, give each job its id. How jobs run is the engine's business.
//!
//! ```text
//! load_study(path) ─► LoadedStudy { file, raw, dir }   parse.rs (+ schema.rs, walk.rs)
//! expand(&loaded)  ─► Vec<Job { index, id, file, swept }>   grid.rs (+ combine.rs, validate.rs, jobid.rs)
//! for_each_job(&loaded, visit)  the same, one job at a time (large grids)
//! IgnoredFields                  warnings for written fields no job's models read   ignored.rs
//! check_report(&loaded, &jobs)                         report.rs (`railimpact check`)
//! resolved_toml(&job.file)  → results/<name>/study.resolved.toml   resolve.rs
//! ```
//!
//! The JSON Schema generated from [`StudyFile`] (`schemas/study.schema.json`) is the one
//! definition of what a study file may contain: the parser checks unknown fields, types
//! and ranges against it, and [`validate()`] adds the checks between fields.

mod axes;
mod combine;
pub mod config;
pub mod grid;
pub mod ignored;
pub mod jobid;
pub mod noise;
pub mod parse;
pub mod report;
pub mod resolve;
mod sample;
pub mod schema;
mod suggest;
pub mod train;
pub mod validate;
mod walk;
pub mod wheel;

pub use config::*;
pub use grid::{expand, for_each_job, job_count, swept_column_name, Job};
pub use ignored::IgnoredFields;
pub use jobid::job_id;
pub use noise::NoiseConfig;
pub use parse::{load_study, parse_study_str, LoadedStudy};
pub use report::{check_report, check_report_of};
pub use resolve::{resolve_path, resolved_toml};
pub use train::{CarConfig, Train, TrainConfig};
pub use validate::validate;
pub use wheel::WheelGeometry;
