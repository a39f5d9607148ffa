//! Reading a study file: TOML text → raw value tree → schema check → [`StudyFile`].
//!
//! Order of the checks, so that every error names the file, the dotted field and a plain
//! reason:
//! 1. the file is read (a missing file is bad input, exit code 2);
//! 2. the text is parsed as TOML (syntax errors give line and column, and the key of
//!    that line when there is one);
//! 3. the raw tree is walked against the JSON Schema of [`StudyFile`] (unknown fields
//!    with the nearest valid name, wrong types, unknown enum values, ranges; see
//!    `walk.rs`), and the `[grid]` keys are resolved against the tables and each listed
//!    value checked against its field ([`super::grid`]); unquoted dotted grid keys
//!    (`track.bays = [..]`) are read as the quoted ones;
//! 4. serde turns the tree into the typed [`StudyFile`], every absent field defaulted.
//!
//! Consistency between fields is [`super::validate()`]'s job; it runs per job in
//! [`super::grid::expand`].

use std::path::{Path, PathBuf};

use super::config::StudyFile;
use super::{axes, schema, walk};
use crate::{Error, Result};

/// A parsed study file and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedStudy {
    /// The study file, as given.
    pub path: PathBuf,
    /// Its folder: relative paths inside the file resolve against it.
    pub dir: PathBuf,
    /// The typed study, every absent field defaulted (the grid as written).
    pub file: StudyFile,
    /// The file's value tree as written (no defaults filled in, grid keys as dotted paths);
    /// each job is this tree with its grid values written in.
    pub raw: toml::Value,
}

impl LoadedStudy {
    /// The file name used in error messages.
    pub fn origin(&self) -> String {
        self.path.display().to_string()
    }
}

/// Reads, parses and checks the study file at `path`.
pub fn load_study(path: &Path) -> Result<LoadedStudy> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(&origin, "", format!("cannot read the study file: {e}")))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut loaded = parse_study_str(&text, &origin, &dir)?;
    loaded.path = path.to_path_buf();
    Ok(loaded)
}

/// Parses study text; `origin` names it in errors, `dir` is where its relative paths point.
pub fn parse_study_str(text: &str, origin: &str, dir: &Path) -> Result<LoadedStudy> {
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| syntax_error(text, origin, &e))?;
    let mut raw = toml::Value::Table(table);
    axes::flatten_grid(&mut raw, origin)?;
    // The grid is checked key by key against the fields it sweeps, by `grid_axes`.
    let mut tables = raw.clone();
    tables
        .as_table_mut()
        .expect("a TOML document is a table")
        .remove("grid");
    let root = schema::study_schema_value();
    walk::Walker { root, origin }.check(root, &tables, "")?;
    axes::grid_axes(&raw, origin, dir)?;
    let file: StudyFile = raw
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| Error::input(origin, "", e.message().to_owned()))?;
    Ok(LoadedStudy {
        path: PathBuf::from(origin),
        dir: dir.to_path_buf(),
        file,
        raw,
    })
}

/// A TOML syntax error as an input error: "invalid TOML at line L, column C: message".
fn syntax_error(text: &str, origin: &str, e: &toml::de::Error) -> Error {
    let Some(span) = e.span() else {
        return Error::input(origin, "", format!("invalid TOML: {}", e.message()));
    };
    let before = &text[..span.start.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    let reason = format!(
        "invalid TOML at line {line}, column {column}: {}",
        e.message()
    );
    Error::input(origin, nearest_key(text, line), reason)
}

/// The dotted key of line `line` (1-based): the last table header above it and the key
/// that line assigns, as far as a line-by-line look can tell.
fn nearest_key(text: &str, line: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let clean = |s: &str| s.trim().trim_matches('"').trim().to_owned();
    let header = lines
        .iter()
        .take(line.saturating_sub(1))
        .rev()
        .find_map(|l| {
            let l = l.trim();
            let inner = l.strip_prefix('[')?.trim_start_matches('[');
            let end = inner.find(']')?;
            Some(clean(&inner[..end]))
        })
        .unwrap_or_default();
    let key = lines.get(line.wrapping_sub(1)).and_then(|l| {
        let (k, _) = l.split_once('=')?;
        let k = clean(k);
        let plain = !k.is_empty() && k.chars().all(|c| c.is_alphanumeric() || "_-.".contains(c));
        plain.then_some(k)
    });
    match key {
        Some(k) => walk::join(&header, &k),
        None => header,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_and_reason(text: &str) -> (String, String) {
        match parse_study_str(text, "s.toml", Path::new(".")) {
            Err(Error::Input {
                file,
                field,
                reason,
            }) => {
                assert_eq!(file, "s.toml");
                (field, reason)
            }
            other => panic!("expected an input error, got {other:?}"),
        }
    }

    #[test]
    fn an_empty_file_is_the_default_study() {
        let loaded = parse_study_str("", "s.toml", Path::new("/data")).unwrap();
        assert_eq!(loaded.file, StudyFile::default());
        assert_eq!(loaded.dir, Path::new("/data"));
    }

    #[test]
    fn syntax_errors_give_line_column_and_key() {
        let (field, reason) =
            field_and_reason("[track]\nbays = 140\npad_stiffness_kn_per_mm = = 60\n");
        assert_eq!(field, "track.pad_stiffness_kn_per_mm");
        assert!(
            reason.starts_with("invalid TOML at line 3, column 27:"),
            "{reason}"
        );
    }

    #[test]
    fn integers_are_accepted_for_decimal_fields() {
        let loaded =
            parse_study_str("[vehicle]\nspeed_kmh = 120", "s.toml", Path::new(".")).unwrap();
        assert_eq!(loaded.file.vehicle.speed_kmh, 120.0);
    }

    #[test]
    fn a_missing_file_is_bad_input_naming_it() {
        let err = load_study(Path::new("/nonexistent/study.toml")).unwrap_err();
        assert!(err.is_input());
        assert!(
            err.to_string().starts_with("/nonexistent/study.toml: "),
            "{err}"
        );
    }
}
