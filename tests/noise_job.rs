//! The noise stage per job (src/noise/job.rs, its rows src/noise/rows.rs): the prep of the
//! default study, a sinusoidal force record's energy in its band, the tabulated impact
//! chain against the library's `impact_noise`, rigid vs flexible equivalent roughness, the
//! spectra rows, rolling noise against speed (≈ 30 lg V), and the input errors of
//! `noise.roughness` and the lumped track.

use num_complex::Complex64 as C64;
use railimpact::interaction::SimulationResult;
use railimpact::noise::*;
use railimpact::spectral::{band_energies, ThirdOctave};
use railimpact::study::{StudyFile, TrackKind, WheelModel};
use railimpact::track::{LumpedTrack, TrackModel};
use railimpact::wheel::{self, FlexibleWheel, ModalSettings, WheelModes, WheelSection, STEEL};
use std::f64::consts::PI;
use std::path::Path;
use std::sync::OnceLock;
mod common;
use common::{dip, impact_record};

const ORIGIN: &str = "study.toml";
const F0: f64 = 1e5;
const DT: f64 = 20e-6;

fn study() -> StudyFile {
    StudyFile::default()
}

fn track(study: &StudyFile) -> TrackModel {
    TrackModel::from_config(&study.track, Path::new("."), ORIGIN).unwrap()
}

/// The default study's prep with the rigid wheel (built once for the whole file).
fn prep() -> &'static NoisePrep {
    static PREP: OnceLock<NoisePrep> = OnceLock::new();
    PREP.get_or_init(|| {
        let s = study();
        let wheel = job_wheel(&s, None, ORIGIN).unwrap();
        let started = std::time::Instant::now();
        let p = NoisePrep::new(&s, &track(&s), &wheel, Path::new("."), ORIGIN).unwrap();
        eprintln!(
            "prep (rigid wheel): {:.2} s",
            started.elapsed().as_secs_f64()
        );
        p
    })
}

/// The generic wheel's modes on a coarse mesh (seconds).
fn coarse_modes() -> &'static WheelModes {
    static MODES: OnceLock<WheelModes> = OnceLock::new();
    MODES.get_or_init(|| {
        let settings = ModalSettings {
            mesh_size_m: 0.03,
            ..Default::default()
        };
        wheel::modal_analysis(&WheelSection::default(), &settings, &STEEL, "t").unwrap()
    })
}

/// A record of `duration` s at 20 µs: F0 plus `dynamic(t)`.
fn record(duration: f64, dynamic: impl Fn(f64) -> f64) -> SimulationResult {
    let n = (duration / DT).round() as usize;
    SimulationResult {
        force_n: (0..n).map(|i| F0 + dynamic(i as f64 * DT)).collect(),
        dt_s: DT,
        static_load_n: F0,
        ..Default::default()
    }
}

fn k_hertz() -> f64 {
    study().contact.hertz_stiffness_kn_per_mm * 1e6
}

