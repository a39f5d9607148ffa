//! Stationary Green's functions of the track (docs/model.md §3), speed independent.
//!
//! `h_ij(m)` is the rail displacement at node i, m time steps after a unit *triangular*
//! force pulse (peak 1 N, base 2Δt, i.e. linear interpolation of the force between
//! samples) at node j. Its spectrum is the receptance times the pulse spectrum
//! $P(\omega) = \Delta t\,\mathrm{sinc}^2(\omega\Delta t/2)$, so
//!
//! $$ h_{ij}(m) = \frac{1}{N}\sum_{k} \alpha_{ij}(\omega_k)\,\mathrm{sinc}^2\!\Big(\frac{\omega_k\Delta t}{2}\Big)\,w_k\,e^{j\omega_k m\Delta t},
//!    \qquad \omega_k = 2\pi k/T_g,\; N = T_g/\Delta t, $$
//!
//! a real inverse FFT (realfft over rustfft) of the receptances sampled at $\Delta f = 1/T_g$
//! from 0 to the cutoff, with the raised-cosine taper $w_k$ from `taper_start` to `cutoff`
//! so that no Gibbs ringing remains. A force history $F_k$ then gives
//! $z_i(n) = \sum_k F_k h_{ij}(n-k)$ exactly for piecewise-linear forces, with
//! $\sum_m h_{ij}(m) = \alpha_{ij}(0)$ (the static compliance) and $h_{ij}(m < 0) = 0$.
//!
//! Storage ("decay-based truncation in time and space"): for excitation node j and response
//! offset r (node j + r), only lags $m \in [c_r, e_{jr})$ are kept, where
//! $c_r = \lfloor(|r|-1)h/(v_{max}\Delta t)\rfloor$ is the first lag at which a contact moving
//! at up to $v_{max}$ can be within one element of that node (earlier samples are never
//! used), and $e_{jr}$ the first lag after which the tail energy is below
//! `tol × (point-response energy at j)`. Offsets whose whole usable part is below that are
//! not stored; the half-width R and the duration are found on probe excitations first.
//!
//! **End taper.** A stored function is not cut off abruptly at $e_{jr}$: it is brought to
//! zero by a raised cosine over the last quarter of its stored lags,
//!
//! $$ w(m) = \tfrac12\big(1 + \cos(\pi (m - m_1 + \tfrac12)/(e - m_1))\big),\qquad
//!    m_1 = e - \lceil (e - c_r)/4 \rceil \le m < e . $$
//!
//! An abrupt cut is a step of height $h(e)$ whose spectrum falls only as $1/\omega$: at the
//! wheel–rail contact resonance (0.5–1 kHz), far above the track's own resonances that
//! dominate the tail, it changes the rail's receptance by as much as the track's small
//! dissipation there. On the lumped reference track at the default tolerance (cut at 41 ms)
//! an abrupt cut halves the decay rate of the coupled contact resonance after an impact
//! (23 s⁻¹ instead of 50 s⁻¹, both from a linear wheel–contact–track loop); the taper keeps it
//! within 4 % (48 s⁻¹). The stored range is lengthened until the tapered function leaves out
//! no more than the tolerance (`stored_part`; about 10 % more lags than the abrupt cut on
//! the lumped track). The static part that the truncation and the
//! taper leave out is restored smoothly by the moving Green's function
//! ([`super::MovingGreen::from_stationary`]).
//!
//! Values are stored as 16-bit integers with one f32 scale per function (the function's
//! peak / 32767): a relative resolution of 3·10⁻⁵ of each function's peak, far below the
//! model's accuracy, at half the size of f32 storage.
//! [`GreenInfo`] reports the duration, the energy left out, the energy in the second half of
//! the FFT period (aliasing and the taper's precursor: "nothing before t = 0") and the
//! static error $\max_j |\sum_m h_{jj} - \alpha_{jj}(0)|/\alpha_{jj}(0)$.

use crate::study::SimulationConfig;
use crate::track::blocks::{Layout, LANES};
use crate::track::{FeTrack, NodeBlocks, TrackModel, Transfers};
use crate::{Error, Result};
use num_complex::Complex64 as C64;
use rayon::prelude::*;
use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Version of the serialised stationary set; bump when the bytes or their meaning change.
pub const GREEN_FORMAT_VERSION: u32 = 4;

/// Discretisation of the Green's functions (from `[simulation]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GreenSettings {
    /// Time step Δt (s).
    pub dt: f64,
    /// FFT period T_g (s).
    pub period_s: f64,
    /// Receptances are zero above this frequency (Hz).
    pub cutoff_hz: f64,
    /// Start of the raised-cosine taper (Hz).
    pub taper_start_hz: f64,
    /// Relative tail energy left out of each stored function.
    pub energy_tolerance: f64,
    /// Highest contact speed served (m/s).
    pub max_speed: f64,
    /// Excitation positions: every rail node in [x_min, x_max] (m from the TCP).
    pub x_min: f64,
    pub x_max: f64,
}

