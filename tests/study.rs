//! The study file end to end: parse errors (unknown fields with suggestions, wrong
//! types, out-of-range values), consistency checks, grid expansion (count, order,
//! shorthands), the resolved-TOML round trip, the committed schema and the job ids.

use std::path::Path;

use railimpact::study::{
    self, check_report, expand, job_id, parse_study_str, resolved_toml, swept_column_name,
    StudyFile,
};
use railimpact::Error;

/// The default study's job id, frozen. It changes only with a model-version bump (caches
/// and results are keyed by it): regenerate it with `scripts/regen-golden`, never by hand
/// to make a failing test pass. If this test fails and `canonical_form_is_frozen` passes,
/// a field or a default of `StudyFile` changed.
const DEFAULT_JOB_ID: &str = "9c4cf7806ceb33f4";

fn parse(text: &str) -> railimpact::Result<study::LoadedStudy> {
    parse_study_str(text, "s.toml", Path::new("."))
}

/// The (field, reason) of the input error that `text` must give.
fn input_error(result: railimpact::Result<impl std::fmt::Debug>) -> (String, String) {
    match result {
        Err(Error::Input {
            file,
            field,
            reason,
        }) => {
            assert_eq!(file, "s.toml");
            (field, reason)
        }
        other => panic!("expected an input error, got {other:?}"),
    }
}

fn parse_error(text: &str) -> (String, String) {
    input_error(parse(text))
}

fn expand_error(text: &str) -> (String, String) {
    input_error(expand(&parse(text).unwrap()))
}

fn jobs(text: &str) -> Vec<study::Job> {
    expand(&parse(text).unwrap()).unwrap()
}

// ---- unknown fields, types, ranges -------------------------------------------------------

#[test]
fn unknown_table_at_the_top_suggests_the_nearest() {
    let (field, reason) = parse_error("[trak]\nbays = 100\n");
    assert_eq!(field, "trak");
    assert_eq!(reason, "unknown field `trak`; did you mean `track`?");
}

#[test]
fn unknown_nested_field_suggests_within_its_table() {
    let (field, reason) = parse_error("[track]\npad_stifness_kn_per_mm = 60\n");
    assert_eq!(field, "track.pad_stifness_kn_per_mm");
    assert_eq!(
        reason,
        "unknown field `pad_stifness_kn_per_mm`; did you mean `pad_stiffness_kn_per_mm`?"
    );
}

#[test]
fn unknown_field_far_from_any_name_lists_the_valid_ones() {
    let (field, reason) = parse_error("[contact]\ncolour = \"red\"\n");
    assert_eq!(field, "contact.colour");
    assert!(
        reason.starts_with("unknown field `colour`; expected one of "),
        "{reason}"
    );
    assert!(reason.contains("`hertz_stiffness_kn_per_mm`"), "{reason}");
}

#[test]
fn unknown_grid_key_suggests_the_nearest() {
    let (field, reason) = parse_error("[grid]\n\"track.pad_stifness_kn_per_mm\" = [40, 60]\n");
    assert_eq!(field, "grid.track.pad_stifness_kn_per_mm");
    assert!(
        reason.ends_with("did you mean `track.pad_stiffness_kn_per_mm`?"),
        "{reason}"
    );
    let (field, reason) = parse_error("[grid]\nspeed = [80]\n");
    assert_eq!(field, "grid.speed");
    assert!(reason.ends_with("did you mean `speed_kmh`?"), "{reason}");
}

#[test]
fn wrong_types_name_the_field_and_both_types() {
    let (field, reason) = parse_error("[vehicle]\nspeed_kmh = \"fast\"\n");
    assert_eq!(field, "vehicle.speed_kmh");
    assert_eq!(reason, "expected a number, found a string \"fast\"");
    let (field, reason) = parse_error("[track]\nbays = 140.5\n");
    assert_eq!(field, "track.bays");
    assert_eq!(
        reason,
        "expected a whole number, found a decimal number 140.5"
    );
    let (field, reason) = parse_error("vehicle = 3\n");
    assert_eq!(field, "vehicle");
    assert_eq!(reason, "expected a table, found a whole number 3");
}