#[test]
fn default_study_gives_finite_levels_and_the_tabulated_chain_is_impact_noise() {
    let p = prep();
    assert!(p.radiates());
    assert_eq!(p.setup.bands.len(), 24);
    let rec = impact_record();
    let noise = p.impact(&rec, k_hertz()).unwrap();
    for v in [
        &noise.force_db,
        &noise.roughness_db,
        &noise.rail_db,
        &noise.sleeper_db,
        &noise.wheel_db,
        &noise.pressure_db,
        &noise.pressure_a_db,
    ] {
        assert_eq!(v.len(), 24);
        assert!(v.iter().all(|l| l.is_finite()), "{v:?}");
    }
    eprintln!("impact: {:.1} dB(A)", noise.overall_dba);
    // An 80 kN impact at 7.5 m: of the order of a loud pass-by.
    assert!((70.0..120.0).contains(&noise.overall_dba));
    let rolling = p.rolling(100.0 / 3.6).unwrap();
    eprintln!("rolling at 100 km/h: {:.1} dB(A)", rolling.overall_dba);
    assert!(rolling.pressure_a_db.iter().all(|l| l.is_finite()));
    assert!((65.0..95.0).contains(&rolling.overall_dba));

    // The tabulated per-bin factors give exactly the library's impact_noise.
    let force = p.force_spectrum(&rec).unwrap();
    let source = p.track_source().unwrap();
    let reference = impact_noise(&ImpactInputs {
        force: &force,
        alpha_rail: &|w| source.receptance(w),
        track: source,
        wheel: &p.wheel,
        hertz_stiffness: k_hertz(),
        setup: &p.setup,
    })
    .unwrap();
    let pairs = [
        (&noise.force_db, &reference.force_db),
        (&noise.roughness_db, &reference.roughness_db),
        (&noise.rail_db, &reference.rail_db),
        (&noise.sleeper_db, &reference.sleeper_db),
        (&noise.wheel_db, &reference.wheel_db),
        (&noise.pressure_db, &reference.pressure_db),
        (&noise.pressure_a_db, &reference.pressure_a_db),
    ];
    for (a, b) in pairs {
        for (x, y) in a.iter().zip(b.iter()) {
            assert!((x - y).abs() < 1e-9, "{x} vs {y}");
        }
    }
    assert!((noise.overall_dba - reference.overall_dba).abs() < 1e-9);
    assert_eq!(noise.band_hz, reference.band_hz);
    // The excitation alone is the same force and roughness.
    let ex = p.excitation(&rec, k_hertz()).unwrap();
    assert_eq!(ex.force_db, noise.force_db);
    assert_eq!(ex.roughness_db, noise.roughness_db);
    // A record longer than 2 s leaves the tabulated grid: the library path, same physics
    // (band energies of a transient do not depend on the padded length).
    let mut long = rec.clone();
    long.force_n.resize((2.2 / DT) as usize, F0);
    let slow = p.impact(&long, k_hertz()).unwrap();
    for (x, y) in slow.pressure_db.iter().zip(&noise.pressure_db) {
        assert!((x - y).abs() < 0.05, "{x} vs {y}");
    }
}

/// F = F0 + A sin(2π f t) over 0.36 s: the force band level is the closed form
/// 10 lg(A²/2 · T(1 − 5α/8)/T_w) (Tukey α = 0.1 keeps ∫w² = T(1 − 5α/8); window T_w =
/// 0.125 s), more than 99.9 % of the force and 99 % of the impact-pressure energy fall in
/// the band holding f, and that band's pressure is the force times the track's and wheel's
/// power per force at f.
#[test]
fn a_sinusoidal_force_puts_the_impact_pressure_into_its_band() {
    let p = prep();
    let amp = 1e4;
    let duration = 0.36;
    for f in [250.0, 1000.0, 4000.0] {
        let rec = record(duration, |t| amp * (2.0 * PI * f * t).sin());
        let noise = p.impact(&rec, k_hertz()).unwrap();
        let i = p
            .setup
            .bands
            .iter()
            .position(|b| b.lower_hz() < f && b.upper_hz() > f)
            .unwrap();
        let t = rec.force_n.len() as f64 * DT;
        let energy = amp * amp / 2.0 * t * (1.0 - 5.0 * 0.1 / 8.0);
        let expected = 10.0 * (energy / p.setup.window).log10();
        assert!(
            (noise.force_db[i] - expected).abs() < 0.02,
            "{f} Hz: {} vs {expected}",
            noise.force_db[i]
        );
        let share = |levels: &[f64]| {
            let e: Vec<f64> = levels.iter().map(|l| 10f64.powf(l / 10.0)).collect();
            e[i] / e.iter().sum::<f64>()
        };
        assert!(share(&noise.force_db) > 0.995, "{f} Hz force");
        assert!(share(&noise.pressure_db) > 0.99, "{f} Hz pressure");
        let top = (0..24)
            .max_by(|&a, &b| noise.pressure_db[a].total_cmp(&noise.pressure_db[b]))
            .unwrap();
        assert_eq!(top, i, "{f} Hz");
        // |p|² = ρcQ/(4π) [(W_R + W_S)/F² · g(d, Δ) + W_W/F² / d_W²] |F|².
        let s = &p.setup;
        let at = p.track_source().unwrap().at(f);
        let d_w = s.distance_from(s.half_gauge, s.wheel.radius);
        let k = s.rho_c() * s.ground_factor / (4.0 * PI)
            * ((at.rail + at.sleeper) * at.line_factor
                + p.wheel.power_per_force2(2.0 * PI * f, s.rho, s.c) / (d_w * d_w));
        let p2 = 10.0 * (k * energy / s.window / 4e-10).log10();
        assert!(
            (noise.pressure_db[i] - p2).abs() < 0.1,
            "{f} Hz: {} vs {p2}",
            noise.pressure_db[i]
        );
    }
}

