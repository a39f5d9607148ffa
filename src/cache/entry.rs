//! One entry on disk: `key.json` + `data.bin`, how they are written and how they are checked.
//!
//! `data.bin` = a [`DATA_HEADER_BYTES`]-byte header followed by the payload. Header fields,
//! little-endian:
//!
//! | bytes  | field                                          |
//! |--------|------------------------------------------------|
//! | 0..8   | magic `b"railimpc"`                            |
//! | 8..12  | cache format version (u32)                     |
//! | 12..16 | producing stage's format version (u32)         |
//! | 16..24 | payload length in bytes (u64)                  |
//! | 24..56 | blake3 of the payload (32 bytes)               |
//!
//! An entry is valid only if every check in [`check_entry`] passes; any failure gives the
//! reason as text and the entry is treated as corrupt.

use std::fs::{self, File};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::canonical::{canonical_json, canonical_member};
use super::key::{key_hash, CacheKey};
use super::CACHE_FORMAT_VERSION;
use crate::{Error, Result};

/// Size of the `data.bin` header in bytes.
pub const DATA_HEADER_BYTES: usize = 56;
const MAGIC: [u8; 8] = *b"railimpc";

/// File names inside an entry folder.
pub(crate) const KEY_FILE: &str = "key.json";
pub(crate) const DATA_FILE: &str = "data.bin";
/// Name prefixes of the transient folders beside the entries of one kind.
pub(crate) const TEMP_PREFIX: &str = ".tmp-";
pub(crate) const CORRUPT_PREFIX: &str = ".corrupt-";

/// The contents of `key.json` (field order is the file's order).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct KeyFile {
    pub kind: String,
    pub hash: String,
    pub format_version: u32,
    pub cache_format_version: u32,
    pub inputs: Value,
    pub model_version: String,
    pub created_unix_s: u64,
    pub data_bytes: u64,
    pub data_blake3: String,
}

/// The decoded `data.bin` header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Header {
    pub cache_format_version: u32,
    pub format_version: u32,
    pub payload_bytes: u64,
    pub blake3: [u8; 32],
}

impl Header {
    pub fn encode(&self) -> [u8; DATA_HEADER_BYTES] {
        let mut out = [0u8; DATA_HEADER_BYTES];
        out[0..8].copy_from_slice(&MAGIC);
        out[8..12].copy_from_slice(&self.cache_format_version.to_le_bytes());
        out[12..16].copy_from_slice(&self.format_version.to_le_bytes());
        out[16..24].copy_from_slice(&self.payload_bytes.to_le_bytes());
        out[24..56].copy_from_slice(&self.blake3);
        out
    }

    pub fn decode(bytes: &[u8; DATA_HEADER_BYTES]) -> std::result::Result<Header, String> {
        if bytes[0..8] != MAGIC {
            return Err("data.bin has a wrong magic number".into());
        }
        let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
        Ok(Header {
            cache_format_version: u32_at(8),
            format_version: u32_at(12),
            payload_bytes: u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes")),
            blake3: bytes[24..56].try_into().expect("32 bytes"),
        })
    }
}

/// What a look at an entry folder found.
pub(crate) enum Verdict {
    /// Every check passed.
    Valid { payload: Vec<u8> },
    /// Nothing at the entry's path.
    Missing,
    /// Something is there but it must not be used; the reason.
    Corrupt(String),
}

/// Checks the entry folder `dir` (named `<kind>/<hash>`) completely: `key.json` readable and
/// naming this folder, versions, inputs hashing to the folder's hash, `data.bin` header,
/// length and checksum. With `expected`, also that the entry belongs to that key.
pub(crate) fn check_entry(dir: &Path, expected: Option<&CacheKey>) -> Verdict {
    match fs::symlink_metadata(dir) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Verdict::Missing,
        Err(e) => return Verdict::Corrupt(format!("cannot stat the entry: {e}")),
        Ok(m) if !m.is_dir() => return Verdict::Corrupt("not a directory".into()),
        Ok(_) => {}
    }
    match check_existing(dir, expected) {
        Ok(payload) => Verdict::Valid { payload },
        Err(reason) => Verdict::Corrupt(reason),
    }
}

