//! The resources a study needs, estimated from its resolved jobs before any work, and the
//! limits a run is held to.
//!
//! Per job (SI inside; N = T_g/Δt the FFT length, n_f = ⌊f_cut·T_g⌋ + 1 the frequencies,
//! C = 3N/4 the causal lags, h = L/n_e the element length):
//! - **Degrees of freedom**: FE track 2(N_b n_e − 1) rail + (N_b − 1) sleepers; lumped 1.
//! - **Steps**: ⌊section / (V Δt)⌋ + 1.
//! - **Excitations** of the Green's set: the rail nodes of the section and its lead-ins,
//!   (section + 2 lead-in)/h + 1 (FE), 1 (lumped).
//! - **Green's set, stored** (an upper bound): the responses a contact at up to V_max can
//!   reach within C lags, R = ⌈V_max C Δt / h⌉ + 1 nodes either side (the probe width of
//!   `green::stationary`), offset r kept from lag c_r = (|r| − 1)h/(V_max Δt) to at most C:
//!   n_exc Σ_{|r|≤R} (C − c_r) samples of 2 bytes. The energy truncation stores less.
//! - **Building a set**, per worker thread: one chunk of 16 excitations' receptance columns
//!   (16 (2R + 1) n_f complex numbers), the FFT buffers (4N reals), the band LU of the
//!   track (13 n_dof complex numbers).
//! - **Running a job**: the histories (7 columns) and the convolution's buffers (4 per
//!   step), the stored force rows, the moving Green's function (n_exc C reals at most) and
//!   the noise stage's spectra (4 complex numbers per sample of the record zero padded to 2 s).
//!
//! A run holds at most min(threads + 1, sets) Green's sets (`schedule.rs`), builds on every
//! thread and runs a job on every thread: memory ≤ sets_alive · set + threads · (build +
//! job). [`Limits`] refuses a run above the memory limit, or a job above a sane bound on
//! steps, degrees of freedom or FFT length (beyond them a typo, not a study: 10⁸ steps is
//! an hour of one job; 10⁶ degrees of freedom and 10⁷ FFT samples are hours per set).

use std::collections::HashSet;

use crate::green::GreenSettings;
use crate::interaction::Motion;
use crate::study::{StudyFile, TrackKind};

/// Jobs with more time steps are refused.
pub const MAX_STEPS: u64 = 100_000_000;
/// FE tracks with more degrees of freedom are refused.
pub const MAX_DOFS: u64 = 1_000_000;
/// Green's function FFT lengths above this are refused.
pub const MAX_FFT: u64 = 10_000_000;

/// Sizes of one job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct JobSize {
    pub dofs: u64,
    pub frequencies: u64,
    pub fft_length: u64,
    pub excitations: u64,
    pub steps: u64,
    /// Bytes of its Green's set (upper bound), of building it per thread, of the job.
    pub set_bytes: u64,
    pub build_bytes: u64,
    pub job_bytes: u64,
}

/// The sizes of one job (module docs).
pub fn job_size(f: &StudyFile) -> JobSize {
    let s = GreenSettings::from_simulation(&f.simulation);
    let dt = s.dt;
    let n = fit(s.period_s / dt);
    let nf = fit((s.cutoff_hz * s.period_s).floor() + 1.0).min(n / 2 + 1);
    let causal = 3 * n / 4;
    let speed = Motion::from_config(&f.vehicle, &f.simulation).speed_m_per_s;
    let steps = fit(f.simulation.section_length_m / (speed * dt)) + 1;
    let t = &f.track;
    let (dofs, exc, set_samples, lu) = match t.kind {
        TrackKind::Lumped => (1, 1, causal, 0),
        TrackKind::Fe => {
            let elements = (t.bays as f64) * (t.elements_per_bay as f64);
            let dofs = 2.0 * (elements - 1.0) + (t.bays as f64 - 1.0);
            let h = t.sleeper_spacing_m / t.elements_per_bay as f64;
            let span = f.simulation.section_length_m + 2.0 * f.simulation.lead_in_m;
            let exc = (span / h).floor() + 1.0;
            let reach = (s.max_speed * causal as f64 * dt / h).ceil() + 1.0;
            let r = reach.min(elements + 1.0);
            // Σ_{|r|≤R} (C − c_r), c_r = (|r| − 1) h / (V_max Δt), each term ≥ 0.
            let lag_per_node = h / (s.max_speed * dt);
            // The terms are positive for k − 1 < C / a (a = lags per node): K of them.
            let c = causal as f64;
            let k = r.min((c / lag_per_node).floor() + 1.0);
            let per_side = k * c - lag_per_node * k * (k - 1.0) / 2.0;
            let samples = exc * (causal as f64 + 2.0 * per_side);
            let cols = 16.0 * (2.0 * r + 1.0) * nf as f64 * 16.0;
            (
                fit(dofs),
                fit(exc),
                fit(samples),
                fit(cols + 13.0 * dofs * 16.0),
            )
        }
    };
    let set_bytes = set_samples.saturating_mul(2);
    let build_bytes = lu.saturating_add(n.saturating_mul(4 * 8));
    let record = steps.max(fit(2.0 / dt));
    let every = f.simulation.output_every.max(1) as u64;
    let job_bytes = steps
        .saturating_mul(11 * 8)
        .saturating_add((steps / every).saturating_mul(7 * 8))
        .saturating_add(exc.saturating_mul(causal).saturating_mul(8))
        .saturating_add(record.saturating_mul(4 * 16));
    JobSize {
        dofs,
        frequencies: nf,
        fft_length: n,
        excitations: exc,
        steps,
        set_bytes,
        build_bytes,
        job_bytes,
    }
}

