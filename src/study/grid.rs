//! Expansion of `[grid]` into jobs: the Cartesian product of the listed values.
//!
//! Each grid key names one field, either by a shorthand
//!
//! | key | field |
//! |---|---|
//! | `speed_kmh` | `vehicle.speed_kmh` |
//! | `dip_angle_mrad` | `crossing.dip_angle_mrad` |
//! | `move` | `vehicle.move` |
//! | `wheel` | `vehicle.wheel` |
//! | `contact` | `contact.model` |
//!
//! or by its dotted path (`"track.pad_stiffness_kn_per_mm"`). The axes are ordered by a
//! fixed rule, not by the file (TOML tables are unordered): the shorthand fields first, in
//! the order of the table above, then the other paths sorted; the last axis varies
//! fastest. Job `i` takes value `i_k = ⌊i / s_k⌋ mod n_k` of axis k, with n_k the
//! axis length and s_k the product of the lengths after it.
//!
//! Each job is the file's value tree with the job's values written in, deserialised and
//! checked for consistency ([`validate::validate_consistency`]); an error names
//! `grid.<key>[i]` when the swept value is at fault, and the job's combination otherwise.
//! The tree is deserialised table by table, each swept table once per combination of its
//! own axes (`combine.rs`), so that a 10⁶-job grid is checked in seconds; the ids and
//! studies are those of the whole tree deserialised per job.

use std::collections::{HashMap, HashSet};

use super::axes::{grid_axes, Axis};
use super::combine::Combiner;
use super::config::StudyFile;
use super::parse::LoadedStudy;
use super::resolve::resolve_path;
use super::{jobid, validate};
use crate::{Error, Result};

/// The grid shorthands and the fields they stand for, in axis order.
pub const SHORTHANDS: [(&str, &str); 5] = [
    ("speed_kmh", "vehicle.speed_kmh"),
    ("dip_angle_mrad", "crossing.dip_angle_mrad"),
    ("move", "vehicle.move"),
    ("wheel", "vehicle.wheel"),
    ("contact", "contact.model"),
];

/// Refuse grids larger than this: a typo in a list length should not fill the memory.
pub const MAX_JOBS: usize = 1_000_000;

/// One job of a study: a single point of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Position in the grid order (0-based).
    pub index: usize,
    /// [`jobid::job_id`] of `file`.
    pub id: String,
    /// The job's study: every default filled in, the swept values applied, grid empty.
    /// Paths are as written in the file (relative to [`LoadedStudy::dir`]).
    pub file: StudyFile,
    /// The swept fields: dotted path (shorthands expanded) → value, in axis order.
    /// Numbers are floats wherever the field is a decimal number.
    pub swept: Vec<(String, toml::Value)>,
    /// The sampled axes' draw indices ([`super::sample`]): dotted path → k, in axis order;
    /// part of the job id.
    pub samples: Vec<(String, usize)>,
}

/// The field a shorthand stands for.
pub fn shorthand_target(key: &str) -> Option<&'static str> {
    SHORTHANDS
        .iter()
        .find(|(k, _)| *k == key)
        .map(|(_, path)| *path)
}

/// The results column of a swept field: the shorthand's name for the shorthand fields
/// (`vehicle.speed_kmh` → `speed_kmh`), else the dotted path with dots as underscores
/// (`track.pad_stiffness_kn_per_mm` → `track_pad_stiffness_kn_per_mm`).
pub fn swept_column_name(path: &str) -> String {
    match SHORTHANDS
        .iter()
        .find(|(k, target)| *target == path || *k == path)
    {
        Some((short, _)) => (*short).to_owned(),
        None => path.replace('.', "_"),
    }
}

/// Expands the study's grid into its jobs (one job for an empty grid), each validated
/// and its input files (relative to [`LoadedStudy::dir`]) checked to exist.
pub fn expand(loaded: &LoadedStudy) -> Result<Vec<Job>> {
    let mut jobs = Vec::with_capacity(job_count(loaded)?);
    for_each_job(loaded, |job| {
        jobs.push(job);
        Ok(())
    })?;
    Ok(jobs)
}

/// The number of jobs of the study's grid (the product of the axis lengths), refused
/// above [`MAX_JOBS`]; nothing is expanded.
pub fn job_count(loaded: &LoadedStudy) -> Result<usize> {
    let origin = loaded.origin();
    let axes = grid_axes(&loaded.raw, &origin, &loaded.dir)?;
    count(&axes, &origin)
}

fn count(axes: &[Axis], origin: &str) -> Result<usize> {
    let lengths: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
    let total = lengths.iter().try_fold(1usize, |acc, &n| {
        acc.checked_mul(n).filter(|&t| t <= MAX_JOBS)
    });
    total.ok_or_else(|| {
        let sizes: Vec<String> = lengths.iter().map(usize::to_string).collect();
        Error::input(
            origin,
            "grid",
            format!(
                "{} combinations is more than the {MAX_JOBS} jobs a study may have",
                sizes.join(" × ")
            ),
        )
    })
}

