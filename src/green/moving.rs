//! Moving Green's function: the rail displacement under a contact that moves at constant
//! speed, due to the past contact force (Nielsen & Igeland 1995; Pieringer 2014).
//!
//! With the wheel at `x(t) = x_start + s·V·t` (s = +1 facing, −1 trailing), the rail
//! displacement under the wheel at step n is the discrete convolution
//!
//! $$ z_r(n) = \sum_{m=0}^{M-1} F(n-m)\, G\big(x_{n-m}, m\big) $$
//!
//! where `G(x_e, m) = h(x_e + s V m Δt, x_e, m)` is the stationary discrete Green's
//! function (response at the wheel's position m steps later to a unit triangular force
//! pulse at `x_e`, see [`crate::green`]) sampled along the wheel's path, interpolated
//! linearly between response nodes, and `G(x, m)` for an `x` between excitation nodes is
//! interpolated linearly between the two rows. `G(x, 0)` couples the current force: the
//! time loop splits `z_r(n) = past(n) + G(x_n, 0)·F(n)`. Units: m/N. Rail displacement is
//! positive downwards here (in the direction of the compressive contact force on the rail).

use rayon::prelude::*;

/// One moving Green's function per job (speed and direction), rows per excitation node.
#[derive(Debug, Clone)]
pub struct MovingGreen {
    /// Time step Δt (s).
    pub dt: f64,
    /// Number of lags M of every row.
    pub n_lags: usize,
    /// Position of the first excitation node (m from the TCP).
    pub x0: f64,
    /// Spacing of the excitation nodes (m); a single row (`n_rows == 1`) means the track
    /// is the same everywhere (lumped track) and `dx` is ignored.
    pub dx: f64,
    /// Number of excitation rows.
    pub n_rows: usize,
    /// `rows[e * n_lags + m] = G(x0 + e·dx, m)` in m/N.
    pub rows: Vec<f64>,
    /// The speed and direction the rows were sampled for; `None` when they hold for every
    /// speed and direction (a track that is the same everywhere). The time loop refuses a
    /// run at another speed or in the other direction.
    pub sampled_for: Option<Sampling>,
}

/// The path a [`MovingGreen`] was sampled along.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    /// Speed V (m/s, > 0).
    pub speed_m_per_s: f64,
    /// Direction: +1 towards +x (facing), −1 towards −x (trailing).
    pub sign: f64,
}

impl MovingGreen {
    /// Row index and linear weight of the second row for a force applied at `x`;
    /// positions outside the tabulated range are clamped to the end rows.
    #[inline]
    pub fn locate(&self, x: f64) -> (usize, f64) {
        if self.n_rows == 1 {
            return (0, 0.0);
        }
        let s = ((x - self.x0) / self.dx).clamp(0.0, (self.n_rows - 1) as f64);
        let e = (s.floor() as usize).min(self.n_rows - 2);
        (e, s - e as f64)
    }

    /// `G(x, m)` interpolated between rows.
    #[inline]
    pub fn at(&self, x: f64, m: usize) -> f64 {
        let (e, w) = self.locate(x);
        let a = self.rows[e * self.n_lags + m];
        if w == 0.0 {
            return a;
        }
        let b = self.rows[(e + 1) * self.n_lags + m];
        a + w * (b - a)
    }

    /// A single row that does not depend on position (a lumped track).
    pub fn uniform(dt: f64, row: Vec<f64>) -> Self {
        Self {
            dt,
            n_lags: row.len(),
            x0: 0.0,
            dx: 1.0,
            n_rows: 1,
            rows: row,
            sampled_for: None,
        }
    }

    /// Sum over all lags of the row at `x`: the static compliance the convolution gives
    /// for a constant force (m/N).
    pub fn static_compliance(&self, x: f64) -> f64 {
        (0..self.n_lags).map(|m| self.at(x, m)).sum()
    }
}

