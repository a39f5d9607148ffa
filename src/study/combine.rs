//! The jobs of a grid assembled table by table: each swept table deserialised and put in
//! canonical form once per distinct combination of its own axes, not once per job.
//!
//! Serde deserialises a [`StudyFile`] table by table: its `[vehicle]` is
//! `VehicleConfig::deserialize` of the file's `vehicle` table, whatever the other tables
//! hold. So a table that no axis sweeps is the file's for every job, and a swept table
//! depends only on the values of its own axes. Likewise the canonical parameters that the
//! job id hashes ([`jobid::canonical_parameters`]: the study without `study` and `grid`,
//! object keys sorted) are `{` followed by the members `"<table>":<canonical table>` of
//! the tables in sorted order, joined by commas, and `}`.
//!
//! Per swept table this keeps the typed table and its member for each combination of its
//! axes' values: all of them when there are at most [`CACHE_MAX`] combinations, else the
//! last one (the last axis varies fastest, so the tables of the slower axes change
//! rarely). The id's hasher state after each table is kept too: BLAKE3 hashes a stream, so
//! a job that changes only the later tables hashes only those. The ids equal
//! [`jobid::job_id`] of the assembled study (tests below compare them); a table that does
//! not deserialise is left to the caller, which builds the whole study the slow way and
//! so reports the error as before.

use serde_json::Value as Json;

use super::axes::Axis;
use super::config::{
    ContactConfig, CrossingConfig, SimulationConfig, StudyFile, TrackConfig, VehicleConfig,
};
use super::jobid;
use super::noise::NoiseConfig;

/// The tables a grid may sweep, in the sorted order of the canonical parameters.
const TABLES: [&str; 6] = [
    "contact",
    "crossing",
    "noise",
    "simulation",
    "track",
    "vehicle",
];

/// Tables with at most this many combinations of their axes' values keep every one.
const CACHE_MAX: usize = 4096;

/// One typed table of a study.
#[derive(Debug, Clone)]
enum Typed {
    Contact(ContactConfig),
    Crossing(CrossingConfig),
    Noise(NoiseConfig),
    Simulation(SimulationConfig),
    Track(TrackConfig),
    Vehicle(VehicleConfig),
}

impl Typed {
    /// Deserialises table `name` from its raw value; None if it does not deserialise.
    fn from_raw(name: &str, raw: toml::Value) -> Option<Self> {
        Some(match name {
            "contact" => Self::Contact(raw.try_into().ok()?),
            "crossing" => Self::Crossing(raw.try_into().ok()?),
            "noise" => Self::Noise(raw.try_into().ok()?),
            "simulation" => Self::Simulation(raw.try_into().ok()?),
            "track" => Self::Track(raw.try_into().ok()?),
            "vehicle" => Self::Vehicle(raw.try_into().ok()?),
            _ => return None,
        })
    }

    /// The table as serde_json serialises it (the same value as inside the whole study).
    fn json(&self) -> Json {
        let value = match self {
            Self::Contact(t) => serde_json::to_value(t),
            Self::Crossing(t) => serde_json::to_value(t),
            Self::Noise(t) => serde_json::to_value(t),
            Self::Simulation(t) => serde_json::to_value(t),
            Self::Track(t) => serde_json::to_value(t),
            Self::Vehicle(t) => serde_json::to_value(t),
        };
        value.expect("a study table serialises to JSON")
    }

    /// Puts the table into `file`.
    fn install(&self, file: &mut StudyFile) {
        match self {
            Self::Contact(t) => file.contact = t.clone(),
            Self::Crossing(t) => file.crossing = t.clone(),
            Self::Noise(t) => file.noise = t.clone(),
            Self::Simulation(t) => file.simulation = t.clone(),
            Self::Track(t) => file.track = t.clone(),
            Self::Vehicle(t) => file.vehicle = t.clone(),
        }
    }
}

/// A swept table for one combination of its axes' values.
#[derive(Debug, Clone)]
struct Entry {
    table: Typed,
    /// Its member of the canonical parameters.
    member: String,
}

/// A table that some axes sweep.
#[derive(Debug)]
struct Swept {
    /// Position in [`TABLES`].
    slot: usize,
    /// The grid axes in this table (indices into the axes), slowest first.
    axes: Vec<usize>,
    /// `{ <name>: <the file's table> }`, the swept values are written into a copy.
    raw: toml::Value,
    /// Every combination's entry (at most [`CACHE_MAX`]), or empty: only `last` is kept.
    all: Vec<Option<Entry>>,
    last: Option<(usize, Entry)>,
}

