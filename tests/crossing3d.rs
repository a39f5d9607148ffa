//! Three-dimensional crossings (docs/model.md §6): the generic and measured surfaces, the rigid
//! first touch against closed forms, the 1-D heights, the static trajectory and the dip
//! angle.

use railimpact::geometry::builtin;
use railimpact::geometry::crossing::Crossing1d;
use railimpact::geometry::crossing::{
    gauge_point, load_section_folder, CrossingSurface, GenericCrossing, GenericCrossingParams,
    MeasuredCrossing, MeasuredCrossingParams, RailSections, Side, GAUGE_DEPTH_M, NOSE,
    RUNNING_LINE_Y_M, SECTION_SPACING_M, WING,
};
use railimpact::geometry::touch::{crossing_1d, crossing_1d_window, rigid_touch};
use railimpact::geometry::{fit_circle, load_slices, Profile, ProfileKind};
use railimpact::trajectory::{
    design_generic, dip_of, estimate_dip, kinks, static_trajectory, Kink, TrajectoryRow,
};
use railimpact::Error;
mod common;
use common::{data, hertz};

fn s1002() -> Profile {
    builtin("S1002").unwrap()
}

const R0: f64 = 0.46;

/// Points on an arc z = c_z ± √(R² − (y − c_y)²), y from y0 to y1 every `dy`.
fn circle(cy: f64, r: f64, y0: f64, y1: f64, dy: f64, up: bool, kind: ProfileKind) -> Profile {
    let n = ((y1 - y0) / dy).round() as usize;
    let pts = (0..=n)
        .map(|k| {
            let y = y0 + (y1 - y0) * k as f64 / n as f64;
            let s = (r * r - (y - cy).powi(2)).sqrt();
            (y, if up { s - r } else { r - s })
        })
        .collect();
    Profile::new(pts, kind, "test circle").unwrap()
}

/// A test rail: profile, slope, offset, span (present from, to).
type Line = (Profile, f64, f64, (f64, f64));

/// Test surfaces: each rail a fixed profile lifted by slope·x + offset, present on a span.
struct Lines {
    rails: [Option<Line>; 2],
}

impl CrossingSurface for Lines {
    fn sections(&self, x: f64) -> RailSections {
        let at = |r: &Option<Line>| {
            r.as_ref().and_then(|(p, s, o, (a, b))| {
                let xc = x.clamp(-5.0, 5.0);
                (xc >= *a && xc <= *b).then(|| p.translated(0.0, s * xc + o))
            })
        };
        RailSections {
            rails: [at(&self.rails[WING]), at(&self.rails[NOSE])],
        }
    }
    fn x_range(&self) -> (f64, f64) {
        (-5.0, 5.0)
    }
    fn cache_inputs(&self) -> serde_json::Value {
        serde_json::json!("test")
    }
    fn describe(&self) -> String {
        "test lines".into()
    }
}

#[test]
fn circular_wheel_on_circular_crown_matches_the_closed_form() {
    // Wheel profile: a circle of radius Rw (convex downwards), rail crown Rr (convex up)
    // centred at c; the wheel shifted by u. The vertical gap is smallest where the slopes
    // agree, sin θ = (c − u)/(Rr + Rw): Z = −(Rr + Rw)(1 − cos θ), y* = c − Rr sin θ, ξ* = 0.
    let (rw, rr, c) = (0.1, 0.3, 0.004);
    let wheel = circle(0.0, rw, -0.04, 0.04, 2e-5, false, ProfileKind::Wheel);
    let rail = circle(c, rr, c - 0.03, c + 0.03, 2e-5, true, ProfileKind::Rail);
    let surf = Lines {
        rails: [Some((rail, 0.0, 0.0, (-10.0, 10.0))), None],
    };
    for &u in &[0.0, 0.003, -0.006] {
        let s = (c - u) / (rr + rw);
        let z = -(rr + rw) * (1.0 - (1.0 - s * s).sqrt());
        for &x in &[-0.3, 0.0123, 1.0] {
            let [w, n] = rigid_touch(&surf, &wheel, R0, u, x);
            assert!(n.is_none());
            let t = w.unwrap();
            assert!(
                (t.height_m - z).abs() < 0.1e-6,
                "u {u}: {} vs {z}",
                t.height_m
            );
            assert!(
                (t.y_m - (c - rr * s)).abs() < 2e-5,
                "y {} vs {}",
                t.y_m,
                c - rr * s
            );
            assert!(t.xi_m.abs() < 1e-5, "ξ {}", t.xi_m);
        }
    }
}

