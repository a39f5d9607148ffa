//! The noise stage of one job (docs/model.md §8–9): what the engine runs after the time loop, and
//! the library side of `railimpact noise rolling`.
//!
//! **Once per group** ([`NoisePrep`]): everything that does not depend on the job's speed or
//! force record. A group shares the track (`[track]`), the impact position, the wheel
//! (`[vehicle]`: model, mass, suspension, modes), the linearised Hertz stiffness
//! (`contact.hertz_stiffness_kn_per_mm`), the time step (`simulation.time_step_us`) and
//! `[noise]`; jobs differing only in speed, dip angle or move share one prep.
//! - the track at the impact position x_t as a source ([`TrackSource`]): point receptance
//!   α_R, rail and sleeper power per mean-square force, decay rate, on
//!   `noise.track_points_per_band` FE solves per band. x_t is `crossing.transition_x_m`
//!   ([`NoisePrep::new`]) or given ([`NoisePrep::at_transition`]: e.g. the transition of a
//!   table or 3-D geometry). The impacted rail is the job's own track (crossing panel);
//! - rolling noise on the *nominal* track (the same `[track]` with `crossing_panel = false`
//!   and no section table: uniform 60E1, nominal sleepers), the energy mean of the band-mean
//!   transfers ([`RollingTransfer::average`]) at three contact positions in the middle bay
//!   of the model: above a sleeper, a quarter and half a bay on (the rail nodes nearest);
//! - the roughness spectrum (`noise.roughness`, ISO 3095 or a CSV relative to the study
//!   folder; every error names the study file and `noise.roughness`) and the SI setup;
//! - the per-bin factors of the impact chain on the job's FFT grid (N = 2 s/Δt bins of
//!   Δf = 0.5 Hz over the bands' outer edges), tabulated once:
//!   $a_k = \alpha_R(\omega_k) + \alpha_W(\omega_k)$ and, FE only, the pressure gains
//!   $g_{x,k} = \sqrt{C\,K_x(f_k)}$ with $C = \rho_0c_0Q/(4\pi)$,
//!   $K_R = (W_R/\overline{F^2})\,g(d,\Delta)$, $K_S = (W_S/\overline{F^2})\,g(d,\Delta)$,
//!   $K_W = (W_W/\overline{F^2})/d_W^2$: exactly the factors of [`impact_noise`], which a test
//!   checks the tabulated path against (to 1e-9 dB). A record whose grid differs (longer
//!   than 2 s, another Δt) goes through [`impact_noise`] itself.
//!
//! **Per job** ([`NoisePrep::job_noise`]: [`NoisePrep::impact_of_spectrum`],
//! [`NoisePrep::rolling`] and the pass-by's source from one force spectrum; or
//! [`NoisePrep::impact`] from the record): the force record of the time
//! loop, $F_d = F - F_0$, least-squares detrended, steep Tukey (α = 0.1), zero padded to
//! 2 s (or left at its own length if longer), FFT → $F_k$; equivalent roughness
//! $r_k = F_k\,(a_k + 1/k_H)$ (= $F_k/H_{rF}$); pressure parts $p_{x,k} = g_{x,k}F_k$; band
//! levels over the 0.125 s window, $L = 10\lg(E_b/(T x_0^2))$, re 1 N, 1 µm and 20 µPa, the
//! A-weighting per band at the exact centre. Rolling noise at the job's speed is the
//! precomputed transfer times the contact-filtered roughness at λ = V/f
//! ([`rolling_noise_from_transfer`]).
//!
//! **Lumped track** (`track.kind = "lumped"`): a mass–spring–damper has a point receptance
//! but no rail along the track and no sleepers, so nothing radiates and there is no decay
//! rate. The contact force and the equivalent roughness are defined (α_R of the lumped
//! track) and computed by [`NoisePrep::excitation`]; [`NoisePrep::impact`] and
//! [`NoisePrep::rolling`] return an input error naming `track.kind`
//! ([`NoisePrep::radiates`] tells the engine beforehand, so it can leave the noise columns
//! null and store [`excitation_rows`] only).
//!
//! The rows of `spectra.parquet` and the rolling-noise table are built in
//! [`super::rows`].

