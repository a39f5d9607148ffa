//! Noise radiation model checks (docs/model.md §9): decay rate of the FE track against the wave
//! solution of a continuously supported beam, radiation-efficiency limits, distance laws,
//! the rolling-noise transfer against CNOSSOS-EU, and rigid vs flexible wheel equivalent
//! roughness.

use num_complex::Complex64 as C64;
use railimpact::noise::contact_filter::contact_filter_db;
use railimpact::noise::decay::{fit_decay_db_per_m, sleeper_transfer, transfer_profile};
use railimpact::noise::propagation::{
    decaying_line_factor, line_source_p2, pass_by_exposure, point_source_p2,
};
use railimpact::noise::radiation::{
    baffled_rectangle_efficiency, cylinder_dipole_efficiency, wheel_mode_efficiency,
};
use railimpact::noise::*;
use railimpact::spectral::{Preparation, ThirdOctave};
use railimpact::study::{NoiseConfig, TrackConfig};
use railimpact::track::{FeTrack, SectionShape};
use railimpact::wheel::RigidWheel;
use std::f64::consts::PI;
mod common;
use common::dip;

/// CNOSSOS-EU (Directive (EU) 2015/996, Annex II, Appendix G), 50 Hz – 10 kHz:
/// G-3a track, mono-block sleepers, medium and soft rail pads; G-3b vehicle, 920 mm wheel.
const BANDS_HZ: [f64; 24] = [
    50.0, 63.0, 80.0, 100.0, 125.0, 160.0, 200.0, 250.0, 315.0, 400.0, 500.0, 630.0, 800.0, 1000.0,
    1250.0, 1600.0, 2000.0, 2500.0, 3150.0, 4000.0, 5000.0, 6300.0, 8000.0, 10000.0,
];
const G3A_MONOBLOCK_MEDIUM: [f64; 24] = [
    50.9, 57.8, 66.5, 76.8, 80.9, 83.3, 85.8, 90.0, 91.6, 93.9, 95.6, 97.4, 101.7, 104.4, 106.0,
    106.8, 108.3, 108.9, 109.1, 109.4, 109.9, 109.9, 110.3, 111.0,
];
const G3A_MONOBLOCK_SOFT: [f64; 24] = [
    53.3, 59.3, 67.2, 75.9, 79.2, 81.8, 84.2, 88.6, 91.0, 94.5, 97.0, 99.2, 104.0, 107.1, 108.3,
    108.5, 109.7, 110.0, 110.0, 110.0, 110.3, 110.0, 110.1, 110.6,
];
const G3B_920MM: [f64; 24] = [
    75.4, 77.3, 81.1, 84.1, 83.3, 84.3, 86.0, 90.1, 89.8, 89.0, 88.8, 90.4, 92.4, 94.9, 100.4,
    104.6, 109.6, 114.9, 115.0, 115.0, 115.5, 115.6, 116.0, 116.7,
];

fn track_with(pad_kn_per_mm: f64, pad_ns_per_mm: f64) -> FeTrack {
    let cfg = TrackConfig {
        crossing_panel: false,
        pad_stiffness_kn_per_mm: pad_kn_per_mm,
        pad_damping_ns_per_mm: pad_ns_per_mm,
        ..TrackConfig::default()
    };
    FeTrack::build(&cfg, &SectionShape::uniform()).unwrap()
}

fn rigid_wheel() -> RigidWheel {
    RigidWheel {
        mass: 350.0,
        stiffness: 1.0e6,
        damping: 1.0e4,
    }
}

/// A synthetic mode set of a 920 mm freight wheel (A): axial modes without a nodal circle
/// (weakly coupled to the vertical contact force), with one nodal circle, and radial modes.
fn synthetic_modes(zeta: f64, max_hz: f64) -> Vec<WheelMode> {
    let mode = |f: f64, m: f64, kind: RadiationFamily, n: u32| WheelMode {
        frequency_hz: f,
        damping_ratio: zeta,
        modal_mass_kg: m,
        kind,
        n,
        surface_velocity_ratio: None,
    };
    let axial0 = [
        (2, 360.0),
        (3, 980.0),
        (4, 1750.0),
        (5, 2600.0),
        (6, 3450.0),
        (7, 4350.0),
        (8, 5250.0),
    ];
    let axial1 = [
        (0, 1450.0),
        (1, 2050.0),
        (2, 2900.0),
        (3, 3600.0),
        (4, 4400.0),
    ];
    let radial = [
        (2, 1900.0),
        (3, 2250.0),
        (4, 2650.0),
        (5, 3050.0),
        (6, 3500.0),
        (7, 3950.0),
        (8, 4400.0),
    ];
    let mut v = Vec::new();
    v.extend(
        axial0
            .iter()
            .map(|&(n, f)| mode(f, 3000.0, RadiationFamily::Axial, n)),
    );
    v.extend(
        axial1
            .iter()
            .map(|&(n, f)| mode(f, 400.0, RadiationFamily::Axial, n)),
    );
    v.extend(
        radial
            .iter()
            .map(|&(n, f)| mode(f, 80.0, RadiationFamily::Radial, n)),
    );
    v.retain(|m| m.frequency_hz <= max_hz);
    v
}

