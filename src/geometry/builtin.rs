//! Built-in profiles: the S1002 wheel and the 60E1 rail, in the internal convention
//! (y towards the field side, z up, metres; see [`super::profile`]), sampled every
//! [`SAMPLE_SPACING`] along the profile (points exactly on the defining curves).
//!
//! **S1002** (EN 13715, the UIC 510-2 / ORE S1002 design): lateral coordinate S (mm) from
//! the tread datum (taping line, 70 mm from the flange back, S < 0 towards the flange),
//! profile height F(S) (mm, positive down) in eight sections, flange back to field side:
//!
//! | section | S range (mm) | F(S) |
//! |---|---|---|
//! | H | −70 … −62.764705882 | 9.519259302 + √(20.5² − (S + 49.5)²) |
//! | G | … −49.662510381 | 16 + √(12² − (S + 55)²) |
//! | F | … −39.764473993 | 8.834924130 + √(20² − (S + 58.558326413)²) |
//! | E | … −38.426669071 | −93.576667419 − 2.747477419·S |
//! | D | … −35 | 16.446 − √(13² − (S + 26.210665)²) |
//! | C | … −26 | degree-7 polynomial (coefficients below) |
//! | B | … 32.15796 | degree-8 polynomial (coefficients below) |
//! | A | … 60 | 1.364323640 − 0.066666667·S |
//!
//! Internally y = S, z = −F(S). The flange tip is at y ≈ −55 mm, z ≈ −28 mm.
//!
//! **60E1** (EN 13674-1; the UIC 60 head): crown R300 (centre 300 mm below the top),
//! tangent shoulder arcs R80 from |y| = 10.5 mm (R80 centre 7.7 mm off the centre line),
//! tangent corner arcs R13, tangent to the 1:20 side faces; the head is 72 mm wide at the
//! R13/side-face tangent points (14.26 mm below the top). The side faces run down to the
//! R3 fillets under the head (head underside at 1:2.75 through the centre line 51 mm
//! below the top), where the built-in profile ends: below that a wheel never touches.
//! Origin at the crown top on the centre line; the rail is upright (not inclined): use
//! [`Profile::rotated`] for a 1:40 inclination. These transition points reproduce
//! `MBench_UIC60_v3.prr` of the Manchester contact benchmark (CONTACT test bank) to
//! micrometres; note that some transcriptions of the EN 13674-1 drawing give the crown arc
//! as 20.456 mm wide, which moves the shoulders by up to 0.04 mm.

use super::profile::{load_profile, Profile, ProfileKind};
use crate::{Error, Result};
use std::path::Path;

/// Point spacing (m) along the built-in profiles (0.1 mm: chord error below 0.1 µm on
/// the smallest radius, 12 mm).
pub const SAMPLE_SPACING: f64 = 1e-4;

/// Names accepted by [`builtin`] (case-insensitive), canonical name first.
pub use crate::study::resolve::BUILTIN_PROFILES as BUILTIN_NAMES;

/// A built-in profile by name: "S1002" (wheel), "60E1" or "UIC60" (rail).
pub fn builtin(name: &str) -> Option<Profile> {
    match name.trim().to_ascii_uppercase().as_str() {
        "S1002" => Some(s1002()),
        "60E1" | "UIC60" => Some(rail_60e1()),
        _ => None,
    }
}

/// A built-in name, or else a profile file (relative paths against `dir`).
pub fn profile_by_name_or_file(spec: &str, dir: &Path) -> Result<Profile> {
    if let Some(p) = builtin(spec) {
        return Ok(p);
    }
    let path = dir.join(spec);
    if path.is_file() {
        return load_profile(&path);
    }
    let close = BUILTIN_NAMES.iter().find(|n| {
        strsim::levenshtein(&n.to_ascii_uppercase(), &spec.trim().to_ascii_uppercase()) <= 2
    });
    let hint = close
        .map(|n| format!("; did you mean `{n}`?"))
        .unwrap_or_default();
    Err(Error::input(
        spec,
        "",
        format!(
            "not a built-in profile ({}) and no such file {}{hint}",
            BUILTIN_NAMES.join(", "),
            path.display()
        ),
    ))
}

/// Points on the circle (centre `c`, radius `r`, all m) from angle `a0` to `a1` (rad,
/// counter-clockwise from +y), about every `ds` along the arc, without the end point.
fn arc(c: (f64, f64), r: f64, a0: f64, a1: f64, ds: f64, out: &mut Vec<(f64, f64)>) {
    let n = ((r * (a1 - a0).abs() / ds).ceil() as usize).max(1);
    for k in 0..n {
        let a = a0 + (a1 - a0) * k as f64 / n as f64;
        out.push((c.0 + r * a.cos(), c.1 + r * a.sin()));
    }
}

