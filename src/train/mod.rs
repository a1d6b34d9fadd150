//! The learning loop: environment -> observation -> agent -> action, one
//! episode at a time, with the checks of [`crate::env`] on every step.
//!
//! | file | what |
//! |---|---|
//! | this module | [`Agent`], [`run_episode`], [`train`], [`TrainLog`] |
//! | `lockstep.rs` | [`train_lockstep`]: several runs stepped in turn in one thread |
//! | `trainer.rs` | [`Trainer`]: the loop configured by a builder |
//! | `control_loop.rs` | [`ControlLoop`]: learning in a control loop that is not an [`Env`] |
//! | `eval.rs` | episodes of a [`Policy`](crate::policy::Policy) (no learning), greedy or in an [`ActMode`](crate::policy::ActMode); modes compared |
//! | `experiment.rs` | [`RunConfig`], [`RunResult`], [`Trained`], [`run`], [`run_lockstep`] |

mod config;
mod control_loop;
mod eval;
mod experiment;
mod lockstep;
mod trainer;

pub use config::RunConfig;
pub use control_loop::ControlLoop;
pub use eval::{
    best_mode, evaluate, evaluate_mode, evaluate_modes, run_frozen_episode, run_greedy_episode, run_mode_episode,
    Evaluation, ModeEvaluation,
};
pub use experiment::{run, run_lockstep, RunResult, Trained};
pub use lockstep::train_lockstep;
pub use trainer::Trainer;

use crate::env::{checked_reset_with, checked_step_with, Env, ObsCheck, Status, Step};
use crate::error::{Error, Result};
use crate::rng::{run_rngs, Rng};
use serde::{Deserialize, Serialize};

/// An on-line learner over an [`Env`]'s observations.
///
/// The loop calls `begin_episode` once, then `observe` after every step with
/// the transition `(obs, action, step, next_obs)`; `observe` learns from it
/// and returns the action for `next_obs` (ignored when the step ended the
/// episode). `end_episode` runs after the last step (processing phase of a
/// U-Tree, exploration decay).
pub trait Agent {
    /// Choose the first action of an episode.
    fn begin_episode(&mut self, obs: &[f64], rng: &mut Rng) -> usize;
    /// Learn from one transition and choose the next action.
    fn observe(&mut self, obs: &[f64], action: usize, step: Step, next_obs: &[f64], rng: &mut Rng) -> usize;
    /// Close an episode.
    fn end_episode(&mut self, rng: &mut Rng) -> Result<()>;
    /// The greedy action for `obs` (no exploration, no learning).
    fn greedy_action(&self, obs: &[f64]) -> usize;
    /// Size of the learned abstraction: leaves of a tree, visited states of a table.
    fn size(&self) -> usize;
    /// Current exploration rate.
    fn epsilon(&self) -> f64;
    /// A hint that `observe` will soon be called with `next_obs`: the agent
    /// may start loading what it will read for it (a table row, a leaf)
    /// into the cache. Never changes what the agent learns or does; the
    /// default does nothing. Used by [`train_lockstep`], which steps other
    /// runs while the loads are under way.
    fn prefetch(&self, _next_obs: &[f64]) {}
}

/// A learner borrowed mutably learns as the learner does (a
/// [`ControlLoop`] of `&mut agent`).
impl<A: Agent + ?Sized> Agent for &mut A {
    fn begin_episode(&mut self, obs: &[f64], rng: &mut Rng) -> usize {
        (**self).begin_episode(obs, rng)
    }
    fn observe(&mut self, obs: &[f64], action: usize, step: Step, next_obs: &[f64], rng: &mut Rng) -> usize {
        (**self).observe(obs, action, step, next_obs, rng)
    }
    fn end_episode(&mut self, rng: &mut Rng) -> Result<()> {
        (**self).end_episode(rng)
    }
    fn greedy_action(&self, obs: &[f64]) -> usize {
        (**self).greedy_action(obs)
    }
    fn size(&self) -> usize {
        (**self).size()
    }
    fn epsilon(&self) -> f64 {
        (**self).epsilon()
    }
    fn prefetch(&self, next_obs: &[f64]) {
        (**self).prefetch(next_obs)
    }
}

/// What one episode did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    /// Number of actions taken (the episode's length).
    pub length: u32,
    /// Undiscounted return.
    pub ret: f64,
    /// How it ended.
    pub status: Status,
    /// Reward of the last step.
    pub last_reward: f64,
    /// Whether the last step reached the task's goal ([`Step::success`]).
    pub success: bool,
}