/// The flexible wheel of the noise stage is the time loop's: α_W of
/// `WheelDynamics::from_modes` equals `FlexibleWheel::receptance`.
#[test]
fn from_modes_is_the_flexible_wheel_of_the_time_loop() {
    let modes = coarse_modes();
    let s = study();
    let rigid = railimpact::wheel::RigidWheel::from_config(&s.vehicle);
    let zeta = s.vehicle.wheel_damping_ratio;
    let noise = WheelDynamics::from_modes(rigid, modes, zeta, RadiatingWheel::default()).unwrap();
    let fe = FlexibleWheel::new(rigid, modes, zeta).unwrap();
    assert_eq!(noise.modes.len(), fe.modes.len());
    assert!(!noise.modes.is_empty());
    for f in [10.0, 100.0, 333.0, 1000.0, 2500.0, 3999.0, 8000.0] {
        let w = 2.0 * PI * f;
        let (a, b) = (noise.receptance(w), fe.receptance(w));
        assert!((a - b).norm() <= 1e-12 * b.norm(), "{f} Hz: {a} vs {b}");
    }
    for (m, t) in noise.modes.iter().zip(&fe.modes) {
        assert!((m.modal_mass_kg * t.gain - 1.0).abs() < 1e-12);
        assert!((2.0 * PI * m.frequency_hz / t.omega - 1.0).abs() < 1e-12);
        assert_eq!(m.damping_ratio, zeta);
    }
    assert!(WheelDynamics::from_modes(rigid, modes, 1.0, RadiatingWheel::default()).is_err());
    // job_wheel: rigid needs no modes, flexible does.
    let mut flex = s.clone();
    flex.vehicle.wheel = WheelModel::Flexible;
    assert!(job_wheel(&s, None, ORIGIN).unwrap().modes.is_empty());
    let e = job_wheel(&flex, None, ORIGIN).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("vehicle.wheel"),
        "{e}"
    );
    assert_eq!(job_wheel(&flex, Some(modes), ORIGIN).unwrap(), noise);
}

fn flexible_study() -> StudyFile {
    let mut s = study();
    s.vehicle.wheel = WheelModel::Flexible;
    s
}

/// The wheel, a contact spring (linear k_H, or Hertz through F0) and the lumped track,
/// driven by a roughness r(t); displacements along the force on each body, from static
/// equilibrium: F = F0 + f(r − z_w − Σq − u_R), m_w z̈ + c ż + k z = f,
/// q̈_k + 2ζω_k q̇_k + ω_k² q_k = f/M_k, m_R ü + c_R u̇ + k_R u = f. Its receptances are exactly
/// the noise stage's α_W and the lumped α_R. Classical RK4.
struct Lumped<'a> {
    wheel: &'a WheelDynamics,
    rail: LumpedTrack,
    k_hertz: f64,
    linear: bool,
}

impl Lumped<'_> {
    fn dynamic_force(&self, approach: f64) -> f64 {
        if self.linear {
            self.k_hertz * approach
        } else {
            let d0 = 1.5 * F0 / self.k_hertz;
            F0 * ((d0 + approach).max(0.0) / d0).powf(1.5) - F0
        }
    }

    fn approach(&self, s: &[f64], r: f64) -> f64 {
        let modal: f64 = (0..self.wheel.modes.len()).map(|i| s[4 + 2 * i]).sum();
        r - s[0] - modal - s[2]
    }

    fn rates(&self, s: &[f64], r: f64, out: &mut [f64]) {
        let f = self.dynamic_force(self.approach(s, r));
        let w = &self.wheel.rigid;
        let t = &self.rail;
        out[0] = s[1];
        out[1] = (f - w.stiffness * s[0] - w.damping * s[1]) / w.mass;
        out[2] = s[3];
        out[3] = (f - t.stiffness * s[2] - t.damping * s[3]) / t.mass;
        for (i, m) in self.wheel.modes.iter().enumerate() {
            let wn = 2.0 * PI * m.frequency_hz;
            let (q, v) = (s[4 + 2 * i], s[5 + 2 * i]);
            out[4 + 2 * i] = v;
            out[5 + 2 * i] = f / m.modal_mass_kg - 2.0 * m.damping_ratio * wn * v - wn * wn * q;
        }
    }

    fn record(&self, rough: &dyn Fn(f64) -> f64, dt: f64, duration: f64) -> SimulationResult {
        let n = (duration / dt).round() as usize;
        let dim = 4 + 2 * self.wheel.modes.len();
        let mut s = vec![0.0; dim];
        let mut k = vec![vec![0.0; dim]; 4];
        let mut tmp = vec![0.0; dim];
        let mut force = Vec::with_capacity(n);
        for i in 0..n {
            let t = i as f64 * dt;
            force.push(F0 + self.dynamic_force(self.approach(&s, rough(t))));
            for (j, c) in [0.0, 0.5, 0.5, 1.0].into_iter().enumerate() {
                for d in 0..dim {
                    tmp[d] = s[d] + if j == 0 { 0.0 } else { c * dt * k[j - 1][d] };
                }
                self.rates(&tmp, rough(t + c * dt), &mut k[j]);
            }
            for d in 0..dim {
                s[d] += dt / 6.0 * (k[0][d] + 2.0 * k[1][d] + 2.0 * k[2][d] + k[3][d]);
            }
        }
        SimulationResult {
            force_n: force,
            dt_s: dt,
            static_load_n: F0,
            ..Default::default()
        }
    }
}

