//! Flexible wheel (docs/model.md §4): closed forms for simple shapes, published plate
//! frequencies, mesh convergence, mass, the receptance's limits, completeness of the modes,
//! the discrete form for the time loop and the cache payload. Small meshes: seconds.

use std::f64::consts::PI;

use railimpact::study::WheelGeometry;
use railimpact::wheel::axisym::{
    harmonic_modes, harmonic_modes_dense, theta_factor, HarmonicModes,
};
use railimpact::wheel::classify::nodal_weights;
use railimpact::wheel::section::revolved_volume;
use railimpact::wheel::*;
use railimpact::wheel::{RigidWheel, WheelDiscrete};

const RIGID: RigidWheel = RigidWheel {
    mass: 350.0,
    stiffness: 1.0e6,
    damping: 1.0e4,
};

fn hz(w: f64) -> f64 {
    w / (2.0 * PI)
}

/// Kinetic-energy fractions (r, z, θ) of a mode shape.
fn fractions(mesh: &Mesh, shape: &[[f64; 3]]) -> [f64; 3] {
    let w = nodal_weights(mesh);
    let mut e = [0.0; 3];
    for (wi, u) in w.iter().zip(shape) {
        for c in 0..3 {
            e[c] += wi * u[c] * u[c];
        }
    }
    let t: f64 = e.iter().sum();
    e.map(|v| v / t)
}

fn section() -> WheelSection {
    WheelSection::default()
}

/// Thin free ring, rectangular section (radial thickness t, axial width b), in-plane
/// flexure: ω_n² = EI n²(n²−1)² / (ρA R⁴ (n²+1)), I = b t³/12, A = b t (e.g. Soedel,
/// *Vibrations of Shells and Plates*, §5; Thompson 2009 §5.2).
#[test]
fn thin_free_ring_in_plane_flexural_modes_match_the_closed_form() {
    let (r, t, b): (f64, f64, f64) = (0.5, 0.01, 0.02);
    let mesh = Mesh::rectangle([r - t / 2.0, r + t / 2.0], [-b / 2.0, b / 2.0], 2, 2);
    assert!(mesh.fixed.iter().all(|f| !f));
    let (e, rho) = (STEEL.youngs_modulus, STEEL.density);
    let (i, a) = (b * t.powi(3) / 12.0, b * t);
    for n in 2u32..=5 {
        let nf = n as f64;
        let exact = (e * i * nf * nf * (nf * nf - 1.0).powi(2)
            / (rho * a * r.powi(4) * (nf * nf + 1.0)))
            .sqrt();
        let h = harmonic_modes(&mesh, &STEEL, n, 3.0 * exact).unwrap();
        let k = (0..h.omega.len())
            .find(|&k| fractions(&mesh, &h.shapes[k])[1] < 0.1)
            .expect("an in-plane mode");
        let err = h.omega[k] / exact - 1.0;
        assert!(
            err.abs() < 0.02,
            "n = {n}: {:.2} Hz vs {:.2} Hz ({:+.3} %)",
            hz(h.omega[k]),
            hz(exact),
            100.0 * err
        );
    }
}

/// The θ-factors c_0 = 2π, c_n = π: the breathing mode of a thin free ring,
/// ω² = E/(ρR²), and its rigid in-plane translation (n = 1) both have the ring's whole
/// mass as modal mass at a point of the mid-plane.
#[test]
fn free_ring_modal_masses_at_a_point_equal_the_ring_mass() {
    let (r, t, b): (f64, f64, f64) = (0.5, 0.01, 0.02);
    let mesh = Mesh::rectangle([r - t / 2.0, r + t / 2.0], [-b / 2.0, b / 2.0], 2, 2);
    let mass = STEEL.density * 2.0 * PI * mesh.first_moment();
    let node = mesh.find_node([r + t / 2.0, 0.0], 1e-12).unwrap();
    let breathing = (STEEL.youngs_modulus / STEEL.density).sqrt() / r;
    let h0 = harmonic_modes(&mesh, &STEEL, 0, 1.2 * breathing).unwrap();
    let k = (0..h0.omega.len())
        .rev()
        .find(|&k| h0.omega[k] > 1.0)
        .unwrap();
    assert!(
        (h0.omega[k] / breathing - 1.0).abs() < 0.005,
        "{} vs {}",
        h0.omega[k],
        breathing
    );
    let modal_mass = theta_factor(0) / h0.shapes[k][node][0].powi(2);
    assert!(
        (modal_mass / mass - 1.0).abs() < 0.01,
        "{modal_mass} vs {mass}"
    );
    // n = 1: two rigid modes (translation, tilt about a diameter; the tilt does not move
    // the mid-plane radially), whatever basis the solver picks.
    let h1 = harmonic_modes(&mesh, &STEEL, 1, 1.0).unwrap();
    assert_eq!(h1.omega.len(), 2);
    let gain: f64 = h1
        .shapes
        .iter()
        .map(|s| s[node][0].powi(2) / theta_factor(1))
        .sum();
    assert!((gain * mass - 1.0).abs() < 1e-9, "{}", gain * mass);
}

