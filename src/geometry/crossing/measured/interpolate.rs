//! Interpolation of one rail between neighbouring slices by CONTACT's interpolation
//! paths, with the corners that divide the parts when the file gives no features
//! ([`super`] docs, "Interpolation").

use std::sync::OnceLock;

use crate::geometry::profile::{Profile, ProfileKind};
use crate::geometry::slices::SlicesProfile;

/// One rail of a measured crossing: its slices in the crossing frame, and per interval
/// between neighbouring slices the corresponding points of both ends (built on first use).
#[derive(Debug, Clone)]
pub(super) struct RailRun {
    pub(super) sp: SlicesProfile,
    /// The file gives no features: each interval's parts are cut at corners chosen for
    /// that interval ([`interval_corners`]).
    corners: bool,
    intervals: Box<[OnceLock<Interval>]>,
}

/// The interpolation paths of one interval ([`SlicesProfile::at`]'s rule, precomputed).
#[derive(Debug, Clone)]
enum Interval {
    /// Different parts at the ends: the nearer slice.
    Nearest,
    /// Corresponding points of the two ends, joined linearly.
    Paths(Vec<(f64, f64)>, Vec<(f64, f64)>),
}

impl RailRun {
    pub(super) fn new(sp: SlicesProfile, corners: bool) -> Self {
        let n = sp.slices.len().saturating_sub(1);
        Self {
            sp,
            corners,
            intervals: (0..n).map(|_| OnceLock::new()).collect(),
        }
    }

    /// Parts (feature index k: between features k and k + 1) present in slice i.
    fn parts(&self, i: usize) -> Vec<usize> {
        let f = &self.sp.features[i];
        (0..f.len().saturating_sub(1))
            .filter(|&k| f[k].is_some() && f[k + 1].is_some())
            .collect()
    }

    fn interval(&self, a: usize) -> &Interval {
        self.intervals[a].get_or_init(|| {
            let b = a + 1;
            let (pa, pb) = (&self.sp.slices[a].1, &self.sp.slices[b].1);
            let (arc_a, arc_b) = (pa.arc_lengths(), pb.arc_lengths());
            let (la, lb) = (arc_a[arc_a.len() - 1], arc_b[arc_b.len() - 1]);
            // Corresponding parts: (start, end) summed chord lengths in slice a and in b.
            let spans: Vec<[f64; 4]> = if self.corners {
                let dx = self.sp.slices[b].0 - self.sp.slices[a].0;
                let (fa, fb) = interval_corners(pa, &arc_a, pb, &arc_b, dx);
                (0..3)
                    .map(|k| [fa[k], fa[k + 1], fb[k], fb[k + 1]])
                    .collect()
            } else {
                let parts = self.parts(a);
                if parts.is_empty() || parts != self.parts(b) {
                    return Interval::Nearest;
                }
                let (fa, fb) = (&self.sp.features[a], &self.sp.features[b]);
                let f = |v: Option<f64>, l: f64| v.unwrap().min(l);
                parts
                    .into_iter()
                    .map(|k| {
                        [
                            f(fa[k], la),
                            f(fa[k + 1], la),
                            f(fb[k], lb),
                            f(fb[k + 1], lb),
                        ]
                    })
                    .collect()
            };
            let (mut p, mut q) = (Vec::<(f64, f64)>::new(), Vec::<(f64, f64)>::new());
            for [a0, a1, b0, b1] in spans {
                let m = (((a1 - a0).max(b1 - b0) / self.sp.spacing).ceil() as usize).max(1);
                for j in 0..=m {
                    let u = j as f64 / m as f64;
                    let pj = pa.point_at_arc(&arc_a, a0 + u * (a1 - a0));
                    let qj = pb.point_at_arc(&arc_b, b0 + u * (b1 - b0));
                    let same = |l: Option<&(f64, f64)>, r: (f64, f64)| {
                        l.is_some_and(|l| (l.0 - r.0).hypot(l.1 - r.1) <= 1e-12)
                    };
                    if !(same(p.last(), pj) && same(q.last(), qj)) {
                        p.push(pj);
                        q.push(qj);
                    }
                }
            }
            Interval::Paths(p, q)
        })
    }

