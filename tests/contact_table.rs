//! Contact geometry, per-rail contact tables and per-step NORM (`railimpact::contact`)
//! through the profile path, against independent answers: the Hertz ellipse by elliptic
//! integrals (CONTACT's circular test-bank profiles), identities of the complementarity
//! problem (force vs approach given, separate patches = sum of single solutions), the
//! tables' interpolation against direct solves, the cache round trip, bad input, and the
//! size of the wing–nose elastic interaction the per-rail tables leave out.

use railimpact::cache::{Cache, Outcome};
use railimpact::contact::gap::{ContactGeometry, GeometrySettings};
use railimpact::contact::table::{self, ContactTable, TableSettings};
use railimpact::contact::{
    hertz_ellipse, solve_static, ElasticPair, NormParams, PerStepSolver, Prescribed, StaticRequest,
    UniformRail,
};
use railimpact::geometry::crossing::{CrossingSurface, RailSections};
use railimpact::geometry::{load_profile, Profile, ProfileKind};
use railimpact::Error;
use std::f64::consts::PI;
mod common;
use common::{corrupt_entry, data, edge, rel};

const F0: f64 = 100e3;
const R0: f64 = 0.46;

fn tight() -> NormParams {
    NormParams {
        tol: 1e-9,
        ..NormParams::default()
    }
}

/// A cylindrical wheel (no lateral curvature) 140 mm wide.
fn cylinder_wheel() -> Profile {
    Profile::new(
        vec![(-0.07, 0.0), (0.0, 0.0), (0.07, 0.0)],
        ProfileKind::Wheel,
        "cylinder",
    )
    .unwrap()
}

/// A circular crown of radius `r` (m) centred at y = `yc`, top at `top` (m), over
/// |y − yc| ≤ `half` (m), points every 0.1 mm.
fn crown(r: f64, yc: f64, top: f64, half: f64) -> Vec<(f64, f64)> {
    let n = (2.0 * half / 1e-4).round() as i64;
    (0..=n)
        .map(|i| {
            let y = -half + i as f64 * 1e-4;
            (yc + y, top + (r * r - y * y).sqrt() - r)
        })
        .collect()
}

fn rail(points: Vec<(f64, f64)>) -> Profile {
    Profile::new(points, ProfileKind::Rail, "test rail").unwrap()
}

/// Two rails (wing at y = +d/2, nose at y = −d/2), R300 crowns, the nose `drop` lower.
struct TwoRails {
    d: f64,
    drop: f64,
}

impl CrossingSurface for TwoRails {
    fn sections(&self, _x: f64) -> RailSections {
        RailSections {
            rails: [
                Some(rail(crown(0.3, 0.5 * self.d, 0.0, 0.02))),
                Some(rail(crown(0.3, -0.5 * self.d, -self.drop, 0.02))),
            ],
        }
    }
    fn x_range(&self) -> (f64, f64) {
        (0.0, 0.0)
    }
    fn cache_inputs(&self) -> serde_json::Value {
        serde_json::json!({"two_rails": [self.d, self.drop]})
    }
    fn describe(&self) -> String {
        "two R300 crowns".into()
    }
}

/// One rail varying along x: an R300 crown whose lateral scale grows as 1 + 2x (crown
/// radius 0.3·(1 + 2x)²) and which rises at 5 mrad, on 0 ≤ x ≤ 0.05 m (level beyond: the
/// kinks at the ends change the contact's shape within ≈ 15 mm of them).
struct Ramp;

impl CrossingSurface for Ramp {
    fn sections(&self, x: f64) -> RailSections {
        let x = x.clamp(0.0, 0.05);
        let s = 1.0 + 2.0 * x;
        let pts = crown(0.3, 0.0, 0.0, 0.03)
            .into_iter()
            .map(|(y, z)| (y * s, z + 5e-3 * x))
            .collect();
        RailSections {
            rails: [Some(rail(pts)), None],
        }
    }
    fn x_range(&self) -> (f64, f64) {
        (0.0, 0.05)
    }
    fn cache_inputs(&self) -> serde_json::Value {
        serde_json::json!("ramp")
    }
    fn describe(&self) -> String {
        "ramp".into()
    }
}

