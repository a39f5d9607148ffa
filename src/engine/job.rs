//! One job: the crossing geometry, the moving Green's function sampled from the shared
//! stationary set, the time loop, the summary, and the rows that go into the tables.
//!
//! A job never aborts the run: an error, a panic (caught with `catch_unwind`) or a
//! non-finite number in the results makes a row with `status = failed`, the reason in
//! `error`, null physics values and no force rows.

use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;
use std::time::Instant;

use crate::contact::static_solve::PerStepSolver;
use crate::interaction::contact_law::NormPerStep;
use crate::interaction::{simulate, simulate_with_law, RailForce, RunSummary, SimulationResult};
use crate::noise::passby::{self, PassBySource};
use crate::pipeline::artifacts::Artifacts;
use crate::pipeline::JobCrossing;
use crate::pipeline::JobParams;
use crate::store::{
    ExtraColumn, ExtraValue, ForceRows, JobStatus, PassByRows, RunRow, SpectrumRow, ValueType,
};
use crate::study::grid::SHORTHANDS;
use crate::study::ContactModel;
use crate::study::{swept_column_name, Job, LoadedStudy};

/// What a finished job gives the tables.
pub(crate) struct JobOutput {
    pub row: RunRow,
    pub force: ForceRows,
    pub spectra: Vec<SpectrumRow>,
    /// The train's pass-by (empty without radiation: failed job, lumped track).
    pub passby: PassByRows,
}

/// The physics of a finished job.
pub(super) struct JobPhysics {
    summary: RunSummary,
    force: ForceRows,
    spectra: Vec<SpectrumRow>,
    impact_dba: Option<f64>,
    rolling_dba: Option<f64>,
    passby: PassByRows,
    /// What the pass-by was built from, and the job's speed (m/s) (FE track only).
    pub passby_source: Option<(PassBySource, f64)>,
    /// The time loop's record, when asked for ([`simulate_job`]'s `keep_record`).
    pub record: Option<SimulationResult>,
    /// The job's wheel's dip angle on the 3-D crossing (its trajectory's estimate).
    effective_dip_mrad: Option<f64>,
}

/// Runs `job` with its group's artefacts (or the reason they could not be had); never
/// fails, never panics out.
pub(crate) fn run_job(
    loaded: &LoadedStudy,
    job: &Job,
    artifacts: &std::result::Result<Arc<Artifacts>, String>,
) -> JobOutput {
    let started = Instant::now();
    let result = match artifacts {
        Ok(a) => catch_unwind(AssertUnwindSafe(|| simulate_job(loaded, job, a, false)))
            .unwrap_or_else(|p| Err(format!("panic: {}", panic_message(p.as_ref())))),
        Err(e) => Err(format!("shared inputs of the job: {e}")),
    };
    let elapsed_s = started.elapsed().as_secs_f64();
    let mut row = job_row(&job.file, &job.id, &loaded.file.study.name, elapsed_s);
    row.extra = extra_values(job);
    match result {
        Ok(p) => {
            let s = &p.summary;
            record_summary(&mut row, s);
            row.impact_noise_dba = p.impact_dba;
            row.rolling_noise_dba = p.rolling_dba;
            row.effective_dip_angle_mrad = p.effective_dip_mrad;
            row.warnings = plausibility(&job.file, s).join("; ");
            JobOutput {
                row,
                force: p.force,
                spectra: p.spectra,
                passby: p.passby,
            }
        }
        Err(e) => {
            row.status = JobStatus::Failed;
            row.error = Some(e);
            JobOutput {
                row,
                force: ForceRows::default(),
                spectra: Vec::new(),
                passby: PassByRows::default(),
            }
        }
    }
}

