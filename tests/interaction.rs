//! Time loop of `railimpact::interaction` against independent solutions: a lumped track
//! (one mass on a spring and damper) whose discrete Green's function is written in closed
//! form here, and a fine-step RK4 integration of the same ordinary differential equations.

use std::path::Path;

use railimpact::geometry::crossing::{
    Crossing1d, GenericPair, RailHeights, GENERIC_RAMP_LENGTH_M, NOSE, WING,
};
use railimpact::green::MovingGreen;
use railimpact::interaction::{
    section_ends, simulate, RunSummary, SimulationInput, SimulationResult,
};
use railimpact::pipeline::JobParams;
use railimpact::study::{Move, StudyFile, TrackKind};
use railimpact::wheel::RigidWheel;
use railimpact::Error;

const F0: f64 = 100e3;
const WHEEL: RigidWheel = RigidWheel {
    mass: 350.0,
    stiffness: 1.0e6,
    damping: 1.0e4,
};
mod common;
use common::hertz;
/// Lumped track: M = 245 kg, K = 150 MN/m, C = 55.4 kN·s/m.
const TRACK: (f64, f64, f64) = (245.0, 150e6, 55.4e3);

/// Response of m z'' + c z' + k z = t·H(t) from rest (underdamped), closed form.
fn ramp(t: f64) -> f64 {
    let (m, k, c) = TRACK;
    if t <= 0.0 {
        return 0.0;
    }
    let wn = (k / m).sqrt();
    let z = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - z * z).sqrt();
    let e = (-z * wn * t).exp();
    (t - 2.0 * z / wn
        + e * (2.0 * z / wn * (wd * t).cos() + (2.0 * z * z - 1.0) / wd * (wd * t).sin()))
        / k
}

/// The lumped track's discrete Green's function: the response to a unit triangular pulse
/// on [−h, h] is (r(t + h) − 2 r(t) + r(t − h))/h. 0.1 s of lags (e^{−ζω_n·0.1} ≈ 10⁻⁵).
fn lumped_green(dt: f64) -> MovingGreen {
    let n = (0.1 / dt).round() as usize;
    let row = (0..n)
        .map(|m| {
            let t = m as f64 * dt;
            (ramp(t + dt) - 2.0 * ramp(t) + ramp(t - dt)) / dt
        })
        .collect();
    MovingGreen::uniform(dt, row)
}

/// Writes a CSV (x_m, wing_z_m, nose_z_m) into `dir`; `None` is an empty cell.
fn write_table(
    dir: &Path,
    name: &str,
    rows: &[(f64, Option<f64>, Option<f64>)],
) -> std::path::PathBuf {
    let cell = |v: Option<f64>| v.map(|v| format!("{v:e}")).unwrap_or_default();
    let mut text = String::from("x_m,wing_z_m,nose_z_m\n");
    for &(x, w, n) in rows {
        text += &format!("{x},{},{}\n", cell(w), cell(n));
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A V-shaped table with the transition at x = 0: wing level to −0.3 m then down with
/// slope −α/2, nose up with slope α/2 to +0.3 m then level; both present on ±20 mm.
fn v_table(dir: &Path, alpha: f64) -> Crossing1d {
    let s = 0.5 * alpha;
    let rows = [
        (-2.0, Some(0.0), None),
        (-0.3, Some(0.0), None),
        (-0.02, Some(-s * 0.28), Some(-s * 0.32)),
        (0.02, Some(-s * 0.32), Some(-s * 0.28)),
        (0.3, None, Some(0.0)),
        (2.0, None, Some(0.0)),
    ];
    let p = write_table(dir, &format!("v{alpha}.csv"), &rows);
    Crossing1d::from_csv(&p, "study.toml").unwrap()
}

fn input<'a>(
    green: &'a MovingGreen,
    geo: &'a dyn RailHeights,
    speed_kmh: f64,
    mv: Move,
    center: f64,
    length: f64,
) -> SimulationInput<'a> {
    let (x_start, x_end) = section_ends(center, length, mv);
    SimulationInput {
        green,
        wheel: WHEEL,
        flexible: None,
        contact: hertz(),
        rails: None,
        geometry: geo,
        speed: speed_kmh / 3.6,
        r#move: mv,
        x_start,
        x_end,
        dt: green.dt,
    }
}

