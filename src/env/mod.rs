//! Environment -> observation: the [`Env`] trait a user implements for a new
//! robot, the [`EnvSpec`] that declares its observation features and actions,
//! and the checks applied to whatever an environment returns.
//!
//! Conventions follow Gymnasium: `reset` starts an episode, `step` applies one
//! action and reports the reward and a [`Status`]; `Terminated` means the MDP
//! ended (learners bootstrap with 0), `Truncated` means a time limit cut the
//! episode (learners bootstrap from the last observation). All randomness
//! comes from the explicit [`Rng`] passed in.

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
        // Fast path: one branch-free pass; the messages below are only built
        // for a bad observation. (A loop that checks every step uses the
        // compiled [`ObsCheck`] instead.)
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

/// The per-step observation check of [`EnvSpec::check_observation`],
/// compiled once from a spec into flat bounds: for every feature
/// `lo <= v <= hi` (for a continuous feature the finite range, so that the
/// test also rejects NaN and infinities), and an integer value for a
/// discrete one. [`ObsCheck::passes`] is a branch-free pass; when it fails,
/// [`ObsCheck::check`] asks the spec for the message.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObsCheck {
    lo: Vec<f64>,
    hi: Vec<f64>,
    integral: Vec<bool>,
    /// Some discrete range reaches past `+-2^51`, where the rounding test of
    /// [`ObsCheck::passes`] does not hold: use conversions instead.
    wide: bool,
}

/// `1.5 * 2^52`: for `|v| < 2^51`, `v + ROUND - ROUND` is `v` rounded to an
/// integer (two additions, where a checked float-to-int conversion costs a
/// dozen instructions).
const ROUND: f64 = 6_755_399_441_055_744.0;

impl ObsCheck {
    /// The check of `spec`'s observations.
    pub fn new(spec: &EnvSpec) -> Self {
        let mut c = ObsCheck::default();
        c.extend(spec);
        c
    }

    fn extend(&mut self, spec: &EnvSpec) {
        for f in &spec.features {
            let (lo, hi, integral) = match f.kind {
                FeatureKind::Discrete { min, max } => (min as f64, max as f64, true),
                FeatureKind::Continuous { .. } => (f64::MIN, f64::MAX, false),
            };
            self.wide |= integral && (lo <= -ROUND / 3.0 || hi >= ROUND / 3.0);
            self.lo.push(lo);
            self.hi.push(hi);
            self.integral.push(integral);
        }
    }

    /// Make this the check of `spec` (a no-op when it already is; costs
    /// one pass over the features).
    pub fn prepare(&mut self, spec: &EnvSpec) {
        let same = self.lo.len() == spec.features.len()
            && spec.features.iter().enumerate().all(|(i, f)| match f.kind {
                FeatureKind::Discrete { min, max } => {
                    self.integral[i] && self.lo[i] == min as f64 && self.hi[i] == max as f64
                }
                FeatureKind::Continuous { .. } => !self.integral[i],
            });
        if !same {
            self.lo.clear();
            self.hi.clear();
            self.integral.clear();
            self.wide = false;
            self.extend(spec);
        }
    }

    /// Whether `obs` is a valid observation.
    #[inline]
    pub fn passes(&self, obs: &[f64]) -> bool {
        let mut ok = obs.len() == self.lo.len();
        let values = obs.iter().zip(&self.lo).zip(&self.hi).zip(&self.integral);
        if self.wide {
            for (((&v, &lo), &hi), &int) in values {
                ok &= (v >= lo) & (v <= hi) & (!int | ((v as i64) as f64 == v));
            }
        } else {
            for (((&v, &lo), &hi), &int) in values {
                ok &= (v >= lo) & (v <= hi) & (!int | (v + ROUND - ROUND == v));
            }
        }
        ok
    }

    /// `Ok` for a valid observation, else the spec's error message.
    #[inline]
    pub fn check(&self, spec: &EnvSpec, obs: &[f64]) -> Result<()> {
        if self.passes(obs) {
            Ok(())
        } else {
            spec.check_observation(obs)
        }
    }
}

/// Reset `env` and check the observation it wrote.
pub fn checked_reset<E: Env + ?Sized>(env: &mut E, rng: &mut Rng, obs: &mut Vec<f64>) -> Result<()> {
    obs.clear();
    env.reset(rng, obs);
    env.spec().check_observation(obs)
}

/// [`checked_reset`] with the observation checked by `check`, compiled from
/// `env`'s spec (see [`ObsCheck::prepare`]).
pub fn checked_reset_with<E: Env + ?Sized>(
    env: &mut E,
    rng: &mut Rng,
    obs: &mut Vec<f64>,
    check: &ObsCheck,
) -> Result<()> {
    obs.clear();
    env.reset(rng, obs);
    check.check(env.spec(), obs)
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
    step_then_check(env, action, rng, obs, step_index, |spec, obs| {
        spec.check_observation(obs)
    })
}

/// [`checked_step`] with the observation checked by `check`, compiled from
/// `env`'s spec (the learning loop's per-step path).
pub fn checked_step_with<E: Env + ?Sized>(
    env: &mut E,
    action: usize,
    rng: &mut Rng,
    obs: &mut Vec<f64>,
    step_index: usize,
    check: &ObsCheck,
) -> Result<Step> {
    step_then_check(env, action, rng, obs, step_index, |spec, obs| check.check(spec, obs))
}

#[inline]
fn step_then_check<E: Env + ?Sized>(
    env: &mut E,
    action: usize,
    rng: &mut Rng,
    obs: &mut Vec<f64>,
    step_index: usize,
    check: impl FnOnce(&EnvSpec, &[f64]) -> Result<()>,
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
    check(env.spec(), obs)?;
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