fn flexible_wheel() -> WheelDynamics {
    WheelDynamics {
        rigid: rigid_wheel(),
        modes: synthetic_modes(1e-3, 1e5),
        geometry: RadiatingWheel::default(),
    }
}

// ---------------------------------------------------------------- decay rate

/// A rail on supports every 0.1 m (2 elements per bay) with the nominal pad, sleeper and
/// ballast per metre is, for waves longer than a few bays, the continuously supported beam.
fn closely_supported() -> (FeTrack, ContinuousTrack) {
    let b = 0.1;
    let nominal = TrackConfig::default();
    let scale = b / nominal.sleeper_spacing_m;
    let cfg = TrackConfig {
        crossing_panel: false,
        bays: 1000,
        tcp_sleeper: 500,
        sleeper_spacing_m: b,
        elements_per_bay: 2,
        pad_stiffness_kn_per_mm: nominal.pad_stiffness_kn_per_mm * scale,
        pad_damping_ns_per_mm: nominal.pad_damping_ns_per_mm * scale,
        sleeper_mass_kg: nominal.sleeper_mass_kg * scale,
        panel_sleeper_mass_kg: nominal.sleeper_mass_kg * scale,
        ballast_stiffness_kn_per_mm: nominal.ballast_stiffness_kn_per_mm * scale,
        ballast_damping_ns_per_mm: nominal.ballast_damping_ns_per_mm * scale,
        ..nominal.clone()
    };
    let fe = FeTrack::build(&cfg, &SectionShape::uniform()).unwrap();
    let e = nominal.rail_youngs_modulus_gpa * 1e9;
    let g = e / (2.0 * (1.0 + nominal.rail_poisson_ratio));
    let l = nominal.sleeper_spacing_m;
    let wave = ContinuousTrack {
        ei: e * nominal.rail_second_moment_m4,
        kga: nominal.rail_shear_coefficient * g * nominal.rail_area_m2,
        mass_per_m: nominal.rail_density_kg_per_m3 * nominal.rail_area_m2,
        rotary_per_m: nominal.rail_density_kg_per_m3 * nominal.rail_second_moment_m4,
        pad_k: nominal.pad_stiffness_kn_per_mm * 1e6 / l,
        pad_c: nominal.pad_damping_ns_per_mm * 1e3 / l,
        sleeper_per_m: nominal.sleeper_mass_kg / l,
        ballast_k: nominal.ballast_stiffness_kn_per_mm * 1e6 / l,
        ballast_c: nominal.ballast_damping_ns_per_mm * 1e3 / l,
    };
    (fe, wave)
}

#[test]
fn decay_of_a_closely_supported_rail_matches_the_wave_solution() {
    let (fe, wave) = closely_supported();
    for f in [60.0, 150.0, 300.0, 600.0, 1000.0, 2000.0, 4000.0] {
        let omega = 2.0 * PI * f;
        let exact = wave.decay_db_per_m(omega);
        // Fit from 1 m (past the near field) to where the level has dropped 60 dB.
        let far = (1.0 + 60.0 / exact).clamp(3.0, 20.0);
        let profile = transfer_profile(&fe, omega, 0.0).unwrap();
        let fit = fit_decay_db_per_m(&profile, 1.0, far).unwrap();
        let energy = track_point_decay(&fe, f);
        eprintln!("{f:6} Hz: wave {exact:.3}  fit {fit:.3}  energy {energy:.3} dB/m");
        assert!(
            (fit / exact - 1.0).abs() < 0.03,
            "{f} Hz: fitted {fit:.3} dB/m, wave solution {exact:.3} dB/m"
        );
        // The energy estimate includes the drive point's near field; far above cut-on it
        // is the propagating wave's decay.
        if f >= 2000.0 {
            assert!(
                (energy / exact - 1.0).abs() < 0.1,
                "{f} Hz: energy {energy:.3}"
            );
        }
    }
}

fn track_point_decay(fe: &FeTrack, f: f64) -> f64 {
    railimpact::noise::decay::track_point(fe, f, 0.0)
        .unwrap()
        .decay_db_per_m()
}