    /// The section at x: `None` outside the rail's slices; at a slice that slice; between
    /// slices the interpolation paths ([`super`] docs).
    pub(super) fn at(&self, x: f64) -> Option<Profile> {
        let sl = &self.sp.slices;
        let (a, b) = self.sp.s_range();
        if !(x >= a && x <= b) {
            return None;
        }
        let j = sl.partition_point(|s| s.0 <= x);
        if j == 0 || sl[j - 1].0 == x || j == sl.len() {
            return Some(sl[j.max(1) - 1].1.clone());
        }
        let i = j - 1;
        let t = (x - sl[i].0) / (sl[j].0 - sl[i].0);
        match self.interval(i) {
            Interval::Nearest => Some(sl[if t < 0.5 { i } else { j }].1.clone()),
            Interval::Paths(p, q) => {
                let points = p
                    .iter()
                    .zip(q)
                    .map(|(p, q)| (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)))
                    .collect();
                Some(Profile {
                    points,
                    kind: ProfileKind::Rail,
                    source: format!("{} at x = {x} m", self.sp.source),
                })
            }
        }
    }
}

/// Depth below a rail part's top of the two corners that divide it into interpolation
/// parts when the file gives no features (m): the depth tried first ([`CORNER_DEPTHS_M`]).
pub const CORNER_DEPTH_M: f64 = 0.005;

/// The depths below each slice's top tried, in this order, for the corners of an interval
/// ([`super`] docs, "Interpolation"): [`CORNER_DEPTH_M`], then shallower by 0.5 mm down to
/// 1 mm (m).
pub const CORNER_DEPTHS_M: [f64; 9] = [
    CORNER_DEPTH_M,
    0.0045,
    0.004,
    0.0035,
    0.003,
    0.0025,
    0.002,
    0.0015,
    0.001,
];

/// Corresponding corners of two slices a distance Δx apart lie at most
/// `CORNER_SHIFT_PER_LENGTH`·|Δx| + [`CORNER_SHIFT_TOLERANCE_M`] apart laterally.
///
/// A rail's faces move sideways at the crossing angle (1:9.25, 0.11 per unit length, in
/// the UK crossing; the wing rail's flare and the nose's widening are no steeper), and its
/// top's corners a few millimetres more where the head's shape changes; in the UK crossing
/// corresponding corners move by at most 0.4 of this bound. Corners further apart belong to
/// different bodies: the wing rail's field-side platform rising through the corner level
/// between two slices, or the nose's diverging leg present in one slice only.
pub const CORNER_SHIFT_PER_LENGTH: f64 = 0.25;
/// See [`CORNER_SHIFT_PER_LENGTH`] (m).
pub const CORNER_SHIFT_TOLERANCE_M: f64 = 0.003;

