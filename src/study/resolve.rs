//! The resolved study: every default written out, as TOML; and the resolution of the
//! relative paths inside a study file (relative to the study file's folder).
//!
//! `parse_study_str(&resolved_toml(x), …).file == x` for every valid study `x` (floats are
//! written in their shortest round-trip form), so `results/<name>/study.resolved.toml`
//! reproduces the run.

use std::path::{Path, PathBuf};

use super::config::StudyFile;

/// The study as TOML with every field written out (absent optional paths stay absent).
pub fn resolved_toml(file: &StudyFile) -> String {
    let body = toml::to_string(file).expect("a study serialises to TOML");
    format!(
        "# Resolved study: every default written out (railimpact {}).\n\n{body}",
        crate::MODEL_VERSION
    )
}

/// `p` as seen from the study file's folder `dir`: absolute paths unchanged.
pub fn resolve_path(dir: &Path, p: &str) -> PathBuf {
    let p = Path::new(p);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        dir.join(p)
    }
}

/// The path fields of a study file (dotted): always a file when set.
pub const PATH_FIELDS: [&str; 4] = [
    "track.section_table",
    "crossing.table",
    "crossing.file",
    "vehicle.wheel_outline",
];

/// Fields that hold a built-in name or a file: (dotted path, is it a built-in name?).
/// Tells whether a value of a name-or-path field is a built-in name.
pub type IsBuiltin = fn(&str) -> bool;

pub const NAME_OR_PATH_FIELDS: [(&str, IsBuiltin); 4] = [
    ("vehicle.wheel_profile", is_builtin_profile),
    ("crossing.rail_profile", is_builtin_profile),
    ("crossing.design_wheel_profile", is_builtin_profile),
    ("noise.roughness", is_builtin_roughness),
];

/// The names of the built-in profiles (case-insensitive; `crate::geometry::builtin` makes
/// each of them): the S1002 wheel and the 60E1 rail, also called UIC60.
pub const BUILTIN_PROFILES: [&str; 3] = ["S1002", "60E1", "UIC60"];

fn is_builtin_profile(s: &str) -> bool {
    BUILTIN_PROFILES
        .iter()
        .any(|n| n.eq_ignore_ascii_case(s.trim()))
}

fn is_builtin_roughness(s: &str) -> bool {
    s.eq_ignore_ascii_case(super::noise::ISO3095)
}

/// Whether the value of the dotted field `key` is a path to resolve.
pub fn is_path_value(key: &str, value: &str) -> bool {
    PATH_FIELDS.contains(&key)
        || NAME_OR_PATH_FIELDS
            .iter()
            .any(|(k, builtin)| *k == key && !builtin(value))
}

/// A copy of `file` with its path fields ([`PATH_FIELDS`], and the [`NAME_OR_PATH_FIELDS`]
/// that name a file) resolved against `dir`, e.g. to save the resolved study away from the
/// study's folder. Job ids are computed on the paths as written, so that a study folder
/// can move.
pub fn with_resolved_paths(file: &StudyFile, dir: &Path) -> StudyFile {
    let mut out = file.clone();
    for p in [
        &mut out.track.section_table,
        &mut out.crossing.table,
        &mut out.crossing.file,
        &mut out.vehicle.wheel_outline,
    ]
    .into_iter()
    .flatten()
    {
        *p = resolve_path(dir, p).display().to_string();
    }
    for (key, p) in [
        ("vehicle.wheel_profile", &mut out.vehicle.wheel_profile),
        ("crossing.rail_profile", &mut out.crossing.rail_profile),
        (
            "crossing.design_wheel_profile",
            &mut out.crossing.design_wheel_profile,
        ),
        ("noise.roughness", &mut out.noise.roughness),
    ] {
        if is_path_value(key, p) {
            *p = resolve_path(dir, p).display().to_string();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_join_the_study_folder() {
        assert_eq!(
            resolve_path(Path::new("studies"), "geom.csv"),
            Path::new("studies/geom.csv")
        );
        assert_eq!(
            resolve_path(Path::new("studies"), "/data/g.csv"),
            Path::new("/data/g.csv")
        );
        let mut f = StudyFile::default();
        f.crossing.table = Some("g.csv".into());
        let r = with_resolved_paths(&f, Path::new("/s"));
        assert_eq!(r.crossing.table.as_deref(), Some("/s/g.csv"));
        assert_eq!(r.track.section_table, None);
        assert_eq!(r.vehicle.wheel_profile, "S1002"); // a built-in name stays
        assert_eq!(r.noise.roughness, "iso3095");
        f.vehicle.wheel_profile = "w.prw".into();
        f.noise.roughness = "r.csv".into();
        let r = with_resolved_paths(&f, Path::new("/s"));
        assert_eq!(r.vehicle.wheel_profile, "/s/w.prw");
        assert_eq!(r.noise.roughness, "/s/r.csv");
    }
}
