//! The moving-load convolution, the hot path of the time loop (docs/model.md §3, §7).
//!
//! With the wheel at x_j = x_0 + s·V·j·Δt at step j and the force F_j applied there,
//! the rail displacement under the wheel at step n is ([`MovingGreen`])
//!
//! $$ z_r(n) = \underbrace{\sum_{m=1}^{M-1} F_{n-m}\,G(x_{n-m}, m)}_{\text{past}(n)}
//!    + G(x_n, 0)\,F_n , $$
//!
//! and G(x, m) = (1 − w)·R_e(m) + w·R_{e+1}(m) between the rows e, e+1 around x. Writing
//! a_j = (1 − w_j)·F_j, b_j = w_j·F_j (computed once when F_j is known), the past is
//! Σ_m a_{n−m} R_{e(n−m)}(m) + b_{n−m} R_{e(n−m)+1}(m): 2(M − 1) multiply-adds per step
//! (M − 1 for a single-row, lumped track).
//!
//! Layout: the history is stored in reverse time, buffer index q = N − j for
//! j = −(M − 1) … N, so the lags m = 1 … M − 1 of step n are the contiguous buffer slice
//! q = N − n + 1 … N − n + M − 1, read forwards against a row read forwards. The row index
//! e(j) changes only every Δx/(VΔt) steps (≈135 at 100 km/h, Δx = 75 mm, Δt = 20 µs), so
//! the slice splits into a few runs of constant e, each two plain dot products over
//! contiguous memory, written with eight independent accumulators so that they vectorise.
//!
//! Steps j < 0 are the lead-in of the static start: positions behind x_0 at the same speed,
//! force F0 (docs/model.md §7).

use crate::green::MovingGreen;

/// Force history and per-step row weights of one run.
pub(crate) struct MovingConvolution<'a> {
    green: &'a MovingGreen,
    /// Last step N.
    n_last: usize,
    /// Row index and second-row weight per buffer index q.
    row: Vec<usize>,
    weight: Vec<f64>,
    /// a_q = (1 − w)·F, b_q = w·F.
    fa: Vec<f64>,
    fb: Vec<f64>,
    /// Runs of constant row: (q_begin, q_end, e), ascending, covering 0 … N + M − 1.
    runs: Vec<(usize, usize, usize)>,
    /// Whether the second row is ever used (not for a single-row Green's function).
    interpolate: bool,
}

impl<'a> MovingConvolution<'a> {
    /// Steps j = −(M − 1) … `n_last` at positions `position(j)`.
    pub fn new(green: &'a MovingGreen, n_last: usize, position: impl Fn(i64) -> f64) -> Self {
        let m = green.n_lags;
        let len = n_last + m;
        let mut row = Vec::with_capacity(len);
        let mut weight = Vec::with_capacity(len);
        for q in 0..len {
            let j = n_last as i64 - q as i64;
            let (e, w) = green.locate(position(j));
            row.push(e);
            weight.push(w);
        }
        let mut runs = Vec::new();
        let mut begin = 0;
        for q in 1..=len {
            if q == len || row[q] != row[begin] {
                runs.push((begin, q, row[begin]));
                begin = q;
            }
        }
        let interpolate = green.n_rows > 1;
        Self {
            green,
            n_last,
            row,
            weight,
            fa: vec![0.0; len],
            fb: vec![0.0; len],
            runs,
            interpolate,
        }
    }

    #[inline]
    fn q(&self, j: i64) -> usize {
        (self.n_last as i64 - j) as usize
    }

    /// Records the force of step j (N).
    #[inline]
    pub fn set_force(&mut self, j: i64, force: f64) {
        let q = self.q(j);
        let w = self.weight[q];
        self.fa[q] = (1.0 - w) * force;
        self.fb[q] = w * force;
    }

    /// Sets the lead-in steps j = −(M − 1) … −1 to `force`.
    pub fn set_lead_in(&mut self, force: f64) {
        for j in -(self.green.n_lags as i64 - 1)..0 {
            self.set_force(j, force);
        }
    }

    /// G(x_n, 0) (m/N).
    #[inline]
    pub fn g0(&self, n: usize) -> f64 {
        let q = self.q(n as i64);
        let (e, w) = (self.row[q], self.weight[q]);
        let nl = self.green.n_lags;
        let a = self.green.rows[e * nl];
        if self.interpolate {
            a + w * (self.green.rows[(e + 1) * nl] - a)
        } else {
            a
        }
    }