#[test]
fn decay_rate_of_the_nominal_track_is_plausible() {
    let track = track_with(60.0, 10.0);
    let bands = ThirdOctave::range(50.0, 10_000.0);
    let mut by_band = vec![0.0; bands.len()];
    // Energy mean over contact positions above a sleeper, at the quarter and mid-span.
    for x0 in [0.0, 0.15, 0.3] {
        let resp = TrackResponse::for_bands(&track, x0, &bands, 6).unwrap();
        for (acc, d) in by_band.iter_mut().zip(resp.band_decay_db_per_m(&bands)) {
            *acc += d / 3.0;
        }
    }
    let at = |hz: f64| by_band[bands.iter().position(|b| b.nominal_hz() == hz).unwrap()];
    for (b, d) in bands.iter().zip(&by_band) {
        eprintln!("{:6} Hz {d:6.2} dB/m", b.nominal_hz());
        assert!((0.3..=12.0).contains(d), "{} Hz: {d} dB/m", b.nominal_hz());
    }
    // High below the track resonances, low above the rail's decoupling from the sleepers.
    for hz in [50.0, 63.0, 80.0, 100.0, 125.0, 160.0, 200.0] {
        assert!(at(hz) > 3.0, "{hz} Hz: {}", at(hz));
    }
    for hz in [630.0, 800.0, 1000.0, 1250.0, 1600.0, 2000.0, 4000.0] {
        assert!(at(hz) < 1.5, "{hz} Hz: {}", at(hz));
    }
    // A dip at the pinned–pinned resonance (≈ 1 kHz for 60E1 at 0.6 m).
    assert!(at(1000.0) < at(800.0) && at(1000.0) < at(1250.0));
    // A medium-stiff pad (300 kN/mm, 25 N s/mm) couples rail and sleepers up to higher
    // frequencies: a high decay around 250–400 Hz and more decay above 1 kHz than the soft
    // pad, the trend of Thompson's measured decay rates for stiff- and soft-pad tracks.
    let stiff = track_with(300.0, 25.0);
    let resp = TrackResponse::for_bands(&stiff, 0.15, &bands, 6).unwrap();
    let hard = resp.band_decay_db_per_m(&bands);
    let at_hard = |hz: f64| hard[bands.iter().position(|b| b.nominal_hz() == hz).unwrap()];
    assert!(
        at_hard(250.0) > 8.0 && at_hard(315.0) > 8.0,
        "{}",
        at_hard(250.0)
    );
    for hz in [1250.0, 1600.0, 2000.0, 2500.0, 4000.0] {
        assert!(
            at_hard(hz) > 1.5 * at(hz) && at_hard(hz) < 4.0,
            "{hz} Hz: {}",
            at_hard(hz)
        );
    }
    // The least-squares fit of the far field agrees with the energy method above 1 kHz.
    for hz in [1250.0, 2000.0, 4000.0] {
        let profile = transfer_profile(&track, 2.0 * PI * hz, 0.3).unwrap();
        let fit = fit_decay_db_per_m(&profile, 0.6, 10.0).unwrap();
        assert!(
            (fit / at(hz) - 1.0).abs() < 0.25,
            "{hz} Hz: fit {fit}, energy {}",
            at(hz)
        );
    }
}

#[test]
fn sleeper_transfer_is_the_fe_sleeper_over_rail_ratio() {
    let track = track_with(60.0, 10.0);
    let s = &track.supports[69];
    for f in [40.0, 200.0, 900.0, 3000.0] {
        let omega = 2.0 * PI * f;
        let u = track
            .factor(omega)
            .unwrap()
            .solve_unit(track.w_dof[s.node].unwrap());
        let ratio = u[s.dof] / u[track.w_dof[s.node].unwrap()];
        let j = C64::new(0.0, omega);
        let ts = sleeper_transfer(
            omega,
            s.pad_k + j * s.pad_c,
            s.ballast_k + j * s.ballast_c,
            s.mass,
        );
        assert!(
            (ratio - ts).norm() < 1e-9 * ts.norm(),
            "{f} Hz: {ratio} vs {ts}"
        );
    }
}

// ---------------------------------------------------------------- radiation efficiencies

#[test]
fn rail_cylinder_efficiency_limits() {
    for ka in [0.003, 0.006, 0.01] {
        let s = cylinder_dipole_efficiency(ka);
        let low = PI / 2.0 * ka * ka * ka;
        assert!((s / low - 1.0).abs() < 1e-3, "ka = {ka}: {s} vs {low}");
    }
    for ka in [5.0, 10.0, 40.0] {
        let s = cylinder_dipole_efficiency(ka);
        assert!((s - 1.0).abs() < 0.03, "ka = {ka}: {s}");
    }
    // The default equivalent cylinder (a = 0.06 m) radiates fully above ~1 kHz.
    let setup = NoiseSetup::default();
    let sigma = |f: f64| cylinder_dipole_efficiency(2.0 * PI * f / setup.c * setup.rail_radius);
    assert!(sigma(250.0) < 0.1 && sigma(1000.0) > 0.8 && sigma(2000.0) > 0.97);
}