fn check_existing(dir: &Path, expected: Option<&CacheKey>) -> std::result::Result<Vec<u8>, String> {
    let text = match fs::read_to_string(dir.join(KEY_FILE)) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Err("missing key.json".into()),
        Err(e) => return Err(format!("cannot read key.json: {e}")),
        Ok(t) => t,
    };
    let kf: KeyFile =
        serde_json::from_str(&text).map_err(|e| format!("key.json is not valid: {e}"))?;
    let name = |p: Option<&Path>| {
        p.and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
    };
    let (dir_hash, dir_kind) = (name(Some(dir)), name(dir.parent()));
    if dir_hash.as_deref() != Some(kf.hash.as_str())
        || dir_kind.as_deref() != Some(kf.kind.as_str())
    {
        return Err(format!(
            "key.json names {}/{}, not this folder",
            kf.kind, kf.hash
        ));
    }
    if kf.cache_format_version != CACHE_FORMAT_VERSION {
        return Err(format!(
            "cache format version {} in key.json, this build uses {CACHE_FORMAT_VERSION}",
            kf.cache_format_version
        ));
    }
    if let Some(key) = expected {
        if kf.format_version != key.format_version {
            return Err(format!(
                "format version {} in key.json, expected {}",
                kf.format_version, key.format_version
            ));
        }
    }
    let inputs =
        canonical_member(&text, "inputs").map_err(|e| format!("key.json is not valid: {e}"))?;
    if key_hash(&kf.kind, kf.format_version, &inputs) != kf.hash {
        return Err(
            "key.json kind, format version and inputs do not hash to the entry's key".into(),
        );
    }
    if let Some(key) = expected {
        if inputs != canonical_json(&key.inputs) {
            return Err("key.json inputs do not match the requested key".into());
        }
    }
    read_data(&dir.join(DATA_FILE), &kf)
}

/// Reads `data.bin` (header, then the payload straight into its own buffer: no extra copy)
/// and checks it against `key.json`.
fn read_data(path: &Path, kf: &KeyFile) -> std::result::Result<Vec<u8>, String> {
    let mut file = match File::open(path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Err("missing data.bin".into()),
        Err(e) => return Err(format!("cannot open data.bin: {e}")),
        Ok(f) => f,
    };
    let file_len = file
        .metadata()
        .map_err(|e| format!("cannot stat data.bin: {e}"))?
        .len();
    if file_len < DATA_HEADER_BYTES as u64 {
        return Err(format!(
            "data.bin truncated ({file_len} bytes, shorter than its header)"
        ));
    }
    let mut head = [0u8; DATA_HEADER_BYTES];
    file.read_exact(&mut head)
        .map_err(|e| format!("cannot read data.bin header: {e}"))?;
    let header = Header::decode(&head)?;
    if header.cache_format_version != CACHE_FORMAT_VERSION {
        return Err(format!(
            "data.bin header has cache format version {}, expected {CACHE_FORMAT_VERSION}",
            header.cache_format_version
        ));
    }
    if header.format_version != kf.format_version {
        return Err(format!(
            "data.bin header has format version {}, key.json says {}",
            header.format_version, kf.format_version
        ));
    }
    if header.payload_bytes != kf.data_bytes {
        return Err(format!(
            "data.bin header says {} payload bytes, key.json says {}",
            header.payload_bytes, kf.data_bytes
        ));
    }
    if hex(&header.blake3) != kf.data_blake3 {
        return Err("data.bin header checksum differs from key.json".into());
    }
    let payload_len = file_len - DATA_HEADER_BYTES as u64;
    if payload_len != header.payload_bytes {
        return Err(format!(
            "data.bin holds {payload_len} payload bytes, header says {} (truncated or overwritten)",
            header.payload_bytes
        ));
    }
    let capacity = usize::try_from(payload_len)
        .map_err(|_| "data.bin too large for this machine".to_string())?;
    let payload = read_payload(&file, capacity)?;
    if checksum(&payload) != header.blake3 {
        return Err("data.bin payload checksum mismatch".into());
    }
    Ok(payload)
}