impl EpisodeStats {
    /// The stats of an episode of `length` steps and return `ret` whose
    /// last step was `last`.
    pub fn ended(length: u32, ret: f64, last: Step) -> Self {
        EpisodeStats {
            length,
            ret,
            status: last.status,
            last_reward: last.reward,
            success: last.success,
        }
    }
}

/// The step guard of a learning episode: an episode that runs this many
/// steps without ending is an error (an env that never ends would hang the
/// loop). Wrap such an env in [`TimeLimit`](crate::env::TimeLimit), or set
/// another guard with [`Buffers::max_episode_steps`] or
/// [`Trainer::max_episode_steps`].
pub const MAX_EPISODE_STEPS: u32 = 10_000_000;

/// The most episodes one run may ask for: the training log keeps 14 bytes
/// per episode (a billion episodes take 14 GB).
pub const MAX_EPISODES: usize = 1_000_000_000;

/// Reusable observation buffers for [`run_episode`], the observation check
/// compiled from the environment's spec, and the step guard.
#[derive(Debug, Default, Clone)]
pub struct Buffers {
    pub(crate) obs: Vec<f64>,
    pub(crate) next: Vec<f64>,
    pub(crate) check: ObsCheck,
    max_steps: Option<u32>,
    strict: bool,
}

impl Buffers {
    /// Buffers whose episodes fail after `n` steps without an end
    /// (default [`MAX_EPISODE_STEPS`]).
    pub fn max_episode_steps(mut self, n: u32) -> Self {
        self.max_steps = Some(n);
        self
    }

    /// Refuse a continuous observation outside its feature's declared
    /// bounds ([`EnvSpec::check_within_bounds`](crate::env::EnvSpec::check_within_bounds));
    /// by default the bounds are nominal and such a value is valid.
    pub fn strict_bounds(mut self) -> Self {
        self.strict = true;
        self
    }
}

/// Reset `env` into `buf.obs`, checked against its spec.
pub(crate) fn reset_into<E: Env + ?Sized>(env: &mut E, env_rng: &mut Rng, buf: &mut Buffers) -> Result<()> {
    buf.check.prepare(env.spec());
    checked_reset_with(env, env_rng, &mut buf.obs, &buf.check)?;
    if buf.strict {
        env.spec().check_within_bounds(&buf.obs)?;
    }
    Ok(())
}

/// Run one learning episode of `agent` on `env`.
pub fn run_episode<E: Env + ?Sized, A: Agent + ?Sized>(
    env: &mut E,
    agent: &mut A,
    env_rng: &mut Rng,
    agent_rng: &mut Rng,
    buf: &mut Buffers,
) -> Result<EpisodeStats> {
    reset_into(env, env_rng, buf)?;
    let mut action = agent.begin_episode(&buf.obs, agent_rng);
    let mut length = 0u32;
    let mut ret = 0.0;
    loop {
        let step = checked_step_with(env, action, env_rng, &mut buf.next, length as usize, &buf.check)?;
        if buf.strict {
            env.spec().check_within_bounds(&buf.next)?;
        }
        length += 1;
        ret += step.reward;
        let next_action = agent.observe(&buf.obs, action, step, &buf.next, agent_rng);
        if step.status.is_done() {
            agent.end_episode(agent_rng)?;
            return Ok(EpisodeStats::ended(length, ret, step));
        }
        let limit = buf.max_steps.unwrap_or(MAX_EPISODE_STEPS);
        if length >= limit {
            return Err(Error::param(
                "max_episode_steps",
                limit,
                format!(
                    "`{}` ran an episode {limit} steps without ending it; end episodes in Env::step, \
                     wrap the env in TimeLimit, or raise the guard (Trainer::max_episode_steps)",
                    env.spec().name
                ),
            ));
        }
        std::mem::swap(&mut buf.obs, &mut buf.next);
        action = next_action;
    }
}

/// The record of a training run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainLog {
    /// Length (actions taken) of every episode.
    #[serde(alias = "moves")]
    pub lengths: Vec<u32>,
    /// Whether every episode ended in a success ([`Step::success`]).
    #[serde(default)]
    pub successes: Vec<bool>,
    /// Return of every episode.
    pub returns: Vec<f64>,
    /// Status of every episode.
    pub status: Vec<Status>,
    /// Agent size (leaves / states) after every `size_every` episodes.
    pub sizes: Vec<usize>,
    /// Interval of `sizes`.
    pub size_every: usize,
}