/// RK4 of the continuous model: wheel m_w z̈_w + c_ps ż_w + k_ps z_w = F − F0 (up), rail
/// M z̈_r + C ż_r + K z_r = F (down), F = Σ_i C_H max(g_i(x) − z_r − z_w − c, 0)^{3/2},
/// c from static equilibrium at the start. Returns F at the loop's sample times and the
/// time spent at F = 0.
fn rk4_reference(
    geo: &dyn RailHeights,
    speed_kmh: f64,
    mv: Move,
    center: f64,
    length: f64,
    dt_out: f64,
    substeps: usize,
) -> (Vec<f64>, f64) {
    rk4_with_mode(geo, speed_kmh, mv, center, length, dt_out, substeps, None)
}

/// [`rk4_reference`] with an optional wheel mode (ω_k, ζ, g_k) in series with the rigid
/// body: q̈ + 2ζω_k q̇ + ω_k² q = g_k (F − F0), contact displacement z_w + q.
#[allow(clippy::too_many_arguments)]
fn rk4_with_mode(
    geo: &dyn RailHeights,
    speed_kmh: f64,
    mv: Move,
    center: f64,
    length: f64,
    dt_out: f64,
    substeps: usize,
    mode: Option<(f64, f64, f64)>,
) -> (Vec<f64>, f64) {
    let (wk, zk, gk) = mode.unwrap_or((1.0, 0.0, 0.0));
    let (m, k, c) = TRACK;
    let h = hertz();
    let v = speed_kmh / 3.6 * mv.sign();
    let (x0, _) = section_ends(center, length, mv);
    let offset = geo.envelope(x0).unwrap() - F0 / k - h.static_approach();
    let force = |t: f64, s: &[f64; 6]| -> f64 {
        geo.heights(x0 + v * t)
            .iter()
            .flatten()
            .map(|g| h.force(g - s[2] - s[0] - s[4] - offset))
            .sum()
    };
    let deriv = |t: f64, s: &[f64; 6]| -> [f64; 6] {
        let f = force(t, s);
        [
            s[1],
            (f - F0 - WHEEL.damping * s[1] - WHEEL.stiffness * s[0]) / WHEEL.mass,
            s[3],
            (f - c * s[3] - k * s[2]) / m,
            s[5],
            gk * (f - F0) - 2.0 * zk * wk * s[5] - wk * wk * s[4],
        ]
    };
    let n = (length / (speed_kmh / 3.6 * dt_out) + 1e-9).floor() as usize;
    let hh = dt_out / substeps as f64;
    let mut s = [0.0, 0.0, F0 / k, 0.0, 0.0, 0.0];
    let mut out = vec![force(0.0, &s)];
    let mut t = 0.0;
    let mut zero_time = 0.0;
    for _ in 0..n {
        for _ in 0..substeps {
            let add = |a: &[f64; 6], b: &[f64; 6], w: f64| -> [f64; 6] {
                std::array::from_fn(|i| a[i] + w * b[i])
            };
            let k1 = deriv(t, &s);
            let k2 = deriv(t + hh / 2.0, &add(&s, &k1, hh / 2.0));
            let k3 = deriv(t + hh / 2.0, &add(&s, &k2, hh / 2.0));
            let k4 = deriv(t + hh, &add(&s, &k3, hh));
            for i in 0..6 {
                s[i] += hh / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += hh;
            if force(t, &s) == 0.0 {
                zero_time += hh;
            }
        }
        out.push(force(t, &s));
    }
    (out, zero_time)
}

fn peak(r: &SimulationResult) -> f64 {
    r.force_n.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
}

#[test]
fn lumped_track_matches_an_independent_rk4_integration() {
    let dir = tempfile::tempdir().unwrap();
    let dt = 20e-6;
    let green = lumped_green(dt);
    for &(alpha, speed, mv) in &[
        (0.012, 100.0, Move::Facing),
        (0.012, 100.0, Move::Trailing),
        (0.024, 160.0, Move::Facing),
    ] {
        let geo = v_table(dir.path(), alpha);
        let r = simulate(&input(&green, &geo, speed, mv, 0.0, 1.6)).unwrap();
        let (reference, _) = rk4_reference(&geo, speed, mv, 0.0, 1.6, dt, 20);
        assert_eq!(r.force_n.len(), reference.len());
        let p = reference.iter().fold(0.0f64, |a, &b| a.max(b));
        let err = r
            .force_n
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            err < 0.01 * p,
            "α = {alpha}, {speed} km/h, {mv:?}: max |ΔF| = {err} N, peak {p} N"
        );
        assert!(p > 1.2 * F0, "the crossing must excite the wheel: peak {p}");
    }
}