    /// past(n) = Σ_{m=1}^{M−1} F_{n−m} G(x_{n−m}, m) (m): needs the forces of steps < n.
    pub fn past(&self, n: usize) -> f64 {
        let nl = self.green.n_lags;
        let qn = self.q(n as i64);
        let (lo, hi) = (qn + 1, qn + nl);
        let rows = &self.green.rows;
        let mut sum = 0.0;
        let first = self.runs.partition_point(|r| r.1 <= lo);
        for &(b, e_end, e) in &self.runs[first..] {
            if b >= hi {
                break;
            }
            let (s, t) = (b.max(lo), e_end.min(hi));
            let (m0, m1) = (s - qn, t - qn);
            let r0 = &rows[e * nl + m0..e * nl + m1];
            if self.interpolate {
                let r1 = &rows[(e + 1) * nl + m0..(e + 1) * nl + m1];
                sum += dot2(&self.fa[s..t], r0, &self.fb[s..t], r1);
            } else {
                sum += dot(&self.fa[s..t], r0);
            }
        }
        sum
    }
}

/// Σ a_i b_i with eight accumulators.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// Σ a_i r_i + b_i u_i with eight accumulators.
#[inline]
fn dot2(a: &[f64], r: &[f64], b: &[f64], u: &[f64]) -> f64 {
    debug_assert!(a.len() == r.len() && b.len() == u.len() && a.len() == b.len());
    let mut acc = [0.0f64; 8];
    let (ca, cr, cb, cu) = (
        a.chunks_exact(8),
        r.chunks_exact(8),
        b.chunks_exact(8),
        u.chunks_exact(8),
    );
    let (ra, rr, rb, ru) = (
        ca.remainder(),
        cr.remainder(),
        cb.remainder(),
        cu.remainder(),
    );
    for (((x, y), v), w) in ca.zip(cr).zip(cb).zip(cu) {
        for k in 0..8 {
            acc[k] += x[k] * y[k] + v[k] * w[k];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for i in 0..ra.len() {
        s += ra[i] * rr[i] + rb[i] * ru[i];
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A position-dependent Green's function with recognisable entries.
    fn green(n_rows: usize, n_lags: usize) -> MovingGreen {
        let mut rows = Vec::with_capacity(n_rows * n_lags);
        for e in 0..n_rows {
            for m in 0..n_lags {
                rows.push(
                    (1.0 + 0.1 * e as f64)
                        * (-(m as f64) / 17.0).exp()
                        * (1.0 + 0.3 * (m as f64 * 0.7 + e as f64).sin()),
                );
            }
        }
        MovingGreen {
            dt: 1e-5,
            n_lags,
            x0: -0.5,
            dx: 0.05,
            n_rows,
            rows,
            sampled_for: None,
        }
    }

    fn naive(g: &MovingGreen, f: &dyn Fn(i64) -> f64, x: &dyn Fn(i64) -> f64, n: i64) -> f64 {
        (1..g.n_lags as i64)
            .map(|m| f(n - m) * g.at(x(n - m), m as usize))
            .sum()
    }

    #[test]
    fn past_matches_the_naive_sum() {
        for &(rows, lags, speed) in &[
            (1usize, 37usize, 1.0f64),
            (30, 53, 900.0),
            (30, 53, -2500.0),
            (30, 8, 4000.0),
        ] {
            let g = green(rows, lags);
            let n_last = 120usize;
            let x = move |j: i64| 0.1 + speed * g.dt * j as f64;
            let f = |j: i64| {
                if j < 0 {
                    7.0
                } else {
                    7.0 + (j as f64 * 0.37).sin() * 3.0 + j as f64 * 0.01
                }
            };
            let mut c = MovingConvolution::new(&g, n_last, x);
            c.set_lead_in(7.0);
            for n in 0..=n_last {
                let want = naive(&g, &f, &x, n as i64);
                let got = c.past(n);
                assert!(
                    (got - want).abs() < 1e-12 * want.abs().max(1.0),
                    "rows {rows}, n {n}: {got} vs {want}"
                );
                assert!((c.g0(n) - g.at(x(n as i64), 0)).abs() < 1e-15);
                c.set_force(n as i64, f(n as i64));
            }
        }
    }

    #[test]
    fn dots_handle_remainders() {
        for n in 0..20 {
            let a: Vec<f64> = (0..n).map(|i| i as f64 + 1.0).collect();
            let b: Vec<f64> = (0..n).map(|i| 2.0 - i as f64 * 0.5).collect();
            let want: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!((dot(&a, &b) - want).abs() < 1e-12);
            assert!((dot2(&a, &b, &b, &a) - 2.0 * want).abs() < 1e-12);
        }
    }
}