#[test]
fn rail_tilted_longitudinally_is_followed_with_the_offset_contact() {
    // A flat rail z = s·x under a circular wheel profile (lowest at its datum): the touch is
    // at ξ* = R0 s/√(1 + s²) and Z = s·x + R0(√(1 + s²) − 1).
    let wheel = circle(0.0, 0.1, -0.04, 0.04, 1e-4, false, ProfileKind::Wheel);
    let flat = Profile::new(vec![(-0.05, 0.0), (0.05, 0.0)], ProfileKind::Rail, "flat").unwrap();
    for &s in &[0.0, 0.01, -0.03] {
        let surf = Lines {
            rails: [None, Some((flat.clone(), s, 0.0, (-10.0, 10.0)))],
        };
        let k = (1.0f64 + s * s).sqrt();
        for &x in &[-0.2, 0.0, 0.00731, 0.5] {
            let t = rigid_touch(&surf, &wheel, R0, 0.002, x)[NOSE].unwrap();
            let z = s * x + R0 * (k - 1.0);
            assert!(
                (t.height_m - z).abs() < 0.05e-6,
                "s {s} x {x}: {} vs {z}",
                t.height_m
            );
            assert!(
                (t.xi_m - R0 * s / k).abs() < 1e-5,
                "ξ {} vs {}",
                t.xi_m,
                R0 * s / k
            );
            assert!((t.y_m - 0.002).abs() < 1e-4, "y {}", t.y_m);
        }
    }
}

/// Trajectory rows of a test surface at `dx`.
fn rows_of(
    surf: &dyn CrossingSurface,
    x0: f64,
    x1: f64,
    dx: f64,
) -> (Crossing1d, Vec<TrajectoryRow>) {
    let h = crossing_1d_window(surf, &s1002(), R0, 0.0, x0, x1, dx).unwrap();
    let rows = static_trajectory(&h, &hertz(), &h.x);
    (h, rows)
}

#[test]
fn uniform_rails_give_zero_dip_and_tilted_rails_their_slope_change() {
    let rail = builtin("60E1").unwrap().translated(0.0035, 0.0);
    // Wing until 0.1 m, nose (2 µm higher) from −0.1 m: level rails, no dip.
    let level = Lines {
        rails: [
            Some((rail.clone(), 0.0, 0.0, (-10.0, 0.1))),
            Some((rail.clone(), 0.0, 2e-6, (-0.1, 10.0))),
        ],
    };
    let (_, rows) = rows_of(&level, -0.4, 0.4, 2e-3);
    let e = estimate_dip(&rows).unwrap();
    assert!(e.estimated_dip_angle_mrad.abs() < 1e-6, "{e:?}");
    // The nose takes over where it is first seen (its start minus the search window Ξ).
    assert!(e.transition_x_m < -0.1 && e.transition_x_m > -0.16, "{e:?}");
    // Wing descending at 5 mrad, nose rising at 7 mrad, meeting at x = 0: dip 12 mrad.
    let vee = Lines {
        rails: [
            Some((rail.clone(), -0.005, 0.0, (-10.0, 0.1))),
            Some((rail, 0.007, 0.0, (-0.1, 10.0))),
        ],
    };
    let (_, rows) = rows_of(&vee, -0.3, 0.3, 1e-3);
    let e = estimate_dip(&rows).unwrap();
    assert!((e.estimated_dip_angle_mrad - 12.0).abs() < 1e-6, "{e:?}");
    assert!(e.transition_x_m.abs() < 1e-3, "{e:?}");
    // Both springs carry load while the heights differ by less than δ0 = 104 µm (the
    // heavier then carries F0 alone): the difference grows at 12 mrad, L2 = 2·δ0/12 mrad.
    let d0 = hertz().static_approach();
    let l2 = 2.0 * d0 / 0.012;
    assert!((e.two_contact_length_m - l2).abs() < 2e-3, "{e:?} vs {l2}");
}

#[test]
fn static_equilibrium_carries_the_static_load() {
    let (c, _) = designed(12.0);
    let h = crossing_1d_window(&c, &s1002(), R0, 0.0, 0.2, 0.3, 2e-3).unwrap();
    let xs: Vec<f64> = (0..=200).map(|k| 0.2 + 0.0005 * k as f64).collect();
    let rows = static_trajectory(&h, &hertz(), &xs);
    let mut both = 0;
    for r in &rows {
        let f = r.wing_force_n + r.nose_force_n;
        assert!((f / 100e3 - 1.0).abs() < 1e-9, "{r:?}");
        assert!(r.wing_force_n >= 0.0 && r.nose_force_n >= 0.0);
        both += (r.wing_force_n > 0.0 && r.nose_force_n > 0.0) as usize;
    }
    assert!(both > 5, "two-contact rows {both}");
}

/// The generic crossing designed for `dip` mrad for S1002 at R0, no lateral shift.
fn designed(dip: f64) -> (GenericCrossing, railimpact::trajectory::DipEstimate) {
    design_generic(
        GenericCrossingParams::default(),
        &s1002(),
        R0,
        0.0,
        dip * 1e-3,
        &hertz(),
    )
    .unwrap()
}

