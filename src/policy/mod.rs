//! Acting apart from learning: the [`Policy`] trait, the frozen policies a
//! learner gives ([`FrozenTree`] from a U-Tree, [`FrozenTable`] from flat
//! SARSA), how they act ([`ActMode`]: greedy, or seeded softmax or
//! epsilon-soft draws), their self-describing saved format, and the tree as
//! standalone Rust or C source.
//!
//! An [`Agent`] learns; a [`Policy`] only acts. Freeze a
//! learner when training is done, save the frozen policy, and load it on
//! the robot against the robot's own [`EnvSpec`]: loading checks that the
//! features and actions are the ones the policy was learned on.
//!
//! | file | what |
//! |---|---|
//! | this module | [`Policy`], [`Greedy`], [`Frozen`] |
//! | `mode.rs` | [`ActMode`]: greedy, softmax, epsilon-soft; the draws behind each |
//! | `tree.rs` | [`FrozenTree`]: splits, each leaf's Q-values and greedy action, no samples |
//! | `compact.rs` | merging sibling leaves of one greedy action when a tree is frozen |
//! | `table.rs` | [`FrozenTable`]: the visited cells of a flat table |
//! | `file.rs` | [`Header`], [`FileKind`]: the saved format, [`spec_difference`] |
//! | `binary.rs` | the binary form of a file (MessagePack and zstd), for checkpoints |
//! | `load.rs` | [`Frozen::from_any_json`]: the policy of a file of any kind |
//! | `codegen/` | [`to_rust`], [`to_c`]: a frozen tree as dependency-free functions, greedy and in its mode |

pub mod binary;
mod codegen;
mod compact;
mod file;
mod load;
mod mode;
mod table;
mod tree;

pub use codegen::{table_to_c, table_to_rust, to_c, to_rust};
pub(crate) use file::{check_fits, read_body, split as file_split, write as file_write};
pub use file::{peek, spec_difference, FileKind, Header, FORMAT, OLDEST_FORMAT};
pub use mode::{exp_nonpositive, softmax_action, uniform_action, ActMode, EXP_CUTOFF};
pub use table::FrozenTable;
pub use tree::FrozenTree;

use crate::env::EnvSpec;
use crate::error::{Error, Result};
use crate::rng::{Rng, RngExt};
use crate::train::Agent;

/// Something that acts: an observation in, an action out. No learning;
/// [`act`](Self::act) is deterministic, and the random modes
/// ([`act_with`](Self::act_with)) draw from a generator the caller passes.
pub trait Policy {
    /// The features and actions the policy acts on.
    fn spec(&self) -> &EnvSpec;
    /// The action (an index into `spec().actions`) for `obs`; an error when
    /// `obs` does not fit the spec (length, a non-finite value, a discrete
    /// value outside its range). Where the learner never was (an unvisited
    /// table cell, whose values are 0) or where every action has the same
    /// value, this is action 0, the tie rule's: [`act_checked`](Self::act_checked)
    /// tells those cases apart. A continuous value outside the feature's
    /// nominal bounds is valid (a table puts it in the end bin, a tree
    /// follows its thresholds); [`Strict`] refuses it.
    fn act(&self, obs: &[f64]) -> Result<usize>;
    /// The action values behind [`act`](Self::act) for `obs`, one per
    /// action, where the policy has them (`None` for a policy without
    /// values: the default).
    fn action_values(&self, _obs: &[f64]) -> Result<Option<&[f64]>> {
        Ok(None)
    }

    /// How many learning steps the part of the policy that answers `obs`
    /// rests on (a tree's leaf: its visits), where the policy counts them
    /// (`None`, the default, where it does not: a flat table knows only
    /// whether a cell was visited, see [`FrozenTable::visited`]).
    fn visits_at(&self, _obs: &[f64]) -> Result<Option<u64>> {
        Ok(None)
    }

    /// [`act`](Self::act), saying what the action rests on ([`Support`]):
    /// learned values, no experience at all there (an unvisited table cell
    /// or a leaf never visited, whose action is the tie rule's or the
    /// values it started with), or values that tie on every action (the
    /// action is then 0, the tie rule's). The default reads
    /// [`visits_at`](Self::visits_at) and [`action_values`](Self::action_values).
    fn act_checked(&self, obs: &[f64]) -> Result<Decision> {
        let action = self.act(obs)?;
        let support = match (self.visits_at(obs)?, self.action_values(obs)?) {
            (Some(0), _) => Support::NoVisits,
            (_, Some(q)) if q.iter().all(|&v| v == q[0]) => Support::Tie,
            (visits, _) => Support::Learned { visits },
        };
        Ok(Decision { action, support })
    }

