//! A measured frequency response of the track: a table (CSV, or Parquet by the extension
//! `.parquet`) with the frequency `freq_hz` and either the complex value (`re…`, `im…`) or
//! the level `magnitude_db` (optionally `phase_deg`).
//!
//! The quantity is receptance α (m/N), mobility Y = jωα (m/(N·s)) or accelerance
//! A = −ω²α (m/(N·s²)). It is stated by the unit in the column names — `re_m_per_n` /
//! `im_m_per_n` (receptance, the columns `railimpact track receptance` writes),
//! `re_m_per_ns` / `im_m_per_ns` (mobility), `re_m_per_ns2` / `im_m_per_ns2` (accelerance) —
//! or, for plain `re`, `im` and `magnitude_db`, by the caller's [`Quantity`] (the command's
//! `--quantity`); a column's unit and a stated quantity that differ are an error.
//! `magnitude_db` is 20 lg(|H| / 1 SI unit of the quantity). When both the complex value
//! and `magnitude_db` are present, the complex value is used. Other columns are skipped.
//!
//! Checks, each an [`Error::Input`] naming the file and the column (and the line or row):
//! `freq_hz` present, positive and strictly increasing; every value finite (NaN refused);
//! a complex value both or neither of `re`, `im`; a response not zero (its log is used).

use std::path::Path;

use num_complex::Complex64 as C64;

use crate::io::csv::{self, Column, Spec};
use crate::{Error, Result};

/// Which frequency response a table holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Displacement per force, m/N.
    Receptance,
    /// Velocity per force, m/(N·s).
    Mobility,
    /// Acceleration per force, m/(N·s²).
    Accelerance,
}

impl Quantity {
    /// Parses `receptance`, `mobility` or `accelerance`.
    pub fn parse(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "receptance" => Some(Quantity::Receptance),
            "mobility" => Some(Quantity::Mobility),
            "accelerance" => Some(Quantity::Accelerance),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Quantity::Receptance => "receptance",
            Quantity::Mobility => "mobility",
            Quantity::Accelerance => "accelerance",
        }
    }

    /// SI unit as written in figures.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Receptance => "m/N",
            Quantity::Mobility => "m/(N·s)",
            Quantity::Accelerance => "m/(N·s²)",
        }
    }

    /// The quantity of receptance α at ω: α, jωα or −ω²α.
    pub fn from_receptance(self, alpha: C64, omega: f64) -> C64 {
        match self {
            Quantity::Receptance => alpha,
            Quantity::Mobility => C64::new(0.0, omega) * alpha,
            Quantity::Accelerance => -omega * omega * alpha,
        }
    }
}

/// Column names of the complex value: (re, im, quantity they state).
const COMPLEX: [(&str, &str, Option<Quantity>); 4] = [
    ("re", "im", None),
    ("re_m_per_n", "im_m_per_n", Some(Quantity::Receptance)),
    ("re_m_per_ns", "im_m_per_ns", Some(Quantity::Mobility)),
    ("re_m_per_ns2", "im_m_per_ns2", Some(Quantity::Accelerance)),
];

/// Every column name the reader knows.
const NAMES: [&str; 11] = [
    "freq_hz",
    "re",
    "im",
    "re_m_per_n",
    "im_m_per_n",
    "re_m_per_ns",
    "im_m_per_ns",
    "re_m_per_ns2",
    "im_m_per_ns2",
    "magnitude_db",
    "phase_deg",
];

/// A measured response, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// The file, as named in errors and reports.
    pub file: String,
    pub quantity: Quantity,
    /// Frequencies (Hz), positive and strictly increasing.
    pub freq_hz: Vec<f64>,
    /// Magnitude |H| in SI units of the quantity (positive).
    pub magnitude: Vec<f64>,
    /// Phase arg H (rad), when the file gives it.
    pub phase: Option<Vec<f64>>,
}

impl Measured {
    /// The points with `fmin ≤ f ≤ fmax`.
    pub fn within(&self, fmin: f64, fmax: f64) -> Measured {
        let keep: Vec<usize> = (0..self.freq_hz.len())
            .filter(|&i| self.freq_hz[i] >= fmin && self.freq_hz[i] <= fmax)
            .collect();
        let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        Measured {
            file: self.file.clone(),
            quantity: self.quantity,
            freq_hz: pick(&self.freq_hz),
            magnitude: pick(&self.magnitude),
            phase: self.phase.as_deref().map(pick),
        }
    }
}