/// Expands the grid job by job, in study order, handing each validated job to `visit`
/// (which may stop the expansion with an error); returns the number of jobs. Only the
/// jobs' ids are kept meanwhile (8 bytes each, to refuse repeated jobs), so a caller that
/// does not keep the jobs ([`super::check_report`] on a large grid) runs in little memory.
///
/// Each field's range was checked when the file was parsed (the tables without the grid,
/// and every listed grid value against its field), and a job only combines such values,
/// so a job is checked here for the consistency between its fields
/// ([`validate::validate_consistency`]), not walked against the schema again.
pub fn for_each_job(
    loaded: &LoadedStudy,
    mut visit: impl FnMut(Job) -> Result<()>,
) -> Result<usize> {
    let origin = loaded.origin();
    let axes = grid_axes(&loaded.raw, &origin, &loaded.dir)?;
    let lengths: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
    let total = count(&axes, &origin)?;
    let mut base = loaded.raw.clone();
    if let Some(table) = base.as_table_mut() {
        table.remove("grid");
    }
    let mut checked = FilesChecked::default();
    if axes.is_empty() {
        // Nothing swept: the job is the file, which was walked against the schema.
        let file = loaded.file.clone();
        let id = jobid::job_id(&file);
        let job = checked_job(
            loaded,
            file,
            id,
            0,
            (Vec::new(), Vec::new()),
            &axes,
            &[],
            &mut checked,
        )?;
        visit(job)?;
        return Ok(1);
    }
    let mut seen: HashMap<u64, usize> = HashMap::with_capacity(total);
    let mut start = loaded.file.clone();
    start.grid.clear();
    let mut combiner = Combiner::new(&start, &base, &axes);
    for index in 0..total {
        let picks = combination(index, &lengths);
        let swept: Vec<(String, toml::Value)> = axes
            .iter()
            .zip(&picks)
            .map(|(axis, &k)| (axis.path.clone(), axis.values[k].clone()))
            .collect();
        let samples: Vec<(String, usize)> = axes
            .iter()
            .zip(&picks)
            .filter(|(axis, _)| axis.sampled)
            .map(|(axis, &k)| (axis.path.clone(), k))
            .collect();
        let made = combiner
            .as_mut()
            .and_then(|c| c.job(&picks, &axes, &samples));
        let (file, id) = match made {
            Some(made) => made,
            None => {
                // The whole tree, as the combiner's tables would be: its error names the job.
                let mut raw = base.clone();
                for (path, value) in &swept {
                    set_path(&mut raw, path, value.clone());
                }
                let file: StudyFile = raw.try_into().map_err(|e: toml::de::Error| {
                    blame(
                        Error::input(&origin, "", e.message().to_owned()),
                        index,
                        &axes,
                        &picks,
                    )
                })?;
                let id = jobid::job_id_sampled(&file, &samples);
                (file, id)
            }
        };
        let job = checked_job(
            loaded,
            file,
            id,
            index,
            (swept, samples),
            &axes,
            &picks,
            &mut checked,
        )?;
        let key = u64::from_str_radix(&job.id, 16).expect("job ids are hex");
        if let Some(&other) = seen.get(&key) {
            return Err(Error::input(
                &origin,
                "grid",
                format!(
                    "jobs {other} and {index} are the same job (id {}); remove the repeated value",
                    job.id
                ),
            ));
        }
        seen.insert(key, index);
        visit(job)?;
    }
    Ok(total)
}

/// A job's swept (path, value) pairs and its sampled axes' (path, draw index) pairs.
type Picked = (Vec<(String, toml::Value)>, Vec<(String, usize)>);

/// A job of the grid (`id` its [`jobid::job_id`]), checked for consistency and for its
/// files' existence.
#[allow(clippy::too_many_arguments)]
fn checked_job(
    loaded: &LoadedStudy,
    file: StudyFile,
    id: String,
    index: usize,
    (swept, samples): Picked,
    axes: &[Axis],
    picks: &[usize],
    checked: &mut FilesChecked,
) -> Result<Job> {
    let origin = loaded.origin();
    let in_job = |e: Error| blame(e, index, axes, picks);
    validate::validate_consistency(&file, &origin).map_err(in_job)?;
    check_files(&file, loaded, checked).map_err(in_job)?;
    Ok(Job {
        index,
        id,
        file,
        swept,
        samples,
    })
}

/// What [`check_files`] has seen: the paths found, and per name-or-file field whether a
/// value names a file ([`super::resolve::is_path_value`] builds a built-in profile to tell,
/// too slow to repeat for every job of a large grid).
#[derive(Debug, Default)]
struct FilesChecked {
    paths: HashSet<String>,
    names: [HashMap<String, bool>; 4],
}