/// Annular plate clamped at its inner edge r = b and free at its outer edge r = a:
/// λ² = ω a² √(ρh/D), D = Eh³/(12(1−ν²)), the lowest mode (s = 0 nodal circles) of n = 0…3
/// nodal diameters, ν = 0.3. Leissa, *Vibration of Plates* (NASA SP-160, 1969), §2.3,
/// table for annular plates clamped inside and free outside (from Vogel & Skinner, J. Appl.
/// Mech. 1965); its b/a = 0.5 row, 13.0, 13.3, 14.7, 18.5, is reproduced by Blevins
/// (1979, table 11-2). The values below are the roots of the same exact Kirchhoff frequency
/// determinant (W = A J_n + B Y_n + C I_n + D K_n; W = W' = 0 at b; M_r = V_r = 0 at a),
/// evaluated to 4 decimals with mpmath; they agree with the table's 3–4 figures
/// (e.g. 4.235, 3.482 for b/a = 0.1, 6.66 for b/a = 0.3).
#[test]
fn annular_plate_clamped_inside_matches_leissa() {
    let table: [(f64, [f64; 4]); 3] = [
        (0.1, [4.2374, 3.4781, 5.6227, 12.4505]),
        (0.3, [6.6604, 6.5523, 7.9565, 13.2757]),
        (0.5, [13.0243, 13.2898, 14.7038, 18.5620]),
    ];
    let (a, h): (f64, f64) = (0.5, 0.005);
    let (e, nu, rho) = (STEEL.youngs_modulus, STEEL.poisson_ratio, STEEL.density);
    let d = e * h.powi(3) / (12.0 * (1.0 - nu * nu));
    for (ratio, lambda2) in table {
        let mut mesh = Mesh::rectangle([ratio * a, a], [-h / 2.0, h / 2.0], 30, 1);
        mesh.fix_bore();
        for (n, &l2) in lambda2.iter().enumerate() {
            let exact = l2 / (a * a) * (d / (rho * h)).sqrt();
            let m = harmonic_modes(&mesh, &STEEL, n as u32, 1.05 * exact).unwrap();
            let w = m.omega[0];
            assert!(
                fractions(&mesh, &m.shapes[0])[1] > 0.9,
                "b/a {ratio}, n {n}: not a bending mode"
            );
            let got = w * a * a * (rho * h / d).sqrt();
            assert!(
                (got / l2 - 1.0).abs() < 0.01,
                "b/a = {ratio}, n = {n}: λ² = {got:.4} vs {l2}"
            );
        }
    }
}

/// Nested refinement (each element split in four): every frequency decreases (the spaces
/// are nested) and the change shrinks.
#[test]
fn first_wheel_modes_converge_monotonically_under_refinement() {
    let coarse = Mesh::of_section(&section(), 0.05, "t").unwrap();
    let meshes = [coarse.clone(), coarse.refined(), coarse.refined().refined()];
    for n in [0u32, 2] {
        let f: Vec<Vec<f64>> = meshes
            .iter()
            .map(|m| {
                harmonic_modes(m, &STEEL, n, 2.0 * PI * 2500.0)
                    .unwrap()
                    .omega
                    .iter()
                    .take(3)
                    .map(|&w| hz(w))
                    .collect()
            })
            .collect();
        for (k, ((&a, &b), &c)) in f[0].iter().zip(&f[1]).zip(&f[2]).enumerate() {
            assert!(a >= b && b >= c, "n {n}, mode {k}: {a} {b} {c}");
            assert!(
                b - c < a - b,
                "n {n}, mode {k}: changes {} then {}",
                a - b,
                b - c
            );
        }
    }
}