/// Bytes read at once by one task of [`read_payload`].
const READ_BLOCK: usize = 8 << 20;

/// The `len` payload bytes after the header of `file`, read in blocks of [`READ_BLOCK`]
/// on the rayon pool (positioned reads: a warm Green's set is ~190 MB, whose copy out of
/// the page cache and first touch of the pages took ~0.1 s on one core at the start of
/// every run); Err if the file ends early or has grown (changed while being read).
fn read_payload(file: &File, len: usize) -> std::result::Result<Vec<u8>, String> {
    use rayon::prelude::*;
    use std::os::unix::fs::FileExt;
    let mut payload = vec![0u8; len];
    payload
        .par_chunks_mut(READ_BLOCK)
        .enumerate()
        .try_for_each(|(i, block)| {
            let at = (DATA_HEADER_BYTES + i * READ_BLOCK) as u64;
            file.read_exact_at(block, at)
        })
        .map_err(|e| match e.kind() {
            io::ErrorKind::UnexpectedEof => "data.bin changed while being read (shorter)".into(),
            _ => format!("cannot read data.bin: {e}"),
        })?;
    let mut more = [0u8; 1];
    let end = (DATA_HEADER_BYTES + len) as u64;
    match file.read_at(&mut more, end) {
        Ok(0) => Ok(payload),
        Ok(_) => Err("data.bin changed while being read (longer)".into()),
        Err(e) => Err(format!("cannot read data.bin: {e}")),
    }
}

/// Lowercase hex of bytes.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Nanoseconds since the Unix epoch, made strictly increasing within this process so that
/// names built from it never repeat.
pub(crate) fn unique_nanos() -> u64 {
    static LAST: AtomicU64 = AtomicU64::new(0);
    let now = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0);
    let mut last = LAST.load(Ordering::Relaxed);
    loop {
        let next = now.max(last + 1);
        match LAST.compare_exchange_weak(last, next, Ordering::Relaxed, Ordering::Relaxed) {
            Ok(_) => return next,
            Err(actual) => last = actual,
        }
    }
}

/// Writes a complete entry for `key` into a fresh temporary folder
/// `<kind_dir>/.tmp-<hash>-<pid>-<nanos>-<host>/`, files and folder fsynced. Returns the
/// folder. The writer (pid and host) in the name lets [`temp_writer_gone`] tell a
/// killed writer's leftover from a write in progress.
pub(crate) fn write_temp_entry(kind_dir: &Path, key: &CacheKey, payload: &[u8]) -> Result<PathBuf> {
    let tmp = loop {
        let name = format!(
            "{TEMP_PREFIX}{}-{}-{}-{}",
            key.hash,
            std::process::id(),
            unique_nanos(),
            crate::io::atomic::host_name()
        );
        let path = kind_dir.join(name);
        match fs::create_dir(&path) {
            Ok(()) => break path,
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(Error::io(&path, e)),
        }
    };
    let written = write_files(&tmp, key, payload);
    if written.is_err() {
        let _ = fs::remove_dir_all(&tmp);
    }
    written.map(|()| tmp)
}

/// True when the temporary folder named `name` (`.tmp-<hash>-<pid>-<nanos>-<host>`) was
/// made on this host by a process that no longer runs. False for other hosts, live
/// writers and names without a writer (older layouts): those are judged by age.
pub(crate) fn temp_writer_gone(name: &str) -> bool {
    let Some(rest) = name.strip_prefix(TEMP_PREFIX) else {
        return false;
    };
    let mut fields = rest.splitn(4, '-');
    let (_hash, pid, _nanos, host) = (fields.next(), fields.next(), fields.next(), fields.next());
    match (pid.and_then(|p| p.parse::<i32>().ok()), host) {
        (Some(pid), Some(host)) if pid > 0 => {
            host == crate::io::atomic::host_name() && !crate::io::atomic::pid_alive(pid)
        }
        _ => false,
    }
}

