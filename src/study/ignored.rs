//! Warnings for fields that the chosen models do not use: a field the user wrote (in a
//! model table or as a grid axis) that no job of the study reads, because every job's
//! model choice leaves it out, gets one warning line. The user believed they changed
//! something; `--deny-warnings` makes these errors.
//!
//! A field counts as used by a job when the job's models read it:
//!
//! | fields | read when |
//! |---|---|
//! | `vehicle.wheel_profile`, `wheel_hollow_depth_mm`, `wheel_hollow_width_mm` | `crossing.kind` is `generic` or `measured` (the 3-D surfaces) |
//! | `crossing.rail_profile`, `angle_1_in`, `nose_tip_x_m`, `nose_full_height_x_m`, `vertical_curve_m`, `nose_top_radius_mm`, `flangeway_mm`, `wing_end_x_m`, `design_wheel_profile`, `design_lateral_shift_mm` | `crossing.kind = "generic"` |
//! | `crossing.file`, `tcp_position_m`, `mirror_y`, `y_offset_mm`, `z_offset_mm` | `crossing.kind = "measured"` |
//! | `crossing.table` | `crossing.kind = "profile-1d"` |
//! | `crossing.two_contact_length_mm` | the generic 1-D pair (`profile-1d` without a table) |
//! | `crossing.wing_slope_share` | the generic 1-D pair or the generic 3-D crossing |
//! | `track.*` but `kind` and `lumped_*` | `track.kind = "fe"` |
//! | `track.panel_*` | the FE track with `crossing_panel = true` |
//! | `track.lumped_*` | `track.kind = "lumped"` |
//! | `vehicle.wheel_geometry`, `wheel_outline`, `wheel_modes_max_hz`, `wheel_mesh_size_m`, `wheel_damping_ratio` | `vehicle.wheel = "flexible"` |
//! | `contact.per_step`, `youngs_modulus_gpa`, `poisson_ratio`, `grid_mm`, `table_spacing_mm` | `contact.model = "norm"` |
//!
//! Grid axes can change the model per job (`grid.wheel = ["rigid", "flexible"]`), so the
//! decision is taken over all jobs ([`IgnoredFields::observe`] each, then
//! [`IgnoredFields::warnings`]); a field left at its default is never reported.

use super::config::{ContactModel, CrossingKind, StudyFile, TrackKind, WheelModel};
use super::parse::LoadedStudy;

/// One rule: the fields, whether a job reads them, and in words when it does.
struct Rule {
    fields: &'static [&'static str],
    used: fn(&StudyFile) -> bool,
    when: &'static str,
}

fn generic_pair(s: &StudyFile) -> bool {
    s.crossing.kind == CrossingKind::Profile1d && s.crossing.table.is_none()
}

const RULES: &[Rule] = &[
    Rule {
        fields: &[
            "vehicle.wheel_profile",
            "vehicle.wheel_hollow_depth_mm",
            "vehicle.wheel_hollow_width_mm",
            "vehicle.wheel_hollow_centre_mm",
        ],
        used: |s| s.crossing.kind.is_3d(),
        when: "only the 3-D crossings read it (crossing.kind = \"generic\" or \"measured\")",
    },
    Rule {
        fields: &[
            "crossing.rail_profile",
            "crossing.angle_1_in",
            "crossing.nose_tip_x_m",
            "crossing.nose_full_height_x_m",
            "crossing.vertical_curve_m",
            "crossing.nose_top_radius_mm",
            "crossing.flangeway_mm",
            "crossing.wing_end_x_m",
            "crossing.design_wheel_profile",
            "crossing.design_lateral_shift_mm",
        ],
        used: |s| s.crossing.kind == CrossingKind::Generic,
        when: "only the generic 3-D crossing reads it (crossing.kind = \"generic\")",
    },
    Rule {
        fields: &[
            "crossing.file",
            "crossing.tcp_position_m",
            "crossing.mirror_y",
            "crossing.y_offset_mm",
            "crossing.z_offset_mm",
        ],
        used: |s| s.crossing.kind == CrossingKind::Measured,
        when: "only the measured crossing reads it (crossing.kind = \"measured\")",
    },
    Rule {
        fields: &["crossing.table"],
        used: |s| s.crossing.kind == CrossingKind::Profile1d,
        when: "only the 1-D crossing reads it (crossing.kind = \"profile-1d\")",
    },
    Rule {
        fields: &["crossing.two_contact_length_mm"],
        used: generic_pair,
        when: "only the generic 1-D pair reads it (crossing.kind = \"profile-1d\" without crossing.table)",
    },
    Rule {
        fields: &["crossing.wing_slope_share"],
        used: |s| generic_pair(s) || s.crossing.kind == CrossingKind::Generic,
        when: "only the generic crossings read it (the 1-D pair without crossing.table, or crossing.kind = \"generic\")",
    },
    Rule {
        fields: &[
            "track.panel_first_sleeper",
            "track.panel_last_sleeper",
            "track.panel_sleeper_mass_kg",
        ],
        used: |s| s.track.kind == TrackKind::Fe && s.track.crossing_panel,
        when: "only the FE track's crossing panel reads it (track.kind = \"fe\", crossing_panel = true)",
    },
    Rule {
        fields: &[
            "track.crossing_panel",
            "track.bays",
            "track.sleeper_spacing_m",
            "track.tcp_sleeper",
            "track.elements_per_bay",
            "track.rail_youngs_modulus_gpa",
            "track.rail_poisson_ratio",
            "track.rail_density_kg_per_m3",
            "track.rail_shear_coefficient",
            "track.rail_area_m2",
            "track.rail_second_moment_m4",
            "track.section_table",
            "track.pad_stiffness_kn_per_mm",
            "track.pad_damping_ns_per_mm",
            "track.sleeper_mass_kg",
            "track.ballast_stiffness_kn_per_mm",
            "track.ballast_damping_ns_per_mm",
        ],
        used: |s| s.track.kind == TrackKind::Fe,
        when: "only the FE track reads it (track.kind = \"fe\")",
    },
    Rule {
        fields: &[
            "track.lumped_mass_kg",
            "track.lumped_stiffness_mn_per_m",
            "track.lumped_damping_kns_per_m",
        ],
        used: |s| s.track.kind == TrackKind::Lumped,
        when: "only the lumped track reads it (track.kind = \"lumped\")",
    },
    Rule {
        fields: &[
            "vehicle.wheel_geometry",
            "vehicle.wheel_outline",
            "vehicle.wheel_modes_max_hz",
            "vehicle.wheel_mesh_size_m",
            "vehicle.wheel_damping_ratio",
        ],
        used: |s| s.vehicle.wheel == WheelModel::Flexible,
        when: "only the flexible wheel reads it (vehicle.wheel = \"flexible\")",
    },
    Rule {
        fields: &[
            "contact.per_step",
            "contact.youngs_modulus_gpa",
            "contact.poisson_ratio",
            "contact.grid_mm",
            "contact.table_spacing_mm",
        ],
        used: |s| s.contact.model == ContactModel::Norm,
        when: "only the NORM contact reads it (contact.model = \"norm\")",
    },
];