/// The consistent pipeline: each wheel's own force record (the time domain run with that
/// wheel) through the noise stage with that wheel. A linear system returns its input
/// roughness whatever the wheel, so the rigid and the flexible wheel (the generic wheel's
/// 26 modes to 4 kHz, coarse mesh) give the same band levels, within 0.05 dB over a 1.9 s
/// record (both equal to the dip's own spectrum within 0.3 dB). Over the pipeline's record
/// (10 m at 100 km/h, 0.36 s) the flexible wheel's lightly damped coupled modes (ζ = 0.001:
/// decay time 1/(ζω) ≈ 0.5 s at 300 Hz) are still ringing when the record ends; the window
/// cuts them and their band differs (measured 0.6 dB at 315 Hz; tolerance 1 dB). With the
/// Hertz contact the force is not small against F0 and the linearisation k_H = 1.5 F0/δ0 of
/// H_rF is exact only for small changes; the wheels then differ where their forces differ
/// most (measured 1.3 dB at 1 kHz, 1 mrad dip, no loss of contact; tolerance 2 dB).
/// docs/noise.md lists the bands.
#[test]
fn rigid_and_flexible_wheels_give_nearly_the_same_equivalent_roughness() {
    let mut s = study();
    s.track.kind = TrackKind::Lumped;
    s.simulation.time_step_us = 5.0;
    let t = track(&s);
    let TrackModel::Lumped(rail) = t else {
        unreachable!()
    };
    let rigid = job_wheel(&s, None, ORIGIN).unwrap();
    let flex_study = StudyFile {
        track: s.track.clone(),
        simulation: s.simulation.clone(),
        ..flexible_study()
    };
    let flexible = job_wheel(&flex_study, Some(coarse_modes()), ORIGIN).unwrap();
    let kh = k_hertz();
    let dt = 5e-6;
    let prep_of = |w: &WheelDynamics| NoisePrep::new(&s, &t, w, Path::new("."), ORIGIN).unwrap();
    let (pr, pf) = (prep_of(&rigid), prep_of(&flexible));
    let bands = pr.setup.bands.clone();
    for (linear, angle, duration, tol) in [
        (true, 5e-3, 1.9, 0.05),
        (true, 5e-3, 0.36, 1.0),
        (false, 1e-3, 1.9, 2.0),
    ] {
        let sim = |w| Lumped {
            wheel: w,
            rail,
            k_hertz: kh,
            linear,
        };
        let (ra, rb) = (
            sim(&rigid).record(&dip(angle), dt, duration),
            sim(&flexible).record(&dip(angle), dt, duration),
        );
        if !linear {
            let min =
                |r: &SimulationResult| r.force_n.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(min(&ra) > 0.0 && min(&rb) > 0.0, "no loss of contact");
        }
        let (a, b) = (
            pr.excitation(&ra, kh).unwrap().roughness_db,
            pf.excitation(&rb, kh).unwrap().roughness_db,
        );
        // The dip itself as a record (the same preparation; re 1 µm over the window).
        let input = {
            let r = record(0.0, |_| 0.0);
            let n = (duration / dt).round() as usize;
            let dip = dip(angle);
            let fake = SimulationResult {
                force_n: (0..n).map(|i| F0 + dip(i as f64 * dt)).collect(),
                dt_s: dt,
                ..r
            };
            pr.excitation(&fake, kh).unwrap().force_db
        };
        let top = a.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mut worst: f64 = 0.0;
        for (i, band) in bands.iter().enumerate() {
            // The dip's level in dB re 1 m, +120 dB re 1 µm.
            let dip_db = input[i] + 120.0;
            eprintln!(
                "linear={linear} {duration} s {:6} Hz  input {:7.2}  rigid {:7.2}  flexible {:7.2}  Δ {:+5.2}",
                band.nominal_hz(),
                dip_db,
                a[i],
                b[i],
                b[i] - a[i]
            );
            if a[i] > top - 50.0 {
                worst = worst.max((a[i] - b[i]).abs());
                if linear {
                    assert!((a[i] - dip_db).abs() < 0.3, "{} Hz", band.nominal_hz());
                }
            }
        }
        eprintln!("linear={linear} {duration} s: largest rigid–flexible difference {worst:.2} dB");
        assert!(
            worst < tol,
            "linear = {linear}, {duration} s: {worst:.2} dB"
        );
    }
}