impl GreenSettings {
    /// Settings from the simulation table: the section plus its lead-in at both ends.
    pub fn from_simulation(sim: &SimulationConfig) -> Self {
        let half = 0.5 * sim.section_length_m + sim.lead_in_m;
        Self {
            dt: sim.time_step_us * 1e-6,
            period_s: sim.green_duration_s,
            cutoff_hz: sim.green_cutoff_hz,
            taper_start_hz: sim.green_taper_start_hz,
            energy_tolerance: sim.green_energy_tolerance,
            max_speed: sim.green_max_speed_kmh / 3.6,
            x_min: sim.section_center_m - half,
            x_max: sim.section_center_m + half,
        }
    }

    /// FFT length N (even).
    pub fn n_fft(&self) -> usize {
        let n = (self.period_s / self.dt).round() as usize;
        n + n % 2
    }

    /// Number of frequencies computed, k = 0..n_freq (Δf = 1/T_g up to the cutoff).
    pub fn n_freq(&self) -> usize {
        let k = (self.cutoff_hz * self.n_fft() as f64 * self.dt).floor() as usize;
        (k + 1).min(self.n_fft() / 2)
    }

    /// Frequency of bin k (Hz).
    pub fn freq(&self, k: usize) -> f64 {
        k as f64 / (self.n_fft() as f64 * self.dt)
    }

    /// Decay η (1/s) of the exponential window: the receptances are evaluated at
    /// $\omega_k - j\eta$, i.e. the inverse FFT gives $h(t)e^{-\eta t}$, which has decayed
    /// by 60 dB over one period, so what would wrap around (aliasing) is 60 dB weaker;
    /// the result is multiplied by $e^{\eta t}$ (Kausel & Roësset, "Frequency domain
    /// analysis of undamped systems", J. Eng. Mech. 118, 1992).
    pub fn eta(&self) -> f64 {
        1000f64.ln() / (self.n_fft() as f64 * self.dt)
    }

    /// Complex frequency of bin k (rad/s).
    pub fn omega(&self, k: usize) -> C64 {
        C64::new(2.0 * PI * self.freq(k), -self.eta())
    }

    /// Lags `0 .. causal_len()` are t ≥ 0; the rest of the period holds t < 0.
    pub fn causal_len(&self) -> usize {
        3 * self.n_fft() / 4
    }

    /// Pulse spectrum over Δt, $\mathrm{sinc}^2(\omega\Delta t/2)$ at the complex frequency,
    /// times the raised-cosine taper $w(f)$.
    pub fn weight(&self, k: usize) -> C64 {
        let f = self.freq(k);
        let z = self.omega(k) * (0.5 * self.dt);
        let sinc2 = if z.norm() < 1e-8 {
            C64::new(1.0, 0.0)
        } else {
            (z.sin() / z).powi(2)
        };
        let w = if f <= self.taper_start_hz {
            1.0
        } else if f >= self.cutoff_hz {
            0.0
        } else {
            0.5 * (1.0
                + (PI * (f - self.taper_start_hz) / (self.cutoff_hz - self.taper_start_hz)).cos())
        };
        sinc2 * w
    }

    fn check(&self) -> Result<()> {
        let bad =
            |field: &str, why: String| Err(Error::input("", format!("simulation.{field}"), why));
        if self.dt.is_nan() || self.dt <= 0.0 {
            return bad("time_step_us", "must be > 0".into());
        }
        if self.cutoff_hz > 0.5 / self.dt {
            return bad(
                "time_step_us",
                format!("time step too coarse for the frequency range: 1/(2Δt) = {:.0} Hz < cutoff {} Hz", 0.5 / self.dt, self.cutoff_hz),
            );
        }
        if self.n_fft() < 16 {
            return bad("green_duration_s", "shorter than 16 time steps".into());
        }
        Ok(())
    }
}

/// How a stationary set was truncated, and what it left out.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GreenInfo {
    /// Longest stored function (s).
    pub duration_s: f64,
    /// Largest relative energy left out of any function (tails and unstored offsets).
    pub energy_left_out: f64,
    /// Largest relative energy in the second half of the FFT period (acausal or aliased).
    pub noncausal_energy: f64,
    /// Half-width of the stored responses around each excitation (m).
    pub window_m: f64,
    /// Largest relative error of the stored point functions' sum against α_jj(0).
    pub static_error: f64,
    /// Excitation positions, offsets per excitation, stored samples.
    pub n_excitations: usize,
    pub n_offsets: usize,
    pub stored_samples: usize,
}