use super::impact::{impact_noise, ImpactInputs, ImpactNoise};
use super::iso3095::RoughnessSpectrum;
use super::memo::ResponseMemo;
use super::propagation::P_REF;
use super::rolling::{rolling_noise_from_transfer, RollingNoise, RollingTransfer};
use super::roughness::{dynamic_force_spectrum, equivalent_roughness, roughness_band_levels_db};
use super::setup::NoiseSetup;
use super::sources::TrackSource;
use super::wheel_modes::WheelDynamics;
use crate::interaction::SimulationResult;
use crate::spectral::{
    a_weighting_db, band_energies, level_db, total_level_db, Preparation, Spectrum,
};
use crate::study::{StudyFile, WheelModel};
use crate::track::{FeTrack, LumpedTrack, SectionShape, TrackModel};
use crate::wheel::RigidWheel;
use crate::{Error, Result};
use num_complex::Complex64 as C64;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::path::Path;

/// The force record is zero padded to this duration (s): Δf = 0.5 Hz (docs/model.md §8).
pub const RECORD_PADDED_S: f64 = 2.0;

/// The impacted rail as the noise stage sees it.
#[derive(Debug, Clone)]
enum Rail {
    Fe(TrackSource),
    Lumped(LumpedTrack),
}

impl Rail {
    fn receptance(&self, omega: f64) -> C64 {
        match self {
            Rail::Fe(s) => s.receptance(omega),
            Rail::Lumped(l) => l.receptance(omega),
        }
    }
}

/// The impact chain's per-bin factors on one FFT grid (see the module doc).
#[derive(Debug, Clone)]
struct ImpactKernel {
    dt: f64,
    n: usize,
    /// First bin of the range; `alpha[i]` belongs to bin `first + i`.
    first: usize,
    /// α_R + α_W (m/N).
    alpha: Vec<C64>,
    /// $\sqrt{C K_x}$ for rail, sleepers, wheel (Pa/N); FE only.
    gains: Option<Vec<[f64; 3]>>,
}

impl ImpactKernel {
    fn build(rail: &Rail, wheel: &WheelDynamics, setup: &NoiseSetup, dt: f64, n: usize) -> Self {
        let grid = Spectrum {
            dt,
            n,
            values: vec![C64::new(0.0, 0.0); n / 2 + 1],
        };
        let range = band_range(setup);
        let inside = |k: usize| {
            let (lo, hi) = grid.bin_interval_hz(k);
            k != 0 && hi >= range.0 && lo <= range.1
        };
        let bins: Vec<usize> = (0..grid.values.len()).filter(|&k| inside(k)).collect();
        let first = bins.first().copied().unwrap_or(0);
        let alpha = bins
            .par_iter()
            .map(|&k| {
                let w = grid.omega(k);
                rail.receptance(w) + wheel.receptance(w)
            })
            .collect();
        let gains = match rail {
            Rail::Lumped(_) => None,
            Rail::Fe(source) => {
                let c = setup.rho_c() * setup.ground_factor / (4.0 * PI);
                let d_wheel = setup.distance_from(setup.half_gauge, setup.wheel.radius);
                Some(
                    bins.par_iter()
                        .map(|&k| {
                            let omega = grid.omega(k);
                            let t = source.at(omega / (2.0 * PI));
                            let wheel_k = wheel.power_per_force2(omega, setup.rho, setup.c)
                                / (d_wheel * d_wheel);
                            [t.rail * t.line_factor, t.sleeper * t.line_factor, wheel_k]
                                .map(|kf| (c * kf).sqrt())
                        })
                        .collect(),
                )
            }
        };
        Self {
            dt,
            n,
            first,
            alpha,
            gains,
        }
    }

    fn matches(&self, s: &Spectrum) -> bool {
        s.n == self.n && (s.dt - self.dt).abs() <= 1e-12 * self.dt
    }

    /// r_k = F_k (a_k + 1/k_H) on the range, zero elsewhere.
    fn roughness(&self, force: &Spectrum, k_hertz: f64) -> Result<Spectrum> {
        let mut values = vec![C64::new(0.0, 0.0); force.values.len()];
        let inv = 1.0 / k_hertz;
        for (i, a) in self.alpha.iter().enumerate() {
            let k = self.first + i;
            let v = force.values[k] * (a + inv);
            if !(v.re.is_finite() && v.im.is_finite()) {
                return Err(Error::Numerical(format!(
                    "equivalent roughness: not finite at {} Hz",
                    force.frequency_hz(k)
                )));
            }
            values[k] = v;
        }
        Ok(Spectrum {
            dt: force.dt,
            n: force.n,
            values,
        })
    }

