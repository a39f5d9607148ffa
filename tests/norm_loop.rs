//! The time loop over the generic 3-D crossing (docs/model.md §5–7): the NORM contact table
//! against NORM solved at every step (peak force within 1 %, docs/model.md §5), and the static
//! start on the 3-D geometry. Lumped track (its Green's function is cheap), a coarse NORM
//! grid (1 mm: both runs use the same one, so the comparison is fair) and a short section
//! around the transition keep it to seconds.

use railimpact::contact::static_solve::PerStepSolver;
use railimpact::contact::ContactTable;
use railimpact::green::{GreenSettings, MovingGreen, StationaryGreen};
use railimpact::interaction::contact_law::NormPerStep;
use railimpact::interaction::{simulate, simulate_with_law, RailForce, RunSummary};
use railimpact::pipeline::crossing::table_settings;
use railimpact::pipeline::JobCrossing;
use railimpact::pipeline::JobParams;
use railimpact::study::{ContactModel, CrossingKind, Move, StudyFile, TrackKind};
use railimpact::track::TrackModel;
use std::path::Path;

fn study() -> StudyFile {
    let mut s = StudyFile::default();
    s.track.kind = TrackKind::Lumped;
    s.crossing.kind = CrossingKind::Generic;
    s.crossing.dip_angle_mrad = 12.0;
    s.contact.model = ContactModel::Norm;
    s.contact.grid_mm = 0.5;
    s.vehicle.speed_kmh = 120.0;
    s.simulation.section_center_m = 0.25;
    s.simulation.section_length_m = 0.3;
    s
}

#[test]
fn table_and_per_step_norm_agree_and_the_start_is_static() {
    let s = study();
    let track = TrackModel::from_config(&s.track, Path::new("."), "t").unwrap();
    let sg =
        StationaryGreen::compute(&track, &GreenSettings::from_simulation(&s.simulation)).unwrap();
    let crossing = JobCrossing::from_study(&s, Path::new("."), "t").unwrap();
    let dip = crossing.dip.unwrap();
    assert!((dip.estimated_dip_angle_mrad - 12.0).abs() < 0.5, "{dip:?}");
    let surface = crossing.surface.as_deref().unwrap();
    let wheel = crossing.wheel_profile.as_ref().unwrap();
    let settings = table_settings(&s);
    let table = ContactTable::build(surface, wheel, &settings, "t").unwrap();

    let mut results = Vec::new();
    for mv in [Move::Facing, Move::Trailing] {
        let mut f = s.clone();
        f.vehicle.r#move = mv;
        let mg = MovingGreen::from_stationary(&sg, f.vehicle.speed_kmh / 3.6, mv.sign());
        let mut input = JobParams::resolve(&f, "t")
            .and_then(|p| p.simulation_input(&mg, &crossing.heights, "t"))
            .unwrap();
        let hertz = simulate(&input).unwrap();
        input.rails = Some(&table as &dyn RailForce);
        let tab = simulate(&input).unwrap();
        let solver = PerStepSolver::new(surface, wheel, &settings, "t").unwrap();
        let mut law = NormPerStep { solver, solves: 0 };
        let per = simulate_with_law(&input, &mut law).unwrap();
        let (pt, pp) = (
            RunSummary::from_result(&tab).peak_force_n,
            RunSummary::from_result(&per).peak_force_n,
        );
        assert!(
            (pt - pp).abs() < 0.01 * pp,
            "{mv:?}: table peak {pt} N vs per-step {pp} N"
        );
        // Both start in static equilibrium under F0 on the 3-D geometry.
        for r in [&hertz, &tab, &per] {
            assert!(
                (r.force_n[0] / 1e5 - 1.0).abs() < 1e-6,
                "F(0) = {}",
                r.force_n[0]
            );
        }
        // The crossing excites the wheel with either contact model …
        let ph = RunSummary::from_result(&hertz).peak_force_n;
        assert!(ph > 1.2e5 && pt > 1.2e5, "peaks {ph}, {pt}");
        // … and both rails carry load somewhere in the section.
        assert!(tab.force_wing_n.iter().any(|&f| f > 1e3));
        assert!(tab.force_nose_n.iter().any(|&f| f > 1e3));
        results.push((pt, ph));
    }
    eprintln!("peaks (table, hertz) facing/trailing: {results:?}");
}

#[test]
fn the_cached_crossing_equals_the_computed_one() {
    use railimpact::cache::{Cache, Outcome};
    let mut s = study();
    s.crossing.dip_angle_mrad = 18.0;
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::open(dir.path()).unwrap();
    let direct = JobCrossing::from_study(&s, Path::new("."), "t").unwrap();
    let (first, o1) = JobCrossing::load_or_build(&cache, &s, Path::new("."), "t").unwrap();
    let (second, o2) = JobCrossing::load_or_build(&cache, &s, Path::new("."), "t").unwrap();
    assert_eq!(o1, Some(Outcome::Built));
    assert_eq!(o2, Some(Outcome::Hit));
    for c in [&first, &second] {
        assert_eq!(c.heights, direct.heights);
        assert_eq!(c.design, direct.design);
        let (a, b) = (c.dip.unwrap(), direct.dip.unwrap());
        assert_eq!(a.estimated_dip_angle_mrad, b.estimated_dip_angle_mrad);
        assert_eq!(a.transition_x_m, b.transition_x_m);
        // The rebuilt surface is the tuned one (same contact-table key).
        assert_eq!(
            c.surface.as_ref().unwrap().cache_inputs(),
            direct.surface.as_ref().unwrap().cache_inputs()
        );
    }
    // Another dip angle is another entry.
    s.crossing.dip_angle_mrad = 6.0;
    let (_, o3) = JobCrossing::load_or_build(&cache, &s, Path::new("."), "t").unwrap();
    assert_eq!(o3, Some(Outcome::Built));
}