    /// The action of `mode` for `obs` given two uniform draws `u1`, `u2` in
    /// `[0, 1)`: a deterministic function of them, which exported code
    /// reproduces. Greedy ignores the draws; softmax
    /// ([`softmax_action`]) reads `u1` and needs the action values (an
    /// error for a policy without them); epsilon-soft explores when `u1 <
    /// epsilon`, taking [`uniform_action`] of `u2`. Errors: a bad mode, a
    /// draw outside `[0, 1)`, an observation that does not fit.
    fn act_with_uniforms(&self, obs: &[f64], mode: ActMode, u1: f64, u2: f64) -> Result<usize> {
        mode.validate()?;
        mode::check_uniform("u1", u1)?;
        mode::check_uniform("u2", u2)?;
        let n = self.spec().n_actions();
        match mode {
            ActMode::Greedy => self.act(obs),
            ActMode::Softmax { tau } => {
                let q = self.action_values(obs)?.ok_or_else(|| {
                    Error::param(
                        "mode",
                        mode,
                        "this policy has no action values to take a softmax of; use `greedy` or `epsilon-soft`",
                    )
                })?;
                Ok(softmax_action(q, tau, u1))
            }
            ActMode::EpsilonSoft { epsilon } if u1 < epsilon => {
                self.spec().check_observation(obs)?;
                Ok(uniform_action(n, u2))
            }
            ActMode::EpsilonSoft { .. } => self.act(obs),
        }
    }

    /// The action of `mode` for `obs`, the draws taken from `rng`: none for
    /// greedy (it is [`act`](Self::act)), two uniforms `u1` then `u2` for
    /// the other modes, passed to [`act_with_uniforms`](Self::act_with_uniforms).
    fn act_with(&self, obs: &[f64], mode: ActMode, rng: &mut Rng) -> Result<usize> {
        if mode == ActMode::Greedy {
            return self.act(obs);
        }
        let u1: f64 = rng.random();
        let u2: f64 = rng.random();
        self.act_with_uniforms(obs, mode, u1, u2)
    }
}

/// An action and what it rests on ([`Policy::act_checked`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Decision {
    /// The action, as [`Policy::act`] returns it.
    pub action: usize,
    /// What it rests on.
    pub support: Support,
}

/// What an action rests on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Support {
    /// Values the learner estimated where it was: `visits` learning steps
    /// where the policy counts them.
    Learned {
        /// Steps of experience behind the values, where counted.
        visits: Option<u64>,
    },
    /// The learner never was there: an unvisited cell of a flat table
    /// (values 0, action 0) or a leaf with no visits (the values it was
    /// given when it was split off). The action is a default, not a
    /// decision.
    NoVisits,
    /// Every action has the same value: the action is 0 by the tie rule
    /// (ties go to the lowest index).
    Tie,
}

/// A policy that refuses continuous observations outside their features'
/// declared bounds ([`EnvSpec::check_within_bounds`]) and otherwise acts as
/// `P`: for a robot whose sensors must stay inside what the policy was
/// learned on. Without it the bounds are nominal.
#[derive(Debug, Clone)]
pub struct Strict<P>(pub P);

impl<P: Policy> Policy for Strict<P> {
    fn spec(&self) -> &EnvSpec {
        self.0.spec()
    }
    fn act(&self, obs: &[f64]) -> Result<usize> {
        self.0.spec().check_within_bounds(obs)?;
        self.0.act(obs)
    }
    fn action_values(&self, obs: &[f64]) -> Result<Option<&[f64]>> {
        self.0.spec().check_within_bounds(obs)?;
        self.0.action_values(obs)
    }
    fn visits_at(&self, obs: &[f64]) -> Result<Option<u64>> {
        self.0.spec().check_within_bounds(obs)?;
        self.0.visits_at(obs)
    }
    fn act_checked(&self, obs: &[f64]) -> Result<Decision> {
        self.0.spec().check_within_bounds(obs)?;
        self.0.act_checked(obs)
    }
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
    /// The mode the policy recommends acting in ([`FrozenTree::mode`],
    /// [`FrozenTable::mode`]).
    pub fn mode(&self) -> ActMode {
        match self {
            Frozen::Tree(t) => t.mode(),
            Frozen::Table(t) => t.mode(),
        }
    }
    /// The same policy recommending `mode` (checked).
    pub fn with_mode(self, mode: ActMode) -> Result<Self> {
        Ok(match self {
            Frozen::Tree(t) => Frozen::Tree(t.with_mode(mode)?),
            Frozen::Table(t) => Frozen::Table(t.with_mode(mode)?),
        })
    }
    /// The action for `obs` in the recommended [`mode`](Self::mode), the
    /// draws taken from `rng` ([`Policy::act_with`]).
    pub fn act_in_mode(&self, obs: &[f64], rng: &mut Rng) -> Result<usize> {
        self.act_with(obs, self.mode(), rng)
    }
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
    fn visits_at(&self, obs: &[f64]) -> Result<Option<u64>> {
        self.policy().visits_at(obs)
    }
    fn act_checked(&self, obs: &[f64]) -> Result<Decision> {
        self.policy().act_checked(obs)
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
    fn visits_at(&self, obs: &[f64]) -> Result<Option<u64>> {
        (**self).visits_at(obs)
    }
    fn act_checked(&self, obs: &[f64]) -> Result<Decision> {
        (**self).act_checked(obs)
    }
}
