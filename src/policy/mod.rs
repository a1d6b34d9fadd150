//! Acting apart from learning: the [`Policy`] trait, the frozen policies a
//! learner gives ([`FrozenTree`] from a U-Tree, [`FrozenTable`] from flat
//! SARSA), their self-describing saved format, and the tree as standalone
//! Rust or C source.
//!
//! A [`Agent`](crate::train::Agent) learns; a [`Policy`] only acts. Freeze a
//! learner when training is done, save the frozen policy, and load it on
//! the robot against the robot's own [`EnvSpec`]: loading checks that the
//! features and actions are the ones the policy was learned on.
//!
//! | file | what |
//! |---|---|
//! | this module | [`Policy`], [`Greedy`], [`Frozen`] |
//! | `tree.rs` | [`FrozenTree`]: splits, each leaf's Q-values and greedy action, no samples |
//! | `table.rs` | [`FrozenTable`]: the visited cells of a flat table |
//! | `file.rs` | [`Header`], [`FileKind`]: the saved format, [`spec_difference`] |
//! | `codegen.rs` | [`to_rust`], [`to_c`]: a frozen tree as one dependency-free function |

mod codegen;
mod file;
mod table;
mod tree;

pub use codegen::{to_c, to_rust};
pub(crate) use file::{check_fits, read_body, split as file_split, write as file_write};
pub use file::{peek, spec_difference, FileKind, Header, FORMAT};
pub use table::FrozenTable;
pub use tree::FrozenTree;

use crate::env::EnvSpec;
use crate::error::Result;
use crate::train::Agent;

/// Something that acts: an observation in, an action out. No learning, no
/// randomness.
pub trait Policy {
    /// The features and actions the policy acts on.
    fn spec(&self) -> &EnvSpec;
    /// The action (an index into `spec().actions`) for `obs`; an error when
    /// `obs` does not fit the spec (length, a non-finite value, a discrete
    /// value outside its range).
    fn act(&self, obs: &[f64]) -> Result<usize>;
    /// The action values behind [`act`](Self::act) for `obs`, one per
    /// action, where the policy has them (`None` for a policy without
    /// values).
    fn action_values(&self, obs: &[f64]) -> Result<Option<&[f64]>>;
}

/// A learner's greedy policy, read from the learner itself (nothing is
/// copied; the learner must outlive it). Freeze the learner instead to keep
/// or ship the policy.
#[derive(Debug, Clone, Copy)]
pub struct Greedy<'a, A: ?Sized> {
    agent: &'a A,
    spec: &'a EnvSpec,
}

impl<'a, A: Agent + ?Sized> Greedy<'a, A> {
    /// The greedy policy of `agent`, which learns on `spec`.
    pub fn new(agent: &'a A, spec: &'a EnvSpec) -> Self {
        Greedy { agent, spec }
    }
}

impl<A: Agent + ?Sized> Policy for Greedy<'_, A> {
    fn spec(&self) -> &EnvSpec {
        self.spec
    }
    fn act(&self, obs: &[f64]) -> Result<usize> {
        self.spec.check_observation(obs)?;
        Ok(self.agent.greedy_action(obs))
    }
    fn action_values(&self, obs: &[f64]) -> Result<Option<&[f64]>> {
        self.spec.check_observation(obs)?;
        Ok(None)
    }
}

/// A frozen policy of either kind, as [`Trained::freeze`](crate::train::Trained::freeze)
/// gives it.
#[derive(Debug, Clone, PartialEq)]
pub enum Frozen {
    /// A U-Tree's.
    Tree(FrozenTree),
    /// Flat SARSA's.
    Table(FrozenTable),
}

impl Frozen {
    /// As a dynamic policy.
    pub fn policy(&self) -> &dyn Policy {
        match self {
            Frozen::Tree(t) => t,
            Frozen::Table(t) => t,
        }
    }
    /// Save as JSON (the kind's own format, [`FrozenTree::to_json`] or
    /// [`FrozenTable::to_json`]).
    pub fn to_json(&self) -> Result<String> {
        match self {
            Frozen::Tree(t) => t.to_json(),
            Frozen::Table(t) => t.to_json(),
        }
    }
}

impl Policy for Frozen {
    fn spec(&self) -> &EnvSpec {
        self.policy().spec()
    }
    fn act(&self, obs: &[f64]) -> Result<usize> {
        self.policy().act(obs)
    }
    fn action_values(&self, obs: &[f64]) -> Result<Option<&[f64]>> {
        self.policy().action_values(obs)
    }
}

impl<P: Policy + ?Sized> Policy for &P {
    fn spec(&self) -> &EnvSpec {
        (**self).spec()
    }
    fn act(&self, obs: &[f64]) -> Result<usize> {
        (**self).act(obs)
    }
    fn action_values(&self, obs: &[f64]) -> Result<Option<&[f64]>> {
        (**self).action_values(obs)
    }
}
