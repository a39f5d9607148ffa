//! An exclusive lock that holds on a network file system: an `O_EXCL` lock file naming its
//! owner, kept fresh by a heartbeat, taken over (with a warning on stderr) when its owner is
//! gone — never silently ignored.
//!
//! Why not `flock`: on NFSv4 it becomes a byte-range lock held by the client, released by
//! lease expiry when a node dies, but on NFSv3 without a working lock manager, and on some
//! other shared file systems, it fails or is a local-only no-op, and a dead node's lock may
//! never be released. The lock file relies only on operations that are atomic on NFSv3 and
//! later: exclusive create (`open(O_CREAT | O_EXCL)`, see open(2): "on NFS, `O_EXCL` is
//! supported only when using NFSv3 or later"), rename within one folder, and the file's
//! modification time.
//!
//! - **Acquire.** Create the lock file with `O_EXCL`; write one owner line (host, pid,
//!   boot id, pid namespace, process start time, a token unique to this acquisition, the
//!   time it was taken) and fsync it. While held, a heartbeat thread sets the file's
//!   modification time every [`LockOptions::heartbeat`].
//! - **Stale** (taken over) when one of these holds, else **live** (waited for):
//!   1. the owner ran on this host, in this boot and pid namespace, and its pid no longer
//!      runs (or now belongs to a process that started later: a reused pid);
//!   2. the heartbeat (modification time) is older than [`LockOptions::stale_after`] by
//!      this host's clock;
//!   3. the lock file has not changed for `stale_after` while this process watched it
//!      (immune to clock skew between hosts and to NFS attribute caching).
//!
//!   `stale_after` is [`LOCK_TIMEOUT_ENV`] seconds (default [`DEFAULT_STALE_AFTER`]);
//!   it must exceed the heartbeat interval plus the NFS attribute cache time (`acregmax`,
//!   60 s by default), so a live owner is never taken for a dead one.
//! - **Take over.** The stale file is renamed to a private name (atomic: of several
//!   contenders exactly one succeeds), its owner line compared with the one judged stale
//!   (if a new owner got in meanwhile, the file is put back), then deleted; the taker then
//!   creates the lock as usual. Not excluded: a third process creating the lock between a
//!   taker's rename and its putting back a new owner's file (a dead owner and three
//!   contenders within microseconds).
//! - **Release** (drop): stop the heartbeat and delete the lock file if it is still ours;
//!   if it was taken over meanwhile (this process stalled for longer than `stale_after`),
//!   say so on stderr.

use std::fs::{self, File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use super::atomic::{host_name, pid_alive};
use crate::{Error, Result};

/// The environment variable that sets [`LockOptions::stale_after`] (seconds).
pub const LOCK_TIMEOUT_ENV: &str = "RAILIMPACT_LOCK_TIMEOUT";

/// Default time after which a lock whose heartbeat stopped is taken over.
pub const DEFAULT_STALE_AFTER: Duration = Duration::from_secs(300);

/// How a lock judges staleness and how often it beats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LockOptions {
    /// A lock whose heartbeat is older than this is stale (module docs).
    pub stale_after: Duration,
    /// How often the holder refreshes the lock file's modification time.
    pub heartbeat: Duration,
}

impl LockOptions {
    /// Options for a staleness timeout: the heartbeat beats ten times per timeout.
    pub fn with_stale_after(stale_after: Duration) -> Self {
        LockOptions {
            stale_after,
            heartbeat: (stale_after / 10).max(Duration::from_millis(10)),
        }
    }

    /// From [`LOCK_TIMEOUT_ENV`] (seconds, > 0), else [`DEFAULT_STALE_AFTER`]; a bad value
    /// is a usage error naming the variable.
    pub fn from_env() -> Result<Self> {
        Self::from_setting(std::env::var(LOCK_TIMEOUT_ENV).ok().as_deref())
    }

    /// [`Self::from_env`] for the variable's value (None: unset).
    pub fn from_setting(secs: Option<&str>) -> Result<Self> {
        let Some(secs) = secs else {
            return Ok(Self::with_stale_after(DEFAULT_STALE_AFTER));
        };
        match secs.trim().parse::<f64>() {
            Ok(s) if s.is_finite() && s > 0.0 => {
                Ok(Self::with_stale_after(Duration::from_secs_f64(s)))
            }
            _ => Err(Error::input(
                "environment",
                LOCK_TIMEOUT_ENV,
                format!("`{secs}` is not a positive number of seconds"),
            )),
        }
    }
}

/// Who holds a lock: the owner line of the lock file.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Owner {
    host: String,
    pid: i32,
    boot: String,
    pidns: String,
    start: String,
    token: String,
    since_unix_s: u64,
}