#[test]
fn baffled_piston_efficiency_limits() {
    let (lx, ly) = (1.25, 0.25);
    let area = lx * ly;
    // Low frequency: σ = k²S/(2π), ∝ (ka)².
    for k in [0.01, 0.05, 0.1] {
        let s = baffled_rectangle_efficiency(k, lx, ly);
        let low = k * k * area / (2.0 * PI);
        assert!((s / low - 1.0).abs() < 2e-3, "k = {k}: {s} vs {low}");
    }
    let r = baffled_rectangle_efficiency(0.1, lx, ly) / baffled_rectangle_efficiency(0.05, lx, ly);
    assert!((r - 4.0).abs() < 0.01, "σ ∝ k²: ratio {r}");
    // High frequency: σ → 1 (edge corrections of order perimeter/(kS)).
    for k in [200.0, 600.0] {
        let s = baffled_rectangle_efficiency(k, lx, ly);
        assert!((s - 1.0).abs() < 0.05, "k = {k}: {s}");
    }
    // A square piston against the circular piston of the same area, 1 − 2J₁(2ka)/(2ka),
    // near the knee (the two differ by shape only by a few per cent).
    let a = (area / PI).sqrt();
    let side = area.sqrt();
    for ka in [0.5, 1.0, 2.0] {
        let k = ka / a;
        let x = 2.0 * ka;
        let circle = 1.0 - 2.0 * railimpact::noise::bessel::j1(x) / x;
        let square = baffled_rectangle_efficiency(k, side, side);
        assert!(
            (square / circle - 1.0).abs() < 0.1,
            "ka = {ka}: {square} vs {circle}"
        );
    }
}

#[test]
fn wheel_mode_efficiency_limits() {
    let g = RadiatingWheel::default();
    // The rigid disc, axial n = 0: σ = 8/(27π²)(ka)⁴ at low frequency.
    for ka in [0.01, 0.05] {
        let s = wheel_mode_efficiency(RadiationFamily::Axial, 0, ka, g.radius, g.rim_width);
        let low = 8.0 / (27.0 * PI * PI) * ka.powi(4);
        assert!((s / low - 1.0).abs() < 1e-3, "{s} vs {low}");
    }
    // Multipole slopes: axial (ka)^(2n+4), radial (ka)^(2n+2); unity at high frequency.
    for (kind, n, p) in [
        (RadiationFamily::Axial, 2, 8.0),
        (RadiationFamily::Axial, 5, 14.0),
        (RadiationFamily::Radial, 1, 4.0),
        (RadiationFamily::Radial, 4, 10.0),
    ] {
        let s1 = wheel_mode_efficiency(kind, n, 0.01, g.radius, g.rim_width);
        let s2 = wheel_mode_efficiency(kind, n, 0.02, g.radius, g.rim_width);
        assert!(((s2 / s1).log2() - p).abs() < 1e-3, "{kind:?} {n}");
        let high = wheel_mode_efficiency(kind, n, 60.0, g.radius, g.rim_width);
        assert!((high - 1.0).abs() < 1e-3, "{kind:?} {n}: {high}");
    }
}

// ---------------------------------------------------------------- propagation

#[test]
fn point_and_line_source_distance_laws() {
    let rho_c = 1.21 * 343.0;
    let db = |a: f64, b: f64| 10.0 * (a / b).log10();
    let point = db(
        point_source_p2(1.0, 7.5, 2.0, rho_c),
        point_source_p2(1.0, 15.0, 2.0, rho_c),
    );
    let line = db(
        line_source_p2(1.0, 7.5, 2.0, rho_c),
        line_source_p2(1.0, 15.0, 2.0, rho_c),
    );
    assert!((point - 20.0 * 2f64.log10()).abs() < 1e-12, "{point}");
    assert!((line - 10.0 * 2f64.log10()).abs() < 1e-12, "{line}");
    // The decaying rail line: a point source when the decay is strong, a line when weak.
    let law = |delta: f64| {
        db(
            decaying_line_factor(7.5, delta),
            decaying_line_factor(15.0, delta),
        )
    };
    assert!((law(300.0) - 6.02).abs() < 0.05, "{}", law(300.0));
    assert!((law(1e-4) - 3.01).abs() < 0.05, "{}", law(1e-4));
    let mid = law(1.0);
    assert!(mid > 3.2 && mid < 5.8, "1 dB/m: {mid} dB per doubling");
    // Pass-by exposure of a point source: the time integral of ρcQW/(4π(d² + V²t²)).
    let (w, d, v) = (0.01, 7.5, 30.0);
    let dt = 1e-3;
    let numeric: f64 = (-200_000..=200_000)
        .map(|i| point_source_p2(w, (d * d + (v * i as f64 * dt).powi(2)).sqrt(), 2.0, rho_c) * dt)
        .sum();
    let closed = pass_by_exposure(w, d, v, 2.0, rho_c);
    assert!(
        (numeric / closed - 1.0).abs() < 1e-3,
        "{numeric} vs {closed}"
    );
}

