//! Convergence of the time loop on the FE track in the Green's function duration
//! (truncation tolerance and FFT period) and in the time step (docs/model.md §7).

use railimpact::geometry::crossing::Crossing1d;
use railimpact::green::{GreenSettings, MovingGreen, StationaryGreen};
use railimpact::interaction::{simulate, RunSummary};
use railimpact::pipeline::JobParams;
use railimpact::study::{StudyFile, TrackConfig};
use railimpact::track::TrackModel;
use std::path::Path;

/// A 24 m crossing-panel track, a 1 m section around the transition at +0.3 m.
fn study() -> StudyFile {
    let mut s = StudyFile {
        track: TrackConfig {
            bays: 40,
            tcp_sleeper: 20,
            panel_first_sleeper: 12,
            panel_last_sleeper: 28,
            ..TrackConfig::default()
        },
        ..StudyFile::default()
    };
    s.simulation.section_length_m = 1.0;
    s.simulation.section_center_m = 0.3;
    s.simulation.lead_in_m = 0.3;
    s.vehicle.speed_kmh = 160.0;
    s.crossing.dip_angle_mrad = 12.0;
    s
}

fn peak(s: &StudyFile) -> RunSummary {
    let track = TrackModel::from_config(&s.track, Path::new("."), "t").unwrap();
    let sg =
        StationaryGreen::compute(&track, &GreenSettings::from_simulation(&s.simulation)).unwrap();
    let mg = MovingGreen::from_stationary(&sg, s.vehicle.speed_kmh / 3.6, s.vehicle.r#move.sign());
    let geometry = Crossing1d::from_config(&s.crossing, Path::new("."), "t").unwrap();
    let input = JobParams::resolve(s, "t")
        .and_then(|p| p.simulation_input(&mg, &geometry, "t"))
        .unwrap();
    RunSummary::from_result(&simulate(&input).unwrap())
}

#[test]
fn peak_force_converges_in_the_green_function_duration() {
    let base = study();
    let coarse = peak(&StudyFile {
        simulation: railimpact::study::SimulationConfig {
            green_energy_tolerance: 1e-3,
            ..base.simulation.clone()
        },
        ..base.clone()
    });
    let default = peak(&base);
    let fine = peak(&StudyFile {
        simulation: railimpact::study::SimulationConfig {
            green_energy_tolerance: 1e-5,
            green_duration_s: 0.3,
            ..base.simulation.clone()
        },
        ..base.clone()
    });
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    // Default (1e-4, 0.2 s) against the finer reference: well within 1 %.
    assert!(
        rel(default.peak_force_n, fine.peak_force_n) < 0.01,
        "{} vs {}",
        default.peak_force_n,
        fine.peak_force_n
    );
    // Converging: the coarser truncation is further away than the default.
    assert!(
        rel(coarse.peak_force_n, fine.peak_force_n)
            >= rel(default.peak_force_n, fine.peak_force_n) * 0.999
    );
    assert!(
        default.peak_force_ratio > 1.2,
        "a real impact: ratio {}",
        default.peak_force_ratio
    );
}

#[test]
fn peak_force_converges_in_the_time_step_on_the_fe_track() {
    let base = study();
    let mut half = base.clone();
    half.simulation.time_step_us = 10.0;
    let (a, b) = (peak(&base), peak(&half));
    assert!(
        ((a.peak_force_n - b.peak_force_n) / b.peak_force_n).abs() < 0.01,
        "{} vs {}",
        a.peak_force_n,
        b.peak_force_n
    );
}

#[test]
fn static_start_on_the_fe_track_gives_f0_and_the_static_deflection() {
    // A slow wheel on a level rail: the first step is the static equilibrium, F = F0 and
    // the rail deflection equals the static compliance × F0 (docs/model.md §7).
    let mut s = study();
    s.vehicle.speed_kmh = 5.0;
    s.simulation.section_length_m = 0.2;
    s.simulation.section_center_m = -0.3;
    s.crossing.dip_angle_mrad = 0.0;
    let track = TrackModel::from_config(&s.track, Path::new("."), "t").unwrap();
    let sg =
        StationaryGreen::compute(&track, &GreenSettings::from_simulation(&s.simulation)).unwrap();
    let mg = MovingGreen::from_stationary(&sg, s.vehicle.speed_kmh / 3.6, 1.0);
    let geometry = Crossing1d::from_config(&s.crossing, Path::new("."), "t").unwrap();
    let input = JobParams::resolve(&s, "t")
        .and_then(|p| p.simulation_input(&mg, &geometry, "t"))
        .unwrap();
    let r = simulate(&input).unwrap();
    let f0 = s.vehicle.static_load_kn * 1e3;
    assert!((r.force_n[0] - f0).abs() < 1e-6 * f0, "{}", r.force_n[0]);
    let x0 = r.x_m[0];
    let alpha0 = track.receptance(0.0, x0, x0).unwrap().re;
    // rail_z_m is positive up: the rail sinks by α(0)·F0.
    let z = -r.rail_z_m[0];
    assert!(
        (z - alpha0 * f0).abs() < 0.01 * alpha0 * f0,
        "{z} vs {}",
        alpha0 * f0
    );
    // And stays there on the level rail.
    let last = r.force_n.len() - 1;
    assert!(
        (r.force_n[last] - f0).abs() < 0.002 * f0,
        "{}",
        r.force_n[last]
    );
}