#[test]
fn unknown_enum_values_suggest_the_nearest() {
    let (field, reason) = parse_error("[vehicle]\nmove = \"faceing\"\n");
    assert_eq!(field, "vehicle.move");
    assert_eq!(reason, "unknown value `faceing`; did you mean `facing`?");
}

#[test]
fn negative_stiffness_zero_mass_and_zero_spacing_are_refused() {
    let (field, reason) = parse_error("[track]\npad_stiffness_kn_per_mm = -60\n");
    assert_eq!(field, "track.pad_stiffness_kn_per_mm");
    assert_eq!(reason, "must be positive (greater than 0), found -60");
    let (field, _) = parse_error("[vehicle]\nunsprung_mass_kg = 0\n");
    assert_eq!(field, "vehicle.unsprung_mass_kg");
    let (field, _) = parse_error("[track]\nsleeper_spacing_m = 0.0\n");
    assert_eq!(field, "track.sleeper_spacing_m");
    // The same rules hold for a study built in code.
    let mut s = StudyFile::default();
    s.track.ballast_stiffness_kn_per_mm = -1.0;
    let (field, _) = input_error(study::validate(&s, "s.toml"));
    assert_eq!(field, "track.ballast_stiffness_kn_per_mm");
}

#[test]
fn a_section_longer_than_the_track_is_refused() {
    // Rail from −42 m to +42 m; 100 m of section cannot fit.
    let (field, reason) = expand_error("[simulation]\nsection_length_m = 100\n");
    assert_eq!(field, "simulation.section_length_m");
    assert!(
        reason.contains("-53 … 53 m") && reason.contains("-42 … 42 m"),
        "{reason}"
    );
}

#[test]
fn a_too_coarse_time_step_is_refused() {
    let (field, reason) = expand_error("[simulation]\ntime_step_us = 100\n");
    assert_eq!(field, "simulation.time_step_us");
    assert!(
        reason.starts_with("time step too coarse for the frequency range"),
        "{reason}"
    );
    assert!(
        reason.contains("5000 Hz") && reason.contains("8000 Hz") && reason.contains("62.5"),
        "{reason}"
    );
}

#[test]
fn syntax_errors_name_line_and_column() {
    let (field, reason) = parse_error("[study]\nname = \"x\n");
    assert_eq!(field, "study.name");
    assert!(
        reason.starts_with("invalid TOML at line 2, column"),
        "{reason}"
    );
}

// ---- grid ----------------------------------------------------------------------------------

const GRID: &str = r#"
[grid]
"track.pad_stiffness_kn_per_mm" = [40, 120]
move = ["facing", "trailing"]
speed_kmh = [80, 100, 120]
dip_angle_mrad = [6, 12]
"#;

#[test]
fn grid_expands_to_the_product_in_the_documented_order() {
    let jobs = jobs(GRID);
    assert_eq!(jobs.len(), 3 * 2 * 2 * 2);
    let paths: Vec<&str> = jobs[0].swept.iter().map(|(p, _)| p.as_str()).collect();
    assert_eq!(
        paths,
        [
            "vehicle.speed_kmh",
            "crossing.dip_angle_mrad",
            "vehicle.move",
            "track.pad_stiffness_kn_per_mm"
        ]
    );
    // Last axis fastest: job i = ((speed·2 + dip)·2 + move)·2 + pad.
    for (i, job) in jobs.iter().enumerate() {
        assert_eq!(job.index, i);
        let (speed, dip, mv, pad) = (i / 8, (i / 4) % 2, (i / 2) % 2, i % 2);
        assert_eq!(job.file.vehicle.speed_kmh, [80.0, 100.0, 120.0][speed]);
        assert_eq!(job.file.crossing.dip_angle_mrad, [6.0, 12.0][dip]);
        assert_eq!(
            job.file.vehicle.r#move,
            [study::Move::Facing, study::Move::Trailing][mv]
        );
        assert_eq!(job.file.track.pad_stiffness_kn_per_mm, [40.0, 120.0][pad]);
        assert!(job.file.grid.is_empty());
    }
}