/// blake3 of a payload, on the rayon pool for large ones (the same hash either way: blake3
/// is a tree hash).
fn checksum(payload: &[u8]) -> [u8; 32] {
    if payload.len() >= 1 << 20 {
        *blake3::Hasher::new()
            .update_rayon(payload)
            .finalize()
            .as_bytes()
    } else {
        *blake3::hash(payload).as_bytes()
    }
}

fn write_files(tmp: &Path, key: &CacheKey, payload: &[u8]) -> Result<()> {
    let checksum = checksum(payload);
    let header = Header {
        cache_format_version: CACHE_FORMAT_VERSION,
        format_version: key.format_version,
        payload_bytes: payload.len() as u64,
        blake3: checksum,
    };
    let data_path = tmp.join(DATA_FILE);
    write_synced(&data_path, &[&header.encode(), payload])?;
    crate::fault::point("cache.data").map_err(|e| Error::io(&data_path, e))?;
    let key_file = KeyFile {
        kind: key.kind.clone(),
        hash: key.hash.clone(),
        format_version: key.format_version,
        cache_format_version: CACHE_FORMAT_VERSION,
        inputs: key.inputs.clone(),
        model_version: crate::MODEL_VERSION.to_string(),
        created_unix_s: SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0),
        data_bytes: payload.len() as u64,
        data_blake3: hex(&checksum),
    };
    let mut json =
        serde_json::to_vec_pretty(&key_file).map_err(|e| Error::Cache(format!("key.json: {e}")))?;
    json.push(b'\n');
    let key_path = tmp.join(KEY_FILE);
    write_synced(&key_path, &[&json])?;
    sync_dir(tmp);
    Ok(())
}

fn write_synced(path: &Path, parts: &[&[u8]]) -> Result<()> {
    let io_err = |e| Error::io(path, e);
    let mut file = File::create(path).map_err(io_err)?;
    for part in parts {
        file.write_all(part).map_err(io_err)?;
    }
    file.sync_all().map_err(io_err)
}

/// Best-effort fsync of a folder, so a rename in it survives a crash (no-op where folders
/// cannot be opened, e.g. Windows).
pub(crate) fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trips_and_rejects_bad_magic() {
        let h = Header {
            cache_format_version: 1,
            format_version: 0xdead_beef,
            payload_bytes: 1 << 40,
            blake3: [7; 32],
        };
        let mut bytes = h.encode();
        assert_eq!(Header::decode(&bytes).unwrap(), h);
        bytes[3] ^= 0x10;
        assert!(Header::decode(&bytes).is_err());
    }

    #[test]
    fn unique_nanos_never_repeat() {
        let v: Vec<u64> = (0..1000).map(|_| unique_nanos()).collect();
        assert!(v.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn a_temp_folder_is_gone_only_for_a_dead_writer_on_this_host() {
        let host = crate::io::atomic::host_name();
        let hash = "a".repeat(32);
        let dead = 1 << 23; // above Linux's pid_max: no such process
        let name = |pid: u32, host: &str| format!("{TEMP_PREFIX}{hash}-{pid}-17-{host}");
        assert!(temp_writer_gone(&name(dead, host)));
        assert!(!temp_writer_gone(&name(std::process::id(), host)));
        assert!(!temp_writer_gone(&name(dead, "elsewhere")));
        assert!(!temp_writer_gone(&format!("{TEMP_PREFIX}{hash}-{dead}-17")));
        assert!(!temp_writer_gone(&format!(
            "{TEMP_PREFIX}{hash}-x-17-{host}"
        )));
        assert!(!temp_writer_gone(&hash));
    }

    #[test]
    fn hex_is_lowercase_and_padded() {
        assert_eq!(hex(&[0, 1, 0xab, 0xff]), "0001abff");
    }
}
