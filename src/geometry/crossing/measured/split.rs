//! Each slice split at its flangeway into the wing rail and the nose ([`super`] docs,
//! "Wing and nose").

use super::MeasuredCrossingParams;
use crate::geometry::crossing::{NOSE, WING};
use crate::geometry::profile::{Profile, ProfileKind};
use crate::geometry::slices::SlicesProfile;
use crate::{Error, Result};

/// A rail's part of a slice and its features (summed chord lengths from its first point).
pub(super) type Piece = (Profile, Vec<Option<f64>>);

/// Index of the flangeway split of a polyline ([`super`] docs) and its depth.
fn deepest_valley(p: &[(f64, f64)]) -> (usize, f64) {
    let n = p.len();
    let mut pre = vec![f64::NEG_INFINITY; n];
    let mut suf = vec![f64::NEG_INFINITY; n];
    let mut m = f64::NEG_INFINITY;
    for i in 0..n {
        m = m.max(p[i].1);
        pre[i] = m;
    }
    m = f64::NEG_INFINITY;
    for i in (0..n).rev() {
        m = m.max(p[i].1);
        suf[i] = m;
    }
    let mut best = (0, f64::NEG_INFINITY);
    for i in 0..n {
        let d = pre[i].min(suf[i]) - p[i].1;
        if d > best.1 {
            best = (i, d);
        }
    }
    best
}

/// A sub-polyline of a slice as a rail profile with its features re-based: the file's
/// features inside it, or (`corners`, the file has none) only its ends, the corners being
/// chosen per interval ([`interval_corners`](super::interpolate::interval_corners)).
pub(super) fn piece(
    prof: &Profile,
    arc: &[f64],
    features: &[Option<f64>],
    corners: bool,
    lo: usize,
    hi: usize,
) -> Piece {
    let (s0, s1) = (arc[lo], arc[hi]);
    let pts = &prof.points[lo..=hi];
    let mut f = vec![Some(0.0)];
    let len = s1 - s0;
    if !corners {
        for v in features.iter().flatten().map(|v| v - s0) {
            let last = f.last().copied().flatten().unwrap_or(0.0);
            if v > last + 1e-9 && v < len - 1e-9 {
                f.push(Some(v));
            }
        }
    }
    f.push(Some(len));
    let p = Profile {
        points: pts.to_vec(),
        kind: ProfileKind::Rail,
        source: prof.source.clone(),
    };
    (p, f)
}

/// Every slice of `sp`, mirrored when `params.mirror_y`, as its `[wing, nose]` pieces
/// ([`super`] docs, "Wing and nose"): split at the deepest valley when it is at least
/// `params.split_depth_m` deep, a single-rail slice given to the wing rail before the
/// first two-rail slice, to the nose after the last and to the rail whose top is nearer in
/// between. `corners`: the file gives no features ([`piece`]). Errors name `file`.
pub(super) fn split_slices(
    sp: &SlicesProfile,
    params: &MeasuredCrossingParams,
    corners: bool,
    file: &str,
) -> Result<Vec<[Option<Piece>; 2]>> {
    let n = sp.slices.len();
    // Mirror, then split every slice.
    let mut split: Vec<[Option<Piece>; 2]> = Vec::with_capacity(n);
    let mut two = Vec::with_capacity(n);
    for (k, (_, prof)) in sp.slices.iter().enumerate() {
        let (prof, feats) = if params.mirror_y {
            let len = prof.length();
            let mut f: Vec<Option<f64>> = sp.features[k]
                .iter()
                .map(|v| v.map(|v| (len - v.min(len)).max(0.0)))
                .rev()
                .collect();
            f.retain(|v| v.is_some());
            let points = prof.points.iter().rev().map(|&(y, z)| (-y, z)).collect();
            (
                Profile {
                    points,
                    kind: ProfileKind::Rail,
                    source: prof.source.clone(),
                },
                f,
            )
        } else {
            (prof.clone(), sp.features[k].clone())
        };
        let arc = prof.arc_lengths();
        let (i, d) = deepest_valley(&prof.points);
        let m = prof.points.len();
        if d >= params.split_depth_m && i > 0 && i + 1 < m {
            split.push([
                Some(piece(&prof, &arc, &feats, corners, i, m - 1)),
                Some(piece(&prof, &arc, &feats, corners, 0, i)),
            ]);
            two.push(true);
        } else {
            split.push([Some(piece(&prof, &arc, &feats, corners, 0, m - 1)), None]);
            two.push(false);
        }
    }
    let first_two = two.iter().position(|&b| b);
    let last_two = two.iter().rposition(|&b| b);
    let (Some(ft), Some(lt)) = (first_two, last_two) else {
        return Err(Error::input(
            file,
            "crossing.file",
            format!(
                "no slice has both a wing rail and a nose (no flangeway at least {} mm deep)",
                params.split_depth_m * 1e3
            ),
        ));
    };
    // Single-rail slices: wing before the first two-rail slice, nose after the last,
    // the nearer rail in between.
    for k in 0..n {
        if two[k] || k < ft {
            continue;
        }
        let one = split[k][WING].take();
        if k > lt {
            split[k][NOSE] = one;
            continue;
        }
        let top = |p: &Profile| p.highest_point().0;
        let prev = (0..k).rev().find(|&j| two[j]).unwrap();
        let y = top(&one.as_ref().unwrap().0);
        let dw = (y - top(&split[prev][WING].as_ref().unwrap().0)).abs();
        let dn = (y - top(&split[prev][NOSE].as_ref().unwrap().0)).abs();
        if dn < dw {
            split[k][NOSE] = one;
        } else {
            split[k][WING] = one;
        }
    }
    Ok(split)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deepest_valley_is_the_flangeway() {
        // Nose (top −3 mm), flangeway (−40 mm), wing (top 0) with a 2 mm dip on its top.
        let p = [
            (-0.03, -0.05),
            (-0.02, -0.003),
            (0.0, -0.04),
            (0.02, 0.0),
            (0.03, -0.002),
            (0.04, 0.0),
            (0.05, -0.05),
        ];
        let (i, d) = deepest_valley(&p);
        assert_eq!(i, 2);
        assert!((d - 0.037).abs() < 1e-12);
        // A single head has no valley.
        let (_, d) = deepest_valley(&[(0.0, -0.05), (0.01, 0.0), (0.02, -0.05)]);
        assert!(d <= 0.0);
    }
}
