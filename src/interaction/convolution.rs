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
//! contiguous memory.
//!
//! **Blocks of steps.** The past of the K = 8 steps n₀ … n₀ + 7 of a block splits into the
//! sources before the block, known when the block starts, and the at most seven sources
//! inside it:
//!
//! $$ \text{past}(n_0 + i) = \underbrace{\sum_{j < n_0} a_j R_{e_j}(n_0 + i - j) + b_j R_{e_j+1}(n_0 + i - j)}_{\text{older}_i}
//!    + \sum_{n_0 \le j < n_0 + i} \big(a_j R_{e_j} + b_j R_{e_j+1}\big)(n_0 + i - j). $$
//!
//! The eight `older` sums are computed together when the block starts: for each source the
//! eight lags it needs are consecutive in its row, so one pass over the rows serves eight
//! steps (one vector multiply-add per source and two rows, where a step by itself would read
//! the rows for one multiply-add each). The inner loop is plain arithmetic on arrays of eight,
//! compiled twice: for the baseline x86-64 and with AVX, chosen at run time; both do the
//! same IEEE operations in the same order (no fused multiply-add), so the results are the
//! same bits on every machine and with any number of threads.
//!
//! Steps j < 0 are the lead-in of the static start: positions behind x_0 at the same speed,
//! force F0 (docs/model.md §7).

use crate::green::MovingGreen;

/// Steps per block (module docs).
const K: usize = 8;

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
    /// First step of the block whose sums over the sources before it are `older`.
    block_start: Option<usize>,
    older: [f64; K],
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
            block_start: None,
            older: [0.0; K],
        }
    }

    #[inline]
    fn q(&self, j: i64) -> usize {
        (self.n_last as i64 - j) as usize
    }

    /// Records the force of step j (N).
    #[inline]
    pub fn set_force(&mut self, j: i64, force: f64) {
        if self.block_start.is_some_and(|n0| j < n0 as i64) {
            self.block_start = None;
        }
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
    /// The sums over the sources before n's block are kept for the block's other steps
    /// (module docs); they are recomputed when a force before the block is set again.
    pub fn past(&mut self, n: usize) -> f64 {
        let n0 = n - n % K;
        if self.block_start != Some(n0) {
            self.older = self.older_sums(n0);
            self.block_start = Some(n0);
        }
        let nl = self.green.n_lags;
        let rows = &self.green.rows;
        let qn = self.q(n as i64);
        let mut sum = self.older[n - n0];
        // The sources n0 … n − 1 of the block, lags n − n0 … 1.
        for lag in (1..=n - n0).rev().filter(|&m| m < nl) {
            let q = qn + lag;
            let e = self.row[q];
            sum += self.fa[q] * rows[e * nl + lag];
            if self.interpolate {
                sum += self.fb[q] * rows[(e + 1) * nl + lag];
            }
        }
        sum
    }

    /// `older[i]` = the part of past(n₀ + i) from the sources j < n₀ (module docs).
    fn older_sums(&self, n0: usize) -> [f64; K] {
        let nl = self.green.n_lags;
        let qn = self.q(n0 as i64);
        let rows = &self.green.rows;
        // Source q (step N − q) is at lag q − qn + i of step n0 + i; lags ≥ M are zero.
        let (lo, hi) = (qn + 1, qn + nl);
        // Sources before `full` have all K lags inside the row.
        let full = (qn + nl + 1).saturating_sub(K).max(lo);
        let mut acc = [0.0f64; K];
        let first = self.runs.partition_point(|r| r.1 <= lo);
        for &(b, e_end, e) in &self.runs[first..] {
            if b >= hi {
                break;
            }
            let (s, t) = (b.max(lo), e_end.min(hi));
            let r0 = &rows[e * nl..(e + 1) * nl];
            let r1 = if self.interpolate {
                &rows[(e + 1) * nl..(e + 2) * nl]
            } else {
                &rows[..0]
            };
            let u = t.min(full);
            if s < u {
                let m0 = s - qn;
                let part = if self.interpolate {
                    older_two_rows(&self.fa[s..u], &self.fb[s..u], &r0[m0..], &r1[m0..])
                } else {
                    older_one_row(&self.fa[s..u], &r0[m0..])
                };
                for (a, p) in acc.iter_mut().zip(part) {
                    *a += p;
                }
            }
            for q in s.max(full)..t {
                for (i, a) in acc.iter_mut().enumerate() {
                    let m = q - qn + i;
                    if m < nl {
                        *a += self.fa[q] * r0[m];
                        if self.interpolate {
                            *a += self.fb[q] * r1[m];
                        }
                    }
                }
            }
        }
        acc
    }
}

/// `Σ_q a_q r[q + i] + b_q u[q + i]` for i = 0 … K − 1 (`r`, `u` at least K − 1 longer
/// than `a`): the older sums of a run of sources on two rows, at run-time-chosen width.
fn older_two_rows(a: &[f64], b: &[f64], r: &[f64], u: &[f64]) -> [f64; K] {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (just checked).
            return unsafe { older_two_rows_avx(a, b, r, u) };
        }
    }
    older_two_rows_kernel(a, b, r, u)
}

