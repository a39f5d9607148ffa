//! `railimpact listen`: the pass-by of a job of a finished FE run as a WAV file (the job run
//! again with the run's cache; the calibration printed), another train, and bad input
//! (unknown job, no results folder, an `--out` in a missing folder, a bad train file): exit 2
//! naming it, nothing written.

use std::fs;
mod common;
use common::railimpact;

const FE: &str = r#"[study]
name = "listen"

[track]
bays = 30
tcp_sleeper = 15
panel_first_sleeper = 8
panel_last_sleeper = 22

[simulation]
section_length_m = 1.0
lead_in_m = 0.3
green_duration_s = 0.1
green_energy_tolerance = 1e-3
"#;

fn job_id(out: &std::path::Path) -> String {
    let runs = fs::File::open(out.join("runs.parquet")).unwrap();
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(runs)
        .unwrap()
        .build()
        .unwrap();
    let b = reader.into_iter().next().unwrap().unwrap();
    use arrow_array::cast::AsArray;
    b.column_by_name("job_id")
        .unwrap()
        .as_string::<i32>()
        .value(0)
        .to_string()
}

#[test]
fn listen_writes_a_calibrated_wav_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let study = dir.path().join("s.toml");
    fs::write(&study, FE).unwrap();
    let out = dir.path().join("out");
    let (s, o) = (study.to_str().unwrap(), out.to_str().unwrap());
    let run = railimpact(&["run", s, "--out", o, "--quiet"], &cache);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let id = job_id(&out);
    let wav = dir.path().join("passby.wav");
    let w = wav.to_str().unwrap();
    let c = cache.to_str().unwrap();

    let ok = railimpact(
        &["listen", o, "--job", &id, "--out", w, "--cache", c],
        &cache,
    );
    let stdout = String::from_utf8_lossy(&ok.stdout);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(
        stdout.contains("full scale") && stdout.contains("Pa"),
        "{stdout}"
    );
    assert!(stdout.contains("10 axles"), "{stdout}");
    let r = hound::WavReader::open(&wav).unwrap();
    assert_eq!((r.spec().sample_rate, r.spec().channels), (44_100, 1));
    let default_len = r.len();
    assert!(default_len > 44_100 * 5, "{default_len}");
    // No temporary file is left beside it.
    let names: Vec<String> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with(".tmp")), "{names:?}");

    // Another train: one axle, a shorter file.
    let train = dir.path().join("train.toml");
    fs::write(&train, "[train]\naxle_positions_m = [2.0]\n").unwrap();
    let one = dir.path().join("one.wav");
    let args = [
        "listen",
        o,
        "--job",
        &id,
        "--train",
        train.to_str().unwrap(),
    ];
    let r = railimpact(
        &[&args[..], &["--out", one.to_str().unwrap(), "--cache", c]].concat(),
        &cache,
    );
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(String::from_utf8_lossy(&r.stdout).contains("1 axles"));
    assert!(hound::WavReader::open(&one).unwrap().len() < default_len);

    // Bad input: exit 2, the reason names the option or file, nothing written.
    let bad_train = dir.path().join("bad.toml");
    fs::write(&bad_train, "[train]\naxle_positions_m = [3.0, 1.0]\n").unwrap();
    let missing = dir.path().join("nowhere");
    let none = dir.path().join("none.wav");
    let n = none.to_str().unwrap();
    let in_missing = missing.join("x.wav");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["listen", o, "--job", "0000", "--out", n], "--job"),
        (
            vec![
                "listen",
                missing.to_str().unwrap(),
                "--job",
                &id,
                "--out",
                n,
            ],
            "nowhere",
        ),
        (
            vec![
                "listen",
                o,
                "--job",
                &id,
                "--out",
                in_missing.to_str().unwrap(),
            ],
            "--out",
        ),
        (
            vec![
                "listen",
                o,
                "--job",
                &id,
                "--train",
                bad_train.to_str().unwrap(),
                "--out",
                n,
            ],
            "train.axle_positions_m",
        ),
    ];
    for (args, named) in cases {
        let r = railimpact(&[&args[..], &["--cache", c]].concat(), &cache);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(named), "{args:?}: {named} not in {err}");
        assert!(!none.exists() && !in_missing.exists());
    }
}