    /// The pressure spectra of rail, sleepers and wheel, $p_{x,k} = g_{x,k} F_k$.
    fn pressure_parts(&self, force: &Spectrum) -> Option<[Spectrum; 3]> {
        let gains = self.gains.as_ref()?;
        let zero = C64::new(0.0, 0.0);
        let mut parts = [0, 1, 2].map(|_| vec![zero; force.values.len()]);
        for (i, g) in gains.iter().enumerate() {
            let k = self.first + i;
            for (part, gx) in parts.iter_mut().zip(g) {
                part[k] = force.values[k] * *gx;
            }
        }
        Some(parts.map(|values| Spectrum {
            dt: force.dt,
            n: force.n,
            values,
        }))
    }
}

/// The outer edges of the setup's bands (Hz).
fn band_range(setup: &NoiseSetup) -> (f64, f64) {
    (
        setup.bands.first().map_or(0.0, |b| b.lower_hz()),
        setup.bands.last().map_or(0.0, |b| b.upper_hz()),
    )
}

/// Contact force and equivalent roughness of one record: what is defined on any track.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpactExcitation {
    /// Nominal band centres (Hz).
    pub band_hz: Vec<f64>,
    /// Contact force (dB re 1 N) over the averaging window.
    pub force_db: Vec<f64>,
    /// Equivalent roughness (dB re 1 µm) over the averaging window.
    pub roughness_db: Vec<f64>,
}

/// The noise of one job on a radiating track ([`NoisePrep::job_noise`]).
#[derive(Debug, Clone)]
pub struct JobNoise {
    pub impact: ImpactNoise,
    pub rolling: RollingNoise,
    /// What the job's pass-by is built from.
    pub source: super::passby::PassBySource,
}

/// Everything speed independent of the noise stage for a group of jobs (module doc).
#[derive(Debug, Clone)]
pub struct NoisePrep {
    pub setup: NoiseSetup,
    /// Combined roughness for rolling noise.
    pub roughness: RoughnessSpectrum,
    pub wheel: WheelDynamics,
    /// Impact position x_t (m from the TCP).
    pub transition_x_m: f64,
    /// k_H of the rolling transfer (N/m).
    pub hertz_stiffness_n_per_m: f64,
    /// Rolling transfer on the nominal track (FE only).
    pub rolling_transfer: Option<RollingTransfer>,
    rail: Rail,
    kernel: ImpactKernel,
    origin: String,
}

/// The wheel of a job for the noise stage: `vehicle.wheel = "rigid"` is
/// [`WheelDynamics::rigid`]; `"flexible"` needs the modal model (`crate::wheel::load_or_build`)
/// and uses `vehicle.wheel_damping_ratio`. Radiation geometry from `[noise]`.
pub fn job_wheel(
    study: &StudyFile,
    modes: Option<&crate::wheel::WheelModes>,
    origin: &str,
) -> Result<WheelDynamics> {
    let geometry = study.noise.setup(origin)?.wheel;
    let rigid = RigidWheel::from_config(&study.vehicle);
    match (study.vehicle.wheel, modes) {
        (WheelModel::Rigid, _) => Ok(WheelDynamics::rigid(rigid, geometry)),
        (WheelModel::Flexible, Some(m)) => {
            WheelDynamics::from_modes(rigid, m, study.vehicle.wheel_damping_ratio, geometry)
                .map_err(|e| e.in_file(origin))
        }
        (WheelModel::Flexible, None) => Err(Error::input(
            origin,
            "vehicle.wheel",
            "the flexible wheel's noise needs its modal model",
        )),
    }
}

