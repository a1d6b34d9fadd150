//! The experiment harness of `utree`: what the reproduction of the paper
//! and the physics football job share, each concept in its own module.
//!
//! - [`stats`]: means, 95% confidence intervals (Student t), paired
//!   differences by seed.
//! - [`record`]: the run record, one JSON line per run.
//! - [`schedule`]: jobs over rayon (longest first), shards and their
//!   files, the journal of finished runs (resume).
//! - [`table`], [`plot`]: markdown tables and SVG plots; [`tree_svg`]: the
//!   top levels of a learned tree as an SVG picture.
//! - [`grid`], [`tune`], [`claims`]: the grid-football reproduction, its
//!   tuning sweep and the paper's claims checked on it
//!   (`docs/rules/grid-football.md`).
//! - [`compare`]: any environment's benchmark against flat SARSA, paired
//!   by seed, sharded, merged and resumed; its table, summary and plots
//!   (learning curves, frozen greedy score against size).
//! - [`loops`]: how a frozen policy's greedy episodes end, and the
//!   loops among its time-outs.
//! - [`modes`]: the act modes a run's final policy is evaluated in, and
//!   the softmax temperature of a run in units of its Q-values.
//! - [`overrides`]: a run configuration changed by dotted paths
//!   (`utree.alpha=0.2`).
//! - [`config`], [`physics`]: the physics football job, its TOML
//!   configuration and presets (`docs/rules/physics-football.md`).
//!
//! [`anytime`] holds the anytime measurement's table and picture.
//!
//! [`api`] lists every path of the library the lab uses.

pub mod anytime;
pub mod api;
pub mod claims;
pub mod compare;
pub mod config;
pub mod grid;
pub mod loops;
pub mod modes;
pub mod overrides;
pub mod physics;
pub mod plot;
pub mod record;
pub mod schedule;
pub mod stats;
pub mod table;
pub mod tree_svg;
pub mod tune;