impl Owner {
    fn me() -> Self {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let pid = std::process::id() as i32;
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default();
        Owner {
            host: host_name().to_owned(),
            pid,
            boot: boot_id(),
            pidns: pid_namespace(),
            start: process_start(pid).unwrap_or_else(|| "-".into()),
            token: format!(
                "{}-{pid}-{}-{}",
                host_name(),
                now.as_nanos(),
                COUNTER.fetch_add(1, Ordering::Relaxed)
            ),
            since_unix_s: now.as_secs(),
        }
    }

    fn line(&self) -> String {
        format!(
            "host={} pid={} boot={} pidns={} start={} token={} since={}\n",
            self.host, self.pid, self.boot, self.pidns, self.start, self.token, self.since_unix_s
        )
    }

    fn parse(text: &str) -> Option<Owner> {
        let get = |key: &str| {
            text.split_whitespace()
                .find_map(|kv| kv.strip_prefix(key)?.strip_prefix('='))
                .map(str::to_owned)
        };
        Some(Owner {
            host: get("host")?,
            pid: get("pid")?.parse().ok()?,
            boot: get("boot")?,
            pidns: get("pidns")?,
            start: get("start")?,
            token: get("token")?,
            since_unix_s: get("since")?.parse().ok()?,
        })
    }

    /// Whether this owner is a process of this host, boot and pid namespace that has gone.
    fn gone_here(&self) -> bool {
        let me = Owner::me();
        if self.host != me.host || self.boot != me.boot || self.pidns != me.pidns {
            return false;
        }
        if !pid_alive(self.pid) {
            return true;
        }
        // The pid runs, but a process that started at another time is a reused pid.
        self.start != "-" && process_start(self.pid).is_some_and(|s| s != self.start)
    }

    fn describe(&self) -> String {
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        format!(
            "host {} pid {} (taken {} s ago)",
            self.host,
            self.pid,
            now.saturating_sub(self.since_unix_s)
        )
    }
}

/// The kernel's boot id (a reboot reuses pids), or "-".
fn boot_id() -> String {
    fs::read_to_string("/proc/sys/kernel/random/boot_id")
        .map(|s| s.trim().to_owned())
        .unwrap_or_else(|_| "-".into())
}

/// This process's pid namespace (containers on one host see different pids), or "-".
fn pid_namespace() -> String {
    fs::read_link("/proc/self/ns/pid")
        .map(|p| p.to_string_lossy().replace(' ', "_"))
        .unwrap_or_else(|_| "-".into())
}

/// Start time of process `pid` (clock ticks after boot, field 22 of `/proc/PID/stat`).
fn process_start(pid: i32) -> Option<String> {
    let stat = fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: skip past it.
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(19).map(str::to_owned)
}

/// What a contender saw of an existing lock file.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Seen {
    text: String,
    modified: Option<SystemTime>,
}

/// Reads the lock file (opening it revalidates NFS attributes: close-to-open consistency);
/// None when it is gone.
fn look(path: &Path) -> Result<Option<Seen>> {
    let mut file = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::io(path, e)),
    };
    let mut text = String::new();
    let _ = file.read_to_string(&mut text);
    let modified = file.metadata().and_then(|m| m.modified()).ok();
    Ok(Some(Seen { text, modified }))
}

/// An exclusive lock on a path, released when dropped (module docs).
pub struct FileLock {
    path: PathBuf,
    token: String,
    stop: Option<mpsc::Sender<()>>,
    heartbeat: Option<JoinHandle<()>>,
    took_over: Option<String>,
}

impl FileLock {
    /// Blocks until the lock at `path` is held, with the options of [`LockOptions::from_env`].
    pub fn exclusive(path: &Path) -> Result<Self> {
        Self::acquire(path, LockOptions::from_env()?)
    }

