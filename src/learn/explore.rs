//! Leaf -> action: the paper's decaying epsilon-greedy exploration and
//! greedy action selection over a row of Q-values.

use crate::error::{Error, Result};
use crate::rng::Rng;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Decaying epsilon-greedy schedule: `epsilon_k = max(min, start * decay^k)`
/// for episode `k` (0-based); the decay is applied after each episode.
///
/// Defaults (paper, section 5): `start = 0.2`, `decay = 0.99999`, `min = 0`,
/// no persistence (every exploratory action lasts one step).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpsilonSchedule {
    /// Exploration rate of the first episode, in `[0, 1]`.
    pub start: f64,
    /// Factor applied after each episode, in `(0, 1]`.
    pub decay: f64,
    /// Floor, in `[0, start]`.
    pub min: f64,
    /// Hold exploratory actions for several steps (`None`: the paper's
    /// one-step epsilon-greedy).
    #[serde(default)]
    pub persistence: Option<Persistence>,
}

impl Default for EpsilonSchedule {
    fn default() -> Self {
        EpsilonSchedule {
            start: 0.2,
            decay: 0.99999,
            min: 0.0,
            persistence: None,
        }
    }
}

/// Temporally extended exploration (epsilon-z-greedy, Dabney, Ostrovski and
/// Barreto, "Temporally-Extended epsilon-Greedy Exploration", ICLR 2021):
/// an exploratory action is held for `n` steps, `n` drawn from a zeta
/// distribution `P(n) ~ n^-mu` on `1..=max_steps`. **Not in the paper.**
/// Where one control step barely moves a robot (acceleration limits average
/// random wheel targets out), held random actions cross the field.
///
/// Suggested values: `mu = 2` (the authors' choice), `max_steps` about a
/// tenth of an episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Persistence {
    /// Exponent of the zeta distribution, `> 1` (larger: shorter holds).
    pub mu: f64,
    /// Longest hold, in steps (at least 1).
    pub max_steps: u32,
}

impl Persistence {
    /// Check the ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.mu > 1.0 && self.mu.is_finite()) {
            return Err(Error::param(
                "persistence.mu",
                self.mu,
                "the zeta exponent must be a finite number > 1 (e.g. 2)",
            ));
        }
        if self.max_steps == 0 {
            return Err(Error::param(
                "persistence.max_steps",
                0,
                "hold an action at least 1 step",
            ));
        }
        Ok(())
    }

    /// Draw a hold length in `1..=max_steps`.
    pub fn draw(&self, rng: &mut Rng) -> u32 {
        let z: f64 = (1..=self.max_steps).map(|n| (n as f64).powf(-self.mu)).sum();
        let mut u = rng.random::<f64>() * z;
        for n in 1..=self.max_steps {
            u -= (n as f64).powf(-self.mu);
            if u < 0.0 {
                return n;
            }
        }
        self.max_steps
    }

    /// Mean hold length, in steps.
    pub fn mean(&self) -> f64 {
        let w = |n: u32| (n as f64).powf(-self.mu);
        let z: f64 = (1..=self.max_steps).map(w).sum();
        (1..=self.max_steps).map(|n| n as f64 * w(n)).sum::<f64>() / z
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
        if let Some(p) = &self.persistence {
            p.validate()?;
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

/// Exploration state of one agent: the exploratory action being held and
/// the steps it has left ([`Persistence`]). Without persistence it is plain
/// [`epsilon_greedy`], with the same random draws.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Explorer {
    action: usize,
    left: u32,
}

impl Explorer {
    /// Forget any held action (start of an episode).
    pub fn reset(&mut self) {
        self.left = 0;
    }

    /// The next action for Q-values `q` at rate `epsilon`.
    #[inline]
    pub fn act(&mut self, q: &[f64], epsilon: f64, schedule: &EpsilonSchedule, rng: &mut Rng) -> usize {
        let Some(p) = &schedule.persistence else {
            return epsilon_greedy(q, epsilon, rng);
        };
        if self.left > 0 {
            self.left -= 1;
            return self.action;
        }
        if epsilon > 0.0 && rng.random::<f64>() < epsilon {
            self.action = rng.random_range(0..q.len());
            self.left = p.draw(rng) - 1;
            self.action
        } else {
            greedy_random_ties(q, rng)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;

    #[test]
    fn explorer_without_persistence_is_epsilon_greedy() {
        let q = [0.1, 0.5, 0.2, 0.5];
        let s = EpsilonSchedule::default();
        let (mut r1, mut r2) = (rng_from_seed(3), rng_from_seed(3));
        let mut e = Explorer::default();
        for _ in 0..1000 {
            assert_eq!(e.act(&q, 0.3, &s, &mut r1), epsilon_greedy(&q, 0.3, &mut r2));
        }
    }

    #[test]
    fn persistence_holds_exploratory_actions_for_zeta_lengths() {
        let p = Persistence { mu: 2.0, max_steps: 50 };
        p.validate().unwrap();
        let mut rng = rng_from_seed(4);
        let n = 200_000;
        let draws: Vec<u32> = (0..n).map(|_| p.draw(&mut rng)).collect();
        assert!(draws.iter().all(|&d| (1..=50).contains(&d)));
        let mean = draws.iter().map(|&d| d as f64).sum::<f64>() / n as f64;
        assert!((mean - p.mean()).abs() < 0.05, "{mean} vs {}", p.mean());
        // P(1) = 1 / sum n^-2 over 1..=50.
        let z: f64 = (1..=50).map(|k| (k as f64).powi(-2)).sum();
        let ones = draws.iter().filter(|&&d| d == 1).count() as f64 / n as f64;
        assert!((ones - 1.0 / z).abs() < 0.005, "{ones}");
        // With epsilon 1 every action is exploratory: runs of equal actions
        // have the zeta mean length (a new draw can repeat the action, so
        // runs are a little longer).
        let s = EpsilonSchedule {
            persistence: Some(p),
            ..Default::default()
        };
        let mut e = Explorer::default();
        let q = [0.0; 6];
        let acts: Vec<usize> = (0..n).map(|_| e.act(&q, 1.0, &s, &mut rng)).collect();
        let runs = 1 + acts.windows(2).filter(|w| w[0] != w[1]).count();
        let run_len = n as f64 / runs as f64;
        assert!(run_len > p.mean() && run_len < p.mean() * 6.0 / 5.0 + 0.1, "{run_len}");
        // Invalid settings are errors.
        assert!(Persistence { mu: 1.0, max_steps: 5 }.validate().is_err());
        assert!(Persistence { mu: 2.0, max_steps: 0 }.validate().is_err());
    }
}