impl TrainLog {
    /// An empty log with room for `episodes` episodes, sizes every
    /// `size_every` (at least 1).
    pub(crate) fn with_capacity(episodes: usize, size_every: usize) -> Self {
        let size_every = size_every.max(1);
        // Reserve up front no more than a million episodes: the vectors
        // grow past that as the episodes come.
        let n = episodes.min(1 << 20);
        TrainLog {
            lengths: Vec::with_capacity(n),
            successes: Vec::with_capacity(n),
            returns: Vec::with_capacity(n),
            status: Vec::with_capacity(n),
            sizes: Vec::with_capacity(n / size_every + 1),
            size_every,
        }
    }

    /// Record episode `ep` (`size` is read every `size_every` episodes).
    pub(crate) fn record(&mut self, ep: usize, st: &EpisodeStats, size: impl FnOnce() -> usize) {
        self.lengths.push(st.length);
        self.successes.push(st.success);
        self.returns.push(st.ret);
        self.status.push(st.status);
        if (ep + 1) % self.size_every == 0 {
            self.sizes.push(size());
        }
    }

    /// The number of episodes in the last `fraction` of `n` (at least 1).
    fn last_k(n: usize, fraction: f64) -> usize {
        ((n as f64 * fraction).round() as usize).clamp(1, n.max(1))
    }

    /// Mean episode length over the last `fraction` of the episodes (0.1 =
    /// the paper's last 10,000 of 100,000).
    pub fn mean_length_last(&self, fraction: f64) -> f64 {
        let n = self.lengths.len();
        let k = Self::last_k(n, fraction);
        if n == 0 {
            return f64::NAN;
        }
        self.lengths[n - k..].iter().map(|&m| m as f64).sum::<f64>() / k as f64
    }

    /// Mean undiscounted return over the last `fraction` of the episodes.
    pub fn mean_return_last(&self, fraction: f64) -> f64 {
        let n = self.returns.len();
        let k = Self::last_k(n, fraction);
        if n == 0 {
            return f64::NAN;
        }
        self.returns[n - k..].iter().sum::<f64>() / k as f64
    }

    /// Fraction of the last `fraction` of the episodes that ended in a
    /// success.
    pub fn success_rate_last(&self, fraction: f64) -> f64 {
        let n = self.successes.len();
        let k = Self::last_k(n, fraction);
        if n == 0 {
            return f64::NAN;
        }
        self.successes[n - k..].iter().filter(|&&s| s).count() as f64 / k as f64
    }

    /// Mean episode length per block of `block` episodes (figure 3's curve).
    pub fn length_curve(&self, block: usize) -> Vec<f64> {
        self.lengths
            .chunks(block)
            .map(|c| c.iter().map(|&m| m as f64).sum::<f64>() / c.len() as f64)
            .collect()
    }
}

/// Train `agent` on `env` for `episodes` episodes from `seed`. `progress` is
/// called after every episode with the episode index and its stats.
pub fn train<E: Env + ?Sized, A: Agent + ?Sized>(
    env: &mut E,
    agent: &mut A,
    episodes: usize,
    seed: u64,
    size_every: usize,
    mut progress: impl FnMut(usize, &EpisodeStats, &A),
) -> Result<TrainLog> {
    train_while(env, agent, episodes, seed, size_every, |e, s, a| {
        progress(e, s, a);
        true
    })
}

/// [`train`] that stops early, after the episode for which `progress`
/// returns `false` (the log then holds the episodes run so far).
pub fn train_while<E: Env + ?Sized, A: Agent + ?Sized>(
    env: &mut E,
    agent: &mut A,
    episodes: usize,
    seed: u64,
    size_every: usize,
    progress: impl FnMut(usize, &EpisodeStats, &A) -> bool,
) -> Result<TrainLog> {
    train_with(env, agent, episodes, seed, size_every, Buffers::default(), progress)
}

/// [`train_while`] with given buffers (their step guard).
pub(crate) fn train_with<E: Env + ?Sized, A: Agent + ?Sized>(
    env: &mut E,
    agent: &mut A,
    episodes: usize,
    seed: u64,
    size_every: usize,
    mut buf: Buffers,
    mut progress: impl FnMut(usize, &EpisodeStats, &A) -> bool,
) -> Result<TrainLog> {
    if episodes > MAX_EPISODES {
        return Err(Error::param(
            "episodes",
            episodes,
            format!("at most {MAX_EPISODES} per run (the training log keeps 14 bytes per episode)"),
        ));
    }
    let (mut env_rng, mut agent_rng) = run_rngs(seed);
    let mut log = TrainLog::with_capacity(episodes, size_every);
    for ep in 0..episodes {
        let st = run_episode(env, agent, &mut env_rng, &mut agent_rng, &mut buf)?;
        log.record(ep, &st, || agent.size());
        if !progress(ep, &st, agent) {
            break;
        }
    }
    Ok(log)
}
