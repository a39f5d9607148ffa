//! `railimpact trajectory` and `railimpact contact solve` (docs/architecture.md).
//!
//! - `trajectory STUDY.toml [--dip-angle-mrad A] [--out FILE]`: the quasi-static wheel
//!   trajectory over the study's crossing (the generic crossing designed for A, default the
//!   study's `crossing.dip_angle_mrad`; a measured crossing; or the 1-D pair/table) in
//!   static equilibrium under F0 with a Hertz spring per rail (k_H at F0), every 1 mm
//!   over the crossing; columns `x_m, wheel_z_m, wing_force_n, nose_force_n` to FILE
//!   (`.parquet`/`.csv`) or CSV on stdout; then one JSON line
//!   `{"estimated_dip_angle_mrad": …, "transition_x_m": …, "two_contact_length_m": …,
//!   "kinks": [{"x_m": …, "slope_change_mrad": …}, …]}`: every place where the slope
//!   changes by more than 0.5 mrad within 50 mm ([`kinks`]). The trajectory is the study's
//!   wheel's (`vehicle.wheel_profile`, hollow wear, lateral shift), so the estimate is its
//!   effective dip angle; on the generic crossing, designed for `crossing.design_wheel_*`,
//!   the line adds `"design": {"dip_angle_mrad", "wheel_profile", "lateral_shift_mm"}`.
//! - `contact solve --wheel W --rail R [--x-m X] [--lateral-mm Y] (--force-kn F |
//!   --approach-um D) [--dx-mm DX] [--wheel-radius-mm R0] [--out FILE]`: one static NORM
//!   contact; prints `{"approach_um": …, "patches": [{"force_n", "area_mm2", "pmax_mpa",
//!   "x_mm", "y_mm"}]}`; `--out` writes the pressure grid `x_mm, y_mm, pressure_mpa`.

use clap::Args;
use railimpact::contact::static_solve::{solve_static, StaticRequest};
use railimpact::contact::HertzContact;
use railimpact::contact::Prescribed;
use railimpact::pipeline::JobCrossing;
use railimpact::store::{write_csv, write_table, Column};
use railimpact::study::{self, CrossingKind};
use railimpact::trajectory::{estimate_dip, kinks, static_trajectory, TrajectoryRow};
use railimpact::Error;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct TrajectoryArgs {
    study: PathBuf,
    /// Dip angle to build the generic crossing for (default: the study's).
    #[arg(long = "dip-angle-mrad", allow_hyphen_values = true)]
    dip_angle_mrad: Option<f64>,
    /// `.parquet` or `.csv`; CSV on stdout without it.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn trajectory(a: TrajectoryArgs) -> anyhow::Result<i32> {
    let loaded = study::load_study(&a.study)?;
    let origin = loaded.origin();
    let mut f = loaded.file.clone();
    if let Some(d) = a.dip_angle_mrad {
        if !(d.is_finite() && d > 0.0) {
            return Err(Error::input(
                "command line",
                "--dip-angle-mrad",
                format!("must be positive, found {d}"),
            )
            .into());
        }
        f.crossing.dip_angle_mrad = d;
    }
    let crossing = JobCrossing::from_study(&f, &loaded.dir, &origin)?;
    let hertz = HertzContact::from_config(&f.vehicle, &f.contact, &origin)?;
    // Over the crossing: the rows where the geometry varies, ±0.3 m.
    let h = &crossing.heights;
    let (lo, hi) = match f.crossing.kind {
        CrossingKind::Profile1d => (h.x[0], h.x[h.x.len() - 1]),
        _ => {
            let (a, b) = crossing.surface.as_ref().expect("3-D").x_range();
            (a - 0.3, b + 0.3)
        }
    };
    let n = ((hi - lo) / 1e-3).round() as usize;
    let xs: Vec<f64> = (0..=n).map(|i| lo + i as f64 * 1e-3).collect();
    let rows = static_trajectory(h, &hertz, &xs);
    let est = estimate_dip(&rows)?;
    let col = |g: fn(&TrajectoryRow) -> f64| Column::F64(rows.iter().map(g).collect());
    let cols = [
        ("x_m", col(|r| r.x_m)),
        ("wheel_z_m", col(|r| r.wheel_z_m)),
        ("wing_force_n", col(|r| r.wing_force_n)),
        ("nose_force_n", col(|r| r.nose_force_n)),
    ];
    match &a.out {
        Some(p) => write_table(p, &cols)?,
        None => write_csv(std::io::stdout().lock(), &cols)?,
    }
    let mut summary = serde_json::to_value(est)?;
    summary["kinks"] = serde_json::to_value(kinks(&rows))?;
    if f.crossing.kind == CrossingKind::Generic {
        // The study's wheel (worn or shifted) on the crossing designed for the design wheel:
        // its estimated dip is its effective dip angle.
        summary["design"] = serde_json::json!({
            "dip_angle_mrad": f.crossing.dip_angle_mrad,
            "wheel_profile": f.crossing.design_wheel_profile,
            "lateral_shift_mm": f.crossing.design_lateral_shift_mm,
        });
    }
    println!("{}", serde_json::to_string(&summary)?);
    Ok(0)
}

