//! Row groups copied between Parquet files as they are encoded: consolidation appends a
//! job's column chunks (compressed pages, statistics, page indexes) from its part, or
//! from the previous table, to the new table without decoding or encoding them again.
//!
//! A part is written with the same writer properties and the same Parquet schema as the
//! table, one row group per job ([`super::parquet_io`]), so its chunks hold the job's rows
//! encoded as the table's own would be (codec, encodings, statistics): copying them does
//! what decoding and encoding again did, without its cost (zstd and the dictionary
//! attempts were most of a consolidation's time; the pages may split the rows elsewhere,
//! the values are the same). A
//! source whose Parquet schema differs from the table's is refused before anything is
//! copied ([`Encoded::check_schema`]), like a part that cannot be read.

use std::fs::{self, File};
use std::path::{Path, PathBuf};

use arrow_schema::SchemaRef;
use parquet::arrow::ArrowWriter;
use parquet::column::writer::ColumnCloseResult;
use parquet::file::metadata::{PageIndexPolicy, ParquetMetaData, ParquetMetaDataReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::SchemaDescriptor;

use super::parquet_io::{create_temp, properties, seal, Pending};
use crate::{Error, Result};

fn err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Store(format!("{}: {e}", path.display()))
}

/// An open Parquet file with its footer and page indexes, whose row groups can be copied.
pub struct Encoded {
    file: File,
    path: PathBuf,
    meta: ParquetMetaData,
}

impl Encoded {
    /// Opens `path` and reads its footer and page indexes (if any): fails for a missing,
    /// truncated or foreign file.
    pub fn open(path: &Path) -> Result<Self> {
        let file = File::open(path).map_err(|e| Error::io(path, e))?;
        let meta = ParquetMetaDataReader::new()
            .with_page_index_policy(PageIndexPolicy::Optional)
            .parse_and_finish(&file)
            .map_err(|e| err(path, e))?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            meta,
        })
    }

    pub fn metadata(&self) -> &ParquetMetaData {
        &self.meta
    }

    /// Rows of the row groups `groups`.
    pub fn rows(&self, groups: &[usize]) -> u64 {
        groups
            .iter()
            .map(|&g| self.meta.row_group(g).num_rows().max(0) as u64)
            .sum()
    }

    /// All row groups, in order.
    pub fn all_row_groups(&self) -> Vec<usize> {
        (0..self.meta.num_row_groups()).collect()
    }

    /// Err unless the file's Parquet schema is `expected` ([`parquet_schema`]: column
    /// paths, physical and logical types, repetition), and every column chunk lies within
    /// the file (a part cut short after its footer was read is not copied).
    pub fn check_schema(&self, expected: &SchemaDescriptor) -> Result<()> {
        let actual = self.meta.file_metadata().schema_descr();
        if actual.root_schema() != expected.root_schema() {
            return Err(err(
                &self.path,
                "its Parquet schema is not the table's (written by another version?)",
            ));
        }
        let len = self
            .file
            .metadata()
            .map_err(|e| Error::io(&self.path, e))?
            .len();
        for rg in self.meta.row_groups() {
            for c in rg.columns() {
                let start = c.dictionary_page_offset().unwrap_or(c.data_page_offset());
                let end = start.checked_add(c.compressed_size());
                let inside = start >= 0 && end.is_some_and(|end| end >= start && end as u64 <= len);
                if !inside {
                    return Err(err(&self.path, "a column chunk lies beyond the file's end"));
                }
            }
        }
        Ok(())
    }
}

/// The Parquet schema a table of Arrow schema `schema` is written with (what
/// [`Encoded::check_schema`] compares with; computed once per table, not per part).
pub fn parquet_schema(schema: &SchemaRef) -> Result<SchemaDescriptor> {
    parquet::arrow::ArrowSchemaConverter::new()
        .convert(schema)
        .map_err(|e| Error::Store(format!("the Parquet schema of a table: {e}")))
}