/// The files a job reads (the path fields, and name-or-file fields naming a file) must
/// exist; `checked` remembers the paths already seen.
fn check_files(file: &StudyFile, loaded: &LoadedStudy, checked: &mut FilesChecked) -> Result<()> {
    let named = [
        ("vehicle.wheel_profile", &file.vehicle.wheel_profile),
        ("crossing.rail_profile", &file.crossing.rail_profile),
        ("noise.roughness", &file.noise.roughness),
        (
            "crossing.design_wheel_profile",
            &file.crossing.design_wheel_profile,
        ),
    ];
    let mut maybe: [Option<&String>; 4] = [None; 4];
    for ((key, v), (known, out)) in named.iter().zip(checked.names.iter_mut().zip(&mut maybe)) {
        let is_path = match known.get(v.as_str()) {
            Some(&is_path) => is_path,
            None => {
                let is_path = super::resolve::is_path_value(key, v);
                known.insert((*v).clone(), is_path);
                is_path
            }
        };
        *out = is_path.then_some(*v);
    }
    let fields = [
        ("track.section_table", file.track.section_table.as_ref()),
        ("crossing.table", file.crossing.table.as_ref()),
        ("crossing.file", file.crossing.file.as_ref()),
        ("vehicle.wheel_outline", file.vehicle.wheel_outline.as_ref()),
        ("vehicle.wheel_profile", maybe[0]),
        ("crossing.rail_profile", maybe[1]),
        ("noise.roughness", maybe[2]),
        ("crossing.design_wheel_profile", maybe[3]),
    ];
    let checked = &mut checked.paths;
    for (field, path) in fields {
        let Some(path) = path else { continue };
        if checked.contains(path) {
            continue;
        }
        let full = resolve_path(&loaded.dir, path);
        // A measured crossing may be a folder of sections (SectionPositionCrossing.txt).
        let present = full.is_file() || (field == "crossing.file" && full.is_dir());
        if !present {
            let reason = format!(
                "no such file: {} (relative paths start at the study file's folder)",
                full.display()
            );
            return Err(Error::input(loaded.origin(), field, reason));
        }
        checked.insert(path.clone());
    }
    Ok(())
}

/// The value index of each axis for job `index` (the last axis fastest).
pub(crate) fn combination(index: usize, lengths: &[usize]) -> Vec<usize> {
    let mut rest = index;
    let mut picks = vec![0; lengths.len()];
    for (pick, &n) in picks.iter_mut().zip(lengths).rev() {
        *pick = rest % n;
        rest /= n;
    }
    picks
}

/// Puts a job's context on a validation error: `grid.<key>[i]` if that swept value is the
/// failing field, else the job's combination.
fn blame(e: Error, index: usize, axes: &[Axis], picks: &[usize]) -> Error {
    let Error::Input {
        file,
        field,
        reason,
    } = e
    else {
        return e;
    };
    if axes.is_empty() {
        return Error::Input {
            file,
            field,
            reason,
        };
    }
    let pairs: Vec<(&Axis, &toml::Value)> = axes
        .iter()
        .zip(picks)
        .map(|(a, &k)| (a, &a.values[k]))
        .collect();
    if let Some(((axis, value), k)) = pairs.iter().zip(picks).find(|((a, _), _)| a.path == field) {
        let reason = format!("{reason} ({field} = {value} in job {index})");
        return Error::input(file, format!("grid.{}[{k}]", axis.key), reason);
    }
    let combo: Vec<String> = pairs
        .iter()
        .map(|(a, v)| format!("{} = {v}", a.key))
        .collect();
    Error::input(
        file,
        field,
        format!("{reason} (in job {index}: {})", combo.join(", ")),
    )
}

/// Sets the field at a dotted path in a value tree, creating the tables on the way.
pub(crate) fn set_path(raw: &mut toml::Value, path: &str, value: toml::Value) {
    let mut node = raw;
    let mut parts = path.split('.').peekable();
    while let Some(part) = parts.next() {
        let table = match node {
            toml::Value::Table(t) => t,
            other => {
                *other = toml::Value::Table(toml::Table::new());
                other.as_table_mut().expect("just made a table")
            }
        };
        if parts.peek().is_none() {
            table.insert(part.to_owned(), value);
            return;
        }
        node = table
            .entry(part.to_owned())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combination_counts_like_digits_with_the_last_axis_fastest() {
        let lengths = [2, 3];
        let all: Vec<Vec<usize>> = (0..6).map(|i| combination(i, &lengths)).collect();
        assert_eq!(all, [[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [1, 2]]);
        assert_eq!(combination(0, &[]), Vec::<usize>::new());
    }

    #[test]
    fn column_names() {
        assert_eq!(swept_column_name("vehicle.speed_kmh"), "speed_kmh");
        assert_eq!(swept_column_name("contact.model"), "contact");
        assert_eq!(swept_column_name("move"), "move");
        assert_eq!(
            swept_column_name("track.pad_stiffness_kn_per_mm"),
            "track_pad_stiffness_kn_per_mm"
        );
    }

    #[test]
    fn set_path_creates_missing_tables() {
        let mut raw = toml::Value::Table(toml::Table::new());
        set_path(&mut raw, "track.bays", toml::Value::Integer(10));
        assert_eq!(raw["track"]["bays"].as_integer(), Some(10));
    }
}
