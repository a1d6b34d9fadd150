//! Environment -> observation: the [`Env`] trait a user implements for a new
//! robot, the [`EnvSpec`] that declares its observation features and actions,
//! and the checks applied to whatever an environment returns.
//!
//! Conventions follow Gymnasium: `reset` starts an episode, `step` applies one
//! action and reports the reward and a [`Status`]; `Terminated` means the MDP
//! ended (learners bootstrap with 0), `Truncated` means a time limit cut the
//! episode (learners bootstrap from the last observation). All randomness
//! comes from the explicit [`Rng`](crate::Rng) passed in.

use crate::error::{Error, Result};
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// The kind of one observation feature.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum FeatureKind {
    /// Integer values in `min..=max` (stored as `f64`). Tree thresholds on a
    /// discrete feature are `v + 0.5`.
    Discrete {
        /// Smallest value.
        min: i64,
        /// Largest value (inclusive).
        max: i64,
    },
    /// Real values, nominally in `[low, high]` (units are the environment's;
    /// the bounds are used for binning by flat learners and for plots, and
    /// values outside them are accepted as long as they are finite).
    Continuous {
        /// Nominal lower bound.
        low: f64,
        /// Nominal upper bound.
        high: f64,
    },
}

/// One named observation feature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Feature {
    /// Name, used in tree exports (e.g. `ball_x`).
    pub name: String,
    /// Kind and range.
    pub kind: FeatureKind,
    /// Unit for exports (e.g. `m`, `rad`, `cell`); empty when unitless.
    pub unit: String,
}

impl Feature {
    /// A discrete feature with values `min..=max`.
    pub fn discrete(name: impl Into<String>, min: i64, max: i64) -> Self {
        Feature {
            name: name.into(),
            kind: FeatureKind::Discrete { min, max },
            unit: String::new(),
        }
    }

    /// A continuous feature with nominal bounds `[low, high]`.
    pub fn continuous(name: impl Into<String>, low: f64, high: f64) -> Self {
        Feature {
            name: name.into(),
            kind: FeatureKind::Continuous { low, high },
            unit: String::new(),
        }
    }

    /// Set the unit shown in exports.
    pub fn with_unit(mut self, unit: impl Into<String>) -> Self {
        self.unit = unit.into();
        self
    }

    /// Number of distinct values of a discrete feature, `None` for continuous.
    pub fn cardinality(&self) -> Option<u64> {
        match self.kind {
            FeatureKind::Discrete { min, max } => Some((max - min + 1) as u64),
            FeatureKind::Continuous { .. } => None,
        }
    }

    /// Whether the feature is discrete.
    pub fn is_discrete(&self) -> bool {
        matches!(self.kind, FeatureKind::Discrete { .. })
    }
}

/// What an environment observes and what it can do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvSpec {
    /// Environment name, for reports.
    pub name: String,
    /// Observation features, in observation order.
    pub features: Vec<Feature>,
    /// Action names; action `i` is `actions[i]`.
    pub actions: Vec<String>,
}

impl EnvSpec {
    /// Number of observation features.
    pub fn n_features(&self) -> usize {
        self.features.len()
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.actions.len()
    }

    /// Check that the spec is usable: at least one feature and one action,
    /// non-empty ranges, finite bounds, unique feature names.
    pub fn validate(&self) -> Result<()> {
        if self.features.is_empty() {
            return Err(Error::InvalidSpec(format!(
                "`{}` declares no observation features; add at least one Feature to EnvSpec::features",
                self.name
            )));
        }
        if self.actions.is_empty() || self.actions.len() > u16::MAX as usize {
            return Err(Error::InvalidSpec(format!(
                "`{}` declares {} actions; U-Tree needs between 1 and {} discrete actions",
                self.name,
                self.actions.len(),
                u16::MAX
            )));
        }
        for (i, f) in self.features.iter().enumerate() {
            match f.kind {
                FeatureKind::Discrete { min, max } if min > max => {
                    return Err(Error::InvalidSpec(format!(
                        "feature {i} `{}` has an empty range {min}..={max}; use min <= max",
                        f.name
                    )))
                }
                FeatureKind::Continuous { low, high } if !(low.is_finite() && high.is_finite() && low < high) => {
                    return Err(Error::InvalidSpec(format!(
                        "feature {i} `{}` has bounds [{low}, {high}]; use finite bounds with low < high",
                        f.name
                    )))
                }
                _ => {}
            }
            if self.features[..i].iter().any(|g| g.name == f.name) {
                return Err(Error::InvalidSpec(format!(
                    "feature name `{}` is used twice; feature names must be unique",
                    f.name
                )));
            }
        }
        Ok(())
    }

    /// Index of the feature called `name`.
    pub fn feature_index(&self, name: &str) -> Option<usize> {
        self.features.iter().position(|f| f.name == name)
    }