impl MovingGreen {
    /// Samples the stationary set along the path of a contact moving at `speed` (m/s) in
    /// direction `sign` (+1 towards +x): `G(x_e, m) = h(x_e + sign·V·m·Δt, x_e, m)`, linear
    /// between response nodes. Rows are the stationary set's excitation nodes.
    ///
    /// Static remainder: the static part of what truncation (and its end taper) left out of
    /// the point function, $\Delta_e = \alpha_{ee}(0) - \sum_m h_{ee}(m)$, is added back
    /// smoothly ([`add_static_remainder`]), so that a constant force gives exactly the
    /// static compliance in the limit V → 0.
    pub fn from_stationary(sg: &super::StationaryGreen, speed: f64, sign: f64) -> Self {
        let n_lags = sg.n_lags;
        if sg.uniform {
            let mut row: Vec<f64> = (0..n_lags).map(|m| sg.value(0, 0, m)).collect();
            add_static_remainder(&mut row, sg.point_remainder(0));
            return Self::uniform(sg.dt, row);
        }
        let mut rows = vec![0.0; sg.n_exc * n_lags];
        let step = sign * speed * sg.dt / sg.dx;
        // Rows are independent: shared out over the pool (the same numbers whatever the
        // thread count).
        rows.par_chunks_mut(n_lags.max(1))
            .enumerate()
            .for_each(|(e, row)| {
                sample_row(sg, e, step, row);
                add_static_remainder(row, sg.point_remainder(e));
            });
        Self {
            dt: sg.dt,
            n_lags,
            x0: sg.x0,
            dx: sg.dx,
            n_rows: sg.n_exc,
            rows,
            sampled_for: Some(Sampling {
                speed_m_per_s: speed,
                sign,
            }),
        }
    }
}

/// Row e of the moving function: `row[m] = a + w(b − a)` with a, b the stored functions of
/// the response offsets r₀ = ⌊q⌋ and r₀ + 1 at lag m, q = step·m, w = q − r₀ (`step` =
/// sVΔt/Δx, offsets per lag; zero where a function is not stored). The lags are taken in
/// runs of constant r₀ (one offset every 1/|step| lags) and, within a run, in pieces where
/// each function is stored or not, so that the inner loops are plain arithmetic on slices.
/// The same operations on the same values as the formula lag by lag.
fn sample_row(sg: &super::StationaryGreen, e: usize, step: f64, row: &mut [f64]) {
    let n = row.len();
    let mut m = 0;
    while m < n {
        let r0 = floor(step * m as f64);
        let end = run_end(step, m, r0, n);
        let (f0, f1) = (sg.function(e, r0), sg.function(e, r0 + 1));
        let range = |f: &super::stationary::StoredFunction<'_>| (f.start, f.start + f.len());
        let (a0, a1) = range(&f0);
        let (b0, b1) = range(&f1);
        // Cut the run where either function starts or ends.
        let mut cuts = [m, end, a0, a1, b0, b1];
        cuts.sort_unstable();
        let r0f = r0 as f64;
        for pair in cuts.windows(2) {
            let (lo, hi) = (pair[0].clamp(m, end), pair[1].clamp(m, end));
            if lo >= hi {
                continue;
            }
            let out = &mut row[lo..hi];
            let w = |k: usize| step * (lo + k) as f64 - r0f;
            match (lo >= a0 && lo < a1, lo >= b0 && lo < b1) {
                (true, true) => {
                    let (da, db) = (&f0.data[lo - a0..hi - a0], &f1.data[lo - b0..hi - b0]);
                    for (k, o) in out.iter_mut().enumerate() {
                        let (a, b) = (da[k] as f64 * f0.scale, db[k] as f64 * f1.scale);
                        *o = a + w(k) * (b - a);
                    }
                }
                (true, false) => {
                    let da = &f0.data[lo - a0..hi - a0];
                    for (k, o) in out.iter_mut().enumerate() {
                        let a = da[k] as f64 * f0.scale;
                        *o = a + w(k) * (0.0 - a);
                    }
                }
                (false, true) => {
                    let db = &f1.data[lo - b0..hi - b0];
                    for (k, o) in out.iter_mut().enumerate() {
                        let b = db[k] as f64 * f1.scale;
                        *o = 0.0 + w(k) * (b - 0.0);
                    }
                }
                (false, false) => out.fill(0.0),
            }
        }
        m = end;
    }
}

/// The first lag after m (at most n) at which ⌊step·m'⌋ is no longer r₀: estimated from the
/// real boundary, then made exact with the same floor as the lags use.
fn run_end(step: f64, m: usize, r0: isize, n: usize) -> usize {
    let same = |k: usize| floor(step * k as f64) == r0;
    let guess = if step > 0.0 {
        ((r0 + 1) as f64 / step).ceil()
    } else if step < 0.0 {
        (r0 as f64 / step).floor() + 1.0
    } else {
        n as f64
    };
    let mut c = if guess.is_finite() {
        (guess.max(0.0) as usize).clamp(m + 1, n)
    } else {
        n
    };
    while c > m + 1 && !same(c - 1) {
        c -= 1;
    }
    while c < n && same(c) {
        c += 1;
    }
    c
}