/// A sharp ridge (slopes ±0.1 on an R300 crown, the apex a profile point) running
/// obliquely at 1:24 in plan, like the generic nose top where two rail heads meet.
struct ObliqueRidge;

impl CrossingSurface for ObliqueRidge {
    fn sections(&self, x: f64) -> RailSections {
        let yr = x / 24.0;
        let pts = (-200..=200)
            .map(|j| {
                let s = j as f64 * 1e-4;
                (yr + s, -0.1 * s.abs() - s * s / 0.6)
            })
            .collect();
        RailSections {
            rails: [None, Some(rail(pts))],
        }
    }
    fn x_range(&self) -> (f64, f64) {
        (-1.0, 1.0)
    }
    fn cache_inputs(&self) -> serde_json::Value {
        serde_json::json!("ridge")
    }
    fn describe(&self) -> String {
        "oblique ridge".into()
    }
}

fn settings(cell_x: f64, cell_y: f64) -> TableSettings {
    let mut s = TableSettings::default();
    s.geometry.cell_x_m = cell_x;
    s.geometry.cell_y_m = cell_y;
    s
}

struct HertzRun {
    a: f64,
    b: f64,
    p0: f64,
    approach: f64,
    area: f64,
    force: f64,
}

/// The circular test-bank wheel (R 100 mm, R0 = 460 mm) on the circular rail (R 300 mm)
/// through profiles, uniform rail, contact geometry and NORM at force F0.
fn circular_hertz(cell_x: f64, cell_y: f64) -> HertzRun {
    let wheel = load_profile(data("circ_r100.prw")).unwrap();
    let surface = UniformRail::new(load_profile(data("circ_r300.prr")).unwrap());
    let mut s = settings(cell_x, cell_y);
    s.norm_tol = 1e-8;
    let geom =
        ContactGeometry::new(&surface, &wheel, &s.geometry, s.pair(), s.params(), "test").unwrap();
    let touches = geom.touch(0.0);
    let t = touches[0].unwrap();
    assert!(t.y_m.abs() < 1e-4 && t.xi_m.abs() < 1e-6, "{t:?}");
    let (problem, sol) = geom
        .solve_growing(
            0.0,
            &touches,
            [true, false],
            Prescribed::Force(F0),
            2e-4,
            None,
        )
        .unwrap()
        .unwrap();
    assert_eq!(problem.patches.len(), 1);
    assert!(!sol.info.touches_border);
    let g = &problem.patches[0];
    let spec = *g.grid.spec();
    let p = &sol.patches[0].pressure;
    // The lattice puts a cell centre at ξ = 0, y = 0 (the touching point).
    let (cx, cy) = ((-g.m0) as usize, (-g.k0) as usize);
    assert!(spec.x(cx).abs() < 1e-12 && spec.y(cy).abs() < 1e-12);
    let side = |f: &dyn Fn(usize) -> (f64, f64), n: usize, c: usize| {
        let plus: Vec<_> = (c..n).map(f).collect();
        let minus: Vec<_> = (0..=c).rev().map(f).map(|(s, p)| (-s, p)).collect();
        0.5 * (edge(&plus) + edge(&minus))
    };
    let a = side(&|ix| (spec.x(ix), p[spec.index(ix, cy)]), spec.nx, cx);
    let b = side(&|iy| (spec.y(iy), p[spec.index(cx, iy)]), spec.ny, cy);
    let loads = problem.rail_loads(&sol);
    HertzRun {
        a,
        b,
        p0: loads[0].p_max_pa,
        approach: sol.approach,
        area: loads[0].area_m2,
        force: loads[0].force_n,
    }
}

