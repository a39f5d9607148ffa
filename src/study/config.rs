//! The study file's tables as typed configuration, every field defaulting to the
//! reference case of `docs/model.md` §10 (Torstensson et al., JSV 2019).
//!
//! Units are part of every field name (`speed_kmh`, `pad_stiffness_kn_per_mm`); each
//! stage converts them to SI once, where it reads its table (`TrackModel::from_config`,
//! `GreenSettings::from_simulation`, `SimulationInput::from_study`), so that the physics
//! only ever sees SI values.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A whole study file: `[study]`, `[grid]` and the model tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields, default)]
pub struct StudyFile {
    pub study: StudyMeta,
    /// The Cartesian product of these lists is the set of jobs. Keys are dotted paths into
    /// the tables below (`"track.pad_stiffness_kn_per_mm"`) or the shorthands `speed_kmh`,
    /// `dip_angle_mrad`, `move`, `wheel`, `contact` (= `contact.model`).
    #[schemars(schema_with = "crate::study::schema::grid_schema")]
    pub grid: std::collections::BTreeMap<String, toml::Value>,
    pub vehicle: VehicleConfig,
    pub track: TrackConfig,
    pub crossing: CrossingConfig,
    pub contact: ContactConfig,
    pub simulation: SimulationConfig,
    pub noise: super::noise::NoiseConfig,
    /// The passing train of the pass-by noise (`train.rs`). Not serialised when default,
    /// so the default train leaves every job id as it was.
    #[serde(skip_serializing_if = "super::train::TrainConfig::is_default")]
    pub train: super::train::TrainConfig,
}

/// `[study]`: naming and the single-job values of the grid shorthands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct StudyMeta {
    /// Names the results folder `results/<name>`.
    pub name: String,
    /// Free text, copied to the manifest.
    pub description: String,
}

impl Default for StudyMeta {
    fn default() -> Self {
        Self {
            name: "study".into(),
            description: String::new(),
        }
    }
}

/// Direction of travel through the crossing (docs/model.md §0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Move {
    /// Towards +x: wing rail first, then the crossing nose.
    Facing,
    /// Towards −x: crossing nose first, then the wing rail.
    Trailing,
}

impl Move {
    pub fn as_str(self) -> &'static str {
        match self {
            Move::Facing => "facing",
            Move::Trailing => "trailing",
        }
    }
    /// +1 for facing, −1 for trailing.
    pub fn sign(self) -> f64 {
        match self {
            Move::Facing => 1.0,
            Move::Trailing => -1.0,
        }
    }
}

/// Wheel model (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum WheelModel {
    /// The unsprung mass as one rigid body in the primary suspension.
    Rigid,
    /// The same mass and suspension plus the wheel's elastic modes (axisymmetric finite
    /// elements, modal synthesis; `crate::wheel`).
    Flexible,
}

impl WheelModel {
    pub fn as_str(self) -> &'static str {
        match self {
            WheelModel::Rigid => "rigid",
            WheelModel::Flexible => "flexible",
        }
    }
}

