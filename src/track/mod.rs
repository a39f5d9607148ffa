//! The track model (docs/model.md §2): Rayleigh–Timoshenko rail elements with a section that
//! varies through the crossing panel, discrete supports, receptances by banded LU,
//! and the calibration of its fields against measured responses ([`calibrate`]).

pub mod banded;
pub mod blocks;
pub mod calibrate;
pub mod element;
pub mod model;
pub mod section;

pub use banded::{BandLu, BandMatrix};
pub use blocks::{Layout, NodeBlocks, Transfers};
pub use element::RayleighTimoshenkoBeam;
pub use model::{DiscreteSupport, FeTrack, LumpedTrack, TrackModel};
pub use section::SectionShape;
