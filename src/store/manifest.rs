//! `manifest.json` of a results folder: what ran, when, and how it went. Written
//! atomically (temporary name, fsync, rename), pretty-printed, keys in this order:
//!
//! ```json
//! { "study": "paper", "model_version": "0.1.0",
//!   "start_time": "2025-01-31T12:00:00Z", "end_time": "2025-01-31T12:03:10Z",
//!   "jobs": { "total": 48, "ok": 47, "failed": 1, "cached": 12 },
//!   "cache": { "hits": 30, "misses": 6, "bytes": 123456789 },
//!   "threads": 2 }
//! ```
//!
//! Times are RFC 3339 in UTC with whole seconds, formatted here from [`SystemTime`] by the
//! civil-from-days algorithm (H. Hinnant, "chrono-Compatible Low-Level Date Algorithms"):
//! proleptic Gregorian calendar, no leap seconds (as Unix time).

use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use serde::Serialize;

use crate::io::atomic::write_text_atomic;
use crate::{Error, Result};

/// Job counts of a run. `cached`: jobs not run because a previous run had completed them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct JobCounts {
    pub total: u64,
    pub ok: u64,
    pub failed: u64,
    pub cached: u64,
}

/// Cache use of a run: entry hits and misses, bytes read and written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct CacheCounts {
    pub hits: u64,
    pub misses: u64,
    pub bytes: u64,
}

/// The contents of `manifest.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    pub study: String,
    pub model_version: String,
    pub start_time: SystemTime,
    pub end_time: SystemTime,
    pub jobs: JobCounts,
    pub cache: CacheCounts,
    /// Worker threads of the run (the CPUs this process may use, or `--threads`).
    pub threads: usize,
}

#[derive(Serialize)]
struct ManifestJson<'a> {
    study: &'a str,
    model_version: &'a str,
    start_time: String,
    end_time: String,
    jobs: JobCounts,
    cache: CacheCounts,
    threads: usize,
}

/// The manifest as pretty JSON text (with a final newline).
pub fn manifest_json(m: &Manifest) -> String {
    let j = ManifestJson {
        study: &m.study,
        model_version: &m.model_version,
        start_time: rfc3339_utc(m.start_time),
        end_time: rfc3339_utc(m.end_time),
        jobs: m.jobs,
        cache: m.cache,
        threads: m.threads,
    };
    let mut text = serde_json::to_string_pretty(&j).expect("a manifest always serialises");
    text.push('\n');
    text
}

/// Writes `<dir>/manifest.json` atomically.
pub fn write_manifest(dir: &Path, m: &Manifest) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    write_text_atomic(&dir.join("manifest.json"), &manifest_json(m))
}

/// `t` as RFC 3339 UTC with whole seconds (`1970-01-01T00:00:00Z`); sub-second parts are
/// truncated towards the past.
pub fn rfc3339_utc(t: SystemTime) -> String {
    let secs: i64 = match t.duration_since(UNIX_EPOCH) {
        Ok(d) => d.as_secs() as i64,
        Err(e) => {
            let d = e.duration();
            -(d.as_secs() as i64) - i64::from(d.subsec_nanos() > 0)
        }
    };
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// (year, month, day) of the day `z` days after 1970-01-01 (Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097); // [0, 146096]
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // [0, 399]
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // [0, 365]
    let mp = (5 * doy + 2) / 153; // [0, 11], March = 0
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn at(secs: u64) -> String {
        rfc3339_utc(UNIX_EPOCH + Duration::from_secs(secs))
    }

    #[test]
    fn known_instants() {
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        assert_eq!(at(1_234_567_890), "2009-02-13T23:31:30Z");
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z"); // leap day of a /400 year
        assert_eq!(at(4_107_542_399), "2100-02-28T23:59:59Z"); // 2100 is not a leap year
        assert_eq!(at(4_107_542_400), "2100-03-01T00:00:00Z");
        assert_eq!(
            rfc3339_utc(UNIX_EPOCH - Duration::from_millis(500)),
            "1969-12-31T23:59:59Z"
        );
    }

    #[test]
    fn consecutive_days_increase_by_one_across_four_centuries() {
        // Day numbers are dense: each next day is the next date of the calendar.
        let mut prev = civil_from_days(-1);
        for z in 0..146_097 {
            let (y, m, d) = civil_from_days(z);
            let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
            let len = [
                31,
                if leap { 29 } else { 28 },
                31,
                30,
                31,
                30,
                31,
                31,
                30,
                31,
                30,
                31,
            ];
            let expected = if prev.2 < len[(prev.1 - 1) as usize] {
                (prev.0, prev.1, prev.2 + 1)
            } else if prev.1 < 12 {
                (prev.0, prev.1 + 1, 1)
            } else {
                (prev.0 + 1, 1, 1)
            };
            assert_eq!((y, m, d), expected, "day {z}");
            prev = (y, m, d);
        }
    }

    #[test]
    fn manifest_has_the_documented_keys() {
        let m = Manifest {
            study: "s".into(),
            model_version: "1".into(),
            start_time: UNIX_EPOCH,
            end_time: UNIX_EPOCH + Duration::from_secs(61),
            jobs: JobCounts {
                total: 3,
                ok: 2,
                failed: 1,
                cached: 1,
            },
            cache: CacheCounts {
                hits: 4,
                misses: 5,
                bytes: 6,
            },
            threads: 2,
        };
        let v: serde_json::Value = serde_json::from_str(&manifest_json(&m)).unwrap();
        assert_eq!(v["end_time"], "1970-01-01T00:01:01Z");
        assert_eq!(v["jobs"]["failed"], 1);
        assert_eq!(v["cache"]["bytes"], 6);
        assert_eq!(v["threads"], 2);
    }
}