/// The flexible wheel (rigid body + modes, `wheel = "flexible"`) against the RK4 of the
/// same ODEs with one wheel mode; and with its modes removed it is the rigid wheel.
#[test]
fn flexible_wheel_matches_rk4_and_reduces_to_the_rigid_wheel() {
    use railimpact::wheel::{FlexibleWheel, ModalTerm};
    let dir = tempfile::tempdir().unwrap();
    let dt = 20e-6;
    let green = lumped_green(dt);
    let geo = v_table(dir.path(), 0.018);
    // A mode at 1.2 kHz with 60 kg modal mass at the contact, ζ = 0.02 (strong enough
    // to change the peak, damped enough for the RK4 to be a fair reference).
    let (wk, zk, mk) = (2.0 * std::f64::consts::PI * 1200.0, 0.02, 60.0);
    let flexible = FlexibleWheel {
        rigid: WHEEL,
        modes: vec![ModalTerm {
            omega: wk,
            zeta: zk,
            gain: 1.0 / mk,
        }],
    };
    let mut inp = input(&green, &geo, 140.0, Move::Facing, 0.0, 1.6);
    inp.flexible = Some(&flexible);
    let r = simulate(&inp).unwrap();
    let (reference, _) = rk4_with_mode(
        &geo,
        140.0,
        Move::Facing,
        0.0,
        1.6,
        dt,
        20,
        Some((wk, zk, 1.0 / mk)),
    );
    let p = reference.iter().fold(0.0f64, |a, &b| a.max(b));
    let err = r
        .force_n
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err < 0.01 * p, "max |ΔF| = {err} N, peak {p} N");
    // Static start in equilibrium with the modes too.
    assert!((r.force_n[0] / F0 - 1.0).abs() < 1e-10);
    // The mode changes the result (so the comparison above tests it) …
    let rigid = simulate(&input(&green, &geo, 140.0, Move::Facing, 0.0, 1.6)).unwrap();
    let dp = (peak(&r) - peak(&rigid)).abs();
    assert!(
        dp > 0.01 * peak(&rigid),
        "peak {} vs rigid {}",
        peak(&r),
        peak(&rigid)
    );
    // … and without modes the flexible wheel is the rigid one, bit for bit.
    let bare = FlexibleWheel::rigid_only(WHEEL);
    inp.flexible = Some(&bare);
    assert_eq!(simulate(&inp).unwrap().force_n, rigid.force_n);
}

#[test]
fn loss_of_contact_is_detected_and_timed_like_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let dt = 20e-6;
    let green = lumped_green(dt);
    let geo = v_table(dir.path(), 0.024);
    let r = simulate(&input(&green, &geo, 200.0, Move::Facing, 0.0, 1.6)).unwrap();
    let s = RunSummary::from_result(&r);
    let (reference, zero_time) = rk4_reference(&geo, 200.0, Move::Facing, 0.0, 1.6, dt, 20);
    assert!(s.loss_of_contact && zero_time > 0.0);
    assert_eq!(s.min_force_n, 0.0);
    assert!(
        (s.loss_of_contact_s - zero_time).abs() < 0.02 * zero_time + 2.0 * dt,
        "{} s vs reference {} s",
        s.loss_of_contact_s,
        zero_time
    );
    // The flight starts at the wing's kink (x = −0.3 m), not at the transition.
    let first = r.force_n.iter().position(|&f| f == 0.0).unwrap();
    assert!(
        (-0.3..-0.2).contains(&r.x_m[first]),
        "first separation at x = {}",
        r.x_m[first]
    );
    let p = reference.iter().fold(0.0f64, |a, &b| a.max(b));
    assert!(
        (s.peak_force_n - p).abs() < 0.01 * p,
        "peak {} vs reference {p}",
        s.peak_force_n
    );
}