impl NoisePrep {
    /// The prep of a group, impact at `crossing.transition_x_m`. `track` is the group's
    /// track model (`TrackModel::from_config(&study.track, ..)`), `wheel` the group's wheel
    /// ([`job_wheel`]); `study_dir` resolves `noise.roughness`, `origin` names the study file.
    pub fn new(
        study: &StudyFile,
        track: &TrackModel,
        wheel: &WheelDynamics,
        study_dir: &Path,
        origin: &str,
    ) -> Result<Self> {
        Self::at_transition(
            study,
            track,
            wheel,
            study.crossing.transition_x_m,
            study_dir,
            origin,
            &ResponseMemo::default(),
        )
    }

    /// As [`Self::new`] with the impact position x_t (m from the TCP) given, the track's
    /// responses taken from (or added to) `memo`, which a run shares between its groups
    /// ([`super::memo`]).
    pub fn at_transition(
        study: &StudyFile,
        track: &TrackModel,
        wheel: &WheelDynamics,
        transition_x_m: f64,
        study_dir: &Path,
        origin: &str,
        memo: &ResponseMemo,
    ) -> Result<Self> {
        let setup = study.noise.setup(origin)?;
        let roughness = study
            .noise
            .roughness_spectrum(study_dir, origin)
            .map_err(|e| match e {
                Error::Input {
                    file,
                    field,
                    reason,
                } if file != origin => Error::input(
                    origin,
                    "noise.roughness",
                    format!("{file}: {field}: {reason}"),
                ),
                e => e,
            })?;
        let k_hertz = study.contact.hertz_stiffness_kn_per_mm * 1e6;
        check_hertz(k_hertz, origin)?;
        let dt = study.simulation.time_step_us * 1e-6;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::input(
                origin,
                "simulation.time_step_us",
                format!("must be positive, found {}", study.simulation.time_step_us),
            ));
        }
        let (rail, rolling_transfer) = match track {
            TrackModel::Lumped(l) => (Rail::Lumped(*l), None),
            TrackModel::Fe(fe) => {
                let (lo, hi) = (fe.nodes_x[1], fe.nodes_x[fe.nodes_x.len() - 2]);
                if !(transition_x_m >= lo && transition_x_m <= hi) {
                    return Err(Error::input(
                        origin,
                        "crossing.transition_x_m",
                        format!(
                            "the impact position {transition_x_m} m is outside the track's free rail [{lo}, {hi}] m"
                        ),
                    ));
                }
                let (source, transfer) =
                    fe_sources(study, fe, transition_x_m, wheel, k_hertz, &setup, memo)?;
                (Rail::Fe(source), Some(transfer))
            }
        };
        let n = crate::spectral::prepare::padded_len(RECORD_PADDED_S, dt);
        let kernel = ImpactKernel::build(&rail, wheel, &setup, dt, n);
        Ok(Self {
            setup,
            roughness,
            wheel: wheel.clone(),
            transition_x_m,
            hertz_stiffness_n_per_m: k_hertz,
            rolling_transfer,
            rail,
            kernel,
            origin: origin.to_owned(),
        })
    }

    /// Whether the track radiates (FE track): impact and rolling noise are available.
    pub fn radiates(&self) -> bool {
        matches!(self.rail, Rail::Fe(_))
    }

    /// The impacted track as a source (FE only).
    pub fn track_source(&self) -> Option<&TrackSource> {
        match &self.rail {
            Rail::Fe(s) => Some(s),
            Rail::Lumped(_) => None,
        }
    }

    /// Rail point receptance α_R at the impact position (m/N) at ω (rad/s), as the noise
    /// stage uses it (FE: interpolated on the track source's grid).
    pub fn rail_receptance(&self, omega: f64) -> C64 {
        self.rail.receptance(omega)
    }

    fn not_radiating(&self) -> Error {
        Error::input(
            &self.origin,
            "track.kind",
            "noise radiation needs track.kind = \"fe\": the lumped track has a point receptance \
             (contact force and equivalent roughness are computed) but no rail or sleepers to radiate",
        )
    }

    /// Spectrum of the dynamic force of a record (docs/model.md §8 preparation).
    pub fn force_spectrum(&self, result: &SimulationResult) -> Result<Spectrum> {
        let n = result.force_n.len();
        let dt = result.dt_s;
        if n == 0 || !(dt.is_finite() && dt > 0.0) {
            return Err(Error::Numerical(format!(
                "noise: a force record of {n} samples at dt = {dt} s"
            )));
        }
        let prep = Preparation {
            padded_duration_s: Some(RECORD_PADDED_S.max(n as f64 * dt)),
            ..Preparation::default()
        };
        dynamic_force_spectrum(&result.force_n, dt, result.static_load_n, &prep)
    }

    /// Contact force and equivalent roughness of a job's record (any track).
    pub fn excitation(
        &self,
        result: &SimulationResult,
        hertz_stiffness_n_per_m: f64,
    ) -> Result<ImpactExcitation> {
        check_hertz(hertz_stiffness_n_per_m, &self.origin)?;
        let force = self.force_spectrum(result)?;
        let r = self.roughness_of(&force, hertz_stiffness_n_per_m)?;
        Ok(self.excitation_levels(&force, &r))
    }

    fn roughness_of(&self, force: &Spectrum, k_hertz: f64) -> Result<Spectrum> {
        if self.kernel.matches(force) {
            self.kernel.roughness(force, k_hertz)
        } else {
            equivalent_roughness(
                force,
                band_range(&self.setup),
                k_hertz,
                |w| self.rail.receptance(w),
                |w| self.wheel.receptance(w),
            )
        }
    }

    fn excitation_levels(&self, force: &Spectrum, r: &Spectrum) -> ImpactExcitation {
        let s = &self.setup;
        ImpactExcitation {
            band_hz: s.bands.iter().map(|b| b.nominal_hz()).collect(),
            force_db: band_energies(force, &s.bands)
                .into_iter()
                .map(|e| level_db(e, s.window, 1.0))
                .collect(),
            roughness_db: roughness_band_levels_db(r, &s.bands, s.window),
        }
    }

    /// Impact noise of a job's record (FE track). `hertz_stiffness_n_per_m`: the job's
    /// linearised k_H (`contact.hertz_stiffness_kn_per_mm` × 10⁶).
    pub fn impact(
        &self,
        result: &SimulationResult,
        hertz_stiffness_n_per_m: f64,
    ) -> Result<ImpactNoise> {
        let force = self.radiating_force_spectrum(result, hertz_stiffness_n_per_m)?;
        self.impact_of_spectrum(&force, hertz_stiffness_n_per_m)
    }

    /// The record's force spectrum, once k_H is checked and the track is known to radiate
    /// (what [`Self::impact`] and [`Self::job_noise`] begin with).
    fn radiating_force_spectrum(
        &self,
        result: &SimulationResult,
        hertz_stiffness_n_per_m: f64,
    ) -> Result<Spectrum> {
        check_hertz(hertz_stiffness_n_per_m, &self.origin)?;
        if !self.radiates() {
            return Err(self.not_radiating());
        }
        self.force_spectrum(result)
    }

    /// As [`Self::impact`] from the record's force spectrum ([`Self::force_spectrum`]),
    /// so that a job computes it once for the impact noise and the pass-by's envelopes.
    pub fn impact_of_spectrum(
        &self,
        force: &Spectrum,
        hertz_stiffness_n_per_m: f64,
    ) -> Result<ImpactNoise> {
        check_hertz(hertz_stiffness_n_per_m, &self.origin)?;
        let Rail::Fe(source) = &self.rail else {
            return Err(self.not_radiating());
        };
        if !self.kernel.matches(force) {
            return impact_noise(&ImpactInputs {
                force,
                alpha_rail: &|w| source.receptance(w),
                track: source,
                wheel: &self.wheel,
                hertz_stiffness: hertz_stiffness_n_per_m,
                setup: &self.setup,
            });
        }
        let r = self.kernel.roughness(force, hertz_stiffness_n_per_m)?;
        let ex = self.excitation_levels(force, &r);
        let parts = self
            .kernel
            .pressure_parts(force)
            .expect("the FE kernel has gains");
        let energies = parts.map(|p| band_energies(&p, &self.setup.bands));
        let lv = |e: f64| level_db(e, self.setup.window, P_REF);
        let mut out = ImpactNoise {
            band_hz: ex.band_hz,
            force_db: ex.force_db,
            roughness_db: ex.roughness_db,
            rail_db: energies[0].iter().map(|e| lv(*e)).collect(),
            sleeper_db: energies[1].iter().map(|e| lv(*e)).collect(),
            wheel_db: energies[2].iter().map(|e| lv(*e)).collect(),
            pressure_db: Vec::new(),
            pressure_a_db: Vec::new(),
            overall_dba: 0.0,
        };
        for (i, b) in self.setup.bands.iter().enumerate() {
            let total = lv(energies[0][i] + energies[1][i] + energies[2][i]);
            out.pressure_db.push(total);
            out.pressure_a_db
                .push(total + a_weighting_db(b.centre_hz()));
        }
        out.overall_dba = total_level_db(&out.pressure_a_db);
        Ok(out)
    }

    /// The noise of a job's record on a radiating (FE) track: the force spectrum once,
    /// the impact noise from it, the rolling noise at `speed_m_s` (m/s) and the pass-by's
    /// source (the band envelopes from the same spectrum). What the engine runs per job.
    pub fn job_noise(
        &self,
        result: &SimulationResult,
        hertz_stiffness_n_per_m: f64,
        speed_m_s: f64,
    ) -> Result<JobNoise> {
        let force = self.radiating_force_spectrum(result, hertz_stiffness_n_per_m)?;
        let impact = self.impact_of_spectrum(&force, hertz_stiffness_n_per_m)?;
        let rolling = self.rolling(speed_m_s)?;
        let source = super::passby::source_of_spectrum(self, &force, result, &impact, &rolling)?;
        Ok(JobNoise {
            impact,
            rolling,
            source,
        })
    }

    /// Rolling noise on the nominal track at speed V (m/s) (FE track).
    pub fn rolling(&self, speed_m_s: f64) -> Result<RollingNoise> {
        let Some(t) = &self.rolling_transfer else {
            return Err(self.not_radiating());
        };
        rolling_noise_from_transfer(t, speed_m_s, &self.roughness, &self.setup)
            .map_err(|e| e.in_file(&self.origin))
    }
}

