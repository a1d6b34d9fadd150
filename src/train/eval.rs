//! Episodes of a [`Policy`] without learning: greedy, or with a random
//! action at a given rate. Pass a frozen policy ([`UTree::freeze`](crate::learn::UTree::freeze),
//! [`Sarsa::freeze`](crate::learn::Sarsa::freeze)), or a learner's
//! [`Greedy`](crate::policy::Greedy) view.

use super::{reset_into, Buffers, EpisodeStats};
use crate::env::{checked_step_with, Env};
use crate::error::{Error, Result};
use crate::policy::Policy;
use crate::rng::{Rng, RngExt};

/// Run one episode of the policy's own actions. Stops at
/// `max_steps` if the environment has not ended it by then.
pub fn run_greedy_episode<E: Env + ?Sized, P: Policy + ?Sized>(
    env: &mut E,
    policy: &P,
    env_rng: &mut Rng,
    buf: &mut Buffers,
    max_steps: u32,
) -> Result<EpisodeStats> {
    frozen_episode(env, policy, None, env_rng, buf, max_steps)
}

/// Run one episode of the policy with random actions: with probability
/// `epsilon` a uniformly random action (drawn from `act_rng`), else the
/// policy's own. A small `epsilon` measures how a
/// policy does when it cannot stay in a deterministic loop: a memoryless
/// greedy policy on a deterministic task that revisits a state repeats
/// itself until the episode is cut. `epsilon = 0` is [`run_greedy_episode`]
/// (no draws are made).
pub fn run_frozen_episode<E: Env + ?Sized, P: Policy + ?Sized>(
    env: &mut E,
    policy: &P,
    epsilon: f64,
    env_rng: &mut Rng,
    act_rng: &mut Rng,
    buf: &mut Buffers,
    max_steps: u32,
) -> Result<EpisodeStats> {
    if !(0.0..=1.0).contains(&epsilon) {
        return Err(Error::param("epsilon", epsilon, "must be in [0, 1]"));
    }
    frozen_episode(env, policy, Some((epsilon, act_rng)), env_rng, buf, max_steps)
}

/// The totals of [`evaluate`]: `episodes` frozen episodes of one policy.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Evaluation {
    /// Episodes played.
    pub episodes: usize,
    /// Episodes whose last step reached the task's goal ([`Step::success`](crate::env::Step::success)).
    pub successes: usize,
    /// Episodes that ended in a terminal state (successful or not).
    pub terminated: usize,
    /// Steps over all episodes.
    pub steps: u64,
    /// Undiscounted return over all episodes.
    pub ret: f64,
}

/// Play `episodes` episodes of the policy
/// ([`run_frozen_episode`], each cut at `max_steps`) and add them up. The
/// starts come from `env_rng`, the exploratory actions from `act_rng`.
pub fn evaluate<E: Env + ?Sized, P: Policy + ?Sized>(
    env: &mut E,
    policy: &P,
    episodes: usize,
    epsilon: f64,
    env_rng: &mut Rng,
    act_rng: &mut Rng,
    max_steps: u32,
) -> Result<Evaluation> {
    let mut buf = Buffers::default();
    let mut e = Evaluation {
        episodes,
        ..Evaluation::default()
    };
    for _ in 0..episodes {
        let st = run_frozen_episode(env, policy, epsilon, env_rng, act_rng, &mut buf, max_steps)?;
        e.successes += st.success as usize;
        e.terminated += (st.status == crate::env::Status::Terminated) as usize;
        e.steps += u64::from(st.length);
        e.ret += st.ret;
    }
    Ok(e)
}

fn frozen_episode<E: Env + ?Sized, P: Policy + ?Sized>(
    env: &mut E,
    policy: &P,
    mut explore: Option<(f64, &mut Rng)>,
    env_rng: &mut Rng,
    buf: &mut Buffers,
    max_steps: u32,
) -> Result<EpisodeStats> {
    crate::policy::check_fits(policy.spec(), env.spec())?;
    reset_into(env, env_rng, buf)?;
    let n_actions = env.spec().actions.len();
    let mut length = 0u32;
    let mut ret = 0.0;
    loop {
        let random = match explore.as_mut() {
            Some((eps, rng)) if *eps > 0.0 => (rng.random::<f64>() < *eps).then(|| rng.random_range(0..n_actions)),
            _ => None,
        };
        let action = match random {
            Some(a) => a,
            None => policy.act(&buf.obs)?,
        };
        let step = checked_step_with(env, action, env_rng, &mut buf.next, length as usize, &buf.check)?;
        length += 1;
        ret += step.reward;
        if step.status.is_done() || length >= max_steps {
            return Ok(EpisodeStats::ended(length, ret, step));
        }
        std::mem::swap(&mut buf.obs, &mut buf.next);
    }
}