#[test]
fn shorthands_set_their_fields_and_keep_their_column_names() {
    let jobs = jobs("[grid]\nspeed_kmh = [90]\ndip_angle_mrad = [18]\nmove = [\"trailing\"]\nwheel = [\"rigid\"]\ncontact = [\"hertz\"]\n");
    assert_eq!(jobs.len(), 1);
    let f = &jobs[0].file;
    assert_eq!(
        (f.vehicle.speed_kmh, f.crossing.dip_angle_mrad),
        (90.0, 18.0)
    );
    assert_eq!(f.vehicle.r#move, study::Move::Trailing);
    let swept: Vec<(&str, String)> = jobs[0]
        .swept
        .iter()
        .map(|(p, v)| (p.as_str(), v.to_string()))
        .collect();
    assert_eq!(
        swept,
        [
            ("vehicle.speed_kmh", "90.0".to_owned()), // integers become floats for decimal fields
            ("crossing.dip_angle_mrad", "18.0".to_owned()),
            ("vehicle.move", "\"trailing\"".to_owned()),
            ("vehicle.wheel", "\"rigid\"".to_owned()),
            ("contact.model", "\"hertz\"".to_owned()),
        ]
    );
    let columns: Vec<String> = jobs[0]
        .swept
        .iter()
        .map(|(p, _)| swept_column_name(p))
        .collect();
    assert_eq!(
        columns,
        ["speed_kmh", "dip_angle_mrad", "move", "wheel", "contact"]
    );
}

#[test]
fn unquoted_dotted_grid_keys_mean_the_quoted_ones() {
    let quoted = jobs("[grid]\n\"track.bays\" = [120, 140]\n");
    let dotted = jobs("[grid]\ntrack.bays = [120, 140]\n");
    assert_eq!(quoted, dotted);
    let (field, reason) = parse_error("[grid]\n\"track.bays\" = [120]\ntrack.bays = [140]\n");
    assert_eq!(
        (field.as_str(), reason.as_str()),
        (
            "grid.track.bays",
            "given twice (once quoted, once as dotted keys)"
        )
    );
    let (field, reason) = parse_error("[grid]\nspeed_kmh = 80\n");
    assert_eq!(
        (field.as_str(), reason.as_str()),
        (
            "grid.speed_kmh",
            "expected a list, or a table of a sampled axis or a folder, found a whole number 80"
        )
    );
}

#[test]
fn an_empty_grid_is_one_job_and_an_empty_list_is_an_error() {
    let one = jobs("[vehicle]\nspeed_kmh = 140\n");
    assert_eq!(one.len(), 1);
    assert!(one[0].swept.is_empty());
    assert_eq!(one[0].file.vehicle.speed_kmh, 140.0);
    let (field, reason) = parse_error("[grid]\nspeed_kmh = []\n");
    assert_eq!(field, "grid.speed_kmh");
    assert!(reason.contains("empty list"), "{reason}");
}

#[test]
fn grid_values_are_checked_against_their_field() {
    let (field, reason) = parse_error("[grid]\nspeed_kmh = [80, 100, \"fast\"]\n");
    assert_eq!(field, "grid.speed_kmh[2]");
    assert_eq!(reason, "expected a number, found a string \"fast\"");
    let (field, _) = parse_error("[grid]\n\"track.bays\" = [100, 1]\n");
    assert_eq!(field, "grid.track.bays[1]");
    let (field, reason) = parse_error("[grid]\nmove = [\"facing\", \"trailng\"]\n");
    assert_eq!(field, "grid.move[1]");
    assert!(reason.ends_with("did you mean `trailing`?"), "{reason}");
    let (field, reason) = parse_error("[grid]\nspeed_kmh = [100, 100.0]\n");
    assert_eq!(field, "grid.speed_kmh[1]");
    assert!(reason.contains("listed twice"), "{reason}");
    let (field, reason) = parse_error("[grid]\nspeed_kmh = [100]\n\"vehicle.speed_kmh\" = [120]\n");
    assert!(field.starts_with("grid."), "{field}");
    assert!(reason.contains("both sweep vehicle.speed_kmh"), "{reason}");
}

#[test]
fn a_swept_value_that_fails_validation_is_named_by_its_grid_key() {
    let (field, reason) = expand_error("[grid]\nspeed_kmh = [100, 250, 350]\n");
    assert_eq!(field, "grid.speed_kmh[2]");
    assert!(
        reason.contains("350 km/h exceeds simulation.green_max_speed_kmh = 300"),
        "{reason}"
    );
    // A combination that fails on a field that is not swept names the job's values.
    let (field, reason) = expand_error("[grid]\n\"simulation.green_max_speed_kmh\" = [300, 90]\n");
    assert_eq!(field, "vehicle.speed_kmh");
    assert!(
        reason.ends_with("(in job 1: simulation.green_max_speed_kmh = 90.0)"),
        "{reason}"
    );
}

#[test]
fn files_named_by_the_study_must_exist_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(
        &path,
        "[crossing]\nkind = \"profile-1d\"\ntable = \"geometry.csv\"\n",
    )
    .unwrap();
    let loaded = study::load_study(&path).unwrap();
    assert_eq!(loaded.dir, dir.path());
    let err = expand(&loaded).unwrap_err();
    assert!(err.is_input());
    assert!(
        err.to_string().contains("crossing.table: no such file"),
        "{err}"
    );
    std::fs::write(dir.path().join("geometry.csv"), "x_m,wing_z_m,nose_z_m\n").unwrap();
    assert_eq!(expand(&loaded).unwrap().len(), 1);
}