/// The physics of one job; its pass-by with the study's `[train]` (the default train when
/// the study has none) whenever the track radiates; `keep_record`: also hand back the time
/// loop's record.
pub(super) fn simulate_job(
    loaded: &LoadedStudy,
    job: &Job,
    a: &Artifacts,
    keep_record: bool,
) -> std::result::Result<JobPhysics, String> {
    let origin = loaded.origin();
    let f = &job.file;
    let text = |e: crate::Error| e.to_string();
    let own;
    let crossing = match &a.crossing {
        Some(c) => c,
        None => {
            own = JobCrossing::from_study(f, &loaded.dir, &origin).map_err(text)?;
            &own
        }
    };
    let params = JobParams::resolve(f, &origin).map_err(text)?;
    let moving = params.moving_green(&a.green);
    let mut input = params
        .simulation_input(&moving, &crossing.heights, &origin)
        .map_err(text)?;
    input.flexible = a.wheel.as_ref();
    input.rails = a.table.as_deref().map(|t| t as &dyn RailForce);
    let result = if f.contact.model == ContactModel::Norm && f.contact.per_step {
        let (Some(surface), Some(wheel)) = (&crossing.surface, &crossing.wheel_profile) else {
            return Err("contact.per_step needs a 3-D crossing".into());
        };
        let settings = crate::pipeline::crossing::table_settings(f);
        let solver =
            PerStepSolver::new(surface.as_ref(), wheel, &settings, &origin).map_err(text)?;
        let mut law = NormPerStep { solver, solves: 0 };
        simulate_with_law(&input, &mut law).map_err(text)?
    } else {
        simulate(&input).map_err(text)?
    };
    let summary = RunSummary::from_result(&result);
    check_finite(&summary, &result)?;
    let k_h = params.hertz_stiffness_n_per_m;
    let noise = |e: crate::Error| format!("noise: {e}");
    let speed = params.motion.speed_m_per_s;
    let (spectra, impact_dba, rolling_dba, passby_source) = if a.noise.radiates() {
        let n = a.noise.job_noise(&result, k_h, speed).map_err(noise)?;
        let rows = crate::noise::spectra_rows(&n.impact, Some(&n.rolling));
        let dba = (Some(n.impact.overall_dba), Some(n.rolling.overall_dba));
        (rows, dba.0, dba.1, Some((n.source, speed)))
    } else {
        let e = a.noise.excitation(&result, k_h).map_err(noise)?;
        (crate::noise::excitation_rows(&e), None, None, None)
    };
    let passby = match &passby_source {
        Some((source, v)) => {
            let train = f.train.resolve(&origin).map_err(text)?;
            let pb = passby::pass_by(source, &train, *v, &a.noise.setup)
                .map_err(|e| format!("pass-by: {e}"))?;
            let rows = passby::passby_rows(&pb);
            if let Some(bad) = rows
                .events
                .iter()
                .find(|e| !(e.laf_max_dba.is_finite() && e.sel_dba.is_finite()))
            {
                return Err(format!(
                    "pass-by: non-finite L_AF,max {} / SEL {} dB(A) (impact {:?})",
                    bad.laf_max_dba, bad.sel_dba, bad.impact_index
                ));
            }
            rows
        }
        None => PassByRows::default(),
    };
    if let Some(bad) = spectra.iter().find(|r| !r.level_db.is_finite()) {
        return Err(format!(
            "noise: non-finite {} level {} dB in the {} Hz band",
            bad.quantity, bad.level_db, bad.band_hz
        ));
    }
    Ok(JobPhysics {
        summary,
        force: force_rows(&result, f.simulation.output_every),
        spectra,
        impact_dba,
        rolling_dba,
        passby,
        passby_source,
        record: keep_record.then_some(result),
        effective_dip_mrad: crossing.dip.as_ref().map(|d| d.estimated_dip_angle_mrad),
    })
}

/// The runs row of job `job_id` of study `study` with file `f` before its results:
/// identity, parameters, status ok, no extra columns.
pub fn job_row(f: &crate::study::StudyFile, job_id: &str, study: &str, elapsed_s: f64) -> RunRow {
    RunRow {
        job_id: job_id.to_owned(),
        study: study.to_owned(),
        speed_kmh: f.vehicle.speed_kmh,
        dip_angle_mrad: f.crossing.dip_angle_mrad,
        r#move: f.vehicle.r#move.as_str().to_owned(),
        wheel: f.vehicle.wheel.as_str().to_owned(),
        contact: f.contact.model.as_str().to_owned(),
        static_load_n: f.vehicle.static_load_kn * 1e3,
        peak_force_n: None,
        peak_force_ratio: None,
        min_force_n: None,
        loss_of_contact: None,
        loss_of_contact_s: None,
        peak_position_m: None,
        impact_noise_dba: None,
        rolling_noise_dba: None,
        status: JobStatus::Ok,
        error: None,
        elapsed_s,
        model_version: crate::MODEL_VERSION.to_owned(),
        warnings: String::new(),
        effective_dip_angle_mrad: None,
        extra: Vec::new(),
    }
}

