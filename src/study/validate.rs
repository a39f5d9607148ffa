//! Validation of a whole study: every field within its range, and the fields consistent
//! with each other.
//!
//! Ranges live in the schema (`#[schemars(...)]` attributes in `config.rs`): every
//! stiffness, mass, length, spacing, modulus, density, load and speed strictly positive,
//! damping non-negative, 0 < ν < 0.5, 0 < energy tolerance < 0.1, counts ≥ 1 (bays ≥ 2),
//! 0 ≤ wing slope share ≤ 1. They are checked by walking the serialised study against
//! the schema (`walk.rs`), so a study built in code is held to the file's rules.
//!
//! Consistency, checked here (x from the TCP, which is over sleeper k_t; spacing L):
//! - FE track: sleepers k = 1 … bays − 1 at x_k = (k − k_t)·L; the clamped rail runs
//!   from −k_t·L to (bays − k_t)·L, so 1 ≤ k_t ≤ bays − 1, and with a crossing panel
//!   1 ≤ panel_first_sleeper < panel_last_sleeper ≤ bays − 1;
//! - FE track: the excitation positions, centre ± (length/2 + lead-in), lie strictly
//!   inside the rail;
//! - the generic crossing's transition x_t lies inside the section;
//! - time step Δt resolves the Green's function band: 1/(2Δt) ≥ f_cut (Nyquist), and
//!   every noise band: 1/(2Δt) ≥ the upper edge of the highest band (`check_noise_bands`);
//!   the taper starts below f_cut; T_g ≥ 10·Δt;
//! - speed V ≤ `simulation.green_max_speed_kmh` (the stored Green's functions start at
//!   lag d / V_max);
//! - `study.name` is safe as a file name ([`safe_file_name`]); path fields are not empty;
//! - the models fit together: `contact = "norm"` needs a 3-D crossing (`generic` or
//!   `measured`), `crossing.kind = "measured"` needs `crossing.file`, `contact.per_step`
//!   needs `contact = "norm"`; a flexible wheel on the lumped track is allowed.

use super::config::{StudyFile, TrackKind};
use super::{schema, walk};
use crate::{Error, Result};

/// Checks `study`; errors name `origin` as the file, the dotted field and why.
pub fn validate(study: &StudyFile, origin: &str) -> Result<()> {
    let value = toml::Value::try_from(study)
        .map_err(|e| Error::input(origin, "", format!("cannot represent the study: {e}")))?;
    let root = schema::study_schema_value();
    walk::Walker { root, origin }.check(root, &value, "")?;
    validate_consistency(study, origin)
}

/// The checks between fields of [`validate`], for a study whose every field is known to be
/// within its range (a grid job: see [`super::grid::for_each_job`]).
pub(crate) fn validate_consistency(study: &StudyFile, origin: &str) -> Result<()> {
    let with_origin = |(field, reason): (&str, String)| Error::input(origin, field, reason);
    check_names(study).map_err(with_origin)?;
    check_track_and_section(study).map_err(with_origin)?;
    check_time_and_green(study).map_err(with_origin)?;
    check_models(study).map_err(with_origin)?;
    study.train.resolve(origin)?;
    Ok(())
}

fn check_models(study: &StudyFile) -> Check {
    use super::config::{ContactModel, CrossingKind};
    let (c, k) = (&study.contact, &study.crossing);
    if c.model == ContactModel::Norm && !k.kind.is_3d() {
        let reason = format!(
            "the NORM contact needs the 3-D wheel and rail surfaces: set crossing.kind = \"generic\" or \"measured\", not {:?}",
            k.kind.as_str()
        );
        return Err(("contact.model", reason));
    }
    if c.per_step && c.model != ContactModel::Norm {
        let reason = "per_step solves NORM at every step: it needs contact.model = \"norm\"";
        return Err(("contact.per_step", reason.to_owned()));
    }
    if k.kind == CrossingKind::Measured && k.file.is_none() {
        let reason = "a measured crossing needs crossing.file = \"<slices file>.slcs\"";
        return Err(("crossing.file", reason.to_owned()));
    }
    if k.kind.is_3d() && k.table.is_some() {
        let reason = format!(
            "crossing.table is a profile-1d table: set crossing.kind = \"profile-1d\" to use it, or leave it out for the {:?} crossing",
            k.kind.as_str()
        );
        return Err(("crossing.table", reason));
    }
    Ok(())
}