#[test]
fn norm_through_the_profiles_reproduces_hertz_and_converges_with_the_cells() {
    // Curvatures: wheel R0 = 460 mm along x; the profiles' R 100 mm and R 300 mm along y.
    let e_star = ElasticPair::default().e_star();
    let h = hertz_ellipse(0.5 / R0, 0.5 * (1.0 / 0.1 + 1.0 / 0.3), F0, e_star).unwrap();
    let mut errors = Vec::new();
    for (cx, cy) in [(0.4e-3, 0.16e-3), (0.2e-3, 0.08e-3), (0.1e-3, 0.04e-3)] {
        let r = circular_hertz(cx, cy);
        assert!(rel(r.force, F0) < 1e-9);
        let e = [
            rel(r.a, h.a),
            rel(r.b, h.b),
            rel(r.p0, h.p0),
            rel(r.approach, h.approach),
            rel(r.area, PI * h.a * h.b),
        ];
        println!(
            "cells {:.2} × {:.2} mm: a {:+.2e} b {:+.2e} p0 {:+.2e} δ {:+.2e} area {:+.2e}",
            cx * 1e3,
            cy * 1e3,
            r.a / h.a - 1.0,
            r.b / h.b - 1.0,
            r.p0 / h.p0 - 1.0,
            r.approach / h.approach - 1.0,
            r.area / (PI * h.a * h.b) - 1.0
        );
        errors.push(e);
    }
    let fine = errors[1];
    assert!(fine[0] < 0.01 && fine[1] < 0.01, "semi-axes {fine:?}");
    assert!(fine[2] < 0.01 && fine[3] < 0.01, "p0, δ {fine:?}");
    assert!(fine[4] < 0.02, "area {fine:?}");
    // Convergence: semi-axes, approach and area errors shrink with the cells. (Not p0:
    // the wheel file has one point 49 nm off its circle, at y = 0; interpolating the raw
    // points puts that bump into the gap, and the finer cells resolve its pressure peak.)
    for w in errors.windows(2) {
        for q in [0, 1, 3, 4] {
            assert!(w[1][q] < w[0][q], "quantity {q}: {errors:?}");
        }
    }
}

#[test]
fn force_and_approach_prescribed_agree_through_the_per_step_solver() {
    let surface = UniformRail::new(railimpact::geometry::builtin("60E1").unwrap());
    let wheel = railimpact::geometry::builtin("S1002").unwrap();
    let s = TableSettings {
        norm_tol: 1e-9,
        ..TableSettings::default()
    };
    let mut solver = PerStepSolver::new(&surface, &wheel, &s, "test").unwrap();
    let by_force = solver.solve(0.0, Prescribed::Force(F0)).unwrap();
    assert!(rel(by_force.force_n, F0) < 1e-9);
    let by_approach = solver
        .solve(0.0, Prescribed::Approach(by_force.approach_m))
        .unwrap();
    assert!(
        rel(by_approach.force_n, F0) < 1e-6,
        "{}",
        by_approach.force_n
    );
    // The stiffness is the slope of F(δ): compare with a secant 0.2 µm wide.
    let up = solver
        .solve(0.0, Prescribed::Approach(by_force.approach_m + 1e-7))
        .unwrap();
    let down = solver
        .solve(0.0, Prescribed::Approach(by_force.approach_m - 1e-7))
        .unwrap();
    let secant = (up.force_n - down.force_n) / 2e-7;
    assert!(
        rel(by_approach.stiffness_n_per_m, secant) < 2e-3,
        "{} vs {secant}",
        by_approach.stiffness_n_per_m
    );
    // Hertz-like: dF/dδ ≈ 1.5 F/δ (S1002 on 60E1 is close to elliptic at the tread).
    assert!(rel(secant, 1.5 * F0 / by_force.approach_m) < 0.1);
}

