//! Leaf -> action: the paper's decaying epsilon-greedy exploration and
//! greedy action selection over a row of Q-values.

use crate::error::{Error, Result};
use crate::rng::Rng;
use rand::RngExt;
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

/// Index of the largest value; ties go to the lowest index.
#[inline]
pub fn argmax(q: &[f64]) -> usize {
    let mut best = 0;
    let mut bv = q[0];
    for (i, &v) in q.iter().enumerate().skip(1) {
        if v > bv {
            bv = v;
            best = i;
        }
    }
    best
}

/// Largest value of a non-empty slice.
#[inline]
pub fn max_value(q: &[f64]) -> f64 {
    let mut m = f64::NEG_INFINITY;
    for &v in q {
        if v > m {
            m = v;
        }
    }
    m
}

/// Greedy action with ties broken uniformly at random.
#[inline]
pub fn greedy_random_ties(q: &[f64], rng: &mut Rng) -> usize {
    let best = max_value(q);
    let ties = q.iter().filter(|&&v| v == best).count();
    if ties == 1 {
        return argmax(q);
    }
    let mut k = rng.random_range(0..ties);
    for (i, &v) in q.iter().enumerate() {
        if v == best {
            if k == 0 {
                return i;
            }
            k -= 1;
        }
    }
    unreachable!("a maximal value exists")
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
