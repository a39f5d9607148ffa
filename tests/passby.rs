//! Impact noise as heard (src/noise/passby/): the pass-by against closed forms — the F time
//! weighting's toneburst responses (IEC 61672-1 Table 3), the SEL of a stationary burst of
//! known energy, N non-overlapping impacts = SEL₁ + 10 lg N, a one-axle train reproducing the
//! single-wheel impact level over 0.125 s, the moving line of axles reproducing the rolling
//! level, the prominence and impulsiveness of a lone impact — and the `[train]` table's
//! errors through the study parser.

use railimpact::noise::passby::weighting::{level_db, time_weighted, TAU_F_S};
use railimpact::noise::passby::*;
use railimpact::noise::*;
use railimpact::study::{parse_study_str, StudyFile, Train};
use railimpact::track::TrackModel;
use std::f64::consts::PI;
use std::path::Path;
use std::sync::OnceLock;

mod common;
use common::impact_record;

const ORIGIN: &str = "study.toml";

fn setup() -> NoiseSetup {
    NoiseSetup::default()
}

/// A source of unit impact energy (Pa² s) in the 1 kHz band only, all in one slot, and no
/// rolling noise.
fn impulse_source(s: &NoiseSetup, energy: f64) -> PassBySource {
    let nb = s.bands.len();
    let k = s
        .bands
        .iter()
        .position(|b| b.nominal_hz() == 1000.0)
        .unwrap();
    let mut e = vec![0.0; nb];
    e[k] = energy;
    PassBySource {
        impact_energy_pa2s: e,
        envelopes: vec![BandEnvelope::impulse(); nb],
        rolling_track_p2: vec![0.0; nb],
        rolling_wheel_p2: vec![0.0; nb],
    }
}

fn train(axles: &[f64]) -> Train {
    Train {
        axles_m: axles.to_vec(),
        length_m: axles.last().unwrap() + 1.0,
    }
}

#[test]
fn f_weighting_meets_the_toneburst_responses_of_iec_61672_1() {
    // A 4 kHz tone sampled at 192 kHz; bursts of 200, 2 and 0.25 ms (integer cycles): the
    // maximum of L_AF re the stationary level is 10 lg(1 − e^{−T/τ}), and Table 3 of
    // IEC 61672-1:2013 gives −1.0, −18.0, −27.0 dB.
    let fs: f64 = 192_000.0;
    let h = 1.0 / fs;
    for (burst_s, table_db) in [(0.2, -1.0), (0.002, -18.0), (0.00025, -27.0)] {
        let n_burst = (burst_s * fs).round() as usize;
        let p2: Vec<f64> = (0..n_burst + 48_000)
            .map(|i| {
                let p = if i < n_burst {
                    (2.0 * PI * 4000.0 * i as f64 * h).sin() * 2f64.sqrt()
                } else {
                    0.0
                };
                p * p
            })
            .collect();
        let y = time_weighted(&p2, h, TAU_F_S);
        let max = y.iter().copied().fold(0.0, f64::max);
        let response = 10.0 * max.log10(); // re the stationary mean square 1 Pa²
        let closed = 10.0 * (1.0 - (-burst_s / TAU_F_S).exp()).log10();
        assert!(
            (response - closed).abs() < 0.02,
            "{burst_s}: {response} vs {closed}"
        );
        assert!(
            (response - table_db).abs() < 0.1,
            "{burst_s}: {response} vs {table_db}"
        );
    }
}

#[test]
fn sel_of_a_stationary_burst_of_known_energy() {
    // A burst of 1 Pa² (A-weighted: the 1 kHz band, A = −0.0 dB at its exact centre... so
    // take the weight from the result) over 0.3 s: E = 0.3 Pa² s.
    let s = setup();
    let k = s
        .bands
        .iter()
        .position(|b| b.nominal_hz() == 1000.0)
        .unwrap();
    let mut src = impulse_source(&s, 0.3);
    src.envelopes[k] = BandEnvelope {
        first_slot: 0,
        fractions: vec![1.0 / 300.0; 300],
    };
    let p = pass_by(&src, &train(&[0.0]), 20.0, &s).unwrap();
    let a = p.a_weights_db[k];
    let expected = 10.0 * (0.3f64 / 4e-10).log10() + a;
    assert!(
        (p.sel_dba - expected).abs() < 1e-9,
        "{} vs {expected}",
        p.sel_dba
    );
    assert!((p.impacts[0].sel_dba - expected).abs() < 1e-9);
    // Its L_AF,max: the stationary 1 Pa² (94.0 dB + A) less 10 lg(1 − e^{−0.3/τ}).
    let lmax = level_db(1.0) + a + 10.0 * (1.0 - (-0.3 / TAU_F_S).exp()).log10();
    assert!(
        (p.laf_max_dba - lmax).abs() < 1e-6,
        "{} vs {lmax}",
        p.laf_max_dba
    );
}

