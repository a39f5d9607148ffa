//! The scheduler: jobs grouped by the artefacts they share (the stationary Green's
//! function set, the flexible wheel's modes, …: [`super::artifacts`]), each group's
//! artefacts obtained once, the jobs of a group run as soon as they are there, all on one
//! rayon pool, and no task ever waits for another task.
//!
//! ```text
//! group g:  [obtain set g ∥ the group's other artefacts] ─► spawn job tasks
//! job task: run the job ─► encode its part ─► queue it ─► last job of g? open group g+k
//! saver:    write the part, fsync ─► count, report ("ok" only once saved)
//! ```
//!
//! - **Disk waits off the pool.** The parts are written by threads outside the pool
//!   (the savers, one per four workers: [`savers`]), fed through a bounded queue
//!   ([`SAVE_QUEUE`] finished jobs): a worker never sleeps in an fsync, it starts its
//!   next job. A local disk serialises concurrent fsyncs anyway, so one saver loses
//!   nothing there; the workers wait only when the queue is full (a disk slower than the
//!   jobs), which bounds the memory. The run ends once the savers have written every part.
//! - **Once per set.** Jobs are grouped by [`super::artifacts::group_key`]; one task per
//!   group obtains the artefacts ([`crate::green::load_or_build`], …), and every job of the
//!   group gets them from that task. Jobs that start at the same moment therefore share one
//!   build and one decode; the cache is asked once per group (1 miss or 1 hit), and the
//!   other jobs of the group are counted as in-memory hits. Groups that need the same
//!   Green's set (e.g. rigid and flexible wheels) are adjacent, and a group whose set is
//!   held by a live group takes it from there ([`super::artifacts::GreenShare`]).
//! - **No waiting, hence no deadlock.** A job task is only spawned once its set exists, so
//!   it never waits for a set. Blocking on a per-key lock inside a rayon task would be
//!   unsafe: a worker that waits inside the set's `par_iter` steals other tasks, and if it
//!   steals a job of the same group it would wait for its own build (OnceLock/Mutex
//!   re-entry, a deadlock). Each key is asked of the cache by exactly one task, so the
//!   cache's own per-key lock is never contended either.
//! - **Bounded memory.** At most `max_open` groups (built or being built, with jobs not
//!   finished) are alive; the last job of a group opens the next group. A Green's set is
//!   kept between the groups that need it (they are adjacent), so it is read and decoded
//!   once per run, not once per group, and freed when the last job of the last group
//!   needing it drops its `Arc`. With `max_open = threads + 1` the pool stays busy even
//!   when every group has a single job. The first group is opened alone and opens the
//!   others as soon as its Green's set is in memory, so that they take the set from it
//!   rather than decode it at the same moment; a group obtains its set and its other
//!   artefacts at once (`rayon::join`: they do not depend on each other).
//! - **Determinism.** A job's rows depend only on its parameters and its set (the set's
//!   build is itself deterministic: `par_iter` collects in order), never on which thread
//!   ran it or when; the tables are put in study order by consolidation.

use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use crossbeam::channel::{bounded, Sender};

use super::job::{panic_message, run_job};
use super::progress::Progress;
use crate::cache::{Cache, CacheKey};
use crate::green::{self, GreenSettings, StationaryGreen, CACHE_KIND, GREEN_FORMAT_VERSION};
use crate::noise::memo::ResponseMemo;
use crate::pipeline::artifacts::{self, Artifacts, GreenShare};
use crate::study::{Job, LoadedStudy};
use crate::{store, Error};

/// The artefacts of a group, or why they could not be had.
pub(crate) type ArtifactsResult = std::result::Result<Arc<Artifacts>, String>;

/// Jobs that share their artefacts.
pub(crate) struct Group<'a> {
    /// The Green's set's cache key hash, or the reason the set's inputs could not be read
    /// (such a job is a group of its own and fails).
    pub key: std::result::Result<String, String>,
    /// In study order.
    pub jobs: Vec<&'a Job>,
}