// ---------------------------------------------------------------- rolling noise

/// Band-mean transfers of a track, averaged over contact positions above a sleeper, at the
/// quarter and at mid-span.
fn rolling_transfer(track: &FeTrack, wheel: &WheelDynamics, setup: &NoiseSetup) -> RollingTransfer {
    let per_position: Vec<RollingTransfer> = [0.0, 0.15, 0.3]
        .iter()
        .map(|&x0| {
            let resp =
                TrackResponse::for_bands(track, x0, &setup.bands, setup.track_points_per_band)
                    .unwrap();
            RollingTransfer::compute(&TrackSource::new(&resp, setup), wheel, 1.44e9, setup)
        })
        .collect();
    RollingTransfer::average(&per_position).unwrap()
}

/// The transfer functions (sound power per axle re 1 pW minus the contact-filtered combined
/// roughness re 1 µm) against CNOSSOS-EU. Track: mono-block sleepers, medium pads (G-3a),
/// modelled by the reference track with a 300 kN/mm, 25 N s/mm pad (A: a medium pad, loss
/// factor 0.26 at 500 Hz). Vehicle: 920 mm wheel (G-3b) with the synthetic mode set; the
/// vertical-only model is valid for the wheel where its radial and one-nodal-circle modes
/// dominate (2–4 kHz): below, the real wheel's axial modes are driven mainly by the
/// lateral force, which the model does not have. Tolerances reached: track 5 dB at 250 Hz –
/// 4 kHz, wheel 4 dB at 2 and 4 kHz.
#[test]
fn rolling_transfer_is_near_cnossos() {
    let setup = NoiseSetup::default();
    assert_eq!(setup.bands.len(), 24);
    let wheel = flexible_wheel();
    let medium = rolling_transfer(&track_with(300.0, 25.0), &wheel, &setup);
    let nominal = rolling_transfer(&track_with(60.0, 10.0), &wheel, &setup);
    let (tm, wm, ts) = (medium.track_db(), medium.wheel_db(), nominal.track_db());
    eprintln!(
        "band | track (medium) | G-3a medium | track (nominal, soft) | G-3a soft | wheel | G-3b"
    );
    for i in 0..24 {
        eprintln!(
            "{:5} | {:5.1} | {:5.1} | {:5.1} | {:5.1} | {:5.1} | {:5.1}",
            BANDS_HZ[i],
            tm[i],
            G3A_MONOBLOCK_MEDIUM[i],
            ts[i],
            G3A_MONOBLOCK_SOFT[i],
            wm[i],
            G3B_920MM[i]
        );
    }
    let idx = |hz: f64| BANDS_HZ.iter().position(|b| *b == hz).unwrap();
    for hz in [250.0, 500.0, 1000.0, 2000.0, 4000.0] {
        let i = idx(hz);
        let d = tm[i] - G3A_MONOBLOCK_MEDIUM[i];
        assert!(
            d.abs() < 5.0,
            "track at {hz} Hz: {:.1} dB vs G-3a {:.1}",
            tm[i],
            G3A_MONOBLOCK_MEDIUM[i]
        );
    }
    for hz in [2000.0, 4000.0] {
        let i = idx(hz);
        let d = wm[i] - G3B_920MM[i];
        assert!(
            d.abs() < 4.0,
            "wheel at {hz} Hz: {:.1} dB vs G-3b {:.1}",
            wm[i],
            G3B_920MM[i]
        );
    }
}

#[test]
fn contact_filter_limits_and_cnossos() {
    let a = 7.19e-3;
    let long = contact_filter_db(2.0, a, 1.5);
    assert!(long < 0.0 && long > -0.05, "{long}");
    // (ka)^-3 asymptote: −9 dB per octave of wavenumber (approached as (ka)^-1/2, with
    // an oscillation of ±0.5 dB per octave).
    let at_ka = |ka: f64| contact_filter_db(2.0 * PI * a / ka, a, 1.5);
    let slope = (at_ka(400.0) - at_ka(100.0)) / 2.0;
    assert!((slope + 9.03).abs() < 0.3, "{slope} dB per octave");
    // CNOSSOS-EU contact filter, 920 mm wheel at 100 kN, at long wavelengths (mm, dB).
    for (mm, db) in [
        (63.0, -1.0),
        (50.0, -1.8),
        (40.0, -3.2),
        (31.5, -5.4),
        (25.0, -8.7),
        (20.0, -12.2),
        (16.0, -16.7),
    ] {
        let got = contact_filter_db(mm * 1e-3, a, 1.5);
        assert!((got - db).abs() < 2.5, "λ = {mm} mm: {got:.1} vs {db}");
    }
}

