//! Every bad input refused before the first job (exit 2, nothing written), resources
//! estimated and bounded, warnings for ignored fields and implausible results, options that
//! name themselves in their errors: the binary end to end.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn railimpact(args: &[&str], cache: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railimpact"))
        .args(args)
        .env("RAILIMPACT_CACHE", cache)
        .env_remove("RAYON_NUM_THREADS")
        .env_remove("SLURM_CPUS_PER_TASK")
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A quick study: lumped track, the generic 1-D pair, a 1 m section.
const QUICK: &str = r#"[study]
name = "v"

[track]
kind = "lumped"

[crossing]
kind = "profile-1d"

[simulation]
section_length_m = 1.0
green_duration_s = 0.1
"#;

/// A temporary folder with `s.toml` holding `text` (and `files` beside it).
struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    fn new(text: &str, files: &[(&str, &[u8])]) -> Self {
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join("s.toml"), text).unwrap();
        for (name, bytes) in files {
            fs::write(dir.path().join(name), bytes).unwrap();
        }
        Case { dir }
    }
    fn study(&self) -> String {
        self.dir.path().join("s.toml").display().to_string()
    }
    fn out(&self) -> PathBuf {
        self.dir.path().join("out")
    }
    fn cache(&self) -> PathBuf {
        self.dir.path().join("cache")
    }
    fn check(&self, extra: &[&str]) -> Output {
        let study = self.study();
        let mut args = vec!["check", study.as_str()];
        args.extend(extra);
        railimpact(&args, &self.cache())
    }
    fn run(&self, extra: &[&str]) -> Output {
        let (study, out) = (self.study(), self.out().display().to_string());
        let mut args = vec![
            "run",
            study.as_str(),
            "--out",
            out.as_str(),
            "--quiet",
            "--no-plots",
        ];
        args.extend(extra);
        railimpact(&args, &self.cache())
    }
    /// `check` and `run` both exit 2 with every `needle` in the message, and `run` has
    /// written nothing: no results folder, no cache folder.
    fn refused(&self, needles: &[&str]) {
        for (what, o) in [("check", self.check(&[])), ("run", self.run(&[]))] {
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{what}: {err}");
            for n in needles {
                assert!(err.contains(n), "{what}: {n:?} not in {err}");
            }
            assert!(!err.contains("panicked"), "{what}: {err}");
        }
        assert!(!self.out().exists(), "the results folder was created");
        assert!(!self.cache().exists(), "the cache folder was created");
    }
}

/// QUICK with `line` in table `[section]` (appended when QUICK has no such table).
fn with(section: &str, line: &str) -> String {
    let header = format!("[{section}]\n");
    if QUICK.contains(&header) {
        QUICK.replacen(&header, &format!("{header}{line}\n"), 1)
    } else {
        format!("{QUICK}\n{header}{line}\n")
    }
}

