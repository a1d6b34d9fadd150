//! Environments for utree: the paper's grid football ([`grid`]).

#![warn(missing_docs)]

pub mod grid;

pub use grid::{GridConfig, GridFootball, Opponents};