#[test]
fn two_far_apart_patches_equal_the_sum_of_two_single_solutions() {
    let wheel = cylinder_wheel();
    let both = TwoRails {
        d: 0.06,
        drop: 20e-6,
    };
    let s = TableSettings {
        norm_tol: 1e-10,
        ..TableSettings::default()
    };
    let mut solver = PerStepSolver::new(&both, &wheel, &s, "t").unwrap();
    let joint = solver.solve(0.0, Prescribed::Force(F0)).unwrap();
    let touches = joint.touches;
    let (zw, zn) = (touches[0].unwrap().height_m, touches[1].unwrap().height_m);
    assert!((zw - zn - 20e-6).abs() < 1e-9, "{zw} {zn}");
    // Two grids (the crowns are 60 mm apart).
    let geom = solver.geometry();
    let problem = geom
        .problem(0.0, &touches, [true, true], joint.approach_m)
        .unwrap()
        .unwrap();
    assert_eq!(problem.patches.len(), 2);
    // Each rail alone, at its own approach δ_k = δ_env − (Z_env − Z_k).
    let single = |rail: usize, delta: f64| {
        let (p, sol) = geom
            .solve_growing(
                0.0,
                &touches,
                [rail == 0, rail == 1],
                Prescribed::Approach(delta),
                delta,
                None,
            )
            .unwrap()
            .unwrap();
        (p.rail_loads(&sol)[rail], sol.force)
    };
    let (w, fw) = single(0, joint.approach_m);
    let (n, fn_) = single(1, joint.approach_m - (zw - zn));
    assert!(fw > 0.5 * F0 && fn_ > 0.2 * F0, "{fw} {fn_}");
    assert!(rel(fw + fn_, F0) < 1e-6, "{fw} + {fn_}");
    assert!(rel(joint.rails[0].force_n, w.force_n) < 1e-6);
    assert!(rel(joint.rails[1].force_n, n.force_n) < 1e-6);
    assert!((joint.rails[1].y_m - n.y_m).abs() < 1e-9 && n.y_m < -0.02);
    // The wheel's datum height given instead: δ_env = Z_env − Z.
    let by_height = solver
        .solve_datum_height(0.0, zw - joint.approach_m)
        .unwrap();
    assert!(rel(by_height.force_n, F0) < 1e-6, "{}", by_height.force_n);
    assert_eq!(solver.envelope_height(0.0), Some(zw));
    // And the per-rail tables, which solve each rail alone, give the same total.
    let t = ContactTable::build(&both, &wheel, &s, "t").unwrap();
    let total: f64 = (0..2)
        .map(|k| {
            let z = t.touch_height(k, 0.0).unwrap();
            t.rail_force(k, 0.0, z - (zw - joint.approach_m)).unwrap().0
        })
        .sum();
    assert!(rel(total, F0) < 5e-3, "table total {total}");
    // Each rail's patch at that approach carries the same force, over a positive area,
    // with a peak pressure above the mean F/A.
    for k in 0..2 {
        let delta = t.touch_height(k, 0.0).unwrap() - (zw - joint.approach_m);
        let (f, _) = t.rail_force(k, 0.0, delta).unwrap();
        let p = t.rail_patch(k, 0.0, delta).unwrap();
        assert!(rel(p.force_n, f) < 1e-12, "{} vs {f}", p.force_n);
        assert!(
            p.area_m2 > 0.0 && p.p_max_pa > p.force_n / p.area_m2,
            "{p:?}"
        );
    }
}

#[test]
fn pressures_gaps_and_complementarity_on_s1002_over_inclined_60e1() {
    // The Manchester benchmark's rail (60E1 inclined 1:40) under S1002, tread contacts.
    let surface = UniformRail::new(load_profile(data("MBench_UIC60_v3.prr")).unwrap());
    let wheel = railimpact::geometry::builtin("S1002").unwrap();
    // Shifted towards the track centre so that the tread (not the flange root) touches.
    for lateral in [-6e-3, -10e-3, -14e-3] {
        let geometry = GeometrySettings {
            lateral_shift_m: lateral,
            ..GeometrySettings::default()
        };
        let geom = ContactGeometry::new(
            &surface,
            &wheel,
            &geometry,
            ElasticPair::default(),
            tight(),
            "t",
        )
        .unwrap();
        let touches = geom.touch(0.0);
        let (problem, sol) = geom
            .solve_growing(
                0.0,
                &touches,
                [true, true],
                Prescribed::Force(F0),
                3e-4,
                None,
            )
            .unwrap()
            .unwrap();
        // Undeformed gap ≥ 0 (the rigid touch is the exact first contact) and 0 at the
        // touching point, where the lattice puts a cell centre.
        let onset = problem.onset();
        let t = touches[0].unwrap();
        assert!(onset.abs() < 1e-10, "onset {onset}, touch {t:?}");
        let scale = sol.approach;
        for (grid, s) in problem.patches.iter().zip(&sol.patches) {
            for ((&p, &g), &h) in s.pressure.iter().zip(&s.gap).zip(&grid.gap) {
                assert!(p >= 0.0 && h >= -1e-10);
                assert!(g > -1e-6 * scale, "penetration {g}");
                if p > 0.0 {
                    assert!(g.abs() < 1e-6 * scale, "loaded cell with gap {g}");
                }
            }
        }
        assert!(rel(sol.force, F0) < 1e-9 && !sol.info.touches_border);
    }
}