impl Swept {
    /// The number of the combination of this table's axes in job `picks`.
    fn key(&self, picks: &[usize], lengths: &[usize]) -> usize {
        self.axes
            .iter()
            .fold(0, |acc, &a| acc * lengths[a] + picks[a])
    }

    /// Makes the entry of combination `key` available; false if the table does not
    /// deserialise.
    fn prepare(&mut self, key: usize, picks: &[usize], axes: &[Axis]) -> bool {
        let cached = match self.all.get(key) {
            Some(slot) => slot.is_some(),
            None => self.last.as_ref().is_some_and(|(k, _)| *k == key),
        };
        if cached {
            return true;
        }
        let name = TABLES[self.slot];
        let mut raw = self.raw.clone();
        for &a in &self.axes {
            let axis = &axes[a];
            super::grid::set_path(&mut raw, &axis.path, axis.values[picks[a]].clone());
        }
        let Some(table) = raw
            .as_table_mut()
            .and_then(|t| t.remove(name))
            .and_then(|t| Typed::from_raw(name, t))
        else {
            return false;
        };
        let member = jobid::canonical_table_member(name, &table.json());
        let entry = Entry { table, member };
        match self.all.get_mut(key) {
            Some(slot) => *slot = Some(entry),
            None => self.last = Some((key, entry)),
        }
        true
    }

    fn entry(&self, key: usize) -> &Entry {
        let found = match self.all.get(key) {
            Some(slot) => slot.as_ref(),
            None => self.last.as_ref().map(|(_, e)| e),
        };
        found.expect("prepared before use")
    }
}

/// Builds the jobs of one grid (module docs).
#[derive(Debug)]
pub(crate) struct Combiner {
    /// The file's study, grid empty: every job starts from it.
    base: StudyFile,
    /// Each table's member of the canonical parameters for the unswept tables.
    members: Vec<String>,
    swept: Vec<Swept>,
    lengths: Vec<usize>,
    /// The combination each swept table had in the previous job.
    previous: Vec<Option<usize>>,
    /// `hashers[k]`: the id's hasher after `{` and the members of the tables before slot k.
    hashers: Vec<blake3::Hasher>,
}

impl Combiner {
    /// The combiner of `axes` over `base` (the file's study, grid empty) and `raw` (the
    /// file's value tree without `[grid]`); None if the study has tables other than
    /// [`TABLES`] (the caller then builds every job the slow way).
    pub fn new(base: &StudyFile, raw: &toml::Value, axes: &[Axis]) -> Option<Self> {
        let mut params = serde_json::to_value(base).ok()?;
        let object = params.as_object_mut()?;
        object.remove("study");
        object.remove("grid");
        let mut names: Vec<&str> = object.keys().map(String::as_str).collect();
        names.sort_unstable();
        if names != TABLES {
            return None;
        }
        let members: Vec<String> = TABLES
            .iter()
            .map(|name| jobid::canonical_table_member(name, &object[*name]))
            .collect();
        let mut swept: Vec<Swept> = Vec::new();
        for (a, axis) in axes.iter().enumerate() {
            let name = axis.path.split('.').next().unwrap_or("");
            let slot = TABLES.iter().position(|t| *t == name)?;
            match swept.iter_mut().find(|s| s.slot == slot) {
                Some(s) => s.axes.push(a),
                None => {
                    let own = raw
                        .get(name)
                        .cloned()
                        .unwrap_or_else(|| toml::Value::Table(toml::Table::new()));
                    let mut wrapper = toml::Table::new();
                    wrapper.insert(name.to_owned(), own);
                    swept.push(Swept {
                        slot,
                        axes: vec![a],
                        raw: toml::Value::Table(wrapper),
                        all: Vec::new(),
                        last: None,
                    });
                }
            }
        }
        let lengths: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
        for s in &mut swept {
            let combos = s
                .axes
                .iter()
                .try_fold(1usize, |acc, &a| acc.checked_mul(lengths[a]));
            if let Some(n) = combos.filter(|&n| n <= CACHE_MAX) {
                s.all = vec![None; n];
            }
        }
        swept.sort_by_key(|s| s.slot);
        // The states of the file's own tables; a job rehashes from its first swept one.
        let mut hasher = jobid::id_hasher();
        hasher.update(b"{");
        let mut hashers = vec![hasher.clone()];
        for (slot, member) in members.iter().enumerate() {
            if slot > 0 {
                hasher.update(b",");
            }
            hasher.update(member.as_bytes());
            hashers.push(hasher.clone());
        }
        Some(Self {
            base: base.clone(),
            members,
            previous: vec![None; swept.len()],
            swept,
            lengths,
            hashers,
        })
    }

