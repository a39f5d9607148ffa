//! The generic crossing excites the wheel at the dip and nowhere else (docs/model.md §6: "Any
//! other kink in the trajectory is an error of the geometry, and shows up as an impact of
//! its own in the force history"): runs over the designed 3-D crossing on the FE track.

use railimpact::green::{GreenSettings, MovingGreen, StationaryGreen};
use railimpact::interaction::{simulate, RunSummary};
use railimpact::pipeline::JobCrossing;
use railimpact::pipeline::JobParams;
use railimpact::study::{CrossingKind, Move, StudyFile, TrackConfig};
use railimpact::track::TrackModel;
use std::path::Path;

/// The reference track at 8 elements per bay, Green's functions to 2.5 kHz at 50 µs (the
/// reference discretisation is 10 per bay, 5 kHz at 20 µs), a 4 m section around the
/// transition, the generic 3-D crossing with the Hertz contact and the rigid wheel.
fn study() -> StudyFile {
    let mut s = StudyFile {
        track: TrackConfig {
            elements_per_bay: 8,
            ..TrackConfig::default()
        },
        ..StudyFile::default()
    };
    s.crossing.kind = CrossingKind::Generic;
    s.simulation.time_step_us = 50.0;
    s.simulation.green_cutoff_hz = 2500.0;
    s.simulation.green_taper_start_hz = 2000.0;
    s.simulation.section_length_m = 4.0;
    s.simulation.section_center_m = 0.25;
    s.simulation.lead_in_m = 1.0;
    s
}

#[test]
fn the_largest_force_is_at_the_transition_and_the_rest_stays_near_the_static_load() {
    let base = study();
    let track = TrackModel::from_config(&base.track, Path::new("."), "t").unwrap();
    let sg = StationaryGreen::compute(&track, &GreenSettings::from_simulation(&base.simulation))
        .unwrap();
    for dip in [6.0, 12.0, 24.0] {
        let mut s = base.clone();
        s.crossing.dip_angle_mrad = dip;
        let crossing = JobCrossing::from_study(&s, Path::new("."), "t").unwrap();
        let xt = crossing.transition_x(&s);
        assert!((xt - 0.25).abs() < 0.01, "{dip} mrad: transition at {xt} m");
        for v in [80.0, 100.0, 120.0, 140.0, 160.0, 180.0, 200.0, 220.0, 240.0] {
            for mv in [Move::Facing, Move::Trailing] {
                s.vehicle.speed_kmh = v;
                s.vehicle.r#move = mv;
                let mg = MovingGreen::from_stationary(&sg, v / 3.6, mv.sign());
                let input = JobParams::resolve(&s, "t")
                    .and_then(|p| p.simulation_input(&mg, &crossing.heights, "t"))
                    .unwrap();
                let r = simulate(&input).unwrap();
                let peak = RunSummary::from_result(&r);
                assert!(
                    (peak.peak_position_m - xt).abs() < 0.1,
                    "{dip} mrad, {v} km/h, {mv:?}: the largest force, {:.0} N, is at x = {:.3} m",
                    peak.peak_force_n,
                    peak.peak_position_m
                );
                if v == 80.0 {
                    // Away from the dip, from 0.3 m before it to 0.6 m after it in the
                    // direction of travel, within ±10 % of F0: the vertical curves and the
                    // throat excite the wheel little, and the impact's transient has died
                    // down 0.6 m after it.
                    let f0 = r.static_load_n;
                    for (x, f) in r.x_m.iter().zip(&r.force_n) {
                        let ahead = (x - xt) * mv.sign();
                        if !(-0.3..=0.6).contains(&ahead) {
                            assert!(
                                ((f - f0) / f0).abs() < 0.1,
                                "{dip} mrad, {mv:?}: {f:.0} N at x = {x:.3} m"
                            );
                        }
                    }
                }
            }
        }
    }
}