/// FE mass: 2π uᵀ M̃ u for the rigid axial translation (n = 0) equals ρ · 2π ∫ r dA of the
/// outline; the default wheel with its axle share weighs 350 kg.
#[test]
fn fe_mass_equals_density_times_revolved_volume() {
    let g = WheelGeometry::default();
    let exact = STEEL.density * revolved_volume(&g.outline());
    let outline = WheelSection::Outline(Outline::new(g.outline(), "generic", &[]).unwrap());
    for s in [section(), outline] {
        let mut mesh = Mesh::of_section(&s, 0.03, "t").unwrap();
        mesh.fixed.iter_mut().for_each(|f| *f = false);
        let (_, m, map) = axisym::assemble(&mesh, &STEEL, 0);
        let u: Vec<f64> = (0..m.nrows())
            .map(|i| {
                if map.iter().any(|d| d[1] == Some(i)) {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let utmu: f64 = (0..u.len())
            .map(|i| u[i] * (0..u.len()).map(|j| m[(i, j)] * u[j]).sum::<f64>())
            .sum();
        let fe = 2.0 * PI * utmu;
        assert!((fe / exact - 1.0).abs() < 1e-12, "{fe} vs {exact}");
    }
    let modes = modal_analysis(
        &section(),
        &ModalSettings {
            mesh_size_m: 0.03,
            ..Default::default()
        },
        &STEEL,
        "t",
    )
    .unwrap();
    assert!((modes.fe_mass_kg / exact - 1.0).abs() < 1e-12);
    let (_, total) = modal_summary(&modes);
    assert!((total - 350.0).abs() < 0.5, "{total}");
}

fn coarse_modes() -> WheelModes {
    modal_analysis(
        &section(),
        &ModalSettings {
            mesh_size_m: 0.03,
            ..Default::default()
        },
        &STEEL,
        "t",
    )
    .unwrap()
}

/// Below the first wheel mode the flexible receptance tends to the rigid one; the
/// difference tends to the wheel's static compliance Σ g_k/ω_k²; at the mode that moves the
/// contact most the flexible wheel resonates.
#[test]
fn flexible_receptance_tends_to_the_rigid_one_at_low_frequency() {
    let modes = coarse_modes();
    let wheel = FlexibleWheel::new(RIGID, &modes, DAMPING_RATIO).unwrap();
    let static_flex = wheel.static_compliance() - 1.0 / RIGID.stiffness;
    // Above the suspension resonance (8.5 Hz) the rigid wheel is mass-like and the relative
    // difference falls as ω²; below it both are the suspension's compliance.
    let mut last = f64::INFINITY;
    for f in [100.0, 50.0, 30.0, 20.0, 2.0, 0.5] {
        let w = 2.0 * PI * f;
        let (flex, rigid) = (wheel.receptance(w), RIGID.receptance(w));
        let rel = (flex - rigid).norm() / rigid.norm();
        if f >= 20.0 {
            assert!(rel < last, "{f} Hz: {rel}");
            last = rel;
        } else {
            assert!(rel < 1e-3, "{f} Hz: {rel}");
        }
        let quasi_static = ((flex - rigid).re / static_flex - 1.0).abs();
        assert!(
            quasi_static < 2.0 * (f / 120.0f64).powi(2),
            "{f} Hz: {quasi_static}"
        );
    }
    assert!(last < 0.02, "{last}");
    // The mode that moves the contact most (a radial one) resonates.
    let first = modes
        .modes
        .iter()
        .max_by(|a, b| a.gain.total_cmp(&b.gain))
        .map(|m| m.omega)
        .unwrap();
    let row = mobility_table(&wheel, &[hz(first)])[0];
    let jw = num_complex::Complex64::new(0.0, first);
    assert!((row.flexible - jw * wheel.receptance(first)).norm() <= 1e-12 * row.flexible.norm());
    assert!((row.rigid - jw * RIGID.receptance(first)).norm() <= 1e-12 * row.rigid.norm());
    let at = wheel.receptance(first);
    assert!(at.norm() > 10.0 * RIGID.receptance(first).norm());
}

/// No mode below the limit is missed: harmonics past N of a finer mesh have none below 97 %
/// of the limit, and the finer mesh has as many modes below 97 % of the limit (harmonic 1:
/// on the same translating hub, its rigid mode left out), each within 2 % of a coarse one.
#[test]
fn no_mode_below_the_limit_is_missing() {
    let coarse = coarse_modes();
    let limit = 2.0 * PI * coarse.max_hz;
    let fine_mesh = Mesh::of_section(&section(), 0.02, "t").unwrap();
    let bore = axisym::Bore::Translating {
        mass_kg: coarse.axle_share_kg,
    };
    for n in coarse.highest_harmonic..coarse.highest_harmonic + 3 {
        assert!(
            harmonic_modes(&fine_mesh, &STEEL, n, 0.97 * limit)
                .unwrap()
                .omega
                .is_empty(),
            "harmonic {n}"
        );
    }
    for n in 0..coarse.highest_harmonic {
        let fine: Vec<f64> = axisym::harmonic_modes_on(&fine_mesh, &STEEL, n, limit, bore)
            .unwrap()
            .omega
            .into_iter()
            .filter(|&w| w > 1e-3 * limit)
            .collect();
        let c: Vec<f64> = coarse
            .modes
            .iter()
            .filter(|m| m.n == n)
            .map(|m| m.omega)
            .collect();
        let below = |v: &[f64]| v.iter().filter(|&&w| w < 0.97 * limit).count();
        assert_eq!(below(&c), below(&fine), "harmonic {n}: {c:?} vs {fine:?}");
        for w in c.iter().filter(|&&w| w < 0.97 * limit) {
            assert!(
                fine.iter().any(|f| (f / w - 1.0).abs() < 0.02),
                "harmonic {n}: {} Hz",
                hz(*w)
            );
        }
    }
    assert!(coarse.highest_harmonic >= 4, "{}", coarse.highest_harmonic);
}

/// Lanczos (checked against the Sturm count) and the dense solver agree.
#[test]
fn lanczos_and_dense_solvers_agree() {
    let mesh = Mesh::of_section(&section(), 0.03, "t").unwrap();
    let c = mesh.contact.unwrap();
    for n in [0u32, 1, 4] {
        let a: HarmonicModes = harmonic_modes(&mesh, &STEEL, n, 2.0 * PI * 4000.0).unwrap();
        let b = harmonic_modes_dense(&mesh, &STEEL, n, 2.0 * PI * 4000.0).unwrap();
        assert_eq!(a.omega.len(), b.omega.len());
        for k in 0..a.omega.len() {
            assert!((a.omega[k] / b.omega[k] - 1.0).abs() < 1e-9);
            let (ga, gb) = (a.shapes[k][c][0].powi(2), b.shapes[k][c][0].powi(2));
            assert!(
                (ga - gb).abs() <= 1e-6 * (ga + gb) + 1e-15,
                "n {n} mode {k}: {ga} vs {gb}"
            );
        }
    }
}

/// The generic wheel's outline meshed by the outline mesher (triangles split into
/// quadrilaterals) gives the structured mesh's frequencies; the CSV path works end to end.
#[test]
fn outline_file_gives_the_generic_wheels_modes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wheel.csv");
    let mut text = String::from("# generic wheel\nr_m,z_m\n");
    for p in WheelGeometry::default().outline() {
        text += &format!("{},{}\n", p[0], p[1]);
    }
    std::fs::write(&path, text).unwrap();
    let outline = WheelSection::Outline(Outline::from_csv(&path, "study.toml").unwrap());
    let missing = Outline::from_csv(&dir.path().join("none.csv"), "study.toml").unwrap_err();
    assert!(
        missing.is_input()
            && missing
                .to_string()
                .starts_with("study.toml: vehicle.wheel_outline: cannot read")
    );
    let s = ModalSettings {
        mesh_size_m: 0.015,
        max_hz: 2000.0,
        ..Default::default()
    };
    let a = modal_analysis(&section(), &s, &STEEL, "t").unwrap();
    let b = modal_analysis(&outline, &s, &STEEL, "t").unwrap();
    assert_eq!(a.modes.len(), b.modes.len());
    for (x, y) in a.modes.iter().zip(&b.modes) {
        assert_eq!(x.n, y.n);
        assert!(
            (x.omega / y.omega - 1.0).abs() < 0.01,
            "n {}: {} vs {} Hz",
            x.n,
            hz(x.omega),
            hz(y.omega)
        );
    }
    assert!((a.fe_mass_kg / b.fe_mass_kg - 1.0).abs() < 1e-10);
    assert!((a.axle_share_kg / b.axle_share_kg - 1.0).abs() < 1e-10);
    assert_ne!(cache_inputs(&section(), &s), cache_inputs(&outline, &s));
}

/// Labels of the default wheel's families: the lowest mode of n = 0 and of n = 2 are axial
/// with no nodal circle; n = 2 has a radial mode with most of its energy radial.
#[test]
fn mode_labels_name_the_families() {
    let modes = coarse_modes();
    let (rows, _) = modal_summary(&modes);
    let first = |n: u32| rows.iter().find(|r| r.n == n).unwrap();
    assert_eq!(first(0).label, "axial, 0 nodal circles");
    assert_eq!(first(2).label, "axial, 0 nodal circles");
    let radial = rows
        .iter()
        .find(|r| r.n == 2 && r.label.starts_with("radial"))
        .expect("radial n = 2 mode");
    // The radial mode loads the contact directly: a far smaller modal mass.
    assert!(radial.modal_mass_kg < 0.1 * first(2).modal_mass_kg);
    assert!(rows
        .iter()
        .all(|r| r.frequency_hz <= 4000.0 && r.modal_mass_kg > 0.0));
}

/// Closed-form response of q'' + 2ζω q' + ω² q = g·t·H(t) (ramp, at rest), underdamped.
fn ramp(w: f64, z: f64, g: f64, t: f64) -> f64 {
    if t <= 0.0 {
        return 0.0;
    }
    let wd = w * (1.0 - z * z).sqrt();
    let e = (-z * w * t).exp();
    g * (t - 2.0 * z / w
        + e * (2.0 * z / w * (wd * t).cos() + (2.0 * z * z - 1.0) / wd * (wd * t).sin()))
        / (w * w)
}

/// The discrete wheel: without modes it is the rigid wheel exactly; with modes its pulse
/// response is the rigid one plus each mode's exact (closed-form) response to the
/// triangular pulse, and it sums to the static compliance.
#[test]
fn flexible_discretisation_is_exact_and_reduces_to_the_rigid_wheel() {
    let dt = 2e-5;
    let rigid = WheelDiscrete::new(&RIGID, dt).unwrap();
    let bare = FlexibleWheel::rigid_only(RIGID).discretise(dt).unwrap();
    assert_eq!(bare.pulse_response(500), rigid.pulse_response(500));
    assert_eq!(bare.beta(), rigid.beta());
    let modes = coarse_modes();
    let wheel = FlexibleWheel::new(RIGID, &modes, DAMPING_RATIO).unwrap();
    assert!(wheel.modes.len() >= 20);
    let d = wheel.discretise(dt).unwrap();
    let g = d.pulse_response(2000);
    let base = rigid.pulse_response(2000);
    let peak = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for (i, (&gi, &bi)) in g.iter().zip(&base).enumerate().step_by(7) {
        let t = i as f64 * dt;
        let modal: f64 = wheel
            .modes
            .iter()
            .map(|m| {
                (ramp(m.omega, m.zeta, m.gain, t + dt) - 2.0 * ramp(m.omega, m.zeta, m.gain, t)
                    + ramp(m.omega, m.zeta, m.gain, t - dt))
                    / dt
            })
            .sum();
        assert!(
            (gi - bi - modal).abs() < 1e-7 * peak,
            "lag {i}: {} vs {modal}",
            gi - bi
        );
    }
    assert_eq!(d.beta(), g[0]);
    assert!(d.beta() > rigid.beta());
    // Time loop split: z(n+1) = known + β f(n+1); constant force is a fixed point at the
    // static deflection (static equilibrium is kept).
    let f = 1000.0;
    let mut s = d.rest();
    s[0] = [f / RIGID.stiffness, 0.0];
    for (k, m) in wheel.modes.iter().enumerate() {
        s[k + 1] = [m.gain * f / (m.omega * m.omega), 0.0];
    }
    let z0 = FlexibleDiscrete::displacement(&s);
    assert!((z0 / (f * wheel.static_compliance()) - 1.0).abs() < 1e-12);
    let known = d.known(&s, f);
    d.advance(&mut s, f, f);
    let z1 = FlexibleDiscrete::displacement(&s);
    assert!((z1 - z0).abs() < 1e-12 * z0 && (known + d.beta() * f - z1).abs() < 1e-12 * z0);
}

/// The cache payload round-trips and rejects damaged bytes.
#[test]
fn wheel_modes_round_trip_through_bytes() {
    let modes = coarse_modes();
    let bytes = modes.to_bytes();
    assert_eq!(WheelModes::from_bytes(&bytes).unwrap(), modes);
    assert!(WheelModes::from_bytes(&bytes[..bytes.len() - 1]).is_err());
    let mut other = bytes.clone();
    other[0] ^= 0xff;
    assert!(WheelModes::from_bytes(&other).is_err());
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(WheelModes::from_bytes(&longer).is_err());
    let s = ModalSettings::default();
    assert_eq!(
        cache_inputs(&section(), &s),
        cache_inputs(&section(), &s.clone())
    );
    assert_ne!(
        cache_inputs(&section(), &s),
        cache_inputs(
            &section(),
            &ModalSettings {
                mesh_size_m: 0.02,
                ..s
            }
        )
    );
}

/// Direct frequency-domain solve of harmonic `n` at the contact node, e_cᵀ(K̃ + jωC̃ −
/// ω²M̃)⁻¹e_c / c_n, for matrices given as closures (complex dense LU).
fn direct_point_receptance(
    k: &faer::Mat<f64>,
    m: &faer::Mat<f64>,
    c: &faer::Mat<f64>,
    dof: usize,
    n: u32,
    omega: f64,
) -> num_complex::Complex64 {
    use faer::linalg::solvers::Solve;
    let size = k.nrows();
    let a = faer::Mat::<faer::c64>::from_fn(size, size, |i, j| {
        faer::c64::new(k[(i, j)] - omega * omega * m[(i, j)], omega * c[(i, j)])
    });
    let mut rhs = faer::Mat::<faer::c64>::zeros(size, 1);
    rhs[(dof, 0)] = faer::c64::new(1.0 / theta_factor(n), 0.0);
    let u = a.partial_piv_lu().solve(&rhs);
    num_complex::Complex64::new(u[(dof, 0)].re, u[(dof, 0)].im)
}

/// The wheel on its axle, built here from the bore-free cross-section matrices only (not
/// through `axisym::Bore`): in harmonic 1 every bore dof (U_r, U_z, U_θ) is replaced by
/// (y, 0, −y), the rigid translation of the bore along θ = 0, i.e. K̃ ← TᵀK̃T, M̃ ← TᵀM̃T;
/// the axle share m_h and the primary suspension k_ps, c_ps act on y, entering the
/// θ-factor-free matrices divided by c_1 = π. Other harmonics: bore held. Returns
/// (K̃, M̃, C̃, contact dof).
fn wheel_on_axle(
    mesh: &Mesh,
    n: u32,
    hub_mass: f64,
    rigid: &RigidWheel,
) -> (faer::Mat<f64>, faer::Mat<f64>, faer::Mat<f64>, usize) {
    let contact = mesh.contact.unwrap();
    if n != 1 {
        let (k, m, map) = axisym::assemble(mesh, &STEEL, n);
        let c = faer::Mat::zeros(k.nrows(), k.nrows());
        return (k, m, c, map[contact][0].unwrap());
    }
    let mut free = mesh.clone();
    free.fixed.iter_mut().for_each(|f| *f = false);
    let (k, m, map) = axisym::assemble(&free, &STEEL, 1);
    // New numbering: the dofs of the non-bore nodes keep their order, y is last.
    let mut new = vec![None; k.nrows()];
    let mut coef = vec![0.0; k.nrows()];
    let mut next = 0;
    for (node, d) in map.iter().enumerate() {
        if !mesh.fixed[node] {
            for i in d.iter().flatten() {
                new[*i] = Some(next);
                coef[*i] = 1.0;
                next += 1;
            }
        }
    }
    let y = next;
    for (node, d) in map.iter().enumerate() {
        if mesh.fixed[node] {
            new[d[0].unwrap()] = Some(y);
            coef[d[0].unwrap()] = 1.0;
            coef[d[2].unwrap()] = -1.0;
            new[d[2].unwrap()] = Some(y);
        }
    }
    let size = y + 1;
    let reduce = |a: &faer::Mat<f64>| {
        let mut r = faer::Mat::<f64>::zeros(size, size);
        for i in 0..a.nrows() {
            let Some(p) = new[i] else { continue };
            for j in 0..a.ncols() {
                let Some(q) = new[j] else { continue };
                r[(p, q)] += coef[i] * coef[j] * a[(i, j)];
            }
        }
        r
    };
    let (mut kr, mut mr) = (reduce(&k), reduce(&m));
    let mut cr = faer::Mat::<f64>::zeros(size, size);
    mr[(y, y)] += hub_mass / PI;
    kr[(y, y)] += rigid.stiffness / PI;
    cr[(y, y)] += rigid.damping / PI;
    (kr, mr, cr, new[map[contact][0].unwrap()].unwrap())
}

/// The flexible wheel is the FE wheel on its axle: its receptance (rigid body on the
/// suspension + modes) equals the direct solve of the wheel whose bore translates with the
/// axle share m_w − m_FE on the primary suspension (built independently, [`wheel_on_axle`]),
/// summed over the same harmonics, apart from the quasi-static residual of the modes above
/// the limit, which is real and independent of frequency to O(ω²/ω_cut²). Holding the hub
/// in the modal model instead (a rigid 350 kg in series with the clamped wheel) fails this
/// by tens of per cent of the mass line in the contact-resonance band.
#[test]
fn flexible_wheel_is_the_fe_wheel_on_its_axle() {
    let modes = coarse_modes();
    let wheel = FlexibleWheel::new(RIGID, &modes, 0.0).unwrap();
    let mesh = Mesh::of_section(&section(), 0.03, "t").unwrap();
    let hub = RIGID.mass - modes.fe_mass_kg;
    let systems: Vec<_> = (0..modes.highest_harmonic)
        .map(|n| (n, wheel_on_axle(&mesh, n, hub, &RIGID)))
        .collect();
    let direct = |f: f64| -> num_complex::Complex64 {
        systems
            .iter()
            .map(|(n, (k, m, c, e))| direct_point_receptance(k, m, c, *e, *n, 2.0 * PI * f))
            .sum()
    };
    // Away from the lightly coupled axial resonances (121, 206, 300 Hz) and well below
    // the 4 kHz limit.
    // The residual is real (a static compliance); the imaginary parts differ only where the
    // suspension damper acts (it sees the hub, not the rigid mode only: below ≈ 150 Hz).
    let residual0 = (direct(250.0) - wheel.receptance(2.0 * PI * 250.0)).re;
    assert!(residual0 > 0.0, "{residual0}");
    for f in [90.0, 400.0, 550.0, 700.0, 900.0] {
        let w = 2.0 * PI * f;
        let mass_line = 1.0 / (RIGID.mass * w * w);
        let d = direct(f) - wheel.receptance(w) - residual0;
        assert!(
            d.norm() < 0.01 * mass_line,
            "{f} Hz: direct − modal − residual = {d:.3e}, mass line {mass_line:.3e}"
        );
    }
}

/// Harmonic 1 on the translating hub: with the complete modal basis of a coarse mesh the
/// modal sum is the direct solve (no truncation), the rigid mode's contact gain is
/// 1/(m_FE + m_h) (its M̃-norm (m_FE + m_h)/π, c_1 = π), and the hub translates with the
/// contact in it; an infinitely heavy axle share gives back the held bore's modes.
#[test]
fn translating_hub_modes_are_complete_and_tend_to_the_held_hub() {
    let mesh = Mesh::of_section(&section(), 0.06, "t").unwrap();
    let c = mesh.contact.unwrap();
    let fe = 2.0 * PI * STEEL.density * mesh.first_moment();
    let m_h = 44.0;
    let bore = axisym::Bore::Translating { mass_kg: m_h };
    let all = axisym::harmonic_modes_dense_on(&mesh, &STEEL, 1, 1e30, bore).unwrap();
    let (k, m, map) = axisym::assemble_on(&mesh, &STEEL, 1, bore);
    assert_eq!(all.omega.len(), k.nrows());
    let hub = all.hub.as_ref().unwrap();
    assert!(all.omega[0] < 1e-3 * all.omega[1], "{:?}", &all.omega[..2]);
    let gain0 = all.shapes[0][c][0].powi(2) / PI;
    assert!(
        (gain0 * (fe + m_h) - 1.0).abs() < 1e-9,
        "{}",
        gain0 * (fe + m_h)
    );
    assert!((hub[0] / all.shapes[0][c][0] - 1.0).abs() < 1e-9);
    let zero = faer::Mat::<f64>::zeros(k.nrows(), k.nrows());
    let e = map.slots[c][0].unwrap().0;
    for f in [50.0, 700.0, 2500.0, 9000.0] {
        let w = 2.0 * PI * f;
        let direct = direct_point_receptance(&k, &m, &zero, e, 1, w).re;
        let modal: f64 = all
            .omega
            .iter()
            .zip(&all.shapes)
            .map(|(wk, s)| s[c][0].powi(2) / PI / (wk * wk - w * w))
            .sum();
        assert!(
            (modal / direct - 1.0).abs() < 1e-7,
            "{f} Hz: {modal:.6e} vs {direct:.6e}"
        );
    }
    let limit = 2.0 * PI * 4000.0;
    let held = harmonic_modes(&mesh, &STEEL, 1, limit).unwrap();
    let heavy = axisym::harmonic_modes_on(
        &mesh,
        &STEEL,
        1,
        limit,
        axisym::Bore::Translating { mass_kg: 1e12 },
    )
    .unwrap();
    // The heavy hub's rigid mode, then the held bore's modes.
    assert_eq!(heavy.omega.len(), held.omega.len() + 1);
    for (a, b) in heavy.omega[1..].iter().zip(&held.omega) {
        assert!((a / b - 1.0).abs() < 1e-6, "{} vs {} Hz", hz(*a), hz(*b));
    }
}

/// The hub carries m_w − m_FE: an unsprung mass below the section's own mass is refused,
/// naming the field; the axle share follows the unsprung mass.
#[test]
fn axle_share_is_the_unsprung_mass_the_section_does_not_hold() {
    let s = |m: f64| ModalSettings {
        mesh_size_m: 0.06,
        max_hz: 1500.0,
        unsprung_mass_kg: m,
        ..Default::default()
    };
    let e = modal_analysis(&section(), &s(250.0), &STEEL, "study.toml").unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("vehicle.unsprung_mass_kg"),
        "{e}"
    );
    let light = modal_analysis(&section(), &s(350.0), &STEEL, "t").unwrap();
    let heavy = modal_analysis(&section(), &s(650.0), &STEEL, "t").unwrap();
    assert!((heavy.axle_share_kg - light.axle_share_kg - 300.0).abs() < 1e-9);
    assert_ne!(
        cache_inputs(&section(), &s(350.0)),
        cache_inputs(&section(), &s(650.0))
    );
}