    /// The study and id of the job that takes value `picks[k]` of axis k; None if a swept
    /// table does not deserialise.
    /// `samples`: the job's sampled-axis indices, hashed after the parameters.
    pub fn job(
        &mut self,
        picks: &[usize],
        axes: &[Axis],
        samples: &[(String, usize)],
    ) -> Option<(StudyFile, String)> {
        // The first slot whose member differs from the previous job's: hash from there.
        let mut first_changed = TABLES.len();
        for (i, s) in self.swept.iter_mut().enumerate() {
            let key = s.key(picks, &self.lengths);
            if !s.prepare(key, picks, axes) {
                self.previous[i] = None;
                return None;
            }
            if self.previous[i] != Some(key) {
                first_changed = first_changed.min(s.slot);
                self.previous[i] = Some(key);
            }
        }
        let member = |slot: usize| -> &str {
            match self
                .swept
                .iter()
                .zip(&self.previous)
                .find(|(s, _)| s.slot == slot)
            {
                Some((s, Some(key))) => &s.entry(*key).member,
                _ => &self.members[slot],
            }
        };
        let mut hashers = std::mem::take(&mut self.hashers);
        for slot in first_changed..TABLES.len() {
            let mut next = hashers[slot].clone();
            if slot > 0 {
                next.update(b",");
            }
            next.update(member(slot).as_bytes());
            hashers[slot + 1] = next;
        }
        let mut last = hashers[TABLES.len()].clone();
        self.hashers = hashers;
        last.update(b"}");
        jobid::add_samples(&mut last, samples);
        let id = jobid::id_of(&last);
        let mut file = self.base.clone();
        for (s, key) in self.swept.iter().zip(&self.previous) {
            let key = key.expect("set above");
            s.entry(key).table.install(&mut file);
        }
        Some((file, id))
    }
}

#[cfg(test)]
mod tests {
    use super::super::parse::parse_study_str;
    use super::*;
    use std::path::Path;

    /// Every job built by the combiner against the whole study deserialised from the raw
    /// tree with the job's values, and its id against [`jobid::job_id`].
    fn compare(text: &str) -> usize {
        let loaded = parse_study_str(text, "s.toml", Path::new(".")).unwrap();
        let axes = super::super::axes::grid_axes(&loaded.raw, "s.toml", &loaded.dir).unwrap();
        let mut raw = loaded.raw.clone();
        raw.as_table_mut().unwrap().remove("grid");
        let mut base = loaded.file.clone();
        base.grid.clear();
        let mut combiner = Combiner::new(&base, &raw, &axes).unwrap();
        let lengths: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
        let total: usize = lengths.iter().product();
        for index in 0..total {
            let picks = super::super::grid::combination(index, &lengths);
            let mut whole = raw.clone();
            for (axis, &k) in axes.iter().zip(&picks) {
                super::super::grid::set_path(&mut whole, &axis.path, axis.values[k].clone());
            }
            let expected: StudyFile = whole.try_into().unwrap();
            let (file, id) = combiner.job(&picks, &axes, &[]).unwrap();
            assert_eq!(file, expected, "job {index}");
            assert_eq!(id, jobid::job_id(&expected), "job {index}");
        }
        total
    }

    #[test]
    fn jobs_and_ids_equal_those_of_the_whole_study() {
        assert_eq!(compare("[grid]\nspeed_kmh = [80, 120]\n"), 2);
        // Axes in several tables, two in one table, a nested field, the fastest axis in
        // an early table and the slowest in the last one.
        let n = compare(
            "[track]\nkind = \"lumped\"\n[grid]\nspeed_kmh = [80, 120, 160]\n\
             move = [\"facing\", \"trailing\"]\ncontact = [\"hertz\", \"norm\"]\n\
             \"crossing.kind\" = [\"generic\", \"measured\"]\n\
             \"vehicle.wheel_geometry.rim_width_m\" = [0.13, 0.14]\n\
             \"track.lumped_mass_kg\" = [100, 200]\n\"simulation.output_every\" = [1, 2, 5]\n\
             \"noise.window_s\" = [0.5, 1.0]\n",
        );
        assert_eq!(n, 3 * 2 * 2 * 2 * 2 * 2 * 3 * 2);
    }

    #[test]
    fn a_table_with_more_combinations_than_kept_gives_the_same_jobs() {
        let values: Vec<String> = (0..70).map(|i| format!("{}", 60 + i)).collect();
        let loads: Vec<String> = (0..70).map(|i| format!("{}", 50 + i)).collect();
        let text = format!(
            "[grid]\nspeed_kmh = [{}]\n\"vehicle.static_load_kn\" = [{}]\n",
            values.join(", "),
            loads.join(", ")
        );
        const { assert!(70 * 70 > CACHE_MAX) };
        assert_eq!(compare(&text), 70 * 70);
    }
}
