//! Every path of the `utree` library that the lab uses, in one place: the
//! lab's other modules import from here, so that a change of the library's
//! module layout is ported in this file alone.

pub use utree::criterion::Method;
pub use utree::env::{Env, Status};
pub use utree::exact::Mdp;
pub use utree::experiment::{run, run_lockstep, RunConfig, RunResult, Trained};
pub use utree::export::{to_dot, to_dot_top, to_rules};
pub use utree::policy::EpsilonSchedule;
pub use utree::rng::{derive_seed, rng_from_seed};
pub use utree::shaping::Potential;
pub use utree::store::SampleStore;
pub use utree::train::{Agent, EpisodeStats};
pub use utree::tree::{ChildQ, LeafId, Tree};