    /// Blocks until the lock at `path` is held; a stale lock is taken over with a warning
    /// on stderr, a live one waited for (module docs).
    pub fn acquire(path: &Path, opts: LockOptions) -> Result<Self> {
        let mut watched: Option<(Seen, Instant)> = None;
        let mut took_over = None;
        let mut waited_note = false;
        let started = Instant::now();
        let mut pause = Duration::from_millis(20);
        loop {
            let me = Owner::me();
            match OpenOptions::new().write(true).create_new(true).open(path) {
                Ok(mut file) => {
                    let written = file
                        .write_all(me.line().as_bytes())
                        .and_then(|()| file.sync_all());
                    if let Err(e) = written {
                        let _ = fs::remove_file(path);
                        return Err(Error::io(path, e));
                    }
                    return Ok(Self::held(path, me.token, file, opts, took_over));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(Error::io(path, e)),
            }
            let Some(seen) = look(path)? else {
                continue; // released meanwhile: try again at once
            };
            let unchanged_since = match &watched {
                Some((s, t)) if *s == seen => *t,
                _ => {
                    watched = Some((seen.clone(), Instant::now()));
                    Instant::now()
                }
            };
            if let Some(why) = stale_reason(&seen, unchanged_since, opts.stale_after) {
                if let Some(report) = take_over(path, &seen, &why)? {
                    eprintln!("warning: {report}");
                    took_over = Some(report);
                }
                watched = None;
                continue;
            }
            if !waited_note && started.elapsed() >= Duration::from_secs(2) {
                waited_note = true;
                let holder = Owner::parse(&seen.text)
                    .map_or_else(|| "an unknown owner".into(), |o| o.describe());
                eprintln!(
                    "note: {}: waiting for the lock held by {holder} (taken over if its \
                     heartbeat stops for {:.0} s; {LOCK_TIMEOUT_ENV} sets this)",
                    path.display(),
                    opts.stale_after.as_secs_f64()
                );
            }
            std::thread::sleep(pause);
            pause = (pause * 2).min(Duration::from_millis(500));
        }
    }

    fn held(
        path: &Path,
        token: String,
        file: File,
        opts: LockOptions,
        took_over: Option<String>,
    ) -> Self {
        let (stop, beat) = mpsc::channel::<()>();
        let interval = opts.heartbeat;
        let heartbeat = std::thread::Builder::new()
            .name("railimpact-lock-heartbeat".into())
            .spawn(move || {
                while let Err(mpsc::RecvTimeoutError::Timeout) = beat.recv_timeout(interval) {
                    let _ = file.set_modified(SystemTime::now());
                }
            })
            .ok();
        FileLock {
            path: path.to_owned(),
            token,
            stop: Some(stop),
            heartbeat,
            took_over,
        }
    }

    /// The warning printed when this lock was taken over from a stale owner, if it was.
    pub fn took_over(&self) -> Option<&str> {
        self.took_over.as_deref()
    }
}

impl Drop for FileLock {
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(h) = self.heartbeat.take() {
            let _ = h.join();
        }
        let ours = look(&self.path)
            .ok()
            .flatten()
            .and_then(|s| Owner::parse(&s.text))
            .is_some_and(|o| o.token == self.token);
        if ours {
            let _ = fs::remove_file(&self.path);
        } else {
            eprintln!(
                "warning: {}: this process's lock was taken over by another while held \
                 (it stalled for longer than {LOCK_TIMEOUT_ENV})",
                self.path.display()
            );
        }
    }
}

/// Why the lock file seen is stale, or None when it is live (module docs).
fn stale_reason(seen: &Seen, unchanged_since: Instant, stale_after: Duration) -> Option<String> {
    let owner = Owner::parse(&seen.text);
    if let Some(o) = owner.as_ref().filter(|o| o.gone_here()) {
        return Some(format!("held by {}, which no longer runs", o.describe()));
    }
    let holder = owner.map_or_else(
        || "an unknown owner (no owner line)".into(),
        |o| o.describe(),
    );
    if let Some(age) = seen.modified.and_then(|m| m.elapsed().ok()) {
        if age >= stale_after {
            return Some(format!(
                "held by {holder}, whose heartbeat is {:.0} s old (limit {:.0} s)",
                age.as_secs_f64(),
                stale_after.as_secs_f64()
            ));
        }
    }
    if unchanged_since.elapsed() >= stale_after {
        return Some(format!(
            "held by {holder}, whose heartbeat stopped {:.0} s ago (limit {:.0} s)",
            unchanged_since.elapsed().as_secs_f64(),
            stale_after.as_secs_f64()
        ));
    }
    None
}

