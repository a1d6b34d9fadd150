//! The grid football as an enumerable model, for the exact solutions of
//! [`utree::exact`]: its start distribution, every outcome of an action with
//! its probability, and a dense code of the states.

use super::cell::Action;
use super::rules::GridState;
use super::{GridConfig, GridFootball, CELLS, STEP_REWARD};
use utree::Result;

/// The grid football as an enumerable [`Model`](utree::exact::Model), for
/// exact solutions.
#[derive(Debug, Clone, Copy)]
pub struct GridModel {
    /// The configuration.
    pub cfg: GridConfig,
}

impl GridModel {
    /// The model of a configuration.
    pub fn new(cfg: GridConfig) -> Result<Self> {
        cfg.validate()?;
        Ok(GridModel { cfg })
    }
}

impl utree::exact::Model for GridModel {
    type State = GridState;

    fn n_actions(&self) -> usize {
        6
    }

    fn start_distribution(&self) -> Vec<(GridState, f64)> {
        let s = GridFootball::start_states(&self.cfg);
        let p = 1.0 / s.len() as f64;
        s.into_iter().map(|s| (s, p)).collect()
    }

    fn outcomes(&self, s: &GridState, action: usize, out: &mut Vec<utree::exact::Outcome<GridState>>) {
        let mut after = *s;
        if let Some(reward) = after.apply_learner(Action::ALL[action]) {
            // A goal does not depend on the opponents' draw.
            out.push(utree::exact::Outcome {
                prob: 1.0,
                next: after,
                reward,
                terminal: true,
            });
            return;
        }
        let kind = self.cfg.opponents;
        let n = kind.choices();
        let p = 1.0 / (n * n) as f64;
        for c1 in 0..n {
            for c2 in 0..n {
                let mut next = after;
                next.apply_opponents(kind, c1, c2);
                out.push(utree::exact::Outcome {
                    prob: p,
                    next,
                    reward: STEP_REWARD,
                    terminal: false,
                });
            }
        }
    }

    fn code(&self, s: &GridState) -> u64 {
        let mut c = s.picked as u64;
        for cell in [s.learner, s.ball, s.opp[0], s.opp[1]] {
            c = c * CELLS as u64 + cell.index() as u64;
        }
        c
    }

    fn code_space(&self) -> Option<u64> {
        Some(2 * (CELLS as u64).pow(4))
    }

    fn observe(&self, s: &GridState, obs: &mut Vec<f64>) {
        s.observe(obs)
    }
}
