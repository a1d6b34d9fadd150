//! Potential-based reward shaping: [`Shaped`] wraps a learner.

use crate::env::{Status, Step};
use crate::error::Result;
use crate::rng::Rng;
use crate::train::Agent;
use std::fmt;
use std::sync::Arc;

/// A function of the observation, shareable across threads.
pub type ObsFn = dyn Fn(&[f64]) -> f64 + Send + Sync;

/// A potential `phi(observation)`.
#[derive(Clone)]
pub struct Potential(pub Arc<ObsFn>);

impl Potential {
    /// Wrap a function of the observation.
    pub fn new(f: impl Fn(&[f64]) -> f64 + Send + Sync + 'static) -> Self {
        Potential(Arc::new(f))
    }
    /// `phi(obs)`.
    #[inline]
    pub fn at(&self, obs: &[f64]) -> f64 {
        (self.0)(obs)
    }
}

impl fmt::Debug for Potential {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Potential(..)")
    }
}

impl PartialEq for Potential {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// Potential-based reward shaping (Ng, Harada & Russell, 1999): an
/// extension beyond the paper, for tasks whose only reward is rare.
///
/// The learner sees `r + gamma * phi(s') - phi(s)` instead of `r` (with
/// `phi(s') = 0` when `s'` is terminal). For any potential `phi` this keeps
/// the optimal policies of the task, while a potential that grows toward
/// the goal gives every step a gradient to learn from. Shaping lives in the
/// learner ([`Shaped`] wraps an [`Agent`]): the environment, the episode
/// statistics and every reported figure stay those of the real task.
///
/// **Mind the discount.** A step that leaves the potential unchanged (the
/// robot stands still) is shaped to `r + (gamma - 1) * phi(s)`: with a
/// potential below zero (minus a distance) that is a bonus of
/// `(1 - gamma) * |phi(s)|` for doing nothing. The optimal policies do not
/// change, but while the values are still being learned the bonus pulls
/// the learner into waiting wherever it exceeds the task's step cost. Keep
/// `(1 - gamma) * max |phi|` below the step cost (docs/rules/physics-football.md
/// has the physics football's step cost and potentials; the measured effect
/// is in docs/).
///
/// An agent that learns from shaped rewards; everything else is delegated.
/// `gamma` must be the inner learner's discount.
#[derive(Debug, Clone)]
pub struct Shaped<A> {
    /// The learner.
    pub agent: A,
    /// The potential.
    pub potential: Potential,
    /// The learner's discount.
    pub gamma: f64,
}

impl<A> Shaped<A> {
    /// The reward the learner sees for the transition `obs -> next_obs`.
    pub fn shaped_reward(&self, obs: &[f64], step: Step, next_obs: &[f64]) -> f64 {
        let next = if step.status == Status::Terminated {
            0.0
        } else {
            self.potential.at(next_obs)
        };
        step.reward + self.gamma * next - self.potential.at(obs)
    }
}

impl<A: Agent> Agent for Shaped<A> {
    fn begin_episode(&mut self, obs: &[f64], rng: &mut Rng) -> usize {
        self.agent.begin_episode(obs, rng)
    }
    fn observe(&mut self, obs: &[f64], action: usize, step: Step, next_obs: &[f64], rng: &mut Rng) -> usize {
        let shaped = Step {
            reward: self.shaped_reward(obs, step, next_obs),
            ..step
        };
        self.agent.observe(obs, action, shaped, next_obs, rng)
    }
    fn end_episode(&mut self, rng: &mut Rng) -> Result<()> {
        self.agent.end_episode(rng)
    }
    fn greedy_action(&self, obs: &[f64]) -> usize {
        self.agent.greedy_action(obs)
    }
    fn size(&self) -> usize {
        self.agent.size()
    }
    fn epsilon(&self) -> f64 {
        self.agent.epsilon()
    }
    fn prefetch(&self, next_obs: &[f64]) {
        self.agent.prefetch(next_obs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Recorder(Vec<f64>);
    impl Agent for Recorder {
        fn begin_episode(&mut self, _: &[f64], _: &mut Rng) -> usize {
            0
        }
        fn observe(&mut self, _: &[f64], _: usize, step: Step, _: &[f64], _: &mut Rng) -> usize {
            self.0.push(step.reward);
            0
        }
        fn end_episode(&mut self, _: &mut Rng) -> Result<()> {
            Ok(())
        }
        fn greedy_action(&self, _: &[f64]) -> usize {
            0
        }
        fn size(&self) -> usize {
            1
        }
        fn epsilon(&self) -> f64 {
            0.0
        }
    }

    #[test]
    fn shaping_adds_the_discounted_potential_difference() {
        let mut s = Shaped {
            agent: Recorder(vec![]),
            potential: Potential::new(|o| -o[0]),
            gamma: 0.5,
        };
        let mut rng = crate::rng::rng_from_seed(1);
        // phi(s) = -4, phi(s') = -2: r + 0.5 * -2 + 4 = r + 3.
        s.observe(&[4.0], 0, Step::running(-0.01), &[2.0], &mut rng);
        // Terminal s': phi(s') counts as 0.
        s.observe(&[2.0], 0, Step::terminated(1.0), &[0.5], &mut rng);
        // Truncated s' still bootstraps: phi(s') is used.
        s.observe(&[2.0], 0, Step::truncated(0.0), &[2.0], &mut rng);
        assert_eq!(s.agent.0, vec![-0.01 + 3.0, 1.0 + 2.0, -1.0 + 2.0]);
    }

    #[test]
    fn shaped_returns_telescope() {
        // Along any episode the shaped return differs from the true one by
        // -phi(s0) only (gamma = 1, terminal end): policies rank the same.
        let phi = |x: f64| (x * 0.7).sin();
        let path = [0.3, 1.2, -0.4, 2.0, 0.9];
        let s = Shaped {
            agent: Recorder(vec![]),
            potential: Potential::new(move |o| phi(o[0])),
            gamma: 1.0,
        };
        let mut shaped = 0.0;
        for (k, w) in path.windows(2).enumerate() {
            let last = k == path.len() - 2;
            let st = if last {
                Step::terminated(1.0)
            } else {
                Step::running(-0.01)
            };
            shaped += s.shaped_reward(&[w[0]], st, &[w[1]]);
        }
        let truth = 1.0 - 0.01 * (path.len() - 2) as f64;
        assert!((shaped - (truth - phi(path[0]))).abs() < 1e-12);
    }
}
