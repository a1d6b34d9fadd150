//! How a frozen policy's greedy episodes end, and the loops among them.
//!
//! A deterministic policy on a deterministic task that meets an
//! observation it met a few steps before repeats the steps between them
//! until the episode is cut. [`endings`] plays a policy greedily and sorts
//! its episodes (a control loop of its own feeds [`Recent`] and
//! [`Endings::end`] instead) into successes, other terminations and time-outs; a
//! time-out whose last observation repeats one of the [`WINDOW`] before it
//! is a loop, counted by its period and the actions it repeats. On a
//! stochastic task (FrozenLake's slips) a repeat need not be a loop: the
//! count is then one of repeats.

use crate::api::{Env, Policy, Rng, Status, Step};
use std::collections::{BTreeMap, VecDeque};

/// How many steps back a time-out's last observation is looked for.
pub const WINDOW: usize = 64;

/// Two observations are the same when no feature differs by more than
/// this (a turn and its inverse return an angle up to rounding).
const SAME: f64 = 1e-9;

/// How the episodes ended.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Endings {
    /// Episodes played.
    pub episodes: usize,
    /// Episodes that reached the task's goal ([`Step::success`]).
    pub successes: usize,
    /// Episodes that terminated without it (a crash, a fall, the cliff).
    pub failures: usize,
    /// Episodes cut by a time limit, the task's or the step cap's.
    pub time_outs: usize,
    /// Among the time-outs, the loops: `(period, the actions of one
    /// cycle)` to episodes. The cycle is written from its smallest
    /// rotation, so that one loop entered at another step counts once.
    pub loops: BTreeMap<(usize, Vec<usize>), usize>,
}

impl Endings {
    /// Time-outs in a loop.
    pub fn looped(&self) -> usize {
        self.loops.values().sum()
    }

    /// The `most` most frequent loops as text, `23 x period 2 (turn_left,
    /// turn_right)`, and how many other episodes looped; `-` when none did.
    pub fn describe(&self, actions: &[String], most: usize) -> String {
        let mut loops: Vec<_> = self.loops.iter().collect();
        loops.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
        let others: usize = loops.iter().skip(most).map(|l| l.1).sum();
        let mut parts: Vec<String> = loops
            .iter()
            .take(most)
            .map(|((period, cycle), n)| {
                let names: Vec<&str> = cycle
                    .iter()
                    .map(|&a| actions.get(a).map_or("?", String::as_str))
                    .collect();
                format!("{n} x period {period} ({})", names.join(", "))
            })
            .collect();
        if others > 0 {
            parts.push(format!("{others} in other loops"));
        }
        if parts.is_empty() {
            "-".into()
        } else {
            parts.join("; ")
        }
    }
}

/// The last [`WINDOW`] + 1 observations of an episode and the action taken
/// in each: what a control loop feeds step by step ([`Recent::push`]) so that
/// [`Endings::end`] can tell at the episode's end whether it was a loop.
#[derive(Debug, Clone, Default)]
pub struct Recent {
    steps: VecDeque<(Vec<f64>, usize)>,
}

impl Recent {
    /// Forget the episode (call at every reset).
    pub fn clear(&mut self) {
        self.steps.clear();
    }

    /// Record that `action` was taken on `obs`. The oldest entry's buffer
    /// is reused: no allocation per step once the window is full.
    pub fn push(&mut self, obs: &[f64], action: usize) {
        let mut slot = if self.steps.len() > WINDOW {
            self.steps.pop_front().unwrap_or_default()
        } else {
            (Vec::new(), 0)
        };
        slot.0.clear();
        slot.0.extend_from_slice(obs);
        slot.1 = action;
        self.steps.push_back(slot);
    }

    /// The loop `last` closes: the smallest period `p` such that the
    /// observation `p` steps back is `last`, with the `p` actions since,
    /// from their smallest rotation.
    fn cycle(&self, last: &[f64]) -> Option<(usize, Vec<usize>)> {
        let same = |a: &[f64]| a.len() == last.len() && a.iter().zip(last).all(|(x, y)| (x - y).abs() <= SAME);
        let n = self.steps.len();
        let period = (1..=n.min(WINDOW)).find(|&p| same(&self.steps[n - p].0))?;
        let actions: Vec<usize> = self.steps.iter().skip(n - period).map(|r| r.1).collect();
        let smallest = (0..period)
            .map(|k| actions[k..].iter().chain(&actions[..k]).copied().collect::<Vec<_>>())
            .min()?;
        Some((period, smallest))
    }
}

impl Endings {
    /// Count one finished episode: `last` is its final step, or `None` when
    /// a step cap cut it; `recent` its steps and `last_obs` the observation
    /// after the final one.
    pub fn end(&mut self, last: Option<&Step>, recent: &Recent, last_obs: &[f64]) {
        self.episodes += 1;
        let status = last.map_or(Status::Truncated, |s| s.status);
        if last.is_some_and(|s| s.success) {
            self.successes += 1;
        } else if status == Status::Terminated {
            self.failures += 1;
        }
        if status == Status::Truncated {
            self.time_outs += 1;
            if let Some(cycle) = recent.cycle(last_obs) {
                *self.loops.entry(cycle).or_insert(0) += 1;
            }
        }
    }
}

