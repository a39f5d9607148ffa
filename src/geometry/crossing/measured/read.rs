//! Reading a folder of cross-sections in the layout of the S&C benchmark UK crossing
//! ([`super`] docs, "Sources").

use std::path::Path;

use crate::geometry::profile::{load_profile_as, Profile, ProfileKind};
use crate::geometry::slices::SlicesProfile;
use crate::{Error, Result};

/// Reads a folder of cross-sections in the UK-crossing layout ([`super`] docs) as a slices
/// profile (one part per slice, positions in metres). `path` is the folder (then
/// `SectionPositionCrossing.txt` in it) or the `SectionPosition<Name>.txt` file itself.
/// Errors name the file and line.
pub fn load_section_folder(path: impl AsRef<Path>) -> Result<SlicesProfile> {
    let path = path.as_ref();
    let pos_file = if path.is_dir() {
        path.join("SectionPositionCrossing.txt")
    } else {
        path.to_path_buf()
    };
    let fname = pos_file.display().to_string();
    let stem = pos_file
        .file_name()
        .and_then(|s| s.to_str())
        .and_then(|s| s.strip_prefix("SectionPosition"))
        .and_then(|s| s.strip_suffix(".txt"))
        .filter(|s| !s.is_empty())
        .ok_or_else(|| {
            Error::input(
                &fname,
                "",
                "expected a file named SectionPosition<Name>.txt (or a folder holding SectionPositionCrossing.txt)",
            )
        })?
        .to_string();
    let dir = pos_file.parent().unwrap_or(Path::new("."));
    let text = std::fs::read_to_string(&pos_file).map_err(|e| Error::io(&pos_file, e))?;
    let mut slices: Vec<(f64, Profile)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.split(['%', '#']).next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        let t: Vec<&str> = l
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .collect();
        let parse = |k: usize, what: &str| -> Result<f64> {
            t.get(k)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    Error::input(
                        &fname,
                        format!("line {line}"),
                        format!(
                            "expected `index position_m`, {what} missing or not a number in `{l}`"
                        ),
                    )
                })
        };
        let idx = parse(0, "the index")?;
        let s = parse(1, "the position")?;
        if idx.fract() != 0.0 || idx < 0.0 {
            return Err(Error::input(
                &fname,
                format!("line {line}"),
                format!("the index must be a whole number, found {idx}"),
            ));
        }
        if let Some(&(prev, _)) = slices.last() {
            if s - prev < 1e-6 {
                return Err(Error::input(
                    &fname,
                    format!("line {line}"),
                    format!("positions must increase by at least 0.001 mm ({s} m after {prev} m)"),
                ));
            }
        }
        let p = dir.join(format!("{stem}_{}.txt", idx as u64));
        let prof = match load_profile_as(&p, ProfileKind::Rail) {
            Err(Error::Io { source, .. }) => {
                return Err(Error::input(
                    &fname,
                    format!("line {line}"),
                    format!("section file `{}`: {source}", p.display()),
                ))
            }
            other => other?,
        };
        slices.push((s, prof));
    }
    if slices.len() < 2 {
        return Err(Error::input(
            &fname,
            "",
            format!("at least two sections are needed, found {}", slices.len()),
        ));
    }
    let n = slices.len();
    Ok(SlicesProfile {
        slices,
        features: vec![vec![Some(0.0), Some(1e3)]; n],
        u_intpol: 1,
        spacing: 1e-4,
        source: fname,
    })
}