#[test]
fn table_interpolation_reproduces_direct_solves_between_nodes() {
    let wheel = cylinder_wheel();
    let s = TableSettings {
        approaches: 12,
        norm_tol: 1e-8,
        ..TableSettings::default()
    };
    let t = ContactTable::build(&Ramp, &wheel, &s, "t").unwrap();
    assert_eq!(t.positions(), 6);
    assert!(t.rails[1].iter().all(Option::is_none));
    // At the nodes: the tabulated force carries 5 F0 at the top.
    let (lo, hi) = t.approach_range(0, 0).unwrap();
    assert!(lo.abs() < 1e-6);
    assert!(rel(t.rail_force(0, 0.0, hi).unwrap().0, 5.0 * F0) < 1e-6);
    // Between positions and approaches: a direct single-rail solve at (x, δ).
    let mut solver = PerStepSolver::new(&Ramp, &wheel, &s, "t").unwrap();
    let mut worst: f64 = 0.0;
    for &x in &[0.02, 0.0237, 0.0265] {
        for frac in [0.07, 0.33, 0.61, 0.95, 1.2] {
            let delta = frac * hi;
            let direct = solver.solve(x, Prescribed::Approach(delta)).unwrap();
            let (f, k) = t.rail_force(0, x, delta).unwrap();
            let e = rel(f, direct.force_n);
            worst = worst.max(e);
            // 0.2 %: the table's nodes are direct solves on the same cells; between them
            // q = F^{2/3} is exact for Hertz, so what remains is how much the discrete
            // solution's departure from Hertz (≈ 1 % here, from the cells at the patch
            // edge) changes between nodes, plus the x-interpolation of a crown radius
            // changing 4 % per 10 mm (F ∝ R_e^{1/4} at fixed δ: second difference ≪ 0.01 %).
            assert!(
                e < 2e-3,
                "x {x}, δ {delta}: table {f} vs direct {}",
                direct.force_n
            );
            assert!(
                rel(k, direct.stiffness_n_per_m) < 0.05,
                "stiffness {k} vs {}",
                direct.stiffness_n_per_m
            );
        }
    }
    println!("worst relative force error table vs direct: {worst:.2e}");
    // Positions are independent: one thread gives the same table, bit for bit.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| ContactTable::build(&Ramp, &wheel, &s, "t").unwrap());
    assert_eq!(one.to_bytes(), t.to_bytes());
    // Monotone in δ at every x.
    let mut last = 0.0;
    for i in 0..300 {
        let (f, k) = t.rail_force(0, 0.021, i as f64 * 2e-6 - 1e-5).unwrap();
        assert!(f >= last && k >= 0.0);
        last = f;
    }
}

