//! A wheel cross-section read from a file: a closed polygon (r, z) in metres, CSV with the
//! columns `r_m, z_m` (any order; `#` comments). Coordinates as in [`super::geometry`]:
//! z = 0 on the tread centre line, where the outline's outermost crossing of z = 0 is the
//! nominal contact. The polygon is checked (at least 3 vertices, r > 0, no repeated vertex,
//! no crossing edges, non-zero area) and oriented counter-clockwise. Errors name the file,
//! the line and the column.

use std::path::Path;

use super::section::signed_area;
use crate::io::csv::{self, Column, Spec};
use crate::{Error, Result};

/// The columns of an outline file ([`Outline::new`] counts the vertices).
const OUTLINE_SPEC: Spec = Spec::new(&[Column::required("r_m"), Column::required("z_m")], 1);

/// A cross-section read from a file: a closed polygon in the r–z plane.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    /// Vertices (r, z) in metres, counter-clockwise, not repeating the first.
    pub points: Vec<[f64; 2]>,
    /// The file it came from (for messages).
    pub source: String,
}

impl Outline {
    /// Reads a CSV file with a header naming the columns `r_m` and `z_m` (any order),
    /// then one vertex per row; blank lines and `#` comment lines are skipped
    /// ([`crate::io::csv`]). `origin_file` (the study file) is named when the file cannot
    /// be read at all.
    pub fn from_csv(path: &Path, origin_file: &str) -> Result<Self> {
        Self::from_table(csv::read(
            path,
            origin_file,
            "vehicle.wheel_outline",
            &OUTLINE_SPEC,
        )?)
    }

    /// Parses CSV text; `file` names it in errors (with line and column).
    pub fn parse_csv(text: &str, file: &str) -> Result<Self> {
        Self::from_table(csv::parse(text, file, &OUTLINE_SPEC)?)
    }

    fn from_table(t: csv::Table) -> Result<Self> {
        let (r, z) = (t.values("r_m")?, t.values("z_m")?);
        if let Some(i) = r.iter().position(|&r| r <= 0.0) {
            return Err(t.error(
                i,
                "r_m",
                format!(
                    "r_m = {} must be positive (the section lies off the axle axis)",
                    r[i]
                ),
            ));
        }
        let mut pts: Vec<[f64; 2]> = r.iter().zip(&z).map(|(&r, &z)| [r, z]).collect();
        let mut lines = t.lines().to_vec();
        if pts.len() > 1 && pts[0] == pts[pts.len() - 1] {
            pts.pop();
            lines.pop();
        }
        Self::new(pts, t.file(), &lines)
    }

    /// Checks a polygon (at least 3 vertices, no repeated vertex, no crossing edges,
    /// non-zero area) and orients it counter-clockwise. `lines[i]` is the file line of
    /// vertex i (for messages; may be empty).
    pub fn new(mut points: Vec<[f64; 2]>, file: &str, lines: &[usize]) -> Result<Self> {
        let at = |i: usize| {
            lines
                .get(i)
                .map_or(format!("vertex {}", i + 1), |l| format!("line {l}"))
        };
        let n = points.len();
        if n < 3 {
            return Err(Error::input(
                file,
                "rows",
                format!("a closed polygon needs at least 3 vertices, found {n}"),
            ));
        }
        let scale = points.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..n {
            let (a, b) = (points[i], points[(i + 1) % n]);
            if (a[0] - b[0]).hypot(a[1] - b[1]) <= 1e-9 * scale {
                return Err(Error::input(
                    file,
                    at((i + 1) % n),
                    "repeats the previous vertex",
                ));
            }
        }
        for i in 0..n {
            for j in i + 1..n {
                if j == i + 1 || (i == 0 && j == n - 1) {
                    continue;
                }
                let (a, b) = (points[i], points[(i + 1) % n]);
                let (c, d) = (points[j], points[(j + 1) % n]);
                if segments_cross(a, b, c, d) {
                    return Err(Error::input(
                        file,
                        at(j),
                        format!("the edge from here crosses the edge starting at {}: the outline must not intersect itself", at(i)),
                    ));
                }
            }
        }
        let area = signed_area(&points);
        if area.abs() <= 1e-12 * scale * scale {
            return Err(Error::input(file, "rows", "the outline encloses no area"));
        }
        if area < 0.0 {
            points.reverse();
        }
        Ok(Self {
            points,
            source: file.to_string(),
        })
    }
}

/// Whether the closed segments ab and cd intersect (touching counts).
fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let o = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    let on = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_errors_name_file_line_and_column() {
        let e = Outline::parse_csv("r_m,z_m\n0.1,0\n0.2,x\n", "w.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "w.csv: line 3, column 2 (z_m): \"x\" is not a number"
        );
        let e = Outline::parse_csv("z_m,r_m\n0,0.1\n0,0.2\n1,0.2\n1,0.1\n0,0.2\n", "w.csv")
            .unwrap_err();
        assert!(e.to_string().contains("must not intersect itself"), "{e}");
        let e = Outline::parse_csv("r_m,z_m\n-0.1,0\n", "w.csv").unwrap_err();
        assert!(
            e.to_string().starts_with("w.csv: line 2, column 1 (r_m)"),
            "{e}"
        );
        let o = Outline::parse_csv(
            "# square\nz_m, r_m\n0,0.1\n0,0.2\n1,0.2\n1,0.1\n0,0.1\n",
            "w.csv",
        )
        .unwrap();
        assert_eq!(o.points.len(), 4);
        assert!(signed_area(&o.points) > 0.0);
    }
}
