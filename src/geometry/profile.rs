//! Wheel and rail cross-section profiles: the polyline of points (y, z) in one internal
//! convention, z(y) interpolation, resampling, and loading by file extension.
//!
//! **Internal convention** (every reader converts to it): metres; y lateral, positive
//! towards the field side (away from the track centre), the gauge/flange side at negative
//! y; z vertical, positive **up**. Rails: z measured from the profile's own reference (the
//! crown top for the built-in 60E1). Wheels: z measured from the tread datum (the nominal
//! rolling-radius point, y = 0, z = 0 for S1002), so the flange tip lies at z ≈ −28 mm and
//! the wheel material is above the line. Points run from the track-centre side to the
//! field side (first y ≤ last y).
//!
//! The file formats keep their own conventions and are converted on reading:
//! SIMPACK `.prr`/`.prw` and CONTACT tables have y towards the field side (after the
//! file's own mirroring flags) and **z positive down** (CONTACT user guide, "Inputs
//! regarding wheel and rail profiles", canonical form); see [`super::simpack`] and
//! [`super::profile_table`]. Plain CSV (`y_mm, z_mm`) is already in the internal convention.
//!
//! z(y) of a profile that is not a graph over y (vertical or overhanging faces, several
//! parts) is its visible envelope: the highest z over all segments spanning y for a rail,
//! the lowest for a wheel (the surface the other body meets).

use super::{profile_table, simpack};
use crate::{Error, Result};
use std::path::Path;

/// Which body a profile belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ProfileKind {
    Rail,
    Wheel,
}

impl std::fmt::Display for ProfileKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ProfileKind::Rail => "rail",
            ProfileKind::Wheel => "wheel",
        })
    }
}

/// How z is interpolated between profile points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interp {
    /// Piecewise linear (the envelope of the segments).
    #[default]
    Linear,
    /// Monotone cubic Hermite: C¹, through the points, no overshoot; tangents are the
    /// harmonic mean of the adjacent secants (Fritsch & Butland, SIAM J. Sci. Stat.
    /// Comput. 5, 1984), zero at local extrema, which meets the Fritsch–Carlson
    /// monotonicity conditions (SIAM J. Numer. Anal. 17, 1980). Needs y-sorted points;
    /// falls back to `Linear` otherwise.
    Monotone,
}

/// A cross-section profile in the internal convention (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Points (y, z) in metres, from the track-centre side to the field side.
    pub points: Vec<(f64, f64)>,
    pub kind: ProfileKind,
    /// Where it came from: a file path or `builtin:<name>`.
    pub source: String,
}

impl Profile {
    /// A profile from points; checks that there are at least two, all finite, and orients
    /// them so that the first y is not larger than the last.
    pub fn new(mut points: Vec<(f64, f64)>, kind: ProfileKind, source: &str) -> Result<Self> {
        if points.len() < 2 {
            return Err(Error::input(
                source,
                "",
                "a profile needs at least two points",
            ));
        }
        if let Some(i) = points
            .iter()
            .position(|p| !(p.0.is_finite() && p.1.is_finite()))
        {
            return Err(Error::input(
                source,
                "",
                format!("point {} is not finite", i + 1),
            ));
        }
        if points[0].0 > points[points.len() - 1].0 {
            points.reverse();
        }
        Ok(Profile {
            points,
            kind,
            source: source.to_string(),
        })
    }

    /// The same points with another kind.
    pub fn with_kind(mut self, kind: ProfileKind) -> Self {
        self.kind = kind;
        self
    }