#[test]
fn rolling_noise_levels_and_speed_dependence() {
    let setup = NoiseSetup::default();
    let track = track_with(60.0, 10.0);
    let resp = TrackResponse::for_bands(&track, 0.15, &setup.bands, 4).unwrap();
    let source = TrackSource::new(&resp, &setup);
    let wheel = flexible_wheel();
    let iso = RoughnessSpectrum::iso3095_limit();
    let transfer = RollingTransfer::compute(&source, &wheel, 1.44e9, &setup);
    let at = |kmh: f64| rolling_noise_from_transfer(&transfer, kmh / 3.6, &iso, &setup).unwrap();
    let (slow, fast) = (at(100.0), at(200.0));
    eprintln!(
        "rolling noise: {:.1} dB(A) at 100 km/h, {:.1} at 200 km/h",
        slow.overall_dba, fast.overall_dba
    );
    // A smooth (ISO 3095) track at 7.5 m: pass-by levels of the order of 80–90 dB(A).
    assert!(
        (72.0..95.0).contains(&slow.overall_dba),
        "{}",
        slow.overall_dba
    );
    // Roughly 30 lg V (CNOSSOS-EU, Thompson 2009 ch. 2).
    let per_doubling = fast.overall_dba - slow.overall_dba;
    assert!(
        (6.0..12.0).contains(&per_doubling),
        "{per_doubling} dB per doubling of speed"
    );
    // The bands add up; A-weighting applied per band.
    let sum = railimpact::spectral::total_level_db(&slow.pressure_a_db);
    assert!((sum - slow.overall_dba).abs() < 1e-9);
    for i in 0..24 {
        let parts = railimpact::spectral::total_level_db(&[
            slow.rail_db[i],
            slow.sleeper_db[i],
            slow.wheel_db[i],
        ]);
        assert!((parts - slow.pressure_db[i]).abs() < 1e-9);
    }
    // The same through the one-call interface.
    let one = rolling_noise(&RollingInputs {
        speed_m_s: 100.0 / 3.6,
        roughness: &iso,
        track: &source,
        wheel: &wheel,
        hertz_stiffness: 1.44e9,
        setup: &setup,
    })
    .unwrap();
    assert_eq!(one, slow);
}

// ---------------------------------------------------------------- rigid vs flexible wheel

/// Wheel (rigid body on the primary suspension plus modal oscillators at the contact), a
/// contact spring (linear k_H or Hertz through the static point F0) and a lumped rail,
/// driven by a roughness r(t); all displacements dynamic, along the force on each body.
struct Impact<'a> {
    wheel: &'a WheelDynamics,
    rail: (f64, f64, f64),
    f0: f64,
    k_hertz: f64,
    linear: bool,
}

impl Impact<'_> {
    fn dynamic_force(&self, approach: f64) -> f64 {
        if self.linear {
            self.k_hertz * approach
        } else {
            let d0 = 1.5 * self.f0 / self.k_hertz;
            let d = d0 + approach;
            self.f0 * (d.max(0.0) / d0).powf(1.5) - self.f0
        }
    }

    /// State: [z_w, ż_w, u_r, u̇_r, (q_n, q̇_n)…].
    fn approach(&self, s: &[f64], r: f64) -> f64 {
        let modal: f64 = (0..self.wheel.modes.len()).map(|i| s[4 + 2 * i]).sum();
        r - s[0] - modal - s[2]
    }

    fn rates(&self, s: &[f64], r: f64, out: &mut [f64]) {
        let f = self.dynamic_force(self.approach(s, r));
        let w = &self.wheel.rigid;
        let (m, k, c) = self.rail;
        out[0] = s[1];
        out[1] = (f - w.stiffness * s[0] - w.damping * s[1]) / w.mass;
        out[2] = s[3];
        out[3] = (f - k * s[2] - c * s[3]) / m;
        for (i, mode) in self.wheel.modes.iter().enumerate() {
            let wn = 2.0 * PI * mode.frequency_hz;
            let (q, v) = (s[4 + 2 * i], s[5 + 2 * i]);
            out[4 + 2 * i] = v;
            out[5 + 2 * i] =
                f / mode.modal_mass_kg - 2.0 * mode.damping_ratio * wn * v - wn * wn * q;
        }
    }

    /// Total contact force F0 + f at n steps of dt (classical RK4).
    fn force(&self, rough: &dyn Fn(f64) -> f64, dt: f64, n: usize) -> Vec<f64> {
        let dim = 4 + 2 * self.wheel.modes.len();
        let mut s = vec![0.0; dim];
        let mut k = vec![vec![0.0; dim]; 4];
        let mut tmp = vec![0.0; dim];
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let t = i as f64 * dt;
            out.push(self.f0 + self.dynamic_force(self.approach(&s, rough(t))));
            let stages = [(0.0, 0usize), (0.5, 0), (0.5, 1), (1.0, 2)];
            for (j, (c, from)) in stages.iter().enumerate() {
                for d in 0..dim {
                    tmp[d] = s[d] + if j == 0 { 0.0 } else { c * dt * k[*from][d] };
                }
                let (head, tail) = k.split_at_mut(j);
                let _ = head;
                self.rates(&tmp, rough(t + c * dt), &mut tail[0]);
            }
            for d in 0..dim {
                s[d] += dt / 6.0 * (k[0][d] + 2.0 * k[1][d] + 2.0 * k[2][d] + k[3][d]);
            }
        }
        out
    }
}

