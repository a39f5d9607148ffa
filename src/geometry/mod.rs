//! Wheel and rail geometry (docs/model.md §6): cross-section profiles and their files.
//!
//! - [`profile`]: [`Profile`], the (y, z) polyline in the internal convention (metres, y
//!   towards the field side, z up, wheel z from the tread datum), z(y) interpolation
//!   (linear envelope or monotone cubic), resampling, circle fit, [`load_profile`].
//! - [`mod@builtin`]: the S1002 wheel (EN 13715 section definitions) and the 60E1 rail
//!   (EN 13674-1 head arcs), [`profile_by_name_or_file`] for study fields such as
//!   `vehicle.wheel_profile` and `crossing.rail_profile`.
//! - [`slices`]: CONTACT slices files (`.slcs`), a rail varying along the track, with
//!   interpolation between slices.
//! - Readers: SIMPACK `.prr`/`.prw` ([`simpack`]), CSV `y_mm, z_mm` and CONTACT 2-column
//!   tables ([`profile_table`]). Format sources: SIMPACK profile files as read by CONTACT
//!   (E.A.H. Vollebregt, Vtech CMCC, github.com/eve70a/CONTACT, Apache-2.0) and the CONTACT
//!   user guide (appendix "Specification of in- and output-files").
//!
//! - [`crossing`]: three-dimensional crossing surfaces (wing rail and nose sections along
//!   x), the [`crossing::CrossingSurface`] contract.
//! - [`touch`]: the wheel's rigid first touch on each rail ([`touch::rigid_touch`]) and the
//!   1-D crossing of rigid-touch heights (the quasi-static trajectory and the dip angle are
//!   the next stage, `crate::trajectory`).
//! - [`wear`]: parametric hollow wear of a wheel profile.
//! - [`line_fit`]: the least-squares line the dip angle, the kinks and the trajectory
//!   figure use.
//!
//! Every reader reports bad input as [`crate::Error::Input`] naming the file and the line.

pub mod builtin;
pub mod crossing;
pub mod line_fit;
pub mod profile;
pub mod profile_table;
pub mod simpack;
pub mod slices;
mod text;
pub mod touch;
pub mod wear;

pub use builtin::{builtin, profile_by_name_or_file, BUILTIN_NAMES};
pub use crossing::{
    CrossingSurface, GenericCrossing, GenericCrossingParams, MeasuredCrossing,
    MeasuredCrossingParams, RailSections,
};
pub use profile::{
    fit_circle, load_profile, load_profile_as, Circle, Interp, Profile, ProfileKind,
};
pub use slices::{load_slices, SlicesProfile};
pub use touch::{crossing_1d, rigid_touch, RigidTouch};