/// ⌊q⌋ for |q| < 2⁶³ (the exact floor, without the library call that baseline x86-64
/// makes for `f64::floor`).
#[inline]
fn floor(q: f64) -> isize {
    let t = q as isize;
    if (t as f64) > q {
        t - 1
    } else {
        t
    }
}

/// Adds `remainder` (m/N) to a row spread as a smooth bump over the second half of the
/// row's stored length M_e (its last non-zero lag + 1):
///
/// $$ G(m) \mathrel{+}= \Delta\,\frac{b(m)}{\sum_k b(k)},\qquad
///    b(m) = \sin^2\!\Big(\frac{\pi\,(m - m_0 + \frac12)}{M_e - m_0}\Big),\quad
///    m_0 = \lfloor M_e/2 \rfloor \le m < M_e . $$
///
/// Why not a spike at the last lag: a spike is a delayed impulse whose spectrum is flat in
/// magnitude, so it changes the rail's receptance by Δ at every frequency, with a phase
/// that turns with the delay. Δ is about 1 % of the static compliance (0.85 % on the lumped
/// reference track at the default tolerance), which at the wheel–rail contact resonance
/// (≈ 500 Hz there) exceeds the small dissipative part of the track's receptance: the
/// coupled loop then gains energy and the force after an impact grows instead of decaying
/// (peaks rising with the section length). The bump's spectrum is concentrated below
/// 2/((M_e − m_0)Δt) (≈ 100 Hz for a 41 ms row) and falls as f⁻³ beyond, where the track's
/// own damping dominates; placed late, it stands for the slow tail it replaces.
pub fn add_static_remainder(row: &mut [f64], remainder: f64) {
    let m_e = row
        .iter()
        .rposition(|v| *v != 0.0)
        .map_or(row.len(), |i| i + 1);
    let m_e = m_e.max(2.min(row.len()));
    if m_e == 0 || remainder == 0.0 {
        return;
    }
    let m0 = m_e / 2;
    let len = (m_e - m0) as f64;
    // sin²θ_k, θ_k = π(k + ½)/len, with the sines by rotation: four interleaved chains,
    // each turned by 4π/len per step (a complex multiplication per lag instead of a sine;
    // this runs for every row of every moving function).
    const C: usize = 4;
    let d = std::f64::consts::PI / len;
    let (sd, cd) = (C as f64 * d).sin_cos();
    let mut chains: [(f64, f64); C] = std::array::from_fn(|k| ((k as f64 + 0.5) * d).sin_cos());
    let mut b = vec![0.0; m_e - m0];
    for group in b.chunks_mut(C) {
        for (v, (sn, cs)) in group.iter_mut().zip(chains.iter_mut()) {
            *v = *sn * *sn;
            (*sn, *cs) = (*sn * cd + *cs * sd, *cs * cd - *sn * sd);
        }
    }
    let total: f64 = b.iter().sum();
    for (v, bk) in row[m0..m_e].iter_mut().zip(&b) {
        *v += remainder * bk / total;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_remainder_keeps_the_sum_and_stays_at_low_frequency() {
        // A 41 ms row at 20 µs (the lumped reference track's), non-zero up to its end.
        let (n, dt) = (2068usize, 20e-6);
        let mut row = vec![1e-12; n];
        let before: f64 = row.iter().sum();
        add_static_remainder(&mut row, 5.7e-11);
        let after: f64 = row.iter().sum();
        assert!((after - before - 5.7e-11).abs() < 1e-22, "{after} {before}");
        // The added part: smooth, zero at both ends of its range, nothing in the first half.
        let added: Vec<f64> = row.iter().map(|v| v - 1e-12).collect();
        assert!(added[..n / 2].iter().all(|a| a.abs() < 1e-24));
        assert!(added[n - 1].abs() < 1e-3 * 5.7e-11 / (n as f64 / 2.0));
        // Its spectrum at the contact resonance (500 Hz) is far below its static value:
        // a spike at the last lag would keep all of it.
        let at = |f: f64| {
            let w = 2.0 * std::f64::consts::PI * f * dt;
            let (re, im) = added.iter().enumerate().fold((0.0, 0.0), |(a, b), (m, v)| {
                (a + v * (w * m as f64).cos(), b - v * (w * m as f64).sin())
            });
            re.hypot(im)
        };
        assert!(at(500.0) < 1e-3 * at(0.0), "{} vs {}", at(500.0), at(0.0));
    }
}