#[test]
fn table_is_cached_bit_identical_and_a_corrupt_entry_is_rebuilt() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Cache::open(dir.path()).unwrap();
    let surface = UniformRail::new(railimpact::geometry::builtin("60E1").unwrap());
    let wheel = railimpact::geometry::builtin("S1002").unwrap();
    let s = TableSettings {
        approaches: 4,
        ..TableSettings::default()
    };
    let (a, o1) = table::load_or_build(&cache, &surface, &wheel, &s, "t").unwrap();
    assert_eq!(o1, Outcome::Built);
    assert_eq!(ContactTable::from_bytes(&a.to_bytes()).unwrap(), *a);
    let cache2 = Cache::open(dir.path()).unwrap();
    let (b, o2) = table::load_or_build(&cache2, &surface, &wheel, &s, "t").unwrap();
    assert!(o2.is_hit());
    assert_eq!(b.to_bytes(), a.to_bytes());
    assert_eq!(
        a.rail_force(0, 0.3, 1e-4).unwrap(),
        b.rail_force(0, 0.3, 1e-4).unwrap()
    );
    // Another lateral shift is another entry.
    let mut shifted = s;
    shifted.geometry.lateral_shift_m = 1e-3;
    assert_ne!(
        table::cache_inputs(&surface, &wheel, &s),
        table::cache_inputs(&surface, &wheel, &shifted)
    );
    // Corrupt the stored payload: detected, rebuilt, identical.
    corrupt_entry(dir.path(), table::CACHE_KIND, 0x10);
    let cache3 = Cache::open(dir.path()).unwrap();
    let (c, o3) = table::load_or_build(&cache3, &surface, &wheel, &s, "t").unwrap();
    assert!(matches!(o3, Outcome::Rebuilt { .. }), "{o3:?}");
    assert_eq!(c.to_bytes(), a.to_bytes());
}