/// One stored function: lags `start .. start + len` at `data[offset ..]`, value =
/// `data[i] · scale`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Entry {
    pub(crate) start: u32,
    pub(crate) len: u32,
    pub(crate) scale: f32,
    pub(crate) offset: u64,
}

/// A stored function, borrowed: `value(i) = data[i] · scale` at lag `start + i`.
#[derive(Debug, Clone, Copy)]
pub struct StoredFunction<'a> {
    pub start: usize,
    pub scale: f64,
    pub data: &'a [i16],
}

impl StoredFunction<'_> {
    /// Number of stored lags.
    pub fn len(&self) -> usize {
        self.data.len()
    }
    /// Nothing stored.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    /// The i-th stored value (lag `start + i`), m/N.
    pub fn get(&self, i: usize) -> f64 {
        self.data[i] as f64 * self.scale
    }
    /// All stored values, m/N.
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.data.iter().map(move |&q| q as f64 * self.scale)
    }
}

/// Quantises a function to 16 bits with its own scale.
pub(crate) fn quantise(v: &[f64]) -> (f32, Vec<i16>) {
    let peak = v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    if peak == 0.0 {
        return (0.0, vec![0; v.len()]);
    }
    let scale = (peak / 32767.0) as f32;
    let inv = 1.0 / scale as f64;
    (
        scale,
        v.iter()
            .map(|&x| (x * inv).round().clamp(-32767.0, 32767.0) as i16)
            .collect(),
    )
}

/// The stationary set: excitation nodes `x0 + e·dx`, responses at offsets −R…R nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct StationaryGreen {
    pub dt: f64,
    /// Position of the first excitation node (m).
    pub x0: f64,
    /// Node spacing (m); meaningless for a lumped track.
    pub dx: f64,
    pub n_exc: usize,
    /// Half-width R in nodes.
    pub max_offset: usize,
    /// Number of lags covering every stored function.
    pub n_lags: usize,
    /// A lumped track: one excitation, offset 0, valid everywhere.
    pub uniform: bool,
    /// Static point compliance α_jj(0) of each excitation node (m/N), from K directly.
    pub static_point: Vec<f64>,
    pub info: GreenInfo,
    pub(crate) entries: Vec<Entry>,
    pub(crate) data: Vec<i16>,
    /// $\alpha_{jj}(0) - \sum_m h_{jj}(m)$ per excitation: the static part the truncation
    /// left out of each point function (derived from the rest when the set is made or
    /// decoded; every moving function adds it back, [`super::MovingGreen`]).
    pub(crate) point_remainder: Vec<f64>,
}

impl StationaryGreen {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_parts(
        dt: f64,
        x0: f64,
        dx: f64,
        n_exc: usize,
        max_offset: usize,
        n_lags: usize,
        uniform: bool,
        static_point: Vec<f64>,
        info: GreenInfo,
        entries: Vec<Entry>,
        data: Vec<i16>,
    ) -> Self {
        Self {
            static_point,
            dt,
            x0,
            dx,
            n_exc,
            max_offset,
            n_lags,
            uniform,
            info,
            entries,
            data,
            point_remainder: Vec::new(),
        }
        .with_remainders()
    }

    /// Fills [`Self::point_remainder`] from the stored point functions (summed in lag order).
    fn with_remainders(mut self) -> Self {
        self.point_remainder = (0..self.n_exc)
            .map(|e| self.static_point[e] - self.function(e, 0).values().sum::<f64>())
            .collect();
        self
    }

    /// The static part left out of excitation e's point function (m/N).
    pub fn point_remainder(&self, e: usize) -> f64 {
        self.point_remainder[e]
    }

    /// Position of excitation node e (m).
    pub fn x_exc(&self, e: usize) -> f64 {
        self.x0 + e as f64 * self.dx
    }

    /// Bytes the set occupies in memory (and, within a few hundred bytes, on disk).
    pub fn bytes(&self) -> usize {
        self.data.len() * 2 + self.entries.len() * 12
    }