/// Groups `jobs` by their group key, groups in order of their first job, then those of
/// one Green's set together (stable).
pub(crate) fn group_jobs<'a>(loaded: &LoadedStudy, jobs: &[&'a Job]) -> Vec<Group<'a>> {
    let mut groups: Vec<Group<'a>> = Vec::new();
    let mut index: HashMap<String, usize> = Default::default();
    for &job in jobs {
        let settings = GreenSettings::from_simulation(&job.file.simulation);
        match green::cache_inputs(&job.file.track, &settings, &loaded.dir) {
            Ok(inputs) => {
                let hash = CacheKey::new(CACHE_KIND, GREEN_FORMAT_VERSION, inputs).hash;
                match index.get(&artifacts::group_key(job)) {
                    Some(&g) => groups[g].jobs.push(job),
                    None => {
                        index.insert(artifacts::group_key(job), groups.len());
                        groups.push(Group {
                            key: Ok(hash),
                            jobs: vec![job],
                        });
                    }
                }
            }
            Err(e) => groups.push(Group {
                key: Err(e.to_string()),
                jobs: vec![job],
            }),
        }
    }
    let mut first: HashMap<String, usize> = Default::default();
    for (i, g) in groups.iter().enumerate() {
        if let Ok(k) = &g.key {
            first.entry(k.clone()).or_insert(i);
        }
    }
    let mut order: Vec<(usize, Group<'a>)> = groups
        .into_iter()
        .enumerate()
        .map(|(i, g)| (g.key.as_ref().map_or(i, |k| first[k]), g))
        .collect();
    order.sort_by_key(|(k, _)| *k);
    order.into_iter().map(|(_, g)| g).collect()
}

/// Counts of a scheduled run.
#[derive(Debug, Default)]
pub(crate) struct Counts {
    pub ok: usize,
    pub failed: usize,
    /// Jobs served from the in-memory set obtained for another job of their group.
    pub memory_hits: u64,
}

/// Shared state of the job tasks.
pub(crate) struct Scheduler<'a> {
    pub loaded: &'a LoadedStudy,
    pub cache: &'a Cache,
    pub out_dir: &'a Path,
    pub progress: &'a Progress,
    pub groups: Vec<Group<'a>>,
    next: AtomicUsize,
    ok: AtomicUsize,
    failed: AtomicUsize,
    memory_hits: AtomicU64,
    write_error: Mutex<Option<Error>>,
    greens: GreenShare,
    /// Per Green's set key: the groups that have not yet asked for the set.
    pending: HashMap<String, AtomicUsize>,
    /// The sets that groups still to come will ask for, kept alive between groups.
    held: Mutex<HashMap<String, Arc<StationaryGreen>>>,
    /// Groups open at a time ([`Scheduler::run`]).
    max_open: usize,
    /// Whether the first group has obtained its artefacts (and opened the others).
    primed: std::sync::atomic::AtomicBool,
    /// The track responses of the noise stages, shared by the groups.
    responses: ResponseMemo,
    /// The queue of the threads that write the parts ([`Scheduler::run`]).
    saver: std::sync::OnceLock<Sender<Option<Finished<'a>>>>,
}

/// A finished job on its way to the disk: its runs row and its encoded part (or why it
/// could not be encoded).
type Finished<'a> = (&'a Job, store::RunRow, crate::Result<store::EncodedPart>);

/// Saver threads for `threads` workers: one per four (a part is ~7 fsyncs; one saver
/// keeps up with a few workers on a local disk, more overlap the waits of a slow shared
/// file system).
fn savers(threads: usize) -> usize {
    threads.div_ceil(4).max(1)
}

/// Finished jobs waiting for the savers at most (their parts in memory, ~0.2 MB each);
/// a worker that finds the queue full waits for the disk.
const SAVE_QUEUE: usize = 8;

impl<'a> Scheduler<'a> {
    pub fn new(
        loaded: &'a LoadedStudy,
        cache: &'a Cache,
        out_dir: &'a Path,
        progress: &'a Progress,
        groups: Vec<Group<'a>>,
    ) -> Self {
        let mut pending: HashMap<String, AtomicUsize> = HashMap::new();
        for k in groups.iter().filter_map(|g| g.key.as_ref().ok()) {
            pending
                .entry(k.clone())
                .or_insert_with(|| AtomicUsize::new(0))
                .fetch_add(1, Ordering::Relaxed);
        }
        Self {
            loaded,
            cache,
            out_dir,
            progress,
            groups,
            next: AtomicUsize::new(0),
            ok: AtomicUsize::new(0),
            failed: AtomicUsize::new(0),
            memory_hits: AtomicU64::new(0),
            write_error: Mutex::new(None),
            greens: GreenShare::default(),
            pending,
            held: Mutex::default(),
            max_open: 1,
            primed: std::sync::atomic::AtomicBool::new(false),
            responses: ResponseMemo::default(),
            saver: std::sync::OnceLock::new(),
        }
    }