/// Equivalent roughness band levels (dB re 1 µm over 2 s) of one wheel model's force record.
fn equivalent_roughness_bands(
    sim: &Impact,
    rough: &dyn Fn(f64) -> f64,
    bands: &[ThirdOctave],
) -> (Vec<f64>, f64) {
    let (dt, n) = (4e-6, 150_000);
    let force = sim.force(rough, dt, n);
    let min = force.iter().cloned().fold(f64::INFINITY, f64::min);
    let spectrum = dynamic_force_spectrum(&force, dt, sim.f0, &Preparation::default()).unwrap();
    let (m, k, c) = sim.rail;
    let alpha_rail = |w: f64| 1.0 / C64::new(k - m * w * w, w * c);
    let range = (bands[0].lower_hz(), bands[bands.len() - 1].upper_hz());
    let r = equivalent_roughness(&spectrum, range, sim.k_hertz, alpha_rail, |w| {
        sim.wheel.receptance(w)
    })
    .unwrap();
    (roughness_band_levels_db(&r, bands, 2.0), min)
}

/// The equivalent roughness is a property of the excitation, not of the wheel model: the
/// rigid wheel and the flexible wheel (synthetic modes to 5 kHz) give the same band levels,
/// within 0.3 dB for a linear contact (both return the input dip) and within 1.5 dB with
/// the Hertz contact (the linearisation at F0 is exact only for small force changes; the
/// difference grows with the dip).
#[test]
fn rigid_and_flexible_wheels_give_the_same_equivalent_roughness() {
    let bands = ThirdOctave::range(50.0, 5000.0);
    let rigid = WheelDynamics::rigid(rigid_wheel(), RadiatingWheel::default());
    let flexible = WheelDynamics {
        modes: synthetic_modes(1e-3, 5000.0),
        ..rigid.clone()
    };
    let rail = (150.0, 1.5e8, 6e4);
    for (linear, angle, tol) in [(true, 5e-3, 0.3), (false, 1e-3, 1.5)] {
        let sim = |w| Impact {
            wheel: w,
            rail,
            f0: 1e5,
            k_hertz: 1.44e9,
            linear,
        };
        let rough = dip(angle);
        let (a, min_a) = equivalent_roughness_bands(&sim(&rigid), &rough, &bands);
        let (b, min_b) = equivalent_roughness_bands(&sim(&flexible), &rough, &bands);
        if !linear {
            assert!(
                min_a > 0.0 && min_b > 0.0,
                "no loss of contact: {min_a}, {min_b}"
            );
        }
        let top = a.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mut worst: f64 = 0.0;
        for (i, band) in bands.iter().enumerate() {
            eprintln!(
                "linear={linear} {:6} Hz rigid {:7.2} flexible {:7.2}",
                band.nominal_hz(),
                a[i],
                b[i]
            );
            if a[i] > top - 50.0 {
                worst = worst.max((a[i] - b[i]).abs());
            }
        }
        eprintln!("linear={linear}: largest difference {worst:.2} dB");
        assert!(worst < tol, "linear = {linear}: {worst:.2} dB");
    }
}

// ---------------------------------------------------------------- impact noise

