//! Environments for utree: the paper's grid football ([`grid`]).

#![warn(missing_docs)]

pub mod diff_drive;
pub mod grid;
pub mod physics;

pub use grid::{GridConfig, GridFootball, Opponents};