    /// Runs every job on the current rayon pool, at most `max_open` groups at a time;
    /// returns when all are done. Err: a part could not be written (the other jobs ran).
    ///
    /// The first group is opened alone and opens the others once its Green's set is there:
    /// groups started together would each read and decode the same Green's set (a parallel
    /// decode each, sharing the cores: the second one is pure waste), where the later ones
    /// now take it from the first.
    ///
    /// The parts are written by threads of their own, outside the pool: a worker encodes
    /// its job's part (computation) and hands it over, a saver writes and fsyncs it
    /// (waiting on the disk, which serialises the fsyncs of concurrent writers anyway) and
    /// only then counts and reports the job. The workers go on with the next job meanwhile.
    pub fn run(mut self, max_open: usize) -> crate::Result<Counts> {
        self.max_open = max_open.max(1).min(self.groups.len());
        let (tx, rx) = bounded::<Option<Finished<'a>>>(SAVE_QUEUE);
        let this = &self;
        std::thread::scope(|ts| {
            let started: Vec<_> = (0..savers(rayon::current_num_threads()))
                .map_while(|i| {
                    let rx = rx.clone();
                    std::thread::Builder::new()
                        .name(format!("railimpact-saver-{i}"))
                        .spawn_scoped(ts, move || {
                            while let Ok(Some(done)) = rx.recv() {
                                this.save(done);
                            }
                        })
                        .ok()
                })
                .collect();
            // Without a saver (no thread to spare) the workers write their parts
            // themselves; if every saver has died the sends fail and they do the same.
            drop(rx);
            if !started.is_empty() {
                let _ = this.saver.set(tx);
            }
            rayon::scope(|s| this.open_next(s));
            if let Some(tx) = this.saver.get() {
                for _ in &started {
                    let _ = tx.send(None);
                }
            }
            for saver in started {
                if let Err(p) = saver.join() {
                    std::panic::resume_unwind(p);
                }
            }
        });
        if let Some(e) = self
            .write_error
            .into_inner()
            .unwrap_or_else(|e| e.into_inner())
        {
            return Err(e);
        }
        Ok(Counts {
            ok: self.ok.into_inner(),
            failed: self.failed.into_inner(),
            memory_hits: self.memory_hits.into_inner(),
        })
    }

