//! What the jobs of a group share: everything speed- and move-independent, obtained once
//! per group (from the cache or built) before its jobs start.
//!
//! | artefact | needed when | cache kind | depends on |
//! |---|---|---|---|
//! | stationary Green's set | always | `green` | track + Green's settings |
//! | flexible wheel's modes | `wheel = "flexible"` | `wheel` | wheel section + modal settings |
//! | 3-D crossing: surfaces designed for the dip angle, rigid-touch heights at 1 mm, dip estimate | `crossing.kind` generic or measured | `crossing` | `[crossing]`, wheel profile, radius, lateral shift |
//! | NORM contact table F_i(x, δ_i) | `contact = "norm"` (not per step) | `contact` | surfaces + wheel profile + contact settings |
//! | noise stage's speed-independent part ([`crate::noise::NoisePrep`]: track source at the transition, rolling-noise transfer) | always | (in memory, ≈ 0.2 s; the track's responses kept for the run: [`crate::noise::memo`]) | track, wheel, transition, `[noise]` |
//!
//! Groups are jobs whose resolved files agree on everything but the per-job fields (speed,
//! move; the dip angle and 1-D crossing too when the crossing is `profile-1d`, which is
//! built per job in microseconds): [`group_key`]. Several groups may need the same
//! Green's set (a study sweeping the wheel model): the scheduler shares it between live
//! groups through [`GreenShare`], so it is decoded once while any of them runs.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, Weak};

use crate::cache::Cache;
use crate::contact::ContactTable;
use crate::green::StationaryGreen;
use crate::noise::memo::ResponseMemo;
use crate::noise::NoisePrep;
use crate::pipeline::JobCrossing;
use crate::study::ContactModel;
use crate::study::{CrossingKind, Job, LoadedStudy, Move, WheelModel};
use crate::track::TrackModel;
use crate::wheel::FlexibleWheel;

/// The shared artefacts of one group.
pub(crate) struct Artifacts {
    pub green: Arc<StationaryGreen>,
    /// `Some` for `wheel = "flexible"`.
    pub wheel: Option<FlexibleWheel>,
    /// The 3-D crossing (`None` for profile-1d, built per job).
    pub crossing: Option<JobCrossing>,
    /// The NORM contact table (`contact = "norm"`, not per step).
    pub table: Option<Arc<ContactTable>>,
    /// The noise stage of the group's jobs.
    pub noise: NoisePrep,
}

/// The key of a job's group: the hash of its resolved file with the per-job fields
/// neutralised (module docs).
pub(crate) fn group_key(job: &Job) -> String {
    let mut f = job.file.clone();
    f.grid.clear();
    f.study = Default::default();
    f.vehicle.speed_kmh = 0.0;
    f.vehicle.r#move = Move::Facing;
    if f.crossing.kind == CrossingKind::Profile1d {
        f.crossing = Default::default();
    }
    if f.vehicle.wheel == WheelModel::Rigid {
        let d = crate::study::VehicleConfig::default();
        f.vehicle.wheel_geometry = d.wheel_geometry;
        f.vehicle.wheel_outline = d.wheel_outline;
        f.vehicle.wheel_modes_max_hz = d.wheel_modes_max_hz;
        f.vehicle.wheel_mesh_size_m = d.wheel_mesh_size_m;
        f.vehicle.wheel_damping_ratio = d.wheel_damping_ratio;
    }
    let json = serde_json::to_vec(&f).expect("a study serialises to JSON");
    blake3::hash(&json).to_hex().to_string()
}

/// Green's sets alive in some group, by cache key hash.
#[derive(Default)]
pub(crate) struct GreenShare(Mutex<HashMap<String, Weak<StationaryGreen>>>);

impl GreenShare {
    /// The set of `key` if a live group holds it.
    pub fn get(&self, key: &str) -> Option<Arc<StationaryGreen>> {
        let map = self.0.lock().unwrap_or_else(|e| e.into_inner());
        map.get(key).and_then(Weak::upgrade)
    }

    /// Remembers a set obtained for `key`.
    pub fn put(&self, key: &str, sg: &Arc<StationaryGreen>) {
        let mut map = self.0.lock().unwrap_or_else(|e| e.into_inner());
        map.retain(|_, w| w.strong_count() > 0);
        map.insert(key.to_owned(), Arc::downgrade(sg));
    }
}

