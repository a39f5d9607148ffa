//! Crash-safe file writes: a file is written to a temporary name in its own folder,
//! fsynced, renamed over the final name (atomic on POSIX file systems), and the folder is
//! fsynced so the rename itself survives a crash. A reader, or a process killed at any
//! moment, sees either the old complete file or the new complete file, never half of one.
//!
//! Temporary names are `.tmp~<host>~<pid>~<n>~<final name>`: hidden, unique per process
//! and call (several threads and several cluster nodes may write into one folder), and
//! recognisable, so leftovers of a killed process can be told apart from results.
//! A leftover is *stale* (safe to delete) when it was made on this host by a process that
//! no longer runs, or when it has not been modified for [`STALE_TEMP_AGE`] (other hosts,
//! or a reused pid): a live writer finishes a temporary file within seconds.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, SystemTime};

use crate::{Error, Result};

/// Age after which a temporary file of another host (or of a reused pid) is stale.
pub const STALE_TEMP_AGE: Duration = Duration::from_secs(3600);

const TEMP_PREFIX: &str = ".tmp~";

/// This host's name, with `~` and `/` replaced (it goes into file names).
pub(crate) fn host_name() -> &'static str {
    static HOST: OnceLock<String> = OnceLock::new();
    HOST.get_or_init(|| {
        let mut buf = [0u8; 256];
        // SAFETY: the buffer is valid for `buf.len()` bytes; gethostname NUL-terminates or
        // truncates within it, and we stop at the first NUL.
        let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len() - 1) };
        let end = buf.iter().position(|&b| b == 0).unwrap_or(0);
        let name = if rc == 0 {
            String::from_utf8_lossy(&buf[..end]).into_owned()
        } else {
            String::new()
        };
        let clean: String = name
            .chars()
            .map(|c| if c == '~' || c == '/' { '_' } else { c })
            .collect();
        if clean.is_empty() {
            "localhost".into()
        } else {
            clean
        }
    })
}

/// A fresh temporary path beside `path`.
pub fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(
        "{TEMP_PREFIX}{}~{}~{n}~{name}",
        host_name(),
        std::process::id()
    ))
}

/// True when `file_name` is one of our temporary names.
pub fn is_temp_name(file_name: &str) -> bool {
    file_name.starts_with(TEMP_PREFIX)
}

/// True when process `pid` exists on this host.
pub(crate) fn pid_alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks that the process exists and may be signalled.
    let rc = unsafe { libc::kill(pid, 0) };
    rc == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// True when the temporary file at `path` was left by a process that is gone (see the
/// module docs). Files that are not temporary names are never stale.
pub fn is_stale_temp(path: &Path) -> bool {
    let Some(name) = path.file_name().and_then(|s| s.to_str()) else {
        return false;
    };
    let Some(rest) = name.strip_prefix(TEMP_PREFIX) else {
        return false;
    };
    let mut parts = rest.splitn(4, '~');
    let (host, pid) = (
        parts.next(),
        parts.next().and_then(|p| p.parse::<i32>().ok()),
    );
    if let (Some(host), Some(pid)) = (host, pid) {
        if host == host_name() && !pid_alive(pid) {
            return true;
        }
    }
    let modified = fs::metadata(path)
        .and_then(|m| m.modified())
        .unwrap_or(SystemTime::now());
    modified
        .elapsed()
        .map(|age| age >= STALE_TEMP_AGE)
        .unwrap_or(false)
}

/// Removes the stale temporary files directly in `dir`; returns how many. A missing
/// folder has none.
pub fn remove_stale_temps(dir: &Path) -> Result<usize> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(Error::io(dir, e)),
    };
    let mut removed = 0;
    for entry in entries {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        if is_stale_temp(&path) && fs::remove_file(&path).is_ok() {
            removed += 1;
        }
    }
    Ok(removed)
}

/// Best-effort fsync of a folder, so renames and removals in it are durable.
pub fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Writes `path` atomically: `write` fills a fresh temporary file and hands it back, which
/// is then fsynced and renamed over `path`, and the folder fsynced. On any error the
/// temporary file is removed and `path` is untouched. The parent folder must exist.
pub fn write_atomic(path: &Path, write: impl FnOnce(File) -> Result<File>) -> Result<()> {
    replace_atomic(path, Some("atomic.write"), write)?;
    if let Some(parent) = path.parent() {
        sync_dir(if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        });
    }
    Ok(())
}

/// [`write_atomic`] without the folder's fsync (a caller writing several files fsyncs the
/// folder once), with the fault point `fault` (if any) between the write and the fsync.
pub fn replace_atomic(
    path: &Path,
    fault: Option<&str>,
    write: impl FnOnce(File) -> Result<File>,
) -> Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| Error::io(path, e))?;
        let file = write(file)?;
        if let Some(point) = fault {
            crate::fault::point(point).map_err(|e| Error::io(path, e))?;
        }
        file.sync_all().map_err(|e| Error::io(path, e))?;
        drop(file);
        fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Writes `text` to `path` atomically (used for `study.resolved.toml`), creating the
/// parent folder if needed.
pub fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    write_atomic(path, |mut f| {
        f.write_all(text.as_bytes())
            .map_err(|e| Error::io(path, e))?;
        Ok(f)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_text_atomic(&p, "one").unwrap();
        write_text_atomic(&p, "two").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn failed_write_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_text_atomic(&p, "old").unwrap();
        let r = write_atomic(&p, |_| Err(Error::Store("no".into())));
        assert!(r.is_err());
        assert_eq!(fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn temp_of_a_dead_local_process_is_stale_and_a_live_one_is_not() {
        let dir = tempfile::tempdir().unwrap();
        let live = temp_path(&dir.path().join("x.parquet"));
        fs::write(&live, b"partial").unwrap();
        assert!(is_temp_name(live.file_name().unwrap().to_str().unwrap()));
        assert!(!is_stale_temp(&live), "our own process is alive");
        // pid_max on Linux is at most 2^22, so this pid cannot exist.
        let dead = dir.path().join(format!(
            "{TEMP_PREFIX}{}~{}~0~x.parquet",
            host_name(),
            1 << 23
        ));
        fs::write(&dead, b"partial").unwrap();
        assert!(is_stale_temp(&dead));
        let other = dir
            .path()
            .join(format!("{TEMP_PREFIX}elsewhere~{}~0~x.parquet", 1 << 23));
        fs::write(&other, b"partial").unwrap();
        assert!(
            !is_stale_temp(&other),
            "another host's fresh temp may still be written"
        );
        assert_eq!(remove_stale_temps(dir.path()).unwrap(), 1);
        assert!(!dead.exists() && live.exists() && other.exists());
    }
}
