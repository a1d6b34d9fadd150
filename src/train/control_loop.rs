//! [`ControlLoop`]: learning inside a control loop that is not an [`Env`]
//! (crate::env::Env): the robot's code pushes each observation and reward,
//! the loop returns the action to take. The loop owns its agent (or holds
//! `&mut` to it: `&mut A` is an [`Agent`] too), so a robot's node can keep
//! it as a field.

use super::{Agent, EpisodeStats};
use crate::env::{EnvSpec, ObsCheck, Status, Step};
use crate::error::{Error, Result};
use crate::rng::{run_rngs, Rng};

/// A learning agent driven from outside, one control step at a time:
///
/// ```text
/// let mut s = ControlLoop::new(&mut agent, &spec, seed)?; // or the agent itself
/// loop {                                  // episodes
///     let mut a = s.begin(&robot.observe())?;
///     loop {                              // control steps
///         robot.apply(a);
///         let (r, obs) = (robot.reward(), robot.observe());
///         if robot.done() { s.end(Step::terminated(r), &obs)?; break; }
///         a = s.step(r, &obs)?;
///     }
/// }
/// ```
///
/// Every observation is checked against the spec and every reward must be
/// finite. With the agent's stream of [`run_rngs`]`(seed)`, a control loop fed an
/// environment's outputs learns exactly what [`train`](super::train) learns
/// on that environment with the same seed.
pub struct ControlLoop<A: Agent> {
    agent: A,
    spec: EnvSpec,
    check: ObsCheck,
    rng: Rng,
    obs: Vec<f64>,
    action: usize,
    length: u32,
    ret: f64,
    running: bool,
}

impl<A: Agent> ControlLoop<A> {
    /// A control loop of `agent` (owned, or `&mut` to it), which learns on
    /// `spec`, from `seed`.
    pub fn new(agent: A, spec: &EnvSpec, seed: u64) -> Result<Self> {
        Self::with_rng(agent, spec, run_rngs(seed).1)
    }

    /// A control loop of `agent` that draws its exploration from `rng`
    /// (the agent's stream of a run, continued: [`into_parts`](Self::into_parts)
    /// gives it back).
    pub fn with_rng(agent: A, spec: &EnvSpec, rng: Rng) -> Result<Self> {
        spec.validate()?;
        Ok(ControlLoop {
            agent,
            check: ObsCheck::new(spec),
            spec: spec.clone(),
            rng,
            obs: Vec::with_capacity(spec.n_features()),
            action: 0,
            length: 0,
            ret: 0.0,
            running: false,
        })
    }

    fn checked(&self, obs: &[f64], reward: f64) -> Result<()> {
        self.check.check(&self.spec, obs)?;
        if !(reward.is_finite() && reward.abs() <= crate::env::MAX_REWARD) {
            return Err(Error::BadReward {
                reward,
                step: self.length as usize,
            });
        }
        Ok(())
    }

    /// Start an episode at `obs`: the first action.
    pub fn begin(&mut self, obs: &[f64]) -> Result<usize> {
        if self.running {
            return Err(Error::param(
                "control_loop",
                "begin",
                "an episode is running; close it with end() first",
            ));
        }
        self.checked(obs, 0.0)?;
        self.obs.clear();
        self.obs.extend_from_slice(obs);
        self.action = self.agent.begin_episode(obs, &mut self.rng);
        (self.length, self.ret, self.running) = (0, 0.0, true);
        Ok(self.action)
    }

    /// The last action earned `reward` and led to `next_obs`, and the
    /// episode goes on: learn, and return the next action.
    pub fn step(&mut self, reward: f64, next_obs: &[f64]) -> Result<usize> {
        self.push(Step::running(reward), next_obs)
    }

    /// The last action ended the episode with `last` (terminated, a
    /// success, or truncated by a time limit) at `next_obs`: learn, close
    /// the episode, and return its figures.
    pub fn end(&mut self, last: Step, next_obs: &[f64]) -> Result<EpisodeStats> {
        if last.status == Status::Running {
            return Err(Error::param(
                "control_loop",
                "end(Step::running(..))",
                "end an episode with a terminated, success or truncated step; use step() while it goes on",
            ));
        }
        self.push(last, next_obs)?;
        self.agent.end_episode(&mut self.rng)?;
        self.running = false;
        Ok(EpisodeStats::ended(self.length, self.ret, last))
    }

    fn push(&mut self, step: Step, next_obs: &[f64]) -> Result<usize> {
        if !self.running {
            return Err(Error::param(
                "control_loop",
                "step",
                "no episode is running; call begin(obs) first",
            ));
        }
        self.checked(next_obs, step.reward)?;
        self.length += 1;
        self.ret += step.reward;
        let next = self
            .agent
            .observe(&self.obs, self.action, step, next_obs, &mut self.rng);
        self.obs.clear();
        self.obs.extend_from_slice(next_obs);
        self.action = next;
        Ok(next)
    }

    /// Drop the running episode without closing it, after the robot's
    /// loop failed inside it: what the agent learned from the episode's
    /// transitions stays, no end-of-episode work runs (a U-Tree's
    /// processing phase, the exploration decay), and the next
    /// [`begin`](Self::begin) starts afresh. Does nothing between episodes.
    pub fn abandon(&mut self) {
        self.running = false;
    }

    /// Whether an episode is running (begun and not yet ended or abandoned).
    pub fn is_running(&self) -> bool {
        self.running
    }

    /// The spec the loop checks observations against.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The agent.
    pub fn agent(&self) -> &A {
        &self.agent
    }

    /// The agent, to change it between episodes (a parameter, a loaded
    /// checkpoint). Changing it inside an episode breaks the episode's
    /// learning; [`abandon`](Self::abandon) the episode first.
    pub fn agent_mut(&mut self) -> &mut A {
        &mut self.agent
    }

    /// The agent, the loop closed.
    pub fn into_agent(self) -> A {
        self.agent
    }

    /// The agent and the loop's random stream where it stands, the loop
    /// closed: [`with_rng`](Self::with_rng) of both continues the stream.
    pub fn into_parts(self) -> (A, Rng) {
        (self.agent, self.rng)
    }
}
