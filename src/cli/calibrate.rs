//! `railimpact track calibrate`: fits `[track]` fields to measured responses
//! (railimpact::track::calibrate, docs/calibration.md).

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use railimpact::study;
use railimpact::track::calibrate::{self, Calibration, Fit, Positions, Quantity};
use railimpact::Error;

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    study: PathBuf,
    /// A measured response (CSV, or Parquet by `.parquet`): `freq_hz` and `re, im` (or
    /// `re_m_per_n, im_m_per_n` as `track receptance` writes, `re_m_per_ns`, …) or
    /// `magnitude_db` [`phase_deg`]. Repeat for several responses.
    #[arg(long, required = true)]
    measured: Vec<PathBuf>,
    /// Excitation position (m from the TCP) of each `--measured`, in order; once for all.
    /// Default: `crossing.transition_x_m`.
    #[arg(long, allow_hyphen_values = true)]
    x: Vec<f64>,
    /// Response position of each `--measured` (default: its excitation position).
    #[arg(long = "response-x", allow_hyphen_values = true)]
    response_x: Vec<f64>,
    /// Quantity of files whose columns do not state it (re, im, magnitude_db):
    /// receptance, mobility or accelerance; per `--measured` or once for all.
    #[arg(long)]
    quantity: Vec<String>,
    /// Fitted `[track]` fields, comma-separated (default: the pad and ballast stiffness
    /// and damping; the lumped track's mass, stiffness and damping).
    #[arg(long, value_delimiter = ',')]
    fit: Vec<String>,
    /// Bounds of a fitted field, FIELD=LO:HI in its units (default: start ÷ 100 … × 100).
    #[arg(long = "bound", value_name = "FIELD=LO:HI")]
    bounds: Vec<String>,
    /// Measured points below this frequency (Hz) are not fitted.
    #[arg(long, default_value_t = 0.0)]
    fmin: f64,
    /// Measured points above this frequency (Hz) are not fitted.
    #[arg(long, default_value_t = f64::INFINITY)]
    fmax: f64,
    /// Fit the phase as well as the log magnitude.
    #[arg(long)]
    phase: bool,
    /// Minimise by Nelder–Mead alone (default: trust region, Nelder–Mead as its fallback).
    #[arg(long)]
    nelder_mead: bool,
    /// Write the fitted `[track]` table here (TOML).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw measured against fitted to STEM.png and STEM.svg (default: beside `--out`,
    /// with its stem).
    #[arg(long, value_name = "STEM")]
    figure: Option<PathBuf>,
}

fn usage(option: &str, why: impl Into<String>) -> Error {
    Error::input("command line", option, why)
}

/// The value of a per-response option: one each, or one for all, or the default.
fn per_response<T: Copy>(values: &[T], n: usize, option: &str) -> Result<Vec<Option<T>>, Error> {
    match values.len() {
        0 => Ok(vec![None; n]),
        1 => Ok(vec![Some(values[0]); n]),
        k if k == n => Ok(values.iter().map(|v| Some(*v)).collect()),
        k => Err(usage(
            option,
            format!("given {k} times for {n} --measured files: give it once or once per file"),
        )),
    }
}

fn parse_bound(s: &str) -> Result<(String, f64, f64), Error> {
    let bad = || usage("--bound", format!("`{s}` is not FIELD=LO:HI"));
    let (name, range) = s.split_once('=').ok_or_else(bad)?;
    let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
    Ok((name.trim().to_string(), lo, hi))
}