#[test]
fn n_separate_impacts_add_ten_lg_n() {
    let s = setup();
    let src = impulse_source(&s, 1e-3);
    let one = pass_by(&src, &train(&[0.0]), 25.0, &s).unwrap();
    for n in [2usize, 5, 10] {
        // 50 m apart at 25 m/s: 2 s, 16 τ.
        let axles: Vec<f64> = (0..n).map(|i| 50.0 * i as f64).collect();
        let p = pass_by(&src, &train(&axles), 25.0, &s).unwrap();
        let want = one.sel_dba + 10.0 * (n as f64).log10();
        assert!(
            (p.sel_dba - want).abs() < 1e-9,
            "{n}: {} vs {want}",
            p.sel_dba
        );
        assert_eq!(p.impacts.len(), n);
        for e in &p.impacts {
            assert!((e.laf_max_dba - one.laf_max_dba).abs() < 1e-3, "{e:?}");
            assert!((e.sel_dba - one.sel_dba).abs() < 1e-12);
            assert!((e.time_s - e.impact_index as f64 * 2.0).abs() < 1e-12);
        }
    }
    // Close together they overlap: the maximum rises above a lone impact's.
    let p = pass_by(&src, &train(&[0.0, 1.0]), 25.0, &s).unwrap();
    assert!(p.laf_max_dba > one.laf_max_dba + 1.0);
}

#[test]
fn the_moving_line_of_axles_gives_the_rolling_level() {
    // A long uniform train of the noise model's density (2 axles per 20 m): while its middle
    // passes, L_AF of the rolling noise is the stationary line level (0.05 dB: ends 1 km away).
    let s = setup();
    let nb = s.bands.len();
    let src = PassBySource {
        impact_energy_pa2s: vec![0.0; nb],
        envelopes: vec![BandEnvelope::impulse(); nb],
        rolling_track_p2: vec![1e-2; nb],
        rolling_wheel_p2: vec![3e-3; nb],
    };
    let axles: Vec<f64> = (0..200).map(|i| 10.0 * i as f64).collect();
    let p = pass_by(&src, &train(&axles), 30.0, &s).unwrap();
    let line: f64 = p
        .a_weights_db
        .iter()
        .map(|a| 1.3e-2 * 10f64.powf(a / 10.0))
        .sum();
    let mid = p.grid.slot_of(1000.0 / 30.0) as usize;
    let got = p.laf_rolling_dba[mid];
    assert!(
        (got - level_db(line)).abs() < 0.05,
        "{got} vs {}",
        level_db(line)
    );
    assert!(p.impacts.iter().all(|e| e.prominence_db.abs() < 1e-9));
}

#[test]
fn a_lone_impact_over_rolling_noise_is_prominent_and_impulsive() {
    let s = setup();
    let mut src = impulse_source(&s, 1e-2);
    let nb = s.bands.len();
    src.rolling_track_p2 = vec![1e-5; nb];
    let p = pass_by(&src, &train(&[0.0]), 25.0, &s).unwrap();
    let e = p.impacts[0];
    // The impact's F maximum 1 ms after it, (1 − e^{−h/τ}) of its energy over h…
    assert!((e.max_time_s - 0.001).abs() < 1e-9, "{e:?}");
    let imp = level_db(1e-2 / 0.001 * (1.0 - (-0.001 / TAU_F_S).exp()))
        + p.a_weights_db[s
            .bands
            .iter()
            .position(|b| b.nominal_hz() == 1000.0)
            .unwrap()];
    let total = 10.0
        * (10f64.powf(imp / 10.0)
            + 10f64.powf(p.laf_rolling_dba[p.grid.slot_of(0.0) as usize] / 10.0))
        .log10();
    assert!(
        (e.laf_max_dba - total).abs() < 0.01,
        "{} vs {total}",
        e.laf_max_dba
    );
    assert!(e.prominence_db > 10.0, "{e:?}");
    // …reached in one slot: LD over 1 ms, a rate far above 10 dB/s, an adjustment K_I > 0.
    let i = e.impulsiveness;
    assert!(
        i.onset_rate_db_per_s > 1e3 && i.level_difference_db > 10.0,
        "{i:?}"
    );
    assert!((p.impulsiveness_db - i.adjustment_db).abs() < 1e-12 && i.adjustment_db > 0.0);
    // The pass-by L_Aeq over T_p = ℓ/V.
    assert!((p.laeq_dba - (p.sel_dba - 10.0 * (1.0f64 / 25.0).log10())).abs() < 1e-9);
}

