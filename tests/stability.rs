//! The coupled time loop must not gain energy (docs/model.md §3: "a truncated set loses part of
//! the static compliance and can make the coupled loop gain energy"). After a crossing the
//! wheel runs on level rail: the force must settle to the static load and stay there, and
//! the peak at the crossing must not depend on how long the section is.
//!
//! Regression: the static remainder of the truncated Green's function used to be added as
//! a spike at the last lag; on the lumped track the force then oscillated at the contact
//! resonance with growing amplitude after the crossing (269 kN peak for a 10 m section,
//! 320 kN for 40 m, placed at the end of the section).

use railimpact::geometry::crossing::Crossing1d;
use railimpact::green::{GreenSettings, MovingGreen, StationaryGreen};
use railimpact::interaction::{simulate, RunSummary};
use railimpact::pipeline::JobParams;
use railimpact::study::{Move, StudyFile, TrackConfig, TrackKind};
use railimpact::track::TrackModel;
use std::path::Path;

/// The stationary Green's set of a study's track and section.
fn green(s: &StudyFile) -> StationaryGreen {
    let track = TrackModel::from_config(&s.track, Path::new("."), "t").unwrap();
    StationaryGreen::compute(&track, &GreenSettings::from_simulation(&s.simulation)).unwrap()
}