    /// The stored part of $h_{j+r,j}$.
    pub fn function(&self, e: usize, r: isize) -> StoredFunction<'_> {
        if r.unsigned_abs() > self.max_offset {
            return StoredFunction {
                start: 0,
                scale: 0.0,
                data: &[],
            };
        }
        let en =
            self.entries[e * (2 * self.max_offset + 1) + (r + self.max_offset as isize) as usize];
        StoredFunction {
            start: en.start as usize,
            scale: en.scale as f64,
            data: &self.data[en.offset as usize..en.offset as usize + en.len as usize],
        }
    }

    /// $h_{j+r,j}(m)$, zero where not stored.
    pub fn value(&self, e: usize, r: isize, m: usize) -> f64 {
        let f = self.function(e, r);
        if m >= f.start && m < f.start + f.len() {
            f.get(m - f.start)
        } else {
            0.0
        }
    }

    /// Computes the set for a track.
    pub fn compute(track: &TrackModel, s: &GreenSettings) -> Result<Self> {
        s.check()?;
        match track {
            TrackModel::Lumped(l) => {
                let alpha: Vec<C64> = (0..s.n_freq())
                    .map(|k| l.receptance_complex(s.omega(k)))
                    .collect();
                let g = Inverse::new(s).apply(&alpha)?;
                let (e_pt, tail) = energies(&g, s);
                let limit = s.energy_tolerance * e_pt;
                let (kept, left) = stored_part(&g, &tail, 0, limit, s.causal_len());
                let end = kept.len();
                let (scale, data) = quantise(&kept);
                let stat = data.iter().map(|&q| q as f64 * scale as f64).sum::<f64>();
                let info = GreenInfo {
                    duration_s: end as f64 * s.dt,
                    energy_left_out: left / e_pt,
                    noncausal_energy: noncausal(&g, s),
                    window_m: 0.0,
                    static_error: ((stat - l.receptance(0.0).re) / l.receptance(0.0).re).abs(),
                    n_excitations: 1,
                    n_offsets: 1,
                    stored_samples: end,
                };
                Ok(Self {
                    dt: s.dt,
                    x0: 0.0,
                    dx: 1.0,
                    n_exc: 1,
                    max_offset: 0,
                    n_lags: end,
                    uniform: true,
                    static_point: vec![l.receptance(0.0).re],
                    info,
                    entries: vec![Entry {
                        start: 0,
                        len: end as u32,
                        scale,
                        offset: 0,
                    }],
                    data,
                    point_remainder: Vec::new(),
                }
                .with_remainders())
            }
            TrackModel::Fe(t) => compute_fe(t, s),
        }
    }
}

/// Tail energies over the causal part: `tail[m] = Σ_{causal > t ≥ m} g²`, and the total.
/// The suffix sums run over the four quarters of the range at once (four independent
/// chains of additions instead of one), each quarter then raised by the energy after it.
fn energies(g: &[f64], s: &GreenSettings) -> (f64, Vec<f64>) {
    const W: usize = 4;
    let n = s.causal_len();
    let mut tail = vec![0.0; n + 1];
    let q = n.div_ceil(W);
    let mut acc = [0.0f64; W];
    for k in (0..q).rev() {
        for (w, a) in acc.iter_mut().enumerate() {
            let m = w * q + k;
            if m < n {
                *a += g[m] * g[m];
                tail[m] = *a;
            }
        }
    }
    let mut after = 0.0;
    for w in (0..W).rev() {
        let (lo, hi) = ((w * q).min(n), ((w + 1) * q).min(n));
        if w + 1 < W {
            for t in &mut tail[lo..hi] {
                *t += after;
            }
        }
        after += acc[w];
    }
    (tail[0], tail)
}

/// Energy at negative times (the end of the period) relative to the whole.
fn noncausal(g: &[f64], s: &GreenSettings) -> f64 {
    let all: f64 = g.iter().map(|v| v * v).sum();
    let late: f64 = g[s.causal_len()..].iter().map(|v| v * v).sum();
    if all > 0.0 {
        late / all
    } else {
        0.0
    }
}

/// First lag of the end taper of a function stored on lags c … end − 1: its last quarter,
/// m₁ = end − ⌈(end − c)/4⌉.
fn taper_start(c: usize, end: usize) -> usize {
    end - (end - c).div_ceil(4)
}

/// The end-taper weights of lags m₁ … end − 1 (module docs), ½(1 + cos θ_k) with
/// θ_k = π(k + ½)/(end − m₁), the cosines by rotation (one complex multiplication per lag
/// instead of a cosine; rounding grows by about 10⁻¹⁶ per lag).
fn taper_weights(m1: usize, end: usize) -> impl Iterator<Item = f64> {
    let d = PI / (end - m1) as f64;
    let (sd, cd) = d.sin_cos();
    let (mut s, mut c) = (0.5 * d).sin_cos();
    (m1..end).map(move |_| {
        let w = 0.5 * (1.0 + c);
        (c, s) = (c * cd - s * sd, s * cd + c * sd);
        w
    })
}

