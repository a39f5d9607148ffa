//! File formats shared by the stages: [`csv`], numeric tables with named columns.
//! Imports nothing of the crate but its error type, so every stage may use it.

pub mod atomic;
pub mod csv;
pub mod lock;
