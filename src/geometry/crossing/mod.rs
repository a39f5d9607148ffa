//! Three-dimensional crossing surfaces (docs/model.md §6): the wing rail and the crossing nose
//! as cross-sections that vary along the track, generic (parametric, built from the
//! requested dip angle) or measured (a CONTACT slices file).
//!
//! **Frame.** x along the track from the theoretical crossing point (TCP), positive in the
//! facing direction (wing rail first, then the nose); y lateral in the wheel's frame at
//! zero lateral shift: y = 0 under the wheel's tread datum (S1002 taping line), positive
//! towards the field side, so the wing rail lies at y > 0 past the throat and the crossing
//! nose at y < 0 (under the flange side of the tread); z up, metres (the [`Profile`]
//! convention). A rail's section at x is a rail [`Profile`] in this frame, its heights
//! absolute (the longitudinal inclinations included).
//!
//! **Representation.** Both kinds are cross-sections at stations along x, interpolated
//! between: the generic crossing ([`generic`]) at stations every [`SECTION_SPACING_M`]
//! (10 mm, docs/model.md §6) on the grid x_j = j·10 mm, the measured one ([`measured`]) at the
//! file's slices (CONTACT slices files, [`crate::geometry::slices`]).
//!
//! **Lateral placement.** The through route's running line (its gauge line, the gauge face
//! [`GAUGE_DEPTH_M`] below the rail top) lies at y = [`RUNNING_LINE_Y_M`] in the wheel's
//! frame: standard gauge 1435 mm between gauge faces, wheelset back-to-back 1360 mm and the
//! S1002 tread datum 70 mm from the flange back (EN 13715) give
//! (1435 − 1360)/2 − 70 = −32.5 mm. The crossing nose's through-side gauge face lies on it.
//!
//! This file is the contract between the geometry, the contact geometry and tables
//! (`crate::contact`), and the trajectory.

pub mod crossing1d;
pub mod generic;
pub mod measured;

pub use crossing1d::{Crossing1d, GenericPair, RailHeights, GENERIC_RAMP_LENGTH_M};
pub use generic::{GenericCrossing, GenericCrossingParams};
pub use measured::{load_section_folder, MeasuredCrossing, MeasuredCrossingParams};

use super::profile::Profile;

/// Spacing of the generic crossing's stations (m), docs/model.md §6: cross-sections every 10 mm.
pub const SECTION_SPACING_M: f64 = 0.01;

/// Depth below the rail top at which gauge faces are located (m): 14 mm (EN 13848-1,
/// track gauge measured 14 mm below the running surface).
pub const GAUGE_DEPTH_M: f64 = 0.014;

/// Lateral position of the through route's running line (gauge face) in the wheel frame
/// at zero lateral shift (m): (1435 − 1360)/2 − 70 mm (module docs).
pub const RUNNING_LINE_Y_M: f64 = -0.0325;

/// Which side of a rail head.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Towards −y (the track centre for the through route).
    Left,
    /// Towards +y.
    Right,
}

/// The point of `rail` on the given side of its highest point that lies `depth` (m) below
/// it: walking along the polyline from the highest point towards that end, the first
/// crossing of z = z_top − depth, interpolated. `None` if the profile never gets that deep
/// on that side. This is the gauge point of a rail head (its gauge face at gauge height)
/// with `depth` = [`GAUGE_DEPTH_M`].
pub fn gauge_point(rail: &Profile, side: Side, depth: f64) -> Option<(f64, f64)> {
    let p = &rail.points;
    let top = (0..p.len()).max_by(|&a, &b| p[a].1.total_cmp(&p[b].1))?;
    let level = p[top].1 - depth;
    let idx: Box<dyn Iterator<Item = usize>> = match side {
        Side::Left => Box::new((0..top).rev()),
        Side::Right => Box::new(top + 1..p.len()),
    };
    let mut prev = p[top];
    for i in idx {
        let q = p[i];
        if q.1 <= level {
            let t = if prev.1 > q.1 {
                (prev.1 - level) / (prev.1 - q.1)
            } else {
                0.0
            };
            return Some((prev.0 + t * (q.0 - prev.0), level));
        }
        prev = q;
    }
    None
}

/// Index of the wing rail in per-rail arrays (the same as `interaction::WING`).
pub const WING: usize = 0;
/// Index of the crossing nose in per-rail arrays (the same as `interaction::NOSE`).
pub const NOSE: usize = 1;

/// The cross-sections of both rails at one position; `None` where that rail is absent
/// (the nose before its tip, the wing rail beyond its end).
#[derive(Debug, Clone, PartialEq)]
pub struct RailSections {
    /// `[wing, nose]`.
    pub rails: [Option<Profile>; 2],
}

/// A crossing's running surfaces along the track.
pub trait CrossingSurface: Send + Sync {
    /// Both rails' cross-sections at x (m from the TCP). Outside [`Self::x_range`] the
    /// sections are those at the nearer end (constant extension).
    fn sections(&self, x: f64) -> RailSections;

    /// The range of x over which the sections vary (m).
    fn x_range(&self) -> (f64, f64);

    /// Exactly the inputs that determine the surfaces, for cache keys (readable JSON;
    /// file contents by hash, never by path alone).
    fn cache_inputs(&self) -> serde_json::Value;

    /// One line naming the surface for reports ("generic 1:12, 12 mrad", a file path).
    fn describe(&self) -> String;

    /// Positions (m) in [x0, x1] where the sections may change abruptly along x besides
    /// the stations x_j = j·[`SECTION_SPACING_M`]: the slices of a measured crossing (kinks
    /// of the interpolation) and the midpoints where it switches to the nearer slice. The
    /// rigid-touch search scans them with the stations, so that a local maximum on such a
    /// ridge is not missed. Default: none.
    fn knots(&self, _x0: f64, _x1: f64) -> Vec<f64> {
        Vec::new()
    }

    /// One rail's section at x, `sections(x).rails[rail]` (implementations may compute it
    /// alone, which the searches along x use).
    fn rail_section(&self, x: f64, rail: usize) -> Option<Profile> {
        let mut s = self.sections(x);
        s.rails.get_mut(rail).and_then(Option::take)
    }
}