#[test]
fn check_report_lists_every_job() {
    let loaded = parse(&format!("[study]\nname = \"sweep\"\n{GRID}")).unwrap();
    let jobs = expand(&loaded).unwrap();
    let report = check_report(&loaded, &jobs);
    assert!(
        report.starts_with("study `sweep` (s.toml): 24 jobs\n"),
        "{report}"
    );
    assert!(report.contains(
        "speed_kmh (3) × dip_angle_mrad (2) × move (2) × track_pad_stiffness_kn_per_mm (2)"
    ));
    for job in &jobs {
        assert!(report.contains(&job.id), "job {} missing", job.index);
    }
    assert_eq!(report.lines().count(), 2 + 1 + jobs.len());
}

// ---- resolved TOML ---------------------------------------------------------------------

#[test]
fn resolved_toml_round_trips() {
    let mut s = StudyFile::default();
    s.study.name = "round".into();
    s.track.section_table = Some("a(x).csv".into());
    s.track.rail_second_moment_m4 = 3.05e-5 * (1.0 + f64::EPSILON);
    s.simulation.green_energy_tolerance = 1.0 / 3.0 * 1e-3;
    s.grid.insert(
        "speed_kmh".into(),
        toml::Value::Array(vec![toml::Value::Float(80.0), toml::Value::Float(120.0)]),
    );
    for file in [StudyFile::default(), s] {
        let text = resolved_toml(&file);
        assert_eq!(parse(&text).unwrap().file, file, "{text}");
    }
}

#[test]
fn resolved_toml_writes_every_default() {
    let text = resolved_toml(&StudyFile::default());
    for key in [
        "pad_stiffness_kn_per_mm = 60.0",
        "bays = 140",
        "move = \"facing\"",
        "output_every = 5",
    ] {
        assert!(text.contains(key), "{key} missing from\n{text}");
    }
}

// ---- schema ------------------------------------------------------------------------------

const SCHEMA_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/schemas/study.schema.json");

#[test]
fn committed_schema_matches_the_code() {
    let committed = std::fs::read_to_string(SCHEMA_FILE).unwrap_or_default();
    assert!(
        committed == study::schema::study_schema_json(),
        "schemas/study.schema.json is out of date: run scripts/regen-golden"
    );
}

/// Run by `scripts/regen-golden`: writes the schema file and prints the default job id.
#[test]
#[ignore]
fn regen_golden() {
    std::fs::write(SCHEMA_FILE, study::schema::study_schema_json()).unwrap();
    println!("DEFAULT_JOB_ID={}", job_id(&StudyFile::default()));
}

// ---- job ids -------------------------------------------------------------------------------

#[test]
fn golden_default_job_id() {
    assert_eq!(job_id(&StudyFile::default()), DEFAULT_JOB_ID);
}

