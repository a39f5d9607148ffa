//! Parquet reading and writing shared by the store: one set of writer properties (zstd
//! level 3, parquet-rs defaults otherwise, no timestamps, so equal batches give equal
//! bytes), a streaming writer to a temporary file that is renamed only on
//! [`Pending::commit`], and readers that return whole row groups.

use std::fs::{self, File};
use std::path::{Path, PathBuf};

use arrow_array::RecordBatch;
use arrow_schema::SchemaRef;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::ParquetMetaData;
use parquet::file::properties::WriterProperties;

use crate::io::atomic::{sync_dir, temp_path};
use crate::{Error, Result};

fn err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Store(format!("{}: {e}", path.display()))
}

/// The writer properties of every table and part.
pub(crate) fn properties() -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::ZSTD(
            ZstdLevel::try_new(3).expect("zstd level 3 is valid"),
        ))
        .build()
}

/// `batch` with the canonical `schema` (field metadata, nullability), checking the types.
pub fn conform(batch: &RecordBatch, schema: &SchemaRef) -> Result<RecordBatch> {
    RecordBatch::try_new(schema.clone(), batch.columns().to_vec())
        .map_err(|e| Error::Store(format!("batch does not match the table schema: {e}")))
}

/// A Parquet file being written to a temporary name beside its final path. Dropped
/// without [`StreamWriter::finish`], it removes its temporary file.
pub struct StreamWriter {
    writer: Option<ArrowWriter<File>>,
    schema: SchemaRef,
    tmp: PathBuf,
    path: PathBuf,
}

impl StreamWriter {
    /// Starts writing `path` (final name) with `schema`.
    pub fn create(path: &Path, schema: SchemaRef) -> Result<Self> {
        let (file, tmp) = create_temp(path)?;
        let writer = match ArrowWriter::try_new(file, schema.clone(), Some(properties())) {
            Ok(w) => w,
            Err(e) => {
                let _ = fs::remove_file(&tmp);
                return Err(err(path, e));
            }
        };
        Ok(StreamWriter {
            writer: Some(writer),
            schema,
            tmp,
            path: path.to_path_buf(),
        })
    }

    fn inner(&mut self) -> &mut ArrowWriter<File> {
        self.writer.as_mut().expect("writer is open until finish")
    }

    /// Appends `batch` (conformed to the schema) to the current row group. Errors name
    /// the final path (the temporary one means nothing to a user).
    pub fn write(&mut self, batch: &RecordBatch) -> Result<()> {
        if batch.num_rows() == 0 {
            return Ok(());
        }
        let batch = conform(batch, &self.schema)?;
        let path = self.path.clone();
        self.inner().write(&batch).map_err(|e| err(&path, e))
    }

    /// Closes the current row group (no-op when it is empty).
    pub fn end_row_group(&mut self) -> Result<()> {
        let path = self.path.clone();
        self.inner().flush().map_err(|e| err(&path, e))?;
        crate::fault::point("parquet.write").map_err(|e| Error::io(&path, e))
    }

    /// Writes the footer and fsyncs; the file becomes visible on [`Pending::commit`].
    pub fn finish(mut self) -> Result<Pending> {
        let writer = self.writer.take().expect("writer is open until finish");
        seal(std::mem::take(&mut self.tmp), &self.path, || {
            writer.into_inner()
        })
    }
}

/// A fresh temporary file beside `path` (the final name, which errors name) for a writer.
pub(crate) fn create_temp(path: &Path) -> Result<(File, PathBuf)> {
    let tmp = temp_path(path);
    let file = File::options()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|e| Error::io(path, e))?;
    Ok((file, tmp))
}