    /// Spawns the next group's task, if any group is left.
    fn open_next<'s>(&'s self, s: &rayon::Scope<'s>) {
        let g = self.next.fetch_add(1, Ordering::AcqRel);
        if g < self.groups.len() {
            s.spawn(move |s| self.start_group(g, s));
        }
    }

    /// Obtains group `g`'s artefacts, then spawns its jobs.
    fn start_group<'s>(&'s self, g: usize, s: &rayon::Scope<'s>) {
        let group = &self.groups[g];
        let green = Arc::new(self.obtain(group, s));
        self.prime(s);
        if green.is_ok() {
            let shared = group.jobs.len().saturating_sub(1) as u64;
            self.memory_hits.fetch_add(shared, Ordering::Relaxed);
        }
        let remaining = Arc::new(AtomicUsize::new(group.jobs.len()));
        for &job in &group.jobs {
            let (green, remaining) = (Arc::clone(&green), Arc::clone(&remaining));
            s.spawn(move |s| {
                self.finish_job(job, &green);
                drop(green);
                if remaining.fetch_sub(1, Ordering::AcqRel) == 1 {
                    self.open_next(s);
                }
            });
        }
    }

    /// Opens the groups after the first, once (by the first group, as soon as its Green's
    /// set is in memory, or when it has failed to get it).
    fn prime<'s>(&'s self, s: &rayon::Scope<'s>) {
        if !self.primed.swap(true, Ordering::AcqRel) {
            for _ in 1..self.max_open {
                self.open_next(s);
            }
        }
    }

    /// The group's artefacts from the cache or built; errors and panics become the reason.
    ///
    /// The Green's set and the other artefacts are obtained at the same time (neither
    /// needs the other: a cold set is built in parallel, a warm one read and decoded in
    /// parallel, while the crossing, the contact table and the noise stage are serial
    /// work); the first group opens the others as soon as its set is there, so that they
    /// prepare their own artefacts meanwhile. The set's report line comes first, then the
    /// others' in their order, as when they were obtained one after the other.
    fn obtain<'s>(&'s self, group: &Group, s: &rayon::Scope<'s>) -> ArtifactsResult {
        let key = group.key.as_ref().map_err(Clone::clone)?;
        let job = group.jobs[0];
        // The last group of its set lets the set go with its jobs; the others keep it for
        // the groups still to come (otherwise read and decoded again by each).
        let last = self
            .pending
            .get(key)
            .is_none_or(|n| n.fetch_sub(1, Ordering::AcqRel) == 1);
        self.progress.building(true);
        let lines: Mutex<Vec<String>> = Mutex::default();
        let built = catch_unwind(AssertUnwindSafe(|| -> crate::Result<Artifacts> {
            let (green, rest) = rayon::join(
                || -> crate::Result<Arc<StationaryGreen>> {
                    let green = match self.greens.get(key) {
                        Some(sg) => {
                            self.memory_hits.fetch_add(1, Ordering::Relaxed);
                            sg
                        }
                        None => {
                            let sg = self.obtain_green(job)?;
                            self.greens.put(key, &sg);
                            sg
                        }
                    };
                    if !last {
                        self.hold(key, Some(&green));
                    }
                    self.prime(s);
                    Ok(green)
                },
                || {
                    let report = |line: &str| {
                        let mut lines = lines.lock().unwrap_or_else(|e| e.into_inner());
                        lines.push(line.to_owned());
                    };
                    artifacts::obtain_rest(self.loaded, self.cache, job, &self.responses, &report)
                },
            );
            let green = green?;
            for line in lines.lock().unwrap_or_else(|e| e.into_inner()).iter() {
                self.progress.header(line);
            }
            Ok(rest?.with(green))
        }));
        self.progress.building(false);
        if last {
            self.hold(key, None);
        }
        match built {
            Ok(Ok(a)) => Ok(Arc::new(a)),
            Ok(Err(e)) => Err(e.to_string()),
            Err(p) => Err(format!("panic: {}", panic_message(p.as_ref()))),
        }
    }

    /// The Green's set of a job from the cache or built, reported.
    fn obtain_green(&self, job: &Job) -> crate::Result<Arc<StationaryGreen>> {
        let file = &job.file;
        let settings = GreenSettings::from_simulation(&file.simulation);
        let origin = self.loaded.origin();
        let (sg, outcome) = green::load_or_build(
            self.cache,
            &file.track,
            &settings,
            &self.loaded.dir,
            &origin,
        )?;
        self.progress.header(&green_report(&sg, &outcome));
        Ok(sg)
    }

    /// Runs one job, encodes its part and hands it to the saver ([`Scheduler::save`]
    /// writes it, then counts and reports the job). A job whose part could not be written
    /// is reported failed ("results not saved"), never ok; after the first such failure (a
    /// full disk, say) the jobs not yet started are not run (their results could not be
    /// saved either) and the run ends with that error.
    fn finish_job(&self, job: &'a Job, green: &ArtifactsResult) {
        if self.write_failed() {
            self.failed.fetch_add(1, Ordering::Relaxed);
            self.progress
                .job_not_run(job, "not run: an earlier job's results could not be saved");
            return;
        }
        let _ = crate::fault::point("job.start");
        let out = run_job(self.loaded, job, green);
        let _ = crate::fault::point("job.end");
        let part = store::encode_job_part(&out.row, &out.force, &out.spectra, &out.passby);
        let done = (job, out.row, part);
        match self.saver.get() {
            Some(tx) => {
                if let Err(e) = tx.send(Some(done)) {
                    // The saver is gone (it panicked): save here rather than lose the job.
                    if let Some(done) = e.0 {
                        self.save(done);
                    }
                }
            }
            None => self.save(done),
        }
    }

    /// Writes a finished job's part, then counts and reports the job: ok only once its
    /// part is on the disk. A part that could not be encoded or written makes the job
    /// failed ("results not saved") and is the run's error.
    fn save(&self, (job, mut row, part): Finished<'_>) {
        let written = part.and_then(|p| p.write(self.out_dir));
        let failed = row.status == store::JobStatus::Failed || written.is_err();
        if let Err(e) = written {
            row.status = store::JobStatus::Failed;
            row.error = Some(format!("results not saved: {e}"));
            let mut slot = self.write_error.lock().unwrap_or_else(|e| e.into_inner());
            slot.get_or_insert(e);
        }
        let counter = if failed { &self.failed } else { &self.ok };
        counter.fetch_add(1, Ordering::Relaxed);
        self.progress.job_done(job, &row);
    }

    /// Keeps `sg` alive as the set of `key` (None: lets it go).
    fn hold(&self, key: &str, sg: Option<&Arc<StationaryGreen>>) {
        let mut held = self.held.lock().unwrap_or_else(|e| e.into_inner());
        match sg {
            Some(sg) => held.insert(key.to_owned(), Arc::clone(sg)),
            None => held.remove(key),
        };
    }

    fn write_failed(&self) -> bool {
        self.write_error
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .is_some()
    }
}

/// One line on a Green's function set: how it was obtained, its truncation and what the
/// truncation left out (docs/model.md §3, "Storage").
fn green_report(sg: &crate::green::StationaryGreen, outcome: &crate::cache::Outcome) -> String {
    let i = &sg.info;
    format!(
        "green functions {outcome}: {} positions, ±{:.2} m, {:.1} ms, energy left out {:.1e}, \
         acausal {:.1e}, static error {:.2} %, {:.0} MB",
        i.n_excitations,
        i.window_m,
        i.duration_s * 1e3,
        i.energy_left_out,
        i.noncausal_energy,
        100.0 * i.static_error,
        sg.bytes() as f64 / 1e6
    )
}