/// Points of z = f(y) on [y0, y1] at about `ds` chord spacing, without the end point.
fn graph(f: &dyn Fn(f64) -> f64, y0: f64, y1: f64, ds: f64, out: &mut Vec<(f64, f64)>) {
    let fine = 200;
    let len: f64 = (0..fine)
        .map(|k| {
            let (a, b) = (
                y0 + (y1 - y0) * k as f64 / fine as f64,
                y0 + (y1 - y0) * (k + 1) as f64 / fine as f64,
            );
            (b - a).hypot(f(b) - f(a))
        })
        .sum();
    let n = ((len / ds).ceil() as usize).max(1);
    for k in 0..n {
        let y = y0 + (y1 - y0) * k as f64 / n as f64;
        out.push((y, f(y)));
    }
}

fn poly(c: &[f64], s: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ck| acc * s + ck)
}

/// S1002 section C, F(S) = Σ c_k S^k (mm), −35 ≤ S < −26.
const S1002_C: [f64; 8] = [
    -4.320221063e3,
    -1.038384026e3,
    -1.065501873e2,
    -6.051367875,
    -2.054332446e-1,
    -4.169739389e-3,
    -4.687195829e-5,
    -2.252755540e-7,
];
/// S1002 section B, F(S) = Σ c_k S^k (mm), −26 ≤ S < 32.15796.
const S1002_B: [f64; 9] = [
    0.0,
    -3.358537058e-2,
    1.565681624e-3,
    -2.810427944e-5,
    5.844240864e-8,
    -1.562379023e-8,
    5.309217349e-15,
    -5.957839843e-12,
    2.646656573e-13,
];

/// The S1002 wheel profile (module docs), y from −70 mm (flange back) to 60 mm.
pub fn s1002() -> Profile {
    let ds = SAMPLE_SPACING * 1e3; // work in mm, convert at the end
    let mut p: Vec<(f64, f64)> = Vec::new();
    // Lower arcs z = −A − √(R² − (S + C)²): centre (−C, −A), angles in (−π, 0).
    let lower = |a: f64, r: f64, c: f64, s0: f64, s1: f64, out: &mut Vec<(f64, f64)>| {
        let ang = |s: f64| -(((s + c) / r).clamp(-1.0, 1.0)).acos();
        arc((-c, -a), r, ang(s0), ang(s1), ds, out);
    };
    lower(9.519259302, 20.5, 49.5, -70.0, -62.764705882, &mut p); // H
    lower(16.0, 12.0, 55.0, -62.764705882, -49.662510381, &mut p); // G
    lower(
        8.834924130,
        20.0,
        58.558326413,
        -49.662510381,
        -39.764473993,
        &mut p,
    ); // F
    graph(
        &|s| 93.576667419 + 2.747477419 * s,
        -39.764473993,
        -38.426669071,
        ds,
        &mut p,
    ); // E
       // D: z = −16.446 + √(13² − (S + 26.210665)²), upper arc, angles in (0, π).
    let ang_d = |s: f64| ((s + 26.210665) / 13.0).clamp(-1.0, 1.0).acos();
    arc(
        (-26.210665, -16.446),
        13.0,
        ang_d(-38.426669071),
        ang_d(-35.0),
        ds,
        &mut p,
    );
    graph(&|s| -poly(&S1002_C, s), -35.0, -26.0, ds, &mut p); // C
    graph(&|s| -poly(&S1002_B, s), -26.0, 32.15796, ds, &mut p); // B
    let a = |s: f64| -(1.364323640 - 0.066666667 * s);
    graph(&a, 32.15796, 60.0, ds, &mut p); // A
    p.push((60.0, a(60.0)));
    let pts = p.into_iter().map(|(y, z)| (y * 1e-3, z * 1e-3)).collect();
    Profile::new(pts, ProfileKind::Wheel, "builtin:S1002").expect("valid built-in")
}