/// What tells the jobs' Green's sets apart: the swept values of `[track]` and
/// `[simulation]` (the rest of those tables is the same for every job). A swept field that
/// does not change the set (e.g. `simulation.output_every`) counts a set too many, which
/// errs on the side of memory.
fn set_key(swept: &[(String, toml::Value)]) -> [u8; 32] {
    let mut h = blake3::Hasher::new();
    for (path, value) in swept {
        if path.starts_with("track.") || path.starts_with("simulation.") {
            h.update(path.as_bytes());
            h.update(b"=");
            h.update(value.to_string().as_bytes());
            h.update(b"\n");
        }
    }
    *h.finalize().as_bytes()
}

/// A non-negative float as a count, saturating (NaN → 0).
fn fit(x: f64) -> u64 {
    if x.is_nan() || x <= 0.0 {
        0
    } else if x >= u64::MAX as f64 {
        u64::MAX
    } else {
        x as u64
    }
}

/// The estimate of a whole study (or shard).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Estimate {
    pub jobs: usize,
    pub threads: usize,
    /// Distinct Green's sets (tracks and Green's settings).
    pub sets: usize,
    /// Smallest and largest over the jobs.
    pub dofs: (u64, u64),
    pub frequencies: (u64, u64),
    pub steps: (u64, u64),
    /// Largest over the jobs.
    pub set_bytes: u64,
    pub build_bytes: u64,
    pub job_bytes: u64,
    /// The job with the most steps, degrees of freedom and FFT samples (index, size), for
    /// the limits' messages.
    pub largest: Option<(usize, JobSize)>,
    set_keys: HashSet<[u8; 32]>,
}

impl Estimate {
    /// An empty estimate for a run on `threads` threads.
    pub fn new(threads: usize) -> Self {
        Self {
            threads: threads.max(1),
            dofs: (u64::MAX, 0),
            frequencies: (u64::MAX, 0),
            steps: (u64::MAX, 0),
            ..Self::default()
        }
    }

    /// Adds job `index` with study `f` and swept values `swept` (dotted path, value).
    pub fn add(&mut self, index: usize, f: &StudyFile, swept: &[(String, toml::Value)]) {
        let size = job_size(f);
        self.jobs += 1;
        let span = |r: &mut (u64, u64), v: u64| *r = (r.0.min(v), r.1.max(v));
        span(&mut self.dofs, size.dofs);
        span(&mut self.frequencies, size.frequencies);
        span(&mut self.steps, size.steps);
        self.set_bytes = self.set_bytes.max(size.set_bytes);
        self.build_bytes = self.build_bytes.max(size.build_bytes);
        self.job_bytes = self.job_bytes.max(size.job_bytes);
        self.set_keys.insert(set_key(swept));
        self.sets = self.set_keys.len();
        let worse = |a: &JobSize, b: &JobSize| {
            (a.steps, a.dofs, a.fft_length) > (b.steps, b.dofs, b.fft_length)
        };
        if self.largest.as_ref().is_none_or(|(_, l)| worse(&size, l)) {
            self.largest = Some((index, size));
        }
    }

    /// Memory of the run (module docs).
    pub fn run_bytes(&self) -> u64 {
        let alive = (self.threads as u64 + 1).min(self.sets.max(1) as u64);
        alive.saturating_mul(self.set_bytes).saturating_add(
            (self.threads as u64).saturating_mul(self.build_bytes.saturating_add(self.job_bytes)),
        )
    }

