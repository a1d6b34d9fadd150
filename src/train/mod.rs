//! The learning loop: environment -> observation -> agent -> action, one
//! episode at a time, with the checks of [`crate::env`] on every step.

use crate::env::{checked_reset_with, checked_step_with, Env, ObsCheck, Status, Step};
use crate::error::{Error, Result};
use crate::rng::{run_rngs, Rng};
use rand::RngExt;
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

/// What one episode did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    /// Number of actions taken ("moves").
    pub moves: u32,
    /// Undiscounted return.
    pub ret: f64,
    /// How it ended.
    pub status: Status,
    /// Reward of the last step (e.g. +1 for a goal).
    pub last_reward: f64,
}

/// Reusable observation buffers for [`run_episode`], and the observation
/// check compiled from the environment's spec.
#[derive(Debug, Default, Clone)]
pub struct Buffers {
    obs: Vec<f64>,
    next: Vec<f64>,
    check: ObsCheck,
}

/// Reset `env` into `buf.obs`, checked against its spec.
fn reset_into<E: Env + ?Sized>(env: &mut E, env_rng: &mut Rng, buf: &mut Buffers) -> Result<()> {
    buf.check.prepare(env.spec());
    checked_reset_with(env, env_rng, &mut buf.obs, &buf.check)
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
    let mut moves = 0u32;
    let mut ret = 0.0;
    loop {
        let step = checked_step_with(env, action, env_rng, &mut buf.next, moves as usize, &buf.check)?;
        moves += 1;
        ret += step.reward;
        let next_action = agent.observe(&buf.obs, action, step, &buf.next, agent_rng);
        if step.status.is_done() {
            agent.end_episode(agent_rng)?;
            return Ok(EpisodeStats {
                moves,
                ret,
                status: step.status,
                last_reward: step.reward,
            });
        }
        std::mem::swap(&mut buf.obs, &mut buf.next);
        action = next_action;
    }
}

/// Run one episode of the agent's greedy policy without learning. Stops at
/// `max_steps` if the environment has not ended it by then.
pub fn run_greedy_episode<E: Env + ?Sized, A: Agent + ?Sized>(
    env: &mut E,
    agent: &A,
    env_rng: &mut Rng,
    buf: &mut Buffers,
    max_steps: u32,
) -> Result<EpisodeStats> {
    frozen_episode(env, agent, None, env_rng, buf, max_steps)
}

/// Run one episode of the agent's frozen epsilon-greedy policy: with
/// probability `epsilon` a uniformly random action (drawn from `act_rng`),
/// else the greedy one; nothing is learned. A small `epsilon` measures how a
/// policy does when it cannot stay in a deterministic loop: a memoryless
/// greedy policy on a deterministic task that revisits a state repeats
/// itself until the episode is cut. `epsilon = 0` is [`run_greedy_episode`]
/// (no draws are made).
pub fn run_frozen_episode<E: Env + ?Sized, A: Agent + ?Sized>(
    env: &mut E,
    agent: &A,
    epsilon: f64,
    env_rng: &mut Rng,
    act_rng: &mut Rng,
    buf: &mut Buffers,
    max_steps: u32,
) -> Result<EpisodeStats> {
    if !(0.0..=1.0).contains(&epsilon) {
        return Err(Error::param("epsilon", epsilon, "must be in [0, 1]"));
    }
    frozen_episode(env, agent, Some((epsilon, act_rng)), env_rng, buf, max_steps)
}

fn frozen_episode<E: Env + ?Sized, A: Agent + ?Sized>(
    env: &mut E,
    agent: &A,
    mut explore: Option<(f64, &mut Rng)>,
    env_rng: &mut Rng,
    buf: &mut Buffers,
    max_steps: u32,
) -> Result<EpisodeStats> {
    reset_into(env, env_rng, buf)?;
    let n_actions = env.spec().actions.len();
    let mut moves = 0u32;
    let mut ret = 0.0;
    loop {
        let random = match explore.as_mut() {
            Some((eps, rng)) if *eps > 0.0 => (rng.random::<f64>() < *eps).then(|| rng.random_range(0..n_actions)),
            _ => None,
        };
        let action = random.unwrap_or_else(|| agent.greedy_action(&buf.obs));
        let step = checked_step_with(env, action, env_rng, &mut buf.next, moves as usize, &buf.check)?;
        moves += 1;
        ret += step.reward;
        if step.status.is_done() || moves >= max_steps {
            return Ok(EpisodeStats {
                moves,
                ret,
                status: step.status,
                last_reward: step.reward,
            });
        }
        std::mem::swap(&mut buf.obs, &mut buf.next);
    }
}