/// A failed check: the dotted field and the reason.
type Check = std::result::Result<(), (&'static str, String)>;

fn check_names(study: &StudyFile) -> Check {
    if let Err(why) = safe_file_name(&study.study.name) {
        let reason = format!(
            "{:?} cannot name the results folder (results/<name>) and its files: {why}",
            study.study.name
        );
        return Err(("study.name", reason));
    }
    let paths = [
        ("track.section_table", &study.track.section_table),
        ("crossing.table", &study.crossing.table),
        ("crossing.file", &study.crossing.file),
        ("vehicle.wheel_outline", &study.vehicle.wheel_outline),
    ];
    for (field, path) in paths {
        if path.as_deref().is_some_and(|p| p.trim().is_empty()) {
            let reason = "an empty path; leave the field out to use the default";
            return Err((field, reason.to_owned()));
        }
    }
    let names = [
        ("vehicle.wheel_profile", &study.vehicle.wheel_profile),
        ("crossing.rail_profile", &study.crossing.rail_profile),
        (
            "crossing.design_wheel_profile",
            &study.crossing.design_wheel_profile,
        ),
        ("noise.roughness", &study.noise.roughness),
    ];
    for (field, v) in names {
        if v.trim().is_empty() {
            let reason =
                "empty: give a built-in name or a file; leave the field out for the default";
            return Err((field, reason.to_owned()));
        }
    }
    Ok(())
}

/// Characters a file name may not hold on common systems (besides control characters).
const UNSAFE_IN_FILE_NAMES: [char; 9] = ['/', '\\', ':', '*', '?', '"', '<', '>', '|'];

/// Whether `name` is safe as a file or folder name everywhere it is used (the results
/// folder, log lines, the manifest): 1–100 characters, no control characters (a newline
/// would split a log line), none of `/ \ : * ? " < > |`, no blanks at either end, not
/// starting with a dot (`.`, `..`, hidden files).
pub fn safe_file_name(name: &str) -> std::result::Result<(), String> {
    if name.trim().is_empty() {
        return Err("it is empty".into());
    }
    if let Some(c) = name.chars().find(|c| c.is_control()) {
        return Err(format!("it holds the control character {c:?}"));
    }
    if let Some(c) = name.chars().find(|c| UNSAFE_IN_FILE_NAMES.contains(c)) {
        return Err(format!(
            "it holds {c:?}; use letters, digits, `-`, `_`, `.` and blanks"
        ));
    }
    if name.trim() != name {
        return Err("it starts or ends with a blank".into());
    }
    if name.starts_with('.') {
        return Err("it starts with a dot".into());
    }
    if name.chars().count() > 100 {
        return Err("it is longer than 100 characters".into());
    }
    Ok(())
}

fn check_track_and_section(study: &StudyFile) -> Check {
    let (t, s, c) = (&study.track, &study.simulation, &study.crossing);
    let half = s.section_length_m / 2.0;
    let (lo, hi) = (s.section_center_m - half, s.section_center_m + half);
    if t.kind == TrackKind::Fe {
        let last = t.bays - 1;
        let missing = |k: usize| {
            format!(
                "sleeper {k} does not exist: with {} bays the sleepers are 1 … {last}",
                t.bays
            )
        };
        if t.tcp_sleeper > last {
            return Err(("track.tcp_sleeper", missing(t.tcp_sleeper)));
        }
        if t.crossing_panel && t.panel_last_sleeper > last {
            return Err(("track.panel_last_sleeper", missing(t.panel_last_sleeper)));
        }
        if t.crossing_panel && t.panel_first_sleeper >= t.panel_last_sleeper {
            let reason = format!(
                "must be below panel_last_sleeper = {}, found {}",
                t.panel_last_sleeper, t.panel_first_sleeper
            );
            return Err(("track.panel_first_sleeper", reason));
        }
        let rail_start = -(t.tcp_sleeper as f64) * t.sleeper_spacing_m;
        let rail_end = (t.bays - t.tcp_sleeper) as f64 * t.sleeper_spacing_m;
        let (first, end) = (lo - s.lead_in_m, hi + s.lead_in_m);
        if first <= rail_start || end >= rail_end {
            let reason =
                format!(
                "the section with its lead-in, {} … {} m from the TCP (centre {} m, length {} m, \
                 lead-in {} m), must lie inside the rail, {} … {} m ({} bays of {} m, TCP over \
                 sleeper {})",
                num(first), num(end), s.section_center_m, s.section_length_m, s.lead_in_m,
                num(rail_start), num(rail_end), t.bays, t.sleeper_spacing_m, t.tcp_sleeper
            );
            return Err(("simulation.section_length_m", reason));
        }
    }
    if c.kind == super::config::CrossingKind::Profile1d
        && c.table.is_none()
        && !(lo..=hi).contains(&c.transition_x_m)
    {
        let reason = format!(
            "the transition at x = {} m is outside the simulated section, {} … {} m",
            c.transition_x_m,
            num(lo),
            num(hi)
        );
        return Err(("crossing.transition_x_m", reason));
    }
    Ok(())
}

fn check_time_and_green(study: &StudyFile) -> Check {
    let s = &study.simulation;
    let dt = s.time_step_us * 1e-6;
    let nyquist_hz = 1.0 / (2.0 * dt);
    if nyquist_hz < s.green_cutoff_hz {
        let reason =
            format!(
            "time step too coarse for the frequency range: {} µs gives 1/(2·dt) = {} Hz, below \
             green_cutoff_hz = {} Hz; use time_step_us ≤ {}",
            s.time_step_us, num(nyquist_hz), s.green_cutoff_hz, num(1e6 / (2.0 * s.green_cutoff_hz))
        );
        return Err(("simulation.time_step_us", reason));
    }
    check_noise_bands(study)?;
    if s.green_taper_start_hz >= s.green_cutoff_hz {
        let reason = format!(
            "the taper must start below green_cutoff_hz = {} Hz, found {} Hz",
            s.green_cutoff_hz, s.green_taper_start_hz
        );
        return Err(("simulation.green_taper_start_hz", reason));
    }
    if s.green_duration_s < 10.0 * dt {
        let reason = format!(
            "must cover at least 10 time steps ({} s at {} µs), found {} s",
            num(10.0 * dt),
            s.time_step_us,
            s.green_duration_s
        );
        return Err(("simulation.green_duration_s", reason));
    }
    let v = &study.vehicle;
    if v.speed_kmh > s.green_max_speed_kmh {
        let reason = format!(
            "{} km/h exceeds simulation.green_max_speed_kmh = {} km/h, the highest speed the \
             stored Green's functions serve",
            v.speed_kmh, s.green_max_speed_kmh
        );
        return Err(("vehicle.speed_kmh", reason));
    }
    Ok(())
}

/// The time step against the noise stage's one-third octave bands.
///
/// The noise stage takes the band energies of the contact force history, which is sampled
/// at Δt and so holds nothing above the Nyquist frequency 1/(2Δt). A band partly above it
/// would get only the part below (its level too low by the missing share, silently), a band
/// wholly above it no energy at all (−∞ dB). Every band must therefore lie below the
/// Nyquist frequency: the upper edge of the highest band, $f_2 = 10^{(k+1/2)/10}$ Hz for
/// band k (IEC 61260-1, base ten; 11.22 kHz for the 10 kHz band), must not exceed 1/(2Δt),
/// i.e. Δt ≤ 1/(2 f_2) (44.6 µs for bands up to 10 kHz). The error names both ways out: a
/// finer time step, or a lower `noise.band_max_hz`. The content between the Green's
/// cut-off and the Nyquist frequency is the wheel on its contact spring against a rail
/// that no longer responds; it is part of the record and is analysed as such.
fn check_noise_bands(study: &StudyFile) -> Check {
    use crate::spectral::ThirdOctave;
    let (s, n) = (&study.simulation, &study.noise);
    let nyquist_hz = 1.0 / (2.0 * s.time_step_us * 1e-6);
    let Some(top) = ThirdOctave::range(n.band_min_hz, n.band_max_hz).pop() else {
        return Ok(());
    };
    if top.upper_hz() <= nyquist_hz {
        return Ok(());
    }
    let fitting = ThirdOctave {
        index: (10.0 * nyquist_hz.log10() - 0.5).floor() as i32,
    };
    let lower_bands = if fitting.index >= ThirdOctave::from_nominal_hz(n.band_min_hz).index {
        format!(", or noise.band_max_hz ≤ {}", fitting.nominal_hz())
    } else {
        String::new()
    };
    let reason = format!(
        "{} µs resolves the contact force only up to 1/(2·dt) = {:.0} Hz, below the top of \
         the highest noise band ({} Hz band, up to {:.0} Hz; noise.band_max_hz = {}): use \
         time_step_us ≤ {}{lower_bands}",
        s.time_step_us,
        nyquist_hz,
        top.nominal_hz(),
        top.upper_hz(),
        n.band_max_hz,
        (1e6 / (2.0 * top.upper_hz()) * 100.0).floor() / 100.0,
    );
    Err(("simulation.time_step_us", reason))
}

/// A computed number for a message, without float noise (41.900000000000006 → 41.9).
fn num(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(9 - x.abs().log10().ceil() as i32);
    (x * scale).round() / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The field and reason of the input error that `study` must give.
    fn input_error(study: &StudyFile) -> (String, String) {
        match validate(study, "t.toml") {
            Err(Error::Input { field, reason, .. }) => (field, reason),
            other => panic!("expected an input error, got {other:?}"),
        }
    }

    fn field_of(study: &StudyFile) -> String {
        input_error(study).0
    }

    #[test]
    fn the_default_study_is_valid() {
        validate(&StudyFile::default(), "t.toml").unwrap();
    }

    #[test]
    fn ranges_come_from_the_schema() {
        let mut s = StudyFile::default();
        s.track.rail_poisson_ratio = 0.5;
        assert_eq!(field_of(&s), "track.rail_poisson_ratio");
        let mut s = StudyFile::default();
        s.vehicle.primary_damping_kns_per_m = 0.0; // damping may be zero
        validate(&s, "t.toml").unwrap();
        s.vehicle.primary_damping_kns_per_m = -1.0;
        assert_eq!(field_of(&s), "vehicle.primary_damping_kns_per_m");
        let mut s = StudyFile::default();
        s.track.bays = 1;
        assert_eq!(field_of(&s), "track.bays");
        let mut s = StudyFile::default();
        s.crossing.wing_slope_share = 1.5;
        assert_eq!(field_of(&s), "crossing.wing_slope_share");
        let mut s = StudyFile::default();
        s.simulation.green_energy_tolerance = 0.1;
        assert_eq!(field_of(&s), "simulation.green_energy_tolerance");
        let mut s = StudyFile::default();
        s.vehicle.static_load_kn = f64::NAN;
        assert_eq!(field_of(&s), "vehicle.static_load_kn");
    }

    #[test]
    fn sleeper_indices_must_exist_and_be_ordered() {
        let mut s = StudyFile::default();
        s.track.tcp_sleeper = 140;
        assert_eq!(field_of(&s), "track.tcp_sleeper");
        let mut s = StudyFile::default();
        s.track.panel_first_sleeper = 90;
        assert_eq!(field_of(&s), "track.panel_first_sleeper");
        s.track.crossing_panel = false; // the panel's sleepers do not matter then
        validate(&s, "t.toml").unwrap();
        let mut s = StudyFile::default();
        s.track.panel_last_sleeper = 140;
        assert_eq!(field_of(&s), "track.panel_last_sleeper");
    }

    #[test]
    fn the_section_must_fit_between_the_clamped_ends() {
        // Rail from −70·0.6 = −42 m to +42 m; section 10 m centred on 0, lead-in 3 m.
        let mut s = StudyFile::default();
        s.simulation.section_center_m = 33.9; // last excitation point 33.9 + 5 + 3 = 41.9 m
        s.crossing.transition_x_m = 33.9;
        validate(&s, "t.toml").unwrap();
        s.simulation.section_center_m = 34.0; // reaches the clamped end at 42 m
        s.crossing.transition_x_m = 34.0;
        assert_eq!(field_of(&s), "simulation.section_length_m");
        s.track.kind = TrackKind::Lumped; // no rail ends for the lumped track
        validate(&s, "t.toml").unwrap();
    }

    #[test]
    fn the_transition_must_be_inside_the_section() {
        let mut s = StudyFile::default();
        s.crossing.kind = crate::study::CrossingKind::Profile1d;
        s.crossing.transition_x_m = 5.0; // the section's end: still inside
        validate(&s, "t.toml").unwrap();
        s.crossing.transition_x_m = 5.01;
        assert_eq!(field_of(&s), "crossing.transition_x_m");
        s.crossing.table = Some("geometry.csv".into()); // the table sets the geometry
        validate(&s, "t.toml").unwrap();
    }

    #[test]
    fn the_time_step_must_resolve_the_cutoff() {
        let mut s = StudyFile::default();
        s.noise.band_max_hz = 6300.0; // top edge 7079 Hz: the bands do not limit here
        s.simulation.time_step_us = 62.5; // 1/(2·62.5 µs) = 8000 Hz exactly
        validate(&s, "t.toml").unwrap();
        s.simulation.time_step_us = 63.0;
        assert_eq!(field_of(&s), "simulation.time_step_us");
    }

    fn reason_of(study: &StudyFile) -> String {
        input_error(study).1
    }

    #[test]
    fn the_time_step_must_resolve_every_noise_band() {
        // 10 kHz band: 8913 … 11220 Hz; 1/(2Δt) ≥ 11220 Hz needs Δt ≤ 44.56 µs.
        let mut s = StudyFile::default();
        s.simulation.time_step_us = 44.5;
        validate(&s, "t.toml").unwrap();
        for dt in [44.7, 56.0, 57.0, 62.5] {
            s.simulation.time_step_us = dt;
            assert_eq!(field_of(&s), "simulation.time_step_us", "{dt} µs");
        }
        let r = reason_of(&s);
        assert!(r.contains("8000 Hz") && r.contains("11220 Hz"), "{r}");
        assert!(r.contains("time_step_us ≤ 44.56"), "{r}");
        assert!(r.contains("noise.band_max_hz ≤ 6300"), "{r}");
        s.noise.band_max_hz = 6300.0;
        validate(&s, "t.toml").unwrap();
        // 500 µs with a 1 kHz cut-off: bands up to 800 Hz (edge 891 Hz) only.
        s.simulation.time_step_us = 500.0;
        s.simulation.green_cutoff_hz = 1000.0;
        s.simulation.green_taper_start_hz = 800.0;
        assert!(reason_of(&s).contains("noise.band_max_hz ≤ 800"));
        s.noise.band_max_hz = 800.0;
        validate(&s, "t.toml").unwrap();
    }

    #[test]
    fn green_settings_and_speed_are_consistent() {
        let mut s = StudyFile::default();
        s.simulation.green_taper_start_hz = 8000.0;
        assert_eq!(field_of(&s), "simulation.green_taper_start_hz");
        let mut s = StudyFile::default();
        s.simulation.green_duration_s = 1e-4; // 5 steps of 20 µs
        assert_eq!(field_of(&s), "simulation.green_duration_s");
        let mut s = StudyFile::default();
        s.vehicle.speed_kmh = 300.0;
        validate(&s, "t.toml").unwrap();
        s.vehicle.speed_kmh = 301.0;
        assert_eq!(field_of(&s), "vehicle.speed_kmh");
    }

    #[test]
    fn the_study_name_must_be_a_folder_name() {
        let mut s = StudyFile::default();
        s.study.name = "a/b".into();
        assert_eq!(field_of(&s), "study.name");
        s.study.name = String::new();
        assert_eq!(field_of(&s), "study.name");
        for bad in ["a\nb", "tab\there", "..", ".hidden", "a:b", " pad", "nul\0"] {
            s.study.name = bad.into();
            assert_eq!(field_of(&s), "study.name", "{bad:?}");
        }
        for good in ["paper", "uk_crossing", "run 2 (fe)", "v1.2-x"] {
            s.study.name = good.into();
            validate(&s, "t.toml").unwrap();
        }
    }
}
