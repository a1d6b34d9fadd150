//! [`Trainer`]: the learning loop configured by a builder instead of
//! positional arguments.

use super::{train_with, Agent, Buffers, EpisodeStats, TrainLog};
use crate::env::Env;
use crate::error::{Error, Result};

type Hook<'a> = Box<dyn FnMut(usize, &EpisodeStats) + 'a>;
type Stop<'a> = Box<dyn FnMut(usize, &EpisodeStats) -> bool + 'a>;

/// Train an agent on an environment:
///
/// ```
/// # use utree::prelude::*;
/// # fn demo(env: &mut impl Env, agent: &mut impl Agent) -> utree::Result<()> {
/// let log = Trainer::new(5_000)
///     .seed(7)
///     .size_every(100)
///     .on_episode(|ep, stats| if ep % 1000 == 0 { println!("{ep}: {} steps", stats.length) })
///     .stop_when(|_, stats| stats.success && stats.length < 20)
///     .run(env, agent)?;
/// # Ok(()) }
/// ```
///
/// Defaults: seed 0, the agent's size recorded every 100 episodes, no
/// callback, the step guard of [`MAX_EPISODE_STEPS`](super::MAX_EPISODE_STEPS). The environment's and the agent's random streams both derive
/// from the seed ([`run_rngs`](crate::rng::run_rngs)), so a seed gives the
/// same run on every machine and thread count.
pub struct Trainer<'a> {
    episodes: usize,
    seed: u64,
    size_every: usize,
    max_steps: Option<u32>,
    strict: bool,
    on_episode: Option<Hook<'a>>,
    stop_when: Option<Stop<'a>>,
}

impl<'a> Trainer<'a> {
    /// A trainer for `episodes` episodes.
    pub fn new(episodes: usize) -> Self {
        Trainer {
            episodes,
            seed: 0,
            size_every: 100,
            max_steps: None,
            strict: false,
            on_episode: None,
            stop_when: None,
        }
    }
    /// The run's seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Record the agent's size ([`Agent::size`]) every `n` episodes, into
    /// [`TrainLog::sizes`] (at least 1).
    pub fn size_every(mut self, n: usize) -> Self {
        self.size_every = n;
        self
    }
    /// Fail an episode that runs `n` steps without ending (default
    /// [`MAX_EPISODE_STEPS`](super::MAX_EPISODE_STEPS)): the guard against
    /// an env that never ends.
    pub fn max_episode_steps(mut self, n: u32) -> Self {
        self.max_steps = Some(n);
        self
    }
    /// Refuse continuous observations outside their declared bounds: an
    /// error instead of a nominal bound (see [`Buffers::strict_bounds`]).
    pub fn strict_bounds(mut self) -> Self {
        self.strict = true;
        self
    }
    /// Call `f(episode, stats)` after every episode (progress bars, logs).
    pub fn on_episode(mut self, f: impl FnMut(usize, &EpisodeStats) + 'a) -> Self {
        self.on_episode = Some(Box::new(f));
        self
    }
    /// Stop after the first episode for which `f(episode, stats)` is true
    /// (the log holds the episodes run).
    pub fn stop_when(mut self, f: impl FnMut(usize, &EpisodeStats) -> bool + 'a) -> Self {
        self.stop_when = Some(Box::new(f));
        self
    }

    /// Run the episodes.
    pub fn run<E: Env + ?Sized, A: Agent + ?Sized>(mut self, env: &mut E, agent: &mut A) -> Result<TrainLog> {
        if self.size_every == 0 {
            return Err(Error::param(
                "size_every",
                0,
                "record the size every 1 or more episodes",
            ));
        }
        let (hook, stop) = (&mut self.on_episode, &mut self.stop_when);
        let mut buf = match self.max_steps {
            Some(n) => Buffers::default().max_episode_steps(n),
            None => Buffers::default(),
        };
        if self.strict {
            buf = buf.strict_bounds();
        }
        train_with(
            env,
            agent,
            self.episodes,
            self.seed,
            self.size_every,
            buf,
            |ep, st, _| {
                if let Some(h) = hook.as_mut() {
                    h(ep, st);
                }
                !stop.as_mut().is_some_and(|s| s(ep, st))
            },
        )
    }
}
