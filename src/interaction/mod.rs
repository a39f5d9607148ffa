//! Time-domain wheel–rail interaction (docs/model.md §4, §5, §6, §7): a rigid or flexible
//! wheel on its primary suspension runs over the crossing (the rails' rigid-touch heights,
//! 1-D or from the 3-D surfaces) at constant speed, coupled to the rail through a contact
//! law (Hertz or NORM tables); the rail responds through the moving Green's function
//! of the track ([`crate::green::MovingGreen`]).
//!
//! - [`contact_law`]: the patch forces from the approach to the envelope ([`HertzLaw`],
//!   [`PerRailLaw`] over a NORM table, or any [`ContactLaw`]);
//! - [`hertz`]: the contact law F = C_H·max(δ, 0)^{3/2} ([`HertzContact`]);
//! - [`wheel`]: the wheel as an exact first-order-hold discrete system ([`RigidWheel`],
//!   [`WheelDiscrete`]);
//! - [`crossing1d`]: wing and nose height functions, generic or from a CSV table
//!   ([`Crossing1d`], the [`RailHeights`] trait for other crossings);
//! - `convolution`: the moving-load convolution, the hot path;
//! - [`time_loop`]: the step loop and the contact solve ([`simulate`]);
//! - [`summary`]: peak, minimum, loss of contact ([`RunSummary`]).
//!
//! All three bodies share one discretisation: forces are linear between samples, so the
//! rail's and the wheel's responses are both exact for the sampled force history, and
//! each step is one scalar non-linear equation for the total force.

pub mod contact_law;
mod convolution;
pub mod summary;
pub mod time_loop;

pub use contact_law::{
    approach_for_force, ContactEval, ContactLaw, HertzLaw, PerRailLaw, RailForce,
};
pub use summary::RunSummary;
pub use time_loop::{
    section_ends, simulate, simulate_with_law, LoopInfo, Motion, SimulationInput, SimulationResult,
};