/// `Σ_q a_q r[q + i]` for i = 0 … K − 1: a single-row (lumped) Green's function.
fn older_one_row(a: &[f64], r: &[f64]) -> [f64; K] {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (just checked).
            return unsafe { older_one_row_avx(a, r) };
        }
    }
    older_one_row_kernel(a, r)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn older_two_rows_avx(a: &[f64], b: &[f64], r: &[f64], u: &[f64]) -> [f64; K] {
    older_two_rows_kernel(a, b, r, u)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn older_one_row_avx(a: &[f64], r: &[f64]) -> [f64; K] {
    older_one_row_kernel(a, r)
}

/// The kernel of [`older_two_rows`]: even and odd sources in two sets of accumulators (two
/// independent chains of additions), added at the end.
#[inline(always)]
fn older_two_rows_kernel(a: &[f64], b: &[f64], r: &[f64], u: &[f64]) -> [f64; K] {
    let n = a.len();
    assert!(b.len() == n && r.len() + 1 >= n + K && u.len() + 1 >= n + K);
    let (mut even, mut odd) = ([0.0f64; K], [0.0f64; K]);
    let mut q = 0;
    while q + 1 < n {
        let (x, y): (&[f64; K], &[f64; K]) = (
            r[q..q + K].try_into().expect("K lags"),
            u[q..q + K].try_into().expect("K lags"),
        );
        for i in 0..K {
            even[i] += a[q] * x[i] + b[q] * y[i];
        }
        let (x, y): (&[f64; K], &[f64; K]) = (
            r[q + 1..q + 1 + K].try_into().expect("K lags"),
            u[q + 1..q + 1 + K].try_into().expect("K lags"),
        );
        for i in 0..K {
            odd[i] += a[q + 1] * x[i] + b[q + 1] * y[i];
        }
        q += 2;
    }
    if q < n {
        for i in 0..K {
            even[i] += a[q] * r[q + i] + b[q] * u[q + i];
        }
    }
    for i in 0..K {
        even[i] += odd[i];
    }
    even
}

/// The kernel of [`older_one_row`].
#[inline(always)]
fn older_one_row_kernel(a: &[f64], r: &[f64]) -> [f64; K] {
    let n = a.len();
    assert!(r.len() + 1 >= n + K);
    let (mut even, mut odd) = ([0.0f64; K], [0.0f64; K]);
    let mut q = 0;
    while q + 1 < n {
        let x: &[f64; K] = r[q..q + K].try_into().expect("K lags");
        for i in 0..K {
            even[i] += a[q] * x[i];
        }
        let x: &[f64; K] = r[q + 1..q + 1 + K].try_into().expect("K lags");
        for i in 0..K {
            odd[i] += a[q + 1] * x[i];
        }
        q += 2;
    }
    if q < n {
        for i in 0..K {
            even[i] += a[q] * r[q + i];
        }
    }
    for i in 0..K {
        even[i] += odd[i];
    }
    even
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

    /// Recomputing a block after a force before it is set again, and calls out of order,
    /// give the naive sum of the forces as they are then.
    #[test]
    fn blocks_follow_changed_forces_and_any_order() {
        let g = green(30, 61);
        let n_last = 90usize;
        let x = move |j: i64| 0.1 + 700.0 * g.dt * j as f64;
        let mut c = MovingConvolution::new(&g, n_last, x);
        c.set_lead_in(3.0);
        let f1 = |j: i64| 3.0 + (j as f64 * 0.21).cos();
        for n in 0..=n_last {
            c.set_force(n as i64, f1(n as i64));
        }
        let _ = c.past(50);
        // A force before the cached block changes: the block must see it.
        c.set_force(40, 100.0);
        let f2 = |j: i64| {
            if j == 40 {
                100.0
            } else if j < 0 {
                3.0
            } else {
                f1(j)
            }
        };
        for n in [51usize, 50, 13, 90, 47, 48, 0] {
            let want = naive(&g, &f2, &x, n as i64);
            let got = c.past(n);
            assert!(
                (got - want).abs() < 1e-12 * want.abs().max(1.0),
                "n {n}: {got} vs {want}"
            );
        }
    }

    /// The kernels give the naive sums, and the AVX build the same bits as the baseline.
    #[test]
    fn kernels_match_naive_sums_and_each_other() {
        for n in [0usize, 1, 2, 7, 8, 9, 33] {
            let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 1.5).collect();
            let b: Vec<f64> = (0..n).map(|i| 0.3 - (i as f64 * 0.2).cos()).collect();
            let r: Vec<f64> = (0..n + K - 1).map(|i| 1.0 / (1.0 + i as f64)).collect();
            let u: Vec<f64> = (0..n + K - 1).map(|i| (i as f64 * 1.3).sin()).collect();
            let two = older_two_rows_kernel(&a, &b, &r, &u);
            let one = older_one_row_kernel(&a, &r);
            for i in 0..K {
                let want2: f64 = (0..n).map(|q| a[q] * r[q + i] + b[q] * u[q + i]).sum();
                let want1: f64 = (0..n).map(|q| a[q] * r[q + i]).sum();
                assert!(
                    (two[i] - want2).abs() < 1e-13 * (1.0 + want2.abs()),
                    "n {n} i {i}"
                );
                assert!(
                    (one[i] - want1).abs() < 1e-13 * (1.0 + want1.abs()),
                    "n {n} i {i}"
                );
            }
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: AVX present (checked).
                let (two_avx, one_avx) = unsafe {
                    (
                        older_two_rows_avx(&a, &b, &r, &u),
                        older_one_row_avx(&a, &r),
                    )
                };
                assert_eq!(two.map(f64::to_bits), two_avx.map(f64::to_bits));
                assert_eq!(one.map(f64::to_bits), one_avx.map(f64::to_bits));
            }
        }
    }
}
