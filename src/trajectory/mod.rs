//! The quasi-static trajectory stage (docs/model.md §6, "Quasi-static wheel trajectory"):
//! what the wheel's path over a crossing looks like before any dynamics, and the crossing
//! designed from it.
//!
//! - [`quasi_static`]: the tread-datum height in static equilibrium under the static load,
//!   each rail a Hertz spring from its rigid-touch height ([`static_trajectory`]);
//! - [`dip`]: the dip angle estimated from it ([`estimate_dip`]) and for a surface and a
//!   wheel ([`dip_of`]);
//! - [`kinks`](mod@kinks): the places where its slope changes abruptly ([`kinks()`]);
//! - [`design`]: the generic crossing designed for a dip angle ([`design_generic`]).
//!
//! Imports the geometry (surfaces, rigid touch) and the contact stage (the Hertz law); the
//! interaction and everything above may import it.

pub mod design;
pub mod dip;
pub mod kinks;
pub mod quasi_static;

pub use design::{design_generic, DIP_TOLERANCE_RAD};
pub use dip::{dip_of, estimate_dip, DipEstimate, DIP_FIT_WINDOW_M, DIP_ROW_DX_M};
pub use kinks::{kinks, Kink, KINK_THRESHOLD_RAD, KINK_WINDOW_M};
pub use quasi_static::{static_trajectory, TrajectoryRow};