/// Where a cell is, from its row and column name.
type Locate = Box<dyn Fn(usize, &str) -> String>;

/// The columns of a table, whatever its format: cells by known name (`None`: absent
/// column), and where a cell is for errors.
struct Cells {
    file: String,
    columns: Vec<(&'static str, Vec<Option<f64>>)>,
    /// `line L, column C (name)` or `row R, column name`.
    at: Locate,
}

impl Cells {
    fn get(&self, name: &str) -> Option<&[Option<f64>]> {
        self.columns
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, c)| c.as_slice())
    }

    fn err(&self, row: usize, name: &str, why: impl Into<String>) -> Error {
        Error::input(&self.file, (self.at)(row, name), why)
    }

    /// Every cell of `name` filled.
    fn values(&self, name: &str) -> Result<Vec<f64>> {
        let c = self.get(name).expect("column present");
        c.iter()
            .enumerate()
            .map(|(i, v)| v.ok_or_else(|| self.err(i, name, format!("{name} is empty"))))
            .collect()
    }
}

/// Reads and checks a measured response; `stated` is the quantity given by the caller
/// for plain columns (`None`: not stated).
pub fn read(path: &Path, stated: Option<Quantity>) -> Result<Measured> {
    let cells = if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
    {
        read_parquet(path)?
    } else {
        read_csv(path)?
    };
    interpret(&cells, stated)
}

fn read_csv(path: &Path) -> Result<Cells> {
    const COLUMNS: [Column; 11] = [
        Column::required("freq_hz"),
        Column::optional("re"),
        Column::optional("im"),
        Column::optional("re_m_per_n"),
        Column::optional("im_m_per_n"),
        Column::optional("re_m_per_ns"),
        Column::optional("im_m_per_ns"),
        Column::optional("re_m_per_ns2"),
        Column::optional("im_m_per_ns2"),
        Column::optional("magnitude_db"),
        Column::optional("phase_deg"),
    ];
    const SPEC: Spec = Spec::new(&COLUMNS, 2).other_columns_skipped();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(&file, "", format!("cannot read the measured response: {e}")))?;
    let t = csv::parse(&text, &file, &SPEC)?;
    let columns = NAMES
        .iter()
        .filter_map(|&n| t.column(n).map(|c| (n, c.to_vec())))
        .collect();
    let t2 = t.clone();
    Ok(Cells {
        file,
        columns,
        at: Box::new(move |row, name| t2.at(row, name)),
    })
}

fn read_parquet(path: &Path) -> Result<Cells> {
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float32Type, Float64Type};
    use arrow_schema::DataType;
    let file = path.display().to_string();
    let bad = |why: String| Error::input(&file, "", why);
    let f = std::fs::File::open(path)
        .map_err(|e| bad(format!("cannot read the measured response: {e}")))?;
    let builder = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .map_err(|e| bad(format!("not a Parquet file: {e}")))?;
    let reader = builder
        .build()
        .map_err(|e| bad(format!("not readable: {e}")))?;
    let mut columns: Vec<(&'static str, Vec<Option<f64>>)> = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| bad(format!("not readable: {e}")))?;
        let schema = batch.schema();
        for (k, field) in schema.fields().iter().enumerate() {
            let Some(&name) = NAMES.iter().find(|n| n.eq_ignore_ascii_case(field.name())) else {
                continue;
            };
            let a = batch.column(k);
            let vals: Vec<Option<f64>> = match a.data_type() {
                DataType::Float64 => a.as_primitive::<Float64Type>().iter().collect(),
                DataType::Float32 => a
                    .as_primitive::<Float32Type>()
                    .iter()
                    .map(|v| v.map(f64::from))
                    .collect(),
                t => {
                    return Err(Error::input(
                        &file,
                        format!("column {name}"),
                        format!("type {t}, expected float64"),
                    ))
                }
            };
            match columns.iter_mut().find(|(n, _)| *n == name) {
                Some((_, c)) => c.extend(vals),
                None => columns.push((name, vals)),
            }
        }
    }
    Ok(Cells {
        file,
        columns,
        at: Box::new(|row, name| format!("row {}, column {name}", row + 1)),
    })
}

