//! The pipeline layer above the stages: what a job needs, assembled from its study, the
//! cache and the stages below (docs/architecture.md).
//!
//! - [`crossing`]: the crossing a job's wheel runs over ([`JobCrossing`]): the 1-D pair or
//!   table, or the 3-D surfaces designed for the dip angle, their rigid-touch heights and
//!   dip estimate, cached as one entry;
//! - [`artifacts`]: what the jobs of a group share (the stationary Green's set, the flexible
//!   wheel's modes, the crossing, the NORM contact table, the noise stage's
//!   speed-independent part), obtained once per group;
//! - [`params`]: a job's parameters in SI, resolved once ([`JobParams`]).
//!
//! It may import every stage (study … noise) but not the engine, the store or the plots.

pub mod artifacts;
pub mod crossing;
pub mod params;

pub use crossing::JobCrossing;
pub use params::JobParams;