/// A Parquet table written to a temporary name beside its final path from row groups
/// copied out of other files ([`CopyWriter::copy`]); the footer carries the Arrow schema
/// as [`super::parquet_io::StreamWriter`] writes it. Dropped without
/// [`CopyWriter::finish`], it removes its temporary file.
pub struct CopyWriter {
    writer: Option<SerializedFileWriter<File>>,
    tmp: PathBuf,
    path: PathBuf,
}

impl CopyWriter {
    /// Starts writing `path` (final name) with `schema`.
    pub fn create(path: &Path, schema: SchemaRef) -> Result<Self> {
        let (file, tmp) = create_temp(path)?;
        let made = ArrowWriter::try_new(file, schema, Some(properties()))
            .and_then(ArrowWriter::into_serialized_writer);
        match made {
            Ok((writer, _)) => Ok(Self {
                writer: Some(writer),
                tmp,
                path: path.to_path_buf(),
            }),
            Err(e) => {
                let _ = fs::remove_file(&tmp);
                Err(err(path, e))
            }
        }
    }

    /// Appends the row groups `groups` of `src` (checked with [`Encoded::check_schema`])
    /// as they are, each with its statistics and page indexes; the rows appended.
    pub fn copy(&mut self, src: &Encoded, groups: &[usize]) -> Result<u64> {
        let path = self.path.clone();
        let writer = self.writer.as_mut().expect("writer is open until finish");
        let index = src.meta.page_index();
        for &g in groups {
            let rg = src.meta.row_group(g);
            let mut out = writer.next_row_group().map_err(|e| err(&path, e))?;
            for (c, column) in rg.columns().iter().enumerate() {
                let close = ColumnCloseResult {
                    bytes_written: column.compressed_size().max(0) as u64,
                    rows_written: rg.num_rows().max(0) as u64,
                    metadata: column.clone(),
                    bloom_filter: None,
                    column_index: index.and_then(|i| i.column_index(g, c)).cloned(),
                    offset_index: index.and_then(|i| i.offset_index(g, c)).cloned(),
                };
                out.append_column(&src.file, close)
                    .map_err(|e| err(&src.path, e))?;
            }
            out.close().map_err(|e| err(&path, e))?;
        }
        crate::fault::point("parquet.write").map_err(|e| Error::io(&path, e))?;
        Ok(src.rows(groups))
    }

    /// Writes the footer and fsyncs; the file becomes visible on [`Pending::commit`].
    pub fn finish(mut self) -> Result<Pending> {
        let writer = self.writer.take().expect("writer is open until finish");
        seal(std::mem::take(&mut self.tmp), &self.path, || {
            writer.into_inner()
        })
    }
}

impl Drop for CopyWriter {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::parquet_io::{read, write_file};
    use arrow_array::{Float64Array, RecordBatch, StringArray};
    use arrow_schema::{DataType, Field, Schema};
    use std::sync::Arc;

    fn schema() -> SchemaRef {
        let unit: std::collections::HashMap<String, String> =
            [("unit".to_string(), "N".to_string())]
                .into_iter()
                .collect();
        Arc::new(Schema::new(vec![
            Field::new("job_id", DataType::Utf8, false),
            Field::new("force_n", DataType::Float64, true).with_metadata(unit),
        ]))
    }

    /// Job `k`'s rows: `n` values, some null.
    fn batch(k: usize, n: usize) -> RecordBatch {
        let id = format!("job{k}");
        let f: Float64Array = (0..n)
            .map(|i| (i % 7 != 3).then_some(1e5 * k as f64 + (i as f64 * 0.37).sin()))
            .collect();
        RecordBatch::try_new(
            schema(),
            vec![
                Arc::new(StringArray::from(vec![id.as_str(); n])),
                Arc::new(f),
            ],
        )
        .unwrap()
    }

