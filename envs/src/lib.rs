//! Environments for utree: the paper's grid football ([`grid`]), a rapier2d
//! physics football ([`physics`]) and the classic suite ([`classic`]).

#![warn(missing_docs)]

pub mod classic;
pub mod diff_drive;
pub mod grid;
pub mod physics;

pub use grid::{GridConfig, GridFootball, Opponents};