// ---- a job's impact ---------------------------------------------------------------------

fn prep() -> &'static NoisePrep {
    static PREP: OnceLock<NoisePrep> = OnceLock::new();
    PREP.get_or_init(|| {
        let s = StudyFile::default();
        let wheel = job_wheel(&s, None, ORIGIN).unwrap();
        let track = TrackModel::from_config(&s.track, Path::new("."), ORIGIN).unwrap();
        NoisePrep::new(&s, &track, &wheel, Path::new("."), ORIGIN).unwrap()
    })
}

#[test]
fn a_one_axle_train_reproduces_the_single_wheel_impact_level() {
    let p = prep();
    let rec = impact_record();
    let k = StudyFile::default().contact.hertz_stiffness_kn_per_mm * 1e6;
    let impact = p.impact(&rec, k).unwrap();
    let rolling = p.rolling(100.0 / 3.6).unwrap();
    let source = job_source(p, &rec, &impact, &rolling).unwrap();
    let pb = pass_by(&source, &train(&[0.0]), 100.0 / 3.6, &p.setup).unwrap();
    // The impact's A-weighted exposure summed over the history's slots, over 0.125 s.
    let e: f64 = pb
        .bands
        .impact
        .iter()
        .zip(&pb.a_weights_db)
        .map(|(s, a)| s.iter().sum::<f64>() * pb.grid.step_s * 10f64.powf(a / 10.0))
        .sum();
    let over_window = 10.0 * (e / (0.125 * 4e-10)).log10();
    assert!(
        (over_window - impact.overall_dba).abs() < 0.01,
        "{over_window} vs {}",
        impact.overall_dba
    );
    assert!((pb.impact_sel_dba - 10.0 * 0.125f64.log10() - impact.overall_dba).abs() < 0.01);
    // The impact's energy lies near its moment: 90 % within ±0.1 s in every band above 100 Hz.
    let at = pb.grid.slot_of(0.0);
    for (b, series) in p.setup.bands.iter().zip(&pb.bands.impact) {
        if b.nominal_hz() < 100.0 {
            continue;
        }
        let all: f64 = series.iter().sum();
        let near: f64 = series[(at - 100) as usize..(at + 100) as usize]
            .iter()
            .sum();
        assert!(near > 0.9 * all, "{} Hz: {near} of {all}", b.nominal_hz());
    }
    // The rolling noise is there too, below the impact's maximum.
    assert!(pb.rolling_laf_max_dba.is_finite() && pb.rolling_laf_max_dba < pb.laf_max_dba);
}

// ---- [train] --------------------------------------------------------------------------------