#[test]
fn canonical_form_is_frozen() {
    let v = serde_json::json!({"track": {"bays": 140, "sleeper_spacing_m": 0.6}, "crossing": {"table": null}});
    assert_eq!(
        railimpact::cache::canonical::canonical_json(&v),
        r#"{"crossing":{"table":null},"track":{"bays":140,"sleeper_spacing_m":0.6}}"#
    );
    // The hashed text is the study's JSON without `study` and `grid`, in canonical form.
    let mut s = StudyFile::default();
    s.study.name = "ignored".into();
    s.grid.insert(
        "speed_kmh".into(),
        toml::Value::Array(vec![toml::Value::Float(80.0)]),
    );
    let text = study::jobid::canonical_parameters(&s);
    let mut expected = serde_json::to_value(&s).unwrap();
    expected
        .as_object_mut()
        .unwrap()
        .retain(|k, _| k != "study" && k != "grid");
    assert_eq!(
        text,
        railimpact::cache::canonical::canonical_json(&expected)
    );
    assert!(!text.contains("ignored"));
    assert!(text.starts_with(r#"{"contact":{"#), "{text}");
}

/// Every leaf of a value tree, as (dotted path, value).
fn leaves(value: &toml::Value, path: &str, out: &mut Vec<(String, toml::Value)>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                leaves(v, &p, out);
            }
        }
        other => out.push((path.to_owned(), other.clone())),
    }
}

#[test]
fn job_ids_differ_when_any_physics_field_differs() {
    let base = StudyFile::default();
    let mut raw = toml::Value::try_from(&base).unwrap();
    raw["track"]
        .as_table_mut()
        .unwrap()
        .insert("section_table".into(), "a.csv".into());
    raw["crossing"]
        .as_table_mut()
        .unwrap()
        .insert("table".into(), "c.csv".into());
    let mut all = Vec::new();
    leaves(&raw, "", &mut all);
    let base_id = job_id(&base);
    let mut ids = std::collections::HashSet::new();
    let mut tried = 0;
    for (path, value) in all {
        if path.starts_with("study.") || path == "grid" {
            continue;
        }
        let changed: toml::Value = match value {
            toml::Value::Float(x) => (x * 1.1 + 0.1).into(),
            toml::Value::Integer(i) => (i + 1).into(),
            toml::Value::Boolean(b) => (!b).into(),
            toml::Value::String(s) if path.ends_with("table") => format!("{s}.other").into(),
            toml::Value::String(s) => match s.as_str() {
                "facing" => "trailing".into(),
                "fe" => "lumped".into(),
                "rigid" => "flexible".into(),
                "hertz" => "norm".into(),
                "generic" => "profile-1d".into(),
                // Names or files: any other value is another input.
                _ => format!("{s}.other").into(),
            },
            other => panic!("unexpected leaf {path} = {other}"),
        };
        let mut modified = raw.clone();
        let mut parts: Vec<&str> = path.split('.').collect();
        let key = parts.pop().unwrap();
        let mut t = &mut modified;
        for p in parts {
            t = &mut t[p];
        }
        t.as_table_mut().unwrap().insert(key.into(), changed);
        let file: StudyFile = modified.try_into().unwrap();
        let id = job_id(&file);
        assert_ne!(id, base_id, "{path} does not change the job id");
        assert!(ids.insert(id), "{path} gives the id of another change");
        tried += 1;
    }
    assert!(tried >= 40, "only {tried} fields tried");
}

#[test]
fn equal_jobs_have_equal_ids() {
    // A grid point and the same study written out by hand are one job.
    let swept = jobs("[grid]\nspeed_kmh = [80, 120]\n\"track.bays\" = [120, 140]\n");
    let single =
        jobs("[vehicle]\nspeed_kmh = 120.0\n[track]\nbays = 120\n[study]\nname = \"other\"\n");
    assert_eq!(swept[2].id, single[0].id);
    assert_eq!(
        swept[3].id,
        job_id(&StudyFile {
            vehicle: single[0].file.vehicle.clone(),
            ..Default::default()
        })
    );
    // And the resolved TOML of a job is that job again.
    let again = parse(&resolved_toml(&swept[1].file)).unwrap();
    assert_eq!(job_id(&again.file), swept[1].id);
}