#[test]
fn static_start_is_in_equilibrium() {
    let dir = tempfile::tempdir().unwrap();
    let green = lumped_green(20e-6);
    let geo = v_table(dir.path(), 0.012);
    let h = hertz();
    let r = simulate(&input(&green, &geo, 100.0, Move::Facing, 0.0, 1.6)).unwrap();
    let static_z = green.static_compliance(0.0) * F0;
    assert!(
        (r.force_n[0] / F0 - 1.0).abs() < 1e-10,
        "F(0) = {}",
        r.force_n[0]
    );
    assert!(
        (r.rail_z_m[0] + static_z).abs() < 1e-9 * static_z,
        "rail {} vs −{static_z}",
        r.rail_z_m[0]
    );
    assert!(
        r.wheel_z_m[0].abs() < 1e-9 * h.static_approach(),
        "wheel {}",
        r.wheel_z_m[0]
    );
    // Level track up to the kink at −0.3 m: nothing moves.
    for n in 0..r.x_m.iter().position(|&x| x > -0.3).unwrap() {
        assert!(
            (r.force_n[n] / F0 - 1.0).abs() < 1e-9,
            "n = {n}: {}",
            r.force_n[n]
        );
        assert!(r.wheel_z_m[n].abs() < 1e-12);
        assert!((r.rail_z_m[n] + static_z).abs() < 1e-9 * static_z);
        assert!(r.force_nose_n[n].is_nan() && r.force_wing_n[n] == r.force_n[n]);
    }
}

#[test]
fn a_crossing_without_slope_change_keeps_the_static_load() {
    let dir = tempfile::tempdir().unwrap();
    let green = lumped_green(20e-6);
    // α = 0: the wing is level throughout; the nose comes in 0.5 mm lower, never above it.
    let p = write_table(
        dir.path(),
        "flat.csv",
        &[
            (-1.0, Some(0.0), None),
            (-0.02, Some(0.0), Some(-5e-4)),
            (1.0, Some(0.0), Some(-5e-4)),
        ],
    );
    let geo = Crossing1d::from_csv(&p, "study.toml").unwrap();
    for mv in [Move::Facing, Move::Trailing] {
        let r = simulate(&input(&green, &geo, 120.0, mv, 0.0, 1.6)).unwrap();
        for (n, &f) in r.force_n.iter().enumerate() {
            assert!((f / F0 - 1.0).abs() < 1e-3, "{mv:?}, n = {n}: F = {f}");
            assert!(r.force_nose_n[n].is_nan() || r.force_nose_n[n] == 0.0);
        }
    }
}

/// A single slope change at x = 0: level wing, nose rising with slope α through 0 at x = 0
/// and on to x = 1 m. For the same α·V the geometry seen in time is the same. Both rails
/// are present on ±0.2 m, so the lower one appears well out of reach (0.2·α > δ0).
fn kink_table(dir: &Path, alpha: f64) -> Crossing1d {
    let p = write_table(
        dir,
        &format!("kink{alpha}.csv"),
        &[
            (-1.0, Some(0.0), None),
            (-0.2, Some(0.0), Some(-0.2 * alpha)),
            (0.2, Some(0.0), Some(0.2 * alpha)),
            (0.201, None, Some(0.201 * alpha)),
            (1.0, None, Some(alpha)),
        ],
    );
    Crossing1d::from_csv(&p, "study.toml").unwrap()
}