#[test]
fn generic_trajectory_is_the_designed_v_with_one_kink_at_the_dip() {
    let wheel = s1002();
    for target in [4.0, 6.0, 12.0, 18.0, 24.0, 30.0] {
        let (c, e) = designed(target);
        assert!(
            (e.estimated_dip_angle_mrad - target).abs() < 0.5,
            "{target}: {e:?}"
        );
        assert!((e.transition_x_m - 0.25).abs() < 5e-3, "{target}: {e:?}");
        assert!(e.two_contact_length_m > 0.0, "{target}: {e:?}");
        // An independent evaluation of the crossing returned gives the same estimate.
        let again = dip_of(&c, &wheel, R0, 0.0, &hertz()).unwrap();
        assert_eq!(again, e);
        // The static trajectory over the whole crossing: one slope discontinuity above
        // max(1 mrad, α/4) within 50 mm, at the transition; nothing else.
        let (x0, x1) = c.x_range();
        let (_, rows) = rows_of(&c, x0 - 0.3, x1 + 0.3, 1e-3);
        let big: Vec<Kink> = kinks(&rows)
            .into_iter()
            .filter(|k| k.slope_change_mrad.abs() > (0.25 * target).max(1.0))
            .collect();
        assert_eq!(big.len(), 1, "{target}: {big:?}");
        assert!((big[0].x_m - 0.25).abs() < 0.01, "{target}: {big:?}");
        // The drop into the V: the design depth (1 − s)·α·(x_e − x_t), 0.175 mm per mrad,
        // less the two-contact zone's rounding; 4.2 mm at 24 mrad, a few mm at most.
        let plain = rows[0].wheel_z_m;
        let low = rows
            .iter()
            .map(|r| r.wheel_z_m)
            .filter(|z| z.is_finite())
            .fold(f64::INFINITY, f64::min);
        let depth = c.design().unwrap().depth();
        assert!(
            (depth - 0.175e-3 * target).abs() < 1e-9,
            "{target}: {depth}"
        );
        let drop = plain - low;
        assert!(
            drop < depth && drop > depth - 0.1e-3 && drop < 5.5e-3,
            "{target}: drop {drop} vs design {depth}"
        );
        // Level before the V and after it, within 2 µm: the throat's sharp corner is
        // cancelled to about 1 µm over 2 mm (x = −0.53 m), elsewhere to 0.1 µm.
        let v = c.design().unwrap();
        for r in &rows {
            if r.x_m < v.start_x() - 0.01 || (r.x_m > v.end_x() + 0.01 && r.x_m < x1) {
                let tol = if (r.x_m - c.throat_x()).abs() < 0.02 {
                    2e-6
                } else {
                    1e-7
                };
                assert!(
                    (r.wheel_z_m - plain).abs() < tol,
                    "{target}: x {} at {}",
                    r.x_m,
                    r.wheel_z_m - plain
                );
            }
        }
    }
}

#[test]
fn full_height_nose_is_the_same_between_stations() {
    // Past x ≈ 0.6 m the nose's through leg A carries the wheel at full height, the same
    // profile at every station: the rigid height between stations must be too. Before the
    // nose's points corresponded from station to station, the blend cut the crown's chords
    // where the heads' crossing point slid along their side faces: the wheel sank by up to
    // 17 µm between stations near x = 1.73 m.
    let c = GenericCrossing::new(GenericCrossingParams::default()).unwrap();
    let wheel = s1002();
    let far = rigid_touch(&c, &wheel, R0, 0.0, 2.3)[NOSE]
        .unwrap()
        .height_m;
    let mut x = 0.9;
    while x < 2.3 {
        let h = rigid_touch(&c, &wheel, R0, 0.0, x)[NOSE].unwrap().height_m;
        assert!((h - far).abs() < 1e-8, "x = {x}: {} µm", (h - far) * 1e6);
        x += 1.3e-3;
    }
}

#[test]
fn unreachable_or_bad_dip_angles_are_input_errors() {
    let wheel = s1002();
    for target in [0.0, -0.01, f64::NAN, 0.25] {
        let e = design_generic(
            GenericCrossingParams::default(),
            &wheel,
            R0,
            0.0,
            target,
            &hertz(),
        )
        .unwrap_err();
        match e {
            Error::Input { field, .. } => assert_eq!(field, "crossing.dip_angle_mrad", "{target}"),
            e => panic!("{target}: {e}"),
        }
    }
    for (p, field) in [
        (
            GenericCrossingParams {
                angle_1_in: 0.5,
                ..Default::default()
            },
            "crossing.angle_1_in",
        ),
        (
            GenericCrossingParams {
                vertical_curve_m: 0.8,
                ..Default::default()
            },
            "crossing.vertical_curve_m",
        ),
        (
            GenericCrossingParams {
                transition_x_m: 0.17,
                ..Default::default()
            },
            "crossing.transition_x_m",
        ),
        (
            GenericCrossingParams {
                nose_top_radius_m: -1e-3,
                ..Default::default()
            },
            "crossing.nose_top_radius_mm",
        ),
    ] {
        let e = GenericCrossing::new(p).unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
    }
}

