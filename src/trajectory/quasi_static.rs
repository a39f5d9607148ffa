//! The quasi-static trajectory: the wheel's tread-datum height in static equilibrium under
//! the static load over the rails' rigid-touch heights (docs/model.md §6, "Quasi-static
//! wheel trajectory").

use serde::Serialize;

use crate::contact::HertzContact;
use crate::geometry::crossing::{Crossing1d, RailHeights, NOSE, WING};

/// One row of the quasi-static trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrajectoryRow {
    /// Wheel position (m from the TCP).
    pub x_m: f64,
    /// Tread-datum height in static equilibrium (m, up); NaN where no rail is present.
    pub wheel_z_m: f64,
    /// Force on the wing rail (N).
    pub wing_force_n: f64,
    /// Force on the crossing nose (N).
    pub nose_force_n: f64,
}

/// The quasi-static trajectory under the static load F0 = `contact.static_load`: at each
/// x of `xs`, the datum height Z at which the two rails, each a Hertz spring from its own
/// rigid height h_k(x) (`heights`, linear between rows), carry F0 together,
///
/// $$ \sum_k C_H \max(h_k - Z, 0)^{3/2} = F_0, $$
///
/// solved by Newton's method inside the bracket [max h − δ0, max h] (δ0 = (F0/C_H)^{2/3});
/// the forces in the row sum to F0 (to 1e-9 relative).
pub fn static_trajectory(
    heights: &Crossing1d,
    contact: &HertzContact,
    xs: &[f64],
) -> Vec<TrajectoryRow> {
    let f0 = contact.static_load;
    let d0 = contact.approach(f0);
    xs.iter()
        .map(|&x| {
            let h = heights.heights(x);
            let top = match h {
                [Some(a), Some(b)] => a.max(b),
                [Some(a), None] | [None, Some(a)] => a,
                [None, None] => {
                    return TrajectoryRow {
                        x_m: x,
                        wheel_z_m: f64::NAN,
                        wing_force_n: 0.0,
                        nose_force_n: 0.0,
                    }
                }
            };
            let total = |z: f64| -> (f64, f64) {
                h.iter().flatten().fold((0.0, 0.0), |(f, k), &hk| {
                    (f + contact.force(hk - z), k + contact.stiffness(hk - z))
                })
            };
            // g(Z) = F(Z) − F0 decreases in Z; g(top − δ0) ≥ 0, g(top) = −F0.
            let (mut lo, mut hi) = (top - d0, top);
            let mut z = top - d0;
            for _ in 0..100 {
                let (f, k) = total(z);
                let g = f - f0;
                if g.abs() <= 1e-12 * f0 {
                    break;
                }
                if g > 0.0 {
                    lo = z;
                } else {
                    hi = z;
                }
                let zn = if k > 0.0 { z + g / k } else { f64::NAN };
                z = if zn > lo && zn < hi {
                    zn
                } else {
                    0.5 * (lo + hi)
                };
                if hi - lo < 1e-15 {
                    break;
                }
            }
            let fw = h[WING].map_or(0.0, |hk| contact.force(hk - z));
            let fn_ = h[NOSE].map_or(0.0, |hk| contact.force(hk - z));
            TrajectoryRow {
                x_m: x,
                wheel_z_m: z,
                wing_force_n: fw,
                nose_force_n: fn_,
            }
        })
        .collect()
}