/// The 60E1 rail head (module docs), upright, origin at the crown top.
pub fn rail_60e1() -> Profile {
    let ds = SAMPLE_SPACING * 1e3;
    let (r300, r80, r13, r3) = (300.0, 80.0, 13.0, 3.0);
    let c300 = (0.0, -r300);
    let a1 = (10.5f64 / r300).acos(); // crown/shoulder tangent point at y = 10.5 mm
    let c80 = (
        c300.0 + (r300 - r80) * a1.cos(),
        c300.1 + (r300 - r80) * a1.sin(),
    );
    // Side face 1:20 (direction down-outwards), outward normal n; 72 mm at the tangent.
    let nrm = (1.0f64 + 1.0 / 400.0).sqrt();
    let n = (1.0 / nrm, (1.0 / 20.0) / nrm);
    let c13y = 36.0 - r13 * n.0;
    let c13 = (
        c13y,
        c80.1 + ((r80 - r13).powi(2) - (c13y - c80.0).powi(2)).sqrt(),
    );
    let a2 = (c13.1 - c80.1).atan2(c13.0 - c80.0);
    let a3 = n.1.atan2(n.0);
    let t = (c13.0 + r13 * n.0, c13.1 + r13 * n.1);
    // R3 fillet centre: 3 mm inside both the side face and the underside
    // z = −51 + y/2.75 (inner normal m, pointing up into the head).
    let mn = (1.0f64 + 1.0 / 2.75f64.powi(2)).sqrt();
    let m = (-(1.0 / 2.75) / mn, 1.0 / mn);
    // (C − t)·(−n) = r3 and (C − (0, −51))·m = r3.
    let (b1, b2) = (r3 - t.0 * n.0 - t.1 * n.1, r3 - 51.0 * m.1);
    let det = -n.0 * m.1 + n.1 * m.0;
    let cf = ((b1 * m.1 - (-n.1) * b2) / det, (-n.0 * b2 - m.0 * b1) / det);
    let t1 = (cf.0 + r3 * n.0, cf.1 + r3 * n.1);

    let mut right: Vec<(f64, f64)> = Vec::new();
    arc(c300, r300, std::f64::consts::FRAC_PI_2, a1, ds, &mut right);
    arc(c80, r80, a1, a2, ds, &mut right);
    arc(c13, r13, a2, a3, ds, &mut right);
    let len = (t1.0 - t.0).hypot(t1.1 - t.1);
    let k = ((len / ds).ceil() as usize).max(1);
    for i in 0..=k {
        let u = i as f64 / k as f64;
        right.push((t.0 + u * (t1.0 - t.0), t.1 + u * (t1.1 - t.1)));
    }
    let mut pts: Vec<(f64, f64)> = right.iter().skip(1).rev().map(|&(y, z)| (-y, z)).collect();
    pts.extend(right);
    let pts = pts.into_iter().map(|(y, z)| (y * 1e-3, z * 1e-3)).collect();
    Profile::new(pts, ProfileKind::Rail, "builtin:60E1").expect("valid built-in")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_the_study_reserves_is_built_in() {
        // The study tells names from paths by BUILTIN_NAMES; each must make a profile, in
        // any case, and a near miss must not.
        for n in BUILTIN_NAMES {
            assert!(builtin(n).is_some(), "{n}");
            assert!(builtin(&n.to_ascii_lowercase()).is_some(), "{n}");
        }
        assert!(builtin("S1003").is_none());
    }

    #[test]
    fn s1002_sections_join_and_datum() {
        let p = s1002();
        assert!(p.is_y_sorted());
        assert!(p.z_at(0.0).unwrap().abs() < 1e-8);
        // Adjacent samples never jump: the sections join (to 0.1 µm in the standard).
        for w in p.points.windows(2) {
            assert!((w[1].0 - w[0].0).hypot(w[1].1 - w[0].1) < 1.5 * SAMPLE_SPACING);
        }
        let tip = p
            .points
            .iter()
            .cloned()
            .fold((0.0, 0.0), |a, q| if q.1 < a.1 { q } else { a });
        assert!((tip.1 + 0.028).abs() < 0.5e-3, "flange tip {tip:?}");
    }

    #[test]
    fn rail_60e1_is_symmetric_72_mm_wide() {
        let p = rail_60e1();
        assert!(p.is_y_sorted());
        let (y0, y1) = p.y_range();
        assert!((y0 + y1).abs() < 1e-12);
        assert!(p.z_at(0.0).unwrap().abs() < 1e-12);
        // 72 mm wide at the R13/side-face tangent, 14.26 mm below the top.
        let z = p.z_at(0.036).unwrap();
        assert!((z + 0.01426).abs() < 1e-5, "{z}");
        for w in p.points.windows(2) {
            assert!((w[1].0 - w[0].0).hypot(w[1].1 - w[0].1) < 1.5 * SAMPLE_SPACING);
        }
    }

    #[test]
    fn names() {
        assert!(builtin(" uic60 ").is_some() && builtin("S1002").is_some());
        assert!(builtin("S1003").is_none());
        let e = profile_by_name_or_file("S1003", Path::new("/nonexistent")).unwrap_err();
        assert!(e.to_string().contains("did you mean `S1002`"), "{e}");
    }
}