/// The time loop's summary `s` into the runs row.
pub fn record_summary(row: &mut RunRow, s: &RunSummary) {
    row.peak_force_n = Some(s.peak_force_n);
    row.peak_force_ratio = Some(s.peak_force_ratio);
    row.min_force_n = Some(s.min_force_n);
    row.loss_of_contact = Some(s.loss_of_contact);
    row.loss_of_contact_s = Some(s.loss_of_contact_s);
    row.peak_position_m = Some(s.peak_position_m);
}

/// Peak force ratios above this are outside the model's physics.
pub(crate) const MAX_PLAUSIBLE_PEAK_RATIO: f64 = 10.0;
/// Dip angles above this (mrad) are outside the model's physics.
pub(crate) const MAX_PLAUSIBLE_DIP_MRAD: f64 = 50.0;
/// The static loads of railway wheels (kN).
pub(crate) const PLAUSIBLE_STATIC_LOAD_KN: (f64, f64) = (10.0, 250.0);

/// Results of an ok job that lie outside the physics of the model, in words; not errors.
///
/// The model is linear elastic (track, wheel) with a Hertzian or half-space contact
/// without plasticity or wear (docs/model.md): measured impact factors at crossings stay below
/// about 4 (P/F0; Torstensson et al., JSV 2019: 2–3 at 12 mrad), dips of worn crossings
/// below about 20 mrad, and a wheel of a railway vehicle carries 10 kN (a light empty
/// wagon) to 250 kN (a 25 t axle load with dynamic margin, 125 kN static). A peak ratio
/// above 10, a dip above 50 mrad (the wheel falls freely into the nose) or a static load
/// outside 10–250 kN is an extrapolation the numbers do not support.
pub(crate) fn plausibility(f: &crate::study::StudyFile, s: &RunSummary) -> Vec<String> {
    let mut out = Vec::new();
    if s.peak_force_ratio > MAX_PLAUSIBLE_PEAK_RATIO {
        out.push(format!(
            "peak force ratio P/F0 = {:.1} is above {MAX_PLAUSIBLE_PEAK_RATIO}: outside the \
             model's physics (elastic contact, no plasticity)",
            s.peak_force_ratio
        ));
    }
    let dip = f.crossing.dip_angle_mrad;
    let dip_used =
        f.crossing.kind != crate::study::CrossingKind::Measured && f.crossing.table.is_none();
    if dip_used && dip > MAX_PLAUSIBLE_DIP_MRAD {
        out.push(format!(
            "dip angle {dip} mrad is above {MAX_PLAUSIBLE_DIP_MRAD} mrad: outside the \
             geometry of real crossings"
        ));
    }
    let load = f.vehicle.static_load_kn;
    let (lo, hi) = PLAUSIBLE_STATIC_LOAD_KN;
    if !(lo..=hi).contains(&load) {
        out.push(format!(
            "static load {load} kN is outside {lo} … {hi} kN, the loads of railway wheels"
        ));
    }
    out
}

/// Whether a swept path is one of the five shorthand fields (they have fixed columns).
fn is_shorthand(path: &str) -> bool {
    SHORTHANDS.iter().any(|(k, p)| *p == path || *k == path)
}

/// A swept TOML value as a column value: float → Float64, integer → Int64, string → Utf8,
/// bool → Bool, anything else as its TOML text.
pub(crate) fn extra_value(v: &toml::Value) -> ExtraValue {
    match v {
        toml::Value::Float(x) => ExtraValue::Float64(*x),
        toml::Value::Integer(i) => ExtraValue::Int64(*i),
        toml::Value::String(s) => ExtraValue::Utf8(s.clone()),
        toml::Value::Boolean(b) => ExtraValue::Bool(*b),
        other => ExtraValue::Utf8(other.to_string()),
    }
}

