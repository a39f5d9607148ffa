//! # railimpact
//!
//! Wheel–rail impact loads and impact noise at railway crossings, by the hybrid method of
//! Torstensson et al. (JSV 2019). The pipeline in one paragraph: a [`study`] file expands
//! into jobs; the [`track`] model (Rayleigh–Timoshenko rail on discrete supports through the
//! crossing panel) gives receptances, which [`green`] turns into stationary Green's
//! functions, stored content-addressed by [`cache`] and sampled along the wheel's path as
//! moving Green's functions; the [`interaction`] time loop couples them to the wheel and
//! the contact over the crossing geometry; the [`engine`] runs the jobs in parallel and
//! [`store`] streams the results into Parquet tables.

pub mod cache;
pub mod contact;
pub mod engine;
pub mod error;
pub mod fault;
pub mod geometry;
pub mod green;
pub mod interaction;
pub mod io;
pub mod noise;
pub mod pipeline;
pub mod plot;
pub mod spectral;
pub mod store;
pub mod study;
pub mod track;
pub mod trajectory;
pub mod wheel;

pub use error::{Error, Result};

/// Version string written into every result row and cache key.
pub const MODEL_VERSION: &str = env!("CARGO_PKG_VERSION");
