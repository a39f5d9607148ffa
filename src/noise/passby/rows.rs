//! A [`PassBy`] as the rows of `passby.parquet` and `passby_history.parquet`
//! ([`crate::store::passby`]).

use super::PassBy;
use crate::store::passby::HISTORY_STEP_S;
use crate::store::{PassByHistory, PassByRow, PassByRows};

/// A level as a table value: `None` for −∞ (a silent part) or NaN.
fn level(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The rows of a pass-by: one per impact, then the whole pass-by's; the history every
/// [`HISTORY_STEP_S`] (the values at the ends of slots k·n − 1, n = HISTORY_STEP_S / step).
pub fn passby_rows(p: &PassBy) -> PassByRows {
    let mut events: Vec<PassByRow> = p
        .impacts
        .iter()
        .map(|e| PassByRow {
            impact_index: Some(e.impact_index as i64),
            time_s: Some(e.time_s),
            max_time_s: e.max_time_s,
            laf_max_dba: e.laf_max_dba,
            sel_dba: e.sel_dba,
            rolling_laf_dba: level(e.laf_max_dba - e.prominence_db),
            prominence_db: level(e.prominence_db),
            onset_rate_db_per_s: Some(e.impulsiveness.onset_rate_db_per_s),
            level_difference_db: Some(e.impulsiveness.level_difference_db),
            predicted_prominence: level(e.impulsiveness.prominence),
            impulsiveness_db: e.impulsiveness.adjustment_db,
            laeq_dba: None,
            pass_time_s: None,
            rolling_sel_dba: None,
            impacts_sel_dba: None,
        })
        .collect();
    let h = p.grid.step_s;
    let max_at = p
        .laf_dba
        .iter()
        .enumerate()
        .fold(0, |m, (j, v)| if *v > p.laf_dba[m] { j } else { m });
    let prominent = p
        .impacts
        .iter()
        .filter(|e| e.impulsiveness.prominence.is_finite())
        .max_by(|a, b| {
            a.impulsiveness
                .prominence
                .total_cmp(&b.impulsiveness.prominence)
        });
    events.push(PassByRow {
        impact_index: None,
        time_s: None,
        max_time_s: p.grid.start_s(max_at) + h,
        laf_max_dba: p.laf_max_dba,
        sel_dba: p.sel_dba,
        rolling_laf_dba: level(p.rolling_laf_max_dba),
        prominence_db: None,
        onset_rate_db_per_s: None,
        level_difference_db: None,
        predicted_prominence: prominent.map(|e| e.impulsiveness.prominence),
        impulsiveness_db: p.impulsiveness_db,
        laeq_dba: Some(p.laeq_dba),
        pass_time_s: Some(p.pass_time_s),
        rolling_sel_dba: level(p.rolling_sel_dba),
        impacts_sel_dba: level(p.impact_sel_dba),
    });
    let every = ((HISTORY_STEP_S / h).round() as usize).max(1);
    let picked: Vec<usize> = (every - 1..p.grid.len).step_by(every).collect();
    let pick = |v: &[f64]| picked.iter().map(|&j| level(v[j])).collect::<Vec<_>>();
    PassByRows {
        events,
        history: PassByHistory {
            time_s: picked.iter().map(|&j| p.grid.start_s(j) + h).collect(),
            laf_dba: pick(&p.laf_dba),
            laf_rolling_dba: pick(&p.laf_rolling_dba),
            laf_impact_dba: pick(&p.laf_impact_dba),
        },
    }
}