    /// The estimate as `check` prints it.
    pub fn report(&self, limit: Option<&MemoryLimit>) -> String {
        let range = |(lo, hi): (u64, u64)| {
            if lo == hi {
                lo.to_string()
            } else {
                format!("{lo} … {hi}")
            }
        };
        let mut out = format!(
            "resources (estimate): {} Green's set{} ({} degrees of freedom, {} frequencies); \
             {} steps per job\n  memory: Green's set ≤ {}, building it ≤ {} per thread, a job ≤ {}; \
             the run on {} thread{} ≤ {}",
            self.sets,
            if self.sets == 1 { "" } else { "s" },
            range(self.dofs),
            range(self.frequencies),
            range(self.steps),
            bytes(self.set_bytes),
            bytes(self.build_bytes),
            bytes(self.job_bytes),
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            bytes(self.run_bytes()),
        );
        if let Some(l) = limit {
            out.push_str(&format!(" (limit {}: {})", bytes(l.bytes), l.source));
        }
        out.push('\n');
        out
    }
}

/// A byte count for people: 1.5 GB, 820 kB (decimal units).
pub fn bytes(n: u64) -> String {
    let x = n as f64;
    for (unit, size) in [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)] {
        if x >= size {
            return format!("{:.1} {unit}", x / size);
        }
    }
    format!("{n} B")
}

/// The memory a run may use, and where the figure comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct MemoryLimit {
    pub bytes: u64,
    /// `--max-memory` or `MemAvailable`.
    pub source: String,
}

impl MemoryLimit {
    /// `MemAvailable` of `/proc/meminfo` (Linux); `None` where unknown.
    pub fn available() -> Option<Self> {
        let text = std::fs::read_to_string("/proc/meminfo").ok()?;
        Some(Self {
            bytes: mem_available(&text)?,
            source: "MemAvailable in /proc/meminfo; set --max-memory to change".into(),
        })
    }
}

/// The `MemAvailable:` line of `/proc/meminfo` text, in bytes.
pub(crate) fn mem_available(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb.saturating_mul(1024))
}

/// A `--max-memory` value: a number with an optional binary unit (`512M`, `8G`, `1.5GiB`,
/// `2T`; K, M, G, T are powers of 1024, with or without `B`/`iB`; no unit: bytes).
pub fn parse_memory(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let value: f64 = num
        .parse()
        .map_err(|_| format!("`{text}` is not a size such as 8G, 512M or 2000000000"))?;
    let power = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "k" | "kb" | "kib" => 1,
        "m" | "mb" | "mib" => 2,
        "g" | "gb" | "gib" => 3,
        "t" | "tb" | "tib" => 4,
        other => {
            return Err(format!(
                "unknown unit `{other}` in `{text}`: use K, M, G or T"
            ))
        }
    };
    let bytes = value * 1024f64.powi(power);
    if !(bytes.is_finite() && bytes >= 1.0) {
        return Err(format!("`{text}` must be a positive size"));
    }
    Ok(bytes.min(u64::MAX as f64) as u64)
}

/// What a run is held to.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// `None`: no memory limit (unknown available memory and no `--max-memory`).
    pub memory: Option<MemoryLimit>,
}

impl Default for Limits {
    /// The machine's available memory.
    fn default() -> Self {
        Self {
            memory: MemoryLimit::available(),
        }
    }
}

impl Limits {
    /// Why `estimate` cannot be run, bounds or memory (the estimate and the limit in
    /// words), if so.
    pub fn refuse(&self, estimate: &Estimate) -> Option<String> {
        self.refuse_bounds(estimate)
            .or_else(|| self.refuse_memory(estimate))
    }

    /// A job above the bounds on steps, degrees of freedom or FFT length, in words.
    pub fn refuse_bounds(&self, estimate: &Estimate) -> Option<String> {
        if let Some((index, size)) = &estimate.largest {
            let bounds = [
                ("time steps", size.steps, MAX_STEPS, "a shorter simulation.section_length_m, a higher speed or a longer simulation.time_step_us"),
                ("degrees of freedom", size.dofs, MAX_DOFS, "fewer track.bays or track.elements_per_bay"),
                ("FFT samples per Green's function", size.fft_length, MAX_FFT, "a shorter simulation.green_duration_s or a longer simulation.time_step_us"),
            ];
            for (what, value, max, fix) in bounds {
                if value > max {
                    return Some(format!(
                        "job {index} needs {value} {what}, above the bound of {max}: use {fix}"
                    ));
                }
            }
        }
        None
    }

