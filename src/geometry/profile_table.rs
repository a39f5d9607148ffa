//! Profiles from plain text tables of points (positional columns, any separator).
//!
//! **CSV** (`.csv`, this crate's exchange format): columns `y_mm, z_mm` in the internal
//! convention (y towards the field side, z **up**, wheel z from the tread datum), separated
//! by commas, semicolons or blanks; `#` starts a comment; one header line of column names
//! is allowed first; a comment `# kind = wheel` (or `rail`) states the kind (default rail).
//! Extra columns are ignored.
//!
//! **CONTACT 2-column table** (any other extension, e.g. the `.txt` cross-sections of the
//! S&C benchmark UK crossing): "a 2-column table with (y_i, z_i)-values" (CONTACT user
//! guide, "Supported formats") in CONTACT's canonical form, y towards the field side and
//! **z positive down**; `%` or `#` starts a comment; extra columns are ignored. The unit is
//! not in the file (CONTACT takes a scale factor from its input file): it is taken as
//! millimetres unless the summed chord length would then be below CONTACT's own lower
//! bound of 5 mm, in which case the values are metres.

use super::profile::{Profile, ProfileKind};
use super::text::strip_comment;
use crate::{Error, Result};

fn split(s: &str) -> Vec<&str> {
    s.split(|c: char| c == ',' || c == ';' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .collect()
}

/// First two columns of a data line as numbers.
fn two_numbers(s: &str) -> Option<(f64, f64)> {
    let t = split(s);
    if t.len() < 2 {
        return None;
    }
    let a = t[0].parse::<f64>().ok().filter(|v| v.is_finite())?;
    let b = t[1].parse::<f64>().ok().filter(|v| v.is_finite())?;
    Some((a, b))
}

/// Parses CSV text (`y_mm, z_mm`, internal convention); `kind` overrides the file's own.
pub(crate) fn parse_csv(text: &str, file: &str, kind: Option<ProfileKind>) -> Result<Profile> {
    let mut file_kind = None;
    let mut pts = Vec::new();
    let mut first_data = true;
    for (i, raw) in text.lines().enumerate() {
        let no = i + 1;
        if let Some(c) = raw.trim_start().strip_prefix('#') {
            if let Some((k, v)) = c.split_once('=') {
                if k.trim().eq_ignore_ascii_case("kind") {
                    file_kind = Some(match v.trim().to_ascii_lowercase().as_str() {
                        "rail" => ProfileKind::Rail,
                        "wheel" => ProfileKind::Wheel,
                        other => {
                            return Err(Error::input(
                                file,
                                format!("line {no}"),
                                format!("kind must be `rail` or `wheel`, found `{other}`"),
                            ))
                        }
                    });
                }
            }
            continue;
        }
        let s = strip_comment(raw, &['#']).trim();
        if s.is_empty() {
            continue;
        }
        match two_numbers(s) {
            Some((y, z)) => pts.push((y * 1e-3, z * 1e-3)),
            None if first_data && split(s).first().is_some_and(|t| t.parse::<f64>().is_err()) => {}
            None => {
                return Err(Error::input(
                    file,
                    format!("line {no}"),
                    format!("expected `y_mm, z_mm`, found `{s}`"),
                ))
            }
        }
        first_data = false;
    }
    let kind = kind.or(file_kind).unwrap_or(ProfileKind::Rail);
    Profile::new(pts, kind, file)
}

/// Parses a CONTACT 2-column table (z down, mm or m: module docs).
pub(crate) fn parse_contact_table(text: &str, file: &str, kind: ProfileKind) -> Result<Profile> {
    let mut pts = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let s = strip_comment(raw, &['%', '#']).trim();
        if s.is_empty() {
            continue;
        }
        match two_numbers(s) {
            Some(p) => pts.push(p),
            None => {
                return Err(Error::input(
                    file,
                    format!("line {}", i + 1),
                    format!("expected two numbers `y z`, found `{s}`"),
                ))
            }
        }
    }
    let chord: f64 = pts
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum();
    let to_m = if chord < 5.0 { 1.0 } else { 1e-3 };
    Profile::new(
        pts.into_iter()
            .map(|(y, z)| (y * to_m, -z * to_m))
            .collect(),
        kind,
        file,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_with_header_and_kind() {
        let p = parse_csv("# kind = wheel\ny_mm,z_mm\n-1, 2\n3;4 # c\n", "a.csv", None).unwrap();
        assert_eq!(p.kind, ProfileKind::Wheel);
        assert_eq!(p.points, vec![(-0.001, 0.002), (0.003, 0.004)]);
    }

    #[test]
    fn contact_table_units_and_sign() {
        let mm = parse_contact_table("0 0\n10 1\n", "a.txt", ProfileKind::Rail).unwrap();
        assert_eq!(mm.points[1], (0.010, -0.001));
        let m = parse_contact_table("0 0\n0.010 0.001\n", "b.txt", ProfileKind::Rail).unwrap();
        assert_eq!(m.points[1], (0.010, -0.001));
    }
}
