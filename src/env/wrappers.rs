//! Environment wrappers.

use super::{Env, EnvSpec, Status, Step};
use crate::rng::Rng;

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