/// Play `policy` greedily for `episodes` episodes, starts drawn from
/// `env_rng`, each cut after `max_steps` steps at the latest.
pub fn endings<E: Env + ?Sized, P: Policy + ?Sized>(
    env: &mut E,
    policy: &P,
    episodes: usize,
    env_rng: &mut Rng,
    max_steps: u32,
) -> utree::Result<Endings> {
    let mut out = Endings::default();
    let mut recent = Recent::default();
    let (mut obs, mut next) = (Vec::new(), Vec::new());
    for _ in 0..episodes {
        recent.clear();
        obs.clear();
        env.reset(env_rng, &mut obs);
        let mut last = None;
        for _ in 0..max_steps {
            let action = policy.act(&obs)?;
            next.clear();
            let step = env.step(action, env_rng, &mut next);
            recent.push(&obs, action);
            std::mem::swap(&mut obs, &mut next);
            if step.success || step.status.is_done() {
                last = Some(step);
                break;
            }
        }
        out.end(last.as_ref(), &recent, &obs);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::api::{rng_from_seed, EnvSpec};
    use utree::env::Feature;

    /// A deterministic corridor of cells `0..=4` from cell 2: action 0
    /// steps left, action 1 right; cell 4 is the goal, cell 0 a pit; cut
    /// after 50 steps.
    struct Corridor {
        spec: EnvSpec,
        at: i32,
        steps: u32,
    }

    impl Env for Corridor {
        fn spec(&self) -> &EnvSpec {
            &self.spec
        }
        fn reset(&mut self, _: &mut Rng, obs: &mut Vec<f64>) {
            (self.at, self.steps) = (2, 0);
            obs.push(2.0);
        }
        fn step(&mut self, action: usize, _: &mut Rng, obs: &mut Vec<f64>) -> Step {
            self.at += if action == 0 { -1 } else { 1 };
            self.steps += 1;
            obs.push(f64::from(self.at));
            match self.at {
                4 => Step::success(1.0),
                0 => Step::terminated(-1.0),
                _ if self.steps == 50 => Step::truncated(0.0),
                _ => Step::running(0.0),
            }
        }
    }

    /// A policy acting by cell, from a table.
    struct ByCell {
        spec: EnvSpec,
        actions: Vec<usize>,
    }

    impl Policy for ByCell {
        fn spec(&self) -> &EnvSpec {
            &self.spec
        }
        fn act(&self, obs: &[f64]) -> utree::Result<usize> {
            Ok(self.actions[obs[0] as usize])
        }
    }

    fn spec() -> EnvSpec {
        EnvSpec {
            name: "corridor".into(),
            features: vec![Feature::discrete("cell", 0, 4)],
            actions: vec!["left".into(), "right".into()],
        }
    }

    fn play(actions: Vec<usize>, max_steps: u32) -> Endings {
        let mut env = Corridor {
            spec: spec(),
            at: 2,
            steps: 0,
        };
        let policy = ByCell { spec: spec(), actions };
        endings(&mut env, &policy, 3, &mut rng_from_seed(1), max_steps).unwrap()
    }

    #[test]
    fn successes_failures_and_a_loop_of_two_cells_are_told_apart() {
        let right = play(vec![1; 5], 100);
        assert_eq!((right.successes, right.failures, right.time_outs), (3, 0, 0));
        let left = play(vec![0; 5], 100);
        assert_eq!((left.successes, left.failures, left.time_outs), (0, 3, 0));
        // Cell 2 steps left, cell 1 right: 2 -> 1 -> 2 until the task cuts.
        let dither = play(vec![0, 1, 0, 1, 1], 100);
        assert_eq!((dither.successes, dither.failures, dither.time_outs), (0, 0, 3));
        assert_eq!(dither.loops, BTreeMap::from([((2, vec![0, 1]), 3)]));
        assert_eq!(dither.looped(), 3);
        let names = spec().actions;
        assert_eq!(dither.describe(&names, 3), "3 x period 2 (left, right)");
        assert_eq!(dither.describe(&names, 0), "3 in other loops");
        assert_eq!(right.describe(&names, 3), "-");
    }

    #[test]
    fn the_step_cap_counts_as_a_time_out_and_a_loop_from_any_phase_is_one() {
        // Cut by the cap after 3 steps (2 -> 1 -> 2 -> 1): the loop entered
        // at its other phase is the same loop.
        let dither = play(vec![0, 1, 0, 1, 1], 3);
        assert_eq!(dither.time_outs, 3);
        assert_eq!(dither.loops, BTreeMap::from([((2, vec![0, 1]), 3)]));
        // A single step before the cut: nothing repeats yet.
        let short = play(vec![0, 1, 0, 1, 1], 1);
        assert_eq!((short.time_outs, short.looped()), (3, 0));
    }
}