/// Removes the stale lock file `seen` at `path` unless another contender got there first;
/// returns the warning when this process removed it.
fn take_over(path: &Path, seen: &Seen, why: &str) -> Result<Option<String>> {
    let aside = super::atomic::temp_path(path);
    match fs::rename(path, &aside) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::io(path, e)),
    }
    let moved = look(&aside)?;
    if moved.as_ref().map(|m| &m.text) != Some(&seen.text) {
        // A new owner took the lock between our look and the rename: put it back (a hard
        // link fails rather than replace a lock created meanwhile).
        let _ = fs::hard_link(&aside, path);
        let _ = fs::remove_file(&aside);
        return Ok(None);
    }
    fs::remove_file(&aside).map_err(|e| Error::io(&aside, e))?;
    Ok(Some(format!(
        "{}: taking over a stale lock {why}",
        path.display()
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;

    fn quick(stale_after_ms: u64) -> LockOptions {
        LockOptions::with_stale_after(Duration::from_millis(stale_after_ms))
    }

    /// A pid that ran on this host and has exited (a child, reaped).
    fn dead_pid() -> i32 {
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id() as i32;
        child.wait().unwrap();
        pid
    }

    fn write_owner(path: &Path, owner: &Owner) {
        fs::write(path, owner.line()).unwrap();
    }

    #[test]
    fn owner_line_round_trips() {
        let me = Owner::me();
        assert_eq!(Owner::parse(&me.line()), Some(me.clone()));
        assert!(!me.gone_here(), "this process runs");
        assert_ne!(me.start, "-", "/proc gives the start time");
    }

    #[test]
    fn a_lock_is_exclusive_and_released_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(".lock");
        let lock = FileLock::acquire(&p, quick(60_000)).unwrap();
        assert!(p.is_file() && lock.took_over().is_none());
        drop(lock);
        assert!(!p.exists());
        let again = FileLock::acquire(&p, quick(60_000)).unwrap();
        assert!(again.took_over().is_none());
    }

    #[test]
    fn a_lock_of_a_dead_local_process_is_taken_over_at_once() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(".lock");
        let mut dead = Owner::me();
        dead.pid = dead_pid();
        dead.start = "1".into();
        write_owner(&p, &dead);
        let t = Instant::now();
        // A long timeout: only the gone pid can make it stale.
        let lock = FileLock::acquire(&p, quick(600_000)).unwrap();
        assert!(t.elapsed() < Duration::from_secs(5));
        let why = lock.took_over().expect("taken over, with a message");
        assert!(why.contains("no longer runs"), "{why}");
        let now = Owner::parse(&fs::read_to_string(&p).unwrap()).unwrap();
        assert_eq!(now.pid, std::process::id() as i32);
    }

    #[test]
    fn a_reused_pid_does_not_keep_a_lock() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(".lock");
        let mut old = Owner::me();
        old.start = "0".into(); // our pid, but a process that started at boot
        write_owner(&p, &old);
        let lock = FileLock::acquire(&p, quick(600_000)).unwrap();
        assert!(lock.took_over().is_some());
    }

    #[test]
    fn another_hosts_lock_is_taken_over_after_the_timeout_only() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(".lock");
        let mut other = Owner::me();
        other.host = "node7".into();
        other.pid = dead_pid(); // gone here, but on another host that says nothing
                                // Old heartbeat: stale at once.
        write_owner(&p, &other);
        let f = File::options().write(true).open(&p).unwrap();
        f.set_modified(SystemTime::now() - Duration::from_secs(3600))
            .unwrap();
        drop(f);
        let lock = FileLock::acquire(&p, quick(600_000)).unwrap();
        let why = lock.took_over().unwrap().to_owned();
        assert!(
            why.contains("node7") && why.contains("heartbeat is"),
            "{why}"
        );
        drop(lock);

        // A heartbeat that stops, stamped by a host whose clock is an hour ahead (its age
        // by our clock is negative): taken over once it has not changed for the timeout
        // while we watched, not before.
        write_owner(&p, &other);
        let f = File::options().write(true).open(&p).unwrap();
        f.set_modified(SystemTime::now() + Duration::from_secs(3600))
            .unwrap();
        drop(f);
        let t = Instant::now();
        let lock = FileLock::acquire(&p, quick(1500)).unwrap();
        let waited = t.elapsed();
        assert!(waited >= Duration::from_millis(1400), "{waited:?}");
        assert!(waited < Duration::from_secs(10), "{waited:?}");
        assert!(lock.took_over().unwrap().contains("stopped"));
    }

    #[test]
    fn a_live_lock_is_waited_for_even_past_the_timeout() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(".lock");
        let opts = quick(300);
        let first = FileLock::acquire(&p, opts).unwrap();
        let released = Arc::new(AtomicBool::new(false));
        let waiter = {
            let (p, released) = (p.clone(), released.clone());
            std::thread::spawn(move || {
                let lock = FileLock::acquire(&p, opts).unwrap();
                (released.load(Ordering::SeqCst), lock.took_over().is_some())
            })
        };
        // Held for several timeouts: the heartbeat keeps it live.
        std::thread::sleep(Duration::from_millis(1500));
        released.store(true, Ordering::SeqCst);
        drop(first);
        let (after_release, took_over) = waiter.join().unwrap();
        assert!(after_release, "the waiter got the lock while it was held");
        assert!(!took_over, "a live lock was taken over");
    }

    #[test]
    fn the_timeout_setting_is_parsed_and_checked() {
        let default = LockOptions::from_setting(None).unwrap();
        assert_eq!(default.stale_after, DEFAULT_STALE_AFTER);
        assert_eq!(default.heartbeat, Duration::from_secs(30));
        let set = LockOptions::from_setting(Some(" 2.5 ")).unwrap();
        assert_eq!(set.stale_after, Duration::from_millis(2500));
        for bad in ["0", "-1", "soon", "inf"] {
            let e = LockOptions::from_setting(Some(bad)).unwrap_err();
            assert!(
                e.is_input() && e.to_string().contains(LOCK_TIMEOUT_ENV),
                "{e}"
            );
        }
    }
}