/// The extra columns of a job: every swept path but the shorthands, by its column name,
/// then each sampled axis's draw index as `<column>_sample` (int64).
fn extra_values(job: &Job) -> Vec<(String, ExtraValue)> {
    let swept = job
        .swept
        .iter()
        .filter(|(path, _)| !is_shorthand(path))
        .map(|(path, v)| (swept_column_name(path), extra_value(v)));
    let samples = job.samples.iter().map(|(path, k)| {
        (
            format!("{}_sample", swept_column_name(path)),
            ExtraValue::Int64(*k as i64),
        )
    });
    swept.chain(samples).collect()
}

/// The study's extra column declarations, in axis order, each typed by its values over
/// all jobs (integers and floats together are Float64).
pub(crate) fn extra_declarations(jobs: &[Job]) -> Vec<ExtraColumn> {
    let mut out: Vec<ExtraColumn> = Vec::new();
    for job in jobs {
        for (name, value) in extra_values(job) {
            let t = value.value_type();
            match out.iter_mut().find(|(n, _)| *n == name) {
                None => out.push((name, t)),
                Some((_, prev)) if *prev != t => {
                    if matches!(
                        (*prev, t),
                        (ValueType::Int64, ValueType::Float64)
                            | (ValueType::Float64, ValueType::Int64)
                    ) {
                        *prev = ValueType::Float64;
                    }
                }
                Some(_) => {}
            }
        }
    }
    out
}

/// Every `every`-th step of the histories (steps 0, every, 2·every, …); a NaN patch force
/// (that rail absent) becomes null.
pub fn force_rows(r: &SimulationResult, every: usize) -> ForceRows {
    let idx: Vec<usize> = (0..r.t_s.len()).step_by(every.max(1)).collect();
    let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let patch = |v: &[f64]| {
        idx.iter()
            .map(|&i| (!v[i].is_nan()).then_some(v[i]))
            .collect::<Vec<_>>()
    };
    ForceRows {
        t_s: pick(&r.t_s),
        x_m: pick(&r.x_m),
        force_n: pick(&r.force_n),
        force_wing_n: patch(&r.force_wing_n),
        force_nose_n: patch(&r.force_nose_n),
        wheel_z_m: pick(&r.wheel_z_m),
        rail_z_m: pick(&r.rail_z_m),
    }
}

/// Refuses results with a non-finite number (NaN patch forces mean "rail absent" and are
/// allowed; infinite ones are not).
pub(crate) fn check_finite(
    s: &RunSummary,
    r: &SimulationResult,
) -> std::result::Result<(), String> {
    if r.force_n.is_empty() {
        return Err("the time loop produced no steps".into());
    }
    let columns: [(&str, &[f64], bool); 7] = [
        ("t_s", &r.t_s, false),
        ("x_m", &r.x_m, false),
        ("force_n", &r.force_n, false),
        ("force_wing_n", &r.force_wing_n, true),
        ("force_nose_n", &r.force_nose_n, true),
        ("wheel_z_m", &r.wheel_z_m, false),
        ("rail_z_m", &r.rail_z_m, false),
    ];
    for (name, v, nan_ok) in columns {
        if let Some(i) = v
            .iter()
            .position(|x| !(x.is_finite() || nan_ok && x.is_nan()))
        {
            let t = r.t_s.get(i).copied().unwrap_or(f64::NAN);
            return Err(format!(
                "non-finite {name} = {} at step {i} (t = {t} s)",
                v[i]
            ));
        }
    }
    let summary = [
        ("peak_force_n", s.peak_force_n),
        ("peak_force_ratio", s.peak_force_ratio),
        ("min_force_n", s.min_force_n),
        ("loss_of_contact_s", s.loss_of_contact_s),
        ("peak_position_m", s.peak_position_m),
    ];
    match summary.iter().find(|(_, v)| !v.is_finite()) {
        Some((name, v)) => Err(format!("non-finite {name} = {v}")),
        None => Ok(()),
    }
}