/// What the consistency buys: ONE record through the noise stage with the rigid and with
/// the flexible wheel. Per bin $r_{flex}/r_{rigid} = 1 + \alpha_{modes}/(\alpha_R +
/// \alpha_{W,rigid} + 1/k_H)$, so each band differs by an energy mean of that ratio (checked
/// against its bin-wise extremes). Below the first wheel mode moving the contact the modes
/// add only their static compliance Σ g/ω_k² (≈ 5·10⁻¹⁰ m/N, coarse mesh) to a total that
/// dips to ≈ 1.6·10⁻⁸ m/N at the wheel-on-track resonance: ≤ 0.6 dB. Above the highest
/// mode (3.7 kHz) the modes are mass-like and small: ≤ 1.5 dB. In between the modal
/// receptance near each lightly damped (ζ = 0.001) mode exceeds the rail's by orders of
/// magnitude and the bands differ by up to ≈ 13 dB: the noise stage must use the time
/// loop's wheel, which the consistent pipeline above does.
#[test]
fn one_record_through_both_wheels_differs_by_the_modal_receptance() {
    let s = study();
    let p = prep();
    let flex_wheel = job_wheel(&flexible_study(), Some(coarse_modes()), ORIGIN).unwrap();
    let flex = NoisePrep::new(&s, &track(&s), &flex_wheel, Path::new("."), ORIGIN).unwrap();
    let rec = impact_record();
    let (a, b) = (
        p.excitation(&rec, k_hertz()).unwrap(),
        flex.excitation(&rec, k_hertz()).unwrap(),
    );
    assert_eq!(a.force_db, b.force_db);
    let freqs = flex_wheel.modes.iter().map(|m| m.frequency_hz);
    let first = freqs.clone().fold(f64::INFINITY, f64::min);
    let last = freqs.fold(0.0, f64::max);
    eprintln!("wheel modes moving the contact: {first:.0} – {last:.0} Hz");
    let kh = k_hertz();
    let mut worst_between: f64 = 0.0;
    for (i, band) in p.setup.bands.iter().enumerate() {
        let d = b.roughness_db[i] - a.roughness_db[i];
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let n = 400;
        for j in 0..=n {
            let f = band.lower_hz() * (band.upper_hz() / band.lower_hz()).powf(j as f64 / n as f64);
            let w = 2.0 * PI * f;
            let ar = p.rail_receptance(w);
            let inv = C64::new(1.0 / kh, 0.0);
            let ratio = (ar + flex_wheel.receptance(w) + inv) / (ar + p.wheel.receptance(w) + inv);
            let db = 20.0 * ratio.norm().log10();
            lo = lo.min(db);
            hi = hi.max(db);
        }
        eprintln!(
            "{:6} Hz  rigid {:7.2}  flexible {:7.2}  Δ {:+6.2} dB  (bin-wise {:+6.2} … {:+6.2})",
            band.nominal_hz(),
            a.roughness_db[i],
            b.roughness_db[i],
            d,
            lo,
            hi
        );
        // The 400-point scan finds the 0.5 Hz bins' extremes only approximately at a mode's
        // peak: 0.05 dB of slack.
        assert!(d >= lo - 0.05 && d <= hi + 0.05, "{} Hz", band.nominal_hz());
        if band.upper_hz() < first {
            assert!(
                d.abs() < 0.6,
                "{} Hz: {d} dB below the first mode",
                band.nominal_hz()
            );
        } else if band.lower_hz() > last {
            assert!(
                d.abs() < 1.5,
                "{} Hz: {d} dB above the last mode",
                band.nominal_hz()
            );
        } else {
            worst_between = worst_between.max(d.abs());
        }
    }
    eprintln!("largest difference among the modes: {worst_between:.2} dB");
    assert!(
        worst_between > 3.0,
        "the modes should matter: {worst_between:.2} dB"
    );
}