/// One run of a study (1-D generic crossing, rigid wheel, Hertz) on the Green's set `sg`
/// of its track and section.
fn run_on(sg: &StationaryGreen, s: &StudyFile) -> railimpact::interaction::SimulationResult {
    let mg = MovingGreen::from_stationary(sg, s.vehicle.speed_kmh / 3.6, s.vehicle.r#move.sign());
    let geometry = Crossing1d::from_config(&s.crossing, Path::new("."), "t").unwrap();
    let input = JobParams::resolve(s, "t")
        .and_then(|p| p.simulation_input(&mg, &geometry, "t"))
        .unwrap();
    simulate(&input).unwrap()
}

/// The peak force of a run.
fn peak_on(sg: &StationaryGreen, s: &StudyFile) -> f64 {
    RunSummary::from_result(&run_on(sg, s)).peak_force_n
}

/// The lumped reference track (245 kg on 150 MN/m, 55.4 kNs/m), the 12 mrad 1-D crossing
/// at x_t = 0.25 m, a section from 5 m before the TCP to 95 m after it.
fn lumped_level(speed_kmh: f64) -> StudyFile {
    let mut s = StudyFile {
        track: TrackConfig {
            kind: TrackKind::Lumped,
            ..TrackConfig::default()
        },
        ..StudyFile::default()
    };
    s.vehicle.speed_kmh = speed_kmh;
    s.crossing.dip_angle_mrad = 12.0;
    s.simulation.section_length_m = 100.0;
    s.simulation.section_center_m = 45.0;
    s
}

#[test]
fn force_settles_to_the_static_load_on_the_lumped_track_after_the_crossing() {
    for v in [40.0, 80.0, 160.0, 300.0] {
        let s = lumped_level(v);
        let r = run_on(&green(&s), &s);
        let f0 = r.static_load_n;
        // The transient of the crossing has decayed 30 m after it (the slowest part, the
        // wheel on its primary suspension at 8.5 Hz with ζ ≈ 0.27, decays by e^-1 in
        // 70 ms, i.e. within 6 m at 300 km/h): from there on the force is F0 within 0.1 %.
        let worst = r
            .x_m
            .iter()
            .zip(&r.force_n)
            .filter(|(x, _)| **x > 30.0)
            .map(|(_, f)| ((f - f0) / f0).abs())
            .fold(0.0f64, f64::max);
        assert!(
            worst < 1e-3,
            "{v} km/h: |F − F0|/F0 up to {worst:.2e} more than 30 m after the crossing"
        );
        let peak = RunSummary::from_result(&r);
        assert!(
            peak.peak_position_m < 1.0,
            "{v} km/h: the peak must be at the crossing, found it at x = {} m",
            peak.peak_position_m
        );
    }
}

/// A coarse FE track (4 elements per bay, Green's functions to 1.5 kHz at 100 µs): the
/// same loop as the reference discretisation at a fraction of the cost.
fn coarse_fe(track: TrackConfig) -> StudyFile {
    let mut s = StudyFile {
        track: TrackConfig {
            elements_per_bay: 4,
            ..track
        },
        ..StudyFile::default()
    };
    s.simulation.time_step_us = 100.0;
    s.simulation.green_cutoff_hz = 1500.0;
    s.simulation.green_taper_start_hz = 1000.0;
    s
}

#[test]
fn force_stays_bounded_on_a_long_fe_track() {
    // A uniform nominal FE track of 170 bays (102 m), the 12 mrad 1-D crossing, then 90 m
    // of level rail. On discrete supports the force is not constant: it varies with the
    // sleeper-passing period L/V (±1.3 % at 160 km/h here). After the transient its mean
    // over a bay must be F0 within 0.1 % (the mean contact force balances the suspension's
    // preload), and the variation must not grow along the track (the stretch next to the
    // clamped end at x = 96 m is left out: the end stiffens the rail).
    let mut s = coarse_fe(TrackConfig {
        crossing_panel: false,
        bays: 170,
        tcp_sleeper: 10,
        ..TrackConfig::default()
    });
    s.crossing.dip_angle_mrad = 12.0;
    s.simulation.section_length_m = 94.0;
    s.simulation.section_center_m = 43.0;
    s.simulation.lead_in_m = 1.0;
    let sg = green(&s);
    for v in [40.0, 160.0, 300.0] {
        s.vehicle.speed_kmh = v;
        let r = run_on(&sg, &s);
        let f0 = r.static_load_n;
        let l = s.track.sleeper_spacing_m;
        let bay_mean = |x0: f64| {
            let v: Vec<f64> = r
                .x_m
                .iter()
                .zip(&r.force_n)
                .filter(|(x, _)| **x >= x0 && **x < x0 + l)
                .map(|(_, f)| *f)
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        let spread = |a: f64, b: f64| {
            r.x_m
                .iter()
                .zip(&r.force_n)
                .filter(|(x, _)| **x >= a && **x < b)
                .map(|(_, f)| ((f - f0) / f0).abs())
                .fold(0.0f64, f64::max)
        };
        for k in 0..12 {
            let x0 = 15.0 + 6.0 * k as f64;
            let m = bay_mean(x0);
            assert!(
                ((m - f0) / f0).abs() < 1e-3,
                "{v} km/h: mean force over the bay at x = {x0} m is {m} N"
            );
        }
        let (early, late) = (spread(10.0, 40.0), spread(55.0, 85.0));
        assert!(
            early < 0.05 && late <= 1.5 * early,
            "{v} km/h: the sleeper-passing variation grows from {early:.2e} to {late:.2e}"
        );
    }
}

#[test]
fn crossing_peak_does_not_depend_on_the_section_length() {
    // Lumped track: the reference speeds and dip angles, both moves, 10 m against 20 m
    // (one Green's set serves every section on the uniform lumped track).
    let lumped = lumped_level(80.0);
    let sg = green(&lumped);
    for v in [80.0, 160.0, 240.0] {
        for dip in [6.0, 12.0, 24.0] {
            for mv in [Move::Facing, Move::Trailing] {
                let mut s = lumped.clone();
                s.vehicle.speed_kmh = v;
                s.crossing.dip_angle_mrad = dip;
                s.vehicle.r#move = mv;
                s.simulation.section_center_m = 0.0;
                s.simulation.section_length_m = 10.0;
                let a = peak_on(&sg, &s);
                s.simulation.section_length_m = 20.0;
                let b = peak_on(&sg, &s);
                assert!(
                    ((a - b) / b).abs() < 5e-3,
                    "lumped, {v} km/h, {dip} mrad, {mv:?}: peak {a} N (10 m) vs {b} N (20 m)"
                );
            }
        }
    }
    // The reference FE track (140 bays, crossing panel), coarsely discretised: 10 m
    // against 20 m, both moves.
    let mut short = coarse_fe(TrackConfig::default());
    short.simulation.section_length_m = 10.0;
    let mut long = short.clone();
    long.simulation.section_length_m = 20.0;
    let (g_short, g_long) = (green(&short), green(&long));
    for (v, dip) in [(80.0, 12.0), (240.0, 24.0)] {
        for mv in [Move::Facing, Move::Trailing] {
            for s in [&mut short, &mut long] {
                s.vehicle.speed_kmh = v;
                s.vehicle.r#move = mv;
                s.crossing.dip_angle_mrad = dip;
            }
            let (a, b) = (peak_on(&g_short, &short), peak_on(&g_long, &long));
            assert!(
                ((a - b) / b).abs() < 5e-3,
                "FE, {v} km/h, {dip} mrad, {mv:?}: peak {a} N (10 m) vs {b} N (20 m)"
            );
        }
    }
}
