//! The figures and numbers of `docs/wheel_flexibility.md`: why the flexible and the rigid
//! wheel give nearly the same peak force at the crossing.
//!
//! ```text
//! railimpact run studies/wheel_flexibility.toml --out results/wheel_flexibility --no-plots
//! cargo run --release --example wheel_flexibility -- \
//!     studies/wheel_flexibility.toml results/wheel_flexibility docs/figures [CACHE_DIR]
//! ```
//!
//! Draws, with the project's own plotting code ([`railimpact::plot::lines`]):
//! - `wheel_mobility.png`: the vertical point mobility at the contact, Y = jω·α, of the rigid
//!   wheel (m_w on the primary suspension, α = 1/(k_ps + jωc_ps − ω²m_w)), of the flexible wheel
//!   (rigid body plus the wheel's modes on its translating hub, [`FlexibleWheel`]) and, for
//!   comparison, of the flexible wheel built with its hub held in every harmonic (the model
//!   before the hub was allowed to translate), 20 Hz – 5 kHz, and the ratio flexible/rigid;
//!   the contact-resonance band is marked: where |H_rF| = |jω/(Y_R + Y_W + Y_C)| of the rigid
//!   wheel (Y_R the rail at the transition, Y_C = jω/k_H) is within 3 dB of its maximum;
//! - `wheel_force_spectra.png`: the one-third-octave spectra of the contact force
//!   (`spectra.parquet`, quantity `contact_force`) of the rigid and the flexible run at the
//!   study's highest speed, facing move, with the same band marked.
//!
//! Prints the peak forces of every run, the contributions of the octave bands to the dynamic
//! force at the instant of the peak (F − F0 filtered by an ideal band-pass, FFT of the
//! zero-padded record), the mobility ratio per one-third octave band (root of the ratio of the
//! band means of |Y|²) and the band of the contact resonance. `CACHE_DIR` defaults to the
//! platform cache (where the run put the wheel's modal model).

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use num_complex::Complex64 as C64;
use railimpact::cache::Cache;
use railimpact::plot::axis::Axis;
use railimpact::plot::canvas::render;
use railimpact::plot::data::{self, ForceTable};
use railimpact::plot::lines::{Layout, Line, LineFigure, Panel, Stroke};
use railimpact::plot::mobility::track_mobility;
use railimpact::plot::style;
use railimpact::study::{self, Move, WheelModel};
use railimpact::wheel::axisym::{harmonics_below, theta_factor, Bore};
use railimpact::wheel::{
    flexible_from_study, section_from_study, FlexibleWheel, Mesh, ModalTerm, RigidWheel, STEEL,
};
use realfft::RealFftPlanner;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// Figure range (Hz).
const F_LO: f64 = 20.0;
const F_HI: f64 = 5000.0;

/// One-third-octave bands whose mobility ratio is tabulated (nominal centres, Hz).
const BANDS: [f64; 13] = [
    200.0, 250.0, 315.0, 400.0, 500.0, 630.0, 800.0, 1000.0, 1250.0, 1600.0, 2000.0, 2500.0, 3150.0,
];

fn log_grid(per_decade: usize) -> Vec<f64> {
    let decades = (F_HI / F_LO).log10();
    let n = (decades * per_decade as f64).ceil() as usize;
    (0..=n)
        .map(|i| F_LO * 10f64.powf(decades * i as f64 / n as f64))
        .collect()
}

/// The flexible wheel as built before the hub could translate: every harmonic with the bore
/// held, the same rule for the modes that move the contact, in series with the rigid body.
fn held_hub_wheel(f: &study::StudyFile, dir: &Path, origin: &str) -> Res<FlexibleWheel> {
    let (section, settings) = section_from_study(&f.vehicle, dir, origin)?;
    let mesh = Mesh::of_section(&section, settings.mesh_size_m, origin)?;
    let contact = mesh.contact.ok_or("no contact node")?;
    let w_max = 2.0 * PI * settings.max_hz;
    let harmonics = harmonics_below(&mesh, &STEEL, w_max, settings.max_harmonic, Bore::Held)?;
    let mut terms: Vec<ModalTerm> = Vec::new();
    for h in &harmonics {
        for (omega, shape) in h.omega.iter().zip(&h.shapes) {
            terms.push(ModalTerm {
                omega: *omega,
                zeta: f.vehicle.wheel_damping_ratio,
                gain: shape[contact][0].powi(2) / theta_factor(h.n),
            });
        }
    }
    let g_max = terms.iter().map(|m| m.gain).fold(0.0, f64::max);
    terms.retain(|m| m.omega > 0.0 && m.gain > 1e-12 * g_max);
    Ok(FlexibleWheel {
        rigid: RigidWheel::from_config(&f.vehicle),
        modes: terms,
    })
}