/// The fields of a study that its models may ignore, and whether some job read them.
#[derive(Debug, Clone)]
pub struct IgnoredFields {
    /// (rule index, field as written) of every written field a rule covers.
    written: Vec<(usize, String)>,
    /// Per rule: some job reads its fields.
    used: Vec<bool>,
}

impl IgnoredFields {
    /// The covered fields that `loaded` writes: in its model tables or as grid axes.
    pub fn new(loaded: &LoadedStudy) -> Self {
        let mut paths = Vec::new();
        if let Some(table) = loaded.raw.as_table() {
            for (key, value) in table {
                match key.as_str() {
                    "study" => {}
                    "grid" => {
                        if let Some(grid) = value.as_table() {
                            for k in grid.keys() {
                                let path = super::grid::shorthand_target(k).unwrap_or(k.as_str());
                                paths.push(path.to_owned());
                            }
                        }
                    }
                    _ => leaves(key, value, &mut paths),
                }
            }
        }
        let mut written = Vec::new();
        for path in paths {
            let rule = RULES.iter().position(|r| {
                r.fields
                    .iter()
                    .any(|f| path == *f || path.starts_with(&format!("{f}.")))
            });
            if let Some(i) = rule {
                written.push((i, path));
            }
        }
        written.sort();
        written.dedup();
        Self {
            written,
            used: vec![false; RULES.len()],
        }
    }

    /// Notes which of the rules' fields `job` reads.
    pub fn observe(&mut self, job: &StudyFile) {
        for &(i, _) in &self.written {
            if !self.used[i] && (RULES[i].used)(job) {
                self.used[i] = true;
            }
        }
    }

    /// One line per written field that no observed job reads: `field: why`.
    pub fn warnings(&self) -> Vec<(String, String)> {
        self.written
            .iter()
            .filter(|(i, _)| !self.used[*i])
            .map(|(i, field)| {
                (
                    field.clone(),
                    format!(
                        "ignored: {}, and no job of this study has that",
                        RULES[*i].when
                    ),
                )
            })
            .collect()
    }
}

/// Dotted paths of the leaves under `prefix` (tables descended, anything else a leaf).
fn leaves(prefix: &str, value: &toml::Value, out: &mut Vec<String>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                leaves(&format!("{prefix}.{k}"), v, out);
            }
        }
        _ => out.push(prefix.to_owned()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn warnings_of(text: &str) -> Vec<String> {
        let loaded = super::super::parse_study_str(text, "s.toml", Path::new(".")).unwrap();
        let mut ignored = IgnoredFields::new(&loaded);
        for job in super::super::expand(&loaded).unwrap() {
            ignored.observe(&job.file);
        }
        ignored.warnings().into_iter().map(|(f, _)| f).collect()
    }

    #[test]
    fn fields_of_models_no_job_uses_are_reported() {
        let w = warnings_of(
            "[crossing]\nkind = \"profile-1d\"\n[vehicle]\nwheel_profile = \"S1002\"\n\
             [track]\nkind = \"lumped\"\nelements_per_bay = 12\n[contact]\ngrid_mm = 0.4\n",
        );
        assert_eq!(
            w,
            [
                "vehicle.wheel_profile",
                "track.elements_per_bay",
                "contact.grid_mm"
            ]
        );
    }

    #[test]
    fn defaults_and_fields_some_job_uses_are_not() {
        // Nothing written: nothing to warn about, whatever the models.
        assert!(warnings_of("[track]\nkind = \"lumped\"\n").is_empty());
        // The grid makes one job flexible: its fields are used.
        let w = warnings_of(
            "[grid]\nwheel = [\"rigid\", \"flexible\"]\n[vehicle]\nwheel_modes_max_hz = 3000\n\
             [track]\nkind = \"lumped\"\n",
        );
        assert!(w.is_empty(), "{w:?}");
        // A swept field of an unused model is reported by its path.
        let w = warnings_of("[grid]\n\"track.bays\" = [100, 120]\n[track]\nkind = \"lumped\"\n");
        assert_eq!(w, ["track.bays"]);
        // Nested tables are covered by their parent field.
        let w = warnings_of("[vehicle.wheel_geometry]\nrim_width_m = 0.14\n");
        assert_eq!(w, ["vehicle.wheel_geometry.rim_width_m"]);
    }
}