pub fn calibrate(a: CalibrateArgs) -> anyhow::Result<i32> {
    if !(a.fmin >= 0.0 && a.fmax > a.fmin) {
        return Err(usage("--fmin/--fmax", "need 0 ≤ fmin < fmax").into());
    }
    let n = a.measured.len();
    let quantities: Vec<Quantity> = a
        .quantity
        .iter()
        .map(|q| {
            Quantity::parse(q).ok_or_else(|| {
                usage(
                    "--quantity",
                    format!("`{q}`: expected receptance, mobility or accelerance"),
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let quantities = per_response(&quantities, n, "--quantity")?;
    let xs = per_response(&a.x, n, "--x")?;
    let xrs = per_response(&a.response_x, n, "--response-x")?;
    for (opt, v) in [("--x", &a.x), ("--response-x", &a.response_x)] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(usage(opt, "must be a finite position (m from the TCP)").into());
        }
    }
    let bounds: Vec<(String, f64, f64)> = a
        .bounds
        .iter()
        .map(|b| parse_bound(b))
        .collect::<Result<_, _>>()?;
    let loaded = study::load_study(&a.study)?;
    let origin = loaded.origin();
    let mut responses = Vec::new();
    for (k, path) in a.measured.iter().enumerate() {
        let m = calibrate::measured::read(path, quantities[k])?.within(a.fmin, a.fmax);
        let x = xs[k].unwrap_or(loaded.file.crossing.transition_x_m);
        let at = Positions {
            x_excitation: x,
            x_response: xrs[k].unwrap_or(x),
            quantity: m.quantity,
        };
        responses.push((m, at));
    }
    let c = Calibration {
        track: &loaded.file.track,
        study_dir: &loaded.dir,
        origin: &origin,
        fit: a.fit.clone(),
        bounds,
        responses,
        phase: a.phase,
        nelder_mead: a.nelder_mead,
    };
    let started = std::time::Instant::now();
    let fit = calibrate::calibrate(&c)?;
    let elapsed = started.elapsed().as_secs_f64();
    print!("{}", report(&fit, elapsed));
    if let Some(out) = &a.out {
        let text = calibrate::fitted_toml(&fit, &origin)?;
        railimpact::store::write_text_atomic(out, &text)?;
        println!("fitted [track] table: {}", out.display());
    }
    let stem = a
        .figure
        .clone()
        .or_else(|| a.out.as_ref().map(|o| o.with_extension("")));
    if let Some(stem) = stem {
        let dir = stem
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."))
            .to_path_buf();
        let name = stem
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "calibration".into());
        railimpact::plot::calibration::write(&fit, &dir, &name)?;
        println!("figure: {}.png, {}.svg", stem.display(), stem.display());
    }
    Ok(0)
}

/// The text report: fitted fields, correlations, residual per band.
fn report(fit: &Fit, elapsed_s: f64) -> String {
    let mut s = String::new();
    let u = &fit.uncertainty;
    let _ = writeln!(
        s,
        "method: {}; {} iterations, {} model evaluations over {} frequencies, {elapsed_s:.1} s",
        fit.method.name(),
        fit.iterations,
        fit.evaluations,
        fit.frequencies
    );
    let _ = writeln!(
        s,
        "objective (band-weighted dB²): {:.4} at the start, {:.4} fitted; s = {:.3} dB \
         from {} residuals, {} identifiable fields",
        fit.objective_start,
        fit.objective,
        u.s2.sqrt(),
        u.n,
        u.m
    );
    let _ = writeln!(
        s,
        "\n{:<30} {:>12} {:>12} {:>12} {:>8}  bounds",
        "field", "start", "fitted", "std error", "rel %"
    );
    for (i, p) in fit.params.iter().enumerate() {
        let (se, rel) = if u.identifiable[i] {
            (
                format!("{:.4e}", fit.standard_error(i)),
                format!("{:.2}", 100.0 * u.relative_se(i)),
            )
        } else {
            ("—".into(), "—".into())
        };
        let _ = writeln!(
            s,
            "{:<30} {:>12.5e} {:>12.5e} {:>12} {:>8}  {:.4e} … {:.4e}{}",
            p.field.name,
            p.start,
            fit.values[i],
            se,
            rel,
            p.lo,
            p.hi,
            if fit.at_bound[i] { "  AT A BOUND" } else { "" }
        );
    }
    for (i, p) in fit.params.iter().enumerate() {
        if !u.identifiable[i] {
            let _ = writeln!(s, "NOT IDENTIFIABLE: {}: {}", p.field.name, u.why_not[i]);
        } else if u.relative_se(i) > 1.0 {
            let _ = writeln!(
                s,
                "poorly determined: {}: standard error {:.0} % of the value",
                p.field.name,
                100.0 * u.relative_se(i)
            );
        }
    }
    let ids: Vec<usize> = (0..fit.params.len())
        .filter(|&i| u.identifiable[i])
        .collect();
    if ids.len() > 1 {
        let _ = writeln!(s, "\ncorrelations of the identifiable fields:");
        for &i in &ids {
            let row: Vec<String> = ids
                .iter()
                .map(|&j| format!("{:>7.3}", u.correlation(i, j)))
                .collect();
            let _ = writeln!(s, "{:<30} {}", fit.params[i].field.name, row.join(" "));
        }
    }
    for r in &fit.responses {
        let _ = writeln!(
            s,
            "\nresidual per one-third octave band, {} ({}, excitation {} m, response {} m):",
            r.measured.file,
            r.measured.quantity.name(),
            r.at.x_excitation,
            r.at.x_response
        );
        let _ = writeln!(
            s,
            "{:>10} {:>7} {:>12} {:>12}",
            "band Hz", "points", "rms dB", "rms phase °"
        );
        for b in &r.bands {
            let ph = b
                .rms_phase_deg
                .map_or("—".to_string(), |p| format!("{p:.2}"));
            let _ = writeln!(
                s,
                "{:>10} {:>7} {:>12.3} {:>12}",
                b.band.nominal_hz(),
                b.points,
                b.rms_magnitude_db,
                ph
            );
        }
    }
    s
}