fn mobility(wheel: &FlexibleWheel, f: f64) -> C64 {
    let w = 2.0 * PI * f;
    C64::new(0.0, w) * wheel.receptance(w)
}

/// Two measures of |a|/|b| over the one-third-octave band at `fc`: the root of the ratio
/// of the band means of |Y|² (energy; a lightly damped resonance in the band dominates it)
/// and the exponential of the band mean of ln(|a|/|b|) (the typical ratio; resonances and
/// antiresonances weigh little).
fn band_ratio(freqs: &[f64], a: &[C64], b: &[C64], fc: f64) -> (f64, f64) {
    let edge = 2f64.powf(1.0 / 6.0);
    let (mut sa, mut sb, mut sl, mut n) = (0.0, 0.0, 0.0, 0.0);
    for ((&f, ya), yb) in freqs.iter().zip(a).zip(b) {
        if f >= fc / edge && f < fc * edge {
            sa += ya.norm_sqr();
            sb += yb.norm_sqr();
            sl += (ya.norm() / yb.norm()).ln();
            n += 1.0;
        }
    }
    ((sa / sb).sqrt(), (sl / n).exp())
}

/// Contributions of the octave bands to F − F0 at the instant of the peak (N).
fn band_split(force: &[f64], f0: f64, dt: f64) -> (usize, Vec<(f64, f64, f64)>) {
    let n = force.len();
    let size = (4 * n).next_power_of_two();
    let mut planner = RealFftPlanner::<f64>::new();
    let (fwd, inv) = (
        planner.plan_fft_forward(size),
        planner.plan_fft_inverse(size),
    );
    let mut x = vec![0.0; size];
    for (xi, fi) in x.iter_mut().zip(force) {
        *xi = fi - f0;
    }
    let mut spec = fwd.make_output_vec();
    fwd.process(&mut x, &mut spec).expect("forward FFT");
    let peak = (0..n)
        .max_by(|&i, &j| force[i].total_cmp(&force[j]))
        .unwrap_or(0);
    let df = 1.0 / (size as f64 * dt);
    let edges = [0.0, 177.0, 355.0, 710.0, 1420.0, 2840.0, f64::INFINITY];
    let out = edges
        .windows(2)
        .map(|e| {
            let mut s: Vec<C64> = spec
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    let f = k as f64 * df;
                    if f >= e[0] && f < e[1] {
                        *v
                    } else {
                        C64::new(0.0, 0.0)
                    }
                })
                .collect();
            let mut y = inv.make_output_vec();
            inv.process(&mut s, &mut y).expect("inverse FFT");
            (e[0], e[1], y[peak] / size as f64)
        })
        .collect();
    (peak, out)
}