#[test]
fn static_solve_output_shape_and_bad_input() {
    let mut req = StaticRequest::new("S1002", "60E1", Prescribed::Force(F0));
    let r = solve_static(&req).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["approach_um", "patches"]);
    let patch = v["patches"][0].as_object().unwrap();
    let mut pk: Vec<&String> = patch.keys().collect();
    pk.sort();
    assert_eq!(pk, ["area_mm2", "force_n", "pmax_mpa", "x_mm", "y_mm"]);
    let total: f64 = r.patches.iter().map(|p| p.force_n).sum();
    assert!(rel(total, F0) < 1e-9);
    assert!(
        r.approach_um > 50.0 && r.approach_um < 200.0,
        "{}",
        r.approach_um
    );
    // The pressure map: MPa × 0.25 mm² cells = N.
    let mapped: f64 = r.pressure.iter().map(|c| c.pressure_mpa * 0.25).sum();
    assert!(rel(mapped, F0) < 1e-9, "{mapped}");
    // Approach given: the same state.
    req.load = Prescribed::Approach(r.approach_um * 1e-6);
    let by_approach = solve_static(&req).unwrap();
    let f: f64 = by_approach.patches.iter().map(|p| p.force_n).sum();
    assert!(rel(f, F0) < 1e-4, "{f}");

    // A slices file as the rail: the section varies along x, x selects the position.
    let mut sliced = StaticRequest::new("S1002", "cross+wing.slcs", Prescribed::Force(F0));
    sliced.base_dir = data("");
    sliced.x_m = 0.3;
    sliced.lateral_shift_m = 0.03;
    let r = solve_static(&sliced).unwrap();
    let total: f64 = r.patches.iter().map(|p| p.force_n).sum();
    assert!(rel(total, F0) < 1e-9);
    assert!(r.patches.iter().all(|p| (p.x_mm - 300.0).abs() < 20.0));

    // Negative force: an input error naming the flag.
    req.load = Prescribed::Force(-5e3);
    match solve_static(&req) {
        Err(e @ Error::Input { .. }) => {
            assert!(e.to_string().contains("--force-kn"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    // A missing profile file: an input error naming the file.
    let mut missing = StaticRequest::new("S1002", "no/such/rail.prr", Prescribed::Force(F0));
    match solve_static(&missing) {
        Err(e @ Error::Input { .. }) => assert!(e.to_string().contains("no/such/rail.prr"), "{e}"),
        other => panic!("{other:?}"),
    }
    missing.rail = "missing.slcs".into();
    match solve_static(&missing) {
        Err(e @ Error::Input { .. }) => assert!(e.to_string().contains("missing.slcs"), "{e}"),
        other => panic!("{other:?}"),
    }
    // A rail file given as the wheel.
    let mut swapped = StaticRequest::new("circ_r300.prr", "60E1", Prescribed::Force(F0));
    swapped.base_dir = data("");
    match solve_static(&swapped) {
        Err(e @ Error::Input { .. }) => assert!(e.to_string().contains("--wheel"), "{e}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn wing_nose_interaction_left_out_by_the_per_rail_tables_is_as_estimated() {
    // Wing and nose crowns 60 mm apart at the same height, 100 kN in all: solved on
    // separate grids (as the per-rail tables do) and on one grid (interaction kept).
    let wheel = cylinder_wheel();
    let both = TwoRails { d: 0.06, drop: 0.0 };
    let s = TableSettings {
        norm_tol: 1e-9,
        ..TableSettings::default()
    };
    let mut apart = PerStepSolver::new(&both, &wheel, &s, "t").unwrap();
    let sep = apart.solve(0.0, Prescribed::Force(F0)).unwrap();
    let mut merged_settings = s;
    merged_settings.geometry.merge_distance_m = 1.0;
    let mut merged = PerStepSolver::new(&both, &wheel, &merged_settings, "t").unwrap();
    let one = merged
        .solve(0.0, Prescribed::Approach(sep.approach_m))
        .unwrap();
    assert!(one.cells > sep.cells, "one grid spans both rails");
    // Boussinesq estimate: each patch lowers the other's surface by u = F/(π E* d), so at
    // the same approach each carries k·u less, k = dF_k/dδ.
    let e_star = s.pair().e_star();
    let f_each = 0.5 * F0;
    let u = f_each / (PI * e_star * 0.06);
    let k_each = 0.5 * sep.stiffness_n_per_m;
    let estimate = 2.0 * k_each * u / F0;
    let measured = 1.0 - one.force_n / sep.force_n;
    println!(
        "interaction: total force −{:.2} % on one grid (estimate −{:.2} %), u = {:.2} µm",
        100.0 * measured,
        100.0 * estimate,
        u * 1e6
    );
    assert!(
        measured > 0.0 && rel(measured, estimate) < 0.25,
        "{measured} vs {estimate}"
    );
    // Equivalently, at the same total force the approach grows by about u.
    let one_f = merged.solve(0.0, Prescribed::Force(F0)).unwrap();
    let du = one_f.approach_m - sep.approach_m;
    assert!(rel(du, u) < 0.3, "Δδ = {du} vs u = {u}");
}

#[test]
fn a_ridge_moving_sideways_gives_the_same_contact_at_every_position() {
    // Under a cylindrical wheel the oblique ridge is the same problem at every x, shifted
    // sideways by x/24. The lattice is fixed to the touching point and the sections are
    // taken exactly at every cell column, so the force at a fixed approach must not depend
    // on x: a lattice fixed to the track would sample the ridge at an offset cycling every
    // Δy·24 = 12 mm of x (onset 0 … 0.1·Δy/2 = 25 µm, the force ±2–3 % at 100 µm).
    let wheel = cylinder_wheel();
    let s = TableSettings {
        norm_tol: 1e-10,
        ..TableSettings::default()
    };
    let mut solver = PerStepSolver::new(&ObliqueRidge, &wheel, &s, "t").unwrap();
    let forces: Vec<f64> = [0.0, 3.7e-4, 1.1e-3, 3.3e-3, 7.77e-3, 1.21e-2]
        .iter()
        .map(|&x| {
            let r = solver.solve(x, Prescribed::Approach(100e-6)).unwrap();
            assert!(
                (r.rails[1].y_m - x / 24.0).abs() < 1e-9,
                "centroid on the ridge"
            );
            r.force_n
        })
        .collect();
    let (lo, hi) = forces
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &f| (a.min(f), b.max(f)));
    assert!(lo > 10e3, "{forces:?}");
    assert!(hi / lo - 1.0 < 1e-6, "{forces:?}");
}