/// The runs of consecutive points of a polyline at or above `level`, each as its start
/// and its end, (summed chord length, y): the crossings of the level, linear along the
/// segment, or the polyline's ends where a run reaches them. Ordered along the polyline.
fn runs_above(pts: &[(f64, f64)], arc: &[f64], level: f64) -> Vec<[(f64, f64); 2]> {
    let n = pts.len();
    let cross = |i: usize, j: usize| -> (f64, f64) {
        let (a, b) = (pts[i].1, pts[j].1);
        let t = if a != b {
            ((level - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (
            arc[i] + t * (arc[j] - arc[i]),
            pts[i].0 + t * (pts[j].0 - pts[i].0),
        )
    };
    let mut runs = Vec::new();
    let mut i = 0;
    while i < n {
        if pts[i].1 < level {
            i += 1;
            continue;
        }
        let mut j = i;
        while j + 1 < n && pts[j + 1].1 >= level {
            j += 1;
        }
        let start = if i == 0 {
            (arc[0], pts[0].0)
        } else {
            cross(i - 1, i)
        };
        let end = if j + 1 == n {
            (arc[n - 1], pts[n - 1].0)
        } else {
            cross(j, j + 1)
        };
        runs.push([start, end]);
        i = j + 1;
    }
    runs
}

/// The features `[0, corner, corner, length]` (summed chord lengths) that divide the rail
/// parts of two neighbouring slices (`pa`, `pb`, Δx = `dx` apart) into corresponding
/// interpolation parts when the file gives none: the face towards −y, the top, the face
/// towards +y.
///
/// At a depth d below each slice's own top (the first of [`CORNER_DEPTHS_M`] that works)
/// the points at or above the level form runs; a corner is a run's start (left) or end
/// (right). Left corners: the pair of run starts, one per slice, with the earliest runs
/// (then the smallest lateral distance) among the pairs whose lateral distance is within
/// the bound of [`CORNER_SHIFT_PER_LENGTH`]; right corners likewise the latest run ends;
/// in each slice the left corner must not come after the right one. Where a part ends
/// less than d below its top (the file cuts that face short), the corners on that side
/// are taken at the depth of that end in both slices, so that the cut end meets the same
/// height of the other slice's face. Where the slices have one run each within the bound
/// (nearly everywhere) these are the leftmost and rightmost crossings of the level 5 mm
/// below the top; where no depth gives such pairs, those crossings are used anyway.
fn interval_corners(
    pa: &Profile,
    arc_a: &[f64],
    pb: &Profile,
    arc_b: &[f64],
    dx: f64,
) -> ([f64; 4], [f64; 4]) {
    let bound = CORNER_SHIFT_PER_LENGTH * dx.abs() + CORNER_SHIFT_TOLERANCE_M;
    let top = |p: &Profile| {
        p.points
            .iter()
            .map(|q| q.1)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (ta, tb) = (top(pa), top(pb));
    let (la, lb) = (arc_a[arc_a.len() - 1], arc_b[arc_b.len() - 1]);
    let (na, nb) = (pa.points.len() - 1, pb.points.len() - 1);
    // Depths of the parts' first and last points below their tops.
    let first = (ta - pa.points[0].1).min(tb - pb.points[0].1);
    let last = (ta - pa.points[na].1).min(tb - pb.points[nb].1);
    let runs = |d: f64| {
        (
            runs_above(&pa.points, arc_a, ta - d),
            runs_above(&pb.points, arc_b, tb - d),
        )
    };
    // Best pair of run ends `side` (0 start, 1 end), one per slice, within the bound:
    // smallest `rank` of their indices, then smallest lateral distance; their arcs.
    type Runs = Vec<[(f64, f64); 2]>;
    let best = |ra: &Runs, rb: &Runs, side: usize, rank: &dyn Fn(usize, usize) -> i64| {
        let mut best: Option<(i64, f64, f64, f64)> = None;
        for (i, u) in ra.iter().enumerate() {
            for (j, v) in rb.iter().enumerate() {
                let gap = (u[side].1 - v[side].1).abs();
                if gap > bound {
                    continue;
                }
                let k = (rank(i, j), gap, u[side].0, v[side].0);
                if best.is_none_or(|b| (k.0, k.1) < (b.0, b.1)) {
                    best = Some(k);
                }
            }
        }
        best.map(|b| (b.2, b.3))
    };
    for &d in &CORNER_DEPTHS_M {
        let (la_runs, lb_runs) = runs(d.min(first));
        let (ra_runs, rb_runs) = runs(d.min(last));
        let left = best(&la_runs, &lb_runs, 0, &|i, j| (i + j) as i64);
        let right = best(&ra_runs, &rb_runs, 1, &|i, j| -((i + j) as i64));
        if let (Some((sa, sb)), Some((ea, eb))) = (left, right) {
            if sa <= ea && sb <= eb {
                return ([0.0, sa, ea, la], [0.0, sb, eb, lb]);
            }
        }
    }
    let d = CORNER_DEPTH_M;
    let ((la_runs, lb_runs), (ra_runs, rb_runs)) = (runs(d.min(first)), runs(d.min(last)));
    let (sa, sb) = (la_runs[0][0].0, lb_runs[0][0].0);
    let (ea, eb) = (
        ra_runs[ra_runs.len() - 1][1].0.max(sa),
        rb_runs[rb_runs.len() - 1][1].0.max(sb),
    );
    ([0.0, sa, ea, la], [0.0, sb, eb, lb])
}

#[cfg(test)]
mod tests {
    use super::super::split::piece;
    use super::*;

    fn rail(points: Vec<(f64, f64)>) -> Profile {
        Profile::new(points, ProfileKind::Rail, "t").unwrap()
    }

    #[test]
    fn parts_are_cut_at_their_corners_without_features() {
        let prof = rail(vec![
            (0.0, -0.02),
            (0.0, -0.001),
            (0.01, 0.0),
            (0.02, -0.001),
            (0.02, -0.02),
        ]);
        let arc = prof.arc_lengths();
        // Without features a piece is one part; its corners are the interval's.
        let (_, f) = piece(&prof, &arc, &[], true, 0, 4);
        assert_eq!(f, vec![Some(0.0), Some(arc[4])]);
        // Corners 5 mm below the top, on the vertical faces: 15 mm up from the start and
        // 15 mm before the end.
        let (fa, fb) = interval_corners(&prof, &arc, &prof, &arc, 0.01);
        let len = arc[4];
        assert_eq!(fa, fb);
        assert!(
            (fa[1] - 0.015).abs() < 1e-12 && (fa[2] - (len - 0.015)).abs() < 1e-12,
            "{fa:?}"
        );
        assert!(fa[0] == 0.0 && (fa[3] - len).abs() < 1e-15);
    }

    #[test]
    fn corners_stay_on_the_same_body() {
        // A head (top 0, corners 5 mm down at y = ±10 mm) with a platform on its field
        // side 4.6 mm below its top (b) or 5.4 mm (a): at 5 mm the platform joins the top
        // in b only, its right corner 30 mm further out; at 4.5 mm neither.
        let slice = |platform: f64| {
            rail(vec![
                (-0.01, -0.02),
                (-0.01, -0.005),
                (0.0, 0.0),
                (0.01, -0.005),
                (0.012, platform),
                (0.04, platform),
                (0.04, -0.02),
            ])
        };
        let (a, b) = (slice(-0.0054), slice(-0.0046));
        let (arc_a, arc_b) = (a.arc_lengths(), b.arc_lengths());
        let (fa, fb) = interval_corners(&a, &arc_a, &b, &arc_b, 0.01);
        let y = |p: &Profile, arc: &[f64], s: f64| p.point_at_arc(arc, s);
        let (ra, rb) = (y(&a, &arc_a, fa[2]), y(&b, &arc_b, fb[2]));
        assert!(
            (ra.0 - 0.009).abs() < 1e-9 && (ra.1 + 0.0045).abs() < 1e-9,
            "{ra:?}"
        );
        assert!((rb.0 - 0.009).abs() < 1e-9, "{rb:?}");
        // A second body present in one slice only (a leg that ends): the corners bound
        // the head in both, though the leg reaches the level too.
        let leg = rail(vec![
            (-0.01, -0.02),
            (-0.01, -0.005),
            (0.0, 0.0),
            (0.01, -0.005),
            (0.01, -0.02),
            (0.05, -0.02),
            (0.05, -0.001),
            (0.08, -0.001),
            (0.08, -0.02),
        ]);
        let head = rail(leg.points[..5].to_vec());
        let (arc_l, arc_h) = (leg.arc_lengths(), head.arc_lengths());
        let (fl, fh) = interval_corners(&leg, &arc_l, &head, &arc_h, 0.02);
        assert!((fl[2] - fh[2]).abs() < 1e-12, "{fl:?} {fh:?}");
        assert!((y(&leg, &arc_l, fl[2]).0 - 0.01).abs() < 1e-12);
        // A part reaching the level at its end has its corner there.
        let cut = rail(vec![
            (-0.01, -0.02),
            (-0.01, -0.005),
            (0.0, 0.0),
            (0.01, -0.002),
        ]);
        let arc_c = cut.arc_lengths();
        let (fc, _) = interval_corners(&cut, &arc_c, &cut, &arc_c, 0.01);
        assert_eq!(fc[2], fc[3]);
    }
}
