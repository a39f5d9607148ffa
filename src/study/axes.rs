//! The axes of `[grid]`: each key resolved to the field it sweeps, each listed value
//! checked against that field's schema, the axes put in their documented order.
//!
//! A key is a shorthand (`speed_kmh`, …; see [`SHORTHANDS`]) or a dotted path to a
//! field of a model table (`track.pad_stiffness_kn_per_mm`); `[study]` and `[grid]`
//! cannot be swept, nor a whole table. An unknown key gets the nearest valid one as a
//! suggestion: among the named table's fields when the table exists, else among every
//! shorthand, path and field name. Integers listed for a decimal field become floats,
//! so that `100` and `100.0` are the same value (and listing both is an error).

use std::path::Path;

use serde_json::Value as Json;

use super::grid::{shorthand_target, SHORTHANDS};
use super::sample::{parse_axis_table, AxisTable};
use super::schema::{field_schema, property_names, study_schema_value};
use super::{suggest, walk};
use crate::{Error, Result};

/// One axis of the grid: a field and its values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    /// The key as written in `[grid]`.
    pub key: String,
    /// The field's dotted path.
    pub path: String,
    /// Its values, in the file's order, integers turned to floats for decimal fields; for
    /// a sampled axis the draws in draw order ([`super::sample`]).
    pub values: Vec<toml::Value>,
    /// A sampled axis: job k's value is draw k, and k is part of the job's identity.
    pub sampled: bool,
}

/// Rewrites `[grid]` with dotted keys: an unquoted `track.bays = [..]` in `[grid]` is a
/// nested table to TOML, but means the same as `"track.bays" = [..]`.
pub(crate) fn flatten_grid(raw: &mut toml::Value, origin: &str) -> Result<()> {
    let Some(toml::Value::Table(grid)) = raw.get_mut("grid") else {
        return Ok(());
    };
    if !grid.values().any(|v| {
        v.as_table()
            .is_some_and(|t| !super::sample::is_axis_table(t))
    }) {
        return Ok(());
    }
    let mut flat = toml::Table::new();
    flatten_into("", std::mem::take(grid), &mut flat, origin)?;
    *grid = flat;
    Ok(())
}

fn flatten_into(
    prefix: &str,
    table: toml::Table,
    out: &mut toml::Table,
    origin: &str,
) -> Result<()> {
    for (key, value) in table {
        let key = walk::join(prefix, &key);
        let axis_table = value.as_table().is_some_and(super::sample::is_axis_table);
        if let (toml::Value::Table(inner), false) = (&value, axis_table) {
            flatten_into(&key, inner.clone(), out, origin)?;
        } else if out.insert(key.clone(), value).is_some() {
            let reason = "given twice (once quoted, once as dotted keys)";
            return Err(Error::input(origin, format!("grid.{key}"), reason));
        }
    }
    Ok(())
}

/// Resolves and checks the `[grid]` of a raw study tree: each key to its field, each
/// value against that field's schema; returns the axes in the documented order.
/// Table-valued keys are sampled axes or folders of files ([`super::sample`], `dir` the
/// study's folder).
pub(crate) fn grid_axes(raw: &toml::Value, origin: &str, dir: &Path) -> Result<Vec<Axis>> {
    let root = study_schema_value();
    let Some(grid) = raw.get("grid") else {
        return Ok(Vec::new());
    };
    let Some(grid) = grid.as_table() else {
        return Err(Error::input(
            origin,
            "grid",
            format!("expected a table, found {}", walk::describe(grid)),
        ));
    };
    let walker = walk::Walker { root, origin };
    let mut axes: Vec<Axis> = Vec::with_capacity(grid.len());
    for (key, list) in grid {
        let field = format!("grid.{key}");
        let path = resolve_key(root, key).map_err(|reason| Error::input(origin, &field, reason))?;
        if let Some(other) = axes.iter().find(|a| a.path == path) {
            return Err(Error::input(
                origin,
                &field,
                format!("`{key}` and `{}` both sweep {path}; keep one", other.key),
            ));
        }
        let leaf = field_schema(root, &path).expect("resolve_key returns existing paths");
        let leaf = super::schema::deref(root, leaf);
        let (items, sampled) = match list {
            toml::Value::Array(items) => (items.clone(), false),
            toml::Value::Table(t) => match parse_axis_table(t, leaf, dir, origin, &field)? {
                AxisTable::Sampled(s) => (s.draw(), true),
                AxisTable::Files(files) => {
                    (files.into_iter().map(toml::Value::String).collect(), false)
                }
            },
            other => {
                return Err(Error::input(
                    origin,
                    &field,
                    format!(
                        "expected a list, or a table of a sampled axis or a folder, found {}",
                        walk::describe(other)
                    ),
                ))
            }
        };
        if items.is_empty() {
            return Err(Error::input(
                origin,
                &field,
                "an empty list gives no jobs; list at least one value",
            ));
        }
        let mut values: Vec<toml::Value> = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            let at = if sampled {
                format!("{field} (draw {i})")
            } else {
                format!("{field}[{i}]")
            };
            walker.check(leaf, item, &at)?;
            let value = normalise(leaf, item);
            if !sampled {
                if let Some(j) = values.iter().position(|v| *v == value) {
                    return Err(Error::input(
                        origin,
                        format!("{field}[{i}]"),
                        format!("the value {value} is listed twice (also at [{j}])"),
                    ));
                }
            }
            values.push(value);
        }
        axes.push(Axis {
            key: key.clone(),
            path,
            values,
            sampled,
        });
    }
    axes.sort_by_key(|a| axis_rank(&a.path));
    Ok(axes)
}