/// The record of a training run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainLog {
    /// Moves of every episode.
    pub moves: Vec<u32>,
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
    fn with_capacity(episodes: usize, size_every: usize) -> Self {
        let size_every = size_every.max(1);
        TrainLog {
            moves: Vec::with_capacity(episodes),
            returns: Vec::with_capacity(episodes),
            status: Vec::with_capacity(episodes),
            sizes: Vec::with_capacity(episodes / size_every + 1),
            size_every,
        }
    }

    /// Record episode `ep` (`size` is read every `size_every` episodes).
    fn record(&mut self, ep: usize, st: &EpisodeStats, size: impl FnOnce() -> usize) {
        self.moves.push(st.moves);
        self.returns.push(st.ret);
        self.status.push(st.status);
        if (ep + 1) % self.size_every == 0 {
            self.sizes.push(size());
        }
    }

    /// Mean moves over the last `fraction` of the episodes (0.1 = the paper's
    /// last 10,000 of 100,000).
    pub fn mean_moves_last(&self, fraction: f64) -> f64 {
        let n = self.moves.len();
        let k = ((n as f64 * fraction).round() as usize).clamp(1, n.max(1));
        if n == 0 {
            return f64::NAN;
        }
        self.moves[n - k..].iter().map(|&m| m as f64).sum::<f64>() / k as f64
    }

    /// Mean moves per block of `block` episodes (figure 3's curve).
    pub fn moves_curve(&self, block: usize) -> Vec<f64> {
        self.moves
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
    mut progress: impl FnMut(usize, &EpisodeStats, &A) -> bool,
) -> Result<TrainLog> {
    let (mut env_rng, mut agent_rng) = run_rngs(seed);
    let mut buf = Buffers::default();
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

/// One run of [`train_lockstep`] between two of its steps.
struct Lane {
    env_rng: Rng,
    agent_rng: Rng,
    buf: Buffers,
    action: usize,
    step: Step,
    moves: u32,
    ret: f64,
    episode: usize,
    log: TrainLog,
    active: bool,
}

/// [`train_while`] for several independent runs at once in one thread, one
/// step of each in turn (a synchronous vectorised environment, as in
/// Gymnasium's `SyncVectorEnv`, but with one agent per environment). Run
/// `i` trains `agents[i]` on `envs[i]` from `seeds[i]`, and its log and
/// agent come out bit-identical to [`train_while`]'s with the same seed:
/// every run keeps its own environment, agent and random streams, and only
/// the interleaving of runs changes.
///
/// What it buys: after stepping an environment the loop hints the agent
/// ([`Agent::prefetch`]) and steps the other runs' environments before the
/// agent reads its next row, so that the memory loads of several runs
/// overlap. A large table (flat SARSA on the midfielder grid: 144 MB)
/// misses the cache on almost every step; alone, a run waits for each miss
/// in turn.
///
/// `progress(run, episode, stats, agent)` is called after every episode of
/// every run; returning `false` stops that run after the episode (the
/// others go on). All slices must have the same length.
pub fn train_lockstep<E: Env, A: Agent>(
    envs: &mut [E],
    agents: &mut [A],
    episodes: usize,
    seeds: &[u64],
    size_every: usize,
    mut progress: impl FnMut(usize, usize, &EpisodeStats, &A) -> bool,
) -> Result<Vec<TrainLog>> {
    if envs.len() != agents.len() || envs.len() != seeds.len() {
        return Err(crate::error::Error::param(
            "lockstep runs",
            format!(
                "{} environments, {} agents, {} seeds",
                envs.len(),
                agents.len(),
                seeds.len()
            ),
            "give one environment, one agent and one seed per run",
        ));
    }
    let mut lanes: Vec<Lane> = Vec::with_capacity(seeds.len());
    for (i, &seed) in seeds.iter().enumerate() {
        let (env_rng, agent_rng) = run_rngs(seed);
        let mut lane = Lane {
            env_rng,
            agent_rng,
            buf: Buffers::default(),
            action: 0,
            step: Step {
                reward: 0.0,
                status: Status::Running,
            },
            moves: 0,
            ret: 0.0,
            episode: 0,
            log: TrainLog::with_capacity(episodes, size_every),
            active: episodes > 0,
        };
        if lane.active {
            lane.begin(&mut envs[i], &mut agents[i])?;
        }
        lanes.push(lane);
    }
    while lanes.iter().any(|l| l.active) {
        // Step every environment and hint each agent...
        for (i, lane) in lanes.iter_mut().enumerate().filter(|(_, l)| l.active) {
            let (env, agent) = (&mut envs[i], &agents[i]);
            lane.step = checked_step_with(
                env,
                lane.action,
                &mut lane.env_rng,
                &mut lane.buf.next,
                lane.moves as usize,
                &lane.buf.check,
            )?;
            if lane.step.status != Status::Terminated {
                agent.prefetch(&lane.buf.next);
            }
        }
        // ...then let each agent learn and act.
        for (i, lane) in lanes.iter_mut().enumerate().filter(|(_, l)| l.active) {
            let (env, agent) = (&mut envs[i], &mut agents[i]);
            let step = lane.step;
            lane.moves += 1;
            lane.ret += step.reward;
            let next_action = agent.observe(&lane.buf.obs, lane.action, step, &lane.buf.next, &mut lane.agent_rng);
            if !step.status.is_done() {
                std::mem::swap(&mut lane.buf.obs, &mut lane.buf.next);
                lane.action = next_action;
                continue;
            }
            agent.end_episode(&mut lane.agent_rng)?;
            let st = EpisodeStats {
                moves: lane.moves,
                ret: lane.ret,
                status: step.status,
                last_reward: step.reward,
            };
            let ep = lane.episode;
            lane.log.record(ep, &st, || agent.size());
            lane.episode += 1;
            if !progress(i, ep, &st, agent) || lane.episode == episodes {
                lane.active = false;
            } else {
                lane.begin(env, agent)?;
            }
        }
    }
    Ok(lanes.into_iter().map(|l| l.log).collect())
}

impl Lane {
    /// Start an episode: reset the environment, choose the first action.
    fn begin<E: Env, A: Agent>(&mut self, env: &mut E, agent: &mut A) -> Result<()> {
        reset_into(env, &mut self.env_rng, &mut self.buf)?;
        self.action = agent.begin_episode(&self.buf.obs, &mut self.agent_rng);
        self.moves = 0;
        self.ret = 0.0;
        Ok(())
    }
}
