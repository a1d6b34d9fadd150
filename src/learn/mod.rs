//! Learners: the U-Tree ([`UTree`]) and the flat table baseline
//! ([`Sarsa`]), both updated by the one SARSA(lambda) step of `td.rs` ([`Traces`]) and
//! exploring with [`EpsilonSchedule`].
//!
//! | file | what |
//! |---|---|
//! | `params.rs` | [`UTreeParams`]: the paper's knobs, and [`Extensions`] |
//! | `utree.rs` | [`UTree`]: the online step (sampling phase), the [`Agent`](crate::train::Agent) impl |
//! | `process.rs` | the processing phase: re-value, evaluate a leaf, split |
//! | `grid.rs` | the starting grid (`initial_bins`) |
//! | `novelty.rs` | [`Novelty`]: the count bonus of exploration on flat rewards |
//! | `save.rs` | JSON save / load |
//! | `td.rs` | the SARSA(lambda) update and its traces |
//! | `sarsa.rs` | [`Sarsa`]: tabular SARSA over a [`Discretizer`] |
//! | `cqi.rs` | [`Cqi`]: Conservative Q-Improvement, a tree without samples |
//! | `discretize.rs` | [`Discretizer`]: observation -> table cell |
//! | `explore.rs` | [`EpsilonSchedule`], [`epsilon_greedy`], [`epsilon_z_greedy`] |
//! | `shaping.rs` | [`Potential`], [`Shaped`]: potential-based reward shaping |

mod cqi;
mod discretize;
mod explore;
mod grid;
mod novelty;
mod params;
mod process;
mod sarsa;
mod save;
mod shaping;
mod td;
mod utree;

pub(crate) use cqi::CHECKPOINT_STORE as CQI_CHECKPOINT_STORE;
pub use cqi::{Cqi, CqiParams};
pub use discretize::Discretizer;
pub use explore::{epsilon_greedy, epsilon_z_greedy, EpsilonSchedule, Held, MAX_HOLD};
pub use grid::MAX_GRID_LEAVES;
pub use novelty::{Counts, Novelty};
pub use params::{Extensions, Gate, UTreeParams};
pub(crate) use process::permute_within_actions;
pub use process::ProcessStats;
pub use sarsa::{Sarsa, SarsaParams, MAX_BINS, MAX_DENSE_CELLS};
pub use shaping::{ObsFn, Potential, Shaped};
pub use td::Traces;
pub use utree::UTree;