/// `[vehicle]`: one wheel of the unsprung mass in its primary suspension (docs/model.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleConfig {
    /// Train speed (a single job's value; usually swept with `grid.speed_kmh`).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub speed_kmh: f64,
    pub r#move: Move,
    pub wheel: WheelModel,
    /// Static wheel load F0 (20 t axle load).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub static_load_kn: f64,
    /// Unsprung mass per wheel m_w.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub unsprung_mass_kg: f64,
    /// Primary suspension stiffness k_ps (A).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub primary_stiffness_mn_per_m: f64,
    /// Primary suspension damping c_ps (A).
    #[schemars(range(min = 0))]
    pub primary_damping_kns_per_m: f64,
    /// Wheel profile: a built-in name ("S1002") or a file (`.prw`, CSV `y_mm, z_mm`),
    /// relative to the study file.
    pub wheel_profile: String,
    /// Nominal rolling radius R0 at the tread datum.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub wheel_radius_mm: f64,
    /// Prescribed lateral shift of the wheel relative to the rails (towards the field
    /// side positive).
    pub lateral_shift_mm: f64,
    /// Hollow wear of the wheel profile: depth at the tread datum (0 = new profile;
    /// docs/field_spread.md, "Hollow wear").
    #[schemars(range(min = 0, max = 5))]
    pub wheel_hollow_depth_mm: f64,
    /// Hollow wear: width of the worn band, centred on the tread datum.
    #[schemars(extend("exclusiveMinimum" = 0), range(max = 100))]
    pub wheel_hollow_width_mm: f64,
    /// Hollow wear: centre of the worn band from the tread datum (+ towards the field side,
    /// − towards the flange).
    #[schemars(range(min = -30, max = 30))]
    pub wheel_hollow_centre_mm: f64,
    /// `wheel = "flexible"`: the generic freight-wheel cross-section (metres).
    pub wheel_geometry: super::wheel::WheelGeometry,
    /// `wheel = "flexible"`: a closed r–z outline (CSV `r_m, z_m`) replacing
    /// `wheel_geometry`, relative to the study file.
    pub wheel_outline: Option<String>,
    /// `wheel = "flexible"`: keep every wheel mode up to this frequency.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub wheel_modes_max_hz: f64,
    /// `wheel = "flexible"`: element size of the cross-section mesh.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub wheel_mesh_size_m: f64,
    /// `wheel = "flexible"`: modal damping ratio of every wheel mode.
    #[schemars(range(min = 0), extend("exclusiveMaximum" = 1))]
    pub wheel_damping_ratio: f64,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            speed_kmh: 100.0,
            r#move: Move::Facing,
            wheel: WheelModel::Rigid,
            static_load_kn: 100.0,
            unsprung_mass_kg: 350.0,
            primary_stiffness_mn_per_m: 1.0,
            primary_damping_kns_per_m: 10.0,
            wheel_profile: "S1002".into(),
            wheel_radius_mm: 460.0,
            lateral_shift_mm: 0.0,
            wheel_hollow_depth_mm: 0.0,
            wheel_hollow_width_mm: 40.0,
            wheel_hollow_centre_mm: 0.0,
            wheel_geometry: super::wheel::WheelGeometry::default(),
            wheel_outline: None,
            wheel_modes_max_hz: 4000.0,
            wheel_mesh_size_m: 0.01,
            wheel_damping_ratio: 0.001,
        }
    }
}

/// Track model kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum TrackKind {
    /// Finite-element rail on discrete supports (docs/model.md §2).
    Fe,
    /// One mass on a spring and damper under the contact (P2 force model).
    Lumped,
}