    /// Smallest and largest y (m).
    pub fn y_range(&self) -> (f64, f64) {
        self.points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            })
    }

    /// Whether y never decreases along the points (the profile is a graph over y,
    /// possibly with vertical steps).
    pub fn is_y_sorted(&self) -> bool {
        self.points.windows(2).all(|w| w[0].0 <= w[1].0)
    }

    /// Summed chord length s_i from the first point (m), CONTACT user guide eq. "summed
    /// chord length": s_1 = 0, s_{i+1} = s_i + |p_{i+1} − p_i|.
    pub fn arc_lengths(&self) -> Vec<f64> {
        let mut s = Vec::with_capacity(self.points.len());
        let mut acc = 0.0;
        s.push(0.0);
        for w in self.points.windows(2) {
            acc += (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
            s.push(acc);
        }
        s
    }

    /// Total summed chord length (m).
    pub fn length(&self) -> f64 {
        *self.arc_lengths().last().unwrap_or(&0.0)
    }

    /// The point at summed chord length `s` (m), clamped to the ends, linear along the
    /// segment; `arc` must be [`Self::arc_lengths`].
    pub fn point_at_arc(&self, arc: &[f64], s: f64) -> (f64, f64) {
        let n = self.points.len();
        let s = s.clamp(0.0, arc[n - 1]);
        let i = arc.partition_point(|&a| a <= s).clamp(1, n - 1);
        let (a0, a1) = (arc[i - 1], arc[i]);
        let t = if a1 > a0 { (s - a0) / (a1 - a0) } else { 0.0 };
        let (p0, p1) = (self.points[i - 1], self.points[i]);
        (p0.0 + t * (p1.0 - p0.0), p0.1 + t * (p1.1 - p0.1))
    }

    /// z at lateral position y (m), linear: the envelope over all segments spanning y
    /// (highest for a rail, lowest for a wheel); `None` outside the profile or in a gap.
    pub fn z_at(&self, y: f64) -> Option<f64> {
        if self.is_y_sorted() {
            return self.z_sorted_linear(y);
        }
        let mut best: Option<f64> = None;
        for w in self.points.windows(2) {
            let ((y0, z0), (y1, z1)) = (w[0], w[1]);
            if y < y0.min(y1) || y > y0.max(y1) {
                continue;
            }
            let z = if y1 == y0 {
                if self.kind == ProfileKind::Rail {
                    z0.max(z1)
                } else {
                    z0.min(z1)
                }
            } else {
                z0 + (y - y0) / (y1 - y0) * (z1 - z0)
            };
            best = Some(match (best, self.kind) {
                (None, _) => z,
                (Some(b), ProfileKind::Rail) => b.max(z),
                (Some(b), ProfileKind::Wheel) => b.min(z),
            });
        }
        best
    }

    /// z at y with the chosen interpolation (see [`Interp`]).
    pub fn z_interp(&self, y: f64, interp: Interp) -> Option<f64> {
        match interp {
            Interp::Monotone if self.is_y_sorted() => self.z_sorted_monotone(y),
            _ => self.z_at(y),
        }
    }

    /// On y-sorted points: `Ok(i)` with y_{i−1} < y < y_i, or `Err(z)` when y equals a
    /// point's y (the envelope value over the run of points at that y, a vertical face);
    /// `None` outside.
    fn locate(&self, y: f64) -> Option<std::result::Result<usize, f64>> {
        let p = &self.points;
        let n = p.len();
        if !(y >= p[0].0 && y <= p[n - 1].0) {
            return None;
        }
        let j = p.partition_point(|q| q.0 < y);
        if j < n && p[j].0 == y {
            let run = p[j..].iter().take_while(|q| q.0 == y).map(|q| q.1);
            return Some(Err(match self.kind {
                ProfileKind::Rail => run.fold(f64::NEG_INFINITY, f64::max),
                ProfileKind::Wheel => run.fold(f64::INFINITY, f64::min),
            }));
        }
        Some(Ok(j))
    }

    fn z_sorted_linear(&self, y: f64) -> Option<f64> {
        match self.locate(y)? {
            Err(z) => Some(z),
            Ok(i) => {
                let ((y0, z0), (y1, z1)) = (self.points[i - 1], self.points[i]);
                Some(z0 + (y - y0) / (y1 - y0) * (z1 - z0))
            }
        }
    }

    fn z_sorted_monotone(&self, y: f64) -> Option<f64> {
        let p = &self.points;
        let n = p.len();
        let i = match self.locate(y)? {
            Err(z) => return Some(z),
            Ok(i) => i,
        };
        let ((y0, z0), (y1, z1)) = (p[i - 1], p[i]);
        let h = y1 - y0;
        let slope = |k: usize| -> Option<f64> {
            // Secant of interval [k−1, k], if it exists and has width.
            (k >= 1 && k < n && p[k].0 > p[k - 1].0)
                .then(|| (p[k].1 - p[k - 1].1) / (p[k].0 - p[k - 1].0))
        };
        let d = slope(i).unwrap();
        // Fritsch–Butland tangents: harmonic mean, zero at local extrema.
        let tangent = |left: Option<f64>, right: Option<f64>| -> f64 {
            match (left, right) {
                (Some(a), Some(b)) if a * b > 0.0 => 2.0 * a * b / (a + b),
                (Some(_), Some(_)) => 0.0,
                (Some(a), None) | (None, Some(a)) => a,
                (None, None) => 0.0,
            }
        };
        let m0 = tangent(slope(i - 1), Some(d));
        let m1 = tangent(Some(d), slope(i + 1));
        let t = (y - y0) / h;
        let (t2, t3) = (t * t, t * t * t);
        Some(
            (2.0 * t3 - 3.0 * t2 + 1.0) * z0
                + (t3 - 2.0 * t2 + t) * h * m0
                + (-2.0 * t3 + 3.0 * t2) * z1
                + (t3 - t2) * h * m1,
        )
    }

    /// Resampled at uniform summed-chord spacing of at most `spacing` (m) along the
    /// profile, end points kept (vertical faces are kept too; corners are cut by at most
    /// the spacing).
    pub fn resample(&self, spacing: f64) -> Profile {
        let arc = self.arc_lengths();
        let total = arc[arc.len() - 1];
        let n = ((total / spacing.max(1e-12)).ceil() as usize).max(1);
        let points = (0..=n)
            .map(|k| self.point_at_arc(&arc, total * k as f64 / n as f64))
            .collect();
        Profile {
            points,
            kind: self.kind,
            source: self.source.clone(),
        }
    }

    /// Rotated by `angle` (rad) about the origin, counter-clockwise in the (y, z) plane:
    /// a positive angle raises the field side. A rail inclined 1:40 towards the track
    /// centre is `rotated((1.0/40.0).atan())`.
    pub fn rotated(&self, angle: f64) -> Profile {
        let (s, c) = angle.sin_cos();
        let points = self
            .points
            .iter()
            .map(|&(y, z)| (c * y - s * z, s * y + c * z))
            .collect();
        Profile {
            points,
            kind: self.kind,
            source: self.source.clone(),
        }
    }

    /// Shifted by (dy, dz) (m).
    pub fn translated(&self, dy: f64, dz: f64) -> Profile {
        Profile {
            points: self.points.iter().map(|&(y, z)| (y + dy, z + dz)).collect(),
            kind: self.kind,
            source: self.source.clone(),
        }
    }

    /// The highest point (y, z), refined by the parabola through the highest sample and
    /// its two neighbours (exact for a circular crown to O(h³/R²)).
    pub fn highest_point(&self) -> (f64, f64) {
        let p = &self.points;
        let i = (0..p.len())
            .max_by(|&a, &b| p[a].1.total_cmp(&p[b].1))
            .unwrap();
        if i == 0 || i + 1 == p.len() {
            return p[i];
        }
        let ((y0, z0), (y1, z1), (y2, z2)) = (p[i - 1], p[i], p[i + 1]);
        // Vertex of the parabola through three points (divided differences).
        let d01 = (z1 - z0) / (y1 - y0);
        let d12 = (z2 - z1) / (y2 - y1);
        let a = (d12 - d01) / (y2 - y0);
        if !a.is_finite() || a >= 0.0 {
            return p[i];
        }
        let b = d01 - a * (y0 + y1);
        let yv = -b / (2.0 * a);
        let zv = z1 + d01 * (yv - y1) + a * (yv - y0) * (yv - y1);
        (yv, zv)
    }

    /// Distance (m) from a point to the profile polyline.
    pub fn distance_to(&self, q: (f64, f64)) -> f64 {
        self.points
            .windows(2)
            .map(|w| {
                let (dy, dz) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
                let l2 = dy * dy + dz * dz;
                let t = if l2 > 0.0 {
                    (((q.0 - w[0].0) * dy + (q.1 - w[0].1) * dz) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (q.0 - w[0].0 - t * dy).hypot(q.1 - w[0].1 - t * dz)
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// A circle (centre y, centre z, radius), all in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    pub yc: f64,
    pub zc: f64,
    pub radius: f64,
}

/// Least-squares circle through points: Kåsa's algebraic fit (IEEE Trans. Instrum. Meas.
/// 25, 1976), minimising Σ (|p − c|² − R²)²; exact for points on a circle. `None` for
/// fewer than three points or collinear points.
pub fn fit_circle(points: &[(f64, f64)]) -> Option<Circle> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let (my, mz) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let (mut suu, mut svv, mut suv, mut su3, mut sv3, mut suvv, mut svuu) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for &(y, z) in points {
        let (u, v) = (y - my, z - mz);
        suu += u * u;
        svv += v * v;
        suv += u * v;
        su3 += u * u * u;
        sv3 += v * v * v;
        suvv += u * v * v;
        svuu += v * u * u;
    }
    let det = suu * svv - suv * suv;
    if det.abs() <= 1e-30 * (suu * svv).max(f64::MIN_POSITIVE) {
        return None;
    }
    let (b1, b2) = (0.5 * (su3 + suvv), 0.5 * (sv3 + svuu));
    let uc = (b1 * svv - suv * b2) / det;
    let vc = (suu * b2 - suv * b1) / det;
    Some(Circle {
        yc: my + uc,
        zc: mz + vc,
        radius: (uc * uc + vc * vc + (suu + svv) / n).sqrt(),
    })
}

/// Reads a profile file, choosing the format by extension:
/// `.prr` (SIMPACK rail), `.prw` (SIMPACK wheel), `.csv` (`y_mm, z_mm`, internal
/// convention), any other extension a CONTACT 2-column table (rail). Slices files
/// (`.slcs`) are read with [`super::load_slices`].
pub fn load_profile(path: impl AsRef<Path>) -> Result<Profile> {
    load(path.as_ref(), None)
}

/// As [`load_profile`], but states the kind: tables and CSV files take it; a SIMPACK
/// file whose extension says otherwise is an error.
pub fn load_profile_as(path: impl AsRef<Path>, kind: ProfileKind) -> Result<Profile> {
    load(path.as_ref(), Some(kind))
}

fn load(path: &Path, kind: Option<ProfileKind>) -> Result<Profile> {
    let name = path.display().to_string();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let ext_kind = match ext.as_str() {
        "prr" => Some(ProfileKind::Rail),
        "prw" => Some(ProfileKind::Wheel),
        "slcs" | "slcw" => {
            return Err(Error::input(
                &name,
                "",
                "a slices file holds a varying profile: read it with load_slices",
            ))
        }
        "ban" | "whl" => {
            return Err(Error::input(
                &name,
                "",
                "Miniprof .ban/.whl files are not supported; export a 2-column table",
            ))
        }
        _ => None,
    };
    if let (Some(e), Some(k)) = (ext_kind, kind) {
        if e != k {
            return Err(Error::input(
                &name,
                "",
                format!("the extension .{ext} says {e} profile, {k} expected"),
            ));
        }
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    match (ext.as_str(), ext_kind) {
        (_, Some(k)) => simpack::parse(&text, &name, k),
        ("csv", None) => profile_table::parse_csv(&text, &name, kind),
        _ => profile_table::parse_contact_table(&text, &name, kind.unwrap_or(ProfileKind::Rail)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prof(points: Vec<(f64, f64)>, kind: ProfileKind) -> Profile {
        Profile::new(points, kind, "test").unwrap()
    }

    #[test]
    fn linear_and_monotone_agree_on_a_line_and_monotone_has_no_overshoot() {
        let p = prof(
            vec![(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 2.0), (4.0, 2.0)],
            ProfileKind::Rail,
        );
        assert_eq!(p.z_at(0.5), Some(0.5));
        assert!((p.z_interp(0.5, Interp::Monotone).unwrap() - 0.5).abs() < 1e-12);
        for k in 0..=40 {
            let z = p.z_interp(k as f64 * 0.1, Interp::Monotone).unwrap();
            assert!((0.0..=2.0).contains(&z), "overshoot {z}");
        }
        assert_eq!(p.z_at(5.0), None);
    }

    #[test]
    fn envelope_takes_the_visible_surface() {
        // A rail with an overhang: the top segment hides the lower one.
        let pts = vec![(0.0, 0.0), (2.0, 0.0), (1.0, -1.0), (3.0, -1.0)];
        let rail = Profile {
            points: pts.clone(),
            kind: ProfileKind::Rail,
            source: "t".into(),
        };
        assert_eq!(rail.z_at(1.5), Some(0.0));
        let wheel = Profile {
            points: pts,
            kind: ProfileKind::Wheel,
            source: "t".into(),
        };
        assert_eq!(wheel.z_at(1.5), Some(-1.0));
    }

    #[test]
    fn resample_keeps_ends_and_spacing() {
        let p = prof(vec![(0.0, 0.0), (0.0, 1.0), (1.0, 1.0)], ProfileKind::Rail);
        let r = p.resample(0.1);
        assert_eq!(r.points.len(), 21);
        assert_eq!(r.points[0], (0.0, 0.0));
        assert!((r.points[20].0 - 1.0).abs() < 1e-12);
        assert!((r.length() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn highest_point_of_sampled_circle() {
        let pts: Vec<_> = (-20..=20)
            .map(|k| {
                let y = 0.013 + k as f64 * 0.7e-3;
                (y, (0.3f64.powi(2) - (y - 0.0042).powi(2)).sqrt() - 0.3)
            })
            .collect();
        let (y, z) = prof(pts, ProfileKind::Rail).highest_point();
        assert!((y - 0.0042).abs() < 1e-9 && z.abs() < 1e-12, "{y} {z}");
    }

    #[test]
    fn circle_fit_is_exact_on_a_circle() {
        let pts: Vec<_> = (0..30)
            .map(|k| {
                let a = 0.1 + 0.05 * k as f64;
                (1.0 + 2.0 * a.cos(), -3.0 + 2.0 * a.sin())
            })
            .collect();
        let c = fit_circle(&pts).unwrap();
        assert!((c.yc - 1.0).abs() < 1e-9 && (c.zc + 3.0).abs() < 1e-9);
        assert!((c.radius - 2.0).abs() < 1e-9);
    }
}
