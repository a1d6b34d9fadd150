//! Q-values -> action: the paper's decaying epsilon-greedy exploration.

use crate::error::{Error, Result};
use crate::q::greedy_random_ties;
use crate::rng::Rng;
use crate::rng::RngExt;
use serde::{Deserialize, Serialize};

/// Decaying epsilon-greedy schedule: `epsilon_k = max(min, start * decay^k)`
/// for episode `k` (0-based); the decay is applied after each episode.
///
/// Defaults (paper, section 5): `start = 0.2`, `decay = 0.99999`, `min = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpsilonSchedule {
    /// Exploration rate of the first episode, in `[0, 1]`.
    pub start: f64,
    /// Factor applied after each episode, in `(0, 1]`.
    pub decay: f64,
    /// Floor, in `[0, start]`.
    pub min: f64,
}

impl Default for EpsilonSchedule {
    fn default() -> Self {
        EpsilonSchedule {
            start: 0.2,
            decay: 0.99999,
            min: 0.0,
        }
    }
}

impl EpsilonSchedule {
    /// Check the ranges.
    pub fn validate(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.start) {
            return Err(Error::param("epsilon.start", self.start, "must be in [0, 1]"));
        }
        if !(self.decay > 0.0 && self.decay <= 1.0) {
            return Err(Error::param(
                "epsilon.decay",
                self.decay,
                "must be in (0, 1]; 1 keeps epsilon fixed",
            ));
        }
        if !(0.0..=self.start).contains(&self.min) {
            return Err(Error::param("epsilon.min", self.min, "must be in [0, epsilon.start]"));
        }
        Ok(())
    }

    /// The exploration rate after `episodes` decays (computed by repeated
    /// multiplication, exactly as a running schedule does).
    pub fn after(&self, episodes: u64) -> f64 {
        let mut e = self.start;
        for _ in 0..episodes {
            e = (e * self.decay).max(self.min);
        }
        e
    }

    /// The next episode's rate after one that ran at `current`.
    #[inline]
    pub fn next(&self, current: f64) -> f64 {
        (current * self.decay).max(self.min)
    }
}

/// Epsilon-greedy: with probability `epsilon` a uniformly random action,
/// otherwise the greedy one (random tie-break).
#[inline]
pub fn epsilon_greedy(q: &[f64], epsilon: f64, rng: &mut Rng) -> usize {
    if epsilon > 0.0 && rng.random::<f64>() < epsilon {
        rng.random_range(0..q.len())
    } else {
        greedy_random_ties(q, rng)
    }
}