    /// Check one observation against the spec: its length, finiteness, and
    /// for discrete features an integer value inside the declared range.
    pub fn check_observation(&self, obs: &[f64]) -> Result<()> {
        // Fast path (runs on every step): one branch-free pass; the messages
        // below are only built for a bad observation.
        let mut ok = obs.len() == self.features.len();
        for (&v, f) in obs.iter().zip(&self.features) {
            ok &= match f.kind {
                FeatureKind::Discrete { min, max } => v >= min as f64 && v <= max as f64 && (v as i64) as f64 == v,
                _ => v.is_finite(),
            };
        }
        if ok {
            return Ok(());
        }
        if obs.len() != self.features.len() {
            return Err(Error::BadObservation(format!(
                "`{}` wrote {} values but its spec declares {} features; write exactly one value per feature",
                self.name,
                obs.len(),
                self.features.len()
            )));
        }
        for (i, (&v, f)) in obs.iter().zip(&self.features).enumerate() {
            if !v.is_finite() {
                return Err(Error::BadObservation(format!(
                    "feature {i} `{}` is {v}; observations must be finite",
                    f.name
                )));
            }
            if let FeatureKind::Discrete { min, max } = f.kind {
                // `v as i64` is a plain conversion instruction (`fract` calls libm).
                if v < min as f64 || v > max as f64 || (v as i64) as f64 != v {
                    return Err(Error::BadObservation(format!(
                        "discrete feature {i} `{}` is {v}; it must be an integer in {min}..={max} (fix the value, or widen the range in the spec)",
                        f.name
                    )));
                }
            }
        }
        Ok(())
    }
}

/// How an episode stands after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Status {
    /// The episode goes on.
    Running,
    /// The MDP reached a terminal state: bootstrap with 0.
    Terminated,
    /// A time limit ended the episode: bootstrap from the last observation.
    Truncated,
}

impl Status {
    /// Whether the episode is over (terminated or truncated).
    pub fn is_done(self) -> bool {
        self != Status::Running
    }
}

/// The outcome of one [`Env::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Reward of the transition.
    pub reward: f64,
    /// Episode status after the transition.
    pub status: Status,
}

impl Step {
    /// A step after which the episode goes on.
    pub fn running(reward: f64) -> Self {
        Step {
            reward,
            status: Status::Running,
        }
    }
    /// A step into a terminal state (bootstrap with 0).
    pub fn terminated(reward: f64) -> Self {
        Step {
            reward,
            status: Status::Terminated,
        }
    }
    /// A step cut by a time limit (bootstrap from the last observation).
    pub fn truncated(reward: f64) -> Self {
        Step {
            reward,
            status: Status::Truncated,
        }
    }
}

/// An environment a U-Tree or a flat learner can learn on.
///
/// Implementations write the observation into `obs`, which the caller has
/// cleared; pushing exactly `spec().n_features()` values keeps the buffer's
/// capacity, so the hot loop allocates nothing.
pub trait Env {
    /// Observation features and actions. Must not change between calls.
    fn spec(&self) -> &EnvSpec;

    /// Start a new episode, drawing the start state from `rng`, and write
    /// the first observation.
    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>);

    /// Apply `action` (an index into `spec().actions`), draw any
    /// environment randomness from `rng`, write the next observation.
    fn step(&mut self, action: usize, rng: &mut Rng, obs: &mut Vec<f64>) -> Step;
}

impl<E: Env + ?Sized> Env for Box<E> {
    fn spec(&self) -> &EnvSpec {
        (**self).spec()
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        (**self).reset(rng, obs)
    }
    fn step(&mut self, action: usize, rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        (**self).step(action, rng, obs)
    }
}

/// Reset `env` and check the observation it wrote.
pub fn checked_reset<E: Env + ?Sized>(env: &mut E, rng: &mut Rng, obs: &mut Vec<f64>) -> Result<()> {
    obs.clear();
    env.reset(rng, obs);
    env.spec().check_observation(obs)
}

/// Step `env` with a checked action, and check the observation and reward it
/// returned. `step_index` is only used in error messages.
pub fn checked_step<E: Env + ?Sized>(
    env: &mut E,
    action: usize,
    rng: &mut Rng,
    obs: &mut Vec<f64>,
    step_index: usize,
) -> Result<Step> {
    let n_actions = env.spec().n_actions();
    if action >= n_actions {
        return Err(Error::BadAction { action, n_actions });
    }
    obs.clear();
    let step = env.step(action, rng, obs);
    if !step.reward.is_finite() {
        return Err(Error::BadReward {
            reward: step.reward,
            step: step_index,
        });
    }
    env.spec().check_observation(obs)?;
    Ok(step)
}

/// A wrapper that truncates episodes after `max_steps` steps (Gymnasium's
/// `TimeLimit`). An episode that terminates on its last allowed step stays
/// `Terminated`.
#[derive(Debug, Clone)]
pub struct TimeLimit<E> {
    /// The wrapped environment.
    pub env: E,
    /// Maximum number of steps per episode.
    pub max_steps: usize,
    steps: usize,
}

impl<E: Env> TimeLimit<E> {
    /// Wrap `env` with a limit of `max_steps` steps per episode.
    pub fn new(env: E, max_steps: usize) -> Self {
        TimeLimit {
            env,
            max_steps,
            steps: 0,
        }
    }
}

impl<E: Env> Env for TimeLimit<E> {
    fn spec(&self) -> &EnvSpec {
        self.env.spec()
    }
    fn reset(&mut self, rng: &mut Rng, obs: &mut Vec<f64>) {
        self.steps = 0;
        self.env.reset(rng, obs)
    }
    fn step(&mut self, action: usize, rng: &mut Rng, obs: &mut Vec<f64>) -> Step {
        let mut s = self.env.step(action, rng, obs);
        self.steps += 1;
        if s.status == Status::Running && self.steps >= self.max_steps {
            s.status = Status::Truncated;
        }
        s
    }
}