#[derive(Debug, Args)]
pub struct SolveArgs {
    /// Wheel profile: a built-in name (S1002) or a file (.prw, CSV y_mm, z_mm).
    #[arg(long)]
    wheel: String,
    /// Rail profile: a built-in name (60E1), a file (.prr, CSV) or a slices file (.slcs).
    #[arg(long)]
    rail: String,
    /// Wheel position along the track (m; the slice position for a .slcs rail).
    #[arg(long = "x-m", default_value_t = 0.0, allow_hyphen_values = true)]
    x_m: f64,
    /// Lateral shift of the wheel (mm, + field side).
    #[arg(long = "lateral-mm", default_value_t = 0.0, allow_hyphen_values = true)]
    lateral_mm: f64,
    /// Total normal force (kN).
    #[arg(
        long = "force-kn",
        allow_negative_numbers = true,
        conflicts_with = "approach_um",
        required_unless_present = "approach_um"
    )]
    force_kn: Option<f64>,
    /// Approach from the rigid first touch (µm).
    #[arg(long = "approach-um", allow_hyphen_values = true)]
    approach_um: Option<f64>,
    /// Cell size of the potential-contact grid (mm).
    #[arg(long = "dx-mm", default_value_t = 0.5)]
    dx_mm: f64,
    /// Nominal rolling radius R0 (mm).
    #[arg(long = "wheel-radius-mm", default_value_t = 460.0)]
    wheel_radius_mm: f64,
    /// Pressure grid `x_mm, y_mm, pressure_mpa` (.parquet or .csv).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn solve(a: SolveArgs) -> anyhow::Result<i32> {
    let load = match (a.force_kn, a.approach_um) {
        (Some(f), _) => Prescribed::Force(f * 1e3),
        (None, Some(d)) => Prescribed::Approach(d * 1e-6),
        (None, None) => unreachable!("clap requires one"),
    };
    if !(a.dx_mm.is_finite() && a.dx_mm > 0.0) {
        return Err(Error::input(
            "command line",
            "--dx-mm",
            format!("must be positive, found {}", a.dx_mm),
        )
        .into());
    }
    if !(a.wheel_radius_mm.is_finite() && a.wheel_radius_mm > 0.0) {
        return Err(Error::input(
            "command line",
            "--wheel-radius-mm",
            format!("must be positive, found {}", a.wheel_radius_mm),
        )
        .into());
    }
    let mut req = StaticRequest::new(&a.wheel, &a.rail, load);
    req.x_m = a.x_m;
    req.lateral_shift_m = a.lateral_mm * 1e-3;
    req.cell_m = a.dx_mm * 1e-3;
    req.wheel_radius_m = a.wheel_radius_mm * 1e-3;
    let r = solve_static(&req)?;
    if let Some(p) = &a.out {
        let col = |g: fn(&railimpact::contact::static_solve::PressureCell) -> f64| {
            Column::F64(r.pressure.iter().map(g).collect())
        };
        write_table(
            p,
            &[
                ("x_mm", col(|c| c.x_mm)),
                ("y_mm", col(|c| c.y_mm)),
                ("pressure_mpa", col(|c| c.pressure_mpa)),
            ],
        )?;
    }
    println!("{}", serde_json::to_string(&r)?);
    Ok(0)
}