#[test]
fn spectra_rows_have_every_quantity_on_the_same_bands() {
    let p = prep();
    let impact = p.impact(&impact_record(), k_hertz()).unwrap();
    let rolling = p.rolling(120.0 / 3.6).unwrap();
    let rows = spectra_rows(&impact, Some(&rolling));
    let expected = [
        ("contact_force", "1 N", &impact.force_db),
        ("equivalent_roughness", "1 um", &impact.roughness_db),
        ("impact_pressure", "20 uPa", &impact.pressure_db),
        ("impact_pressure_a", "20 uPa", &impact.pressure_a_db),
        ("rolling_pressure", "20 uPa", &rolling.pressure_db),
        ("rolling_pressure_a", "20 uPa", &rolling.pressure_a_db),
    ];
    assert_eq!(rows.len(), 6 * 24);
    let bands: Vec<f64> = ThirdOctave::range(50.0, 10_000.0)
        .iter()
        .map(|b| b.nominal_hz())
        .collect();
    for (q, reference, levels) in expected {
        let of: Vec<_> = rows.iter().filter(|r| r.quantity == q).collect();
        assert_eq!(of.len(), 24, "{q}");
        assert!(of.iter().all(|r| r.reference == reference), "{q}");
        let got: Vec<f64> = of.iter().map(|r| r.band_hz).collect();
        assert_eq!(got, bands, "{q}");
        let l: Vec<f64> = of.iter().map(|r| r.level_db).collect();
        assert_eq!(&l, levels, "{q}");
    }
    // A-weighted = unweighted + A(f) per band.
    let a = |q: &str| -> Vec<f64> {
        rows.iter()
            .filter(|r| r.quantity == q)
            .map(|r| r.level_db)
            .collect()
    };
    for (q, qa) in [
        ("impact_pressure", "impact_pressure_a"),
        ("rolling_pressure", "rolling_pressure_a"),
    ] {
        for ((l, la), b) in a(q)
            .iter()
            .zip(a(qa))
            .zip(ThirdOctave::range(50.0, 10_000.0))
        {
            assert!((la - l - railimpact::spectral::a_weighting_db(b.centre_hz())).abs() < 1e-12);
        }
    }
    // Without rolling noise: the four impact quantities; the excitation rows are the first two.
    let impact_only = spectra_rows(&impact, None);
    assert_eq!(impact_only.len(), 4 * 24);
    assert_eq!(impact_only[..], rows[..4 * 24]);
    let ex = p.excitation(&impact_record(), k_hertz()).unwrap();
    assert_eq!(excitation_rows(&ex)[..], rows[..2 * 24]);
}

/// Rolling noise over the reference study's speeds, 80–240 km/h: rising at every step and
/// close to 30 lg V. The exponent is the least-squares slope of L_pA against lg V; it is
/// set by the roughness spectrum (ISO 3095: about 20 dB per decade of wavelength above 10
/// cm, 6 dB below) and the contact filter (−30 dB per decade of wavenumber at short
/// wavelengths), which a doubling of speed shifts by three one-third octaves; empirical
/// rolling noise is 30 lg V ± 5 (Thompson 2009, §2.4; CNOSSOS-EU) and this is the tolerance.
#[test]
fn rolling_noise_rises_about_30_lg_v_and_the_table_sums_up() {
    let p = prep();
    let speeds: Vec<f64> = (0..9).map(|i| 80.0 + 20.0 * i as f64).collect();
    let rows = rolling_table(p, &speeds).unwrap();
    assert_eq!(rows.len(), speeds.len() * 24);
    let summary = rolling_summary(&rows);
    assert_eq!(summary.len(), speeds.len());
    for (s, v) in summary.iter().zip(&speeds) {
        assert_eq!(s.speed_kmh, *v);
        let direct = p.rolling(v / 3.6).unwrap().overall_dba;
        assert!((s.overall_dba - direct).abs() < 1e-9);
        eprintln!("{v:5} km/h: {:.2} dB(A)", s.overall_dba);
    }
    assert!(summary
        .windows(2)
        .all(|w| w[1].overall_dba > w[0].overall_dba));
    let x: Vec<f64> = speeds.iter().map(|v| v.log10()).collect();
    let y: Vec<f64> = summary.iter().map(|s| s.overall_dba).collect();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let slope = sxy / sxx;
    eprintln!("rolling noise ∝ {slope:.1} lg V");
    assert!((25.0..35.0).contains(&slope), "{slope} lg V");
    let cols = rolling_columns(&rows);
    assert_eq!(
        cols.iter().map(|c| c.0).collect::<Vec<_>>(),
        ["speed_kmh", "band_hz", "level_db", "level_a_db"]
    );
    assert!(cols.iter().all(|c| c.1.len() == rows.len()));
    // Speeds must be positive: an input error.
    assert!(rolling_table(p, &[0.0]).unwrap_err().is_input());
}

