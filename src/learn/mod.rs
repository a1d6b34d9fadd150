//! Learners: the U-Tree ([`UTree`]) and the flat table baseline
//! ([`Sarsa`]), both updated by the one SARSA(lambda) step of [`td`] and
//! exploring with [`explore`].
//!
//! | file | what |
//! |---|---|
//! | [`params`] | [`UTreeParams`]: the paper's knobs, and [`Extensions`] |
//! | [`utree`] | [`UTree`]: the online step (sampling phase), the [`Agent`](crate::train::Agent) impl |
//! | [`process`] | the processing phase: re-value, evaluate a leaf, split |
//! | [`grid`] | the starting grid (`initial_bins`) |
//! | [`save`] | JSON save / load |
//! | [`td`] | the SARSA(lambda) update and its traces |
//! | [`sarsa`] | [`Sarsa`]: tabular SARSA over a [`Discretizer`] |
//! | [`discretize`] | [`Discretizer`]: observation -> table cell |
//! | [`explore`] | [`EpsilonSchedule`], [`epsilon_greedy`] |
//! | [`shaping`] | [`Potential`], [`Shaped`]: potential-based reward shaping |

pub mod discretize;
pub mod explore;
pub mod grid;
pub mod params;
pub mod process;
pub mod sarsa;
pub mod save;
pub mod shaping;
pub mod td;
pub mod utree;

pub use discretize::Discretizer;
pub use explore::{epsilon_greedy, EpsilonSchedule};
pub use grid::MAX_GRID_LEAVES;
pub use params::{Extensions, UTreeParams};
pub use process::ProcessStats;
pub use sarsa::{Sarsa, SarsaParams};
pub use shaping::{Potential, Shaped};
pub use td::Traces;
pub use utree::UTree;
