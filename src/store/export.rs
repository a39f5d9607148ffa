//! A small column-table writer for the subcommands' outputs (`track receptance`,
//! `trajectory`, `wheel modes`, ...): named float64 or utf8 columns, written as Parquet or
//! CSV by the file extension, or as CSV to any stream (stdout).
//!
//! CSV: a header line, `,` separators, `\n` line ends; floats in Rust's shortest
//! round-trip form (`{}`: parsing the text gives back the same `f64`; non-finite values as
//! `NaN`, `inf`, `-inf`); text quoted (RFC 4180) only when it holds `,`, `"` or a line
//! break. Files are written atomically (temporary name, fsync, rename).

use std::io::Write;
use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};

use super::parquet_io::write_file;
use crate::io::atomic::write_atomic;
use crate::{Error, Result};

/// One column of values.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    F64(Vec<f64>),
    Utf8(Vec<String>),
}

impl Column {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::Utf8(v) => v.len(),
        }
    }
    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

fn rows_of(columns: &[(&str, Column)]) -> Result<usize> {
    let n = columns.first().map_or(0, |(_, c)| c.len());
    match columns.iter().find(|(_, c)| c.len() != n) {
        Some((name, c)) => Err(Error::Store(format!(
            "column {name} has {} values but column {} has {n}",
            c.len(),
            columns[0].0
        ))),
        None => Ok(n),
    }
}

fn csv_text(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

/// Writes `columns` as CSV to `w` (see the module docs). Equal lengths are required.
pub fn write_csv(w: impl Write, columns: &[(&str, Column)]) -> Result<()> {
    csv_to(w, columns, Path::new("<csv output>"))
}

fn csv_to(mut w: impl Write, columns: &[(&str, Column)], target: &Path) -> Result<()> {
    let n = rows_of(columns)?;
    let io = |e| Error::io(target, e);
    let header: Vec<_> = columns.iter().map(|(name, _)| csv_text(name)).collect();
    writeln!(w, "{}", header.join(",")).map_err(io)?;
    let mut line = String::new();
    for i in 0..n {
        line.clear();
        for (k, (_, c)) in columns.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            match c {
                Column::F64(v) => line.push_str(&v[i].to_string()),
                Column::Utf8(v) => line.push_str(&csv_text(&v[i])),
            }
        }
        line.push('\n');
        w.write_all(line.as_bytes()).map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Writes `columns` to `path` as Parquet (`.parquet`) or CSV (`.csv`), atomically. Any
/// other extension is an input error naming the path.
pub fn write_table(path: &Path, columns: &[(&str, Column)]) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("csv") => write_atomic(path, |f| {
            let mut buf = std::io::BufWriter::new(f);
            csv_to(&mut buf, columns, path)?;
            buf.into_inner()
                .map_err(|e| Error::io(path, e.into_error()))
        }),
        Some("parquet") => {
            rows_of(columns)?;
            let fields: Vec<Field> = columns
                .iter()
                .map(|(name, c)| {
                    let t = if matches!(c, Column::F64(_)) {
                        DataType::Float64
                    } else {
                        DataType::Utf8
                    };
                    Field::new(*name, t, false)
                })
                .collect();
            let arrays: Vec<ArrayRef> = columns
                .iter()
                .map(|(_, c)| -> ArrayRef {
                    match c {
                        Column::F64(v) => Arc::new(Float64Array::from(v.clone())),
                        Column::Utf8(v) => Arc::new(StringArray::from_iter_values(v)),
                    }
                })
                .collect();
            let schema = Arc::new(Schema::new(fields));
            let batch = RecordBatch::try_new(schema.clone(), arrays)
                .map_err(|e| Error::Store(e.to_string()))?;
            write_file(path, schema, &[batch])
        }
        _ => Err(Error::input(
            path.display().to_string(),
            "--out",
            "unknown table format: the file name must end in .parquet or .csv",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cols() -> Vec<(&'static str, Column)> {
        vec![
            ("x_m", Column::F64(vec![0.1, 1e-7, -2.5e300, f64::NAN])),
            (
                "label",
                Column::Utf8(vec![
                    "a".into(),
                    "b,c".into(),
                    "say \"hi\"".into(),
                    String::new(),
                ]),
            ),
        ]
    }

    #[test]
    fn csv_floats_round_trip_exactly_and_text_is_quoted() {
        let mut out = Vec::new();
        write_csv(&mut out, &cols()).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "x_m,label");
        assert_eq!(lines[2], "0.0000001,\"b,c\"");
        assert_eq!(
            lines[3].split(',').next().unwrap().parse::<f64>().unwrap(),
            -2.5e300
        );
        assert_eq!(lines[4], "NaN,");
        let x = 0.1 + 0.2;
        let mut out = Vec::new();
        write_csv(&mut out, &[("v", Column::F64(vec![x]))]).unwrap();
        let back: f64 = String::from_utf8(out)
            .unwrap()
            .lines()
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(back.to_bits(), x.to_bits());
    }

    #[test]
    fn unequal_columns_and_unknown_extensions_are_errors() {
        let bad = [("a", Column::F64(vec![1.0])), ("b", Column::F64(vec![]))];
        assert!(write_csv(Vec::new(), &bad).is_err());
        let dir = tempfile::tempdir().unwrap();
        let e = write_table(&dir.path().join("out.txt"), &cols()).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("out.txt"), "{e}");
    }

    #[test]
    fn parquet_and_csv_files_are_written() {
        let dir = tempfile::tempdir().unwrap();
        write_table(&dir.path().join("t.csv"), &cols()).unwrap();
        write_table(&dir.path().join("t.parquet"), &cols()).unwrap();
        let text = std::fs::read_to_string(dir.path().join("t.csv")).unwrap();
        assert!(text.starts_with("x_m,label\n0.1,a\n"));
        let b = super::super::parquet_io::open(&dir.path().join("t.parquet")).unwrap();
        assert_eq!(b.metadata().file_metadata().num_rows(), 4);
    }
}