    /// A run above the memory limit, in words.
    pub fn refuse_memory(&self, estimate: &Estimate) -> Option<String> {
        let limit = self.memory.as_ref()?;
        let need = estimate.run_bytes();
        (need > limit.bytes).then(|| {
            format!(
                "the run needs an estimated {} (Green's set ≤ {}, building it ≤ {} per thread, a job ≤ {}, on {} threads), above the limit of {} ({}); use fewer --threads, a smaller study, or raise --max-memory",
                bytes(need),
                bytes(estimate.set_bytes),
                bytes(estimate.build_bytes),
                bytes(estimate.job_bytes),
                estimate.threads,
                bytes(limit.bytes),
                limit.source
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_of_the_reference_job() {
        let f = StudyFile::default();
        let s = job_size(&f);
        // 140 bays × 10 elements: 2·1399 + 139 degrees of freedom.
        assert_eq!(s.dofs, 2937);
        // T_g = 0.2 s, Δt = 20 µs: N = 10000; 8 kHz · 0.2 s + 1 = 1601 frequencies.
        assert_eq!((s.fft_length, s.frequencies), (10_000, 1601));
        // 10 m at 100 km/h in steps of 20 µs.
        assert_eq!(s.steps, 18_001);
        // (10 + 2·3) m / 0.06 m + 1 excitations.
        assert_eq!(s.excitations, 267);
        assert!(s.set_bytes > 0 && s.job_bytes > 0 && s.build_bytes > 0);
    }

    #[test]
    fn absurd_values_are_refused_before_they_overflow() {
        let limits = Limits { memory: None };
        let refused = |f: StudyFile| {
            let mut e = Estimate::new(2);
            e.add(0, &f, &[]);
            limits.refuse(&e)
        };
        assert_eq!(refused(StudyFile::default()), None);
        let mut f = StudyFile::default();
        f.track.elements_per_bay = 1_000_000;
        assert!(refused(f).unwrap().contains("degrees of freedom"));
        let mut f = StudyFile::default();
        f.track.bays = 1_000_000_000;
        assert!(refused(f).unwrap().contains("degrees of freedom"));
        let mut f = StudyFile::default();
        f.vehicle.speed_kmh = 0.001;
        assert!(refused(f).unwrap().contains("time steps"));
        let mut f = StudyFile::default();
        f.simulation.section_length_m = 1e9;
        assert!(refused(f).unwrap().contains("time steps"));
        let mut f = StudyFile::default();
        f.simulation.time_step_us = 0.003;
        assert!(refused(f).unwrap().contains("above the bound"));
        let mut f = StudyFile::default();
        f.simulation.time_step_us = 0.01; // 1.8·10⁷ FFT samples, 1.8·10⁷ steps
        assert!(refused(f).unwrap().contains("FFT samples"));
    }

    #[test]
    fn the_memory_limit_names_estimate_and_limit() {
        let mut e = Estimate::new(2);
        e.add(0, &StudyFile::default(), &[]);
        let small = Limits {
            memory: Some(MemoryLimit {
                bytes: 1_000_000,
                source: "--max-memory".into(),
            }),
        };
        let why = small.refuse(&e).unwrap();
        assert!(
            why.contains("above the limit of 1.0 MB (--max-memory)"),
            "{why}"
        );
        let big = Limits {
            memory: Some(MemoryLimit {
                bytes: u64::MAX,
                source: "--max-memory".into(),
            }),
        };
        assert_eq!(big.refuse(&e), None);
    }

    #[test]
    fn memory_sizes_and_meminfo() {
        assert_eq!(parse_memory("512").unwrap(), 512);
        assert_eq!(parse_memory("2K").unwrap(), 2048);
        assert_eq!(parse_memory("8G").unwrap(), 8 << 30);
        assert_eq!(parse_memory("1.5GiB").unwrap(), 3 << 29);
        assert_eq!(parse_memory(" 3 mb ").unwrap(), 3 << 20);
        assert!(parse_memory("lots").is_err());
        assert!(parse_memory("5X").is_err());
        assert!(parse_memory("0").is_err());
        let text = "MemTotal:       24000000 kB\nMemAvailable:   20000000 kB\n";
        assert_eq!(mem_available(text), Some(20_000_000 * 1024));
        assert_eq!(mem_available("MemTotal: 1 kB\n"), None);
    }
}