fn check_hertz(k: f64, origin: &str) -> Result<()> {
    if k.is_finite() && k > 0.0 {
        Ok(())
    } else {
        Err(Error::input(
            origin,
            "contact.hertz_stiffness_kn_per_mm",
            format!("must be positive, found {} kN/mm", k * 1e-6),
        ))
    }
}

/// The impact source at x_t on the job's track and the rolling transfer on the nominal
/// track; the four track responses in parallel.
fn fe_sources(
    study: &StudyFile,
    fe: &FeTrack,
    x_t: f64,
    wheel: &WheelDynamics,
    k_hertz: f64,
    setup: &NoiseSetup,
    memo: &ResponseMemo,
) -> Result<(TrackSource, RollingTransfer)> {
    let cfg = &study.track;
    let built;
    let nominal: &FeTrack = if !cfg.crossing_panel && cfg.section_table.is_none() {
        fe
    } else {
        let nominal_cfg = crate::study::TrackConfig {
            crossing_panel: false,
            section_table: None,
            ..cfg.clone()
        };
        built = FeTrack::build(&nominal_cfg, &SectionShape::uniform())?;
        &built
    };
    let sleeper = &nominal.supports[nominal.supports.len() / 2];
    let l = nominal.spacing;
    let (fe_print, nominal_print) = (fe.fingerprint(), nominal.fingerprint());
    let jobs: Vec<(&FeTrack, &str, f64)> = vec![
        (fe, &fe_print, x_t),
        (nominal, &nominal_print, sleeper.x),
        (nominal, &nominal_print, sleeper.x + 0.25 * l),
        (nominal, &nominal_print, sleeper.x + 0.5 * l),
    ];
    let sources = jobs
        .par_iter()
        .map(|(t, print, x)| {
            memo.for_bands(t, print, *x, &setup.bands, setup.track_points_per_band)
                .map(|r| TrackSource::new(&r, setup))
        })
        .collect::<Result<Vec<_>>>()?;
    let transfers: Vec<RollingTransfer> = sources[1..]
        .par_iter()
        .map(|s| RollingTransfer::compute(s, wheel, k_hertz, setup))
        .collect();
    let transfer = RollingTransfer::average(&transfers)
        .ok_or_else(|| Error::Numerical("rolling transfer: no positions".into()))?;
    let impact = sources.into_iter().next().expect("four sources");
    Ok((impact, transfer))
}