fn band_lines(band: (f64, f64), y: (f64, f64)) -> Vec<Line> {
    [band.0, band.1]
        .iter()
        .enumerate()
        .map(|(i, &f)| {
            Line::new(
                if i == 0 {
                    format!("contact resonance, {:.0}–{:.0} Hz", band.0, band.1)
                } else {
                    String::new()
                },
                style::REFERENCE,
                vec![(f, y.0), (f, y.1)],
            )
            .stroke(Stroke::Dotted)
        })
        .collect()
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err("usage: wheel_flexibility STUDY RESULTS_DIR OUT_DIR [CACHE_DIR]".into());
    }
    let (study_path, results_dir, out_dir) = (
        PathBuf::from(&args[0]),
        PathBuf::from(&args[1]),
        PathBuf::from(&args[2]),
    );
    let cache = Cache::open(args.get(3).map_or_else(Cache::default_root, PathBuf::from))?;
    let loaded = study::load_study(&study_path)?;
    let origin = loaded.origin();
    let jobs = study::expand(&loaded)?;
    let top = jobs
        .iter()
        .map(|j| j.file.vehicle.speed_kmh)
        .fold(0.0, f64::max);
    let job = jobs
        .iter()
        .find(|j| {
            j.file.vehicle.wheel == WheelModel::Flexible
                && j.file.vehicle.r#move == Move::Facing
                && j.file.vehicle.speed_kmh == top
        })
        .ok_or("the study has no flexible, facing job")?;
    let f = &job.file;
    let (flexible, modes, _) = flexible_from_study(&cache, &f.vehicle, &loaded.dir, &origin)?;
    let held = held_hub_wheel(f, &loaded.dir, &origin)?;
    let rigid = FlexibleWheel::rigid_only(flexible.rigid);

    // Contact resonance of the rigid wheel on the rail at the transition.
    let coarse = log_grid(100);
    let y_rail = track_mobility(f, &loaded.dir, &origin, &coarse)?;
    let k_h = f.contact.hertz_stiffness_kn_per_mm * 1e6;
    let h_rf: Vec<f64> = coarse
        .iter()
        .zip(&y_rail)
        .map(|(&fr, yr)| {
            let jw = C64::new(0.0, 2.0 * PI * fr);
            (jw / (yr + mobility(&rigid, fr) + jw / k_h)).norm()
        })
        .collect();
    let h_max = h_rf.iter().cloned().fold(0.0, f64::max);
    let inside: Vec<f64> = coarse
        .iter()
        .zip(&h_rf)
        .filter(|(_, &h)| h >= h_max / 2f64.sqrt())
        .map(|(&fr, _)| fr)
        .collect();
    let band = (inside[0], inside[inside.len() - 1]);
    let f_peak = coarse[h_rf.iter().position(|&h| h == h_max).unwrap()];
    println!(
        "contact resonance (rigid wheel, |H_rF| within 3 dB of its peak): {:.0}–{:.0} Hz, peak {f_peak:.0} Hz",
        band.0, band.1
    );

    // Mobilities on a fine grid with every natural frequency.
    let mut freqs = log_grid(400);
    for m in flexible.modes.iter().chain(&held.modes) {
        freqs.push(m.omega / (2.0 * PI));
    }
    freqs.retain(|fr| (F_LO..=F_HI).contains(fr));
    freqs.sort_by(f64::total_cmp);
    freqs.dedup();
    let yr: Vec<C64> = freqs.iter().map(|&fr| mobility(&rigid, fr)).collect();
    let yf: Vec<C64> = freqs.iter().map(|&fr| mobility(&flexible, fr)).collect();
    let yh: Vec<C64> = freqs.iter().map(|&fr| mobility(&held, fr)).collect();
    println!(
        "wheel: FE {:.1} kg + axle share {:.1} kg, {} modes move the contact (hub held: {})",
        modes.fe_mass_kg,
        modes.axle_share_kg,
        flexible.modes.len(),
        held.modes.len()
    );
    println!("mobility ratio |Y_flexible|/|Y_rigid| per one-third octave band (energy, typical):");
    println!("  band (Hz)  translating hub      hub held");
    for fc in BANDS {
        let (a, b) = band_ratio(&freqs, &yf, &yr, fc);
        let (c, d) = band_ratio(&freqs, &yh, &yr, fc);
        println!("  {fc:>8.0}  {a:>7.2} {b:>6.2}  {c:>7.2} {d:>6.2}");
    }
    let pts = |y: &[C64]| -> Vec<(f64, f64)> {
        freqs.iter().zip(y).map(|(&a, b)| (a, b.norm())).collect()
    };
    let ratio = |y: &[C64]| -> Vec<(f64, f64)> {
        freqs
            .iter()
            .zip(y.iter().zip(&yr))
            .map(|(&a, (b, r))| (a, b.norm() / r.norm()))
            .collect()
    };
    let x = Axis::frequency("Frequency (Hz)", (F_LO, F_HI));
    let y_mob = Axis::log("|Y| (m/(N·s))", (1e-9, 1e-3));
    let y_ratio = Axis::log("|Y_flexible| / |Y_rigid|", (1e-2, 1e3));
    let (blue, orange, grey) = (
        style::series_color(0),
        style::series_color(1),
        style::series_color(6),
    );
    let mut mob_lines = vec![
        Line::new("rigid wheel (m_w on the suspension)", blue, pts(&yr)),
        Line::new("flexible wheel, hub with its axle share", orange, pts(&yf))
            .stroke(Stroke::Dashed),
        Line::new("flexible wheel, hub held (before)", grey, pts(&yh)).stroke(Stroke::Dotted),
    ];
    mob_lines.extend(band_lines(band, (y_mob.lo, y_mob.hi)));
    let mut ratio_lines = vec![
        Line::new("", blue, vec![(F_LO, 1.0), (F_HI, 1.0)]).width(1),
        Line::new("hub with its axle share", orange, ratio(&yf)),
        Line::new("hub held (before)", grey, ratio(&yh)).stroke(Stroke::Dotted),
    ];
    ratio_lines.extend(band_lines(band, (y_ratio.lo, y_ratio.hi)));
    let fig = LineFigure {
        title: "Vertical point mobility of the wheel at the contact".into(),
        size: (1200, 1000),
        layout: Layout::Column(vec![3, 2]),
        panels: vec![
            Panel {
                caption: String::new(),
                x: x.clone(),
                y: y_mob,
                lines: mob_lines,
            },
            Panel {
                caption: String::new(),
                x: x.clone(),
                y: y_ratio,
                lines: ratio_lines,
            },
        ],
    };
    std::fs::create_dir_all(&out_dir)?;
    draw(&fig, &out_dir, "wheel_mobility")?;

    // Runs: peaks, band contributions at the peak, spectra.
    let results = data::load(&results_dir)?;
    let spectra = results.spectra.as_ref().map_err(|e| e.clone())?;
    let force = ForceTable::open(&results_dir.join("force.parquet"))?;
    let mut runs: Vec<_> = results.ok_runs().collect();
    runs.sort_by(|a, b| {
        (a.speed_kmh, &a.r#move, &a.wheel)
            .partial_cmp(&(b.speed_kmh, &b.r#move, &b.wheel))
            .unwrap()
    });
    println!("peak forces (kN) and the octave bands' parts of F − F0 at the peak (kN):");
    for r in &runs {
        let rows = force.job(&r.job_id)?;
        let dt = rows.t_s[1] - rows.t_s[0];
        let (_, parts) = band_split(&rows.force_n, r.static_load_n, dt);
        let text: Vec<String> = parts
            .iter()
            .map(|(a, b, v)| {
                if b.is_finite() {
                    format!("{a:.0}–{b:.0} Hz {:+.1}", v / 1e3)
                } else {
                    format!("> {a:.0} Hz {:+.1}", v / 1e3)
                }
            })
            .collect();
        println!(
            "  {:>5.0} km/h {:>8} {:>8}: peak {:.1} | {}",
            r.speed_kmh,
            r.r#move,
            r.wheel,
            r.peak_force_n.unwrap_or(f64::NAN) / 1e3,
            text.join(", ")
        );
    }
    let pick = |wheel: &str| {
        runs.iter()
            .find(|r| r.speed_kmh == top && r.r#move == "facing" && r.wheel == wheel)
            .map(|r| spectra.levels(&r.job_id, "contact_force"))
            .ok_or(format!("no {wheel} facing run at {top} km/h"))
    };
    let (lr, lf) = (pick("rigid")?, pick("flexible")?);
    println!("contact-force spectrum at {top} km/h, facing (dB re 1 N): band rigid flexible");
    for ((b, a), (_, c)) in lr.iter().zip(&lf) {
        if (50.0..=5000.0).contains(b) {
            println!("  {b:>6.0} {a:>6.1} {c:>6.1}");
        }
    }
    let y_spec = Axis::linear("Contact force, dB re 1 N", (30.0, 90.0), 6);
    let mut spec_lines = vec![
        Line::new("rigid wheel", blue, lr.clone()),
        Line::new("flexible wheel", orange, lf.clone()).stroke(Stroke::Dashed),
    ];
    spec_lines.extend(band_lines(band, (y_spec.lo, y_spec.hi)));
    let fig = LineFigure {
        title: format!(
            "One-third-octave contact-force spectra, {top:.0} km/h, {} mrad, facing",
            f.crossing.dip_angle_mrad
        ),
        size: style::SPECTRUM_SIZE,
        layout: Layout::Row,
        panels: vec![Panel {
            caption: String::new(),
            x: Axis::frequency("Frequency (Hz)", (50.0, 5000.0)),
            y: y_spec,
            lines: spec_lines,
        }],
    };
    draw(&fig, &out_dir, "wheel_force_spectra")?;
    Ok(())
}

/// Renders `<stem>.png` (and removes the SVG twin the renderer also writes: the page shows
/// the PNG).
fn draw(fig: &LineFigure, dir: &Path, stem: &str) -> Res<()> {
    render(fig, dir, stem).map_err(|e| format!("{stem}: {e:?}"))?;
    let svg = dir.join(format!("{stem}.svg"));
    if svg.exists() {
        std::fs::remove_file(svg)?;
    }
    println!("wrote {}", dir.join(format!("{stem}.png")).display());
    Ok(())
}