#[test]
fn time_steps_that_do_not_resolve_the_noise_bands_are_refused_naming_the_fix() {
    for dt in ["57", "62.5"] {
        let c = Case::new(&with("simulation", &format!("time_step_us = {dt}")), &[]);
        c.refused(&[
            "simulation.time_step_us",
            "time_step_us ≤ 44.56",
            "noise.band_max_hz ≤ 6300",
        ]);
    }
    let text = with(
        "simulation",
        "time_step_us = 500\ngreen_cutoff_hz = 1000\ngreen_taper_start_hz = 800",
    );
    Case::new(&text, &[]).refused(&["simulation.time_step_us", "noise.band_max_hz ≤ 800"]);
    // With the bands inside the resolved range the same time step runs, every level finite.
    let c = Case::new(&format!("{text}\n[noise]\nband_max_hz = 800\n"), &[]);
    let o = c.run(&[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn values_that_cannot_be_run_are_refused_before_anything_is_written() {
    let fe = |line: &str| QUICK.replace("kind = \"lumped\"", &format!("kind = \"fe\"\n{line}"));
    let cases = [
        (fe("elements_per_bay = 1000000"), "degrees of freedom"),
        (fe("bays = 1000000000"), "degrees of freedom"),
        (with("simulation", "time_step_us = 0.003"), "FFT samples"),
        (
            QUICK.replace("section_length_m = 1.0", "section_length_m = 1e9"),
            "time steps",
        ),
        (with("vehicle", "speed_kmh = 0.001"), "time steps"),
    ];
    for (text, needle) in cases {
        Case::new(&text, &[]).refused(&[needle, "above the bound"]);
    }
}

#[test]
fn check_prints_the_estimate_and_run_holds_it_to_max_memory() {
    let c = Case::new(QUICK, &[]);
    let o = c.check(&[]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        out.contains("resources (estimate): 1 Green's set (1 degrees of freedom"),
        "{out}"
    );
    assert!(
        out.contains("steps per job") && out.contains("the run on"),
        "{out}"
    );
    let o = c.run(&["--max-memory", "1K"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("above the limit of 1.0 kB (--max-memory)"),
        "{err}"
    );
    assert!(!c.out().exists());
    let o = c.run(&["--max-memory", "lots"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--max-memory"));
}

#[test]
fn too_many_threads_are_capped_with_a_note() {
    let c = Case::new(QUICK, &[]);
    let o = c.run(&["--threads", "100000"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("note: --threads: 100000 threads requested"),
        "{err}"
    );
    let m: serde_json::Value =
        serde_json::from_slice(&fs::read(c.out().join("manifest.json")).unwrap()).unwrap();
    let cpus = std::thread::available_parallelism().unwrap().get() as u64;
    assert_eq!(m["threads"].as_u64(), Some(cpus));
}

#[test]
fn bad_input_files_are_refused_with_file_line_and_reason() {
    let table = |body: &str| {
        let text = with("crossing", "table = \"t.csv\"");
        (text, body.as_bytes().to_vec())
    };
    let cases: [(&str, &[&str]); 5] = [
        (
            "x_m,wing_z_m\n0,0\n1,0\n",
            &["t.csv", "no column \"nose_z_m\""],
        ),
        (
            "x_m,wing_z_m,nose_z_m\n0,0,0\n0.5,NaN,0\n1,0,0\n",
            &["t.csv", "line 3", "not a finite number"],
        ),
        (
            "x_m,wing_z_m,nose_z_m\n0,0,0\n1,0,0\n0.5,0,0\n",
            &["t.csv", "line 4", "sorted"],
        ),
        (
            "x_m,wing_z_m,nose_z_m\n0,0,0\n",
            &["t.csv", "at least 2 rows"],
        ),
        ("\u{0}\u{1}\u{2}PK\u{3}\u{4}", &["t.csv"]),
    ];
    for (body, needles) in cases {
        let (text, bytes) = table(body);
        Case::new(&text, &[("t.csv", &bytes)]).refused(needles);
    }
    // Binary content that is not UTF-8 at all.
    let (text, _) = table("");
    Case::new(&text, &[("t.csv", &[0xff, 0xfe, 0x00, 0x9c])]).refused(&["t.csv"]);
    // A garbage measured crossing, wheel outline, wheel profile, section table, roughness.
    let measured = with("crossing", "kind = \"measured\"\nfile = \"x.slcs\"")
        .replace("kind = \"profile-1d\"\n", "");
    Case::new(&measured, &[("x.slcs", b"garbage\n1 2 3\n")]).refused(&["x.slcs"]);
    let flexible = with("vehicle", "wheel = \"flexible\"\nwheel_outline = \"o.csv\"");
    Case::new(&flexible, &[("o.csv", b"r_m,z_m\n0.1,abc\n")]).refused(&["o.csv", "line 2"]);
    let generic = QUICK.replace("kind = \"profile-1d\"", "kind = \"generic\"")
        + "\n[vehicle]\nwheel_profile = \"w.csv\"\n";
    Case::new(&generic, &[("w.csv", b"y_mm,z_mm\nfoo,bar\n")]).refused(&["w.csv"]);
    let section = QUICK.replace(
        "kind = \"lumped\"",
        "kind = \"fe\"\nsection_table = \"a.csv\"",
    );
    Case::new(&section, &[("a.csv", b"x_m,factor\n0,NaN\n")]).refused(&["a.csv"]);
    let rough = format!("{QUICK}\n[noise]\nroughness = \"r.csv\"\n");
    Case::new(&rough, &[("r.csv", b"wavelength_m\n0.1\n")]).refused(&["r.csv", "level_db"]);
}

#[test]
fn names_unsafe_in_file_names_are_refused() {
    for name in ["a\\nb", "tab\\there", "..", "a/b", "x:y"] {
        let text = QUICK.replace("name = \"v\"", &format!("name = \"{name}\""));
        Case::new(&text, &[]).refused(&["study.name"]);
    }
}

#[test]
fn fields_the_models_ignore_are_warned_about_and_denied_on_request() {
    let text = format!(
        "{}\n[vehicle]\nwheel_profile = \"garbage.prw\"\n",
        QUICK.replace(
            "kind = \"lumped\"",
            "kind = \"lumped\"\nelements_per_bay = 9223372036854775807"
        )
    );
    let c = Case::new(&text, &[("garbage.prw", b"\x00\x01garbage")]);
    let o = c.check(&[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("warning:")).collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(lines
        .iter()
        .any(|l| l.contains("vehicle.wheel_profile: ignored")));
    assert!(lines
        .iter()
        .any(|l| l.contains("track.elements_per_bay: ignored")));
    for o in [c.check(&["--deny-warnings"]), c.run(&["--deny-warnings"])] {
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("--deny-warnings"));
    }
    assert!(!c.out().exists());
    // A grid that makes one job flexible uses the flexible fields: no warning.
    let grid = format!(
        "{}\n[vehicle]\nwheel_modes_max_hz = 3000\n",
        QUICK.replace(
            "[track]",
            "[grid]\nwheel = [\"rigid\", \"flexible\"]\n\n[track]"
        )
    );
    let o = Case::new(&grid, &[]).check(&[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning:"), "{}", stderr(&o));
}

#[test]
fn options_name_themselves_in_their_errors() {
    let c = Case::new(QUICK, &[("f", b"a file")]);
    let file = c.dir.path().join("f").display().to_string();
    let study = c.study();
    let cache = c.cache();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["run", &study, "--out", &file], "--out: "),
        (vec!["run", &study, "--out", "/proc/x/y"], "--out: "),
        (
            vec!["run", &study, "--cache", &file, "--out", "/tmp/unused-v"],
            "--cache: ",
        ),
        (
            vec!["cache", "verify", "--cache", "/nonexistent/cache"],
            "--cache: ",
        ),
        (vec!["track", "receptance", &study, "--x", "NaN"], "--x: "),
    ];
    for (args, needle) in cases {
        let o = railimpact(&args, &cache);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        let first = err.find("(os error");
        assert!(
            first.is_none_or(|i| !err[i + 1..].contains("(os error")),
            "cause repeated: {err}"
        );
    }
    assert!(
        Path::new(&file).is_file(),
        "the file given as --out is untouched"
    );
}

#[test]
fn cache_commands_refuse_a_cache_that_is_a_file_or_missing() {
    let c = Case::new(QUICK, &[("f", b"a file")]);
    let file = c.dir.path().join("f");
    let missing = c.dir.path().join("none").join("cache");
    for what in ["stats", "verify", "clear"] {
        for (root, reason) in [
            (&file, "is a file, not a cache folder"),
            (&missing, "no cache at"),
        ] {
            let shown = root.display().to_string();
            let o = railimpact(&["cache", what, "--cache", &shown], &c.cache());
            let err = stderr(&o);
            assert_eq!(
                o.status.code(),
                Some(2),
                "cache {what} --cache {shown}: {err}"
            );
            assert!(
                err.contains("--cache: ") && err.contains(&shown) && err.contains(reason),
                "cache {what}: {err}"
            );
        }
        assert_eq!(fs::read(&file).unwrap(), b"a file", "cache {what}");
        assert!(!missing.parent().unwrap().exists(), "cache {what}");
    }
}

#[test]
fn cache_commands_on_a_default_cache_not_made_yet_say_so_and_succeed() {
    // A fresh machine: no --cache, the default folder ($RAILIMPACT_CACHE) absent.
    let c = Case::new(QUICK, &[]);
    let missing = c.dir.path().join("none").join("cache");
    for what in ["stats", "verify", "clear"] {
        let o = railimpact(&["cache", what], &missing);
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "cache {what}: {}", stderr(&o));
        assert!(out.contains("no cache yet at"), "cache {what}: {out}");
        assert!(!missing.parent().unwrap().exists(), "cache {what}");
    }
}

#[test]
fn implausible_results_are_kept_with_a_warning() {
    let text = format!("{QUICK}\n[vehicle]\nstatic_load_kn = 5\n").replace(
        "kind = \"profile-1d\"",
        "kind = \"profile-1d\"\ndip_angle_mrad = 60",
    );
    let c = Case::new(&text, &[]);
    let (study, out) = (c.study(), c.out().display().to_string());
    let o = railimpact(&["run", &study, "--out", &out, "--no-plots"], &c.cache());
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("warning: job"), "{err}");
    let rows = railimpact::store::parts::read_consolidated_runs(&c.out()).unwrap();
    assert_eq!(rows.len(), 1);
    let w = &rows[0].warnings;
    assert!(
        w.contains("dip angle 60 mrad") && w.contains("static load 5 kN"),
        "{w}"
    );
    // A plausible job has an empty warnings column.
    let c = Case::new(QUICK, &[]);
    assert_eq!(c.run(&[]).status.code(), Some(0));
    let rows = railimpact::store::parts::read_consolidated_runs(&c.out()).unwrap();
    assert_eq!(rows[0].warnings, "");
}
