//! Grid axes given as a table instead of a list: values drawn from a distribution with a
//! seeded generator (a *sampled* axis), or the profile files of a folder.
//!
//! ```toml
//! [grid]
//! "vehicle.lateral_shift_mm" = { normal = { mean = 0, sd = 2.5 }, n = 50, seed = 7 }
//! "track.pad_stiffness_kn_per_mm" = { uniform = { low = 100, high = 300 }, n = 20, seed = 1 }
//! "vehicle.static_load_kn" = { lognormal = { mu = 4.6, sigma = 0.1 }, n = 20, seed = 2 }
//! "vehicle.wheel_profile" = { choice = { values = ["S1002", "worn.prw"], weights = [3, 1] }, n = 40, seed = 3 }
//! "vehicle.wheel_profile" = { folder = "profiles" }
//! ```
//!
//! **Draws.** Draw k (k = 0 … n−1) of an axis is the k-th value of one stream of the
//! ChaCha8 generator seeded with `seed` (`rand_chacha::ChaCha8Rng::seed_from_u64`; ChaCha's
//! output is defined bit for bit by its specification, the same on every platform), turned
//! into a value by `rand_distr`: `normal` N(mean, sd²) (ziggurat method), `uniform` on
//! [low, high), `lognormal` exp(N(μ, σ²)) (μ, σ of the logarithm: median e^μ), `choice` one
//! of `values` with probability weightᵢ/Σweight (equal weights when `weights` is left out).
//! The draws are made once per study, before any job, so they do not depend on the thread
//! count; the same file gives the same draws with the same lock file's crate versions
//! (`rand_distr` states no value stability across its major versions).
//!
//! **Jobs.** A sampled axis crosses the other axes like a list of its n draws, in draw
//! order. Draws may repeat (always possible for `choice`): each draw is its own job, told
//! apart by its *sample index* k, which the job id hashes after the parameters
//! ([`super::jobid::job_id_sampled`]) and which `runs.parquet` stores beside the drawn value
//! (`<column>_sample`).
//!
//! **Folders.** `{ folder = "dir" }` lists the profile files of a folder (relative to the
//! study file), sorted by name: SIMPACK `.prw`/`.prr`, CONTACT `.prf` and CSV tables; a
//! plain list axis of those paths (not sampled).

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value as Json;

use super::suggest;
use crate::{Error, Result};

/// The distribution of a sampled axis.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Distribution {
    Normal {
        mean: f64,
        sd: f64,
    },
    Uniform {
        low: f64,
        high: f64,
    },
    LogNormal {
        mu: f64,
        sigma: f64,
    },
    Choice {
        values: Vec<toml::Value>,
        weights: Vec<f64>,
    },
}

/// A sampled axis: n draws of a distribution from a seed.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Sampling {
    pub distribution: Distribution,
    pub n: usize,
    pub seed: u64,
}

/// What a table-valued grid key stands for.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum AxisTable {
    Sampled(Sampling),
    /// The profile files of a folder, as paths written like the folder (not resolved).
    Files(Vec<String>),
}

/// The distribution kinds, in the order error messages list them.
pub(crate) const KINDS: [&str; 4] = ["normal", "uniform", "lognormal", "choice"];
/// Extensions of the profile files a `folder` axis lists.
const PROFILE_EXTENSIONS: [&str; 5] = ["prw", "prr", "prf", "csv", "txt"];

struct Ctx<'a> {
    origin: &'a str,
    field: &'a str,
}

