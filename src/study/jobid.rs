//! Job identity: a hash of the canonical resolved job parameters and the model version.
//!
//! id = first 16 hex digits (64 bits) of BLAKE3( "railimpact-job\n" ‖ MODEL_VERSION ‖ "\n"
//! ‖ canonical JSON ), where the canonical JSON is the serde_json form of the resolved
//! [`StudyFile`] with
//! - the `study` table (name, description) and the `grid` removed: they name and group
//!   jobs but do not change what a job computes;
//! - in the canonical form of the cache keys ([`crate::cache::canonical`]): object keys
//!   sorted recursively, no whitespace; numbers as serde_json writes them (shortest
//!   round-trip form, `100.0` for a decimal field), absent optional fields as `null`.
//!
//! A job of a sampled grid axis ([`super::sample`]) adds its sample indices after the
//! canonical JSON: ‖ "\nsamples:" ‖ canonical JSON of `{ "<dotted path>": k, … }`
//! ([`job_id_sampled`]), so that two draws of the same value are two jobs; a job without
//! sampled axes hashes nothing more, and keeps its id.
//!
//! Everything else counts, `simulation.output_every` included (it changes the stored
//! force table). The same job always has the same id; any physics field that differs
//! gives a different id. The golden test in `tests/study.rs` freezes the default job's id:
//! changing the canonical form, a field or a default invalidates caches and results, so it
//! changes only with a model-version bump (`scripts/regen-golden`).

use super::config::StudyFile;
use crate::cache::canonical::canonical_json;

/// Number of hex digits of a job id.
pub const JOB_ID_HEX_DIGITS: usize = 16;

/// The job id of a resolved study (its grid is ignored).
pub fn job_id(file: &StudyFile) -> String {
    let mut hasher = id_hasher();
    hasher.update(canonical_parameters(file).as_bytes());
    id_of(&hasher)
}

/// The job id of a job of sampled axes: [`job_id`] with the sample indices `samples`
/// (dotted path, draw index) hashed after the parameters; [`job_id`] when there are none.
pub fn job_id_sampled(file: &StudyFile, samples: &[(String, usize)]) -> String {
    let mut hasher = id_hasher();
    hasher.update(canonical_parameters(file).as_bytes());
    add_samples(&mut hasher, samples);
    id_of(&hasher)
}

/// Hashes the sample indices after the canonical parameters (nothing when empty).
pub(crate) fn add_samples(hasher: &mut blake3::Hasher, samples: &[(String, usize)]) {
    if samples.is_empty() {
        return;
    }
    let map: serde_json::Map<String, serde_json::Value> = samples
        .iter()
        .map(|(p, k)| (p.clone(), serde_json::Value::from(*k)))
        .collect();
    hasher.update(b"\nsamples:");
    hasher.update(canonical_json(&serde_json::Value::Object(map)).as_bytes());
}

/// The hasher of [`job_id`] before the canonical parameters: it has taken the prefix and
/// the model version. BLAKE3 hashes a stream, so the canonical JSON may follow in pieces
/// (`super::combine` feeds it table by table).
pub(crate) fn id_hasher() -> blake3::Hasher {
    let mut hasher = blake3::Hasher::new();
    hasher.update(b"railimpact-job\n");
    hasher.update(crate::MODEL_VERSION.as_bytes());
    hasher.update(b"\n");
    hasher
}

/// The job id of a hasher that has taken the whole canonical JSON.
pub(crate) fn id_of(hasher: &blake3::Hasher) -> String {
    hasher.finalize().to_hex()[..JOB_ID_HEX_DIGITS].to_owned()
}

/// The member `"<table>":<canonical JSON of value>` of the canonical parameters, as it
/// appears between the braces of [`canonical_parameters`] (whose members are the tables
/// in sorted order, separated by commas).
pub(crate) fn canonical_table_member(table: &str, value: &serde_json::Value) -> String {
    let name = canonical_json(&serde_json::Value::String(table.to_owned()));
    format!("{name}:{}", canonical_json(value))
}

/// The canonical JSON that [`job_id`] hashes (readable: cache `key.json` files may show it).
pub fn canonical_parameters(file: &StudyFile) -> String {
    let mut value = serde_json::to_value(file).expect("a study serialises to JSON");
    if let Some(object) = value.as_object_mut() {
        object.remove("study");
        object.remove("grid");
    }
    canonical_json(&value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn name_description_and_grid_do_not_change_the_id() {
        let base = StudyFile::default();
        let mut other = base.clone();
        other.study.name = "another".into();
        other.study.description = "words".into();
        other.grid.insert(
            "speed_kmh".into(),
            toml::Value::Array(vec![toml::Value::Float(80.0)]),
        );
        assert_eq!(job_id(&base), job_id(&other));
        assert_eq!(job_id(&base).len(), JOB_ID_HEX_DIGITS);
        assert!(job_id(&base).chars().all(|c| c.is_ascii_hexdigit()));
    }

    #[test]
    fn sample_index_changes_the_id_only_when_there_is_one() {
        let base = StudyFile::default();
        assert_eq!(job_id_sampled(&base, &[]), job_id(&base));
        let a = job_id_sampled(&base, &[("vehicle.lateral_shift_mm".into(), 0)]);
        let b = job_id_sampled(&base, &[("vehicle.lateral_shift_mm".into(), 1)]);
        assert_ne!(a, job_id(&base));
        assert_ne!(a, b);
    }

    #[test]
    fn output_every_changes_the_id() {
        let base = StudyFile::default();
        let mut other = base.clone();
        other.simulation.output_every += 1;
        assert_ne!(job_id(&base), job_id(&other));
    }
}