/// `[track]`: the through route of the crossing panel (docs/model.md §2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TrackConfig {
    pub kind: TrackKind,
    /// `false`: uniform nominal 60E1 track (a = 1 everywhere, all sleepers nominal).
    pub crossing_panel: bool,
    /// Number of sleeper bays; the rail is clamped at both ends.
    #[schemars(range(min = 2))]
    pub bays: usize,
    /// Sleeper spacing L.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sleeper_spacing_m: f64,
    /// The sleeper directly under the theoretical crossing point (x = 0).
    #[schemars(range(min = 1))]
    pub tcp_sleeper: usize,
    /// Rayleigh–Timoshenko elements per bay (≥ 8 for 5 kHz).
    #[schemars(range(min = 1))]
    pub elements_per_bay: usize,
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rail_youngs_modulus_gpa: f64,
    #[schemars(extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 0.5))]
    pub rail_poisson_ratio: f64,
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rail_density_kg_per_m3: f64,
    /// Timoshenko shear coefficient κ (A).
    #[schemars(range(max = 1), extend("exclusiveMinimum" = 0))]
    pub rail_shear_coefficient: f64,
    /// Nominal 60E1 cross-section area A_ref.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rail_area_m2: f64,
    /// Nominal 60E1 second moment of area I_ref.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rail_second_moment_m4: f64,
    /// CSV with columns `x_m, factor`: a(x) multiplying A and I, linear between rows,
    /// constant beyond the ends. Replaces the default crossing-panel shape. Relative to
    /// the study file.
    pub section_table: Option<String>,
    /// Scale s of the crossing panel's section change: the rail section used is
    /// 1 + s·(a(x) − 1) times the nominal one, a(x) the panel's shape (default or
    /// `section_table`); 1 keeps the shape (default), 0 gives the nominal rail, 2 twice
    /// the change. The quantity `track calibrate` fits to a measured mobility of the panel.
    #[schemars(range(min = 0))]
    #[serde(skip_serializing_if = "is_one")]
    pub panel_section_scale: f64,
    /// Rail pad stiffness k_p per rail seat.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub pad_stiffness_kn_per_mm: f64,
    /// Rail pad damping c_p per rail seat.
    #[schemars(range(min = 0))]
    pub pad_damping_ns_per_mm: f64,
    /// Half-sleeper mass outside the crossing panel.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sleeper_mass_kg: f64,
    /// Half-sleeper mass at the end of the panel's linear increase (sleeper `panel_last_sleeper`).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub panel_sleeper_mass_kg: f64,
    /// First sleeper of the panel's linear mass increase (mass `sleeper_mass_kg` there).
    #[schemars(range(min = 1))]
    pub panel_first_sleeper: usize,
    /// Last sleeper of the panel's linear mass increase (mass `panel_sleeper_mass_kg`).
    #[schemars(range(min = 1))]
    pub panel_last_sleeper: usize,
    /// Ballast stiffness under a `sleeper_mass_kg` sleeper; scaled ∝ sleeper mass.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub ballast_stiffness_kn_per_mm: f64,
    /// Ballast damping under a `sleeper_mass_kg` sleeper; scaled ∝ sleeper mass.
    #[schemars(range(min = 0))]
    pub ballast_damping_ns_per_mm: f64,
    /// `kind = "lumped"`: track mass under the contact.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub lumped_mass_kg: f64,
    /// `kind = "lumped"`: track stiffness.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub lumped_stiffness_mn_per_m: f64,
    /// `kind = "lumped"`: track damping.
    #[schemars(range(min = 0))]
    pub lumped_damping_kns_per_m: f64,
}

/// Whether a scale is exactly 1 (left out of the serialised study, so that job ids and
/// cache keys of studies that do not set it are those of before the field existed).
fn is_one(x: &f64) -> bool {
    *x == 1.0
}

impl Default for TrackConfig {
    fn default() -> Self {
        Self {
            kind: TrackKind::Fe,
            crossing_panel: true,
            panel_section_scale: 1.0,
            bays: 140,
            sleeper_spacing_m: 0.6,
            tcp_sleeper: 70,
            elements_per_bay: 10,
            rail_youngs_modulus_gpa: 210.0,
            rail_poisson_ratio: 0.3,
            rail_density_kg_per_m3: 7850.0,
            rail_shear_coefficient: 0.4,
            rail_area_m2: 7.69e-3,
            rail_second_moment_m4: 3.05e-5,
            section_table: None,
            pad_stiffness_kn_per_mm: 60.0,
            pad_damping_ns_per_mm: 10.0,
            sleeper_mass_kg: 150.0,
            panel_sleeper_mass_kg: 300.0,
            panel_first_sleeper: 61,
            panel_last_sleeper: 90,
            ballast_stiffness_kn_per_mm: 50.0,
            ballast_damping_ns_per_mm: 32.8,
            lumped_mass_kg: 245.0,
            lumped_stiffness_mn_per_m: 150.0,
            lumped_damping_kns_per_m: 55.4,
        }
    }
}

/// Crossing geometry kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum CrossingKind {
    /// Two height functions, wing rail and crossing nose (docs/model.md §6, last item).
    #[serde(rename = "profile-1d")]
    Profile1d,
    /// The parametric 3-D wing rail and crossing nose built for the requested dip angle
    /// (docs/model.md §6; `crate::geometry::crossing`).
    Generic,
    /// Measured cross-sections from a CONTACT slices file (`crossing.file`).
    Measured,
}

impl CrossingKind {
    pub fn as_str(self) -> &'static str {
        match self {
            CrossingKind::Profile1d => "profile-1d",
            CrossingKind::Generic => "generic",
            CrossingKind::Measured => "measured",
        }
    }
    /// Whether the wheel meets real 3-D surfaces (profiles) rather than two height
    /// functions.
    pub fn is_3d(self) -> bool {
        !matches!(self, CrossingKind::Profile1d)
    }
}

