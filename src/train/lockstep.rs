//! Several training runs at once in one thread, one step of each in turn.

use super::{reset_into, Agent, Buffers, EpisodeStats, TrainLog};
use crate::env::{checked_step_with, Env, Status, Step};
use crate::error::Result;
use crate::rng::{run_rngs, Rng};

/// One run of [`train_lockstep`] between two of its steps.
struct Lane {
    env_rng: Rng,
    agent_rng: Rng,
    buf: Buffers,
    action: usize,
    step: Step,
    length: u32,
    ret: f64,
    episode: usize,
    log: TrainLog,
    active: bool,
}

/// [`train_while`](super::train_while) for several independent runs at once in one thread, one
/// step of each in turn (a synchronous vectorised environment, as in
/// Gymnasium's `SyncVectorEnv`, but with one agent per environment). Run
/// `i` trains `agents[i]` on `envs[i]` from `seeds[i]`, and its log and
/// agent come out bit-identical to [`train_while`](super::train_while)'s with the same seed:
/// every run keeps its own environment, agent and random streams, and only
/// the interleaving of runs changes.
///
/// What it buys: after stepping an environment the loop hints the agent
/// ([`Agent::prefetch`]) and steps the other runs' environments before the
/// agent reads its next row, so that the memory loads of several runs
/// overlap. A table far larger than the caches (flat SARSA on a large
/// grid) misses the cache on almost every step; alone, a run waits for each miss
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
            step: Step::running(0.0),
            length: 0,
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
                lane.length as usize,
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
            lane.length += 1;
            lane.ret += step.reward;
            let next_action = agent.observe(&lane.buf.obs, lane.action, step, &lane.buf.next, &mut lane.agent_rng);
            if !step.status.is_done() {
                std::mem::swap(&mut lane.buf.obs, &mut lane.buf.next);
                lane.action = next_action;
                continue;
            }
            agent.end_episode(&mut lane.agent_rng)?;
            let st = EpisodeStats::ended(lane.length, lane.ret, step);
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
        self.length = 0;
        self.ret = 0.0;
        Ok(())
    }
}