#[test]
fn train_table_errors_name_the_field() {
    let bad = |text: &str, field: &str| {
        let err = parse_study_str(text, "s.toml", Path::new("."))
            .and_then(|l| railimpact::study::validate(&l.file, "s.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{field} missing from: {err}");
    };
    bad(
        "[train]\naxle_positions_m = [3.0, 1.0]\n",
        "train.axle_positions_m",
    );
    bad(
        "[train]\naxle_positions_m = [1.0]\ncars = [{ length_m = 20.0, bogie_centres_m = [3.0], bogie_wheelbase_m = 2.5 }]\n",
        "train.cars",
    );
    bad(
        "[train]\ncars = [{ length_m = 20.0, bogie_centres_m = [21.0], bogie_wheelbase_m = 2.5 }]\n",
        "train.cars[0].bogie_centres_m",
    );
    bad("[train]\naxle_pos_m = [1.0]\n", "axle_positions_m");
    let ok = parse_study_str(
        "[train]\ncars = [{ length_m = 20.0, bogie_centres_m = [3.0, 17.0], bogie_wheelbase_m = 2.5 }]\n",
        "s.toml",
        Path::new("."),
    )
    .unwrap();
    let t = ok.file.train.resolve("s.toml").unwrap();
    assert_eq!(t.axles_m, vec![1.75, 4.25, 15.75, 18.25]);
    assert_eq!(t.length_m, 20.0);
    // The default train keeps the default job id (the table is not serialised when default).
    assert!(!serde_json::to_string(&StudyFile::default())
        .unwrap()
        .contains("\"train\""));
    assert!(serde_json::to_string(&ok.file)
        .unwrap()
        .contains("\"train\""));
}

// ---- the WAV ----------------------------------------------------------------------------

#[test]
fn the_wav_file_has_the_model_s_l_af_within_1_db_per_100_ms_slot() {
    use railimpact::noise::passby::sound::{laf_of_samples, synthesize, SAMPLE_RATE_HZ};
    let p = prep();
    let rec = impact_record();
    let k = StudyFile::default().contact.hertz_stiffness_kn_per_mm * 1e6;
    let speed = 100.0 / 3.6;
    let impact = p.impact(&rec, k).unwrap();
    let rolling = p.rolling(speed).unwrap();
    let source = job_source(p, &rec, &impact, &rolling).unwrap();
    let train = StudyFile::default().train.resolve(ORIGIN).unwrap();
    let pb = pass_by(&source, &train, speed, &p.setup).unwrap();
    let force = p.force_spectrum(&rec).unwrap();
    let peak = peak_index(&rec.force_n, rec.static_load_n);
    let sound = synthesize(&source, &pb, &force, peak, &p.setup).unwrap();

    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("passby.wav");
    let full = sound.write_wav(&path).unwrap();
    // Read the file itself back: 16-bit mono at 44.1 kHz, samples × full scale / 32767 Pa.
    let mut reader = hound::WavReader::open(&path).unwrap();
    let spec = reader.spec();
    assert_eq!(
        (spec.channels, spec.sample_rate, spec.bits_per_sample),
        (1, 44_100, 16)
    );
    let samples: Vec<f64> = reader
        .samples::<i16>()
        .map(|s| s.unwrap() as f64 / 32767.0 * full)
        .collect();
    assert_eq!(samples.len(), sound.pressure_pa.len());
    assert!(
        samples.iter().any(|s| s.abs() > 0.5 * full),
        "full scale {full} Pa too high"
    );
    let fs = SAMPLE_RATE_HZ as f64;
    let laf = laf_of_samples(&samples, fs, &p.setup.bands).unwrap();
    // Per 100 ms slot, the maxima of L_AF of the file and of the model (after the first
    // second, the F weighting's start-up from silence).
    let slot = 0.1;
    let dur = pb.grid.len as f64 * pb.grid.step_s;
    let mut worst: f64 = 0.0;
    let mut slots = 0;
    for s in 10..(dur / slot) as usize {
        let (a, b) = (s as f64 * slot, (s + 1) as f64 * slot);
        let model = (0..pb.grid.len)
            .filter(|j| {
                let t = (*j + 1) as f64 * pb.grid.step_s;
                t > a && t <= b
            })
            .map(|j| pb.laf_dba[j])
            .fold(f64::NEG_INFINITY, f64::max);
        let wav = ((a * fs) as usize..((b * fs) as usize).min(laf.len()))
            .map(|i| laf[i])
            .fold(f64::NEG_INFINITY, f64::max);
        worst = worst.max((model - wav).abs());
        slots += 1;
    }
    assert!(slots > 100, "{slots}");
    assert!(worst < 1.0, "largest difference {worst} dB");
    // The impacts are heard: the file's maximum is the model's pass-by maximum.
    let max = laf.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (max - pb.laf_max_dba).abs() < 1.0,
        "{max} vs {}",
        pb.laf_max_dba
    );
    eprintln!("largest difference per 100 ms slot: {worst:.2} dB over {slots} slots; full scale {full} Pa");
}
