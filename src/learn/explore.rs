//! Q-values -> action: the paper's decaying epsilon-greedy exploration, and
//! its held form (epsilon-z-greedy, an option).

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
    /// How long an exploratory action is held ([`epsilon_z_greedy`]):
    /// `None` (the paper) explores one step at a time; `Some(mu)`, with
    /// `mu > 1`, holds each exploratory action for a heavy-tailed number of
    /// steps, `P(n >= k) = k^(1 - mu)` (Dabney et al. use `mu = 2`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold: Option<f64>,
}

impl Default for EpsilonSchedule {
    fn default() -> Self {
        EpsilonSchedule {
            start: 0.2,
            decay: 0.99999,
            min: 0.0,
            hold: None,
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
            hold: None,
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
        match self.hold {
            Some(mu) => Self::check_hold(mu),
            None => Ok(()),
        }
    }

    /// Check a hold exponent ([`Self::hold`]): a finite number above 1.
    pub fn check_hold(mu: f64) -> Result<()> {
        if mu.is_finite() && mu > 1.0 {
            return Ok(());
        }
        Err(Error::param(
            "epsilon.hold",
            mu,
            "the exponent of the held steps' law must be a finite number above 1 (2 is usual); leave it unset to explore one step at a time",
        ))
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

/// The longest an exploratory action is held, in steps
/// ([`EpsilonSchedule::hold`]).
pub const MAX_HOLD: u32 = 10_000;

/// An exploratory action being held ([`EpsilonSchedule::hold`]): the
/// action and the steps it has left. Each learner keeps one and clears it
/// at the start of every episode.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Held {
    left: u32,
    action: usize,
}

impl Held {
    /// Drop the action being held, if any (at an episode's start).
    pub fn clear(&mut self) {
        self.left = 0;
    }
}

/// Epsilon-greedy with held exploratory actions (epsilon-z-greedy;
/// Dabney, Ostrovski and Barreto 2021, "Temporally-extended
/// epsilon-greedy exploration").
///
/// While `held` has steps left, its action is taken again, whatever `q`
/// says. Otherwise, with probability `epsilon`, a uniformly random action
/// is drawn and held for `n` steps in all (this one included), with
/// `P(n >= k) = k^(1 - mu)` for `hold = Some(mu)`, at most [`MAX_HOLD`];
/// otherwise the greedy action (random tie-break). With `hold = None` this
/// is [`epsilon_greedy`], draw for draw.
#[inline]
pub fn epsilon_z_greedy(q: &[f64], epsilon: f64, hold: Option<f64>, held: &mut Held, rng: &mut Rng) -> usize {
    let Some(mu) = hold else {
        return epsilon_greedy(q, epsilon, rng);
    };
    if q.is_empty() {
        return 0;
    }
    if held.left > 0 && held.action < q.len() {
        held.left -= 1;
        return held.action;
    }
    if epsilon > 0.0 && rng.random::<f64>() < epsilon {
        let a = rng.random_range(0..q.len());
        held.action = a;
        held.left = hold_steps(mu, rng.random::<f64>()) - 1;
        a
    } else {
        greedy_random_ties(q, rng)
    }
}

/// The steps an exploratory action is held for a uniform draw `u` in
/// `[0, 1)`: `floor((1 - u)^(-1 / (mu - 1)))`, so `P(n >= k) = k^(1 - mu)`
/// (a discrete Pareto law, the zeta law's tail), in `1..=MAX_HOLD`.
pub fn hold_steps(mu: f64, u: f64) -> u32 {
    let n = (1.0 - u).powf(-1.0 / (mu - 1.0)).floor();
    if n.is_nan() {
        return 1;
    }
    n.clamp(1.0, MAX_HOLD as f64) as u32
}

#[cfg(test)]
mod tests {
    use super::{epsilon_greedy, epsilon_z_greedy, hold_steps, EpsilonSchedule, Held, MAX_HOLD};
    use crate::rng::rng_from_seed;

    #[test]
    fn held_steps_follow_the_pareto_tail() {
        // n >= k exactly when u >= 1 - k^(1 - mu).
        for mu in [1.5, 2.0, 3.0] {
            for k in [1u32, 2, 3, 10, 100] {
                let edge = 1.0 - (k as f64).powf(1.0 - mu);
                assert!(hold_steps(mu, edge + 1e-9) >= k, "mu {mu} k {k}");
                if k > 1 {
                    assert!(hold_steps(mu, edge - 1e-9) < k, "mu {mu} k {k}");
                }
            }
        }
        // u = 0 holds one step; u near 1 is capped.
        assert_eq!(hold_steps(2.0, 0.0), 1);
        assert_eq!(hold_steps(2.0, 1.0 - 1e-12), MAX_HOLD);
        assert_eq!(hold_steps(2.0, f64::NAN), 1);
    }

    #[test]
    fn without_hold_it_is_epsilon_greedy_draw_for_draw() {
        let q = [0.0, 1.0, 0.5];
        let (mut a, mut b) = (rng_from_seed(3), rng_from_seed(3));
        let mut held = Held::default();
        for _ in 0..1000 {
            assert_eq!(
                epsilon_z_greedy(&q, 0.3, None, &mut held, &mut a),
                epsilon_greedy(&q, 0.3, &mut b)
            );
        }
    }

    #[test]
    fn an_exploratory_action_is_held_until_its_steps_run_out() {
        let q = [0.0, 1.0, 0.5];
        let mut rng = rng_from_seed(5);
        // Always exploring: without a hold the action changes on about 2 of
        // 3 steps; with mu = 2 a hold lasts about ln(MAX_HOLD) steps on average.
        let changes = |hold: Option<f64>, rng: &mut crate::rng::Rng| {
            let mut held = Held::default();
            let mut last = epsilon_z_greedy(&q, 1.0, hold, &mut held, rng);
            let mut n = 0;
            for _ in 0..20_000 {
                let a = epsilon_z_greedy(&q, 1.0, hold, &mut held, rng);
                n += usize::from(a != last);
                last = a;
            }
            n as f64 / 20_000.0
        };
        let (free, held) = (changes(None, &mut rng), changes(Some(2.0), &mut rng));
        assert!((free - 2.0 / 3.0).abs() < 0.02, "{free}");
        assert!(held < 0.15, "{held}");
        // A held action is taken whatever the values say, and clearing
        // drops it: never exploring, the greedy action comes back at once.
        let mut held = Held::default();
        let a = loop {
            let a = epsilon_z_greedy(&q, 1.0, Some(1.01), &mut held, &mut rng);
            if a != 1 && held.left > 0 {
                break a;
            }
            held.clear();
        };
        assert_eq!(epsilon_z_greedy(&q, 0.0, Some(1.01), &mut held, &mut rng), a);
        held.clear();
        assert_eq!(epsilon_z_greedy(&q, 0.0, Some(1.01), &mut held, &mut rng), 1);
    }

    #[test]
    fn a_hold_exponent_must_exceed_one() {
        for mu in [1.0, 0.5, -2.0, f64::NAN, f64::INFINITY] {
            let s = EpsilonSchedule {
                hold: Some(mu),
                ..EpsilonSchedule::default()
            };
            let e = s.validate().unwrap_err().to_string();
            assert!(e.contains("epsilon.hold"), "{e}");
        }
        let s = EpsilonSchedule {
            hold: Some(2.0),
            ..EpsilonSchedule::default()
        };
        s.validate().unwrap();
    }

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