#[test]
fn impact_noise_scales_with_force_and_window() {
    let setup = NoiseSetup::default();
    let track = track_with(60.0, 10.0);
    let resp = TrackResponse::for_bands(&track, 0.0, &setup.bands, 4).unwrap();
    let source = TrackSource::new(&resp, &setup);
    let wheel = flexible_wheel();
    let sim = Impact {
        wheel: &wheel,
        rail: (150.0, 1.5e8, 6e4),
        f0: 1e5,
        k_hertz: 1.44e9,
        linear: true,
    };
    let (dt, n) = (4e-6, 150_000);
    let force = sim.force(&dip(5e-3), dt, n);
    let spectrum = dynamic_force_spectrum(&force, dt, 1e5, &Preparation::default()).unwrap();
    let alpha_rail = |w: f64| source.receptance(w);
    let run = |f: &railimpact::spectral::Spectrum, setup: &NoiseSetup| {
        impact_noise(&ImpactInputs {
            force: f,
            alpha_rail: &alpha_rail,
            track: &source,
            wheel: &wheel,
            hertz_stiffness: 1.44e9,
            setup,
        })
        .unwrap()
    };
    let base = run(&spectrum, &setup);
    eprintln!("impact: {:.1} dB(A)", base.overall_dba);
    assert!(base.overall_dba.is_finite());
    let doubled = run(&spectrum.map(|_, _, v| 2.0 * v), &setup);
    let longer = run(
        &spectrum,
        &NoiseSetup {
            window: 0.25,
            ..setup.clone()
        },
    );
    let six = 20.0 * 2f64.log10();
    for i in 0..base.band_hz.len() {
        assert!((doubled.pressure_db[i] - base.pressure_db[i] - six).abs() < 1e-9);
        assert!((doubled.roughness_db[i] - base.roughness_db[i] - six).abs() < 1e-9);
        assert!((doubled.force_db[i] - base.force_db[i] - six).abs() < 1e-9);
        assert!((base.pressure_db[i] - longer.pressure_db[i] - six / 2.0).abs() < 1e-9);
        let parts = railimpact::spectral::total_level_db(&[
            base.rail_db[i],
            base.sleeper_db[i],
            base.wheel_db[i],
        ]);
        assert!((parts - base.pressure_db[i]).abs() < 1e-9);
        let a = railimpact::spectral::a_weighting_db(
            ThirdOctave::from_nominal_hz(base.band_hz[i]).centre_hz(),
        );
        assert!((base.pressure_a_db[i] - base.pressure_db[i] - a).abs() < 1e-12);
    }
    assert!((doubled.overall_dba - base.overall_dba - six).abs() < 1e-9);
}

// ---------------------------------------------------------------- configuration

#[test]
fn noise_config_defaults_parse_and_validate() {
    let d = NoiseConfig::default();
    assert_eq!(
        (d.receiver_distance_m, d.receiver_height_m, d.window_s),
        (7.5, 1.2, 0.125)
    );
    assert_eq!(d.roughness, "iso3095");
    assert_eq!((d.car_length_m, d.axles_per_car), (20.0, 2));
    let setup = d.setup("study.toml").unwrap();
    assert_eq!(setup.bands.len(), 24);
    assert!((setup.axles_per_m - 0.1).abs() < 1e-15);
    // TOML, unknown fields refused, bad values are input errors naming the field.
    let parsed: NoiseConfig = toml::from_str("receiver_distance_m = 25.0\nwindow_s = 1.0").unwrap();
    assert_eq!(
        (
            parsed.receiver_distance_m,
            parsed.window_s,
            parsed.receiver_height_m
        ),
        (25.0, 1.0, 1.2)
    );
    assert!(toml::from_str::<NoiseConfig>("receiver_distance = 25.0").is_err());
    let bad = NoiseConfig {
        window_s: 0.0,
        ..d.clone()
    }
    .setup("study.toml")
    .unwrap_err();
    assert!(
        bad.is_input() && bad.to_string().contains("noise.window_s"),
        "{bad}"
    );
    let bad = NoiseConfig {
        ground_factor: 3.0,
        ..d.clone()
    }
    .setup("s")
    .unwrap_err();
    assert!(bad.to_string().contains("noise.ground_factor"), "{bad}");
    let _schema = schemars::schema_for!(NoiseConfig);
    // A roughness table from a file, and the ISO 3095 default.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("r.csv"),
        "# measured\nlevel_db, wavelength_m\n5.0, 0.1\n-3.0, 0.01\n",
    )
    .unwrap();
    let cfg = NoiseConfig {
        roughness: "r.csv".into(),
        ..d.clone()
    };
    let r = cfg.roughness_spectrum(dir.path(), "study.toml").unwrap();
    assert_eq!(r.wavelengths_m(), &[0.1, 0.01]);
    assert_eq!(r.levels_db(), &[5.0, -3.0]);
    let missing = NoiseConfig {
        roughness: "none.csv".into(),
        ..d.clone()
    }
    .roughness_spectrum(dir.path(), "study.toml")
    .unwrap_err();
    assert!(missing.is_input() && missing.to_string().contains("noise.roughness"));
    let iso = d.roughness_spectrum(dir.path(), "study.toml").unwrap();
    assert_eq!(iso, RoughnessSpectrum::iso3095_limit());
    // Beyond the table the end levels hold.
    use railimpact::noise::setup::roughness_level_clamped;
    assert_eq!(roughness_level_clamped(&iso, 2.0), 17.1);
    assert_eq!(roughness_level_clamped(&iso, 0.001), -11.0);
}