/// `[crossing]`: the geometry the wheel runs over (docs/model.md §6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CrossingConfig {
    pub kind: CrossingKind,
    /// Dip angle α: the change of slope of the wheel trajectory at the transition
    /// (usually swept with `grid.dip_angle_mrad`).
    #[schemars(range(min = 0))]
    pub dip_angle_mrad: f64,
    /// CSV with columns `x_m, wing_z_m, nose_z_m` (running-surface heights as seen by
    /// the wheel, empty where that rail is absent). Relative to the study file. When
    /// given, replaces the generic wing/nose pair and `dip_angle_mrad` only labels the job.
    pub table: Option<String>,
    /// Transition position x_t from the TCP: where the generic 1-D pair changes from wing
    /// to nose, and the bottom of the generic 3-D crossing's designed V, where the load
    /// passes from wing to nose; the noise stage takes the rail mobility there.
    pub transition_x_m: f64,
    /// Share of the dip angle taken by the wing rail's downward slope (the nose rises
    /// with the rest), for the 1-D pair and the generic 3-D crossing's V.
    #[schemars(range(min = 0, max = 1))]
    pub wing_slope_share: f64,
    /// Length of the two-contact zone around the transition: both rails are within the
    /// wheel's reach there (the wing continues past the transition, the nose starts
    /// before it).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub two_contact_length_mm: f64,
    /// `kind = "generic"`: crossing angle 1 : N.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub angle_1_in: f64,
    /// `kind = "generic"`: the rail cross-section of wing rail and nose at full size: a
    /// built-in name ("60E1") or a file (`.prr`, CSV `y_mm, z_mm`), relative to the study file.
    pub rail_profile: String,
    /// `kind = "generic"`: position of the nose tip after the TCP.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub nose_tip_x_m: f64,
    /// `kind = "generic"`: where the nose reaches full height: the far corner of the
    /// designed V, where its rise meets the plain rail's height (rounded by the vertical
    /// curve over ± `vertical_curve_m`/2).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub nose_full_height_x_m: f64,
    /// `kind = "generic"`: length of the parabolic vertical curves that round the designed
    /// V's outer corners (the start of the descent on the wing rail and the end of the
    /// rise on the nose); 0 leaves them sharp.
    #[schemars(range(min = 0))]
    pub vertical_curve_m: f64,
    /// `kind = "generic"`: radius of the crossing nose's rounded ridge; 0 keeps the sharp
    /// intersection of the two rail heads.
    #[schemars(range(min = 0, max = 100))]
    pub nose_top_radius_mm: f64,
    /// `kind = "generic"`: flangeway between the nose's gauge face and the wing rail's.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub flangeway_mm: f64,
    /// `kind = "generic"`: end of the wing rail.
    pub wing_end_x_m: f64,
    /// `kind = "generic"`: the wheel the crossing is designed for (its rigid trajectory is
    /// the V of `dip_angle_mrad`): a built-in name or a file, new (unworn), relative to the
    /// study file. Every job's own wheel (`vehicle.wheel_profile`, its wear and lateral
    /// shift) then runs over that same geometry (docs/field_spread.md).
    pub design_wheel_profile: String,
    /// `kind = "generic"`: the design wheel's lateral shift (+ towards the field side).
    pub design_lateral_shift_mm: f64,
    /// `kind = "measured"`: a CONTACT slices file (`.slcs`), a `SectionPosition<Name>.txt`
    /// file or a folder holding `SectionPositionCrossing.txt`, relative to the study file.
    pub file: Option<String>,
    /// `kind = "measured"`: the file's longitudinal position of the TCP (x = s − s_TCP).
    pub tcp_position_m: f64,
    /// `kind = "measured"`: mirror the file's lateral coordinate (files with the nose at +y).
    pub mirror_y: bool,
    /// `kind = "measured"`: lateral offset added after aligning the nose's gauge face with
    /// the running line (+ towards the field side).
    pub y_offset_mm: f64,
    /// `kind = "measured"`: vertical offset of both rails (+ up).
    pub z_offset_mm: f64,
}