/// `g[c..end]` with the end taper of the module docs.
fn tapered(g: &[f64], c: usize, end: usize) -> Vec<f64> {
    let m1 = taper_start(c, end);
    let mut out = g[c..m1].to_vec();
    out.extend(
        g[m1..end]
            .iter()
            .zip(taper_weights(m1, end))
            .map(|(v, w)| v * w),
    );
    out
}

/// Energy that the function stored on lags c … end − 1 with its end taper leaves out
/// (besides the lags before c): Σ g²(1 − w)² over the taper plus the tail after `end`
/// (`tail[m]` = Σ_{k ≥ m} g², [`energies`]).
fn left_out(g: &[f64], tail: &[f64], c: usize, end: usize) -> f64 {
    let m1 = taper_start(c, end);
    let taper: f64 = g[m1..end]
        .iter()
        .zip(taper_weights(m1, end))
        .map(|(v, w)| (v * (1.0 - w)).powi(2))
        .sum();
    taper + tail[end]
}

/// The stored part of a function kept from lag c, with the energy it leaves out besides
/// the lags before c: the tapered function ([`tapered`]) on c … end − 1, where `end` is the
/// smallest (to a bisection step of 1/64 of the span) at which it leaves out at most `limit`
/// ([`left_out`]), so that the tolerance keeps its meaning with the taper. That end lies
/// between the lag e₀ where the untapered tail falls below `limit` ([`truncation_end`]) and
/// e₀ + (e₀ − c)/3, where the whole taper lies beyond e₀ and the bound holds. A function
/// whose taper would not fit in the causal part of the period (a far response that arrives
/// late in it) is kept untapered on c … e₀ − 1, as without the taper.
fn stored_part(g: &[f64], tail: &[f64], c: usize, limit: f64, causal: usize) -> (Vec<f64>, f64) {
    let e0 = truncation_end(tail, c, limit).max(c + 1);
    let ok = |end: usize| left_out(g, tail, c, end) <= limit;
    let mut hi = e0 + (e0 - c).div_ceil(3);
    if hi > causal || !ok(hi) {
        return (g[c..e0].to_vec(), tail[e0]);
    }
    let mut lo = e0;
    if !ok(lo) {
        let step = (e0 - c).div_ceil(64).max(1);
        while hi - lo > step {
            let mid = lo + (hi - lo) / 2;
            if ok(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        lo = hi;
    }
    (tapered(g, c, lo), left_out(g, tail, c, lo))
}

/// First lag ≥ `from` whose tail energy is ≤ `limit` (the stored range ends there).
fn truncation_end(tail: &[f64], from: usize, limit: f64) -> usize {
    (from..tail.len())
        .find(|&m| tail[m] <= limit)
        .unwrap_or(tail.len() - 1)
}

/// The inverse transform of one column of receptances ([`Inverse::apply`]), with what
/// does not depend on the column computed once per set: the FFT plan, the pulse-and-taper
/// weights $\mathrm{sinc}^2 w_k$ ([`GreenSettings::weight`]) and the exponential window
/// $e^{\eta t_m}/N$ that undoes the complex frequency. The same numbers as computing them
/// per column (the same operations on the same values), without the per-column cost
/// (a planner, a complex sine and an exponential per frequency and lag, about a quarter of
/// the set's build time).
struct Inverse {
    c2r: std::sync::Arc<dyn realfft::ComplexToReal<f64>>,
    weights: Vec<C64>,
    window: Vec<f64>,
    causal: usize,
}

impl Inverse {
    fn new(s: &GreenSettings) -> Self {
        let n = s.n_fft();
        let c2r = RealFftPlanner::<f64>::new().plan_fft_inverse(n);
        let weights = (0..c2r.complex_len()).map(|k| s.weight(k)).collect();
        let (inv_n, eta_dt, causal) = (1.0 / n as f64, s.eta() * s.dt, s.causal_len());
        let window = (0..n)
            .map(|m| {
                let t = if m < causal {
                    m as f64
                } else {
                    m as f64 - n as f64
                };
                inv_n * (eta_dt * t).exp()
            })
            .collect();
        Self {
            c2r,
            weights,
            window,
            causal,
        }
    }

    /// $h(m)$ from receptances at the complex frequencies `s.omega(k)` (k < n_freq, zero
    /// above): real inverse FFT of `alpha[k]·weight(k)`, scaled by 1/N, times $e^{\eta t}$
    /// (t taken negative in the last quarter of the period), precursor added at t = 0.
    fn apply(&self, alpha: &[C64]) -> Result<Vec<f64>> {
        let mut spec = self.c2r.make_input_vec();
        for ((x, a), w) in spec.iter_mut().zip(alpha).zip(&self.weights) {
            *x = *a * *w;
        }
        spec[0].im = 0.0;
        let last = spec.len() - 1;
        spec[last] = C64::new(0.0, 0.0);
        let mut out = self.c2r.make_output_vec();
        self.c2r
            .process(&mut spec, &mut out)
            .map_err(|e| Error::Numerical(format!("inverse FFT: {e}")))?;
        for (v, w) in out.iter_mut().zip(&self.window) {
            *v *= w;
        }
        // The taper's small precursor (t < 0) is lumped at t = 0 rather than dropped, which
        // keeps the static sum and the low-frequency content of the causal function.
        let precursor: f64 = out[self.causal..].iter().sum();
        out[0] += precursor;
        Ok(out)
    }
}

/// First lag at which a contact at speed ≤ v_max can be within one element of offset r.
fn cone_start(r: isize, s: &GreenSettings, h: f64) -> usize {
    let d = (r.unsigned_abs() as f64 - 1.0).max(0.0) * h;
    (d / (s.max_speed * s.dt)).floor() as usize
}

/// Receptance columns of unit vertical loads at rail nodes `loads`, responses at
/// `load ± r` nodes, at every frequency: `out[load][r + d][k]` (zero off the track). One
/// pair of sweeps per frequency serves every load ([`NodeBlocks::transfers`]); the
/// frequencies are shared out in chunks so that no more than the columns are held.
fn columns(
    blocks: &NodeBlocks,
    s: &GreenSettings,
    loads: &[usize],
    r: usize,
) -> Result<Vec<Vec<Vec<C64>>>> {
    let nf = s.n_freq();
    let width = 2 * r + 1;
    let lo = loads.iter().min().map_or(0, |j| (j - 1).saturating_sub(r));
    let hi = loads.iter().max().map_or(0, |j| j - 1 + r);
    let layout = blocks.layout(lo, hi);
    let chunk = nf
        .div_ceil(8 * rayon::current_num_threads().max(1))
        .next_multiple_of(LANES);
    let parts: Vec<Vec<Vec<Vec<C64>>>> = (0..nf)
        .collect::<Vec<_>>()
        .par_chunks(chunk)
        .map(|ks| -> Result<Vec<Vec<Vec<C64>>>> {
            let trs: Vec<Transfers> = ks
                .iter()
                .map(|&k| blocks.transfers(s.omega(k), &layout))
                .collect::<Result<_>>()?;
            let mut buf = Vec::new();
            let mut part = vec![vec![Vec::with_capacity(ks.len()); width]; loads.len()];
            for (c, &j) in loads.iter().enumerate() {
                propagate(&trs, &layout, j - 1, r, &mut part[c], &mut buf);
            }
            Ok(part)
        })
        .collect::<Result<_>>()?;
    let mut out = vec![vec![Vec::with_capacity(nf); width]; loads.len()];
    for part in parts {
        for (o, p) in out.iter_mut().zip(part) {
            for (oc, pc) in o.iter_mut().zip(p) {
                oc.extend_from_slice(&pc);
            }
        }
    }
    Ok(out)
}

/// Appends to `cols[r + d]` the response at block `jb + d` to a unit load at block `jb` for
/// each frequency of `trs`, [`LANES`] frequencies at a time (the last group padded by
/// repeating its last frequency, whose extra results are dropped).
fn propagate(
    trs: &[Transfers],
    layout: &Layout,
    jb: usize,
    r: usize,
    cols: &mut [Vec<C64>],
    buf: &mut Vec<C64>,
) {
    let width = 2 * r + 1;
    buf.resize(LANES * width, C64::new(0.0, 0.0));
    for group in trs.chunks(LANES) {
        let refs: [&Transfers; LANES] = std::array::from_fn(|g| &group[g.min(group.len() - 1)]);
        Transfers::columns(&refs, layout, jb, r, buf);
        for (d, c) in cols.iter_mut().enumerate() {
            c.extend((0..group.len()).map(|g| buf[g * width + d]));
        }
    }
}

/// One excitation's stored functions: (offset index, first lag, values).
/// One excitation's stored functions: (offset index, first lag, scale, length) and their
/// values one after the other (one allocation per excitation, returned to the system when
/// the set is assembled).
type Stored = (Vec<(usize, usize, f32, usize)>, Vec<i16>);

fn compute_fe(t: &FeTrack, s: &GreenSettings) -> Result<StationaryGreen> {
    let inv = Inverse::new(s);
    let h = t.element_length;
    let i0 = t.nearest_node(s.x_min);
    let i1 = t.nearest_node(s.x_max);
    let exc: Vec<usize> = (i0..=i1).collect();
    let half = s.causal_len();
    // Probes: the widest window a moving contact can use within half the FFT period.
    let r_probe = ((s.max_speed * half as f64 * s.dt / h).ceil() as usize + 1).min(t.nodes_x.len());
    let n_probe = 5.min(exc.len());
    let probes: Vec<usize> = (0..n_probe)
        .map(|p| {
            exc[if n_probe == 1 {
                0
            } else {
                p * (exc.len() - 1) / (n_probe - 1)
            }]
        })
        .collect();
    let blocks = NodeBlocks::new(t)?;
    let probe_cols = columns(&blocks, s, &probes, r_probe)?;
    let probe_res: Vec<(usize, f64)> = probe_cols
        .par_iter()
        .map(|cols| -> Result<(usize, f64)> {
            let g0 = inv.apply(&cols[r_probe])?;
            let (e_pt, _) = energies(&g0, s);
            let limit = s.energy_tolerance * e_pt;
            let mut r_used = 0;
            let mut left = 0.0f64;
            for (ri, col) in cols.iter().enumerate() {
                let r = ri as isize - r_probe as isize;
                let g = inv.apply(col)?;
                let (_, tail) = energies(&g, s);
                let c = cone_start(r, s, h).min(half);
                if tail[c] > limit {
                    r_used = r_used.max(r.unsigned_abs());
                } else {
                    left = left.max(tail[c] / e_pt);
                }
            }
            Ok((r_used, left))
        })
        .collect::<Result<_>>()?;
    drop(probe_cols);
    let r_max = probe_res.iter().map(|p| p.0).max().unwrap_or(0) + 1;
    let unstored_left = probe_res.iter().map(|p| p.1).fold(0.0, f64::max);
    // Main pass: the transfer matrices of the excitations' neighbourhood at every
    // frequency (two sweeps per frequency, kept: ≈ 0.1 MB per frequency on the reference
    // track), then each excitation's columns, transforms and truncation on its own. The
    // numbers do not depend on how the work is shared.
    let layout = blocks.layout((i0 - 1).saturating_sub(r_max), i1 - 1 + r_max);
    let transfers: Vec<Transfers> = (0..s.n_freq())
        .into_par_iter()
        .map(|k| blocks.transfers(s.omega(k), &layout))
        .collect::<Result<_>>()?;
    let statics_tr = blocks.transfers(C64::new(0.0, 0.0), &layout)?;
    let width = 2 * r_max + 1;
    type ExcOut = (Stored, f64, f64, f64, f64);
    let excitation = |j: usize, col: &[Vec<C64>]| -> Result<ExcOut> {
        let zero = C64::new(0.0, 0.0);
        let mut point = [zero];
        statics_tr.column(&layout, j - 1, 0, &mut point);
        let a0 = point[0].re;
        let (mut left, mut acausal, mut stat_err) = (0.0f64, 0.0f64, 0.0f64);
        let g0 = inv.apply(&col[r_max])?;
        let (e_pt, _) = energies(&g0, s);
        let limit = s.energy_tolerance * e_pt;
        let (mut fns, mut vals) = (Vec::new(), Vec::new());
        for (ri, spec) in col.iter().enumerate() {
            let r = ri as isize - r_max as isize;
            let g = inv.apply(spec)?;
            let (_, tail) = energies(&g, s);
            // (late/all)·all/e_pt of the report's definition, i.e. late/e_pt.
            let late: f64 = g[s.causal_len()..].iter().map(|v| v * v).sum();
            acausal = acausal.max(late / e_pt.max(f64::MIN_POSITIVE));
            let c = cone_start(r, s, h).min(half);
            if r != 0 && tail[c] <= limit {
                left = left.max(tail[c] / e_pt);
                continue;
            }
            let (kept, lost) = stored_part(&g, &tail, c, limit, half);
            left = left.max(lost / e_pt);
            if r == 0 {
                let sum: f64 = kept.iter().sum();
                stat_err = stat_err.max(((sum - a0) / a0).abs());
            }
            let (scale, q) = quantise(&kept);
            fns.push((ri, c, scale, q.len()));
            vals.extend_from_slice(&q);
        }
        vals.shrink_to_fit();
        Ok(((fns, vals), a0, left, acausal, stat_err))
    };
    // Excitations in groups of EXC_GROUP: the transfers of LANES frequencies are read once
    // from memory for the whole group (the set of every frequency is far larger than the
    // caches), the group's spectra are the memory that work holds.
    const EXC_GROUP: usize = 8;
    let results: Vec<ExcOut> = exc
        .par_chunks(EXC_GROUP)
        .map(|group| -> Result<Vec<ExcOut>> {
            let mut cols: Vec<Vec<Vec<C64>>> =
                vec![vec![Vec::with_capacity(transfers.len()); width]; group.len()];
            let mut buf = Vec::new();
            for kc in transfers.chunks(LANES) {
                for (col, &j) in cols.iter_mut().zip(group) {
                    propagate(kc, &layout, j - 1, r_max, col, &mut buf);
                }
            }
            group
                .iter()
                .zip(cols)
                .map(|(&j, col)| excitation(j, &col))
                .collect()
        })
        .collect::<Result<Vec<Vec<ExcOut>>>>()?
        .into_iter()
        .flatten()
        .collect();
    drop(transfers);
    // Assemble in excitation order: the bytes do not depend on the thread count.
    let mut entries = vec![
        Entry {
            start: 0,
            len: 0,
            scale: 0.0,
            offset: 0
        };
        exc.len() * width
    ];
    let mut data = Vec::with_capacity(results.iter().map(|r| r.0 .1.len()).sum());
    let mut info = GreenInfo {
        energy_left_out: unstored_left,
        ..GreenInfo::default()
    };
    let mut n_lags = 0;
    let mut static_point = Vec::with_capacity(exc.len());
    for (e, (fns, a0, left, acausal, stat_err)) in results.into_iter().enumerate() {
        static_point.push(a0);
        info.energy_left_out = info.energy_left_out.max(left);
        info.noncausal_energy = info.noncausal_energy.max(acausal);
        info.static_error = info.static_error.max(stat_err);
        let (fns, vals) = fns;
        let mut at = data.len();
        for (ri, start, scale, len) in fns {
            entries[e * width + ri] = Entry {
                start: start as u32,
                len: len as u32,
                scale,
                offset: at as u64,
            };
            at += len;
            n_lags = n_lags.max(start + len);
        }
        data.extend_from_slice(&vals);
    }
    // Offsets of unstored functions follow the running offset, as the decoder computes them.
    let mut offset = 0u64;
    for en in entries.iter_mut() {
        en.offset = offset;
        offset += en.len as u64;
    }
    info.duration_s = n_lags as f64 * s.dt;
    info.window_m = r_max as f64 * h;
    info.n_excitations = exc.len();
    info.n_offsets = width;
    info.stored_samples = data.len();
    Ok(StationaryGreen {
        dt: s.dt,
        x0: t.nodes_x[i0],
        dx: h,
        n_exc: exc.len(),
        max_offset: r_max,
        n_lags,
        uniform: false,
        static_point,
        info,
        entries,
        data,
        point_remainder: Vec::new(),
    }
    .with_remainders())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(n_fft: usize) -> GreenSettings {
        GreenSettings {
            dt: 1e-5,
            period_s: n_fft as f64 * 1e-5,
            cutoff_hz: 5000.0,
            taper_start_hz: 4000.0,
            energy_tolerance: 1e-4,
            max_speed: 50.0,
            x_min: 0.0,
            x_max: 0.0,
        }
    }

    /// The four-chain tail energies equal the one-chain reverse sums (to rounding), for
    /// lengths that do and do not split evenly into quarters.
    #[test]
    fn tail_energies_equal_the_plain_reverse_sums() {
        for n_fft in [16usize, 18, 22, 1000, 4002] {
            let s = settings(n_fft);
            let n = s.causal_len();
            let g: Vec<f64> = (0..n_fft)
                .map(|m| (-(m as f64) / 97.0).exp() * (m as f64 * 0.3).sin())
                .collect();
            let (total, tail) = energies(&g, &s);
            let mut plain = vec![0.0; n + 1];
            for m in (0..n).rev() {
                plain[m] = plain[m + 1] + g[m] * g[m];
            }
            assert_eq!(tail.len(), n + 1);
            assert_eq!(tail[n], 0.0);
            for (a, b) in tail.iter().zip(&plain) {
                assert!(
                    (a - b).abs() <= 1e-14 * plain[0],
                    "n_fft {n_fft}: {a} vs {b}"
                );
            }
            assert!((total - plain[0]).abs() <= 1e-14 * plain[0]);
        }
    }

    /// The rotated cosines of the end taper equal ½(1 + cos θ) of the formula.
    #[test]
    fn taper_weights_equal_the_formula() {
        for (m1, end) in [(0usize, 1usize), (3, 7), (100, 5760)] {
            let w: Vec<f64> = taper_weights(m1, end).collect();
            assert_eq!(w.len(), end - m1);
            for (k, v) in w.iter().enumerate() {
                let want = 0.5 * (1.0 + (PI * (k as f64 + 0.5) / (end - m1) as f64).cos());
                assert!(
                    (v - want).abs() < 1e-12,
                    "({m1}, {end}) k {k}: {v} vs {want}"
                );
            }
        }
    }
}