    #[test]
    fn copied_row_groups_read_back_as_written_with_their_schema_and_page_index() {
        let dir = tempfile::tempdir().unwrap();
        let (src_path, out) = (
            dir.path().join("src.parquet"),
            dir.path().join("out.parquet"),
        );
        let batches = [batch(0, 3000), batch(1, 5), batch(2, 40_000)];
        write_file(&src_path, schema(), &batches).unwrap();
        let src = Encoded::open(&src_path).unwrap();
        src.check_schema(&parquet_schema(&schema()).unwrap())
            .unwrap();
        let mut w = CopyWriter::create(&out, schema()).unwrap();
        assert_eq!(w.copy(&src, &[2, 0]).unwrap(), 43_000);
        assert_eq!(w.copy(&src, &[]).unwrap(), 0);
        w.finish().unwrap().commit().unwrap();

        // Decoded: the copied jobs, in the copied order, values and nulls as written.
        let back = read(&out, None, &schema()).unwrap();
        let expected = values(&[batches[2].clone(), batches[0].clone()]);
        assert_eq!(values(&back), expected);
        // The Arrow schema (field metadata) travels in the footer as StreamWriter writes it.
        let copied = Encoded::open(&out).unwrap();
        let kv = |e: &Encoded| e.metadata().file_metadata().key_value_metadata().cloned();
        assert_eq!(kv(&copied), kv(&src));
        assert_eq!(copied.metadata().num_row_groups(), 2);
        // Page indexes are kept: every chunk has its offset index, at offsets of the new file.
        let required = ParquetMetaDataReader::new()
            .with_page_index_policy(PageIndexPolicy::Required)
            .parse_and_finish(&File::open(&out).unwrap())
            .unwrap();
        let index = required.page_index().expect("page index");
        for g in 0..2 {
            for c in 0..2 {
                let oi = index.offset_index(g, c).expect("offset index");
                let chunk = required.row_group(g).column(c);
                let start = chunk
                    .dictionary_page_offset()
                    .unwrap_or(chunk.data_page_offset());
                let first = oi.page_locations()[0].offset;
                assert!(first >= start && first < start + chunk.compressed_size());
            }
        }
    }

    /// (job id, force) of every row, in order.
    fn values(batches: &[RecordBatch]) -> Vec<(String, Option<f64>)> {
        batches
            .iter()
            .flat_map(|b| {
                let ids = b.column(0).as_any().downcast_ref::<StringArray>().unwrap();
                let f = b.column(1).as_any().downcast_ref::<Float64Array>().unwrap();
                (0..b.num_rows())
                    .map(|i| {
                        let v = (!arrow_array::Array::is_null(f, i)).then(|| f.value(i));
                        (ids.value(i).to_string(), v)
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    #[test]
    fn a_file_of_another_schema_is_refused_and_the_writer_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("other.parquet");
        let other = Arc::new(Schema::new(vec![Field::new(
            "job_id",
            DataType::Utf8,
            false,
        )]));
        let b = RecordBatch::try_new(other.clone(), vec![Arc::new(StringArray::from(vec!["a"]))])
            .unwrap();
        write_file(&path, other, &[b]).unwrap();
        let e = Encoded::open(&path).unwrap();
        let why = e
            .check_schema(&parquet_schema(&schema()).unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            why.contains("other.parquet") && why.contains("schema"),
            "{why}"
        );
        // A table whose copy fails is not left behind under any name.
        let out = dir.path().join("out.parquet");
        let mut w = CopyWriter::create(&out, schema()).unwrap();
        assert!(w.copy(&e, &[0]).is_err());
        drop(w);
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("other.parquet")]);
        // A missing or foreign file has no footer.
        assert!(Encoded::open(&dir.path().join("missing.parquet")).is_err());
        std::fs::write(dir.path().join("junk.parquet"), b"PAR1 not a footer").unwrap();
        assert!(Encoded::open(&dir.path().join("junk.parquet")).is_err());
    }
}
