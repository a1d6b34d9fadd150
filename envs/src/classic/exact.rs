//! Exact models of the two discrete classic tasks, for the optimum their
//! learners are measured against ([`utree::exact`]). A state is the
//! walker's cell and the step count, so the time limit is part of the model
//! and the optimum is that of the task as the learners play it.

use super::cliff_walking::{COLS, ROWS};
use super::frozen_lake::MAX_STEPS;
use super::{CliffWalking, FrozenLake};
use utree::exact::{Mdp, Model, Outcome};

/// A cell and the steps taken so far.
pub type TimedCell = (i64, i64, u32);

/// CliffWalking-v0 cut at `max_steps` (the suite's 500).
#[derive(Debug, Clone)]
pub struct CliffModel {
    /// Steps before the episode is cut.
    pub max_steps: u32,
}

impl Model for CliffModel {
    type State = TimedCell;
    fn n_actions(&self) -> usize {
        4
    }
    fn start_distribution(&self) -> Vec<(TimedCell, f64)> {
        vec![((ROWS - 1, 0, 0), 1.0)]
    }
    fn outcomes(&self, &(r, c, t): &TimedCell, action: usize, out: &mut Vec<Outcome<TimedCell>>) {
        let ((r2, c2), reward) = CliffWalking::moved((r, c), action);
        let goal = (r2, c2) == (ROWS - 1, COLS - 1);
        out.push(Outcome {
            prob: 1.0,
            next: (r2, c2, t + 1),
            reward,
            terminal: goal || t + 1 >= self.max_steps,
        });
    }
    fn code(&self, &(r, c, t): &TimedCell) -> u64 {
        ((t as u64) * ROWS as u64 + r as u64) * COLS as u64 + c as u64
    }
    fn code_space(&self) -> Option<u64> {
        Some((self.max_steps as u64 + 1) * (ROWS * COLS) as u64)
    }
    fn observe(&self, &(r, c, _): &TimedCell, obs: &mut Vec<f64>) {
        obs.extend_from_slice(&[r as f64, c as f64]);
    }
}

/// FrozenLake8x8-v1, slippery, cut at 200 steps.
#[derive(Debug, Clone, Default)]
pub struct LakeModel {
    lake: FrozenLake,
}

impl Model for LakeModel {
    type State = TimedCell;
    fn n_actions(&self) -> usize {
        4
    }
    fn start_distribution(&self) -> Vec<(TimedCell, f64)> {
        vec![((0, 0, 0), 1.0)]
    }
    fn outcomes(&self, &(r, c, t): &TimedCell, action: usize, out: &mut Vec<Outcome<TimedCell>>) {
        for slip in 0..3 {
            let d = (action + 3 + slip) % 4;
            let (r2, c2) = FrozenLake::moved(r, c, d);
            let tile = self.lake.tile(r2, c2);
            out.push(Outcome {
                prob: 1.0 / 3.0,
                next: (r2, c2, t + 1),
                reward: if tile == b'G' { 1.0 } else { 0.0 },
                terminal: tile == b'G' || tile == b'H' || t + 1 >= MAX_STEPS,
            });
        }
    }
    fn code(&self, &(r, c, t): &TimedCell) -> u64 {
        ((t as u64) * 8 + r as u64) * 8 + c as u64
    }
    fn code_space(&self) -> Option<u64> {
        Some((MAX_STEPS as u64 + 1) * 64)
    }
    fn observe(&self, &(r, c, _): &TimedCell, obs: &mut Vec<f64>) {
        obs.extend_from_slice(&[r as f64, c as f64]);
    }
}

/// The optimal expected undiscounted return from the start of a model whose
/// every episode ends (the time limit is in the state): value iteration
/// at discount 1.
pub fn optimal_return<M: Model>(model: &M) -> utree::Result<f64> {
    let mdp = Mdp::build(model)?;
    let (q, _) = mdp.solve(1.0, 0.0, 1e-12, 100_000);
    let v = mdp.values(&q);
    Ok(mdp.start.iter().map(|&(s, p)| p * v[s as usize]).sum())
}