impl Default for CrossingConfig {
    fn default() -> Self {
        Self {
            kind: CrossingKind::Generic,
            dip_angle_mrad: 12.0,
            table: None,
            transition_x_m: 0.25,
            wing_slope_share: 0.5,
            two_contact_length_mm: 40.0,
            angle_1_in: 12.0,
            rail_profile: "60E1".into(),
            nose_tip_x_m: 0.15,
            nose_full_height_x_m: 0.6,
            vertical_curve_m: 0.4,
            nose_top_radius_mm: 0.0,
            flangeway_mm: 44.0,
            wing_end_x_m: 1.0,
            design_wheel_profile: "S1002".into(),
            design_lateral_shift_mm: 0.0,
            file: None,
            tcp_position_m: 0.0,
            mirror_y: false,
            y_offset_mm: 0.0,
            z_offset_mm: 0.0,
        }
    }
}

/// Contact model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    /// Non-linear Hertz spring with loss of contact (docs/model.md §5, tier 1).
    Hertz,
    /// Non-Hertzian contact of the real surfaces (Kalker's NORM on the half-space, docs/model.md
    /// §5 tier 2), through cached contact tables F(x, δ).
    Norm,
}

impl ContactModel {
    pub fn as_str(self) -> &'static str {
        match self {
            ContactModel::Hertz => "hertz",
            ContactModel::Norm => "norm",
        }
    }
}

/// `[contact]` (docs/model.md §5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ContactConfig {
    pub model: ContactModel,
    /// Linearised Hertz stiffness k_H at F0; sets C_H = F0 / δ0^{3/2}, δ0 = 1.5 F0 / k_H.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub hertz_stiffness_kn_per_mm: f64,
    /// `model = "norm"`: solve NORM at every time step instead of interpolating the
    /// contact table (slow; verifies the table).
    pub per_step: bool,
    /// Young's modulus of wheel and rail steel (NORM).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub youngs_modulus_gpa: f64,
    /// Poisson's ratio of wheel and rail steel (NORM).
    #[schemars(extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 0.5))]
    pub poisson_ratio: f64,
    /// Cell size of NORM's potential-contact grid (both directions).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub grid_mm: f64,
    /// Spacing of the contact table's positions along the track (the profile spacing).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub table_spacing_mm: f64,
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self {
            model: ContactModel::Hertz,
            hertz_stiffness_kn_per_mm: 1440.0,
            per_step: false,
            youngs_modulus_gpa: 210.0,
            poisson_ratio: 0.3,
            grid_mm: 0.5,
            table_spacing_mm: 10.0,
        }
    }
}

/// `[simulation]`: the time loop and the Green's function discretisation (docs/model.md §3, §7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationConfig {
    /// Length of the simulated section, centred on `section_center_m`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub section_length_m: f64,
    /// Centre of the simulated section (x from the TCP).
    pub section_center_m: f64,
    /// Extra excitation positions before and after the section, so that the force
    /// history of the static start can be laid on the track.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub lead_in_m: f64,
    /// Time step of the loop and sampling interval of the Green's functions.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub time_step_us: f64,
    /// Period T_g of the inverse FFT (Δf = 1/T_g); the stored functions are truncated
    /// where they have decayed.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub green_duration_s: f64,
    /// Receptances are computed up to this frequency; a raised-cosine taper from
    /// `green_taper_start_hz` brings them to zero here (no Gibbs ringing).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub green_cutoff_hz: f64,
    /// Start of the high-frequency taper.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub green_taper_start_hz: f64,
    /// Truncation: the energy left out of each stored function, relative to the point
    /// response's energy at its excitation position.
    #[schemars(extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 0.1))]
    pub green_energy_tolerance: f64,
    /// Highest speed the stored set must serve: a response at distance d is stored from
    /// lag d / v_max on (the moving load cannot sample it earlier).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub green_max_speed_kmh: f64,
    /// Store every n-th time step of the force history in force.parquet.
    #[schemars(range(min = 1))]
    pub output_every: usize,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self {
            section_length_m: 10.0,
            section_center_m: 0.0,
            lead_in_m: 3.0,
            time_step_us: 20.0,
            green_duration_s: 0.2,
            green_cutoff_hz: 8000.0,
            green_taper_start_hz: 5000.0,
            green_energy_tolerance: 1e-4,
            green_max_speed_kmh: 300.0,
            output_every: 5,
        }
    }
}
