//! Preparing data series for drawing: min/max decimation of long histories (a figure
//! shows at most about two points per pixel column, and the extremes must survive:
//! an impact peak lasts a few samples), contact bands from the per-patch forces, and
//! padded axis ranges.

/// At most about `2 * buckets` points of `(x, y)`: the samples are split into `buckets`
/// runs of consecutive points and each run keeps its minimum and maximum of `y` (in
/// their original order), plus the first and last point. Shorter inputs are returned
/// whole. The global minimum and maximum of `y` are always kept.
pub fn decimate(x: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= 2 * buckets.max(1) {
        return (0..n).map(|i| (x[i], y[i])).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets + 2);
    out.push((x[0], y[0]));
    for b in 0..buckets {
        let (lo, hi) = (
            b * n / buckets,
            ((b + 1) * n / buckets).max(b * n / buckets + 1),
        );
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi.min(n) {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, c) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        for i in [a, c] {
            if out.last() != Some(&(x[i], y[i])) {
                out.push((x[i], y[i]));
            }
        }
    }
    if out.last() != Some(&(x[n - 1], y[n - 1])) {
        out.push((x[n - 1], y[n - 1]));
    }
    out
}

/// Intervals of `x` (as `(start, end)`, start ≤ end) over which `on[i]` holds for
/// consecutive samples, each reaching half way to its neighbouring samples (so a single
/// sample gives a band one spacing wide). `x` may run either way.
pub fn bands(x: &[f64], on: &[bool]) -> Vec<(f64, f64)> {
    let n = x.len().min(on.len());
    // A band reaches half way to the neighbouring samples that are off.
    let mid = |i: usize, j: usize| 0.5 * (x[i] + x[j]);
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        if !on[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < n && on[i + 1] {
            i += 1;
        }
        let a = if start > 0 {
            mid(start - 1, start)
        } else {
            x[start]
        };
        let b = if i + 1 < n { mid(i, i + 1) } else { x[i] };
        out.push((a.min(b), a.max(b)));
        i += 1;
    }
    out
}

/// `[lo, hi]` widened by `frac` of its span on each side (a unit span around a single
/// value; `(0, 1)` when empty or not finite).
pub fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 0.0 {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - d, hi + d);
    }
    (lo - frac * span, hi + frac * span)
}

/// Minimum and maximum of the finite values (None when there are none).
pub fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// The distinct speeds of `rows`, ascending, and at most `max` of them evenly spread
/// ([`pick_even`]): the speeds a figure-per-speed kind draws.
pub fn speeds_to_draw(rows: &[&crate::store::RunRow], max: usize) -> (Vec<f64>, Vec<f64>) {
    let mut speeds: Vec<f64> = rows.iter().map(|r| r.speed_kmh).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let picked = pick_even(speeds.len(), max)
        .iter()
        .map(|&i| speeds[i])
        .collect();
    (speeds, picked)
}

/// Indices of at most `max` of `n` ordered items, evenly spread and always including the
/// first and the last: all of them when `n <= max`; `[0]` when `max` is 1.
pub fn pick_even(n: usize, max: usize) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    if max <= 1 {
        return vec![0];
    }
    let mut out: Vec<usize> = (0..max)
        .map(|k| ((k as f64 * (n - 1) as f64 / (max - 1) as f64).round() as usize).min(n - 1))
        .collect();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn even_picks_keep_the_ends() {
        assert_eq!(pick_even(3, 5), vec![0, 1, 2]);
        assert_eq!(pick_even(10, 4), vec![0, 3, 6, 9]);
        assert_eq!(pick_even(7, 3), vec![0, 3, 6]);
        assert_eq!(pick_even(5, 1), vec![0]);
        assert_eq!(pick_even(0, 4), Vec::<usize>::new());
    }

    #[test]
    fn decimation_keeps_extremes_order_and_ends() {
        let n = 10_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let mut y: Vec<f64> = x.iter().map(|x| (x * 7.0).sin()).collect();
        y[4321] = 50.0; // a one-sample spike
        y[777] = -3.0;
        let d = decimate(&x, &y, 300);
        assert!(d.len() <= 2 * 300 + 2, "{}", d.len());
        assert!(d.contains(&(x[4321], 50.0)) && d.contains(&(x[777], -3.0)));
        assert_eq!(d.first(), Some(&(x[0], y[0])));
        assert_eq!(d.last(), Some(&(x[n - 1], y[n - 1])));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "x order is kept");
        let short = decimate(&x[..10], &y[..10], 300);
        assert_eq!(short.len(), 10);
    }

    #[test]
    fn bands_cover_runs_in_either_direction() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let on = [false, true, true, false, false, true];
        assert_eq!(bands(&x, &on), vec![(0.5, 2.5), (4.5, 5.0)]);
        let xr: Vec<f64> = x.iter().rev().copied().collect();
        let onr: Vec<bool> = on.iter().rev().copied().collect();
        assert_eq!(bands(&xr, &onr), vec![(4.5, 5.0), (0.5, 2.5)]);
        assert!(bands(&x, &[false; 6]).is_empty());
    }

    #[test]
    fn padding_handles_degenerate_ranges() {
        assert_eq!(padded(0.0, 10.0, 0.05), (-0.5, 10.5));
        assert_eq!(padded(2.0, 2.0, 0.05), (1.8, 2.2));
        assert_eq!(padded(0.0, 0.0, 0.05), (-1.0, 1.0));
        assert_eq!(padded(f64::NAN, 1.0, 0.05), (0.0, 1.0));
    }
}