fn interpret(c: &Cells, stated: Option<Quantity>) -> Result<Measured> {
    let file = &c.file;
    if c.get("freq_hz").is_none() {
        return Err(Error::input(
            file,
            "column freq_hz",
            "missing: a measured response needs freq_hz and either re, im (or re_m_per_n, \
             im_m_per_n, …) or magnitude_db",
        ));
    }
    // Every present cell finite (the CSV reader refuses NaN already; Parquet may hold it).
    for (name, col) in &c.columns {
        if let Some(i) = col.iter().position(|v| v.is_some_and(|v| !v.is_finite())) {
            return Err(c.err(
                i,
                name,
                format!("{} is not a finite number", col[i].unwrap()),
            ));
        }
    }
    let f = c.values("freq_hz")?;
    if f.len() < 2 {
        return Err(Error::input(
            file,
            "column freq_hz",
            format!("at least 2 frequencies needed, found {}", f.len()),
        ));
    }
    if let Some(i) = f.iter().position(|&v| v <= 0.0) {
        return Err(c.err(i, "freq_hz", format!("frequency {} Hz must be > 0", f[i])));
    }
    if let Some(i) = (1..f.len()).find(|&i| f[i] <= f[i - 1]) {
        return Err(c.err(
            i,
            "freq_hz",
            format!(
                "frequencies must increase strictly ({} Hz after {} Hz): sort the file",
                f[i],
                f[i - 1]
            ),
        ));
    }
    let mut complex = None;
    for (re, im, q) in COMPLEX {
        match (c.get(re).is_some(), c.get(im).is_some()) {
            (true, true) => {
                if complex.is_some() {
                    return Err(Error::input(
                        file,
                        format!("column {re}"),
                        "two complex values in one file: keep one pair of re, im columns",
                    ));
                }
                complex = Some((re, im, q));
            }
            (true, false) => {
                return Err(Error::input(
                    file,
                    format!("column {im}"),
                    format!("missing: column {re} needs {im}"),
                ))
            }
            (false, true) => {
                return Err(Error::input(
                    file,
                    format!("column {re}"),
                    format!("missing: column {im} needs {re}"),
                ))
            }
            (false, false) => {}
        }
    }
    let quantity_of = |column: &str, unit: Option<Quantity>| -> Result<Quantity> {
        match (unit, stated) {
            (Some(u), Some(s)) if u != s => Err(Error::input(
                file,
                format!("column {column}"),
                format!(
                    "holds a {} but the {} was stated (--quantity)",
                    u.name(),
                    s.name()
                ),
            )),
            (Some(u), _) => Ok(u),
            (None, Some(s)) => Ok(s),
            (None, None) => Err(Error::input(
                file,
                format!("column {column}"),
                "its unit is not stated: name the columns with their unit (re_m_per_n, \
                 re_m_per_ns, re_m_per_ns2) or give --quantity receptance|mobility|accelerance",
            )),
        }
    };
    let (quantity, magnitude, phase) = if let Some((re, im, unit)) = complex {
        let q = quantity_of(re, unit)?;
        let (a, b) = (c.values(re)?, c.values(im)?);
        let h: Vec<C64> = a.iter().zip(&b).map(|(&x, &y)| C64::new(x, y)).collect();
        if let Some(i) = h.iter().position(|v| v.norm() == 0.0) {
            return Err(c.err(i, re, "the response is zero here (its logarithm is fitted)"));
        }
        (
            q,
            h.iter().map(|v| v.norm()).collect(),
            Some(h.iter().map(|v| v.arg()).collect()),
        )
    } else if c.get("magnitude_db").is_some() {
        let q = quantity_of("magnitude_db", None)?;
        let db = c.values("magnitude_db")?;
        let phase = match c.get("phase_deg") {
            Some(_) => Some(
                c.values("phase_deg")?
                    .iter()
                    .map(|d| d.to_radians())
                    .collect(),
            ),
            None => None,
        };
        (q, db.iter().map(|d| 10f64.powf(d / 20.0)).collect(), phase)
    } else {
        return Err(Error::input(
            file,
            "column re, im or magnitude_db",
            "missing: a measured response needs either re, im (or re_m_per_n, im_m_per_n, …) \
             or magnitude_db",
        ));
    };
    Ok(Measured {
        file: file.clone(),
        quantity,
        freq_hz: f,
        magnitude,
        phase,
    })
}