/// The artefacts of a group other than the Green's set ([`Rest::with`] adds it).
pub(crate) struct Rest {
    wheel: Option<FlexibleWheel>,
    crossing: Option<JobCrossing>,
    table: Option<Arc<ContactTable>>,
    noise: NoisePrep,
}

impl Rest {
    /// The group's artefacts with its Green's set.
    pub fn with(self, green: Arc<StationaryGreen>) -> Artifacts {
        Artifacts {
            green,
            wheel: self.wheel,
            crossing: self.crossing,
            table: self.table,
            noise: self.noise,
        }
    }
}

/// The artefacts of a group other than the Green's set, in order; `report` receives one
/// line per artefact obtained. None of them depends on the Green's set, so the two are
/// obtained at the same time (the scheduler's `obtain`).
pub(crate) fn obtain_rest(
    loaded: &LoadedStudy,
    cache: &Cache,
    job: &Job,
    responses: &ResponseMemo,
    report: &dyn Fn(&str),
) -> crate::Result<Rest> {
    let f = &job.file;
    let origin = loaded.origin();
    let (wheel, modes) = match f.vehicle.wheel {
        WheelModel::Rigid => (None, None),
        WheelModel::Flexible => {
            let (w, modes, outcome) =
                crate::wheel::flexible_from_study(cache, &f.vehicle, &loaded.dir, &origin)?;
            report(&format!(
                "wheel modes {}: {} modes below {} Hz in harmonics 0…{}, FE mass {:.1} kg",
                outcome,
                w.modes.len(),
                modes.max_hz,
                modes.highest_harmonic.saturating_sub(1),
                modes.fe_mass_kg
            ));
            (Some(w), Some(modes))
        }
    };
    let crossing = if f.crossing.kind.is_3d() {
        let (c, outcome) = JobCrossing::load_or_build(cache, f, &loaded.dir, &origin)?;
        let surface = c.surface.as_ref().expect("3-D crossing");
        let how = outcome
            .as_ref()
            .map_or(String::new(), |o| format!(" ({o})"));
        match &c.dip {
            Some(d) => report(&format!(
                "crossing {}{how}: estimated dip angle {:.2} mrad (requested {}), transition at x = {:.3} m, two-contact length {:.1} mm",
                surface.describe(),
                d.estimated_dip_angle_mrad,
                f.crossing.dip_angle_mrad,
                d.transition_x_m,
                d.two_contact_length_m * 1e3
            )),
            None => report(&format!("crossing {}{how}: no dip estimate (no wing-to-nose transition found)", surface.describe())),
        }
        Some(c)
    } else {
        None
    };
    let table = match (&crossing, f.contact.model, f.contact.per_step) {
        (Some(c), ContactModel::Norm, false) => {
            let settings = crate::pipeline::crossing::table_settings(f);
            let surface = c.surface.as_deref().expect("3-D crossing");
            let wheel = c.wheel_profile.as_ref().expect("3-D crossing");
            let (t, outcome) =
                crate::contact::table::load_or_build(cache, surface, wheel, &settings, &origin)?;
            report(&format!(
                "contact table {}: {} positions every {} mm",
                outcome,
                t.positions(),
                settings.spacing_m * 1e3
            ));
            Some(t)
        }
        _ => None,
    };
    let track = TrackModel::from_config(&f.track, &loaded.dir, &origin)?;
    let noise_wheel = crate::noise::job::job_wheel(f, modes.as_deref(), &origin)?;
    let transition_x = crossing
        .as_ref()
        .map_or(f.crossing.transition_x_m, |c| c.transition_x(f));
    let noise = NoisePrep::at_transition(
        f,
        &track,
        &noise_wheel,
        transition_x,
        &loaded.dir,
        &origin,
        responses,
    )?;
    if !noise.radiates() {
        report("noise: the lumped track has no radiation model: contact-force and equivalent-roughness spectra only, no dB(A)");
    }
    Ok(Rest {
        wheel,
        crossing,
        table,
        noise,
    })
}
