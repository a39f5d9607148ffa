//! A job's parameters in SI, resolved once from its study file (docs/architecture.md,
//! "Folders"): the typed structs each stage takes, built here and nowhere else for a job.
//!
//! | stage | struct | from |
//! |---|---|---|
//! | wheel | [`RigidWheel`] (m_w, k_ps, c_ps) | `vehicle.unsprung_mass_kg`, `primary_stiffness_mn_per_m`, `primary_damping_kns_per_m` |
//! | contact | [`HertzContact`] (C_H, F0) and k_H | `vehicle.static_load_kn`, `contact.hertz_stiffness_kn_per_mm` |
//! | interaction | [`Motion`] (V, move, section, Δt) | `vehicle.speed_kmh`, `move`, `simulation.section_*`, `time_step_us` |
//!
//! Errors name the study file and the field when they are made.

use crate::contact::HertzContact;
use crate::geometry::crossing::RailHeights;
use crate::green::{MovingGreen, StationaryGreen};
use crate::interaction::{Motion, SimulationInput};
use crate::study::StudyFile;
use crate::wheel::RigidWheel;
use crate::Result;

/// One job's SI parameters (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JobParams {
    pub wheel: RigidWheel,
    pub contact: HertzContact,
    /// The linearised contact stiffness k_H (N/m) the noise stage uses, as given.
    pub hertz_stiffness_n_per_m: f64,
    pub motion: Motion,
}

impl JobParams {
    /// The parameters of a resolved job (every grid value applied); `file` names the study
    /// file in errors.
    pub fn resolve(f: &StudyFile, file: &str) -> Result<Self> {
        Ok(Self {
            wheel: RigidWheel::from_config(&f.vehicle),
            contact: HertzContact::from_config(&f.vehicle, &f.contact, file)?,
            hertz_stiffness_n_per_m: f.contact.hertz_stiffness_kn_per_mm * 1e6,
            motion: Motion::from_config(&f.vehicle, &f.simulation),
        })
    }

    /// The moving Green's function of this job's speed and direction.
    pub fn moving_green(&self, sg: &StationaryGreen) -> MovingGreen {
        MovingGreen::from_stationary(sg, self.motion.speed_m_per_s, self.motion.r#move.sign())
    }

    /// The time loop's input over `heights` with the rigid wheel and the Hertz contact
    /// ([`SimulationInput::new`], which checks that `green` belongs to this run).
    pub fn simulation_input<'a>(
        &self,
        green: &'a MovingGreen,
        heights: &'a dyn RailHeights,
        file: &str,
    ) -> Result<SimulationInput<'a>> {
        SimulationInput::new(green, heights, self.wheel, self.contact, &self.motion, file)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::Move;

    #[test]
    fn the_study_units_become_si_once() {
        let mut f = StudyFile::default();
        f.vehicle.speed_kmh = 90.0;
        f.vehicle.r#move = Move::Trailing;
        f.vehicle.static_load_kn = 100.0;
        f.contact.hertz_stiffness_kn_per_mm = 1440.0;
        f.simulation.time_step_us = 25.0;
        let p = JobParams::resolve(&f, "s.toml").unwrap();
        assert_eq!(p.motion.speed_m_per_s, 25.0);
        assert!((p.motion.dt_s / 25e-6 - 1.0).abs() < 1e-15);
        // Trailing runs towards −x over the section.
        assert!(p.motion.x_end_m < p.motion.x_start_m);
        assert_eq!(p.contact.static_load, 1e5);
        assert!((p.contact.linear_stiffness() / 1.44e9 - 1.0).abs() < 1e-12);
        assert_eq!(
            p.wheel.stiffness,
            f.vehicle.primary_stiffness_mn_per_m * 1e6
        );
    }

    #[test]
    fn bad_values_name_the_study_file_and_field() {
        let mut f = StudyFile::default();
        f.contact.hertz_stiffness_kn_per_mm = -1.0;
        let e = JobParams::resolve(&f, "s.toml").unwrap_err().to_string();
        assert!(
            e.starts_with("s.toml: contact.hertz_stiffness_kn_per_mm"),
            "{e}"
        );
    }

    #[test]
    fn a_moving_green_of_another_speed_or_direction_is_refused() {
        let mut f = StudyFile::default();
        f.simulation.time_step_us = 20.0;
        let p = JobParams::resolve(&f, "s.toml").unwrap();
        let heights = crate::geometry::crossing::Crossing1d {
            x: vec![-1.0, 1.0],
            z: [vec![Some(0.0); 2], vec![None; 2]],
        };
        let sampled = |speed_m_per_s: f64, sign: f64| MovingGreen {
            dt: 20e-6,
            n_lags: 1,
            x0: -5.0,
            dx: 10.0,
            n_rows: 2,
            rows: vec![1e-9; 2],
            sampled_for: Some(crate::green::Sampling {
                speed_m_per_s,
                sign,
            }),
        };
        let v = p.motion.speed_m_per_s;
        let sign = p.motion.r#move.sign();
        assert!(p
            .simulation_input(&sampled(v, sign), &heights, "s.toml")
            .is_ok());
        for g in [sampled(v * 1.01, sign), sampled(v, -sign)] {
            let e = p
                .simulation_input(&g, &heights, "s.toml")
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("s.toml: vehicle.speed_kmh: the moving Green's"),
                "{e}"
            );
        }
        // A literal input that bypasses the constructor is refused by the loop itself.
        let (own, g) = (sampled(v, sign), sampled(v * 2.0, sign));
        let mut input = p.simulation_input(&own, &heights, "s.toml").unwrap();
        input.green = &g;
        assert!(crate::interaction::simulate(&input).is_err());
    }
}