impl Ctx<'_> {
    fn bad(&self, sub: &str, reason: impl Into<String>) -> Error {
        let field = if sub.is_empty() {
            self.field.to_owned()
        } else {
            format!("{}.{sub}", self.field)
        };
        Error::input(self.origin, field, reason)
    }

    fn number(&self, t: &toml::Table, key: &str, sub: &str) -> Result<f64> {
        let at = format!("{sub}.{key}");
        match t.get(key) {
            Some(toml::Value::Float(x)) if x.is_finite() => Ok(*x),
            Some(toml::Value::Integer(i)) => Ok(*i as f64),
            Some(other) => Err(self.bad(&at, format!("expected a finite number, found {other}"))),
            None => Err(self.bad(&at, "missing")),
        }
    }

    fn only(&self, t: &toml::Table, allowed: &[&str], sub: &str) -> Result<()> {
        for key in t.keys() {
            if !allowed.contains(&key.as_str()) {
                let hint = suggest::nearest(key, allowed.iter().copied())
                    .map_or(String::new(), |b| format!("; did you mean `{b}`?"));
                let at = if sub.is_empty() {
                    key.clone()
                } else {
                    format!("{sub}.{key}")
                };
                return Err(self.bad(
                    &at,
                    format!("unknown field (expected {}){hint}", allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }
}

/// Whether a table in `[grid]` is an axis (a sampled axis or a folder), not the dotted
/// keys of a table (`vehicle.speed_kmh = [..]` unquoted).
pub(crate) fn is_axis_table(t: &toml::Table) -> bool {
    t.keys()
        .any(|k| KINDS.contains(&k.as_str()) || matches!(k.as_str(), "n" | "seed" | "folder"))
}

/// Reads a table-valued grid key (`field` = `grid.<key>`); `leaf` is the schema of the
/// swept field, `dir` the study's folder (for `folder`).
pub(crate) fn parse_axis_table(
    table: &toml::Table,
    leaf: &Json,
    dir: &Path,
    origin: &str,
    field: &str,
) -> Result<AxisTable> {
    let cx = Ctx { origin, field };
    if let Some(folder) = table.get("folder") {
        cx.only(table, &["folder"], "")?;
        let Some(folder) = folder.as_str() else {
            return Err(cx.bad("folder", format!("expected a path, found {folder}")));
        };
        if leaf.get("type").and_then(Json::as_str) != Some("string") {
            return Err(cx.bad("folder", "a folder of files can only sweep a file field"));
        }
        return list_folder(folder, dir, &cx).map(AxisTable::Files);
    }
    let kinds: Vec<&str> = KINDS
        .iter()
        .copied()
        .filter(|k| table.contains_key(*k))
        .collect();
    let kind = match kinds.as_slice() {
        [k] => *k,
        [] => {
            let unknown = table
                .keys()
                .find(|k| !matches!(k.as_str(), "n" | "seed"))
                .map(String::as_str);
            let hint = unknown
                .and_then(|u| suggest::nearest(u, KINDS))
                .map_or(String::new(), |b| format!("; did you mean `{b}`?"));
            let found = unknown.map_or("none".to_owned(), |u| format!("`{u}`"));
            return Err(cx.bad(
                "",
                format!(
                    "a grid table needs one distribution ({}) or `folder`, found {found}{hint}",
                    KINDS.join(", ")
                ),
            ));
        }
        more => {
            return Err(cx.bad(
                "",
                format!("one distribution per axis, found {}", more.join(" and ")),
            ))
        }
    };
    cx.only(table, &[kind, "n", "seed"], "")?;
    let n = match table.get("n") {
        Some(toml::Value::Integer(n)) if *n >= 1 => *n as usize,
        Some(other) => {
            return Err(cx.bad(
                "n",
                format!("the number of draws must be at least 1, found {other}"),
            ))
        }
        None => return Err(cx.bad("n", "missing: the number of draws, e.g. n = 50")),
    };
    let seed = match table.get("seed") {
        Some(toml::Value::Integer(s)) if *s >= 0 => *s as u64,
        Some(other) => {
            return Err(cx.bad("seed", format!("expected a non-negative integer, found {other}")))
        }
        None => {
            return Err(cx.bad(
                "seed",
                "missing: a sampled axis needs a seed (any non-negative integer, e.g. seed = 7), so that a rerun draws the same values",
            ))
        }
    };
    let Some(params) = table[kind].as_table() else {
        return Err(cx.bad(kind, format!("expected a table, found {}", table[kind])));
    };
    let numeric = leaf.get("type").and_then(Json::as_str) == Some("number");
    if kind != "choice" && !numeric {
        return Err(cx.bad(
            kind,
            "draws decimal numbers, but the field is not a decimal number; use `choice` over a list",
        ));
    }
    let distribution = match kind {
        "normal" => {
            cx.only(params, &["mean", "sd"], kind)?;
            let (mean, sd) = (
                cx.number(params, "mean", kind)?,
                cx.number(params, "sd", kind)?,
            );
            if sd <= 0.0 {
                return Err(cx.bad("normal.sd", format!("must be positive, found {sd}")));
            }
            Distribution::Normal { mean, sd }
        }
        "uniform" => {
            cx.only(params, &["low", "high"], kind)?;
            let (low, high) = (
                cx.number(params, "low", kind)?,
                cx.number(params, "high", kind)?,
            );
            if high <= low {
                return Err(cx.bad(
                    "uniform.high",
                    format!("must be above low = {low}, found {high}"),
                ));
            }
            Distribution::Uniform { low, high }
        }
        "lognormal" => {
            cx.only(params, &["mu", "sigma"], kind)?;
            let (mu, sigma) = (
                cx.number(params, "mu", kind)?,
                cx.number(params, "sigma", kind)?,
            );
            if sigma <= 0.0 {
                return Err(cx.bad(
                    "lognormal.sigma",
                    format!("must be positive, found {sigma}"),
                ));
            }
            Distribution::LogNormal { mu, sigma }
        }
        _ => choice(params, &cx)?,
    };
    Ok(AxisTable::Sampled(Sampling {
        distribution,
        n,
        seed,
    }))
}

fn choice(params: &toml::Table, cx: &Ctx) -> Result<Distribution> {
    cx.only(params, &["values", "weights"], "choice")?;
    let Some(values) = params.get("values").and_then(toml::Value::as_array) else {
        return Err(cx.bad(
            "choice.values",
            "missing: the list of values to choose from",
        ));
    };
    if values.is_empty() {
        return Err(cx.bad("choice.values", "an empty list has nothing to choose"));
    }
    let weights = match params.get("weights") {
        None => vec![1.0; values.len()],
        Some(toml::Value::Array(w)) => {
            if w.len() != values.len() {
                return Err(cx.bad(
                    "choice.weights",
                    format!("{} weights for {} values", w.len(), values.len()),
                ));
            }
            let mut out = Vec::with_capacity(w.len());
            for (i, x) in w.iter().enumerate() {
                let x = match x {
                    toml::Value::Float(x) => *x,
                    toml::Value::Integer(i) => *i as f64,
                    _ => f64::NAN,
                };
                if !(x.is_finite() && x >= 0.0) {
                    return Err(cx.bad(
                        &format!("choice.weights[{i}]"),
                        "must be a non-negative number",
                    ));
                }
                out.push(x);
            }
            if out.iter().sum::<f64>() <= 0.0 {
                return Err(cx.bad("choice.weights", "at least one weight must be positive"));
            }
            out
        }
        Some(other) => {
            return Err(cx.bad("choice.weights", format!("expected a list, found {other}")))
        }
    };
    Ok(Distribution::Choice {
        values: values.clone(),
        weights,
    })
}

/// The profile files of `folder` (relative to `dir`), sorted, written as `folder/<name>`.
fn list_folder(folder: &str, dir: &Path, cx: &Ctx) -> Result<Vec<String>> {
    let full = super::resolve::resolve_path(dir, folder);
    let entries = std::fs::read_dir(&full).map_err(|e| {
        cx.bad(
            "folder",
            format!(
                "cannot list {}: {e} (relative paths start at the study file's folder)",
                full.display()
            ),
        )
    })?;
    let mut names: Vec<String> = Vec::new();
    for e in entries {
        let e = e.map_err(|e| cx.bad("folder", format!("{}: {e}", full.display())))?;
        let path = e.path();
        let ext = path
            .extension()
            .and_then(|x| x.to_str())
            .map(str::to_ascii_lowercase);
        if path.is_file() && ext.is_some_and(|x| PROFILE_EXTENSIONS.contains(&x.as_str())) {
            names.push(e.file_name().to_string_lossy().into_owned());
        }
    }
    if names.is_empty() {
        return Err(cx.bad(
            "folder",
            format!(
                "{} holds no profile files (.{})",
                full.display(),
                PROFILE_EXTENSIONS.join(", .")
            ),
        ));
    }
    names.sort();
    let base = folder.trim_end_matches('/');
    Ok(names.into_iter().map(|n| format!("{base}/{n}")).collect())
}

impl Sampling {
    /// The n draws, in draw order (module docs).
    pub fn draw(&self) -> Vec<toml::Value> {
        use rand_distr::{Distribution as _, LogNormal, Normal, Uniform};
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let floats =
            |d: &dyn Fn(&mut ChaCha8Rng) -> f64, rng: &mut ChaCha8Rng| -> Vec<toml::Value> {
                (0..self.n).map(|_| toml::Value::Float(d(rng))).collect()
            };
        match &self.distribution {
            Distribution::Normal { mean, sd } => {
                let d = Normal::new(*mean, *sd).expect("sd checked positive");
                floats(&|r| d.sample(r), &mut rng)
            }
            Distribution::Uniform { low, high } => {
                let d = Uniform::new(*low, *high).expect("low < high checked");
                floats(&|r| d.sample(r), &mut rng)
            }
            Distribution::LogNormal { mu, sigma } => {
                let d = LogNormal::new(*mu, *sigma).expect("sigma checked positive");
                floats(&|r| d.sample(r), &mut rng)
            }
            Distribution::Choice { values, weights } => {
                let d = rand::distr::weighted::WeightedIndex::new(weights)
                    .expect("weights checked non-negative with a positive sum");
                (0..self.n)
                    .map(|_| values[rng.sample(&d)].clone())
                    .collect()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str, leaf: Json) -> Result<AxisTable> {
        let t: toml::Table = format!("a = {text}").parse().unwrap();
        parse_axis_table(
            t["a"].as_table().unwrap(),
            &leaf,
            Path::new("."),
            "s.toml",
            "grid.vehicle.lateral_shift_mm",
        )
    }

    fn number() -> Json {
        serde_json::json!({"type": "number"})
    }

    fn sampled(text: &str) -> Sampling {
        match parse(text, number()).unwrap() {
            AxisTable::Sampled(s) => s,
            other => panic!("{other:?}"),
        }
    }

    fn floats(s: &Sampling) -> Vec<f64> {
        s.draw().iter().map(|v| v.as_float().unwrap()).collect()
    }

    /// Mean and standard deviation of the values.
    fn moments(x: &[f64]) -> (f64, f64) {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let v = x.iter().map(|a| (a - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, v.sqrt())
    }

    #[test]
    fn same_seed_same_draws_other_seed_other_draws() {
        let a = sampled("{ normal = { mean = 0, sd = 2.5 }, n = 50, seed = 7 }");
        let b = sampled("{ normal = { mean = 0, sd = 2.5 }, n = 50, seed = 7 }");
        let c = sampled("{ normal = { mean = 0, sd = 2.5 }, n = 50, seed = 8 }");
        assert_eq!(a.draw(), b.draw());
        assert_ne!(a.draw(), c.draw());
        // A longer draw starts with the shorter one: draw k does not depend on n.
        let long = sampled("{ normal = { mean = 0, sd = 2.5 }, n = 80, seed = 7 }");
        assert_eq!(long.draw()[..50], a.draw()[..]);
    }

    #[test]
    fn the_stream_is_chacha8_of_the_seed() {
        // ChaCha8 is specified bit for bit: the first uniform draw from seed 7 is fixed by
        // the algorithm, not by this build. Checked against the generator directly, so a
        // change of generator or of its seeding shows here.
        let s = sampled("{ uniform = { low = 0, high = 1 }, n = 3, seed = 7 }");
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let d = rand_distr::Uniform::new(0.0, 1.0).unwrap();
        let direct: Vec<f64> = (0..3).map(|_| rng.sample(d)).collect();
        assert_eq!(floats(&s), direct);
    }

    #[test]
    fn sample_moments_within_their_standard_errors() {
        let n = 10_000.0_f64;
        // Normal: the mean within 4 standard errors sd/√n, the sd within 4·sd/√(2n).
        let (m, sd) = moments(&floats(&sampled(
            "{ normal = { mean = 1.5, sd = 2.5 }, n = 10000, seed = 1 }",
        )));
        assert!((m - 1.5).abs() < 4.0 * 2.5 / n.sqrt(), "{m}");
        assert!((sd - 2.5).abs() < 4.0 * 2.5 / (2.0 * n).sqrt(), "{sd}");
        // Uniform on [−2, 6): mean 2, sd 8/√12.
        let x = floats(&sampled(
            "{ uniform = { low = -2, high = 6 }, n = 10000, seed = 2 }",
        ));
        assert!(x.iter().all(|&v| (-2.0..6.0).contains(&v)));
        let (m, sd) = moments(&x);
        let s0 = 8.0 / 12f64.sqrt();
        assert!((m - 2.0).abs() < 4.0 * s0 / n.sqrt(), "{m}");
        assert!((sd - s0).abs() < 4.0 * s0 / (2.0 * n).sqrt(), "{sd}");
        // Lognormal: the logarithms are N(μ, σ²).
        let logs: Vec<f64> = floats(&sampled(
            "{ lognormal = { mu = 0.3, sigma = 0.4 }, n = 10000, seed = 3 }",
        ))
        .iter()
        .map(|v| v.ln())
        .collect();
        let (m, sd) = moments(&logs);
        assert!((m - 0.3).abs() < 4.0 * 0.4 / n.sqrt(), "{m}");
        assert!((sd - 0.4).abs() < 4.0 * 0.4 / (2.0 * n).sqrt(), "{sd}");
    }

    #[test]
    fn choice_weights_are_respected() {
        let s = sampled(
            r#"{ choice = { values = ["a", "b", "c"], weights = [1, 3, 0] }, n = 10000, seed = 4 }"#,
        );
        let draws = s.draw();
        let share = |x: &str| draws.iter().filter(|v| v.as_str() == Some(x)).count() as f64 / 1e4;
        // Binomial standard error √(p(1−p)/n) = 0.0043 for p = 1/4.
        assert!((share("a") - 0.25).abs() < 4.0 * 0.0044, "{}", share("a"));
        assert!((share("b") - 0.75).abs() < 4.0 * 0.0044, "{}", share("b"));
        assert_eq!(share("c"), 0.0, "a zero weight is never drawn");
        // Without weights: equal shares.
        let s = sampled(r#"{ choice = { values = [1.0, 2.0] }, n = 10000, seed = 5 }"#);
        let ones = s
            .draw()
            .iter()
            .filter(|v| v.as_float() == Some(1.0))
            .count() as f64;
        assert!((ones / 1e4 - 0.5).abs() < 4.0 * 0.005);
    }

    #[test]
    fn bad_tables_name_their_field() {
        let err = |text: &str| match parse(text, number()) {
            Err(Error::Input { field, reason, .. }) => format!("{field}: {reason}"),
            other => panic!("{text}: {other:?}"),
        };
        let e = err("{ normal = { mean = 0, sd = -1 }, n = 5, seed = 1 }");
        assert!(
            e.starts_with("grid.vehicle.lateral_shift_mm.normal.sd: must be positive"),
            "{e}"
        );
        let e = err("{ normal = { mean = 0, sd = 1 }, n = 0, seed = 1 }");
        assert!(
            e.starts_with(
                "grid.vehicle.lateral_shift_mm.n: the number of draws must be at least 1"
            ),
            "{e}"
        );
        let e = err("{ gaussian = { mean = 0, sd = 1 }, n = 5, seed = 1 }");
        assert!(
            e.contains("needs one distribution") && e.contains("`gaussian`"),
            "{e}"
        );
        let e = err("{ normal = { mean = 0, sd = 1 }, n = 5 }");
        assert!(
            e.starts_with("grid.vehicle.lateral_shift_mm.seed: missing"),
            "{e}"
        );
        let e = err("{ normal = { mean = 0, sdev = 1 }, n = 5, seed = 1 }");
        assert!(
            e.contains("normal.sdev: unknown field") && e.contains("`sd`"),
            "{e}"
        );
        let e = err("{ uniform = { low = 2, high = 1 }, n = 5, seed = 1 }");
        assert!(
            e.starts_with("grid.vehicle.lateral_shift_mm.uniform.high"),
            "{e}"
        );
        let e = err(r#"{ choice = { values = [1.0, 2.0], weights = [1] }, n = 5, seed = 1 }"#);
        assert!(e.contains("1 weights for 2 values"), "{e}");
        let e = err(r#"{ choice = { values = [1.0], weights = [-1] }, n = 5, seed = 1 }"#);
        assert!(e.contains("choice.weights[0]"), "{e}");
        match parse(
            "{ normal = { mean = 0, sd = 1 }, n = 5, seed = 1 }",
            serde_json::json!({"type": "string"}),
        ) {
            Err(Error::Input { reason, .. }) => {
                assert!(reason.contains("use `choice`"), "{reason}")
            }
            other => panic!("{other:?}"),
        }
    }
}
