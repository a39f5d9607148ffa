//! Impulsiveness of an impact after Nordtest NT ACOU 112:2002, "Acoustics: Prominence of
//! impulsive sounds and for adjustment of L_Aeq" (docs/noise.md, "Impulsiveness").
//!
//! The method reads the onset of an impulse on the A-weighted level with time weighting F,
//! $L_{AF}(t)$:
//! - **level difference** LD (dB): the rise of $L_{AF}$ over the onset, from its start to the
//!   maximum;
//! - **onset rate** OR (dB/s): LD over the onset's duration;
//! - **predicted prominence** (Formula 1): $P = 3\lg(\mathrm{OR}/(1\,\text{dB/s})) + 2\lg(\mathrm{LD}/(1\,\text{dB}))$,
//!   an impulse counting only if its onset rate exceeds 10 dB/s;
//! - **adjustment** of $L_{Aeq}$ (Formula 2): $K_I = 1.8\,(P - 5)$ dB for P > 5, else 0, on the
//!   basis of the single impulse of highest prominence.
//!
//! The constants (3, 2, 5, 1.8, 10 dB/s) are those of the method as they are quoted with a
//! worked example (OR = 1200 dB/s, LD = 32 dB → P = 12.25, K_I = 13.0 dB) in the phonometry
//! project's NT ACOU 112 report example (J. M. Requena Plens); the method's own text was not
//! available here. The onset's start is read as the method describes it in words, the last
//! point before the maximum where the slope of $L_{AF}$ falls below the 10 dB/s of an onset
//! (A: the slope taken between neighbouring samples of the level history). The F weighting
//! rounds the top of every rise (the level approaches its maximum ever more slowly), so the
//! search skips back over the part just before the maximum where the level still rises but
//! slower than 10 dB/s (at most τ_F) before it looks for the start (A); OR is the mean slope
//! of the steep part, LD the whole rise to the maximum.

use super::weighting::TAU_F_S;

/// The lowest slope of an onset (dB/s).
pub const MIN_ONSET_RATE_DB_PER_S: f64 = 10.0;

/// One impulse's onset and its rating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impulsiveness {
    /// LD (dB); 0 when there is no onset.
    pub level_difference_db: f64,
    /// OR (dB/s); 0 when there is no onset.
    pub onset_rate_db_per_s: f64,
    /// P (Formula 1); NaN when there is no onset (OR ≤ 10 dB/s).
    pub prominence: f64,
    /// K_I (dB, Formula 2).
    pub adjustment_db: f64,
}

/// P = 3 lg OR + 2 lg LD (NT ACOU 112, Formula 1).
pub fn predicted_prominence(onset_rate_db_per_s: f64, level_difference_db: f64) -> f64 {
    3.0 * onset_rate_db_per_s.log10() + 2.0 * level_difference_db.log10()
}

/// K_I = 1.8 (P − 5) for P > 5, else 0 (NT ACOU 112, Formula 2); 0 for a NaN P.
pub fn adjustment_db(prominence: f64) -> f64 {
    if prominence > 5.0 {
        1.8 * (prominence - 5.0)
    } else {
        0.0
    }
}