/// Leftmost and rightmost crossings of the level z of a profile (m).
fn width_at(p: &Profile, z: f64) -> (f64, f64) {
    let pts = &p.points;
    let mut ys = Vec::new();
    for w in pts.windows(2) {
        let ((y0, z0), (y1, z1)) = (w[0], w[1]);
        if (z0 - z) * (z1 - z) <= 0.0 && z0 != z1 {
            ys.push(y0 + (z - z0) / (z1 - z0) * (y1 - y0));
        }
    }
    (
        ys.iter().cloned().fold(f64::INFINITY, f64::min),
        ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    )
}

#[test]
fn generic_nose_grows_at_the_crossing_angle_from_its_tip_and_the_wing_diverges() {
    for n in [12.0, 9.0] {
        let p = GenericCrossingParams {
            angle_1_in: n,
            ..Default::default()
        };
        let (tip, tf, yg) = (p.nose_tip_x_m, p.flangeway_m, p.running_line_y_m);
        let c = GenericCrossing::new(p).unwrap();
        assert!((c.first_nose_station_x() - tip).abs() < 1e-12);
        // Absent before the tip, present from it.
        assert!(c.sections(tip - 0.004).rails[NOSE].is_none());
        assert!(c.sections(tip - SECTION_SPACING_M).rails[NOSE].is_none());
        assert!(c.sections(tip).rails[NOSE].is_some());
        // Width between the faces at gauge height (14 mm below the full rail top, z = 0):
        // w = x/N at the stations and between them, the left face on the running line.
        let mut prev: Option<(f64, f64)> = None;
        for k in 0..=40 {
            let x = tip + 0.0125 * k as f64;
            let nose = c.sections(x).rails[NOSE].clone().unwrap();
            let (l, r) = width_at(&nose, -GAUGE_DEPTH_M);
            assert!((l - yg).abs() < 5e-6, "x {x}: left face {l}");
            assert!(
                ((r - l) - x / n).abs() < 2e-5,
                "x {x}: width {} vs {}",
                r - l,
                x / n
            );
            if let Some((x0, w0)) = prev {
                let slope = ((r - l) - w0) / (x - x0);
                assert!((slope * n - 1.0).abs() < 0.01, "x {x}: dw/dx {slope}");
            }
            prev = Some((x, r - l));
            // The nose top is lower than a full head near the tip and rises as it widens.
            let top = nose.highest_point().1;
            assert!(top <= 1e-9);
        }
        let top = |x: f64| c.sections(x).rails[NOSE].clone().unwrap().highest_point().1;
        assert!(top(tip) < -2e-3 && top(tip) < top(tip + 0.1) && top(tip + 0.1) < top(tip + 0.3));
        // Wing gauge face: on the running line up to the throat x_k = −N t_f, then at
        // y_g + x/N + t_f.
        let xk = -n * tf;
        assert!((c.throat_x() - xk).abs() < 1e-12);
        for &x in &[xk - 0.2, xk - 0.01, xk + 0.1, 0.0, 0.3] {
            let wing = c.sections(x).rails[WING].clone().unwrap();
            let g = gauge_point(&wing, Side::Left, GAUGE_DEPTH_M).unwrap();
            let expect = if x <= xk { yg } else { yg + x / n + tf };
            assert!((g.0 - expect).abs() < 1e-6, "x {x}: {} vs {expect}", g.0);
        }
    }
}

#[test]
fn generic_sections_are_exact_at_stations_and_interpolated_between() {
    let c = GenericCrossing::new(GenericCrossingParams::default()).unwrap();
    let (a, b) = (0.2, 0.21);
    let (pa, pb, pm) = (
        c.sections(a).rails[NOSE].clone().unwrap(),
        c.sections(b).rails[NOSE].clone().unwrap(),
        c.sections(0.5 * (a + b)).rails[NOSE].clone().unwrap(),
    );
    // Away from the ridge (the heads' crossing point, at the nose's middle) the through
    // leg A is the same at both stations and between them: the blend of corresponding
    // points keeps it exactly.
    let mid = RUNNING_LINE_Y_M + 0.5 * a / 12.0;
    let mut y = RUNNING_LINE_Y_M - 0.001;
    while y < mid - 0.002 {
        let (za, zb, zm) = (
            pa.z_at(y).unwrap(),
            pb.z_at(y).unwrap(),
            pm.z_at(y).unwrap(),
        );
        assert!((za - zb).abs() < 1e-12 && (zm - za).abs() < 1e-12, "y {y}");
        y += 1e-4;
    }
    // The ridge rises between the stations.
    let top = |p: &Profile| p.highest_point().1;
    assert!(top(&pa) < top(&pm) && top(&pm) < top(&pb));
    // Constant beyond the station range.
    let (x0, x1) = c.x_range();
    assert_eq!(c.sections(x0 - 1.0), c.sections(x0));
    assert_eq!(c.sections(x1 + 3.0), c.sections(x1));
    assert!(c.sections(x1).rails[WING].is_none() && c.sections(x0).rails[NOSE].is_none());
}