/// Sort key of an axis: the shorthand fields first in their fixed order, then by path.
fn axis_rank(path: &str) -> (usize, String) {
    let rank = SHORTHANDS
        .iter()
        .position(|(_, p)| *p == path)
        .unwrap_or(SHORTHANDS.len());
    (rank, path.to_owned())
}

/// An integer for a decimal field becomes a float, so that 100 and 100.0 are one value.
fn normalise(leaf: &Json, value: &toml::Value) -> toml::Value {
    let decimal = leaf.get("type").and_then(Json::as_str) == Some("number");
    match value {
        toml::Value::Integer(i) if decimal => toml::Value::Float(*i as f64),
        other => other.clone(),
    }
}

/// The dotted path of the field a grid key sweeps, or why there is none.
fn resolve_key(root: &Json, key: &str) -> std::result::Result<String, String> {
    if let Some(path) = shorthand_target(key) {
        return Ok(path.to_owned());
    }
    let tables: Vec<&str> = property_names(root)
        .into_iter()
        .filter(|t| !matches!(*t, "grid" | "study"))
        .collect();
    let (table, rest) = key.split_once('.').unwrap_or((key, ""));
    if table == "study" || table == "grid" {
        return Err(format!(
            "[{table}] cannot be swept: it does not describe the model"
        ));
    }
    match field_schema(root, key) {
        Some(node) if node.get("properties").is_none() => return Ok(key.to_owned()),
        Some(node) => {
            let example = property_names(node)
                .first()
                .map_or(String::new(), |f| format!(", e.g. `{key}.{f}`"));
            return Err(format!(
                "`{key}` is a whole table; sweep one of its fields{example}"
            ));
        }
        None => {}
    }
    // Unknown: suggest among the fields of the named table, or among every sweepable name.
    let leaves = leaf_paths(root, &tables);
    let suggestion = if tables.contains(&table) && !rest.is_empty() {
        let fields: Vec<(&str, &str)> = leaves
            .iter()
            .filter_map(|p| {
                p.strip_prefix(table)?
                    .strip_prefix('.')
                    .map(|f| (f, p.as_str()))
            })
            .collect();
        suggest::nearest(rest, fields.iter().map(|(f, _)| *f)).and_then(|best| {
            fields
                .iter()
                .find(|(f, _)| *f == best)
                .map(|(_, p)| (*p).to_owned())
        })
    } else {
        let mut names: Vec<(String, String)> = SHORTHANDS
            .iter()
            .map(|(k, _)| ((*k).to_owned(), (*k).to_owned()))
            .collect();
        for p in &leaves {
            names.push((p.clone(), p.clone()));
            let last = p.rsplit('.').next().unwrap_or(p);
            names.push((last.to_owned(), p.clone()));
        }
        suggest::nearest(key, names.iter().map(|(n, _)| n.as_str())).and_then(|best| {
            names
                .iter()
                .find(|(n, _)| n == best)
                .map(|(_, p)| p.clone())
        })
    };
    Err(match suggestion {
        Some(best) => format!("unknown grid key `{key}`; did you mean `{best}`?"),
        None => format!(
            "unknown grid key `{key}`; use a shorthand ({}) or the dotted path of a field, e.g. `track.pad_stiffness_kn_per_mm`",
            SHORTHANDS.map(|(k, _)| k).join(", ")),
    })
}

/// Every sweepable field's dotted path.
fn leaf_paths(root: &Json, tables: &[&str]) -> Vec<String> {
    let mut out = Vec::new();
    for table in tables {
        if let Some(node) = field_schema(root, table) {
            out.extend(
                property_names(node)
                    .into_iter()
                    .map(|f| format!("{table}.{f}")),
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_keys_resolve_or_explain() {
        let root = study_schema_value();
        assert_eq!(resolve_key(root, "move").unwrap(), "vehicle.move");
        assert_eq!(resolve_key(root, "track.bays").unwrap(), "track.bays");
        let r = resolve_key(root, "track.pad_stifness_kn_per_mm").unwrap_err();
        assert!(
            r.ends_with("did you mean `track.pad_stiffness_kn_per_mm`?"),
            "{r}"
        );
        let r = resolve_key(root, "pad_stiffness_kn_per_mm").unwrap_err();
        assert!(
            r.ends_with("did you mean `track.pad_stiffness_kn_per_mm`?"),
            "{r}"
        );
        let r = resolve_key(root, "sped_kmh").unwrap_err();
        assert!(r.ends_with("did you mean `speed_kmh`?"), "{r}");
        assert!(resolve_key(root, "track")
            .unwrap_err()
            .contains("whole table"));
        assert!(resolve_key(root, "study.name")
            .unwrap_err()
            .contains("cannot be swept"));
    }
}