/// The text of a panic payload.
pub(crate) fn panic_message(p: &(dyn Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(n: usize) -> SimulationResult {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-5).collect();
        SimulationResult {
            x_m: t.iter().map(|t| 30.0 * t).collect(),
            force_n: t.iter().map(|t| 1e5 + 1e7 * t).collect(),
            force_wing_n: t
                .iter()
                .enumerate()
                .map(|(i, _)| if i < 3 { 1e5 } else { f64::NAN })
                .collect(),
            force_nose_n: vec![f64::NAN; n],
            wheel_z_m: vec![0.0; n],
            rail_z_m: vec![-1e-4; n],
            t_s: t,
            dt_s: 1e-5,
            static_load_n: 1e5,
            ..Default::default()
        }
    }

    #[test]
    fn every_nth_step_is_kept_and_nan_patches_become_null() {
        let r = result(10);
        let f = force_rows(&r, 3);
        assert_eq!(f.len(), 4); // steps 0, 3, 6, 9
        assert_eq!(f.t_s, [0, 3, 6, 9].map(|i| i as f64 * 1e-5));
        assert_eq!(f.force_wing_n, [Some(1e5), None, None, None]);
        assert!(f.force_nose_n.iter().all(Option::is_none));
        assert_eq!(force_rows(&r, 1).len(), 10);
        assert_eq!(force_rows(&r, 10).len(), 1);
    }

    #[test]
    fn non_finite_results_are_refused() {
        let r = result(10);
        let s = RunSummary::from_result(&r);
        assert_eq!(check_finite(&s, &r), Ok(()));
        let mut bad = r.clone();
        bad.rail_z_m[4] = f64::NAN;
        let e = check_finite(&RunSummary::from_result(&bad), &bad).unwrap_err();
        assert!(e.contains("rail_z_m") && e.contains("step 4"), "{e}");
        let mut bad = r.clone();
        bad.force_nose_n[2] = f64::INFINITY;
        assert!(check_finite(&s, &bad).unwrap_err().contains("force_nose_n"));
        let empty = SimulationResult {
            static_load_n: 1.0,
            ..Default::default()
        };
        assert!(check_finite(&RunSummary::from_result(&empty), &empty).is_err());
    }

    #[test]
    fn swept_values_are_typed_by_their_toml_type() {
        assert_eq!(
            extra_value(&toml::Value::Float(60.0)),
            ExtraValue::Float64(60.0)
        );
        assert_eq!(extra_value(&toml::Value::Integer(3)), ExtraValue::Int64(3));
        assert_eq!(
            extra_value(&toml::Value::String("a.csv".into())),
            ExtraValue::Utf8("a.csv".into())
        );
        assert_eq!(
            extra_value(&toml::Value::Boolean(false)),
            ExtraValue::Bool(false)
        );
        assert!(is_shorthand("vehicle.speed_kmh") && is_shorthand("contact.model"));
        assert!(!is_shorthand("track.bays"));
    }

    #[test]
    fn implausible_results_are_warned_about() {
        let r = result(10);
        let s = RunSummary::from_result(&r);
        let mut f = crate::study::StudyFile::default();
        assert!(plausibility(&f, &s).is_empty());
        f.crossing.dip_angle_mrad = 200.0;
        f.vehicle.static_load_kn = 1e-6;
        let mut high = s;
        high.peak_force_ratio = 44.0;
        let w = plausibility(&f, &high);
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[0].contains("P/F0 = 44.0") && w[1].contains("200 mrad"));
        assert!(
            w[2].contains("1e-6 kN") || w[2].contains("0.000001 kN"),
            "{}",
            w[2]
        );
        // The dip of a table only labels the job.
        f.crossing.kind = crate::study::CrossingKind::Profile1d;
        f.crossing.table = Some("t.csv".into());
        assert_eq!(plausibility(&f, &s).len(), 1);
    }

    #[test]
    fn panic_payloads_become_text() {
        let p = std::panic::catch_unwind(|| panic!("boom {}", 7)).unwrap_err();
        assert_eq!(panic_message(p.as_ref()), "boom 7");
        let p = std::panic::catch_unwind(|| std::panic::panic_any(5u8)).unwrap_err();
        assert_eq!(panic_message(p.as_ref()), "(no message)");
    }
}