#[test]
fn rounded_nose_top_has_its_radius_and_keeps_the_design() {
    let r = 0.01;
    let p = GenericCrossingParams {
        nose_top_radius_m: r,
        ..Default::default()
    };
    let sharp = GenericCrossing::new(GenericCrossingParams::default()).unwrap();
    let round = GenericCrossing::new(p.clone()).unwrap();
    for x in [0.2, 0.3, 0.5] {
        let (s, o) = (
            sharp.sections(x).rails[NOSE].clone().unwrap(),
            round.sections(x).rails[NOSE].clone().unwrap(),
        );
        // Lower at the ridge, the same on the flanks far from it.
        let (_, zs) = s.highest_point();
        let (_, zo) = o.highest_point();
        assert!(zo < zs, "x {x}: {zo} vs {zs}");
        for (p, q) in [
            (s.points[0], o.points[0]),
            (*s.points.last().unwrap(), *o.points.last().unwrap()),
        ] {
            assert_eq!(p, q, "x {x}");
        }
        // The points that differ lie on one circle of radius r.
        let arc: Vec<(f64, f64)> = o
            .points
            .iter()
            .copied()
            .filter(|&(y, z)| s.z_at(y).is_some_and(|zs| zs - z > 1e-6))
            .collect();
        assert!(arc.len() > 10, "x {x}: {} arc points", arc.len());
        let circle = fit_circle(&arc).unwrap();
        assert!((circle.radius - r).abs() < 0.02 * r, "x {x}: {circle:?}");
    }
    // The design still gives the V and its dip angle on the rounded nose.
    let (c, e) = design_generic(p, &s1002(), R0, 0.0, 0.012, &hertz()).unwrap();
    assert!((e.estimated_dip_angle_mrad - 12.0).abs() < 0.5, "{e:?}");
    let (x0, x1) = c.x_range();
    let (_, rows) = rows_of(&c, x0 - 0.3, x1 + 0.3, 1e-3);
    let big: Vec<Kink> = kinks(&rows)
        .into_iter()
        .filter(|k| k.slope_change_mrad.abs() > 3.0)
        .collect();
    assert_eq!(big.len(), 1, "{big:?}");
}

/// Asserts the trajectory is continuous: between rows `dx` apart the wheel height changes
/// by at most 40 mrad × dx (the steepest slopes of these trajectories: the UK crossing's
/// wing ramp, 25 mrad over a few millimetres near x = −0.68 m, and the sides of a 24 mrad
/// dip), and around the largest change, rows 0.25 mm apart change by at most
/// 40 mrad × 0.25 mm = 10 µm: a step in the surfaces would not shrink with the spacing.
fn assert_continuous(surf: &dyn CrossingSurface, x0: f64, x1: f64, dx: f64) -> Vec<TrajectoryRow> {
    let (_, rows) = rows_of(surf, x0, x1, dx);
    let mut worst = (0.0, 0.0);
    for w in rows.windows(2) {
        let d = (w[1].wheel_z_m - w[0].wheel_z_m).abs();
        assert!(
            d <= 0.04 * dx,
            "{}: jump {d} at x = {}",
            surf.describe(),
            w[0].x_m
        );
        if d > worst.0 {
            worst = (d, w[0].x_m);
        }
    }
    let (_, fine) = rows_of(surf, worst.1 - dx, worst.1 + 2.0 * dx, 0.25e-3);
    for w in fine.windows(2) {
        let d = (w[1].wheel_z_m - w[0].wheel_z_m).abs();
        assert!(
            d <= 0.04 * 0.25e-3,
            "{}: jump {d} at x = {}",
            surf.describe(),
            w[0].x_m
        );
    }
    for r in &rows {
        assert!(
            (r.wing_force_n + r.nose_force_n - 100e3).abs() < 1e-4,
            "{r:?}"
        );
    }
    rows
}