/// Largest increments F − F0 within 12 ms after the kink at x = 0: of the low-frequency
/// force, the force smoothed by a Gaussian of σ = 1.2 ms, which passes the ≈80 Hz P2
/// motion of wheel and track (gain 0.83) and removes the ≈400 Hz oscillation of the track
/// mass on the contact spring (gain 0.01); and of the force itself.
fn increments_after_kink(r: &SimulationResult) -> (f64, f64) {
    let sigma = 1.2e-3 / r.dt_s;
    let half = (4.0 * sigma) as usize;
    let w: Vec<f64> = (0..=2 * half)
        .map(|i| (-0.5 * ((i as f64 - half as f64) / sigma).powi(2)).exp())
        .collect();
    let norm: f64 = w.iter().sum();
    let k = r.x_m.iter().position(|&x| x >= 0.0).unwrap();
    let end = k + (12e-3 / r.dt_s) as usize;
    assert!(k > half && end + half < r.force_n.len());
    let low = (k..end)
        .map(|n| {
            r.force_n[n - half..=n + half]
                .iter()
                .zip(&w)
                .map(|(f, w)| f * w)
                .sum::<f64>()
                / norm
                - F0
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let raw = r.force_n[k..end]
        .iter()
        .fold(f64::NEG_INFINITY, |a, &b| a.max(b))
        - F0;
    (low, raw)
}

#[test]
fn dynamic_increment_is_linear_in_dip_angle_times_speed() {
    // The load moves from wing to nose where the nose is within the approach of the wing,
    // |x| ≲ δ0/α, a time 2δ0/(αV) ≈ 1.6 … 0.8 ms here: short against the P2 period
    // (≈13 ms), so for the low-frequency force the kink is a sudden change αV of the
    // wheel's vertical velocity. (The ≈400 Hz P1 part is not linear in α·V at fixed V:
    // the transfer time is comparable with its period.)
    let dir = tempfile::tempdir().unwrap();
    let green = lumped_green(20e-6);
    let run = |alpha: f64, speed: f64| {
        let geo = kink_table(dir.path(), alpha);
        let r = simulate(&input(&green, &geo, speed, Move::Facing, 0.4, 1.4)).unwrap();
        assert!(!RunSummary::from_result(&r).loss_of_contact);
        increments_after_kink(&r)
    };
    let (base, _) = run(0.006, 80.0);
    let (double_alpha, double_alpha_raw) = run(0.012, 80.0);
    let (double_speed, double_speed_raw) = run(0.006, 160.0);
    assert!(base > 0.1 * F0, "increment {base}");
    assert!(
        (double_alpha / base / 2.0 - 1.0).abs() < 0.03,
        "2α: {double_alpha} vs 2·{base}"
    );
    assert!(
        (double_speed / double_alpha - 1.0).abs() < 0.01,
        "2V {double_speed} vs 2α {double_alpha}"
    );
    // The same α·V is the same excitation in time: the raw peaks agree too.
    assert!(
        (double_speed_raw / double_alpha_raw - 1.0).abs() < 0.01,
        "2V {double_speed_raw} vs 2α {double_alpha_raw}"
    );
}

#[test]
fn halving_the_time_step_changes_the_peak_by_less_than_one_percent() {
    let dir = tempfile::tempdir().unwrap();
    let geo = v_table(dir.path(), 0.018);
    let peaks: Vec<f64> = [20e-6, 10e-6]
        .iter()
        .map(|&dt| {
            let green = lumped_green(dt);
            peak(&simulate(&input(&green, &geo, 140.0, Move::Facing, 0.0, 1.4)).unwrap())
        })
        .collect();
    assert!((peaks[1] / peaks[0] - 1.0).abs() < 0.01, "peaks {peaks:?}");
    assert!(peaks[0] > 1.3 * F0);
}

fn generic(alpha: f64) -> Crossing1d {
    Crossing1d::generic(&GenericPair {
        dip_angle: alpha,
        transition_x: 0.3,
        wing_slope_share: 0.5,
        two_contact_length: 0.04,
        ramp_length: GENERIC_RAMP_LENGTH_M,
        vertical_curve: 0.0,
    })
    .unwrap()
}

#[test]
fn two_contacts_sum_and_facing_mirrors_trailing() {
    let green = lumped_green(20e-6);
    let geo = generic(0.012);
    let f = simulate(&input(&green, &geo, 100.0, Move::Facing, 0.3, 1.6)).unwrap();
    let t = simulate(&input(&green, &geo, 100.0, Move::Trailing, 0.3, 1.6)).unwrap();
    assert_eq!(f.force_n.len(), t.force_n.len());
    let mut both = 0;
    for n in 0..f.force_n.len() {
        let [w, no] = [f.force_wing_n[n], f.force_nose_n[n]];
        let present = geo.heights(f.x_m[n]);
        assert_eq!(w.is_nan(), present[WING].is_none());
        assert_eq!(no.is_nan(), present[NOSE].is_none());
        if !w.is_nan() && !no.is_nan() {
            assert!(w >= 0.0 && no >= 0.0);
            assert!((w + no - f.force_n[n]).abs() <= 1e-12 * f.force_n[n]);
            if w > 0.0 && no > 0.0 {
                both += 1;
            }
        }
        // Mirror image: the trailing wheel meets the nose where the facing one met the wing.
        assert!((f.x_m[n] + t.x_m[n] - 0.6).abs() < 1e-12);
        let close = |a: f64, b: f64| (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-6 * F0;
        assert!(
            close(f.force_n[n], t.force_n[n]),
            "n = {n}: {} vs {}",
            f.force_n[n],
            t.force_n[n]
        );
        assert!(
            close(f.force_wing_n[n], t.force_nose_n[n])
                && close(f.force_nose_n[n], t.force_wing_n[n]),
            "n = {n}"
        );
        assert!((f.wheel_z_m[n] - t.wheel_z_m[n]).abs() < 1e-12);
    }
    // Both patches carry load around x_t: |x − x_t| < δ/α ≈ 10 mm, ≈ 0.7 ms at 100 km/h.
    assert!(both > 10, "{both} steps with two loaded contacts");

    // α = 0: both rails at the same height share the load equally where both are present.
    let flat = generic(0.0);
    let r = simulate(&input(&green, &flat, 100.0, Move::Facing, 0.3, 1.0)).unwrap();
    let shared: Vec<usize> = (0..r.x_m.len())
        .filter(|&n| !r.force_nose_n[n].is_nan() && !r.force_wing_n[n].is_nan())
        .collect();
    assert!(!shared.is_empty());
    for n in shared {
        assert!((r.force_wing_n[n] - r.force_nose_n[n]).abs() < 1e-9 * F0);
        assert!((r.force_wing_n[n] + r.force_nose_n[n] - r.force_n[n]).abs() < 1e-9 * F0);
    }
}

#[test]
fn position_dependent_green_with_equal_rows_equals_the_uniform_one() {
    let dir = tempfile::tempdir().unwrap();
    let uniform = lumped_green(20e-6);
    let n_rows = 61;
    let mut rows = Vec::with_capacity(n_rows * uniform.n_lags);
    for _ in 0..n_rows {
        rows.extend_from_slice(&uniform.rows);
    }
    let many = MovingGreen {
        dt: uniform.dt,
        n_lags: uniform.n_lags,
        x0: -3.0,
        dx: 0.1,
        n_rows,
        rows,
        sampled_for: None,
    };
    let geo = v_table(dir.path(), 0.012);
    let a = simulate(&input(&uniform, &geo, 100.0, Move::Trailing, 0.0, 1.6)).unwrap();
    let b = simulate(&input(&many, &geo, 100.0, Move::Trailing, 0.0, 1.6)).unwrap();
    for n in 0..a.force_n.len() {
        assert!((a.force_n[n] - b.force_n[n]).abs() < 1e-7 * F0, "n = {n}");
        assert!((a.rail_z_m[n] - b.rail_z_m[n]).abs() < 1e-12);
    }
}

#[test]
fn static_start_on_a_position_dependent_track() {
    // Rows whose static compliance grows with x: the start is still in equilibrium, with
    // the rail at Σ_m F0·G(x_{−m}, m) over the lead-in positions.
    let base = lumped_green(20e-6);
    let n_rows = 41;
    let mut rows = Vec::new();
    for e in 0..n_rows {
        rows.extend(base.rows.iter().map(|g| g * (1.0 + 0.01 * e as f64)));
    }
    let green = MovingGreen {
        dt: base.dt,
        n_lags: base.n_lags,
        x0: -4.0,
        dx: 0.125,
        n_rows,
        rows,
        sampled_for: None,
    };
    let geo = generic(0.012);
    let inp = input(&green, &geo, 100.0, Move::Facing, 0.3, 1.0);
    let r = simulate(&inp).unwrap();
    let dx = inp.speed * green.dt;
    let want: f64 = (0..green.n_lags)
        .map(|m| F0 * green.at(inp.x_start - dx * m as f64, m))
        .sum();
    assert!((r.force_n[0] / F0 - 1.0).abs() < 1e-10);
    assert!((r.rail_z_m[0] + want).abs() < 1e-9 * want);
    // The lead-in may use the end rows, the section itself must be tabulated.
    let outside = input(&green, &geo, 100.0, Move::Facing, 0.3, 2.0);
    assert!(matches!(simulate(&outside), Err(Error::Numerical(_))));
}

#[test]
fn from_study_converts_units_and_checks_the_time_step() {
    let dir = tempfile::tempdir().unwrap();
    let mut study = StudyFile::default();
    study.track.kind = TrackKind::Lumped;
    study.vehicle.speed_kmh = 144.0;
    study.vehicle.r#move = Move::Trailing;
    let green = lumped_green(20e-6);
    let geo = Crossing1d::from_config(&study.crossing, dir.path(), "study.toml").unwrap();
    let inp = JobParams::resolve(&study, "study.toml")
        .and_then(|p| p.simulation_input(&green, &geo, "study.toml"))
        .unwrap();
    assert!((inp.speed - 40.0).abs() < 1e-12);
    assert_eq!((inp.x_start, inp.x_end), (5.0, -5.0));
    assert_eq!(inp.wheel, WHEEL);
    assert!((inp.contact.linear_stiffness() / 1440e6 - 1.0).abs() < 1e-12);
    assert!((inp.contact.static_load - F0).abs() < 1e-9);
    study.simulation.time_step_us = 10.0;
    let err = JobParams::resolve(&study, "study.toml")
        .and_then(|p| p.simulation_input(&green, &geo, "study.toml"))
        .unwrap_err();
    assert!(
        matches!(&err, Error::Input { file, field, .. } if file == "study.toml" && field == "simulation.time_step_us"),
        "{err}"
    );
}

#[test]
fn bad_tables_are_input_errors_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let mut c = StudyFile::default().crossing;
    c.table = Some("missing.csv".into());
    let e = Crossing1d::from_config(&c, dir.path(), "study.toml").unwrap_err();
    assert!(
        matches!(&e, Error::Input { file, field, reason } if file == "study.toml" && field == "crossing.table" && reason.contains("missing.csv")),
        "{e}"
    );

    std::fs::write(
        dir.path().join("bad.csv"),
        "x_m,wing_z_m,nose_z_m\n0,0,\n0.5,0.0x1,\n",
    )
    .unwrap();
    c.table = Some("bad.csv".into());
    let e = Crossing1d::from_config(&c, dir.path(), "study.toml").unwrap_err();
    assert!(
        matches!(&e, Error::Input { file, field, .. } if file.ends_with("bad.csv") && field == "line 3, column 2 (wing_z_m)"),
        "{e}"
    );
    assert!(e.to_string().contains("bad.csv") && e.to_string().contains("line 3"));

    std::fs::write(
        dir.path().join("unsorted.csv"),
        "x_m,wing_z_m,nose_z_m\n0,0,\n1,0,\n0.5,0,0\n",
    )
    .unwrap();
    c.table = Some("unsorted.csv".into());
    let e = Crossing1d::from_config(&c, dir.path(), "study.toml").unwrap_err();
    assert!(
        matches!(&e, Error::Input { file, field, .. } if file.ends_with("unsorted.csv") && field == "line 4, column 1 (x_m)"),
        "{e}"
    );
}