/// Ends a writer's temporary file `tmp` for `path`: `close` writes the footer and hands
/// the file back, which is fsynced and becomes a [`Pending`] rename; on any error the
/// temporary file is removed.
pub(crate) fn seal(
    tmp: PathBuf,
    path: &Path,
    close: impl FnOnce() -> parquet::errors::Result<File>,
) -> Result<Pending> {
    let done = crate::fault::point("parquet.write")
        .map_err(|e| Error::io(path, e))
        .and_then(|()| close().map_err(|e| err(path, e)))
        .and_then(|file| file.sync_all().map_err(|e| Error::io(path, e)));
    if let Err(e) = done {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    Ok(Pending::new(tmp, path.to_path_buf()))
}

impl Drop for StreamWriter {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// A complete, fsynced temporary file waiting to be renamed to its final name. Dropped
/// without [`Pending::commit`], it removes the temporary file.
pub struct Pending {
    tmp: PathBuf,
    path: PathBuf,
    committed: bool,
}

impl Pending {
    /// The complete temporary file `tmp` that [`Pending::commit`] renames to `path`.
    pub(crate) fn new(tmp: PathBuf, path: PathBuf) -> Self {
        Pending {
            tmp,
            path,
            committed: false,
        }
    }

    /// Renames the temporary file over the final path (atomic). The caller fsyncs the
    /// folder (see [`sync_dir`]) once after its last commit.
    pub fn commit(mut self) -> Result<()> {
        fs::rename(&self.tmp, &self.path).map_err(|e| Error::io(&self.path, e))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// The bytes of a Parquet file of `batches` (conformed to `schema`), one row group per
/// batch (empty ones skipped): what [`write_file`] writes.
pub fn encode_file(schema: SchemaRef, batches: &[RecordBatch]) -> Result<Vec<u8>> {
    let here = Path::new("(in memory)");
    let mut w = ArrowWriter::try_new(Vec::new(), schema.clone(), Some(properties()))
        .map_err(|e| err(here, e))?;
    for b in batches.iter().filter(|b| b.num_rows() > 0) {
        w.write(&conform(b, &schema)?).map_err(|e| err(here, e))?;
        w.flush().map_err(|e| err(here, e))?;
    }
    w.into_inner().map_err(|e| err(here, e))
}

/// Writes `batches` into `path` atomically, one row group per batch (empty ones skipped).
pub fn write_file(path: &Path, schema: SchemaRef, batches: &[RecordBatch]) -> Result<()> {
    let mut w = StreamWriter::create(path, schema)?;
    for b in batches {
        w.write(b)?;
        w.end_row_group()?;
    }
    w.finish()?.commit()?;
    if let Some(parent) = path.parent() {
        sync_dir(parent);
    }
    Ok(())
}

/// Opens `path` and reads its footer: fails for a missing, truncated or foreign file.
pub fn open(path: &Path) -> Result<ParquetRecordBatchReaderBuilder<File>> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    open_file(file, path)
}

/// [`open`] on a file already opened (`path` names it in errors).
pub fn open_file(file: File, path: &Path) -> Result<ParquetRecordBatchReaderBuilder<File>> {
    ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| err(path, e))
}

/// The footer metadata of `path`.
pub fn metadata(path: &Path) -> Result<std::sync::Arc<ParquetMetaData>> {
    Ok(open(path)?.metadata().clone())
}

/// Reads the row groups `row_groups` of `path` (all when `None`) as one batch per call
/// of the reader (normally a single batch: the batch size is the number of rows read),
/// conformed to `schema`.
pub fn read(
    path: &Path,
    row_groups: Option<Vec<usize>>,
    schema: &SchemaRef,
) -> Result<Vec<RecordBatch>> {
    read_from(open(path)?, path, row_groups, schema)
}

/// A file's footer read once ([`open_meta`]), for reading its row groups many times
/// ([`read_with`]) without parsing the footer again.
pub type FileMeta = parquet::arrow::arrow_reader::ArrowReaderMetadata;

/// Opens `path` and reads its footer once.
pub fn open_meta(path: &Path) -> Result<FileMeta> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    FileMeta::load(&file, Default::default()).map_err(|e| err(path, e))
}

/// [`read`] with the footer `meta` of `path` read before ([`open_meta`]).
pub fn read_with(
    path: &Path,
    meta: &FileMeta,
    row_groups: Option<Vec<usize>>,
    schema: &SchemaRef,
) -> Result<Vec<RecordBatch>> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let builder = ParquetRecordBatchReaderBuilder::new_with_metadata(file, meta.clone());
    read_from(builder, path, row_groups, schema)
}

/// [`read`] from an opened file ([`open_file`]).
pub fn read_from(
    builder: ParquetRecordBatchReaderBuilder<File>,
    path: &Path,
    row_groups: Option<Vec<usize>>,
    schema: &SchemaRef,
) -> Result<Vec<RecordBatch>> {
    let meta = builder.metadata().clone();
    let selected: Vec<usize> = row_groups.unwrap_or_else(|| (0..meta.num_row_groups()).collect());
    let rows: i64 = selected.iter().map(|&i| meta.row_group(i).num_rows()).sum();
    let reader = builder
        .with_row_groups(selected)
        .with_batch_size(usize::try_from(rows).unwrap_or(1).max(1))
        .build()
        .map_err(|e| err(path, e))?;
    let mut out = Vec::new();
    for b in reader {
        out.push(conform(&b.map_err(|e| err(path, e))?, schema).map_err(|e| err(path, e))?);
    }
    Ok(out)
}

/// For a table written with one job per row group: the job id of each row group, from
/// the exact min = max statistics of its `job_id` column (column 0). Several consecutive
/// row groups may belong to one job (more than a row group's maximum rows).
pub fn row_group_jobs(path: &Path) -> Result<Vec<String>> {
    row_group_jobs_of(metadata(path)?.as_ref(), path)
}

/// [`row_group_jobs`] from a footer already read (`path` names it in errors).
pub fn row_group_jobs_of(meta: &ParquetMetaData, path: &Path) -> Result<Vec<String>> {
    (0..meta.num_row_groups())
        .map(|i| {
            let stats = meta.row_group(i).column(0).statistics();
            let exact = stats.filter(|s| s.min_is_exact() && s.max_is_exact());
            match exact.and_then(|s| Some((s.min_bytes_opt()?, s.max_bytes_opt()?))) {
                Some((min, max)) if min == max => {
                    String::from_utf8(min.to_vec()).map_err(|e| err(path, e))
                }
                _ => Err(err(
                    path,
                    format!(
                        "row group {i} does not hold exactly one job (not written by railimpact)"
                    ),
                )),
            }
        })
        .collect()
}