/// The rating of the impulse whose maximum is sample `max_index` of the level history
/// `laf_db` (dB, step `h_s`); the onset is searched back from the maximum, not before
/// sample `earliest`: first back over the rounded top (the level still rising, slower than
/// 10 dB/s, at most τ_F = 125 ms), to the end of the steep rise; then back while the slope
/// is at least 10 dB/s, to the onset's start. LD = L(max) − L(start); OR = the mean slope of
/// the steep rise, (L(end) − L(start))/(t_end − t_start).
pub fn rate_onset(laf_db: &[f64], h_s: f64, max_index: usize, earliest: usize) -> Impulsiveness {
    let slope = |j: usize| (laf_db[j] - laf_db[j - 1]) / h_s;
    // The rounded top: back from the maximum while the level still rises, but slower than
    // an onset, for at most τ_F.
    let top_limit = max_index
        .saturating_sub((TAU_F_S / h_s).round() as usize)
        .max(earliest);
    let mut end = max_index;
    while end > top_limit && slope(end) >= 0.0 && slope(end) < MIN_ONSET_RATE_DB_PER_S {
        end -= 1;
    }
    let mut start = end;
    while start > earliest && slope(start) >= MIN_ONSET_RATE_DB_PER_S {
        start -= 1;
    }
    let ld = laf_db[max_index] - laf_db[start];
    let duration = (end - start) as f64 * h_s;
    if start == end || ld.is_nan() || ld <= 0.0 {
        return Impulsiveness {
            level_difference_db: 0.0,
            onset_rate_db_per_s: 0.0,
            prominence: f64::NAN,
            adjustment_db: 0.0,
        };
    }
    let or = (laf_db[end] - laf_db[start]) / duration;
    let p = predicted_prominence(or, ld);
    Impulsiveness {
        level_difference_db: ld,
        onset_rate_db_per_s: or,
        prominence: p,
        adjustment_db: adjustment_db(p),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worked_values() {
        // The worked example quoted in the module doc: 1200 dB/s, 32 dB → P = 12.25, K = 13.0.
        let p = predicted_prominence(1200.0, 32.0);
        assert!((p - 12.25).abs() < 0.005, "{p}");
        assert!((adjustment_db(p) - 13.0).abs() < 0.05);
        // Its other two impulses: 300 dB/s, 18 dB → 9.94; 60 dB/s, 11 dB → 7.42.
        assert!((predicted_prominence(300.0, 18.0) - 9.94).abs() < 0.005);
        assert!((predicted_prominence(60.0, 11.0) - 7.42).abs() < 0.005);
        // At and below the threshold P = 5, no adjustment.
        assert_eq!(adjustment_db(5.0), 0.0);
        assert_eq!(adjustment_db(f64::NAN), 0.0);
        assert!((adjustment_db(6.0) - 1.8).abs() < 1e-12);
    }

    #[test]
    fn a_ramp_onset_is_read_back() {
        // 50 dB flat, a 20 dB rise at 400 dB/s (50 ms), then a decay: LD = 20, OR = 400.
        let h = 0.001;
        let mut l: Vec<f64> = vec![50.0; 100];
        l.extend((1..=50).map(|i| 50.0 + 0.4 * i as f64));
        l.extend((1..=100).map(|i| 70.0 - 0.03 * i as f64));
        let max = 149;
        let r = rate_onset(&l, h, max, 0);
        assert!((r.level_difference_db - 20.0).abs() < 1e-9, "{r:?}");
        assert!((r.onset_rate_db_per_s - 400.0).abs() < 1e-6, "{r:?}");
        let p = 3.0 * 400f64.log10() + 2.0 * 20f64.log10();
        assert!((r.prominence - p).abs() < 1e-9);
        assert!((r.adjustment_db - 1.8 * (p - 5.0)).abs() < 1e-9);
        // A slow rise (5 dB/s) is no onset.
        let slow: Vec<f64> = (0..200).map(|i| 50.0 + 0.005 * i as f64).collect();
        let r = rate_onset(&slow, h, 199, 0);
        assert_eq!(r.adjustment_db, 0.0);
        assert!(r.prominence.is_nan());
    }

    #[test]
    fn an_onset_with_a_rounded_top_is_found() {
        // 50 dB, then 70 − 20 e^{−t/5 ms} for 40 ms (the slope falls below 10 dB/s at the
        // top, t > 30 ms), then a decay: the rounded top is no reason to miss the onset.
        let h = 0.001;
        let mut l: Vec<f64> = vec![50.0; 100];
        l.extend((1..=40).map(|i| 70.0 - 20.0 * (-(i as f64) / 5.0).exp()));
        let top = l[139];
        l.extend((1..=100).map(|i| top - 0.03 * i as f64));
        let r = rate_onset(&l, h, 139, 0);
        assert!(
            (r.level_difference_db - (l[139] - 50.0)).abs() < 1e-9,
            "{r:?}"
        );
        // The steep part: from 50 dB to where the slope drops below 10 dB/s.
        assert!(r.onset_rate_db_per_s > 500.0, "{r:?}");
        assert!(r.adjustment_db > 0.0, "{r:?}");
    }
}