#[test]
fn a_bad_roughness_file_is_an_input_error_naming_noise_roughness() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.csv"),
        "wavelength_m,level\n0.1,3\n0.05,2\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("short.csv"),
        "wavelength_m,level_db\n0.1,3\n",
    )
    .unwrap();
    let s = study();
    let wheel = job_wheel(&s, None, ORIGIN).unwrap();
    let lumped = TrackModel::from_config(
        &railimpact::study::TrackConfig {
            kind: TrackKind::Lumped,
            ..Default::default()
        },
        dir.path(),
        ORIGIN,
    )
    .unwrap();
    for name in ["missing.csv", "bad.csv", "short.csv"] {
        let mut bad = s.clone();
        bad.noise.roughness = name.into();
        let e = NoisePrep::new(&bad, &lumped, &wheel, dir.path(), ORIGIN).unwrap_err();
        match &e {
            railimpact::Error::Input { file, field, .. } => {
                assert_eq!(
                    (file.as_str(), field.as_str()),
                    (ORIGIN, "noise.roughness"),
                    "{e}"
                )
            }
            other => panic!("{name}: {other}"),
        }
        assert!(e.to_string().contains(name), "{e}");
    }
}

/// A lumped track has a receptance but nothing that radiates: force and roughness are
/// computed, impact and rolling noise are input errors naming `track.kind`.
#[test]
fn the_lumped_track_gives_the_excitation_only() {
    let s = StudyFile {
        track: railimpact::study::TrackConfig {
            kind: TrackKind::Lumped,
            ..Default::default()
        },
        ..study()
    };
    let wheel = job_wheel(&s, None, ORIGIN).unwrap();
    let p = NoisePrep::new(&s, &track(&s), &wheel, Path::new("."), ORIGIN).unwrap();
    assert!(!p.radiates() && p.track_source().is_none());
    let rec = impact_record();
    let ex = p.excitation(&rec, k_hertz()).unwrap();
    assert!(ex
        .force_db
        .iter()
        .chain(&ex.roughness_db)
        .all(|l| l.is_finite()));
    // Same force as on the FE track (the record is the same); roughness with the lumped α_R.
    assert_eq!(
        ex.force_db,
        prep().excitation(&rec, k_hertz()).unwrap().force_db
    );
    // r = F (α_R + α_W + 1/k_H) at the 1.1 kHz ring: a direct check of the band level.
    let force = p.force_spectrum(&rec).unwrap();
    let band = ThirdOctave::from_nominal_hz(1000.0);
    let i = p.setup.bands.iter().position(|b| *b == band).unwrap();
    let r = force.map(|k, w, f| {
        let (lo, hi) = force.bin_interval_hz(k);
        if k == 0 || hi < band.lower_hz() || lo > band.upper_hz() {
            C64::new(0.0, 0.0)
        } else {
            f * (p.rail_receptance(w) + wheel.receptance(w) + 1.0 / k_hertz())
        }
    });
    let e = band_energies(&r, &[band])[0];
    let expected = 10.0 * (e / (p.setup.window * 1e-12)).log10();
    assert!((ex.roughness_db[i] - expected).abs() < 1e-9);
    for e in [
        p.impact(&rec, k_hertz()).unwrap_err(),
        p.rolling(30.0).unwrap_err(),
    ] {
        assert!(e.is_input() && e.to_string().contains("track.kind"), "{e}");
    }
}