#[test]
fn cross_wing_slices_give_a_continuous_trajectory_with_two_contact() {
    let c = MeasuredCrossing::new(MeasuredCrossingParams {
        file: data("cross+wing.slcs"),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(c.x_range(), (0.0, 0.6));
    // The nose's gauge face lies on the running line.
    let nose = c.sections(0.6).rails[NOSE].clone().unwrap();
    let g = gauge_point(&nose, Side::Left, GAUGE_DEPTH_M).unwrap();
    assert!((g.0 - RUNNING_LINE_Y_M).abs() < 1e-9);
    let rows = assert_continuous(&c, -0.05, 0.65, 2e-3);
    assert!(rows
        .iter()
        .any(|r| r.wing_force_n > 0.0 && r.nose_force_n > 0.0));
    let e = estimate_dip(&rows).unwrap();
    assert!(
        e.two_contact_length_m > 0.0 && e.estimated_dip_angle_mrad > 0.0,
        "{e:?}"
    );
}

#[test]
fn uk_crossing_folder_and_slices_file_agree_and_run_continuously() {
    let folder = MeasuredCrossing::new(MeasuredCrossingParams {
        file: data("uk_crossing"),
        ..Default::default()
    })
    .unwrap();
    let slcs = MeasuredCrossing::new(MeasuredCrossingParams {
        file: data("uk_crossing.slcs"),
        ..Default::default()
    })
    .unwrap();
    // Identical end sections are not part of the varying range.
    assert_eq!(folder.x_range(), (-0.99474, 2.25764));
    let (r0, r1) = slcs.x_range();
    assert!((r0 + 0.99474).abs() < 1e-12 && (r1 - 2.25764).abs() < 1e-12);
    for &x in &[-0.5, 0.118, 0.1195, 0.27, 1.1] {
        let (a, b) = (folder.sections(x), slcs.sections(x));
        for r in [WING, NOSE] {
            match (&a.rails[r], &b.rails[r]) {
                (None, None) => {}
                (Some(p), Some(q)) => {
                    assert_eq!(p.points.len(), q.points.len(), "x {x}");
                    for (u, v) in p.points.iter().zip(&q.points) {
                        assert!(
                            (u.0 - v.0).abs() < 1e-9 && (u.1 - v.1).abs() < 1e-9,
                            "x {x}"
                        );
                    }
                }
                _ => panic!("x {x}: rail {r} present in one only"),
            }
        }
    }
    let (a, b) = folder.rail_span(NOSE).unwrap();
    assert!((a - 0.11894).abs() < 1e-12 && b == 50.0);
    assert!(folder.sections(0.118).rails[NOSE].is_none());
    let rows = assert_continuous(&folder, -1.05, 2.3, 4e-3);
    assert!(rows
        .iter()
        .any(|r| r.wing_force_n > 0.0 && r.nose_force_n > 0.0));
    assert!(estimate_dip(&rows).unwrap().two_contact_length_m > 0.0);
}

/// The wheel's tread-datum height over one section with its centre above it (ξ = 0): the
/// rigid touch of the module docs of `trajectory` without the longitudinal search,
/// max over y of h(y) − z_w(y), y every 0.05 mm where both profiles are defined.
fn datum_height_over(rail: &Profile, wheel: &Profile) -> f64 {
    let (a, b) = rail.y_range();
    let n = ((b - a) / 5e-5).ceil() as usize;
    (0..=n)
        .filter_map(|k| {
            let y = a + (b - a) * k as f64 / n as f64;
            Some(rail.z_at(y)? - wheel.z_at(y)?)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The UK crossing's slices 34–35 (wing rail, x = −0.318 to −0.284 m) and 116–117 (nose,
/// 1.714 to 1.732 m) share their running top: a plane z = y/20 (file frame, within 1.3 µm
/// for y = −8 … 24 mm). Beside it lies a second, lower body that reaches 5 mm below the top
/// in one slice of each pair only: the wing rail's field-side platform (5.2 mm below the
/// top in slice 34, 4.5 mm in 35) and the nose's diverging leg (present in 116 only). The
/// interpolation between them keeps the plane, and the wheel's rigid height across them
/// stays at the slices' (when the corners of the parts were taken per slice, the sections
/// sagged by up to 0.21 and 0.51 mm under a wheel centred over them, and the trajectory by
/// 65 and 80 µm).
#[test]
fn uk_crossing_interpolation_keeps_the_top_both_slices_share() {
    let c = MeasuredCrossing::new(MeasuredCrossingParams {
        file: data("uk_crossing"),
        ..Default::default()
    })
    .unwrap();
    let dy = c.applied_y_shift();
    let w = s1002();
    for (rail, x0, x1, y1_mm) in [
        (WING, -0.31754_f64, -0.28435, 30),
        (NOSE, 1.71408, 1.73173, 24),
    ] {
        let n = ((x1 - x0) / 1e-3).floor() as usize;
        let ends = [x0, x1].map(|x| rigid_touch(&c, &w, R0, 0.0, x)[rail].unwrap().height_m);
        for k in 0..=n {
            let x = x0 + k as f64 * 1e-3;
            let p = c.sections(x).rails[rail].clone().unwrap();
            for y_mm in -8..=y1_mm {
                let y = y_mm as f64 * 1e-3;
                let z = p.z_at(y + dy).unwrap();
                assert!(
                    (z - y / 20.0).abs() < 5e-6,
                    "rail {rail} x {x}: z({y_mm} mm) = {z}, plane {}",
                    y / 20.0
                );
            }
            let h = rigid_touch(&c, &w, R0, 0.0, x)[rail].unwrap().height_m;
            assert!(
                h > ends[0].min(ends[1]) - 5e-6,
                "rail {rail} x {x}: rigid height {h}, ends {ends:?}"
            );
        }
    }
}

/// The two features of the UK crossing's trajectory besides the transition are in its
/// slices: the ends of the crossing's flat 1:20 top. The plain rail (slices 1–11 and
/// 138–148) has a crowned head, on which the wheel's datum rides 0.12 mm above the file's
/// zero; on the flat top (slices 21–46 on the wing rail, 99–112 on the nose) it rides
/// 0.73 mm up, touching near the flat's field-side edge. Entry, slices 12–21 (x = −0.718 to
/// −0.616 m): the head's field side rises 4 mm, the wheel first drops 0.06 mm (slice 14)
/// as the crown flattens under it and then steps up 0.61 mm. Exit, slices 117–138: the
/// flat's edge is rounded off and the head returns to the crown; the wheel descends
/// 0.70 mm from slice 128 to slice 133 (x = 1.939 m), 0.14 mm below the plain rail's
/// level, a V, and rises to that level by slice 138.
#[test]
fn uk_crossing_flat_top_ends_are_in_the_slices() {
    let c = MeasuredCrossing::new(MeasuredCrossingParams {
        file: data("uk_crossing"),
        ..Default::default()
    })
    .unwrap();
    let dy = c.applied_y_shift();
    let w = s1002();
    let raw = load_section_folder(data("uk_crossing")).unwrap();
    let slice = |i: usize| &raw.slices[i - 1];
    let z0 = |i: usize| datum_height_over(&slice(i).1.translated(dy, 0.0), &w);
    let spread = |v: &[f64]| {
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    let plain: Vec<f64> = (1..=11).chain(138..=148).map(z0).collect();
    let flat: Vec<f64> = (21..=46).chain(99..=112).map(z0).collect();
    assert!(
        spread(&plain) < 2e-6 && spread(&flat) < 2e-6,
        "{plain:?} {flat:?}"
    );
    let (zp, zf) = (plain[0], flat[0]);
    assert!(
        (zp - 0.1225e-3).abs() < 1e-6 && (zf - 0.7341e-3).abs() < 1e-6,
        "{zp} {zf}"
    );
    // Entry: the field side of the head rises 4 mm, the wheel dips, then steps up.
    let zy = |i: usize, y: f64| slice(i).1.z_at(y).unwrap();
    assert!(zy(11, 0.025) < -2.7e-3 && (zy(21, 0.025) - 1.25e-3).abs() < 1e-5);
    assert!((slice(12).0 + 0.71784).abs() < 1e-9 && (slice(21).0 + 0.61622).abs() < 1e-9);
    assert!(z0(14) < zp - 0.06e-3, "{}", z0(14));
    assert!(zf - zp > 0.6e-3);
    // Exit: a V 0.7 mm deep below the flat, 0.14 mm below the plain rail, at slice 133.
    let exit: Vec<f64> = (128..=138).map(z0).collect();
    let (k, zmin) =
        exit.iter().enumerate().fold(
            (0, f64::INFINITY),
            |b, (k, &z)| if z < b.1 { (k, z) } else { b },
        );
    assert_eq!(k + 128, 133);
    assert!((slice(133).0 - 1.93869).abs() < 1e-9);
    assert!(exit[0] - zmin > 0.69e-3 && zp - zmin > 0.14e-3, "{exit:?}");
    // And so in the rigid heights over the interpolated crossing.
    let h = |x: f64| rigid_touch(&c, &w, R0, 0.0, x)[WING].map(|t| t.height_m);
    let hn = |x: f64| rigid_touch(&c, &w, R0, 0.0, x)[NOSE].map(|t| t.height_m);
    assert!((h(-0.80).unwrap() - zp).abs() < 1e-6 && (h(-0.55).unwrap() - zf).abs() < 1e-6);
    assert!((hn(1.60).unwrap() - zf).abs() < 1e-6 && (hn(2.05).unwrap() - zp).abs() < 1e-6);
    let v = (0..=70)
        .map(|k| hn(1.90 + k as f64 * 1e-3).unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(zp - v > 0.14e-3, "{v}");
}

#[test]
fn missing_files_are_named() {
    let missing = data("no_such_crossing.slcs");
    let e = MeasuredCrossing::new(MeasuredCrossingParams {
        file: missing.clone(),
        ..Default::default()
    })
    .unwrap_err();
    assert!(e.to_string().contains("no_such_crossing.slcs"), "{e}");
    let e = MeasuredCrossing::new(MeasuredCrossingParams {
        file: data("no_such_folder"),
        ..Default::default()
    })
    .unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("no_such_folder"),
        "{e}"
    );
    // A positions file naming a section that is not there: the positions file, its line
    // and the section file.
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        data("uk_crossing/Crossing_4.txt"),
        dir.path().join("Crossing_4.txt"),
    )
    .unwrap();
    let pos = dir.path().join("SectionPositionCrossing.txt");
    std::fs::write(&pos, "4 -0.99474\n\n 5 -0.89474\n").unwrap();
    match load_section_folder(dir.path()).unwrap_err() {
        Error::Input {
            file,
            field,
            reason,
        } => {
            assert!(file.ends_with("SectionPositionCrossing.txt"), "{file}");
            assert_eq!(field, "line 3");
            assert!(reason.contains("Crossing_5.txt"), "{reason}");
        }
        e => panic!("{e}"),
    }
    std::fs::write(&pos, "4 -0.99474\n5 x\n").unwrap();
    let e = load_section_folder(&pos).unwrap_err();
    assert!(e.to_string().contains("line 2"), "{e}");
}

#[test]
fn crossing_1d_covers_the_range_and_is_constant_beyond() {
    let sp = load_slices(data("cross+wing.slcs")).unwrap();
    let c = MeasuredCrossing::from_slices(
        sp,
        MeasuredCrossingParams {
            tcp_position_m: -0.1,
            ..Default::default()
        },
    )
    .unwrap();
    let (r0, r1) = c.x_range();
    assert!((r0 - 0.1).abs() < 1e-12 && (r1 - 0.7).abs() < 1e-12);
    let h = crossing_1d(&c, &s1002(), R0, 0.0, 0.02).unwrap();
    let half = 0.1 * R0;
    assert!(h.x[0] <= 0.1 - half && *h.x.last().unwrap() >= 0.7 + half);
    // Beyond the range extended by Ξ the heights are those at its ends.
    let end = h.z[WING].len() - 1;
    assert!((h.z[NOSE][0].unwrap() - h.z[NOSE][1].unwrap()).abs() < 1e-12);
    assert!((h.z[NOSE][end].unwrap() - h.z[NOSE][end - 1].unwrap()).abs() < 1e-12);
    // The same rows computed one by one.
    for (i, &x) in h.x.iter().enumerate().step_by(7) {
        let t = rigid_touch(&c, &s1002(), R0, 0.0, x);
        let near = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => (a - b).abs() < 1e-12,
            (a, b) => a.is_none() && b.is_none(),
        };
        assert!(near(h.z[WING][i], t[WING].map(|t| t.height_m)), "x {x}");
        assert!(near(h.z[NOSE][i], t[NOSE].map(|t| t.height_m)), "x {x}");
    }
    assert!(crossing_1d(&c, &s1002(), R0, 0.0, 0.0)
        .unwrap_err()
        .is_input());
}

#[test]
#[ignore]
fn costs() {
    use std::time::Instant;
    let wheel = s1002();
    let c = GenericCrossing::new(GenericCrossingParams::default()).unwrap();
    let t = Instant::now();
    let n = 200;
    for k in 0..n {
        std::hint::black_box(rigid_touch(&c, &wheel, R0, 0.0, 0.1 + 0.003 * k as f64));
    }
    eprintln!("generic rigid_touch: {:?} per call", t.elapsed() / n);
    let m = MeasuredCrossing::new(MeasuredCrossingParams {
        file: data("uk_crossing"),
        ..Default::default()
    })
    .unwrap();
    let t = Instant::now();
    for k in 0..n {
        std::hint::black_box(rigid_touch(&m, &wheel, R0, 0.0, 0.1 + 0.003 * k as f64));
    }
    eprintln!("UK rigid_touch: {:?} per call", t.elapsed() / n);
    let t = Instant::now();
    let h = crossing_1d_window(&c, &wheel, R0, 0.0, -5.0, 5.0, 1e-3).unwrap();
    eprintln!(
        "generic crossing_1d, 10 m at 1 mm: {:?} ({} rows)",
        t.elapsed(),
        h.x.len()
    );
    let t = Instant::now();
    let h = crossing_1d_window(&m, &wheel, R0, 0.0, -5.0, 5.0, 1e-3).unwrap();
    eprintln!(
        "UK crossing_1d, 10 m at 1 mm: {:?} ({} rows)",
        t.elapsed(),
        h.x.len()
    );
    let t = Instant::now();
    let (_, e) = designed(18.0);
    eprintln!("designed 18 mrad: {:?} {e:?}", t.elapsed());
}

#[test]
fn generic_dip_angle_with_a_lateral_shift() {
    // The wheel 5 mm towards the field side: the tread meets the rails elsewhere, the
    // offsets differ, the requested dip holds.
    let (c, e) = design_generic(
        GenericCrossingParams::default(),
        &s1002(),
        R0,
        0.005,
        0.012,
        &hertz(),
    )
    .unwrap();
    assert!((e.estimated_dip_angle_mrad - 12.0).abs() < 0.5, "{e:?}");
    let (c0, _) = designed(12.0);
    let diff = (0..100)
        .map(|k| -0.5 + 0.01 * k as f64)
        .map(|x| (c.offsets().at(WING, x) - c0.offsets().at(WING, x)).abs())
        .fold(0.0f64, f64::max);
    assert!(diff > 1e-5, "{diff}");
}
