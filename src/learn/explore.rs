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
    /// The schedule of a run of `episodes` episodes: start 0.2 and decay by
    /// `1 - 1/episodes` per episode, so that exploration falls to
    /// `0.2 / e` (about 0.074) at the end of the budget whatever its length,
    /// no floor. At the paper's 100,000 episodes this is the paper's
    /// schedule, bit for bit (`1 - 1e-5 == 0.99999` in `f64`).
    pub fn for_budget(episodes: usize) -> Self {
        EpsilonSchedule {
            start: 0.2,
            // A budget of one episode would decay to 0: keep it constant.
            decay: if episodes > 1 { 1.0 - 1.0 / episodes as f64 } else { 1.0 },
            min: 0.0,
        }
    }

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
/// otherwise the greedy one (random tie-break). Total: an empty slice gives
/// 0 without a draw.
#[inline]
pub fn epsilon_greedy(q: &[f64], epsilon: f64, rng: &mut Rng) -> usize {
    if q.is_empty() {
        return 0;
    }
    if epsilon > 0.0 && rng.random::<f64>() < epsilon {
        rng.random_range(0..q.len())
    } else {
        greedy_random_ties(q, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::EpsilonSchedule;

    #[test]
    fn the_budget_schedule_is_the_papers_at_100000_episodes() {
        assert_eq!(EpsilonSchedule::for_budget(100_000), EpsilonSchedule::default());
    }

    #[test]
    fn the_budget_schedule_ends_near_start_over_e() {
        for n in [10, 2_000, 20_000] {
            let s = EpsilonSchedule::for_budget(n);
            s.validate().unwrap();
            let end = s.after(n as u64);
            assert!((end - 0.2 / std::f64::consts::E).abs() < 0.01, "{n}: {end}");
        }
        // A budget of one or zero episodes keeps a valid, constant schedule.
        for n in [0, 1] {
            let s = EpsilonSchedule::for_budget(n);
            s.validate().unwrap();
            assert_eq!(s.decay, 1.0);
        }
    }
}
